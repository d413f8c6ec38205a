//! RRT-Connect and the trajectory through its waypoints: paths around obstacles are clear at
//! dense sampling, start and end where asked, keep the joint limits, and are reproducible
//! from the seed; bad or unreachable goals are typed errors; both timings are continuous and
//! within limits, and passing through waypoints is faster than stopping at each.

use std::f64::consts::FRAC_PI_2;

use lissom_collision::{
    clearance_arm_scene, Arm, Obstacle, Pose, PosedArm, Scene, SweepConfig, WorldBox, WorldCapsule,
};
use lissom_kinematics::{Capsule, Inertial, Joint, JointLimits, Link, RobotModel};
use lissom_planner::{
    time_parameterize, JointPath, PathPlanner, PlanError, PlanningProblem, RrtConnect, RrtConnectConfig,
    TimingConfig, WaypointTiming,
};
use nalgebra::{Point3, Translation3, Vector3};

const MARGIN_M: f64 = 0.05;

/// A planar arm of two unit links about z, capsule radius 0.05, limits +-3.1 rad.
fn planar_arm() -> Arm {
    let limits = JointLimits {
        position_min_rad: -3.1,
        position_max_rad: 3.1,
        velocity_max_rad_s: 1.0,
        acceleration_max_rad_s2: 2.0,
        jerk_max_rad_s3: 20.0,
        effort_max_n_m: 10.0,
    };
    let capsule =
        Capsule { a_in_link: Point3::origin(), b_in_link: Point3::new(1.0, 0.0, 0.0), radius_m: 0.05 };
    let link = |name: &str, capsules| Link { name: name.into(), inertial: Inertial::zero(), capsules };
    let joint = |name: &str, x: f64| Joint {
        name: name.into(),
        link_from_joint: Pose::from_parts(Translation3::new(x, 0.0, 0.0), nalgebra::Rotation3::identity()),
        axis_in_joint: Vector3::z_axis(),
        limits,
        damping_n_m_s_rad: 0.0,
    };
    let model = RobotModel::new(
        "planar",
        vec![link("base", vec![]), link("l1", vec![capsule]), link("l2", vec![capsule])],
        vec![joint("j1", 0.0), joint("j2", 1.0)],
        Pose::from_parts(Translation3::new(1.0, 0.0, 0.0), nalgebra::Rotation3::identity()),
    )
    .expect("model");
    Arm::new(model, Pose::identity()).expect("arm")
}

fn pole_at(x: f64, y: f64) -> Obstacle {
    Obstacle::Capsule(WorldCapsule::new(Point3::new(x, y, -1.0), Point3::new(x, y, 1.0), 0.1).expect("pole"))
}

fn min_distance(arm: &Arm, scene: &Scene, q: &[f64]) -> f64 {
    let mut posed = PosedArm::new();
    arm.pose(q, &mut posed).expect("pose");
    clearance_arm_scene(arm, &posed, scene, false).min_distance_m()
}

/// Every point of the path, at `per_segment` samples per segment, keeps the margin and the
/// joint limits.
fn assert_clear_and_within_limits(arm: &Arm, scene: &Scene, path: &JointPath, per_segment: usize) {
    for i in 1..path.len() {
        let (a, b) = (path.waypoint(i - 1), path.waypoint(i));
        for k in 0..=per_segment {
            let s = k as f64 / per_segment as f64;
            let q: Vec<f64> = a.iter().zip(b).map(|(x, y)| x + s * (y - x)).collect();
            let d = min_distance(arm, scene, &q);
            assert!(d >= MARGIN_M, "segment {i} at {s}: distance {d} below the margin");
            assert!(arm.model().within_position_limits(&q), "segment {i} at {s}: outside limits {q:?}");
        }
    }
}

