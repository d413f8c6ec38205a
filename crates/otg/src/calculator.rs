//! Planning: from an [`Input`] to a synchronized [`Trajectory`].
//!
//! 1. **Brake** (`brake.rs`): a DoF whose current state is outside its limits first brakes
//!    back into them.
//! 2. **Feasible durations** (`block.rs`): for each DoF, the set of durations it can end in,
//!    `[t_min, inf)` minus up to two blocked gaps, from the reachable interval of
//!    `step1.rs`.
//! 3. **Synchronization**: the smallest duration that every synchronized DoF can make, among
//!    the DoFs' minima, the right ends of their gaps and the minimum duration (rounded up to
//!    whole cycles when durations are discrete).
//! 4. **Fixed-duration profiles** (`step2.rs`) for every DoF at that duration; with phase
//!    synchronization, collinear problems instead scale the limiting DoF's profile.

use crate::block::{analyze, analyze_until, Feasible};
use crate::brake::{position_brake, position_brake_with, velocity_brake, Strategy};
use crate::dof::DofProblem;
use crate::input::{ControlInterface, DurationDiscretization, Input, Synchronization, MAX_DOFS};
use crate::polish::{end_error, polish, EndTarget};
use crate::profile::Profile;
use crate::shape::{Shape, BLEND_CAP};
use crate::step2::shape_at;
use crate::trajectory::Trajectory;
use crate::validate::{validate, PlanError};
use crate::velocity::Limits;
use lissom_math::{tol, Real};

/// Per-DoF working data.
#[derive(Clone, Copy)]
struct Dof {
    brake: Shape,
    brake_s: Real,
    problem: DofProblem,
    /// The feasible durations; `None` until needed. A synchronized DoF is analyzed only when
    /// the common duration found so far is not feasible for it: most DoFs of a multi-DoF
    /// problem are not limiting, and checking one duration costs two closed-form reaches
    /// where the analysis costs a scan.
    feasible: Option<Feasible>,
    /// Joins the common duration.
    synchronized: bool,
    /// Order of analysis: likely limiting DoFs first (see [`DofProblem::duration_guess`]).
    guess: Real,
    /// Main-profile duration to use instead of the common one, when the common one misses
    /// this DoF's feasible set by round-off only (see [`within_round_off`]).
    own_end: Option<Real>,
    /// Planned directly although its state must overshoot a velocity limit if it stopped
    /// (see `direct` in [`plan_unconstrained`]), with durations that do not reach arbitrarily
    /// far: the synchronization brakes it first when the common duration is past them.
    may_brake: bool,
    /// Its own minimum without the brake (`INFINITY` when it brakes from the start).
    direct_min: Real,
}

/// Plan the time-optimal synchronized trajectory for `input` into `trajectory`.
///
/// With position limits (`Input::min_position`, `max_position`) the trajectory stays inside
/// them; `position_limits.rs` describes how.
///
/// On error `trajectory` is left in an unspecified but valid state, except for
/// [`PlanError::PositionLimitUnavoidable`], after which it holds the braking trajectory
/// ([`PlanError::trajectory_usable`]).
pub fn plan(input: &Input, trajectory: &mut Trajectory) -> Result<(), PlanError> {
    trajectory.position_limit_recovery_s = None;
    plan_unconstrained(input, trajectory)?;
    if input.has_position_limits() {
        crate::position_limits::enforce(input, trajectory)?;
    }
    Ok(())
}

