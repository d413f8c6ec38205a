//! The arm as capsules: the model's link capsules, posed by forward kinematics and placed in
//! the world by `world_from_base`.
//!
//! [`Arm`] is built once (it copies the capsules into fixed arrays and precomputes the reach
//! radii of the swept-motion bound, see `travel_bound.rs`); [`Arm::pose`] then fills a
//! [`PosedArm`] for a joint vector without allocating.

use lissom_kinematics::{Capsule, Pose, RobotModel, MAX_DOFS};
use lissom_math::Real;

use crate::error::CollisionError;
use crate::shapes::{check_rigid, WorldCapsule};

/// Largest number of capsules an arm may have (all links together).
pub const MAX_ARM_CAPSULES: usize = 32;
/// Largest number of links (the base and one per joint).
pub const MAX_LINKS: usize = MAX_DOFS + 1;
/// Largest number of self-collision link pairs.
pub const MAX_SELF_PAIRS: usize = MAX_LINKS * (MAX_LINKS - 1) / 2;

/// The arm's collision geometry and the data the distance and sweep queries need.
#[derive(Debug, Clone)]
pub struct Arm {
    model: RobotModel,
    world_from_base: Pose,
    n_capsules: usize,
    capsule_link: [usize; MAX_ARM_CAPSULES],
    capsule_in_link: [Capsule; MAX_ARM_CAPSULES],
    /// `reach_m[link][joint]`: an upper bound, for every configuration, of the distance from
    /// the axis of `joint` to any point of the capsule segments of `link` (0 for joints that
    /// do not move the link).
    pub(crate) reach_m: [[Real; MAX_DOFS]; MAX_LINKS],
    n_self_pairs: usize,
    self_pairs: [(usize, usize); MAX_SELF_PAIRS],
}

impl Arm {
    /// The arm of `model`, its base at `world_from_base`. Self-collision pairs default to
    /// every pair of links at least two joints apart that both have capsules (neighbours
    /// touch at their joint by construction) and that do not already touch at the zero
    /// configuration (those touch by design; see [`Arm::set_self_collision_pairs`] to choose).
    ///
    /// # Errors
    /// [`CollisionError::TooManyCapsules`] above [`MAX_ARM_CAPSULES`], and
    /// [`CollisionError::OutOfRange`]/[`CollisionError::NotFinite`] for a bad base pose.
    pub fn new(model: RobotModel, world_from_base: Pose) -> Result<Self, CollisionError> {
        check_rigid("world_from_base", &world_from_base)?;
        let count: usize = model.links().iter().map(|l| l.capsules.len()).sum();
        if count > MAX_ARM_CAPSULES {
            return Err(CollisionError::TooManyCapsules { count, max: MAX_ARM_CAPSULES });
        }
        let zero = Capsule {
            a_in_link: nalgebra::Point3::origin(),
            b_in_link: nalgebra::Point3::origin(),
            radius_m: 0.0,
        };
        let mut capsule_link = [0; MAX_ARM_CAPSULES];
        let mut capsule_in_link = [zero; MAX_ARM_CAPSULES];
        let mut k = 0;
        for (link, l) in model.links().iter().enumerate() {
            for c in &l.capsules {
                capsule_link[k] = link;
                capsule_in_link[k] = *c;
                k += 1;
            }
        }
        let reach_m = crate::travel_bound::reach_radii(&model);
        let mut arm = Self {
            model,
            world_from_base,
            n_capsules: count,
            capsule_link,
            capsule_in_link,
            reach_m,
            n_self_pairs: 0,
            self_pairs: [(0, 0); MAX_SELF_PAIRS],
        };
        let links = arm.links();
        let has_capsules = |i: usize| arm.capsule_link[..count].contains(&i);
        let mut pairs = [(0, 0); MAX_SELF_PAIRS];
        let mut n = 0;
        for a in 0..links {
            for b in (a + 2)..links {
                if has_capsules(a) && has_capsules(b) {
                    pairs[n] = (a, b);
                    n += 1;
                }
            }
        }
        arm.self_pairs = pairs;
        arm.n_self_pairs = n;
        arm.drop_pairs_touching_at_zero();
        Ok(arm)
    }

    /// Drops the pairs that already touch at the zero configuration (clamped into the
    /// limits): links two joints apart around a short link (the LWR-IV's wrist) overlap by
    /// construction, and a pair that always collides would make every check fail.
    fn drop_pairs_touching_at_zero(&mut self) {
        let mut q = [0.0; MAX_DOFS];
        for (qj, joint) in q.iter_mut().zip(self.model.joints()) {
            *qj = 0.0f64.clamp(joint.limits.position_min_rad, joint.limits.position_max_rad);
        }
        let mut posed = PosedArm::new();
        if self.pose(&q[..self.dofs()], &mut posed).is_err() {
            return;
        }
        let capsules = posed.capsules();
        let links = posed.capsule_links();
        let mut kept = 0;
        for p in 0..self.n_self_pairs {
            let (a, b) = self.self_pairs[p];
            let mut touching = false;
            for (i, _) in links.iter().enumerate().filter(|(_, &l)| l == a) {
                for (j, _) in links.iter().enumerate().filter(|(_, &l)| l == b) {
                    touching |= crate::distance_capsule_capsule::signed_distance_capsule_capsule(
                        &capsules[i],
                        &capsules[j],
                    ) <= 0.0;
                }
            }
            if !touching {
                self.self_pairs[kept] = (a, b);
                kept += 1;
            }
        }
        self.n_self_pairs = kept;
    }

