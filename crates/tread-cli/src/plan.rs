//! `tread plan`: one planning run, summarised, drawn and recorded.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Context, Result};
use tread::dynobench::DynobenchSolution;
use tread::plan::{EventLog, NodeId, Observer, Tree};
use tread::{
    Budget, ControllerSpec, ExpansionKind, ExpansionSpec, FirstGoal, Heuristic, PlannerConfig, Query, RunConfig,
    RunOutput, SceneViews, Setup, WorldSpec,
};

/// Arguments of `tread plan`.
#[derive(clap::Args, Clone)]
pub struct Args {
    /// Robot: built-in (first-order, second-order, segway) or an MJCF file [default:
    /// first-order; a scene's own robot with --scene].
    #[arg(long)]
    robot: Option<String>,
    /// Obstacle map: a `.map` file, `city:SEED[:SIZE]` or a narrow-passage problem
    /// `passage:KIND:WIDTH[:SEED]` (KIND door, slot, alley or rooms; the opening WIDTH × the
    /// robot's width; its own start and goal).
    #[arg(long, default_value = tread::config::DEFAULT_MAP)]
    map: String,
    /// A MuJoCo scene instead of a map: `corridor`, `pillars`, `gap`, or the terrains `ridge`,
    /// `valley`, `bumps` (the Segway's built-in scenes) or a scene MJCF file. The robot is the
    /// scene's (simulated with its obstacles and ground), the grid is derived from the scene's
    /// geoms, and the start and goal default to the scene's.
    #[arg(long, conflicts_with_all = ["costmap"])]
    scene: Option<String>,
    /// A dynobench problem file (`envs/<model>/<name>.yaml`) instead of a map: its boxes and
    /// spheres, `min`/`max` bounding the robot's centre, its robot type (the robot, unless
    /// --robot gives one) and its start and goal pose (reached to --goal-tolerance).
    #[arg(long, conflicts_with_all = ["scene", "costmap", "start", "problems"])]
    problem: Option<PathBuf>,
    /// The goal pose's tolerance in the robot's weighted distance (‖Δp‖ + 0.5·|Δθ| …) [default:
    /// dynobench's 0.03]; for a dynobench problem or a --goal with a heading.
    #[arg(long, allow_negative_numbers = true)]
    goal_tolerance: Option<f64>,
    /// Plan to the paper's goal disc (the robot's tread:goal_radius, any heading) even where the
    /// goal is a pose.
    #[arg(long)]
    disc_goal: bool,
    /// Optimise every new best solution (tightening, shortcuts and the controller's pursuits of
    /// the solution's path and of the world's routes to the goal, all by forward propagation,
    /// within their share of the run's propagation steps): `on`, or `off` for the tree's
    /// solutions as in the paper [default: on, the run configuration's].
    #[arg(long, value_parser = ["on", "off"])]
    optimise: Option<String>,
    /// What branch-and-bound prunes with while the optimiser works: `optimised` (the optimised
    /// cost goes back into the planner) or `tree` (the tree keeps its own best, and every
    /// solution it finds is optimised) [default: the run configuration's]
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(tread_plan::PruneWith::ALL.map(tread_plan::PruneWith::name)))]
    prune_with: Option<String>,
    /// Gate edges through passages too narrow to turn in: from a node near one, one more Blossom
    /// edge that reaches the passage's next gate pose aligned (Levenberg–Marquardt over forward
    /// propagation): `on`, or `off` for the paper's expansions as they were [default: on]
    #[arg(long, value_parser = ["on", "off"])]
    gates: Option<String>,
    /// Cost map instead of an obstacle map: PGM/PNG or `terrain:SEED[:SIZE]` (cost = ∫exp(K c) dt).
    #[arg(long)]
    costmap: Option<String>,
    /// Metres per cell.
    #[arg(long, allow_negative_numbers = true, default_value_t = tread::config::DEFAULT_RESOLUTION_M)]
    resolution: f64,
    /// Start "x,y,theta" (with --goal); default: a generated problem.
    #[arg(long, allow_hyphen_values = true, requires = "goal")]
    start: Option<String>,
    /// Goal "x,y".
    #[arg(long, allow_hyphen_values = true, requires = "start")]
    goal: Option<String>,
    /// A problem set (JSON from `tread world problems`) to take the problem from.
    #[arg(long, conflicts_with = "start")]
    problems: Option<PathBuf>,
    /// Index of the problem in the set (or in the generated set). With --scene: 0 is the
    /// scene's own problem, N >= 1 problem N - 1 of the set generated on its grid (an
    /// experiment's problem N).
    #[arg(long, allow_negative_numbers = true, default_value_t = 0)]
    index: usize,
    /// Seed of the generated problem set.
    #[arg(long, default_value_t = tread::config::DEFAULT_PROBLEM_SEED)]
    problem_seed: u64,
    /// Planner; --list-params lists its tunables, --set sets them.
    #[arg(
        long,
        default_value_t = PlannerConfig::default().kind,
        value_parser = clap::builder::PossibleValuesParser::new(tread::planners::names())
    )]
    planner: String,
    /// Set one of the planner's tunables, NAME=VALUE (repeatable: `--set blossom=8 --set
    /// prune=true`); the rest keep their declared defaults.
    #[arg(long = "set", value_name = "NAME=VALUE", allow_hyphen_values = true)]
    set: Vec<String>,
    /// List the planner's tunables (name, type, default, range, what it does) and exit.
    #[arg(long)]
    list_params: bool,
    /// Expansion: auto (rlc when the robot has a learned controller, random otherwise, with a
    /// note), random (random controls), rlc (the learned RL controller toward local goals: φ
    /// first, random ones after) or slc (the supervised controller, the same way). The ablation
    /// flags below override parts of it.
    #[arg(long, default_value_t = ExpansionKind::default(), value_parser = |s: &str| ExpansionKind::from_name(s))]
    expansion: ExpansionKind,
    /// Ablation: the first Blossom plan's local goal: pursued (φ read again at every decision,
    /// RLC's default), informed (φ at the node, fixed: the paper's) or random.
    #[arg(long)]
    first_goal: Option<String>,
    /// Ablation: the first plan's controller, rlc, slc, random or bang (a corner of the control
    /// bounds held long).
    #[arg(long)]
    first: Option<String>,
    /// The later Blossom plans' controller, rlc, slc, random or bang (a corner of the control
    /// bounds held long) [default: the expansion's, or the one the controller's card measured
    /// best].
    #[arg(long)]
    later: Option<String>,
    /// RL policy card: a card file, or `shipped:NAME` for another shipped card of the robot, such
    /// as the Segway's `shipped:sac_terrain` (trained on terrain) (default: the shipped SAC policy
    /// of the robot).
    #[arg(long)]
    rlc_policy: Option<PathBuf>,
    /// SLC policy card (default: the shipped SLC of the robot).
    #[arg(long)]
    slc_policy: Option<PathBuf>,
    /// Ordering heuristic: field (medial axis or Theta*, the paper's) or euclidean.
    #[arg(long, default_value_t = Heuristic::default(), value_parser = |s: &str| Heuristic::from_name(s))]
    heuristic: Heuristic,
    /// Iteration budget.
    #[arg(long, allow_negative_numbers = true)]
    iterations: Option<u64>,
    /// Wall-time budget (s; with neither budget: 5 s, tread's default).
    #[arg(long, allow_negative_numbers = true)]
    time: Option<f64>,
    /// Stop at the first solution.
    #[arg(long)]
    first_solution: bool,
    /// Memory budget (MiB) of what the planner holds (its tree, node data, stores, neighbour
    /// index, recorder): at it the planner reclaims the nodes that cannot help (--reclaim),
    /// and the run stops with its best solution when that frees too little [default: 1024, or
    /// half the machine's memory where that is less]
    #[arg(long, allow_negative_numbers = true)]
    max_memory_mib: Option<f64>,
    /// When the planner gives back the nodes that can no longer lead to a cheaper solution
    /// (g + admissible bound >= the best cost): off, at_bound (at the memory budget; the
    /// default), or always (also whenever the tree has grown by half)
    #[arg(long, value_parser = clap::builder::PossibleValuesParser::new(tread_plan::Reclaim::ALL.map(tread_plan::Reclaim::name)))]
    reclaim: Option<String>,
    /// Planner seed.
    #[arg(long, default_value_t = tread::config::DEFAULT_SEED)]
    seed: u64,
    /// Clearance (m) the robot keeps from obstacles on top of its footprint (default: the
    /// robot's tread:safety_margin, 0 unless its MJCF sets one).
    #[arg(long, allow_negative_numbers = true)]
    safety_margin: Option<f64>,
    /// Threads (default: every core). The trees are the same whatever the number. Several
    /// trees (--set trees=N, a portfolio; DIRT with the learned controller on an analytic drive
    /// toward a goal region grows 2, with --optimise off, unless told otherwise) run a thread each,
    /// taking turns when there are fewer threads; the threads left over propagate a tree's
    /// rounds (--set round=N) and a simulator's Blossoms.
    #[arg(long)]
    threads: Option<usize>,
    /// Print the summary as JSON (with the solution: plan, states, cost, config).
    #[arg(long)]
    json: bool,
    /// Write the solution to this file: `.json` (robot, world, query, plan, the state at every
    /// planner step, cost, lower bound, seed and config; `tread propagate --plan-file` replays
    /// it) or `.csv` (the states).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A run configuration (TOML or JSON, as `tread::RunConfig`) instead of the flags above.
    #[arg(long, conflicts_with_all = ["scene", "costmap", "start", "problems"])]
    config: Option<PathBuf>,
    /// Print the run configuration the flags make (TOML) and exit.
    #[arg(long)]
    print_config: bool,
    /// Draw the map, tree and solution to this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Longer side of the PNG in pixels.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(16..=16_384))]
    png_size: u32,
    /// Record the map, field, growing tree and solution to this rerun file (.rrd). A scene adds a
    /// 3D view: the robot's bodies along the solution, the tree on the floor.
    #[arg(long)]
    record: Option<PathBuf>,
    /// With --scene: draw the 3D view (obstacles, the robot's bodies along the solution, the tree
    /// projected on the floor) to this PNG.
    #[arg(long)]
    png_3d: Option<PathBuf>,
}

