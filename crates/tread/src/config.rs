//! [`RunConfig`]: what a planning run is, as data. It (de)serialises with serde (JSON, TOML), and
//! [`RunConfig::validate`] checks every number before anything is built from it.
//!
//! ```
//! let cfg: tread::RunConfig = toml::from_str(r#"
//!     robot = "first-order"
//!     seed = 3
//!     world = { kind = "city", seed = 1, size = 96 }
//!     planner = { kind = "dirt", blossom = 5 }
//!     expansion = { kind = "random" }
//!     budget = { iterations = 500 }
//! "#).unwrap();
//! cfg.validate().unwrap();
//! assert_eq!(cfg.world.resolution_m(), 1.0);
//! ```

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::Error;

/// Largest side of a generated or loaded grid, in cells (a 16 384² grid of f64 fields is already
/// several GB).
pub const MAX_GRID_SIDE: usize = tread_world::MAX_SIDE_CELLS;
/// Largest number of cells of a grid.
pub const MAX_GRID_CELLS: usize = tread_world::MAX_CELLS;

/// A full planning run: robot, world, query, planner, expansion, heuristic, budget and seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// The robot: a built-in name (`first-order`, `second-order`, `segway`) or an MJCF file.
    /// `None`: the scene's robot for a scene, else `first-order`. A robot given with a scene
    /// must be the scene's (its MJCF's SHA-256 is compared).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot: Option<String>,
    /// The world.
    pub world: WorldSpec,
    /// Start and goal. `None`: the scene's own for a scene, else generated problem 0 of seed 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub query: Option<Query>,
    /// The planner and its parameters.
    #[serde(default)]
    pub planner: PlannerConfig,
    /// Where the controls of new edges come from.
    #[serde(default)]
    pub expansion: ExpansionSpec,
    /// The heuristic that orders the search.
    #[serde(default)]
    pub heuristic: Heuristic,
    /// When to stop.
    #[serde(default)]
    pub budget: Budget,
    /// The planner's seed.
    #[serde(default = "one")]
    pub seed: u64,
    /// Clearance (m) the robot keeps from obstacles on top of its footprint. `None`: the
    /// robot's `tread:safety_margin` (0 unless its MJCF sets one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub safety_margin_m: Option<f64>,
    /// The goal pose's tolerance, in the robot's weighted distance (‖Δp‖ + w_θ·|Δθ| + …, m):
    /// `None` is dynobench's 0.03 ([`DEFAULT_GOAL_TOLERANCE`]). Used when the goal is a pose (a
    /// dynobench problem, or a given goal with a heading).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub goal_tolerance: Option<f64>,
    /// Plan to the paper's goal disc (the robot's `tread:goal_radius`, any heading) even where the
    /// query's goal is a pose (to compare the two).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub disc_goal: bool,
    /// Threads of the run (`None`: every core): a portfolio's trees (the planner's `trees`) run
    /// a thread each while threads last, taking turns otherwise, and the threads left over
    /// propagate a tree's Blossoms and rounds. The trees are the same whatever the number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub threads: Option<usize>,
    /// Optimise every new best solution between the planner's iterations, within the
    /// optimiser's allowance of propagation steps ([`tread_plan::OptimiserParams`]: the whole
    /// plan tightened into fewer steps, then shortcuts and the controller's pursuits of the
    /// solution's path and of the world's routes ([`crate::World::routes`]), all by forward
    /// propagation, each kept only when valid and cheaper).
    /// `Off` is the paper's planner, whose solutions are the tree's.
    #[serde(default)]
    pub optimise: Optimise,
    /// What the planner's branch-and-bound prunes with while it optimises
    /// ([`tread_plan::PruneWith`]: `optimised`, the default, or `tree`).
    #[serde(default, skip_serializing_if = "is_default_prune_with")]
    pub prune_with: tread_plan::PruneWith,
}

fn is_default_prune_with(p: &tread_plan::PruneWith) -> bool {
    *p == tread_plan::PruneWith::default()
}

/// Whether a run optimises its solutions ([`RunConfig::optimise`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Optimise {
    /// Solutions are the tree's (the paper's planners).
    Off,
    /// Every new best solution is optimised ([`tread_plan::OptimiserParams::default`]).
    #[default]
    On,
}

impl Optimise {
    /// From `on` / `off`.
    ///
    /// # Errors
    /// [`Error::Config`] naming the value and the choices.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "on" => Ok(Optimise::On),
            "off" => Ok(Optimise::Off),
            other => Err(Error::config("optimise", format!("'{other}': must be 'on' or 'off'"))),
        }
    }

    /// `on` or `off`.
    pub fn name(self) -> &'static str {
        match self {
            Optimise::On => "on",
            Optimise::Off => "off",
        }
    }

    /// The optimiser's settings, when on.
    pub fn params(self) -> Option<tread_plan::OptimiserParams> {
        (self == Optimise::On).then(tread_plan::OptimiserParams::default)
    }
}

