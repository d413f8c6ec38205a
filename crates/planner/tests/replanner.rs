//! The controller's `Replanner` over RRT-Connect: around a box and around the person's body
//! capsules the trajectory keeps both margins at dense samples (checked with the collision
//! crate's distance functions against the person's own, ungrown capsules), starts at the
//! start state and ends at the goal, keeps the joint limits, and the controller takes it as
//! a new plan after a stop and drives the arm to the goal; bad requests are typed errors.

use lissom_collision::{
    distance_arm_obstacles, distance_capsule_capsule, Arm, Obstacle, Other, Pose, PosedArm, SweepConfig,
    WorldBox, WorldCapsule,
};
use lissom_controller::{
    BodyCapsule, CollisionClearance, Command, Controller, ControllerConfig, EventKind, Human, JointState,
    JointTrajectory, Observation, PlanUpdate, Real, Replanner, Status, SupervisorState, Vec3,
};
use lissom_kinematics::{lwr4, RobotModel};
use lissom_planner::{
    PlanError, PlannerReplanner, ReplanError, RrtConnect, RrtConnectConfig, TimingConfig, WaypointTiming,
};
use nalgebra::{Point3, Vector3};

const OBSTACLE_MARGIN_M: Real = 0.08;
const HUMAN_MARGIN_M: Real = 0.15;
const CYCLE_S: Real = 0.01;

/// Leaning forward (elbow 0.31 m, wrist 0.70 m out at about 0.57 m height), turned -1.2 rad and
/// +1.2 rad about the base: turning straight across sweeps the forearm over the x axis.
const START: [Real; 7] = [-1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0];
const GOAL: [Real; 7] = [1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0];

fn model() -> RobotModel {
    lwr4().expect("lwr4")
}

fn clearance() -> SweepConfig {
    SweepConfig { human_margin_m: HUMAN_MARGIN_M, ..SweepConfig::with_margin(OBSTACLE_MARGIN_M) }
}

/// A box on the x axis, in the way of the direct turn.
fn block() -> Obstacle {
    Obstacle::Box(
        WorldBox::axis_aligned(Point3::new(0.5, 0.0, 0.57), Vector3::new(0.08, 0.15, 0.1)).expect("box"),
    )
}

fn replanner(obstacles: Vec<Obstacle>, seed: u64) -> PlannerReplanner<RrtConnect> {
    let arm = Arm::new(model(), Pose::identity()).expect("arm");
    PlannerReplanner::new(RrtConnect::new(RrtConnectConfig::with_seed(seed)), arm, obstacles, clearance())
}

fn cap(a: Vec3, b: Vec3, radius_m: Real) -> BodyCapsule {
    BodyCapsule { a_in_base_m: a, b_in_base_m: b, radius_m }
}

/// A person standing at `(x_m, 0)` facing the robot, the right hand reaching to `hand_m`.
fn person(x_m: Real, hand_m: Vec3) -> Human {
    let head = Vec3::new(x_m, 0.0, 1.6);
    let shoulder = Vec3::new(x_m, -0.2, 1.4);
    let mut h = Human::new(0.0, head, Vec3::new(-x_m.signum(), 0.0, -0.5), shoulder);
    h.looking = Some(true);
    let elbow = shoulder + (hand_m - shoulder) * 0.5 + Vec3::new(0.0, 0.0, -0.05);
    for c in [
        cap(head, head, 0.11),
        cap(Vec3::new(x_m, 0.0, 0.9), Vec3::new(x_m, 0.0, 1.4), 0.17),
        cap(shoulder, elbow, 0.05),
        cap(elbow, hand_m, 0.04),
        cap(hand_m, hand_m, 0.045),
    ] {
        assert!(h.push_capsule(c));
    }
    h
}

