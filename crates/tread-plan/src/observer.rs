//! [`Observer`]: what a planner reports while it runs.

use crate::tree::{NodeId, Tree};

/// Planner events. Every method has an empty default; `()` observes nothing.
pub trait Observer {
    /// A node was added (its edge's poses are in `tree`).
    fn node_added(&mut self, _tree: &Tree, _node: NodeId, _iteration: u64) {}
    /// A better solution was found, ending at `node`.
    fn solution_improved(&mut self, _tree: &Tree, _node: NodeId, _cost: f64, _iteration: u64) {}
    /// An iteration finished.
    fn iteration_done(&mut self, _iteration: u64, _nodes: usize) {}
}

impl Observer for () {}
