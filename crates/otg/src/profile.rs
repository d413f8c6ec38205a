//! One DoF's trajectory: a sequence of constant-jerk segments from a start state.
//!
//! Segments are stored as (duration, jerk) with the state at every knot precomputed, so that
//! sampling is a search over at most [`MAX_SEGMENTS`] end times and one cubic.

use lissom_math::Real;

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
}

/// Advance a state by `t` under constant jerk `j`.
#[inline(always)]
pub fn integrate(t: Real, p: Real, v: Real, a: Real, j: Real) -> (Real, Real, Real) {
    (p + t * (v + t * (a / 2.0 + t * j / 6.0)), v + t * (a + t * j / 2.0), a + t * j)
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
        };
        s.p[0] = p;
        s.v[0] = v;
        s.a[0] = a;
        s
    }

    /// Append a segment. Zero-length segments are dropped. Returns `false` when full or when
    /// `t` is negative or not finite (the caller treats that as "no profile").
    pub fn push(&mut self, t: Real, j: Real) -> bool {
        if !(t >= 0.0 && t.is_finite() && j.is_finite()) {
            return false;
        }
        if t == 0.0 {
            return true;
        }
        if self.n == MAX_SEGMENTS {
            return false;
        }
        let k = self.n;
        let (p, v, a) = integrate(t, self.p[k], self.v[k], self.a[k], j);
        self.duration[k] = t;
        self.jerk[k] = j;
        self.t_end[k] = if k == 0 { t } else { self.t_end[k - 1] + t };
        self.p[k + 1] = p;
        self.v[k + 1] = v;
        self.a[k + 1] = a;
        self.n += 1;
        true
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
        let t0 = if k == 0 { 0.0 } else { self.t_end[k - 1] };
        let (p, v, a) = integrate(t - t0, self.p[k], self.v[k], self.a[k], self.jerk[k]);
        (p, v, a, self.jerk[k])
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
        let mut ev = Real::NEG_INFINITY;
        let mut ea = Real::NEG_INFINITY;
        let mut ej = Real::NEG_INFINITY;
        for k in 0..=self.n {
            ev = ev.max(self.v[k] - vmax).max(vmin - self.v[k]);
            ea = ea.max(self.a[k] - amax).max(amin - self.a[k]);
        }
        for k in 0..self.n {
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
