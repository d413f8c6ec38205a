//! Bindings of `lissom-otg`: `Problem`, `plan`, `plan_batch`, `Trajectory`, `Generator` and
//! `UpdateResult`.
//!
//! Conversions happen once at the boundary: a `Problem` holds a `lissom_otg::Input` directly,
//! so `plan` and `Generator.update` pass it to Rust without copying or re-reading Python
//! objects. Per-DoF fields accept a numpy array (fast path for 1-D float64), a list or tuple,
//! anything numpy can convert, or a single number that is used for every DoF.
use crate::errors::{input_error, invalid_input, plan_error, PlanningError};
use crate::otg_waypoints::{waypoint_code, waypoint_error, Planned};
use lissom_otg::{
    plan, plan_waypoints, validate, validate_waypoints, ControlInterface, DurationDiscretization, Generator,
    Input, Output, PlanError, Real, ResultCode, Synchronization, Trajectory, WaypointTrajectory, MAX_DOFS,
    MAX_WAYPOINTS,
};
use numpy::ndarray::{Array2, ArrayView1, ArrayView2, ArrayView3, ArrayViewD, Axis, Ix1, Ix2, Ix3};
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayLikeDyn, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt, PyList, PyTuple};

/// Sample counts above which `Trajectory.sample` releases the GIL while it computes.
const DETACH_SAMPLES: usize = 4096;

// ---------------------------------------------------------------------------------------------
// Reading Python values

fn invalid(py: Python<'_>, field: &str, message: String) -> PyErr {
    invalid_input(py, message, Some(field), None, None)
}

/// Check the length of a per-DoF field. `dofs = None` means this field defines the DoF count.
fn check_len(py: Python<'_>, field: &str, n: usize, dofs: Option<usize>) -> PyResult<usize> {
    match dofs {
        Some(d) if n != d => Err(invalid(
            py,
            field,
            format!("{field} has {n} entries, expected {d} (one per DoF, as current_position)"),
        )),
        Some(d) => Ok(d),
        None if n == 0 => Err(invalid(py, field, format!("{field} is empty: at least one DoF is needed"))),
        None if n > MAX_DOFS => {
            Err(invalid(py, field, format!("{field} has {n} entries; at most {MAX_DOFS} DoFs are supported")))
        }
        None => Ok(n),
    }
}

fn shape_error(py: Python<'_>, field: &str, shape: &[usize], expected: &str) -> PyErr {
    invalid(py, field, format!("{field} must have shape {expected}, got shape {shape:?}"))
}

/// A per-DoF float field as a fixed-size array and its length.
fn read_reals(
    py: Python<'_>,
    field: &'static str,
    obj: &Bound<'_, PyAny>,
    dofs: Option<usize>,
) -> PyResult<([Real; MAX_DOFS], usize)> {
    let mut out = [0.0; MAX_DOFS];
    if let Ok(array) = obj.cast::<PyArray1<f64>>() {
        let ro = array.readonly();
        let view = ro.as_array();
        let n = check_len(py, field, view.len(), dofs)?;
        out.iter_mut().zip(view.iter()).for_each(|(o, x)| *o = *x);
        return Ok((out, n));
    }
    if let Some(d) = dofs {
        if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() {
            let x: f64 = obj
                .extract()
                .map_err(|e| invalid(py, field, format!("{field} = {obj} is not a number: {e}")))?;
            out[..d].fill(x);
            return Ok((out, d));
        }
    }
    let items = obj
        .cast::<PyList>()
        .map(|l| l.as_sequence().clone())
        .or_else(|_| obj.cast::<PyTuple>().map(|t| t.as_sequence().clone()));
    if let Ok(seq) = items {
        let n = check_len(py, field, seq.len()?, dofs)?;
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let item = seq.get_item(i)?;
            *o = item.extract::<f64>().map_err(|_| {
                invalid_input(
                    py,
                    format!("{field}[{i}] = {item} is not a number"),
                    Some(field),
                    Some(i),
                    None,
                )
            })?;
        }
        return Ok((out, n));
    }
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj
        .extract()
        .map_err(|e| invalid(py, field, format!("{field} must be a sequence of numbers: {e}")))?;
    let view = array.as_array();
    if view.ndim() != 1 {
        return Err(shape_error(py, field, view.shape(), "(dofs,)"));
    }
    let n = check_len(py, field, view.len(), dofs)?;
    out.iter_mut().zip(view.iter()).for_each(|(o, x)| *o = *x);
    Ok((out, n))
}

/// The per-DoF `enabled` flags.
fn read_bools(
    py: Python<'_>,
    field: &'static str,
    obj: &Bound<'_, PyAny>,
    dofs: usize,
) -> PyResult<[bool; MAX_DOFS]> {
    let mut out = [true; MAX_DOFS];
    if let Ok(b) = obj.extract::<bool>() {
        out[..dofs].fill(b);
        return Ok(out);
    }
    let array: PyArrayLikeDyn<'_, bool, AllowTypeChange> = obj
        .extract()
        .map_err(|e| invalid(py, field, format!("{field} must be a sequence of booleans: {e}")))?;
    let view = array.as_array();
    if view.ndim() != 1 {
        return Err(shape_error(py, field, view.shape(), "(dofs,)"));
    }
    check_len(py, field, view.len(), Some(dofs))?;
    out.iter_mut().zip(view.iter()).for_each(|(o, x)| *o = *x);
    Ok(out)
}

fn read_scalar(py: Python<'_>, field: &'static str, obj: &Bound<'_, PyAny>) -> PyResult<f64> {
    obj.extract::<f64>().map_err(|_| invalid(py, field, format!("{field} = {obj} is not a number")))
}

fn parse_control_interface(py: Python<'_>, s: &str) -> PyResult<ControlInterface> {
    match s {
        "position" => Ok(ControlInterface::Position),
        "velocity" => Ok(ControlInterface::Velocity),
        _ => Err(invalid(
            py,
            "control_interface",
            format!("control_interface = {s:?} must be 'position' or 'velocity'"),
        )),
    }
}

fn parse_synchronization(py: Python<'_>, s: &str) -> PyResult<Synchronization> {
    match s {
        "time" => Ok(Synchronization::Time),
        "time_if_necessary" => Ok(Synchronization::TimeIfNecessary),
        "phase" => Ok(Synchronization::Phase),
        "none" => Ok(Synchronization::None),
        _ => Err(invalid(
            py,
            "synchronization",
            format!("synchronization = {s:?} must be 'time', 'time_if_necessary', 'phase' or 'none'"),
        )),
    }
}

fn parse_discretization(py: Python<'_>, s: &str) -> PyResult<DurationDiscretization> {
    match s {
        "continuous" => Ok(DurationDiscretization::Continuous),
        "discrete" => Ok(DurationDiscretization::Discrete),
        _ => Err(invalid(
            py,
            "duration_discretization",
            format!("duration_discretization = {s:?} must be 'continuous' or 'discrete'"),
        )),
    }
}

fn control_interface_name(c: ControlInterface) -> &'static str {
    match c {
        ControlInterface::Position => "position",
        ControlInterface::Velocity => "velocity",
    }
}

fn synchronization_name(s: Synchronization) -> &'static str {
    match s {
        Synchronization::Time => "time",
        Synchronization::TimeIfNecessary => "time_if_necessary",
        Synchronization::Phase => "phase",
        Synchronization::None => "none",
    }
}

fn discretization_name(d: DurationDiscretization) -> &'static str {
    match d {
        DurationDiscretization::Continuous => "continuous",
        DurationDiscretization::Discrete => "discrete",
    }
}

