//! Which rotation vector to plan toward: the short way, or near a half turn the way already
//! chosen, so that a target hovering around `pi` away does not flip the direction of turn.
//!
//! A target orientation `R_t` seen from the anchor `R_ref` is `exp(phi) * R_ref` for
//! `phi = log(R_t R_ref^T)` (angle `theta` in `[0, pi]`) and equally for the long way round,
//! `phi - 2 pi phi / theta` (angle `2 pi - theta`). Far from a half turn the short way is taken.
//! Within [`LONG_WAY_WINDOW_RAD`] of `pi` the two are nearly equally long, and measurement noise
//! or the tool's own progress would flip `log`'s choice from one cycle to the next, reversing
//! the turn each time; there the choice closest to the previous cycle's target vector is kept
//! (hysteresis), and without a previous choice the way the tool is already turning wins.
use lissom_frames::{so3, Real, Rotation, Vec3};
use std::f64::consts::PI;

/// Half-width of the band around a half turn in which the previous choice of way is kept
/// [rad]. The long way is then at most `pi + LONG_WAY_WINDOW_RAD`, well inside the chart
/// (`J_l` is regular below `2 pi`).
pub const LONG_WAY_WINDOW_RAD: Real = 0.2;

/// The rotation vector (base-frame axes) from `base_from_anchor` to `base_from_target`.
/// `previous`: the vector chosen last cycle, if any; `current_w`: the tool's angular velocity.
pub fn target_rotation_vector(
    base_from_anchor: &Rotation,
    base_from_target: &Rotation,
    previous: Option<&Vec3>,
    current_w: &Vec3,
) -> Vec3 {
    let short = so3::log(&(base_from_target * base_from_anchor.inverse()));
    let theta = short.norm();
    if theta < PI - LONG_WAY_WINDOW_RAD {
        return short;
    }
    let long = short * (1.0 - 2.0 * PI / theta);
    match previous {
        Some(p) => {
            if (long - p).norm() < (short - p).norm() {
                long
            } else {
                short
            }
        }
        None => {
            if current_w.dot(&long) > current_w.dot(&short) {
                long
            } else {
                short
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_way_away_from_half_turn() {
        let phi = Vec3::new(0.0, 0.0, 2.0);
        let got =
            target_rotation_vector(&Rotation::identity(), &so3::exp(&phi), None, &Vec3::new(0.0, 0.0, -5.0));
        assert!((got - phi).norm() < 1e-14);
    }

    #[test]
    fn near_half_turn_keeps_previous_way() {
        // The target wobbles across pi: log's answer flips axis, the choice does not.
        let previous = Vec3::new(0.0, 0.0, PI - 0.05);
        for angle in [PI - 0.1, PI - 0.01, PI + 0.01, PI + 0.1] {
            let target = so3::exp(&Vec3::new(0.0, 0.0, angle));
            let got = target_rotation_vector(&Rotation::identity(), &target, Some(&previous), &Vec3::zeros());
            assert!((got - Vec3::new(0.0, 0.0, angle)).norm() < 1e-12, "{angle}: {got:?}");
        }
    }

    #[test]
    fn without_history_turning_direction_decides() {
        let target = so3::exp(&Vec3::new(0.0, 0.0, PI - 0.05));
        let w = Vec3::new(0.0, 0.0, -1.0);
        let got = target_rotation_vector(&Rotation::identity(), &target, None, &w);
        assert!((got - Vec3::new(0.0, 0.0, -(PI + 0.05))).norm() < 1e-12, "{got:?}");
        let got = target_rotation_vector(&Rotation::identity(), &target, None, &-w);
        assert!((got - Vec3::new(0.0, 0.0, PI - 0.05)).norm() < 1e-12, "{got:?}");
    }
}
