//! The trackers and the frame graph do not allocate per call: counted with a global allocator.

use lissom_frames::{motion, FrameGraph, FrameMotion, PointMotion, Pose};
use lissom_test_support::{count_allocations, CountingAllocator};
use lissom_tracking::*;
use nalgebra::{Translation3, UnitQuaternion, Vector3};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn no_allocation_per_call() {
    let cfg = PositionTrackerConfig::new(MotionModel::ConstantAcceleration, 0.005, 1.0);
    let mut tracker = PositionTracker::new(cfg).expect("config");
    let mut imm =
        PositionTracker::new(PositionTrackerConfig::new(MotionModel::Imm, 0.005, 1e-5)).expect("config");
    let mut swaying_cfg = PositionTrackerConfig::new(MotionModel::Imm, 0.005, 1e-5);
    swaying_cfg.imm = ImmConfig::hand_held_swaying(1e-5);
    let mut swaying = PositionTracker::new(swaying_cfg).expect("config");
    let pose_cfg = PoseTrackerConfig::new(cfg, 0.02, 0.5);
    let mut pose_tracker = PoseTracker::new(pose_cfg).expect("config");
    let mut graph = FrameGraph::new(0.01).expect("graph");
    let robot = graph.add_root("robot").expect("add");
    let camera = graph.add_stamped("camera", robot).expect("add");
    let object = graph.add_stamped("object", camera).expect("add");
    let (checksum, allocations) = count_allocations(|| {
        let mut checksum = 0.0;
        for k in 0..200 {
            let t = k as Real * 0.05;
            let p = Vector3::new(t.sin(), t.cos(), 0.1 * t);
            // Every third measurement arrives late, exercising the re-ordering path.
            let t_meas = if k % 3 == 2 { t - 0.07 } else { t };
            let _ = tracker.update(t_meas, &p).expect("ok");
            checksum += tracker.predict(t + 0.1).expect("ok").position_m.x;
            let _ = imm.update(t_meas, &p).expect("ok");
            checksum += imm.predict(t + 0.1).expect("ok").position_m.x;
            checksum += imm.mode_probabilities(t + 0.1).expect("ok")[1];
            let _ = swaying.update(t_meas, &p).expect("ok");
            checksum += swaying.predict(t + 0.1).expect("ok").position_m.x;
            checksum += swaying.oscillator_frequency_hz(t + 0.1).expect("ok").unwrap_or(0.0);
            let pose = Pose::from_parts(
                Translation3::from(p),
                UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.3 * t)),
            );
            let _ = pose_tracker.update(t_meas, &pose).expect("ok");
            let est = pose_tracker.predict(t + 0.1).expect("ok");
            let point = motion::point_in_parent(&est.frame_motion(), &PointMotion::at_rest(Vector3::x()));
            checksum += point.acceleration_m_s2.x;
            let _ = motion::compose(&FrameMotion::at_rest(pose), &est.frame_motion());
            graph.set_transform(camera, t, &pose).expect("set");
            graph.set_transform(object, t, &pose).expect("set");
            checksum += graph.lookup(robot, object, t - 0.02).map(|p| p.translation.x).unwrap_or(0.0);
            let _ = graph.lookup(object, robot, 1e9); // an error value, not an allocation
        }
        checksum
    });
    assert!(checksum.is_finite());
    assert_eq!(allocations, 0, "allocations during the loop");
}
