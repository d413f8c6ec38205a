//! The farthest a DoF can travel in exactly a given time.
//!
//! For a fixed duration `T`, the set of final positions reachable from `(v0, a0)` that arrive
//! with `(vf, af)` while keeping every limit is an interval: the dynamics are linear in the
//! jerk and the limits are convex, so the reachable set is convex. Its upper end is reached
//! by the "push forward" profile: ramp up, maybe hold `amax`, ramp down, maybe hold `amin`,
//! ramp up into `af` (three ramps), or, when time allows, accelerate to `vmax`, cruise and
//! decelerate. This file evaluates that upper end in closed form; the lower end is the same
//! computation on the mirrored problem.
//!
//! Every case fixes the free accelerations from two linear-in-time conditions (the duration
//! and the velocity change), which reduces to at most a quadratic.

use crate::shape::Shape;
use crate::velocity::{append_velocity_change, Limits};
use lissom_math::Real;

/// The farthest-forward profile of duration `t` from `(v0, a0)` to `(vf, af)`:
/// `(displacement, shape)`, or `None` when no profile of that duration arrives in that state.
pub fn farthest(
    t: Real,
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: &Limits,
) -> Option<(Real, Shape)> {
    let mut best: Option<(Real, Shape)> = None;
    let mut consider = |shape: Option<Shape>| {
        if let Some(s) = shape {
            if let Some(p) = accept(&s, t, v0, a0, vf, af, lim) {
                if best.as_ref().is_none_or(|(bp, _)| p > *bp) {
                    best = Some((p, s));
                }
            }
        }
    };
    consider(cruise(t, v0, a0, vf, af, lim));
    consider(three_ramps(t, v0, a0, vf, af, lim));
    consider(three_ramps_hold_max(t, v0, a0, vf, af, lim));
    consider(three_ramps_hold_min(t, v0, a0, vf, af, lim));
    consider(three_ramps_hold_both(t, v0, a0, vf, af, lim));
    best
}

/// Check a candidate: right duration, right end state, limits held. Returns its displacement.
fn accept(
    s: &Shape,
    t: Real,
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: &Limits,
) -> Option<Real> {
    let r = s.run(v0, a0);
    let vs = 1.0
        + v0.abs()
            .max(vf.abs())
            .max(lim.vmax.abs())
            .max(lim.vmin.abs());
    let as_ = 1.0 + lim.amax.max(-lim.amin);
    let ok_t = (s.duration() - t).abs() <= 1e-12 * (1.0 + t);
    let ok_v = (r.v - vf).abs() <= 1e-9 * vs
        && r.v_hi <= lim.vmax + 1e-12 * vs
        && r.v_lo >= lim.vmin - 1e-12 * vs;
    let ok_a = (r.a - af).abs() <= 1e-9 * as_
        && r.a_hi <= lim.amax + 1e-12 * as_
        && r.a_lo >= lim.amin - 1e-12 * as_;
    (ok_t && ok_v && ok_a).then_some(r.p)
}

/// Small negative times from round-off are zero; clearly negative ones reject the case.
#[inline]
fn time(x: Real, scale: Real) -> Option<Real> {
    if x >= 0.0 {
        Some(x)
    } else if x >= -1e-13 * (1.0 + scale) {
        Some(0.0)
    } else {
        None
    }
}

/// Accelerate to `vmax`, cruise, decelerate to `(vf, af)`.
fn cruise(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<Shape> {
    let mut head = Shape::new();
    let mut tail = Shape::new();
    if !(append_velocity_change(&mut head, v0, a0, lim.vmax, 0.0, lim)
        && append_velocity_change(&mut tail, lim.vmax, 0.0, vf, af, lim))
    {
        return None;
    }
    let rest = time(t - head.duration() - tail.duration(), t)?;
    let mut s = head;
    (s.push(rest, 0.0) && s.extend(&tail)).then_some(s)
}

/// Ramps `+j, -j, +j` through a peak `ap` and a valley `am`, no plateau.
fn three_ramps(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<Shape> {
    let j = lim.jerk;
    // Duration fixes ap - am = w; the velocity change fixes ap^2 - am^2 = k.
    let w = (j * t + a0 - af) / 2.0;
    if !(w > 0.0) {
        return None;
    }
    let k = j * (vf - v0) + (a0 * a0 - af * af) / 2.0;
    let ap = (w + k / w) / 2.0;
    let am = (k / w - w) / 2.0;
    let mut s = Shape::new();
    let ok = s.push(time((ap - a0) / j, t)?, j)
        && s.push(w / j, -j)
        && s.push(time((af - am) / j, t)?, j);
    ok.then_some(s)
}

/// Like [`three_ramps`] with a plateau at `amax` after the first ramp.
fn three_ramps_hold_max(
    t: Real,
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: &Limits,
) -> Option<Shape> {
    let (j, amax) = (lim.jerk, lim.amax);
    let c = j * (vf - v0) - (amax * amax - a0 * a0) / 2.0 - amax * j * t
        + amax * (2.0 * amax - a0 + af)
        - (amax * amax + af * af) / 2.0;
    let disc = amax * amax - c;
    if disc < 0.0 {
        return None;
    }
    let am = amax - disc.sqrt();
    let hold = time(t - (2.0 * amax - a0 + af - 2.0 * am) / j, t)?;
    let mut s = Shape::new();
    let ok = s.push(time((amax - a0) / j, t)?, j)
        && s.push(hold, 0.0)
        && s.push(time((amax - am) / j, t)?, -j)
        && s.push(time((af - am) / j, t)?, j);
    ok.then_some(s)
}

/// Like [`three_ramps`] with a plateau at `amin` after the second ramp.
fn three_ramps_hold_min(
    t: Real,
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: &Limits,
) -> Option<Shape> {
    let (j, amin) = (lim.jerk, lim.amin);
    let c = amin * j * t + amin * (a0 + 2.0 * amin - af)
        - (a0 * a0 + 2.0 * amin * amin - af * af) / 2.0
        - j * (vf - v0);
    let disc = amin * amin - c;
    if disc < 0.0 {
        return None;
    }
    let ap = amin + disc.sqrt();
    let hold = time(t - (2.0 * ap - a0 - 2.0 * amin + af) / j, t)?;
    let mut s = Shape::new();
    let ok = s.push(time((ap - a0) / j, t)?, j)
        && s.push(time((ap - amin) / j, t)?, -j)
        && s.push(hold, 0.0)
        && s.push(time((af - amin) / j, t)?, j);
    ok.then_some(s)
}

/// Three ramps with plateaus at both `amax` and `amin`.
fn three_ramps_hold_both(
    t: Real,
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: &Limits,
) -> Option<Shape> {
    let (j, amax, amin) = (lim.jerk, lim.amax, lim.amin);
    let t1 = time((amax - a0) / j, t)?;
    let t2 = (amax - amin) / j;
    let t3 = time((af - amin) / j, t)?;
    let holds = t - t1 - t2 - t3;
    let dv_ramps = (amax * amax - a0 * a0) / (2.0 * j)
        + (amax * amax - amin * amin) / (2.0 * j)
        + (af * af - amin * amin) / (2.0 * j);
    let rest = vf - v0 - dv_ramps;
    let hold_max = time((rest - amin * holds) / (amax - amin), t)?;
    let hold_min = time(holds - hold_max, t)?;
    let mut s = Shape::new();
    let ok = s.push(t1, j)
        && s.push(hold_max, 0.0)
        && s.push(t2, -j)
        && s.push(hold_min, 0.0)
        && s.push(t3, j);
    ok.then_some(s)
}
