//! The local-goal fields: medial axis shape, following φ to the goal, Theta* against Dijkstra
//! and the lower bound.

mod common;

use rand::{Rng, SeedableRng};
use tread_core::{follow_local_goals, LocalGoals, Pose2};
use tread_world::{
    citygen, lower_bound, CostField, CostMap, FeatureTransform, MedialAxisField, MedialAxisParams, OccupancyGrid,
};

fn params() -> MedialAxisParams {
    MedialAxisParams { clearance_m: 0.5, ..MedialAxisParams::default() }
}

/// A free rectangle of `w` x `h` cells inside a one-cell wall.
fn room(w: usize, h: usize) -> OccupancyGrid {
    let mut g = OccupancyGrid::free(w + 2, h + 2, 1.0);
    for ix in 0..w + 2 {
        g.set_blocked(ix, 0, true);
        g.set_blocked(ix, h + 1, true);
    }
    for iy in 0..h + 2 {
        g.set_blocked(0, iy, true);
        g.set_blocked(w + 1, iy, true);
    }
    g
}

fn medial_cells(f: &MedialAxisField) -> Vec<(usize, usize)> {
    let fr = *f.frame();
    (0..fr.len()).filter(|&i| f.is_medial(i)).map(|i| fr.coords(i)).collect()
}

#[test]
fn medial_axis_of_a_corridor_is_its_centre_line() {
    for width in [5usize, 6, 9] {
        let g = room(60, width);
        let field = MedialAxisField::new(&g, (50.5, 1.5 + (width / 2) as f64), params()).unwrap();
        let centre = (width as f64 + 1.0) / 2.0 + 0.5; // y of the centre line, in world metres
        let ma = medial_cells(&field);
        // away from the corridor's ends, one MA cell per column, within a cell of the centre
        for x in 10..50 {
            let col: Vec<_> = ma.iter().filter(|c| c.0 == x).collect();
            assert_eq!(col.len(), 1, "width {width}, column {x}: {col:?}");
            let y = col[0].1 as f64 + 0.5;
            assert!((y - centre).abs() <= 1.0, "width {width}: MA at y {y}, centre {centre}");
        }
    }
}

#[test]
fn medial_axis_of_a_room_is_its_skeleton_within_one_cell() {
    // 40 x 20 free cells from (1, 1): the skeleton is the segment y = 11 for x in [11, 31], plus
    // four diagonals from its ends to the corners.
    let g = room(40, 20);
    let field = MedialAxisField::new(&g, (20.5, 10.5), params()).unwrap();
    let dist_to_skeleton = |x: f64, y: f64| -> f64 {
        let seg = |ax: f64, ay: f64, bx: f64, by: f64| {
            let (dx, dy) = (bx - ax, by - ay);
            let t = (((x - ax) * dx + (y - ay) * dy) / (dx * dx + dy * dy)).clamp(0.0, 1.0);
            (x - ax - t * dx).hypot(y - ay - t * dy)
        };
        [
            seg(11.0, 11.0, 31.0, 11.0),
            seg(1.0, 1.0, 11.0, 11.0),
            seg(1.0, 21.0, 11.0, 11.0),
            seg(41.0, 1.0, 31.0, 11.0),
            seg(41.0, 21.0, 31.0, 11.0),
        ]
        .into_iter()
        .fold(f64::MAX, f64::min)
    };
    let ma = medial_cells(&field);
    assert!(ma.len() > 40);
    for &(x, y) in &ma {
        let d = dist_to_skeleton(x as f64 + 0.5, y as f64 + 0.5);
        assert!(d <= 1.0, "MA cell {x},{y} is {d:.2} from the skeleton");
    }
    // and the skeleton is covered: every point of it, except within 3 cells of a corner
    for k in 0..=200 {
        let t = k as f64 / 200.0;
        for (ax, ay, bx, by) in [(11.0, 11.0, 31.0, 11.0), (4.0, 4.0, 11.0, 11.0), (38.0, 18.0, 31.0, 11.0)] {
            let (px, py) = (ax + t * (bx - ax), ay + t * (by - ay));
            let near = ma.iter().any(|&(x, y)| (x as f64 + 0.5 - px).hypot(y as f64 + 0.5 - py) <= 1.5);
            assert!(near, "skeleton point {px:.1},{py:.1} has no MA cell near it");
        }
    }
}

