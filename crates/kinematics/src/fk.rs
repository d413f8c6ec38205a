//! Forward kinematics: the pose of every link frame and of the flange.

use lissom_math::Real;
use nalgebra::Rotation3;

use crate::check::check_vector;
use crate::error::InputError;
use crate::model::{Pose, RobotModel};

impl RobotModel {
    /// `base_from_flange` at joint positions `q`.
    ///
    /// # Errors
    /// [`InputError`] when `q` has the wrong length or a non-finite value.
    ///
    /// # Performance
    /// One pass over the joints, no allocation.
    pub fn base_from_flange(&self, q: &[Real]) -> Result<Pose, InputError> {
        check_vector("q", q, self.dofs())?;
        let mut base_from_link = Pose::identity();
        for (joint, &qi) in self.joints().iter().zip(q) {
            base_from_link = base_from_link * joint.link_from_joint * joint_rotation(joint, qi);
        }
        Ok(base_from_link * self.last_link_from_flange())
    }

    /// Every link frame: writes `base_from_link[i]` for links `0..=dofs` and returns
    /// `base_from_flange`.
    ///
    /// # Errors
    /// [`InputError`] when `q` is bad or `base_from_link.len() != dofs + 1`.
    pub fn link_poses(&self, q: &[Real], base_from_link: &mut [Pose]) -> Result<Pose, InputError> {
        check_vector("q", q, self.dofs())?;
        if base_from_link.len() != self.dofs() + 1 {
            return Err(InputError::WrongLength {
                argument: "base_from_link",
                expected: self.dofs() + 1,
                actual: base_from_link.len(),
            });
        }
        let mut pose = Pose::identity();
        base_from_link[0] = pose;
        for (i, (joint, &qi)) in self.joints().iter().zip(q).enumerate() {
            pose = pose * joint.link_from_joint * joint_rotation(joint, qi);
            base_from_link[i + 1] = pose;
        }
        Ok(pose * self.last_link_from_flange())
    }
}

/// The joint's motion: rotation by `q_rad` about its axis.
#[inline]
pub(crate) fn joint_rotation(joint: &crate::model::Joint, q_rad: Real) -> Pose {
    Pose::from_parts(
        nalgebra::Translation3::identity(),
        Rotation3::from_axis_angle(&joint.axis_in_joint, q_rad),
    )
}
