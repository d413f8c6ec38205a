//! Forward kinematics, Jacobian, Jdot*qdot, manipulability and model checks.

mod common;

use common::{random_q, trials, Rng};
use lissom_kinematics::{iiwa7, lwr4, manipulability, pose_error, Pose, RobotModel};
use nalgebra::{Vector3, Vector6};

fn arms() -> Vec<RobotModel> {
    vec![lwr4().expect("lwr4"), iiwa7().expect("iiwa7")]
}

#[test]
fn zero_pose_points_straight_up() {
    let arm = lwr4().expect("lwr4");
    let pose = arm.base_from_flange(&[0.0; 7]).expect("fk");
    let height = 0.3105 + 0.40 + 0.39 + 0.078;
    assert!((pose.translation.vector - Vector3::new(0.0, 0.0, height)).norm() < 1e-12, "{pose}");
    assert!((pose.rotation.matrix() - nalgebra::Matrix3::identity()).abs().max() < 1e-12);
    // Joint axes at q = 0 (base frame): z, -y, z, y, z, -y, z, joint origins on the z axis.
    let mut jacobian = arm.new_jacobian();
    arm.jacobian(&[0.0; 7], &mut jacobian).expect("jacobian");
    let expected =
        [Vector3::z(), -Vector3::y(), Vector3::z(), Vector3::y(), Vector3::z(), -Vector3::y(), Vector3::z()];
    for (i, axis) in expected.iter().enumerate() {
        let column: Vector3<f64> = jacobian.fixed_view::<3, 1>(3, i).into_owned();
        assert!((column - axis).norm() < 1e-12, "joint {i} axis {column}");
    }
}

#[test]
fn elbow_bend_moves_the_wrist_as_the_drawing() {
    // Joint 4 (axis +y at the elbow, 0.7105 m high) turned by +90 deg swings the forearm
    // (0.39 + 0.078 m) about +y: the flange goes to +x at elbow height.
    let arm = lwr4().expect("lwr4");
    let q = [0.0, 0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0];
    let p = arm.base_from_flange(&q).expect("fk").translation.vector;
    assert!((p - Vector3::new(0.468, 0.0, 0.7105)).norm() < 1e-12, "{p}");
}

#[test]
fn link_poses_end_at_the_flange() {
    let arm = lwr4().expect("lwr4");
    let mut rng = Rng::new(1);
    let mut links = vec![Pose::identity(); 8];
    for _ in 0..100 {
        let q = random_q(&arm, &mut rng, 0.0);
        let flange = arm.link_poses(&q, &mut links).expect("fk");
        let direct = arm.base_from_flange(&q).expect("fk");
        assert!((flange.to_homogeneous() - direct.to_homogeneous()).abs().max() < 1e-15);
        let last = links[7] * arm.last_link_from_flange();
        assert!((last.to_homogeneous() - direct.to_homogeneous()).abs().max() < 1e-15);
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    let h = 1e-6;
    for arm in arms() {
        let mut rng = Rng::new(2);
        let mut jacobian = arm.new_jacobian();
        for _ in 0..trials(200) {
            let q = random_q(&arm, &mut rng, 0.0);
            let pose = arm.jacobian(&q, &mut jacobian).expect("jacobian");
            for i in 0..7 {
                let (mut qp, mut qm) = (q.clone(), q.clone());
                qp[i] += h;
                qm[i] -= h;
                let pp = arm.base_from_flange(&qp).expect("fk");
                let pm = arm.base_from_flange(&qm).expect("fk");
                // Central difference of the pose error around the nominal pose.
                let numeric = (pose_error(&pp, &pose) - pose_error(&pm, &pose)) / (2.0 * h);
                let column: Vector6<f64> = jacobian.fixed_view::<6, 1>(0, i).into_owned();
                assert!(
                    (numeric - column).abs().max() < 1e-8,
                    "{} joint {i}: {numeric} vs {column}",
                    arm.name()
                );
            }
        }
    }
}

#[test]
fn jdot_qdot_matches_finite_differences() {
    let h = 1e-6;
    for arm in arms() {
        let mut rng = Rng::new(3);
        let (mut jp, mut jm) = (arm.new_jacobian(), arm.new_jacobian());
        for _ in 0..trials(200) {
            let q = random_q(&arm, &mut rng, 0.0);
            let qd: Vec<f64> = (0..7).map(|_| rng.uniform(-2.0, 2.0)).collect();
            let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
            let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
            arm.jacobian(&qp, &mut jp).expect("jacobian");
            arm.jacobian(&qm, &mut jm).expect("jacobian");
            let qd_vector = nalgebra::DVector::from_column_slice(&qd);
            let numeric = (&jp - &jm) * qd_vector / (2.0 * h);
            let analytic = arm.jdot_qdot(&q, &qd).expect("jdot");
            for r in 0..6 {
                assert!(
                    (numeric[r] - analytic[r]).abs() < 1e-6,
                    "{} row {r}: {numeric} vs {analytic}",
                    arm.name()
                );
            }
        }
    }
}

#[test]
fn manipulability_gradient_matches_finite_differences() {
    let arm = lwr4().expect("lwr4");
    let mut rng = Rng::new(4);
    let mut jacobian = arm.new_jacobian();
    let h = 1e-6;
    let log_w = |q: &[f64], jac: &mut lissom_kinematics::Jacobian| {
        arm.jacobian(q, jac).expect("jacobian");
        manipulability(jac).ln()
    };
    for _ in 0..50 {
        let q = random_q(&arm, &mut rng, 0.2);
        arm.jacobian(&q, &mut jacobian).expect("jacobian");
        let mut gradient = [0.0; 7];
        assert!(lissom_kinematics::log_manipulability_gradient(&jacobian, &mut gradient));
        for i in 0..7 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[i] += h;
            qm[i] -= h;
            let numeric = (log_w(&qp, &mut jacobian) - log_w(&qm, &mut jacobian)) / (2.0 * h);
            assert!(
                (numeric - gradient[i]).abs() < 1e-5 * (1.0 + numeric.abs()),
                "joint {i}: {numeric} vs {}",
                gradient[i]
            );
        }
    }
}

