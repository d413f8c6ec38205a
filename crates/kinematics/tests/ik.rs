//! Position and velocity IK: success on reachable poses, typed failure otherwise.

mod common;

use common::{random_q, trials, Rng};
use lissom_kinematics::{
    iiwa7, lwr4, pose_error, IkConfig, IkError, Pose, PositionIk, VelocityIk, VelocityIkConfig,
};
use nalgebra::{Translation3, Vector6};

#[test]
fn reachable_poses_are_solved_within_tolerance() {
    for arm in [lwr4().expect("lwr4"), iiwa7().expect("iiwa7")] {
        let mut solver = PositionIk::new(arm.dofs(), IkConfig::default());
        let mut rng = Rng::new(10);
        let n = trials(1000);
        let mut failures = 0;
        let mut total_iterations = 0;
        let mut worst_position: f64 = 0.0;
        let mut worst_rotation: f64 = 0.0;
        let mut q_out = vec![0.0; 7];
        for _ in 0..n {
            let q_true = random_q(&arm, &mut rng, 0.0);
            let target = arm.base_from_flange(&q_true).expect("fk");
            let seed: Vec<f64> = q_true.iter().map(|q| q + rng.uniform(-0.3, 0.3)).collect();
            match solver.solve(&arm, &target, &seed, &mut q_out) {
                Ok(report) => {
                    total_iterations += report.iterations;
                    let e = pose_error(&target, &arm.base_from_flange(&q_out).expect("fk"));
                    let (p, r) = (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm());
                    assert!(p <= 1e-6 && r <= 1e-5, "reported success with error {p} m, {r} rad");
                    assert!(arm.within_position_limits(&q_out));
                    worst_position = worst_position.max(p);
                    worst_rotation = worst_rotation.max(r);
                }
                Err(e) => {
                    failures += 1;
                    if failures <= 10 {
                        println!("failure: {e}\n  q_true {q_true:?}\n  seed {seed:?}\n  got {q_out:?}");
                    }
                }
            }
        }
        let rate = 1.0 - failures as f64 / n as f64;
        println!(
            "{}: {n} trials, success {:.4}%, mean iterations {:.2}, worst error {worst_position:.2e} m {worst_rotation:.2e} rad",
            arm.name(),
            100.0 * rate,
            total_iterations as f64 / (n - failures).max(1) as f64
        );
        assert!(rate >= 0.999, "{}: success rate {rate}", arm.name());
    }
}

#[test]
fn far_targets_are_unreachable() {
    let arm = lwr4().expect("lwr4");
    let mut solver = PositionIk::new(7, IkConfig::default());
    let mut q_out = [0.0; 7];
    let target = Pose::from_parts(Translation3::new(1.5, 0.0, 0.5), nalgebra::Rotation3::identity());
    let result = solver.solve(&arm, &target, &[0.1; 7], &mut q_out);
    assert!(matches!(result, Err(IkError::Unreachable { .. })), "{result:?}");
}

#[test]
fn targets_inside_the_sphere_but_unreachable_fail() {
    // Inside the reach sphere but with an orientation that needs the wrist to pass through the
    // shoulder: the flange at the shoulder pointing down, or points behind the joint limits.
    let arm = lwr4().expect("lwr4");
    let mut solver = PositionIk::new(7, IkConfig::default());
    let mut q_out = [0.0; 7];
    let mut rng = Rng::new(11);
    for k in 0..200 {
        // Points near the base, below the shoulder, inside the base column: not reachable.
        let target = Pose::from_parts(
            Translation3::new(rng.uniform(-0.02, 0.02), rng.uniform(-0.02, 0.02), rng.uniform(0.0, 0.05)),
            nalgebra::Rotation3::from_euler_angles(
                rng.uniform(-3.0, 3.0),
                rng.uniform(-1.5, 1.5),
                rng.uniform(-3.0, 3.0),
            ),
        );
        let seed: Vec<f64> = random_q(&arm, &mut rng, 0.0);
        let result = solver.solve(&arm, &target, &seed, &mut q_out);
        assert!(result.is_err(), "trial {k}: unreachable target reported as solved: {result:?}");
    }
}

