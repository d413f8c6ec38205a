//! Second-order building blocks: changing velocity and acceleration under a jerk limit.
//!
//! With position ignored, going from `(v0, a0)` to `(v1, a1)` in minimum time takes at most
//! three constant-jerk pieces: a ramp to a peak (or valley) acceleration, a plateau at the
//! acceleration limit when the peak would exceed it, and a ramp to `a1`. Whether the middle
//! extreme is a peak or a valley follows from comparing the wanted velocity change with what
//! the direct ramp `a0 -> a1` gives on its own.

use crate::shape::Shape;
use lissom_math::{sqrt_pos, tol, Real};

/// Per-DoF kinematic limits in the orientation being solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Upper velocity limit.
    pub vmax: Real,
    /// Lower velocity limit (<= vmax).
    pub vmin: Real,
    /// Upper acceleration limit (> 0).
    pub amax: Real,
    /// Lower acceleration limit (< 0).
    pub amin: Real,
    /// Jerk limit (> 0).
    pub jerk: Real,
}

impl Limits {
    /// Round-off allowed when a state is compared with these limits: (velocity,
    /// acceleration), relative to the limits' size.
    #[inline]
    pub fn round_off(&self) -> (Real, Real) {
        (1e-12 * (1.0 + self.vmax.abs().max(self.vmin.abs())), 1e-12 * (1.0 + self.amax.max(-self.amin)))
    }

    /// The limits seen by the mirrored problem (every p, v, a negated).
    #[inline]
    pub fn mirrored(&self) -> Self {
        Self { vmax: -self.vmin, vmin: -self.vmax, amax: -self.amin, amin: -self.amax, jerk: self.jerk }
    }
}

/// Append to `shape` the minimum-time pieces from `(v0, a0)` to `(v1, a1)`.
/// Accelerations must lie within `[amin, amax]`. Returns `false` if no such profile exists.
pub fn append_velocity_change<const N: usize>(
    shape: &mut Shape<N>,
    v0: Real,
    a0: Real,
    v1: Real,
    a1: Real,
    lim: &Limits,
) -> bool {
    let j = lim.jerk;
    let dv = v1 - v0;
    // Velocity gained by the direct ramp a0 -> a1.
    let direct = if a1 >= a0 { (a1 * a1 - a0 * a0) / (2.0 * j) } else { (a0 * a0 - a1 * a1) / (2.0 * j) };
    let half_sum_sq = (a0 * a0 + a1 * a1) / 2.0;
    // At `dv == direct` the answer is the direct ramp, and just off it the other shape can be
    // far longer (with a0, a1 > 0 a dip gains velocity until it goes negative). A state
    // sampled on a trajectory that ends in a direct ramp sits on that edge up to round-off,
    // so round-off must not push it to either side. That round-off includes the end-state
    // error of the trajectory it was sampled on (`tol::RAMP_EDGE`): replanned every cycle, a
    // state on the last ramp missed it by 4e-13 and took 0.73 s instead of 0.003 s.
    let edge = tol::RAMP_EDGE * (1.0 + v0.abs() + v1.abs() + direct.abs());
    if (dv - direct).abs() <= edge {
        let sign = if a1 >= a0 { 1.0 } else { -1.0 };
        return shape.push((a1 - a0).abs() / j, sign * j);
    }
    if dv >= direct {
        let peak = sqrt_pos(j * dv + half_sum_sq);
        if peak <= lim.amax {
            shape.push(((peak - a0) / j).max(0.0), j) && shape.push(((peak - a1) / j).max(0.0), -j)
        } else {
            let plateau = (dv - (2.0 * lim.amax * lim.amax - a0 * a0 - a1 * a1) / (2.0 * j)) / lim.amax;
            shape.push(((lim.amax - a0) / j).max(0.0), j)
                && shape.push(plateau.max(0.0), 0.0)
                && shape.push(((lim.amax - a1) / j).max(0.0), -j)
        }
    } else {
        let valley = -sqrt_pos(half_sum_sq - j * dv);
        if valley >= lim.amin {
            shape.push(((a0 - valley) / j).max(0.0), -j) && shape.push(((a1 - valley) / j).max(0.0), j)
        } else {
            let plateau = (dv - (a0 * a0 + a1 * a1 - 2.0 * lim.amin * lim.amin) / (2.0 * j)) / lim.amin;
            shape.push(((a0 - lim.amin) / j).max(0.0), -j)
                && shape.push(plateau.max(0.0), 0.0)
                && shape.push(((a1 - lim.amin) / j).max(0.0), j)
        }
    }
}

/// Minimum time to go from `(v0, a0)` to `(v1, a1)` (position free).
pub fn velocity_change_time(v0: Real, a0: Real, v1: Real, a1: Real, lim: &Limits) -> Real {
    let mut s = Shape::<4>::new();
    if append_velocity_change(&mut s, v0, a0, v1, a1, lim) {
        s.duration()
    } else {
        Real::INFINITY
    }
}

/// Velocity interface, fixed duration: the pieces of duration `t` from acceleration `a0` to
/// `a1` that gain the most velocity (a ramp up to a peak, a plateau at `amax` when the peak
/// is capped, a ramp down). `None` when `t` is shorter than the direct ramp.
pub fn most_velocity_gain(t: Real, a0: Real, a1: Real, lim: &Limits) -> Option<Shape> {
    let j = lim.jerk;
    let direct_t = (a1 - a0).abs() / j;
    if !(t >= direct_t * (1.0 - 1e-15) - 1e-300) {
        return None;
    }
    let peak = ((j * t + a0 + a1) / 2.0).min(lim.amax);
    let plateau = t - (2.0 * peak - a0 - a1) / j;
    let mut s = Shape::new();
    let ok = s.push(((peak - a0) / j).max(0.0), j)
        && s.push(plateau.max(0.0), 0.0)
        && s.push(((peak - a1) / j).max(0.0), -j);
    ok.then_some(s)
}

/// The durations (up to two, NaN where none) at which the most velocity that can be gained
/// going from acceleration `a0` to `a1` equals `dv`, under the acceleration limits (the
/// velocity limits are ignored). The most gain is the ramp to a peak `p` and back,
/// `(2 p^2 - a0^2 - a1^2) / 2j` with `p = (j T + a0 + a1) / 2`, capped by a plateau at `amax`:
/// while the peak is negative it falls with the duration, then rises, so a velocity change
/// can be reached, lost and reached again. Together with the same on the mirrored problem
/// (the least gain) these are the edges of the durations with any profile at all.
pub fn most_gain_durations(dv: Real, a0: Real, a1: Real, lim: &Limits) -> [Real; 2] {
    let j = lim.jerk;
    let q = j * dv + (a0 * a0 + a1 * a1) / 2.0;
    let mut out = [Real::NAN; 2];
    if !(q >= 0.0) {
        return out;
    }
    let s = q.sqrt();
    // A peak below the larger end acceleration is no ramp up and back.
    let floor = a0.max(a1);
    for (k, p) in [-s, s].into_iter().enumerate() {
        if p < floor {
            continue;
        }
        out[k] = if p <= lim.amax {
            (2.0 * p - a0 - a1) / j
        } else {
            let ramps = (2.0 * lim.amax * lim.amax - a0 * a0 - a1 * a1) / (2.0 * j);
            (dv - ramps) / lim.amax + (2.0 * lim.amax - a0 - a1) / j
        };
    }
    out
}
