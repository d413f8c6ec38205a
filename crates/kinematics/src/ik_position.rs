//! Position-level inverse kinematics: Levenberg–Marquardt with adaptive damping, joint-limit
//! clamping, and a null-space motion away from joint limits and singularities.
//!
//! Each iteration solves `dq = J^T (J J^T + lambda I)^-1 e` with `e` the pose error
//! ([`crate::pose_error`]) and `lambda = |e|^2 / 2 + bias` (Sugihara 2011: the error term
//! makes far targets safe, the bias shrinks on success so the last steps are Newton steps).
//! A step that does not lower the error is rejected and retried with ten times the bias.
//! While the error is large, the redundancy adds `(I - J^+ J) z`, with `z` the gradient of a
//! joint-centering cost and of the log manipulability; near the target it is switched off so
//! the final steps converge quadratically. `q` is clamped to the limits after every step.
//!
//! A failed run is retried from the seed without the null-space motion (and then with short
//! steps): near joint limits the centering motion can hold the solver in a local minimum.
//! Success is declared only after the final pose is checked against the tolerances.

use lissom_math::Real;
use nalgebra::{Matrix6, Vector6};

use crate::check::{check_pose, check_vector};
use crate::error::{IkError, InputError};
use crate::jacobian::Jacobian;
use crate::manipulability::{jjt, log_manipulability_gradient};
use crate::model::{Pose, RobotModel, MAX_DOFS};
use crate::pose_error::pose_error;

/// Settings of [`PositionIk`]. The defaults suit arms of about 1 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkConfig {
    /// Largest position error accepted as success [m].
    pub position_tolerance_m: Real,
    /// Largest rotation error accepted as success [rad].
    pub rotation_tolerance_rad: Real,
    /// Largest number of pose evaluations (accepted plus rejected steps).
    pub max_iterations: usize,
    /// Bias of the damping at the start [m^2].
    pub initial_bias: Real,
    /// Smallest bias (limits the condition number of the last steps).
    pub min_bias: Real,
    /// Bias past which the solver gives up as stalled.
    pub max_bias: Real,
    /// Largest change of one joint in one step [rad].
    pub max_step_rad: Real,
    /// Gain of the null-space motion toward the middle of the joint ranges.
    pub joint_centering_gain: Real,
    /// Gain of the null-space motion up the log-manipulability gradient.
    pub manipulability_gain: Real,
    /// Error norm below which the null-space motion is off.
    pub null_space_off_below: Real,
    /// Runs before giving up (1 to 3): a failed run is retried from the seed without the
    /// null-space motion, then also with steps of at most 0.1 rad.
    pub attempts: usize,
}

impl Default for IkConfig {
    fn default() -> Self {
        Self {
            position_tolerance_m: 1e-6,
            rotation_tolerance_rad: 1e-5,
            max_iterations: 200,
            initial_bias: 1e-3,
            min_bias: 1e-12,
            max_bias: 1e4,
            max_step_rad: 0.5,
            joint_centering_gain: 0.1,
            manipulability_gain: 0.005,
            null_space_off_below: 1e-3,
            attempts: 3,
        }
    }
}

/// What a successful solve did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkReport {
    /// Pose evaluations used.
    pub iterations: usize,
    /// Final position error [m].
    pub position_error_m: Real,
    /// Final rotation error [rad].
    pub rotation_error_rad: Real,
}

/// The solver with its workspace: allocate once with [`PositionIk::new`], then every
/// [`PositionIk::solve`] runs without allocation.
#[derive(Debug, Clone)]
pub struct PositionIk {
    /// Settings, read at every call.
    pub config: IkConfig,
    jacobian: Jacobian,
}

impl PositionIk {
    /// A solver for models of `dofs` joints.
    pub fn new(dofs: usize, config: IkConfig) -> Self {
        Self { config, jacobian: Jacobian::zeros(dofs) }
    }

