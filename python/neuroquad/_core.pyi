"""Type stubs of neuroquad's native module (crates/neuroquad-py). Import ``neuroquad``."""

import os
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Protocol, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "ACTION_MODES", "CONTROLLERS", "IMU_SAMPLE_FIELDS", "MAX_ENVS", "MAX_IMU_SAMPLES", "MAX_HORIZON_STEPS", "MAX_LOOKAHEAD", "MAX_THREADS",
    "REFERENCE_FIELDS", "REWARD_KEYS", "STATE_NAMES",
    "CompareResult", "Controller", "ControllerBatch", "Env", "EpisodeEnded", "Observation", "Params",
    "Result", "ScenarioError", "Sim",
    "SweepResult", "VecEnv", "__version__", "compare", "controllers", "render_path", "run", "scenarios", "sweep",
]

__version__: str
STATE_NAMES: List[str]
"""The state's components in order: phi, theta, psi, p, q, r, x, y, z, u, v, w."""
REFERENCE_FIELDS: List[str]
"""The columns of a reference window: x, y, z, vx, vy, vz, ax, ay, az, yaw, yaw_rate."""
CONTROLLERS: List[str]
"""The built-in controllers."""
IMU_SAMPLE_FIELDS: List[str]
"""The columns of ``Observation.imu["samples"]``: t, gx, gy, gz, ax, ay, az."""
MAX_IMU_SAMPLES: int
"""Most IMU samples one control period carries (``Controller.step(imu=)``)."""
ACTION_MODES: List[str]
"""The environments' action modes: thrusts, rates."""
REWARD_KEYS: List[str]
"""The reward weights of the environments."""
MAX_ENVS: int
"""Most environments of one VecEnv (``num_envs``)."""
MAX_THREADS: int
"""Most threads of a VecEnv's own pool (``threads``)."""
MAX_LOOKAHEAD: int
"""Most reference points ahead in an observation (``lookahead``)."""
MAX_HORIZON_STEPS: int
"""Most control steps an observation looks ahead (``lookahead * lookahead_stride``)."""

_ScenarioSpec = Union[str, "os.PathLike[str]"]
"""A built-in name, a path to a TOML file, or TOML text."""
_Settings = Union[Mapping[str, Any], Sequence[str], None]
"""``{"plant.cd": 0.08}`` or ``["plant.cd=0.08"]`` (``neuroquad run --set``)."""
_Thrusts = Union[Sequence[float], npt.NDArray[np.float64]]

class ScenarioError(ValueError):
    """A scenario (or a setting of it) that cannot be used; the message names the key."""

    key: Optional[str]
    """The dotted key the error is about (None when it is not one key)."""

class EpisodeEnded(RuntimeError):
    """Stepping an episode that has ended: reset it first."""

@final
class Observation:
    """What a controller sees at the start of a control period."""

    def __copy__(self) -> "Observation": ...
    def __deepcopy__(self, _memo: Any) -> "Observation": ...

    @property
    def k(self) -> int:
        """Step index."""
    @property
    def t(self) -> float:
        """Time k Ts, s."""
    @property
    def state(self) -> npt.NDArray[np.float64]:
        """The state the controller receives (the scenario's estimator output), shape (12,),
        in STATE_NAMES order."""
    @property
    def reference(self) -> npt.NDArray[np.float64]:
        """The reference window, shape (3, 11): rows k, k+1, k+2; columns REFERENCE_FIELDS."""
    @property
    def applied(self) -> npt.NDArray[np.float64]:
        """The command sent last period, shape (4,), N (not a measured motor thrust)."""
    @property
    def imu(self) -> Dict[str, Any]:
        """The period's raw measurements, what ``Controller.step(imu=)`` takes: ``samples``
        (n, 7) in ``IMU_SAMPLE_FIELDS`` order (t s, gyro rad/s, specific force m/s², body
        axes, oldest first); ``fix`` None or a dict (``position`` (3,) m, ``attitude`` (4,)
        w, x, y, z or None, ``age_s``, ``new``); ``bias`` None or the EKF's IMU bias estimate
        (``gyro`` (3,), ``accel`` (3,)). No sample and no fix without simulated sensors."""

