//! Policy inference and the learned expansion, side by side in one run:
//! - one query, a batched Blossom of 5 queries, 40 and 160 queries (a round's Blossoms) in one
//!   call, and 5 single queries one after the other
//!   (the shipped first-order SAC policy, one ONNX Runtime thread);
//! - the SLC's Blossom of 5 queries, batched, for each built-in robot: the shipped lookup SLC
//!   (`slc.card.json`) against the paper's MSE regression (`slc_mse.card.json`) beside it;
//! - DIRT iterations per second with the RLC, SLC and Random expansions on one problem
//!   (first-order drive, a generated 64 x 64 m city at 0.5 m cells, medial-axis field), and with
//!   the RLC in rounds of 32 (its inference batched across a round's nodes), on one thread;
//! - the optimiser's pursuit: the RLC driving the whole of a first solution's path again
//!   (`Expansion::drive_along`, lookahead 0.5, the world checked as it goes) for each built-in
//!   robot, in a generated 64 x 64 m city at 0.5 m cells.
//!
//! Run: `cargo bench -p tread-policy --bench inference`.

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tread_core::Trajectory;
use tread_plan::{
    Dirt, DirtParams, Expansion, ExpansionContext, GoalRegion, Planner, Problem, Proposal, RandomExpansion,
    StopCondition, Track, Workers,
};
use tread_policy::{shipped, ExpansionConfig, LearnedExpansion};
use tread_world::{citygen, CollisionChecker, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, ProblemSet};

fn inference(c: &mut Criterion) {
    let model = shipped::policy("first-order", "sac").unwrap().unwrap();
    let mut policy = model.session().unwrap();
    let n = model.card().onnx.input_dim;
    let one: Vec<f32> = (0..n).map(|i| 0.1 * i as f32).collect();
    let five: Vec<f32> = (0..5 * n).map(|i| 0.05 * i as f32 - 0.3).collect();
    let mut g = c.benchmark_group("inference");
    g.bench_function("single", |b| b.iter(|| policy.run(black_box(&one), 1).unwrap()[0]));
    g.bench_function("blossom_5_batched", |b| b.iter(|| policy.run(black_box(&five), 5).unwrap()[0]));
    // a round's Blossoms in one call (8 and 32 nodes of 5 plans): the cost per row against 5
    for rows in [40usize, 160] {
        let many: Vec<f32> = (0..rows * n).map(|i| 0.05 * (i % (5 * n)) as f32 - 0.3).collect();
        g.bench_function(format!("batched_{rows}"), |b| b.iter(|| policy.run(black_box(&many), rows).unwrap()[0]));
    }
    g.bench_function("blossom_5_one_by_one", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for r in 0..5 {
                s += policy.run(black_box(&five[r * n..(r + 1) * n]), 1).unwrap()[0];
            }
            s
        })
    });
    g.finish();
    // the same 40-row call on one thread, and on two threads at once with a session each (a
    // round's groups on the planner's threads): the time of 200 calls per thread
    let mut g = c.benchmark_group("inference_threads");
    let rows = 40;
    let many: Vec<f32> = (0..rows * n).map(|i| 0.05 * (i % (5 * n)) as f32 - 0.3).collect();
    for threads in [1usize, 2] {
        let mut sessions: Vec<_> = (0..threads).map(|_| model.session().unwrap()).collect();
        g.bench_function(format!("batched_{rows}_x200_on_{threads}"), |b| {
            b.iter(|| {
                std::thread::scope(|s| {
                    for p in sessions.iter_mut() {
                        let many = &many;
                        s.spawn(move || (0..200).map(|_| p.run(black_box(many), rows).unwrap()[0]).sum::<f32>());
                    }
                })
            })
        });
    }
    g.finish();
}

fn slc_inference(c: &mut Criterion) {
    let mut g = c.benchmark_group("slc_blossom_5_batched");
    for (robot, folder) in [
        ("first-order", "diff_drive_first_order"),
        ("second-order", "diff_drive_second_order"),
        ("segway", "segway_rmp440le"),
    ] {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../training/policies").join(folder);
        for stem in ["slc", "slc_mse"] {
            let model = tread_policy::PolicyModel::load(&root.join(format!("{stem}.card.json"))).unwrap();
            let mut policy = model.session().unwrap();
            let n = model.card().onnx.input_dim;
            let five: Vec<f32> = (0..5 * n).map(|i| ((i * 37 % 101) as f32 / 50.0) - 1.0).collect();
            g.bench_function(format!("{robot}/{stem}"), |b| b.iter(|| policy.run(black_box(&five), 5).unwrap()[0]));
        }
    }
    g.finish();
}

const ITERS: u64 = 1000;