    /// Replaces the self-collision link pairs (for example to drop pairs that the joint
    /// limits keep apart, or that touch by design).
    ///
    /// # Errors
    /// [`CollisionError::InvalidLinkPair`] for a link index out of range or a link paired
    /// with itself, [`CollisionError::TooManyPairs`] above [`MAX_SELF_PAIRS`].
    pub fn set_self_collision_pairs(&mut self, pairs: &[(usize, usize)]) -> Result<(), CollisionError> {
        if pairs.len() > MAX_SELF_PAIRS {
            return Err(CollisionError::TooManyPairs { count: pairs.len(), max: MAX_SELF_PAIRS });
        }
        let links = self.links();
        for &(a, b) in pairs {
            if a >= links || b >= links || a == b {
                return Err(CollisionError::InvalidLinkPair { link_a: a, link_b: b, links });
            }
        }
        for (slot, &(a, b)) in self.self_pairs.iter_mut().zip(pairs) {
            *slot = (a.min(b), a.max(b));
        }
        self.n_self_pairs = pairs.len();
        Ok(())
    }

    /// The self-collision link pairs `(a, b)` with `a < b`.
    pub fn self_collision_pairs(&self) -> &[(usize, usize)] {
        &self.self_pairs[..self.n_self_pairs]
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// Number of joints.
    pub fn dofs(&self) -> usize {
        self.model.dofs()
    }

    /// Number of links (base included).
    pub fn links(&self) -> usize {
        self.model.dofs() + 1
    }

    /// Pose of the robot base in the world.
    pub fn world_from_base(&self) -> &Pose {
        &self.world_from_base
    }

    /// Moves the robot base.
    ///
    /// # Errors
    /// As [`Arm::new`] for a bad pose.
    pub fn set_world_from_base(&mut self, world_from_base: Pose) -> Result<(), CollisionError> {
        check_rigid("world_from_base", &world_from_base)?;
        self.world_from_base = world_from_base;
        Ok(())
    }

    /// Number of capsules.
    pub fn capsule_count(&self) -> usize {
        self.n_capsules
    }

    /// Link index of each capsule.
    pub fn capsule_links(&self) -> &[usize] {
        &self.capsule_link[..self.n_capsules]
    }

    /// The arm's capsules in the world at joint positions `q`, written into `posed`.
    ///
    /// # Errors
    /// [`CollisionError::Kinematics`] when `q` has the wrong length or a non-finite value.
    ///
    /// # Performance
    /// One forward-kinematics pass and one transform per capsule; no allocation.
    pub fn pose(&self, q: &[Real], posed: &mut PosedArm) -> Result<(), CollisionError> {
        let links = self.links();
        let mut base_from_link = [Pose::identity(); MAX_LINKS];
        self.model.link_poses(q, &mut base_from_link[..links])?;
        for k in 0..self.n_capsules {
            let link = self.capsule_link[k];
            let world_from_link = self.world_from_base * base_from_link[link];
            let c = &self.capsule_in_link[k];
            posed.capsules[k] = WorldCapsule::new_unchecked(
                world_from_link * c.a_in_link,
                world_from_link * c.b_in_link,
                c.radius_m,
            );
            posed.link[k] = link;
        }
        posed.n_capsules = self.n_capsules;
        posed.links = links;
        posed.dofs = q.len();
        posed.q[..q.len()].copy_from_slice(q);
        Ok(())
    }
}

/// The arm's capsules in the world at one configuration (see [`Arm::pose`]).
#[derive(Debug, Clone, Copy)]
pub struct PosedArm {
    capsules: [WorldCapsule; MAX_ARM_CAPSULES],
    link: [usize; MAX_ARM_CAPSULES],
    n_capsules: usize,
    links: usize,
    dofs: usize,
    q: [Real; MAX_DOFS],
}

impl Default for PosedArm {
    fn default() -> Self {
        Self::new()
    }
}

impl PosedArm {
    /// An empty posed arm (no capsules), to be filled by [`Arm::pose`].
    pub fn new() -> Self {
        let origin = nalgebra::Point3::origin();
        Self {
            capsules: [WorldCapsule::new_unchecked(origin, origin, 0.0); MAX_ARM_CAPSULES],
            link: [0; MAX_ARM_CAPSULES],
            n_capsules: 0,
            links: 0,
            dofs: 0,
            q: [0.0; MAX_DOFS],
        }
    }

    /// The capsules in the world.
    pub fn capsules(&self) -> &[WorldCapsule] {
        &self.capsules[..self.n_capsules]
    }

    /// The link of each capsule.
    pub fn capsule_links(&self) -> &[usize] {
        &self.link[..self.n_capsules]
    }

    /// Number of links of the arm.
    pub fn links(&self) -> usize {
        self.links
    }

    /// The joint positions this pose was computed for.
    pub fn q(&self) -> &[Real] {
        &self.q[..self.dofs]
    }
}
