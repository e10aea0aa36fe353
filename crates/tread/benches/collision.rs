//! Trajectory checks per second on city maps at 0.5 m per cell: the exact continuous check
//! (conservative advancement, no margin) against the check it replaced, side by side in one run.
//!
//! The replaced check is kept here, and only here, as the baseline: it tested poses interpolated
//! so that no footprint point moved more than a quarter cell between them, each with the
//! footprint inflated by half that gap (through the same clearance field, then parry2d). The
//! trajectories are what DIRT's random expansion proposes: the first-order drive from valid
//! poses, one random control held 1 to 50 steps. Uses the shared Boston map when it is present
//! (and says so when it is not) and a generated city always.
//!
//! Run: `cargo bench -p tread --bench collision`. It prints, per map, how many of the
//! trajectories each check accepts, then criterion's throughput.

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use rand::{Rng, SeedableRng};
use tread::core::{wrap_angle, Plan, Pose2, System, Trajectory};
use tread::world::{citygen, movingai, CollisionChecker, OccupancyGrid};

/// The check tread used before exact continuous collision, for comparison.
struct Interpolating<'a> {
    checker: &'a CollisionChecker,
    polygon: ConvexPolygon,
    cell: Cuboid,
    r_out: f64,
    r_in: f64,
    gap: f64,
}

impl<'a> Interpolating<'a> {
    fn new(checker: &'a CollisionChecker, sys: &dyn System) -> Self {
        let fp = sys.footprint();
        let res = checker.grid().frame().resolution_m;
        let pts = fp.vertices().iter().map(|v| Vector::new(v[0], v[1])).collect();
        Interpolating {
            checker,
            polygon: ConvexPolygon::from_convex_polyline(pts).unwrap(),
            cell: Cuboid::new(Vector::new(0.5 * res, 0.5 * res)),
            r_out: fp.bounding_radius(),
            r_in: fp.inscribed_radius(),
            gap: 0.25 * res,
        }
    }

    fn collides(&self, pose: &Pose2, margin: f64) -> bool {
        let f = self.checker.grid().frame();
        let Some((ix, iy)) = f.cell_of(pose.x, pose.y) else { return true };
        let res = f.resolution_m;
        let d = self.checker.clearance().distance_cells(f.index(ix, iy)) * res;
        let slack = res * std::f64::consts::FRAC_1_SQRT_2;
        if d - 2.0 * slack > self.r_out + margin + 1e-9 {
            return false;
        }
        if d + slack < self.r_in + margin - 1e-9 {
            return true;
        }
        let (s, c) = pose.theta.sin_cos();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in self.polygon.points() {
            let (wx, wy) = (pose.x + c * p.x - s * p.y, pose.y + s * p.x + c * p.y);
            (x0, y0, x1, y1) = (x0.min(wx), y0.min(wy), x1.max(wx), y1.max(wy));
        }
        let (w_m, h_m) = f.extent_m();
        if x0 < margin || y0 < margin || x1 > w_m - margin || y1 > h_m - margin {
            return true;
        }
        let robot = Pose::new(Vector::new(pose.x, pose.y), pose.theta);
        let to_cell = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n - 1);
        for iy in to_cell(y0 - margin, f.height)..=to_cell(y1 + margin, f.height) {
            for ix in to_cell(x0 - margin, f.width)..=to_cell(x1 + margin, f.width) {
                if self.checker.grid().is_blocked(ix, iy) {
                    let (cx, cy) = f.center(ix, iy);
                    let d = parry2d_f64::query::distance(&robot, &self.polygon, &Pose::translation(cx, cy), &self.cell)
                        .map(|r| r.distance)
                        .unwrap_or(0.0);
                    if d <= margin {
                        return true;
                    }
                }
            }
        }
        false
    }

    fn first_collision(&self, sys: &dyn System, traj: &Trajectory) -> Option<usize> {
        let margin = 0.5 * self.gap;
        let mut prev: Option<Pose2> = None;
        for (i, s) in traj.states().enumerate() {
            let p = sys.pose(s);
            if let Some(q) = prev {
                let dth = wrap_angle(p.theta - q.theta);
                let n = ((q.distance(&p) + dth.abs() * self.r_out) / self.gap).ceil() as usize;
                for k in 1..n {
                    let t = k as f64 / n as f64;
                    let mid = Pose2::new(q.x + t * (p.x - q.x), q.y + t * (p.y - q.y), q.theta + t * dth);
                    if self.collides(&mid, margin) {
                        return Some(i);
                    }
                }
            }
            if self.collides(&p, margin) {
                return Some(i);
            }
            prev = Some(p);
        }
        None
    }
}

fn maps() -> Vec<(String, OccupancyGrid)> {
    let mut maps = Vec::new();
    let boston = tread::experiment::shared_maps_dir().join("Boston_0_256.map");
    match movingai::load_map(&boston, 0.5) {
        Ok(g) => maps.push(("boston".to_owned(), g)),
        Err(_) => eprintln!("note: {} is absent; benchmarking generated cities only", boston.display()),
    }
    let params = citygen::CityParams { width: 256, height: 256, ..Default::default() };
    maps.push(("city".to_owned(), citygen::generate(&params, 1, 0.5)));
    maps
}

