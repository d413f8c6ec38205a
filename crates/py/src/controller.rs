//! Bindings of `lissom-controller`: `Controller`, `ControllerCommand` and `JointPlan`.
//!
//! `Controller.step(...)` converts the observation (numpy arrays, lists of measurements, a
//! human dict) into the Rust `Observation`, runs `Controller::step`, and returns a
//! `ControllerCommand`. The conversion allocates (it is Python); the Rust step does not. The
//! time spent inside the Rust step is measured here, outside the controller crate, and
//! reported as `ControllerCommand.step_ns` for benchmarks.
use std::time::Instant;

use lissom_collision::{Arm, Pose};
use lissom_controller::{
    model_with_tool, BodyCapsule, CapsuleKind, CollisionClearance, Command, ControlPrimitive,
    Controller as RustController, ControllerConfig, EventKind, Human, JointTrajectory, Mode, Observation,
    PlanUpdate, Replanner, Status, StopCondition, SupervisorState, TaskFrame, Vec3, VisionMeasurement,
    DEFAULT_GRIPPER_LINKS, MAX_BODY_CAPSULES,
};
use lissom_kinematics::Capsule;
use lissom_planner::{
    PlannerReplanner, ReplanError, RrtConnect, RrtConnectConfig, TimingConfig, WaypointTiming,
};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::collision::{sweep_config, PyCollisionWorld};
use crate::errors::invalid_input;
use crate::frames::{invalid, read_vec3};
use crate::planner::{plan_error, timing_error, PathPlanningError};
use crate::robot::PyRobotModel;
use lissom_tracking::PositionTrackerConfig;

fn read_vector(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<f64>> {
    let v: Vec<f64> = obj
        .extract()
        .map_err(|e| invalid(py, field, format!("{field} must be a sequence of {n} numbers: {e}")))?;
    if v.len() != n {
        return Err(invalid(py, field, format!("{field} must have {n} entries, got {}", v.len())));
    }
    Ok(v)
}

fn status_name(s: Status) -> &'static str {
    match s {
        Status::Idle => "idle",
        Status::Executing => "executing",
        Status::Done => "done",
        Status::Suspended => "suspended",
        Status::Replanning => "replanning",
        Status::StopExternalTorque => "stop_external_torque",
        Status::StopCollisionPredicted => "stop_collision_predicted",
        Status::FaultNonFinite => "fault_non_finite",
        Status::FaultLateCycle => "fault_late_cycle",
        Status::FaultMissedCycle => "fault_missed_cycle",
        Status::FaultTimeNotIncreasing => "fault_time_not_increasing",
        Status::FaultPlanLimits => "fault_plan_limits",
        Status::FaultPlanStart => "fault_plan_start",
        Status::FaultObservationShape => "fault_observation_shape",
        Status::FaultFollowingError => "fault_following_error",
        Status::FaultPlanTooLong => "fault_plan_too_long",
        Status::FaultInternal => "fault_internal",
        Status::FaultPlanTimePast => "fault_plan_time_past",
        Status::FaultNotArrived => "fault_not_arrived",
    }
}

fn state_name(s: SupervisorState) -> &'static str {
    match s {
        SupervisorState::Idle => "idle",
        SupervisorState::Executing => "executing",
        SupervisorState::Suspended => "suspended",
        SupervisorState::Stopping => "stopping",
        SupervisorState::Stopped => "stopped",
        SupervisorState::Replanning => "replanning",
        SupervisorState::Done => "done",
    }
}

fn mode_name(m: Option<Mode>) -> Option<&'static str> {
    m.map(|m| match m {
        Mode::TargetTracking => "target_tracking",
        Mode::TrajectoryTracking => "trajectory_tracking",
        Mode::TrajectorySwitch => "trajectory_switch",
    })
}

fn event_name(k: EventKind) -> &'static str {
    match k {
        EventKind::Started => "started",
        EventKind::PlanAccepted => "plan_accepted",
        EventKind::PlanRejected => "plan_rejected",
        EventKind::SwitchScheduled => "switch_scheduled",
        EventKind::Switched => "switched",
        EventKind::PrimitiveStarted => "primitive_started",
        EventKind::Suspended => "suspended",
        EventKind::Resumed => "resumed",
        EventKind::StopBegan => "stop_began",
        EventKind::Stopped => "stopped",
        EventKind::ReplanRequested => "replan_requested",
        EventKind::Done => "done",
        EventKind::Fault => "fault",
        EventKind::SpeedFactor => "speed_factor",
        EventKind::TorqueOverThreshold => "torque_over_threshold",
        EventKind::Reset => "reset",
    }
}

/// A main trajectory in joint space (jerk-limited pieces), for `Controller.step(new_plan=...)`.
#[pyclass(module = "lissom._native", name = "JointPlan")]
pub struct PyJointPlan {
    inner: JointTrajectory,
}

#[pymethods]
impl PyJointPlan {
    /// Duration [s].
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }

    /// Number of pieces.
    #[getter]
    fn n_pieces(&self) -> usize {
        self.inner.n_pieces()
    }

    /// This plan followed by `other`, which must start where this one ends.
    fn then(&self, py: Python<'_>, other: PyRef<'_, PyJointPlan>) -> PyResult<PyJointPlan> {
        self.inner
            .then(&other.inner)
            .map(|inner| PyJointPlan { inner })
            .map_err(|e| invalid(py, "other", e.to_string()))
    }

    /// `(q, qd, qdd)` at `t_s`.
    fn sample<'py>(&self, py: Python<'py>, t_s: f64) -> ArrayTriple<'py> {
        let mut s = lissom_controller::JointState::zero();
        self.inner.sample(t_s, &mut s);
        let n = self.inner.dofs();
        (
            PyArray1::from_slice(py, &s.q[..n]),
            PyArray1::from_slice(py, &s.qd[..n]),
            PyArray1::from_slice(py, &s.qdd[..n]),
        )
    }
}

