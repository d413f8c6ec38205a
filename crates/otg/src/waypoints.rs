//! Intermediate waypoints: one jerk-limited trajectory from the current state through a list
//! of waypoint positions to the target state, without stopping at the waypoints.
//!
//! **Model.** Segment `k` runs from waypoint `k - 1` (the current state for `k = 0`) to
//! waypoint `k` (the target state for the last segment) and is an ordinary full-state problem
//! solved by [`plan`]: the caller's [`Input`] copied, with the segment's start and end states
//! written in. Every field the caller set (limits, synchronization, discretization, enabled
//! DoFs, and any constraint `plan` learns later) therefore applies to every segment. Each
//! segment starts exactly at the waypoint the previous one ends in, with that segment's end
//! velocity and zero acceleration, so position, velocity and acceleration are continuous at
//! every joint to `plan`'s own final-state precision (1e-9), and the limits hold because they
//! hold on every segment.
//!
//! **Free variables.** The velocity of every DoF at every waypoint (the acceleration there is
//! kept at zero: that keeps every waypoint state a valid target for any velocity inside the
//! limits, so a candidate can never be rejected for its acceleration). The total duration is
//! the sum of the segment durations, and the velocity at waypoint `i` changes only segments
//! `i` and `i + 1`: every candidate costs two plans.
//!
//! **Search** (derivative-free, never accepting a candidate that fails to plan):
//! 1. Rest at every waypoint: the stop-at-every-waypoint trajectory. It always plans, and
//!    every later step only accepts a strictly shorter total, so the result is never longer.
//! 2. A direction per waypoint from the neighbouring waypoints: per DoF, the harmonic mean of
//!    the incoming and outgoing mean velocities of the rest-to-rest segments (zero where the
//!    DoF turns back, the monotone-spline rule), so DoFs that keep their direction pass at a
//!    speed in proportion to how fast they move on both sides.
//! 3. Coordinate search on one speed scale per waypoint (the direction times `s`, `s` from 0
//!    to the largest value inside the velocity limits): a coarse grid, then golden-section
//!    refinement around the best grid point, waypoint after waypoint, for up to
//!    `WaypointSettings::speed_sweeps` sweeps.
//! 4. Optionally (`WaypointSettings::dof_sweeps`), the same line search on every DoF's
//!    velocity at every waypoint separately, within its velocity limits: this leaves the
//!    direction of step 2, which matters when one DoF is limiting on one side of a waypoint
//!    and another on the other.
//!
//! A local search on a nonsmooth function: the result is a good trajectory through the
//! waypoints, not a proven optimum. Its duration lies between the straight trajectory
//! without waypoints (a lower bound: every trajectory through the waypoints is a candidate
//! for it) and the stop-at-every-waypoint trajectory.
//!
//! **Synchronization.** `Time`, `TimeIfNecessary` and `Phase` apply as given to every
//! segment (`Phase` straightens rest-to-rest segments and falls back to `Time` elsewhere, as
//! in `plan`). A waypoint is a configuration every DoF must reach at the same time, so with
//! `None` the segments ending at a waypoint are planned with `TimeIfNecessary` (a DoF at rest
//! there may arrive early and wait; a moving one must arrive with the others); the last
//! segment uses `None`. When a DoF at rest at a waypoint is the slowest of its segment,
//! `TimeIfNecessary` would let the moving DoFs arrive before it, so that segment is planned
//! with `Time`.
//!
//! **Other options.** A disabled DoF keeps its current acceleration through every segment
//! (its waypoint entries are ignored). `minimum_duration_s` bounds the whole trajectory: if
//! the search ends shorter, the last segment is planned again with the remaining minimum.
//! `Discrete` durations make every segment, and so the total, a whole number of cycles.
//!
//! Nothing here allocates: the result has the fixed capacity [`MAX_WAYPOINTS`] and the
//! search works in fixed-size arrays on the stack.

use crate::calculator::plan;
use crate::input::{ControlInterface, Input, Synchronization, MAX_DOFS};
use crate::trajectory::{PositionExtrema, Trajectory};
use crate::validate::{validate, InputError, PlanError};
use lissom_math::Real;

/// Largest number of intermediate waypoints (the current and target states not counted).
pub const MAX_WAYPOINTS: usize = 16;

