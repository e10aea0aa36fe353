//! `tread`: kinodynamic motion planning for vehicles, backed by MuJoCo.
//!
//! Subcommands:
//! - `tread robots`: the built-in robots and what their MJCF says (controls, step, footprint).
//! - `tread propagate`: forward-propagate a plan for a robot, print the end state and write the
//!   trajectory as CSV and an SVG picture.
//! - `tread plan`: plan on a map with DIRT, RRT or SST; summary, JSON, PNG, rerun recording.
//! - `tread world ...`: generate city maps and cost maps, make problem sets, render fields.

mod bench;
mod plan;
mod propagate;
mod world;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use tread_systems::{builtin, load_robot, Robot};

#[derive(Parser)]
#[command(name = "tread", version, about = "Kinodynamic motion planning for vehicles, backed by MuJoCo")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the built-in robots with their control bounds, step and footprint.
    Robots,
    /// Propagate a plan of piecewise-constant controls and save the trajectory.
    Propagate(propagate::Args),
    /// Plan on a map: DIRT, RRT or SST, with a summary, JSON, a PNG and a rerun recording.
    Plan(Box<plan::Args>),
    /// Experiments: run an experiment file (parallel, resumable, shardable) and report the
    /// paper's metrics as CSVs and plots.
    #[command(subcommand)]
    Bench(bench::Command),
    /// Maps, cost maps, problem sets and local-goal fields: generate, render, inspect.
    #[command(subcommand)]
    World(world::Command),
}

/// A built-in robot name (`first-order`, `second-order`, `segway`) or a path to an MJCF file.
pub(crate) fn resolve_robot(spec: &str) -> Result<Robot> {
    match builtin::robot(spec) {
        Some(r) => r.with_context(|| format!("built-in robot {spec}")),
        None => load_robot(spec).with_context(|| {
            let names: Vec<_> = builtin::ROBOTS.iter().map(|(n, _)| *n).collect();
            format!("robot {spec:?} is neither a built-in ({}) nor a loadable MJCF file", names.join(", "))
        }),
    }
}

fn main() -> Result<()> {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match Cli::parse().command {
        Command::Robots => {
            for (name, _) in builtin::ROBOTS {
                let r = resolve_robot(name)?;
                let s = &r.system;
                println!(
                    "{name:13} {:24} state {} controls [{:?} .. {:?}] step {} s, max speed {:.3} m/s, footprint {:.3} m² (radius {:.3} m)",
                    s.name(),
                    s.state_dim(),
                    s.control_bounds().lo(),
                    s.control_bounds().hi(),
                    s.step_secs(),
                    s.max_speed_mps(),
                    s.footprint().area(),
                    s.footprint().bounding_radius()
                );
            }
            Ok(())
        }
        Command::Propagate(args) => propagate::run(args),
        Command::World(cmd) => world::run(cmd),
        Command::Plan(args) => plan::run(*args),
        Command::Bench(bench::Command::Run(args)) => bench::run(args),
        Command::Bench(bench::Command::Report(args)) => bench::report(&args),
    }
}
