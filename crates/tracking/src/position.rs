//! The position filter: a linear Kalman filter on `[p; v; a]` (9 states, x/y/z interleaved by
//! derivative order) with a constant-velocity or constant-acceleration model.
//!
//! Process noise is continuous white noise on the highest modelled derivative, with power
//! spectral density `q` per axis: on the acceleration for constant velocity (`q` in m^2/s^3),
//! on the jerk for constant acceleration (`q` in m^2/s^5). The discrete transition and noise
//! are the exact integrals for any `dt`: for a chain of `n` integrators driven by white noise,
//! `F[i][j] = dt^(j-i) / (j-i)!` and
//! `Q[i][j] = q dt^(2n-1-i-j) / ((2n-1-i-j) (n-1-i)! (n-1-j)!)`.
//!
//! The constant-velocity model uses the same 9-state layout with the acceleration pinned at
//! zero: its rows and columns in `F`, `Q` and `P` are zero and stay exactly zero through every
//! update (the gain rows are `P_ap H^T S^-1 = 0`), so one code path serves both models.
//!
//! Updates use the Joseph form and re-symmetrize, so the covariance stays symmetric positive
//! semi-definite under round-off.
use crate::error::TrackingError;
use crate::MotionModel;
use lissom_math::Real;
use nalgebra::{Cholesky, SMatrix, SVector, Vector3};

/// The state vector `[p; v; a]`.
pub type State9 = SVector<Real, 9>;
/// The state covariance.
pub type Cov9 = SMatrix<Real, 9, 9>;
type Mat3 = nalgebra::Matrix3<Real>;

/// A position measurement: where the object was seen, when, and how sure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionMeasurement {
    /// Capture time (s), on the same clock as every other time given to the tracker.
    pub t_s: Real,
    /// Measured position (m).
    pub position_m: Vector3<Real>,
    /// Measurement noise covariance (m^2).
    pub covariance_m2: Mat3,
}

/// Filter state at one time: mean and covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PositionState {
    pub t_s: Real,
    pub x: State9,
    pub p: Cov9,
    pub model: MotionModel,
    /// Process noise spectral density (m^2/s^3 or m^2/s^5).
    pub q: Real,
}

fn factorial(n: usize) -> Real {
    (1..=n).fold(1.0, |acc, k| acc * k as Real)
}

/// The exact discrete transition and process noise for `dt >= 0`.
pub(crate) fn transition(model: MotionModel, q: Real, dt: Real) -> (Cov9, Cov9) {
    let n = model.order();
    let mut f = Cov9::zeros();
    let mut noise = Cov9::zeros();
    for i in 0..n {
        for j in 0..n {
            let fij = if j >= i { dt.powi((j - i) as i32) / factorial(j - i) } else { 0.0 };
            let power = 2 * n - 1 - i - j;
            let qij =
                q * dt.powi(power as i32) / (power as Real * factorial(n - 1 - i) * factorial(n - 1 - j));
            for k in 0..3 {
                f[(3 * i + k, 3 * j + k)] = fij;
                noise[(3 * i + k, 3 * j + k)] = qij;
            }
        }
    }
    (f, noise)
}

/// An innovation: its value, the Cholesky factor of its covariance, and its squared
/// Mahalanobis distance.
pub(crate) struct Innovation {
    pub y: Vector3<Real>,
    pub chol: Cholesky<Real, nalgebra::Const<3>>,
    pub mahalanobis2: Real,
}

impl Innovation {
    /// The innovation of measurement `m` against a state `x` (covariance `p`) whose first three
    /// entries are the measured position; `what` names the filter in the error.
    pub fn of<const N: usize>(
        x: &SVector<Real, N>,
        p: &SMatrix<Real, N, N>,
        m: &PositionMeasurement,
        what: &'static str,
    ) -> Result<Self, TrackingError> {
        let y = m.position_m - x.fixed_rows::<3>(0);
        let s = p.fixed_view::<3, 3>(0, 0) + m.covariance_m2;
        let chol = Cholesky::new(s).ok_or(TrackingError::Numerical { what })?;
        let mahalanobis2 = y.dot(&chol.solve(&y));
        Ok(Self { y, chol, mahalanobis2 })
    }

    /// The Joseph-form correction of that state (measurement covariance `r`): `x + K y` and
    /// `(I - K H) P (I - K H)^T + K R K^T`, re-symmetrized, with `K = P H^T S^-1` and `H`
    /// selecting the first three entries.
    pub fn correct<const N: usize>(
        &self,
        x: &SVector<Real, N>,
        p: &SMatrix<Real, N, N>,
        r: &Mat3,
    ) -> (SVector<Real, N>, SMatrix<Real, N, N>) {
        let pht: SMatrix<Real, N, 3> = p.fixed_columns::<3>(0).into_owned();
        let k: SMatrix<Real, N, 3> = self.chol.solve(&pht.transpose()).transpose();
        let mut kh = SMatrix::<Real, N, N>::zeros();
        kh.fixed_columns_mut::<3>(0).copy_from(&k);
        let i_kh = SMatrix::<Real, N, N>::identity() - kh;
        let p = i_kh * p * i_kh.transpose() + k * r * k.transpose();
        (x + k * self.y, (p + p.transpose()) * 0.5)
    }
}

