//! The `lissom._native` extension module: the only crate that knows Python exists.
//!
//! Each submodule file registers its own classes and functions; `errors.rs` maps every Rust
//! error to a named Python exception (all subclass `ValueError` where the input is at fault).
// Bindings return tuples of numpy arrays; spelling them as aliases would only hide the shapes.
#![allow(clippy::type_complexity)]
use pyo3::prelude::*;

mod cartesian;
mod collision;
mod controller;
mod errors;
mod frames;
mod otg;
mod otg_waypoints;
mod planner;
mod robot;
mod tracking;

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    frames::register(m)?;
    otg::register(m)?;
    cartesian::register(m)?;
    robot::register(m)?;
    tracking::register(m)?;
    collision::register(m)?;
    planner::register(m)?;
    controller::register(m)?;
    Ok(())
}
