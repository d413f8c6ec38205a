//! Shared helpers of the integration tests: a seeded generator and random configurations.
#![allow(dead_code)]

use lissom_kinematics::RobotModel;

pub use lissom_test_support::Rng;

/// A uniform random configuration inside the position limits (with `margin` rad inside).
pub fn random_q(model: &RobotModel, rng: &mut Rng, margin: f64) -> Vec<f64> {
    model
        .joints()
        .iter()
        .map(|j| {
            let lo = j.limits.position_min_rad.max(-std::f64::consts::PI) + margin;
            let hi = j.limits.position_max_rad.min(std::f64::consts::PI) - margin;
            rng.uniform(lo, hi)
        })
        .collect()
}

/// Trials from `LISSOM_KIN_TRIALS` (default `default`).
pub fn trials(default: usize) -> usize {
    std::env::var("LISSOM_KIN_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}
