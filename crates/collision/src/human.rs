//! The human body as nine capsules (head, torso, upper arms, forearms, hands), built from a
//! handful of joint points that a simulation or a skeleton tracker fills every cycle.
//!
//! Segments: head = head centre to neck, torso = neck to pelvis, upper arm = shoulder to
//! elbow, forearm = elbow to wrist, hand = wrist to hand tip. The capsules overlap at the
//! joints, so the body has no gaps between parts.

use lissom_math::Real;
use nalgebra::Point3;

use crate::error::{check_finite, check_non_negative, CollisionError};
use crate::shapes::WorldCapsule;

/// One part of the human body model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BodyPart {
    /// Head centre to neck.
    Head,
    /// Neck to pelvis.
    Torso,
    /// Left shoulder to left elbow.
    UpperArmLeft,
    /// Right shoulder to right elbow.
    UpperArmRight,
    /// Left elbow to left wrist.
    ForearmLeft,
    /// Right elbow to right wrist.
    ForearmRight,
    /// Left wrist to left hand tip.
    HandLeft,
    /// Right wrist to right hand tip.
    HandRight,
}

/// Number of body parts, and of capsules in a [`HumanBody`].
pub const BODY_PARTS: usize = 8;

impl BodyPart {
    /// Every part, in the order of [`HumanBody::capsules`].
    pub const ALL: [BodyPart; BODY_PARTS] = [
        BodyPart::Head,
        BodyPart::Torso,
        BodyPart::UpperArmLeft,
        BodyPart::UpperArmRight,
        BodyPart::ForearmLeft,
        BodyPart::ForearmRight,
        BodyPart::HandLeft,
        BodyPart::HandRight,
    ];

    /// Index in [`BodyPart::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Snake-case name (`"upper_arm_left"`), for logs and the Python API.
    pub fn name(self) -> &'static str {
        match self {
            BodyPart::Head => "head",
            BodyPart::Torso => "torso",
            BodyPart::UpperArmLeft => "upper_arm_left",
            BodyPart::UpperArmRight => "upper_arm_right",
            BodyPart::ForearmLeft => "forearm_left",
            BodyPart::ForearmRight => "forearm_right",
            BodyPart::HandLeft => "hand_left",
            BodyPart::HandRight => "hand_right",
        }
    }
}

/// Joint points of a person, all in the world frame [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanJoints {
    /// Centre of the head.
    pub head: Point3<Real>,
    /// Base of the neck (top of the torso).
    pub neck: Point3<Real>,
    /// Centre of the pelvis (bottom of the torso).
    pub pelvis: Point3<Real>,
    /// Left shoulder joint.
    pub shoulder_left: Point3<Real>,
    /// Right shoulder joint.
    pub shoulder_right: Point3<Real>,
    /// Left elbow.
    pub elbow_left: Point3<Real>,
    /// Right elbow.
    pub elbow_right: Point3<Real>,
    /// Left wrist.
    pub wrist_left: Point3<Real>,
    /// Right wrist.
    pub wrist_right: Point3<Real>,
    /// Tip of the left hand (middle finger tip, or the palm centre extended by a hand length).
    pub hand_left: Point3<Real>,
    /// Tip of the right hand.
    pub hand_right: Point3<Real>,
}

impl HumanJoints {
    /// A person standing upright at `(x, y)` on the floor (z = 0), facing +x, arms hanging,
    /// with adult proportions (1.75 m tall). Handy for tests and as a simulation start.
    pub fn standing(x_m: Real, y_m: Real) -> Self {
        let p = |dx: Real, dy: Real, z: Real| Point3::new(x_m + dx, y_m + dy, z);
        Self {
            head: p(0.0, 0.0, 1.63),
            neck: p(0.0, 0.0, 1.45),
            pelvis: p(0.0, 0.0, 0.95),
            shoulder_left: p(0.0, 0.19, 1.42),
            shoulder_right: p(0.0, -0.19, 1.42),
            elbow_left: p(0.0, 0.21, 1.12),
            elbow_right: p(0.0, -0.21, 1.12),
            wrist_left: p(0.0, 0.22, 0.86),
            wrist_right: p(0.0, -0.22, 0.86),
            hand_left: p(0.0, 0.22, 0.68),
            hand_right: p(0.0, -0.22, 0.68),
        }
    }

