//! `greedy`: greedy best-first search over any expansion, written outside `tread-plan` with its
//! public kit ([`tread_plan::kit`]) and registered by one line in [`super::PLANNERS`], as
//! ARCHITECTURE.md's recipe for a new planner says.
//!
//! It expands the open node of lowest h (the field's cost-to-go) with a Blossom of `blossom`
//! plans from the expansion (a learned controller toward φ first, toward random local goals
//! after), and adds every valid edge. After the first solution, branch-and-bound: a node that
//! cannot lead to a cheaper solution (g + the admissible bound ≥ the best cost) is not expanded.
//! It ends when no open node is left. Fast to a first solution on open maps; not optimal.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use tread_plan::kit::{search, Loop, Steps};
use tread_plan::{
    Build, Expansion, NodeId, Observer, Outcome, Planner, Problem, Registered, Remap, StopCondition, Tree,
};

tread_plan::tunables! {
    /// Greedy best-first search's tunables.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct GreedyParams {
        /// Plans proposed at each expansion; every valid one is added.
        pub blossom: usize = 3, in [1, 1024];
    }
}

/// Greedy best-first search (see the module).
pub struct Greedy {
    params: GreedyParams,
    expansion: Box<dyn Expansion>,
}

impl Registered for Greedy {
    type Params = GreedyParams;
    const NAME: &'static str = "greedy";
    const SUMMARY: &'static str =
        "greedy best-first search: the open node of lowest h, every valid edge of its Blossom, branch-and-bound after the first solution (not optimal)";
    fn build(params: GreedyParams, with: Build) -> Self {
        Greedy { params, expansion: with.expansion }
    }
}

impl Planner for Greedy {
    fn name(&self) -> &str {
        Self::NAME
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let blossom = self.params.blossom;
        search(problem, stop, seed, 1, &mut self.expansion, observer, |_, _| GreedySteps {
            blossom,
            open: BinaryHeap::from([Open(
                problem.heuristic.cost_to_go(&problem.system.pose(&problem.start)),
                NodeId(0),
            )]),
        })
    }
}

/// An open node, ordered so that the heap pops the lowest h first (ties: the older node).
#[derive(Debug, Clone, Copy)]
struct Open(f64, NodeId);

impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

struct GreedySteps {
    blossom: usize,
    open: BinaryHeap<Open>,
}

impl Steps for GreedySteps {
    /// The open node of lowest h that may still lead to a cheaper solution.
    fn select(&mut self, lp: &mut Loop<'_>) -> Option<NodeId> {
        let best = lp.run.best_cost();
        while let Some(Open(_, n)) = self.open.pop() {
            let node = lp.tree.node(n);
            if node.g + node.h_bound < best {
                return Some(n);
            }
        }
        None
    }

    /// Every valid edge of a Blossom.
    fn expand(&mut self, lp: &mut Loop<'_>, sel: NodeId) -> Option<NodeId> {
        lp.propose(sel, self.blossom, true);
        let mut added = None;
        for i in 0..lp.plans.len() {
            if lp.try_edge(i) {
                added = Some(lp.add_edge(self, sel));
            }
        }
        added
    }

    /// A node in the goal is not expanded.
    fn on_added(&mut self, tree: &mut Tree, id: NodeId) {
        let node = tree.node(id);
        if !node.in_goal {
            self.open.push(Open(node.h, id));
        }
    }

    fn on_reclaimed(&mut self, _tree: &Tree, remap: &Remap) {
        let open = std::mem::take(&mut self.open);
        self.open = open.into_iter().filter_map(|Open(h, n)| remap.get(n).map(|n| Open(h, n))).collect();
    }

    fn held_bytes(&self) -> usize {
        self.open.len() * std::mem::size_of::<Open>()
    }
}
