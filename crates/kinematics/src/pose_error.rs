//! The 6-vector error between two poses, in the base frame.

use lissom_math::Real;
use nalgebra::{UnitQuaternion, Vector3, Vector6};

use crate::model::Pose;

/// `[p_target - p_current; log(R_target R_current^T)]`: the twist (over unit time) that moves
/// `base_from_current` onto `base_from_target`, linear part at the current origin, both parts
/// in the base frame.
pub fn pose_error(base_from_target: &Pose, base_from_current: &Pose) -> Vector6<Real> {
    let dp = base_from_target.translation.vector - base_from_current.translation.vector;
    let rotation = base_from_target.rotation * base_from_current.rotation.inverse();
    let w = rotation_vector(&UnitQuaternion::from_rotation_matrix(&rotation));
    Vector6::new(dp.x, dp.y, dp.z, w.x, w.y, w.z)
}

/// The rotation vector (axis times angle in `[0, pi]`) of a unit quaternion, accurate near
/// zero angle (no `acos`).
pub fn rotation_vector(q: &UnitQuaternion<Real>) -> Vector3<Real> {
    let (mut v, mut w) = (q.imag(), q.w);
    if w < 0.0 {
        v = -v;
        w = -w;
    }
    let s = v.norm();
    if s < 1e-300 {
        return 2.0 * v;
    }
    v * (2.0 * s.atan2(w) / s)
}
