//! [`Setup`]: everything a run derives from its [`RunConfig`] (OMPL's `SimpleSetup`), and
//! [`RunOutput`], what a run gives back.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::{Arc, OnceLock};
use std::time::Instant;

use tread_core::{InvalidReason, Plan, Pose2, Trajectory};
use tread_plan::{
    Build, Dirt, DirtParams, Expansion, Gates, GatesParams, GoalPose, GoalRegion, NodeId, Observer, Outcome, Planner,
    Portfolio, Problem, RandomExpansion, Tunables as _,
};
use tread_policy::{Controller, LearnedExpansion, PolicyModel};
use tread_systems::Robot;
use tread_world::{
    check_goal_region, check_pose, lower_bound_on_cost_map, CostFieldCostToGo, MedialAxisCostToGo, MedialAxisField,
    ProblemSet,
};

use crate::config::{ExpansionKind, ExpansionSpec, Heuristic, PlannerConfig, Query, RunConfig};
use crate::field::Field;
use crate::load::World;
use crate::Error;

/// Maps of at least this many cells (1024 x 1024) log the computation of their local-goal
/// field, which takes a second or more there (0.9 s for the medial-axis field of a 1024² street
/// map in release; see [`Setup::field`]).
pub const LARGE_FIELD_CELLS: usize = 1024 * 1024;

/// DIRT's round ([`tread_plan::DirtParams::round`]) where a run leaves it unset and plans with
/// the learned RL controller on a system cheap to propagate (the analytic drives): a round's
/// Blossoms share their inference calls ([`tread_policy::ROUND_BATCH`] nodes a call), which makes
/// an iteration 3-4x cheaper on one thread, and its groups run on the threads. Before its first
/// solution (or [`tread_plan::DirtParams::round_start`] iterations) the run still goes one node
/// at a time, so the first solution is the one the paper's DIRT finds. Measured: first-order
/// cities, 10 s with the optimiser, one thread, round 32 against 1: a mean of 1.082 against 1.091
/// the lower bound (medians 1.083 and 1.086), cheaper in 26 of 27 runs side by side, 3.3x the
/// iterations per second (docs/performance.md, "rounds").
/// A simulator's rollouts are not batched (each runs whole), and one thread gains nothing from a
/// round, so its default stays 1. Toward a goal pose (dynobench's problems) the finisher and the
/// optimiser take most of a run, rounds made 1.0-1.4x the iterations, and the costs were mixed
/// (at 1 s `unicycle1_v1/kink_0` 31.90 against 23.75; at 30 s three problems cheaper, three
/// costlier), so the default there stays 1 too.
pub const LEARNED_ROUND: usize = 32;

/// The trees ([`crate::planners::TREES`], a [`Portfolio`]) of a run that leaves them unset
/// where [`LEARNED_ROUND`] applies (DIRT with the learned RL controller on a system cheap to
/// propagate, toward a goal region) and the optimiser is off. A round's selection and merge are
/// serial, so rounds on two threads made only 1.20-1.34x one thread's iterations; two trees,
/// each on its own thread, share nothing but their best costs: 1.95-2.06x the iterations of one
/// tree on one thread, and cheaper at 1 s than one thread at 2 s. On one thread the two take
/// turns; the result is the same on any number of threads. With the optimiser (the default),
/// two trees were level at 10 s on two threads and a little costlier on one (first-order
/// cities, 27 runs: means 1.079 and 1.083 against 1.080), so such a run keeps one tree.
/// Measured in docs/performance.md ("Every core in one run").
pub const LEARNED_TREES: usize = 2;

/// Iterations between a portfolio's exchanges for a system that is not cheap to propagate (a
/// MuJoCo simulator), in place of [`Portfolio::EXCHANGE_EVERY`]: about as much work (some 20 ms
/// for the Segway with its learned controller).
pub const SIMULATOR_EXCHANGE_EVERY: u64 = 16;

/// A simulator's iterations before the other trees of a portfolio start without a first
/// solution, in place of [`Portfolio::OTHERS_AFTER`] (about 0.1 s of the Segway's work).
pub const SIMULATOR_OTHERS_AFTER: u64 = 64;

/// A planning problem set up from a [`RunConfig`]: the robot, the world, the problem with its
/// cost, heuristic, admissible bound and local goals, the lower bound, and (on demand) the
/// planner with its expansion and checked policies. Build it once, run it many times (it is
/// `Sync`: runs may share it across threads).
pub struct Setup {
    config: RunConfig,
    robot: Robot,
    world: World,
    problem: Problem,
    lower_bound: f64,
    field: OnceLock<Result<Field, String>>,
    /// The optimiser's routes, computed on the first run that optimises (`None` where a world
    /// has none).
    routes: OnceLock<CachedRoutes>,
    preprocess_secs: f64,
    notes: Vec<String>,
}

