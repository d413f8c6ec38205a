//! One DoF's problem after the brake: what it must achieve and how far it can reach.

use crate::shape::Shape;
use crate::step1::farthest;
use crate::velocity::{append_velocity_change, most_velocity_gain, velocity_change_time, Limits};
use lissom_math::Real;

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
    /// What must be hit exactly: the displacement, or the velocity change.
    #[inline]
    pub fn goal(&self) -> Real {
        if self.velocity_interface {
            self.vf - self.v0
        } else {
            self.pd
        }
    }

    /// Tolerance on the goal within which a duration counts as feasible.
    #[inline]
    pub fn goal_tolerance(&self) -> Real {
        1e-12 * (1.0 + self.goal().abs())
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
            return Some(Reach {
                lo,
                lo_shape,
                hi,
                hi_shape,
            });
        }
        let (hi, hi_shape) = farthest(t, self.v0, self.a0, self.vf, self.af, &self.lim)?;
        let (lo_neg, lo_shape) = farthest(t, -self.v0, -self.a0, -self.vf, -self.af, &mirror)?;
        Some(Reach {
            lo: -lo_neg,
            lo_shape: lo_shape.scaled(-1.0),
            hi,
            hi_shape,
        })
    }

    /// Signed margin by which the goal lies inside the reachable interval at `t`
    /// (negative: outside; `-inf`: no profile of that duration).
    pub fn margin(&self, t: Real) -> Real {
        match self.reach(t) {
            Some(r) => (r.hi - self.goal()).min(self.goal() - r.lo),
            None => Real::NEG_INFINITY,
        }
    }

    /// Whether a profile of exactly duration `t` exists.
    #[inline]
    pub fn feasible(&self, t: Real) -> bool {
        self.margin(t) >= -self.goal_tolerance()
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
        let cruise_time = |lim: &Limits, v0: Real, a0: Real, vf: Real, af: Real| {
            let mut s = Shape::new();
            let ok = append_velocity_change(&mut s, v0, a0, lim.vmax, 0.0, lim)
                && append_velocity_change(&mut s, lim.vmax, 0.0, vf, af, lim);
            if ok {
                s.duration()
            } else {
                Real::INFINITY
            }
        };
        let up = cruise_time(l, self.v0, self.a0, self.vf, self.af);
        let down = cruise_time(&l.mirrored(), -self.v0, -self.a0, -self.vf, -self.af);
        (up.max(down), l.vmin, l.vmax)
    }
}
