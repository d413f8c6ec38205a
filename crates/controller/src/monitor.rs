//! What the controller needs from a collision checker and from a planner, as traits, and a
//! small built-in clearance monitor (arm link capsules against body capsules, closest points
//! of segments) so the controller works and is tested without the parry-based crate.

use lissom_kinematics::{Pose, RobotModel};
use lissom_math::Real;

use crate::io::{BodyCapsule, Human, Vec3, MAX_BODY_CAPSULES};
use crate::trajectory::{JointState, JointTrajectory};

/// How much speed and separation monitoring grows each body capsule (same index as
/// [`Human::body`]): for the gripper (the monitor's last links) and for every other link;
/// `None` leaves the pair out of the check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CapsuleGrowth {
    /// Radius added for the links other than the gripper [m].
    pub links_m: [Option<Real>; MAX_BODY_CAPSULES],
    /// Radius added for the gripper's links [m].
    pub gripper_m: [Option<Real>; MAX_BODY_CAPSULES],
}

impl CapsuleGrowth {
    /// Every pair checked, with no growth.
    pub fn zero() -> Self {
        Self { links_m: [Some(0.0); MAX_BODY_CAPSULES], gripper_m: [Some(0.0); MAX_BODY_CAPSULES] }
    }

    /// No pair checked.
    pub fn none() -> Self {
        Self { links_m: [None; MAX_BODY_CAPSULES], gripper_m: [None; MAX_BODY_CAPSULES] }
    }
}

/// Geometric clearance between the arm and the person (and static obstacles).
///
/// Called every cycle: implementations must not allocate or panic in these methods.
pub trait ClearanceMonitor: Send + Sync {
    /// The person moved (called at most at the cost-map refresh rate).
    fn set_human(&mut self, human: &Human);
    /// The person is no longer perceived.
    fn clear_human(&mut self);
    /// Smallest distance between the arm at `q` and anything it must not touch [m]
    /// (infinite when there is nothing).
    fn clearance_m(&mut self, model: &RobotModel, q: &[Real]) -> Real;
    /// Smallest distance over the straight joint-space motion from `q_from` to `q_to` [m].
    /// The default samples it; a swept-volume check may do better.
    fn swept_clearance_m(&mut self, model: &RobotModel, q_from: &[Real], q_to: &[Real]) -> Real {
        const STEPS: usize = 4;
        let mut q = [0.0; crate::config::MAX_JOINTS];
        let n = q_from.len().min(q_to.len()).min(q.len());
        let mut d = Real::INFINITY;
        for k in 1..=STEPS {
            let s = k as Real / STEPS as Real;
            for i in 0..n {
                q[i] = q_from[i] + s * (q_to[i] - q_from[i]);
            }
            d = d.min(self.clearance_m(model, &q[..n]));
        }
        d
    }
    /// Speed and separation monitoring: the smallest `distance - growth` between the arm
    /// following `motion` (`motion(t_s, q)` writes the joints at `t_s`, `0 <= t_s <=
    /// horizon_s`; within the model's joint velocity and acceleration limits) and the body
    /// capsules, each grown by `growth` (per capsule, for the gripper and for the other links)
    /// [m]. Negative: the motion may reach a grown capsule. Infinite without a person; a
    /// failed check is reported as `-inf` (stop: nothing is proven).
    fn separation_slack_m(
        &mut self,
        model: &RobotModel,
        motion: &mut dyn FnMut(Real, &mut [Real]),
        horizon_s: Real,
        growth: &CapsuleGrowth,
    ) -> Real;

    /// How many of the model's last links are the gripper for [`CapsuleGrowth::gripper_m`].
    fn gripper_links(&self) -> usize;
}

/// What the supervisor calls (outside the cycle) when the controller asks for a new plan.
pub trait Replanner {
    /// Error type of the planner.
    type Error;
    /// A new main trajectory from `start` to the configuration `goal_q`, avoiding `human`.
    fn replan(
        &mut self,
        model: &RobotModel,
        start: &JointState,
        goal_q: &[Real],
        human: Option<&Human>,
    ) -> Result<JointTrajectory, Self::Error>;
}

