"""Gymnasium environments for trajectory tracking: ``neuroquad/Track-v0``.

Importing this module registers ``neuroquad/Track-v0`` (``gymnasium.make``) and its vector
environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``)::

    import gymnasium as gym
    import neuroquad.gym

    env = gym.make("neuroquad/Track-v0", scenario="circle_wind")
    envs = gym.make_vec("neuroquad/Track-v0", num_envs=1024, vectorization_mode="vector_entry_point")

Both are thin wrappers of the Rust task (``neuroquad_sim::env``): the numbers a Rust program
gets are the numbers these return. ``scenario`` is any scenario (a built-in name, a TOML path or
TOML text); ``set`` overrides its keys as ``neuroquad run --set`` does.

**Presets** (``preset=``; every other argument overrides one part of it):

- ``"learn"`` (the default): a task PPO learns. Bounded, scaled observations in the body frame
  relative to the reference; collective thrust + body-rate actions; a reward that pays 2 per
  step survived and charges the error; termination at 1 m of position error or 60 deg of tilt;
  500-step episodes (10 s; ``spec.max_episode_steps``); each episode starts off the reference
  by a random draw (0.2 m, 0.2 m/s, 10 deg of roll, pitch and yaw, 0.2 rad/s), seeded.
- ``"raw"``: the state and errors in the paper's units (unbounded), rotor-thrust actions,
  reward ``alive = 1``, the scenario's own limits (20 m, 90 deg), the whole scenario as one
  episode, always the scenario's start.

**Frames**: z up (inertial x, y, z; the vehicle starts at the reference's first point), body
axes x forward, y left, z up; attitude as 3-2-1 (yaw-pitch-roll) Euler angles ``phi, theta,
psi``; ``u, v, w`` are body-frame velocities and ``p, q, r`` body rates. Rotors ``T1..T4`` in the
plus layout: T1 on +x (front), T2 on -x (back), T3 on +y (left), T4 on -y (right); the action's
rotor order is that order.

**Observation** (float32; names in ``env.unwrapped.observation_names``):

- ``observation="body"`` (learn; every entry divided by its scale and clipped to [-1, 1], so the
  observation space is ``Box(-1, 1)``): position error ``R^T (p - p_ref)`` / 1 m, velocity error
  ``R^T (v - v_ref)`` / 2 m/s, the rotation matrix ``R`` (9, row by row), body rates / 5 rad/s,
  the yaw error / pi, the previous action (4), the reference ahead ``R^T (p_ref(k + i stride) -
  p)`` / 2 m (3 per point): ``23 + 3 * lookahead`` entries;
- ``observation="raw"``: the state ``phi, theta, psi, p, q, r, x, y, z, u, v, w`` (rad, rad/s,
  m, body-frame m/s; ``psi`` wrapped to (-pi, pi]), position and inertial velocity errors and
  the yaw error, the reference ahead minus the position: ``12 + 7 + 3 * lookahead`` entries.

Both are the vehicle's view (the measured state, or the on-board estimate when the scenario has
an estimator). Default ``lookahead`` 3 points ``lookahead_stride`` 10 steps (0.2 s) apart.

**Action** (four finite float32, clipped to [-1, 1]; NaN or infinity raises ``ValueError``,
complex numbers ``TypeError``):

- ``action="rates"`` (learn): collective thrust (-1 is 0 N, 0 the hover thrust ``m g``, 1 four
  times the rotor limit, piecewise linear) and body-rate setpoints ``a * max_rates`` (default 3,
  3, 1.5 rad/s) flown by the inner rate loop ``neuroquad_core::rate`` (``rate_gains``, default
  20, 20, 10 1/s) on the observed rates;
- ``action="thrusts"`` (raw): normalised rotor thrusts, the same map per rotor.

**Reward** (on the true state after the step, against the reference at ``k + 1``)::

    alive - position*|p - p_ref| - velocity*|v - v_ref| - yaw*|psi - psi_ref|
          - rates*|omega| - action_rate*|a - a_prev|^2 - failure*[the step failed]

weights ``reward={...}`` (keys ``neuroquad.REWARD_KEYS``; learn: alive 2, position 1,
velocity 0.1, yaw 0.1, rates 0.01, action_rate 0.01, failure 10; raw: alive 1). ``info`` holds
``position_error_m``, the true distance from the reference after the step.

**Termination**: the plant leaves its domain, the vehicle crosses the scenario's ``[limits]``
(``limits.max_tilt_deg``, ``limits.max_position_error_m`` via ``set=``), or the task's own
``limits={"max_position_error_m": 1.0, "max_tilt_deg": 60.0}`` (learn; ``limits=False`` for
none); ``info`` then holds ``error``. **Truncation**: the scenario's duration, or ``max_steps``
steps (learn: 500). ``gymnasium.make`` also wraps the environment in a ``TimeLimit`` of
``max_episode_steps`` (500): to change the length pass both, ``max_steps=N,
max_episode_steps=N`` (``gymnasium.make_vec`` takes ``max_episode_steps`` as ``max_steps``).

**Randomisation**: ``randomize={...}`` in the constructor, or ``reset(options={"randomize":
{...}})`` for this and later episodes (keys ``position_m``, ``velocity_m_s`` per axis,
``attitude_deg`` roll and pitch, ``yaw_deg``, ``rates_rad_s`` per axis, ``mass`` and
``inertia`` relative spreads of the true vehicle; ``False`` for none); ``reset(options=
{"initial_state": x0})`` starts this episode at the true state ``x0`` (12 numbers,
``neuroquad.STATE_NAMES``). Any other option raises ``ValueError``.

**Seeds**: ``reset(seed=s)`` flies seed ``s`` (the wind and sensor noise of
``neuroquad run --seed s``, and the random start); each later ``reset()`` flies the next seed of
a fixed stream derived from ``s``: the same seed gives the same bytes. The vector environment
seeds environment ``i`` with ``s + i`` (or takes a list of N seeds; a seed above ``2**64 - N``
raises ``ValueError``: the seeds never wrap) and its autoresets are unseeded resets, so it equals
N single environments stepped one by one, whatever the thread count.

**Rendering**: ``TrackEnv(render_mode="rgb_array")``: ``render()`` returns the vehicle's path
since the reset against the reference as an RGB array, drawn by the CLI's own 3-D path figure
(so ``gymnasium.wrappers.RecordVideo`` works); ``render_mode="human"`` shows it in a matplotlib
window where a display exists (``RuntimeError`` at construction otherwise).

**Sizes**: ``num_envs`` up to ``neuroquad.MAX_ENVS``, ``threads`` up to ``MAX_THREADS``,
``lookahead`` up to ``MAX_LOOKAHEAD`` and ``lookahead * lookahead_stride`` up to
``MAX_HORIZON_STEPS``; larger values raise ``ValueError`` naming the argument before anything
is allocated.
Default autoreset mode: ``NEXT_STEP`` (Gymnasium's default); ``autoreset_mode="same_step"``
puts the final observations in ``info["final_obs"]`` (``info["_final_obs"]`` the mask).
"""

