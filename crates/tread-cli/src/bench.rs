//! `tread bench`: experiment files (robots × maps × problems × seeds × planner variants, with
//! time and iteration budgets), run in parallel, resumable and shardable, and the paper's metrics.
//!
//! A run's result is one JSON line in `<out>/runs.jsonl` (`runs.shard-K-of-N.jsonl` for a shard),
//! written as soon as it finishes: an interrupted sweep resumes where it stopped, and the shards of
//! a job array merge by reading every `runs*.jsonl` in the folder (`tread bench report`).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use anyhow::{bail, Context, Result};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::plan::{self, Prepared};

/// `tread bench` commands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Run an experiment file (results go to --out; finished runs are not redone).
    Run(RunArgs),
    /// Merge the results in a folder (all shards) into CSVs and plots.
    Report(ReportArgs),
}

/// `tread bench run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// The experiment file (TOML).
    experiment: PathBuf,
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

/// `tread bench report`.
#[derive(clap::Args)]
pub struct ReportArgs {
    /// The folder holding runs*.jsonl.
    dir: PathBuf,
    /// Do not draw the plots.
    #[arg(long)]
    no_plots: bool,
}

/// `tread plan`'s flags, parsed from a run's generated argument list.
#[derive(Parser)]
struct PlanCli {
    #[command(flatten)]
    args: plan::Args,
}

/// A planner variant of an experiment.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Label in tables and plots.
    pub name: String,
    /// `random`, `rlc` or `slc`.
    #[serde(default = "random")]
    pub expansion: String,
    /// Ablations (see `tread plan --help`).
    pub first_goal: Option<String>,
    /// First plan's controller.
    pub first: Option<String>,
    /// Later plans' controller.
    pub later: Option<String>,
    /// Blossom number (default: the experiment's).
    pub blossom: Option<usize>,
}

fn random() -> String {
    "random".to_owned()
}
fn dirt() -> String {
    "dirt".to_owned()
}
fn one() -> f64 {
    1.0
}
fn five() -> usize {
    5
}
fn seed_one() -> u64 {
    1
}

/// Overrides for the quick variant.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Quick {
    /// Seeds.
    pub seeds: Option<u64>,
    /// Problems per map.
    pub problems: Option<usize>,
    /// Iteration budget.
    pub iterations: Option<u64>,
    /// Time budget (s).
    pub time_secs: Option<f64>,
    /// Maps.
    pub maps: Option<Vec<String>>,
}

/// An experiment file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name.
    pub name: String,
    /// What it reproduces.
    #[serde(default)]
    pub description: String,
    /// Robot (built-in name or MJCF file).
    pub robot: String,
    /// Planner (dirt, rrt, sst).
    #[serde(default = "dirt")]
    pub planner: String,
    /// Blossom number.
    #[serde(default = "five")]
    pub blossom: usize,
    /// Seeds per problem (1..=seeds).
    pub seeds: u64,
    /// Problems per map (generated with `problem_seed`).
    pub problems: usize,
    /// Seed of the generated problem sets.
    #[serde(default = "seed_one")]
    pub problem_seed: u64,
    /// Iteration budget per run.
    pub iterations: Option<u64>,
    /// Time budget per run (s).
    pub time_secs: Option<f64>,
    /// Metres per cell.
    #[serde(default = "one")]
    pub resolution: f64,
    /// Maps: `shared:FILE` (in the shared Moving AI folder), `city:SEED:SIZE`, a `.map` file,
    /// `terrain:SEED` or `costmap:FILE` (cost maps), `scene:NAME` (a MuJoCo scene; its own
    /// start and goal are problem 0, so use `problems = 1`).
    pub maps: Vec<String>,
    /// Used instead of `maps` when a `shared:` map is absent.
    #[serde(default)]
    pub fallback_maps: Vec<String>,
    /// Planner variants.
    #[serde(rename = "variant")]
    pub variants: Vec<Variant>,
    /// The quick variant's overrides.
    #[serde(default)]
    pub quick: Quick,
}

/// The folder of the shared Moving AI maps: `TREAD_SHARED_MAPS`, else `../shared/data/maps` next
/// to the source tree.
pub fn shared_maps_dir() -> PathBuf {
    std::env::var_os("TREAD_SHARED_MAPS")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps"))
}

