//! Bindings of `lissom-tracking`: `PositionTracker` and `PoseTracker`.
//!
//! `update` returns whether the measurement was used (False for an outlier or a measurement
//! older than anything kept; `last_outcome` says which). Bad numbers raise
//! `InvalidInputError` naming the argument and value; asking for an estimate before any
//! measurement, or before the oldest kept state, raises `TrackingError`.
use lissom_tracking::{
    ImmConfig, ImmMode, MotionModel, PoseTracker as RustPoseTracker, PoseTrackerConfig,
    PositionTracker as RustPositionTracker, PositionTrackerConfig, TrackStatus,
    TrackingError as RustTrackingError, UpdateCounts, UpdateOutcome,
};
use nalgebra::Matrix3;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::{invalid_input, LissomError};
use crate::frames::{
    invalid, mat_array, motion_tuple, pose_array, read_mat3, read_pose, read_vec3, vec3_array,
};

pyo3::create_exception!(
    lissom._native,
    TrackingError,
    LissomError,
    "The tracker cannot answer: no measurement yet, a time before the oldest kept state, or a \
     numerical failure. Attribute `kind`: 'not_initialized', 'too_old' or 'numerical'."
);

fn tracking_error(py: Python<'_>, e: &RustTrackingError) -> PyErr {
    let (field, value) = match *e {
        RustTrackingError::NonFinite { name, value } => (name, value),
        RustTrackingError::OutOfRange { name, value, .. } => (name, value),
        RustTrackingError::NotPositiveDefinite { name, value } => (name, value),
        RustTrackingError::NotARotation { name, value } => (name, value),
        RustTrackingError::UnsupportedModel { name, .. } => {
            return invalid_input(py, e.to_string(), Some(name), None, None);
        }
        _ => {
            let kind = match e {
                RustTrackingError::NotInitialized => "not_initialized",
                RustTrackingError::TooOld { .. } => "too_old",
                _ => "numerical",
            };
            let err = TrackingError::new_err(e.to_string());
            // Setting an attribute on a fresh exception cannot fail short of memory exhaustion.
            let _ = err.value(py).setattr("kind", kind);
            return err;
        }
    };
    invalid_input(py, e.to_string(), Some(field), None, Some(value))
}

pub(crate) fn parse_model(py: Python<'_>, model: &str) -> PyResult<MotionModel> {
    match model {
        "constant_velocity" => Ok(MotionModel::ConstantVelocity),
        "constant_acceleration" => Ok(MotionModel::ConstantAcceleration),
        "imm" => Ok(MotionModel::Imm),
        "oscillator" => Ok(MotionModel::Oscillator),
        other => Err(invalid(
            py,
            "model",
            format!(
                "model must be 'constant_velocity', 'constant_acceleration', 'imm' or (an IMM mode) \
                 'oscillator', got {other:?}"
            ),
        )),
    }
}

fn model_name(model: MotionModel) -> &'static str {
    match model {
        MotionModel::ConstantVelocity => "constant_velocity",
        MotionModel::ConstantAcceleration => "constant_acceleration",
        MotionModel::Imm => "imm",
        MotionModel::Oscillator => "oscillator",
    }
}

/// Process noise of a single model when none is given, and of the IMM's quiet mode.
const DEFAULT_PROCESS_NOISE: f64 = 1.0;
const DEFAULT_IMM_QUIET_PROCESS_NOISE: f64 = 1e-5;

/// The IMM bank from `[(model, process_noise, mean_sojourn_s), ...]`.
fn parse_imm_modes(py: Python<'_>, modes: &[(String, f64, f64)]) -> PyResult<ImmConfig> {
    let mut out = Vec::with_capacity(modes.len());
    for (model, process_noise, mean_sojourn_s) in modes {
        let model = match parse_model(py, model)? {
            MotionModel::Imm => {
                return Err(invalid(py, "imm_modes", "an IMM mode cannot itself be 'imm'".into()));
            }
            m => m,
        };
        out.push(ImmMode { model, process_noise: *process_noise, mean_sojourn_s: *mean_sojourn_s });
    }
    ImmConfig::new(&out).map_err(|e| tracking_error(py, &e))
}

