//! [`Rrt`]: kinodynamic RRT.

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
        let cdim = sys.control_bounds().dim();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut tree = Tree::new(sys.state_dim(), cdim);
        let mut nn = NearestNeighbours::new();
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
        nn.insert([p0.x, p0.y], 0);
        run.offer(&tree, root);
        let mut plans: Vec<Plan> = Vec::new();
        let mut cand = Candidate::default();
        let mut state = Vec::new();
        while !run.done(stop) {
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
            let ctx = ExpansionContext { problem, pose: tree.node(near).pose };
            self.expansion.propose(&ctx, &state, 1, &mut rng, &mut plans);
            run.propagations += 1;
            if !build_candidate(problem, &mut *propagator, &state, &plans[0], &mut cand)
                || problem.validity.first_invalid(sys, &cand.traj).is_some()
            {
                continue;
            }
            let end = cand.traj.last().expect("non-empty");
            let id = tree.add(
                near,
                end,
                cand.end_pose,
                &cand.plan,
                cand.traj.states().map(|s| sys.pose(s)),
                cand.cost,
                cand.h,
                cand.h_bound,
                cand.in_goal,
            );
            nn.insert([cand.end_pose.x, cand.end_pose.y], id.0);
            observer.node_added(&tree, id, run.iterations);
            if run.offer(&tree, id) {
                observer.solution_improved(&tree, id, tree.node(id).g, run.iterations);
            }
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, cdim)
    }
}