/// Upper velocity limit stored when the velocity interface is used without one: it is not
/// used there, and validation wants a finite number.
const UNBOUNDED_VELOCITY: Real = Real::MAX;

/// The options shared by `Problem` and `plan_batch`, applied to a fresh `Input`.
struct Options {
    control_interface: ControlInterface,
    synchronization: Synchronization,
    duration_discretization: DurationDiscretization,
    cycle_s: Option<f64>,
}

impl Options {
    fn parse(
        py: Python<'_>,
        control_interface: &str,
        synchronization: &str,
        duration_discretization: &str,
        cycle_s: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let cycle_s = cycle_s.map(|c| read_scalar(py, "cycle_s", c)).transpose()?;
        Ok(Self {
            control_interface: parse_control_interface(py, control_interface)?,
            synchronization: parse_synchronization(py, synchronization)?,
            duration_discretization: parse_discretization(py, duration_discretization)?,
            cycle_s,
        })
    }

    fn apply(&self, input: &mut Input) {
        input.control_interface = self.control_interface;
        input.synchronization = self.synchronization;
        input.duration_discretization = self.duration_discretization;
        if let Some(c) = self.cycle_s {
            input.cycle_s = c;
        }
    }
}

/// The checks that `lissom_otg::validate` cannot make because they are about what was given.
fn check_given(
    py: Python<'_>,
    input: &Input,
    cycle_s: Option<f64>,
    target_given: bool,
    vmax_given: bool,
) -> PyResult<()> {
    if input.duration_discretization == DurationDiscretization::Discrete && cycle_s.is_none() {
        return Err(invalid(
            py,
            "cycle_s",
            "cycle_s is required when duration_discretization = 'discrete'".to_owned(),
        ));
    }
    if input.control_interface == ControlInterface::Position {
        if !target_given {
            return Err(invalid(
                py,
                "target_position",
                "target_position is required when control_interface = 'position'".to_owned(),
            ));
        }
        if !vmax_given {
            return Err(invalid(
                py,
                "max_velocity",
                "max_velocity is required when control_interface = 'position'".to_owned(),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Problem

/// A float as Python source, exact (shortest round-trip form): `1.5`, `float('nan')`.
fn python_float(x: Real) -> String {
    if x.is_nan() {
        "float('nan')".to_owned()
    } else if x.is_infinite() {
        format!("float('{}inf')", if x < 0.0 { "-" } else { "" })
    } else {
        format!("{x:?}")
    }
}

/// `[1.5, -0.25]`: a list of floats as Python source.
fn python_floats(values: &[Real]) -> String {
    let items: Vec<String> = values.iter().map(|&x| python_float(x)).collect();
    format!("[{}]", items.join(", "))
}

/// One planning problem: current state, target state, limits and options.
///
/// Per-DoF fields take sequences, numpy arrays or one number for every DoF; their length must
/// equal `len(current_position)`. The constructor validates the whole problem and raises
/// `InvalidInputError` naming the field, DoF and value. Fields can be reassigned afterwards
/// (only their shape is checked then; `plan` and `Generator.update` validate again).
#[pyclass(module = "lissom._native", name = "Problem", eq)]
#[derive(Clone, PartialEq)]
pub struct PyProblem {
    pub(crate) input: Input,
    cycle_s: Option<f64>,
    target_given: bool,
    vmax_given: bool,
    /// Intermediate waypoints, row-major `(k, dofs)`; `None` or empty for none.
    waypoints: Option<Vec<Real>>,
}

impl PyProblem {
    fn check(&self, py: Python<'_>) -> PyResult<()> {
        check_given(py, &self.input, self.cycle_s, self.target_given, self.vmax_given)?;
        validate(&self.input).map_err(|e| input_error(py, &e))?;
        match &self.waypoints {
            Some(w) => validate_waypoints(&self.input, w).map_err(|e| waypoint_error(py, &e)),
            None => Ok(()),
        }
    }

    fn dofs(&self) -> usize {
        self.input.dofs
    }

    fn get<'py>(&self, py: Python<'py>, values: &[Real; MAX_DOFS]) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &values[..self.dofs()])
    }

    fn read(
        &self,
        py: Python<'_>,
        field: &'static str,
        value: &Bound<'_, PyAny>,
    ) -> PyResult<[Real; MAX_DOFS]> {
        Ok(read_reals(py, field, value, Some(self.dofs()))?.0)
    }
}

#[pymethods]
impl PyProblem {
    #[new]
    #[pyo3(signature = (
        *,
        current_position,
        current_velocity = None,
        current_acceleration = None,
        target_position = None,
        target_velocity = None,
        target_acceleration = None,
        max_velocity = None,
        max_acceleration,
        max_jerk,
        min_velocity = None,
        min_acceleration = None,
        enabled = None,
        control_interface = "position",
        synchronization = "time",
        duration_discretization = "continuous",
        cycle_s = None,
        minimum_duration_s = None,
        min_position = None,
        max_position = None,
        waypoints = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        current_position: &Bound<'_, PyAny>,
        current_velocity: Option<&Bound<'_, PyAny>>,
        current_acceleration: Option<&Bound<'_, PyAny>>,
        target_position: Option<&Bound<'_, PyAny>>,
        target_velocity: Option<&Bound<'_, PyAny>>,
        target_acceleration: Option<&Bound<'_, PyAny>>,
        max_velocity: Option<&Bound<'_, PyAny>>,
        max_acceleration: &Bound<'_, PyAny>,
        max_jerk: &Bound<'_, PyAny>,
        min_velocity: Option<&Bound<'_, PyAny>>,
        min_acceleration: Option<&Bound<'_, PyAny>>,
        enabled: Option<&Bound<'_, PyAny>>,
        control_interface: &str,
        synchronization: &str,
        duration_discretization: &str,
        cycle_s: Option<&Bound<'_, PyAny>>,
        minimum_duration_s: Option<&Bound<'_, PyAny>>,
        min_position: Option<&Bound<'_, PyAny>>,
        max_position: Option<&Bound<'_, PyAny>>,
        waypoints: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let (p0, n) = read_reals(py, "current_position", current_position, None)?;
        let mut input = Input::new(n);
        let options =
            Options::parse(py, control_interface, synchronization, duration_discretization, cycle_s)?;
        options.apply(&mut input);
        input.current_position = p0;
        let d = Some(n);
        let opt = |field, value: Option<&Bound<'_, PyAny>>, default: Real| -> PyResult<[Real; MAX_DOFS]> {
            match value {
                Some(v) => Ok(read_reals(py, field, v, d)?.0),
                None => Ok([default; MAX_DOFS]),
            }
        };
        input.current_velocity = opt("current_velocity", current_velocity, 0.0)?;
        input.current_acceleration = opt("current_acceleration", current_acceleration, 0.0)?;
        input.target_position = opt("target_position", target_position, 0.0)?;
        input.target_velocity = opt("target_velocity", target_velocity, 0.0)?;
        input.target_acceleration = opt("target_acceleration", target_acceleration, 0.0)?;
        input.max_velocity = opt("max_velocity", max_velocity, UNBOUNDED_VELOCITY)?;
        input.max_acceleration = read_reals(py, "max_acceleration", max_acceleration, d)?.0;
        input.max_jerk = read_reals(py, "max_jerk", max_jerk, d)?.0;
        input.min_velocity =
            min_velocity.map(|v| read_reals(py, "min_velocity", v, d)).transpose()?.map(|x| x.0);
        input.min_acceleration =
            min_acceleration.map(|v| read_reals(py, "min_acceleration", v, d)).transpose()?.map(|x| x.0);
        input.min_position =
            min_position.map(|v| read_reals(py, "min_position", v, d)).transpose()?.map(|x| x.0);
        input.max_position =
            max_position.map(|v| read_reals(py, "max_position", v, d)).transpose()?.map(|x| x.0);
        if let Some(e) = enabled {
            input.enabled = read_bools(py, "enabled", e, n)?;
        }
        input.minimum_duration_s =
            minimum_duration_s.map(|m| read_scalar(py, "minimum_duration_s", m)).transpose()?;
        let problem = Self {
            input,
            cycle_s: options.cycle_s,
            target_given: target_position.is_some(),
            vmax_given: max_velocity.is_some(),
            waypoints: waypoints.map(|w| crate::otg_waypoints::read_waypoints(py, w, n)).transpose()?,
        };
        problem.check(py)?;
        Ok(problem)
    }

    /// Number of degrees of freedom.
    #[getter(dofs)]
    fn get_dofs(&self) -> usize {
        self.dofs()
    }

    /// Validate the whole problem; raises `InvalidInputError` naming the field, DoF and value.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        self.check(py)
    }

    /// A copy that can be changed independently.
    fn copy(&self) -> Self {
        self.clone()
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    #[getter]
    fn current_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.current_position)
    }
    #[setter]
    fn set_current_position(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.current_position = self.read(py, "current_position", value)?;
        Ok(())
    }
    #[getter]
    fn current_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.current_velocity)
    }
    #[setter]
    fn set_current_velocity(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.current_velocity = self.read(py, "current_velocity", value)?;
        Ok(())
    }
    #[getter]
    fn current_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.current_acceleration)
    }
    #[setter]
    fn set_current_acceleration(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.current_acceleration = self.read(py, "current_acceleration", value)?;
        Ok(())
    }
    #[getter]
    fn target_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.target_position)
    }
    #[setter]
    fn set_target_position(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.target_position = self.read(py, "target_position", value)?;
        self.target_given = true;
        Ok(())
    }
    #[getter]
    fn target_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.target_velocity)
    }
    #[setter]
    fn set_target_velocity(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.target_velocity = self.read(py, "target_velocity", value)?;
        Ok(())
    }
    #[getter]
    fn target_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.target_acceleration)
    }
    #[setter]
    fn set_target_acceleration(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.target_acceleration = self.read(py, "target_acceleration", value)?;
        Ok(())
    }
    #[getter]
    fn max_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.max_velocity)
    }
    #[setter]
    fn set_max_velocity(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.max_velocity = self.read(py, "max_velocity", value)?;
        self.vmax_given = true;
        Ok(())
    }
    #[getter]
    fn max_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.max_acceleration)
    }
    #[setter]
    fn set_max_acceleration(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.max_acceleration = self.read(py, "max_acceleration", value)?;
        Ok(())
    }
    #[getter]
    fn max_jerk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.get(py, &self.input.max_jerk)
    }
    #[setter]
    fn set_max_jerk(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.max_jerk = self.read(py, "max_jerk", value)?;
        Ok(())
    }
    /// Lower velocity limits, or None for `-max_velocity`.
    #[getter]
    fn min_velocity<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.input.min_velocity.as_ref().map(|v| self.get(py, v))
    }
    #[setter]
    fn set_min_velocity(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.input.min_velocity = value.map(|v| self.read(py, "min_velocity", v)).transpose()?;
        Ok(())
    }
    /// Lower acceleration limits, or None for `-max_acceleration`.
    #[getter]
    fn min_acceleration<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.input.min_acceleration.as_ref().map(|v| self.get(py, v))
    }
    #[setter]
    fn set_min_acceleration(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.input.min_acceleration = value.map(|v| self.read(py, "min_acceleration", v)).transpose()?;
        Ok(())
    }
    /// Lower position limits, or None for no lower limit. The trajectory stays above them.
    #[getter]
    fn min_position<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.input.min_position.as_ref().map(|v| self.get(py, v))
    }
    #[setter]
    fn set_min_position(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.input.min_position = value.map(|v| self.read(py, "min_position", v)).transpose()?;
        Ok(())
    }
    /// Upper position limits, or None for no upper limit. The trajectory stays below them.
    #[getter]
    fn max_position<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.input.max_position.as_ref().map(|v| self.get(py, v))
    }
    #[setter]
    fn set_max_position(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.input.max_position = value.map(|v| self.read(py, "max_position", v)).transpose()?;
        Ok(())
    }
    /// Per-DoF enable flags; a disabled DoF keeps its current acceleration.
    #[getter]
    fn enabled<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.input.enabled[..self.dofs()])
    }
    #[setter]
    fn set_enabled(&mut self, py: Python<'_>, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.input.enabled = read_bools(py, "enabled", value, self.dofs())?;
        Ok(())
    }
    /// 'position' or 'velocity'.
    #[getter]
    fn control_interface(&self) -> &'static str {
        control_interface_name(self.input.control_interface)
    }
    #[setter]
    fn set_control_interface(&mut self, py: Python<'_>, value: &str) -> PyResult<()> {
        self.input.control_interface = parse_control_interface(py, value)?;
        Ok(())
    }
    /// 'time', 'time_if_necessary', 'phase' or 'none'.
    #[getter]
    fn synchronization(&self) -> &'static str {
        synchronization_name(self.input.synchronization)
    }
    #[setter]
    fn set_synchronization(&mut self, py: Python<'_>, value: &str) -> PyResult<()> {
        self.input.synchronization = parse_synchronization(py, value)?;
        Ok(())
    }
    /// 'continuous' or 'discrete'.
    #[getter]
    fn duration_discretization(&self) -> &'static str {
        discretization_name(self.input.duration_discretization)
    }
    #[setter]
    fn set_duration_discretization(&mut self, py: Python<'_>, value: &str) -> PyResult<()> {
        self.input.duration_discretization = parse_discretization(py, value)?;
        Ok(())
    }
    /// Control cycle [s] for discrete durations, or None.
    #[getter]
    fn cycle_s(&self) -> Option<f64> {
        self.cycle_s
    }
    #[setter]
    fn set_cycle_s(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.cycle_s = value.map(|v| read_scalar(py, "cycle_s", v)).transpose()?;
        self.input.cycle_s = self.cycle_s.unwrap_or(Input::new(1).cycle_s);
        Ok(())
    }
    /// Lower bound on the duration [s], or None.
    #[getter]
    fn minimum_duration_s(&self) -> Option<f64> {
        self.input.minimum_duration_s
    }
    #[setter]
    fn set_minimum_duration_s(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.input.minimum_duration_s =
            value.map(|v| read_scalar(py, "minimum_duration_s", v)).transpose()?;
        Ok(())
    }

    /// Intermediate waypoints as an array of shape (k, dofs), or None. `plan` passes through
    /// them in order without stopping where it need not; `Generator` does not take them.
    #[getter]
    fn waypoints<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        self.waypoints.as_ref().map(|w| matrix(py, w.clone(), w.len() / self.dofs(), self.dofs())).transpose()
    }
    #[setter]
    fn set_waypoints(&mut self, py: Python<'_>, value: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        self.waypoints =
            value.map(|w| crate::otg_waypoints::read_waypoints(py, w, self.dofs())).transpose()?;
        Ok(())
    }

    /// Every field, as Python source that rebuilds the problem (for bug reports).
    fn __repr__(&self) -> String {
        let i = &self.input;
        let n = i.dofs;
        let list = |x: &[Real; MAX_DOFS]| python_floats(&x[..n]);
        let optional = |x: &Option<[Real; MAX_DOFS]>| x.as_ref().map_or("None".to_owned(), list);
        let scalar = |x: Option<f64>| x.map_or("None".to_owned(), python_float);
        let enabled: Vec<&str> = i.enabled[..n].iter().map(|&e| if e { "True" } else { "False" }).collect();
        format!(
            "Problem(current_position={}, current_velocity={}, current_acceleration={}, \
             target_position={}, target_velocity={}, target_acceleration={}, max_velocity={}, \
             max_acceleration={}, max_jerk={}, min_velocity={}, min_acceleration={}, enabled=[{}], \
             control_interface={:?}, synchronization={:?}, duration_discretization={:?}, \
             cycle_s={}, minimum_duration_s={}, min_position={}, max_position={}{})",
            list(&i.current_position),
            list(&i.current_velocity),
            list(&i.current_acceleration),
            list(&i.target_position),
            list(&i.target_velocity),
            list(&i.target_acceleration),
            list(&i.max_velocity),
            list(&i.max_acceleration),
            list(&i.max_jerk),
            optional(&i.min_velocity),
            optional(&i.min_acceleration),
            enabled.join(", "),
            control_interface_name(i.control_interface),
            synchronization_name(i.synchronization),
            discretization_name(i.duration_discretization),
            scalar(self.cycle_s),
            scalar(i.minimum_duration_s),
            optional(&i.min_position),
            optional(&i.max_position),
            match &self.waypoints {
                Some(w) =>
                    format!(", waypoints=[{}]", w.chunks(n).map(python_floats).collect::<Vec<_>>().join(", ")),
                None => String::new(),
            },
        )
    }
}