/// dynobench's goal tolerance in its weighted distance.
pub const DEFAULT_GOAL_TOLERANCE: f64 = 0.03;
/// The largest goal tolerance a run may ask for.
pub const MAX_GOAL_TOLERANCE: f64 = 100.0;

/// The most propagation threads a run may ask for.
pub const MAX_THREADS: usize = 256;

/// Checks a number of propagation threads against `1..=`[`MAX_THREADS`].
///
/// # Errors
/// [`Error::Config`] (`threads`) with the value and the range.
pub fn check_threads(threads: usize) -> Result<(), Error> {
    if (1..=MAX_THREADS).contains(&threads) {
        Ok(())
    } else {
        Err(Error::config("threads", format!("is {threads}; it must be in [1, {MAX_THREADS}]")))
    }
}

fn one() -> u64 {
    DEFAULT_SEED
}

/// The planner's seed of a run that sets none: the command line, Python, run configurations
/// and experiment files alike (every default a user meets is a constant or a `Default` here:
/// [`DEFAULT_SEED`], [`DEFAULT_PROBLEM_SEED`], [`DEFAULT_RESOLUTION_M`], [`DEFAULT_MAP`],
/// [`DEFAULT_TIME_SECS`], [`DEFAULT_GATES`], [`default_memory_mib`], [`PlannerConfig::default`]
/// with the planners' declared tunables, [`ExpansionKind::default`], [`Heuristic::default`],
/// [`Optimise::default`]).
pub const DEFAULT_SEED: u64 = 1;
/// The seed of the generated problem set where none is given.
pub const DEFAULT_PROBLEM_SEED: u64 = 1;
/// Metres per cell of a map that gives none.
pub const DEFAULT_RESOLUTION_M: f64 = 1.0;
/// The world of `tread plan` without one: generated city 1.
pub const DEFAULT_MAP: &str = "city:1";

impl RunConfig {
    /// A run with tread's defaults, of generated problem 0 on `world` for `robot`: DIRT, the
    /// expansion `auto` (the learned controller when the robot has one), the Blossom its card
    /// gives or 5, the field heuristic, [`DEFAULT_TIME_SECS`] and seed 1.
    pub fn new(robot: impl Into<String>, world: WorldSpec) -> Self {
        RunConfig {
            robot: Some(robot.into()),
            world,
            query: None,
            planner: PlannerConfig::default(),
            expansion: ExpansionSpec::default(),
            heuristic: Heuristic::default(),
            budget: Budget::default(),
            seed: DEFAULT_SEED,
            safety_margin_m: None,
            goal_tolerance: None,
            disc_goal: false,
            threads: None,
            optimise: Optimise::default(),
            prune_with: tread_plan::PruneWith::default(),
        }
    }

    /// Reads a configuration from JSON or TOML text (JSON when it starts with `{`).
    ///
    /// # Errors
    /// [`Error::Config`] with the parser's message.
    pub fn parse(text: &str) -> Result<Self, Error> {
        let cfg: RunConfig = if text.trim_start().starts_with('{') {
            serde_json::from_str(text).map_err(|e| Error::config("run configuration", e.to_string()))?
        } else {
            toml::from_str(text).map_err(|e| Error::config("run configuration", e.to_string()))?
        };
        Ok(cfg)
    }

    /// Checks every number and combination that can be checked without loading anything.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field, the value and the limit.
    pub fn validate(&self) -> Result<(), Error> {
        self.world.validate()?;
        if let Some(q) = &self.query {
            q.validate()?;
        }
        self.planner.validate()?;
        self.expansion.validate()?;
        self.budget.validate()?;
        if let Some(t) = self.threads {
            check_threads(t)?;
        }
        if let Some(t) = self.goal_tolerance {
            if !(t.is_finite() && t > 0.0 && t <= MAX_GOAL_TOLERANCE) {
                return Err(Error::config(
                    "goal_tolerance",
                    format!("is {}; it must be in (0, {MAX_GOAL_TOLERANCE}]", num(t)),
                ));
            }
        }
        if let Some(m) = self.safety_margin_m {
            if !(m.is_finite() && (0.0..=tread_world::MAX_CLEARANCE_SETTING_M).contains(&m)) {
                return Err(Error::config(
                    "safety_margin_m",
                    format!("is {}; it must be in [0, {}] m", num(m), tread_world::MAX_CLEARANCE_SETTING_M),
                ));
            }
        }
        Ok(())
    }
}

