//! World benchmarks: pose checks per second (is the pose valid, and its exact clearance up to
//! 1 m, in one run), and preprocessing time of the medial-axis field, the Theta* cost field and
//! the optimiser's routes (three Theta* fields) on a 256² map and the same map scaled up 4x to
//! 1024².
//!
//! Uses the shared Boston map when `../shared/data/maps` is present (and says so), a generated
//! 256² city map otherwise. Run: `cargo bench -p tread-world --bench world`.

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::{Rng, SeedableRng};
use tread_core::{Footprint, Pose2};
use tread_world::{
    citygen, movingai, CollisionChecker, CostField, CostMap, FeatureTransform, MedialAxisField, MedialAxisParams,
    OccupancyGrid, RouteField, ROUTE_MARGINS_M,
};

fn map256() -> (String, OccupancyGrid) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps/Boston_0_256.map");
    match movingai::load_map(&p, 1.0) {
        Ok(g) => ("boston".into(), g),
        Err(_) => {
            eprintln!("note: {} absent; benchmarking a generated 256x256 city map", p.display());
            let params = citygen::CityParams { width: 256, height: 256, ..citygen::CityParams::default() };
            ("city".into(), citygen::generate(&params, 1, 1.0))
        }
    }
}

fn roomy_cell(g: &OccupancyGrid) -> (f64, f64) {
    let ft = FeatureTransform::of_obstacles(g);
    let f = *g.frame();
    let i = (0..f.len()).filter(|&i| ft.distance_cells(i) >= 3.0).min_by_key(|&i| {
        let (x, y) = f.coords(i);
        (x as i64 - f.width as i64 / 2).abs() + (y as i64 - f.height as i64 / 2).abs()
    });
    let (x, y) = f.coords(i.expect("a roomy cell"));
    f.center(x, y)
}

fn collision(c: &mut Criterion) {
    let (name, g) = map256();
    let (w, h) = g.frame().extent_m();
    let checker = CollisionChecker::new(g, &Footprint::rectangle(0.45, 0.3));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let poses: Vec<Pose2> = (0..4096)
        .map(|_| Pose2::new(rng.random_range(0.0..w), rng.random_range(0.0..h), rng.random_range(-3.2..3.2)))
        .collect();
    let mut grp = c.benchmark_group(format!("collision_checks_{name}"));
    grp.throughput(Throughput::Elements(poses.len() as u64));
    grp.bench_function("valid", |b| b.iter(|| poses.iter().filter(|p| checker.collides(black_box(p))).count()));
    grp.bench_function("exact_clearance", |b| {
        b.iter(|| poses.iter().map(|p| checker.pose_clearance(black_box(p), 1.0)).sum::<f64>())
    });
    grp.finish();
}

fn preprocessing(c: &mut Criterion) {
    let (name, g256) = map256();
    let mut grp = c.benchmark_group(format!("preprocessing_{name}"));
    grp.sample_size(10);
    for (side, g) in [(256usize, g256.clone()), (1024, g256.upscaled(4))] {
        let goal = roomy_cell(&g);
        grp.bench_with_input(BenchmarkId::new("medial_axis_field", side), &g, |b, g| {
            b.iter(|| MedialAxisField::new(black_box(g), goal, MedialAxisParams::default()).unwrap().reachable_cells())
        });
        // the optimiser's routes: one Theta* field per margin, for the second order's 0.3 m
        let ft = FeatureTransform::of_obstacles(&g);
        grp.bench_with_input(BenchmarkId::new("route_field", side), &g, |b, g| {
            b.iter(|| RouteField::new(black_box(g), &ft, 0.3, goal, &ROUTE_MARGINS_M, |_| 1.0).unwrap().heap_bytes())
        });
        let f = *g.frame();
        let cost = CostMap::generate(f.width, f.height, f.resolution_m, 18, 0.97, 1);
        let cgoal = f.center(f.width / 2, f.height / 2);
        grp.bench_with_input(BenchmarkId::new("theta_star_cost_field", side), &cost, |b, m| {
            b.iter(|| CostField::on_cost_map(black_box(m), cgoal, tread_world::DEFAULT_K).unwrap().h(1.0, 1.0))
        });
    }
    grp.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(std::time::Duration::from_secs(4));
    targets = collision, preprocessing
}
criterion_main!(benches);
