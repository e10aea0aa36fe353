//! Footprint clearance against hand-computed answers and a brute-force reference; trajectories
//! through walls, past corners and through narrow gaps.

mod common;

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use rand::{Rng, SeedableRng};
use tread_core::{Footprint, Pose2, Trajectory};
use tread_world::{citygen, CollisionChecker, OccupancyGrid};

/// 10 m x 10 m at 0.1 m per cell, one blocked cell covering [5.0, 5.1] x [5.0, 5.1].
fn one_cell_world() -> CollisionChecker {
    let mut g = OccupancyGrid::free(100, 100, 0.1);
    g.set_blocked(50, 50, true);
    CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3))
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

#[test]
fn axis_aligned_footprint_against_one_cell() {
    let c = one_cell_world();
    assert_eq!((c.tolerance_m(), c.safety_margin_m()), (1e-3, 0.0));
    // front edge at x = 4.95: 5 cm from the cell
    let p = Pose2::new(4.5, 5.05, 0.0);
    assert!(close(c.pose_clearance(&p, 1.0), 0.05), "{}", c.pose_clearance(&p, 1.0));
    assert!(!c.collides(&p));
    // a safety margin is the clearance kept on top of the tolerance
    assert!(!c.clone().with_safety_margin(0.048).unwrap().collides(&p));
    assert!(c.clone().with_safety_margin(0.0495).unwrap().collides(&p));
    // front edge 0.5 mm from the cell: inside the 1 mm tolerance; 2 mm: clear
    assert!(c.collides(&Pose2::new(4.5495, 5.05, 0.0)));
    assert!(!c.collides(&Pose2::new(4.548, 5.05, 0.0)));
    // front edge at x = 5.01: 1 cm inside the cell
    assert_eq!(c.pose_clearance(&Pose2::new(4.56, 5.05, 0.0), 1.0), 0.0);
    assert!(c.collides(&Pose2::new(4.56, 5.05, 0.0)));
    // passing beside it: side edge at y = 4.99, 1 cm below the cell
    assert!(close(c.pose_clearance(&Pose2::new(5.05, 4.69, 0.0), 1.0), 0.01));
    assert!(c.collides(&Pose2::new(5.05, 4.71, 0.0)));
    // beyond the limit the clearance is reported as the limit
    assert_eq!(c.pose_clearance(&Pose2::new(2.0, 2.0, 0.0), 0.5), 0.5);
}

#[test]
fn rotated_footprints_against_one_cell() {
    let c = one_cell_world();
    // turned 90°: the half-length 0.45 now lies along y
    assert!(!c.collides(&Pose2::new(5.05, 4.54, std::f64::consts::FRAC_PI_2)));
    assert!(c.collides(&Pose2::new(5.05, 4.56, std::f64::consts::FRAC_PI_2)));
    // turned 45°: the vertex (0.45, -0.3) sits at (+0.53033, +0.10607) from the centre.
    // Put it at the height of the cell's middle and 1 cm short of its left face, then 1 cm in.
    let (vx, vy) = ((0.45 + 0.3) / 2f64.sqrt(), (0.45 - 0.3) / 2f64.sqrt());
    let y = 5.05 - vy;
    let p = Pose2::new(5.0 - vx - 0.01, y, std::f64::consts::FRAC_PI_4);
    assert!(close(c.pose_clearance(&p, 1.0), 0.01), "{}", c.pose_clearance(&p, 1.0));
    assert!(c.collides(&Pose2::new(5.0 - vx + 0.01, y, std::f64::consts::FRAC_PI_4)));
    // an obstacle in the middle of the footprint (inscribed circle): the field alone decides
    assert_eq!(c.clearance_bounds(&Pose2::new(5.05, 5.05, 1.0)), (0.0, 0.0));
}

