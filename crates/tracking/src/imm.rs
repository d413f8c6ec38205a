//! The interacting multiple model (IMM) position filter: a small bank of Kalman filters on the
//! same `[p; v; a]` state, each with its own motion model and process noise, run side by side
//! and blended by the probability that the target currently moves the way each one assumes.
//!
//! Why: one constant-velocity filter must choose its process noise once. Low noise averages
//! the measurement noise well while the target keeps its velocity (still, gliding), high noise
//! follows a stop or a swing quickly; no single value does both. The IMM keeps a quiet model
//! and maneuver models and lets the measurements decide, cycle by cycle (Blom and Bar-Shalom
//! 1988; the four steps below are the textbook algorithm, written fresh for this state layout):
//!
//! 1. Mixing (in [`ImmState::predicted`]): the modes switch as a continuous-time Markov chain,
//!    mode `i` lasting `mean_sojourn_s[i]` on average and then switching to one of the others
//!    with equal probability, so over `dt` it stays with probability `exp(-dt / tau_i)`. Each
//!    filter restarts from the mixture of all the filters' estimates weighted by the chance
//!    they switch into it, with the spread between them added to its covariance.
//! 2. Prediction: each filter predicts its mixed state with its own exact discretization.
//! 3. Correction (in [`ImmState::corrected`]): each filter is corrected by the measurement, and
//!    the mode probabilities are re-weighted by the measurement's likelihood under each.
//! 4. Output: the moment-matched mixture, mean `sum mu_j x_j` and covariance
//!    `sum mu_j (P_j + (x_j - x)(x_j - x)^T)`, in [`ImmState::combined`].
//!
//! A constant-velocity mode keeps the acceleration pinned at zero (see [`crate::position`]):
//! its mixed state has the acceleration rows and columns cleared, which is that model's
//! assumption. An oscillator mode ([`crate::oscillator`]) has one more state, the squared
//! frequency `theta`, that the others lack: it mixes the others' `[p; v; a]` with its own
//! `theta`, taken as independent of them (so the mixture is a proper Gaussian mixture and its
//! covariance positive semi-definite), and the others mix only the `[p; v; a]` part.
//!
//! The gate rejects a measurement that no mode explains: the smallest squared Mahalanobis
//! distance over the modes is compared with the threshold (and reported).
//!
//! Everything is fixed-size: at most [`IMM_MAX_MODES`] modes, no allocation.
use crate::error::{check_non_negative, check_positive, TrackingError};
use crate::oscillator::{Cov10, OscillatorState, State10, THETA};
use crate::position::{Correction, Cov9, Innovation, PositionMeasurement, PositionState, State9};
use crate::MotionModel;
use lissom_math::Real;

/// The most modes an IMM bank can have.
pub const IMM_MAX_MODES: usize = 4;

/// One mode of an IMM bank: a motion model, its process noise and how long it lasts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImmMode {
    /// Constant velocity, constant acceleration or the oscillator (not [`MotionModel::Imm`]).
    pub model: MotionModel,
    /// Spectral density of the process noise (m^2/s^3 or m^2/s^5, as for a single model; the
    /// oscillator's is on the jerk, m^2/s^5).
    pub process_noise: Real,
    /// Mean time the target keeps moving this way before switching to another mode (s).
    pub mean_sojourn_s: Real,
}

/// The bank of an IMM position filter: 2 to [`IMM_MAX_MODES`] modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImmConfig {
    modes: [ImmMode; IMM_MAX_MODES],
    n_modes: usize,
}

impl ImmConfig {
    /// A bank of the given modes (2 to [`IMM_MAX_MODES`]), each validated.
    pub fn new(modes: &[ImmMode]) -> Result<Self, TrackingError> {
        if modes.len() < 2 || modes.len() > IMM_MAX_MODES {
            return Err(TrackingError::OutOfRange {
                name: "imm_modes",
                value: modes.len() as Real,
                expected: "2 to 4 modes",
            });
        }
        let mut out = [modes[0]; IMM_MAX_MODES];
        for (slot, mode) in out.iter_mut().zip(modes) {
            mode.validate()?;
            *slot = *mode;
        }
        Ok(Self { modes: out, n_modes: modes.len() })
    }