class _ControllerObject(Protocol):
    """A Python controller with a state: ``reset()`` (optional) before each run, ``step(obs)``
    each control period returning four rotor thrusts in N."""

    def step(self, obs: Observation) -> _Thrusts: ...

_Controller = Union[str, Callable[[Observation], _Thrusts], _ControllerObject, None]

@final
class Result:
    """A run kept in memory (``neuroquad.run``)."""

    def __copy__(self) -> "Result": ...
    def __deepcopy__(self, _memo: Any) -> "Result": ...

    @property
    def summary(self) -> Dict[str, Any]:
        """The summary.json record (same keys and values as the CLI's)."""
    @property
    def timeseries(self) -> Dict[str, npt.NDArray[np.float64]]:
        """Every column of timeseries.csv, one value per step."""
    @property
    def columns(self) -> List[str]:
        """The column names of timeseries.csv, in order."""
    @property
    def completed(self) -> bool: ...
    @property
    def error(self) -> Optional[str]: ...
    @property
    def scenario(self) -> str: ...
    @property
    def controller(self) -> str: ...
    def to_pandas(self) -> Any:
        """The time series as a pandas.DataFrame (needs pandas)."""
    def write(self, dir: Union[str, "os.PathLike[str]"], timeseries: bool = True) -> "os.PathLike[str]":
        """Write dir/timeseries.csv and dir/summary.json (as ``neuroquad run``); returns dir."""
    def figures(self, dir: Union[str, "os.PathLike[str]"], svg: bool = False) -> "os.PathLike[str]":
        """Draw the CLI's figures of this run (path_3d.png, position_yaw.png, thrusts.png, ...)
        into dir (new, empty or neuroquad's); returns dir."""

def run(
    scenario: _ScenarioSpec,
    controller: _Controller = None,
    seed: Optional[int] = None,
    set: _Settings = None,
) -> Result:
    """Fly a scenario (built-in name, TOML path or TOML text) with a built-in or Python
    controller; a Python exception stops the run and is re-raised with the partial Result as
    its ``result`` attribute."""

