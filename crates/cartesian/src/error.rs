//! The error type and input validation. Every variant names the field and the value.
use crate::{CartesianLimits, CartesianState, Real};
use lissom_otg::PlanError;

/// How far a quaternion's norm may be from 1 and still count as a rotation (it is then
/// renormalized). Rust callers get norms within 1e-15 from nalgebra; this admits quaternions
/// that went through single-precision or text formats.
pub const UNIT_QUATERNION_TOL: Real = 1e-6;

/// Why a Cartesian trajectory could not be planned.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CartesianError {
    /// A value is NaN or infinite.
    #[error("{field}[{index}] = {value} is not finite")]
    NotFinite {
        /// The field, e.g. `target.twist_in_base`.
        field: &'static str,
        /// Index inside the field (translation xyz, quaternion ijkw, twist/acceleration 0..6).
        index: usize,
        /// The value.
        value: Real,
    },
    /// A rotation quaternion is not of unit norm.
    #[error("{field} has norm {norm}, not 1 (tolerance {UNIT_QUATERNION_TOL})")]
    NotUnitQuaternion {
        /// The field, e.g. `current.base_from_tool.rotation`.
        field: &'static str,
        /// Its norm.
        norm: Real,
    },
    /// A limit is not finite and > 0.
    #[error("{field} = {value} must be finite and > 0")]
    Limit {
        /// The field of [`CartesianLimits`].
        field: &'static str,
        /// The value.
        value: Real,
    },
    /// The cycle time is not finite and > 0.
    #[error("cycle_s = {value} must be finite and > 0")]
    CycleTime {
        /// The value.
        value: Real,
    },
    /// An offline plan's target moves faster (or accelerates harder) than the limits allow.
    #[error("{field} has norm {norm}, above the limit {limit}")]
    TargetOutsideLimits {
        /// The field, e.g. `target.twist_in_base[linear]`.
        field: &'static str,
        /// The norm of the target's value.
        norm: Real,
        /// The limit it exceeds.
        limit: Real,
    },
    /// The angular jerk limit cannot cover the jerk that turning with the angular velocity and
    /// acceleration limits produces by itself (`w x dw/dt / 2`): lower the angular velocity or
    /// acceleration limit, or raise the jerk limit.
    #[error(
        "max_angular_jerk_rad_s3 = {jerk} is too small for max_angular_velocity_rad_s = {velocity} \
         (need jerk > 4/3 of the turning terms, see rotation_rates.rs)"
    )]
    AngularLimitsInconsistent {
        /// The angular velocity limit.
        velocity: Real,
        /// The angular jerk limit.
        jerk: Real,
    },
    /// The per-DoF OTG found no trajectory.
    #[error("OTG: {0}")]
    Plan(PlanError),
}

impl From<PlanError> for CartesianError {
    fn from(e: PlanError) -> Self {
        CartesianError::Plan(e)
    }
}

fn finite(field: &'static str, values: &[Real]) -> Result<(), CartesianError> {
    for (index, &value) in values.iter().enumerate() {
        if !value.is_finite() {
            return Err(CartesianError::NotFinite { field, index, value });
        }
    }
    Ok(())
}

/// Field names for the current state and the target, built at compile time so that errors
/// carry `&'static str` without allocating.
pub(crate) struct StateFields {
    translation: &'static str,
    rotation: &'static str,
    twist: &'static str,
    acceleration: &'static str,
}

pub(crate) const CURRENT: StateFields = StateFields {
    translation: "current.base_from_tool.translation",
    rotation: "current.base_from_tool.rotation",
    twist: "current.twist_in_base",
    acceleration: "current.acceleration_in_base",
};

pub(crate) const TARGET: StateFields = StateFields {
    translation: "target.base_from_tool.translation",
    rotation: "target.base_from_tool.rotation",
    twist: "target.twist_in_base",
    acceleration: "target.acceleration_in_base",
};

/// Check a state: all finite, unit quaternion.
pub(crate) fn validate_state(state: &CartesianState, names: &StateFields) -> Result<(), CartesianError> {
    finite(names.translation, state.base_from_tool.translation.vector.as_slice())?;
    let q = state.base_from_tool.rotation.quaternion();
    finite(names.rotation, q.coords.as_slice())?;
    let norm = q.norm();
    if norm.is_nan() || (norm - 1.0).abs() > UNIT_QUATERNION_TOL {
        return Err(CartesianError::NotUnitQuaternion { field: names.rotation, norm });
    }
    finite(names.twist, state.twist_in_base.as_slice())?;
    finite(names.acceleration, state.acceleration_in_base.as_slice())
}

/// Check the limits: each finite and > 0.
pub fn validate_limits(limits: &CartesianLimits) -> Result<(), CartesianError> {
    let all = [
        ("max_linear_velocity_m_s", limits.max_linear_velocity_m_s),
        ("max_linear_acceleration_m_s2", limits.max_linear_acceleration_m_s2),
        ("max_linear_jerk_m_s3", limits.max_linear_jerk_m_s3),
        ("max_angular_velocity_rad_s", limits.max_angular_velocity_rad_s),
        ("max_angular_acceleration_rad_s2", limits.max_angular_acceleration_rad_s2),
        ("max_angular_jerk_rad_s3", limits.max_angular_jerk_rad_s3),
    ];
    for (field, value) in all {
        if !(value.is_finite() && value > 0.0) {
            return Err(CartesianError::Limit { field, value });
        }
    }
    Ok(())
}
