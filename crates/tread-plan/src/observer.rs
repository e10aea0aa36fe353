//! [`Observer`]: what a planner reports while it runs.

use crate::tree::{NodeId, Tree};

/// Planner events. Every method has an empty default; `()` observes nothing.
pub trait Observer {
    /// A node was added (its edge's poses are in `tree`, see [`Observer::reads_edge_poses`]).
    fn node_added(&mut self, _tree: &Tree, _node: NodeId, _iteration: u64) {}
    /// A better solution was found, ending at `node`.
    fn solution_improved(&mut self, _tree: &Tree, _node: NodeId, _cost: f64, _iteration: u64) {}
    /// An iteration finished.
    fn iteration_done(&mut self, _iteration: u64, _nodes: usize) {}
    /// Whether [`Observer::node_added`] or [`Observer::solution_improved`] read the tree's edge
    /// poses ([`Tree::edge_poses`]) while the tree grows. If not, a planner may leave them out of
    /// the tree of a system that is cheap to propagate and propagate them again when they are
    /// first read after the run ([`Tree::with_poses_on_demand`]). The default, true, is always
    /// correct; an observer that answers false and reads them anyway gets the right poses at the
    /// price of propagating the tree again at each read.
    fn reads_edge_poses(&self) -> bool {
        true
    }
    /// Bytes the observer holds for the run (an event log, a recorder's buffers), which the
    /// planner counts toward its memory budget. Default 0.
    fn held_bytes(&self) -> usize {
        0
    }
}

impl Observer for () {
    fn reads_edge_poses(&self) -> bool {
        false
    }
}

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
    fn reads_edge_poses(&self) -> bool {
        false
    }
    fn held_bytes(&self) -> usize {
        self.nodes.len() * std::mem::size_of::<(NodeId, u64)>()
            + self.improvements.len() * std::mem::size_of::<(usize, NodeId, f64, u64)>()
    }
    fn node_added(&mut self, _tree: &Tree, node: NodeId, iteration: u64) {
        self.nodes.push((node, iteration));
    }
    fn solution_improved(&mut self, _tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.improvements.push((self.nodes.len(), node, cost, iteration));
    }
}