/// [`Setup::routes`] once computed; an error kept as its field and message, so that it comes
/// back as it was made.
type CachedRoutes = Result<Option<Arc<dyn tread_core::Routes>>, (String, String)>;

impl std::fmt::Debug for Setup {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Setup").field("config", &self.config).field("lower_bound", &self.lower_bound).finish()
    }
}

impl Setup {
    /// Validates `config`, loads the robot and the world, takes the query, checks the start and
    /// the goal, and derives the problem: the world's cost, the field (medial axis with the
    /// robot's inscribed radius as clearance, or Theta\* on cost maps) when the heuristic or the
    /// expansion needs it, the ordering heuristic, the admissible bound, the workspace and the
    /// lower bound. Policies are loaded and checked against the robot too, so a policy for
    /// another robot fails here, before any planning.
    ///
    /// # Errors
    /// [`Error::Config`] for bad values or combinations; the loaders' errors; a start or goal
    /// off the map or in collision; a goal unreachable from the start.
    pub fn new(config: RunConfig) -> Result<Setup, Error> {
        config.validate()?;
        let (robot, world) = World::load_with_margin(&config.world, config.robot.as_deref(), config.safety_margin_m)?;
        let query = config.query.clone().unwrap_or(match (&world.scene, &world.dynobench, &world.passage) {
            (Some(_), _, _) => Query::Scene,
            (_, Some(_), _) | (_, _, Some(_)) => Query::Problem,
            _ => Query::Generated { index: 0, seed: 1 },
        });
        let Endpoints { start, goal_xy, start_state, goal_state } = endpoints(&query, &world, &robot)?;
        let pose_goal = goal_state.is_some() && !config.disc_goal;
        let (config, notes) = settle(config, &robot, pose_goal)?;
        let sys = robot.system.clone();
        let checker = &world.checker;
        check_pose(checker, "start", &start)?;
        check_goal_region(checker, goal_xy.0, goal_xy.1, 0.0, robot.goal_radius_m)?;
        let goal = GoalRegion::new(goal_xy.0, goal_xy.1, robot.goal_radius_m);
        probe_propagation(&robot, start)?;
        let mut problem = Problem::new(sys.clone(), world.validity(), start, goal, world.workspace());
        if let Some(s) = start_state {
            if let Some(i) = sys
                .propagator()
                .propagate(&s, &tread_core::Plan::new(sys.control_bounds().dim()), &mut Default::default())
                .err()
            {
                return Err(Error::config("start", format!("the start state is not one the robot can be in: {i}")));
            }
            problem.start = s;
        }
        if let (Some(g), false) = (goal_state, config.disc_goal) {
            let pg = sys.pose(&g);
            check_pose(checker, "goal", &pg)?;
            let w = &robot.goal_weights;
            problem.pose_goal = Some(GoalPose {
                x: pg.x,
                y: pg.y,
                theta: pg.theta,
                heading_weight: w[1],
                extra: w[2..].iter().enumerate().map(|(i, &wi)| (3 + i, g[3 + i], wi)).collect(),
                tolerance: config.goal_tolerance.unwrap_or(crate::config::DEFAULT_GOAL_TOLERANCE),
            });
        }
        problem.cost = world.cost();
        let v_max = sys.max_speed_mps();
        let t_pre = Instant::now();
        let lower = bounds(&world, &robot, &mut problem, start, goal_xy)?;
        let mut setup = Setup {
            config,
            robot,
            world,
            problem,
            lower_bound: lower,
            field: OnceLock::new(),
            routes: OnceLock::new(),
            preprocess_secs: 0.0,
            notes,
        };
        if setup.config.heuristic == Heuristic::Field || setup.config.expansion.resolved().is_some() {
            let field = setup.field()?;
            setup.problem.local_goals = Some(field.local_goals());
            if setup.config.heuristic == Heuristic::Field {
                setup.problem.heuristic = match field {
                    Field::MedialAxis(f) => Arc::new(MedialAxisCostToGo { field: f, v_max_mps: v_max }),
                    Field::CostField(f) => Arc::new(CostFieldCostToGo { field: f, v_max_mps: v_max }),
                };
            }
        }
        setup.preprocess_secs = t_pre.elapsed().as_secs_f64();
        // policies fail here, not in the middle of a sweep
        setup.expansion(&setup.config.expansion)?;
        Ok(setup)
    }

    /// The field toward this problem's goal, computed on first use. On maps of at least
    /// [`LARGE_FIELD_CELLS`] cells it logs (`tracing`, info) a line before and one after, with
    /// the time it took.
    ///
    /// # Errors
    /// The field's construction failing (e.g. a goal no cell can see).
    pub fn field(&self) -> Result<Field, Error> {
        let r = self.field.get_or_init(|| {
            // a large map's field takes seconds: say so before, and how long after
            let frame = self.world.checker.grid().frame();
            let (w, h) = (frame.width, frame.height);
            let large = w * h >= LARGE_FIELD_CELLS;
            let t = Instant::now();
            if large {
                tracing::info!("computing the local-goal field of the {w} x {h} map");
            }
            let field =
                self.world.field(&self.robot, (self.problem.goal.x, self.problem.goal.y)).map_err(|e| e.to_string());
            if large {
                tracing::info!("the local-goal field of the {w} x {h} map took {:.1} s", t.elapsed().as_secs_f64());
            }
            field
        });
        r.clone().map_err(|e| Error::config("world", e))
    }

