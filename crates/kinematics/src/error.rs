//! Error types of the kinematics crate.
//!
//! Every failure is a value: bad input ([`InputError`]), a model that cannot be built
//! ([`ModelError`]), and an inverse-kinematics solve that did not reach the target
//! ([`IkError`]). Each variant carries the values that explain it.

use lissom_math::Real;

/// An argument that cannot be used as given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// A joint vector or buffer has the wrong length.
    ///
    /// # How to fix
    /// Pass one value per joint of the model (`RobotModel::dofs`).
    #[error("`{argument}` has length {actual}, expected {expected}")]
    WrongLength {
        /// Name of the argument.
        argument: &'static str,
        /// Length that was expected.
        expected: usize,
        /// Length that was given.
        actual: usize,
    },
    /// A value is NaN or infinite.
    #[error("`{argument}[{index}]` is not finite ({value})")]
    NotFinite {
        /// Name of the argument.
        argument: &'static str,
        /// Index of the first bad value.
        index: usize,
        /// The bad value.
        value: Real,
    },
    /// A pose whose rotation part is not a rotation matrix.
    #[error("`{argument}` is not a rigid transform: {reason}")]
    NotRigid {
        /// Name of the argument.
        argument: &'static str,
        /// What is wrong.
        reason: &'static str,
    },
}

/// A robot model that cannot be built or loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The URDF text could not be parsed.
    #[error("URDF could not be parsed: {0}")]
    UrdfParse(String),
    /// The URDF joints do not form a single serial chain.
    #[error("URDF is not a serial chain: {0}")]
    NotSerial(String),
    /// A joint type this crate does not model (only revolute, continuous and fixed).
    #[error("joint `{joint}` has unsupported type `{joint_type}` (only revolute, continuous and fixed)")]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its URDF type.
        joint_type: String,
    },
    /// A number in the model is invalid (NaN, negative limit, lower > upper, zero axis...).
    #[error("invalid model value: {what} = {value}")]
    InvalidValue {
        /// Which value, with the joint or link name.
        what: String,
        /// The value.
        value: Real,
    },
    /// The model has no movable joint, or more than [`crate::MAX_DOFS`].
    #[error("model has {dofs} movable joints; supported are 1 to {max}")]
    DofCount {
        /// Number of movable joints found.
        dofs: usize,
        /// Largest supported number.
        max: usize,
    },
}

/// Why an inverse-kinematics solve failed. The solver never returns `Ok` for a pose it did
/// not reach within tolerance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum IkError {
    /// Bad input (length, NaN, non-rigid target).
    #[error(transparent)]
    Input(#[from] InputError),
    /// The target position is farther from the first joint than the arm can reach.
    #[error("target unreachable: {distance_m} m from the shoulder, reach is {reach_m} m")]
    Unreachable {
        /// Distance from the first joint axis origin to the target origin.
        distance_m: Real,
        /// Upper bound of the reach (sum of the link lengths).
        reach_m: Real,
    },
    /// The solver stopped making progress away from the target (a local minimum against the
    /// joint limits or a target outside the reachable set).
    #[error(
        "IK stalled after {iterations} iterations: position error {position_error_m} m, \
         rotation error {rotation_error_rad} rad"
    )]
    Stalled {
        /// Iterations done.
        iterations: usize,
        /// Remaining position error.
        position_error_m: Real,
        /// Remaining rotation error.
        rotation_error_rad: Real,
    },
    /// The iteration limit was reached before the tolerances were met (`iterations` counts
    /// every attempt).
    #[error(
        "IK iteration limit reached after {iterations} iterations: position error {position_error_m} m, \
         rotation error {rotation_error_rad} rad"
    )]
    IterationLimit {
        /// Iterations done.
        iterations: usize,
        /// Remaining position error.
        position_error_m: Real,
        /// Remaining rotation error.
        rotation_error_rad: Real,
    },
}
