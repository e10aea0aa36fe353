//! Experiments: robots × maps × problems × seeds × planner variants, with time and iteration
//! budgets, as TOML files ([`Experiment`]); each run is a [`RunConfig`]. [`run_sweep`] runs
//! them in parallel, resumably and shardably, one JSON line per finished run
//! ([`RunRecord`]), and [`read_records`] reads the lines of every shard back.
//!
//! The paper's experiments are embedded ([`BUILTIN`]), so a binary needs no source tree.

use std::collections::{HashMap, HashSet};
use std::io::{BufRead, Read, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use crate::config::{
    Budget, ControllerSpec, ExpansionKind, ExpansionSpec, FirstGoal, PlannerConfig, Query, RunConfig, WorldSpec,
};
use crate::metrics::RunRecord;
use crate::{Error, Setup};

/// The experiments shipped with tread: `(name, TOML text)`.
pub const BUILTIN: [(&str, &str); 24] = [
    ("city_first_order", include_str!("../experiments/city_first_order.toml")),
    ("city_second_order", include_str!("../experiments/city_second_order.toml")),
    ("costmaps_first_order", include_str!("../experiments/costmaps_first_order.toml")),
    ("ablations_second_order", include_str!("../experiments/ablations_second_order.toml")),
    ("segway_scenes", include_str!("../experiments/segway_scenes.toml")),
    ("segway_city", include_str!("../experiments/segway_city.toml")),
    ("segway_city_defaults", include_str!("../experiments/segway_city_defaults.toml")),
    ("dynobench_unicycles", include_str!("../experiments/dynobench_unicycles.toml")),
    ("optimiser_cities", include_str!("../experiments/optimiser_cities.toml")),
    ("optimiser_cities_second_order", include_str!("../experiments/optimiser_cities_second_order.toml")),
    ("optimiser_dynobench", include_str!("../experiments/optimiser_dynobench.toml")),
    ("optimiser_segway_city", include_str!("../experiments/optimiser_segway_city.toml")),
    ("optimiser_costmaps", include_str!("../experiments/optimiser_costmaps.toml")),
    ("optimiser_segway_scenes", include_str!("../experiments/optimiser_segway_scenes.toml")),
    ("optimiser_segway_terrain", include_str!("../experiments/optimiser_segway_terrain.toml")),
    ("dynobench_learned", include_str!("../experiments/dynobench_learned.toml")),
    ("narrow_passages_first_order", include_str!("../experiments/narrow_passages_first_order.toml")),
    ("narrow_passages_second_order", include_str!("../experiments/narrow_passages_second_order.toml")),
    ("narrow_passages_segway", include_str!("../experiments/narrow_passages_segway.toml")),
    ("segway_terrain", include_str!("../experiments/segway_terrain.toml")),
    ("rounds_first_order", include_str!("../experiments/rounds_first_order.toml")),
    ("rounds_second_order", include_str!("../experiments/rounds_second_order.toml")),
    ("rounds_costmap", include_str!("../experiments/rounds_costmap.toml")),
    ("rounds_segway", include_str!("../experiments/rounds_segway.toml")),
];

/// A planner variant of an experiment.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Variant {
    /// Label in tables and plots.
    pub name: String,
    /// `auto` (the default: the learned controller when the robot has one), `random`, `rlc` or
    /// `slc`.
    #[serde(default)]
    pub expansion: ExpansionKind,
    /// Ablation: the first plan's local goal.
    pub first_goal: Option<FirstGoal>,
    /// Ablation: the first plan's controller.
    pub first: Option<ControllerSpec>,
    /// Ablation: the later plans' controller.
    pub later: Option<ControllerSpec>,
    /// The planner's tunables for this variant, over the experiment's (`planner = { blossom =
    /// 1 }`); with a `kind`, another planner with these tunables alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planner: Option<toml::Table>,
    /// Safety margin (m) kept around the footprint (default: the experiment's).
    pub safety_margin_m: Option<f64>,
    /// Plan to the paper's goal disc even where the problem's goal is a pose (a dynobench
    /// problem), to compare the two.
    #[serde(default)]
    pub disc_goal: bool,
    /// Optimise the solutions ([`crate::Optimise`]); off by default, so that the paper's
    /// experiments keep the paper's planners and a variant turns it on.
    #[serde(default = "optimise_off")]
    pub optimise: crate::Optimise,
    /// What the planner's branch-and-bound prunes with while it optimises
    /// ([`tread_plan::PruneWith`]; default `optimised`).
    #[serde(default)]
    pub prune_with: tread_plan::PruneWith,
    /// When the planner gives back the nodes that cannot help ([`Budget::reclaim`]; default
    /// `at_bound`).
    #[serde(default, skip_serializing_if = "crate::config::is_default_reclaim")]
    pub reclaim: tread_plan::Reclaim,
    /// Gate edges through narrow passages ([`crate::ExpansionSpec::gates`]; on by default).
    #[serde(default = "crate::config::default_gates")]
    pub gates: bool,
    /// The RLC's card ([`crate::ExpansionSpec::rlc_policy`]: a file, or `shipped:NAME` for a
    /// shipped card of the robot such as `shipped:sac_terrain`; default: the robot's own).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rlc_policy: Option<PathBuf>,
}

