//! `tread plan`: one planning run, summarised, drawn and recorded.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use tread_core::{Cost, CostToGo, Pose2, Validity};
use tread_plan::{
    Dirt, DirtParams, EuclideanCostToGo, Expansion, GoalRegion, NodeId, Observer, Outcome, Planner, Problem,
    RandomExpansion, Rrt, Sst, SstParams, StopCondition, Tree,
};
use tread_policy::{Controller, ExpansionConfig, FirstGoal, LearnedExpansion, PolicyModel};
use tread_systems::Robot;
use tread_world::{
    check_pose, lower_bound, lower_bound_on_cost_map, CollisionChecker, CostField, CostFieldCostToGo, CostMap,
    CostMapCost, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, OccupancyGrid, ProblemSet,
};

/// Arguments of `tread plan`.
#[derive(clap::Args, Clone)]
pub struct Args {
    /// Robot: built-in (first-order, second-order, segway) or an MJCF file.
    #[arg(long, default_value = "first-order")]
    robot: String,
    /// Obstacle map: a `.map` file or `city:SEED[:SIZE]`.
    #[arg(long, default_value = "city:1")]
    map: String,
    /// A MuJoCo scene instead of a map: `corridor`, `pillars`, `gap` (the Segway's built-in
    /// scenes) or a scene MJCF file. The robot is the scene's (simulated with its obstacles), the
    /// grid is derived from the scene's geoms, and the start and goal default to the scene's.
    #[arg(long, conflicts_with_all = ["costmap"])]
    scene: Option<String>,
    /// Cost map instead of an obstacle map: PGM/PNG or `terrain:SEED[:SIZE]` (cost = ∫exp(K c) dt).
    #[arg(long)]
    costmap: Option<String>,
    /// Metres per cell.
    #[arg(long, default_value_t = 1.0)]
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
    /// Index of the problem in the set (or in the generated set).
    #[arg(long, default_value_t = 0)]
    index: usize,
    /// Seed of the generated problem set.
    #[arg(long, default_value_t = 1)]
    problem_seed: u64,
    /// Planner: dirt, rrt or sst.
    #[arg(long, default_value = "dirt")]
    planner: String,
    /// Expansion: random (random controls), rlc (the learned RL controller toward local goals:
    /// φ first, random ones after) or slc (the supervised controller, the same way). The
    /// ablation flags below override parts of it.
    #[arg(long, default_value = "random")]
    expansion: String,
    /// Ablation: the first Blossom plan's local goal, informed (φ) or random.
    #[arg(long)]
    first_goal: Option<String>,
    /// Ablation: the first plan's controller, rlc, slc or random.
    #[arg(long)]
    first: Option<String>,
    /// Ablation: the later Blossom plans' controller, rlc, slc or random.
    #[arg(long)]
    later: Option<String>,
    /// RL policy card (default: the shipped SAC policy of the robot).
    #[arg(long)]
    rlc_policy: Option<PathBuf>,
    /// SLC policy card (default: the shipped SLC of the robot).
    #[arg(long)]
    slc_policy: Option<PathBuf>,
    /// Blossom number (DIRT).
    #[arg(long, default_value_t = 5)]
    blossom: usize,
    /// Ordering heuristic: field (medial axis or Theta*, the paper's) or euclidean.
    #[arg(long, default_value = "field")]
    heuristic: String,
    /// Iteration budget.
    #[arg(long)]
    iterations: Option<u64>,
    /// Wall-time budget (s).
    #[arg(long)]
    time: Option<f64>,
    /// Stop at the first solution.
    #[arg(long)]
    first_solution: bool,
    /// Planner seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Draw the map, tree and solution to this PNG.
    #[arg(long)]
    png: Option<PathBuf>,
    /// Longer side of the PNG in pixels.
    #[arg(long, default_value_t = 1024)]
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

/// The world of a run: validity, cost, heuristics and what to draw.
#[derive(Clone)]
struct World {
    checker: Arc<CollisionChecker>,
    costmap: Option<Arc<CostMap>>,
    name: String,
}

struct Progress<'a> {
    bar: ProgressBar,
    recorder: Option<&'a mut tread_rerun::Recorder>,
}

