//! The set of durations one DoF can end in: its minimum, and the blocked gaps above it.
//!
//! A duration `T` is feasible when the goal lies in the reachable interval `[lo(T), hi(T)]`
//! (see `step1.rs`). Both ends are continuous in `T`, so the feasible set is a union of
//! intervals. Past [`DofProblem::linear_from`] both ends move linearly outwards, so the set
//! there is one half-line, found in closed form. Below it, the set is scanned on a grid and
//! each change of feasibility is refined by bisection to the last representable duration.

use crate::dof::DofProblem;
use crate::velocity::most_gain_durations;
use lissom_math::{tol, Real};

/// Most blocked gaps recorded per DoF (the theory allows two; extra room for round-off).
pub const MAX_BLOCKS: usize = 4;

/// `Sample::value` selector for the difference of the two gaps.
const BALANCE: usize = 3;

/// Grid points in the scan below the linear regime.
const SCAN_POINTS: usize = 5;
/// Step of the one-sided difference that gives a gap's slope at a scan sample, as a fraction
/// of the scanned span: far above the round-off of the gap (1e-14 of the displacement), far
/// below the spacing of the samples.
const SLOPE_STEP: Real = 1e-7;
/// How far (in goal tolerances) the goal may lie outside the reach at the earliest duration
/// for the fastest velocity change to be tried there (`Scan::earliest_with_profile`).
const NEAR_MISS: Real = 1e6;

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
    /// Durations up to here are classified exactly; above it (after an analysis that stopped
    /// at the minimum) feasibility is unknown and must be checked directly.
    pub known_to: Real,
}

impl Feasible {
    fn half_line(t_min: Real) -> Self {
        Self { t_min, blocks: [(0.0, 0.0); MAX_BLOCKS], n_blocks: 0, known_to: Real::INFINITY }
    }

    /// Whether every duration past some point is feasible (false when a last gap is open to
    /// infinity).
    pub fn reaches_infinity(&self) -> bool {
        self.blocks[..self.n_blocks].iter().all(|&(_, r)| r.is_finite())
    }

