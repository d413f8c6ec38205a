//! Integration tests of the trackers on seeded synthetic data.
mod common;

use common::*;
use lissom_frames::{so3, Pose};
use lissom_tracking::*;
use nalgebra::{DMatrix, Matrix3, Translation3, UnitQuaternion, Vector3};

const SIGMA_M: Real = 0.005;

fn config(model: MotionModel, q: Real) -> PositionTrackerConfig {
    let mut c = PositionTrackerConfig::new(model, SIGMA_M, q);
    c.initial_velocity_std_m_s = 0.3;
    c.initial_acceleration_std_m_s2 = 1.0;
    c
}

/// Runs the filter on trajectories drawn from its own model with irregular times and
/// dropouts; returns per-step average NEES over runs and the overall mean.
fn position_nees(model: MotionModel, q: Real, n_runs: usize, seed: u64) -> (Vec<Real>, Real, usize) {
    let mut rng = Rng::new(seed);
    let n = model.state_dim();
    let order = model.order();
    let mut cfg = config(model, q);
    // Gate disabled: consistency is about the filter, not about the inliers a gate loses.
    cfg.gate_probability = 1.0;
    cfg.lost_after_s = 100.0;
    let n_steps = 60;
    let mut sums = vec![0.0; n_steps];
    let mut counts = vec![0usize; n_steps];
    for _ in 0..n_runs {
        let times = vision_times(10.0, 0.2, &mut rng);
        let mut tracker = PositionTracker::new(cfg).expect("valid config");
        // Truth starts from the filter's prior: position at the first measurement's mean
        // (covered by the measurement noise), velocity and acceleration from the prior.
        let mut axes: Vec<Vec<Real>> = (0..3)
            .map(|_| {
                let mut s = vec![rng.normal() * 0.1, rng.normal() * cfg.initial_velocity_std_m_s];
                if order == 3 {
                    s.push(rng.normal() * cfg.initial_acceleration_std_m_s2);
                }
                s
            })
            .collect();
        let mut t_prev = 0.0;
        for (k, &t) in times.iter().enumerate() {
            for axis in axes.iter_mut() {
                step_axis(axis, q, t - t_prev, &mut rng);
            }
            t_prev = t;
            let truth_p = Vector3::new(axes[0][0], axes[1][0], axes[2][0]);
            let z = truth_p + rng.normal3() * SIGMA_M;
            let outcome = tracker.update(t, &z).expect("finite input");
            assert!(outcome.accepted());
            let est = tracker.predict(t).expect("initialized");
            let mut err = vec![0.0; n];
            for d in 0..order {
                for a in 0..3 {
                    let value = match d {
                        0 => est.position_m[a],
                        1 => est.velocity_m_s[a],
                        _ => est.acceleration_m_s2[a],
                    };
                    err[3 * d + a] = axes[a][d] - value;
                }
            }
            if k < n_steps {
                sums[k] += nees(&err, &block(&est.covariance, n));
                counts[k] += 1;
            }
        }
    }
    let per_step: Vec<Real> = sums.iter().zip(&counts).map(|(s, c)| s / *c as Real).collect();
    let mean = per_step.iter().sum::<Real>() / per_step.len() as Real;
    (per_step, mean, n)
}

fn check_consistency(model: MotionModel, q: Real, seed: u64) {
    let n_runs = trials(200);
    let (per_step, mean, n) = position_nees(model, q, n_runs, seed);
    let dof = (n * n_runs) as Real;
    let lo = chi2_quantile_approx(0.005, dof) / n_runs as Real;
    let hi = chi2_quantile_approx(0.995, dof) / n_runs as Real;
    let n_inside = per_step.iter().filter(|&&v| v >= lo && v <= hi).count();
    println!(
        "{model:?} q={q}: mean NEES {mean:.3} (dof {n}), {n_inside}/{} steps inside 99% bounds [{lo:.3}, {hi:.3}]",
        per_step.len()
    );
    assert!(n_inside as Real >= 0.9 * per_step.len() as Real, "{per_step:?}");
    assert!((mean / n as Real - 1.0).abs() < 0.1, "mean NEES {mean}");
}

#[test]
fn constant_velocity_is_consistent() {
    check_consistency(MotionModel::ConstantVelocity, 0.05, 1);
}

#[test]
fn constant_acceleration_is_consistent() {
    check_consistency(MotionModel::ConstantAcceleration, 0.5, 2);
}