impl Experiment {
    /// Reads an experiment file, applying its quick variant if asked.
    pub fn load(path: &Path, quick: bool) -> Result<Experiment> {
        let text = std::fs::read_to_string(path).with_context(|| format!("{}", path.display()))?;
        let mut e: Experiment =
            toml::from_str(&text).with_context(|| format!("{}: not an experiment file", path.display()))?;
        if quick {
            let q = e.quick.clone();
            e.seeds = q.seeds.unwrap_or(e.seeds);
            e.problems = q.problems.unwrap_or(e.problems);
            if q.iterations.is_some() || q.time_secs.is_some() {
                e.iterations = q.iterations;
                e.time_secs = q.time_secs;
            }
            if let Some(m) = q.maps {
                e.maps = m;
            }
            e.name = format!("{} (quick)", e.name);
        }
        if e.iterations.is_none() && e.time_secs.is_none() {
            bail!("{}: give iterations or time_secs (or both)", path.display());
        }
        if e.variants.is_empty() {
            bail!("{}: no [[variant]]", path.display());
        }
        let shared = shared_maps_dir();
        let missing: Vec<&String> =
            e.maps.iter().filter(|m| m.strip_prefix("shared:").is_some_and(|f| !shared.join(f).is_file())).collect();
        if !missing.is_empty() {
            if e.fallback_maps.is_empty() {
                bail!("{}: shared maps {missing:?} are absent from {}", path.display(), shared.display());
            }
            tracing::warn!(
                "shared maps absent from {}; using the fallback maps {:?}",
                shared.display(),
                e.fallback_maps
            );
            e.maps = e.fallback_maps.clone();
        }
        Ok(e)
    }

    fn map_args(&self, map: &str) -> Vec<String> {
        // a relative file is looked up from the working folder, then from the source tree's root
        let file = |f: &str| {
            let p = Path::new(f);
            if p.is_relative() && !p.exists() {
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p).display().to_string()
            } else {
                f.to_owned()
            }
        };
        if let Some(f) = map.strip_prefix("shared:") {
            vec!["--map".into(), shared_maps_dir().join(f).display().to_string()]
        } else if map.starts_with("terrain:") {
            vec!["--costmap".into(), map.to_owned()]
        } else if let Some(f) = map.strip_prefix("costmap:") {
            vec!["--costmap".into(), file(f)]
        } else if let Some(sc) = map.strip_prefix("scene:") {
            vec!["--scene".into(), sc.to_owned()]
        } else if map.starts_with("city:") {
            vec!["--map".into(), map.to_owned()]
        } else {
            vec!["--map".into(), file(map)]
        }
    }

    /// The `tread plan` arguments of one run.
    fn plan_args(&self, run: &RunKey) -> Result<plan::Args> {
        let v = &self.variants[run.variant];
        let mut a: Vec<String> = vec!["plan".into(), "--robot".into(), self.robot.clone()];
        a.extend(self.map_args(&self.maps[run.map]));
        a.extend(["--resolution".into(), self.resolution.to_string()]);
        a.extend(["--index".into(), run.problem.to_string(), "--problem-seed".into(), self.problem_seed.to_string()]);
        a.extend(["--planner".into(), self.planner.clone(), "--expansion".into(), v.expansion.clone()]);
        a.extend([
            "--blossom".into(),
            v.blossom.unwrap_or(self.blossom).to_string(),
            "--seed".into(),
            run.seed.to_string(),
        ]);
        for (flag, val) in [("--first-goal", &v.first_goal), ("--first", &v.first), ("--later", &v.later)] {
            if let Some(val) = val {
                a.extend([flag.to_owned(), val.clone()]);
            }
        }
        if let Some(i) = self.iterations {
            a.extend(["--iterations".into(), i.to_string()]);
        }
        if let Some(t) = self.time_secs {
            a.extend(["--time".into(), t.to_string()]);
        }
        Ok(PlanCli::try_parse_from(&a)?.args)
    }

    fn runs(&self) -> Vec<RunKey> {
        let mut out = Vec::new();
        for map in 0..self.maps.len() {
            for problem in 0..self.problems {
                for seed in 1..=self.seeds {
                    for variant in 0..self.variants.len() {
                        out.push(RunKey { map, problem, variant, seed });
                    }
                }
            }
        }
        out
    }
}

/// Which run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct RunKey {
    map: usize,
    problem: usize,
    variant: usize,
    seed: u64,
}

