//! The harmonic-oscillator position filter with its frequency estimated online: an extended
//! Kalman filter on `[p; v; a; theta]` (10 states, x/y/z interleaved by derivative order as in
//! [`crate::position`], then `theta = omega^2` shared by the three axes), used as a mode of the
//! IMM bank ([`crate::MotionModel::Oscillator`]).
//!
//! Why: a person holding an object out and swaying, or a hand hovering, moves quasi-periodically.
//! A polynomial model (constant velocity, acceleration, jerk) must treat the swing's ever
//! changing acceleration as noise, and at 20 Hz with 5 mm noise that caps its accuracy near
//! 0.7 times the noise for a 0.25 Hz, 10 cm sway (python/tests/test_tracking.py). An oscillator
//! about a centre predicts the changing acceleration instead, so it can average over many more
//! measurements; it only needs the frequency, which the filter learns from the swing itself.
//!
//! The model, per axis: the offset from a centre `c` oscillates, `x'' = -theta x`. With
//! `a = -theta x` (so `c = p + a / theta`) this is linear in `[p; v; a]`:
//! `p' = v, v' = a, a' = -theta v + w`, with white jerk noise `w` of spectral density `q`
//! (m^2/s^5). At `theta = 0` it is the constant-acceleration model; a target gliding at
//! constant velocity drives `theta` to 0. `theta` is a random walk ([`THETA_RANDOM_WALK`]) kept
//! in `[0, theta_max]` ([`MAX_FREQUENCY_HZ`]).
//!
//! Exact discretization for a given `theta` (with `w = sqrt(theta)`, `S = sin(w t) / w`,
//! `C = cos(w t)`, `D = (1 - cos(w t)) / theta`, series near `theta t^2 = 0`):
//! `F = [[1, S, D], [0, C, S], [0, -theta S, C]]`, and `Q = q int_0^dt g g^T` with
//! `g(s) = [D(s), S(s), C(s)]` (the response to a jerk impulse), integrated by Gauss-Legendre
//! quadrature (5 nodes) on sub-intervals of at most a quarter radian: positive weights, so `Q` stays
//! positive semi-definite for any step. The EKF's Jacobian has the column `dF/dtheta [p; v; a]`,
//! from the closed-form derivatives of `S`, `C`, `D`.
//!
//! Everything is fixed-size; nothing allocates or panics.
use crate::error::TrackingError;
use crate::position::{Cov9, Innovation, PositionMeasurement, PositionState, State9};
use lissom_math::Real;
use nalgebra::{Matrix3, SMatrix, SVector};

/// The state `[p; v; a; theta]`.
pub(crate) type State10 = SVector<Real, 10>;
/// Its covariance.
pub(crate) type Cov10 = SMatrix<Real, 10, 10>;

/// Index of `theta` in the state.
pub(crate) const THETA: usize = 9;
/// The frequency the filter assumes before it has seen the target swing (Hz): the middle, on a
/// log scale, of 0.1 to 1.5 Hz (a slow sway to a hand moving back and forth), with a standard
/// deviation of `theta` equal to its value, so anything in that range is within reach.
pub const INITIAL_FREQUENCY_HZ: Real = 0.4;
/// The highest frequency the filter follows (Hz): voluntary hand motion stays below about 1 Hz;
/// past 2 Hz a swing at 20 Hz measurements is no longer an oscillation to the filter.
pub const MAX_FREQUENCY_HZ: Real = 2.0;
/// Spectral density of the random walk of `theta` ((rad/s)^4 per s): lets the frequency drift
/// (theta's std grows by 0.3 rad^2/s^2, 3 % of its initial value, per second), which a person's
/// sway does.
pub const THETA_RANDOM_WALK: Real = 0.1;

fn theta_of_frequency(f_hz: Real) -> Real {
    let w = 2.0 * std::f64::consts::PI * f_hz;
    w * w
}

/// `S, C, D` at time `s` and their derivatives with respect to `theta` (`theta >= 0`).
#[derive(Debug, Clone, Copy)]
struct Terms {
    s: Real,
    c: Real,
    d: Real,
    ds: Real,
    dc: Real,
    dd: Real,
}

