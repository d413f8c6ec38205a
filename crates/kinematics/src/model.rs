//! The robot model: a serial chain of revolute joints with fixed transforms between them,
//! joint limits, link capsules and link inertias.
//!
//! Frames: link 0 is the base. Joint `i` (0-based) sits at
//! `base_from_joint_i = base_from_link_i * link_i_from_joint_i` (fixed) and turns link `i + 1`
//! about `axis_in_joint` by `q[i]`: `base_from_link_{i+1} = base_from_joint_i * rot(axis, q[i])`.
//! The flange is fixed in the last link: `base_from_flange = base_from_link_n * last_link_from_flange`.

use lissom_math::Real;
use nalgebra::{Matrix3, Point3, Unit, Vector3};

use crate::error::ModelError;

/// A rigid transform stored as rotation matrix and translation (`a_from_b` maps points in `b`
/// to points in `a`).
pub type Pose = nalgebra::IsometryMatrix3<Real>;

/// Largest number of movable joints a model may have (fixes the size of stack buffers).
pub const MAX_DOFS: usize = 16;

/// Kinematic limits of one joint, in SI units (rad, rad/s, rad/s^2, rad/s^3, N m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    /// Lowest position [rad] (may be `-inf` for a continuous joint).
    pub position_min_rad: Real,
    /// Highest position [rad] (may be `+inf` for a continuous joint).
    pub position_max_rad: Real,
    /// Largest speed [rad/s].
    pub velocity_max_rad_s: Real,
    /// Largest acceleration magnitude [rad/s^2].
    pub acceleration_max_rad_s2: Real,
    /// Largest jerk magnitude [rad/s^3].
    pub jerk_max_rad_s3: Real,
    /// Largest torque [N m] (only exported to URDF/MJCF).
    pub effort_max_n_m: Real,
}

/// One revolute joint.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Joint name (URDF joint name).
    pub name: String,
    /// Fixed transform from the parent link frame to the joint frame (at `q = 0`).
    pub link_from_joint: Pose,
    /// Rotation axis in the joint frame (unit).
    pub axis_in_joint: Unit<Vector3<Real>>,
    /// Kinematic limits.
    pub limits: JointLimits,
    /// Viscous damping [N m s / rad] (for the simulator).
    pub damping_n_m_s_rad: Real,
}

/// A capsule (segment `a`-`b` swept by a sphere of `radius_m`), in its link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// First end of the segment, in the link frame [m].
    pub a_in_link: Point3<Real>,
    /// Second end of the segment, in the link frame [m].
    pub b_in_link: Point3<Real>,
    /// Radius [m].
    pub radius_m: Real,
}

/// Mass properties of a link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass [kg].
    pub mass_kg: Real,
    /// Centre of mass in the link frame [m].
    pub com_in_link: Vector3<Real>,
    /// Inertia tensor about the centre of mass, axes of the link frame [kg m^2].
    pub inertia_at_com_kg_m2: Matrix3<Real>,
}

impl Inertial {
    /// A massless link (mass 0, inertia 0).
    pub fn zero() -> Self {
        Self { mass_kg: 0.0, com_in_link: Vector3::zeros(), inertia_at_com_kg_m2: Matrix3::zeros() }
    }

    /// A solid cylinder of `mass_kg` and `radius_m` around the segment `a`-`b` (capsule caps
    /// ignored), centre of mass at the segment midpoint.
    pub fn solid_cylinder(mass_kg: Real, a: Point3<Real>, b: Point3<Real>, radius_m: Real) -> Self {
        let along = b - a;
        let length_m = along.norm();
        let axial = 0.5 * mass_kg * radius_m * radius_m;
        let transverse = mass_kg * (3.0 * radius_m * radius_m + length_m * length_m) / 12.0;
        let inertia = match Unit::try_new(along, 1e-12) {
            Some(u) => {
                let uut = u.into_inner() * u.into_inner().transpose();
                (Matrix3::identity() - uut) * transverse + uut * axial
            }
            // A degenerate segment is a disc of no length: treat it as a solid sphere.
            None => Matrix3::identity() * (0.4 * mass_kg * radius_m * radius_m),
        };
        Self { mass_kg, com_in_link: nalgebra::center(&a, &b).coords, inertia_at_com_kg_m2: inertia }
    }
}

