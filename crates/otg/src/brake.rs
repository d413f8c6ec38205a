//! The brake pre-profile for a current state outside the limits.
//!
//! A state is *safe* when its acceleration is within limits, its velocity is within limits,
//! and ramping the acceleration to zero at full jerk does not carry the velocity past a
//! limit. From an unsafe state the brake applies full jerk against the violation (holding
//! the acceleration limit if it reaches it) and stops at the first safe instant; the main
//! profile starts there. Positions are not considered.

use crate::shape::Shape;
use crate::velocity::Limits;
use lissom_math::Real;

fn overshoots_up(v: Real, a: Real, lim: &Limits) -> bool {
    a > lim.amax || v > lim.vmax || (a > 0.0 && v + a * a / (2.0 * lim.jerk) > lim.vmax)
}

/// Brake pieces for the position interface (velocity and acceleration limits).
pub fn position_brake(v0: Real, a0: Real, lim: &Limits) -> Shape {
    if overshoots_up(v0, a0, lim) {
        return brake_down(v0, a0, lim);
    }
    if overshoots_up(-v0, -a0, &lim.mirrored()) {
        return brake_down(-v0, -a0, &lim.mirrored()).scaled(-1.0);
    }
    Shape::new()
}

/// Brake for an upward violation: jerk `-j` until safe, holding `amin` if reached.
fn brake_down(v0: Real, a0: Real, lim: &Limits) -> Shape {
    let j = lim.jerk;
    let mut s = Shape::new();
    // Time for the acceleration to come back under amax.
    let t_acc = ((a0 - lim.amax) / j).max(0.0);
    // The invariant v + a^2/(2j) (for a > 0) shows whether the velocity can stay under vmax
    // once a reaches zero; if not, keep braking until v is back at vmax with a < 0.
    let velocity_ok_at_zero = if a0 > 0.0 { v0 + a0 * a0 / (2.0 * j) <= lim.vmax } else { v0 <= lim.vmax };
    if velocity_ok_at_zero {
        s.push(t_acc, -j);
        return s;
    }
    // v(t) = v0 + a0 t - j t^2 / 2 = vmax, the root after the velocity peak.
    let disc = a0 * a0 + 2.0 * j * (v0 - lim.vmax);
    let t_vel = (a0 + disc.max(0.0).sqrt()) / j;
    let t_to_amin = (a0 - lim.amin) / j;
    if t_vel <= t_to_amin {
        s.push(t_vel.max(t_acc), -j);
    } else {
        let v_at = v0 + a0 * t_to_amin - j * t_to_amin * t_to_amin / 2.0;
        let hold = ((lim.vmax - v_at) / lim.amin).max(0.0);
        s.push(t_to_amin.max(0.0), -j);
        s.push(hold, 0.0);
    }
    s
}

/// Brake for the velocity interface: only the acceleration limits matter.
pub fn velocity_brake(a0: Real, lim: &Limits) -> Shape {
    let mut s = Shape::new();
    if a0 > lim.amax {
        s.push((a0 - lim.amax) / lim.jerk, -lim.jerk);
    } else if a0 < lim.amin {
        s.push((lim.amin - a0) / lim.jerk, lim.jerk);
    }
    s
}
