//! Bindings of `lissom-frames`: SO(3)/SE(3) maps, motion composition in a moving frame, and
//! `FrameGraph`. Also the array helpers `tracking.rs` shares (4x4 poses, 3-vectors, 3x3).
//!
//! Poses cross the boundary as 4x4 homogeneous matrices `a_from_b`; vectors as numpy (3,).
//! Bad shapes, NaN and non-rigid matrices raise `InvalidInputError` naming the argument.
//! Lookups that cannot be answered (disconnected frames, no transform at that time) raise
//! `FrameLookupError`.
use lissom_frames::{
    motion, se3, so3, FrameError, FrameGraph as RustFrameGraph, FrameMotion, PointMotion, Pose, Rotation,
};
use nalgebra::{Matrix3, Matrix4, Rotation3, Translation3, Vector3, Vector6};
use numpy::ndarray::{Array1, Array2};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn};
use pyo3::prelude::*;

use crate::errors::{invalid_input, LissomError};

pyo3::create_exception!(
    lissom._native,
    FrameLookupError,
    LissomError,
    "A frame-graph lookup that cannot be answered: the frames are not connected, or an edge has \
     no transform at the time asked. Attribute `kind`: 'disconnected', 'time_out_of_range' or \
     'no_data'."
);

pub(crate) fn invalid(py: Python<'_>, field: &str, message: String) -> PyErr {
    invalid_input(py, message, Some(field), None, None)
}

/// `obj` as float64 with exactly `N` entries of `shape`, all finite, row-major.
pub(crate) fn read_fixed<const N: usize>(
    py: Python<'_>,
    field: &str,
    obj: &Bound<'_, PyAny>,
    shape: &[usize],
) -> PyResult<[f64; N]> {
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
    let mut out = [0.0; N];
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
    Ok(out)
}

pub(crate) fn read_vec3(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vector3<f64>> {
    let v: [f64; 3] = read_fixed(py, field, obj, &[3])?;
    Ok(Vector3::from(v))
}

pub(crate) fn read_opt_vec3(
    py: Python<'_>,
    field: &str,
    obj: Option<&Bound<'_, PyAny>>,
) -> PyResult<Vector3<f64>> {
    match obj {
        Some(o) if !o.is_none() => read_vec3(py, field, o),
        _ => Ok(Vector3::zeros()),
    }
}

pub(crate) fn read_mat3(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Matrix3<f64>> {
    let m: [f64; 9] = read_fixed(py, field, obj, &[3, 3])?;
    Ok(Matrix3::from_row_slice(&m))
}

/// Largest deviation from a rotation: max |R^T R - I| and |det R - 1|.
fn rotation_deviation(m: &Matrix3<f64>) -> f64 {
    let orthonormal = (m.transpose() * m - Matrix3::identity()).abs().max();
    orthonormal.max((m.determinant() - 1.0).abs())
}

pub(crate) fn rotation_from(py: Python<'_>, field: &str, m: &Matrix3<f64>) -> PyResult<Rotation> {
    let deviation = rotation_deviation(m);
    if deviation > 1e-6 {
        return Err(invalid_input(
            py,
            format!("{field} is not a rotation: deviation {deviation:.3e} from orthonormal with det +1"),
            Some(field),
            None,
            Some(deviation),
        ));
    }
    Ok(Rotation::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*m)))
}

/// A 4x4 homogeneous rigid transform.
pub(crate) fn read_pose(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Pose> {
    let m: [f64; 16] = read_fixed(py, field, obj, &[4, 4])?;
    let m = Matrix4::from_row_slice(&m);
    let bottom = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
    if bottom != [0.0, 0.0, 0.0, 1.0] {
        return Err(invalid(py, field, format!("{field} must have last row [0, 0, 0, 1], got {bottom:?}")));
    }
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    let rotation = rotation_from(py, field, &r)?;
    Ok(Pose::from_parts(Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rotation))
}

pub(crate) fn pose_array<'py>(py: Python<'py>, pose: &Pose) -> Bound<'py, PyArray2<f64>> {
    let m = pose.to_homogeneous();
    Array2::from_shape_fn((4, 4), |(i, j)| m[(i, j)]).into_pyarray(py)
}