/// One finished run, as stored.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunResult {
    /// Map spec.
    pub map: String,
    /// Problem index.
    pub problem: usize,
    /// Variant name.
    pub variant: String,
    /// Planner seed.
    pub seed: u64,
    /// Lower bound on the problem's cost.
    pub lower_bound: f64,
    /// Iterations done.
    pub iterations: u64,
    /// Wall time (s).
    pub secs: f64,
    /// Anytime trace: `[iteration, seconds, best cost]` at every improvement (cost ∞ → null).
    pub trace: Vec<(u64, f64, f64)>,
    /// Final best cost, if solved.
    pub cost: Option<f64>,
}

impl RunResult {
    fn key(&self) -> (String, usize, String, u64) {
        (self.map.clone(), self.problem, self.variant.clone(), self.seed)
    }
    /// Best cost after `iterations` iterations (∞ if none yet).
    fn cost_at_iteration(&self, it: u64) -> f64 {
        self.trace.iter().filter(|r| r.0 <= it && r.2.is_finite()).map(|r| r.2).fold(f64::INFINITY, f64::min)
    }
    /// Best cost after `secs` seconds.
    fn cost_at_time(&self, secs: f64) -> f64 {
        self.trace.iter().filter(|r| r.1 <= secs && r.2.is_finite()).map(|r| r.2).fold(f64::INFINITY, f64::min)
    }
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (k, n) = s.split_once('/').with_context(|| format!("--shard is K/N, not {s:?}"))?;
    let (k, n): (usize, usize) = (k.parse()?, n.parse()?);
    if n == 0 || k >= n {
        bail!("--shard {s}: need 0 <= K < N");
    }
    Ok((k, n))
}

fn read_results(dir: &Path) -> Result<Vec<RunResult>> {
    let mut out = Vec::new();
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(out) };
    let mut files: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("runs") && n.ends_with(".jsonl"))
        })
        .collect();
    files.sort();
    for f in files {
        let file = std::fs::File::open(&f)?;
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line?;
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<RunResult>(&line) {
                Ok(r) => out.push(r),
                // a line cut short by an interrupted run: it is redone
                Err(e) => tracing::warn!("{}:{}: skipping an unreadable result ({e})", f.display(), i + 1),
            }
        }
    }
    Ok(out)
}

/// `tread bench run`.
pub fn run(args: RunArgs) -> Result<()> {
    let mut exp = Experiment::load(&args.experiment, args.quick)?;
    exp.seeds = args.seeds.unwrap_or(exp.seeds);
    exp.problems = args.problems.unwrap_or(exp.problems);
    if args.time.is_some() {
        exp.time_secs = args.time;
    }
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("experiment.json"), serde_json::to_string_pretty(&exp)?)?;
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let done: HashSet<_> = read_results(&args.out)?.iter().map(RunResult::key).collect();
    let all = exp.runs();
    let todo: Vec<RunKey> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|(k, n)| i % n == k))
        .map(|(_, r)| *r)
        .filter(|r| !done.contains(&(exp.maps[r.map].clone(), r.problem, exp.variants[r.variant].name.clone(), r.seed)))
        .collect();
    let file = match shard {
        Some((k, n)) => format!("runs.shard-{k}-of-{n}.jsonl"),
        None => "runs.jsonl".to_owned(),
    };
    tracing::info!(
        "{}: {} runs, {} to do ({} done), into {}",
        exp.name,
        all.len(),
        todo.len(),
        done.len(),
        args.out.join(&file).display()
    );
    let jobs = args.jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let writer = Mutex::new(std::fs::OpenOptions::new().create(true).append(true).open(args.out.join(&file))?);
    let bar = ProgressBar::new(todo.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} runs [{elapsed} elapsed, ETA {eta}] {msg}")
            .expect("valid template"),
    );
    let cache: Mutex<HashMap<(usize, usize), Arc<Prepared>>> = Mutex::new(HashMap::new());
    let next = AtomicUsize::new(0);
    let failure: Mutex<Option<anyhow::Error>> = Mutex::new(None);
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= todo.len() || failure.lock().expect("lock").is_some() {
                    break;
                }
                match one_run(&exp, &todo[i], &cache) {
                    Ok(r) => {
                        let line = serde_json::to_string(&r).expect("serialisable");
                        let mut w = writer.lock().expect("lock");
                        writeln!(w, "{line}").and_then(|()| w.flush()).expect("results file is writable");
                        bar.inc(1);
                        bar.set_message(format!(
                            "{} p{} s{}: {}",
                            r.variant,
                            r.problem,
                            r.seed,
                            r.cost.map_or("-".into(), |c| format!("{c:.1}"))
                        ));
                    }
                    Err(e) => {
                        *failure.lock().expect("lock") = Some(e);
                    }
                }
            });
        }
    });
    bar.finish_and_clear();
    if let Some(e) = failure.into_inner().expect("lock") {
        return Err(e.context("a run failed (finished runs are kept; run again to resume)"));
    }
    if shard.is_none() {
        report(&ReportArgs { dir: args.out.clone(), no_plots: args.no_plots })?;
    } else {
        eprintln!("shard done; merge all shards with: tread bench report {}", args.out.display());
    }
    Ok(())
}

