//! Joint-space motion planning for an arm next to a person, and jerk-limited trajectories
//! through the planned waypoints.
//!
//! * [`PathPlanner`]: the planner interface (plug in another planner by implementing it), with
//!   [`PlanningProblem`] (arm, scene of obstacles and person, start, goal, margins).
//! * [`RrtConnect`]: RRT-Connect with shortcutting, seeded ([`RrtConnectConfig::seed`]) and
//!   bounded by an iteration budget; every edge is proven clear by the swept path check of
//!   `lissom-collision`, so the returned path keeps the margins everywhere, not only at
//!   samples.
//! * [`time_parameterize`]: one jerk-limited trajectory through the waypoints, stopping at
//!   each or passing through where that is proven safe ([`WaypointTiming`]).
//! * [`PlannerReplanner`]: the controller's `Replanner` over any [`PathPlanner`]: the person's
//!   body capsules join the static scene, and the timed path becomes the controller's
//!   `JointTrajectory` (mode 3 switches to it).
//!
//! Planning runs outside the control cycle and may allocate; it reads no clock and no global
//! randomness. Failures are [`PlanError`] and [`TimingError`] values.

#![forbid(unsafe_code)]

mod error;
mod path;
mod problem;
mod replanner;
mod rng;
mod rrt_connect;
mod shortcut;
mod time_parameterize;
mod trajectory;

pub use error::{PlanError, TimingError};
pub use path::JointPath;
pub use problem::{PathPlanner, PlanningProblem};
pub use replanner::{PlannerReplanner, ReplanError, DEFAULT_SPEED_SCALE};
pub use rng::Rng;
pub use rrt_connect::{RrtConnect, RrtConnectConfig};
pub use shortcut::shortcut_path;
pub use time_parameterize::{time_parameterize, TimingConfig, WaypointTiming};
pub use trajectory::WaypointTrajectory;