/// The benches' city problem for `robot`: a generated 64 x 64 m city at 0.5 m, its medial-axis
/// field as heuristic and local goals.
fn city_problem(robot: &tread_systems::Robot) -> Problem {
    let params = citygen::CityParams { width: 128, height: 128, ..citygen::CityParams::default() };
    let grid = citygen::generate(&params, 3, 0.5);
    let checker = Arc::new(CollisionChecker::new(grid, robot.system.footprint()));
    let clearance = robot.system.footprint().inscribed_radius();
    let set = ProblemSet::generate(&checker, "bench", 1, 40.0, clearance, 3).unwrap();
    let q = &set.problems[0];
    let goal = GoalRegion::new(q.goal.x, q.goal.y, robot.goal_radius_m);
    let mut p = Problem::new(robot.system.clone(), checker.clone(), q.start, goal, [0.0, 0.0, 64.0, 64.0]);
    let mparams = MedialAxisParams { clearance_m: clearance, ..MedialAxisParams::default() };
    let field = Arc::new(
        MedialAxisField::with_clearance(checker.grid(), checker.clearance(), (q.goal.x, q.goal.y), mparams).unwrap(),
    );
    p.heuristic = Arc::new(MedialAxisCostToGo { field: field.clone(), v_max_mps: robot.system.max_speed_mps() });
    p.local_goals = Some(field);
    p
}

fn pursuit(c: &mut Criterion) {
    let mut g = c.benchmark_group("pursuit");
    g.sample_size(10);
    for name in ["first-order", "second-order", "segway"] {
        let robot = tread_systems::builtin::robot(name).unwrap().unwrap();
        let p = city_problem(&robot);
        let rlc = shipped::policy(name, "sac").unwrap().unwrap();
        let exp = || LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&rlc), None).unwrap();
        let out = Dirt::new(DirtParams::default(), exp()).solve(
            &p,
            &StopCondition::iterations(20_000).or_first_solution(),
            1,
            &mut (),
        );
        let solution = out.solution.expect("a first solution");
        let mut traj = Trajectory::default();
        robot.system.propagator().propagate(&p.start, &solution.plan, &mut traj).unwrap();
        let mut track = Track::default();
        for s in traj.states() {
            let q = robot.system.pose(s);
            track.push([q.x, q.y]);
        }
        track.push([p.goal.x, p.goal.y]);
        let workers = Workers::inline(&*robot.system);
        let ctx = ExpansionContext {
            problem: &p,
            pose: robot.system.pose(&p.start),
            first_expansion: false,
            workers: &workers,
        };
        let mut e = exp();
        let mut drive = Proposal::default();
        let max = (traj.len() * 2) as u32;
        assert!(e.drive_along(&ctx, &p.start, &track, tread_plan::TrackAim::carrot(0.5), max, &mut drive));
        let steps = drive.plan.total_steps();
        eprintln!(
            "pursuit {name}: the first solution's {} steps ({:.1} m) driven again in {steps} (in the goal: {})",
            traj.len() - 1,
            track.length_m(),
            p.goal.contains(&robot.system.pose(drive.traj.last().unwrap()))
        );
        g.throughput(Throughput::Elements(steps));
        g.bench_function(name, |b| {
            b.iter(|| {
                e.drive_along(&ctx, black_box(&p.start), &track, tread_plan::TrackAim::carrot(0.5), max, &mut drive);
                drive.plan.total_steps()
            })
        });
    }
    g.finish();
}

fn dirt(c: &mut Criterion) {
    let robot = tread_systems::builtin::robot("first-order").unwrap().unwrap();
    let p = city_problem(&robot);
    let rlc = shipped::policy("first-order", "sac").unwrap().unwrap();
    let slc = shipped::policy("first-order", "slc").unwrap().unwrap();
    let make = |name: &str| -> Dirt<Box<dyn Expansion>> {
        let e: Box<dyn Expansion> = match name {
            "rlc" | "rlc_round_32" => {
                Box::new(LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&rlc), None).unwrap())
            }
            "slc" => Box::new(LearnedExpansion::new(&robot, ExpansionConfig::SLC, None, Some(&slc)).unwrap()),
            _ => Box::new(RandomExpansion::new(robot.hold_steps)),
        };
        // rounds of 32 from the start (the run's default waits for the first solution)
        let params = if name == "rlc_round_32" {
            DirtParams { round: 32, round_start: 0, ..DirtParams::default() }
        } else {
            DirtParams::default()
        };
        Dirt::new(params, e)
    };
    let mut g = c.benchmark_group(format!("dirt_{ITERS}_iterations"));
    g.sample_size(10);
    g.throughput(Throughput::Elements(ITERS));
    for name in ["random", "slc", "rlc", "rlc_round_32"] {
        let out = make(name).solve(&p, &StopCondition::iterations(ITERS), 1, &mut ());
        eprintln!(
            "{name}: {} nodes, best cost {:?}, {} propagations",
            out.tree.len(),
            out.solution.as_ref().map(|s| s.cost),
            out.propagations
        );
        g.bench_function(name, |b| {
            b.iter(|| make(name).solve(black_box(&p), &StopCondition::iterations(ITERS), 1, &mut ()).tree.len())
        });
    }
    g.finish();
}

criterion_group!(benches, inference, slc_inference, dirt, pursuit);
criterion_main!(benches);