    /// The routes to this problem's goal that the optimiser's route pursuits follow
    /// ([`World::routes`]), computed on first use, before that run's planning starts (74 ms
    /// on a 256 × 256 street map, 1.1 s at 1024 × 1024: `cargo bench -p tread-world --bench
    /// world -- route_field`); `None` on a cost map.
    ///
    /// # Errors
    /// The routes' construction failing (a goal without the robot's clearance).
    pub fn routes(&self) -> Result<Option<Arc<dyn tread_core::Routes>>, Error> {
        let r = self.routes.get_or_init(|| {
            let goal = (self.problem.goal.x, self.problem.goal.y);
            match self.world.routes(&self.robot, goal) {
                Ok(r) => Ok(r.map(|r| Arc::new(r) as Arc<dyn tread_core::Routes>)),
                Err(Error::Config { field, message }) => Err((field, message)),
                Err(e) => Err(("world".to_owned(), e.to_string())),
            }
        });
        r.clone().map_err(|(field, message)| Error::config(&field, message))
    }

    /// The configuration it was set up from.
    pub fn config(&self) -> &RunConfig {
        &self.config
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The problem the planners solve.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The lower bound on any solution's cost (the distance to the physical limit: the shortest
    /// path with room for the robot at top speed, or the cheapest straight line on cost maps).
    pub fn lower_bound(&self) -> f64 {
        self.lower_bound
    }

    /// The lower bound that also knows the robot's dynamics: the same shortest path, travelled
    /// as fast as the system can from the start state ([`tread_core::System::min_secs_to_travel`];
    /// for the second-order drive, from rest, 1.75 s more). The same as
    /// [`Setup::lower_bound`] for a system without an acceleration limit, and on cost maps.
    pub fn dynamic_lower_bound(&self) -> f64 {
        if self.world.costmap.is_some() {
            return self.lower_bound;
        }
        let sys = &*self.problem.system;
        let metres = self.lower_bound * sys.max_speed_mps();
        sys.min_secs_to_travel(&self.problem.start, metres).max(self.lower_bound)
    }

    /// Seconds spent on the field and the lower bound.
    pub fn preprocess_secs(&self) -> f64 {
        self.preprocess_secs
    }

    /// The medial-axis field, when the world has obstacles and the field was computed.
    pub fn medial_axis(&self) -> Option<Arc<MedialAxisField>> {
        match self.field.get() {
            Some(Ok(Field::MedialAxis(f))) => Some(f.clone()),
            _ => None,
        }
    }

    /// What the set-up chose where the configuration left it open, one sentence each: the
    /// expansion `auto` settled (random controls when the robot has no learned controller),
    /// the Blossom number a controller's card gave. The command line prints them on stderr.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The start pose.
    pub fn start_pose(&self) -> Pose2 {
        self.robot.system.pose(&self.problem.start)
    }

    /// The expansion `spec` asks for, its policies loaded and checked against the robot, with
    /// gate edges ([`tread_plan::gates`]) unless `spec.gates` is off. Plan with it on
    /// [`Setup::problem_for`]`(spec)`, which carries the local goals it needs.
    ///
    /// # Errors
    /// [`Error::Policy`] for a policy that is missing or does not fit the robot.
    pub fn expansion(&self, spec: &ExpansionSpec) -> Result<Box<dyn Expansion>, Error> {
        let inner = self.base_expansion(spec)?;
        Ok(if spec.gates { Box::new(Gates::new(inner, GatesParams::default())) } else { inner })
    }

    /// The expansion `spec` names, without gate edges.
    fn base_expansion(&self, spec: &ExpansionSpec) -> Result<Box<dyn Expansion>, Error> {
        let Some(cfg) = spec.resolved() else {
            return Ok(Box::new(RandomExpansion::new(self.robot.hold_steps)));
        };
        let uses = |c| cfg.first == c || cfg.later == c;
        let load = |card: &Option<PathBuf>, algo: &str, flag: &str| -> Result<Option<PolicyModel>, Error> {
            let m = policy_model(card.as_deref(), &self.robot, algo, &spec.policy_dirs)?;
            if m.is_none() {
                return Err(Error::config(
                    &format!("expansion.{flag}"),
                    format!(
                        "expansion {} needs a {} policy for robot {} and none is shipped or in the policy folders: give its card (train one with scripts/train)",
                        cfg.name(),
                        algo.to_uppercase(),
                        self.robot.model.model_name()
                    ),
                ));
            }
            Ok(m)
        };
        let rlc = if uses(Controller::Rlc) { load(&spec.rlc_policy, "sac", "rlc_policy")? } else { None };
        let slc = if uses(Controller::Slc) { load(&spec.slc_policy, "slc", "slc_policy")? } else { None };
        Ok(Box::new(LearnedExpansion::new(&self.robot, cfg, rlc.as_ref(), slc.as_ref())?))
    }

    /// The planner `planner` over the expansion `expansion`, DIRT on the set-up configuration's
    /// [`RunConfig::threads`].
    ///
    /// # Errors
    /// As [`Setup::expansion`].
    pub fn planner(&self, planner: &PlannerConfig, expansion: &ExpansionSpec) -> Result<Box<dyn Planner>, Error> {
        self.planner_on(planner, expansion, self.config.threads)
    }

    /// The planner `planner` over the expansion `expansion` on `threads` threads (`None`: every
    /// core). With [`crate::planners::TREES`] above 1 it is a [`Portfolio`] of that many trees
    /// (each with its own expansion), run a tree per thread, the threads left over shared out
    /// among the trees' propagation; with one tree the planner propagates on all of them. The
    /// tree does not depend on the threads.
    ///
    /// # Errors
    /// As [`Setup::expansion`]; [`Error::Config`] for a tunable out of its range.
    pub fn planner_on(
        &self,
        planner: &PlannerConfig,
        expansion: &ExpansionSpec,
        threads: Option<usize>,
    ) -> Result<Box<dyn Planner>, Error> {
        let entry = planner.entry()?;
        let trees = crate::planners::trees(&planner.set)?;
        // the grid's own (a scene's, a dynobench problem's exact one, or the configuration's)
        let cell_m = self.world.checker.grid().frame().resolution_m;
        if trees == 1 {
            let exp = self.expansion(expansion)?;
            return entry.build(&planner.set, Build { expansion: exp, threads: threads.unwrap_or(0), cell_m });
        }
        let threads = tread_plan::resolve_threads(threads.unwrap_or(0));
        let per_tree = (threads / trees).max(1);
        let mut planners = Vec::with_capacity(trees);
        for _ in 0..trees {
            let exp = self.expansion(expansion)?;
            planners.push(entry.build(&planner.set, Build { expansion: exp, threads: per_tree, cell_m })?);
        }
        let portfolio = Portfolio::new(planners).ok_or_else(|| {
            Error::config("planner.trees", format!("is {trees}; it must be in [1, {}]", tread_plan::MAX_TREES))
        })?;
        // a simulator's iteration costs some 30x an analytic drive's (1.3 ms against 40 us for
        // the Segway and the first order with the learned controller): its trees exchange and
        // start after as much work, not as many iterations
        let portfolio = if self.robot.system.cheap_to_propagate() {
            portfolio
        } else {
            portfolio.exchange_every(SIMULATOR_EXCHANGE_EVERY).others_after(SIMULATOR_OTHERS_AFTER)
        };
        Ok(Box::new(portfolio.threads(threads)))
    }

    /// The problem an expansion `spec` plans on: [`Setup::problem`], with the local-goal field
    /// computed and set when a learned controller needs it and the set-up's own configuration
    /// did not (random controls with the Euclidean heuristic).
    ///
    /// # Errors
    /// The field's construction failing.
    pub fn problem_for(&self, spec: &ExpansionSpec) -> Result<std::borrow::Cow<'_, Problem>, Error> {
        if spec.resolved().is_none() || self.problem.local_goals.is_some() {
            return Ok(std::borrow::Cow::Borrowed(&self.problem));
        }
        let mut p = self.problem.clone();
        p.local_goals = Some(self.field()?.local_goals());
        Ok(std::borrow::Cow::Owned(p))
    }

