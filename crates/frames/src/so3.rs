//! The rotation group SO(3): hat map, exponential and logarithm of rotation vectors, and the
//! left Jacobian with its inverse.
//!
//! A rotation vector `phi` is `angle * axis` (radians). `exp(phi)` rotates by `|phi|` about
//! `phi / |phi|`; `log` is its inverse with the angle in `[0, pi]`. Small angles use Taylor
//! series so that every function is smooth and exact to round-off at `phi = 0`.
//!
//! The left Jacobian `J_l(phi)` relates a perturbation of the rotation vector to a rotation
//! applied on the left: `exp(phi + d) ~= exp(J_l(phi) d) * exp(phi)`.
use crate::{Mat3, Real, Rotation, Vec3};
use nalgebra::{Quaternion, Unit};

/// Below this angle (radians) the series expansions are used. At 1e-4 the first omitted
/// term of each series is below 1e-17 relative.
const SMALL_ANGLE_RAD: Real = 1e-4;

/// The skew-symmetric matrix `[v]x` with `[v]x * w = v x w`.
#[inline]
pub fn hat(v: &Vec3) -> Mat3 {
    Mat3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The vector of a skew-symmetric matrix (inverse of [`hat`]); the symmetric part is ignored.
#[inline]
pub fn vee(m: &Mat3) -> Vec3 {
    Vec3::new(0.5 * (m[(2, 1)] - m[(1, 2)]), 0.5 * (m[(0, 2)] - m[(2, 0)]), 0.5 * (m[(1, 0)] - m[(0, 1)]))
}

/// The rotation of a rotation vector `phi` (radians).
#[inline]
pub fn exp(phi: &Vec3) -> Rotation {
    let angle_sq = phi.norm_squared();
    let angle = angle_sq.sqrt();
    let (w, k) = if angle < SMALL_ANGLE_RAD {
        // cos(a/2) and sin(a/2)/a to fourth order.
        (
            1.0 - angle_sq / 8.0 + angle_sq * angle_sq / 384.0,
            0.5 - angle_sq / 48.0 + angle_sq * angle_sq / 3840.0,
        )
    } else {
        let half = 0.5 * angle;
        (half.cos(), half.sin() / angle)
    };
    Unit::new_unchecked(Quaternion::new(w, k * phi.x, k * phi.y, k * phi.z))
}

/// The rotation vector of a rotation, with angle in `[0, pi]` (radians).
#[inline]
pub fn log(rotation: &Rotation) -> Vec3 {
    let q = rotation.quaternion();
    // q and -q are the same rotation; take the one with w >= 0 so the angle is <= pi.
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let s = v.norm();
    let k = if s < 0.5 * SMALL_ANGLE_RAD {
        // 2 atan(s / w) / s to second order in s / w.
        let r = s / w;
        (2.0 / w) * (1.0 - r * r / 3.0)
    } else {
        2.0 * s.atan2(w) / s
    };
    v * k
}

/// The left Jacobian of SO(3) at `phi`.
pub fn left_jacobian(phi: &Vec3) -> Mat3 {
    let angle_sq = phi.norm_squared();
    let (c1, c2) = if angle_sq.sqrt() < SMALL_ANGLE_RAD {
        (0.5 - angle_sq / 24.0, 1.0 / 6.0 - angle_sq / 120.0)
    } else {
        let angle = angle_sq.sqrt();
        ((1.0 - angle.cos()) / angle_sq, (angle - angle.sin()) / (angle_sq * angle))
    };
    let k = hat(phi);
    Mat3::identity() + k * c1 + k * k * c2
}

/// The inverse of the left Jacobian at `phi`, for `|phi| < 2 pi`.
pub fn left_jacobian_inverse(phi: &Vec3) -> Mat3 {
    let angle_sq = phi.norm_squared();
    let angle = angle_sq.sqrt();
    let c2 = if angle < SMALL_ANGLE_RAD {
        1.0 / 12.0 + angle_sq / 720.0
    } else {
        1.0 / angle_sq - (1.0 + angle.cos()) / (2.0 * angle * angle.sin())
    };
    let k = hat(phi);
    Mat3::identity() - k * 0.5 + k * k * c2
}

/// The right Jacobian of SO(3) at `phi`: `exp(phi + d) ~= exp(phi) * exp(J_r(phi) d)`.
#[inline]
pub fn right_jacobian(phi: &Vec3) -> Mat3 {
    left_jacobian(&(-phi))
}

/// Geodesic interpolation: `a` at `s = 0`, `b` at `s = 1`, constant angular rate between.
#[inline]
pub fn interpolate(a: &Rotation, b: &Rotation, s: Real) -> Rotation {
    let a_from_b = a.inverse() * b;
    a * exp(&(log(&a_from_b) * s))
}

/// The angle between two rotations (radians, in `[0, pi]`).
#[inline]
pub fn angle_between(a: &Rotation, b: &Rotation) -> Real {
    log(&(a.inverse() * b)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Mat3, b: &Mat3, tol: Real) -> bool {
        (a - b).abs().max() < tol
    }

    #[test]
    fn exp_log_round_trip_over_all_angles() {
        let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
        for i in 0..=400 {
            let angle = std::f64::consts::PI * (i as Real) / 400.0 * 0.999_999;
            let phi = axis * angle;
            let back = log(&exp(&phi));
            assert!((back - phi).norm() < 1e-12, "angle {angle}: {back:?}");
        }
        for angle in [0.0, 1e-12, 1e-8, 1e-5, 9.9e-5, 1.01e-4] {
            let phi = axis * angle;
            assert!((log(&exp(&phi)) - phi).norm() < 1e-18 + 1e-15 * angle);
        }
    }

    #[test]
    fn exp_matches_nalgebra() {
        let phi = Vec3::new(0.4, 1.1, -0.7);
        let ours = exp(&phi);
        let theirs = Rotation::from_scaled_axis(phi);
        assert!(ours.angle_to(&theirs) < 1e-14);
    }

    #[test]
    fn left_jacobian_is_the_derivative_of_exp() {
        for phi in [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1e-6, -2e-6, 3e-6),
            Vec3::new(0.4, 1.1, -0.7),
            Vec3::new(2.0, 1.0, -1.5),
        ] {
            let jl = left_jacobian(&phi);
            let h = 1e-6;
            for k in 0..3 {
                let mut d = Vec3::zeros();
                d[k] = h;
                let plus = exp(&(phi + d));
                let minus = exp(&(phi - d));
                let col =
                    (log(&(plus * exp(&phi).inverse())) - log(&(minus * exp(&phi).inverse()))) / (2.0 * h);
                assert!((col - jl.column(k)).norm() < 1e-8, "{phi:?} col {k}");
            }
            assert!(close(&(left_jacobian_inverse(&phi) * jl), &Mat3::identity(), 1e-12));
        }
    }

    #[test]
    fn hat_vee() {
        let v = Vec3::new(1.0, -2.0, 3.0);
        let w = Vec3::new(0.5, 0.25, -4.0);
        assert!((hat(&v) * w - v.cross(&w)).norm() < 1e-15);
        assert_eq!(vee(&hat(&v)), v);
    }

    #[test]
    fn interpolate_midpoint() {
        let a = exp(&Vec3::new(0.1, 0.2, 0.3));
        let b = exp(&Vec3::new(-1.0, 0.5, 2.0));
        let m = interpolate(&a, &b, 0.5);
        assert!((angle_between(&a, &m) - angle_between(&m, &b)).abs() < 1e-12);
        assert!(angle_between(&interpolate(&a, &b, 1.0), &b) < 1e-12);
    }
}
