//! `CollisionClearance` (the monitor over lissom-collision): its distances against the
//! built-in `CapsuleClearance` on the same capsules, its swept check between two clear
//! configurations, and the controller's predicted-collision stop with it.

mod common;

use common::*;
use lissom_controller::*;

/// End of the planned motion of the scenario tests (the same as in `scenarios.rs`).
const QB: [Real; 7] = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];

fn trials(default: usize) -> usize {
    std::env::var("LISSOM_CONTROLLER_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn collision_monitor() -> CollisionClearance {
    CollisionClearance::new(&model(), &[]).expect("collision monitor")
}

#[test]
fn agrees_with_capsule_clearance_on_random_arms_and_people() {
    let m = model();
    let mut exact = CollisionClearance::new(&m, &[]).expect("collision monitor");
    let mut built_in = CapsuleClearance::new(&m);
    // Both exact at every distance: no bounding-sphere cap on the built-in one.
    built_in.exact_below_m = Real::INFINITY;
    let mut rng = Lcg(0x5eed_c011);
    let mut near = 0;
    let n = trials(300);
    for trial in 0..n {
        let mut q = [0.0; 7];
        for (qi, joint) in q.iter_mut().zip(m.joints()) {
            let (lo, hi) = (joint.limits.position_min_rad, joint.limits.position_max_rad);
            *qi = lo + (hi - lo) * rng.uniform();
        }
        // The hand somewhere around the flange (often touching it), the person 0.3-1.3 m out.
        let flange = flange_in_base(&q);
        let offset = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 0.6;
        let x = (flange.x.abs() + 0.3 + rng.uniform()) * if flange.x < 0.0 { -1.0 } else { 1.0 };
        let h = person_at(0.0, x, flange.y + rng.uniform() - 0.5, flange + offset);
        exact.set_human(&h);
        built_in.set_human(&h);
        let a = exact.clearance_m(&m, &q);
        let b = built_in.clearance_m(&m, &q);
        assert!(a.is_finite(), "trial {trial}: {a}");
        assert!((a - b).abs() < 1e-9, "trial {trial}: collision {a} vs capsule {b} at q {q:?}");
        near += usize::from(a < 0.3);
    }
    // The draws must exercise the distances the controller acts on, contact included.
    assert!(near * 5 > n, "only {near} of {n} trials closer than 0.3 m");
}

#[test]
fn no_person_is_infinitely_far_and_a_bad_capsule_is_contact() {
    let m = model();
    let mut monitor = collision_monitor();
    assert_eq!(monitor.clearance_m(&m, &Q0), Real::INFINITY);
    let mut h = person(0.0, 1.0, Vec3::new(0.6, 0.0, 1.0));
    monitor.set_human(&h);
    assert!(monitor.clearance_m(&m, &Q0).is_finite());
    monitor.clear_human();
    assert_eq!(monitor.clearance_m(&m, &Q0), Real::INFINITY);
    h.capsules[1].radius_m = -0.1;
    monitor.set_human(&h);
    assert_eq!(monitor.clearance_m(&m, &Q0), 0.0);
    assert_eq!(monitor.swept_clearance_m(&m, &Q0, &Q0), 0.0);
    // A wrong-length configuration is treated as touching, not as clear.
    h.capsules[1].radius_m = 0.1;
    monitor.set_human(&h);
    assert_eq!(monitor.clearance_m(&m, &Q0[..6]), 0.0);
}

#[test]
fn static_obstacles_count_and_stay_when_the_person_changes() {
    let m = model();
    // A 2 cm sphere 0.2 m above the flange at Q0: the arm's clearance is below 0.2 m.
    let above = flange_in_base(&Q0) + Vec3::new(0.0, 0.0, 0.2);
    let ball = lissom_collision::WorldCapsule::new(above.into(), above.into(), 0.02).expect("capsule");
    let mut monitor =
        CollisionClearance::new(&m, &[lissom_collision::Obstacle::Capsule(ball)]).expect("monitor");
    let alone = monitor.clearance_m(&m, &Q0);
    assert!(alone < 0.18 && alone > 0.0, "{alone}");
    monitor.set_human(&person(0.0, 3.0, Vec3::new(2.5, 0.0, 1.0)));
    assert_eq!(monitor.clearance_m(&m, &Q0), alone);
    monitor.clear_human();
    assert_eq!(monitor.clearance_m(&m, &Q0), alone);
}

#[test]
fn swept_check_catches_a_collision_between_two_clear_configurations() {
    let m = model();
    let mut q_from = Q0;
    let mut q_to = Q0;
    q_from[0] = -1.6;
    q_to[0] = 1.6;
    // A small ball where the flange passes 3/8 of the way: between the samples of the
    // default 4-step check (1/4, 1/2) but hit by the motion.
    let mut q_hit = Q0;
    q_hit[0] = -1.6 + 0.375 * 3.2;
    let hit = flange_in_base(&q_hit);
    let mut h = Human::new(0.0, Vec3::new(2.0, 0.0, 1.6), Vec3::new(-1.0, 0.0, 0.0), hit);
    h.push_capsule(BodyCapsule { a_in_base_m: hit, b_in_base_m: hit, radius_m: 0.01 });
    let mut monitor = collision_monitor();
    monitor.set_human(&h);
    let stop_m = monitor.stop_margin_m;
    let from_m = monitor.clearance_m(&m, &q_from);
    let to_m = monitor.clearance_m(&m, &q_to);
    assert!(from_m > stop_m && to_m > stop_m, "ends not clear: {from_m}, {to_m}");
    assert!(monitor.clearance_m(&m, &q_hit) < 0.0, "the ball is not on the path");
    let swept = monitor.swept_clearance_m(&m, &q_from, &q_to);
    assert!(swept < stop_m, "swept clearance {swept} misses the ball");
    // The sampled default of the trait misses it: the sweep is what catches it.
    let mut sampled = CapsuleClearance::new(&m);
    sampled.set_human(&h);
    let sampled_m = sampled.swept_clearance_m(&m, &q_from, &q_to);
    assert!(sampled_m > stop_m, "the 4-sample check already sees it ({sampled_m})");
}

#[test]
fn swept_clearance_is_a_lower_bound_of_the_sampled_distance() {
    let m = model();
    let mut monitor = collision_monitor();
    let mut rng = Lcg(0xb0_0d);
    let n = trials(40);
    // Trials with the swept clearance above the slow margin, between the margins, below.
    let mut bands = [0usize; 3];
    for trial in 0..n {
        let mut q_from = Q0;
        let mut q_to = Q0;
        for i in 0..7 {
            q_from[i] += 0.6 * (rng.uniform() - 0.5);
            q_to[i] = q_from[i] + 0.4 * (rng.uniform() - 0.5);
        }
        let hand = flange_in_base(&q_to) + Vec3::new(0.9 * rng.uniform(), 0.0, 0.3 * rng.uniform());
        monitor.set_human(&person(0.0, hand.x + 0.4, hand));
        let swept = monitor.swept_clearance_m(&m, &q_from, &q_to);
        let mut sampled = Real::INFINITY;
        for k in 0..=200 {
            let s = k as Real / 200.0;
            let q: Vec<Real> = (0..7).map(|i| q_from[i] + s * (q_to[i] - q_from[i])).collect();
            sampled = sampled.min(monitor.clearance_m(&m, &q));
        }
        let band = if swept >= monitor.slow_margin_m {
            0
        } else if swept >= monitor.stop_margin_m {
            1
        } else {
            2
        };
        bands[band] += 1;
        // Proven when at least the stop margin; below it the motion may come that close.
        if swept >= monitor.stop_margin_m {
            assert!(swept <= sampled + 1e-12, "trial {trial}: swept {swept} above sampled {sampled}");
        } else {
            assert!(sampled < monitor.slow_margin_m, "trial {trial}: {swept} but sampled {sampled}");
        }
    }
    assert!(bands.iter().all(|&b| b > 0), "not every case drawn: {bands:?}");
}

#[test]
fn predicted_collision_stops_before_contact_with_the_collision_monitor() {
    let m = model();
    let controller =
        Controller::new(m.clone(), config(), Box::new(collision_monitor()), &Q0).expect("controller");
    let mut run = Run::new(controller);
    let main = {
        let limits = config().joint_limits;
        JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &limits, 0.5).expect("plan")
    };
    // A person standing right on the path's end point.
    let tool_end = flange_in_base(&QB);
    let mut h = person(0.0, tool_end.x + 0.1, tool_end);
    h.looking = Some(true);
    run.step_with(
        &[],
        Some(&h),
        None,
        Some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None }),
    );
    for _ in 0..400 {
        h.t_s = run.t_s();
        run.step_with(&[], Some(&h), None, None);
    }
    assert_limits(&run.trace, &run.controller.config().joint_limits);
    let stop = run.trace.iter().position(|r| r.state == SupervisorState::Stopping).expect("stop");
    assert_eq!(run.trace[stop].status, Status::StopCollisionPredicted);
    // The stop came early enough: no commanded configuration touches the person (checked
    // with the other monitor, so the check does not grade itself).
    let mut check = CapsuleClearance::new(&m);
    check.exact_below_m = Real::INFINITY;
    check.set_human(&h);
    let closest = run.trace.iter().map(|r| check.clearance_m(&m, &r.q)).fold(Real::INFINITY, Real::min);
    assert!(closest > 0.0, "the arm reached the person (clearance {closest})");
    assert_eq!(run.trace.last().expect("row").state, SupervisorState::Stopped);
}
