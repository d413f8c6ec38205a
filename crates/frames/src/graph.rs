//! A fixed-capacity tree of named frames with static or time-stamped edges.
//!
//! Every frame but a root has one parent and an edge `parent_from_frame`. A static edge holds
//! one transform valid at all times. A time-stamped edge holds the last [`HISTORY_LEN`]
//! transforms with strictly increasing stamps; a lookup between two stamps interpolates
//! (translation linearly, rotation along the great circle), a lookup up to
//! `max_extrapolation_s` after the newest stamp holds the newest transform, and anything else
//! is [`FrameError::TimeOutOfRange`].
//!
//! [`FrameGraph::lookup`] finds the lowest common ancestor of the two frames and composes
//! only the edges on the path between them, so edges above it need no data at that time.
//! Frames cannot be re-parented, so the graph is a forest by construction.
//!
//! Storage is inline: adding frames, setting transforms and lookups never allocate.
use crate::error::MAX_NAME_LEN;
use crate::{se3, FrameError, FrameName, Pose, Real};

/// Most frames a graph holds.
pub const MAX_FRAMES: usize = 32;
/// Time-stamped transforms kept per edge.
pub const HISTORY_LEN: usize = 16;

const _: () = assert!(MAX_NAME_LEN < 256 && MAX_FRAMES < 256);

/// A frame's index in its graph. Only meaningful for the graph that returned it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameId(u8);

impl FrameId {
    /// The index of the frame in its graph (0 for the first frame added).
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

#[derive(Clone, Copy)]
struct Stamped {
    t_s: Real,
    parent_from_frame: Pose,
}

// Every frame has room for a full history so that nothing is ever allocated (about 1 KiB per
// frame); boxing the large variant would defeat that.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy)]
enum Edge {
    Root,
    Static(Pose),
    Stamped {
        ring: [Stamped; HISTORY_LEN],
        /// Index of the oldest entry.
        head: usize,
        n_held: usize,
    },
}

#[derive(Clone, Copy)]
struct Frame {
    name: FrameName,
    parent: u8,
    edge: Edge,
}

/// A forest of frames; see the module docs.
#[derive(Clone)]
pub struct FrameGraph {
    frames: [Option<Frame>; MAX_FRAMES],
    n_frames: usize,
    max_extrapolation_s: Real,
}

impl std::fmt::Debug for FrameGraph {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut list = f.debug_list();
        for frame in self.frames.iter().flatten() {
            list.entry(&frame.name);
        }
        list.finish()
    }
}

fn check_pose(name: &'static str, pose: &Pose) -> Result<(), FrameError> {
    let q = pose.rotation.quaternion();
    for value in [pose.translation.x, pose.translation.y, pose.translation.z, q.w, q.i, q.j, q.k] {
        if !value.is_finite() {
            return Err(FrameError::InvalidValue { name, value });
        }
    }
    let norm = q.norm();
    if (norm - 1.0).abs() > 1e-6 {
        return Err(FrameError::InvalidValue { name: "rotation quaternion norm", value: norm });
    }
    Ok(())
}

impl FrameGraph {
    /// An empty graph. A lookup up to `max_extrapolation_s` (>= 0) after an edge's newest
    /// stamp returns that newest transform; later is an error.
    pub fn new(max_extrapolation_s: Real) -> Result<Self, FrameError> {
        if !(max_extrapolation_s.is_finite() && max_extrapolation_s >= 0.0) {
            return Err(FrameError::InvalidValue { name: "max_extrapolation_s", value: max_extrapolation_s });
        }
        Ok(Self { frames: [None; MAX_FRAMES], n_frames: 0, max_extrapolation_s })
    }

    /// Number of frames held.
    pub fn len(&self) -> usize {
        self.n_frames
    }

    /// `true` when no frame has been added.
    pub fn is_empty(&self) -> bool {
        self.n_frames == 0
    }

    /// Adds a root frame (one with no parent, such as `world`).
    pub fn add_root(&mut self, name: &str) -> Result<FrameId, FrameError> {
        self.push(name, None, Edge::Root)
    }

