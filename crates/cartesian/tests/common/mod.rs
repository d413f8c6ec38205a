//! Seeded random poses and states, the default limits, and small helpers for the tests.
#![allow(dead_code, missing_docs)]

use lissom_cartesian::{CartesianLimits, CartesianState, Pose, Real, Vec3, Vec6};
use lissom_frames::so3;
use nalgebra::Translation3;

/// SplitMix64: deterministic, no dependencies.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }
    pub fn uniform(&mut self) -> Real {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as Real / (1u64 << 53) as Real
    }
    /// Uniform in `[-1, 1]`.
    pub fn signed(&mut self) -> Real {
        2.0 * self.uniform() - 1.0
    }
    pub fn vec3(&mut self, scale: Real) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed()) * scale
    }
    /// A random rotation vector with angle up to `max_angle`.
    pub fn rotation_vector(&mut self, max_angle: Real) -> Vec3 {
        loop {
            let v = self.vec3(1.0);
            if v.norm() > 1e-3 && v.norm() <= 1.0 {
                return v.normalize() * (max_angle * self.uniform());
            }
        }
    }
    pub fn pose(&mut self) -> Pose {
        let p = self.vec3(0.5);
        Pose::from_parts(Translation3::new(p.x, p.y, p.z), so3::exp(&self.rotation_vector(3.1)))
    }
}

/// Trials from `LISSOM_CARTESIAN_TRIALS` (default `default`).
pub fn trials(default: usize) -> usize {
    std::env::var("LISSOM_CARTESIAN_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

pub fn limits() -> CartesianLimits {
    CartesianLimits {
        max_linear_velocity_m_s: 0.5,
        max_linear_acceleration_m_s2: 2.0,
        max_linear_jerk_m_s3: 20.0,
        max_angular_velocity_rad_s: 1.5,
        max_angular_acceleration_rad_s2: 4.0,
        max_angular_jerk_rad_s3: 40.0,
    }
}

pub fn state(pose: Pose, twist: Vec6, acceleration: Vec6) -> CartesianState {
    CartesianState { base_from_tool: pose, twist_in_base: twist, acceleration_in_base: acceleration }
}

/// A random state whose velocity and acceleration components are inside the per-axis cube the
/// online generator uses (`limit / sqrt 3`): up to 80 % of it for velocity, 40 % for acceleration.
pub fn random_state_in_cube(rng: &mut Rng, l: &CartesianLimits) -> CartesianState {
    let k = 1.0 / (3.0 as Real).sqrt();
    let v = rng.vec3(0.8 * k * l.max_linear_velocity_m_s);
    let w = rng.vec3(0.8 * k * l.max_angular_velocity_rad_s);
    let a = rng.vec3(0.4 * k * l.max_linear_acceleration_m_s2);
    let alpha = rng.vec3(0.4 * k * l.max_angular_acceleration_rad_s2);
    state(
        rng.pose(),
        Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        Vec6::new(a.x, a.y, a.z, alpha.x, alpha.y, alpha.z),
    )
}

/// A random state inside the limits: speed up to 80 %, acceleration up to 50 % of them.
pub fn random_moving_state(rng: &mut Rng, l: &CartesianLimits) -> CartesianState {
    let v = rng.vec3(1.0).normalize() * (0.8 * l.max_linear_velocity_m_s * rng.uniform());
    let w = rng.vec3(1.0).normalize() * (0.8 * l.max_angular_velocity_rad_s * rng.uniform());
    let a = rng.vec3(1.0).normalize() * (0.5 * l.max_linear_acceleration_m_s2 * rng.uniform());
    let alpha = rng.vec3(1.0).normalize() * (0.5 * l.max_angular_acceleration_rad_s2 * rng.uniform());
    state(
        rng.pose(),
        Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        Vec6::new(a.x, a.y, a.z, alpha.x, alpha.y, alpha.z),
    )
}

pub fn linear(v: &Vec6) -> Vec3 {
    Vec3::new(v[0], v[1], v[2])
}

pub fn angular(v: &Vec6) -> Vec3 {
    Vec3::new(v[3], v[4], v[5])
}

/// Position error [m] and rotation angle error [rad] between two poses.
pub fn pose_error(a: &Pose, b: &Pose) -> (Real, Real) {
    ((a.translation.vector - b.translation.vector).norm(), so3::angle_between(&a.rotation, &b.rotation))
}

/// Largest ratio of each limited quantity to its limit seen so far.
#[derive(Default, Debug, Clone, Copy)]
pub struct Peaks {
    pub v: Real,
    pub a: Real,
    pub j: Real,
    pub w: Real,
    pub alpha: Real,
    pub zeta: Real,
}

impl Peaks {
    /// Record a state and, when `previous` is given `dt` earlier, the jerk between them.
    pub fn record(
        &mut self,
        l: &CartesianLimits,
        s: &CartesianState,
        previous: Option<(&CartesianState, Real)>,
    ) {
        self.v = self.v.max(linear(&s.twist_in_base).norm() / l.max_linear_velocity_m_s);
        self.w = self.w.max(angular(&s.twist_in_base).norm() / l.max_angular_velocity_rad_s);
        self.a = self.a.max(linear(&s.acceleration_in_base).norm() / l.max_linear_acceleration_m_s2);
        self.alpha =
            self.alpha.max(angular(&s.acceleration_in_base).norm() / l.max_angular_acceleration_rad_s2);
        if let Some((p, dt)) = previous {
            let d = (s.acceleration_in_base - p.acceleration_in_base) / dt;
            self.j = self.j.max(linear(&d).norm() / l.max_linear_jerk_m_s3);
            self.zeta = self.zeta.max(angular(&d).norm() / l.max_angular_jerk_rad_s3);
        }
    }
    pub fn max(&self) -> Real {
        self.v.max(self.a).max(self.j).max(self.w).max(self.alpha).max(self.zeta)
    }
}