/// Result of a correction: the corrected state (when accepted) and the squared Mahalanobis
/// distance of the innovation.
pub(crate) struct Correction<S> {
    pub state: Option<S>,
    pub mahalanobis2: Real,
}

impl PositionState {
    /// The state right after a first measurement: position from it, velocity and acceleration
    /// zero with the given standard deviations.
    pub fn initial(
        m: &PositionMeasurement,
        model: MotionModel,
        q: Real,
        velocity_std_m_s: Real,
        acceleration_std_m_s2: Real,
    ) -> Self {
        let mut x = State9::zeros();
        let mut p = Cov9::zeros();
        x.fixed_rows_mut::<3>(0).copy_from(&m.position_m);
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&m.covariance_m2);
        for k in 3..6 {
            p[(k, k)] = velocity_std_m_s * velocity_std_m_s;
        }
        if model == MotionModel::ConstantAcceleration {
            for k in 6..9 {
                p[(k, k)] = acceleration_std_m_s2 * acceleration_std_m_s2;
            }
        }
        Self { t_s: m.t_s, x, p, model, q }
    }

    /// The state predicted to `t_s` (>= own time; earlier times return the state unchanged,
    /// which callers prevent).
    pub fn predicted(&self, t_s: Real) -> Self {
        let dt = t_s - self.t_s;
        if dt <= 0.0 {
            return *self;
        }
        let (f, noise) = transition(self.model, self.q, dt);
        let p = f * self.p * f.transpose() + noise;
        Self { t_s, x: f * self.x, p: (p + p.transpose()) * 0.5, ..*self }
    }

    /// Innovation, its covariance's Cholesky factor, and the squared Mahalanobis distance.
    pub fn innovation(&self, m: &PositionMeasurement) -> Result<Innovation, TrackingError> {
        Innovation::of(&self.x, &self.p, m, "position innovation covariance is not positive definite")
    }

    /// The state corrected by `m` (taken at the state's own time) unless the squared
    /// Mahalanobis distance exceeds `gate2`.
    pub fn corrected(&self, m: &PositionMeasurement, gate2: Real) -> Result<Correction<Self>, TrackingError> {
        let innovation = self.innovation(m)?;
        let mahalanobis2 = innovation.mahalanobis2;
        if mahalanobis2 > gate2 {
            return Ok(Correction { state: None, mahalanobis2 });
        }
        Ok(Correction { state: Some(self.apply(&innovation, &m.covariance_m2)), mahalanobis2 })
    }

    pub fn apply(&self, innovation: &Innovation, r: &Mat3) -> Self {
        let (x, p) = innovation.correct(&self.x, &self.p, r);
        Self { x, p, ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transition_matches_closed_forms() {
        let dt = 0.37;
        let q = 2.5;
        let (f, noise) = transition(MotionModel::ConstantVelocity, q, dt);
        assert_eq!(f[(0, 3)], dt);
        assert_eq!(f[(0, 6)], 0.0);
        assert!((noise[(0, 0)] - q * dt.powi(3) / 3.0).abs() < 1e-15);
        assert!((noise[(0, 3)] - q * dt.powi(2) / 2.0).abs() < 1e-15);
        assert!((noise[(3, 3)] - q * dt).abs() < 1e-15);
        assert_eq!(noise[(6, 6)], 0.0);
        let (f, noise) = transition(MotionModel::ConstantAcceleration, q, dt);
        assert!((f[(1, 7)] - dt * dt / 2.0).abs() < 1e-15);
        assert!((noise[(2, 2)] - q * dt.powi(5) / 20.0).abs() < 1e-15);
        assert!((noise[(2, 5)] - q * dt.powi(4) / 8.0).abs() < 1e-15);
        assert!((noise[(2, 8)] - q * dt.powi(3) / 6.0).abs() < 1e-15);
        assert!((noise[(8, 8)] - q * dt).abs() < 1e-15);
        // Exact discretization composes: two half steps equal one full step.
        let (f_half, q_half) = transition(MotionModel::ConstantAcceleration, q, dt / 2.0);
        let two_halves = f_half * q_half * f_half.transpose() + q_half;
        assert!((two_halves - noise).abs().max() < 1e-15);
        assert!((f_half * f_half - f).abs().max() < 1e-15);
    }
}
