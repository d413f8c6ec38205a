//! The public trackers: configuration, measurement validation, the lifecycle (first
//! measurement, tracking, lost, re-acquisition) and the estimates they return.
use crate::error::{check_finite, check_non_negative, check_positive, TrackingError};
use crate::gate::chi_square_quantile;
use crate::imm::{ImmConfig, ImmState, IMM_MAX_MODES};
use crate::orientation::{OrientationMeasurement, OrientationState};
use crate::position::{Correction, Cov9, PositionMeasurement, PositionState};
use crate::timeline::{Filter, Insertion, Timeline};
use lissom_frames::{FrameMotion, Pose, Rotation};
use lissom_math::Real;
use nalgebra::{Cholesky, Matrix3, SMatrix, Translation3, Vector3};

/// Covariance of the orientation error `[rotation vector; angular velocity]`.
pub type Cov6 = SMatrix<Real, 6, 6>;

/// The motion model of the position filter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MotionModel {
    /// Constant velocity driven by white acceleration noise (`process_noise` in m^2/s^3).
    ConstantVelocity,
    /// Constant acceleration driven by white jerk noise (`process_noise` in m^2/s^5).
    ConstantAcceleration,
    /// An interacting multiple model bank ([`ImmConfig`], `PositionTrackerConfig::imm`) of
    /// constant-velocity and constant-acceleration filters; `process_noise` is its first,
    /// quiet mode's (m^2/s^3 for the default bank's constant velocity). See [`crate::imm`].
    Imm,
    /// A harmonic oscillator about a drifting centre with its frequency estimated online, driven
    /// by white jerk noise (`process_noise` in m^2/s^5): a mode of an IMM bank
    /// ([`ImmConfig::hand_held_swaying`]), not a model of its own. See [`crate::oscillator`].
    Oscillator,
}

impl MotionModel {
    /// Number of modelled derivatives including position (2 or 3; 3 for the IMM, whose
    /// estimate has the acceleration of its constant-acceleration modes).
    pub fn order(self) -> usize {
        match self {
            Self::ConstantVelocity => 2,
            Self::ConstantAcceleration | Self::Imm | Self::Oscillator => 3,
        }
    }

    /// Number of state variables (6 or 9).
    pub fn state_dim(self) -> usize {
        3 * self.order()
    }
}

/// Whether a tracker can be trusted at a given time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackStatus {
    /// No measurement has been accepted yet.
    Uninitialized,
    /// The last accepted measurement is at most `lost_after_s` old.
    Tracking,
    /// No measurement accepted for more than `lost_after_s`; predictions are extrapolations
    /// with growing covariance, and the next measurement restarts the filter.
    Lost,
}

/// What [`PositionTracker::update`] (or the pose tracker's) did with a measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpdateOutcome {
    /// The filter (re)started from this measurement: the first one, or the first after lost.
    Initialized,
    /// Used; `mahalanobis2` is the squared Mahalanobis distance of its innovation.
    Accepted {
        /// Squared Mahalanobis distance of the innovation.
        mahalanobis2: Real,
    },
    /// Rejected by the gate as an outlier; the estimate is unchanged. (After
    /// `restart_after_outliers` in a row the filter restarts instead: [`Self::Initialized`].)
    Outlier {
        /// Squared Mahalanobis distance of the innovation (above the gate).
        mahalanobis2: Real,
    },
    /// Captured before the oldest kept state; the estimate is unchanged.
    TooOld {
        /// The oldest time the tracker keeps a state for.
        oldest_s: Real,
    },
}

impl UpdateOutcome {
    /// `true` when the measurement changed the estimate.
    pub fn accepted(&self) -> bool {
        matches!(self, Self::Initialized | Self::Accepted { .. })
    }
}

