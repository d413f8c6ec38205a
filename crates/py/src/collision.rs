//! Bindings of `lissom-collision`: `CollisionWorld` (the arm, the static obstacles and the
//! person), its clearance query and the two swept checks.
//!
//! Poses cross as 4x4 `a_from_b` matrices, points as (3,), joint vectors as (dofs,), paths as
//! (n, dofs). Results are plain dicts that `lissom.collision` turns into dataclasses. Bad
//! input raises `InvalidInputError` naming the argument.
use lissom_collision::{
    clearance_arm_scene, sweep_arm_path, sweep_arm_trajectory, Arm, BodyPart, CollisionError, HumanBody,
    HumanJoints, HumanRadii, Obstacle, Other, PosedArm, Proximity, Scene, SweepConfig, SweepReport,
    Violation, WorldBox, WorldCapsule,
};
use lissom_kinematics::MAX_DOFS;
use nalgebra::{IsometryMatrix3, Point3};
use numpy::ndarray::Array1;
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::invalid_input;
use crate::frames::{invalid, read_fixed, read_pose, read_vec3};
use crate::robot::PyRobotModel;

/// Names of the human joint points, in the row order of `set_human(joints)`.
pub const HUMAN_JOINT_NAMES: [&str; 11] = [
    "head",
    "neck",
    "pelvis",
    "shoulder_left",
    "shoulder_right",
    "elbow_left",
    "elbow_right",
    "wrist_left",
    "wrist_right",
    "hand_left",
    "hand_right",
];

pub(crate) fn collision_error(py: Python<'_>, e: &CollisionError) -> PyErr {
    let (field, index, value) = match *e {
        CollisionError::NotFinite { field, index, value } => (Some(field), Some(index), Some(value)),
        CollisionError::WrongLength { field, actual, .. } => (Some(field), None, Some(actual as f64)),
        CollisionError::OutOfRange { field, value, .. } => (Some(field), None, Some(value)),
        CollisionError::Kinematics(lissom_kinematics::InputError::NotFinite { argument, index, value }) => {
            (Some(argument), Some(index), Some(value))
        }
        _ => (None, None, None),
    };
    invalid_input(py, e.to_string(), field, index, value)
}

/// The arm, obstacles and person, with a posed-arm buffer for queries.
#[pyclass(module = "lissom._native", name = "CollisionWorld")]
pub struct PyCollisionWorld {
    pub(crate) arm: Arm,
    pub(crate) scene: Scene,
    posed: PosedArm,
}

/// A (n, m) float64 array, every entry finite, row-major.
pub(crate) fn read_matrix(
    py: Python<'_>,
    field: &str,
    obj: &Bound<'_, PyAny>,
    columns: usize,
) -> PyResult<Vec<f64>> {
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> =
        obj.extract().map_err(|e| invalid(py, field, format!("{field} must be an array of numbers: {e}")))?;
    let view = array.as_array();
    let shape = view.shape().to_vec();
    let ok = match shape.as_slice() {
        [_, m] => *m == columns,
        [m] => *m == columns,
        _ => false,
    };
    if !ok || view.is_empty() {
        return Err(invalid(
            py,
            field,
            format!("{field} must have shape (n, {columns}), got shape {shape:?}"),
        ));
    }
    let mut out = Vec::with_capacity(view.len());
    for (i, &x) in view.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid_input(
                py,
                format!("{field}[{i}] = {x} is not finite"),
                Some(field),
                Some(i),
                Some(x),
            ));
        }
        out.push(x);
    }
    Ok(out)
}

fn to_kinematics_pose(pose: &lissom_frames::Pose) -> lissom_collision::Pose {
    IsometryMatrix3::from_parts(pose.translation, pose.rotation.to_rotation_matrix())
}

fn point_array<'py>(py: Python<'py>, p: &Point3<f64>) -> Bound<'py, numpy::PyArray1<f64>> {
    Array1::from_vec(vec![p.x, p.y, p.z]).into_pyarray(py)
}

