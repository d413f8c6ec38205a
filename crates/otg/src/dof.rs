//! One DoF's problem after the brake: what it must achieve and how far it can reach.

use crate::shape::{Shape, BLEND_CAP};
use crate::step1::Reacher;
use crate::velocity::{append_velocity_change, most_velocity_gain, velocity_change_time, Limits};
use lissom_math::{tol, Real};

/// The quantity a DoF must hit at the end: displacement (position interface) or velocity
/// change (velocity interface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofProblem {
    /// Velocity at the start of the main profile.
    pub v0: Real,
    /// Acceleration at the start of the main profile.
    pub a0: Real,
    /// Target velocity.
    pub vf: Real,
    /// Target acceleration.
    pub af: Real,
    /// Displacement to travel (position interface).
    pub pd: Real,
    /// Limits.
    pub lim: Limits,
    /// `true` for the velocity interface (position free).
    pub velocity_interface: bool,
    /// Size of the absolute positions (or velocities) the goal was computed from, for the
    /// round-off allowed on it.
    pub goal_scale: Real,
    /// Farthest reach forward.
    up: Reacher,
    /// Farthest reach backward (the mirrored problem).
    down: Reacher,
    /// The mirrored problem is the problem itself (rest to rest under symmetric limits): the
    /// backward reach is the forward one negated, so one evaluation gives both ends.
    pub symmetric: bool,
}

/// The few numbers a [`DofProblem`] is built from: what a trajectory keeps to answer questions
/// about a DoF after planning without holding the (much larger) precomputed problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DofSpec {
    v0: Real,
    a0: Real,
    vf: Real,
    af: Real,
    pd: Real,
    lim: Limits,
    velocity_interface: bool,
    goal_scale: Real,
}

impl DofSpec {
    /// The problem again, as planning built it.
    pub fn problem(&self) -> DofProblem {
        let mut p =
            DofProblem::new(self.v0, self.a0, self.vf, self.af, self.pd, self.lim, self.velocity_interface);
        p.goal_scale = self.goal_scale;
        p
    }
}

/// The interval of reachable outcomes at one duration, with the two extreme shapes.
pub struct Reach {
    /// Smallest outcome.
    pub lo: Real,
    /// Its shape.
    pub lo_shape: Shape,
    /// Largest outcome.
    pub hi: Real,
    /// Its shape.
    pub hi_shape: Shape,
}

impl DofProblem {
    /// The problem from `(v0, a0)` to `(vf, af)` with displacement `pd` (ignored by the
    /// velocity interface).
    pub fn new(
        v0: Real,
        a0: Real,
        vf: Real,
        af: Real,
        pd: Real,
        lim: Limits,
        velocity_interface: bool,
    ) -> Self {
        let up = Reacher::new(v0, a0, vf, af, &lim);
        let symmetric =
            !velocity_interface && v0 == 0.0 && a0 == 0.0 && vf == 0.0 && af == 0.0 && lim.mirrored() == lim;
        let down = if symmetric { up } else { Reacher::new(-v0, -a0, -vf, -af, &lim.mirrored()) };
        let goal_scale = 1.0 + if velocity_interface { v0.abs() + vf.abs() } else { pd.abs() };
        Self { v0, a0, vf, af, pd, lim, velocity_interface, goal_scale, up, down, symmetric }
    }

    /// What the problem was built from (see [`DofSpec`]).
    pub fn spec(&self) -> DofSpec {
        DofSpec {
            v0: self.v0,
            a0: self.a0,
            vf: self.vf,
            af: self.af,
            pd: self.pd,
            lim: self.lim,
            velocity_interface: self.velocity_interface,
            goal_scale: self.goal_scale,
        }
    }

    /// A cheap guess of the shortest duration, for deciding which DoF to analyze first: the
    /// duration at which the goal would be reached if the cruise at the velocity limit
    /// (exact past [`DofProblem::linear_from`]) extended below it. Not a bound either way.
    pub fn duration_guess(&self) -> Real {
        if self.velocity_interface {
            return self.earliest();
        }
        self.up.cruise_line_at(self.pd).max(self.down.cruise_line_at(-self.pd))
    }

    /// What must be hit exactly: the displacement, or the velocity change.
    #[inline]
    pub fn goal(&self) -> Real {
        if self.velocity_interface {
            self.vf - self.v0
        } else {
            self.pd
        }
    }

    /// The same problem, with the goal known to carry the round-off of absolute values of
    /// size `scale` (positions of 1e3 carry about 1e-13 each).
    pub fn with_goal_scale(mut self, scale: Real) -> Self {
        self.goal_scale = self.goal_scale.max(1.0 + scale.abs());
        self
    }

    /// Tolerance on the goal within which a duration counts as feasible: a few hundred units
    /// of round-off of the values the goal came from. A state sampled from a trajectory carries
    /// that much, and the end state then misses by at most this (1e-9 at positions of 1e3).
    #[inline]
    pub fn goal_tolerance(&self) -> Real {
        1e-12 * self.goal_scale
    }

