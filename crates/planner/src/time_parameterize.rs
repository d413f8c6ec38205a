//! Turning a joint-space path into one jerk-limited trajectory through its waypoints.
//!
//! Each path segment becomes one lissom-otg trajectory from the state at its first waypoint
//! to the state at its last, with zero acceleration at every waypoint, so position, velocity
//! and acceleration are continuous where segments meet (jerk may jump, as in any
//! jerk-limited profile).
//!
//! * [`WaypointTiming::StopAtEach`]: rest at every waypoint; with phase synchronization a
//!   rest-to-rest segment moves on the straight joint-space line, exactly the segment the
//!   planner proved clear. Always valid, but slow.
//! * [`WaypointTiming::PassThrough`]: every interior waypoint is passed with a velocity along
//!   the bisector of the incoming and outgoing directions (in joint coordinates scaled by the
//!   speed limits), shrunk by the cosine of the turn (zero for turns of 90 degrees or more)
//!   and by what each joint can stop from over the shorter neighbouring segment
//!   (`sqrt(a_max * length)`). Such a segment bends away from the straight line, so each one
//!   is checked with the swept trajectory check and against the joint limits; a segment that
//!   fails gets a stop at both of its waypoints and is planned again. In the worst case this
//!   ends at `StopAtEach`. The same is done with the waypoint velocities that
//!   `lissom_otg::plan_waypoints` searches for (paths of at most `MAX_WAYPOINTS` interior
//!   waypoints), and the shorter of the two checked trajectories is returned.

use lissom_collision::{sweep_arm_trajectory, Arm, Scene, SweepConfig};
use lissom_kinematics::MAX_DOFS;
use lissom_math::Real;
use lissom_otg::{
    plan, plan_waypoints, Input, Synchronization, Trajectory, WaypointTrajectory as OtgWaypointTrajectory,
    MAX_WAYPOINTS,
};

use crate::error::TimingError;
use crate::path::JointPath;
use crate::trajectory::WaypointTrajectory;

/// How waypoints are passed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaypointTiming {
    /// Rest at every waypoint.
    StopAtEach,
    /// Pass interior waypoints with a velocity along the path where it is proven safe.
    PassThrough,
}

/// Settings of [`time_parameterize`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingConfig {
    /// Stop at every waypoint or pass through.
    pub timing: WaypointTiming,
    /// Fraction of the arm's velocity limits to use, in (0, 1]; accelerations scale with its
    /// square and jerks with its cube, so the whole motion is the same shape, slower.
    pub speed_scale: Real,
    /// Margins a pass-through segment must keep (use the planner's).
    pub clearance: SweepConfig,
    /// Sampling step of the swept check of pass-through segments [s].
    pub check_step_s: Real,
}

impl TimingConfig {
    /// Pass-through at full speed, checked every 50 ms with these margins.
    pub fn pass_through(clearance: SweepConfig) -> Self {
        Self { timing: WaypointTiming::PassThrough, speed_scale: 1.0, clearance, check_step_s: 0.05 }
    }
}

/// A trajectory through every waypoint of `path`, at rest at both ends.
///
/// # Errors
/// [`TimingError`] for an empty path, a path of the wrong joint count, a bad speed scale, a
/// generator failure, or a rest-to-rest segment that is not clear (a path not planned
/// for these margins).
pub fn time_parameterize(
    arm: &Arm,
    scene: &Scene,
    path: &JointPath,
    config: &TimingConfig,
) -> Result<WaypointTrajectory, TimingError> {
    let dofs = arm.dofs();
    if path.is_empty() {
        return Err(TimingError::EmptyPath);
    }
    if path.dofs() != dofs {
        return Err(TimingError::WrongDofs { expected: dofs, actual: path.dofs() });
    }
    let s = config.speed_scale;
    if !(s.is_finite() && s > 0.0 && s <= 1.0) {
        return Err(TimingError::SpeedScale { value: s });
    }
    let limits = Limits::of(arm, s);
    let n = path.len();
    let mut velocities = vec![0.0; n * dofs];
    if config.timing == WaypointTiming::StopAtEach {
        return realize(arm, scene, path, &limits, config, velocities);
    }
    for i in 1..n.saturating_sub(1) {
        waypoint_velocity(path, i, &limits, &mut velocities[i * dofs..(i + 1) * dofs]);
    }
    let heuristic = realize(arm, scene, path, &limits, config, velocities)?;
    // The velocities `lissom_otg::plan_waypoints` searches for give shorter segments, but they
    // may bend further from the checked straight lines: both go through the same checks and
    // the shorter result is kept.
    match optimized_velocities(path, &limits) {
        Some(v) => {
            let optimized = realize(arm, scene, path, &limits, config, v)?;
            Ok(if optimized.duration_s() < heuristic.duration_s() { optimized } else { heuristic })
        }
        None => Ok(heuristic),
    }
}