/// Smallest distance of the arm at `q` from the obstacles and from the person's capsules as
/// perceived (not grown), with the collision crate's distance functions.
fn distances(arm: &Arm, obstacles: &[Obstacle], human: Option<&Human>, q: &[Real]) -> (Real, Real) {
    let mut posed = PosedArm::new();
    arm.pose(q, &mut posed).expect("pose");
    let to_obstacles = distance_arm_obstacles(&posed, obstacles).map_or(Real::INFINITY, |p| p.distance_m);
    let mut to_person = Real::INFINITY;
    for c in human.map_or(&[][..], |h| h.body()) {
        let body = WorldCapsule::new(Point3::from(c.a_in_base_m), Point3::from(c.b_in_base_m), c.radius_m)
            .expect("capsule");
        for link in posed.capsules() {
            to_person = to_person.min(distance_capsule_capsule(link, &body).distance_m);
        }
    }
    (to_obstacles, to_person)
}

/// The direct joint-space motion comes closer than the margins somewhere.
fn direct_motion_is_blocked(arm: &Arm, obstacles: &[Obstacle], human: Option<&Human>) -> bool {
    (0..=200).any(|k| {
        let s = k as Real / 200.0;
        let q: Vec<Real> = START.iter().zip(&GOAL).map(|(a, b)| a + s * (b - a)).collect();
        let (d_o, d_h) = distances(arm, obstacles, human, &q);
        d_o < OBSTACLE_MARGIN_M || d_h < HUMAN_MARGIN_M
    })
}

/// Dense samples keep both margins and the joint limits; starts at `start`, ends at `goal`.
fn assert_trajectory_keeps_everything(
    trajectory: &JointTrajectory,
    arm: &Arm,
    obstacles: &[Obstacle],
    human: Option<&Human>,
    start: &[Real; 7],
) {
    let model = arm.model();
    let mut s = JointState::zero();
    trajectory.sample(0.0, &mut s);
    assert_eq!(s.q[..7], start[..], "starts at the start");
    assert!(s.qd[..7].iter().chain(&s.qdd[..7]).all(|&x| x.abs() < 1e-12), "starts at rest: {s:?}");
    trajectory.sample(trajectory.duration_s(), &mut s);
    let end_error = s.q[..7].iter().zip(&GOAL).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
    assert!(end_error < 1e-9, "ends {end_error} rad from the goal");
    let n = (trajectory.duration_s() / 0.002).ceil() as usize;
    let (mut closest_o, mut closest_h) = (Real::INFINITY, Real::INFINITY);
    for k in 0..=n {
        let t = trajectory.duration_s() * k as Real / n as Real;
        trajectory.sample(t, &mut s);
        let (d_o, d_h) = distances(arm, obstacles, human, &s.q[..7]);
        (closest_o, closest_h) = (closest_o.min(d_o), closest_h.min(d_h));
        assert!(d_o >= OBSTACLE_MARGIN_M - 1e-9, "t = {t}: {d_o} m from an obstacle");
        assert!(d_h >= HUMAN_MARGIN_M - 1e-9, "t = {t}: {d_h} m from the person");
        for (i, j) in model.joints().iter().enumerate() {
            let l = &j.limits;
            assert!(s.q[i] >= l.position_min_rad && s.q[i] <= l.position_max_rad, "t = {t} joint {i}");
            assert!(s.qd[i].abs() <= l.velocity_max_rad_s * (1.0 + 1e-9), "t = {t} joint {i} speed");
            assert!(s.qdd[i].abs() <= l.acceleration_max_rad_s2 * (1.0 + 1e-9), "t = {t} joint {i} accel");
        }
    }
    println!(
        "{} pieces, {:.3} s; closest {closest_o:.4} m to obstacles, {closest_h:.4} m to the person",
        trajectory.n_pieces(),
        trajectory.duration_s()
    );
}

#[test]
fn replans_around_a_box_keeping_both_margins() {
    let obstacles = vec![block()];
    let human = person(-0.9, Vec3::new(-0.6, -0.2, 1.0));
    let mut replanner = replanner(obstacles.clone(), 2);
    assert!(direct_motion_is_blocked(replanner.arm(), &obstacles, Some(&human)));
    let trajectory =
        replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    assert!(trajectory.n_pieces() >= 2, "a detour needs a waypoint");
    assert_trajectory_keeps_everything(&trajectory, replanner.arm(), &obstacles, Some(&human), &START);
    assert!(trajectory.limit_violation(&replanner.limits).is_none());
}

