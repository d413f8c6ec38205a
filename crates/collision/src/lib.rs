//! Collision monitoring for an arm working next to a person, over parry3d-f64.
//!
//! * Geometry: the arm's links as capsules ([`Arm`], posed by forward kinematics into a
//!   [`PosedArm`]), the person as eight capsules ([`HumanBody`] from [`HumanJoints`]), and
//!   static obstacles as boxes and capsules ([`Obstacle`]), gathered in a [`Scene`].
//! * Distances (signed: negative is penetration depth), each with the link and what it is
//!   close to: [`distance_arm_human`], [`distance_arm_obstacles`], [`distance_arm_self`], all
//!   three at once with [`clearance_arm_scene`]; the pair primitives
//!   [`distance_capsule_capsule`] and [`distance_capsule_box`].
//! * The swept check of the next part of a motion: [`sweep_arm_trajectory`] (a trajectory
//!   sampled in time over a horizon) and [`sweep_arm_path`] (straight joint-space segments).
//!   Conservative between samples: see `travel_bound.rs` for the bound and its proof.
//!
//! Frames: every shape is in the world frame; the arm's base sits at `world_from_base`.
//! Units: metres, radians, seconds.
//!
//! Nothing allocates after construction ([`Arm::new`], [`Scene`]) and nothing panics:
//! failures are [`CollisionError`] values. No clock is read: times are arguments.

#![forbid(unsafe_code)]

mod arm;
mod clearance;
mod distance_arm_human;
mod distance_arm_obstacles;
mod distance_arm_self;
mod distance_capsule_box;
mod distance_capsule_capsule;
mod distance_segment_box;
mod error;
mod human;
mod link_distances;
mod pair;
mod penetration_segment_box;
mod proximity;
mod scene;
mod shapes;
mod sweep;
mod travel_bound;

pub use arm::{Arm, PosedArm, MAX_ARM_CAPSULES, MAX_LINKS, MAX_SELF_PAIRS};
pub use clearance::{clearance_arm_scene, Clearance};
pub use distance_arm_human::distance_arm_human;
pub use distance_arm_obstacles::{distance_arm_obstacles, distance_capsule_obstacle};
pub use distance_arm_self::distance_arm_self;
pub use distance_capsule_box::distance_capsule_box;
pub use distance_capsule_capsule::distance_capsule_capsule;
pub use distance_segment_box::closest_points_segment_box;
pub use error::CollisionError;
pub use human::{BodyPart, HumanBody, HumanJoints, HumanRadii, BODY_PARTS};
pub use lissom_kinematics::Pose;
pub use pair::PairDistance;
pub use penetration_segment_box::penetration_segment_box;
pub use proximity::{Other, Proximity};
pub use scene::Scene;
pub use shapes::{Obstacle, WorldBox, WorldCapsule};
pub use sweep::{sweep_arm_path, sweep_arm_trajectory, SweepConfig, SweepReport, Violation, MAX_BISECTIONS};
pub use travel_bound::{interval_lower_bound, trajectory_interval_lower_bound};