struct Progress {
    bar: crate::progress::Reporter,
    /// For the recording, when there is one.
    events: Option<EventLog>,
}

impl Observer for Progress {
    fn reads_edge_poses(&self) -> bool {
        false
    }
    // the recording's events count toward the memory budget
    fn held_bytes(&self) -> usize {
        self.events.as_ref().map_or(0, Observer::held_bytes)
    }
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        if let Some(e) = &mut self.events {
            e.node_added(tree, node, iteration);
        }
    }
    fn solution_improved(&mut self, tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.bar.advance(iteration, Some(format!("best {cost:.1}")));
        if let Some(e) = &mut self.events {
            e.solution_improved(tree, node, cost, iteration);
        }
    }
    fn reclaimed(&mut self, tree: &Tree, remap: &tread::plan::Remap) {
        if let Some(e) = &mut self.events {
            e.reclaimed(tree, remap);
        }
    }
    fn tree_replaced(&mut self, tree: &Tree, events: &EventLog) {
        if let Some(e) = &mut self.events {
            e.tree_replaced(tree, events);
        }
    }
    fn iteration_done(&mut self, iteration: u64, _nodes: usize) {
        if iteration.is_multiple_of(256) {
            self.bar.advance(iteration, None);
        }
    }
}

fn parse(s: &str, n: usize, what: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| t.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("{what}: {s:?}"))?;
    if v.len() != n {
        bail!("{what} takes {n} comma-separated numbers, got {s:?}");
    }
    Ok(v)
}

