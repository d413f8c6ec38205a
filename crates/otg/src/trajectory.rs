//! The synchronized multi-DoF result of [`crate::plan`].

use crate::block::analyze_until;
use crate::dof::DofSpec;
use crate::input::MAX_DOFS;
use crate::profile::Profile;
use lissom_math::Real;

/// Position extrema of one DoF over the trajectory.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionExtrema {
    /// Smallest position.
    pub min: Real,
    /// Time at which it is reached [s].
    pub t_min_s: Real,
    /// Largest position.
    pub max: Real,
    /// Time at which it is reached [s].
    pub t_max_s: Real,
}

/// A planned trajectory: one [`Profile`] per DoF, a common duration, and the duration each
/// DoF would need on its own.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trajectory {
    pub(crate) dofs: usize,
    pub(crate) duration_s: Real,
    pub(crate) profiles: [Profile; MAX_DOFS],
    /// The DoF's own minimum, or (when pending) the time its brake takes.
    pub(crate) independent_min_durations_s: [Real; MAX_DOFS],
    /// DoFs whose own minimum planning did not need (synchronized, not limiting): computed
    /// on request from what the DoF's problem was built from.
    /// With the duration the DoF was checked feasible at (which bounds the minimum).
    pub(crate) pending_min_durations: [Option<(DofSpec, Real)>; MAX_DOFS],
    /// Set when a position limit could not be avoided: the time from which on every DoF is
    /// inside its position limits for good.
    pub(crate) position_limit_recovery_s: Option<Real>,
}

impl Default for Trajectory {
    fn default() -> Self {
        Self::new()
    }
}

impl Trajectory {
    /// An empty trajectory (0 DoFs, zero duration), to be filled by [`crate::plan`].
    pub fn new() -> Self {
        Self {
            dofs: 0,
            duration_s: 0.0,
            profiles: [Profile::start(0.0, 0.0, 0.0); MAX_DOFS],
            independent_min_durations_s: [0.0; MAX_DOFS],
            pending_min_durations: [None; MAX_DOFS],
            position_limit_recovery_s: None,
        }
    }

    /// Number of DoFs.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Duration [s]: when the last DoF reaches its target.
    pub fn duration_s(&self) -> Real {
        self.duration_s
    }

    /// The shortest duration DoF `dof` could reach its target in on its own [s] (0 for a
    /// disabled DoF or an index past [`Trajectory::dofs`]).
    ///
    /// Planning finds this only for the DoFs it needs it for (the limiting ones); for the
    /// others it is computed here, on request, in a few microseconds and without allocating.
    pub fn independent_min_duration_s(&self, dof: usize) -> Real {
        if dof >= self.dofs {
            return 0.0;
        }
        let before = self.independent_min_durations_s[dof];
        match &self.pending_min_durations[dof] {
            None => before,
            // The trajectory exists, so the DoF has a feasible duration and this finds it.
            Some((spec, feasible_s)) => {
                before
                    + analyze_until(&spec.problem(), true).map_or(*feasible_s, |f| f.t_min.min(*feasible_s))
            }
        }
    }

    /// [`Trajectory::independent_min_duration_s`] of every DoF; entries from
    /// [`Trajectory::dofs`] on are 0.
    pub fn independent_min_durations_s(&self) -> [Real; MAX_DOFS] {
        core::array::from_fn(|i| self.independent_min_duration_s(i))
    }

    /// `Some(t_s)` when the plan could not avoid crossing a position limit
    /// ([`crate::PlanError::PositionLimitUnavoidable`]): from `t_s` on every DoF is inside
    /// its position limits for good. `None` otherwise.
    pub fn position_limit_recovery_s(&self) -> Option<Real> {
        self.position_limit_recovery_s
    }

    /// The profile of DoF `dof`.
    pub fn profile(&self, dof: usize) -> &Profile {
        &self.profiles[dof]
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
        let n = self.dofs.min(position.len()).min(velocity.len()).min(acceleration.len()).min(jerk.len());
        for i in 0..n {
            let (p, v, a, j) = self.profiles[i].at(t_s);
            position[i] = p;
            velocity[i] = v;
            acceleration[i] = a;
            jerk[i] = j;
        }
    }

    /// Position extrema of DoF `dof` over `[0, duration]`.
    pub fn position_extrema(&self, dof: usize) -> PositionExtrema {
        let (min, t_min_s, max, t_max_s) = self.profiles[dof].position_extrema();
        PositionExtrema { min, t_min_s, max, t_max_s }
    }
}