    /// Whether `t` lies in the feasible set; `None` above [`Feasible::known_to`].
    pub fn contains(&self, t: Real) -> Option<bool> {
        if t > self.known_to {
            return None;
        }
        Some(t >= self.t_min && !self.blocks[..self.n_blocks].iter().any(|&(l, r)| t > l && t < r))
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

/// A sampled duration with the two gaps `(hi - goal, goal - lo)` there.
#[derive(Clone, Copy, Default)]
struct Sample {
    t: Real,
    gap: [Real; 2],
    /// An exact crossing of one gap through zero (an edge of the feasible set).
    edge: bool,
    /// For an edge: the gap is non-negative after it (durations just above may be feasible),
    /// rather than before it.
    opens: bool,
}

impl Sample {
    fn at(problem: &DofProblem, t: Real) -> Self {
        let (h, l) = problem.gaps(t);
        Self { t, gap: [h, l], edge: false, opens: false }
    }

    /// A sample with only gap `which` (0, 1, or 2 or [`BALANCE`] for both) computed; the
    /// other is NaN.
    fn partial(problem: &DofProblem, which: usize, t: Real) -> Self {
        if which >= 2 {
            return Self::at(problem, t);
        }
        let mut gap = [Real::NAN; 2];
        gap[which] = problem.gap(which, t);
        Self { t, gap, edge: false, opens: false }
    }

    /// Fill in the gap a [`Sample::partial`] left out.
    fn completed(mut self, problem: &DofProblem) -> Self {
        for which in 0..2 {
            if self.gap[which].is_nan() {
                self.gap[which] = problem.gap(which, self.t);
            }
        }
        self
    }

    fn feasible(&self, tol: Real) -> bool {
        self.gap[0] >= -tol && self.gap[1] >= -tol
    }

    /// Gap 0 or 1, or (`which` = 2) the smaller of the two: the feasibility margin, or
    /// ([`BALANCE`]) their difference: zero where the goal is in the middle of the reach.
    #[inline]
    fn value(&self, which: usize) -> Real {
        match which {
            2 => self.gap[0].min(self.gap[1]),
            BALANCE => self.gap[0] - self.gap[1],
            _ => self.gap[which],
        }
    }
}

/// Crossing of gap `which` through zero between samples `a` and `b` (of opposite signs), by
/// the Illinois variant of regula falsi; returns the converged sample on the side where the
/// gap is >= 0 (or within `tol` of it).
fn crossing(problem: &DofProblem, which: usize, mut a: Sample, mut b: Sample, tol: Real) -> Sample {
    let (mut fa, mut fb) = (a.value(which), b.value(which));
    let opens = if a.t < b.t { fa < 0.0 } else { fb < 0.0 };
    let mut side = 0i8;
    let mut last = Real::NAN;
    for _ in 0..64 {
        let secant = if fa.is_finite() && fb.is_finite() && fa != fb {
            b.t - fb * (b.t - a.t) / (fb - fa)
        } else {
            Real::NAN
        };
        let (lo, hi) = (a.t.min(b.t), a.t.max(b.t));
        let t = if secant > lo && secant < hi { secant } else { 0.5 * (a.t + b.t) };
        if !(t > lo && t < hi) {
            break;
        }
        let m = Sample::partial(problem, which, t);
        let fm = m.value(which);
        // Within half the feasibility tolerance the edge is as exact as the goal itself (the
        // final state then misses by at most that much, far inside the stated precision).
        // Against an end without any profile (-inf) the value says nothing about how far the
        // edge is (it can be a flat stretch of a tiny motion): only the bracket decides.
        // In a tiny motion the gap changes so slowly with the duration that a value within
        // the tolerance can still lie far from the edge in time (1e-8 s in 0.01 s): the value
        // converges only once the secant slope also puts the edge within
        // `tol::EDGE_TIME` of the duration.
        let slope = ((fb - fa) / (b.t - a.t)).abs();
        let by_value = fm.abs() <= 0.5 * tol
            && fa.is_finite()
            && fb.is_finite()
            && fm.abs() <= slope * tol::EDGE_TIME * t.abs();
        let converged = by_value || (t - last).abs() <= 4.0 * Real::EPSILON * t.abs();
        if converged && fm >= -tol {
            return Sample { edge: true, opens, ..m.completed(problem) };
        }
        last = t;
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
    }
    let best = if a.value(which) >= 0.0 { a } else { b };
    Sample { edge: true, opens, ..best.completed(problem) }
}

/// Successive parabolic interpolation from three samples bracketing an extremum of gap
/// `which` (`sign` = 1 for a maximum, -1 for a minimum). Stops as soon as a sample lands on
/// the other side of zero, or after a few steps; returns the most extreme sample.
fn extremum(problem: &DofProblem, which: usize, mut s: [Sample; 3], sign: Real) -> Sample {
    let start_positive = s[1].gap[which] >= 0.0;
    for _ in 0..6 {
        let (x0, x1, x2) = (s[0].t, s[1].t, s[2].t);
        let (f0, f1, f2) = (sign * s[0].gap[which], sign * s[1].gap[which], sign * s[2].gap[which]);
        let num = (x1 - x0) * (x1 - x0) * (f1 - f2) - (x1 - x2) * (x1 - x2) * (f1 - f0);
        let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
        let mut t = if den != 0.0 { x1 - 0.5 * num / den } else { Real::NAN };
        if !(t > x0 && t < x2) || (t - x1).abs() < 1e-9 * (x2 - x0) {
            // Fall back to a golden step into the larger half.
            t = if x1 - x0 > x2 - x1 { x1 - 0.382 * (x1 - x0) } else { x1 + 0.382 * (x2 - x1) };
        }
        let m = Sample::partial(problem, which, t);
        if (m.gap[which] >= 0.0) != start_positive {
            return m.completed(problem);
        }
        let fm = sign * m.gap[which];
        // Keep the best point in the middle of the bracket.
        if fm > f1 {
            if t < x1 {
                s = [s[0], m, s[1]];
            } else {
                s = [s[1], m, s[2]];
            }
        } else if t < x1 {
            s[0] = m;
        } else {
            s[2] = m;
        }
        if (s[2].t - s[0].t) <= 1e-10 * s[2].t.abs() {
            break;
        }
    }
    s[1].completed(problem)
}

/// Analyze one DoF completely. `None` when no duration is feasible (for example a zero
/// velocity limit with a displacement to travel).
pub fn analyze(problem: &DofProblem) -> Option<Feasible> {
    analyze_until(problem, false)
}

/// Analyze one DoF. With `first_only` the scan stops as soon as the shortest feasible
/// duration is certain, and the result knows nothing above [`Feasible::known_to`]; the
/// synchronization only needs the minimum of most DoFs.
pub fn analyze_until(problem: &DofProblem, first_only: bool) -> Option<Feasible> {
    let t0 = problem.earliest();
    if !t0.is_finite() {
        return None;
    }
    let tol = problem.goal_tolerance();
    let (t_lin, slope_lo, slope_hi) = problem.linear_from();
    let t_lin = if t_lin.is_finite() { t_lin.max(t0) } else { t0 };

    // A target at rest has no blocked durations (the feasible set is a half-line), so its
    // edge is the one crossing of the feasibility margin.
    if !problem.velocity_interface && problem.vf == 0.0 && problem.af == 0.0 {
        let first = Sample::at(problem, t0);
        if first.feasible(tol) {
            return Some(Feasible::half_line(t0));
        }
        if t_lin > t0 {
            let last = Sample::at(problem, t_lin);
            if !last.feasible(tol) {
                return Some(Feasible::half_line(beyond_linear(problem, &last, slope_lo, slope_hi)?));
            }
            if !first.value(2).is_nan() {
                // The end the goal lies beyond at t0 is the one that crosses it (when both
                // are -inf, the margin decides).
                let which = if first.gap[0] == first.gap[1] {
                    2
                } else if first.gap[0] < first.gap[1] {
                    0
                } else {
                    1
                };
                let edge = crossing(problem, which, first, last, tol);
                if edge.feasible(tol) {
                    return Some(Feasible::half_line(edge.t));
                }
            }
        }
    }

    let mut scan = Scan::new(problem, tol, t0, t_lin);
    let mut k = 0;
    while scan.grow_to(k + 2) {
        scan.process(k);
        // Everything up to base[k] is final now.
        if first_only {
            if let Some(t_min) = scan.first_feasible(scan.base[k].t) {
                let known_to = scan.base[k].t.max(t_min);
                return Some(Feasible { known_to, ..Feasible::half_line(t_min) });
            }
        }
        k += 1;
    }
    scan.finish(slope_lo, slope_hi)
}

/// The scan of one DoF's durations between `t0` and `t_lin`, evaluated lazily from the left.
struct Scan<'a> {
    problem: &'a DofProblem,
    tol: Real,
    t0: Real,
    t_lin: Real,
    /// Grid samples, denser near t0 where the reachable interval changes fastest, with the
    /// edges of durations that have no profile at all inserted between them.
    base: [Sample; SCAN_POINTS + 6],
    n_base: usize,
    /// Next grid index to evaluate.
    next_grid: usize,
    /// Crossings of either gap through zero found between base samples.
    extra: [Sample; 6 * SCAN_POINTS + 8],
    n_extra: usize,
    /// Slope of each gap just after each base sample (NaN until needed).
    slope: [[Real; SCAN_POINTS + 6]; 2],
    /// Step of the one-sided differences that give those slopes.
    slope_step: Real,
}

impl<'a> Scan<'a> {
    fn new(problem: &'a DofProblem, tol: Real, t0: Real, t_lin: Real) -> Self {
        let base = [Sample::default(); SCAN_POINTS + 6];
        let extra = [Sample::default(); 6 * SCAN_POINTS + 8];
        let slope = [[Real::NAN; SCAN_POINTS + 6]; 2];
        let slope_step = SLOPE_STEP * (t_lin - t0);
        Self { problem, tol, t0, t_lin, base, n_base: 0, next_grid: 0, extra, n_extra: 0, slope, slope_step }
    }

