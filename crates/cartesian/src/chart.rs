//! Re-anchoring the rotation chart every cycle without leaving the per-axis boxes: the axes the
//! boxes are drawn in are carried along with the re-anchoring, and what is left over is
//! covered by a small margin.
//!
//! The online generator plans the rotation-vector rates in a box of half-width `b` per axis,
//! anchored at the current orientation. One cycle later it re-anchors at the orientation
//! reached, `R = exp(delta) R_ref`, where the old chart's rates `phid`, `phidd` become the new
//! chart's `w = J_l(delta) phid` and `alpha = J_l(delta) phidd + Jd phid` (`rotation_rates.rs`).
//! `J_l(delta)` rotates by `|delta| / 2` about `delta`, so in fixed axes a velocity component at
//! the edge of its box lands up to `b |delta| / 2` outside it, and an acceleration component up
//! to `|alpha| |delta| / 2` outside, which then lets the norm of `w` or `alpha` exceed its
//! limit while the OTG brakes that component back.
//!
//! The rotation is removed exactly by drawing the boxes in axes `U` that turn with it:
//! `U_new = exp(delta / 2) U_old`. Because `J_l(delta) = exp(delta / 2) S(delta)` with `S`
//! symmetric (eigenvalue 1 along `delta`, `sinc(|delta| / 2)` across), the rates in the new
//! axes are `S` times the old ones plus the `Jd phid` term: a change of order `|delta|^2 / 24`
//! instead of `|delta| / 2`, and `Jd phid` is small too because `delta` is nearly parallel to
//! `phid` over one cycle. Any orthonormal `U` is as safe as the base axes (a box in any axes
//! with `sum l_i^2 <= B^2` lies in the ball of radius `B`), so `U` may drift freely.
//!
//! What remains can still push a state slightly outside its box; the OTG then brakes it (the
//! reach `v + a^2 / 2j` does not grow while it does), during which further re-anchorings add
//! their share. [`reanchor_margin`] bounds that total and the boxes are shrunk by it, so the
//! norms stay inside the limits.
use lissom_frames::{so3, Real, Rotation, Vec3};

/// Safety factor on the margin of [`reanchor_margin`] (the bound adds worst cases that do not
/// occur together; the factor covers what the first-order estimates leave out).
const MARGIN_SAFETY: Real = 2.0;

/// The axes of the next chart: `exp(delta / 2) * base_from_chart`, where `delta` is the
/// rotation vector (base-frame axes) from the old anchor to the new one.
pub fn transported_axes(base_from_chart: &Rotation, delta: &Vec3) -> Rotation {
    let turned = so3::exp(&(delta * 0.5)) * base_from_chart;
    // Renormalized so that the product of many small turns stays a rotation.
    Rotation::new_normalize(*turned.quaternion())
}

