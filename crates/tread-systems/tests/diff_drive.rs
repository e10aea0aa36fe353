//! The analytic drives against closed-form solutions.

use tread_core::{InvalidReason, Plan, Pose2, System, Trajectory};
use tread_systems::{load_robot, RobotKind, SecondOrderDiffDrive};

fn mjcf(name: &str) -> String {
    format!("{}/../../mjcf/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn run(system: &dyn System, start: &[f64], plan: &Plan) -> Trajectory {
    let mut t = Trajectory::default();
    system.propagator().propagate(start, plan, &mut t).expect("valid propagation");
    t
}

#[test]
fn first_order_parameters_come_from_the_mjcf() {
    let r = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    assert_eq!(r.kind, RobotKind::DiffDriveFirstOrder);
    let s = &r.system;
    assert_eq!(s.state_dim(), 3);
    assert_eq!(s.control_bounds().lo(), &[-0.7, -0.7]);
    assert_eq!(s.control_bounds().hi(), &[0.7, 0.7]);
    assert_eq!(s.step_secs(), 0.1);
    assert_eq!(r.hold_steps, (1, 50));
    assert_eq!(r.goal_radius_m, 0.5);
    // footprint: the 0.9 m x 0.6 m outline of chassis and tracks
    let v = s.footprint().vertices();
    let max_x = v.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    let max_y = v.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
    assert!((max_x - 0.45).abs() < 1e-9 && (max_y - 0.3).abs() < 1e-9, "{v:?}");
    assert!((s.footprint().area() - 0.54).abs() < 1e-9);
}

#[test]
fn first_order_straight_line_is_speed_times_time() {
    let r = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    let th = 0.3f64;
    let mut plan = Plan::new(2);
    plan.push(&[0.6, 0.6], 25);
    let t = run(&*r.system, &[1.0, -2.0, th], &plan);
    assert_eq!(t.len(), 26);
    let e = t.last().unwrap();
    let d = 0.6 * 2.5;
    assert!((e[0] - (1.0 + d * th.cos())).abs() < 1e-12);
    assert!((e[1] - (-2.0 + d * th.sin())).abs() < 1e-12);
    assert!((e[2] - th).abs() < 1e-15);
}

#[test]
fn first_order_turn_in_place_keeps_position() {
    let r = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    let mut plan = Plan::new(2);
    plan.push(&[-0.3, 0.3], 10); // ω = 0.6/0.6 = 1 rad/s for 1 s
    let t = run(&*r.system, &[0.0, 0.0, 0.0], &plan);
    let e = t.last().unwrap();
    assert!(e[0].abs() < 1e-15 && e[1].abs() < 1e-15);
    assert!((e[2] - 1.0).abs() < 1e-12);
}

#[test]
fn first_order_arc_lies_on_its_circle() {
    // v_l = 0.2, v_r = 0.6: v = 0.4, ω = 0.4/0.6, radius v/ω = 0.6, centre at (0, 0.6) from the
    // origin facing +x. Every recorded state is on that circle with heading tangent to it.
    let r = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    let mut plan = Plan::new(2);
    plan.push(&[0.2, 0.6], 50);
    let t = run(&*r.system, &[0.0, 0.0, 0.0], &plan);
    let w = 0.4 / 0.6;
    for (i, s) in t.states().enumerate() {
        let rad = s[0].hypot(s[1] - 0.6);
        assert!((rad - 0.6).abs() < 1e-12, "state {i} off the circle: {rad}");
        let expect = tread_core::wrap_angle(w * 0.1 * i as f64);
        assert!((tread_core::wrap_angle(s[2] - expect)).abs() < 1e-12);
    }
    // after 5 s the angle swept is 10/3 rad: closed form of the position
    let a = w * 5.0;
    let e = t.last().unwrap();
    assert!((e[0] - 0.6 * a.sin()).abs() < 1e-12 && (e[1] - 0.6 * (1.0 - a.cos())).abs() < 1e-12);
}

fn second_order() -> (tread_systems::Robot, tread_systems::DiffDriveParams) {
    let r = load_robot(mjcf("diff_drive_second_order.xml")).unwrap();
    assert_eq!(r.kind, RobotKind::DiffDriveSecondOrder);
    // the parameters, read back through a fresh first-order-shaped struct
    let p = tread_systems::DiffDriveParams {
        track_width_m: 0.6,
        controls: r.system.control_bounds().clone(),
        step_secs: r.system.step_secs(),
        footprint: r.system.footprint().clone(),
    };
    (r, p)
}

/// Exact solution for equal track accelerations a (constant turn rate ω ≠ 0).
fn exact_equal_accel(s0: [f64; 5], a: f64, t: f64, b: f64) -> [f64; 3] {
    let v0 = 0.5 * (s0[3] + s0[4]);
    let w = (s0[4] - s0[3]) / b;
    let (th0, th) = (s0[2], s0[2] + w * t);
    let v = v0 + a * t;
    let x = s0[0] + (v * th.sin() - v0 * th0.sin()) / w + a / (w * w) * (th.cos() - th0.cos());
    let y = s0[1] - (v * th.cos() - v0 * th0.cos()) / w + a / (w * w) * (th.sin() - th0.sin());
    [x, y, th]
}

#[test]
fn second_order_rk4_matches_the_exact_solution_at_the_planner_step() {
    let (r, _) = second_order();
    let s0 = [0.5, -1.0, 0.2, 0.1, 0.4];
    let mut plan = Plan::new(2);
    plan.push(&[0.05, 0.05], 40); // 4 s, speeds end at 0.3 and 0.6
    let t = run(&*r.system, &s0, &plan);
    let e = t.last().unwrap();
    let x = exact_equal_accel(s0, 0.05, 4.0, 0.6);
    let err = (e[0] - x[0]).hypot(e[1] - x[1]);
    // RK4's global error is O(h^4): at h = 0.1 s over 4 s it is far below a micrometre.
    assert!(err < 1e-7, "position error {err}");
    assert!((tread_core::wrap_angle(e[2] - x[2])).abs() < 1e-12);
    assert!((e[3] - 0.3).abs() < 1e-12 && (e[4] - 0.6).abs() < 1e-12);
}

#[test]
fn second_order_error_shrinks_with_the_fourth_power_of_the_step() {
    let (_, p) = second_order();
    let s0 = [0.0, 0.0, 0.0, 0.0, 0.3];
    let mut plan = Plan::new(2);
    plan.push(&[0.2, -0.1], 20); // turn rate changes linearly: no elementary closed form
    let end = |substeps: u32| {
        let sys = SecondOrderDiffDrive::new(p.clone(), 0.7, substeps);
        let t = run(&sys, &s0, &plan);
        let e = t.last().unwrap();
        [e[0], e[1]]
    };
    let reference = end(256);
    let err = |n| {
        let e = end(n);
        (e[0] - reference[0]).hypot(e[1] - reference[1])
    };
    let (e1, e2) = (err(1), err(2));
    let order = (e1 / e2).log2();
    assert!((3.5..4.5).contains(&order), "observed order {order} (errors {e1:e} {e2:e})");
    assert!(e1 < 1e-5, "error at the planner step {e1}");
}

#[test]
fn second_order_speed_bound_violation_is_detected_at_the_right_state() {
    let (r, _) = second_order();
    // both tracks from 0.55 m/s at +0.2 m/s²: 0.69 after 7 steps, 0.71 after 8 > 0.7
    let mut plan = Plan::new(2);
    plan.push(&[0.2, 0.2], 20);
    let mut t = Trajectory::default();
    let err = r.system.propagator().propagate(&[0.0, 0.0, 0.0, 0.55, 0.55], &plan, &mut t).unwrap_err();
    assert_eq!(err.state_index, 8);
    match err.reason {
        InvalidReason::StateBound { dim, value, lo, hi } => {
            assert_eq!(dim, 3);
            assert!((value - 0.71).abs() < 1e-12);
            assert_eq!((lo, hi), (-0.7, 0.7));
        }
        other => panic!("unexpected {other:?}"),
    }
    assert_eq!(t.len(), 9, "states up to the offending one are kept");
    // the same propagator goes on working
    let mut ok = Plan::new(2);
    ok.push(&[0.0, 0.0], 3);
    let mut p = r.system.propagator();
    p.propagate(&[0.0, 0.0, 0.0, 0.55, 0.55], &ok, &mut t).unwrap();
    assert_eq!(t.len(), 4);
}

#[test]
fn controls_outside_the_bounds_and_bad_starts_are_rejected() {
    let r = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    let mut plan = Plan::new(2);
    plan.push(&[0.8, 0.0], 1);
    let mut t = Trajectory::default();
    let e = r.system.propagator().propagate(&[0.0; 3], &plan, &mut t).unwrap_err();
    assert!(matches!(e.reason, InvalidReason::BadInput(_)), "{e}");
    let mut plan = Plan::new(2);
    plan.push(&[0.1, 0.0], 1);
    let e = r.system.propagator().propagate(&[0.0, f64::NAN, 0.0], &plan, &mut t).unwrap_err();
    assert_eq!(e.reason, InvalidReason::NonFinite { dim: 1 });
    let e = r.system.propagator().propagate(&[0.0; 2], &plan, &mut t).unwrap_err();
    assert!(matches!(e.reason, InvalidReason::BadInput(_)));
}

#[test]
fn rest_state_and_pose_round_trip() {
    for f in ["diff_drive_first_order.xml", "diff_drive_second_order.xml", "segway_rmp440le.xml"] {
        let r = load_robot(mjcf(f)).unwrap();
        let mut s = vec![f64::NAN; r.system.state_dim()];
        let pose = Pose2::new(3.0, -4.0, 2.5);
        r.system.rest_state(pose, &mut s);
        let back = r.system.pose(&s);
        assert!(back.distance(&pose) < 1e-12 && (back.theta - 2.5).abs() < 1e-12, "{f}: {back:?}");
        assert!(s.iter().all(|v| v.is_finite()));
    }
}
