//! Every fault: the status code names it, the arm makes the fastest stop within the limits,
//! and the fault stays latched (later valid cycles do not restart) until `reset`.

mod common;

use common::*;
use lissom_controller::*;

/// A run 0.5 s into a joint-space motion, the arm moving.
fn moving_run() -> Run {
    let mut run = Run::new(controller());
    let limits = config().joint_limits;
    let qb = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &qb[..]], &limits, 0.5).expect("plan");
    run.step_with(&[], None, None, Some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None }));
    for _ in 0..50 {
        run.step();
    }
    assert!(run.trace.last().expect("row").qd.iter().any(|v| v.abs() > 0.05), "moving before the fault");
    run
}

/// Runs a joint-space motion for 0.5 s, then `inject` one faulty cycle, then 1 s of valid
/// cycles; returns the run and the index of the faulty cycle.
fn fault_run(inject: impl FnOnce(&mut Run) -> Status) -> (Run, usize, Status) {
    let mut run = moving_run();
    let k = run.trace.len();
    let status = inject(&mut run);
    for _ in 0..100 {
        run.step();
    }
    (run, k, status)
}

fn check_fault(run: &Run, k: usize, status: Status, expected: Status) {
    assert_eq!(status, expected);
    assert!(expected.is_fault());
    assert_eq!(run.trace[k].state, SupervisorState::Stopping);
    assert!(run
        .controller
        .events()
        .iter()
        .any(|e| e.kind == EventKind::Fault && e.detail == expected as i32));
    // Latched: the status stays the fault, and the arm ends stopped, at rest.
    assert!(run.trace[k..].iter().all(|r| r.status == expected));
    let last = run.trace.last().expect("row");
    assert_eq!(last.state, SupervisorState::Stopped);
    assert!(last.qd.iter().all(|v| *v == 0.0));
    assert_limits(&run.trace, &config().joint_limits);
}

#[test]
fn nan_in_the_measured_joints() {
    let (run, k, status) = fault_run(|run| {
        run.q[2] = Real::NAN;
        let s = run.step();
        // The robot's state is the last command again (a perfect robot); only the reading was bad.
        run.q = run.trace[run.trace.len() - 2].q;
        s
    });
    check_fault(&run, k, status, Status::FaultNonFinite);
}

#[test]
fn nan_in_vision_human_torque_or_plan_time() {
    let m = [VisionMeasurement { t_s: 0.0, object_in_base_m: Vec3::new(0.5, Real::NAN, 0.4) }];
    let (run, k, status) = fault_run(|run| run.step_with(&m, None, None, None));
    check_fault(&run, k, status, Status::FaultNonFinite);

    let mut h = person(0.0, 1.5, Vec3::new(1.2, 0.0, 1.1));
    h.gaze_in_base.x = Real::INFINITY;
    let (run, k, status) = fault_run(|run| run.step_with(&[], Some(&h), None, None));
    check_fault(&run, k, status, Status::FaultNonFinite);

    let tau = [0.0, 0.0, Real::NAN, 0.0, 0.0, 0.0, 0.0];
    let (run, k, status) = fault_run(|run| run.step_with(&[], None, Some(&tau), None));
    check_fault(&run, k, status, Status::FaultNonFinite);

    let plan =
        JointTrajectory::through_waypoints(&[&Q0[..], &Q0[..]], &config().joint_limits, 0.5).expect("plan");
    let (run, k, status) = fault_run(|run| {
        run.step_with(
            &[],
            None,
            None,
            Some(PlanUpdate { t1_s: Real::NAN, trajectory: &plan, object_in_base_m: None }),
        )
    });
    check_fault(&run, k, status, Status::FaultNonFinite);
}

#[test]
fn late_cycle() {
    let (run, k, status) = fault_run(|run| {
        // 14 ms after the last cycle instead of 10 ms.
        let t = run.t_s() + 0.004;
        let (q, qd) = (run.q, run.qd);
        let obs = Observation::joints(t, &q, &qd);
        let s = run.controller.step(&obs, &mut run.command);
        run.k += 1;
        record(run, t, s);
        s
    });
    check_fault(&run, k, status, Status::FaultLateCycle);
}

#[test]
fn missed_cycle() {
    let (run, k, status) = fault_run(|run| {
        run.k += 1; // one cycle never came
        run.step()
    });
    check_fault(&run, k, status, Status::FaultMissedCycle);
}

#[test]
fn time_not_increasing() {
    let (run, k, status) = fault_run(|run| {
        run.k -= 1; // the same time again
        run.step()
    });
    check_fault(&run, k, status, Status::FaultTimeNotIncreasing);
}

