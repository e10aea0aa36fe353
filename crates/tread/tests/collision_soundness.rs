//! The trajectory check against a dense reference, on 100 000 short trajectories that hug walls
//! (1 to 5 steps from a start less than 15 cm from an obstacle).
//!
//! The reference is independent of the checker: it propagates the same controls with a step 200
//! times shorter (so no footprint point moves more than 1 mm between its poses: the exact arcs
//! of the first-order drive, RK4 for the second-order one) and tests every pose with parry's
//! exact polygon–square intersection against every blocked cell under the footprint's bounding
//! box, and its vertices against the map's edge. It uses no clearance field and no advancement.
//!
//! What must hold: the check never accepts a trajectory the reference rejects, and it rejects a
//! trajectory the reference accepts only when the reference's poses come within the check's
//! tolerance (plus the 0.5 mm the reference's own spacing can hide) of an obstacle.

use std::path::Path;

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use rand::{Rng, SeedableRng};
use tread::core::{Bounds, Plan, Pose2, System, Trajectory};
use tread::systems::{DiffDriveParams, FirstOrderDiffDrive, SecondOrderDiffDrive};
use tread::world::{citygen, movingai, CollisionChecker, OccupancyGrid};

const FINE: u32 = 200;

/// Trajectories checked in all (the count the issue asks for); `TREAD_SOUNDNESS_TRAJECTORIES`
/// changes it.
fn total() -> usize {
    std::env::var("TREAD_SOUNDNESS_TRAJECTORIES").ok().and_then(|v| v.parse().ok()).unwrap_or(100_000)
}

struct Reference {
    grid: OccupancyGrid,
    poly: ConvexPolygon,
    cell: Cuboid,
}

impl Reference {
    fn new(grid: &OccupancyGrid, sys: &dyn System) -> Self {
        let pts = sys.footprint().vertices().iter().map(|v| Vector::new(v[0], v[1])).collect();
        let h = 0.5 * grid.frame().resolution_m;
        Reference {
            grid: grid.clone(),
            poly: ConvexPolygon::from_convex_polyline(pts).unwrap(),
            cell: Cuboid::new(Vector::new(h, h)),
        }
    }

    /// The footprint's world vertices and their bounding box, and their distance to the map's
    /// edge (≤ 0 when the footprint leaves the map).
    fn place(&self, p: &Pose2) -> ([f64; 4], f64) {
        let (w, h) = self.grid.frame().extent_m();
        let mut edge = f64::INFINITY;
        let mut bb = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
        for v in self.poly.points() {
            let q = p.world_from_body([v.x, v.y]);
            edge = edge.min(q[0]).min(q[1]).min(w - q[0]).min(h - q[1]);
            bb = [bb[0].min(q[0]), bb[1].min(q[1]), bb[2].max(q[0]), bb[3].max(q[1])];
        }
        (bb, if edge.is_finite() { edge } else { 0.0 })
    }

    /// The blocked cells whose squares come within `reach` of the box `bb`.
    fn cells_near(&self, bb: [f64; 4], reach: f64) -> impl Iterator<Item = Pose> + '_ {
        let f = *self.grid.frame();
        let res = f.resolution_m;
        let cell = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n - 1);
        let (xs, ys) = (
            cell(bb[0] - reach, f.width)..=cell(bb[2] + reach, f.width),
            cell(bb[1] - reach, f.height)..=cell(bb[3] + reach, f.height),
        );
        ys.flat_map(move |iy| xs.clone().map(move |ix| (ix, iy))).filter(|&(ix, iy)| self.grid.is_blocked(ix, iy)).map(
            move |(ix, iy)| {
                let (cx, cy) = f.center(ix, iy);
                Pose::translation(cx, cy)
            },
        )
    }

    /// Whether the footprint at `p` overlaps a blocked cell or leaves the map.
    fn overlaps(&self, p: &Pose2) -> bool {
        let (bb, edge) = self.place(p);
        let robot = Pose::new(Vector::new(p.x, p.y), p.theta);
        edge <= 0.0
            || self.cells_near(bb, 0.0).any(|cell| {
                parry2d_f64::query::intersection_test(&robot, &self.poly, &cell, &self.cell).unwrap().intersecting
            })
    }

    /// The footprint's clearance at `p`, exact up to `reach` (`reach` when larger).
    fn clearance(&self, p: &Pose2, reach: f64) -> f64 {
        let (bb, edge) = self.place(p);
        if edge <= 0.0 {
            return 0.0;
        }
        let robot = Pose::new(Vector::new(p.x, p.y), p.theta);
        self.cells_near(bb, reach)
            .map(|cell| parry2d_f64::query::distance(&robot, &self.poly, &cell, &self.cell).unwrap().distance)
            .fold(edge.min(reach), f64::min)
    }
}

