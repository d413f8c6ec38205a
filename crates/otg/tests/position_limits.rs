//! Position limits: validation, the unchanged plan when the limits are not active, limits
//! held at the profiles' exact extrema and at dense samples, target reached, durations never
//! below the unconstrained optimum, unavoidable crossings, and the online generator.
//!
//! Trials: `LISSOM_POSLIM_TRIALS` (default 3000 per family); waypoint problems with position
//! limits, per synchronization mode: `LISSOM_POSLIM_WAYPOINT_TRIALS` (default 25).

#![allow(clippy::unwrap_used, clippy::panic, clippy::needless_range_loop)]

mod common;

use common::{full_state, Rng};
use lissom_otg::{
    plan, validate, ControlInterface, Generator, Input, InputError, Output, PlanError, ResultCode,
    Synchronization, Trajectory, MAX_DOFS,
};

fn trials() -> usize {
    std::env::var("LISSOM_POSLIM_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(3000)
}

fn unconstrained(input: &Input) -> Input {
    let mut u = *input;
    u.min_position = None;
    u.max_position = None;
    u
}

/// Distance to stop under the hardest brake that keeps the velocity limits, by a fine
/// numerical integration (an oracle independent of the closed form in the library): the
/// acceleration moves at full jerk towards `amin` and stays there, except that it never goes
/// below the boundary `a = -sqrt(2 jerk (v - vmin))` past which the velocity could no longer
/// be kept at or above `vmin` (ramping such an acceleration to zero at full jerk ends exactly
/// at `vmin`); once there it follows the boundary (jerk `+jerk`) until the velocity is zero.
/// The step in which the state reaches the boundary is cut there by bisection. Returns the
/// farthest position reached (upward motion; mirror the inputs for downward).
fn hardest_stop_reach_up(p0: f64, v0: f64, a0: f64, amin: f64, jerk: f64, vmin: f64) -> f64 {
    hardest_stop_up(p0, v0, a0, amin, jerk, vmin).0
}

/// [`hardest_stop_reach_up`], with the state where the motion turns: (reach, position, velocity,
/// acceleration there).
fn hardest_stop_up(p0: f64, v0: f64, a0: f64, amin: f64, jerk: f64, vmin: f64) -> (f64, f64, f64, f64) {
    let (mut p, mut v, mut a) = (p0, v0, a0);
    let mut best = p;
    let mut on_boundary = false;
    // How far inside the boundary a state is (<= 0: on or beyond it).
    let inside = |v: f64, a: f64| if a < 0.0 { v - vmin - a * a / (2.0 * jerk) } else { f64::INFINITY };
    let dt = 5e-5 * (v0.abs() / amin.abs() + (a0 - amin).abs() / jerk + amin.abs() / jerk + 1e-9);
    let step = |p: f64, v: f64, a: f64, j: f64, h: f64| {
        (p + h * (v + h * (a / 2.0 + h * j / 6.0)), v + h * (a + h * j / 2.0), a + h * j)
    };
    for _ in 0..4_000_000 {
        on_boundary |= v > 0.0 && inside(v, a) <= 0.0;
        let j = if on_boundary {
            jerk
        } else if a > amin + 1e-15 {
            -jerk
        } else if a < amin - 1e-15 {
            jerk
        } else {
            0.0
        };
        // Constant jerk over the step, clipped where the acceleration would pass amin.
        let mut h = dt;
        if !on_boundary && j != 0.0 && ((a + j * h) - amin) * (a - amin) < 0.0 {
            h = (amin - a) / j;
        }
        // ... and where the state would reach the boundary.
        if !on_boundary {
            let (_, vn, an) = step(p, v, a, j, h);
            if inside(vn, an) <= 0.0 && vn > 0.0 {
                let (mut lo, mut hi) = (0.0, h);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    let (_, vm, am) = step(p, v, a, j, mid);
                    if inside(vm, am) <= 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                h = hi;
            }
        }
        let (pn, vn, an) = step(p, v, a, j, h);
        if v > 0.0 && vn <= 0.0 || (v <= 0.0 && a <= 0.0 && vn <= v) || (on_boundary && an >= 0.0) {
            // The peak lies in this step: cut the step where the velocity is zero.
            let (mut lo, mut hi) = (0.0, h);
            if v > 0.0 {
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if step(p, v, a, j, mid).1 > 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
            } else {
                hi = 0.0;
            }
            let (pt, vt, at) = step(p, v, a, j, hi);
            return (best.max(pt), pt, vt, at);
        }
        p = pn;
        v = vn;
        a = if !on_boundary && j != 0.0 && h < dt && (an - amin).abs() < 1e-9 * (1.0 + amin.abs()) {
            amin
        } else {
            an
        };
        best = best.max(p);
    }
    (best, p, v, a)
}

/// One DoF's velocity and acceleration limits, for the oracles.
#[derive(Clone, Copy, Debug)]
struct Lim {
    vmin: f64,
    vmax: f64,
    amin: f64,
    amax: f64,
    jerk: f64,
}

impl Lim {
    fn of(input: &Input, i: usize) -> Self {
        Lim {
            vmin: input.vmin(i),
            vmax: input.max_velocity[i],
            amin: input.amin(i),
            amax: input.max_acceleration[i],
            jerk: input.max_jerk[i],
        }
    }

    /// The time-reversed motion's limits (velocity negated, acceleration unchanged).
    fn reversed(self) -> Self {
        Lim { vmin: -self.vmax, vmax: -self.vmin, ..self }
    }
}

/// The lowest and highest positions of the stop that brings `(v, a)` to rest soonest with the
/// position free (full jerk towards the curve `v + a |a| / 2j = 0`, holding an acceleration
/// limit if it reaches one, then full jerk along the curve to rest), by numerical integration
/// with the switching instant found by bisection; `None` if it leaves the velocity limits.
fn gentle_stop(p0: f64, v0: f64, a0: f64, lim: Lim) -> Option<(f64, f64)> {
    let jerk = lim.jerk;
    let sigma = |v: f64, a: f64| v + a * a.abs() / (2.0 * jerk);
    let step = |p: f64, v: f64, a: f64, j: f64, h: f64| {
        (p + h * (v + h * (a / 2.0 + h * j / 6.0)), v + h * (a + h * j / 2.0), a + h * j)
    };
    let scale = v0.abs() / lim.amax.min(-lim.amin) + a0.abs() / jerk + lim.amax.max(-lim.amin) / jerk;
    let dt = 1e-4 * scale + 1e-12;
    let (mut p, mut v, mut a) = (p0, v0, a0);
    let (mut lo, mut hi) = (p, p);
    let s0 = sigma(v, a);
    // Phase 1 towards the curve, phase 2 along it.
    let mut along = s0 == 0.0;
    let u1 = if s0 > 0.0 { -jerk } else { jerk };
    let v_tol = 1e-9 * (1.0 + lim.vmax.abs().max(lim.vmin.abs()));
    for _ in 0..10_000_000 {
        let mut j = if along { -a.signum() * jerk } else { u1 };
        if !along && ((j < 0.0 && a <= lim.amin) || (j > 0.0 && a >= lim.amax)) {
            j = 0.0;
        }
        let mut h = dt;
        let mut at_edge = None;
        if along {
            h = h.min(a.abs() / jerk);
        } else if j != 0.0 {
            let edge = if j < 0.0 { lim.amin } else { lim.amax };
            if (edge - a) / j < h {
                h = (edge - a) / j;
                at_edge = Some(edge);
            }
            let (_, vn, an) = step(p, v, a, j, h);
            if (sigma(vn, an) > 0.0) != (s0 > 0.0) || sigma(vn, an) == 0.0 {
                let (mut l, mut r) = (0.0, h);
                for _ in 0..100 {
                    let m = 0.5 * (l + r);
                    let (_, vm, am) = step(p, v, a, j, m);
                    if (sigma(vm, am) > 0.0) == (s0 > 0.0) && sigma(vm, am) != 0.0 {
                        l = m;
                    } else {
                        r = m;
                    }
                }
                h = r;
                along = true;
                at_edge = None;
            }
        } else {
            let (_, vn, an) = step(p, v, a, 0.0, h);
            if (sigma(vn, an) > 0.0) != (s0 > 0.0) {
                // Holding a limit: v moves linearly, so the switch is where sigma = 0.
                let t = -sigma(v, a) / a;
                h = t.clamp(0.0, h);
                along = true;
            }
        }
        // Interior extremum of the position: the velocity is zero inside the step.
        let disc = a * a - 2.0 * j * v;
        if j != 0.0 && disc >= 0.0 {
            for t in [(-a - disc.sqrt()) / j, (-a + disc.sqrt()) / j] {
                if t > 0.0 && t < h {
                    let pt = step(p, v, a, j, t).0;
                    lo = lo.min(pt);
                    hi = hi.max(pt);
                }
            }
        } else if j == 0.0 && a != 0.0 && -v / a > 0.0 && -v / a < h {
            let pt = step(p, v, a, 0.0, -v / a).0;
            lo = lo.min(pt);
            hi = hi.max(pt);
        }
        // The velocity's own extremum inside the step (where the acceleration is zero).
        if j != 0.0 && -a / j > 0.0 && -a / j < h {
            let vt = step(p, v, a, j, -a / j).1;
            if vt > lim.vmax + v_tol || vt < lim.vmin - v_tol {
                return None;
            }
        }
        (p, v, a) = step(p, v, a, j, h);
        if let Some(edge) = at_edge {
            a = edge;
        }
        if v > lim.vmax + v_tol || v < lim.vmin - v_tol {
            return None;
        }
        lo = lo.min(p);
        hi = hi.max(p);
        if along && a.abs() <= 1e-12 * (1.0 + lim.amax) {
            return Some((lo, hi));
        }
    }
    None
}

/// A trajectory that crosses a limit: inside for good after its recovery time, within the
/// velocity and acceleration limits throughout, and at the target.
fn check_recovered(input: &Input, traj: &Trajectory) {
    let recovery = traj.position_limit_recovery_s().expect("recovery time set");
    let excess = check_inside(input, traj, recovery);
    assert!(excess <= 1e-9, "outside after recovery by {excess}: {input:?}");
    let kinematic = kinematic_excess(input, traj);
    assert!(kinematic <= 1e-9, "velocity or acceleration limit left by {kinematic}: {input:?}");
    check_target(input, traj);
}

/// The hardest brake against the motion of `(p, v, a)` (up when moving or accelerating up):
/// its farthest position, and the state where it turns.
fn hardest_stop_along(p: f64, v: f64, a: f64, lim: Lim) -> (f64, f64, f64, f64) {
    let up = if v != 0.0 { v > 0.0 } else { a > 0.0 };
    if up {
        hardest_stop_up(p, v, a, lim.amin, lim.jerk, lim.vmin)
    } else {
        let (r, pt, vt, at) = hardest_stop_up(-p, -v, -a, -lim.amax, lim.jerk, -lim.vmax);
        (-r, -pt, -vt, -at)
    }
}

/// An independent certificate that `(p, v, a)` can be brought to rest inside `[lo, hi]`
/// (with a margin): the soonest stop, or the hardest brake in the direction of motion and
/// then the soonest stop, stays inside and keeps the velocity limits.
fn can_rest_inside(p: f64, v: f64, a: f64, lim: Lim, lo: f64, hi: f64) -> bool {
    let m = 1e-6 * (1.0 + lo.abs().max(hi.abs()));
    let inside = |r: Option<(f64, f64)>| r.is_some_and(|(l, h)| l >= lo + m && h <= hi - m);
    if inside(gentle_stop(p, v, a, lim)) {
        return true;
    }
    let (reach, pt, vt, at) = hardest_stop_along(p, v, a, lim);
    let within = |x: f64| x >= lo + m && x <= hi - m;
    within(reach) && within(p) && inside(gentle_stop(pt, vt, at, lim))
}

/// Whether DoF `dof`, crossing its upper (`up`) or lower limit, must go farther out than its
/// hardest brake to keep the other limit: a motion that goes no farther has the hardest
/// brake's (pointwise least) velocity up to the turn, hence its state there; from that state
/// the hardest brake the other way (pointwise greatest velocity) is the least excursion back,
/// and it crosses the other limit.
fn farther_is_forced(input: &Input, dof: usize, up: bool) -> bool {
    let lim = Lim::of(input, dof);
    let (lo, hi) = input.position_limits(dof);
    let (p0, v0, a0) =
        (input.current_position[dof], input.current_velocity[dof], input.current_acceleration[dof]);
    let m = 1e-9 * (1.0 + lo.abs().max(hi.abs()));
    if up {
        let (_, pt, vt, at) = hardest_stop_up(p0, v0, a0, lim.amin, lim.jerk, lim.vmin);
        let back = -hardest_stop_up(-pt, -vt, -at, -lim.amax, lim.jerk, -lim.vmax).0;
        back < lo - m
    } else {
        let (_, pt, vt, at) = hardest_stop_up(-p0, -v0, -a0, -lim.amax, lim.jerk, -lim.vmax);
        let (pt, vt, at) = (-pt, -vt, -at);
        let back = hardest_stop_up(pt, vt, at, lim.amin, lim.jerk, lim.vmin).0;
        back > hi + m
    }
}

/// The excursion past the limits of the better of two stops of DoF `dof` from its current
/// state: the soonest stop, and the hardest brake against the motion followed by the soonest
/// stop (the two ends of the braking a two-sided crossing chooses between).
fn two_sided_reference(input: &Input, dof: usize) -> f64 {
    let lim = Lim::of(input, dof);
    let (lo, hi) = input.position_limits(dof);
    let (p, v, a) =
        (input.current_position[dof], input.current_velocity[dof], input.current_acceleration[dof]);
    let excursion = |r: Option<(f64, f64)>| r.map_or(f64::INFINITY, |(l, h)| (h - hi).max(lo - l).max(0.0));
    let soonest = excursion(gentle_stop(p, v, a, lim));
    let (reach, pt, vt, at) = hardest_stop_along(p, v, a, lim);
    let after = gentle_stop(pt, vt, at, lim).map(|(l, h)| (l.min(reach).min(p), h.max(reach).max(p)));
    soonest.min(excursion(after))
}

/// Whether the test can exhibit a trajectory inside the limits for every DoF: the current
/// state brought to rest inside, rest to rest (monotone), and the target's arrival from rest
/// (its time reversal brought to rest inside). Such a problem must be planned.
fn certified_feasible(input: &Input) -> bool {
    (0..input.dofs).all(|i| {
        let (lo, hi) = input.position_limits(i);
        let lim = Lim::of(input, i);
        let (p0, v0, a0) =
            (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
        let (pf, vf, af) = (input.target_position[i], input.target_velocity[i], input.target_acceleration[i]);
        can_rest_inside(p0, v0, a0, lim, lo, hi) && can_rest_inside(pf, -vf, af, lim.reversed(), lo, hi)
    })
}

/// Limits held at the exact extrema and at dense samples; target reached; returns the worst
/// excess found.
fn check_inside(input: &Input, traj: &Trajectory, from_s: f64) -> f64 {
    let n = input.dofs;
    let mut worst: f64 = f64::NEG_INFINITY;
    let (mut p, mut v, mut a, mut j) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS]);
    let samples = 400;
    for k in 0..=samples {
        let t = from_s + (traj.duration_s() - from_s) * k as f64 / samples as f64;
        traj.at(t, &mut p, &mut v, &mut a, &mut j);
        for i in 0..n {
            // After its own end a DoF keeps its target velocity and acceleration (the
            // unsynchronized modes end some DoFs early): the limits hold up to the end.
            if t > traj.profile(i).duration() {
                continue;
            }
            let (lo, hi) = input.position_limits(i);
            worst = worst.max(p[i] - hi).max(lo - p[i]);
        }
    }
    if from_s == 0.0 {
        for i in 0..n {
            let e = traj.position_extrema(i);
            let (lo, hi) = input.position_limits(i);
            worst = worst.max(e.max - hi).max(lo - e.min);
        }
    }
    worst
}

