//! The Segway RMP 440 LE on MuJoCo, through the planner-facing `System` API.
//!
//! What to expect of a skid-steer vehicle, and why:
//! - equal wheel speeds ω drive it straight at ω·r (r = 0.2667 m), with little slip: there is no
//!   lateral force to make the wheels skid;
//! - opposite speeds turn it on the spot. A skid-steer must drag its wheels sideways to turn, so
//!   the yaw rate is below the no-slip value r·(ω_r − ω_l)/B (B = 1.0024 m, the track): the
//!   classic "effective track" B_eff/B > 1. A Coulomb-friction estimate for this geometry (wheel
//!   base 0.5715 m, μ = 1) gives about 75% of the no-slip rate; soft MuJoCo contacts give less.
//!   We accept 30% to 100%.

use tread_core::{InvalidReason, Plan, Pose2, Trajectory};
use tread_systems::{load_robot, Robot, RobotKind};

const R: f64 = 0.2667;
const TRACK: f64 = 2.0 * 0.501211;

fn segway() -> Robot {
    let r = load_robot(format!("{}/../../mjcf/segway_rmp440le.xml", env!("CARGO_MANIFEST_DIR"))).unwrap();
    assert_eq!(r.kind, RobotKind::Mujoco);
    r
}

fn drive(r: &Robot, controls: [f64; 2], secs: f64) -> Trajectory {
    let mut start = vec![0.0; r.system.state_dim()];
    r.system.rest_state(Pose2::default(), &mut start);
    let mut plan = Plan::new(2);
    plan.push(&controls, (secs / r.system.step_secs()).round() as u32);
    let mut t = Trajectory::default();
    r.system.propagator().propagate(&start, &plan, &mut t).unwrap();
    t
}

/// Heading change between states i and j, unwrapped along the way.
fn yaw_change(r: &Robot, t: &Trajectory, i: usize, j: usize) -> f64 {
    (i..j).map(|k| tread_core::wrap_angle(r.system.pose(t.state(k + 1)).theta - r.system.pose(t.state(k)).theta)).sum()
}

#[test]
fn parameters_and_footprint_come_from_the_mjcf() {
    let r = segway();
    let s = &r.system;
    assert!((s.step_secs() - 0.05).abs() < 1e-12, "3 substeps of 1/60 s");
    assert_eq!(s.control_bounds().lo(), &[-2.5, -2.5]);
    assert_eq!(s.control_bounds().hi(), &[10.0, 10.0]);
    assert!((s.max_speed_mps() - 10.0 * R).abs() < 1e-12);
    // outline: wheels stick out in x (0.28575 + 0.2667) beyond the chassis (0.52) and in y
    // (0.501211 + 0.08)
    let v = s.footprint().vertices();
    let max_x = v.iter().map(|p| p[0]).fold(f64::MIN, f64::max);
    let max_y = v.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
    assert!((max_x - (0.28575 + R)).abs() < 1e-9, "{max_x}");
    assert!((max_y - (0.501211 + 0.08)).abs() < 1e-9, "{max_y}");
}

#[test]
fn equal_wheel_speeds_drive_straight_at_wheel_speed_times_radius() {
    let r = segway();
    let t = drive(&r, [4.0, 4.0], 5.0);
    let (a, b) = (20, t.len() - 1); // after 1 s of spin-up
    let (pa, pb) = (r.system.pose(t.state(a)), r.system.pose(t.state(b)));
    let speed = pa.distance(&pb) / ((b - a) as f64 * r.system.step_secs());
    let nominal = 4.0 * R;
    assert!((speed / nominal - 1.0).abs() < 0.02, "speed {speed} vs {nominal}");
    assert!(pb.y.abs() < 0.01 && pb.theta.abs() < 0.005, "drifted: {pb:?}");
}

#[test]
fn opposite_wheel_speeds_turn_on_the_spot_with_slip() {
    let r = segway();
    let t = drive(&r, [-2.5, 2.5], 6.0);
    let (a, b) = (40, t.len() - 1);
    let rate = yaw_change(&r, &t, a, b) / ((b - a) as f64 * r.system.step_secs());
    let no_slip = R * 5.0 / TRACK;
    assert!(rate > 0.0, "right side faster must turn left (counter-clockwise): {rate}");
    let ratio = rate / no_slip;
    assert!((0.3..1.0).contains(&ratio), "yaw rate {rate:.3} rad/s = {ratio:.2} of no-slip {no_slip:.3}");
    let p = r.system.pose(t.last().unwrap());
    assert!(p.x.hypot(p.y) < 0.1, "turning in place wandered to {p:?}");
}

#[test]
fn an_arc_turns_slower_than_no_slip_and_moves_between_the_wheel_speeds() {
    let r = segway();
    let t = drive(&r, [2.0, 6.0], 6.0);
    let (a, b) = (40, t.len() - 1);
    let secs = (b - a) as f64 * r.system.step_secs();
    let rate = yaw_change(&r, &t, a, b) / secs;
    let no_slip = R * 4.0 / TRACK;
    assert!((0.3..1.0).contains(&(rate / no_slip)), "yaw rate {rate} vs no-slip {no_slip}");
    let mut dist = 0.0;
    for k in a..b {
        dist += r.system.pose(t.state(k)).distance(&r.system.pose(t.state(k + 1)));
    }
    let speed = dist / secs;
    assert!(speed > 2.0 * R && speed < 6.0 * R, "speed {speed}");
}

