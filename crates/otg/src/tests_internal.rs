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