/// Configuration of a [`PositionTracker`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionTrackerConfig {
    /// The motion model.
    pub model: MotionModel,
    /// Standard deviation of the measurement noise per axis (m), used when a measurement
    /// comes without its own covariance.
    pub measurement_noise_m: Real,
    /// Spectral density of the process noise: m^2/s^3 (constant velocity) or m^2/s^5
    /// (constant acceleration).
    pub process_noise: Real,
    /// Standard deviation of the velocity at the first measurement (m/s).
    pub initial_velocity_std_m_s: Real,
    /// Standard deviation of the acceleration at the first measurement (m/s^2); unused by
    /// the constant-velocity model.
    pub initial_acceleration_std_m_s2: Real,
    /// Probability that the gate keeps a measurement that fits the model; 1 disables it.
    pub gate_probability: Real,
    /// Time without an accepted measurement after which the track is lost (s).
    pub lost_after_s: Real,
    /// After this many consecutive measurements gated out, the filter restarts from the
    /// newest one (the target moved in a way the model did not expect, such as an abrupt
    /// stop, and would otherwise be rejected until lost); 0 never restarts early.
    pub restart_after_outliers: u32,
    /// The bank of [`MotionModel::Imm`] (unused by the single models). Its first mode's
    /// process noise is replaced by `process_noise`.
    pub imm: ImmConfig,
}

impl PositionTrackerConfig {
    /// A configuration with the given model and noise levels, and: initial velocity std
    /// 1 m/s, initial acceleration std 5 m/s^2 (1 m/s^2 for the IMM), gate probability 0.9999,
    /// lost after 0.5 s, restart after 3 consecutive outliers, and the IMM bank
    /// [`ImmConfig::hand_held`].
    ///
    /// Why the IMM starts with less acceleration: its constant-acceleration mode, started
    /// loose, fits the first few noisy measurements after a dropout with a large acceleration,
    /// wins the mode probability by chance and extrapolates it (seen in the simulated hand-over
    /// as 16 cm of error at the control time); 1 m/s^2 is a brisk hand.
    pub fn new(model: MotionModel, measurement_noise_m: Real, process_noise: Real) -> Self {
        Self {
            model,
            measurement_noise_m,
            process_noise,
            initial_velocity_std_m_s: 1.0,
            initial_acceleration_std_m_s2: if model == MotionModel::Imm { 1.0 } else { 5.0 },
            gate_probability: 0.9999,
            lost_after_s: 0.5,
            restart_after_outliers: 3,
            imm: ImmConfig::hand_held(process_noise),
        }
    }

    fn validate(&self) -> Result<(), TrackingError> {
        check_positive("measurement_noise_m", self.measurement_noise_m)?;
        check_non_negative("process_noise", self.process_noise)?;
        check_non_negative("initial_velocity_std_m_s", self.initial_velocity_std_m_s)?;
        check_non_negative("initial_acceleration_std_m_s2", self.initial_acceleration_std_m_s2)?;
        check_positive("lost_after_s", self.lost_after_s)?;
        check_finite("gate_probability", &[self.gate_probability])?;
        if self.model == MotionModel::Oscillator {
            // Alone, the oscillator cannot follow a stop or a glide (it must first learn that the
            // frequency is 0); it is meant to sit beside the polynomial modes of a bank.
            return Err(TrackingError::UnsupportedModel {
                name: "model",
                expected: "the oscillator is a mode of an IMM bank (model Imm, imm), not a model of its own",
            });
        }
        if self.model == MotionModel::Imm {
            self.imm.validate()?;
        }
        Ok(())
    }

    /// The IMM bank as the tracker runs it: `imm` with `process_noise` in its first mode.
    pub fn imm_bank(&self) -> ImmConfig {
        self.imm.with_quiet_process_noise(self.process_noise)
    }
}

fn check_covariance(name: &'static str, c: &Matrix3<Real>) -> Result<(), TrackingError> {
    check_finite(name, c.as_slice())?;
    let asymmetry = (c - c.transpose()).abs().max();
    if asymmetry > 1e-9 * (1.0 + c.abs().max()) {
        return Err(TrackingError::NotPositiveDefinite { name, value: asymmetry });
    }
    match Cholesky::new(*c) {
        Some(_) => Ok(()),
        None => Err(TrackingError::NotPositiveDefinite { name, value: c.symmetric_eigenvalues().min() }),
    }
}

fn check_time(t_s: Real) -> Result<(), TrackingError> {
    check_finite("t_s", &[t_s])
}

/// Lifecycle shared by the two trackers.
#[derive(Clone, Copy)]
struct Core<F: Filter> {
    timeline: Timeline<F>,
    gate2: Real,
    lost_after_s: Real,
    restart_after_outliers: u32,
    n_consecutive_outliers: u32,
    n_accepted: u64,
    n_outliers: u64,
    n_too_old: u64,
    last_outcome: Option<UpdateOutcome>,
}

