//! The joint guard: the last stage of every cycle. It owns the commanded joint state and moves
//! it one cycle with a jerk-limited joint-space OTG, so every command keeps the position,
//! velocity, acceleration and jerk limits whatever the stages before it asked for.
//!
//! * [`JointGuard::track`]: plan from the commanded state to the reference state of the next
//!   cycle with a minimum duration of one cycle. A reference that moves within the limits is
//!   reached exactly at the cycle; one that jumps is approached as fast as the limits allow.
//! * [`JointGuard::brake`]: the fastest stop within (a fraction of) the limits: every joint
//!   brings its velocity to zero on its own time-optimal profile (no synchronization, so no
//!   joint waits for another). Planned once and then sampled, so the stop is deterministic.
//!
//! **Why every command stays within the velocity limit.** The velocity interface of the OTG
//! does not bound the velocity, and a state can be inside every limit and still be doomed:
//! with `a > 0` at `v`, bringing the acceleration to zero at jerk `j` ends at `v + a^2 / 2j`.
//! The guard keeps every commanded state *recoverable* (`|a| <= amax`, `|v| <= vmax` and
//! `|v + a|a| / 2j| <= vmax` at the full jerk limit, [`recoverable`]), which holds along any
//! time-optimal profile from a recoverable state to a target that can be both reached and left
//! within the velocity limit (`|v| + a^2 / 2j <= vmax`, [`reachable_target`]): in every
//! constant-jerk piece of such a profile `v + a|a| / 2j` moves monotonically toward its value
//! at the target. So tracking trims its references to such targets and checks the sample; a
//! joint whose time-synchronized profile (stretched to another joint's duration) leaves the
//! recoverable set takes its own time-optimal profile instead. A brake at a fraction of the
//! jerk limit is recoverable only when the fraction is large enough for the state
//! ([`brake_fraction_needed`]); each joint's fraction is raised to that.

use lissom_math::Real;
use lissom_otg::{plan, ControlInterface, Input, PlanError, Synchronization, Trajectory};

use crate::config::{JointLimitSet, MAX_JOINTS};
use crate::trajectory::JointState;

/// Targets keep this fraction inside the velocity and acceleration limits (and brakes inside the
/// velocity limit), so that the OTG's round-off (1e-12 relative) never lands a command outside.
const LIMIT_SHRINK: Real = 1e-6;

/// Whether a joint at velocity `v` and acceleration `a` can still bring its acceleration to
/// zero at jerk `jerk` without passing `vmax`, and is inside the velocity and acceleration
/// limits.
pub(crate) fn recoverable(v: Real, a: Real, vmax: Real, amax: Real, jerk: Real) -> bool {
    let after_ramp = v + a * a.abs() / (2.0 * jerk);
    a.abs() <= amax && v.abs() <= vmax && after_ramp.abs() <= vmax
}

/// The target nearest to `(v, a)` that a jerk-limited profile can reach from zero acceleration
/// and leave to zero acceleration without passing `vmax`: `|v| + a^2 / 2j <= vmax`, the
/// velocity clamped and kept, the acceleration reduced.
pub(crate) fn reachable_target(v: Real, a: Real, vmax: Real, amax: Real, jerk: Real) -> (Real, Real) {
    let v = v.clamp(-vmax, vmax);
    let a_room = amax.min((2.0 * jerk * (vmax - v.abs())).max(0.0).sqrt());
    (v, a.clamp(-a_room, a_room))
}

/// The smallest fraction of the jerk limit `jerk` with which a joint at `(v, a)` brings its
/// acceleration to zero without passing `vmax` (at most 1: a state that needs more is not
/// recoverable, and the full limit is the best left).
pub(crate) fn brake_fraction_needed(v: Real, a: Real, vmax: Real, jerk: Real) -> Real {
    if a == 0.0 {
        return 0.0;
    }
    let room = if a > 0.0 { vmax - v } else { vmax + v };
    if !(room > 0.0) {
        return 1.0;
    }
    (a * a / (2.0 * jerk * room)).min(1.0)
}

/// What the guard is doing.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Plan {
    /// Re-planned every cycle toward a reference.
    Tracking,
    /// Braking with the given limit fraction; the stored trajectory is sampled.
    Braking(Real),
}

/// The joint guard.
#[derive(Debug, Clone)]
pub struct JointGuard {
    dofs: usize,
    cycle_s: Real,
    limits: JointLimitSet,
    margin_rad: Real,
    state: JointState,
    input: Input,
    trajectory: Trajectory,
    /// One joint's own one-cycle plan, when its synchronized profile leaves the recoverable
    /// states (see the module documentation).
    joint_input: Input,
    joint_trajectory: Trajectory,
    mode: Plan,
    elapsed_s: Real,
}

