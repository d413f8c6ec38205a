//! Controller configuration: limits, thresholds, timeouts and gains, checked once at
//! construction so that the cycle never has to.

use lissom_kinematics::RobotModel;
use lissom_math::Real;
use lissom_tracking::{MotionModel, PositionTrackerConfig};

use crate::costmap::CostConfig;
use crate::io::CapsuleKind;

/// Largest number of joints the controller handles (the OTG's capacity).
pub const MAX_JOINTS: usize = lissom_otg::MAX_DOFS;

/// Kinematic limits of the joints, one entry per joint (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimitSet {
    /// Number of joints.
    pub dofs: usize,
    /// Lowest position [rad].
    pub position_min_rad: [Real; MAX_JOINTS],
    /// Highest position [rad].
    pub position_max_rad: [Real; MAX_JOINTS],
    /// Speed limit [rad/s].
    pub velocity_max_rad_s: [Real; MAX_JOINTS],
    /// Acceleration limit [rad/s^2].
    pub acceleration_max_rad_s2: [Real; MAX_JOINTS],
    /// Jerk limit [rad/s^3].
    pub jerk_max_rad_s3: [Real; MAX_JOINTS],
}

impl JointLimitSet {
    /// The limits of `model`'s joints.
    pub fn from_model(model: &RobotModel) -> Self {
        let mut s = Self {
            dofs: model.dofs().min(MAX_JOINTS),
            position_min_rad: [0.0; MAX_JOINTS],
            position_max_rad: [0.0; MAX_JOINTS],
            velocity_max_rad_s: [0.0; MAX_JOINTS],
            acceleration_max_rad_s2: [0.0; MAX_JOINTS],
            jerk_max_rad_s3: [0.0; MAX_JOINTS],
        };
        for (i, joint) in model.joints().iter().take(MAX_JOINTS).enumerate() {
            s.position_min_rad[i] = joint.limits.position_min_rad;
            s.position_max_rad[i] = joint.limits.position_max_rad;
            s.velocity_max_rad_s[i] = joint.limits.velocity_max_rad_s;
            s.acceleration_max_rad_s2[i] = joint.limits.acceleration_max_rad_s2;
            s.jerk_max_rad_s3[i] = joint.limits.jerk_max_rad_s3;
        }
        s
    }
}

/// Limits of the tool's Cartesian motion (position of the flange origin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CartesianLimits {
    /// Speed limit per axis [m/s].
    pub velocity_max_m_s: Real,
    /// Acceleration limit per axis [m/s^2].
    pub acceleration_max_m_s2: Real,
    /// Jerk limit per axis [m/s^3].
    pub jerk_max_m_s3: Real,
    /// Largest angular speed the orientation hold may ask for [rad/s].
    pub angular_velocity_max_rad_s: Real,
}

/// Event thresholds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thresholds {
    /// External torque per joint above which the arm stops (collision detected) [N m].
    pub external_torque_n_m: [Real; MAX_JOINTS],
    /// Speed and separation monitoring's constant term `C + Z_d + Z_r` (ISO/TS 15066): the
    /// separation from every person capsule kept even when nothing moves (intrusion distance
    /// plus the position uncertainties of the person and the arm) [m]. The arm stops when its
    /// motion until it could be stopped comes closer than the protective separation distance
    /// (see [`SeparationConfig`]).
    pub stop_clearance_m: Real,
    /// Separation slack (distance beyond the protective separation distance) the slow-down
    /// keeps in reserve [m]: it slows the motion to the speeds whose brake leaves this much
    /// (slowing shortens the stop, which shrinks the distance needed); see
    /// `Controller::separation_speed_factor`.
    pub slow_clearance_m: Real,
    /// Smallest speed factor of a slow-down (suspend goes to 0, slow-down does not).
    pub min_speed_factor: Real,
    /// Distance from the robot's shoulder beyond which a target is not reachable, as a
    /// fraction of the arm's reach.
    pub reach_fraction: Real,
    /// Largest distance between a new plan's start and the predicted state at its switch
    /// time; a nearer start is absorbed by re-planning the first piece [rad].
    pub plan_start_tolerance_rad: Real,
    /// A measured position further than this from the commanded one is a tracking fault
    /// (the arm does not follow its commands) [rad].
    pub following_error_max_rad: Real,
    /// A cycle whose time step differs from `cycle_s` by more than this fraction of it is
    /// late (or early); one of `(2 - late_cycle_fraction) * cycle_s` or more missed a cycle.
    pub late_cycle_fraction: Real,
    /// The last joint segment is done (and the controller `Done`) when every commanded joint
    /// is within this of the segment's end position, and its velocity within ten times this
    /// per second of the end velocity [rad].
    pub arrival_tolerance_rad: Real,
}