    /// Runs the configuration it was set up from.
    ///
    /// # Errors
    /// As [`Setup::run_config`].
    pub fn run(&self) -> Result<RunOutput, Error> {
        self.run_config(&self.config, &mut (), None)
    }

    /// Runs `config` on this set-up: its planner, expansion, budget and seed (its robot, world,
    /// query and heuristic must be this set-up's). `observer` sees the planner's events;
    /// `cancel`, when set to true from elsewhere (a Ctrl-C handler, another thread), stops the
    /// run, which then returns what it found. The solution is replayed from the start through a
    /// fresh propagator and checked before it is returned.
    ///
    /// # Errors
    /// [`Error::Config`] for a config of another problem; [`Error::Policy`]; [`Error::Replay`]
    /// if the solution does not replay (a bug).
    pub fn run_config(
        &self,
        config: &RunConfig,
        observer: &mut dyn Observer,
        cancel: Option<Arc<AtomicBool>>,
    ) -> Result<RunOutput, Error> {
        config.validate()?;
        let (settled, _) = settle(config.clone(), &self.robot, self.problem.pose_goal.is_some())?;
        let config = &settled;
        let same = config.robot == self.config.robot
            && config.world == self.config.world
            && config.query == self.config.query
            && config.heuristic == self.config.heuristic;
        if !same {
            return Err(Error::config("run", "the configuration is of another problem than the set-up's"));
        }
        let mut problem = self.problem_for(&config.expansion)?;
        if let Some(mut params) = config.optimise.params() {
            params.prune_with = config.prune_with;
            let p = problem.to_mut();
            p.optimise = Some(params);
            if config.expansion.resolved().is_some() && p.pose_goal.is_none() {
                p.routes = self.routes()?;
            }
        }
        // a memory budget below what the set-up already holds for the run (the local-goal
        // field, the largest part of it) cannot be meant
        let field_bytes = self.field.get().and_then(|f| f.as_ref().ok()).map_or(0, Field::heap_bytes);
        let budget_mib = config.budget.memory_mib();
        if budget_mib * 1_048_576.0 < field_bytes as f64 {
            return Err(Error::config(
                "budget.max_memory_mib",
                format!(
                    "is {} MiB, less than the {:.1} MiB the local-goal field of this world already holds (the planner's tree comes on top of it); give at least that",
                    crate::config::num(budget_mib),
                    field_bytes as f64 / 1_048_576.0
                ),
            ));
        }
        let mut planner = self.planner_on(&config.planner, &config.expansion, config.threads)?;
        let mut stop = config.budget.stop_condition();
        stop.cancel = cancel;
        let outcome = planner.solve(&problem, &stop, config.seed, observer);
        if let Some(why) = &outcome.stalled {
            return Err(Error::config(
                "robot",
                format!(
                    "{}: {why}, so no plan can be found ({} propagations)",
                    self.robot.origin, outcome.propagations
                ),
            ));
        }
        let solution = match &outcome.solution {
            Some(s) => {
                let trajectory = s.validate(&problem)?;
                // the replay's own cost: what a later replay of the plan gives, bit for bit (the
                // tree's sum of edge costs agrees with it to 1e-9)
                let cost = problem.cost.trajectory_cost(&*problem.system, &trajectory);
                Some(CheckedSolution {
                    nodes: s.nodes.clone(),
                    plan: s.plan.clone(),
                    trajectory,
                    cost,
                    cost_over_lower_bound: cost / self.lower_bound,
                })
            }
            None => None,
        };
        Ok(RunOutput { config: config.clone(), outcome, solution, lower_bound: self.lower_bound })
    }
}

