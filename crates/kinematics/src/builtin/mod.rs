//! Built-in robot models: the KUKA LWR-IV (the paper's arm) and the KUKA LBR iiwa 7 R800.
mod iiwa7;
mod kuka_chain;
mod lwr4;

pub use iiwa7::iiwa7;
pub use kuka_chain::{derived_limits, TIME_TO_ACCELERATION_MAX_S, TIME_TO_VELOCITY_MAX_S};
pub use lwr4::lwr4;