fn optimise_off() -> crate::Optimise {
    crate::Optimise::Off
}

/// Overrides for the quick variant.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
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

/// A planner given by its name alone, or as a table with its tunables.
fn planner_name_or_table<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PlannerConfig, D::Error> {
    use serde::de::Error as _;
    match toml::Value::deserialize(d)? {
        toml::Value::String(name) => Ok(PlannerConfig { kind: name, set: toml::Table::new() }),
        v @ toml::Value::Table(_) => PlannerConfig::deserialize(v).map_err(|e| D::Error::custom(e.message())),
        other => Err(D::Error::custom(format!(
            "planner is a name or a table (kind = \"dirt\", tunables…), not {}",
            other.type_str()
        ))),
    }
}
fn one() -> f64 {
    crate::config::DEFAULT_RESOLUTION_M
}
fn seed_one() -> u64 {
    crate::config::DEFAULT_PROBLEM_SEED
}

/// An experiment file.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Name.
    pub name: String,
    /// What it reproduces.
    #[serde(default)]
    pub description: String,
    /// Robot (built-in name or MJCF file).
    pub robot: String,
    /// The planner: a name (`planner = "dirt"`) or a name with tunables (`planner = { kind =
    /// "dirt", blossom = 5 }`; see [`PlannerConfig`]). Default: DIRT with its defaults.
    #[serde(default, deserialize_with = "planner_name_or_table")]
    pub planner: PlannerConfig,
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
    /// Memory budget per run (MiB; [`Budget::max_memory_mib`]). Default: a run's default
    /// ([`crate::config::default_memory_mib`]), or the machine's share
    /// ([`crate::config::machine_share_mib`]) divided by the runs a sweep starts side by side
    /// where that is smaller.
    /// A sweep whose runs side by side would be given more than that share together is refused.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_memory_mib: Option<f64>,
    /// Metres per cell.
    #[serde(default = "one")]
    pub resolution: f64,
    /// Safety margin (m) kept around the footprint (default: the robot's
    /// `tread:safety_margin`, 0 unless its MJCF sets one).
    pub safety_margin_m: Option<f64>,
    /// Maps: `shared:FILE` (in the shared Moving AI folder, see [`shared_maps_dir`]),
    /// `city:SEED:SIZE`, a `.map` file, `terrain:SEED[:SIZE]` or `costmap:FILE` (cost maps;
    /// `costmap:terrain_1` is a shipped one), `scene:NAME` (a MuJoCo scene; its own start and goal
    /// are problem 0, problem `i` ≥ 1 is problem `i − 1` of the set generated on the scene's grid
    /// with `problem_seed`), `passage:KIND:WIDTH` (a narrow-passage problem,
    /// [`tread_world::passages`]; problem `i` is the layout of seed `problem_seed + i`).
    pub maps: Vec<String>,
    /// The goal pose's tolerance (dynobench problems; default [`crate::config::DEFAULT_GOAL_TOLERANCE`]).
    pub goal_tolerance: Option<f64>,
    /// Used instead of `maps` when a `shared:` map is absent.
    #[serde(default)]
    pub fallback_maps: Vec<String>,
    /// Planner variants.
    #[serde(rename = "variant")]
    pub variants: Vec<Variant>,
    /// The quick variant's overrides.
    #[serde(default)]
    pub quick: Quick,
    /// The folder relative files are looked up in (the experiment file's), besides the working
    /// folder.
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// The folder of the shared Moving AI maps: `TREAD_SHARED_MAPS`, else the first
/// `shared/data/maps` found in the working folder or one of its ancestors.
pub fn shared_maps_dir() -> PathBuf {
    shared_dir("TREAD_SHARED_MAPS", "maps")
}

