//! Mode 3: trajectory switch. A new main trajectory arrives with a start time `t1` in the
//! future; the controller predicts its own state at `t1`, checks that the plan starts there,
//! and at `t1` switches, so the motion is continuous in position, velocity and acceleration
//! (the paper's figure 7, right).
//!
//! The state at `t1` is known because from the plan's arrival until `t1` the controller runs a
//! deterministic *bridge* that continues what the arm is doing ([`Bridge`]):
//!
//! * on a joint segment (also suspended on one): the main trajectory, through the end of the
//!   segment if need be, with the time law's target frozen;
//! * in the Cartesian modes (target tracking, trajectory in a moving frame): a coast, each
//!   joint's acceleration brought to zero at its jerk limit, then its velocity held
//!   ([`crate::JointGuard`]'s `plan_coast`); perception no longer steers the arm, but stops
//!   and faults still act;
//! * holding or braking (idle, done, replanning, suspended off a joint segment, no primitive):
//!   the guard's gentle brake continued.
//!
//! The supervisor asks for the prediction with [`Controller::predict_switch_state`] between
//! two cycles and plans from it. At `t1` the plan starts exactly at the commanded state: its
//! first piece is kept as planned when the state matches to round-off, else re-planned from
//! the commanded state (within `plan_start_tolerance_rad`), and the time law restarts at speed
//! factor 1 (the plan is in real time, as planned). A `t1` more than half a cycle in the past
//! is the fault [`Status::FaultPlanTimePast`]; a plan that starts away from the prediction when
//! it arrives, or from the commanded state at `t1`, is [`Status::FaultPlanStart`].

use lissom_math::Real;
use lissom_otg::Trajectory;

use crate::controller::{Controller, PendingSwitch};
use crate::costmap::CostKind;
use crate::events::EventKind;
use crate::io::{PlanUpdate, Status};
use crate::primitive::{ControlPrimitive, CostMonitor, Mode, Segment, StopCondition, TaskFrame};
use crate::segmentation::segment_main_trajectory;
use crate::supervisor::SupervisorState;
use crate::trajectory::{JointState, MAX_PIECES};

/// The motion from a plan's arrival to its switch time (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Bridge {
    /// The main trajectory from `tau0_s + s`, `s` the time law's (target frozen).
    Main {
        /// Main-trajectory time of the law's `s = 0` [s].
        tau0_s: Real,
    },
    /// The coast stored in `Controller::coast`, sampled at `Controller::coast_elapsed_s`.
    Coast,
    /// The guard's brake at `suspend_limit_fraction`.
    Brake,
}

/// A state at rest or moving: round-off-level differences are "the same state".
const SAME_STATE: Real = 1e-9;

impl Controller {
    /// Validate and schedule a new plan. `Ok(true)` when accepted, `Ok(false)` when ignored
    /// (the arm is stopping or stopped), `Err(fault)` when the plan is bad.
    pub(crate) fn accept_plan(&mut self, update: &PlanUpdate<'_>, t_s: Real) -> Result<bool, Status> {
        if matches!(self.state, SupervisorState::Stopping | SupervisorState::Stopped) {
            self.log.push(t_s, EventKind::PlanRejected, self.stop_cause as i32);
            return Ok(false);
        }
        let plan = update.trajectory;
        let reject = |this: &mut Self, code: Status| {
            this.log.push(t_s, EventKind::PlanRejected, code as i32);
            Err(code)
        };
        if plan.dofs() != self.model.dofs() || plan.is_empty() {
            return reject(self, Status::FaultObservationShape);
        }
        if plan.n_pieces() > MAX_PIECES {
            return reject(self, Status::FaultPlanTooLong);
        }
        if plan.limit_violation(&self.config.joint_limits).is_some() {
            return reject(self, Status::FaultPlanLimits);
        }
        let cycle = self.config.cycle_s;
        if update.t1_s < t_s - 0.5 * cycle {
            // Planned from a state the arm has already left.
            return reject(self, Status::FaultPlanTimePast);
        }
        let t1_s = switch_time(update.t1_s, t_s, cycle);
        let bridge = self.current_bridge();
        if self.pending.is_none() && bridge == Bridge::Coast && t1_s > t_s {
            let mut coast = Trajectory::new();
            if self.guard.plan_coast(&mut coast).is_err() {
                return reject(self, Status::FaultInternal);
            }
            self.coast = coast;
            self.coast_elapsed_s = 0.0;
        }
        let predicted = match self.predict_on(bridge, t1_s - t_s, &self.coast, self.coast_elapsed_s) {
            Ok(p) => p,
            Err(code) => return reject(self, code),
        };
        let mut start = JointState::zero();
        plan.sample(0.0, &mut start);
        let (dq, dqd, _) = predicted.max_difference(&start, self.model.dofs());
        let tol = self.config.thresholds.plan_start_tolerance_rad;
        if dq > tol || dqd > 4.0 * tol {
            return reject(self, Status::FaultPlanStart);
        }
        if !self.pending_main.copy_from(plan) {
            return reject(self, Status::FaultPlanTooLong);
        }
        self.pending = Some(PendingSwitch { t1_s, object_in_base_m: update.object_in_base_m, bridge });
        self.log.push(t_s, EventKind::SwitchScheduled, ((t1_s - t_s) * 1e3).round() as i32);
        Ok(true)
    }