    /// Adds a frame fixed to `parent` by `parent_from_frame`.
    pub fn add_static(
        &mut self,
        name: &str,
        parent: FrameId,
        parent_from_frame: &Pose,
    ) -> Result<FrameId, FrameError> {
        check_pose("parent_from_frame", parent_from_frame)?;
        self.push(name, Some(parent), Edge::Static(*parent_from_frame))
    }

    /// Adds a frame that moves relative to `parent`; give it transforms with
    /// [`FrameGraph::set_transform`].
    pub fn add_stamped(&mut self, name: &str, parent: FrameId) -> Result<FrameId, FrameError> {
        let empty = Stamped { t_s: 0.0, parent_from_frame: Pose::identity() };
        self.push(name, Some(parent), Edge::Stamped { ring: [empty; HISTORY_LEN], head: 0, n_held: 0 })
    }

    fn push(&mut self, name: &str, parent: Option<FrameId>, edge: Edge) -> Result<FrameId, FrameError> {
        let name = FrameName::new(name).ok_or(FrameError::InvalidName { len: name.len() })?;
        if self.find(&name).is_some() {
            return Err(FrameError::DuplicateName { name });
        }
        let parent_idx = match parent {
            Some(id) => {
                self.frame(id)?;
                id.0
            }
            None => u8::MAX,
        };
        if self.n_frames == MAX_FRAMES {
            return Err(FrameError::Full { name, capacity: MAX_FRAMES });
        }
        let idx = self.n_frames;
        self.frames[idx] = Some(Frame { name, parent: parent_idx, edge });
        self.n_frames += 1;
        Ok(FrameId(idx as u8))
    }

    fn find(&self, name: &FrameName) -> Option<FrameId> {
        self.frames[..self.n_frames]
            .iter()
            .position(|f| f.as_ref().is_some_and(|f| f.name == *name))
            .map(|i| FrameId(i as u8))
    }

    fn frame(&self, id: FrameId) -> Result<&Frame, FrameError> {
        self.frames
            .get(id.index())
            .and_then(|f| f.as_ref())
            .ok_or(FrameError::UnknownFrame { name: FrameName::from_index(id.index()) })
    }

    /// The id of the frame called `name`.
    pub fn id(&self, name: &str) -> Result<FrameId, FrameError> {
        let key = FrameName::new(name).ok_or(FrameError::InvalidName { len: name.len() })?;
        self.find(&key).ok_or(FrameError::UnknownFrame { name: key })
    }

    /// The name of a frame.
    pub fn name(&self, id: FrameId) -> Result<FrameName, FrameError> {
        Ok(self.frame(id)?.name)
    }

    /// The parent of a frame, `None` for a root.
    pub fn parent(&self, id: FrameId) -> Result<Option<FrameId>, FrameError> {
        let frame = self.frame(id)?;
        Ok(match frame.edge {
            Edge::Root => None,
            _ => Some(FrameId(frame.parent)),
        })
    }

    /// Replaces the transform of a static edge.
    pub fn set_static(&mut self, id: FrameId, parent_from_frame: &Pose) -> Result<(), FrameError> {
        check_pose("parent_from_frame", parent_from_frame)?;
        let name = self.frame(id)?.name;
        let frame = self.frames[id.index()].as_mut().ok_or(FrameError::UnknownFrame { name })?;
        match &mut frame.edge {
            Edge::Static(pose) => {
                *pose = *parent_from_frame;
                Ok(())
            }
            Edge::Root => Err(wrong_kind(name, "a root", "a static frame")),
            Edge::Stamped { .. } => Err(wrong_kind(name, "time-stamped", "a static frame")),
        }
    }

