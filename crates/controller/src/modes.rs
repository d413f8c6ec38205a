//! Stage 6 of a cycle: the motion for the next cycle.
//!
//! * Joint segment (mode 2 in the robot frame): the main trajectory sampled at `s(t + T)`.
//! * Mode 1, target tracking (Algorithm 1): a 3-DoF jerk-limited trajectory from the tool's
//!   current position, velocity and acceleration to the predicted target position *and
//!   velocity*, planned every cycle; its state one cycle ahead is the Cartesian reference.
//! * Mode 2, trajectory in the moving object frame (Algorithm 2): the primitive's Cartesian
//!   trajectory at `s(t + T)`, relative to the object, composed with the object's predicted
//!   motion (velocity and acceleration included) by `lissom_frames::motion::point_in_parent`.
//!
//! Cartesian references go through the velocity-level IK (with position and orientation
//! feedback), and every reference through the joint guard, which keeps the joint limits.

use lissom_frames::motion::{point_in_parent, FrameMotion, PointMotion};
use lissom_frames::{so3, Pose as FramePose, Rotation};
use lissom_math::Real;
use lissom_otg::{plan, Synchronization};
use nalgebra::{Translation3, Vector6};

use crate::config::MAX_JOINTS;
use crate::controller::Controller;
use crate::events::EventKind;
use crate::io::{Status, Vec3};
use crate::primitive::{Segment, StopCondition, TaskFrame};
use crate::supervisor::{next_state, SupervisorState, Trigger};
use crate::switch::apply_time_law;

/// A Cartesian reference further than this from the tool restarts from the tool's state [m].
const CART_RESYNC_M: Real = 0.05;

/// Times ahead of now at which the slow-down checks the path's joint speeds [s]: a plan that
/// accelerates must be slowed before its speed makes the stop too long (the time law needs
/// about 0.2 s to change the factor by 0.3).
const SLOW_DOWN_LOOKAHEAD_S: [Real; 4] = [0.0, 0.1, 0.2, 0.4];

/// The joint step of the back-off's finite differences [rad], and its largest joint speed
/// [rad/s].
const BACKOFF_STEP_RAD: Real = 1e-3;
const BACKOFF_MAX_RAD_S: Real = 0.5;
/// No back-off while an external torque exceeds this fraction of its stop threshold: someone
/// is pressing on the arm, whatever the perceived clearance says.
const BACKOFF_MAX_TORQUE_RATIO: Real = 0.2;

/// The largest speed a joint at rest acceleration brakes from within `t_s` at acceleration
/// limit `a` and jerk limit `j` (two jerk ramps, with a constant-deceleration phase once `t_s`
/// exceeds `2 a / j`) [rad/s].
fn brake_speed_rad_s(t_s: Real, a: Real, j: Real) -> Real {
    if !(t_s > 0.0) {
        return 0.0;
    }
    if t_s <= 2.0 * a / j {
        j * t_s * t_s / 4.0
    } else {
        a * (t_s - a / j)
    }
}

/// Position, velocity and acceleration of the flange origin, and its orientation.
#[derive(Debug, Clone, Copy)]
struct ToolState {
    position_m: Vec3,
    velocity_m_s: Vec3,
    acceleration_m_s2: Vec3,
    rotation: Rotation,
}

