//! Shared helpers of the integration tests: a seeded generator, trial counts, and a planar
//! arm whose distances can be computed by hand.
#![allow(dead_code)]

use lissom_collision::{Arm, Pose};
use lissom_kinematics::{Capsule, Inertial, Joint, JointLimits, Link, RobotModel};
use nalgebra::{Point3, Translation3, Vector3};

pub use lissom_test_support::Rng;

/// Random points for the distance tests.
pub trait RandomPoint {
    /// A point uniform in the cube of half-width `half` around the origin.
    fn point(&mut self, half: f64) -> Point3<f64>;
}

impl RandomPoint for Rng {
    fn point(&mut self, half: f64) -> Point3<f64> {
        Point3::new(self.uniform(-half, half), self.uniform(-half, half), self.uniform(-half, half))
    }
}

/// Trials from `LISSOM_COLLISION_TRIALS` (default `default`).
pub fn trials(default: usize) -> usize {
    std::env::var("LISSOM_COLLISION_TRIALS").ok().and_then(|s| s.parse().ok()).unwrap_or(default)
}

/// Capsule radius of every link of [`planar_arm`].
pub const PLANAR_RADIUS_M: f64 = 0.05;

/// A planar arm of `links` unit-length links in the world's x-y plane, every joint about z,
/// base at the origin, capsules of radius [`PLANAR_RADIUS_M`] along each link's x axis. At
/// `q = 0` the arm lies on the x axis from 0 to `links`. The base link has no capsule.
pub fn planar_arm(links: usize) -> Arm {
    let limits = JointLimits {
        position_min_rad: -3.1,
        position_max_rad: 3.1,
        velocity_max_rad_s: 1.0,
        acceleration_max_rad_s2: 2.0,
        jerk_max_rad_s3: 20.0,
        effort_max_n_m: 10.0,
    };
    let mut all_links = vec![Link { name: "base".into(), inertial: Inertial::zero(), capsules: vec![] }];
    let mut joints = Vec::new();
    for i in 0..links {
        let offset = if i == 0 { 0.0 } else { 1.0 };
        joints.push(Joint {
            name: format!("joint_{i}"),
            link_from_joint: Pose::from_parts(
                Translation3::new(offset, 0.0, 0.0),
                nalgebra::Rotation3::identity(),
            ),
            axis_in_joint: Vector3::z_axis(),
            limits,
            damping_n_m_s_rad: 0.0,
        });
        all_links.push(Link {
            name: format!("link_{}", i + 1),
            inertial: Inertial::zero(),
            capsules: vec![Capsule {
                a_in_link: Point3::origin(),
                b_in_link: Point3::new(1.0, 0.0, 0.0),
                radius_m: PLANAR_RADIUS_M,
            }],
        });
    }
    let flange = Pose::from_parts(Translation3::new(1.0, 0.0, 0.0), nalgebra::Rotation3::identity());
    let model = RobotModel::new("planar", all_links, joints, flange).expect("planar model");
    Arm::new(model, Pose::identity()).expect("planar arm")
}

/// The LWR-IV at the world origin.
pub fn lwr4_arm() -> Arm {
    Arm::new(lissom_kinematics::lwr4().expect("lwr4"), Pose::identity()).expect("arm")
}

/// A uniform random configuration inside the position limits (at most +-pi).
pub fn random_q(arm: &Arm, rng: &mut Rng) -> Vec<f64> {
    arm.model()
        .joints()
        .iter()
        .map(|j| {
            let lo = j.limits.position_min_rad.max(-std::f64::consts::PI);
            let hi = j.limits.position_max_rad.min(std::f64::consts::PI);
            rng.uniform(lo, hi)
        })
        .collect()
}
