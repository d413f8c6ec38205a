//! Where the cut points of the main trajectory land for given human poses (figure 6).

mod common;

use common::*;
use lissom_controller::*;

/// A reach toward an object held out by a person, and the person's body.
/// The person stands 0.45 m beyond the object (the robot reaches toward -x), shifted
/// sideways by `body_y_m`; the hand holds the object.
fn scene(body_y_m: Real) -> (JointTrajectory, Vec3, Human) {
    // From beside the robot (flange at about (-0.20, -0.51, 0.48)) out in front of it
    // (about (-0.83, 0, 0.41)), where the person holds the object.
    let start = [1.2, 0.4, 0.0, -1.5, 0.0, 0.9, 0.0];
    let goal = [0.0, 1.2, 0.0, -0.4, 0.0, 0.5, 0.0];
    let main = JointTrajectory::through_waypoints(&[&start[..], &goal[..]], &config().joint_limits, 0.5)
        .expect("plan");
    let object = flange_in_base(&goal);
    let hand = object + Vec3::new(-0.05, 0.0, -0.06);
    (main, object, person_at(0.0, object.x - 0.45, body_y_m, hand))
}

fn cuts(body_y_m: Real) -> (Cuts, Vec<ControlPrimitive>, JointTrajectory, Vec3, CostMaps) {
    let (main, object, human) = scene(body_y_m);
    let mut maps = CostMaps::new(CostConfig::default_human());
    maps.refresh(&human);
    let mut out = Vec::with_capacity(MAX_PRIMITIVES);
    let cfg = SegmentationConfig::new();
    let c = segment_main_trajectory(&main, &model(), &maps, &object, &cfg, &config().cartesian, &mut out)
        .expect("segmentation");
    (c, out, main, object, maps)
}

#[test]
fn three_primitives_robot_frame_then_entry_tracking_then_grasp_in_object_frame() {
    let (c, prims, main, object, maps) = cuts(0.0);
    assert_eq!(c.n_primitives, 3);
    assert!(matches!(prims[0].segment, Segment::Joint { .. }) && prims[0].frame == TaskFrame::Robot);
    assert_eq!(prims[1].mode, Mode::TargetTracking);
    assert!(matches!(prims[1].frame, TaskFrame::Object { .. }));
    assert!(
        matches!(prims[2].segment, Segment::Cartesian { .. }) && prims[2].mode == Mode::TrajectoryTracking
    );
    assert!(0.0 < c.cut1_s && c.cut1_s < c.cut2_s && c.cut2_s < main.duration_s());
    // Cut 1 is where the safety cost first reaches the threshold: below it just before,
    // at or above it at the cut.
    let cfg = SegmentationConfig::new();
    let dt = main.duration_s() / (cfg.n_samples - 1) as Real;
    let mut s = JointState::zero();
    main.sample(c.cut1_s - dt, &mut s);
    assert!(maps.at(&flange_in_base(&s.q[..7])).safety < cfg.interaction_cost);
    assert!(maps.at(&c.cut1_in_base_m).safety >= cfg.interaction_cost);
    // Cut 2 is where the flange comes within the grasp distance of the object.
    assert!((c.cut2_in_base_m - object).norm() <= cfg.grasp_distance_m);
    main.sample(c.cut2_s - dt, &mut s);
    assert!((flange_in_base(&s.q[..7]) - object).norm() > cfg.grasp_distance_m);
    // The entry point of primitive 2 is the flange at cut 2, in the object frame.
    if let Segment::Target { point_in_frame_m, .. } = prims[1].segment {
        assert!((point_in_frame_m - (c.cut2_in_base_m - object)).norm() < 1e-12);
    }
}

#[test]
fn a_person_beside_the_path_moves_cut1_earlier_and_no_person_merges_it_into_cut2() {
    // Standing toward the side the arm comes from (the path starts at y = -0.51) brings the body
    // nearer to the path earlier than standing on the other side.
    let (near, ..) = cuts(-0.45);
    let (far, ..) = cuts(0.45);
    assert!(near.cut1_s < far.cut1_s, "near {} vs far {}", near.cut1_s, far.cut1_s);
    // The grasp cut depends on the object only, not on the body.
    assert!((near.cut2_s - far.cut2_s).abs() < 1e-12);
    // Without a person the safety cost is zero everywhere: cut 1 falls on cut 2.
    let (main, object, _) = scene(0.0);
    let maps = CostMaps::new(CostConfig::default_human());
    let mut out = Vec::with_capacity(MAX_PRIMITIVES);
    let c = segment_main_trajectory(
        &main,
        &model(),
        &maps,
        &object,
        &SegmentationConfig::new(),
        &config().cartesian,
        &mut out,
    )
    .expect("segmentation");
    assert_eq!(c.cut1_s, c.cut2_s);
}
