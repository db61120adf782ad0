"""Gymnasium environments for trajectory tracking: ``neuroquad/Track-v0``.

Importing this module registers ``neuroquad/Track-v0`` (``gymnasium.make``) and its vector
environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``)::

    import gymnasium as gym
    import neuroquad.gym

    env = gym.make("neuroquad/Track-v0", scenario="circle_wind", action="rates", max_steps=1000)
    envs = gym.make_vec("neuroquad/Track-v0", num_envs=1024, vectorization_mode="vector_entry_point")

Both are thin wrappers of the Rust task (``neuroquad_sim::env``): the numbers a Rust program
gets are the numbers these return.

Specification (``scenario`` is any scenario: a built-in name, a TOML path or TOML text; ``set``
overrides its keys as ``neuroquad run --set`` does):

**Observation** (float32, length ``12 + 7 + 3 * lookahead``; names in
``env.unwrapped.observation_names``):

1. the vehicle's state as the controller sees it (the measured state; the on-board estimate
   once the scenario has an estimator): ``phi, theta, psi, p, q, r, x, y, z, u, v, w`` (rad,
   rad/s, m, body-frame m/s), ``psi`` wrapped to (-pi, pi];
2. tracking errors: position minus reference (m, 3), inertial velocity minus reference velocity
   (m/s, 3), yaw error wrapped to (-pi, pi];
3. the reference ahead: reference position at ``k + i * lookahead_stride`` minus the vehicle's
   position, ``i = 1..lookahead`` (default 3 points, 10 steps = 0.2 s apart).

**Action** (four finite float32, clipped to [-1, 1]; NaN or infinity raises ``ValueError``,
complex numbers ``TypeError``):

- ``action="thrusts"``: normalised rotor thrusts; -1 is 0 N, 0 the nominal hover thrust
  ``m g / 4``, 1 the rotor limit (piecewise linear);
- ``action="rates"``: collective thrust (same map, times four: 0 is ``m g``) and body-rate
  setpoints ``a * max_rates`` (default 3, 3, 1.5 rad/s) flown by the inner rate loop
  ``neuroquad_core::rate`` (``rate_gains``, default 20, 20, 10 1/s) on the observed rates.

**Reward** (on the true state after the step, against the reference at ``k + 1``)::

    alive - position*|p - p_ref| - velocity*|v - v_ref| - yaw*|psi - psi_ref|
          - rates*|omega| - action_rate*|a - a_prev|^2 - failure*[the step failed]

weights ``reward={...}`` (keys ``neuroquad.REWARD_KEYS``; defaults alive 1, position 1,
velocity 0.1, yaw 0.1, rates 0.01, action_rate 0.01, failure 10).

**Termination**: the plant leaves its domain or the vehicle crosses the scenario's ``[limits]``
(``limits.max_tilt_deg``, ``limits.max_position_error_m``; set them with ``set=``); ``info``
then holds ``error``. **Truncation**: the scenario's duration, or ``max_steps`` steps.

**Seeds**: ``reset(seed=s)`` flies seed ``s`` (the wind and sensor noise of
``neuroquad run --seed s``); each later ``reset()`` flies the next seed of a fixed stream
derived from ``s``. The vector environment seeds environment ``i`` with ``s + i`` (a seed
above ``2**64 - N`` raises ``ValueError``: the seeds never wrap) and its autoresets are
unseeded resets, so it equals N single environments stepped one by one.

**Sizes**: ``num_envs`` up to ``neuroquad.MAX_ENVS``, ``threads`` up to ``MAX_THREADS``,
``lookahead`` up to ``MAX_LOOKAHEAD`` and ``lookahead * lookahead_stride`` up to
``MAX_HORIZON_STEPS``; larger values raise ``ValueError`` naming the argument before anything
is allocated.
Default autoreset mode: ``NEXT_STEP`` (Gymnasium's default); ``autoreset_mode="same_step"``
puts the final observations in ``info["final_obs"]`` (``info["_final_obs"]`` the mask).
"""

from __future__ import annotations

from typing import Any, Optional, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from . import _core

__all__ = ["TrackEnv", "TrackVectorEnv", "ENV_ID"]

