"""The vector environment's speed from Python: N = 1024 vehicles stepped in one call.

    python python/bench/vec_env.py [--num-envs 1024] [--steps 200] [--quick] [--page FILE]

For the ideal world (``circle_wind``: wind, turbulence, flapping, drag, the truth as the
controller's view) and the realistic one (``circle_wind_real``: sensors and the on-board EKF),
also with ``plant.rk4_substeps=1`` (one RK4 step a period, the sensors on its dense output),
the ``learn`` task with random actions near hover, each measured in the same run:

- ``step``: every call returns new NumPy arrays (``TrackVectorEnv(copy=True)``, the default);
- ``step_into``: the batch writes into arrays allocated once (``copy=False``): no allocation,
  no copy;

on rayon's global pool (every core) and on one thread. Each figure is the best of several
repetitions, as vehicle-steps per wall second and per CPU second of the whole process (all its
threads): on a machine shared with other work the CPU rate is the one that does not depend on
the load, and their ratio (``cores used``) says how many cores the run had. ``cores waited``
is the time the process's threads were ready to run but waited for a core (the scheduler's
run-queue delay, ``/proc/self/task/*/schedstat``) per wall second: ``cores used`` plus
``cores waited`` is how many cores the run asked for, so a batch whose threads all work shows
about the thread count there even when a loaded machine gives it less; the busiest threads'
shares of the process's CPU time say whether the work was split (two workers near 0.5 each)
or done by one thread. The printed
ratio is ``step_into / step`` on every core. ``--page FILE`` also writes the table, stamped
with the machine, the load, the date and the commit, into the ``<!-- measure:vec-env -->``
block of FILE (``docs/src/results/speed.md``).
"""

import argparse
import os
import sys
import time

import numpy as np

import neuroquad
import neuroquad.gym

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import page  # noqa: E402

# (label, scenario, keys set, target on 2 cores): each world also with its plant integrated by
# one RK4 step a period (`plant.rk4_substeps`; on the realistic world the sensors sample its
# dense output).
WORLDS = [
    ("circle_wind", "circle_wind", [], 2_000_000),
    ("circle_wind rk4=1", "circle_wind", ["plant.rk4_substeps=1"], 2_000_000),
    ("circle_wind_real", "circle_wind_real", [], 1_000_000),
    ("circle_wind_real rk4=1", "circle_wind_real", ["plant.rk4_substeps=1"], 1_000_000),
]


def scheduled():
    """Nanoseconds each thread of this process has run and waited to run (ready, on the run
    queue), by thread id; empty where the kernel does not report them."""
    times = {}
    try:
        tasks = os.listdir("/proc/self/task")
    except OSError:
        return times
    for t in tasks:
        try:
            with open(f"/proc/self/task/{t}/schedstat") as f:
                run, wait = f.read().split()[:2]
            times[t] = (int(run), int(wait))
        except (OSError, ValueError):
            continue  # a thread that ended meanwhile
    return times


def since(before):
    """The seconds the threads waited to run since `before` (:func:`scheduled`), and each
    thread's share of the CPU time they ran, largest first: over the threads alive at both
    ends and those started since (one that ended meanwhile is not counted)."""
    now = scheduled()
    ran = {t: r - before.get(t, (0, 0))[0] for t, (r, _) in now.items()}
    waited = sum(w - before.get(t, (0, 0))[1] for t, (_, w) in now.items()) * 1e-9
    total = sum(ran.values()) or 1
    return waited, sorted((r / total for r in ran.values()), reverse=True)


def measure(scenario, sets, n, steps, repeat, copy, threads):
    env = neuroquad.gym.TrackVectorEnv(n, scenario, copy=copy, threads=threads, set=sets)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.05, 0.05, size=(steps, n, 4)).astype(np.float32)
    wall, cpu, waited, shares = [], [], [], []
    for _ in range(repeat):
        t0, c0, w0 = time.perf_counter(), time.process_time(), scheduled()
        for a in actions:
            env.step(a)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        w, share = since(w0)
        waited.append(w)
        shares.append(share)
    best = wall.index(min(wall))
    return n * steps / wall[best], n * steps / min(cpu), waited[best] / wall[best], shares[best]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--page", metavar="FILE", help="also write the table into FILE's measure:vec-env block")
    args = ap.parse_args()
    repeat = 2 if args.quick else 5
    n = args.num_envs
    if args.page:
        page.check_block(args.page, "vec-env")
    load = os.getloadavg()
    rows = []
    real_steps = max(20, args.steps // 10)
    print(f"neuroquad {neuroquad.__version__}, Python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"load average {os.getloadavg()[0]:.1f}; N = {n}, {args.steps} steps a repetition, best of {repeat}")
    print(f"{'world':<24}{'path':<11}{'threads':<9}{'vehicle-steps/s':>16}{'per CPU-s':>14}{'cores used':>12}"
          f"{'cores waited':>14}  busiest threads' CPU shares")
    for label, scenario, sets, target in WORLDS:
        steps = args.steps if scenario == "circle_wind" else real_steps
        rates = {}
        for copy, path in ((True, "step"), (False, "step_into")):
            for threads in (None, 1):
                wall, cpu, waited, share = measure(scenario, sets, n, steps, repeat, copy, threads)
                busiest = " / ".join(f"{x:.2f}" for x in share[:3])
                rates[(path, threads)] = wall
                used = wall / cpu  # CPU seconds per wall second: the cores the run had
                print(f"{label:<24}{path:<11}{'all' if threads is None else threads:<9}"
                      f"{wall:>16,.0f}{cpu:>14,.0f}{used:>12.2f}{waited:>14.2f}  {busiest}")
                world = f"`{scenario}`" + "".join(f", `{k}`" for k in sets)
                rows.append(f"| {world} | `{path}` | {'every core' if threads is None else threads} "
                            f"| {wall:,.0f} | {cpu:,.0f} | {used:.2f} | {waited:.2f} | {busiest} |")
        ratio = rates[("step_into", None)] / rates[("step", None)]
        print(f"{label:<24}step_into / step on every core: {ratio:.2f}x; "
              f"target >= {target:,} vehicle-steps/s on 2 cores")
    if args.page:
        flags = " --quick" if args.quick else ""
        if n != 1024 or args.steps != 200:
            flags += f" --num-envs {n} --steps {args.steps}"
        body = (f"N = {n}, {args.steps} steps a repetition on `circle_wind` and "
                f"{real_steps} on `circle_wind_real`, best of {repeat}.\n\n"
                "| world | path | threads | vehicle-steps/s | per CPU-second | cores used | cores waited "
                "| busiest threads' CPU shares |\n"
                "| --- | --- | --- | ---: | ---: | ---: | ---: | --- |\n" + "\n".join(rows))
        page.write_block(args.page, "vec-env", f"python python/bench/vec_env.py{flags} --page {args.page}",
                         load, body)


if __name__ == "__main__":
    main()
