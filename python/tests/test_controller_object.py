"""The built-in controllers as objects: on a run's states they command the run's thrusts, bit
for bit; the batched form matches one controller per vehicle; bad input names its argument."""

import math

import numpy as np
import pytest

import neuroquad

CIRCLE = "circle_wind"
CTRL_THRUSTS = ["ctrl_T1", "ctrl_T2", "ctrl_T3", "ctrl_T4"]


def fly_with(controller, scenario=CIRCLE, seed=None, steps=None, imu=True):
    """Fly `scenario` through a Sim loop with `controller` (given the period's measurements
    when `imu`); the commanded thrusts per step."""
    sim = neuroquad.Sim(scenario, seed=seed)
    obs = sim.reset()
    out = []
    while sim.running and (steps is None or len(out) < steps):
        t = controller.step(obs.state, obs.reference, obs.applied, imu=obs.imu if imu else None)
        out.append(t)
        obs = sim.step(t)
    return np.array(out), sim


@pytest.mark.parametrize("name", ["se3-tuned", "neural-smc", "neural-smc-vehicle"])
def test_stepped_on_a_runs_states_it_commands_the_runs_thrusts_bit_for_bit(name):
    run = neuroquad.run(CIRCLE, controller=name)
    assert run.completed
    mine, sim = fly_with(neuroquad.Controller(name, config=CIRCLE))
    assert sim.status == "completed" and len(mine) == len(run.timeseries["t"])
    recorded = np.column_stack([run.timeseries[c] for c in CTRL_THRUSTS])
    assert np.array_equal(mine, recorded)
    # The same flight: the same score.
    assert sim.metrics()["pos_rmse_m"] == run.summary["pos_rmse_m"]


@pytest.mark.parametrize("name", ["se3-tuned", "neural-smc-vehicle", "indi"])
def test_on_the_real_vehicle_it_believes_the_scenarios_model_and_actuators(name):
    # circle_wind_real: a controller model 10 % light, 50 ms motors, one period of delay, the
    # state from the EKF, simulated IMU and mocap. The first 1000 steps (20 s) through a Sim
    # loop are the run's; indi and neural-smc-vehicle's IMU-disturbance option read the
    # period's IMU samples and the EKF's bias estimate, given as `imu=obs.imu`.
    scenario = "circle_wind_real"
    run = neuroquad.run(scenario, controller=name, set={"duration_s": 20})
    mine, _ = fly_with(neuroquad.Controller(name, config=scenario), scenario=scenario, steps=1000)
    recorded = np.column_stack([run.timeseries[c] for c in CTRL_THRUSTS])
    assert len(recorded) == 1000 and np.array_equal(mine, recorded)
    # Not by accident: believing Table II instead of the light model gives other thrusts.
    plain, _ = fly_with(
        neuroquad.Controller(name, config=scenario, params=neuroquad.Params()), scenario=scenario, steps=1000
    )
    assert not np.array_equal(plain, recorded)
    # The measurements are read: without them indi and the IMU-disturbance option fly another
    # flight; se3-tuned ignores them.
    blind, _ = fly_with(neuroquad.Controller(name, config=scenario), scenario=scenario, steps=1000, imu=False)
    assert np.array_equal(blind, recorded) == (name == "se3-tuned")


def test_the_seed_is_the_runs_seed():
    # neural-smc draws its initial RHONN weights from the run seed: another seed, another
    # controller, and the one of the run with that seed.
    run = neuroquad.run(CIRCLE, controller="neural-smc", seed=11)
    recorded = np.column_stack([run.timeseries[c] for c in CTRL_THRUSTS])[:200]
    same, _ = fly_with(neuroquad.Controller("neural-smc", config=CIRCLE, seed=11), seed=11, steps=200)
    other, _ = fly_with(neuroquad.Controller("neural-smc", config=CIRCLE, seed=12), seed=11, steps=200)
    assert np.array_equal(same, recorded)
    assert not np.array_equal(other, recorded)


def test_reset_starts_again_as_new():
    c = neuroquad.Controller("neural-smc-vehicle", config=CIRCLE)
    first, _ = fly_with(c, steps=300)
    c.reset()
    again, _ = fly_with(c, steps=300)
    assert np.array_equal(first, again)


