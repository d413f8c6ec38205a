//! Stage 4 of a cycle: the execution monitors (the paper's section 3.1). They look at the
//! external torques, the predicted clearance, the target and the costs, and give the
//! supervisor at most one trigger, the most urgent.

use lissom_frames::Rotation;
use lissom_math::Real;

use crate::config::PersonReach;
use crate::controller::Controller;
use crate::events::{EventKind, ReplanCause, SuspendCause};
use crate::io::{CapsuleKind, Observation, Status, Vec3, MAX_BODY_CAPSULES};
use crate::monitor::CapsuleGrowth;
use crate::primitive::{ControlPrimitive, Segment, TaskFrame};
use crate::supervisor::{SupervisorState, Trigger};
use crate::trajectory::JointState;
use lissom_otg::{plan, ControlInterface, Synchronization};

/// The arm's closing speed counted in the slow-down's stop time is at most this [m/s] (a
/// kinematic failure reports an infinite tool speed).
const MAX_CLOSING_M_S: Real = 5.0;

/// A target point and its velocity in the base frame.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TargetMotion {
    pub position_m: Vec3,
    pub velocity_m_s: Vec3,
}

impl Controller {
    /// The trigger of this cycle, if any.
    pub(crate) fn monitor_events(
        &mut self,
        obs: &Observation<'_>,
        t_s: Real,
        plan_accepted: bool,
    ) -> Option<Trigger> {
        self.update_separation(t_s);
        let mut torque_joint = None;
        self.torque_ratio = 0.0;
        if let Some(tau) = obs.tau_ext_n_m {
            for (i, value) in tau.iter().enumerate() {
                let threshold = self.config.thresholds.external_torque_n_m[i];
                if threshold > 0.0 {
                    self.torque_ratio = self.torque_ratio.max(value.abs() / threshold);
                }
                if value.abs() > self.config.thresholds.external_torque_n_m[i] {
                    torque_joint = Some(i);
                    break;
                }
            }
        }
        let stop = if torque_joint.is_some() {
            Some(Status::StopExternalTorque)
        } else if !(self.separation_slack_m >= 0.0 && self.handover_slack_m >= 0.0) {
            Some(Status::StopCollisionPredicted)
        } else {
            None
        };
        match self.state {
            SupervisorState::Stopping => {
                return if self.guard.at_rest() { Some(Trigger::AtRest) } else { None };
            }
            SupervisorState::Stopped => {
                if self.stop_cause.is_fault() || stop.is_some() {
                    self.stop_clear_since_s = None;
                    return None;
                }
                let since = *self.stop_clear_since_s.get_or_insert(t_s);
                if t_s - since >= self.config.timeouts.stop_recovery_s {
                    self.log.push(t_s, EventKind::ReplanRequested, ReplanCause::AfterStop as i32);
                    return Some(Trigger::StopCleared);
                }
                return None;
            }
            _ => {}
        }
        if let Some(code) = stop {
            self.stop_cause = code;
            if let Some(joint) = torque_joint {
                self.log.push(t_s, EventKind::TorqueOverThreshold, joint as i32);
            }
            return Some(Trigger::StopRaised);
        }
        let suspend = self.suspend_event(t_s);
        match self.state {
            SupervisorState::Executing => {
                if plan_accepted {
                    return Some(Trigger::PlanAccepted);
                }
                if suspend.is_some() {
                    self.suspend_cause = suspend;
                    return Some(Trigger::SuspendRaised);
                }
                if self.active_primitive().is_some()
                    && self.pending.is_none()
                    && t_s - self.primitive_started_s >= self.config.timeouts.max_primitive_s
                {
                    self.log.push(t_s, EventKind::ReplanRequested, ReplanCause::PrimitiveTooLong as i32);
                    return Some(Trigger::MaxLoop);
                }
                None
            }
            SupervisorState::Suspended => {
                if plan_accepted {
                    return Some(Trigger::PlanAccepted);
                }
                if t_s - self.state_since_s >= self.config.timeouts.max_suspended_s {
                    self.log.push(t_s, EventKind::ReplanRequested, ReplanCause::SuspendedTooLong as i32);
                    return Some(Trigger::MaxLoop);
                }
                if suspend.is_none() {
                    return Some(Trigger::SuspendCleared);
                }
                None
            }
            _ => plan_accepted.then_some(Trigger::PlanAccepted),
        }
    }

