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

/// Records a run's events (which iteration added each node, and each improved solution) so that
/// they can be replayed into another [`Observer`] once the run is over: a recording written after
/// the run holds what a recording made during it would. Eight to sixteen bytes per node.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventLog {
    /// The nodes in the order they were added, with the iteration that added each.
    pub nodes: Vec<(NodeId, u64)>,
    /// The improved solutions: how many nodes had been added before it, the goal node, its cost
    /// and the iteration.
    pub improvements: Vec<(usize, NodeId, f64, u64)>,
}

impl EventLog {
    /// Replays the events, in their order, into `observer`, over the run's final `tree` (trees
    /// only grow, so every node and edge an event names is in it as it was then).
    pub fn replay(&self, tree: &Tree, observer: &mut dyn Observer) {
        let mut next = self.improvements.iter().peekable();
        for (k, &(node, iteration)) in self.nodes.iter().enumerate() {
            while let Some(&&(before, goal, cost, it)) = next.peek() {
                if before > k {
                    break;
                }
                observer.solution_improved(tree, goal, cost, it);
                next.next();
            }
            observer.node_added(tree, node, iteration);
        }
        for &(_, goal, cost, it) in next {
            observer.solution_improved(tree, goal, cost, it);
        }
    }
}

impl Observer for EventLog {
    fn node_added(&mut self, _tree: &Tree, node: NodeId, iteration: u64) {
        self.nodes.push((node, iteration));
    }
    fn solution_improved(&mut self, _tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.improvements.push((self.nodes.len(), node, cost, iteration));
    }
}
