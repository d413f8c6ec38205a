//! Distances against hand-computed cases (capsule-capsule, capsule-box, arm-human,
//! arm-obstacles, arm-self) and against parry's own GJK/EPA contact on random cases.

mod common;

use common::{lwr4_arm, planar_arm, trials, RandomPoint, Rng, PLANAR_RADIUS_M};
use lissom_collision::{
    clearance_arm_scene, distance_arm_human, distance_arm_obstacles, distance_arm_self, distance_capsule_box,
    distance_capsule_capsule, penetration_segment_box, BodyPart, HumanBody, HumanJoints, HumanRadii,
    Obstacle, Other, Pose, PosedArm, Scene, WorldBox, WorldCapsule,
};
use nalgebra::{Point3, Rotation3, Translation3, UnitQuaternion, Vector3};

const TOL: f64 = 1e-9;

fn capsule(a: [f64; 3], b: [f64; 3], r: f64) -> WorldCapsule {
    WorldCapsule::new(Point3::from(a), Point3::from(b), r).expect("capsule")
}

fn unit_box() -> WorldBox {
    WorldBox::axis_aligned(Point3::origin(), Vector3::new(1.0, 1.0, 1.0)).expect("box")
}

#[test]
fn parallel_capsules_are_the_gap_minus_both_radii() {
    let d = distance_capsule_capsule(
        &capsule([0., 0., 0.], [1., 0., 0.], 0.1),
        &capsule([0., 1., 0.], [1., 1., 0.], 0.2),
    );
    assert!((d.distance_m - 0.7).abs() < TOL, "{d:?}");
    assert!((d.point_a_in_world.y - 0.1).abs() < TOL && (d.point_b_in_world.y - 0.8).abs() < TOL);
}

#[test]
fn skew_capsules_meet_at_their_common_perpendicular() {
    // Along x at z = 0 and along y at z = 0.5, crossing above (0.3, 0): gap 0.5.
    let a = capsule([-1., 0., 0.], [1., 0., 0.], 0.1);
    let b = capsule([0.3, -1., 0.5], [0.3, 1., 0.5], 0.15);
    let d = distance_capsule_capsule(&a, &b);
    assert!((d.distance_m - 0.25).abs() < TOL, "{d:?}");
    assert!((d.point_a_in_world - Point3::new(0.3, 0.0, 0.1)).norm() < TOL);
    assert!((d.point_b_in_world - Point3::new(0.3, 0.0, 0.35)).norm() < TOL);
}

#[test]
fn capsules_closest_at_their_ends() {
    // End (1, 0, 0) to end (2, 1, 0): sqrt(2).
    let d = distance_capsule_capsule(
        &capsule([0., 0., 0.], [1., 0., 0.], 0.1),
        &capsule([2., 1., 0.], [3., 1., 0.], 0.1),
    );
    assert!((d.distance_m - (2f64.sqrt() - 0.2)).abs() < TOL, "{d:?}");
}

#[test]
fn sphere_is_a_capsule_with_equal_ends() {
    let d = distance_capsule_capsule(
        &capsule([0., 0., 2.], [0., 0., 2.], 0.5),
        &capsule([-1., 0., 0.], [1., 0., 0.], 0.5),
    );
    assert!((d.distance_m - 1.0).abs() < TOL, "{d:?}");
}

#[test]
fn crossing_capsules_penetrate_by_both_radii() {
    let d = distance_capsule_capsule(
        &capsule([-1., 0., 0.], [1., 0., 0.], 0.1),
        &capsule([0., -1., 0.], [0., 1., 0.], 0.2),
    );
    assert!((d.distance_m + 0.3).abs() < TOL, "{d:?}");
    assert!(d.in_contact());
    // Overlapping but not crossing: gap 0.1, radii 0.3 -> depth 0.2.
    let d = distance_capsule_capsule(
        &capsule([-1., 0., 0.], [1., 0., 0.], 0.1),
        &capsule([0., -1., 0.1], [0., 1., 0.1], 0.2),
    );
    assert!((d.distance_m + 0.2).abs() < TOL, "{d:?}");
}

