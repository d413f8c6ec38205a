//! Loads a serial arm from URDF text.
//!
//! The chain runs from the root link (the one that is no joint's child) to the leaf with the
//! most movable joints; side branches are ignored. Fixed joints are merged: their transforms
//! fold into the next joint's (or the flange's) transform, and their links' masses and
//! capsules into the moving link before them. Links before the first movable joint form the
//! base. The flange is the frame of the chain's last link.
//!
//! Capsules come from collision `cylinder`, `capsule`, `sphere` and `box` shapes (a box
//! becomes the capsule along its longest side that contains it); meshes give no capsule.
//! Acceleration and jerk limits are read from URDF 1.2 `<limit acceleration jerk>` and
//! otherwise derived from the speed limit as for the built-in arms.

use std::collections::HashMap;

use lissom_math::Real;
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Unit, Vector3};

use crate::error::ModelError;
use crate::model::{Capsule, Inertial, Joint, JointLimits, Link, Pose, RobotModel};

/// Loads a model from URDF text.
///
/// # Errors
/// [`ModelError::UrdfParse`] for bad XML or URDF, [`ModelError::NotSerial`] when there is no
/// single root, [`ModelError::UnsupportedJoint`] for prismatic, planar, floating or spherical
/// joints on the chain, [`ModelError::InvalidValue`] for zero axes or bad limits.
pub fn from_urdf(text: &str) -> Result<RobotModel, ModelError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::UrdfParse(e.to_string()))?;
    let links_by_name: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for joint in &robot.joints {
        children.entry(joint.parent.link.as_str()).or_default().push(joint);
    }
    let is_child: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let roots: Vec<&str> =
        robot.links.iter().map(|l| l.name.as_str()).filter(|n| !is_child.contains(n)).collect();
    let root = match roots.as_slice() {
        [root] => *root,
        _ => return Err(ModelError::NotSerial(format!("expected one root link, found {roots:?}"))),
    };
    let path = longest_path(root, &children, 0)?.1;

    let mut links = Vec::new();
    let mut joints = Vec::new();
    let mut current = LinkBuilder::new(root);
    let mut link_from_here = Pose::identity();
    if let Some(link) = links_by_name.get(root) {
        current.add(link, &link_from_here)?;
    }
    for joint in path {
        let origin = pose_from_urdf(&joint.origin);
        link_from_here *= origin;
        let child = links_by_name.get(joint.child.link.as_str()).copied();
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {}
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                links.push(current.finish());
                joints.push(convert_joint(joint, link_from_here)?);
                current = LinkBuilder::new(&joint.child.link);
                link_from_here = Pose::identity();
            }
            ref other => {
                return Err(ModelError::UnsupportedJoint {
                    joint: joint.name.clone(),
                    joint_type: format!("{other:?}").to_lowercase(),
                })
            }
        }
        if let Some(link) = child {
            current.add(link, &link_from_here)?;
        }
    }
    links.push(current.finish());
    RobotModel::new(robot.name.clone(), links, joints, link_from_here)
}

/// The path (joints) from `link` to the leaf with the most movable joints.
fn longest_path<'a>(
    link: &str,
    children: &HashMap<&str, Vec<&'a urdf_rs::Joint>>,
    depth: usize,
) -> Result<(usize, Vec<&'a urdf_rs::Joint>), ModelError> {
    if depth > 1000 {
        return Err(ModelError::NotSerial("joint tree deeper than 1000 (a cycle?)".into()));
    }
    let mut best: (usize, Vec<&urdf_rs::Joint>) = (0, Vec::new());
    for &joint in children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
        let (count, mut tail) = longest_path(&joint.child.link, children, depth + 1)?;
        let movable = usize::from(joint.joint_type != urdf_rs::JointType::Fixed);
        if count + movable > best.0 || best.1.is_empty() {
            tail.insert(0, joint);
            best = (count + movable, tail);
        }
    }
    Ok(best)
}

fn pose_from_urdf(pose: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Pose::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(roll, pitch, yaw))
}