/// Follows φ cell by cell from `from` until within a cell of the goal: from the centre of the
/// current cell to its local goal, whose cell is the next one. Checks every hop stays in free
/// cells and h* falls. Returns the number of hops.
fn follow(field: &MedialAxisField, g: &OccupancyGrid, from: (f64, f64)) -> usize {
    let goal = field.goal();
    let f = *g.frame();
    let snap = |q: (f64, f64)| {
        let (ix, iy) = f.cell_of(q.0, q.1).expect("inside the map");
        f.center(ix, iy)
    };
    let mut p = snap(from);
    let mut h = field.h(p.0, p.1);
    for hop in 0..10_000 {
        if (p.0 - goal.0).hypot(p.1 - goal.1) <= g.frame().resolution_m {
            return hop;
        }
        let l = field.local_goal(p.0, p.1).unwrap_or_else(|| panic!("no local goal at {p:?}"));
        // the straight hop stays in free cells
        let n = (((l.x - p.0).hypot(l.y - p.1)) / 0.05).ceil() as usize + 1;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (p.0 + t * (l.x - p.0), p.1 + t * (l.y - p.1));
            assert!(!g.point_blocked(x, y), "hop {hop} from {p:?} to {l:?} enters an obstacle at {x:.2},{y:.2}");
        }
        let hn = field.h(l.x, l.y);
        assert!(hn < h, "hop {hop}: h* rose from {h} to {hn} at {l:?}");
        h = hn;
        p = snap((l.x, l.y)); // the local goal's own (free) cell
    }
    panic!("did not arrive from {from:?}");
}

/// Follows the pursuit goals at 4 m from `from` until within 4 m of the goal: h* falls at every
/// hop, and a hop to an axis goal is a straight line through free cells (φ followed is a chain
/// of such lines, whose end may lie round a corner).
fn follow_pursuit(field: &MedialAxisField, g: &OccupancyGrid, from: (f64, f64), axis_hops: &mut usize) {
    let goal = field.goal();
    let mut p = from;
    for hop in 0..10_000 {
        if (p.0 - goal.0).hypot(p.1 - goal.1) <= 4.0 {
            return;
        }
        let q = field.pursuit_goal(p.0, p.1, 4.0).unwrap_or_else(|| panic!("no pursuit goal at {p:?}"));
        let n = ((q.0 - p.0).hypot(q.1 - p.1) / 0.05).ceil() as usize + 1;
        let on_axis = field.in_narrow_street(p.0, p.1) && field.axis_goal(p.0, p.1, 4.0) == Some(q);
        *axis_hops += usize::from(on_axis);
        for k in (0..=n).filter(|_| on_axis) {
            let t = k as f64 / n as f64;
            let (x, y) = (p.0 + t * (q.0 - p.0), p.1 + t * (q.1 - p.1));
            assert!(
                !g.point_blocked(x, y),
                "pursuit hop {hop} from {p:?} to {q:?} enters an obstacle at {x:.2},{y:.2}"
            );
        }
        let (h, hn) = (field.h(p.0, p.1), field.h(q.0, q.1));
        assert!(hn < h, "pursuit hop {hop}: h* rose from {h} to {hn} at {q:?}");
        p = q;
    }
    panic!("the pursuit did not arrive from {from:?}");
}

