//! All three distances of the arm at one configuration (human, obstacles, itself), the
//! summary the controller's cost and slow-down logic reads every cycle.

use lissom_math::Real;

use crate::arm::{Arm, PosedArm};
use crate::distance_arm_human::distance_arm_human;
use crate::distance_arm_obstacles::distance_arm_obstacles;
use crate::distance_arm_self::distance_arm_self;
use crate::proximity::Proximity;
use crate::scene::Scene;

/// The arm's closest approach to each kind of shape (`None` where the scene has none, or the
/// self check was not asked for).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    /// Closest body part.
    pub human: Option<Proximity>,
    /// Closest static obstacle.
    pub obstacles: Option<Proximity>,
    /// Closest pair of the arm's own links.
    pub self_collision: Option<Proximity>,
}

impl Clearance {
    /// The smallest of the three distances [m] (`+inf` when there is nothing to hit).
    pub fn min_distance_m(&self) -> Real {
        [self.human, self.obstacles, self.self_collision]
            .iter()
            .flatten()
            .map(|p| p.distance_m)
            .fold(Real::INFINITY, Real::min)
    }

    /// `true` when the arm touches or penetrates anything.
    pub fn in_contact(&self) -> bool {
        self.min_distance_m() <= 0.0
    }
}

/// The three distances of the posed arm against `scene`; the self check only when
/// `check_self` is set.
///
/// # Performance
/// The sum of [`distance_arm_human`], [`distance_arm_obstacles`] and [`distance_arm_self`];
/// no allocation.
pub fn clearance_arm_scene(arm: &Arm, posed: &PosedArm, scene: &Scene, check_self: bool) -> Clearance {
    Clearance {
        human: scene.human.as_ref().map(|h| distance_arm_human(posed, h)),
        obstacles: distance_arm_obstacles(posed, &scene.obstacles),
        self_collision: if check_self { distance_arm_self(arm, posed) } else { None },
    }
}
