//! The KUKA LBR iiwa 7 R800, the LWR-IV's successor with the same joint layout.
//!
//! Sources: KUKA LBR iiwa 7 R800 specification: base to A2 0.34 m, A2 to A4 0.40 m, A4 to A6
//! 0.40 m, A6 to flange 0.126 m; position limits +-170, +-120, +-170, +-120, +-170, +-120,
//! +-175 deg; speed 98, 98, 100, 130, 140, 180, 180 deg/s; torque 176, 176, 110, 110, 110, 40,
//! 40 N m; mass about 23.9 kg. Acceleration, jerk and inertias as for the LWR-IV (see
//! `lwr4.rs`).

use super::kuka_chain::{build, KukaArmData};
use crate::error::ModelError;
use crate::model::RobotModel;

/// The numbers of the iiwa 7 R800, in one place.
pub const IIWA7_DATA: KukaArmData = KukaArmData {
    name: "iiwa7",
    d1_m: 0.34,
    d3_m: 0.40,
    d5_m: 0.40,
    d7_m: 0.126,
    base_height_m: 0.15,
    position_limit_deg: [170.0, 120.0, 170.0, 120.0, 170.0, 120.0, 175.0],
    velocity_max_deg_s: [98.0, 98.0, 100.0, 130.0, 140.0, 180.0, 180.0],
    effort_max_n_m: [176.0, 176.0, 110.0, 110.0, 110.0, 40.0, 40.0],
    damping_n_m_s_rad: [1.0, 1.0, 0.5, 0.5, 0.3, 0.1, 0.1],
    link_mass_kg: [5.0, 3.4, 3.4, 3.0, 2.7, 1.7, 1.8, 0.3],
    link_radius_m: [0.08, 0.075, 0.075, 0.07, 0.07, 0.065, 0.06, 0.045],
};

/// The KUKA LBR iiwa 7 R800 model.
///
/// # Errors
/// None in practice (the data is fixed).
pub fn iiwa7() -> Result<RobotModel, ModelError> {
    build(&IIWA7_DATA)
}