    fn grid_points(&self) -> usize {
        if self.t_lin > self.t0 {
            SCAN_POINTS + 1
        } else {
            1
        }
    }

    /// Evaluate grid samples until there are at least `n` base samples (or the grid is used
    /// up); returns whether there are.
    fn grow_to(&mut self, n: usize) -> bool {
        while self.n_base < n && self.next_grid < self.grid_points() {
            let s = self.next_grid as Real / SCAN_POINTS as Real;
            let mut sample = Sample::at(self.problem, self.t0 + (self.t_lin - self.t0) * s * s);
            if self.next_grid == 0 {
                sample = self.earliest_with_profile(sample);
            }
            self.next_grid += 1;
            // Durations where no profile reaches the end velocity and acceleration at all (a
            // blocked interval of the velocity problem) make both gaps -inf; their edges join
            // the grid, since the goal can be inside the reachable interval just past one.
            if self.n_base > 0 && self.n_base + 1 < self.base.len() {
                let last = self.base[self.n_base - 1];
                let (a_none, b_none) =
                    (last.gap[0] == Real::NEG_INFINITY, sample.gap[0] == Real::NEG_INFINITY);
                if a_none != b_none {
                    self.base[self.n_base] = reach_edge(self.problem, last.t, sample.t, a_none);
                    self.n_base += 1;
                }
            }
            if self.n_base < self.base.len() {
                self.base[self.n_base] = sample;
                self.n_base += 1;
            }
        }
        self.n_base >= n
    }

