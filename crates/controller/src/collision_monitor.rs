//! A [`ClearanceMonitor`] over lissom-collision: the arm's link capsules against the person's
//! body capsules and optional static obstacles, and a swept check of the motion ahead that is
//! conservative between samples (the travel bound of lissom-collision's `travel_bound.rs`).
//!
//! The controller's frame is the robot base, so the collision arm is built with its base at
//! the identity and every shape here is in the base frame.
//!
//! The person's capsules go into the scene as capsule obstacles after the static ones rather
//! than as a `HumanBody`: the controller's [`Human`] has up to [`MAX_BODY_CAPSULES`] capsules
//! of any layout, a `HumanBody` exactly eight fixed parts. The scene's obstacle list reserves
//! room for them at construction, so replacing the person never allocates.

use lissom_collision::{
    distance_arm_obstacles, sweep_arm_path, Arm, CollisionError, Obstacle, Pose, PosedArm, Scene,
    SweepConfig, SweepReport, WorldCapsule, MAX_BISECTIONS,
};
use lissom_kinematics::RobotModel;
use lissom_math::Real;
use nalgebra::Point3;

use crate::config::MAX_JOINTS;
use crate::io::{Human, MAX_BODY_CAPSULES};
use crate::monitor::ClearanceMonitor;

/// Clearance of the arm from the person and the static obstacles, computed by lissom-collision.
///
/// [`ClearanceMonitor::clearance_m`] is the exact signed capsule distance (negative:
/// penetration). [`ClearanceMonitor::swept_clearance_m`] checks the straight joint-space motion
/// with `sweep_arm_path`, which proves a clearance above a margin between its samples; see
/// [`CollisionClearance::slow_margin_m`] for what the returned value guarantees.
#[derive(Debug, Clone)]
pub struct CollisionClearance {
    arm: Arm,
    scene: Scene,
    n_static: usize,
    /// A body capsule could not be converted (negative radius, non-finite end): every query
    /// then reports contact, since where the person is is not known.
    human_invalid: bool,
    posed: PosedArm,
    path: [Real; 2 * MAX_JOINTS],
    /// Above this margin the swept clearance is only proven, not refined (the bound may be
    /// loose); take it at least the controller's `slow_clearance_m`, as the default (0.30 m,
    /// the default configuration's) does, since the controller ignores larger clearances.
    pub slow_margin_m: Real,
    /// The swept clearance is a proven lower bound of the distance over the motion whenever it
    /// is at least this margin; a value below it means the motion *may* come closer than it.
    /// Take it at least the controller's `stop_clearance_m` (default 0.05 m, the default
    /// configuration's), so that every stop the true distance calls for happens.
    pub stop_margin_m: Real,
    /// How many times the margin is halved between the two above to tighten a clearance that
    /// lies between them (each is one more swept check).
    pub margin_refinements: u32,
    /// How many times the sweep may halve an interval (0 ..= [`MAX_BISECTIONS`]).
    pub max_bisections: u32,
}

impl CollisionClearance {
    /// A monitor for `model` with the static `obstacles_in_base` (base frame). Allocates here
    /// (the arm's geometry and the scene's obstacle list with room for the person), never in
    /// the queries.
    ///
    /// # Errors
    /// [`CollisionError`] from [`Arm::new`] (too many link capsules for lissom-collision).
    pub fn new(model: &RobotModel, obstacles_in_base: &[Obstacle]) -> Result<Self, CollisionError> {
        let arm = Arm::new(model.clone(), Pose::identity())?;
        let mut obstacles = Vec::with_capacity(obstacles_in_base.len() + MAX_BODY_CAPSULES);
        obstacles.extend_from_slice(obstacles_in_base);
        Ok(Self {
            arm,
            scene: Scene::new(obstacles),
            n_static: obstacles_in_base.len(),
            human_invalid: false,
            posed: PosedArm::new(),
            path: [0.0; 2 * MAX_JOINTS],
            slow_margin_m: 0.30,
            stop_margin_m: 0.05,
            margin_refinements: 2,
            max_bisections: 6,
        })
    }

    /// The collision arm (for example to read its capsules).
    pub fn arm(&self) -> &Arm {
        &self.arm
    }

