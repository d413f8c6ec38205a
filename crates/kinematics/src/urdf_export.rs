//! URDF text of a [`RobotModel`], with full `f64` precision so that other tools (Pinocchio in
//! the tests) reproduce our kinematics to round-off.
//!
//! Capsules have no URDF primitive: each becomes a cylinder and two spheres, under both
//! `<visual>` and `<collision>`. Acceleration and jerk limits use the URDF 1.2 `<limit>`
//! attributes, which older parsers ignore. The flange is a massless link on a fixed joint.

use std::fmt::Write;

use lissom_math::Real;
use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::model::{Capsule, Inertial, Pose, RobotModel};

/// The URDF text of `model`.
pub fn to_urdf(model: &RobotModel) -> String {
    let mut s = String::new();
    // `write!` to a String cannot fail; the results are ignored on purpose.
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(s, "<robot name=\"{}\">", xml_escape(model.name()));
    for link in model.links() {
        let _ = writeln!(s, "  <link name=\"{}\">", xml_escape(&link.name));
        if link.inertial.mass_kg > 0.0 {
            write_inertial(&mut s, &link.inertial);
        }
        for capsule in &link.capsules {
            for tag in ["visual", "collision"] {
                write_capsule(&mut s, tag, capsule);
            }
        }
        let _ = writeln!(s, "  </link>");
    }
    let flange_link = format!("{}_flange", model.name());
    let _ = writeln!(s, "  <link name=\"{}\"/>", xml_escape(&flange_link));
    let links = model.links();
    for (i, joint) in model.joints().iter().enumerate() {
        let (parent, child) = match (links.get(i), links.get(i + 1)) {
            (Some(p), Some(c)) => (p.name.as_str(), c.name.as_str()),
            _ => continue,
        };
        let l = &joint.limits;
        let continuous = !l.position_min_rad.is_finite() || !l.position_max_rad.is_finite();
        let kind = if continuous { "continuous" } else { "revolute" };
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"{kind}\">", xml_escape(&joint.name));
        let _ = writeln!(s, "    <parent link=\"{}\"/>", xml_escape(parent));
        let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(child));
        let _ = writeln!(s, "    {}", origin_tag(&joint.link_from_joint));
        let a = joint.axis_in_joint;
        let _ = writeln!(s, "    <axis xyz=\"{} {} {}\"/>", a.x, a.y, a.z);
        let mut limit = String::new();
        if !continuous {
            let _ = write!(limit, "lower=\"{}\" upper=\"{}\" ", l.position_min_rad, l.position_max_rad);
        }
        let _ = writeln!(
            s,
            "    <limit {limit}effort=\"{}\" velocity=\"{}\" acceleration=\"{}\" jerk=\"{}\"/>",
            finite_or_zero(l.effort_max_n_m),
            l.velocity_max_rad_s,
            l.acceleration_max_rad_s2,
            l.jerk_max_rad_s3
        );
        let _ = writeln!(s, "    <dynamics damping=\"{}\" friction=\"0\"/>", joint.damping_n_m_s_rad);
        let _ = writeln!(s, "  </joint>");
    }
    if let Some(last) = links.last() {
        let _ = writeln!(s, "  <joint name=\"{}_flange_joint\" type=\"fixed\">", xml_escape(model.name()));
        let _ = writeln!(s, "    <parent link=\"{}\"/>", xml_escape(&last.name));
        let _ = writeln!(s, "    <child link=\"{}\"/>", xml_escape(&flange_link));
        let _ = writeln!(s, "    {}", origin_tag(model.last_link_from_flange()));
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    s
}

fn finite_or_zero(x: Real) -> Real {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// `<origin xyz rpy/>` of a pose (URDF rpy: `R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub(crate) fn origin_tag(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    format!("<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>", t.x, t.y, t.z, roll, pitch, yaw)
}

fn write_inertial(s: &mut String, inertial: &Inertial) {
    let c = inertial.com_in_link;
    let i: &Matrix3<Real> = &inertial.inertia_at_com_kg_m2;
    let _ = writeln!(s, "    <inertial>");
    let _ = writeln!(s, "      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>", c.x, c.y, c.z);
    let _ = writeln!(s, "      <mass value=\"{}\"/>", inertial.mass_kg);
    let _ = writeln!(
        s,
        "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
        i[(0, 0)],
        i[(0, 1)],
        i[(0, 2)],
        i[(1, 1)],
        i[(1, 2)],
        i[(2, 2)]
    );
    let _ = writeln!(s, "    </inertial>");
}

/// The rotation taking `z` to the direction of `along` (identity for a zero vector).
pub(crate) fn z_to(along: &Vector3<Real>) -> Rotation3<Real> {
    Rotation3::rotation_between(&Vector3::z(), along).unwrap_or_else(|| {
        if along.z < 0.0 {
            Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        } else {
            Rotation3::identity()
        }
    })
}

fn write_capsule(s: &mut String, tag: &str, capsule: &Capsule) {
    let along = capsule.b_in_link - capsule.a_in_link;
    let middle = nalgebra::center(&capsule.a_in_link, &capsule.b_in_link);
    let length = along.norm();
    let r = capsule.radius_m;
    if length > 1e-12 {
        let pose = Pose::from_parts(middle.coords.into(), z_to(&along));
        let _ = writeln!(s, "    <{tag}>\n      {}", origin_tag(&pose));
        let _ = writeln!(
            s,
            "      <geometry><cylinder radius=\"{r}\" length=\"{length}\"/></geometry>\n    </{tag}>"
        );
    }
    for end in [capsule.a_in_link, capsule.b_in_link] {
        let _ =
            writeln!(s, "    <{tag}>\n      <origin xyz=\"{} {} {}\" rpy=\"0 0 0\"/>", end.x, end.y, end.z);
        let _ = writeln!(s, "      <geometry><sphere radius=\"{r}\"/></geometry>\n    </{tag}>");
    }
}

/// Escapes the five XML special characters.
pub(crate) fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}
