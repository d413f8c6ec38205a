//! Shared scenario machinery: a perfect robot (measured = commanded), scripted observations,
//! and the trace of what the controller did.
#![allow(dead_code)]

use lissom_controller::*;
use lissom_kinematics::{lwr4, RobotModel};

pub const CYCLE_S: Real = 0.01;
pub const Q0: [Real; 7] = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0];
/// Where the new main trajectories of the switch scenarios go.
pub const QC: [Real; 7] = [-0.4, 0.8, -0.2, -1.0, -0.2, 1.1, -0.3];

pub fn model() -> RobotModel {
    lwr4().expect("lwr4 model")
}

pub fn config() -> ControllerConfig {
    ControllerConfig::new(&model(), CYCLE_S)
}

pub fn controller_with(config: ControllerConfig) -> Controller {
    let m = model();
    let monitor = Box::new(CapsuleClearance::new(&m));
    Controller::new(m, config, monitor, &Q0).expect("controller")
}

pub fn controller() -> Controller {
    controller_with(config())
}

pub fn flange_in_base(q: &[Real]) -> Vec3 {
    model().base_from_flange(q).expect("fk").translation.vector
}

pub fn flange_rotation(q: &[Real]) -> lissom_frames::Rotation {
    lissom_frames::Rotation::from_rotation_matrix(&model().base_from_flange(q).expect("fk").rotation)
}

/// One cycle of the trace.
#[derive(Debug, Clone, Copy)]
pub struct Row {
    pub t_s: Real,
    pub status: Status,
    pub state: SupervisorState,
    pub mode: Option<Mode>,
    pub primitive: Option<usize>,
    pub q: [Real; 7],
    pub qd: [Real; 7],
    pub qdd: [Real; 7],
    pub speed_factor: Real,
    pub clearance_m: Real,
    pub replan_requested: bool,
}

/// A scripted run: a perfect robot that reaches every command.
pub struct Run {
    pub controller: Controller,
    pub command: Command,
    pub trace: Vec<Row>,
    pub q: [Real; 7],
    pub qd: [Real; 7],
    pub k: u64,
    /// Free for a scenario to note its plan's duration [s].
    pub plan_duration_s: Real,
}

impl Run {
    pub fn new(controller: Controller) -> Self {
        Self {
            controller,
            command: Command::new(7),
            trace: Vec::new(),
            q: Q0,
            qd: [0.0; 7],
            k: 0,
            plan_duration_s: 0.0,
        }
    }

    pub fn t_s(&self) -> Real {
        self.k as Real * CYCLE_S
    }

    /// One cycle with the given extras; the robot then moves to the command.
    pub fn step_with(
        &mut self,
        vision: &[VisionMeasurement],
        human: Option<&Human>,
        tau: Option<&[Real]>,
        plan: Option<PlanUpdate<'_>>,
    ) -> Status {
        let t_s = self.t_s();
        let q = self.q;
        let qd = self.qd;
        let obs =
            Observation { t_s, q_rad: &q, qd_rad_s: &qd, tau_ext_n_m: tau, vision, human, new_plan: plan };
        let status = self.controller.step(&obs, &mut self.command);
        let c = &self.command;
        self.q.copy_from_slice(&c.q_rad[..7]);
        self.qd.copy_from_slice(&c.qd_rad_s[..7]);
        let mut qdd = [0.0; 7];
        qdd.copy_from_slice(&c.qdd_rad_s2[..7]);
        self.trace.push(Row {
            t_s,
            status,
            state: c.state,
            mode: c.mode,
            primitive: c.primitive,
            q: self.q,
            qd: self.qd,
            qdd,
            speed_factor: c.speed_factor,
            clearance_m: c.clearance_m,
            replan_requested: c.replan_requested,
        });
        self.k += 1;
        status
    }

    pub fn step(&mut self) -> Status {
        self.step_with(&[], None, None, None)
    }

    /// First row (from `from`) where `pred` holds.
    pub fn first(&self, from: usize, pred: impl Fn(&Row) -> bool) -> Option<usize> {
        self.trace.iter().skip(from).position(pred).map(|i| i + from)
    }
}

/// How far (relative) a command may pass a limit in the tests: round-off only (the guard keeps
/// its targets 1e-6 inside, the OTG holds the limits to 1e-12).
pub const LIMIT_TOLERANCE: Real = 1e-9;