/// Settles what `config` leaves to tread's defaults, for `robot`: the expansion `auto` becomes
/// the learned RL controller when the robot has a SAC policy (the card given, a shipped one, or
/// one in the policy folders) and random controls otherwise; DIRT's Blossom number, when unset,
/// becomes the one measured best with that controller (its card's `planner.blossom`), else
/// DIRT's declared default; DIRT's round, when unset, [`LEARNED_ROUND`] with the learned RL
/// controller on a system cheap to propagate (the analytic drives) toward a goal region (not a
/// `pose_goal`), else DIRT's declared 1; the later Blossom plans' controller, when unset, the one
/// the card measured best (`planner.later`), else the RLC's own. Returns the settled
/// configuration and a note for each choice a user may not expect.
fn settle(mut config: RunConfig, robot: &Robot, pose_goal: bool) -> Result<(RunConfig, Vec<String>), Error> {
    let mut notes = Vec::new();
    // the card's measured Blossom is DIRT's
    let is_dirt = config.planner.kind == <Dirt<Box<dyn tread_plan::Expansion>> as tread_plan::Registered>::NAME;
    let blossom_unset = is_dirt && !config.planner.set.contains_key("blossom");
    let spec = &mut config.expansion;
    // the controller's card is read only when something is left to settle (a settled
    // configuration, as `Setup::run_config` is given, reads nothing)
    let later_unset = spec.later.is_none();
    let rlc = if spec.kind == ExpansionKind::Auto || (spec.kind == ExpansionKind::Rlc && (blossom_unset || later_unset))
    {
        policy_model(spec.rlc_policy.as_deref(), robot, "sac", &spec.policy_dirs)?
    } else {
        None
    };
    if spec.kind == ExpansionKind::Auto {
        spec.kind = if rlc.is_some() { ExpansionKind::Rlc } else { ExpansionKind::Random };
        if rlc.is_none() {
            notes.push(format!(
                "random controls: robot {} has no learned controller (none shipped, given or in the policy folders; train one with scripts/train)",
                robot.model.model_name()
            ));
        }
    }
    let card = rlc.as_ref().filter(|_| config.expansion.kind == ExpansionKind::Rlc);
    if let Some((later, m)) =
        card.filter(|_| later_unset).and_then(|m| m.card().planner.as_ref().and_then(|p| p.later).map(|c| (c, m)))
    {
        config.expansion.later = Some(later);
        notes.push(format!(
            "later Blossom plans by {}: measured best with robot {}'s learned controller (its card {})",
            later.name(),
            robot.model.model_name(),
            m.label()
        ));
    }
    if blossom_unset {
        if let Some((b, m)) = card.and_then(|m| m.card().planner.as_ref().and_then(|p| p.blossom).map(|b| (b, m))) {
            DirtParams { blossom: b, ..DirtParams::default() }.check().map_err(|e| {
                Error::config(
                    "planner.blossom",
                    format!("policy card {}: planner.blossom is {}; {}", m.label(), e.value, e.limit),
                )
            })?;
            config.planner.set.insert("blossom".into(), toml::Value::Integer(b as i64));
            notes.push(format!(
                "Blossom {b}: measured best with robot {}'s learned controller (its card)",
                robot.model.model_name()
            ));
        }
    }
    // the learned controller on a system cheap to propagate batches a round's inference: DIRT
    // goes by rounds unless told otherwise (not toward a goal pose, where they were measured not
    // to pay)
    let learned_cheap =
        is_dirt && config.expansion.kind == ExpansionKind::Rlc && robot.system.cheap_to_propagate() && !pose_goal;
    if learned_cheap && !config.planner.set.contains_key("round") {
        config.planner.set.insert("round".into(), toml::Value::Integer(LEARNED_ROUND as i64));
    }
    // and, with the optimiser off, grows two trees, which the threads run at once (the same
    // trees on any number of them)
    if learned_cheap
        && config.optimise == crate::Optimise::Off
        && !config.planner.set.contains_key(crate::planners::TREES)
    {
        config.planner.set.insert(crate::planners::TREES.into(), toml::Value::Integer(LEARNED_TREES as i64));
    }
    // every tunable's value is recorded, so that a solution file or a record says what ran
    config.planner.set = config.planner.resolved()?;
    config.validate()?;
    Ok((config, notes))
}