fn terms(theta: Real, t: Real) -> Terms {
    let x = theta * t * t;
    if x < 1e-2 {
        // Taylor series in x = theta t^2 (the closed forms divide by theta); four terms leave an
        // error below x^4 / 8! relative, 1e-13.
        let t2 = t * t;
        Terms {
            s: t * (1.0 - x / 6.0 + x * x / 120.0 - x * x * x / 5040.0),
            c: 1.0 - x / 2.0 + x * x / 24.0 - x * x * x / 720.0,
            d: t2 * (0.5 - x / 24.0 + x * x / 720.0 - x * x * x / 40320.0),
            ds: t * t2 * (-1.0 / 6.0 + 2.0 * x / 120.0 - 3.0 * x * x / 5040.0 + 4.0 * x * x * x / 362880.0),
            dc: t2 * (-0.5 + 2.0 * x / 24.0 - 3.0 * x * x / 720.0 + 4.0 * x * x * x / 40320.0),
            dd: t2
                * t2
                * (-1.0 / 24.0 + 2.0 * x / 720.0 - 3.0 * x * x / 40320.0 + 4.0 * x * x * x / 3628800.0),
        }
    } else {
        let w = theta.sqrt();
        let (sin, cos) = (w * t).sin_cos();
        let s = sin / w;
        let d = (1.0 - cos) / theta;
        Terms {
            s,
            c: cos,
            d,
            ds: (t * cos - s) / (2.0 * theta),
            dc: -t * s / 2.0,
            dd: (t * s / 2.0 - d) / theta,
        }
    }
}

/// Per-axis transition `F` (3x3 on `[p, v, a]`), its derivative with respect to `theta`, and
/// the per-axis process noise for white jerk of density `q`, over `dt >= 0`, for `theta >= 0`
/// (rad^2/s^2).
pub fn axis_transition(theta: Real, q: Real, dt: Real) -> (Matrix3<Real>, Matrix3<Real>, Matrix3<Real>) {
    let k = terms(theta, dt);
    let f = Matrix3::new(1.0, k.s, k.d, 0.0, k.c, k.s, 0.0, -theta * k.s, k.c);
    let df = Matrix3::new(0.0, k.ds, k.dd, 0.0, k.dc, k.ds, 0.0, -k.s - theta * k.ds, k.dc);
    // Gauss-Legendre, 5 nodes per sub-interval (exact for polynomials of degree 9: for theta = 0
    // g is of degree 2, and for small theta t^2 the series terms up to theta^2 t^4 are exact),
    // sub-intervals of at most 0.25 rad of the oscillation, at most 64 (a prediction over many
    // periods, far beyond any lost timeout, gets a coarser but still positive semi-definite Q).
    const NODES: [Real; 5] = [
        -0.906_179_845_938_664,
        -0.538_469_310_105_683_1,
        0.0,
        0.538_469_310_105_683_1,
        0.906_179_845_938_664,
    ];
    const WEIGHTS: [Real; 5] = [
        0.236_926_885_056_189_1,
        0.478_628_670_499_366_5,
        0.568_888_888_888_888_9,
        0.478_628_670_499_366_5,
        0.236_926_885_056_189_1,
    ];
    let n_sub = ((theta.sqrt() * dt / 0.25).ceil() as usize).clamp(1, 64);
    let h = dt / n_sub as Real;
    let mut noise = Matrix3::zeros();
    for i in 0..n_sub {
        let mid = (i as Real + 0.5) * h;
        for (node, weight) in NODES.iter().zip(WEIGHTS) {
            let g = terms(theta, mid + 0.5 * h * node);
            let v = nalgebra::Vector3::new(g.d, g.s, g.c);
            noise += v * v.transpose() * (0.5 * h * weight);
        }
    }
    (f, df, noise * q)
}

/// The oscillator filter at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OscillatorState {
    pub t_s: Real,
    pub x: State10,
    pub p: Cov10,
    /// Spectral density of the jerk noise (m^2/s^5).
    pub q: Real,
}

