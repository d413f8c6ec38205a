//! The planning problem and its validity checks, shared by every planner.

use lissom_collision::{sweep_arm_path, Arm, Scene, SweepConfig, Violation};
use lissom_kinematics::MAX_DOFS;
use lissom_math::Real;

use crate::error::PlanError;
use crate::path::JointPath;

/// What to plan: from `start` to `goal` for `arm` among the `scene`'s obstacles and person,
/// keeping the margins of `clearance` (its `human_speed_m_s` is ignored: a path has no time).
#[derive(Debug, Clone, Copy)]
pub struct PlanningProblem<'a> {
    /// The arm (model, base placement, self-collision pairs).
    pub arm: &'a Arm,
    /// Static obstacles and the person (held still while planning).
    pub scene: &'a Scene,
    /// Start configuration [rad].
    pub start: &'a [Real],
    /// Goal configuration [rad].
    pub goal: &'a [Real],
    /// Margins every point of the path must keep.
    pub clearance: &'a SweepConfig,
}

/// A planner of collision-free joint-space paths. Implementations may allocate (they run
/// outside the control cycle) but must stop within their own budget.
pub trait PathPlanner {
    /// A path from `problem.start` to `problem.goal` (first and last waypoints exactly those)
    /// whose every point is within the joint limits and keeps the clearance.
    ///
    /// # Errors
    /// [`PlanError`]: bad or colliding start/goal, budget exhausted, bad settings.
    fn plan_path(&mut self, problem: &PlanningProblem<'_>) -> Result<JointPath, PlanError>;
}

impl PlanningProblem<'_> {
    /// Checks lengths, finiteness, limits and clearance of `start` and `goal`.
    ///
    /// # Errors
    /// The first problem found, start before goal.
    pub fn check(&self) -> Result<(), PlanError> {
        for (field, q) in [("start", self.start), ("goal", self.goal)] {
            self.check_configuration(field, q)?;
        }
        if let Some(v) = self.violation(self.start)? {
            return Err(PlanError::StartInCollision(v));
        }
        if let Some(v) = self.violation(self.goal)? {
            return Err(PlanError::GoalInCollision(v));
        }
        Ok(())
    }

    fn check_configuration(&self, field: &'static str, q: &[Real]) -> Result<(), PlanError> {
        let dofs = self.arm.dofs();
        if q.len() != dofs {
            return Err(PlanError::WrongLength { field, expected: dofs, actual: q.len() });
        }
        for (joint, (&value, j)) in q.iter().zip(self.arm.model().joints()).enumerate() {
            if !value.is_finite() {
                return Err(PlanError::NotFinite { field, joint, value });
            }
            let (min, max) = (j.limits.position_min_rad, j.limits.position_max_rad);
            if value < min || value > max {
                return Err(PlanError::OutsideLimits { field, joint, value, min, max });
            }
        }
        Ok(())
    }

    /// The violation of one configuration, if any.
    pub fn violation(&self, q: &[Real]) -> Result<Option<Violation>, PlanError> {
        Ok(sweep_arm_path(self.arm, self.scene, q, self.clearance)?.first_violation)
    }

    /// `true` when the straight joint-space segment from `a` to `b` is proven clear.
    pub fn segment_is_clear(&self, a: &[Real], b: &[Real]) -> Result<bool, PlanError> {
        let dofs = self.arm.dofs();
        let mut rows = [0.0; 2 * MAX_DOFS];
        rows[..dofs].copy_from_slice(a);
        rows[dofs..2 * dofs].copy_from_slice(b);
        Ok(sweep_arm_path(self.arm, self.scene, &rows[..2 * dofs], self.clearance)?.is_clear())
    }

    /// `true` when every segment of `path` is proven clear.
    pub fn path_is_clear(&self, path: &JointPath) -> Result<bool, PlanError> {
        Ok(sweep_arm_path(self.arm, self.scene, path.as_slice(), self.clearance)?.is_clear())
    }

    /// Sampling bounds of joint `j`: its limits, cut to one turn for continuous joints.
    pub(crate) fn sampling_bounds(&self, j: usize) -> (Real, Real) {
        let limits = &self.arm.model().joints()[j].limits;
        let pi = core::f64::consts::PI;
        (limits.position_min_rad.max(-pi), limits.position_max_rad.min(pi))
    }
}
