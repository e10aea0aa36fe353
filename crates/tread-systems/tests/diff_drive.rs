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

fn params(step_secs: f64, control: f64) -> tread_systems::DiffDriveParams {
    tread_systems::DiffDriveParams {
        track_width_m: 0.6,
        controls: tread_core::Bounds::new(vec![-control; 2], vec![control; 2]),
        step_secs,
        footprint: tread_core::Footprint::rectangle(0.45, 0.3),
    }
}

/// The distance the footprint's farthest point moves from pose `p` to pose `q`.
fn footprint_travel(p: &Pose2, q: &Pose2, radius: f64) -> f64 {
    (0..64)
        .map(|k| {
            let a = f64::from(k) / 64.0 * std::f64::consts::TAU;
            let b = [radius * a.cos(), radius * a.sin()];
            let (u, v) = (p.world_from_body(b), q.world_from_body(b));
            (u[0] - v[0]).hypot(u[1] - v[1])
        })
        .fold(0.0, f64::max)
}

/// `pose_between` is the motion a step 1/10 as long records, and `motion_rates` bounds it.
fn check_motion_within_steps(coarse: &dyn System, fine: &dyn System, start: &[f64], plans: &[Plan], tol: f64) {
    let n = 10;
    for plan in plans {
        let mut fine_plan = Plan::new(2);
        for s in plan.segments() {
            fine_plan.push(s.control, s.steps * n);
        }
        let (tc, tf) = (run(coarse, start, plan), run(fine, start, &fine_plan));
        let r = coarse.footprint().bounding_radius();
        for i in 0..tc.len() - 1 {
            let (a, b) = (tc.state(i), tc.state(i + 1));
            let rates = coarse.motion_rates(a, b);
            let mut prev = coarse.pose(a);
            for k in 1..=n {
                let t = f64::from(k) / f64::from(n);
                let p = coarse.pose_between(a, b, t);
                let q = fine.pose(tf.state(i * n as usize + k as usize));
                assert!(p.distance(&q) < tol, "step {i} at {t}: {p:?} vs {q:?}");
                assert!((tread_core::wrap_angle(p.theta - q.theta)).abs() < tol);
                // no footprint point moves faster than the rates say
                let moved = footprint_travel(&prev, &p, r);
                assert!(moved <= rates.point_speed(r) / f64::from(n) + 1e-12, "step {i}: {moved} {rates:?}");
                prev = p;
            }
        }
    }
}

fn some_plans() -> Vec<Plan> {
    let mut plans = Vec::new();
    for (l, r) in [(0.6, 0.6), (-0.2, 0.2), (0.7, 0.1), (-0.5, -0.3), (0.2, -0.2)] {
        let mut p = Plan::new(2);
        p.push(&[l, r], 7);
        p.push(&[r * 0.3, -l * 0.2], 5);
        plans.push(p);
    }
    plans
}

#[test]
fn first_order_motion_between_states_is_the_arc() {
    let coarse = tread_systems::FirstOrderDiffDrive::new(params(0.1, 0.7));
    let fine = tread_systems::FirstOrderDiffDrive::new(params(0.01, 0.7));
    check_motion_within_steps(&coarse, &fine, &[1.0, 2.0, 0.4], &some_plans(), 1e-12);
}

#[test]
fn second_order_motion_between_states_is_the_integrated_motion() {
    let coarse = SecondOrderDiffDrive::new(params(0.1, 0.7), 5.0, 1);
    let fine = SecondOrderDiffDrive::new(params(0.01, 0.7), 5.0, 1);
    // moving already, so speed and turn rate change within every step
    check_motion_within_steps(&coarse, &fine, &[1.0, 2.0, 0.4, 0.3, 0.5], &some_plans(), 1e-6);
}
