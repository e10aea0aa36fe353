//! [`Dirt`]: Dominance-Informed Region Trees (Littlefield & Bekris, IROS 2018).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2};

use crate::expansion::{Expansion, ExpansionContext};
use crate::kit::{build_candidate, sample_point, Candidate, Start};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::{NodeId, Tree};
use crate::{Outcome, Planner};

/// DIRT's tunables.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DirtParams {
    /// Edges generated on a node's first expansion (the Blossom number); later expansions of the
    /// same node generate one.
    pub blossom: usize,
    /// Drop an edge whose end lies inside the region of a node that dominates it (lower f).
    pub prune: bool,
}

impl Default for DirtParams {
    fn default() -> Self {
        DirtParams { blossom: 5, prune: false }
    }
}

/// DIRT with Blossom expansion.
///
/// - **Selection**: after an edge whose end improves on its parent's h, that child is expanded
///   next (greedy descent). Otherwise a random workspace point is drawn, and a node is chosen
///   uniformly from those within `r_max` whose dominance-informed region contains the point. If
///   there are none, the choice is among the nodes whose region contains the point's nearest
///   node (that node always qualifies).
/// - **Blossom expansion**: a node's first expansion propagates `blossom` edges, later ones one.
///   The edges are stored and taken best-h first. An edge is dropped by branch-and-bound
///   (g + cost + h_bound > best), when it is invalid, or (with `prune`) when a dominating node's
///   region covers it. The first edge that survives is added; the rest wait for the node's next
///   selection, with no new propagation.
/// - **Regions**: a new node's radius starts at its distance to the parent. Every node within
///   max(r, r_max) that has a lower f = g + h shrinks it to that distance. Nodes the new node
///   dominates shrink their own radius to their distance to it.
pub struct Dirt<E: Expansion> {
    params: DirtParams,
    expansion: E,
}

impl<E: Expansion> Dirt<E> {
    /// DIRT over `expansion`.
    pub fn new(params: DirtParams, expansion: E) -> Self {
        Dirt { params, expansion }
    }

    /// The expansion.
    pub fn expansion(&self) -> &E {
        &self.expansion
    }
}

/// Pool of candidate edges, reused across iterations.
struct Pool {
    slots: Vec<Candidate>,
    free: Vec<u32>,
}

impl Pool {
    fn take(&mut self) -> u32 {
        self.free.pop().unwrap_or_else(|| {
            self.slots.push(Candidate::default());
            (self.slots.len() - 1) as u32
        })
    }
}

/// DIRT's own node data: the dominance-informed region radius of every node, by [`NodeId`].
struct Regions(Vec<f64>);

impl Regions {
    fn of(&self, n: NodeId) -> f64 {
        self.0[n.index()]
    }
}

fn f_of(tree: &Tree, n: NodeId) -> f64 {
    let node = tree.node(n);
    node.g + node.h
}