/// The world: an obstacle map, a cost map or a MuJoCo scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WorldSpec {
    /// A Moving AI `.map` file.
    Map {
        /// The file.
        path: PathBuf,
        /// Metres per cell.
        #[serde(default = "one_m")]
        resolution_m: f64,
    },
    /// A generated city map (seeded street grid).
    City {
        /// Generator seed.
        seed: u64,
        /// Cells per side.
        #[serde(default = "city_size")]
        size: usize,
        /// Metres per cell.
        #[serde(default = "one_m")]
        resolution_m: f64,
    },
    /// A cost-map image (PGM/PNG: black easy, white impassable), or a shipped one by name
    /// (`terrain_1`, `terrain_2`, `terrain_3`).
    CostMap {
        /// The file, or a shipped map's name.
        path: PathBuf,
        /// Metres per cell.
        #[serde(default = "one_m")]
        resolution_m: f64,
    },
    /// A generated terrain cost map.
    Terrain {
        /// Generator seed.
        seed: u64,
        /// Cells per side.
        #[serde(default = "city_size")]
        size: usize,
        /// Metres per cell.
        #[serde(default = "one_m")]
        resolution_m: f64,
    },
    /// A MuJoCo scene: a built-in name (`corridor`, `pillars`, `gap`; the terrains `ridge`,
    /// `valley`, `bumps`) or a scene MJCF file. Its grid's resolution is the scene's own.
    Scene {
        /// Name or file.
        scene: String,
    },
    /// A dynobench problem file (`envs/<model>/<name>.yaml`): its box and sphere obstacles on a
    /// grid on which the boxes are exact ([`tread_world::dynobench`]), `min`/`max` bounding the
    /// robot's centre; its robot type selects the robot, and its start and goal are the query
    /// ([`Query::Problem`]), the goal a pose reached to `goal_tolerance`.
    Dynobench {
        /// The problem file.
        path: PathBuf,
    },
    /// A generated narrow-passage problem ([`tread_world::passages`]) sized to the robot: its
    /// opening `width` × the robot's drive-through width, its layout, start and goal drawn from
    /// `seed`; the start and goal are the query ([`Query::Problem`]).
    Passage {
        /// `door`, `slot`, `alley` or `rooms`.
        passage: tread_world::passages::PassageKind,
        /// The opening, in drive-through widths of the robot (1.02 leaves it 2% to spare).
        width: f64,
        /// Generator seed.
        #[serde(default = "one")]
        seed: u64,
    },
}

/// A number as a message shows it: plain when of everyday size, else in scientific notation.
pub(crate) fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn one_m() -> f64 {
    DEFAULT_RESOLUTION_M
}
fn city_size() -> usize {
    128
}

fn check_resolution(resolution_m: f64) -> Result<(), Error> {
    if !(resolution_m.is_finite() && resolution_m > 0.0) {
        return Err(Error::config(
            "world.resolution_m",
            format!("is {}; metres per cell must be a finite number > 0", num(resolution_m)),
        ));
    }
    if resolution_m < 1e-3 {
        return Err(Error::config(
            "world.resolution_m",
            format!("is {}; the smallest cell is 1 mm", num(resolution_m)),
        ));
    }
    Ok(())
}

fn check_size(size: usize) -> Result<(), Error> {
    if !(8..=MAX_GRID_SIDE).contains(&size) {
        return Err(Error::config("world.size", format!("is {size} cells; it must be in 8..={MAX_GRID_SIDE}")));
    }
    Ok(())
}

impl WorldSpec {
    /// Parses the command line's world strings: `city:SEED[:SIZE]`, `terrain:SEED[:SIZE]`,
    /// `scene:NAME`, a shipped cost map's name (`terrain_1`…), or a file (`.pgm`/`.png` a cost
    /// map, else a Moving AI `.map`), at `resolution_m` metres per cell.
    ///
    /// # Errors
    /// [`Error::Config`] for a malformed seed or size.
    pub fn parse(spec: &str, resolution_m: f64) -> Result<Self, Error> {
        let seed_size = |rest: &str| -> Result<(u64, usize), Error> {
            let mut parts = rest.split(':');
            let seed = parts.next().filter(|s| !s.is_empty()).unwrap_or("1");
            let seed: u64 = seed
                .parse()
                .map_err(|_| Error::config("world", format!("{spec:?}: the seed {seed:?} is not a number")))?;
            let size = match parts.next() {
                Some(s) => s
                    .parse()
                    .map_err(|_| Error::config("world", format!("{spec:?}: the size {s:?} is not a number")))?,
                None => city_size(),
            };
            if parts.next().is_some() {
                return Err(Error::config("world", format!("{spec:?}: expected KIND:SEED[:SIZE]")));
            }
            Ok((seed, size))
        };
        Ok(if let Some(rest) = spec.strip_prefix("city:") {
            let (seed, size) = seed_size(rest)?;
            WorldSpec::City { seed, size, resolution_m }
        } else if let Some(rest) = spec.strip_prefix("terrain:") {
            let (seed, size) = seed_size(rest)?;
            WorldSpec::Terrain { seed, size, resolution_m }
        } else if let Some(scene) = spec.strip_prefix("scene:") {
            WorldSpec::Scene { scene: scene.to_owned() }
        } else if let Some(rest) = spec.strip_prefix("passage:") {
            WorldSpec::parse_passage(spec, rest)?
        } else if let Some(path) = spec.strip_prefix("costmap:") {
            WorldSpec::CostMap { path: path.into(), resolution_m }
        } else if tread_world::SHIPPED_FILES.iter().any(|(n, _)| *n == spec)
            || [".pgm", ".png"].iter().any(|e| spec.to_ascii_lowercase().ends_with(e))
        {
            WorldSpec::CostMap { path: spec.into(), resolution_m }
        } else {
            WorldSpec::Map { path: spec.into(), resolution_m }
        })
    }

