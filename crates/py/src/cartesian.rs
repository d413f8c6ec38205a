//! Bindings of `lissom-cartesian`: the online `CartesianGenerator` and the offline
//! `cartesian_plan` with its `CartesianTrajectory`.
//!
//! Poses cross the boundary as 4x4 `base_from_tool` matrices, twists and accelerations as
//! numpy (6,) `[linear; angular]` in the base frame. A state comes back as the tuple
//! `(base_from_tool, twist_in_base, acceleration_in_base)`. Bad input raises
//! `InvalidInputError` naming the field; a valid problem the OTG cannot plan raises
//! `PlanningError`.
use lissom_cartesian::{
    plan, CartesianError, CartesianGenerator, CartesianLimits, CartesianState, CartesianTrajectory,
};
use nalgebra::Vector6;
use numpy::ndarray::Array1;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::prelude::*;

use crate::errors::{invalid_input, plan_error};
use crate::frames::{pose_array, read_fixed, read_pose};

type StateTuple<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn cartesian_error(py: Python<'_>, e: &CartesianError) -> PyErr {
    let (field, dof, value): (Option<&str>, Option<usize>, Option<f64>) = match *e {
        CartesianError::NotFinite { field, index, value } => (Some(field), Some(index), Some(value)),
        CartesianError::NotUnitQuaternion { field, norm } => (Some(field), None, Some(norm)),
        CartesianError::Limit { field, value } => (Some(field), None, Some(value)),
        CartesianError::CycleTime { value } => (Some("cycle_s"), None, Some(value)),
        CartesianError::TargetOutsideLimits { field, norm, .. } => (Some(field), None, Some(norm)),
        CartesianError::AngularLimitsInconsistent { jerk, .. } => {
            (Some("max_angular_jerk_rad_s3"), None, Some(jerk))
        }
        CartesianError::Plan(ref inner) => return plan_error(py, inner),
        _ => (None, None, None),
    };
    invalid_input(py, e.to_string(), field, dof, value)
}

fn read_vec6(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector6<f64>> {
    let v: [f64; 6] = read_fixed(py, field, obj, &[6])?;
    Ok(Vector6::from(v))
}

/// A state from a 4x4 pose and (6,) twist and acceleration; `prefix` names the fields.
fn read_state(
    py: Python<'_>,
    prefix: &str,
    pose: &Bound<'_, PyAny>,
    twist: &Bound<'_, PyAny>,
    acceleration: &Bound<'_, PyAny>,
) -> PyResult<CartesianState> {
    Ok(CartesianState {
        base_from_tool: read_pose(py, &format!("{prefix}.base_from_tool"), pose)?,
        twist_in_base: read_vec6(py, &format!("{prefix}.twist_in_base"), twist)?,
        acceleration_in_base: read_vec6(py, &format!("{prefix}.acceleration_in_base"), acceleration)?,
    })
}

fn vec6_array<'py>(py: Python<'py>, v: &Vector6<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(v.as_slice().to_vec()).into_pyarray(py)
}

fn state_tuple<'py>(py: Python<'py>, s: &CartesianState) -> StateTuple<'py> {
    (
        pose_array(py, &s.base_from_tool),
        vec6_array(py, &s.twist_in_base),
        vec6_array(py, &s.acceleration_in_base),
    )
}

fn limits_from(
    max_linear_velocity_m_s: f64,
    max_linear_acceleration_m_s2: f64,
    max_linear_jerk_m_s3: f64,
    max_angular_velocity_rad_s: f64,
    max_angular_acceleration_rad_s2: f64,
    max_angular_jerk_rad_s3: f64,
) -> CartesianLimits {
    CartesianLimits {
        max_linear_velocity_m_s,
        max_linear_acceleration_m_s2,
        max_linear_jerk_m_s3,
        max_angular_velocity_rad_s,
        max_angular_acceleration_rad_s2,
        max_angular_jerk_rad_s3,
    }
}

fn check_time(py: Python<'_>, t_s: f64) -> PyResult<f64> {
    if t_s.is_finite() {
        Ok(t_s)
    } else {
        Err(invalid_input(py, format!("t_s = {t_s} is not finite"), Some("t_s"), None, Some(t_s)))
    }
}

/// An offline Cartesian trajectory; sample it with `at(t_s)`.
#[pyclass(module = "lissom._native", name = "CartesianTrajectory", frozen)]
pub struct PyCartesianTrajectory {
    inner: CartesianTrajectory,
}

#[pymethods]
impl PyCartesianTrajectory {
    /// Time at which the tool meets the target's predicted motion [s].
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }

    /// `(base_from_tool, twist_in_base, acceleration_in_base)` at `t_s` after the start.
    fn at<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<StateTuple<'py>> {
        let t_s = check_time(py, t_s)?;
        Ok(state_tuple(py, &self.inner.at(t_s)))
    }
}

/// Online Cartesian trajectory generator: one `update` per control cycle.
#[pyclass(module = "lissom._native", name = "CartesianGenerator")]
pub struct PyCartesianGenerator {
    inner: CartesianGenerator,
}