/// What an arm link is close to: `("human", part name)`, `("obstacle", index)` or
/// `("link", index)`.
fn other_pair<'py>(py: Python<'py>, other: Other) -> PyResult<(&'static str, Bound<'py, PyAny>)> {
    Ok(match other {
        Other::Human(part) => ("human", part.name().into_pyobject(py)?.into_any()),
        Other::Obstacle(i) => ("obstacle", i.into_pyobject(py)?.into_any()),
        Other::Link(l) => ("link", l.into_pyobject(py)?.into_any()),
    })
}

fn proximity_dict<'py>(py: Python<'py>, p: &Proximity) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("distance_m", p.distance_m)?;
    d.set_item("link", p.link)?;
    let (kind, other) = other_pair(py, p.other)?;
    d.set_item("other_kind", kind)?;
    d.set_item("other", other)?;
    d.set_item("point_on_arm_in_world", point_array(py, &p.point_on_arm_in_world))?;
    d.set_item("point_on_other_in_world", point_array(py, &p.point_on_other_in_world))?;
    Ok(d)
}

pub(crate) fn violation_dict<'py>(py: Python<'py>, v: &Violation) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("at", v.at)?;
    d.set_item("certain", v.certain)?;
    d.set_item("interval", v.interval)?;
    d.set_item("link", v.link)?;
    let (kind, other) = other_pair(py, v.other)?;
    d.set_item("other_kind", kind)?;
    d.set_item("other", other)?;
    d.set_item("clearance_m", v.clearance_m)?;
    d.set_item("required_m", v.required_m)?;
    Ok(d)
}

fn report_dict<'py>(py: Python<'py>, r: &SweepReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match &r.first_violation {
        Some(v) => d.set_item("first_violation", violation_dict(py, v)?)?,
        None => d.set_item("first_violation", py.None())?,
    }
    d.set_item("min_slack_m", r.min_slack_m)?;
    d.set_item("samples", r.samples)?;
    Ok(d)
}

/// Margins from keyword arguments, checked by the Rust side when used.
pub(crate) fn sweep_config(
    human_margin_m: f64,
    obstacle_margin_m: f64,
    self_margin_m: Option<f64>,
    human_speed_m_s: f64,
    max_bisections: u32,
) -> SweepConfig {
    SweepConfig { human_margin_m, obstacle_margin_m, self_margin_m, human_speed_m_s, max_bisections }
}

impl PyCollisionWorld {
    fn read_q(&self, py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<[f64; MAX_DOFS]> {
        let values = read_matrix(py, field, obj, self.arm.dofs())?;
        if values.len() != self.arm.dofs() {
            return Err(invalid(py, field, format!("{field} must have shape ({},)", self.arm.dofs())));
        }
        let mut q = [0.0; MAX_DOFS];
        q[..values.len()].copy_from_slice(&values);
        Ok(q)
    }
}

#[pymethods]
impl PyCollisionWorld {
    #[new]
    #[pyo3(signature = (arm, world_from_base))]
    fn py_new(
        py: Python<'_>,
        arm: PyRef<'_, PyRobotModel>,
        world_from_base: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let pose = to_kinematics_pose(&read_pose(py, "world_from_base", world_from_base)?);
        let arm = Arm::new(arm.model().clone(), pose).map_err(|e| collision_error(py, &e))?;
        Ok(Self { arm, scene: Scene::default(), posed: PosedArm::new() })
    }

    /// Number of joints.
    #[getter]
    fn dofs(&self) -> usize {
        self.arm.dofs()
    }

    /// Number of static obstacles.
    #[getter]
    fn obstacle_count(&self) -> usize {
        self.scene.obstacles.len()
    }

    /// Self-collision link pairs.
    #[getter]
    fn self_collision_pairs(&self) -> Vec<(usize, usize)> {
        self.arm.self_collision_pairs().to_vec()
    }

    /// Adds a box obstacle; returns its index.
    fn add_box(
        &mut self,
        py: Python<'_>,
        world_from_box: &Bound<'_, PyAny>,
        half_extents_m: &Bound<'_, PyAny>,
    ) -> PyResult<usize> {
        let pose = to_kinematics_pose(&read_pose(py, "world_from_box", world_from_box)?);
        let half = read_vec3(py, "half_extents_m", half_extents_m)?;
        let b = WorldBox::new(pose, half).map_err(|e| collision_error(py, &e))?;
        self.scene.obstacles.push(Obstacle::Box(b));
        Ok(self.scene.obstacles.len() - 1)
    }

