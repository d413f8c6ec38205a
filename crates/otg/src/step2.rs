//! A profile of exactly a given (feasible) duration.
//!
//! At a feasible duration the goal lies between the lowest and highest reachable outcomes.
//! The convex combination of the two extreme shapes, weighted so that the outcome is the
//! goal, is itself a valid profile (the reachable set is convex): same duration, same end
//! velocity and acceleration, limits kept, jerk within its bound.

use crate::dof::{DofProblem, Reach};
use crate::shape::{Shape, BLEND_CAP};
use lissom_math::Real;

/// The profile of duration `t` hitting the goal, or `None` if `t` is not feasible.
pub fn shape_at(problem: &DofProblem, t: Real) -> Option<Shape<BLEND_CAP>> {
    let goal = problem.goal();
    let tol = problem.goal_tolerance();
    let r = if problem.velocity_interface {
        problem.reach(t)?
    } else {
        // A goal at (or within tolerance past) the upper end needs only that end's shape: it
        // is the profile. This is the limiting DoF at its own minimum half of the time.
        let mut hi_shape = Shape::new();
        let hi = problem.hi_into(t, &mut hi_shape)?;
        if goal > hi + tol {
            return None;
        }
        if goal >= hi {
            return widen(&hi_shape);
        }
        if problem.symmetric {
            // The lower end is the upper one negated, and their blend with weight w is the
            // upper shape with every jerk times 2w - 1.
            let lo = -hi;
            if goal < lo - tol {
                return None;
            }
            let span = hi - lo;
            let w = if span > tol * 1e-3 { ((goal - lo) / span).clamp(0.0, 1.0) } else { 1.0 };
            return widen(&hi_shape.scaled(2.0 * w - 1.0));
        }
        let mut lo_shape = Shape::new();
        let lo = problem.lo_into(t, &mut lo_shape)?;
        Reach { lo, lo_shape, hi, hi_shape }
    };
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