/// Largest number of segments of a [`WaypointTrajectory`].
pub const MAX_WAYPOINT_SEGMENTS: usize = MAX_WAYPOINTS + 1;

/// Grid points of the coarse scan of each line search (endpoints included).
const GRID: usize = 7;
/// Golden-section steps after the grid: the bracket shrinks to 0.618^12 = 0.3 % of two grid
/// cells, finer than the durations' sensitivity is worth.
const GOLDEN_STEPS: usize = 12;
/// A candidate must shorten the total by more than this fraction to be accepted, so that
/// round-off in the durations cannot make the search wander.
const IMPROVEMENT: Real = 1e-12;

/// Why [`plan_waypoints`] did not produce a trajectory.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum WaypointError {
    /// The problem itself is invalid.
    #[error("invalid input: {0}")]
    InvalidInput(#[from] InputError),
    /// The waypoint slice is not a whole number of rows of `dofs` values.
    #[error("waypoints has {len} values, not a whole number of waypoints of {dofs} DoFs")]
    Length {
        /// Values given.
        len: usize,
        /// DoFs per waypoint.
        dofs: usize,
    },
    /// More waypoints than the fixed capacity.
    #[error("waypoints has {count} waypoints; at most {max} are supported", max = MAX_WAYPOINTS)]
    TooMany {
        /// Waypoints given.
        count: usize,
    },
    /// A waypoint coordinate is NaN or infinite.
    #[error("waypoints[{index}][{dof}] = {value} is not finite")]
    NotFinite {
        /// Waypoint index.
        index: usize,
        /// DoF index.
        dof: usize,
        /// The value.
        value: Real,
    },
    /// Waypoints are positions; the velocity interface has no position to pass through.
    #[error("waypoints need control_interface = position")]
    VelocityInterface,
    /// Even the stop-at-every-waypoint segment `segment` could not be planned.
    #[error("segment {segment}: {source}")]
    Segment {
        /// Segment index (0 starts at the current state).
        segment: usize,
        /// Why `plan` failed.
        source: PlanError,
    },
}

/// How hard [`plan_waypoints`] searches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WaypointSettings {
    /// Sweeps of the per-waypoint speed search (0 keeps the stop at every waypoint).
    pub speed_sweeps: usize,
    /// Sweeps of the per-DoF velocity search after it (0 skips it).
    pub dof_sweeps: usize,
    /// A sweep that shortens the total by less than this fraction ends its stage.
    pub tolerance: Real,
}

impl Default for WaypointSettings {
    /// Three speed sweeps and one per-DoF sweep.
    fn default() -> Self {
        Self { speed_sweeps: 3, dof_sweeps: 1, tolerance: 1e-4 }
    }
}

/// A trajectory through waypoints: consecutive [`Trajectory`] segments, segment `k` starting
/// at `segment_start_s(k)`. Plain data of fixed size (about 300 kB: box it to keep it off a
/// small stack).
#[derive(Clone, Debug, PartialEq)]
pub struct WaypointTrajectory {
    dofs: usize,
    count: usize,
    segments: [Trajectory; MAX_WAYPOINT_SEGMENTS],
    start_s: [Real; MAX_WAYPOINT_SEGMENTS + 1],
    waypoint_velocity: [[Real; MAX_DOFS]; MAX_WAYPOINTS],
    plans: usize,
}

impl Default for WaypointTrajectory {
    fn default() -> Self {
        Self::new()
    }
}

impl WaypointTrajectory {
    /// An empty trajectory, to be filled by [`plan_waypoints`].
    pub fn new() -> Self {
        Self {
            dofs: 0,
            count: 0,
            segments: [Trajectory::new(); MAX_WAYPOINT_SEGMENTS],
            start_s: [0.0; MAX_WAYPOINT_SEGMENTS + 1],
            waypoint_velocity: [[0.0; MAX_DOFS]; MAX_WAYPOINTS],
            plans: 0,
        }
    }

    /// Number of DoFs.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Total duration [s].
    pub fn duration_s(&self) -> Real {
        self.start_s[self.count]
    }

    /// Number of segments (waypoints + 1).
    pub fn segment_count(&self) -> usize {
        self.count
    }

    /// Segment `k` (its own time starts at 0).
    pub fn segment(&self, k: usize) -> &Trajectory {
        &self.segments[k.min(MAX_WAYPOINT_SEGMENTS - 1)]
    }