fn controller(s: &Option<String>, flag: &str) -> Result<Option<ControllerSpec>> {
    s.as_deref()
        .map(|name| {
            ControllerSpec::from_name(name)
                .ok_or_else(|| anyhow!("{flag} is one of {}, not {name:?}", ControllerSpec::names()))
        })
        .transpose()
}

impl Args {
    /// The planner (`--planner`) with the tunables `--set` sets.
    fn planner(&self) -> Result<PlannerConfig> {
        let mut planner = PlannerConfig::from_name(&self.planner)?;
        for item in &self.set {
            let Some((name, value)) = item.split_once('=') else {
                bail!(
                    "--set takes NAME=VALUE (a tunable of the {} planner; --list-params lists them), not {item:?}",
                    planner.name()
                );
            };
            planner = planner.with(name.trim(), tread::planners::parse_value(value.trim()));
        }
        Ok(planner)
    }

    /// The run configuration the flags describe.
    pub(crate) fn run_config(&self) -> Result<RunConfig> {
        if let Some(path) = &self.config {
            let text = std::fs::read_to_string(path).with_context(|| format!("--config {}", path.display()))?;
            return RunConfig::parse(&text).with_context(|| format!("--config {}", path.display()));
        }
        let world = match (&self.scene, &self.costmap) {
            _ if self.problem.is_some() => WorldSpec::Dynobench { path: self.problem.clone().expect("checked") },
            (Some(sc), _) => WorldSpec::Scene { scene: sc.clone() },
            (None, Some(spec)) => match WorldSpec::parse(spec, self.resolution)? {
                w @ (WorldSpec::CostMap { .. } | WorldSpec::Terrain { .. }) => w,
                _ => WorldSpec::CostMap { path: spec.into(), resolution_m: self.resolution },
            },
            (None, None) => match WorldSpec::parse(&self.map, self.resolution)? {
                w @ (WorldSpec::Map { .. } | WorldSpec::City { .. } | WorldSpec::Passage { .. }) => w,
                _ => bail!(
                    "--map takes a .map file, city:SEED[:SIZE] or passage:KIND:WIDTH[:SEED], not {:?} (cost maps: --costmap, scenes: --scene)",
                    self.map
                ),
            },
        };
        let query = match (&self.start, &self.goal, &self.problems) {
            (Some(s), Some(g), _) => {
                let s = parse(s, 3, "--start")?;
                let g = match parse(g, 3, "--goal") {
                    Ok(g) => g,
                    Err(_) => parse(g, 2, "--goal").context("--goal takes x,y (a disc) or x,y,theta (a pose)")?,
                };
                Some(match g[..] {
                    [gx, gy, gth] => Query::Pose { start: [s[0], s[1], s[2]], goal: [gx, gy, gth] },
                    _ => Query::Given { start: [s[0], s[1], s[2]], goal: [g[0], g[1]] },
                })
            }
            (_, _, Some(path)) => Some(Query::File { path: path.clone(), index: self.index }),
            // a scene's problem N >= 1 is problem N - 1 of the set generated on its grid, as in
            // an experiment (problem 0 is its own)
            _ if self.scene.is_some() => Query::of_scene(self.index, self.problem_seed),
            _ if (self.problem.is_some() || matches!(world, WorldSpec::Passage { .. })) && self.index == 0 => None,
            _ => Some(Query::Generated { index: self.index, seed: self.problem_seed }),
        };
        let planner = self.planner()?;
        let first_goal = self
            .first_goal
            .as_deref()
            .map(|g| {
                FirstGoal::from_name(g).ok_or_else(|| anyhow!("--first-goal is pursued, informed or random, not {g:?}"))
            })
            .transpose()?;
        let expansion = ExpansionSpec {
            kind: self.expansion,
            first_goal,
            first: controller(&self.first, "--first")?,
            later: controller(&self.later, "--later")?,
            rlc_policy: self.rlc_policy.clone(),
            slc_policy: self.slc_policy.clone(),
            // what scripts/train writes, run from the source tree's root
            policy_dirs: vec![PathBuf::from(tread::config::TRAINED_POLICY_DIR)],
            // clap takes only on or off
            gates: self.gates.as_deref().map_or(tread::config::DEFAULT_GATES, |g| g == "on"),
        };
        let budget = Budget::given(self.iterations, self.time, self.first_solution)
            .with_memory_mib(self.max_memory_mib)
            .with_reclaim(self.reclaim.as_deref().and_then(tread_plan::Reclaim::from_name).unwrap_or_default());
        Ok(RunConfig {
            robot: self.robot.clone(),
            world,
            query,
            planner,
            expansion,
            heuristic: self.heuristic,
            budget,
            seed: self.seed,
            safety_margin_m: self.safety_margin,
            goal_tolerance: self.goal_tolerance,
            disc_goal: self.disc_goal,
            threads: self.threads,
            optimise: self.optimise.as_deref().map(tread::Optimise::from_name).transpose()?.unwrap_or_default(),
            prune_with: self.prune_with.as_deref().and_then(tread_plan::PruneWith::from_name).unwrap_or_default(),
        })
    }
}