impl JointGuard {
    /// A guard at rest at `q`.
    pub fn new(limits: &JointLimitSet, cycle_s: Real, margin_rad: Real, q: &[Real]) -> Self {
        let dofs = limits.dofs;
        let mut input = Input::new(dofs.max(1));
        input.synchronization = Synchronization::Time;
        input.cycle_s = cycle_s;
        for i in 0..dofs {
            input.max_velocity[i] = limits.velocity_max_rad_s[i];
            input.max_acceleration[i] = limits.acceleration_max_rad_s2[i];
            input.max_jerk[i] = limits.jerk_max_rad_s3[i];
        }
        let mut joint_input = Input::new(1);
        joint_input.synchronization = Synchronization::Time;
        joint_input.cycle_s = cycle_s;
        Self {
            dofs,
            cycle_s,
            limits: *limits,
            margin_rad,
            state: JointState::at_rest(q),
            input,
            trajectory: Trajectory::new(),
            joint_input,
            joint_trajectory: Trajectory::new(),
            mode: Plan::Tracking,
            elapsed_s: 0.0,
        }
    }

    /// The commanded state.
    pub fn state(&self) -> &JointState {
        &self.state
    }

    /// Restart from a given state (the measured one after a reset or a following fault).
    pub fn reset_to(&mut self, state: &JointState) {
        self.state = *state;
        self.mode = Plan::Tracking;
    }

    /// `true` when every joint's velocity and acceleration are (numerically) zero.
    pub fn at_rest(&self) -> bool {
        (0..self.dofs).all(|i| self.state.qd[i].abs() < 1e-6 && self.state.qdd[i].abs() < 1e-5)
    }

    /// `true` while a brake is running.
    pub fn braking(&self) -> bool {
        matches!(self.mode, Plan::Braking(_))
    }

    /// The full limits, shrunk by [`LIMIT_SHRINK`] where targets must stay inside them:
    /// `(vmax, amax, jmax)` of joint `i`.
    fn target_limits(&self, i: usize) -> (Real, Real, Real) {
        let l = &self.limits;
        (
            l.velocity_max_rad_s[i] * (1.0 - LIMIT_SHRINK),
            l.acceleration_max_rad_s2[i] * (1.0 - LIMIT_SHRINK),
            l.jerk_max_rad_s3[i],
        )
    }

    /// Whether joint `i` of `state` is recoverable at the full limits.
    fn joint_recoverable(&self, state: &JointState, i: usize) -> bool {
        let l = &self.limits;
        recoverable(
            state.qd[i],
            state.qdd[i],
            l.velocity_max_rad_s[i],
            l.acceleration_max_rad_s2[i],
            l.jerk_max_rad_s3[i],
        )
    }

    fn set_limits(&mut self, fraction: Real) {
        for i in 0..self.dofs {
            self.input.max_velocity[i] = self.limits.velocity_max_rad_s[i];
            self.input.max_acceleration[i] = fraction * self.limits.acceleration_max_rad_s2[i];
            self.input.max_jerk[i] = fraction * self.limits.jerk_max_rad_s3[i];
        }
    }

    fn load_current(&mut self) {
        let n = self.dofs;
        self.input.current_position[..n].copy_from_slice(&self.state.q[..n]);
        self.input.current_velocity[..n].copy_from_slice(&self.state.qd[..n]);
        self.input.current_acceleration[..n].copy_from_slice(&self.state.qdd[..n]);
    }

    fn sample(&mut self, t_s: Real) {
        for i in 0..self.dofs {
            let (p, v, a, _) = self.trajectory.profile(i).at(t_s);
            self.state.q[i] = p;
            self.state.qd[i] = v;
            self.state.qdd[i] = a;
        }
    }

    /// The position margins of joint `i` (the reference is held inside them).
    fn margins(&self, i: usize) -> (Real, Real) {
        let l = &self.limits;
        (l.position_min_rad[i] + self.margin_rad, l.position_max_rad[i] - self.margin_rad)
    }