def hover_inputs(p, n=1):
    ref = np.zeros((3, 11))
    ref[:, 2] = 1.0
    state = np.zeros(12)
    state[8] = 1.0
    applied = np.full(4, p.hover_thrust)
    return state, ref, applied


def test_at_hover_on_its_reference_every_kind_holds_the_hover_thrust():
    p = neuroquad.Params()
    state, ref, applied = hover_inputs(p)
    for name in ["se3", "se3-tuned", "nominal-smc"]:
        t = neuroquad.Controller(name).step(state, ref, applied)
        assert t.shape == (4,)
        np.testing.assert_allclose(t, p.hover_thrust, rtol=1e-9, err_msg=name)


def test_a_kind_that_models_the_motors_warns_when_built_without_a_scenario():
    import warnings

    for name in ["se3-tuned", "indi", "neural-smc-vehicle"]:
        with pytest.warns(UserWarning, match=r"believes ideal motors.*\[controller\.model\]"):
            neuroquad.Controller(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        neuroquad.Controller("se3")
        neuroquad.Controller("neural-smc")
        neuroquad.Controller("se3-tuned", config=CIRCLE)
        neuroquad.ControllerBatch("neural-smc-vehicle", 2, config=CIRCLE)


def test_a_position_only_reference_is_the_full_window_with_zero_derivatives():
    state = np.zeros(12)
    state[6] = 0.2
    full = np.zeros((3, 11))
    full[:, 2] = 1.0
    full[:, 9] = 0.3
    short = full[:, [0, 1, 2, 9]]
    a = neuroquad.Controller("se3-tuned").step(state, full, np.full(4, 3.5))
    b = neuroquad.Controller("se3-tuned").step(state, short, np.full(4, 3.5))
    assert np.array_equal(a, b)
    # Any memory layout is read in index order: a Fortran-ordered window and a strided view.
    c = neuroquad.Controller("se3-tuned").step(state, np.asfortranarray(full), np.full(4, 3.5))
    wide = np.zeros((3, 22))
    wide[:, ::2] = full
    d = neuroquad.Controller("se3-tuned").step(state, wide[:, ::2], np.full(4, 3.5))
    assert np.array_equal(a, c) and np.array_equal(a, d)


def test_the_batch_is_one_controller_per_vehicle():
    n = 5
    sims = [neuroquad.Sim(CIRCLE, seed=s) for s in range(n)]
    obs = [s.reset() for s in sims]
    batch = neuroquad.ControllerBatch("neural-smc", n, config=CIRCLE, seed=list(range(n)))
    singles = [neuroquad.Controller("neural-smc", config=CIRCLE, seed=s) for s in range(n)]
    assert len(batch) == n and batch.seeds == list(range(n))
    for _ in range(100):
        out = batch.step(
            np.stack([o.state for o in obs]),
            np.stack([o.reference for o in obs]),
            np.stack([o.applied for o in obs]),
        )
        assert out.shape == (n, 4)
        for i in range(n):
            assert np.array_equal(out[i], singles[i].step(obs[i].state, obs[i].reference, obs[i].applied))
        obs = [s.step(out[i]) for i, s in enumerate(sims)]
    # Many vehicles (several threads): each row is still its own controller's.
    n = 300
    sim = neuroquad.Sim(CIRCLE)
    o = sim.reset()
    rng = np.random.default_rng(3)
    states = np.tile(o.state, (n, 1)) + rng.normal(0, 0.05, (n, 12))
    refs = np.tile(o.reference, (n, 1, 1))
    applied = np.tile(o.applied, (n, 1))
    many = neuroquad.ControllerBatch("neural-smc-vehicle", n, config=CIRCLE)
    ones = [neuroquad.Controller("neural-smc-vehicle", config=CIRCLE) for _ in range(n)]
    for _ in range(3):
        out = many.step(states, refs, applied)
        assert np.array_equal(out, np.array([c.step(states[i], refs[i], applied[i]) for i, c in enumerate(ones)]))
        applied = out
    batch.reset()
    assert np.array_equal(
        batch.step(np.stack([s.reset().state for s in sims]), np.stack([s.observation().reference for s in sims]), np.stack([s.observation().applied for s in sims]))[0],
        neuroquad.Controller("neural-smc", config=CIRCLE, seed=0).step(sims[0].observation().state, sims[0].observation().reference, sims[0].observation().applied),
    )


def test_params_from_a_scenario_and_by_hand():
    p = neuroquad.Params.from_scenario(CIRCLE)
    assert p == neuroquad.Params()  # circle_wind believes Table II
    assert p.mass_kg == 1.4 and math.isclose(p.hover_thrust, 1.4 * p.gravity_m_s2 / 4)
    q = neuroquad.Params(mass_kg=1.6, ts_s=0.01)
    assert q.mass_kg == 1.6 and q.ts_s == 0.01 and q != p
    assert neuroquad.Params(**q.to_dict()) == q
    heavy = neuroquad.Params.from_scenario(CIRCLE, set={"controller.model.mass_kg": 1.6})
    assert heavy.mass_kg == 1.6
    # Believing a heavier vehicle, se3-tuned asks for more thrust at hover.
    state, ref, applied = hover_inputs(p)
    light = neuroquad.Controller("se3-tuned", params=p).step(state, ref, applied).sum()
    more = neuroquad.Controller("se3-tuned", params=q).step(state, ref, applied).sum()
    assert more > light


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"mass_kg": -1.0}, "mass_kg"),
        ({"mass_kg": float("nan")}, "mass_kg"),
        ({"inertia_kg_m2": [0.03, 0.03]}, "inertia_kg_m2"),
        ({"inertia_kg_m2": [0.03, -1, 0.04]}, "inertia_kg_m2[1]"),
        ({"thrust_max_n": 1.0}, "thrust_max_n"),
        ({"wheels": 4}, "wheels"),
    ],
)
def test_bad_params_are_refused_naming_the_key(kwargs, key):
    with pytest.raises((ValueError, TypeError), match=key.replace("[", r"\[")):
        neuroquad.Params(**kwargs)


