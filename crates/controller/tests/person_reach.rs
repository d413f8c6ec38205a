//! How far a person capsule can move (`PersonReach`), the separation's growth, and its inverse
//! the slow-down uses; and the plans a task builds (`JointTrajectory::then`, `from_state`).

#![allow(clippy::needless_range_loop)] // joint loops read clearer with the index

mod common;

use common::*;
use lissom_controller::*;
use lissom_test_support::Rng;

fn trials(default: usize) -> usize {
    std::env::var("LISSOM_CONTROLLER_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// The distance by brute force: integrate the speed `min(v + a t, ...)` is not the model (the
/// cap is on the distance), so integrate the uncapped motion and cap the distance.
fn distance_oracle(r: &PersonReach, t: Real) -> Real {
    let steps = 20_000;
    let dt = t / steps as Real;
    let mut d = 0.0;
    for k in 0..steps {
        let tk = (k as Real + 0.5) * dt;
        d += (r.speed_m_s + r.acceleration_m_s2 * tk) * dt;
    }
    d.min(r.standard_m_s * t)
}

#[test]
fn the_reach_accelerates_from_the_measured_speed_and_stops_at_the_standard_speed() {
    let sep = config().separation;
    // A still limb: 10 m/s^2 from rest, 2 m/s at most.
    let limb = sep.reach_of(CapsuleKind::Limb, 0.0);
    assert!((limb.distance_m(0.1) - 0.5 * 10.0 * 0.01).abs() < 1e-12);
    assert!((limb.distance_m(1.0) - 2.0).abs() < 1e-12);
    // The offering arm never below its floor; a fast measured limb above the standard speed.
    let offering = sep.reach_of(CapsuleKind::Offering, 0.0);
    assert_eq!(offering.speed_m_s, sep.offering_speed_m_s);
    let fast = sep.reach_of(CapsuleKind::Limb, 3.0);
    assert!((fast.distance_m(0.5) - 1.5).abs() < 1e-12);
    let body = sep.reach_of(CapsuleKind::Body, 0.0);
    assert!((body.distance_m(2.0) - 1.6 * 2.0).abs() < 1e-12);
    let mut rng = Rng::new(11);
    for _ in 0..200 {
        let r = sep.reach_of(CapsuleKind::Limb, rng.uniform(0.0, 2.5));
        let t = rng.uniform(0.0, 1.0);
        assert!((r.distance_m(t) - distance_oracle(&r, t)).abs() < 1e-6, "{r:?} at {t}");
    }
}

#[test]
fn the_extra_stop_time_covers_exactly_the_slack() {
    let mut rng = Rng::new(12);
    for _ in 0..trials(2000) {
        let r = PersonReach {
            speed_m_s: rng.uniform(0.0, 2.5),
            acceleration_m_s2: rng.uniform(0.5, 20.0),
            standard_m_s: rng.uniform(0.5, 3.0),
        };
        let t = rng.uniform(0.0, 0.8);
        let slack = rng.uniform(0.0, 0.8);
        let x = r.extra_time_s(t, slack);
        assert!(x >= 0.0);
        let covered = r.distance_m(t + x) - r.distance_m(t);
        assert!(
            (covered - slack).abs() < 1e-9 * (1.0 + slack),
            "{r:?} t {t} slack {slack}: x {x} covers {covered}"
        );
    }
}

#[test]
fn the_bound_of_two_reaches_is_never_shorter_than_either() {
    let sep = config().separation;
    let a = sep.reach_of(CapsuleKind::Body, 0.3);
    let b = sep.reach_of(CapsuleKind::Offering, 0.1);
    let m = a.max(&b);
    for k in 0..=100 {
        let t = k as Real * 0.01;
        assert!(m.distance_m(t) >= a.distance_m(t).max(b.distance_m(t)) - 1e-15);
    }
}

#[test]
fn a_plan_followed_by_another_is_one_continuous_trajectory() {
    let limits = config().joint_limits;
    let first = JointTrajectory::through_waypoints(&[&Q0[..], &QC[..]], &limits, 0.5).expect("first");
    let back = JointTrajectory::through_waypoints(&[&QC[..], &Q0[..]], &limits, 0.3).expect("second");
    let both = first.then(&back).expect("then");
    assert_eq!(both.n_pieces(), first.n_pieces() + back.n_pieces());
    assert!((both.duration_s() - first.duration_s() - back.duration_s()).abs() < 1e-12);
    let (mut s, mut e) = (JointState::zero(), JointState::zero());
    both.sample(first.duration_s() + 0.3, &mut s);
    back.sample(0.3, &mut e);
    assert!(s.max_difference(&e, 7).0 < 1e-12);
    // Not continuous: the second plan does not start where the first ends.
    assert!(first.then(&first).is_err());
}

#[test]
fn a_plan_from_a_moving_state_starts_there_and_ends_at_rest_within_the_limits() {
    let limits = config().joint_limits;
    let mut rng = Rng::new(13);
    for _ in 0..trials(50) {
        let mut start = JointState::zero();
        for i in 0..7 {
            start.q[i] = Q0[i] + rng.uniform(-0.3, 0.3);
            start.qd[i] = rng.uniform(-0.5, 0.5) * limits.velocity_max_rad_s[i];
            start.qdd[i] = rng.uniform(-0.3, 0.3) * limits.acceleration_max_rad_s2[i];
        }
        let plan = JointTrajectory::from_state(&start, &QC, &limits, 0.3).expect("plan");
        let mut s = JointState::zero();
        plan.sample(0.0, &mut s);
        let (dq, dqd, dqdd) = s.max_difference(&start, 7);
        assert!(dq < 1e-12 && dqd < 1e-12 && dqdd < 1e-9, "start {dq} {dqd} {dqdd}");
        plan.sample(plan.duration_s(), &mut s);
        assert!(s.max_difference(&JointState::at_rest(&QC), 7).0 < 1e-9);
        assert!(plan.limit_violation(&limits).is_none());
    }
}
