//! The IMM position tracker on seeded synthetic data: consistency on its own switching model,
//! recovery after an abrupt stop, outliers, late measurements, configuration errors.
mod common;

use common::*;
use lissom_tracking::*;
use nalgebra::Vector3;

const SIGMA_M: Real = 0.005;

fn two_mode_bank() -> ImmConfig {
    // A target that rests (nearly constant velocity) for 2 s on average and moves about
    // briskly for 0.5 s on average.
    ImmConfig::new(&[
        ImmMode { model: MotionModel::ConstantVelocity, process_noise: 1e-3, mean_sojourn_s: 2.0 },
        ImmMode { model: MotionModel::ConstantVelocity, process_noise: 0.5, mean_sojourn_s: 0.5 },
    ])
    .expect("valid bank")
}

fn imm_config(bank: ImmConfig) -> PositionTrackerConfig {
    let mut c = PositionTrackerConfig::new(MotionModel::Imm, SIGMA_M, bank.modes()[0].process_noise);
    c.imm = bank;
    c.initial_velocity_std_m_s = 0.3;
    c
}

/// Truth drawn from the bank's own jump-Markov model: the mode switches after exponential
/// sojourns, the velocity is a random walk with the current mode's noise. Returns the NEES of
/// `[p; v]` at every measurement of every run.
fn switching_model_nees(n_runs: usize, seed: u64) -> Vec<Real> {
    let bank = two_mode_bank();
    let modes = bank.modes();
    let mut cfg = imm_config(bank);
    cfg.gate_probability = 1.0;
    cfg.lost_after_s = 100.0;
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for _ in 0..n_runs {
        let times = vision_times(4.0, 0.2, &mut rng);
        let mut tracker = PositionTracker::new(cfg).expect("config");
        // The first mode from the chain's long-run shares (4 to 1 here).
        let mut mode = usize::from(rng.uniform() < 0.2);
        let mut axes: Vec<Vec<Real>> =
            (0..3).map(|_| vec![rng.normal() * 0.1, rng.normal() * cfg.initial_velocity_std_m_s]).collect();
        let mut t_prev = 0.0;
        for &t in &times {
            // Switching checked on a fine grid within the step: the chain in continuous time.
            let mut t_sub = t_prev;
            while t_sub < t - 1e-12 {
                let h = (t - t_sub).min(0.005);
                if rng.uniform() < 1.0 - (-h / modes[mode].mean_sojourn_s).exp() {
                    mode = 1 - mode;
                }
                for axis in axes.iter_mut() {
                    step_axis(axis, modes[mode].process_noise, h, &mut rng);
                }
                t_sub += h;
            }
            t_prev = t;
            let truth = Vector3::new(axes[0][0], axes[1][0], axes[2][0]);
            let outcome = tracker.update(t, &(truth + rng.normal3() * SIGMA_M)).expect("finite");
            assert!(outcome.accepted());
            let est = tracker.predict(t).expect("initialized");
            let mut err = [0.0; 6];
            for a in 0..3 {
                err[a] = axes[a][0] - est.position_m[a];
                err[3 + a] = axes[a][1] - est.velocity_m_s[a];
            }
            out.push(nees(&err, &block(&est.covariance, 6)));
        }
    }
    out
}

