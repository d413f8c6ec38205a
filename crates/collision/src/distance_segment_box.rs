//! Closest points between a segment and a box, in closed form.
//!
//! In the box frame (centred, half extents `h`), the squared distance from the point
//! `p(t) = a + t (b - a)` to the box is `f(t) = sum_i max(0, |p_i(t)| - h_i)^2`. It is convex
//! (the distance to a convex set is convex, and `p` is affine) and piecewise quadratic: the
//! pieces break where a coordinate crosses a face plane, `p_i(t) = +-h_i`, at most six times.
//! On each piece the active faces are fixed, so `f` is one quadratic whose minimiser has a
//! closed form; clamped to the piece, the best of these (at most seven) candidates is the
//! global minimum. This is exact, and about ten times faster than running GJK on the pair.

use lissom_math::Real;
use nalgebra::{Point3, Vector3};

/// The parameter `t` in `[0, 1]` of the segment point closest to the box, the squared
/// distance there, and the closest point on the box. All in the box frame.
pub fn closest_points_segment_box(
    a: &Point3<Real>,
    b: &Point3<Real>,
    half_extents: &Vector3<Real>,
) -> (Real, Real, Point3<Real>) {
    let d = b - a;
    // Breakpoints: 0, 1 and every crossing of a face plane inside (0, 1).
    let mut cuts = [0.0; 8];
    let mut n = 0;
    cuts[n] = 0.0;
    n += 1;
    for i in 0..3 {
        if d[i] != 0.0 {
            for face in [-half_extents[i], half_extents[i]] {
                let t = (face - a[i]) / d[i];
                if t > 0.0 && t < 1.0 {
                    cuts[n] = t;
                    n += 1;
                }
            }
        }
    }
    cuts[n] = 1.0;
    n += 1;
    let cuts = &mut cuts[..n];
    cuts.sort_unstable_by(Real::total_cmp);

    let mut best = (0.0, Real::INFINITY);
    for piece in cuts.windows(2) {
        let (lo, hi) = (piece[0], piece[1]);
        // The active faces are those the piece's midpoint lies outside of.
        let mid = a + d * (0.5 * (lo + hi));
        let mut num = 0.0;
        let mut den = 0.0;
        for i in 0..3 {
            let face = if mid[i] > half_extents[i] {
                half_extents[i]
            } else if mid[i] < -half_extents[i] {
                -half_extents[i]
            } else {
                continue;
            };
            num += d[i] * (face - a[i]);
            den += d[i] * d[i];
        }
        // A piece with no active face lies inside the box: its midpoint has distance exactly
        // 0 (a piece end on a face plane could come out 1e-17 outside by round-off).
        let t = if den > 0.0 { (num / den).clamp(lo, hi) } else { 0.5 * (lo + hi) };
        let f = squared_distance_point_box(&(a + d * t), half_extents);
        if f < best.1 {
            best = (t, f);
        }
    }
    let (t, f) = best;
    let p = a + d * t;
    let on_box = Point3::new(
        p.x.clamp(-half_extents.x, half_extents.x),
        p.y.clamp(-half_extents.y, half_extents.y),
        p.z.clamp(-half_extents.z, half_extents.z),
    );
    (t, f, on_box)
}

#[inline]
fn squared_distance_point_box(p: &Point3<Real>, h: &Vector3<Real>) -> Real {
    let mut f = 0.0;
    for i in 0..3 {
        let excess = p[i].abs() - h[i];
        if excess > 0.0 {
            f += excess * excess;
        }
    }
    f
}
