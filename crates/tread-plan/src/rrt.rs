//! [`Rrt`]: kinodynamic RRT.

use crate::expansion::Expansion;
use crate::kit::{sample_point, search, Loop, Steps};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::params::{Build, Registered};
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::{NodeId, Remap, Tree};
use crate::{Outcome, Planner};

crate::tunables! {
    /// RRT's tunables.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct RrtParams {
        /// Chance that a sample is the goal's centre.
        pub goal_bias: f64 = 0.05, in [0.0, 1.0];
        /// Nodes selected and extended together in a round (their edges proposed and propagated
        /// at once on the threads, then added in order); the tree depends on it, not on the number
        /// of threads. 1: one at a time.
        pub round: usize = 1, in [1, 256];
    }
}

/// Kinodynamic RRT (LaValle & Kuffner 2001): extend the node nearest to a random workspace
/// sample by one edge from the expansion. Not asymptotically optimal: a baseline.
pub struct Rrt<E: Expansion> {
    expansion: E,
    params: RrtParams,
    threads: usize,
}

impl<E: Expansion> Rrt<E> {
    /// RRT over `expansion`.
    pub fn new(params: RrtParams, expansion: E) -> Self {
        Rrt { expansion, params, threads: 1 }
    }

    /// Extends a round's nodes on `threads` threads (0: every core; 1, the default: the calling
    /// thread). The tree does not depend on it.
    #[must_use]
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }
}

impl Registered for Rrt<Box<dyn Expansion>> {
    type Params = RrtParams;
    const NAME: &'static str = "rrt";
    const SUMMARY: &'static str =
        "kinodynamic RRT: the node nearest a random sample, one edge from the expansion (a baseline)";
    fn build(params: RrtParams, with: Build) -> Self {
        Rrt::new(params, with.expansion).threads(with.threads)
    }
}

/// RRT's steps: every node in the neighbour index.
struct RrtSteps {
    params: RrtParams,
    nn: NearestNeighbours,
}

impl Steps for RrtSteps {
    fn round(&self) -> usize {
        self.params.round
    }

    fn select(&mut self, lp: &mut Loop<'_>) -> Option<NodeId> {
        let problem = lp.problem;
        let target = if rand::Rng::random_bool(&mut lp.rng, self.params.goal_bias) {
            [problem.goal.x, problem.goal.y]
        } else {
            sample_point(problem, &mut lp.rng)
        };
        let (near, _) = self.nn.nearest(target).expect("the root is indexed");
        Some(NodeId(near))
    }

    fn on_added(&mut self, tree: &mut Tree, id: NodeId) {
        let p = tree.node(id).pose;
        self.nn.insert([p.x, p.y], id.0);
    }

    fn on_reclaimed(&mut self, tree: &Tree, _remap: &Remap) {
        self.nn.rebuild(tree, |_| true, None);
    }

    fn held_bytes(&self) -> usize {
        self.nn.used_bytes()
    }
}

impl<E: Expansion> Planner for Rrt<E> {
    fn name(&self) -> &str {
        "rrt"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        // one edge at a time runs on the calling thread: its single expansion has nothing to share
        let threads = if self.params.round > 1 { self.threads } else { 1 };
        let params = self.params;
        search(problem, stop, seed, threads, &mut self.expansion, observer, |nn, _| RrtSteps { params, nn })
    }
}