/// Plan every segment with these waypoint velocities; a pass-through segment that fails its
/// checks gets a stop at both of its waypoints, and the segments are planned again.
fn realize(
    arm: &Arm,
    scene: &Scene,
    path: &JointPath,
    limits: &Limits,
    config: &TimingConfig,
    mut velocities: Vec<Real>,
) -> Result<WaypointTrajectory, TimingError> {
    let dofs = limits.dofs;
    let n = path.len();
    // Each failure stops the trajectory at one or two more waypoints, so this ends within
    // `n` rounds (at worst in the all-stop trajectory, which is always accepted).
    loop {
        let mut segments = Vec::with_capacity(n.saturating_sub(1));
        let mut failed = None;
        for k in 0..n.saturating_sub(1) {
            let v0 = &velocities[k * dofs..(k + 1) * dofs];
            let v1 = &velocities[(k + 1) * dofs..(k + 2) * dofs];
            let rest_to_rest = v0.iter().chain(v1).all(|&v| v == 0.0);
            let segment = plan_segment(path.waypoint(k), v0, path.waypoint(k + 1), v1, limits, rest_to_rest)
                .map_err(|source| TimingError::Otg { segment: k, source })?;
            if !rest_to_rest && !segment_is_acceptable(arm, scene, &segment, limits, config)? {
                failed = Some(k);
                break;
            }
            segments.push(segment);
        }
        match failed {
            Some(k) => {
                velocities[k * dofs..(k + 2) * dofs].fill(0.0);
            }
            None => {
                let mut times = vec![0.0];
                for segment in &segments {
                    times.push(times[times.len() - 1] + segment.duration_s());
                }
                return Ok(WaypointTrajectory {
                    dofs,
                    segments,
                    waypoint_times_s: times,
                    waypoint_velocities: velocities,
                });
            }
        }
    }
}

/// Waypoint velocities (row-major, zero at both ends) from `lissom_otg::plan_waypoints` on
/// the whole path at these limits, or `None` when the path has no interior waypoint, more
/// than `MAX_WAYPOINTS`, or the search fails.
fn optimized_velocities(path: &JointPath, limits: &Limits) -> Option<Vec<Real>> {
    let (dofs, n) = (limits.dofs, path.len());
    if n < 3 || n - 2 > MAX_WAYPOINTS {
        return None;
    }
    let mut input = Input::new(dofs);
    input.current_position[..dofs].copy_from_slice(path.waypoint(0));
    input.target_position[..dofs].copy_from_slice(path.waypoint(n - 1));
    input.max_velocity[..dofs].copy_from_slice(&limits.velocity[..dofs]);
    input.max_acceleration[..dofs].copy_from_slice(&limits.acceleration[..dofs]);
    input.max_jerk[..dofs].copy_from_slice(&limits.jerk[..dofs]);
    let interior = &path.as_slice()[dofs..(n - 1) * dofs];
    let mut found = Box::new(OtgWaypointTrajectory::new());
    plan_waypoints(&input, interior, &mut found).ok()?;
    let mut velocities = vec![0.0; n * dofs];
    for i in 1..n - 1 {
        velocities[i * dofs..(i + 1) * dofs].copy_from_slice(found.waypoint_velocity(i - 1));
    }
    Some(velocities)
}

/// The arm's limits scaled by the speed factor.
struct Limits {
    dofs: usize,
    position_min: [Real; MAX_DOFS],
    position_max: [Real; MAX_DOFS],
    velocity: [Real; MAX_DOFS],
    acceleration: [Real; MAX_DOFS],
    jerk: [Real; MAX_DOFS],
}

impl Limits {
    fn of(arm: &Arm, s: Real) -> Self {
        let mut l = Self {
            dofs: arm.dofs(),
            position_min: [0.0; MAX_DOFS],
            position_max: [0.0; MAX_DOFS],
            velocity: [0.0; MAX_DOFS],
            acceleration: [0.0; MAX_DOFS],
            jerk: [0.0; MAX_DOFS],
        };
        for (j, joint) in arm.model().joints().iter().enumerate() {
            l.position_min[j] = joint.limits.position_min_rad;
            l.position_max[j] = joint.limits.position_max_rad;
            l.velocity[j] = joint.limits.velocity_max_rad_s * s;
            l.acceleration[j] = joint.limits.acceleration_max_rad_s2 * s * s;
            l.jerk[j] = joint.limits.jerk_max_rad_s3 * s * s * s;
        }
        l
    }
}

