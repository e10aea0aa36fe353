//! The facade: configurations as data, what `Setup` derives, errors at set-up, solutions as data.

use tread::{
    Budget, ControllerSpec, Error, ExpansionKind, ExpansionSpec, Heuristic, PlannerConfig, Query, RunConfig, Setup,
    SolutionFile, WorldSpec,
};

fn city(size: usize) -> WorldSpec {
    WorldSpec::City { seed: 1, size, resolution_m: 1.0 }
}

fn config_error(cfg: RunConfig) -> (String, String) {
    match Setup::new(cfg) {
        Err(Error::Config { field, message }) => (field, message),
        Err(e) => panic!("expected a configuration error, got {e}"),
        Ok(_) => panic!("expected a configuration error, the set-up succeeded"),
    }
}

#[test]
fn a_configuration_reads_back_from_json_and_toml_unchanged() {
    let mut cfg = RunConfig::new("second-order", WorldSpec::Terrain { seed: 2, size: 48, resolution_m: 0.5 });
    cfg.query = Some(Query::Given { start: [3.0, 4.0, 0.5], goal: [20.0, 21.0] });
    cfg.planner = PlannerConfig::from_name("sst").unwrap().with("delta_bn", 1.5);
    cfg.expansion = ExpansionSpec { later: Some(ControllerSpec::Random), ..ExpansionSpec::of(ExpansionKind::Rlc) };
    cfg.heuristic = Heuristic::Euclidean;
    cfg.budget = Budget {
        iterations: Some(10),
        time_secs: Some(0.25),
        first_solution: true,
        max_memory_mib: None,
        reclaim: Default::default(),
    };
    cfg.seed = 9;
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(RunConfig::parse(&json).unwrap(), cfg);
    let text = toml::to_string(&cfg).unwrap();
    assert_eq!(RunConfig::parse(&text).unwrap(), cfg);
    assert_eq!(cfg.expansion.name(), "pursued-rlc-random");
}

#[test]
fn unknown_fields_and_values_are_refused_by_name() {
    let e = RunConfig::parse("world = { kind = \"city\", seed = 1 }\nblosom = 5").unwrap_err().to_string();
    assert!(e.contains("blosom"), "{e}");
    let e = RunConfig::parse("world = { kind = \"city\", seed = 1 }\nheuristic = \"bogus\"").unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
}

#[test]
fn bad_numbers_are_refused_with_the_field_the_value_and_the_limit() {
    let mut cfg = RunConfig::new("first-order", WorldSpec::City { seed: 1, size: 96, resolution_m: f64::NAN });
    let (field, msg) = config_error(cfg.clone());
    assert_eq!(field, "world.resolution_m");
    assert!(msg.contains("NaN") && msg.contains("> 0"), "{msg}");
    cfg.world = WorldSpec::City { seed: 1, size: 200_000, resolution_m: 1.0 };
    let (field, msg) = config_error(cfg.clone());
    assert_eq!(field, "world.size");
    assert!(msg.contains("200000") && msg.contains("16384"), "{msg}");
    cfg.world = city(96);
    cfg.planner = PlannerConfig::default().with("blossom", 0);
    let (field, msg) = config_error(cfg.clone());
    assert_eq!(field, "planner.blossom");
    assert!(msg.contains("is 0") && msg.contains("[1, 1024]"), "{msg}");
    // a tunable the planner does not declare, one of the wrong type, and one not finite
    cfg.planner = PlannerConfig::default().with("goal_bias", 0.5);
    let (field, msg) = config_error(cfg.clone());
    assert_eq!(field, "planner");
    assert!(msg.contains("goal_bias") && msg.contains("blossom"), "{msg}");
    cfg.planner = PlannerConfig::default().with("prune", 3);
    let (field, msg) = config_error(cfg.clone());
    assert!(field == "planner.prune" && msg.contains("is 3") && msg.contains("boolean"), "{field}: {msg}");
    cfg.planner = PlannerConfig::from_name("rrt").unwrap().with("goal_bias", f64::NAN);
    let (field, msg) = config_error(cfg.clone());
    assert!(field == "planner.goal_bias" && msg.contains("NaN"), "{field}: {msg}");
    cfg.planner = PlannerConfig::default();
    for t in [-1.0, f64::NAN, f64::INFINITY] {
        cfg.budget = Budget::time_secs(t);
        let (field, _) = config_error(cfg.clone());
        assert_eq!(field, "budget.time_secs");
    }
    cfg.budget = Budget {
        iterations: None,
        time_secs: None,
        first_solution: false,
        max_memory_mib: None,
        reclaim: Default::default(),
    };
    assert_eq!(config_error(cfg.clone()).0, "budget");
    cfg.budget = Budget::iterations(10);
    cfg.query = Some(Query::Given { start: [f64::INFINITY, 1.0, 0.0], goal: [5.0, 5.0] });
    assert_eq!(config_error(cfg.clone()).0, "start");
    cfg.query = None;
    for t in [0, 257, usize::MAX] {
        cfg.threads = Some(t);
        let (field, msg) = config_error(cfg.clone());
        assert_eq!(field, "threads");
        assert!(msg.contains(&format!("is {t}")) && msg.contains("[1, 256]"), "{msg}");
    }
}

