//! How the angular velocity and acceleration of the tool relate to the rates of the rotation
//! vector the planner works in, exactly, and bounds on the terms that are not limited directly.
//!
//! The orientation is `R = exp(phi) * R_ref`: a rotation vector `phi` (world axes) applied on
//! the left of a reference orientation. Differentiating, `dR/dt = [w]x R` with the angular
//! velocity `w` in the base frame, and the derivative of `exp` gives
//!
//! ```text
//! w     = J_l(phi) phid                                   (1)
//! alpha = J_l(phi) phidd + Jd(phi, phid) phid             (2)
//! jerk  = J_l(phi) phiddd + 2 Jd(phi, phid) phidd + Jdd phid   (3)
//! ```
//!
//! where `J_l` is the SO(3) left Jacobian of `lissom_frames::so3` and `Jd = dJ_l/dt` along the
//! motion. With `J_l = I + c1 K + c2 K^2`, `K = [phi]x` and `theta = |phi|`, the velocity product
//! in (2) is, exactly,
//!
//! ```text
//! Jd phid = c1' (phi x phid) + c2' phi x (phi x phid) + c2 phid x (phi x phid),
//! c1' = d1(theta) (phi . phid),  c2' = d2(theta) (phi . phid),  d_i = (dc_i/dtheta) / theta.
//! ```
//!
//! What the limits mean: the planner bounds the *rotation-vector* rates `phid`, `phidd`,
//! `phiddd` (in Euclidean norm, see `allocation.rs`). The largest singular value of `J_l` is
//! exactly 1 (along `phi`; across it `J_l` scales by `sinc(theta / 2) <= 1`), so (1) gives
//! `|w| <= |phid|` with no approximation. The extra terms of (2) and (3) are bounded by
//! [`acceleration_excess_coefficient`] and [`jerk_excess_coefficients`]:
//!
//! ```text
//! |alpha| <= |phidd| + (theta / 6) |phid|^2
//! |jerk|  <= |phiddd| + (1/2 + theta / 4) |phid| |phidd| + (theta / 10) |phid|^3
//! ```
//!
//! (the constants are upper envelopes of the exact sup over directions, checked by the tests
//! below for `theta` in `[0, pi + 0.3]`). All extra terms vanish for a rotation about a fixed
//! axis (`phid`, `phidd` parallel to `phi`). The online generator re-anchors `R_ref` at the
//! current orientation every cycle, so `theta <= |w|max * cycle_s` on the part it executes, and
//! it subtracts these bounds from the acceleration and jerk budgets: its output honours the
//! angular limits exactly. An offline plan spans large angles and honours them up to the
//! stated excess (zero for rotations about a fixed axis).
use lissom_frames::{so3, Mat3, Real, Vec3};

/// Below this angle the coefficient functions use their Taylor series: the closed forms lose
/// about `eps / theta^4` to cancellation, the series' first omitted term is below 1e-12
/// relative at this angle.
const SERIES_ANGLE_RAD: Real = 0.25;

/// `c1 = (1 - cos t) / t^2`, `c2 = (t - sin t) / t^3`, `d1 = c1' / t`, `d2 = c2' / t`.
fn coefficients(theta: Real) -> (Real, Real, Real, Real) {
    let t2 = theta * theta;
    if theta < SERIES_ANGLE_RAD {
        let c1 = 0.5 - t2 / 24.0 + t2 * t2 / 720.0 - t2 * t2 * t2 / 40_320.0;
        let c2 = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362_880.0;
        let d1 = -1.0 / 12.0 + t2 / 180.0 - t2 * t2 / 6720.0 + t2 * t2 * t2 / 453_600.0;
        let d2 = -1.0 / 60.0 + t2 / 1260.0 - t2 * t2 / 60_480.0 + t2 * t2 * t2 / 4_989_600.0;
        (c1, c2, d1, d2)
    } else {
        let (s, c) = theta.sin_cos();
        let t4 = t2 * t2;
        let c1 = (1.0 - c) / t2;
        let c2 = (theta - s) / (t2 * theta);
        let d1 = s / (t2 * theta) - 2.0 * (1.0 - c) / t4;
        let d2 = (1.0 - c) / t4 - 3.0 * (theta - s) / (t4 * theta);
        (c1, c2, d1, d2)
    }
}

/// The velocity-product term `Jd(phi, phid) phid` of (2).
pub fn jacobian_rate_times_rate(phi: &Vec3, phid: &Vec3) -> Vec3 {
    let (_, c2, d1, d2) = coefficients(phi.norm());
    let dot = phi.dot(phid);
    let phi_x_phid = phi.cross(phid);
    phi_x_phid * (d1 * dot) + phi.cross(&phi_x_phid) * (d2 * dot) + phid.cross(&phi_x_phid) * c2
}

/// Angular velocity and acceleration (base frame) of rotation-vector rates at `phi`, (1)-(2).
pub fn angular_from_rates(phi: &Vec3, phid: &Vec3, phidd: &Vec3) -> (Vec3, Vec3) {
    let jl = so3::left_jacobian(phi);
    (jl * phid, jl * phidd + jacobian_rate_times_rate(phi, phid))
}