def test_bad_input_names_the_argument():
    c = neuroquad.Controller("se3-tuned")
    state, ref, applied = hover_inputs(neuroquad.Params())
    nan_state = state.copy()
    nan_state[3] = np.nan
    nan_ref = ref.copy()
    nan_ref[1, 9] = np.inf
    cases = [
        ((np.zeros(11), ref, applied), ValueError, r"state: expected shape \(12,\)"),
        ((nan_state, ref, applied), ValueError, r"state: component 3 \(`p`\) is not finite"),
        ((state, np.zeros((3, 5)), applied), ValueError, r"reference: expected shape \(3, 11\)"),
        ((state, nan_ref, applied), ValueError, "reference: row 1 `yaw` is not finite"),
        ((state, ref, np.zeros(3)), ValueError, r"applied: expected shape \(4,\)"),
        ((state, ref, [1, 2, float("nan"), 4]), ValueError, "applied: thrust T3 is not finite"),
        ((state, ref, "four"), (ValueError, TypeError), "applied"),
        ((state, ref, np.ones(4) * 1j), TypeError, "applied: expected real numbers"),
    ]
    for args, exc, msg in cases:
        with pytest.raises(exc, match=msg):
            c.step(*args)
    with pytest.raises(TypeError, match="imu: expected a dict"):
        c.step(state, ref, applied, imu=np.zeros(6))
    tilted = state.copy()
    tilted[1] = math.pi / 2
    with pytest.raises(ValueError, match="state: pitch"):
        c.step(tilted, ref, applied)
    with pytest.raises(ValueError, match="name: unknown controller `pid`"):
        neuroquad.Controller("pid")
    with pytest.raises(TypeError, match="name"):
        neuroquad.Controller(3)
    with pytest.raises(TypeError, match="params"):
        neuroquad.Controller("se3", params={"mass_kg": 1.0})
    with pytest.raises(ValueError, match="seed"):
        neuroquad.Controller("se3", seed=-1)
    with pytest.raises(neuroquad.ScenarioError):
        neuroquad.Controller("se3", config="no_such_scenario")
    with pytest.raises(ValueError, match="set"):
        neuroquad.Controller("se3", set={"controller.model.mass_kg": 1.6})
    b = neuroquad.ControllerBatch("se3-tuned", 3)
    states = np.tile(state, (3, 1))
    states[2, 0] = np.nan
    with pytest.raises(ValueError, match=r"states\[2\]: component 0 \(`phi`\) is not finite"):
        b.step(states, np.tile(ref, (3, 1, 1)), np.tile(applied, (3, 1)))
    with pytest.raises(ValueError, match=r"states: expected shape \(3, 12\)"):
        b.step(np.zeros((2, 12)), np.tile(ref, (3, 1, 1)), np.tile(applied, (3, 1)))
    with pytest.raises(ValueError, match=r"references: expected shape \(3, 3, 11\)"):
        b.step(np.tile(state, (3, 1)), np.tile(ref, (2, 1, 1)), np.tile(applied, (3, 1)))
    for num in [0, neuroquad.MAX_ENVS + 1]:
        with pytest.raises(ValueError, match="num"):
            neuroquad.ControllerBatch("se3", num)
    with pytest.raises(ValueError, match="seed: expected 3 seeds"):
        neuroquad.ControllerBatch("se3", 3, seed=[1, 2])
    with pytest.raises(ValueError, match=r"seed\[1\]"):
        neuroquad.ControllerBatch("se3", 3, seed=[1, -2, 3])