fn check_following(name: &str, g: &OccupancyGrid, seed: u64) {
    let ft = FeatureTransform::of_obstacles(g);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let f = *g.frame();
    let roomy: Vec<usize> =
        (0..f.len()).filter(|&i| !g.cells()[i] && ft.distance_cells(i) * f.resolution_m >= 1.5).collect();
    let gc = roomy[rng.random_range(0..roomy.len())];
    let (gx, gy) = f.coords(gc);
    let field = MedialAxisField::with_clearance(g, &ft, f.center(gx, gy), params()).unwrap();
    // every usable cell connected to the goal has a finite h* and a local goal
    let usable = |i: usize| !g.cells()[i] && ft.distance_cells(i) * f.resolution_m >= params().clearance_m;
    let mut seen = vec![false; f.len()];
    let mut queue = std::collections::VecDeque::from([gc]);
    seen[gc] = true;
    let mut connected = 0;
    while let Some(c) = queue.pop_front() {
        connected += 1;
        assert!(field.h_cell(c).is_finite(), "{name}: cell {:?} is connected to the goal but has no h*", f.coords(c));
        let (x, y) = f.coords(c);
        // 4-connected: a diagonal squeeze between two corners is no passage
        for (nx, ny, step) in f.neighbours8(x, y) {
            let j = f.index(nx, ny);
            if step == 1.0 && usable(j) && !seen[j] {
                seen[j] = true;
                queue.push_back(j);
            }
        }
    }
    assert!(connected > f.len() / 10, "{name}: goal region of {connected} cells");
    let mut followed = 0;
    let mut axis_hops = 0;
    let mut attempts = 0;
    while followed < 200 {
        attempts += 1;
        assert!(attempts < 20_000, "{name}: too few reachable cells");
        let c = roomy[rng.random_range(0..roomy.len())];
        let (x, y) = f.coords(c);
        if !field.h_cell(c).is_finite() {
            continue; // another connected region
        }
        follow(&field, g, f.center(x, y));
        follow_pursuit(&field, g, f.center(x, y), &mut axis_hops);
        followed += 1;
    }
    eprintln!(
        "{name}: fallback {:.1}% of {} reachable cells; {axis_hops} pursuit hops to axis goals",
        100.0 * field.fallback_fraction(),
        field.reachable_cells()
    );
}

#[test]
fn following_phi_reaches_the_goal_on_every_shared_city_map() {
    for (name, g) in common::shared_maps() {
        check_following(&name, &g, 1);
    }
}

#[test]
fn following_phi_reaches_the_goal_on_generated_city_maps() {
    for seed in 0..3 {
        let g = citygen::generate(&citygen::CityParams::default(), seed, 1.0);
        check_following(&format!("city {seed}"), &g, seed + 10);
    }
}

/// The three shipped cost maps (128 x 128 cells, used at 0.5 m; here at 1 m per cell so the
/// coordinates below are in cells).
fn cost_maps() -> Vec<CostMap> {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/costmaps");
    (1..=3).map(|s| CostMap::load(dir.join(format!("terrain_{s}.pgm")), 1.0).unwrap()).collect()
}

#[test]
fn theta_star_is_no_worse_than_dijkstra_and_no_better_than_the_bound() {
    for map in cost_maps() {
        let goal = (60.5, 30.5);
        let rate: Vec<f64> = map.costs().iter().map(|&c| (4.68 * f64::from(c)).exp()).collect();
        let rmin = rate.iter().copied().fold(f64::MAX, f64::min);
        let th = CostField::theta_star(*map.frame(), rate.clone(), goal, 0.02, 2.0).unwrap();
        let dj = CostField::dijkstra8(*map.frame(), rate, goal).unwrap();
        let f = *map.frame();
        let mut better = 0;
        for i in 0..f.len() {
            let (a, b) = (th.h_cell(i), dj.h_cell(i));
            assert!(a <= b + 1e-9, "cell {i}: Theta* {a} > Dijkstra {b}");
            let (x, y) = f.coords(i);
            let c = f.center(x, y);
            let bound = (c.0 - goal.0).hypot(c.1 - goal.1) * rmin;
            assert!(a >= bound - 1e-9, "cell {i}: Theta* {a} below the bound {bound}");
            better += usize::from(a < b - 1e-6);
        }
        assert!(better > f.len() / 2, "any-angle paths should beat 8-connected ones on most cells: {better}");
    }
}

#[test]
fn following_the_cost_field_reaches_the_goal_with_falling_h() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for map in cost_maps() {
        let goal = (20.5, 70.5);
        let field = CostField::on_cost_map(&map, goal, tread_world::DEFAULT_K).unwrap();
        for _ in 0..200 {
            let mut p = (rng.random_range(0.0..128.0), rng.random_range(0.0..128.0));
            let mut h = field.h(p.0, p.1);
            assert!(h.is_finite());
            let mut hops = 0;
            while (p.0 - goal.0).hypot(p.1 - goal.1) > 1.0 {
                let q = field.local_goal(p.0, p.1).unwrap();
                let hq = field.h(q.0, q.1);
                assert!(hq < h, "h rose from {h} to {hq}");
                assert!(field.segment_cost(p, q).is_finite());
                (p, h) = (q, hq);
                hops += 1;
                assert!(hops < 500);
            }
        }
    }
}