    /// The bank tuned for an object held by a person (measured on the synthetic trajectories
    /// of the tests: still, gliding, swaying, stopping; see python/tests/test_tracking.py):
    ///
    /// * quiet: constant velocity with `quiet_process_noise` (m^2/s^3), mean 60 s;
    /// * swing: constant acceleration with 0.03 m^2/s^5, mean 20 s;
    /// * jolt: constant velocity with 0.3 m^2/s^3, mean 0.3 s (a stop or a sudden start).
    ///
    /// The jolt mode's noise is also what widens the gate (a measurement is an outlier when no
    /// mode explains it): at 0.3 m^2/s^3 measurements 5 cm off a still target are rejected.
    pub fn hand_held(quiet_process_noise: Real) -> Self {
        let mode = |model, process_noise, mean_sojourn_s| ImmMode { model, process_noise, mean_sojourn_s };
        let jolt = mode(MotionModel::ConstantVelocity, 0.3, 0.3);
        Self {
            modes: [
                mode(MotionModel::ConstantVelocity, quiet_process_noise, 60.0),
                mode(MotionModel::ConstantAcceleration, 0.03, 20.0),
                jolt,
                jolt, // unused slot
            ],
            n_modes: 3,
        }
    }

    /// [`Self::hand_held`] with a fourth mode for a target that sways back and forth:
    ///
    /// * sway: the harmonic oscillator with its frequency estimated online
    ///   ([`MotionModel::Oscillator`]), jerk noise 1e-5 m^2/s^5, mean 20 s,
    ///
    /// placed third, before the jolt. On the synthetic trajectories of the tests (RMSE / noise,
    /// 10 runs; python/tests/test_tracking_oscillator.py): the 0.25 Hz, 10 cm sinusoid 0.73 with
    /// [`Self::hand_held`] to 0.45, faster sways (0.5 to 1 Hz) from 1.0-1.8 to about 0.4, while
    /// still, gliding and the abrupt stop stay as they were or get slightly better. Why the low
    /// jerk noise: a swing that is not a clean oscillation (its frequency and amplitude
    /// drifting) is handed to the constant-acceleration mode by the mode probabilities, so the
    /// sway mode can be strict (measured: such drifting sways are no worse with 1e-5 than with
    /// 1e-4, the clean sinusoid 0.45 against 0.48). On minimum-jerk reaches back and forth it is
    /// as accurate as [`Self::hand_held`] but about three times as over-confident (NEES), which
    /// is why it is not the default (see that test file).
    pub fn hand_held_swaying(quiet_process_noise: Real) -> Self {
        let mut bank = Self::hand_held(quiet_process_noise);
        let jolt = bank.modes[2];
        bank.modes[2] = ImmMode { model: MotionModel::Oscillator, process_noise: 1e-5, mean_sojourn_s: 20.0 };
        bank.modes[3] = jolt;
        bank.n_modes = 4;
        bank
    }

    /// The modes, in order.
    pub fn modes(&self) -> &[ImmMode] {
        &self.modes[..self.n_modes]
    }

    /// The same bank with the first (quiet) mode's process noise replaced.
    pub fn with_quiet_process_noise(mut self, process_noise: Real) -> Self {
        self.modes[0].process_noise = process_noise;
        self
    }

    pub(crate) fn validate(&self) -> Result<(), TrackingError> {
        self.modes().iter().try_for_each(ImmMode::validate)
    }
}

