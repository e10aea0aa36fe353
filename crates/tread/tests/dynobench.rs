//! dynobench's problems, read as written and solved by its rules (`../shared/data/dynobench`).

use std::path::{Path, PathBuf};

use tread::dynobench::DynobenchSolution;
use tread::world::dynobench::DynobenchProblem;
use tread::{Budget, ExpansionKind, ExpansionSpec, RunConfig, WorldSpec};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/dynobench")
}

const PROBLEMS: [&str; 8] = [
    "unicycle1_v0/bugtrap_0",
    "unicycle1_v0/kink_0",
    "unicycle1_v0/parallelpark_0",
    "unicycle1_v1/kink_0",
    "unicycle1_v2/wall_0",
    "unicycle2_v0/bugtrap_0",
    "unicycle2_v0/kink_0",
    "unicycle2_v0/parallelpark_0",
];

#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn dynobenchs_reference_solutions_pass_treads_checker() {
    for name in PROBLEMS {
        let problem = DynobenchProblem::load(root().join(format!("envs/{name}.yaml"))).unwrap();
        let robot = tread::systems::builtin::robot(&problem.robot_type).unwrap().unwrap();
        let sol = DynobenchSolution::load(&root().join(format!("envs/{name}/idbastar_v0_solution_v0.yaml"))).unwrap();
        let f = sol.check(&problem, &robot).unwrap();
        assert!(f.feasible(), "{name}: {:?} ({f:?})", f.first_failure());
        // the published cost is 0.1 s per action
        let text = std::fs::read_to_string(root().join(format!("envs/{name}/idbastar_v0_solution_v0.yaml"))).unwrap();
        let published: f64 = text.lines().find_map(|l| l.strip_prefix("cost: ")).unwrap().trim().parse().unwrap();
        assert!((sol.cost(&robot) - published).abs() < 1e-9, "{name}: {} vs {published}", sol.cost(&robot));
        // a state moved by 5 cm breaks the dynamics where it was moved
        let mut bad = sol.clone();
        let k = bad.states.len() / 2;
        bad.states[k][0] += 0.05;
        let f = bad.check(&problem, &robot).unwrap();
        assert!(!f.feasible() && f.max_jump >= 0.04, "{name}: {f:?}");
    }
}

#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn every_problem_is_solved_to_dynobenchs_rules() {
    // unicycle1_v1/kink_0 is left out: its start faces a wall it must turn from at the least
    // forward speed, which random controls do not find in this budget (docs/results.md)
    for name in PROBLEMS.into_iter().filter(|p| *p != "unicycle1_v1/kink_0") {
        let path = root().join(format!("envs/{name}.yaml"));
        let mut cfg = RunConfig::new("unused", WorldSpec::Dynobench { path: path.clone() });
        cfg.robot = None;
        cfg.expansion = ExpansionSpec::of(ExpansionKind::Random);
        cfg.budget = Budget::iterations(20_000);
        cfg.budget.first_solution = true;
        let (setup, out) = tread::run(cfg).unwrap();
        let sol = DynobenchSolution::from_run(&setup, &out).unwrap_or_else(|| {
            panic!(
                "{name}: no solution in {} iterations ({} nodes; finisher {:?})",
                out.outcome.iterations,
                out.outcome.tree.len(),
                out.outcome.finishes
            )
        });
        let problem = DynobenchProblem::load(&path).unwrap();
        let f = sol.check(&problem, setup.robot()).unwrap();
        assert!(f.feasible(), "{name}: {:?} ({f:?})", f.first_failure());
        // the written file reads back to the same trajectory and the same verdict
        let yaml = sol.to_yaml(setup.robot(), &f).unwrap();
        let back = DynobenchSolution::parse(&yaml, "written").unwrap();
        assert_eq!(back, sol);
        eprintln!("{name}: cost {:.1} s, goal distance {:.4}", sol.cost(setup.robot()), f.goal_distance);
    }
}

/// The robot that cannot stop or reverse, facing into its pocket: with the defaults (its learned
/// controller first, the bang-bang later plans its card asks for) every seed turns round and
/// solves, to dynobench's rules; with the RLC's own later plans this problem failed in 4 of 10
/// seeds at 30 s (docs/results.md).
#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn the_unicycle_that_cannot_stop_turns_out_of_its_pocket_with_bang_bang_plans() {
    let path = root().join("envs/unicycle1_v1/kink_0.yaml");
    let problem = DynobenchProblem::load(&path).unwrap();
    for seed in 1..=4 {
        let mut cfg = RunConfig::new("unused", WorldSpec::Dynobench { path: path.clone() });
        cfg.robot = None;
        cfg.seed = seed;
        cfg.budget = Budget::iterations(40_000);
        cfg.budget.first_solution = true;
        cfg.optimise = tread::Optimise::Off;
        let (setup, out) = tread::run(cfg).unwrap();
        assert_eq!(setup.config().expansion.later, Some(tread::ControllerSpec::Bang), "the card's later plans");
        let sol = DynobenchSolution::from_run(&setup, &out).unwrap_or_else(|| {
            panic!(
                "seed {seed}: no solution in {} iterations ({} nodes)",
                out.outcome.iterations,
                out.outcome.tree.len()
            )
        });
        let f = sol.check(&problem, setup.robot()).unwrap();
        assert!(f.feasible(), "seed {seed}: {:?} ({f:?})", f.first_failure());
        eprintln!("seed {seed}: cost {:.1} s after {} iterations", sol.cost(setup.robot()), out.outcome.iterations);
    }
}

