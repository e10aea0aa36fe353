//! [`Observer`]: what a planner reports while it runs.

use crate::tree::{NodeId, Remap, Tree};

/// Planner events. Every method has an empty default; `()` observes nothing.
pub trait Observer {
    /// A node was added (its edge's poses are in `tree`, see [`Observer::reads_edge_poses`]).
    fn node_added(&mut self, _tree: &Tree, _node: NodeId, _iteration: u64) {}
    /// A better solution was found, ending at `node`.
    fn solution_improved(&mut self, _tree: &Tree, _node: NodeId, _cost: f64, _iteration: u64) {}
    /// An iteration finished.
    fn iteration_done(&mut self, _iteration: u64, _nodes: usize) {}
    /// The planner removed the nodes that could no longer lead to a cheaper solution
    /// ([`crate::Reclaim`]): `tree` is the tree after, and `remap` says where each node went (or
    /// that it is gone). An observer that keeps node ids renumbers them here; the default does
    /// nothing.
    fn reclaimed(&mut self, _tree: &Tree, _remap: &Remap) {}
    /// The run's tree is another one than the tree this observer was told about: a
    /// [`crate::Portfolio`] reports its first tree's events as it grows, and, when another tree
    /// holds the cheapest solution and is the outcome's, hands over that `tree` with its events
    /// when the run ends. An observer that keeps node ids or events (an [`EventLog`] for a
    /// recording made afterwards) takes them from here; the default does nothing.
    fn tree_replaced(&mut self, _tree: &Tree, _events: &EventLog) {}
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
/// the run holds what a recording made during it would, for the nodes still in the tree (a run
/// that reclaimed nodes, [`crate::Reclaim`], keeps the events of the nodes it kept, and the
/// improvements whose goal node it kept). Eight to sixteen bytes per node.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EventLog {
    /// The nodes in the order they were added, with the iteration that added each.
    pub nodes: Vec<(NodeId, u64)>,
    /// The improved solutions: how many nodes had been added before it, the goal node, its cost
    /// and the iteration.
    pub improvements: Vec<(usize, NodeId, f64, u64)>,
}

impl EventLog {
    /// Replays the events, in their order, into `observer`, over the run's final `tree` (a tree
    /// only grows between reclaims, and a reclaim renumbers the log, so every node and edge an
    /// event names is in it as it was then).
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
    fn reclaimed(&mut self, _tree: &Tree, remap: &Remap) {
        // the improvements' positions count the node events before them, kept ones only now
        let mut kept_before = Vec::with_capacity(self.nodes.len() + 1);
        let mut kept = 0;
        for &(n, _) in &self.nodes {
            kept_before.push(kept);
            kept += usize::from(remap.get(n).is_some());
        }
        kept_before.push(kept);
        self.nodes.retain_mut(|(n, _)| remap.get(*n).map(|m| *n = m).is_some());
        self.improvements.retain_mut(|(before, n, _, _)| {
            *before = kept_before[(*before).min(kept_before.len() - 1)];
            remap.get(*n).map(|m| *n = m).is_some()
        });
    }
    fn solution_improved(&mut self, _tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.improvements.push((self.nodes.len(), node, cost, iteration));
    }
    fn tree_replaced(&mut self, _tree: &Tree, events: &EventLog) {
        self.clone_from(events);
    }
}

#[cfg(test)]
mod tests {
    use tread_core::{Plan, Pose2};

    use super::*;

    #[test]
    fn a_reclaim_renumbers_the_log_and_drops_the_events_of_the_nodes_removed() {
        // a chain 0 → 1 → 2 → 3 → 4 → 5, and 6 off the root; solutions at 3 (after node 3 was
        // added) and 5
        let mut tree = Tree::new(1, 1);
        tree.add_root(&[0.0], Pose2::default(), 0.0, 0.0, false);
        let mut plan = Plan::new(1);
        plan.push(&[1.0], 1);
        let mut log = EventLog::default();
        for i in 1..=6u32 {
            let parent = if i == 6 { NodeId(0) } else { NodeId(i - 1) };
            let id =
                tree.add(parent, &[f64::from(i)], Pose2::default(), &plan, std::iter::empty(), 1.0, 0.0, 0.0, false);
            log.node_added(&tree, id, u64::from(i));
            if i == 3 || i == 5 {
                log.solution_improved(&tree, id, f64::from(i), u64::from(i));
            }
        }
        // keep the root, the chain up to 2, and 6: nodes 3, 4 and 5 go (and the improvements
        // ending there)
        let keep = [true, true, true, false, false, false, true];
        let remap = tree.retain(&keep);
        log.reclaimed(&tree, &remap);
        assert_eq!(log.nodes, vec![(NodeId(1), 1), (NodeId(2), 2), (NodeId(3), 6)]);
        assert!(log.improvements.is_empty());
        // one kept: the improvement at node 2 (added second) stays, after the two nodes before it
        let mut tree = Tree::new(1, 1);
        tree.add_root(&[0.0], Pose2::default(), 0.0, 0.0, false);
        let mut log = EventLog::default();
        for i in 1..=3u32 {
            let id =
                tree.add(NodeId(0), &[f64::from(i)], Pose2::default(), &plan, std::iter::empty(), 1.0, 0.0, 0.0, false);
            log.node_added(&tree, id, u64::from(i));
            if i == 2 {
                log.solution_improved(&tree, id, 2.0, 2);
            }
        }
        let remap = tree.retain(&[true, false, true, true]);
        log.reclaimed(&tree, &remap);
        assert_eq!(log.nodes, vec![(NodeId(1), 2), (NodeId(2), 3)]);
        assert_eq!(log.improvements, vec![(1, NodeId(1), 2.0, 2)]);
    }
}