    /// The state the controller predicts for itself at `t1_s`, for a plan that arrives in the
    /// next cycle's observation: call it between two cycles, plan from the returned state, and
    /// pass the plan with the returned switch time (`t1_s` rounded up to a whole number of
    /// cycles; the next cycle's time when `t1_s` is not later). `None` before the first cycle,
    /// while stopping or stopped (a plan would be ignored), or when the prediction cannot be
    /// computed. Allocation-free.
    pub fn predict_switch_state(&self, t1_s: Real) -> Option<(Real, JointState)> {
        let last = self.last_t_s?;
        if matches!(self.state, SupervisorState::Stopping | SupervisorState::Stopped) || !t1_s.is_finite() {
            return None;
        }
        let t_next = last + self.config.cycle_s;
        let t1 = switch_time(t1_s.max(t_next), t_next, self.config.cycle_s);
        let bridge = self.current_bridge();
        let state = if self.pending.is_none() && bridge == Bridge::Coast && t1 > t_next {
            let mut coast = Trajectory::new();
            self.guard.plan_coast(&mut coast).ok()?;
            self.predict_on(bridge, t1 - t_next, &coast, 0.0).ok()?
        } else {
            self.predict_on(bridge, t1 - t_next, &self.coast, self.coast_elapsed_s).ok()?
        };
        Some((t1, state))
    }

    /// The bridge a plan arriving now would get: the pending one's, or the one for what the
    /// arm is doing.
    fn current_bridge(&self) -> Bridge {
        if let Some(pending) = self.pending {
            return pending.bridge;
        }
        let segment = self.active_primitive().map(|i| self.primitives[i].segment);
        match (self.state, segment) {
            (
                SupervisorState::Executing | SupervisorState::Suspended,
                Some(Segment::Joint { t_start_s, .. }),
            ) => Bridge::Main { tau0_s: t_start_s },
            (SupervisorState::Executing, Some(_)) => Bridge::Coast,
            _ => Bridge::Brake,
        }
    }

    /// The state `dt_s` from now along `bridge` (`dt_s = 0`: now).
    fn predict_on(
        &self,
        bridge: Bridge,
        dt_s: Real,
        coast: &Trajectory,
        coast_elapsed_s: Real,
    ) -> Result<JointState, Status> {
        let now = *self.guard.state();
        if dt_s <= 0.0 {
            return Ok(now);
        }
        let n = self.model.dofs();
        match bridge {
            Bridge::Main { tau0_s } => {
                let (s, rate, rate_dot) = self.law.state_after(dt_s);
                let mut predicted = JointState::zero();
                self.main.sample(tau0_s + s, &mut predicted);
                apply_time_law(&mut predicted, rate, rate_dot, n);
                Ok(predicted)
            }
            Bridge::Coast => {
                let mut predicted = now;
                sample_trajectory(coast, coast_elapsed_s + dt_s, n, &mut predicted);
                Ok(predicted)
            }
            Bridge::Brake => self
                .guard
                .predict_brake(self.config.suspend_limit_fraction, dt_s)
                .map_err(|_| Status::FaultInternal),
        }
    }

    /// One cycle of the pending switch's bridge (the command for the next cycle).
    pub(crate) fn run_bridge(&mut self, bridge: Bridge) -> Result<(), Status> {
        let cycle = self.config.cycle_s;
        let n = self.model.dofs();
        self.law.advance(cycle);
        match bridge {
            Bridge::Main { tau0_s } => {
                let (s, rate, rate_dot) = self.law.state();
                self.main.sample(tau0_s + s, &mut self.reference);
                apply_time_law(&mut self.reference, rate, rate_dot, n);
                let reference = self.reference;
                self.guard.track(&reference).map_err(|_| Status::FaultInternal)
            }
            Bridge::Coast => {
                self.coast_elapsed_s += cycle;
                let mut reference = *self.guard.state();
                sample_trajectory(&self.coast, self.coast_elapsed_s, n, &mut reference);
                self.guard.track(&reference).map_err(|_| Status::FaultInternal)
            }
            Bridge::Brake => {
                self.guard.brake(self.config.suspend_limit_fraction).map_err(|_| Status::FaultInternal)
            }
        }
    }

