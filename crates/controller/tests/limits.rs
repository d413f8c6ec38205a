//! The joint guard keeps every commanded velocity, acceleration and jerk (the acceleration
//! difference over a cycle) within the joint limits on every path through it: tracking
//! references it cannot follow, brakes at any fraction of the limits from any state it can
//! command, and the transitions of the controller between tracking, suspending, stopping,
//! resuming and switching to a plan home (the hand-over campaign found joint 4 over its
//! velocity limit in target tracking and after a stop from it).

#![allow(clippy::needless_range_loop)] // joint loops read clearer with the index

mod common;

use common::*;
use lissom_controller::*;

/// A guard with the LWR-IV's limits, commanding `state`.
fn guard_at(state: &JointState) -> (JointGuard, JointLimitSet) {
    let limits = config().joint_limits;
    let mut guard = JointGuard::new(&limits, CYCLE_S, 0.05, &state.q[..7]);
    guard.reset_to(state);
    (guard, limits)
}

/// Checks each command of a guard against the limits, the jerk against the previous command.
struct Checker {
    limits: JointLimitSet,
    qdd_prev: [Real; 7],
    cycles: usize,
}

impl Checker {
    fn new(limits: JointLimitSet, start: &JointState) -> Self {
        let mut qdd_prev = [0.0; 7];
        qdd_prev.copy_from_slice(&start.qdd[..7]);
        Self { limits, qdd_prev, cycles: 0 }
    }

    fn check(&mut self, state: &JointState, what: &str) {
        for i in 0..7 {
            let excess = joint_limit_excess(
                &self.limits,
                i,
                state.qd[i],
                state.qdd[i],
                Some(self.qdd_prev[i]),
                CYCLE_S,
            );
            assert!(excess.is_none(), "{what}, cycle {}: {excess:?}", self.cycles);
        }
        self.qdd_prev.copy_from_slice(&state.qdd[..7]);
        self.cycles += 1;
    }
}

/// Whether a joint at `(v, a)` can bring its acceleration to zero at the jerk limit without
/// passing the velocity limit: the states a guard can be in after a cycle of tracking.
fn recoverable_at_full_jerk(v: Real, a: Real, vmax: Real, jmax: Real) -> bool {
    (v + a * a.abs() / (2.0 * jmax)).abs() <= vmax
}

#[test]
fn a_brake_at_any_fraction_keeps_the_limits_from_every_recoverable_state() {
    let limits = config().joint_limits;
    let mut states = 0;
    for fraction in [0.1, 0.25, 0.5, 1.0] {
        for iv in -19..=19 {
            for ia in -10..=10 {
                let (rv, ra) = (iv as Real * 0.05, ia as Real * 0.1);
                let mut start = JointState::at_rest(&Q0);
                for i in 0..7 {
                    start.qd[i] = rv * limits.velocity_max_rad_s[i];
                    start.qdd[i] = ra * limits.acceleration_max_rad_s2[i];
                }
                if !(0..7).all(|i| {
                    recoverable_at_full_jerk(
                        start.qd[i],
                        start.qdd[i],
                        limits.velocity_max_rad_s[i],
                        limits.jerk_max_rad_s3[i],
                    )
                }) {
                    continue;
                }
                states += 1;
                let (mut guard, _) = guard_at(&start);
                let mut checker = Checker::new(limits, &start);
                let what = format!("brake at {fraction} from v = {rv} vmax, a = {ra} amax");
                for _ in 0..1000 {
                    guard.brake(fraction).expect("brake");
                    checker.check(guard.state(), &what);
                    if guard.at_rest() {
                        break;
                    }
                }
                assert!(guard.at_rest(), "{what}: not at rest after 10 s");
            }
        }
    }
    // The grid holds states on both sides of the doomed ones (not a vacuous loop).
    assert!(states > 1000, "{states} states");
}

