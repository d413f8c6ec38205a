//! The joint guard keeps the position limits whatever velocity references the Cartesian modes
//! send: a joint driven toward its limit at full speed never gets a command past the limit, and
//! every command keeps v, a and jerk within theirs.

mod common;

use common::*;
use lissom_controller::*;

/// Drive `guard` with `reference(k)` for `cycles` cycles; the trace of its commands.
fn drive(guard: &mut JointGuard, cycles: usize, mut reference: impl FnMut(usize) -> [Real; 7]) -> Vec<Row> {
    let mut trace = Vec::with_capacity(cycles);
    for k in 0..cycles {
        let qd_ref = reference(k);
        guard.track_velocity(&qd_ref, &[0.0; 7]).expect("track_velocity");
        let s = guard.state();
        let mut row = Row {
            t_s: k as Real * CYCLE_S,
            status: Status::Executing,
            state: SupervisorState::Executing,
            mode: None,
            primitive: None,
            q: [0.0; 7],
            qd: [0.0; 7],
            qdd: [0.0; 7],
            speed_factor: 1.0,
            clearance_m: Real::INFINITY,
            replan_requested: false,
        };
        row.q.copy_from_slice(&s.q[..7]);
        row.qd.copy_from_slice(&s.qd[..7]);
        row.qdd.copy_from_slice(&s.qdd[..7]);
        trace.push(row);
    }
    trace
}

#[test]
fn full_speed_toward_a_limit_stops_inside_it() {
    // The campaign's case: the wrist joint (index 5) driven toward its lower limit by the
    // velocity IK, from a pose 0.2 rad inside it.
    let limits = config().joint_limits;
    for joint in 0..7 {
        for sign in [-1.0, 1.0] {
            let mut q = [0.0; 7];
            q[joint] = if sign < 0.0 {
                limits.position_min_rad[joint] + 0.2
            } else {
                limits.position_max_rad[joint] - 0.2
            };
            let mut guard = JointGuard::new(&limits, CYCLE_S, 0.05, &q);
            let trace = drive(&mut guard, 200, |_| {
                let mut r = [0.0; 7];
                r[joint] = sign * limits.velocity_max_rad_s[joint];
                r
            });
            assert_limits(&trace, &limits);
            let last = trace.last().expect("row");
            assert!(last.qd[joint].abs() < 1e-9, "joint {joint} at rest at the end");
        }
    }
}