#[test]
fn replans_around_the_persons_arm_with_the_human_margin() {
    // No obstacle: the person's forearm and hand reach over the x axis at the forearm's height,
    // only the person blocks the turn.
    let human = person(0.95, Vec3::new(0.5, 0.0, 0.62));
    let mut replanner = replanner(vec![], 3);
    assert!(direct_motion_is_blocked(replanner.arm(), &[], Some(&human)));
    let trajectory =
        replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    assert_trajectory_keeps_everything(&trajectory, replanner.arm(), &[], Some(&human), &START);
    // Without the person the straight turn is taken: the person is what the plan avoided.
    let free = replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, None).expect("free plan");
    assert_eq!(free.n_pieces(), 1, "nothing in the way: one straight piece");
}

#[test]
fn stop_at_each_timing_keeps_the_margins_and_is_never_faster() {
    let obstacles = vec![block()];
    let mut replanner = replanner(obstacles.clone(), 2);
    replanner.timing = TimingConfig { timing: WaypointTiming::StopAtEach, ..replanner.timing };
    let trajectory = replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, None).expect("plan");
    assert_trajectory_keeps_everything(&trajectory, replanner.arm(), &obstacles, None, &START);
    // Passing through the waypoints is never slower.
    let mut pass = replanner.clone();
    pass.timing.timing = WaypointTiming::PassThrough;
    let faster = pass.replan(&model(), &JointState::at_rest(&START), &GOAL, None).expect("plan");
    assert!(faster.duration_s() <= trajectory.duration_s() + 1e-9);
}

#[test]
fn bad_requests_are_typed_errors() {
    let mut replanner = replanner(vec![block()], 4);
    let m = model();
    let rest = JointState::at_rest(&START);
    // The forearm turned onto the x axis lies in the box.
    let into_box = [0.0, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0];
    let err = replanner.replan(&m, &rest, &into_box, None).expect_err("goal in the box");
    assert!(
        matches!(err, ReplanError::Plan(PlanError::GoalInCollision(v)) if v.other == Other::Obstacle(0)),
        "{err}"
    );
    // A goal clear of the box but within the human margin of the person's hand: the person's
    // capsules come after the one static obstacle.
    let mut posed = PosedArm::new();
    replanner.arm().pose(&GOAL, &mut posed).expect("pose");
    let tip = posed.capsules().last().expect("capsule").b_in_world();
    let human = person(1.5, Vec3::new(tip.x, tip.y, tip.z + 0.2));
    let err = replanner.replan(&m, &rest, &GOAL, Some(&human)).expect_err("goal at the hand");
    assert!(
        matches!(err, ReplanError::Plan(PlanError::GoalInCollision(v)) if matches!(v.other, Other::Obstacle(i) if i >= 1)),
        "{err}"
    );
    let mut moving = rest;
    moving.qd[3] = 0.2;
    let err = replanner.replan(&m, &moving, &GOAL, None).expect_err("moving");
    assert!(matches!(err, ReplanError::StartNotAtRest { field: "qd", joint: 3, .. }), "{err}");
    let mut nan = rest;
    nan.qdd[5] = Real::NAN;
    let err = replanner.replan(&m, &nan, &GOAL, None).expect_err("nan");
    assert!(matches!(err, ReplanError::StartNotAtRest { field: "qdd", joint: 5, .. }), "{err}");
    let err = replanner.replan(&m, &rest, &GOAL[..6], None).expect_err("short goal");
    assert!(matches!(err, ReplanError::Plan(PlanError::WrongLength { field: "goal", .. })), "{err}");
    let mut bad = person(1.5, Vec3::new(0.5, 0.0, 1.0));
    bad.capsules[2].radius_m = -0.1;
    let err = replanner.replan(&m, &rest, &GOAL, Some(&bad)).expect_err("bad capsule");
    assert!(matches!(err, ReplanError::Person { index: 2, .. }), "{err}");
    let planar = RobotModel::new(
        "one",
        vec![m.links()[0].clone(), m.links()[1].clone()],
        vec![m.joints()[0].clone()],
        Pose::identity(),
    )
    .expect("one joint");
    let err = replanner.replan(&planar, &rest, &GOAL, None).expect_err("wrong model");
    assert!(matches!(err, ReplanError::WrongModel { expected: 7, actual: 1 }), "{err}");
}