    /// Reachable interval of the outcome at duration `t`, or `None` if `t` is too short for
    /// the end velocity and acceleration.
    pub fn reach(&self, t: Real) -> Option<Reach> {
        let mirror = self.lim.mirrored();
        if self.velocity_interface {
            let hi_shape = most_velocity_gain(t, self.a0, self.af, &self.lim)?;
            let lo_shape = most_velocity_gain(t, -self.a0, -self.af, &mirror)?.scaled(-1.0);
            let hi = hi_shape.run(self.v0, self.a0).v - self.v0;
            let lo = lo_shape.run(self.v0, self.a0).v - self.v0;
            return Some(Reach { lo, lo_shape, hi, hi_shape });
        }
        let (hi, hi_shape) = self.up.farthest(t)?;
        let (lo_neg, lo_shape) = self.down.farthest(t)?;
        Some(Reach { lo: -lo_neg, lo_shape: lo_shape.scaled(-1.0), hi, hi_shape })
    }

    /// The upper end of the reachable outcomes at `t` (position interface), its shape written
    /// into `shape`.
    pub fn hi_into(&self, t: Real, shape: &mut Shape) -> Option<Real> {
        self.up.farthest_into(t, shape)
    }

    /// The lower end of the reachable outcomes at `t` (position interface), its shape written
    /// into `shape`.
    pub fn lo_into(&self, t: Real, shape: &mut Shape) -> Option<Real> {
        let lo_neg = self.down.farthest_into(t, shape)?;
        *shape = shape.scaled(-1.0);
        Some(-lo_neg)
    }

    /// How far each end of the reachable interval at `t` lies beyond the goal:
    /// `(hi - goal, goal - lo)`, both >= 0 when `t` is feasible; `-inf` when no profile of
    /// that duration exists.
    pub fn gaps(&self, t: Real) -> (Real, Real) {
        const NONE: (Real, Real) = (Real::NEG_INFINITY, Real::NEG_INFINITY);
        let goal = self.goal();
        if self.velocity_interface {
            return match self.reach(t) {
                Some(r) => (r.hi - goal, goal - r.lo),
                None => NONE,
            };
        }
        if self.symmetric {
            return self.up.farthest_value(t).map_or(NONE, |hi| (hi - goal, goal + hi));
        }
        match (self.up.farthest_value(t), self.down.farthest_value(t)) {
            (Some(hi), Some(lo_neg)) => (hi - goal, goal + lo_neg),
            _ => NONE,
        }
    }

    /// One of [`DofProblem::gaps`]: 0 for `hi - goal`, 1 for `goal - lo`; only that end is
    /// computed.
    pub fn gap(&self, which: usize, t: Real) -> Real {
        if self.velocity_interface {
            let (h, l) = self.gaps(t);
            return if which == 0 { h } else { l };
        }
        let goal = self.goal();
        if which == 0 {
            self.up.farthest_value(t).map_or(Real::NEG_INFINITY, |hi| hi - goal)
        } else {
            self.down.farthest_value(t).map_or(Real::NEG_INFINITY, |lo_neg| goal + lo_neg)
        }
    }

    /// Signed margin by which the goal lies inside the reachable interval at `t`
    /// (negative: outside; `-inf`: no profile of that duration).
    pub fn margin(&self, t: Real) -> Real {
        let (h, l) = self.gaps(t);
        h.min(l)
    }

    /// Whether a profile of exactly duration `t` exists.
    #[inline]
    pub fn feasible(&self, t: Real) -> bool {
        self.margin(t) >= -self.goal_tolerance()
    }

    /// The profile of the earliest duration, built directly: the fastest velocity change,
    /// when its displacement hits the goal within `goal_tolerances` of the goal tolerance (at
    /// most a quarter of [`tol::FINAL_STATE`]; position interface). Where that duration is an
    /// isolated point of profile existence, round-off can lose the reach there altogether,
    /// and this is the only way to find the profile. There a state replanned every cycle
    /// drifts from its trajectory by the end-state error of each plan (round-off the polish
    /// leaves, or cannot take out of a profile on its limits): a miss of a few tolerances is
    /// that drift.
    pub fn earliest_profile_within(&self, goal_tolerances: Real) -> Option<Shape<BLEND_CAP>> {
        if self.velocity_interface {
            return None;
        }
        let mut shape = Shape::<BLEND_CAP>::new();
        let found = append_velocity_change(&mut shape, self.v0, self.a0, self.vf, self.af, &self.lim);
        let run = shape.run(self.v0, self.a0);
        let slack = (goal_tolerances * self.goal_tolerance()).min(0.25 * tol::FINAL_STATE);
        (found && (run.p - self.goal()).abs() <= slack).then_some(shape)
    }

    /// Shortest duration that reaches the end velocity and acceleration at all.
    pub fn earliest(&self) -> Real {
        velocity_change_time(self.v0, self.a0, self.vf, self.af, &self.lim)
    }

    /// A duration from which on the reachable interval grows linearly in both directions,
    /// with the slopes (lower, upper) of its ends.
    pub fn linear_from(&self) -> (Real, Real, Real) {
        let l = &self.lim;
        if self.velocity_interface {
            let j = l.jerk;
            let t_up = (2.0 * l.amax - self.a0 - self.af) / j;
            let t_down = (self.a0 + self.af - 2.0 * l.amin) / j;
            return (t_up.max(t_down).max(0.0), l.amin, l.amax);
        }
        let up = self.up.cruise_from();
        let down = self.down.cruise_from();
        (up.max(down), l.vmin, l.vmax)
    }
}
