//! The online front end: one [`CartesianGenerator::update`] per control cycle.
//!
//! Every update replans from the state it is given (normally the previous output), re-anchoring
//! the rotation chart at the current orientation, and returns the state one cycle along the new
//! plan. Replanning every cycle costs one 6-DoF OTG solve and makes the output follow a target
//! that moves or jumps with no extra logic; the output stays continuous in pose, twist and
//! acceleration because every plan starts exactly at the current state. The axes of the
//! rotation chart are carried along with each re-anchoring (`chart.rs`), so that the state one
//! cycle leaves is inside the next cycle's boxes. Nothing here allocates
//! (the trajectory buffer lives in the generator) or panics.
use crate::chart::transported_axes;
use crate::error::validate_limits;
use crate::plan::{plan_into, CartesianTrajectory, Options};
use crate::{CartesianError, CartesianLimits, CartesianState, Real, Rotation, Vec3};
use lissom_frames::so3;

/// What one update produces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianUpdate {
    /// The state to command this cycle (pass it back as `current` next cycle).
    pub state: CartesianState,
    /// Time from the start of this cycle until the tool meets the target's motion [s].
    pub duration_s: Real,
    /// Whether the tool has met the target's motion by the end of this cycle.
    pub finished: bool,
    /// Whether the target's velocity or acceleration was clipped to fit the limits next to the
    /// current state this cycle.
    pub target_limited: bool,
}

/// Online Cartesian trajectory generator.
#[derive(Clone, Debug)]
pub struct CartesianGenerator {
    limits: CartesianLimits,
    trajectory: CartesianTrajectory,
    previous_rotation_vector: Option<Vec3>,
    /// Whether `trajectory` holds a plan (its anchor and axes are then the chart's history).
    planned: bool,
}

impl CartesianGenerator {
    /// A generator with these limits (checked here and on every update).
    pub fn new(limits: CartesianLimits) -> Result<Self, CartesianError> {
        validate_limits(&limits)?;
        Ok(Self {
            limits,
            trajectory: CartesianTrajectory::default(),
            previous_rotation_vector: None,
            planned: false,
        })
    }

    /// The limits.
    pub fn limits(&self) -> &CartesianLimits {
        &self.limits
    }

    /// Change the limits (checked on the next update).
    pub fn set_limits(&mut self, limits: CartesianLimits) {
        self.limits = limits;
    }

    /// Forget the way chosen around a half turn (`anchor.rs`), e.g. after a new task.
    pub fn reset(&mut self) {
        self.previous_rotation_vector = None;
    }

    /// The plan made by the last successful update, anchored at that update's `current`.
    pub fn trajectory(&self) -> &CartesianTrajectory {
        &self.trajectory
    }

    /// One control cycle: plan from `current` toward `target` (pose, twist and acceleration of a
    /// possibly moving target, all at the same instant as `current`) and return the state
    /// `cycle_s` later. On error the generator keeps its previous plan and history.
    pub fn update(
        &mut self,
        current: &CartesianState,
        target: &CartesianState,
        cycle_s: Real,
    ) -> Result<CartesianUpdate, CartesianError> {
        if !(cycle_s.is_finite() && cycle_s > 0.0) {
            return Err(CartesianError::CycleTime { value: cycle_s });
        }
        // The new chart's axes: the old ones turned by half the rotation from the old anchor
        // to the current orientation (any axes are safe; these keep the state in its boxes).
        let base_from_chart = if self.planned {
            let old = self.trajectory.base_from_anchor();
            let delta = so3::log(&(current.base_from_tool.rotation * old.inverse()));
            transported_axes(self.trajectory.base_from_chart(), &delta)
        } else {
            Rotation::identity()
        };
        let options = Options { horizon_s: cycle_s, prefer_current: true, base_from_chart };
        let mut next = self.trajectory;
        plan_into(
            current,
            target,
            &self.limits,
            &options,
            self.previous_rotation_vector.as_ref(),
            &mut next,
        )?;
        self.trajectory = next;
        self.planned = true;
        self.previous_rotation_vector = Some(self.trajectory.target_rotation_vector());
        let duration_s = self.trajectory.duration_s();
        Ok(CartesianUpdate {
            state: self.trajectory.at(cycle_s),
            duration_s,
            finished: duration_s <= cycle_s,
            target_limited: self.trajectory.target_limited(),
        })
    }
}