impl<F: Filter> Core<F> {
    fn new(gate2: Real, config: &PositionTrackerConfig) -> Self {
        Self {
            timeline: Timeline::new(),
            gate2,
            lost_after_s: config.lost_after_s,
            restart_after_outliers: config.restart_after_outliers,
            n_consecutive_outliers: 0,
            n_accepted: 0,
            n_outliers: 0,
            n_too_old: 0,
            last_outcome: None,
        }
    }

    fn last_accepted_s(&self) -> Option<Real> {
        self.timeline.newest().map(|s| s.time_s())
    }

    fn status(&self, t_s: Real) -> TrackStatus {
        match self.last_accepted_s() {
            None => TrackStatus::Uninitialized,
            Some(last) if t_s - last > self.lost_after_s => TrackStatus::Lost,
            Some(_) => TrackStatus::Tracking,
        }
    }

    fn update(
        &mut self,
        measurement: F::Measurement,
        initial: impl FnOnce(&F::Measurement) -> F,
    ) -> Result<UpdateOutcome, TrackingError> {
        let t_m = F::measurement_time_s(&measurement);
        let newest_s = self.last_accepted_s();
        let mut outcome = match newest_s {
            Some(last) if t_m - last <= self.lost_after_s => {
                match self.timeline.insert(measurement, self.gate2)? {
                    Insertion::Accepted { mahalanobis2 } => UpdateOutcome::Accepted { mahalanobis2 },
                    Insertion::Outlier { mahalanobis2 } => UpdateOutcome::Outlier { mahalanobis2 },
                    Insertion::TooOld { oldest_s } => UpdateOutcome::TooOld { oldest_s },
                }
            }
            _ => UpdateOutcome::Initialized,
        };
        if let UpdateOutcome::Outlier { .. } = outcome {
            self.n_consecutive_outliers += 1;
            // Only an in-order measurement may restart the filter: a late one is not the
            // newest information about where the target is.
            let in_order = newest_s.is_none_or(|last| t_m >= last);
            if self.restart_after_outliers > 0
                && self.n_consecutive_outliers >= self.restart_after_outliers
                && in_order
            {
                outcome = UpdateOutcome::Initialized;
            }
        }
        if outcome == UpdateOutcome::Initialized {
            self.timeline.restart(measurement, initial(&measurement));
        }
        if outcome.accepted() {
            self.n_consecutive_outliers = 0;
        }
        match outcome {
            UpdateOutcome::Initialized | UpdateOutcome::Accepted { .. } => self.n_accepted += 1,
            UpdateOutcome::Outlier { .. } => self.n_outliers += 1,
            UpdateOutcome::TooOld { .. } => self.n_too_old += 1,
        }
        self.last_outcome = Some(outcome);
        Ok(outcome)
    }
}

/// Counts of what a tracker did with its measurements.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct UpdateCounts {
    /// Measurements used (including the ones that started the filter).
    pub n_accepted: u64,
    /// Measurements rejected by the gate.
    pub n_outliers: u64,
    /// Measurements older than anything kept.
    pub n_too_old: u64,
}

impl Filter for PositionState {
    type Measurement = PositionMeasurement;
    fn time_s(&self) -> Real {
        self.t_s
    }
    fn measurement_time_s(m: &PositionMeasurement) -> Real {
        m.t_s
    }
    fn predicted(&self, t_s: Real) -> Self {
        PositionState::predicted(self, t_s)
    }
    fn corrected(&self, m: &PositionMeasurement, gate2: Real) -> Result<Correction<Self>, TrackingError> {
        PositionState::corrected(self, m, gate2)
    }
}

impl Filter for ImmState {
    type Measurement = PositionMeasurement;
    fn time_s(&self) -> Real {
        self.t_s
    }
    fn measurement_time_s(m: &PositionMeasurement) -> Real {
        m.t_s
    }
    fn predicted(&self, t_s: Real) -> Self {
        ImmState::predicted(self, t_s)
    }
    fn corrected(&self, m: &PositionMeasurement, gate2: Real) -> Result<Correction<Self>, TrackingError> {
        ImmState::corrected(self, m, gate2)
    }
}

/// A position estimate at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionEstimate {
    /// The time of the estimate (s).
    pub t_s: Real,
    /// Position (m).
    pub position_m: Vector3<Real>,
    /// Velocity (m/s).
    pub velocity_m_s: Vector3<Real>,
    /// Acceleration (m/s^2); zero for the constant-velocity model.
    pub acceleration_m_s2: Vector3<Real>,
    /// Covariance of `[p; v; a]` (x, y, z within each); for the constant-velocity model only
    /// the top-left 6x6 block is non-zero.
    pub covariance: Cov9,
}