    /// Speed and separation monitoring (ISO/TS 15066, see [`crate::SeparationConfig`]): the
    /// arm's motion if it continues one cycle and then brakes at the full limits, swept against
    /// the person's capsules each grown by how far it can move in `age + reaction + cycle +
    /// t_stop` ([`crate::SeparationConfig::reach_of`]) plus `C`. Sets
    /// `separation_slack_m` (below 0: stop), `clearance_m` (the distance now) and
    /// `offering_distance_m`.
    fn update_separation(&mut self, t_s: Real) {
        self.clearance_m = Real::INFINITY;
        self.separation_slack_m = Real::INFINITY;
        self.handover_slack_m = Real::INFINITY;
        self.separation_stop_time_s = Real::INFINITY;
        self.separation_stop_time_gripper_s = Real::INFINITY;
        self.offering_distance_m = Real::INFINITY;
        self.backoff_allowed = false;
        let Some(person) = self.person else { return };
        let n = self.model.dofs();
        let dt = self.config.cycle_s;
        let now = *self.guard.state();
        self.clearance_m = self.monitor.clearance_m(&self.model, &now.q[..n]);
        // The reaction cycle: the commanded motion continued at constant acceleration (what
        // the next command does, up to one cycle of jerk).
        let mut ahead = now;
        for i in 0..n {
            ahead.q[i] = now.q[i] + now.qd[i] * dt + 0.5 * now.qdd[i] * dt * dt;
            ahead.qd[i] = now.qd[i] + now.qdd[i] * dt;
        }
        let Ok(brake_s) = self.plan_brake_preview(&ahead) else {
            self.separation_slack_m = Real::NEG_INFINITY;
            return;
        };
        let sep = self.config.separation;
        let age_s = (t_s - person.t_s).max(0.0);
        // The links before the gripper are at rest once the joints that move them are: their
        // separation grows over that brake only (the person reaching them later finds them at
        // rest). Link `i` is moved by joints `0..i`.
        let links = self.model.links().len();
        let first_gripper_link = links.saturating_sub(self.monitor.gripper_links());
        let mut links_brake_s: Real = 0.0;
        self.separation_links_joints = first_gripper_link.saturating_sub(1).min(n);
        for j in 0..self.separation_links_joints {
            links_brake_s = links_brake_s.max(self.brake_plan.profile(j).duration());
        }
        let reaction_s = age_s + sep.reaction_s + dt;
        let c_m = self.config.thresholds.stop_clearance_m;
        let tool_speed = self.tool_speed_m_s(&now).max(self.tool_speed_m_s(&ahead));
        let flange = self.model.base_from_flange(&now.q[..n]).map(|p| p.translation.vector).ok();
        for (c, kind) in person.body().iter().zip(person.capsule_kinds()) {
            if let (CapsuleKind::Offering, Some(f)) = (kind, flange) {
                let d = point_segment_distance(&f, &c.a_in_base_m, &c.b_in_base_m) - c.radius_m;
                self.offering_distance_m = self.offering_distance_m.min(d);
            }
        }
        if let Some(f) = flange {
            self.backoff_allowed = self.person_not_closing_in(&person, &f);
        }
        // The hand-over: slow, and near the offering arm (see `SeparationConfig`).
        let handover = tool_speed <= sep.handover_speed_m_s && self.offering_distance_m < sep.handover_zone_m;
        // How fast each capsule closes on the flange: its measured velocity toward it, in every
        // mode (a swaying hand closes on a waiting, braking or tracking gripper alike; the
        // arm's own motion is in the swept brake).
        let mut closing_m_s = [0.0; MAX_BODY_CAPSULES];
        if let Some(f) = flange {
            for (i, c) in person.body().iter().enumerate() {
                let toward = f - closest_on_segment(&f, &c.a_in_base_m, &c.b_in_base_m);
                let d = toward.norm();
                if d > 0.0 {
                    closing_m_s[i] = self.person_velocity_m_s[i].dot(&toward).max(0.0) / d;
                }
            }
        }
        let mut growth = CapsuleGrowth::none();
        // The hand-over's plain clearances of the gripper (checked on their own: they are no
        // separation the slow-down can buy with speed).
        let mut plain = CapsuleGrowth::none();
        self.separation_reach = PersonReach::NONE;
        for (i, kind) in person.capsule_kinds().iter().enumerate() {
            let reach = sep.reach_of(*kind, self.person_speed_m_s[i]);
            let links_t = reaction_s + links_brake_s;
            let gripper_t = reaction_s + brake_s;
            // The slow-down buys stop time against the reach that bounds every capsule's.
            self.separation_reach = self.separation_reach.max(&reach);
            growth.links_m[i] = Some(reach.distance_m(links_t) + c_m);
            match (kind, handover) {
                // The consented approach still sees the offering arm close in at its measured
                // speed toward the gripper (a hand reaching 0.3 m/s toward it covers 2 cm in the
                // reaction time); moving across, or away, adds nothing.
                (CapsuleKind::Offering, true) => {
                    plain.gripper_m[i] =
                        Some(closing_m_s[i] * (reaction_s + brake_s) + sep.handover_clearance_m)
                }
                (CapsuleKind::Body, true) => plain.gripper_m[i] = Some(c_m),
                _ => growth.gripper_m[i] = Some(reach.distance_m(gripper_t) + c_m),
            }
        }
        let plan = &self.brake_plan;
        let mut motion = |t: Real, q: &mut [Real]| {
            if t < dt {
                for i in 0..n.min(q.len()) {
                    q[i] = now.q[i] + now.qd[i] * t + 0.5 * now.qdd[i] * t * t;
                }
            } else {
                for i in 0..n.min(q.len()) {
                    q[i] = plan.profile(i).at(t - dt).0;
                }
            }
        };
        let horizon_s = dt + brake_s;
        // The two link groups on their own: each has its own brake, and the slow-down needs
        // the stop time each one's slack allows.
        let (mut links_only, mut gripper_only) = (growth, growth);
        links_only.gripper_m = [None; MAX_BODY_CAPSULES];
        gripper_only.links_m = [None; MAX_BODY_CAPSULES];
        let slack_links = self.monitor.separation_slack_m(&self.model, &mut motion, horizon_s, &links_only);
        let slack_gripper =
            self.monitor.separation_slack_m(&self.model, &mut motion, horizon_s, &gripper_only);
        self.separation_slack_m = slack_links.min(slack_gripper);
        // The slack closes at the person's reach and at the arm's own speed: a longer stop is
        // also a longer way toward the person.
        let reach = PersonReach {
            speed_m_s: self.separation_reach.speed_m_s + tool_speed.min(MAX_CLOSING_M_S),
            standard_m_s: self.separation_reach.standard_m_s + tool_speed.min(MAX_CLOSING_M_S),
            ..self.separation_reach
        };
        let reserve_m = self.config.thresholds.slow_clearance_m;
        if reach.standard_m_s > 0.0 {
            // Below the reserve the allowed stop time is shorter than the brake's.
            let stop_time = |brake: Real, slack: Real| {
                let spare = slack - reserve_m;
                if spare >= 0.0 {
                    brake + reach.extra_time_s(reaction_s + brake, spare)
                } else {
                    brake
                        - (-spare)
                            / reach
                                .standard_m_s
                                .max(reach.speed_m_s + reach.acceleration_m_s2 * (reaction_s + brake))
                }
            };
            self.separation_stop_time_gripper_s = stop_time(brake_s, slack_gripper);
            self.separation_stop_time_s =
                stop_time(links_brake_s, slack_links).min(self.separation_stop_time_gripper_s);
        }
        self.handover_slack_m = if handover {
            self.monitor.separation_slack_m(&self.model, &mut motion, horizon_s, &plain)
        } else {
            Real::INFINITY
        };
    }

