//! The controller's [`Replanner`] on top of a [`PathPlanner`]: when the supervisor is asked
//! for a new plan, it plans a collision-free path from the controller's state (at rest) to the
//! goal among the static obstacles and the person as last perceived, and hands back a
//! jerk-limited [`JointTrajectory`] through the path's waypoints that the controller accepts
//! in mode 3.
//!
//! The controller's [`Human`] is a list of up to `MAX_BODY_CAPSULES` capsules of any layout,
//! a `lissom_collision::HumanBody` exactly eight fixed parts, so the person enters the scene
//! as capsule obstacles after the static ones (as in the controller's `CollisionClearance`).
//! Obstacles all get the obstacle margin; to keep the person's own margin, each person
//! capsule's radius is grown by `human_margin_m - obstacle_margin_m`. The distance between
//! two capsules is the distance of their axes minus both radii, so "the arm keeps the obstacle
//! margin from the grown capsule" is exactly "the arm keeps the human margin from the person".
//! Capsules of the offering arm keep `offering_margin_m` instead.
//! When the human margin is the smaller one and a radius would shrink below zero it is held
//! at zero, which only makes the check stricter.

use lissom_collision::{Arm, Obstacle, Scene, SweepConfig, WorldCapsule};
use lissom_controller::{
    CapsuleKind, Human, JointLimitSet, JointState, JointTrajectory, Replanner, TrajectoryError,
};
use lissom_kinematics::RobotModel;
use lissom_math::Real;
use nalgebra::Point3;

use crate::error::{PlanError, TimingError};
use crate::problem::{PathPlanner, PlanningProblem};
use crate::time_parameterize::{time_parameterize, TimingConfig};

/// Why the replanner returned no trajectory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ReplanError {
    /// The model passed in is not the one the replanner's arm was built from.
    #[error("the model has {actual} joints, the replanner's arm {expected}")]
    WrongModel {
        /// Joints of the replanner's arm.
        expected: usize,
        /// Joints of the model passed in.
        actual: usize,
    },
    /// The start state moves: a replan starts where the arm holds (after a stop or a
    /// suspension), and the trajectory starts at rest.
    #[error("`start.{field}[{joint}]` = {value} is not at rest (tolerance {tolerance})")]
    StartNotAtRest {
        /// `"qd"` or `"qdd"`.
        field: &'static str,
        /// Joint index.
        joint: usize,
        /// The value [rad/s or rad/s^2].
        value: Real,
        /// The largest magnitude taken as rest.
        tolerance: Real,
    },
    /// A body capsule of the person could not become a scene capsule (non-finite end,
    /// negative radius): where the person is, is not known.
    #[error("person capsule {index}: {source}")]
    Person {
        /// Index in `Human::body()`.
        index: usize,
        /// The collision crate's error.
        source: lissom_collision::CollisionError,
    },
    /// No path: bad or colliding start or goal, or the planner's budget ran out.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The path could not be timed.
    #[error(transparent)]
    Timing(#[from] TimingError),
    /// The timed segments did not make a controller trajectory (for example more than
    /// `lissom_controller::MAX_PIECES` of them).
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
    /// The trajectory exceeds the controller's joint limits (limits tighter than the model's,
    /// which the timing uses).
    #[error("the trajectory exceeds joint {joint}'s limits by {excess}")]
    Limits {
        /// Joint index.
        joint: usize,
        /// Largest excess (position, velocity, acceleration or jerk).
        excess: Real,
    },
}

/// The default fraction of the velocity limits the plan uses. The controller changes the time
/// law of the plan it runs (slow-down near the person, resume), which adds `v * rate_dot` to
/// the acceleration; a plan at the full limits leaves its joint guard no room for that, and the
/// arm lags behind the reference (off the planned path, and settling on the goal after the
/// plan's time: the controller's `Done` waits for the arrival, `FaultNotArrived` after
/// `settle_timeout_s`).
pub const DEFAULT_SPEED_SCALE: Real = 0.5;

/// A [`Replanner`] over a [`PathPlanner`], the arm and the static scene.
#[derive(Debug, Clone)]
pub struct PlannerReplanner<P: PathPlanner> {
    /// The path planner.
    pub planner: P,
    /// How the path is timed (its `clearance` is set to the replanner's at every call).
    pub timing: TimingConfig,
    /// The limits the controller checks a plan against (default: the model's).
    pub limits: JointLimitSet,
    /// Largest |velocity| [rad/s] and |acceleration| [rad/s^2] of a start taken as rest.
    pub rest_tolerance: Real,
    /// The margin kept from the person's capsules of kind [`CapsuleKind::Offering`] [m]
    /// (default: the human margin). A hand-over's goal lies next to the offering hand, within
    /// the margin the rest of the person gets, but the path there must not brush that arm.
    pub offering_margin_m: Real,
    arm: Arm,
    clearance: SweepConfig,
    scene: Scene,
    n_static: usize,
}

