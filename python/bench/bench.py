"""Speed of neuroquad from Python, against its targets and (if installed) RotorPy.

    python python/bench/bench.py [--cli target/release/neuroquad] [--quick] [--page FILE]

Prints, each the best of several repetitions (the least disturbed by whatever else the machine
runs):

1. ``Sim.step`` from a Python loop (one call per control period, thrusts as a NumPy array,
   reset when the open-loop vehicle is lost): steps/s. Target >= 50,000.
2. The vector environment with N = 1024 (``neuroquad.gym.TrackVectorEnv``, random actions, the
   NumPy arrays in and out included): vehicle-steps/s on every core, and on one thread.
   Target >= 500,000 on 2 cores.
3. ``neuroquad.run("circle_wind")`` (neural-smc, 6000 steps, every column kept in memory), and
   ``run(...).write(dir)`` (the same files as the CLI), against the CLI's
   ``neuroquad run circle_wind --no-figures`` as a process (start-up, flight, CSV and summary).
   Target: within 10 %.
4. If RotorPy is installed: its SE(3) controller on a 1 m circle of 40 s period at 1 m
   (its default vehicle, no wind, ``sim_rate`` 100 Hz), 20 s, and the ratio of real-time
   factors against ``neuroquad.run`` on ``circle_wind`` (which also has wind, turbulence,
   flapping and drag).

``--page FILE`` also writes the table, stamped with the machine, the load, the date and the
commit, into the ``<!-- measure:bench -->`` block of FILE (``docs/src/results/speed.md``).
"""

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

import neuroquad
import neuroquad.gym

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import page  # noqa: E402



def best(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_sim_step(steps, repeat):
    sim = neuroquad.Sim("circle_wind")
    thrusts = np.full(4, sim.hover_thrust)

    def loop():
        sim.reset()
        step, running = sim.step, lambda: sim.running
        for _ in range(steps):
            step(thrusts)
            if not running():
                sim.reset()

    t = best(loop, repeat)
    return steps / t


def bench_vector(n, steps, repeat, threads=None):
    """Vehicle-steps per wall second and per CPU second (all threads of the process: on a
    machine shared with other work the CPU rate is the one that does not depend on the load)."""
    env = neuroquad.gym.TrackVectorEnv(n, threads=threads, max_steps=500)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.05, 0.05, size=(steps, n, 4)).astype(np.float32)
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        for a in actions:
            env.step(a)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return n * steps / min(wall), n * steps / min(cpu)


def bench_run_vs_cli(cli, repeat):
    out = {}
    out["py_run_s"] = best(lambda: neuroquad.run("circle_wind"), repeat)
    with tempfile.TemporaryDirectory() as d:
        out["py_run_write_s"] = best(lambda: neuroquad.run("circle_wind").write(pathlib.Path(d) / "py"), repeat)
        if cli is not None:
            cmd = [str(cli), "run", "circle_wind", "--no-figures", "--out", str(pathlib.Path(d) / "cli")]
            out["cli_s"] = best(lambda: subprocess.run(cmd, check=True, capture_output=True), repeat)
    out["sim_s"] = neuroquad.run("circle_wind").summary["sim_s"]
    return out


