//! The set of durations one DoF can end in: its minimum, and the blocked gaps above it.
//!
//! A duration `T` is feasible when the goal lies in the reachable interval `[lo(T), hi(T)]`
//! (see `step1.rs`). Both ends are continuous in `T`, so the feasible set is a union of
//! intervals. Past [`DofProblem::linear_from`] both ends move linearly outwards, so the set
//! there is one half-line, found in closed form. Below it, the set is scanned on a grid and
//! each change of feasibility is refined by bisection to the last representable duration.

use crate::dof::DofProblem;
use lissom_math::{sq, Real};

/// Most blocked gaps recorded per DoF (the theory allows two; extra room for round-off).
pub const MAX_BLOCKS: usize = 4;

/// Grid points in the scan below the linear regime.
const SCAN_POINTS: usize = 32;

/// The feasible durations of one DoF: `[t_min, inf)` minus open gaps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Feasible {
    /// Shortest feasible duration.
    pub t_min: Real,
    /// Infeasible gaps `(left, right)`: durations strictly between are infeasible, `right`
    /// itself is feasible.
    pub blocks: [(Real, Real); MAX_BLOCKS],
    /// Number of gaps in use.
    pub n_blocks: usize,
}

impl Feasible {
    /// Whether `t` lies in the feasible set.
    pub fn contains(&self, t: Real) -> bool {
        t >= self.t_min
            && !self.blocks[..self.n_blocks]
                .iter()
                .any(|&(l, r)| t > l && t < r)
    }

    /// The smallest feasible duration >= `t`.
    pub fn next_from(&self, t: Real) -> Real {
        let mut t = t.max(self.t_min);
        for &(l, r) in &self.blocks[..self.n_blocks] {
            if t > l && t < r {
                t = r;
            }
        }
        t
    }
}

/// Bisect a change of feasibility between `a` (feasibility `a_ok`) and `b`; returns the
/// endpoint on the feasible side.
fn refine(problem: &DofProblem, mut a: Real, mut b: Real, a_ok: bool) -> Real {
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            break;
        }
        if problem.feasible(m) == a_ok {
            a = m;
        } else {
            b = m;
        }
    }
    if a_ok {
        a
    } else {
        b
    }
}

/// Root of `f` between `a` and `b` (`f(a)`, `f(b)` of opposite signs), by the Illinois
/// variant of regula falsi with a bisection guard; returns the bracket end where `f >= 0`.
fn root(f: &dyn Fn(Real) -> Real, mut a: Real, mut b: Real, mut fa: Real, mut fb: Real) -> Real {
    let mut side = 0i8;
    for _ in 0..100 {
        let secant = if fa.is_finite() && fb.is_finite() && fa != fb {
            b - fb * (b - a) / (fb - fa)
        } else {
            Real::NAN
        };
        let m = if secant > a.min(b) && secant < a.max(b) {
            secant
        } else {
            0.5 * (a + b)
        };
        if !(m != a && m != b) {
            break;
        }
        let fm = f(m);
        if (fm >= 0.0) == (fb >= 0.0) {
            b = m;
            fb = fm;
            if side == -1 {
                fa /= 2.0;
            }
            side = -1;
        } else {
            a = m;
            fa = fm;
            if side == 1 {
                fb /= 2.0;
            }
            side = 1;
        }
        if (b - a).abs() <= 4.0 * Real::EPSILON * a.abs().max(b.abs()) {
            break;
        }
    }
    if fa >= 0.0 {
        a
    } else {
        b
    }
}

/// Golden-section search on `[a, b]` for the extremum of `f` (`sign` = 1 for a maximum,
/// -1 for a minimum); returns the best point found.
fn extremum(f: &dyn Fn(Real) -> Real, mut a: Real, mut b: Real, sign: Real) -> Real {
    const INV_PHI: Real = 0.618_033_988_749_894_8;
    let mut c = b - INV_PHI * (b - a);
    let mut d = a + INV_PHI * (b - a);
    let (mut fc, mut fd) = (sign * f(c), sign * f(d));
    for _ in 0..40 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - INV_PHI * (b - a);
            fc = sign * f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + INV_PHI * (b - a);
            fd = sign * f(d);
        }
    }
    if fc > fd {
        c
    } else {
        d
    }
}