    /// Adds a capsule obstacle; returns its index.
    fn add_capsule(
        &mut self,
        py: Python<'_>,
        a_in_world: &Bound<'_, PyAny>,
        b_in_world: &Bound<'_, PyAny>,
        radius_m: f64,
    ) -> PyResult<usize> {
        let a = Point3::from(read_vec3(py, "a_in_world", a_in_world)?);
        let b = Point3::from(read_vec3(py, "b_in_world", b_in_world)?);
        let c = WorldCapsule::new(a, b, radius_m).map_err(|e| collision_error(py, &e))?;
        self.scene.obstacles.push(Obstacle::Capsule(c));
        Ok(self.scene.obstacles.len() - 1)
    }

    /// Removes every obstacle.
    fn clear_obstacles(&mut self) {
        self.scene.obstacles.clear();
    }

    /// Sets the person from joint points (11, 3) in `HUMAN_JOINT_NAMES` order and radii
    /// (head, torso, upper arm, forearm, hand) [m].
    fn set_human(
        &mut self,
        py: Python<'_>,
        joints: &Bound<'_, PyAny>,
        radii: &Bound<'_, PyAny>,
    ) -> PyResult<()> {
        // Finiteness is checked by `HumanBody::from_joints`, whose error names the joint.
        let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = joints
            .extract()
            .map_err(|e| invalid(py, "joints", format!("joints must be an array of numbers: {e}")))?;
        let view = array.as_array();
        if view.shape() != [11, 3] {
            return Err(invalid(
                py,
                "joints",
                format!("joints must have shape (11, 3), got {:?}", view.shape()),
            ));
        }
        let j: Vec<f64> = view.iter().copied().collect();
        let r: [f64; 5] = read_fixed(py, "radii", radii, &[5])?;
        let p = |k: usize| Point3::new(j[3 * k], j[3 * k + 1], j[3 * k + 2]);
        let joints = HumanJoints {
            head: p(0),
            neck: p(1),
            pelvis: p(2),
            shoulder_left: p(3),
            shoulder_right: p(4),
            elbow_left: p(5),
            elbow_right: p(6),
            wrist_left: p(7),
            wrist_right: p(8),
            hand_left: p(9),
            hand_right: p(10),
        };
        let radii =
            HumanRadii { head_m: r[0], torso_m: r[1], upper_arm_m: r[2], forearm_m: r[3], hand_m: r[4] };
        self.scene.human =
            Some(HumanBody::from_joints(&joints, &radii).map_err(|e| collision_error(py, &e))?);
        Ok(())
    }

    /// Removes the person.
    fn clear_human(&mut self) {
        self.scene.human = None;
    }

    /// The person's capsules: list of (part name, a (3,), b (3,), radius_m); empty without one.
    #[allow(clippy::type_complexity)]
    fn human_capsules<'py>(
        &self,
        py: Python<'py>,
    ) -> Vec<(&'static str, Bound<'py, numpy::PyArray1<f64>>, Bound<'py, numpy::PyArray1<f64>>, f64)> {
        let Some(human) = &self.scene.human else { return Vec::new() };
        BodyPart::ALL
            .iter()
            .map(|&part| {
                let c = human.capsule(part);
                (
                    part.name(),
                    point_array(py, &c.a_in_world()),
                    point_array(py, &c.b_in_world()),
                    c.radius_m(),
                )
            })
            .collect()
    }

