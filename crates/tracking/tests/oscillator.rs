//! The harmonic-oscillator mode: its discretization, its consistency on its own model, and the
//! swaying IMM bank learning a frequency it was not given.
mod common;

use common::*;
use lissom_tracking::oscillator::{
    axis_transition, INITIAL_FREQUENCY_HZ, MAX_FREQUENCY_HZ, THETA_RANDOM_WALK,
};
use lissom_tracking::*;
use nalgebra::{Matrix3, Vector3};

const SIGMA_M: Real = 0.005;
const TAU: Real = std::f64::consts::TAU;

#[test]
fn transition_is_exact_composes_and_is_constant_acceleration_at_zero_frequency() {
    let q = 0.7;
    for theta in [0.0, 1e-3, TAU * TAU * 0.0625, TAU * TAU, TAU * TAU * 4.0] {
        for dt in [0.05, 0.3, 2.0] {
            let (f, _, noise) = axis_transition(theta, q, dt);
            let (f_half, _, noise_half) = axis_transition(theta, q, dt / 2.0);
            assert!((f_half * f_half - f).abs().max() < 1e-12, "theta {theta} dt {dt}");
            let two_halves = f_half * noise_half * f_half.transpose() + noise_half;
            assert!((two_halves - noise).abs().max() < 1e-9 * noise.abs().max(), "theta {theta} dt {dt}");
            // The motion it predicts: x'' = -theta x about the centre p + a / theta.
            if theta > 0.0 {
                let w = theta.sqrt();
                let (p0, v0, a0) = (0.3, -0.2, 0.5);
                let (c, x0) = (p0 + a0 / theta, -a0 / theta);
                let x = x0 * (w * dt).cos() + v0 / w * (w * dt).sin();
                let predicted = f * Vector3::new(p0, v0, a0);
                assert!((predicted[0] - (c + x)).abs() < 1e-12, "theta {theta} dt {dt}");
                assert!((predicted[2] + theta * x).abs() < 1e-11, "theta {theta} dt {dt}");
            }
        }
    }
    // At theta = 0, the constant-acceleration model's closed forms.
    let dt: Real = 0.37;
    let (f, _, noise) = axis_transition(0.0, q, dt);
    let ca = Matrix3::new(1.0, dt, dt * dt / 2.0, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
    assert!((f - ca).abs().max() < 1e-15);
    let ca_noise = Matrix3::new(
        dt.powi(5) / 20.0,
        dt.powi(4) / 8.0,
        dt.powi(3) / 6.0,
        dt.powi(4) / 8.0,
        dt.powi(3) / 3.0,
        dt.powi(2) / 2.0,
        dt.powi(3) / 6.0,
        dt.powi(2) / 2.0,
        dt,
    ) * q;
    assert!((noise - ca_noise).abs().max() < 1e-15);
}

#[test]
fn jacobian_is_the_derivative_of_the_transition() {
    for theta in [1e-4, 0.5, TAU * TAU * 0.16, TAU * TAU * 3.0] {
        for dt in [0.05, 0.5, 1.5] {
            let (_, df, _) = axis_transition(theta, 1.0, dt);
            let h = 1e-6 * theta.max(1.0);
            let (f_plus, _, _) = axis_transition(theta + h, 1.0, dt);
            let (f_minus, _, _) = axis_transition(theta - h.min(theta), 1.0, dt);
            let numeric = (f_plus - f_minus) / (h + h.min(theta));
            assert!((df - numeric).abs().max() < 1e-6 * (1.0 + df.abs().max()), "theta {theta} dt {dt}");
        }
    }
}

/// The sinusoid `ORIGIN + amplitude sin(w t + phase)` per axis, with its velocity.
fn sway(t: Real, f_hz: Real) -> (Vector3<Real>, Vector3<Real>) {
    let w = TAU * f_hz;
    let amplitude = Vector3::new(0.06, 0.03, 0.05);
    let phase = Vector3::new(0.0, 0.7, 1.9);
    let origin = Vector3::new(0.5, 0.1, 1.0);
    let p = origin + amplitude.zip_map(&phase, |a, ph| a * (w * t + ph).sin());
    let v = amplitude.zip_map(&phase, |a, ph| a * w * (w * t + ph).cos());
    (p, v)
}

fn config(bank: ImmConfig) -> PositionTrackerConfig {
    let mut c = PositionTrackerConfig::new(MotionModel::Imm, SIGMA_M, bank.modes()[0].process_noise);
    c.imm = bank;
    c.initial_velocity_std_m_s = 0.5;
    c
}

#[test]
fn swaying_bank_learns_a_frequency_it_was_not_given() {
    // 0.63 Hz: no fixed frequency anywhere in the bank (the oscillator starts at 0.4 Hz).
    let f_hz = 0.63;
    let n_runs = trials(5);
    let (mut sum_swaying, mut sum_default, mut n) = (0.0, 0.0, 0);
    for run in 0..n_runs {
        let mut rng = Rng::new(100 + run as u64);
        let mut swaying = PositionTracker::new(config(ImmConfig::hand_held_swaying(1e-5))).expect("config");
        let mut default = PositionTracker::new(config(ImmConfig::hand_held(1e-5))).expect("config");
        for t in vision_times(10.0, 0.1, &mut rng) {
            let z = sway(t, f_hz).0 + rng.normal3() * SIGMA_M;
            swaying.update(t, &z).expect("ok");
            default.update(t, &z).expect("ok");
            if t > 3.0 {
                sum_swaying += (swaying.predict(t).expect("ok").position_m - sway(t, f_hz).0).norm_squared();
                sum_default += (default.predict(t).expect("ok").position_m - sway(t, f_hz).0).norm_squared();
                n += 3;
            }
        }
        let t_end = swaying.last_accepted_s().expect("tracking");
        let f_est = swaying.oscillator_frequency_hz(t_end).expect("ok").expect("an oscillator mode");
        assert!((f_est / f_hz - 1.0).abs() < 0.02, "run {run}: {f_est} Hz");
        assert_eq!(default.oscillator_frequency_hz(t_end).expect("ok"), None);
    }
    let rmse_swaying = (sum_swaying / n as Real).sqrt() / SIGMA_M;
    let rmse_default = (sum_default / n as Real).sqrt() / SIGMA_M;
    println!("0.63 Hz sway after 3 s: RMSE / noise {rmse_swaying:.3} (default bank {rmse_default:.3})");
    assert!(rmse_swaying < 0.5 && rmse_swaying < 0.5 * rmse_default);
}

/// NEES of `[p; v]` at every step of every run, for truth drawn from the oscillator's own model
/// (integrated at 1 ms, independently of the filter): white jerk of density `q` and a random
/// walk of `theta`, with the initial state and `theta` drawn from the filter's prior.
fn own_model_nees(n_runs: usize, q: Real, seed: u64) -> Vec<Vec<Real>> {
    let mode = ImmMode { model: MotionModel::Oscillator, process_noise: q, mean_sojourn_s: 10.0 };
    // Two identical oscillator modes: mixing them changes nothing, so this is the oscillator
    // filter alone.
    let mut cfg = config(ImmConfig::new(&[mode, mode]).expect("bank"));
    cfg.initial_velocity_std_m_s = 0.1;
    cfg.initial_acceleration_std_m_s2 = 0.3;
    cfg.gate_probability = 1.0;
    cfg.lost_after_s = 100.0;
    let theta0 = (TAU * INITIAL_FREQUENCY_HZ).powi(2);
    let theta_max = (TAU * MAX_FREQUENCY_HZ).powi(2);
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for _ in 0..n_runs {
        let mut theta = loop {
            let draw = theta0 + theta0 * rng.normal();
            if draw > 0.0 && draw < theta_max {
                break draw;
            }
        };
        let mut p = Vector3::new(0.5, 0.1, 1.0);
        let mut v = rng.normal3() * cfg.initial_velocity_std_m_s;
        let mut a = rng.normal3() * cfg.initial_acceleration_std_m_s2;
        let mut tracker = PositionTracker::new(cfg).expect("config");
        let mut t = 0.0;
        let mut run = Vec::new();
        for t_next in vision_times(5.0, 0.1, &mut rng) {
            while t < t_next - 1e-12 {
                let h = (t_next - t).min(1e-3);
                // Semi-implicit Euler on the oscillation, which keeps its energy over many steps.
                a += -theta * v * h + rng.normal3() * (q * h).sqrt();
                v += a * h;
                p += v * h;
                theta = (theta + rng.normal() * (THETA_RANDOM_WALK * h).sqrt()).clamp(0.0, theta_max);
                t += h;
            }
            tracker.update(t_next, &(p + rng.normal3() * SIGMA_M)).expect("ok");
            let est = tracker.predict(t_next).expect("ok");
            let mut e = [0.0; 6];
            for k in 0..3 {
                e[k] = p[k] - est.position_m[k];
                e[3 + k] = v[k] - est.velocity_m_s[k];
            }
            run.push(nees(&e, &block(&est.covariance, 6)));
        }
        out.push(run);
    }
    out
}

#[test]
fn oscillator_nees_is_consistent_on_its_own_model() {
    let n_runs = trials(10).max(10) * 10;
    let runs = own_model_nees(n_runs, 0.05, 17);
    let all: Vec<Real> = runs.iter().flatten().copied().collect();
    let mean = all.iter().sum::<Real>() / all.len() as Real;
    // From 1 s on (the extended filter's frequency has settled): the mean NEES is near its 6
    // degrees of freedom, and large values are about as rare as for a chi-square(6).
    let settled: Vec<Real> = runs.iter().flat_map(|r| r[18..].iter().copied()).collect();
    let settled_mean = settled.iter().sum::<Real>() / settled.len() as Real;
    let beyond = settled.iter().filter(|&&x| x > chi2_quantile_approx(0.995, 6.0)).count() as Real
        / settled.len() as Real;
    println!(
        "oscillator NEES: mean {mean:.2}, from 1 s {settled_mean:.2}, beyond the 99.5 % quantile {beyond:.4}"
    );
    assert!((settled_mean / 6.0 - 1.0).abs() < 0.15, "{settled_mean}");
    assert!(beyond < 0.02, "{beyond}");
    assert!(mean < 1.2 * 6.0, "{mean}");
}

#[test]
fn oscillator_is_an_imm_mode_and_banks_have_two_to_four_modes() {
    let single = PositionTrackerConfig::new(MotionModel::Oscillator, SIGMA_M, 1e-5);
    assert!(matches!(
        PositionTracker::new(single),
        Err(TrackingError::UnsupportedModel { name: "model", .. })
    ));
    let pose = PoseTrackerConfig::new(single, 0.02, 0.1);
    assert!(matches!(PoseTracker::new(pose), Err(TrackingError::UnsupportedModel { name: "model", .. })));
    let mode = ImmMode { model: MotionModel::Oscillator, process_noise: 1e-5, mean_sojourn_s: 1.0 };
    assert!(ImmConfig::new(&[mode; 4]).is_ok());
    assert!(matches!(
        ImmConfig::new(&[mode; 5]),
        Err(TrackingError::OutOfRange { name: "imm_modes", value, .. }) if value == 5.0
    ));
    let swaying = ImmConfig::hand_held_swaying(2e-5);
    let default = ImmConfig::hand_held(2e-5);
    assert_eq!(swaying.modes().len(), 4);
    assert_eq!(swaying.modes()[..2], default.modes()[..2]);
    assert_eq!(swaying.modes()[3], default.modes()[2]);
    assert_eq!(swaying.modes()[2].model, MotionModel::Oscillator);
}
