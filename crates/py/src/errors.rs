//! Python exception types.
use pyo3::prelude::*;

pyo3::create_exception!(_native, LissomError, pyo3::exceptions::PyException, "Base of every lissom error.");
pyo3::create_exception!(_native, InvalidInputError, pyo3::exceptions::PyValueError, "Input that cannot be used as given; the message names the field, index and value.");

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("LissomError", m.py().get_type::<LissomError>())?;
    m.add("InvalidInputError", m.py().get_type::<InvalidInputError>())?;
    Ok(())
}