    /// Metres per cell (a scene's is known only once it is loaded: 0 here).
    pub fn resolution_m(&self) -> f64 {
        match self {
            WorldSpec::Map { resolution_m, .. }
            | WorldSpec::City { resolution_m, .. }
            | WorldSpec::CostMap { resolution_m, .. }
            | WorldSpec::Terrain { resolution_m, .. } => *resolution_m,
            WorldSpec::Scene { .. } | WorldSpec::Dynobench { .. } | WorldSpec::Passage { .. } => 0.0,
        }
    }

    /// `passage:KIND:WIDTH[:SEED]` without its prefix (`rest`); `spec` names it in errors.
    fn parse_passage(spec: &str, rest: &str) -> Result<Self, Error> {
        let bad =
            |what: String| Error::config("world", format!("{spec:?}: {what}; expected passage:KIND:WIDTH[:SEED]"));
        let parts: Vec<&str> = rest.split(':').collect();
        if !(2..=3).contains(&parts.len()) {
            let n = parts.len();
            return Err(bad(format!("has {n} part{} after passage:", if n == 1 { "" } else { "s" })));
        }
        let passage = tread_world::passages::PassageKind::from_name(parts[0]).map_err(bad)?;
        let width: f64 = parts[1].parse().map_err(|_| bad(format!("the width {:?} is not a number", parts[1])))?;
        let seed = match parts.get(2) {
            Some(s) => s.parse().map_err(|_| bad(format!("the seed {s:?} is not a number")))?,
            None => 1,
        };
        let w = WorldSpec::Passage { passage, width, seed };
        w.validate()?;
        Ok(w)
    }

    /// Whether the world is a cost map (generated or from a file).
    pub fn is_cost_map(&self) -> bool {
        matches!(self, WorldSpec::CostMap { .. } | WorldSpec::Terrain { .. })
    }

    /// A short label, as the command line writes it (`city:1:128`, `scene:corridor`, a path).
    pub fn label(&self) -> String {
        match self {
            WorldSpec::Map { path, .. } => path.display().to_string(),
            WorldSpec::City { seed, size, .. } => format!("city:{seed}:{size}"),
            WorldSpec::CostMap { path, .. } => path.display().to_string(),
            WorldSpec::Terrain { seed, size, .. } => format!("terrain:{seed}:{size}"),
            WorldSpec::Scene { scene } => format!("scene:{scene}"),
            WorldSpec::Dynobench { path } => path.display().to_string(),
            WorldSpec::Passage { passage, width, seed } => format!("passage:{}:{width}:{seed}", passage.name()),
        }
    }