pub(crate) fn run(args: Args) -> Result<()> {
    if args.list_params {
        return list_params(&args.planner()?);
    }
    let cfg = args.run_config()?;
    if args.print_config {
        out!("{}", toml::to_string(&cfg).context("the configuration as TOML")?);
        return Ok(());
    }
    check_out_path(&args)?;
    let setup = Setup::new(cfg)?;
    for note in setup.notes() {
        eprintln!("note: {note}");
    }
    let scene = setup.world().scene.clone();
    if args.png_3d.is_some() && scene.is_none() {
        bail!("--png-3d draws a MuJoCo scene: give --scene");
    }
    let robot = setup.robot().clone();
    let sys = robot.system.clone();
    let medial = setup.medial_axis();
    // created before planning, so that a path that cannot be written fails at once; the run is
    // logged into it when it ends (from the events logged meanwhile), as `tread.record` does
    let mut recorder = match &args.record {
        Some(path) => {
            Some(tread_rerun::Recorder::create(path).with_context(|| format!("recording to {}", path.display()))?)
        }
        None => None,
    };
    let stop = setup.config().budget;
    let bar = crate::progress::Reporter::new(
        "planning",
        "iterations",
        stop.iterations.unwrap_or(0),
        "{spinner} {pos}/{len} iterations {per_sec} {msg} [{elapsed}]",
        args.json,
    )?;
    let cancel = crate::interrupt_flag();
    let mut obs = Progress { bar, events: recorder.as_ref().map(|_| EventLog::default()) };
    let out = setup.run_config(setup.config(), &mut obs, Some(cancel.clone()))?;
    obs.bar.finish();
    if let (Some(mut r), Some(events)) = (recorder.take(), &obs.events) {
        r.log_run(&setup, &out, events)?;
        r.finish()?;
    }
    let replay = out.solution.as_ref().map(|s| &s.trajectory);
    let path_poses: Option<Vec<tread::core::Pose2>> = replay.map(|t| t.states().map(|s| sys.pose(s)).collect());
    let views = match &scene {
        Some(sc) if args.png_3d.is_some() => Some(SceneViews::new(&robot, sc, replay)?),
        _ => None,
    };
    write_pictures(&args, &setup, &out, views.as_ref(), path_poses.as_deref(), medial.as_deref())?;
    let file = out.solution_file(&setup);
    let (dyno, feasibility) = DynobenchSolution::checked_run(&setup, &out)?.unzip();
    if let (Some(path), Some(f)) = (&args.out, &file) {
        write_solution(path, &setup, f, dyno.as_ref().zip(feasibility.as_ref()))?;
    }
    if let Some(f) = &feasibility {
        if !args.json {
            outln!(
                "dynobench    {}: start {:.4}, goal {:.4}, jump {:.2e}, collision {:.4}, bounds {:.2e} / {:.2e}",
                if f.feasible() { "feasible" } else { "NOT feasible" },
                f.start_distance,
                f.goal_distance,
                f.max_jump,
                f.max_collision,
                f.x_bound_distance,
                f.u_bound_distance
            );
        }
    }
    report(&args, &setup, &out, file.as_ref(), feasibility.as_ref());
    if out.outcome.stop == tread_plan::StopReason::Memory {
        eprintln!(
            "stopped at the memory budget: the planner held {:.1} MiB of its {} MiB (--max-memory-mib), after reclaiming {} nodes that could not help; the results are what was found until then",
            out.outcome.peak_held_bytes as f64 / 1_048_576.0,
            out.config.budget.memory_mib(),
            out.outcome.reclaimed.nodes
        );
    }
    if out.solution.is_none() && !args.json {
        eprintln!("no solution within the budget");
    }
    if cancel.load(std::sync::atomic::Ordering::SeqCst) {
        eprintln!("interrupted after {} iterations; the results above are what was found", out.outcome.iterations);
        std::process::exit(130);
    }
    Ok(())
}