    fn points(&self) -> [(&'static str, &Point3<Real>); 11] {
        [
            ("human.head", &self.head),
            ("human.neck", &self.neck),
            ("human.pelvis", &self.pelvis),
            ("human.shoulder_left", &self.shoulder_left),
            ("human.shoulder_right", &self.shoulder_right),
            ("human.elbow_left", &self.elbow_left),
            ("human.elbow_right", &self.elbow_right),
            ("human.wrist_left", &self.wrist_left),
            ("human.wrist_right", &self.wrist_right),
            ("human.hand_left", &self.hand_left),
            ("human.hand_right", &self.hand_right),
        ]
    }
}

/// Capsule radii of the body parts [m].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanRadii {
    /// Head (half the head breadth plus hair).
    pub head_m: Real,
    /// Torso (half the chest depth, rounded up: a capsule is round, a chest is not).
    pub torso_m: Real,
    /// Upper arm.
    pub upper_arm_m: Real,
    /// Forearm.
    pub forearm_m: Real,
    /// Hand (half the hand breadth).
    pub hand_m: Real,
}

impl Default for HumanRadii {
    /// Adult values rounded up to the next centimetre (about the 95th percentile of the
    /// ANSUR II breadths): head 0.11, torso 0.17, upper arm 0.06, forearm 0.05, hand 0.06.
    fn default() -> Self {
        Self { head_m: 0.11, torso_m: 0.17, upper_arm_m: 0.06, forearm_m: 0.05, hand_m: 0.06 }
    }
}

/// The human body as [`BODY_PARTS`] capsules in the world frame, one per [`BodyPart`].
///
/// Plain fixed-size data (no allocation): rebuild it every cycle from the tracked joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanBody {
    capsules: [WorldCapsule; BODY_PARTS],
}

impl HumanBody {
    /// The body from joint points and radii.
    ///
    /// # Errors
    /// [`CollisionError::NotFinite`] naming the first non-finite joint point, and
    /// [`CollisionError::OutOfRange`] for a negative radius.
    pub fn from_joints(joints: &HumanJoints, radii: &HumanRadii) -> Result<Self, CollisionError> {
        for (field, point) in joints.points() {
            check_finite(field, point.coords.as_slice())?;
        }
        for (field, r) in [
            ("radii.head_m", radii.head_m),
            ("radii.torso_m", radii.torso_m),
            ("radii.upper_arm_m", radii.upper_arm_m),
            ("radii.forearm_m", radii.forearm_m),
            ("radii.hand_m", radii.hand_m),
        ] {
            check_non_negative(field, r)?;
        }
        let c = WorldCapsule::new_unchecked;
        let j = joints;
        Ok(Self {
            capsules: [
                c(j.head, j.neck, radii.head_m),
                c(j.neck, j.pelvis, radii.torso_m),
                c(j.shoulder_left, j.elbow_left, radii.upper_arm_m),
                c(j.shoulder_right, j.elbow_right, radii.upper_arm_m),
                c(j.elbow_left, j.wrist_left, radii.forearm_m),
                c(j.elbow_right, j.wrist_right, radii.forearm_m),
                c(j.wrist_left, j.hand_left, radii.hand_m),
                c(j.wrist_right, j.hand_right, radii.hand_m),
            ],
        })
    }

    /// The body from capsules already built (for example by a simulator that has its own
    /// body model), in the order of [`BodyPart::ALL`].
    pub fn from_capsules(capsules: [WorldCapsule; BODY_PARTS]) -> Self {
        Self { capsules }
    }

    /// The capsules, in the order of [`BodyPart::ALL`].
    pub fn capsules(&self) -> &[WorldCapsule; BODY_PARTS] {
        &self.capsules
    }

    /// The capsule of one part.
    pub fn capsule(&self, part: BodyPart) -> &WorldCapsule {
        &self.capsules[part.index()]
    }
}