    /// Checks the numbers.
    ///
    /// # Errors
    /// [`Error::Config`] naming the field, the value and the limit.
    pub fn validate(&self) -> Result<(), Error> {
        match self {
            WorldSpec::Map { resolution_m, .. } | WorldSpec::CostMap { resolution_m, .. } => {
                check_resolution(*resolution_m)
            }
            WorldSpec::City { size, resolution_m, .. } | WorldSpec::Terrain { size, resolution_m, .. } => {
                check_resolution(*resolution_m)?;
                check_size(*size)
            }
            WorldSpec::Scene { scene } if scene.is_empty() => Err(Error::config("world.scene", "is empty")),
            WorldSpec::Scene { .. } => Ok(()),
            WorldSpec::Dynobench { path } if path.as_os_str().is_empty() => {
                Err(Error::config("world.path", "is empty"))
            }
            WorldSpec::Dynobench { .. } => Ok(()),
            WorldSpec::Passage { width, .. } => {
                use tread_world::passages::{MAX_PASSAGE_WIDTH, MIN_PASSAGE_WIDTH};
                if !(width.is_finite() && (MIN_PASSAGE_WIDTH..=MAX_PASSAGE_WIDTH).contains(width)) {
                    return Err(Error::config(
                        "world.width",
                        format!(
                            "is {}; a passage's opening must be in [{MIN_PASSAGE_WIDTH}, {MAX_PASSAGE_WIDTH}] drive-through widths of the robot",
                            num(*width)
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Where the start and the goal come from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Query {
    /// Given: the robot at rest at `start` (x, y, θ), the goal disk around `goal` (x, y) with the
    /// robot's goal radius.
    Given {
        /// x (m), y (m), θ (rad).
        start: [f64; 3],
        /// x (m), y (m).
        goal: [f64; 2],
    },
    /// Given, with a goal pose: the robot at rest at `start` (x, y, θ), the goal the pose `goal`
    /// (x, y, θ) at rest, reached to the run's `goal_tolerance` in the robot's weighted distance
    /// (`tread:goal_weights`); the tree grows toward the disc of the robot's goal radius around
    /// it, and the finisher reaches the pose.
    Pose {
        /// x (m), y (m), θ (rad).
        start: [f64; 3],
        /// x (m), y (m), θ (rad).
        goal: [f64; 3],
    },
    /// Problem `index` of the problem set generated on the world for the robot with `seed`
    /// (start and goal at least 0.4 × the world's longer side apart).
    Generated {
        /// Which problem (from 0).
        #[serde(default)]
        index: usize,
        /// The problem set's seed.
        #[serde(default = "one")]
        seed: u64,
    },
    /// Problem `index` of a problem-set file (`tread world problems`).
    File {
        /// The JSON file.
        path: PathBuf,
        /// Which problem (from 0).
        #[serde(default)]
        index: usize,
    },
    /// The scene's own start and goal (`tread:start`, `tread:goal`).
    Scene,
    /// The world's own start and goal: a dynobench problem's start and goal state (its goal a
    /// pose), a generated passage problem's start pose and goal disc.
    Problem,
}

/// Every number of a given start and goal finite.
fn check_query_numbers(start: &[f64], goal: &[f64]) -> Result<(), Error> {
    if let Some(v) = start.iter().find(|v| !v.is_finite()) {
        return Err(Error::config("start", format!("holds {v}; every number must be finite")));
    }
    if let Some(v) = goal.iter().find(|v| !v.is_finite()) {
        return Err(Error::config("goal", format!("holds {v}; every number must be finite")));
    }
    Ok(())
}

/// Most problems a generated set may hold (the index must be below this).
pub const MAX_GENERATED_PROBLEMS: usize = 10_000;

impl Query {
    /// Problem `n` of a MuJoCo scene, numbered as experiments, `tread plan --scene … --index`
    /// and Python's `problem=` number it: 0 is the scene's own start and goal (`None`: the
    /// default query), `n` ≥ 1 problem `n − 1` of the set generated on the scene's grid with
    /// `seed`.
    pub fn of_scene(n: usize, seed: u64) -> Option<Query> {
        n.checked_sub(1).map(|index| Query::Generated { index, seed })
    }

    fn validate(&self) -> Result<(), Error> {
        match self {
            Query::Given { start, goal } => check_query_numbers(start, goal),
            Query::Pose { start, goal } => check_query_numbers(start, goal),
            Query::Generated { index, .. } if *index >= MAX_GENERATED_PROBLEMS => Err(Error::config(
                "query.index",
                format!("is {index}; a generated problem set holds at most {MAX_GENERATED_PROBLEMS} problems"),
            )),
            _ => Ok(()),
        }
    }
}

/// The planner and the tunables set for it: `planner = { kind = "dirt", blossom = 8 }`.
///
/// `kind` names a registered planner ([`crate::planners::PLANNERS`]); the other keys are its
/// tunables, read by the planner's own declaration ([`tread_plan::tunables!`]), so a key it does
/// not declare is refused and a tunable left out takes its declared default
/// ([`PlannerConfig::resolved`]). `tread plan --list-params` lists them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlannerConfig {
    /// The planner's name (`dirt`, `rrt`, `sst`, `greedy`).
    pub kind: String,
    /// The tunables set, by name.
    #[serde(flatten)]
    pub set: toml::Table,
}

impl Default for PlannerConfig {
    /// DIRT with its defaults.
    fn default() -> Self {
        PlannerConfig { kind: "dirt".to_owned(), set: toml::Table::new() }
    }
}

impl PlannerConfig {
    /// The registered planner `name` with its defaults.
    ///
    /// # Errors
    /// [`Error::Config`] for a name no planner has.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        crate::planners::planner(name)?;
        Ok(PlannerConfig { kind: name.to_owned(), set: toml::Table::new() })
    }

    /// The planner `P` with every one of `params` set.
    ///
    /// # Errors
    /// [`Error::Config`] when the tunables do not serialise to a table.
    pub fn of<P: tread_plan::Registered>(params: &P::Params) -> Result<Self, Error> {
        let set = toml::Table::try_from(params).map_err(|e| Error::config("planner", format!("{}: {e}", P::NAME)))?;
        Ok(PlannerConfig { kind: P::NAME.to_owned(), set })
    }

    /// The planner's name.
    pub fn name(&self) -> &str {
        &self.kind
    }

    /// Sets the tunable `name` to `value` (checked by [`RunConfig::validate`]).
    #[must_use]
    pub fn with(mut self, name: &str, value: impl Into<toml::Value>) -> Self {
        self.set.insert(name.to_owned(), value.into());
        self
    }

    /// The registry's entry of the planner.
    ///
    /// # Errors
    /// [`Error::Config`] for a name no planner has.
    pub fn entry(&self) -> Result<&'static dyn crate::planners::PlannerEntry, Error> {
        crate::planners::planner(&self.kind)
    }

    /// Every tunable's value: those set, the rest their declared defaults.
    ///
    /// # Errors
    /// As [`PlannerConfig::validate`].
    pub fn resolved(&self) -> Result<toml::Table, Error> {
        self.entry()?.resolve(&self.set)
    }

    /// Checks the name and every tunable set.
    ///
    /// # Errors
    /// [`Error::Config`] naming the tunable and its limit.
    pub fn validate(&self) -> Result<(), Error> {
        self.resolved().map(|_| ())
    }
}

/// The time budget of a run that sets none (s): the command line, Python and run configurations
/// alike. The first-order drive's first solution comes in tens of milliseconds and most of its
/// improvement within a few seconds; the Segway's first solution on a generated city comes after
/// 0.3-6 s (18 runs, Blossom 5: median 1.95 s), so 1 s would leave it unsolved in most runs.
pub const DEFAULT_TIME_SECS: f64 = 5.0;

/// The heuristic that orders the search.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Heuristic {
    /// The field's cost-to-go h\* (medial axis among obstacles, Theta\* on cost maps): the paper's.
    #[default]
    Field,
    /// Straight-line distance to the goal over the top speed (times the cheapest cost rate on
    /// cost maps): admissible, uninformed.
    Euclidean,
}

impl Heuristic {
    /// Parses `field` or `euclidean`.
    ///
    /// # Errors
    /// [`Error::Config`] for another name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "field" => Ok(Heuristic::Field),
            "euclidean" => Ok(Heuristic::Euclidean),
            other => Err(Error::config("heuristic", format!("is field or euclidean, not {other:?}"))),
        }
    }

    /// `field` or `euclidean`.
    pub fn name(&self) -> &'static str {
        match self {
            Heuristic::Field => "field",
            Heuristic::Euclidean => "euclidean",
        }
    }
}

impl std::fmt::Display for Heuristic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for ExpansionKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Where the first Blossom plan's local goal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FirstGoal {
    /// φ pursued: read again at every decision of the rollout, held at the card's longest
    /// training goal distance (RLC's default; see [`tread_policy::FirstGoal::Pursued`]).
    Pursued,
    /// The informed local goal φ at the node, fixed for the plan (the paper's).
    Informed,
    /// A random local goal (the ablation).
    Random,
}