pub(crate) fn vec3_array<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    Array1::from_vec(vec![v.x, v.y, v.z]).into_pyarray(py)
}

pub(crate) fn mat_array<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    m: &nalgebra::SMatrix<f64, R, C>,
    rows: usize,
    cols: usize,
) -> Bound<'py, PyArray2<f64>> {
    Array2::from_shape_fn((rows.min(R), cols.min(C)), |(i, j)| m[(i, j)]).into_pyarray(py)
}

fn frame_error(py: Python<'_>, e: &FrameError) -> PyErr {
    let kind = match e {
        FrameError::Disconnected { .. } => Some("disconnected"),
        FrameError::TimeOutOfRange { .. } => Some("time_out_of_range"),
        FrameError::NoData { .. } => Some("no_data"),
        _ => None,
    };
    match kind {
        Some(kind) => {
            let err = FrameLookupError::new_err(e.to_string());
            // Setting an attribute on a fresh exception cannot fail short of memory exhaustion.
            let _ = err.value(py).setattr("kind", kind);
            err
        }
        None => {
            let (field, value) = match *e {
                FrameError::InvalidValue { name, value } => (name, Some(value)),
                FrameError::NonIncreasingTime { t_s, .. } => ("t_s", Some(t_s)),
                FrameError::InvalidName { len } => ("name", Some(len as f64)),
                FrameError::Full { capacity, .. } => ("name", Some(capacity as f64)),
                _ => ("name", None),
            };
            invalid_input(py, e.to_string(), Some(field), None, value)
        }
    }
}

/// `so3_exp(rotation_vector)`: the 3x3 rotation of a rotation vector (rad).
#[pyfunction]
fn so3_exp<'py>(py: Python<'py>, rotation_vector: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let phi = read_vec3(py, "rotation_vector", rotation_vector)?;
    let r = so3::exp(&phi).to_rotation_matrix();
    Ok(mat_array(py, r.matrix(), 3, 3))
}

/// `so3_log(rotation)`: the rotation vector (rad, angle in [0, pi]) of a 3x3 rotation.
#[pyfunction]
fn so3_log<'py>(py: Python<'py>, rotation: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let m = read_mat3(py, "rotation", rotation)?;
    let r = rotation_from(py, "rotation", &m)?;
    Ok(vec3_array(py, &so3::log(&r)))
}

/// `so3_left_jacobian(rotation_vector)`: J_l with exp(phi + d) ~= exp(J_l d) exp(phi).
#[pyfunction]
fn so3_left_jacobian<'py>(
    py: Python<'py>,
    rotation_vector: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let phi = read_vec3(py, "rotation_vector", rotation_vector)?;
    Ok(mat_array(py, &so3::left_jacobian(&phi), 3, 3))
}

/// `se3_exp(twist)`: the 4x4 pose of a twist [rho (m); phi (rad)].
#[pyfunction]
fn se3_exp<'py>(py: Python<'py>, twist: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let t: [f64; 6] = read_fixed(py, "twist", twist, &[6])?;
    Ok(pose_array(py, &se3::exp(&Vector6::from(t))))
}

/// `se3_log(pose)`: the twist [rho (m); phi (rad)] of a 4x4 pose.
#[pyfunction]
fn se3_log<'py>(py: Python<'py>, pose: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let p = read_pose(py, "pose", pose)?;
    let t = se3::log(&p);
    Ok(Array1::from_vec(t.as_slice().to_vec()).into_pyarray(py))
}

