//! The answer of the arm queries: how close the arm is to something, and what is closest.

use lissom_math::Real;
use nalgebra::Point3;

use crate::human::BodyPart;

/// What the arm is close to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Other {
    /// A part of the human body.
    Human(BodyPart),
    /// A static obstacle, by its index in [`crate::Scene::obstacles`].
    Obstacle(usize),
    /// Another link of the arm (self-collision), by link index.
    Link(usize),
}

/// The closest pair between the arm and a set of shapes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Proximity {
    /// Signed distance [m]; negative is the penetration depth.
    pub distance_m: Real,
    /// The arm link (0 is the base).
    pub link: usize,
    /// The arm capsule (index in [`crate::PosedArm::capsules`]).
    pub capsule: usize,
    /// What the link is closest to.
    pub other: Other,
    /// Closest point on the arm [m].
    pub point_on_arm_in_world: Point3<Real>,
    /// Closest point on the other shape [m].
    pub point_on_other_in_world: Point3<Real>,
}

impl Proximity {
    /// `true` when the shapes touch or overlap.
    pub fn in_contact(&self) -> bool {
        self.distance_m <= 0.0
    }
}

/// Lower bound of the distance between two shapes from their bounding spheres.
#[inline]
pub(crate) fn sphere_gap(a: (Point3<Real>, Real), b: (Point3<Real>, Real)) -> Real {
    (a.0 - b.0).norm() - a.1 - b.1
}
