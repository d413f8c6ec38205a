//! The one place for tolerances.
//!
//! The OTG states its precision as: final position, velocity and acceleration within
//! [`FINAL_STATE`] (absolute) of the target, and velocity, acceleration and jerk limits held
//! within [`LIMIT`] at every sampling time once a DoF is inside them.

use crate::Real;

/// Final-state precision the OTG guarantees (per DoF, for p, v and a): absolute while the
/// DoF's position stays within [`POSITION_RANGE`], relative to the largest position it passes
/// beyond (a trajectory through 1e7 carries knots with an ulp of 2e-9). Ruckig accepts 1e-8 on
/// position; we polish to a tighter bound (`lissom-otg`'s `polish.rs`).
pub const FINAL_STATE: Real = 1e-9;

/// Positions up to which [`FINAL_STATE`] is absolute.
pub const POSITION_RANGE: Real = 1e3;

/// How far a sampled velocity, acceleration or jerk may exceed its limit (round-off only).
pub const LIMIT: Real = 1e-12;

/// Relative slack used when a limit is checked on values of size `scale`.
#[inline]
pub fn limit_slack(scale: Real) -> Real {
    LIMIT * (1.0 + scale.abs())
}

/// Relative size, against the terms it was summed from, below which an acceleration computed
/// at a knot is round-off of an intended zero and is stored as exactly zero. A cruise after a
/// ramp to zero acceleration can last thousands of seconds; a residue of one ulp of the ramp's
/// acceleration (1e-13 at 1e3) integrated over 700 s moves the position by 3e-8, far past
/// [`FINAL_STATE`], while snapping it changes the state by less than its own round-off.
pub const KNOT_SNAP: Real = 8.0 * Real::EPSILON;

/// Relative distance from an edge of a DoF's feasible durations within which the
/// synchronization checks the goal tolerance directly instead of trusting the edge, which is
/// found to round-off only (see `lissom-otg`'s `calculator.rs`, `within_round_off`).
pub const SYNC_SLACK: Real = 1e-9;

/// How far below the common duration (relative, at least 1 s) the synchronization looks for
/// the end of a blocked DoF's window of feasible durations (`lissom-otg`'s `calculator.rs`,
/// `common_window_end`). A DoF whose remaining profile is extremal touches the goal
/// tangentially, so its set of durations feasible within the goal tolerance reaches below
/// the analyzed minimum by up to the square root of that tolerance (measured: 2e-9 s at
/// 0.19 s); every duration found there is checked feasible for every DoF directly.
pub const SYNC_WINDOW: Real = 1e-7;

/// How far (relative to the duration, at least 1 s) a synchronized DoF's end may differ from
/// the common duration when no profile of exactly that duration exists for it and its
/// feasible set ends or starts that close by: round-off of the set's edge.
pub const SYNC_END: Real = 5e-13;

/// How far (relative to the duration, at least 1 s) a synchronized DoF may end from the
/// common duration when that lies outside its feasible set but within this of its edge, and
/// every other DoF is feasible there or as close (`lissom-otg`'s `calculator.rs`,
/// `ends_near`): near the end of a trajectory replanned every cycle several DoFs' remaining
/// profiles are extremal, each one's window of durations is narrower than 1e-12 s, and their
/// edges, each found to round-off, scatter by up to 1e-11 s (measured).
pub const SYNC_NEAR: Real = 1e-10;

/// The most a DoF's end state may move by ending up to [`SYNC_NEAR`] early (its target
/// velocity and acceleration times the difference, before the polish takes it out): a quarter
/// of [`FINAL_STATE`] (of 400 problems replanned every cycle, `bench/otg_replan_every_cycle.py`,
/// 54 left their plan with 1e-10, 46 with this).
pub const SYNC_NEAR_STATE: Real = 2.5e-10;

/// Relative distance (to `1 + |v0| + |v1| + |direct gain|`) within which a velocity change is
/// taken to be exactly the direct acceleration ramp (`lissom-otg`'s `velocity.rs`): round-off
/// of a state sampled on a trajectory, including that trajectory's own end-state error (its
/// polish stops below 1e-11), well inside [`FINAL_STATE`].
pub const RAMP_EDGE: Real = 1e-11;

/// Goal tolerances within which the fastest velocity change counts as reaching the goal at a
/// DoF's earliest duration where that is an isolated point of profile existence (`lissom-otg`'s
/// `DofProblem::earliest_profile_within`): the drift of a state replanned every cycle, whose
/// profile on its limits keeps the end error the polish cannot take out (of 400 problems
/// replanned every cycle, `bench/otg_replan_every_cycle.py`, 59 left their plan with 16, 53
/// with 64); at most a quarter of [`FINAL_STATE`] either way.
pub const EARLIEST_GOAL: Real = 64.0;

/// Relative precision in time to which an edge of a DoF's feasible durations is located
/// (`lissom-otg`'s `block.rs`, `crossing`): a gap within the goal tolerance is not enough
/// where it changes slowly with the duration (tiny motions), since durations are compared
/// with Ruckig's to 1e-9.
pub const EDGE_TIME: Real = 1e-11;

/// Segment durations below this are treated as zero-length (seconds).
pub const TIME_EPS: Real = 1e-15;

/// Longest trajectory the OTG plans (seconds). Past this the 1e-9 precision cannot be
/// promised in f64 for positions of order 1e3.
pub const MAX_DURATION_S: Real = 1e5;