#[allow(clippy::too_many_arguments)]
fn read_frame_motion(
    py: Python<'_>,
    parent_from_frame: &Bound<'_, PyAny>,
    linear_velocity: Option<&Bound<'_, PyAny>>,
    angular_velocity: Option<&Bound<'_, PyAny>>,
    linear_acceleration: Option<&Bound<'_, PyAny>>,
    angular_acceleration: Option<&Bound<'_, PyAny>>,
    prefix: &str,
) -> PyResult<FrameMotion> {
    let name = |s: &str| format!("{prefix}{s}");
    Ok(FrameMotion {
        parent_from_frame: read_pose(py, &name("parent_from_frame"), parent_from_frame)?,
        linear_velocity_m_s: read_opt_vec3(py, &name("linear_velocity"), linear_velocity)?,
        angular_velocity_rad_s: read_opt_vec3(py, &name("angular_velocity"), angular_velocity)?,
        linear_acceleration_m_s2: read_opt_vec3(py, &name("linear_acceleration"), linear_acceleration)?,
        angular_acceleration_rad_s2: read_opt_vec3(py, &name("angular_acceleration"), angular_acceleration)?,
    })
}

type PointTuple<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

fn point_tuple<'py>(py: Python<'py>, p: &PointMotion) -> PointTuple<'py> {
    (vec3_array(py, &p.position_m), vec3_array(py, &p.velocity_m_s), vec3_array(py, &p.acceleration_m_s2))
}

/// A point's position, velocity and acceleration from the `point_*` arguments.
fn read_point_motion(
    py: Python<'_>,
    position: &Bound<'_, PyAny>,
    velocity: Option<&Bound<'_, PyAny>>,
    acceleration: Option<&Bound<'_, PyAny>>,
) -> PyResult<PointMotion> {
    Ok(PointMotion {
        position_m: read_vec3(py, "point_position", position)?,
        velocity_m_s: read_opt_vec3(py, "point_velocity", velocity)?,
        acceleration_m_s2: read_opt_vec3(py, "point_acceleration", acceleration)?,
    })
}

/// The motion in the parent frame of a point whose motion relative to a moving frame is given
/// in that frame. Returns (position, velocity, acceleration), each (3,).
#[pyfunction]
#[pyo3(signature = (
    parent_from_frame, *, linear_velocity=None, angular_velocity=None, linear_acceleration=None,
    angular_acceleration=None, point_position, point_velocity=None, point_acceleration=None
))]
#[allow(clippy::too_many_arguments)]
fn point_in_parent<'py>(
    py: Python<'py>,
    parent_from_frame: &Bound<'py, PyAny>,
    linear_velocity: Option<&Bound<'py, PyAny>>,
    angular_velocity: Option<&Bound<'py, PyAny>>,
    linear_acceleration: Option<&Bound<'py, PyAny>>,
    angular_acceleration: Option<&Bound<'py, PyAny>>,
    point_position: &Bound<'py, PyAny>,
    point_velocity: Option<&Bound<'py, PyAny>>,
    point_acceleration: Option<&Bound<'py, PyAny>>,
) -> PyResult<PointTuple<'py>> {
    let frame = read_frame_motion(
        py,
        parent_from_frame,
        linear_velocity,
        angular_velocity,
        linear_acceleration,
        angular_acceleration,
        "",
    )?;
    let point = read_point_motion(py, point_position, point_velocity, point_acceleration)?;
    Ok(point_tuple(py, &motion::point_in_parent(&frame, &point)))
}

/// The inverse of `point_in_parent`: a point's motion relative to the moving frame, in it.
#[pyfunction]
#[pyo3(signature = (
    parent_from_frame, *, linear_velocity=None, angular_velocity=None, linear_acceleration=None,
    angular_acceleration=None, point_position, point_velocity=None, point_acceleration=None
))]
#[allow(clippy::too_many_arguments)]
fn point_in_frame<'py>(
    py: Python<'py>,
    parent_from_frame: &Bound<'py, PyAny>,
    linear_velocity: Option<&Bound<'py, PyAny>>,
    angular_velocity: Option<&Bound<'py, PyAny>>,
    linear_acceleration: Option<&Bound<'py, PyAny>>,
    angular_acceleration: Option<&Bound<'py, PyAny>>,
    point_position: &Bound<'py, PyAny>,
    point_velocity: Option<&Bound<'py, PyAny>>,
    point_acceleration: Option<&Bound<'py, PyAny>>,
) -> PyResult<PointTuple<'py>> {
    let frame = read_frame_motion(
        py,
        parent_from_frame,
        linear_velocity,
        angular_velocity,
        linear_acceleration,
        angular_acceleration,
        "",
    )?;
    let point = read_point_motion(py, point_position, point_velocity, point_acceleration)?;
    Ok(point_tuple(py, &motion::point_in_frame(&frame, &point)))
}

