//! Position limits: every DoF stays inside `[min_position, max_position]` at all times.
//!
//! [`crate::plan`] first plans without position limits. When every DoF's trajectory already
//! stays inside its limits (checked with the profile's exact position extrema, not samples),
//! that plan is the answer, unchanged to the bit: position limits cost nothing where they
//! are not active. Otherwise [`enforce`] replaces the profiles that leave their limits.
//!
//! **The construction through a rest state.** For a fixed duration `T` the jerk controls
//! that reach the target and keep the position inside form a convex set (the dynamics are
//! linear in the jerk and every limit is convex), but its extreme points are no longer the
//! closed-form shapes of `step1.rs`. Instead, a DoF that leaves its limits gets a profile in
//! three phases: (A) the time-optimal motion to rest at an intermediate position `p_s`,
//! (dwell) rest at `p_s`, (B) the time-optimal motion from rest at `p_s` to the target. Both
//! phases come from the existing per-DoF machinery (`block.rs`, `step2.rs`) and are checked
//! against the limits with their exact extrema; `p_s` is chosen inside the limits to
//! minimize `t_A + t_B` (a 9-point grid over the positions where the optimum can lie, the
//! limits and the natural stopping points of either phase, then a golden-section refinement
//! around the best valid point). The dwell makes the DoF's feasible durations a half-line
//! `[t_A + t_B, inf)`, so synchronizing it with other DoFs is trivial.
//!
//! **Synchronization.** Starting from the unconstrained synchronized duration `T*` (a lower
//! bound: the position limits only remove trajectories), each round replans the
//! unconstrained problem with `minimum_duration_s = T` and keeps, per synchronized DoF, the
//! unconstrained profile if it stays inside, else the rest-state construction if its
//! minimum fits in `T`. When some DoF fits neither, `T` moves up: twice to a probe between
//! `T` and the smallest duration at which every failing DoF's construction fits (longer
//! unconstrained profiles may stay inside again), then to that duration. DoFs that are not
//! synchronized get their own shortest duration the same way.
//!
//! **How close to optimal.** The result is the exact optimum when the unconstrained one
//! stays inside. Otherwise it is an upper bound on the shortest duration: the optimum
//! touches the limit with zero velocity but generally nonzero acceleration, where this
//! construction comes to rest; and between `T*` and the construction's minimum only two
//! probes are tried. `bench/runs/2026-12-14-otg-position-limits/summary.md` reports the
//! ratio to the unconstrained optimum from Ruckig on random problems.
//!
//! **Unavoidable crossings.** The hardest brake (`hardest_stop_up`: the acceleration driven
//! at full jerk to `amin`, held, and never below the boundary `-sqrt(2 j (v - vmin))` from
//! which the velocity limit can still be kept, then along that boundary to the turn) has, at
//! every instant, the smallest velocity and position of any motion that keeps the velocity
//! and acceleration limits, so if it passes a limit every such trajectory does. (A brake that
//! holds `amin` until the velocity is zero stops shorter, but only by leaving the velocity
//! limit afterwards when `amin^2 / 2j > -vmin`.) Such a DoF (or one already outside) gets
//! that brake as the start of phase A, then comes to rest inside and goes on as above;
//! [`crate::plan`] fills the trajectory and returns [`PlanError::PositionLimitUnavoidable`].
//!
//! **Fallback.** When the search over rest positions finds nothing, a second construction
//! is tried (`ViaProblem::fallback`): (A) a prefix of the hardest brake (25 lengths, from
//! none to all of it), then the acceleration back to zero, coming to rest at `p2`; (B) rest
//! to rest from `p2` to `p_s` (monotone, so it stays between two points inside); (C) from
//! rest at `p_s` to the target, either by the target's own velocity change or up to the
//! turning point of the time-reversed hardest brake and down that brake (8 rest positions
//! `p_s` each); or rest at `p2` straight to the target. Every candidate is checked with its
//! exact extrema; the shortest that stays inside wins. For a crossing DoF the hardest brake
//! turns with a strong deceleration, and unwinding it can carry the DoF past the *other*
//! limit; then a shorter prefix (braking less hard) is taken, which goes farther out on the
//! side it crosses anyway but never on the other: the longest prefix that keeps the other
//! limit (bisected to `2^-20` of a grid step) gives the least such excursion.
//!
//! **Both limits in play.** When neither the search nor the fallback finds a trajectory that
//! keeps the limits (or, for a crossing DoF, the other limit), and the hardest brake straight
//! to the target does not stay inside either, the fallback runs once more with both sides open
//! ([`least_excursion`]): every prefix of the hardest brake is allowed out on either side, and
//! the one with the smallest larger excursion wins (grid, then golden section on the prefix
//! length). That is the case of a state that stops short of either limit alone but whose
//! hardest brake turns it with a deceleration that swings it past the other, and of a crossing
//! DoF whose least swing back still crosses the other limit. [`crate::plan`] fills the
//! trajectory and returns [`PlanError::PositionLimitUnavoidable`] with `two_sided` set, the
//! limit passed farther and the farthest position reached. The closed form above proves only
//! the one-sided crossing; for these the proof is an offline linear program over the jerk,
//! which found no way to rest inside for any of the measured cases.
//!
//! **What it achieves** on the seeded random families of `crates/otg/tests/position_limits.rs`
//! (3000 each): every problem the test can certify feasible by an explicit trajectory of its
//! own (the current state and the target's time reversal each brought to rest inside) is
//! planned; 6 tight and 7 toward problems are two-sided crossings (before the open fallback,
//! they and one more ended with [`PlanError::PositionLimits`] and no trajectory; none does
//! now), each going out no farther than the better of two stops the test builds itself.
//! Unavoidable crossings go farther out than the hardest brake only where keeping the other
//! limit forces it (following the brake to its turn and braking hardest back crosses the other
//! limit: 89 of 1607), by at most 17 % of the brake's excursion (10.5 % but for one).
//!
//! **Targets.** A target inside the limits can still be unreachable: arriving at it (time
//! reversed: the velocity negated, the velocity limits swapped and negated; the hardest brake
//! again) or leaving it may have to cross a limit. `validate` rejects such targets
//! ([`InputError::TargetPositionLimitUnreachable`]). The arrival check assumes the approach
//! keeps the velocity limits, which every trajectory from a current state inside them does.