type ArrayTriple<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// What one `Controller.step` commands.
#[pyclass(module = "lissom._native", name = "ControllerCommand", get_all)]
pub struct PyCommand {
    /// Joint positions for the next cycle [rad].
    q: Py<PyArray1<f64>>,
    /// Joint velocities [rad/s].
    qd: Py<PyArray1<f64>>,
    /// Joint accelerations [rad/s^2].
    qdd: Py<PyArray1<f64>>,
    /// Status name.
    status: &'static str,
    /// Status code (negative: fault).
    status_code: i32,
    /// Supervisor state.
    state: &'static str,
    /// Mode of the active primitive.
    mode: Option<&'static str>,
    /// Index of the active primitive.
    primitive: Option<usize>,
    /// `(t_s, kind, detail)` of the newest event.
    last_event: Option<(f64, &'static str, i32)>,
    /// Speed factor of the time law.
    speed_factor: f64,
    /// Smallest distance from the arm to the person now [m].
    clearance_m: f64,
    /// Speed and separation monitoring's slack beyond the protective separation distance
    /// [m]: the arm stops below 0.
    separation_slack_m: f64,
    /// The hand-over's plain clearance slack of the gripper [m] (infinite outside it): the
    /// arm stops below 0.
    handover_slack_m: f64,
    /// Whether a new plan is requested.
    replan_requested: bool,
    /// The active primitive's task frame: `"robot"`, `"object"`, or `None`.
    frame: Option<&'static str>,
    /// The combined cost at the flange [0, 1].
    cost_at_tool: f64,
    /// Predicted target position [m], when tracked.
    target: Option<Py<PyArray1<f64>>>,
    /// Time spent inside the Rust `Controller::step` [ns] (measured by the binding).
    step_ns: u64,
}

/// The reactive trajectory controller.
#[pyclass(module = "lissom._native", name = "Controller", subclass)]
pub struct PyController {
    inner: Box<RustController>,
    command: Command,
    dofs: usize,
    /// The real planner, when configured (`set_planner`).
    replanner: Option<PlannerReplanner<RrtConnect>>,
    /// The person as last perceived (the replanner plans around it).
    last_human: Option<Human>,
    /// The tool's capsules (flange frame): the planner's arm carries them too.
    tool: Vec<Capsule>,
    /// The observation's vectors, reused every cycle: a steady stream of them allocates nothing.
    q_buf: Vec<f64>,
    qd_buf: Vec<f64>,
    tau_buf: Vec<f64>,
    vision_buf: Vec<VisionMeasurement>,
}

fn replan_error(py: Python<'_>, e: &ReplanError) -> PyErr {
    let message = e.to_string();
    match e {
        ReplanError::Plan(inner) => plan_error(py, inner),
        ReplanError::Timing(inner) => timing_error(py, inner),
        ReplanError::StartNotAtRest { field, joint, value, .. } => {
            invalid_input(py, message, Some(field), Some(*joint), Some(*value))
        }
        ReplanError::Person { index, .. } => {
            invalid_input(py, message, Some("human.capsules"), Some(*index), None)
        }
        ReplanError::WrongModel { actual, .. } => {
            invalid_input(py, message, Some("robot"), None, Some(*actual as f64))
        }
        _ => PathPlanningError::new_err(message),
    }
}

/// `value` must be finite and > 0 (or >= 0 with `allow_zero`), else an error naming `field`.
fn check_positive(py: Python<'_>, field: &str, value: f64, allow_zero: bool) -> PyResult<()> {
    if value.is_finite() && (value > 0.0 || (allow_zero && value == 0.0)) {
        return Ok(());
    }
    let bound = if allow_zero { ">= 0" } else { "> 0" };
    Err(invalid_input(
        py,
        format!("{field} = {value} must be finite and {bound}"),
        Some(field),
        None,
        Some(value),
    ))
}

/// `obj` into `buf` (cleared first; its capacity is kept, so a steady stream of same-length
/// vectors allocates nothing): a float64 numpy array is read in place, anything else as a
/// sequence of numbers. Lengths are not checked here: a wrong one is the controller's
/// `fault_observation_shape`, its documented answer.
fn read_joint_vector(
    py: Python<'_>,
    field: &str,
    obj: &Bound<'_, PyAny>,
    buf: &mut Vec<f64>,
) -> PyResult<()> {
    buf.clear();
    if let Ok(array) = obj.cast::<PyArray1<f64>>() {
        buf.extend((0..array.shape()[0]).map(|i| element(array, i)));
        return Ok(());
    }
    let v: Vec<f64> =
        obj.extract().map_err(|_| invalid(py, field, format!("{field} must be a sequence of numbers")))?;
    buf.extend_from_slice(&v);
    Ok(())
}

/// A 3-vector: a float64 numpy array of shape (3,) read in place (the per-cycle path), else
/// through `read_vec3` (any array-like). Non-finite entries raise `InvalidInputError` either way.
fn read_point(py: Python<'_>, field: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec3> {
    let Some(p) = array_point(obj) else { return read_vec3(py, field, obj) };
    for (i, v) in p.into_iter().enumerate() {
        if !v.is_finite() {
            return Err(invalid_input(
                py,
                format!("{field}[{i}] = {v} is not finite"),
                Some(field),
                Some(i),
                Some(v),
            ));
        }
    }
    Ok(Vec3::from(p))
}

/// Entry `i` of a 1-D float64 array, by its strides. A copy of one element through
/// `get_owned` skips numpy's borrow tracking, which costs more than the copy for the dozen
/// small vectors of every cycle (nothing can write the array while the GIL is held here).
fn element(array: &Bound<'_, PyArray1<f64>>, i: usize) -> f64 {
    array.get_owned([i]).unwrap_or(f64::NAN)
}

/// `obj` as `[x, y, z]` when it is a float64 numpy array of shape (3,).
fn array_point(obj: &Bound<'_, PyAny>) -> Option<[f64; 3]> {
    let array = obj.cast::<PyArray1<f64>>().ok()?;
    (array.shape()[0] == 3).then(|| [0, 1, 2].map(|i| element(array, i)))
}

fn capsule_kind(py: Python<'_>, field: &str, name: &str) -> PyResult<CapsuleKind> {
    match name {
        "limb" => Ok(CapsuleKind::Limb),
        "body" => Ok(CapsuleKind::Body),
        "offering" => Ok(CapsuleKind::Offering),
        other => Err(invalid(
            py,
            field,
            format!("{field}: capsule kind must be 'limb', 'body' or 'offering', got {other:?}"),
        )),
    }
}

/// The person from a `lissom.controller.Human` (read by attribute), a dict with the same keys
/// (`Human.as_dict()`), or a prebuilt `_native.Human` (copied: no conversion at all).
fn read_human(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Human> {
    if let Ok(native) = d.cast::<PyHuman>() {
        return Ok(native.borrow().inner);
    }
    let is_dict = d.is_instance_of::<PyDict>();
    let get = |key: &str| -> PyResult<Option<Bound<'_, PyAny>>> {
        if is_dict {
            Ok(d.get_item(key).ok())
        } else {
            Ok(d.getattr(key).ok())
        }
    };
    let need = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        get(key)?.ok_or_else(|| invalid(py, "human", format!("human needs the key {key:?}")))
    };
    let mut h = Human::new(
        need("t_s")?
            .extract()
            .map_err(|_| invalid(py, "human.t_s", "human['t_s'] must be a number".into()))?,
        read_point(py, "human.head", &need("head")?)?,
        read_point(py, "human.gaze", &need("gaze")?)?,
        read_point(py, "human.shoulder", &need("shoulder")?)?,
    );
    if let Some(l) = get("looking")? {
        h.looking = l.extract::<Option<bool>>()?;
    }
    if let Some(caps) = get("capsules")? {
        for c in caps.try_iter()? {
            let c = c?;
            // Tuples (what Human holds) by direct indexing, other sequences generically.
            let tuple = c.cast::<PyTuple>().ok();
            let item = |i: usize| match tuple {
                Some(t) => t.get_item(i),
                None => c.get_item(i),
            };
            let a = read_point(py, "human.capsules.a", &item(0)?)?;
            let b = read_point(py, "human.capsules.b", &item(1)?)?;
            let radius_m: f64 = item(2)?.extract()?;
            // An optional fourth item names the capsule's kind (limb by default).
            let len = match tuple {
                Some(t) => t.len(),
                None => c.len().unwrap_or(3),
            };
            let kind = match len {
                n if n >= 4 => {
                    let item = item(3)?;
                    let name = item.cast::<PyString>().map_err(|_| {
                        invalid(py, "human.capsules.kind", "a capsule's kind must be a str".into())
                    })?;
                    capsule_kind(py, "human.capsules.kind", name.to_str()?)?
                }
                _ => CapsuleKind::Limb,
            };
            if !h.push_capsule_of(BodyCapsule { a_in_base_m: a, b_in_base_m: b, radius_m }, kind) {
                return Err(invalid(py, "human.capsules", "too many body capsules".into()));
            }
        }
    }
    Ok(h)
}

