//! The planning problem as plain data.

use lissom_math::Real;

/// Largest number of degrees of freedom one problem can have. Buffers are fixed-size so that
/// planning and the online update never allocate.
pub const MAX_DOFS: usize = 16;

/// What the target prescribes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlInterface {
    /// Target position, velocity and acceleration.
    Position,
    /// Target velocity and acceleration only; the position is free.
    Velocity,
}

/// How the DoFs' end times relate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Synchronization {
    /// All DoFs end together, at the earliest time every DoF can make.
    Time,
    /// Like `Time`, but DoFs whose target is at rest (v = a = 0) may finish earlier.
    TimeIfNecessary,
    /// Like `Time`, and when the motion is collinear in joint space all DoFs share the
    /// limiting DoF's profile shape, so the path is a straight line. Falls back to `Time`.
    Phase,
    /// Every DoF moves on its own time-optimal profile.
    None,
}

/// Whether the duration may be any real number or must be a whole number of cycles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DurationDiscretization {
    /// Any duration.
    Continuous,
    /// A whole multiple of [`Input::cycle_s`].
    Discrete,
}

/// One planning problem. Arrays hold `dofs` meaningful entries; the rest are ignored.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Input {
    /// Number of degrees of freedom, 1 ..= [`MAX_DOFS`].
    pub dofs: usize,
    /// Current position per DoF.
    pub current_position: [Real; MAX_DOFS],
    /// Current velocity per DoF.
    pub current_velocity: [Real; MAX_DOFS],
    /// Current acceleration per DoF.
    pub current_acceleration: [Real; MAX_DOFS],
    /// Target position per DoF (ignored by the velocity interface).
    pub target_position: [Real; MAX_DOFS],
    /// Target velocity per DoF.
    pub target_velocity: [Real; MAX_DOFS],
    /// Target acceleration per DoF.
    pub target_acceleration: [Real; MAX_DOFS],
    /// Upper velocity limit per DoF (> 0 for a DoF that must move).
    pub max_velocity: [Real; MAX_DOFS],
    /// Upper acceleration limit per DoF (> 0).
    pub max_acceleration: [Real; MAX_DOFS],
    /// Jerk limit per DoF (> 0), symmetric.
    pub max_jerk: [Real; MAX_DOFS],
    /// Lower velocity limit per DoF (<= 0); `None` means `-max_velocity`.
    pub min_velocity: Option<[Real; MAX_DOFS]>,
    /// Lower acceleration limit per DoF (< 0); `None` means `-max_acceleration`.
    pub min_acceleration: Option<[Real; MAX_DOFS]>,
    /// Lower position limit per DoF; `None`: no lower limit. The trajectory stays above it
    /// at all times (see `position_limits.rs`; position interface only).
    pub min_position: Option<[Real; MAX_DOFS]>,
    /// Upper position limit per DoF; `None`: no upper limit.
    pub max_position: Option<[Real; MAX_DOFS]>,
    /// A disabled DoF keeps its current acceleration and is not synchronized.
    pub enabled: [bool; MAX_DOFS],
    /// Position or velocity targets.
    pub control_interface: ControlInterface,
    /// How end times are synchronized.
    pub synchronization: Synchronization,
    /// Continuous or whole-cycle durations.
    pub duration_discretization: DurationDiscretization,
    /// Control cycle [s]; used by `Discrete` durations and by the [`crate::Generator`].
    pub cycle_s: Real,
    /// Lower bound on the duration [s].
    pub minimum_duration_s: Option<Real>,
}

impl Input {
    /// A problem of `dofs` DoFs at rest at zero with unit limits, to be filled in.
    pub fn new(dofs: usize) -> Self {
        Self {
            dofs,
            current_position: [0.0; MAX_DOFS],
            current_velocity: [0.0; MAX_DOFS],
            current_acceleration: [0.0; MAX_DOFS],
            target_position: [0.0; MAX_DOFS],
            target_velocity: [0.0; MAX_DOFS],
            target_acceleration: [0.0; MAX_DOFS],
            max_velocity: [1.0; MAX_DOFS],
            max_acceleration: [1.0; MAX_DOFS],
            max_jerk: [1.0; MAX_DOFS],
            min_velocity: None,
            min_acceleration: None,
            min_position: None,
            max_position: None,
            enabled: [true; MAX_DOFS],
            control_interface: ControlInterface::Position,
            synchronization: Synchronization::Time,
            duration_discretization: DurationDiscretization::Continuous,
            cycle_s: 0.001,
            minimum_duration_s: None,
        }
    }

    /// Lower velocity limit of DoF `i`.
    #[inline]
    pub fn vmin(&self, i: usize) -> Real {
        match &self.min_velocity {
            Some(v) => v[i],
            None => -self.max_velocity[i],
        }
    }

    /// Position limits `(min, max)` of DoF `i`, infinite where none is given.
    #[inline]
    pub fn position_limits(&self, i: usize) -> (Real, Real) {
        (
            self.min_position.as_ref().map_or(Real::NEG_INFINITY, |p| p[i]),
            self.max_position.as_ref().map_or(Real::INFINITY, |p| p[i]),
        )
    }

    /// Whether any position limit is given.
    #[inline]
    pub fn has_position_limits(&self) -> bool {
        self.min_position.is_some() || self.max_position.is_some()
    }

    /// Lower acceleration limit of DoF `i`.
    #[inline]
    pub fn amin(&self, i: usize) -> Real {
        match &self.min_acceleration {
            Some(a) => a[i],
            None => -self.max_acceleration[i],
        }
    }
}
