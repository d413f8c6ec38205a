//! MJCF text of a [`RobotModel`] for the MuJoCo simulation: nested bodies in radians, hinge
//! joints with limits, damping and armature, capsule geoms, full inertials, position
//! actuators, and a `flange` site.
//!
//! Body `i` is link `i`; its frame equals the joint frame at `q = 0`, so MuJoCo's `qpos` is
//! our `q`. Contacts between neighbours and between links two apart (which overlap at the
//! wrist) are excluded.

use std::fmt::Write;

use lissom_math::Real;
use nalgebra::UnitQuaternion;

use crate::model::{Inertial, Link, Pose, RobotModel};
use crate::urdf_export::xml_escape;

/// Seconds of position error that saturate the actuator: `kp = effort / SATURATION_ERROR_RAD`.
const SATURATION_ERROR_RAD: Real = 0.05;
/// Actuator velocity gain as a fraction of `kp` [s].
const KV_OVER_KP_S: Real = 0.05;
/// Reflected rotor inertia added to every joint [kg m^2] (harmonic drives of about 1:160).
const ARMATURE_KG_M2: Real = 0.05;

/// The MJCF text of `model`.
pub fn to_mjcf(model: &RobotModel) -> String {
    let mut s = String::new();
    let name = xml_escape(model.name());
    let _ = writeln!(s, "<mujoco model=\"{name}\">");
    let _ = writeln!(s, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(s, "  <option timestep=\"0.001\" gravity=\"0 0 -9.81\"/>");
    let _ = writeln!(s, "  <worldbody>");
    let links = model.links();
    let mut indent = String::from("    ");
    if let Some(base) = links.first() {
        let _ = writeln!(s, "{indent}<body name=\"{}\" pos=\"0 0 0\">", xml_escape(&base.name));
        write_link_contents(&mut s, &indent, base, false);
    }
    for (i, joint) in model.joints().iter().enumerate() {
        let Some(link) = links.get(i + 1) else {
            continue;
        };
        indent.push_str("  ");
        let _ = writeln!(
            s,
            "{indent}<body name=\"{}\" {}>",
            xml_escape(&link.name),
            pos_quat(&joint.link_from_joint)
        );
        let l = &joint.limits;
        let range = if l.position_min_rad.is_finite() && l.position_max_rad.is_finite() {
            format!(" range=\"{} {}\"", l.position_min_rad, l.position_max_rad)
        } else {
            String::new()
        };
        let a = joint.axis_in_joint;
        let _ = writeln!(
            s,
            "{indent}  <joint name=\"{}\" type=\"hinge\" axis=\"{} {} {}\"{range} damping=\"{}\" armature=\"{ARMATURE_KG_M2}\"/>",
            xml_escape(&joint.name),
            a.x,
            a.y,
            a.z,
            joint.damping_n_m_s_rad
        );
        write_link_contents(&mut s, &indent, link, true);
    }
    let _ = writeln!(
        s,
        "{indent}  <site name=\"flange\" {} size=\"0.01\"/>",
        pos_quat(model.last_link_from_flange())
    );
    while indent.len() >= 4 {
        let _ = writeln!(s, "{indent}</body>");
        indent.truncate(indent.len() - 2);
    }
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <contact>");
    // Parent/child pairs too: MuJoCo keeps them when the parent is welded to the world.
    for (i, a) in links.iter().enumerate() {
        for c in links.iter().skip(i + 1).take(2) {
            let _ = writeln!(
                s,
                "    <exclude body1=\"{}\" body2=\"{}\"/>",
                xml_escape(&a.name),
                xml_escape(&c.name)
            );
        }
    }
    let _ = writeln!(s, "  </contact>");
    let _ = writeln!(s, "  <actuator>");
    for joint in model.joints() {
        let l = &joint.limits;
        let effort =
            if l.effort_max_n_m.is_finite() && l.effort_max_n_m > 0.0 { l.effort_max_n_m } else { 100.0 };
        let kp = effort / SATURATION_ERROR_RAD;
        let ctrl = if l.position_min_rad.is_finite() && l.position_max_rad.is_finite() {
            format!(" ctrlrange=\"{} {}\"", l.position_min_rad, l.position_max_rad)
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "    <position name=\"{0}_servo\" joint=\"{0}\" kp=\"{kp}\" kv=\"{1}\"{ctrl} forcerange=\"{2} {effort}\"/>",
            xml_escape(&joint.name),
            kp * KV_OVER_KP_S,
            -effort
        );
    }
    let _ = writeln!(s, "  </actuator>");
    let _ = writeln!(s, "</mujoco>");
    s
}

fn pos_quat(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let q = UnitQuaternion::from_rotation_matrix(&pose.rotation);
    format!("pos=\"{} {} {}\" quat=\"{} {} {} {}\"", t.x, t.y, t.z, q.w, q.i, q.j, q.k)
}

fn write_link_contents(s: &mut String, indent: &str, link: &Link, moving: bool) {
    let inertial = if link.inertial.mass_kg > 0.0 {
        link.inertial
    } else if moving {
        // MuJoCo rejects a massless moving body: give it a negligible one.
        Inertial {
            mass_kg: 1e-6,
            inertia_at_com_kg_m2: nalgebra::Matrix3::identity() * 1e-9,
            ..Inertial::zero()
        }
    } else {
        Inertial::zero()
    };
    if inertial.mass_kg > 0.0 {
        let c = inertial.com_in_link;
        let i = inertial.inertia_at_com_kg_m2;
        let _ = writeln!(
            s,
            "{indent}  <inertial pos=\"{} {} {}\" mass=\"{}\" fullinertia=\"{} {} {} {} {} {}\"/>",
            c.x,
            c.y,
            c.z,
            inertial.mass_kg,
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)]
        );
    }
    for capsule in &link.capsules {
        let (a, b) = (capsule.a_in_link, capsule.b_in_link);
        if (b - a).norm() > 1e-9 {
            let _ = writeln!(
                s,
                "{indent}  <geom type=\"capsule\" fromto=\"{} {} {} {} {} {}\" size=\"{}\" mass=\"0\"/>",
                a.x, a.y, a.z, b.x, b.y, b.z, capsule.radius_m
            );
        } else {
            let _ = writeln!(
                s,
                "{indent}  <geom type=\"sphere\" pos=\"{} {} {}\" size=\"{}\" mass=\"0\"/>",
                a.x, a.y, a.z, capsule.radius_m
            );
        }
    }
}
