//! The orientation filter: an error-state Kalman filter on SO(3) with a constant angular
//! velocity model.
//!
//! The estimate is a rotation `R` (parent_from_object) and an angular velocity `w` expressed
//! in the parent frame. The error is a rotation vector applied on the left,
//! `R_true = exp(e) * R`, plus `w_true = w + dw`; the filter keeps the 6x6 covariance of
//! `[e; dw]`. Between measurements the object turns about a fixed parent-frame axis,
//! `R(t + dt) = exp(w dt) * R(t)`, and the error propagates with
//!
//! ```text
//! Phi = [ exp(w dt)   J_l(w dt) dt ]
//!       [ 0           I            ]
//! ```
//!
//! (first order in the error, exact in `w dt`). The angular velocity is driven by white
//! angular acceleration of spectral density `q` (rad^2/s^3); its noise is the integral of
//! `Phi(tau) G q G^T Phi(tau)^T` over the step, computed by 3-point Gauss-Legendre quadrature
//! (exact when `w = 0`, otherwise to order `(|w| dt)^6`).
//!
//! A measured rotation `Z = exp(v) R_true` gives the innovation `log(Z R^T) ~= e + v`. After a
//! correction `[d; dw]` the estimate moves to `exp(d) R`, and the error covariance is carried
//! to the new linearization point with `J_l(d)` (the reset step of an error-state filter),
//! which keeps the filter consistent for large corrections.
use crate::error::TrackingError;
use crate::position::Innovation;
use lissom_frames::{so3, Rotation};
use lissom_math::Real;
use nalgebra::{Cholesky, Matrix3, SMatrix, Vector3};

type Cov6 = SMatrix<Real, 6, 6>;
type Mat3 = Matrix3<Real>;

/// An orientation measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrientationMeasurement {
    /// Capture time (s).
    pub t_s: Real,
    /// Measured rotation parent_from_object.
    pub rotation: Rotation,
    /// Covariance of the measurement's left error rotation vector (rad^2).
    pub covariance_rad2: Mat3,
}

/// Orientation filter state at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OrientationState {
    pub t_s: Real,
    pub rotation: Rotation,
    pub angular_velocity_rad_s: Vector3<Real>,
    /// Covariance of `[e; dw]`.
    pub p: Cov6,
    /// Angular-acceleration spectral density (rad^2/s^3).
    pub q: Real,
}

/// Nodes and weights of 3-point Gauss-Legendre quadrature on [0, 1].
const GAUSS_NODES: [Real; 3] = [0.5 - 0.387_298_334_620_741_7, 0.5, 0.5 + 0.387_298_334_620_741_7];
const GAUSS_WEIGHTS: [Real; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];

impl OrientationState {
    pub fn initial(m: &OrientationMeasurement, q: Real, angular_velocity_std_rad_s: Real) -> Self {
        let mut p = Cov6::zeros();
        p.fixed_view_mut::<3, 3>(0, 0).copy_from(&m.covariance_rad2);
        for k in 3..6 {
            p[(k, k)] = angular_velocity_std_rad_s * angular_velocity_std_rad_s;
        }
        Self { t_s: m.t_s, rotation: m.rotation, angular_velocity_rad_s: Vector3::zeros(), p, q }
    }

    pub fn predicted(&self, t_s: Real) -> Self {
        let dt = t_s - self.t_s;
        if dt <= 0.0 {
            return *self;
        }
        let w = self.angular_velocity_rad_s;
        let turn = so3::exp(&(w * dt));
        let mut phi = Cov6::identity();
        phi.fixed_view_mut::<3, 3>(0, 0).copy_from(turn.to_rotation_matrix().matrix());
        phi.fixed_view_mut::<3, 3>(0, 3).copy_from(&(so3::left_jacobian(&(w * dt)) * dt));
        // Q = q * integral over tau in [0, dt] of [A A^T, A; A^T, I], A = J_l(w tau) tau.
        let mut q_ee = Mat3::zeros();
        let mut q_ew = Mat3::zeros();
        for (node, weight) in GAUSS_NODES.iter().zip(GAUSS_WEIGHTS) {
            let tau = node * dt;
            let a = so3::left_jacobian(&(w * tau)) * tau;
            q_ee += a * a.transpose() * weight;
            q_ew += a * weight;
        }
        let scale = self.q * dt;
        let mut noise = Cov6::zeros();
        noise.fixed_view_mut::<3, 3>(0, 0).copy_from(&(q_ee * scale));
        noise.fixed_view_mut::<3, 3>(0, 3).copy_from(&(q_ew * scale));
        noise.fixed_view_mut::<3, 3>(3, 0).copy_from(&(q_ew.transpose() * scale));
        noise.fixed_view_mut::<3, 3>(3, 3).copy_from(&(Mat3::identity() * scale));
        let p = phi * self.p * phi.transpose() + noise;
        Self { t_s, rotation: turn * self.rotation, p: (p + p.transpose()) * 0.5, ..*self }
    }