/// The largest excess over the velocity and acceleration limits at dense samples, relative
/// to the limit (the families' current states are inside them, so none is allowed).
fn kinematic_excess(input: &Input, traj: &Trajectory) -> f64 {
    let (mut p, mut v, mut a, mut j) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS]);
    let mut worst: f64 = 0.0;
    let samples = 400;
    for k in 0..=samples {
        let t = traj.duration_s() * k as f64 / samples as f64;
        traj.at(t, &mut p, &mut v, &mut a, &mut j);
        for i in 0..input.dofs {
            // After its own end a DoF keeps its target acceleration (see `check_inside`).
            if t > traj.profile(i).duration() {
                continue;
            }
            let (vmax, vmin) = (input.max_velocity[i], input.vmin(i));
            let (amax, amin) = (input.max_acceleration[i], input.amin(i));
            worst = worst.max((v[i] - vmax).max(vmin - v[i]) / vmax.max(-vmin));
            worst = worst.max((a[i] - amax).max(amin - a[i]) / amax.max(-amin));
        }
    }
    worst
}

fn check_target(input: &Input, traj: &Trajectory) {
    for i in 0..input.dofs {
        let (p, v, a, _) = traj.profile(i).at(traj.profile(i).duration());
        let (p, v, a) = ([p; MAX_DOFS], [v; MAX_DOFS], [a; MAX_DOFS]);
        let scale = 1.0 + input.target_position[i].abs();
        assert!(
            (p[i] - input.target_position[i]).abs() <= 1e-9 * scale
                && (v[i] - input.target_velocity[i]).abs() <= 1e-9
                && (a[i] - input.target_acceleration[i]).abs() <= 1e-9,
            "target missed on DoF {i}: ({}, {}, {}) vs ({}, {}, {}) for {input:?}",
            p[i],
            v[i],
            a[i],
            input.target_position[i],
            input.target_velocity[i],
            input.target_acceleration[i]
        );
    }
}