    /// Switch to the pending plan now (called at its start time).
    pub(crate) fn switch_to_pending(&mut self, t_s: Real) -> Result<(), Status> {
        let Some(pending) = self.pending.take() else {
            return Ok(());
        };
        // The plan is in real time from t1; the commanded state is the state at t1.
        let start = *self.guard.state();
        let n = self.model.dofs();
        let mut plan_start = JointState::zero();
        self.pending_main.sample(0.0, &mut plan_start);
        let (dq, dqd, dqdd) = start.max_difference(&plan_start, n);
        let tol = self.config.thresholds.plan_start_tolerance_rad;
        if dq > tol || dqd > 4.0 * tol {
            self.log.push(t_s, EventKind::PlanRejected, Status::FaultPlanStart as i32);
            return Err(Status::FaultPlanStart);
        }
        std::mem::swap(&mut self.main, &mut self.pending_main);
        // A plan that starts at rest may start slowed down (its velocity is zero at any speed
        // factor): near the person it starts at the separation's speed factor, since the time
        // law could not slow it down in time from 1.
        let plan_at_rest =
            (0..n).all(|i| plan_start.qd[i].abs() <= SAME_STATE && plan_start.qdd[i].abs() <= SAME_STATE);
        let k0 = if plan_at_rest {
            // The lookahead at the pace of factor 1: from rest the plan's acceleration comes
            // before the law could slow it.
            self.separation_speed_factor_at(Some((0.0, self.main.duration_s())), 1.0)
        } else {
            1.0
        };
        self.law.reset(k0);
        self.speed_target = k0;
        if dq > SAME_STATE || dqd > SAME_STATE || dqdd > SAME_STATE {
            // Close but not equal (planned from an older prediction, or the guard held a
            // limit): the first piece starts exactly at the commanded state instead.
            self.main
                .replan_first_from(&start, &self.config.joint_limits)
                .map_err(|_| Status::FaultInternal)?;
        }
        self.primitives.clear();
        let segmented = match pending.object_in_base_m {
            Some(object) => segment_main_trajectory(
                &self.main,
                &self.model,
                &self.maps,
                &object,
                &self.segmentation,
                &self.config.cartesian,
                &mut self.primitives,
            )
            .is_ok(),
            None => false,
        };
        if !segmented {
            self.primitives.clear();
            self.primitives.push(ControlPrimitive {
                segment: Segment::Joint { t_start_s: 0.0, t_end_s: self.main.duration_s() },
                cost: CostMonitor {
                    kind: CostKind::Combined,
                    threshold: Real::INFINITY,
                    require_looking: false,
                },
                frame: TaskFrame::Robot,
                mode: Mode::TrajectoryTracking,
                stop: StopCondition::SegmentEnd,
            });
        }
        self.active = 0;
        self.cart_reference = None;
        self.primitive_started_s = t_s;
        self.settling_since_s = None;
        self.log.push(t_s, EventKind::Switched, self.primitives.len() as i32);
        self.log.push(t_s, EventKind::PrimitiveStarted, 0);
        Ok(())
    }
}

/// Joint velocity and acceleration from the path derivatives `q' = qd, q'' = qdd` (as sampled
/// from the trajectory at `s`) and the time law: `qd = q' k`, `qdd = q'' k^2 + q' dk/dt`.
pub(crate) fn apply_time_law(state: &mut JointState, rate: Real, rate_dot: Real, dofs: usize) {
    for i in 0..dofs {
        let v = state.qd[i];
        state.qd[i] = v * rate;
        state.qdd[i] = state.qdd[i] * rate * rate + v * rate_dot;
    }
}

/// Switch time on the cycle grid: `t1_requested_s` rounded up to a whole number of cycles from
/// `t_s` (not earlier than `t_s`).
fn switch_time(t1_requested_s: Real, t_s: Real, cycle_s: Real) -> Real {
    let k = ((t1_requested_s - t_s) / cycle_s - 1e-9).ceil().max(0.0);
    t_s + k * cycle_s
}

/// Positions, velocities and accelerations of the first `dofs` profiles of `trajectory` at
/// `t_s` (past its end it continues with its final acceleration).
fn sample_trajectory(trajectory: &Trajectory, t_s: Real, dofs: usize, out: &mut JointState) {
    for i in 0..dofs.min(trajectory.dofs()) {
        let (p, v, a, _) = trajectory.profile(i).at(t_s);
        out.q[i] = p;
        out.qd[i] = v;
        out.qdd[i] = a;
    }
}
