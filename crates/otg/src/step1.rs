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

use crate::shape::{Run, Shape};
use crate::velocity::{append_velocity_change, Limits};
use lissom_math::Real;

/// The farthest-forward reach of one DoF at any duration, with the duration-independent
/// parts (the climb to `vmax` and the descent from it) computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reacher {
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    lim: Limits,
    bounds: Bounds,
    /// Minimum-time climb from `(v0, a0)` to `(vmax, 0)` (at most three pieces).
    head: Shape<4>,
    /// Minimum-time descent from `(vmax, 0)` to `(vf, af)`.
    tail: Shape<4>,
    cruise_from: Real,
    /// Displacement of head plus tail when the cruise profile is valid, else `None`.
    cruise_base: Option<Real>,
    /// The state the head ends in (`vmax` and 0 up to round-off) and the tail's duration:
    /// what a plateau of any length adds to the displacement, exactly as the shape runs.
    cruise_v: Real,
    cruise_a: Real,
    tail_s: Real,
}

impl Reacher {
    /// Precompute for the problem `(v0, a0) -> (vf, af)` under `lim`.
    pub fn new(v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Self {
        let mut head = Shape::new();
        let mut tail = Shape::new();
        let ok = append_velocity_change(&mut head, v0, a0, lim.vmax, 0.0, lim)
            && append_velocity_change(&mut tail, lim.vmax, 0.0, vf, af, lim);
        let (mut cruise_v, mut cruise_a) = (lim.vmax, 0.0);
        let (cruise_from, cruise_base) = if ok {
            // The cruise profile's validity does not depend on its plateau length; its reach
            // grows by vmax per second of plateau. With no plateau it is the head run on into
            // the tail.
            let h = head.run(v0, a0);
            (cruise_v, cruise_a) = (h.v, h.a);
            let t = tail.run(h.v, h.a);
            let joined = Run {
                p: h.p + t.p,
                v: t.v,
                a: t.a,
                v_lo: h.v_lo.min(t.v_lo),
                v_hi: h.v_hi.max(t.v_hi),
                a_lo: h.a_lo.min(t.a_lo),
                a_hi: h.a_hi.max(t.a_hi),
            };
            (head.duration() + tail.duration(), accept_run(&joined, vf, af, &Bounds::new(v0, vf, lim)))
        } else {
            (Real::INFINITY, None)
        };
        let bounds = Bounds::new(v0, vf, lim);
        let tail_s = tail.duration();
        Self {
            v0,
            a0,
            vf,
            af,
            lim: *lim,
            bounds,
            head,
            tail,
            cruise_from,
            cruise_base,
            cruise_v,
            cruise_a,
            tail_s,
        }
    }

    /// From this duration on, the farthest profile cruises at `vmax` and its reach grows
    /// linearly with slope `vmax`.
    pub fn cruise_from(&self) -> Real {
        self.cruise_from
    }

    /// The duration at which the cruise line (the reach past [`Reacher::cruise_from`],
    /// extended linearly below it) reaches `goal`; 0 when there is no valid cruise.
    pub fn cruise_line_at(&self, goal: Real) -> Real {
        match self.cruise_base {
            Some(base) if self.lim.vmax > 0.0 => self.cruise_from + (goal - base) / self.lim.vmax,
            _ => 0.0,
        }
    }

    /// The farthest-forward profile of duration `t`: `(displacement, shape)`, or `None` when
    /// no profile of that duration arrives in the target state.
    pub fn farthest(&self, t: Real) -> Option<(Real, Shape)> {
        let mut shape = Shape::new();
        self.solve::<true>(t, &mut shape).map(|p| (p, shape))
    }

    /// [`Reacher::farthest`] writing the shape into `shape` (left unspecified on `None`).
    pub fn farthest_into(&self, t: Real, shape: &mut Shape) -> Option<Real> {
        self.solve::<true>(t, shape)
    }

    /// Only the displacement of [`Reacher::farthest`] (the scan needs no shapes).
    pub fn farthest_value(&self, t: Real) -> Option<Real> {
        let mut unused = Shape::new();
        self.solve::<false>(t, &mut unused)
    }

    #[inline(always)]
    fn solve<const KEEP: bool>(&self, t: Real, out: &mut Shape) -> Option<Real> {
        let (v0, a0, vf, af, lim) = (self.v0, self.a0, self.vf, self.af, &self.lim);
        // A zero duration reaches only the start, and only when it is the target state.
        if t <= 0.0 {
            return (t == 0.0 && v0 == vf && a0 == af).then(|| {
                if KEEP {
                    *out = Shape::new();
                }
                0.0
            });
        }
        let check = |s: Shape, out: &mut Shape| {
            let p = accept(&s, t, v0, a0, vf, af, &self.bounds)?;
            if KEEP {
                *out = s;
            }
            Some(p)
        };
        // When the cruise at vmax fits it is the farthest; when the three free ramps keep every
        // limit, no limit is active and that answer is final. Otherwise the
        // acceleration-limited variants compete.
        if t >= self.cruise_from {
            let base = self.cruise_base?;
            // The plateau of length `rest` at the head's end state, and the tail shifted by
            // the velocity it gained there (`cruise_a` is round-off, but over long plateaus it
            // adds up): the displacement the shape runs, without running it.
            let rest = t - self.cruise_from;
            let p = base + rest * (self.cruise_v + self.cruise_a * (0.5 * rest + self.tail_s));
            if KEEP {
                *out = self.cruise(t)?;
            }
            return Some(p);
        }
        let j = lim.jerk;
        // Which acceleration limits the free three-ramp profile breaks tells which plateaus the
        // farthest profile has; try that variant first and the others only if it fails.
        let mut order: [Case; 3] = [three_ramps_hold_max, three_ramps_hold_min, three_ramps_hold_both];
        if let Some((r, ap, am)) = three_ramps(t, v0, a0, vf, af, lim) {
            if let Some(p) = r.value(v0, a0, vf, af, j, &self.bounds) {
                if KEEP {
                    *out = r.shape(j);
                }
                return Some(p);
            }
            let (over, under) = (ap > lim.amax, am < lim.amin);
            if over && under {
                order = [three_ramps_hold_both, three_ramps_hold_max, three_ramps_hold_min];
            } else if under {
                order = [three_ramps_hold_min, three_ramps_hold_both, three_ramps_hold_max];
            } else if over {
                order = [three_ramps_hold_max, three_ramps_hold_both, three_ramps_hold_min];
            }
        }
        let mut best: Option<Real> = None;
        for case in order {
            if let Some(r) = case(t, v0, a0, vf, af, lim) {
                if let Some(p) = r.value(v0, a0, vf, af, j, &self.bounds) {
                    if best.is_none_or(|bp| p > bp) {
                        best = Some(p);
                        if KEEP {
                            *out = r.shape(j);
                        }
                    }
                    // Plateau variants are exclusive away from their common boundaries.
                    break;
                }
            }
        }
        // Just below `cruise_from` round-off can defeat the ramp cases; the cruise with a
        // zero-length plateau is the same profile.
        best.or_else(|| self.cruise(t).and_then(|s| check(s, out)))
    }

    /// Accelerate to `vmax`, cruise, decelerate to `(vf, af)`.
    fn cruise(&self, t: Real) -> Option<Shape> {
        let rest = time(t - self.cruise_from, t)?;
        let mut s = Shape::new();
        (s.extend(&self.head) && s.push(rest, 0.0) && s.extend(&self.tail)).then_some(s)
    }
}

type Case = fn(Real, Real, Real, Real, Real, &Limits) -> Option<Ramps>;

/// Check a candidate: right duration, right end state, limits held. Returns its displacement.
#[inline(always)]
fn accept(s: &Shape, t: Real, v0: Real, a0: Real, vf: Real, af: Real, b: &Bounds) -> Option<Real> {
    let ok_t = (s.duration() - t).abs() <= 1e-12 * (1.0 + t);
    accept_run(&s.run(v0, a0), vf, af, b).filter(|_| ok_t)
}

/// The end-state and limit part of [`accept`], on a profile already run.
#[inline(always)]
fn accept_run(r: &Run, vf: Real, af: Real, b: &Bounds) -> Option<Real> {
    let ok_v = (r.v - vf).abs() <= b.v_end && r.v_hi <= b.v_hi && r.v_lo >= b.v_lo;
    let ok_a = (r.a - af).abs() <= b.a_end && r.a_hi <= b.a_hi && r.a_lo >= b.a_lo;
    (ok_v && ok_a).then_some(r.p)
}

/// What a candidate profile must keep, with the round-off allowed: the limits (1e-12 of the
/// problem's scale) and the end state (1e-9). Fixed per problem, so computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Bounds {
    v_hi: Real,
    v_lo: Real,
    a_hi: Real,
    a_lo: Real,
    v_end: Real,
    a_end: Real,
}