#[derive(Clone, Copy, Debug)]
enum Family {
    /// Limits just around the start and the target.
    Tight,
    /// Limits far from the motion.
    Loose,
    /// A velocity towards one limit, placed at 0.3 to 1.7 times the hardest stop distance.
    Toward,
    /// Rest to rest with the limit just past the target.
    RestNearLimit,
}

fn draw(rng: &mut Rng, family: Family) -> Option<Input> {
    let dofs = 1 + (rng.next_u64() % 7) as usize;
    let rest = matches!(family, Family::RestNearLimit);
    let mut input = full_state(rng, dofs, rest);
    input.synchronization = match rng.next_u64() % 5 {
        0 => Synchronization::None,
        1 => Synchronization::TimeIfNecessary,
        2 => Synchronization::Phase,
        _ => Synchronization::Time,
    };
    let (mut lo, mut hi) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS]);
    for i in 0..dofs {
        let (p0, pf) = (input.current_position[i], input.target_position[i]);
        // The positions any valid limits must include: start, target, and where the target
        // state comes from and goes to under the hardest brake (else the target is invalid);
        // except in `Toward`, also where the current state can stop.
        let (amax, amin, jmax) = (input.max_acceleration[i], input.amin(i), input.max_jerk[i]);
        let (vmax, vmin) = (input.max_velocity[i], input.vmin(i));
        // Lowest and highest stop; `vlim` the (lower, upper) velocity limits of the motion.
        let reach_in = |p: f64, v: f64, a: f64, (vlo, vhi): (f64, f64)| {
            (
                -hardest_stop_reach_up(-p, -v, -a, -amax, jmax, -vhi),
                hardest_stop_reach_up(p, v, a, amin, jmax, vlo),
            )
        };
        let reach = |p: f64, v: f64, a: f64| reach_in(p, v, a, (vmin, vmax));
        let (vf, af) = (input.target_velocity[i], input.target_acceleration[i]);
        let (leave_lo, leave_hi) = reach(pf, vf, af);
        // Arriving: time reversed, the velocity limits swapped and negated.
        let (arrive_lo, arrive_hi) = reach_in(pf, -vf, af, (-vmax, -vmin));
        let (mut s_lo, mut s_hi) =
            (p0.min(pf).min(leave_lo).min(arrive_lo), p0.max(pf).max(leave_hi).max(arrive_hi));
        // The oracle's integration may fall short of the exact reach by ~1e-10.
        s_lo -= 1e-7 * (1.0 + s_lo.abs());
        s_hi += 1e-7 * (1.0 + s_hi.abs());
        if !matches!(family, Family::Toward) {
            let (stop_lo, stop_hi) = reach(p0, input.current_velocity[i], input.current_acceleration[i]);
            s_lo = s_lo.min(stop_lo);
            s_hi = s_hi.max(stop_hi);
        }
        let span = s_hi - s_lo + 0.1;
        match family {
            Family::Tight => {
                lo[i] = s_lo - rng.uniform(0.0, 0.3) * span;
                hi[i] = s_hi + rng.uniform(0.0, 0.3) * span;
            }
            Family::Loose => {
                lo[i] = s_lo - rng.uniform(1.0, 20.0) * span;
                hi[i] = s_hi + rng.uniform(1.0, 20.0) * span;
            }
            Family::Toward => {
                let (v0, a0) = (input.current_velocity[i], input.current_acceleration[i]);
                let (stop_lo, stop_hi) = reach(p0, v0, a0);
                let k = rng.uniform(0.3, 1.7);
                // The target's own window (a few percent of the motion) is kept open: a
                // target whose hardest approach touches the limit exactly is the case the
                // construction covers worst (see the module documentation).
                let (s_lo, s_hi) = (s_lo - 0.05 * span, s_hi + 0.05 * span);
                if v0 >= 0.0 {
                    hi[i] = (p0 + k * (stop_hi - p0)).max(s_hi);
                    lo[i] = s_lo - rng.uniform(0.0, 1.0) * span;
                } else {
                    lo[i] = (p0 + k * (stop_lo - p0)).min(s_lo);
                    hi[i] = s_hi + rng.uniform(0.0, 1.0) * span;
                }
            }
            Family::RestNearLimit => {
                if pf >= p0 {
                    hi[i] = pf + rng.uniform(0.0, 0.05) * span;
                    lo[i] = s_lo - rng.uniform(0.0, 0.5) * span;
                } else {
                    lo[i] = pf - rng.uniform(0.0, 0.05) * span;
                    hi[i] = s_hi + rng.uniform(0.0, 0.5) * span;
                }
            }
        }
        // The current position inside (except where the family puts the limit behind it).
        if !matches!(family, Family::Toward) {
            lo[i] = lo[i].min(p0);
            hi[i] = hi[i].max(p0);
        }
    }
    input.min_position = Some(lo);
    input.max_position = Some(hi);
    // Targets moving too fast towards a limit are invalid; draw another.
    match validate(&input) {
        Ok(()) => Some(input),
        Err(e) => {
            if std::env::var("DEBUG_DRAW").is_ok() {
                if let InputError::TargetPositionLimitUnreachable { dof, .. } = e {
                    let i = dof;
                    let (amax, amin, jmax) = (input.max_acceleration[i], input.amin(i), input.max_jerk[i]);
                    let (pf, vf, af) =
                        (input.target_position[i], input.target_velocity[i], input.target_acceleration[i]);
                    eprintln!(
                        "{family:?}: {e} amax {amax} j {jmax} lim {:?} up {}",
                        input.position_limits(i),
                        hardest_stop_reach_up(pf, -vf, af, amin, jmax, -input.max_velocity[i])
                    );
                }
            }
            None
        }
    }
}

