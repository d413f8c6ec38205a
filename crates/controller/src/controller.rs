//! The controller: one entry point, [`Controller::step`], run once per control cycle.
//!
//! One cycle, in order (each stage in its own file):
//!
//! 1. **checks** (`checks.rs`): shapes, NaN, cycle timing, following error: faults.
//! 2. **perception**: vision measurements into the object tracker; the human into the cost
//!    maps and the clearance monitor (at most at the refresh rate).
//! 3. **plan** (`switch.rs`): a new main trajectory is validated and scheduled for its
//!    switch time (mode 3).
//! 4. **monitors** (`monitors.rs`): external torque, predicted collision, suspend events,
//!    MaxLoop, progress; the most urgent becomes this cycle's trigger.
//! 5. **supervisor** (`supervisor.rs`): one transition of the table; events logged.
//! 6. **motion** (`modes.rs`): the active primitive's mode gives the reference for the next
//!    cycle, through the time law; velocity IK for the Cartesian modes; the joint guard
//!    keeps the limits (and stops).
//!
//! `step` does not allocate (every buffer is sized in [`Controller::new`]), does not panic and
//! reads no clock.

use lissom_kinematics::{Jacobian, RobotModel, VelocityIk, VelocityIkConfig};
use lissom_math::Real;
use lissom_otg::{Input, Trajectory};
use lissom_tracking::PositionTracker;

use crate::config::{ConfigError, ControllerConfig};
use crate::costmap::CostMaps;
use crate::events::{EventKind, EventLog, SuspendCause};
use crate::guard::JointGuard;
use crate::io::{BodyCapsule, Command, Human, Observation, Status, Vec3, MAX_BODY_CAPSULES};
use crate::monitor::ClearanceMonitor;
use crate::primitive::{ControlPrimitive, Mode, MAX_PRIMITIVES};
use crate::segmentation::SegmentationConfig;
use crate::supervisor::{next_state, SupervisorState, Trigger};
use crate::switch::Bridge;
use crate::timelaw::TimeLaw;
use crate::trajectory::{JointState, JointTrajectory};

/// A switch to a new main trajectory that waits for its start time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PendingSwitch {
    pub t1_s: Real,
    pub object_in_base_m: Option<Vec3>,
    /// The motion until `t1_s`.
    pub bridge: Bridge,
}