impl Observer for Progress<'_> {
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        if let Some(r) = self.recorder.as_deref_mut() {
            r.node_added(tree, node, iteration);
        }
    }
    fn solution_improved(&mut self, tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.bar.set_message(format!("best {cost:.1}"));
        if let Some(r) = self.recorder.as_deref_mut() {
            r.solution_improved(tree, node, cost, iteration);
        }
    }
    fn iteration_done(&mut self, iteration: u64, nodes: usize) {
        if iteration % 256 == 0 {
            self.bar.set_position(iteration);
        }
        if let Some(r) = self.recorder.as_deref_mut() {
            r.iteration_done(iteration, nodes);
        }
    }
}

/// A planning problem ready to solve, as `tread plan` and `tread bench` build it.
#[derive(Clone)]
pub(crate) struct Prepared {
    pub robot: Robot,
    world: World,
    pub problem: Problem,
    /// Lower bound on any solution's cost.
    pub lower: f64,
    medial: Option<Arc<MedialAxisField>>,
    pub preprocess_secs: f64,
    /// The MuJoCo scene, when the world is one.
    scene: Option<tread_systems::Scene>,
}

/// Builds the world, the query, the fields and the problem that `args` describe.
pub(crate) fn prepare(args: &Args) -> Result<Prepared> {
    let scene = args.scene.as_deref().map(load_scene_arg).transpose()?;
    let robot = match &scene {
        Some((r, _)) => r.clone(),
        None => crate::resolve_robot(&args.robot)?,
    };
    let sys = robot.system.clone();
    let fp = sys.footprint().clone();
    let gap = 0.25 * args.resolution.min(1.0);
    let world = if let Some((_, sc)) = &scene {
        let res = sc.resolution_m;
        let [x0, y0, x1, y1] = sc.workspace;
        if x0 != 0.0 || y0 != 0.0 {
            bail!("scene {}: tread:workspace must start at 0 0", sc.name);
        }
        let (w, h) = (((x1 / res).round() as usize).max(1), ((y1 / res).round() as usize).max(1));
        let grid = OccupancyGrid::from_fn(w, h, res, |x, y| sc.blocks_cell(x, y, res));
        World {
            checker: Arc::new(CollisionChecker::new(grid, &fp, 0.25 * res)),
            costmap: None,
            name: format!("scene:{}", sc.name),
        }
    } else {
        match &args.costmap {
            Some(spec) => {
                let m = Arc::new(crate::world::load_costmap(spec, args.resolution)?);
                World {
                    checker: Arc::new(CollisionChecker::new(m.impassable(), &fp, gap)),
                    costmap: Some(m),
                    name: spec.clone(),
                }
            }
            None => {
                let g = crate::world::load_map(&args.map, args.resolution)?;
                World { checker: Arc::new(CollisionChecker::new(g, &fp, gap)), costmap: None, name: args.map.clone() }
            }
        }
    };
    let frame = *world.checker.grid().frame();
    let (w, h) = frame.extent_m();
    // the query
    let scene_query = scene.as_ref().and_then(|(_, sc)| Some((sc.start?, sc.goal?)));
    let (start, goal_xy) = match (&args.start, &args.goal, &args.problems) {
        (None, None, None) if scene_query.is_some() => scene_query.expect("checked"),
        (Some(s), Some(g), _) => {
            let s = parse(s, 3, "--start")?;
            let g = parse(g, 2, "--goal")?;
            (Pose2::new(s[0], s[1], s[2]), (g[0], g[1]))
        }
        (_, _, Some(path)) => {
            let set = ProblemSet::load(path)?;
            let p = set
                .problems
                .get(args.index)
                .with_context(|| format!("{} has {} problems", path.display(), set.problems.len()))?;
            (p.start, (p.goal.x, p.goal.y))
        }
        _ => {
            let set = ProblemSet::generate(
                &world.checker,
                &world.name,
                args.index + 1,
                0.4 * w.max(h),
                fp.bounding_radius(),
                args.problem_seed,
            )?;
            let p = set.problems[args.index];
            (p.start, (p.goal.x, p.goal.y))
        }
    };
    check_pose(&world.checker, "start", &start)?;
    check_pose(&world.checker, "goal", &Pose2::new(goal_xy.0, goal_xy.1, 0.0))?;
    let goal = GoalRegion::new(goal_xy.0, goal_xy.1, robot.goal_radius_m);
    let validity: Arc<dyn Validity> = world.checker.clone();
    let mut problem = Problem::new(sys.clone(), validity, start, goal, [0.0, 0.0, w, h]);
    let v_max = sys.max_speed_mps();
    let learned = expansion_config(args)?.is_some();
    let t_pre = std::time::Instant::now();
    let mut medial = None;
    let lower;
    match &world.costmap {
        Some(m) => {
            let k = tread_world::DEFAULT_K;
            let cost: Arc<dyn Cost> = Arc::new(CostMapCost::new(m.clone(), k));
            problem.cost = cost;
            let c_min = m.costs().iter().copied().fold(1.0f32, f32::min);
            // admissible: the Euclidean time at the cheapest rate
            let rate_min = (k * f64::from(c_min)).exp();
            problem.bound =
                Arc::new(ScaledCostToGo { inner: EuclideanCostToGo { goal, v_max_mps: v_max }, scale: rate_min });
            if args.heuristic == "field" || learned {
                let field = Arc::new(CostField::on_cost_map(m, goal_xy, k)?);
                problem.local_goals = Some(field.clone());
                if args.heuristic == "field" {
                    problem.heuristic = Arc::new(CostFieldCostToGo { field, v_max_mps: v_max });
                }
            }
            if args.heuristic != "field" {
                problem.heuristic = problem.bound.clone();
            }
            lower = lower_bound_on_cost_map(m, k, (start.x, start.y), goal_xy, v_max);
        }
        None => {
            if args.heuristic != "field" && args.heuristic != "euclidean" {
                bail!("--heuristic is field or euclidean, not {:?}", args.heuristic);
            }
            if args.heuristic == "field" || learned {
                let params = MedialAxisParams { clearance_m: fp.inscribed_radius(), ..MedialAxisParams::default() };
                let field = Arc::new(MedialAxisField::with_clearance(
                    world.checker.grid(),
                    world.checker.clearance(),
                    goal_xy,
                    params,
                )?);
                if args.heuristic == "field" {
                    problem.heuristic = Arc::new(MedialAxisCostToGo { field: field.clone(), v_max_mps: v_max });
                }
                problem.local_goals = Some(field.clone());
                medial = Some(field);
            }
            lower = lower_bound(
                world.checker.grid(),
                world.checker.clearance(),
                fp.inscribed_radius(),
                (start.x, start.y),
                goal_xy,
                v_max,
            )
            .context("the goal cannot be reached from the start on this map")?;
        }
    }
    let preprocess_secs = t_pre.elapsed().as_secs_f64();
    Ok(Prepared { robot, world, problem, lower, medial, preprocess_secs, scene: scene.map(|(_, sc)| sc) })
}

