//! Signed distance between two capsules.
//!
//! A capsule is a segment swept by a sphere, so the distance between two capsules is the
//! distance between their segments minus both radii. When the segments are apart this is
//! exact, and it stays exact when the capsules overlap: the Minkowski difference of the two
//! capsules is the (flat) Minkowski difference of the segments grown by `r_a + r_b`, so the
//! shortest separating translation is `r_a + r_b - |segment gap|`, also when the segments
//! cross (depth `r_a + r_b`). The segment closest points come from parry's
//! segment-segment routine (Ericson's clamped closest-point parameters).

use lissom_math::Real;
use nalgebra::Point3;
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;

use crate::pair::PairDistance;
use crate::shapes::{from_glam, WorldCapsule};

/// Signed distance between capsules `a` and `b` (negative: penetration depth).
///
/// # Performance
/// A few dozen flops; no allocation.
pub fn distance_capsule_capsule(a: &WorldCapsule, b: &WorldCapsule) -> PairDistance {
    let (sa, sb) = closest_segment_points(a, b);
    let gap = sb - sa;
    let gap_m = gap.norm();
    let distance_m = gap_m - a.radius_m() - b.radius_m();
    // The witness points sit on the capsule surfaces along the segment gap. Crossing
    // segments have no gap direction; both witnesses are then the crossing point.
    let (point_a_in_world, point_b_in_world) = if gap_m > 0.0 {
        let n = gap / gap_m;
        (sa + n * a.radius_m(), sb - n * b.radius_m())
    } else {
        (sa, sb)
    };
    PairDistance { distance_m, point_a_in_world, point_b_in_world }
}

/// Distance between the capsules' segments minus both radii, without witness points: the
/// inner loop of the arm queries.
#[inline]
pub(crate) fn signed_distance_capsule_capsule(a: &WorldCapsule, b: &WorldCapsule) -> Real {
    let (sa, sb) = closest_segment_points(a, b);
    (sb - sa).norm() - a.radius_m() - b.radius_m()
}

#[inline]
fn closest_segment_points(a: &WorldCapsule, b: &WorldCapsule) -> (Point3<Real>, Point3<Real>) {
    let seg_a = a.segment();
    let seg_b = b.segment();
    let (loc_a, loc_b) =
        closest_points_segment_segment_with_locations_nD((&seg_a.a, &seg_a.b), (&seg_b.a, &seg_b.b));
    (from_glam(seg_a.point_at(&loc_a)), from_glam(seg_b.point_at(&loc_b)))
}