#[test]
fn capsule_above_a_box_face() {
    let d = distance_capsule_box(&capsule([-0.5, 0., 2.], [0.5, 0.3, 2.], 0.2), &unit_box());
    assert!((d.distance_m - 0.8).abs() < 1e-9, "{d:?}");
    assert!((d.point_b_in_world.z - 1.0).abs() < 1e-9 && (d.point_a_in_world.z - 1.8).abs() < 1e-9);
}

#[test]
fn capsule_near_a_box_corner() {
    let d = distance_capsule_box(&capsule([2., 2., 2.], [3., 3., 3.], 0.1), &unit_box());
    assert!((d.distance_m - (3f64.sqrt() - 0.1)).abs() < 1e-9, "{d:?}");
    assert!((d.point_b_in_world - Point3::new(1.0, 1.0, 1.0)).norm() < 1e-9);
}

#[test]
fn capsule_near_a_rotated_box_edge() {
    // The unit box turned 45 deg about z has a vertical edge at x = sqrt(2).
    let world_from_box = Pose::from_parts(
        Translation3::identity(),
        Rotation3::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_4),
    );
    let b = WorldBox::new(world_from_box, Vector3::new(1.0, 1.0, 1.0)).expect("box");
    let d = distance_capsule_box(&capsule([2., 0., -0.5], [2., 0., 0.5], 0.1), &b);
    assert!((d.distance_m - (2.0 - 2f64.sqrt() - 0.1)).abs() < 1e-9, "{d:?}");
}

#[test]
fn capsule_through_a_box_penetrates_by_the_shortest_push() {
    // A segment through the unit box along x at y = 0.5: pushing it +y by 0.5 clears the box.
    let d = distance_capsule_box(&capsule([-3., 0.5, 0.], [3., 0.5, 0.], 0.1), &unit_box());
    assert!((d.distance_m + 0.6).abs() < 1e-12, "{d:?}");
    let (depth, n) = penetration_segment_box(
        &Point3::new(-3., 0.5, 0.),
        &Point3::new(3., 0.5, 0.),
        &Vector3::new(1., 1., 1.),
    );
    assert!((depth - 0.5).abs() < 1e-12 && (n - Vector3::y()).norm() < 1e-12, "{depth} {n}");
    // A capsule only its radius deep in the top face: depth = radius - gap.
    let d = distance_capsule_box(&capsule([-0.5, 0., 1.05], [0.5, 0., 1.05], 0.2), &unit_box());
    assert!((d.distance_m + 0.15).abs() < 1e-9, "{d:?}");
}

#[test]
fn diagonal_segment_in_a_box_uses_an_edge_axis() {
    // A segment along (1, -1, 0) cutting the corner of a box: every face normal needs a
    // longer push (0.6 along x or y, 1 along z) than the edge axis (1, 1, 0)/sqrt(2).
    let half = Vector3::new(1.0, 1.0, 1.0);
    let a = Point3::new(0.4, 1.2, 0.0);
    let b = Point3::new(1.2, 0.4, 0.0);
    let (depth, n) = penetration_segment_box(&a, &b, &half);
    // Hand-computed: along (1, 1, 0)/sqrt(2) the box reaches sqrt(2) and the segment starts
    // at 1.6/sqrt(2), so the push is (2 - 1.6)/sqrt(2).
    assert!((depth - 0.4 / 2f64.sqrt()).abs() < 1e-12, "{depth} {n}");
    assert!((n - Vector3::new(1.0, 1.0, 0.0) / 2f64.sqrt()).norm() < 1e-12, "{n}");
}

fn random_rotation(rng: &mut Rng) -> Rotation3<f64> {
    let axis = Vector3::new(rng.uniform(-1., 1.), rng.uniform(-1., 1.), rng.uniform(-1., 1.));
    let angle = rng.uniform(-3.1, 3.1);
    UnitQuaternion::from_scaled_axis(axis.normalize() * angle).to_rotation_matrix()
}

fn to_parry_pose(pose: &Pose) -> parry3d_f64::math::Pose {
    let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    let v: parry3d_f64::math::Vector = pose.translation.vector.into();
    parry3d_f64::math::Pose::from_parts(v, q.into())
}

