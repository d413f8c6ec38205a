//! `Controller::step` does not allocate: a counting global allocator around a busy scenario
//! (mode 1 tracking with vision, a person with cost maps and clearance checking, a mode-3
//! switch, a suspend and a stop).

mod common;

use common::*;
use lissom_controller::*;
use lissom_test_support::{count_allocations, CountingAllocator};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

// One test only in this binary, so no other test thread allocates while we count.
#[test]
fn step_does_not_allocate() {
    let mut controller = controller();
    let mut command = Command::new(7);
    let limits = config().joint_limits;
    let goal = [0.0, 1.1, 0.0, -0.7, 0.0, 0.9, 0.0];
    let main = JointTrajectory::through_waypoints(&[&Q0[..], &goal[..]], &limits, 0.5).expect("plan");
    let object = flange_in_base(&goal);
    let mut human = person(0.0, object.x - 0.5, object + Vec3::new(-0.05, 0.0, -0.06));
    human.looking = Some(true);
    let mut q = Q0;
    let mut qd = [0.0; 7];
    let mut tau = [0.0; 7];
    let ((), allocations) = count_allocations(|| {
        for k in 0..800u32 {
            let t = k as Real * CYCLE_S;
            human.t_s = t;
            human.looking = Some(!(300..350).contains(&k));
            tau[0] = if k == 700 { 100.0 } else { 0.0 };
            let drift = Vec3::new(0.0, 0.05 * (t * 0.7).sin(), 0.0);
            let vision = [VisionMeasurement { t_s: t - 0.04, object_in_base_m: object + drift }];
            let plan = (k == 0).then_some(PlanUpdate {
                t1_s: 0.0,
                trajectory: &main,
                object_in_base_m: Some(object),
            });
            let obs = Observation {
                t_s: t,
                q_rad: &q,
                qd_rad_s: &qd,
                tau_ext_n_m: Some(&tau),
                vision: if k % 5 == 0 { &vision } else { &[] },
                human: Some(&human),
                new_plan: plan,
            };
            controller.step(&obs, &mut command);
            q.copy_from_slice(&command.q_rad[..7]);
            qd.copy_from_slice(&command.qd_rad_s[..7]);
        }
    });
    // The scenario must have gone through the modes it claims to exercise.
    let kinds: Vec<EventKind> = controller.events().iter().map(|e| e.kind).collect();
    assert!(kinds.contains(&EventKind::Switched), "{:?}", controller.events().iter().collect::<Vec<_>>());
    assert!(kinds.contains(&EventKind::PrimitiveStarted));
    assert!(kinds.contains(&EventKind::StopBegan));
    assert_eq!(allocations, 0, "{} allocations in 800 cycles", allocations);
}