impl Bounds {
    fn new(v0: Real, vf: Real, lim: &Limits) -> Self {
        let vs = 1.0 + v0.abs().max(vf.abs()).max(lim.vmax.abs()).max(lim.vmin.abs());
        let as_ = 1.0 + lim.amax.max(-lim.amin);
        Self {
            v_hi: lim.vmax + 1e-12 * vs,
            v_lo: lim.vmin - 1e-12 * vs,
            a_hi: lim.amax + 1e-12 * as_,
            a_lo: lim.amin - 1e-12 * as_,
            v_end: 1e-9 * vs,
            a_end: 1e-9 * as_,
        }
    }
}

/// Small negative times from round-off are zero; clearly negative ones reject the case.
/// States sampled from a trajectory carry its integration round-off, which near a profile's
/// edge (a piece of zero length) shows up as piece times of about -1e-13; the end-state check
/// in [`Ramps::value`] still bounds what the snapping costs. The allowance is relative to the
/// duration, so that very short profiles keep their exact length.
#[inline]
fn time(x: Real, scale: Real) -> Option<Real> {
    if x >= 0.0 {
        Some(x)
    } else if x >= -(1e-15 + 1e-11 * scale.abs()) {
        Some(0.0)
    } else {
        None
    }
}

/// The three-ramp family: jerk `+j` for `t1`, hold for `h1`, `-j` for `t2`, hold for `h2`,
/// `+j` for `t3`. Every non-cruise farthest profile is one of these.
#[derive(Clone, Copy, Debug)]
struct Ramps {
    t1: Real,
    h1: Real,
    t2: Real,
    h2: Real,
    t3: Real,
}

