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
    }
}

/// Kinodynamic RRT (LaValle & Kuffner 2001): extend the node nearest to a random workspace
/// sample by one edge from the expansion. Not asymptotically optimal: a baseline.
pub struct Rrt<E: Expansion> {
    expansion: E,
    params: RrtParams,
}

impl<E: Expansion> Rrt<E> {
    /// RRT over `expansion`.
    pub fn new(params: RrtParams, expansion: E) -> Self {
        Rrt { expansion, params }
    }
}

impl Registered for Rrt<Box<dyn Expansion>> {
    type Params = RrtParams;
    const NAME: &'static str = "rrt";
    const SUMMARY: &'static str =
        "kinodynamic RRT: the node nearest a random sample, one edge from the expansion (a baseline)";
    fn build(params: RrtParams, with: Build) -> Self {
        Rrt::new(params, with.expansion)
    }
}

/// RRT's steps: every node in the neighbour index.
struct RrtSteps {
    params: RrtParams,
    nn: NearestNeighbours,
}

impl Steps for RrtSteps {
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
        let params = self.params;
        search(problem, stop, seed, 1, &mut self.expansion, observer, |nn, _| RrtSteps { params, nn })
    }
}
