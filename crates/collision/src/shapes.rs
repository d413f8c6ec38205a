//! The shapes of the scene, in the world frame: capsules (arm links, body parts, poles,
//! cables) and boxes (tables, shelves, walls).
//!
//! Constructors check their input, so a shape that exists is finite with non-negative sizes;
//! the query functions then need no checks and cannot fail.

use lissom_kinematics::Pose;
use lissom_math::Real;
use nalgebra::{Point3, Vector3};
use parry3d_f64::math::Vector as GVector;

use crate::error::{check_finite, check_non_negative, CollisionError};

/// A capsule in the world frame: the points within `radius_m` of the segment `a`-`b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldCapsule {
    a_in_world: Point3<Real>,
    b_in_world: Point3<Real>,
    radius_m: Real,
}

impl WorldCapsule {
    /// A capsule from its segment ends [m] and radius [m]. `a == b` makes a sphere.
    ///
    /// # Errors
    /// [`CollisionError::NotFinite`] for a NaN or infinite coordinate and
    /// [`CollisionError::OutOfRange`] for a negative or non-finite radius.
    pub fn new(
        a_in_world: Point3<Real>,
        b_in_world: Point3<Real>,
        radius_m: Real,
    ) -> Result<Self, CollisionError> {
        check_finite("capsule.a_in_world", a_in_world.coords.as_slice())?;
        check_finite("capsule.b_in_world", b_in_world.coords.as_slice())?;
        check_non_negative("capsule.radius_m", radius_m)?;
        Ok(Self { a_in_world, b_in_world, radius_m })
    }

    /// Built from values already known to be valid (posed arm capsules, body parts).
    pub(crate) fn new_unchecked(a_in_world: Point3<Real>, b_in_world: Point3<Real>, radius_m: Real) -> Self {
        Self { a_in_world, b_in_world, radius_m }
    }

    /// First end of the segment [m].
    pub fn a_in_world(&self) -> Point3<Real> {
        self.a_in_world
    }

    /// Second end of the segment [m].
    pub fn b_in_world(&self) -> Point3<Real> {
        self.b_in_world
    }

    /// Radius [m].
    pub fn radius_m(&self) -> Real {
        self.radius_m
    }

    /// Centre of the segment and the radius of a sphere that contains the whole capsule;
    /// used to skip pairs that cannot be the closest.
    pub(crate) fn bounding_sphere(&self) -> (Point3<Real>, Real) {
        let center = nalgebra::center(&self.a_in_world, &self.b_in_world);
        (center, 0.5 * (self.b_in_world - self.a_in_world).norm() + self.radius_m)
    }

    /// The segment as parry (glam) points.
    pub(crate) fn segment(&self) -> parry3d_f64::shape::Segment {
        parry3d_f64::shape::Segment::new(to_glam(&self.a_in_world), to_glam(&self.b_in_world))
    }
}

/// A box in the world frame: `half_extents_m` along the axes of `world_from_box`, centred at
/// its origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldBox {
    world_from_box: Pose,
    half_extents_m: Vector3<Real>,
}

impl WorldBox {
    /// A box from its pose and half extents [m].
    ///
    /// # Errors
    /// [`CollisionError::NotFinite`] for a non-finite pose, [`CollisionError::OutOfRange`] for
    /// a negative half extent or a rotation that is not orthonormal with determinant +1.
    pub fn new(world_from_box: Pose, half_extents_m: Vector3<Real>) -> Result<Self, CollisionError> {
        check_rigid("box.world_from_box", &world_from_box)?;
        for (index, &h) in half_extents_m.iter().enumerate() {
            if !h.is_finite() {
                return Err(CollisionError::NotFinite { field: "box.half_extents_m", index, value: h });
            }
            check_non_negative("box.half_extents_m", h)?;
        }
        Ok(Self { world_from_box, half_extents_m })
    }

    /// An axis-aligned box from its centre and half extents [m].
    ///
    /// # Errors
    /// As [`WorldBox::new`].
    pub fn axis_aligned(
        center_in_world: Point3<Real>,
        half_extents_m: Vector3<Real>,
    ) -> Result<Self, CollisionError> {
        check_finite("box.center_in_world", center_in_world.coords.as_slice())?;
        Self::new(
            Pose::from_parts(center_in_world.coords.into(), nalgebra::Rotation3::identity()),
            half_extents_m,
        )
    }

    /// Pose of the box frame in the world.
    pub fn world_from_box(&self) -> &Pose {
        &self.world_from_box
    }

    /// Half extents along the box axes [m].
    pub fn half_extents_m(&self) -> Vector3<Real> {
        self.half_extents_m
    }

    /// Centre and radius of a sphere that contains the box.
    pub(crate) fn bounding_sphere(&self) -> (Point3<Real>, Real) {
        (Point3::from(self.world_from_box.translation.vector), self.half_extents_m.norm())
    }
}

/// A static obstacle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacle {
    /// A box (table, shelf, wall).
    Box(WorldBox),
    /// A capsule (pole, a second person's limb, a cable duct).
    Capsule(WorldCapsule),
}

impl Obstacle {
    pub(crate) fn bounding_sphere(&self) -> (Point3<Real>, Real) {
        match self {
            Obstacle::Box(b) => b.bounding_sphere(),
            Obstacle::Capsule(c) => c.bounding_sphere(),
        }
    }
}

/// nalgebra point to parry's glam vector (through nalgebra's `convert-glam033`).
#[inline]
pub(crate) fn to_glam(p: &Point3<Real>) -> GVector {
    GVector::from(*p)
}

/// parry's glam vector to a nalgebra point.
#[inline]
pub(crate) fn from_glam(v: GVector) -> Point3<Real> {
    Point3::from(v)
}

/// Checks that a pose is finite and its rotation orthonormal with determinant +1 (to 1e-9).
pub(crate) fn check_rigid(field: &'static str, pose: &Pose) -> Result<(), CollisionError> {
    check_finite(field, pose.rotation.matrix().as_slice())?;
    check_finite(field, pose.translation.vector.as_slice())?;
    let r = pose.rotation.matrix();
    let orthogonality = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if orthogonality > 1e-9 || r.determinant() < 0.0 {
        return Err(CollisionError::OutOfRange {
            field,
            value: orthogonality,
            rule: "a rotation (orthonormal to 1e-9, determinant +1)",
        });
    }
    Ok(())
}