/// The folder of dynobench's problems: `TREAD_SHARED_DYNOBENCH`, else the first
/// `shared/data/dynobench` found in the working folder or one of its ancestors.
pub fn shared_dynobench_dir() -> PathBuf {
    shared_dir("TREAD_SHARED_DYNOBENCH", "dynobench")
}

/// `$var`, else the first `shared/data/<sub>` in the working folder or an ancestor (else
/// `../shared/data/<sub>`, to name in messages).
fn shared_dir(var: &str, sub: &str) -> PathBuf {
    if let Some(d) = std::env::var_os(var) {
        return PathBuf::from(d);
    }
    let cwd = std::env::current_dir().unwrap_or_default();
    let rel = Path::new("shared/data").join(sub);
    cwd.ancestors().map(|a| a.join(&rel)).find(|d| d.is_dir()).unwrap_or_else(|| cwd.join("..").join(&rel))
}

/// Which run of an experiment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RunKey {
    /// Index into the maps.
    pub map: usize,
    /// Problem index.
    pub problem: usize,
    /// Index into the variants.
    pub variant: usize,
    /// Planner seed.
    pub seed: u64,
}

impl Experiment {
    /// Parses experiment TOML; `origin` names it in errors.
    ///
    /// # Errors
    /// [`Error::Config`] for TOML that is not an experiment.
    pub fn parse(text: &str, origin: &str) -> Result<Experiment, Error> {
        toml::from_str(text).map_err(|e| Error::config("experiment", format!("{origin}: not an experiment file: {e}")))
    }