    /// Plan joint `i` alone from `from` at the full limits into `joint_trajectory`: toward
    /// `target` (position, velocity, acceleration) through `interface`, or with `target` `None`
    /// the fastest stop.
    fn plan_joint(
        &mut self,
        i: usize,
        from: &JointState,
        interface: ControlInterface,
        target: Option<(Real, Real, Real)>,
    ) -> Result<(), PlanError> {
        let l = &self.limits;
        let own = &mut self.joint_input;
        own.max_velocity[0] = l.velocity_max_rad_s[i];
        own.max_acceleration[0] = l.acceleration_max_rad_s2[i];
        own.max_jerk[0] = l.jerk_max_rad_s3[i];
        own.current_position[0] = from.q[i];
        own.current_velocity[0] = from.qd[i];
        own.current_acceleration[0] = from.qdd[i];
        let (p, v, a) = target.unwrap_or((from.q[i], 0.0, 0.0));
        own.control_interface = if target.is_some() { interface } else { ControlInterface::Velocity };
        own.minimum_duration_s = target.map(|_| self.cycle_s);
        own.target_position[0] = p;
        own.target_velocity[0] = v;
        own.target_acceleration[0] = a;
        plan(own, &mut self.joint_trajectory)
    }

    /// Joint `i`'s state `t_s` into `joint_trajectory` (a stop: at rest past its end).
    fn sample_joint(&mut self, i: usize, t_s: Real, stop: bool) {
        let profile = self.joint_trajectory.profile(0);
        let (p, v, a, _) = profile.at(t_s);
        let ended = stop && t_s >= profile.duration();
        self.state.q[i] = p;
        self.state.qd[i] = if ended { 0.0 } else { v };
        self.state.qdd[i] = if ended { 0.0 } else { a };
    }

    /// Whether joint `i`'s fastest stop from `state` ends inside its position margins. A cheap
    /// bound first (the speed never exceeds `|v| + a^2 / 2j` on the way, for at most the time
    /// to end the acceleration, decelerate and ramp), the stop itself only near a margin.
    fn stops_inside(&mut self, i: usize, state: &JointState) -> Result<bool, PlanError> {
        let l = &self.limits;
        let (v, a, q) = (state.qd[i], state.qdd[i], state.q[i]);
        let (amax, jmax) = (l.acceleration_max_rad_s2[i], l.jerk_max_rad_s3[i]);
        let speed = v.abs() + a * a / (2.0 * jmax);
        let reach = speed * (a.abs() / jmax + speed / amax + 2.0 * amax / jmax);
        let (lo, hi) = self.margins(i);
        if q - reach >= lo && q + reach <= hi {
            return Ok(true);
        }
        self.plan_joint(i, state, ControlInterface::Velocity, None)?;
        let profile = self.joint_trajectory.profile(0);
        let end = profile.at(profile.duration()).0;
        Ok(end >= lo - 1e-9 && end <= hi + 1e-9)
    }

    /// Plan and take one cycle of the tracking problem loaded in `self.input` (limits, current
    /// state, targets, interface). Joints whose synchronized sample is not recoverable (or all,
    /// when the synchronized plan fails) take one cycle of their own time-optimal profile to
    /// the same target instead, which stays recoverable (module documentation). A joint whose
    /// fastest stop from the new state would end past a position margin takes one cycle of its
    /// fastest stop from the commanded state instead: that stop ended inside (it was checked
    /// the cycle before), so the commanded state can always stop inside the margins.
    fn step_tracking(&mut self) -> Result<(), PlanError> {
        let start = self.state;
        let synchronized = plan(&self.input, &mut self.trajectory).is_ok();
        if synchronized {
            self.sample(self.cycle_s);
        }
        let interface = self.input.control_interface;
        for i in 0..self.dofs {
            if !synchronized || !self.joint_recoverable(&self.state, i) {
                let target = (
                    self.input.target_position[i],
                    self.input.target_velocity[i],
                    self.input.target_acceleration[i],
                );
                self.plan_joint(i, &start, interface, Some(target))?;
                self.sample_joint(i, self.cycle_s, false);
            }
            let next = self.state;
            if !self.stops_inside(i, &next)? {
                self.plan_joint(i, &start, interface, None)?;
                self.sample_joint(i, self.cycle_s, true);
            }
        }
        Ok(())
    }

    /// One cycle toward `reference` (the desired state at the next cycle).
    pub fn track(&mut self, reference: &JointState) -> Result<(), PlanError> {
        if self.mode != Plan::Tracking {
            self.mode = Plan::Tracking;
        }
        self.set_limits(1.0);
        self.load_current();
        self.input.control_interface = ControlInterface::Position;
        self.input.synchronization = Synchronization::Time;
        self.input.minimum_duration_s = Some(self.cycle_s);
        for i in 0..self.dofs {
            let l = &self.limits;
            let lo = l.position_min_rad[i] + self.margin_rad;
            let hi = l.position_max_rad[i] - self.margin_rad;
            let (vmax, amax, jmax) = self.target_limits(i);
            let mut q = reference.q[i];
            let mut v = reference.qd[i];
            let mut a = reference.qdd[i];
            if q <= lo || q >= hi {
                // At the position margin the reference is held at rest on the margin.
                q = q.clamp(lo, hi);
                v = 0.0;
                a = 0.0;
            }
            // A target the OTG can arrive at without crossing the velocity limit (it rejects
            // the others) and leave without crossing it (else the next cycle is doomed).
            let (v, a) = reachable_target(v, a, vmax, amax, jmax);
            self.input.target_position[i] = q;
            self.input.target_velocity[i] = v;
            self.input.target_acceleration[i] = a;
        }
        self.step_tracking()
    }

