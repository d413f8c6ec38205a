//! Bindings of `lissom-kinematics`: `RobotModel` (FK, Jacobian, IK, velocity IK, URDF/MJCF
//! export), the constructors `lwr4`, `iiwa7`, `robot_from_urdf`, and `IkError`.
//!
//! Arrays come in as anything numpy converts to float64; shapes and finiteness are checked
//! here and reported as `InvalidInputError` naming the argument.
use lissom_kinematics::{
    from_urdf, iiwa7, lwr4, to_mjcf, to_urdf, IkConfig, IkError as RustIkError, InputError, Jacobian,
    ModelError, Pose, PositionIk, RobotModel, VelocityIk, VelocityIkConfig, VelocityIkReport, MAX_DOFS,
};
use nalgebra::{Matrix3, Rotation3, Translation3, Vector6};
use numpy::ndarray::{Array1, Array2, Array3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArray3, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{invalid_input, LissomError};

pyo3::create_exception!(
    lissom._native,
    IkError,
    LissomError,
    "Inverse kinematics did not reach the target within tolerance. Attributes: `kind` \
     ('unreachable', 'stalled' or 'iteration_limit'), `iterations`, `position_error_m`, \
     `rotation_error_rad`."
);

fn invalid(py: Python<'_>, field: &str, message: String) -> PyErr {
    invalid_input(py, message, Some(field), None, None)
}

fn input_error(py: Python<'_>, e: &InputError) -> PyErr {
    let (field, dof, value) = match *e {
        InputError::WrongLength { argument, actual, .. } => (argument, None, Some(actual as f64)),
        InputError::NotFinite { argument, index, value } => (argument, Some(index), Some(value)),
        InputError::NotRigid { argument, .. } => (argument, None, None),
        _ => ("", None, None),
    };
    invalid_input(py, e.to_string(), Some(field), dof, value)
}

fn model_error(py: Python<'_>, e: &ModelError) -> PyErr {
    invalid(py, "urdf", e.to_string())
}

fn ik_error(py: Python<'_>, e: &RustIkError) -> PyErr {
    let (kind, iterations, position, rotation) = match *e {
        RustIkError::Input(ref inner) => return input_error(py, inner),
        RustIkError::Unreachable { distance_m, reach_m } => {
            ("unreachable", 0, distance_m - reach_m, f64::NAN)
        }
        RustIkError::Stalled { iterations, position_error_m, rotation_error_rad } => {
            ("stalled", iterations, position_error_m, rotation_error_rad)
        }
        RustIkError::IterationLimit { iterations, position_error_m, rotation_error_rad } => {
            ("iteration_limit", iterations, position_error_m, rotation_error_rad)
        }
        _ => ("unknown", 0, f64::NAN, f64::NAN),
    };
    let err = IkError::new_err(e.to_string());
    let value = err.value(py);
    // Attribute setting on a fresh exception cannot fail short of memory exhaustion; the
    // message alone still describes the failure.
    let _ = value.setattr("kind", kind);
    let _ = value.setattr("iterations", iterations);
    let _ = value.setattr("position_error_m", position);
    let _ = value.setattr("rotation_error_rad", rotation);
    err
}

/// A float64 view of `obj` with exactly `shape`, every entry finite, copied to `out`
/// (row-major).
fn read_array(
    py: Python<'_>,
    field: &'static str,
    obj: &Bound<'_, PyAny>,
    shape: &[usize],
    out: &mut [f64],
) -> PyResult<()> {
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> =
        obj.extract().map_err(|e| invalid(py, field, format!("{field} must be an array of numbers: {e}")))?;
    let view = array.as_array();
    if view.shape() != shape {
        return Err(invalid(
            py,
            field,
            format!("{field} must have shape {shape:?}, got shape {:?}", view.shape()),
        ));
    }
    for (i, (o, &x)) in out.iter_mut().zip(view.iter()).enumerate() {
        if !x.is_finite() {
            return Err(invalid_input(
                py,
                format!("{field}[{i}] = {x} is not finite"),
                Some(field),
                Some(i),
                Some(x),
            ));
        }
        *o = x;
    }
    Ok(())
}

fn read_pose(py: Python<'_>, field: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let mut m = [0.0; 16];
    read_array(py, field, obj, &[4, 4], &mut m)?;
    let bottom = [m[12], m[13], m[14], m[15]];
    if (bottom[0].abs() + bottom[1].abs() + bottom[2].abs() + (bottom[3] - 1.0).abs()) > 1e-9 {
        return Err(invalid(py, field, format!("{field} last row must be [0, 0, 0, 1], got {bottom:?}")));
    }
    let rotation = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    Ok(Pose::from_parts(Translation3::new(m[3], m[7], m[11]), Rotation3::from_matrix_unchecked(rotation)))
}

fn read_vector6(py: Python<'_>, field: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<Vector6<f64>> {
    let mut v = [0.0; 6];
    read_array(py, field, obj, &[6], &mut v)?;
    Ok(Vector6::from_column_slice(&v))
}

fn pose_to_numpy<'py>(py: Python<'py>, pose: &Pose) -> Bound<'py, PyArray2<f64>> {
    let m = pose.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn report_dict<'py>(py: Python<'py>, report: &VelocityIkReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("manipulability", report.manipulability)?;
    d.set_item("min_singular_value", report.min_singular_value)?;
    d.set_item("damping", report.damping)?;
    Ok(d)
}

