//! The joint guard keeps the position limits whatever velocity references the Cartesian modes
//! send: a joint driven toward its limit at full speed, or by references that jump at random
//! near the limits, never gets a command past the limit, and every command keeps v, a and jerk
//! within theirs.

mod common;

use common::*;
use lissom_controller::*;
use lissom_test_support::Rng;

fn trials() -> usize {
    std::env::var("LISSOM_GUARD_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(40)
}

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

#[test]
fn random_velocity_references_near_the_limits_keep_every_limit() {
    let limits = config().joint_limits;
    let mut rng = Rng::new(0x005a_fe11);
    for _ in 0..trials() {
        // Every joint anywhere within 0.3 rad of one of its limits.
        let q: [Real; 7] = std::array::from_fn(|i| {
            if rng.uniform(0.0, 1.0) < 0.5 {
                limits.position_min_rad[i] + rng.uniform(0.0, 0.3)
            } else {
                limits.position_max_rad[i] - rng.uniform(0.0, 0.3)
            }
        });
        let mut guard = JointGuard::new(&limits, CYCLE_S, 0.05, &q);
        // References that jump every few cycles between +-vmax and random values.
        let mut current = [0.0; 7];
        let trace = drive(&mut guard, 300, |k| {
            if k % 7 == 0 {
                for (i, reference) in current.iter_mut().enumerate() {
                    let vmax = limits.velocity_max_rad_s[i];
                    *reference = if rng.uniform(0.0, 1.0) < 0.5 {
                        vmax.copysign(rng.uniform(-1.0, 1.0))
                    } else {
                        rng.uniform(-vmax, vmax)
                    };
                }
            }
            current
        });
        assert_limits(&trace, &limits);
    }
}