/// Rotation-vector rates at `phi` of an angular velocity and acceleration: (1)-(2) solved.
/// `None` only where `J_l` is singular (`|phi|` a non-zero multiple of `2 pi`), which the
/// planner never asks for (`|phi| <= pi + LONG_WAY_WINDOW_RAD`).
pub fn rates_from_angular(phi: &Vec3, w: &Vec3, alpha: &Vec3) -> Option<(Vec3, Vec3)> {
    // Inverting `J_l` directly rather than using the closed-form inverse: the latter divides
    // `1 + cos` by `sin`, which loses accuracy close to `pi`, where targets often are.
    let jl_inv: Mat3 = so3::left_jacobian(phi).try_inverse()?;
    let phid = jl_inv * w;
    let phidd = jl_inv * (alpha - jacobian_rate_times_rate(phi, &phid));
    Some((phid, phidd))
}

/// `k` with `|Jd(phi, phid) phid| <= k |phid|^2` at `|phi| <= theta`.
pub fn acceleration_excess_coefficient(theta: Real) -> Real {
    theta / 6.0
}

/// `(k_va, k_vvv)` with `|jerk - J_l phiddd| <= k_va |phid| |phidd| + k_vvv |phid|^3` at
/// `|phi| <= theta`.
pub fn jerk_excess_coefficients(theta: Real) -> (Real, Real) {
    (0.5 + theta / 4.0, theta / 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (splitmix64) for directions.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> Real {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as Real / (1u64 << 53) as Real * 2.0 - 1.0
        }
        fn unit(&mut self) -> Vec3 {
            loop {
                let v = Vec3::new(self.next(), self.next(), self.next());
                if v.norm() > 0.1 && v.norm() <= 1.0 {
                    return v.normalize();
                }
            }
        }
    }

    /// Angular velocity of `R(t) = exp(phi(t))` by differentiating the rotation numerically.
    fn w_numeric(phi: impl Fn(Real) -> Vec3, t: Real) -> Vec3 {
        let h = 1e-6;
        let r_plus = so3::exp(&phi(t + h));
        let r_minus = so3::exp(&phi(t - h));
        so3::log(&(r_plus * r_minus.inverse())) / (2.0 * h)
    }

    #[test]
    fn angular_velocity_and_acceleration_match_differentiated_rotation() {
        let mut rng = Rng(7);
        for theta in [0.0, 1e-5, 0.1, 0.249, 0.251, 1.0, 2.5, 3.1, 3.3] {
            for _ in 0..20 {
                let (p0, u, a) = (rng.unit() * theta, rng.unit() * 0.8, rng.unit() * 1.3);
                let phi = |t: Real| p0 + u * t + a * (0.5 * t * t);
                let (w, alpha) = angular_from_rates(&p0, &u, &a);
                assert!((w - w_numeric(phi, 0.0)).norm() < 1e-8, "w at theta {theta}");
                let h = 1e-4;
                let (w_plus, _) = angular_from_rates(&phi(h), &(u + a * h), &a);
                let (w_minus, _) = angular_from_rates(&phi(-h), &(u - a * h), &a);
                let alpha_numeric = (w_plus - w_minus) / (2.0 * h);
                assert!((alpha - alpha_numeric).norm() < 1e-7, "alpha at theta {theta}");
                let (phid, phidd) = rates_from_angular(&p0, &w, &alpha).expect("regular");
                assert!((phid - u).norm() < 1e-12 && (phidd - a).norm() < 1e-11, "inverse at {theta}");
            }
        }
    }

    #[test]
    fn angular_velocity_norm_never_exceeds_rate_norm() {
        let mut rng = Rng(11);
        for i in 0..2000 {
            let theta = 3.4 * (i as Real) / 2000.0;
            let (phi, u) = (rng.unit() * theta, rng.unit());
            assert!((so3::left_jacobian(&phi) * u).norm() <= 1.0 + 1e-14);
        }
    }

    #[test]
    fn excess_bounds_hold_over_all_angles() {
        // Exact jerk by differentiating the exact acceleration numerically, along
        // phi(t) = p0 + u t + a t^2 / 2 (phiddd = 0, so all of it is excess), and the
        // bilinear and cubic parts separated by flipping the sign of `a`.
        let mut rng = Rng(3);
        let mut worst_ratio: Real = 0.0;
        for i in 0..=60 {
            let theta = (std::f64::consts::PI + 0.3) * (i as Real) / 60.0;
            for _ in 0..40 {
                let (p0, u, a) = (rng.unit() * theta, rng.unit(), rng.unit());
                let jerk = |sign: Real| {
                    let a = a * sign;
                    let h = 1e-4;
                    let alpha_at =
                        |t: Real| angular_from_rates(&(p0 + u * t + a * (0.5 * t * t)), &(u + a * t), &a).1;
                    (alpha_at(h) - alpha_at(-h)) / (2.0 * h)
                };
                let (plus, minus) = (jerk(1.0), jerk(-1.0));
                let (k_va, k_vvv) = jerk_excess_coefficients(theta);
                let bilinear = (plus - minus).norm() / 2.0;
                let cubic = (plus + minus).norm() / 2.0;
                assert!(bilinear <= k_va + 1e-6, "theta {theta}: {bilinear} > {k_va}");
                assert!(cubic <= k_vvv + 1e-6, "theta {theta}: {cubic} > {k_vvv}");
                let accel_excess = jacobian_rate_times_rate(&p0, &u).norm();
                assert!(accel_excess <= acceleration_excess_coefficient(theta) + 1e-12);
                worst_ratio = worst_ratio.max(bilinear / k_va);
            }
        }
        // The bounds must also be reasonably tight, or the budgets they take are wasted.
        assert!(worst_ratio > 0.75, "jerk bound loose: {worst_ratio}");
    }
}