    /// Whether no person capsule closes on the flange faster than `backoff_closing_m_s`: a
    /// stopped arm may back off from a person who is not coming at it (see `SeparationConfig`).
    fn person_not_closing_in(&self, person: &crate::io::Human, flange: &Vec3) -> bool {
        let limit = self.config.separation.backoff_closing_m_s;
        person.body().iter().enumerate().all(|(i, c)| {
            let away = flange - closest_on_segment(flange, &c.a_in_base_m, &c.b_in_base_m);
            let d = away.norm();
            d <= 0.0 || self.person_velocity_m_s[i].dot(&away) / d <= limit
        })
    }

    /// Plans the fastest brake at the full limits from `from` into `brake_plan` (as the guard's
    /// stop does) and returns its duration [s].
    fn plan_brake_preview(&mut self, from: &JointState) -> Result<Real, lissom_otg::PlanError> {
        let l = &self.config.joint_limits;
        let input = &mut self.brake_input;
        for i in 0..l.dofs {
            // The continued cycle may pass the velocity limit by round-off: the OTG's brake
            // brings such a state back first.
            input.max_velocity[i] = l.velocity_max_rad_s[i];
            input.max_acceleration[i] = l.acceleration_max_rad_s2[i];
            input.max_jerk[i] = l.jerk_max_rad_s3[i];
            input.current_position[i] = from.q[i];
            input.current_velocity[i] = from.qd[i];
            input.current_acceleration[i] = from.qdd[i];
            input.target_velocity[i] = 0.0;
            input.target_acceleration[i] = 0.0;
        }
        input.control_interface = ControlInterface::Velocity;
        input.synchronization = Synchronization::None;
        input.minimum_duration_s = None;
        plan(input, &mut self.brake_plan)?;
        Ok(self.brake_plan.duration_s())
    }

