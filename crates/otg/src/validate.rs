//! Input validation and the error and result types.
//!
//! Validation is a separate public call so that the online loop can check a problem once and
//! then update without re-checking; [`crate::plan`] validates too, and never panics.

use crate::input::{ControlInterface, DurationDiscretization, Input, MAX_DOFS};
use lissom_math::Real;

/// A problem that cannot be planned as given, naming the field, the DoF and the value.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InputError {
    /// `dofs` is 0 or larger than [`MAX_DOFS`].
    #[error("dofs = {dofs} is out of range 1..={max}", max = MAX_DOFS)]
    DofCount {
        /// The requested count.
        dofs: usize,
    },
    /// A value is NaN or infinite.
    #[error("{field}[{dof}] = {value} is not finite")]
    NotFinite {
        /// Field name as in [`Input`].
        field: &'static str,
        /// DoF index.
        dof: usize,
        /// The value.
        value: Real,
    },
    /// A limit has the wrong sign (max limits must be > 0 and min limits < 0; velocity
    /// limits may be 0 on one side).
    #[error("{field}[{dof}] = {value} has the wrong sign ({rule})")]
    LimitSign {
        /// Field name.
        field: &'static str,
        /// DoF index.
        dof: usize,
        /// The value.
        value: Real,
        /// What the value must satisfy.
        rule: &'static str,
    },
    /// The target velocity or acceleration lies outside its limits.
    #[error("{field}[{dof}] = {value} is outside [{min}, {max}]")]
    TargetOutsideLimits {
        /// Field name.
        field: &'static str,
        /// DoF index.
        dof: usize,
        /// The value.
        value: Real,
        /// Lower limit.
        min: Real,
        /// Upper limit.
        max: Real,
    },
    /// The target acceleration drives the velocity past its limit before the jerk can
    /// bring it to zero: no trajectory can arrive in that state and stay inside the limits.
    #[error(
        "target_acceleration[{dof}] = {value} cannot be reached at target_velocity[{dof}] = \
         {velocity} without crossing the velocity limit (|a| must be <= sqrt(2 jerk (vlim - v)))"
    )]
    TargetAccelerationUnreachable {
        /// DoF index.
        dof: usize,
        /// Target acceleration.
        value: Real,
        /// Target velocity.
        velocity: Real,
    },
    /// `cycle_s` must be finite and > 0.
    #[error("cycle_s = {value} must be finite and > 0")]
    CycleTime {
        /// The value.
        value: Real,
    },
    /// `minimum_duration_s` must be finite and >= 0.
    #[error("minimum_duration_s = {value} must be finite and >= 0")]
    MinimumDuration {
        /// The value.
        value: Real,
    },
    /// `min_position[dof]` is above `max_position[dof]`.
    #[error("min_position[{dof}] = {min} is above max_position[{dof}] = {max}")]
    PositionLimitOrder {
        /// DoF index.
        dof: usize,
        /// Lower limit.
        min: Real,
        /// Upper limit.
        max: Real,
    },
    /// Position limits were given with the velocity interface, which leaves the position free.
    #[error("{field} needs control_interface = Position (the velocity interface leaves the position free)")]
    PositionLimitsNeedPositionInterface {
        /// `min_position` or `max_position`.
        field: &'static str,
    },
    /// The target state lies inside the position limits but moves so fast towards one that
    /// no trajectory can arrive in it, or leave it, without crossing that limit (braking as
    /// hard as the jerk, acceleration and velocity limits allow, before or after, goes past
    /// `limit`).
    #[error(
        "target state of DoF {dof} (position {position}, velocity {velocity}, acceleration \
         {acceleration}) cannot be reached or left without crossing the position limit {limit}"
    )]
    TargetPositionLimitUnreachable {
        /// DoF index.
        dof: usize,
        /// Target position.
        position: Real,
        /// Target velocity.
        velocity: Real,
        /// Target acceleration.
        acceleration: Real,
        /// The limit that would be crossed.
        limit: Real,
    },
}

