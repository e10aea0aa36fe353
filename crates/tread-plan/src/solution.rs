//! [`Solution`]: the best path found, and its independent validation.

use std::time::Instant;

use tread_core::{Plan, Trajectory};

use crate::problem::Problem;
use crate::tree::{NodeId, Tree};
use crate::{Outcome, TraceRow};

/// A path from the start into the goal.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The tree nodes from the root to the goal node.
    pub nodes: Vec<NodeId>,
    /// The whole plan from the start state.
    pub plan: Plan,
    /// Its cost as the tree accumulated it.
    pub cost: f64,
    /// The goal node's state as the tree stored it.
    pub end_state: Vec<f64>,
}

/// Why a solution failed validation: each one means a bug.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValidationError {
    /// Propagating the plan from the start failed.
    #[error("replaying the plan fails: {0}")]
    Propagation(String),
    /// A state of the replay is invalid in the world.
    #[error("replayed state {0} is invalid in the world")]
    Invalid(usize),
    /// The replay ends outside the goal.
    #[error("replay ends {distance_m:.3} m outside the goal")]
    NotInGoal {
        /// Distance to the goal disk.
        distance_m: f64,
    },
    /// The replay's end state differs from the tree's.
    #[error("replay ends at a different state: number {index} is {replayed}, the tree has {stored}")]
    EndState {
        /// Which number.
        index: usize,
        /// Replayed value.
        replayed: f64,
        /// Stored value.
        stored: f64,
    },
    /// The replay's cost differs from the tree's.
    #[error("replay costs {replayed}, the tree says {stored}")]
    Cost {
        /// Replayed cost.
        replayed: f64,
        /// Tree's cost.
        stored: f64,
    },
}

impl Solution {
    /// The solution ending at `node`.
    pub fn from_tree(tree: &Tree, node: NodeId, control_dim: usize) -> Self {
        let nodes = tree.path_to(node);
        let mut plan = Plan::new(control_dim);
        for &n in &nodes[1..] {
            tree.append_edge_plan(n, &mut plan);
        }
        Solution { nodes, plan, cost: tree.node(node).g, end_state: tree.state(node).to_vec() }
    }

    /// Replays the plan from the problem's start through a fresh propagator and checks the
    /// result against the tree: every state valid in the world, the end in the goal, the same
    /// end state (to 1e-9, relative) and the same cost (to 1e-9, relative). Returns the replayed
    /// trajectory.
    ///
    /// # Errors
    /// The first disagreement.
    pub fn validate(&self, problem: &Problem) -> Result<Trajectory, ValidationError> {
        let sys = &*problem.system;
        let mut traj = Trajectory::default();
        sys.propagator()
            .propagate(&problem.start, &self.plan, &mut traj)
            .map_err(|e| ValidationError::Propagation(e.to_string()))?;
        if let Some(i) = problem.validity.first_invalid(sys, &traj) {
            return Err(ValidationError::Invalid(i));
        }
        let end = traj.last().expect("replay has a start state");
        let pose = sys.pose(end);
        if !problem.goal.contains(&pose) {
            return Err(ValidationError::NotInGoal { distance_m: problem.goal.distance(&pose) });
        }
        for (i, (&r, &s)) in end.iter().zip(&self.end_state).enumerate() {
            if (r - s).abs() > 1e-9 * r.abs().max(s.abs()).max(1.0) {
                return Err(ValidationError::EndState { index: i, replayed: r, stored: s });
            }
        }
        let cost = problem.cost.trajectory_cost(sys, &traj);
        if (cost - self.cost).abs() > 1e-9 * cost.abs().max(1.0) {
            return Err(ValidationError::Cost { replayed: cost, stored: self.cost });
        }
        Ok(traj)
    }
}

/// What every planner starts from: the generator, a tree holding the root, the neighbour index
/// holding the root's position, a propagator and the book-keeping.
pub(crate) struct Start {
    pub rng: rand_chacha::ChaCha8Rng,
    pub tree: Tree,
    pub nn: crate::nn::NearestNeighbours,
    pub root_stored_at: [f64; 2],
    pub propagator: Box<dyn tread_core::Propagator>,
    pub run: Run,
    pub control_dim: usize,
}

impl Start {
    pub fn new(problem: &Problem, seed: u64) -> Self {
        use rand::SeedableRng;
        let sys = &*problem.system;
        let control_dim = sys.control_bounds().dim();
        let mut tree = Tree::new(sys.state_dim(), control_dim);
        let p0 = sys.pose(&problem.start);
        let root = tree.add_root(
            &problem.start,
            p0,
            problem.heuristic.cost_to_go(&p0),
            problem.bound.cost_to_go(&p0),
            problem.goal.contains(&p0),
        );
        let mut nn = crate::nn::NearestNeighbours::new();
        let root_stored_at = nn.insert([p0.x, p0.y], root.0);
        let mut run = Run::new();
        run.offer(&tree, root);
        Start {
            rng: rand_chacha::ChaCha8Rng::seed_from_u64(seed),
            tree,
            nn,
            root_stored_at,
            propagator: sys.propagator(),
            run,
            control_dim,
        }
    }
}

/// Book-keeping shared by the planners: time, iterations, best solution and the trace.
pub(crate) struct Run {
    start: Instant,
    pub iterations: u64,
    pub propagations: u64,
    pub best: Option<(f64, NodeId)>,
    pub trace: Vec<TraceRow>,
}

impl Run {
    pub fn new() -> Self {
        Run { start: Instant::now(), iterations: 0, propagations: 0, best: None, trace: Vec::new() }
    }

    pub fn best_cost(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |b| b.0)
    }

    pub fn done(&self, stop: &crate::StopCondition) -> bool {
        stop.reached(self.iterations, self.start.elapsed(), self.best.is_some())
    }

    /// Records a node in the goal; returns whether it improved the best.
    pub fn offer(&mut self, tree: &Tree, node: NodeId) -> bool {
        let n = tree.node(node);
        if n.in_goal && n.g < self.best_cost() {
            self.best = Some((n.g, node));
            self.trace.push(TraceRow {
                time_secs: self.start.elapsed().as_secs_f64(),
                iteration: self.iterations,
                best_cost: n.g,
                nodes: tree.len(),
            });
            return true;
        }
        false
    }

    /// Reports a new node to the observer and offers it as a solution.
    pub fn added(&mut self, tree: &Tree, id: NodeId, observer: &mut dyn crate::Observer) {
        observer.node_added(tree, id, self.iterations);
        if self.offer(tree, id) {
            observer.solution_improved(tree, id, tree.node(id).g, self.iterations);
        }
    }

    pub fn finish(mut self, tree: Tree, control_dim: usize) -> Outcome {
        let elapsed = self.start.elapsed().as_secs_f64();
        self.trace.push(TraceRow {
            time_secs: elapsed,
            iteration: self.iterations,
            best_cost: self.best_cost(),
            nodes: tree.len(),
        });
        let solution = self.best.map(|(_, n)| Solution::from_tree(&tree, n, control_dim));
        Outcome {
            tree,
            solution,
            trace: self.trace,
            iterations: self.iterations,
            elapsed_secs: elapsed,
            propagations: self.propagations,
        }
    }
}
