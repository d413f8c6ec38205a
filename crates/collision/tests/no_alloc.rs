//! Checks with a counting global allocator that posing the arm, the distance queries and
//! both swept checks do not allocate once the arm and the scene are built.

mod common;

use lissom_collision::{
    clearance_arm_scene, distance_arm_human, distance_arm_obstacles, distance_arm_self, sweep_arm_path,
    sweep_arm_trajectory, HumanBody, HumanJoints, HumanRadii, Obstacle, PosedArm, Scene, SweepConfig,
    WorldBox,
};
use lissom_test_support::{count_allocations, CountingAllocator};
use nalgebra::{Point3, Vector3};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn queries_do_not_allocate() {
    let arm = common::lwr4_arm();
    let table =
        WorldBox::axis_aligned(Point3::new(0.55, 0.0, 0.35), Vector3::new(0.25, 0.4, 0.05)).expect("box");
    let mut scene = Scene::new(vec![Obstacle::Box(table)]);
    let joints = HumanJoints::standing(0.8, 0.1);
    let radii = HumanRadii::default();
    let mut posed = PosedArm::new();
    let config = SweepConfig { self_margin_m: Some(0.01), ..SweepConfig::with_margin(0.05) };
    let q = [0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1];
    let path = [q, [0.5, 0.2, 0.1, -0.8, 0.0, 0.4, 0.3]].concat();
    let ((), allocations) = count_allocations(|| {
        for k in 0..50 {
            // The person moves every cycle: the body is rebuilt in place.
            scene.human = Some(HumanBody::from_joints(&joints, &radii).expect("human"));
            arm.pose(&q, &mut posed).expect("pose");
            std::hint::black_box(clearance_arm_scene(&arm, &posed, &scene, true));
            std::hint::black_box(distance_arm_human(&posed, scene.human.as_ref().expect("human")));
            std::hint::black_box(distance_arm_obstacles(&posed, &scene.obstacles));
            std::hint::black_box(distance_arm_self(&arm, &posed));
            let moving = |t: f64, out: &mut [f64]| {
                for (o, x) in out.iter_mut().zip(q) {
                    *o = x + 0.2 * (t + k as f64 * 0.01).sin();
                }
            };
            std::hint::black_box(
                sweep_arm_trajectory(&arm, &scene, moving, 0.0, 0.5, 0.02, &config).expect("sweep"),
            );
            std::hint::black_box(sweep_arm_path(&arm, &scene, &path, &config).expect("sweep"));
        }
    });
    assert_eq!(allocations, 0, "collision queries allocated {} times", allocations);
}