/// `(k, 3)` float array `field`: its rows, `k` checked against `rows` when given.
fn read_rows(
    py: Python<'_>,
    field: &str,
    obj: &Bound<'_, PyAny>,
    rows: Option<usize>,
    out: &mut [Vec3; MAX_BODY_CAPSULES],
) -> PyResult<usize> {
    let array: numpy::PyArrayLike2<'_, f64, numpy::AllowTypeChange> = obj
        .extract()
        .map_err(|e| invalid(py, field, format!("{field} must be a (k, 3) array of numbers: {e}")))?;
    let view = array.as_array();
    let (k, cols) = view.dim();
    if cols != 3 || rows.is_some_and(|r| r != k) {
        let want = rows.map_or("k".to_string(), |r| r.to_string());
        return Err(invalid_input(
            py,
            format!("{field} must have shape ({want}, 3), got shape ({k}, {cols})"),
            Some(field),
            None,
            Some(if cols != 3 { cols as f64 } else { k as f64 }),
        ));
    }
    if k > MAX_BODY_CAPSULES {
        return Err(invalid_input(
            py,
            format!("{field} has {k} capsules, at most {MAX_BODY_CAPSULES}"),
            Some(field),
            None,
            Some(k as f64),
        ));
    }
    for (i, row) in view.rows().into_iter().enumerate() {
        for (j, &x) in row.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid_input(
                    py,
                    format!("{field}[{i}, {j}] = {x} is not finite"),
                    Some(field),
                    Some(i),
                    Some(x),
                ));
            }
        }
        out[i] = Vec3::new(row[0], row[1], row[2]);
    }
    Ok(k)
}

/// The person in the robot base frame, converted once from arrays: capsule ends `a`, `b`
/// (`(k, 3)`), `radius_m` (`(k,)`) and `kinds` (`k` names, all `"limb"` when `None`). Pass it
/// as `Controller.step(human=...)` for as many cycles as it stays the newest perception.
#[pyclass(module = "lissom._native", name = "Human", frozen)]
pub struct PyHuman {
    inner: Human,
}

