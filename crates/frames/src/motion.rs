//! Motion composition in a moving frame: the paper's control mode 2.
//!
//! A trajectory is defined in a task frame `F` (the object's frame) that itself moves in a
//! parent frame `P` (the robot's base). Given a point's position, velocity and acceleration
//! relative to `F` (expressed in `F`) and the motion of `F` in `P`, this module gives the
//! point's motion in `P`. With `R = P_from_F` rotation, `o` its origin, `r = R * p_in_F`:
//!
//! ```text
//! p = o + r
//! v = v_o + w x r + R * v_in_F
//! a = a_o + alpha x r + w x (w x r) + 2 w x (R * v_in_F) + R * a_in_F
//!                      (centripetal)  (Coriolis)
//! ```
//!
//! where `w` and `alpha` are the angular velocity and acceleration of `F` relative to `P`,
//! expressed in `P`. The same rule composes whole frames ([`compose`]), so a grasp frame
//! moving in the object frame, which moves in the camera frame, which moves in the robot
//! frame, is one fold. [`point_in_frame`] inverts the rule, which is what a controller needs
//! when it switches into mode 2 and expresses the robot's current state in the object frame.
use crate::{Pose, Vec3};
use nalgebra::Translation3;

/// Position, velocity and acceleration of a point, all in one frame (the name says which).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMotion {
    /// Position (m).
    pub position_m: Vec3,
    /// Velocity (m/s).
    pub velocity_m_s: Vec3,
    /// Acceleration (m/s^2).
    pub acceleration_m_s2: Vec3,
}

impl PointMotion {
    /// A point at rest at `position_m`.
    pub fn at_rest(position_m: Vec3) -> Self {
        Self { position_m, velocity_m_s: Vec3::zeros(), acceleration_m_s2: Vec3::zeros() }
    }
}

/// The motion of a frame `F` in a parent frame `P`: its pose `parent_from_frame` and the
/// velocity and acceleration of its origin and of its orientation, all expressed in `P`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameMotion {
    /// The pose of `F` in `P`.
    pub parent_from_frame: Pose,
    /// Velocity of the origin of `F` in `P` (m/s).
    pub linear_velocity_m_s: Vec3,
    /// Angular velocity of `F` relative to `P`, expressed in `P` (rad/s).
    pub angular_velocity_rad_s: Vec3,
    /// Acceleration of the origin of `F` in `P` (m/s^2).
    pub linear_acceleration_m_s2: Vec3,
    /// Angular acceleration of `F` relative to `P`, expressed in `P` (rad/s^2).
    pub angular_acceleration_rad_s2: Vec3,
}

impl FrameMotion {
    /// A frame at rest at `parent_from_frame`.
    pub fn at_rest(parent_from_frame: Pose) -> Self {
        Self {
            parent_from_frame,
            linear_velocity_m_s: Vec3::zeros(),
            angular_velocity_rad_s: Vec3::zeros(),
            linear_acceleration_m_s2: Vec3::zeros(),
            angular_acceleration_rad_s2: Vec3::zeros(),
        }
    }
}

/// The motion in the parent frame `P` of a point whose motion relative to the moving frame `F`
/// is `point_in_frame` (expressed in `F`), where `frame` is the motion of `F` in `P`.
#[inline]
pub fn point_in_parent(frame: &FrameMotion, point_in_frame: &PointMotion) -> PointMotion {
    let rotation = &frame.parent_from_frame.rotation;
    let w = &frame.angular_velocity_rad_s;
    let r = rotation * point_in_frame.position_m;
    let relative_velocity = rotation * point_in_frame.velocity_m_s;
    let relative_acceleration = rotation * point_in_frame.acceleration_m_s2;
    PointMotion {
        position_m: frame.parent_from_frame.translation.vector + r,
        velocity_m_s: frame.linear_velocity_m_s + w.cross(&r) + relative_velocity,
        acceleration_m_s2: frame.linear_acceleration_m_s2
            + frame.angular_acceleration_rad_s2.cross(&r)
            + w.cross(&w.cross(&r))
            + w.cross(&relative_velocity) * 2.0
            + relative_acceleration,
    }
}