impl Ramps {
    /// Displacement, if the pieces keep the velocity and acceleration limits and arrive at
    /// `(vf, af)`. Closed-form integration of the five pieces, tracking the velocity peak
    /// (where the falling ramp crosses a = 0) and valleys (where a rising ramp does).
    #[inline(always)]
    fn value(&self, v0: Real, a0: Real, vf: Real, af: Real, j: Real, b: &Bounds) -> Option<Real> {
        let (mut p, mut v, mut a) = (0.0, v0, a0);
        let (mut v_lo, mut v_hi) = (v0.min(vf), v0.max(vf));
        // A ramp with jerk `jj` over `tt`, noting the interior velocity extremum.
        let mut ramp = |tt: Real, jj: Real, p: &mut Real, v: &mut Real, a: &mut Real| {
            let tz = -*a / jj;
            if tz > 0.0 && tz < tt {
                let vz = *v + tz * (*a + tz * jj / 2.0);
                v_lo = v_lo.min(vz);
                v_hi = v_hi.max(vz);
            }
            *p += tt * (*v + tt * (*a / 2.0 + tt * jj / 6.0));
            *v += tt * (*a + tt * jj / 2.0);
            *a += tt * jj;
        };
        ramp(self.t1, j, &mut p, &mut v, &mut a);
        let a_peak = a;
        p += self.h1 * (v + self.h1 * a / 2.0);
        v += self.h1 * a;
        let v_after_hold = v;
        ramp(self.t2, -j, &mut p, &mut v, &mut a);
        let a_valley = a;
        p += self.h2 * (v + self.h2 * a / 2.0);
        v += self.h2 * a;
        let v_knots = [v_after_hold, v];
        ramp(self.t3, j, &mut p, &mut v, &mut a);
        for vk in v_knots {
            v_lo = v_lo.min(vk);
            v_hi = v_hi.max(vk);
        }
        let ok = v_hi <= b.v_hi
            && v_lo >= b.v_lo
            && a_peak <= b.a_hi
            && a_valley >= b.a_lo
            && (v - vf).abs() <= b.v_end
            && (a - af).abs() <= b.a_end;
        ok.then_some(p)
    }

    fn shape(&self, j: Real) -> Shape {
        let mut s = Shape::new();
        for (t, jj) in [(self.t1, j), (self.h1, 0.0), (self.t2, -j), (self.h2, 0.0), (self.t3, j)] {
            s.push(t, jj);
        }
        s
    }
}

