//! Segmentation of a main trajectory into control primitives by the cost maps (the paper's
//! figures 6 and 7, left).
//!
//! The flange path of the main trajectory is sampled and two cut points are placed:
//!
//! 1. **cut 1** at the first sample whose safety cost (closeness to the person's body, hand
//!    included) reaches `interaction_cost`. Before it the motion is far from the person and
//!    risks only collisions with the robot's own surroundings, which do not move with the
//!    person: primitive 1 follows the joint trajectory in the **robot frame** (mode 2 in a
//!    fixed frame).
//! 2. **cut 2** at the first sample within `grasp_distance_m` of the object. Between the cuts
//!    the collision cost is low, so the path may change freely: primitive 2 **tracks the entry
//!    point** `P2` (the flange position at cut 2, fixed in the object frame) with mode 1.
//! 3. From cut 2 to the end the collision cost is high near the object: primitive 3 runs the
//!    **grasp approach in the object frame** (mode 2), from `P2` to the grasp point.
//!
//! With no person the safety cost is zero everywhere, cut 1 falls on cut 2 and primitive 2
//! starts where primitive 1 ends.

use lissom_frames::Rotation;
use lissom_kinematics::RobotModel;
use lissom_math::Real;
use lissom_otg::{plan, Input, PlanError, Trajectory};

use crate::config::CartesianLimits;
use crate::costmap::{CostKind, CostMaps};
use crate::io::Vec3;
use crate::primitive::{ControlPrimitive, CostMonitor, Mode, Segment, StopCondition, TaskFrame};
use crate::trajectory::{JointState, JointTrajectory};

/// Parameters of the segmentation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentationConfig {
    /// Safety cost at which the motion enters the person's space (cut 1).
    pub interaction_cost: Real,
    /// Distance to the object at which the grasp approach begins (cut 2) [m].
    pub grasp_distance_m: Real,
    /// Samples along the main trajectory.
    pub n_samples: usize,
    /// Fraction of the Cartesian limits used by the grasp approach.
    pub approach_limit_fraction: Real,
    /// Distance at which the entry point counts as reached (the paper's `delta`) [m].
    pub entry_tolerance_m: Real,
    /// Relative speed below which the entry point counts as reached [m/s].
    pub entry_speed_m_s: Real,
    /// Suspend the tracking primitive when its combined cost at the target exceeds this.
    pub tracking_cost_threshold: Real,
}

impl SegmentationConfig {
    /// Cut 1 at safety cost 0.1 (about 0.32 m from the body with the default 0.15 m fall-off),
    /// cut 2 at 0.15 m from the object, 100 samples, approach at 40% of the Cartesian limits,
    /// entry reached within 2 cm and 5 cm/s.
    pub fn new() -> Self {
        Self {
            interaction_cost: 0.1,
            grasp_distance_m: 0.15,
            n_samples: 100,
            approach_limit_fraction: 0.4,
            entry_tolerance_m: 0.02,
            entry_speed_m_s: 0.05,
            tracking_cost_threshold: 0.8,
        }
    }
}

impl Default for SegmentationConfig {
    fn default() -> Self {
        Self::new()
    }
}

/// Where the cuts fell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cuts {
    /// Time of cut 1 on the main trajectory [s].
    pub cut1_s: Real,
    /// Time of cut 2 [s].
    pub cut2_s: Real,
    /// Flange position at cut 1 [m].
    pub cut1_in_base_m: Vec3,
    /// Flange position at cut 2 (the entry point when planned) [m].
    pub cut2_in_base_m: Vec3,
    /// Number of primitives written.
    pub n_primitives: usize,
}

/// Why segmentation failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SegmentationError {
    /// The main trajectory is empty or has the wrong joint count.
    #[error("the main trajectory is empty or does not match the model")]
    BadTrajectory,
    /// The grasp approach could not be planned.
    #[error("grasp approach: {0}")]
    Approach(#[from] PlanError),
}

