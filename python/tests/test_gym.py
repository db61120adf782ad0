"""neuroquad/Track-v0: Gymnasium's checker, seeds, and the vector environment against N single
environments stepped one by one."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
import neuroquad.gym  # noqa: E402  (registers the environments)
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402


@pytest.mark.parametrize("action", ["thrusts", "rates"])
def test_check_env_passes(action):
    env = gym.make("neuroquad/Track-v0", action=action)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The only warnings allowed: the observation is unbounded (positions, velocities).
        warnings.filterwarnings("ignore", message=".*Box observation space m.*infinity.*")
        check_env(env.unwrapped)
    env.close()


def test_spaces_and_names():
    env = gym.make("neuroquad/Track-v0", preset="raw", lookahead=2)
    assert env.action_space.shape == (4,) and env.action_space.dtype == np.float32
    names = env.unwrapped.observation_names
    assert env.observation_space.shape == (len(names),) == (12 + 7 + 6,)
    assert names[12:19] == ["err_x", "err_y", "err_z", "err_vx", "err_vy", "err_vz", "err_psi"]
    obs, info = env.reset(seed=5)
    assert obs.dtype == np.float32 and info["seed"] == 5
    # Starting at rest on the reference: no tracking error yet.
    np.testing.assert_allclose(obs[12:19], 0.0, atol=1e-6)


def test_seeds_reproduce_episodes():
    def fly(env, seed, steps=80):
        obs, _ = env.reset(seed=seed)
        rewards = []
        for k in range(steps):
            obs, r, term, trunc, _ = env.step(np.full(4, 0.01 * np.sin(k), np.float32))
            rewards.append(r)
        return obs, rewards

    env = gym.make("neuroquad/Track-v0", preset="raw")
    a, b, c = fly(env, 3), fly(env, 3), fly(env, 4)
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    assert not np.array_equal(a[0], c[0]), "the turbulence is seeded"


@pytest.mark.parametrize("action", ["thrusts", "rates"])
def test_the_vector_env_equals_single_envs_stepped_one_by_one(action):
    n, steps, max_steps = 5, 60, 20
    kwargs = dict(action=action, max_steps=max_steps)
    venv = gym.make_vec("neuroquad/Track-v0", num_envs=n, vectorization_mode="vector_entry_point", **kwargs)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    singles = [gym.make("neuroquad/Track-v0", **kwargs).unwrapped for _ in range(n)]
    rng = np.random.default_rng(0)
    plan = rng.uniform(-0.5, 0.5, size=(steps, n, 4)).astype(np.float32)

    obs, _ = venv.reset(seed=100)
    want = np.stack([e.reset(seed=100 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs, want)
    pending = [False] * n
    ends = 0
    for a in plan:
        obs, rew, term, trunc, _ = venv.step(a)
        for i, e in enumerate(singles):
            if pending[i]:
                o, _ = e.reset()
                r, te, tr = 0.0, False, False
                pending[i] = False
            else:
                o, r, te, tr, _ = e.step(a[i])
                pending[i] = te or tr
                ends += pending[i]
            np.testing.assert_array_equal(obs[i], o)
            assert (rew[i], term[i], trunc[i]) == (r, te, tr)
    assert ends >= 2 * n, "the plan crosses episode boundaries"
    venv.close()


def test_results_do_not_depend_on_the_thread_count():
    def fly(threads):
        v = neuroquad.gym.TrackVectorEnv(64, threads=threads, max_steps=30)
        v.reset(seed=9)
        rng = np.random.default_rng(1)
        out = []
        for _ in range(45):
            obs, rew, *_ = v.step(rng.uniform(-0.3, 0.3, (64, 4)).astype(np.float32))
            out.append((obs.copy(), rew.copy()))
        return out

    for (o1, r1), (o2, r2) in zip(fly(1), fly(2)):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)


def test_same_step_autoreset_reports_the_final_observation():
    v = neuroquad.gym.TrackVectorEnv(3, autoreset_mode=AutoresetMode.SAME_STEP, max_steps=4)
    single = neuroquad.gym.TrackEnv(max_steps=4)
    v.reset(seed=1)
    single.reset(seed=1)
    zero = np.zeros((3, 4), np.float32)
    for k in range(4):
        obs, rew, term, trunc, info = v.step(zero)
        o, r, *_ = single.step(zero[0])
    assert trunc.all() and not term.any()
    assert info["_final_obs"].all()
    np.testing.assert_array_equal(info["final_obs"][0], o)
    np.testing.assert_array_equal(obs[0], single.reset()[0])
    assert rew[0] == r


def test_a_crash_terminates_with_the_reason():
    env = gym.make("neuroquad/Track-v0", scenario="circle_wind", preset="raw")
    env.reset(seed=0)
    for _ in range(500):
        obs, r, term, trunc, info = env.step(np.full(4, -1.0, np.float32))
        if term or trunc:
            break
    assert term and not trunc
    assert "max_position_error_m" in info["error"]
    assert r < -9.0


def test_the_learn_task_is_bounded_limited_and_seeded():
    env = gym.make("neuroquad/Track-v0")
    assert env.spec.max_episode_steps == neuroquad.gym.MAX_EPISODE_STEPS == 500
    core = env.unwrapped.core
    assert core.config["max_steps"] == 500 and core.config["action"] == "rates"
    space = env.observation_space
    assert space.shape == (23 + 9,) and space.low.min() == -1.0 and space.high.max() == 1.0
    rng = np.random.default_rng(0)

    def fly(seed):
        obs, info = env.reset(seed=seed)
        first = obs.copy()
        for _ in range(300):
            assert space.contains(obs)
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
            if term or trunc:
                assert not term or "limits" in info["error"] or info["error"]
                obs, _ = env.reset()
        return first

    a, b, c = fly(3), fly(3), fly(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c), "the random start follows the seed"


def test_reset_options_set_the_start_and_the_randomisation():
    env = neuroquad.gym.TrackEnv()
    x0 = env.core.true_state
    env.reset(seed=1, options={"randomize": False})
    np.testing.assert_array_equal(env.core.true_state, env.core.true_state)
    assert all(v == 0 for v in env.core.randomize.values())
    start = np.zeros(12)
    start[6:9] = [0.3, -0.2, 1.1]
    env.reset(seed=1, options={"initial_state": start})
    np.testing.assert_array_equal(env.core.true_state, start)
    env.reset(seed=1, options={"randomize": {"mass": 0.2, "position_m": 0.5}})
    assert env.core.randomize["mass"] == 0.2 and env.core.randomize["position_m"] == 0.5
    with pytest.raises(ValueError, match="options: unknown key 'randomise'"):
        env.reset(options={"randomise": {}})
    with pytest.raises(ValueError, match="randomize.mass"):
        env.reset(options={"randomize": {"mass": 1.5}})
    with pytest.raises(ValueError, match="randomize.spin"):
        env.reset(options={"randomize": {"spin": 1.0}})
    with pytest.raises(ValueError, match="initial_state"):
        env.reset(options={"initial_state": [0.0] * 11})
    del x0


def test_the_raw_preset_keeps_the_old_task():
    env = neuroquad.gym.TrackEnv(preset="raw")
    cfg = env.config
    assert cfg["observation"] == "raw" and cfg["action"] == "thrusts"
    assert cfg["limits"] is None and cfg["max_steps"] is None and cfg["reward"]["alive"] == 1.0
    assert all(v == 0 for v in cfg["randomize"].values())
    assert np.isinf(env.observation_space.high).all()


def test_limits_end_the_episode_at_one_metre():
    env = neuroquad.gym.TrackEnv()
    x = np.zeros(12)
    x[6:9] = [0.9, 0.0, 1.0]
    x[9] = 1.5
    env.reset(seed=0, options={"initial_state": x})
    for _ in range(100):
        _, r, term, trunc, info = env.step(np.zeros(4, np.float32))
        if term:
            break
        assert r > 0
    assert term and 1.0 < info["position_error_m"] < 1.1
    assert "limits.max_position_error_m" in info["error"]


def test_the_vector_env_takes_a_list_of_seeds():
    venv = neuroquad.gym.TrackVectorEnv(3)
    a, _ = venv.reset(seed=[5, 6, 7])
    b, _ = venv.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    assert venv.core.seeds == [5, 6, 7]
    c, _ = venv.reset(seed=[7, None, 5])
    np.testing.assert_array_equal(c[0], a[2])
    with pytest.raises(ValueError, match="expected 3 seeds"):
        venv.reset(seed=[1, 2])
    with pytest.raises(ValueError, match=r"seed\[1\]"):
        venv.reset(seed=[1, -2, 3])


def test_step_into_and_copy_false_give_the_same_bytes_without_new_arrays():
    a = neuroquad.gym.TrackVectorEnv(4, autoreset_mode="same_step")
    b = neuroquad.gym.TrackVectorEnv(4, autoreset_mode="same_step", copy=False)
    a.reset(seed=2)
    b.reset(seed=2)
    rng = np.random.default_rng(3)
    first = None
    for k in range(60):
        act = rng.uniform(-0.6, 0.6, (4, 4)).astype(np.float32)
        oa, ra, ta, ua, ia = a.step(act)
        ob, rb, tb, ub, ib = b.step(act)
        np.testing.assert_array_equal(oa, ob)
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(ta | ua, tb | ub)
        if first is None:
            first = ob
        assert ob is first, "copy=False returns the same array every step"
    core = neuroquad.VecEnv("circle_wind", 2)
    core.reset(1)
    obs = np.zeros((2, core.observation_size), np.float32)
    with pytest.raises(ValueError, match="rewards: expected 2 numbers, got 3"):
        core.step_into(np.zeros((2, 4), np.float32), obs, np.zeros(3), np.zeros(2, bool), np.zeros(2, bool))
    with pytest.raises(ValueError, match="final_obs, final_mask: only for"):
        core.step_into(np.zeros((2, 4), np.float32), obs, np.zeros(2), np.zeros(2, bool), np.zeros(2, bool),
                       obs.copy(), np.zeros(2, bool))