impl FirstGoal {
    /// `pursued`, `informed` or `random`; `None` for another name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "pursued" => Some(FirstGoal::Pursued),
            "informed" => Some(FirstGoal::Informed),
            "random" => Some(FirstGoal::Random),
            _ => None,
        }
    }
}

/// A controller of Blossom plans (`rlc`, `slc`, `random`, `bang`): the policy crate's
/// [`tread_policy::Controller`], as a run configuration names it.
pub type ControllerSpec = tread_policy::Controller;

/// Where `scripts/train` writes a robot's policies (`<model name>/<algo>.card.json`), relative to
/// the source tree's root: the policy folder the command line and the Python package search by
/// default.
pub const TRAINED_POLICY_DIR: &str = "training/policies";

/// The expansion: the paper's `random`, `rlc` or `slc`, the ablation switches that override
/// parts of it, the policy cards, and the gate edges through narrow passages.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExpansionSpec {
    /// The base expansion.
    #[serde(default)]
    pub kind: ExpansionKind,
    /// Ablation: the first plan's local goal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_goal: Option<FirstGoal>,
    /// Ablation: the first plan's controller.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first: Option<ControllerSpec>,
    /// The later plans' controller (unset: the one the RLC's card measured best, its
    /// `planner.later`, else the expansion's own; the paper's ablations set it too).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub later: Option<ControllerSpec>,
    /// The RL policy's card: a file, or `shipped:NAME` for the shipped card `NAME` trained on
    /// this robot's model (`shipped:sac_terrain`, the Segway's terrain controller). Default: the
    /// shipped one trained on this robot's model, then one in `policy_dirs`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rlc_policy: Option<PathBuf>,
    /// The SLC's card (default as for `rlc_policy`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slc_policy: Option<PathBuf>,
    /// Folders holding `<model name>/<algo>.card.json` (what `scripts/train` writes), searched for
    /// a robot with no shipped policy.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub policy_dirs: Vec<PathBuf>,
    /// Gate edges ([`tread_plan::gates`]): from a node near a passage too narrow for the robot
    /// to turn in, one more edge in its first Blossom, to the passage's next gate pose, aligned
    /// (on by default; off for the paper's expansions as they were).
    #[serde(default = "default_gates", skip_serializing_if = "is_default_gates")]
    pub gates: bool,
}

/// Whether gate edges are on when nothing says ([`ExpansionSpec::gates`]): the one default the
/// command line, Python, run configurations and experiment files share.
pub const DEFAULT_GATES: bool = true;

pub(crate) fn default_gates() -> bool {
    DEFAULT_GATES
}
#[allow(clippy::trivially_copy_pass_by_ref, reason = "serde's skip_serializing_if passes a reference")]
fn is_default_gates(v: &bool) -> bool {
    *v == DEFAULT_GATES
}

impl Default for ExpansionSpec {
    fn default() -> Self {
        ExpansionSpec {
            kind: ExpansionKind::default(),
            first_goal: None,
            first: None,
            later: None,
            rlc_policy: None,
            slc_policy: None,
            policy_dirs: Vec::new(),
            gates: DEFAULT_GATES,
        }
    }
}

/// The paper's expansions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExpansionKind {
    /// The default: the learned RL controller when the robot has one (a card given, shipped or
    /// in the policy folders), random controls otherwise ([`Setup`](crate::Setup) settles it,
    /// with a note saying which).
    #[default]
    Auto,
    /// Random controls held for random durations.
    Random,
    /// The learned RL controller: toward φ first, random local goals after.
    Rlc,
    /// The supervised learned controller, the same way.
    Slc,
}