#[derive(Default, Debug)]
struct Stats {
    planned: usize,
    active: usize,
    unavoidable: usize,
    /// Two-sided crossings: stopping short of one limit swings the DoF past the other.
    two_sided: usize,
    /// Their worst excursion relative to the better of the two reference stops
    /// (`two_sided_reference`).
    two_sided_worst_ratio: f64,
    not_found: usize,
    /// Unavoidable crossings that went farther out than the hardest brake (it could not
    /// come back inside without crossing the other limit).
    farther: usize,
    /// Those of them that the oracle cannot show to be forced (`farther_is_forced`).
    farther_unforced: usize,
    /// Largest such excess, relative to the hardest brake's own excursion.
    worst_farther: f64,
    skipped: usize,
    /// Problems for which the test exhibits a trajectory inside (`certified_feasible`), and
    /// how many of them were not planned.
    certified: usize,
    certified_not_planned: usize,
    worst_ratio: f64,
    sum_ratio: f64,
}

fn run_family(family: Family, seed: u64) -> Stats {
    let mut rng = Rng::new(seed);
    let mut stats = Stats::default();
    let mut traj = Trajectory::new();
    let mut free = Trajectory::new();
    for _ in 0..trials() {
        let Some(input) = draw(&mut rng, family) else {
            stats.skipped += 1;
            continue;
        };
        let result = plan(&input, &mut traj);
        plan(&unconstrained(&input), &mut free).expect("the unconstrained problem plans");
        stats.planned += 1;
        if certified_feasible(&input) {
            stats.certified += 1;
            if result.is_err() {
                stats.certified_not_planned += 1;
                if std::env::var("DEBUG_DRAW").is_ok() {
                    eprintln!("CERT-NP {result:?} {input:?}");
                }
            }
        }
        let free_inside = check_inside(&input, &free, 0.0) <= 1e-9;
        match result {
            Ok(()) => {
                if free_inside {
                    // Not active: the very same plan.
                    let n = input.dofs;
                    assert!(
                        traj.duration_s() == free.duration_s()
                            && (0..n).all(|i| traj.profile(i) == free.profile(i))
                            && traj.independent_min_durations_s() == free.independent_min_durations_s(),
                        "limits not active but the plan changed: {input:?}"
                    );
                } else {
                    stats.active += 1;
                    let ratio = traj.duration_s() / free.duration_s().max(1e-300);
                    stats.worst_ratio = stats.worst_ratio.max(ratio);
                    stats.sum_ratio += ratio;
                }
                let excess = check_inside(&input, &traj, 0.0);
                assert!(excess <= 1e-9, "limit left by {excess}: {input:?}");
                let kinematic = kinematic_excess(&input, &traj);
                assert!(kinematic <= 1e-9, "velocity or acceleration limit left by {kinematic}: {input:?}");
                check_target(&input, &traj);
                assert!(
                    traj.duration_s() >= free.duration_s() * (1.0 - 1e-12) - 1e-12,
                    "shorter than the unconstrained optimum: {} < {} for {input:?}",
                    traj.duration_s(),
                    free.duration_s()
                );
            }
            Err(PlanError::PositionLimitUnavoidable { dof, limit, reach, two_sided: true }) => {
                stats.two_sided += 1;
                assert!(!free_inside, "two-sided, yet the unconstrained plan stays inside: {input:?}");
                // Neither limit alone is crossed by the hardest brake (else it is one-sided).
                let (lo, hi) = input.position_limits(dof);
                assert!(limit == lo || limit == hi);
                let e = traj.position_extrema(dof);
                assert_eq!(reach, if limit == hi { e.max } else { e.min }, "reach is the farthest point");
                let excursion = (e.max - hi).max(lo - e.min);
                assert!(excursion > 0.0, "two-sided but inside: {input:?}");
                // It goes out no farther than the better of two stops the test builds itself.
                let reference = two_sided_reference(&input, dof);
                let ratio = excursion / reference;
                stats.two_sided_worst_ratio = stats.two_sided_worst_ratio.max(ratio);
                assert!(
                    excursion <= reference + 1e-9 * (1.0 + hi.abs().max(lo.abs())),
                    "two-sided excursion {excursion} beyond the reference stops' {reference}: {input:?}"
                );
                check_recovered(&input, &traj);
            }
            Err(PlanError::PositionLimitUnavoidable { dof, limit, reach, two_sided: false }) => {
                stats.unavoidable += 1;
                assert!(!free_inside, "unavoidable, yet the unconstrained plan stays inside: {input:?}");
                // The independent oracle agrees that the hardest brake crosses.
                let (p0, v0, a0) = (
                    input.current_position[dof],
                    input.current_velocity[dof],
                    input.current_acceleration[dof],
                );
                let (amax, amin, jmax) = (input.max_acceleration[dof], input.amin(dof), input.max_jerk[dof]);
                let (lo, hi) = input.position_limits(dof);
                let up = limit == hi;
                let (vmax, vmin) = (input.max_velocity[dof], input.vmin(dof));
                let oracle = if up {
                    hardest_stop_reach_up(p0, v0, a0, amin, jmax, vmin).max(p0)
                } else {
                    -hardest_stop_reach_up(-p0, -v0, -a0, -amax, jmax, -vmax).max(-p0)
                };
                let scale = 1e-6 * (1.0 + p0.abs());
                assert!(
                    if up { oracle > hi - scale } else { oracle < lo + scale },
                    "reported unavoidable but the hardest brake stops at {oracle} inside [{lo}, {hi}]: {input:?}"
                );
                assert!((oracle - reach).abs() <= 1e-6 * (1.0 + reach.abs()), "reach {reach} vs {oracle}");
                // It goes no farther than the hardest brake, then stays inside, and arrives.
                let e = traj.position_extrema(dof);
                let over = if up { e.max - reach } else { reach - e.min };
                if over > 1e-9 * (1.0 + reach.abs()) {
                    stats.farther += 1;
                    if !farther_is_forced(&input, dof, up) {
                        stats.farther_unforced += 1;
                    }
                    if std::env::var("DEBUG_DRAW").is_ok() {
                        let i = dof;
                        eprintln!(
                            "FAR over {over} ext {:?} reach {reach} p0 {} v0 {} a0 {} pf {} vf {} af {} lim {:?} v {} a {} j {}",
                            (e.min, e.max),
                            input.current_position[i], input.current_velocity[i], input.current_acceleration[i],
                            input.target_position[i], input.target_velocity[i], input.target_acceleration[i],
                            input.position_limits(i), input.max_velocity[i], input.max_acceleration[i], input.max_jerk[i]
                        );
                    }
                    stats.worst_farther = stats.worst_farther.max(over / (reach - p0).abs().max(1e-300));
                }
                check_recovered(&input, &traj);
            }
            Err(PlanError::PositionLimits { dof }) => {
                stats.not_found += 1;
                if std::env::var("DEBUG_DRAW").is_ok() {
                    let i = dof;
                    eprintln!(
                        "NF {family:?} sync {:?} n {} dof {i}: p0 {} v0 {} a0 {} pf {} vf {} af {} lim {:?} v {} a {} j {}",
                        input.synchronization, input.dofs,
                        input.current_position[i], input.current_velocity[i], input.current_acceleration[i],
                        input.target_position[i], input.target_velocity[i], input.target_acceleration[i],
                        input.position_limits(i), input.max_velocity[i], input.max_acceleration[i], input.max_jerk[i]
                    );
                }
            }
            Err(e) => panic!("unexpected error {e} for {input:?}"),
        }
    }
    stats
}