/// Cut `main` into primitives written to `out` (cleared first; capacity
/// [`crate::MAX_PRIMITIVES`] is enough). Does not allocate when `out` has that capacity.
pub fn segment_main_trajectory(
    main: &JointTrajectory,
    model: &RobotModel,
    maps: &CostMaps,
    object_in_base_m: &Vec3,
    config: &SegmentationConfig,
    cartesian: &CartesianLimits,
    out: &mut Vec<ControlPrimitive>,
) -> Result<Cuts, SegmentationError> {
    let dofs = model.dofs();
    if main.is_empty() || main.dofs() != dofs {
        return Err(SegmentationError::BadTrajectory);
    }
    let n = config.n_samples.max(2);
    let duration = main.duration_s();
    let mut state = JointState::zero();
    let flange_at = |t: Real, state: &mut JointState| -> Result<(Vec3, Rotation), SegmentationError> {
        main.sample(t, state);
        let pose = model.base_from_flange(&state.q[..dofs]).map_err(|_| SegmentationError::BadTrajectory)?;
        Ok((pose.translation.vector, Rotation::from_rotation_matrix(&pose.rotation)))
    };
    let mut cut1: Option<Real> = None;
    let mut cut2: Option<Real> = None;
    for k in 0..n {
        let t = duration * k as Real / (n - 1) as Real;
        let (p, _) = flange_at(t, &mut state)?;
        if cut1.is_none() && maps.at(&p).get(CostKind::Safety) >= config.interaction_cost {
            cut1 = Some(t);
        }
        if (p - object_in_base_m).norm() <= config.grasp_distance_m {
            cut2 = Some(t);
            break;
        }
    }
    // A main trajectory that never comes near the object is approached from its end.
    let cut2_s = cut2.unwrap_or(duration);
    let cut1_s = cut1.unwrap_or(cut2_s).min(cut2_s);
    let (p1, _) = flange_at(cut1_s, &mut state)?;
    let (p2, _) = flange_at(cut2_s, &mut state)?;
    let (pc, grasp_rotation) = flange_at(duration, &mut state)?;
    // Object frame axes parallel to the base when planned (position-only vision).
    let base_from_object = Rotation::identity();
    let entry_in_object = p2 - object_in_base_m;
    let grasp_in_object = pc - object_in_base_m;

    out.clear();
    let never = CostMonitor { kind: CostKind::Combined, threshold: Real::INFINITY, require_looking: false };
    if cut1_s > 0.0 {
        out.push(ControlPrimitive {
            segment: Segment::Joint { t_start_s: 0.0, t_end_s: cut1_s },
            cost: never,
            frame: TaskFrame::Robot,
            mode: Mode::TrajectoryTracking,
            stop: StopCondition::SegmentEnd,
        });
    }
    out.push(ControlPrimitive {
        segment: Segment::Target { point_in_frame_m: entry_in_object, base_from_tool: grasp_rotation },
        cost: CostMonitor {
            kind: CostKind::Combined,
            threshold: config.tracking_cost_threshold,
            require_looking: true,
        },
        frame: TaskFrame::Object { base_from_object },
        mode: Mode::TargetTracking,
        stop: StopCondition::WithinDistance {
            distance_m: config.entry_tolerance_m,
            speed_m_s: config.entry_speed_m_s,
        },
    });
    let mut input = Input::new(3);
    let f = config.approach_limit_fraction;
    for i in 0..3 {
        input.current_position[i] = entry_in_object[i];
        input.target_position[i] = grasp_in_object[i];
        input.max_velocity[i] = f * cartesian.velocity_max_m_s;
        input.max_acceleration[i] = f * cartesian.acceleration_max_m_s2;
        input.max_jerk[i] = f * cartesian.jerk_max_m_s3;
    }
    input.synchronization = lissom_otg::Synchronization::Phase;
    let mut approach = Trajectory::new();
    plan(&input, &mut approach)?;
    out.push(ControlPrimitive {
        segment: Segment::Cartesian { trajectory: approach, base_from_tool: grasp_rotation },
        cost: CostMonitor { kind: CostKind::Combined, threshold: Real::INFINITY, require_looking: true },
        frame: TaskFrame::Object { base_from_object },
        mode: Mode::TrajectoryTracking,
        stop: StopCondition::SegmentEnd,
    });
    Ok(Cuts { cut1_s, cut2_s, cut1_in_base_m: p1, cut2_in_base_m: p2, n_primitives: out.len() })
}