fn plan(
    arm: &Arm,
    scene: &Scene,
    start: &[f64],
    goal: &[f64],
    config: RrtConnectConfig,
) -> Result<JointPath, PlanError> {
    let clearance = SweepConfig::with_margin(MARGIN_M);
    let problem = PlanningProblem { arm, scene, start, goal, clearance: &clearance };
    RrtConnect::new(config).plan_path(&problem)
}

#[test]
fn planar_arm_bends_around_a_pole_in_its_way() {
    let arm = planar_arm();
    let scene = Scene::new(vec![pole_at(1.5, 0.0)]);
    let (start, goal) = ([-FRAC_PI_2, 0.0], [FRAC_PI_2, 0.0]);
    let clearance = SweepConfig::with_margin(MARGIN_M);
    let problem =
        PlanningProblem { arm: &arm, scene: &scene, start: &start, goal: &goal, clearance: &clearance };
    assert!(!problem.segment_is_clear(&start, &goal).expect("check"), "the direct motion must be blocked");
    let path = plan(&arm, &scene, &start, &goal, RrtConnectConfig::with_seed(1)).expect("path");
    assert_eq!(path.waypoint(0), start);
    assert_eq!(path.waypoint(path.len() - 1), goal);
    assert!(path.len() >= 3, "a detour needs a waypoint: {path:?}");
    assert_clear_and_within_limits(&arm, &scene, &path, 400);
}

#[test]
fn lwr4_plans_around_a_box_and_a_person() {
    let arm = Arm::new(lissom_kinematics::lwr4().expect("lwr4"), Pose::identity()).expect("arm");
    // Both configurations lean forward (elbow 0.31 m and wrist 0.70 m out, at about 0.57 m
    // height), turned +-1.2 rad about the base: turning straight across takes the forearm
    // through a box on the x axis.
    let block =
        WorldBox::axis_aligned(Point3::new(0.5, 0.0, 0.57), Vector3::new(0.08, 0.15, 0.1)).expect("box");
    let mut scene = Scene::new(vec![Obstacle::Box(block)]);
    scene.human = Some(
        lissom_collision::HumanBody::from_joints(
            &lissom_collision::HumanJoints::standing(-0.9, 0.0),
            &lissom_collision::HumanRadii::default(),
        )
        .expect("human"),
    );
    let start = [-1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0];
    let goal = [1.2, -0.9, 0.0, 0.6, 0.0, -0.5, 0.0];
    let clearance = SweepConfig::with_margin(MARGIN_M);
    let problem =
        PlanningProblem { arm: &arm, scene: &scene, start: &start, goal: &goal, clearance: &clearance };
    assert!(!problem.segment_is_clear(&start, &goal).expect("check"), "the box must block the direct motion");
    let path = plan(&arm, &scene, &start, &goal, RrtConnectConfig::with_seed(2)).expect("path");
    assert_eq!((path.waypoint(0), path.waypoint(path.len() - 1)), (&start[..], &goal[..]));
    assert_clear_and_within_limits(&arm, &scene, &path, 200);
}

#[test]
fn the_seed_reproduces_the_plan_and_shortcutting_shortens_it() {
    let arm = planar_arm();
    let scene = Scene::new(vec![pole_at(1.5, 0.0)]);
    let (start, goal) = ([-FRAC_PI_2, 0.0], [FRAC_PI_2, 0.0]);
    let raw = RrtConnectConfig { shortcut_iterations: 0, ..RrtConnectConfig::with_seed(9) };
    let a = plan(&arm, &scene, &start, &goal, raw).expect("path");
    let b = plan(&arm, &scene, &start, &goal, raw).expect("path");
    assert_eq!(a, b, "same seed, same path");
    let other = plan(&arm, &scene, &start, &goal, RrtConnectConfig { seed: 10, ..raw }).expect("path");
    assert_ne!(a, other, "another seed explores differently");
    let short = plan(&arm, &scene, &start, &goal, RrtConnectConfig { shortcut_iterations: 200, ..raw })
        .expect("path");
    assert!(short.length_rad() < a.length_rad(), "shortcut {} vs raw {}", short.length_rad(), a.length_rad());
    assert!(short.len() <= a.len());
    assert_clear_and_within_limits(&arm, &scene, &short, 200);
}

