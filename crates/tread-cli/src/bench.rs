//! `tread bench`: experiment files run in parallel, resumably and shardably, and the paper's
//! metrics as CSVs and plots. The work is the library's (`tread::experiment`, `tread::metrics`);
//! this file parses the flags, shows progress and draws the plots.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};
use tread::experiment::{self, Experiment, SweepOptions};
use tread::metrics::Report;

/// `tread bench` commands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Run an experiment file (results go to --out; finished runs are not redone).
    Run(RunArgs),
    /// Merge the results in a folder (all shards) into CSVs and plots.
    Report(ReportArgs),
    /// Lay an experiment out on a SLURM cluster: a job array (task K runs shard K/N) and a merge
    /// job that runs when every task has succeeded; writes the scripts, and submits with --submit.
    Slurm(SlurmArgs),
    /// List the built-in experiments.
    List,
}

/// `tread bench run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The experiment: a built-in name (`tread bench list`) or a TOML file.
    experiment: String,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    /// The experiment's quick variant (its `[quick]` table), for CI.
    #[arg(long)]
    quick: bool,
    /// Run only shard K of N ("K/N", K from 0): runs whose index is K modulo N.
    #[arg(long)]
    shard: Option<String>,
    /// Parallel runs (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Propagation threads of each run (default: one; the parallel runs fill the cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Do not draw the plots at the end.
    #[arg(long)]
    no_plots: bool,
    /// Override the experiment's number of seeds.
    #[arg(long)]
    seeds: Option<u64>,
    /// Override the experiment's problems per map.
    #[arg(long)]
    problems: Option<usize>,
    /// Override the time budget per run (s).
    #[arg(long)]
    time: Option<f64>,
}

/// `tread bench slurm`.
#[derive(clap::Args)]
pub struct SlurmArgs {
    /// The experiment: a built-in name (`tread bench list`) or a TOML file.
    experiment: String,
    /// Results folder, on a file system every node sees; the scripts go to its `slurm/` folder.
    #[arg(long)]
    out: PathBuf,
    /// Array tasks: the experiment's runs are split into this many shards.
    #[arg(long)]
    array: usize,
    /// SLURM partition (default: the cluster's).
    #[arg(long)]
    partition: Option<String>,
    /// Wall-time limit of each task and of the merge, HH:MM:SS or D-HH:MM:SS.
    #[arg(long)]
    time: Option<String>,
    /// CPUs per task; each task runs that many runs at a time.
    #[arg(long, default_value_t = 1)]
    cpus_per_task: usize,
    /// Propagation threads of each run (default: one).
    #[arg(long)]
    threads: Option<usize>,
    /// The experiment's quick variant (its `[quick]` table).
    #[arg(long)]
    quick: bool,
    /// Override the experiment's number of seeds.
    #[arg(long)]
    seeds: Option<u64>,
    /// Override the experiment's problems per map.
    #[arg(long)]
    problems: Option<usize>,
    /// Override the time budget per run (s).
    #[arg(long)]
    run_time: Option<f64>,
    /// The merge job draws no plots (it needs the project's venv otherwise).
    #[arg(long)]
    no_plots: bool,
    /// Submit with sbatch after writing the scripts.
    #[arg(long)]
    submit: bool,
}

/// `tread bench slurm`.
pub fn slurm(args: SlurmArgs) -> Result<()> {
    use tread::slurm::{self, SlurmOptions};
    let opts = SlurmOptions {
        quick: args.quick,
        seeds: args.seeds,
        problems: args.problems,
        time_secs: args.run_time,
        cpus_per_task: args.cpus_per_task,
        threads_per_run: args.threads,
        partition: args.partition,
        time_limit: args.time,
        plots: !args.no_plots,
        ..SlurmOptions::new(args.experiment, args.out, args.array)
    };
    let scripts = slurm::write_scripts(&opts)?;
    if args.submit {
        let jobs = slurm::submit(&scripts)?;
        outln!("submitted: array job {} ({} tasks), merge job {}", jobs.array, opts.array, jobs.merge);
        outln!("watch with: squeue -j {},{}", jobs.array, jobs.merge);
    } else {
        outln!("wrote {}, {} and {}", scripts.array.display(), scripts.merge.display(), scripts.submit.display());
        outln!("submit with: bash {}", scripts.submit.display());
    }
    Ok(())
}

/// `tread bench report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// The folder holding runs*.jsonl.
    dir: PathBuf,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard is K/N, not {s:?}"))?;
    let (k, n): (usize, usize) =
        (k.parse().with_context(|| format!("--shard {s}"))?, n.parse().with_context(|| format!("--shard {s}"))?);
    if n == 0 || k >= n {
        bail!("--shard {s}: need 0 <= K < N");
    }
    Ok((k, n))
}

/// `tread bench list`.
pub fn list() {
    for (name, text) in experiment::BUILTIN {
        match Experiment::parse(text, name) {
            Ok(e) => outln!("{name:24} {}: {}", e.name, e.description),
            Err(e) => outln!("{name:24} (malformed: {e})"),
        }
    }
}