/// Analyze one DoF. `None` when no duration is feasible (for example a zero velocity limit
/// with a displacement to travel).
pub fn analyze(problem: &DofProblem) -> Option<Feasible> {
    let mut out = Feasible {
        t_min: Real::NAN,
        blocks: [(0.0, 0.0); MAX_BLOCKS],
        n_blocks: 0,
    };
    let record = |t: Real, to_feasible: bool, out: &mut Feasible| {
        if to_feasible {
            if out.t_min.is_nan() {
                out.t_min = t;
            } else if out.n_blocks < MAX_BLOCKS {
                let k = out.n_blocks;
                out.blocks[k].1 = t;
                out.n_blocks += 1;
            }
        } else if !out.t_min.is_nan() && out.n_blocks < MAX_BLOCKS {
            out.blocks[out.n_blocks].0 = t;
        }
    };
    let t0 = problem.earliest();
    if !t0.is_finite() {
        return None;
    }
    let (t_lin, slope_lo, slope_hi) = problem.linear_from();
    let t_lin = if t_lin.is_finite() { t_lin.max(t0) } else { t0 };
    let goal = problem.goal();

    // Grid, denser near t0 where the reachable interval changes fastest, plus points where
    // an end of the interval has an extremum between grid points (islands of feasibility or
    // short gaps that the grid alone would step over).
    let mut grid = [0.0; 6 * SCAN_POINTS + 1];
    let mut n_grid = 0;
    let mut ends = [(Real::NEG_INFINITY, Real::NEG_INFINITY); SCAN_POINTS + 1];
    if t_lin > t0 {
        for (k, e) in ends.iter_mut().enumerate() {
            let s = k as Real / SCAN_POINTS as Real;
            let t = t0 + (t_lin - t0) * s * s;
            grid[n_grid] = t;
            n_grid += 1;
            if let Some(r) = problem.reach(t) {
                *e = (r.hi - goal, goal - r.lo);
            }
        }
        let hi_gap = |t: Real| problem.reach(t).map_or(Real::NEG_INFINITY, |r| r.hi - goal);
        let lo_gap = |t: Real| problem.reach(t).map_or(Real::NEG_INFINITY, |r| goal - r.lo);
        for k in 0..SCAN_POINTS {
            for (which, f) in [(0usize, &hi_gap as &dyn Fn(Real) -> Real), (1, &lo_gap)] {
                let pick = |e: &(Real, Real)| if which == 0 { e.0 } else { e.1 };
                let (a, b) = (pick(&ends[k]), pick(&ends[k + 1]));
                let ta = t0 + (t_lin - t0) * sq(k as Real / SCAN_POINTS as Real);
                let tb = t0 + (t_lin - t0) * sq((k + 1) as Real / SCAN_POINTS as Real);
                // An end of the reachable interval crosses the goal: a candidate edge.
                if a.is_finite() && b.is_finite() && (a >= 0.0) != (b >= 0.0) && n_grid < grid.len()
                {
                    grid[n_grid] = root(f, ta, tb, a, b);
                    n_grid += 1;
                }
                if k == 0 {
                    continue;
                }
                let prev = pick(&ends[k - 1]);
                if !(prev.is_finite() && a.is_finite() && b.is_finite()) {
                    continue;
                }
                let sign = if a >= prev && a >= b && a < 0.0 {
                    1.0
                } else if a <= prev && a <= b && a > 0.0 {
                    -1.0
                } else {
                    continue;
                };
                let t_prev = t0 + (t_lin - t0) * sq((k - 1) as Real / SCAN_POINTS as Real);
                let t_ext = extremum(f, t_prev, tb, sign);
                let f_ext = f(t_ext);
                if (f_ext >= 0.0) != (a >= 0.0) && n_grid + 1 < grid.len() {
                    // The extremum crosses the goal: the two crossings on either side.
                    grid[n_grid] = root(f, t_prev, t_ext, prev, f_ext);
                    grid[n_grid + 1] = root(f, t_ext, tb, f_ext, b);
                    n_grid += 2;
                }
            }
        }
        grid[..n_grid].sort_unstable_by(Real::total_cmp);
    } else {
        grid[0] = t0;
        n_grid = 1;
    }

    let mut prev_t = grid[0];
    let mut prev_ok = problem.feasible(prev_t);
    if prev_ok {
        out.t_min = prev_t;
    }
    for &t in &grid[1..n_grid] {
        let ok = problem.feasible(t);
        if ok != prev_ok {
            record(refine(problem, prev_t, t, prev_ok), ok, &mut out);
        }
        prev_t = t;
        prev_ok = ok;
    }
    if !prev_ok {
        // Past t_lin both ends of the reachable interval move linearly.
        let r = problem.reach(t_lin)?;
        let mut wait: Real = 0.0;
        if goal > r.hi {
            if !(slope_hi > 0.0) {
                return None;
            }
            wait = wait.max((goal - r.hi) / slope_hi);
        }
        if goal < r.lo {
            if !(slope_lo < 0.0) {
                return None;
            }
            wait = wait.max((goal - r.lo) / slope_lo);
        }
        let mut t = t_lin + wait;
        // Step over round-off in the linear extrapolation.
        let mut step = 1e-15 * (1.0 + t);
        while !problem.feasible(t) {
            t += step;
            step *= 4.0;
            if step > 1e-6 * (1.0 + t) {
                return None;
            }
        }
        record(refine(problem, prev_t.max(t_lin), t, false), true, &mut out);
    }
    if out.t_min.is_nan() {
        return None;
    }
    Some(out)
}
