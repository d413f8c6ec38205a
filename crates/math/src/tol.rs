//! The one place for tolerances.
//!
//! The OTG states its precision as: final position, velocity and acceleration within
//! [`FINAL_STATE`] (absolute) of the target, and velocity, acceleration and jerk limits held
//! within [`LIMIT`] at every sampling time once a DoF is inside them.

use crate::Real;

/// Final-state precision the OTG guarantees (absolute, per DoF, for p, v and a).
/// Ruckig accepts 1e-8 on position; we polish to a tighter bound.
pub const FINAL_STATE: Real = 1e-9;

/// How far a sampled velocity, acceleration or jerk may exceed its limit (round-off only).
pub const LIMIT: Real = 1e-12;

/// Relative slack used when a limit is checked on values of size `scale`.
#[inline]
pub fn limit_slack(scale: Real) -> Real {
    LIMIT * (1.0 + scale.abs())
}

/// Segment durations below this are treated as zero-length (seconds).
pub const TIME_EPS: Real = 1e-15;

/// Longest trajectory the OTG plans (seconds). Past this the 1e-9 precision cannot be
/// promised in f64 for positions of order 1e3.
pub const MAX_DURATION_S: Real = 1e5;