#[test]
fn random_pairs_agree_with_parry_gjk_and_epa() {
    let mut rng = Rng::new(7);
    let mut penetrating = 0;
    let mut max_capsule_error: f64 = 0.0;
    for trial in 0..trials(2000) {
        let half = Vector3::new(rng.uniform(0.05, 0.6), rng.uniform(0.05, 0.6), rng.uniform(0.05, 0.6));
        let world_from_box = Pose::from_parts(rng.point(0.3).coords.into(), random_rotation(&mut rng));
        let b = WorldBox::new(world_from_box, half).expect("box");
        let c = capsule(rng.point(1.0).into(), rng.point(1.0).into(), rng.uniform(0.0, 0.3));
        let other = capsule(rng.point(1.0).into(), rng.point(1.0).into(), rng.uniform(0.0, 0.3));

        let parry_capsule = |c: &WorldCapsule| {
            parry3d_f64::shape::Capsule::new(
                nalgebra::Vector3::from(c.a_in_world().coords).into(),
                nalgebra::Vector3::from(c.b_in_world().coords).into(),
                c.radius_m(),
            )
        };
        let identity = parry3d_f64::math::Pose::IDENTITY;
        let cuboid = parry3d_f64::shape::Cuboid::new(half.into());
        // Two oracles: parry's contact on the rounded capsule (GJK with a relative tolerance
        // of about 1e-5, EPA inside), and on the bare segment minus the radius (exact GJK for
        // two polytopes, EPA for the penetration depth, which we compute by separating axes).
        let box_pose = to_parry_pose(&world_from_box);
        let rounded = parry3d_f64::query::contact(&identity, &parry_capsule(&c), &box_pose, &cuboid, 100.0)
            .expect("supported")
            .expect("within prediction")
            .dist;
        let segment = parry3d_f64::shape::Segment::new(
            nalgebra::Vector3::from(c.a_in_world().coords).into(),
            nalgebra::Vector3::from(c.b_in_world().coords).into(),
        );
        let expected_box = parry3d_f64::query::contact(&identity, &segment, &box_pose, &cuboid, 100.0)
            .expect("supported")
            .expect("within prediction")
            .dist
            - c.radius_m();
        let got_box = distance_capsule_box(&c, &b).distance_m;
        assert!(
            (got_box - expected_box).abs() < 1e-7,
            "trial {trial}: box {got_box} vs parry {expected_box}"
        );
        assert!((got_box - rounded).abs() < 1e-4, "trial {trial}: box {got_box} vs parry capsule {rounded}");
        penetrating += usize::from(expected_box < 0.0);

        let expected = parry3d_f64::query::contact(
            &identity,
            &parry_capsule(&c),
            &identity,
            &parry_capsule(&other),
            100.0,
        )
        .expect("supported")
        .expect("within prediction")
        .dist;
        // parry runs GJK on the rounded capsules and stops at a relative tolerance of about
        // 1e-5; the segment-segment formula is exact, so the looser bound is parry's.
        let got = distance_capsule_capsule(&c, &other).distance_m;
        assert!((got - expected).abs() < 1e-4, "trial {trial}: capsules {got} vs parry {expected}");
        max_capsule_error = max_capsule_error.max((got - expected).abs());
    }
    eprintln!("largest capsule-capsule difference to parry's GJK/EPA: {max_capsule_error:e} m");
    // Both regimes must have been exercised.
    assert!(penetrating > trials(2000) / 20, "only {penetrating} penetrating cases");
}

