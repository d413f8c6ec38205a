//! The swept check: does the next part of a planned motion keep its clearance?
//!
//! The motion is sampled (a trajectory every `step_s` over a horizon, or the waypoints of a
//! joint-space path); each sample gets the per-link distances, and each interval between two
//! samples gets a *lower bound* of those distances from the travel bound of `travel_bound.rs`
//! (the most a link can move between the two samples). A sample below its margin is a sure
//! violation. An interval whose bound dips below the margin while both ends are clear is
//! halved (up to `max_bisections` times) and re-checked with the new middle sample; if the
//! bound still fails, the interval is reported as a possible violation. So `Clear` is a proof
//! (under the stated assumptions), never a guess from samples alone.
//!
//! Assumptions: the obstacles are static and the person's every point moves at most
//! `human_speed_m_s` from the body given at the start (the human margin grows by that speed
//! times the elapsed time); a trajectory respects the model's joint velocity and acceleration
//! limits between samples; a path moves in a straight line in joint space between rows.

use lissom_kinematics::MAX_DOFS;
use lissom_math::Real;

use crate::arm::{Arm, PosedArm};
use crate::error::{check_finite, check_non_negative, check_positive, CollisionError};
use crate::link_distances::{link_distances, LinkDistances};
use crate::proximity::Other;
use crate::scene::Scene;
use crate::travel_bound::{interval_lower_bound, trajectory_interval_lower_bound, travel_m};

/// Largest accepted `max_bisections` (an interval is split into at most 4096 pieces).
pub const MAX_BISECTIONS: u32 = 12;

/// Margins and options of a swept check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepConfig {
    /// Clearance the arm must keep from the person [m].
    pub human_margin_m: Real,
    /// Clearance the arm must keep from the static obstacles [m].
    pub obstacle_margin_m: Real,
    /// Clearance between the arm's own links [m]; `None` skips the self check.
    pub self_margin_m: Option<Real>,
    /// Upper bound of the speed of any point of the person [m/s] (0: a still person). The
    /// human margin at time `t` is `human_margin_m + human_speed_m_s * (t - t_start)`. Paths
    /// have no time, and ignore it.
    pub human_speed_m_s: Real,
    /// How many times an interval may be halved before it is reported (0 ..= 12).
    pub max_bisections: u32,
}

impl SweepConfig {
    /// The same margin against the person and the obstacles, no self check, a still person
    /// and up to 6 bisections (intervals refined down to 1/64).
    pub fn with_margin(margin_m: Real) -> Self {
        Self {
            human_margin_m: margin_m,
            obstacle_margin_m: margin_m,
            self_margin_m: None,
            human_speed_m_s: 0.0,
            max_bisections: 6,
        }
    }

    fn check(&self) -> Result<(), CollisionError> {
        check_non_negative("human_margin_m", self.human_margin_m)?;
        check_non_negative("obstacle_margin_m", self.obstacle_margin_m)?;
        if let Some(m) = self.self_margin_m {
            check_non_negative("self_margin_m", m)?;
        }
        check_non_negative("human_speed_m_s", self.human_speed_m_s)?;
        if self.max_bisections > MAX_BISECTIONS {
            return Err(CollisionError::OutOfRange {
                field: "max_bisections",
                value: self.max_bisections as Real,
                rule: "at most 12",
            });
        }
        Ok(())
    }
}

/// Where the clearance first falls (or may fall) below its margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// The time [s] (trajectory) or path parameter (row index plus fraction) from which the
    /// clearance is no longer proven: the start of the first interval that fails.
    pub at: Real,
    /// `true`: a sampled configuration, at `at + interval`, is closer than the margin (a
    /// sure violation). `false`: every sample is clear, but the bound could not prove the
    /// interval `[at, at + interval]` (a possible violation).
    pub certain: bool,
    /// Length of the interval, refined by bisection, in which the clearance first may fall
    /// below the margin (0 when the first sample already violates).
    pub interval: Real,
    /// The arm link concerned (for self-collision, the lower link of the pair).
    pub link: usize,
    /// What it comes too close to.
    pub other: Other,
    /// The sampled distance (certain) or its lower bound over the interval (possible) [m].
    pub clearance_m: Real,
    /// The margin it had to keep [m].
    pub required_m: Real,
}