impl ExpansionKind {
    /// Parses `auto`, `random`, `rlc` or `slc`.
    ///
    /// # Errors
    /// [`Error::Config`] for another name.
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "auto" => Ok(ExpansionKind::Auto),
            "random" => Ok(ExpansionKind::Random),
            "rlc" => Ok(ExpansionKind::Rlc),
            "slc" => Ok(ExpansionKind::Slc),
            other => Err(Error::config("expansion", format!("is auto, random, rlc or slc, not {other:?}"))),
        }
    }

    /// `auto`, `random`, `rlc` or `slc`.
    pub fn name(&self) -> &'static str {
        match self {
            ExpansionKind::Auto => "auto",
            ExpansionKind::Random => "random",
            ExpansionKind::Rlc => "rlc",
            ExpansionKind::Slc => "slc",
        }
    }
}

impl ExpansionSpec {
    /// The paper's expansion `kind` with no ablation and the default policies.
    pub fn of(kind: ExpansionKind) -> Self {
        ExpansionSpec { kind, ..Self::default() }
    }

    /// Which controller makes which plan, with the ablations applied; `None` for plain random
    /// controls (no learned controller anywhere).
    pub fn resolved(&self) -> Option<tread_policy::ExpansionConfig> {
        use tread_policy::{Controller, ExpansionConfig};
        let mut cfg = match self.kind {
            ExpansionKind::Random => ExpansionConfig {
                first_goal: tread_policy::FirstGoal::Random,
                first: Controller::Random,
                later: Controller::Random,
            },
            // as RLC until the set-up settles it (it chooses random controls when there is no
            // controller)
            ExpansionKind::Rlc | ExpansionKind::Auto => ExpansionConfig::RLC,
            ExpansionKind::Slc => ExpansionConfig::SLC,
        };
        if let Some(g) = self.first_goal {
            cfg.first_goal = match g {
                FirstGoal::Pursued => tread_policy::FirstGoal::Pursued,
                FirstGoal::Informed => tread_policy::FirstGoal::Informed,
                FirstGoal::Random => tread_policy::FirstGoal::Random,
            };
        }
        if let Some(c) = self.first {
            cfg.first = c;
        }
        if let Some(c) = self.later {
            cfg.later = c;
        }
        (cfg.first != Controller::Random || cfg.later != Controller::Random).then_some(cfg)
    }

    /// The expansion's name: `random`, `rlc`, `slc`, or the ablation's
    /// `<first goal>-<first>-<later>`.
    pub fn name(&self) -> String {
        self.resolved().map_or_else(|| "random".to_owned(), |c| c.name())
    }

    fn validate(&self) -> Result<(), Error> {
        let learned = self.resolved();
        let uses = |c| learned.is_some_and(|l| l.first == c || l.later == c);
        if self.rlc_policy.is_some() && !uses(tread_policy::Controller::Rlc) {
            return Err(Error::config("expansion.rlc_policy", "is given, but no plan of this expansion uses the RLC"));
        }
        if self.slc_policy.is_some() && !uses(tread_policy::Controller::Slc) {
            return Err(Error::config("expansion.slc_policy", "is given, but no plan of this expansion uses the SLC"));
        }
        let goalless = |c| matches!(c, tread_policy::Controller::Random | tread_policy::Controller::Bang);
        if self.first_goal.is_some() && learned.is_none_or(|l| goalless(l.first)) {
            return Err(Error::config(
                "expansion.first_goal",
                "is given, but the first plan is random or bang-bang controls, which have no goal",
            ));
        }
        Ok(())
    }
}

/// When a run stops: whichever limit comes first. The default is [`DEFAULT_TIME_SECS`], and
/// always a memory budget ([`Budget::memory_mib`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    /// Iteration budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iterations: Option<u64>,
    /// Wall-time budget (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_secs: Option<f64>,
    /// Stop at the first solution.
    #[serde(default)]
    pub first_solution: bool,
    /// Memory budget (MiB) of what the planner holds (its tree, per-node data, stores,
    /// neighbour index and recorder's buffers, by its own count): at it the planner first reclaims
    /// the nodes that cannot help ([`Budget::reclaim`]), and stops growing when that frees too
    /// little; the run then ends with its best solution (stop reason `memory`). `None`:
    /// [`default_memory_mib`], 1 GiB (or half the machine's memory where that is less).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_memory_mib: Option<f64>,
    /// When the planner gives back the nodes that can no longer lead to a cheaper solution
    /// ([`tread_plan::Reclaim`]: `off`, `at_bound`, the default, or `always`).
    #[serde(default, skip_serializing_if = "is_default_reclaim")]
    pub reclaim: tread_plan::Reclaim,
}

pub(crate) fn is_default_reclaim(r: &tread_plan::Reclaim) -> bool {
    *r == tread_plan::Reclaim::default()
}

/// Longest memory budget (MiB): 1 TiB.
pub const MAX_MEMORY_MIB: f64 = 1_048_576.0;

