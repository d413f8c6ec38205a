//! Planning: from an [`Input`] to a synchronized [`Trajectory`].

use crate::input::Input;
use crate::trajectory::Trajectory;
use crate::validate::{validate, PlanError};

/// Plan the time-optimal synchronized trajectory for `input` into `trajectory`.
pub fn plan(input: &Input, trajectory: &mut Trajectory) -> Result<(), PlanError> {
    validate(input)?;
    let _ = trajectory;
    Err(PlanError::ExtremalProfile { dof: 0 })
}