// ---------------------------------------------------------------------------------------------
// Trajectory

/// A planned trajectory: its duration, the state at any time and per-DoF details.
#[pyclass(module = "lissom._native", name = "Trajectory", frozen)]
pub struct PyTrajectory {
    inner: Planned,
}

type States<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);
type States4<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);
type Pair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);
type Samples<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);
type Samples4<'py> = (
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray2<f64>>,
);

impl PyTrajectory {
    fn state_at(&self, py: Python<'_>, t_s: f64) -> PyResult<[[Real; MAX_DOFS]; 4]> {
        if !t_s.is_finite() {
            return Err(invalid_input(
                py,
                format!("t_s = {t_s} is not finite"),
                Some("t_s"),
                None,
                Some(t_s),
            ));
        }
        let mut s = [[0.0; MAX_DOFS]; 4];
        let [p, v, a, j] = &mut s;
        self.inner.at(t_s, p, v, a, j);
        Ok(s)
    }

    /// Sample at every time; returns (P, V, A, J) flattened row-major (n, dofs).
    fn sample_all(&self, py: Python<'_>, times_s: &Bound<'_, PyAny>) -> PyResult<(usize, [Vec<f64>; 4])> {
        let times: PyArrayLikeDyn<'_, f64, AllowTypeChange> = times_s
            .extract()
            .map_err(|e| invalid(py, "times_s", format!("times_s must be a sequence of numbers: {e}")))?;
        let view = times.as_array();
        if view.ndim() != 1 {
            return Err(shape_error(py, "times_s", view.shape(), "(n,)"));
        }
        if let Some((i, &t)) = view.iter().enumerate().find(|(_, t)| !t.is_finite()) {
            let message = format!("times_s[{i}] = {t} is not finite");
            return Err(invalid_input(py, message, Some("times_s"), Some(i), Some(t)));
        }
        let n = view.len();
        let traj = &self.inner;
        let work = || sample_into(traj, view.iter().copied(), n);
        let out = if n * traj.dofs() > DETACH_SAMPLES { py.detach(work) } else { work() };
        Ok((n, out))
    }