/// One rigid link.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Link name (URDF link name).
    pub name: String,
    /// Mass properties.
    pub inertial: Inertial,
    /// Collision geometry in the link frame.
    pub capsules: Vec<Capsule>,
}

/// A serial arm of revolute joints: `joints.len() + 1` links, the flange fixed in the last.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotModel {
    name: String,
    links: Vec<Link>,
    joints: Vec<Joint>,
    last_link_from_flange: Pose,
    reach_m: Real,
}

impl RobotModel {
    /// Builds and checks a model.
    ///
    /// # Errors
    /// [`ModelError::DofCount`] unless `1 <= joints.len() <= MAX_DOFS`,
    /// [`ModelError::NotSerial`] unless `links.len() == joints.len() + 1`, and
    /// [`ModelError::InvalidValue`] for a non-finite transform or a bad limit.
    pub fn new(
        name: impl Into<String>,
        links: Vec<Link>,
        joints: Vec<Joint>,
        last_link_from_flange: Pose,
    ) -> Result<Self, ModelError> {
        let dofs = joints.len();
        if dofs == 0 || dofs > MAX_DOFS {
            return Err(ModelError::DofCount { dofs, max: MAX_DOFS });
        }
        if links.len() != dofs + 1 {
            return Err(ModelError::NotSerial(format!(
                "{} links for {} joints (need joints + 1)",
                links.len(),
                dofs
            )));
        }
        for joint in &joints {
            check_pose(&joint.link_from_joint, &joint.name)?;
            check_limits(&joint.limits, &joint.name)?;
        }
        check_pose(&last_link_from_flange, "flange")?;
        // Reach bound: the first joint origin never moves, every later offset is rigid.
        let mut reach_m = last_link_from_flange.translation.vector.norm();
        for joint in joints.iter().skip(1) {
            reach_m += joint.link_from_joint.translation.vector.norm();
        }
        Ok(Self { name: name.into(), links, joints, last_link_from_flange, reach_m })
    }

    /// Model name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Number of movable joints.
    pub fn dofs(&self) -> usize {
        self.joints.len()
    }

    /// The joints, base to flange.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// The links, base (index 0) to last.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The fixed flange frame in the last link.
    pub fn last_link_from_flange(&self) -> &Pose {
        &self.last_link_from_flange
    }

    /// Position of the first joint origin in the base frame (fixed for every `q`).
    pub fn shoulder_in_base(&self) -> Vector3<Real> {
        self.joints.first().map(|j| j.link_from_joint.translation.vector).unwrap_or_default()
    }

    /// Upper bound of the distance from the first joint origin to the flange [m].
    pub fn reach_m(&self) -> Real {
        self.reach_m
    }

    /// `true` when every `q[i]` lies inside its position limits.
    pub fn within_position_limits(&self, q: &[Real]) -> bool {
        q.len() == self.dofs()
            && self
                .joints
                .iter()
                .zip(q)
                .all(|(j, &qi)| qi >= j.limits.position_min_rad && qi <= j.limits.position_max_rad)
    }
}

fn check_pose(pose: &Pose, name: &str) -> Result<(), ModelError> {
    let values = pose.rotation.matrix().iter().chain(pose.translation.vector.iter());
    for &v in values {
        if !v.is_finite() {
            return Err(ModelError::InvalidValue { what: format!("{name} transform"), value: v });
        }
    }
    Ok(())
}

fn check_limits(limits: &JointLimits, name: &str) -> Result<(), ModelError> {
    let bad = |what: &str, value: Real| ModelError::InvalidValue { what: format!("{name} {what}"), value };
    if limits.position_min_rad.is_nan() || limits.position_max_rad.is_nan() {
        return Err(bad("position limit", Real::NAN));
    }
    if limits.position_min_rad > limits.position_max_rad {
        return Err(bad("position_min_rad > position_max_rad", limits.position_min_rad));
    }
    for (what, v) in [
        ("velocity_max_rad_s", limits.velocity_max_rad_s),
        ("acceleration_max_rad_s2", limits.acceleration_max_rad_s2),
        ("jerk_max_rad_s3", limits.jerk_max_rad_s3),
    ] {
        if v.is_nan() || v <= 0.0 {
            return Err(bad(what, v));
        }
    }
    Ok(())
}