    /// Appends `parent_from_frame` stamped `t_s` to a time-stamped edge. Stamps must increase
    /// strictly; when the history is full the oldest transform is dropped.
    pub fn set_transform(
        &mut self,
        id: FrameId,
        t_s: Real,
        parent_from_frame: &Pose,
    ) -> Result<(), FrameError> {
        if !t_s.is_finite() {
            return Err(FrameError::InvalidValue { name: "t_s", value: t_s });
        }
        check_pose("parent_from_frame", parent_from_frame)?;
        let frame = *self.frame(id)?;
        let parent_name = self.parent_name(&frame);
        let slot = self.frames[id.index()].as_mut().ok_or(FrameError::UnknownFrame { name: frame.name })?;
        match &mut slot.edge {
            Edge::Stamped { ring, head, n_held } => {
                if *n_held > 0 {
                    let newest = ring[(*head + *n_held - 1) % HISTORY_LEN].t_s;
                    if t_s <= newest {
                        return Err(FrameError::NonIncreasingTime {
                            frame: frame.name,
                            parent: parent_name,
                            t_s,
                            newest_s: newest,
                        });
                    }
                }
                let entry = Stamped { t_s, parent_from_frame: *parent_from_frame };
                if *n_held < HISTORY_LEN {
                    ring[(*head + *n_held) % HISTORY_LEN] = entry;
                    *n_held += 1;
                } else {
                    ring[*head] = entry;
                    *head = (*head + 1) % HISTORY_LEN;
                }
                Ok(())
            }
            Edge::Root => Err(wrong_kind(frame.name, "a root", "a time-stamped frame")),
            Edge::Static(_) => Err(wrong_kind(frame.name, "static", "a time-stamped frame")),
        }
    }

    fn parent_name(&self, frame: &Frame) -> FrameName {
        self.frames.get(frame.parent as usize).and_then(|p| p.as_ref()).map_or(frame.name, |p| p.name)
    }

    /// The transform `parent_from_frame` of one edge at `t_s`.
    fn edge_at(&self, frame: &Frame, t_s: Real) -> Result<Pose, FrameError> {
        match &frame.edge {
            Edge::Root => Ok(Pose::identity()),
            Edge::Static(pose) => Ok(*pose),
            Edge::Stamped { ring, head, n_held } => {
                let parent = self.parent_name(frame);
                if *n_held == 0 {
                    return Err(FrameError::NoData { frame: frame.name, parent });
                }
                let at = |k: usize| &ring[(*head + k) % HISTORY_LEN];
                let oldest = at(0);
                let newest = at(*n_held - 1);
                if t_s >= newest.t_s {
                    if t_s - newest.t_s <= self.max_extrapolation_s {
                        return Ok(newest.parent_from_frame);
                    }
                } else if t_s >= oldest.t_s {
                    // Last entry with stamp <= t_s; n_held is small, so a linear scan is fine.
                    let mut k = 0;
                    while k + 1 < *n_held && at(k + 1).t_s <= t_s {
                        k += 1;
                    }
                    let a = at(k);
                    let b = at(k + 1);
                    let s = (t_s - a.t_s) / (b.t_s - a.t_s);
                    return Ok(se3::interpolate(&a.parent_from_frame, &b.parent_from_frame, s));
                }
                Err(FrameError::TimeOutOfRange {
                    frame: frame.name,
                    parent,
                    t_s,
                    oldest_s: oldest.t_s,
                    newest_s: newest.t_s,
                })
            }
        }
    }

    /// `ancestor_from_frame` along the parent chain, stopping at `ancestor`.
    fn chain(&self, ancestor: u8, from: u8, t_s: Real) -> Result<Pose, FrameError> {
        let mut ancestor_from_frame = Pose::identity();
        let mut idx = from;
        // The chain is at most MAX_FRAMES long; the bound guards against a corrupted graph.
        for _ in 0..MAX_FRAMES {
            if idx == ancestor {
                return Ok(ancestor_from_frame);
            }
            let frame = self.frame(FrameId(idx))?;
            ancestor_from_frame = self.edge_at(frame, t_s)? * ancestor_from_frame;
            idx = frame.parent;
        }
        Err(FrameError::UnknownFrame { name: FrameName::from_index(ancestor as usize) })
    }

