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

use lissom_math::Real;
use lissom_otg::{plan, ControlInterface, Input, PlanError, Synchronization, Trajectory};

use crate::config::{JointLimitSet, MAX_JOINTS};
use crate::trajectory::JointState;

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
        Self {
            dofs,
            cycle_s,
            limits: *limits,
            margin_rad,
            state: JointState::at_rest(q),
            input,
            trajectory: Trajectory::new(),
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
        let l = &self.limits;
        for i in 0..self.dofs {
            let lo = l.position_min_rad[i] + self.margin_rad;
            let hi = l.position_max_rad[i] - self.margin_rad;
            let vmax = l.velocity_max_rad_s[i] * (1.0 - 1e-6);
            let amax = l.acceleration_max_rad_s2[i] * (1.0 - 1e-6);
            let jmax = l.jerk_max_rad_s3[i];
            let mut q = reference.q[i];
            let mut v = reference.qd[i].clamp(-vmax, vmax);
            let mut a = reference.qdd[i].clamp(-amax, amax);
            if q <= lo || q >= hi {
                // At the position margin the reference is held at rest on the margin.
                q = q.clamp(lo, hi);
                v = 0.0;
                a = 0.0;
            }
            // The OTG rejects a target acceleration whose approach would have crossed the
            // velocity limit (`v + a^2 / 2j <= vmax` for a < 0, `v - a^2 / 2j >= -vmax` for
            // a > 0); trim it to the largest one that fits.
            if a < 0.0 {
                a = a.max(-(0.999 * 2.0 * jmax * (vmax - v)).max(0.0).sqrt());
            } else if a > 0.0 {
                a = a.min((0.999 * 2.0 * jmax * (v + vmax)).max(0.0).sqrt());
            }
            self.input.target_position[i] = q;
            self.input.target_velocity[i] = v;
            self.input.target_acceleration[i] = a;
        }
        plan(&self.input, &mut self.trajectory)?;
        self.sample(self.cycle_s);
        Ok(())
    }

    /// One cycle toward the joint velocity `qd_ref` and acceleration `qdd_ref` (the Cartesian
    /// modes, whose references come from the velocity IK and need not be reachable in one
    /// cycle: a position target would make the OTG overshoot and come back). Near a position
    /// limit the velocity toward it is bounded by what can still brake before the margin, at
    /// half the acceleration limit.
    pub fn track_velocity(&mut self, qd_ref: &[Real], qdd_ref: &[Real]) -> Result<(), PlanError> {
        let from = self.state;
        self.mode = Plan::Tracking;
        self.set_limits(1.0);
        self.load_current();
        self.input.control_interface = ControlInterface::Velocity;
        self.input.synchronization = Synchronization::Time;
        self.input.minimum_duration_s = Some(self.cycle_s);
        let l = &self.limits;
        for i in 0..self.dofs {
            let vmax = l.velocity_max_rad_s[i] * (1.0 - 1e-6);
            let amax = l.acceleration_max_rad_s2[i] * (1.0 - 1e-6);
            let q = self.state.q[i];
            let room_hi = (l.position_max_rad[i] - self.margin_rad - q).max(0.0);
            let room_lo = (q - l.position_min_rad[i] - self.margin_rad).max(0.0);
            let v_hi = vmax.min((amax * room_hi).sqrt());
            let v_lo = vmax.min((amax * room_lo).sqrt());
            let v = qd_ref[i].clamp(-v_lo, v_hi);
            let a = if v == qd_ref[i] { qdd_ref[i].clamp(-amax, amax) } else { 0.0 };
            self.input.target_velocity[i] = v;
            self.input.target_acceleration[i] = a;
        }
        if plan(&self.input, &mut self.trajectory).is_err() {
            self.input.synchronization = Synchronization::None;
            plan(&self.input, &mut self.trajectory)?;
        }
        self.sample(self.cycle_s);
        self.keep_stoppable_within_limits(&from)
    }

    /// The viability check that keeps the position limits whatever the velocity references
    /// ask: where the state just commanded could not brake (at the full limits) before a
    /// position limit, that joint takes one cycle of the full brake from `from`, the previous
    /// command, instead. Every command that passes could stop inside, so by induction every
    /// command can: the brake from a state on a time-optimal stop is the rest of that stop.
    fn keep_stoppable_within_limits(&mut self, from: &JointState) -> Result<(), PlanError> {
        let mut candidate = Trajectory::new();
        self.plan_brake(&self.state, 1.0, &mut candidate)?;
        let l = &self.limits;
        let outside = |trajectory: &Trajectory, i: usize| {
            let (p, _, _, _) = trajectory.profile(i).at(trajectory.duration_s());
            p < l.position_min_rad[i] || p > l.position_max_rad[i]
        };
        if !(0..self.dofs).any(|i| outside(&candidate, i)) {
            return Ok(());
        }
        let mut stop = Trajectory::new();
        self.plan_brake(from, 1.0, &mut stop)?;
        for i in 0..self.dofs {
            if outside(&candidate, i) {
                let (p, v, a, _) = stop.profile(i).at(self.cycle_s);
                self.state.q[i] = p;
                self.state.qd[i] = v;
                self.state.qdd[i] = a;
            }
        }
        Ok(())
    }

    /// Each joint's time-optimal stop from `state` at `fraction` of the acceleration and jerk
    /// limits, on its own time (no synchronization), into `out`.
    fn plan_brake(&self, state: &JointState, fraction: Real, out: &mut Trajectory) -> Result<(), PlanError> {
        let mut input = self.input;
        for i in 0..self.dofs {
            input.max_velocity[i] = self.limits.velocity_max_rad_s[i];
            input.max_acceleration[i] = fraction * self.limits.acceleration_max_rad_s2[i];
            input.max_jerk[i] = fraction * self.limits.jerk_max_rad_s3[i];
            input.current_position[i] = state.q[i];
            input.current_velocity[i] = state.qd[i];
            input.current_acceleration[i] = state.qdd[i];
            input.target_velocity[i] = 0.0;
            input.target_acceleration[i] = 0.0;
        }
        input.control_interface = ControlInterface::Velocity;
        input.synchronization = Synchronization::None;
        input.minimum_duration_s = None;
        plan(&input, out)
    }

    /// Start (or continue) the fastest stop within `fraction` of the acceleration and jerk
    /// limits, and advance it one cycle. Starting a stronger brake (a larger fraction) while a
    /// gentler one runs re-plans from the current state.
    pub fn brake(&mut self, fraction: Real) -> Result<(), PlanError> {
        let replan = match self.mode {
            Plan::Braking(f) => fraction > f + 1e-12,
            Plan::Tracking => true,
        };
        if replan {
            self.set_limits(fraction);
            self.load_current();
            self.input.control_interface = ControlInterface::Velocity;
            self.input.synchronization = Synchronization::None;
            self.input.minimum_duration_s = None;
            for i in 0..self.dofs {
                self.input.target_velocity[i] = 0.0;
                self.input.target_acceleration[i] = 0.0;
            }
            plan(&self.input, &mut self.trajectory)?;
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
            self.plan_brake(&self.state, fraction, &mut fresh)?;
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
