//! Kalman filters for an object's position and orientation from noisy, irregularly timed,
//! late measurements, such as 20 Hz stereo vision with latency and dropouts.
//!
//! * [`PositionTracker`]: constant-velocity or constant-acceleration model, exact
//!   discretization for any time step ([`MotionModel`]), or an interacting multiple model
//!   bank of them ([`MotionModel::Imm`], [`ImmConfig`]) for targets that alternate between
//!   resting, gliding, swaying and stopping; [`ImmConfig::hand_held_swaying`] adds a harmonic
//!   oscillator mode that learns the sway's frequency ([`crate::oscillator`]).
//! * [`PoseTracker`]: the position filter plus an error-state filter on SO(3) with constant
//!   angular velocity; [`PoseEstimate::frame_motion`] feeds the moving-frame composition of
//!   `lissom-frames` (control mode 2).
//!
//! Every measurement carries its capture time. A measurement older than the newest one is
//! applied at its own time and the later ones are re-applied (up to [`HISTORY_LEN`] kept);
//! one older than everything kept is reported as [`UpdateOutcome::TooOld`]. A Mahalanobis
//! chi-square gate rejects outliers ([`UpdateOutcome::Outlier`]). With no accepted
//! measurement for `lost_after_s` the track is [`TrackStatus::Lost`] and the next
//! measurement restarts it. NaN, infinite, negative or non-definite inputs are
//! [`TrackingError`]s naming the argument and value.
//!
//! Nothing allocates: trackers are fixed-size values. Nothing panics. Time is an argument
//! (`t_s`); no clock is read.

#![forbid(unsafe_code)]

mod error;
pub mod gate;
pub mod imm;
mod orientation;
pub mod oscillator;
mod position;
mod timeline;
mod tracker;

pub use error::TrackingError;
pub use imm::{ImmConfig, ImmMode, IMM_MAX_MODES};
pub use lissom_math::Real;
pub use orientation::OrientationMeasurement;
/// Covariance of the 9-state position filter `[p; v; a]`.
pub use position::Cov9;
pub use position::PositionMeasurement;
pub use timeline::HISTORY_LEN;
pub use tracker::{
    rotation_deviation, rotation_from_matrix, Cov6, MotionModel, PoseEstimate, PoseTracker,
    PoseTrackerConfig, PositionEstimate, PositionTracker, PositionTrackerConfig, TrackStatus, UpdateCounts,
    UpdateOutcome,
};