/// [`plan`] without the position limits: the time-optimal trajectory under the velocity,
/// acceleration and jerk limits only.
pub(crate) fn plan_unconstrained(input: &Input, trajectory: &mut Trajectory) -> Result<(), PlanError> {
    validate(input)?;
    let n = input.dofs;
    let velocity_interface = input.control_interface == ControlInterface::Velocity;
    let mut dofs: [Option<Dof>; MAX_DOFS] = [None; MAX_DOFS];
    trajectory.dofs = n;
    for i in 0..n {
        let (p0, v0, a0) =
            (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
        trajectory.profiles[i] = Profile::start(p0, v0, a0);
        trajectory.independent_min_durations_s[i] = 0.0;
        trajectory.pending_min_durations[i] = None;
        if !input.enabled[i] {
            continue;
        }
        let lim = Limits {
            vmax: input.max_velocity[i],
            vmin: input.vmin(i),
            amax: input.max_acceleration[i],
            amin: input.amin(i),
            jerk: input.max_jerk[i],
        };
        let (vf, af, pf) = (input.target_velocity[i], input.target_acceleration[i], input.target_position[i]);
        let synchronized = match input.synchronization {
            Synchronization::None => false,
            Synchronization::TimeIfNecessary => !(vf == 0.0 && af == 0.0),
            Synchronization::Time | Synchronization::Phase => true,
        };
        // Phase synchronization compares every DoF's minimum, so it analyzes them all.
        let lazy = synchronized && input.synchronization != Synchronization::Phase;
        let mut brake = braking_of(input, i, &lim);
        // A state inside the limits whose only fault is that a full-jerk stop would overshoot
        // the velocity limit can still be on a valid way to its target (every state close to
        // the end of a trajectory towards a target arriving with acceleration is such a
        // state). Such a DoF plans without the brake when the durations it can then end in
        // reach arbitrarily far (so that it can synchronize); otherwise it brakes first.
        let mut direct = None;
        // (Only for the velocity: an acceleration over its limit, even by round-off, always
        // takes the brake's ramp back.)
        if !brake.is_empty()
            && !velocity_interface
            && within_limits(v0, a0, &lim)
            && a0 <= lim.amax
            && a0 >= lim.amin
        {
            let p = DofProblem::new(v0, a0, vf, af, pf - p0, lim, false).with_goal_scale(p0.abs() + pf.abs());
            // An unsynchronized DoF ends at its own minimum, so it only needs that duration
            // (a state sampled on the last ramp into a target with acceleration has a feasible
            // window of 1e-12 s and then nothing: the brake would take seconds instead).
            let own_end_feasible = |f: &Feasible| {
                let end = f.t_min.max(input.minimum_duration_s.unwrap_or(0.0));
                !synchronized
                    && input.duration_discretization == DurationDiscretization::Continuous
                    && f.contains(end) == Some(true)
            };
            if let Some(f) = analyze(&p) {
                if f.reaches_infinity() || own_end_feasible(&f) {
                    direct = Some((p, f, false));
                } else if synchronized && input.duration_discretization == DurationDiscretization::Continuous
                {
                    // Its window of durations may hold the common one (the state is on the
                    // last ramp of a trajectory into a target with acceleration); if not, the
                    // synchronization switches it to the brake.
                    direct = Some((p, f, true));
                }
            }
        }
        let (may_brake, direct_min) = match &direct {
            Some((_, f, may_brake)) => (*may_brake, f.t_min),
            None => (false, Real::INFINITY),
        };
        let (problem, feasible) = match direct {
            Some((p, f, _)) => {
                brake = Shape::new();
                (p, Some(f))
            }
            None if lazy && brake.is_empty() => (after_brake(&brake, input, i, &lim), None),
            None => {
                let (b, p, f) =
                    best_brake(brake, input, i, &lim).ok_or(PlanError::ExtremalProfile { dof: i })?;
                brake = b;
                (p, Some(f))
            }
        };
        let brake_s = brake.duration();
        let guess = brake_s + feasible.map_or_else(|| problem.duration_guess(), |f| f.t_min);
        dofs[i] = Some(Dof {
            brake,
            brake_s,
            problem,
            feasible,
            synchronized,
            guess,
            own_end: None,
            may_brake,
            direct_min,
        });
    }

    let round = |t: Real| -> Real {
        match input.duration_discretization {
            DurationDiscretization::Continuous => t,
            DurationDiscretization::Discrete => {
                let c = input.cycle_s;
                let k = (t / c - 1e-9).ceil().max(0.0);
                k * c
            }
        }
    };
    let minimum = input.minimum_duration_s.unwrap_or(0.0);

    // The common duration: the smallest that every synchronized DoF can end in. It only ever
    // moves up, each time to the next duration some DoF can end in, so it never passes over
    // a common one; it is found when a whole pass leaves it unchanged.
    let mut t_sync: Real = 0.0;
    // Every synchronized DoF was checked feasible at `t_sync` directly (the window-end case
    // of the synchronization): none is held at its analyzed minimum, which may lie a
    // round-off above.
    let mut checked_at_t = false;
    let mut order = [0usize; MAX_DOFS];
    let mut m = 0;
    for (i, d) in dofs[..n].iter().enumerate() {
        if d.is_some_and(|d| d.synchronized) {
            order[m] = i;
            m += 1;
        }
    }
    if m > 0 {
        let guess = |i: usize| dofs[i].map_or(0.0, |d| d.guess);
        // Insertion sort, likely limiting DoF first: the others are then mostly checked at
        // the duration it sets and never analyzed.
        for k in 1..m {
            let mut j = k;
            while j > 0 && guess(order[j - 1]) < guess(order[j]) {
                order.swap(j - 1, j);
                j -= 1;
            }
        }
        // Every analyzed DoF's own minimum bounds the common duration from below: with
        // time-if-necessary the DoFs heading for a target at rest are not synchronized, but
        // the moving ones still end with the slowest of all (as in Ruckig), not before it.
        let known = dofs[..n].iter().flatten();
        let mut t =
            round(known.filter_map(|d| d.feasible.map(|f| d.brake_s + f.t_min)).fold(minimum, Real::max));
        let mut found = false;
        // A pass that moves `t` has crossed some DoF's minimum or the end of one of its gaps
        // (at most MAX_BLOCKS each), so this ends.
        // DoFs checked in a row at the current `t` (the one that moved it counts when `t` is
        // exactly the duration it found, so it is not checked again).
        let mut accepted = 0;
        // (A DoF switched to its brake counts once more per DoF.)
        // (A braked DoF's gaps are those of any of its BRAKES brakes.)
        'passes: for _ in 0..(MAX_DOFS * (BRAKES * crate::block::MAX_BLOCKS + 3)) {
            for &i in &order[..m] {
                if accepted == m {
                    found = true;
                    break 'passes;
                }
                let Some(d) = dofs[i].as_mut() else { continue };
                let t_main = t - d.brake_s;
                let mut resume = next_feasible(d, t_main).map_err(|e| at_dof(e, i))?;
                d.own_end = None;
                if resume > t_main {
                    if let Some(end) = within_round_off(d, t_main) {
                        // Feasible within the goal tolerance there: that is what feasible
                        // means, so it is also the DoF's own minimum if below the analyzed.
                        if let Some(f) = d.feasible.as_mut() {
                            f.t_min = f.t_min.min(end);
                        }
                        d.own_end = (end != t_main).then_some(end);
                        resume = t_main;
                    }
                }
                let mut r = if resume > t_main { round(d.brake_s + resume) } else { t };
                // Blocked, but feasible a round-off below `t`: the edges of the DoFs' feasible
                // sets are each found only to round-off, so the one that set `t` may lie that
                // much too high, past the end of this DoF's window. The window's end (bisected)
                // is the common duration when every DoF is feasible there (checked directly,
                // with the goal tolerance).
                // Or every synchronized DoF ends within round-off of `t` (each edge found only
                // to round-off, and the DoFs on the last ramps of a trajectory replanned every
                // cycle each carry their own): `t`, or the latest of those edges, with each DoF
                // not feasible there ending at its nearest feasible duration.
                if r > t && input.duration_discretization == DurationDiscretization::Continuous {
                    let joined = common_window_end(&dofs, &order[..m], i, t, minimum)
                        .or_else(|| ends_near(&dofs, &order[..m], i, t, minimum));
                    if let Some((t_joined, ends)) = joined {
                        for (e, end) in dofs.iter_mut().zip(ends) {
                            if let Some(e) = e {
                                e.own_end = end;
                            }
                        }
                        t = t_joined;
                        found = true;
                        checked_at_t = true;
                        break 'passes;
                    }
                }
                let Some(d) = dofs[i].as_mut() else { continue };
                if r > t && d.may_brake {
                    // The direct window is past: braking first may end sooner.
                    if let Some((brake, problem, f)) =
                        best_brake(braking_of(input, i, &d.problem.lim), input, i, &d.problem.lim)
                    {
                        let brake_s = brake.duration();
                        let mut alt = Dof {
                            brake,
                            brake_s,
                            problem,
                            feasible: Some(f),
                            synchronized: true,
                            guess: d.guess,
                            own_end: None,
                            may_brake: false,
                            direct_min: d.direct_min,
                        };
                        let alt_resume = next_feasible(&mut alt, t - brake_s).map_err(|e| at_dof(e, i))?;
                        let alt_r = if alt_resume > t - brake_s { round(brake_s + alt_resume) } else { t };
                        if alt_r < r {
                            *d = alt;
                            r = alt_r;
                            resume = alt_resume;
                        } else {
                            d.may_brake = false;
                        }
                    }
                }
                if r > t && d.brake_s > 0.0 && !velocity_interface {
                    // Blocked at `t` after its brake: another brake leaves a different set of
                    // durations, which may hold `t` or a sooner one (the brake with the least
                    // minimum is not always the one that synchronizes soonest).
                    if let Some((alt, alt_r, alt_resume)) = other_brake(d, input, i, t, r, round) {
                        *d = alt;
                        r = alt_r;
                        resume = alt_resume;
                    }
                }
                if r <= t && resume > t - d.brake_s {
                    // Feasible from `resume` on, which `t - brake_s` misses by the round-off of
                    // the subtraction only: the main profile lasts `resume`.
                    d.own_end = Some(resume);
                }
                if r > t {
                    t = r;
                    accepted = usize::from(d.brake_s == 0.0 && t == resume);
                } else {
                    accepted += 1;
                }
            }
            if accepted == m {
                found = true;
                break;
            }
        }
        if !found {
            return Err(PlanError::Synchronization { dof: 0, duration_s: t });
        }
        t_sync = t;
    }
    // Each DoF's own minimum: known when analyzed, else computed on request from the spec.
    for i in 0..n {
        let Some(d) = &dofs[i] else { continue };
        let (value, pending) = match d.feasible {
            Some(f) => ((d.brake_s + f.t_min).min(d.direct_min), None),
            // Not analyzed: the DoF was checked feasible at the common duration, which bounds
            // its own minimum (the analysis may place it a round-off above, where tiny motions
            // leave a wide range of durations within the end-state tolerance).
            None => (d.brake_s, Some((d.problem.spec(), t_sync - d.brake_s))),
        };
        trajectory.independent_min_durations_s[i] = value;
        trajectory.pending_min_durations[i] = pending;
    }
    if t_sync > tol::MAX_DURATION_S {
        return Err(PlanError::Duration { duration_s: t_sync, max_s: tol::MAX_DURATION_S });
    }

    let phase = input.synchronization == Synchronization::Phase && try_phase(&dofs[..n], t_sync, trajectory);
    // Where each DoF's main profile starts (after its brake); phase profiles have no brake.
    let mut main_from = [0; MAX_DOFS];
    // DoFs whose profile ends in a padding piece (see below).
    let mut padded = [false; MAX_DOFS];
    if !phase {
        for i in 0..n {
            let Some(d) = &mut dofs[i] else { continue };
            let t_main = if d.synchronized {
                t_sync - d.brake_s
            } else {
                let t_min = d.feasible.map_or(0.0, |f| f.t_min);
                settle(d, round(d.brake_s + t_min).max(minimum) - d.brake_s)?
            };
            // `(brake + t_min) - brake` may round below `t_min`.
            let t_main = match d.feasible {
                Some(f) if !(checked_at_t && d.synchronized) => t_main.max(f.t_min),
                _ => t_main,
            };
            let t_main = if d.synchronized { d.own_end.unwrap_or(t_main) } else { t_main };
            let main = shape_at(&d.problem, t_main)
                .or_else(|| {
                    // Only where the synchronization took the earliest duration for it (see
                    // `within_round_off`).
                    let slack = tol::SYNC_END * t_main.max(1.0);
                    d.problem
                        .earliest_profile_within(tol::EARLIEST_GOAL)
                        .filter(|s| (s.duration() - t_main).abs() <= slack)
                })
                .ok_or(PlanError::Synchronization { dof: i, duration_s: t_main + d.brake_s })?;
            let prof = &mut trajectory.profiles[i];
            if !d.brake.pieces().all(|(t, j)| prof.push(t, j)) {
                return Err(PlanError::Synchronization { dof: i, duration_s: t_sync });
            }
            main_from[i] = prof.len();
            if !main.pieces().all(|(t, j)| prof.push(t, j)) {
                return Err(PlanError::Synchronization { dof: i, duration_s: t_sync });
            }
            // A synchronized DoF that ends a round-off before the others (`own_end`) holds its
            // end acceleration until the common end; the polish below takes the end state's
            // change out again. Its profile then ends exactly with the others, and a state
            // sampled from it next cycle lies on a trajectory that ends there too: without it
            // the DoFs' ends drift apart, replan by replan.
            let pad = t_sync - d.brake_s - main.duration();
            if d.synchronized && pad > 0.0 && pad <= tol::SYNC_NEAR * t_sync.max(1.0) {
                padded[i] = prof.push(pad, 0.0);
            }
        }
    }
    for i in 0..n {
        let Some(d) = &dofs[i] else { continue };
        let target = EndTarget {
            p: (!velocity_interface).then_some(input.target_position[i]),
            v: input.target_velocity[i],
            a: input.target_acceleration[i],
        };
        let prof = &mut trajectory.profiles[i];
        if padded[i] {
            let mut unpadded = *prof;
            unpadded.truncate(prof.len() - 1);
            polish(prof, main_from[i], target, &d.problem.lim);
            // The padding's change of the end state could not be polished out (a profile on
            // its limits): it ends that round-off early instead, exactly in its target.
            if end_error(prof, target) > d.problem.goal_tolerance() {
                *prof = unpadded;
                polish(prof, main_from[i], target, &d.problem.lim);
            }
        } else {
            polish(prof, main_from[i], target, &d.problem.lim);
        }
    }
    trajectory.duration_s = trajectory.profiles[..n].iter().map(Profile::duration).fold(t_sync, Real::max);
    if trajectory.duration_s > tol::MAX_DURATION_S {
        return Err(PlanError::Duration { duration_s: trajectory.duration_s, max_s: tol::MAX_DURATION_S });
    }
    Ok(())
}

