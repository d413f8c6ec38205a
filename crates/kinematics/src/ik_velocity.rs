//! Velocity-level inverse kinematics for the control cycle, with singularity damping.
//!
//! `qdot = J^T (J J^T + lambda^2 I)^-1 v`, with the damping of Chiaverini et al. (1994):
//! `lambda^2 = (1 - (sigma_min / epsilon)^2) lambda_max^2` when the smallest singular value
//! `sigma_min` of `J` drops below `epsilon`, and zero otherwise, so that away from
//! singularities the result is the exact minimum-norm solution. Accelerations use the same
//! inverse on `a - Jdot qdot`. Optionally, a null-space velocity pulls the joints toward the
//! middle of their ranges.

use lissom_math::Real;
use nalgebra::{Matrix6, SymmetricEigen, Vector6};

use crate::check::{check_finite, check_vector};
use crate::error::InputError;
use crate::jacobian::Jacobian;
use crate::manipulability::jjt;
use crate::model::RobotModel;

/// Settings of [`VelocityIk`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityIkConfig {
    /// Smallest singular value below which damping starts (`epsilon`) [m/rad].
    pub singular_value_threshold: Real,
    /// Damping at the singularity (`lambda_max`).
    pub damping_max: Real,
    /// Gain of the null-space velocity toward the joint-range middles [1/s]; 0 disables it.
    pub joint_centering_gain_per_s: Real,
}

impl Default for VelocityIkConfig {
    fn default() -> Self {
        Self { singular_value_threshold: 0.05, damping_max: 0.05, joint_centering_gain_per_s: 0.0 }
    }
}

/// Conditioning information of one velocity-IK call, for the controller to watch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityIkReport {
    /// Yoshikawa manipulability `sqrt(det(J J^T))`.
    pub manipulability: Real,
    /// Smallest singular value of `J`.
    pub min_singular_value: Real,
    /// Damping `lambda` that was applied (0 away from singularities).
    pub damping: Real,
}

/// The velocity-IK solver and its Jacobian buffer.
#[derive(Debug, Clone)]
pub struct VelocityIk {
    /// Settings, read at every call.
    pub config: VelocityIkConfig,
    jacobian: Jacobian,
}

impl VelocityIk {
    /// A solver for models of `dofs` joints.
    pub fn new(dofs: usize, config: VelocityIkConfig) -> Self {
        Self { config, jacobian: Jacobian::zeros(dofs) }
    }

    /// Joint velocities for the flange twist `twist` (linear velocity of the flange origin,
    /// then angular velocity, base frame) at `q`, written to `qdot_out`.
    ///
    /// # Errors
    /// [`InputError`] for wrong lengths or non-finite values.
    pub fn joint_velocity(
        &mut self,
        model: &RobotModel,
        q: &[Real],
        twist: &Vector6<Real>,
        qdot_out: &mut [Real],
    ) -> Result<VelocityIkReport, InputError> {
        check_finite("twist", twist.as_slice())?;
        self.prepare(model, q, qdot_out.len())?;
        let (inverse, report) = self.damped_inverse();
        let y = inverse * twist;
        self.apply_transpose(&y, qdot_out);
        if self.config.joint_centering_gain_per_s > 0.0 {
            self.add_centering(model, q, &inverse, qdot_out);
        }
        Ok(report)
    }

    /// Joint accelerations for the flange acceleration `acceleration` (classical linear
    /// acceleration of the flange origin, then angular, base frame) at `(q, qdot)`:
    /// `qddot = J^#(a - Jdot qdot)`, written to `qddot_out`.
    ///
    /// # Errors
    /// [`InputError`] for wrong lengths or non-finite values.
    pub fn joint_acceleration(
        &mut self,
        model: &RobotModel,
        q: &[Real],
        qdot: &[Real],
        acceleration: &Vector6<Real>,
        qddot_out: &mut [Real],
    ) -> Result<VelocityIkReport, InputError> {
        check_finite("acceleration", acceleration.as_slice())?;
        let bias = model.jdot_qdot(q, qdot)?;
        self.prepare(model, q, qddot_out.len())?;
        let (inverse, report) = self.damped_inverse();
        let y = inverse * (acceleration - bias);
        self.apply_transpose(&y, qddot_out);
        Ok(report)
    }

