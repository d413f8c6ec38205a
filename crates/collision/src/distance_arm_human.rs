//! Minimum distance between the arm and the human body, and which link and body part.
//!
//! Every arm capsule is paired with every body capsule (about 8 x 8 pairs); a pair whose
//! bounding spheres are already farther apart than the best pair so far is skipped, which
//! saves most segment-segment computations when the person is not close.

use crate::arm::PosedArm;
use crate::distance_capsule_capsule::{distance_capsule_capsule, signed_distance_capsule_capsule};
use crate::human::{BodyPart, HumanBody};
use crate::proximity::{sphere_gap, Other, Proximity};

/// The closest (link, body part) pair and its signed distance. An arm without capsules
/// gives `distance_m = +inf`.
///
/// # Performance
/// At most one segment-segment query per capsule pair; no allocation.
pub fn distance_arm_human(arm: &PosedArm, human: &HumanBody) -> Proximity {
    let mut best = (f64::INFINITY, 0, 0);
    for (k, capsule) in arm.capsules().iter().enumerate() {
        let sphere = capsule.bounding_sphere();
        for (p, part) in human.capsules().iter().enumerate() {
            if sphere_gap(sphere, part.bounding_sphere()) >= best.0 {
                continue;
            }
            let d = signed_distance_capsule_capsule(capsule, part);
            if d < best.0 {
                best = (d, k, p);
            }
        }
    }
    let (_, k, p) = best;
    let part = BodyPart::ALL[p];
    match arm.capsules().get(k) {
        Some(capsule) => {
            let pair = distance_capsule_capsule(capsule, human.capsule(part));
            Proximity {
                distance_m: pair.distance_m,
                link: arm.capsule_links()[k],
                capsule: k,
                other: Other::Human(part),
                point_on_arm_in_world: pair.point_a_in_world,
                point_on_other_in_world: pair.point_b_in_world,
            }
        }
        None => Proximity {
            distance_m: f64::INFINITY,
            link: 0,
            capsule: 0,
            other: Other::Human(part),
            point_on_arm_in_world: nalgebra::Point3::origin(),
            point_on_other_in_world: nalgebra::Point3::origin(),
        },
    }
}