/// Relative margins `(velocity, acceleration)` by which the online angular boxes are shrunk,
/// for angular limits `w_max` [rad/s] and `alpha_max` [rad/s^2], per-axis acceleration and jerk
/// boxes `a_axis`, `j_axis`, and the cycle `cycle_s`. Both are fractions of the box.
///
/// Per re-anchoring (angle `theta <= w_max cycle_s`), in transported axes: a velocity component
/// changes by at most `(1 - sinc(theta / 2)) (1 + sqrt 3) |w|` (the `S` factor: its deviation
/// from the identity is at most `theta^2 / 24`, and the projection on `delta` has components up
/// to `sqrt 3` times the box), an acceleration component by that with `|alpha|` plus
/// `|Jd phid| <= (1/6 + theta/12) |phid|^2 cycle^2 |phidd| / 2` (`delta x phid` is at most
/// `cycle^2 |phidd| |phid| / 2` over one cycle), and the reach by the velocity change plus
/// `(|a| da + da^2 / 2) / j`. A state pushed out is braked; while its acceleration still points
/// outward (at most `a_axis / (j_axis cycle)` cycles) its reach stays, so the margin covers that
/// many re-anchorings, plus two.
pub fn reanchor_margin(
    w_max: Real,
    alpha_max: Real,
    a_axis: Real,
    j_axis: Real,
    cycle_s: Real,
) -> (Real, Real) {
    let theta = w_max * cycle_s;
    let s = theta * theta / 24.0;
    let spread = 1.0 + (3.0 as Real).sqrt();
    let dv = s * spread * w_max;
    let jd = (1.0 / 6.0 + theta / 12.0) * w_max * w_max * cycle_s * cycle_s * alpha_max / 2.0;
    let da = s * spread * alpha_max + jd;
    let d_reach = dv + (alpha_max * da + da * da / 2.0) / j_axis;
    let cycles = (a_axis / (j_axis * cycle_s)).ceil() + 2.0;
    let b_v = w_max / (3.0 as Real).sqrt();
    let velocity = MARGIN_SAFETY * cycles * d_reach / b_v;
    let acceleration = MARGIN_SAFETY * 2.0 * da / a_axis;
    (velocity.min(0.5), acceleration.min(0.5))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotation_rates::angular_from_rates;
    use lissom_frames::Mat3;

    /// splitmix64 for directions.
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
        fn vec3(&mut self) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next())
        }
    }

    #[test]
    fn left_jacobian_is_a_half_turn_times_a_symmetric_shrink() {
        let mut rng = Rng(21);
        for _ in 0..200 {
            let delta = rng.vec3() * 0.3;
            let s: Mat3 =
                so3::exp(&(delta * -0.5)).to_rotation_matrix().into_inner() * so3::left_jacobian(&delta);
            assert!((s - s.transpose()).norm() < 1e-14, "{s}");
            assert!((s * delta - delta).norm() < 1e-14);
            let theta = delta.norm();
            assert!((s - Mat3::identity()).norm() <= theta * theta / 24.0 * 2.0_f64.sqrt() + 1e-15);
        }
    }

    #[test]
    fn transported_axes_keep_the_rates_where_fixed_axes_turn_them() {
        // One cycle of turning while accelerating across the angular velocity: in fixed axes the
        // new chart's acceleration is turned by about |delta| / 2; in transported axes it stays
        // within the per-re-anchoring change the margin is built from.
        let (w_max, alpha_max, h) = (1.5, 4.0, 0.01);
        let mut rng = Rng(5);
        let (mut fixed_worst, mut moved_worst, mut bound): (Real, Real, Real) = (0.0, 0.0, 0.0);
        for _ in 0..500 {
            let w0 = rng.vec3().normalize() * (w_max * 0.9);
            let alpha = rng.vec3().normalize() * (alpha_max * 0.9);
            // phi(t) = w0 t + alpha t^2 / 2 in the old chart; its rates at the end of the cycle.
            let delta = w0 * h + alpha * (0.5 * h * h);
            let phid = w0 + alpha * h;
            let (w_new, alpha_new) = angular_from_rates(&delta, &phid, &alpha);
            let axes = transported_axes(&Rotation::identity(), &delta);
            let (w_in_axes, alpha_in_axes) = (axes.inverse() * w_new, axes.inverse() * alpha_new);
            fixed_worst = fixed_worst.max((alpha_new - alpha).amax());
            moved_worst = moved_worst.max((alpha_in_axes - alpha).amax());
            let theta = delta.norm();
            let s = theta * theta / 24.0 * (1.0 + 3.0_f64.sqrt());
            assert!((w_in_axes - phid).amax() <= s * phid.norm() + 1e-15);
            let jd = (1.0 / 6.0 + theta / 12.0) * phid.norm_squared() * h * h * alpha.norm() / 2.0;
            bound = bound.max(s * alpha.norm() + jd);
            assert!((alpha_in_axes - alpha).amax() <= s * alpha.norm() + jd + 1e-15);
        }
        println!("re-anchoring: acceleration change fixed axes {fixed_worst:.2e}, transported {moved_worst:.2e} (bound {bound:.2e})");
        assert!(fixed_worst > 100.0 * moved_worst, "{fixed_worst} vs {moved_worst}");
    }

    #[test]
    fn margin_is_small_at_a_usual_cycle_and_grows_with_it() {
        let (v, a) = reanchor_margin(1.5, 4.0, 2.3, 21.0, 0.01);
        assert!(v > 0.0 && v < 5e-3 && a > 0.0 && a < 1e-3, "{v} {a}");
        let (v_slow, _) = reanchor_margin(1.5, 4.0, 2.3, 21.0, 0.04);
        assert!(v_slow > v);
    }
}
