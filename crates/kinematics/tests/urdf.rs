//! URDF round trip and import of a hand-written URDF; MJCF sanity.

mod common;

use common::{random_q, Rng};
use lissom_kinematics::{from_urdf, iiwa7, lwr4, to_mjcf, to_urdf, ModelError};

#[test]
fn urdf_round_trip_keeps_kinematics_and_limits() {
    for arm in [lwr4().expect("lwr4"), iiwa7().expect("iiwa7")] {
        let text = to_urdf(&arm);
        let loaded = from_urdf(&text).expect("reload");
        assert_eq!(loaded.dofs(), 7);
        let mut rng = Rng::new(20);
        for _ in 0..500 {
            let q = random_q(&arm, &mut rng, 0.0);
            let a = arm.base_from_flange(&q).expect("fk").to_homogeneous();
            let b = loaded.base_from_flange(&q).expect("fk").to_homogeneous();
            assert!((a - b).abs().max() < 1e-14);
        }
        for (a, b) in arm.joints().iter().zip(loaded.joints()) {
            assert_eq!(a.limits, b.limits);
            assert_eq!(a.damping_n_m_s_rad, b.damping_n_m_s_rad);
        }
        let mass =
            |m: &lissom_kinematics::RobotModel| m.links().iter().map(|l| l.inertial.mass_kg).sum::<f64>();
        assert!((mass(&arm) - mass(&loaded)).abs() < 1e-12);
        // Each capsule comes back as cylinder + two spheres.
        assert_eq!(loaded.links()[3].capsules.len(), 3);
    }
}

const TWO_LINK: &str = r#"<?xml version="1.0"?>
<robot name="planar">
  <link name="world"/>
  <link name="base"><inertial><origin xyz="0 0 0.05"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="upper"><inertial><origin xyz="0 0 0.25"/><mass value="1"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.001"/></inertial>
    <collision><origin xyz="0 0 0.25"/><geometry><cylinder radius="0.05" length="0.5"/></geometry></collision></link>
  <link name="lower"/>
  <link name="tool"/>
  <link name="camera"/>
  <joint name="fix_base" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 0.1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="2"/></joint>
  <joint name="elbow" type="continuous"><parent link="upper"/><child link="lower"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 2 0"/><limit effort="5" velocity="3"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="lower"/><child link="tool"/><origin xyz="0 0 0.4" rpy="0 1.5707963267948966 0"/></joint>
  <joint name="camera_joint" type="fixed"><parent link="upper"/><child link="camera"/><origin xyz="0.1 0 0"/></joint>
</robot>"#;

#[test]
fn hand_written_urdf_loads_as_a_chain() {
    let model = from_urdf(TWO_LINK).expect("load");
    assert_eq!(model.dofs(), 2);
    assert_eq!(model.links()[0].name, "world");
    assert_eq!(model.links()[2].name, "lower");
    let pose = model.base_from_flange(&[0.0, 0.0]).expect("fk");
    assert!((pose.translation.vector - nalgebra::Vector3::new(0.0, 0.0, 1.1)).norm() < 1e-15);
    // Shoulder +90 deg about +y swings the arm to +x.
    let pose = model.base_from_flange(&[std::f64::consts::FRAC_PI_2, 0.0]).expect("fk");
    assert!((pose.translation.vector - nalgebra::Vector3::new(0.9, 0.0, 0.2)).norm() < 1e-12);
    let elbow = &model.joints()[1];
    assert!(elbow.limits.position_max_rad.is_infinite());
    assert!((elbow.axis_in_joint.y - 1.0).abs() < 1e-15);
    assert!((model.links()[0].inertial.mass_kg - 2.0).abs() < 1e-15);
    assert_eq!(model.links()[1].capsules.len(), 1);
}

#[test]
fn bad_urdf_is_an_error() {
    assert!(matches!(from_urdf("<robot"), Err(ModelError::UrdfParse(_))));
    let prismatic = TWO_LINK.replace("type=\"continuous\"", "type=\"prismatic\"");
    assert!(matches!(from_urdf(&prismatic), Err(ModelError::UnsupportedJoint { .. })));
    let only_fixed = r#"<robot name="r"><link name="a"/><link name="b"/>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/></joint></robot>"#;
    assert!(matches!(from_urdf(only_fixed), Err(ModelError::DofCount { .. })));
}

#[test]
fn mjcf_has_the_simulator_essentials() {
    let text = to_mjcf(&lwr4().expect("lwr4"));
    for needle in [
        "<compiler angle=\"radian\"",
        "type=\"hinge\"",
        "type=\"capsule\"",
        "<position ",
        "fullinertia",
        "damping=",
        "<site name=\"flange\"",
    ] {
        assert!(text.contains(needle), "missing {needle}");
    }
    assert_eq!(text.matches("<body").count(), 8);
    assert_eq!(text.matches("</body>").count(), 8);
    assert_eq!(text.matches("<position ").count(), 7);
}