/// The first way in which one joint's command (`qd`, `qdd` after `qdd_prev` one cycle earlier,
/// `None` for the first command) passes the velocity, acceleration or jerk limit (jerk as the
/// acceleration difference over the cycle), with [`LIMIT_TOLERANCE`].
pub fn joint_limit_excess(
    limits: &JointLimitSet,
    i: usize,
    qd: Real,
    qdd: Real,
    qdd_prev: Option<Real>,
    cycle_s: Real,
) -> Option<String> {
    let over = |value: Real, limit: Real| value.is_nan() || value.abs() > limit * (1.0 + LIMIT_TOLERANCE);
    if over(qd, limits.velocity_max_rad_s[i]) {
        return Some(format!("joint {i}: velocity {qd} over {}", limits.velocity_max_rad_s[i]));
    }
    if over(qdd, limits.acceleration_max_rad_s2[i]) {
        return Some(format!("joint {i}: acceleration {qdd} over {}", limits.acceleration_max_rad_s2[i]));
    }
    if let Some(prev) = qdd_prev {
        let jerk = (qdd - prev) / cycle_s;
        if over(jerk, limits.jerk_max_rad_s3[i]) {
            return Some(format!("joint {i}: jerk {jerk} over {}", limits.jerk_max_rad_s3[i]));
        }
    }
    None
}

/// Every command keeps the position, velocity, acceleration and jerk limits (jerk from the
/// acceleration difference between cycles), and p, v, a are consistent between cycles.
pub fn assert_limits(trace: &[Row], limits: &JointLimitSet) {
    let slack = LIMIT_TOLERANCE;
    for (k, row) in trace.iter().enumerate() {
        for i in 0..7 {
            assert!(
                row.q[i] >= limits.position_min_rad[i] - 1e-9
                    && row.q[i] <= limits.position_max_rad[i] + 1e-9,
                "cycle {k} joint {i}: position {}",
                row.q[i]
            );
            let prev = (k > 0).then(|| trace[k - 1].qdd[i]);
            let excess = joint_limit_excess(limits, i, row.qd[i], row.qdd[i], prev, CYCLE_S);
            assert!(
                excess.is_none(),
                "cycle {k} at {} s ({:?}, {:?}): {excess:?}",
                row.t_s,
                row.state,
                row.mode
            );
            if k > 0 {
                let prev = &trace[k - 1];
                // Velocity is the integral of acceleration: |dv| <= amax * T.
                assert!(
                    (row.qd[i] - prev.qd[i]).abs()
                        <= limits.acceleration_max_rad_s2[i] * CYCLE_S * (1.0 + slack),
                    "cycle {k} joint {i}: velocity jump"
                );
            }
        }
    }
}

/// A small seeded generator (no dependency) for measurement noise.
pub struct Lcg(pub u64);

impl Lcg {
    pub fn uniform(&mut self) -> Real {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 11) as Real / (1u64 << 53) as Real
    }
    pub fn normal(&mut self) -> Real {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A person standing at `x_m` on the x axis, facing the robot base, with the hand at `hand_m`.
pub fn person(t_s: Real, x_m: Real, hand_m: Vec3) -> Human {
    person_at(t_s, x_m, 0.0, hand_m)
}

/// The same person standing at `(x_m, y_m)`.
pub fn person_at(t_s: Real, x_m: Real, y_m: Real, hand_m: Vec3) -> Human {
    let head = Vec3::new(x_m, y_m, 1.6);
    let shoulder = Vec3::new(x_m, y_m - 0.2, 1.4);
    let mut h = Human::new(t_s, head, Vec3::new(-x_m.signum(), 0.0, -0.5), shoulder);
    let cap = |a: Vec3, b: Vec3, r: Real| BodyCapsule { a_in_base_m: a, b_in_base_m: b, radius_m: r };
    h.push_capsule(cap(head, head, 0.11));
    h.push_capsule(cap(Vec3::new(x_m, y_m, 0.9), Vec3::new(x_m, y_m, 1.4), 0.17));
    let elbow = shoulder + (hand_m - shoulder) * 0.5 + Vec3::new(0.0, 0.0, -0.05);
    h.push_capsule(cap(shoulder, elbow, 0.05));
    h.push_capsule(cap(elbow, hand_m, 0.04));
    h.push_capsule(cap(hand_m, hand_m, 0.045));
    h
}

/// A new main trajectory from `start` (any velocity and acceleration) to rest at `QC`, at half
/// the joint limits: what a supervisor plans from the predicted state.
// Several parallel per-joint arrays are indexed at once.
#[allow(clippy::needless_range_loop)]
pub fn plan_to_qc(start: &JointState) -> JointTrajectory {
    let limits = config().joint_limits;
    let mut input = lissom_otg::Input::new(7);
    for i in 0..7 {
        input.current_position[i] = start.q[i];
        input.current_velocity[i] = start.qd[i];
        input.current_acceleration[i] = start.qdd[i];
        input.target_position[i] = QC[i];
        input.max_velocity[i] = 0.5 * limits.velocity_max_rad_s[i];
        input.max_acceleration[i] = 0.5 * limits.acceleration_max_rad_s2[i];
        input.max_jerk[i] = 0.5 * limits.jerk_max_rad_s3[i];
    }
    let mut piece = lissom_otg::Trajectory::new();
    lissom_otg::plan(&input, &mut piece).expect("piece");
    JointTrajectory::from_pieces(&[piece]).expect("plan")
}