fn one_run(exp: &Experiment, key: &RunKey, cache: &Mutex<HashMap<(usize, usize), Arc<Prepared>>>) -> Result<RunResult> {
    let args = exp.plan_args(key)?;
    let prepared = {
        let cached = cache.lock().expect("lock").get(&(key.map, key.problem)).cloned();
        match cached {
            Some(p) => p,
            None => {
                let p = Arc::new(
                    plan::prepare(&args).with_context(|| format!("{} problem {}", exp.maps[key.map], key.problem))?,
                );
                cache.lock().expect("lock").insert((key.map, key.problem), p.clone());
                p
            }
        }
    };
    let mut planner = plan::make_planner(&args, &prepared.robot)?;
    let out = planner.solve(&prepared.problem, &plan::stop_condition(&args), key.seed, &mut ());
    Ok(RunResult {
        map: exp.maps[key.map].clone(),
        problem: key.problem,
        variant: exp.variants[key.variant].name.clone(),
        seed: key.seed,
        lower_bound: prepared.lower,
        iterations: out.iterations,
        secs: out.elapsed_secs,
        trace: out
            .trace
            .iter()
            .filter(|r| r.best_cost.is_finite())
            .map(|r| (r.iteration, r.time_secs, r.best_cost))
            .collect(),
        cost: out.solution.as_ref().map(|s| s.cost),
    })
}

/// Points of a log-spaced grid from `lo` to `hi`.
fn log_grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n).map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64)).collect()
}

/// `tread bench report`: metrics as in the paper, CSVs and plots.
pub fn report(args: &ReportArgs) -> Result<()> {
    let mut results = read_results(&args.dir)?;
    if results.is_empty() {
        bail!("{}: no runs*.jsonl results", args.dir.display());
    }
    // one result per run (a resumed shard may have written one twice)
    results.sort_by_key(RunResult::key);
    results.dedup_by(|a, b| a.key() == b.key());
    let exp: Option<Experiment> =
        std::fs::read_to_string(args.dir.join("experiment.json")).ok().and_then(|t| serde_json::from_str(&t).ok());
    let variants: Vec<String> = match &exp {
        Some(e) => e.variants.iter().map(|v| v.name.clone()).collect(),
        None => {
            results.iter().map(|r| r.variant.clone()).collect::<std::collections::BTreeSet<_>>().into_iter().collect()
        }
    };
    // best cost any variant found per problem
    let mut best: BTreeMap<(String, usize), f64> = BTreeMap::new();
    for r in &results {
        if let Some(c) = r.cost {
            let e = best.entry((r.map.clone(), r.problem)).or_insert(f64::INFINITY);
            *e = e.min(c);
        }
    }
    let max_it = results.iter().map(|r| r.iterations).max().unwrap_or(1).max(2) as f64;
    let max_t = results.iter().map(|r| r.secs).fold(0.0, f64::max).max(1e-3);
    let it_grid = log_grid(1.0, max_it, 40);
    let t_grid = log_grid((max_t / 1e3).max(1e-4), max_t, 40);
    let of_variant = |v: &str| -> Vec<&RunResult> { results.iter().filter(|r| r.variant == v).collect() };
    let mut by_it = String::from("variant,iterations,runs,success,normalised_cost,cost_over_lower_bound\n");
    let mut by_t = String::from("variant,secs,runs,success,normalised_cost,cost_over_lower_bound\n");
    for v in &variants {
        for &g in &it_grid {
            let g = g.round() as u64;
            let (n, solved, c, l) = metric(&of_variant(v), &best, |r| r.cost_at_iteration(g));
            let s = solved as f64 / n.max(1) as f64;
            by_it.push_str(&format!("{v},{g},{n},{},{},{}\n", csv_num(s), csv_num(c), csv_num(l)));
        }
        for &g in &t_grid {
            let (n, solved, c, l) = metric(&of_variant(v), &best, |r| r.cost_at_time(g));
            let s = solved as f64 / n.max(1) as f64;
            by_t.push_str(&format!("{v},{g:.6},{n},{},{},{}\n", csv_num(s), csv_num(c), csv_num(l)));
        }
    }
    let header = "runs,solved,median_first_solution_iteration,median_first_solution_secs,normalised_cost,cost_over_lower_bound,iterations_per_sec";
    let mut summary = format!("variant,{header}\n");
    let mut by_map = format!("map,variant,{header}\n");
    let maps: Vec<String> =
        results.iter().map(|r| r.map.clone()).collect::<std::collections::BTreeSet<_>>().into_iter().collect();
    for v in &variants {
        summary.push_str(&format!("{v},{}\n", summary_row(&of_variant(v), &best)));
    }
    for m in &maps {
        for v in &variants {
            let runs: Vec<&RunResult> = results.iter().filter(|r| &r.variant == v && &r.map == m).collect();
            by_map.push_str(&format!("{m},{v},{}\n", summary_row(&runs, &best)));
        }
    }
    std::fs::write(args.dir.join("by_iterations.csv"), by_it)?;
    std::fs::write(args.dir.join("by_time.csv"), by_t)?;
    std::fs::write(args.dir.join("summary.csv"), &summary)?;
    std::fs::write(args.dir.join("summary_by_map.csv"), &by_map)?;
    print!("{summary}");
    if !args.no_plots {
        plots(&args.dir, exp.as_ref().map_or("experiment", |e| e.name.as_str()))?;
    }
    Ok(())
}