/// DIRT's random proposals: a control held 1 to 50 steps from a valid pose.
fn trajectories(checker: &CollisionChecker, sys: &dyn System, n: usize) -> Vec<Trajectory> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let (w, h) = checker.grid().frame().extent_m();
    let u = sys.control_bounds();
    let mut prop = sys.propagator();
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let pose = Pose2::new(rng.random_range(0.0..w), rng.random_range(0.0..h), rng.random_range(-3.2..3.2));
        if checker.collides(&pose) {
            continue;
        }
        let mut start = vec![0.0; sys.state_dim()];
        sys.rest_state(pose, &mut start);
        let mut plan = Plan::new(2);
        let c: Vec<f64> = (0..2).map(|i| rng.random_range(u.lo()[i]..=u.hi()[i])).collect();
        plan.push(&c, rng.random_range(1..=50));
        let mut t = Trajectory::default();
        prop.propagate(&start, &plan, &mut t).unwrap();
        out.push(t);
    }
    out
}

/// Of the poses the problem generator draws (uniform in cells with room for the footprint to
/// turn, any heading), how many each check accepts, on every shared map at 0.5 m per cell.
fn count_generator_poses(sys: &dyn System) {
    let dir = tread::experiment::shared_maps_dir();
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("note: {} is absent; no pose counts on the shared maps", dir.display());
        return;
    };
    let mut files: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "map"))
        .collect();
    files.sort();
    let (mut all, mut all_old, mut all_new) = (0, 0, 0);
    for path in files {
        let grid = movingai::load_map(&path, 0.5).unwrap();
        let exact = CollisionChecker::new(grid, sys.footprint());
        let old = Interpolating::new(&exact, sys);
        let f = *exact.grid().frame();
        let room = sys.footprint().bounding_radius();
        let roomy: Vec<usize> =
            (0..f.len()).filter(|&i| exact.clearance().distance_cells(i) * f.resolution_m >= room).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let n = 20_000;
        let (mut ok_old, mut ok_new) = (0, 0);
        for _ in 0..n {
            let (ix, iy) = f.coords(roomy[rng.random_range(0..roomy.len())]);
            let p = Pose2::new(
                (ix as f64 + rng.random_range(0.0..1.0)) * f.resolution_m,
                (iy as f64 + rng.random_range(0.0..1.0)) * f.resolution_m,
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            );
            ok_old += usize::from(!old.collides(&p, 0.5 * old.gap));
            ok_new += usize::from(!exact.collides(&p));
        }
        eprintln!(
            "{}: of {n} generator poses the interpolating check accepts {ok_old} ({:.1}%), the exact one {ok_new} ({:.1}%)",
            path.file_stem().unwrap().to_string_lossy(),
            100.0 * ok_old as f64 / n as f64,
            100.0 * ok_new as f64 / n as f64
        );
        (all, all_old, all_new) = (all + n, all_old + ok_old, all_new + ok_new);
    }
    if all > 0 {
        // a problem needs two accepted poses
        let (po, pn) = (all_old as f64 / all as f64, all_new as f64 / all as f64);
        eprintln!(
            "all maps: poses accepted {:.1}% vs {:.1}%; start-goal pairs accepted {:.1}% vs {:.1}% (x {:.3})",
            100.0 * po,
            100.0 * pn,
            100.0 * po * po,
            100.0 * pn * pn,
            (pn * pn) / (po * po)
        );
    }
}

fn trajectory_checks(c: &mut Criterion) {
    let robot = tread::systems::builtin::robot("first-order").unwrap().unwrap();
    let sys = &*robot.system;
    count_generator_poses(sys);
    for (name, grid) in maps() {
        let exact = CollisionChecker::new(grid, sys.footprint());
        let old = Interpolating::new(&exact, sys);
        let trajs = trajectories(&exact, sys, 2000);
        let valid_exact = trajs.iter().filter(|t| exact.first_collision(sys, t).is_none()).count();
        let valid_old = trajs.iter().filter(|t| old.first_collision(sys, t).is_none()).count();
        eprintln!(
            "{name}: of {} trajectories the exact check accepts {valid_exact}, the interpolating one {valid_old}",
            trajs.len()
        );
        let mut grp = c.benchmark_group(format!("trajectory_checks_{name}"));
        grp.throughput(Throughput::Elements(trajs.len() as u64));
        grp.bench_function("exact_continuous", |b| {
            b.iter(|| trajs.iter().filter(|t| exact.first_collision(sys, black_box(t)).is_none()).count())
        });
        grp.bench_function("interpolated_with_margin", |b| {
            b.iter(|| trajs.iter().filter(|t| old.first_collision(sys, black_box(t)).is_none()).count())
        });
        grp.finish();
    }
}

criterion_group!(benches, trajectory_checks);
criterion_main!(benches);