/// A scene by built-in name (`mjcf/scenes/segway_<name>.xml`) or file.
fn load_scene_arg(spec: &str) -> Result<(Robot, tread_systems::Scene)> {
    let builtin = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../mjcf/scenes/segway_{spec}.xml"));
    let path = if builtin.is_file() { builtin } else { PathBuf::from(spec) };
    tread_systems::load_scene(&path)
        .with_context(|| format!("scene {spec:?} (built-in: corridor, pillars, gap; or a scene MJCF file)"))
}

/// The stop condition of `args` (20 000 iterations when neither budget is given).
pub(crate) fn stop_condition(args: &Args) -> StopCondition {
    let mut stop = StopCondition {
        max_iterations: args.iterations,
        max_time: args.time.map(std::time::Duration::from_secs_f64),
        first_solution: args.first_solution,
        ..StopCondition::default()
    };
    if stop.max_iterations.is_none() && stop.max_time.is_none() {
        stop.max_iterations = Some(20_000);
    }
    stop
}

/// The planner of `args` over its expansion (policies checked against the robot first).
pub(crate) fn make_planner(args: &Args, robot: &Robot) -> Result<Box<dyn Planner>> {
    let exp = expansion(args, robot)?;
    Ok(match args.planner.as_str() {
        "dirt" => Box::new(Dirt::new(DirtParams { blossom: args.blossom, prune: false }, exp)),
        "rrt" => Box::new(Rrt::new(exp, 0.05)),
        "sst" => Box::new(Sst::new(SstParams { delta_bn: 2.0 * args.resolution, delta_s: args.resolution }, exp)),
        other => bail!("--planner is dirt, rrt or sst, not {other:?}"),
    })
}