/// A perfect robot under the controller: measured = commanded.
struct Robot {
    controller: Controller,
    command: Command,
    q: [Real; 7],
    qd: [Real; 7],
    k: u64,
}

impl Robot {
    fn t_s(&self) -> Real {
        self.k as Real * CYCLE_S
    }

    fn step(&mut self, human: &Human, tau: &[Real; 7], plan: Option<PlanUpdate<'_>>) -> Status {
        let (q, qd) = (self.q, self.qd);
        // The person is seen every cycle (speed and separation monitoring ages an observation
        // from its capture time: a person seen once would soon stop the arm).
        let human = &Human { t_s: self.t_s(), ..*human };
        let obs = Observation {
            t_s: self.t_s(),
            q_rad: &q,
            qd_rad_s: &qd,
            tau_ext_n_m: Some(tau),
            vision: &[],
            human: Some(human),
            new_plan: plan,
        };
        let status = self.controller.step(&obs, &mut self.command);
        self.q.copy_from_slice(&self.command.q_rad[..7]);
        self.qd.copy_from_slice(&self.command.qd_rad_s[..7]);
        self.k += 1;
        status
    }

    fn commanded_state(&self) -> JointState {
        let mut s = JointState::zero();
        s.q[..7].copy_from_slice(&self.command.q_rad[..7]);
        s.qd[..7].copy_from_slice(&self.command.qd_rad_s[..7]);
        s.qdd[..7].copy_from_slice(&self.command.qdd_rad_s2[..7]);
        s
    }
}

