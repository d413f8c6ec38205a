//! One DoF's trajectory: a sequence of constant-jerk segments from a start state.
//!
//! Segments are stored as (duration, jerk) with the state at every knot precomputed, so that
//! sampling is a search over at most [`MAX_SEGMENTS`] end times and one cubic.

use lissom_math::{tol, Real};

/// Segment capacity of one profile: brake (up to 5) plus a blended main profile (up to 13).
pub const MAX_SEGMENTS: usize = 20;

/// A piecewise-cubic 1-DoF trajectory. After its last segment it continues with constant
/// acceleration (so a velocity target keeps its velocity, and p, v, a stay continuous).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    n: usize,
    duration: [Real; MAX_SEGMENTS],
    jerk: [Real; MAX_SEGMENTS],
    /// End time of each segment, from the profile start.
    t_end: [Real; MAX_SEGMENTS],
    p: [Real; MAX_SEGMENTS + 1],
    v: [Real; MAX_SEGMENTS + 1],
    a: [Real; MAX_SEGMENTS + 1],
    /// Largest |acceleration| (or acceleration change of one piece) so far: the scale of the
    /// round-off in the knot accelerations.
    a_scale: Real,
}

/// Advance a state by `t` under constant jerk `j`.
#[inline(always)]
pub fn integrate(t: Real, p: Real, v: Real, a: Real, j: Real) -> (Real, Real, Real) {
    (p + t * (v + t * (a / 2.0 + t * j / 6.0)), v + t * (a + t * j / 2.0), a + t * j)
}

/// The acceleration `a` at a knot, with round-off of an intended zero removed (see
/// [`tol::KNOT_SNAP`]). `scale` is the largest acceleration the profile has had so far, or
/// added in this piece: blended pieces can carry jerks like 1e-12 that are themselves the
/// round-off of `j - j`, so the size of the piece alone is no measure of its round-off.
#[inline(always)]
pub fn snap_zero(a: Real, scale: Real) -> Real {
    if a.abs() <= tol::KNOT_SNAP * scale {
        0.0
    } else {
        a
    }
}

impl Profile {
    /// An empty profile that holds `(p, v, a)` with constant acceleration.
    pub fn start(p: Real, v: Real, a: Real) -> Self {
        let mut s = Self {
            n: 0,
            duration: [0.0; MAX_SEGMENTS],
            jerk: [0.0; MAX_SEGMENTS],
            t_end: [0.0; MAX_SEGMENTS],
            p: [0.0; MAX_SEGMENTS + 1],
            v: [0.0; MAX_SEGMENTS + 1],
            a: [0.0; MAX_SEGMENTS + 1],
            a_scale: 0.0,
        };
        s.p[0] = p;
        s.v[0] = v;
        s.a[0] = a;
        s
    }

    /// Append a segment. Zero-length segments are dropped. Returns `false` when full or when
    /// `t` is negative or not finite (the caller treats that as "no profile").
    #[inline]
    pub fn push(&mut self, t: Real, j: Real) -> bool {
        match self.admit(t, j) {
            Some(true) => {
                let k = self.n;
                let (p, v, a) = integrate(t, self.p[k], self.v[k], self.a[k], j);
                let a = snap_zero(a, self.a_scale.max(self.a[k].abs()).max((t * j).abs()));
                self.record(t, j, None, (p, v, a));
                true
            }
            admitted => admitted.is_some(),
        }
    }

    /// Append a segment whose end state was computed elsewhere (more precisely than
    /// [`integrate`] would): the knot stores `(p, v, a)` as given. Same rules as
    /// [`Profile::push`]. `t_end` is the segment's end time from the profile start (`None`:
    /// the previous end plus `t`), so that a segment split in parts can keep its end time bit
    /// for bit.
    #[inline]
    pub(crate) fn push_with_end(
        &mut self,
        t: Real,
        j: Real,
        t_end: Option<Real>,
        end: (Real, Real, Real),
    ) -> bool {
        match self.admit(t, j) {
            Some(true) => {
                self.record(t, j, t_end, end);
                true
            }
            admitted => admitted.is_some(),
        }
    }

    /// Whether a segment can be appended: `Some(true)` yes, `Some(false)` it is dropped as
    /// zero-length, `None` refused (negative or non-finite, or the profile is full).
    #[inline(always)]
    fn admit(&self, t: Real, j: Real) -> Option<bool> {
        if !(t >= 0.0 && t.is_finite() && j.is_finite()) || (t > 0.0 && self.n == MAX_SEGMENTS) {
            return None;
        }
        Some(t > 0.0)
    }

    /// Store segment `n` with its end knot.
    #[inline(always)]
    fn record(&mut self, t: Real, j: Real, t_end: Option<Real>, end: (Real, Real, Real)) {
        let k = self.n;
        self.duration[k] = t;
        self.jerk[k] = j;
        self.t_end[k] = t_end.unwrap_or(if k == 0 { t } else { self.t_end[k - 1] + t });
        (self.p[k + 1], self.v[k + 1], self.a[k + 1]) = end;
        self.a_scale = self.a_scale.max(self.a[k].abs()).max((t * j).abs());
        self.n += 1;
    }