#[test]
fn leaving_the_map_is_a_collision() {
    let c = one_cell_world();
    assert!(c.collides(&Pose2::new(0.44, 2.0, 0.0))); // rear edge past x = 0
    assert!(close(c.pose_clearance(&Pose2::new(0.46, 2.0, 0.0), 1.0), 0.01));
    assert!(!c.collides(&Pose2::new(0.46, 2.0, 0.0)));
    assert!(c.collides(&Pose2::new(-1.0, 2.0, 0.0)));
    assert!(c.collides(&Pose2::new(9.8, 2.0, 0.0)));
    assert!(c.collides(&Pose2::new(f64::NAN, 2.0, 0.0)));
}

/// The footprint's clearance by brute force: parry's distance to every blocked cell, and the
/// vertices' distance to the map's edge (independent of the checker's field and shortcuts).
fn brute_clearance(g: &OccupancyGrid, poly: &ConvexPolygon, p: &Pose2) -> f64 {
    let f = g.frame();
    let (w, h) = f.extent_m();
    let mut best = f64::INFINITY;
    for v in poly.points() {
        let q = p.world_from_body([v.x, v.y]);
        best = best.min(q[0]).min(q[1]).min(w - q[0]).min(h - q[1]);
    }
    if best <= 0.0 {
        return 0.0;
    }
    let cell = Cuboid::new(Vector::new(0.5 * f.resolution_m, 0.5 * f.resolution_m));
    let robot = Pose::new(Vector::new(p.x, p.y), p.theta);
    for i in 0..f.len() {
        if g.cells()[i] {
            let (ix, iy) = f.coords(i);
            let (cx, cy) = f.center(ix, iy);
            // cells farther than the best so far cannot matter
            if (cx - p.x).hypot(cy - p.y) - 2.0 * f.resolution_m > best + 2.0 {
                continue;
            }
            let d = parry2d_f64::query::distance(&robot, poly, &Pose::translation(cx, cy), &cell).unwrap().distance;
            best = best.min(d);
        }
    }
    best
}

#[test]
fn clearance_matches_brute_force_and_the_field_bounds_hold_on_20k_random_poses() {
    let mut maps: Vec<OccupancyGrid> = common::shared_maps().into_iter().take(1).map(|(_, g)| g).collect();
    maps.push(citygen::generate(&citygen::CityParams { width: 64, height: 64, ..Default::default() }, 11, 0.5));
    let fp = Footprint::convex_hull(&[[0.55, 0.0], [0.3, 0.58], [-0.55, 0.58], [-0.55, -0.58], [0.3, -0.58]]).unwrap();
    let poly =
        ConvexPolygon::from_convex_polyline(fp.vertices().iter().map(|v| Vector::new(v[0], v[1])).collect()).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let per_map = 20_000 / maps.len() + 1;
    let (mut decided, mut total) = (0, 0);
    for g in maps {
        let (w, h) = g.frame().extent_m();
        let c = CollisionChecker::new(g.clone(), &fp);
        for _ in 0..per_map {
            let p = Pose2::new(
                rng.random_range(-1.0..w + 1.0),
                rng.random_range(-1.0..h + 1.0),
                rng.random_range(-4.0..4.0),
            );
            let truth = brute_clearance(&g, &poly, &p);
            let limit = 1.5;
            let got = c.pose_clearance(&p, limit);
            assert!((got - truth.min(limit)).abs() < 1e-9, "pose {p:?}: {got} vs {truth}");
            let (lo, hi) = c.clearance_bounds(&p);
            assert!(lo <= truth + 1e-9 && truth <= hi + 1e-9, "pose {p:?}: {truth} outside [{lo}, {hi}]");
            assert_eq!(c.collides(&p), truth < c.required_clearance_m(), "pose {p:?}: {truth}");
            // what an optimiser sees (the validity trait): the clearance beyond the need, below
            // zero exactly where the pose collides
            let need = c.required_clearance_m();
            let spare = tread_core::Validity::spare_clearance(&c, &p, limit).expect("the checker measures clearance");
            assert!((spare - (truth.min(limit + need) - need)).abs() < 1e-9, "pose {p:?}: {spare} vs {truth}");
            assert_eq!(spare < 0.0, c.collides(&p), "pose {p:?}: {spare}");
            // the field alone settles validity when both bounds fall on one side
            decided += usize::from(lo >= need || hi < need);
            total += 1;
        }
    }
    // the fast path must actually carry weight to be worth having
    assert!(decided as f64 > 0.5 * total as f64, "the field decided {decided} of {total}");
}