impl Controller {
    /// Compute and command the next cycle's joint state.
    pub(crate) fn move_one_cycle(&mut self, t_s: Real) -> Result<(), Status> {
        let suspend_fraction = self.config.suspend_limit_fraction;
        let brake =
            |this: &mut Self, fraction: Real| this.guard.brake(fraction).map_err(|_| Status::FaultInternal);
        match self.state {
            SupervisorState::Stopping => brake(self, 1.0),
            SupervisorState::Stopped if self.backing_off(t_s) => self.backoff_one_cycle(),
            SupervisorState::Stopped
            | SupervisorState::Idle
            | SupervisorState::Done
            | SupervisorState::Replanning => brake(self, suspend_fraction),
            SupervisorState::Suspended => {
                // On a joint segment the time law brings the motion to rest on the path;
                // elsewhere the guard stops gently and holds.
                if self.on_joint_segment() {
                    self.run_primitive(t_s)
                } else {
                    self.law.advance(self.config.cycle_s);
                    brake(self, suspend_fraction)
                }
            }
            SupervisorState::Executing => {
                if let Some(pending) = self.pending {
                    if t_s >= pending.t1_s - 0.5 * self.config.cycle_s {
                        self.switch_to_pending(t_s)?;
                    } else {
                        // Until t1 the predicted motion, whatever the primitives would do.
                        return self.run_bridge(pending.bridge);
                    }
                }
                if self.active_primitive().is_none() {
                    return brake(self, suspend_fraction);
                }
                self.update_speed_target(t_s);
                self.run_primitive(t_s)
            }
        }
    }

    /// Whether a stop for a predicted collision has lasted `backoff_after_s` with the person
    /// still too close but not closing in (see `SeparationConfig::backoff_after_s`).
    fn backing_off(&self, t_s: Real) -> bool {
        let sep = &self.config.separation;
        self.stop_cause == Status::StopCollisionPredicted
            && sep.backoff_speed_m_s > 0.0
            && self.backoff_allowed
            && self.clearance_m > sep.backoff_min_clearance_m
            && self.torque_ratio < BACKOFF_MAX_TORQUE_RATIO
            && !(self.separation_slack_m >= 0.0 && self.handover_slack_m >= 0.0)
            && t_s - self.state_since_s >= sep.backoff_after_s
    }

    /// One cycle of backing off: the joints move up the gradient of the arm's clearance to the
    /// person (finite differences of the monitor's clearance), at the joint speed that opens it
    /// at `backoff_speed_m_s` (at most `BACKOFF_MAX_RAD_S`), within the joint limits (the
    /// guard). The gradient, not a direction of the flange: the part of the arm nearest the
    /// person may be any link, and moving the flange away can swing another toward it.
    fn backoff_one_cycle(&mut self) -> Result<(), Status> {
        let n = self.model.dofs();
        let state = *self.guard.state();
        let mut q = state.q;
        let c0 = self.monitor.clearance_m(&self.model, &q[..n]);
        let mut gradient = [0.0; MAX_JOINTS];
        let mut norm2 = 0.0;
        for i in 0..n {
            q[i] += BACKOFF_STEP_RAD;
            gradient[i] = (self.monitor.clearance_m(&self.model, &q[..n]) - c0) / BACKOFF_STEP_RAD;
            q[i] = state.q[i];
            norm2 += gradient[i] * gradient[i];
        }
        let mut qd = [0.0; MAX_JOINTS];
        if norm2.is_finite() && norm2 > 1e-12 {
            let norm = norm2.sqrt();
            let speed = (self.config.separation.backoff_speed_m_s / norm).min(BACKOFF_MAX_RAD_S);
            for i in 0..n {
                qd[i] = gradient[i] / norm * speed;
            }
        }
        let qdd = [0.0; MAX_JOINTS];
        self.guard.track_velocity(&qd[..n], &qdd[..n]).map_err(|_| Status::FaultInternal)
    }

    pub(crate) fn on_joint_segment(&self) -> bool {
        matches!(self.active_primitive().map(|i| self.primitives[i].segment), Some(Segment::Joint { .. }))
    }