    fn check_dof(&self, py: Python<'_>, dof: usize) -> PyResult<usize> {
        if dof < self.inner.dofs() {
            Ok(dof)
        } else {
            let message = format!("dof = {dof} is out of range for {} DoFs", self.inner.dofs());
            Err(invalid_input(py, message, Some("dof"), None, Some(dof as f64)))
        }
    }
}

fn sample_into(traj: &Planned, times: impl Iterator<Item = f64>, n: usize) -> [Vec<f64>; 4] {
    let dofs = traj.dofs();
    let mut out = [vec![0.0; n * dofs], vec![0.0; n * dofs], vec![0.0; n * dofs], vec![0.0; n * dofs]];
    let [p, v, a, j] = &mut out;
    for (k, t) in times.enumerate() {
        let r = k * dofs..(k + 1) * dofs;
        traj.at(t, &mut p[r.clone()], &mut v[r.clone()], &mut a[r.clone()], &mut j[r]);
    }
    out
}

fn matrix(py: Python<'_>, data: Vec<f64>, n: usize, dofs: usize) -> PyResult<Bound<'_, PyArray2<f64>>> {
    let array = Array2::from_shape_vec((n, dofs), data)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("internal shape error: {e}")))?;
    Ok(array.into_pyarray(py))
}

fn vector<'py>(py: Python<'py>, values: &[Real]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

#[pymethods]
impl PyTrajectory {
    /// Number of degrees of freedom.
    #[getter]
    fn dofs(&self) -> usize {
        self.inner.dofs()
    }