    /// Distances at `q`: dict with `human`, `obstacles`, `self_collision` (each None or a dict
    /// of distance_m, link, other_kind, other, point_on_arm_in_world, point_on_other_in_world).
    #[pyo3(signature = (q, *, check_self=false))]
    fn clearance<'py>(
        &mut self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        check_self: bool,
    ) -> PyResult<Bound<'py, PyDict>> {
        let q = self.read_q(py, "q", q)?;
        self.arm.pose(&q[..self.arm.dofs()], &mut self.posed).map_err(|e| collision_error(py, &e))?;
        let c = clearance_arm_scene(&self.arm, &self.posed, &self.scene, check_self);
        let d = PyDict::new(py);
        for (key, p) in [("human", c.human), ("obstacles", c.obstacles), ("self_collision", c.self_collision)]
        {
            match p {
                Some(p) => d.set_item(key, proximity_dict(py, &p)?)?,
                None => d.set_item(key, py.None())?,
            }
        }
        Ok(d)
    }

    /// Swept check of a path (n, dofs) joined by straight joint-space lines.
    #[pyo3(signature = (configurations, *, human_margin_m, obstacle_margin_m, self_margin_m=None, max_bisections=6))]
    fn sweep_path<'py>(
        &self,
        py: Python<'py>,
        configurations: &Bound<'py, PyAny>,
        human_margin_m: f64,
        obstacle_margin_m: f64,
        self_margin_m: Option<f64>,
        max_bisections: u32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let rows = read_matrix(py, "configurations", configurations, self.arm.dofs())?;
        let config = sweep_config(human_margin_m, obstacle_margin_m, self_margin_m, 0.0, max_bisections);
        let report =
            sweep_arm_path(&self.arm, &self.scene, &rows, &config).map_err(|e| collision_error(py, &e))?;
        report_dict(py, &report)
    }

    /// Swept check of `trajectory(t_s) -> q` over `[t_start_s, t_start_s + horizon_s]`.
    #[pyo3(signature = (trajectory, t_start_s, horizon_s, step_s, *, human_margin_m, obstacle_margin_m,
                        self_margin_m=None, human_speed_m_s=0.0, max_bisections=6))]
    #[allow(clippy::too_many_arguments)]
    fn sweep_trajectory<'py>(
        &self,
        py: Python<'py>,
        trajectory: &Bound<'py, PyAny>,
        t_start_s: f64,
        horizon_s: f64,
        step_s: f64,
        human_margin_m: f64,
        obstacle_margin_m: f64,
        self_margin_m: Option<f64>,
        human_speed_m_s: f64,
        max_bisections: u32,
    ) -> PyResult<Bound<'py, PyDict>> {
        let dofs = self.arm.dofs();
        let config =
            sweep_config(human_margin_m, obstacle_margin_m, self_margin_m, human_speed_m_s, max_bisections);
        // A Python error inside the callback is kept and re-raised; the sample is NaN so the
        // sweep stops at once.
        let mut failure: Option<PyErr> = None;
        let sample = |t: f64, q: &mut [f64]| {
            if failure.is_some() {
                q.fill(f64::NAN);
                return;
            }
            let result = trajectory
                .call1((t,))
                .and_then(|out| read_matrix(py, "trajectory(t)", &out, dofs))
                .and_then(|values| {
                    if values.len() == dofs {
                        Ok(values)
                    } else {
                        Err(invalid(
                            py,
                            "trajectory(t)",
                            format!("trajectory(t) must return shape ({dofs},)"),
                        ))
                    }
                });
            match result {
                Ok(values) => q.copy_from_slice(&values),
                Err(e) => {
                    failure = Some(e);
                    q.fill(f64::NAN);
                }
            }
        };
        let result =
            sweep_arm_trajectory(&self.arm, &self.scene, sample, t_start_s, horizon_s, step_s, &config);
        if let Some(e) = failure {
            return Err(e);
        }
        let report = result.map_err(|e| collision_error(py, &e))?;
        report_dict(py, &report)
    }

    fn __repr__(&self) -> String {
        format!(
            "CollisionWorld(arm={:?}, obstacles={}, human={})",
            self.arm.model().name(),
            self.scene.obstacles.len(),
            self.scene.human.is_some()
        )
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyCollisionWorld>()?;
    m.add("HUMAN_JOINT_NAMES", HUMAN_JOINT_NAMES.to_vec())?;
    m.add("BODY_PART_NAMES", BodyPart::ALL.iter().map(|p| p.name()).collect::<Vec<_>>())?;
    let d = HumanRadii::default();
    m.add("DEFAULT_HUMAN_RADII", vec![d.head_m, d.torso_m, d.upper_arm_m, d.forearm_m, d.hand_m])?;
    Ok(())
}