fn straight(from: [f64; 3], to: [f64; 3]) -> Trajectory {
    let mut t = Trajectory::new(3, 1.0);
    t.push(&from);
    t.push(&to);
    t
}

#[test]
fn a_wall_between_two_recorded_states_is_not_missed() {
    // a one-cell wall across x in [5.0, 5.1]
    let mut g = OccupancyGrid::free(100, 100, 0.1);
    for iy in 0..100 {
        g.set_blocked(50, iy, true);
    }
    let fp = Footprint::rectangle(0.45, 0.3);
    let c = CollisionChecker::new(g, &fp);
    let sys = common::Planar(fp.clone());
    // jumps over the wall
    assert_eq!(c.first_collision(&sys, &straight([2.0, 5.0, 0.0], [8.0, 5.0, 0.0])), Some(1));
    // a turn in place next to the wall sweeps the corners into it: the same outline after
    // half a turn, but the corners (0.54 m from the centre) swing through x = 5.04 on the way
    assert!(!c.collides(&Pose2::new(4.5, 5.0, std::f64::consts::PI)));
    assert_eq!(c.first_collision(&sys, &straight([4.5, 5.0, 0.0], [4.5, 5.0, std::f64::consts::PI])), Some(1));
    // driving up to 2 mm short of the wall is fine; 0.5 mm short is inside the tolerance
    assert_eq!(c.first_collision(&sys, &straight([2.0, 5.0, 0.0], [4.548, 5.0, 0.0])), None);
    assert_eq!(c.first_collision(&sys, &straight([2.0, 5.0, 0.0], [4.5495, 5.0, 0.0])), Some(1));
    // alongside the wall 2 mm off it, the whole way
    let side = 5.0 - 0.3 - 0.002;
    assert_eq!(
        c.first_collision(
            &sys,
            &straight([side, 1.0, std::f64::consts::FRAC_PI_2], [side, 9.0, std::f64::consts::FRAC_PI_2])
        ),
        None
    );
    // an invalid first state is state 0
    assert_eq!(c.first_collision(&sys, &straight([5.0, 5.0, 0.0], [2.0, 5.0, 0.0])), Some(0));
}

/// A wall across the map with one gap, `gap` m wide, centred at y = 5.
fn wall_with_gap(gap_cells: usize, res: f64) -> OccupancyGrid {
    let (w, h) = ((6.0 / res) as usize, (10.0 / res).round() as usize);
    let mut g = OccupancyGrid::free(w, h, res);
    let lo = (h - gap_cells) / 2;
    for iy in 0..h {
        if !(lo..lo + gap_cells).contains(&iy) {
            g.set_blocked(w / 2, iy, true);
        }
    }
    g
}

#[test]
fn a_gap_five_percent_wider_than_the_robot_is_passed_and_five_percent_narrower_is_not() {
    // 3 cm cells: gaps of 21 and 19 cells are 1.05 and 0.95 times the robot's 0.6 m width
    let res = 0.03;
    let disc = Footprint::convex_hull(
        &(0..24)
            .map(|k| {
                // the 24-gon circumscribing a 0.3 m disc: 0.6 m between opposite edges
                let a = (f64::from(k) + 0.5) * std::f64::consts::TAU / 24.0;
                let r = 0.3 / (std::f64::consts::PI / 24.0).cos();
                [r * a.cos(), r * a.sin()]
            })
            .collect::<Vec<_>>(),
    )
    .unwrap();
    for (name, fp) in [("rectangle", Footprint::rectangle(0.45, 0.3)), ("disc", disc)] {
        let width = 2.0 * fp.inscribed_radius();
        assert!(close(width, 0.6), "{name}: {width}");
        for (cells, passes) in [(21usize, true), (19, false)] {
            let g = wall_with_gap(cells, res);
            let gap = cells as f64 * res;
            let mid_y = g.frame().extent_m().1 / 2.0;
            let c = CollisionChecker::new(g, &fp);
            let sys = common::Planar(fp.clone());
            // straight through the middle of the gap, recorded every 10 cm
            let mut t = Trajectory::new(3, 0.1);
            let mut x = 1.0;
            while x <= 5.0 + 1e-9 {
                t.push(&[x, mid_y, 0.0]);
                x += 0.1;
            }
            let hit = c.first_collision(&sys, &t);
            assert_eq!(hit.is_none(), passes, "{name} through {gap:.2} m ({:.2} x): {hit:?}", gap / width);
        }
    }
}