ENV_ID = "neuroquad/Track-v0"


def _spaces(size: int) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    return obs, act


class TrackEnv(gym.Env):
    """One vehicle tracking a scenario's reference (see the module documentation).

    Keyword arguments: ``scenario`` (default ``"circle_wind"``), ``set``, ``action``
    (``"thrusts"`` or ``"rates"``), ``max_rates``, ``rate_gains``, ``lookahead``,
    ``lookahead_stride``, ``reward`` (dict of weights), ``max_steps``.
    """

    metadata = {"render_modes": [], "render_fps": 50}

    def __init__(self, scenario: Any = "circle_wind", *, render_mode: Optional[str] = None, **task: Any):
        if render_mode is not None:
            raise ValueError("render_mode: neuroquad environments do not render")
        self._env = _core.Env(scenario, **task)
        self.observation_space, self.action_space = _spaces(self._env.observation_size)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self._env.ts)}
        self.render_mode = None

    @property
    def observation_names(self) -> list[str]:
        """The name of each observation entry."""
        return self._env.observation_names

    @property
    def config(self) -> dict:
        """The task's settings (action, lookahead, reward weights, max_steps)."""
        return self._env.config

    @property
    def core(self) -> _core.Env:
        """The Rust environment (its true state, time, seed, error)."""
        return self._env

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs, flown = self._env.reset(seed)
        return obs, {"seed": flown, "t": self._env.t}

    def step(self, action):
        obs, reward, terminated, truncated = self._env.step(action)
        info: dict[str, Any] = {"t": self._env.t}
        if terminated:
            info["error"] = self._env.error
        return obs, reward, terminated, truncated, info


_CORE_MODES = {AutoresetMode.NEXT_STEP: "next_step", AutoresetMode.SAME_STEP: "same_step"}
_MODES = {name: mode for mode, name in _CORE_MODES.items()}


class TrackVectorEnv(VectorEnv):
    """N vehicles stepped together in Rust (rayon threads, the interpreter released), with
    NumPy arrays in and out and Gymnasium 1.x autoreset (see the module documentation).

    ``num_envs``; ``scenario``; ``autoreset_mode`` (``AutoresetMode.NEXT_STEP`` or
    ``SAME_STEP``, or their names); ``threads`` (a dedicated pool of that many threads; default
    rayon's global pool, one thread per core); the task's keyword arguments as
    :class:`TrackEnv`. Results do not depend on the thread count.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Any = "circle_wind",
        *,
        autoreset_mode: Any = AutoresetMode.NEXT_STEP,
        threads: Optional[int] = None,
        render_mode: Optional[str] = None,
        **task: Any,
    ):
        if render_mode is not None:
            raise ValueError("render_mode: neuroquad environments do not render")
        mode = _MODES.get(autoreset_mode, autoreset_mode)
        if mode not in _CORE_MODES:
            raise ValueError(f"autoreset_mode: {autoreset_mode!r} is not supported (NEXT_STEP, SAME_STEP)")
        self._v = _core.VecEnv(scenario, num_envs, autoreset_mode=_CORE_MODES[mode], threads=threads, **task)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self._v.observation_size)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.metadata = {**self.metadata, "autoreset_mode": mode, "render_fps": round(1.0 / self._v.ts)}
        self.render_mode = None

    @property
    def observation_names(self) -> list[str]:
        """The name of each observation entry."""
        return self._v.observation_names

    @property
    def core(self) -> _core.VecEnv:
        """The Rust batch."""
        return self._v

    def reset(self, *, seed: Any = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs = self._v.reset(seed)
        return obs, {}

    def step(self, actions):
        obs, rewards, terminated, truncated, final_obs, final_mask = self._v.step(actions)
        infos: dict[str, Any] = {}
        if final_mask is not None and final_mask.any():
            finals = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(final_mask):
                finals[i] = final_obs[i]
            infos = {"final_obs": finals, "_final_obs": final_mask}
        return obs, rewards, terminated, truncated, infos


def _register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="neuroquad.gym:TrackEnv",
            vector_entry_point="neuroquad.gym:TrackVectorEnv",
        )


_register()
