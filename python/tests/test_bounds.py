"""Every size, seed and action a front end takes is checked before anything is allocated or
flown: a ValueError (or TypeError for the wrong type) naming the argument, never an abort, a
hang or a silent wrap."""

import numpy as np
import pytest

import neuroquad


@pytest.mark.parametrize(
    "make, name",
    [
        # 10^7 environments asked for 107 GB and aborted the interpreter.
        (lambda: neuroquad.VecEnv("circle_wind", 10**7), "num_envs"),
        (lambda: neuroquad.VecEnv("circle_wind", 10**9), "num_envs"),
        (lambda: neuroquad.VecEnv("circle_wind", 0), "num_envs"),
        (lambda: neuroquad.VecEnv("circle_wind", -1), "num_envs"),
        # 10^4 threads took minutes to start.
        (lambda: neuroquad.VecEnv("circle_wind", 2, threads=10**4), "threads"),
        (lambda: neuroquad.VecEnv("circle_wind", 2, threads=-2), "threads"),
        # 10^9 points ahead aborted on allocation; a 10^12 stride hung in reset.
        (lambda: neuroquad.Env("circle_wind", lookahead=10**9).reset(), "lookahead"),
        (lambda: neuroquad.Env("circle_wind", lookahead_stride=10**12).reset(), "lookahead_stride"),
        (lambda: neuroquad.VecEnv("circle_wind", 2, lookahead=10**9), "lookahead"),
        (lambda: neuroquad.Env("circle_wind", lookahead=2**70), "lookahead"),
        (lambda: neuroquad.Env("circle_wind", max_steps=-1), "max_steps"),
        (lambda: neuroquad.sweep("circle_wind", -3), "runs"),
    ],
)
def test_a_size_past_its_maximum_raises_naming_the_argument(make, name):
    with pytest.raises(ValueError, match=f"^{name}: "):
        make()


def test_the_largest_sizes_are_accepted():
    env = neuroquad.Env("circle_wind", lookahead=neuroquad.MAX_LOOKAHEAD, lookahead_stride=1)
    obs, _ = env.reset(1)
    assert obs.shape == (23 + 3 * neuroquad.MAX_LOOKAHEAD,)
    assert neuroquad.MAX_ENVS >= 1024 and neuroquad.MAX_THREADS >= 64
    neuroquad.VecEnv("circle_wind", 2, threads=neuroquad.MAX_THREADS)


@pytest.mark.parametrize(
    "call, name, error",
    [
        (lambda: neuroquad.run("circle_wind", seed=-1), "seed", ValueError),
        (lambda: neuroquad.Sim("circle_wind", seed=-1), "seed", ValueError),
        (lambda: neuroquad.Sim("circle_wind").reset(2**64), "seed", ValueError),
        (lambda: neuroquad.Env("circle_wind").reset(-1), "seed", ValueError),
        (lambda: neuroquad.Env("circle_wind").reset(1.5), "seed", TypeError),
        (lambda: neuroquad.VecEnv("circle_wind", 2).reset(seed=-5), "seed", ValueError),
        (lambda: neuroquad.VecEnv("circle_wind", 2).reset(seed=[1, -1]), r"seed\[1\]", ValueError),
        (lambda: neuroquad.VecEnv("circle_wind", 2).reset(seed=[1, 2, 3]), "seed", ValueError),
        (lambda: neuroquad.sweep("circle_wind", 2, seed=-3), "seed", ValueError),
    ],
)
def test_a_bad_seed_raises_naming_the_argument(call, name, error):
    with pytest.raises(error, match=f"^{name}: "):
        call()


def test_a_batch_seed_whose_environments_seeds_would_wrap_is_refused():
    v = neuroquad.VecEnv("circle_wind", 4)
    # Environment i flies seed + i: 2^64 - 2 would wrap environments 2 and 3 to 0 and 1.
    with pytest.raises(ValueError, match="^seed: .*at most 18446744073709551612"):
        v.reset(seed=2**64 - 2)
    v.reset(seed=2**64 - 4)
    assert v.seeds == [2**64 - 4, 2**64 - 3, 2**64 - 2, 2**64 - 1]


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_actions_are_refused_as_sim_step_refuses_them(bad):
    env = neuroquad.Env("circle_wind")
    env.reset(1)
    with pytest.raises(ValueError, match=r"^action\[2\]: must be a finite number"):
        env.step([0.0, 0.0, bad, 0.0])
    assert env.steps == 0
    v = neuroquad.VecEnv("circle_wind", 2)
    v.reset(seed=1)
    a = np.zeros((2, 4))
    a[1, 3] = bad
    with pytest.raises(ValueError, match=r"^actions\[1, 3\]: must be a finite number"):
        v.step(a)
    with pytest.raises(ValueError, match=r"thrust T1 is not finite"):
        neuroquad.Sim("circle_wind").step([bad, 1.0, 1.0, 1.0])


def test_complex_actions_are_refused_not_truncated():
    env = neuroquad.Env("circle_wind")
    env.reset(1)
    with pytest.raises(TypeError, match="^action: expected real numbers"):
        env.step(np.array([0.1j, 0, 0, 0]))
    v = neuroquad.VecEnv("circle_wind", 2)
    v.reset(seed=1)
    with pytest.raises(TypeError, match="^actions: expected real numbers"):
        v.step(np.zeros((2, 4)) + 1j)
    with pytest.raises(TypeError, match="^thrusts: expected real numbers"):
        neuroquad.Sim("circle_wind").step(np.full(4, 3.5 + 1j))


def test_a_batch_step_before_reset_raises():
    v = neuroquad.VecEnv("circle_wind", 2)
    with pytest.raises(neuroquad.EpisodeEnded, match="has not started"):
        v.step(np.zeros((2, 4)))


def test_a_huge_finite_action_is_clipped_without_a_float32_overflow(recwarn):
    env = neuroquad.Env("circle_wind")
    env.reset(1)
    a = env.step([1e308, 0.0, 0.0, 0.0])
    env.reset(1)
    b = env.step(np.array([1.0, 0.0, 0.0, 0.0], dtype=np.float32))
    assert a[1] == b[1] and (a[0] == b[0]).all()
    assert [str(w.message) for w in recwarn] == []
    with pytest.raises(ValueError, match=r"^action: expected shape \(4,\)"):
        env.step(np.zeros((4, 1)))