impl<E: Expansion> Planner for Dirt<E> {
    fn name(&self) -> &str {
        "dirt"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let sys = &*problem.system;
        let Start { mut rng, mut tree, mut nn, root_stored_at: _, mut propagator, mut run, control_dim: cdim } =
            Start::new(problem, seed);
        let root = NodeId(0);
        let mut expanded = vec![false];
        let mut r_dir = Regions(vec![0.0]);
        let mut stored: Vec<Vec<u32>> = vec![Vec::new()];
        let mut pool = Pool { slots: Vec::new(), free: Vec::new() };
        let mut r_max = 0.0f64;
        let mut next: Option<NodeId> = Some(root);
        let (mut plans, mut near, mut cands): (Vec<Plan>, Vec<(u32, f64)>, Vec<u32>) =
            (Vec::new(), Vec::new(), Vec::new());
        let mut state = Vec::with_capacity(sys.state_dim());
        while !run.done(stop) {
            run.iterations += 1;
            let sel = match next.take() {
                Some(n) => n,
                None => select(problem, &tree, &r_dir, &nn, r_max, &mut rng, &mut near, &mut cands),
            };
            state.clear();
            state.extend_from_slice(tree.state(sel));
            if stored[sel.index()].is_empty() {
                let k_first = !expanded[sel.index()];
                let k = if k_first { self.params.blossom.max(1) } else { 1 };
                expanded[sel.index()] = true;
                let ctx = ExpansionContext { problem, pose: tree.node(sel).pose, first_expansion: k_first };
                self.expansion.propose(&ctx, &state, k, &mut rng, &mut plans);
                for plan in &plans {
                    let slot = pool.take();
                    run.propagations += 1;
                    if build_candidate(problem, &mut *propagator, &state, plan, &mut pool.slots[slot as usize]) {
                        stored[sel.index()].push(slot);
                    } else {
                        pool.free.push(slot);
                    }
                }
                // best h last, so edges come off the end in order
                let slots = &pool.slots;
                stored[sel.index()]
                    .sort_by(|a, b| slots[*b as usize].h.total_cmp(&slots[*a as usize].h).then(b.cmp(a)));
            }
            let g_sel = tree.node(sel).g;
            let best = run.best_cost();
            let mut added = None;
            while let Some(slot) = stored[sel.index()].pop() {
                let c = &pool.slots[slot as usize];
                let keep = g_sel + c.cost + c.h_bound <= best && problem.validity.first_invalid(sys, &c.traj).is_none();
                if !keep {
                    pool.free.push(slot);
                    continue;
                }
                let end = [c.end_pose.x, c.end_pose.y];
                let f_new = g_sel + c.cost + c.h;
                let mut r = c.end_pose.distance(&tree.node(sel).pose);
                nn.within(end, r.max(r_max), &mut near);
                let mut dominated = false;
                for &(n, d) in near.iter() {
                    let n = NodeId(n);
                    if f_of(&tree, n) < f_new {
                        r = r.min(d);
                        dominated |= d <= r_dir.of(n);
                    }
                }
                if self.params.prune && dominated {
                    pool.free.push(slot);
                    continue;
                }
                let id = tree.add_candidate(sel, c, sys);
                r_dir.0.push(r);
                r_max = r_max.max(r);
                for &(n, d) in near.iter() {
                    let n = NodeId(n);
                    if f_new < f_of(&tree, n) && d < r_dir.of(n) {
                        r_dir.0[n.index()] = d;
                    }
                }
                nn.insert(end, id.0);
                expanded.push(false);
                stored.push(Vec::new());
                pool.free.push(slot);
                added = Some(id);
                break;
            }
            if let Some(id) = added {
                run.added(&tree, id, observer);
                if tree.node(id).h < tree.node(sel).h && !tree.node(id).in_goal {
                    next = Some(id);
                }
            }
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, cdim)
    }
}

#[allow(clippy::too_many_arguments, reason = "the selection's inputs and its two reused buffers")]
fn select(
    problem: &Problem,
    tree: &Tree,
    r_dir: &Regions,
    nn: &NearestNeighbours,
    r_max: f64,
    rng: &mut ChaCha8Rng,
    near: &mut Vec<(u32, f64)>,
    cands: &mut Vec<u32>,
) -> NodeId {
    let s = sample_point(problem, rng);
    nn.within(s, r_max, near);
    cands.clear();
    cands.extend(near.iter().filter(|(n, d)| *d <= r_dir.of(NodeId(*n))).map(|(n, _)| *n));
    if cands.is_empty() {
        let (c, _) = nn.nearest(s).expect("the root is indexed");
        let cp: Pose2 = tree.node(NodeId(c)).pose;
        nn.within([cp.x, cp.y], r_max, near);
        cands.extend(near.iter().filter(|(n, d)| *n == c || *d <= r_dir.of(NodeId(*n))).map(|(n, _)| *n));
        if cands.is_empty() {
            cands.push(c);
        }
    }
    NodeId(cands[rng.random_range(0..cands.len())])
}