/// Timeouts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timeouts {
    /// The target counts as lost after this long without an accepted measurement [s].
    pub target_lost_s: Real,
    /// MaxLoop: suspended this long, the controller asks for a new plan [s].
    pub max_suspended_s: Real,
    /// MaxLoop: one primitive running this long asks for a new plan [s].
    pub max_primitive_s: Real,
    /// After a (non-fault) stop, the cause must stay clear this long before a new plan is
    /// requested [s].
    pub stop_recovery_s: Real,
    /// The last joint segment's time used up, the arm may settle on its end this long before
    /// not arriving is the fault `FaultNotArrived` [s].
    pub settle_timeout_s: Real,
}

/// Speed and separation monitoring (ISO/TS 15066): the protective separation distance from
/// each person capsule is its reach in `age + reaction_s + cycle_s + t_stop` plus `C`: the
/// distance it covers from its measured speed (differenced over successive person
/// observations) at its acceleration bound, capped by its standard approach speed (ISO/TS
/// 15066 lets a monitored speed replace the standard one; [`PersonReach`]); `age` the
/// observation's age (the cycle's time minus the
/// [`crate::Human`]'s capture time: vision latency and any dropout), `t_stop` the duration of the
/// guard's fastest brake from the commanded state one cycle ahead, and `C` is
/// [`Thresholds::stop_clearance_m`]. The arm's swept volume over that cycle and brake must stay
/// that far from every capsule.
///
/// The hand-over exception: the gripper (the monitor's last links, see
/// [`crate::ClearanceMonitor::gripper_links`]) must reach the object in the offering hand, so
/// a 2 m/s rule on that hand would forbid the exchange: in the simulated hand-over the grasp
/// brings the gripper within centimetres of the offering hand and 0.15-0.2 m of the torso,
/// where the separation at rest alone is `2 m/s * 0.07 s + C`. The offered hand's approach is
/// consented and slow, and ISO/TS 15066 treats such a contact-possible hand-over as power and
/// force limiting; so while the tool (flange origin) moves at most `handover_speed_m_s`
/// within `handover_zone_m` of the offering capsules, the gripper keeps only
/// `handover_clearance_m` from the capsules of kind [`crate::CapsuleKind::Offering`] and `C`
/// from those of kind `Body`, and stays under the full separation from every other limb (the
/// person's other arm). Every other link keeps the full separation from everything, the
/// offering arm included (at its monitored speed, `offering_speed_m_s` at least). Within the zone the controller caps the tool's speed to
/// `handover_speed_m_s`, so the exception holds through the final approach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SeparationConfig {
    /// Standard approach speed of a hand or arm close in (ISO 13855: 2.0 m/s for separations
    /// up to 0.5 m) [m/s], for [`crate::CapsuleKind::Limb`] capsules.
    pub limb_speed_m_s: Real,
    /// Standard approach speed of the body (ISO 13855: 1.6 m/s) [m/s], for
    /// [`crate::CapsuleKind::Body`] capsules.
    pub body_speed_m_s: Real,
    /// The least speed assumed for the offering arm ([`crate::CapsuleKind::Offering`]) [m/s]:
    /// its measured speed is used above it. ISO/TS 15066 takes the standard speeds only for a
    /// person whose speed is not monitored; the offering arm is tracked and its gesture is
    /// slow, so the floor covers the measured speed's lag and noise.
    pub offering_speed_m_s: Real,
    /// Reaction time beyond the observation's age and one cycle: the lag of the person's
    /// estimate (the capsules are used as observed; only the measured speed, differenced over
    /// a cycle or more, lags) and the servo's delay [s].
    pub reaction_s: Real,
    /// Tool speed at or below which the gripper may approach the offering hand [m/s]
    /// (0.25: ISO 10218-2's reduced speed).
    pub handover_speed_m_s: Real,
    /// Clearance the gripper keeps from the offering hand and forearm in the hand-over [m].
    pub handover_clearance_m: Real,
    /// Within this distance of the offering capsules (from the flange origin to their surface)
    /// the tool's speed is capped to `handover_speed_m_s` and the hand-over exception may hold
    /// [m] (0.45: the simulated arm's rest pose is 0.3 m from the offered hand).
    pub handover_zone_m: Real,
    /// Two person observations closer in time than this are not differenced for a speed (the
    /// quotient would be noise) [s].
    pub speed_min_interval_s: Real,
    /// The largest acceleration of a hand or arm [m/s^2]: from its measured speed a limb
    /// reaches at most `v t + a t^2 / 2` in `t` (never more than at its standard speed).
    pub limb_acceleration_m_s2: Real,
    /// The largest acceleration of the body (torso, head) [m/s^2].
    pub body_acceleration_m_s2: Real,
    /// A stop that lasts `backoff_after_s` with the person still inside the protective
    /// distance but not closing in (no capsule moves toward the flange faster than
    /// `backoff_closing_m_s`) backs the arm off, up the gradient of its clearance, opening it
    /// at `backoff_speed_m_s` until the separation is clear [s, m/s, m/s]: a hand
    /// held still next to a stopped gripper would hold it forever. A person closing in faster
    /// holds the stop (an arm backing away from a reaching hand, perceived 0.05-0.1 s late, is
    /// caught while it moves: a held stop never is).
    pub backoff_after_s: Real,
    /// See `backoff_after_s` [m/s].
    pub backoff_closing_m_s: Real,
    /// No back-off while the arm is this close to the person as perceived (touching, or nearly:
    /// the perceived person may be centimetres off) [m]; nor while an external torque says
    /// someone presses on it. It stays still until they let go.
    pub backoff_min_clearance_m: Real,
    /// See `backoff_after_s` [m/s] (0, the default: never back off). On at 0.1 m/s it lifted
    /// the hand-overs of a 200-run draw from 21 to 25 %, but in the wider draw an intruding hand
    /// that started moving caught the backing arm in 21 of 1000 runs.
    pub backoff_speed_m_s: Real,
}