impl PositionEstimate {
    fn from_state(s: &PositionState) -> Self {
        Self {
            t_s: s.t_s,
            position_m: s.x.fixed_rows::<3>(0).into_owned(),
            velocity_m_s: s.x.fixed_rows::<3>(3).into_owned(),
            acceleration_m_s2: s.x.fixed_rows::<3>(6).into_owned(),
            covariance: s.p,
        }
    }

    /// Covariance of the position (m^2).
    pub fn position_covariance_m2(&self) -> Matrix3<Real> {
        self.covariance.fixed_view::<3, 3>(0, 0).into_owned()
    }
}

/// A Kalman filter on an object's position from noisy, irregular, possibly late measurements.
///
/// Measurements carry their capture time; [`PositionTracker::predict`] gives the estimate at
/// any later time (the control time), and at earlier times back to the oldest kept state.
/// With [`MotionModel::Imm`] it is a bank of filters blended by mode probability
/// ([`crate::imm`]); the estimate is the bank's combined mean and covariance.
/// Nothing allocates; the whole tracker is a fixed-size value.
#[derive(Clone, Copy)]
pub struct PositionTracker {
    config: PositionTrackerConfig,
    core: PositionCore,
}

/// The lifecycle of a single-model filter or of an IMM bank.
#[derive(Clone, Copy)]
#[allow(clippy::large_enum_variant)] // both live inside the tracker, never moved per cycle
enum PositionCore {
    Single(Core<PositionState>),
    Imm(Core<ImmState>),
}

impl PositionCore {
    fn new(gate2: Real, config: &PositionTrackerConfig) -> Self {
        match config.model {
            MotionModel::Imm => Self::Imm(Core::new(gate2, config)),
            _ => Self::Single(Core::new(gate2, config)),
        }
    }
}

/// `$body` with `$core` bound to the tracker's core, whichever filter it runs.
macro_rules! with_core {
    ($self:expr, $core:ident => $body:expr) => {
        match $self {
            PositionCore::Single($core) => $body,
            PositionCore::Imm($core) => $body,
        }
    };
}

impl std::fmt::Debug for PositionTracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PositionTracker")
            .field("config", &self.config)
            .field("last_accepted_s", &self.last_accepted_s())
            .finish()
    }
}

impl PositionTracker {
    /// A tracker with no estimate yet.
    pub fn new(config: PositionTrackerConfig) -> Result<Self, TrackingError> {
        config.validate()?;
        let gate2 = chi_square_quantile(config.gate_probability, 3)?;
        Ok(Self { config, core: PositionCore::new(gate2, &config) })
    }

    /// The configuration.
    pub fn config(&self) -> &PositionTrackerConfig {
        &self.config
    }

    /// Uses a position captured at `t_s`, with the configured isotropic noise.
    pub fn update(&mut self, t_s: Real, position_m: &Vector3<Real>) -> Result<UpdateOutcome, TrackingError> {
        let sigma = self.config.measurement_noise_m;
        self.update_with_covariance(t_s, position_m, &(Matrix3::identity() * (sigma * sigma)))
    }

    /// Uses a position captured at `t_s` with its own noise covariance (m^2), for example a
    /// stereo measurement whose depth noise dominates, rotated into the tracking frame.
    pub fn update_with_covariance(
        &mut self,
        t_s: Real,
        position_m: &Vector3<Real>,
        covariance_m2: &Matrix3<Real>,
    ) -> Result<UpdateOutcome, TrackingError> {
        check_time(t_s)?;
        check_finite("position", position_m.as_slice())?;
        check_covariance("covariance", covariance_m2)?;
        let measurement = PositionMeasurement { t_s, position_m: *position_m, covariance_m2: *covariance_m2 };
        let c = self.config;
        match &mut self.core {
            PositionCore::Single(core) => core.update(measurement, |m| {
                PositionState::initial(
                    m,
                    c.model,
                    c.process_noise,
                    c.initial_velocity_std_m_s,
                    c.initial_acceleration_std_m_s2,
                )
            }),
            PositionCore::Imm(core) => core.update(measurement, |m| {
                ImmState::initial(
                    m,
                    &c.imm_bank(),
                    c.initial_velocity_std_m_s,
                    c.initial_acceleration_std_m_s2,
                )
            }),
        }
    }

