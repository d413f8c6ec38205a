//! Criterion benchmarks of the collision queries a controller runs every cycle: posing the
//! LWR-IV, the three distances against a person and a table, and the swept check of the next
//! 0.5 s of a moving trajectory sampled every 20 ms; plus one planner edge check.
//!
//! Run with `cargo bench -p lissom-collision`.

use criterion::{criterion_group, criterion_main, Criterion};
use lissom_collision::{
    clearance_arm_scene, distance_arm_human, distance_capsule_box, distance_capsule_capsule, sweep_arm_path,
    sweep_arm_trajectory, Arm, HumanBody, HumanJoints, HumanRadii, Obstacle, Pose, PosedArm, Scene,
    SweepConfig, WorldBox, WorldCapsule,
};
use nalgebra::{Point3, Vector3};
use std::hint::black_box;

fn scene() -> Scene {
    let table =
        WorldBox::axis_aligned(Point3::new(0.55, 0.0, 0.35), Vector3::new(0.25, 0.4, 0.05)).expect("box");
    let shelf =
        WorldBox::axis_aligned(Point3::new(-0.1, -0.6, 0.8), Vector3::new(0.3, 0.1, 0.4)).expect("box");
    let mut scene = Scene::new(vec![Obstacle::Box(table), Obstacle::Box(shelf)]);
    scene.human = Some(
        HumanBody::from_joints(&HumanJoints::standing(0.9, 0.2), &HumanRadii::default()).expect("human"),
    );
    scene
}

const Q: [f64; 7] = [0.3, 0.6, -0.2, -1.2, 0.4, 0.8, 0.1];

fn bench_pairs(c: &mut Criterion) {
    let a = WorldCapsule::new(Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.2, 0.0), 0.1).expect("capsule");
    let b =
        WorldCapsule::new(Point3::new(0.3, -1.0, 0.5), Point3::new(0.2, 1.0, 0.4), 0.15).expect("capsule");
    let box_ = WorldBox::axis_aligned(Point3::new(0.0, 0.0, 1.0), Vector3::new(0.5, 0.4, 0.3)).expect("box");
    c.bench_function("distance_capsule_capsule", |bench| {
        bench.iter(|| black_box(distance_capsule_capsule(black_box(&a), black_box(&b))))
    });
    c.bench_function("distance_capsule_box", |bench| {
        bench.iter(|| black_box(distance_capsule_box(black_box(&a), black_box(&box_))))
    });
}

fn bench_arm(c: &mut Criterion) {
    let arm = Arm::new(lissom_kinematics::lwr4().expect("lwr4"), Pose::identity()).expect("arm");
    let scene = scene();
    let mut posed = PosedArm::new();
    c.bench_function("lwr4/pose", |bench| bench.iter(|| arm.pose(black_box(&Q), &mut posed).ok()));
    arm.pose(&Q, &mut posed).ok();
    let human = scene.human.expect("human");
    c.bench_function("lwr4/distance_arm_human", |bench| {
        bench.iter(|| black_box(distance_arm_human(&posed, &human)))
    });
    c.bench_function("lwr4/pose+clearance_arm_scene(self)", |bench| {
        bench.iter(|| {
            arm.pose(black_box(&Q), &mut posed).ok();
            black_box(clearance_arm_scene(&arm, &posed, &scene, true))
        })
    });
    let config = SweepConfig { human_speed_m_s: 1.0, ..SweepConfig::with_margin(0.05) };
    let moving = |t: f64, out: &mut [f64]| {
        for (o, x) in out.iter_mut().zip(Q) {
            *o = x + 0.3 * t;
        }
    };
    let report = sweep_arm_trajectory(&arm, &scene, moving, 0.0, 0.5, 0.02, &config).expect("sweep");
    eprintln!("sweep_trajectory 0.5 s / 20 ms: {report:?}");
    c.bench_function("lwr4/sweep_arm_trajectory(0.5 s, 20 ms)", |bench| {
        bench.iter(|| black_box(sweep_arm_trajectory(&arm, &scene, moving, 0.0, 0.5, 0.02, &config).ok()))
    });
    let path = [Q, [0.5, 0.2, 0.1, -0.8, 0.0, 0.4, 0.3]].concat();
    c.bench_function("lwr4/sweep_arm_path(edge)", |bench| {
        bench.iter(|| black_box(sweep_arm_path(&arm, &scene, black_box(&path), &config).ok()))
    });
}

criterion_group!(benches, bench_pairs, bench_arm);
criterion_main!(benches);
