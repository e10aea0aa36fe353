//! Narrow-passage problems and the medial-axis field's gates through them.

use tread_core::{wrap_angle, Footprint, LocalGoals, Pose2};
use tread_world::passages::{drive_width, generate, PassageKind};
use tread_world::{CollisionChecker, MedialAxisField, MedialAxisParams};

/// The first-order drive's footprint (0.9 m × 0.6 m).
fn robot() -> Footprint {
    Footprint::rectangle(0.45, 0.3)
}

fn field(
    kind: PassageKind,
    width: f64,
    seed: u64,
    gates: bool,
) -> (tread_world::passages::PassageProblem, MedialAxisField) {
    let fp = robot();
    let p = generate(kind, width, &fp, seed).unwrap();
    let c = CollisionChecker::new(p.grid.clone(), &fp);
    let params = MedialAxisParams {
        clearance_m: fp.inscribed_radius(),
        drive_half_width_m: if gates { 0.5 * drive_width(&fp) } else { 0.0 },
        turn_radius_m: if gates { fp.bounding_radius() } else { 0.0 },
        ..MedialAxisParams::default()
    };
    let f = MedialAxisField::with_clearance(c.grid(), c.clearance(), p.goal, params).unwrap();
    (p, f)
}

/// The door's gap, read from the grid: the free run of the wall's middle column.
fn door_gap(p: &tread_world::passages::PassageProblem) -> (f64, f64, f64) {
    let g = &p.grid;
    let f = *g.frame();
    let res = f.resolution_m;
    // the wall: the column with the most blocked cells
    let col = (0..f.width).max_by_key(|&x| (0..f.height).filter(|&y| g.is_blocked(x, y)).count()).unwrap();
    let free: Vec<usize> = (0..f.height).filter(|&y| !g.is_blocked(col, y)).collect();
    let (lo, hi) = (free[0] as f64 * res, (free[free.len() - 1] + 1) as f64 * res);
    ((col as f64 + 0.5) * res, lo, hi)
}

#[test]
fn the_field_leads_through_an_opening_two_percent_wider_than_the_robot() {
    for kind in PassageKind::ALL {
        for seed in 1..3 {
            let (p, f) = field(kind, 1.02, seed, false);
            let s = Pose2::new(p.start.x, p.start.y, p.start.theta);
            assert!(f.h(s.x, s.y).is_finite(), "{kind:?} {seed}: h* is infinite at the start");
            // following φ from the start (from local goal to local goal) arrives at the goal,
            // h* falling at every hop
            let mut q = s;
            let mut arrived = false;
            for _ in 0..10_000 {
                let Some(g) = f.local_goal(q.x, q.y) else { break };
                if (g.x - p.goal.0).hypot(g.y - p.goal.1) < 0.5 {
                    arrived = true;
                    break;
                }
                assert!(f.h(g.x, g.y) < f.h(q.x, q.y), "{kind:?} {seed}: h* rises at ({:.2}, {:.2})", g.x, g.y);
                q = Pose2::new(g.x, g.y, 0.0);
            }
            assert!(
                arrived,
                "{kind:?} {seed}: φ from the start stops at ({:.2}, {:.2}), h* {}, local goal {:?}",
                q.x,
                q.y,
                f.h(q.x, q.y),
                f.local_goal(q.x, q.y)
            );
        }
    }
}

#[test]
fn a_door_has_its_gates_on_its_axis_across_the_wall() {
    for width in [1.02, 1.05, 1.2] {
        let (p, f) = field(PassageKind::Door, width, 2, true);
        let (wall_x, lo, hi) = door_gap(&p);
        let axis_y = 0.5 * (lo + hi);
        // from a metre before the wall, level with the door, facing it
        let before = Pose2::new(wall_x - 1.0, axis_y + 0.1, 0.0);
        let g = LocalGoals::gate(&f, &before).expect("a gate before the door");
        assert!(g.entering);
        assert!(
            (g.pose.y - axis_y).abs() < 0.25 * (hi - lo - 0.6),
            "{width}: gate at y {} off the axis {axis_y}",
            g.pose.y
        );
        assert!(wrap_angle(g.pose.theta).abs() < 0.01, "{width}: heading {}", g.pose.theta);
        assert!(g.pose.x < wall_x - 0.2 && g.pose.x > wall_x - 0.8, "{width}: the mouth's gate at x {}", g.pose.x);
        // half the room the door leaves beside the robot
        let slack = 0.5 * ((hi - lo) - 0.6);
        assert!((g.tolerance_m - 0.5 * slack).abs() < 0.2 * slack + 1e-3, "{width}: tolerance {}", g.tolerance_m);
        // once there, aligned, the next gate is past the wall
        let at = Pose2::new(g.pose.x, g.pose.y, g.pose.theta);
        let next = LocalGoals::gate(&f, &at).expect("the next gate");
        assert!(!next.entering && next.pose.x > wall_x, "{width}: the next gate at x {}", next.pose.x);
        // misaligned in the narrowing: a gate behind, to back up to
        let skew = Pose2::new(wall_x - 0.35, axis_y, 0.6);
        let back = LocalGoals::gate(&f, &skew).expect("a gate to back up to");
        assert!(back.entering && back.pose.x < skew.x, "{width}: {back:?}");
    }
}

#[test]
fn wide_openings_and_fields_without_gates_have_none() {
    let (p, f) = field(PassageKind::Door, 3.0, 2, true);
    let (wall_x, lo, hi) = door_gap(&p);
    assert!(
        LocalGoals::gate(&f, &Pose2::new(wall_x - 1.0, 0.5 * (lo + hi), 0.0)).is_none(),
        "room to turn in a 1.8 m door"
    );
    let (p, f) = field(PassageKind::Door, 1.05, 2, false);
    let (wall_x, lo, hi) = door_gap(&p);
    assert!(LocalGoals::gate(&f, &Pose2::new(wall_x - 1.0, 0.5 * (lo + hi), 0.0)).is_none());
}
