//! Unit tests of the solver's parts, each against a property that holds independently of the
//! code under test (exact end states, limits, optimality by exhaustion, convexity).
#![allow(clippy::panic, clippy::unwrap_used)]

use crate::block::analyze;
use crate::brake::position_brake;
use crate::dof::DofProblem;
use crate::shape::Shape;
use crate::velocity::{
    append_velocity_change, most_gain_durations, most_velocity_gain, velocity_change_time, Limits,
};
use lissom_math::Real;

/// Small deterministic generator (xorshift) so the tests need no dependency.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: Real, hi: Real) -> Real {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as Real / (1u64 << 53) as Real)
    }

    fn limits(&mut self) -> Limits {
        let vmax = self.uniform(0.1, 10.0);
        let amax = self.uniform(0.1, 10.0);
        Limits {
            vmax,
            vmin: -self.uniform(0.1, 10.0),
            amax,
            amin: -self.uniform(0.1, 10.0),
            jerk: self.uniform(0.1, 10.0),
        }
    }

    /// A state strictly inside the limits that can stop without crossing them.
    fn safe_state(&mut self, lim: &Limits) -> (Real, Real) {
        let v = self.uniform(0.9 * lim.vmin, 0.9 * lim.vmax);
        let room_up = (2.0 * lim.jerk * (lim.vmax - v)).sqrt().min(lim.amax);
        let room_down = (2.0 * lim.jerk * (v - lim.vmin)).sqrt().min(-lim.amin);
        (v, self.uniform(-0.9 * room_down, 0.9 * room_up))
    }

    /// A valid target: arriving with a > 0 the velocity rose to v, so it came from above vmin
    /// by a^2/(2j); with a < 0 it fell from below vmax.
    fn target_state(&mut self, lim: &Limits) -> (Real, Real) {
        let v = self.uniform(0.9 * lim.vmin, 0.9 * lim.vmax);
        let room_up = (2.0 * lim.jerk * (v - lim.vmin)).sqrt().min(lim.amax);
        let room_down = (2.0 * lim.jerk * (lim.vmax - v)).sqrt().min(-lim.amin);
        (v, self.uniform(-0.9 * room_down, 0.9 * room_up))
    }
}

