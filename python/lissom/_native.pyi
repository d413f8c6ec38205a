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
    """A valid problem for which no trajectory was found.

    With ``code == POSITION_LIMIT_UNAVOIDABLE`` (-102) a trajectory was found, one that must
    leave a position limit: it is in ``trajectory``, and ``dof``, ``limit``, ``reach`` (how
    far out it goes) and ``two_sided`` (both limits are in play: braking short of one swings
    the DoF past the other) say which and why.
    """

    code: int
    trajectory: Trajectory
    dof: int
    limit: float
    reach: float
    two_sided: bool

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
        min_position: npt.ArrayLike | None = None,
        max_position: npt.ArrayLike | None = None,
        waypoints: npt.ArrayLike | None = None,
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
    min_position: _F64 | None
    max_position: _F64 | None
    # Intermediate waypoints, shape (k, dofs) with k <= 16; `plan` passes through them.
    waypoints: _F64 | None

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
    @property
    def position_limit_recovery_s(self) -> float | None: ...
    def at(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def at_with_jerk(self, t_s: float) -> tuple[_F64, _F64, _F64, _F64]: ...
    def sample(self, times_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64]: ...
    def sample_with_jerk(self, times_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64, _F64]: ...
    def position_extrema(self) -> dict[str, _F64]: ...
    def segments(self, dof: int) -> tuple[_F64, _F64]: ...
    def knots(self, dof: int) -> tuple[_F64, _F64, _F64]: ...
    @property
    def waypoint_times_s(self) -> _F64: ...
    @property
    def waypoint_velocities(self) -> _F64: ...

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
    min_position: npt.ArrayLike | None = None,
    max_position: npt.ArrayLike | None = None,
    waypoints: npt.ArrayLike | None = None,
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
    min_position: npt.ArrayLike | None = None,
    max_position: npt.ArrayLike | None = None,
    waypoints: npt.ArrayLike | None = None,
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
_ImmModeModel = Literal["constant_velocity", "constant_acceleration", "oscillator"]
_PositionModel = Literal["constant_velocity", "constant_acceleration", "imm"]
_TrackStatus = Literal["uninitialized", "tracking", "lost"]
_Outcome = Literal["initialized", "accepted", "outlier", "too_old"]

class TrackingError(LissomError):
    """The tracker cannot answer; `kind` is 'not_initialized', 'too_old' or 'numerical'."""

    kind: str

class PositionTracker:
    """Kalman filter on a target's position (constant velocity, constant acceleration, or an
    interacting multiple model bank of them)."""

    def __init__(
        self,
        *,
        measurement_noise_m: float = 0.005,
        process_noise: float | None = None,
        model: _PositionModel = "constant_velocity",
        initial_velocity_std_m_s: float = 1.0,
        initial_acceleration_std_m_s2: float | None = None,
        gate_probability: float = 0.9999,
        lost_after_s: float = 0.5,
        restart_after_outliers: int = 3,
        imm_modes: Sequence[tuple[_ImmModeModel, float, float]] | None = None,
    ) -> None: ...
    def update(
        self, t_s: float, position: npt.ArrayLike, covariance: npt.ArrayLike | None = None
    ) -> bool: ...
    def predict(self, t_s: float) -> tuple[_F64, _F64]: ...
    def predict_state(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def covariance(self, t_s: float) -> _F64: ...
    def mode_probabilities(self, t_s: float) -> _F64: ...
    def oscillator_frequency_hz(self, t_s: float) -> float | None: ...
    @staticmethod
    def swaying_imm_modes(quiet_process_noise: float = 1e-5) -> list[tuple[_ImmModeModel, float, float]]: ...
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
    def model(self) -> _PositionModel: ...
    @property
    def imm_modes(self) -> list[tuple[_ImmModeModel, float, float]]: ...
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

# ---- collision (crates/py/src/collision.rs) ------------------------------------------------

HUMAN_JOINT_NAMES: Final[list[str]]
BODY_PART_NAMES: Final[list[str]]
DEFAULT_HUMAN_RADII: Final[list[float]]

class CollisionWorld:
    """The arm, static obstacles and a person; clearance and swept checks."""

    def __init__(self, arm: object, world_from_base: npt.ArrayLike) -> None: ...
    @property
    def dofs(self) -> int: ...
    @property
    def obstacle_count(self) -> int: ...
    @property
    def self_collision_pairs(self) -> list[tuple[int, int]]: ...
    def add_box(self, world_from_box: npt.ArrayLike, half_extents_m: npt.ArrayLike) -> int: ...
    def add_capsule(self, a_in_world: npt.ArrayLike, b_in_world: npt.ArrayLike, radius_m: float) -> int: ...
    def clear_obstacles(self) -> None: ...
    def set_human(self, joints: npt.ArrayLike, radii: npt.ArrayLike) -> None: ...
    def clear_human(self) -> None: ...
    def human_capsules(self) -> list[tuple[str, _F64, _F64, float]]: ...
    def clearance(
        self, q: npt.ArrayLike, *, check_self: bool = False
    ) -> dict[str, dict[str, object] | None]: ...
    def sweep_path(
        self,
        configurations: npt.ArrayLike,
        *,
        human_margin_m: float,
        obstacle_margin_m: float,
        self_margin_m: float | None = None,
        max_bisections: int = 6,
    ) -> dict[str, object]: ...
    def sweep_trajectory(
        self,
        trajectory: object,
        t_start_s: float,
        horizon_s: float,
        step_s: float,
        *,
        human_margin_m: float,
        obstacle_margin_m: float,
        self_margin_m: float | None = None,
        human_speed_m_s: float = 0.0,
        max_bisections: int = 6,
    ) -> dict[str, object]: ...

# ---- planner (crates/py/src/planner.rs) ----------------------------------------------------

class PathPlanningError(LissomError):
    """A valid planning request without a path."""

class StartInCollisionError(PathPlanningError):
    """The start configuration is closer than the margin to something (`violation`)."""

    violation: dict[str, object]

class GoalInCollisionError(PathPlanningError):
    """The goal configuration is closer than the margin to something (`violation`)."""

    violation: dict[str, object]

class NoPathFoundError(PathPlanningError):
    """No path within the iteration budget (`iterations`, `nodes`)."""

    iterations: int
    nodes: int

class WaypointTrajectory:
    """A jerk-limited trajectory through waypoints."""

    @property
    def duration_s(self) -> float: ...
    @property
    def dofs(self) -> int: ...
    @property
    def waypoint_times_s(self) -> _F64: ...
    @property
    def waypoint_velocities(self) -> _F64: ...
    @property
    def stops(self) -> int: ...
    def sample(self, t_s: npt.ArrayLike) -> tuple[_F64, _F64, _F64]: ...

def plan_path(
    world: CollisionWorld,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    *,
    seed: int,
    max_iterations: int = 5000,
    step_rad: float = 0.3,
    shortcut_iterations: int = 200,
    human_margin_m: float = 0.05,
    obstacle_margin_m: float = 0.02,
    self_margin_m: float | None = None,
    max_bisections: int = 6,
) -> _F64: ...
def time_parameterize(
    world: CollisionWorld,
    path: npt.ArrayLike,
    *,
    pass_through: bool = True,
    speed_scale: float = 1.0,
    check_step_s: float = 0.05,
    human_margin_m: float = 0.05,
    obstacle_margin_m: float = 0.02,
    self_margin_m: float | None = None,
    max_bisections: int = 6,
) -> WaypointTrajectory: ...

# ---- controller (crates/py/src/controller.rs) ----------------------------------------------
from collections.abc import Sequence  # noqa: E402
from typing import Any  # noqa: E402

class JointPlan:
    @property
    def duration_s(self) -> float: ...
    @property
    def n_pieces(self) -> int: ...
    def sample(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def then(self, other: JointPlan) -> JointPlan: ...

class ControllerCommand:
    q: _F64
    qd: _F64
    qdd: _F64
    status: str
    status_code: int
    state: str
    mode: str | None
    primitive: int | None
    last_event: tuple[float, str, int] | None
    speed_factor: float
    clearance_m: float
    separation_slack_m: float
    handover_slack_m: float
    replan_requested: bool
    frame: str | None
    cost_at_tool: float
    target: _F64 | None
    step_ns: int

class Human:
    """The person in the robot base frame, converted once from arrays (reuse it while it is the
    newest perception): capsule ends ``a``, ``b`` ``(k, 3)``, ``radius_m`` ``(k,)``, ``kinds``
    (``"limb"``, ``"body"``, ``"offering"``; all limbs when None). Wrong shapes and non-finite
    points raise InvalidInputError naming the field."""

    def __init__(
        self,
        t_s: float,
        head: npt.ArrayLike,
        gaze: npt.ArrayLike,
        shoulder: npt.ArrayLike,
        a: npt.ArrayLike,
        b: npt.ArrayLike,
        radius_m: npt.ArrayLike,
        kinds: Sequence[str] | None = None,
        looking: bool | None = None,
    ) -> None: ...
    @property
    def t_s(self) -> float: ...
    @property
    def n_capsules(self) -> int: ...
    @property
    def kinds(self) -> list[str]: ...
    def arrays(self) -> tuple[_F64, _F64, _F64]: ...

class Controller:
    def __init__(
        self,
        robot: Any,  # lissom.robot.RobotModel
        q0: Sequence[float],
        cycle_s: float = 0.01,
        *,
        cartesian_velocity_max_m_s: float | None = None,
        cartesian_acceleration_max_m_s2: float | None = None,
        cartesian_jerk_max_m_s3: float | None = None,
        stop_clearance_m: float | None = None,
        slow_clearance_m: float | None = None,
        external_torque_n_m: Sequence[float] | None = None,
        target_lost_s: float | None = None,
        max_suspended_s: float | None = None,
        max_primitive_s: float | None = None,
        measurement_noise_m: float | None = None,
        process_noise: float | None = None,
        tracker_model: _PositionModel | None = None,
        limb_speed_m_s: float | None = None,
        body_speed_m_s: float | None = None,
        offering_speed_m_s: float | None = None,
        limb_acceleration_m_s2: float | None = None,
        body_acceleration_m_s2: float | None = None,
        backoff_after_s: float | None = None,
        backoff_closing_m_s: float | None = None,
        backoff_speed_m_s: float | None = None,
        reaction_s: float | None = None,
        handover_speed_m_s: float | None = None,
        handover_clearance_m: float | None = None,
        handover_zone_m: float | None = None,
        tool_capsules: Sequence[tuple[Sequence[float], Sequence[float], float]] | None = None,
        gripper_links: int | None = None,
    ) -> None: ...
    def track(self, offset: npt.ArrayLike | None = None, stop_distance_m: float | None = None) -> None: ...
    def plan_waypoints(self, waypoints: npt.ArrayLike, speed_fraction: float = 0.5) -> JointPlan: ...
    def plan_from(
        self,
        q: Sequence[float],
        qd: Sequence[float],
        qdd: Sequence[float],
        goal: Sequence[float],
        speed_fraction: float = 0.5,
    ) -> JointPlan: ...
    def set_segmentation(
        self,
        *,
        interaction_cost: float | None = None,
        grasp_distance_m: float | None = None,
        approach_limit_fraction: float | None = None,
        entry_tolerance_m: float | None = None,
        entry_speed_m_s: float | None = None,
    ) -> None: ...
    def step(
        self,
        t_s: float,
        q: npt.ArrayLike,
        qd: npt.ArrayLike,
        *,
        tau_ext: npt.ArrayLike | None = None,
        vision: Sequence[tuple[float, npt.ArrayLike]] | None = None,
        human: Human | Any | None = None,  # also lissom.controller.Human or its as_dict()
        new_plan: JointPlan | None = None,
        plan_t1_s: float | None = None,
        object_in_base: npt.ArrayLike | None = None,
    ) -> ControllerCommand: ...
    def reset(self) -> None: ...
    def set_planner(
        self,
        world: CollisionWorld | None = None,
        *,
        seed: int = 0,
        max_iterations: int = 5000,
        step_rad: float = 0.3,
        shortcut_iterations: int = 200,
        human_margin_m: float = 0.05,
        obstacle_margin_m: float = 0.02,
        self_margin_m: float | None = None,
        max_bisections: int = 6,
        pass_through: bool = True,
        speed_scale: float = 0.5,
        check_step_s: float = 0.05,
        offering_margin_m: float | None = None,
    ) -> None: ...
    @property
    def has_planner(self) -> bool: ...
    def replan(self, goal: Sequence[float], human: dict[str, Any] | None = None) -> JointPlan: ...
    def predict_switch_state(self, t1_s: float) -> tuple[float, _F64, _F64, _F64] | None: ...
    @property
    def status(self) -> str: ...
    @property
    def state(self) -> str: ...
    @property
    def mode(self) -> str | None: ...
    @property
    def active_primitive(self) -> int | None: ...
    @property
    def n_primitives(self) -> int: ...
    @property
    def last_event(self) -> tuple[float, str, int] | None: ...
    def events(self) -> list[tuple[float, str, int]]: ...
    def config(self) -> dict[str, Any]: ...

# --- robot models and kinematics (crates/py/src/robot.rs) ---

class IkError(LissomError):
    """Inverse kinematics did not converge (unreachable target or iteration limit)."""

class RobotModel:
    """A serial arm: joint limits, link capsules, forward and inverse kinematics."""

    @property
    def name(self) -> str: ...
    @property
    def dofs(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]: ...
    @property
    def link_masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def capsules(self) -> list[Any]: ...
    @property
    def joint_limits(self) -> dict[str, npt.NDArray[np.float64]]: ...
    def urdf(self) -> str: ...
    def mjcf(self) -> str: ...
    def fk(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def link_poses(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def jacobian(self, q: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def jdot_qdot(self, q: npt.ArrayLike, qdot: npt.ArrayLike) -> npt.NDArray[np.float64]: ...
    def manipulability(self, q: npt.ArrayLike) -> float: ...
    def ik(
        self,
        base_from_target: npt.ArrayLike,
        q_seed: npt.ArrayLike,
        *,
        position_tolerance_m: float = 1e-6,
        rotation_tolerance_rad: float = 1e-5,
        max_iterations: int = 200,
    ) -> Any: ...
    def velocity_ik(
        self,
        q: npt.ArrayLike,
        twist: npt.ArrayLike,
        *,
        singular_value_threshold: float = 0.05,
        damping_max: float = 0.05,
        joint_centering_gain_per_s: float = 0.0,
    ) -> Any: ...
    def acceleration_ik(
        self,
        q: npt.ArrayLike,
        qdot: npt.ArrayLike,
        acceleration: npt.ArrayLike,
        *,
        singular_value_threshold: float = 0.05,
        damping_max: float = 0.05,
    ) -> Any: ...

def lwr4() -> RobotModel: ...
def iiwa7() -> RobotModel: ...
def robot_from_urdf(text: str) -> RobotModel: ...

# --- Cartesian OTG (crates/py/src/cartesian.rs) ---

class CartesianTrajectory:
    """An offline Cartesian trajectory; `at` returns (base_from_tool, twist, acceleration)."""

    @property
    def duration_s(self) -> float: ...
    def at(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...

class CartesianGenerator:
    """Online Cartesian OTG toward a (moving) target pose."""

    def __init__(
        self,
        *,
        max_linear_velocity_m_s: float,
        max_linear_acceleration_m_s2: float,
        max_linear_jerk_m_s3: float,
        max_angular_velocity_rad_s: float,
        max_angular_acceleration_rad_s2: float,
        max_angular_jerk_rad_s3: float,
    ) -> None: ...
    def update(
        self,
        *,
        current_base_from_tool: npt.ArrayLike,
        current_twist_in_base: npt.ArrayLike,
        current_acceleration_in_base: npt.ArrayLike,
        target_base_from_tool: npt.ArrayLike,
        target_twist_in_base: npt.ArrayLike,
        target_acceleration_in_base: npt.ArrayLike,
        cycle_s: float,
    ) -> tuple[_F64, _F64, _F64, float, bool, bool]: ...
    def sample(self, t_s: float) -> tuple[_F64, _F64, _F64]: ...
    def reset(self) -> None: ...
    @property
    def limits(self) -> dict[str, float]: ...

def cartesian_plan(
    *,
    current_base_from_tool: npt.ArrayLike,
    current_twist_in_base: npt.ArrayLike,
    current_acceleration_in_base: npt.ArrayLike,
    target_base_from_tool: npt.ArrayLike,
    target_twist_in_base: npt.ArrayLike,
    target_acceleration_in_base: npt.ArrayLike,
    max_linear_velocity_m_s: float,
    max_linear_acceleration_m_s2: float,
    max_linear_jerk_m_s3: float,
    max_angular_velocity_rad_s: float,
    max_angular_acceleration_rad_s2: float,
    max_angular_jerk_rad_s3: float,
) -> CartesianTrajectory: ...