/// How far a person capsule can move in a given time: from its measured speed, at most at a
/// bounded acceleration, and never beyond its standard speed's distance (ISO/TS 15066 takes
/// the standard speed for a person who is not monitored; the person here is, every cycle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PersonReach {
    /// The speed it starts from [m/s].
    pub speed_m_s: Real,
    /// The acceleration bound [m/s^2].
    pub acceleration_m_s2: Real,
    /// The standard speed that caps the distance [m/s].
    pub standard_m_s: Real,
}

impl PersonReach {
    /// The distance covered in `t_s` [m].
    pub fn distance_m(&self, t_s: Real) -> Real {
        let t = t_s.max(0.0);
        (self.speed_m_s * t + 0.5 * self.acceleration_m_s2 * t * t).min(self.standard_m_s * t)
    }

    /// The time from which the standard speed caps the distance [s].
    fn capped_from_s(&self) -> Real {
        if self.standard_m_s <= self.speed_m_s || self.acceleration_m_s2 <= 0.0 {
            0.0
        } else {
            2.0 * (self.standard_m_s - self.speed_m_s) / self.acceleration_m_s2
        }
    }

    /// How much longer than `t_s` the capsule needs to cover `slack_m` more [s]: the extra
    /// stop time a separation slack allows an arm whose stop already takes `t_s`.
    pub fn extra_time_s(&self, t_s: Real, slack_m: Real) -> Real {
        let t = t_s.max(0.0);
        let slack = slack_m.max(0.0);
        let t_cap = self.capped_from_s();
        if t >= t_cap || self.acceleration_m_s2 <= 0.0 {
            return slack / self.standard_m_s;
        }
        // Accelerating: v (t + x) + a (t + x)^2 / 2 - d(t) = slack, for x.
        let rate = self.speed_m_s + self.acceleration_m_s2 * t;
        let a = self.acceleration_m_s2;
        let x = (-rate + (rate * rate + 2.0 * a * slack).sqrt()) / a;
        if t + x <= t_cap {
            return x;
        }
        let left = slack - (self.distance_m(t_cap) - self.distance_m(t));
        (t_cap - t) + left.max(0.0) / self.standard_m_s
    }

