//! The reactive trajectory controller of He, Sidobre and Zhao (2015), sections 2 to 4: a
//! controller that runs every cycle, follows a planned hand-over motion while the person
//! moves, pauses when the person is not ready, stops before it hits anyone, and asks for a
//! new plan when its plan no longer fits.
//!
//! * [`Controller::step`] is the one entry point: an [`Observation`] in, a [`Command`] out,
//!   a [`Status`] returned. It does not allocate, panic or read a clock.
//! * [`ControlPrimitive`]: the paper's 5-tuple (segment, cost, task frame, mode, stop
//!   condition), plain data; [`segment_main_trajectory`] builds them from a main trajectory
//!   and the [`CostMaps`] of the person (figure 6).
//! * The three modes ([`Mode`]): target tracking, trajectory tracking in a moving frame, and
//!   trajectory switch; all through a jerk-limited time law ([`TimeLaw`]) and a joint guard
//!   ([`JointGuard`]) that keeps the joint limits and is also the stop.
//! * The supervisor ([`SupervisorState`], [`supervisor::TRANSITIONS`]) and its [`EventLog`].
//! * [`ClearanceMonitor`] and [`Replanner`] are what the controller needs from a collision
//!   checker and a planner; [`CapsuleClearance`] is a small built-in monitor and
//!   [`CollisionClearance`] the one over lissom-collision (with a swept check).

#![forbid(unsafe_code)]
// `!(x > 0.0)` is how a check rejects NaN along with the out-of-range values; `x <= 0.0`
// would let NaN through.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod checks;
mod collision_monitor;
mod config;
mod controller;
mod costmap;
mod events;
mod guard;
mod io;
mod modes;
mod monitor;
mod monitors;
mod primitive;
mod segmentation;
pub mod supervisor;
mod switch;
mod timelaw;
mod trajectory;

pub use collision_monitor::{model_with_tool, CollisionClearance, DEFAULT_GRIPPER_LINKS};
pub use config::{
    CartesianLimits, ConfigError, ControllerConfig, JointLimitSet, PersonReach, SeparationConfig, Thresholds,
    TimeLawLimits, Timeouts, MAX_JOINTS,
};
pub use controller::Controller;
pub use costmap::{CostConfig, CostKind, CostMaps, Costs};
pub use events::{Event, EventKind, EventLog, ReplanCause, SuspendCause, EVENT_LOG_LEN};
pub use guard::JointGuard;
pub use io::{
    BodyCapsule, CapsuleKind, Command, Human, Observation, PlanUpdate, Status, Vec3, VisionMeasurement,
    MAX_BODY_CAPSULES,
};
pub use lissom_math::Real;
pub use monitor::{segment_distance, CapsuleClearance, CapsuleGrowth, ClearanceMonitor, Replanner};
pub use primitive::{ControlPrimitive, CostMonitor, Mode, Segment, StopCondition, TaskFrame, MAX_PRIMITIVES};
pub use segmentation::{segment_main_trajectory, Cuts, SegmentationConfig, SegmentationError};
pub use supervisor::SupervisorState;
pub use timelaw::TimeLaw;
pub use trajectory::{JointState, JointTrajectory, TrajectoryError, MAX_PIECES};
