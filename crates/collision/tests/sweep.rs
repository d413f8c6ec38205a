//! The swept check: it catches collisions between samples that an endpoint-only check
//! misses, it is conservative (a clear answer holds at dense sampling), it is not blind to
//! clearance that is there, and its margins and errors behave as documented.

mod common;

use std::f64::consts::FRAC_PI_2;

use common::{lwr4_arm, planar_arm, random_q, trials, Rng, PLANAR_RADIUS_M};
use lissom_collision::{
    clearance_arm_scene, sweep_arm_path, sweep_arm_trajectory, Arm, BodyPart, CollisionError, HumanBody,
    HumanJoints, HumanRadii, Obstacle, Other, PosedArm, Scene, SweepConfig, WorldBox, WorldCapsule,
};
use lissom_otg::{plan, Input, Synchronization, Trajectory};
use nalgebra::{Point3, Vector3};

/// A vertical pole at (x, 0) of radius 0.1.
fn pole_at(x: f64) -> Scene {
    let pole = WorldCapsule::new(Point3::new(x, 0.0, -1.0), Point3::new(x, 0.0, 1.0), 0.1).expect("pole");
    Scene::new(vec![Obstacle::Capsule(pole)])
}

fn min_distance(arm: &Arm, scene: &Scene, q: &[f64]) -> f64 {
    let mut posed = PosedArm::new();
    arm.pose(q, &mut posed).expect("pose");
    clearance_arm_scene(arm, &posed, scene, false).min_distance_m()
}

#[test]
fn sweep_catches_a_pole_that_the_endpoint_check_misses() {
    let arm = planar_arm(2);
    let scene = pole_at(1.5);
    let config = SweepConfig::with_margin(0.05);
    // From pointing along -y to along +y the arm sweeps through +x, where the pole stands.
    let start = [-FRAC_PI_2, 0.0];
    let goal = [FRAC_PI_2, 0.0];
    // Endpoint-only: both ends are 1.5 - 0.15 from the pole, far above the margin.
    for q in [start, goal] {
        assert!((min_distance(&arm, &scene, &q) - 1.35).abs() < 1e-9);
        assert!(sweep_arm_path(&arm, &scene, &q, &config).expect("sweep").is_clear());
    }
    let report = sweep_arm_path(&arm, &scene, &[start, goal].concat(), &config).expect("sweep");
    let v = report.first_violation.expect("the sweep must see the pole");
    assert_eq!((v.link, v.other), (2, Other::Obstacle(0)));
    // Hand-computed: the distance is 1.5 |sin(theta)| - 0.15, below 0.05 once
    // |theta| < asin(0.2/1.5), i.e. from s = (pi/2 - asin(0.2/1.5)) / pi on.
    let s_first = (FRAC_PI_2 - (0.2f64 / 1.5).asin()) / std::f64::consts::PI;
    assert!(v.at <= s_first, "violation at {} reported after the true one at {s_first}", v.at);
    assert!(v.at >= s_first - 2.0 / 64.0, "violation at {} is not refined near {s_first}", v.at);
    assert!(report.min_slack_m < 0.0);
}

#[test]
fn clear_path_next_to_an_obstacle_is_proven_clear() {
    let arm = planar_arm(2);
    // The arm reaches 2.05 m; a pole at 2.35 leaves 0.2 m everywhere on the sweep.
    let scene = pole_at(2.35);
    let config = SweepConfig { max_bisections: 8, ..SweepConfig::with_margin(0.1) };
    let report = sweep_arm_path(&arm, &scene, &[-FRAC_PI_2, 0.0, FRAC_PI_2, 0.0], &config).expect("sweep");
    assert!(report.is_clear(), "{report:?}");
    // The proven slack is a lower bound of the true one (0.2 - 0.1).
    assert!(report.min_slack_m >= 0.0 && report.min_slack_m <= 0.1 + 1e-9, "{report:?}");
    // Proving it took refinement near the pole, but far fewer samples than the finest grid.
    assert!(report.samples > 2 && report.samples < 256, "{report:?}");
}