/// The reactive trajectory controller.
pub struct Controller {
    pub(crate) model: RobotModel,
    pub(crate) config: ControllerConfig,
    pub(crate) segmentation: SegmentationConfig,
    pub(crate) monitor: Box<dyn ClearanceMonitor>,
    pub(crate) tracker: PositionTracker,
    pub(crate) maps: CostMaps,
    pub(crate) ik: VelocityIk,
    pub(crate) jacobian: Jacobian,
    pub(crate) guard: JointGuard,
    pub(crate) law: TimeLaw,
    pub(crate) main: JointTrajectory,
    pub(crate) pending_main: JointTrajectory,
    pub(crate) pending: Option<PendingSwitch>,
    /// The coast of a pending switch from a Cartesian mode, and the time since it began.
    pub(crate) coast: Trajectory,
    pub(crate) coast_elapsed_s: Real,
    pub(crate) primitives: Vec<ControlPrimitive>,
    pub(crate) active: usize,
    pub(crate) primitive_started_s: Real,
    /// Since when the last joint segment's time is used up and the arm settles on its end.
    pub(crate) settling_since_s: Option<Real>,
    pub(crate) state: SupervisorState,
    pub(crate) status: Status,
    pub(crate) stop_cause: Status,
    /// The fault codes logged since the last reset, one bit per code (`-code`): a fault that
    /// persists (a following error while the arm is held) is logged once, not every cycle.
    pub(crate) faults_logged: u64,
    pub(crate) suspend_cause: Option<SuspendCause>,
    pub(crate) state_since_s: Real,
    pub(crate) stop_clear_since_s: Option<Real>,
    pub(crate) last_t_s: Option<Real>,
    pub(crate) log: EventLog,
    pub(crate) cart_input: Input,
    pub(crate) cart_trajectory: Trajectory,
    pub(crate) cart_reference: Option<lissom_frames::PointMotion>,
    pub(crate) reference: JointState,
    pub(crate) shoulder_in_base_m: Vec3,
    pub(crate) reach_from_shoulder_m: Real,
    pub(crate) speed_target: Real,
    pub(crate) replan_requested: bool,
    pub(crate) clearance_m: Real,
    pub(crate) cost_at_tool: Real,
    pub(crate) target_in_base_m: Option<Vec3>,
    /// The person as last observed (its `t_s` is the capture time the separation ages from).
    pub(crate) person: Option<Human>,
    /// The observation the person's speeds were last differenced from (capture time, capsules,
    /// count) and the speeds measured then, per capsule [m/s].
    pub(crate) person_before: Option<(Real, [BodyCapsule; MAX_BODY_CAPSULES], usize)>,
    pub(crate) person_speed_m_s: [Real; MAX_BODY_CAPSULES],
    /// Each capsule's velocity, of the end that moved more (the hand-over's closing speed).
    pub(crate) person_velocity_m_s: [Vec3; MAX_BODY_CAPSULES],
    /// Speed and separation monitoring: this cycle's slack beyond the protective separation
    /// distance [m], and the distance from the flange origin to the offering capsules [m].
    pub(crate) separation_slack_m: Real,
    /// The hand-over's plain clearance slack of the gripper [m] (infinite outside it).
    pub(crate) handover_slack_m: Real,
    pub(crate) offering_distance_m: Real,
    /// Whether a stopped arm may back off: the person it stopped for is not closing in.
    pub(crate) backoff_allowed: bool,
    /// The largest external torque of this cycle over its stop threshold (0 without torques).
    pub(crate) torque_ratio: Real,
    /// The reach bounding every capsule's that the separation check grew them with, and the
    /// stop time its slack allows: each link group's brake plus the time that reach takes to
    /// cover its slack beyond `slow_clearance_m`, the smaller [s] (for the slow-down).
    pub(crate) separation_reach: crate::config::PersonReach,
    pub(crate) separation_stop_time_s: Real,
    /// The same for the joints that move only the gripper's links: its group's alone [s].
    pub(crate) separation_stop_time_gripper_s: Real,
    /// Joints `0..this` move the links before the gripper.
    pub(crate) separation_links_joints: usize,
    /// The scale of the Cartesian modes' joint velocity last cycle (0..=1).
    pub(crate) velocity_scale: Real,
    /// The brake the separation check sweeps (planned every cycle, never run).
    pub(crate) brake_input: Input,
    pub(crate) brake_plan: Trajectory,
}

impl std::fmt::Debug for Controller {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Controller")
            .field("state", &self.state)
            .field("status", &self.status)
            .field("active", &self.active)
            .finish()
    }
}

