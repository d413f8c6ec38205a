//! A main trajectory in joint space: consecutive jerk-limited pieces, each a
//! [`lissom_otg::Trajectory`] that starts where the previous one ends.
//!
//! Planners produce it (through waypoints, [`JointTrajectory::through_waypoints`], or from
//! pieces they planned themselves, [`JointTrajectory::from_pieces`]); the controller samples
//! it every cycle and checks a new one against the joint limits before switching to it.

use lissom_math::Real;
use lissom_otg::{plan, Input, PlanError, Synchronization, Trajectory};

use crate::config::{JointLimitSet, MAX_JOINTS};

/// Largest number of pieces of one main trajectory.
pub const MAX_PIECES: usize = 32;

/// Position, velocity and acceleration of every joint.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// Positions [rad].
    pub q: [Real; MAX_JOINTS],
    /// Velocities [rad/s].
    pub qd: [Real; MAX_JOINTS],
    /// Accelerations [rad/s^2].
    pub qdd: [Real; MAX_JOINTS],
}

impl JointState {
    /// All zero.
    pub fn zero() -> Self {
        Self { q: [0.0; MAX_JOINTS], qd: [0.0; MAX_JOINTS], qdd: [0.0; MAX_JOINTS] }
    }

    /// At rest at `q`.
    pub fn at_rest(q: &[Real]) -> Self {
        let mut s = Self::zero();
        let n = q.len().min(MAX_JOINTS);
        s.q[..n].copy_from_slice(&q[..n]);
        s
    }

    /// Largest |difference| of position, velocity and acceleration over the first `dofs`.
    pub fn max_difference(&self, other: &Self, dofs: usize) -> (Real, Real, Real) {
        let mut d = (0.0 as Real, 0.0 as Real, 0.0 as Real);
        for i in 0..dofs.min(MAX_JOINTS) {
            d.0 = d.0.max((self.q[i] - other.q[i]).abs());
            d.1 = d.1.max((self.qd[i] - other.qd[i]).abs());
            d.2 = d.2.max((self.qdd[i] - other.qdd[i]).abs());
        }
        d
    }
}

/// Why a trajectory could not be built or used.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// No piece or waypoint.
    #[error("the trajectory needs at least {needed} {what}")]
    TooFew {
        /// "pieces" or "waypoints".
        what: &'static str,
        /// How many are needed.
        needed: usize,
    },
    /// More than [`MAX_PIECES`] pieces.
    #[error("{pieces} pieces exceed the capacity {max}", max = MAX_PIECES)]
    TooMany {
        /// The number of pieces.
        pieces: usize,
    },
    /// A waypoint or piece has the wrong number of joints.
    #[error("waypoint or piece {index} has {dofs} joints, expected {expected}")]
    Dofs {
        /// Index of the waypoint or piece.
        index: usize,
        /// Its joint count.
        dofs: usize,
        /// The expected count.
        expected: usize,
    },
    /// Piece `index` does not start where the previous one ends.
    #[error("piece {index} starts {gap} away from the end of the previous piece")]
    Discontinuous {
        /// Index of the piece.
        index: usize,
        /// Largest gap in position, velocity or acceleration.
        gap: Real,
    },
    /// Planning a piece failed.
    #[error("planning piece {index}: {error}")]
    Plan {
        /// Index of the piece.
        index: usize,
        /// The OTG's error.
        error: PlanError,
    },
}

/// A main trajectory: pieces back to back, time 0 at the start of the first.
#[derive(Debug, Clone)]
pub struct JointTrajectory {
    dofs: usize,
    pieces: Vec<Trajectory>,
    /// Start time of each piece [s].
    starts_s: Vec<Real>,
    duration_s: Real,
}

impl JointTrajectory {
    /// An empty trajectory with room for [`MAX_PIECES`] pieces (allocates once, here).
    pub fn with_capacity(dofs: usize) -> Self {
        Self {
            dofs,
            pieces: Vec::with_capacity(MAX_PIECES),
            starts_s: Vec::with_capacity(MAX_PIECES),
            duration_s: 0.0,
        }
    }