/// Propagates from the start with the middle, lowest and highest controls, first for one planner
/// step and then held for [`PROBE_HOLD_STEPS`]. A robot for which all three fail at once (MuJoCo
/// rejects the model's dynamics, a state bound already broken), or all three fail held because
/// the simulation itself breaks down (MuJoCo's instability warnings, non-finite states: a model
/// with a tiny mass and huge gains), would otherwise plan "no solution" for its whole budget
/// without saying why. A held control that only leaves a state bound (driving off the
/// workspace) is no sign of a broken model and is not refused.
fn probe_propagation(robot: &Robot, start: Pose2) -> Result<(), Error> {
    let sys = &*robot.system;
    let b = sys.control_bounds();
    let mut s0 = vec![0.0; sys.state_dim()];
    sys.rest_state(start, &mut s0);
    let mid: Vec<f64> = b.lo().iter().zip(b.hi()).map(|(l, h)| 0.5 * (l + h)).collect();
    let mut propagator = sys.propagator();
    let mut traj = Trajectory::default();
    let mut plan = Plan::new(b.dim());
    let mut run = |u: &[f64], steps: u32| {
        plan.clear();
        plan.push(u, steps);
        propagator.propagate(&s0, &plan, &mut traj)
    };
    let refuse = |what: String| {
        Error::config(
            "robot",
            format!("{}: every propagation from the start fails, so no plan can be found: {what}", robot.origin),
        )
    };
    let mut last = None;
    for u in [&mid[..], b.lo(), b.hi()] {
        match run(u, 1) {
            Ok(()) => {
                last = None;
                break;
            }
            Err(e) => last = Some(e),
        }
    }
    if let Some(e) = last {
        return Err(refuse(e.to_string()));
    }
    let mut first = None;
    for u in [&mid[..], b.lo(), b.hi()] {
        match run(u, PROBE_HOLD_STEPS) {
            Err(e) if matches!(e.reason, InvalidReason::Simulator(_) | InvalidReason::NonFinite { .. }) => {
                first.get_or_insert(e);
            }
            _ => return Ok(()),
        }
    }
    let first = first.map_or_else(String::new, |e| e.to_string());
    Err(refuse(format!(
        "the middle, lowest and highest controls held for {PROBE_HOLD_STEPS} planner steps all break the simulation \
         (the middle control's: {first})"
    )))
}

/// A card given as `shipped:NAME` is the shipped card `NAME` of the robot ([`policy_model`]).
pub const SHIPPED_PREFIX: &str = "shipped:";

/// How long [`probe_propagation`] holds each control (planner steps): as long as the longer
/// edges the planners propagate.
const PROBE_HOLD_STEPS: u32 = 20;

