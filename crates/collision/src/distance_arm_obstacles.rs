//! Minimum distance between the arm and the static obstacles (boxes and capsules), and which
//! link and obstacle.

use lissom_math::Real;

use crate::arm::PosedArm;
use crate::distance_capsule_box::{distance_capsule_box, signed_distance_capsule_box};
use crate::distance_capsule_capsule::{distance_capsule_capsule, signed_distance_capsule_capsule};
use crate::pair::PairDistance;
use crate::proximity::{sphere_gap, Other, Proximity};
use crate::shapes::{Obstacle, WorldCapsule};

/// The closest (link, obstacle) pair, or `None` without obstacles or arm capsules.
///
/// # Performance
/// At most one capsule-capsule or capsule-box query per pair, pairs whose bounding spheres
/// are farther than the best so far skipped; no allocation.
pub fn distance_arm_obstacles(arm: &PosedArm, obstacles: &[Obstacle]) -> Option<Proximity> {
    let mut best: Option<(Real, usize, usize)> = None;
    for (k, capsule) in arm.capsules().iter().enumerate() {
        let sphere = capsule.bounding_sphere();
        for (o, obstacle) in obstacles.iter().enumerate() {
            let best_m = best.map_or(Real::INFINITY, |b| b.0);
            if sphere_gap(sphere, obstacle.bounding_sphere()) >= best_m {
                continue;
            }
            let d = signed_distance_capsule_obstacle(capsule, obstacle);
            if d < best_m {
                best = Some((d, k, o));
            }
        }
    }
    let (_, k, o) = best?;
    let capsule = arm.capsules().get(k)?;
    let pair = distance_capsule_obstacle(capsule, obstacles.get(o)?);
    Some(Proximity {
        distance_m: pair.distance_m,
        link: arm.capsule_links()[k],
        capsule: k,
        other: Other::Obstacle(o),
        point_on_arm_in_world: pair.point_a_in_world,
        point_on_other_in_world: pair.point_b_in_world,
    })
}

/// Signed distance between a capsule and an obstacle, with witness points.
pub fn distance_capsule_obstacle(capsule: &WorldCapsule, obstacle: &Obstacle) -> PairDistance {
    match obstacle {
        Obstacle::Box(b) => distance_capsule_box(capsule, b),
        Obstacle::Capsule(c) => distance_capsule_capsule(capsule, c),
    }
}

#[inline]
pub(crate) fn signed_distance_capsule_obstacle(capsule: &WorldCapsule, obstacle: &Obstacle) -> Real {
    match obstacle {
        Obstacle::Box(b) => signed_distance_capsule_box(capsule, b),
        Obstacle::Capsule(c) => signed_distance_capsule_capsule(capsule, c),
    }
}