#[test]
fn rejects_outliers_and_keeps_tracking() {
    let mut rng = Rng::new(3);
    let mut tracker = PositionTracker::new(config(MotionModel::ConstantVelocity, 1e-3)).expect("config");
    let v = Vector3::new(0.1, -0.05, 0.02);
    let mut n_outliers_sent = 0;
    let mut n_outliers_rejected = 0;
    let mut n_good_rejected = 0;
    for k in 0..400 {
        let t = k as Real * 0.05;
        let truth = Vector3::new(0.5, 0.0, 1.0) + v * t;
        let outlier = k > 20 && k % 7 == 0;
        let z =
            if outlier { truth + rng.normal3().normalize() * 0.15 } else { truth + rng.normal3() * SIGMA_M };
        let outcome = tracker.update(t, &z).expect("finite");
        if outlier {
            n_outliers_sent += 1;
            if matches!(outcome, UpdateOutcome::Outlier { .. }) {
                n_outliers_rejected += 1;
            }
        } else if !outcome.accepted() {
            n_good_rejected += 1;
        }
    }
    assert_eq!(n_outliers_rejected, n_outliers_sent);
    assert!(n_good_rejected <= 1, "{n_good_rejected}");
    let est = tracker.predict(20.0).expect("tracking");
    println!(
        "outliers: {n_outliers_rejected}/{n_outliers_sent}, good rejected {n_good_rejected}, err {:?}",
        est.position_m - (Vector3::new(0.5, 0.0, 1.0) + v * 20.0)
    );
    // Within four standard deviations of the filter's own covariance.
    let error = (est.position_m - (Vector3::new(0.5, 0.0, 1.0) + v * 20.0)).norm();
    assert!(error < 4.0 * est.position_covariance_m2().trace().sqrt(), "{error}");
    assert_eq!(tracker.counts().n_outliers, n_outliers_sent);
}

#[test]
fn lost_after_timeout_then_reacquires() {
    let mut cfg = config(MotionModel::ConstantVelocity, 0.1);
    cfg.lost_after_s = 0.4;
    let mut tracker = PositionTracker::new(cfg).expect("config");
    assert_eq!(tracker.status(0.0), TrackStatus::Uninitialized);
    assert!(matches!(tracker.predict(0.0), Err(TrackingError::NotInitialized)));
    for k in 0..10 {
        tracker.update(k as Real * 0.05, &Vector3::new(0.0, 0.0, 1.0)).expect("ok");
    }
    assert_eq!(tracker.status(0.45 + 0.39), TrackStatus::Tracking);
    assert_eq!(tracker.status(0.45 + 0.41), TrackStatus::Lost);
    // Predictions still come, with growing covariance.
    let near = tracker.predict(0.5).expect("estimate");
    let far = tracker.predict(2.0).expect("estimate");
    assert!(far.position_covariance_m2().trace() > near.position_covariance_m2().trace());
    // A measurement far away after the timeout restarts the filter there.
    let outcome = tracker.update(2.0, &Vector3::new(1.0, 1.0, 1.0)).expect("ok");
    assert_eq!(outcome, UpdateOutcome::Initialized);
    assert_eq!(tracker.status(2.0), TrackStatus::Tracking);
    assert!((tracker.predict(2.0).expect("ok").position_m - Vector3::new(1.0, 1.0, 1.0)).norm() < 1e-12);
}

#[test]
fn late_measurements_give_the_in_order_result() {
    let mut rng = Rng::new(4);
    let cfg = config(MotionModel::ConstantAcceleration, 1.0);
    let mut in_order = PositionTracker::new(cfg).expect("config");
    let mut shuffled = PositionTracker::new(cfg).expect("config");
    let mut measurements = Vec::new();
    for k in 0..80 {
        let t = k as Real * 0.05;
        let z = Vector3::new(t.sin(), 0.3 * t, 1.0) * 0.2 + rng.normal3() * SIGMA_M;
        measurements.push((t, z));
    }
    for (t, z) in &measurements {
        in_order.update(*t, z).expect("ok");
    }
    // Deliver in blocks of 4 with each block reversed (up to 0.15 s late).
    shuffled.update(measurements[0].0, &measurements[0].1).expect("ok");
    for block in measurements[1..].chunks(4) {
        for (t, z) in block.iter().rev() {
            assert!(shuffled.update(*t, z).expect("ok").accepted());
        }
    }
    for t in [3.9, 3.95, 4.5] {
        let a = in_order.predict(t).expect("ok");
        let b = shuffled.predict(t).expect("ok");
        assert!((a.position_m - b.position_m).norm() < 1e-12);
        assert!((a.velocity_m_s - b.velocity_m_s).norm() < 1e-10);
        assert!((a.covariance - b.covariance).abs().max() < 1e-14);
    }
    // Older than everything kept: a clear outcome, the estimate unchanged.
    let before = shuffled.predict(4.0).expect("ok");
    let outcome = shuffled.update(0.5, &Vector3::zeros()).expect("ok");
    assert!(matches!(outcome, UpdateOutcome::TooOld { .. }));
    assert_eq!(shuffled.predict(4.0).expect("ok"), before);
    // Predictions into the kept past work, beyond it they are an error.
    assert!(shuffled.predict(3.5).is_ok());
    assert!(matches!(shuffled.predict(0.5), Err(TrackingError::TooOld { .. })));
}

