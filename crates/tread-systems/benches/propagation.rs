//! Propagation throughput of each system: one 500-step plan of 10 segments per iteration.
//! Criterion reports time per plan; steps/s = 500 / that time. The Segway runs twice: as shipped
//! and as it was before it was tuned for planning speed (`segway_rmp440le_before_tuning`, kept in
//! `tests/fixtures/dynamics/`), so the ratio of the two comes from one run.
//!
//! `propagate_500_steps_terrain` puts the Segway on the ground of each terrain scene (ridge,
//! valley, bumps: a height field, contacts with it, and the wheels' airborne rule) and on the
//! flat floor of its own file, the same 500-step plan from the same start in all four, so the
//! cost of the terrain is the ratio within one run.
//!
//! Run: `cargo bench -p tread-systems --bench propagation`.

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rand::SeedableRng;
use tread_core::{Plan, Pose2, Trajectory};
use tread_systems::load_robot;

fn propagation(c: &mut Criterion) {
    let mut g = c.benchmark_group("propagate_500_steps");
    g.throughput(Throughput::Elements(500));
    let root = format!("{}/../..", env!("CARGO_MANIFEST_DIR"));
    for file in [
        "mjcf/diff_drive_first_order.xml",
        "mjcf/diff_drive_second_order.xml",
        "mjcf/segway_rmp440le.xml",
        "tests/fixtures/dynamics/segway_rmp440le_before_tuning.xml",
    ] {
        let robot = load_robot(format!("{root}/{file}")).unwrap();
        let s = &robot.system;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut plan = Plan::new(2);
        let mut u = [0.0; 2];
        for _ in 0..10 {
            s.control_bounds().sample_into(&mut rng, &mut u);
            if file.contains("second") {
                u = [u[0] * 0.1, u[0] * 0.1]; // stay inside the track-speed bound for 5 s
            }
            plan.push(&u, 50);
        }
        let mut start = vec![0.0; s.state_dim()];
        s.rest_state(Pose2::default(), &mut start);
        let mut p = s.propagator();
        let mut t = Trajectory::default();
        p.propagate(&start, &plan, &mut t).expect("benchmark plan is valid");
        let name =
            if file.contains("before_tuning") { format!("{}_before_tuning", s.name()) } else { s.name().to_owned() };
        g.bench_function(name, |b| {
            b.iter(|| {
                p.propagate(black_box(&start), &plan, &mut t).unwrap();
                black_box(t.len())
            })
        });
    }
    g.finish();
}

/// The Segway on terrain against the flat: one plan, valid in all four worlds, found by drawing
/// plans from a fixed seed until one is.
fn terrain(c: &mut Criterion) {
    use tread_systems::builtin;
    let mut g = c.benchmark_group("propagate_500_steps_terrain");
    g.throughput(Throughput::Elements(500));
    let root = format!("{}/../..", env!("CARGO_MANIFEST_DIR"));
    let flat = load_robot(format!("{root}/mjcf/segway_rmp440le.xml")).unwrap();
    let mut worlds = vec![("flat".to_owned(), flat)];
    for name in ["ridge", "valley", "bumps"] {
        worlds.push((name.to_owned(), builtin::scene(name).expect("built in").expect("loads").0));
    }
    // the ridge scene's start, on its floor, for every world (on the flat floor too)
    let (_, ridge) = builtin::scene("ridge").expect("built in").expect("loads");
    let at = ridge.start.expect("the scene's start");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let mut t = Trajectory::default();
    let plan = (0..200)
        .map(|_| {
            let mut plan = Plan::new(2);
            let mut u = [0.0; 2];
            for _ in 0..10 {
                worlds[0].1.system.control_bounds().sample_into(&mut rng, &mut u);
                plan.push(&u, 50);
            }
            plan
        })
        .find(|plan| {
            worlds.iter().all(|(_, r)| {
                let mut start = vec![0.0; r.system.state_dim()];
                r.system.rest_state(at, &mut start);
                r.system.propagator().propagate(&start, plan, &mut t).is_ok()
            })
        })
        .expect("a plan valid on the flat and on every terrain");
    for (name, r) in &worlds {
        let s = &r.system;
        let mut start = vec![0.0; s.state_dim()];
        s.rest_state(at, &mut start);
        let mut p = s.propagator();
        g.bench_function(name.as_str(), |b| {
            b.iter(|| {
                p.propagate(black_box(&start), &plan, &mut t).unwrap();
                black_box(t.len())
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = propagation, terrain
}
criterion_main!(benches);