    /// The reach that bounds both `self` and `other` at every time.
    pub fn max(&self, other: &Self) -> Self {
        Self {
            speed_m_s: self.speed_m_s.max(other.speed_m_s),
            acceleration_m_s2: self.acceleration_m_s2.max(other.acceleration_m_s2),
            standard_m_s: self.standard_m_s.max(other.standard_m_s),
        }
    }

    /// No motion at all.
    pub const NONE: Self = Self { speed_m_s: 0.0, acceleration_m_s2: 0.0, standard_m_s: 0.0 };
}

impl SeparationConfig {
    /// The reach of a capsule of `kind` measured moving at `measured_m_s`: limbs and the body
    /// from their measured speed at their acceleration bounds, capped by their standard
    /// speeds; the offering arm from at least `offering_speed_m_s`.
    pub fn reach_of(&self, kind: CapsuleKind, measured_m_s: Real) -> PersonReach {
        let (floor, acceleration, standard) = match kind {
            CapsuleKind::Body => (0.0, self.body_acceleration_m_s2, self.body_speed_m_s),
            CapsuleKind::Limb => (0.0, self.limb_acceleration_m_s2, self.limb_speed_m_s),
            CapsuleKind::Offering => {
                (self.offering_speed_m_s, self.limb_acceleration_m_s2, self.limb_speed_m_s)
            }
        };
        let speed = measured_m_s.max(floor);
        PersonReach { speed_m_s: speed, acceleration_m_s2: acceleration, standard_m_s: standard.max(speed) }
    }
}

/// Limits of the speed factor `k = ds/dt` of the time law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeLawLimits {
    /// Largest |dk/dt| [1/s].
    pub rate_change_max_per_s: Real,
    /// Largest |d^2k/dt^2| [1/s^2].
    pub rate_jerk_max_per_s2: Real,
}

/// Everything the controller is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// Control period [s].
    pub cycle_s: Real,
    /// Joint limits the commands keep.
    pub joint_limits: JointLimitSet,
    /// Distance kept from the joint position limits [rad].
    pub position_margin_rad: Real,
    /// Fraction of the joint acceleration and jerk limits used by a suspend (a gentle stop);
    /// a stop uses the full limits.
    pub suspend_limit_fraction: Real,
    /// Cartesian limits of modes 1 and 2.
    pub cartesian: CartesianLimits,
    /// Event thresholds.
    pub thresholds: Thresholds,
    /// Timeouts.
    pub timeouts: Timeouts,
    /// Speed and separation monitoring.
    pub separation: SeparationConfig,
    /// Speed-factor limits.
    pub time_law: TimeLawLimits,
    /// Cost maps.
    pub costs: CostConfig,
    /// The object tracker.
    pub tracker: PositionTrackerConfig,
    /// Gain of the tool position error feedback in the Cartesian modes [1/s].
    pub cartesian_gain_per_s: Real,
    /// Gain of the orientation hold [1/s].
    pub orientation_gain_per_s: Real,
    /// Null-space gain toward the joint-range middles [1/s].
    pub joint_centering_gain_per_s: Real,
}

