//! Penetration depth of a segment that intersects a box, by the separating-axis theorem.
//!
//! GJK (used for the distance when apart) only reports "intersecting"; parry's fallback, EPA,
//! allocates. The depth of a segment inside a box has a small exact answer instead: the
//! Minkowski difference of a segment (direction `d`) and a box (axes `e_x, e_y, e_z`) is a
//! polytope whose facet normals are the three box axes and the three products `d x e_i`. The
//! shortest translation that separates the shapes lies along one of these six axes, and along
//! axis `n` it is the overlap of the two projections onto `n`.

use lissom_math::Real;
use nalgebra::{Point3, Vector3};

/// Cross products shorter than this (relative to `|d|`) are skipped: the segment is parallel
/// to that box axis and the axis repeats a face normal.
const PARALLEL_TOLERANCE: Real = 1e-9;

/// Penetration depth [m] of the segment `a`-`b` in the box of `half_extents` centred at the
/// origin (all in the box frame), and the unit direction to move the segment to separate
/// them. A depth `<= 0` means the shapes do not overlap (a separating axis exists).
pub fn penetration_segment_box(
    a_in_box: &Point3<Real>,
    b_in_box: &Point3<Real>,
    half_extents: &Vector3<Real>,
) -> (Real, Vector3<Real>) {
    let d = b_in_box - a_in_box;
    let d_norm = d.norm();
    let mut best = (Real::INFINITY, Vector3::z());
    let mut consider = |n: Vector3<Real>| {
        let box_radius = half_extents.x * n.x.abs() + half_extents.y * n.y.abs() + half_extents.z * n.z.abs();
        let pa = n.dot(&a_in_box.coords);
        let pb = n.dot(&b_in_box.coords);
        let (lo, hi) = if pa < pb { (pa, pb) } else { (pb, pa) };
        // Moving the segment by `+n` clears the box after `box_radius - lo`; by `-n` after
        // `hi + box_radius`.
        let push_plus = box_radius - lo;
        let push_minus = hi + box_radius;
        let (depth, dir) = if push_plus <= push_minus { (push_plus, n) } else { (push_minus, -n) };
        if depth < best.0 {
            best = (depth, dir);
        }
    };
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        consider(axis);
        let c = d.cross(&axis);
        let c_norm = c.norm();
        if c_norm > PARALLEL_TOLERANCE * d_norm.max(1.0) {
            consider(c / c_norm);
        }
    }
    best
}
