"""neuroquad's controllers flown inside RotorPy's own Crazyflie plant, against RotorPy's own
``SE3Control``: hover, a 0.5 m step and a 1 m/s circle, without wind and in a 2 m/s wind, at
100 Hz and 500 Hz.

Needs RotorPy (``pip install rotorpy``; it brings scipy, matplotlib, ...). Every neuroquad
controller believes RotorPy's airframe and motor lag and takes its gains, moment budget and
tilt limit from them (``neuroquad.rotorpy``); nothing is set by hand. The vehicle is RotorPy's
``Multirotor`` with its ``crazyflie_params`` (``control_abstraction="cmd_motor_thrusts"``),
stepped by RotorPy's own integrator once per control period with the command held.

    python rotorpy_compare.py                 # the full table (48 flights, a few minutes)
    python rotorpy_compare.py --quick         # the CI subset (a few flights)
    python rotorpy_compare.py --markdown PAGE # also write the table as a Markdown page

A flight counts as lost (``lost``) when the position error passes 1 m, the tilt 90 deg, or a
controller raises; the RMSE is the position error sampled at every control step, over the
whole flight for hover and the step, from t = 2 s on the circle (``SETTLE_S``).
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence

import numpy as np

from neuroquad.rotorpy import RotorPyController

from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.trajectories.hover_traj import HoverTraj
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor
from rotorpy.wind.default_winds import ConstantWind, NoWind

#: The controllers compared: RotorPy's own first.
CONTROLLERS = ("rotorpy-se3", "se3-tuned", "neural-smc-vehicle", "neural-smc")
TRAJECTORIES = ("hover", "step", "circle")
WINDS = ("calm", "wind")
RATES_HZ = (100, 500)
#: Seconds flown per trajectory.
DURATION_S = {"hover": 5.0, "step": 5.0, "circle": 8.0}
#: Seconds before the RMSE starts counting: the circle starts from rest on a reference that
#: already moves at 1 m/s, and the catching up is the same for every controller.
SETTLE_S = {"hover": 0.0, "step": 0.0, "circle": 2.0}
#: Lost beyond this position error, m.
LOST_M = 1.0


class StepTraj:
    """Hover at ``x0``, then from ``t_s`` hover at ``x0 + dx``: a setpoint step (zero
    derivatives), with RotorPy's flat-output keys."""

    def __init__(self, x0: Sequence[float], dx: Sequence[float], t_s: float = 1.0):
        self.x0 = np.asarray(x0, dtype=float)
        self.dx = np.asarray(dx, dtype=float)
        self.t_s = t_s

    def update(self, t: float) -> Dict[str, Any]:
        z = np.zeros(3)
        x = self.x0 + (self.dx if t >= self.t_s else 0.0)
        return {"x": x, "x_dot": z, "x_ddot": z, "x_dddot": z, "x_ddddot": z,
                "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}


def trajectory(name: str) -> Any:
    """RotorPy's hover and circle trajectories and the step above, all at 1 m altitude."""
    if name == "hover":
        return HoverTraj(x0=np.array([0.0, 0.0, 1.0]))
    if name == "step":
        return StepTraj([0.0, 0.0, 1.0], [0.5, 0.0, 0.0])
    if name == "circle":
        # 1 m radius at 1 m/s: one lap in 2 pi s.
        f = 1.0 / (2.0 * math.pi)
        return ThreeDCircularTraj(center=np.array([0.0, 0.0, 1.0]),
                                  radius=np.array([1.0, 1.0, 0.0]),
                                  freq=np.array([f, f, 0.0]))
    raise ValueError(f"trajectory: unknown {name!r} (known: {', '.join(TRAJECTORIES)})")


def wind(name: str) -> Any:
    """No wind, or a steady 2 m/s along +x."""
    return NoWind() if name == "calm" else ConstantWind(2.0, 0.0, 0.0)


@dataclass
class Flight:
    controller: str
    trajectory: str
    wind: str
    rate_hz: int
    rmse_m: float
    completed: bool
    why: str = ""


def fly(controller: str, traj_name: str, wind_name: str, rate_hz: int,
        duration_s: Optional[float] = None) -> Flight:
    """One flight of ``controller`` in RotorPy's Crazyflie; see the module docs."""
    ts = 1.0 / rate_hz
    traj = trajectory(traj_name)
    w = wind(wind_name)
    start = traj.update(0.0)
    hover_speed = math.sqrt(quad_params["mass"] * 9.81 / (4 * quad_params["k_eta"]))
    state = {"x": np.array(start["x"], dtype=float), "v": np.zeros(3),
             "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3),
             "wind": np.zeros(3), "rotor_speeds": np.full(4, hover_speed)}
    vehicle = Multirotor(quad_params, initial_state=state,
                         control_abstraction="cmd_motor_thrusts")
    if controller == "rotorpy-se3":
        se3 = SE3Control(quad_params)
        update = lambda t, s: se3.update(t, s, traj.update(t))  # noqa: E731
    else:
        ours = RotorPyController(controller, quad_params, ts)
        update = lambda t, s: ours.update(t, s, traj)  # noqa: E731
    steps = int(round((duration_s or DURATION_S[traj_name]) / ts))
    sq, n = 0.0, 0
    first = int(round(SETTLE_S[traj_name] / ts))
    for k in range(steps):
        t = k * ts
        err = float(np.linalg.norm(state["x"] - traj.update(t)["x"]))
        q = state["q"]
        cos_tilt = 1.0 - 2.0 * (q[0] ** 2 + q[1] ** 2)
        if not math.isfinite(err) or err > LOST_M or cos_tilt < 0.0:
            why = f"lost at t = {t:.2f} s ({'error %.2f m' % err if err > LOST_M else 'tilt'})"
            return Flight(controller, traj_name, wind_name, rate_hz, math.nan, False, why)
        if k >= first:
            sq += err * err
            n += 1
        state["wind"] = w.update(t, state["x"])
        try:
            control = update(t, state)
        except Exception as e:  # a controller's refusal ends the flight
            return Flight(controller, traj_name, wind_name, rate_hz, math.nan, False,
                          f"raised at t = {t:.2f} s: {e}")
        state = vehicle.step(state, control, ts)
    return Flight(controller, traj_name, wind_name, rate_hz, math.sqrt(sq / n), True)


def table(flights: List[Flight]) -> str:
    """The flights as a Markdown table: one row per case, one column per controller (RMSE in
    mm, or `lost`)."""
    cases = sorted({(f.trajectory, f.wind, f.rate_hz) for f in flights},
                   key=lambda c: (TRAJECTORIES.index(c[0]), WINDS.index(c[1]), c[2]))
    names = [c for c in CONTROLLERS if any(f.controller == c for f in flights)]
    by = {(f.controller, f.trajectory, f.wind, f.rate_hz): f for f in flights}
    out = ["| trajectory | wind | rate | " + " | ".join(f"`{n}` RMSE, mm" for n in names) + " |",
           "| --- | --- | --- |" + " --- |" * len(names)]
    for traj_name, wind_name, rate in cases:
        cells = []
        for n in names:
            f = by.get((n, traj_name, wind_name, rate))
            cells.append("" if f is None else (f"{1000 * f.rmse_m:.2f}" if f.completed else "lost"))
        out.append(f"| {traj_name} | {wind_name} | {rate} Hz | " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


#: Differences below the table's precision (0.01 mm) count as a tie.
TIE_M = 5e-6


def misses(flights: List[Flight]) -> str:
    """The cases where a neuroquad target controller (`se3-tuned`, `neural-smc-vehicle`) is
    lost or above RotorPy's SE3Control, as a Markdown list (empty when there are none)."""
    base = {(f.trajectory, f.wind, f.rate_hz): f for f in flights if f.controller == "rotorpy-se3"}
    out = []
    for f in flights:
        b = base.get((f.trajectory, f.wind, f.rate_hz))
        if f.controller not in ("se3-tuned", "neural-smc-vehicle") or b is None:
            continue
        if not f.completed:
            out.append(f"- `{f.controller}`, {f.trajectory}, {f.wind}, {f.rate_hz} Hz: {f.why}")
        elif b.completed and f.rmse_m > b.rmse_m + TIE_M:
            out.append(f"- `{f.controller}`, {f.trajectory}, {f.wind}, {f.rate_hz} Hz: "
                       f"{1000 * f.rmse_m:.2f} mm, above `rotorpy-se3`'s {1000 * b.rmse_m:.2f} mm")
    return "\n".join(out) + ("\n" if out else "")


#: The CI subset: each trajectory once, both rates and both winds among them.
QUICK = [("hover", "wind", 100), ("step", "calm", 500), ("circle", "wind", 100),
         ("circle", "calm", 500)]


def main(argv: Optional[Sequence[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="the CI subset only")
    ap.add_argument("--markdown", metavar="PAGE", help="write the table as a Markdown page")
    args = ap.parse_args(argv)
    cases = QUICK if args.quick else [(t, w, r) for t in TRAJECTORIES for w in WINDS
                                      for r in RATES_HZ]
    flights = []
    for traj_name, wind_name, rate in cases:
        for c in CONTROLLERS:
            f = fly(c, traj_name, wind_name, rate)
            flights.append(f)
            print(f"{traj_name:6} {wind_name:5} {rate:3} Hz  {c:18} "
                  + (f"{1000 * f.rmse_m:8.2f} mm" if f.completed else f"lost ({f.why})"),
                  flush=True)
    text = table(flights)
    print()
    print(text, end="")
    if args.markdown:
        missed = misses(flights)
        page = PAGE_HEAD + text + "\nWhere `se3-tuned` or `neural-smc-vehicle` does not meet " \
            "`rotorpy-se3`:\n\n" + (missed or "- nowhere.\n") + PAGE_TAIL
        with open(args.markdown, "w", encoding="utf-8") as fh:
            fh.write(page)
    return 0


PAGE_HEAD = """# neuroquad's controllers in RotorPy's Crazyflie

<!-- Generated by `python python/examples/rotorpy_compare.py --markdown
docs/src/results/rotorpy.md` (RotorPy from PyPI); do not edit. -->

neuroquad's controllers flown inside [RotorPy](https://github.com/spencerfolk/rotorpy)'s own
plant (its `Multirotor` with `crazyflie_params`: 30 g, X layout, 0.072 s motors, rotor drag),
against RotorPy's own geometric controller `SE3Control` (`rotorpy-se3`). Each neuroquad
controller believes RotorPy's airframe and motor lag and takes its gains, moment budget and
tilt limit from them (`neuroquad.rotorpy.RotorPyController`; the core's `airframe` module);
nothing is set by hand. Hover at 1 m, a 0.5 m step along x at t = 1 s, and a 1 m radius
circle at 1 m/s, each from rest at the trajectory's start; calm air or a steady 2 m/s wind;
commands held over each control period. Position RMSE in mm over the whole flight (hover,
step; 5 s) or from t = 2 s (the circle, 8 s: the start from rest is left out); `lost`: the
error passed 1 m or the tilt 90 deg.

"""

PAGE_TAIL = """
`neural-smc` is the paper's law as printed: its sliding modes reach their manifolds in one
step and its identifier treats the 0.072 s motor lag (7 periods at 100 Hz, 36 at 500 Hz) as
an unknown disturbance to be learned from one step's data, which is what loses it where it
is lost; `neural-smc-vehicle` is the same law told the motors (lag compensation, reaching
laws, the delivered-thrust estimate).

`neural-smc-vehicle` takes every per-step gain of its preset to the control period
(`neuroquad_core::airframe`): its block gains and reaching laws as contractions, its rate
observer's gain and its tilt-rate feed-forward's feedback share as per-step blends; its
on-line actuator identification follows each candidate's delivered thrust where the commands
it keeps span too little of the 0.072 s lag, so it keeps the true lag at every rate.
"""


if __name__ == "__main__":
    sys.exit(main())