    /// Slow-down near the person, on the separation slack: the speed factor falls linearly
    /// from 1 at `slow_clearance_m` of slack to `min_speed_factor` at none (slower, the arm
    /// stops sooner and needs less separation); within `handover_zone_m` of the offering hand
    /// it is also capped so that the tool moves at most `handover_speed_m_s` (the hand-over
    /// rule, see [`crate::SeparationConfig`]). Frozen while a switch is pending, so that the
    /// predicted state at the switch stays true.
    fn update_speed_target(&mut self, t_s: Real) {
        if self.pending.is_some() {
            return;
        }
        let path_s = match self.active_primitive().map(|i| self.primitives[i].segment) {
            Some(Segment::Joint { t_start_s, t_end_s }) => Some((t_start_s + self.law.state().0, t_end_s)),
            _ => None,
        };
        let mut k = self.separation_speed_factor(path_s);
        if self.offering_distance_m < self.config.separation.handover_zone_m {
            let cap = self.handover_speed_factor();
            // Rounded down: the cap is a limit, not a target.
            k = k.min(((cap * 20.0).floor() / 20.0).max(0.05));
        }
        if (k - self.speed_target).abs() > 1e-9 {
            self.speed_target = k;
            self.log.push(t_s, EventKind::SpeedFactor, (k * 100.0).round() as i32);
        }
        let _ = self.law.set_target(self.speed_target);
    }

    /// The slow-down's speed factor from the separation, quantized to 5% so that noise does
    /// not re-plan the law every cycle. On a joint segment (`path_s`: the path time now) it is
    /// predicted: the stop time the slack allows, `t_brake + (slack - slow_clearance_m) / v_h`
    /// (slower, the brake is shorter and the person covers less ground meanwhile), gives each
    /// joint the speed it may brake from in that time, and the factor keeps the path's joint
    /// speeds here and a little ahead within those. In the Cartesian modes the commanded joint
    /// speeds at the present factor stand for the path's.
    pub(crate) fn separation_speed_factor(&self, path_s: Option<(Real, Real)>) -> Real {
        // The lookahead is in real time: at factor k the path advances k times as fast.
        let k_now = self.law.state().1.max(self.config.thresholds.min_speed_factor);
        self.separation_speed_factor_at(path_s, k_now)
    }

    pub(crate) fn separation_speed_factor_at(&self, path_s: Option<(Real, Real)>, k_now: Real) -> Real {
        let th = &self.config.thresholds;
        let slack = self.separation_slack_m;
        if slack == Real::INFINITY {
            return 1.0;
        }
        let k = match path_s {
            Some((tau_s, end_s)) if self.separation_reach.standard_m_s > 0.0 => {
                let l = &self.config.joint_limits;
                let n = self.model.dofs();
                let mut k: Real = 1.0;
                let mut sample = self.reference;
                for ahead_s in SLOW_DOWN_LOOKAHEAD_S {
                    self.main.sample((tau_s + k_now * ahead_s).min(end_s), &mut sample);
                    for i in 0..n {
                        let (a_max, j_max) = (l.acceleration_max_rad_s2[i], l.jerk_max_rad_s3[i]);
                        let stop_s = self.joint_stop_time_s(i);
                        // At factor k the path moves at k qd' and accelerates at about k^2 qd''
                        // (the law's own rate of change is small); an acceleration along the
                        // motion must be ramped out first, which lengthens the brake.
                        while k > 0.0 {
                            let v = k * sample.qd[i].abs();
                            let a = (k * k * sample.qdd[i] * sample.qd[i].signum()).max(0.0);
                            let ramp_s = a / j_max;
                            if v + a * a / (2.0 * j_max) <= brake_speed_rad_s(stop_s - ramp_s, a_max, j_max) {
                                break;
                            }
                            k -= 0.05;
                        }
                        k = k.max(0.0);
                    }
                }
                // Rounded down: the factor is a limit here.
                (k * 20.0).floor() / 20.0
            }
            _ if self.separation_reach.standard_m_s > 0.0 => {
                // The Cartesian modes: their joint speeds scale about with the factor (it
                // scales the Cartesian speed limit), so the commanded ones at `k_now` give it.
                let l = &self.config.joint_limits;
                let qd = &self.guard.state().qd;
                let mut k: Real = 1.0;
                for (i, v) in qd.iter().enumerate().take(self.model.dofs()) {
                    let v_allow = brake_speed_rad_s(
                        self.joint_stop_time_s(i),
                        l.acceleration_max_rad_s2[i],
                        l.jerk_max_rad_s3[i],
                    );
                    if v.abs() > v_allow {
                        k = k.min(k_now * v_allow / v.abs());
                    } else if v.abs() > 0.0 {
                        k = k.min((k_now * v_allow / v.abs()).max(k_now));
                    }
                }
                (k * 20.0).floor() / 20.0
            }
            _ => 1.0,
        };
        k.clamp(th.min_speed_factor, 1.0)
    }