/// The brake DoF `i` takes from its current state (before choosing among the variants).
fn braking_of(input: &Input, i: usize, lim: &Limits) -> Shape {
    let (v0, a0) = (input.current_velocity[i], input.current_acceleration[i]);
    if input.control_interface == ControlInterface::Velocity {
        velocity_brake(a0, lim)
    } else {
        position_brake(v0, a0, lim)
    }
}

/// DoF `i`'s problem after `brake`.
fn after_brake(brake: &Shape, input: &Input, i: usize, lim: &Limits) -> DofProblem {
    let (p0, v0, a0) = (input.current_position[i], input.current_velocity[i], input.current_acceleration[i]);
    let (vf, af, pf) = (input.target_velocity[i], input.target_acceleration[i], input.target_position[i]);
    let velocity_interface = input.control_interface == ControlInterface::Velocity;
    let after = brake.run(v0, a0);
    DofProblem::new(after.v, after.a, vf, af, pf - (p0 + after.p), *lim, velocity_interface)
        .with_goal_scale(if velocity_interface { v0.abs() } else { p0.abs() + pf.abs() })
}

/// Of `brake` and (position interface, a non-empty brake) the other ways back inside the
/// limits, the one that arrives first, with the problem after it and its minimum (only the
/// minimum is needed up front; gaps above it are looked up when a candidate duration lands
/// beyond what this scan classified).
fn best_brake(
    mut brake: Shape,
    input: &Input,
    i: usize,
    lim: &Limits,
) -> Option<(Shape, DofProblem, Feasible)> {
    let plan_after = |b: &Shape| {
        let p = after_brake(b, input, i, lim);
        analyze_until(&p, true).map(|f| (p, f))
    };
    let mut best = plan_after(&brake);
    if !brake.is_empty() && input.control_interface == ControlInterface::Position {
        let (v0, a0) = (input.current_velocity[i], input.current_acceleration[i]);
        for strategy in [Strategy::Fastest, Strategy::Gentle] {
            let other = position_brake_with(v0, a0, lim, strategy);
            if other == brake {
                continue;
            }
            if let Some((p, f)) = plan_after(&other) {
                let total = |b: &Shape, f: &Feasible| b.duration() + f.t_min;
                if best.as_ref().is_none_or(|(_, bf)| total(&other, &f) < total(&brake, bf)) {
                    best = Some((p, f));
                    brake = other;
                }
            }
        }
    }
    best.map(|(p, f)| (brake, p, f))
}