#[test]
fn a_safety_margin_closes_a_gap_the_footprint_fits() {
    let g = wall_with_gap(21, 0.03); // 0.63 m: 1.5 cm on each side of the 0.6 m robot
    let fp = Footprint::rectangle(0.45, 0.3);
    let sys = common::Planar(fp.clone());
    let mid_y = g.frame().extent_m().1 / 2.0;
    let t = straight([2.0, mid_y, 0.0], [4.0, mid_y, 0.0]);
    let c = CollisionChecker::new(g, &fp);
    assert_eq!(c.first_collision(&sys, &t), None);
    assert_eq!(c.clone().with_safety_margin(0.01).unwrap().first_collision(&sys, &t), None);
    assert_eq!(c.clone().with_safety_margin(0.02).unwrap().first_collision(&sys, &t), Some(1));
    assert!(c.clone().with_safety_margin(-0.1).unwrap_err().contains("-0.1"));
    assert!(c.clone().with_safety_margin(f64::NAN).is_err());
    assert!(c.clone().with_tolerance(0.0).unwrap_err().contains("(0, 100]"));
}

/// The check of a trajectory is the check of its pieces: the planner checks a solution edge by
/// edge, and its replay (`Solution::validate`, `tread propagate`) checks it whole, so both must
/// agree on every trajectory, the ones that graze an obstacle within the tolerance included.
#[test]
fn a_trajectory_is_valid_exactly_when_its_pieces_are() {
    let c = one_cell_world();
    let fp = Footprint::rectangle(0.45, 0.3);
    let sys = common::Planar(fp);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (mut grazes, mut accepted, mut rejected) = (0, 0, 0);
    for _ in 0..2000 {
        // the footprint's top-right corner runs down a 45° line past the cell's bottom-left
        // corner (5, 5), `gap` from it at the closest: a minimum of clearance that lasts under a
        // millimetre of travel, with gap around the tolerance, where the outcome may go either
        // way but must not depend on where the trajectory is cut
        let gap = rng.random_range(0.3e-3..1.2e-3);
        let n = rng.random_range(3..10);
        let mut ts: Vec<f64> = (0..n).map(|_| rng.random_range(-0.6..0.6)).collect();
        ts.sort_by(f64::total_cmp);
        let mut t = Trajectory::new(3, 1.0);
        let s = std::f64::consts::FRAC_1_SQRT_2;
        for &u in &ts {
            let corner = [5.0 - gap * s + u * s, 5.0 - gap * s - u * s];
            t.push(&[corner[0] - 0.45, corner[1] - 0.3, 0.0]);
        }
        let whole = c.first_collision(&sys, &t);
        grazes += usize::from(ts[0] < 0.0 && ts[n - 1] > 0.0);
        if whole.is_some() {
            rejected += 1;
        } else {
            accepted += 1;
        }
        for k in 1..n - 1 {
            let piece = |range: std::ops::Range<usize>| {
                let mut p = Trajectory::new(3, 1.0);
                for i in range {
                    p.push(t.state(i));
                }
                p
            };
            let (head, tail) = (piece(0..k + 1), piece(k..n));
            let joined = c.first_collision(&sys, &head).or_else(|| c.first_collision(&sys, &tail).map(|i| i + k));
            assert_eq!(whole, joined, "gap {gap}, recorded at {ts:?}, cut at state {k}");
        }
    }
    // both outcomes occur, so the agreement says something
    assert!(grazes > 500 && accepted > 200 && rejected > 200, "{grazes} {accepted} {rejected}");
}