impl ImmMode {
    fn validate(&self) -> Result<(), TrackingError> {
        if self.model == MotionModel::Imm {
            return Err(TrackingError::UnsupportedModel {
                name: "imm_modes.model",
                expected: "an IMM mode is constant velocity, constant acceleration or oscillator",
            });
        }
        check_non_negative("imm_modes.process_noise", self.process_noise)?;
        check_positive("imm_modes.mean_sojourn_s", self.mean_sojourn_s)
    }
}

/// One mode's filter: linear on `[p; v; a]`, or the oscillator on `[p; v; a; theta]`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ModeState {
    Linear(PositionState),
    Oscillator(OscillatorState),
}

impl ModeState {
    fn initial(
        m: &PositionMeasurement,
        mode: &ImmMode,
        velocity_std_m_s: Real,
        acceleration_std_m_s2: Real,
    ) -> Self {
        match mode.model {
            MotionModel::Oscillator => Self::Oscillator(OscillatorState::initial(
                m,
                mode.process_noise,
                velocity_std_m_s,
                acceleration_std_m_s2,
            )),
            model => Self::Linear(PositionState::initial(
                m,
                model,
                mode.process_noise,
                velocity_std_m_s,
                acceleration_std_m_s2,
            )),
        }
    }

    /// The `[p; v; a]` mean and covariance (a copy; the filter itself works in place).
    #[cfg(test)]
    fn position_part(&self) -> (State9, Cov9) {
        match self {
            Self::Linear(s) => (s.x, s.p),
            Self::Oscillator(s) => s.position_part(),
        }
    }

    /// Adds `w` times the `[p; v; a]` mean to `x` (in place: no copy of the state).
    fn add_weighted_mean(&self, w: Real, x: &mut State9) {
        match self {
            Self::Linear(s) => *x += s.x * w,
            Self::Oscillator(s) => *x += s.x.fixed_rows::<9>(0) * w,
        }
    }

    /// Adds `w (P + d d^T)`, `d` the `[p; v; a]` mean's offset from `mean`, to `p`.
    fn add_weighted_spread(&self, w: Real, mean: &State9, p: &mut Cov9) {
        match self {
            Self::Linear(s) => {
                let d = s.x - mean;
                *p += (s.p + d * d.transpose()) * w;
            }
            Self::Oscillator(s) => {
                let d = s.x.fixed_rows::<9>(0) - mean;
                *p += (s.p.fixed_view::<9, 9>(0, 0) + d * d.transpose()) * w;
            }
        }
    }

    /// The 10-state mean and covariance, with `theta` from `theta_source` (independent of the
    /// rest) for a linear mode.
    fn augmented(&self, theta_source: &OscillatorState) -> (State10, Cov10) {
        match self {
            Self::Oscillator(s) => (s.x, s.p),
            Self::Linear(s) => {
                let theta = theta_source.x[THETA];
                let o = OscillatorState::from_parts(
                    s.t_s,
                    &s.x,
                    &s.p,
                    theta,
                    theta_source.p[(THETA, THETA)],
                    theta_source.q,
                );
                (o.x, o.p)
            }
        }
    }

    fn predicted(&self, t_s: Real) -> Self {
        match self {
            Self::Linear(s) => Self::Linear(s.predicted(t_s)),
            Self::Oscillator(s) => Self::Oscillator(s.predicted(t_s)),
        }
    }

    fn innovation(&self, m: &PositionMeasurement) -> Result<Innovation, TrackingError> {
        match self {
            Self::Linear(s) => s.innovation(m),
            Self::Oscillator(s) => s.innovation(m),
        }
    }

    fn apply(&self, innovation: &Innovation, r: &nalgebra::Matrix3<Real>) -> Self {
        match self {
            Self::Linear(s) => Self::Linear(s.apply(innovation, r)),
            Self::Oscillator(s) => Self::Oscillator(s.apply(innovation, r)),
        }
    }
}