/// The LWR-IV in front of a person and next to a table and a shelf.
fn cluttered_scene() -> Scene {
    let table =
        WorldBox::axis_aligned(Point3::new(0.55, 0.0, 0.35), Vector3::new(0.25, 0.4, 0.05)).expect("table");
    let shelf =
        WorldBox::axis_aligned(Point3::new(-0.1, -0.6, 0.8), Vector3::new(0.3, 0.1, 0.4)).expect("shelf");
    let mut scene = Scene::new(vec![Obstacle::Box(table), Obstacle::Box(shelf)]);
    scene.human = Some(
        HumanBody::from_joints(&HumanJoints::standing(0.9, 0.2), &HumanRadii::default()).expect("human"),
    );
    scene
}

#[test]
fn clear_paths_stay_clear_at_dense_sampling_and_violations_are_never_late() {
    let arm = lwr4_arm();
    let scene = cluttered_scene();
    let margin = 0.05;
    let config = SweepConfig::with_margin(margin);
    let mut rng = Rng::new(3);
    let (mut clear, mut violating) = (0, 0);
    let dense = 400;
    for trial in 0..trials(150) {
        let a = random_q(&arm, &mut rng);
        let b: Vec<f64> = a.iter().map(|x| x + rng.uniform(-0.6, 0.6)).collect();
        let report = sweep_arm_path(&arm, &scene, &[a.clone(), b.clone()].concat(), &config).expect("sweep");
        let first_dense = (0..=dense).map(|k| k as f64 / dense as f64).find(|&s| {
            let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + s * (y - x)).collect();
            min_distance(&arm, &scene, &q) < margin
        });
        match (report.first_violation, first_dense) {
            (None, found) => {
                assert!(
                    found.is_none(),
                    "trial {trial}: sweep says clear, dense sampling violates at {found:?}"
                );
                clear += 1;
            }
            (Some(v), found) => {
                violating += 1;
                if let Some(s) = found {
                    assert!(
                        v.at <= s + 1e-12,
                        "trial {trial}: violation reported at {}, true one at {s}",
                        v.at
                    );
                }
                if v.certain {
                    let s = v.at + v.interval;
                    let q: Vec<f64> = a.iter().zip(&b).map(|(x, y)| x + s * (y - x)).collect();
                    assert!(
                        min_distance(&arm, &scene, &q) < margin,
                        "trial {trial}: certain violation is clear"
                    );
                }
            }
        }
    }
    // Both outcomes must be exercised for the test to mean anything.
    assert!(clear > trials(150) / 10 && violating > trials(150) / 10, "clear {clear}, violating {violating}");
}

/// A rest-to-rest jerk-limited trajectory between two configurations, within the arm's limits.
fn otg_trajectory(arm: &Arm, start: &[f64], goal: &[f64]) -> Trajectory {
    let mut input = Input::new(arm.dofs());
    for (j, joint) in arm.model().joints().iter().enumerate() {
        input.current_position[j] = start[j];
        input.target_position[j] = goal[j];
        input.max_velocity[j] = joint.limits.velocity_max_rad_s;
        input.max_acceleration[j] = joint.limits.acceleration_max_rad_s2;
        input.max_jerk[j] = joint.limits.jerk_max_rad_s3;
    }
    input.synchronization = Synchronization::Phase;
    let mut trajectory = Trajectory::new();
    plan(&input, &mut trajectory).expect("plan");
    trajectory
}

fn positions(trajectory: &Trajectory, t: f64, q: &mut [f64]) {
    let (mut v, mut a, mut j) = ([0.0; 16], [0.0; 16], [0.0; 16]);
    trajectory.at(t, q, &mut v, &mut a, &mut j);
}

