//! Input checks shared by every entry point.

use lissom_math::Real;

use crate::error::InputError;
use crate::model::Pose;

/// Checks that `values` has `expected` finite entries.
pub fn check_vector(argument: &'static str, values: &[Real], expected: usize) -> Result<(), InputError> {
    if values.len() != expected {
        return Err(InputError::WrongLength { argument, expected, actual: values.len() });
    }
    check_finite(argument, values)
}

/// Checks that every entry is finite.
pub fn check_finite(argument: &'static str, values: &[Real]) -> Result<(), InputError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NotFinite { argument, index, value: values[index] }),
        None => Ok(()),
    }
}

/// Checks that a pose is finite and its rotation is orthonormal with determinant +1 (to 1e-9).
pub fn check_pose(argument: &'static str, pose: &Pose) -> Result<(), InputError> {
    check_finite(argument, pose.rotation.matrix().as_slice())?;
    check_finite(argument, pose.translation.vector.as_slice())?;
    let r = pose.rotation.matrix();
    let orthogonality = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if orthogonality > 1e-9 {
        return Err(InputError::NotRigid {
            argument,
            reason: "rotation part is not orthonormal (tolerance 1e-9)",
        });
    }
    if r.determinant() < 0.0 {
        return Err(InputError::NotRigid {
            argument,
            reason: "rotation part is a reflection (determinant -1)",
        });
    }
    Ok(())
}