#[test]
fn invalid_input_is_a_typed_error() {
    let bad_noise = PositionTrackerConfig::new(MotionModel::ConstantVelocity, -0.01, 1.0);
    let err = PositionTracker::new(bad_noise).err();
    assert_eq!(err.map(|e| e.to_string()).as_deref(), Some("`measurement_noise_m` must be > 0, got -0.01"));
    let bad_q = PositionTrackerConfig::new(MotionModel::ConstantVelocity, 0.01, Real::NAN);
    assert!(matches!(
        PositionTracker::new(bad_q),
        Err(TrackingError::NonFinite { name: "process_noise", .. })
    ));
    let mut gate = PositionTrackerConfig::new(MotionModel::ConstantVelocity, 0.01, 1.0);
    gate.gate_probability = 1.5;
    assert!(PositionTracker::new(gate).is_err());
    let mut tracker = PositionTracker::new(config(MotionModel::ConstantVelocity, 1.0)).expect("config");
    assert!(matches!(
        tracker.update(Real::INFINITY, &Vector3::zeros()),
        Err(TrackingError::NonFinite { name: "t_s", .. })
    ));
    assert!(matches!(
        tracker.update(0.0, &Vector3::new(0.0, Real::NAN, 0.0)),
        Err(TrackingError::NonFinite { name: "position", .. })
    ));
    let not_pd = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(matches!(
        tracker.update_with_covariance(0.0, &Vector3::zeros(), &not_pd),
        Err(TrackingError::NotPositiveDefinite { .. })
    ));
    assert!(matches!(tracker.predict(Real::NAN), Err(TrackingError::NonFinite { .. })));
    assert_eq!(tracker.status(0.0), TrackStatus::Uninitialized);
}

#[test]
fn anisotropic_measurement_covariance_is_used() {
    // Depth (z) noise ten times the lateral noise: z is smoothed less than x.
    let mut rng = Rng::new(5);
    let mut tracker = PositionTracker::new(config(MotionModel::ConstantVelocity, 0.01)).expect("config");
    let cov = Matrix3::from_diagonal(&Vector3::new(1e-6, 1e-6, 1e-4));
    for k in 0..100 {
        let z = Vector3::new(0.001 * rng.normal(), 0.001 * rng.normal(), 0.01 * rng.normal());
        tracker.update_with_covariance(k as Real * 0.05, &z, &cov).expect("ok");
    }
    let p = tracker.predict(4.95).expect("ok").position_covariance_m2();
    println!("anisotropic: posterior std x {:.5} m, z {:.5} m", p[(0, 0)].sqrt(), p[(2, 2)].sqrt());
    assert!(p[(2, 2)] > 10.0 * p[(0, 0)]);
    assert!(p[(0, 0)] < 1e-6 && p[(2, 2)] < 1e-4);
}

/// Orientation NEES on trajectories drawn from the constant-angular-velocity model.
#[test]
fn pose_tracker_orientation_is_consistent() {
    let n_runs = trials(200);
    let mut rng = Rng::new(6);
    let sigma_rad = 0.02;
    let q_rot = 0.2;
    let mut cfg = PoseTrackerConfig::new(config(MotionModel::ConstantVelocity, 0.05), sigma_rad, q_rot);
    cfg.initial_angular_velocity_std_rad_s = 0.5;
    cfg.position.gate_probability = 1.0;
    let n_steps = 60;
    let mut sums = vec![0.0; n_steps];
    for _ in 0..n_runs {
        let mut tracker = PoseTracker::new(cfg).expect("config");
        let mut r = so3::exp(&(rng.normal3() * 2.0));
        let mut w = rng.normal3() * cfg.initial_angular_velocity_std_rad_s;
        let mut t = 0.0;
        for (k, sum) in sums.iter_mut().enumerate() {
            let t_next = k as Real * 0.05;
            // Fine integration of the white angular acceleration between measurements.
            while t < t_next - 1e-12 {
                let h = (t_next - t).min(1e-3);
                w += rng.normal3() * (q_rot * h).sqrt();
                r = so3::exp(&(w * h)) * r;
                t += h;
            }
            let z_r = noisy_rotation(&r, sigma_rad, &mut rng);
            let pose = Pose::from_parts(Translation3::new(0.0, 0.0, 1.0), z_r);
            assert!(tracker.update(t_next, &pose).expect("ok").accepted());
            let est = tracker.predict(t_next).expect("ok");
            let e = so3::log(&(r * est.parent_from_object.rotation.inverse()));
            let dw = w - est.angular_velocity_rad_s;
            let err = [e.x, e.y, e.z, dw.x, dw.y, dw.z];
            let cov = DMatrix::from_fn(6, 6, |i, j| est.orientation_covariance[(i, j)]);
            *sum += nees(&err, &cov);
        }
    }
    let per_step: Vec<Real> = sums.iter().map(|s| s / n_runs as Real).collect();
    let mean = per_step.iter().sum::<Real>() / n_steps as Real;
    let dof = (6 * n_runs) as Real;
    let lo = chi2_quantile_approx(0.005, dof) / n_runs as Real;
    let hi = chi2_quantile_approx(0.995, dof) / n_runs as Real;
    let n_inside = per_step.iter().filter(|&&v| v >= lo && v <= hi).count();
    println!("orientation: mean NEES {mean:.3} (dof 6), {n_inside}/{n_steps} inside [{lo:.3}, {hi:.3}]");
    assert!(n_inside as Real >= 0.9 * n_steps as Real, "{per_step:?}");
    assert!((mean / 6.0 - 1.0).abs() < 0.1);
}