    /// The speed factor at which the tool moves at `handover_speed_m_s`: on a joint segment
    /// from the path's tool speed here at factor 1, in the Cartesian modes from their speed
    /// limit per axis.
    fn handover_speed_factor(&mut self) -> Real {
        let v_hand = self.config.separation.handover_speed_m_s;
        let Some(index) = self.active_primitive() else { return 1.0 };
        let v_path = match self.primitives[index].segment {
            Segment::Joint { t_start_s, t_end_s } => {
                let (s, _, _) = self.law.state();
                let mut sample = self.reference;
                self.main.sample((t_start_s + s).min(t_end_s), &mut sample);
                let n = self.model.dofs();
                let q = self.guard.state().q;
                if self.model.jacobian(&q[..n], &mut self.jacobian).is_err() {
                    return self.config.thresholds.min_speed_factor;
                }
                let mut v = Vec3::zeros();
                for i in 0..n {
                    v += self.jacobian.fixed_view::<3, 1>(0, i) * sample.qd[i];
                }
                v.norm()
            }
            Segment::Target { .. } | Segment::Cartesian { .. } => self.config.cartesian.velocity_max_m_s,
        };
        if v_path > v_hand {
            v_hand / v_path
        } else {
            1.0
        }
    }

    /// Run the active primitive for one cycle and check its stop condition.
    fn run_primitive(&mut self, t_s: Real) -> Result<(), Status> {
        let Some(index) = self.active_primitive() else {
            return Ok(());
        };
        let cycle = self.config.cycle_s;
        let n = self.model.dofs();
        self.law.advance(cycle);
        let (s, rate, rate_dot) = self.law.state();
        let stop = self.primitives[index].stop;
        let frame = self.primitives[index].frame;
        let done = match self.primitives[index].segment {
            Segment::Joint { t_start_s, t_end_s } => {
                let tau = (t_start_s + s).min(t_end_s);
                self.main.sample(tau, &mut self.reference);
                apply_time_law(&mut self.reference, rate, rate_dot, n);
                let reference = self.reference;
                self.guard.track(&reference).map_err(|_| Status::FaultInternal)?;
                match stop {
                    StopCondition::SegmentEnd => {
                        let time_up = t_start_s + s >= t_end_s - 1e-9;
                        if time_up && index + 1 == self.primitives.len() {
                            // The last segment: done when arrived (the guard keeps pulling
                            // toward the held end meanwhile), not when the time is up.
                            self.settled(t_s, &reference)?
                        } else {
                            time_up
                        }
                    }
                    StopCondition::WithinDistance { distance_m, .. } => {
                        let mut end = self.reference;
                        self.main.sample(t_end_s, &mut end);
                        let a =
                            self.model.base_from_flange(&end.q[..n]).map_err(|_| Status::FaultInternal)?;
                        let b = self
                            .model
                            .base_from_flange(&self.guard.state().q[..n])
                            .map_err(|_| Status::FaultInternal)?;
                        (a.translation.vector - b.translation.vector).norm() < distance_m
                    }
                    StopCondition::Never => false,
                }
            }
            Segment::Target { base_from_tool, .. } => {
                let Some(target) = self.target_motion(index, t_s + cycle) else {
                    // No estimate (the suspend monitor reacts next cycle): hold gently.
                    return self
                        .guard
                        .brake(self.config.suspend_limit_fraction)
                        .map_err(|_| Status::FaultInternal);
                };
                self.target_in_base_m = Some(target.position_m);
                let tool = self.tool_state()?;
                // The Cartesian reference keeps its own state (so its trajectory is smooth
                // whatever the joint loop does) unless it drifted away from the tool.
                let start = match self.cart_reference {
                    Some(r) if (r.position_m - tool.position_m).norm() < CART_RESYNC_M => r,
                    _ => PointMotion {
                        position_m: tool.position_m,
                        velocity_m_s: tool.velocity_m_s,
                        acceleration_m_s2: tool.acceleration_m_s2,
                    },
                };
                let desired = self.track_target(&start, &target.position_m, &target.velocity_m_s, rate)?;
                self.cart_reference = Some(desired);
                self.cartesian_to_joint(&tool, &desired, &Vec3::zeros(), &base_from_tool)?;
                match stop {
                    StopCondition::WithinDistance { distance_m, speed_m_s } => {
                        (tool.position_m - target.position_m).norm() < distance_m
                            && (tool.velocity_m_s - target.velocity_m_s).norm() < speed_m_s
                    }
                    StopCondition::SegmentEnd | StopCondition::Never => false,
                }
            }
            Segment::Cartesian { ref trajectory, base_from_tool } => {
                let duration = trajectory.duration_s();
                let mut relative = PointMotion::at_rest(Vec3::zeros());
                for i in 0..3 {
                    let (p, v, a, _) = trajectory.profile(i).at(s.min(duration));
                    relative.position_m[i] = p;
                    if s < duration {
                        relative.velocity_m_s[i] = v * rate;
                        relative.acceleration_m_s2[i] = a * rate * rate + v * rate_dot;
                    }
                }
                let frame_motion = match frame {
                    TaskFrame::Robot => FrameMotion::at_rest(FramePose::identity()),
                    TaskFrame::Object { base_from_object } => {
                        let Ok(estimate) = self.tracker.predict(t_s + cycle) else {
                            return self
                                .guard
                                .brake(self.config.suspend_limit_fraction)
                                .map_err(|_| Status::FaultInternal);
                        };
                        let mut m = FrameMotion::at_rest(FramePose::from_parts(
                            Translation3::from(estimate.position_m),
                            base_from_object,
                        ));
                        m.linear_velocity_m_s = estimate.velocity_m_s;
                        m.linear_acceleration_m_s2 = estimate.acceleration_m_s2;
                        m
                    }
                };
                let desired = point_in_parent(&frame_motion, &relative);
                let tool = self.tool_state()?;
                self.cartesian_to_joint(
                    &tool,
                    &desired,
                    &frame_motion.angular_velocity_rad_s,
                    &base_from_tool,
                )?;
                match stop {
                    StopCondition::SegmentEnd => s >= duration,
                    StopCondition::WithinDistance { distance_m, .. } => {
                        s >= duration && (tool.position_m - desired.position_m).norm() < distance_m
                    }
                    StopCondition::Never => false,
                }
            }
        };
        if done {
            self.active += 1;
            self.cart_reference = None;
            self.law.rebase();
            self.primitive_started_s = t_s;
            self.settling_since_s = None;
            if self.active < self.primitives.len() {
                self.log.push(t_s, EventKind::PrimitiveStarted, self.active as i32);
            } else if let Some(next) = next_state(self.state, Trigger::PrimitivesDone) {
                self.enter(next, t_s);
            }
        }
        Ok(())
    }