type MotionTuple<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

pub(crate) fn motion_tuple<'py>(py: Python<'py>, m: &FrameMotion) -> MotionTuple<'py> {
    (
        pose_array(py, &m.parent_from_frame),
        vec3_array(py, &m.linear_velocity_m_s),
        vec3_array(py, &m.angular_velocity_rad_s),
        vec3_array(py, &m.linear_acceleration_m_s2),
        vec3_array(py, &m.angular_acceleration_rad_s2),
    )
}

/// Composes the motion of frame F in P with the motion of C in F (given in F): returns the
/// motion of C in P as (parent_from_child, linear_velocity, angular_velocity,
/// linear_acceleration, angular_acceleration).
#[pyfunction]
#[pyo3(signature = (
    parent_from_frame, frame_from_child, *, linear_velocity=None, angular_velocity=None,
    linear_acceleration=None, angular_acceleration=None, child_linear_velocity=None,
    child_angular_velocity=None, child_linear_acceleration=None, child_angular_acceleration=None
))]
#[allow(clippy::too_many_arguments)]
fn compose_motion<'py>(
    py: Python<'py>,
    parent_from_frame: &Bound<'py, PyAny>,
    frame_from_child: &Bound<'py, PyAny>,
    linear_velocity: Option<&Bound<'py, PyAny>>,
    angular_velocity: Option<&Bound<'py, PyAny>>,
    linear_acceleration: Option<&Bound<'py, PyAny>>,
    angular_acceleration: Option<&Bound<'py, PyAny>>,
    child_linear_velocity: Option<&Bound<'py, PyAny>>,
    child_angular_velocity: Option<&Bound<'py, PyAny>>,
    child_linear_acceleration: Option<&Bound<'py, PyAny>>,
    child_angular_acceleration: Option<&Bound<'py, PyAny>>,
) -> PyResult<MotionTuple<'py>> {
    let outer = read_frame_motion(
        py,
        parent_from_frame,
        linear_velocity,
        angular_velocity,
        linear_acceleration,
        angular_acceleration,
        "",
    )?;
    let inner = FrameMotion {
        parent_from_frame: read_pose(py, "frame_from_child", frame_from_child)?,
        linear_velocity_m_s: read_opt_vec3(py, "child_linear_velocity", child_linear_velocity)?,
        angular_velocity_rad_s: read_opt_vec3(py, "child_angular_velocity", child_angular_velocity)?,
        linear_acceleration_m_s2: read_opt_vec3(py, "child_linear_acceleration", child_linear_acceleration)?,
        angular_acceleration_rad_s2: read_opt_vec3(
            py,
            "child_angular_acceleration",
            child_angular_acceleration,
        )?,
    };
    Ok(motion_tuple(py, &motion::compose(&outer, &inner)))
}

/// A fixed-capacity tree of named frames with static or time-stamped edges.
#[pyclass(module = "lissom._native", name = "FrameGraph", subclass)]
pub struct PyFrameGraph {
    inner: Box<RustFrameGraph>,
}

impl PyFrameGraph {
    fn id(&self, py: Python<'_>, name: &str) -> PyResult<lissom_frames::FrameId> {
        self.inner.id(name).map_err(|e| frame_error(py, &e))
    }
}