#[test]
fn bad_and_unreachable_goals_are_typed_errors() {
    let arm = planar_arm();
    let scene = Scene::new(vec![pole_at(1.5, 0.0)]);
    let start = [-FRAC_PI_2, 0.0];
    let config = RrtConnectConfig::with_seed(3);
    // The arm straight along x runs through the pole.
    let err = plan(&arm, &scene, &start, &[0.0, 0.0], config).expect_err("goal collides");
    assert!(matches!(err, PlanError::GoalInCollision(v) if v.link == 2), "{err}");
    let err = plan(&arm, &scene, &[0.0, 0.0], &start, config).expect_err("start collides");
    assert!(matches!(err, PlanError::StartInCollision(_)), "{err}");
    let err = plan(&arm, &scene, &start, &[3.2, 0.0], config).expect_err("outside limits");
    assert!(matches!(err, PlanError::OutsideLimits { field: "goal", joint: 0, .. }), "{err}");
    let err = plan(&arm, &scene, &start, &[0.1], config).expect_err("wrong length");
    assert!(matches!(err, PlanError::WrongLength { field: "goal", expected: 2, actual: 1 }), "{err}");
    let err = plan(&arm, &scene, &start, &[f64::NAN, 0.0], config).expect_err("nan");
    assert!(matches!(err, PlanError::NotFinite { field: "goal", .. }), "{err}");
    let err = plan(&arm, &scene, &start, &[FRAC_PI_2, 0.0], RrtConnectConfig { step_rad: 0.0, ..config })
        .expect_err("bad step");
    assert!(matches!(err, PlanError::InvalidConfig { field: "step_rad", .. }), "{err}");
    // A budget too small for the detour.
    let err = plan(&arm, &scene, &start, &[FRAC_PI_2, 0.0], RrtConnectConfig { max_iterations: 1, ..config })
        .expect_err("budget");
    assert!(matches!(err, PlanError::NoPathFound { iterations: 1, .. }), "{err}");
}

#[test]
fn a_goal_in_a_closed_pocket_is_not_found_within_the_budget() {
    let arm = planar_arm();
    // Link 2 lies in a tunnel along x (walls 0.12 from its axis, 0.07 from its surface, the
    // margin is 0.05): the elbow can only move across the tunnel, so the arm can neither leave
    // it nor enter it.
    let wall = |y: f64| {
        Obstacle::Box(
            WorldBox::axis_aligned(Point3::new(1.6, y, 0.0), Vector3::new(0.35, 0.1, 0.5)).expect("wall"),
        )
    };
    let scene = Scene::new(vec![wall(0.22), wall(-0.22)]);
    let goal = [0.0, 0.0];
    assert!((min_distance(&arm, &scene, &goal) - 0.07).abs() < 1e-9, "the goal itself is free");
    let err = plan(
        &arm,
        &scene,
        &[-FRAC_PI_2, 0.0],
        &goal,
        RrtConnectConfig { max_iterations: 1500, ..RrtConnectConfig::with_seed(4) },
    )
    .expect_err("pocket");
    assert!(matches!(err, PlanError::NoPathFound { iterations: 1500, .. }), "{err}");
}

/// A straight-line "planner": shows that any planner plugs in behind the trait.
struct StraightLine;

impl PathPlanner for StraightLine {
    fn plan_path(&mut self, problem: &PlanningProblem<'_>) -> Result<JointPath, PlanError> {
        problem.check()?;
        if !problem.segment_is_clear(problem.start, problem.goal)? {
            return Err(PlanError::NoPathFound { iterations: 1, nodes: 2 });
        }
        Ok(JointPath::new(problem.start.len(), [problem.start, problem.goal].concat()).expect("rows"))
    }
}