/// The result of a swept check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepReport {
    /// The earliest violation, `None` when the whole motion is proven clear.
    pub first_violation: Option<Violation>,
    /// The smallest proven clearance above the margins over the checked part [m] (negative
    /// when a violation was found; `+inf` when there is nothing to hit).
    pub min_slack_m: Real,
    /// Configurations evaluated (samples and bisection midpoints).
    pub samples: usize,
}

impl SweepReport {
    /// `true` when no violation was found.
    pub fn is_clear(&self) -> bool {
        self.first_violation.is_none()
    }
}

/// Swept check of a trajectory over `[t_start_s, t_start_s + horizon_s]`, sampled every
/// `step_s` (the last step may be shorter). `trajectory(t_s, q)` writes the joint positions
/// at `t_s` into `q` (length `dofs`); it is also called at bisection midpoints. The
/// trajectory must keep the model's joint velocity and acceleration limits, as every
/// lissom-otg trajectory built with them does.
///
/// Take the horizon at least as long as the arm needs to stop, so that a violation is found
/// while a stop can still avoid it.
///
/// # Errors
/// [`CollisionError`] for a bad config, a non-positive step, a negative horizon, or a
/// non-finite trajectory sample (`field = "trajectory(t)"`).
///
/// # Performance
/// `ceil(horizon / step) + 1` forward kinematics and per-link distance passes, plus the
/// bisection midpoints near the margin; no allocation.
pub fn sweep_arm_trajectory<F>(
    arm: &Arm,
    scene: &Scene,
    mut trajectory: F,
    t_start_s: Real,
    horizon_s: Real,
    step_s: Real,
    config: &SweepConfig,
) -> Result<SweepReport, CollisionError>
where
    F: FnMut(Real, &mut [Real]),
{
    config.check()?;
    check_finite("t_start_s", &[t_start_s])?;
    check_non_negative("horizon_s", horizon_s)?;
    check_positive("step_s", step_s)?;
    let dofs = arm.dofs();
    let mut velocity = [0.0; MAX_DOFS];
    let mut acceleration = [0.0; MAX_DOFS];
    for (j, joint) in arm.model().joints().iter().enumerate() {
        velocity[j] = joint.limits.velocity_max_rad_s;
        acceleration[j] = joint.limits.acceleration_max_rad_s2;
    }
    let mut eval = |t: Real, q: &mut [Real]| {
        trajectory(t, &mut q[..dofs]);
        check_finite("trajectory(t)", &q[..dofs])
    };
    let intervals = (horizon_s / step_s).ceil().max(1.0) as usize;
    let mut sweeper = Sweeper {
        arm,
        scene,
        config,
        t_start: t_start_s,
        timing: Timing::Trajectory { velocity, acceleration },
        posed: PosedArm::new(),
        report: SweepReport { first_violation: None, min_slack_m: Real::INFINITY, samples: 0 },
    };
    let at = |k: usize| if k == intervals { t_start_s + horizon_s } else { t_start_s + k as Real * step_s };
    sweeper.run(intervals, at, &mut eval)
}

/// Swept check of a joint-space path: `configurations` holds the rows `q_0, q_1, ...` (each
/// of length `dofs`, row-major), joined by straight lines in joint space. Violations are
/// located by the path parameter (row index plus fraction). A single row checks one
/// configuration.
///
/// # Errors
/// [`CollisionError::WrongLength`] when the slice is empty or not a whole number of rows,
/// [`CollisionError::NotFinite`] for a bad entry, and bad config values.
///
/// # Performance
/// One forward kinematics and per-link distance pass per row and per bisection midpoint; no
/// allocation.
pub fn sweep_arm_path(
    arm: &Arm,
    scene: &Scene,
    configurations: &[Real],
    config: &SweepConfig,
) -> Result<SweepReport, CollisionError> {
    config.check()?;
    let dofs = arm.dofs();
    if configurations.is_empty() || (configurations.len() / dofs) * dofs != configurations.len() {
        let rows = configurations.len().div_ceil(dofs).max(1);
        return Err(CollisionError::WrongLength {
            field: "configurations",
            expected: rows * dofs,
            actual: configurations.len(),
        });
    }
    check_finite("configurations", configurations)?;
    let rows = configurations.len() / dofs;
    let mut eval = |s: Real, q: &mut [Real]| {
        // Row `k` and the fraction toward row `k + 1`; the end of the path is row `rows - 1`.
        let k = (s.floor().max(0.0) as usize).min(rows - 1);
        let f = s - k as Real;
        let a = &configurations[k * dofs..(k + 1) * dofs];
        match configurations.get((k + 1) * dofs..(k + 2) * dofs) {
            Some(b) if f > 0.0 => {
                for j in 0..dofs {
                    q[j] = a[j] + f * (b[j] - a[j]);
                }
            }
            _ => q[..dofs].copy_from_slice(a),
        }
        Ok(())
    };
    let mut sweeper = Sweeper {
        arm,
        scene,
        config,
        t_start: 0.0,
        timing: Timing::Path,
        posed: PosedArm::new(),
        report: SweepReport { first_violation: None, min_slack_m: Real::INFINITY, samples: 0 },
    };
    sweeper.run(rows - 1, |k| k as Real, &mut eval)
}

