//! The optimiser's pursuits: the learned controller re-driving the rest of a solution along its
//! path ([`tread_plan::Expansion::drive_along`]), in a generated city with the exact collision
//! check. A pursuit kept makes the solution cheaper, the solution replays valid into the goal
//! through a fresh propagator, and the same seed gives the same solution. Which systems pursue:
//! those whose windows do not join the plan again (speeds in the state, a simulator), not the
//! first-order drive. Route pursuits: the same controller driving along the world's routes to
//! the goal ([`tread_world::RouteField`]), which may go another way than the solution.

use std::sync::Arc;

use tread_plan::{Dirt, DirtParams, GoalRegion, OptimiserParams, Planner, Problem, StopCondition};
use tread_policy::{shipped, ExpansionConfig, LearnedExpansion};
use tread_world::{
    citygen, CollisionChecker, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, ProblemSet, RouteField,
    ROUTE_MARGINS_M,
};

/// A generated 64 x 64 m city at 0.5 m, one of its problems, the medial-axis field as heuristic
/// and local goals, and the optimiser on; with the city's collision checker.
fn city_problem(robot: &tread_systems::Robot, index: usize) -> (Problem, Arc<CollisionChecker>) {
    let params = citygen::CityParams { width: 128, height: 128, ..citygen::CityParams::default() };
    let grid = citygen::generate(&params, 3, 0.5);
    let checker = Arc::new(CollisionChecker::new(grid, robot.system.footprint()));
    let clearance = robot.system.footprint().inscribed_radius();
    let set = ProblemSet::generate(&checker, "pursuit", index + 1, 40.0, clearance, 3).expect("problems");
    let q = &set.problems[index];
    let goal = GoalRegion::new(q.goal.x, q.goal.y, robot.goal_radius_m);
    let mut p = Problem::new(robot.system.clone(), checker.clone(), q.start, goal, [0.0, 0.0, 64.0, 64.0]);
    let mparams = MedialAxisParams { clearance_m: clearance, ..MedialAxisParams::default() };
    let field = Arc::new(
        MedialAxisField::with_clearance(checker.grid(), checker.clearance(), (q.goal.x, q.goal.y), mparams)
            .expect("field"),
    );
    p.heuristic = Arc::new(MedialAxisCostToGo { field: field.clone(), v_max_mps: robot.system.max_speed_mps() });
    p.local_goals = Some(field);
    p.optimise = Some(OptimiserParams::default());
    (p, checker)
}

/// DIRT + RLC (the card's Blossom) on `p` for `iterations`, seed 7; the solution checked by the
/// independent replay (valid in the world, in the goal, at the cost reported).
fn solve_checked(name: &str, robot: &tread_systems::Robot, p: &Problem, iterations: u64) -> tread_plan::Outcome {
    let rlc = shipped::policy(name, "sac").expect("shipped").expect("valid");
    let blossom = if name == "segway" { 1 } else { 5 };
    let exp = LearnedExpansion::new(robot, ExpansionConfig::RLC, Some(&rlc), None).expect("fits");
    let out = Dirt::new(DirtParams { blossom, ..DirtParams::default() }, exp).solve(
        p,
        &StopCondition::iterations(iterations),
        7,
        &mut (),
    );
    let s = out.solution.as_ref().unwrap_or_else(|| panic!("{name}: no solution in {iterations} iterations"));
    let replay = s.validate(p).unwrap_or_else(|e| panic!("{name}: {e}"));
    let cost = p.cost.trajectory_cost(&*robot.system, &replay);
    assert!((cost - s.cost).abs() < 1e-9, "{name}: replayed {cost}, reported {}", s.cost);
    out
}

#[test]
fn pursuits_shorten_second_order_and_segway_solutions_into_valid_plans_and_the_first_order_does_not_pursue() {
    for (name, iterations) in [("second-order", 3_000), ("segway", 400), ("first-order", 3_000)] {
        let robot = tread_systems::builtin::robot(name).expect("built in").expect("loads");
        let (p, _) = city_problem(&robot, 0);
        let out = solve_checked(name, &robot, &p, iterations);
        let s = out.solution.as_ref().expect("solved");
        let o = out.optimiser;
        if name == "first-order" {
            assert_eq!(o.pursuits, 0, "{name}: its windows join the plan exactly; {o:?}");
            continue;
        }
        assert!(o.pursuits >= 1 && o.pursued >= 1 && o.pursued <= o.pursuits, "{name}: {o:?}");
        assert!(o.improvements >= o.pursued, "{name}: {o:?}");
        assert!(s.cost < out.tree_best_cost, "{name}: {} against the tree's {}", s.cost, out.tree_best_cost);
        // each optimised row of the trace lowered the best cost
        assert!(out.trace.windows(2).all(|w| !w[1].optimised || w[1].best_cost < w[0].best_cost), "{name}");
        let again = solve_checked(name, &robot, &p, iterations);
        let bits = |o: &tread_plan::Outcome| {
            let s = o.solution.as_ref().expect("solved");
            let c: Vec<u64> = s.plan.segments().flat_map(|g| g.control.iter().map(|v| v.to_bits())).collect();
            (c, s.cost.to_bits(), o.tree.len(), o.optimiser)
        };
        assert_eq!(bits(&out), bits(&again), "{name}: the same seed, the same solution");
    }
}

#[test]
fn route_pursuits_drive_along_the_worlds_routes_into_valid_cheaper_plans_the_same_on_every_run() {
    for (name, iterations) in [("second-order", 3_000), ("segway", 400), ("first-order", 3_000)] {
        let robot = tread_systems::builtin::robot(name).expect("built in").expect("loads");
        let (mut p, checker) = city_problem(&robot, 0);
        let routes = RouteField::new(
            checker.grid(),
            checker.clearance(),
            robot.system.footprint().inscribed_radius(),
            (p.goal.x, p.goal.y),
            &ROUTE_MARGINS_M,
            |_| 1.0,
        )
        .expect("routes");
        p.routes = Some(Arc::new(routes));
        let out = solve_checked(name, &robot, &p, iterations);
        let s = out.solution.as_ref().expect("solved");
        let o = out.optimiser;
        assert!(o.route_pursuits >= 1 && o.routed >= 1 && o.routed <= o.route_pursuits, "{name}: {o:?}");
        assert!(o.improvements >= o.routed + o.pursued, "{name}: {o:?}");
        assert!(s.cost < out.tree_best_cost, "{name}: {} against the tree's {}", s.cost, out.tree_best_cost);
        let again = solve_checked(name, &robot, &p, iterations);
        assert_eq!(again.solution.as_ref().map(|s| s.cost.to_bits()), Some(s.cost.to_bits()), "{name}");
        assert_eq!(again.optimiser, o, "{name}: the same seed, the same rounds");
    }
}
