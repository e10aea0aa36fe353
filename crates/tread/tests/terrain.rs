//! Planning on terrain scenes: the local-goal field weighs the slope and goes around what the
//! robot cannot climb, scenes give generated problems beyond their own, and a terrain card can be
//! named as `shipped:NAME`.

use tread::{ExpansionKind, ExpansionSpec, Field, Query, RunConfig, Setup, WorldSpec};

fn ridge(query: Option<Query>) -> RunConfig {
    let mut cfg = RunConfig::new("segway", WorldSpec::Scene { scene: "ridge".into() });
    cfg.query = query;
    cfg
}

#[test]
fn on_the_ridge_the_field_leads_around_the_flanks_the_robot_cannot_climb() {
    let setup = Setup::new(ridge(None)).unwrap();
    let field = setup.field().unwrap();
    assert!(matches!(field, Field::CostField(_)), "a terrain scene's field is Theta* over the slope rate");
    let scene = setup.world().scene.as_ref().expect("a scene");
    let start = setup.start_pose();
    let goal = field.goal();
    // the straight line from start to goal crosses cells too steep to stand on
    let crosses = (0..=1000).any(|k| {
        let t = k as f64 / 1000.0;
        scene.too_steep(start.x + t * (goal.0 - start.x), start.y + t * (goal.1 - start.y))
    });
    assert!(crosses, "the ridge's flank lies across the straight way");
    // following φ from the start reaches the goal over ground the robot can stand on
    let (mut x, mut y) = (start.x, start.y);
    let mut length = 0.0;
    for _ in 0..10_000 {
        if (x - goal.0).hypot(y - goal.1) < 0.2 {
            break;
        }
        let (nx, ny) = field.local_goal(x, y).expect("every reachable cell has a local goal");
        let d = (nx - x).hypot(ny - y);
        assert!(d > 0.0, "φ moves on at {x},{y}");
        for k in 0..=20 {
            let t = k as f64 / 20.0;
            let (px, py) = (x + t * (nx - x), y + t * (ny - y));
            assert!(!scene.too_steep(px, py), "φ's segment {x},{y} → {nx},{ny} crosses steep ground at {px},{py}");
        }
        length += d;
        (x, y) = (nx, ny);
    }
    assert!((x - goal.0).hypot(y - goal.1) < 0.2, "φ reached the goal: stopped at {x},{y}");
    let straight = (goal.0 - start.x).hypot(goal.1 - start.y);
    assert!(length > straight * 1.01, "the way round is longer than the straight line: {length} vs {straight}");
    // the lower bound stays the plain geodesic to the goal disc at top speed: no more than the
    // field's way, no less than the straight line
    let v_max = setup.robot().system.max_speed_mps();
    let r = setup.problem().goal.radius_m;
    let lb = setup.lower_bound();
    assert!(lb <= (length - r) / v_max + 1e-9, "{lb} vs {}", (length - r) / v_max);
    assert!(lb >= (straight - r) / v_max - 1e-9, "{lb} vs {}", (straight - r) / v_max);
}

#[test]
fn a_scene_gives_generated_problems_after_its_own() {
    let own = Setup::new(ridge(None)).unwrap().start_pose();
    let mut starts = vec![own];
    for index in 0..3 {
        let setup = Setup::new(ridge(Some(Query::Generated { index, seed: 7 }))).unwrap();
        let p = setup.start_pose();
        let scene = setup.world().scene.as_ref().unwrap();
        assert!(!scene.too_steep(p.x, p.y), "generated start {p:?} on ground the robot can stand on");
        assert!(starts.iter().all(|s| (s.x - p.x).hypot(s.y - p.y) > 1e-6), "a new start: {p:?}");
        starts.push(p);
    }
    // and an experiment's problem i ≥ 1 is generated problem i − 1
    let exp = tread::experiment::Experiment::parse(
        r#"name = "t"
        robot = "segway"
        maps = ["scene:ridge"]
        problems = 3
        seeds = 1
        problem_seed = 7
        time_secs = 1.0
        [[variant]]
        name = "RLC"
        expansion = "rlc"
        "#,
        "t.toml",
    )
    .unwrap();
    let runs = exp.runs();
    let queries: Vec<Option<Query>> = runs.iter().map(|r| exp.run_config(r).unwrap().query).collect();
    assert_eq!(
        queries,
        [None, Some(Query::Generated { index: 0, seed: 7 }), Some(Query::Generated { index: 1, seed: 7 })]
    );
}

#[test]
fn a_shipped_card_is_named_by_shipped_name_and_a_wrong_name_lists_the_robots_cards() {
    let mut cfg = ridge(None);
    cfg.expansion = ExpansionSpec { rlc_policy: Some("shipped:sac".into()), ..ExpansionSpec::of(ExpansionKind::Rlc) };
    let setup = Setup::new(cfg.clone()).unwrap();
    setup.expansion(&cfg.expansion).expect("the Segway's shipped SAC card");
    cfg.expansion.rlc_policy = Some("shipped:nonesuch".into());
    let e = Setup::new(cfg).unwrap_err().to_string();
    assert!(e.contains("expansion.rlc_policy") && e.contains("shipped:nonesuch"), "{e}");
    assert!(e.contains("has no shipped card \"nonesuch\" (it has: sac"), "{e}");
}
