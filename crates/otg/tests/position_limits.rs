//! Position limits: validation, the unchanged plan when the limits are not active, limits
//! held at the profiles' exact extrema and at dense samples, target reached, durations never
//! below the unconstrained optimum, unavoidable crossings, and the online generator.
//!
//! Trials: `LISSOM_POSLIM_TRIALS` (default 3000 per family).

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

/// Distance to stop under the hardest brake, by a fine numerical integration (an oracle
/// independent of the closed form in the library): the acceleration moves at full jerk
/// towards `amin` and stays there until the velocity is zero. Returns the farthest
/// position reached (upward motion; mirror the inputs for downward).
fn hardest_stop_reach_up(p0: f64, v0: f64, a0: f64, amin: f64, jerk: f64) -> f64 {
    let (mut p, mut v, mut a) = (p0, v0, a0);
    let mut best = p;
    let dt = 5e-5 * (v0.abs() / amin.abs() + (a0 - amin).abs() / jerk + 1e-9);
    for _ in 0..2_000_000 {
        let j = if a > amin + 1e-15 {
            -jerk
        } else if a < amin - 1e-15 {
            jerk
        } else {
            0.0
        };
        // Constant jerk over the step, clipped where the acceleration would pass amin.
        let mut h = dt;
        if j != 0.0 && ((a + j * h) - amin) * (a - amin) < 0.0 {
            h = (amin - a) / j;
        }
        let (pn, vn, an) = (p + h * (v + h * (a / 2.0 + h * j / 6.0)), v + h * (a + h * j / 2.0), a + h * j);
        if v > 0.0 && vn <= 0.0 || (v <= 0.0 && a <= 0.0 && vn <= v) {
            // The peak lies in this step: p is within v*h of it.
            best = best.max(pn.max(p));
            if vn <= 0.0 && v <= 0.0 && a <= 0.0 {
                break;
            }
            if vn <= 0.0 {
                break;
            }
        }
        p = pn;
        v = vn;
        a = if j != 0.0 && h < dt { amin } else { an };
        best = best.max(p);
    }
    best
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
        let reach = |p: f64, v: f64, a: f64| {
            (-hardest_stop_reach_up(-p, -v, -a, -amax, jmax), hardest_stop_reach_up(p, v, a, amin, jmax))
        };
        let (vf, af) = (input.target_velocity[i], input.target_acceleration[i]);
        let (leave_lo, leave_hi) = reach(pf, vf, af);
        let (arrive_lo, arrive_hi) = reach(pf, -vf, af);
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
                        hardest_stop_reach_up(pf, -vf, af, amin, jmax)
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
    not_found: usize,
    /// Unavoidable crossings that went farther out than the hardest brake (it could not
    /// come back inside without crossing the other limit).
    farther: usize,
    /// Largest such excess, relative to the hardest brake's own excursion.
    worst_farther: f64,
    skipped: usize,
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
                check_target(&input, &traj);
                assert!(
                    traj.duration_s() >= free.duration_s() * (1.0 - 1e-12) - 1e-12,
                    "shorter than the unconstrained optimum: {} < {} for {input:?}",
                    traj.duration_s(),
                    free.duration_s()
                );
            }
            Err(PlanError::PositionLimitUnavoidable { dof, limit, reach }) => {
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
                let oracle = if up {
                    hardest_stop_reach_up(p0, v0, a0, amin, jmax).max(p0)
                } else {
                    -hardest_stop_reach_up(-p0, -v0, -a0, -amax, jmax).max(-p0)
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
                    stats.worst_farther = stats.worst_farther.max(over / (reach - p0).abs().max(1e-300));
                }
                let recovery = traj.position_limit_recovery_s().expect("recovery time set");
                let excess = check_inside(&input, &traj, recovery);
                assert!(excess <= 1e-9, "outside after recovery by {excess}: {input:?}");
                check_target(&input, &traj);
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
        // The search and its fallback cover these families but not every problem `validate`
        // accepts (the gap documented in `position_limits.rs`: the hardest brake ignores the
        // velocity limits). Measured at 3000 per family: 7 tight and 9 toward. A miss is a
        // typed error, never a trajectory outside.
        assert!(stats.not_found * 200 <= stats.planned, "{family:?}: too many not found {stats:?}");
        // Going farther out than the hardest brake happens only when its unwinding would
        // cross the other limit, and by a fraction of its excursion (measured: 16 %).
        assert!(stats.farther * 20 <= stats.planned && stats.worst_farther <= 0.3, "{family:?}: {stats:?}");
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
    let Err(PlanError::PositionLimitUnavoidable { dof: 0, limit, reach }) = plan(&input, &mut traj) else {
        panic!("expected an unavoidable crossing");
    };
    assert_eq!(limit, 1.0);
    let oracle = hardest_stop_reach_up(0.9, 1.0, 0.0, -1.0, 1.0);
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