/// The common duration just below `t`, where DoF `i` is blocked at `t` but feasible a
/// round-off below: the end of its window, or, where some other DoF is not feasible there, the
/// end of that DoF's window (and so on, at most once per DoF), when every synchronized DoF
/// (`order`) is feasible there (checked directly, with the goal tolerance). A DoF feasible
/// only within [`tol::SYNC_END`] of it ends there instead: the main-profile durations of such
/// DoFs are returned alongside.
fn common_window_end(
    dofs: &[Option<Dof>],
    order: &[usize],
    i: usize,
    t: Real,
    minimum: Real,
) -> Option<(Real, [Option<Real>; MAX_DOFS])> {
    let end_of = |j: usize, t: Real| {
        let d = dofs[j].as_ref()?;
        window_end_below(d, t - d.brake_s).map(|w| d.brake_s + w)
    };
    let feasible_at = |e: &Dof, t: Real| {
        let t_main = t - e.brake_s;
        t_main >= 0.0 && e.problem.feasible(t_main)
    };
    let mut ends = [None; MAX_DOFS];
    let mut t_down = end_of(i, t)?;
    for _ in 0..2 * order.len() {
        if t_down < minimum {
            return None;
        }
        let blocking = order
            .iter()
            .copied()
            .find(|&j| ends[j].is_none() && dofs[j].as_ref().is_some_and(|e| !feasible_at(e, t_down)));
        let Some(j) = blocking else { return Some((t_down, ends)) };
        if let Some(w) = end_of(j, t_down) {
            t_down = w;
            ends = [None; MAX_DOFS];
            continue;
        }
        // Not feasible at all just below: maybe a round-off beside it.
        let e = dofs[j].as_ref()?;
        let slack = tol::SYNC_END * t_down.max(1.0);
        let beside = [1e-3, 1e-2, 1e-1, 1.0]
            .into_iter()
            .flat_map(|s| [t_down + s * slack, t_down - s * slack])
            .find(|&t_j| feasible_at(e, t_j))?;
        ends[j] = Some(beside - e.brake_s);
    }
    None
}