    /// Whether the commanded state (just moved toward `end`, the held end of the last joint
    /// segment) has arrived there: positions within `arrival_tolerance_rad`, velocities within
    /// ten times that per second. Not arrived `settle_timeout_s` after the segment's time was
    /// used up is the fault `FaultNotArrived`.
    fn settled(&mut self, t_s: Real, end: &crate::trajectory::JointState) -> Result<bool, Status> {
        let tol = self.config.thresholds.arrival_tolerance_rad;
        let (dq, dqd, _) = self.guard.state().max_difference(end, self.model.dofs());
        if dq <= tol && dqd <= 10.0 * tol {
            return Ok(true);
        }
        let since = *self.settling_since_s.get_or_insert(t_s);
        if t_s - since > self.config.timeouts.settle_timeout_s {
            return Err(Status::FaultNotArrived);
        }
        Ok(false)
    }

    /// The flange's state from the commanded joint state: `v = J qd`, `a = J qdd + Jdot qd`.
    fn tool_state(&mut self) -> Result<ToolState, Status> {
        let n = self.model.dofs();
        let s = *self.guard.state();
        let pose = self.model.jacobian(&s.q[..n], &mut self.jacobian).map_err(|_| Status::FaultInternal)?;
        let mut v = Vector6::zeros();
        let mut a = self.model.jdot_qdot(&s.q[..n], &s.qd[..n]).map_err(|_| Status::FaultInternal)?;
        for i in 0..n {
            let column = self.jacobian.fixed_view::<6, 1>(0, i);
            v += column * s.qd[i];
            a += column * s.qdd[i];
        }
        Ok(ToolState {
            position_m: pose.translation.vector,
            velocity_m_s: v.fixed_rows::<3>(0).into_owned(),
            acceleration_m_s2: a.fixed_rows::<3>(0).into_owned(),
            rotation: Rotation::from_rotation_matrix(&pose.rotation),
        })
    }