/// The IMM filter at one time: every mode's state and the mode probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ImmState {
    pub t_s: Real,
    modes: [ModeState; IMM_MAX_MODES],
    /// Probability of each mode given the measurements so far (sums to 1).
    pub mu: [Real; IMM_MAX_MODES],
    mean_sojourn_s: [Real; IMM_MAX_MODES],
    n: usize,
}

impl ImmState {
    /// The state right after a first measurement: every mode starts from it, the mode
    /// probabilities from the chain's long-run share of time in each mode (proportional to
    /// the mean sojourn times).
    pub fn initial(
        m: &PositionMeasurement,
        config: &ImmConfig,
        velocity_std_m_s: Real,
        acceleration_std_m_s2: Real,
    ) -> Self {
        let n = config.n_modes;
        let mut modes =
            [ModeState::initial(m, &config.modes[0], velocity_std_m_s, acceleration_std_m_s2); IMM_MAX_MODES];
        let mut mu = [0.0; IMM_MAX_MODES];
        let mut mean_sojourn_s = [1.0; IMM_MAX_MODES];
        let total: Real = config.modes().iter().map(|c| c.mean_sojourn_s).sum();
        for (j, c) in config.modes().iter().enumerate() {
            modes[j] = ModeState::initial(m, c, velocity_std_m_s, acceleration_std_m_s2);
            mu[j] = c.mean_sojourn_s / total;
            mean_sojourn_s[j] = c.mean_sojourn_s;
        }
        Self { t_s: m.t_s, modes, mu, mean_sojourn_s, n }
    }

    /// Mixing and prediction to `t_s` (>= own time; earlier times return the state unchanged,
    /// which callers prevent).
    pub fn predicted(&self, t_s: Real) -> Self {
        let dt = t_s - self.t_s;
        if dt <= 0.0 {
            return *self;
        }
        let n = self.n;
        // Transition probabilities over dt: stay[i] on the diagonal, leave[i] to each other mode.
        let mut stay = [0.0; IMM_MAX_MODES];
        let mut leave = [0.0; IMM_MAX_MODES];
        for i in 0..n {
            stay[i] = (-dt / self.mean_sojourn_s[i]).exp();
            leave[i] = (1.0 - stay[i]) / (n - 1) as Real;
        }
        let mut out = *self;
        out.t_s = t_s;
        for j in 0..n {
            // P(mode j after dt) and the weights of the modes it comes from.
            let mut w = [0.0; IMM_MAX_MODES];
            let mut c = 0.0;
            for i in 0..n {
                w[i] = if i == j { stay[i] } else { leave[i] } * self.mu[i];
                c += w[i];
            }
            if c > 0.0 {
                w.iter_mut().for_each(|x| *x /= c);
            } else {
                // Every mode that could lead here has probability 0: keep the mode's own state.
                w = [0.0; IMM_MAX_MODES];
                w[j] = 1.0;
            }
            out.mu[j] = c;
            let mixed = match &self.modes[j] {
                ModeState::Linear(own) => {
                    let (x, p) = mixture(&self.modes[..n], &w[..n]);
                    let mut mixed = PositionState { x, p, ..*own };
                    if mixed.model == MotionModel::ConstantVelocity {
                        pin_acceleration(&mut mixed);
                    }
                    ModeState::Linear(mixed)
                }
                ModeState::Oscillator(own) => {
                    let (x, p) = augmented_mixture(&self.modes[..n], &w[..n], own);
                    ModeState::Oscillator(OscillatorState { x, p, ..*own })
                }
            };
            out.modes[j] = mixed.predicted(t_s);
        }
        normalize(&mut out.mu[..n]);
        out
    }