    /// Rest-to-rest jerk-limited pieces through `waypoints` (each `dofs` long), with every joint
    /// on a straight line in joint space (phase synchronization), using `speed_fraction` of the
    /// velocity, acceleration and jerk limits.
    pub fn through_waypoints(
        waypoints: &[&[Real]],
        limits: &JointLimitSet,
        speed_fraction: Real,
    ) -> Result<Self, TrajectoryError> {
        if waypoints.len() < 2 {
            return Err(TrajectoryError::TooFew { what: "waypoints", needed: 2 });
        }
        if waypoints.len() - 1 > MAX_PIECES {
            return Err(TrajectoryError::TooMany { pieces: waypoints.len() - 1 });
        }
        let dofs = limits.dofs;
        for (index, w) in waypoints.iter().enumerate() {
            if w.len() != dofs {
                return Err(TrajectoryError::Dofs { index, dofs: w.len(), expected: dofs });
            }
        }
        let mut out = Self::with_capacity(dofs);
        for (index, pair) in waypoints.windows(2).enumerate() {
            let mut input = limits_input(limits, speed_fraction);
            input.current_position[..dofs].copy_from_slice(pair[0]);
            input.target_position[..dofs].copy_from_slice(pair[1]);
            let mut piece = Trajectory::new();
            plan(&input, &mut piece).map_err(|error| TrajectoryError::Plan { index, error })?;
            out.push_unchecked(piece);
        }
        Ok(out)
    }

    /// A trajectory from pieces planned elsewhere; each must start where the previous ends.
    pub fn from_pieces(pieces: &[Trajectory]) -> Result<Self, TrajectoryError> {
        let Some(first) = pieces.first() else {
            return Err(TrajectoryError::TooFew { what: "pieces", needed: 1 });
        };
        if pieces.len() > MAX_PIECES {
            return Err(TrajectoryError::TooMany { pieces: pieces.len() });
        }
        let dofs = first.dofs();
        let mut out = Self::with_capacity(dofs);
        for (index, piece) in pieces.iter().enumerate() {
            if piece.dofs() != dofs {
                return Err(TrajectoryError::Dofs { index, dofs: piece.dofs(), expected: dofs });
            }
            if let Some(prev) = out.pieces.last() {
                let gap = (0..dofs)
                    .map(|i| {
                        let (p0, v0, a0) = prev.profile(i).end();
                        let (p1, v1, a1, _) = piece.profile(i).at(0.0);
                        (p0 - p1).abs().max((v0 - v1).abs()).max((a0 - a1).abs())
                    })
                    .fold(0.0, Real::max);
                if gap > 1e-6 {
                    return Err(TrajectoryError::Discontinuous { index, gap });
                }
            }
            out.push_unchecked(*piece);
        }
        Ok(out)
    }

    /// `self` followed by `other` (which must start where `self` ends).
    pub fn then(&self, other: &Self) -> Result<Self, TrajectoryError> {
        let mut pieces = Vec::with_capacity(self.pieces.len() + other.pieces.len());
        pieces.extend_from_slice(&self.pieces);
        pieces.extend_from_slice(&other.pieces);
        Self::from_pieces(&pieces)
    }

    /// One jerk-limited piece from a moving `start` to rest at `goal_q`, every joint on its
    /// own time (no synchronization: from a moving state a straight joint line does not
    /// exist), within `speed_fraction` of the limits: the plan a mode-3 switch starts with.
    pub fn from_state(
        start: &JointState,
        goal_q: &[Real],
        limits: &JointLimitSet,
        speed_fraction: Real,
    ) -> Result<Self, TrajectoryError> {
        let dofs = limits.dofs;
        if goal_q.len() != dofs {
            return Err(TrajectoryError::Dofs { index: 0, dofs: goal_q.len(), expected: dofs });
        }
        let mut input = limits_input(limits, speed_fraction);
        input.synchronization = Synchronization::Time;
        for (i, &goal) in goal_q.iter().enumerate() {
            input.current_position[i] = start.q[i];
            input.current_velocity[i] = start.qd[i];
            input.current_acceleration[i] = start.qdd[i];
            input.target_position[i] = goal;
        }
        let mut piece = Trajectory::new();
        plan(&input, &mut piece).map_err(|error| TrajectoryError::Plan { index: 0, error })?;
        let mut out = Self::with_capacity(dofs);
        out.push_unchecked(piece);
        Ok(out)
    }

    fn push_unchecked(&mut self, piece: Trajectory) {
        self.starts_s.push(self.duration_s);
        self.duration_s += piece.duration_s();
        self.pieces.push(piece);
    }

    /// Copy `other` into `self` without allocating (both have capacity [`MAX_PIECES`]).
    pub(crate) fn copy_from(&mut self, other: &Self) -> bool {
        if other.pieces.len() > self.pieces.capacity() || other.pieces.len() > MAX_PIECES {
            return false;
        }
        self.dofs = other.dofs;
        self.pieces.clear();
        self.starts_s.clear();
        self.pieces.extend_from_slice(&other.pieces);
        self.starts_s.extend_from_slice(&other.starts_s);
        self.duration_s = other.duration_s;
        true
    }