/// A joint velocity reference that swings past the velocity limit (by `overshoot`) with an
/// acceleration past the acceleration limit, a different period per joint, so that joints
/// that could follow alone are synchronized with joints that cannot.
fn swinging_reference(limits: &JointLimitSet, t_s: Real, overshoot: Real) -> ([Real; 7], [Real; 7]) {
    let mut qd = [0.0; 7];
    let mut qdd = [0.0; 7];
    for i in 0..7 {
        let w = 2.0 + 0.7 * i as Real;
        let amplitude = overshoot * limits.velocity_max_rad_s[i];
        qd[i] = amplitude * (w * t_s).sin();
        qdd[i] = amplitude * w * (w * t_s).cos();
    }
    (qd, qdd)
}

/// Runs `phases` (name, cycles, `Some(fraction)` to brake at that fraction of the limits, `None`
/// to call `track` with the time), checking every command against the limits.
fn run_phases(
    guard: &mut JointGuard,
    checker: &mut Checker,
    label: &str,
    phases: &[(&str, usize, Option<Real>)],
    mut track: impl FnMut(&mut JointGuard, Real),
) {
    let mut t = 0.0;
    for (phase, cycles, brake) in phases {
        let what = format!("{label}, {phase}");
        for _ in 0..*cycles {
            t += CYCLE_S;
            match brake {
                Some(fraction) => guard.brake(*fraction).expect("brake"),
                None => track(guard, t),
            }
            checker.check(guard.state(), &what);
        }
    }
}

#[test]
fn velocity_tracking_past_the_limits_suspending_resuming_and_stopping_keep_the_limits() {
    for overshoot in [0.9, 1.05, 1.3, 2.0] {
        let start = JointState::at_rest(&Q0);
        let (mut guard, limits) = guard_at(&start);
        let mut checker = Checker::new(limits, &start);
        // Track, suspend (the gentle brake), resume, track, stop (the full brake).
        let phases = [
            ("track", 150, None),
            ("suspend", 20, Some(0.5)),
            ("resume", 60, None),
            ("gentle stop", 15, Some(0.25)),
            ("resume again", 80, None),
            ("stop", 300, Some(1.0)),
        ];
        run_phases(&mut guard, &mut checker, &format!("overshoot {overshoot}"), &phases, |guard, t| {
            let (qd, qdd) = swinging_reference(&limits, t, overshoot);
            guard.track_velocity(&qd, &qdd).expect("track_velocity");
        });
        assert!(guard.at_rest(), "overshoot {overshoot}: not at rest after the stop");
    }
}

#[test]
fn position_tracking_of_a_reference_too_fast_to_follow_then_braking_keeps_the_limits() {
    for (overshoot, fraction) in [(0.9, 0.5), (1.3, 0.5), (2.0, 1.0), (1.3, 0.25)] {
        let start = JointState::at_rest(&Q0);
        let (mut guard, limits) = guard_at(&start);
        let mut checker = Checker::new(limits, &start);
        let mut reference = start;
        let phases = [
            ("track", 200, None),
            ("suspend", 25, Some(fraction)),
            ("resume", 100, None),
            ("stop", 300, Some(1.0)),
        ];
        run_phases(&mut guard, &mut checker, &format!("overshoot {overshoot}"), &phases, |guard, t| {
            let (qd, qdd) = swinging_reference(&limits, t, overshoot);
            for i in 0..7 {
                // A reference position that swings with the velocity, kept inside the position
                // margins by a small amplitude.
                reference.q[i] = Q0[i] + 0.25 * (qd[i] / limits.velocity_max_rad_s[i]);
                reference.qd[i] = qd[i];
                reference.qdd[i] = qdd[i];
            }
            guard.track(&reference).expect("track");
        });
        assert!(guard.at_rest(), "overshoot {overshoot}: not at rest after the stop");
    }
}