@final
class Sim:
    """A scenario stepped one control period at a time."""

    def __copy__(self) -> "Sim":
        """A copy with the whole state: stepping it flies what stepping this one would."""
    def __deepcopy__(self, _memo: Any) -> "Sim": ...

    def __new__(cls, scenario: _ScenarioSpec, seed: Optional[int] = None, set: _Settings = None) -> "Sim": ...
    def reset(self, seed: Optional[int] = None) -> Observation:
        """Start again at t = 0 (seed None: the scenario's); the first observation."""
    def step(self, thrusts: _Thrusts) -> Observation:
        """Fly one period with four rotor thrusts (N); raises EpisodeEnded once ended."""
    def observation(self) -> Observation: ...
    def metrics(self) -> Dict[str, Any]:
        """The metrics of the steps flown so far."""
    @property
    def true_state(self) -> npt.NDArray[np.float64]: ...
    @property
    def status(self) -> str:
        """"running", "completed" or "failed"."""
    @property
    def running(self) -> bool: ...
    @property
    def error(self) -> Optional[str]: ...
    @property
    def k(self) -> int: ...
    @property
    def t(self) -> float: ...
    @property
    def ts(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def scenario(self) -> str: ...
    @property
    def hover_thrust(self) -> float: ...
    @property
    def params(self) -> Dict[str, Any]:
        """Nominal parameters: mass, inertia (3), thrust_max, k_s, arm, rotor_height, gravity, ts."""

_Array = Union[Sequence[float], Sequence[Sequence[float]], Sequence[Sequence[Sequence[float]]], npt.NDArray[np.float64]]

@final
class Params:
    """The vehicle parameters a controller designs with: the keys of a scenario's ``[airframe]``
    table, each defaulting to Table II's Qball-X4, validated (a ValueError naming the key)."""

    def __new__(
        cls,
        *,
        inertia_kg_m2: Sequence[float] = ...,
        mass_kg: float = ...,
        thrust_max_n: float = ...,
        k_s_m: float = ...,
        arm_m: float = ...,
        rotor_height_m: float = ...,
        gravity_m_s2: float = ...,
        ts_s: float = ...,
        layout: str = ...,
    ) -> "Params": ...
    @staticmethod
    def from_scenario(scenario: _ScenarioSpec, set: _Settings = None) -> "Params":
        """What the scenario's controllers believe (``[controller.model]`` over ``[airframe]``)."""
    def to_dict(self) -> Dict[str, Any]:
        """The keys and values, as ``Params(**d)`` takes them."""
    def __eq__(self, value: object, /) -> bool: ...
    @property
    def inertia_kg_m2(self) -> Tuple[float, float, float]: ...
    @property
    def mass_kg(self) -> float: ...
    @property
    def thrust_max_n(self) -> float: ...
    @property
    def k_s_m(self) -> float: ...
    @property
    def arm_m(self) -> float: ...
    @property
    def rotor_height_m(self) -> float: ...
    @property
    def gravity_m_s2(self) -> float: ...
    @property
    def ts_s(self) -> float: ...
    @property
    def layout(self) -> str:
        """``"+"`` (rotor 1 on +b1, 2 on -b1, 3 on +b2, 4 on -b2) or ``"x"`` (rotor 1
        front-left, 2 back-right, 3 back-left, 4 front-right); seen from above, rotors 1-2 turn
        clockwise and 3-4 counter-clockwise in both."""
    @property
    def hover_thrust(self) -> float: ...

@final
class Controller:
    """A built-in controller stepped on states you supply, built exactly as a run of ``config``
    seeded ``seed`` builds it (so on a run's states and applied thrusts it returns the run's
    thrusts, bit for bit).

    ``config``: a scenario whose ``[controller.*]`` tables and ``[controller.model]`` configure
    it (None: the defaults, with ideal motors: ``se3-tuned``, ``indi`` and
    ``neural-smc-vehicle``, which model the motors' lag and delay, then warn with a
    ``UserWarning``); ``params``: what it believes instead; ``seed``: the run seed
    (None: the config's, else 0).

    ``step(state, reference, applied, imu=None) -> thrusts``: ``state`` (12,) in
    ``STATE_NAMES`` order (phi, theta, psi rad, 3-2-1 Euler, z up; p, q, r rad/s body frame;
    x, y, z m inertial; u, v, w m/s body frame); ``reference`` (3, 11), rows k, k+1, k+2,
    columns ``REFERENCE_FIELDS`` (or (3, 4): x, y, z, yaw with zero derivatives); ``applied``
    (4,) N: for every kind the command sent last period, i.e. the thrusts this controller
    returned at the previous step (within [0, thrust_max]; before the first step the hover
    thrust m g / 4 each), never a measured motor thrust: the learning kinds train on it
    (``neural-smc-vehicle`` models the rotor lag and delay from it), ``se3`` and ``se3-tuned``
    do not read it; a run passes the same (``Observation.applied``), so a run's states and
    ``applied`` reproduce its thrusts. ``imu``: the period's measurements as ``Observation.imu`` gives them (at
    most ``MAX_IMU_SAMPLES`` samples, every number finite; None: none): ``indi`` and
    ``neural-smc-vehicle`` (its ``imu_disturbance`` option) read them, so pass ``imu=obs.imu``
    to reproduce a run with sensors. Returns (4,) thrusts, N.
    """

    def __new__(
        cls,
        name: str,
        params: Optional[Params] = None,
        config: Optional[_ScenarioSpec] = None,
        seed: Optional[int] = None,
        set: _Settings = None,
    ) -> "Controller": ...
    def reset(self) -> None:
        """Start again as new (the same seed, so the same initial values)."""
    def step(
        self, state: _Array, reference: _Array, applied: _Array, imu: Optional[Mapping[str, Any]] = None
    ) -> npt.NDArray[np.float64]: ...
    @property
    def name(self) -> str: ...
    @property
    def params(self) -> Params: ...
    @property
    def seed(self) -> int: ...

@final
class ControllerBatch:
    """``num`` copies of a built-in controller stepped together in one Rust loop: ``step(states
    (num, 12), references (num, 3, 11) or (num, 3, 4), applied (num, 4)) -> (num, 4)``, the
    layouts and meaning of :class:`Controller`. ``seed``: one run seed or ``num`` of them.
    ``imu`` must be None (a batch takes no measurements: step one :class:`Controller` a vehicle
    to give them)."""

    def __new__(
        cls,
        name: str,
        num: int,
        params: Optional[Params] = None,
        config: Optional[_ScenarioSpec] = None,
        seed: Union[int, Sequence[int], None] = None,
        set: _Settings = None,
    ) -> "ControllerBatch": ...
    def reset(self) -> None: ...
    def step(self, states: _Array, references: _Array, applied: _Array, imu: None = None) -> npt.NDArray[np.float64]: ...
    def __len__(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def seeds(self) -> List[int]: ...

@final
class Env:
    """One vehicle on the tracking task (see neuroquad.gym for the specification)."""

    def __copy__(self) -> "Env":
        """A copy with the whole episode's state: stepping it flies what stepping this one would."""
    def __deepcopy__(self, _memo: Any) -> "Env": ...

    def __new__(
        cls,
        scenario: Optional[_ScenarioSpec] = None,
        *,
        set: _Settings = None,
        preset: str = "learn",
        observation: Optional[str] = None,
        action: Optional[str] = None,
        max_rates: Optional[Sequence[float]] = None,
        rate_gains: Optional[Sequence[float]] = None,
        collective_span: Optional[float] = None,
        lookahead: Optional[int] = None,
        lookahead_stride: Optional[int] = None,
        reward: Optional[Mapping[str, float]] = None,
        limits: Union[Mapping[str, float], Literal[False], None] = None,
        randomize: Union[Mapping[str, float], Literal[False], None] = None,
        max_steps: Optional[int] = None,
    ) -> "Env": ...
    def reset(
        self,
        seed: Optional[int] = None,
        *,
        randomize: Union[Mapping[str, float], Literal[False], None] = None,
        initial_state: Optional[npt.ArrayLike] = None,
    ) -> Tuple[npt.NDArray[np.float32], int]:
        """The first observation and the seed flown. ``randomize``: the ranges of this and later
        resets (on top of the current ones; False for none); ``initial_state``: this episode's
        true start (12 numbers, STATE_NAMES order)."""
    @property
    def randomize(self) -> Dict[str, float]:
        """The ranges of the next resets' random start and vehicle."""
    @property
    def position_error_m(self) -> float:
        """The true distance from the reference after the last step, m (NaN before the first)."""
    def step(self, action: npt.ArrayLike) -> Tuple[npt.NDArray[np.float32], float, bool, bool]:
        """(observation, reward, terminated, truncated); four finite real numbers (ValueError
        for NaN or infinity, TypeError for complex)."""
    @property
    def observation_size(self) -> int: ...
    @property
    def observation_names(self) -> List[str]: ...
    @property
    def config(self) -> Dict[str, Any]: ...
    @property
    def t(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def seed(self) -> int: ...
    @property
    def error(self) -> Optional[str]: ...
    @property
    def ts(self) -> float: ...
    @property
    def scenario(self) -> str: ...
    @property
    def true_state(self) -> npt.NDArray[np.float64]: ...
    @property
    def reference_position(self) -> npt.NDArray[np.float64]:
        """The reference position now, m, shape (3,)."""

def render_path(actual: npt.ArrayLike, reference: npt.ArrayLike, title: str = "") -> npt.NDArray[np.uint8]:
    """The CLI's 3-D path figure of ``actual`` against ``reference`` ((n, 3) m) as an RGB image
    (height, width, 3)."""

@final
class VecEnv:
    """N vehicles on the tracking task, stepped in parallel in Rust."""

    def __new__(
        cls,
        scenario: Optional[_ScenarioSpec] = None,
        num_envs: int = 1,
        *,
        set: _Settings = None,
        preset: str = "learn",
        observation: Optional[str] = None,
        action: Optional[str] = None,
        max_rates: Optional[Sequence[float]] = None,
        rate_gains: Optional[Sequence[float]] = None,
        collective_span: Optional[float] = None,
        lookahead: Optional[int] = None,
        lookahead_stride: Optional[int] = None,
        reward: Optional[Mapping[str, float]] = None,
        limits: Union[Mapping[str, float], Literal[False], None] = None,
        randomize: Union[Mapping[str, float], Literal[False], None] = None,
        max_steps: Optional[int] = None,
        autoreset_mode: str = "next_step",
        threads: Optional[int] = None,
    ) -> "VecEnv": ...
    def reset(
        self,
        seed: Union[int, Sequence[Optional[int]], None] = None,
        *,
        randomize: Union[Mapping[str, float], Literal[False], None] = None,
    ) -> npt.NDArray[np.float32]:
        """Observations (N, observation_size); environment i seeded seed + i (a seed above
        2^64 - N is refused: the seeds never wrap) or seed[i] for a list of N."""
    @property
    def randomize(self) -> Dict[str, float]:
        """The ranges of the next resets' random start and vehicle."""
    def step(
        self, actions: npt.ArrayLike
    ) -> Tuple[
        npt.NDArray[np.float32],
        npt.NDArray[np.float64],
        npt.NDArray[np.bool_],
        npt.NDArray[np.bool_],
        Optional[npt.NDArray[np.float32]],
        Optional[npt.NDArray[np.bool_]],
    ]:
        """(obs, rewards, terminated, truncated, final_obs, final_mask); the last two only in
        same_step mode."""
    def step_into(
        self,
        actions: npt.ArrayLike,
        obs: npt.NDArray[np.float32],
        rewards: npt.NDArray[np.float64],
        terminated: npt.NDArray[np.bool_],
        truncated: npt.NDArray[np.bool_],
        final_obs: Optional[npt.NDArray[np.float32]] = None,
        final_mask: Optional[npt.NDArray[np.bool_]] = None,
    ) -> None:
        """step, writing into the caller's C-contiguous arrays (final_obs and final_mask in
        same_step mode only): no allocation, no copy."""
    @property
    def num_envs(self) -> int: ...
    @property
    def observation_size(self) -> int: ...
    @property
    def observation_names(self) -> List[str]: ...
    @property
    def autoreset_mode(self) -> str: ...
    @property
    def config(self) -> Dict[str, Any]: ...
    @property
    def ts(self) -> float: ...
    @property
    def seeds(self) -> List[int]: ...

def scenarios() -> Dict[str, str]:
    """The built-in scenarios: {name: description}."""

def controllers() -> List[str]:
    """The built-in controllers."""

@final
class SweepResult:
    """A flown sweep (``neuroquad.sweep``)."""

    @property
    def csv(self) -> str: ...
    @property
    def table(self) -> Dict[str, Any]: ...
    @property
    def stats(self) -> List[Dict[str, Any]]: ...
    @property
    def definition(self) -> Dict[str, Any]: ...
    def to_pandas(self) -> Any: ...
    def write(self, dir: Union[str, "os.PathLike[str]"]) -> "os.PathLike[str]": ...
    def __len__(self) -> int: ...

def sweep(
    scenario: str,
    runs: int,
    *,
    vary: Union[Sequence[str], Mapping[str, Any], None] = None,
    controllers: Union[str, Sequence[str], None] = None,
    set: _Settings = None,
    seed: Optional[int] = None,
    shard: Optional[str] = None,
    out: Union[str, "os.PathLike[str]", None] = None,
    resume: bool = False,
) -> SweepResult:
    """A Monte-Carlo sweep, as ``neuroquad sweep`` flies it."""

@final
class CompareResult:
    """Every controller on every scenario (``neuroquad.compare``)."""

    @property
    def summaries(self) -> List[Dict[str, Any]]: ...
    @property
    def markdown(self) -> str: ...
    @property
    def csv(self) -> str: ...
    @property
    def out(self) -> Optional["os.PathLike[str]"]: ...
    def to_pandas(self) -> Any: ...

def compare(
    scenarios: Union[_ScenarioSpec, Sequence[_ScenarioSpec], None] = None,
    controllers: Union[_Controller, Sequence[_Controller], None] = None,
    *,
    set: _Settings = None,
    out: Union[str, "os.PathLike[str]", None] = None,
    summaries_only: bool = False,
) -> CompareResult:
    """Every controller (built-in or Python) on every scenario, as ``neuroquad compare``."""
