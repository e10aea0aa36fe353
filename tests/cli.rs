//! `tread` as a user runs it.

use tread_e2e::{repo, tread};

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh scratch folder for one test (each test removes its own when it is done).
fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("tread-e2e-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs `tread args`, which must succeed, and reads its standard output as JSON.
fn json_of(args: &[&str]) -> serde_json::Value {
    let o = tread(args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).unwrap()
}

/// Asserts that the recording `rrd` holds every one of `needles` in rerun's verbose print
/// (when the rerun CLI is there; CI must have it).
fn assert_recording_has(rrd: &std::path::Path, needles: &[&str]) {
    let Some(rerun) = rerun_cli() else { return };
    let out = std::process::Command::new(&rerun).args(["rrd", "print", "-vv"]).arg(rrd).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in needles {
        assert!(text.contains(needle), "the recording lacks {needle}:\n{}", &text[..text.len().min(3000)]);
    }
}

#[test]
fn straight_plan_ends_where_the_closed_form_says() {
    let o = tread(&["propagate", "--robot", "first-order", "--start", "1,2,0.5", "--plan", "0.5,0.5:20", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["valid"], true);
    assert_eq!(v["steps"], 20);
    let (x, y) = (v["end"]["x"].as_f64().unwrap(), v["end"]["y"].as_f64().unwrap());
    assert!((x - (1.0 + 0.5_f64.cos())).abs() < 1e-12 && (y - (2.0 + 0.5_f64.sin())).abs() < 1e-12);
}

#[test]
fn csv_and_svg_are_written_with_every_state() {
    let dir = scratch("e2e");
    let (csv, svg) = (dir.join("t.csv"), dir.join("t.svg"));
    let o = tread(&[
        "propagate",
        "--robot",
        "segway",
        "--plan",
        "4,4:20;-2,3:10",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 1 + 31, "header + start + 30 steps");
    assert!(lines[0].starts_with("t,pose_x,pose_y,pose_theta,time,qpos[0]"));
    let last: Vec<f64> = lines[31].split(',').map(|v| v.parse().unwrap()).collect();
    assert!((last[0] - 1.5).abs() < 1e-12, "30 steps of 0.05 s");
    assert!(last[1] > 0.5, "the Segway drove forward: x = {}", last[1]);
    let pic = std::fs::read_to_string(&svg).unwrap();
    assert!(pic.starts_with("<svg") && pic.contains("<polyline") && pic.matches("<polygon").count() >= 2);
}

#[test]
fn a_state_bound_violation_fails_with_its_reason() {
    let o = tread(&["propagate", "--robot", "second-order", "--plan", "0.2,0.2:50"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("outside [-0.7, 0.7]"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_broken_mjcf_is_reported_with_mujocos_message() {
    let dir = scratch("bad");
    let bad = dir.join("bad.xml");
    std::fs::write(&bad, "<mujoco><worldbody><body><geom size=\"0.1\"></body></mujoco>").unwrap();
    let o = tread(&["propagate", "--robot", bad.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("MuJoCo could not load") && err.contains("bad.xml"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    // an MJCF that loads but has no actuators names the problem
    let inert = dir.join("inert.xml");
    std::fs::write(&inert, "<mujoco><worldbody><body><freejoint/><geom size=\"0.1\"/></body></worldbody></mujoco>")
        .unwrap();
    let err = stderr(&tread(&["propagate", "--robot", inert.to_str().unwrap()]));
    assert!(err.contains("no actuators"), "{err}");
}

#[test]
fn robots_from_files_and_built_ins_agree() {
    let file = repo().join("mjcf/diff_drive_first_order.xml");
    let a = tread(&["propagate", "--robot", file.to_str().unwrap(), "--json"]);
    let b = tread(&["propagate", "--robot", "first-order", "--json"]);
    let end = |o: &std::process::Output| {
        let v: serde_json::Value = serde_json::from_str(stdout(o).trim()).unwrap();
        v["end"].clone()
    };
    assert_eq!(end(&a), end(&b));
    let list = stdout(&tread(&["robots"]));
    for name in ["first-order", "second-order", "segway"] {
        assert!(list.contains(name), "{list}");
    }
}

#[test]
fn malformed_plans_are_rejected_with_the_segment_named() {
    let err = stderr(&tread(&["propagate", "--plan", "0.1,0.1:5;0.2:3"]));
    assert!(err.contains("plan segment 1") && err.contains("1 controls given"), "{err}");
    let err = stderr(&tread(&["propagate", "--plan", "0.1,0.1:0"]));
    assert!(err.contains("at least one step"), "{err}");
    let err = stderr(&tread(&["propagate", "--plan", "0.9,0.1:3"]));
    assert!(err.contains("outside the control bounds"), "{err}");
}

#[test]
fn world_commands_write_maps_problems_and_pictures() {
    let dir = scratch("world");
    let map = dir.join("city.map");
    let o = tread(&["world", "city", "--seed", "4", "--size", "96", "--out", map.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&map).unwrap();
    assert!(text.starts_with("type octile\nheight 96\nwidth 96\nmap\n"));
    let problems = dir.join("p.json");
    let o = tread(&[
        "world",
        "problems",
        "--map",
        map.to_str().unwrap(),
        "--n",
        "5",
        "--min-separation",
        "30",
        "--out",
        problems.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&problems).unwrap()).unwrap();
    assert_eq!(v["problems"].as_array().unwrap().len(), 5);
    let pics = dir.join("pics");
    let o = tread(&[
        "world",
        "render",
        "--map",
        map.to_str().unwrap(),
        "--out-dir",
        pics.to_str().unwrap(),
        "--size",
        "300",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for name in ["medial_axis.png", "h_star.png"] {
        let bytes = std::fs::read(pics.join(name)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 1000, "{name}");
    }
    let shipped = repo().join("crates/tread-world/data/costmaps/terrain_1.pgm");
    let o = tread(&[
        "world",
        "render",
        "--costmap",
        shipped.to_str().unwrap(),
        "--resolution",
        "0.5",
        "--out-dir",
        pics.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(pics.join("cost_map.png")).unwrap().starts_with(b"\x89PNG"));
    // a goal inside a building is refused with a reason
    let o = tread(&["world", "render", "--map", "city:1:64", "--goal", "-3,5", "--out-dir", pics.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("goal") && stderr(&o).contains("outside the map"), "{}", stderr(&o));
}

/// The rerun CLI from the project's venv (installed by the test command), if present.
fn rerun_cli() -> Option<std::path::PathBuf> {
    let p =
        std::env::var_os("TREAD_RERUN").map(std::path::PathBuf::from).unwrap_or_else(|| repo().join(".venv/bin/rerun"));
    if p.is_file() {
        return Some(p);
    }
    assert!(
        std::env::var_os("CI").is_none(),
        "CI must have the rerun CLI at {} (scripts/bootstrap installs it)",
        p.display()
    );
    eprintln!("note: no rerun CLI at {}; skipping the recording check", p.display());
    None
}

#[test]
fn plan_solves_a_city_problem_and_writes_json_png_and_a_valid_recording() {
    let dir = scratch("plan");
    let (png, rrd) = (dir.join("plan.png"), dir.join("plan.rrd"));
    let o = tread(&[
        "plan",
        "--map",
        "city:2:96",
        "--iterations",
        "20000",
        "--seed",
        "3",
        "--json",
        "--png",
        png.to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(v["solved"], true, "{v}");
    let ratio = v["cost_over_lower_bound"].as_f64().unwrap();
    assert!(ratio >= 1.0, "cost below the lower bound: {v}");
    assert!(v["first_solution_iteration"].as_u64().unwrap() <= v["iterations"].as_u64().unwrap());
    let trace = v["trace"].as_array().unwrap();
    let costs: Vec<f64> = trace.iter().map(|t| t["best_cost"].as_f64().unwrap_or(f64::INFINITY)).collect();
    assert!(costs.windows(2).all(|w| w[1] <= w[0]), "best cost rose: {costs:?}");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 5000);
    assert!(std::fs::metadata(&rrd).unwrap().len() > 10_000);
    if let Some(rerun) = rerun_cli() {
        let out = std::process::Command::new(&rerun).args(["rrd", "verify"]).arg(&rrd).output().unwrap();
        assert!(
            out.status.success(),
            "rerun rrd verify: {}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        // the recording carries its layout: the map's blueprint (the browser test judges how it looks)
        let out = std::process::Command::new(&rerun).args(["rrd", "print"]).arg(&rrd).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        for needle in ["\"tread-layout-map", "/viewport", "/time_panel", "/stats/best_cost"] {
            assert!(text.contains(needle), "the recording lacks {needle}");
        }
    }
    // same seed, same result
    let again = tread(&["plan", "--map", "city:2:96", "--iterations", "20000", "--seed", "3", "--json"]);
    let w: serde_json::Value = serde_json::from_str(stdout(&again).trim()).unwrap();
    assert_eq!(v["cost"], w["cost"]);
    assert_eq!(v["nodes"], w["nodes"]);
}

#[test]
fn plan_on_a_cost_map_and_with_each_planner() {
    for planner in ["dirt", "rrt", "sst"] {
        let o = tread(&[
            "plan",
            "--costmap",
            "terrain:2:48",
            "--resolution",
            "0.5",
            "--planner",
            planner,
            "--iterations",
            "15000",
            "--json",
        ]);
        assert!(o.status.success(), "{planner}: {}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        assert_eq!(v["solved"], true, "{planner}: {v}");
        assert!(v["cost_over_lower_bound"].as_f64().unwrap() >= 1.0);
    }
}

#[test]
fn plan_rejects_a_start_in_collision_with_a_reason() {
    // city maps start with a street, then a building: (5.5, 5.5) m is inside the first block
    let o = tread(&["plan", "--map", "city:1:64", "--start", "-2,5,0", "--goal", "30,30"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("start") && e.contains("outside the map"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

fn plan_json(extra: &[&str]) -> serde_json::Value {
    let mut args =
        vec!["plan", "--robot", "first-order", "--map", "city:1:96", "--iterations", "2000", "--seed", "4", "--json"];
    args.extend_from_slice(extra);
    let o = tread(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(stdout(&o).trim()).unwrap()
}

#[test]
fn learned_expansions_plan_and_beat_random_controls() {
    let random = plan_json(&["--expansion", "random"]);
    let rlc = plan_json(&["--expansion", "rlc"]);
    let slc = plan_json(&["--expansion", "slc"]);
    assert_eq!(rlc["solved"], true, "{rlc}");
    assert_eq!(slc["solved"], true, "{slc}");
    let ratio = |v: &serde_json::Value| v["cost_over_lower_bound"].as_f64().unwrap_or(f64::INFINITY);
    assert!(ratio(&rlc) < ratio(&random), "RLC {} vs Random {}", ratio(&rlc), ratio(&random));
    assert!(ratio(&rlc) < 1.6, "RLC within 1.6x of the lower bound: {}", ratio(&rlc));
    // an ablation: random later controls keep the pursued first plan
    let abl = plan_json(&["--expansion", "rlc", "--later", "random"]);
    assert_eq!(abl["expansion"], "pursued-rlc-random", "{abl}");
    assert_eq!(abl["solved"], true, "{abl}");
}

#[test]
fn a_policy_for_another_robot_is_refused_before_planning() {
    let card = repo().join("training/policies/diff_drive_second_order/sac.card.json");
    let o = tread(&[
        "plan",
        "--robot",
        "first-order",
        "--map",
        "city:1:96",
        "--expansion",
        "rlc",
        "--rlc-policy",
        card.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("sac.card.json") && e.contains("SHA-256") && e.contains("input layout"), "{e}");
    let o = tread(&["plan", "--robot", "first-order", "--expansion", "rlc", "--later", "bogus"]);
    assert!(
        !o.status.success() && stderr(&o).contains("--later is one of rlc, slc, random, bang, not \"bogus\""),
        "{}",
        stderr(&o)
    );
}

#[test]
fn bench_quick_runs_resumes_and_gives_the_same_csv_for_the_same_seeds() {
    let base = std::env::temp_dir().join(format!("tread-bench-{}", std::process::id()));
    let exp = repo().join("crates/tread/experiments/city_first_order.toml");
    let run = |dir: &std::path::Path, extra: &[&str]| {
        let mut args =
            vec!["bench", "run", exp.to_str().unwrap(), "--quick", "--jobs", "2", "--out", dir.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = tread(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let (a, b) = (base.join("a"), base.join("b"));
    let o = run(&a, &[]);
    assert!(stdout(&o).contains("RLC,8,"), "{}", stdout(&o));
    assert!(a.join("plots.png").is_file(), "the four-panel plot is drawn");
    // sharded into two halves and merged: the same numbers
    run(&b, &["--shard", "0/2", "--no-plots"]);
    run(&b, &["--shard", "1/2", "--no-plots"]);
    let o = tread(&["bench", "report", b.to_str().unwrap(), "--no-plots"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = |d: &std::path::Path| std::fs::read_to_string(d.join("by_iterations.csv")).unwrap();
    assert_eq!(csv(&a), csv(&b), "same seeds, same CSV");
    // resuming a finished sweep redoes nothing
    let lines = || std::fs::read_to_string(a.join("runs.jsonl")).unwrap().lines().count();
    assert_eq!(lines(), 24, "2 maps x 2 problems x 2 seeds x 3 variants");
    run(&a, &["--no-plots"]);
    assert_eq!(lines(), 24, "nothing redone");
    std::fs::remove_dir_all(&base).ok();
}

#[test]
fn every_experiment_files_quick_variant_runs_end_to_end() {
    let dir = repo().join("crates/tread/experiments");
    let mut files: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    assert!(files.len() >= 4, "city (two vehicles), cost maps, ablations");
    // the dynobench experiment has its own test below; the others that read dynobench's files
    // from ../shared run here when they are there
    for f in files.into_iter().filter(|f| !f.ends_with("dynobench_unicycles.toml")) {
        let toml = std::fs::read_to_string(&f).unwrap();
        if toml.contains("shared-dynobench:") && !cfg!(shared_dynobench) {
            eprintln!("{}: skipped, dynobench's problems are not in ../shared/data/dynobench", f.display());
            continue;
        }
        let variants = toml.matches("[[variant]]").count();
        let out = std::env::temp_dir().join(format!(
            "tread-quick-{}-{}",
            std::process::id(),
            f.file_stem().unwrap().to_str().unwrap()
        ));
        let o = tread(&["bench", "run", f.to_str().unwrap(), "--quick", "--out", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}: {}", f.display(), stderr(&o));
        // a row per variant (and per map), under the header
        let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
        assert_eq!(summary.lines().count(), 1 + variants, "{}: summary.csv", f.display());
        for csv in ["summary_by_map.csv", "by_time.csv", "by_iterations.csv"] {
            let text = std::fs::read_to_string(out.join(csv)).unwrap();
            assert!(text.lines().count() > variants, "{}: {csv}", f.display());
        }
        assert!(out.join("plots.png").is_file(), "{}: plots.png", f.display());
        std::fs::remove_dir_all(&out).ok();
    }
}

#[test]
#[cfg_attr(not(shared_dynobench), ignore = "needs dynobench's problems in ../shared/data/dynobench, absent here")]
fn the_dynobench_experiments_quick_variant_runs_and_checks_every_solution() {
    let f = repo().join("crates/tread/experiments/dynobench_unicycles.toml");
    let out = scratch("dynobench-quick");
    let o = tread(&["bench", "run", f.to_str().unwrap(), "--quick", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let records: Vec<serde_json::Value> = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .filter(|e| e.path().extension().is_some_and(|x| x == "jsonl"))
        .flat_map(|e| {
            std::fs::read_to_string(e.path())
                .unwrap()
                .lines()
                .map(|l| serde_json::from_str(l).unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    assert_eq!(records.len(), 2, "{records:?}");
    // the pose-goal run was checked by dynobench's rules and solved; the disc run is not checked
    let pose = records.iter().find(|r| r["variant"] == "Random, pose").expect("the pose variant");
    assert_eq!(pose["dynobench_feasible"], serde_json::json!(true), "{pose}");
    assert!(pose["cost"].as_f64().is_some(), "{pose}");
    let disc = records.iter().find(|r| r["variant"] == "Random, disc").expect("the disc variant");
    assert!(disc.get("dynobench_feasible").is_none(), "{disc}");
    assert!(out.join("summary.csv").is_file());
}

#[test]
fn plan_runs_a_segway_scene_by_name_with_its_3d_views() {
    let dir = scratch("scene");
    let (png, rrd) = (dir.join("scene3d.png"), dir.join("scene.rrd"));
    let v = json_of(&[
        "plan",
        "--scene",
        "corridor",
        "--expansion",
        "rlc",
        "--set",
        "blossom=1",
        "--iterations",
        "300",
        "--first-solution",
        "--json",
        "--png-3d",
        png.to_str().unwrap(),
        "--record",
        rrd.to_str().unwrap(),
    ]);
    assert_eq!(v["solved"], true, "{v}");
    assert_eq!(v["robot"], "segway_corridor");
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 20_000, "{} bytes", bytes.len());
    // the chassis moves on the sim_time timeline; the tree and the obstacles are on the floor
    assert_recording_has(
        &rrd,
        &[
            "world3d/robot/00_chassis",
            "world3d/tree",
            "world3d/obstacles/00_inner_block",
            "sim_time",
            "\"tread-layout-scene-field\"",
        ],
    );
    if let Some(rerun) = rerun_cli() {
        let out = std::process::Command::new(&rerun).args(["rrd", "verify"]).arg(&rrd).output().unwrap();
        assert!(out.status.success(), "rerun rrd verify: {}", String::from_utf8_lossy(&out.stderr));
        // one chassis pose per planner step of the solution: its chunks hold many rows
        let out = std::process::Command::new(&rerun).args(["rrd", "print"]).arg(&rrd).output().unwrap();
        let rows: usize = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.contains("/world3d/robot/00_chassis") && l.contains("Transform3D:translation"))
            .filter_map(|l| l.split(" with ").nth(1)?.split(' ').next()?.parse::<usize>().ok())
            .sum();
        assert!(rows >= 10, "{rows} chassis poses in the recording");
    }
    // --png-3d needs a scene
    let o = tread(&["plan", "--map", "city:1:64", "--iterations", "10", "--png-3d", png.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("--scene"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
    let o = tread(&["plan", "--scene", "no_such_scene"]);
    assert!(
        !o.status.success() && stderr(&o).contains("built-in scene (corridor, pillars, gap, ridge, valley, bumps)"),
        "{}",
        stderr(&o)
    );
}

/// `tread plan --out` then `tread propagate --plan-file`: the replay ends at the file's last state
/// bit for bit, at the same cost, and both agree with the planner's own report.
fn round_trip(tag: &str, plan_args: &[&str]) {
    let dir = scratch(tag);
    let file = dir.join("plan.json");
    let mut args = vec!["plan", "--json", "--out", file.to_str().unwrap()];
    args.extend_from_slice(plan_args);
    let o = tread(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(summary["solved"], true, "{summary}");
    let saved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(saved["format"], "tread-solution/1");
    assert_eq!(saved["cost"], summary["cost"], "the file holds the reported solution");
    assert_eq!(saved, summary["solution"], "--json carries the same solution object");
    let steps: u64 = saved["plan"].as_array().unwrap().iter().map(|s| s["steps"].as_u64().unwrap()).sum();
    let states = saved["states"].as_array().unwrap();
    assert_eq!(states.len() as u64, steps + 1, "a state at every planner step, the start first");
    let o = tread(&["propagate", "--plan-file", file.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let replay: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(replay["valid"], true, "{replay}");
    assert_eq!(replay["in_goal"], true, "{replay}");
    let last: Vec<f64> = states.last().unwrap().as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    let end: Vec<f64> = replay["end_state"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(end.len(), last.len());
    for (i, (a, b)) in end.iter().zip(&last).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "state number {i}: replay {a} vs file {b}");
    }
    assert_eq!(replay["cost"].as_f64().unwrap().to_bits(), saved["cost"].as_f64().unwrap().to_bits());
    // the states as CSV: a header and one row per planner step
    let csv = dir.join("plan.csv");
    let mut args = vec!["plan", "--out", csv.to_str().unwrap()];
    args.extend_from_slice(plan_args);
    assert!(tread(&args).status.success());
    assert_eq!(std::fs::read_to_string(&csv).unwrap().lines().count(), states.len() + 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_first_order_solution_round_trips_through_its_file() {
    round_trip("rt-fo", &["--map", "city:1:96", "--iterations", "3000", "--seed", "2"]);
}

#[test]
fn a_segway_solution_round_trips_through_its_file() {
    round_trip("rt-segway", &["--scene", "corridor", "--expansion", "rlc", "--set", "blossom=1", "--iterations", "60"]);
}

#[test]
fn a_terrain_solution_with_the_terrain_card_round_trips_through_its_file() {
    // the replay is MuJoCo's on the height field, the wheels' times off the ground in the state
    round_trip(
        "rt-terrain",
        &[
            "--scene",
            "valley",
            "--expansion",
            "rlc",
            "--rlc-policy",
            "shipped:sac_terrain",
            "--set",
            "blossom=1",
            "--iterations",
            "60",
        ],
    );
}

#[test]
fn a_terrain_scene_records_its_ground_in_3d_and_a_wrong_shipped_card_is_named() {
    let dir = scratch("terrain3d");
    let (png, rrd) = (dir.join("ridge3d.png"), dir.join("ridge.rrd"));
    let (png_arg, rrd_arg) = (png.to_str().unwrap(), rrd.to_str().unwrap());
    let v = json_of(&[
        "plan",
        "--scene",
        "ridge",
        "--iterations",
        "100",
        "--first-solution",
        "--json",
        "--png-3d",
        png_arg,
        "--record",
        rrd_arg,
    ]);
    assert_eq!(v["solved"], true, "{v}");
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    assert_recording_has(
        &rrd,
        &["world3d/ground", "Mesh3D:vertex_positions", "Mesh3D:triangle_indices", "world3d/tree"],
    );
    let o = tread(&["plan", "--scene", "ridge", "--iterations", "5", "--rlc-policy", "shipped:sac_hills"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("has no shipped card \"sac_hills\" (it has: sac, slc, sac_terrain)"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_replay_refuses_a_plan_for_another_robot() {
    let dir = scratch("rt-other");
    let file = dir.join("plan.json");
    let o = tread(&["plan", "--map", "city:1:96", "--iterations", "3000", "--out", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text =
        std::fs::read_to_string(&file).unwrap().replacen("\"spec\": \"first-order\"", "\"spec\": \"second-order\"", 1);
    std::fs::write(&file, text).unwrap();
    let o = tread(&["propagate", "--plan-file", file.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("SHA-256"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_binary_copied_out_of_the_source_tree_keeps_its_scenes_policies_and_experiments() {
    // The binary the suite built, copied into an empty folder and run from there: the built-in
    // scenes, the shipped policies and the experiment files are embedded. (ONNX Runtime is still
    // found as documented: TREAD_ORT_DYLIB, the venv, next to the executable.)
    let dir = scratch("relocated");
    let bin = dir.join("tread");
    std::fs::copy(tread_e2e::tread_bin(), &bin).unwrap();
    let run = |args: &[&str]| {
        std::process::Command::new(&bin).args(args).current_dir(&dir).env("RUST_LOG", "warn").output().unwrap()
    };
    let o = run(&["plan", "--scene", "corridor", "--iterations", "5", "--set", "blossom=1"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("scene:corridor"), "{}", stdout(&o));
    let o = run(&["plan", "--map", "city:1:96", "--expansion", "rlc", "--iterations", "300"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("rlc expansion"), "{}", stdout(&o));
    let o = run(&["bench", "list"]);
    assert!(o.status.success() && stdout(&o).contains("costmaps_first_order"), "{}", stdout(&o));
    let o = run(&[
        "bench",
        "run",
        "costmaps_first_order",
        "--quick",
        "--seeds",
        "1",
        "--problems",
        "1",
        "--out",
        "sweep",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines = std::fs::read_to_string(dir.join("sweep/runs.jsonl")).unwrap().lines().count();
    assert_eq!(lines, 6, "2 maps x 1 problem x 1 seed x 3 variants");
    std::fs::remove_dir_all(&dir).ok();
}

/// Sends `signal` (a name `kill` knows) to a child process.
fn signal(child: &std::process::Child, signal: &str) {
    let ok = std::process::Command::new("kill").arg(format!("-{signal}")).arg(child.id().to_string()).status().unwrap();
    assert!(ok.success());
}

#[test]
fn ctrl_c_keeps_the_best_solution_and_a_valid_recording() {
    let dir = scratch("sigint");
    let (rrd, json) = (dir.join("run.rrd"), dir.join("plan.json"));
    let child = std::process::Command::new(tread_e2e::tread_bin())
        .args(["plan", "--map", "city:1:96", "--time", "20", "--record", rrd.to_str().unwrap()])
        .args(["--out", json.to_str().unwrap()])
        .env("RUST_LOG", "warn")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // random controls solve this problem within ~1 s; let the run find a solution first
    std::thread::sleep(std::time::Duration::from_secs(4));
    let t0 = std::time::Instant::now();
    signal(&child, "INT");
    let o = child.wait_with_output().unwrap();
    assert!(t0.elapsed().as_secs_f64() < 10.0, "stops soon after Ctrl-C, not at the 20 s budget");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("solved       yes: cost"), "{text}");
    assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
    let saved: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let cost = saved["cost"].as_f64().unwrap();
    assert!(text.contains(&format!("cost {cost:.2}")), "the printed cost is the saved solution's: {cost}\n{text}");
    if let Some(rerun) = rerun_cli() {
        let v = std::process::Command::new(rerun).args(["rrd", "verify"]).arg(&rrd).output().unwrap();
        assert!(v.status.success(), "rerun rrd verify: {}{}", stdout(&v), stderr(&v));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Starts `tread bench run` on an experiment whose 16 runs each take about a second (time
/// budgets), into `dir/out`, with `jobs` parallel runs; returns the process, its arguments and the
/// output folder.
fn start_slow_sweep(dir: &std::path::Path, jobs: &str) -> (std::process::Child, Vec<String>, std::path::PathBuf) {
    let exp = slow_experiment(dir);
    let out = dir.join("out");
    let args: Vec<String> = ["bench", "run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", jobs]
        .iter()
        .map(|s| s.to_string())
        .chain(["--no-plots".to_owned()])
        .collect();
    let child = std::process::Command::new(tread_e2e::tread_bin())
        .args(&args)
        .env("RUST_LOG", "warn")
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    (child, args, out)
}

/// An experiment whose runs each take about a second (time budgets), for the sweep tests.
fn slow_experiment(dir: &std::path::Path) -> std::path::PathBuf {
    let exp = dir.join("slow.toml");
    std::fs::write(
        &exp,
        "name = \"slow\"\nrobot = \"first-order\"\nseeds = 4\nproblems = 2\ntime_secs = 0.8\n\
         maps = [\"city:1:64\"]\n[[variant]]\nname = \"Random\"\n[[variant]]\nname = \"SLC\"\nexpansion = \"slc\"\n",
    )
    .unwrap();
    exp
}

#[test]
fn a_killed_sweep_with_a_torn_record_resumes_with_every_run_once() {
    let dir = scratch("torn");
    let (child, args, out) = start_slow_sweep(&dir, "2");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let runs = out.join("runs.jsonl");
    let t0 = std::time::Instant::now();
    while std::fs::read_to_string(&runs).map_or(0, |t| t.lines().count()) < 3 {
        assert!(t0.elapsed().as_secs() < 60, "the sweep writes its first records");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    signal(&child, "KILL");
    let mut child = child;
    child.wait().unwrap();
    // a record cut short, as a kill in the middle of a write leaves it
    let mut f = std::fs::OpenOptions::new().append(true).open(&runs).unwrap();
    std::io::Write::write_all(&mut f, b"{\"map\":\"city:1:64\",\"problem\":1,\"vari").unwrap();
    drop(f);
    // a report now refuses the folder rather than count a run fewer
    let o = tread(&["bench", "report", out.to_str().unwrap(), "--no-plots"]);
    assert!(!o.status.success() && stderr(&o).contains("not a run record"), "{}", stderr(&o));
    let o = tread(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&runs).unwrap();
    let mut keys: Vec<String> = text
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("every line is a record");
            format!("{} {} {} {}", v["map"], v["problem"], v["variant"], v["seed"])
        })
        .collect();
    assert_eq!(keys.len(), 16, "2 problems x 4 seeds x 2 variants:\n{text}");
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 16, "every run exactly once");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_second_sweep_on_the_same_folder_is_refused() {
    let dir = scratch("two-writers");
    let (mut first, args, out) = start_slow_sweep(&dir, "1");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let t0 = std::time::Instant::now();
    while !out.join("runs.jsonl").exists() {
        assert!(t0.elapsed().as_secs() < 60);
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    let second = tread(&args);
    assert!(!second.status.success(), "the second writer is refused");
    assert!(stderr(&second).contains("another tread bench run is writing to this file"), "{}", stderr(&second));
    assert!(first.wait().unwrap().success());
    let lines = std::fs::read_to_string(out.join("runs.jsonl")).unwrap().lines().count();
    assert_eq!(lines, 16, "the first writer did every run once");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_failing_run_does_not_stop_the_sweep_and_is_tried_again_on_resume() {
    let dir = scratch("failing-run");
    // a map file that exists (so the experiment is accepted) but is not a map: its runs fail
    // when their problem is set up, the city map's runs go on
    let bad = dir.join("broken.map");
    std::fs::write(&bad, "this is not a Moving AI map\n").unwrap();
    let exp = dir.join("exp.toml");
    std::fs::write(
        &exp,
        format!(
            "name = \"failing\"\nrobot = \"first-order\"\nseeds = 2\nproblems = 1\niterations = 200\n\
             maps = [\"city:1:64\", {:?}]\n[[variant]]\nname = \"Random\"\n",
            bad.to_str().unwrap()
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let args = ["bench", "run", exp.to_str().unwrap(), "--out", out.to_str().unwrap(), "--jobs", "1", "--no-plots"];
    let o = tread(&args);
    let err = stderr(&o);
    assert!(!o.status.success(), "a sweep with failed runs exits non-zero:\n{err}");
    assert!(err.contains("2 of 4 runs failed"), "{err}");
    for seed in [1, 2] {
        assert!(err.contains(&format!("failed: {} problem 0, Random, seed {seed}:", bad.display())), "{err}");
    }
    let records = |out: &std::path::Path| -> Vec<String> {
        let text = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
        let mut keys: Vec<String> = text
            .lines()
            .map(|l| {
                let v: serde_json::Value = serde_json::from_str(l).expect("every line is a record");
                format!("{} {}", v["map"].as_str().unwrap(), v["seed"])
            })
            .collect();
        keys.sort();
        keys
    };
    assert_eq!(records(&out), ["city:1:64 1", "city:1:64 2"], "the city map's runs are kept");
    // a report over the folder says that it covers two runs of four
    let o = tread(&["bench", "report", out.to_str().unwrap(), "--no-plots"]);
    let report = stderr(&o);
    assert!(o.status.success(), "{report}");
    let first = format!("(the first: {} problem 0, Random, seed 1)", bad.display());
    assert!(report.contains("2 of the experiment's 4 runs have no result") && report.contains(&first), "{report}");
    // mended, the same command does the two failed runs and nothing twice
    let mut map = String::from("type octile\nheight 64\nwidth 64\nmap\n");
    for _ in 0..64 {
        map.push_str(&".".repeat(64));
        map.push('\n');
    }
    std::fs::write(&bad, map).unwrap();
    let o = tread(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("have no result"), "the report at the end of a whole sweep: {}", stderr(&o));
    let b = bad.to_str().unwrap();
    let mut want = vec!["city:1:64 1".to_owned(), "city:1:64 2".into(), format!("{b} 1"), format!("{b} 2")];
    want.sort();
    assert_eq!(records(&out), want);
    std::fs::remove_dir_all(&dir).ok();
}

/// `tread` with the progress interval set and the default log level (info), stderr a pipe.
fn tread_with_progress(args: &[&str], every: &str) -> std::process::Output {
    std::process::Command::new(tread_e2e::tread_bin())
        .args(args)
        .env_remove("RUST_LOG")
        .env("TREAD_PROGRESS_SECS", every)
        .output()
        .expect("tread runs")
}

#[test]
fn progress_goes_to_the_log_when_stderr_is_not_a_terminal() {
    let dir = scratch("progress");
    // a sweep: lines with runs done, the rate and the time left, and the last run
    let o = tread_with_progress(
        &[
            "bench",
            "run",
            "city_first_order",
            "--quick",
            "--seeds",
            "1",
            "--jobs",
            "1",
            "--no-plots",
            "--out",
            dir.to_str().unwrap(),
        ],
        "0.2",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("sweep: ")).collect();
    assert!(lines.len() >= 2, "progress lines every 0.2 s over a sweep of 12 runs:\n{err}");
    assert!(
        lines.iter().all(|l| l.contains("/12 runs (") && l.contains("runs/s") && l.contains(" left; last: ")),
        "{err}"
    );
    // a plan: iterations, the rate and the best cost so far
    let o = tread_with_progress(&["plan", "--map", "city:1:96", "--iterations", "6000", "--seed", "2"], "0.05");
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.lines().any(|l| l.contains("planning: ") && l.contains("/6000 iterations (") && l.contains("iterations/s")),
        "{err}"
    );
    // no bar drawn into a pipe
    assert!(!err.contains('\r'), "{err}");
    // the interval is checked, and named
    let o = tread_with_progress(&["plan", "--map", "city:1:96", "--iterations", "100"], "soon");
    assert!(!o.status.success() && stderr(&o).contains("TREAD_PROGRESS_SECS: \"soon\""), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_defaults_pick_the_learned_controller_and_its_cards_blossom_and_say_when_they_cannot() {
    let run = |extra: &[&str]| {
        let mut args = vec!["plan", "--map", "city:1:64", "--iterations", "5", "--json"];
        args.extend_from_slice(extra);
        let o = tread(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        (v, stderr(&o))
    };
    // a robot with a shipped controller: it, and tread's Blossom (its card measured none)
    let (v, err) = run(&[]);
    assert_eq!((v["expansion"].as_str(), v["blossom"].as_u64()), (Some("rlc"), Some(5)), "{v}");
    assert!(!err.contains("note:"), "{err}");
    // a card with a measured Blossom gives it (the Segway's card, copied with one); a flag
    // overrides it
    let dir = scratch("card-blossom");
    let shipped = repo().join("training/policies/segway_rmp440le");
    std::fs::copy(shipped.join("sac.onnx"), dir.join("sac.onnx")).unwrap();
    let mut card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(shipped.join("sac.card.json")).unwrap()).unwrap();
    card["planner"] = serde_json::json!({ "blossom": 2, "measured_in": "a test" });
    let card_path = dir.join("sac.card.json");
    std::fs::write(&card_path, card.to_string()).unwrap();
    let card_arg = card_path.to_str().unwrap();
    let (v, err) = run(&["--robot", "segway", "--rlc-policy", card_arg]);
    assert_eq!((v["expansion"].as_str(), v["blossom"].as_u64()), (Some("rlc"), Some(2)), "{v}");
    assert!(err.contains("note: Blossom 2: measured best with robot segway_rmp440le"), "{err}");
    let (v, _) = run(&["--robot", "segway", "--rlc-policy", card_arg, "--set", "blossom=3"]);
    assert_eq!(v["blossom"].as_u64(), Some(3), "{v}");
    // the shipped Segway card carries the Blossom its city sweep measured best
    let (v, err) = run(&["--robot", "segway"]);
    assert_eq!(v["blossom"].as_u64(), Some(1), "{v}");
    assert!(err.contains("note: Blossom 1: measured best with robot segway_rmp440le"), "{err}");
    // a card's Blossom out of range is refused, naming the card
    card["planner"]["blossom"] = serde_json::json!(0);
    std::fs::write(&card_path, card.to_string()).unwrap();
    let o = tread(&["plan", "--map", "city:1:64", "--robot", "segway", "--rlc-policy", card_arg, "--iterations", "5"]);
    assert!(!o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("planner.blossom is 0; blossom is in [1, 1024]"), "{}", stderr(&o));
    assert!(stderr(&o).contains("sac.card.json"), "{}", stderr(&o));
    // a robot of the user's with no controller (every built-in robot ships one): random
    // controls, and a note that says so
    let xml = std::fs::read_to_string(repo().join("mjcf/unicycle1_v0.xml"))
        .unwrap()
        .replace("<mujoco model=\"unicycle1_v0\">", "<mujoco model=\"my_unicycle\">");
    let mine = dir.join("my_unicycle.xml");
    std::fs::write(&mine, xml).unwrap();
    let (v, err) = run(&["--robot", mine.to_str().unwrap()]);
    assert_eq!((v["expansion"].as_str(), v["blossom"].as_u64()), (Some("random"), Some(5)), "{v}");
    assert!(err.contains("note: random controls: robot my_unicycle has no learned controller"), "{err}");
    // dynobench's unicycles ship theirs; unicycle1_v0's and unicycle1_v1's cards ask for
    // bang-bang later plans (measured best with them), the others keep the RLC's own; a flag
    // overrides
    let (v, err) = run(&["--robot", "unicycle1_v0"]);
    assert_eq!(v["expansion"].as_str(), Some("pursued-rlc-bang"), "{v}");
    assert!(err.contains("note: later Blossom plans by bang: measured best with robot unicycle1_v0"), "{err}");
    let (v, err) = run(&["--robot", "unicycle1_v0", "--later", "rlc"]);
    assert_eq!(v["expansion"].as_str(), Some("rlc"), "{v}");
    assert!(!err.contains("later Blossom plans"), "{err}");
    let (v, _) = run(&["--robot", "unicycle2_v0"]);
    assert_eq!(v["expansion"].as_str(), Some("rlc"), "{v}");
    // an explicit expansion is kept, and without a budget a run takes tread's default time
    let (v, _) = run(&["--expansion", "random"]);
    assert_eq!(v["expansion"].as_str(), Some("random"), "{v}");
    let o = tread(&["plan", "--map", "city:1:64", "--expansion", "random", "--json"]);
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    let secs = v["plan_secs"].as_f64().unwrap_or(f64::NAN);
    assert!((4.99..8.0).contains(&secs), "a default run took {secs} s: {v}");
}

/// ARCHITECTURE.md's recipe for a new planner, followed: `greedy` is written outside
/// `tread-plan` (in the facade, over the public kit) and registered by one line; the command
/// line lists and sets its tunables and runs it by name, and an experiment file names it, with a
/// variant that sets its tunable.
#[test]
fn a_planner_registered_outside_the_planners_crate_is_reachable_by_name_everywhere() {
    let o = tread(&["plan", "--planner", "greedy", "--list-params"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let listed = stdout(&o);
    assert!(listed.starts_with("greedy: greedy best-first search"), "{listed}");
    assert!(listed.contains("blossom  integer, default 3 in [1, 1024]"), "{listed}");
    // every registered planner lists its declared tunables
    for (planner, tunables) in [
        ("dirt", &["blossom", "prune", "store_mib", "give_up_after"][..]),
        ("rrt", &["goal_bias"]),
        ("sst", &["delta_bn", "delta_s"]),
    ] {
        let text = stdout(&tread(&["plan", "--planner", planner, "--list-params"]));
        for t in tunables {
            assert!(text.contains(&format!("  {t} ")), "{planner}: {t} in {text}");
        }
    }
    let o = tread(&[
        "plan",
        "--planner",
        "greedy",
        "--set",
        "blossom=4",
        "--map",
        "city:2:96",
        "--expansion",
        "random",
        "--iterations",
        "3000",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
    assert_eq!(
        (v["planner"].as_str(), v["blossom"].as_u64(), v["solved"].as_bool()),
        (Some("greedy"), Some(4), Some(true))
    );
    assert_eq!(v["config"]["planner"], serde_json::json!({"kind": "greedy", "blossom": 4, "trees": 1}));
    // an experiment file: the planner by name, and a variant that sets its tunable
    let dir = scratch("greedy-experiment");
    let exp = dir.join("greedy.toml");
    std::fs::write(
        &exp,
        "name = \"greedy\"\nrobot = \"first-order\"\nplanner = \"greedy\"\nseeds = 1\nproblems = 2\niterations = 2000\nmaps = [\"city:2:96\"]\n\
         [[variant]]\nname = \"Blossom 3\"\nexpansion = \"random\"\n\
         [[variant]]\nname = \"Blossom 8\"\nexpansion = \"random\"\nplanner = { blossom = 8 }\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o =
        tread(&["bench", "run", exp.to_str().unwrap(), "--jobs", "1", "--no-plots", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.contains("Blossom 3") && summary.contains("Blossom 8"), "{summary}");
    let runs = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    assert_eq!(runs.lines().count(), 4, "{runs}");
    // a variant's tunable the planner does not declare is refused before the first run
    std::fs::write(&exp, std::fs::read_to_string(&exp).unwrap().replace("blossom = 8", "give_up_after = 0")).unwrap();
    let o = tread(&["bench", "run", exp.to_str().unwrap(), "--out", dir.join("out2").to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("greedy: unknown field `give_up_after`"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}

/// A run of the learned controller on an analytic drive grows two trees by default (a
/// portfolio, `trees = 2`), a thread each on two threads and taking turns on one, and plans the
/// same on one, two and three threads; one tree (`--set trees=1`) is another run.
#[test]
fn the_default_two_trees_plan_the_same_on_any_number_of_threads() {
    let dir = scratch("trees");
    let run = |threads: &str, extra: &[&str]| {
        let out = dir.join(format!("trees-{threads}-{}.json", extra.len()));
        let mut args =
            vec!["plan", "--map", "city:3:96", "--iterations", "8000", "--optimise", "off", "--threads", threads];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--json", "--out", out.to_str().unwrap()]);
        let o = tread(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
        let states = serde_json::from_str::<serde_json::Value>(&std::fs::read_to_string(&out).unwrap()).unwrap()
            ["states"]
            .clone();
        (
            v["config"]["planner"]["trees"].clone(),
            v["iterations"].clone(),
            v["propagations"].clone(),
            v["cost"].clone(),
            states,
        )
    };
    let one = run("1", &[]);
    assert_eq!(one.0, serde_json::json!(2), "the default trees");
    assert_eq!(one.1, serde_json::json!(8000), "the budget over both trees");
    for threads in ["2", "3"] {
        assert_eq!(run(threads, &[]), one, "{threads} threads");
    }
    let alone = run("2", &["--set", "trees=1"]);
    assert_eq!(alone.0, serde_json::json!(1));
    assert_ne!((&alone.2, &alone.4), (&one.2, &one.4), "one tree is another run");
    std::fs::remove_dir_all(&dir).ok();
}

/// A round of nodes expanded together (`--set round=40`, from the start: `round_start=0`) runs
/// its Blossoms on the threads (for the analytic drives in groups whose inference is batched,
/// three groups here, the last a short one), and gives the same tree and solution on one thread
/// and on two, for the learned controllers of the analytic drives and the MuJoCo Segway.
#[test]
fn a_round_plans_the_same_on_one_and_two_threads_for_every_robot() {
    let dir = scratch("rounds");
    for (robot, map, iterations) in
        [("first-order", "city:3:96", "1500"), ("second-order", "city:2:96", "1500"), ("segway", "city:1:64", "300")]
    {
        let run = |threads: &str| {
            let out = dir.join(format!("{robot}-{threads}.json"));
            let o = tread(&[
                "plan",
                "--robot",
                robot,
                "--map",
                map,
                "--expansion",
                "rlc",
                "--set",
                "round=40",
                "--set",
                "round_start=0",
                "--iterations",
                iterations,
                "--threads",
                threads,
                "--json",
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{robot}: {}", stderr(&o));
            let v: serde_json::Value = serde_json::from_str(stdout(&o).trim()).unwrap();
            let states = std::fs::read_to_string(&out)
                .ok()
                .map(|t| serde_json::from_str::<serde_json::Value>(&t).unwrap()["states"].clone());
            (
                v["nodes"].clone(),
                v["propagations"].clone(),
                v["cost"].clone(),
                v["config"]["planner"]["round"].clone(),
                states,
            )
        };
        let (one, two) = (run("1"), run("2"));
        assert_eq!(one, two, "{robot}");
        assert_eq!(one.3, serde_json::json!(40), "{robot}: the round recorded in the configuration");
        assert!(one.0.as_u64().unwrap() > 20, "{robot}: {:?}", one.0);
    }
    std::fs::remove_dir_all(&dir).ok();
}