/// Arm link capsules from the robot model against the person's body capsules.
#[derive(Debug, Clone)]
pub struct CapsuleClearance {
    body: [BodyCapsule; MAX_BODY_CAPSULES],
    n_body: usize,
    link_poses: Vec<Pose>,
    /// Index of a body capsule the last link is allowed to approach (the hand that holds the
    /// object the gripper must reach); `None` checks every pair.
    pub ignore_last_link_body: Option<usize>,
    /// How many of the model's last links are the gripper for [`CapsuleGrowth::gripper_m`].
    pub gripper_links: usize,
    /// Samples of the motion in [`ClearanceMonitor::separation_slack_m`] (this small monitor
    /// samples; it proves nothing between samples).
    pub separation_samples: usize,
    /// Distances are exact below this; a pair whose bounding spheres are further apart is
    /// skipped, so a larger clearance is reported as at least this much [m]. The controller
    /// only acts on clearances below its slow-down distance.
    pub exact_below_m: Real,
}

impl CapsuleClearance {
    /// A monitor for `model` (allocates its link-pose buffer once, here).
    pub fn new(model: &RobotModel) -> Self {
        let zero = BodyCapsule { a_in_base_m: Vec3::zeros(), b_in_base_m: Vec3::zeros(), radius_m: 0.0 };
        Self {
            body: [zero; MAX_BODY_CAPSULES],
            n_body: 0,
            link_poses: vec![Pose::identity(); model.dofs() + 1],
            ignore_last_link_body: None,
            gripper_links: 1,
            separation_samples: 16,
            exact_below_m: 1.0,
        }
    }
}

impl ClearanceMonitor for CapsuleClearance {
    fn set_human(&mut self, human: &Human) {
        self.n_body = 0;
        for c in human.body() {
            self.body[self.n_body] = *c;
            self.n_body += 1;
        }
    }

    fn clear_human(&mut self) {
        self.n_body = 0;
    }

    fn clearance_m(&mut self, model: &RobotModel, q: &[Real]) -> Real {
        if self.n_body == 0 || self.link_poses.len() != model.dofs() + 1 {
            return Real::INFINITY;
        }
        if model.link_poses(q, &mut self.link_poses).is_err() {
            // A configuration FK rejects (wrong length, NaN) is treated as touching.
            return 0.0;
        }
        let last = model.links().len().saturating_sub(1);
        let mut d = self.exact_below_m;
        for (i, (link, pose)) in model.links().iter().zip(&self.link_poses).enumerate() {
            for cap in &link.capsules {
                let a = (pose * cap.a_in_link).coords;
                let b = (pose * cap.b_in_link).coords;
                let centre = (a + b) * 0.5;
                let reach = 0.5 * (b - a).norm() + cap.radius_m;
                for (k, body) in self.body[..self.n_body].iter().enumerate() {
                    if i == last && self.ignore_last_link_body == Some(k) {
                        continue;
                    }
                    // Bounding spheres first: most pairs are far apart.
                    let body_centre = (body.a_in_base_m + body.b_in_base_m) * 0.5;
                    let body_reach = 0.5 * (body.b_in_base_m - body.a_in_base_m).norm() + body.radius_m;
                    if (centre - body_centre).norm() - reach - body_reach >= d {
                        continue;
                    }
                    let gap = segment_distance(&a, &b, &body.a_in_base_m, &body.b_in_base_m)
                        - cap.radius_m
                        - body.radius_m;
                    d = d.min(gap);
                }
            }
        }
        d
    }

    fn separation_slack_m(
        &mut self,
        model: &RobotModel,
        motion: &mut dyn FnMut(Real, &mut [Real]),
        horizon_s: Real,
        growth: &CapsuleGrowth,
    ) -> Real {
        if self.n_body == 0 || self.link_poses.len() != model.dofs() + 1 {
            return Real::INFINITY;
        }
        let n = model.dofs();
        let links = model.links().len();
        let first_gripper = links.saturating_sub(self.gripper_links);
        let mut q = [0.0; crate::config::MAX_JOINTS];
        let steps = self.separation_samples.max(1);
        let mut slack = Real::INFINITY;
        for k in 0..=steps {
            motion(horizon_s.max(0.0) * k as Real / steps as Real, &mut q[..n]);
            if model.link_poses(&q[..n], &mut self.link_poses).is_err() {
                return Real::NEG_INFINITY;
            }
            for (i, (link, pose)) in model.links().iter().zip(&self.link_poses).enumerate() {
                for cap in &link.capsules {
                    let a = (pose * cap.a_in_link).coords;
                    let b = (pose * cap.b_in_link).coords;
                    for (j, body) in self.body[..self.n_body].iter().enumerate() {
                        let grow = if i >= first_gripper { growth.gripper_m[j] } else { growth.links_m[j] };
                        let Some(grow) = grow else { continue };
                        let gap = segment_distance(&a, &b, &body.a_in_base_m, &body.b_in_base_m)
                            - cap.radius_m
                            - body.radius_m
                            - grow;
                        slack = slack.min(gap);
                    }
                }
            }
        }
        slack
    }

