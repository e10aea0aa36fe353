//! `tread`: kinodynamic motion planning for vehicles, backed by MuJoCo.
//!
//! Subcommands:
//! - `tread robots`: the built-in robots and what their MJCF says (controls, step, footprint).
//! - `tread propagate`: forward-propagate a plan for a robot, print the end state and write the
//!   trajectory as CSV and an SVG picture.
//! - `tread plan`: plan on a map with DIRT, RRT or SST; summary, JSON, PNG, rerun recording.
//! - `tread world ...`: generate city maps and cost maps, make problem sets, render fields.

/// `println!` for results: a closed pipe (`tread … | head`) ends the process quietly, any other
/// write error (a full disk) exits with a message; neither panics.
macro_rules! outln {
    ($($t:tt)*) => { $crate::emit(format_args!("{}\n", format_args!($($t)*))) };
}

/// `print!` for results, as [`outln!`].
macro_rules! out {
    ($($t:tt)*) => { $crate::emit(format_args!($($t)*)) };
}

mod bench;
mod plan;
mod progress;
mod propagate;
mod world;

use anyhow::Result;
use clap::{Parser, Subcommand};
use tread_systems::{builtin, Robot};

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

/// Writes results to stdout (see [`outln!`]).
pub(crate) fn emit(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: writing the results to stdout: {e}");
        std::process::exit(1);
    }
}

/// The process's Ctrl-C flag: the first Ctrl-C sets it (a planner stops and keeps what it found;
/// a sweep stops and keeps its finished runs), a second one ends the process at once.
pub(crate) fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, OnceLock};
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        let installed = ctrlc::set_handler(move || {
            if f.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            eprintln!("\ninterrupted: stopping and keeping what was found (Ctrl-C again to quit at once)");
        });
        if let Err(e) = installed {
            tracing::warn!("Ctrl-C will end the process without keeping results: {e}");
        }
        flag
    })
    .clone()
}

/// A built-in robot name (`first-order`, `second-order`, `segway`) or a path to an MJCF file.
pub(crate) fn resolve_robot(spec: &str) -> Result<Robot> {
    Ok(tread::load_robot(spec)?)
}

/// Whether the process was started with its standard output closed (`tread … >&-`). Rust's
/// runtime then opens `/dev/null` in its place, read-write, before `main`, so the results would
/// be lost without a word. A redirection to `/dev/null` (`> /dev/null`) opens it write-only and
/// is not refused. Read from Linux's `/proc`; elsewhere nothing is refused.
fn stdout_was_closed() -> bool {
    let Ok(target) = std::fs::read_link("/proc/self/fd/1") else { return false };
    if target != std::path::Path::new("/dev/null") {
        return false;
    }
    let Ok(info) = std::fs::read_to_string("/proc/self/fdinfo/1") else { return false };
    let flags = info.lines().find_map(|l| l.strip_prefix("flags:")).and_then(|f| u32::from_str_radix(f.trim(), 8).ok());
    // O_ACCMODE = 3, O_RDWR = 2
    flags.is_some_and(|f| f & 3 == 2)
}

fn main() -> std::process::ExitCode {
    if stdout_was_closed() {
        eprintln!("error: standard output is closed: tread writes its results there, and they would be lost");
        return std::process::ExitCode::FAILURE;
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    match run(Cli::parse().command) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // the headline first, then its causes, on one line each; no backtrace, no Debug dump
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  because: {cause}");
            }
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Robots => {
            for (name, _) in builtin::ROBOTS {
                let r = resolve_robot(name)?;
                let s = &r.system;
                outln!(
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
        Command::Bench(bench::Command::Slurm(args)) => bench::slurm(args),
        Command::Bench(bench::Command::List) => {
            bench::list();
            Ok(())
        }
    }
}
