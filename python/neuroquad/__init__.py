"""neuroquad from Python: the quadrotor simulator, its controllers and its evaluation, with
the Rust core doing the flying.

Runs and results::

    import neuroquad
    r = neuroquad.run("circle_wind", controller="se3", seed=7, set={"plant.cd": 0.08})
    r.summary["pos_rmse_m"], r.timeseries["x"], r.to_pandas(), r.write("out/circle_wind")

Your own controller: a callable ``f(obs) -> thrusts`` or an object with ``step(obs)`` (and
optionally ``reset()``); ``obs`` is an :class:`Observation` (measured ``state`` (12,),
``reference`` window (3, 11), ``applied`` thrusts (4,), ``k``, ``t``); it returns four rotor
thrusts in N. It flies on the same plant as the built-in controllers
(``neuroquad.run(s, controller=my_ctrl)``) and takes part in :func:`compare` under its name.

A built-in controller on states you supply (another simulator, a recorded flight):
:class:`Controller` (``Controller("se3-tuned", config="circle_wind").step(state, reference,
applied) -> thrusts``), :class:`ControllerBatch` for N vehicles in one call, built for a
:class:`Params` (``Params.from_scenario(s)`` or by hand) exactly as a run builds them.

Stepping: :class:`Sim` (``reset(seed)``, ``step(thrusts) -> Observation``; ``copy.copy(sim)``
saves its whole state). Learning: :mod:`neuroquad.gym` registers ``neuroquad/Track-v0`` (a task
PPO learns by default; ``render_mode="rgb_array"`` draws the flight) and its vector environment.
Evaluation: :func:`scenarios`, :func:`controllers`, :func:`sweep`, :func:`compare` mirror the
CLI; ``Result.figures(dir)`` draws the CLI's figures of a run.

Frames: z up; body x forward, y left, z up; ``phi, theta, psi`` 3-2-1 Euler angles (rad);
``u, v, w`` body-frame velocity (m/s); rotors in ``Params.layout``, seen from above: ``"+"``
T1 front (+x), T2 back, T3 left (+y), T4 right; ``"x"`` T1 front-left, T2 back-right, T3
back-left, T4 front-right; T1-T2 turn clockwise, T3-T4 counter-clockwise. In RotorPy's plant:
:mod:`neuroquad.rotorpy`.

Errors: a bad scenario raises :class:`ScenarioError` (a ``ValueError``) naming the key, as the
CLI does; any other bad argument (a negative seed, a size past its maximum such as
:data:`MAX_ENVS`, a NaN action) a ``ValueError`` or ``TypeError`` naming the argument;
stepping an ended episode raises :class:`EpisodeEnded` (a ``RuntimeError``). Ctrl-C stops
:func:`run`, :func:`sweep` and :func:`compare` within a fraction of a second
(``KeyboardInterrupt``), keeping nothing unfinished.
"""

from ._core import (
    ACTION_MODES,
    CONTROLLERS,
    IMU_SAMPLE_FIELDS,
    MAX_ENVS,
    MAX_HORIZON_STEPS,
    MAX_IMU_SAMPLES,
    MAX_LOOKAHEAD,
    MAX_THREADS,
    REFERENCE_FIELDS,
    REWARD_KEYS,
    STATE_NAMES,
    CompareResult,
    Controller,
    ControllerBatch,
    Env,
    EpisodeEnded,
    Observation,
    Params,
    Result,
    ScenarioError,
    Sim,
    SweepResult,
    VecEnv,
    __version__,
    compare,
    controllers,
    run,
    scenarios,
    sweep,
)

__all__ = [
    "ACTION_MODES",
    "CONTROLLERS",
    "IMU_SAMPLE_FIELDS",
    "MAX_ENVS",
    "MAX_HORIZON_STEPS",
    "MAX_IMU_SAMPLES",
    "MAX_LOOKAHEAD",
    "MAX_THREADS",
    "REFERENCE_FIELDS",
    "REWARD_KEYS",
    "STATE_NAMES",
    "CompareResult",
    "Controller",
    "ControllerBatch",
    "Env",
    "EpisodeEnded",
    "Observation",
    "Params",
    "Result",
    "ScenarioError",
    "Sim",
    "SweepResult",
    "VecEnv",
    "__version__",
    "compare",
    "controllers",
    "run",
    "scenarios",
    "sweep",
]