/// Ramps `+j, -j, +j` through a peak `ap` and a valley `am`, no plateau.
#[inline(always)]
fn three_ramps(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<(Ramps, Real, Real)> {
    let j = lim.jerk;
    // Duration fixes ap - am = w; the velocity change fixes ap^2 - am^2 = k.
    let w = (j * t + a0 - af) / 2.0;
    // At the shortest possible duration with af above a0 the profile is the direct ramp
    // (w = 0 up to round-off, where k / w below would be noise).
    if w.abs() <= 1e-12 * (1.0 + a0.abs() + af.abs()) {
        // A duration at (or, for a start carrying round-off such as a0 = 1e-17, barely above)
        // the direct ramp from a0 to af, where k / w below would be noise: the ramp towards
        // af, with what time is left split between pushing forward and coming back. The
        // velocity change is of the order j t^2, far below what the end-state check resolves.
        let d = (af - a0) / j;
        let t1 = time(0.5 * (t + d), t)?;
        let t2 = time(0.5 * (t - d), t)?;
        let ramps = Ramps { t1, h1: 0.0, t2, h2: 0.0, t3: 0.0 };
        return Some((ramps, a0 + j * t1, af));
    }
    if !(w > 0.0) {
        return None;
    }
    let k = j * (vf - v0) + (a0 * a0 - af * af) / 2.0;
    let ap = (w + k / w) / 2.0;
    let am = (k / w - w) / 2.0;
    let ramps =
        Ramps { t1: time((ap - a0) / j, t)?, h1: 0.0, t2: w / j, h2: 0.0, t3: time((af - am) / j, t)? };
    Some((ramps, ap, am))
}

/// Like [`three_ramps`] with a plateau at `amax` after the first ramp.
#[inline(always)]
fn three_ramps_hold_max(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<Ramps> {
    let (j, amax) = (lim.jerk, lim.amax);
    let c = j * (vf - v0) - (amax * amax - a0 * a0) / 2.0 - amax * j * t + amax * (2.0 * amax - a0 + af)
        - (amax * amax + af * af) / 2.0;
    let disc = amax * amax - c;
    if disc < 0.0 {
        return None;
    }
    let am = amax - disc.sqrt();
    Some(Ramps {
        t1: time((amax - a0) / j, t)?,
        h1: time(t - (2.0 * amax - a0 + af - 2.0 * am) / j, t)?,
        t2: time((amax - am) / j, t)?,
        h2: 0.0,
        t3: time((af - am) / j, t)?,
    })
}

/// Like [`three_ramps`] with a plateau at `amin` after the second ramp.
#[inline(always)]
fn three_ramps_hold_min(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<Ramps> {
    let (j, amin) = (lim.jerk, lim.amin);
    let c = amin * j * t + amin * (a0 + 2.0 * amin - af)
        - (a0 * a0 + 2.0 * amin * amin - af * af) / 2.0
        - j * (vf - v0);
    let disc = amin * amin - c;
    if disc < 0.0 {
        return None;
    }
    let ap = amin + disc.sqrt();
    Some(Ramps {
        t1: time((ap - a0) / j, t)?,
        h1: 0.0,
        t2: time((ap - amin) / j, t)?,
        h2: time(t - (2.0 * ap - a0 - 2.0 * amin + af) / j, t)?,
        t3: time((af - amin) / j, t)?,
    })
}

/// Three ramps with plateaus at both `amax` and `amin`.
#[inline(always)]
fn three_ramps_hold_both(t: Real, v0: Real, a0: Real, vf: Real, af: Real, lim: &Limits) -> Option<Ramps> {
    let (j, amax, amin) = (lim.jerk, lim.amax, lim.amin);
    let t1 = time((amax - a0) / j, t)?;
    let t2 = (amax - amin) / j;
    let t3 = time((af - amin) / j, t)?;
    let holds = t - t1 - t2 - t3;
    let dv_ramps = (amax * amax - a0 * a0) / (2.0 * j)
        + (amax * amax - amin * amin) / (2.0 * j)
        + (af * af - amin * amin) / (2.0 * j);
    let rest = vf - v0 - dv_ramps;
    let h1 = time((rest - amin * holds) / (amax - amin), t)?;
    Some(Ramps { t1, h1, t2, h2: time(holds - h1, t)?, t3 })
}