#[test]
fn a_policy_for_another_robot_and_a_scene_with_another_robot_fail_at_set_up() {
    let card = concat!(env!("CARGO_MANIFEST_DIR"), "/../../training/policies/diff_drive_second_order/sac.card.json");
    let mut cfg = RunConfig::new("first-order", city(96));
    cfg.expansion = ExpansionSpec { rlc_policy: Some(card.into()), ..ExpansionSpec::of(ExpansionKind::Rlc) };
    let e = Setup::new(cfg).unwrap_err().to_string();
    assert!(e.contains("SHA-256"), "{e}");
    let mut cfg = RunConfig::new("first-order", WorldSpec::Scene { scene: "corridor".into() });
    cfg.budget = Budget::iterations(5);
    let (field, msg) = config_error(cfg.clone());
    assert_eq!(field, "robot");
    assert!(msg.contains("not the robot of scene"), "{msg}");
    cfg.robot = Some("segway".into());
    Setup::new(cfg).expect("the Segway is the corridor's robot");
}

#[test]
fn the_set_up_derives_the_field_heuristic_local_goals_and_lower_bound() {
    let mut cfg = RunConfig::new("first-order", city(96));
    cfg.expansion = ExpansionSpec::of(ExpansionKind::Random);
    cfg.heuristic = Heuristic::Euclidean;
    let plain = Setup::new(cfg.clone()).unwrap();
    assert!(plain.problem().local_goals.is_none(), "random controls and the Euclidean heuristic need no field");
    cfg.heuristic = Heuristic::Field;
    let informed = Setup::new(cfg.clone()).unwrap();
    assert!(informed.problem().local_goals.is_some());
    let start = informed.start_pose();
    let field = informed.medial_axis().expect("obstacle map: the medial-axis field");
    // the ordering heuristic is h* of the field at top speed, the bound stays admissible
    let v = informed.robot().system.max_speed_mps();
    let h = informed.problem().heuristic.cost_to_go(&start);
    let h_star = field.h(start.x, start.y);
    assert!(h_star.is_finite(), "the start reaches the goal");
    assert!((h - h_star / v).abs() < 1e-9, "{h} vs {}", h_star / v);
    assert!(informed.problem().bound.cost_to_go(&start) <= informed.lower_bound() + 1e-9);
    assert_eq!(informed.problem().workspace, [0.0, 0.0, 96.0, 96.0]);
    // a learned expansion gets φ even with the Euclidean heuristic
    cfg.heuristic = Heuristic::Euclidean;
    cfg.expansion = ExpansionSpec::of(ExpansionKind::Rlc);
    assert!(Setup::new(cfg).unwrap().problem().local_goals.is_some());
}

