//! Jerk-limited online trajectories on a full pose (position and orientation) toward a moving
//! target pose, with separate translational and rotational limits, built on `lissom-otg`.
//!
//! The six coordinates the OTG plans are the tool position (3, metres, base frame) and a
//! rotation vector `phi` (3, radians, base-frame axes) with `R = exp(phi) * R_ref`, where the
//! reference orientation `R_ref` is the current orientation at every (re)plan. Re-anchoring
//! keeps `phi` small where the motion is executed, so the chart is well-conditioned and the map
//! from rotation-vector rates to angular velocity is nearly the identity there (it is exact
//! everywhere: `rotation_rates.rs`). All six DoFs are time-synchronized: they arrive together.
//!
//! A moving target is handled exactly, not by stop-and-go: each coordinate is planned
//! *relative to the target's predicted motion* (constant acceleration from its current pose,
//! twist and acceleration), from the current relative state to relative rest. The absolute
//! motion is the target's prediction plus that relative motion, so when the relative plan ends
//! the tool moves with the target (zero lag), and the limits, shifted by the target's velocity
//! and acceleration, stay limits on the absolute motion (`plan.rs`).
//!
//! * [`CartesianGenerator::update`]: one control cycle, no allocation, no panic.
//! * [`plan`]: an offline [`CartesianTrajectory`] with [`CartesianTrajectory::at`] and a duration.
//! * [`CartesianLimits`]: Euclidean-norm limits on linear velocity, acceleration and jerk and on
//!   angular velocity, acceleration and jerk (what they guarantee: `allocation.rs`,
//!   `rotation_rates.rs`).
//!
//! Twists and accelerations are `[linear; angular]` of the tool origin in the base frame:
//! `twist_in_base = [v (m/s); w (rad/s)]`, `acceleration_in_base = [dv/dt (m/s^2); dw/dt
//! (rad/s^2)]`, the same convention as the geometric Jacobian of `lissom-kinematics`.

#![forbid(unsafe_code)]

pub mod allocation;
pub mod anchor;
pub mod chart;
mod error;
mod generator;
mod plan;
pub mod rotation_rates;

pub use error::CartesianError;
pub use generator::{CartesianGenerator, CartesianUpdate};
pub use lissom_frames::{Pose, Real, Rotation, Vec3, Vec6};
pub use plan::{plan, CartesianTrajectory};

/// Kinematic limits of the tool, as Euclidean norms (all finite and > 0).
///
/// Offline plans use per-axis boxes shaped by the motion (`allocation.rs`) with `sum l_i^2 =
/// limit^2`, so the linear limits and `|w|` hold exactly and straight-line moves run at the full
/// norm limit. The online generator uses the cube `limit / sqrt(3)` per axis every cycle (a box
/// reshaped each cycle could leave the current state outside it), the angular one drawn in axes
/// carried along with the re-anchoring and shrunk by a small margin (`chart.rs`, about 0.2 % at
/// a 10 ms cycle), and it narrows the velocity box for a target's acceleration so that the state
/// it leaves is inside the next cycle's box whatever target that cycle brings (`plan.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianLimits {
    /// Largest linear speed [m/s].
    pub max_linear_velocity_m_s: Real,
    /// Largest linear acceleration [m/s^2].
    pub max_linear_acceleration_m_s2: Real,
    /// Largest linear jerk [m/s^3].
    pub max_linear_jerk_m_s3: Real,
    /// Largest angular speed [rad/s].
    pub max_angular_velocity_rad_s: Real,
    /// Largest angular acceleration [rad/s^2].
    pub max_angular_acceleration_rad_s2: Real,
    /// Largest angular jerk [rad/s^3].
    pub max_angular_jerk_rad_s3: Real,
}

/// The state of the tool (or of the target): pose, twist and acceleration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CartesianState {
    /// The tool pose in the base frame.
    pub base_from_tool: Pose,
    /// `[v (m/s); w (rad/s)]`: velocity of the tool origin and angular velocity, base frame.
    pub twist_in_base: Vec6,
    /// `[dv/dt (m/s^2); dw/dt (rad/s^2)]`, base frame.
    pub acceleration_in_base: Vec6,
}

impl CartesianState {
    /// A state at rest at `base_from_tool`.
    pub fn at_rest(base_from_tool: Pose) -> Self {
        Self { base_from_tool, twist_in_base: Vec6::zeros(), acceleration_in_base: Vec6::zeros() }
    }
}