/// The common duration at or just above `t` where DoF `i` and maybe other synchronized DoFs
/// (`order`) are not feasible at `t` but each has a feasible duration within
/// [`tol::SYNC_NEAR`] of it (less where its target moves fast: see [`near_edge`]): the latest
/// of those durations, with the main-profile durations of the DoFs that end before it (`None`
/// for the others). Those DoFs' profiles are padded to the common end.
fn ends_near(
    dofs: &[Option<Dof>],
    order: &[usize],
    i: usize,
    t: Real,
    minimum: Real,
) -> Option<(Real, [Option<Real>; MAX_DOFS])> {
    if t < minimum {
        return None;
    }
    // DoF `i` (blocked at `t`, analyzed) first: it rules out the usual move of `t` cheaply.
    let mut t_end = t;
    for j in core::iter::once(i).chain(order.iter().copied().filter(|&j| j != i)) {
        let Some(d) = dofs[j].as_ref() else { continue };
        let t_main = t - d.brake_s;
        if j != i && t_main >= 0.0 && d.problem.feasible(t_main) {
            continue;
        }
        t_end = t_end.max(d.brake_s + near_edge(d, t_main, false)?);
    }
    // At the latest of them every DoF ends there or a little before.
    let mut ends = [None; MAX_DOFS];
    for &j in order {
        let Some(d) = dofs[j].as_ref() else { continue };
        let t_main = t_end - d.brake_s;
        if t_main >= 0.0 && d.problem.feasible(t_main) {
            continue;
        }
        ends[j] = Some(near_edge(d, t_main, true)?);
    }
    Some((t_end, ends))
}