/// `--list-params`: the planner's declared tunables.
fn list_params(planner: &PlannerConfig) -> Result<()> {
    let entry = planner.entry()?;
    outln!("{}: {}", entry.name(), entry.summary());
    let params = entry.params();
    let width = params.iter().map(|p| p.name.len()).max().unwrap_or(0);
    for p in &params {
        let range = p.range.as_deref().map(|r| format!(" in {r}")).unwrap_or_default();
        outln!("  {:width$}  {}, default {}{range}", p.name, p.kind, p.default);
        outln!("  {:width$}  {}", "", p.doc);
    }
    if params.is_empty() {
        outln!("  (no tunables)");
    }
    Ok(())
}

/// Refuses an `--out` path of a format the solution is not written in, before planning.
fn check_out_path(args: &Args) -> Result<()> {
    if let Some(out) = &args.out {
        let ext = out.extension().and_then(|e| e.to_str()).unwrap_or("");
        if ext == "yaml" && args.problem.is_none() {
            bail!("--out {}: dynobench's .yaml solution format is for --problem runs", out.display());
        }
        if ext != "json" && ext != "csv" && ext != "yaml" {
            bail!(
                "--out {}: the solution is written as .json, .csv or (with --problem) dynobench's .yaml",
                out.display()
            );
        }
    }
    Ok(())
}