#[pymethods]
impl PyHuman {
    #[new]
    #[pyo3(signature = (t_s, head, gaze, shoulder, a, b, radius_m, kinds=None, looking=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        t_s: f64,
        head: &Bound<'_, PyAny>,
        gaze: &Bound<'_, PyAny>,
        shoulder: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        b: &Bound<'_, PyAny>,
        radius_m: &Bound<'_, PyAny>,
        kinds: Option<&Bound<'_, PyAny>>,
        looking: Option<bool>,
    ) -> PyResult<Self> {
        let mut h = Human::new(
            t_s,
            read_point(py, "human.head", head)?,
            read_point(py, "human.gaze", gaze)?,
            read_point(py, "human.shoulder", shoulder)?,
        );
        h.looking = looking;
        let mut ends_a = [Vec3::zeros(); MAX_BODY_CAPSULES];
        let mut ends_b = [Vec3::zeros(); MAX_BODY_CAPSULES];
        let k = read_rows(py, "human.a", a, None, &mut ends_a)?;
        read_rows(py, "human.b", b, Some(k), &mut ends_b)?;
        let radius: numpy::PyArrayLike1<'_, f64, numpy::AllowTypeChange> =
            radius_m.extract().map_err(|e| {
                invalid(py, "human.radius_m", format!("human.radius_m must be a (k,) array: {e}"))
            })?;
        let radius = radius.as_array();
        if radius.len() != k {
            return Err(invalid_input(
                py,
                format!("human.radius_m must have shape ({k},), got shape {:?}", radius.shape()),
                Some("human.radius_m"),
                None,
                Some(radius.len() as f64),
            ));
        }
        let mut kind_of = [CapsuleKind::Limb; MAX_BODY_CAPSULES];
        if let Some(kinds) = kinds.filter(|k| !k.is_none()) {
            let names: Vec<String> = kinds
                .extract()
                .map_err(|_| invalid(py, "human.kinds", "human.kinds must be a sequence of str".into()))?;
            if names.len() != k {
                return Err(invalid_input(
                    py,
                    format!("human.kinds must have {k} entries, got {}", names.len()),
                    Some("human.kinds"),
                    None,
                    Some(names.len() as f64),
                ));
            }
            for (dst, name) in kind_of.iter_mut().zip(&names) {
                *dst = capsule_kind(py, "human.kinds", name)?;
            }
        }
        for i in 0..k {
            let capsule = BodyCapsule { a_in_base_m: ends_a[i], b_in_base_m: ends_b[i], radius_m: radius[i] };
            h.push_capsule_of(capsule, kind_of[i]);
        }
        Ok(Self { inner: h })
    }

    /// Capture time [s].
    #[getter]
    fn t_s(&self) -> f64 {
        self.inner.t_s
    }

    /// Number of capsules.
    #[getter]
    fn n_capsules(&self) -> usize {
        self.inner.n_capsules
    }

    /// Capsule ends `a`, `b` (`(k, 3)`) and radii (`(k,)`), as given.
    fn arrays<'py>(&self, py: Python<'py>) -> ArrayTriple2<'py> {
        let body = self.inner.body();
        let rows = |end: fn(&BodyCapsule) -> &Vec3| -> Vec<Vec<f64>> {
            body.iter().map(|c| end(c).iter().copied().collect()).collect()
        };
        let a = rows(|c| &c.a_in_base_m);
        let b = rows(|c| &c.b_in_base_m);
        let r: Vec<f64> = body.iter().map(|c| c.radius_m).collect();
        (
            PyArray2::from_vec2(py, &a).unwrap_or_else(|_| PyArray2::zeros(py, (0, 3), false)),
            PyArray2::from_vec2(py, &b).unwrap_or_else(|_| PyArray2::zeros(py, (0, 3), false)),
            PyArray1::from_vec(py, r),
        )
    }

    /// The capsules' kinds, in order.
    #[getter]
    fn kinds(&self) -> Vec<&'static str> {
        self.inner
            .capsule_kinds()
            .iter()
            .map(|k| match k {
                CapsuleKind::Limb => "limb",
                CapsuleKind::Body => "body",
                CapsuleKind::Offering => "offering",
            })
            .collect()
    }
}

type ArrayTriple2<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