    /// Linear speed of the flange origin at `state` (`|J_v qd|`) [m/s]; infinite when the
    /// kinematics fails (no hand-over exception then).
    fn tool_speed_m_s(&mut self, state: &JointState) -> Real {
        let n = self.model.dofs();
        if self.model.jacobian(&state.q[..n], &mut self.jacobian).is_err() {
            return Real::INFINITY;
        }
        self.flange_velocity_from_jacobian(state).norm()
    }

    fn flange_velocity_from_jacobian(&self, state: &JointState) -> Vec3 {
        let mut v = Vec3::zeros();
        for i in 0..self.model.dofs() {
            v += self.jacobian.fixed_view::<3, 1>(0, i) * state.qd[i];
        }
        v
    }

    /// The target of a primitive at `t_s`: its point moved with the object (or fixed in the
    /// robot frame). `None` when the primitive needs the tracker and it has no estimate.
    pub(crate) fn target_motion(&self, index: usize, t_s: Real) -> Option<TargetMotion> {
        // By reference: a primitive can hold a 16 kB trajectory, too much to copy per cycle.
        let primitive: &ControlPrimitive = self.primitives.get(index)?;
        let point = match primitive.segment {
            Segment::Target { point_in_frame_m, .. } => point_in_frame_m,
            _ => Vec3::zeros(),
        };
        match primitive.frame {
            TaskFrame::Robot => Some(TargetMotion { position_m: point, velocity_m_s: Vec3::zeros() }),
            TaskFrame::Object { base_from_object } => {
                let estimate = self.tracker.predict(t_s).ok()?;
                Some(TargetMotion {
                    position_m: estimate.position_m + rotate(&base_from_object, &point),
                    velocity_m_s: estimate.velocity_m_s,
                })
            }
        }
    }

    /// The active suspend event, if any; also updates the cost at the tool and the target.
    fn suspend_event(&mut self, t_s: Real) -> Option<SuspendCause> {
        let tool = self.model.base_from_flange(&self.guard.state().q[..self.model.dofs()]).ok()?;
        let tool_in_base = tool.translation.vector;
        self.cost_at_tool = self.maps.at(&tool_in_base).combined;
        if self.pending.is_some() {
            // The pending plan replaces the active primitive; its events no longer count.
            return None;
        }
        let index = self.active_primitive()?;
        let (needs_target, cost) = (self.primitives[index].needs_target(), self.primitives[index].cost);
        let probe = if needs_target {
            let lost = self
                .tracker
                .last_accepted_s()
                .is_none_or(|last| t_s - last > self.config.timeouts.target_lost_s);
            let target = if lost { None } else { self.target_motion(index, t_s + self.config.cycle_s) };
            self.target_in_base_m = target.map(|m| m.position_m);
            let Some(target) = target else {
                return Some(SuspendCause::TargetLost);
            };
            if (target.position_m - self.shoulder_in_base_m).norm()
                > self.config.thresholds.reach_fraction * self.reach_from_shoulder_m
            {
                return Some(SuspendCause::TargetUnreachable);
            }
            target.position_m
        } else {
            tool_in_base
        };
        if cost.require_looking && !self.maps.looking_at(&probe) {
            return Some(SuspendCause::NotLooking);
        }
        if self.maps.present() && self.maps.at(&probe).get(cost.kind) > cost.threshold {
            return Some(SuspendCause::CostOverThreshold);
        }
        None
    }
}

fn rotate(rotation: &Rotation, v: &Vec3) -> Vec3 {
    rotation * v
}

/// Distance from point `p` to segment `a-b`.
fn point_segment_distance(p: &Vec3, a: &Vec3, b: &Vec3) -> Real {
    (p - closest_on_segment(p, a, b)).norm()
}

fn closest_on_segment(p: &Vec3, a: &Vec3, b: &Vec3) -> Vec3 {
    let ab = b - a;
    let len2 = ab.dot(&ab);
    let s = if len2 > 0.0 { ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    a + ab * s
}