impl<P: PathPlanner> PlannerReplanner<P> {
    /// A replanner for `arm` among `obstacles` (world frame, the arm's base at
    /// `arm.world_from_base()`), keeping the margins of `clearance` (its `human_margin_m` from
    /// the person, `obstacle_margin_m` from the obstacles). Timing passes through waypoints at
    /// [`DEFAULT_SPEED_SCALE`]; the limits are the model's.
    pub fn new(planner: P, arm: Arm, obstacles: Vec<Obstacle>, clearance: SweepConfig) -> Self {
        let n_static = obstacles.len();
        Self {
            planner,
            timing: TimingConfig {
                speed_scale: DEFAULT_SPEED_SCALE,
                ..TimingConfig::pass_through(clearance)
            },
            limits: JointLimitSet::from_model(arm.model()),
            rest_tolerance: 1e-6,
            offering_margin_m: clearance.human_margin_m,
            arm,
            clearance,
            scene: Scene::new(obstacles),
            n_static,
        }
    }

    /// The arm.
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The margins paths keep.
    pub fn clearance(&self) -> &SweepConfig {
        &self.clearance
    }

    /// The scene of the last call: the static obstacles, then the person's capsules grown by
    /// the margin difference (see the module docs).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Replace the person in the scene by `human`'s capsules (base frame, moved into the world
    /// frame with the arm's base pose), or remove them.
    fn set_person(&mut self, human: Option<&Human>) -> Result<(), ReplanError> {
        self.scene.obstacles.truncate(self.n_static);
        let Some(human) = human else {
            return Ok(());
        };
        let obstacle_m = self.clearance.obstacle_margin_m;
        let world_from_base = *self.arm.world_from_base();
        for (index, (c, kind)) in human.body().iter().zip(human.capsule_kinds()).enumerate() {
            let margin_m = if *kind == CapsuleKind::Offering {
                self.offering_margin_m
            } else {
                self.clearance.human_margin_m
            };
            let grow_m = margin_m - obstacle_m;
            let a = world_from_base * Point3::from(c.a_in_base_m);
            let b = world_from_base * Point3::from(c.b_in_base_m);
            // A negative radius is the caller's error, reported as such, not grown away.
            let radius_m = if c.radius_m >= 0.0 { (c.radius_m + grow_m).max(0.0) } else { c.radius_m };
            let capsule =
                WorldCapsule::new(a, b, radius_m).map_err(|source| ReplanError::Person { index, source })?;
            self.scene.obstacles.push(Obstacle::Capsule(capsule));
        }
        Ok(())
    }

    fn check_at_rest(&self, start: &JointState) -> Result<(), ReplanError> {
        let tolerance = self.rest_tolerance;
        for joint in 0..self.arm.dofs() {
            for (field, value) in [("qd", start.qd[joint]), ("qdd", start.qdd[joint])] {
                if value.is_nan() || value.abs() > tolerance {
                    return Err(ReplanError::StartNotAtRest { field, joint, value, tolerance });
                }
            }
        }
        Ok(())
    }
}

impl<P: PathPlanner> Replanner for PlannerReplanner<P> {
    type Error = ReplanError;

    /// A path from `start.q` to `goal_q` that keeps the margins from the obstacles and from
    /// `human` (held still), timed through its waypoints, at rest at both ends.
    fn replan(
        &mut self,
        model: &RobotModel,
        start: &JointState,
        goal_q: &[Real],
        human: Option<&Human>,
    ) -> Result<JointTrajectory, ReplanError> {
        let dofs = self.arm.dofs();
        if model.dofs() != dofs {
            return Err(ReplanError::WrongModel { expected: dofs, actual: model.dofs() });
        }
        self.check_at_rest(start)?;
        self.set_person(human)?;
        let problem = PlanningProblem {
            arm: &self.arm,
            scene: &self.scene,
            start: &start.q[..dofs],
            goal: goal_q,
            clearance: &self.clearance,
        };
        let path = self.planner.plan_path(&problem)?;
        let timing = TimingConfig { clearance: self.clearance, ..self.timing };
        let timed = time_parameterize(&self.arm, &self.scene, &path, &timing)?;
        let trajectory = if timed.segments().is_empty() {
            // Start and goal coincide: a path of one waypoint, held.
            let q = &start.q[..dofs];
            JointTrajectory::through_waypoints(&[q, q], &self.limits, 1.0)?
        } else {
            JointTrajectory::from_pieces(timed.segments())?
        };
        if let Some((joint, excess)) = trajectory.limit_violation(&self.limits) {
            return Err(ReplanError::Limits { joint, excess });
        }
        Ok(trajectory)
    }
}