/// A policy from a card file (or `shipped:NAME`, the shipped card `NAME` of this robot); else the
/// shipped one trained on this robot's model (matched by its SHA-256: the built-in robots, and
/// scenes that include them); else `<dir>/<model name>/<algo>.card.json` in one of `dirs` (what
/// `scripts/train` writes).
///
/// # Errors
/// A card that cannot be read or whose ONNX file does not match it; a `shipped:NAME` that names
/// no shipped card of this robot.
pub fn policy_model(
    card: Option<&Path>,
    robot: &Robot,
    algo: &str,
    dirs: &[PathBuf],
) -> Result<Option<PolicyModel>, Error> {
    if let Some(name) = card.and_then(|c| c.to_str()).and_then(|c| c.strip_prefix(SHIPPED_PREFIX)) {
        return match tread_policy::shipped::for_robot(robot, name) {
            Some(m) => Ok(Some(m?)),
            None => Err(Error::config(
                if algo == "slc" { "expansion.slc_policy" } else { "expansion.rlc_policy" },
                format!(
                    "is {SHIPPED_PREFIX}{name}; robot {} has no shipped card {name:?} (it has: {})",
                    robot.model.model_name(),
                    tread_policy::shipped::names_for_robot(robot).join(", ")
                ),
            )),
        };
    }
    if let Some(path) = card {
        return Ok(Some(PolicyModel::load(path)?));
    }
    if let Some(m) = tread_policy::shipped::for_robot(robot, algo) {
        return Ok(Some(m?));
    }
    for dir in dirs {
        let local = dir.join(robot.model.model_name()).join(format!("{algo}.card.json"));
        if local.is_file() {
            return Ok(Some(PolicyModel::load(&local)?));
        }
    }
    Ok(None)
}

/// A solution found by a run and checked by an independent replay.
#[derive(Debug, Clone)]
pub struct CheckedSolution {
    /// The tree nodes from the root to the goal node.
    pub nodes: Vec<NodeId>,
    /// The plan from the start: controls held for numbers of planner steps.
    pub plan: Plan,
    /// The replayed trajectory: the state at every planner step, the start first.
    pub trajectory: Trajectory,
    /// The cost of the replayed trajectory (s on obstacle maps, ∫ exp(K·c_tv) dt on cost maps).
    /// The tree's cost (`outcome.solution`'s, a sum of edge costs) agrees with it to 1e-9.
    pub cost: f64,
    /// Cost over the lower bound (≥ 1).
    pub cost_over_lower_bound: f64,
}

/// What a run gives back.
#[derive(Debug)]
pub struct RunOutput {
    /// The configuration that ran.
    pub config: RunConfig,
    /// The planner's outcome: the tree, the anytime trace, iterations, time, propagations.
    pub outcome: Outcome,
    /// The best solution, replayed and checked.
    pub solution: Option<CheckedSolution>,
    /// The problem's lower bound.
    pub lower_bound: f64,
}

/// Sets up and runs `config` in one call: `tread::run(config)?.solution`.
///
/// # Errors
/// As [`Setup::new`] and [`Setup::run`].
pub fn run(config: RunConfig) -> Result<(Setup, RunOutput), Error> {
    let setup = Setup::new(config)?;
    let out = setup.run()?;
    Ok((setup, out))
}

/// Where a run starts and where it goes, as its query says: the poses, and the full states where
/// the query gives them (a dynobench problem's start; the goal state a pose goal aims at).
struct Endpoints {
    start: Pose2,
    goal_xy: (f64, f64),
    start_state: Option<Vec<f64>>,
    goal_state: Option<Vec<f64>>,
}

impl Endpoints {
    fn poses(start: Pose2, goal_xy: (f64, f64)) -> Endpoints {
        Endpoints { start, goal_xy, start_state: None, goal_state: None }
    }
}

/// The start and goal of `query` in `world` for `robot`.
fn endpoints(query: &Query, world: &World, robot: &Robot) -> Result<Endpoints, Error> {
    let sys = &robot.system;
    Ok(match query {
        Query::Given { start, goal } => Endpoints::poses(Pose2::new(start[0], start[1], start[2]), (goal[0], goal[1])),
        Query::Pose { start, goal } => {
            let mut g = vec![0.0; sys.state_dim()];
            sys.rest_state(Pose2::new(goal[0], goal[1], goal[2]), &mut g);
            Endpoints {
                goal_state: Some(g),
                ..Endpoints::poses(Pose2::new(start[0], start[1], start[2]), (goal[0], goal[1]))
            }
        }
        Query::Problem if world.passage.is_some() => {
            let p = world.passage.as_ref().expect("checked");
            Endpoints::poses(p.start, p.goal)
        }
        Query::Problem => {
            let d = world.dynobench.as_ref().ok_or_else(|| {
                Error::config("query", "is the world's own, but the world is neither a dynobench nor a passage problem")
            })?;
            dynobench_endpoints(d, robot)?
        }
        Query::Scene => {
            let sc = world
                .scene
                .as_ref()
                .ok_or_else(|| Error::config("query", "is the scene's, but the world is not a scene"))?;
            match (sc.start, sc.goal) {
                (Some(s), Some(g)) => Endpoints::poses(s, g),
                _ => {
                    return Err(Error::config(
                        "query",
                        format!("scene {} sets no tread:start and tread:goal; give a start and a goal", sc.name),
                    ))
                }
            }
        }
        Query::File { path, index } => {
            let set = ProblemSet::load(path)?;
            let p = set.problems.get(*index).ok_or_else(|| {
                Error::config(
                    "query.index",
                    format!("is {index}; {} holds {} problems", path.display(), set.problems.len()),
                )
            })?;
            Endpoints::poses(p.start, (p.goal.x, p.goal.y))
        }
        Query::Generated { index, seed } => {
            let [_, _, w, h] = world.workspace();
            let radius = sys.footprint().bounding_radius();
            let set = ProblemSet::generate(&world.checker, &world.label(), index + 1, 0.4 * w.max(h), radius, *seed)?;
            let p = set.problems[*index];
            Endpoints::poses(p.start, (p.goal.x, p.goal.y))
        }
    })
}

