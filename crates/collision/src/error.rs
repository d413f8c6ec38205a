//! The error type of the collision crate.
//!
//! Every failure is a value naming the argument and the offending value, so that a caller in
//! the control cycle can log it and fall back (for example to a safe stop) without panicking.

use lissom_math::Real;

/// Why a collision query or a geometry constructor could not run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CollisionError {
    /// A value is NaN or infinite.
    #[error("`{field}[{index}]` = {value} is not finite")]
    NotFinite {
        /// Name of the argument or field.
        field: &'static str,
        /// Index of the first bad value (0 for a scalar).
        index: usize,
        /// The bad value.
        value: Real,
    },
    /// A vector or buffer has the wrong length.
    #[error("`{field}` has length {actual}, expected {expected}")]
    WrongLength {
        /// Name of the argument.
        field: &'static str,
        /// Length that was expected.
        expected: usize,
        /// Length that was given.
        actual: usize,
    },
    /// A size, radius, margin or time step outside its allowed range.
    #[error("`{field}` = {value} is invalid: must be {rule}")]
    OutOfRange {
        /// Name of the argument or field.
        field: &'static str,
        /// The value.
        value: Real,
        /// What the value must satisfy.
        rule: &'static str,
    },
    /// The robot model has more capsules than the fixed buffers hold.
    #[error("the arm has {count} capsules; at most {max} are supported")]
    TooManyCapsules {
        /// Capsules in the model.
        count: usize,
        /// Capacity ([`crate::MAX_ARM_CAPSULES`]).
        max: usize,
    },
    /// A self-collision pair names a link that does not exist, or a link with itself.
    #[error("self-collision pair ({link_a}, {link_b}) is invalid: links are 0..{links} and must differ")]
    InvalidLinkPair {
        /// First link index.
        link_a: usize,
        /// Second link index.
        link_b: usize,
        /// Number of links of the arm.
        links: usize,
    },
    /// More self-collision pairs than the fixed buffers hold.
    #[error("{count} self-collision pairs given; at most {max} are supported")]
    TooManyPairs {
        /// Pairs given.
        count: usize,
        /// Capacity ([`crate::MAX_SELF_PAIRS`]).
        max: usize,
    },
    /// The forward kinematics rejected the joint vector.
    #[error(transparent)]
    Kinematics(#[from] lissom_kinematics::InputError),
}

/// Checks that every value is finite.
pub(crate) fn check_finite(field: &'static str, values: &[Real]) -> Result<(), CollisionError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(CollisionError::NotFinite { field, index, value: values[index] }),
        None => Ok(()),
    }
}

/// Checks that a scalar is finite and `>= 0`.
pub(crate) fn check_non_negative(field: &'static str, value: Real) -> Result<(), CollisionError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(CollisionError::OutOfRange { field, value, rule: "finite and >= 0" })
    }
}

/// Checks that a scalar is finite and `> 0`.
pub(crate) fn check_positive(field: &'static str, value: Real) -> Result<(), CollisionError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(CollisionError::OutOfRange { field, value, rule: "finite and > 0" })
    }
}