    /// The estimate at `t_s`, with covariance.
    pub fn predict(&self, t_s: Real) -> Result<PositionEstimate, TrackingError> {
        check_time(t_s)?;
        let state = match &self.core {
            PositionCore::Single(core) => core.timeline.state_at(t_s)?,
            PositionCore::Imm(core) => core.timeline.state_at(t_s)?.combined(),
        };
        Ok(PositionEstimate::from_state(&state))
    }

    /// The IMM's mode probabilities at `t_s`, in the order of its bank (unused slots 0); for a
    /// single model `[1, 0, 0]`.
    pub fn mode_probabilities(&self, t_s: Real) -> Result<[Real; IMM_MAX_MODES], TrackingError> {
        check_time(t_s)?;
        match &self.core {
            PositionCore::Single(core) => {
                core.timeline.state_at(t_s)?;
                let mut mu = [0.0; IMM_MAX_MODES];
                mu[0] = 1.0;
                Ok(mu)
            }
            PositionCore::Imm(core) => Ok(core.timeline.state_at(t_s)?.mode_probabilities()),
        }
    }

    /// The frequency (Hz) the IMM bank's oscillator mode estimates at `t_s`; `None` for a bank
    /// without one or a single model.
    pub fn oscillator_frequency_hz(&self, t_s: Real) -> Result<Option<Real>, TrackingError> {
        check_time(t_s)?;
        match &self.core {
            PositionCore::Single(core) => core.timeline.state_at(t_s).map(|_| None),
            PositionCore::Imm(core) => Ok(core.timeline.state_at(t_s)?.oscillator_frequency_hz()),
        }
    }

    /// Whether the track is usable at `t_s`.
    pub fn status(&self, t_s: Real) -> TrackStatus {
        with_core!(&self.core, core => core.status(t_s))
    }

    /// Capture time of the newest accepted measurement.
    pub fn last_accepted_s(&self) -> Option<Real> {
        with_core!(&self.core, core => core.last_accepted_s())
    }

    /// What the last update did.
    pub fn last_outcome(&self) -> Option<UpdateOutcome> {
        with_core!(&self.core, core => core.last_outcome)
    }

    /// The squared-Mahalanobis threshold of the gate (infinite when disabled).
    pub fn gate_threshold(&self) -> Real {
        with_core!(&self.core, core => core.gate2)
    }

    /// What the tracker did with its measurements so far.
    pub fn counts(&self) -> UpdateCounts {
        with_core!(&self.core, core => UpdateCounts {
            n_accepted: core.n_accepted,
            n_outliers: core.n_outliers,
            n_too_old: core.n_too_old,
        })
    }

    /// Forgets every measurement.
    pub fn reset(&mut self) {
        self.core = PositionCore::new(self.gate_threshold(), &self.config);
    }
}

/// Position and orientation filter state at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseState {
    position: PositionState,
    orientation: OrientationState,
}

/// A pose measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PoseMeasurement {
    position: PositionMeasurement,
    orientation: OrientationMeasurement,
}

impl Filter for PoseState {
    type Measurement = PoseMeasurement;
    fn time_s(&self) -> Real {
        self.position.t_s
    }
    fn measurement_time_s(m: &PoseMeasurement) -> Real {
        m.position.t_s
    }
    fn predicted(&self, t_s: Real) -> Self {
        Self { position: self.position.predicted(t_s), orientation: self.orientation.predicted(t_s) }
    }
    fn corrected(&self, m: &PoseMeasurement, gate2: Real) -> Result<Correction<Self>, TrackingError> {
        // One gate on the 6-dof distance: a pose is an outlier as a whole.
        let innovation_p = self.position.innovation(&m.position)?;
        let innovation_r = self.orientation.innovation(&m.orientation)?;
        let d2 = innovation_p.mahalanobis2 + innovation_r.mahalanobis2;
        if d2 > gate2 {
            return Ok(Correction { state: None, mahalanobis2: d2 });
        }
        let position = self.position.apply(&innovation_p, &m.position.covariance_m2);
        let orientation = self.orientation.apply(&innovation_r, &m.orientation.covariance_rad2);
        Ok(Correction { state: Some(Self { position, orientation }), mahalanobis2: d2 })
    }
}