pub(crate) fn run(args: Args) -> Result<()> {
    let Prepared { robot, world, problem, lower, medial, preprocess_secs, scene } = prepare(&args)?;
    if args.png_3d.is_some() && scene.is_none() {
        bail!("--png-3d draws a MuJoCo scene: give --scene");
    }
    let sys = robot.system.clone();
    let fp = sys.footprint().clone();
    let stop = stop_condition(&args);
    let mut planner = make_planner(&args, &robot)?;
    let start = sys.pose(&problem.start);
    let goal = problem.goal;
    let mut recorder = match &args.record {
        Some(path) => {
            let mut r = tread_rerun::Recorder::create(path)?;
            match &world.costmap {
                Some(m) => r.log_cost_map(m)?,
                None => r.log_map(world.checker.grid(), medial.as_deref())?,
            }
            r.log_query(&fp, &start, &goal)?;
            Some(r)
        }
        None => None,
    };
    let bar = if args.json { ProgressBar::hidden() } else { ProgressBar::new(stop.max_iterations.unwrap_or(0)) };
    bar.set_style(
        ProgressStyle::with_template("{spinner} {pos}/{len} iterations {per_sec} {msg} [{elapsed}]")
            .expect("valid template"),
    );
    let out = {
        let mut obs = Progress { bar: bar.clone(), recorder: recorder.as_mut() };
        planner.solve(&problem, &stop, args.seed, &mut obs)
    };
    bar.finish_and_clear();
    let replay = match &out.solution {
        Some(s) => Some(s.validate(&problem).context("internal error: the solution does not replay")?),
        None => None,
    };
    let path_poses: Option<Vec<Pose2>> = replay.as_ref().map(|t| t.states().map(|s| sys.pose(s)).collect());
    let views = match &scene {
        Some(sc) if recorder.is_some() || args.png_3d.is_some() => Some(SceneViews::new(&robot, sc, replay.as_ref())?),
        _ => None,
    };
    if let Some(r) = recorder.as_mut() {
        if let Some(p) = &path_poses {
            r.log_solution_path(p, out.iterations)?;
        }
        if let Some(v) = &views {
            r.log_obstacles_3d(v.workspace, &v.obstacles)?;
            r.log_tree_3d(&out.tree, path_poses.as_deref())?;
            if !v.frames.is_empty() {
                r.log_robot_motion(&v.robot, &v.frames)?;
            }
        }
        r.finish()?;
    }
    if let (Some(png), Some(v)) = (&args.png_3d, &views) {
        // the robot every ~1 s along the solution, and at its end
        let step = v.frames.get(1).map_or(1.0, |f| f.0 - v.frames[0].0);
        let every = ((1.0 / step).round() as usize).max(1);
        let mut snapshots: Vec<Vec<tread_core::Pose3>> = v.frames.iter().step_by(every).map(|f| f.1.clone()).collect();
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
            tree: Some(&out.tree),
            solution: path_poses.as_deref(),
            goal: Some((goal.x, goal.y, goal.radius_m)),
        };
        let (canvas, _) = tread_pictures::scene_3d_picture(&view, &tread_pictures::Camera::default(), args.png_size);
        canvas.save(png)?;
    }
    if let Some(png) = &args.png {
        let bg = match &world.costmap {
            Some(m) => tread_pictures::Background::Costs(m),
            None => tread_pictures::Background::Obstacles(world.checker.grid(), medial.as_deref()),
        };
        tread_pictures::plan_picture(bg, &out.tree, path_poses.as_deref(), &fp, &goal, args.png_size).save(png)?;
    }
    report(&args, &world.name, sys.name(), &out, lower, preprocess_secs);
    if out.solution.is_none() && !args.json {
        eprintln!("no solution within the budget");
    }
    Ok(())
}

