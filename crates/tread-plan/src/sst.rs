//! [`Sst`]: Stable Sparse RRT (Li, Littlefield & Bekris, IJRR 2016).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tread_core::Plan;

use crate::expansion::{build_candidate, sample_point, Candidate, Expansion, ExpansionContext};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::problem::Problem;
use crate::solution::Run;
use crate::stop::StopCondition;
use crate::tree::{NodeId, Tree};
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
        let cdim = sys.control_bounds().dim();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tree = Tree::new(sys.state_dim(), cdim);
        let mut active = NearestNeighbours::new();
        let mut stored_at: Vec<[f64; 2]> = Vec::new();
        let mut witnesses = NearestNeighbours::new();
        let mut rep: Vec<Option<NodeId>> = Vec::new();
        let mut propagator = sys.propagator();
        let mut run = Run::new();
        let p0 = sys.pose(&problem.start);
        let root = tree.add_root(
            &problem.start,
            p0,
            problem.heuristic.cost_to_go(&p0),
            problem.bound.cost_to_go(&p0),
            problem.goal.contains(&p0),
        );
        stored_at.push(active.insert([p0.x, p0.y], 0));
        witnesses.insert([p0.x, p0.y], 0);
        rep.push(Some(root));
        run.offer(&tree, root);
        let (mut plans, mut near): (Vec<Plan>, Vec<(u32, f64)>) = (Vec::new(), Vec::new());
        let mut cand = Candidate::default();
        let mut state = Vec::new();
        while !run.done(stop) {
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
            let ctx = ExpansionContext { problem, pose: tree.node(sel).pose };
            self.expansion.propose(&ctx, &state, 1, &mut rng, &mut plans);
            run.propagations += 1;
            if !build_candidate(problem, &mut *propagator, &state, &plans[0], &mut cand)
                || problem.validity.first_invalid(sys, &cand.traj).is_some()
            {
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
            let id = tree.add(
                sel,
                cand.traj.last().expect("non-empty"),
                cand.end_pose,
                &cand.plan,
                cand.traj.states().map(|s| sys.pose(s)),
                cand.cost,
                cand.h,
                cand.h_bound,
                cand.in_goal,
            );
            stored_at.push(active.insert(end, id.0));
            if let Some(old) = rep[w].replace(id) {
                // the old representative is dominated: deactivate, and prune inactive leaves
                let mut n = old;
                loop {
                    let node = tree.node(n);
                    if node.active {
                        active.remove(stored_at[n.index()], n.0);
                        tree.node_mut(n).active = false;
                    }
                    let node = tree.node(n);
                    if node.children > 0 || node.parent.is_none() || node.in_goal {
                        break;
                    }
                    let parent = node.parent.expect("checked");
                    tree.node_mut(parent).children -= 1;
                    if tree.node(parent).active {
                        break;
                    }
                    n = parent;
                }
            }
            observer.node_added(&tree, id, run.iterations);
            if run.offer(&tree, id) {
                observer.solution_improved(&tree, id, tree.node(id).g, run.iterations);
            }
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, cdim)
    }
}
