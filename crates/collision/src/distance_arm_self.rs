//! Minimum distance between pairs of the arm's own links (self-collision), over the pairs
//! listed in [`crate::Arm::self_collision_pairs`].

use lissom_math::Real;

use crate::arm::{Arm, PosedArm};
use crate::distance_capsule_capsule::{distance_capsule_capsule, signed_distance_capsule_capsule};
use crate::proximity::{Other, Proximity};

/// The closest pair of links, or `None` when the arm has no self-collision pairs.
/// `link` is the lower link index of the pair and `other` the higher one.
///
/// # Performance
/// One capsule-capsule query per capsule pair of every listed link pair; no allocation.
pub fn distance_arm_self(arm: &Arm, posed: &PosedArm) -> Option<Proximity> {
    let links = posed.capsule_links();
    let capsules = posed.capsules();
    let mut best: Option<(Real, usize, usize)> = None;
    for &(link_a, link_b) in arm.self_collision_pairs() {
        for (i, _) in links.iter().enumerate().filter(|(_, &l)| l == link_a) {
            for (j, _) in links.iter().enumerate().filter(|(_, &l)| l == link_b) {
                let d = signed_distance_capsule_capsule(&capsules[i], &capsules[j]);
                if best.is_none_or(|b| d < b.0) {
                    best = Some((d, i, j));
                }
            }
        }
    }
    let (_, i, j) = best?;
    let pair = distance_capsule_capsule(capsules.get(i)?, capsules.get(j)?);
    Some(Proximity {
        distance_m: pair.distance_m,
        link: links[i],
        capsule: i,
        other: Other::Link(links[j]),
        point_on_arm_in_world: pair.point_a_in_world,
        point_on_other_in_world: pair.point_b_in_world,
    })
}