    /// Joint count.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Number of pieces.
    pub fn n_pieces(&self) -> usize {
        self.pieces.len()
    }

    /// Total duration [s].
    pub fn duration_s(&self) -> Real {
        self.duration_s
    }

    /// `true` when there is no piece.
    pub fn is_empty(&self) -> bool {
        self.pieces.is_empty()
    }

    /// State at `t_s` (held before 0 and after the end).
    pub fn sample(&self, t_s: Real, out: &mut JointState) {
        let n = self.dofs.min(MAX_JOINTS);
        if self.pieces.is_empty() {
            return;
        }
        let t = t_s.clamp(0.0, self.duration_s);
        let mut k = 0;
        while k + 1 < self.pieces.len() && self.starts_s[k + 1] <= t {
            k += 1;
        }
        let local = (t - self.starts_s[k]).min(self.pieces[k].duration_s());
        for i in 0..n {
            let (p, v, a, _) = self.pieces[k].profile(i).at(local);
            out.q[i] = p;
            // The held end state is at rest for rest-to-rest pieces; past the end hold exactly.
            if t_s >= self.duration_s {
                out.qd[i] = 0.0;
                out.qdd[i] = 0.0;
            } else {
                out.qd[i] = v;
                out.qdd[i] = a;
            }
        }
    }

    /// The largest excess of velocity, acceleration, jerk and position over `limits` along
    /// the whole trajectory; `None` when every limit holds (with round-off slack).
    pub fn limit_violation(&self, limits: &JointLimitSet) -> Option<(usize, Real)> {
        for piece in &self.pieces {
            for i in 0..self.dofs.min(limits.dofs) {
                let vmax = limits.velocity_max_rad_s[i];
                let amax = limits.acceleration_max_rad_s2[i];
                let jmax = limits.jerk_max_rad_s3[i];
                let (ev, ea, ej) = piece.profile(i).limit_excess(-vmax, vmax, -amax, amax, jmax);
                let slack = 1e-9;
                if ev > slack * (1.0 + vmax) || ea > slack * (1.0 + amax) || ej > slack * (1.0 + jmax) {
                    return Some((i, ev.max(ea).max(ej)));
                }
                let ext = piece.position_extrema(i);
                if ext.min < limits.position_min_rad[i] || ext.max > limits.position_max_rad[i] {
                    return Some((
                        i,
                        (limits.position_min_rad[i] - ext.min).max(ext.max - limits.position_max_rad[i]),
                    ));
                }
            }
        }
        None
    }

    /// Re-plan the first piece from `start` to the first piece's end state (same limits
    /// fraction as `limits`), so the trajectory begins exactly at `start`. Does not allocate.
    pub(crate) fn replan_first_from(
        &mut self,
        start: &JointState,
        limits: &JointLimitSet,
    ) -> Result<(), PlanError> {
        let Some(first) = self.pieces.first() else {
            return Ok(());
        };
        let mut input = limits_input(limits, 1.0);
        input.synchronization = Synchronization::Time;
        for i in 0..self.dofs.min(MAX_JOINTS) {
            let (p, v, a) = first.profile(i).end();
            input.current_position[i] = start.q[i];
            input.current_velocity[i] = start.qd[i];
            input.current_acceleration[i] = start.qdd[i];
            input.target_position[i] = p;
            input.target_velocity[i] = v;
            input.target_acceleration[i] = a;
        }
        let old = first.duration_s();
        let mut replanned = Trajectory::new();
        plan(&input, &mut replanned)?;
        // Keep at least the original duration so the re-planned piece is no more aggressive
        // than the planner's.
        if replanned.duration_s() < old {
            input.minimum_duration_s = Some(old);
            plan(&input, &mut replanned)?;
        }
        let shift = replanned.duration_s() - old;
        self.pieces[0] = replanned;
        for s in self.starts_s.iter_mut().skip(1) {
            *s += shift;
        }
        self.duration_s += shift;
        Ok(())
    }
}

fn limits_input(limits: &JointLimitSet, fraction: Real) -> Input {
    let dofs = limits.dofs;
    let mut input = Input::new(dofs.max(1));
    input.synchronization = Synchronization::Phase;
    for i in 0..dofs {
        input.max_velocity[i] = fraction * limits.velocity_max_rad_s[i];
        input.max_acceleration[i] = fraction * limits.acceleration_max_rad_s2[i];
        input.max_jerk[i] = fraction * limits.jerk_max_rad_s3[i];
    }
    input
}