/// A joint reference that accelerates at the acceleration limit up to (just below) the
/// velocity limit and then holds that velocity: consistent in p, v and a, but every state of
/// its ramp near the end is doomed (ending the acceleration at the jerk limit passes the
/// velocity limit). The guard follows it into the recoverable states only, and a brake at any
/// fraction from wherever it is keeps the limits.
#[test]
fn a_reference_accelerating_into_the_velocity_limit_then_a_brake_keeps_the_limits() {
    let limits = config().joint_limits;
    for fraction in [0.25, 0.5, 1.0] {
        for brake_after in [30, 36, 39, 42] {
            let start = JointState::at_rest(&Q0);
            let (mut guard, _) = guard_at(&start);
            let mut checker = Checker::new(limits, &start);
            let mut reference = start;
            for k in 1..=brake_after {
                let t = k as Real * CYCLE_S;
                for i in 0..7 {
                    let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                    let (vmax, amax) =
                        (0.999 * limits.velocity_max_rad_s[i], limits.acceleration_max_rad_s2[i]);
                    let t_ramp = vmax / amax;
                    let (q, v, a) = if t < t_ramp {
                        (0.5 * amax * t * t, amax * t, amax)
                    } else {
                        (0.5 * amax * t_ramp * t_ramp + vmax * (t - t_ramp), vmax, 0.0)
                    };
                    reference.q[i] = Q0[i] + sign * q;
                    reference.qd[i] = sign * v;
                    reference.qdd[i] = sign * a;
                }
                guard.track(&reference).expect("track");
                checker.check(guard.state(), &format!("ramp, brake after {brake_after}"));
            }
            let what = format!("brake at {fraction} after {brake_after} cycles of the ramp");
            for _ in 0..400 {
                guard.brake(fraction).expect("brake");
                checker.check(guard.state(), &what);
            }
            assert!(guard.at_rest(), "{what}: not at rest after 4 s");
        }
    }
}

/// A target that runs away from the arm sideways and up, fast, seen at 25 Hz with 40 ms
/// latency: the velocity IK asks for more than the joints can give.
fn runaway_target(t_s: Real, side: Real) -> Vec3 {
    let p0 = flange_in_base(&Q0);
    p0 + Vec3::new(
        0.25 + 0.05 * (1.5 * t_s).sin(),
        side * (0.3 + 0.25 * (1.1 * t_s).sin()),
        0.15 * (0.9 * t_s).cos(),
    )
}

/// The controller's configuration with a Cartesian reference faster than the joints can follow
/// near the stretched arm (what a fast hand asks of mode 1).
fn fast_config() -> ControllerConfig {
    let mut c = config();
    c.cartesian.velocity_max_m_s = 1.5;
    c.cartesian.acceleration_max_m_s2 = 6.0;
    c.cartesian.jerk_max_m_s3 = 60.0;
    c.cartesian.angular_velocity_max_rad_s = 3.0;
    c
}

/// A plan from `start` (moving) to rest at `QC` at the full limits: from a fast state the
/// half-limit plans of the switch tests would have to brake at half the jerk, which a state near
/// the velocity limit cannot do without passing it (the plan would be rejected).
fn plan_home_from(start: &JointState) -> JointTrajectory {
    let limits = config().joint_limits;
    let mut input = lissom_otg::Input::new(7);
    for i in 0..7 {
        input.current_position[i] = start.q[i];
        input.current_velocity[i] = start.qd[i];
        input.current_acceleration[i] = start.qdd[i];
        input.target_position[i] = QC[i];
        input.max_velocity[i] = limits.velocity_max_rad_s[i];
        input.max_acceleration[i] = limits.acceleration_max_rad_s2[i];
        input.max_jerk[i] = limits.jerk_max_rad_s3[i];
    }
    // Inside the guard's position margins, which the arm may be moving along.
    input.min_position = Some(std::array::from_fn(|i| limits.position_min_rad[i] + 0.04));
    input.max_position = Some(std::array::from_fn(|i| limits.position_max_rad[i] - 0.04));
    let mut piece = lissom_otg::Trajectory::new();
    if let Err(e) = lissom_otg::plan(&input, &mut piece) {
        assert!(e.trajectory_usable(), "plan home: {e:?}");
    }
    JointTrajectory::from_pieces(&[piece]).expect("plan")
}

