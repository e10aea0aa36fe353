//! Plan with DIRT on a generated city map, in a few lines of the Rust API.
//!
//! `cargo run --release -p tread-plan --example plan_city [SEED]`

use std::sync::Arc;

use tread_core::Pose2;
use tread_plan::{Dirt, DirtParams, GoalRegion, Planner, Problem, RandomExpansion, StopCondition};
use tread_world::{citygen, CollisionChecker, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, ProblemSet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    plan(seed)
}

fn plan(seed: u64) -> Result<(), Box<dyn std::error::Error>> {
    // the robot, from its MJCF; a 128 m x 128 m city at 1 m per cell
    let robot = tread_systems::builtin::robot("first-order").expect("built in")?;
    let map = citygen::generate(&citygen::CityParams::default(), seed, 1.0);
    let checker = Arc::new(CollisionChecker::new(map, robot.system.footprint(), 0.25));
    // a start and goal at least 60 m apart, both with room to turn
    let query = ProblemSet::generate(&checker, "city", 1, 60.0, 0.6, seed)?.problems[0];
    let goal = GoalRegion::new(query.goal.x, query.goal.y, robot.goal_radius_m);
    let mut problem = Problem::new(robot.system.clone(), checker.clone(), query.start, goal, [0.0, 0.0, 128.0, 128.0]);
    // the paper's informed heuristic: h* of the medial-axis field, as time at top speed
    let field = MedialAxisField::new(checker.grid(), (goal.x, goal.y), MedialAxisParams::default())?;
    problem.heuristic =
        Arc::new(MedialAxisCostToGo { field: Arc::new(field), v_max_mps: robot.system.max_speed_mps() });

    let mut dirt = Dirt::new(DirtParams::default(), RandomExpansion::new(robot.hold_steps));
    let out = dirt.solve(&problem, &StopCondition::iterations(20_000), seed, &mut ());
    let solution = out.solution.as_ref().ok_or("no solution within 20000 iterations")?;
    let replay = solution.validate(&problem)?; // an independent replay from the start
    let end: Pose2 = robot.system.pose(replay.last().expect("non-empty"));
    println!(
        "solved: {:.1} s of driving ({:.2} x the lower bound), {} nodes, first solution after {} iterations; ends at ({:.2}, {:.2})",
        solution.cost,
        solution.cost / problem.lower_bound_secs(),
        out.tree.len(),
        out.first_solution().map_or(0, |f| f.iteration),
        end.x,
        end.y
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_example_runs() {
        super::plan(1).expect("the example plans");
    }
}