    /// The sample at `t0`, or, when round-off leaves `t0` itself without a profile, just
    /// after it. `t0` is the earliest duration with a profile by construction; if the grid
    /// started with no profile there, a blocked interval right after a short window of
    /// durations with profiles would hide the window (both its neighbours have none), and
    /// with it the shortest duration (a state sampled on the last plateau of a trajectory
    /// has such a window: its remaining time, then nothing for seconds).
    fn earliest_with_profile(&self, at_t0: Sample) -> Sample {
        let has_profile = |s: &Sample| s.gap[0] != Real::NEG_INFINITY;
        let first = if has_profile(&at_t0) {
            Some(at_t0)
        } else {
            [4.0, 16.0, 64.0, 256.0, 4096.0]
                .into_iter()
                .map(|k| {
                    Sample::at(self.problem, self.t0 * (1.0 + k * Real::EPSILON) + k * Real::MIN_POSITIVE)
                })
                .find(has_profile)
        };
        // Where `t0` is an isolated point of profile existence (the fastest velocity change is
        // the only profile), or round-off in the reach puts the goal just outside it while the
        // window of feasible durations after `t0` is narrower than the grid (a state sampled
        // on the last ramp into a target with acceleration: its remaining time, then nothing
        // for seconds), the fastest velocity change, hitting the goal, settles it. (For a
        // near miss only: the check costs a velocity change, and a goal far outside the reach
        // at `t0` cannot be hit.)
        let at_edge = Sample { t: self.t0, gap: [0.0, 0.0], edge: true, opens: true };
        match first {
            Some(s) if s.feasible(self.tol) => s,
            Some(s)
                if s.value(2) >= -NEAR_MISS * self.tol
                    && self.problem.earliest_profile_within(tol::EARLIEST_GOAL).is_some() =>
            {
                at_edge
            }
            Some(s) => s,
            None if self.problem.earliest_profile_within(tol::EARLIEST_GOAL).is_some() => at_edge,
            None => at_t0,
        }
    }

    fn push(&mut self, s: Sample) {
        if self.n_extra < self.extra.len() {
            self.extra[self.n_extra] = s;
            self.n_extra += 1;
        }
    }

