"""neuroquad's controllers in RotorPy's plant: the frame and rotor-order conversions of
``neuroquad.rotorpy`` (without RotorPy), and, with RotorPy installed, the CI subset of
``python/examples/rotorpy_compare.py`` against RotorPy's own ``SE3Control``."""

import importlib.util
import math
import pathlib
import sys

import numpy as np
import pytest

import neuroquad
from neuroquad.rotorpy import (
    ROTOR_ORDER,
    params_from_rotorpy,
    scenario_from_rotorpy,
    state_from_rotorpy,
    thrusts_to_rotorpy,
)

D = 0.043
H = D / math.sqrt(2.0)
#: RotorPy 3.0.0's crazyflie_params, the keys the conversions read.
CRAZYFLIE = {
    "mass": 0.03, "Ixx": 1.43e-5, "Iyy": 1.43e-5, "Izz": 2.89e-5,
    "Ixy": 0.0, "Iyz": 0.0, "Ixz": 0.0, "num_rotors": 4,
    "rotor_pos": {"r1": np.array([H, H, 0]), "r2": np.array([H, -H, 0]),
                  "r3": np.array([-H, -H, 0]), "r4": np.array([-H, H, 0])},
    "rotor_directions": np.array([1, -1, 1, -1]),
    "k_eta": 2.3e-08, "k_m": 7.8e-10, "tau_m": 0.072,
    "rotor_speed_min": 0, "rotor_speed_max": 2500,
}


def rotorpy_wrench(q, rotorpy_thrusts):
    """RotorPy's f_to_TM applied to thrusts in its rotor order: (thrust, roll, pitch, yaw)."""
    pos = [q["rotor_pos"][f"r{i}"] for i in range(1, 5)]
    k = q["k_m"] / q["k_eta"]
    t = np.asarray(rotorpy_thrusts)
    return np.array([
        t.sum(),
        sum(p[1] * f for p, f in zip(pos, t)),
        sum(-p[0] * f for p, f in zip(pos, t)),
        sum(k * d * f for d, f in zip(q["rotor_directions"], t)),
    ])


def test_the_rotor_order_makes_neuroquads_x_wrench_in_rotorpy():
    t = np.array([0.05, 0.06, 0.07, 0.09])
    got = rotorpy_wrench(CRAZYFLIE, thrusts_to_rotorpy(t))
    k_s = 7.8e-10 / 2.3e-8
    # neuroquad's X mixer (neuroquad_core::mixer): h (T1 - T2 + T3 - T4), h (-T1 + T2 + T3 - T4).
    want = np.array([t.sum(), H * (t[0] - t[1] + t[2] - t[3]), H * (-t[0] + t[1] + t[2] - t[3]),
                     k_s * (t[0] + t[1] - t[2] - t[3])])
    assert np.allclose(got, want, rtol=0, atol=1e-15)
    assert list(ROTOR_ORDER) == [0, 3, 1, 2]


def test_the_params_are_rotorpys_crazyflie():
    p = params_from_rotorpy(CRAZYFLIE, 0.01)
    assert p.layout == "x" and p.ts_s == 0.01
    assert p.thrust_max_n == pytest.approx(0.14375, rel=1e-12)
    assert p.k_s_m == pytest.approx(0.0339130434782608, rel=1e-12)
    assert p.arm_m == pytest.approx(D, rel=1e-9)
    # The built-in scenario holds the same numbers.
    b = neuroquad.Params.from_scenario("crazyflie")
    for key in ("mass_kg", "thrust_max_n", "k_s_m", "inertia_kg_m2"):
        assert getattr(b, key) == pytest.approx(getattr(p, key), rel=1e-9), key
    assert b.layout == "x"
    text = scenario_from_rotorpy(CRAZYFLIE, 0.002)
    assert "time_constant_s = 0.072" in text and 'layout = "x"' in text


def test_a_vehicle_neuroquad_cannot_describe_is_refused_by_its_key():
    bad = dict(CRAZYFLIE, rotor_directions=np.array([-1, 1, -1, 1]))
    with pytest.raises(ValueError, match="rotor_directions"):
        params_from_rotorpy(bad, 0.01)
    plus = dict(CRAZYFLIE, rotor_pos={"r1": np.array([D, 0, 0]), "r2": np.array([0, -D, 0]),
                                      "r3": np.array([-D, 0, 0]), "r4": np.array([0, D, 0])})
    with pytest.raises(ValueError, match="rotor_pos"):
        params_from_rotorpy(plus, 0.01)


def test_the_state_is_euler_321_and_body_velocity():
    # Yawed 90 deg (left), moving along world +x: body velocity along -b2.
    s = {"x": np.array([1.0, 2.0, 3.0]), "v": np.array([1.0, 0.0, 0.0]),
         "q": np.array([0.0, 0.0, math.sin(math.pi / 4), math.cos(math.pi / 4)]),
         "w": np.array([0.1, 0.2, 0.3])}
    x = state_from_rotorpy(s)
    assert np.allclose(x[:3], [0.0, 0.0, math.pi / 2])
    assert np.allclose(x[3:6], [0.1, 0.2, 0.3]) and np.allclose(x[6:9], [1, 2, 3])
    assert np.allclose(x[9:], [0.0, -1.0, 0.0])
    # Yaw unwrapped against the last one: three quarters of a turn further, not a quarter back.
    x = state_from_rotorpy(s, previous_yaw=2 * math.pi + 1.4)
    assert x[2] == pytest.approx(2 * math.pi + math.pi / 2)


def _example():
    path = pathlib.Path(__file__).resolve().parents[1] / "examples" / "rotorpy_compare.py"
    spec = importlib.util.spec_from_file_location("rotorpy_compare", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass looks its module up
    spec.loader.exec_module(mod)
    return mod


#: Where a controller completes but misses RotorPy's SE3Control, with the bound it is held
#: to (docs/src/results/rotorpy.md): the 0.5 m step in the 2 m/s wind, where the preset's
#: bounded velocity-error feedback takes the step slower than SE3Control (the page has both).
MISSES: dict = {
    ("neural-smc-vehicle", "step", "wind", 100): 0.150,
    ("neural-smc-vehicle", "step", "wind", 500): 0.153,
}


def test_in_rotorpys_crazyflie_neuroquad_tracks_at_or_below_rotorpys_se3():
    pytest.importorskip("rotorpy")
    ex = _example()
    for traj, wind, rate in ex.QUICK:
        theirs = ex.fly("rotorpy-se3", traj, wind, rate)
        assert theirs.completed, theirs
        for name in ("se3-tuned", "neural-smc-vehicle"):
            ours = ex.fly(name, traj, wind, rate)
            assert ours.completed, ours
            bound = MISSES.get((name, traj, wind, rate), theirs.rmse_m)
            assert ours.rmse_m <= bound, (ours, theirs)