/// The inverse of [`point_in_parent`]: the motion relative to the moving frame `F`, expressed
/// in `F`, of a point whose motion in the parent frame is `point_in_parent`.
#[inline]
pub fn point_in_frame(frame: &FrameMotion, point_in_parent: &PointMotion) -> PointMotion {
    let frame_from_parent_rotation = frame.parent_from_frame.rotation.inverse();
    let w = &frame.angular_velocity_rad_s;
    let r = point_in_parent.position_m - frame.parent_from_frame.translation.vector;
    let relative_velocity = point_in_parent.velocity_m_s - frame.linear_velocity_m_s - w.cross(&r);
    let relative_acceleration = point_in_parent.acceleration_m_s2
        - frame.linear_acceleration_m_s2
        - frame.angular_acceleration_rad_s2.cross(&r)
        - w.cross(&w.cross(&r))
        - w.cross(&relative_velocity) * 2.0;
    PointMotion {
        position_m: frame_from_parent_rotation * r,
        velocity_m_s: frame_from_parent_rotation * relative_velocity,
        acceleration_m_s2: frame_from_parent_rotation * relative_acceleration,
    }
}

/// The motion of `C` in `P` from the motion of `F` in `P` (`parent_motion_frame`) and the
/// motion of `C` in `F` (`frame_motion_child`, expressed in `F`).
#[inline]
pub fn compose(parent_motion_frame: &FrameMotion, frame_motion_child: &FrameMotion) -> FrameMotion {
    let origin = point_in_parent(
        parent_motion_frame,
        &PointMotion {
            position_m: frame_motion_child.parent_from_frame.translation.vector,
            velocity_m_s: frame_motion_child.linear_velocity_m_s,
            acceleration_m_s2: frame_motion_child.linear_acceleration_m_s2,
        },
    );
    let rotation = &parent_motion_frame.parent_from_frame.rotation;
    let w = &parent_motion_frame.angular_velocity_rad_s;
    let child_w_in_parent = rotation * frame_motion_child.angular_velocity_rad_s;
    let parent_from_child = Pose::from_parts(
        Translation3::from(origin.position_m),
        parent_motion_frame.parent_from_frame.rotation * frame_motion_child.parent_from_frame.rotation,
    );
    FrameMotion {
        parent_from_frame: parent_from_child,
        linear_velocity_m_s: origin.velocity_m_s,
        angular_velocity_rad_s: w + child_w_in_parent,
        linear_acceleration_m_s2: origin.acceleration_m_s2,
        angular_acceleration_rad_s2: parent_motion_frame.angular_acceleration_rad_s2
            + rotation * frame_motion_child.angular_acceleration_rad_s2
            + w.cross(&child_w_in_parent),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{so3, Real};

    /// A frame whose rotation is a product of two rotations about fixed axes with polynomial
    /// angles, so its angular velocity and acceleration are known in closed form and are not
    /// parallel.
    struct TestFrame {
        u: Vec3,
        w: Vec3,
        a: [Real; 3],
        b: [Real; 3],
        origin: [Vec3; 3],
    }

    impl TestFrame {
        fn poly(c: &[Real; 3], t: Real) -> (Real, Real, Real) {
            (c[0] + c[1] * t + c[2] * t * t, c[1] + 2.0 * c[2] * t, 2.0 * c[2])
        }

        fn motion(&self, t: Real) -> FrameMotion {
            let (ta, da, dda) = Self::poly(&self.a, t);
            let (tb, db, ddb) = Self::poly(&self.b, t);
            let ra = so3::exp(&(self.u * ta));
            let rb = so3::exp(&(self.w * tb));
            let rw = ra * self.w;
            let omega = self.u * da + rw * db;
            let alpha = self.u * dda + (self.u * da).cross(&(rw * db)) + rw * ddb;
            let o = self.origin[0] + self.origin[1] * t + self.origin[2] * (t * t);
            FrameMotion {
                parent_from_frame: Pose::from_parts(Translation3::from(o), ra * rb),
                linear_velocity_m_s: self.origin[1] + self.origin[2] * (2.0 * t),
                angular_velocity_rad_s: omega,
                linear_acceleration_m_s2: self.origin[2] * 2.0,
                angular_acceleration_rad_s2: alpha,
            }
        }
    }

    fn frame() -> TestFrame {
        TestFrame {
            u: Vec3::new(0.0, 0.0, 1.0),
            w: Vec3::new(1.0, 0.5, 0.0).normalize(),
            a: [0.2, 0.8, -0.3],
            b: [-0.4, 1.3, 0.6],
            origin: [Vec3::new(0.5, 0.1, 0.9), Vec3::new(0.2, -0.3, 0.05), Vec3::new(-0.1, 0.4, 0.2)],
        }
    }

    fn point(t: Real) -> PointMotion {
        PointMotion {
            position_m: Vec3::new(0.1 + 0.2 * t, -0.05 * t * t, 0.3 * t.sin()),
            velocity_m_s: Vec3::new(0.2, -0.1 * t, 0.3 * t.cos()),
            acceleration_m_s2: Vec3::new(0.0, -0.1, -0.3 * t.sin()),
        }
    }

    #[test]
    fn matches_finite_differences_of_composed_transforms() {
        let f = frame();
        let h = 1e-4;
        for i in 0..20 {
            let t = -1.0 + 0.1 * i as Real;
            let position_at =
                |t: Real| f.motion(t).parent_from_frame * nalgebra::Point3::from(point(t).position_m);
            let p0 = position_at(t - h).coords;
            let p1 = position_at(t).coords;
            let p2 = position_at(t + h).coords;
            let fd_velocity = (p2 - p0) / (2.0 * h);
            let fd_acceleration = (p2 - 2.0 * p1 + p0) / (h * h);
            let composed = point_in_parent(&f.motion(t), &point(t));
            assert!((composed.position_m - p1).norm() < 1e-14);
            assert!((composed.velocity_m_s - fd_velocity).norm() < 1e-7, "t {t}");
            assert!((composed.acceleration_m_s2 - fd_acceleration).norm() < 1e-5, "t {t}");
        }
    }

    #[test]
    fn analytic_angular_rates_match_finite_differences() {
        let f = frame();
        let h = 1e-5;
        let t = 0.3;
        let r0 = f.motion(t - h).parent_from_frame.rotation;
        let r2 = f.motion(t + h).parent_from_frame.rotation;
        let omega_fd = so3::log(&(r2 * r0.inverse())) / (2.0 * h);
        assert!((omega_fd - f.motion(t).angular_velocity_rad_s).norm() < 1e-8);
        let alpha_fd =
            (f.motion(t + h).angular_velocity_rad_s - f.motion(t - h).angular_velocity_rad_s) / (2.0 * h);
        assert!((alpha_fd - f.motion(t).angular_acceleration_rad_s2).norm() < 1e-8);
    }

    #[test]
    fn inverse_round_trips() {
        let f = frame();
        for i in 0..10 {
            let t = 0.17 * i as Real;
            let m = f.motion(t);
            let back = point_in_frame(&m, &point_in_parent(&m, &point(t)));
            let p = point(t);
            assert!((back.position_m - p.position_m).norm() < 1e-13);
            assert!((back.velocity_m_s - p.velocity_m_s).norm() < 1e-13);
            assert!((back.acceleration_m_s2 - p.acceleration_m_s2).norm() < 1e-12);
        }
    }

    #[test]
    fn compose_matches_point_rule_and_differences() {
        let outer = frame();
        let inner = TestFrame {
            u: Vec3::new(0.0, 1.0, 0.0),
            w: Vec3::new(0.3, 0.0, 1.0).normalize(),
            a: [1.0, -0.5, 0.4],
            b: [0.1, 0.7, -0.2],
            origin: [Vec3::new(0.0, 0.2, 0.1), Vec3::new(0.1, 0.0, -0.2), Vec3::new(0.3, 0.1, 0.0)],
        };
        let h = 1e-5;
        let t = 0.42;
        let c = compose(&outer.motion(t), &inner.motion(t));
        // The child's origin follows the point rule.
        let origin = point_in_parent(
            &outer.motion(t),
            &PointMotion {
                position_m: inner.motion(t).parent_from_frame.translation.vector,
                velocity_m_s: inner.motion(t).linear_velocity_m_s,
                acceleration_m_s2: inner.motion(t).linear_acceleration_m_s2,
            },
        );
        assert!((c.linear_acceleration_m_s2 - origin.acceleration_m_s2).norm() < 1e-14);
        // Angular rates against differences of the composed rotation.
        let rot = |t: Real| (outer.motion(t).parent_from_frame * inner.motion(t).parent_from_frame).rotation;
        let omega_fd = so3::log(&(rot(t + h) * rot(t - h).inverse())) / (2.0 * h);
        assert!((omega_fd - c.angular_velocity_rad_s).norm() < 1e-8);
        let omega_at = |t: Real| compose(&outer.motion(t), &inner.motion(t)).angular_velocity_rad_s;
        let alpha_fd = (omega_at(t + h) - omega_at(t - h)) / (2.0 * h);
        assert!((alpha_fd - c.angular_acceleration_rad_s2).norm() < 1e-8);
    }
}