/// Configuration of a [`PoseTracker`]: the position part plus the orientation filter's.
/// The gate probability and the lost timeout are the position configuration's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTrackerConfig {
    /// The position filter, gate and lost timeout.
    pub position: PositionTrackerConfig,
    /// Standard deviation of the measured rotation's error per axis (rad).
    pub measurement_noise_rad: Real,
    /// Spectral density of the white angular acceleration (rad^2/s^3).
    pub angular_process_noise: Real,
    /// Standard deviation of the angular velocity at the first measurement (rad/s).
    pub initial_angular_velocity_std_rad_s: Real,
}

impl PoseTrackerConfig {
    /// A configuration with initial angular velocity std 1 rad/s.
    pub fn new(
        position: PositionTrackerConfig,
        measurement_noise_rad: Real,
        angular_process_noise: Real,
    ) -> Self {
        Self {
            position,
            measurement_noise_rad,
            angular_process_noise,
            initial_angular_velocity_std_rad_s: 1.0,
        }
    }

    fn validate(&self) -> Result<(), TrackingError> {
        self.position.validate()?;
        if self.position.model == MotionModel::Imm {
            // The pose filter pairs one position filter with the orientation filter.
            return Err(TrackingError::UnsupportedModel {
                name: "model",
                expected: "a pose tracker's position model is constant velocity or constant acceleration",
            });
        }
        check_positive("measurement_noise_rad", self.measurement_noise_rad)?;
        check_non_negative("angular_process_noise", self.angular_process_noise)?;
        check_non_negative("initial_angular_velocity_std_rad_s", self.initial_angular_velocity_std_rad_s)
    }
}

/// A pose estimate at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseEstimate {
    /// The time of the estimate (s).
    pub t_s: Real,
    /// The object's pose in the tracking frame.
    pub parent_from_object: Pose,
    /// Velocity of the object's origin (m/s).
    pub linear_velocity_m_s: Vector3<Real>,
    /// Acceleration of the object's origin (m/s^2); zero for constant velocity.
    pub linear_acceleration_m_s2: Vector3<Real>,
    /// Angular velocity, in the tracking frame (rad/s).
    pub angular_velocity_rad_s: Vector3<Real>,
    /// Covariance of the position state `[p; v; a]`.
    pub position_covariance: Cov9,
    /// Covariance of `[left rotation error; angular velocity]` (rad^2, rad^2/s, rad^2/s^2).
    pub orientation_covariance: Cov6,
}

impl PoseEstimate {
    /// The estimate as the motion of the object frame (angular acceleration zero, as the model
    /// has it), ready for [`lissom_frames::motion::point_in_parent`].
    pub fn frame_motion(&self) -> FrameMotion {
        FrameMotion {
            parent_from_frame: self.parent_from_object,
            linear_velocity_m_s: self.linear_velocity_m_s,
            angular_velocity_rad_s: self.angular_velocity_rad_s,
            linear_acceleration_m_s2: self.linear_acceleration_m_s2,
            angular_acceleration_rad_s2: Vector3::zeros(),
        }
    }
}

/// A Kalman filter on an object's pose: the position filter of [`PositionTracker`] and an
/// error-state filter on SO(3) with constant angular velocity, gated together.
#[derive(Clone, Copy)]
pub struct PoseTracker {
    config: PoseTrackerConfig,
    core: Core<PoseState>,
}

impl std::fmt::Debug for PoseTracker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PoseTracker")
            .field("config", &self.config)
            .field("last_accepted_s", &self.core.last_accepted_s())
            .finish()
    }
}

/// Largest deviation of `m` from a rotation: `max |m^T m - I|` and `|det m - 1|`.
pub fn rotation_deviation(m: &Matrix3<Real>) -> Real {
    let orthonormal = (m.transpose() * m - Matrix3::identity()).abs().max();
    orthonormal.max((m.determinant() - 1.0).abs())
}

/// The rotation of a 3x3 matrix that is orthonormal with determinant +1 to within `1e-6`.
pub fn rotation_from_matrix(name: &'static str, m: &Matrix3<Real>) -> Result<Rotation, TrackingError> {
    check_finite(name, m.as_slice())?;
    let deviation = rotation_deviation(m);
    if deviation > 1e-6 {
        return Err(TrackingError::NotARotation { name, value: deviation });
    }
    Ok(Rotation::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*m)))
}