#[test]
fn iteration_limit_is_reported() {
    let arm = lwr4().expect("lwr4");
    let config = IkConfig { max_iterations: 2, ..IkConfig::default() };
    let mut solver = PositionIk::new(7, config);
    let target = arm.base_from_flange(&[0.5, 0.5, 0.5, -1.0, 0.5, 0.5, 0.5]).expect("fk");
    let mut q_out = [0.0; 7];
    let result = solver.solve(&arm, &target, &[0.0, 0.2, 0.0, -0.2, 0.0, 0.2, 0.0], &mut q_out);
    assert!(matches!(result, Err(IkError::IterationLimit { .. })), "{result:?}");
}

#[test]
fn bad_ik_inputs_are_errors() {
    let arm = lwr4().expect("lwr4");
    let mut solver = PositionIk::new(7, IkConfig::default());
    let mut q_out = [0.0; 7];
    let target = arm.base_from_flange(&[0.1; 7]).expect("fk");
    assert!(matches!(solver.solve(&arm, &target, &[0.0; 6], &mut q_out), Err(IkError::Input(_))));
    assert!(matches!(solver.solve(&arm, &target, &[f64::NAN; 7], &mut q_out), Err(IkError::Input(_))));
    let mut skewed = target;
    skewed.rotation = nalgebra::Rotation3::from_matrix_unchecked(target.rotation.matrix() * 1.1);
    assert!(matches!(solver.solve(&arm, &skewed, &[0.0; 7], &mut q_out), Err(IkError::Input(_))));
}

#[test]
fn velocity_ik_reproduces_the_twist_away_from_singularities() {
    let arm = lwr4().expect("lwr4");
    let mut vik = VelocityIk::new(7, VelocityIkConfig::default());
    let mut jacobian = arm.new_jacobian();
    let mut rng = Rng::new(12);
    let mut qd = [0.0; 7];
    let mut qdd = [0.0; 7];
    for _ in 0..200 {
        let q = random_q(&arm, &mut rng, 0.3);
        let twist = Vector6::from_fn(|_, _| rng.uniform(-0.5, 0.5));
        let report = vik.joint_velocity(&arm, &q, &twist, &mut qd).expect("vik");
        arm.jacobian(&q, &mut jacobian).expect("jacobian");
        let back = &jacobian * nalgebra::DVector::from_column_slice(&qd);
        if report.damping == 0.0 {
            assert!((back - twist).abs().max() < 1e-9);
        }
        assert!(report.manipulability >= 0.0 && report.min_singular_value >= 0.0);
        // Acceleration: J qdd + Jdot qd = a.
        let accel = Vector6::from_fn(|_, _| rng.uniform(-1.0, 1.0));
        let report = vik.joint_acceleration(&arm, &q, &qd, &accel, &mut qdd).expect("aik");
        if report.damping == 0.0 {
            let bias = arm.jdot_qdot(&q, &qd).expect("jdot");
            let back = &jacobian * nalgebra::DVector::from_column_slice(&qdd) + bias;
            assert!((back - accel).abs().max() < 1e-9);
        }
    }
}

#[test]
fn velocity_ik_stays_bounded_at_a_singularity() {
    let arm = lwr4().expect("lwr4");
    let mut vik = VelocityIk::new(7, VelocityIkConfig::default());
    let mut qd = [0.0; 7];
    // Stretched arm, asked to move further up: impossible; the damped answer stays small.
    let twist = Vector6::new(0.0, 0.0, 0.1, 0.0, 0.0, 0.0);
    let report = vik.joint_velocity(&arm, &[0.0; 7], &twist, &mut qd).expect("vik");
    assert!(report.damping > 0.0 && report.manipulability < 1e-9);
    assert!(qd.iter().all(|v| v.abs() < 1.0), "{qd:?}");
    let twist = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, 0.0);
    vik.joint_velocity(&arm, &[0.0, 1e-4, 0.0, 1e-4, 0.0, 1e-4, 0.0], &twist, &mut qd).expect("vik");
    assert!(qd.iter().all(|v| v.is_finite() && v.abs() < 10.0), "{qd:?}");
}
