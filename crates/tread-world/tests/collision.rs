//! Footprint collision against hand-computed answers; the fast path against the exact one.

mod common;

use rand::{Rng, SeedableRng};
use tread_core::{Footprint, Pose2, Trajectory};
use tread_world::{citygen, CollisionChecker, OccupancyGrid};

/// 10 m x 10 m at 0.1 m per cell, one blocked cell covering [5.0, 5.1] x [5.0, 5.1].
fn one_cell_world() -> CollisionChecker {
    let mut g = OccupancyGrid::free(100, 100, 0.1);
    g.set_blocked(50, 50, true);
    CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3), 0.025)
}

#[test]
fn axis_aligned_footprint_against_one_cell() {
    let c = one_cell_world();
    // front edge at x = 4.95: 5 cm from the cell
    let p = Pose2::new(4.5, 5.05, 0.0);
    assert!(!c.exact(&p, 0.0) && !c.collides(&p, 0.0));
    assert!(!c.exact(&p, 0.049));
    assert!(c.exact(&p, 0.051) && c.collides(&p, 0.051));
    // front edge at x = 5.01: 1 cm inside the cell
    assert!(c.collides(&Pose2::new(4.56, 5.05, 0.0), 0.0));
    // passing beside it: side edge at y = 4.99, 1 cm below the cell
    assert!(!c.collides(&Pose2::new(5.05, 4.69, 0.0), 0.0));
    assert!(c.collides(&Pose2::new(5.05, 4.71, 0.0), 0.0));
}

#[test]
fn rotated_footprints_against_one_cell() {
    let c = one_cell_world();
    // turned 90°: the half-length 0.45 now lies along y
    assert!(!c.collides(&Pose2::new(5.05, 4.54, std::f64::consts::FRAC_PI_2), 0.0));
    assert!(c.collides(&Pose2::new(5.05, 4.56, std::f64::consts::FRAC_PI_2), 0.0));
    // turned 45°: the vertex (0.45, -0.3) sits at (+0.53033, +0.10607) from the centre.
    // Put it at the height of the cell's middle and 1 cm short of its left face, then 1 cm in.
    let (vx, vy) = ((0.45 + 0.3) / 2f64.sqrt(), (0.45 - 0.3) / 2f64.sqrt());
    let y = 5.05 - vy;
    assert!(!c.collides(&Pose2::new(5.0 - vx - 0.01, y, std::f64::consts::FRAC_PI_4), 0.0));
    assert!(c.collides(&Pose2::new(5.0 - vx + 0.01, y, std::f64::consts::FRAC_PI_4), 0.0));
    // an obstacle in the middle of the footprint (inscribed circle) is always a collision
    assert_eq!(c.fast(&Pose2::new(5.05, 5.05, 1.0), 0.0), Some(true));
}

#[test]
fn leaving_the_map_is_a_collision() {
    let c = one_cell_world();
    assert!(c.collides(&Pose2::new(0.44, 2.0, 0.0), 0.0)); // rear edge past x = 0
    assert!(!c.collides(&Pose2::new(0.46, 2.0, 0.0), 0.0));
    assert!(c.collides(&Pose2::new(-1.0, 2.0, 0.0), 0.0));
    assert!(c.collides(&Pose2::new(9.8, 2.0, 0.0), 0.0));
}

#[test]
fn fast_and_exact_never_disagree_on_100k_random_poses() {
    let mut maps: Vec<OccupancyGrid> = common::shared_maps().into_iter().take(2).map(|(_, g)| g).collect();
    maps.push(citygen::generate(&citygen::CityParams::default(), 11, 0.5));
    let fp = Footprint::convex_hull(&[[0.55, 0.0], [0.3, 0.58], [-0.55, 0.58], [-0.55, -0.58], [0.3, -0.58]]).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let per_map = 100_000 / maps.len() + 1;
    let (mut decided, mut total) = (0, 0);
    for g in maps {
        let (w, h) = g.frame().extent_m();
        let c = CollisionChecker::new(g, &fp, 0.1);
        for _ in 0..per_map {
            let p = Pose2::new(
                rng.random_range(-1.0..w + 1.0),
                rng.random_range(-1.0..h + 1.0),
                rng.random_range(-4.0..4.0),
            );
            let margin = if rng.random_bool(0.5) { 0.0 } else { rng.random_range(0.0..0.2) };
            let exact = c.exact(&p, margin);
            if let Some(fast) = c.fast(&p, margin) {
                decided += 1;
                assert_eq!(fast, exact, "pose {p:?} margin {margin}");
            }
            assert_eq!(c.collides(&p, margin), exact);
            total += 1;
        }
    }
    assert!(total >= 100_000);
    // the fast path must actually carry weight to be worth having
    assert!(decided as f64 > 0.5 * total as f64, "fast path decided {decided} of {total}");
}

#[test]
fn a_wall_between_two_recorded_states_is_not_missed() {
    // a one-cell wall across x in [5.0, 5.1]
    let mut g = OccupancyGrid::free(100, 100, 0.1);
    for iy in 0..100 {
        g.set_blocked(50, iy, true);
    }
    let c = CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3), 0.025);
    let mut t = Trajectory::new(3, 1.0);
    t.push(&[2.0, 5.0, 0.0]);
    t.push(&[8.0, 5.0, 0.0]); // jumps over the wall
    assert_eq!(c.first_collision(&common::Planar(Footprint::rectangle(0.45, 0.3)), &t), Some(1));
    // a turn in place next to the wall sweeps the corners into it
    let mut t = Trajectory::new(3, 1.0);
    t.push(&[4.5, 5.0, 0.0]); // front edge 5 cm short of the wall
    t.push(&[4.5, 5.0, std::f64::consts::PI]); // the same outline after half a turn...
    assert!(!c.collides(&Pose2::new(4.5, 5.0, std::f64::consts::PI), 0.02));
    // ...but the corners (0.54 m from the centre) swing through x = 5.04 on the way
    assert_eq!(c.first_collision(&common::Planar(Footprint::rectangle(0.45, 0.3)), &t), Some(1));
    let mut t = Trajectory::new(3, 1.0);
    t.push(&[2.0, 5.0, 0.0]);
    t.push(&[4.0, 5.0, 0.0]);
    assert_eq!(c.first_collision(&common::Planar(Footprint::rectangle(0.45, 0.3)), &t), None);
}