/// A generated city (1 m cells), its clearance, and the any-angle (Theta*) paths from every cell
/// with a cell of room to its goal, the goal.
fn city_and_any_angle_paths() -> (OccupancyGrid, FeatureTransform, CostField, (f64, f64)) {
    let g = citygen::generate(&citygen::CityParams::default(), 4, 1.0);
    let ft = FeatureTransform::of_obstacles(&g);
    let f = *g.frame();
    let rate: Vec<f64> = (0..f.len()).map(|i| if ft.distance_cells(i) >= 1.0 { 1.0 } else { f64::INFINITY }).collect();
    let goal = (60.5, 60.5);
    let th = CostField::theta_star(f, rate, goal, 0.0, 0.0).unwrap();
    (g, ft, th, goal)
}

#[test]
fn lower_bound_is_below_the_any_angle_path_and_above_the_straight_line() {
    let (g, ft, th, goal) = city_and_any_angle_paths();
    let f = *g.frame();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let mut checked = 0;
    while checked < 100 {
        let (x, y) = (rng.random_range(0..f.width), rng.random_range(0..f.height));
        let s = f.center(x, y);
        let path = th.h(s.0, s.1);
        if !path.is_finite() {
            continue;
        }
        let lb = lower_bound(&g, &ft, 0.3, s, goal, 0.7).unwrap();
        let euclid = (s.0 - goal.0).hypot(s.1 - goal.1) / 0.7;
        assert!(lb >= euclid - 1e-9, "bound {lb} below the straight line {euclid}");
        assert!(lb <= path / 0.7 + 1e-9, "bound {lb} above a feasible path's time {}", path / 0.7);
        checked += 1;
    }
}

#[test]
fn the_geodesic_bound_is_lower_bound_from_every_pose_below_a_feasible_path_and_knows_the_streets() {
    use tread_core::CostToGo;
    let (g, ft, th, goal) = city_and_any_angle_paths();
    let f = *g.frame();
    let (v, radius) = (0.7, 1.5);
    let bound = tread_world::GeodesicBound::new(&g, &ft, 0.3, goal, radius, v).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let (mut checked, mut longer) = (0, 0);
    while checked < 2000 {
        // anywhere in a cell, not only at its centre
        let p = (rng.random_range(0.0..f.width as f64), rng.random_range(0.0..f.height as f64));
        let (ix, iy) = f.cell_of(p.0, p.1).unwrap();
        let c = f.center(ix, iy);
        let path = th.h(c.0, c.1);
        if !path.is_finite() {
            continue;
        }
        let secs = bound.cost_to_go(&Pose2::new(p.0, p.1, 0.0));
        // the same bound as from a start there, less the goal's radius (one search each: 100)
        if checked < 100 {
            let lb = lower_bound(&g, &ft, 0.3, p, goal, 0.7).unwrap();
            assert!((secs - (lb - radius / v).max(0.0)).abs() <= 1e-9, "at {p:?}: {secs} against {lb}");
        }
        // never above a feasible path: to the cell's centre, then the any-angle path
        let feasible = ((p.0 - c.0).hypot(p.1 - c.1) + path - radius).max(0.0) / v;
        assert!(secs <= feasible + 1e-9, "bound {secs} above a feasible path's time {feasible} at {p:?}");
        let euclid = ((p.0 - goal.0).hypot(p.1 - goal.1) - radius).max(0.0) / v;
        assert!(secs >= euclid - 1e-9, "bound {secs} below the straight line {euclid}");
        longer += usize::from(secs > 1.05 * euclid + 1.0);
        checked += 1;
    }
    // around the blocks it is well above the straight line in places
    assert!(longer >= checked / 20, "only {longer} of {checked} poses are 5% above the straight line");
}

