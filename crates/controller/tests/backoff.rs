//! A stop for a predicted collision that the person does not clear: a hand held still next to
//! the stopped arm makes it back off after `backoff_after_s` until the separation is clear, and
//! then the controller asks for a new plan; a hand that keeps closing in holds the stop.

mod common;

use common::*;
use lissom_controller::*;

const QB: [Real; 7] = [0.6, 0.3, 0.2, -0.9, 0.1, 0.7, 0.3];
const HAND_RADIUS_M: Real = 0.045;

/// The back-off is off by default; these tests switch it on at 0.1 m/s.
fn backoff_config() -> ControllerConfig {
    let mut c = config();
    c.separation.backoff_speed_m_s = 0.1;
    c
}

fn ssm_controller() -> Controller {
    let m = model();
    let monitor = Box::new(CollisionClearance::new(&m, &[]).expect("collision monitor"));
    Controller::new(m, backoff_config(), monitor, &Q0).expect("controller")
}

/// A hand (a short limb capsule) at `center`, observed at `t_s`.
fn hand_at(t_s: Real, center: &Vec3) -> Human {
    let far = Vec3::new(3.0, 0.0, 1.6);
    let mut h = Human::new(t_s, far, Vec3::new(-1.0, 0.0, 0.0), far);
    h.looking = Some(true);
    let half = Vec3::new(0.0, 0.0, 0.03);
    h.push_capsule_of(
        BodyCapsule { a_in_base_m: center - half, b_in_base_m: center + half, radius_m: HAND_RADIUS_M },
        CapsuleKind::Limb,
    );
    h
}

struct Trace {
    stopped_at: Option<usize>,
    moved_while_stopped: bool,
    moved_while_closing: bool,
    replan_at: Option<usize>,
    flange_gap_m: Vec<Real>,
}

/// The arm moves toward `QB` past a hand near its path and stops for it; then the hand is put
/// where the arm at rest is about 4 cm from it (inside its protective distance) and held still
/// (`closing_m_s` 0) or moved on toward the flange at `closing_m_s`.
fn run(closing_m_s: Real, seconds: Real) -> Trace {
    let limits = config().joint_limits;
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &limits, 0.3).expect("plan");
    let mut mid = JointState::zero();
    main.sample(0.6 * main.duration_s(), &mut mid);
    let aim = flange_in_base(&mid.q[..7]);
    let start = flange_in_base(&Q0);
    let toward_start = (start - aim).normalize();
    let mut hand = aim + toward_start * 0.02;
    let mut r = Run::new(ssm_controller());
    let h = hand_at(0.0, &hand);
    r.step_with(
        &[],
        Some(&h),
        None,
        Some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None }),
    );
    let mut out = Trace {
        stopped_at: None,
        moved_while_stopped: false,
        moved_while_closing: false,
        replan_at: None,
        flange_gap_m: Vec::new(),
    };
    let cycles = (seconds / CYCLE_S) as usize;
    for k in 0..cycles {
        let t = r.t_s();
        let flange = flange_in_base(&r.q);
        let to_flange = flange - hand;
        out.flange_gap_m.push(to_flange.norm() - HAND_RADIUS_M);
        if let Some(at) = out.stopped_at {
            if k == at + 1 {
                hand = flange - to_flange.normalize() * (HAND_RADIUS_M + 0.16);
            } else if closing_m_s > 0.0 && to_flange.norm() > HAND_RADIUS_M + 0.005 {
                hand += to_flange.normalize() * closing_m_s * CYCLE_S;
            }
        }
        let h = hand_at(t, &hand);
        r.step_with(&[], Some(&h), None, None);
        let row = r.trace.last().expect("row");
        if row.state == SupervisorState::Stopped && out.stopped_at.is_none() {
            out.stopped_at = Some(k);
        }
        let hand_moving = closing_m_s > 0.0 && out.stopped_at.is_some_and(|at| k > at + 1);
        if row.state == SupervisorState::Stopped && row.qd.iter().any(|v| v.abs() > 1e-9) {
            out.moved_while_stopped = true;
            out.moved_while_closing |= hand_moving && to_flange.norm() > HAND_RADIUS_M + 0.005;
        }
        if row.replan_requested && out.replan_at.is_none() {
            out.replan_at = Some(k);
            break;
        }
    }
    out
}

#[test]
fn a_stopped_arm_backs_off_from_a_still_hand_and_then_asks_for_a_new_plan() {
    let backoff_after_s = backoff_config().separation.backoff_after_s;
    let t = run(0.0, 12.0);
    let stopped = t.stopped_at.expect("the arm stops for the hand");
    assert!(t.moved_while_stopped, "the stopped arm never backed off");
    let replan = t.replan_at.expect("the stop clears and a new plan is asked for");
    assert!((replan - stopped) as Real * CYCLE_S >= backoff_after_s);
    let gap_held = t.flange_gap_m[stopped + 2];
    let gap_end = *t.flange_gap_m.last().expect("gaps");
    assert!(gap_end > gap_held + 0.02, "backed off from {gap_held:.3} m to only {gap_end:.3} m");
}

#[test]
fn a_hand_that_keeps_closing_in_holds_the_stop() {
    let t = run(0.2, 8.0);
    assert!(t.stopped_at.is_some());
    assert!(!t.moved_while_closing, "the arm moved while a hand closed in on it");
}

#[test]
fn no_backoff_by_default() {
    let m = model();
    let c = config();
    assert_eq!(c.separation.backoff_speed_m_s, 0.0);
    let monitor = Box::new(CollisionClearance::new(&m, &[]).expect("collision monitor"));
    let mut controller = Controller::new(m, c, monitor, &Q0).expect("controller");
    // The same still hand as above, by hand: stop, then hold.
    let limits = config().joint_limits;
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &QB[..]], &limits, 0.3).expect("plan");
    let mut mid = JointState::zero();
    main.sample(0.6 * main.duration_s(), &mut mid);
    let hand = flange_in_base(&mid.q[..7]);
    let mut cmd = Command::new(7);
    let (mut q, mut qd) = (Q0, [0.0; 7]);
    let mut stopped_since = None;
    for k in 0..600 {
        let t = k as Real * CYCLE_S;
        let h = hand_at(t, &hand);
        let plan = (k == 0).then_some(PlanUpdate { t1_s: 0.0, trajectory: &main, object_in_base_m: None });
        let obs = Observation {
            t_s: t,
            q_rad: &q,
            qd_rad_s: &qd,
            tau_ext_n_m: None,
            vision: &[],
            human: Some(&h),
            new_plan: plan,
        };
        controller.step(&obs, &mut cmd);
        q.copy_from_slice(&cmd.q_rad[..7]);
        qd.copy_from_slice(&cmd.qd_rad_s[..7]);
        if cmd.state == SupervisorState::Stopped {
            stopped_since.get_or_insert(k);
            assert!(qd.iter().all(|v| v.abs() < 1e-9), "moved while stopped with back-off off");
        }
    }
    assert!(stopped_since.is_some());
}
