//! What the arm must keep clear of: static obstacles and, when one is tracked, the person.

use crate::human::HumanBody;
use crate::shapes::Obstacle;

/// The static obstacles and the current human body.
///
/// Plain data: the shapes are valid by construction, so the fields are public. Replace
/// `human` every cycle with the tracked body (no allocation); build `obstacles` once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scene {
    /// Static obstacles, in the world frame.
    pub obstacles: Vec<Obstacle>,
    /// The person, if one is tracked.
    pub human: Option<HumanBody>,
}

impl Scene {
    /// A scene of static obstacles and no person.
    pub fn new(obstacles: Vec<Obstacle>) -> Self {
        Self { obstacles, human: None }
    }
}
