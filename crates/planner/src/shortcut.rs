//! Path shortcutting: repeatedly pick two random points on the path (anywhere along it, not
//! only at waypoints) and, when the straight segment between them is proven clear, replace
//! the part of the path between them. Then drop waypoints that lie on the line through their
//! neighbours, and greedily skip waypoints that a straight segment can jump over. The path only
//! gets shorter and stays clear, since every new segment is checked by the same swept check as
//! the tree edges.

use lissom_math::Real;

use crate::error::PlanError;
use crate::path::{distance, JointPath};
use crate::problem::PlanningProblem;
use crate::rng::Rng;

/// Waypoints closer than this to the line through their neighbours are dropped [rad].
const COLLINEAR_RAD: Real = 1e-9;

/// `path` shortened by up to `iterations` shortcut attempts.
///
/// # Errors
/// [`PlanError::Collision`] only if the checker rejects its input (it cannot for a path
/// that came out of a planner for the same problem).
pub fn shortcut_path(
    problem: &PlanningProblem<'_>,
    path: &JointPath,
    iterations: usize,
    rng: &mut Rng,
) -> Result<JointPath, PlanError> {
    let dofs = path.dofs();
    let mut points: Vec<Vec<Real>> = (0..path.len()).map(|i| path.waypoint(i).to_vec()).collect();
    for _ in 0..iterations {
        if points.len() < 3 {
            break;
        }
        // Cumulative lengths, to pick points uniformly along the path.
        let mut along = vec![0.0];
        for i in 1..points.len() {
            along.push(along[i - 1] + distance(&points[i - 1], &points[i]));
        }
        let total = along[along.len() - 1];
        let (mut s0, mut s1) = (rng.uniform(0.0, total), rng.uniform(0.0, total));
        if s0 > s1 {
            core::mem::swap(&mut s0, &mut s1);
        }
        let (i0, p0) = point_at(&points, &along, s0);
        let (i1, p1) = point_at(&points, &along, s1);
        // Both points on the same segment: nothing to cut.
        if i0 == i1 {
            continue;
        }
        if !problem.segment_is_clear(&p0, &p1)? {
            continue;
        }
        // Keep waypoints 0..=i0, then p0, p1, then waypoints i1+1.. (p0 lies on segment
        // i0 -> i0+1, p1 on i1 -> i1+1).
        let mut next: Vec<Vec<Real>> = points[..=i0].to_vec();
        next.push(p0);
        next.push(p1);
        next.extend_from_slice(&points[i1 + 1..]);
        points = drop_collinear(next);
    }
    let points = prune_waypoints(problem, drop_collinear(points))?;
    let flat: Vec<Real> = points.into_iter().flatten().collect();
    JointPath::new(dofs, flat).ok_or(PlanError::WrongLength { field: "path", expected: dofs, actual: 0 })
}

/// Greedy pruning: from each kept waypoint, jump to the farthest later waypoint that the
/// straight segment reaches clear. Random shortcuts leave many short segments where the path
/// bends around an obstacle; this removes the ones that are not needed, so a trajectory
/// through the waypoints has fewer corners.
fn prune_waypoints(
    problem: &PlanningProblem<'_>,
    points: Vec<Vec<Real>>,
) -> Result<Vec<Vec<Real>>, PlanError> {
    let n = points.len();
    if n < 3 {
        return Ok(points);
    }
    let mut kept = vec![0];
    let mut i = 0;
    while i < n - 1 {
        // The next waypoint is always reachable (it is an edge of the path).
        let mut next = i + 1;
        for j in (i + 2..n).rev() {
            if problem.segment_is_clear(&points[i], &points[j])? {
                next = j;
                break;
            }
        }
        kept.push(next);
        i = next;
    }
    Ok(kept.into_iter().map(|k| points[k].clone()).collect())
}

/// The segment index and the point at arc length `s`.
fn point_at(points: &[Vec<Real>], along: &[Real], s: Real) -> (usize, Vec<Real>) {
    let i = along.partition_point(|&a| a <= s).saturating_sub(1).min(points.len() - 2);
    let length = along[i + 1] - along[i];
    let f = if length > 0.0 { ((s - along[i]) / length).clamp(0.0, 1.0) } else { 0.0 };
    let p = points[i].iter().zip(&points[i + 1]).map(|(a, b)| a + f * (b - a)).collect();
    (i, p)
}

/// Removes repeated waypoints and waypoints on the straight line through their neighbours.
fn drop_collinear(points: Vec<Vec<Real>>) -> Vec<Vec<Real>> {
    let mut out: Vec<Vec<Real>> = Vec::with_capacity(points.len());
    for p in points {
        if out.last().is_some_and(|last| distance(last, &p) <= COLLINEAR_RAD) {
            continue;
        }
        if out.len() >= 2 {
            let a = &out[out.len() - 2];
            let b = &out[out.len() - 1];
            if off_line(a, b, &p) <= COLLINEAR_RAD {
                out.pop();
            }
        }
        out.push(p);
    }
    out
}

/// Distance of `b` from the segment `a`-`c`, and infinity when `b` is not between them (a
/// reversal is not a straight line).
fn off_line(a: &[Real], b: &[Real], c: &[Real]) -> Real {
    let ac: Vec<Real> = a.iter().zip(c).map(|(x, y)| y - x).collect();
    let ab: Vec<Real> = a.iter().zip(b).map(|(x, y)| y - x).collect();
    let len2: Real = ac.iter().map(|x| x * x).sum();
    if len2 == 0.0 {
        return Real::INFINITY;
    }
    let t: Real = ab.iter().zip(&ac).map(|(x, y)| x * y).sum::<Real>() / len2;
    if !(0.0..=1.0).contains(&t) {
        return Real::INFINITY;
    }
    ab.iter().zip(&ac).map(|(x, y)| (x - t * y) * (x - t * y)).sum::<Real>().sqrt()
}