    /// Reads an experiment: a built-in name ([`BUILTIN`]) or a TOML file; applies its quick
    /// variant if asked, and falls back to its `fallback_maps` when a shared map is absent.
    ///
    /// # Errors
    /// [`Error::Config`] for a malformed file, no budget, no variant, or absent shared maps
    /// without fallbacks.
    pub fn load(spec: &str, quick: bool) -> Result<Experiment, Error> {
        let path = Path::new(spec);
        let mut e = match BUILTIN.iter().find(|(n, _)| *n == spec) {
            Some((n, text)) if !path.is_file() => Experiment::parse(text, &format!("built-in experiment {n}"))?,
            _ => {
                let text = std::fs::read_to_string(path).map_err(|e| {
                    let names: Vec<_> = BUILTIN.iter().map(|(n, _)| *n).collect();
                    Error::config(
                        "experiment",
                        format!(
                            "{spec:?} is neither a built-in experiment ({}) nor a readable file: {e}",
                            names.join(", ")
                        ),
                    )
                })?;
                let mut e = Experiment::parse(&text, spec)?;
                e.base_dir = path.parent().map(Path::to_path_buf);
                e
            }
        };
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
            return Err(Error::config("experiment", format!("{spec}: give iterations or time_secs (or both)")));
        }
        if e.variants.is_empty() {
            return Err(Error::config("experiment", format!("{spec}: no [[variant]]")));
        }
        let shared = shared_maps_dir();
        let missing: Vec<&String> =
            e.maps.iter().filter(|m| m.strip_prefix("shared:").is_some_and(|f| !shared.join(f).is_file())).collect();
        if !missing.is_empty() {
            if e.fallback_maps.is_empty() {
                return Err(Error::config(
                    "experiment",
                    format!("{spec}: shared maps {missing:?} are absent from {}", shared.display()),
                ));
            }
            tracing::warn!(
                "shared maps absent from {}; using the fallback maps {:?}",
                shared.display(),
                e.fallback_maps
            );
            e.maps = e.fallback_maps.clone();
        }
        e.validate(spec)?;
        Ok(e)
    }

    /// Overrides the seeds, problems per map and time budget (s) where given, then validates
    /// the result; `origin` names where the overrides came from in the error.
    pub fn with_overrides(
        mut self,
        seeds: Option<u64>,
        problems: Option<usize>,
        time_secs: Option<f64>,
        origin: &str,
    ) -> Result<Experiment, Error> {
        self.seeds = seeds.unwrap_or(self.seeds);
        self.problems = problems.unwrap_or(self.problems);
        if time_secs.is_some() {
            self.time_secs = time_secs;
        }
        self.validate(origin)?;
        Ok(self)
    }

    /// Checks the counts, and every map and variant's run configuration, before any run starts.
    ///
    /// # Errors
    /// [`Error::Config`] naming the experiment, the map or variant, and what is wrong.
    pub fn validate(&self, origin: &str) -> Result<(), Error> {
        const MAX: u64 = 100_000;
        for (name, v) in [("seeds", self.seeds), ("problems", self.problems as u64)] {
            if !(1..=MAX).contains(&v) {
                return Err(Error::config(
                    &format!("experiment.{name}"),
                    format!("{origin}: is {v}; it must be in 1..={MAX}"),
                ));
            }
        }
        if self.maps.is_empty() {
            return Err(Error::config("experiment.maps", format!("{origin}: no maps")));
        }
        let mut names = HashSet::new();
        for v in &self.variants {
            if !names.insert(&v.name) {
                return Err(Error::config(
                    "experiment.variant",
                    format!("{origin}: two variants are named {:?}", v.name),
                ));
            }
        }
        for (m, map) in self.maps.iter().enumerate() {
            for variant in 0..self.variants.len() {
                let cfg = self.run_config(&RunKey { map: m, problem: 0, variant, seed: 1 }).map_err(|e| {
                    Error::config(
                        "experiment",
                        format!("{origin}: map {map:?}, variant {:?}: {e}", self.variants[variant].name),
                    )
                })?;
                cfg.validate().map_err(|e| {
                    Error::config(
                        "experiment",
                        format!("{origin}: map {map:?}, variant {:?}: {e}", self.variants[variant].name),
                    )
                })?;
                if let WorldSpec::Map { path, .. } | WorldSpec::CostMap { path, .. } = &cfg.world {
                    let shipped = tread_world::SHIPPED_FILES.iter().any(|(n, _)| Path::new(n) == path);
                    if !shipped && !path.is_file() {
                        return Err(Error::config(
                            "experiment.maps",
                            format!("{origin}: map {map:?}: no such file {}", path.display()),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// The world of map `map`.
    ///
    /// # Errors
    /// [`Error::Config`] for a malformed map spec.
    pub fn world(&self, map: &str) -> Result<WorldSpec, Error> {
        // a relative file is looked up from the working folder, then from the experiment's folder
        let file = |f: &str| -> PathBuf {
            let p = Path::new(f);
            match &self.base_dir {
                Some(base) if p.is_relative() && !p.exists() && base.join(p).exists() => base.join(p),
                _ => p.to_path_buf(),
            }
        };
        Ok(if let Some(f) = map.strip_prefix("shared-dynobench:") {
            WorldSpec::Dynobench { path: shared_dynobench_dir().join("envs").join(format!("{f}.yaml")) }
        } else if let Some(f) = map.strip_prefix("dynobench:") {
            WorldSpec::Dynobench { path: file(f) }
        } else if let Some(f) = map.strip_prefix("shared:") {
            WorldSpec::Map { path: shared_maps_dir().join(f), resolution_m: self.resolution }
        } else if let Some(f) = map.strip_prefix("costmap:") {
            let is_shipped = tread_world::SHIPPED_FILES.iter().any(|(n, _)| *n == f);
            WorldSpec::CostMap { path: if is_shipped { f.into() } else { file(f) }, resolution_m: self.resolution }
        } else if ["city:", "terrain:", "scene:", "passage:"].iter().any(|p| map.starts_with(p)) {
            WorldSpec::parse(map, self.resolution)?
        } else {
            WorldSpec::Map { path: file(map), resolution_m: self.resolution }
        })
    }

    /// The planner of variant `v`: the experiment's, with the variant's tunables over it (or the
    /// variant's own planner when it names another).
    pub fn planner_of(&self, v: &Variant) -> PlannerConfig {
        let mut planner = self.planner.clone();
        if let Some(set) = &v.planner {
            let mut set = set.clone();
            match set.remove("kind") {
                Some(toml::Value::String(kind)) if kind != planner.kind => planner = PlannerConfig { kind, set },
                Some(toml::Value::String(_)) | None => planner.set.extend(set),
                // a kind that is not a name: the planner's check refuses it
                Some(other) => {
                    planner.set.insert("kind".into(), other);
                    planner.set.extend(set);
                }
            }
        }
        planner
    }

    /// The configuration of one run.
    ///
    /// # Errors
    /// [`Error::Config`] for a malformed map or planner name.
    pub fn run_config(&self, run: &RunKey) -> Result<RunConfig, Error> {
        let v = &self.variants[run.variant];
        let mut world = self.world(&self.maps[run.map])?;
        // a passage map's problems are its layouts: problem i is generated with problem_seed + i
        if let WorldSpec::Passage { seed, .. } = &mut world {
            *seed = self.problem_seed + run.problem as u64;
        }
        let query = match world {
            WorldSpec::Passage { .. } => None,
            // a scene's own problem first, then generated ones on its grid
            WorldSpec::Scene { .. } => Query::of_scene(run.problem, self.problem_seed),
            WorldSpec::Dynobench { .. } if run.problem == 0 => None,
            WorldSpec::Dynobench { .. } => {
                return Err(Error::config(
                    "experiment.problems",
                    "a dynobench problem file has one problem (its own): use problems = 1",
                ))
            }
            _ => Some(Query::Generated { index: run.problem, seed: self.problem_seed }),
        };
        let planner = self.planner_of(v);
        let robot = match world {
            WorldSpec::Scene { .. } | WorldSpec::Dynobench { .. } => None,
            _ => Some(self.robot.clone()),
        };
        Ok(RunConfig {
            robot,
            world,
            query,
            planner,
            expansion: ExpansionSpec {
                kind: v.expansion,
                first_goal: v.first_goal,
                first: v.first,
                later: v.later,
                gates: v.gates,
                rlc_policy: v.rlc_policy.clone(),
                ..ExpansionSpec::default()
            },
            heuristic: crate::config::Heuristic::Field,
            budget: Budget {
                iterations: self.iterations,
                time_secs: self.time_secs,
                first_solution: false,
                max_memory_mib: self.max_memory_mib,
                reclaim: v.reclaim,
            },
            seed: run.seed,
            safety_margin_m: v.safety_margin_m.or(self.safety_margin_m),
            goal_tolerance: self.goal_tolerance,
            disc_goal: v.disc_goal,
            threads: Some(1),
            optimise: v.optimise,
            prune_with: v.prune_with,
        })
    }

    /// Every run, in a fixed order (map, problem, seed, variant).
    pub fn runs(&self) -> Vec<RunKey> {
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

    /// Which record a run writes.
    fn record_key(&self, r: &RunKey) -> (String, usize, String, u64) {
        (self.maps[r.map].clone(), r.problem, self.variants[r.variant].name.clone(), r.seed)
    }

    /// The experiment's runs that `records` hold no result of, in run order (a report over
    /// them covers fewer runs than the experiment has: failed runs, unfinished shards).
    pub fn missing_runs(&self, records: &[RunRecord]) -> Vec<RunKey> {
        let have: HashSet<_> = records.iter().map(RunRecord::key).collect();
        self.runs().into_iter().filter(|r| !have.contains(&self.record_key(r))).collect()
    }

    /// `run` as its record names it: map, problem, variant and seed.
    pub fn describe(&self, run: &RunKey) -> String {
        run_label(&self.maps[run.map], run.problem, &self.variants[run.variant].name, run.seed)
    }
}

/// Reads every `runs*.jsonl` in `dir` (all shards).
///
/// # Errors
/// [`Error::Io`] for a file that cannot be read, and for a line that is not a record (cut short
/// by a kill: `run_sweep` on the folder truncates it and redoes its run), naming the file and
/// the line: a report never silently counts fewer runs.
pub fn read_records(dir: &Path) -> Result<Vec<RunRecord>, Error> {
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
        let file = std::fs::File::open(&f).map_err(|e| Error::io(&f, e))?;
        for (i, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line.map_err(|e| Error::io(&f, e))?;
            if line.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<RunRecord>(&line) {
                Ok(r) => out.push(r),
                Err(e) => {
                    return Err(Error::io(
                        &f,
                        format!(
                            "line {}: not a run record ({e}); a sweep killed while writing leaves one: \
                             run the sweep again on this folder (it cuts the line off and redoes that run)",
                            i + 1
                        ),
                    ))
                }
            }
        }
    }
    Ok(out)
}

/// The memory budget (MiB) of each of `jobs` runs side by side: the experiment's own, or a
/// run's default ([`crate::config::default_memory_mib`]) where the machine's share
/// ([`crate::config::machine_share_mib`]) divided between them is not smaller.
///
/// # Errors
/// [`Error::Config`] when the experiment's budget, times the runs side by side, exceeds the
/// machine's share (the runs together could push the machine into its out-of-memory killer),
/// with the figures.
pub fn run_memory_mib(exp: &Experiment, jobs: usize) -> Result<f64, Error> {
    let share = crate::config::machine_share_mib();
    let jobs = jobs.max(1);
    match exp.max_memory_mib {
        None => Ok((share / jobs as f64).floor().max(1.0).min(crate::config::default_memory_mib())),
        Some(m) if m * jobs as f64 <= share => Ok(m),
        Some(m) => Err(Error::config(
            "experiment.max_memory_mib",
            format!(
                "{}: {} MiB per run for {jobs} runs side by side is {} MiB, more than the {} MiB a sweep may use (half the machine's memory); give fewer jobs (--jobs) or a smaller max_memory_mib",
                exp.name,
                crate::config::num(m),
                crate::config::num(m * jobs as f64),
                crate::config::num(share)
            ),
        )),
    }
}

/// How to run a sweep.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Run only shard `(k, n)`: the runs whose index is k modulo n.
    pub shard: Option<(usize, usize)>,
    /// Runs in parallel (default: the cores over the threads per run; see [`sweep_jobs`]).
    pub jobs: Option<usize>,
    /// Propagation threads of each run (default: one; the runs themselves fill the cores). A
    /// planner's `round` above 1 runs each round's expansions on them; the tree is the same
    /// whatever the number.
    pub threads_per_run: Option<usize>,
    /// Set to true to stop: runs under way stop at once and are not written (a resume redoes
    /// them), no new one starts.
    pub cancel: Option<Arc<AtomicBool>>,
}

impl SweepOptions {
    /// Checks the shard and the threads per run.
    ///
    /// # Errors
    /// [`Error::Config`] naming the option, its value and its limit.
    pub fn validate(&self) -> Result<(), Error> {
        if let Some((k, n)) = self.shard {
            if n == 0 || k >= n {
                return Err(Error::config("shard", format!("is {k}/{n}; need 0 <= K < N")));
            }
        }
        if let Some(t) = self.threads_per_run {
            crate::config::check_threads(t)?;
        }
        Ok(())
    }
}

/// The runs a sweep runs side by side: `jobs`, or as many as the cores hold at
/// `threads_per_run` threads each. The runs' threads may not outnumber the cores (one run may
/// use more threads than there are cores, as `tread plan --threads` may).
///
/// # Errors
/// [`Error::Config`] when `jobs` × `threads_per_run` is more than the machine's cores.
pub fn sweep_jobs(opts: &SweepOptions) -> Result<usize, Error> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    let threads = opts.threads_per_run.unwrap_or(1).max(1);
    let jobs = opts.jobs.unwrap_or((cores / threads).max(1)).max(1);
    if jobs > 1 && jobs * threads > cores {
        return Err(Error::config(
            "jobs",
            format!(
                "is {jobs} runs of {threads} threads each: {} threads on {cores} cores; give at most {} jobs, or fewer threads per run",
                jobs * threads,
                (cores / threads).max(1)
            ),
        ));
    }
    Ok(jobs)
}

/// What a sweep did.
#[derive(Debug)]
pub struct SweepSummary {
    /// Runs in the experiment (or the shard).
    pub total: usize,
    /// Runs already done before this sweep started.
    pub already_done: usize,
    /// Runs done by this sweep.
    pub done_now: usize,
    /// Runs that failed, in the experiment's run order. Their results are not written, so the
    /// next sweep on the folder tries them again.
    pub failed: Vec<RunFailure>,
}

/// A run of a sweep that failed.
#[derive(Debug)]
pub struct RunFailure {
    /// The map as the experiment names it.
    pub map: String,
    /// Problem index.
    pub problem: usize,
    /// Variant name.
    pub variant: String,
    /// Planner seed.
    pub seed: u64,
    /// Why it failed.
    pub error: Error,
}

impl std::fmt::Display for RunFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", run_label(&self.map, self.problem, &self.variant, self.seed), self.error)
    }
}

/// A run in messages: `map problem P, variant, seed S`.
fn run_label(map: &str, problem: usize, variant: &str, seed: u64) -> String {
    format!("{map} problem {problem}, {variant}, seed {seed}")
}

/// The results file of a sweep (or of one shard) in `dir`.
pub fn records_file(dir: &Path, shard: Option<(usize, usize)>) -> PathBuf {
    dir.join(match shard {
        Some((k, n)) => format!("runs.shard-{k}-of-{n}.jsonl"),
        None => "runs.jsonl".to_owned(),
    })
}

/// The set-ups of a sweep, by map, problem and whether the goal is the paper's disc (a set-up
/// holds its goal, so a variant planning to the disc has its own).
type SetupCache = Mutex<HashMap<(usize, usize, bool), Arc<Setup>>>;

/// Opens the sweep's records file for appending, locked against a second writer, with a torn
/// last line (a kill while writing) cut off so that its run is redone.
fn open_records(dir: &Path, shard: Option<(usize, usize)>) -> Result<(std::fs::File, std::path::PathBuf), Error> {
    let path = records_file(dir, shard);
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .read(true)
        .append(true)
        .open(&path)
        .map_err(|e| Error::io(&path, e))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            return Err(Error::io(
                &path,
                "another tread bench run is writing to this file; wait for it or use another --out",
            ))
        }
        Err(std::fs::TryLockError::Error(e)) => return Err(Error::io(&path, e)),
    }
    // a torn last line (a kill while writing) is cut off: its run is redone
    let mut text = Vec::new();
    file.seek(std::io::SeekFrom::Start(0))
        .and_then(|_| file.read_to_end(&mut text))
        .map_err(|e| Error::io(&path, e))?;
    let keep = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if keep < text.len() {
        tracing::warn!(
            "{}: cutting off a torn last record ({} bytes); its run is redone",
            path.display(),
            text.len() - keep
        );
        file.set_len(keep as u64).map_err(|e| Error::io(&path, e))?;
    }
    Ok((file, path))
}

