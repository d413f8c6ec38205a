//! Error types of the planner: [`PlanError`] for path planning, [`TimingError`] for turning a
//! path into a trajectory. Each variant names the field and the values that explain it.

use lissom_collision::{CollisionError, Other, Violation};
use lissom_math::Real;

/// Why no path was returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// `start` or `goal` has the wrong number of joints.
    #[error("`{field}` has length {actual}, expected {expected}")]
    WrongLength {
        /// `"start"` or `"goal"`.
        field: &'static str,
        /// Number of joints of the arm.
        expected: usize,
        /// Length given.
        actual: usize,
    },
    /// `start` or `goal` has a NaN or infinite entry.
    #[error("`{field}[{joint}]` = {value} is not finite")]
    NotFinite {
        /// `"start"` or `"goal"`.
        field: &'static str,
        /// Joint index.
        joint: usize,
        /// The value.
        value: Real,
    },
    /// `start` or `goal` lies outside the joint position limits.
    #[error("`{field}[{joint}]` = {value} rad is outside the joint limits [{min}, {max}]")]
    OutsideLimits {
        /// `"start"` or `"goal"`.
        field: &'static str,
        /// Joint index.
        joint: usize,
        /// The value [rad].
        value: Real,
        /// Lower limit [rad].
        min: Real,
        /// Upper limit [rad].
        max: Real,
    },
    /// The start configuration is closer than the margin to something.
    #[error("start is in collision: {}", describe(.0))]
    StartInCollision(Violation),
    /// The goal configuration is closer than the margin to something.
    #[error("goal is in collision: {}", describe(.0))]
    GoalInCollision(Violation),
    /// The iteration budget ran out before the trees met.
    #[error("no path found within {iterations} iterations ({nodes} tree nodes)")]
    NoPathFound {
        /// Iterations spent (the budget).
        iterations: usize,
        /// Nodes in both trees together.
        nodes: usize,
    },
    /// A planner setting out of range.
    #[error("`{field}` = {value} is invalid: must be {rule}")]
    InvalidConfig {
        /// Setting name.
        field: &'static str,
        /// The value.
        value: Real,
        /// What it must satisfy.
        rule: &'static str,
    },
    /// The collision checker rejected its input (for example bad margins).
    #[error(transparent)]
    Collision(#[from] CollisionError),
}

/// Why a path could not be turned into a trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TimingError {
    /// The path has no waypoint.
    #[error("the path has no waypoint")]
    EmptyPath,
    /// The path's joint count differs from the arm's.
    #[error("the path has {actual} joints per waypoint, the arm {expected}")]
    WrongDofs {
        /// Joints of the arm.
        expected: usize,
        /// Joints of the path.
        actual: usize,
    },
    /// `speed_scale` outside (0, 1].
    #[error("`speed_scale` = {value} must be in (0, 1]")]
    SpeedScale {
        /// The value.
        value: Real,
    },
    /// The jerk-limited generator failed on a segment.
    #[error("segment {segment}: {source}")]
    Otg {
        /// Segment index (from waypoint `segment` to `segment + 1`).
        segment: usize,
        /// The generator's error.
        source: lissom_otg::PlanError,
    },
    /// Even stopping at every waypoint, the trajectory could not be proven clear (the path
    /// itself was not planned with these margins).
    #[error("segment {segment} is not clear: {}", describe(.violation))]
    NotClear {
        /// Segment index.
        segment: usize,
        /// Where the check failed (time from the segment start).
        violation: Violation,
    },
    /// The collision checker rejected its input.
    #[error(transparent)]
    Collision(#[from] CollisionError),
}

/// One line about a violation: what, how close, and the margin.
pub(crate) fn describe(v: &Violation) -> String {
    let what = match v.other {
        Other::Human(part) => format!("human {}", part.name()),
        Other::Obstacle(i) => format!("obstacle {i}"),
        Other::Link(l) => format!("link {l}"),
    };
    format!("link {} is {:.4} m from {what} (margin {:.4} m)", v.link, v.clearance_m, v.required_m)
}