    /// Crossings in the interval (base[k], base[k+1]), and around an extremum at base[k].
    fn process(&mut self, k: usize) {
        let (problem, tol) = (self.problem, self.tol);
        let (a, b) = (self.base[k], self.base[k + 1]);
        // One end may be -inf (no profile that short); the crossing then bisects.
        let changes = |which: usize| {
            let (fa, fb) = (a.gap[which], b.gap[which]);
            !fa.is_nan() && !fb.is_nan() && (fa >= 0.0) != (fb >= 0.0)
        };
        let changed = [changes(0), changes(1)];
        // A crossing matters when it is an edge of the feasible set: when feasibility differs
        // at the two ends, or when both gaps cross (an island or a short gap in between).
        let edge_between = a.feasible(tol) != b.feasible(tol) || (changed[0] && changed[1]);
        // The first interval's probe, shared by both gaps (each computed when first needed).
        let mut probe =
            Sample { t: a.t + 1e-3 * (b.t - a.t), gap: [Real::NAN; 2], edge: false, opens: false };
        // The halfway probe of an interval ending where the durations with profiles end.
        let mut half: Option<Sample> = None;
        let pushed_before = self.n_extra;
        for which in 0..2 {
            if changed[which] && edge_between {
                self.push(crossing(problem, which, a, b, tol));
            }
            if which == 1 && changed[0] && changed[1] && self.n_extra >= 2 {
                self.narrow_window(a, b);
            }
            // An interval that ends where the durations with any profile end (the sample after
            // `b` has none), with both ends missing the goal on this side, can still hold a
            // window of feasible durations (5 of the 7 problems of a 1e7 run that were longer
            // than Ruckig's and printed: the scan found only the durations after the gap, 1.5
            // to 9 times Ruckig's): one more probe, halfway, and the crossings on both sides of
            // it when it is across, or of the extremum when it is the most extreme of the three.
            let (fa0, fb0) = (a.gap[which], b.gap[which]);
            let b_is_edge = self.n_base > k + 2 && self.base[k + 2].gap[0] == Real::NEG_INFINITY;
            if b_is_edge && fa0.is_finite() && fb0.is_finite() && (fa0 >= 0.0) == (fb0 >= 0.0) {
                let half = *half.get_or_insert_with(|| Sample::at(problem, 0.5 * (a.t + b.t)));
                let fh = half.gap[which];
                let below = fa0 < 0.0;
                let across = fh.is_finite() && (fh >= 0.0) == below;
                let extreme = if below { fh > fa0 && fh > fb0 } else { fh < fa0 && fh < fb0 };
                // Only where the other gap leaves room for a window (as for the extremum test).
                if half.gap[1 - which] >= -tol && (across || extreme) {
                    let mid = if across {
                        Some(half)
                    } else {
                        let ext = extremum(problem, which, [a, half, b], if below { 1.0 } else { -1.0 });
                        ((ext.gap[which] >= 0.0) == below).then_some(ext)
                    };
                    if let Some(mid) = mid {
                        self.push(crossing(problem, which, a, mid, tol));
                        self.push(crossing(problem, which, mid, b, tol));
                        continue;
                    }
                }
            }
            // The extremum test looks at three points (prev, mid, b) with the middle one most
            // extreme. In the first interval there is no point before `a`, so a probe just
            // after t0 stands in as the middle point when it is more extreme than both ends.
            let (prev, mid) = if k == 0 {
                let (f0, f1) = (a.gap[which], b.gap[which]);
                if !(f0.is_finite() && f1.is_finite()) || (f0 >= 0.0) != (f1 >= 0.0) {
                    continue;
                }
                if probe.gap[which].is_nan() {
                    probe.gap[which] = problem.gap(which, probe.t);
                }
                let fq = probe.gap[which];
                if (fq >= 0.0) != (f0 >= 0.0) {
                    // The probe is already across: the gap crosses zero twice in this
                    // interval (a window of feasible durations just after t0, followed by
                    // a gap, when the goal is barely out of reach at t0 itself).
                    probe = probe.completed(problem);
                    if probe.gap[1 - which] >= -tol {
                        self.push(crossing(problem, which, a, probe, tol));
                        self.push(crossing(problem, which, probe, b, tol));
                    }
                    continue;
                }
                let extreme = if f0 < 0.0 { fq > f0 && fq > f1 } else { fq < f0 && fq < f1 };
                if !extreme {
                    continue;
                }
                probe = probe.completed(problem);
                (a, probe)
            } else {
                (self.base[k - 1], a)
            };
            let (fp, fa, fb) = (prev.gap[which], mid.gap[which], b.gap[which]);
            if !(fp.is_finite() && fa.is_finite() && fb.is_finite()) {
                continue;
            }
            // An extremum of this gap between grid points can only open an island or a gap
            // where the other gap is non-negative.
            if mid.gap[1 - which] < -tol {
                continue;
            }
            let sign = if fa >= fp && fa >= fb && fa < 0.0 {
                1.0
            } else if fa <= fp && fa <= fb && fa > 0.0 {
                -1.0
            } else {
                continue;
            };
            let ext = extremum(problem, which, [prev, mid, b], sign);
            if (ext.gap[which] >= 0.0) != (fa >= 0.0) {
                self.push(crossing(problem, which, prev, ext, tol));
                self.push(crossing(problem, which, ext, b, tol));
            }
        }
        if self.n_extra == pushed_before {
            for which in 0..2 {
                self.hidden_window(k, which);
            }
        }
    }

    /// Both gaps cross zero between `a` and `b`, the two crossings just pushed: where neither
    /// is feasible, the window between them can still be narrower than the precision of each
    /// (a reach interval 4e-13 wide moving past the goal at 5 m/s holds it for 1e-13 s).
    /// Its best point is where the goal is in the middle of the reach (the two gaps are
    /// equal): that crossing, when feasible, joins the samples.
    fn narrow_window(&mut self, a: Sample, b: Sample) {
        let (c0, c1) = (self.extra[self.n_extra - 2], self.extra[self.n_extra - 1]);
        if c0.feasible(self.tol) || c1.feasible(self.tol) || c0.opens == c1.opens {
            return;
        }
        let (da, db) = (a.value(BALANCE), b.value(BALANCE));
        if !(da.is_finite() && db.is_finite()) || (da >= 0.0) == (db >= 0.0) {
            return;
        }
        let mid = crossing(self.problem, BALANCE, a, b, 0.0);
        if mid.feasible(self.tol) {
            self.push(Sample { edge: false, ..mid });
        }
    }

