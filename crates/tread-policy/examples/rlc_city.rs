//! Plan with DIRT and the learned controller (RLC) on a generated city, and compare with random
//! controls under the same iteration budget.
//!
//! `cargo run --release -p tread-policy --example rlc_city [SEED]` (needs ONNX Runtime: run
//! `scripts/bootstrap` once, or set `TREAD_ORT_DYLIB`).

use std::sync::Arc;

use tread_plan::{Dirt, DirtParams, Expansion, GoalRegion, Planner, Problem, RandomExpansion, StopCondition};
use tread_policy::{shipped, ExpansionConfig, LearnedExpansion};
use tread_world::{citygen, CollisionChecker, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, ProblemSet};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    for (name, cost) in compare(seed)? {
        println!("{name:7} {}", cost.map_or("no solution".to_owned(), |c| format!("{c:.1} s")));
    }
    Ok(())
}

/// (expansion, best cost) pairs.
type Costs = Vec<(&'static str, Option<f64>)>;

/// Best cost after 3 000 DIRT iterations with each expansion.
fn compare(seed: u64) -> Result<Costs, Box<dyn std::error::Error>> {
    let robot = tread_systems::builtin::robot("first-order").expect("built in")?;
    let map = citygen::generate(&citygen::CityParams::default(), seed, 1.0);
    let checker = Arc::new(CollisionChecker::new(map, robot.system.footprint(), 0.25));
    let query = ProblemSet::generate(&checker, "city", 1, 60.0, 0.6, seed)?.problems[0];
    let goal = GoalRegion::new(query.goal.x, query.goal.y, robot.goal_radius_m);
    let mut problem = Problem::new(robot.system.clone(), checker.clone(), query.start, goal, [0.0, 0.0, 128.0, 128.0]);
    // one medial-axis field gives both the heuristic h* and the informed local goals φ
    let params =
        MedialAxisParams { clearance_m: robot.system.footprint().inscribed_radius(), ..MedialAxisParams::default() };
    let field =
        Arc::new(MedialAxisField::with_clearance(checker.grid(), checker.clearance(), (goal.x, goal.y), params)?);
    problem.heuristic = Arc::new(MedialAxisCostToGo { field: field.clone(), v_max_mps: robot.system.max_speed_mps() });
    problem.local_goals = Some(field);

    let sac = shipped::policy("first-order", "sac").expect("shipped")?; // the card is checked against the robot
    let mut out = Vec::new();
    for name in ["random", "rlc"] {
        let expansion: Box<dyn Expansion> = match name {
            "rlc" => Box::new(LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&sac), None)?),
            _ => Box::new(RandomExpansion::new(robot.hold_steps)),
        };
        let mut dirt = Dirt::new(DirtParams::default(), expansion);
        let o = dirt.solve(&problem, &StopCondition::iterations(3_000), seed, &mut ());
        if let Some(s) = &o.solution {
            s.validate(&problem)?; // replayed from the start through a fresh propagator
        }
        out.push((name, o.solution.map(|s| s.cost)));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #[test]
    fn rlc_solves_and_beats_random_controls() {
        let r = super::compare(1).expect("runs");
        let rlc = r[1].1.expect("RLC solves the problem within 3000 iterations");
        assert!(r[0].1.is_none_or(|random| rlc < random), "{r:?}");
    }
}