use crate::block::analyze_until;
use crate::brake::position_brake;
use crate::calculator::plan_unconstrained;
use crate::dof::DofProblem;
use crate::input::{DurationDiscretization, Input, Synchronization, MAX_DOFS};
use crate::profile::{Profile, MAX_SEGMENTS};
use crate::shape::{Shape, SHAPE_CAP};
use crate::step2::shape_at;
use crate::trajectory::Trajectory;
use crate::validate::{InputError, PlanError};
use crate::velocity::{append_velocity_change, Limits};
use lissom_math::Real;

/// Pieces in one phase: brake and hardest stop (up to 9) plus a time-optimal profile.
const PHASE_CAP: usize = 24;
type Phase = Shape<PHASE_CAP>;

/// Grid points over the range of intermediate positions.
const GRID: usize = 9;
/// Golden-section steps refining the best grid point (the bracket shrinks to 0.618^n).
const REFINE: usize = 16;
/// Prefixes of the hardest brake tried by the fallback.
const FALLBACK_STEPS: usize = 24;
/// Bisections of the fallback's longest prefix that keeps the other limit (crossing DoFs).
const PREFIX_BISECTIONS: usize = 20;
/// Rest states tried before the fallback's final approach through a turning point.
const APPROACH_STEPS: usize = 8;
/// Rounds of the synchronization search.
const ROUNDS: usize = 4 * MAX_DOFS + 8;
/// Probes between a failing duration and the duration at which every construction fits.
const PROBES: [Real; 2] = [0.25, 0.5];

/// Round-off allowed against a position limit of a DoF moving between `p0` and `pf`.
#[inline]
fn position_tol(p0: Real, pf: Real) -> Real {
    1e-12 * (1.0 + p0.abs().max(pf.abs()))
}

fn limits_of(input: &Input, i: usize) -> Limits {
    Limits {
        vmax: input.max_velocity[i],
        vmin: input.vmin(i),
        amax: input.max_acceleration[i],
        amin: input.amin(i),
        jerk: input.max_jerk[i],
    }
}

/// The hardest brake against upward motion from `(v0, a0)` that keeps the velocity limits:
/// at every instant the smallest acceleration from which the velocity can still be held at
/// or above `vmin` for ever after. That floor is `amin`, or, when it is higher, the boundary
/// `a = -sqrt(2 j (v - vmin))` (ramping such an acceleration to zero at full jerk ends exactly
/// at `vmin`). So: full jerk down to the floor (or up to `amin` from below it), hold `amin`
/// until the boundary, then full jerk up along the boundary until the velocity is zero; the
/// DoF turns there with `a = max(amin, -sqrt(-2 j vmin))`.
///
/// No motion that keeps the velocity limits has, at any instant, a smaller velocity, hence
/// none turns back lower: while the brake is at its floor a lower velocity would need a
/// lower acceleration somewhere before, which on the boundary part means leaving the states
/// from which `vmin` can be kept. (A brake that holds `amin` until the velocity is zero
/// ignores this and can stop short of where any valid motion can.) From a state already
/// beyond that boundary no motion keeps `vmin`; the brake then eases at full jerk, as the
/// velocity brake of `brake.rs` does. `None` when the state never moves upward under it.
fn hardest_stop_up(v0: Real, a0: Real, lim: &Limits) -> Option<Shape> {
    let (amin, vmin, j) = (lim.amin, lim.vmin, lim.jerk);
    let v_top = if a0 > 0.0 { v0 + a0 * a0 / (2.0 * j) } else { v0 };
    if !(v_top > 0.0) {
        return None;
    }
    let mut s = Shape::new();
    let (mut v, mut a) = (v0, a0);
    let advance = |v: &mut Real, a: &mut Real, t: Real, jerk: Real| {
        *v += t * (*a + jerk * t / 2.0);
        *a += jerk * t;
    };
    if a > amin {
        // v + a t - j t^2 / 2 = 0, the later root (where an upward excursion ends).
        let t_zero = (a + (a * a + 2.0 * j * v).max(0.0).sqrt()) / j;
        let t_ramp = (a - amin) / j;
        // Where the ramp meets the boundary: v(t) - vmin = a(t)^2 / 2j with a(t) < 0 gives
        // a(t) = -sqrt(a^2 / 2 + j (v - vmin)).
        let q = a * a / 2.0 + j * (v - vmin);
        let t_edge = if q >= 0.0 { ((a + q.sqrt()) / j).max(0.0) } else { Real::INFINITY };
        let t_down = t_ramp.min(t_edge);
        if t_zero <= t_down {
            s.push(t_zero, -j);
            return Some(s);
        }
        s.push(t_down, -j);
        advance(&mut v, &mut a, t_down, -j);
        if t_edge <= t_ramp {
            a = a.max(amin);
        } else {
            a = amin;
        }
    } else if a < amin {
        // Decelerating harder than the limit allows: ease back to it at full jerk.
        let t_ramp = (amin - a) / j;
        let disc = a * a - 2.0 * j * v;
        if disc >= 0.0 {
            let t_zero = (-a - disc.sqrt()) / j;
            if t_zero <= t_ramp {
                s.push(t_zero.max(0.0), j);
                return Some(s);
            }
        }
        s.push(t_ramp, j);
        advance(&mut v, &mut a, t_ramp, j);
        a = amin;
    }
    if !(v > 0.0 && a < 0.0) {
        return Some(s);
    }
    // Hold until the velocity is zero or the state reaches the boundary.
    let t_zero = v / -a;
    let t_hold = ((v - vmin - a * a / (2.0 * j)) / -a).max(0.0);
    if t_zero <= t_hold {
        s.push(t_zero, 0.0);
        return Some(s);
    }
    s.push(t_hold, 0.0);
    v += a * t_hold;
    // Along the boundary (or, beyond it, easing off): full jerk up until v = 0, the first
    // root of v + a t + j t^2 / 2.
    let t_zero = (-a - (a * a - 2.0 * j * v).max(0.0).sqrt()) / j;
    s.push(t_zero.max(0.0), j);
    Some(s)
}

