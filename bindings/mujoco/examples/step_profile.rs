//! Where a MuJoCo step's time goes, for tuning a robot's MJCF for planning speed.
//!
//! Run: `cargo run --release -p tread-mujoco --example step_profile -- MODEL.xml [MODEL.xml ...]`
//!
//! For each model: the robot settles for 1 s under a forward control, then drives 2 000 steps
//! through a fixed mix of controls (straight, arcs, turns in place, reversing). Printed per step:
//! the wall time, MuJoCo's own stage timers (`mjData.timer`, enabled through `mjcb_time`), the
//! contacts, the constraint rows and the solver's iterations.

#![allow(clippy::print_stdout, reason = "a command-line tool")]

use std::sync::{Arc, OnceLock};
use std::time::Instant;

use tread_mujoco::{sys, Data, Model};

static EPOCH: OnceLock<Instant> = OnceLock::new();

/// MuJoCo's timer callback: microseconds since the first call.
extern "C" fn now_us() -> f64 {
    EPOCH.get_or_init(Instant::now).elapsed().as_secs_f64() * 1e6
}

const STAGES: [(u32, &str); 10] = [
    (sys::mjTIMER_POS_KINEMATICS, "kinematics"),
    (sys::mjTIMER_POS_INERTIA, "inertia"),
    (sys::mjTIMER_POS_COLLISION, "collision"),
    (sys::mjTIMER_POS_MAKE, "make constraints"),
    (sys::mjTIMER_POS_PROJECT, "project constraints"),
    (sys::mjTIMER_VELOCITY, "velocity"),
    (sys::mjTIMER_ACTUATION, "actuation"),
    (sys::mjTIMER_ACCELERATION, "acceleration"),
    (sys::mjTIMER_CONSTRAINT, "constraint solver"),
    (sys::mjTIMER_STEP, "whole step"),
];

/// A fixed drive: (left, right) wheel-speed targets as fractions of the control range, 200
/// steps each.
const DRIVE: [(f64, f64); 10] = [
    (0.8, 0.8),
    (1.0, 0.6),
    (0.3, 1.0),
    (-0.2, 0.2),
    (0.9, 0.9),
    (0.2, -0.2),
    (0.0, 0.0),
    (-0.2, -0.2),
    (0.6, 1.0),
    (1.0, 1.0),
];

fn profile(path: &str) -> Result<(), Box<dyn std::error::Error>> {
    let model = Arc::new(Model::from_xml_file(path)?);
    let mut d = Data::new(model.clone())?;
    let nu = model.nu();
    let range = |i: usize, f: f64| {
        let (lo, hi) = model.actuator_ctrlrange(i).unwrap_or((-1.0, 1.0));
        if f >= 0.0 {
            f * hi
        } else {
            -f * lo
        }
    };
    let set = |d: &mut Data, (l, r): (f64, f64)| {
        for (i, c) in d.ctrl_mut().iter_mut().enumerate().take(nu) {
            *c = range(i, if i % 2 == 0 { l } else { r });
        }
    };
    set(&mut d, DRIVE[0]);
    let settle = (1.0 / model.timestep_secs()).round() as usize;
    for _ in 0..settle {
        d.step()?;
    }
    // SAFETY: the callback is a plain function without state besides its epoch; set before
    // the timed steps and left set (this process only profiles).
    unsafe { sys::mjcb_time = Some(now_us) };
    let before: Vec<f64> = STAGES.iter().map(|&(t, _)| timer(&mut d, t)).collect();
    let (mut ncon, mut nefc, mut iters, mut n) = (0usize, 0usize, 0usize, 0usize);
    let start = Instant::now();
    for &c in &DRIVE {
        set(&mut d, c);
        for _ in 0..200 {
            d.step()?;
            // SAFETY: reading plain counters of the data this loop owns.
            let raw = unsafe { &*d.as_mut_ptr() };
            ncon += raw.ncon as usize;
            nefc += raw.nefc as usize;
            iters += raw.solver_iter as usize;
            n += 1;
        }
    }
    let wall = start.elapsed().as_secs_f64() * 1e6 / n as f64;
    println!("{path}: {} steps of {} s", n, model.timestep_secs());
    println!("  wall time            {wall:8.2} us per step");
    for (i, &(t, name)) in STAGES.iter().enumerate() {
        println!("  {name:<20} {:8.2} us", (timer(&mut d, t) - before[i]) / n as f64);
    }
    let per = |x: usize| x as f64 / n as f64;
    println!(
        "  contacts {:.2}, constraint rows {:.2}, solver iterations {:.2} per step",
        per(ncon),
        per(nefc),
        per(iters)
    );
    println!("  end pose x {:.4} y {:.4}", d.qpos()[0], d.qpos()[1]);
    Ok(())
}

fn timer(d: &mut Data, t: u32) -> f64 {
    // SAFETY: reading a timer of the data we own.
    unsafe { (*d.as_mut_ptr()).timer[t as usize].duration }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    if paths.is_empty() {
        return Err("usage: step_profile MODEL.xml [MODEL.xml ...]".into());
    }
    for p in &paths {
        profile(p)?;
    }
    Ok(())
}
