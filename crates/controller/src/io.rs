//! What goes into and out of [`crate::Controller::step`]: the observation, the human model, the
//! command and the status codes.

use lissom_math::Real;
use nalgebra::Vector3;

use crate::config::MAX_JOINTS;
use crate::events::Event;
use crate::primitive::Mode;
use crate::supervisor::SupervisorState;
use crate::trajectory::JointTrajectory;

/// A 3-vector in the robot base frame (the name of each field says what it is).
pub type Vec3 = Vector3<Real>;

/// Largest number of body capsules of a human.
pub const MAX_BODY_CAPSULES: usize = 12;

/// One position measurement of the object, in the robot base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VisionMeasurement {
    /// Capture time (earlier than the observation time by the vision latency) [s].
    pub t_s: Real,
    /// Object position in the base frame [m].
    pub object_in_base_m: Vec3,
}

/// A capsule of the human body (segment swept by a sphere), in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyCapsule {
    /// First end [m].
    pub a_in_base_m: Vec3,
    /// Second end [m].
    pub b_in_base_m: Vec3,
    /// Radius [m].
    pub radius_m: Real,
}

/// What a body capsule is, for speed and separation monitoring: which standard approach speed
/// it gets (ISO 13855) and whether the gripper may come close to it in a hand-over.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[repr(i32)]
pub enum CapsuleKind {
    /// A hand or arm that takes no part in the exchange (the default: the faster standard
    /// speed, `SeparationConfig::limb_speed_m_s`).
    #[default]
    Limb = 0,
    /// Torso, head, legs: `SeparationConfig::body_speed_m_s`.
    Body = 1,
    /// The arm holding the object: tracked, so at its measured speed (at least
    /// `SeparationConfig::offering_speed_m_s`) for every link but the gripper, which may
    /// approach it slowly in the hand-over (see `SeparationConfig::handover_speed_m_s`).
    Offering = 2,
}

/// The human as perception reports it, in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Human {
    /// Capture time of this pose [s]; the cost maps refresh when it advances.
    pub t_s: Real,
    /// Head (eye) position [m].
    pub head_in_base_m: Vec3,
    /// Gaze direction (need not be unit).
    pub gaze_in_base: Vec3,
    /// Shoulder of the arm that takes part in the exchange [m].
    pub shoulder_in_base_m: Vec3,
    /// Body capsules (head, torso, upper arm, forearm, hand); the first `n_capsules` count.
    pub capsules: [BodyCapsule; MAX_BODY_CAPSULES],
    /// Number of capsules used.
    pub n_capsules: usize,
    /// What each capsule is (same index as `capsules`).
    pub kinds: [CapsuleKind; MAX_BODY_CAPSULES],
    /// Whether the person attends to the task; `None` computes it from the gaze.
    pub looking: Option<bool>,
}

impl Human {
    /// A person with no capsules yet.
    pub fn new(t_s: Real, head_in_base_m: Vec3, gaze_in_base: Vec3, shoulder_in_base_m: Vec3) -> Self {
        let zero = BodyCapsule { a_in_base_m: Vec3::zeros(), b_in_base_m: Vec3::zeros(), radius_m: 0.0 };
        Self {
            t_s,
            head_in_base_m,
            gaze_in_base,
            shoulder_in_base_m,
            capsules: [zero; MAX_BODY_CAPSULES],
            n_capsules: 0,
            kinds: [CapsuleKind::Limb; MAX_BODY_CAPSULES],
            looking: None,
        }
    }

    /// Adds a capsule of kind [`CapsuleKind::Limb`]; returns `false` when full.
    pub fn push_capsule(&mut self, capsule: BodyCapsule) -> bool {
        self.push_capsule_of(capsule, CapsuleKind::Limb)
    }