    /// Correction of every mode by `m` and the mode probabilities re-weighted by its
    /// likelihood under each, unless no mode's squared Mahalanobis distance is within `gate2`.
    pub fn corrected(&self, m: &PositionMeasurement, gate2: Real) -> Result<Correction<Self>, TrackingError> {
        let n = self.n;
        let mut innovations: [Option<Innovation>; IMM_MAX_MODES] = std::array::from_fn(|_| None);
        let mut d2_min = Real::INFINITY;
        let mut log_likelihood = [Real::NEG_INFINITY; IMM_MAX_MODES];
        for j in 0..n {
            let innovation = self.modes[j].innovation(m)?;
            d2_min = d2_min.min(innovation.mahalanobis2);
            // Gaussian log-density up to the constant shared by all modes: -d^2/2 - ln sqrt(det S),
            // with sqrt(det S) the product of the Cholesky factor's diagonal.
            let l = innovation.chol.l_dirty();
            let half_log_det: Real = (0..3).map(|k| l[(k, k)].ln()).sum();
            log_likelihood[j] = -0.5 * innovation.mahalanobis2 - half_log_det;
            innovations[j] = Some(innovation);
        }
        // Gated against every mode, not against their combined prediction: after a stop the
        // quiet mode is still the likely one for a few cycles, and its gate alone would reject
        // the measurements that show the stop (measured: the stop's RMSE 0.49 vs 0.73).
        if d2_min > gate2 {
            return Ok(Correction { state: None, mahalanobis2: d2_min });
        }
        let mut out = *self;
        let best = log_likelihood[..n].iter().copied().fold(Real::NEG_INFINITY, Real::max);
        for j in 0..n {
            if let Some(innovation) = &innovations[j] {
                out.modes[j] = self.modes[j].apply(innovation, &m.covariance_m2);
                out.mu[j] = self.mu[j] * (log_likelihood[j] - best).exp();
            }
        }
        if out.mu[..n].iter().sum::<Real>() > 0.0 {
            normalize(&mut out.mu[..n]);
        } else {
            // Only when every mode had probability 0, which mixing prevents: start over evenly.
            out.mu[..n].iter_mut().for_each(|x| *x = 1.0 / n as Real);
        }
        Ok(Correction { state: Some(out), mahalanobis2: d2_min })
    }

    /// The moment-matched mixture of the modes: the estimate the tracker reports.
    pub fn combined(&self) -> PositionState {
        let (x, p) = mixture(&self.modes[..self.n], &self.mu[..self.n]);
        PositionState { t_s: self.t_s, x, p, model: MotionModel::Imm, q: 0.0 }
    }

    /// The frequency estimated by the first oscillator mode (Hz), if the bank has one.
    pub fn oscillator_frequency_hz(&self) -> Option<Real> {
        self.modes[..self.n].iter().find_map(|m| match m {
            ModeState::Oscillator(s) => Some(s.frequency_hz()),
            ModeState::Linear(_) => None,
        })
    }

    /// The mode probabilities (unused slots 0).
    pub fn mode_probabilities(&self) -> [Real; IMM_MAX_MODES] {
        let mut mu = [0.0; IMM_MAX_MODES];
        mu[..self.n].copy_from_slice(&self.mu[..self.n]);
        mu
    }
}

/// Mean and covariance of a Gaussian mixture of the modes' `[p; v; a]`: `sum w x_i` and
/// `sum w (P_i + d d^T)`.
fn mixture(states: &[ModeState], weights: &[Real]) -> (State9, Cov9) {
    let mut x = State9::zeros();
    for (s, &w) in states.iter().zip(weights) {
        s.add_weighted_mean(w, &mut x);
    }
    let mut p = Cov9::zeros();
    for (s, &w) in states.iter().zip(weights) {
        if w > 0.0 {
            s.add_weighted_spread(w, &x, &mut p);
        }
    }
    (x, (p + p.transpose()) * 0.5)
}

/// The same for an oscillator mode's 10 states, linear modes augmented with its `theta`.
fn augmented_mixture(states: &[ModeState], weights: &[Real], own: &OscillatorState) -> (State10, Cov10) {
    let mut x = State10::zeros();
    for (s, &w) in states.iter().zip(weights) {
        x += s.augmented(own).0 * w;
    }
    let mut p = Cov10::zeros();
    for (s, &w) in states.iter().zip(weights) {
        if w > 0.0 {
            let (xs, ps) = s.augmented(own);
            let d = xs - x;
            p += (ps + d * d.transpose()) * w;
        }
    }
    (x, (p + p.transpose()) * 0.5)
}