    /// The scene: the static obstacles followed by the person's capsules.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Whether `model` is the one this monitor was built for (same joint count; the trait
    /// passes the model on every call, the geometry was copied at construction).
    fn fits(&self, model: &RobotModel, q: &[Real]) -> bool {
        model.dofs() == self.arm.dofs() && q.len() == self.arm.dofs()
    }

    /// One swept check of the segment in `self.path` at `margin_m`.
    fn sweep(&self, dofs: usize, margin_m: Real) -> Result<SweepReport, CollisionError> {
        let mut config = SweepConfig::with_margin(margin_m.max(0.0));
        config.max_bisections = self.max_bisections.min(MAX_BISECTIONS);
        sweep_arm_path(&self.arm, &self.scene, &self.path[..2 * dofs], &config)
    }
}

impl ClearanceMonitor for CollisionClearance {
    fn set_human(&mut self, human: &Human) {
        self.scene.obstacles.truncate(self.n_static);
        self.human_invalid = false;
        for c in human.body() {
            let point = |v: &crate::io::Vec3| Point3::from(*v);
            match WorldCapsule::new(point(&c.a_in_base_m), point(&c.b_in_base_m), c.radius_m) {
                // Within the capacity reserved in `new`: no allocation.
                Ok(capsule) => self.scene.obstacles.push(Obstacle::Capsule(capsule)),
                Err(_) => self.human_invalid = true,
            }
        }
    }

    fn clear_human(&mut self) {
        self.scene.obstacles.truncate(self.n_static);
        self.human_invalid = false;
    }

    fn clearance_m(&mut self, model: &RobotModel, q: &[Real]) -> Real {
        if self.human_invalid {
            return 0.0;
        }
        if self.scene.obstacles.is_empty() {
            return Real::INFINITY;
        }
        // A configuration FK rejects (wrong length, NaN) is treated as touching.
        if !self.fits(model, q) || self.arm.pose(q, &mut self.posed).is_err() {
            return 0.0;
        }
        distance_arm_obstacles(&self.posed, &self.scene.obstacles).map_or(Real::INFINITY, |p| p.distance_m)
    }

    /// A proven lower bound of the distance over the motion when the result is at least
    /// `stop_margin_m`; below it, the sweep found (or could not exclude) a configuration
    /// closer than `stop_margin_m`, and the result is that sample's distance or the bound.
    ///
    /// The sweep stops at its first violation, so one check at a single margin cannot give
    /// the smallest distance: first `slow_margin_m` (clear: done), then `stop_margin_m` (a
    /// violation: stop), then up to `margin_refinements` margins halfway between the best
    /// proven bound and the smallest failed margin.
    fn swept_clearance_m(&mut self, model: &RobotModel, q_from: &[Real], q_to: &[Real]) -> Real {
        if self.human_invalid {
            return 0.0;
        }
        if self.scene.obstacles.is_empty() {
            return Real::INFINITY;
        }
        let dofs = self.arm.dofs();
        if !self.fits(model, q_from) || !self.fits(model, q_to) {
            return 0.0;
        }
        self.path[..dofs].copy_from_slice(q_from);
        self.path[dofs..2 * dofs].copy_from_slice(q_to);
        // `margin + min_slack_m` is the proven lower bound when clear, and the violating
        // distance (or bound) when not.
        let check = |this: &Self, margin_m: Real| -> Option<(bool, Real)> {
            let report = this.sweep(dofs, margin_m).ok()?;
            Some((report.is_clear(), margin_m.max(0.0) + report.min_slack_m))
        };
        let high = self.slow_margin_m;
        let low = self.stop_margin_m.min(high);
        let Some((clear, value)) = check(self, high) else { return 0.0 };
        if clear || low >= high {
            return value;
        }
        let Some((clear, value)) = check(self, low) else { return 0.0 };
        if !clear {
            return value;
        }
        let (mut best, mut failed) = (value, high);
        for _ in 0..self.margin_refinements {
            let margin_m = 0.5 * (best + failed);
            if margin_m <= best {
                break;
            }
            match check(self, margin_m) {
                Some((true, value)) => best = best.max(value),
                Some((false, _)) => failed = margin_m,
                None => return 0.0,
            }
        }
        best
    }
}