#[pymethods]
impl PyController {
    #[new]
    #[pyo3(signature = (robot, q0, cycle_s=0.01, *, cartesian_velocity_max_m_s=None, cartesian_acceleration_max_m_s2=None,
        cartesian_jerk_max_m_s3=None, stop_clearance_m=None, slow_clearance_m=None, external_torque_n_m=None,
        target_lost_s=None, max_suspended_s=None, max_primitive_s=None, measurement_noise_m=None,
        process_noise=None, tracker_model=None, limb_speed_m_s=None, body_speed_m_s=None, offering_speed_m_s=None, limb_acceleration_m_s2=None, body_acceleration_m_s2=None, backoff_after_s=None,
        backoff_closing_m_s=None, backoff_speed_m_s=None, reaction_s=None,
        handover_speed_m_s=None, handover_clearance_m=None, handover_zone_m=None, tool_capsules=None,
        gripper_links=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        robot: PyRef<'_, PyRobotModel>,
        q0: &Bound<'_, PyAny>,
        cycle_s: f64,
        cartesian_velocity_max_m_s: Option<f64>,
        cartesian_acceleration_max_m_s2: Option<f64>,
        cartesian_jerk_max_m_s3: Option<f64>,
        stop_clearance_m: Option<f64>,
        slow_clearance_m: Option<f64>,
        external_torque_n_m: Option<&Bound<'_, PyAny>>,
        target_lost_s: Option<f64>,
        max_suspended_s: Option<f64>,
        max_primitive_s: Option<f64>,
        measurement_noise_m: Option<f64>,
        process_noise: Option<f64>,
        tracker_model: Option<&str>,
        limb_speed_m_s: Option<f64>,
        body_speed_m_s: Option<f64>,
        offering_speed_m_s: Option<f64>,
        limb_acceleration_m_s2: Option<f64>,
        body_acceleration_m_s2: Option<f64>,
        backoff_after_s: Option<f64>,
        backoff_closing_m_s: Option<f64>,
        backoff_speed_m_s: Option<f64>,
        reaction_s: Option<f64>,
        handover_speed_m_s: Option<f64>,
        handover_clearance_m: Option<f64>,
        handover_zone_m: Option<f64>,
        tool_capsules: Option<&Bound<'_, PyAny>>,
        gripper_links: Option<usize>,
    ) -> PyResult<Self> {
        let model = robot.model().clone();
        let n = model.dofs();
        let q0 = read_vector(py, "q0", q0, n)?;
        let mut c = ControllerConfig::new(&model, cycle_s);
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut c.cartesian.velocity_max_m_s, cartesian_velocity_max_m_s);
        set(&mut c.cartesian.acceleration_max_m_s2, cartesian_acceleration_max_m_s2);
        set(&mut c.cartesian.jerk_max_m_s3, cartesian_jerk_max_m_s3);
        set(&mut c.thresholds.stop_clearance_m, stop_clearance_m);
        set(&mut c.thresholds.slow_clearance_m, slow_clearance_m);
        set(&mut c.timeouts.target_lost_s, target_lost_s);
        set(&mut c.tracker.lost_after_s, target_lost_s);
        set(&mut c.timeouts.max_suspended_s, max_suspended_s);
        set(&mut c.timeouts.max_primitive_s, max_primitive_s);
        set(&mut c.separation.limb_speed_m_s, limb_speed_m_s);
        set(&mut c.separation.body_speed_m_s, body_speed_m_s);
        set(&mut c.separation.offering_speed_m_s, offering_speed_m_s);
        set(&mut c.separation.limb_acceleration_m_s2, limb_acceleration_m_s2);
        set(&mut c.separation.body_acceleration_m_s2, body_acceleration_m_s2);
        set(&mut c.separation.backoff_after_s, backoff_after_s);
        set(&mut c.separation.backoff_closing_m_s, backoff_closing_m_s);
        set(&mut c.separation.backoff_speed_m_s, backoff_speed_m_s);
        set(&mut c.separation.reaction_s, reaction_s);
        set(&mut c.separation.handover_speed_m_s, handover_speed_m_s);
        set(&mut c.separation.handover_clearance_m, handover_clearance_m);
        set(&mut c.separation.handover_zone_m, handover_zone_m);
        if let Some(name) = tracker_model {
            // The model's own defaults (such as the IMM's initial acceleration), the
            // controller's lost timeout.
            let model = crate::tracking::parse_model(py, name)?;
            let t = c.tracker;
            c.tracker = PositionTrackerConfig {
                lost_after_s: t.lost_after_s,
                ..PositionTrackerConfig::new(model, t.measurement_noise_m, t.process_noise)
            };
        }
        set(&mut c.tracker.measurement_noise_m, measurement_noise_m);
        set(&mut c.tracker.process_noise, process_noise);
        if let Some(t) = external_torque_n_m {
            let t = read_vector(py, "external_torque_n_m", t, n)?;
            c.thresholds.external_torque_n_m[..n].copy_from_slice(&t);
        }
        // The clearance monitor is lissom-collision's: exact signed capsule distances and a
        // swept check of the next motion with a proven bound between samples.
        // The tool the model lacks (a gripper, flange frame) and how many last links (with it)
        // are the gripper for the hand-over rule.
        let mut tool = Vec::new();
        if let Some(caps) = tool_capsules {
            for cap in caps.try_iter()? {
                let cap = cap?;
                let a = read_vec3(py, "tool_capsules.a", &cap.get_item(0)?)?;
                let b = read_vec3(py, "tool_capsules.b", &cap.get_item(1)?)?;
                let radius_m: f64 = cap.get_item(2)?.extract()?;
                check_positive(py, "tool_capsules.radius_m", radius_m, false)?;
                tool.push(Capsule { a_in_link: a.into(), b_in_link: b.into(), radius_m });
            }
        }
        let gripper_links = gripper_links.unwrap_or(DEFAULT_GRIPPER_LINKS);
        if gripper_links > model.links().len() {
            return Err(invalid_input(
                py,
                format!("gripper_links = {gripper_links} exceeds the model's {} links", model.links().len()),
                Some("gripper_links"),
                None,
                Some(gripper_links as f64),
            ));
        }
        let mut clearance = CollisionClearance::with_tool(&model, &[], &tool, gripper_links)
            .map_err(|e| invalid_input(py, e.to_string(), Some("robot"), None, None))?;
        // One pass at the slow-down margin and one at the stop margin: the controller acts on
        // those two thresholds only, so refining between them buys nothing per cycle.
        clearance.margin_refinements = 0;
        let monitor = Box::new(clearance);
        let inner = RustController::new(model, c, monitor, &q0)
            .map_err(|e| invalid_input(py, e.to_string(), None, None, None))?;
        Ok(Self {
            inner: Box::new(inner),
            command: Command::new(n),
            dofs: n,
            replanner: None,
            last_human: None,
            tool,
            q_buf: Vec::with_capacity(n),
            qd_buf: Vec::with_capacity(n),
            tau_buf: Vec::with_capacity(n),
            vision_buf: Vec::new(),
        })
    }

    /// Load one mode-1 primitive: track the object (plus `offset`, base-frame axes) holding
    /// the current tool orientation; with `stop_distance_m` it finishes within that distance.
    #[pyo3(signature = (offset=None, stop_distance_m=None))]
    fn track(
        &mut self,
        py: Python<'_>,
        offset: Option<&Bound<'_, PyAny>>,
        stop_distance_m: Option<f64>,
    ) -> PyResult<()> {
        let offset = match offset {
            Some(o) => read_vec3(py, "offset", o)?,
            None => Vec3::zeros(),
        };
        let n = self.dofs;
        let q = self.inner.commanded().q;
        let pose =
            self.inner.model().base_from_flange(&q[..n]).map_err(|e| invalid(py, "q", e.to_string()))?;
        let rotation = lissom_frames::Rotation::from_rotation_matrix(&pose.rotation);
        let stop = match stop_distance_m {
            Some(d) => StopCondition::WithinDistance { distance_m: d, speed_m_s: 0.05 },
            None => StopCondition::Never,
        };
        let p = ControlPrimitive::track_object(offset, rotation, stop);
        if !self.inner.load(&JointTrajectory::with_capacity(n), &[p]) {
            return Err(invalid(py, "track", "cannot load a task while a fault is latched".into()));
        }
        Ok(())
    }

    /// A rest-to-rest jerk-limited plan through `waypoints` (shape (N, dofs)) at
    /// `speed_fraction` of the joint limits.
    #[pyo3(signature = (waypoints, speed_fraction=0.5))]
    fn plan_waypoints(
        &self,
        py: Python<'_>,
        waypoints: PyReadonlyArray2<'_, f64>,
        speed_fraction: f64,
    ) -> PyResult<PyJointPlan> {
        let w = waypoints.as_array();
        if w.ncols() != self.dofs {
            return Err(invalid(py, "waypoints", format!("waypoints must have {} columns", self.dofs)));
        }
        let rows: Vec<Vec<f64>> = w.rows().into_iter().map(|r| r.to_vec()).collect();
        let refs: Vec<&[f64]> = rows.iter().map(|r| r.as_slice()).collect();
        JointTrajectory::through_waypoints(&refs, &self.inner.config().joint_limits, speed_fraction)
            .map(|inner| PyJointPlan { inner })
            .map_err(|e| invalid(py, "waypoints", e.to_string()))
    }

    /// One jerk-limited piece from the moving state `(q, qd, qdd)` to rest at `goal` within
    /// `speed_fraction` of the limits: a plan for a switch at a future `t1` (mode 3), from the
    /// state [`predict_switch_state`] gives.
    #[pyo3(signature = (q, qd, qdd, goal, speed_fraction=0.5))]
    fn plan_from(
        &self,
        py: Python<'_>,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        qdd: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        speed_fraction: f64,
    ) -> PyResult<PyJointPlan> {
        let n = self.dofs;
        let mut start = lissom_controller::JointState::zero();
        for (field, value, dst) in
            [("q", q, &mut start.q), ("qd", qd, &mut start.qd), ("qdd", qdd, &mut start.qdd)]
        {
            let v = read_vector(py, field, value, n)?;
            dst[..n].copy_from_slice(&v);
        }
        let goal = read_vector(py, "goal", goal, n)?;
        if !(speed_fraction > 0.0 && speed_fraction <= 1.0) {
            return Err(invalid(
                py,
                "speed_fraction",
                format!("speed_fraction = {speed_fraction} must be in (0, 1]"),
            ));
        }
        JointTrajectory::from_state(&start, &goal, &self.inner.config().joint_limits, speed_fraction)
            .map(|inner| PyJointPlan { inner })
            .map_err(|e| invalid(py, "goal", e.to_string()))
    }

    /// Configure how a plan sent with its object position is cut into primitives: safety cost
    /// of cut 1, distance of the flange from the object at cut 2 [m], the grasp approach's
    /// fraction of the Cartesian limits, and when the entry point counts as reached [m, m/s].
    #[pyo3(signature = (*, interaction_cost=None, grasp_distance_m=None, approach_limit_fraction=None,
        entry_tolerance_m=None, entry_speed_m_s=None))]
    fn set_segmentation(
        &mut self,
        py: Python<'_>,
        interaction_cost: Option<f64>,
        grasp_distance_m: Option<f64>,
        approach_limit_fraction: Option<f64>,
        entry_tolerance_m: Option<f64>,
        entry_speed_m_s: Option<f64>,
    ) -> PyResult<()> {
        let mut c = *self.inner.segmentation_config_mut();
        for (field, value, dst, allow_zero) in [
            ("segmentation.interaction_cost", interaction_cost, &mut c.interaction_cost, true),
            ("segmentation.grasp_distance_m", grasp_distance_m, &mut c.grasp_distance_m, false),
            (
                "segmentation.approach_limit_fraction",
                approach_limit_fraction,
                &mut c.approach_limit_fraction,
                false,
            ),
            ("segmentation.entry_tolerance_m", entry_tolerance_m, &mut c.entry_tolerance_m, false),
            ("segmentation.entry_speed_m_s", entry_speed_m_s, &mut c.entry_speed_m_s, false),
        ] {
            if let Some(v) = value {
                check_positive(py, field, v, allow_zero)?;
                *dst = v;
            }
        }
        if c.approach_limit_fraction > 1.0 {
            return Err(invalid(
                py,
                "segmentation.approach_limit_fraction",
                format!(
                    "segmentation.approach_limit_fraction = {} must be in (0, 1]",
                    c.approach_limit_fraction
                ),
            ));
        }
        *self.inner.segmentation_config_mut() = c;
        Ok(())
    }

    /// One control cycle.
    #[pyo3(signature = (t_s, q, qd, *, tau_ext=None, vision=None, human=None, new_plan=None, plan_t1_s=None,
        object_in_base=None))]
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        t_s: f64,
        q: &Bound<'_, PyAny>,
        qd: &Bound<'_, PyAny>,
        tau_ext: Option<&Bound<'_, PyAny>>,
        vision: Option<&Bound<'_, PyAny>>,
        human: Option<&Bound<'_, PyAny>>,
        new_plan: Option<PyRef<'_, PyJointPlan>>,
        plan_t1_s: Option<f64>,
        object_in_base: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyCommand> {
        let n = self.dofs;
        // Non-finite values pass through on purpose: the controller's fault handling is the
        // documented answer to them (a safe stop with a status code), not a Python exception.
        read_joint_vector(py, "q", q, &mut self.q_buf)?;
        read_joint_vector(py, "qd", qd, &mut self.qd_buf)?;
        let has_tau = match tau_ext {
            Some(t) if !t.is_none() => {
                read_joint_vector(py, "tau_ext", t, &mut self.tau_buf)?;
                true
            }
            _ => false,
        };
        self.vision_buf.clear();
        if let Some(v) = vision {
            for m in v.try_iter()? {
                let m = m?;
                let bad =
                    || invalid(py, "vision", "vision must be a list of (t_s, [x, y, z]) measurements".into());
                // Items by index: tuples and lists alike, as the old tuple extraction did not.
                let t: f64 = m.get_item(0).and_then(|t| t.extract()).map_err(|_| bad())?;
                let p = m.get_item(1).map_err(|_| bad())?;
                let p = match array_point(&p) {
                    Some(xyz) => Vec3::from(xyz),
                    None => Vec3::from(p.extract::<[f64; 3]>().map_err(|_| bad())?),
                };
                self.vision_buf.push(VisionMeasurement { t_s: t, object_in_base_m: p });
            }
        }
        let human = match human {
            Some(h) if !h.is_none() => Some(read_human(py, h)?),
            _ => None,
        };
        if human.is_some() {
            self.last_human = human;
        }
        let object = match object_in_base {
            Some(o) => Some(read_vec3(py, "object_in_base", o)?),
            None => None,
        };
        let plan = new_plan.as_ref().map(|p| PlanUpdate {
            t1_s: plan_t1_s.unwrap_or(t_s),
            trajectory: &p.inner,
            object_in_base_m: object,
        });
        let obs = Observation {
            t_s,
            q_rad: &self.q_buf,
            qd_rad_s: &self.qd_buf,
            tau_ext_n_m: has_tau.then_some(self.tau_buf.as_slice()),
            vision: &self.vision_buf,
            human: human.as_ref(),
            new_plan: plan,
        };
        let start = Instant::now();
        let status = self.inner.step(&obs, &mut self.command);
        let step_ns = start.elapsed().as_nanos() as u64;
        let c = &self.command;
        Ok(PyCommand {
            q: PyArray1::from_slice(py, &c.q_rad[..n]).unbind(),
            qd: PyArray1::from_slice(py, &c.qd_rad_s[..n]).unbind(),
            qdd: PyArray1::from_slice(py, &c.qdd_rad_s2[..n]).unbind(),
            status: status_name(status),
            status_code: status as i32,
            state: state_name(c.state),
            mode: mode_name(c.mode),
            primitive: c.primitive,
            last_event: c.last_event.map(|e| (e.t_s, event_name(e.kind), e.detail)),
            speed_factor: c.speed_factor,
            clearance_m: c.clearance_m,
            separation_slack_m: c.separation_slack_m,
            handover_slack_m: c.handover_slack_m,
            replan_requested: c.replan_requested,
            frame: self.inner.active_primitive().map(|i| match self.inner.primitives()[i].frame {
                TaskFrame::Robot => "robot",
                TaskFrame::Object { .. } => "object",
            }),
            cost_at_tool: c.cost_at_tool,
            target: c.target_in_base_m.map(|t| PyArray1::from_slice(py, t.as_slice()).unbind()),
            step_ns,
        })
    }

    /// Use RRT-Connect with shortcutting (`lissom_planner::PlannerReplanner`) for `replan`:
    /// the static obstacles and the arm's placement of `world` (none and the origin without
    /// one), the margins, and the timing through the path's waypoints.
    #[pyo3(signature = (world=None, *, seed=0, max_iterations=5000, step_rad=0.3, shortcut_iterations=200,
        human_margin_m=0.05, obstacle_margin_m=0.02, self_margin_m=None, max_bisections=6, pass_through=true,
        speed_scale=0.5, check_step_s=0.05, offering_margin_m=None))]
    #[allow(clippy::too_many_arguments)]
    fn set_planner(
        &mut self,
        py: Python<'_>,
        world: Option<PyRef<'_, PyCollisionWorld>>,
        seed: u64,
        max_iterations: usize,
        step_rad: f64,
        shortcut_iterations: usize,
        human_margin_m: f64,
        obstacle_margin_m: f64,
        self_margin_m: Option<f64>,
        max_bisections: u32,
        pass_through: bool,
        speed_scale: f64,
        check_step_s: f64,
        offering_margin_m: Option<f64>,
    ) -> PyResult<()> {
        if max_iterations == 0 {
            return Err(invalid_input(
                py,
                "planner.max_iterations = 0 must be at least 1".into(),
                Some("planner.max_iterations"),
                None,
                Some(0.0),
            ));
        }
        check_positive(py, "planner.step_rad", step_rad, false)?;
        check_positive(py, "planner.human_margin_m", human_margin_m, true)?;
        check_positive(py, "planner.obstacle_margin_m", obstacle_margin_m, true)?;
        if let Some(m) = offering_margin_m {
            check_positive(py, "planner.offering_margin_m", m, true)?;
        }
        if let Some(m) = self_margin_m {
            check_positive(py, "planner.self_margin_m", m, true)?;
        }
        check_positive(py, "planner.check_step_s", check_step_s, false)?;
        if !(speed_scale > 0.0 && speed_scale <= 1.0) {
            return Err(invalid_input(
                py,
                format!("planner.speed_scale = {speed_scale} must be in (0, 1]"),
                Some("planner.speed_scale"),
                None,
                Some(speed_scale),
            ));
        }
        if max_bisections > 12 {
            return Err(invalid_input(
                py,
                format!("planner.max_bisections = {max_bisections} must be at most 12"),
                Some("planner.max_bisections"),
                None,
                Some(max_bisections as f64),
            ));
        }
        let model = self.inner.model().clone();
        let (arm, obstacles) = match world {
            Some(w) => {
                if w.arm.dofs() != self.dofs {
                    return Err(invalid_input(
                        py,
                        format!(
                            "planner.world has an arm of {} joints, the controller {}",
                            w.arm.dofs(),
                            self.dofs
                        ),
                        Some("planner.world"),
                        None,
                        Some(w.arm.dofs() as f64),
                    ));
                }
                (w.arm.clone(), w.scene.obstacles.clone())
            }
            None => {
                let arm = Arm::new(model, Pose::identity())
                    .map_err(|e| invalid_input(py, e.to_string(), Some("robot"), None, None))?;
                (arm, Vec::new())
            }
        };
        // The planner's arm carries the tool the monitor checks: a path clear of the person
        // for the bare arm could run the gripper into the hand.
        let arm = if self.tool.is_empty() {
            arm
        } else {
            let bad = |e: lissom_collision::CollisionError| {
                invalid_input(py, e.to_string(), Some("robot"), None, None)
            };
            let mut tooled =
                Arm::new(model_with_tool(arm.model(), &self.tool).map_err(bad)?, *arm.world_from_base())
                    .map_err(bad)?;
            tooled.set_self_collision_pairs(arm.self_collision_pairs()).map_err(bad)?;
            tooled
        };
        let clearance = sweep_config(human_margin_m, obstacle_margin_m, self_margin_m, 0.0, max_bisections);
        let planner =
            RrtConnect::new(RrtConnectConfig { seed, max_iterations, step_rad, shortcut_iterations });
        let mut replanner = PlannerReplanner::new(planner, arm, obstacles, clearance);
        replanner.timing = TimingConfig {
            timing: if pass_through { WaypointTiming::PassThrough } else { WaypointTiming::StopAtEach },
            speed_scale,
            clearance,
            check_step_s,
        };
        // The plans must pass the controller's own checks.
        replanner.limits = self.inner.config().joint_limits;
        replanner.offering_margin_m = offering_margin_m.unwrap_or(human_margin_m);
        self.replanner = Some(replanner);
        Ok(())
    }

    /// Whether `set_planner` configured the real planner.
    #[getter]
    fn has_planner(&self) -> bool {
        self.replanner.is_some()
    }

    /// A collision-free plan from the commanded state (at rest) to `goal` around the static
    /// obstacles and `human` (the person as last perceived when `None`), for the next cycle's
    /// `new_plan`.
    #[pyo3(signature = (goal, human=None))]
    fn replan(
        &mut self,
        py: Python<'_>,
        goal: &Bound<'_, PyAny>,
        human: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyJointPlan> {
        let goal = read_vector(py, "goal", goal, self.dofs)?;
        let human = match human {
            Some(h) if !h.is_none() => Some(read_human(py, h)?),
            _ => self.last_human,
        };
        let Some(replanner) = self.replanner.as_mut() else {
            return Err(invalid_input(
                py,
                "replan needs a planner: ControllerConfig(planner=PlannerConfig(...))".into(),
                Some("planner"),
                None,
                None,
            ));
        };
        let start = *self.inner.commanded();
        let model = self.inner.model();
        let inner = py
            .detach(|| replanner.replan(model, &start, &goal, human.as_ref()))
            .map_err(|e| replan_error(py, &e))?;
        Ok(PyJointPlan { inner })
    }

    /// `(t1_s, q, qd, qdd)`: the state the controller predicts for itself at `t1_s` (rounded
    /// up to the cycle grid), for a plan sent in the next cycle with that `plan_t1_s` (mode 3);
    /// `None` before the first cycle or while stopping or stopped.
    fn predict_switch_state<'py>(
        &self,
        py: Python<'py>,
        t1_s: f64,
    ) -> Option<(f64, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
        let (t1, s) = self.inner.predict_switch_state(t1_s)?;
        let n = self.dofs;
        Some((
            t1,
            PyArray1::from_slice(py, &s.q[..n]),
            PyArray1::from_slice(py, &s.qd[..n]),
            PyArray1::from_slice(py, &s.qdd[..n]),
        ))
    }

    /// Clear a latched fault or stop (outside the cycle).
    fn reset(&mut self) {
        self.inner.reset();
    }

    /// Status name of the last cycle.
    #[getter]
    fn status(&self) -> &'static str {
        status_name(self.inner.status())
    }

    /// Supervisor state.
    #[getter]
    fn state(&self) -> &'static str {
        state_name(self.inner.state())
    }

    /// Mode in force.
    #[getter]
    fn mode(&self) -> Option<&'static str> {
        mode_name(self.inner.mode())
    }

    /// Index of the active primitive.
    #[getter]
    fn active_primitive(&self) -> Option<usize> {
        self.inner.active_primitive()
    }

    /// Number of primitives of the task.
    #[getter]
    fn n_primitives(&self) -> usize {
        self.inner.primitives().len()
    }

    /// Newest event `(t_s, kind, detail)`.
    #[getter]
    fn last_event(&self) -> Option<(f64, &'static str, i32)> {
        self.inner.events().last().map(|e| (e.t_s, event_name(e.kind), e.detail))
    }

    /// The event log, oldest first, as `(t_s, kind, detail)` tuples.
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items: Vec<(f64, &'static str, i32)> =
            self.inner.events().iter().map(|e| (e.t_s, event_name(e.kind), e.detail)).collect();
        PyList::new(py, items)
    }

    /// The configuration's main values, as a dict.
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let c = self.inner.config();
        let d = PyDict::new(py);
        d.set_item("cycle_s", c.cycle_s)?;
        d.set_item("cartesian_velocity_max_m_s", c.cartesian.velocity_max_m_s)?;
        d.set_item("stop_clearance_m", c.thresholds.stop_clearance_m)?;
        d.set_item("slow_clearance_m", c.thresholds.slow_clearance_m)?;
        let sep = &c.separation;
        d.set_item("limb_speed_m_s", sep.limb_speed_m_s)?;
        d.set_item("offering_speed_m_s", sep.offering_speed_m_s)?;
        d.set_item("limb_acceleration_m_s2", sep.limb_acceleration_m_s2)?;
        d.set_item("body_acceleration_m_s2", sep.body_acceleration_m_s2)?;
        d.set_item("backoff_after_s", sep.backoff_after_s)?;
        d.set_item("backoff_closing_m_s", sep.backoff_closing_m_s)?;
        d.set_item("backoff_speed_m_s", sep.backoff_speed_m_s)?;
        d.set_item("body_speed_m_s", sep.body_speed_m_s)?;
        d.set_item("reaction_s", sep.reaction_s)?;
        d.set_item("handover_speed_m_s", sep.handover_speed_m_s)?;
        d.set_item("handover_clearance_m", sep.handover_clearance_m)?;
        d.set_item("handover_zone_m", sep.handover_zone_m)?;
        d.set_item("target_lost_s", c.timeouts.target_lost_s)?;
        d.set_item("max_suspended_s", c.timeouts.max_suspended_s)?;
        let l = &c.joint_limits;
        d.set_item("velocity_max_rad_s", l.velocity_max_rad_s[..l.dofs].to_vec())?;
        d.set_item("acceleration_max_rad_s2", l.acceleration_max_rad_s2[..l.dofs].to_vec())?;
        d.set_item("jerk_max_rad_s3", l.jerk_max_rad_s3[..l.dofs].to_vec())?;
        Ok(d)
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_class::<PyCommand>()?;
    m.add_class::<PyJointPlan>()?;
    m.add_class::<PyHuman>()?;
    Ok(())
}