/// The hardest brake against the motion towards `+1` (up) or `-1` (down), as pieces from
/// `(v, a)`, with the displacement at which it stops.
fn hardest_stop(v: Real, a: Real, lim: &Limits, dir: Real) -> Option<(Shape, Real)> {
    let s = if dir > 0.0 {
        hardest_stop_up(v, a, lim)?
    } else {
        hardest_stop_up(-v, -a, &lim.mirrored())?.scaled(-1.0)
    };
    let p = s.run(v, a).p;
    Some((s, p))
}

/// The limits of the time-reversed motion (`t -> -t`: velocity and jerk negated, the
/// acceleration unchanged), for braking backwards from a target state: how it must have
/// arrived.
fn reversed(lim: &Limits) -> Limits {
    Limits { vmax: -lim.vmin, vmin: -lim.vmax, ..*lim }
}

/// `validate`'s position-limit rules for one enabled DoF of a position-interface problem:
/// ordered limits, the target inside them, and a target that can be reached and left.
pub(crate) fn validate_dof(input: &Input, dof: usize) -> Result<(), InputError> {
    let (lo, hi) = input.position_limits(dof);
    if lo > hi {
        return Err(InputError::PositionLimitOrder { dof, min: lo, max: hi });
    }
    let pf = input.target_position[dof];
    if !(lo..=hi).contains(&pf) {
        let (field, value, min, max) = ("target_position", pf, lo, hi);
        return Err(InputError::TargetOutsideLimits { field, dof, value, min, max });
    }
    let (vf, af) = (input.target_velocity[dof], input.target_acceleration[dof]);
    let lim = limits_of(input, dof);
    let tol = position_tol(pf, pf);
    // Leaving: the hardest brake after the end. Arriving: time reversed (velocity negated,
    // the velocity limits swapped and negated, the acceleration limits unchanged), the
    // hardest brake before the end.
    for (v, a, lim) in [(vf, af, lim), (-vf, af, reversed(&lim))] {
        for (dir, limit) in [(1.0, hi), (-1.0, lo)] {
            if let Some((_, p)) = hardest_stop(v, a, &lim, dir) {
                if dir * (pf + p - limit) > tol {
                    let (position, velocity, acceleration) = (pf, vf, af);
                    return Err(InputError::TargetPositionLimitUnreachable {
                        dof,
                        position,
                        velocity,
                        acceleration,
                        limit,
                    });
                }
            }
        }
    }
    Ok(())
}

/// A DoF that cannot stay inside: the limit, how far the hardest brake reaches, and the
/// brake itself (empty when the DoF is outside and not moving further out).
#[derive(Clone, Copy)]
struct Crossing {
    limit: Real,
    reach: Real,
    brake: Shape,
}