/// What the 3D views of a scene show: its obstacles, and the robot's solids posed at every state
/// of the replayed solution.
struct SceneViews {
    workspace: [f64; 4],
    obstacles: Vec<(tread_core::Solid, tread_core::Pose3)>,
    robot: Vec<tread_core::Solid>,
    frames: Vec<(f64, Vec<tread_core::Pose3>)>,
}

impl SceneViews {
    fn new(robot: &Robot, scene: &tread_systems::Scene, replay: Option<&tread_core::Trajectory>) -> Result<Self> {
        let mut solids = tread_systems::Solids::new(robot.model.clone())?;
        let obstacles = solids.obstacles()?;
        let mut frames = Vec::new();
        if let Some(t) = replay {
            for (i, state) in t.states().enumerate() {
                let mut poses = Vec::new();
                solids.robot_poses(state, &mut poses).context("posing the robot along the solution")?;
                frames.push((i as f64 * t.step_secs(), poses));
            }
        }
        Ok(SceneViews { workspace: scene.workspace, obstacles, robot: solids.robot(), frames })
    }
}

fn controller(s: &str, flag: &str) -> Result<Controller> {
    Ok(match s {
        "rlc" => Controller::Rlc,
        "slc" => Controller::Slc,
        "random" => Controller::Random,
        other => bail!("{flag} is rlc, slc or random, not {other:?}"),
    })
}

/// The expansion configuration the flags ask for; `None` for plain random controls.
fn expansion_config(args: &Args) -> Result<Option<ExpansionConfig>> {
    let mut cfg = match args.expansion.as_str() {
        "random" => {
            ExpansionConfig { first_goal: FirstGoal::Random, first: Controller::Random, later: Controller::Random }
        }
        "rlc" => ExpansionConfig::RLC,
        "slc" => ExpansionConfig::SLC,
        other => bail!("--expansion is random, rlc or slc, not {other:?}"),
    };
    if let Some(g) = &args.first_goal {
        cfg.first_goal = match g.as_str() {
            "informed" => FirstGoal::Informed,
            "random" => FirstGoal::Random,
            other => bail!("--first-goal is informed or random, not {other:?}"),
        };
    }
    if let Some(c) = &args.first {
        cfg.first = controller(c, "--first")?;
    }
    if let Some(c) = &args.later {
        cfg.later = controller(c, "--later")?;
    }
    Ok((cfg.first != Controller::Random || cfg.later != Controller::Random).then_some(cfg))
}

