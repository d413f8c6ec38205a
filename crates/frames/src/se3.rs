//! The rigid-motion group SE(3): exponential and logarithm of twists `[rho; phi]`.
//!
//! `exp([rho; phi])` is the pose reached by moving with constant body twist for one second:
//! rotation `so3::exp(phi)` and translation `J_l(phi) * rho`. `log` is its inverse.
use crate::{so3, Pose, Vec3, Vec6};
use nalgebra::Translation3;

/// The pose of a twist `[rho (m); phi (rad)]`.
pub fn exp(twist: &Vec6) -> Pose {
    let rho = Vec3::new(twist[0], twist[1], twist[2]);
    let phi = Vec3::new(twist[3], twist[4], twist[5]);
    let translation = so3::left_jacobian(&phi) * rho;
    Pose::from_parts(Translation3::from(translation), so3::exp(&phi))
}

/// The twist `[rho (m); phi (rad)]` of a pose, with rotation angle in `[0, pi]`.
pub fn log(pose: &Pose) -> Vec6 {
    let phi = so3::log(&pose.rotation);
    let rho = so3::left_jacobian_inverse(&phi) * pose.translation.vector;
    Vec6::new(rho.x, rho.y, rho.z, phi.x, phi.y, phi.z)
}

/// Decoupled interpolation used for time-stamped transforms: translation linearly,
/// rotation along the great circle, `a` at `s = 0` and `b` at `s = 1`.
pub fn interpolate(a: &Pose, b: &Pose, s: f64) -> Pose {
    let translation = a.translation.vector * (1.0 - s) + b.translation.vector * s;
    Pose::from_parts(Translation3::from(translation), so3::interpolate(&a.rotation, &b.rotation, s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        for twist in [
            Vec6::zeros(),
            Vec6::new(0.1, -0.2, 0.3, 0.0, 0.0, 0.0),
            Vec6::new(0.1, -0.2, 0.3, 1e-7, 0.0, -1e-7),
            Vec6::new(1.0, 2.0, -0.5, 0.7, -1.2, 2.1),
        ] {
            let back = log(&exp(&twist));
            assert!((back - twist).norm() < 1e-12, "{twist:?} -> {back:?}");
        }
    }

    #[test]
    fn exp_is_constant_twist_motion() {
        // Integrate d/dt pose = pose * twist^ with many small steps and compare.
        let twist = Vec6::new(0.3, -0.1, 0.2, 0.5, 0.4, -0.9);
        let n_steps = 100_000;
        let dt = 1.0 / n_steps as f64;
        let step = exp(&(twist * dt));
        let mut pose = Pose::identity();
        for _ in 0..n_steps {
            pose *= step;
        }
        let direct = exp(&twist);
        assert!((pose.translation.vector - direct.translation.vector).norm() < 1e-9);
        assert!(pose.rotation.angle_to(&direct.rotation) < 1e-9);
        // And one small step is first-order correct.
        let small = exp(&(twist * 1e-6));
        assert!((small.translation.vector / 1e-6 - Vec3::new(0.3, -0.1, 0.2)).norm() < 1e-6);
    }
}