#[test]
fn the_set_up_derives_the_optimisers_routes_on_maps_and_none_on_cost_maps() {
    let setup = Setup::new(RunConfig::new("second-order", city(96))).unwrap();
    let routes = setup.routes().unwrap().expect("an obstacle map has routes");
    assert_eq!(routes.count(), tread::world::ROUTE_MARGINS_M.len());
    let start = setup.start_pose();
    let metres = setup.lower_bound() * setup.robot().system.max_speed_mps();
    let checker = &setup.world().checker;
    let r_in = setup.robot().system.footprint().inscribed_radius();
    let mut path = Vec::new();
    for k in 0..routes.count() {
        assert!(routes.route(k, start.x, start.y, &mut path), "route {k}");
        let goal = setup.problem().goal;
        assert_eq!(path.last(), Some(&[goal.x, goal.y]), "route {k} ends at the goal");
        let len: f64 = path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum();
        // no path with room for the robot is shorter than the lower bound's, and a route is a
        // street route, not a detour
        assert!(len >= metres - 1e-9 && len <= 1.25 * metres, "route {k}: {len:.1} m, the bound's {metres:.1} m");
        // its corners are cells with the robot's inscribed radius clear of every obstacle
        for p in &path[..path.len() - 1] {
            let c = checker.clearance_at(p[0], p[1]);
            assert!(c >= r_in - 1e-9, "route {k}: a corner at {p:?} has {c} m");
        }
    }
    // a cost map has none: its field's Theta* path is already the cheapest way
    let terrain = RunConfig::new("first-order", WorldSpec::Terrain { seed: 2, size: 48, resolution_m: 0.5 });
    assert!(Setup::new(terrain).unwrap().routes().unwrap().is_none());
}

#[test]
fn one_set_up_runs_like_a_fresh_one_for_every_variant() {
    let mut cfg = RunConfig::new("first-order", city(96));
    cfg.budget = Budget::iterations(800);
    let shared = Setup::new(cfg.clone()).unwrap();
    for kind in [ExpansionKind::Random, ExpansionKind::Slc] {
        let run = RunConfig { expansion: ExpansionSpec::of(kind), seed: 4, ..cfg.clone() };
        let a = shared.run_config(&run, &mut (), None).unwrap();
        let (_, b) = tread::run(run).unwrap();
        assert_eq!(a.outcome.tree.len(), b.outcome.tree.len());
        for (id, n) in a.outcome.tree.nodes() {
            assert_eq!(n.g.to_bits(), b.outcome.tree.node(id).g.to_bits());
            assert_eq!(a.outcome.tree.state(id), b.outcome.tree.state(id));
        }
    }
    // a set-up without the field (random controls, Euclidean heuristic) computes it for a
    // learned run, which then matches a fresh set-up of that run
    let plain = RunConfig {
        heuristic: Heuristic::Euclidean,
        expansion: ExpansionSpec::of(ExpansionKind::Random),
        ..cfg.clone()
    };
    let lazy = Setup::new(plain.clone()).unwrap();
    assert!(lazy.problem().local_goals.is_none());
    let run = RunConfig { expansion: ExpansionSpec::of(ExpansionKind::Slc), seed: 4, ..plain };
    let a = lazy.run_config(&run, &mut (), None).unwrap();
    let (_, b) = tread::run(run).unwrap();
    assert_eq!(a.outcome.tree.len(), b.outcome.tree.len());
    assert_eq!(a.solution.map(|s| s.cost.to_bits()), b.solution.map(|s| s.cost.to_bits()));
    let other = RunConfig { world: city(64), ..cfg };
    assert_eq!(config_error_of_run(&shared, &other), "run");
}

fn config_error_of_run(setup: &Setup, cfg: &RunConfig) -> String {
    match setup.run_config(cfg, &mut (), None) {
        Err(Error::Config { field, .. }) => field,
        other => panic!("expected a configuration error, got {other:?}"),
    }
}

#[test]
fn a_solution_file_replays_to_the_same_end_state_and_cost() {
    for world in [city(96), WorldSpec::Terrain { seed: 1, size: 48, resolution_m: 0.5 }] {
        let mut cfg = RunConfig::new("first-order", world);
        cfg.budget = Budget::iterations(3000);
        let (setup, out) = tread::run(cfg).unwrap();
        let file = out.solution_file(&setup).expect("solved");
        let back = SolutionFile::parse(&file.to_json(), "memory").unwrap();
        assert_eq!(back, file, "the JSON reads back bit for bit");
        let r = back.replay().unwrap();
        assert!(r.invalid.is_none() && r.in_goal);
        assert_eq!(r.end_state(), file.states.last().unwrap().as_slice());
        assert_eq!(r.cost.to_bits(), file.cost.to_bits());
        assert_eq!(r.trajectory.len(), file.states.len());
    }
}

