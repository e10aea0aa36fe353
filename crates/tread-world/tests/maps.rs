//! Generated city maps, cost maps and problem sets.

mod common;

use std::collections::VecDeque;

use tread_core::{Cost, Footprint, Pose2, Trajectory};
use tread_world::{citygen, movingai, CollisionChecker, CostMap, CostMapCost, OccupancyGrid, ProblemSet, WorldError};

fn largest_free_component_share(g: &OccupancyGrid) -> f64 {
    let f = *g.frame();
    let mut seen = vec![false; f.len()];
    let mut best = 0;
    for s in 0..f.len() {
        if g.cells()[s] || seen[s] {
            continue;
        }
        let mut size = 0;
        let mut q = VecDeque::from([s]);
        seen[s] = true;
        while let Some(c) = q.pop_front() {
            size += 1;
            let (x, y) = f.coords(c);
            for (nx, ny) in [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)] {
                if nx < f.width && ny < f.height {
                    let j = f.index(nx, ny);
                    if !g.cells()[j] && !seen[j] {
                        seen[j] = true;
                        q.push_back(j);
                    }
                }
            }
        }
        best = best.max(size);
    }
    best as f64 / (f.len() - g.blocked_count()) as f64
}

#[test]
fn city_maps_are_seeded_connected_and_city_like() {
    let p = citygen::CityParams::default();
    let a = citygen::generate(&p, 7, 1.0);
    assert_eq!(a, citygen::generate(&p, 7, 1.0), "same seed, same map");
    assert_ne!(a, citygen::generate(&p, 8, 1.0));
    for seed in 0..10 {
        let g = citygen::generate(&p, seed, 1.0);
        let blocked = g.blocked_count() as f64 / g.frame().len() as f64;
        assert!((0.3..0.8).contains(&blocked), "seed {seed}: {blocked:.2} blocked");
        assert_eq!(largest_free_component_share(&g), 1.0, "seed {seed}: streets must all connect");
        // round trip through the .map format
        assert_eq!(movingai::parse_map(&movingai::write_map(&g), "city", 1.0).unwrap(), g);
    }
}

