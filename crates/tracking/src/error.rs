//! The error type of the trackers.
use lissom_math::Real;

/// Why a tracker call failed. Every variant names the argument and the offending value.
///
/// Measurements that are fine as numbers but not used (outliers, too old) are not errors;
/// they are [`crate::UpdateOutcome`] values.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrackingError {
    /// A value is NaN or infinite.
    #[error("`{name}` must be finite, got {value}")]
    NonFinite {
        /// The argument.
        name: &'static str,
        /// The first non-finite number in it.
        value: Real,
    },
    /// A value is outside its allowed range (for example a negative noise level).
    #[error("`{name}` must be {expected}, got {value}")]
    OutOfRange {
        /// The argument.
        name: &'static str,
        /// The value given.
        value: Real,
        /// The allowed range, in words.
        expected: &'static str,
    },
    /// A covariance matrix is not symmetric positive definite.
    #[error(
        "`{name}` must be a symmetric positive-definite covariance (asymmetry or smallest pivot {value})"
    )]
    NotPositiveDefinite {
        /// The argument.
        name: &'static str,
        /// The largest asymmetry, or the failing pivot.
        value: Real,
    },
    /// A matrix meant to be a rotation is not orthonormal with determinant +1.
    #[error("`{name}` is not a rotation: deviation {value} from orthonormal with determinant +1")]
    NotARotation {
        /// The argument.
        name: &'static str,
        /// max |R^T R - I| or |det R - 1|.
        value: Real,
    },
    /// A setting names a model the component cannot run (an IMM inside an IMM, an IMM in a
    /// pose tracker).
    #[error("`{name}` is not supported here: {expected}")]
    UnsupportedModel {
        /// The argument.
        name: &'static str,
        /// What is supported, in words.
        expected: &'static str,
    },
    /// The tracker has had no measurement yet, so there is nothing to predict from.
    #[error("the tracker has no estimate yet: give it a measurement first")]
    NotInitialized,
    /// A prediction was asked for a time before the oldest state the tracker keeps.
    #[error("no estimate at {t_s} s: the oldest state kept is at {oldest_s} s")]
    TooOld {
        /// The time asked for.
        t_s: Real,
        /// The oldest state kept.
        oldest_s: Real,
    },
    /// The filter's own numbers broke down (an innovation covariance lost definiteness).
    /// This indicates extreme inputs; the tracker state is left as it was before the call.
    #[error("numerical failure in the filter: {what}")]
    Numerical {
        /// What failed.
        what: &'static str,
    },
}

pub(crate) fn check_finite(name: &'static str, values: &[Real]) -> Result<(), TrackingError> {
    match values.iter().find(|v| !v.is_finite()) {
        Some(&value) => Err(TrackingError::NonFinite { name, value }),
        None => Ok(()),
    }
}

pub(crate) fn check_positive(name: &'static str, value: Real) -> Result<(), TrackingError> {
    check_finite(name, &[value])?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(TrackingError::OutOfRange { name, value, expected: "> 0" })
    }
}

pub(crate) fn check_non_negative(name: &'static str, value: Real) -> Result<(), TrackingError> {
    check_finite(name, &[value])?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(TrackingError::OutOfRange { name, value, expected: ">= 0" })
    }
}