/// `tread bench run`.
pub fn run(args: RunArgs) -> Result<()> {
    let exp = Experiment::load(&args.experiment, args.quick)?.with_overrides(
        args.seeds,
        args.problems,
        args.time,
        &format!("{} (with the command line's overrides)", args.experiment),
    )?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let reporter = std::sync::Mutex::new(crate::progress::Reporter::new(
        "sweep",
        "runs",
        0,
        "{bar:30} {pos}/{len} runs [{elapsed} elapsed, ETA {eta}] {msg}",
        false,
    )?);
    let cancel = crate::interrupt_flag();
    let opts = SweepOptions { shard, jobs: args.jobs, threads_per_run: args.threads, cancel: Some(cancel.clone()) };
    opts.validate()?;
    let on_record = |r: &tread::metrics::RunRecord, done: usize, todo: usize| {
        let message = format!(
            "last: {} p{} s{}: {}",
            r.variant,
            r.problem,
            r.seed,
            r.cost.map_or("no solution".into(), |c| format!("cost {c:.1}"))
        );
        if let Ok(mut rep) = reporter.lock() {
            rep.set(done as u64, todo as u64, Some(message));
        }
    };
    let result = experiment::run_sweep(&exp, &args.out, &opts, &on_record);
    if let Ok(mut rep) = reporter.lock() {
        rep.finish();
    }
    let summary = result.context("the sweep stopped (finished runs are kept; run again to resume)")?;
    for f in &summary.failed {
        eprintln!("failed: {f}");
    }
    if cancel.load(std::sync::atomic::Ordering::SeqCst) {
        eprintln!(
            "interrupted: {} runs finished and kept ({} before); run the same command again to resume",
            summary.done_now, summary.already_done
        );
        std::process::exit(130);
    }
    if !summary.failed.is_empty() {
        bail!(
            "{} of {} runs failed (listed above); the runs that finished ({}) are kept in {}: `tread bench \
             report {}` reports them, and running the same command again tries the failed runs again",
            summary.failed.len(),
            summary.total - summary.already_done,
            summary.done_now,
            args.out.display(),
            args.out.display()
        );
    }
    if shard.is_none() {
        report(&ReportArgs { dir: args.out.clone(), no_plots: args.no_plots })?;
    } else {
        eprintln!("shard done; merge all shards with: tread bench report {}", args.out.display());
    }
    Ok(())
}

/// `tread bench report`: metrics as in the paper, CSVs and plots.
pub fn report(args: &ReportArgs) -> Result<()> {
    let results = experiment::read_records(&args.dir)?;
    if results.is_empty() {
        bail!("{}: no runs*.jsonl results", args.dir.display());
    }
    let exp: Option<Experiment> =
        std::fs::read_to_string(args.dir.join("experiment.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    if let Some(e) = &exp {
        let missing = e.missing_runs(&results);
        if let Some(first) = missing.first() {
            eprintln!(
                "warning: {} of the experiment's {} runs have no result in {} (the first: {}); the tables \
                 cover the {} runs there are. `tread bench run` on the folder does the missing ones",
                missing.len(),
                e.runs().len(),
                args.dir.display(),
                e.describe(first),
                results.len()
            );
        }
    }
    let variants: Option<Vec<String>> = exp.as_ref().map(|e| e.variants.iter().map(|v| v.name.clone()).collect());
    let report = Report::new(&results, variants.as_deref());
    report.write(&args.dir)?;
    out!("{}", report.summary);
    if !args.no_plots {
        plots(&args.dir, exp.as_ref().map_or("experiment", |e| e.name.as_str()))?;
    }
    Ok(())
}

/// The Python of the project's venv: `TREAD_VENV`, `.venv` in the working folder, or the
/// `.venv` of the source tree a `target/<profile>/tread` binary sits in.
fn venv_python() -> Option<PathBuf> {
    let mut venvs: Vec<PathBuf> = Vec::new();
    if let Some(v) = std::env::var_os("TREAD_VENV") {
        venvs.push(v.into());
    }
    venvs.push(PathBuf::from(".venv"));
    if let Some(dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
        venvs.push(dir.join("../../.venv"));
    }
    venvs.into_iter().map(|v| v.join("bin/python")).find(|p| p.is_file())
}

/// Draws the four-panel figure with the embedded `viz/plots/bench_plots.py` in the project's venv.
fn plots(dir: &Path, title: &str) -> Result<()> {
    let Some(python) = venv_python() else {
        bail!(
            "plots need the project's venv (matplotlib): run scripts/bootstrap or set TREAD_VENV, or pass --no-plots"
        );
    };
    let script = dir.join(".bench_plots.py");
    tread::write_atomically(&script, include_str!("../../../viz/plots/bench_plots.py").as_bytes())?;
    let status = std::process::Command::new(&python)
        .arg(&script)
        .arg(dir)
        .arg("--title")
        .arg(title)
        .status()
        .with_context(|| format!("running {}", python.display()))?;
    let _ = std::fs::remove_file(&script);
    if !status.success() {
        bail!("the plot script failed ({status})");
    }
    Ok(())
}