/// A corridor `width` cells wide and 60 long (1 m cells) with its goal at the far end on the
/// centre line, the field made for a robot of clearance 0.5 m; and the centre line's y.
fn corridor(width: usize) -> (OccupancyGrid, MedialAxisField, f64) {
    let g = room(60, width);
    let centre = 1.0 + width as f64 / 2.0;
    let field = MedialAxisField::new(&g, (55.5, centre), params()).unwrap();
    (g, field, centre)
}

#[test]
fn axis_goals_keep_to_the_middle_of_a_corridor_where_phi_keeps_to_one_side() {
    for width in 2..=6usize {
        let (_, field, centre) = corridor(width);
        for iy in 1..=width {
            let (x, y) = (20.5, iy as f64 + 0.5);
            let (ax, ay) = field.axis_goal(x, y, 4.0).expect("an axis goal");
            // on the centre line (a medial point is kept 0.01 cell inside its cell), 4 m on
            assert!(
                (ay - centre).abs() <= 0.011,
                "width {width}, row {iy}: axis goal {ay} off the centre line {centre}"
            );
            assert!((ax - x - 4.0).abs() <= 0.5, "width {width}, row {iy}: axis goal {ax:.2} from {x}");
        }
    }
    // φ followed as far runs along the side it starts on: in a corridor two cells wide, its goals
    // are half a cell off the middle, where a robot 1.16 m wide leaves 0.08 m to the wall
    let (_, field, centre) = corridor(2);
    for iy in 1..=2 {
        let g = follow_local_goals(&field, &Pose2::new(20.5, iy as f64 + 0.5, 0.0), 4.0).unwrap();
        assert!((g[1] - centre).abs() > 0.4, "row {iy}: φ's goal {g:?}");
    }
}

#[test]
fn a_pursuit_keeps_to_the_axis_in_narrow_streets_and_follows_phi_elsewhere() {
    // clearance 0.5 m and the default 3 clearances: a street is narrow where its axis is less than
    // 1.5 m from the obstacle cells' centres, so 2 cells wide (1 m) and 3 cells, not 4 (2 m) or more
    for (width, narrow) in [(2, true), (3, false), (4, false), (6, false)] {
        let (_, field, _) = corridor(width);
        for iy in 1..=width {
            let (x, y) = (20.5, iy as f64 + 0.5);
            assert_eq!(field.in_narrow_street(x, y), narrow, "width {width}, row {iy}");
            let p = field.pursuit_goal(x, y, 4.0).unwrap();
            let want = if narrow {
                field.axis_goal(x, y, 4.0).unwrap()
            } else {
                let g = follow_local_goals(&field, &Pose2::new(x, y, 0.0), 4.0).unwrap();
                (g[0], g[1])
            };
            assert_eq!(p, want, "width {width}, row {iy}");
            // and through the trait, as the planner asks
            let t = LocalGoals::pursuit_goal(&field, &Pose2::new(x, y, 1.0), 4.0).unwrap();
            assert_eq!((t[0], t[1]), p);
        }
    }
}

#[test]
fn no_street_is_narrow_for_the_analytic_drives_on_1_m_grids() {
    // their inscribed radius is 0.3 m, and on a 1 m grid a free cell is at least a cell from an
    // obstacle cell's centre, above 3 x 0.3 m: their pursuit is φ followed, as before
    let mut maps = common::shared_maps();
    maps.extend(
        (0..3).map(|seed| (format!("city {seed}"), citygen::generate(&citygen::CityParams::default(), seed, 1.0))),
    );
    for (name, g) in &maps {
        let ft = FeatureTransform::of_obstacles(g);
        let f = *g.frame();
        let goal = (0..f.len()).find(|&i| !g.cells()[i] && ft.distance_cells(i) >= 2.0).unwrap();
        let (gx, gy) = f.coords(goal);
        let p = MedialAxisParams { clearance_m: 0.3, ..MedialAxisParams::default() };
        let field = MedialAxisField::with_clearance(g, &ft, f.center(gx, gy), p).unwrap();
        let narrow = (0..f.len())
            .filter(|&i| {
                let (x, y) = f.coords(i);
                let c = f.center(x, y);
                field.in_narrow_street(c.0, c.1)
            })
            .count();
        assert_eq!(narrow, 0, "{name}: {narrow} cells in narrow streets");
    }
}