/// A policy from a card file; else the shipped one trained on this robot's model (matched by
/// its SHA-256: the built-in robots, and scenes that include them); else, for a robot from an
/// MJCF file, `training/policies/<model name>/<algo>.card.json` in the source tree when
/// `scripts/train` has written one there.
fn policy_model(card: Option<&PathBuf>, robot: &Robot, algo: &str) -> Result<Option<PolicyModel>> {
    if let Some(path) = card {
        return Ok(Some(PolicyModel::load(path)?));
    }
    if let Some(m) = tread_policy::shipped::for_robot(robot, algo) {
        return Ok(Some(m?));
    }
    let local = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../training/policies")
        .join(robot.model.model_name())
        .join(format!("{algo}.card.json"));
    if local.is_file() {
        return Ok(Some(PolicyModel::load(&local)?));
    }
    Ok(None)
}

/// The expansion of a run, with its policies checked against the robot before planning.
fn expansion(args: &Args, robot: &Robot) -> Result<Box<dyn Expansion>> {
    let Some(cfg) = expansion_config(args)? else {
        return Ok(Box::new(RandomExpansion::new(robot.hold_steps)));
    };
    let uses = |c| cfg.first == c || cfg.later == c;
    let rlc = if uses(Controller::Rlc) { policy_model(args.rlc_policy.as_ref(), robot, "sac")? } else { None };
    let slc = if uses(Controller::Slc) { policy_model(args.slc_policy.as_ref(), robot, "slc")? } else { None };
    if uses(Controller::Rlc) && rlc.is_none() {
        bail!(
            "--expansion {} needs an RL policy for {}: pass --rlc-policy CARD (train one with scripts/train)",
            cfg.name(),
            args.robot
        );
    }
    if uses(Controller::Slc) && slc.is_none() {
        bail!(
            "--expansion {} needs an SLC for {}: pass --slc-policy CARD (train one with scripts/train)",
            cfg.name(),
            args.robot
        );
    }
    Ok(Box::new(LearnedExpansion::new(robot, cfg, rlc.as_ref(), slc.as_ref())?))
}

/// A heuristic scaled by a constant (the cheapest cost rate on cost maps).
struct ScaledCostToGo {
    inner: EuclideanCostToGo,
    scale: f64,
}

impl CostToGo for ScaledCostToGo {
    fn cost_to_go(&self, p: &Pose2) -> f64 {
        self.inner.cost_to_go(p) * self.scale
    }
}

fn report(args: &Args, map: &str, robot: &str, out: &Outcome, lower: f64, preprocess_secs: f64) {
    let first = out.first_solution();
    let cost = out.solution.as_ref().map(|s| s.cost);
    let ips = out.iterations as f64 / out.elapsed_secs.max(1e-9);
    if args.json {
        let v = serde_json::json!({
            "robot": robot, "map": map, "planner": args.planner, "expansion": args.expansion, "seed": args.seed,
            "solved": cost.is_some(), "cost": cost, "lower_bound": lower, "cost_over_lower_bound": cost.map(|c| c / lower),
            "first_solution_secs": first.map(|f| f.time_secs), "first_solution_iteration": first.map(|f| f.iteration),
            "iterations": out.iterations, "nodes": out.tree.len(), "propagations": out.propagations,
            "plan_secs": out.elapsed_secs, "preprocess_secs": preprocess_secs, "iterations_per_sec": ips,
            "trace": out.trace,
        });
        println!("{v}");
        return;
    }
    println!("robot        {robot} on {map}");
    println!("planner      {} with {} expansion, seed {}", args.planner, args.expansion, args.seed);
    match cost {
        Some(c) => {
            println!("solved       yes: cost {c:.2}, {:.2} x the lower bound {lower:.2}", c / lower);
            if let Some(f) = first {
                println!(
                    "first        after {:.3} s, {} iterations (cost {:.2})",
                    f.time_secs, f.iteration, f.best_cost
                );
            }
        }
        None => println!("solved       no (lower bound {lower:.2})"),
    }
    println!("tree         {} nodes, {} propagations", out.tree.len(), out.propagations);
    println!(
        "time         {:.3} s planning ({ips:.0} iterations/s), {preprocess_secs:.3} s preprocessing",
        out.elapsed_secs
    );
}