#[test]
fn the_controller_takes_the_replan_after_a_stop_and_reaches_the_goal() {
    let m = model();
    let obstacles = vec![block()];
    let human = person(-0.9, Vec3::new(-0.6, -0.2, 1.0));
    let mut replanner = replanner(obstacles.clone(), 5);
    let config = ControllerConfig::new(&m, CYCLE_S);
    let monitor = CollisionClearance::new(&m, &obstacles).expect("monitor");
    let controller = Controller::new(m.clone(), config, Box::new(monitor), &START).expect("controller");
    let mut robot = Robot { controller, command: Command::new(7), q: START, qd: [0.0; 7], k: 0 };
    let first = replanner.replan(&m, &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    let no_tau = [0.0; 7];
    let update = PlanUpdate { t1_s: 0.0, trajectory: &first, object_in_base_m: None };
    assert_eq!(robot.step(&human, &no_tau, Some(update)), Status::Executing);
    // A bump on joint 2 half-way: the controller stops, and once the cause has cleared asks
    // for a new plan, holding at rest where it stopped.
    let bump_at_s = 0.5 * first.duration_s();
    let mut tau = no_tau;
    let mut pending: Option<JointTrajectory> = None;
    let mut replanned = false;
    let mut states = Vec::new();
    let mut closest = (Real::INFINITY, Real::INFINITY);
    let arm = replanner.arm().clone();
    for _ in 0..3000 {
        let t = robot.t_s();
        tau[1] = if (bump_at_s..bump_at_s + 0.05).contains(&t) { 60.0 } else { 0.0 };
        let second = pending.take();
        let plan =
            second.as_ref().map(|trajectory| PlanUpdate { t1_s: t, trajectory, object_in_base_m: None });
        let status = robot.step(&human, &tau, plan);
        assert!((status as i32) >= 0, "fault {status:?} at {t} s");
        states.push(robot.command.state);
        let (d_o, d_h) = distances(&arm, &obstacles, Some(&human), &robot.q);
        closest = (closest.0.min(d_o), closest.1.min(d_h));
        if robot.command.replan_requested && !replanned {
            assert_eq!(robot.command.state, SupervisorState::Replanning);
            let from = robot.commanded_state();
            pending = Some(replanner.replan(&m, &from, &GOAL, Some(&human)).expect("replan"));
            replanned = true;
        }
        if robot.command.state == SupervisorState::Done {
            break;
        }
    }
    assert!(states.contains(&SupervisorState::Stopped), "the bump must stop the arm");
    assert!(states.contains(&SupervisorState::Replanning), "a new plan must be asked for");
    assert_eq!(
        states.last(),
        Some(&SupervisorState::Done),
        "{:?}",
        robot.controller.events().iter().collect::<Vec<_>>()
    );
    let end_error = robot.q.iter().zip(&GOAL).map(|(a, b)| (a - b).abs()).fold(0.0, Real::max);
    assert!(end_error < 1e-6, "ended {end_error} rad from the goal");
    println!("closest while executing: {:.4} m to obstacles, {:.4} m to the person", closest.0, closest.1);
    // The controller re-times the first piece and changes the time law, so the executed
    // motion is not exactly the planned one, but it never came near stopping for the box.
    let stop_m = config.thresholds.stop_clearance_m;
    assert!(closest.0 > stop_m && closest.1 > stop_m, "closer than the stop clearance: {closest:?}");
    assert!(!robot.controller.events().iter().any(|e| e.kind == EventKind::PlanRejected));
}

#[test]
fn the_person_keeps_the_human_margin_not_the_obstacle_margin() {
    // The hand higher up: the direct turn passes 0.11 m from it, beyond the obstacle margin
    // but within the human margin. The person's capsules are grown by the margin difference,
    // so the plan must still go around.
    let human = person(0.95, Vec3::new(0.5, 0.0, 0.80));
    let mut replanner = replanner(vec![], 6);
    let direct_closest = (0..=400)
        .map(|k| {
            let s = k as Real / 400.0;
            let q: Vec<Real> = START.iter().zip(&GOAL).map(|(a, b)| a + s * (b - a)).collect();
            distances(replanner.arm(), &[], Some(&human), &q).1
        })
        .fold(Real::INFINITY, Real::min);
    assert!(
        direct_closest > OBSTACLE_MARGIN_M + 0.01 && direct_closest < HUMAN_MARGIN_M - 0.01,
        "direct motion {direct_closest} m from the person"
    );
    let trajectory =
        replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    assert!(trajectory.n_pieces() >= 2, "the direct turn is too close to the person");
    assert_trajectory_keeps_everything(&trajectory, replanner.arm(), &[], Some(&human), &START);
    // With the human margin equal to the obstacle margin the direct turn is fine.
    let arm = replanner.arm().clone();
    let same = SweepConfig::with_margin(OBSTACLE_MARGIN_M);
    let mut relaxed =
        PlannerReplanner::new(RrtConnect::new(RrtConnectConfig::with_seed(6)), arm, vec![], same);
    let direct = relaxed.replan(&model(), &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    assert_eq!(direct.n_pieces(), 1);
}

#[test]
fn the_person_in_the_base_frame_is_moved_to_the_arms_world_placement() {
    // The arm's base 0.3 m up in the world; the person is reported in the base frame, hand
    // in the way of the turn (as in the test above). Left in base coordinates it would sit
    // 0.3 m below the arm's world-frame sweep, and the direct turn would look clear.
    let world_from_base = Pose::translation(0.0, 0.0, 0.3);
    let arm = Arm::new(model(), world_from_base).expect("arm");
    let human = person(0.95, Vec3::new(0.5, 0.0, 0.62));
    let mut replanner = PlannerReplanner::new(
        RrtConnect::new(RrtConnectConfig::with_seed(7)),
        arm.clone(),
        vec![],
        clearance(),
    );
    let trajectory =
        replanner.replan(&model(), &JointState::at_rest(&START), &GOAL, Some(&human)).expect("plan");
    let body: Vec<WorldCapsule> = human
        .body()
        .iter()
        .map(|c| {
            let a = world_from_base * Point3::from(c.a_in_base_m);
            let b = world_from_base * Point3::from(c.b_in_base_m);
            WorldCapsule::new(a, b, c.radius_m).expect("capsule")
        })
        .collect();
    let (mut s, mut posed) = (JointState::zero(), PosedArm::new());
    for k in 0..=2000 {
        trajectory.sample(trajectory.duration_s() * k as Real / 2000.0, &mut s);
        arm.pose(&s.q[..7], &mut posed).expect("pose");
        for link in posed.capsules() {
            for part in &body {
                let d = distance_capsule_capsule(link, part).distance_m;
                assert!(d >= HUMAN_MARGIN_M - 1e-9, "sample {k}: {d} m from the person");
            }
        }
    }
}
