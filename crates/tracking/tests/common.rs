//! Seeded random numbers and truth simulation shared by the integration tests.
#![allow(dead_code, missing_docs)]

use lissom_frames::so3;
use lissom_tracking::Real;
use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};

/// SplitMix64 with Box-Muller normals: deterministic, no dependencies.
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
    pub fn uniform(&mut self) -> Real {
        (self.next_u64() >> 11) as Real / (1u64 << 53) as Real
    }
    pub fn normal(&mut self) -> Real {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    pub fn normal3(&mut self) -> Vector3<Real> {
        Vector3::new(self.normal(), self.normal(), self.normal())
    }
}

/// Number of Monte Carlo runs, from `LISSOM_TRACKING_TRIALS` (default `default`).
pub fn trials(default: usize) -> usize {
    std::env::var("LISSOM_TRACKING_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn factorial(n: usize) -> Real {
    (1..=n).fold(1.0, |a, k| a * k as Real)
}

/// One axis of a chain of `order` integrators driven by white noise of density `q`, stepped
/// exactly over `dt` (state `[p, v, (a)]`).
pub fn step_axis(state: &mut [Real], q: Real, dt: Real, rng: &mut Rng) {
    let n = state.len();
    let mut f = DMatrix::<Real>::zeros(n, n);
    let mut qm = DMatrix::<Real>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            if j >= i {
                f[(i, j)] = dt.powi((j - i) as i32) / factorial(j - i);
            }
            let power = 2 * n - 1 - i - j;
            qm[(i, j)] =
                q * dt.powi(power as i32) / (power as Real * factorial(n - 1 - i) * factorial(n - 1 - j));
        }
    }
    let x = nalgebra::DVector::from_column_slice(state);
    let mut next = &f * x;
    if q > 0.0 && dt > 0.0 {
        // Cholesky of Q; tiny jitter guards the nearly singular long-step case.
        let jitter = DMatrix::<Real>::identity(n, n) * (1e-30);
        if let Some(chol) = (qm + jitter).cholesky() {
            let z = nalgebra::DVector::from_fn(n, |_, _| rng.normal());
            next += chol.l() * z;
        }
    }
    state.copy_from_slice(next.as_slice());
}

/// Measurement times at a nominal 20 Hz with jitter and dropouts.
pub fn vision_times(duration_s: Real, dropout: Real, rng: &mut Rng) -> Vec<Real> {
    let mut times = Vec::new();
    let mut t = 0.0;
    while t < duration_s {
        if rng.uniform() >= dropout || times.is_empty() {
            times.push(t);
        }
        t += 0.05 + 0.01 * (rng.uniform() - 0.5);
    }
    times
}

/// A rotation perturbed on the left by a normal rotation vector of std `sigma_rad`.
pub fn noisy_rotation(r: &UnitQuaternion<Real>, sigma_rad: Real, rng: &mut Rng) -> UnitQuaternion<Real> {
    so3::exp(&(rng.normal3() * sigma_rad)) * r
}

/// Wilson-Hilferty approximation of the chi-square quantile (good for large dof).
pub fn chi2_quantile_approx(p: Real, dof: Real) -> Real {
    // Normal quantile by bisection on erf-free logistic-corrected CDF is overkill: use the
    // two values the tests need.
    let z = if (p - 0.995).abs() < 1e-9 {
        2.575_829_3
    } else if (p - 0.005).abs() < 1e-9 {
        -2.575_829_3
    } else if (p - 0.975).abs() < 1e-9 {
        1.959_964
    } else {
        -1.959_964
    };
    let c = 2.0 / (9.0 * dof);
    dof * (1.0 - c + z * c.sqrt()).powi(3)
}

pub fn nees(error: &[Real], covariance: &DMatrix<Real>) -> Real {
    let e = nalgebra::DVector::from_column_slice(error);
    match covariance.clone().cholesky() {
        Some(chol) => e.dot(&chol.solve(&e)),
        None => Real::INFINITY,
    }
}

pub fn block(m: &lissom_tracking::Cov9, n: usize) -> DMatrix<Real> {
    DMatrix::from_fn(n, n, |i, j| m[(i, j)])
}

pub fn iso(sigma: Real) -> Matrix3<Real> {
    Matrix3::identity() * sigma * sigma
}