impl ControllerConfig {
    /// A configuration for `model` at `cycle_s` with the defaults documented on each field's
    /// value here: Cartesian 0.4 m/s, 1 m/s^2, 5 m/s^3 (per axis; gentle next to people, and
    /// well inside what the LWR-IV's derived joint limits can follow at 0.6 m lever arm); speed and
    /// separation monitoring at 2.0 m/s for limbs and 1.6 m/s for the body (ISO 13855), 10 ms
    /// reaction beyond the observation's age and one cycle, 5 cm constant separation, 3 cm of
    /// slack kept by the slow-down (to a factor of 0.05 at least); hand-over at 0.25 m/s within
    /// 45 cm of the offering arm, keeping 1 cm from it; torque threshold 15% of each joint's torque limit; target lost
    /// after 0.3 s; MaxLoop after 5 s suspended or 30 s in one primitive; arrived within 1 mrad
    /// (about 1 mm at the tool of a 1 m arm), settling at most 2 s.
    pub fn new(model: &RobotModel, cycle_s: Real) -> Self {
        let mut torque = [Real::INFINITY; MAX_JOINTS];
        for (i, joint) in model.joints().iter().take(MAX_JOINTS).enumerate() {
            torque[i] = 0.15 * joint.limits.effort_max_n_m;
        }
        let mut tracker = PositionTrackerConfig::new(MotionModel::ConstantVelocity, 0.005, 0.05);
        tracker.lost_after_s = 0.3;
        Self {
            cycle_s,
            joint_limits: JointLimitSet::from_model(model),
            position_margin_rad: 0.05,
            suspend_limit_fraction: 0.5,
            cartesian: CartesianLimits {
                velocity_max_m_s: 0.4,
                acceleration_max_m_s2: 1.0,
                jerk_max_m_s3: 5.0,
                angular_velocity_max_rad_s: 1.0,
            },
            thresholds: Thresholds {
                external_torque_n_m: torque,
                stop_clearance_m: 0.05,
                slow_clearance_m: 0.03,
                min_speed_factor: 0.05,
                reach_fraction: 0.95,
                plan_start_tolerance_rad: 0.05,
                following_error_max_rad: 0.2,
                late_cycle_fraction: 0.2,
                arrival_tolerance_rad: 1e-3,
            },
            timeouts: Timeouts {
                target_lost_s: 0.3,
                max_suspended_s: 5.0,
                max_primitive_s: 30.0,
                stop_recovery_s: 1.0,
                settle_timeout_s: 2.0,
            },
            separation: SeparationConfig {
                limb_speed_m_s: 2.0,
                body_speed_m_s: 1.6,
                offering_speed_m_s: 0.5,
                reaction_s: 0.01,
                handover_speed_m_s: 0.25,
                handover_clearance_m: 0.01,
                handover_zone_m: 0.45,
                speed_min_interval_s: 0.02,
                limb_acceleration_m_s2: 10.0,
                body_acceleration_m_s2: 4.0,
                backoff_after_s: 1.0,
                backoff_closing_m_s: 0.05,
                backoff_min_clearance_m: 0.03,
                backoff_speed_m_s: 0.0,
            },
            time_law: TimeLawLimits { rate_change_max_per_s: 2.0, rate_jerk_max_per_s2: 20.0 },
            costs: CostConfig::default_human(),
            tracker,
            cartesian_gain_per_s: 5.0,
            orientation_gain_per_s: 2.0,
            joint_centering_gain_per_s: 0.5,
        }
    }