#[test]
fn imm_is_consistent_on_its_own_switching_model() {
    let values = switching_model_nees(trials(200), 31);
    let n = values.len() as Real;
    let mean = values.iter().sum::<Real>() / n;
    // The chi-square(6) quantiles at 50 %, 90 % and 99 % (tables).
    let share_below = |q: Real| values.iter().filter(|&&v| v <= q).count() as Real / n;
    let (p50, p90, p99) = (share_below(5.348), share_below(10.645), share_below(16.812));
    println!(
        "IMM on its switching model: {} NEES values, mean {mean:.3} (dof 6), share below the \
         chi-square(6) 50/90/99 % quantiles {p50:.3} / {p90:.3} / {p99:.3}",
        values.len()
    );
    // The IMM's output is a moment-matched Gaussian of a multi-modal posterior: conservative
    // while the mode holds and over-confident for a few steps after a switch, so its NEES is
    // not chi-square shaped (per-step averages over runs fall outside chi-square bounds). What
    // consistency means here: the mean within 10 % of the dof, the bulk not over-confident (at
    // least half the values below the chi-square median), and a tail of at most 5 % above the
    // 99 % quantile (measured: 8 % over the dof, 71 % below the median, 4 % above the 99 %).
    assert!((mean / 6.0 - 1.0).abs() < 0.1, "mean NEES {mean}");
    assert!(p50 >= 0.5 && p90 >= 0.85 && p99 >= 0.95, "{p50} {p90} {p99}");
}

/// Glides at 0.3 m/s, stops dead at 3 s; returns (RMSE over 1-6 s, error 0.3 s after the stop,
/// probability of the jolt mode 0.1 s after the stop and 2 s after it).
fn abrupt_stop(config: PositionTrackerConfig, seed: u64) -> (Real, Real, Real, Real) {
    let mut rng = Rng::new(seed);
    let mut tracker = PositionTracker::new(config).expect("config");
    let v = Vector3::new(0.3, 0.0, -0.1);
    let start = Vector3::new(0.5, 0.1, 1.0);
    let truth = |t: Real| start + v * t.min(3.0);
    let (mut sum2, mut n) = (0.0, 0);
    let (mut after, mut jolt_early, mut jolt_late) = (0.0, 0.0, 0.0);
    for k in 0..=120 {
        let t = 0.05 * k as Real;
        tracker.update(t, &(truth(t) + rng.normal3() * SIGMA_M)).expect("finite");
        let err = (tracker.predict(t).expect("tracking").position_m - truth(t)).norm();
        if t > 1.0 {
            sum2 += err * err;
            n += 1;
        }
        if k == 66 {
            after = err;
        }
        if k == 62 {
            jolt_early = tracker.mode_probabilities(t).expect("tracking")[2];
        }
        if k == 100 {
            jolt_late = tracker.mode_probabilities(t).expect("tracking")[2];
        }
    }
    ((sum2 / (3.0 * n as Real)).sqrt(), after, jolt_early, jolt_late)
}

#[test]
fn imm_recovers_from_an_abrupt_stop_faster_than_one_model() {
    let imm = PositionTrackerConfig::new(MotionModel::Imm, SIGMA_M, 1e-5);
    // The single model that does best on this stop among 1e-4..1e-1 (see the Python tests).
    let single = PositionTrackerConfig::new(MotionModel::ConstantVelocity, SIGMA_M, 1e-2);
    let n = trials(20);
    let (mut rmse_imm, mut rmse_single, mut after_imm) = (0.0, 0.0, 0.0);
    let (mut jolt_early, mut jolt_late) = (0.0, 0.0);
    for seed in 0..n as u64 {
        let (r, a, je, jl) = abrupt_stop(imm, seed);
        rmse_imm += r / n as Real;
        after_imm += a / n as Real;
        jolt_early += je / n as Real;
        jolt_late += jl / n as Real;
        rmse_single += abrupt_stop(single, seed).0 / n as Real;
    }
    println!(
        "abrupt stop: RMSE/noise IMM {:.3}, CV 1e-2 {:.3}; IMM error 0.3 s after {:.1} mm; \
         jolt mode 0.1 s after {jolt_early:.2}, 2 s after {jolt_late:.3}",
        rmse_imm / SIGMA_M,
        rmse_single / SIGMA_M,
        after_imm * 1000.0
    );
    assert!(rmse_imm < 0.75 * rmse_single);
    // The jolt mode takes over right after the stop and hands back once the target rests.
    assert!(jolt_early > 0.5 && jolt_late < 0.05);
    assert!(after_imm < 2.0 * SIGMA_M);
}