    /// When segment `k` starts [s]; `k = segment_count()` gives the duration.
    pub fn segment_start_s(&self, k: usize) -> Real {
        self.start_s[k.min(self.count)]
    }

    /// When waypoint `i` is passed [s] (the end of segment `i`).
    pub fn waypoint_time_s(&self, i: usize) -> Real {
        self.segment_start_s(i + 1)
    }

    /// The velocity with which waypoint `i` is passed (first `dofs` entries).
    pub fn waypoint_velocity(&self, i: usize) -> &[Real] {
        &self.waypoint_velocity[i.min(MAX_WAYPOINTS - 1)][..self.dofs]
    }

    /// How many single-segment plans the search made (its cost).
    pub fn plans(&self) -> usize {
        self.plans
    }

    /// The segment in force at `t_s` and the time since its start. Before 0 the first
    /// segment's start, after the end the last segment's continuation (as [`Trajectory::at`]).
    fn locate(&self, t_s: Real) -> (usize, Real) {
        let mut k = 0;
        while k + 1 < self.count && self.start_s[k + 1] <= t_s {
            k += 1;
        }
        (k, t_s - self.start_s[k])
    }

    /// State at time `t_s` written into the first `dofs` entries of each slice. Before 0 the
    /// start is held; after the end each DoF keeps its final acceleration.
    pub fn at(
        &self,
        t_s: Real,
        position: &mut [Real],
        velocity: &mut [Real],
        acceleration: &mut [Real],
        jerk: &mut [Real],
    ) {
        let (k, local) = self.locate(t_s);
        self.segments[k].at(local, position, velocity, acceleration, jerk);
    }

    /// Position extrema of DoF `dof` over `[0, duration]`, with times from the start.
    pub fn position_extrema(&self, dof: usize) -> PositionExtrema {
        let mut out = self.segments[0].position_extrema(dof);
        for k in 1..self.count {
            let e = self.segments[k].position_extrema(dof);
            let t0 = self.start_s[k];
            if e.min < out.min {
                out.min = e.min;
                out.t_min_s = t0 + e.t_min_s;
            }
            if e.max > out.max {
                out.max = e.max;
                out.t_max_s = t0 + e.t_max_s;
            }
        }
        out
    }
}

/// Check the waypoints of `input`'s problem: row-major, `input.dofs` values each.
pub fn validate_waypoints(input: &Input, waypoints: &[Real]) -> Result<(), WaypointError> {
    validate(input)?;
    let dofs = input.dofs;
    if !waypoints.len().is_multiple_of(dofs) {
        return Err(WaypointError::Length { len: waypoints.len(), dofs });
    }
    let count = waypoints.len() / dofs;
    if count > MAX_WAYPOINTS {
        return Err(WaypointError::TooMany { count });
    }
    if count > 0 && input.control_interface == ControlInterface::Velocity {
        return Err(WaypointError::VelocityInterface);
    }
    for (k, &value) in waypoints.iter().enumerate() {
        let (index, dof) = (k / dofs, k % dofs);
        if input.enabled[dof] && !value.is_finite() {
            return Err(WaypointError::NotFinite { index, dof, value });
        }
    }
    Ok(())
}

/// Plan a trajectory from `input`'s current state through `waypoints` (row-major, `dofs`
/// values each, at most [`MAX_WAYPOINTS`]) to its target state, with default settings.
///
/// See the module documentation for the method. On error `trajectory` is left in an
/// unspecified but valid state.
pub fn plan_waypoints(
    input: &Input,
    waypoints: &[Real],
    trajectory: &mut WaypointTrajectory,
) -> Result<(), WaypointError> {
    plan_waypoints_with(input, waypoints, &WaypointSettings::default(), trajectory)
}

/// [`plan_waypoints`] with explicit search settings.
pub fn plan_waypoints_with(
    input: &Input,
    waypoints: &[Real],
    settings: &WaypointSettings,
    trajectory: &mut WaypointTrajectory,
) -> Result<(), WaypointError> {
    validate_waypoints(input, waypoints)?;
    let mut search = Search::new(input, waypoints);
    search.rest()?;
    if search.m > 0 {
        search.guess_and_scale(settings);
        search.per_dof(settings);
    }
    search.assemble(trajectory)
}

