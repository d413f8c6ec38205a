//! The result of a distance query between two shapes.

use lissom_math::Real;
use nalgebra::Point3;

/// Signed distance between two shapes and the witness points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairDistance {
    /// Signed distance [m]: the gap when apart, minus the penetration depth when overlapping
    /// (the shortest translation that separates the shapes), 0 when touching.
    pub distance_m: Real,
    /// Point of the first shape closest to the second [m]. When the shapes overlap, the
    /// deepest point of the first shape along the separating direction.
    pub point_a_in_world: Point3<Real>,
    /// Point of the second shape closest to the first [m] (deepest point when overlapping).
    pub point_b_in_world: Point3<Real>,
}

impl PairDistance {
    /// `true` when the shapes touch or overlap.
    pub fn in_contact(&self) -> bool {
        self.distance_m <= 0.0
    }
}