#[test]
fn penetration_depth_is_the_shortest_separating_push() {
    let mut rng = Rng::new(11);
    let identity = parry3d_f64::math::Pose::IDENTITY;
    for trial in 0..trials(200) {
        let half = Vector3::new(rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
        let cuboid = parry3d_f64::shape::Cuboid::new(half.into());
        // One end inside the box, so the segment penetrates.
        let a = Point3::new(
            rng.uniform(-half.x, half.x),
            rng.uniform(-half.y, half.y),
            rng.uniform(-half.z, half.z),
        );
        let b = rng.point(1.5);
        let intersects = |shift: Vector3<f64>| {
            let s = parry3d_f64::shape::Segment::new((a + shift).coords.into(), (b + shift).coords.into());
            parry3d_f64::query::intersection_test(&identity, &s, &identity, &cuboid)
                .expect("supported")
                .intersecting
        };
        let (depth, n) = penetration_segment_box(&a, &b, &half);
        assert!(depth > 0.0, "trial {trial}");
        assert!(!intersects(n * (depth + 1e-7)), "trial {trial}: push {depth} along {n} does not separate");
        assert!(intersects(n * (depth - 1e-4).max(0.0)), "trial {trial}: a shorter push separates");
        // No direction separates with a shorter push (checked by bisection with parry).
        for _ in 0..16 {
            let u =
                Vector3::new(rng.uniform(-1., 1.), rng.uniform(-1., 1.), rng.uniform(-1., 1.)).normalize();
            assert!(intersects(u * (depth - 1e-6)), "trial {trial}: direction {u} separates sooner");
        }
    }
}

fn planar_posed(arm: &lissom_collision::Arm, q: &[f64]) -> PosedArm {
    let mut posed = PosedArm::new();
    arm.pose(q, &mut posed).expect("pose");
    posed
}

#[test]
fn arm_human_distance_names_link_and_body_part() {
    let arm = planar_arm(2);
    let posed = planar_posed(&arm, &[0.0, 0.0]);
    // The person stands at (1.5, 1.0); the right hand tip at (1.5, 0.78, 0.68) is nearest to
    // the arm point (1.5, 0, 0) on link 2.
    let human =
        HumanBody::from_joints(&HumanJoints::standing(1.5, 1.0), &HumanRadii::default()).expect("human");
    let p = distance_arm_human(&posed, &human);
    let expected = (0.78f64.powi(2) + 0.68f64.powi(2)).sqrt() - 0.06 - PLANAR_RADIUS_M;
    assert!((p.distance_m - expected).abs() < TOL, "{p:?}");
    assert_eq!((p.link, p.other), (2, Other::Human(BodyPart::HandRight)));
    assert!((p.point_on_arm_in_world.x - 1.5).abs() < TOL);
    assert!(!p.in_contact());
}

#[test]
fn lwr4_upright_is_closest_to_the_torso_of_a_person_in_front() {
    let arm = lwr4_arm();
    let posed = planar_posed(&arm, &[0.0; 7]);
    let human =
        HumanBody::from_joints(&HumanJoints::standing(0.6, 0.0), &HumanRadii::default()).expect("human");
    let p = distance_arm_human(&posed, &human);
    // The upright arm's axis is x = y = 0; the torso axis is at x = 0.6 over z 0.95..1.45.
    // Beside it, link 5 (radius 0.065) is 0.6 - 0.17 - 0.065 = 0.365 away, but link 4
    // (radius 0.07, top end at z = 0.9055) is closer to the torso's bottom end at z = 0.95.
    let expected = (0.6f64.powi(2) + (0.95f64 - 0.9055).powi(2)).sqrt() - 0.17 - 0.07;
    assert!((p.distance_m - expected).abs() < TOL, "{p:?}");
    assert_eq!((p.link, p.other), (4, Other::Human(BodyPart::Torso)));
}

#[test]
fn arm_obstacles_distance_names_the_closest_obstacle() {
    let arm = planar_arm(2);
    let posed = planar_posed(&arm, &[0.0, 0.0]);
    let table =
        WorldBox::axis_aligned(Point3::new(1.5, 0.0, -0.5), Vector3::new(0.3, 0.3, 0.2)).expect("box");
    let pole = capsule([0.5, 0.5, -1.0], [0.5, 0.5, 1.0], 0.1);
    let obstacles = [Obstacle::Capsule(pole), Obstacle::Box(table)];
    let p = distance_arm_obstacles(&posed, &obstacles).expect("obstacles");
    // Table top at z = -0.3 under link 2: 0.3 - 0.05. The pole is 0.5 - 0.15 from link 1.
    assert!((p.distance_m - 0.25).abs() < 1e-9, "{p:?}");
    assert_eq!((p.link, p.other), (2, Other::Obstacle(1)));
    let only_pole = distance_arm_obstacles(&posed, &obstacles[..1]).expect("pole");
    assert!((only_pole.distance_m - 0.35).abs() < TOL && only_pole.link == 1, "{only_pole:?}");
    assert!(distance_arm_obstacles(&posed, &[]).is_none());
}

#[test]
fn folded_arm_collides_with_itself() {
    let arm = planar_arm(3);
    // Neighbours always touch at their joint, so only links 1 and 3 are a pair.
    assert_eq!(arm.self_collision_pairs(), &[(1, 3)]);
    let straight = distance_arm_self(&arm, &planar_posed(&arm, &[0.0; 3])).expect("pairs");
    assert!((straight.distance_m - (1.0 - 2.0 * PLANAR_RADIUS_M)).abs() < TOL, "{straight:?}");
    // Folded by 170 deg twice, link 3 crosses link 1 (at x = 0.49): depth = both radii.
    let fold = 170f64.to_radians();
    let folded = distance_arm_self(&arm, &planar_posed(&arm, &[0.0, fold, fold])).expect("pairs");
    assert!((folded.distance_m + 2.0 * PLANAR_RADIUS_M).abs() < TOL, "{folded:?}");
    assert_eq!((folded.link, folded.other), (1, Other::Link(3)));
}

#[test]
fn clearance_combines_the_three_and_flags_contact() {
    let arm = planar_arm(2);
    let posed = planar_posed(&arm, &[0.0, 0.0]);
    let mut scene = Scene::new(vec![Obstacle::Box(
        WorldBox::axis_aligned(Point3::new(1.5, 0.0, -0.5), Vector3::new(0.3, 0.3, 0.2)).expect("box"),
    )]);
    let c = clearance_arm_scene(&arm, &posed, &scene, true);
    assert!(c.human.is_none() && c.self_collision.is_none());
    assert!((c.min_distance_m() - 0.25).abs() < 1e-9 && !c.in_contact());
    // A person whose hand reaches into the arm.
    let mut joints = HumanJoints::standing(1.5, 0.3);
    joints.hand_right = Point3::new(1.5, 0.0, 0.0);
    scene.human = Some(HumanBody::from_joints(&joints, &HumanRadii::default()).expect("human"));
    let c = clearance_arm_scene(&arm, &posed, &scene, true);
    assert!(c.in_contact(), "{c:?}");
    assert!((c.min_distance_m() + 0.06 + PLANAR_RADIUS_M).abs() < TOL);
    assert_eq!(c.human.map(|h| h.other), Some(Other::Human(BodyPart::HandRight)));
}

#[test]
fn arm_base_placement_moves_every_capsule() {
    let mut arm = planar_arm(2);
    arm.set_world_from_base(Pose::from_parts(Translation3::new(0.0, 0.0, 1.0), Rotation3::identity()))
        .expect("pose");
    let posed = planar_posed(&arm, &[0.0, 0.0]);
    assert!(posed
        .capsules()
        .iter()
        .all(|c| (c.a_in_world().z - 1.0).abs() < TOL && (c.b_in_world().z - 1.0).abs() < TOL));
}

#[test]
fn sphere_next_to_a_box_and_inside_it() {
    // A zero-length capsule is a sphere: 0.5 from the +x face, radius 0.2.
    let d = distance_capsule_box(&capsule([1.5, 0.2, -0.3], [1.5, 0.2, -0.3], 0.2), &unit_box());
    assert!((d.distance_m - 0.3).abs() < 1e-12, "{d:?}");
    // Its centre 0.1 inside the +x face: depth 0.1 plus the radius.
    let d = distance_capsule_box(&capsule([0.9, 0.2, -0.3], [0.9, 0.2, -0.3], 0.2), &unit_box());
    assert!((d.distance_m + 0.3).abs() < 1e-12, "{d:?}");
}

#[test]
fn lwr4_default_self_pairs_skip_links_that_touch_by_design() {
    let arm = lwr4_arm();
    // Links 5 and 7 overlap around the 0.039 m link 6 in every configuration.
    assert!(!arm.self_collision_pairs().contains(&(5, 7)));
    assert!(arm.self_collision_pairs().contains(&(1, 3)) && arm.self_collision_pairs().contains(&(2, 7)));
    let straight = distance_arm_self(&arm, &planar_posed(&arm, &[0.0; 7])).expect("pairs");
    assert!(straight.distance_m > 0.0, "{straight:?}");
    // Folding the elbow fully brings the forearm against the upper arm's pair partners.
    let mut folded = [0.0; 7];
    folded[3] = 2.09;
    folded[1] = 1.0;
    let folded = distance_arm_self(&arm, &planar_posed(&arm, &folded)).expect("pairs");
    assert!(folded.distance_m < straight.distance_m, "{folded:?}");
}