    /// Slope of gap `which` just after base sample `i` (cached; NaN where there is no
    /// profile just after it).
    fn slope_after(&mut self, i: usize, which: usize) -> Real {
        if self.slope[which][i].is_nan() {
            let s = self.base[i];
            let t = s.t + self.slope_step;
            self.slope[which][i] = (self.problem.gap(which, t) - s.gap[which]) / (t - s.t);
        }
        self.slope[which][i]
    }

    /// A window of feasible durations strictly inside (base[k], base[k+1]) where gap `which`
    /// misses the goal at both ends and no three samples show its maximum: it rises out of
    /// the first and falls into the second (the goal beyond the lower end of the reach, which
    /// first comes closer, then recedes, then comes closer for good; 3 problems of a 1e7 run
    /// found only the durations after the recession, 1.4 times Ruckig's). The slopes of the
    /// gap at both ends bracket its maximum; a cubic through both ends and their slopes
    /// guesses it, the slope at the guess narrows the bracket, and the first feasible sample
    /// (or the maximum, by parabolic steps) gives the window's edges.
    fn hidden_window(&mut self, k: usize, which: usize) {
        let (problem, tol) = (self.problem, self.tol);
        let (mut a, mut b) = (self.base[k], self.base[k + 1]);
        let (fa, fb) = (a.gap[which], b.gap[which]);
        // (The other gap needs no check: the two add up to the width of the reach, so where
        // this one misses the goal the other is positive.)
        let both_miss = fa.is_finite() && fb.is_finite() && fa < -tol && fb < -tol;
        let resolved = self.slope_step > 0.0 && self.slope_step < 0.25 * (b.t - a.t);
        if !(both_miss && resolved) {
            return;
        }
        // Falling into b first: the cheaper test rejects the usual gap that rises to its
        // crossing.
        let mut sb = self.slope_after(k + 1, which);
        if !(sb < 0.0) {
            return;
        }
        let mut sa = self.slope_after(k, which);
        if !(sa > 0.0) {
            return;
        }
        for _ in 0..8 {
            let w = b.t - a.t;
            let u = hermite_peak(a.gap[which], b.gap[which], sa * w, sb * w).clamp(0.05, 0.95);
            let m = Sample::at(problem, a.t + u * w);
            let fm = m.gap[which];
            if !fm.is_finite() {
                return;
            }
            if m.feasible(tol) {
                self.push_around(a, m, b);
                return;
            }
            if fm >= 0.0 {
                return;
            }
            if fm > a.gap[which] && fm > b.gap[which] {
                let ext = extremum(problem, which, [a, m, b], 1.0);
                if ext.feasible(tol) {
                    self.push_around(a, ext, b);
                }
                return;
            }
            let t = m.t + self.slope_step.min(0.25 * w);
            let sm = (problem.gap(which, t) - fm) / (t - m.t);
            if !sm.is_finite() {
                return;
            }
            if sm > 0.0 {
                (a, sa) = (m, sm);
            } else {
                (b, sb) = (m, sm);
            }
        }
    }

    /// The edges on both sides of a feasible sample `m` between the infeasible samples `a` and
    /// `b`: the crossings of each gap that changes sign on that side.
    fn push_around(&mut self, a: Sample, m: Sample, b: Sample) {
        for which in 0..2 {
            for (l, r) in [(a, m), (m, b)] {
                let (fl, fr) = (l.gap[which], r.gap[which]);
                if !fl.is_nan() && !fr.is_nan() && (fl >= 0.0) != (fr >= 0.0) {
                    self.push(crossing(self.problem, which, l, r, self.tol));
                }
            }
        }
    }

    /// All samples so far, sorted by time, into `out`; returns how many.
    fn sorted(&self, out: &mut [Sample; 7 * SCAN_POINTS + 14]) -> usize {
        let n = self.n_base + self.n_extra;
        out[..self.n_base].copy_from_slice(&self.base[..self.n_base]);
        out[self.n_base..n].copy_from_slice(&self.extra[..self.n_extra]);
        sort_by_time(&mut out[..n]);
        n
    }