/// A dynobench problem's start and goal states, checked: as many numbers as the robot's state,
/// and the footprint clear of the file's own shapes at both.
fn dynobench_endpoints(d: &crate::load::Dynobench, robot: &Robot) -> Result<Endpoints, Error> {
    let sys = &robot.system;
    let n = sys.state_dim();
    for (key, v) in [("robots[0].start", &d.problem.start), ("robots[0].goal", &d.problem.goal)] {
        if v.len() != n {
            return Err(Error::config(
                key,
                format!(
                    "{}: has {} numbers; robot {} has a state of {n} ({})",
                    d.problem.origin,
                    v.len(),
                    robot.model.model_name(),
                    sys.state_names().join(", ")
                ),
            ));
        }
    }
    // the footprint against the file's own shapes, in the file's coordinates
    let fp_v = sys.footprint().vertices();
    for (key, v) in [("robots[0].start", &d.problem.start), ("robots[0].goal", &d.problem.goal)] {
        let depth = d.problem.penetration(fp_v, v[0], v[1], v[2]);
        if depth > 0.0 {
            return Err(Error::config(
                key,
                format!(
                    "{}: the robot's footprint at ({}, {}, {}) overlaps an obstacle by {depth:.3} m",
                    d.problem.origin, v[0], v[1], v[2]
                ),
            ));
        }
    }
    let s = d.world.to_world(&d.problem.start);
    let g = d.world.to_world(&d.problem.goal);
    let (ps, pg) = (sys.pose(&s), sys.pose(&g));
    Ok(Endpoints { start: ps, goal_xy: (pg.x, pg.y), start_state: Some(s), goal_state: Some(g) })
}

/// The run's lower bound on the cost from `start` to the goal's reach (the disc's radius, or a
/// pose goal's tolerance), and the planner's admissible bound, set on `problem`: on a cost map
/// the Euclidean time at the cheapest rate (also the heuristic), elsewhere the shortest path
/// with room for the robot at top speed from every pose ([`tread_world::GeodesicBound`]).
fn bounds(
    world: &World,
    robot: &Robot,
    problem: &mut Problem,
    start: Pose2,
    goal_xy: (f64, f64),
) -> Result<f64, Error> {
    let v_max = robot.system.max_speed_mps();
    let goal = problem.goal;
    // the cheapest cost rate: exp(K·min c_tv) on cost maps, 1 (time) elsewhere
    let rate_min = world.costmap.as_ref().map_or(1.0, |m| m.cheapest_rate(tread_world::DEFAULT_K));
    let lower = match &world.costmap {
        Some(m) => {
            let k = tread_world::DEFAULT_K;
            // admissible: the Euclidean time at the cheapest rate
            problem.bound = Arc::new(tread_world::CostMapBound {
                goal: (goal.x, goal.y),
                radius_m: goal.radius_m,
                v_max_mps: v_max,
                rate: rate_min,
            });
            problem.heuristic = problem.bound.clone();
            lower_bound_on_cost_map(m, k, (start.x, start.y), goal_xy, v_max)
        }
        None => {
            let checker = &world.checker;
            let inscribed = robot.system.footprint().inscribed_radius();
            let unreachable = || {
                Error::config("goal", "cannot be reached from the start on this map (no path with room for the robot)")
            };
            let geodesic = tread_world::GeodesicBound::new(
                checker.grid(),
                checker.clearance(),
                inscribed,
                goal_xy,
                goal.radius_m,
                v_max,
            )
            .map_err(|_| unreachable())?;
            if !geodesic.reachable(start.x, start.y) {
                return Err(unreachable());
            }
            let lower = geodesic.metres_to_centre(start.x, start.y) / v_max;
            problem.bound = Arc::new(geodesic);
            lower
        }
    };
    // the bounds above are to the goal's centre; a trajectory ends as soon as it is within the
    // goal's reach of it (the disc's radius, or a pose goal's tolerance)
    let reach_m = match &problem.pose_goal {
        Some(g) => g.tolerance,
        None => robot.goal_radius_m,
    };
    Ok((lower - reach_m * rate_min / v_max).max(0.0))
}