fn status_name(status: TrackStatus) -> &'static str {
    match status {
        TrackStatus::Uninitialized => "uninitialized",
        TrackStatus::Tracking => "tracking",
        TrackStatus::Lost => "lost",
    }
}

fn outcome_name(outcome: Option<UpdateOutcome>) -> Option<&'static str> {
    outcome.map(|o| match o {
        UpdateOutcome::Initialized => "initialized",
        UpdateOutcome::Accepted { .. } => "accepted",
        UpdateOutcome::Outlier { .. } => "outlier",
        UpdateOutcome::TooOld { .. } => "too_old",
    })
}

fn outcome_mahalanobis2(outcome: Option<UpdateOutcome>) -> Option<f64> {
    match outcome {
        Some(UpdateOutcome::Accepted { mahalanobis2 } | UpdateOutcome::Outlier { mahalanobis2 }) => {
            Some(mahalanobis2)
        }
        _ => None,
    }
}

fn check_time(py: Python<'_>, t_s: f64) -> PyResult<()> {
    if t_s.is_finite() {
        Ok(())
    } else {
        Err(invalid_input(py, format!("`t_s` must be finite, got {t_s}"), Some("t_s"), None, Some(t_s)))
    }
}

fn covariance_or(
    py: Python<'_>,
    field: &str,
    obj: Option<&Bound<'_, PyAny>>,
    sigma: f64,
) -> PyResult<Matrix3<f64>> {
    match obj {
        Some(o) if !o.is_none() => read_mat3(py, field, o),
        _ => Ok(Matrix3::identity() * (sigma * sigma)),
    }
}

fn counts_dict(py: Python<'_>, c: UpdateCounts) -> PyResult<Bound<'_, pyo3::types::PyDict>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("accepted", c.n_accepted)?;
    d.set_item("outliers", c.n_outliers)?;
    d.set_item("too_old", c.n_too_old)?;
    Ok(d)
}

#[allow(clippy::too_many_arguments)]
fn position_config(
    py: Python<'_>,
    measurement_noise_m: f64,
    process_noise: Option<f64>,
    model: &str,
    initial_velocity_std_m_s: f64,
    initial_acceleration_std_m_s2: Option<f64>,
    gate_probability: f64,
    lost_after_s: f64,
    restart_after_outliers: u32,
    imm_modes: Option<Vec<(String, f64, f64)>>,
) -> PyResult<PositionTrackerConfig> {
    let model = parse_model(py, model)?;
    if imm_modes.is_some() && model != MotionModel::Imm {
        return Err(invalid(py, "imm_modes", "imm_modes needs model='imm'".into()));
    }
    let imm = match &imm_modes {
        Some(modes) => Some(parse_imm_modes(py, modes)?),
        None => None,
    };
    // The IMM's quiet mode: process_noise when given, else the given bank's first mode, else
    // the default bank's.
    let process_noise = match (process_noise, &imm) {
        (Some(q), _) => q,
        (None, Some(bank)) => bank.modes()[0].process_noise,
        (None, None) if model == MotionModel::Imm => DEFAULT_IMM_QUIET_PROCESS_NOISE,
        (None, None) => DEFAULT_PROCESS_NOISE,
    };
    let mut config = PositionTrackerConfig::new(model, measurement_noise_m, process_noise);
    if let Some(bank) = imm {
        config.imm = bank;
    }
    config.initial_velocity_std_m_s = initial_velocity_std_m_s;
    if let Some(a) = initial_acceleration_std_m_s2 {
        config.initial_acceleration_std_m_s2 = a;
    }
    config.gate_probability = gate_probability;
    config.lost_after_s = lost_after_s;
    config.restart_after_outliers = restart_after_outliers;
    Ok(config)
}

/// Kalman filter on an object's position (constant velocity, constant acceleration, or an
/// interacting multiple model bank of them).
#[pyclass(module = "lissom._native", name = "PositionTracker", subclass)]
pub struct PyPositionTracker {
    inner: Box<RustPositionTracker>,
}

