"""neuroquad's controllers inside RotorPy's plant: the conversions between RotorPy's vehicle
parameters, state, flat outputs and rotor order and neuroquad's, so a built-in
:class:`neuroquad.Controller` flies a RotorPy ``Multirotor`` with gains from the airframe
procedure (``neuroquad_core::airframe``) and no hand-set numbers.

Nothing here imports RotorPy: the functions take its dictionaries and objects as they are.

RotorPy's frames are neuroquad's: world z up, body x forward, y left, z up, body rates in the
body frame. Its state holds the inertial velocity and a scalar-last quaternion ``[i, j, k,
w]``; neuroquad's state holds 3-2-1 Euler angles and the body-frame velocity
(:func:`state_from_rotorpy`). RotorPy's quadrotors are ``X`` layouts with rotor ``r1`` at
``(+x, +y)`` (front-left), ``r2`` front-right, ``r3`` back-right, ``r4`` back-left, and
``rotor_directions`` ``[1, -1, 1, -1]`` (the sign of each rotor's yaw moment on the body). In
neuroquad's ``X`` layout rotor 1 is front-left, 2 back-right, 3 back-left, 4 front-right, and
rotors 1-2 push the body's yaw positive: RotorPy's ``[r1, r2, r3, r4]`` are neuroquad's
``[T1, T4, T2, T3]`` (:data:`ROTOR_ORDER`, :func:`thrusts_to_rotorpy`).

A flight, with RotorPy's ``Multirotor(quad_params, control_abstraction="cmd_motor_thrusts")``::

    import neuroquad
    from neuroquad.rotorpy import RotorPyController
    ctrl = RotorPyController("se3-tuned", quad_params, ts_s=0.01)
    for k in range(steps):
        t = k * 0.01
        control = ctrl.update(t, state, trajectory)     # {"cmd_motor_thrusts": ...}
        state = vehicle.step(state, control, 0.01)

``examples/rotorpy_compare.py`` (in ``python/examples``) flies hover, a step and a circle
against RotorPy's own ``SE3Control`` and prints the table.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Mapping, Optional

import numpy as np

from ._core import Controller, Params

__all__ = [
    "ROTOR_ORDER",
    "RotorPyController",
    "params_from_rotorpy",
    "reference_from_rotorpy",
    "scenario_from_rotorpy",
    "state_from_rotorpy",
    "thrusts_to_rotorpy",
]

#: ``ROTOR_ORDER[i]`` is the neuroquad rotor (0-based) that RotorPy's rotor ``r(i+1)`` is:
#: RotorPy's thrusts are ``thrusts[ROTOR_ORDER]``.
ROTOR_ORDER = np.array([0, 3, 1, 2])

#: Where neuroquad's ``X`` rotors sit (unit arm), in RotorPy's rotor order, and the sign of
#: each one's yaw moment: what :func:`params_from_rotorpy` checks ``quad_params`` against.
_X_HUBS = np.array([[1.0, 1.0], [1.0, -1.0], [-1.0, -1.0], [-1.0, 1.0]]) / math.sqrt(2.0)
_X_YAW = np.array([1.0, -1.0, 1.0, -1.0])


def _airframe(quad_params: Mapping[str, Any]) -> Dict[str, Any]:
    """The ``[airframe]`` keys of RotorPy's ``quad_params`` (checked to be neuroquad's X)."""
    q = quad_params
    if q.get("num_rotors", 4) != 4:
        raise ValueError(f"quad_params: num_rotors must be 4, got {q.get('num_rotors')}")
    for key in ("Ixy", "Ixz", "Iyz"):
        if abs(float(q.get(key, 0.0))) > 0.0:
            raise ValueError(f"quad_params: {key} must be 0 (principal axes), got {q[key]}")
    pos = np.array([q["rotor_pos"][f"r{i}"] for i in range(1, 5)], dtype=float)
    if np.any(np.abs(pos[:, 2]) > 0.0):
        # neuroquad's controllers do not read the rotor height; the truth plant's flapping
        # would, but RotorPy is the plant here.
        pass
    arm = float(np.linalg.norm(pos[0, :2]))
    if not np.allclose(pos[:, :2], arm * _X_HUBS, rtol=1e-6, atol=1e-9):
        raise ValueError(
            "quad_params: rotor_pos is not an X layout with r1 front-left, r2 front-right, "
            f"r3 back-right, r4 back-left at one arm length (got {pos[:, :2].tolist()})"
        )
    dirs = np.asarray(q["rotor_directions"], dtype=float)
    if not np.array_equal(np.sign(dirs), _X_YAW):
        raise ValueError(
            f"quad_params: rotor_directions must be [1, -1, 1, -1] (got {dirs.tolist()})"
        )
    if float(q.get("rotor_speed_min", 0.0)) != 0.0:
        raise ValueError("quad_params: rotor_speed_min must be 0 (thrust limits are [0, Tmax])")
    k_eta = float(q["k_eta"])
    return {
        "layout": "x",
        "mass_kg": float(q["mass"]),
        "inertia_kg_m2": [float(q["Ixx"]), float(q["Iyy"]), float(q["Izz"])],
        "thrust_max_n": k_eta * float(q["rotor_speed_max"]) ** 2,
        "k_s_m": float(q["k_m"]) / k_eta,
        "arm_m": arm,
        "rotor_height_m": float(np.mean(pos[:, 2])) if np.all(pos[:, 2] >= 0) else 0.0,
        "gravity_m_s2": 9.81,
    }


def params_from_rotorpy(quad_params: Mapping[str, Any], ts_s: float) -> Params:
    """The :class:`neuroquad.Params` of RotorPy's ``quad_params`` flown at the control period
    ``ts_s``: mass, principal inertia, ``thrust_max = k_eta rotor_speed_max**2``,
    ``k_s = k_m / k_eta``, the arm length, gravity 9.81 (RotorPy's), ``layout="x"``.

    Raises ``ValueError`` naming the key when the vehicle is not one neuroquad's ``X`` layout
    describes (not four rotors at one arm length on the diagonals in RotorPy's order, other
    spin directions, products of inertia, a minimum rotor speed)."""
    a = _airframe(quad_params)
    return Params(ts_s=float(ts_s), **a)


def scenario_from_rotorpy(quad_params: Mapping[str, Any], ts_s: float) -> str:
    """A scenario (TOML text) whose ``[airframe]`` is RotorPy's vehicle at ``ts_s`` and whose
    ``[actuators]`` is its motor lag ``tau_m``: what :class:`neuroquad.Controller` takes as
    ``config`` so the controller believes RotorPy's airframe and motors. (RotorPy lags the
    rotor speed; for small changes the thrust, ``k_eta w**2``, has the same time constant.)"""
    a = _airframe(quad_params)
    inertia = ", ".join(repr(v) for v in a["inertia_kg_m2"])
    lines = [
        'name = "rotorpy"',
        "duration_s = 10.0",
        "settle_s = 0.0",
        "[airframe]",
        f'layout = "{a["layout"]}"',
        f"mass_kg = {a['mass_kg']!r}",
        f"inertia_kg_m2 = [{inertia}]",
        f"thrust_max_n = {a['thrust_max_n']!r}",
        f"k_s_m = {a['k_s_m']!r}",
        f"arm_m = {a['arm_m']!r}",
        f"rotor_height_m = {a['rotor_height_m']!r}",
        f"gravity_m_s2 = {a['gravity_m_s2']!r}",
        f"ts_s = {float(ts_s)!r}",
        "[actuators]",
        f"time_constant_s = {float(quad_params.get('tau_m', 0.0))!r}",
        "delay_steps = 0",
        "[trajectory.path]",
        'kind = "hover"',
        "position_m = [0.0, 0.0, 1.0]",
    ]
    return "\n".join(lines) + "\n"


def _euler_321(q: np.ndarray) -> np.ndarray:
    """3-2-1 Euler angles (roll, pitch, yaw) of the scalar-last unit quaternion ``q``."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def _rotation(q: np.ndarray) -> np.ndarray:
    """The body-to-world rotation matrix of the scalar-last quaternion ``q``."""
    x, y, z, w = (float(v) for v in q)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def _unwrap(angle: float, previous: Optional[float]) -> float:
    """``angle`` moved by whole turns to lie within half a turn of ``previous``."""
    if previous is None:
        return angle
    return angle + 2.0 * math.pi * round((previous - angle) / (2.0 * math.pi))