    /// One cycle toward the joint velocity `qd_ref` and acceleration `qdd_ref` (the Cartesian
    /// modes, whose references come from the velocity IK and need not be reachable in one
    /// cycle: a position target would make the OTG overshoot and come back). Near a position
    /// limit the velocity toward it is bounded by what can still brake before the margin, at
    /// half the acceleration limit. The velocity interface does not bound the velocity on the
    /// way: the targets are trimmed to ones that can be reached and left within it, and the
    /// sample is checked (module documentation).
    pub fn track_velocity(&mut self, qd_ref: &[Real], qdd_ref: &[Real]) -> Result<(), PlanError> {
        self.mode = Plan::Tracking;
        self.set_limits(1.0);
        self.load_current();
        self.input.control_interface = ControlInterface::Velocity;
        self.input.synchronization = Synchronization::Time;
        self.input.minimum_duration_s = Some(self.cycle_s);
        for i in 0..self.dofs {
            let l = &self.limits;
            let (vmax, amax, jmax) = self.target_limits(i);
            let q = self.state.q[i];
            let room_hi = (l.position_max_rad[i] - self.margin_rad - q).max(0.0);
            let room_lo = (q - l.position_min_rad[i] - self.margin_rad).max(0.0);
            let v_hi = vmax.min((amax * room_hi).sqrt());
            let v_lo = vmax.min((amax * room_lo).sqrt());
            let v = qd_ref[i].clamp(-v_lo, v_hi);
            let a = if v == qd_ref[i] { qdd_ref[i] } else { 0.0 };
            let (v, a) = reachable_target(v, a, vmax, amax, jmax);
            self.input.target_velocity[i] = v;
            self.input.target_acceleration[i] = a;
        }
        self.step_tracking()
    }

    /// The brake problem at `fraction` of the acceleration and jerk limits from the commanded
    /// state, into `input`. Each joint's fraction is raised to what its state needs not to
    /// pass the velocity limit ([`brake_fraction_needed`]): a gentle brake of a joint that is
    /// accelerating near its velocity limit would take too long to end the acceleration.
    fn load_brake(&self, fraction: Real, input: &mut Input) {
        for i in 0..self.dofs {
            let l = &self.limits;
            let vmax = l.velocity_max_rad_s[i] * (1.0 - LIMIT_SHRINK);
            let (v, a) = (self.state.qd[i], self.state.qdd[i]);
            let f = fraction.max(brake_fraction_needed(v, a, vmax, l.jerk_max_rad_s3[i])).min(1.0);
            input.max_velocity[i] = l.velocity_max_rad_s[i];
            input.max_acceleration[i] = f * l.acceleration_max_rad_s2[i];
            input.max_jerk[i] = f * l.jerk_max_rad_s3[i];
            input.current_position[i] = self.state.q[i];
            input.current_velocity[i] = v;
            input.current_acceleration[i] = a;
            input.target_velocity[i] = 0.0;
            input.target_acceleration[i] = 0.0;
        }
        input.control_interface = ControlInterface::Velocity;
        input.synchronization = Synchronization::None;
        input.minimum_duration_s = None;
    }

    /// Plan the brake at `fraction` (see `load_brake`) into `out`. A joint whose gentler stop
    /// would end past a position margin stops at the full limits instead (which ends inside:
    /// tracking keeps that true).
    fn plan_brake(&self, fraction: Real, input: &mut Input, out: &mut Trajectory) -> Result<(), PlanError> {
        self.load_brake(fraction, input);
        plan(input, out)?;
        let mut again = false;
        for i in 0..self.dofs {
            let l = &self.limits;
            let profile = out.profile(i);
            let end = profile.at(profile.duration()).0;
            let (lo, hi) = self.margins(i);
            let full = input.max_jerk[i] >= l.jerk_max_rad_s3[i];
            if !full && (end < lo || end > hi) {
                input.max_acceleration[i] = l.acceleration_max_rad_s2[i];
                input.max_jerk[i] = l.jerk_max_rad_s3[i];
                again = true;
            }
        }
        if again {
            plan(input, out)?;
        }
        Ok(())
    }