/// Clears the acceleration of a constant-velocity mode's state (rows 6..9 of x and of P's rows
/// and columns): the model's assumption, and what keeps its acceleration exactly zero.
fn pin_acceleration(s: &mut PositionState) {
    s.x.fixed_rows_mut::<3>(6).fill(0.0);
    s.p.fixed_rows_mut::<3>(6).fill(0.0);
    s.p.fixed_columns_mut::<3>(6).fill(0.0);
}

fn normalize(mu: &mut [Real]) {
    let total: Real = mu.iter().sum();
    if total > 0.0 {
        mu.iter_mut().for_each(|x| *x /= total);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    fn measurement(t_s: Real, x: Real) -> PositionMeasurement {
        PositionMeasurement {
            t_s,
            position_m: Vector3::new(x, 0.0, 0.0),
            covariance_m2: Matrix3::identity() * 2.5e-5,
        }
    }

    #[test]
    fn mixture_of_one_state_is_that_state() {
        let s = ImmState::initial(&measurement(0.0, 1.0), &ImmConfig::hand_held(1e-5), 0.5, 2.0);
        let (x, p) = mixture(&s.modes[..1], &[1.0]);
        let (x0, p0) = s.modes[0].position_part();
        assert_eq!(x, x0);
        assert!((p - p0).abs().max() < 1e-18);
    }

    #[test]
    fn mode_probabilities_relax_to_the_sojourn_shares_without_measurements() {
        // Two modes lasting 1 s and 3 s on average: in the long run the chain spends a quarter
        // and three quarters of its time in them, whatever it starts from.
        let config = ImmConfig::new(&[
            ImmMode { model: MotionModel::ConstantVelocity, process_noise: 1e-4, mean_sojourn_s: 1.0 },
            ImmMode { model: MotionModel::ConstantVelocity, process_noise: 1e-1, mean_sojourn_s: 3.0 },
        ])
        .expect("valid bank");
        let mut s = ImmState::initial(&measurement(0.0, 0.0), &config, 0.5, 2.0);
        s.mu = [1.0, 0.0, 0.0, 0.0];
        // Mixing composes: many short steps (the chain's exact two-state solution is
        // mu0(t) = 1/4 + 3/4 e^(-t (1/1 + 1/3))).
        for k in 1..=400 {
            s = s.predicted(0.01 * k as Real);
        }
        let expected: Real = 0.25 + 0.75 * (-4.0 * (1.0 + 1.0 / 3.0) as Real).exp();
        assert!((s.mu[0] - expected).abs() < 2e-3, "{} vs {expected}", s.mu[0]);
        assert!((s.mu[0] + s.mu[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn constant_velocity_mode_keeps_zero_acceleration_after_mixing() {
        let mut s = ImmState::initial(&measurement(0.0, 0.0), &ImmConfig::hand_held(1e-5), 0.5, 2.0);
        for k in 1..40 {
            let t = 0.05 * k as Real;
            let next = s.predicted(t).corrected(&measurement(t, 0.3 * t * t), Real::INFINITY);
            s = next.ok().and_then(|c| c.state).expect("accepted");
        }
        // The accelerating target gave the constant-acceleration mode an acceleration; the
        // constant-velocity modes still have none, mean or covariance.
        assert!(s.modes[1].position_part().0[6] > 0.3);
        for j in [0, 2] {
            let (x, p) = s.modes[j].position_part();
            assert_eq!(x.fixed_rows::<3>(6).abs().max(), 0.0);
            assert_eq!(p.fixed_rows::<3>(6).abs().max(), 0.0);
        }
        assert!(s.mu[1] > s.mu[0]);
    }
}