#[test]
fn pose_tracker_follows_a_turning_object_and_gates_bad_poses() {
    let mut rng = Rng::new(7);
    let cfg = PoseTrackerConfig::new(config(MotionModel::ConstantVelocity, 1e-3), 0.02, 1e-3);
    let mut tracker = PoseTracker::new(cfg).expect("config");
    let w = Vector3::new(0.0, 0.3, 0.6);
    let r0 = so3::exp(&Vector3::new(0.2, -0.4, 1.0));
    let truth =
        |t: Real| Pose::from_parts(Translation3::new(0.5 + 0.1 * t, 0.0, 1.0), so3::exp(&(w * t)) * r0);
    for k in 0..200 {
        let t = k as Real * 0.05;
        let pose = truth(t);
        let mut z = Pose::from_parts(
            Translation3::from(pose.translation.vector + rng.normal3() * SIGMA_M),
            noisy_rotation(&pose.rotation, 0.02, &mut rng),
        );
        let flipped = k > 30 && k % 10 == 0;
        if flipped {
            // A symmetric marker seen the wrong way round: right position, rotated 180 deg.
            z.rotation = so3::exp(&Vector3::new(std::f64::consts::PI * 0.999, 0.0, 0.0)) * z.rotation;
        }
        let outcome = tracker.update(t, &z).expect("ok");
        assert_eq!(!flipped, outcome.accepted(), "k {k}: {outcome:?}");
    }
    let est = tracker.predict(10.0).expect("ok");
    let angle = est.parent_from_object.rotation.angle_to(&truth(10.0).rotation);
    let angle_std = est.orientation_covariance.fixed_view::<3, 3>(0, 0).trace().sqrt();
    println!("pose: angle error {angle:.5} rad, filter std {angle_std:.5} rad");
    assert!(angle < 4.0 * angle_std && angle < 0.02);
    assert!((est.angular_velocity_rad_s - w).norm() < 0.05);
    let motion = est.frame_motion();
    assert_eq!(motion.parent_from_frame, est.parent_from_object);
    let bad = Pose::from_parts(
        Translation3::new(0.0, 0.0, 0.0),
        UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(2.0, 0.0, 0.0, 0.0)),
    );
    assert!(matches!(tracker.update(10.05, &bad), Err(TrackingError::NotARotation { .. })));
    let not_rotation = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0);
    assert!(rotation_from_matrix("rotation", &not_rotation).is_err());
}

#[test]
fn restarts_after_consecutive_outliers() {
    // The target jumps by 10 cm (it was put down): two measurements are gated out, the
    // third restarts the filter at the new place instead of rejecting until lost.
    let mut tracker = PositionTracker::new(config(MotionModel::ConstantVelocity, 1e-3)).expect("config");
    for k in 0..20 {
        tracker.update(k as Real * 0.05, &Vector3::zeros()).expect("ok");
    }
    let moved = Vector3::new(0.1, 0.0, 0.0);
    let outcomes: Vec<_> = (20..23).map(|k| tracker.update(k as Real * 0.05, &moved).expect("ok")).collect();
    assert!(matches!(outcomes[0], UpdateOutcome::Outlier { .. }));
    assert!(matches!(outcomes[1], UpdateOutcome::Outlier { .. }));
    assert_eq!(outcomes[2], UpdateOutcome::Initialized);
    assert!((tracker.predict(1.1).expect("ok").position_m - moved).norm() < 1e-12);
    let mut never = config(MotionModel::ConstantVelocity, 1e-3);
    never.restart_after_outliers = 0;
    let mut tracker = PositionTracker::new(never).expect("config");
    for k in 0..20 {
        tracker.update(k as Real * 0.05, &Vector3::zeros()).expect("ok");
    }
    for k in 20..28 {
        assert!(!tracker.update(k as Real * 0.05, &moved).expect("ok").accepted());
    }
}
