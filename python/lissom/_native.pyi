# Type stubs for the compiled extension `lissom._native` (crates/py). Every public name the
# module exports is listed here; python/tests/test_native_stub.py checks that.
from typing import Final, Literal, overload

import numpy as np
import numpy.typing as npt

__version__: Final[str]

_F64 = npt.NDArray[np.float64]
_ControlInterface = Literal["position", "velocity"]
_Synchronization = Literal["time", "time_if_necessary", "phase", "none"]
_DurationDiscretization = Literal["continuous", "discrete"]

# ---- errors (crates/py/src/errors.rs) ------------------------------------------------------

class LissomError(Exception):
    """Base of every lissom error."""

class InvalidInputError(LissomError, ValueError):
    """Input that cannot be used as given; the message names the field, index and value."""

    field: str | None
    dof: int | None
    value: float | None

class PlanningError(LissomError):
    """A valid problem for which no trajectory was found."""

    code: int

# ---- otg (crates/py/src/otg.rs) -----------------------------------------------------------

MAX_DOFS: Final[int]
RESULT_CODES: Final[dict[str, int]]

class Problem:
    """One planning problem: current state, target state, limits and options."""

    def __init__(
        self,
        *,
        current_position: npt.ArrayLike,
        current_velocity: npt.ArrayLike | None = None,
        current_acceleration: npt.ArrayLike | None = None,
        target_position: npt.ArrayLike | None = None,
        target_velocity: npt.ArrayLike | None = None,
        target_acceleration: npt.ArrayLike | None = None,
        max_velocity: npt.ArrayLike | None = None,
        max_acceleration: npt.ArrayLike,
        max_jerk: npt.ArrayLike,
        min_velocity: npt.ArrayLike | None = None,
        min_acceleration: npt.ArrayLike | None = None,
        enabled: npt.ArrayLike | None = None,
        control_interface: _ControlInterface = "position",
        synchronization: _Synchronization = "time",
        duration_discretization: _DurationDiscretization = "continuous",
        cycle_s: float | None = None,
        minimum_duration_s: float | None = None,
    ) -> None: ...
    @property
    def dofs(self) -> int: ...
    def validate(self) -> None: ...
    def copy(self) -> Problem: ...
    def __copy__(self) -> Problem: ...
    def __deepcopy__(self, memo: object) -> Problem: ...
    current_position: _F64
    current_velocity: _F64
    current_acceleration: _F64
    target_position: _F64
    target_velocity: _F64
    target_acceleration: _F64
    max_velocity: _F64
    max_acceleration: _F64
    max_jerk: _F64
    min_velocity: _F64 | None
    min_acceleration: _F64 | None
    enabled: npt.NDArray[np.bool_]
    control_interface: _ControlInterface
    synchronization: _Synchronization
    duration_discretization: _DurationDiscretization
    cycle_s: float | None
    minimum_duration_s: float | None