    /// The transform `a_from_b` at time `t_s`: maps coordinates in `b` to coordinates in `a`.
    pub fn lookup(&self, a: FrameId, b: FrameId, t_s: Real) -> Result<Pose, FrameError> {
        if !t_s.is_finite() {
            return Err(FrameError::InvalidValue { name: "t_s", value: t_s });
        }
        let a_name = self.frame(a)?.name;
        let b_name = self.frame(b)?.name;
        // Mark the ancestors of a (a included), then walk up from b to the first marked frame.
        let mut is_ancestor_of_a = [false; MAX_FRAMES];
        let mut idx = a.0;
        for _ in 0..MAX_FRAMES {
            is_ancestor_of_a[idx as usize] = true;
            let frame = self.frame(FrameId(idx))?;
            if matches!(frame.edge, Edge::Root) {
                break;
            }
            idx = frame.parent;
        }
        let mut common = None;
        let mut idx = b.0;
        for _ in 0..MAX_FRAMES {
            if is_ancestor_of_a[idx as usize] {
                common = Some(idx);
                break;
            }
            let frame = self.frame(FrameId(idx))?;
            if matches!(frame.edge, Edge::Root) {
                break;
            }
            idx = frame.parent;
        }
        let common = common.ok_or(FrameError::Disconnected { a: a_name, b: b_name })?;
        let common_from_a = self.chain(common, a.0, t_s)?;
        let common_from_b = self.chain(common, b.0, t_s)?;
        Ok(common_from_a.inverse() * common_from_b)
    }

    /// [`FrameGraph::lookup`] by frame names.
    pub fn lookup_by_name(&self, a: &str, b: &str, t_s: Real) -> Result<Pose, FrameError> {
        self.lookup(self.id(a)?, self.id(b)?, t_s)
    }

    /// The span `[oldest_s, newest_s]` of stamps held by a time-stamped edge, `None` when it
    /// holds none or the frame is static or a root.
    pub fn stamp_span(&self, id: FrameId) -> Result<Option<(Real, Real)>, FrameError> {
        Ok(match &self.frame(id)?.edge {
            Edge::Stamped { ring, head, n_held } if *n_held > 0 => {
                Some((ring[*head].t_s, ring[(*head + *n_held - 1) % HISTORY_LEN].t_s))
            }
            _ => None,
        })
    }
}

