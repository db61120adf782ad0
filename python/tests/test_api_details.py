"""The details a user meets: IMU samples reach Python controllers and the batch, copies and
pickles save and restore what they can, bad seeds and missing extras name the problem."""

import copy
import pickle
import subprocess
import sys

import numpy as np
import pytest

import neuroquad

REAL = "circle_wind_real"


def test_a_python_controller_in_run_gets_the_periods_imu_samples():
    seen = []
    inner = neuroquad.Controller("se3-tuned", config=REAL)

    def ctrl(obs):
        seen.append(obs.imu["samples"].shape[0])
        return inner.step(obs.state, obs.reference, obs.applied, imu=obs.imu)

    r = neuroquad.run(REAL, controller=ctrl, set={"duration_s": 1.0, "settle_s": 0.0})
    assert r.completed and len(seen) == 50
    # After the first period every observation holds that period's samples (ten at 500 Hz).
    assert min(seen[1:]) > 0, seen[:5]
    # And the thrusts are the built-in's own run's, bit for bit: the same measurements.
    own = neuroquad.run(REAL, controller="se3-tuned", set={"duration_s": 1.0, "settle_s": 0.0})
    for c in ("ctrl_T1", "ctrl_T4"):
        np.testing.assert_array_equal(r.timeseries[c], own.timeseries[c])


def test_the_batch_takes_one_imu_dict_per_vehicle_and_matches_single_controllers():
    sim = neuroquad.Sim(REAL)
    obs = sim.reset()
    batch = neuroquad.ControllerBatch("indi", 2, config=REAL)
    singles = [neuroquad.Controller("indi", config=REAL) for _ in range(2)]
    for _ in range(30):
        states = np.stack([obs.state, obs.state])
        refs = np.stack([obs.reference, obs.reference])
        applied = np.stack([obs.applied, obs.applied])
        out = batch.step(states, refs, applied, imu=[obs.imu, None])
        want = [singles[0].step(obs.state, obs.reference, obs.applied, imu=obs.imu),
                singles[1].step(obs.state, obs.reference, obs.applied, imu=None)]
        np.testing.assert_array_equal(out, np.stack(want))
        obs = sim.step(out[0])
    assert not np.array_equal(out[0], out[1]), "the measurements change indi's command"
    with pytest.raises(ValueError, match="imu: expected 2 entries"):
        batch.step(states, refs, applied, imu=[obs.imu])
    with pytest.raises(TypeError, match="imu: expected a sequence of 2 dicts"):
        batch.step(states, refs, applied, imu=obs.imu)
    with pytest.raises(ValueError, match=r"imu\[1\]\['samples'\]"):
        bad = dict(obs.imu, samples=np.full((1, 7), np.nan))
        batch.step(states, refs, applied, imu=[obs.imu, bad])


def test_a_copied_sim_or_env_flies_what_the_original_would():
    sim = neuroquad.Sim(REAL, seed=3)
    sim.reset(seed=3)
    for _ in range(40):
        sim.step([sim.hover_thrust] * 4)
    saved = copy.copy(sim)
    deep = copy.deepcopy(sim)
    a = [sim.step([sim.hover_thrust * 1.01] * 4).state for _ in range(30)]
    b = [saved.step([saved.hover_thrust * 1.01] * 4).state for _ in range(30)]
    c = [deep.step([deep.hover_thrust * 1.01] * 4).state for _ in range(30)]
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)
    with pytest.raises(TypeError, match=r"Sim cannot be pickled.*copy.copy\(sim\)"):
        pickle.dumps(sim)

    env = neuroquad.Env()
    env.reset(seed=1)
    env.step(np.zeros(4, np.float32))
    twin = copy.copy(env)
    x = [env.step(np.full(4, 0.1, np.float32))[0] for _ in range(20)]
    y = [twin.step(np.full(4, 0.1, np.float32))[0] for _ in range(20)]
    np.testing.assert_array_equal(x, y)
    with pytest.raises(TypeError, match="Env cannot be pickled"):
        pickle.dumps(env)


def test_an_observation_pickles_bit_for_bit_and_a_result_copies():
    sim = neuroquad.Sim(REAL)
    sim.reset()
    obs = sim.step([sim.hover_thrust] * 4)
    back = pickle.loads(pickle.dumps(obs))
    for field in ("state", "reference", "applied"):
        np.testing.assert_array_equal(getattr(back, field), getattr(obs, field))
    assert (back.k, back.t) == (obs.k, obs.t)
    np.testing.assert_array_equal(back.imu["samples"], obs.imu["samples"])
    np.testing.assert_array_equal(back.imu["fix"]["position"], obs.imu["fix"]["position"])
    np.testing.assert_array_equal(back.imu["bias"]["gyro"], obs.imu["bias"]["gyro"])
    assert copy.deepcopy(obs) is obs
    r = neuroquad.run("circle_wind", controller="se3", set={"duration_s": 0.2, "settle_s": 0.0})
    assert copy.copy(r) is r and copy.deepcopy(r) is r
    with pytest.raises(TypeError, match=r"Result cannot be pickled; Result.write\(dir\)"):
        pickle.dumps(r)


def test_a_negative_seed_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match=r"seed: must lie in \[0, 2\^64 - 1\] \(got -1\)"):
        neuroquad.Sim("circle_wind", seed=-1)
    with pytest.raises(ValueError, match=r"seed: must lie in \[0, 2\^64 - 1\]"):
        neuroquad.Sim("circle_wind", seed=2**64)


def _without(module, code, cwd):
    """Run `code` in a fresh interpreter where `module` cannot be imported (from `cwd`: inside
    python/ the sources would shadow the installed module)."""
    prog = f"import sys; sys.modules[{module!r}] = None\n{code}"
    return subprocess.run([sys.executable, "-c", prog], capture_output=True, text=True, cwd=cwd)


def test_missing_extras_name_the_extra(tmp_path):
    out = _without("pandas", "import neuroquad\n"
                   "r = neuroquad.run('circle_wind', controller='se3', set={'duration_s': 0.1, 'settle_s': 0.0})\n"
                   "r.to_pandas()", tmp_path)
    assert out.returncode != 0 and 'pip install "neuroquad[pandas]"' in out.stderr, out.stderr
    out = _without("gymnasium", "import neuroquad.gym", tmp_path)
    assert out.returncode != 0 and 'pip install "neuroquad[gym]"' in out.stderr, out.stderr