/// The optimiser on dynobench's worlds (its clearance is the boxes' and `min`/`max`'s): a
/// random-control solution of the first-order bugtrap and the second-order parallel park,
/// tightened, still passes dynobench's rules; the optimiser lowered the cost, and the run ends
/// at least as cheap as the tree's best.
#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn tightened_solutions_pass_dynobenchs_rules() {
    for name in ["unicycle1_v0/bugtrap_0", "unicycle2_v0/parallelpark_0"] {
        let path = root().join(format!("envs/{name}.yaml"));
        let mut cfg = RunConfig::new("unused", WorldSpec::Dynobench { path: path.clone() });
        cfg.robot = None;
        cfg.expansion = ExpansionSpec::of(ExpansionKind::Random);
        cfg.budget = Budget::iterations(6_000);
        cfg.optimise = tread::Optimise::On;
        let (setup, out) = tread::run(cfg).unwrap();
        let o = &out.outcome;
        assert!(o.optimiser.tightened >= 1, "{name}: {:?}", o.optimiser);
        // the optimiser lowered the best cost at least once, and the run ends at the best of the
        // tree's and the optimiser's
        let first = o.trace.first().expect("solved").best_cost;
        let gained = o.trace.windows(2).any(|w| w[1].optimised && w[1].best_cost < w[0].best_cost);
        assert!(gained, "{name}: no optimised row lowered the cost ({:?})", o.optimiser);
        let tree_best = o.trace.iter().filter(|t| !t.optimised).map(|t| t.best_cost).fold(f64::INFINITY, f64::min);
        let sol = DynobenchSolution::from_run(&setup, &out).expect("a solution");
        let cost = sol.cost(setup.robot());
        assert!(
            cost <= tree_best + 1e-9 && cost < first - 0.05,
            "{name}: {cost} (first {first}, the tree's best {tree_best})"
        );
        let problem = DynobenchProblem::load(&path).unwrap();
        let f = sol.check(&problem, setup.robot()).unwrap();
        assert!(f.feasible(), "{name}: {:?} ({f:?})", f.first_failure());
    }
}

/// The first solution DIRT + RLC finds for `unicycle1_v0/parallelpark_0` (every seed's first
/// expansions give it): 31 steps, an S at full speed that slows to a stop while still turning.
const PARK_31: [[f64; 2]; 31] = [
    [0.5, -0.44956056440581],
    [0.5, -0.45529114129093173],
    [0.5, -0.4621028013339475],
    [0.5, -0.46998427329825154],
    [0.5, -0.4789223380564925],
    [0.5, -0.48890177757947234],
    [0.5, -0.49990531148362866],
    [0.5, -0.33485094138990484],
    [0.5, -0.4093450791250428],
    [0.5, -0.4064375362985695],
    [0.5, -0.4092767250130775],
    [0.5, -0.4108844612809238],
    [0.5, -0.35659574711046516],
    [0.5, -0.36200186537527806],
    [0.5, -0.26367945645504237],
    [0.5, 0.2786356061856133],
    [0.5, 0.040203093937563196],
    [0.5, 0.10557069952917511],
    [0.5, 0.17884011644565967],
    [0.5, 0.2697464498048453],
    [0.5, 0.33232420836024146],
    [0.5, 0.3835432250657084],
    [0.5, 0.4307363031198073],
    [0.5, 0.4731021386949195],
    [0.4364058306225108, 0.5],
    [0.36524687232314834, 0.5],
    [0.21539518831383866, 0.5],
    [0.13964043829528727, 0.5],
    [0.06340088039305274, 0.5],
    [-0.013005764776819438, 0.5],
    [-0.08926083702516097, 0.5],
];

/// Tightening that plan by one step pulled a state into a box: the goal's pull outweighs the
/// clearance rows, and a state inside the box has no clearance gradient to leave by, so the
/// attempt ended 4.6 mm from the goal with a state in the box, and the plan stayed at 31 steps
/// in every seed. Such an attempt now runs again, never taking a step that would make a valid
/// trajectory invalid; the plan then tightens to 30 steps (3.0 s), and dynobench's rules accept
/// it.
#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn tightening_the_parallel_park_keeps_clear_of_the_boxes_and_takes_a_step_off() {
    use tread::plan::{Optimiser, OptimiserParams};
    let path = root().join("envs/unicycle1_v0/parallelpark_0.yaml");
    let mut cfg = RunConfig::new("unused", WorldSpec::Dynobench { path });
    cfg.robot = None;
    let setup = tread::Setup::new(cfg).unwrap();
    let (problem, d) = (setup.problem(), setup.world().dynobench.clone().expect("a dynobench world"));
    let dynobench = |plan: &tread::core::Plan| {
        let mut traj = tread::core::Trajectory::default();
        problem.system.propagator().propagate(&problem.start, plan, &mut traj).unwrap();
        let states = traj.states().map(|s| d.world.to_dynobench(s)).collect();
        let mut actions = Vec::new();
        plan.push_step_controls(0..u64::MAX, &mut actions);
        let sol = DynobenchSolution { states, actions: actions.chunks(2).map(<[f64]>::to_vec).collect() };
        sol.check(&d.problem, setup.robot()).unwrap()
    };
    let mut plan = tread::core::Plan::new(2);
    for u in PARK_31 {
        plan.push(&u, 1);
    }
    let before = dynobench(&plan);
    assert!(before.feasible(), "the plan offered: {:?}", before.first_failure());
    let mut o = Optimiser::new(problem, OptimiserParams::default(), 1);
    assert!(o.offer(problem, &plan, 3.1));
    while o.tightening() {
        o.round(problem);
    }
    let tight = o.plan(2);
    assert_eq!(tight.total_steps(), 30, "{:?}", o.stats);
    assert!((o.cost() - 3.0).abs() < 1e-9, "{}", o.cost());
    let after = dynobench(&tight);
    assert!(after.feasible(), "the tightened plan: {:?} ({after:?})", after.first_failure());
}
