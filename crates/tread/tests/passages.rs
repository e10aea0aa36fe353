//! Narrow passages through the facade: generated problems as worlds, their own start and goal,
//! and the gate edges that get a robot through an opening 5% wider than itself.

use tread::world::passages::PassageKind;
use tread::{Budget, ExpansionKind, ExpansionSpec, RunConfig, Setup, WorldSpec};

fn config(passage: PassageKind, width: f64, seed: u64, gates: bool) -> RunConfig {
    let mut cfg = RunConfig::new("first-order", WorldSpec::Passage { passage, width, seed });
    cfg.expansion = ExpansionSpec { gates, ..ExpansionSpec::of(ExpansionKind::Random) };
    cfg.budget = Budget {
        iterations: Some(4000),
        time_secs: None,
        first_solution: true,
        max_memory_mib: None,
        reclaim: Default::default(),
    };
    cfg.threads = Some(1);
    cfg
}

#[test]
fn a_passage_world_brings_its_start_and_goal_and_reads_back_as_text() {
    let setup = Setup::new(config(PassageKind::Door, 1.05, 3, true)).unwrap();
    let p = tread::world::passages::generate(PassageKind::Door, 1.05, setup.robot().system.footprint(), 3).unwrap();
    let start = setup.start_pose();
    assert_eq!((start.x, start.y, start.theta), (p.start.x, p.start.y, p.start.theta));
    assert_eq!((setup.problem().goal.x, setup.problem().goal.y), p.goal);
    assert!((p.opening_m - 0.63).abs() < 1e-12, "1.05 × 0.6 m");
    let w = WorldSpec::parse("passage:door:1.05:3", 1.0).unwrap();
    assert_eq!(w, WorldSpec::Passage { passage: PassageKind::Door, width: 1.05, seed: 3 });
    assert_eq!(WorldSpec::parse(&w.label(), 1.0).unwrap(), w);
    let text = toml::to_string(&config(PassageKind::Slot, 1.1, 2, false)).unwrap();
    assert!(text.contains("gates = false") && text.contains("passage = \"slot\""), "{text}");
    assert_eq!(RunConfig::parse(&text).unwrap(), config(PassageKind::Slot, 1.1, 2, false));
}

#[test]
fn gate_edges_take_random_controls_through_openings_five_percent_wider_than_the_robot() {
    // the same seeds without gates find no way through in the same 4 000 iterations
    for (passage, seed) in
        [(PassageKind::Door, 1), (PassageKind::Slot, 2), (PassageKind::Alley, 1), (PassageKind::Rooms, 1)]
    {
        let (setup, out) = tread::run(config(passage, 1.05, seed, true)).unwrap();
        let sol = out.solution.as_ref().unwrap_or_else(|| panic!("{passage:?}: no solution with gates"));
        // replayed from the start by a fresh propagator and checked by the facade; its end is
        // in the goal
        let end = sol.trajectory.last().unwrap();
        let pose = setup.robot().system.pose(end);
        assert!(setup.problem().goal.contains(&pose), "{passage:?}: ends at {pose:?}");
        let (_, off) = tread::run(config(passage, 1.05, seed, false)).unwrap();
        assert!(off.solution.is_none(), "{passage:?}: solved without gates too (the test shows nothing)");
    }
}