impl PoseTracker {
    /// A tracker with no estimate yet.
    pub fn new(config: PoseTrackerConfig) -> Result<Self, TrackingError> {
        config.validate()?;
        let gate2 = chi_square_quantile(config.position.gate_probability, 6)?;
        Ok(Self { config, core: Core::new(gate2, &config.position) })
    }

    /// The configuration.
    pub fn config(&self) -> &PoseTrackerConfig {
        &self.config
    }

    /// Uses a pose `parent_from_object` captured at `t_s`, with the configured noise.
    pub fn update(&mut self, t_s: Real, parent_from_object: &Pose) -> Result<UpdateOutcome, TrackingError> {
        let sp = self.config.position.measurement_noise_m;
        let sr = self.config.measurement_noise_rad;
        self.update_with_covariance(
            t_s,
            parent_from_object,
            &(Matrix3::identity() * (sp * sp)),
            &(Matrix3::identity() * (sr * sr)),
        )
    }

    /// Uses a pose with its own position covariance (m^2) and rotation-error covariance
    /// (rad^2, of the left error rotation vector in the tracking frame).
    pub fn update_with_covariance(
        &mut self,
        t_s: Real,
        parent_from_object: &Pose,
        position_covariance_m2: &Matrix3<Real>,
        rotation_covariance_rad2: &Matrix3<Real>,
    ) -> Result<UpdateOutcome, TrackingError> {
        check_time(t_s)?;
        check_finite("position", parent_from_object.translation.vector.as_slice())?;
        let q = parent_from_object.rotation.quaternion();
        check_finite("rotation", &[q.w, q.i, q.j, q.k])?;
        if (q.norm() - 1.0).abs() > 1e-6 {
            return Err(TrackingError::NotARotation { name: "rotation", value: (q.norm() - 1.0).abs() });
        }
        check_covariance("position_covariance", position_covariance_m2)?;
        check_covariance("rotation_covariance", rotation_covariance_rad2)?;
        let measurement = PoseMeasurement {
            position: PositionMeasurement {
                t_s,
                position_m: parent_from_object.translation.vector,
                covariance_m2: *position_covariance_m2,
            },
            orientation: OrientationMeasurement {
                t_s,
                rotation: parent_from_object.rotation,
                covariance_rad2: *rotation_covariance_rad2,
            },
        };
        let c = self.config;
        self.core.update(measurement, |m| PoseState {
            position: PositionState::initial(
                &m.position,
                c.position.model,
                c.position.process_noise,
                c.position.initial_velocity_std_m_s,
                c.position.initial_acceleration_std_m_s2,
            ),
            orientation: OrientationState::initial(
                &m.orientation,
                c.angular_process_noise,
                c.initial_angular_velocity_std_rad_s,
            ),
        })
    }

    /// The estimate at `t_s`, with covariances.
    pub fn predict(&self, t_s: Real) -> Result<PoseEstimate, TrackingError> {
        check_time(t_s)?;
        let s = self.core.timeline.state_at(t_s)?;
        let position = PositionEstimate::from_state(&s.position);
        Ok(PoseEstimate {
            t_s,
            parent_from_object: Pose::from_parts(
                Translation3::from(position.position_m),
                s.orientation.rotation,
            ),
            linear_velocity_m_s: position.velocity_m_s,
            linear_acceleration_m_s2: position.acceleration_m_s2,
            angular_velocity_rad_s: s.orientation.angular_velocity_rad_s,
            position_covariance: s.position.p,
            orientation_covariance: s.orientation.p,
        })
    }

    /// Whether the track is usable at `t_s`.
    pub fn status(&self, t_s: Real) -> TrackStatus {
        self.core.status(t_s)
    }

    /// Capture time of the newest accepted measurement.
    pub fn last_accepted_s(&self) -> Option<Real> {
        self.core.last_accepted_s()
    }

    /// What the last update did.
    pub fn last_outcome(&self) -> Option<UpdateOutcome> {
        self.core.last_outcome
    }

    /// The squared-Mahalanobis threshold of the 6-dof gate.
    pub fn gate_threshold(&self) -> Real {
        self.core.gate2
    }

    /// What the tracker did with its measurements so far.
    pub fn counts(&self) -> UpdateCounts {
        UpdateCounts {
            n_accepted: self.core.n_accepted,
            n_outliers: self.core.n_outliers,
            n_too_old: self.core.n_too_old,
        }
    }

    /// Forgets every measurement.
    pub fn reset(&mut self) {
        self.core = Core::new(self.core.gate2, &self.config.position);
    }
}
