//! A planner written outside `tread-plan`, reached by its name: `greedy`, greedy best-first
//! search over the learned controller (`crates/tread/src/planners/greedy.rs`, written with
//! `tread::plan::kit` and registered by one line in `tread::planners::PLANNERS`). A run
//! configuration names it and sets its tunables like any planner's; the same planner can also be
//! built directly and run on a set-up's problem.
//!
//! `cargo run --release -p tread --example greedy_planner`

use tread::plan::{Build, Planner, Registered, StopCondition};
use tread::planners::{Greedy, GreedyParams};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut cfg =
        tread::RunConfig::new("first-order", tread::WorldSpec::City { seed: 1, size: 128, resolution_m: 1.0 });
    cfg.expansion = tread::ExpansionSpec::of(tread::ExpansionKind::Rlc);
    // by name, with a tunable set, as `tread plan --planner greedy --set blossom=4` does
    cfg.planner = tread::PlannerConfig::from_name("greedy")?.with("blossom", 4);
    cfg.budget = tread::Budget::iterations(5_000);
    let (setup, out) = tread::run(cfg)?; // the solution comes back replayed and checked
    let solution = out.solution.as_ref().ok_or("greedy search found no solution in 5000 iterations")?;
    println!(
        "greedy by name: {:.1} s ({:.2} x the lower bound) after {} iterations, {} nodes",
        solution.cost,
        solution.cost_over_lower_bound,
        out.outcome.iterations,
        out.outcome.tree.len()
    );
    // built directly, over the set-up's expansion and problem
    let spec = &setup.config().expansion;
    let with = Build { expansion: setup.expansion(spec)?, threads: 1, cell_m: 1.0 };
    let mut greedy = Greedy::build(GreedyParams { blossom: 4 }, with);
    let problem = setup.problem_for(spec)?;
    let direct = greedy.solve(&problem, &StopCondition::iterations(5_000), setup.config().seed, &mut ());
    let s = direct.solution.as_ref().ok_or("no solution built directly")?;
    s.validate(&problem)?; // an independent replay from the start
    println!("greedy built directly: {:.1} s, {} nodes", s.cost, direct.tree.len());
    Ok(())
}

#[test]
fn greedy_search_by_name_and_built_directly_solves_a_city_problem_the_same_way() {
    main().unwrap();
}
