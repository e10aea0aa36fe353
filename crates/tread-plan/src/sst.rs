//! [`Sst`]: Stable Sparse RRT (Li, Littlefield & Bekris, IJRR 2016).

use crate::expansion::Expansion;
use crate::kit::{sample_point, search, Candidate, Loop, Steps};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::params::{Build, Registered};
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::{NodeId, Remap, Tree};
use crate::{Outcome, Planner};

crate::tunables! {
    /// SST's radii (m, in the workspace projection).
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct SstParams {
        /// Best-near selection radius δ_BN (m; auto: twice the world's cell size).
        pub delta_bn: Option<f64> = None, in [0.001, 1e6];
        /// Witness radius δ_s (m; auto: the world's cell size).
        pub delta_s: Option<f64> = None, in [0.001, 1e6];
        /// Nodes selected and extended together in a round (their edges proposed and propagated
        /// at once on the threads, then kept or not in order); the tree depends on it, not on the
        /// number of threads. 1: one at a time.
        pub round: usize = 1, in [1, 256];
    }
}

impl SstParams {
    /// The radii (δ_BN, δ_s), those left auto from the cell size `cell_m`.
    pub fn radii(&self, cell_m: f64) -> (f64, f64) {
        (self.delta_bn.unwrap_or(2.0 * cell_m), self.delta_s.unwrap_or(cell_m))
    }
}

/// SST: select the lowest-cost active node within δ_BN of a random sample (the nearest one
/// if none), extend it by one edge, and keep the new node only if it is the cheapest in its
/// witness's δ_s ball; the node it replaces becomes inactive and, once a leaf, is pruned.
/// Asymptotically near-optimal.
pub struct Sst<E: Expansion> {
    params: SstParams,
    expansion: E,
    cell_m: f64,
    threads: usize,
}

impl<E: Expansion> Sst<E> {
    /// SST over `expansion`; radii left auto are those of a 0.5 m cell (see [`Sst::cell`]).
    pub fn new(params: SstParams, expansion: E) -> Self {
        Sst { params, expansion, cell_m: 0.5, threads: 1 }
    }

    /// Extends a round's nodes on `threads` threads (0: every core; 1, the default: the calling
    /// thread). The tree does not depend on it.
    #[must_use]
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// The cell size (m) that the radii left auto scale with.
    #[must_use]
    pub fn cell(mut self, cell_m: f64) -> Self {
        self.cell_m = cell_m;
        self
    }
}

impl Registered for Sst<Box<dyn Expansion>> {
    type Params = SstParams;
    const NAME: &'static str = "sst";
    const SUMMARY: &'static str =
        "stable sparse RRT: the cheapest active node near a sample, one edge, one node per witness ball";
    fn build(params: SstParams, with: Build) -> Self {
        Sst::new(params, with.expansion).cell(with.cell_m).threads(with.threads)
    }
}

/// SST's steps: the active nodes in the neighbour index, the witnesses and their
/// representatives, and whether each node is still selectable.
struct SstSteps {
    round: usize,
    delta_bn: f64,
    delta_s: f64,
    active: NearestNeighbours,
    stored_at: Vec<[f64; 2]>,
    witnesses: NearestNeighbours,
    rep: Vec<Option<NodeId>>,
    is_active: Vec<bool>,
    near: Vec<(u32, f64)>,
    /// The witness of the edge last accepted.
    witness: usize,
}

impl Steps for SstSteps {
    fn round(&self) -> usize {
        self.round
    }

    fn select(&mut self, lp: &mut Loop<'_>) -> Option<NodeId> {
        let s = sample_point(lp.problem, &mut lp.rng);
        self.active.within(s, self.delta_bn, &mut self.near);
        let tree = &lp.tree;
        let sel = self
            .near
            .iter()
            .map(|(n, _)| NodeId(*n))
            .min_by(|a, b| tree.node(*a).g.total_cmp(&tree.node(*b).g).then(a.cmp(b)))
            .unwrap_or_else(|| NodeId(self.active.nearest(s).expect("the root stays active").0));
        Some(sel)
    }

