//! `Done` means arrived: the last joint segment finishes when the commanded state is within
//! `arrival_tolerance_rad` of its end (and its speed within ten times that per second), not
//! when the plan's time is used up; the controller keeps following (settling on the end)
//! until then, and settling longer than `settle_timeout_s` is the fault `FaultNotArrived`.

#![allow(clippy::needless_range_loop)] // joint loops read clearer with the index

mod common;

use common::*;
use lissom_controller::*;

const QB: [Real; 7] = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];

/// A plan at the full joint limits, which the guard follows a hair inside them (velocity and
/// acceleration at 1 - 1e-6 of them). With `person_near`, someone standing by the end slows
/// the time law down (its change adds `q' dk/dt` to the acceleration).
fn full_speed_run(config: ControllerConfig, person_near: bool, cycles: usize) -> Run {
    let mut run = Run::new(controller_with(config));
    let main =
        JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &config.joint_limits, 1.0).expect("plan");
    let tool_end = flange_in_base(&QB);
    let mut h = person(0.0, tool_end.x + 1.85, tool_end + Vec3::new(1.6, 0.1, 0.0));
    h.looking = Some(true);
    let human = |run: &Run, h: &mut Human| {
        h.t_s = run.t_s();
        person_near.then_some(*h)
    };
    let first = human(&run, &mut h);
    let update = PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None };
    run.step_with(&[], first.as_ref(), None, Some(update));
    for _ in 0..cycles {
        let now = human(&run, &mut h);
        let status = run.step_with(&[], now.as_ref(), None, None);
        if status == Status::Done || status.is_fault() {
            break;
        }
    }
    run.plan_duration_s = main.duration_s();
    run
}

fn distance_to_goal(q: &[Real; 7]) -> Real {
    (0..7).map(|i| (q[i] - QB[i]).abs()).fold(0.0, Real::max)
}

fn check_done_on_arrival(person_near: bool) {
    let mut config = config();
    // A large reserve of separation slack: the slow-down starts well before a stop would.
    config.thresholds.slow_clearance_m = 0.4;
    let mut run = full_speed_run(config, person_near, 1000);
    let done = run.first(0, |r| r.state == SupervisorState::Done).expect("done");
    if person_near {
        assert!(run.trace.iter().any(|r| r.speed_factor < 0.95), "the scenario must slow down");
    }
    // At Done: within the stated tolerance of the goal, position and speed.
    let tol = config.thresholds.arrival_tolerance_rad;
    let row = &run.trace[done];
    assert!(distance_to_goal(&row.q) <= tol, "done {} rad from the goal", distance_to_goal(&row.q));
    assert!(row.qd.iter().all(|v| v.abs() <= 10.0 * tol), "done while moving: {:?}", row.qd);
    let plan_end = (run.plan_duration_s / CYCLE_S).ceil() as usize;
    if person_near {
        // Slowed down, the arm is far from the goal when the plan's own duration has passed,
        // and Done waits for it.
        let time_up = run.trace.iter().position(|r| r.t_s >= run.plan_duration_s - 1e-9).expect("time up");
        assert!(done > time_up, "done at cycle {done}, the plan's duration passed at {time_up}");
        assert!(distance_to_goal(&run.trace[time_up].q) > 10.0 * tol, "the slowed arm was at the goal");
    } else {
        // At full speed the guard keeps up with the plan to its end: it arrives within a cycle
        // of it. (Its tracking replans every cycle from its own commanded state; before the
        // OTG handled the windows of durations that replanning meets near the end of a
        // trajectory, it lost the common duration and arrived 0.45 s late.)
        assert!(done <= plan_end + 1, "done at cycle {done}, the plan ends at cycle {plan_end}");
    }
    for _ in 0..100 {
        run.step();
    }
    assert!(distance_to_goal(&run.q) <= tol, "ended {} rad from the goal", distance_to_goal(&run.q));
    assert_limits(&run.trace, &config.joint_limits);
    println!("plan of {:.3} s: done at {:.2} s", run.plan_duration_s, run.trace[done].t_s);
}

#[test]
fn done_comes_when_the_arm_has_arrived_at_the_end_of_a_full_speed_plan() {
    check_done_on_arrival(false);
}

#[test]
fn done_comes_on_arrival_also_when_the_plan_was_slowed_down() {
    check_done_on_arrival(true);
}

#[test]
fn settling_longer_than_the_timeout_is_a_fault() {
    let mut cfg = config();
    // An arrival tolerance no commanded state meets (the goal itself is reached only to
    // round-off), so the arm settles on the end until the timeout.
    cfg.thresholds.arrival_tolerance_rad = 1e-300;
    cfg.timeouts.settle_timeout_s = 0.01;
    let mut run = full_speed_run(cfg, false, 1000);
    let last = run.trace.last().expect("row");
    assert_eq!(last.status, Status::FaultNotArrived, "{:?}", last.state);
    for _ in 0..150 {
        run.step();
    }
    let last = run.trace.last().expect("row");
    assert_eq!((last.state, last.status), (SupervisorState::Stopped, Status::FaultNotArrived));
    let fault = run
        .controller
        .events()
        .iter()
        .find(|e| e.kind == EventKind::Fault && e.detail == Status::FaultNotArrived as i32)
        .expect("fault event");
    // Raised once the plan's time is used up and the settling has lasted the timeout, not
    // before (each cycle commands the state a cycle ahead, so the time is used up in the cycle
    // before the plan's end).
    let earliest = run.plan_duration_s + cfg.timeouts.settle_timeout_s;
    assert!(fault.t_s >= earliest - CYCLE_S - 1e-9, "fault at {} s, before {earliest} s", fault.t_s);
    assert!(fault.t_s <= earliest + 2.0 * CYCLE_S, "fault at {} s, long after {earliest} s", fault.t_s);
}