def test_the_observation_carries_the_periods_imu_samples_fix_and_bias():
    sim = neuroquad.Sim("circle_wind_real")
    sim.reset()
    obs = sim.step(np.full(4, sim.hover_thrust))
    imu = obs.imu
    n = imu["samples"].shape[0]
    assert imu["samples"].shape == (n, len(neuroquad.IMU_SAMPLE_FIELDS)) and 0 < n <= neuroquad.MAX_IMU_SAMPLES
    # Sampled within the period just flown, oldest first.
    t = imu["samples"][:, 0]
    assert np.all(np.diff(t) > 0) and t[-1] <= obs.t + 1e-12 and t[0] > obs.t - sim.ts - 1e-12
    assert imu["bias"] is not None and imu["bias"]["gyro"].shape == (3,)
    # Without sensors: no sample, no fix, no bias.
    ideal = neuroquad.Sim(CIRCLE).reset().imu
    assert ideal["samples"].shape == (0, 7) and ideal["fix"] is None and ideal["bias"] is None


def test_bad_imu_raises_naming_it():
    sim = neuroquad.Sim("circle_wind_real")
    obs = sim.reset()
    for _ in range(3):
        obs = sim.step(obs.applied)
    good = obs.imu
    c = neuroquad.Controller("indi", config="circle_wind_real")
    args = (obs.state, obs.reference, obs.applied)
    c.step(*args, imu=good)
    c.step(*args, imu=None)

    def with_(**kw):
        d = dict(good)
        d.update(kw)
        return d

    many = np.zeros((neuroquad.MAX_IMU_SAMPLES + 1, 7))
    many[:, 0] = np.arange(len(many))
    nan = good["samples"].copy()
    nan[0, 4] = np.nan
    fix = good["fix"] if good["fix"] is not None else {"position": np.zeros(3), "attitude": None, "age_s": 0.0, "new": True}
    cases = [
        (with_(samples=many), ValueError, r"imu\['samples'\]: at most 64 samples a period, got 65"),
        (with_(samples=nan), ValueError, r"imu\['samples'\]: element 4 is not finite"),
        (with_(samples=np.zeros((2, 6))), ValueError, r"imu\['samples'\]: expected shape \(n, 7\)"),
        (with_(samples=np.zeros((2, 7)) * 1j), TypeError, r"imu\['samples'\]: expected real numbers"),
        (with_(extra=1), ValueError, 'imu: unknown key "extra"'),
        ({"samples": good["samples"]}, ValueError, 'imu: missing key "fix"'),
        (with_(bias={"gyro": np.zeros(3), "accel": [0, np.inf, 0]}), ValueError, r"imu\['bias'\]\['accel'\]: element 1"),
        (with_(fix={**fix, "age_s": -1.0}), ValueError, r"imu\['fix'\]\['age_s'\]: must be finite and not negative"),
        (with_(fix={**fix, "attitude": np.array([2.0, 0, 0, 0])}), ValueError, r"imu\['fix'\]\['attitude'\]: expected a unit quaternion"),
        (with_(fix={**fix, "new": 1}), TypeError, r"imu\['fix'\]\['new'\]: expected a bool"),
    ]
    for imu, exc, msg in cases:
        with pytest.raises(exc, match=msg):
            c.step(*args, imu=imu)