def state_from_rotorpy(state: Mapping[str, Any], previous_yaw: Optional[float] = None) -> np.ndarray:
    """neuroquad's state (12,) (``STATE_NAMES`` order) of RotorPy's ``state`` dict: the Euler
    angles of ``q`` (3-2-1, rad; yaw unwrapped to within half a turn of ``previous_yaw``, the
    last state's ``[2]``, when given), the body rates ``w``, the position ``x`` and the
    velocity ``v`` turned into the body frame."""
    q = np.asarray(state["q"], dtype=float)
    eul = _euler_321(q)
    eul[2] = _unwrap(float(eul[2]), previous_yaw)
    r = _rotation(q)
    v_body = r.T @ np.asarray(state["v"], dtype=float)
    return np.concatenate(
        [eul, np.asarray(state["w"], dtype=float), np.asarray(state["x"], dtype=float), v_body]
    )


def reference_from_rotorpy(trajectory: Any, t: float, ts_s: float) -> np.ndarray:
    """neuroquad's reference window (3, 11) (rows ``k, k+1, k+2``, columns
    ``REFERENCE_FIELDS``: position, velocity, acceleration, yaw, yaw rate) from a RotorPy
    trajectory's flat outputs ``trajectory.update(t)`` at ``t``, ``t + ts_s``, ``t + 2 ts_s``."""
    rows = []
    for i in range(3):
        f = trajectory.update(t + i * ts_s)
        rows.append(
            np.concatenate(
                [
                    np.asarray(f["x"], dtype=float),
                    np.asarray(f["x_dot"], dtype=float),
                    np.asarray(f["x_ddot"], dtype=float),
                    [float(f.get("yaw", 0.0)), float(f.get("yaw_dot", 0.0))],
                ]
            )
        )
    return np.array(rows)