    /// Joint positions that put the flange at `base_from_target`, starting from `q_seed`,
    /// written to `q_out` (inside the position limits).
    ///
    /// # Errors
    /// * [`IkError::Input`]: wrong lengths, NaN, non-rigid target, or a model whose joint count
    ///   differs from the solver's.
    /// * [`IkError::Unreachable`]: target farther than the arm's reach.
    /// * [`IkError::Stalled`] / [`IkError::IterationLimit`]: not reached within tolerance.
    ///   `q_out` then holds the last attempt's configuration.
    pub fn solve(
        &mut self,
        model: &RobotModel,
        base_from_target: &Pose,
        q_seed: &[Real],
        q_out: &mut [Real],
    ) -> Result<IkReport, IkError> {
        let n = model.dofs();
        check_vector("q_seed", q_seed, n)?;
        check_pose("base_from_target", base_from_target)?;
        if q_out.len() != n {
            return Err(
                InputError::WrongLength { argument: "q_out", expected: n, actual: q_out.len() }.into()
            );
        }
        if self.jacobian.ncols() != n {
            return Err(InputError::WrongLength {
                argument: "model dofs",
                expected: self.jacobian.ncols(),
                actual: n,
            }
            .into());
        }
        let distance_m = (base_from_target.translation.vector - model.shoulder_in_base()).norm();
        if distance_m > model.reach_m() + self.config.position_tolerance_m {
            return Err(IkError::Unreachable { distance_m, reach_m: model.reach_m() });
        }
        // Attempt 1 uses the configuration as given. If it fails, the null-space motion is the
        // usual culprit (it pushes a joint that the solution needs near its limit), so attempt 2
        // runs without it, and attempt 3 also takes short steps.
        let base = self.config;
        let variants = [
            base,
            IkConfig { joint_centering_gain: 0.0, manipulability_gain: 0.0, ..base },
            IkConfig { joint_centering_gain: 0.0, manipulability_gain: 0.0, max_step_rad: 0.1, ..base },
        ];
        let mut iterations = 0;
        let mut first_error = None;
        for cfg in variants.iter().take(base.attempts.clamp(1, 3)) {
            match self.attempt(model, base_from_target, q_seed, q_out, cfg) {
                Ok(mut report) => {
                    report.iterations += iterations;
                    return Ok(report);
                }
                Err(e) => {
                    iterations += match e {
                        IkError::Stalled { iterations, .. } | IkError::IterationLimit { iterations, .. } => {
                            iterations
                        }
                        _ => 0,
                    };
                    first_error.get_or_insert(e);
                }
            }
        }
        Err(match first_error {
            Some(IkError::Stalled { position_error_m, rotation_error_rad, .. }) => {
                IkError::Stalled { iterations, position_error_m, rotation_error_rad }
            }
            Some(IkError::IterationLimit { position_error_m, rotation_error_rad, .. }) => {
                IkError::IterationLimit { iterations, position_error_m, rotation_error_rad }
            }
            Some(other) => other,
            None => IkError::IterationLimit {
                iterations,
                position_error_m: Real::NAN,
                rotation_error_rad: Real::NAN,
            },
        })
    }

    /// One Levenberg–Marquardt run from `q_seed` with `cfg`.
    fn attempt(
        &mut self,
        model: &RobotModel,
        base_from_target: &Pose,
        q_seed: &[Real],
        q_out: &mut [Real],
        cfg: &IkConfig,
    ) -> Result<IkReport, IkError> {
        let n = model.dofs();
        let cfg = *cfg;
        let mut q_trial = [0.0; MAX_DOFS];
        let mut null = [0.0; MAX_DOFS];
        let mut gradient = [0.0; MAX_DOFS];
        for (i, (out, &seed)) in q_out.iter_mut().zip(q_seed).enumerate() {
            *out = clamp_to_limits(model, i, seed);
        }
        let mut error = pose_error(base_from_target, &model.base_from_flange(q_out)?);
        let mut cost = 0.5 * error.norm_squared();
        let mut bias = cfg.initial_bias;
        let mut null_scale = 1.0;
        let mut iterations = 1;
        // Polish to 1/100 of the tolerances: the extra Newton step is cheap and leaves margin.
        let polished = |e: &Vector6<Real>| {
            e.fixed_rows::<3>(0).norm() <= 0.01 * cfg.position_tolerance_m
                && e.fixed_rows::<3>(3).norm() <= 0.01 * cfg.rotation_tolerance_rad
        };
        let mut stalled = false;
        let mut need_jacobian = true;
        while !polished(&error) && iterations < cfg.max_iterations {
            if need_jacobian {
                model.jacobian(q_out, &mut self.jacobian)?;
                need_jacobian = false;
                // Null-space motion, computed once per linearization (all joints free).
                null[..n].iter_mut().for_each(|z| *z = 0.0);
                if error.norm() > cfg.null_space_off_below {
                    self.null_space_step(model, &cfg, q_out, &mut null[..n], &mut gradient[..n]);
                }
            }
            if !self.clamped_step(
                model,
                &cfg,
                q_out,
                &error,
                cost + bias,
                null_scale,
                &null[..n],
                &mut q_trial[..n],
            ) {
                bias *= 10.0;
                if bias > cfg.max_bias {
                    stalled = true;
                    break;
                }
                continue;
            }
            let trial_error = pose_error(base_from_target, &model.base_from_flange(&q_trial[..n])?);
            let trial_cost = 0.5 * trial_error.norm_squared();
            iterations += 1;
            if trial_cost < cost {
                q_out.copy_from_slice(&q_trial[..n]);
                error = trial_error;
                cost = trial_cost;
                bias = (bias * 0.1).max(cfg.min_bias);
                null_scale = 1.0;
                need_jacobian = true;
            } else {
                bias *= 10.0;
                null_scale *= 0.5;
                if bias > cfg.max_bias {
                    stalled = true;
                    break;
                }
            }
        }
        let position_error_m = error.fixed_rows::<3>(0).norm();
        let rotation_error_rad = error.fixed_rows::<3>(3).norm();
        // The final check, against the pose of the returned configuration.
        let check = pose_error(base_from_target, &model.base_from_flange(q_out)?);
        let within = check.fixed_rows::<3>(0).norm() <= cfg.position_tolerance_m
            && check.fixed_rows::<3>(3).norm() <= cfg.rotation_tolerance_rad
            && model.within_position_limits(q_out);
        if within {
            Ok(IkReport { iterations, position_error_m, rotation_error_rad })
        } else if stalled {
            Err(IkError::Stalled { iterations, position_error_m, rotation_error_rad })
        } else {
            Err(IkError::IterationLimit { iterations, position_error_m, rotation_error_rad })
        }
    }

