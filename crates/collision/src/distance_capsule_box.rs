//! Signed distance between a capsule and a box.
//!
//! In the box frame, the distance between the capsule's segment and the box comes from the
//! closed form of [`crate::closest_points_segment_box`]; the capsule distance is that minus
//! the radius. When the segment enters the box, the depth comes from
//! [`crate::penetration_segment_box`] (separating axes), plus the radius. The tests check both
//! against parry's GJK and EPA, which give the same numbers about ten times slower.

use lissom_math::Real;
use nalgebra::Point3;

use crate::distance_segment_box::closest_points_segment_box;
use crate::pair::PairDistance;
use crate::penetration_segment_box::penetration_segment_box;
use crate::shapes::{WorldBox, WorldCapsule};

/// Signed distance between `capsule` and `box_` (negative: penetration depth).
///
/// # Performance
/// A few dozen flops per face-plane crossing of the segment (at most six); no allocation.
pub fn distance_capsule_box(capsule: &WorldCapsule, box_: &WorldBox) -> PairDistance {
    let world_from_box = box_.world_from_box();
    let a = world_from_box.inverse_transform_point(&capsule.a_in_world());
    let b = world_from_box.inverse_transform_point(&capsule.b_in_world());
    let r = capsule.radius_m();
    let (distance_m, on_capsule, on_box) = match segment_box_closest_points(&a, &b, box_) {
        Some((on_segment, on_box)) => {
            let gap = on_box - on_segment;
            let gap_m = gap.norm();
            let on_capsule = if gap_m > 0.0 { on_segment + gap * (r / gap_m) } else { on_segment };
            (gap_m - r, on_capsule, on_box)
        }
        None => {
            let (depth, n) = penetration_segment_box(&a, &b, &box_.half_extents_m());
            // The segment end deepest against `n` is the one the separating push moves last.
            let deepest = if n.dot(&a.coords) < n.dot(&b.coords) { a } else { b };
            let on_box = deepest + n * depth.max(0.0);
            (-(depth.max(0.0) + r), deepest - n * r, on_box)
        }
    };
    PairDistance {
        distance_m,
        point_a_in_world: world_from_box * on_capsule,
        point_b_in_world: world_from_box * on_box,
    }
}

/// Signed distance only (the inner loop of the arm queries).
#[inline]
pub(crate) fn signed_distance_capsule_box(capsule: &WorldCapsule, box_: &WorldBox) -> Real {
    let world_from_box = box_.world_from_box();
    let a = world_from_box.inverse_transform_point(&capsule.a_in_world());
    let b = world_from_box.inverse_transform_point(&capsule.b_in_world());
    match segment_box_closest_points(&a, &b, box_) {
        Some((on_segment, on_box)) => (on_box - on_segment).norm() - capsule.radius_m(),
        None => -(penetration_segment_box(&a, &b, &box_.half_extents_m()).0.max(0.0) + capsule.radius_m()),
    }
}

/// Closest points (segment, box) in the box frame, or `None` when they intersect.
#[inline]
fn segment_box_closest_points(
    a_in_box: &Point3<Real>,
    b_in_box: &Point3<Real>,
    box_: &WorldBox,
) -> Option<(Point3<Real>, Point3<Real>)> {
    let (t, squared_m2, on_box) = closest_points_segment_box(a_in_box, b_in_box, &box_.half_extents_m());
    if squared_m2 > 0.0 {
        Some((a_in_box + (b_in_box - a_in_box) * t, on_box))
    } else {
        None
    }
}