    /// Check every value; the first bad one is named.
    pub fn validate(&self, model: &RobotModel) -> Result<(), ConfigError> {
        let positive = |field: &'static str, value: Real| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::NotPositive { field, value })
            }
        };
        positive("cycle_s", self.cycle_s)?;
        if self.joint_limits.dofs != model.dofs() || model.dofs() > MAX_JOINTS {
            return Err(ConfigError::DofMismatch { config: self.joint_limits.dofs, model: model.dofs() });
        }
        let l = &self.joint_limits;
        for i in 0..l.dofs {
            positive("joint_limits.velocity_max_rad_s", l.velocity_max_rad_s[i])?;
            positive("joint_limits.acceleration_max_rad_s2", l.acceleration_max_rad_s2[i])?;
            positive("joint_limits.jerk_max_rad_s3", l.jerk_max_rad_s3[i])?;
            if !(l.position_min_rad[i] < l.position_max_rad[i]) {
                return Err(ConfigError::Range {
                    field: "joint_limits.position_min_rad",
                    value: l.position_min_rad[i],
                });
            }
            if !(self.thresholds.external_torque_n_m[i] > 0.0) {
                return Err(ConfigError::NotPositive {
                    field: "thresholds.external_torque_n_m",
                    value: self.thresholds.external_torque_n_m[i],
                });
            }
        }
        positive("cartesian.velocity_max_m_s", self.cartesian.velocity_max_m_s)?;
        positive("cartesian.acceleration_max_m_s2", self.cartesian.acceleration_max_m_s2)?;
        positive("cartesian.jerk_max_m_s3", self.cartesian.jerk_max_m_s3)?;
        positive("cartesian.angular_velocity_max_rad_s", self.cartesian.angular_velocity_max_rad_s)?;
        let t = &self.thresholds;
        positive("thresholds.stop_clearance_m", t.stop_clearance_m)?;
        positive("thresholds.slow_clearance_m", t.slow_clearance_m)?;
        let s = &self.separation;
        positive("separation.limb_speed_m_s", s.limb_speed_m_s)?;
        positive("separation.body_speed_m_s", s.body_speed_m_s)?;
        positive("separation.offering_speed_m_s", s.offering_speed_m_s)?;
        positive("separation.limb_acceleration_m_s2", s.limb_acceleration_m_s2)?;
        positive("separation.body_acceleration_m_s2", s.body_acceleration_m_s2)?;
        positive("separation.backoff_closing_m_s", s.backoff_closing_m_s)?;
        positive("separation.handover_speed_m_s", s.handover_speed_m_s)?;
        let non_negative = |field: &'static str, value: Real| {
            if value.is_finite() && value >= 0.0 {
                Ok(())
            } else {
                Err(ConfigError::Range { field, value })
            }
        };
        non_negative("separation.reaction_s", s.reaction_s)?;
        non_negative("separation.handover_clearance_m", s.handover_clearance_m)?;
        non_negative("separation.handover_zone_m", s.handover_zone_m)?;
        non_negative("separation.speed_min_interval_s", s.speed_min_interval_s)?;
        // Zero distance or speed: never back off.
        non_negative("separation.backoff_after_s", s.backoff_after_s)?;
        non_negative("separation.backoff_speed_m_s", s.backoff_speed_m_s)?;
        non_negative("separation.backoff_min_clearance_m", s.backoff_min_clearance_m)?;
        if !(t.min_speed_factor > 0.0 && t.min_speed_factor <= 1.0) {
            return Err(ConfigError::Range {
                field: "thresholds.min_speed_factor",
                value: t.min_speed_factor,
            });
        }
        positive("thresholds.reach_fraction", t.reach_fraction)?;
        positive("thresholds.plan_start_tolerance_rad", t.plan_start_tolerance_rad)?;
        positive("thresholds.following_error_max_rad", t.following_error_max_rad)?;
        positive("thresholds.late_cycle_fraction", t.late_cycle_fraction)?;
        positive("thresholds.arrival_tolerance_rad", t.arrival_tolerance_rad)?;
        positive("timeouts.target_lost_s", self.timeouts.target_lost_s)?;
        positive("timeouts.max_suspended_s", self.timeouts.max_suspended_s)?;
        positive("timeouts.max_primitive_s", self.timeouts.max_primitive_s)?;
        positive("timeouts.stop_recovery_s", self.timeouts.stop_recovery_s)?;
        positive("timeouts.settle_timeout_s", self.timeouts.settle_timeout_s)?;
        positive("time_law.rate_change_max_per_s", self.time_law.rate_change_max_per_s)?;
        positive("time_law.rate_jerk_max_per_s2", self.time_law.rate_jerk_max_per_s2)?;
        if !(self.suspend_limit_fraction > 0.0 && self.suspend_limit_fraction <= 1.0) {
            return Err(ConfigError::Range {
                field: "suspend_limit_fraction",
                value: self.suspend_limit_fraction,
            });
        }
        if !(self.position_margin_rad >= 0.0) {
            return Err(ConfigError::Range { field: "position_margin_rad", value: self.position_margin_rad });
        }
        positive("cartesian_gain_per_s", self.cartesian_gain_per_s)?;
        if !(self.orientation_gain_per_s >= 0.0 && self.joint_centering_gain_per_s >= 0.0) {
            return Err(ConfigError::Range {
                field: "orientation_gain_per_s",
                value: self.orientation_gain_per_s,
            });
        }
        self.costs.validate()?;
        Ok(())
    }
}

/// A configuration value that cannot be used, naming the field and value.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ConfigError {
    /// The value must be finite and > 0.
    #[error("{field} = {value} must be finite and > 0")]
    NotPositive {
        /// Field name.
        field: &'static str,
        /// The value.
        value: Real,
    },
    /// The value is outside its allowed range (see the field's documentation).
    #[error("{field} = {value} is outside its allowed range")]
    Range {
        /// Field name.
        field: &'static str,
        /// The value.
        value: Real,
    },
    /// The joint limits are for a different number of joints than the model.
    #[error("joint_limits.dofs = {config} but the model has {model} joints")]
    DofMismatch {
        /// Joints in the configuration.
        config: usize,
        /// Joints in the model.
        model: usize,
    },
    /// The object tracker configuration was rejected.
    #[error("tracker: {0}")]
    Tracker(#[from] lissom_tracking::TrackingError),
}
