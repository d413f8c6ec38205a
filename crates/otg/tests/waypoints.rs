//! Trajectories through intermediate waypoints (`plan_waypoints`): every waypoint passed,
//! continuity at every joint, limits held at dense sampling, target reached, and the duration
//! between the straight trajectory (a lower bound) and the stop-at-every-waypoint one.
//!
//! Trials per family: `LISSOM_WAYPOINT_TRIALS` (default 40).
// A failing check reports the problem that broke it.
#![allow(clippy::panic, clippy::unwrap_used)]

mod common;

use common::{full_state, Rng};
use lissom_otg::{
    plan, plan_waypoints, plan_waypoints_with, DurationDiscretization, Input, InputError, Synchronization,
    Trajectory, WaypointError, WaypointSettings, WaypointTrajectory, MAX_DOFS, MAX_WAYPOINTS,
};

fn trials() -> usize {
    std::env::var("LISSOM_WAYPOINT_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(40)
}

/// Row-major waypoints: `k` of them, either anywhere in the box (zigzags, many DoFs turning
/// back) or near the straight line from the current to the target position (paths like a
/// planner's, most DoFs keeping their direction).
fn waypoints(rng: &mut Rng, input: &Input, k: usize, along: bool) -> Vec<f64> {
    let n = input.dofs;
    let mut w = Vec::with_capacity(k * n);
    for i in 0..k {
        let s = (i + 1) as f64 / (k + 1) as f64;
        for j in 0..n {
            let (p0, pf) = (input.current_position[j], input.target_position[j]);
            w.push(if along { p0 + s * (pf - p0) + rng.uniform(-0.5, 0.5) } else { rng.uniform(-5.0, 5.0) });
        }
    }
    w
}

/// The stop-at-every-waypoint reference, planned segment by segment with `plan`.
fn stop_at_each_s(input: &Input, w: &[f64]) -> f64 {
    let n = input.dofs;
    let k = w.len() / n;
    let mut total = 0.0;
    let mut traj = Trajectory::new();
    for s in 0..=k {
        let mut seg = *input;
        seg.minimum_duration_s = None;
        if s > 0 {
            seg.current_position[..n].copy_from_slice(&w[(s - 1) * n..s * n]);
            seg.current_velocity = [0.0; MAX_DOFS];
            seg.current_acceleration = [0.0; MAX_DOFS];
        }
        if s < k {
            seg.target_position[..n].copy_from_slice(&w[s * n..(s + 1) * n]);
            seg.target_velocity = [0.0; MAX_DOFS];
            seg.target_acceleration = [0.0; MAX_DOFS];
            if seg.synchronization == Synchronization::None {
                seg.synchronization = Synchronization::TimeIfNecessary;
            }
        }
        plan(&seg, &mut traj).expect("rest-to-rest segment plans");
        total += traj.duration_s();
    }
    total
}

fn straight_s(input: &Input) -> f64 {
    let mut traj = Trajectory::new();
    plan(input, &mut traj).expect("straight problem plans");
    traj.duration_s()
}

/// Every invariant of a trajectory through waypoints; panics with the problem on failure.
fn check(input: &Input, w: &[f64], t: &WaypointTrajectory) {
    let n = input.dofs;
    let k = w.len() / n;
    assert_eq!(t.segment_count(), k + 1);
    let state = |time: f64| {
        let mut s = [[0.0; MAX_DOFS]; 4];
        let [p, v, a, j] = &mut s;
        t.at(time, p, v, a, j);
        s
    };
    let tol = |x: f64| 1e-9 * (1.0 + x.abs());
    // Joints: the end of segment s equals the start of segment s + 1, and is the waypoint.
    for s in 0..k {
        let seg = t.segment(s);
        let next = t.segment(s + 1);
        for j in (0..n).filter(|&j| input.enabled[j]) {
            let (pe, ve, ae) = seg.profile(j).end();
            let (ps, vs, as_, _) = next.profile(j).at(0.0);
            let wp = w[s * n + j];
            assert!(
                (pe - wp).abs() <= tol(wp),
                "segment {s} ends at {pe}, waypoint {wp} (dof {j}) {input:?}"
            );
            assert!((pe - ps).abs() <= tol(wp), "position jump at joint {s} dof {j}");
            assert!((ve - vs).abs() <= tol(vs), "velocity jump {ve} -> {vs} at joint {s} dof {j}");
            assert!((ae - as_).abs() <= tol(as_), "acceleration jump {ae} -> {as_} at joint {s} dof {j}");
        }
        // Found by sampling the whole trajectory at the waypoint's time, from both sides.
        let tw = t.waypoint_time_s(s);
        for time in [tw, tw - 1e-13 * (1.0 + tw)] {
            let [p, ..] = state(time);
            for j in (0..n).filter(|&j| input.enabled[j]) {
                let wp = w[s * n + j];
                assert!(
                    (p[j] - wp).abs() <= 1e-9 * (1.0 + wp.abs()) + 1e-10,
                    "waypoint {s} dof {j} at {time} (joint {tw}): {} vs {wp}, segment durations {:?}, {input:?}",
                    p[j],
                    (0..t.segment_count()).map(|q| (t.segment(q).duration_s(), (0..n).map(|d| t.segment(q).profile(d).duration()).collect::<Vec<_>>())).collect::<Vec<_>>()
                );
            }
        }
        let v_end = seg_end_velocity(seg, n);
        for j in (0..n).filter(|&j| input.enabled[j]) {
            assert!(
                (t.waypoint_velocity(s)[j] - v_end[j]).abs() <= tol(v_end[j]),
                "waypoint {s} velocity dof {j}"
            );
        }
    }
    // Final state reached.
    let [p, v, a, _] = state(t.duration_s());
    for j in (0..n).filter(|&j| input.enabled[j]) {
        let last = t.segment(k).profile(j).end();
        assert!(
            (last.0 - input.target_position[j]).abs() <= tol(input.target_position[j]),
            "target p dof {j}"
        );
        assert!(
            (last.1 - input.target_velocity[j]).abs() <= tol(input.target_velocity[j]),
            "target v dof {j}"
        );
        assert!((last.2 - input.target_acceleration[j]).abs() <= tol(input.target_acceleration[j]));
        if input.synchronization != Synchronization::None {
            assert!((p[j] - input.target_position[j]).abs() <= tol(input.target_position[j]));
            assert!((v[j] - input.target_velocity[j]).abs() <= tol(input.target_velocity[j]));
            assert!((a[j] - input.target_acceleration[j]).abs() <= tol(input.target_acceleration[j]));
        }
    }
    // Limits at dense sampling (the current state is inside them in these families).
    let steps = 2000;
    for s in 0..=steps {
        let time = t.duration_s() * s as f64 / steps as f64;
        let [_, v, a, jerk] = state(time);
        // After its own end a DoF keeps its final acceleration (with `None`, the last segment
        // ends DoF by DoF): the limits are promised up to the end of its profile.
        let own_end = |j: usize| t.segment_start_s(k) + t.segment(k).profile(j).duration();
        for j in (0..n).filter(|&j| input.enabled[j] && time <= own_end(j)) {
            let (vmin, vmax) = (input.vmin(j), input.max_velocity[j]);
            let (amin, amax) = (input.amin(j), input.max_acceleration[j]);
            let ve = 1e-9 * (1.0 + vmax.abs().max(vmin.abs()));
            let ae = 1e-9 * (1.0 + amax.max(-amin));
            assert!(v[j] <= vmax + ve && v[j] >= vmin - ve, "v[{j}] = {} at {time}: {input:?} {w:?}", v[j]);
            assert!(a[j] <= amax + ae && a[j] >= amin - ae, "a[{j}] = {} at {time}", a[j]);
            assert!(jerk[j].abs() <= input.max_jerk[j] * (1.0 + 1e-12), "j[{j}] = {} at {time}", jerk[j]);
        }
    }
    // Position extrema agree with the samples (none lower or higher).
    for j in (0..n).filter(|&j| input.enabled[j]) {
        let e = t.position_extrema(j);
        let own_end = t.segment_start_s(k) + t.segment(k).profile(j).duration();
        for s in 0..=200 {
            let [p, ..] = state(own_end * s as f64 / 200.0);
            assert!(p[j] >= e.min - 1e-9 * (1.0 + e.min.abs()) && p[j] <= e.max + 1e-9 * (1.0 + e.max.abs()));
        }
        let [p, ..] = state(e.t_max_s);
        assert!((p[j] - e.max).abs() <= 1e-9 * (1.0 + e.max.abs()));
    }
}

fn seg_end_velocity(seg: &Trajectory, n: usize) -> Vec<f64> {
    (0..n).map(|j| seg.profile(j).end().1).collect()
}

/// Run one family; returns (ratios to the stop-at-each duration, ratios to the straight one).
fn family(seed: u64, sync: Synchronization, along: bool, rest: bool) -> (Vec<f64>, Vec<f64>) {
    let mut rng = Rng::new(seed);
    let mut traj = Box::new(WaypointTrajectory::new());
    let (mut to_stop, mut to_straight) = (Vec::new(), Vec::new());
    for _ in 0..trials() {
        let dofs = 1 + (rng.next_u64() % 7) as usize;
        let k = 1 + (rng.next_u64() % 5) as usize;
        let mut input = full_state(&mut rng, dofs, rest);
        input.synchronization = sync;
        let w = waypoints(&mut rng, &input, k, along);
        plan_waypoints(&input, &w, &mut traj).unwrap_or_else(|e| panic!("{e}: {input:?} {w:?}"));
        check(&input, &w, &traj);
        let stop = stop_at_each_s(&input, &w);
        let straight = straight_s(&input);
        let d = traj.duration_s();
        assert!(d <= stop * (1.0 + 1e-12), "{d} longer than stopping at each waypoint ({stop})");
        if matches!(sync, Synchronization::Time | Synchronization::Phase) {
            assert!(d >= straight * (1.0 - 1e-9), "{d} shorter than the straight optimum {straight}");
        }
        to_stop.push(d / stop);
        to_straight.push(d / straight);
    }
    (to_stop, to_straight)
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

#[test]
fn time_synchronized_waypoints_along_a_path() {
    let (stop, straight) = family(1, Synchronization::Time, true, false);
    println!("along, time: mean / stop {:.3}, mean / straight {:.3}", mean(&stop), mean(&straight));
    // Paths that mostly keep their direction: passing must beat stopping clearly on average.
    assert!(mean(&stop) < 0.9, "mean ratio to stop-at-each {}", mean(&stop));
}

#[test]
fn time_synchronized_zigzag_waypoints() {
    let (stop, straight) = family(2, Synchronization::Time, false, false);
    println!("zigzag, time: mean / stop {:.3}, mean / straight {:.3}", mean(&stop), mean(&straight));
    assert!(mean(&stop) < 1.0);
}

#[test]
fn rest_to_rest_with_every_synchronization_mode() {
    for (seed, sync) in [
        (3, Synchronization::Phase),
        (4, Synchronization::TimeIfNecessary),
        (5, Synchronization::None),
        (6, Synchronization::Time),
    ] {
        let (stop, _) = family(seed, sync, true, true);
        assert!(mean(&stop) < 0.95, "{sync:?}: mean ratio {}", mean(&stop));
    }
}

#[test]
fn full_state_with_every_synchronization_mode() {
    for (seed, sync) in
        [(7, Synchronization::Phase), (8, Synchronization::TimeIfNecessary), (9, Synchronization::None)]
    {
        family(seed, sync, false, false);
    }
}

#[test]
fn discrete_durations_and_a_minimum_duration() {
    let mut rng = Rng::new(10);
    let mut traj = Box::new(WaypointTrajectory::new());
    for trial in 0..trials() {
        let mut input = full_state(&mut rng, 3, trial % 2 == 0);
        input.duration_discretization = DurationDiscretization::Discrete;
        input.cycle_s = 0.01;
        let w = waypoints(&mut rng, &input, 3, true);
        plan_waypoints(&input, &w, &mut traj).expect("plans");
        check(&input, &w, &traj);
        for s in 0..traj.segment_count() {
            let d = traj.segment(s).duration_s() / 0.01;
            assert!((d - d.round()).abs() < 1e-9, "segment {s} lasts {d} cycles");
        }
        // A minimum duration longer than the trajectory stretches it to exactly that.
        let mut slow = input;
        slow.duration_discretization = DurationDiscretization::Continuous;
        let minimum = 1.5 * traj.duration_s();
        slow.minimum_duration_s = Some(minimum);
        plan_waypoints(&slow, &w, &mut traj).expect("plans");
        check(&slow, &w, &traj);
        assert!((traj.duration_s() - minimum).abs() < 1e-9 * minimum, "{} vs {minimum}", traj.duration_s());
    }
}

#[test]
fn disabled_dofs_keep_their_acceleration_through_every_segment() {
    let mut rng = Rng::new(11);
    let mut input = full_state(&mut rng, 3, false);
    input.enabled[1] = false;
    let w = waypoints(&mut rng, &input, 3, true);
    let mut traj = Box::new(WaypointTrajectory::new());
    plan_waypoints(&input, &w, &mut traj).expect("plans");
    check(&input, &w, &traj);
    let (p0, v0, a0) = (input.current_position[1], input.current_velocity[1], input.current_acceleration[1]);
    for s in 0..=50 {
        let time = traj.duration_s() * s as f64 / 50.0;
        let mut st = [[0.0; MAX_DOFS]; 4];
        let [p, v, a, j] = &mut st;
        traj.at(time, p, v, a, j);
        let expected = p0 + v0 * time + a0 * time * time / 2.0;
        assert!((p[1] - expected).abs() < 1e-9 * (1.0 + expected.abs()), "{} vs {expected}", p[1]);
    }
}

#[test]
fn no_waypoints_is_the_plain_plan_and_more_search_is_never_worse() {
    let mut rng = Rng::new(12);
    let mut traj = Box::new(WaypointTrajectory::new());
    for _ in 0..trials() {
        let input = full_state(&mut rng, 4, false);
        plan_waypoints(&input, &[], &mut traj).expect("plans");
        assert_eq!(traj.duration_s(), straight_s(&input));
        let w = waypoints(&mut rng, &input, 3, true);
        let quick = WaypointSettings { speed_sweeps: 1, dof_sweeps: 0, tolerance: 1e-4 };
        plan_waypoints_with(&input, &w, &quick, &mut traj).expect("plans");
        let d_quick = traj.duration_s();
        let none = WaypointSettings { speed_sweeps: 0, dof_sweeps: 0, tolerance: 1e-4 };
        plan_waypoints_with(&input, &w, &none, &mut traj).expect("plans");
        assert_eq!(traj.duration_s(), stop_at_each_s(&input, &w), "no search is the stop at each waypoint");
        plan_waypoints(&input, &w, &mut traj).expect("plans");
        assert!(traj.duration_s() <= d_quick, "default search {} vs one sweep {d_quick}", traj.duration_s());
    }
}

#[test]
fn bad_waypoints_are_typed_errors() {
    let input = full_state(&mut Rng::new(13), 3, true);
    let mut traj = Box::new(WaypointTrajectory::new());
    let err = plan_waypoints(&input, &[0.0; 4], &mut traj).unwrap_err();
    assert_eq!(err, WaypointError::Length { len: 4, dofs: 3 });
    let mut w = vec![0.5; 6];
    w[4] = f64::NAN;
    match plan_waypoints(&input, &w, &mut traj).unwrap_err() {
        WaypointError::NotFinite { index: 1, dof: 1, value } => assert!(value.is_nan()),
        other => panic!("{other:?}"),
    }
    w[4] = f64::INFINITY;
    assert!(matches!(
        plan_waypoints(&input, &w, &mut traj),
        Err(WaypointError::NotFinite { index: 1, dof: 1, .. })
    ));
    let many = vec![0.0; 3 * (MAX_WAYPOINTS + 1)];
    assert_eq!(
        plan_waypoints(&input, &many, &mut traj).unwrap_err(),
        WaypointError::TooMany { count: MAX_WAYPOINTS + 1 }
    );
    let mut velocity = input;
    velocity.control_interface = lissom_otg::ControlInterface::Velocity;
    assert_eq!(
        plan_waypoints(&velocity, &[0.0; 3], &mut traj).unwrap_err(),
        WaypointError::VelocityInterface
    );
    let mut bad = input;
    bad.max_jerk[2] = -1.0;
    assert!(matches!(
        plan_waypoints(&bad, &[0.0; 3], &mut traj),
        Err(WaypointError::InvalidInput(InputError::LimitSign { field: "max_jerk", dof: 2, .. }))
    ));
    // A NaN entry of a disabled DoF is ignored, as the DoF's waypoints are.
    let mut off = input;
    off.enabled[1] = false;
    w[4] = f64::NAN;
    plan_waypoints(&off, &w, &mut traj).expect("disabled DoF's waypoint entries are ignored");
    assert_eq!(traj.segment_count(), 3);
}

#[test]
fn the_full_capacity_plans() {
    let mut rng = Rng::new(14);
    let input = full_state(&mut rng, 7, false);
    let w = waypoints(&mut rng, &input, MAX_WAYPOINTS, true);
    let mut traj = Box::new(WaypointTrajectory::new());
    plan_waypoints(&input, &w, &mut traj).expect("plans");
    check(&input, &w, &traj);
    assert!(traj.duration_s() < stop_at_each_s(&input, &w));
}
