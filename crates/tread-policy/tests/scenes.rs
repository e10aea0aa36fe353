//! The Segway's MuJoCo scenes: each loads with the robot included from its own file; the grid the
//! planner derives from the scene's geoms matches those geoms (cells checked by hand); touching an
//! obstacle is invalid in MuJoCo, and the footprint check on the derived grid agrees; a DIRT+RLC
//! solution replays in a fresh mjData to the goal.

use std::path::PathBuf;
use std::sync::Arc;

use tread_core::{Plan, Pose2, Trajectory, Validity};
use tread_plan::{Dirt, DirtParams, GoalRegion, Planner, Problem, StopCondition};
use tread_policy::{shipped, ExpansionConfig, LearnedExpansion};
use tread_systems::{load_scene, Robot, Scene};
use tread_world::{CollisionChecker, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, OccupancyGrid};

fn scene(name: &str) -> (Robot, Scene) {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("../../mjcf/scenes/segway_{name}.xml"));
    load_scene(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn grid(s: &Scene) -> OccupancyGrid {
    let r = s.resolution_m;
    OccupancyGrid::from_fn((s.workspace[2] / r).round() as usize, (s.workspace[3] / r).round() as usize, r, |x, y| {
        s.blocks_cell(x, y, r)
    })
}

/// A point and whether its cell must be blocked.
type Probe = (f64, f64, bool);

#[test]
fn every_scene_loads_with_the_segway_and_its_grid_matches_the_geoms() {
    let segway = tread_systems::builtin::robot("segway").unwrap().unwrap();
    // (scene, obstacles, [(x, y, blocked)]): points picked by hand from the geoms' sizes
    let cases: [(&str, usize, &[Probe]); 3] = [
        // inner block x 0..11, y 3.4..12; east block x 14.6..16
        (
            "corridor",
            2,
            &[
                (5.0, 5.0, true),
                (5.0, 2.0, false),
                (12.8, 8.0, false),
                (15.5, 8.0, true),
                (11.05, 5.0, true),
                (11.2, 5.0, false),
                (5.0, 3.36, true),
                (5.0, 3.22, false),
            ],
        ),
        // pillars of radius 0.45 at 4, 7, 10
        (
            "pillars",
            9,
            &[(4.0, 4.0, true), (4.44, 4.04, true), (4.6, 4.04, false), (5.5, 5.5, false), (10.0, 10.4, true)],
        ),
        // walls at x 6.8..7.2 with the gap y 3.9..6.1; a 1.2 m crate at (10, 5) turned by 0.5 rad
        (
            "gap",
            3,
            &[
                (7.0, 5.0, false),
                (7.0, 1.0, true),
                (7.0, 3.95, true),
                (7.0, 4.1, false),
                (10.0, 5.65, true),
                (10.55, 5.55, false),
            ],
        ),
    ];
    for (name, n, points) in cases {
        let (robot, s) = scene(name);
        assert_eq!(robot.model_sha256, segway.model_sha256, "{name}: the policies of the included Segway apply");
        assert_eq!(s.obstacles.len(), n, "{name}: {:?}", s.obstacles.iter().map(|o| &o.name).collect::<Vec<_>>());
        assert!(s.start.is_some() && s.goal.is_some());
        let g = grid(&s);
        for &(x, y, blocked) in points {
            assert_eq!(g.point_blocked(x, y), blocked, "{name}: cell at ({x}, {y})");
        }
    }
}

#[test]
fn touching_an_obstacle_is_invalid_and_the_footprint_check_agrees() {
    let (robot, s) = scene("pillars");
    let sys = &robot.system;
    let mut start = vec![0.0; sys.state_dim()];
    sys.rest_state(Pose2::new(1.5, 1.5, std::f64::consts::FRAC_PI_4), &mut start); // facing pillar_1 at (4, 4)
    let mut plan = Plan::new(2);
    plan.push(&[4.0, 4.0], 80);
    let mut traj = Trajectory::default();
    let err = sys.propagator().propagate(&start, &plan, &mut traj).expect_err("it drives into the pillar");
    assert!(err.to_string().contains("touches obstacle \"pillar_1\""), "{err}");
    let contact = err.state_index;
    let checker = CollisionChecker::new(grid(&s), sys.footprint());
    let foot = checker.first_invalid(&**sys, &traj).expect("the footprint meets the pillar's cells too");
    // the footprint check is conservative (blocked cells reach up to a cell's diagonal beyond the
    // pillar), and not by more: the robot drives less than that diagonal plus one planner step's
    // motion between the two
    let (pf, pc) = (sys.pose(traj.state(foot)), sys.pose(traj.state(contact)));
    let step = sys.pose(traj.state(contact - 1)).distance(&pc);
    let diagonal = s.resolution_m * std::f64::consts::SQRT_2;
    println!("footprint at step {foot}, MuJoCo contact at step {contact}: {:.3} m apart", pf.distance(&pc));
    assert!(
        foot <= contact && pf.distance(&pc) <= diagonal + step,
        "footprint at step {foot}, MuJoCo contact at step {contact}: {:.3} m apart, more than {diagonal:.3} + {step:.3} m",
        pf.distance(&pc)
    );
}

fn rlc_solution_replays(name: &str) {
    let (robot, s) = scene(name);
    let checker = Arc::new(CollisionChecker::new(grid(&s), robot.system.footprint()));
    let (start, goal) = (s.start.unwrap(), s.goal.unwrap());
    let mut problem = Problem::new(
        robot.system.clone(),
        checker.clone(),
        start,
        GoalRegion::new(goal.0, goal.1, robot.goal_radius_m),
        s.workspace,
    );
    let params =
        MedialAxisParams { clearance_m: robot.system.footprint().inscribed_radius(), ..MedialAxisParams::default() };
    let field = Arc::new(MedialAxisField::with_clearance(checker.grid(), checker.clearance(), goal, params).unwrap());
    // ordered by the field's h*, as tread's runs are. Validity here is the grid's footprint
    // check, not MuJoCo's contacts as in a scene run, and the first solution in the pillar room
    // took 160 to 2 300 iterations over seeds 1 to 4 (for any of DIRT's give_up_after 0, 3, 8)
    problem.heuristic = Arc::new(MedialAxisCostToGo { field: field.clone(), v_max_mps: robot.system.max_speed_mps() });
    problem.local_goals = Some(field);
    let sac = shipped::for_robot(&robot, "sac").expect("the Segway's policy").unwrap();
    let exp = LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&sac), None).unwrap();
    let mut dirt = Dirt::new(DirtParams { blossom: 1, ..DirtParams::default() }, exp);
    let stop = StopCondition { first_solution: true, ..StopCondition::iterations(4000) };
    let out = dirt.solve(&problem, &stop, 1, &mut ());
    let sol = out.solution.unwrap_or_else(|| panic!("{name}: DIRT+RLC finds a solution within 4 000 iterations"));
    // a fresh propagator (a fresh mjData) replays it: no tipping, no contact, no footprint collision
    let replay = sol.validate(&problem).unwrap_or_else(|e| panic!("{name}: {e}"));
    let end = robot.system.pose(replay.last().unwrap());
    assert!(problem.goal.contains(&end), "{name}: ends at {end:?}");
    assert!(checker.first_invalid(&*robot.system, &replay).is_none());
}

#[test]
fn rlc_solutions_replay_in_the_corridor_and_through_the_gap() {
    rlc_solution_replays("corridor");
    rlc_solution_replays("gap");
}

#[test]
fn an_rlc_solution_replays_in_the_pillar_room() {
    // this one needs DIRT's re-expansions to try random local goals: toward the informed goal
    // alone the tree stalled between the first two pillars
    rlc_solution_replays("pillars");
}