/// The search state: waypoint velocities and the segment durations they give.
struct Search<'a> {
    input: &'a Input,
    waypoints: &'a [Real],
    /// Interior waypoints.
    m: usize,
    velocity: [[Real; MAX_DOFS]; MAX_WAYPOINTS],
    segment_s: [Real; MAX_WAYPOINT_SEGMENTS],
    scratch: Trajectory,
    plans: usize,
}

impl<'a> Search<'a> {
    fn new(input: &'a Input, waypoints: &'a [Real]) -> Self {
        Self {
            input,
            waypoints,
            m: waypoints.len() / input.dofs,
            velocity: [[0.0; MAX_DOFS]; MAX_WAYPOINTS],
            segment_s: [0.0; MAX_WAYPOINT_SEGMENTS],
            scratch: Trajectory::new(),
            plans: 0,
        }
    }

    fn waypoint(&self, i: usize) -> &[Real] {
        let n = self.input.dofs;
        &self.waypoints[i * n..(i + 1) * n]
    }

    /// The problem of segment `k`, starting with velocity `v_from` at waypoint `k - 1` and
    /// ending with `v_to` at waypoint `k` (the current and target states at the ends).
    fn segment_input(&self, k: usize, v_from: &[Real; MAX_DOFS], v_to: &[Real; MAX_DOFS]) -> Input {
        let n = self.input.dofs;
        let mut s = *self.input;
        s.minimum_duration_s = None;
        // A disabled DoF keeps the caller's (finite) values here; `assemble` carries its state.
        let enabled = |j: &usize| self.input.enabled[*j];
        if k > 0 {
            for j in (0..n).filter(enabled) {
                s.current_position[j] = self.waypoint(k - 1)[j];
                s.current_velocity[j] = v_from[j];
                s.current_acceleration[j] = 0.0;
            }
        }
        if k < self.m {
            for j in (0..n).filter(enabled) {
                s.target_position[j] = self.waypoint(k)[j];
                s.target_velocity[j] = v_to[j];
                s.target_acceleration[j] = 0.0;
            }
            if s.synchronization == Synchronization::None {
                s.synchronization = Synchronization::TimeIfNecessary;
            }
        }
        s
    }

    /// Velocity at the start of segment `k` (ignored for `k = 0`).
    fn v_into(&self, k: usize) -> [Real; MAX_DOFS] {
        if k == 0 {
            [0.0; MAX_DOFS]
        } else {
            self.velocity[k - 1]
        }
    }

    /// Velocity at the end of segment `k` (ignored for the last).
    fn v_out(&self, k: usize) -> [Real; MAX_DOFS] {
        if k < self.m {
            self.velocity[k]
        } else {
            [0.0; MAX_DOFS]
        }
    }

    /// Duration of segment `k` with these end velocities, or `None` if it does not plan.
    fn duration(&mut self, k: usize, v_from: &[Real; MAX_DOFS], v_to: &[Real; MAX_DOFS]) -> Option<Real> {
        let s = self.segment_input(k, v_from, v_to);
        let interior = k < self.m;
        plan_segment(&s, interior, &mut self.scratch, &mut self.plans)
            .ok()
            .map(|()| self.scratch.duration_s())
    }

    /// Segments `i` and `i + 1` with velocity `u` at waypoint `i`: their durations, or `None`.
    fn around(&mut self, i: usize, u: &[Real; MAX_DOFS]) -> Option<(Real, Real)> {
        let (before, after) = (self.v_into(i), self.v_out(i + 1));
        let t_in = self.duration(i, &before, u)?;
        let t_out = self.duration(i + 1, u, &after)?;
        Some((t_in, t_out))
    }

    /// Step 1: rest at every waypoint.
    fn rest(&mut self) -> Result<(), WaypointError> {
        let zero = [0.0; MAX_DOFS];
        for k in 0..=self.m {
            let s = self.segment_input(k, &zero, &zero);
            plan_segment(&s, k < self.m, &mut self.scratch, &mut self.plans)
                .map_err(|source| WaypointError::Segment { segment: k, source })?;
            self.segment_s[k] = self.scratch.duration_s();
        }
        Ok(())
    }