/// The pictures a run asked for: `--png-3d` (a scene's 3D view) and `--png` (the plan on its
/// map or cost map).
fn write_pictures(
    args: &Args,
    setup: &Setup,
    out: &tread::RunOutput,
    views: Option<&SceneViews>,
    path_poses: Option<&[tread::core::Pose2]>,
    medial: Option<&tread::world::MedialAxisField>,
) -> Result<()> {
    let goal = setup.problem().goal;
    if let (Some(png), Some(v)) = (&args.png_3d, views) {
        // the robot every ~1 s along the solution, and at its end
        let step = v.frames.get(1).map_or(1.0, |f| f.0 - v.frames[0].0);
        let every = ((1.0 / step).round() as usize).max(1);
        let mut snapshots: Vec<Vec<tread::core::Pose3>> = v.frames.iter().step_by(every).map(|f| f.1.clone()).collect();
        if let Some(last) = v.frames.last() {
            if (v.frames.len() - 1) % every != 0 {
                snapshots.push(last.1.clone());
            }
        }
        let view = tread_pictures::Scene3d {
            workspace: v.workspace,
            obstacles: &v.obstacles,
            robot: &v.robot,
            snapshots: &snapshots,
            tree: Some(&out.outcome.tree),
            solution: path_poses,
            goal: Some((goal.x, goal.y, goal.radius_m)),
            ground: v.ground.as_ref(),
        };
        let (canvas, _) = tread_pictures::scene_3d_picture(&view, &tread_pictures::Camera::default(), args.png_size);
        canvas.save(png).with_context(|| format!("writing {}", png.display()))?;
    }
    if let Some(png) = &args.png {
        let grid = setup.world().checker.grid();
        let terrain = setup.world().ground_cells();
        let bg = match (&setup.world().costmap, &terrain) {
            (Some(m), _) => tread_pictures::Background::Costs(m),
            (None, Some((heights, patch))) => tread_pictures::Background::Terrain { grid, heights, patch },
            (None, None) => tread_pictures::Background::Obstacles(grid, medial),
        };
        tread_pictures::plan_picture(
            bg,
            &out.outcome.tree,
            path_poses,
            setup.robot().system.footprint(),
            &goal,
            args.png_size,
        )
        .save(png)
        .with_context(|| format!("writing {}", png.display()))?;
    }
    Ok(())
}