#[test]
fn a_cancelled_run_returns_what_it_found() {
    let mut cfg = RunConfig::new("first-order", city(96));
    cfg.budget = Budget::iterations(1_000_000);
    let setup = Setup::new(cfg.clone()).unwrap();
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    struct StopAt(std::sync::Arc<std::sync::atomic::AtomicBool>);
    impl tread::plan::Observer for StopAt {
        fn iteration_done(&mut self, iteration: u64, _: usize) {
            // the iterations of all the run's trees (two here), which go up by more than one at
            // a time when the other tree's come in between
            if iteration >= 5000 {
                self.0.store(true, std::sync::atomic::Ordering::SeqCst);
            }
        }
    }
    let out = setup.run_config(&cfg, &mut StopAt(flag.clone()), Some(flag)).unwrap();
    // the flag is read between iterations, and a round's iterations are merged together (the
    // learned controller on this analytic drive goes by rounds of 32 after its first solution;
    // with the optimiser, on one tree; with two, each tree ends its round, and the other's last
    // round may have come in while the observer was told)
    let get = |k: &str| out.config.planner.set.get(k).and_then(toml::Value::as_integer).unwrap() as u64;
    let (round, trees) = (get("round"), get("trees"));
    assert_eq!((round, trees), (tread::LEARNED_ROUND as u64, 1), "the run's defaults with the optimiser");
    let ceiling = 5000 + (trees + 1) * round;
    assert!(out.outcome.iterations <= ceiling, "{} iterations, the flag at 5000", out.outcome.iterations);
    assert!(out.solution.is_some(), "5000 iterations solve this problem; the solution is kept");
}

/// A 12 m x 6 m map at 6 cm per cell, a one-cell wall across it at x = 6 m with one gap of
/// `gap_cells`, centred on y = 3 m.
fn wall_with_gap(dir: &std::path::Path, gap_cells: usize) -> std::path::PathBuf {
    let (w, h) = (200usize, 100usize);
    let lo = h / 2 - gap_cells / 2;
    let rows: Vec<String> = (0..h)
        .rev()
        .map(|y| (0..w).map(|x| if x == w / 2 && !(lo..lo + gap_cells).contains(&y) { '@' } else { '.' }).collect())
        .collect();
    let path = dir.join(format!("gap{gap_cells}.map"));
    std::fs::write(&path, format!("type octile\nheight {h}\nwidth {w}\nmap\n{}\n", rows.join("\n"))).unwrap();
    path
}

