//! Turning a Euclidean-norm limit on a 3-vector into per-axis limits for the OTG.
//!
//! The OTG bounds each DoF separately: a box. A box with half-widths `l_i` lies inside the ball
//! of radius `B` exactly when `sum l_i^2 <= B^2`, so any such box makes the per-axis OTG honour
//! the norm limit `B` with no approximation. Which box is a matter of speed, not of safety: a
//! straight-line motion along a unit direction `d` is time-optimal under the norm limit when
//! `l_i = B |d_i|` (then every axis runs a scaled copy of one profile and the tool moves along
//! the line at the full limit). So the box is shaped by the per-axis *demand* of the problem
//! (distance, velocity and acceleration change to make), with every axis kept at a small share
//! of the budget so that none is frozen.
//!
//! The box must also contain the current velocity (or acceleration), and what it will reach
//! while its acceleration is ramped down: the OTG brakes a state outside its box, and braking
//! one axis while another speeds up could leave the ball. And it must contain the target's
//! velocity *with room to spare*: relative to a target moving at exactly an axis' limit the tool
//! could never catch up along that axis. Both are met by floors under a sum of squares,
//! `l_i^2 = floor_i^2 + lambda^2 w_i^2`, with `lambda` set so that the box touches the ball: every
//! axis gets its floor plus a margin that grows with its demand. With no floors (a move from
//! rest) the box is `l ~ w`, the straight-line optimum above.
use lissom_frames::Real;

/// Smallest share of the largest demand any axis gets, so that no axis is frozen.
pub const MIN_AXIS_SHARE: Real = 0.05;

/// The box `l_i = sqrt(floor_i^2 + lambda^2 w_i^2)` with `sum l_i^2 = budget^2`, or `None` when
/// the floors alone leave no room inside the ball. `weights` must be positive.
pub fn water_fill(floors: &[Real; 3], weights: &[Real; 3], budget: Real) -> Option<[Real; 3]> {
    let floor_sq: Real = floors.iter().map(|f| f * f).sum();
    let weight_sq: Real = weights.iter().map(|w| w * w).sum();
    let rest_sq = budget * budget - floor_sq;
    if !(rest_sq > 0.0 && weight_sq > 0.0) {
        return None;
    }
    let lambda_sq = rest_sq / weight_sq;
    let mut out = [0.0; 3];
    for i in 0..3 {
        out[i] = (floors[i] * floors[i] + lambda_sq * weights[i] * weights[i]).sqrt();
    }
    Some(out)
}

/// Demand weights: `|dx| + tau |dv| + tau^2 |da| / 2` per axis, normalized, with every axis at
/// least [`MIN_AXIS_SHARE`] of the largest. All zero (nothing to do) gives equal weights.
pub fn demand_weights(dx: &[Real; 3], dv: &[Real; 3], da: &[Real; 3], tau_s: Real) -> [Real; 3] {
    let mut w = [0.0; 3];
    for i in 0..3 {
        w[i] = dx[i].abs() + tau_s * dv[i].abs() + 0.5 * tau_s * tau_s * da[i].abs();
    }
    let largest = w[0].max(w[1]).max(w[2]);
    if !(largest > 0.0 && largest.is_finite()) {
        return [1.0; 3];
    }
    for wi in &mut w {
        *wi = (*wi / largest).max(MIN_AXIS_SHARE);
    }
    w
}

/// Every axis gets at least this share of the budget, so that the OTG's limits stay positive
/// when floors take the whole budget. It can widen the box past the ball by at most a
/// relative `1.5 * SLIVER^2 = 1.5e-12`.
pub const SLIVER: Real = 1e-6;

fn with_sliver(mut l: [Real; 3], budget: Real) -> [Real; 3] {
    for li in &mut l {
        *li = li.max(SLIVER * budget);
    }
    l
}

/// The box for one quantity: containing `current` and `target` (with margin) if both fit, else
/// the one that has priority (the other is then clipped by the caller). The second value says whether
/// `target` fits. A priority state outside the ball gets the box touching the ball along it.
pub fn allocate(
    weights: &[Real; 3],
    current: &[Real; 3],
    target: &[Real; 3],
    budget: Real,
    prefer_current: bool,
) -> ([Real; 3], bool) {
    let mut both = [0.0; 3];
    for i in 0..3 {
        both[i] = current[i].abs().max(target[i].abs());
    }
    if let Some(l) = water_fill(&both, weights, budget) {
        return (with_sliver(l, budget), true);
    }
    let primary = if prefer_current { current } else { target };
    let floors = [primary[0].abs(), primary[1].abs(), primary[2].abs()];
    let l = match water_fill(&floors, weights, budget) {
        Some(l) => l,
        None => {
            // Outside the ball already: the box along it, on the ball (the OTG brakes into it),
            // with a sliver on every axis so that the OTG's limits stay positive.
            let norm = (floors[0] * floors[0] + floors[1] * floors[1] + floors[2] * floors[2]).sqrt();
            [floors[0] * budget / norm, floors[1] * budget / norm, floors[2] * budget / norm]
        }
    };
    let fits = (0..3).all(|i| target[i].abs() <= l[i]);
    (with_sliver(l, budget), fits)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn norm(l: &[Real; 3]) -> Real {
        (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt()
    }

    #[test]
    fn box_touches_the_ball_and_follows_the_weights() {
        let l = water_fill(&[0.0; 3], &[3.0, 4.0, 0.0], 2.0).expect("fits");
        assert!((norm(&l) - 2.0).abs() < 1e-15);
        assert!((l[0] - 1.2).abs() < 1e-15 && (l[1] - 1.6).abs() < 1e-15 && l[2] == 0.0);
    }

    #[test]
    fn floors_get_a_margin_and_the_rest_is_shared() {
        // Floor 0.9 on x; what is left (0.19) goes 1 : 100 : 100 in squares.
        let l = water_fill(&[0.9, 0.0, 0.0], &[0.1, 1.0, 1.0], 1.0).expect("fits");
        let lambda_sq: Real = 0.19 / 2.01;
        assert!((l[0] - (0.81 + 0.01 * lambda_sq).sqrt()).abs() < 1e-15 && l[0] > 0.9);
        assert!((l[1] - lambda_sq.sqrt()).abs() < 1e-15 && (l[2] - lambda_sq.sqrt()).abs() < 1e-15);
        assert!((norm(&l) - 1.0).abs() < 1e-15);
        assert!(water_fill(&[0.8, 0.6, 0.0], &[1.0; 3], 1.0).is_none(), "no room left");
    }

    #[test]
    fn current_state_wins_when_both_do_not_fit() {
        let (l, fits) = allocate(&[1.0; 3], &[0.9, 0.0, 0.0], &[0.0, 0.9, 0.0], 1.0, true);
        assert!(!fits && l[0] > 0.9 && l[1] < 0.9);
        let (l, fits) = allocate(&[1.0; 3], &[0.9, 0.0, 0.0], &[0.0, 0.9, 0.0], 1.0, false);
        assert!(fits && l[1] > 0.9 && l[0] < 0.9);
    }

    #[test]
    fn demand_has_a_floor_share() {
        let w = demand_weights(&[1.0, 0.0, 0.0], &[0.0; 3], &[0.0; 3], 1.0);
        assert_eq!(w, [1.0, MIN_AXIS_SHARE, MIN_AXIS_SHARE]);
        assert_eq!(demand_weights(&[0.0; 3], &[0.0; 3], &[0.0; 3], 1.0), [1.0; 3]);
    }
}
