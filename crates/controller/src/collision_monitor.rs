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
    distance_arm_obstacles, sweep_arm_path, sweep_arm_trajectory, Arm, CollisionError, Obstacle, Pose,
    PosedArm, Scene, SweepConfig, SweepReport, WorldCapsule, MAX_BISECTIONS,
};
use lissom_kinematics::{Capsule, Link, RobotModel};
use lissom_math::Real;
use nalgebra::Point3;

use crate::config::MAX_JOINTS;
use crate::io::{Human, MAX_BODY_CAPSULES};
use crate::monitor::{CapsuleGrowth, ClearanceMonitor};

/// How many of the model's last links are the gripper by default: the LWR-IV's forearm and
/// wrist (the links after the elbow joint A4; the last carries the tool's capsules). In the
/// simulated hand-over the grasp brings the forearm link within 0.27 m of the offering
/// forearm and the wrist within centimetres, closer than any separation at 2 m/s allows; the
/// links up to the elbow (0.42 m from it at the closest) keep the full separation.
pub const DEFAULT_GRIPPER_LINKS: usize = 4;

/// Clearance of the arm from the person and the static obstacles, computed by lissom-collision.
///
/// [`ClearanceMonitor::clearance_m`] is the exact signed capsule distance (negative:
/// penetration). [`ClearanceMonitor::swept_clearance_m`] checks the straight joint-space motion
/// with `sweep_arm_path`, which proves a clearance above a margin between its samples; see
/// [`CollisionClearance::slow_margin_m`] for what the returned value guarantees.
#[derive(Debug, Clone)]
pub struct CollisionClearance {
    arm: Arm,
    /// The arm's links other than the gripper, and the gripper's (for the hand-over rule).
    arm_links: Arm,
    arm_gripper: Arm,
    gripper_links: usize,
    scene: Scene,
    /// The static obstacles and the person's capsules grown for `arm_links` / `arm_gripper`
    /// (rebuilt every separation check, within the capacity reserved in `new`).
    grown_links: Scene,
    grown_gripper: Scene,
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
    /// Sampling step of the separation check's swept motion [s] (the travel bound covers the
    /// motion between samples).
    pub separation_step_s: Real,
}

/// `model` with the `tool` capsules (flange frame) added to its last link: the geometry the
/// monitor checks, for a planner that must see the same arm.
///
/// # Errors
/// [`CollisionError`] when the model cannot be rebuilt.
pub fn model_with_tool(model: &RobotModel, tool_in_flange: &[Capsule]) -> Result<RobotModel, CollisionError> {
    model_with_capsules(model, 0..model.links().len(), tool_in_flange)
}

/// `model` with the capsules of links `keep` only, and the `tool` capsules (flange frame)
/// added to the last link when it is kept.
fn model_with_capsules(
    model: &RobotModel,
    keep: std::ops::Range<usize>,
    tool_in_flange: &[Capsule],
) -> Result<RobotModel, CollisionError> {
    let last = model.links().len().saturating_sub(1);
    let last_from_flange = *model.last_link_from_flange();
    let links: Vec<Link> = model
        .links()
        .iter()
        .enumerate()
        .map(|(i, link)| {
            let mut link = link.clone();
            if !keep.contains(&i) {
                link.capsules.clear();
            } else if i == last {
                link.capsules.extend(tool_in_flange.iter().map(|c| Capsule {
                    a_in_link: last_from_flange * c.a_in_link,
                    b_in_link: last_from_flange * c.b_in_link,
                    radius_m: c.radius_m,
                }));
            }
            link
        })
        .collect();
    RobotModel::new(model.name(), links, model.joints().to_vec(), last_from_flange)
        .map_err(|_| CollisionError::OutOfRange { field: "tool_in_flange", value: Real::NAN, rule: "finite" })
}

impl CollisionClearance {
    /// A monitor for `model` with the static `obstacles_in_base` (base frame). Allocates here
    /// (the arm's geometry and the scene's obstacle list with room for the person), never in
    /// the queries.
    ///
    /// # Errors
    /// [`CollisionError`] from [`Arm::new`] (too many link capsules for lissom-collision).
    pub fn new(model: &RobotModel, obstacles_in_base: &[Obstacle]) -> Result<Self, CollisionError> {
        Self::with_tool(model, obstacles_in_base, &[], DEFAULT_GRIPPER_LINKS)
    }

