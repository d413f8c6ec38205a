//! A profile of exactly a given (feasible) duration.
//!
//! At a feasible duration the goal lies between the lowest and highest reachable outcomes.
//! The convex combination of the two extreme shapes, weighted so that the outcome is the
//! goal, is itself a valid profile (the reachable set is convex): same duration, same end
//! velocity and acceleration, limits kept, jerk within its bound.

use crate::dof::DofProblem;
use crate::shape::{Shape, BLEND_CAP};
use lissom_math::Real;

/// The profile of duration `t` hitting the goal, or `None` if `t` is not feasible.
pub fn shape_at(problem: &DofProblem, t: Real) -> Option<Shape<BLEND_CAP>> {
    let r = problem.reach(t)?;
    let goal = problem.goal();
    let tol = problem.goal_tolerance();
    if goal > r.hi + tol || goal < r.lo - tol {
        return None;
    }
    let span = r.hi - r.lo;
    if !(span > tol * 1e-3) {
        // Both extremes coincide: either one is the profile.
        let pick = if (goal - r.hi).abs() <= (goal - r.lo).abs() { r.hi_shape } else { r.lo_shape };
        return widen(&pick);
    }
    let w = ((goal - r.lo) / span).clamp(0.0, 1.0);
    if w == 1.0 {
        return widen(&r.hi_shape);
    }
    if w == 0.0 {
        return widen(&r.lo_shape);
    }
    r.hi_shape.blend(w, &r.lo_shape)
}

fn widen(s: &Shape) -> Option<Shape<BLEND_CAP>> {
    let mut out = Shape::<BLEND_CAP>::new();
    out.extend(s).then_some(out)
}