/// One run of a sweep: its set-up (made once per map and problem), the run with the sweep's
/// threads and memory per run, and its record (a dynobench solution counts only when
/// dynobench's rules accept it).
fn run_one(
    exp: &Experiment,
    key: &RunKey,
    opts: &SweepOptions,
    memory_mib: f64,
    cache: &SetupCache,
) -> Result<RunRecord, Error> {
    let mut cfg = exp.run_config(key)?;
    cfg.threads = Some(opts.threads_per_run.unwrap_or(1));
    cfg.budget.max_memory_mib = Some(memory_mib);
    let ck = (key.map, key.problem, cfg.disc_goal);
    let cached = cache.lock().unwrap_or_else(|p| p.into_inner()).get(&ck).cloned();
    let setup = match cached {
        Some(s) => s,
        None => {
            // its error goes out as the run's (RunFailure names the map and problem)
            let s = Arc::new(Setup::new(cfg.clone())?);
            cache.lock().unwrap_or_else(|p| p.into_inner()).insert(ck, s.clone());
            s
        }
    };
    let out = setup.run_config(&cfg, &mut (), opts.cancel.clone())?;
    let mut record = RunRecord::of(&exp.maps[key.map], key.problem, &exp.variants[key.variant].name, &out);
    if !cfg.disc_goal {
        if let Some((_, f)) = crate::dynobench::DynobenchSolution::checked_run(&setup, &out)? {
            record.dynobench_feasible = Some(f.feasible());
            if !f.feasible() {
                record.cost = None;
                record.trace.clear();
            }
        }
    }
    Ok(record)
}