/// A serial arm with its solvers (FK, Jacobian, position IK, velocity IK).
#[pyclass(module = "lissom._native", name = "RobotModel")]
pub struct PyRobotModel {
    model: RobotModel,
    ik: PositionIk,
    vik: VelocityIk,
    jacobian: Jacobian,
    links: Vec<Pose>,
}

impl PyRobotModel {
    fn new(model: RobotModel) -> Self {
        let n = model.dofs();
        Self {
            ik: PositionIk::new(n, IkConfig::default()),
            vik: VelocityIk::new(n, VelocityIkConfig::default()),
            jacobian: Jacobian::zeros(n),
            links: vec![Pose::identity(); n + 1],
            model,
        }
    }

    /// The wrapped model (for the collision and planner bindings).
    pub(crate) fn model(&self) -> &RobotModel {
        &self.model
    }

    fn read_q(
        &self,
        py: Python<'_>,
        field: &'static str,
        obj: &Bound<'_, PyAny>,
    ) -> PyResult<[f64; MAX_DOFS]> {
        let mut q = [0.0; MAX_DOFS];
        read_array(py, field, obj, &[self.model.dofs()], &mut q[..self.model.dofs()])?;
        Ok(q)
    }
}

#[pymethods]
impl PyRobotModel {
    /// Number of movable joints.
    #[getter]
    fn dofs(&self) -> usize {
        self.model.dofs()
    }

    /// Model name.
    #[getter]
    fn name(&self) -> &str {
        self.model.name()
    }