/// The two drives at the planner's step and at a step `FINE` times shorter.
/// A drive's name, the drive at the planner's step and at the fine step.
type Drive = (&'static str, Box<dyn System>, Box<dyn System>);

fn drives() -> Vec<Drive> {
    let params = |step: f64, control: f64| DiffDriveParams {
        track_width_m: 0.6,
        controls: Bounds::new(vec![-control; 2], vec![control; 2]),
        step_secs: step,
        footprint: tread::core::Footprint::rectangle(0.45, 0.3),
    };
    let dt = 0.1;
    let fine = dt / f64::from(FINE);
    vec![
        (
            "first-order",
            Box::new(FirstOrderDiffDrive::new(params(dt, 0.7))),
            Box::new(FirstOrderDiffDrive::new(params(fine, 0.7))),
        ),
        (
            "second-order",
            Box::new(SecondOrderDiffDrive::new(params(dt, 0.2), 0.7, 1)),
            Box::new(SecondOrderDiffDrive::new(params(fine, 0.2), 0.7, 1)),
        ),
    ]
}

fn maps() -> Vec<(String, OccupancyGrid)> {
    let mut maps = Vec::new();
    let dir = tread::experiment::shared_maps_dir();
    match std::fs::read_dir(&dir) {
        Ok(entries) => {
            let mut files: Vec<_> = entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "map"))
                .collect();
            files.sort();
            for p in files {
                let name = p.file_stem().unwrap().to_string_lossy().into_owned();
                maps.push((name, movingai::load_map(Path::new(&p), 0.5).unwrap()));
            }
        }
        Err(_) => eprintln!("note: the shared maps ({}) are absent; generated cities only", dir.display()),
    }
    for seed in [3, 8] {
        maps.push((format!("city-{seed}"), citygen::generate(&citygen::CityParams::default(), seed, 0.5)));
    }
    maps
}

#[derive(Default, Debug)]
struct Tally {
    trajectories: usize,
    reference_rejects: usize,
    check_rejects: usize,
    false_rejects: usize,
    worst_false_reject_clearance: f64,
}

/// Free cells with a blocked cell within two cells: where trajectories hug walls.
fn near_wall_cells(c: &CollisionChecker) -> Vec<usize> {
    let g = c.grid();
    (0..g.frame().len()).filter(|&i| !g.cells()[i] && c.clearance().distance_cells(i) <= 2.0).collect()
}

/// A random plan of 1–5 steps: an arc, a straight line or a turn in place.
fn random_plan(rng: &mut rand_chacha::ChaCha8Rng, u: &Bounds) -> Plan {
    let (lo, hi) = (u.lo()[0], u.hi()[0]);
    let (l, r) = match rng.random_range(0..3) {
        0 => (rng.random_range(lo..=hi), rng.random_range(lo..=hi)),
        1 => {
            let v = rng.random_range(lo..=hi);
            (v, v)
        }
        _ => {
            let v = rng.random_range(lo..=hi);
            (-v, v)
        }
    };
    let mut plan = Plan::new(2);
    plan.push(&[l, r], rng.random_range(1..=5));
    plan
}

