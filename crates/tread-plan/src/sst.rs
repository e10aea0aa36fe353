//! [`Sst`]: Stable Sparse RRT (Li, Littlefield & Bekris, IJRR 2016).

use crate::expansion::{Expansion, ExpansionContext, Proposal};
use crate::kit::{build_candidate, sample_point, Candidate, Start};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::NodeId;
use crate::{Outcome, Planner};

/// SST's radii (m, in the workspace projection).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SstParams {
    /// Best-near selection radius δ_BN.
    pub delta_bn: f64,
    /// Witness radius δ_s.
    pub delta_s: f64,
}

impl Default for SstParams {
    fn default() -> Self {
        SstParams { delta_bn: 1.0, delta_s: 0.5 }
    }
}

/// SST: select the lowest-cost active node within δ_BN of a random sample (the nearest one
/// if none), extend it by one edge, and keep the new node only if it is the cheapest in its
/// witness's δ_s ball; the node it replaces becomes inactive and, once a leaf, is pruned.
/// Asymptotically near-optimal.
pub struct Sst<E: Expansion> {
    params: SstParams,
    expansion: E,
}

impl<E: Expansion> Sst<E> {
    /// SST over `expansion`.
    pub fn new(params: SstParams, expansion: E) -> Self {
        Sst { params, expansion }
    }
}

impl<E: Expansion> Planner for Sst<E> {
    fn name(&self) -> &str {
        "sst"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let sys = &*problem.system;
        let Start { mut rng, mut tree, nn, root_stored_at, mut propagator, workers, mut run, control_dim: cdim } =
            Start::new(problem, seed, observer);
        let mut active = nn;
        let mut stored_at: Vec<[f64; 2]> = vec![root_stored_at];
        let p0 = sys.pose(&problem.start);
        let mut witnesses = NearestNeighbours::new();
        witnesses.insert([p0.x, p0.y], 0);
        let mut rep: Vec<Option<NodeId>> = vec![Some(NodeId(0))];
        // SST's own node data: whether each node is still selectable
        let mut is_active: Vec<bool> = vec![true];
        let (mut plans, mut near): (Vec<Proposal>, Vec<(u32, f64)>) = (Vec::new(), Vec::new());
        let mut cand = Candidate::default();
        let mut state = Vec::new();
        while !run.done_with(stop, &mut self.expansion, &workers) {
            // SST's pruned nodes go with the useless ones
            let pruned = |t: &crate::Tree, n: NodeId| is_pruned(t, n, &is_active);
            if let Some(remap) = run.reclaim_if_due(stop, &mut tree, pruned, observer) {
                remap.retain(&mut is_active);
                for r in &mut rep {
                    *r = r.and_then(|n| remap.get(n));
                }
                active.rebuild(&tree, |n| is_active[n.index()], Some(&mut stored_at));
            }
            run.iterations += 1;
            let s = sample_point(problem, &mut rng);
            active.within(s, self.params.delta_bn, &mut near);
            let sel = near
                .iter()
                .map(|(n, _)| NodeId(*n))
                .min_by(|a, b| tree.node(*a).g.total_cmp(&tree.node(*b).g).then(a.cmp(b)))
                .unwrap_or_else(|| NodeId(active.nearest(s).expect("the root stays active").0));
            state.clear();
            state.extend_from_slice(tree.state(sel));
            let ctx = ExpansionContext { problem, pose: tree.node(sel).pose, first_expansion: true, workers: &workers };
            self.expansion.propose(&ctx, &state, 1, &mut rng, &mut plans);
            run.propagations += 1;
            let built = build_candidate(problem, &mut *propagator, &state, &mut plans[0], &mut cand);
            let valid = built && cand.is_valid(problem);
            if !built {
                run.refused(cand.refused.as_ref());
            } else if !valid {
                run.rejected();
            }
            if !valid {
                observer.iteration_done(run.iterations, tree.len());
                continue;
            }
            let end = [cand.end_pose.x, cand.end_pose.y];
            let g_new = tree.node(sel).g + cand.cost;
            let w = match witnesses.nearest(end) {
                Some((w, d)) if d <= self.params.delta_s => w as usize,
                _ => {
                    witnesses.insert(end, rep.len() as u32);
                    rep.push(None);
                    rep.len() - 1
                }
            };
            if rep[w].is_some_and(|r| tree.node(r).g <= g_new) {
                observer.iteration_done(run.iterations, tree.len());
                continue;
            }
            let id = tree.add_candidate(sel, &cand, sys);
            stored_at.push(active.insert(end, id.0));
            is_active.push(true);
            if let Some(old) = rep[w].replace(id) {
                deactivate(&mut tree, old, &mut active, &stored_at, &mut is_active);
            }
            run.added(&tree, id, observer);
            // what SST holds (it changes only here: an iteration that adds no node adds no
            // witness either)
            run.hold(
                tree.used_bytes()
                    // every node was indexed once; kiddo keeps what a removal frees
                    + stored_at.len() * crate::nn::NN_BYTES_PER_POINT
                    + witnesses.used_bytes()
                    + stored_at.len() * 16
                    + rep.len() * std::mem::size_of::<Option<NodeId>>()
                    + is_active.len()
                    + observer.held_bytes(),
            );
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, cdim)
    }
}

/// Deactivates `old`, a representative dominated by a new node, and prunes it and its inactive
/// ancestors while they are leaves out of the goal (their parents count one child fewer).
fn deactivate(
    tree: &mut crate::Tree,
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
fn is_pruned(tree: &crate::Tree, n: NodeId, is_active: &[bool]) -> bool {
    let node = tree.node(n);
    !is_active[n.index()] && node.children == 0 && !node.in_goal && node.parent.is_some()
}