fn wrong_kind(frame: FrameName, actual: &'static str, expected: &'static str) -> FrameError {
    FrameError::WrongKind { frame, actual, expected }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{so3, Vec3};
    use nalgebra::Translation3;

    fn pose(x: Real, y: Real, z: Real, phi: Vec3) -> Pose {
        Pose::from_parts(Translation3::new(x, y, z), so3::exp(&phi))
    }

    fn close(a: &Pose, b: &Pose) -> bool {
        (a.translation.vector - b.translation.vector).norm() < 1e-12
            && a.rotation.angle_to(&b.rotation) < 1e-12
    }

    #[test]
    fn composes_the_paper_chain() -> Result<(), FrameError> {
        let mut graph = FrameGraph::new(0.0)?;
        let world = graph.add_root("world")?;
        let world_from_robot = pose(1.0, 2.0, 0.0, Vec3::new(0.0, 0.0, 0.3));
        let robot_from_camera = pose(0.1, 0.0, 1.2, Vec3::new(0.2, -0.1, 0.0));
        let camera_from_object = pose(0.0, 0.1, 0.8, Vec3::new(-0.5, 0.3, 1.0));
        let object_from_grasp = pose(0.0, 0.0, 0.05, Vec3::new(3.0, 0.0, 0.0));
        let robot = graph.add_static("robot", world, &world_from_robot)?;
        let camera = graph.add_static("camera", robot, &robot_from_camera)?;
        let object = graph.add_stamped("object", camera)?;
        graph.set_transform(object, 0.0, &camera_from_object)?;
        graph.set_transform(object, 1.0, &camera_from_object)?;
        let grasp = graph.add_static("grasp", object, &object_from_grasp)?;
        let expected = world_from_robot * robot_from_camera * camera_from_object * object_from_grasp;
        assert!(close(&graph.lookup(world, grasp, 0.5)?, &expected));
        assert!(close(&graph.lookup(grasp, world, 0.5)?, &expected.inverse()));
        // Between siblings' descendants: only the path through the common ancestor is used.
        let robot_from_grasp = graph.lookup(robot, grasp, 0.25)?;
        assert!(close(&robot_from_grasp, &(robot_from_camera * camera_from_object * object_from_grasp)));
        assert!(close(&graph.lookup(camera, camera, 7.0)?, &Pose::identity()));
        Ok(())
    }

    #[test]
    fn interpolates_between_stamps() -> Result<(), FrameError> {
        let mut graph = FrameGraph::new(0.05)?;
        let robot = graph.add_root("robot")?;
        let object = graph.add_stamped("object", robot)?;
        let a = pose(0.0, 0.0, 0.0, Vec3::zeros());
        let b = pose(1.0, 0.0, 0.0, Vec3::new(0.0, 0.0, 1.0));
        graph.set_transform(object, 1.0, &a)?;
        graph.set_transform(object, 2.0, &b)?;
        let mid = graph.lookup(robot, object, 1.5)?;
        assert!(close(&mid, &pose(0.5, 0.0, 0.0, Vec3::new(0.0, 0.0, 0.5))));
        // Hold within the extrapolation tolerance, error beyond it and before the oldest.
        assert!(close(&graph.lookup(robot, object, 2.04)?, &b));
        assert!(matches!(graph.lookup(robot, object, 2.06), Err(FrameError::TimeOutOfRange { .. })));
        assert!(matches!(graph.lookup(robot, object, 0.9), Err(FrameError::TimeOutOfRange { .. })));
        Ok(())
    }

    #[test]
    fn reports_errors() -> Result<(), FrameError> {
        let mut graph = FrameGraph::new(0.0)?;
        let world = graph.add_root("world")?;
        let other = graph.add_root("other_world")?;
        let object = graph.add_stamped("object", world)?;
        assert!(matches!(graph.lookup(world, object, 0.0), Err(FrameError::NoData { .. })));
        graph.set_transform(object, 1.0, &Pose::identity())?;
        let err = graph.set_transform(object, 1.0, &Pose::identity());
        assert!(matches!(err, Err(FrameError::NonIncreasingTime { .. })));
        assert_eq!(
            err.map_err(|e| e.to_string()).err().as_deref(),
            Some("transform `world_from_object` stamped 1 s is not newer than the last one at 1 s")
        );
        assert!(matches!(graph.lookup(world, other, 1.0), Err(FrameError::Disconnected { .. })));
        assert!(matches!(graph.add_root("world"), Err(FrameError::DuplicateName { .. })));
        assert!(matches!(graph.id("nope"), Err(FrameError::UnknownFrame { .. })));
        assert!(matches!(graph.lookup(world, FrameId(30), 1.0), Err(FrameError::UnknownFrame { .. })));
        assert!(matches!(
            graph.set_transform(world, 2.0, &Pose::identity()),
            Err(FrameError::WrongKind { .. })
        ));
        assert!(matches!(
            graph.set_transform(object, Real::NAN, &Pose::identity()),
            Err(FrameError::InvalidValue { .. })
        ));
        let nan_pose = pose(Real::NAN, 0.0, 0.0, Vec3::zeros());
        assert!(matches!(graph.add_static("bad", world, &nan_pose), Err(FrameError::InvalidValue { .. })));
        assert!(matches!(graph.add_root(""), Err(FrameError::InvalidName { .. })));
        for i in graph.len()..MAX_FRAMES {
            let name = format!("f{i}");
            graph.add_root(&name)?;
        }
        assert!(matches!(graph.add_root("one_more"), Err(FrameError::Full { .. })));
        Ok(())
    }

    #[test]
    fn history_drops_the_oldest() -> Result<(), FrameError> {
        let mut graph = FrameGraph::new(0.0)?;
        let robot = graph.add_root("robot")?;
        let object = graph.add_stamped("object", robot)?;
        for k in 0..(HISTORY_LEN + 5) {
            let t_s = k as Real * 0.1;
            graph.set_transform(object, t_s, &pose(t_s, 0.0, 0.0, Vec3::zeros()))?;
        }
        let (oldest, newest) = graph.stamp_span(object)?.unwrap_or((0.0, 0.0));
        assert!((oldest - 0.5).abs() < 1e-12 && (newest - 2.0).abs() < 1e-12);
        let p = graph.lookup(robot, object, 1.23)?;
        assert!((p.translation.x - 1.23).abs() < 1e-12);
        Ok(())
    }

    #[test]
    fn id_names() {
        assert_eq!(FrameName::from_index(0).as_str(), "#0");
        assert_eq!(FrameName::from_index(1234).as_str(), "#1234");
    }
}