fn run_share(maps: &[(String, OccupancyGrid)], count: usize, seed: u64) -> Tally {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut t = Tally::default();
    let drives = drives();
    let (mut coarse, mut fine) = (Trajectory::default(), Trajectory::default());
    let per_pair = count.div_ceil(maps.len() * drives.len());
    for (name, grid) in maps {
        let checker = CollisionChecker::new(grid.clone(), drives[0].1.footprint());
        let cells = near_wall_cells(&checker);
        let f = *grid.frame();
        for (drive, sys, fine_sys) in &drives {
            let reference = Reference::new(grid, &**sys);
            let (mut coarse_p, mut fine_p) = (sys.propagator(), fine_sys.propagator());
            let mut done = 0;
            while done < per_pair {
                let (ix, iy) = f.coords(cells[rng.random_range(0..cells.len())]);
                let pose = Pose2::new(
                    (ix as f64 + rng.random_range(0.0..1.0)) * f.resolution_m,
                    (iy as f64 + rng.random_range(0.0..1.0)) * f.resolution_m,
                    rng.random_range(-3.2..3.2),
                );
                // starts the reference finds free by at least the tolerance and by less than
                // 15 cm: close to a wall, so that the motion decides
                let clear = reference.clearance(&pose, 0.15);
                if clear < checker.tolerance_m() || clear >= 0.15 {
                    continue;
                }
                let mut start = vec![0.0; sys.state_dim()];
                sys.rest_state(pose, &mut start);
                if start.len() == 5 {
                    // already moving: speed and turn rate change within every step
                    start[3] = rng.random_range(-0.7..0.7);
                    start[4] = rng.random_range(-0.7..0.7);
                }
                let plan = random_plan(&mut rng, sys.control_bounds());
                let mut fine_plan = Plan::new(2);
                for s in plan.segments() {
                    fine_plan.push(s.control, s.steps * FINE);
                }
                if coarse_p.propagate(&start, &plan, &mut coarse).is_err()
                    || fine_p.propagate(&start, &fine_plan, &mut fine).is_err()
                {
                    continue; // the track-speed bound: not a collision question
                }
                done += 1;
                let poses: Vec<Pose2> = fine.states().map(|s| fine_sys.pose(s)).collect();
                // the reference's spacing: at most 1 mm of travel for any footprint point
                let r = sys.footprint().bounding_radius();
                for w in poses.windows(2) {
                    let travel = w[0].distance(&w[1]) + tread::core::wrap_angle(w[1].theta - w[0].theta).abs() * r;
                    assert!(travel <= 1e-3 + 1e-12, "{drive}: the reference moves {travel} m between poses");
                }
                let ref_rejects = poses.iter().any(|p| reference.overlaps(p));
                let check_rejects = checker.first_collision(&**sys, &coarse).is_some();
                t.trajectories += 1;
                t.reference_rejects += usize::from(ref_rejects);
                t.check_rejects += usize::from(check_rejects);
                assert!(
                    check_rejects || !ref_rejects,
                    "{name}, {drive}: the check accepts a trajectory that collides: start {start:?}, plan {:?}",
                    plan.segments().map(|s| (s.control.to_vec(), s.steps)).collect::<Vec<_>>()
                );
                if check_rejects && !ref_rejects {
                    let closest = poses.iter().map(|p| reference.clearance(p, 0.01)).fold(f64::MAX, f64::min);
                    assert!(
                        closest < checker.tolerance_m() + 0.5e-3,
                        "{name}, {drive}: the check rejects a trajectory {closest} m clear: start {start:?}, plan {:?}",
                        plan.segments().map(|s| (s.control.to_vec(), s.steps)).collect::<Vec<_>>()
                    );
                    t.false_rejects += 1;
                    t.worst_false_reject_clearance = t.worst_false_reject_clearance.max(closest);
                }
            }
        }
    }
    t
}

#[test]
fn the_check_never_accepts_a_trajectory_the_dense_reference_rejects() {
    let maps = maps();
    let n = total();
    // two threads, each a share of every (map, drive) pair with its own seed
    let (a, b) = std::thread::scope(|s| {
        let h = s.spawn(|| run_share(&maps, n / 2, 1));
        let b = run_share(&maps, n - n / 2, 2);
        (h.join().unwrap(), b)
    });
    let trajectories = a.trajectories + b.trajectories;
    let reference_rejects = a.reference_rejects + b.reference_rejects;
    let false_rejects = a.false_rejects + b.false_rejects;
    let accepted_by_reference = trajectories - reference_rejects;
    eprintln!(
        "{trajectories} trajectories on {} maps: the reference rejects {reference_rejects}, the check {}; \
         false rejects {false_rejects} ({:.3}% of those the reference accepts), all within {:.2} mm of an obstacle",
        maps.len(),
        a.check_rejects + b.check_rejects,
        100.0 * false_rejects as f64 / accepted_by_reference.max(1) as f64,
        1e3 * a.worst_false_reject_clearance.max(b.worst_false_reject_clearance),
    );
    assert!(trajectories >= n);
    // hugging walls: both outcomes are common, or the test would say little
    assert!(reference_rejects > trajectories / 5 && accepted_by_reference > trajectories / 5, "{a:?} {b:?}");
}