    /// Adds a capsule of `kind`; returns `false` when full.
    pub fn push_capsule_of(&mut self, capsule: BodyCapsule, kind: CapsuleKind) -> bool {
        if self.n_capsules == MAX_BODY_CAPSULES {
            return false;
        }
        self.capsules[self.n_capsules] = capsule;
        self.kinds[self.n_capsules] = kind;
        self.n_capsules += 1;
        true
    }

    /// The kinds of the capsules in use.
    pub fn capsule_kinds(&self) -> &[CapsuleKind] {
        &self.kinds[..self.n_capsules.min(MAX_BODY_CAPSULES)]
    }

    /// The capsules in use.
    pub fn body(&self) -> &[BodyCapsule] {
        &self.capsules[..self.n_capsules.min(MAX_BODY_CAPSULES)]
    }

    pub(crate) fn all_finite(&self) -> bool {
        let v = |x: &Vec3| x.iter().all(|c| c.is_finite());
        self.t_s.is_finite()
            && v(&self.head_in_base_m)
            && v(&self.gaze_in_base)
            && v(&self.shoulder_in_base_m)
            && self.n_capsules <= MAX_BODY_CAPSULES
            && self.body().iter().all(|c| v(&c.a_in_base_m) && v(&c.b_in_base_m) && c.radius_m.is_finite())
    }
}

/// A new main trajectory from the supervisor or planner, to be switched to at `t1_s` (mode 3).
#[derive(Debug, Clone, Copy)]
pub struct PlanUpdate<'a> {
    /// When the new trajectory starts; its time 0 is `t1_s` [s], rounded up to the cycle grid.
    /// The cycle's own time (or up to half a cycle before it) switches in this cycle; an
    /// earlier time is the fault [`Status::FaultPlanTimePast`]. Plan a later `t1_s` from
    /// [`crate::Controller::predict_switch_state`].
    pub t1_s: Real,
    /// The trajectory in joint space.
    pub trajectory: &'a JointTrajectory,
    /// Where the object is believed to be when the plan was made (base frame), for the
    /// segmentation into primitives; `None` runs the whole plan in the robot frame.
    pub object_in_base_m: Option<Vec3>,
}

/// Everything the controller sees in one cycle.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Time of this cycle [s], from the caller's clock.
    pub t_s: Real,
    /// Measured joint positions [rad].
    pub q_rad: &'a [Real],
    /// Measured joint velocities [rad/s].
    pub qd_rad_s: &'a [Real],
    /// Estimated external joint torques [N m], if the robot provides them.
    pub tau_ext_n_m: Option<&'a [Real]>,
    /// Object measurements that arrived since the last cycle (any order, any age).
    pub vision: &'a [VisionMeasurement],
    /// The human, if perceived this cycle (the last one is kept otherwise).
    pub human: Option<&'a Human>,
    /// A new main trajectory.
    pub new_plan: Option<PlanUpdate<'a>>,
}

impl<'a> Observation<'a> {
    /// An observation with only the joint state.
    pub fn joints(t_s: Real, q_rad: &'a [Real], qd_rad_s: &'a [Real]) -> Self {
        Self { t_s, q_rad, qd_rad_s, tau_ext_n_m: None, vision: &[], human: None, new_plan: None }
    }
}