#[pymethods]
impl PyFrameGraph {
    #[new]
    #[pyo3(signature = (*, max_extrapolation_s=0.0))]
    fn new(py: Python<'_>, max_extrapolation_s: f64) -> PyResult<Self> {
        let graph = RustFrameGraph::new(max_extrapolation_s).map_err(|e| frame_error(py, &e))?;
        Ok(Self { inner: Box::new(graph) })
    }

    /// Adds a root frame.
    fn add_root(&mut self, py: Python<'_>, name: &str) -> PyResult<()> {
        self.inner.add_root(name).map(|_| ()).map_err(|e| frame_error(py, &e))
    }

    /// Adds a frame fixed to `parent` by the 4x4 `parent_from_frame`.
    fn add_static(
        &mut self,
        py: Python<'_>,
        name: &str,
        parent: &str,
        parent_from_frame: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let parent = self.id(py, parent)?;
        let pose = read_pose(py, "parent_from_frame", parent_from_frame)?;
        self.inner.add_static(name, parent, &pose).map(|_| ()).map_err(|e| frame_error(py, &e))
    }

    /// Adds a frame that moves relative to `parent`; give it transforms with `set_transform`.
    fn add_stamped(&mut self, py: Python<'_>, name: &str, parent: &str) -> PyResult<()> {
        let parent = self.id(py, parent)?;
        self.inner.add_stamped(name, parent).map(|_| ()).map_err(|e| frame_error(py, &e))
    }

    /// Replaces the transform of a static frame.
    fn set_static(
        &mut self,
        py: Python<'_>,
        name: &str,
        parent_from_frame: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let id = self.id(py, name)?;
        let pose = read_pose(py, "parent_from_frame", parent_from_frame)?;
        self.inner.set_static(id, &pose).map_err(|e| frame_error(py, &e))
    }

    /// Appends a transform stamped `t_s` (strictly increasing per frame).
    fn set_transform(
        &mut self,
        py: Python<'_>,
        name: &str,
        t_s: f64,
        parent_from_frame: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        let id = self.id(py, name)?;
        let pose = read_pose(py, "parent_from_frame", parent_from_frame)?;
        self.inner.set_transform(id, t_s, &pose).map_err(|e| frame_error(py, &e))
    }

    /// The 4x4 transform `a_from_b` at `t_s`.
    fn lookup<'py>(
        &self,
        py: Python<'py>,
        a: &str,
        b: &str,
        t_s: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let pose = self.inner.lookup_by_name(a, b, t_s).map_err(|e| frame_error(py, &e))?;
        Ok(pose_array(py, &pose))
    }

    /// The parent's name, or None for a root.
    fn parent(&self, py: Python<'_>, name: &str) -> PyResult<Option<String>> {
        let id = self.id(py, name)?;
        match self.inner.parent(id).map_err(|e| frame_error(py, &e))? {
            Some(p) => Ok(Some(self.inner.name(p).map_err(|e| frame_error(py, &e))?.to_string())),
            None => Ok(None),
        }
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __contains__(&self, name: &str) -> bool {
        self.inner.id(name).is_ok()
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("FrameLookupError", py.get_type::<FrameLookupError>())?;
    m.add("MAX_FRAMES", lissom_frames::MAX_FRAMES)?;
    m.add("FRAME_HISTORY_LEN", lissom_frames::HISTORY_LEN)?;
    m.add_class::<PyFrameGraph>()?;
    m.add_function(wrap_pyfunction!(so3_exp, m)?)?;
    m.add_function(wrap_pyfunction!(so3_log, m)?)?;
    m.add_function(wrap_pyfunction!(so3_left_jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(se3_exp, m)?)?;
    m.add_function(wrap_pyfunction!(se3_log, m)?)?;
    m.add_function(wrap_pyfunction!(point_in_parent, m)?)?;
    m.add_function(wrap_pyfunction!(point_in_frame, m)?)?;
    m.add_function(wrap_pyfunction!(compose_motion, m)?)?;
    Ok(())
}