/// Mode 1 through approach, suspend (not looking), resume, stop (external torque) from
/// tracking, the recovery (reset, track again), the target lost (the gentle brake), and a
/// mode-3 switch to a plan home planned from the brake's predicted state: every cycle's
/// command within the limits.
#[test]
fn target_tracking_with_suspend_resume_stop_and_plan_home_keeps_the_limits() {
    for (side, cartesian_fast) in [(1.0, true), (-1.0, true), (1.0, false)] {
        let config = if cartesian_fast { fast_config() } else { config() };
        let mut run = Run::new(controller_with(config));
        let primitive =
            ControlPrimitive::track_object(Vec3::zeros(), flange_rotation(&Q0), StopCondition::Never);
        run.step();
        assert!(run.controller.load(&JointTrajectory::with_capacity(7), &[primitive]));
        let mut home: Option<JointTrajectory> = None;
        let mut home_t1 = 0.0;
        let mut home_sent = false;
        let mut stopped_seen = false;
        let mut switched = false;
        for _ in 0..1000 {
            let t = run.t_s();
            let k = run.k;
            // From 6.5 s the object is no longer seen (the adapter's "braking" before the way
            // home): the controller suspends with the target lost and brakes gently.
            let vision = if k.is_multiple_of(4) && t < 6.5 {
                vec![VisionMeasurement { t_s: t - 0.04, object_in_base_m: runaway_target(t - 0.04, side) }]
            } else {
                Vec::new()
            };
            let mut human = person(t, 1.8, Vec3::new(1.4, -0.2, 1.1));
            human.looking = Some(!(1.2..1.6).contains(&t));
            let mut tau = [0.0; 7];
            if (2.5..2.52).contains(&t) {
                tau[1] = 100.0;
            }
            let plan = if home_sent { None } else { home.as_ref() };
            home_sent |= plan.is_some();
            let update = plan.map(|p| PlanUpdate { t1_s: home_t1, trajectory: p, object_in_base_m: None });
            run.step_with(&vision, Some(&human), Some(&tau), update);
            if run.command.state == SupervisorState::Stopped {
                stopped_seen = true;
            }
            if run.command.replan_requested && run.command.state == SupervisorState::Replanning {
                // What the simulation's adapter does: reset, and give the tracking task again.
                run.controller.reset();
                assert!(run.controller.load(&JointTrajectory::with_capacity(7), &[primitive]));
            }
            if home.is_none() && t > 6.9 && run.command.state == SupervisorState::Suspended {
                // Still braking: the plan home from the brake's predicted state 0.2 s ahead.
                let (t1, predicted) = run.controller.predict_switch_state(t + 0.2).expect("prediction");
                home = Some(plan_home_from(&predicted));
                home_t1 = t1;
            }
            if run.controller.events().iter().any(|e| e.kind == EventKind::Switched) {
                switched = true;
            }
        }
        let what = format!("side {side}, fast cartesian {cartesian_fast}");
        // The reset restarts from the measured (= commanded) state at rest: the trace stays
        // continuous through it, so every cycle is checked.
        assert_limits(&run.trace, &run.controller.config().joint_limits);
        assert!(stopped_seen, "{what}: the stop never came to rest");
        assert!(switched, "{what}: the plan home was not switched to");
        let events: Vec<EventKind> = run.controller.events().iter().map(|e| e.kind).collect();
        assert!(events.contains(&EventKind::Suspended) && events.contains(&EventKind::Resumed), "{what}");
        // The arm moved fast: some joint got within 10 % of its velocity limit (the test
        // exercises the limits, not a slow motion far from them).
        let limits = run.controller.config().joint_limits;
        let peak = run
            .trace
            .iter()
            .flat_map(|r| (0..7).map(move |i| r.qd[i].abs() / limits.velocity_max_rad_s[i]))
            .fold(0.0, Real::max);
        if cartesian_fast {
            assert!(peak > 0.9, "{what}: peak velocity ratio {peak}");
        }
    }
}
