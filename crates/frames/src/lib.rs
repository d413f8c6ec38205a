//! Named rigid transforms, SO(3)/SE(3) helpers, a time-stamped frame graph, and the motion
//! of a point or frame given in a moving frame (the paper's control mode 2).
//!
//! Naming follows one rule everywhere: a transform is `a_from_b` and maps coordinates in frame
//! `b` to coordinates in frame `a` (`point_in_robot = robot_from_camera * point_in_camera`), so
//! chains read right to left and mismatched frames are visible at the call site:
//! `world_from_robot * robot_from_camera * camera_from_object * object_from_grasp`.
//!
//! * [`so3`] and [`se3`]: exponential and logarithm maps, rotation vectors, the left Jacobian.
//! * [`FrameGraph`]: a fixed-capacity tree of frames whose edges are static or time-stamped;
//!   [`FrameGraph::lookup`] composes `a_from_b` at a time `t_s`.
//! * [`motion`]: position, velocity and acceleration of a point given in a moving frame,
//!   expressed in the parent frame, with the Coriolis and centripetal terms.
//!
//! Units are SI: metres, seconds, radians. Nothing here allocates or panics; failures are
//! [`FrameError`] values.

#![forbid(unsafe_code)]

mod error;
mod graph;
pub mod motion;
pub mod se3;
pub mod so3;

pub use error::{FrameError, FrameName, MAX_NAME_LEN};
pub use graph::{FrameGraph, FrameId, HISTORY_LEN, MAX_FRAMES};
pub use lissom_math::Real;
pub use motion::{FrameMotion, PointMotion};

/// A rigid transform `a_from_b`: rotation then translation, mapping points in `b` to `a`.
pub type Pose = nalgebra::Isometry3<Real>;
/// A rotation as a unit quaternion.
pub type Rotation = nalgebra::UnitQuaternion<Real>;
/// A 3-vector: a point, a direction, a velocity or a rotation vector (the name says which).
pub type Vec3 = nalgebra::Vector3<Real>;
/// A 3x3 matrix.
pub type Mat3 = nalgebra::Matrix3<Real>;
/// A 6-vector twist `[linear; angular]`.
pub type Vec6 = nalgebra::Vector6<Real>;
