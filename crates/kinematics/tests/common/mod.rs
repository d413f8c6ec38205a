//! Shared helpers of the integration tests: a seeded generator and random configurations.
#![allow(dead_code)]

use lissom_kinematics::RobotModel;

/// SplitMix64: small, seeded, good enough for test inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }
}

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