#[test]
fn stretched_arm_is_singular() {
    let arm = lwr4().expect("lwr4");
    let mut jacobian = arm.new_jacobian();
    arm.jacobian(&[0.0; 7], &mut jacobian).expect("jacobian");
    assert!(manipulability(&jacobian) < 1e-12);
    arm.jacobian(&[0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1], &mut jacobian).expect("jacobian");
    assert!(manipulability(&jacobian) > 1e-3);
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let arm = lwr4().expect("lwr4");
    assert!(arm.base_from_flange(&[0.0; 6]).is_err());
    assert!(arm.base_from_flange(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0]).is_err());
    let mut small = lissom_kinematics::Jacobian::zeros(3);
    assert!(arm.jacobian(&[0.0; 7], &mut small).is_err());
    assert!(arm.jdot_qdot(&[0.0; 7], &[0.0; 8]).is_err());
    let mut links = vec![Pose::identity(); 3];
    assert!(arm.link_poses(&[0.0; 7], &mut links).is_err());
}

#[test]
fn limits_are_the_datasheet_values() {
    let arm = lwr4().expect("lwr4");
    let degrees = [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 170.0];
    let speeds = [110.0, 110.0, 128.0, 128.0, 204.0, 184.0, 184.0];
    for (i, joint) in arm.joints().iter().enumerate() {
        let l = joint.limits;
        assert!((l.position_max_rad - f64::to_radians(degrees[i])).abs() < 1e-15);
        assert!((l.position_min_rad + f64::to_radians(degrees[i])).abs() < 1e-15);
        assert!((l.velocity_max_rad_s - f64::to_radians(speeds[i])).abs() < 1e-15);
        assert!(
            l.acceleration_max_rad_s2 > l.velocity_max_rad_s && l.jerk_max_rad_s3 > l.acceleration_max_rad_s2
        );
    }
    let total_mass: f64 = arm.links().iter().map(|l| l.inertial.mass_kg).sum();
    assert!((total_mass - 16.0).abs() < 1e-9, "{total_mass}");
}

/// A capsule in the base frame: segment ends and radius.
type WorldCapsule = (Vector3<f64>, Vector3<f64>, f64);

/// Distance between segments `p0-p1` and `q0-q1`, by dense sampling (1/200 of each length).
fn segment_distance(p0: Vector3<f64>, p1: Vector3<f64>, q0: Vector3<f64>, q1: Vector3<f64>) -> f64 {
    let mut best = f64::INFINITY;
    let steps = 200;
    for i in 0..=steps {
        let s = i as f64 / steps as f64;
        let a = p0 + (p1 - p0) * s;
        for j in 0..=steps {
            let t = j as f64 / steps as f64;
            best = best.min((a - (q0 + (q1 - q0) * t)).norm());
        }
    }
    best
}

#[test]
fn capsules_of_links_two_apart_or_more_do_not_touch_at_home_pose() {
    for arm in arms() {
        let q = [0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0];
        let mut links = vec![Pose::identity(); 8];
        arm.link_poses(&q, &mut links).expect("fk");
        let world: Vec<Vec<WorldCapsule>> = arm
            .links()
            .iter()
            .zip(&links)
            .map(|(link, pose)| {
                link.capsules
                    .iter()
                    .map(|c| ((pose * c.a_in_link).coords, (pose * c.b_in_link).coords, c.radius_m))
                    .collect()
            })
            .collect();
        for i in 0..world.len() {
            for j in i + 3..world.len() {
                for a in &world[i] {
                    for b in &world[j] {
                        let d = segment_distance(a.0, a.1, b.0, b.1) - a.2 - b.2;
                        assert!(d > 0.0, "{}: links {i} and {j} overlap by {}", arm.name(), -d);
                    }
                }
            }
        }
    }
}
