//! Mode 3: trajectory switch. A new main trajectory arrives with a start time `t1` in the
//! future; the controller predicts its own state at `t1`, checks that the plan starts there,
//! and at `t1` re-plans the plan's first piece from the actual state and switches, so the
//! motion is continuous in position, velocity and acceleration (the paper's figure 7, right).
//!
//! The state at `t1` is predictable when the motion until then is deterministic: following a
//! joint-space segment (the time law is frozen while a switch is pending) or holding at rest.
//! In the Cartesian modes the motion depends on perception, so there the switch happens at
//! the current cycle, from the current commanded state.

use lissom_math::Real;

use crate::controller::{Controller, PendingSwitch};
use crate::costmap::CostKind;
use crate::events::EventKind;
use crate::io::{PlanUpdate, Status};
use crate::primitive::{ControlPrimitive, CostMonitor, Mode, Segment, StopCondition, TaskFrame};
use crate::segmentation::segment_main_trajectory;
use crate::supervisor::SupervisorState;
use crate::trajectory::{JointState, MAX_PIECES};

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
        let (t1_s, predicted) = self.predict_switch_state(update.t1_s, t_s);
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
        if t1_s > t_s && !matches!(self.state, SupervisorState::Executing) {
            // Holding until t1: the old task must not move the arm away from the predicted
            // (held) state in the meantime.
            self.primitives.clear();
            self.active = 0;
        }
        self.pending = Some(PendingSwitch { t1_s, object_in_base_m: update.object_in_base_m });
        self.log.push(t_s, EventKind::SwitchScheduled, ((t1_s - t_s) * 1e3).round() as i32);
        Ok(true)
    }

    /// The switch time (a whole number of cycles from now) and the state predicted there.
    fn predict_switch_state(&self, t1_requested_s: Real, t_s: Real) -> (Real, JointState) {
        let cycle = self.config.cycle_s;
        let k = ((t1_requested_s - t_s) / cycle - 1e-9).ceil().max(0.0);
        let t1_s = t_s + k * cycle;
        let now = *self.guard.state();
        if k == 0.0 {
            return (t_s, now);
        }
        let holding = matches!(
            self.state,
            SupervisorState::Idle
                | SupervisorState::Done
                | SupervisorState::Replanning
                | SupervisorState::Suspended
        ) && self.guard.at_rest();
        if holding {
            return (t1_s, now);
        }
        if self.state == SupervisorState::Suspended {
            // Still braking: the stop's end state is not the plan's concern; switch now.
            return (t_s, now);
        }
        if self.state == SupervisorState::Executing {
            if let Some(Segment::Joint { t_start_s, t_end_s }) =
                self.active_primitive().map(|i| self.primitives[i].segment)
            {
                let (s, rate, rate_dot) = self.law.state_after(t1_s - t_s);
                if t_start_s + s <= t_end_s {
                    let mut predicted = JointState::zero();
                    self.main.sample(t_start_s + s, &mut predicted);
                    apply_time_law(&mut predicted, rate, rate_dot, self.model.dofs());
                    return (t1_s, predicted);
                }
            }
        }
        (t_s, now)
    }

    /// Switch to the pending plan now (called at its start time).
    pub(crate) fn switch_to_pending(&mut self, t_s: Real) -> Result<(), Status> {
        let Some(pending) = self.pending.take() else {
            return Ok(());
        };
        std::mem::swap(&mut self.main, &mut self.pending_main);
        // The plan is in the time of its path; bring the commanded state into that time with
        // the current speed factor so that the re-planned first piece starts exactly there.
        let (_, rate, rate_dot) = self.law.state();
        let mut start = *self.guard.state();
        let n = self.model.dofs();
        if rate > 1e-3 {
            for i in 0..n {
                let v = start.qd[i] / rate;
                start.qdd[i] = (start.qdd[i] - v * rate_dot) / (rate * rate);
                start.qd[i] = v;
            }
        } else {
            start.qd = [0.0; crate::config::MAX_JOINTS];
            start.qdd = [0.0; crate::config::MAX_JOINTS];
        }
        self.main.replan_first_from(&start, &self.config.joint_limits).map_err(|_| Status::FaultInternal)?;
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
        self.law.rebase();
        self.primitive_started_s = t_s;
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
