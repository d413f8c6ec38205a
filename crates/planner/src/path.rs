//! A joint-space path: waypoints joined by straight lines.

use lissom_math::Real;

/// Waypoints `q_0 .. q_{n-1}` (row-major, `dofs` values each), joined by straight lines in
/// joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct JointPath {
    dofs: usize,
    waypoints: Vec<Real>,
}

impl JointPath {
    /// A path from row-major waypoints. Returns `None` when `dofs` is 0 or the length is not
    /// a whole number of rows.
    pub fn new(dofs: usize, waypoints: Vec<Real>) -> Option<Self> {
        (dofs > 0 && (waypoints.len() / dofs) * dofs == waypoints.len()).then_some(Self { dofs, waypoints })
    }

    /// Joints per waypoint.
    pub fn dofs(&self) -> usize {
        self.dofs
    }

    /// Number of waypoints.
    pub fn len(&self) -> usize {
        self.waypoints.len() / self.dofs
    }

    /// `true` without waypoints.
    pub fn is_empty(&self) -> bool {
        self.waypoints.is_empty()
    }

    /// Waypoint `i`.
    pub fn waypoint(&self, i: usize) -> &[Real] {
        &self.waypoints[i * self.dofs..(i + 1) * self.dofs]
    }

    /// All waypoints, row-major.
    pub fn as_slice(&self) -> &[Real] {
        &self.waypoints
    }

    /// Euclidean joint-space length [rad].
    pub fn length_rad(&self) -> Real {
        (1..self.len()).map(|i| distance(self.waypoint(i - 1), self.waypoint(i))).sum()
    }
}

/// Euclidean distance between two joint vectors [rad].
pub(crate) fn distance(a: &[Real], b: &[Real]) -> Real {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<Real>().sqrt()
}