    pub fn innovation(&self, m: &OrientationMeasurement) -> Result<Innovation, TrackingError> {
        let y = so3::log(&(m.rotation * self.rotation.inverse()));
        let s = self.p.fixed_view::<3, 3>(0, 0) + m.covariance_rad2;
        let chol = Cholesky::new(s).ok_or(TrackingError::Numerical {
            what: "orientation innovation covariance is not positive definite",
        })?;
        let mahalanobis2 = y.dot(&chol.solve(&y));
        Ok(Innovation { y, chol, mahalanobis2 })
    }

    pub fn apply(&self, innovation: &Innovation, r: &Mat3) -> Self {
        let Innovation { y, chol, .. } = innovation;
        let pht: SMatrix<Real, 6, 3> = self.p.fixed_columns::<3>(0).into_owned();
        let k: SMatrix<Real, 6, 3> = chol.solve(&pht.transpose()).transpose();
        let dx = k * y;
        let d = Vector3::new(dx[0], dx[1], dx[2]);
        let dw = Vector3::new(dx[3], dx[4], dx[5]);
        let mut kh = Cov6::zeros();
        kh.fixed_columns_mut::<3>(0).copy_from(&k);
        let i_kh = Cov6::identity() - kh;
        let p = i_kh * self.p * i_kh.transpose() + k * r * k.transpose();
        // Reset: the error about the new estimate exp(d) R is J_l(d) times the old one.
        let mut reset = Cov6::identity();
        reset.fixed_view_mut::<3, 3>(0, 0).copy_from(&so3::left_jacobian(&d));
        let p = reset * p * reset.transpose();
        Self {
            rotation: so3::exp(&d) * self.rotation,
            angular_velocity_rad_s: self.angular_velocity_rad_s + dw,
            p: (p + p.transpose()) * 0.5,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_integral_reduces_to_closed_form_at_rest() {
        let m = OrientationMeasurement {
            t_s: 0.0,
            rotation: Rotation::identity(),
            covariance_rad2: Mat3::identity() * 1e-4,
        };
        let s = OrientationState::initial(&m, 2.0, 0.0);
        let mut zero = s;
        zero.p = Cov6::zeros();
        let dt = 0.3;
        let p = zero.predicted(dt).p;
        assert!((p[(0, 0)] - 2.0 * dt.powi(3) / 3.0).abs() < 1e-14);
        assert!((p[(0, 3)] - 2.0 * dt.powi(2) / 2.0).abs() < 1e-14);
        assert!((p[(3, 3)] - 2.0 * dt).abs() < 1e-14);
    }

    #[test]
    fn constant_rotation_is_predicted_exactly() {
        let m = OrientationMeasurement {
            t_s: 0.0,
            rotation: so3::exp(&Vector3::new(0.3, 0.2, -0.1)),
            covariance_rad2: Mat3::identity() * 1e-4,
        };
        let mut s = OrientationState::initial(&m, 0.0, 1.0);
        let w = Vector3::new(0.5, -1.0, 2.0);
        s.angular_velocity_rad_s = w;
        let later = s.predicted(1.7);
        let expected = so3::exp(&(w * 1.7)) * m.rotation;
        assert!(later.rotation.angle_to(&expected) < 1e-12);
    }
}
