//! The kinematic structure shared by the KUKA LWR-IV and the LBR iiwa: seven revolute joints,
//! axes z, -y, z, y, z, -y, z at the zero pose (arm straight up), with standard DH
//! `a = 0`, `alpha = (+, -, -, +, +, -, 0) * pi/2` and `d = (d1, 0, d3, 0, d5, 0, d7)`.
//!
//! Each arm file gives only its numbers ([`KukaArmData`]); this file turns them into frames,
//! capsules and inertias.

use std::f64::consts::FRAC_PI_2;

use lissom_math::Real;
use nalgebra::{Point3, Vector3};

use crate::dh::{fixed_transform_after, DhRow};
use crate::error::ModelError;
use crate::model::{Capsule, Inertial, Joint, JointLimits, Link, RobotModel};

/// Numbers that distinguish one KUKA 7-DoF arm from another.
pub struct KukaArmData {
    /// Model name.
    pub name: &'static str,
    /// Base to shoulder (joint 2 axis) [m].
    pub d1_m: Real,
    /// Shoulder to elbow [m].
    pub d3_m: Real,
    /// Elbow to wrist [m].
    pub d5_m: Real,
    /// Wrist to flange [m].
    pub d7_m: Real,
    /// Height of the fixed base housing [m] (joint 1 housing starts above it).
    pub base_height_m: Real,
    /// Position limits, symmetric: `[-x, +x]` [deg].
    pub position_limit_deg: [Real; 7],
    /// Speed limits [deg/s].
    pub velocity_max_deg_s: [Real; 7],
    /// Torque limits [N m].
    pub effort_max_n_m: [Real; 7],
    /// Viscous joint damping for the simulator [N m s/rad].
    pub damping_n_m_s_rad: [Real; 7],
    /// Masses of the base and the seven moving links [kg].
    pub link_mass_kg: [Real; 8],
    /// Capsule radius of the base and each link [m].
    pub link_radius_m: [Real; 8],
}

/// Seconds to reach the velocity limit from rest at the acceleration limit.
///
/// KUKA publishes no joint acceleration or jerk limits for the LWR-IV/iiwa: the controller
/// accepts any set-point and faults on torque. Franka publishes accelerations of about 7x the
/// speed limit per second (0.15 s to full speed). We take 0.4 s, about 2.7 times gentler,
/// because the LWR-IV carries more mass per N m than the Panda and moves next to people, where
/// comfort limits (Broquère and Sidobre 2010) are far below hardware limits.
pub const TIME_TO_VELOCITY_MAX_S: Real = 0.4;

/// Seconds to reach the acceleration limit from zero at the jerk limit.
///
/// Franka's jerk limits are 500x its acceleration limits (2 ms ramps), which excite the
/// joint elasticity of a torque-controlled light arm. 0.1 s keeps the acceleration ramp well
/// below the first elastic mode of the LWR-IV (about 10 Hz) and is comfortable for people.
pub const TIME_TO_ACCELERATION_MAX_S: Real = 0.1;

/// Acceleration and jerk limits derived from a speed limit with the two times above.
pub fn derived_limits(velocity_max_rad_s: Real) -> (Real, Real) {
    let acceleration = velocity_max_rad_s / TIME_TO_VELOCITY_MAX_S;
    (acceleration, acceleration / TIME_TO_ACCELERATION_MAX_S)
}

/// Builds the model from the arm's numbers.
pub fn build(data: &KukaArmData) -> Result<RobotModel, ModelError> {
    let d = [data.d1_m, 0.0, data.d3_m, 0.0, data.d5_m, 0.0, data.d7_m];
    let alpha = [1.0, -1.0, -1.0, 1.0, 1.0, -1.0, 0.0].map(|s: Real| s * FRAC_PI_2);
    let rows: [DhRow; 7] =
        std::array::from_fn(|i| DhRow { d_m: d[i], a_m: 0.0, alpha_rad: alpha[i], theta_offset_rad: 0.0 });
    let r = data.link_radius_m;
    let z = |a: Real, b: Real| (Point3::new(0.0, 0.0, a), Point3::new(0.0, 0.0, b));
    // Link i's frame has its origin on joint i's axis; the arm continues along z (links 1, 3,
    // 5, 7) or along +-y toward the next joint (links 2, 4, 6, whose next frame is Rx(-+90)).
    let y = |b: Real| (Point3::origin(), Point3::new(0.0, b, 0.0));
    let half3 = 0.5 * data.d3_m;
    let half5 = 0.5 * data.d5_m;
    let segments = [
        z(0.5 * data.base_height_m, data.base_height_m),
        z(data.base_height_m + r[1], data.d1_m),
        y(half3),
        z(half3, data.d3_m),
        y(-half5),
        z(half5, data.d5_m),
        y(0.5 * data.d7_m),
        z(0.5 * data.d7_m, (data.d7_m - r[7]).max(0.5 * data.d7_m)),
    ];
    let names = ["base", "link_1", "link_2", "link_3", "link_4", "link_5", "link_6", "link_7"];
    let links = (0..8)
        .map(|i| {
            let (a, b) = segments[i];
            Link {
                name: format!("{}_{}", data.name, names[i]),
                inertial: Inertial::solid_cylinder(data.link_mass_kg[i], a, b, r[i]),
                capsules: vec![Capsule { a_in_link: a, b_in_link: b, radius_m: r[i] }],
            }
        })
        .collect();
    let joints = (0..7)
        .map(|i| {
            let velocity = data.velocity_max_deg_s[i].to_radians();
            let (acceleration, jerk) = derived_limits(velocity);
            let limit = data.position_limit_deg[i].to_radians();
            Joint {
                name: format!("{}_joint_{}", data.name, i + 1),
                link_from_joint: if i == 0 {
                    crate::Pose::identity()
                } else {
                    fixed_transform_after(&rows[i - 1])
                },
                axis_in_joint: Vector3::z_axis(),
                limits: JointLimits {
                    position_min_rad: -limit,
                    position_max_rad: limit,
                    velocity_max_rad_s: velocity,
                    acceleration_max_rad_s2: acceleration,
                    jerk_max_rad_s3: jerk,
                    effort_max_n_m: data.effort_max_n_m[i],
                },
                damping_n_m_s_rad: data.damping_n_m_s_rad[i],
            }
        })
        .collect();
    RobotModel::new(data.name, links, joints, fixed_transform_after(&rows[6]))
}
