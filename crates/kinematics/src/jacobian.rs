//! The geometric Jacobian of the flange and the `Jdot * qdot` term.
//!
//! Column `i` of the 6 x n Jacobian is `[z_i x (p_flange - o_i); z_i]`, with `z_i` the axis and
//! `o_i` the origin of joint `i`, both in the base frame: rows 0..3 give the linear velocity of
//! the flange origin, rows 3..6 the angular velocity, both in the base frame.

use lissom_math::Real;
use nalgebra::{Matrix6xX, Vector3, Vector6};

use crate::check::check_vector;
use crate::error::InputError;
use crate::fk::joint_rotation;
use crate::model::{Pose, RobotModel};

/// A 6 x n Jacobian (heap storage allocated once, reused).
pub type Jacobian = Matrix6xX<Real>;

impl RobotModel {
    /// A zero Jacobian of the right size, to pass to [`RobotModel::jacobian`].
    pub fn new_jacobian(&self) -> Jacobian {
        Jacobian::zeros(self.dofs())
    }

    /// Writes the geometric Jacobian at `q` into `jacobian` and returns `base_from_flange`.
    ///
    /// # Errors
    /// [`InputError`] when `q` is bad or `jacobian` does not have `dofs` columns.
    ///
    /// # Performance
    /// One FK pass; joint axes and origins are kept in the output columns, so nothing is
    /// allocated.
    pub fn jacobian(&self, q: &[Real], jacobian: &mut Jacobian) -> Result<Pose, InputError> {
        check_vector("q", q, self.dofs())?;
        if jacobian.ncols() != self.dofs() {
            return Err(InputError::WrongLength {
                argument: "jacobian columns",
                expected: self.dofs(),
                actual: jacobian.ncols(),
            });
        }
        let mut base_from_link = Pose::identity();
        for (i, (joint, &qi)) in self.joints().iter().zip(q).enumerate() {
            let base_from_joint = base_from_link * joint.link_from_joint;
            let axis_in_base = base_from_joint.rotation * joint.axis_in_joint.into_inner();
            let mut column = jacobian.fixed_view_mut::<6, 1>(0, i);
            column.fixed_rows_mut::<3>(0).copy_from(&base_from_joint.translation.vector);
            column.fixed_rows_mut::<3>(3).copy_from(&axis_in_base);
            base_from_link = base_from_joint * joint_rotation(joint, qi);
        }
        let base_from_flange = base_from_link * self.last_link_from_flange();
        let flange_in_base = base_from_flange.translation.vector;
        for i in 0..self.dofs() {
            let origin: Vector3<Real> = jacobian.fixed_view::<3, 1>(0, i).into_owned();
            let axis: Vector3<Real> = jacobian.fixed_view::<3, 1>(3, i).into_owned();
            jacobian.fixed_view_mut::<3, 1>(0, i).copy_from(&axis.cross(&(flange_in_base - origin)));
        }
        Ok(base_from_flange)
    }

    /// `Jdot(q, qdot) * qdot`: the flange acceleration (classical linear acceleration of the
    /// flange origin, then angular acceleration, base frame) when `qddot = 0`.
    ///
    /// Forward recursion of the rigid-body velocities and accelerations; no allocation.
    ///
    /// # Errors
    /// [`InputError`] when `q` or `qdot` is bad.
    pub fn jdot_qdot(&self, q: &[Real], qdot: &[Real]) -> Result<Vector6<Real>, InputError> {
        check_vector("q", q, self.dofs())?;
        check_vector("qdot", qdot, self.dofs())?;
        let mut base_from_link = Pose::identity();
        // State of the current body at the reference point `point`.
        let mut point = Vector3::zeros();
        let mut omega = Vector3::zeros();
        let mut alpha = Vector3::zeros();
        let mut acceleration = Vector3::zeros();
        // Classical acceleration of a point of a rigid body: a_to = a_from + alpha x r + omega x (omega x r).
        let mut move_point = |to: Vector3<Real>, omega: &Vector3<Real>, alpha: &Vector3<Real>| {
            let r = to - point;
            acceleration += alpha.cross(&r) + omega.cross(&omega.cross(&r));
            point = to;
        };
        for (joint, (&qi, &qdi)) in self.joints().iter().zip(q.iter().zip(qdot)) {
            let base_from_joint = base_from_link * joint.link_from_joint;
            move_point(base_from_joint.translation.vector, &omega, &alpha);
            let axis_in_base = base_from_joint.rotation * joint.axis_in_joint.into_inner();
            let joint_omega = axis_in_base * qdi;
            alpha += omega.cross(&joint_omega);
            omega += joint_omega;
            base_from_link = base_from_joint * joint_rotation(joint, qi);
        }
        let base_from_flange = base_from_link * self.last_link_from_flange();
        move_point(base_from_flange.translation.vector, &omega, &alpha);
        Ok(Vector6::new(acceleration.x, acceleration.y, acceleration.z, alpha.x, alpha.y, alpha.z))
    }
}
