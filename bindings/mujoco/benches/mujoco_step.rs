//! MuJoCo stepping through the Rust wrapper vs the same loop in plain C, and the cost of a state
//! snapshot restore vs `mj_copyData`, with the Segway's sized arena and with MuJoCo's default one.
//!
//! Run: `cargo bench -p tread-mujoco --bench mujoco_step`. The figure of merit is the ratio of the
//! `wrapper` and `plain_c` times in the same run (target: wrapper >= 0.95 x the speed of C).

#![allow(missing_docs, reason = "criterion_group! generates undocumented functions")]

use std::hint::black_box;
use std::sync::Arc;

use criterion::{criterion_group, criterion_main, Criterion};
use tread_mujoco::{sys, Data, Model};

const STEPS: usize = 200;
const CTRL: [f64; 2] = [3.0, 5.0];

fn segway_xml() -> String {
    let path = format!("{}/../../mjcf/segway_rmp440le.xml", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).expect("segway model")
}

fn settled(model: &Arc<Model>) -> (Data, Vec<f64>) {
    let mut d = Data::new(model.clone()).unwrap();
    d.ctrl_mut().copy_from_slice(&CTRL);
    for _ in 0..100 {
        d.step().unwrap();
    }
    let mut snap = vec![0.0; d.state_layout().len()];
    d.save_state(&mut snap).unwrap();
    (d, snap)
}

fn step_loop(c: &mut Criterion) {
    let model = Arc::new(Model::from_xml_str(&segway_xml()).unwrap());
    let (mut d, snap) = settled(&model);
    let mut g = c.benchmark_group(format!("segway_{STEPS}_steps"));
    g.bench_function("wrapper", |b| {
        b.iter(|| {
            d.restore_state(&snap).unwrap();
            d.ctrl_mut().copy_from_slice(&CTRL);
            for _ in 0..STEPS {
                d.step().unwrap();
            }
            black_box(d.qpos()[0])
        })
    });
    g.bench_function("plain_c", |b| {
        b.iter(|| {
            d.restore_state(&snap).unwrap();
            // SAFETY: model and data belong together; the Segway raises no MuJoCo error here
            // (the wrapper loop above ran the same steps guarded).
            unsafe { sys::tread_c_step_loop(model.as_ptr(), d.as_mut_ptr(), CTRL.as_ptr(), STEPS as i32) };
            black_box(d.qpos()[0])
        })
    });
    g.finish();
}

fn snapshots(c: &mut Criterion) {
    let xml = segway_xml();
    let default_arena = xml.lines().filter(|l| !l.trim_start().starts_with("<size")).collect::<Vec<_>>().join("\n");
    for (name, text) in [("sized_arena", xml.as_str()), ("default_arena", default_arena.as_str())] {
        let model = Arc::new(Model::from_xml_str(text).unwrap());
        let (src, snap) = settled(&model);
        let mut dst = Data::new(model.clone()).unwrap();
        let mut g = c.benchmark_group(format!("restore_{name}_nstack_{}", model.nstack()));
        g.bench_function("snapshot_restore", |b| b.iter(|| dst.restore_state(black_box(&snap)).unwrap()));
        let mut out = snap.clone();
        g.bench_function("snapshot_save", |b| b.iter(|| src.save_state(black_box(&mut out)).unwrap()));
        g.bench_function("mj_copyData", |b| b.iter(|| dst.copy_from(black_box(&src))));
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).measurement_time(std::time::Duration::from_secs(3));
    targets = step_loop, snapshots
}
criterion_main!(benches);