    /// The shortest feasible duration among the samples up to `t_final`, if there is one.
    fn first_feasible(&self, t_final: Real) -> Option<Real> {
        let candidate = self.base[..self.n_base].iter().chain(&self.extra[..self.n_extra]);
        if !candidate.clone().any(|p| p.t <= t_final && p.feasible(self.tol)) {
            return None;
        }
        let mut pts = [Sample::default(); 7 * SCAN_POINTS + 14];
        let n = self.sorted(&mut pts);
        let mut prev: Option<Sample> = None;
        for &p in &pts[..n] {
            if p.feasible(self.tol) {
                return Some(match prev {
                    None => p.t,
                    Some(_) if p.edge && p.opens => p.t,
                    Some(q) => refine(self.problem, q.t, p.t, false),
                });
            }
            prev = Some(p);
        }
        None
    }

    /// The whole feasible set from all samples, plus the linear regime past `t_lin`.
    fn finish(&self, slope_lo: Real, slope_hi: Real) -> Option<Feasible> {
        let (problem, tol) = (self.problem, self.tol);
        let mut pts = [Sample::default(); 7 * SCAN_POINTS + 14];
        let n = self.sorted(&mut pts);
        let mut out = Feasible::half_line(Real::NAN);
        let mut open_block = false;
        let enter = |t: Real, out: &mut Feasible, open_block: &mut bool| {
            if out.t_min.is_nan() {
                out.t_min = t;
            } else if *open_block && out.n_blocks < MAX_BLOCKS {
                out.blocks[out.n_blocks].1 = t;
                out.n_blocks += 1;
            }
            *open_block = false;
        };
        let mut prev = pts[0];
        let mut prev_ok = prev.feasible(tol);
        if prev_ok {
            enter(prev.t, &mut out, &mut open_block);
        }
        for &p in &pts[1..n] {
            let ok = p.feasible(tol);
            if ok && !prev_ok {
                let edge = if p.edge && p.opens { p.t } else { refine(problem, prev.t, p.t, false) };
                enter(edge, &mut out, &mut open_block);
            } else if !ok && prev_ok {
                let edge = if prev.edge && !prev.opens { prev.t } else { refine(problem, prev.t, p.t, true) };
                if !out.t_min.is_nan() && out.n_blocks < MAX_BLOCKS {
                    out.blocks[out.n_blocks].0 = edge;
                }
                open_block = true;
            }
            prev = p;
            prev_ok = ok;
        }
        if !prev_ok {
            // The last grid sample is at t_lin when the grid reached it.
            let last = match self.base[..self.n_base].last() {
                Some(s) if s.t == self.t_lin => *s,
                _ => Sample::at(problem, self.t_lin),
            };
            match beyond_linear(problem, &last, slope_lo, slope_hi) {
                Some(t) => enter(t, &mut out, &mut open_block),
                // No duration past the scan is feasible: the last gap never closes.
                None if !out.t_min.is_nan() && open_block && out.n_blocks < MAX_BLOCKS => {
                    out.blocks[out.n_blocks].1 = Real::INFINITY;
                    out.n_blocks += 1;
                }
                None => return None,
            }
        }
        if out.t_min.is_nan() {
            return None;
        }
        Some(out)
    }
}

/// The first feasible duration past `t_lin` (the time of the sample `last`, both gaps
/// computed), where both ends of the reachable interval move linearly (with slopes
/// `slope_lo` <= 0 and `slope_hi` >= 0), for a goal outside the interval at `t_lin`.
fn beyond_linear(problem: &DofProblem, last: &Sample, slope_lo: Real, slope_hi: Real) -> Option<Real> {
    let t_lin = last.t;
    let (h, l) = (last.gap[0], last.gap[1]);
    if !(h.is_finite() && l.is_finite()) {
        return None;
    }
    let mut wait: Real = 0.0;
    if h < 0.0 {
        if !(slope_hi > 0.0) {
            return None;
        }
        wait = wait.max(-h / slope_hi);
    }
    if l < 0.0 {
        if !(slope_lo < 0.0) {
            return None;
        }
        wait = wait.max(l / slope_lo);
    }
    let mut t = t_lin + wait;
    // A goal out of reach in any finite time (a displacement of 1e308 at 1e-300 m/s).
    if !t.is_finite() {
        return None;
    }
    // Step over round-off in the extrapolation, which is otherwise exact.
    let mut step = 1e-15 * (1.0 + t);
    while !problem.feasible(t) {
        let next = t + step;
        if !(next > t && next.is_finite()) {
            return None;
        }
        t = next;
        step *= 4.0;
        if step > 1e-6 * (1.0 + t) {
            return None;
        }
    }
    Some(t)
}

/// The first feasible duration after `t` when `t` is infeasible: marches forward with growing
/// steps, then bisects back to the edge. A fallback for gaps the scan could not see.
pub fn end_of_gap(problem: &DofProblem, t: Real) -> Option<Real> {
    let mut step = 1e-9 * (1.0 + t);
    let mut a = t;
    for _ in 0..200 {
        let b = a + step;
        if problem.feasible(b) {
            return Some(refine(problem, a, b, false));
        }
        a = b;
        step *= 1.5;
    }
    None
}

/// Where in (0, 1) the cubic with values `f0`, `f1` and slopes `d0` > 0, `d1` < 0 (per unit
/// of the interval) at its ends has its maximum: the root of its derivative, a quadratic
/// positive at 0 and negative at 1.
fn hermite_peak(f0: Real, f1: Real, d0: Real, d1: Real) -> Real {
    let qa = 6.0 * (f0 - f1) + 3.0 * (d0 + d1);
    let qb = 6.0 * (f1 - f0) - 4.0 * d0 - 2.0 * d1;
    let qc = d0;
    let root = if qa.abs() <= 1e-12 * (qb.abs() + qc.abs()) {
        -qc / qb
    } else {
        let disc = (qb * qb - 4.0 * qa * qc).max(0.0).sqrt();
        // The root where the derivative falls through zero; written without cancellation.
        let q = -0.5 * (qb + qb.signum() * disc);
        let (r1, r2) = (q / qa, qc / q);
        if r1 > 0.0 && r1 < 1.0 {
            r1
        } else {
            r2
        }
    };
    if root > 0.0 && root < 1.0 {
        root
    } else {
        0.5
    }
}

/// Insertion sort by time: the lists are short and nearly sorted.
fn sort_by_time(pts: &mut [Sample]) {
    for i in 1..pts.len() {
        let mut k = i;
        while k > 0 && pts[k - 1].t > pts[k].t {
            pts.swap(k - 1, k);
            k -= 1;
        }
    }
}

/// The edge between durations with and without any profile, bisected between `a` and `b`
/// (`a_none`: no profile at `a`); returns the sample on the side that has profiles.
fn reach_edge(problem: &DofProblem, mut a: Real, mut b: Real, a_none: bool) -> Sample {
    // The edge in closed form where the acceleration limits make it (see
    // `most_gain_durations`), confirmed by a sample on each side; bisection otherwise (the
    // velocity limits can make edges too).
    let none = |t: Real| problem.gaps(t).0 == Real::NEG_INFINITY;
    let (v0, a0, vf, af, lim) = (problem.v0, problem.a0, problem.vf, problem.af, &problem.lim);
    let most = most_gain_durations(vf - v0, a0, af, lim);
    let least = most_gain_durations(v0 - vf, -a0, -af, &lim.mirrored());
    let (lo, hi) = (a.min(b), a.max(b));
    for e in most.into_iter().chain(least) {
        if !(e > lo && e < hi) {
            continue;
        }
        // Step to the side with profiles, and check the other side has none.
        let (inside, outside) = if a_none == (a < b) { (1.0, -1.0) } else { (-1.0, 1.0) };
        for k in [0.0, 1.0, 16.0] {
            let t = e * (1.0 + inside * k * 4.0 * Real::EPSILON);
            let beyond = e * (1.0 + outside * 1e-9);
            if t > lo && t < hi && !none(t) && beyond > lo && beyond < hi && none(beyond) {
                let at = Sample::at(problem, t);
                // The closed form is exact only to round-off, and where the goal sits at the
                // very edge of the reachable set there (a state sampled on a trajectory that
                // ends in an extremal profile) that round-off can hide a feasible window right
                // before the true edge: on a near miss, bisect for it.
                let tol = problem.goal_tolerance();
                let margin = at.value(2);
                if margin < -tol && margin >= -NEAR_MISS * tol {
                    let (mut with, mut without) = (t, beyond);
                    for _ in 0..60 {
                        let m = 0.5 * (with + without);
                        if !(m != with && m != without) {
                            break;
                        }
                        if none(m) {
                            without = m;
                        } else {
                            with = m;
                        }
                    }
                    let edge = Sample::at(problem, with);
                    if edge.value(2) > margin {
                        return edge;
                    }
                }
                return at;
            }
        }
    }
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if !(m > a.min(b) && m < a.max(b)) {
            break;
        }
        let none = problem.gaps(m).0 == Real::NEG_INFINITY;
        if none == a_none {
            a = m;
        } else {
            b = m;
        }
    }
    // `a` stays on the side that matches `a_none`, `b` on the other.
    Sample::at(problem, if a_none { b } else { a })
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