#[test]
fn the_robot_drives_through_a_gap_ten_percent_wider_than_itself_and_a_safety_margin_closes_it() {
    let dir = std::env::temp_dir().join(format!("tread-gap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 11 cells: 0.66 m, 1.1 x the first-order robot's 0.6 m width
    let map = wall_with_gap(&dir, 11);
    let mut cfg = RunConfig::new("first-order", WorldSpec::Map { path: map, resolution_m: 0.06 });
    cfg.query = Some(Query::Given { start: [2.0, 3.0, 0.0], goal: [10.0, 3.0] });
    cfg.expansion = ExpansionSpec::of(ExpansionKind::Rlc);
    cfg.budget = Budget {
        iterations: Some(300),
        time_secs: None,
        first_solution: true,
        max_memory_mib: None,
        reclaim: Default::default(),
    };
    let setup = Setup::new(cfg.clone()).unwrap();
    assert_eq!(setup.world().checker.safety_margin_m(), 0.0);
    let out = setup.run().unwrap();
    let s = out.solution.as_ref().expect("through the gap");
    // it went through: the wall is at x = 6 m, the goal beyond it
    assert!(s.trajectory.states().any(|st| (st[0] - 6.03).abs() < 0.1 && (st[1] - 3.0).abs() < 0.1));
    let file = out.solution_file(&setup).unwrap();
    let replay = file.replay().unwrap();
    assert!(replay.invalid.is_none() && replay.in_goal, "{:?}", replay.invalid);
    // 4 cm kept on each side leaves 0.58 m: no way through, and the replay of the plan found
    // without the margin says it collides
    cfg.safety_margin_m = Some(0.04);
    let setup = Setup::new(cfg.clone()).unwrap();
    assert_eq!(setup.world().checker.safety_margin_m(), 0.04);
    assert!(setup.run().unwrap().solution.is_none());
    let mut with_margin = file.clone();
    with_margin.config.safety_margin_m = Some(0.04);
    assert!(with_margin.replay().unwrap().invalid.is_some());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_experiment_sets_a_safety_margin_for_all_runs_or_per_variant() {
    use tread::experiment::{Experiment, RunKey};
    let text = r#"
name = "margins"
robot = "first-order"
seeds = 1
problems = 1
iterations = 10
safety_margin_m = 0.05
maps = ["city:1:64"]
[[variant]]
name = "kept"
[[variant]]
name = "none"
safety_margin_m = 0.0
"#;
    let e = Experiment::parse(text, "margins.toml").unwrap();
    let margin = |variant| e.run_config(&RunKey { map: 0, problem: 0, variant, seed: 1 }).unwrap().safety_margin_m;
    assert_eq!((margin(0), margin(1)), (Some(0.05), Some(0.0)));
    e.validate("margins.toml").unwrap();
    let bad = Experiment::parse(&text.replace("0.05", "-0.05"), "bad.toml").unwrap();
    let err = bad.validate("bad.toml").unwrap_err().to_string();
    assert!(err.contains("safety_margin_m") && err.contains("-0.05"), "{err}");
}

#[test]
fn the_same_seed_gives_the_same_tree_on_one_two_and_four_threads() {
    // the Segway's Blossom propagates on the threads (its learned rollouts too); the first-order
    // drive is cheap to propagate and stays on one
    for (robot, kind, iterations) in [
        ("segway", ExpansionKind::Rlc, 25),
        ("segway", ExpansionKind::Random, 40),
        ("first-order", ExpansionKind::Rlc, 300),
    ] {
        let mut cfg = RunConfig::new(robot, city(64));
        cfg.expansion = ExpansionSpec::of(kind);
        cfg.budget = Budget::iterations(iterations);
        cfg.seed = 3;
        let setup = Setup::new(cfg.clone()).unwrap();
        let runs: Vec<_> = [1, 2, 4]
            .into_iter()
            .map(|t| setup.run_config(&RunConfig { threads: Some(t), ..cfg.clone() }, &mut (), None).unwrap())
            .collect();
        let one = &runs[0].outcome;
        assert!(one.tree.len() > 10, "{robot}: the tree grew ({} nodes)", one.tree.len());
        for (t, run) in [2, 4].into_iter().zip(&runs[1..]) {
            let other = &run.outcome;
            let what = format!("{robot} {kind:?} on {t} threads");
            assert_eq!(other.tree.len(), one.tree.len(), "{what}");
            assert_eq!(other.propagations, one.propagations, "{what}");
            for (id, n) in one.tree.nodes() {
                let m = other.tree.node(id);
                assert_eq!((n.parent, n.g.to_bits()), (m.parent, m.g.to_bits()), "{what}: node {id:?}");
                assert_eq!(one.tree.state(id), other.tree.state(id), "{what}: node {id:?}");
                assert_eq!(one.tree.edge_poses(id), other.tree.edge_poses(id), "{what}: node {id:?}");
            }
        }
    }
}

#[test]
fn in_a_scene_mujoco_decides_validity_and_the_grid_only_with_a_safety_margin() {
    use tread::core::{Plan, Pose2};
    // drive straight past pillar_1 (centre (4, 4), radius 0.45 m) with the robot's side 5 cm from
    // it: no contact, but closer than the 0.1 m grid's blocked cells reach around the pillar
    let spec = WorldSpec::Scene { scene: "pillars".into() };
    let (robot, world) = tread::World::load(&spec, None).unwrap();
    let half_width = robot.system.footprint().vertices().iter().map(|v| v[1]).fold(f64::MIN, f64::max);
    let y = 4.0 - 0.45 - half_width - 0.05;
    let mut start = vec![0.0; robot.system.state_dim()];
    robot.system.rest_state(Pose2::new(2.0, y, 0.0), &mut start);
    let mut plan = Plan::new(2);
    plan.push(&[3.0, 3.0], 100); // 5 s at about 0.8 m/s: past the pillar
    let (traj, invalid) = tread::propagate(&robot, Some(&world), &start, &plan).unwrap();
    assert_eq!(invalid, None, "no contact with the pillar");
    let end = robot.system.pose(traj.last().unwrap());
    assert!(end.x > 4.5 && (end.y - y).abs() < 0.03, "it drove past the pillar, straight: {end:?}");
    assert!(
        tread::core::Validity::first_invalid(&*world.checker, &*robot.system, &traj).is_some(),
        "the grid's check alone refuses it: the test passes closer than the grid's conservatism"
    );
    // a safety margin is the grid's to keep
    let (_, with_margin) = tread::World::load_with_margin(&spec, None, Some(0.01)).unwrap();
    let (_, invalid) = tread::propagate(&robot, Some(&with_margin), &start, &plan).unwrap();
    assert!(invalid.is_some(), "with a 1 cm margin the grid decides, and refuses it");
    // and a plan into the pillar stays invalid through MuJoCo's contact
    let mut into = Vec::new();
    into.resize(robot.system.state_dim(), 0.0);
    robot.system.rest_state(Pose2::new(2.0, 4.0, 0.0), &mut into);
    let (_, invalid) = tread::propagate(&robot, Some(&world), &into, &plan).unwrap();
    assert!(invalid.is_some_and(|m| m.contains("pillar")), "driving into the pillar is a contact");
}

#[test]
fn a_run_goes_by_rounds_with_the_learned_controller_toward_a_goal_region_only() {
    let round = |s: &Setup| s.config().planner.set.get("round").and_then(toml::Value::as_integer);
    // the learned controller on an analytic drive toward the goal disc: rounds of 32
    let region = Setup::new(RunConfig::new("first-order", city(96))).unwrap();
    assert_eq!(round(&region), Some(tread::LEARNED_ROUND as i64));
    // the same problem toward a goal pose: one node at a time
    let p = region.problem();
    let (s, g) = (p.system.pose(&p.start), p.goal);
    let mut cfg = RunConfig::new("first-order", city(96));
    cfg.query = Some(Query::Pose { start: [s.x, s.y, s.theta], goal: [g.x, g.y, 0.0] });
    let pose = Setup::new(cfg.clone()).unwrap();
    assert!(pose.problem().pose_goal.is_some());
    assert_eq!(round(&pose), Some(1));
    // and toward its disc again (--disc-goal), rounds
    cfg.disc_goal = true;
    assert_eq!(round(&Setup::new(cfg).unwrap()), Some(tread::LEARNED_ROUND as i64));
    // random controls, and a round the run sets itself, are left alone
    let mut random = RunConfig::new("first-order", city(96));
    random.expansion = ExpansionSpec { kind: ExpansionKind::Random, ..ExpansionSpec::default() };
    assert_eq!(round(&Setup::new(random).unwrap()), Some(1));
    let mut set = RunConfig::new("first-order", city(96));
    set.planner.set.insert("round".into(), toml::Value::Integer(4));
    assert_eq!(round(&Setup::new(set).unwrap()), Some(4));
}

#[test]
fn a_run_grows_two_trees_with_the_learned_controller_toward_a_goal_region_without_the_optimiser() {
    let trees =
        |cfg: RunConfig| Setup::new(cfg).unwrap().config().planner.set.get("trees").and_then(toml::Value::as_integer);
    let mut off = RunConfig::new("first-order", city(96));
    off.optimise = tread::Optimise::Off;
    assert_eq!(trees(off.clone()), Some(tread::LEARNED_TREES as i64));
    // with the optimiser (the default), random controls, a simulator: one tree
    assert_eq!(trees(RunConfig::new("first-order", city(96))), Some(1));
    let mut random = off.clone();
    random.expansion = ExpansionSpec { kind: ExpansionKind::Random, ..ExpansionSpec::default() };
    assert_eq!(trees(random), Some(1));
    let mut segway = RunConfig::new("segway", city(64));
    segway.optimise = tread::Optimise::Off;
    assert_eq!(trees(segway), Some(1));
    // and the trees a run sets itself are kept; out of range, refused by name
    let mut set = off.clone();
    set.planner.set.insert("trees".into(), toml::Value::Integer(3));
    assert_eq!(trees(set.clone()), Some(3));
    set.planner.set.insert("trees".into(), toml::Value::Integer(0));
    let Err(e) = Setup::new(set) else { panic!("0 trees were accepted") };
    let e = e.to_string();
    assert!(e.contains("planner.trees") && e.contains("is 0") && e.contains("[1, 256]"), "{e}");
}
