"""Speed of the built-in controllers stepped from Python (``neuroquad.Controller`` and
``neuroquad.ControllerBatch``), against their targets.

    python python/bench/controller.py [--repeat 5] [--steps 6000] [--num 1024] [--page FILE]

The inputs are real: the observations (state, reference window, applied thrusts, as float64
NumPy arrays) of a ``circle_wind`` flight of the same controller through ``Sim``. Prints, each
the best of ``--repeat`` repetitions:

1. ``Controller.step`` in a Python loop over those observations: steps/s. Target >= 100,000
   for ``se3-tuned``.
2. ``ControllerBatch.step`` with ``--num`` vehicles (each given another step's observation,
   the NumPy arrays in and out included): vehicle-steps/s. Target >= 1,000,000 at N = 1024.

``--page FILE`` also writes the table, stamped with the machine, the load, the date and the
commit, into the ``<!-- measure:controller -->`` block of FILE (``docs/src/results/speed.md``).
"""

import argparse
import os
import sys
import time

import numpy as np

import neuroquad

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import page  # noqa: E402

SCENARIO = "circle_wind"


def observations(name, steps):
    """The (state, reference, applied) arrays of `steps` steps of `name` flying SCENARIO."""
    sim = neuroquad.Sim(SCENARIO)
    ctl = neuroquad.Controller(name, config=SCENARIO)
    obs = sim.reset()
    out = []
    while sim.running and len(out) < steps:
        out.append((obs.state, obs.reference, obs.applied))
        obs = sim.step(ctl.step(*out[-1]))
    return out


def best(f, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def single(name, obs, repeat):
    ctl = neuroquad.Controller(name, config=SCENARIO)

    def fly():
        ctl.reset()
        step = ctl.step
        for x, r, a in obs:
            step(x, r, a)

    return len(obs) / best(fly, repeat)


def batched(name, obs, num, repeat, calls=200):
    batch = neuroquad.ControllerBatch(name, num, config=SCENARIO)
    idx = np.arange(num) % len(obs)
    states = np.stack([obs[i][0] for i in idx])
    refs = np.stack([obs[i][1] for i in idx])
    applied = np.stack([obs[i][2] for i in idx])

    def fly():
        batch.reset()
        for _ in range(calls):
            batch.step(states, refs, applied)

    return num * calls / best(fly, repeat)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--steps", type=int, default=6000)
    ap.add_argument("--num", type=int, default=1024)
    ap.add_argument("--page", metavar="FILE", help="also write the table into FILE's measure:controller block")
    args = ap.parse_args()
    if args.page:
        page.check_block(args.page, "controller")
    load = os.getloadavg()
    rows = []
    print(f"{'controller':<20} {'Controller.step, steps/s':>26} {f'ControllerBatch N={args.num}, vehicle-steps/s':>40}")
    for name in ["se3-tuned", "se3", "neural-smc", "neural-smc-vehicle"]:
        obs = observations(name, args.steps)
        s = single(name, obs, args.repeat)
        b = batched(name, obs, args.num, args.repeat)
        print(f"{name:<20} {s:>26,.0f} {b:>40,.0f}")
        rows.append(f"| `{name}` | {s:,.0f} | {b:,.0f} |")
    print("targets: se3-tuned Controller.step >= 100,000 steps/s; ControllerBatch N=1024 >= 1,000,000 vehicle-steps/s")
    if args.page:
        flags = "".join(f" --{k} {v}" for k, v, d in (("repeat", args.repeat, 5), ("steps", args.steps, 6000),
                                                     ("num", args.num, 1024)) if v != d)
        body = (f"Observations of a `{SCENARIO}` flight of each controller ({args.steps} steps at most), "
                f"best of {args.repeat}; the batch on rayon's global pool.\n\n"
                f"| controller | `Controller.step`, steps/s | `ControllerBatch` N = {args.num}, vehicle-steps/s |\n"
                "| --- | ---: | ---: |\n" + "\n".join(rows))
        page.write_block(args.page, "controller", f"python python/bench/controller.py{flags} --page {args.page}",
                         load, body)


if __name__ == "__main__":
    main()