fn unavoidable(input: &Input, i: usize) -> Option<Crossing> {
    let (p0, v0, a0) = (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
    let (lo, hi) = input.position_limits(i);
    let lim = limits_of(input, i);
    let tol = position_tol(p0, input.target_position[i]);
    for (dir, limit) in [(1.0, hi), (-1.0, lo)] {
        let stop = hardest_stop(v0, a0, &lim, dir);
        let stop_at = stop.map_or(p0, |(_, p)| p0 + p);
        let reach = if dir > 0.0 { stop_at.max(p0) } else { stop_at.min(p0) };
        if dir * (reach - limit) > tol {
            return Some(Crossing { limit, reach, brake: stop.map_or(Shape::new(), |(s, _)| s) });
        }
    }
    None
}

/// The last resort for a DoF for which no trajectory inside its limits was found: the
/// fallback construction with both sides open, going out as little as it can (the larger of
/// its excursions past either limit is minimized). This is the case of a DoF that stops short
/// of either limit alone, but whose hardest brake turns it with a deceleration that swings it
/// past the other limit; and of one that must cross a limit and whose least swing back still
/// crosses the other. Returns the construction with the crossing (the limit passed farther,
/// and the farthest position reached past it), or without when it stays inside after all.
fn least_excursion(input: &Input, i: usize, crossing: Option<&Crossing>) -> Option<(Via, Option<Crossing>)> {
    let (lo, hi) = input.position_limits(i);
    let start = (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
    let mut problem = ViaProblem::new(input, i, crossing);
    problem.open = true;
    let via = problem.fallback()?;
    let (min, _, max, _) = via_profile(start, &via, via.min_s)?.position_extrema();
    let c = if max - hi >= lo - min {
        Crossing { limit: hi, reach: max, brake: Shape::new() }
    } else {
        Crossing { limit: lo, reach: min, brake: Shape::new() }
    };
    let out = (max - hi).max(lo - min) > position_tol(start.0, input.target_position[i]);
    Some((via, out.then_some(c)))
}

/// Whether profile `prof` stays within `[lo, hi]` (round-off allowed).
fn within(prof: &Profile, lo: Real, hi: Real, tol: Real) -> bool {
    let (min, _, max, _) = prof.position_extrema();
    min >= lo - tol && max <= hi + tol
}

fn profile_of<const N: usize>(p: Real, v: Real, a: Real, s: &Shape<N>) -> Option<Profile> {
    let mut prof = Profile::start(p, v, a);
    s.pieces().all(|(t, j)| prof.push(t, j)).then_some(prof)
}

/// One DoF's rest-state construction: phase A (brake, then to rest), phase B (rest to
/// target), and its shortest duration (the dwell in between is free).
#[derive(Clone, Copy)]
struct Via {
    a: Phase,
    b: Phase,
    min_s: Real,
}

/// A way to begin phase A: nothing, or the hardest brake; and the state after it.
#[derive(Clone, Copy)]
struct Lead {
    brake: Shape,
    end: (Real, Real, Real),
}

/// What the search for a DoF's construction needs.
struct ViaProblem {
    lim: Limits,
    /// Where phase A starts.
    start: (Real, Real, Real),
    /// Phase A begins with one of these, then goes to rest time-optimally. The time-optimal
    /// motion to rest reaches farther than the hardest brake (it must also bring the
    /// acceleration to zero), so a DoF with a limit close ahead needs the brake first; a
    /// crossing DoF has only that one.
    leads: [Option<Lead>; 2],
    target: (Real, Real, Real),
    /// Range phase A must keep (wider than the limits on the side a crossing DoF crosses).
    a_range: (Real, Real),
    limits: (Real, Real),
    /// +1 / -1: the DoF crosses its upper / lower limit unavoidably; 0: it does not.
    crossing_dir: i8,
    /// Both sides open: phase A may leave either limit, and the fallback minimizes the larger
    /// excursion ([`least_excursion`]).
    open: bool,
    tol: Real,
    scale: Real,
}

impl ViaProblem {
    fn new(input: &Input, i: usize, crossing: Option<&Crossing>) -> Self {
        let start = (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
        let target = (input.target_position[i], input.target_velocity[i], input.target_acceleration[i]);
        let lim = limits_of(input, i);
        let (lo, hi) = input.position_limits(i);
        let tol = position_tol(start.0, target.0);
        let lead = |brake: Shape| {
            let r = brake.run(start.1, start.2);
            Lead { brake, end: (start.0 + r.p, r.v, r.a) }
        };
        let (leads, a_range) = match crossing {
            Some(c) => ([Some(lead(c.brake)), None], (lo.min(c.reach), hi.max(c.reach))),
            None => {
                let dir = if start.1 != 0.0 { start.1 } else { start.2 };
                let brake =
                    if dir != 0.0 { hardest_stop(start.1, start.2, &lim, dir).map(|b| b.0) } else { None };
                ([Some(lead(Shape::new())), brake.map(lead)], (lo, hi))
            }
        };
        let scale = start.0.abs() + target.0.abs();
        let crossing_dir = match crossing {
            Some(c) if c.limit == hi && c.reach >= hi => 1,
            Some(_) => -1,
            None => 0,
        };
        Self { lim, start, leads, target, a_range, limits: (lo, hi), crossing_dir, open: false, tol, scale }
    }

    /// Time-optimal from `(v, a)` to rest `pd` further, braking into the limits first.
    fn to_rest(&self, v: Real, a: Real, pd: Real) -> Option<Phase> {
        let brake = position_brake(v, a, &self.lim);
        let after = brake.run(v, a);
        let p = DofProblem::new(after.v, after.a, 0.0, 0.0, pd - after.p, self.lim, false)
            .with_goal_scale(self.scale + pd.abs());
        let f = analyze_until(&p, true)?;
        let main = shape_at(&p, f.t_min)?;
        let mut out = Phase::new();
        (out.extend(&brake) && out.extend(&main)).then_some(out)
    }

    /// Time-optimal from rest to the target, `pd` away.
    fn rest_to_target(&self, pd: Real) -> Option<Phase> {
        let (_, vf, af) = self.target;
        let p = DofProblem::new(0.0, 0.0, vf, af, pd, self.lim, false).with_goal_scale(self.scale + pd.abs());
        let f = analyze_until(&p, true)?;
        let main = shape_at(&p, f.t_min)?;
        let mut out = Phase::new();
        out.extend(&main).then_some(out)
    }

    /// The construction through rest at `p_s`, if both phases keep their ranges.
    fn through(&self, p_s: Real) -> Option<Via> {
        let b = self.rest_to_target(self.target.0 - p_s)?;
        let (lo, hi) = self.limits;
        if !within(&profile_of(p_s, 0.0, 0.0, &b)?, lo, hi, self.tol) {
            return None;
        }
        let (p0, v0, a0) = self.start;
        let mut best: Option<Via> = None;
        for lead in self.leads.iter().flatten() {
            let (p1, v1, a1) = lead.end;
            let Some(rest) = self.to_rest(v1, a1, p_s - p1) else { continue };
            let mut a = Phase::new();
            // Both phases and the dwell must fit one profile.
            if !(a.extend(&lead.brake) && a.extend(&rest))
                || a.pieces().count() + b.pieces().count() + 1 > MAX_SEGMENTS
            {
                continue;
            }
            let fits = profile_of(p0, v0, a0, &a)
                .is_some_and(|prof| within(&prof, self.a_range.0, self.a_range.1, self.tol));
            let min_s = a.duration() + b.duration();
            if fits && best.as_ref().is_none_or(|v| min_s < v.min_s) {
                best = Some(Via { a, b, min_s });
            }
        }
        best
    }

    /// Where each phase would like the rest state: phase A's natural stop, phase B's natural
    /// start (the target's velocity and acceleration brought to rest, position free).
    fn natural_rest(&self) -> (Real, Real) {
        let (p1, v1, a1) = self.leads.iter().flatten().next().map_or(self.start, |l| l.end);
        let brake = position_brake(v1, a1, &self.lim);
        let after = brake.run(v1, a1);
        let mut stop: Shape = Shape::new();
        let stop_at = if append_velocity_change(&mut stop, after.v, after.a, 0.0, 0.0, &self.lim) {
            p1 + after.p + stop.run(after.v, after.a).p
        } else {
            p1
        };
        let (pf, vf, af) = self.target;
        let mut go: Shape = Shape::new();
        let go_from = if append_velocity_change(&mut go, 0.0, 0.0, vf, af, &self.lim) {
            pf - go.run(0.0, 0.0).p
        } else {
            pf
        };
        (stop_at, go_from)
    }

    /// Time-optimal from rest to `(v, a)`, `pd` away.
    fn rest_to(&self, pd: Real, v: Real, a: Real) -> Option<Phase> {
        let p = DofProblem::new(0.0, 0.0, v, a, pd, self.lim, false).with_goal_scale(self.scale + pd.abs());
        let f = analyze_until(&p, true)?;
        let main = shape_at(&p, f.t_min)?;
        let mut out = Phase::new();
        out.extend(&main).then_some(out)
    }

    /// The fallback used when the search finds nothing (see the module documentation).
    fn fallback(&self) -> Option<Via> {
        let (_, v0, a0) = self.start;
        let (lo, hi) = self.limits;
        let (pf, vf, af) = self.target;
        // Final approaches from a rest state `p_s`: (p_s, pieces to the target).
        let mut approaches = [(0.0, Phase::new()); 1 + 2 * APPROACH_STEPS];
        let mut m = 0;
        let mut go: Shape = Shape::new();
        if append_velocity_change(&mut go, 0.0, 0.0, vf, af, &self.lim) {
            let p_r = pf - go.run(0.0, 0.0).p;
            if let Some(b) = self.rest_to(pf - p_r, vf, af) {
                approaches[m] = (p_r, b);
                m += 1;
            }
        }
        // Arrival through the turning point of the time-reversed hardest brake (the least
        // reach any arrival has, which `validate` checked inside): from rest at `p_s` up to
        // that turning point, then the brake played forwards.
        for dir in [1.0, -1.0] {
            let Some((rev, disp)) = hardest_stop(-vf, af, &reversed(&self.lim), dir) else { continue };
            let p_top = pf + disp;
            let a_top = rev.run(-vf, af).a;
            let mut fwd: Shape = Shape::new();
            let pieces: [(Real, Real); SHAPE_CAP] = {
                let mut arr = [(0.0, 0.0); SHAPE_CAP];
                for (k, pc) in rev.pieces().enumerate() {
                    arr[k] = pc;
                }
                arr
            };
            let count = rev.pieces().count();
            for k in (0..count).rev() {
                fwd.push(pieces[k].0, -pieces[k].1);
            }
            let edge = if dir > 0.0 { lo } else { hi };
            for k in 0..APPROACH_STEPS {
                let p_s = p_top + (edge - p_top) * (k + 1) as Real / APPROACH_STEPS as Real;
                let Some(rise) = self.rest_to(p_top - p_s, 0.0, a_top) else { continue };
                let mut b = Phase::new();
                if b.extend(&rise) && b.extend(&fwd) {
                    approaches[m] = (p_s, b);
                    m += 1;
                }
            }
        }
        let approaches = &approaches[..m];
        let dir = if v0 != 0.0 { v0 } else { a0 };
        let hardest = if dir != 0.0 { hardest_stop(v0, a0, &self.lim, dir).map(|b| b.0) } else { None };
        let hardest = hardest.unwrap_or_default();
        let tol = self.tol;
        let better = |c: &(Via, Real), best: &Option<(Via, Real)>| less_out(c, best, tol);
        let mut best: Option<(Via, Real)> = None;
        // Prefixes of the hardest brake, then the acceleration to zero: from the plain stop
        // (reaches farthest ahead, least behind) to the hardest (least ahead, most behind).
        let (mut first_fit, mut last_fit, mut best_k) = (None, None, 0);
        for k in 0..=FALLBACK_STEPS {
            let frac = k as Real / FALLBACK_STEPS as Real;
            if let Some(c) = self.prefix_candidate(&hardest, frac, approaches) {
                first_fit.get_or_insert(frac);
                last_fit = Some(frac);
                if better(&c, &best) {
                    best = Some(c);
                    best_k = k;
                }
            }
        }
        // Both sides open: the larger excursion is least somewhere between the prefixes;
        // golden section around the best one tried.
        if self.open && best.is_some() {
            let step = 1.0 / FALLBACK_STEPS as Real;
            let k = best_k as Real;
            golden_section(((k - 1.0) * step).max(0.0), ((k + 1.0) * step).min(1.0), |frac| {
                let c = self.prefix_candidate(&hardest, frac, approaches);
                let e = c.as_ref().map_or(Real::INFINITY, |c| c.1);
                if let Some(c) = c.filter(|c| less_out(c, &best, tol)) {
                    best = Some(c);
                }
                e
            });
        }
        // A crossing DoF goes least far out at an end of the prefixes that fit: the longest
        // one that still keeps the other limit (a longer brake turns harder and swings back
        // farther), or, crossing the limit behind it, the shortest that keeps the one ahead.
        // Bisect between each end found and the next prefix tried beyond it.
        if self.crossing_dir != 0 && !self.open {
            let step = 1.0 / FALLBACK_STEPS as Real;
            let ends = [
                last_fit.filter(|&f| f < 1.0).map(|f| (f, f + step)),
                first_fit.filter(|&f| f > 0.0).map(|f| (f, f - step)),
            ];
            for (mut fit, mut fail) in ends.into_iter().flatten() {
                for _ in 0..PREFIX_BISECTIONS {
                    let mid = 0.5 * (fit + fail);
                    match self.prefix_candidate(&hardest, mid, approaches) {
                        Some(c) => {
                            fit = mid;
                            if better(&c, &best) {
                                best = Some(c);
                            }
                        }
                        None => fail = mid,
                    }
                }
            }
        }
        best.map(|(via, _)| via)
    }

    /// The fallback's construction after the first `frac` of the hardest brake `hardest`:
    /// the acceleration back inside and to zero (rest at `p2`), then straight to the target or
    /// rest to rest to one of `approaches`. The shortest that stays inside (phase A in its
    /// range), with phase A's excursion on the side a crossing DoF crosses (0 otherwise; with
    /// both sides open, the larger excursion past either limit).
    fn prefix_candidate(
        &self,
        hardest: &Shape,
        frac: Real,
        approaches: &[(Real, Phase)],
    ) -> Option<(Via, Real)> {
        let (_, v0, a0) = self.start;
        let mut stop: Shape = Shape::new();
        let mut left = hardest.duration() * frac;
        for (t, j) in hardest.pieces() {
            let dt = t.min(left);
            stop.push(dt, j);
            left -= dt;
        }
        let r = stop.run(v0, a0);
        let brake = position_brake(r.v, r.a, &self.lim);
        let after = brake.run(r.v, r.a);
        let mut settle: Shape = Shape::new();
        if !append_velocity_change(&mut settle, after.v, after.a, 0.0, 0.0, &self.lim) {
            return None;
        }
        let mut phase_a = Phase::new();
        if !(phase_a.extend(&stop) && phase_a.extend(&brake) && phase_a.extend(&settle)) {
            return None;
        }
        self.after_rest(&phase_a, approaches)
    }

    /// The rest of a fallback construction whose phase A `a` ends at rest (see
    /// [`ViaProblem::prefix_candidate`]).
    fn after_rest(&self, a: &Phase, approaches: &[(Real, Phase)]) -> Option<(Via, Real)> {
        let (p0, v0, a0) = self.start;
        let (lo, hi) = self.limits;
        let (pf, vf, af) = self.target;
        let p2 = p0 + a.run(v0, a0).p;
        let prof_a = profile_of(p0, v0, a0, a)?;
        let (a_min, _, a_max, _) = prof_a.position_extrema();
        // A crossing DoF may have to brake less hard than the hardest brake (whose unwinding
        // could carry it past the other limit): then it goes farther out on the side it
        // crosses anyway, never on the other; the least excursion wins.
        let (r_lo, r_hi) = match self.crossing_dir {
            _ if self.open => (Real::NEG_INFINITY, Real::INFINITY),
            0 => self.a_range,
            d if d > 0 => (self.a_range.0, Real::INFINITY),
            _ => (Real::NEG_INFINITY, self.a_range.1),
        };
        let excursion = match self.crossing_dir {
            _ if self.open => (a_max - hi).max(lo - a_min).max(0.0),
            0 => 0.0,
            d if d > 0 => a_max,
            _ => -a_min,
        };
        // Rest at `p2` may be out on the side a crossing DoF crosses: the rest to rest back
        // inside is monotone and goes no farther.
        let a_fits = a_min >= r_lo - self.tol
            && a_max <= r_hi + self.tol
            && (r_lo - self.tol..=r_hi + self.tol).contains(&p2);
        if !a_fits {
            return None;
        }
        let direct = self.rest_to(pf - p2, vf, af).map(|b| (Phase::new(), b));
        let via_rest =
            approaches.iter().filter_map(|(p_s, b)| self.rest_to(p_s - p2, 0.0, 0.0).map(|r2r| (r2r, *b)));
        let mut best: Option<Via> = None;
        for (r2r, b) in direct.into_iter().chain(via_rest) {
            let mut a_all = *a;
            if !a_all.extend(&r2r) || a_all.pieces().count() + b.pieces().count() + 1 > MAX_SEGMENTS {
                continue;
            }
            let min_s = a_all.duration() + b.duration();
            if best.as_ref().is_some_and(|v| v.min_s <= min_s) {
                continue;
            }
            let via = Via { a: a_all, b, min_s };
            // Phase A, and the rest to rest after it, may use the wider range (a crossing
            // DoF); the approach to the target, the limits.
            let p_s = p2 + r2r.run(0.0, 0.0).p;
            let inside = profile_of(p2, 0.0, 0.0, &r2r)
                .is_some_and(|prof| within(&prof, r_lo, r_hi, self.tol))
                && profile_of(p_s, 0.0, 0.0, &b).is_some_and(|prof| within(&prof, lo, hi, self.tol))
                && via_profile(self.start, &via, min_s).is_some();
            if inside {
                best = Some(via);
            }
        }
        best.map(|via| (via, excursion))
    }

    /// The best construction: the search, or the fallback when it finds nothing.
    fn best(&self) -> Option<Via> {
        self.search().or_else(|| self.fallback())
    }

    /// The best construction over intermediate positions inside the limits.
    fn search(&self) -> Option<Via> {
        // Rest states a few goal tolerances inside the limits, so that the round-off with
        // which a phase hits its goal does not carry it past them.
        let margin = 4.0 * self.tol;
        let (lo, hi) = self.limits;
        let (lo, hi) = if hi - lo > 4.0 * margin { (lo + margin, hi - margin) } else { (lo, hi) };
        let clamp = |p: Real| if p.is_finite() { p.clamp(lo, hi) } else { self.target.0 };
        let (stop_at, go_from) = self.natural_rest();
        let lead_end = self.leads.iter().flatten().last().map_or(self.start.0, |l| l.end.0);
        let points = [clamp(stop_at), clamp(go_from), self.target.0, clamp(self.start.0), clamp(lead_end)];
        let r_lo = points.iter().copied().fold(Real::INFINITY, Real::min);
        let r_hi = points.iter().copied().fold(Real::NEG_INFINITY, Real::max);
        let mut cand = [0.0; GRID + 9];
        let mut m = 0;
        for k in 0..GRID {
            cand[m] = r_lo + (r_hi - r_lo) * k as Real / (GRID - 1) as Real;
            m += 1;
        }
        for p in points {
            cand[m] = p;
            m += 1;
        }
        // The limits and halfway to them: the best rest state can lie beyond the natural
        // range when the phases only stay inside from there.
        for (edge, inner) in [(lo, r_lo), (hi, r_hi)] {
            if edge.is_finite() {
                cand[m] = edge;
                cand[m + 1] = 0.5 * (edge + inner);
                m += 2;
            }
        }
        let cand = &mut cand[..m];
        cand.sort_unstable_by(Real::total_cmp);
        let cost = |p: Real| self.through(p).map_or(Real::INFINITY, |v| v.min_s);
        let mut best_k = None;
        let mut best_cost = Real::INFINITY;
        for (k, &p) in cand.iter().enumerate() {
            let c = cost(p);
            if c < best_cost {
                best_cost = c;
                best_k = Some(k);
            }
        }
        let k = best_k?;
        let mut best_p = cand[k];
        // Golden section on the bracket around the best grid point, keeping the best seen.
        golden_section(cand[k.saturating_sub(1)], cand[(k + 1).min(m - 1)], |x| {
            let f = cost(x);
            if f < best_cost {
                best_cost = f;
                best_p = x;
            }
            f
        });
        self.through(best_p)
    }
}

/// [`REFINE`] steps of golden-section search for a minimum of `f` on `[a, b]`; `f` records
/// what it needs of the points it is given (the best one seen).
fn golden_section(mut a: Real, mut b: Real, mut f: impl FnMut(Real) -> Real) {
    const G: Real = 0.618_033_988_749_894_8;
    let (mut x1, mut x2) = (b - G * (b - a), a + G * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..REFINE {
        if f1 <= f2 {
            (b, x2, f2) = (x2, x1, f1);
            x1 = b - G * (b - a);
            f1 = f(x1);
        } else {
            (a, x1, f1) = (x1, x2, f2);
            x2 = a + G * (b - a);
            f2 = f(x2);
        }
    }
}

/// Whether fallback candidate `c` (a construction and its excursion) beats `best`: less far
/// out, or as far (within `tol`) and shorter.
fn less_out(c: &(Via, Real), best: &Option<(Via, Real)>, tol: Real) -> bool {
    match best {
        None => true,
        Some((v, e)) => c.1 < e - tol || (c.1 <= e + tol && c.0.min_s < v.min_s),
    }
}

/// The profile of a construction lasting `t_s` (at least its minimum; the rest dwells).
fn via_profile(start: (Real, Real, Real), via: &Via, t_s: Real) -> Option<Profile> {
    let (p, v, a) = start;
    let mut prof = Profile::start(p, v, a);
    let dwell = (t_s - via.min_s).max(0.0);
    let ok = via.a.pieces().all(|(t, j)| prof.push(t, j))
        && prof.push(dwell, 0.0)
        && via.b.pieces().all(|(t, j)| prof.push(t, j));
    ok.then_some(prof)
}

/// The time from which on `prof` stays inside `limits`: the last return through a limit,
/// found by bisection in the last segment that is outside somewhere.
fn back_inside_s(prof: &Profile, limits: (Real, Real), tol: Real) -> Real {
    let (lo, hi) = limits;
    let outside = |p: Real| p > hi + tol || p < lo - tol;
    let mut t_end = prof.duration();
    for k in (0..prof.len()).rev() {
        let (dt, _) = prof.segment(k);
        let t0 = t_end - dt;
        // A segment is outside somewhere iff its start, end or interior extremum is.
        let mut seg = Profile::start(prof.knot(k).0, prof.knot(k).1, prof.knot(k).2);
        seg.push(dt, prof.segment(k).1);
        let (min, t_min, max, t_max) = seg.position_extrema();
        let t_out = if max > hi + tol {
            Some(t_max)
        } else if min < lo - tol {
            Some(t_min)
        } else {
            None
        };
        if let Some(t_out) = t_out {
            // Outside at t0 + t_out, inside at the end of the segment (or later segments
            // would have been found first): bisect for the boundary.
            let (mut a, mut b) = (t0 + t_out, t_end);
            for _ in 0..60 {
                let m = 0.5 * (a + b);
                if outside(prof.at(m).0) {
                    a = m;
                } else {
                    b = m;
                }
            }
            return b;
        }
        t_end = t0;
    }
    0.0
}

/// The hardest brake, then straight to the target (no rest): for a DoF whose limit is close
/// ahead, when the target lies behind the point where the brake turns it round. Feasible
/// durations are checked one at a time (they need not form a half-line).
#[derive(Clone, Copy)]
struct Direct {
    pre: Phase,
    pre_s: Real,
    problem: DofProblem,
    t_min: Real,
}

impl Direct {
    fn new(input: &Input, i: usize) -> Option<Self> {
        let (p0, v0, a0) =
            (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
        let dir = if v0 != 0.0 { v0 } else { a0 };
        if dir == 0.0 {
            return None;
        }
        let lim = limits_of(input, i);
        let (stop, _) = hardest_stop(v0, a0, &lim, dir)?;
        let r = stop.run(v0, a0);
        let brake = position_brake(r.v, r.a, &lim);
        let after = brake.run(r.v, r.a);
        let mut pre = Phase::new();
        if !(pre.extend(&stop) && pre.extend(&brake)) {
            return None;
        }
        let (pf, vf, af) = (input.target_position[i], input.target_velocity[i], input.target_acceleration[i]);
        let problem = DofProblem::new(after.v, after.a, vf, af, pf - (p0 + r.p + after.p), lim, false)
            .with_goal_scale(p0.abs() + pf.abs());
        let t_min = analyze_until(&problem, true)?.t_min;
        Some(Self { pre, pre_s: pre.duration(), problem, t_min })
    }

    /// The profile of total duration `t_s`, if one exists and stays inside.
    fn at(&self, start: (Real, Real, Real), t_s: Real, d: &DofState) -> Option<Profile> {
        let t_main = (t_s - self.pre_s).max(self.t_min);
        if t_main > t_s - self.pre_s + 1e-12 * (1.0 + t_s) {
            return None;
        }
        let main = shape_at(&self.problem, t_main)?;
        let mut prof = Profile::start(start.0, start.1, start.2);
        let ok =
            self.pre.pieces().all(|(t, j)| prof.push(t, j)) && main.pieces().all(|(t, j)| prof.push(t, j));
        (ok && within(&prof, d.limits.0, d.limits.1, d.tol)).then_some(prof)
    }
}

/// Per-DoF state of [`enforce`].
#[derive(Clone, Copy)]
struct DofState {
    crossing: Option<Crossing>,
    /// Both limits are in play ([`least_excursion`]): found only when no construction keeps
    /// them (or, crossing, the other one).
    two_sided: bool,
    /// `None`: not computed yet; `Some(None)`: no construction found.
    via: Option<Option<Via>>,
    direct: Option<Option<Direct>>,
    tol: Real,
    limits: (Real, Real),
}

impl DofState {
    fn via(&mut self, input: &Input, i: usize) -> Option<Via> {
        if let Some(via) = self.via {
            return via;
        }
        let crossing = self.crossing;
        let mut via = ViaProblem::new(input, i, crossing.as_ref()).best();
        // Nothing found that stays inside (or, crossing, that keeps the other limit), not even
        // the hardest brake straight to the target at its own minimum: go out as little as
        // possible, and say so.
        if via.is_none() && self.direct_min(input, i).is_infinite() {
            if let Some((found, c)) = least_excursion(input, i, crossing.as_ref()) {
                via = Some(found);
                if c.is_some() {
                    self.crossing = c;
                    self.two_sided = true;
                    self.direct = Some(None);
                }
            }
        }
        self.via = Some(via);
        via
    }

    fn direct(&mut self, input: &Input, i: usize) -> Option<Direct> {
        if self.crossing.is_some() {
            return None;
        }
        *self.direct.get_or_insert_with(|| Direct::new(input, i))
    }

    /// The hardest brake and straight to the target, lasting `t_s`, if it stays inside.
    fn direct_at(&mut self, input: &Input, i: usize, t_s: Real) -> Option<Profile> {
        let direct = self.direct(input, i)?;
        let start = (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
        direct.at(start, t_s, self)
    }

    /// The shortest duration at which the direct profile stays inside (infinite if not
    /// at its own minimum).
    fn direct_min(&mut self, input: &Input, i: usize) -> Real {
        match self.direct(input, i) {
            Some(d) if self.direct_at(input, i, d.pre_s + d.t_min).is_some() => d.pre_s + d.t_min,
            _ => Real::INFINITY,
        }
    }

    /// The unconstrained profile may be kept: no unavoidable crossing and inside.
    fn keeps(&self, prof: &Profile) -> bool {
        self.crossing.is_none() && within(prof, self.limits.0, self.limits.1, self.tol)
    }
}

/// Make the unconstrained plan in `trajectory` keep the position limits of `input` (see the
/// module documentation). Leaves it untouched when it already does.
pub(crate) fn enforce(input: &Input, trajectory: &mut Trajectory) -> Result<(), PlanError> {
    let n = input.dofs;
    let mut dofs: [Option<DofState>; MAX_DOFS] = [None; MAX_DOFS];
    let mut all_inside = true;
    for i in 0..n {
        if !input.enabled[i] {
            continue;
        }
        let d = DofState {
            crossing: unavoidable(input, i),
            two_sided: false,
            via: None,
            direct: None,
            tol: position_tol(input.current_position[i], input.target_position[i]),
            limits: input.position_limits(i),
        };
        all_inside &= d.keeps(&trajectory.profiles[i]);
        dofs[i] = Some(d);
    }
    if all_inside {
        return Ok(());
    }
    let start =
        |i: usize| (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
    let minimum = input.minimum_duration_s.unwrap_or(0.0);
    let round = |t: Real| match input.duration_discretization {
        DurationDiscretization::Continuous => t,
        DurationDiscretization::Discrete => {
            let c = input.cycle_s;
            (t / c - 1e-9).ceil().max(0.0) * c
        }
    };
    let synchronized = |i: usize| match input.synchronization {
        Synchronization::None => false,
        Synchronization::TimeIfNecessary => {
            !(input.target_velocity[i] == 0.0 && input.target_acceleration[i] == 0.0)
        }
        Synchronization::Time | Synchronization::Phase => true,
    };
    let unconstrained = *trajectory;
    let mut result = unconstrained;

    // DoFs on their own: their unconstrained profile, or the construction at its minimum.
    for i in 0..n {
        let Some(d) = &mut dofs[i] else { continue };
        if synchronized(i) || d.keeps(&unconstrained.profiles[i]) {
            continue;
        }
        let t_direct = round(d.direct_min(input, i).max(minimum));
        let via = d.via(input, i);
        let t_via = via.map_or(Real::INFINITY, |v| round(v.min_s.max(minimum)));
        let direct = if t_direct <= t_via { d.direct_at(input, i, t_direct) } else { None };
        result.profiles[i] = match (direct, via) {
            (Some(prof), _) => Some(prof),
            (None, Some(via)) => via_profile(start(i), &via, t_via),
            (None, None) => None,
        }
        .ok_or(PlanError::PositionLimits { dof: i })?;
    }

    // The synchronized DoFs: the shortest common duration found by the rounds.
    let any_sync = (0..n).any(|i| dofs[i].is_some() && synchronized(i));
    if any_sync {
        let t_star = (0..n)
            .filter(|&i| dofs[i].is_some() && synchronized(i))
            .map(|i| unconstrained.profiles[i].duration())
            .fold(0.0, Real::max);
        let mut candidate = unconstrained;
        let mut usable = true;
        let mut t = t_star;
        let mut probes = 0;
        let mut done = false;
        for round_k in 0..ROUNDS {
            if round_k > 0 {
                let mut probe = *input;
                probe.min_position = None;
                probe.max_position = None;
                probe.minimum_duration_s = Some(t.max(minimum));
                usable = plan_unconstrained(&probe, &mut candidate).is_ok();
            }
            let t_now = if usable {
                (0..n)
                    .filter(|&i| dofs[i].is_some() && synchronized(i))
                    .map(|i| candidate.profiles[i].duration())
                    .fold(t, Real::max)
            } else {
                t
            };
            let fits = |min_s: Real| min_s <= t_now * (1.0 + 1e-12) + 1e-12;
            let mut t_need = t_now;
            let mut failing = None;
            for i in 0..n {
                let Some(d) = &mut dofs[i] else { continue };
                if !synchronized(i) || (usable && d.keeps(&candidate.profiles[i])) {
                    continue;
                }
                // The direct profile first: when it fits, the final assignment takes it and
                // the (far costlier) rest-state search is not needed for this DoF.
                if d.direct_at(input, i, t_now).is_some() {
                    continue;
                }
                let via_min = d.via(input, i).map_or(Real::INFINITY, |v| v.min_s);
                if fits(via_min) {
                    continue;
                }
                let direct_min = d.direct_min(input, i);
                let direct_min = if direct_min > t_now { direct_min } else { Real::INFINITY };
                t_need = t_need.max(round(via_min.min(direct_min)));
                failing = Some(i);
            }
            if failing.is_none() {
                for i in 0..n {
                    let Some(d) = &mut dofs[i] else { continue };
                    if !synchronized(i) {
                        continue;
                    }
                    if usable && d.keeps(&candidate.profiles[i]) {
                        result.profiles[i] = candidate.profiles[i];
                    } else if let Some(prof) = d.direct_at(input, i, t_now) {
                        result.profiles[i] = prof;
                    } else {
                        // Only now: a DoF that keeps its profile never needs the search.
                        let via = d.via(input, i).filter(|v| fits(v.min_s));
                        let via = via.ok_or(PlanError::PositionLimits { dof: i })?;
                        result.profiles[i] =
                            via_profile(start(i), &via, t_now).ok_or(PlanError::PositionLimits { dof: i })?;
                    }
                }
                done = true;
                break;
            }
            t = if !t_need.is_finite() {
                // No construction for some DoF: only longer unconstrained profiles are left.
                round(1.5 * t_now + 1e-3)
            } else if probes < PROBES.len() {
                probes += 1;
                round(t_now + PROBES[probes - 1] * (t_need - t_now))
            } else {
                t_need
            };
            if !(t > t_now) {
                t = t_need.max(round(t_now * (1.0 + 1e-9) + 1e-12));
            }
            if !(t <= lissom_math::tol::MAX_DURATION_S) {
                return Err(PlanError::PositionLimits { dof: failing.unwrap_or(0) });
            }
        }
        if !done {
            return Err(PlanError::PositionLimits { dof: 0 });
        }
    }

    result.duration_s = result.profiles[..n].iter().map(Profile::duration).fold(0.0, Real::max);
    let mut first = None;
    let mut recovery: Real = 0.0;
    for i in 0..n {
        if let Some(d) = &dofs[i] {
            if let Some(c) = d.crossing {
                recovery = recovery.max(back_inside_s(&result.profiles[i], d.limits, d.tol));
                first.get_or_insert((i, c, d.two_sided));
            }
        }
    }
    *trajectory = result;
    match first {
        Some((dof, c, two_sided)) => {
            trajectory.position_limit_recovery_s = Some(recovery);
            Err(PlanError::PositionLimitUnavoidable { dof, limit: c.limit, reach: c.reach, two_sided })
        }
        None => Ok(()),
    }
}