/// DoF `d`'s feasible duration nearest to `t_main` (not above it with `below`), within
/// [`tol::SYNC_NEAR`] of it and within the time in which its target state moves by
/// [`tol::SYNC_NEAR_STATE`] (the padding at the end of its profile changes its end state by
/// that much before the polish).
fn near_edge(d: &Dof, t_main: Real, below: bool) -> Option<Real> {
    let speed = 1.0 + d.problem.vf.abs() + d.problem.af.abs();
    let slack = (tol::SYNC_NEAR * t_main.max(1.0)).min(tol::SYNC_NEAR_STATE / speed);
    // The edges of its feasible set are its feasible durations nearest to any other.
    let f = match d.feasible {
        Some(f) if f.known_to >= t_main + slack => f,
        Some(f) if f.t_min > t_main + slack => f,
        _ => analyze(&d.problem)?,
    };
    let edges = core::iter::once(f.t_min).chain(f.blocks[..f.n_blocks].iter().flat_map(|&(l, r)| [l, r]));
    // An edge is feasible by construction up to round-off, and where it is an isolated
    // earliest point its reach may be lost to it (the fastest velocity change is the profile
    // then; see `within_round_off`).
    let end_slack = tol::SYNC_END * t_main.max(1.0);
    let holds = |e: Real| {
        d.problem.feasible(e)
            || d.problem
                .earliest_profile_within(tol::EARLIEST_GOAL)
                .is_some_and(|s| (s.duration() - e).abs() <= end_slack)
    };
    edges
        .filter(|&e| (e - t_main).abs() <= slack && !(below && e > t_main) && holds(e))
        .min_by(|a, b| (a - t_main).abs().total_cmp(&(b - t_main).abs()))
}

/// Where DoF `d`'s window of feasible durations ends, when `t_main` is just past it: feasible
/// at a point within [`tol::SYNC_WINDOW`] below `t_main` (that far below, or its analyzed
/// minimum), at `t_main` not (bisected between; `None` if no such point is feasible).
fn window_end_below(d: &Dof, t_main: Real) -> Option<Real> {
    // A point of the window: that far below, or its analyzed minimum (a window can be
    // narrower than the slack).
    let far = t_main - tol::SYNC_WINDOW * t_main.max(1.0);
    let t_min = d.feasible.map_or(far, |f| f.t_min);
    let lo =
        [far, t_min].into_iter().find(|&t| t >= far && t < t_main && t >= 0.0 && d.problem.feasible(t))?;
    let (mut a, mut b) = (lo, t_main);
    for _ in 0..64 {
        let mid = 0.5 * (a + b);
        if !(mid > a && mid < b) {
            break;
        }
        if d.problem.feasible(mid) {
            a = mid;
        } else {
            b = mid;
        }
    }
    Some(a)
}

/// The brake strategies a braked DoF can take (position interface).
const STRATEGIES: [Strategy; 3] = [Strategy::Hold, Strategy::Fastest, Strategy::Gentle];
const BRAKES: usize = STRATEGIES.len();

/// For braked DoF `d` (DoF `i`), blocked at the common duration `t` until `r`: the other brake
/// whose next common duration from `t` is the soonest, if sooner than `r`, as the DoF with
/// that brake, that duration, and its main profile's duration. The DoF's own minimum stays
/// the least over the brakes.
fn other_brake(
    d: &Dof,
    input: &Input,
    i: usize,
    t: Real,
    r: Real,
    round: impl Fn(Real) -> Real,
) -> Option<(Dof, Real, Real)> {
    let lim = d.problem.lim;
    let (v0, a0) = (input.current_velocity[i], input.current_acceleration[i]);
    let own_min = d.feasible.map_or(d.direct_min, |f| d.direct_min.min(d.brake_s + f.t_min));
    let mut best: Option<(Dof, Real, Real)> = None;
    for strategy in STRATEGIES {
        let brake = position_brake_with(v0, a0, &lim, strategy);
        if brake == d.brake {
            continue;
        }
        let problem = after_brake(&brake, input, i, &lim);
        let Some(f) = analyze_until(&problem, true) else { continue };
        let brake_s = brake.duration();
        let mut alt =
            Dof { brake, brake_s, problem, feasible: Some(f), own_end: None, direct_min: own_min, ..*d };
        let Ok(resume) = next_feasible(&mut alt, t - brake_s) else { continue };
        let alt_r = if resume > t - brake_s { round(brake_s + resume) } else { t };
        if alt_r < best.as_ref().map_or(r, |b| b.1) {
            best = Some((alt, alt_r, resume));
        }
    }
    best
}

