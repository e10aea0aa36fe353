//! Planner throughput on one fixed problem (first-order drive, a 20 m x 12 m field with a wall
//! and a gap, Random expansion): iterations per second of DIRT, RRT and SST, side by side, and
//! the tree's memory per node (printed once, from `Tree::heap_bytes`). Also the nearest-neighbour
//! index (kiddo's k-d tree) against a linear scan over the same points, for a nearest and a
//! radius query at 10 k and 100 k nodes. And the optimiser's cost per round on the same
//! problem's first random-control solution (its short, finisher-moved shortcuts), with the
//! propagation steps per round and per kept shortcut printed once.
//!
//! Run: `cargo bench -p tread-plan --bench planners`.

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tread_core::Pose2;
use tread_plan::{
    Dirt, DirtParams, GoalRegion, Optimiser, OptimiserParams, Planner, Problem, RandomExpansion, Rrt, RrtParams, Sst,
    SstParams, StopCondition,
};
use tread_world::{CollisionChecker, OccupancyGrid};

const ITERS: u64 = 2000;

/// The first-order drive on a 20 m x 12 m field with a wall and a gap.
fn wall_problem() -> (tread_systems::Robot, Problem) {
    let robot = tread_systems::builtin::robot("first-order").unwrap().unwrap();
    let mut g = OccupancyGrid::free(80, 48, 0.25);
    for iy in (0..48).filter(|iy| !(32..42).contains(iy)) {
        g.set_blocked(40, iy, true);
        g.set_blocked(41, iy, true);
    }
    let checker = Arc::new(CollisionChecker::new(g, robot.system.footprint()));
    let p = Problem::new(
        robot.system.clone(),
        checker,
        Pose2::new(2.0, 3.0, 0.0),
        GoalRegion::new(17.0, 3.0, 0.5),
        [0.0, 0.0, 20.0, 12.0],
    );
    (robot, p)
}

fn planners(c: &mut Criterion) {
    let (robot, p) = wall_problem();
    let make = |name: &str| -> Box<dyn Planner> {
        let e = RandomExpansion::new(robot.hold_steps);
        match name {
            "dirt" => Box::new(Dirt::new(DirtParams::default(), e)),
            "rrt" => Box::new(Rrt::new(RrtParams::default(), e)),
            _ => Box::new(Sst::new(SstParams::default(), e)),
        }
    };
    let mut grp = c.benchmark_group(format!("planner_{ITERS}_iterations"));
    grp.sample_size(10);
    grp.throughput(Throughput::Elements(ITERS));
    for name in ["dirt", "rrt", "sst"] {
        let out = make(name).solve(&p, &StopCondition::iterations(ITERS), 1, &mut ());
        eprintln!(
            "{name}: {} nodes, {:.0} bytes per node, {} propagations",
            out.tree.len(),
            out.tree.heap_bytes() as f64 / out.tree.len() as f64,
            out.propagations
        );
        grp.bench_function(name, |b| {
            b.iter(|| make(name).solve(black_box(&p), &StopCondition::iterations(ITERS), 1, &mut ()).tree.len())
        });
    }
    grp.finish();
}

fn nearest_neighbours(c: &mut Criterion) {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for n in [10_000usize, 100_000] {
        // nodes spread over a 256 m x 256 m map, as on the city maps
        let pts: Vec<[f64; 2]> = (0..n).map(|_| [rng.random_range(0.0..256.0), rng.random_range(0.0..256.0)]).collect();
        let mut nn = tread_plan::NearestNeighbours::new();
        for (i, p) in pts.iter().enumerate() {
            nn.insert(*p, i as u32);
        }
        let queries: Vec<[f64; 2]> =
            (0..256).map(|_| [rng.random_range(0.0..256.0), rng.random_range(0.0..256.0)]).collect();
        let mut g = c.benchmark_group(format!("nearest_{n}_nodes"));
        g.throughput(Throughput::Elements(queries.len() as u64));
        g.bench_function("kd_tree_nearest", |b| {
            b.iter(|| queries.iter().map(|q| nn.nearest(black_box(*q)).unwrap().0).sum::<u32>())
        });
        g.bench_function("linear_scan_nearest", |b| {
            b.iter(|| {
                queries
                    .iter()
                    .map(|q| {
                        let d = |p: &[f64; 2]| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
                        pts.iter().enumerate().min_by(|a, b| d(a.1).total_cmp(&d(b.1))).unwrap().0 as u32
                    })
                    .sum::<u32>()
            })
        });
        let mut out = Vec::new();
        g.bench_function("kd_tree_within_4m", |b| {
            b.iter(|| {
                queries
                    .iter()
                    .map(|q| {
                        nn.within(black_box(*q), 4.0, &mut out);
                        out.len()
                    })
                    .sum::<usize>()
            })
        });
        g.finish();
    }
}

/// The optimiser on the first solution DIRT with random controls finds on the planners' problem
/// (without optimisation), from a fresh optimiser holding that solution for each batch: its
/// shortcut rounds (whole-plan tightening off), µs per round; and the tightening it starts
/// with by default (here window by window), until it ends, timed once.
fn optimiser(c: &mut Criterion) {
    let (robot, p) = wall_problem();
    let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(robot.hold_steps));
    let out = d.solve(&p, &StopCondition::iterations(20_000).or_first_solution(), 1, &mut ());
    let s = out.solution.expect("the planners' problem is solved");
    let fresh = |tighten: bool| {
        let mut params = OptimiserParams::default();
        params.tighten.enabled = tighten;
        // the first solution here is longer than a city-sized plan's cap: tightened window by
        // window, to measure what a pass costs
        params.tighten.max_plan_steps = 2_000;
        let mut o = Optimiser::new(&p, params, 1);
        assert!(o.offer(&p, &s.plan, s.cost));
        o
    };
    // what 200 shortcut rounds do, and what the tightening does, printed once
    let mut o = fresh(false);
    for _ in 0..200 {
        o.round(&p);
    }
    let st = o.stats;
    eprintln!(
        "optimiser: 200 shortcut rounds kept {}, cost {:.1} -> {:.1} s; {:.0} propagation steps per round, {:.0} per kept shortcut",
        st.improvements,
        s.cost,
        o.cost(),
        st.steps as f64 / 200.0,
        st.steps as f64 / st.improvements.max(1) as f64
    );
    // the tightening, one whole pass (tens of seconds: timed once here, not by criterion)
    let mut o = fresh(true);
    let t0 = std::time::Instant::now();
    while o.tightening() {
        o.round(&p);
    }
    let secs = t0.elapsed().as_secs_f64();
    let st = o.stats;
    eprintln!(
        "optimiser: tightening the plan window by window: {} attempts, {} kept, cost {:.1} -> {:.1} s, in {secs:.1} s; {:.0} propagation steps and {:.1} ms per attempt",
        st.tighten_attempts,
        st.tightened,
        s.cost,
        o.cost(),
        st.steps as f64 / st.tighten_attempts.max(1) as f64,
        1e3 * secs / st.tighten_attempts.max(1) as f64
    );
    let mut group = c.benchmark_group("optimiser");
    group.throughput(Throughput::Elements(50));
    group.bench_function("first_order_50_rounds", |b| {
        b.iter_batched(
            || fresh(false),
            |mut o| {
                for _ in 0..50 {
                    black_box(o.round(&p));
                }
                o
            },
            criterion::BatchSize::LargeInput,
        )
    });
    group.finish();
}

criterion_group!(benches, planners, nearest_neighbours, optimiser);
criterion_main!(benches);