/// Runs an experiment's runs that `dir` does not hold yet, `jobs` at a time, appending each
/// result as one line to [`records_file`] as soon as it finishes (one `write` of the whole line;
/// a torn last line from a kill is cut off first, and its run redone). The
/// results file is locked: a second sweep on the same folder and shard fails at once instead of
/// doing every run twice. `on_record` sees every new record (for progress bars). The problem's
/// set-up is shared by all runs of one (map, problem).
///
/// A run that fails (its map cannot be read, its problem cannot be set up, an internal error)
/// does not stop the others: it is logged when it happens, listed in
/// [`SweepSummary::failed`], and not written, so the next sweep on the folder tries it again.
///
/// # Errors
/// [`Error::Io`] for the results file (writing stops at once: nothing more could be kept); the
/// folder's lock held by another sweep.
pub fn run_sweep(
    exp: &Experiment,
    dir: &Path,
    opts: &SweepOptions,
    on_record: &(dyn Fn(&RunRecord, usize, usize) + Sync),
) -> Result<SweepSummary, Error> {
    opts.validate()?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let (file, path) = open_records(dir, opts.shard)?;
    crate::solution::write_atomically(
        &dir.join("experiment.json"),
        serde_json::to_string_pretty(exp).expect("an experiment serialises").as_bytes(),
    )?;
    let done: HashSet<_> = read_records(dir)?.iter().map(RunRecord::key).collect();
    let all = exp.runs();
    let mine: Vec<RunKey> =
        all.iter().enumerate().filter(|(i, _)| opts.shard.is_none_or(|(k, n)| i % n == k)).map(|(_, r)| *r).collect();
    let todo: Vec<RunKey> = mine.iter().filter(|r| !done.contains(&exp.record_key(r))).copied().collect();
    let (total, already_done) = (mine.len(), mine.len() - todo.len());
    tracing::info!("{}: {} runs, {} to do, into {}", exp.name, total, todo.len(), path.display());
    let jobs = sweep_jobs(opts)?;
    let memory_mib = run_memory_mib(exp, jobs.min(todo.len().max(1)))?;
    let writer = Mutex::new(file);
    let cache: SetupCache = Mutex::new(HashMap::new());
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let failed: Mutex<Vec<(usize, RunFailure)>> = Mutex::new(Vec::new());
    let cancelled = || opts.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed));
    let one = |key: &RunKey| run_one(exp, key, opts, memory_mib, &cache);
    std::thread::scope(|s| {
        for _ in 0..jobs.min(todo.len().max(1)) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= todo.len() || cancelled() || failure.lock().unwrap_or_else(|p| p.into_inner()).is_some() {
                    break;
                }
                match one(&todo[i]) {
                    // a run cut short by the cancel flag is not a result: it is redone on resume
                    Ok(_) if cancelled() => break,
                    Ok(r) => {
                        let mut line = serde_json::to_string(&r).expect("a record serialises");
                        line.push('\n');
                        let mut w = writer.lock().unwrap_or_else(|p| p.into_inner());
                        if let Err(e) = w.write_all(line.as_bytes()).and_then(|()| w.flush()) {
                            *failure.lock().unwrap_or_else(|p| p.into_inner()) = Some(Error::io(&path, e));
                            break;
                        }
                        drop(w);
                        let n = finished.fetch_add(1, Ordering::Relaxed) + 1;
                        on_record(&r, n, todo.len());
                    }
                    Err(_) if cancelled() => break,
                    Err(error) => {
                        let k = &todo[i];
                        let f = RunFailure {
                            map: exp.maps[k.map].clone(),
                            problem: k.problem,
                            variant: exp.variants[k.variant].name.clone(),
                            seed: k.seed,
                            error,
                        };
                        tracing::error!("{f} (the sweep goes on; this run is not written)");
                        failed.lock().unwrap_or_else(|p| p.into_inner()).push((i, f));
                    }
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let mut failed = failed.into_inner().unwrap_or_else(|p| p.into_inner());
    failed.sort_by_key(|(i, _)| *i);
    let failed = failed.into_iter().map(|(_, f)| f).collect();
    Ok(SweepSummary { total, already_done, done_now: finished.into_inner(), failed })
}