/// `e` with the index of the DoF it happened at.
fn at_dof(e: PlanError, dof: usize) -> PlanError {
    match e {
        PlanError::ExtremalProfile { .. } => PlanError::ExtremalProfile { dof },
        PlanError::Synchronization { duration_s, .. } => PlanError::Synchronization { dof, duration_s },
        e => e,
    }
}

/// For DoF `d`, whose analysis puts `t_main` just outside its feasible set: the duration it
/// can end in instead, when the miss is round-off. Either `t_main` itself, when it lies within
/// [`tol::SYNC_SLACK`] of an edge of the set (its minimum, or the start of a blocked interval)
/// and the goal is reachable there within the goal tolerance; or, where no profile reaches the
/// end velocity and acceleration at `t_main` at all, that edge, when it is within
/// [`tol::SYNC_END`] of `t_main` (the DoF then ends that much before or after the others).
///
/// Near the end of a trajectory replanned every cycle several DoFs sit on the edges of their
/// feasible sets at once (their remaining profiles are extremal), and those edges, each found
/// to round-off (worse where a gap touches zero tangentially), can miss each other by 1e-16
/// to 1e-11 s; without this the common duration would jump past the next blocked interval,
/// seconds later. The earliest duration with any profile counts as an edge too: a window of
/// feasible durations right at it can be narrower than the scan resolves.
fn within_round_off(d: &Dof, t_main: Real) -> Option<Real> {
    let f = d.feasible?;
    let tol = d.problem.goal_tolerance();
    let edges = [f.t_min, d.problem.earliest()]
        .into_iter()
        .chain(f.blocks[..f.n_blocks].iter().map(|&(left, _)| left));
    let mut nearest: Option<Real> = None;
    for e in edges {
        if (e - t_main).abs() <= tol::SYNC_SLACK * (1.0 + t_main)
            && nearest.is_none_or(|n| (e - t_main).abs() < (n - t_main).abs())
        {
            nearest = Some(e);
        }
    }
    if !(t_main >= 0.0) {
        return None;
    }
    let margin = d.problem.margin(t_main);
    let edge = nearest?;
    if margin >= -tol {
        return Some(t_main);
    }
    let end_slack = tol::SYNC_END * t_main.max(1.0);
    if !(margin == Real::NEG_INFINITY && (edge - t_main).abs() <= end_slack) {
        return None;
    }
    // Right at an edge of profile existence round-off can leave no profile either: step off
    // it by a few ulps.
    let stepped = [0.0, 4.0, 16.0, 64.0]
        .into_iter()
        .map(|k| edge * (1.0 + k * Real::EPSILON))
        .find(|&e| (e - t_main).abs() <= end_slack && d.problem.margin(e) >= -tol);
    // At the earliest duration the only profile is the fastest velocity change itself, and
    // where that duration is an isolated point of profile existence the reach there is lost
    // to round-off altogether: take that profile when it hits the goal.
    stepped.or_else(|| {
        let shape = d.problem.earliest_profile_within(tol::EARLIEST_GOAL)?;
        let t = shape.duration();
        ((t - t_main).abs() <= end_slack).then_some(t)
    })
}

/// Velocity and acceleration within their limits (round-off allowed).
fn within_limits(v: Real, a: Real, lim: &Limits) -> bool {
    let (v_eps, a_eps) = lim.round_off();
    v <= lim.vmax + v_eps && v >= lim.vmin - v_eps && a <= lim.amax + a_eps && a >= lim.amin - a_eps
}

/// The first duration >= `t_main` that DoF `d` can end in. A DoF not analyzed yet is first
/// checked at `t_main` itself and analyzed only if that fails.
fn next_feasible(d: &mut Dof, t_main: Real) -> Result<Real, PlanError> {
    if d.feasible.is_none() {
        // Without the goal tolerance: where the reach barely moves with the duration (tiny
        // motions) a tolerant check would accept durations well below the DoF's own minimum.
        // A duration rejected only by round-off is accepted by `settle` after the analysis.
        if t_main >= 0.0 && d.problem.margin(t_main) >= 0.0 {
            return Ok(t_main);
        }
        d.feasible = Some(analyze_until(&d.problem, true).ok_or(PlanError::ExtremalProfile { dof: 0 })?);
    }
    settle(d, t_main)
}

