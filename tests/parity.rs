//! Cross-language parity: the Rust propagators against the Python training package's dynamics,
//! on the fixtures `python -m tread_training fixtures` writes to `tests/fixtures/dynamics/`.
//!
//! - The analytic drives are the same formulas in both languages: every state of every fixture
//!   trajectory agrees to 1e-9.
//! - The Segway runs through Debian's MuJoCo 2.2.2 here and through the PyPI `mujoco` wheel
//!   (3.3.7, the training package's pin) in Python. Measured on these fixtures (2 s plans, up to
//!   2 m travelled): the two agree to 3.3e-15 m in position and 1.8e-15 rad in heading, so the
//!   step is, for this model, the same computation in both releases. The bound is 1e-9, which
//!   still fails on any real change in the physics (a different integrator or contact model
//!   moves the robot by millimetres within a second).

use serde_json::Value;
use tread_core::{wrap_angle, Plan, Trajectory};
use tread_e2e::repo;
use tread_systems::load_robot;

fn fixture(name: &str) -> Value {
    let path = repo().join("tests/fixtures/dynamics").join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("fixture is JSON")
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("array").iter().map(|x| x.as_f64().expect("number")).collect()
}

fn plan_of(case: &Value, control_dim: usize) -> Plan {
    let mut plan = Plan::new(control_dim);
    for seg in case["plan"].as_array().expect("plan") {
        let seg = floats(seg);
        plan.push(&seg[..control_dim], seg[control_dim] as u32);
    }
    plan
}

fn analytic(robot: &str, model: &str) {
    let fx = fixture(robot);
    let robot = load_robot(repo().join(model)).expect("robot loads");
    let sys = &robot.system;
    let mut prop = sys.propagator();
    let mut traj = Trajectory::new(sys.state_dim(), sys.step_secs());
    let mut worst = 0.0f64;
    for (c, case) in fx["cases"].as_array().expect("cases").iter().enumerate() {
        let start = floats(&case["start"]);
        let plan = plan_of(case, sys.control_bounds().dim());
        prop.propagate(&start, &plan, &mut traj).expect("fixture plan is valid");
        let want: Vec<Vec<f64>> = case["states"].as_array().expect("states").iter().map(floats).collect();
        assert_eq!(traj.len(), want.len(), "case {c}: trajectory length");
        for (i, w) in want.iter().enumerate() {
            for (d, (&g, &w)) in traj.state(i).iter().zip(w).enumerate() {
                let err = if d == 2 { wrap_angle(g - w).abs() } else { (g - w).abs() };
                worst = worst.max(err);
                assert!(err <= 1e-9, "case {c}, state {i}, dim {d}: Rust {g} vs Python {w}");
            }
        }
    }
    eprintln!("{}: largest |Rust - Python| {worst:.2e}", sys.name());
}

#[test]
fn first_order_matches_python() {
    analytic("first-order", "mjcf/diff_drive_first_order.xml");
}

#[test]
fn second_order_matches_python() {
    analytic("second-order", "mjcf/diff_drive_second_order.xml");
}

/// dynobench's unicycles, which the training package steps for their pose-goal controllers.
#[test]
fn unicycles_match_python() {
    for name in ["unicycle1_v0", "unicycle1_v1", "unicycle1_v2", "unicycle2_v0"] {
        analytic(name, &format!("mjcf/{name}.xml"));
    }
}

#[test]
fn segway_on_mujoco_2_2_2_stays_close_to_the_wheel() {
    let fx = fixture("segway");
    let robot = load_robot(repo().join("mjcf/segway_rmp440le.xml")).expect("robot loads");
    let sys = &robot.system;
    let mut prop = sys.propagator();
    let mut traj = Trajectory::new(sys.state_dim(), sys.step_secs());
    let mut start = vec![0.0; sys.state_dim()];
    sys.rest_state(tread_core::Pose2::new(0.0, 0.0, 0.0), &mut start);
    let (mut worst_pos, mut worst_yaw, mut worst_pos_1s) = (0.0f64, 0.0f64, 0.0f64);
    let mut travelled = 0.0f64;
    for case in fx["cases"].as_array().expect("cases") {
        let plan = plan_of(case, 2);
        prop.propagate(&start, &plan, &mut traj).expect("fixture plan is valid");
        let poses: Vec<Vec<f64>> = case["poses"].as_array().expect("poses").iter().map(floats).collect();
        assert_eq!(traj.len(), poses.len() + 1, "one state per planner step, plus the start");
        for (i, want) in poses.iter().enumerate() {
            let got = sys.pose(traj.state(i + 1));
            let pos = (got.x - want[0]).hypot(got.y - want[1]);
            worst_pos = worst_pos.max(pos);
            worst_yaw = worst_yaw.max(wrap_angle(got.theta - want[2]).abs());
            if (i + 1) as f64 * sys.step_secs() <= 1.0 + 1e-9 {
                worst_pos_1s = worst_pos_1s.max(pos);
            }
        }
        let end = poses.last().expect("poses");
        travelled = travelled.max(end[0].hypot(end[1]));
    }
    eprintln!(
        "segway: 2.2.2 vs wheel: position {worst_pos_1s:.2e} m within 1 s, {worst_pos:.2e} m within 2 s; \
         heading {worst_yaw:.2e} rad; longest plan travels {travelled:.2} m"
    );
    assert!(travelled > 1.0, "the fixtures move the robot ({travelled} m)");
    assert!(worst_pos_1s <= 1e-9, "position within 1 s differs by {worst_pos_1s} m");
    assert!(worst_pos <= 1e-9, "position within 2 s differs by {worst_pos} m");
    assert!(worst_yaw <= 1e-9, "heading differs by {worst_yaw} rad");
}