/// Why [`crate::plan`] did not produce a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlanError {
    /// The input is invalid.
    #[error("invalid input: {0}")]
    InvalidInput(InputError),
    /// The synchronized duration would exceed the supported maximum.
    #[error("trajectory duration {duration_s} s exceeds the maximum {max_s} s")]
    Duration {
        /// The duration needed.
        duration_s: Real,
        /// The supported maximum.
        max_s: Real,
    },
    /// A DoF has no valid time-optimal profile (a solver bug: please report the input).
    #[error("no time-optimal profile found for DoF {dof}")]
    ExtremalProfile {
        /// DoF index.
        dof: usize,
    },
    /// No common duration could be found, or a DoF has no profile of that duration.
    #[error("synchronization failed at {duration_s} s for DoF {dof}")]
    Synchronization {
        /// DoF index.
        dof: usize,
        /// Duration tried.
        duration_s: Real,
    },
    /// Zero limits leave a DoF with only one feasible duration that others cannot match.
    #[error("zero limits on DoF {dof} conflict with the synchronized duration")]
    ZeroLimits {
        /// DoF index.
        dof: usize,
    },
    /// DoF `dof` is outside its position limit, or moves towards it too fast to stop inside.
    /// **The trajectory is still filled and usable** ([`PlanError::trajectory_usable`]): it
    /// brakes as hard as the jerk, acceleration and velocity limits allow (less hard only
    /// where that is needed to keep the other position limit), comes back inside and goes to
    /// the target; [`crate::Trajectory::position_limit_recovery_s`] says when it is back
    /// inside for good.
    ///
    /// With `two_sided`, the hardest brake alone stops short of both limits, but it turns
    /// with a deceleration that swings the DoF past the other limit, and no way to rest
    /// inside was found (a linear program over the jerk confirms there is none for every such
    /// case the tests measured; the closed form only proves the one-sided crossing). The
    /// trajectory then crosses the limit on the side that gives the least excursion.
    #[error(
        "DoF {dof} cannot avoid crossing its position limit {limit}: {}{reach}; the trajectory brakes, \
         returns inside and goes to the target",
        crossing_cause(*.two_sided)
    )]
    PositionLimitUnavoidable {
        /// DoF index.
        dof: usize,
        /// The limit crossed.
        limit: Real,
        /// One-sided: the farthest position the hardest brake reaches (or the current
        /// position, if already outside); the trajectory goes farther only where the other
        /// limit forces it. Two-sided: the farthest position the trajectory reaches.
        reach: Real,
        /// Whether braking short of one limit carries the DoF past the other (see above).
        two_sided: bool,
    },
    /// No trajectory was found for DoF `dof` under its position limits, not even one that
    /// leaves them as little as possible (the synchronization search gave up, or the
    /// constructions of `position_limits.rs` all failed; no random problem of the tests ends
    /// here).
    #[error("no trajectory within the position limits found for DoF {dof}")]
    PositionLimits {
        /// DoF index.
        dof: usize,
    },
}

/// Why a limit is crossed, for [`PlanError::PositionLimitUnavoidable`]'s message.
fn crossing_cause(two_sided: bool) -> &'static str {
    if two_sided {
        "braking short of one limit swings it past the other; the trajectory reaches "
    } else {
        "the hardest brake reaches "
    }
}

impl PlanError {
    /// Whether the trajectory passed to [`crate::plan`] holds a usable result despite the
    /// error (only [`PlanError::PositionLimitUnavoidable`]).
    pub fn trajectory_usable(&self) -> bool {
        matches!(self, PlanError::PositionLimitUnavoidable { .. })
    }
}

impl From<InputError> for PlanError {
    fn from(e: InputError) -> Self {
        PlanError::InvalidInput(e)
    }
}

/// Result code of one [`crate::Generator::update`], in Ruckig's numbering where they agree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(i32)]
pub enum ResultCode {
    /// The trajectory is being followed.
    Working = 0,
    /// The target state has been reached.
    Finished = 1,
    /// Invalid input (see [`validate`]).
    InvalidInput = -100,
    /// Duration over the supported maximum.
    Duration = -101,
    /// A position limit cannot be avoided (moving too fast towards it, or already outside):
    /// the output still follows a trajectory that brakes as hard as possible, returns inside
    /// and goes to the target; the code is reported until it is back inside for good.
    PositionLimitUnavoidable = -102,
    /// Zero limits conflict.
    ZeroLimits = -104,
    /// No time-optimal profile for some DoF.
    ExtremalProfile = -110,
    /// Synchronization failed.
    Synchronization = -111,
    /// No trajectory within the position limits was found.
    PositionLimits = -112,
}

impl From<PlanError> for ResultCode {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::InvalidInput(_) => ResultCode::InvalidInput,
            PlanError::Duration { .. } => ResultCode::Duration,
            PlanError::ExtremalProfile { .. } => ResultCode::ExtremalProfile,
            PlanError::Synchronization { .. } => ResultCode::Synchronization,
            PlanError::ZeroLimits { .. } => ResultCode::ZeroLimits,
            PlanError::PositionLimitUnavoidable { .. } => ResultCode::PositionLimitUnavoidable,
            PlanError::PositionLimits { .. } => ResultCode::PositionLimits,
        }
    }
}

fn finite(field: &'static str, values: &[Real]) -> Result<(), InputError> {
    for (dof, &value) in values.iter().enumerate() {
        if !value.is_finite() {
            return Err(InputError::NotFinite { field, dof, value });
        }
    }
    Ok(())
}

