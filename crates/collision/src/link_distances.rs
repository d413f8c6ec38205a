//! Per-link distances: for every link, its distance to the human and to the obstacles, and
//! for every self-collision pair its distance. The swept check needs them per link because
//! each link has its own travel bound.

use lissom_math::Real;

use crate::arm::{Arm, PosedArm, MAX_LINKS, MAX_SELF_PAIRS};
use crate::distance_arm_obstacles::signed_distance_capsule_obstacle;
use crate::distance_capsule_capsule::signed_distance_capsule_capsule;
use crate::human::BodyPart;
use crate::proximity::{sphere_gap, Other};
use crate::scene::Scene;

/// Distances of each link [m] (`+inf` for links without capsules or nothing to hit), and
/// what each link is closest to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkDistances {
    pub human_m: [Real; MAX_LINKS],
    pub human_part: [BodyPart; MAX_LINKS],
    pub obstacle_m: [Real; MAX_LINKS],
    pub obstacle_index: [usize; MAX_LINKS],
    /// Indexed like [`Arm::self_collision_pairs`].
    pub self_m: [Real; MAX_SELF_PAIRS],
}

impl LinkDistances {
    pub fn new() -> Self {
        Self {
            human_m: [Real::INFINITY; MAX_LINKS],
            human_part: [BodyPart::Torso; MAX_LINKS],
            obstacle_m: [Real::INFINITY; MAX_LINKS],
            obstacle_index: [0; MAX_LINKS],
            self_m: [Real::INFINITY; MAX_SELF_PAIRS],
        }
    }

    /// What link `link` is closest to in the human or obstacle category.
    pub fn human_other(&self, link: usize) -> Other {
        Other::Human(self.human_part[link])
    }

    pub fn obstacle_other(&self, link: usize) -> Other {
        Other::Obstacle(self.obstacle_index[link])
    }
}

/// Fills `out` for the posed arm; the self distances only when `check_self`.
pub(crate) fn link_distances(
    arm: &Arm,
    posed: &PosedArm,
    scene: &Scene,
    check_self: bool,
    out: &mut LinkDistances,
) {
    *out = LinkDistances::new();
    let capsules = posed.capsules();
    let links = posed.capsule_links();
    for (capsule, &link) in capsules.iter().zip(links) {
        let sphere = capsule.bounding_sphere();
        if let Some(human) = &scene.human {
            for (p, part) in human.capsules().iter().enumerate() {
                if sphere_gap(sphere, part.bounding_sphere()) >= out.human_m[link] {
                    continue;
                }
                let d = signed_distance_capsule_capsule(capsule, part);
                if d < out.human_m[link] {
                    out.human_m[link] = d;
                    out.human_part[link] = BodyPart::ALL[p];
                }
            }
        }
        for (o, obstacle) in scene.obstacles.iter().enumerate() {
            if sphere_gap(sphere, obstacle.bounding_sphere()) >= out.obstacle_m[link] {
                continue;
            }
            let d = signed_distance_capsule_obstacle(capsule, obstacle);
            if d < out.obstacle_m[link] {
                out.obstacle_m[link] = d;
                out.obstacle_index[link] = o;
            }
        }
    }
    if check_self {
        for (slot, &(a, b)) in out.self_m.iter_mut().zip(arm.self_collision_pairs()) {
            for (i, _) in links.iter().enumerate().filter(|(_, &l)| l == a) {
                for (j, _) in links.iter().enumerate().filter(|(_, &l)| l == b) {
                    *slot = slot.min(signed_distance_capsule_capsule(&capsules[i], &capsules[j]));
                }
            }
        }
    }
}