#[pymethods]
impl PyCartesianGenerator {
    #[new]
    #[pyo3(signature = (
        *,
        max_linear_velocity_m_s,
        max_linear_acceleration_m_s2,
        max_linear_jerk_m_s3,
        max_angular_velocity_rad_s,
        max_angular_acceleration_rad_s2,
        max_angular_jerk_rad_s3,
    ))]
    fn new(
        py: Python<'_>,
        max_linear_velocity_m_s: f64,
        max_linear_acceleration_m_s2: f64,
        max_linear_jerk_m_s3: f64,
        max_angular_velocity_rad_s: f64,
        max_angular_acceleration_rad_s2: f64,
        max_angular_jerk_rad_s3: f64,
    ) -> PyResult<Self> {
        let limits = limits_from(
            max_linear_velocity_m_s,
            max_linear_acceleration_m_s2,
            max_linear_jerk_m_s3,
            max_angular_velocity_rad_s,
            max_angular_acceleration_rad_s2,
            max_angular_jerk_rad_s3,
        );
        let inner = CartesianGenerator::new(limits).map_err(|e| cartesian_error(py, &e))?;
        Ok(Self { inner })
    }

    /// One cycle: returns `(base_from_tool, twist_in_base, acceleration_in_base, duration_s,
    /// finished, target_limited)`, the state `cycle_s` along the new plan.
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (
        *,
        current_base_from_tool,
        current_twist_in_base,
        current_acceleration_in_base,
        target_base_from_tool,
        target_twist_in_base,
        target_acceleration_in_base,
        cycle_s,
    ))]
    fn update<'py>(
        &mut self,
        py: Python<'py>,
        current_base_from_tool: &Bound<'py, PyAny>,
        current_twist_in_base: &Bound<'py, PyAny>,
        current_acceleration_in_base: &Bound<'py, PyAny>,
        target_base_from_tool: &Bound<'py, PyAny>,
        target_twist_in_base: &Bound<'py, PyAny>,
        target_acceleration_in_base: &Bound<'py, PyAny>,
        cycle_s: f64,
    ) -> PyResult<(
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        f64,
        bool,
        bool,
    )> {
        let current = read_state(
            py,
            "current",
            current_base_from_tool,
            current_twist_in_base,
            current_acceleration_in_base,
        )?;
        let target = read_state(
            py,
            "target",
            target_base_from_tool,
            target_twist_in_base,
            target_acceleration_in_base,
        )?;
        let update = self.inner.update(&current, &target, cycle_s).map_err(|e| cartesian_error(py, &e))?;
        let (pose, twist, acceleration) = state_tuple(py, &update.state);
        Ok((pose, twist, acceleration, update.duration_s, update.finished, update.target_limited))
    }

    /// The last plan sampled at `t_s` after its start (the start is the last `current`).
    fn sample<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<StateTuple<'py>> {
        let t_s = check_time(py, t_s)?;
        Ok(state_tuple(py, &self.inner.trajectory().at(t_s)))
    }

    /// Forget the way chosen around a half turn.
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// The limits as a dict of floats.
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let l = self.inner.limits();
        let d = pyo3::types::PyDict::new(py);
        d.set_item("max_linear_velocity_m_s", l.max_linear_velocity_m_s)?;
        d.set_item("max_linear_acceleration_m_s2", l.max_linear_acceleration_m_s2)?;
        d.set_item("max_linear_jerk_m_s3", l.max_linear_jerk_m_s3)?;
        d.set_item("max_angular_velocity_rad_s", l.max_angular_velocity_rad_s)?;
        d.set_item("max_angular_acceleration_rad_s2", l.max_angular_acceleration_rad_s2)?;
        d.set_item("max_angular_jerk_rad_s3", l.max_angular_jerk_rad_s3)?;
        Ok(d)
    }
}

/// An offline trajectory from the current state to the (possibly moving) target.
#[allow(clippy::too_many_arguments)]
#[pyfunction]
#[pyo3(signature = (
    *,
    current_base_from_tool,
    current_twist_in_base,
    current_acceleration_in_base,
    target_base_from_tool,
    target_twist_in_base,
    target_acceleration_in_base,
    max_linear_velocity_m_s,
    max_linear_acceleration_m_s2,
    max_linear_jerk_m_s3,
    max_angular_velocity_rad_s,
    max_angular_acceleration_rad_s2,
    max_angular_jerk_rad_s3,
))]
fn cartesian_plan(
    py: Python<'_>,
    current_base_from_tool: &Bound<'_, PyAny>,
    current_twist_in_base: &Bound<'_, PyAny>,
    current_acceleration_in_base: &Bound<'_, PyAny>,
    target_base_from_tool: &Bound<'_, PyAny>,
    target_twist_in_base: &Bound<'_, PyAny>,
    target_acceleration_in_base: &Bound<'_, PyAny>,
    max_linear_velocity_m_s: f64,
    max_linear_acceleration_m_s2: f64,
    max_linear_jerk_m_s3: f64,
    max_angular_velocity_rad_s: f64,
    max_angular_acceleration_rad_s2: f64,
    max_angular_jerk_rad_s3: f64,
) -> PyResult<PyCartesianTrajectory> {
    let current = read_state(
        py,
        "current",
        current_base_from_tool,
        current_twist_in_base,
        current_acceleration_in_base,
    )?;
    let target =
        read_state(py, "target", target_base_from_tool, target_twist_in_base, target_acceleration_in_base)?;
    let limits = limits_from(
        max_linear_velocity_m_s,
        max_linear_acceleration_m_s2,
        max_linear_jerk_m_s3,
        max_angular_velocity_rad_s,
        max_angular_acceleration_rad_s2,
        max_angular_jerk_rad_s3,
    );
    let inner = plan(&current, &target, &limits).map_err(|e| cartesian_error(py, &e))?;
    Ok(PyCartesianTrajectory { inner })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCartesianGenerator>()?;
    m.add_class::<PyCartesianTrajectory>()?;
    m.add_function(wrap_pyfunction!(cartesian_plan, m)?)?;
    Ok(())
}