#[test]
fn random_problems_keep_the_limits() {
    for (k, family) in
        [Family::Tight, Family::Loose, Family::Toward, Family::RestNearLimit].into_iter().enumerate()
    {
        let stats = run_family(family, 0x9051_0000 + k as u64);
        eprintln!("{family:?}: {stats:?}, mean ratio {:.4}", stats.sum_ratio / stats.active.max(1) as f64);
        assert!(stats.planned > trials() / 4, "{family:?}: too few valid draws {stats:?}");
        // Every problem for which the test can exhibit a trajectory inside is planned.
        assert_eq!(stats.certified_not_planned, 0, "{family:?}: feasible but not planned {stats:?}");
        assert!(stats.certified * 3 >= stats.planned, "{family:?}: too few certified {stats:?}");
        // The rest are current states that can stop short of either limit alone but swing
        // past the other one on the way to rest, or that must cross one limit and whose least
        // swing back crosses the other (measured: 6 tight and 7 toward of 3000; each one
        // checked offline is infeasible: a discretized linear program over the jerk finds no
        // way to rest inside). They are two-sided crossings: a trajectory that goes out as
        // little as the construction can, never the typed error without one.
        assert_eq!(stats.not_found, 0, "{family:?}: no trajectory {stats:?}");
        assert!(stats.two_sided * 300 <= stats.planned, "{family:?}: too many two-sided {stats:?}");
        assert!(stats.two_sided_worst_ratio <= 1.0 + 1e-9, "{family:?}: {stats:?}");
        // An unavoidable crossing goes no farther out than the hardest brake (within
        // 1e-9 (1 + |reach|)) unless keeping the other limit forces it (proven by the oracle:
        // all 89 cases of 3000 toward problems), and then by a fraction of its excursion
        // (measured: 10.5 % for 88 of them, 17 % for one whose hardest brake ends 13 m past
        // its limit and which had no trajectory before the rest state was allowed out on the
        // side it crosses; where a discretized linear program over the jerk shows the least possible
        // excess clearly positive, the construction's is 1.0 to 1.6 times it, e.g. 0.148 vs
        // 0.110, 0.040 vs 0.037).
        assert_eq!(stats.farther_unforced, 0, "{family:?}: farther than the hardest brake {stats:?}");
        assert!(stats.farther * 30 <= stats.planned && stats.worst_farther <= 0.17, "{family:?}: {stats:?}");
        if matches!(family, Family::Loose) {
            assert!(
                stats.active * 20 <= stats.planned,
                "{family:?}: loose limits active too often {stats:?}"
            );
        }
        if matches!(family, Family::Toward) {
            assert!(stats.unavoidable > 0 && stats.unavoidable < stats.planned, "{family:?}: {stats:?}");
        }
        if matches!(family, Family::Tight) {
            assert!(stats.active > 0, "{family:?}: limits never active {stats:?}");
        }
        if matches!(family, Family::Tight | Family::RestNearLimit) {
            assert_eq!(stats.unavoidable, 0, "{family:?}: the current state can stop inside {stats:?}");
        }
        if matches!(family, Family::RestNearLimit) {
            // Rest-to-rest profiles never pass their target, synchronized or not: a limit at
            // the target changes nothing.
            assert_eq!(stats.active, 0, "{family:?}: {stats:?}");
        }
    }
}

fn one_dof(p0: f64, v0: f64, pf: f64, lo: f64, hi: f64) -> Input {
    let mut input = Input::new(1);
    input.current_position[0] = p0;
    input.current_velocity[0] = v0;
    input.target_position[0] = pf;
    input.max_velocity[0] = 2.0;
    input.max_acceleration[0] = 1.0;
    input.max_jerk[0] = 1.0;
    input.min_position = Some([lo; MAX_DOFS]);
    input.max_position = Some([hi; MAX_DOFS]);
    input
}

#[test]
fn validation_names_field_dof_and_value() {
    let mut input = one_dof(0.0, 0.0, 0.5, -1.0, 1.0);
    assert_eq!(validate(&input), Ok(()));
    input.max_position = Some([f64::NAN; MAX_DOFS]);
    assert!(matches!(
        validate(&input),
        Err(InputError::NotFinite { field: "max_position", dof: 0, value }) if value.is_nan()
    ));
    input.max_position = Some([f64::INFINITY; MAX_DOFS]);
    assert!(matches!(validate(&input), Err(InputError::NotFinite { field: "max_position", dof: 0, .. })));
    input.max_position = Some([-2.0; MAX_DOFS]);
    assert_eq!(validate(&input), Err(InputError::PositionLimitOrder { dof: 0, min: -1.0, max: -2.0 }));
    input.max_position = Some([0.4; MAX_DOFS]);
    assert_eq!(
        validate(&input),
        Err(InputError::TargetOutsideLimits {
            field: "target_position",
            dof: 0,
            value: 0.5,
            min: -1.0,
            max: 0.4
        })
    );
    // A target at the limit moving out of it at 1: leaving it must cross.
    input.max_position = Some([0.5; MAX_DOFS]);
    input.target_velocity[0] = 1.0;
    assert!(matches!(
        validate(&input),
        Err(InputError::TargetPositionLimitUnreachable { dof: 0, limit, .. }) if limit == 0.5
    ));
    // Moving away from the limit at 1, 0.1 below it: arriving must have come from above.
    input.target_position[0] = 0.4;
    input.target_velocity[0] = -1.0;
    assert!(matches!(validate(&input), Err(InputError::TargetPositionLimitUnreachable { dof: 0, .. })));
    input.target_velocity[0] = 0.0;
    input.control_interface = ControlInterface::Velocity;
    assert_eq!(
        validate(&input),
        Err(InputError::PositionLimitsNeedPositionInterface { field: "min_position" })
    );
    // Only the upper limit given: no lower limit.
    let mut one_sided = one_dof(0.0, 0.0, -50.0, 0.0, 1.0);
    one_sided.min_position = None;
    assert_eq!(validate(&one_sided), Ok(()));
    let mut traj = Trajectory::new();
    assert_eq!(plan(&one_sided, &mut traj), Ok(()));
}