    /// Start (or continue) the fastest stop within `fraction` of the acceleration and jerk
    /// limits (raised per joint where the state needs it, see `load_brake`), and advance it one
    /// cycle. Starting a stronger brake (a larger fraction) while a gentler one runs re-plans
    /// from the current state.
    pub fn brake(&mut self, fraction: Real) -> Result<(), PlanError> {
        let replan = match self.mode {
            Plan::Braking(f) => fraction > f + 1e-12,
            Plan::Tracking => true,
        };
        if replan {
            let mut input = self.input;
            let mut trajectory = Trajectory::new();
            self.plan_brake(fraction, &mut input, &mut trajectory)?;
            self.input = input;
            self.trajectory = trajectory;
            self.mode = Plan::Braking(fraction);
            self.elapsed_s = 0.0;
        }
        self.elapsed_s += self.cycle_s;
        self.sample(self.elapsed_s);
        // Past the end the profile keeps its final (zero) acceleration: exactly at rest.
        if self.elapsed_s >= self.trajectory.duration_s() {
            for i in 0..self.dofs {
                self.state.qd[i] = 0.0;
                self.state.qdd[i] = 0.0;
            }
        }
        Ok(())
    }

    /// The state `dt_s` from now if [`JointGuard::brake`] at `fraction` runs every cycle until
    /// then: the stored brake continued, or (when `brake` would plan one) a fresh brake from the
    /// commanded state. Used to predict the state at a mode-3 switch time.
    pub(crate) fn predict_brake(&self, fraction: Real, dt_s: Real) -> Result<JointState, PlanError> {
        let replan = match self.mode {
            Plan::Braking(f) => fraction > f + 1e-12,
            Plan::Tracking => true,
        };
        let mut fresh = Trajectory::new();
        let (trajectory, t) = if replan {
            let mut input = self.input;
            self.plan_brake(fraction, &mut input, &mut fresh)?;
            (&fresh, dt_s)
        } else {
            (&self.trajectory, self.elapsed_s + dt_s)
        };
        let mut out = self.state;
        for i in 0..self.dofs {
            let (p, v, a, _) = trajectory.profile(i).at(t);
            out.q[i] = p;
            out.qd[i] = v;
            out.qdd[i] = a;
            if t >= trajectory.duration_s() {
                out.qd[i] = 0.0;
                out.qdd[i] = 0.0;
            }
        }
        Ok(out)
    }

    /// Plan the coast of a mode-3 switch from a Cartesian mode into `out`: every joint brings
    /// its acceleration to zero at its jerk limit (the smallest change of what it is doing)
    /// and then keeps the velocity it has reached (within the velocity limit). Each joint on
    /// its own profile, so the coast is the commanded motion continued, not re-synchronized.
    pub(crate) fn plan_coast(&self, out: &mut Trajectory) -> Result<(), PlanError> {
        let mut input = self.input;
        for i in 0..self.dofs {
            let vmax = self.limits.velocity_max_rad_s[i] * (1.0 - 1e-6);
            let jmax = self.limits.jerk_max_rad_s3[i];
            let (v, a) = (self.state.qd[i], self.state.qdd[i]);
            input.max_velocity[i] = self.limits.velocity_max_rad_s[i];
            input.max_acceleration[i] = self.limits.acceleration_max_rad_s2[i];
            input.max_jerk[i] = jmax;
            input.current_position[i] = self.state.q[i];
            input.current_velocity[i] = v;
            input.current_acceleration[i] = a;
            input.target_velocity[i] = (v + a * a.abs() / (2.0 * jmax)).clamp(-vmax, vmax);
            input.target_acceleration[i] = 0.0;
        }
        input.control_interface = ControlInterface::Velocity;
        input.synchronization = Synchronization::None;
        input.minimum_duration_s = None;
        plan(&input, out)
    }

    /// Time a brake at `fraction` of the limits would take from the commanded state [s]
    /// (an upper bound per joint: decelerate from the current velocity, plus the jerk ramps).
    pub fn stop_time_s(&self, fraction: Real) -> Real {
        let mut t: Real = 0.0;
        for i in 0..self.dofs.min(MAX_JOINTS) {
            let a = fraction * self.limits.acceleration_max_rad_s2[i];
            let j = fraction * self.limits.jerk_max_rad_s3[i];
            t = t.max(self.state.qd[i].abs() / a + a / j + self.state.qdd[i].abs() / j);
        }
        t
    }
}
