//! The policy runtime against Python: ONNX outputs and policy inputs from the fixtures that
//! `python -m tread_training fixtures` wrote, and each shipped policy's success rate in Rust's
//! propagators against the figure on its card.

use std::path::PathBuf;

use serde_json::Value;
use tread_core::Pose2;
use tread_policy::features::FeatureBuilder;
use tread_policy::{shipped, PolicyModel};
use tread_systems::builtin;

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn json(path: &std::path::Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())))
        .expect("JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

#[test]
fn onnx_outputs_match_onnx_runtime_in_python() {
    let dir = repo().join("tests/fixtures/onnx");
    let mut files: Vec<_> = std::fs::read_dir(&dir).expect("fixtures").flatten().map(|e| e.path()).collect();
    files.sort();
    assert!(files.len() >= 6, "a fixture per shipped policy (3 robots x SAC, SLC), found {}", files.len());
    for f in files {
        let fx = json(&f);
        let model = PolicyModel::load(&repo().join(fx["card"].as_str().expect("card"))).expect("card loads");
        let mut policy = model.session().expect("session");
        let inputs: Vec<f32> = fx["inputs"]
            .as_array()
            .expect("inputs")
            .iter()
            .flat_map(|r| floats(r).into_iter().map(|v| v as f32))
            .collect();
        let want: Vec<f64> = fx["outputs"].as_array().expect("outputs").iter().flat_map(floats).collect();
        let rows = fx["inputs"].as_array().expect("inputs").len();
        let got = policy.run(&inputs, rows).expect("runs");
        let worst = got.iter().zip(&want).map(|(g, w)| (f64::from(*g) - w).abs()).fold(0.0, f64::max);
        assert_eq!(got.len(), want.len());
        assert!(worst <= 1e-5, "{}: |Rust - Python| = {worst:e}", f.display());
        // one row at a time gives the same numbers as the batch
        let n = model.card().onnx.input_dim;
        let m = model.card().onnx.output_dim;
        let batch = got.to_vec();
        for r in [0, rows / 2, rows - 1] {
            let one = policy.run(&inputs[r * n..(r + 1) * n], 1).expect("runs");
            assert!(one.iter().zip(&batch[r * m..(r + 1) * m]).all(|(a, b)| (a - b).abs() <= 1e-6));
        }
    }
}

/// The largest difference between the inputs `model` builds on `robot` and the fixture's.
fn input_difference(fixture: &str, robot: &tread_systems::Robot, model: &tread_policy::PolicyModel) -> f64 {
    let fx = json(&repo().join(fixture));
    let mut fb = FeatureBuilder::new(model.card(), robot, model.label()).expect("fits the robot");
    let sys = &robot.system;
    let mut worst = 0.0f64;
    for case in fx["cases"].as_array().expect("cases") {
        let mut state = vec![0.0; sys.state_dim()];
        if let Some(s) = case.get("state") {
            state.copy_from_slice(&floats(s));
        } else {
            let layout = robot.model.state_layout();
            state[layout.qpos()].copy_from_slice(&floats(&case["qpos"]));
            state[layout.qvel()].copy_from_slice(&floats(&case["qvel"]));
        }
        let g = floats(&case["goal"]);
        let pose: Pose2 = sys.pose(&state);
        let mut out = vec![0.0f32; fb.len()];
        let goal = Pose2::new(g[0], g[1], g.get(2).copied().unwrap_or(0.0));
        assert_eq!(fb.pose_goals(), g.len() == 3, "{fixture}: the card's goals are poses iff the fixture's");
        fb.write(&state, &pose, &goal, &mut out).expect("features");
        let want = floats(&case["features"]);
        assert_eq!(out.len(), want.len(), "{fixture}: as many inputs");
        for (a, b) in out.iter().zip(want) {
            worst = worst.max((f64::from(*a) - b).abs());
        }
    }
    worst
}

#[test]
fn policy_inputs_match_python() {
    // every built-in robot ships a SAC policy: the paper's three (point goals) and dynobench's
    // four unicycles (pose goals: the goal's heading is in the input)
    for (robot_name, _) in &builtin::ROBOTS {
        let robot = builtin::robot(robot_name).expect("built in").expect("loads");
        let model = shipped::policy(robot_name, "sac").expect("shipped").expect("valid");
        let worst = input_difference(&format!("tests/fixtures/features/{robot_name}.json"), &robot, &model);
        eprintln!("{robot_name}: largest |Rust - Python| input {worst:.1e}");
        assert!(worst <= 2e-6, "{robot_name}: inputs differ by {worst}");
    }
}

#[test]
fn the_terrain_cards_inputs_with_roll_and_pitch_match_python() {
    // the Segway tilted on generated terrain: the velocities, then roll and pitch
    let robot = builtin::robot("segway").expect("built in").expect("loads");
    let model = shipped::policy("segway", "sac_terrain").expect("shipped").expect("valid");
    assert!(model.card().tilt_features());
    let worst = input_difference("tests/fixtures/features/segway_terrain.json", &robot, &model);
    eprintln!("segway on terrain: largest |Rust - Python| input {worst:.1e}");
    assert!(worst <= 2e-6, "inputs differ by {worst}");
}

#[test]
fn shipped_policies_reach_goals_as_their_cards_say() {
    for (robot_name, algo, _, _) in shipped::POLICIES {
        let robot = builtin::robot(robot_name).expect("built in").expect("loads");
        let model = shipped::policy(robot_name, algo).expect("shipped").expect("valid");
        let episodes = if *robot_name == "segway" { 300 } else { 1500 };
        let score = tread_policy::evaluate::evaluate(&robot, &model, episodes, 1).expect("evaluates");
        // the evaluation here is on the flat: a terrain card's flat figures
        let eval = model.card().evaluation.flat.as_deref().unwrap_or(&model.card().evaluation);
        let card = eval.success_rate;
        eprintln!(
            "{robot_name}/{algo}: Rust success {:.3} over {episodes} episodes (card {card:.3}), cost {:.2} s (card {:.2} s)",
            score.success_rate,
            score.mean_cost_s,
            eval.mean_cost_s
        );
        assert!(
            (score.success_rate - card).abs() <= 0.05,
            "{robot_name}/{algo}: {} vs the card's {card}",
            score.success_rate
        );
    }
}

#[test]
fn a_card_for_another_robot_or_a_tampered_model_is_refused() {
    let first = builtin::robot("first-order").expect("built in").expect("loads");
    let second = shipped::policy("second-order", "sac").expect("shipped").expect("valid");
    let err = second.check(&first).expect_err("second-order policy on the first-order robot").to_string();
    assert!(err.contains("SHA-256") && err.contains("input layout"), "{err}");
    let (_, _, card, onnx) = shipped::POLICIES[0];
    let mut bad = onnx.to_vec();
    let n = bad.len();
    bad[n - 10] ^= 0x55;
    let err = PolicyModel::from_bytes(card, &bad, "tampered").expect_err("hash differs").to_string();
    assert!(err.contains("tampered") && err.contains("SHA-256"), "{err}");
    let err = PolicyModel::from_bytes("{\"format\": \"x\"}", onnx, "junk").expect_err("not a card").to_string();
    assert!(err.contains("not a policy card"), "{err}");
}

#[test]
fn a_cards_speed_bounds_must_be_finite_and_ordered() {
    let robot = builtin::robot("unicycle2_v0").expect("built in").expect("loads");
    let (_, _, card, onnx) = *shipped::POLICIES.iter().find(|p| p.0 == "unicycle2_v0").expect("shipped");
    let mut v: serde_json::Value = serde_json::from_str(card).unwrap();
    v["action"]["saturation"]["bounds"] = serde_json::json!([[0.5, -0.5], [-0.5, 0.5]]);
    let bad = PolicyModel::from_bytes(&v.to_string(), onnx, "swapped bounds").expect("parses");
    let err = bad.check(&robot).expect_err("lo above hi").to_string();
    assert!(err.contains("saturation bounds [0.5, -0.5]"), "{err}");
}