#[test]
fn synchronized_dof_near_its_limit_stays_inside_and_costs_time() {
    // DoF 0 makes a long move and sets the duration; DoF 1 goes from rest at 0 to 0.5,
    // arriving at -0.3 (away from its upper limit). Stretched to DoF 0's duration, its
    // unconstrained profile swings far past 0.5; with the limit at 0.7 it must not.
    let mut input = Input::new(2);
    input.target_position[0] = 10.0;
    input.target_position[1] = 0.5;
    input.target_velocity[1] = -0.3;
    input.max_jerk = [10.0; MAX_DOFS];
    let hi = 0.7;
    input.min_position = Some([-20.0; MAX_DOFS]);
    input.max_position =
        Some([20.0, hi, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let mut free = Trajectory::new();
    plan(&unconstrained(&input), &mut free).unwrap();
    assert!(free.position_extrema(1).max > hi, "the case must be active: {:?}", free.position_extrema(1));
    let mut traj = Trajectory::new();
    plan(&input, &mut traj).unwrap();
    assert!(traj.position_extrema(1).max <= hi + 1e-12, "{:?}", traj.position_extrema(1));
    assert!(check_inside(&input, &traj, 0.0) <= 1e-12);
    check_target(&input, &traj);
    // DoF 1's own minimum fits in DoF 0's duration: nothing is lost.
    assert_eq!(traj.duration_s(), free.duration_s());
    assert_eq!(traj.profile(0), free.profile(0));
}

#[test]
fn unavoidable_crossing_brakes_and_reports() {
    // At 0.9 moving up at 1 with the limit at 1: the hardest brake (a to -1 at jerk 1, held)
    // reaches 0.9 + 1.0 * ... > 1.
    let input = one_dof(0.9, 1.0, 0.0, -1.0, 1.0);
    let mut traj = Trajectory::new();
    let Err(PlanError::PositionLimitUnavoidable { dof: 0, limit, reach, two_sided: false }) =
        plan(&input, &mut traj)
    else {
        panic!("expected an unavoidable crossing");
    };
    assert_eq!(limit, 1.0);
    let oracle = hardest_stop_reach_up(0.9, 1.0, 0.0, -1.0, 1.0, -2.0);
    assert!((reach - oracle).abs() < 1e-6, "{reach} vs {oracle}");
    assert!((traj.position_extrema(0).max - reach).abs() < 1e-9);
    check_target(&input, &traj);
    // Already outside: same code, and back inside for good after the recovery time.
    let outside = one_dof(1.2, 0.0, 0.0, -1.0, 1.0);
    assert!(
        matches!(plan(&outside, &mut traj), Err(PlanError::PositionLimitUnavoidable { reach, .. }) if reach == 1.2)
    );
    let recovery = traj.position_limit_recovery_s().unwrap();
    assert!(check_inside(&outside, &traj, recovery) <= 1e-9);
    // The generator follows the braking trajectory and says so until it is back inside.
    let mut generator = Generator::new(1, 0.01).unwrap();
    let mut output = Output::default();
    let mut input = input;
    let mut codes = [0usize; 2];
    for _ in 0..2000 {
        let code = generator.update(&input, &mut output);
        assert!(output.new_position[0].is_finite());
        match code {
            ResultCode::PositionLimitUnavoidable => {
                codes[0] += 1;
                assert_eq!(codes[1], 0, "the code came back after the trajectory was inside");
            }
            ResultCode::Working => codes[1] += 1,
            ResultCode::Finished => break,
            other => panic!("unexpected {other:?}"),
        }
        output.pass_to_input(&mut input);
    }
    assert!(codes[0] > 0 && codes[1] > 0, "{codes:?}");
    assert!((output.new_position[0] - 0.0).abs() < 1e-9);
}

#[test]
fn two_sided_crossing_goes_out_least_and_the_generator_follows_it() {
    // At 0.58 moving up at 0.2 and already braking at the acceleration limit, limits [0, 0.6]:
    // the hardest brake (the pointwise least velocity of any valid motion) stops exactly at
    // 0.6, so staying below 0.6 means following it; it turns there at a = -1, and from that
    // state the hardest brake back still passes 0. So every trajectory leaves [0, 0.6].
    let mut input = one_dof(0.58, 0.2, 0.3, 0.0, 0.6);
    input.current_acceleration[0] = -1.0;
    let reach_up = hardest_stop_reach_up(0.58, 0.2, -1.0, -1.0, 1.0, -2.0);
    assert!((reach_up - 0.6).abs() < 1e-12, "{reach_up}");
    assert!(farther_is_forced(&input, 0, true), "the swing back must cross 0");
    let mut traj = Trajectory::new();
    let Err(PlanError::PositionLimitUnavoidable { dof: 0, limit, reach, two_sided: true }) =
        plan(&input, &mut traj)
    else {
        panic!("expected a two-sided crossing");
    };
    let e = traj.position_extrema(0);
    assert_eq!(reach, if limit == 0.6 { e.max } else { e.min });
    let (over, under) = (e.max - 0.6, -e.min);
    // It trades one excursion against the other: both small, and far less than either end of
    // the braking alone goes out (the test's own stops).
    let reference = two_sided_reference(&input, 0);
    assert!(over.max(under) > 0.0 && over.max(under) <= 0.05 * reference, "{over} {under} vs {reference}");
    assert!(kinematic_excess(&input, &traj) <= 1e-12);
    check_target(&input, &traj);
    let recovery = traj.position_limit_recovery_s().unwrap();
    assert!(check_inside(&input, &traj, recovery) <= 1e-9);
    // The generator follows it, says so until it is back inside, then finishes at the target.
    let mut generator = Generator::new(1, 0.01).unwrap();
    let mut output = Output::default();
    let mut codes = [0usize; 2];
    let mut finished = false;
    for _ in 0..2000 {
        match generator.update(&input, &mut output) {
            ResultCode::PositionLimitUnavoidable => {
                codes[0] += 1;
                assert_eq!(codes[1], 0, "the code came back after the trajectory was inside");
            }
            ResultCode::Working => codes[1] += 1,
            ResultCode::Finished => {
                finished = true;
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
        output.pass_to_input(&mut input);
    }
    assert!(finished && codes[0] > 0 && codes[1] > 0, "{codes:?}");
    assert!((output.new_position[0] - 0.3).abs() < 1e-9);
}

#[test]
fn generator_tracks_a_moving_target_up_to_the_limit() {
    // The target sweeps a sine that goes past the upper limit; the caller clamps it to the
    // limits (a target outside is invalid input). The output must never pass the limit, and
    // must reach it.
    let dofs = 3;
    let mut input = Input::new(dofs);
    for i in 0..dofs {
        input.max_velocity[i] = 1.0 + i as f64;
        input.max_acceleration[i] = 2.0;
        input.max_jerk[i] = 10.0;
    }
    let (lo, hi) = (-0.4, 0.6);
    input.min_position = Some([lo; MAX_DOFS]);
    input.max_position = Some([hi; MAX_DOFS]);
    let mut generator = Generator::new(dofs, 0.01).unwrap();
    let mut output = Output::default();
    let mut highest: f64 = f64::NEG_INFINITY;
    for k in 0..1500 {
        let t = k as f64 * 0.01;
        for i in 0..dofs {
            input.target_position[i] = (1.2 * (t * (1.0 + 0.3 * i as f64)).sin()).clamp(lo, hi);
        }
        let code = generator.update(&input, &mut output);
        assert!(matches!(code, ResultCode::Working | ResultCode::Finished), "{code:?} at {t}");
        for i in 0..dofs {
            let p = output.new_position[i];
            assert!(p <= hi + 1e-11 && p >= lo - 1e-11, "DoF {i} at {p} at {t}");
            highest = highest.max(p);
            let e = output.trajectory.position_extrema(i);
            assert!(e.max <= hi + 1e-11 && e.min >= lo - 1e-11, "{e:?} at {t}, code {code:?}");
        }
        output.pass_to_input(&mut input);
    }
    assert!(highest > hi - 1e-6, "never reached the limit: {highest}");
}

#[test]
fn discrete_durations_and_minimum_duration_are_kept() {
    let mut rng = Rng::new(77);
    let mut traj = Trajectory::new();
    let mut checked = 0;
    for _ in 0..(trials() / 10).max(50) {
        let Some(mut input) = draw(&mut rng, Family::Tight) else { continue };
        input.duration_discretization = lissom_otg::DurationDiscretization::Discrete;
        input.synchronization = Synchronization::Time;
        input.cycle_s = 0.01;
        input.minimum_duration_s = Some(rng.uniform(0.0, 3.0));
        if validate(&input).is_err() {
            continue;
        }
        match plan(&input, &mut traj) {
            Ok(()) => {
                checked += 1;
                let k = traj.duration_s() / 0.01;
                assert!((k - k.round()).abs() < 1e-6, "not whole cycles: {}", traj.duration_s());
                assert!(traj.duration_s() >= input.minimum_duration_s.unwrap() - 1e-9);
                assert!(check_inside(&input, &traj, 0.0) <= 1e-9);
                check_target(&input, &traj);
            }
            Err(PlanError::PositionLimits { .. } | PlanError::PositionLimitUnavoidable { .. }) => {}
            Err(e) => panic!("{e} for {input:?}"),
        }
    }
    assert!(checked > 10, "{checked}");
}

/// Largest excess over the limits at the exact position extrema of every waypoint segment.
fn waypoint_excess(wt: &lissom_otg::WaypointTrajectory, dofs: usize, lo: f64, hi: f64) -> f64 {
    let mut worst = f64::NEG_INFINITY;
    for k in 0..wt.segment_count() {
        for i in 0..dofs {
            let e = wt.segment(k).position_extrema(i);
            worst = worst.max(e.max - hi).max(lo - e.min);
        }
    }
    worst
}

#[test]
fn waypoints_keep_the_limits_at_every_segment_extremum_and_pass_every_waypoint() {
    // Waypoints close to the upper limit, passed with speed towards it: without the limits
    // some segment swings past the limit (asserted, so the case is active).
    let dofs = 2;
    let (lo, hi) = (-0.1, 0.9005);
    let mut input = Input::new(dofs);
    input.target_position[0] = 0.6;
    input.target_position[1] = 0.0;
    for i in 0..dofs {
        input.max_velocity[i] = 2.0;
        input.max_acceleration[i] = 1.0;
        input.max_jerk[i] = 2.0;
    }
    let waypoints = [0.9, 0.5, 0.2, 0.9];
    let mut free = lissom_otg::WaypointTrajectory::new();
    lissom_otg::plan_waypoints(&input, &waypoints, &mut free).unwrap();
    let free_excess = waypoint_excess(&free, dofs, lo, hi);
    assert!(free_excess > 1e-4, "the case must be active: excess {free_excess}");
    input.min_position = Some([lo; MAX_DOFS]);
    input.max_position = Some([hi; MAX_DOFS]);
    let mut wt = lissom_otg::WaypointTrajectory::new();
    lissom_otg::plan_waypoints(&input, &waypoints, &mut wt).unwrap();
    let excess = waypoint_excess(&wt, dofs, lo, hi);
    assert!(excess <= 1e-12, "limit left by {excess}");
    assert!(wt.segment_count() == waypoints.len() / dofs + 1, "{}", wt.segment_count());
    for k in 0..wt.segment_count() {
        let seg = wt.segment(k);
        for i in 0..dofs {
            let (p, _, _, _) = seg.profile(i).at(seg.profile(i).duration());
            let want =
                if k < waypoints.len() / dofs { waypoints[k * dofs + i] } else { input.target_position[i] };
            assert!((p - want).abs() <= 1e-9, "segment {k} DoF {i} ends at {p}, not {want}");
        }
    }
}

#[test]
fn the_hardest_brake_keeps_the_velocity_limits() {
    // Moving up at 0.99 and already decelerating at -1.99 (limits: v 1, a 2, jerk 1). Holding
    // a = -2 until the velocity is zero would stop at 0.245 but then leave the velocity limit
    // (unwinding a = -2 at jerk 1 gains 2 in velocity); keeping it, no motion turns below
    // 0.271 (the oracle). A limit at 0.26 is crossed, whatever the plan.
    let (vmax, amax, jerk) = (1.0, 2.0, 1.0);
    let stop_plain = hardest_stop_reach_up(0.0, 0.99, -1.99, -amax, jerk, f64::NEG_INFINITY);
    let stop = hardest_stop_reach_up(0.0, 0.99, -1.99, -amax, jerk, -vmax);
    assert!(stop_plain < 0.25 && stop > 0.27, "{stop_plain} {stop}");
    let mut input = one_dof(0.0, 0.99, 0.0, -10.0, 0.26);
    input.current_acceleration[0] = -1.99;
    input.max_velocity[0] = vmax;
    input.max_acceleration[0] = amax;
    input.max_jerk[0] = jerk;
    let mut traj = Trajectory::new();
    match plan(&input, &mut traj) {
        Err(PlanError::PositionLimitUnavoidable { dof: 0, limit, reach, two_sided: false }) => {
            assert_eq!(limit, 0.26);
            assert!((reach - stop).abs() <= 1e-9, "reach {reach} vs {stop}");
            assert!(traj.position_extrema(0).max <= reach + 1e-9, "{:?}", traj.position_extrema(0));
            check_target(&input, &traj);
        }
        other => panic!("expected an unavoidable crossing, got {other:?}"),
    }
    assert!(kinematic_excess(&input, &traj) <= 1e-9);
    // With the limit at 0.28 it can stop inside, and does.
    input.max_position = Some([0.28; MAX_DOFS]);
    assert_eq!(plan(&input, &mut traj), Ok(()));
    assert!(check_inside(&input, &traj, 0.0) <= 1e-12);
    assert!(kinematic_excess(&input, &traj) <= 1e-9);
    // The same state as a target's arrival, time reversed (velocity negated): arriving at 0
    // moving down at 0.99 and decelerating at 1.99 it must have come from above 0.271.
    let mut target = one_dof(-1.0, 0.0, 0.0, -10.0, 0.26);
    target.target_velocity[0] = -0.99;
    target.target_acceleration[0] = -1.99;
    target.max_velocity[0] = vmax;
    target.max_acceleration[0] = amax;
    target.max_jerk[0] = jerk;
    assert!(matches!(
        validate(&target),
        Err(InputError::TargetPositionLimitUnreachable { dof: 0, limit, .. }) if limit == 0.26
    ));
    target.max_position = Some([0.28; MAX_DOFS]);
    assert_eq!(validate(&target), Ok(()));
    assert_eq!(plan(&target, &mut traj), Ok(()));
    assert!(check_inside(&target, &traj, 0.0) <= 1e-12);
    assert!(kinematic_excess(&target, &traj) <= 1e-9);
    check_target(&target, &traj);
}

fn waypoint_trials() -> usize {
    std::env::var("LISSOM_POSLIM_WAYPOINT_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(25)
}

/// A waypoint problem with position limits close around its waypoints: the current and target
/// states of `full_state` (or at rest), `k` waypoints near the straight line, and limits a
/// little outside every waypoint and everything the current state and the target need to
/// come to rest (so every problem has a trajectory: `certified_feasible`). `None` if the draw
/// is not certified.
fn draw_waypoint_problem(rng: &mut Rng, sync: Synchronization) -> Option<(Input, Vec<f64>)> {
    let dofs = 1 + (rng.next_u64() % 4) as usize;
    let k = 1 + (rng.next_u64() % 4) as usize;
    let rest = rng.unit() < 0.3;
    let mut input = full_state(rng, dofs, rest);
    input.synchronization = sync;
    let mut w = vec![0.0; k * dofs];
    for i in 0..k {
        let s = (i + 1) as f64 / (k + 1) as f64;
        for j in 0..dofs {
            let (p0, pf) = (input.current_position[j], input.target_position[j]);
            w[i * dofs + j] = p0 + s * (pf - p0) + rng.uniform(-1.5, 1.5);
        }
    }
    let (mut lo, mut hi) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS]);
    for j in 0..dofs {
        let lim = Lim::of(&input, j);
        let (p0, v0, a0) =
            (input.current_position[j], input.current_velocity[j], input.current_acceleration[j]);
        let (pf, vf, af) = (input.target_position[j], input.target_velocity[j], input.target_acceleration[j]);
        let (mut s_lo, mut s_hi) = (p0.min(pf), p0.max(pf));
        for i in 0..k {
            s_lo = s_lo.min(w[i * dofs + j]);
            s_hi = s_hi.max(w[i * dofs + j]);
        }
        for (p, v, a, lim) in [(p0, v0, a0, lim), (pf, -vf, af, lim.reversed())] {
            if let Some((l, h)) = gentle_stop(p, v, a, lim) {
                s_lo = s_lo.min(l);
                s_hi = s_hi.max(h);
            }
        }
        let span = s_hi - s_lo + 0.1;
        lo[j] = s_lo - rng.uniform(0.0005, 0.03) * span;
        hi[j] = s_hi + rng.uniform(0.0005, 0.03) * span;
    }
    input.min_position = Some(lo);
    input.max_position = Some(hi);
    (validate(&input).is_ok() && certified_feasible(&input)).then_some((input, w))
}

/// Every waypoint passed within 1e-9, continuity at every joint, the limits held at the exact
/// position extrema of every DoF and at dense samples (position, velocity, acceleration), the
/// target reached (the caller counts whether the limits were active).
fn check_waypoint_plan(input: &Input, w: &[f64], wt: &lissom_otg::WaypointTrajectory) {
    let n = input.dofs;
    let k = w.len() / n;
    let (lo, hi) = (input.min_position.unwrap(), input.max_position.unwrap());
    assert_eq!(wt.segment_count(), k + 1);
    let mut state = [[0.0; MAX_DOFS]; 4];
    for i in 0..k {
        let [p, v, a, j] = &mut state;
        wt.at(wt.waypoint_time_s(i), p, v, a, j);
        for d in 0..n {
            let want = w[i * n + d];
            assert!(
                (p[d] - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "waypoint {i} DoF {d}: {} vs {want}",
                p[d]
            );
        }
    }
    for s in 0..k {
        let (before, after) = (wt.segment(s), wt.segment(s + 1));
        let (mut e, mut b) = ([[0.0; MAX_DOFS]; 4], [[0.0; MAX_DOFS]; 4]);
        {
            let [p, v, a, j] = &mut e;
            before.at(before.duration_s(), p, v, a, j);
        }
        {
            let [p, v, a, j] = &mut b;
            after.at(0.0, p, v, a, j);
        }
        for d in 0..n {
            for q in 0..3 {
                assert!(
                    (e[q][d] - b[q][d]).abs() <= 1e-9 * (1.0 + e[q][d].abs()),
                    "joint {s} DoF {d}: {:?} vs {:?}",
                    (e[0][d], e[1][d], e[2][d]),
                    (b[0][d], b[1][d], b[2][d])
                );
            }
        }
    }
    for d in 0..n {
        let x = wt.position_extrema(d);
        assert!(
            x.min >= lo[d] - 1e-9 && x.max <= hi[d] + 1e-9,
            "DoF {d} extrema {x:?} vs [{}, {}]",
            lo[d],
            hi[d]
        );
    }
    let samples = 2000;
    let (vlim, alim) = (
        |d: usize| (input.vmin(d), input.max_velocity[d]),
        |d: usize| (input.amin(d), input.max_acceleration[d]),
    );
    for m in 0..=samples {
        let t = wt.duration_s() * m as f64 / samples as f64;
        let [p, v, a, j] = &mut state;
        wt.at(t, p, v, a, j);
        for d in 0..n {
            let ((vl, vh), (al, ah)) = (vlim(d), alim(d));
            // The last segment's DoFs may end early (synchronization `None`): from there on
            // they keep the target velocity and acceleration, which is no longer this plan.
            let last = wt.segment(k);
            if t - wt.segment_start_s(k) > last.profile(d).duration() {
                continue;
            }
            assert!(p[d] >= lo[d] - 1e-9 && p[d] <= hi[d] + 1e-9, "DoF {d} at {} at t = {t}", p[d]);
            assert!(
                v[d] >= vl * (1.0 + 1e-9) - 1e-9 && v[d] <= vh * (1.0 + 1e-9) + 1e-9,
                "DoF {d} v {}",
                v[d]
            );
            assert!(
                a[d] >= al * (1.0 + 1e-9) - 1e-9 && a[d] <= ah * (1.0 + 1e-9) + 1e-9,
                "DoF {d} a {}",
                a[d]
            );
        }
    }
    check_target(input, wt.segment(k));
}

#[test]
fn random_waypoint_problems_keep_the_limits_in_every_synchronization() {
    let mut free = Box::new(lissom_otg::WaypointTrajectory::new());
    let mut wt = Box::new(lissom_otg::WaypointTrajectory::new());
    for (s, sync) in [
        Synchronization::None,
        Synchronization::TimeIfNecessary,
        Synchronization::Time,
        Synchronization::Phase,
    ]
    .into_iter()
    .enumerate()
    {
        let mut rng = Rng::new(0x3a7e_0000 + s as u64);
        let (mut planned, mut active, mut draws) = (0, 0, 0);
        while planned < waypoint_trials() {
            draws += 1;
            assert!(draws < 50 * waypoint_trials(), "{sync:?}: too few certified draws");
            let Some((input, w)) = draw_waypoint_problem(&mut rng, sync) else { continue };
            if let Err(e) = lissom_otg::plan_waypoints(&input, &w, &mut wt) {
                panic!("{sync:?}: {e} for {input:?} through {w:?}");
            }
            planned += 1;
            check_waypoint_plan(&input, &w, &wt);
            // Active: without the limits the same waypoints are passed outside them.
            let open = unconstrained(&input);
            lissom_otg::plan_waypoints(&open, &w, &mut free).unwrap();
            let (lo, hi) = (input.min_position.unwrap(), input.max_position.unwrap());
            let outside = (0..input.dofs).any(|d| {
                let x = free.position_extrema(d);
                x.min < lo[d] - 1e-9 || x.max > hi[d] + 1e-9
            });
            active += usize::from(outside);
        }
        eprintln!(
            "waypoints with position limits, {sync:?}: {planned} planned ({draws} draws), {active} active"
        );
        assert!(active * 10 >= planned, "{sync:?}: limits active in only {active} of {planned}");
    }
}