    /// Duration [s]: when the last DoF reaches its target.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.duration_s()
    }

    /// For each DoF, the shortest duration it could reach its target in on its own [s].
    /// Computed when asked (planning finds it only for the DoFs that limit the plan): about
    /// one single-DoF plan per other DoF.
    #[getter]
    fn independent_min_durations_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.independent_min_durations_s().into_pyarray(py)
    }

    /// When the plan could not avoid crossing a position limit: the time [s] from which on
    /// every DoF is inside its limits for good; None otherwise.
    #[getter]
    fn position_limit_recovery_s(&self) -> Option<f64> {
        self.inner.position_limit_recovery_s()
    }

    /// For each DoF, when its own profile ends [s] (equal to `duration_s` unless the DoF is
    /// not synchronized).
    #[getter]
    fn profile_durations_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.profile_durations_s().into_pyarray(py)
    }

    /// State at `t_s` as numpy arrays `(position, velocity, acceleration)` of shape (dofs,).
    /// Before 0 the start is held; after the end each DoF keeps its final acceleration.
    fn at<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<States<'py>> {
        let [p, v, a, _] = self.state_at(py, t_s)?;
        let n = self.inner.dofs();
        Ok((vector(py, &p[..n]), vector(py, &v[..n]), vector(py, &a[..n])))
    }

    /// Like `at`, plus the jerk of the segment in force: `(p, v, a, j)`.
    fn at_with_jerk<'py>(&self, py: Python<'py>, t_s: f64) -> PyResult<States4<'py>> {
        let [p, v, a, j] = self.state_at(py, t_s)?;
        let n = self.inner.dofs();
        Ok((vector(py, &p[..n]), vector(py, &v[..n]), vector(py, &a[..n]), vector(py, &j[..n])))
    }

    /// States at many times in one call: `(P, V, A)`, each of shape (len(times_s), dofs).
    fn sample<'py>(&self, py: Python<'py>, times_s: &Bound<'py, PyAny>) -> PyResult<Samples<'py>> {
        let (n, [p, v, a, _]) = self.sample_all(py, times_s)?;
        let d = self.inner.dofs();
        Ok((matrix(py, p, n, d)?, matrix(py, v, n, d)?, matrix(py, a, n, d)?))
    }

    /// Like `sample`, plus the jerk: `(P, V, A, J)`.
    fn sample_with_jerk<'py>(&self, py: Python<'py>, times_s: &Bound<'py, PyAny>) -> PyResult<Samples4<'py>> {
        let (n, [p, v, a, j]) = self.sample_all(py, times_s)?;
        let d = self.inner.dofs();
        Ok((matrix(py, p, n, d)?, matrix(py, v, n, d)?, matrix(py, a, n, d)?, matrix(py, j, n, d)?))
    }

    /// Position extrema per DoF over [0, duration]: a dict of arrays of shape (dofs,) with keys
    /// 'min', 't_min_s', 'max', 't_max_s'.
    fn position_extrema<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = self.inner.dofs();
        let e: Vec<_> = (0..n).map(|i| self.inner.position_extrema(i)).collect();
        let d = PyDict::new(py);
        d.set_item("min", e.iter().map(|x| x.min).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("t_min_s", e.iter().map(|x| x.t_min_s).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("max", e.iter().map(|x| x.max).collect::<Vec<_>>().into_pyarray(py))?;
        d.set_item("t_max_s", e.iter().map(|x| x.t_max_s).collect::<Vec<_>>().into_pyarray(py))?;
        Ok(d)
    }

    /// The constant-jerk segments of DoF `dof`: `(durations_s, jerks)`, each of shape (k,).
    fn segments<'py>(&self, py: Python<'py>, dof: usize) -> PyResult<Pair<'py>> {
        let (t, j): (Vec<f64>, Vec<f64>) = self.inner.pieces(self.check_dof(py, dof)?).into_iter().unzip();
        Ok((t.into_pyarray(py), j.into_pyarray(py)))
    }

    /// The state of DoF `dof` at the start of every segment and at the end:
    /// `(p, v, a)`, each of shape (k + 1,).
    fn knots<'py>(&self, py: Python<'py>, dof: usize) -> PyResult<States<'py>> {
        let knots = self.inner.knots(self.check_dof(py, dof)?);
        let p: Vec<f64> = knots.iter().map(|k| k.0).collect();
        let v: Vec<f64> = knots.iter().map(|k| k.1).collect();
        let a: Vec<f64> = knots.iter().map(|k| k.2).collect();
        Ok((p.into_pyarray(py), v.into_pyarray(py), a.into_pyarray(py)))
    }

    /// When each intermediate waypoint is passed [s], shape (k,) (empty without waypoints).
    #[getter]
    fn waypoint_times_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.inner.waypoint_times_s().into_pyarray(py)
    }

    /// The velocity with which each intermediate waypoint is passed, shape (k, dofs).
    #[getter]
    fn waypoint_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (k, data) = self.inner.waypoint_velocities();
        matrix(py, data, k, self.inner.dofs())
    }

    fn __repr__(&self) -> String {
        match &self.inner {
            Planned::Plain(t) => format!("Trajectory(dofs={}, duration_s={})", t.dofs(), t.duration_s()),
            Planned::Waypoints(t) => format!(
                "Trajectory(dofs={}, duration_s={}, waypoints={})",
                t.dofs(),
                t.duration_s(),
                t.segment_count() - 1
            ),
        }
    }
}

/// Plan the time-optimal trajectory for `problem` (through its waypoints, if it has any).
///
/// Raises `InvalidInputError` (a `ValueError`) for invalid input and `PlanningError` when no
/// trajectory was found. Holds the GIL: one plan takes microseconds, less than releasing and
/// re-acquiring it would be worth. A plan through waypoints takes milliseconds and releases it.
#[pyfunction(name = "plan")]
fn py_plan(py: Python<'_>, problem: PyRef<'_, PyProblem>) -> PyResult<PyTrajectory> {
    check_given(py, &problem.input, problem.cycle_s, problem.target_given, problem.vmax_given)?;
    if let Some(w) = problem.waypoints.as_deref().filter(|w| !w.is_empty()) {
        let mut inner = Box::new(WaypointTrajectory::new());
        let input = &problem.input;
        py.detach(|| plan_waypoints(input, w, &mut inner)).map_err(|e| waypoint_error(py, &e))?;
        return Ok(PyTrajectory { inner: Planned::Waypoints(inner) });
    }
    let mut inner = Box::new(Trajectory::new());
    match plan(&problem.input, &mut inner) {
        Ok(()) => Ok(PyTrajectory { inner: Planned::Plain(inner) }),
        // The braking trajectory is usable: hand it over with the error.
        Err(e) if e.trajectory_usable() => {
            let err = plan_error(py, &e);
            err.value(py).setattr("trajectory", PyTrajectory { inner: Planned::Plain(inner) })?;
            Err(err)
        }
        Err(e) => Err(plan_error(py, &e)),
    }
}

// ---------------------------------------------------------------------------------------------
// plan_batch

/// One per-DoF field of a batch: a row per problem, or one row shared by all.
enum Column<'a> {
    Rows(ArrayView2<'a, f64>),
    Shared(ArrayView1<'a, f64>),
}

impl Column<'_> {
    #[inline]
    fn fill(&self, row: usize, out: &mut [Real]) {
        match self {
            Column::Rows(v) => out.iter_mut().zip(v.row(row)).for_each(|(o, x)| *o = *x),
            Column::Shared(v) => out.iter_mut().zip(v.iter()).for_each(|(o, x)| *o = *x),
        }
    }
}

fn column<'a>(
    py: Python<'_>,
    field: &str,
    view: ArrayViewD<'a, f64>,
    n: usize,
    dofs: usize,
) -> PyResult<Column<'a>> {
    let shape = view.shape().to_vec();
    let expected = format!("({n}, {dofs}) or ({dofs},)");
    match view.ndim() {
        2 if shape == [n, dofs] => Ok(Column::Rows(
            view.into_dimensionality::<Ix2>().map_err(|_| shape_error(py, field, &shape, &expected))?,
        )),
        1 if shape == [dofs] => Ok(Column::Shared(
            view.into_dimensionality::<Ix1>().map_err(|_| shape_error(py, field, &shape, &expected))?,
        )),
        _ => Err(shape_error(py, field, &shape, &expected)),
    }
}

fn column_of<'a>(
    py: Python<'_>,
    field: &str,
    array: &'a Option<PyArrayLikeDyn<'_, f64, AllowTypeChange>>,
    n: usize,
    dofs: usize,
) -> PyResult<Option<Column<'a>>> {
    array.as_ref().map(|a| column(py, field, a.as_array(), n, dofs)).transpose()
}

fn required_array<'py>(
    py: Python<'py>,
    field: &str,
    obj: &Bound<'py, PyAny>,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    obj.extract().map_err(|e| invalid(py, field, format!("{field} must be an array of numbers: {e}")))
}

fn batch_array<'py>(
    py: Python<'py>,
    field: &str,
    obj: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<PyArrayLikeDyn<'py, f64, AllowTypeChange>>> {
    obj.map(|o| required_array(py, field, o)).transpose()
}

/// Everything a batch worker reads: one column per field, shared options.
struct Batch<'a> {
    template: Input,
    current_position: Column<'a>,
    current_velocity: Option<Column<'a>>,
    current_acceleration: Option<Column<'a>>,
    target_position: Option<Column<'a>>,
    target_velocity: Option<Column<'a>>,
    target_acceleration: Option<Column<'a>>,
    max_velocity: Option<Column<'a>>,
    max_acceleration: Column<'a>,
    max_jerk: Column<'a>,
    min_velocity: Option<Column<'a>>,
    min_acceleration: Option<Column<'a>>,
    min_position: Option<Column<'a>>,
    max_position: Option<Column<'a>>,
    /// Per-row enable flags (a shared row is folded into `template`).
    enabled: Option<ArrayView2<'a, bool>>,
    minimum_duration_s: Option<ArrayView1<'a, f64>>,
    waypoints: Option<BatchWaypoints<'a>>,
}

