//! RRT-Connect (Kuffner and LaValle 2000) in joint space, followed by shortcutting.
//!
//! Two trees grow from the start and the goal. Each iteration samples a configuration
//! uniformly within the joint limits, extends one tree one step toward it, and then tries to
//! connect the other tree to the new node by repeated steps; then the trees swap roles. Every
//! edge is checked with the swept path check of `lissom-collision`, which proves the whole
//! straight segment clear (not only sampled points along it). The budget is a number of
//! iterations, never a clock, so a seed reproduces a plan exactly.

use lissom_kinematics::MAX_DOFS;
use lissom_math::Real;

use crate::error::PlanError;
use crate::path::{distance, JointPath};
use crate::problem::{PathPlanner, PlanningProblem};
use crate::rng::Rng;
use crate::shortcut::shortcut_path;

/// Settings of [`RrtConnect`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RrtConnectConfig {
    /// Seed of the random generator.
    pub seed: u64,
    /// Largest number of sample-extend-connect iterations.
    pub max_iterations: usize,
    /// Longest tree edge, Euclidean in joint space [rad].
    pub step_rad: Real,
    /// Shortcut attempts on the found path (0: return the raw tree path).
    pub shortcut_iterations: usize,
}

impl RrtConnectConfig {
    /// 5000 iterations, 0.3 rad steps, 200 shortcut attempts, with the given seed.
    pub fn with_seed(seed: u64) -> Self {
        Self { seed, max_iterations: 5000, step_rad: 0.3, shortcut_iterations: 200 }
    }
}

/// The RRT-Connect planner.
#[derive(Debug, Clone)]
pub struct RrtConnect {
    /// Its settings.
    pub config: RrtConnectConfig,
}

impl RrtConnect {
    /// A planner with these settings.
    pub fn new(config: RrtConnectConfig) -> Self {
        Self { config }
    }
}

/// Nodes and parent links of one tree.
struct Tree {
    dofs: usize,
    nodes: Vec<[Real; MAX_DOFS]>,
    parents: Vec<usize>,
}

impl Tree {
    fn new(root: &[Real]) -> Self {
        let mut q = [0.0; MAX_DOFS];
        q[..root.len()].copy_from_slice(root);
        Self { dofs: root.len(), nodes: vec![q], parents: vec![0] }
    }

    fn q(&self, i: usize) -> &[Real] {
        &self.nodes[i][..self.dofs]
    }

    /// Nearest node by a linear scan (trees stay small: thousands of nodes at most).
    fn nearest(&self, q: &[Real]) -> usize {
        let mut best = (Real::INFINITY, 0);
        for i in 0..self.nodes.len() {
            let d = distance(self.q(i), q);
            if d < best.0 {
                best = (d, i);
            }
        }
        best.1
    }

    fn push(&mut self, q: &[Real], parent: usize) -> usize {
        let mut node = [0.0; MAX_DOFS];
        node[..self.dofs].copy_from_slice(q);
        self.nodes.push(node);
        self.parents.push(parent);
        self.nodes.len() - 1
    }

    /// Root to `i`.
    fn path_to(&self, mut i: usize) -> Vec<[Real; MAX_DOFS]> {
        let mut out = vec![self.nodes[i]];
        while i != 0 {
            i = self.parents[i];
            out.push(self.nodes[i]);
        }
        out.reverse();
        out
    }
}

enum Extend {
    /// The target itself was added.
    Reached(usize),
    /// A node one step toward the target was added.
    Advanced(usize),
    /// The step toward the target is not clear.
    Trapped,
}

/// One step of at most `step_rad` from the nearest node toward `target`.
fn extend(
    tree: &mut Tree,
    target: &[Real],
    step_rad: Real,
    problem: &PlanningProblem<'_>,
) -> Result<Extend, PlanError> {
    let near = tree.nearest(target);
    let gap = distance(tree.q(near), target);
    let mut q = [0.0; MAX_DOFS];
    let reached = gap <= step_rad;
    for j in 0..tree.dofs {
        let from = tree.nodes[near][j];
        q[j] = if reached { target[j] } else { from + (target[j] - from) * (step_rad / gap) };
    }
    let q = &q[..tree.dofs];
    if !problem.segment_is_clear(tree.q(near), q)? {
        return Ok(Extend::Trapped);
    }
    let added = tree.push(q, near);
    Ok(if reached { Extend::Reached(added) } else { Extend::Advanced(added) })
}

impl PathPlanner for RrtConnect {
    fn plan_path(&mut self, problem: &PlanningProblem<'_>) -> Result<JointPath, PlanError> {
        let config = self.config;
        if !(config.step_rad.is_finite() && config.step_rad > 0.0) {
            return Err(PlanError::InvalidConfig {
                field: "step_rad",
                value: config.step_rad,
                rule: "finite and > 0",
            });
        }
        problem.check()?;
        let dofs = problem.arm.dofs();
        let mut rng = Rng::new(config.seed);
        // The direct segment is the shortest possible answer; try it before growing trees.
        if problem.segment_is_clear(problem.start, problem.goal)? {
            let path = JointPath::new(dofs, [problem.start, problem.goal].concat());
            return path.ok_or(PlanError::WrongLength {
                field: "start",
                expected: dofs,
                actual: problem.start.len(),
            });
        }
        let mut trees = [Tree::new(problem.start), Tree::new(problem.goal)];
        let mut sample = [0.0; MAX_DOFS];
        for iteration in 0..config.max_iterations {
            for (j, s) in sample.iter_mut().enumerate().take(dofs) {
                let (lo, hi) = problem.sampling_bounds(j);
                *s = rng.uniform(lo, hi);
            }
            // Even iterations grow the start tree toward the sample, odd ones the goal tree.
            let (grow, other) = if iteration % 2 == 0 { (0, 1) } else { (1, 0) };
            let new = match extend(&mut trees[grow], &sample[..dofs], config.step_rad, problem)? {
                Extend::Trapped => continue,
                Extend::Reached(i) | Extend::Advanced(i) => i,
            };
            let new_q: Vec<Real> = trees[grow].q(new).to_vec();
            // Connect: step the other tree toward the new node until it arrives or is stuck.
            loop {
                match extend(&mut trees[other], &new_q, config.step_rad, problem)? {
                    Extend::Advanced(_) => continue,
                    Extend::Trapped => break,
                    Extend::Reached(meet) => {
                        let (from_start, from_goal) = if grow == 0 { (new, meet) } else { (meet, new) };
                        let mut nodes = trees[0].path_to(from_start);
                        let mut back = trees[1].path_to(from_goal);
                        back.reverse();
                        // The meeting configuration appears at the end of one list and the
                        // start of the other.
                        nodes.extend(back.into_iter().skip(1));
                        let flat: Vec<Real> = nodes.iter().flat_map(|n| n[..dofs].iter().copied()).collect();
                        let raw = JointPath::new(dofs, flat).ok_or(PlanError::NoPathFound {
                            iterations: iteration + 1,
                            nodes: trees[0].nodes.len() + trees[1].nodes.len(),
                        })?;
                        return shortcut_path(problem, &raw, config.shortcut_iterations, &mut rng);
                    }
                }
            }
        }
        Err(PlanError::NoPathFound {
            iterations: config.max_iterations,
            nodes: trees[0].nodes.len() + trees[1].nodes.len(),
        })
    }
}
