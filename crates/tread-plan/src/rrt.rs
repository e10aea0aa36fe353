//! [`Rrt`]: kinodynamic RRT.

use crate::expansion::{Expansion, ExpansionContext, Proposal};
use crate::kit::{build_candidate, sample_point, Candidate, Start};
use crate::observer::Observer;
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::NodeId;
use crate::{Outcome, Planner};

/// Kinodynamic RRT (LaValle & Kuffner 2001): extend the node nearest to a random workspace
/// sample by one edge from the expansion. Not asymptotically optimal: a baseline.
pub struct Rrt<E: Expansion> {
    expansion: E,
    goal_bias: f64,
}

impl<E: Expansion> Rrt<E> {
    /// RRT over `expansion`; `goal_bias` is the chance a sample is the goal's centre.
    pub fn new(expansion: E, goal_bias: f64) -> Self {
        Rrt { expansion, goal_bias }
    }
}

impl<E: Expansion> Planner for Rrt<E> {
    fn name(&self) -> &str {
        "rrt"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let sys = &*problem.system;
        let Start { mut rng, mut tree, mut nn, root_stored_at: _, mut propagator, workers, mut run, control_dim: cdim } =
            Start::new(problem, seed, observer);
        let mut plans: Vec<Proposal> = Vec::new();
        let mut cand = Candidate::default();
        let mut state = Vec::new();
        while !run.done_with(stop, &mut self.expansion, &workers) {
            if run.reclaim_if_due(stop, &mut tree, |_, _| false, observer).is_some() {
                nn.rebuild(&tree, |_| true, None);
            }
            run.iterations += 1;
            let target = if rand::Rng::random_bool(&mut rng, self.goal_bias) {
                [problem.goal.x, problem.goal.y]
            } else {
                sample_point(problem, &mut rng)
            };
            let (near, _) = nn.nearest(target).expect("the root is indexed");
            let near = NodeId(near);
            state.clear();
            state.extend_from_slice(tree.state(near));
            let ctx =
                ExpansionContext { problem, pose: tree.node(near).pose, first_expansion: true, workers: &workers };
            self.expansion.propose(&ctx, &state, 1, &mut rng, &mut plans);
            run.propagations += 1;
            if !build_candidate(problem, &mut *propagator, &state, &mut plans[0], &mut cand) {
                run.refused(cand.refused.as_ref());
            } else if cand.is_valid(problem) {
                let id = tree.add_candidate(near, &cand, sys);
                nn.insert([cand.end_pose.x, cand.end_pose.y], id.0);
                run.added(&tree, id, observer);
            } else {
                run.rejected();
            }
            run.hold(tree.used_bytes() + nn.used_bytes() + observer.held_bytes());
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, cdim)
    }
}