fn convert_joint(joint: &urdf_rs::Joint, link_from_joint: Pose) -> Result<Joint, ModelError> {
    let bad = |what: &str, value: Real| ModelError::InvalidValue {
        what: format!("joint {} {what}", joint.name),
        value,
    };
    let [ax, ay, az] = joint.axis.xyz.0;
    let axis = Unit::try_new(Vector3::new(ax, ay, az), 1e-12).ok_or_else(|| bad("axis norm", 0.0))?;
    let limit = &joint.limit;
    let continuous = joint.joint_type == urdf_rs::JointType::Continuous;
    let (lo, hi) = if continuous { (Real::NEG_INFINITY, Real::INFINITY) } else { (limit.lower, limit.upper) };
    let velocity = limit.velocity;
    if !(velocity.is_finite() && velocity > 0.0) {
        return Err(bad("limit velocity (must be > 0)", velocity));
    }
    let (derived_acceleration, _) = crate::builtin::derived_limits(velocity);
    let acceleration = if limit.acceleration.is_finite() { limit.acceleration } else { derived_acceleration };
    let jerk =
        if limit.jerk.is_finite() { limit.jerk } else { acceleration / crate::TIME_TO_ACCELERATION_MAX_S };
    Ok(Joint {
        name: joint.name.clone(),
        link_from_joint,
        axis_in_joint: axis,
        limits: JointLimits {
            position_min_rad: lo,
            position_max_rad: hi,
            velocity_max_rad_s: velocity,
            acceleration_max_rad_s2: acceleration,
            jerk_max_rad_s3: jerk,
            effort_max_n_m: limit.effort,
        },
        damping_n_m_s_rad: joint.dynamics.as_ref().map_or(0.0, |d| d.damping),
    })
}

/// Accumulates the links rigidly attached to one moving link.
struct LinkBuilder {
    name: String,
    mass_kg: Real,
    /// Sum of mass times centre of mass.
    first_moment: Vector3<Real>,
    /// Inertia about the link origin.
    inertia_at_origin: Matrix3<Real>,
    capsules: Vec<Capsule>,
}

impl LinkBuilder {
    fn new(name: &str) -> Self {
        Self {
            name: name.to_owned(),
            mass_kg: 0.0,
            first_moment: Vector3::zeros(),
            inertia_at_origin: Matrix3::zeros(),
            capsules: Vec::new(),
        }
    }

    /// Adds a URDF link whose frame is `link_from_urdf_link` in this link.
    fn add(&mut self, link: &urdf_rs::Link, link_from_urdf_link: &Pose) -> Result<(), ModelError> {
        let inertial = &link.inertial;
        let m = inertial.mass.value;
        if !(m.is_finite() && m >= 0.0) {
            return Err(ModelError::InvalidValue { what: format!("link {} mass", link.name), value: m });
        }
        if m > 0.0 {
            let link_from_com = link_from_urdf_link * pose_from_urdf(&inertial.origin);
            let i = &inertial.inertia;
            let at_com = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
            let r = link_from_com.rotation.matrix();
            let c = link_from_com.translation.vector;
            // Rotate into the link axes, then shift to the origin (parallel axis theorem).
            let shifted =
                r * at_com * r.transpose() + (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * m;
            self.mass_kg += m;
            self.first_moment += c * m;
            self.inertia_at_origin += shifted;
        }
        for collision in &link.collision {
            let link_from_shape = link_from_urdf_link * pose_from_urdf(&collision.origin);
            if let Some((half_length, radius_m)) = capsule_of(&collision.geometry) {
                let a = link_from_shape * Point3::new(0.0, 0.0, -half_length);
                let b = link_from_shape * Point3::new(0.0, 0.0, half_length);
                self.capsules.push(Capsule { a_in_link: a, b_in_link: b, radius_m });
            } else if let urdf_rs::Geometry::Box { size } = &collision.geometry {
                self.capsules.push(box_capsule(&link_from_shape, size.0));
            }
        }
        Ok(())
    }

    fn finish(self) -> Link {
        let inertial = if self.mass_kg > 0.0 {
            let com = self.first_moment / self.mass_kg;
            let shift = (Matrix3::identity() * com.norm_squared() - com * com.transpose()) * self.mass_kg;
            Inertial {
                mass_kg: self.mass_kg,
                com_in_link: com,
                inertia_at_com_kg_m2: self.inertia_at_origin - shift,
            }
        } else {
            Inertial::zero()
        };
        Link { name: self.name, inertial, capsules: self.capsules }
    }
}

/// Half segment length along the shape's `z` and radius, for round shapes.
fn capsule_of(geometry: &urdf_rs::Geometry) -> Option<(Real, Real)> {
    match *geometry {
        urdf_rs::Geometry::Cylinder { radius, length } | urdf_rs::Geometry::Capsule { radius, length } => {
            Some((0.5 * length, radius))
        }
        urdf_rs::Geometry::Sphere { radius } => Some((0.0, radius)),
        _ => None,
    }
}

/// The capsule along the longest side of a box that contains the box.
fn box_capsule(link_from_shape: &Pose, size: [Real; 3]) -> Capsule {
    let longest = if size[0] >= size[1] && size[0] >= size[2] {
        0
    } else if size[1] >= size[2] {
        1
    } else {
        2
    };
    let mut half = Vector3::zeros();
    half[longest] = 0.5 * size[longest];
    let others: Real = (0..3).filter(|&k| k != longest).map(|k| (0.5 * size[k]).powi(2)).sum();
    Capsule {
        a_in_link: link_from_shape * Point3::from(-half),
        b_in_link: link_from_shape * Point3::from(half),
        radius_m: others.sqrt(),
    }
}