#[test]
fn same_plan_same_state_gives_identical_bits_on_any_propagator() {
    let r = segway();
    let mut start = vec![0.0; r.system.state_dim()];
    r.system.rest_state(Pose2::new(1.0, 2.0, 0.5), &mut start);
    let mut plan = Plan::new(2);
    plan.push(&[5.0, 1.0], 30);
    plan.push(&[-1.0, 3.0], 17);
    let (mut t1, mut t2) = (Trajectory::default(), Trajectory::default());
    let mut p1 = r.system.propagator();
    p1.propagate(&start, &plan, &mut t1).unwrap();
    // a second propagator, after unrelated work
    let mut p2 = r.system.propagator();
    let mut other = Plan::new(2);
    other.push(&[10.0, -2.5], 9);
    p2.propagate(&start, &other, &mut t2).unwrap();
    p2.propagate(&start, &plan, &mut t2).unwrap();
    assert_eq!(t1.len(), 48);
    assert!(t1.as_flat().iter().zip(t2.as_flat()).all(|(a, b)| a.to_bits() == b.to_bits()));
    // continuing from a recorded state equals propagating straight through
    let mid = t1.state(30).to_vec();
    let mut tail = Plan::new(2);
    tail.push(&[-1.0, 3.0], 17);
    p1.propagate(&mid, &tail, &mut t2).unwrap();
    assert!(t2.last().unwrap().iter().zip(t1.last().unwrap()).all(|(a, b)| a.to_bits() == b.to_bits()));
}

#[test]
fn simulator_trouble_invalidates_the_trajectory_and_not_the_next_one() {
    let r = segway();
    let mut start = vec![0.0; r.system.state_dim()];
    r.system.rest_state(Pose2::default(), &mut start);
    let mut plan = Plan::new(2);
    plan.push(&[3.0, 3.0], 10);
    let mut p = r.system.propagator();
    let mut bad = start.clone();
    bad[1 + 11 + 3] = f64::NAN; // a qvel entry
    let mut t = Trajectory::default();
    let e = p.propagate(&bad, &plan, &mut t).unwrap_err();
    assert!(matches!(e.reason, InvalidReason::NonFinite { .. }), "{e}");
    // absurd velocity: MuJoCo flags bad qacc / qvel while stepping
    let mut wild = start.clone();
    wild[1 + 11 + 2] = 1e12;
    let e = p.propagate(&wild, &plan, &mut t).unwrap_err();
    assert!(
        matches!(e.reason, InvalidReason::Simulator(_) | InvalidReason::NonFinite { .. } | InvalidReason::Rule(_)),
        "{e}"
    );
    // the same propagator now matches a fresh one exactly
    p.propagate(&start, &plan, &mut t).unwrap();
    let mut fresh = Trajectory::default();
    r.system.propagator().propagate(&start, &plan, &mut fresh).unwrap();
    assert_eq!(t.as_flat(), fresh.as_flat());
}

#[test]
fn a_tipped_base_is_invalid() {
    let r = segway();
    let mut start = vec![0.0; r.system.state_dim()];
    r.system.rest_state(Pose2::default(), &mut start);
    // roll 60 degrees about x: quaternion (cos 30°, sin 30°, 0, 0)
    let (s, c) = (30f64.to_radians()).sin_cos();
    start[1 + 3..1 + 7].copy_from_slice(&[c, s, 0.0, 0.0]);
    let mut plan = Plan::new(2);
    plan.push(&[0.0, 0.0], 1);
    let e = r.system.propagator().propagate(&start, &plan, &mut Trajectory::default()).unwrap_err();
    assert_eq!(e.state_index, 0);
    assert!(matches!(e.reason, InvalidReason::Rule(ref m) if m.contains("tilted")), "{e}");
}