#[test]
fn imm_rejects_outliers_and_reorders_late_measurements() {
    let mut rng = Rng::new(8);
    let cfg = PositionTrackerConfig::new(MotionModel::Imm, SIGMA_M, 1e-5);
    let mut in_order = PositionTracker::new(cfg).expect("config");
    let mut shuffled = PositionTracker::new(cfg).expect("config");
    let mut measurements = Vec::new();
    let (mut n_outliers, mut n_rejected) = (0, 0);
    for k in 0..120 {
        let t = k as Real * 0.05;
        let truth = Vector3::new(0.1 * t.sin(), 0.05 * t, 1.0);
        let outlier = k > 20 && k % 9 == 0;
        let z =
            if outlier { truth + rng.normal3().normalize() * 0.15 } else { truth + rng.normal3() * SIGMA_M };
        if outlier {
            n_outliers += 1;
            n_rejected +=
                usize::from(matches!(in_order.update(t, &z).expect("ok"), UpdateOutcome::Outlier { .. }));
        } else {
            assert!(in_order.update(t, &z).expect("ok").accepted());
            measurements.push((t, z));
        }
    }
    assert_eq!(n_rejected, n_outliers);
    // The inliers again, in blocks of 3 delivered newest first: the same result.
    let mut reference = PositionTracker::new(cfg).expect("config");
    for (t, z) in &measurements {
        reference.update(*t, z).expect("ok");
    }
    shuffled.update(measurements[0].0, &measurements[0].1).expect("ok");
    for block in measurements[1..].chunks(3) {
        for (t, z) in block.iter().rev() {
            assert!(shuffled.update(*t, z).expect("ok").accepted());
        }
    }
    for t in [5.8, 5.95, 6.3] {
        let a = reference.predict(t).expect("ok");
        let b = shuffled.predict(t).expect("ok");
        assert!((a.position_m - b.position_m).norm() < 1e-12);
        assert!((a.covariance - b.covariance).abs().max() < 1e-14);
        let (ma, mb) =
            (reference.mode_probabilities(t).expect("ok"), shuffled.mode_probabilities(t).expect("ok"));
        assert!(ma.iter().zip(&mb).all(|(x, y)| (x - y).abs() < 1e-12));
    }
}

#[test]
fn bad_imm_banks_are_typed_errors_naming_the_field() {
    let mode = |model, process_noise, mean_sojourn_s| ImmMode { model, process_noise, mean_sojourn_s };
    let one = [mode(MotionModel::ConstantVelocity, 1e-3, 1.0)];
    assert!(matches!(ImmConfig::new(&one), Err(TrackingError::OutOfRange { name: "imm_modes", .. })));
    let negative =
        [mode(MotionModel::ConstantVelocity, 1e-3, 1.0), mode(MotionModel::ConstantVelocity, -1.0, 1.0)];
    assert!(matches!(
        ImmConfig::new(&negative),
        Err(TrackingError::OutOfRange { name: "imm_modes.process_noise", .. })
    ));
    let zero_time =
        [mode(MotionModel::ConstantVelocity, 1e-3, 1.0), mode(MotionModel::ConstantVelocity, 1.0, 0.0)];
    assert!(matches!(
        ImmConfig::new(&zero_time),
        Err(TrackingError::OutOfRange { name: "imm_modes.mean_sojourn_s", .. })
    ));
    let nested = [mode(MotionModel::ConstantVelocity, 1e-3, 1.0), mode(MotionModel::Imm, 1.0, 1.0)];
    assert!(matches!(
        ImmConfig::new(&nested),
        Err(TrackingError::UnsupportedModel { name: "imm_modes.model", .. })
    ));
    // A pose tracker pairs one position filter with the orientation filter: no IMM.
    let pose = PoseTrackerConfig::new(PositionTrackerConfig::new(MotionModel::Imm, SIGMA_M, 1e-5), 0.02, 0.1);
    assert!(matches!(PoseTracker::new(pose), Err(TrackingError::UnsupportedModel { name: "model", .. })));
}