#[pymethods]
impl PyPositionTracker {
    #[new]
    #[pyo3(signature = (
        *, measurement_noise_m=0.005, process_noise=None, model="constant_velocity",
        initial_velocity_std_m_s=1.0, initial_acceleration_std_m_s2=None, gate_probability=0.9999,
        lost_after_s=0.5, restart_after_outliers=3, imm_modes=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        measurement_noise_m: f64,
        process_noise: Option<f64>,
        model: &str,
        initial_velocity_std_m_s: f64,
        initial_acceleration_std_m_s2: Option<f64>,
        gate_probability: f64,
        lost_after_s: f64,
        restart_after_outliers: u32,
        imm_modes: Option<Vec<(String, f64, f64)>>,
    ) -> PyResult<Self> {
        let config = position_config(
            py,
            measurement_noise_m,
            process_noise,
            model,
            initial_velocity_std_m_s,
            initial_acceleration_std_m_s2,
            gate_probability,
            lost_after_s,
            restart_after_outliers,
            imm_modes,
        )?;
        let inner = RustPositionTracker::new(config).map_err(|e| tracking_error(py, &e))?;
        Ok(Self { inner: Box::new(inner) })
    }

    /// Uses a position captured at `t_s`; False when it was gated out or too old.
    #[pyo3(signature = (t_s, position, covariance=None))]
    fn update(
        &mut self,
        py: Python<'_>,
        t_s: f64,
        position: &Bound<'_, PyAny>,
        covariance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        check_time(py, t_s)?;
        let p = read_vec3(py, "position", position)?;
        let c = covariance_or(py, "covariance", covariance, self.inner.config().measurement_noise_m)?;
        let outcome = self.inner.update_with_covariance(t_s, &p, &c).map_err(|e| tracking_error(py, &e))?;
        Ok(outcome.accepted())
    }

    /// (position, velocity) at `t_s`, numpy (3,) each.
    fn predict<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        Ok((vec3_array(py, &e.position_m), vec3_array(py, &e.velocity_m_s)))
    }

    /// (position, velocity, acceleration) at `t_s`; acceleration is zero for constant velocity.
    fn predict_state<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        Ok((
            vec3_array(py, &e.position_m),
            vec3_array(py, &e.velocity_m_s),
            vec3_array(py, &e.acceleration_m_s2),
        ))
    }

    /// Covariance of the state [p; v] (6, 6) or [p; v; a] (9, 9, also for 'imm') at `t_s`.
    fn covariance<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        let n = self.inner.config().model.state_dim();
        Ok(mat_array(py, &e.covariance, n, n))
    }

    /// Probability of each IMM mode at `t_s` (numpy, one per mode of `imm_modes`); `[1.0]`
    /// for a single model.
    fn mode_probabilities<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mu = self.inner.mode_probabilities(t_s).map_err(|e| tracking_error(py, &e))?;
        let n = if self.inner.config().model == MotionModel::Imm {
            self.inner.config().imm.modes().len()
        } else {
            1
        };
        Ok(PyArray1::from_slice(py, &mu[..n]))
    }

    /// The IMM bank as run: `[(model, process_noise, mean_sojourn_s), ...]` (empty for a
    /// single model).
    #[getter]
    fn imm_modes(&self) -> Vec<(&'static str, f64, f64)> {
        let c = self.inner.config();
        if c.model != MotionModel::Imm {
            return Vec::new();
        }
        c.imm_bank()
            .modes()
            .iter()
            .map(|m| (model_name(m.model), m.process_noise, m.mean_sojourn_s))
            .collect()
    }

    /// The frequency (Hz) the IMM bank's oscillator mode estimates at `t_s`; None without one.
    fn oscillator_frequency_hz(&self, py: Python<'_>, t_s: f64) -> PyResult<Option<f64>> {
        self.inner.oscillator_frequency_hz(t_s).map_err(|e| tracking_error(py, &e))
    }

    /// The bank for a target that also sways back and forth (`ImmConfig::hand_held_swaying`):
    /// the default bank with an oscillator mode before the jolt, as `imm_modes`.
    #[staticmethod]
    #[pyo3(signature = (quiet_process_noise=DEFAULT_IMM_QUIET_PROCESS_NOISE))]
    fn swaying_imm_modes(quiet_process_noise: f64) -> Vec<(&'static str, f64, f64)> {
        ImmConfig::hand_held_swaying(quiet_process_noise)
            .modes()
            .iter()
            .map(|m| (model_name(m.model), m.process_noise, m.mean_sojourn_s))
            .collect()
    }

    /// 'uninitialized', 'tracking' or 'lost' at `t_s`.
    fn status(&self, py: Python<'_>, t_s: f64) -> PyResult<&'static str> {
        check_time(py, t_s)?;
        Ok(status_name(self.inner.status(t_s)))
    }

    /// Forgets every measurement.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// What the last update did: 'initialized', 'accepted', 'outlier', 'too_old' or None.
    #[getter]
    fn last_outcome(&self) -> Option<&'static str> {
        outcome_name(self.inner.last_outcome())
    }

    /// Squared Mahalanobis distance of the last update's innovation (None when not gated).
    #[getter]
    fn last_mahalanobis2(&self) -> Option<f64> {
        outcome_mahalanobis2(self.inner.last_outcome())
    }

    /// Capture time of the newest accepted measurement, or None.
    #[getter]
    fn last_accepted_s(&self) -> Option<f64> {
        self.inner.last_accepted_s()
    }

    /// {'accepted': n, 'outliers': n, 'too_old': n}.
    #[getter]
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        counts_dict(py, self.inner.counts())
    }

    /// Squared-distance threshold of the gate (inf when disabled).
    #[getter]
    fn gate_threshold(&self) -> f64 {
        self.inner.gate_threshold()
    }

    #[getter]
    fn model(&self) -> &'static str {
        model_name(self.inner.config().model)
    }

    #[getter]
    fn state_dim(&self) -> usize {
        self.inner.config().model.state_dim()
    }

    #[getter]
    fn measurement_noise_m(&self) -> f64 {
        self.inner.config().measurement_noise_m
    }

    #[getter]
    fn process_noise(&self) -> f64 {
        self.inner.config().process_noise
    }

    #[getter]
    fn lost_after_s(&self) -> f64 {
        self.inner.config().lost_after_s
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "PositionTracker(measurement_noise_m={}, process_noise={}, model={:?})",
            c.measurement_noise_m,
            c.process_noise,
            model_name(c.model)
        )
    }
}