#[test]
fn trajectory_sweep_catches_what_two_samples_miss() {
    let arm = planar_arm(2);
    let scene = pole_at(1.5);
    let config = SweepConfig::with_margin(0.05);
    let trajectory = otg_trajectory(&arm, &[-FRAC_PI_2, 0.0], &[FRAC_PI_2, 0.0]);
    let duration = trajectory.duration_s();
    // One step over the whole motion: the only samples are the two clear ends.
    let report = sweep_arm_trajectory(
        &arm,
        &scene,
        |t, q| positions(&trajectory, t, q),
        0.0,
        duration,
        duration,
        &config,
    )
    .expect("sweep");
    let v = report.first_violation.expect("the sweep must see the pole");
    let mut q = [0.0; 2];
    let first = (0..=2000).map(|k| duration * k as f64 / 2000.0).find(|&t| {
        positions(&trajectory, t, &mut q);
        min_distance(&arm, &scene, &q) < 0.05
    });
    let first = first.expect("the motion does hit the pole");
    assert!(v.at <= first, "violation at {} after the true one at {first}", v.at);
    assert!(v.at >= first - duration / 16.0, "violation at {} not refined near {first}", v.at);
    // Without bisection the bound cannot prove the single interval, and says so.
    let coarse = SweepConfig { max_bisections: 0, ..config };
    let report = sweep_arm_trajectory(
        &arm,
        &scene,
        |t, q| positions(&trajectory, t, q),
        0.0,
        duration,
        duration,
        &coarse,
    )
    .expect("sweep");
    let v = report.first_violation.expect("unproven interval");
    assert!(!v.certain && v.at == 0.0 && (v.interval - duration).abs() < 1e-12, "{v:?}");
}

#[test]
fn trajectory_sweep_of_a_clear_motion_is_clear_at_dense_sampling() {
    let arm = lwr4_arm();
    let scene = cluttered_scene();
    let config = SweepConfig::with_margin(0.03);
    let mut rng = Rng::new(5);
    let mut clear = 0;
    for trial in 0..trials(40) {
        let a = random_q(&arm, &mut rng);
        let b: Vec<f64> = a.iter().map(|x| x + rng.uniform(-0.5, 0.5)).collect();
        let trajectory = otg_trajectory(&arm, &a, &b);
        let duration = trajectory.duration_s();
        let report = sweep_arm_trajectory(
            &arm,
            &scene,
            |t, q| positions(&trajectory, t, q),
            0.0,
            duration,
            0.05,
            &config,
        )
        .expect("sweep");
        if report.is_clear() {
            clear += 1;
            let mut q = [0.0; 7];
            for k in 0..=500 {
                positions(&trajectory, duration * k as f64 / 500.0, &mut q);
                assert!(
                    min_distance(&arm, &scene, &q) >= 0.03,
                    "trial {trial}: clear sweep violates at step {k}"
                );
            }
        }
    }
    assert!(clear > 0, "no clear motion drawn");
}

#[test]
fn human_margin_grows_with_the_person_speed() {
    let arm = planar_arm(2);
    // The right hand tip hangs 0.3 m above link 2 (gap 0.41 minus both radii 0.06 + 0.05).
    let mut joints = HumanJoints::standing(1.5, 0.6);
    joints.elbow_right = Point3::new(1.5, 0.3, 1.0);
    joints.wrist_right = Point3::new(1.5, 0.0, 0.8);
    joints.hand_right = Point3::new(1.5, 0.0, 0.41);
    let human = HumanBody::from_joints(&joints, &HumanRadii::default()).expect("human");
    let scene = Scene { human: Some(human), ..Scene::default() };
    assert!((min_distance(&arm, &scene, &[0.0, 0.0]) - (0.41 - 0.06 - PLANAR_RADIUS_M)).abs() < 1e-9);
    // A still arm; a person who may move at 0.5 m/s: 0.05 + 0.5 t exceeds 0.3 after 0.5 s.
    let config = SweepConfig { human_speed_m_s: 0.5, ..SweepConfig::with_margin(0.05) };
    let still = |_t: f64, q: &mut [f64]| q.fill(0.0);
    let report = sweep_arm_trajectory(&arm, &scene, still, 2.0, 1.0, 0.1, &config).expect("sweep");
    let v = report.first_violation.expect("the margin outgrows the gap");
    // Reported no later than 2.5 s, and within the finest bisection interval (0.1 / 64) of it:
    // the bound allows the arm to start moving within its acceleration limit.
    assert!(v.at <= 2.5 && v.at >= 2.5 - 0.1 / 64.0 - 1e-9, "{v:?}");
    assert_eq!((v.link, v.other), (2, Other::Human(BodyPart::HandRight)));
    // Over a horizon that ends before 0.5 s the gap holds.
    let report = sweep_arm_trajectory(&arm, &scene, still, 2.0, 0.45, 0.1, &config).expect("sweep");
    assert!(report.is_clear(), "{report:?}");
}