/// How the motion between two samples is bounded.
// One value per sweep, on the stack: the size difference costs nothing.
#[allow(clippy::large_enum_variant)]
enum Timing {
    /// Straight joint-space lines: the travel is the chord.
    Path,
    /// A trajectory within these joint velocity and acceleration limits.
    Trajectory { velocity: [Real; MAX_DOFS], acceleration: [Real; MAX_DOFS] },
}

struct Sample {
    at: Real,
    q: [Real; MAX_DOFS],
    d: LinkDistances,
}

struct Sweeper<'a> {
    arm: &'a Arm,
    scene: &'a Scene,
    config: &'a SweepConfig,
    t_start: Real,
    timing: Timing,
    posed: PosedArm,
    report: SweepReport,
}

type Eval<'e> = dyn FnMut(Real, &mut [Real]) -> Result<(), CollisionError> + 'e;

impl Sweeper<'_> {
    fn run(
        &mut self,
        intervals: usize,
        at: impl Fn(usize) -> Real,
        eval: &mut Eval<'_>,
    ) -> Result<SweepReport, CollisionError> {
        let mut previous = self.sample(at(0), eval)?;
        if let Some(v) = self.check_sample(&previous) {
            return Ok(self.finish(v));
        }
        for k in 1..=intervals {
            let current = self.sample(at(k), eval)?;
            if let Some(v) = self.check_interval(&previous, &current, 0, eval)? {
                return Ok(self.finish(v));
            }
            previous = current;
        }
        Ok(self.report)
    }

    fn finish(&mut self, violation: Violation) -> SweepReport {
        self.report.first_violation = Some(violation);
        self.report.min_slack_m = self.report.min_slack_m.min(violation.clearance_m - violation.required_m);
        self.report
    }

    fn check_self(&self) -> bool {
        self.config.self_margin_m.is_some()
    }

    fn human_margin_at(&self, at: Real) -> Real {
        match self.timing {
            Timing::Path => self.config.human_margin_m,
            Timing::Trajectory { .. } => {
                self.config.human_margin_m + self.config.human_speed_m_s * (at - self.t_start)
            }
        }
    }

    fn sample(&mut self, at: Real, eval: &mut Eval<'_>) -> Result<Sample, CollisionError> {
        let mut s = Sample { at, q: [0.0; MAX_DOFS], d: LinkDistances::new() };
        let dofs = self.arm.dofs();
        eval(at, &mut s.q[..dofs])?;
        self.arm.pose(&s.q[..dofs], &mut self.posed)?;
        link_distances(self.arm, &self.posed, self.scene, self.check_self(), &mut s.d);
        self.report.samples += 1;
        Ok(s)
    }

    /// The first link (or pair) of a sample below its margin.
    fn check_sample(&mut self, s: &Sample) -> Option<Violation> {
        let violation = |link, other, clearance_m, required_m| Violation {
            at: s.at,
            certain: true,
            interval: 0.0,
            link,
            other,
            clearance_m,
            required_m,
        };
        let human_required = self.human_margin_at(s.at);
        for link in 0..self.arm.links() {
            if s.d.human_m[link] < human_required {
                return Some(violation(link, s.d.human_other(link), s.d.human_m[link], human_required));
            }
            if s.d.obstacle_m[link] < self.config.obstacle_margin_m {
                let required = self.config.obstacle_margin_m;
                return Some(violation(link, s.d.obstacle_other(link), s.d.obstacle_m[link], required));
            }
        }
        if let Some(required) = self.config.self_margin_m {
            for (p, &(a, b)) in self.arm.self_collision_pairs().iter().enumerate() {
                if s.d.self_m[p] < required {
                    return Some(violation(a, Other::Link(b), s.d.self_m[p], required));
                }
            }
        }
        None
    }

    /// Proves the interval from the clear sample `a` to `b`, bisecting where the bound is too
    /// weak; returns the earliest violation found.
    fn check_interval(
        &mut self,
        a: &Sample,
        b: &Sample,
        depth: u32,
        eval: &mut Eval<'_>,
    ) -> Result<Option<Violation>, CollisionError> {
        let at_b = self.check_sample(b);
        let Some(unproven) = self.weakest(a, b) else {
            // A violating `b` always fails the bound (it is at most `d_b`), so this is `None`
            // except for round-off.
            return Ok(at_b);
        };
        if depth < self.config.max_bisections {
            let middle = self.sample(0.5 * (a.at + b.at), eval)?;
            if let Some(v) = self.check_interval(a, &middle, depth + 1, eval)? {
                return Ok(Some(v));
            }
            return self.check_interval(&middle, b, depth + 1, eval);
        }
        // Refined as far as allowed: the violation may start anywhere after `a`. It is sure
        // when the sample at the end of the interval violates.
        Ok(Some(match at_b {
            Some(sure) => Violation { at: a.at, certain: true, interval: b.at - a.at, ..sure },
            None => unproven,
        }))
    }

    /// The first link whose lower bound over `[a, b]` is below its margin, or `None` (and
    /// the proven slack recorded) when every bound holds.
    fn weakest(&mut self, a: &Sample, b: &Sample) -> Option<Violation> {
        let dofs = self.arm.dofs();
        let h = b.at - a.at;
        let mut chord = [0.0; MAX_DOFS];
        let mut by_velocity = [0.0; MAX_DOFS];
        let mut bow = [0.0; MAX_DOFS];
        for j in 0..dofs {
            chord[j] = (b.q[j] - a.q[j]).abs();
            if let Timing::Trajectory { velocity, acceleration } = &self.timing {
                by_velocity[j] = velocity[j] * h;
                bow[j] = acceleration[j] * h * h / 8.0;
            }
        }
        let timing_is_path = matches!(self.timing, Timing::Path);
        let bound = |reach: &[Real; MAX_DOFS], joints: core::ops::Range<usize>, d_a: Real, d_b: Real| {
            let chord_m = travel_m(reach, &chord, joints.clone());
            if timing_is_path {
                interval_lower_bound(d_a, d_b, chord_m)
            } else {
                let velocity_m = travel_m(reach, &by_velocity, joints.clone());
                let bow_m = travel_m(reach, &bow, joints);
                trajectory_interval_lower_bound(d_a, d_b, velocity_m, chord_m, bow_m)
            }
        };
        let unproven = |link, other, clearance_m, required_m| Violation {
            at: a.at,
            certain: false,
            interval: h,
            link,
            other,
            clearance_m,
            required_m,
        };
        let human_required = self.human_margin_at(b.at);
        let obstacle_required = self.config.obstacle_margin_m;
        let mut slack = Real::INFINITY;
        for link in 0..self.arm.links() {
            let reach = &self.arm.reach_m[link];
            let joints = 0..link.min(dofs);
            if a.d.human_m[link].is_finite() {
                let lower = bound(reach, joints.clone(), a.d.human_m[link], b.d.human_m[link]);
                if lower < human_required {
                    let closer = if a.d.human_m[link] <= b.d.human_m[link] { a } else { b };
                    return Some(unproven(link, closer.d.human_other(link), lower, human_required));
                }
                slack = slack.min(lower - human_required);
            }
            if a.d.obstacle_m[link].is_finite() {
                let lower = bound(reach, joints.clone(), a.d.obstacle_m[link], b.d.obstacle_m[link]);
                if lower < obstacle_required {
                    let closer = if a.d.obstacle_m[link] <= b.d.obstacle_m[link] { a } else { b };
                    return Some(unproven(link, closer.d.obstacle_other(link), lower, obstacle_required));
                }
                slack = slack.min(lower - obstacle_required);
            }
        }
        if let Some(required) = self.config.self_margin_m {
            for (p, &(link_a, link_b)) in self.arm.self_collision_pairs().iter().enumerate() {
                // Joints below `link_a` move both links together; only the joints between
                // them change the pair's distance.
                let reach = &self.arm.reach_m[link_b];
                let lower = bound(reach, link_a..link_b.min(dofs), a.d.self_m[p], b.d.self_m[p]);
                if lower < required {
                    return Some(unproven(link_a, Other::Link(link_b), lower, required));
                }
                slack = slack.min(lower - required);
            }
        }
        self.report.min_slack_m = self.report.min_slack_m.min(slack);
        None
    }
}