type PoseTuple<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// Kalman filter on an object's pose: position filter plus an error-state filter on SO(3).
#[pyclass(module = "lissom._native", name = "PoseTracker", subclass)]
pub struct PyPoseTracker {
    inner: Box<RustPoseTracker>,
}

#[pymethods]
impl PyPoseTracker {
    #[new]
    #[pyo3(signature = (
        *, measurement_noise_m=0.005, measurement_noise_rad=0.02, process_noise=1.0,
        angular_process_noise=1.0, model="constant_velocity", initial_velocity_std_m_s=1.0,
        initial_acceleration_std_m_s2=5.0, initial_angular_velocity_std_rad_s=1.0,
        gate_probability=0.9999, lost_after_s=0.5, restart_after_outliers=3
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        measurement_noise_m: f64,
        measurement_noise_rad: f64,
        process_noise: f64,
        angular_process_noise: f64,
        model: &str,
        initial_velocity_std_m_s: f64,
        initial_acceleration_std_m_s2: f64,
        initial_angular_velocity_std_rad_s: f64,
        gate_probability: f64,
        lost_after_s: f64,
        restart_after_outliers: u32,
    ) -> PyResult<Self> {
        let position = position_config(
            py,
            measurement_noise_m,
            Some(process_noise),
            model,
            initial_velocity_std_m_s,
            Some(initial_acceleration_std_m_s2),
            gate_probability,
            lost_after_s,
            restart_after_outliers,
            None,
        )?;
        let mut config = PoseTrackerConfig::new(position, measurement_noise_rad, angular_process_noise);
        config.initial_angular_velocity_std_rad_s = initial_angular_velocity_std_rad_s;
        let inner = RustPoseTracker::new(config).map_err(|e| tracking_error(py, &e))?;
        Ok(Self { inner: Box::new(inner) })
    }

    /// Uses a 4x4 pose `parent_from_object` captured at `t_s`; False when gated out or too old.
    #[pyo3(signature = (t_s, parent_from_object, position_covariance=None, rotation_covariance=None))]
    fn update(
        &mut self,
        py: Python<'_>,
        t_s: f64,
        parent_from_object: &Bound<'_, PyAny>,
        position_covariance: Option<&Bound<'_, PyAny>>,
        rotation_covariance: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        check_time(py, t_s)?;
        let pose = read_pose(py, "parent_from_object", parent_from_object)?;
        let c = self.inner.config();
        let cp =
            covariance_or(py, "position_covariance", position_covariance, c.position.measurement_noise_m)?;
        let cr = covariance_or(py, "rotation_covariance", rotation_covariance, c.measurement_noise_rad)?;
        let outcome =
            self.inner.update_with_covariance(t_s, &pose, &cp, &cr).map_err(|e| tracking_error(py, &e))?;
        Ok(outcome.accepted())
    }

    /// (parent_from_object (4, 4), linear_velocity (3,), angular_velocity (3,)) at `t_s`.
    fn predict<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<PoseTuple<'py>> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        Ok((
            pose_array(py, &e.parent_from_object),
            vec3_array(py, &e.linear_velocity_m_s),
            vec3_array(py, &e.angular_velocity_rad_s),
        ))
    }

    /// The estimate as a frame motion: (parent_from_object, linear_velocity, angular_velocity,
    /// linear_acceleration, angular_acceleration), ready for `frames.point_in_parent`.
    #[allow(clippy::type_complexity)]
    fn frame_motion<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
    )> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        Ok(motion_tuple(py, &e.frame_motion()))
    }

    /// (position-state covariance (6, 6) or (9, 9), orientation covariance (6, 6) of
    /// [left rotation error; angular velocity]) at `t_s`.
    fn covariance<'py>(
        &self,
        py: Python<'py>,
        t_s: f64,
    ) -> PyResult<(Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>)> {
        let e = self.inner.predict(t_s).map_err(|e| tracking_error(py, &e))?;
        let n = self.inner.config().position.model.state_dim();
        Ok((mat_array(py, &e.position_covariance, n, n), mat_array(py, &e.orientation_covariance, 6, 6)))
    }

    /// 'uninitialized', 'tracking' or 'lost' at `t_s`.
    fn status(&self, py: Python<'_>, t_s: f64) -> PyResult<&'static str> {
        check_time(py, t_s)?;
        Ok(status_name(self.inner.status(t_s)))
    }

    /// Forgets every measurement.
    fn reset(&mut self) {
        self.inner.reset();
    }

    #[getter]
    fn last_outcome(&self) -> Option<&'static str> {
        outcome_name(self.inner.last_outcome())
    }

    #[getter]
    fn last_mahalanobis2(&self) -> Option<f64> {
        outcome_mahalanobis2(self.inner.last_outcome())
    }

    #[getter]
    fn last_accepted_s(&self) -> Option<f64> {
        self.inner.last_accepted_s()
    }

    #[getter]
    fn counts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        counts_dict(py, self.inner.counts())
    }

    #[getter]
    fn gate_threshold(&self) -> f64 {
        self.inner.gate_threshold()
    }

    #[getter]
    fn model(&self) -> &'static str {
        model_name(self.inner.config().position.model)
    }

    fn __repr__(&self) -> String {
        let c = self.inner.config();
        format!(
            "PoseTracker(measurement_noise_m={}, measurement_noise_rad={}, process_noise={}, \
             angular_process_noise={}, model={:?})",
            c.position.measurement_noise_m,
            c.measurement_noise_rad,
            c.position.process_noise,
            c.angular_process_noise,
            model_name(c.position.model)
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("TrackingError", py.get_type::<TrackingError>())?;
    m.add("TRACKER_HISTORY_LEN", lissom_tracking::HISTORY_LEN)?;
    m.add_class::<PyPositionTracker>()?;
    m.add_class::<PyPoseTracker>()?;
    Ok(())
}