    /// Kept only if it is the cheapest in its witness's ball (a new witness when none is near).
    fn accept(&mut self, tree: &Tree, sel: NodeId, edge: &Candidate) -> bool {
        let end = [edge.end_pose.x, edge.end_pose.y];
        let g_new = tree.node(sel).g + edge.cost;
        self.witness = match self.witnesses.nearest(end) {
            Some((w, d)) if d <= self.delta_s => w as usize,
            _ => {
                self.witnesses.insert(end, self.rep.len() as u32);
                self.rep.push(None);
                self.rep.len() - 1
            }
        };
        !self.rep[self.witness].is_some_and(|r| tree.node(r).g <= g_new)
    }

    fn on_added(&mut self, tree: &mut Tree, id: NodeId) {
        let p = tree.node(id).pose;
        self.stored_at.push(self.active.insert([p.x, p.y], id.0));
        self.is_active.push(true);
        if let Some(old) = self.rep[self.witness].replace(id) {
            deactivate(tree, old, &mut self.active, &self.stored_at, &mut self.is_active);
        }
    }

    /// SST's pruned nodes go with the useless ones.
    fn gone(&self, tree: &Tree, n: NodeId) -> bool {
        is_pruned(tree, n, &self.is_active)
    }

    fn on_reclaimed(&mut self, tree: &Tree, remap: &Remap) {
        remap.retain(&mut self.is_active);
        for r in &mut self.rep {
            *r = r.and_then(|n| remap.get(n));
        }
        let is_active = &self.is_active;
        self.active.rebuild(tree, |n| is_active[n.index()], Some(&mut self.stored_at));
    }

    fn held_bytes(&self) -> usize {
        // every node was indexed once; kiddo keeps what a removal frees
        self.stored_at.len() * crate::nn::NN_BYTES_PER_POINT
            + self.witnesses.used_bytes()
            + self.stored_at.len() * 16
            + self.rep.len() * std::mem::size_of::<Option<NodeId>>()
            + self.is_active.len()
    }
}

impl<E: Expansion> Planner for Sst<E> {
    fn name(&self) -> &str {
        "sst"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        // one edge at a time runs on the calling thread: its single expansion has nothing to share
        let threads = if self.params.round > 1 { self.threads } else { 1 };
        let (delta_bn, delta_s) = self.params.radii(self.cell_m);
        let round = self.params.round;
        let p0 = problem.system.pose(&problem.start);
        search(problem, stop, seed, threads, &mut self.expansion, observer, |active, root_stored_at| {
            let mut witnesses = NearestNeighbours::new();
            witnesses.insert([p0.x, p0.y], 0);
            SstSteps {
                round,
                delta_bn,
                delta_s,
                active,
                stored_at: vec![root_stored_at],
                witnesses,
                rep: vec![Some(NodeId(0))],
                is_active: vec![true],
                near: Vec::new(),
                witness: 0,
            }
        })
    }
}

/// Deactivates `old`, a representative dominated by a new node, and prunes it and its inactive
/// ancestors while they are leaves out of the goal (their parents count one child fewer).
fn deactivate(
    tree: &mut Tree,
    old: NodeId,
    active: &mut NearestNeighbours,
    stored_at: &[[f64; 2]],
    is_active: &mut [bool],
) {
    let mut n = old;
    loop {
        if is_active[n.index()] {
            active.remove(stored_at[n.index()], n.0);
            is_active[n.index()] = false;
        }
        let node = tree.node(n);
        if node.children > 0 || node.parent.is_none() || node.in_goal {
            break;
        }
        let parent = node.parent.expect("checked");
        tree.node_mut(parent).children -= 1;
        if is_active[parent.index()] {
            break;
        }
        n = parent;
    }
}

/// Whether SST has pruned node `n`: an inactive leaf (by its count of children) out of the
/// goal, not the root. [`deactivate`] prunes exactly those.
fn is_pruned(tree: &Tree, n: NodeId, is_active: &[bool]) -> bool {
    let node = tree.node(n);
    !is_active[n.index()] && node.children == 0 && !node.in_goal && node.parent.is_some()
}