impl OscillatorState {
    /// The state right after a first measurement: position from it, velocity and acceleration
    /// zero with the given standard deviations, `theta` at [`INITIAL_FREQUENCY_HZ`].
    pub fn initial(
        m: &PositionMeasurement,
        q: Real,
        velocity_std_m_s: Real,
        acceleration_std_m_s2: Real,
    ) -> Self {
        let linear = PositionState::initial(
            m,
            crate::MotionModel::ConstantAcceleration,
            q,
            velocity_std_m_s,
            acceleration_std_m_s2,
        );
        let theta = theta_of_frequency(INITIAL_FREQUENCY_HZ);
        Self::from_parts(m.t_s, &linear.x, &linear.p, theta, theta * theta, q)
    }

    /// The state from a `[p; v; a]` estimate and an independent `theta` estimate.
    pub fn from_parts(t_s: Real, x9: &State9, p9: &Cov9, theta: Real, theta_var: Real, q: Real) -> Self {
        let mut x = State10::zeros();
        let mut p = Cov10::zeros();
        x.fixed_rows_mut::<9>(0).copy_from(x9);
        x[THETA] = theta;
        p.fixed_view_mut::<9, 9>(0, 0).copy_from(p9);
        p[(THETA, THETA)] = theta_var;
        Self { t_s, x, p, q }
    }

    /// The `[p; v; a]` part (mean and covariance).
    #[cfg(test)]
    pub fn position_part(&self) -> (State9, Cov9) {
        (self.x.fixed_rows::<9>(0).into_owned(), self.p.fixed_view::<9, 9>(0, 0).into_owned())
    }

    /// The estimated frequency (Hz).
    pub fn frequency_hz(&self) -> Real {
        self.x[THETA].max(0.0).sqrt() / (2.0 * std::f64::consts::PI)
    }

    /// The state predicted to `t_s` (>= own time; earlier times return the state unchanged).
    pub fn predicted(&self, t_s: Real) -> Self {
        let dt = t_s - self.t_s;
        if dt <= 0.0 {
            return *self;
        }
        let theta = self.x[THETA];
        let (f3, df3, q3) = axis_transition(theta, self.q, dt);
        let mut f = Cov10::identity();
        let mut noise = Cov10::zeros();
        let mut x = self.x;
        for k in 0..3 {
            let axis = nalgebra::Vector3::new(self.x[k], self.x[3 + k], self.x[6 + k]);
            let next = f3 * axis;
            let sensitivity = df3 * axis;
            for i in 0..3 {
                x[3 * i + k] = next[i];
                f[(3 * i + k, THETA)] = sensitivity[i];
                for j in 0..3 {
                    f[(3 * i + k, 3 * j + k)] = f3[(i, j)];
                    noise[(3 * i + k, 3 * j + k)] = q3[(i, j)];
                }
            }
        }
        noise[(THETA, THETA)] = THETA_RANDOM_WALK * dt;
        let p = f * self.p * f.transpose() + noise;
        Self { t_s, x, p: (p + p.transpose()) * 0.5, q: self.q }
    }

    /// Innovation, its covariance's Cholesky factor, and the squared Mahalanobis distance.
    pub fn innovation(&self, m: &PositionMeasurement) -> Result<Innovation, TrackingError> {
        Innovation::of(&self.x, &self.p, m, "oscillator innovation covariance is not positive definite")
    }

    /// The state corrected by an innovation (Joseph form), `theta` kept in `[0, theta_max]`.
    pub fn apply(&self, innovation: &Innovation, r: &Matrix3<Real>) -> Self {
        let (mut x, p) = innovation.correct(&self.x, &self.p, r);
        // The projection onto the model's range: a negative theta would be an unstable
        // (exponential) motion, which no held object makes.
        x[THETA] = x[THETA].clamp(0.0, theta_of_frequency(MAX_FREQUENCY_HZ));
        Self { x, p, ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_and_closed_forms_agree_at_the_switch() {
        // Just below and just above theta t^2 = 1e-2: the two forms give the same numbers.
        for t in [0.05, 0.5, 3.0] {
            let a = terms((1e-2 - 1e-12) / (t * t), t);
            let b = terms((1e-2 + 1e-12) / (t * t), t);
            for (u, v) in [(a.s, b.s), (a.c, b.c), (a.d, b.d), (a.ds, b.ds), (a.dc, b.dc), (a.dd, b.dd)] {
                assert!((u - v).abs() <= 1e-9 * u.abs(), "t {t}: {u} vs {v}");
            }
        }
    }
}