#[test]
fn cost_maps_are_seeded_bounded_and_round_trip_through_pgm_and_png() {
    let m = CostMap::generate(64, 48, 0.5, 10, 0.95, 3);
    assert_eq!(m, CostMap::generate(64, 48, 0.5, 10, 0.95, 3));
    let (lo, hi) = m.costs().iter().fold((1.0f32, 0.0f32), |(l, h), &c| (l.min(c), h.max(c)));
    assert!(lo.abs() < 1e-6 && (hi - 0.95).abs() < 1e-6, "{lo} {hi}");
    assert_eq!(m.impassable().blocked_count(), 0);
    let dir = std::env::temp_dir().join(format!("tread-cost-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for ext in ["pgm", "png"] {
        let path = dir.join(format!("m.{ext}"));
        if ext == "pgm" {
            m.save_pgm(&path).unwrap()
        } else {
            m.save_png(&path).unwrap()
        }
        let back = CostMap::load(&path, 0.5).unwrap();
        assert_eq!(back.frame(), m.frame());
        for (a, b) in m.costs().iter().zip(back.costs()) {
            assert!((a - b).abs() <= 0.5 / 255.0 + 1e-6, "{ext}: {a} vs {b}");
        }
    }
    // orientation: the image's top row is the map's top (largest y)
    let mut costs = vec![0.0f32; 6];
    costs[5] = 1.0; // cell (2, 1) of a 3x2 map: top right
    let frame = tread_world::GridFrame { width: 3, height: 2, resolution_m: 1.0 };
    let corner = CostMap::new(frame, costs).unwrap();
    let path = dir.join("corner.pgm");
    corner.save_pgm(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[bytes.len() - 6..], &[0, 0, 255, 0, 0, 0], "top row first");
    assert_eq!(CostMap::load(&path, 1.0).unwrap(), corner);
    assert!(corner.impassable().is_blocked(2, 1));
}

#[test]
fn bad_images_are_named_errors() {
    let dir = std::env::temp_dir().join(format!("tread-badimg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, bytes) in [
        ("a.pgm", b"P5\n4 4\n255\n\x00\x01".to_vec()),
        ("b.pgm", b"P2\n2 2\n255\n0 1 x 3".to_vec()),
        ("c.png", b"\x89PNG\r\n\x1a\nbroken".to_vec()),
        ("d.txt", b"hello".to_vec()),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = CostMap::load(&p, 1.0).unwrap_err();
        assert!(matches!(e, WorldError::Image { .. }) && e.to_string().contains(name), "{name}: {e}");
    }
    let frame = tread_world::GridFrame { width: 2, height: 1, resolution_m: 1.0 };
    assert!(CostMap::new(frame, vec![0.0, f32::NAN]).unwrap_err().to_string().contains("NaN"));
}

#[test]
fn path_cost_is_the_integral_of_exp_k_c() {
    let frame = tread_world::GridFrame { width: 20, height: 10, resolution_m: 1.0 };
    // left half cost 0.2, right half 0.6
    let costs = (0..200).map(|i| if i % 20 < 10 { 0.2 } else { 0.6 }).collect();
    let map = std::sync::Arc::new(CostMap::new(frame, costs).unwrap());
    let cost = CostMapCost::new(map, 4.68);
    let robot = common::Planar(Footprint::rectangle(0.45, 0.3));
    // 4 s inside the left half
    let mut t = Trajectory::new(3, 0.5);
    for k in 0..=8 {
        t.push(&[2.0 + 0.5 * k as f64, 5.0, 0.0]);
    }
    let (c02, c06) = (f64::from(0.2f32), f64::from(0.6f32)); // the map stores f32
    let expect = 4.0 * (4.68 * c02).exp();
    assert!((cost.trajectory_cost(&robot, &t) - expect).abs() < 1e-12 * expect);
    // crossing into the right half: one trapezoid straddles the boundary
    let mut t = Trajectory::new(3, 1.0);
    for x in [8.5, 9.5, 10.5, 11.5] {
        t.push(&[x, 5.0, 0.0]);
    }
    let (a, b) = ((4.68 * c02).exp(), (4.68 * c06).exp());
    let expect = a + 0.5 * (a + b) + b;
    assert!((cost.trajectory_cost(&robot, &t) - expect).abs() < 1e-12 * expect);
    // the cost-map lower bound: 3 m at 1 m/s through the cheapest cell (c = 0.2)
    let lb = tread_world::lower_bound_on_cost_map(
        &CostMap::new(frame, (0..200).map(|i| if i % 20 < 10 { 0.2 } else { 0.6 }).collect()).unwrap(),
        4.68,
        (8.5, 5.0),
        (11.5, 5.0),
        1.0,
    );
    assert!((lb - 3.0 * a).abs() < 1e-12 && lb <= expect);
}

#[test]
fn starts_are_refused_with_their_clearance_and_goals_only_when_their_disc_holds_no_valid_pose() {
    // a wall of cells at x in [10, 11) m
    let mut g = OccupancyGrid::free(20, 20, 1.0);
    for iy in 0..20 {
        g.set_blocked(10, iy, true);
    }
    let c = CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3));
    // the front edge 5 cm short of the wall: valid, there is no margin
    let near = Pose2::new(10.0 - 0.45 - 0.05, 5.0, 0.0);
    assert!(tread_world::check_pose(&c, "start", &near).is_ok());
    // ...unless one is asked for
    let m = c.clone().with_safety_margin(0.1).unwrap();
    let err = tread_world::check_pose(&m, "start", &near).unwrap_err().to_string();
    assert!(
        err.contains("has 0.0500 m of clearance; it needs 0.101 m") && err.contains("safety margin 0.1 m"),
        "{err}"
    );
    // overlapping the wall by 5 cm
    let err = tread_world::check_pose(&c, "start", &Pose2::new(9.6, 5.0, 0.0)).unwrap_err().to_string();
    assert!(err.contains("start") && err.contains("overlaps an obstacle") && err.contains("needs 0.001 m"), "{err}");
    // a goal point inside the wall: the nearest poses that fit are 0.5 m away (turned 90°,
    // their sides at x = 10); rings are searched every 5 cm, and at 0.5 m the side touches
    let goal = (10.2, 5.0);
    let err = tread_world::check_goal_region(&c, goal.0, goal.1, 0.0, 0.3).unwrap_err().to_string();
    assert!(
        err.contains("no pose within the goal's 0.3 m radius") && err.contains("nearest valid pose found is 0.55 m"),
        "{err}"
    );
    // with the robot's usual 0.5 m radius, the disc reaches poses that fit
    let p = tread_world::check_goal_region(&c, goal.0, goal.1, 0.0, 0.7).unwrap();
    assert!(!c.collides(&p) && p.distance(&Pose2::new(goal.0, goal.1, 0.0)) <= 0.7, "{p:?}");
    // a goal that fits is returned as it is
    let fits = tread_world::check_goal_region(&c, 5.0, 5.0, 0.3, 0.5).unwrap();
    assert_eq!(fits, Pose2::new(5.0, 5.0, 0.3));
    // beside the map's edge: 0.34 m from it, a 0.3 m half-width fits parallel to it
    let p = tread_world::check_goal_region(&c, 5.0, 0.34, 0.0, 0.5).unwrap();
    assert!(!c.collides(&p));
    assert!(tread_world::check_goal_region(&c, 25.0, 5.0, 0.0, 0.5)
        .unwrap_err()
        .to_string()
        .contains("outside the map"));
    for r in [f64::NAN, -1.0, 0.0, 1e9] {
        let e = tread_world::check_goal_region(&c, goal.0, goal.1, 0.0, r).unwrap_err().to_string();
        assert!(e.contains("the goal radius is") && e.contains("at most the map's side, 20 m"), "{r}: {e}");
    }
}