from __future__ import annotations

import os
import sys
from typing import Any, Optional, SupportsFloat

import numpy as np

try:
    import gymnasium as gym
    from gymnasium import spaces
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ModuleNotFoundError as e:  # pragma: no cover - exercised by the tests in a subprocess
    if e.name is None or not e.name.startswith("gymnasium"):
        raise
    raise ModuleNotFoundError(
        'neuroquad.gym needs Gymnasium 1.x: pip install "neuroquad[gym]" (or pip install gymnasium)',
        name=e.name,
    ) from e

from . import _core

__all__ = ["TrackEnv", "TrackVectorEnv", "ENV_ID", "MAX_EPISODE_STEPS"]

ENV_ID = "neuroquad/Track-v0"


#: Steps of a ``learn`` episode (``spec.max_episode_steps`` of ``neuroquad/Track-v0``).
MAX_EPISODE_STEPS = 500

_OPTIONS = ("randomize", "initial_state")


def _spaces(size: int, config: dict) -> tuple[spaces.Box, spaces.Box]:
    bound = 1.0 if config["observation"] == "body" else np.inf
    obs = spaces.Box(-bound, bound, shape=(size,), dtype=np.float32)
    act = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
    return obs, act


def _options(options: Optional[dict], allowed: tuple[str, ...]) -> dict:
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise TypeError(f"options: expected a dict, got {type(options).__name__}")
    unknown = [k for k in options if k not in allowed]
    if unknown:
        raise ValueError(f"options: unknown key {unknown[0]!r} (known: {', '.join(allowed)})")
    return dict(options)


def _has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


# "human" is offered where it can work: Gymnasium's checker makes one environment per mode.
_RENDER_MODES = ["rgb_array", "human"] if _has_display() else ["rgb_array"]


