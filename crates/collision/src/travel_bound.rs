//! How far the arm's capsules can move between two configurations: the bound that makes the
//! swept check conservative between samples.
//!
//! # The bound
//! A point `p` of link `i` moves with velocity `sum_j qd_j * w_j x (p - o_j)` over the joints
//! `j < i` that carry the link (`w_j` the unit axis, `o_j` a point on it). Each term is at most
//! `|qd_j| * R[i][j]`, where `R[i][j]` bounds the distance from `p` to the axis of joint `j`
//! in *every* configuration. Integrating along the straight joint-space path from `q` to `q'`
//! gives `|p(q') - p(q)| <= T_i = sum_j R[i][j] * |q'_j - q_j|`, and the distance from the
//! link's capsules to any fixed shape changes by at most `T_i` (the capsule moves rigidly, so
//! its distance is 1-Lipschitz in the displacement of its segment).
//!
//! `R[i][j]` needs no configuration: for the joint right below the link (`j = i - 1`) the
//! axis is fixed in the link frame, so `R` is the largest distance of a capsule end from that
//! axis; for `j < i - 1`, the distance from `o_j` to the link origin is at most the sum of the
//! rigid joint offsets between them, plus the largest distance of a capsule end from the link
//! origin.
//!
//! # From two samples to the interval between them
//! Let `d_a`, `d_b` be a link's distances at the two ends of an interval, and `T` the bound for
//! going from one end to the other. A configuration in between is `u` of the way from `a` and
//! `T - u` from `b` (in the bound's metric), so its distance is at least
//! `max(d_a - u, d_b - (T - u))`, whose minimum over `u` is `(d_a + d_b - T) / 2`
//! ([`interval_lower_bound`]). For a straight joint-space segment, `T` uses `|q_b - q_a|`. For a
//! trajectory sampled in time that keeps `|qd_j| <= v_j` and `|qdd_j| <= a_j`, every
//! configuration within a step `h` is within `v_j h` of both ends in joint `j`, and within
//! `a_j h^2 / 8` of the straight chord between them; either gives a valid bound and the larger
//! (tighter) one is used ([`trajectory_interval_lower_bound`]).

use lissom_kinematics::{RobotModel, MAX_DOFS};
use lissom_math::Real;
use nalgebra::Point3;

use crate::arm::MAX_LINKS;

/// `R[link][joint]` for every link and joint (see the module docs).
pub(crate) fn reach_radii(model: &RobotModel) -> [[Real; MAX_DOFS]; MAX_LINKS] {
    let mut reach = [[0.0; MAX_DOFS]; MAX_LINKS];
    let joints = model.joints();
    for (link, l) in model.links().iter().enumerate().skip(1) {
        if l.capsules.is_empty() {
            continue;
        }
        let ends = || l.capsules.iter().flat_map(|c| [c.a_in_link, c.b_in_link]);
        let from_origin = ends().map(|p| p.coords.norm()).fold(0.0, Real::max);
        // The joint below the link turns it about `axis_in_joint`, which is the same axis in
        // the link frame (the rotation leaves its own axis fixed) and passes through the
        // link origin.
        if let Some(below) = joints.get(link - 1) {
            let axis = below.axis_in_joint.into_inner();
            let off_axis = |p: Point3<Real>| (p.coords - axis * axis.dot(&p.coords)).norm();
            reach[link][link - 1] = ends().map(off_axis).fold(0.0, Real::max);
        }
        let mut chain_m = 0.0;
        for j in (0..link.saturating_sub(1)).rev() {
            // Offset from joint j + 1's origin back to joint j's origin.
            if let Some(next) = joints.get(j + 1) {
                chain_m += next.link_from_joint.translation.vector.norm();
            }
            reach[link][j] = chain_m + from_origin;
        }
    }
    reach
}

/// `T = sum_j reach[j] * delta[j]` over the joints `j` in `joints`.
#[inline]
pub(crate) fn travel_m(reach: &[Real; MAX_DOFS], delta: &[Real], joints: core::ops::Range<usize>) -> Real {
    let mut t = 0.0;
    for j in joints {
        t += reach[j] * delta[j];
    }
    t
}

/// Lower bound of a distance over an interval whose ends have distances `d_a`, `d_b` and
/// whose travel bound is `travel_m` (see the module docs).
#[inline]
pub fn interval_lower_bound(d_a: Real, d_b: Real, travel_m: Real) -> Real {
    d_a.min(d_b).min(0.5 * (d_a + d_b - travel_m))
}

/// Lower bound for a time-sampled interval: `velocity_travel_m` is the bound with
/// `delta_j = v_j h`, `chord_travel_m` with `delta_j = |q_b - q_a|_j`, and `bow_m` the bound
/// with `delta_j = a_j h^2 / 8` (the largest distance from the chord).
#[inline]
pub fn trajectory_interval_lower_bound(
    d_a: Real,
    d_b: Real,
    velocity_travel_m: Real,
    chord_travel_m: Real,
    bow_m: Real,
) -> Real {
    let by_velocity = interval_lower_bound(d_a, d_b, velocity_travel_m);
    let by_chord = interval_lower_bound(d_a, d_b, chord_travel_m) - bow_m;
    by_velocity.max(by_chord)
}