#[test]
fn planners_are_interchangeable_behind_the_trait() {
    let arm = planar_arm();
    let scene = Scene::new(vec![pole_at(1.5, 0.0)]);
    let clearance = SweepConfig::with_margin(MARGIN_M);
    let (start, goal) = ([-FRAC_PI_2, 0.0], [FRAC_PI_2, 0.0]);
    let problem =
        PlanningProblem { arm: &arm, scene: &scene, start: &start, goal: &goal, clearance: &clearance };
    let mut planners: Vec<Box<dyn PathPlanner>> =
        vec![Box::new(StraightLine), Box::new(RrtConnect::new(RrtConnectConfig::with_seed(5)))];
    let results: Vec<bool> = planners.iter_mut().map(|p| p.plan_path(&problem).is_ok()).collect();
    assert_eq!(results, [false, true]);
}

fn state(trajectory: &lissom_planner::WaypointTrajectory, t: f64) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let (mut p, mut v, mut a) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    trajectory.at(t, &mut p, &mut v, &mut a);
    (p, v, a)
}

#[test]
fn trajectories_through_waypoints_are_continuous_within_limits_and_clear() {
    let arm = planar_arm();
    let scene = Scene::new(vec![pole_at(1.5, 0.0)]);
    let path = plan(&arm, &scene, &[-FRAC_PI_2, 0.0], &[FRAC_PI_2, 0.0], RrtConnectConfig::with_seed(1))
        .expect("path");
    let clearance = SweepConfig::with_margin(MARGIN_M);
    let pass = time_parameterize(&arm, &scene, &path, &TimingConfig::pass_through(clearance)).expect("pass");
    let stop = time_parameterize(
        &arm,
        &scene,
        &path,
        &TimingConfig { timing: WaypointTiming::StopAtEach, ..TimingConfig::pass_through(clearance) },
    )
    .expect("stop");
    println!(
        "{} waypoints: pass-through {:.3} s ({} stops), stop-at-each {:.3} s ({} stops)",
        path.len(),
        pass.duration_s(),
        pass.stops(),
        stop.duration_s(),
        stop.stops()
    );
    assert_eq!(stop.stops(), path.len());
    assert!(pass.stops() < path.len(), "pass-through must keep moving somewhere");
    assert!(pass.duration_s() < stop.duration_s());
    for trajectory in [&pass, &stop] {
        // Waypoints are reached at their times, ends at rest.
        for (i, &t) in trajectory.waypoint_times_s().iter().enumerate() {
            let (p, v, a) = state(trajectory, t);
            for j in 0..2 {
                assert!((p[j] - path.waypoint(i)[j]).abs() < 1e-9, "waypoint {i}: {p:?}");
                assert!((v[j] - trajectory.waypoint_velocity(i)[j]).abs() < 1e-9 && a[j].abs() < 1e-9);
            }
            // Continuity across the segment boundary.
            let (p0, v0, a0) = state(trajectory, t - 1e-7);
            let (p1, v1, a1) = state(trajectory, t + 1e-7);
            for j in 0..2 {
                assert!(
                    (p1[j] - p0[j]).abs() < 1e-6
                        && (v1[j] - v0[j]).abs() < 1e-5
                        && (a1[j] - a0[j]).abs() < 1e-4
                );
            }
        }
        let (p_end, v_end, _) = state(trajectory, trajectory.duration_s() + 1.0);
        assert!(
            (p_end[0] - FRAC_PI_2).abs() < 1e-12
                && p_end[1].abs() < 1e-12
                && v_end.iter().all(|v| v.abs() < 1e-12)
        );
        // Limits and clearance at dense sampling.
        let n = 2000;
        for k in 0..=n {
            let (p, v, a) = state(trajectory, trajectory.duration_s() * k as f64 / n as f64);
            for j in 0..2 {
                assert!(
                    v[j].abs() <= 1.0 + 1e-9 && a[j].abs() <= 2.0 + 1e-9,
                    "limits at step {k}: {v:?} {a:?}"
                );
            }
            assert!(arm.model().within_position_limits(&p));
            assert!(min_distance(&arm, &scene, &p) >= MARGIN_M, "step {k}: too close at {p:?}");
        }
    }
    // Stopping at each waypoint keeps the straight segments the planner checked.
    for (k, segment_start) in stop.waypoint_times_s().windows(2).enumerate() {
        let (a, b) = (path.waypoint(k), path.waypoint(k + 1));
        for i in 0..=20 {
            let t = segment_start[0] + (segment_start[1] - segment_start[0]) * i as f64 / 20.0;
            let (p, _, _) = state(&stop, t);
            let s = ((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1]))
                / ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2));
            let off = ((a[0] + s * (b[0] - a[0]) - p[0]).powi(2) + (a[1] + s * (b[1] - a[1]) - p[1]).powi(2))
                .sqrt();
            assert!(off < 1e-9, "segment {k} leaves its line by {off}");
        }
    }
}