    /// As [`CollisionClearance::new`], with `tool_in_flange` (capsules in the flange frame: a
    /// gripper the model does not have) added to the last link, and the last `gripper_links`
    /// links (with the tool) counted as the gripper for the hand-over rule of
    /// [`CapsuleGrowth::gripper_m`].
    ///
    /// # Errors
    /// [`CollisionError`] from [`Arm::new`] (too many link capsules for lissom-collision).
    pub fn with_tool(
        model: &RobotModel,
        obstacles_in_base: &[Obstacle],
        tool_in_flange: &[Capsule],
        gripper_links: usize,
    ) -> Result<Self, CollisionError> {
        let links = model.links().len();
        let split = links.saturating_sub(gripper_links);
        let arm = Arm::new(model_with_capsules(model, 0..links, tool_in_flange)?, Pose::identity())?;
        let arm_links = Arm::new(model_with_capsules(model, 0..split, tool_in_flange)?, Pose::identity())?;
        let arm_gripper =
            Arm::new(model_with_capsules(model, split..links, tool_in_flange)?, Pose::identity())?;
        let room = || {
            let mut obstacles = Vec::with_capacity(obstacles_in_base.len() + MAX_BODY_CAPSULES);
            obstacles.extend_from_slice(obstacles_in_base);
            obstacles
        };
        Ok(Self {
            arm,
            arm_links,
            arm_gripper,
            gripper_links: gripper_links.min(links),
            scene: Scene::new(room()),
            grown_links: Scene::new(room()),
            grown_gripper: Scene::new(room()),
            n_static: obstacles_in_base.len(),
            human_invalid: false,
            posed: PosedArm::new(),
            path: [0.0; 2 * MAX_JOINTS],
            slow_margin_m: 0.30,
            stop_margin_m: 0.05,
            margin_refinements: 2,
            max_bisections: 6,
            separation_step_s: 0.05,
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

    /// The swept check of `motion` (`sweep_arm_trajectory`, proven between samples by the
    /// travel bound) against the person's capsules grown per link group, and the static
    /// obstacles as they are.
    fn separation_slack_m(
        &mut self,
        _model: &RobotModel,
        motion: &mut dyn FnMut(Real, &mut [Real]),
        horizon_s: Real,
        growth: &CapsuleGrowth,
    ) -> Real {
        if self.human_invalid {
            return Real::NEG_INFINITY;
        }
        if self.scene.obstacles.is_empty() {
            return Real::INFINITY;
        }
        let n_static = self.n_static;
        for (grown, add) in
            [(&mut self.grown_links, &growth.links_m), (&mut self.grown_gripper, &growth.gripper_m)]
        {
            grown.obstacles.truncate(n_static);
            for (k, obstacle) in self.scene.obstacles[n_static..].iter().enumerate() {
                if let Obstacle::Capsule(c) = obstacle {
                    let Some(Some(add_m)) = add.get(k).copied() else { continue };
                    let radius_m = c.radius_m() + add_m.max(0.0);
                    match WorldCapsule::new(c.a_in_world(), c.b_in_world(), radius_m) {
                        // Within the capacity reserved in `with_tool`: no allocation.
                        Ok(capsule) => grown.obstacles.push(Obstacle::Capsule(capsule)),
                        Err(_) => return Real::NEG_INFINITY,
                    }
                }
            }
        }
        let mut config = SweepConfig::with_margin(0.0);
        config.max_bisections = self.max_bisections.min(MAX_BISECTIONS);
        let step_s = self.separation_step_s.max(1e-3);
        let horizon_s = horizon_s.max(0.0);
        let mut slack = Real::INFINITY;
        for (arm, scene) in [(&self.arm_links, &self.grown_links), (&self.arm_gripper, &self.grown_gripper)] {
            if arm.capsule_count() == 0 || scene.obstacles.is_empty() {
                continue;
            }
            match sweep_arm_trajectory(arm, scene, |t, q| motion(t, q), 0.0, horizon_s, step_s, &config) {
                Ok(report) => slack = slack.min(report.min_slack_m),
                Err(_) => return Real::NEG_INFINITY,
            }
        }
        slack
    }

    fn gripper_links(&self) -> usize {
        self.gripper_links
    }
}