/// Writes the solution to `path`: JSON, the states as CSV, or dynobench's YAML (with its
/// feasibility) by the extension.
fn write_solution(
    path: &std::path::Path,
    setup: &Setup,
    f: &tread::SolutionFile,
    dynobench: Option<(&DynobenchSolution, &tread::world::dynobench::Feasibility)>,
) -> Result<()> {
    match path.extension().and_then(|e| e.to_str()) {
        Some("csv") => f.write_states_csv(path)?,
        Some("yaml") => {
            let (sol, feas) = dynobench.expect("a dynobench run (checked before planning)");
            tread::write_atomically(path, sol.to_yaml(setup.robot(), feas)?.as_bytes())?;
        }
        _ => f.write_json(path)?,
    }
    Ok(())
}

/// What both the text report and the JSON summary of a run say, computed once.
struct Figures<'a> {
    o: &'a tread_plan::Outcome,
    first: Option<&'a tread_plan::TraceRow>,
    cost: Option<f64>,
    lower: f64,
    ips: f64,
    cfg: &'a tread::RunConfig,
    map: String,
    robot: &'a str,
    expansion: String,
    blossom: Option<usize>,
}

impl<'a> Figures<'a> {
    fn of(setup: &'a Setup, out: &'a RunOutput) -> Self {
        let o = &out.outcome;
        let cfg = &out.config;
        Figures {
            o,
            first: o.first_solution(),
            cost: out.solution.as_ref().map(|s| s.cost),
            lower: out.lower_bound,
            ips: o.iterations as f64 / o.elapsed_secs.max(1e-9),
            cfg,
            map: setup.world().label(),
            robot: setup.robot().system.name(),
            expansion: cfg.expansion.name(),
            blossom: cfg
                .planner
                .resolved()
                .ok()
                .and_then(|t| t.get("blossom").and_then(toml::Value::as_integer))
                .and_then(|b| usize::try_from(b).ok()),
        }
    }
}

/// The run's summary as `tread plan --json` prints it.
fn json_summary(
    setup: &Setup,
    out: &tread::RunOutput,
    file: Option<&tread::SolutionFile>,
    feasibility: Option<&tread::world::dynobench::Feasibility>,
) -> serde_json::Value {
    let Figures { o, first, cost, lower, ips, cfg, map, robot, expansion, blossom } = Figures::of(setup, out);
    serde_json::json!({
        "robot": robot, "map": map, "planner": cfg.planner.name(), "blossom": blossom, "expansion": expansion, "seed": cfg.seed,
        "safety_margin_m": setup.world().checker.safety_margin_m(),
        "collision_tolerance_m": setup.world().checker.tolerance_m(),
        "solved": cost.is_some(), "cost": cost, "lower_bound": lower, "cost_over_lower_bound": cost.map(|c| c / lower),
        "dynamic_lower_bound": setup.dynamic_lower_bound(),
        "cost_over_dynamic_lower_bound": cost.map(|c| c / setup.dynamic_lower_bound()),
        "first_solution_secs": first.map(|f| f.time_secs), "first_solution_iteration": first.map(|f| f.iteration),
        "iterations": o.iterations, "nodes": o.tree.len(), "propagations": o.propagations,
        "stop": o.stop, "peak_held_bytes": o.peak_held_bytes, "max_memory_mib": cfg.budget.memory_mib(),
        "reclaimed": o.reclaimed,
        "finisher_attempts": o.finishes.attempts, "finisher_successes": o.finishes.successes,
        "finisher_skipped": o.finishes.skipped,
        "optimiser": o.optimiser,
        "plan_secs": o.elapsed_secs, "preprocess_secs": setup.preprocess_secs(), "iterations_per_sec": ips,
        "trace": o.trace, "solution": file, "config": cfg,
        "dynobench": feasibility.map(|f| serde_json::json!({"feasible": f.feasible(), "figures": f})),
    })
}