    /// Mode 1 (Algorithm 1): plan from the reference state to the target's predicted position
    /// *and velocity* and take the state one cycle ahead. Arriving with the target's velocity
    /// is what lets the arm follow a moving hand without a steady lag: once on the target the
    /// plan has zero length and continues at that velocity, which is where the target goes.
    fn track_target(
        &mut self,
        start: &PointMotion,
        target_m: &Vec3,
        target_velocity_m_s: &Vec3,
        rate: Real,
    ) -> Result<PointMotion, Status> {
        let c = &self.config.cartesian;
        let vmax = c.velocity_max_m_s * rate.max(0.05);
        let input = &mut self.cart_input;
        input.synchronization = Synchronization::Time;
        for i in 0..3 {
            input.current_position[i] = start.position_m[i];
            input.current_velocity[i] = start.velocity_m_s[i];
            input.current_acceleration[i] = start.acceleration_m_s2[i];
            input.max_velocity[i] = vmax;
            input.max_acceleration[i] = c.acceleration_max_m_s2;
            input.max_jerk[i] = c.jerk_max_m_s3;
            input.target_velocity[i] = target_velocity_m_s[i].clamp(-0.9 * vmax, 0.9 * vmax);
            input.target_acceleration[i] = 0.0;
            input.target_position[i] = target_m[i];
        }
        plan(input, &mut self.cart_trajectory).map_err(|_| Status::FaultInternal)?;
        let mut out = PointMotion::at_rest(Vec3::zeros());
        let t = self.config.cycle_s;
        for i in 0..3 {
            let (p, v, a, _) = self.cart_trajectory.profile(i).at(t);
            out.position_m[i] = p;
            out.velocity_m_s[i] = v;
            out.acceleration_m_s2[i] = a;
        }
        Ok(out)
    }