/// The Segway as it was before it was tuned for planning speed (implicit integrator, cylinder
/// wheels on the floor), kept to compare the shipped model against; with `fine`, the same model
/// at half its time step (0.005 s, 10 substeps), which measures its own discretisation error.
fn segway_before_tuning(fine: bool) -> Robot {
    let path =
        format!("{}/../../tests/fixtures/dynamics/segway_rmp440le_before_tuning.xml", env!("CARGO_MANIFEST_DIR"));
    let xml = std::fs::read_to_string(path).unwrap();
    if !fine {
        return tread_systems::load_robot_str(&xml).unwrap();
    }
    let fine = xml
        .replace(r#"timestep="0.01""#, r#"timestep="0.005""#)
        .replace(r#"name="tread:substeps" data="5""#, r#"name="tread:substeps" data="10""#);
    assert_ne!(fine, xml);
    let r = tread_systems::load_robot_str(&fine).unwrap();
    assert!((r.system.step_secs() - 0.05).abs() < 1e-12);
    r
}

/// Propagates `plan` from rest at the origin; the poses at every planner step.
fn poses_along(r: &Robot, plan: &Plan) -> Vec<Pose2> {
    let mut start = vec![0.0; r.system.state_dim()];
    r.system.rest_state(Pose2::default(), &mut start);
    let mut t = Trajectory::default();
    r.system.propagator().propagate(&start, plan, &mut t).unwrap();
    t.states().map(|s| r.system.pose(s)).collect()
}

/// Position and heading errors of `a` against `b` at the end of each plan, sorted.
fn end_errors(a: &Robot, b: &Robot, plans: &[Plan]) -> (Vec<f64>, Vec<f64>) {
    let (mut pos, mut yaw): (Vec<f64>, Vec<f64>) = plans
        .iter()
        .map(|p| {
            let (pa, pb) = (*poses_along(a, p).last().unwrap(), *poses_along(b, p).last().unwrap());
            (pa.distance(&pb), tread_core::wrap_angle(pa.theta - pb.theta).abs())
        })
        .unzip();
    pos.sort_by(f64::total_cmp);
    yaw.sort_by(f64::total_cmp);
    (pos, yaw)
}

#[test]
fn the_tuned_model_drives_like_the_one_before_tuning_within_that_ones_own_time_step_error() {
    // A skid-steer's path depends on how its wheels slip, and so on the integrator and the
    // contacts: the model before tuning, at half its own time step, ends its plans tens of
    // centimetres away from itself. The tuned model (Euler, one sphere contact per wheel) must
    // stay as close to the old one as that, and the slip tests above still hold for it.
    use rand::{Rng, SeedableRng};
    let (new, old, fine) = (segway(), segway_before_tuning(false), segway_before_tuning(true));
    let steps = |secs: f64| (secs / new.system.step_secs()).round() as u32;
    // 100 random plans of 5 s: controls drawn from the whole range, held 0.5 to 2 s
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let bounds = new.system.control_bounds();
    let plans: Vec<Plan> = (0..100)
        .map(|_| {
            let mut plan = Plan::new(2);
            while plan.total_steps() < u64::from(steps(5.0)) {
                let u: Vec<f64> = (0..2).map(|i| rng.random_range(bounds.lo()[i]..=bounds.hi()[i])).collect();
                plan.push(&u, rng.random_range(steps(0.5)..=steps(2.0)));
            }
            plan.truncate_steps(u64::from(steps(5.0)));
            plan
        })
        .collect();
    let (pos, yaw) = end_errors(&new, &old, &plans);
    let (pos_ref, yaw_ref) = end_errors(&fine, &old, &plans);
    // `tread propagate`'s tour: straight, arc, turn in place, arc (14 s)
    let mut tour = Plan::new(2);
    for (u, secs) in [([6.0, 6.0], 4.0), ([2.0, 6.0], 4.0), ([-1.25, 5.0], 2.0), ([6.0, 3.0], 4.0)] {
        tour.push(&u, steps(secs));
    }
    let five = steps(5.0) as usize;
    let (a, b, c) = (poses_along(&new, &tour), poses_along(&old, &tour), poses_along(&fine, &tour));
    let (tour_5s, tour_end) = (a[five].distance(&b[five]), a.last().unwrap().distance(b.last().unwrap()));
    let (ref_5s, ref_end) = (c[five].distance(&b[five]), c.last().unwrap().distance(b.last().unwrap()));
    println!(
        "position after 5 s, tuned vs before tuning (before tuning at half its step vs itself): \
         100 random plans median {:.3} ({:.3}) m, 90th percentile {:.3} ({:.3}) m, worst {:.3} ({:.3}) m; \
         heading median {:.3} ({:.3}) rad, worst {:.3} ({:.3}) rad; tour {tour_5s:.3} ({ref_5s:.3}) m after 5 s, \
         {tour_end:.3} ({ref_end:.3}) m after 14 s",
        pos[50], pos_ref[50], pos[90], pos_ref[90], pos[99], pos_ref[99], yaw[50], yaw_ref[50], yaw[99], yaw_ref[99]
    );
    for (what, got, reference) in [
        ("median position error", pos[50], pos_ref[50]),
        ("90th percentile position error", pos[90], pos_ref[90]),
        ("median heading error", yaw[50], yaw_ref[50]),
    ] {
        assert!(got <= 1.2 * reference, "{what}: {got:.3} against the model's own {reference:.3}");
    }
    assert!(tour_5s < 0.1, "the tour's first 5 s (straight, then an arc) end {tour_5s:.3} m apart");
}

#[test]
fn a_propagator_counts_the_mjdata_it_holds() {
    // the MJCF asks for a stack of 20 000 numbers (`<size nstack>`): an mjData holds at least
    // that, and MuJoCo's main buffer beside it, but not ten times it
    let r = segway();
    let bytes = r.system.propagator_bytes();
    assert!((20_000 * 8..=10 * 20_000 * 8).contains(&bytes), "{bytes} bytes");
    // the analytic drives hold a few numbers
    for name in ["first-order", "second-order"] {
        let d = tread_systems::builtin::robot(name).unwrap().unwrap();
        assert_eq!(d.system.propagator_bytes(), 0, "{name}");
    }
}