/// `plan_batch`'s waypoints: `k` per problem, (n, k, dofs) or one (k, dofs) set for all.
enum BatchWaypoints<'a> {
    Rows(ArrayView3<'a, f64>),
    Shared(ArrayView2<'a, f64>),
}

impl BatchWaypoints<'_> {
    /// Row `row`'s waypoints, row-major, into `out`; returns how many values.
    fn fill(&self, row: usize, out: &mut [Real]) -> usize {
        fn copy<'x>(values: impl Iterator<Item = &'x f64>, out: &mut [Real]) -> usize {
            out.iter_mut().zip(values).map(|(o, x)| *o = *x).count()
        }
        match self {
            BatchWaypoints::Rows(v) => copy(v.index_axis(Axis(0), row).iter(), out),
            BatchWaypoints::Shared(v) => copy(v.iter(), out),
        }
    }
}

impl Batch<'_> {
    /// Plan rows `start..start + durations.len()`; keep each trajectory when `kept` is given.
    fn run(
        &self,
        start: usize,
        durations: &mut [f64],
        codes: &mut [i32],
        mut kept: Option<&mut [Option<Planned>]>,
    ) {
        let mut input = self.template;
        let mut trajectory = Trajectory::new();
        let mut through = self.waypoints.as_ref().map(|_| Box::new(WaypointTrajectory::new()));
        let mut points = [0.0; MAX_WAYPOINTS * MAX_DOFS];
        let dofs = input.dofs;
        let fill = |c: &Option<Column<'_>>, row, out: &mut [Real]| {
            if let Some(c) = c {
                c.fill(row, out);
            }
        };
        for k in 0..durations.len() {
            let row = start + k;
            self.current_position.fill(row, &mut input.current_position[..dofs]);
            fill(&self.current_velocity, row, &mut input.current_velocity[..dofs]);
            fill(&self.current_acceleration, row, &mut input.current_acceleration[..dofs]);
            fill(&self.target_position, row, &mut input.target_position[..dofs]);
            fill(&self.target_velocity, row, &mut input.target_velocity[..dofs]);
            fill(&self.target_acceleration, row, &mut input.target_acceleration[..dofs]);
            fill(&self.max_velocity, row, &mut input.max_velocity[..dofs]);
            self.max_acceleration.fill(row, &mut input.max_acceleration[..dofs]);
            self.max_jerk.fill(row, &mut input.max_jerk[..dofs]);
            if let (Some(c), Some(v)) = (&self.min_velocity, input.min_velocity.as_mut()) {
                c.fill(row, &mut v[..dofs]);
            }
            if let (Some(c), Some(a)) = (&self.min_acceleration, input.min_acceleration.as_mut()) {
                c.fill(row, &mut a[..dofs]);
            }
            if let (Some(c), Some(p)) = (&self.min_position, input.min_position.as_mut()) {
                c.fill(row, &mut p[..dofs]);
            }
            if let (Some(c), Some(p)) = (&self.max_position, input.max_position.as_mut()) {
                c.fill(row, &mut p[..dofs]);
            }
            if let Some(v) = &self.enabled {
                input.enabled.iter_mut().zip(v.row(row)).for_each(|(o, x)| *o = *x);
            }
            if let Some(m) = &self.minimum_duration_s {
                input.minimum_duration_s = Some(m[row]);
            }
            if let (Some(w), Some(wt)) = (&self.waypoints, through.as_mut()) {
                let m = w.fill(row, &mut points);
                match plan_waypoints(&input, &points[..m], wt) {
                    Ok(()) => {
                        durations[k] = wt.duration_s();
                        codes[k] = ResultCode::Working as i32;
                        if let Some(kept) = kept.as_deref_mut() {
                            kept[k] = Some(Planned::Waypoints(wt.clone()));
                        }
                    }
                    Err(e) => {
                        durations[k] = Real::NAN;
                        codes[k] = waypoint_code(&e) as i32;
                    }
                }
                continue;
            }
            let result = plan(&input, &mut trajectory);
            match result {
                // An unavoidable position-limit crossing still has its (braking) trajectory.
                Ok(()) | Err(PlanError::PositionLimitUnavoidable { .. }) => {
                    durations[k] = trajectory.duration_s();
                    codes[k] =
                        result.map_or_else(|e| ResultCode::from(e) as i32, |()| ResultCode::Working as i32);
                    if let Some(kept) = kept.as_deref_mut() {
                        kept[k] = Some(Planned::Plain(Box::new(trajectory)));
                    }
                }
                Err(e) => {
                    durations[k] = Real::NAN;
                    codes[k] = ResultCode::from(e) as i32;
                }
            }
        }
    }
}