    /// A damped step from `q` toward the target, written to `q_trial`, that never leaves the
    /// joint limits: a joint whose step would cross its limit is moved onto the limit, its
    /// motion is taken out of the error, and the step is solved again without it. Returns
    /// `false` when the damped system cannot be solved.
    #[allow(clippy::too_many_arguments)]
    fn clamped_step(
        &self,
        model: &RobotModel,
        cfg: &IkConfig,
        q: &[Real],
        error: &Vector6<Real>,
        lambda: Real,
        null_scale: Real,
        null: &[Real],
        q_trial: &mut [Real],
    ) -> bool {
        let n = q.len();
        let mut free = [true; MAX_DOFS];
        let mut remaining = *error;
        let mut step = [0.0; MAX_DOFS];
        for _round in 0..=n {
            let mut a = Matrix6::identity() * lambda;
            for i in (0..n).filter(|&i| free[i]) {
                let c = self.jacobian.fixed_view::<6, 1>(0, i);
                a += c * c.transpose();
            }
            let Some(cholesky) = a.cholesky() else {
                return false;
            };
            let y = cholesky.solve(&remaining);
            let mut largest = 0.0_f64;
            for i in (0..n).filter(|&i| free[i]) {
                step[i] = self.jacobian.fixed_view::<6, 1>(0, i).dot(&y) + null_scale * null[i];
                largest = largest.max(step[i].abs());
            }
            let scale = if largest > cfg.max_step_rad { cfg.max_step_rad / largest } else { 1.0 };
            let mut newly_fixed = false;
            for i in 0..n {
                if !free[i] {
                    continue;
                }
                step[i] *= scale;
                let target = q[i] + step[i];
                let clamped = clamp_to_limits(model, i, target);
                if clamped != target {
                    step[i] = clamped - q[i];
                    remaining -= self.jacobian.fixed_view::<6, 1>(0, i) * step[i];
                    free[i] = false;
                    newly_fixed = true;
                }
            }
            if !newly_fixed {
                break;
            }
        }
        for i in 0..n {
            q_trial[i] = clamp_to_limits(model, i, q[i] + step[i]);
        }
        true
    }

    /// `(I - J^+ J) z` into `null`, with `z` moving toward the joint-range middles and up the
    /// log manipulability; zero when `J J^T` is singular.
    fn null_space_step(
        &self,
        model: &RobotModel,
        cfg: &IkConfig,
        q: &[Real],
        null: &mut [Real],
        gradient: &mut [Real],
    ) {
        let Some(cholesky) = jjt(&self.jacobian).cholesky() else {
            return;
        };
        let has_gradient =
            cfg.manipulability_gain > 0.0 && log_manipulability_gradient(&self.jacobian, gradient);
        for (i, (z, joint)) in null.iter_mut().zip(model.joints()).enumerate() {
            let (lo, hi) = (joint.limits.position_min_rad, joint.limits.position_max_rad);
            let centering = if lo.is_finite() && hi.is_finite() && hi > lo {
                -2.0 * (q[i] - 0.5 * (lo + hi)) / ((hi - lo) * (hi - lo))
            } else {
                0.0
            };
            let manipulability = if has_gradient { gradient[i].clamp(-10.0, 10.0) } else { 0.0 };
            *z = cfg.joint_centering_gain * centering + cfg.manipulability_gain * manipulability;
        }
        // Project: z - J^T (J J^T)^-1 J z.
        let mut jz = Vector6::zeros();
        for (i, &z) in null.iter().enumerate() {
            jz += self.jacobian.fixed_view::<6, 1>(0, i) * z;
        }
        let y = cholesky.solve(&jz);
        for (i, z) in null.iter_mut().enumerate() {
            *z -= self.jacobian.fixed_view::<6, 1>(0, i).dot(&y);
        }
    }
}

fn clamp_to_limits(model: &RobotModel, i: usize, q: Real) -> Real {
    match model.joints().get(i) {
        Some(joint) => q.clamp(joint.limits.position_min_rad, joint.limits.position_max_rad),
        None => q,
    }
}