    /// Joint names, base to flange.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.model.joints().iter().map(|j| j.name.clone()).collect()
    }

    /// Link names, base (0) to last.
    #[getter]
    fn link_names(&self) -> Vec<String> {
        self.model.links().iter().map(|l| l.name.clone()).collect()
    }

    /// Joint limits: dict of float64 arrays position_min, position_max [rad], velocity_max
    /// [rad/s], acceleration_max [rad/s^2], jerk_max [rad/s^3], effort_max [N m].
    #[getter]
    fn joint_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let joints = self.model.joints();
        let column = |f: &dyn Fn(&lissom_kinematics::JointLimits) -> f64| -> Bound<'py, PyArray1<f64>> {
            Array1::from_iter(joints.iter().map(|j| f(&j.limits))).into_pyarray(py)
        };
        d.set_item("position_min", column(&|l| l.position_min_rad))?;
        d.set_item("position_max", column(&|l| l.position_max_rad))?;
        d.set_item("velocity_max", column(&|l| l.velocity_max_rad_s))?;
        d.set_item("acceleration_max", column(&|l| l.acceleration_max_rad_s2))?;
        d.set_item("jerk_max", column(&|l| l.jerk_max_rad_s3))?;
        d.set_item("effort_max", column(&|l| l.effort_max_n_m))?;
        Ok(d)
    }

    /// Collision capsules: list of (link_index, a_in_link (3,), b_in_link (3,), radius_m).
    #[getter]
    #[allow(clippy::type_complexity)]
    fn capsules<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(usize, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, f64)> {
        let mut out = Vec::new();
        for (i, link) in self.model.links().iter().enumerate() {
            for c in &link.capsules {
                let a = Array1::from_iter(c.a_in_link.coords.iter().copied()).into_pyarray(py);
                let b = Array1::from_iter(c.b_in_link.coords.iter().copied()).into_pyarray(py);
                out.push((i, a, b, c.radius_m));
            }
        }
        out
    }

    /// Link masses [kg], base (0) to last.
    #[getter]
    fn link_masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        Array1::from_iter(self.model.links().iter().map(|l| l.inertial.mass_kg)).into_pyarray(py)
    }

    /// URDF text of the model.
    fn urdf(&self) -> String {
        to_urdf(&self.model)
    }

    /// MJCF text of the model (MuJoCo).
    fn mjcf(&self) -> String {
        to_mjcf(&self.model)
    }

    /// `base_from_flange` (4, 4) at `q`.
    fn fk<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.read_q(py, "q", q)?;
        let pose = self.model.base_from_flange(&q[..self.model.dofs()]).map_err(|e| input_error(py, &e))?;
        Ok(pose_to_numpy(py, &pose))
    }

    /// `base_from_link` for links 0..=dofs, then `base_from_flange`: shape (dofs + 2, 4, 4).
    fn link_poses<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let q = self.read_q(py, "q", q)?;
        let n = self.model.dofs();
        let flange = self.model.link_poses(&q[..n], &mut self.links).map_err(|e| input_error(py, &e))?;
        let all: Vec<nalgebra::Matrix4<f64>> =
            self.links.iter().chain(std::iter::once(&flange)).map(|p| p.to_homogeneous()).collect();
        Ok(Array3::from_shape_fn((n + 2, 4, 4), |(k, i, j)| all[k][(i, j)]).into_pyarray(py))
    }

    /// Geometric Jacobian (6, dofs): linear velocity of the flange origin, then angular
    /// velocity, both in the base frame.
    fn jacobian<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let q = self.read_q(py, "q", q)?;
        let n = self.model.dofs();
        self.model.jacobian(&q[..n], &mut self.jacobian).map_err(|e| input_error(py, &e))?;
        let j = &self.jacobian;
        Ok(Array2::from_shape_fn((6, n), |(r, c)| j[(r, c)]).into_pyarray(py))
    }

    /// `Jdot(q, qdot) qdot` (6,): flange acceleration at zero joint acceleration.
    fn jdot_qdot<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let n = self.model.dofs();
        let q = self.read_q(py, "q", q)?;
        let qdot = self.read_q(py, "qdot", qdot)?;
        let a = self.model.jdot_qdot(&q[..n], &qdot[..n]).map_err(|e| input_error(py, &e))?;
        Ok(Array1::from_iter(a.iter().copied()).into_pyarray(py))
    }

    /// Yoshikawa manipulability `sqrt(det(J J^T))` at `q`.
    fn manipulability(&mut self, py: Python<'_>, q: &Bound<'_, PyAny>) -> PyResult<f64> {
        let q = self.read_q(py, "q", q)?;
        self.vik.manipulability(&self.model, &q[..self.model.dofs()]).map_err(|e| input_error(py, &e))
    }

    /// Position IK. Returns `(q, iterations, position_error_m, rotation_error_rad)` or raises
    /// `IkError`.
    #[pyo3(signature = (base_from_target, q_seed, *, position_tolerance_m=1e-6, rotation_tolerance_rad=1e-5, max_iterations=200))]
    fn ik<'py>(
        &mut self,
        py: Python<'py>,
        base_from_target: &Bound<'py, PyAny>,
        q_seed: &Bound<'py, PyAny>,
        position_tolerance_m: f64,
        rotation_tolerance_rad: f64,
        max_iterations: usize,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, usize, f64, f64)> {
        let target = read_pose(py, "base_from_target", base_from_target)?;
        let seed = self.read_q(py, "q_seed", q_seed)?;
        for (field, value) in [
            ("position_tolerance_m", position_tolerance_m),
            ("rotation_tolerance_rad", rotation_tolerance_rad),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(invalid_input(
                    py,
                    format!("{field} = {value} must be > 0"),
                    Some(field),
                    None,
                    Some(value),
                ));
            }
        }
        self.ik.config =
            IkConfig { position_tolerance_m, rotation_tolerance_rad, max_iterations, ..IkConfig::default() };
        let n = self.model.dofs();
        let mut q = [0.0; MAX_DOFS];
        let report =
            self.ik.solve(&self.model, &target, &seed[..n], &mut q[..n]).map_err(|e| ik_error(py, &e))?;
        Ok((
            Array1::from_iter(q[..n].iter().copied()).into_pyarray(py),
            report.iterations,
            report.position_error_m,
            report.rotation_error_rad,
        ))
    }

    /// Velocity IK: joint velocities (dofs,) for the flange twist (6,) (linear, angular; base
    /// frame), and a dict with manipulability, min_singular_value and damping.
    #[pyo3(signature = (q, twist, *, singular_value_threshold=0.05, damping_max=0.05, joint_centering_gain_per_s=0.0))]
    fn velocity_ik<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        twist: &Bound<'py, PyAny>,
        singular_value_threshold: f64,
        damping_max: f64,
        joint_centering_gain_per_s: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let n = self.model.dofs();
        let q = self.read_q(py, "q", q)?;
        let twist = read_vector6(py, "twist", twist)?;
        self.vik.config =
            VelocityIkConfig { singular_value_threshold, damping_max, joint_centering_gain_per_s };
        let mut qdot = [0.0; MAX_DOFS];
        let report = self
            .vik
            .joint_velocity(&self.model, &q[..n], &twist, &mut qdot[..n])
            .map_err(|e| input_error(py, &e))?;
        Ok((Array1::from_iter(qdot[..n].iter().copied()).into_pyarray(py), report_dict(py, &report)?))
    }

    /// Acceleration IK: `qddot = J^#(a - Jdot qdot)` (dofs,), and the conditioning dict.
    #[pyo3(signature = (q, qdot, acceleration, *, singular_value_threshold=0.05, damping_max=0.05))]
    fn acceleration_ik<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        qdot: &Bound<'py, PyAny>,
        acceleration: &Bound<'py, PyAny>,
        singular_value_threshold: f64,
        damping_max: f64,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyDict>)> {
        let n = self.model.dofs();
        let q = self.read_q(py, "q", q)?;
        let qdot = self.read_q(py, "qdot", qdot)?;
        let acceleration = read_vector6(py, "acceleration", acceleration)?;
        self.vik.config =
            VelocityIkConfig { singular_value_threshold, damping_max, joint_centering_gain_per_s: 0.0 };
        let mut qddot = [0.0; MAX_DOFS];
        let report = self
            .vik
            .joint_acceleration(&self.model, &q[..n], &qdot[..n], &acceleration, &mut qddot[..n])
            .map_err(|e| input_error(py, &e))?;
        Ok((Array1::from_iter(qddot[..n].iter().copied()).into_pyarray(py), report_dict(py, &report)?))
    }

    fn __repr__(&self) -> String {
        format!("RobotModel(name={:?}, dofs={})", self.model.name(), self.model.dofs())
    }
}

/// The KUKA LWR-IV model.
#[pyfunction(name = "lwr4")]
fn py_lwr4(py: Python<'_>) -> PyResult<PyRobotModel> {
    lwr4().map(PyRobotModel::new).map_err(|e| model_error(py, &e))
}

/// The KUKA LBR iiwa 7 R800 model.
#[pyfunction(name = "iiwa7")]
fn py_iiwa7(py: Python<'_>) -> PyResult<PyRobotModel> {
    iiwa7().map(PyRobotModel::new).map_err(|e| model_error(py, &e))
}

/// A model from URDF text (the serial chain from the root to the deepest leaf).
#[pyfunction]
fn robot_from_urdf(py: Python<'_>, text: &str) -> PyResult<PyRobotModel> {
    from_urdf(text).map(PyRobotModel::new).map_err(|e| model_error(py, &e))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("IkError", m.py().get_type::<IkError>())?;
    m.add_class::<PyRobotModel>()?;
    m.add_function(wrap_pyfunction!(py_lwr4, m)?)?;
    m.add_function(wrap_pyfunction!(py_iiwa7, m)?)?;
    m.add_function(wrap_pyfunction!(robot_from_urdf, m)?)?;
    Ok(())
}
