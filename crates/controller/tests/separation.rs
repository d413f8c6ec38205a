//! Speed and separation monitoring on its own geometry: an intruding forearm moving straight
//! at the moving arm, cycle by cycle through `Controller::step` with the lissom-collision
//! monitor, must find the arm at rest whenever it touches it. The oracle is independent of the
//! monitor: the arm's capsules from forward kinematics and a point-to-segment distance over a
//! dense sampling of one segment, written here.

#![allow(clippy::needless_range_loop)] // joint loops read clearer with the index

mod common;

use common::*;
use lissom_controller::*;

const QB: [Real; 7] = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];
/// The intruder: a forearm (hand leading) of this length and radius [m].
const FOREARM_M: Real = 0.3;
const FOREARM_RADIUS_M: Real = 0.045;
/// It starts this far from its aim point [m], and goes this far past it (into the arm).
const START_M: Real = 1.2;
const PAST_M: Real = 0.15;
/// Samples of the sampled segment in the oracle.
const ORACLE_SAMPLES: usize = 200;

fn trials(default: usize) -> usize {
    std::env::var("LISSOM_CONTROLLER_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

fn ssm_controller() -> Controller {
    let m = model();
    let monitor = Box::new(CollisionClearance::new(&m, &[]).expect("collision monitor"));
    Controller::new(m, config(), monitor, &Q0).expect("controller")
}

fn point_segment_m(p: &Vec3, a: &Vec3, b: &Vec3) -> Real {
    let ab = b - a;
    let len2 = ab.dot(&ab);
    let s = if len2 > 0.0 { ((p - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (p - (a + ab * s)).norm()
}

/// A lower bound of the surface distance between capsules `(a0, a1, ra)` and `(b0, b1, rb)`:
/// the sampled minimum over points of the first segment, less half the sample spacing.
fn capsule_gap_lower_m(a0: &Vec3, a1: &Vec3, ra: Real, b0: &Vec3, b1: &Vec3, rb: Real) -> Real {
    let mut d = Real::INFINITY;
    for k in 0..=ORACLE_SAMPLES {
        let p = a0 + (a1 - a0) * (k as Real / ORACLE_SAMPLES as Real);
        d = d.min(point_segment_m(&p, b0, b1));
    }
    d - 0.5 * (a1 - a0).norm() / ORACLE_SAMPLES as Real - ra - rb
}

/// Smallest surface distance (lower bound) between the arm at `q` and the capsule.
fn arm_gap_m(model: &lissom_kinematics::RobotModel, q: &[Real], b0: &Vec3, b1: &Vec3, rb: Real) -> Real {
    let mut poses = vec![lissom_kinematics::Pose::identity(); model.dofs() + 1];
    model.link_poses(q, &mut poses).expect("fk");
    let mut d = Real::INFINITY;
    for (link, pose) in model.links().iter().zip(&poses) {
        for cap in &link.capsules {
            let a0 = (pose * cap.a_in_link).coords;
            let a1 = (pose * cap.b_in_link).coords;
            d = d.min(capsule_gap_lower_m(&a0, &a1, cap.radius_m, b0, b1, rb));
        }
    }
    d
}

fn intruder(t_s: Real, aim: &Vec3, dir: &Vec3, speed_m_s: Real) -> (Vec3, Vec3) {
    let travelled = (speed_m_s * t_s).min(START_M + PAST_M);
    let hand = aim - dir * (START_M - travelled);
    (hand - dir * FOREARM_M, hand)
}

fn human_with(t_s: Real, a: &Vec3, b: &Vec3) -> Human {
    human_of(t_s, a, b, CapsuleKind::Limb)
}

fn human_of(t_s: Real, a: &Vec3, b: &Vec3, kind: CapsuleKind) -> Human {
    let far = Vec3::new(3.0, 0.0, 1.6);
    let mut h = Human::new(t_s, far, Vec3::new(-1.0, 0.0, 0.0), far);
    h.looking = Some(true);
    h.push_capsule_of(BodyCapsule { a_in_base_m: *a, b_in_base_m: *b, radius_m: FOREARM_RADIUS_M }, kind);
    h
}

struct Outcome {
    /// Smallest true distance while any joint moved, and when the arm first came to rest
    /// after moving [m].
    min_moving_m: Real,
    at_rest_m: Option<Real>,
    moved: bool,
}

fn run_intrusion(speed_m_s: Real, dir: Vec3) -> Outcome {
    run_intrusion_of(CapsuleKind::Limb, 0.5, speed_m_s, dir)
}

/// An intruding forearm of `kind` heading at the flange's mid-path position while the arm moves
/// to `QB` at `plan_scale` of its limits; asserts it never touches the arm while the arm moves
/// (the gap from the test's own distance).
fn run_intrusion_of(kind: CapsuleKind, plan_scale: Real, speed_m_s: Real, dir: Vec3) -> Outcome {
    let m = model();
    let dir = dir.normalize();
    let limits = config().joint_limits;
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &limits, plan_scale).expect("plan");
    let mut mid = JointState::zero();
    main.sample(0.5 * main.duration_s(), &mut mid);
    let aim = flange_in_base(&mid.q[..7]);
    let mut run = Run::new(ssm_controller());
    let (a, b) = intruder(0.0, &aim, &dir, speed_m_s);
    let h = human_of(0.0, &a, &b, kind);
    run.step_with(
        &[],
        Some(&h),
        None,
        Some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None }),
    );
    let mut out = Outcome { min_moving_m: Real::INFINITY, at_rest_m: None, moved: false };
    let arrive_s = (START_M + PAST_M) / speed_m_s;
    let cycles = ((arrive_s + 1.5) / CYCLE_S) as usize;
    for _ in 0..cycles {
        // The person as it is when the cycle starts, observed now (age 0).
        let t = run.t_s();
        let (a, b) = intruder(t, &aim, &dir, speed_m_s);
        let h = human_of(t, &a, &b, kind);
        let moving_before = run.qd.iter().any(|v| v.abs() > 0.0);
        run.step_with(&[], Some(&h), None, None);
        // The commanded state now holds until the next cycle; the person keeps moving: check
        // the gap over the cycle (both ends) against whether the arm moves in it.
        let (a1, b1) = intruder(t + CYCLE_S, &aim, &dir, speed_m_s);
        let gap = arm_gap_m(&m, &run.q, &a, &b, FOREARM_RADIUS_M).min(arm_gap_m(
            &m,
            &run.q,
            &a1,
            &b1,
            FOREARM_RADIUS_M,
        ));
        let moving = run.qd.iter().any(|v| v.abs() > 0.0) || moving_before;
        if moving {
            out.moved = true;
            out.min_moving_m = out.min_moving_m.min(gap);
        } else if out.moved && out.at_rest_m.is_none() {
            out.at_rest_m = Some(gap);
        }
        assert!(
            !(moving && gap <= 0.0),
            "intruder at {speed_m_s} m/s from {dir:?} touched the moving arm at {t:.2} s (gap {gap:.4} m)"
        );
    }
    out
}

#[test]
fn the_arm_is_at_rest_before_an_intruder_reaches_it_at_any_speed_and_direction() {
    let mut directions = vec![
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(0.0, 1.0, 0.0),
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-1.0, -1.0, -0.5),
    ];
    let mut rng = Lcg(0x5500_00d1);
    for _ in 0..trials(3) {
        let d = Vec3::new(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.7);
        if d.norm() > 0.1 {
            directions.push(d);
        }
    }
    let mut reached = 0;
    for speed in [0.2, 0.5, 1.0, 1.5, 2.0] {
        let mut worst_moving = Real::INFINITY;
        let mut worst_rest = Real::INFINITY;
        for dir in &directions {
            let out = run_intrusion(speed, *dir);
            assert!(out.moved, "the arm never moved ({speed} m/s from {dir:?})");
            worst_moving = worst_moving.min(out.min_moving_m);
            if let Some(d) = out.at_rest_m {
                worst_rest = worst_rest.min(d);
            }
            reached += usize::from(out.min_moving_m < 0.3);
        }
        println!(
            "{speed:.1} m/s: smallest distance while moving {worst_moving:.3} m, at the first rest {worst_rest:.3} m"
        );
    }
    // The grid must bring intruders near the moving arm, or it proves nothing.
    assert!(reached >= 5, "only {reached} runs came within 0.3 m of the moving arm");
}

#[test]
fn a_person_not_seen_for_a_while_is_assumed_to_have_come_closer_at_the_standard_speed() {
    let m = model();
    let limits = config().joint_limits;
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &limits, 0.5).expect("plan");
    // A still forearm 0.9 m from the start pose, beside the motion: seen once (stale) or
    // every cycle (fresh).
    let start = flange_in_base(&Q0);
    let b = start + Vec3::new(0.0, 0.9, 0.0);
    let a = b + Vec3::new(0.0, FOREARM_M, 0.0);
    let gap0 = arm_gap_m(&m, &Q0, &a, &b, FOREARM_RADIUS_M);
    let run_with = |fresh: bool| {
        let mut run = Run::new(ssm_controller());
        let h = human_with(0.0, &a, &b);
        run.step_with(
            &[],
            Some(&h),
            None,
            Some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None }),
        );
        for _ in 0..300 {
            let h = human_with(if fresh { run.t_s() } else { 0.0 }, &a, &b);
            run.step_with(&[], Some(&h), None, None);
        }
        run
    };
    let fresh = run_with(true);
    assert!(
        fresh.trace.iter().all(|r| r.status != Status::StopCollisionPredicted),
        "a still person seen every cycle {gap0:.2} m away must not stop the arm"
    );
    let stale = run_with(false);
    let stop = stale
        .trace
        .iter()
        .position(|r| r.status == Status::StopCollisionPredicted)
        .expect("a person unseen for long must stop the arm");
    // Seen at t = 0, the person could be anywhere within 2 m/s * t of where it was: the arm
    // must stop before that reach meets its closest point (less the constant separation).
    let t_stop = stale.trace[stop].t_s;
    let c = config().thresholds.stop_clearance_m;
    let mut closest = Real::INFINITY;
    for r in &stale.trace[..=stop] {
        closest = closest.min(arm_gap_m(&m, &r.q, &a, &b, FOREARM_RADIUS_M));
    }
    assert!(
        2.0 * t_stop + c <= closest + 1e-9,
        "stop at {t_stop:.2} s, when a 2 m/s person could already have covered {:.2} of {closest:.2} m",
        2.0 * t_stop + c
    );
    // And not absurdly early: the arm moved before the age mattered.
    assert!(stale.trace[..stop].iter().any(|r| r.qd.iter().any(|v| v.abs() > 0.05)));
    println!("stale person {gap0:.2} m away: stopped at {t_stop:.2} s (closest {closest:.3} m)");
}