    fn gripper_links(&self) -> usize {
        self.gripper_links
    }
}

/// Distance between segments `p0-p1` and `q0-q1` (closest points, clamped to both).
pub fn segment_distance(p0: &Vec3, p1: &Vec3, q0: &Vec3, q1: &Vec3) -> Real {
    let u = p1 - p0;
    let v = q1 - q0;
    let w = p0 - q0;
    let a = u.dot(&u);
    let b = u.dot(&v);
    let c = v.dot(&v);
    let d = u.dot(&w);
    let e = v.dot(&w);
    let eps = 1e-12;
    // Minimize |w + s u - t v|^2 over s, t in [0, 1]: solve for s with t free, clamp, then
    // recompute t for the clamped s and clamp again (and s once more for a clamped t).
    let denom = a * c - b * b;
    let mut s = if a > eps && denom > eps * a * c { ((b * e - c * d) / denom).clamp(0.0, 1.0) } else { 0.0 };
    let mut t = if c > eps { ((b * s + e) / c).clamp(0.0, 1.0) } else { 0.0 };
    if a > eps {
        s = ((b * t - d) / a).clamp(0.0, 1.0);
        t = if c > eps { ((b * s + e) / c).clamp(0.0, 1.0) } else { 0.0 };
    }
    (w + u * s - v * t).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_known_cases() {
        let v = Vec3::new;
        // Crossing perpendicular segments 1 apart in z.
        let d =
            segment_distance(&v(-1.0, 0.0, 0.0), &v(1.0, 0.0, 0.0), &v(0.0, -1.0, 1.0), &v(0.0, 1.0, 1.0));
        assert!((d - 1.0).abs() < 1e-12);
        // Parallel, overlapping, 0.5 apart.
        let d = segment_distance(&v(0.0, 0.0, 0.0), &v(1.0, 0.0, 0.0), &v(0.5, 0.5, 0.0), &v(2.0, 0.5, 0.0));
        assert!((d - 0.5).abs() < 1e-12);
        // End to end, collinear, gap 1.
        let d = segment_distance(&v(0.0, 0.0, 0.0), &v(1.0, 0.0, 0.0), &v(2.0, 0.0, 0.0), &v(3.0, 0.0, 0.0));
        assert!((d - 1.0).abs() < 1e-12);
        // Point against segment.
        let d = segment_distance(&v(0.5, 2.0, 0.0), &v(0.5, 2.0, 0.0), &v(0.0, 0.0, 0.0), &v(1.0, 0.0, 0.0));
        assert!((d - 2.0).abs() < 1e-12);
    }

    #[test]
    fn segment_distance_matches_brute_force() {
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((seed >> 11) as Real / (1u64 << 53) as Real) * 2.0 - 1.0
        };
        for _ in 0..200 {
            let p: [Vec3; 4] = std::array::from_fn(|_| Vec3::new(rnd(), rnd(), rnd()));
            let d = segment_distance(&p[0], &p[1], &p[2], &p[3]);
            let mut best = Real::INFINITY;
            let n = 200;
            for i in 0..=n {
                let a = p[0] + (p[1] - p[0]) * (i as Real / n as Real);
                for j in 0..=n {
                    let b = p[2] + (p[3] - p[2]) * (j as Real / n as Real);
                    best = best.min((a - b).norm());
                }
            }
            assert!(d <= best + 1e-12, "closed form {d} above sampled {best}");
            assert!(best - d < 2e-2, "closed form {d} far below sampled {best}");
        }
    }
}