/// The result of one cycle. `Status` values >= 0 are normal operation; values in 10..20 are
/// stops caused by the environment; negative values are faults (latched until `reset`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum Status {
    /// No plan yet; holding.
    Idle = 0,
    /// Executing primitives.
    Executing = 1,
    /// Every primitive finished.
    Done = 2,
    /// Suspended by an event (target lost, unreachable, cost over threshold).
    Suspended = 3,
    /// Holding and asking for a new plan (MaxLoop, or after a stop cleared).
    Replanning = 4,
    /// Stopping or stopped: the external torques crossed their threshold.
    StopExternalTorque = 10,
    /// Stopping or stopped: a collision was predicted by the clearance monitor.
    StopCollisionPredicted = 11,
    /// A value in the observation is NaN or infinite.
    FaultNonFinite = -1,
    /// The cycle came late (more than `late_cycle_fraction` of a cycle).
    FaultLateCycle = -2,
    /// At least one whole cycle was missed.
    FaultMissedCycle = -3,
    /// Time did not advance.
    FaultTimeNotIncreasing = -4,
    /// A new plan exceeds the joint limits.
    FaultPlanLimits = -5,
    /// A new plan starts away from the predicted state at its switch time (checked when it
    /// arrives), or from the commanded state when its switch time comes.
    FaultPlanStart = -6,
    /// The observation has the wrong number of joints.
    FaultObservationShape = -7,
    /// The measured joints do not follow the commands.
    FaultFollowingError = -8,
    /// A new plan has more pieces than the controller was built for.
    FaultPlanTooLong = -9,
    /// An internal computation failed (a trajectory could not be generated).
    FaultInternal = -10,
    /// A new plan's switch time `t1_s` is more than half a cycle before the cycle it arrived
    /// in: it was planned from a state the arm has already left.
    FaultPlanTimePast = -11,
    /// The last joint segment's time is used up and the arm has not arrived at its end
    /// (within `arrival_tolerance_rad`) in `settle_timeout_s`.
    FaultNotArrived = -12,
}

impl Status {
    /// `true` for faults (latched until [`crate::Controller::reset`]).
    pub fn is_fault(self) -> bool {
        (self as i32) < 0
    }

    /// `true` for the stops caused by the environment.
    pub fn is_stop(self) -> bool {
        matches!(self, Status::StopExternalTorque | Status::StopCollisionPredicted)
    }
}

/// What the controller commands for the next cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// Number of joints.
    pub dofs: usize,
    /// Joint positions for the next cycle [rad].
    pub q_rad: [Real; MAX_JOINTS],
    /// Joint velocities [rad/s].
    pub qd_rad_s: [Real; MAX_JOINTS],
    /// Joint accelerations [rad/s^2].
    pub qdd_rad_s2: [Real; MAX_JOINTS],
    /// The status of this cycle.
    pub status: Status,
    /// The supervisor's state after this cycle.
    pub state: SupervisorState,
    /// Mode of the active primitive (or [`Mode::TrajectorySwitch`] while a switch is pending).
    pub mode: Option<Mode>,
    /// Index of the active primitive.
    pub primitive: Option<usize>,
    /// The newest event in the log.
    pub last_event: Option<Event>,
    /// Speed factor of the time law, 0..=1.
    pub speed_factor: Real,
    /// Smallest distance between the arm (commanded) and the human this cycle [m] (infinite
    /// without a human).
    pub clearance_m: Real,
    /// Speed and separation monitoring: the smallest distance from the arm's motion until it
    /// could be stopped to the person's capsules, less the protective separation distance [m];
    /// the arm stops below 0 (infinite without a human).
    pub separation_slack_m: Real,
    /// The hand-over's plain clearance slack of the gripper from the offering arm and the body
    /// [m]; the arm stops below 0 (infinite outside the hand-over).
    pub handover_slack_m: Real,
    /// The combined cost at the tool.
    pub cost_at_tool: Real,
    /// The controller asks the supervisor for a new plan.
    pub replan_requested: bool,
    /// The predicted target position, when the tracker has one [m].
    pub target_in_base_m: Option<Vec3>,
}

impl Command {
    /// A zero command for `dofs` joints.
    pub fn new(dofs: usize) -> Self {
        Self {
            dofs,
            q_rad: [0.0; MAX_JOINTS],
            qd_rad_s: [0.0; MAX_JOINTS],
            qdd_rad_s2: [0.0; MAX_JOINTS],
            status: Status::Idle,
            state: SupervisorState::Idle,
            mode: None,
            primitive: None,
            last_event: None,
            speed_factor: 0.0,
            clearance_m: Real::INFINITY,
            separation_slack_m: Real::INFINITY,
            handover_slack_m: Real::INFINITY,
            cost_at_tool: 0.0,
            replan_requested: false,
            target_in_base_m: None,
        }
    }
}