/// Plan `n` problems in one call. Per-DoF fields are arrays of shape (n, dofs), or (dofs,) to
/// share one row across all problems; `current_position` must be (n, dofs). Returns
/// `(durations_s, codes)`: float64 (n,) with NaN where planning failed, and int32 (n,) with
/// 0 for success or the ResultCode of the failure (-100 for invalid input; -102, an
/// unavoidable position-limit crossing, keeps its duration and braking trajectory). With
/// `trajectories=True` a third element is the list of trajectories (None where planning
/// failed). `min_position` / `max_position` are optional position limits like the others.
/// `waypoints` are (n, k, dofs) or a shared (k, dofs): each row is planned through them as
/// `plan` plans a `Problem` with those waypoints. The GIL is released while planning;
/// `threads` > 1 splits the rows over that many threads.
#[pyfunction]
#[pyo3(signature = (
    *,
    current_position,
    current_velocity = None,
    current_acceleration = None,
    target_position = None,
    target_velocity = None,
    target_acceleration = None,
    max_velocity = None,
    max_acceleration,
    max_jerk,
    min_velocity = None,
    min_acceleration = None,
    enabled = None,
    control_interface = "position",
    synchronization = "time",
    duration_discretization = "continuous",
    cycle_s = None,
    minimum_duration_s = None,
    threads = 1,
    trajectories = false,
    min_position = None,
    max_position = None,
    waypoints = None,
))]
#[allow(clippy::too_many_arguments)]
fn plan_batch<'py>(
    py: Python<'py>,
    current_position: &Bound<'py, PyAny>,
    current_velocity: Option<&Bound<'py, PyAny>>,
    current_acceleration: Option<&Bound<'py, PyAny>>,
    target_position: Option<&Bound<'py, PyAny>>,
    target_velocity: Option<&Bound<'py, PyAny>>,
    target_acceleration: Option<&Bound<'py, PyAny>>,
    max_velocity: Option<&Bound<'py, PyAny>>,
    max_acceleration: &Bound<'py, PyAny>,
    max_jerk: &Bound<'py, PyAny>,
    min_velocity: Option<&Bound<'py, PyAny>>,
    min_acceleration: Option<&Bound<'py, PyAny>>,
    enabled: Option<&Bound<'py, PyAny>>,
    control_interface: &str,
    synchronization: &str,
    duration_discretization: &str,
    cycle_s: Option<&Bound<'py, PyAny>>,
    minimum_duration_s: Option<&Bound<'py, PyAny>>,
    threads: usize,
    trajectories: bool,
    min_position: Option<&Bound<'py, PyAny>>,
    max_position: Option<&Bound<'py, PyAny>>,
    waypoints: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let options = Options::parse(py, control_interface, synchronization, duration_discretization, cycle_s)?;
    let cp = required_array(py, "current_position", current_position)?;
    let (n, dofs) = match cp.as_array() {
        v if v.ndim() == 2 => (v.shape()[0], v.shape()[1]),
        v => return Err(shape_error(py, "current_position", v.shape(), "(n, dofs)")),
    };
    check_len(py, "current_position", dofs, None)?;
    let mut template = Input::new(dofs);
    options.apply(&mut template);
    check_given(py, &template, options.cycle_s, target_position.is_some(), max_velocity.is_some())?;
    template.max_velocity = [UNBOUNDED_VELOCITY; MAX_DOFS];
    template.min_velocity = min_velocity.map(|_| [0.0; MAX_DOFS]);
    template.min_acceleration = min_acceleration.map(|_| [0.0; MAX_DOFS]);
    template.min_position = min_position.map(|_| [0.0; MAX_DOFS]);
    template.max_position = max_position.map(|_| [0.0; MAX_DOFS]);

    let cv = batch_array(py, "current_velocity", current_velocity)?;
    let ca = batch_array(py, "current_acceleration", current_acceleration)?;
    let tp = batch_array(py, "target_position", target_position)?;
    let tv = batch_array(py, "target_velocity", target_velocity)?;
    let ta = batch_array(py, "target_acceleration", target_acceleration)?;
    let vmax = batch_array(py, "max_velocity", max_velocity)?;
    let amax = required_array(py, "max_acceleration", max_acceleration)?;
    let jmax = required_array(py, "max_jerk", max_jerk)?;
    let vmin = batch_array(py, "min_velocity", min_velocity)?;
    let amin = batch_array(py, "min_acceleration", min_acceleration)?;
    let pmin = batch_array(py, "min_position", min_position)?;
    let pmax = batch_array(py, "max_position", max_position)?;
    let en: Option<PyArrayLikeDyn<'py, bool, AllowTypeChange>> = enabled
        .map(|o| {
            o.extract()
                .map_err(|e| invalid(py, "enabled", format!("enabled must be an array of booleans: {e}")))
        })
        .transpose()?;
    let md = batch_array(py, "minimum_duration_s", minimum_duration_s)?;
    let wp = batch_array(py, "waypoints", waypoints)?;

    let col = |field: &str, a| column_of(py, field, a, n, dofs);
    let enabled_column = match en.as_ref().map(|e| e.as_array()) {
        None => None,
        Some(v) if v.shape() == [n, dofs] => v.into_dimensionality::<Ix2>().ok(),
        Some(v) if v.shape() == [dofs] => {
            template.enabled.iter_mut().zip(v.iter()).for_each(|(o, x)| *o = *x);
            None
        }
        Some(v) => return Err(shape_error(py, "enabled", v.shape(), &format!("({n}, {dofs}) or ({dofs},)"))),
    };
    let minimum = match md.as_ref().map(|m| m.as_array()) {
        None => None,
        Some(v) if v.ndim() == 0 => {
            template.minimum_duration_s = v.iter().next().copied();
            None
        }
        Some(v) if v.shape() == [n] => v.into_dimensionality::<Ix1>().ok(),
        Some(v) => return Err(shape_error(py, "minimum_duration_s", v.shape(), &format!("() or ({n},)"))),
    };
    let waypoint_rows = match wp.as_ref().map(|w| w.as_array()) {
        None => None,
        Some(v) => {
            let shape = v.shape().to_vec();
            let expected = format!("({n}, k, {dofs}) or (k, {dofs}) with k <= {MAX_WAYPOINTS}");
            let fits = |k: usize, d: usize| d == dofs && k <= MAX_WAYPOINTS;
            match shape.len() {
                3 if shape[0] == n && fits(shape[1], shape[2]) => {
                    v.into_dimensionality::<Ix3>().ok().map(BatchWaypoints::Rows)
                }
                2 if fits(shape[0], shape[1]) => {
                    v.into_dimensionality::<Ix2>().ok().map(BatchWaypoints::Shared)
                }
                _ => return Err(shape_error(py, "waypoints", &shape, &expected)),
            }
        }
    };
    let batch = Batch {
        template,
        current_position: column(py, "current_position", cp.as_array(), n, dofs)?,
        current_velocity: col("current_velocity", &cv)?,
        current_acceleration: col("current_acceleration", &ca)?,
        target_position: col("target_position", &tp)?,
        target_velocity: col("target_velocity", &tv)?,
        target_acceleration: col("target_acceleration", &ta)?,
        max_velocity: col("max_velocity", &vmax)?,
        max_acceleration: column(py, "max_acceleration", amax.as_array(), n, dofs)?,
        max_jerk: column(py, "max_jerk", jmax.as_array(), n, dofs)?,
        min_velocity: col("min_velocity", &vmin)?,
        min_acceleration: col("min_acceleration", &amin)?,
        min_position: col("min_position", &pmin)?,
        max_position: col("max_position", &pmax)?,
        enabled: enabled_column,
        minimum_duration_s: minimum,
        waypoints: waypoint_rows,
    };

    let mut durations = vec![0.0; n];
    let mut codes = vec![0_i32; n];
    let mut kept: Vec<Option<Planned>> =
        if trajectories { std::iter::repeat_with(|| None).take(n).collect() } else { Vec::new() };
    let threads = threads.clamp(1, 64).min(n.max(1));
    py.detach(|| {
        let chunk = n.div_ceil(threads).max(1);
        let mut kept_chunks = kept.chunks_mut(chunk);
        std::thread::scope(|s| {
            for (k, (d, c)) in durations.chunks_mut(chunk).zip(codes.chunks_mut(chunk)).enumerate() {
                let batch = &batch;
                let kc = kept_chunks.next();
                if threads == 1 {
                    batch.run(k * chunk, d, c, kc);
                } else {
                    s.spawn(move || batch.run(k * chunk, d, c, kc));
                }
            }
        });
    });
    let mut out = vec![durations.into_pyarray(py).into_any(), codes.into_pyarray(py).into_any()];
    if trajectories {
        let list = PyList::empty(py);
        for t in kept {
            match t {
                Some(inner) => list.append(PyTrajectory { inner })?,
                None => list.append(py.None())?,
            }
        }
        out.push(list.into_any());
    }
    PyTuple::new(py, out)
}

// ---------------------------------------------------------------------------------------------
// Generator

/// `Generator()` defaults: a 7-DoF arm at 100 Hz.
const DEFAULT_DOFS: i64 = 7;
const DEFAULT_CYCLE_S: f64 = 0.01;

/// `last_code` before the first update or after a reset: no state to pass on.
const NO_UPDATE: i32 = -1;

/// What one `Generator.update` produced.
#[pyclass(module = "lissom._native", name = "UpdateResult", frozen, freelist = 8)]
pub struct PyUpdateResult {
    code: i32,
    time_s: f64,
    new_calculation: bool,
    dofs: usize,
    state: [[Real; MAX_DOFS]; 4],
}

/// Errors shared by both `pass_to_input` methods: a failed update, or a DoF count mismatch.
fn check_pass(py: Python<'_>, code: i32, dofs: usize, input: &Input) -> PyResult<()> {
    if code < 0 {
        let message = format!("the last update failed with code {code}; there is no new state to pass on");
        let err = PlanningError::new_err(message);
        let _ = err.value(py).setattr("code", code);
        return Err(err);
    }
    if input.dofs != dofs {
        let message = format!("problem has {} DoFs, the generator {dofs}", input.dofs);
        return Err(invalid_input(py, message, Some("dofs"), None, Some(input.dofs as f64)));
    }
    Ok(())
}