#[test]
fn self_collision_is_checked_only_when_asked() {
    let arm = planar_arm(3);
    let fold = 170f64.to_radians();
    let path = [0.0, 0.0, 0.0, 0.0, fold, fold];
    let without =
        sweep_arm_path(&arm, &Scene::default(), &path, &SweepConfig::with_margin(0.05)).expect("sweep");
    assert!(without.is_clear());
    let config = SweepConfig { self_margin_m: Some(0.01), ..SweepConfig::with_margin(0.05) };
    let with = sweep_arm_path(&arm, &Scene::default(), &path, &config).expect("sweep");
    let v = with.first_violation.expect("the folded end collides");
    assert_eq!((v.link, v.other), (1, Other::Link(3)));
    assert!(v.at < 1.0);
}

#[test]
fn bad_arguments_are_typed_errors() {
    let arm = planar_arm(2);
    let scene = pole_at(1.5);
    let config = SweepConfig::with_margin(0.05);
    let still = |_t: f64, q: &mut [f64]| q.fill(0.0);
    let err = sweep_arm_trajectory(&arm, &scene, still, 0.0, 1.0, 0.0, &config).expect_err("must fail");
    assert!(matches!(err, CollisionError::OutOfRange { field: "step_s", .. }), "{err}");
    let err = sweep_arm_trajectory(&arm, &scene, still, 0.0, -1.0, 0.1, &config).expect_err("must fail");
    assert!(matches!(err, CollisionError::OutOfRange { field: "horizon_s", .. }), "{err}");
    let nan = |_t: f64, q: &mut [f64]| q.fill(f64::NAN);
    let err = sweep_arm_trajectory(&arm, &scene, nan, 0.0, 1.0, 0.1, &config).expect_err("must fail");
    assert!(matches!(err, CollisionError::NotFinite { field: "trajectory(t)", .. }), "{err}");
    let err = sweep_arm_path(&arm, &scene, &[0.0, 0.0, 1.0], &config).expect_err("must fail");
    assert_eq!(err, CollisionError::WrongLength { field: "configurations", expected: 4, actual: 3 });
    let err = sweep_arm_path(&arm, &scene, &[], &config).expect_err("must fail");
    assert!(matches!(err, CollisionError::WrongLength { .. }), "{err}");
    let deep = SweepConfig { max_bisections: 13, ..config };
    assert!(matches!(
        sweep_arm_path(&arm, &scene, &[0.0, 0.0], &deep),
        Err(CollisionError::OutOfRange { .. })
    ));
    let negative = SweepConfig { human_margin_m: -0.1, ..config };
    let err = sweep_arm_path(&arm, &scene, &[0.0, 0.0], &negative).expect_err("must fail");
    assert!(err.to_string().contains("human_margin_m"), "{err}");
    let mut posed = PosedArm::new();
    assert!(matches!(arm.pose(&[0.0, f64::NAN], &mut posed), Err(CollisionError::Kinematics(_))));
    let mut joints = HumanJoints::standing(0.0, 0.0);
    joints.elbow_left.y = f64::INFINITY;
    let err = HumanBody::from_joints(&joints, &HumanRadii::default()).expect_err("must fail");
    assert_eq!(err, CollisionError::NotFinite { field: "human.elbow_left", index: 1, value: f64::INFINITY });
    let radii = HumanRadii { hand_m: -0.01, ..HumanRadii::default() };
    assert!(HumanBody::from_joints(&HumanJoints::standing(0.0, 0.0), &radii).is_err());
    assert!(WorldBox::axis_aligned(Point3::origin(), Vector3::new(1.0, -1.0, 1.0)).is_err());
    assert!(WorldCapsule::new(Point3::origin(), Point3::origin(), f64::NAN).is_err());
}
