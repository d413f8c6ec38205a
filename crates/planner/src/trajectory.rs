//! A trajectory through waypoints: one jerk-limited lissom-otg segment per path segment,
//! joined where position, velocity and acceleration agree.

use lissom_kinematics::MAX_DOFS;
use lissom_math::Real;
use lissom_otg::Trajectory;

/// Consecutive OTG segments, segment `k` from waypoint `k` to `k + 1`.
#[derive(Debug, Clone, PartialEq)]
pub struct WaypointTrajectory {
    pub(crate) dofs: usize,
    pub(crate) segments: Vec<Trajectory>,
    /// Time at which each waypoint is passed [s] (`segments.len() + 1` entries).
    pub(crate) waypoint_times_s: Vec<Real>,
    /// Velocity at each waypoint, row-major [rad/s].
    pub(crate) waypoint_velocities: Vec<Real>,
}

impl WaypointTrajectory {
    /// Joints.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Total duration [s].
    pub fn duration_s(&self) -> Real {
        self.waypoint_times_s.last().copied().unwrap_or(0.0)
    }

    /// The time each waypoint is passed [s], from 0 to the duration.
    pub fn waypoint_times_s(&self) -> &[Real] {
        &self.waypoint_times_s
    }

    /// The velocity with which waypoint `i` is passed [rad/s] (zero where the trajectory
    /// stops, always at the first and last waypoints).
    pub fn waypoint_velocity(&self, i: usize) -> &[Real] {
        &self.waypoint_velocities[i * self.dofs..(i + 1) * self.dofs]
    }

    /// Number of waypoints where the trajectory comes to rest (the ends included).
    pub fn stops(&self) -> usize {
        (0..self.waypoint_times_s.len())
            .filter(|&i| self.waypoint_velocity(i).iter().all(|&v| v == 0.0))
            .count()
    }

    /// The segments, in order.
    pub fn segments(&self) -> &[Trajectory] {
        &self.segments
    }

    /// Position, velocity and acceleration at `t_s` (first `dofs` entries of each slice).
    /// Before 0 the start is held, after the end the goal.
    pub fn at(&self, t_s: Real, position: &mut [Real], velocity: &mut [Real], acceleration: &mut [Real]) {
        let mut jerk = [0.0; MAX_DOFS];
        let k = self
            .waypoint_times_s
            .partition_point(|&t| t <= t_s)
            .saturating_sub(1)
            .min(self.segments.len().saturating_sub(1));
        if let (Some(segment), Some(&t0)) = (self.segments.get(k), self.waypoint_times_s.get(k)) {
            let local = (t_s - t0).clamp(0.0, segment.duration_s());
            segment.at(local, position, velocity, acceleration, &mut jerk);
        }
    }
}
