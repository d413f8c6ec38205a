//! Robot models, forward kinematics, Jacobians and inverse kinematics for serial arms.
//!
//! * [`RobotModel`]: a serial chain of revolute joints (fixed transforms and axes), joint
//!   limits, link capsules and inertias. Built in: [`lwr4`] (KUKA LWR-IV, the paper's arm) and
//!   [`iiwa7`]; any serial arm loads with [`from_urdf`]. Exports: [`to_urdf`], [`to_mjcf`].
//! * Forward kinematics of every link ([`RobotModel::link_poses`]) and of the flange
//!   ([`RobotModel::base_from_flange`]); the geometric Jacobian ([`RobotModel::jacobian`]) and
//!   `Jdot qdot` ([`RobotModel::jdot_qdot`]).
//! * [`PositionIk`]: Levenberg–Marquardt IK with joint limits and null-space use of redundancy;
//!   [`VelocityIk`]: damped velocity/acceleration IK with a manipulability measure.
//!
//! No call allocates after construction (the Jacobian buffers live in the solver structs),
//! and nothing panics: failures are [`InputError`], [`ModelError`] and [`IkError`] values.

#![forbid(unsafe_code)]

mod builtin;
mod check;
mod dh;
mod error;
mod fk;
mod ik_position;
mod ik_velocity;
mod jacobian;
mod manipulability;
mod mjcf_export;
mod model;
mod pose_error;
mod urdf_export;
mod urdf_import;

pub use builtin::{derived_limits, iiwa7, lwr4, TIME_TO_ACCELERATION_MAX_S, TIME_TO_VELOCITY_MAX_S};
pub use dh::{fixed_transform_after, DhRow};
pub use error::{IkError, InputError, ModelError};
pub use ik_position::{IkConfig, IkReport, PositionIk};
pub use ik_velocity::{VelocityIk, VelocityIkConfig, VelocityIkReport};
pub use jacobian::Jacobian;
pub use manipulability::{log_manipulability_gradient, manipulability};
pub use mjcf_export::to_mjcf;
pub use model::{Capsule, Inertial, Joint, JointLimits, Link, Pose, RobotModel, MAX_DOFS};
pub use pose_error::{pose_error, rotation_vector};
pub use urdf_export::to_urdf;
pub use urdf_import::from_urdf;