#[test]
fn wrong_number_of_joints() {
    let (run, k, status) = fault_run(|run| {
        let t = run.t_s();
        let q = [0.0; 6];
        let obs = Observation::joints(t, &q, &q);
        let s = run.controller.step(&obs, &mut run.command);
        run.k += 1;
        record(run, t, s);
        s
    });
    check_fault(&run, k, status, Status::FaultObservationShape);
}

#[test]
fn plan_that_violates_the_limits() {
    let mut fast = config().joint_limits;
    for i in 0..7 {
        fast.velocity_max_rad_s[i] *= 3.0;
        fast.acceleration_max_rad_s2[i] *= 3.0;
        fast.jerk_max_rad_s3[i] *= 3.0;
    }
    let far = [1.5, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];
    let (run, k, status) = fault_run(|run| {
        // Starts where the arm is (at rest after a hold would not matter: limits come first).
        let plan = JointTrajectory::through_waypoints(&[&run.q[..], &far[..]], &fast, 1.0).expect("plan");
        let t = run.t_s();
        run.step_with(
            &[],
            None,
            None,
            Some(PlanUpdate { t1_s: t, trajectory: &plan, object_in_base_m: None }),
        )
    });
    check_fault(&run, k, status, Status::FaultPlanLimits);
    assert!(run.controller.events().iter().any(|e| e.kind == EventKind::PlanRejected));
}

#[test]
fn plan_that_starts_away_from_the_predicted_state() {
    let elsewhere = [-0.5, 0.9, 0.0, -1.0, 0.0, 0.9, 0.0];
    let goal = [-0.6, 0.9, 0.0, -1.0, 0.0, 0.9, 0.0];
    let plan = JointTrajectory::through_waypoints(&[&elsewhere[..], &goal[..]], &config().joint_limits, 0.5)
        .expect("plan");
    let (run, k, status) = fault_run(|run| {
        let t = run.t_s();
        run.step_with(
            &[],
            None,
            None,
            Some(PlanUpdate { t1_s: t + 0.2, trajectory: &plan, object_in_base_m: None }),
        )
    });
    check_fault(&run, k, status, Status::FaultPlanStart);
}

#[test]
fn arm_not_following_its_commands() {
    let (run, k, status) = fault_run(|run| {
        run.q[3] += 0.3; // the measured joint is 0.3 rad away from the command
        let s = run.step();
        run.q = run.trace[run.trace.len() - 2].q;
        s
    });
    check_fault(&run, k, status, Status::FaultFollowingError);
}

#[test]
fn a_fault_that_persists_is_logged_once_until_reset() {
    // The person holds the arm 0.3 rad off its command for the whole second after the fault:
    // every cycle fails the following check, and the log says so once.
    let mut run = moving_run();
    let faults = |run: &Run| run.controller.events().iter().filter(|e| e.kind == EventKind::Fault).count();
    for _ in 0..100 {
        let held = run.trace.last().expect("row").q;
        run.q = held;
        run.q[3] += 0.3;
        assert_eq!(run.step(), Status::FaultFollowingError);
        // The step copied the command into the measured state; the push goes on next cycle.
    }
    assert_eq!(faults(&run), 1, "one fault entry for 100 faulty cycles");
    run.controller.reset();
    run.q[3] += 0.3;
    run.step();
    run.q[3] += 0.3;
    assert_eq!(run.step(), Status::FaultFollowingError);
    assert_eq!(faults(&run), 2, "after a reset the same fault is news again");
}

#[test]
fn reset_clears_a_latched_fault() {
    let (mut run, _, _) = fault_run(|run| {
        run.k += 1;
        run.step()
    });
    assert_eq!(run.controller.state(), SupervisorState::Stopped);
    run.controller.reset();
    let s = run.step();
    assert_eq!(s, Status::Idle);
    assert_eq!(run.controller.events().last().map(|e| e.kind), Some(EventKind::Started));
}

fn record(run: &mut Run, t_s: Real, status: Status) {
    let c = run.command;
    run.q.copy_from_slice(&c.q_rad[..7]);
    run.qd.copy_from_slice(&c.qd_rad_s[..7]);
    let mut qdd = [0.0; 7];
    qdd.copy_from_slice(&c.qdd_rad_s2[..7]);
    run.trace.push(Row {
        t_s,
        status,
        state: c.state,
        mode: c.mode,
        primitive: c.primitive,
        q: run.q,
        qd: run.qd,
        qdd,
        speed_factor: c.speed_factor,
        clearance_m: c.clearance_m,
        replan_requested: c.replan_requested,
    });
}