#[test]
fn speed_scale_slows_the_same_motion() {
    let arm = planar_arm();
    let scene = Scene::default();
    let path = JointPath::new(2, vec![0.0, 0.0, 1.0, 0.5]).expect("path");
    let config = TimingConfig::pass_through(SweepConfig::with_margin(MARGIN_M));
    let full = time_parameterize(&arm, &scene, &path, &config).expect("full");
    let half =
        time_parameterize(&arm, &scene, &path, &TimingConfig { speed_scale: 0.5, ..config }).expect("half");
    // Scaling v by s, a by s^2 and j by s^3 is a time scaling by 1/s.
    assert!(
        (half.duration_s() - 2.0 * full.duration_s()).abs() < 1e-6,
        "{} vs {}",
        half.duration_s(),
        full.duration_s()
    );
    assert!(time_parameterize(&arm, &scene, &path, &TimingConfig { speed_scale: 1.5, ..config }).is_err());
}

#[test]
fn pass_through_in_free_space_is_as_short_as_the_waypoint_otg() {
    // Nothing to hit: every pass-through segment passes its checks, so the result must be the
    // duration lissom_otg::plan_waypoints finds for the same path and limits (the shorter of
    // the two candidate velocity sets), and shorter than stopping at each waypoint.
    let arm = planar_arm();
    let scene = Scene::new(vec![]);
    let rows = [[-1.5, 0.0], [-0.8, 0.6], [0.0, 0.9], [0.7, 0.5], [1.5, 0.0]];
    let path = JointPath::new(2, rows.iter().flatten().copied().collect()).expect("path");
    let config = TimingConfig::pass_through(SweepConfig::with_margin(MARGIN_M));
    let pass = time_parameterize(&arm, &scene, &path, &config).expect("pass");
    let mut input = lissom_otg::Input::new(2);
    input.current_position[..2].copy_from_slice(&rows[0]);
    input.target_position[..2].copy_from_slice(&rows[4]);
    input.max_velocity[..2].fill(1.0);
    input.max_acceleration[..2].fill(2.0);
    input.max_jerk[..2].fill(20.0);
    let interior: Vec<f64> = rows[1..4].iter().flatten().copied().collect();
    let mut otg = Box::new(lissom_otg::WaypointTrajectory::new());
    lissom_otg::plan_waypoints(&input, &interior, &mut otg).expect("waypoint otg");
    println!("pass-through {:.4} s, waypoint OTG {:.4} s", pass.duration_s(), otg.duration_s());
    assert_eq!(pass.stops(), 2, "only the ends are at rest");
    assert!(
        (pass.duration_s() - otg.duration_s()).abs() < 1e-9,
        "{} vs {}",
        pass.duration_s(),
        otg.duration_s()
    );
    let stop = time_parameterize(
        &arm,
        &scene,
        &path,
        &TimingConfig { timing: WaypointTiming::StopAtEach, ..config },
    )
    .expect("stop");
    assert!(pass.duration_s() < 0.9 * stop.duration_s());
}
