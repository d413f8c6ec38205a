//! The waypoint side of the `lissom-otg` bindings: reading `Problem.waypoints`, mapping
//! `WaypointError`, and `Planned`, what a Python `Trajectory` holds (a plain trajectory or
//! one through waypoints) with the per-DoF views the `Trajectory` methods need.
use crate::errors::{input_error, invalid_input, PlanningError};
use lissom_otg::{
    PlanError, PositionExtrema, Real, ResultCode, Trajectory, WaypointError, WaypointTrajectory,
    MAX_WAYPOINTS,
};
use numpy::{AllowTypeChange, PyArrayLikeDyn};
use pyo3::prelude::*;

/// `waypoints` as row-major values: shape (k, dofs), k <= MAX_WAYPOINTS; an empty sequence is
/// no waypoints. Values are checked by `validate_waypoints` (with the rest of the problem).
pub fn read_waypoints(py: Python<'_>, obj: &Bound<'_, PyAny>, dofs: usize) -> PyResult<Vec<Real>> {
    let field = "waypoints";
    let array: PyArrayLikeDyn<'_, f64, AllowTypeChange> = obj.extract().map_err(|e| {
        invalid_input(
            py,
            format!("waypoints must be an array of shape (k, {dofs}): {e}"),
            Some(field),
            None,
            None,
        )
    })?;
    let view = array.as_array();
    let shape = view.shape().to_vec();
    if shape == [0] {
        return Ok(Vec::new());
    }
    if shape.len() != 2 || shape[1] != dofs {
        let message =
            format!("waypoints must have shape (k, {dofs}) (one row per waypoint), got shape {shape:?}");
        return Err(invalid_input(py, message, Some(field), None, None));
    }
    if shape[0] > MAX_WAYPOINTS {
        let message =
            format!("waypoints has {} rows; at most {MAX_WAYPOINTS} waypoints are supported", shape[0]);
        return Err(invalid_input(py, message, Some(field), None, Some(shape[0] as f64)));
    }
    Ok(view.iter().copied().collect())
}

/// Map a waypoint planning error: bad input to `InvalidInputError` (naming `waypoints` where
/// the waypoints are at fault), a failed segment to `PlanningError` with its code.
pub fn waypoint_error(py: Python<'_>, e: &WaypointError) -> PyErr {
    let field = Some("waypoints");
    match *e {
        WaypointError::InvalidInput(inner) => input_error(py, &inner),
        WaypointError::NotFinite { index, value, .. } => {
            invalid_input(py, e.to_string(), field, Some(index), Some(value))
        }
        WaypointError::Segment { source: PlanError::InvalidInput(_), .. } => {
            invalid_input(py, e.to_string(), field, None, None)
        }
        WaypointError::Segment { source, .. } => {
            let err = PlanningError::new_err(e.to_string());
            let _ = err.value(py).setattr("code", ResultCode::from(source) as i32);
            err
        }
        _ => invalid_input(py, e.to_string(), field, None, None),
    }
}

/// The result code `plan_batch` reports for a failed plan through waypoints: the failed
/// segment's own code, else invalid input.
pub fn waypoint_code(e: &WaypointError) -> ResultCode {
    match *e {
        WaypointError::Segment { source, .. } => ResultCode::from(source),
        _ => ResultCode::InvalidInput,
    }
}

/// What a Python `Trajectory` holds.
pub enum Planned {
    /// One `plan` result.
    Plain(Box<Trajectory>),
    /// A trajectory through waypoints.
    Waypoints(Box<WaypointTrajectory>),
}

impl Planned {
    pub fn dofs(&self) -> usize {
        match self {
            Planned::Plain(t) => t.dofs(),
            Planned::Waypoints(t) => t.dofs(),
        }
    }

    pub fn duration_s(&self) -> Real {
        match self {
            Planned::Plain(t) => t.duration_s(),
            Planned::Waypoints(t) => t.duration_s(),
        }
    }

    pub fn at(&self, t_s: Real, p: &mut [Real], v: &mut [Real], a: &mut [Real], j: &mut [Real]) {
        match self {
            Planned::Plain(t) => t.at(t_s, p, v, a, j),
            Planned::Waypoints(t) => t.at(t_s, p, v, a, j),
        }
    }