class Trajectory:
    """A planned trajectory: its duration, the state at any time and per-DoF details."""

    @property
    def dofs(self) -> int: ...
    @property
    def duration_s(self) -> float: ...
    @property
    def independent_min_durations_s(self) -> _F64: ...
    @property
    def profile_durations_s(self) -> _F64: ...
    def at(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def at_with_jerk(self, t_s: float) -> tuple[_F64, _F64, _F64, _F64]: ...
    def sample(self, times_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64]: ...
    def sample_with_jerk(self, times_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64, _F64]: ...
    def position_extrema(self) -> dict[str, _F64]: ...
    def segments(self, dof: int) -> tuple[_F64, _F64]: ...
    def knots(self, dof: int) -> tuple[_F64, _F64, _F64]: ...

class UpdateResult:
    """What one `Generator.update` produced."""

    @property
    def code(self) -> int: ...
    @property
    def ok(self) -> bool: ...
    @property
    def finished(self) -> bool: ...
    @property
    def time_s(self) -> float: ...
    @property
    def new_calculation(self) -> bool: ...
    @property
    def new_position(self) -> _F64: ...
    @property
    def new_velocity(self) -> _F64: ...
    @property
    def new_acceleration(self) -> _F64: ...
    @property
    def new_jerk(self) -> _F64: ...
    def pass_to_input(self, problem: Problem) -> None: ...

class Generator:
    """The online loop: call `update(problem)` once per control cycle."""

    def __init__(self, *, dofs: int = 7, cycle_s: float = 0.01) -> None: ...
    @property
    def dofs(self) -> int: ...
    @property
    def cycle_s(self) -> float: ...
    @property
    def time_s(self) -> float: ...
    @property
    def trajectory(self) -> Trajectory: ...
    def reset(self) -> None: ...
    def update(self, problem: Problem) -> UpdateResult: ...
    def pass_to_input(self, problem: Problem) -> None: ...

def plan(problem: Problem) -> Trajectory: ...
@overload
def plan_batch(
    *,
    current_position: npt.ArrayLike,
    current_velocity: npt.ArrayLike | None = None,
    current_acceleration: npt.ArrayLike | None = None,
    target_position: npt.ArrayLike | None = None,
    target_velocity: npt.ArrayLike | None = None,
    target_acceleration: npt.ArrayLike | None = None,
    max_velocity: npt.ArrayLike | None = None,
    max_acceleration: npt.ArrayLike,
    max_jerk: npt.ArrayLike,
    min_velocity: npt.ArrayLike | None = None,
    min_acceleration: npt.ArrayLike | None = None,
    enabled: npt.ArrayLike | None = None,
    control_interface: _ControlInterface = "position",
    synchronization: _Synchronization = "time",
    duration_discretization: _DurationDiscretization = "continuous",
    cycle_s: float | None = None,
    minimum_duration_s: float | npt.ArrayLike | None = None,
    threads: int = 1,
    trajectories: Literal[False] = False,
) -> tuple[_F64, npt.NDArray[np.int32]]: ...
@overload
def plan_batch(
    *,
    current_position: npt.ArrayLike,
    current_velocity: npt.ArrayLike | None = None,
    current_acceleration: npt.ArrayLike | None = None,
    target_position: npt.ArrayLike | None = None,
    target_velocity: npt.ArrayLike | None = None,
    target_acceleration: npt.ArrayLike | None = None,
    max_velocity: npt.ArrayLike | None = None,
    max_acceleration: npt.ArrayLike,
    max_jerk: npt.ArrayLike,
    min_velocity: npt.ArrayLike | None = None,
    min_acceleration: npt.ArrayLike | None = None,
    enabled: npt.ArrayLike | None = None,
    control_interface: _ControlInterface = "position",
    synchronization: _Synchronization = "time",
    duration_discretization: _DurationDiscretization = "continuous",
    cycle_s: float | None = None,
    minimum_duration_s: float | npt.ArrayLike | None = None,
    threads: int = 1,
    trajectories: Literal[True],
) -> tuple[_F64, npt.NDArray[np.int32], list[Trajectory | None]]: ...

# ---- frames (crates/py/src/frames.rs) -----------------------------------------------------

MAX_FRAMES: Final[int]
FRAME_HISTORY_LEN: Final[int]

class FrameLookupError(LissomError):
    """A lookup that cannot be answered; `kind` is 'disconnected', 'time_out_of_range' or 'no_data'."""

    kind: str

class FrameGraph:
    """A fixed-capacity tree of named frames with static or time-stamped edges."""

    def __init__(self, *, max_extrapolation_s: float = 0.0) -> None: ...
    def add_root(self, name: str) -> None: ...
    def add_static(self, name: str, parent: str, parent_from_frame: npt.ArrayLike) -> None: ...
    def add_stamped(self, name: str, parent: str) -> None: ...
    def set_static(self, name: str, parent_from_frame: npt.ArrayLike) -> None: ...
    def set_transform(self, name: str, t_s: float, parent_from_frame: npt.ArrayLike) -> None: ...
    def lookup(self, a: str, b: str, t_s: float) -> _F64: ...
    def parent(self, name: str) -> str | None: ...
    def __len__(self) -> int: ...
    def __contains__(self, name: str) -> bool: ...

def so3_exp(rotation_vector: npt.ArrayLike) -> _F64: ...
def so3_log(rotation: npt.ArrayLike) -> _F64: ...
def so3_left_jacobian(rotation_vector: npt.ArrayLike) -> _F64: ...
def se3_exp(twist: npt.ArrayLike) -> _F64: ...
def se3_log(pose: npt.ArrayLike) -> _F64: ...
def point_in_parent(
    parent_from_frame: npt.ArrayLike,
    *,
    linear_velocity: npt.ArrayLike | None = None,
    angular_velocity: npt.ArrayLike | None = None,
    linear_acceleration: npt.ArrayLike | None = None,
    angular_acceleration: npt.ArrayLike | None = None,
    point_position: npt.ArrayLike,
    point_velocity: npt.ArrayLike | None = None,
    point_acceleration: npt.ArrayLike | None = None,
) -> tuple[_F64, _F64, _F64]: ...
def point_in_frame(
    parent_from_frame: npt.ArrayLike,
    *,
    linear_velocity: npt.ArrayLike | None = None,
    angular_velocity: npt.ArrayLike | None = None,
    linear_acceleration: npt.ArrayLike | None = None,
    angular_acceleration: npt.ArrayLike | None = None,
    point_position: npt.ArrayLike,
    point_velocity: npt.ArrayLike | None = None,
    point_acceleration: npt.ArrayLike | None = None,
) -> tuple[_F64, _F64, _F64]: ...
def compose_motion(
    parent_from_frame: npt.ArrayLike,
    frame_from_child: npt.ArrayLike,
    *,
    linear_velocity: npt.ArrayLike | None = None,
    angular_velocity: npt.ArrayLike | None = None,
    linear_acceleration: npt.ArrayLike | None = None,
    angular_acceleration: npt.ArrayLike | None = None,
    child_linear_velocity: npt.ArrayLike | None = None,
    child_angular_velocity: npt.ArrayLike | None = None,
    child_linear_acceleration: npt.ArrayLike | None = None,
    child_angular_acceleration: npt.ArrayLike | None = None,
) -> tuple[_F64, _F64, _F64, _F64, _F64]: ...

# ---- tracking (crates/py/src/tracking.rs) -------------------------------------------------

TRACKER_HISTORY_LEN: Final[int]
_MotionModel = Literal["constant_velocity", "constant_acceleration"]
_TrackStatus = Literal["uninitialized", "tracking", "lost"]
_Outcome = Literal["initialized", "accepted", "outlier", "too_old"]

class TrackingError(LissomError):
    """The tracker cannot answer; `kind` is 'not_initialized', 'too_old' or 'numerical'."""

    kind: str

class PositionTracker:
    """Kalman filter on a target's position (constant velocity or constant acceleration)."""

    def __init__(
        self,
        *,
        measurement_noise_m: float = 0.005,
        process_noise: float = 1.0,
        model: _MotionModel = "constant_velocity",
        initial_velocity_std_m_s: float = 1.0,
        initial_acceleration_std_m_s2: float = 5.0,
        gate_probability: float = 0.9999,
        lost_after_s: float = 0.5,
        restart_after_outliers: int = 3,
    ) -> None: ...
    def update(
        self, t_s: float, position: npt.ArrayLike, covariance: npt.ArrayLike | None = None
    ) -> bool: ...
    def predict(self, t_s: float) -> tuple[_F64, _F64]: ...
    def predict_state(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def covariance(self, t_s: float) -> _F64: ...
    def status(self, t_s: float) -> _TrackStatus: ...
    def reset(self) -> None: ...
    @property
    def last_outcome(self) -> _Outcome | None: ...
    @property
    def last_mahalanobis2(self) -> float | None: ...
    @property
    def last_accepted_s(self) -> float | None: ...
    @property
    def counts(self) -> dict[str, int]: ...
    @property
    def gate_threshold(self) -> float: ...
    @property
    def model(self) -> _MotionModel: ...
    @property
    def state_dim(self) -> int: ...
    @property
    def measurement_noise_m(self) -> float: ...
    @property
    def process_noise(self) -> float: ...
    @property
    def lost_after_s(self) -> float: ...

class PoseTracker:
    """Kalman filter on a target's pose: position filter plus an error-state filter on SO(3)."""

    def __init__(
        self,
        *,
        measurement_noise_m: float = 0.005,
        measurement_noise_rad: float = 0.02,
        process_noise: float = 1.0,
        angular_process_noise: float = 1.0,
        model: _MotionModel = "constant_velocity",
        initial_velocity_std_m_s: float = 1.0,
        initial_acceleration_std_m_s2: float = 5.0,
        initial_angular_velocity_std_rad_s: float = 1.0,
        gate_probability: float = 0.9999,
        lost_after_s: float = 0.5,
        restart_after_outliers: int = 3,
    ) -> None: ...
    def update(
        self,
        t_s: float,
        parent_from_object: npt.ArrayLike,
        position_covariance: npt.ArrayLike | None = None,
        rotation_covariance: npt.ArrayLike | None = None,
    ) -> bool: ...
    def predict(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def frame_motion(self, t_s: float) -> tuple[_F64, _F64, _F64, _F64, _F64]: ...
    def covariance(self, t_s: float) -> tuple[_F64, _F64]: ...
    def status(self, t_s: float) -> _TrackStatus: ...
    def reset(self) -> None: ...
    @property
    def last_outcome(self) -> _Outcome | None: ...
    @property
    def last_mahalanobis2(self) -> float | None: ...
    @property
    def last_accepted_s(self) -> float | None: ...
    @property
    def counts(self) -> dict[str, int]: ...
    @property
    def gate_threshold(self) -> float: ...
    @property
    def model(self) -> _MotionModel: ...
