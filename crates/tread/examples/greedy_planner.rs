//! A planner written outside `tread-plan` with its public kit: greedy best-first search over
//! the learned controller. It always expands the open node of lowest h (the field's cost-to-go)
//! with a Blossom of 3 plans from the expansion (the RLC toward φ first, then toward random
//! local goals), keeps the valid edges, and stops at the first node in the goal. Not optimal,
//! but it shows that the tree, the candidate edges and the book-keeping are all public.
//!
//! `cargo run --release -p tread --example greedy_planner`

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use tread::plan::kit::{build_candidate, Candidate, Start};
use tread::plan::{Expansion, ExpansionContext, NodeId, Observer, Outcome, Planner, Problem, StopCondition};

/// Greedy best-first search over any expansion.
struct Greedy<E: Expansion> {
    expansion: E,
}

/// An open node, ordered so the heap pops the lowest h first (ties: the older node).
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

impl<E: Expansion> Planner for Greedy<E> {
    fn name(&self) -> &str {
        "greedy"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let sys = &*problem.system;
        let Start { mut rng, mut tree, mut propagator, workers, mut run, control_dim, .. } =
            Start::new(problem, seed, observer);
        let mut open = BinaryHeap::from([Open(tree.node(NodeId(0)).h, NodeId(0))]);
        let (mut plans, mut cand, mut state) = (Vec::new(), Candidate::default(), Vec::new());
        while !run.done(stop) && run.best.is_none() {
            run.iterations += 1;
            let Some(Open(_, sel)) = open.pop() else { break };
            state.clear();
            state.extend_from_slice(tree.state(sel));
            let ctx = ExpansionContext { problem, pose: tree.node(sel).pose, first_expansion: true, workers: &workers };
            self.expansion.propose(&ctx, &state, 3, &mut rng, &mut plans);
            for proposal in &mut plans {
                run.propagations += 1;
                if build_candidate(problem, &mut *propagator, &state, proposal, &mut cand) && cand.is_valid(problem) {
                    let id = tree.add_candidate(sel, &cand, sys);
                    open.push(Open(cand.h, id));
                    run.added(&tree, id, observer);
                }
            }
            observer.iteration_done(run.iterations, tree.len());
        }
        run.finish(tree, control_dim)
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg =
        tread::RunConfig::new("first-order", tread::WorldSpec::City { seed: 1, size: 128, resolution_m: 1.0 });
    cfg.expansion = tread::ExpansionSpec::of(tread::ExpansionKind::Rlc);
    let setup = tread::Setup::new(cfg)?; // the field, φ, h*, the policy checked against the robot
    let spec = &setup.config().expansion;
    let (mut greedy, problem) = (Greedy { expansion: setup.expansion(spec)? }, setup.problem_for(spec)?);
    let out = greedy.solve(&problem, &StopCondition::iterations(5_000), 1, &mut ());
    let solution = out.solution.as_ref().ok_or("greedy search found no solution in 5000 iterations")?;
    solution.validate(&problem)?; // an independent replay from the start
    println!(
        "greedy: {:.1} s ({:.2} x the lower bound) after {} iterations, {} nodes",
        solution.cost,
        solution.cost / setup.lower_bound(),
        out.iterations,
        out.tree.len()
    );
    Ok(())
}

#[test]
fn greedy_search_over_the_learned_controller_solves_a_city_problem() {
    main().unwrap();
}