impl Controller {
    /// A controller for `model`, starting at rest at `q0`, with a clearance monitor.
    pub fn new(
        model: RobotModel,
        config: ControllerConfig,
        monitor: Box<dyn ClearanceMonitor>,
        q0: &[Real],
    ) -> Result<Self, ConfigError> {
        config.validate(&model)?;
        let dofs = model.dofs();
        if q0.len() != dofs {
            return Err(ConfigError::DofMismatch { config: q0.len(), model: dofs });
        }
        let tracker = PositionTracker::new(config.tracker)?;
        let ik = VelocityIk::new(
            dofs,
            VelocityIkConfig {
                joint_centering_gain_per_s: config.joint_centering_gain_per_s,
                ..VelocityIkConfig::default()
            },
        );
        // The shoulder is the origin of joint 2 (the first joint whose origin moves nothing
        // but the arm); the reach from it is the model's reach bound minus that offset.
        let joints = model.joints();
        let (shoulder_in_base_m, reach_from_shoulder_m) = if joints.len() > 1 {
            let offset = joints[1].link_from_joint.translation.vector;
            let base_from_joint1 = joints[0].link_from_joint;
            (
                (base_from_joint1 * joints[1].link_from_joint).translation.vector,
                model.reach_m() - offset.norm(),
            )
        } else {
            (Vec3::zeros(), model.reach_m())
        };
        let mut cart_input = Input::new(3);
        cart_input.cycle_s = config.cycle_s;
        let mut brake_input = Input::new(dofs.max(1));
        brake_input.cycle_s = config.cycle_s;
        Ok(Self {
            jacobian: model.new_jacobian(),
            guard: JointGuard::new(&config.joint_limits, config.cycle_s, config.position_margin_rad, q0),
            law: TimeLaw::new(&config.time_law, 1.0),
            main: JointTrajectory::with_capacity(dofs),
            pending_main: JointTrajectory::with_capacity(dofs),
            pending: None,
            coast: Trajectory::new(),
            coast_elapsed_s: 0.0,
            primitives: Vec::with_capacity(MAX_PRIMITIVES),
            active: 0,
            primitive_started_s: 0.0,
            settling_since_s: None,
            state: SupervisorState::Idle,
            status: Status::Idle,
            stop_cause: Status::Idle,
            faults_logged: 0,
            suspend_cause: None,
            state_since_s: 0.0,
            stop_clear_since_s: None,
            last_t_s: None,
            log: EventLog::new(),
            cart_input,
            cart_trajectory: Trajectory::new(),
            cart_reference: None,
            reference: JointState::at_rest(q0),
            shoulder_in_base_m,
            reach_from_shoulder_m,
            speed_target: 1.0,
            replan_requested: false,
            clearance_m: Real::INFINITY,
            cost_at_tool: 0.0,
            target_in_base_m: None,
            person: None,
            person_before: None,
            person_speed_m_s: [0.0; MAX_BODY_CAPSULES],
            person_velocity_m_s: [Vec3::zeros(); MAX_BODY_CAPSULES],
            separation_slack_m: Real::INFINITY,
            handover_slack_m: Real::INFINITY,
            offering_distance_m: Real::INFINITY,
            separation_reach: crate::config::PersonReach::NONE,
            backoff_allowed: false,
            torque_ratio: 0.0,
            separation_stop_time_s: Real::INFINITY,
            separation_stop_time_gripper_s: Real::INFINITY,
            separation_links_joints: 0,
            velocity_scale: 1.0,
            brake_input,
            brake_plan: Trajectory::new(),
            maps: CostMaps::new(config.costs),
            segmentation: SegmentationConfig::new(),
            monitor,
            tracker,
            ik,
            model,
            config,
        })
    }