    /// Drop the segments from index `n` on: the profile then ends in knot `n`.
    pub(crate) fn truncate(&mut self, n: usize) {
        self.n = self.n.min(n);
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` when the profile has no segment (it holds its start state).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Total duration [s].
    pub fn duration(&self) -> Real {
        if self.n == 0 {
            0.0
        } else {
            self.t_end[self.n - 1]
        }
    }

    /// Segment `k` as (duration, jerk).
    pub fn segment(&self, k: usize) -> (Real, Real) {
        (self.duration[k], self.jerk[k])
    }

    /// State at the start of segment `k` (k = len() is the final state).
    pub fn knot(&self, k: usize) -> (Real, Real, Real) {
        (self.p[k], self.v[k], self.a[k])
    }

    /// Final state (p, v, a).
    pub fn end(&self) -> (Real, Real, Real) {
        self.knot(self.n)
    }

    /// Position, velocity, acceleration and jerk at time `t` from the profile start.
    /// Before 0 the start state is held; after the end the acceleration is kept constant.
    pub fn at(&self, t: Real) -> (Real, Real, Real, Real) {
        if !(t > 0.0) {
            return (self.p[0], self.v[0], self.a[0], if self.n > 0 { self.jerk[0] } else { 0.0 });
        }
        // Linear search: profiles have few segments and this is branch-predictable.
        let mut k = 0;
        while k < self.n && self.t_end[k] < t {
            k += 1;
        }
        if k == self.n {
            let dt = t - self.duration();
            let (p, v, a) = integrate(dt, self.p[k], self.v[k], self.a[k], 0.0);
            return (p, v, a, 0.0);
        }
        if t == self.t_end[k] {
            // On a knot the stored state is exact to its last bit (`polish.rs` makes the end
            // knot hit the target); integrating the whole segment again would add its
            // round-off (a duration rounded to the ulp of a long end time, times the speed).
            // Segments shorter than the ulp of their end time (slivers of 1e-13 s that
            // finish a ramp at 1e4 s) end at the same time: the state is after the last.
            let jerk = self.jerk[k];
            while k + 1 < self.n && self.t_end[k + 1] == t {
                k += 1;
            }
            return (self.p[k + 1], self.v[k + 1], self.a[k + 1], jerk);
        }
        let t0 = if k == 0 { 0.0 } else { self.t_end[k - 1] };
        let (p, v, a) = integrate(t - t0, self.p[k], self.v[k], self.a[k], self.jerk[k]);
        (p, v, a, self.jerk[k])
    }

    /// End time of segment `k`, from the profile start.
    pub fn end_time(&self, k: usize) -> Real {
        self.t_end[k]
    }

    /// Largest excess of velocity, acceleration and jerk over their limits along the whole
    /// profile (knots and interior velocity extrema), as (velocity, acceleration, jerk);
    /// each is <= 0 when the limit holds.
    pub fn limit_excess(
        &self,
        vmin: Real,
        vmax: Real,
        amin: Real,
        amax: Real,
        jmax: Real,
    ) -> (Real, Real, Real) {
        self.limit_excess_from(0, vmin, vmax, amin, amax, jmax)
    }

    /// [`Profile::limit_excess`] over the segments from `first` on (from knot `first`).
    pub fn limit_excess_from(
        &self,
        first: usize,
        vmin: Real,
        vmax: Real,
        amin: Real,
        amax: Real,
        jmax: Real,
    ) -> (Real, Real, Real) {
        let mut ev = Real::NEG_INFINITY;
        let mut ea = Real::NEG_INFINITY;
        let mut ej = Real::NEG_INFINITY;
        for k in first.min(self.n)..=self.n {
            ev = ev.max(self.v[k] - vmax).max(vmin - self.v[k]);
            ea = ea.max(self.a[k] - amax).max(amin - self.a[k]);
        }
        for k in first.min(self.n)..self.n {
            ej = ej.max(self.jerk[k].abs() - jmax);
            let (a, j) = (self.a[k], self.jerk[k]);
            // Velocity extremum inside the segment where a crosses zero.
            if j != 0.0 {
                let tz = -a / j;
                if tz > 0.0 && tz < self.duration[k] {
                    let v = self.v[k] + tz * (a + tz * j / 2.0);
                    ev = ev.max(v - vmax).max(vmin - v);
                }
            }
        }
        (ev, ea, ej)
    }

    /// Position extrema over `[0, duration]`: (min, time of min, max, time of max).
    pub fn position_extrema(&self) -> (Real, Real, Real, Real) {
        let (mut lo, mut t_lo, mut hi, mut t_hi) = (self.p[0], 0.0, self.p[0], 0.0);
        let mut consider = |p: Real, t: Real| {
            if p < lo {
                lo = p;
                t_lo = t;
            }
            if p > hi {
                hi = p;
                t_hi = t;
            }
        };
        for k in 0..self.n {
            let t0 = if k == 0 { 0.0 } else { self.t_end[k - 1] };
            consider(self.p[k + 1], self.t_end[k]);
            // Interior zeros of v(t) = v + a t + j t^2 / 2, in the cancellation-free form
            // (q = -(a + sign(a) sqrt(a^2 - 2 j v)), roots q / j and 2 v / q), which stays
            // accurate when j is tiny next to a (blended profiles have such pieces).
            let (v, a, j) = (self.v[k], self.a[k], self.jerk[k]);
            let mut roots = [Real::NAN; 2];
            if j == 0.0 {
                if a != 0.0 {
                    roots[0] = -v / a;
                }
            } else {
                let disc = a * a - 2.0 * j * v;
                if disc >= 0.0 {
                    let sign = if a >= 0.0 { 1.0 } else { -1.0 };
                    let q = -(a + sign * disc.sqrt());
                    if q != 0.0 {
                        roots = [q / j, 2.0 * v / q];
                    }
                }
            }
            for tz in roots {
                if tz > 0.0 && tz < self.duration[k] {
                    let (p, _, _) = integrate(tz, self.p[k], v, a, j);
                    consider(p, t0 + tz);
                }
            }
        }
        (lo, t_lo, hi, t_hi)
    }
}