/// Over `runs`, with `at` giving each run's best cost at some point (infinite if unsolved): how
/// many runs, how many solved, and the mean normalised cost and cost / lower bound over the
/// solved ones (NaN when none is).
fn metric(
    runs: &[&RunResult],
    best: &BTreeMap<(String, usize), f64>,
    at: impl Fn(&RunResult) -> f64,
) -> (usize, usize, f64, f64) {
    let (mut solved, mut norm, mut lb) = (0usize, 0.0, 0.0);
    for r in runs {
        let c = at(r);
        if c.is_finite() {
            solved += 1;
            norm += c / best[&(r.map.clone(), r.problem)];
            lb += c / r.lower_bound;
        }
    }
    let mean = |x: f64| if solved > 0 { x / solved as f64 } else { f64::NAN };
    (runs.len(), solved, mean(norm), mean(lb))
}

/// A CSV number: six decimals, or empty when undefined (no solved run).
fn csv_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6}")
    } else {
        String::new()
    }
}

/// One summary line (without the labels) over `runs`: how many, how many solved, the median
/// first solution (iterations and seconds, over the solved runs), the mean normalised cost and
/// cost / lower bound of the final solutions, and iterations per second.
fn summary_row(runs: &[&RunResult], best: &BTreeMap<(String, usize), f64>) -> String {
    let mut firsts: Vec<(u64, f64)> = runs.iter().filter_map(|r| r.trace.first().map(|t| (t.0, t.1))).collect();
    firsts.sort_by_key(|a| a.0);
    let med_it = firsts.get(firsts.len() / 2).map_or(f64::NAN, |f| f.0 as f64);
    let mut ts: Vec<f64> = firsts.iter().map(|f| f.1).collect();
    ts.sort_by(f64::total_cmp);
    let med_t = ts.get(ts.len() / 2).copied().unwrap_or(f64::NAN);
    let (_, solved, norm, lb) = metric(runs, best, |r| r.cost.unwrap_or(f64::INFINITY));
    let ips =
        runs.iter().map(|r| r.iterations as f64).sum::<f64>() / runs.iter().map(|r| r.secs).sum::<f64>().max(1e-9);
    format!("{},{solved},{},{},{},{},{ips:.0}", runs.len(), csv_num(med_it), csv_num(med_t), csv_num(norm), csv_num(lb))
}

/// Draws the four-panel figure with `viz/plots/bench_plots.py` in the project's venv.
fn plots(dir: &Path, title: &str) -> Result<()> {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let script = repo.join("viz/plots/bench_plots.py");
    let python = std::env::var_os("TREAD_VENV").map_or_else(|| repo.join(".venv"), PathBuf::from).join("bin/python");
    if !python.is_file() {
        bail!(
            "plots need the project's venv ({} missing): run scripts/bootstrap, or pass --no-plots",
            python.display()
        );
    }
    let status = std::process::Command::new(&python)
        .arg(&script)
        .arg(dir)
        .arg("--title")
        .arg(title)
        .status()
        .with_context(|| format!("running {}", script.display()))?;
    if !status.success() {
        bail!("{} failed ({status})", script.display());
    }
    Ok(())
}
