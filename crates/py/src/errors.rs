//! Python exception types, and the mapping of every Rust error to one of them.
//!
//! * `LissomError` is the base of every lissom error.
//! * `InvalidInputError` subclasses both `LissomError` and `ValueError`: the caller passed
//!   something that cannot be used as given. Its message names the field, index and value,
//!   and the instance carries them as the attributes `field`, `dof` and `value` (`None` where
//!   they do not apply).
//! * `PlanningError` subclasses `LissomError`: a valid problem for which no trajectory was
//!   found. Its `code` attribute is the `ResultCode` integer.
use lissom_otg::{InputError, PlanError, ResultCode};
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(lissom._native, LissomError, PyException, "Base of every lissom error.");
pyo3::create_exception!(
    lissom._native,
    PlanningError,
    LissomError,
    "A valid problem for which no trajectory was found; `code` is the ResultCode integer."
);

/// `InvalidInputError(LissomError, ValueError)`. Python's exception machinery needs two bases,
/// which `create_exception!` cannot express, so the type is built once with `type(...)`.
pub struct InvalidInputError;

static INVALID_INPUT_TYPE: PyOnceLock<Py<PyType>> = PyOnceLock::new();

impl InvalidInputError {
    /// The Python type object.
    pub fn type_object(py: Python<'_>) -> PyResult<Bound<'_, PyType>> {
        let ty = INVALID_INPUT_TYPE.get_or_try_init(py, || -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(py, [py.get_type::<LissomError>(), py.get_type::<PyValueError>()])?;
            let namespace = PyDict::new(py);
            namespace.set_item("__module__", "lissom._native")?;
            namespace.set_item(
                "__doc__",
                "Input that cannot be used as given; the message names the field, index and value.\n\n\
                 Attributes `field`, `dof` and `value` hold them (None where they do not apply).",
            )?;
            let made = py.get_type::<PyType>().call1(("InvalidInputError", bases, namespace))?;
            Ok(made.cast_into::<PyType>()?.unbind())
        })?;
        Ok(ty.bind(py).clone())
    }

    /// An `InvalidInputError` with `message`, like `create_exception!`'s `new_err`.
    pub fn new_err(message: impl Into<String>) -> PyErr {
        let message = message.into();
        Python::attach(|py| match Self::type_object(py) {
            Ok(ty) => PyErr::from_type(ty, message),
            Err(e) => e,
        })
    }
}

/// An `InvalidInputError` with `message` and the attributes `field`, `dof` and `value`.
pub fn invalid_input(
    py: Python<'_>,
    message: String,
    field: Option<&str>,
    dof: Option<usize>,
    value: Option<f64>,
) -> PyErr {
    let err = InvalidInputError::new_err(message);
    let instance = err.value(py);
    // Setting attributes on a fresh exception instance cannot fail short of memory exhaustion;
    // if it does, the message alone still describes the problem.
    let _ = instance.setattr("field", field);
    let _ = instance.setattr("dof", dof);
    let _ = instance.setattr("value", value);
    err
}

/// Map a validation error to `InvalidInputError`, keeping field, DoF and value.
pub fn input_error(py: Python<'_>, e: &InputError) -> PyErr {
    let (field, dof, value): (Option<&str>, Option<usize>, Option<f64>) = match *e {
        InputError::DofCount { dofs } => (Some("dofs"), None, Some(dofs as f64)),
        InputError::NotFinite { field, dof, value } => (Some(field), Some(dof), Some(value)),
        InputError::LimitSign { field, dof, value, .. } => (Some(field), Some(dof), Some(value)),
        InputError::TargetOutsideLimits { field, dof, value, .. } => (Some(field), Some(dof), Some(value)),
        InputError::TargetAccelerationUnreachable { dof, value, .. } => {
            (Some("target_acceleration"), Some(dof), Some(value))
        }
        InputError::CycleTime { value } => (Some("cycle_s"), None, Some(value)),
        InputError::MinimumDuration { value } => (Some("minimum_duration_s"), None, Some(value)),
        InputError::PositionLimitOrder { dof, min, .. } => (Some("min_position"), Some(dof), Some(min)),
        InputError::PositionLimitsNeedPositionInterface { field } => (Some(field), None, None),
        InputError::TargetPositionLimitUnreachable { dof, position, .. } => {
            (Some("target_position"), Some(dof), Some(position))
        }
        _ => (None, None, None),
    };
    invalid_input(py, e.to_string(), field, dof, value)
}

/// Map a planning error: invalid input to `InvalidInputError`, the rest to `PlanningError`.
pub fn plan_error(py: Python<'_>, e: &PlanError) -> PyErr {
    if let PlanError::InvalidInput(inner) = e {
        return input_error(py, inner);
    }
    let err = PlanningError::new_err(e.to_string());
    let value = err.value(py);
    let _ = value.setattr("code", ResultCode::from(*e) as i32);
    if let PlanError::PositionLimitUnavoidable { dof, limit, reach, two_sided } = *e {
        let _ = value.setattr("dof", dof);
        let _ = value.setattr("limit", limit);
        let _ = value.setattr("reach", reach);
        let _ = value.setattr("two_sided", two_sided);
    }
    err
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("LissomError", py.get_type::<LissomError>())?;
    m.add("InvalidInputError", InvalidInputError::type_object(py)?)?;
    m.add("PlanningError", py.get_type::<PlanningError>())?;
    Ok(())
}