class TrackEnv(gym.Env):
    """One vehicle tracking a scenario's reference (see the module documentation).

    Keyword arguments: ``scenario`` (default ``"circle_wind"``), ``set``, ``preset``
    (``"learn"`` or ``"raw"``), ``observation`` (``"body"`` or ``"raw"``), ``action``
    (``"rates"`` or ``"thrusts"``), ``max_rates``, ``rate_gains``, ``lookahead``,
    ``lookahead_stride``, ``reward`` (dict of weights), ``limits`` (dict or False),
    ``randomize`` (dict or False), ``max_steps``; ``render_mode``.
    """

    metadata = {"render_modes": _RENDER_MODES, "render_fps": 50}

    def __init__(self, scenario: Any = "circle_wind", *, render_mode: Optional[str] = None, **task: Any):
        if render_mode not in (None, "rgb_array", "human"):
            raise ValueError(f"render_mode: {render_mode!r} is not one of None, 'rgb_array', 'human'")
        if render_mode == "human" and not _has_display():
            raise RuntimeError(
                "render_mode='human' needs a display (DISPLAY and WAYLAND_DISPLAY are not set); "
                "render_mode='rgb_array' returns the image instead (e.g. for gymnasium.wrappers.RecordVideo)"
            )
        self._env = _core.Env(scenario, **task)
        self.observation_space, self.action_space = _spaces(self._env.observation_size, self._env.config)
        self.metadata = {**self.metadata, "render_fps": round(1.0 / self._env.ts)}
        self.render_mode = render_mode
        self._path: list = []
        self._ref: list = []
        self._window = None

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
        opts = _options(options, _OPTIONS)
        super().reset(seed=seed)
        obs, flown = self._env.reset(seed, **opts)
        if self.render_mode is not None:
            self._path, self._ref = [self._env.true_state[6:9]], [self._env.reference_position]
        return obs, {"seed": flown, "t": self._env.t}

    def render(self):
        """``rgb_array``: the vehicle's path since the reset against the reference, drawn by the
        CLI's 3-D path figure (``path_3d.png``), as a (height, width, 3) uint8 array; ``human``:
        the same image in a matplotlib window."""
        if self.render_mode is None:
            gym.logger.warn("render() without a render_mode: pass render_mode='rgb_array' or 'human'")
            return None
        if not self._path:
            raise RuntimeError("render() before reset(): there is no flight to draw")
        e = float(np.linalg.norm(self._path[-1] - self._ref[-1]))
        title = f"{self._env.scenario}: t = {self._env.t:.2f} s, position error {e:.3f} m"
        img = _core.render_path(np.array(self._path), np.array(self._ref), title)
        if self.render_mode == "rgb_array":
            return img
        self._show(img)
        return None

    def _show(self, img):
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:
            raise ModuleNotFoundError("render_mode='human' draws with matplotlib: pip install matplotlib") from e
        if self._window is None:
            plt.ion()
            fig, ax = plt.subplots()
            ax.axis("off")
            self._window = (fig, ax.imshow(img))
        else:
            self._window[1].set_data(img)
        self._window[0].canvas.draw_idle()
        plt.pause(0.001)

    def close(self):
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None

    def step(self, action):
        obs, reward, terminated, truncated = self._env.step(action)
        if self.render_mode is not None:
            self._path.append(self._env.true_state[6:9])
            self._ref.append(self._env.reference_position)
            if self.render_mode == "human":
                self.render()
        info: dict[str, Any] = {"t": self._env.t, "position_error_m": self._env.position_error_m}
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
    rayon's global pool, one thread per core); ``copy`` (default True: every ``step`` returns
    new arrays; False: the batch writes into arrays it owns and returns the same ones every
    step, overwritten by the next, as Gymnasium's ``copy=False``); the task's keyword arguments
    as :class:`TrackEnv`. Results do not depend on the thread count.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: Any = "circle_wind",
        *,
        autoreset_mode: Any = AutoresetMode.NEXT_STEP,
        threads: Optional[int] = None,
        copy: bool = True,
        render_mode: Optional[str] = None,
        max_episode_steps: Optional[int] = None,
        **task: Any,
    ):
        if render_mode is not None:
            raise ValueError(
                "render_mode: the vector environment does not render; render one vehicle with "
                "TrackEnv(render_mode='rgb_array')"
            )
        # gymnasium.make_vec passes the registration's episode length: the batch's max_steps.
        if max_episode_steps is not None:
            task.setdefault("max_steps", max_episode_steps)
        mode = _MODES.get(autoreset_mode, autoreset_mode)
        if mode not in _CORE_MODES:
            raise ValueError(f"autoreset_mode: {autoreset_mode!r} is not supported (NEXT_STEP, SAME_STEP)")
        self._v = _core.VecEnv(scenario, num_envs, autoreset_mode=_CORE_MODES[mode], threads=threads, **task)
        self.num_envs = num_envs
        self.single_observation_space, self.single_action_space = _spaces(self._v.observation_size, self._v.config)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.metadata = {**self.metadata, "autoreset_mode": mode, "render_fps": round(1.0 / self._v.ts)}
        self._copy = bool(copy)
        if not self._copy:
            d, same = self._v.observation_size, mode == AutoresetMode.SAME_STEP
            self._out = (
                np.zeros((num_envs, d), np.float32),
                np.zeros(num_envs, np.float64),
                np.zeros(num_envs, bool),
                np.zeros(num_envs, bool),
                np.zeros((num_envs, d), np.float32) if same else None,
                np.zeros(num_envs, bool) if same else None,
            )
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
        opts = _options(options, ("randomize",))
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        obs = self._v.reset(seed, **opts)
        return obs, {}

    def step(self, actions):
        if self._copy:
            obs, rewards, terminated, truncated, final_obs, final_mask = self._v.step(actions)
        else:
            self._v.step_into(actions, *self._out)
            obs, rewards, terminated, truncated, final_obs, final_mask = self._out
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
            max_episode_steps=MAX_EPISODE_STEPS,
        )


_register()