    /// Velocity limits of DoF `j`.
    fn vlim(&self, j: usize) -> (Real, Real) {
        (self.input.vmin(j), self.input.max_velocity[j])
    }

    /// Steps 2 and 3: the direction guess, then the per-waypoint speed search.
    fn guess_and_scale(&mut self, settings: &WaypointSettings) {
        let n = self.input.dofs;
        let mut direction = [[0.0; MAX_DOFS]; MAX_WAYPOINTS];
        for i in 0..self.m {
            let here = self.waypoint(i);
            for j in 0..n {
                if !self.input.enabled[j] {
                    continue;
                }
                let prev = if i == 0 { self.input.current_position[j] } else { self.waypoint(i - 1)[j] };
                let next =
                    if i + 1 == self.m { self.input.target_position[j] } else { self.waypoint(i + 1)[j] };
                // Mean velocities of the rest-to-rest segments on both sides.
                let s_in = (here[j] - prev) / self.segment_s[i].max(Real::MIN_POSITIVE);
                let s_out = (next - here[j]) / self.segment_s[i + 1].max(Real::MIN_POSITIVE);
                if s_in * s_out > 0.0 {
                    direction[i][j] = 2.0 * s_in * s_out / (s_in + s_out);
                }
            }
        }
        for _ in 0..settings.speed_sweeps {
            let before = self.total();
            for i in 0..self.m {
                let g = direction[i];
                // The largest scale keeping every DoF inside its velocity limits.
                let mut s_max = Real::INFINITY;
                for j in 0..n {
                    let (lo, hi) = self.vlim(j);
                    if g[j] > 0.0 {
                        s_max = s_max.min(hi / g[j]);
                    } else if g[j] < 0.0 {
                        s_max = s_max.min(lo / g[j]);
                    }
                }
                if !(s_max.is_finite() && s_max > 0.0) {
                    continue;
                }
                // The current velocity as a scale of g (0 after the rest start; otherwise the
                // value this search set, exactly a multiple of g).
                let current = scale_of(&self.velocity[i], &g, n);
                let (mut lo, mut hi) = ([0.0; MAX_DOFS], [0.0; MAX_DOFS]);
                for j in 0..n {
                    (lo[j], hi[j]) = self.vlim(j);
                }
                let make = |s: Real| {
                    let mut u = [0.0; MAX_DOFS];
                    for j in 0..n {
                        u[j] = (s * g[j]).clamp(lo[j], hi[j]);
                    }
                    u
                };
                self.line_search(i, make, 0.0, s_max, current);
            }
            if before - self.total() <= settings.tolerance * before {
                break;
            }
        }
    }

    /// Step 4: every DoF's velocity at every waypoint on its own.
    fn per_dof(&mut self, settings: &WaypointSettings) {
        let n = self.input.dofs;
        for _ in 0..settings.dof_sweeps {
            let before = self.total();
            for i in 0..self.m {
                for j in 0..n {
                    if !self.input.enabled[j] {
                        continue;
                    }
                    let (lo, hi) = self.vlim(j);
                    let base = self.velocity[i];
                    let make = |x: Real| {
                        let mut u = base;
                        u[j] = x.clamp(lo, hi);
                        u
                    };
                    self.line_search(i, make, lo, hi, base[j]);
                }
            }
            if before - self.total() <= settings.tolerance * before {
                break;
            }
        }
    }

    fn total(&self) -> Real {
        self.segment_s[..=self.m].iter().sum()
    }