#[test]
fn problem_sets_are_seeded_valid_saved_and_checked() {
    let g = citygen::generate(&citygen::CityParams::default(), 2, 1.0);
    let c = CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3));
    let set = ProblemSet::generate(&c, "city-2", 10, 40.0, 0.9, 17).unwrap();
    assert_eq!(set, ProblemSet::generate(&c, "city-2", 10, 40.0, 0.9, 17).unwrap());
    assert_eq!(set.problems.len(), 10);
    for p in &set.problems {
        assert!(p.start.distance(&p.goal) >= 40.0);
        // valid poses, so a planner's first edge can be valid
        assert!(!c.collides(&p.start) && !c.collides(&p.goal));
    }
    set.validate(&c, 0.5).unwrap();
    let path = std::env::temp_dir().join(format!("tread-problems-{}.json", std::process::id()));
    set.save(&path).unwrap();
    assert_eq!(ProblemSet::load(&path).unwrap(), set);
    // a start moved into a building, or off the map, is caught and named
    let mut bad = set.clone();
    let f = *c.grid().frame();
    let blocked = (0..f.len()).find(|&i| c.grid().cells()[i]).unwrap();
    let (bx, by) = f.coords(blocked);
    let (x, y) = f.center(bx, by);
    bad.problems[3].start = Pose2::new(x, y, 0.0);
    let e = bad.validate(&c, 0.5).unwrap_err().to_string();
    assert!(e.contains("problem 3") && e.contains("start") && e.contains("overlaps"), "{e}");
    bad.problems[3].start = Pose2::new(-5.0, 10.0, 0.0);
    let e = bad.validate(&c, 0.5).unwrap_err().to_string();
    assert!(e.contains("outside the map"), "{e}");
    std::fs::write(&path, "{\"map\": 3}").unwrap();
    assert!(matches!(ProblemSet::load(&path), Err(WorldError::Parse { .. })));
}

#[test]
#[cfg_attr(not(shared_maps), ignore = "needs the shared Moving AI maps in ../shared/data/maps, absent here")]
fn problem_sets_on_the_shared_boston_map() {
    let dir = common::shared_dir().expect("the shared maps (cfg shared_maps is set)");
    let g = movingai::load_map(dir.join("Boston_0_256.map"), 1.0).unwrap();
    let c = CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3));
    let set = ProblemSet::generate(&c, "Boston_0_256", 10, 100.0, 1.0, 1).unwrap();
    set.validate(&c, 0.5).unwrap();
}

#[test]
fn the_shipped_cost_maps_regenerate_byte_for_byte() {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/costmaps");
    let tmp = std::env::temp_dir().join(format!("tread-shipped-{}", std::process::id()));
    std::fs::create_dir_all(&tmp).unwrap();
    for seed in 1..=3 {
        let shipped = dir.join(format!("terrain_{seed}.pgm"));
        let fresh = tmp.join(format!("terrain_{seed}.pgm"));
        CostMap::shipped(seed).save_pgm(&fresh).unwrap();
        assert_eq!(std::fs::read(&shipped).unwrap(), std::fs::read(&fresh).unwrap(), "{}", shipped.display());
        let m = CostMap::load(&shipped, 0.5).unwrap();
        assert_eq!(m.frame().width, 128);
        assert_eq!(m.impassable().blocked_count(), 0);
    }
}