/// The first duration >= `t_main` that DoF `d` can end in, completing its analysis when the
/// quick scan (which stops at the minimum) did not reach that far.
fn settle(d: &mut Dof, t_main: Real) -> Result<Real, PlanError> {
    let mut f = match d.feasible {
        Some(f) => f,
        None => analyze_until(&d.problem, true).ok_or(PlanError::ExtremalProfile { dof: 0 })?,
    };
    let t_main = t_main.max(f.t_min);
    match f.contains(t_main) {
        Some(true) => {}
        Some(false) => {
            d.feasible = Some(f);
            return Ok(f.next_from(t_main));
        }
        None => {
            if d.problem.feasible(t_main) {
                d.feasible = Some(f);
                return Ok(t_main);
            }
            f = analyze(&d.problem).ok_or(PlanError::ExtremalProfile { dof: 0 })?;
            d.feasible = Some(f);
            if f.contains(t_main) == Some(false) {
                return Ok(f.next_from(t_main));
            }
        }
    }
    d.feasible = Some(f);
    // The minimum itself was found as a feasible sample.
    if t_main == f.t_min {
        return Ok(t_main);
    }
    // Classified feasible; confirm directly, since a gap narrower than the scan can resolve
    // would be classified so.
    if d.problem.feasible(t_main) {
        Ok(t_main)
    } else {
        crate::block::end_of_gap(&d.problem, t_main)
            .ok_or(PlanError::Synchronization { dof: 0, duration_s: t_main })
    }
}

/// Phase synchronization: when every DoF's (displacement, v0, a0, vf, af) is a multiple of
/// the limiting DoF's, give every DoF the limiting DoF's pieces with proportionally scaled
/// jerk, so the motion is a straight line in joint space. Returns `false` (and leaves the
/// trajectory untouched) when the problem is not collinear or a scaled profile breaks a limit.
fn try_phase(dofs: &[Option<Dof>], t_sync: Real, trajectory: &mut Trajectory) -> bool {
    let feature = |d: &Dof| [d.problem.pd, d.problem.v0, d.problem.a0, d.problem.vf, d.problem.af];
    // The limiting DoF: the synchronized one with the longest own minimum.
    let Some((k, lead)) = dofs
        .iter()
        .enumerate()
        .filter_map(|(i, d)| d.as_ref().map(|d| (i, d)))
        .max_by(|a, b| a.1.guess.total_cmp(&b.1.guess))
    else {
        return false;
    };
    if dofs.iter().flatten().any(|d| d.brake_s > 0.0 || !d.synchronized) {
        return false;
    }
    let fk = feature(lead);
    let Some(m) = (0..5).max_by(|&a, &b| fk[a].abs().total_cmp(&fk[b].abs())) else {
        return false;
    };
    if fk[m] == 0.0 {
        return false;
    }
    let Some(lead_shape) = shape_at(&lead.problem, t_sync) else {
        return false;
    };
    let mut scaled: [Shape<BLEND_CAP>; MAX_DOFS] = [Shape::new(); MAX_DOFS];
    for (i, d) in dofs.iter().enumerate() {
        let Some(d) = d else { continue };
        let fi = feature(d);
        let r = fi[m] / fk[m];
        let scale = fk.iter().fold(1.0, |s: Real, x| s.max(x.abs()));
        if (0..5).any(|c| (fi[c] - r * fk[c]).abs() > 1e-12 * scale * (1.0 + r.abs())) {
            return false;
        }
        let s = if i == k { lead_shape } else { lead_shape.scaled(r) };
        let run = s.run(d.problem.v0, d.problem.a0);
        let l = &d.problem.lim;
        let vs = 1e-12 * (1.0 + l.vmax.abs().max(l.vmin.abs()));
        let as_ = 1e-12 * (1.0 + l.amax.max(-l.amin));
        let jerk_ok = s.pieces().all(|(_, j)| j.abs() <= l.jerk * (1.0 + 1e-12));
        if !(jerk_ok
            && run.v_hi <= l.vmax + vs
            && run.v_lo >= l.vmin - vs
            && run.a_hi <= l.amax + as_
            && run.a_lo >= l.amin - as_)
        {
            return false;
        }
        if (run.p - d.problem.pd).abs() > 1e-10 * (1.0 + d.problem.pd.abs()) {
            return false;
        }
        scaled[i] = s;
    }
    for (i, d) in dofs.iter().enumerate() {
        if d.is_some() {
            let prof = &mut trajectory.profiles[i];
            if !scaled[i].pieces().all(|(t, j)| prof.push(t, j)) {
                return false;
            }
        }
    }
    true
}