    /// Minimize the duration of segments `i` and `i + 1` over the velocity `make(x)` at
    /// waypoint `i`, `x` in `[lo, hi]`, starting from `x_now` (the velocity in force): a grid,
    /// then golden section around its best point. Adopts the best candidate that plans and is
    /// shorter than the velocity in force.
    fn line_search(
        &mut self,
        i: usize,
        make: impl Fn(Real) -> [Real; MAX_DOFS],
        lo: Real,
        hi: Real,
        x_now: Real,
    ) {
        let f_now = self.segment_s[i] + self.segment_s[i + 1];
        let mut best = (x_now, f_now, self.segment_s[i], self.segment_s[i + 1]);
        let eval = |s: &mut Self, x: Real, best: &mut (Real, Real, Real, Real)| -> Real {
            match s.around(i, &make(x)) {
                Some((a, b)) => {
                    if a + b < best.1 {
                        *best = (x, a + b, a, b);
                    }
                    a + b
                }
                None => Real::INFINITY,
            }
        };
        let cell = (hi - lo) / (GRID - 1) as Real;
        for g in 0..GRID {
            let x = if g + 1 == GRID { hi } else { lo + cell * g as Real };
            eval(self, x, &mut best);
        }
        // Golden section on the bracket of the best point so far.
        const INV_PHI: Real = 0.618_033_988_749_894_9;
        let (mut a, mut b) = ((best.0 - cell).max(lo), (best.0 + cell).min(hi));
        let mut c = b - INV_PHI * (b - a);
        let mut d = a + INV_PHI * (b - a);
        let mut fc = eval(self, c, &mut best);
        let mut fd = eval(self, d, &mut best);
        for _ in 0..GOLDEN_STEPS {
            if fc <= fd {
                b = d;
                d = c;
                fd = fc;
                c = b - INV_PHI * (b - a);
                fc = eval(self, c, &mut best);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + INV_PHI * (b - a);
                fd = eval(self, d, &mut best);
            }
        }
        if best.1 < f_now * (1.0 - IMPROVEMENT) {
            self.velocity[i] = make(best.0);
            self.segment_s[i] = best.2;
            self.segment_s[i + 1] = best.3;
        }
    }

    /// Plan the chosen segments into `out`, carrying disabled DoFs' states across joints.
    fn assemble(&mut self, out: &mut WaypointTrajectory) -> Result<(), WaypointError> {
        let n = self.input.dofs;
        out.dofs = n;
        out.count = self.m + 1;
        out.start_s[0] = 0.0;
        for k in 0..=self.m {
            let mut s = self.segment_input(k, &self.v_into(k), &self.v_out(k));
            if k > 0 {
                let prev = &out.segments[k - 1];
                let mut state = [[0.0; MAX_DOFS]; 4];
                let [p, v, a, jerk] = &mut state;
                prev.at(prev.duration_s(), p, v, a, jerk);
                for j in (0..n).filter(|&j| !self.input.enabled[j]) {
                    s.current_position[j] = p[j];
                    s.current_velocity[j] = v[j];
                    s.current_acceleration[j] = a[j];
                }
            }
            if k == self.m {
                if let Some(min_s) = self.input.minimum_duration_s {
                    let remaining = min_s - out.start_s[k];
                    if remaining > 0.0 {
                        s.minimum_duration_s = Some(remaining);
                    }
                }
            }
            plan_segment(&s, k < self.m, &mut out.segments[k], &mut self.plans)
                .map_err(|source| WaypointError::Segment { segment: k, source })?;
            out.start_s[k + 1] = out.start_s[k] + out.segments[k].duration_s();
            if k < self.m {
                out.waypoint_velocity[k] = self.velocity[k];
            }
        }
        out.plans = self.plans;
        Ok(())
    }
}

/// Plan one segment. A segment ending at a waypoint must bring every DoF that moves there
/// to it at the segment's end; `TimeIfNecessary` lets DoFs at rest there take longer than
/// the synchronized ones, so when a DoF at rest is the slowest the segment is planned again
/// with `Time`.
fn plan_segment(s: &Input, interior: bool, out: &mut Trajectory, plans: &mut usize) -> Result<(), PlanError> {
    *plans += 1;
    plan(s, out)?;
    if interior && s.synchronization == Synchronization::TimeIfNecessary {
        let end_s = out.duration_s();
        let early = (0..s.dofs).any(|j| {
            s.enabled[j] && s.target_velocity[j] != 0.0 && out.profile(j).duration() < end_s * (1.0 - 1e-12)
        });
        if early {
            let mut timed = *s;
            timed.synchronization = Synchronization::Time;
            *plans += 1;
            plan(&timed, out)?;
        }
    }
    Ok(())
}

/// `x` as a multiple of `g` (the component of largest magnitude decides; 0 when `g` is 0).
fn scale_of(x: &[Real; MAX_DOFS], g: &[Real; MAX_DOFS], n: usize) -> Real {
    let mut k = 0;
    for j in 0..n {
        if g[j].abs() > g[k].abs() {
            k = j;
        }
    }
    if g[k] == 0.0 {
        0.0
    } else {
        x[k] / g[k]
    }
}
