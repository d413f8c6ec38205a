//! Control primitives: the paper's 5-tuple `CP = (T_seg, C(t), F, O, S)` as plain data.
//!
//! The controller runs a list of them one after another. [`crate::segment_main_trajectory`]
//! builds the list from a main trajectory and the cost maps; users may also build one by hand
//! (for example a single target-tracking primitive) and load it with
//! [`crate::Controller::load`].

use lissom_frames::Rotation;
use lissom_math::Real;
use lissom_otg::Trajectory;

use crate::costmap::CostKind;
use crate::io::Vec3;

/// Largest number of primitives in one task.
pub const MAX_PRIMITIVES: usize = 8;

/// How a primitive's trajectory is controlled (the paper's section 3.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Mode {
    /// Mode 1: every cycle a new jerk-limited trajectory from the current state to the
    /// predicted target position and velocity.
    TargetTracking = 1,
    /// Mode 2: follow a trajectory defined in the task frame, composed with that frame's
    /// motion (in the robot frame this is plain trajectory following).
    TrajectoryTracking = 2,
    /// Mode 3: a new main trajectory is pending and will be switched to at its start time.
    TrajectorySwitch = 3,
}

/// The frame a primitive's trajectory is defined in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TaskFrame {
    /// The robot base: the trajectory does not move with anything.
    Robot,
    /// The tracked object: origin at its estimated position, axes rotated by
    /// `base_from_object` (vision gives positions only, so the object's rotation is the one
    /// known when the task was planned).
    Object {
        /// Orientation of the object frame in the base frame.
        base_from_object: Rotation,
    },
}

/// The trajectory part of a primitive.
// The Cartesian variant holds a whole fixed-capacity trajectory (about 16 kB) so that a
// primitive is plain data that never allocates; boxing it would allocate per task.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Segment {
    /// The part `[t_start_s, t_end_s]` of the loaded main joint trajectory.
    Joint {
        /// Start on the main trajectory [s].
        t_start_s: Real,
        /// End on the main trajectory [s].
        t_end_s: Real,
    },
    /// A point to track (mode 1), fixed in the task frame, with the tool orientation to reach.
    Target {
        /// The point in the task frame [m].
        point_in_frame_m: Vec3,
        /// Tool (flange) orientation to hold, in the base frame.
        base_from_tool: Rotation,
    },
    /// A 3-DoF jerk-limited trajectory of the flange position in the task frame (mode 2).
    Cartesian {
        /// Flange position in the task frame over time (3 DoFs: x, y, z).
        trajectory: Trajectory,
        /// Tool orientation to hold, in the base frame.
        base_from_tool: Rotation,
    },
}

/// The cost function a primitive monitors: suspend while the cost at `at` exceeds
/// `threshold`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostMonitor {
    /// Which map.
    pub kind: CostKind,
    /// Suspend above this value (use a value >= 1 never to suspend).
    pub threshold: Real,
    /// Also suspend while the person is not looking at the target.
    pub require_looking: bool,
}

/// When a primitive is finished.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopCondition {
    /// At the end of the segment's time.
    SegmentEnd,
    /// When the flange is within `distance_m` of the segment's end point (the target for
    /// mode 1) and the relative speed is below `speed_m_s` (the paper's `delta`).
    WithinDistance {
        /// Distance threshold [m].
        distance_m: Real,
        /// Relative speed threshold [m/s].
        speed_m_s: Real,
    },
    /// Never: the primitive runs until a new plan, a stop or MaxLoop.
    Never,
}

/// One control primitive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlPrimitive {
    /// `T_seg`: the trajectory segment.
    pub segment: Segment,
    /// `C(t)`: the cost watched during execution.
    pub cost: CostMonitor,
    /// `F`: the task frame.
    pub frame: TaskFrame,
    /// `O`: the control mode.
    pub mode: Mode,
    /// `S`: the stop condition.
    pub stop: StopCondition,
}

impl ControlPrimitive {
    /// Mode 1 toward a point fixed in the object frame (`offset_in_object_m` from the tracked
    /// object), holding `base_from_tool`, suspending when the person does not look.
    pub fn track_object(offset_in_object_m: Vec3, base_from_tool: Rotation, stop: StopCondition) -> Self {
        Self {
            segment: Segment::Target { point_in_frame_m: offset_in_object_m, base_from_tool },
            cost: CostMonitor { kind: CostKind::Combined, threshold: Real::INFINITY, require_looking: true },
            frame: TaskFrame::Object { base_from_object: Rotation::identity() },
            mode: Mode::TargetTracking,
            stop,
        }
    }

    /// Whether the primitive needs the object tracker (a target or an object frame).
    pub fn needs_target(&self) -> bool {
        matches!(self.frame, TaskFrame::Object { .. }) || self.mode == Mode::TargetTracking
    }
}