/// Check a problem. Current states outside the limits are allowed (the planner brakes first);
/// targets must be inside them. A current position outside the position limits is allowed
/// too (the plan then reports [`PlanError::PositionLimitUnavoidable`] and comes back inside):
/// the online loop must be able to replan after an unavoidable crossing.
pub fn validate(input: &Input) -> Result<(), InputError> {
    let n = input.dofs;
    if n == 0 || n > MAX_DOFS {
        return Err(InputError::DofCount { dofs: n });
    }
    let position = input.control_interface == ControlInterface::Position;
    finite("current_position", &input.current_position[..n])?;
    finite("current_velocity", &input.current_velocity[..n])?;
    finite("current_acceleration", &input.current_acceleration[..n])?;
    if position {
        finite("target_position", &input.target_position[..n])?;
    }
    finite("target_velocity", &input.target_velocity[..n])?;
    finite("target_acceleration", &input.target_acceleration[..n])?;
    finite("max_velocity", &input.max_velocity[..n])?;
    finite("max_acceleration", &input.max_acceleration[..n])?;
    finite("max_jerk", &input.max_jerk[..n])?;
    if let Some(v) = &input.min_velocity {
        finite("min_velocity", &v[..n])?;
    }
    if let Some(a) = &input.min_acceleration {
        finite("min_acceleration", &a[..n])?;
    }
    for (field, limits) in [("min_position", &input.min_position), ("max_position", &input.max_position)] {
        if let Some(p) = limits {
            if !position {
                return Err(InputError::PositionLimitsNeedPositionInterface { field });
            }
            finite(field, &p[..n])?;
        }
    }
    for dof in 0..n {
        if !input.enabled[dof] {
            continue;
        }
        let sign = |field, value: Real, ok: bool, rule| {
            if ok {
                Ok(())
            } else {
                Err(InputError::LimitSign { field, dof, value, rule })
            }
        };
        let (vmax, vmin) = (input.max_velocity[dof], input.vmin(dof));
        let (amax, amin) = (input.max_acceleration[dof], input.amin(dof));
        let jmax = input.max_jerk[dof];
        sign("max_jerk", jmax, jmax > 0.0, "must be > 0")?;
        sign("max_acceleration", amax, amax > 0.0, "must be > 0")?;
        sign("min_acceleration", amin, amin < 0.0, "must be < 0")?;
        if position {
            sign("max_velocity", vmax, vmax >= 0.0, "must be >= 0")?;
            sign("min_velocity", vmin, vmin <= 0.0, "must be <= 0")?;
            sign("max_velocity", vmax, vmax > vmin, "must be > min_velocity")?;
        }
        let vf = input.target_velocity[dof];
        let af = input.target_acceleration[dof];
        if position && !(vmin..=vmax).contains(&vf) {
            let (field, value, min, max) = ("target_velocity", vf, vmin, vmax);
            return Err(InputError::TargetOutsideLimits { field, dof, value, min, max });
        }
        if !(amin..=amax).contains(&af) {
            let (field, value, min, max) = ("target_acceleration", af, amin, amax);
            return Err(InputError::TargetOutsideLimits { field, dof, value, min, max });
        }
        if position {
            // Arriving with af > 0 means the velocity rose to vf with a still positive; coming
            // from below it must not have crossed vmax: vf + af^2/(2j) <= vmax is not needed
            // (the motion continues past the end), but vf - af^2/(2j) >= vmin is, for the
            // approach. Ruckig's rule is the forward one; we use the same so that both
            // libraries accept the same targets.
            let slack = 1e-12 * (1.0 + vmax.abs().max(vmin.abs()));
            let over_up = af < 0.0 && vf + af * af / (2.0 * jmax) > vmax + slack;
            let over_down = af > 0.0 && vf - af * af / (2.0 * jmax) < vmin - slack;
            if over_up || over_down {
                return Err(InputError::TargetAccelerationUnreachable { dof, value: af, velocity: vf });
            }
            if input.has_position_limits() {
                crate::position_limits::validate_dof(input, dof)?;
            }
        }
    }
    if !(input.cycle_s.is_finite() && input.cycle_s > 0.0) {
        if input.duration_discretization == DurationDiscretization::Discrete || input.cycle_s.is_nan() {
            return Err(InputError::CycleTime { value: input.cycle_s });
        }
        if !(input.cycle_s > 0.0) {
            return Err(InputError::CycleTime { value: input.cycle_s });
        }
    }
    if let Some(d) = input.minimum_duration_s {
        if !(d.is_finite() && d >= 0.0) {
            return Err(InputError::MinimumDuration { value: d });
        }
    }
    Ok(())
}
