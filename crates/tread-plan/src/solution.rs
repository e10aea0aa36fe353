//! [`Solution`]: the best path found, and its independent validation.

use tread_core::{Plan, Trajectory};

use crate::finish::Finish;
use crate::problem::Problem;
use crate::tree::{NodeId, Tree};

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
    /// The replay ends farther from the goal pose than its tolerance.
    #[error("replay ends {distance:.4} from the goal pose (tolerance {tolerance})")]
    PoseNotReached {
        /// Weighted distance ([`crate::GoalPose::distance`]).
        distance: f64,
        /// The tolerance.
        tolerance: f64,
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

    /// The solution that follows the tree to `finish.from`, then the finisher's controls.
    pub fn finished(tree: &Tree, finish: &Finish, control_dim: usize) -> Self {
        let nodes = tree.path_to(finish.from);
        let mut plan = Plan::new(control_dim);
        for &n in &nodes[1..] {
            tree.append_edge_plan(n, &mut plan);
        }
        plan.extend(&finish.plan);
        let end_state = finish.traj.last().expect("a finished path has states").to_vec();
        Solution { nodes, plan, cost: tree.node(finish.from).g + finish.cost, end_state }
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
        if let Some(goal) = &problem.pose_goal {
            if !goal.reached(sys, end) {
                return Err(ValidationError::PoseNotReached {
                    distance: goal.distance(sys, end),
                    tolerance: goal.tolerance,
                });
            }
        } else if !problem.goal.contains(&pose) {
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