    /// Manipulability at `q` (uses the solver's Jacobian buffer).
    ///
    /// # Errors
    /// [`InputError`] for a bad `q`.
    pub fn manipulability(&mut self, model: &RobotModel, q: &[Real]) -> Result<Real, InputError> {
        self.prepare(model, q, model.dofs())?;
        Ok(crate::manipulability::manipulability(&self.jacobian))
    }

    fn prepare(&mut self, model: &RobotModel, q: &[Real], out_len: usize) -> Result<(), InputError> {
        let n = model.dofs();
        check_vector("q", q, n)?;
        if out_len != n {
            return Err(InputError::WrongLength { argument: "output", expected: n, actual: out_len });
        }
        if self.jacobian.ncols() != n {
            return Err(InputError::WrongLength {
                argument: "model dofs",
                expected: self.jacobian.ncols(),
                actual: n,
            });
        }
        model.jacobian(q, &mut self.jacobian)?;
        Ok(())
    }

    /// `(J J^T + lambda^2 I)^-1` and the conditioning report.
    fn damped_inverse(&self) -> (Matrix6<Real>, VelocityIkReport) {
        let a = jjt(&self.jacobian);
        let eigen = SymmetricEigen::new(a);
        let min_eigenvalue = eigen.eigenvalues.min().max(0.0);
        let min_singular_value = min_eigenvalue.sqrt();
        let manipulability = eigen.eigenvalues.iter().map(|&e| e.max(0.0)).product::<Real>().sqrt();
        let eps = self.config.singular_value_threshold;
        let damping_sq = if min_singular_value < eps {
            (1.0 - (min_singular_value / eps).powi(2)) * self.config.damping_max.powi(2)
        } else {
            0.0
        };
        // Invert through the eigen decomposition: 1 / (e + lambda^2) per eigenvalue. A zero
        // eigenvalue with zero damping (only if damping_max = 0) gives zero, not infinity.
        let inv_diag = eigen.eigenvalues.map(|e| {
            let d = e.max(0.0) + damping_sq;
            if d > 1e-300 {
                1.0 / d
            } else {
                0.0
            }
        });
        let v = eigen.eigenvectors;
        let inverse = v * Matrix6::from_diagonal(&inv_diag) * v.transpose();
        (inverse, VelocityIkReport { manipulability, min_singular_value, damping: damping_sq.sqrt() })
    }

    /// Adds `(I - J^# J) z` with `z_i = k (middle_i - q_i)` to `out`.
    fn add_centering(&self, model: &RobotModel, q: &[Real], inverse: &Matrix6<Real>, out: &mut [Real]) {
        let gain = self.config.joint_centering_gain_per_s;
        let z = |i: usize| -> Real {
            model.joints().get(i).map_or(0.0, |joint| {
                let (lo, hi) = (joint.limits.position_min_rad, joint.limits.position_max_rad);
                if lo.is_finite() && hi.is_finite() {
                    gain * (0.5 * (lo + hi) - q[i])
                } else {
                    0.0
                }
            })
        };
        let mut jz = Vector6::zeros();
        for i in 0..out.len() {
            jz += self.jacobian.fixed_view::<6, 1>(0, i) * z(i);
        }
        let y = inverse * jz;
        for (i, o) in out.iter_mut().enumerate() {
            *o += z(i) - self.jacobian.fixed_view::<6, 1>(0, i).dot(&y);
        }
    }

    fn apply_transpose(&self, y: &Vector6<Real>, out: &mut [Real]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.jacobian.fixed_view::<6, 1>(0, i).dot(y);
        }
    }
}