fn report(
    args: &Args,
    setup: &Setup,
    out: &RunOutput,
    file: Option<&tread::SolutionFile>,
    feasibility: Option<&tread::world::dynobench::Feasibility>,
) {
    let Figures { o, first, cost, lower, ips, cfg, map, robot, expansion, blossom } = Figures::of(setup, out);
    if args.json {
        outln!("{}", json_summary(setup, out, file, feasibility));
        return;
    }
    outln!("robot        {robot} on {map}");
    match blossom {
        Some(b) => {
            outln!("planner      {} (Blossom {b}) with {expansion} expansion, seed {}", cfg.planner.name(), cfg.seed)
        }
        None => outln!("planner      {} with {expansion} expansion, seed {}", cfg.planner.name(), cfg.seed),
    }
    let checker = &setup.world().checker;
    outln!(
        "collision    exact along the motion, safety margin {} m, tolerance {} m",
        checker.safety_margin_m(),
        checker.tolerance_m()
    );
    match cost {
        Some(c) => {
            outln!("solved       yes: cost {c:.2}, {:.2} x the lower bound {lower:.2}", c / lower);
            let dynamic = setup.dynamic_lower_bound();
            if dynamic > lower {
                outln!("             {:.2} x the bound with the robot's acceleration, {dynamic:.2}", c / dynamic);
            }
            if let Some(f) = first {
                outln!("first        after {:.3} s, {} iterations (cost {:.2})", f.time_secs, f.iteration, f.best_cost);
            }
        }
        None => outln!("solved       no (lower bound {lower:.2})"),
    }
    outln!(
        "tree         {} nodes, {} propagations, {:.1} MiB held at most",
        o.tree.len(),
        o.propagations,
        o.peak_held_bytes as f64 / 1_048_576.0
    );
    if o.reclaimed.reclaims > 0 {
        outln!(
            "reclaimed    {} nodes in {} passes (they could not lead to a cheaper solution)",
            o.reclaimed.nodes,
            o.reclaimed.reclaims
        );
    }
    let f = &o.finishes;
    if f.attempts + f.skipped > 0 {
        let skipped = if f.skipped > 0 {
            format!(" ({} more not tried: its share of the steps was spent)", f.skipped)
        } else {
            String::new()
        };
        outln!("finisher     reached the goal pose from {} of {} region nodes{skipped}", f.successes, f.attempts);
    }
    let op = &o.optimiser;
    if op.solutions > 0 {
        let gain = match (Some(o.tree_best_cost).filter(|c| c.is_finite()), o.solution.as_ref()) {
            (Some(t), Some(s)) if s.cost < t - 1e-9 => format!(", {:.2} -> {:.2}", t, s.cost),
            _ => String::new(),
        };
        outln!(
            "optimiser    {} of {} rounds kept ({} of {} tightenings, {} of {} pursuits, {} of {} along routes) over {} solutions{gain}",
            op.improvements,
            op.rounds,
            op.tightened,
            op.tighten_attempts,
            op.pursued,
            op.pursuits,
            op.routed,
            op.route_pursuits,
            op.solutions
        );
    }
    outln!(
        "time         {:.3} s planning ({ips:.0} iterations/s), {:.3} s preprocessing",
        o.elapsed_secs,
        setup.preprocess_secs()
    );
    if let (Some(path), Some(_)) = (&args.out, file) {
        outln!("solution     written to {}", path.display());
    }
}