#[test]
fn an_offering_hand_coming_at_the_gripper_finds_it_at_rest() {
    // The hand-over lets the gripper come within 1 cm of the offering arm, slowly; the offering
    // arm moving toward it is still seen at its measured speed (a campaign found a reaching
    // hand touching the slow gripper with only the plain clearance).
    let directions = [
        Vec3::new(-1.0, 0.0, 0.0),
        Vec3::new(0.0, -1.0, 0.0),
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(-1.0, -1.0, -0.5),
    ];
    for speed in [0.1, 0.3, 0.6] {
        for dir in &directions {
            // A slow plan: the flange stays under the hand-over speed.
            let out = run_intrusion_of(CapsuleKind::Offering, 0.1, speed, *dir);
            assert!(out.moved, "the arm never moved ({speed} m/s from {dir:?})");
        }
    }
}

#[test]
fn the_gripper_may_approach_the_offering_hand_slowly_but_not_another_hand() {
    let m = model();
    // At rest, a still hand 3 cm from the flange: as the offering hand (hand-over) it allows
    // motion, as another limb it is inside the protective separation.
    // A hand (sphere) above the flange, raised until it is 3 cm from the arm: closer than the
    // protective separation of a still limb at rest (its reach in reaction + cycle, 2 mm at
    // 10 m/s^2, plus C = 5 cm), farther than the hand-over clearance (1 cm).
    let f = flange_in_base(&Q0);
    let mut hand = f;
    while arm_gap_m(&m, &Q0, &hand, &hand, FOREARM_RADIUS_M) < 0.03 {
        hand.z += 0.002;
    }
    for (kind, expect_stop) in [(CapsuleKind::Offering, false), (CapsuleKind::Limb, true)] {
        let mut c = Controller::new(
            m.clone(),
            config(),
            Box::new(CollisionClearance::new(&m, &[]).expect("monitor")),
            &Q0,
        )
        .expect("controller");
        let mut h = human_with(0.0, &hand, &hand);
        h.kinds[0] = kind;
        let mut cmd = Command::new(7);
        let obs = Observation { human: Some(&h), ..Observation::joints(0.0, &Q0, &[0.0; 7]) };
        c.step(&obs, &mut cmd);
        let gap = arm_gap_m(&m, &Q0, &hand, &hand, FOREARM_RADIUS_M);
        assert!(gap > 0.02 && gap < 0.04, "the hand must be 3 cm from the arm ({gap})");
        let stopped = !(cmd.separation_slack_m >= 0.0 && cmd.handover_slack_m >= 0.0);
        assert_eq!(
            stopped, expect_stop,
            "{kind:?} at {gap:.3} m: slack {} / {}",
            cmd.separation_slack_m, cmd.handover_slack_m
        );
    }
}