def thrusts_to_rotorpy(thrusts: np.ndarray) -> np.ndarray:
    """neuroquad's ``X`` rotor thrusts ``[T1, T2, T3, T4]`` (N) in RotorPy's rotor order
    ``[r1, r2, r3, r4]`` (:data:`ROTOR_ORDER`), for ``cmd_motor_thrusts``."""
    return np.asarray(thrusts, dtype=float)[ROTOR_ORDER]


class RotorPyController:
    """A built-in neuroquad controller with RotorPy's controller interface:
    ``update(t, state, trajectory) -> {"cmd_motor_thrusts": (4,)}`` for a ``Multirotor``
    built with ``control_abstraction="cmd_motor_thrusts"``, stepped every ``ts_s``.

    ``name``: one of ``neuroquad.CONTROLLERS``; ``quad_params``: RotorPy's vehicle (the
    controller believes it and its motor lag, :func:`scenario_from_rotorpy`; its gains, moment
    budget and tilt limit are derived from it); ``ts_s``: the control period. It keeps what
    the interface leaves out: the yaw it unwraps from, and ``applied``, the command it sent
    last period (hover before the first), which every kind reads as that.

    ``update`` takes the trajectory object (not one flat output): the controllers look two
    periods ahead."""

    def __init__(self, name: str, quad_params: Mapping[str, Any], ts_s: float, seed: int = 0):
        self.ts_s = float(ts_s)
        self.params = params_from_rotorpy(quad_params, self.ts_s)
        self.controller = Controller(
            name, config=scenario_from_rotorpy(quad_params, self.ts_s), seed=seed
        )
        self.reset()

    def reset(self) -> None:
        """Start again: the controller as new, hover thrust applied, no yaw history."""
        self.controller.reset()
        self.applied = np.full(4, self.params.hover_thrust)
        self._yaw: Optional[float] = None

    def update(self, t: float, state: Mapping[str, Any], trajectory: Any) -> Dict[str, np.ndarray]:
        """The command for ``[t, t + ts_s)``: ``{"cmd_motor_thrusts": thrusts}`` in RotorPy's
        rotor order (and ``"neuroquad_thrusts"``, neuroquad's order)."""
        x = state_from_rotorpy(state, self._yaw)
        self._yaw = float(x[2])
        r = reference_from_rotorpy(trajectory, t, self.ts_s)
        thrusts = np.asarray(self.controller.step(x, r, self.applied), dtype=float)
        self.applied = thrusts
        return {"cmd_motor_thrusts": thrusts_to_rotorpy(thrusts), "neuroquad_thrusts": thrusts}