/// The pass-through velocity at interior waypoint `i` (see the module docs).
fn waypoint_velocity(path: &JointPath, i: usize, limits: &Limits, out: &mut [Real]) {
    let dofs = limits.dofs;
    let (prev, here, next) = (path.waypoint(i - 1), path.waypoint(i), path.waypoint(i + 1));
    // Directions in joint coordinates scaled by the speed limits, so that "along the path"
    // means the same in time for every joint.
    let mut e_in = [0.0; MAX_DOFS];
    let mut e_out = [0.0; MAX_DOFS];
    for j in 0..dofs {
        e_in[j] = (here[j] - prev[j]) / limits.velocity[j];
        e_out[j] = (next[j] - here[j]) / limits.velocity[j];
    }
    let norm = |v: &[Real]| v.iter().map(|x| x * x).sum::<Real>().sqrt();
    let (n_in, n_out) = (norm(&e_in[..dofs]), norm(&e_out[..dofs]));
    if n_in == 0.0 || n_out == 0.0 {
        out.fill(0.0);
        return;
    }
    let mut u = [0.0; MAX_DOFS];
    let mut cos_turn = 0.0;
    for j in 0..dofs {
        cos_turn += e_in[j] / n_in * e_out[j] / n_out;
        u[j] = e_in[j] / n_in + e_out[j] / n_out;
    }
    let n_u = norm(&u[..dofs]);
    if cos_turn <= 0.0 || n_u == 0.0 {
        out.fill(0.0);
        return;
    }
    // The largest multiple of u (in scaled coordinates) within every joint's speed limit and
    // stoppable over the shorter neighbouring segment.
    let mut speed = Real::INFINITY;
    for j in 0..dofs {
        let uj = (u[j] / n_u).abs();
        if uj == 0.0 {
            continue;
        }
        let shorter = (here[j] - prev[j]).abs().min((next[j] - here[j]).abs());
        let stoppable = (limits.acceleration[j] * shorter).sqrt() / limits.velocity[j];
        speed = speed.min(1.0 / uj).min(stoppable / uj);
    }
    let speed = cos_turn * speed;
    for j in 0..dofs {
        out[j] = speed * u[j] / n_u * limits.velocity[j];
    }
}

fn plan_segment(
    from: &[Real],
    v_from: &[Real],
    to: &[Real],
    v_to: &[Real],
    limits: &Limits,
    rest_to_rest: bool,
) -> Result<Trajectory, lissom_otg::PlanError> {
    let dofs = limits.dofs;
    let mut input = Input::new(dofs);
    input.current_position[..dofs].copy_from_slice(from);
    input.current_velocity[..dofs].copy_from_slice(v_from);
    input.target_position[..dofs].copy_from_slice(to);
    input.target_velocity[..dofs].copy_from_slice(v_to);
    input.max_velocity[..dofs].copy_from_slice(&limits.velocity[..dofs]);
    input.max_acceleration[..dofs].copy_from_slice(&limits.acceleration[..dofs]);
    input.max_jerk[..dofs].copy_from_slice(&limits.jerk[..dofs]);
    // Rest to rest, phase synchronization keeps the motion on the straight segment the
    // planner checked; otherwise time synchronization (the ends are not collinear).
    input.synchronization = if rest_to_rest { Synchronization::Phase } else { Synchronization::Time };
    let mut trajectory = Trajectory::new();
    plan(&input, &mut trajectory)?;
    Ok(trajectory)
}

/// A pass-through segment stays within the position limits and is proven clear.
fn segment_is_acceptable(
    arm: &Arm,
    scene: &Scene,
    segment: &Trajectory,
    limits: &Limits,
    config: &TimingConfig,
) -> Result<bool, TimingError> {
    for j in 0..limits.dofs {
        let extrema = segment.position_extrema(j);
        if extrema.min < limits.position_min[j] || extrema.max > limits.position_max[j] {
            return Ok(false);
        }
    }
    let mut still = config.clearance;
    // The planner held the person still; so does this check.
    still.human_speed_m_s = 0.0;
    let mut jerk = [0.0; MAX_DOFS];
    let mut velocity = [0.0; MAX_DOFS];
    let mut acceleration = [0.0; MAX_DOFS];
    let sample = |t: Real, q: &mut [Real]| segment.at(t, q, &mut velocity, &mut acceleration, &mut jerk);
    let report =
        sweep_arm_trajectory(arm, scene, sample, 0.0, segment.duration_s(), config.check_step_s, &still)?;
    Ok(report.is_clear())
}
