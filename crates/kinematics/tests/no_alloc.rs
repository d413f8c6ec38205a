//! Checks with a counting global allocator that FK, Jacobian, IK and velocity IK do not
//! allocate per call once the solver is built.

use lissom_kinematics::{lwr4, IkConfig, PositionIk, VelocityIk, VelocityIkConfig};
use lissom_test_support::{count_allocations, CountingAllocator};
use nalgebra::Vector6;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

// One test only in this binary, so no other test thread allocates while we count.
#[test]
fn kinematics_calls_do_not_allocate() {
    let arm = lwr4().expect("lwr4");
    let mut ik = PositionIk::new(7, IkConfig::default());
    let mut vik =
        VelocityIk::new(7, VelocityIkConfig { joint_centering_gain_per_s: 1.0, ..Default::default() });
    let mut jacobian = arm.new_jacobian();
    let mut links = vec![lissom_kinematics::Pose::identity(); 8];
    let q = [0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1];
    let target = arm.base_from_flange(&[0.5, 0.4, -0.1, -1.0, 0.6, 0.6, 0.3]).expect("fk");
    let twist = Vector6::new(0.1, -0.1, 0.05, 0.2, 0.0, -0.1);
    let mut out = [0.0; 7];
    let mut out2 = [0.0; 7];
    let ((), allocations) = count_allocations(|| {
        for _ in 0..100 {
            std::hint::black_box(arm.base_from_flange(&q).expect("fk"));
            std::hint::black_box(arm.link_poses(&q, &mut links).expect("fk"));
            std::hint::black_box(arm.jacobian(&q, &mut jacobian).expect("jacobian"));
            std::hint::black_box(arm.jdot_qdot(&q, &q).expect("jdot"));
            std::hint::black_box(ik.solve(&arm, &target, &q, &mut out).expect("ik"));
            std::hint::black_box(vik.joint_velocity(&arm, &q, &twist, &mut out).expect("vik"));
            std::hint::black_box(vik.joint_acceleration(&arm, &q, &out, &twist, &mut out2).expect("aik"));
        }
    });
    assert_eq!(allocations, 0, "{} allocations in 100 rounds", allocations);
}