/// The most one run's planner holds by default (MiB): 1 GiB, about a million nodes of a
/// learned first-order drive. On a 1024² city a run filled it in 48 minutes, and its cost had
/// stopped falling after 5 (the soak in `docs/performance.md`), so a run left overnight ends
/// at the bound with its best solution instead of growing for hours.
pub const DEFAULT_RUN_MEMORY_MIB: f64 = 1024.0;

/// The memory budget of a run that sets none (MiB): [`DEFAULT_RUN_MEMORY_MIB`], or the
/// machine's share ([`machine_share_mib`]) where that is smaller.
pub fn default_memory_mib() -> f64 {
    DEFAULT_RUN_MEMORY_MIB.min(machine_share_mib())
}

/// What tread's runs may hold together (MiB): half the machine's physical memory (Linux's
/// `MemTotal`), or 4 096 MiB where it cannot be read. Half, so that runs stop with their best
/// solutions before the kernel's out-of-memory killer ends them (and loses them), with the
/// other half left to the rest of the machine; [`crate::experiment`]'s sweeps divide it between
/// the runs they start side by side.
pub fn machine_share_mib() -> f64 {
    machine_memory_mib().map_or(4096.0, |m| (m / 2.0).floor())
}

/// The machine's physical memory (MiB), from `/proc/meminfo`; `None` where it cannot be read.
pub fn machine_memory_mib() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0).filter(|m| m.is_finite() && *m > 0.0)
}

/// Longest wall-time budget (s): a week.
pub const MAX_TIME_SECS: f64 = 7.0 * 24.0 * 3600.0;

impl Default for Budget {
    fn default() -> Self {
        Budget {
            iterations: None,
            time_secs: Some(DEFAULT_TIME_SECS),
            first_solution: false,
            max_memory_mib: None,
            reclaim: Default::default(),
        }
    }
}

impl Budget {
    /// Stop after `n` iterations.
    pub fn iterations(n: u64) -> Self {
        Budget { iterations: Some(n), time_secs: None, ..Budget::default() }
    }

    /// Stop after `secs` seconds.
    pub fn time_secs(secs: f64) -> Self {
        Budget { time_secs: Some(secs), ..Budget::default() }
    }

    /// The limits a user gave (flags, keyword arguments), with tread's [`DEFAULT_TIME_SECS`]
    /// where neither an iteration nor a time budget is given.
    pub fn given(iterations: Option<u64>, time_secs: Option<f64>, first_solution: bool) -> Self {
        match (iterations, time_secs) {
            (None, None) => Budget { first_solution, ..Budget::default() },
            _ => Budget { iterations, time_secs, first_solution, ..Budget::default() },
        }
    }

    /// The same budget with a memory budget of `mib` (`None`: the default).
    pub fn with_memory_mib(mut self, mib: Option<f64>) -> Self {
        self.max_memory_mib = mib;
        self
    }

    /// The same budget reclaiming by `policy`.
    pub fn with_reclaim(mut self, policy: tread_plan::Reclaim) -> Self {
        self.reclaim = policy;
        self
    }

    /// The memory budget in MiB: the one given, else [`default_memory_mib`].
    pub fn memory_mib(&self) -> f64 {
        self.max_memory_mib.unwrap_or_else(default_memory_mib)
    }

    fn validate(&self) -> Result<(), Error> {
        if let Some(t) = self.time_secs {
            if !(t.is_finite() && t > 0.0 && t <= MAX_TIME_SECS) {
                return Err(Error::config(
                    "budget.time_secs",
                    format!(
                        "is {}; a time budget is a finite number of seconds in (0, {MAX_TIME_SECS}] (0 would plan nothing)",
                        num(t)
                    ),
                ));
            }
        }
        if self.iterations == Some(0) {
            return Err(Error::config(
                "budget.iterations",
                "is 0; an iteration budget is at least 1 (0 would plan nothing)",
            ));
        }
        if let Some(m) = self.max_memory_mib {
            if !(m.is_finite() && m > 0.0 && m <= MAX_MEMORY_MIB) {
                return Err(Error::config(
                    "budget.max_memory_mib",
                    format!(
                        "is {}; a memory budget is a finite number of MiB in (0, {MAX_MEMORY_MIB}] (0 would plan nothing)",
                        num(m)
                    ),
                ));
            }
        }
        if self.iterations.is_none() && self.time_secs.is_none() && !self.first_solution {
            return Err(Error::config(
                "budget",
                "sets no limit: give iterations, time_secs or first_solution (a run would never stop)",
            ));
        }
        Ok(())
    }

    /// The planner's stop condition (checked by [`RunConfig::validate`] first).
    pub fn stop_condition(&self) -> tread_plan::StopCondition {
        tread_plan::StopCondition {
            max_iterations: self.iterations,
            max_time: self.time_secs.map(std::time::Duration::from_secs_f64),
            first_solution: self.first_solution,
            cancel: None,
            max_memory_bytes: Some((self.memory_mib() * 1_048_576.0) as usize),
            reclaim: self.reclaim,
            share: None,
        }
    }
}
