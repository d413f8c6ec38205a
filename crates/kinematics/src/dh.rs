//! Standard (distal) Denavit–Hartenberg parameters to the joint transforms of a [`RobotModel`].
//!
//! Standard DH: `base_from_dh_i = base_from_dh_{i-1} * Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`,
//! with joint `i` turning about `z` of frame `i - 1`. Here joint `i` turns link `i` about `z`,
//! and the fixed part `Rz(offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)` becomes the transform from
//! link `i` to the next joint (or to the flange after the last joint), so `q = theta - offset`.

use lissom_math::Real;
use nalgebra::{Rotation3, Translation3, Vector3};

use crate::model::Pose;

/// One row of a standard DH table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Offset along the previous `z` [m].
    pub d_m: Real,
    /// Length along the new `x` [m].
    pub a_m: Real,
    /// Twist about the new `x` [rad].
    pub alpha_rad: Real,
    /// Joint angle at `q = 0` [rad].
    pub theta_offset_rad: Real,
}

/// The fixed transform after joint `i`: `Rz(offset) Tz(d) Tx(a) Rx(alpha)`.
pub fn fixed_transform_after(row: &DhRow) -> Pose {
    let rz = Pose::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), row.theta_offset_rad),
    );
    let tz_tx = Pose::from_parts(Translation3::new(row.a_m, 0.0, row.d_m), Rotation3::identity());
    let rx = Pose::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::x_axis(), row.alpha_rad),
    );
    rz * tz_tx * rx
}