def bench_rotorpy(seconds):
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.environments import Environment
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    traj = ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]), radius=np.array([1.0, 1.0, 0.0]),
                              freq=np.array([1 / 40, 1 / 40, 0.0]))
    x0 = {"x": np.array([1.0, 0.0, 1.0]), "v": np.zeros(3), "q": np.array([0, 0, 0, 1.0]),
          "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, 1788.53)}
    vehicle = Multirotor(quad_params, initial_state=x0)
    env = Environment(vehicle=vehicle, controller=SE3Control(quad_params), trajectory=traj, sim_rate=100)
    t0 = time.perf_counter()
    env.run(t_final=seconds, plot=False, animate_bool=False, verbose=False)
    return seconds / (time.perf_counter() - t0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cli", help="the neuroquad binary (default: target/release, else target/debug)")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--page", metavar="FILE", help="also write the table into FILE's measure:bench block")
    args = ap.parse_args()
    if args.page:
        page.check_block(args.page, "bench")
    load = os.getloadavg()
    repeat = 2 if args.quick else 5
    print(f"neuroquad {neuroquad.__version__}, Python {sys.version.split()[0]}, {os.cpu_count()} cores, "
          f"load average {load[0]:.1f}")
    rows = []

    def row(what, value, target=""):
        rows.append(f"| {what} | {value} | {target} |")

    rate = bench_sim_step(100_000, repeat)
    print(f"Sim.step from Python:            {rate:>12,.0f} steps/s            (target >= 50,000)")
    row("`Sim.step` from a Python loop", f"{rate:,.0f} steps/s", ">= 50,000 steps/s")

    vec, vec_cpu = bench_vector(1024, 200, repeat)
    vec1, vec1_cpu = bench_vector(1024, 200, repeat, threads=1)
    print(f"vector env N=1024, all cores:    {vec:>12,.0f} vehicle-steps/s    (target >= 500,000)"
          f"  [{vec_cpu:,.0f} per CPU-s]")
    print(f"vector env N=1024, one thread:   {vec1:>12,.0f} vehicle-steps/s"
          f"  [{vec1_cpu:,.0f} per CPU-s]")
    row("vector env N = 1024, every core", f"{vec:,.0f} vehicle-steps/s ({vec_cpu:,.0f} per CPU-second)",
        ">= 500,000 vehicle-steps/s on 2 cores")
    row("vector env N = 1024, one thread", f"{vec1:,.0f} vehicle-steps/s ({vec1_cpu:,.0f} per CPU-second)")

    cli = page.find_cli(args.cli)
    r = bench_run_vs_cli(cli, repeat)
    rtf_run = r["sim_s"] / r["py_run_s"]
    print(f"neuroquad.run('circle_wind'):    {r['py_run_s']:>12.4f} s  (RTF {rtf_run:,.0f})")
    print(f"  ... and .write(dir):           {r['py_run_write_s']:>12.4f} s")
    row("`neuroquad.run(\"circle_wind\")`", f"{r['py_run_s']:.4f} s (real-time factor {rtf_run:,.0f})")
    row("... and `.write(dir)`", f"{r['py_run_write_s']:.4f} s")
    if "cli_s" in r:
        print(f"CLI run circle_wind --no-figures:{r['cli_s']:>12.4f} s  ({cli})")
        print(f"  run / CLI = {r['py_run_s'] / r['cli_s']:.3f}, run+write / CLI = {r['py_run_write_s'] / r['cli_s']:.3f}"
              "   (target <= 1.10)")
        row("`neuroquad run circle_wind --no-figures`, a process", f"{r['cli_s']:.4f} s")
        row("run + write / CLI", f"{r['py_run_write_s'] / r['cli_s']:.3f}", "<= 1.10")
    else:
        print("CLI: not found (build it: cargo build --release -p neuroquad, or pass --cli)")
        row("the CLI", "not found")

    rtf = bench_rotorpy(20.0)
    if rtf is None:
        print("RotorPy: not installed (pip install rotorpy) - no ratio")
        row("RotorPy `SE3Control`, 1 m circle", "not installed")
    else:
        print(f"RotorPy SE3Control, 1 m circle:  RTF {rtf:,.1f}; neuroquad.run RTF {rtf_run:,.0f}: ratio {rtf_run / rtf:,.0f}x")
        row("RotorPy `SE3Control`, 1 m circle, real-time factor", f"{rtf:,.1f}")
        row("`neuroquad.run` over RotorPy, real-time factors", f"{rtf_run / rtf:,.0f}x")

    if args.page:
        flags = " --quick" if args.quick else ""
        if args.cli:
            flags += f" --cli {args.cli}"
        shown = os.path.relpath(cli.resolve(), page.REPO) if cli is not None else "not found"
        body = (f"Best of {repeat}; the CLI is `{shown}`.\n\n"
                "| what | measured | target |\n| --- | --- | --- |\n" + "\n".join(rows))
        page.write_block(args.page, "bench", f"python python/bench/bench.py{flags} --page {args.page}",
                         load, body)


if __name__ == "__main__":
    main()