fn trials() -> usize {
    std::env::var("LISSOM_OTG_UNIT_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(2000)
}

#[test]
fn velocity_change_arrives_exactly_within_limits() {
    let mut rng = Rng(7);
    for _ in 0..trials() {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (v1, a1) = rng.safe_state(&lim);
        let mut s: Shape = Shape::new();
        assert!(append_velocity_change(&mut s, v0, a0, v1, a1, &lim));
        let r = s.run(v0, a0);
        assert!((r.v - v1).abs() < 1e-10 && (r.a - a1).abs() < 1e-10, "{r:?} vs {v1} {a1}");
        assert!(r.a_hi <= lim.amax + 1e-12 && r.a_lo >= lim.amin - 1e-12);
        assert!(s.pieces().all(|(_, j)| j.abs() <= lim.jerk));
    }
}

#[test]
fn velocity_change_is_time_optimal() {
    // Just below the minimum time, the most and least velocity any profile can gain both miss
    // the wanted change on the same side: no faster profile exists.
    let mut rng = Rng(11);
    for _ in 0..trials() {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (v1, a1) = rng.safe_state(&lim);
        let t = velocity_change_time(v0, a0, v1, a1, &lim);
        let shorter = t * (1.0 - 1e-6) - 1e-9;
        if shorter <= (a1 - a0).abs() / lim.jerk {
            continue; // the direct ramp alone is already longer: nothing shorter exists
        }
        let (Some(hi), Some(lo)) = (
            most_velocity_gain(shorter, a0, a1, &lim),
            most_velocity_gain(shorter, -a0, -a1, &lim.mirrored()).map(|s| s.scaled(-1.0)),
        ) else {
            continue;
        };
        let (gain_hi, gain_lo) = (hi.run(v0, a0).v - v0, lo.run(v0, a0).v - v0);
        let want = v1 - v0;
        assert!(
            want > gain_hi || want < gain_lo,
            "a profile of {shorter} < {t} reaches {want} in [{gain_lo}, {gain_hi}]"
        );
    }
}

#[test]
fn blend_keeps_limits_and_mixes_end_states() {
    let mut rng = Rng(13);
    for _ in 0..trials() {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (vf, af) = rng.target_state(&lim);
        let p = DofProblem::new(v0, a0, vf, af, 0.0, lim, false);
        let t = p.earliest() + rng.uniform(0.0, 5.0);
        let Some(r) = p.reach(t) else { continue };
        let w = rng.uniform(0.0, 1.0);
        let Some(b) = r.hi_shape.blend(w, &r.lo_shape) else { panic!("blend overflow") };
        let run = b.run(v0, a0);
        let expect = w * r.hi + (1.0 - w) * r.lo;
        assert!((run.p - expect).abs() < 1e-9 * (1.0 + expect.abs()), "{} vs {expect}", run.p);
        assert!((run.v - vf).abs() < 1e-9 && (run.a - af).abs() < 1e-9);
        assert!((b.duration() - t).abs() < 1e-9 * (1.0 + t));
        assert!(run.v_hi <= lim.vmax + 1e-9 && run.v_lo >= lim.vmin - 1e-9);
        assert!(run.a_hi <= lim.amax + 1e-9 && run.a_lo >= lim.amin - 1e-9);
        assert!(b.pieces().all(|(_, j)| j.abs() <= lim.jerk * (1.0 + 1e-12)));
    }
}

#[test]
fn reach_interval_is_consistent_with_its_shapes() {
    // hi >= lo, and each end is produced by its own shape with the right end state.
    let mut rng = Rng(17);
    for _ in 0..trials() {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (vf, af) = rng.target_state(&lim);
        let p = DofProblem::new(v0, a0, vf, af, 0.0, lim, false);
        let t = p.earliest() + rng.uniform(0.0, 10.0);
        let Some(r) = p.reach(t) else { continue };
        assert!(r.hi >= r.lo - 1e-12 * (1.0 + r.hi.abs()));
        for (value, shape) in [(r.hi, r.hi_shape), (r.lo, r.lo_shape)] {
            let run = shape.run(v0, a0);
            assert!((run.p - value).abs() < 1e-9 * (1.0 + value.abs()));
            assert!((run.v - vf).abs() < 1e-9 && (run.a - af).abs() < 1e-9);
        }
    }
}

#[test]
fn feasible_set_is_exact_at_its_edges() {
    // Just inside t_min the goal is reachable, just below it is not (on the same side of the
    // reachable interval), and every recorded gap is infeasible in its middle.
    let mut rng = Rng(19);
    let mut blocked = 0;
    for _ in 0..trials() {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (vf, af) = rng.target_state(&lim);
        let p = DofProblem::new(v0, a0, vf, af, rng.uniform(-5.0, 5.0), lim, false);
        let Some(f) = analyze(&p) else {
            panic!(
                "no trajectory: v0 {v0} a0 {a0} vf {vf} af {af} pd {} {lim:?} t0 {} lin {:?}",
                p.pd,
                p.earliest(),
                p.linear_from()
            )
        };
        assert!(p.feasible(f.t_min), "t_min {} infeasible", f.t_min);
        let below = f.t_min * (1.0 - 1e-9) - 1e-12;
        if below > p.earliest() {
            assert!(!p.feasible(below), "feasible below t_min: {below} < {}", f.t_min);
        }
        for &(l, r) in &f.blocks[..f.n_blocks] {
            blocked += 1;
            assert!(l < r && !p.feasible(0.5 * (l + r)), "gap ({l}, {r}) is feasible inside");
            assert!(p.feasible(r));
        }
    }
    // The random problems must exercise gaps at all for the test to mean something.
    assert!(blocked > 0);
}

#[test]
fn brake_ends_in_a_safe_state() {
    let mut rng = Rng(23);
    for _ in 0..trials() {
        let lim = rng.limits();
        // Anywhere up to three times outside the limits.
        let v0 = rng.uniform(3.0 * lim.vmin, 3.0 * lim.vmax);
        let a0 = rng.uniform(3.0 * lim.amin, 3.0 * lim.amax);
        let b = position_brake(v0, a0, &lim);
        let r = b.run(v0, a0);
        let eps = 1e-9 * (1.0 + lim.vmax.abs() + lim.vmin.abs());
        assert!(b.pieces().all(|(_, j)| j.abs() <= lim.jerk));
        assert!(r.a <= lim.amax + 1e-9 && r.a >= lim.amin - 1e-9, "a = {} after brake", r.a);
        // Either inside the velocity limits with no inevitable crossing, or (when the start
        // made a crossing of the opposite limit unavoidable) still braking towards them.
        let inside = r.v <= lim.vmax + eps && r.v >= lim.vmin - eps;
        let no_overshoot = (r.a <= 0.0 || r.v + r.a * r.a / (2.0 * lim.jerk) <= lim.vmax + eps)
            && (r.a >= 0.0 || r.v - r.a * r.a / (2.0 * lim.jerk) >= lim.vmin - eps);
        assert!(inside && no_overshoot, "unsafe after brake: v0 {v0} a0 {a0} -> {r:?} {lim:?}");
    }
}

#[test]
fn generator_samples_when_fed_back_and_replans_on_change() {
    use crate::{Generator, Input, Output, ResultCode};
    let mut input = Input::new(2);
    input.target_position[..2].copy_from_slice(&[1.0, -0.5]);
    let mut g = Generator::new(2, 0.01).unwrap();
    let mut out = Output::default();
    assert_eq!(g.update(&input, &mut out), ResultCode::Working);
    assert!(out.new_calculation);
    let duration = out.trajectory.duration_s();
    // Closed loop: no new calculation, time advances, the state follows the trajectory.
    for k in 2..50 {
        out.pass_to_input(&mut input);
        g.update(&input, &mut out);
        assert!(!out.new_calculation, "replanned at cycle {k}");
        assert!((out.time_s - 0.01 * k as Real).abs() < 1e-12);
        let (p, _, _, _) = out.trajectory.profile(0).at(out.time_s);
        assert_eq!(out.new_position[0], p);
    }
    // A new target replans in the same call, from the commanded state.
    let before = out.new_position[0];
    out.pass_to_input(&mut input);
    input.target_position[0] = 2.0;
    g.update(&input, &mut out);
    assert!(out.new_calculation && out.trajectory.duration_s() != duration);
    // One cycle further at most at full speed (vmax = 1).
    assert!((out.new_position[0] - before).abs() <= 0.01 + 1e-12);
    // Run to the end: Finished, at the target.
    let mut code = ResultCode::Working;
    for _ in 0..10_000 {
        out.pass_to_input(&mut input);
        code = g.update(&input, &mut out);
        if code == ResultCode::Finished {
            break;
        }
    }
    assert_eq!(code, ResultCode::Finished);
    assert!((out.new_position[0] - 2.0).abs() < 1e-9 && (out.new_position[1] + 0.5).abs() < 1e-9);
}

/// A start that only carries round-off (a0 = 1e-17, v0 = 1e-21, at the target) is done in
/// about the time the round-off takes to remove, not after a long detour: the direct ramp
/// is found even when the acceleration falls, and a crossing against durations with no
/// profile is refined by its bracket, not stopped early on a flat stretch.
#[test]
fn round_off_starts_have_round_off_minimum() {
    let lim = Limits { vmax: 3.9, vmin: -3.9, amax: 4.9, amin: -4.9, jerk: 3.4 };
    for (v0, a0, bound) in [(0.0, 1.3e-17, 1e-16), (0.0, -1.3e-17, 1e-16), (1.5e-21, 0.0, 1e-10)] {
        let p = DofProblem::new(v0, a0, 0.0, 0.0, 0.0, lim, false);
        let f = analyze(&p).unwrap();
        assert!(f.t_min <= bound, "v0 {v0:e} a0 {a0:e}: t_min {:e} > {bound:e}", f.t_min);
        assert!(p.feasible(f.t_min));
    }
}

/// Every duration `most_gain_durations` returns gains exactly the asked velocity change in
/// the most-gain profile of that duration (built independently by `most_velocity_gain`), and
/// where the most gain first falls and then rises (negative peaks) both roots are found.
#[test]
fn most_gain_durations_hit_the_velocity_change() {
    let mut rng = Rng(11);
    let mut two_roots = 0;
    for _ in 0..trials() {
        let lim = rng.limits();
        let a0 = rng.uniform(lim.amin, lim.amax);
        let a1 = rng.uniform(lim.amin, lim.amax);
        let dv = rng.uniform(-5.0, 5.0);
        let roots = most_gain_durations(dv, a0, a1, &lim);
        two_roots += usize::from(roots.iter().all(|t| t.is_finite()));
        for t in roots.into_iter().filter(|t| t.is_finite()) {
            let s = most_velocity_gain(t, a0, a1, &lim).unwrap();
            let r = s.run(0.0, a0);
            let scale = 1.0 + dv.abs() + a0.abs() + a1.abs();
            assert!((r.v - dv).abs() <= 1e-9 * scale, "dv {dv} a0 {a0} a1 {a1} t {t}: gain {}", r.v);
            assert!((r.a - a1).abs() <= 1e-9 * scale);
        }
    }
    assert!(two_roots > 0, "no case with a falling and a rising root");
}

/// Problems whose shortest duration is a window strictly between two samples of the scan
/// in `block.rs`, where the reach first comes toward the goal, passes it, recedes and comes back
/// (found by the dense check below before the scan looked at the slopes):
/// `[v0, a0, vf, af, pd, vmax, vmin, amax, amin, jerk]`.
const HIDDEN_WINDOWS: [[Real; 10]; 10] = [
    [
        0.33855702922361974,
        -0.7545024195711543,
        -0.2772180697442663,
        0.6189903938275279,
        -0.6761651066731336,
        9.53659393539993,
        -3.018916280146489,
        7.9589203829628605,
        -1.277412614991242,
        0.7716953403375479,
    ],
    [
        0.16193106947370595,
        4.135066316687171,
        -4.437388528025785,
        -4.679069340985284,
        5.608455688811828,
        4.476610079822999,
        -9.659710991881179,
        6.028761274401925,
        -8.305990750417694,
        2.4668591099329875,
    ],
    [
        -3.286012265772035,
        -0.3755666918915628,
        3.5088877890037287,
        7.362419974640695,
        -1.1097723373299342,
        8.415417241005239,
        -5.327009542302368,
        9.791000894507798,
        -5.6259223061867445,
        7.85466427049566,
    ],
    [
        2.762498317275486,
        0.6102111897932962,
        -4.691657167616656,
        -3.499101797429314,
        1.2859694081191382,
        5.91782779792212,
        -5.643413354930771,
        5.013365096136436,
        -6.7660819045727365,
        1.3152764307703748,
    ],
    [
        -6.385071107994703,
        3.146423680509792,
        2.4685353687852203,
        2.8534045699537973,
        -6.669378531076086,
        5.136187396578822,
        -8.01755801976576,
        6.877097295987597,
        -8.254132194630486,
        0.6406821641601559,
    ],
    [
        1.9809088093476932,
        -1.2164485498048063,
        -1.255658696198573,
        -1.2446196071731774,
        1.0733954942170278,
        9.597267492523871,
        -6.34710113402847,
        5.924372538413882,
        -3.8726569418222523,
        0.1343500240864127,
    ],
    [
        5.506856581217138,
        -2.283509368034487,
        -3.154483167396731,
        -7.75839184566654,
        2.3124895183077,
        7.76833251095475,
        -4.677380838101355,
        0.36415714208153693,
        -9.68003948051705,
        8.85781130912721,
    ],
    [
        1.645716846522729,
        1.079939656785787,
        -1.4375362992550995,
        -1.60698013068507,
        4.870331278985104,
        5.195911665030364,
        -4.253791587737664,
        7.046347883599975,
        -8.224739850386849,
        0.9446300777499289,
    ],
    [
        -3.1305206253253117,
        8.007877963491277,
        4.61403980827059,
        4.044402505872413,
        1.0163475246852354,
        5.779930125479482,
        -7.7483900827218655,
        9.55918188185682,
        -0.5517629189296531,
        9.96278333189854,
    ],
    [
        -2.0802333307376806,
        1.489988728315073,
        4.6297502411294,
        1.7444133312048844,
        3.5350860545075307,
        4.656681399063334,
        -7.867477787327824,
        7.615154083202431,
        -0.24431769267716624,
        0.605943143404898,
    ],
];

/// The first duration on a dense grid from the earliest one at which the goal lies well inside
/// the reach (by 1e-9), if it is below `t_min` (by more than 1e-9 relative).
fn feasible_below(p: &DofProblem, t_min: Real, points: usize) -> Option<Real> {
    let t0 = p.earliest();
    let (t_lin, _, _) = p.linear_from();
    let end = t_min.min(t_lin);
    (0..=points)
        .map(|k| t0 + (end - t0) * k as Real / points as Real)
        .find(|&t| t < t_min * (1.0 - 1e-9) && p.margin(t) > 1e-9)
}

#[test]
fn shortest_duration_is_the_first_feasible_one_on_a_dense_grid() {
    // The oracle is exhaustion: 2000 durations between the earliest one and the minimum the
    // analysis found. Random problems from two distributions: the usual one, and targets that
    // move against the start velocity and accelerate away (where such windows are 3 times as
    // common; both together had 12 misses in 1.2e6, 10 distinct, before the fix).
    for (i, c) in HIDDEN_WINDOWS.iter().enumerate() {
        let lim = Limits { vmax: c[5], vmin: c[6], amax: c[7], amin: c[8], jerk: c[9] };
        let p = DofProblem::new(c[0], c[1], c[2], c[3], c[4], lim, false);
        let f = analyze(&p).unwrap();
        assert_eq!(feasible_below(&p, f.t_min, 2000), None, "case {i}: t_min {}", f.t_min);
    }
    let mut rng = Rng(7);
    for n in 0..trials() * 10 {
        let lim = rng.limits();
        let (v0, a0) = rng.safe_state(&lim);
        let (mut vf, mut af) = rng.target_state(&lim);
        if n % 2 == 1 {
            vf = (-vf.abs() * v0.signum()).clamp(0.9 * lim.vmin, 0.9 * lim.vmax);
            af = af.abs() * vf.signum();
            // Keep the target one that can be arrived in (see `Rng::target_state`).
            let room = if af > 0.0 {
                (2.0 * lim.jerk * (vf - lim.vmin)).sqrt().min(lim.amax)
            } else {
                (2.0 * lim.jerk * (lim.vmax - vf)).sqrt().min(-lim.amin)
            };
            af = af.clamp(-0.9 * room, 0.9 * room);
        }
        let p = DofProblem::new(v0, a0, vf, af, rng.uniform(-8.0, 8.0), lim, false);
        let Some(f) = analyze(&p) else { panic!("no trajectory: v0 {v0} a0 {a0} vf {vf} af {af} {lim:?}") };
        let below = feasible_below(&p, f.t_min, 200);
        assert_eq!(
            below, None,
            "t_min {} v0 {v0:e} a0 {a0:e} vf {vf:e} af {af:e} pd {:e} {lim:?}",
            f.t_min, p.pd
        );
    }
}

#[test]
fn a_window_that_ends_where_profiles_end_starts_at_its_entry_edge() {
    // DoF 6 of a 7-DoF trajectory replanned every cycle, 0.15 s before its end: its reach is
    // an interval 1e-10 wide that crosses the goal just before the durations with any profile
    // end, so its feasible durations start with a window 5e-11 s wide, then nothing for 9 s.
    // The crossing of the upper end (the window's exit, right at the end of the profiles) was
    // taken as its entry, and the minimum came out 5e-11 s too high, past the other DoFs.
    let lim = Limits {
        vmax: 2.0986975251790585,
        vmin: -2.0986975251790585,
        amax: 0.7914680926458337,
        amin: -0.7914680926458337,
        jerk: 3.428531021765067,
    };
    let (p0, pf) = (-3.2966069983966366, -3.5731744037147237);
    let p = DofProblem::new(
        -1.82849350856611,
        0.49411216865166596,
        -1.7820833730115906,
        0.35568604139362947,
        pf - p0,
        lim,
        false,
    )
    .with_goal_scale(p0.abs() + pf.abs());
    let f = analyze(&p).unwrap();
    assert!(p.feasible(f.t_min));
    assert!(!p.feasible(f.t_min - 1e-12), "feasible below t_min {}", f.t_min);
    assert!(p.feasible(f.t_min + 2e-11), "t_min {} is not the start of its window", f.t_min);
    assert!(f.n_blocks >= 1 && f.blocks[0].1 > 9.0, "{f:?}");
}