#[pymethods]
impl PyUpdateResult {
    /// 0 working, 1 finished, negative: the ResultCode of the failure.
    #[getter]
    fn code(&self) -> i32 {
        self.code
    }
    /// True when the code is not an error (working or finished).
    #[getter]
    fn ok(&self) -> bool {
        self.code >= 0
    }
    /// True when the target state has been reached.
    #[getter]
    fn finished(&self) -> bool {
        self.code == ResultCode::Finished as i32
    }
    /// Time since the trajectory being followed was planned [s].
    #[getter]
    fn time_s(&self) -> f64 {
        self.time_s
    }
    /// Whether this update planned a new trajectory.
    #[getter]
    fn new_calculation(&self) -> bool {
        self.new_calculation
    }
    /// Position to command this cycle (NaN after a failed update).
    #[getter]
    fn new_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.state[0][..self.dofs])
    }
    /// Velocity to command this cycle (NaN after a failed update).
    #[getter]
    fn new_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.state[1][..self.dofs])
    }
    /// Acceleration to command this cycle (NaN after a failed update).
    #[getter]
    fn new_acceleration<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.state[2][..self.dofs])
    }
    /// Jerk of the segment in force (NaN after a failed update).
    #[getter]
    fn new_jerk<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        vector(py, &self.state[3][..self.dofs])
    }
    /// Copy the new state into `problem`'s current state (closing the loop for next cycle).
    fn pass_to_input(&self, py: Python<'_>, mut problem: PyRefMut<'_, PyProblem>) -> PyResult<()> {
        check_pass(py, self.code, self.dofs, &problem.input)?;
        let (input, n) = (&mut problem.input, self.dofs);
        input.current_position[..n].copy_from_slice(&self.state[0][..n]);
        input.current_velocity[..n].copy_from_slice(&self.state[1][..n]);
        input.current_acceleration[..n].copy_from_slice(&self.state[2][..n]);
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!(
            "UpdateResult(code={}, time_s={}, new_calculation={}, new_position={:?})",
            self.code,
            self.time_s,
            if self.new_calculation { "True" } else { "False" },
            &self.state[0][..self.dofs]
        )
    }
}

/// The online loop: call `update(problem)` once per control cycle, then
/// `result.pass_to_input(problem)` to feed the commanded state back.
///
/// The generator keeps the problem it planned for, advanced to the state it last commanded.
/// A fed-back problem therefore matches and the cycle only samples the stored trajectory; any
/// other change (a new target, a measured state, new limits) replans in the same call.
#[pyclass(module = "lissom._native", name = "Generator")]
pub struct PyGenerator {
    inner: Generator,
    output: Box<Output>,
    /// Code of the last update (-1 before the first), for `pass_to_input`.
    last_code: i32,
}

#[pymethods]
impl PyGenerator {
    #[new]
    #[pyo3(signature = (*, dofs = None, cycle_s = None))]
    fn new(
        py: Python<'_>,
        dofs: Option<&Bound<'_, PyAny>>,
        cycle_s: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let dofs: i64 = match dofs {
            None => DEFAULT_DOFS,
            Some(d) => {
                d.extract().map_err(|_| invalid(py, "dofs", format!("dofs = {d} is not an integer")))?
            }
        };
        let cycle_s = cycle_s.map(|c| read_scalar(py, "cycle_s", c)).transpose()?.unwrap_or(DEFAULT_CYCLE_S);
        let n = usize::try_from(dofs).unwrap_or(0);
        let inner = Generator::new(n, cycle_s).map_err(|e| input_error(py, &e))?;
        Ok(Self { inner, output: Box::default(), last_code: NO_UPDATE })
    }

    /// DoF count.
    #[getter]
    fn dofs(&self) -> usize {
        self.inner.dofs()
    }

    /// Cycle time [s].
    #[getter]
    fn cycle_s(&self) -> f64 {
        self.inner.cycle_s()
    }

    /// Time along the current trajectory [s].
    #[getter]
    fn time_s(&self) -> f64 {
        self.output.time_s
    }

    /// A copy of the trajectory being followed.
    #[getter]
    fn trajectory(&self) -> PyTrajectory {
        PyTrajectory { inner: Planned::Plain(Box::new(self.output.trajectory)) }
    }

    /// Forget the last plan: the next update replans even if the problem is unchanged.
    fn reset(&mut self) {
        self.inner.reset();
        self.last_code = NO_UPDATE;
    }

    /// One control cycle: replan if `problem` differs from the stored (advanced) one, advance one
    /// cycle, return the new state.
    ///
    /// Raises `InvalidInputError` for invalid input. Planning failures are returned as a
    /// negative `code` (the new state is then NaN).
    fn update(&mut self, py: Python<'_>, problem: PyRef<'_, PyProblem>) -> PyResult<PyUpdateResult> {
        if problem.waypoints.as_ref().is_some_and(|w| !w.is_empty()) {
            let message = "Generator does not follow waypoints: plan(problem) passes through them".to_owned();
            return Err(invalid(py, "waypoints", message));
        }
        let code = self.inner.update(&problem.input, &mut self.output);
        let n = self.inner.dofs();
        self.last_code = code as i32;
        if code == ResultCode::InvalidInput {
            if problem.input.dofs != n {
                let message = format!("problem has {} DoFs, the generator {n}", problem.input.dofs);
                return Err(invalid_input(py, message, Some("dofs"), None, Some(problem.input.dofs as f64)));
            }
            problem.check(py)?;
            return Err(invalid(py, "problem", "invalid input".to_owned()));
        }
        let o = &*self.output;
        // A crossing that cannot be avoided still commands the braking trajectory.
        let state = if (code as i32) >= 0 || code == ResultCode::PositionLimitUnavoidable {
            [o.new_position, o.new_velocity, o.new_acceleration, o.new_jerk]
        } else {
            [[Real::NAN; MAX_DOFS]; 4]
        };
        Ok(PyUpdateResult {
            code: code as i32,
            time_s: o.time_s,
            new_calculation: o.new_calculation,
            dofs: n,
            state,
        })
    }

    /// Copy the last update's new state into `problem`'s current state.
    fn pass_to_input(&self, py: Python<'_>, mut problem: PyRefMut<'_, PyProblem>) -> PyResult<()> {
        check_pass(py, self.last_code, self.inner.dofs(), &problem.input)?;
        self.output.pass_to_input(&mut problem.input);
        Ok(())
    }

    fn __repr__(&self) -> String {
        format!("Generator(dofs={}, cycle_s={})", self.inner.dofs(), self.inner.cycle_s())
    }
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyProblem>()?;
    m.add_class::<PyTrajectory>()?;
    m.add_class::<PyGenerator>()?;
    m.add_class::<PyUpdateResult>()?;
    m.add_function(wrap_pyfunction!(py_plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan_batch, m)?)?;
    m.add("MAX_DOFS", MAX_DOFS)?;
    let codes = PyDict::new(py);
    for (name, code) in [
        ("WORKING", ResultCode::Working),
        ("FINISHED", ResultCode::Finished),
        ("INVALID_INPUT", ResultCode::InvalidInput),
        ("DURATION", ResultCode::Duration),
        ("ZERO_LIMITS", ResultCode::ZeroLimits),
        ("EXTREMAL_PROFILE", ResultCode::ExtremalProfile),
        ("SYNCHRONIZATION", ResultCode::Synchronization),
        ("POSITION_LIMIT_UNAVOIDABLE", ResultCode::PositionLimitUnavoidable),
        ("POSITION_LIMITS", ResultCode::PositionLimits),
    ] {
        codes.set_item(name, code as i32)?;
    }
    m.add("RESULT_CODES", codes)?;
    Ok(())
}