    /// Velocity-level IK of a Cartesian reference for the next cycle, then the joint guard.
    ///
    /// `qd_ref = J^#(q) [v_ref + K (p_ref - p(q)); w]` and `qdd_ref = J^#(q)(a_ref - Jdot qd)`,
    /// given to the guard as a velocity target: a position target would have to agree with
    /// the velocity and acceleration to 1e-7 rad to be reachable in one cycle, which three
    /// separate IK solutions do not, and the OTG then overshoots and comes back. The position
    /// error feedback `K` (`cartesian_gain_per_s`) removes the drift of integrating velocities.
    fn cartesian_to_joint(
        &mut self,
        tool: &ToolState,
        desired: &PointMotion,
        angular_velocity_rad_s: &Vec3,
        base_from_tool: &Rotation,
    ) -> Result<(), Status> {
        let n = self.model.dofs();
        let state = *self.guard.state();
        let wmax = self.config.cartesian.angular_velocity_max_rad_s;
        let rotation_error = so3::log(&(base_from_tool * tool.rotation.inverse()));
        let mut angular = angular_velocity_rad_s + rotation_error * self.config.orientation_gain_per_s;
        if angular.norm() > wmax {
            angular *= wmax / angular.norm();
        }
        let linear =
            desired.velocity_m_s + (desired.position_m - tool.position_m) * self.config.cartesian_gain_per_s;
        let twist = Vector6::new(linear.x, linear.y, linear.z, angular.x, angular.y, angular.z);
        let fail = |_: lissom_kinematics::InputError| Status::FaultInternal;
        let mut qd = [0.0; MAX_JOINTS];
        self.ik.joint_velocity(&self.model, &state.q[..n], &twist, &mut qd[..n]).map_err(fail)?;
        let acceleration = Vector6::new(
            desired.acceleration_m_s2.x,
            desired.acceleration_m_s2.y,
            desired.acceleration_m_s2.z,
            0.0,
            0.0,
            0.0,
        );
        let mut qdd = [0.0; MAX_JOINTS];
        self.ik
            .joint_acceleration(&self.model, &state.q[..n], &state.qd[..n], &acceleration, &mut qdd[..n])
            .map_err(fail)?;
        // Speed and separation: the joint speeds the separation allows to brake from (the
        // feedback and the null-space motion do not scale with the speed factor, so the
        // Cartesian modes are limited here too), the whole velocity scaled to keep its
        // direction.
        // Rising at most at the time law's rate (falling at once): a scale that jumps back up
        // makes the guard accelerate, which lengthens the brake and takes the slack away.
        let rise = self.config.time_law.rate_change_max_per_s * self.config.cycle_s;
        let scale = self.separation_velocity_scale(&qd[..n]).min(self.velocity_scale + rise);
        self.velocity_scale = scale;
        for i in 0..n {
            qd[i] *= scale;
            qdd[i] *= scale;
        }
        self.guard.track_velocity(&qd[..n], &qdd[..n]).map_err(|_| Status::FaultInternal)
    }

    /// The stop time the separation allows joint `i`: the smaller of both link groups' for the
    /// joints that move the links before the gripper, the gripper's own for the others [s].
    fn joint_stop_time_s(&self, i: usize) -> Real {
        if i < self.separation_links_joints {
            self.separation_stop_time_s
        } else {
            self.separation_stop_time_gripper_s
        }
    }

    /// The factor (0..=1) that brings every joint speed of `qd` within what can brake in
    /// the stop time the separation allows.
    fn separation_velocity_scale(&self, qd: &[Real]) -> Real {
        if self.separation_stop_time_s == Real::INFINITY {
            return 1.0;
        }
        let l = &self.config.joint_limits;
        let qdd = &self.guard.state().qdd;
        let mut scale: Real = 1.0;
        for (i, v) in qd.iter().enumerate() {
            // The guard reaches the scaled speed with some acceleration, whose ramp-down
            // lengthens the brake: the time for it is taken off the allowed stop.
            let ramp_s = 2.0 * qdd[i].abs() / l.jerk_max_rad_s3[i];
            let v_allow = brake_speed_rad_s(
                self.joint_stop_time_s(i) - ramp_s,
                l.acceleration_max_rad_s2[i],
                l.jerk_max_rad_s3[i],
            );
            if v.abs() > v_allow {
                scale = scale.min(v_allow / v.abs());
            }
        }
        scale
    }
}