    pub fn position_extrema(&self, dof: usize) -> PositionExtrema {
        match self {
            Planned::Plain(t) => t.position_extrema(dof),
            Planned::Waypoints(t) => t.position_extrema(dof),
        }
    }

    /// Per DoF: its own shortest duration; through waypoints, the sum over the segments (with
    /// the waypoint velocities chosen).
    pub fn independent_min_durations_s(&self) -> Vec<Real> {
        match self {
            Planned::Plain(t) => (0..t.dofs()).map(|i| t.independent_min_duration_s(i)).collect(),
            Planned::Waypoints(t) => (0..t.dofs())
                .map(|j| (0..t.segment_count()).map(|k| t.segment(k).independent_min_duration_s(j)).sum())
                .collect(),
        }
    }

    /// When a plan could not avoid crossing a position limit: the time from which on every
    /// DoF is inside its limits for good (through waypoints: never, such plans are rejected).
    pub fn position_limit_recovery_s(&self) -> Option<Real> {
        match self {
            Planned::Plain(t) => t.position_limit_recovery_s(),
            Planned::Waypoints(_) => None,
        }
    }

    /// Per DoF: when its own profile ends.
    pub fn profile_durations_s(&self) -> Vec<Real> {
        match self {
            Planned::Plain(t) => (0..t.dofs()).map(|i| t.profile(i).duration()).collect(),
            Planned::Waypoints(t) => {
                let last = t.segment_count() - 1;
                (0..t.dofs())
                    .map(|i| t.segment_start_s(last) + t.segment(last).profile(i).duration())
                    .collect()
            }
        }
    }

    /// Constant-jerk pieces of DoF `dof` as (duration, jerk). Through waypoints: the segments'
    /// pieces in order, with a zero-jerk hold where a DoF ended a segment early (at rest).
    pub fn pieces(&self, dof: usize) -> Vec<(Real, Real)> {
        match self {
            Planned::Plain(t) => {
                let p = t.profile(dof);
                (0..p.len()).map(|k| p.segment(k)).collect()
            }
            Planned::Waypoints(t) => {
                let mut out = Vec::new();
                for k in 0..t.segment_count() {
                    let s = t.segment(k);
                    let p = s.profile(dof);
                    out.extend((0..p.len()).map(|i| p.segment(i)));
                    if let Some(hold) = hold_s(t, k, dof) {
                        out.push((hold, 0.0));
                    }
                }
                out
            }
        }
    }

    /// The state (p, v, a) of DoF `dof` at the start of every piece and at the end.
    pub fn knots(&self, dof: usize) -> Vec<(Real, Real, Real)> {
        match self {
            Planned::Plain(t) => {
                let p = t.profile(dof);
                (0..=p.len()).map(|k| p.knot(k)).collect()
            }
            Planned::Waypoints(t) => {
                let mut out = vec![t.segment(0).profile(dof).knot(0)];
                for k in 0..t.segment_count() {
                    let s = t.segment(k);
                    let p = s.profile(dof);
                    out.extend((1..=p.len()).map(|i| p.knot(i)));
                    if hold_s(t, k, dof).is_some() {
                        let (pos, v, a, _) = p.at(s.duration_s());
                        out.push((pos, v, a));
                    }
                }
                out
            }
        }
    }

    /// When each intermediate waypoint is passed [s].
    pub fn waypoint_times_s(&self) -> Vec<Real> {
        match self {
            Planned::Plain(_) => Vec::new(),
            Planned::Waypoints(t) => (0..t.segment_count() - 1).map(|i| t.waypoint_time_s(i)).collect(),
        }
    }

    /// (k, row-major velocities at the waypoints).
    pub fn waypoint_velocities(&self) -> (usize, Vec<Real>) {
        match self {
            Planned::Plain(_) => (0, Vec::new()),
            Planned::Waypoints(t) => {
                let k = t.segment_count() - 1;
                (k, (0..k).flat_map(|i| t.waypoint_velocity(i).to_vec()).collect())
            }
        }
    }
}

/// How long DoF `dof` holds at the end of segment `k` before the next starts (its profile
/// ended early), for every segment but the last.
fn hold_s(t: &WaypointTrajectory, k: usize, dof: usize) -> Option<Real> {
    if k + 1 >= t.segment_count() {
        return None;
    }
    let s = t.segment(k);
    let hold = s.duration_s() - s.profile(dof).duration();
    (hold > 0.0).then_some(hold)
}