    /// The robot model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig {
        &self.config
    }

    /// The segmentation parameters used for new plans.
    pub fn segmentation_config_mut(&mut self) -> &mut SegmentationConfig {
        &mut self.segmentation
    }

    /// The clearance monitor (for example to configure it).
    pub fn monitor_mut(&mut self) -> &mut dyn ClearanceMonitor {
        self.monitor.as_mut()
    }

    /// The supervisor's state.
    pub fn state(&self) -> SupervisorState {
        self.state
    }

    /// The status of the last cycle.
    pub fn status(&self) -> Status {
        self.status
    }

    /// The primitives of the current task.
    pub fn primitives(&self) -> &[ControlPrimitive] {
        &self.primitives
    }

    /// Index of the active primitive.
    pub fn active_primitive(&self) -> Option<usize> {
        if self.active < self.primitives.len() {
            Some(self.active)
        } else {
            None
        }
    }

    /// The mode in force: [`Mode::TrajectorySwitch`] while a switch is pending, else the
    /// active primitive's.
    pub fn mode(&self) -> Option<Mode> {
        if self.pending.is_some() {
            return Some(Mode::TrajectorySwitch);
        }
        self.active_primitive().map(|i| self.primitives[i].mode)
    }

    /// The event log.
    pub fn events(&self) -> &EventLog {
        &self.log
    }

    /// The object tracker.
    pub fn tracker(&self) -> &PositionTracker {
        &self.tracker
    }

    /// The cost maps of the last human pose.
    pub fn cost_maps(&self) -> &CostMaps {
        &self.maps
    }

    /// The commanded joint state (the last command).
    pub fn commanded(&self) -> &JointState {
        self.guard.state()
    }

    /// The loaded main trajectory.
    pub fn main_trajectory(&self) -> &JointTrajectory {
        &self.main
    }

    /// Load a task by hand, outside the cycle: a main trajectory (may be empty when no
    /// primitive uses [`crate::Segment::Joint`]) and the primitives to run, starting now.
    /// Returns `false` (and loads nothing) when there are more than [`MAX_PRIMITIVES`]
    /// primitives, the trajectory has too many pieces, or a fault is latched.
    pub fn load(&mut self, main: &JointTrajectory, primitives: &[ControlPrimitive]) -> bool {
        if primitives.len() > MAX_PRIMITIVES || self.status.is_fault() {
            return false;
        }
        if !main.is_empty() && !self.main.copy_from(main) {
            return false;
        }
        self.primitives.clear();
        self.primitives.extend_from_slice(primitives);
        self.active = 0;
        self.pending = None;
        self.cart_reference = None;
        if self.guard.at_rest() && self.person.is_some() {
            // From rest near a person the task starts at the slowest factor and the slow-down
            // raises it as the separation allows: the time law could not slow a fast start in
            // time.
            self.speed_target = self.config.thresholds.min_speed_factor;
            self.law.reset(self.speed_target);
            self.velocity_scale = self.speed_target;
        } else {
            self.law.rebase();
        }
        let t = self.last_t_s.unwrap_or(0.0);
        self.primitive_started_s = t;
        self.settling_since_s = None;
        self.log.push(t, EventKind::PlanAccepted, primitives.len() as i32);
        if let Some(next) = next_state(self.state, Trigger::PlanAccepted) {
            self.enter(next, t);
        }
        true
    }

    /// Clear a latched fault or stop, outside the cycle: the next cycle restarts from the
    /// measured state, in `Idle`, with no task (at rest, or, while the commanded motion has not
    /// ended and the arm follows it, continuing that motion into the idle brake, so that the
    /// command keeps the acceleration and jerk limits through the reset).
    pub fn reset(&mut self) {
        let t = self.last_t_s.unwrap_or(0.0);
        self.log.push(t, EventKind::Reset, 0);
        self.primitives.clear();
        self.active = 0;
        self.pending = None;
        self.state = SupervisorState::Idle;
        self.status = Status::Idle;
        self.stop_cause = Status::Idle;
        self.faults_logged = 0;
        self.suspend_cause = None;
        self.replan_requested = false;
        self.last_t_s = None;
        self.tracker.reset();
    }

    /// Set the new state and do what entering it requires (log, time law).
    pub(crate) fn enter(&mut self, next: SupervisorState, t_s: Real) {
        let previous = self.state;
        if next == previous {
            return;
        }
        self.state = next;
        self.state_since_s = t_s;
        // Any change of state restarts the Cartesian reference from the tool's actual state.
        self.cart_reference = None;
        match next {
            SupervisorState::Suspended => {
                let cause = self.suspend_cause.map_or(0, |c| c as i32);
                self.log.push(t_s, EventKind::Suspended, cause);
                // Suspend keeps the path: the time law goes to zero (jerk-limited).
                let _ = self.law.set_target(0.0);
            }
            SupervisorState::Executing => {
                if previous == SupervisorState::Suspended {
                    self.log.push(t_s, EventKind::Resumed, 0);
                    // A pending switch keeps the time law as predicted; the switch restarts it.
                    if self.pending.is_none() {
                        let _ = self.law.set_target(self.speed_target);
                    }
                }
                self.replan_requested = false;
            }
            SupervisorState::Stopping => {
                self.log.push(t_s, EventKind::StopBegan, self.stop_cause as i32);
                self.pending = None;
                self.stop_clear_since_s = None;
            }
            SupervisorState::Stopped => {
                self.log.push(t_s, EventKind::Stopped, self.stop_cause as i32);
            }
            SupervisorState::Replanning => {
                self.replan_requested = true;
            }
            SupervisorState::Done => {
                self.log.push(t_s, EventKind::Done, 0);
            }
            SupervisorState::Idle => {}
        }
    }

    /// One control cycle: read `observation`, write the command for the next cycle into
    /// `command`, and return the status (also in `command.status`).
    pub fn step(&mut self, observation: &Observation<'_>, command: &mut Command) -> Status {
        let t = observation.t_s;
        let mut fault = self.check_observation(observation);
        let mut plan_accepted = false;
        if fault.is_none() {
            self.perceive(observation);
            if let Some(update) = observation.new_plan {
                match self.accept_plan(&update, t) {
                    Ok(accepted) => plan_accepted = accepted,
                    Err(code) => fault = Some(code),
                }
            }
        }
        let log_t = if t.is_finite() { t } else { self.last_t_s.unwrap_or(0.0) };
        let trigger = match fault {
            Some(code) => {
                self.latch_fault(code, log_t);
                Some(Trigger::FaultRaised)
            }
            None => self.monitor_events(observation, t, plan_accepted),
        };
        if let Some(trigger) = trigger {
            if let Some(next) = next_state(self.state, trigger) {
                self.enter(next, log_t);
            }
        }
        if let Err(code) = self.move_one_cycle(log_t) {
            self.latch_fault(code, log_t);
            if let Some(next) = next_state(self.state, Trigger::FaultRaised) {
                self.enter(next, log_t);
            }
            // Braking with the full limits from a valid state cannot fail; if it does, the
            // command repeats the last one at rest (the safest value left).
            if self.guard.brake(1.0).is_err() {
                let mut held = *self.guard.state();
                held.qd = [0.0; crate::config::MAX_JOINTS];
                held.qdd = [0.0; crate::config::MAX_JOINTS];
                self.guard.reset_to(&held);
            }
        }
        self.status = self.status_code();
        self.fill(command);
        self.status
    }

    /// Latch `code`: the first fault is the one reported until reset; each code is logged the
    /// first time it is raised since the last reset.
    fn latch_fault(&mut self, code: Status, t_s: Real) {
        let bit = 1u64 << ((code as i32).unsigned_abs() % 64);
        if self.faults_logged & bit == 0 {
            self.faults_logged |= bit;
            self.log.push(t_s, EventKind::Fault, code as i32);
        }
        if !self.stop_cause.is_fault() {
            self.stop_cause = code;
        }
    }

    fn status_code(&self) -> Status {
        match self.state {
            SupervisorState::Stopping | SupervisorState::Stopped => self.stop_cause,
            SupervisorState::Idle => Status::Idle,
            SupervisorState::Executing => Status::Executing,
            SupervisorState::Suspended => Status::Suspended,
            SupervisorState::Replanning => Status::Replanning,
            SupervisorState::Done => Status::Done,
        }
    }

    fn fill(&self, command: &mut Command) {
        let n = self.model.dofs();
        let s = self.guard.state();
        command.dofs = n;
        command.q_rad[..n].copy_from_slice(&s.q[..n]);
        command.qd_rad_s[..n].copy_from_slice(&s.qd[..n]);
        command.qdd_rad_s2[..n].copy_from_slice(&s.qdd[..n]);
        command.status = self.status;
        command.state = self.state;
        command.mode = self.mode();
        command.primitive = self.active_primitive();
        command.last_event = self.log.last();
        command.speed_factor = self.law.state().1;
        command.clearance_m = self.clearance_m;
        command.separation_slack_m = self.separation_slack_m;
        command.handover_slack_m = self.handover_slack_m;
        command.cost_at_tool = self.cost_at_tool;
        command.replan_requested = self.replan_requested;
        command.target_in_base_m = self.target_in_base_m;
    }
}
