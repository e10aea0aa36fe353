//! `plan`, `Result`, `Tree` and `record`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use tread::dynobench::DynobenchSolution;
use tread::plan::{EventLog, NodeId, Observer, Tree};
use tread::{
    Budget, ControllerSpec, ExpansionKind, ExpansionSpec, FirstGoal, Heuristic, PlannerConfig, Query, RunConfig,
    RunOutput, Setup, WorldSpec,
};

use crate::convert;
use crate::errors;
use crate::objects::{
    json_to_py, parse_world, pose3, require_file, require_world_files, robot_arg, PyPlan, PyRobot, PyWorld,
};

/// How often the planner's thread lets Python handle signals (Ctrl-C).
const SIGNAL_CHECK: Duration = Duration::from_millis(50);

/// What a Python run observes: the events (for a recording made afterwards) and Python's
/// signals, checked with the GIL taken back every [`SIGNAL_CHECK`].
struct PyObserver {
    events: EventLog,
    cancel: Arc<AtomicBool>,
    last_check: Instant,
    interrupt: Option<PyErr>,
}

impl Observer for PyObserver {
    fn reads_edge_poses(&self) -> bool {
        false
    }
    // the events kept for a recording count toward the memory budget
    fn held_bytes(&self) -> usize {
        self.events.held_bytes()
    }
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        self.events.node_added(tree, node, iteration);
    }
    fn solution_improved(&mut self, tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.events.solution_improved(tree, node, cost, iteration);
    }
    fn reclaimed(&mut self, tree: &Tree, remap: &tread::plan::Remap) {
        self.events.reclaimed(tree, remap);
    }
    fn tree_replaced(&mut self, tree: &Tree, events: &EventLog) {
        self.events.tree_replaced(tree, events);
    }
    fn iteration_done(&mut self, _iteration: u64, _nodes: usize) {
        if self.interrupt.is_some() || self.last_check.elapsed() < SIGNAL_CHECK {
            return;
        }
        self.last_check = Instant::now();
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.interrupt = Some(e);
            self.cancel.store(true, Ordering::SeqCst);
        }
    }
}

fn controller(py: Python<'_>, s: Option<&str>, what: &str) -> PyResult<Option<ControllerSpec>> {
    s.map(|name| {
        ControllerSpec::from_name(name)
            .ok_or_else(|| errors::config(py, what, format!("is one of {}, not {name:?}", ControllerSpec::names())))
    })
    .transpose()
}

/// The keyword arguments of `plan`, as given (`None`: not given).
struct PlanArgs<'a, 'py> {
    robot: Option<&'a Bound<'py, PyAny>>,
    world: Option<&'a Bound<'py, PyAny>>,
    start: Option<&'a Bound<'py, PyAny>>,
    goal: Option<&'a Bound<'py, PyAny>>,
    planner: Option<&'a str>,
    expansion: Option<&'a str>,
    tunables: Option<&'a Bound<'py, PyDict>>,
    heuristic: Option<&'a str>,
    time: Option<f64>,
    iterations: Option<u64>,
    first_solution: Option<bool>,
    max_memory_mib: Option<f64>,
    reclaim: Option<&'a str>,
    seed: Option<u64>,
    rlc_policy: Option<PathBuf>,
    slc_policy: Option<PathBuf>,
    policy_dirs: Option<Vec<PathBuf>>,
    first_goal: Option<&'a str>,
    first: Option<&'a str>,
    later: Option<&'a str>,
    safety_margin: Option<f64>,
    problem: Option<usize>,
    problem_seed: Option<u64>,
    threads: Option<usize>,
    goal_tolerance: Option<f64>,
    disc_goal: Option<bool>,
    optimise: Option<bool>,
    gates: Option<bool>,
}

impl PlanArgs<'_, '_> {
    /// Whether any argument besides `config` was given.
    fn any(&self) -> bool {
        self.robot.is_some()
            || self.world.is_some()
            || self.start.is_some()
            || self.goal.is_some()
            || self.planner.is_some()
            || self.tunables.is_some_and(|t| !t.is_empty())
            || self.expansion.is_some()
            || self.heuristic.is_some()
            || self.time.is_some()
            || self.iterations.is_some()
            || self.first_solution.is_some()
            || self.max_memory_mib.is_some()
            || self.reclaim.is_some()
            || self.seed.is_some()
            || self.rlc_policy.is_some()
            || self.slc_policy.is_some()
            || self.policy_dirs.is_some()
            || self.first_goal.is_some()
            || self.first.is_some()
            || self.later.is_some()
            || self.safety_margin.is_some()
            || self.problem.is_some()
            || self.problem_seed.is_some()
            || self.threads.is_some()
            || self.goal_tolerance.is_some()
            || self.disc_goal.is_some()
            || self.optimise.is_some()
            || self.gates.is_some()
    }

    /// The run configuration they describe, as `tread plan`'s flags would make it.
    fn run_config(&self, py: Python<'_>) -> PyResult<RunConfig> {
        let robot = self.robot.map(|r| robot_arg(py, r)).transpose()?.filter(|r| !r.of_scene).map(|r| r.spec);
        let world = self.world_spec(py)?;
        let query = self.query(py, &world)?;
        let planner = self.planner(py)?;
        let expansion = self.expansion(py)?;
        let budget = self.budget(py)?;
        Ok(RunConfig {
            robot,
            world,
            query,
            planner,
            expansion,
            heuristic: match self.heuristic {
                Some(name) => Heuristic::from_name(name).map_err(|e| errors::to_py(py, e))?,
                None => Heuristic::default(),
            },
            budget,
            seed: self.seed.unwrap_or(tread::config::DEFAULT_SEED),
            safety_margin_m: self.safety_margin,
            goal_tolerance: self.goal_tolerance,
            disc_goal: self.disc_goal.unwrap_or(false),
            threads: self.threads,
            optimise: match self.optimise {
                Some(false) => tread::Optimise::Off,
                Some(true) => tread::Optimise::On,
                None => tread::Optimise::default(),
            },
            // the run configuration's default (a config=... sets it)
            prune_with: tread::plan::PruneWith::default(),
        })
    }

    /// The world: a `tread.World` or a world string.
    fn world_spec(&self, py: Python<'_>) -> PyResult<WorldSpec> {
        match self.world {
            None => Err(errors::config(py, "world", "is missing: give a tread.World (or config=...)")),
            Some(w) => match w.cast::<PyWorld>() {
                Ok(w) => Ok(w.get().spec.clone()),
                Err(_) => {
                    let s: String = w.extract().map_err(|_| {
                        errors::config(py, "world", "must be a tread.World or a world string such as \"city:1\"")
                    })?;
                    parse_world(py, &s, tread::config::DEFAULT_RESOLUTION_M)
                }
            },
        }
    }

    /// The query: a start and goal given (a disc or a pose), a world's own (a scene, a
    /// dynobench problem, a passage), or a generated problem.
    fn query(&self, py: Python<'_>, world: &WorldSpec) -> PyResult<Option<Query>> {
        let is_scene =
            matches!(world, WorldSpec::Scene { .. } | WorldSpec::Dynobench { .. } | WorldSpec::Passage { .. });
        let problem = self.problem.unwrap_or(0);
        Ok(match (self.start, self.goal) {
            (Some(s), Some(g)) => {
                let s = pose3(py, s, "start")?;
                let g = convert::vector(py, g, "goal")?;
                if g.len() != 2 && g.len() != 3 {
                    return Err(errors::config(
                        py,
                        "goal",
                        format!("has {} numbers; a goal is x, y (a disc) or x, y, theta (a pose)", g.len()),
                    ));
                }
                Some(match g[..] {
                    [gx, gy, gth] => Query::Pose { start: [s.x, s.y, s.theta], goal: [gx, gy, gth] },
                    _ => Query::Given { start: [s.x, s.y, s.theta], goal: [g[0], g[1]] },
                })
            }
            (None, None) if is_scene && self.problem.is_none() && self.problem_seed.is_none() => None,
            // a scene's problem N: 0 its own, N >= 1 generated on its grid (as experiments number them)
            (None, None) if matches!(world, WorldSpec::Scene { .. }) => {
                Query::of_scene(problem, self.problem_seed.unwrap_or(tread::config::DEFAULT_PROBLEM_SEED))
            }
            (None, None) => Some(Query::Generated {
                index: problem,
                seed: self.problem_seed.unwrap_or(tread::config::DEFAULT_PROBLEM_SEED),
            }),
            _ => return Err(errors::config(py, "start", "and goal go together: give both or neither")),
        })
    }

    /// The planner and its tunables (the keyword arguments `plan` does not name itself), read by
    /// the planner's own declaration: a tunable it does not declare is refused.
    fn planner(&self, py: Python<'_>) -> PyResult<PlannerConfig> {
        let mut planner = match self.planner {
            Some(name) => PlannerConfig::from_name(name).map_err(|e| errors::to_py(py, e))?,
            None => PlannerConfig::default(),
        };
        for (key, value) in self.tunables.into_iter().flat_map(|t| t.iter()) {
            let name: String = key.extract()?;
            planner = planner.with(&name, tunable_value(py, &name, &value)?);
        }
        Ok(planner)
    }

    /// The expansion: the controllers, their cards, the first goal and the gates.
    fn expansion(&self, py: Python<'_>) -> PyResult<ExpansionSpec> {
        let first_goal = self
            .first_goal
            .map(|g| {
                FirstGoal::from_name(g).ok_or_else(|| {
                    errors::config(py, "first_goal", format!("is pursued, informed or random, not {g:?}"))
                })
            })
            .transpose()?;
        for card in [&self.rlc_policy, &self.slc_policy].into_iter().flatten() {
            require_card(card)?;
        }
        Ok(ExpansionSpec {
            kind: match self.expansion {
                Some(name) => ExpansionKind::from_name(name).map_err(|e| errors::to_py(py, e))?,
                None => ExpansionKind::default(),
            },
            first_goal,
            first: controller(py, self.first, "first")?,
            later: controller(py, self.later, "later")?,
            rlc_policy: self.rlc_policy.clone(),
            slc_policy: self.slc_policy.clone(),
            // what scripts/train writes, as the command line searches it
            policy_dirs: self
                .policy_dirs
                .clone()
                .unwrap_or_else(|| vec![PathBuf::from(tread::config::TRAINED_POLICY_DIR)]),
            gates: self.gates.unwrap_or(tread::config::DEFAULT_GATES),
        })
    }

    /// The budget: iterations, time, the first solution, memory and its reclaiming.
    fn budget(&self, py: Python<'_>) -> PyResult<Budget> {
        let reclaim = match self.reclaim {
            None => tread::plan::Reclaim::default(),
            Some(name) => tread::plan::Reclaim::from_name(name).ok_or_else(|| {
                let names: Vec<&str> = tread::plan::Reclaim::ALL.map(tread::plan::Reclaim::name).to_vec();
                let (last, rest) = names.split_last().expect("policies");
                errors::config(py, "reclaim", format!("is {name:?}; the policies are {} and {last}", rest.join(", ")))
            })?,
        };
        Ok(Budget::given(self.iterations, self.time, self.first_solution.unwrap_or(false))
            .with_memory_mib(self.max_memory_mib)
            .with_reclaim(reclaim))
    }
}

/// A tunable's value from Python: a bool, an int, a float or a str.
fn tunable_value(py: Python<'_>, name: &str, value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    use pyo3::types::{PyBool, PyFloat, PyInt};
    if value.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(value.extract()?))
    } else if value.is_instance_of::<PyInt>() {
        let v: i64 = value.extract().map_err(|_| errors::config(py, name, "is an integer out of range"))?;
        Ok(toml::Value::Integer(v))
    } else if value.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(value.extract()?))
    } else if value.is_instance_of::<PyString>() {
        Ok(toml::Value::String(value.extract()?))
    } else {
        Err(errors::config(
            py,
            name,
            format!(
                "is a {}; a planner's tunable is a bool, an int, a float or a str (or not a keyword of plan)",
                value.get_type().name()?
            ),
        ))
    }
}

/// A configuration given as a dict (a run configuration's tables), or TOML or JSON text.
fn config_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<RunConfig> {
    let text: String = if obj.is_instance_of::<PyDict>() {
        py.import("json")?.call_method1("dumps", (obj,))?.extract()?
    } else if obj.is_instance_of::<PyString>() {
        obj.extract()?
    } else {
        return Err(errors::config(py, "config", "must be a dict or TOML/JSON text (a tread::RunConfig)"));
    };
    RunConfig::parse(&text).map_err(|e| errors::to_py(py, e))
}

/// Raises `FileNotFoundError` for a file the configuration names that is not there.
fn check_files(cfg: &RunConfig) -> PyResult<()> {
    require_world_files(&cfg.world)?;
    if let Some(r) = &cfg.robot {
        if tread::systems::builtin::robot(r).is_none() {
            require_file("robot", r)?;
        }
    }
    if let Some(Query::File { path, .. }) = &cfg.query {
        require_file("query", &path.to_string_lossy())?;
    }
    for card in [&cfg.expansion.rlc_policy, &cfg.expansion.slc_policy].into_iter().flatten() {
        require_card(card)?;
    }
    Ok(())
}

/// A policy card given by the user: a file that must exist, or `shipped:NAME` (a shipped card of
/// the robot, which the set-up looks up and names in its error when there is none).
fn require_card(card: &std::path::Path) -> PyResult<()> {
    let name = card.to_string_lossy();
    if name.starts_with(tread::SHIPPED_PREFIX) {
        return Ok(());
    }
    require_file("policy card", &name)
}

/// Plans: sets the run up (robot, world, query, field, bounds, policies) and runs it with the
/// GIL released. See the stub (`tread/_tread.pyi`) for the arguments.
#[pyfunction]
#[pyo3(signature = (
    robot=None, world=None, start=None, goal=None, *, config=None, planner=None, expansion=None,
    heuristic=None, time=None,
    iterations=None, first_solution=None, max_memory_mib=None, reclaim=None, seed=None, rlc_policy=None, slc_policy=None, policy_dirs=None,
    first_goal=None, first=None, later=None, safety_margin=None, problem=None, problem_seed=None,
    threads=None, goal_tolerance=None, disc_goal=None, optimise=None, gates=None, **tunables
))]
#[allow(clippy::too_many_arguments)]
pub fn plan<'py>(
    py: Python<'py>,
    robot: Option<&Bound<'py, PyAny>>,
    world: Option<&Bound<'py, PyAny>>,
    start: Option<&Bound<'py, PyAny>>,
    goal: Option<&Bound<'py, PyAny>>,
    config: Option<&Bound<'py, PyAny>>,
    planner: Option<&str>,
    expansion: Option<&str>,
    heuristic: Option<&str>,
    time: Option<f64>,
    iterations: Option<u64>,
    first_solution: Option<bool>,
    max_memory_mib: Option<f64>,
    reclaim: Option<&str>,
    seed: Option<u64>,
    rlc_policy: Option<PathBuf>,
    slc_policy: Option<PathBuf>,
    policy_dirs: Option<Vec<PathBuf>>,
    first_goal: Option<&str>,
    first: Option<&str>,
    later: Option<&str>,
    safety_margin: Option<f64>,
    problem: Option<usize>,
    problem_seed: Option<u64>,
    threads: Option<usize>,
    goal_tolerance: Option<f64>,
    disc_goal: Option<bool>,
    optimise: Option<bool>,
    gates: Option<bool>,
    tunables: Option<&Bound<'py, PyDict>>,
) -> PyResult<PyResult_> {
    let args = PlanArgs {
        robot,
        world,
        start,
        goal,
        planner,
        expansion,
        tunables,
        heuristic,
        time,
        iterations,
        first_solution,
        max_memory_mib,
        reclaim,
        seed,
        rlc_policy,
        slc_policy,
        policy_dirs,
        first_goal,
        first,
        later,
        safety_margin,
        problem,
        problem_seed,
        threads,
        goal_tolerance,
        disc_goal,
        optimise,
        gates,
    };
    let cfg = match config {
        Some(_) if args.any() => {
            return Err(errors::config(py, "config", "is given with other arguments: give one or the other"));
        }
        Some(c) => config_arg(py, c)?,
        None => args.run_config(py)?,
    };
    cfg.validate().map_err(|e| errors::to_py(py, e))?;
    check_files(&cfg)?;
    run_config(py, cfg)
}

/// A solution and its feasibility as a dict.
fn dynobench_dict<'py>(
    py: Python<'py>,
    sol: &DynobenchSolution,
    f: &tread::world::dynobench::Feasibility,
    robot: &tread::systems::Robot,
) -> PyResult<Bound<'py, PyAny>> {
    let d = pyo3::types::PyDict::new(py);
    d.set_item("states", sol.states.clone())?;
    d.set_item("actions", sol.actions.clone())?;
    d.set_item("cost", sol.cost(robot))?;
    d.set_item("feasible", f.feasible())?;
    d.set_item("start_distance", f.start_distance)?;
    d.set_item("goal_distance", f.goal_distance)?;
    d.set_item("max_jump", f.max_jump)?;
    d.set_item("max_collision", f.max_collision)?;
    d.set_item("x_bound_distance", f.x_bound_distance)?;
    d.set_item("u_bound_distance", f.u_bound_distance)?;
    Ok(d.into_any())
}

/// Checks a dynobench solution file against its problem file by dynobench's rules, for the
/// problem's robot (or `robot`): the same dict as `Result.dynobench()`.
#[pyfunction]
#[pyo3(signature = (solution, problem, robot=None))]
pub fn check_dynobench<'py>(
    py: Python<'py>,
    solution: PathBuf,
    problem: PathBuf,
    robot: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    require_file("solution", &solution.to_string_lossy())?;
    require_file("problem", &problem.to_string_lossy())?;
    let (r, sol, f) = DynobenchSolution::check_files(&solution, &problem, robot).map_err(|e| errors::to_py(py, e))?;
    dynobench_dict(py, &sol, &f, &r)
}

/// Sets up and runs `cfg` with the GIL released.
fn run_config(py: Python<'_>, cfg: RunConfig) -> PyResult<PyResult_> {
    let t0 = Instant::now();
    let setup = py.detach(|| Setup::new(cfg)).map_err(|e| errors::to_py(py, e))?;
    let setup_secs = t0.elapsed().as_secs_f64();
    let cancel = Arc::new(AtomicBool::new(false));
    let mut obs =
        PyObserver { events: EventLog::default(), cancel: cancel.clone(), last_check: Instant::now(), interrupt: None };
    let out = py
        .detach(|| setup.run_config(setup.config(), &mut obs, Some(cancel.clone())))
        .map_err(|e| errors::to_py(py, e))?;
    let result =
        PyResult_ { setup: Arc::new(setup), out, events: obs.events, interrupted: obs.interrupt.is_some(), setup_secs };
    match obs.interrupt {
        None => Ok(result),
        Some(e) => {
            // the run stopped at the signal and kept what it found: hand it over with the
            // exception
            let r = Bound::new(py, result)?;
            e.value(py).setattr("result", r)?;
            Err(e)
        }
    }
}

/// What a run gave: the solution (replayed and checked), the anytime trace, the tree.
#[pyclass(name = "Result", module = "tread", frozen)]
pub struct PyResult_ {
    setup: Arc<Setup>,
    out: RunOutput,
    events: EventLog,
    interrupted: bool,
    setup_secs: f64,
}

#[pymethods]
impl PyResult_ {
    /// What the set-up chose where the call left it open (`tread::Setup::notes`): random
    /// controls for a robot without a learned controller, a card's Blossom number.
    #[getter]
    fn notes(&self) -> Vec<String> {
        self.setup.notes().to_vec()
    }

    /// Whether a solution was found.
    #[getter]
    fn solved(&self) -> bool {
        self.out.solution.is_some()
    }

    /// The solution's cost (s on obstacle maps, ∫ exp(K·c_tv) dt on cost maps), or `None`.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.out.solution.as_ref().map(|s| s.cost)
    }

    /// The problem's lower bound on any solution's cost.
    #[getter]
    fn lower_bound(&self) -> f64 {
        self.out.lower_bound
    }

    /// Cost over the lower bound, or `None`.
    #[getter]
    fn cost_over_lower_bound(&self) -> Option<f64> {
        self.out.solution.as_ref().map(|s| s.cost_over_lower_bound)
    }

    /// The lower bound that knows the robot's acceleration (`tread::Setup::dynamic_lower_bound`).
    #[getter]
    fn dynamic_lower_bound(&self) -> f64 {
        self.setup.dynamic_lower_bound()
    }

    /// Iterations done.
    #[getter]
    fn iterations(&self) -> u64 {
        self.out.outcome.iterations
    }

    /// Tree nodes.
    #[getter]
    fn nodes(&self) -> usize {
        self.out.outcome.tree.len()
    }

    /// Propagations made (edges tried).
    #[getter]
    fn propagations(&self) -> u64 {
        self.out.outcome.propagations
    }

    /// Why the run stopped: `iterations`, `time`, `first_solution`, `cancelled`, `memory` (its
    /// memory budget), `stalled`, `no_limit` or `finished`.
    #[getter]
    fn stop(&self) -> &'static str {
        self.out.outcome.stop.name()
    }

    /// The most the planner held at once, by its own count (bytes): what `max_memory_mib` is
    /// compared with.
    #[getter]
    fn peak_held_bytes(&self) -> usize {
        self.out.outcome.peak_held_bytes
    }

    /// What reclaiming the nodes that could not help did (`reclaim=`): a dict of `reclaims`
    /// (passes that removed nodes) and `nodes` (removed, all told).
    #[getter]
    fn reclaimed<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("reclaims", self.out.outcome.reclaimed.reclaims)?;
        d.set_item("nodes", self.out.outcome.reclaimed.nodes)?;
        Ok(d)
    }

    /// Seconds of planning.
    #[getter]
    fn plan_secs(&self) -> f64 {
        self.out.outcome.elapsed_secs
    }

    /// On a dynobench problem: the solution in dynobench's format and its feasibility by
    /// dynobench's rules, as a dict (`states`, `actions`, `cost`, `feasible` and each figure);
    /// `None` without a solution or off a dynobench world.
    fn dynobench<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        match DynobenchSolution::checked_run(&self.setup, &self.out).map_err(|e| errors::to_py(py, e))? {
            Some((sol, f)) => dynobench_dict(py, &sol, &f, self.setup.robot()).map(Some),
            None => Ok(None),
        }
    }

    /// Writes the solution as dynobench's YAML (states, actions, cost and the feasibility
    /// figures), atomically.
    ///
    /// Raises `ValueError` without a solution or off a dynobench world.
    fn write_dynobench(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let Some((sol, f)) =
            DynobenchSolution::checked_run(&self.setup, &self.out).map_err(|e| errors::to_py(py, e))?
        else {
            return Err(errors::config(py, "write_dynobench", "needs a solved run on a dynobench problem"));
        };
        let text = sol.to_yaml(self.setup.robot(), &f).map_err(|e| errors::to_py(py, e))?;
        tread::write_atomically(&path, text.as_bytes()).map_err(|e| errors::to_py(py, e))
    }

    /// Iterations per second of planning.
    #[getter]
    fn iterations_per_sec(&self) -> f64 {
        self.out.outcome.iterations as f64 / self.out.outcome.elapsed_secs.max(1e-9)
    }

    /// Seconds spent on the field and the lower bound (part of `setup_secs`).
    #[getter]
    fn preprocess_secs(&self) -> f64 {
        self.setup.preprocess_secs()
    }

    /// Seconds the set-up took (loading, field, bounds, policies).
    #[getter]
    fn setup_secs(&self) -> f64 {
        self.setup_secs
    }

    /// Seconds to the first solution, or `None`.
    #[getter]
    fn first_solution_secs(&self) -> Option<f64> {
        self.out.outcome.first_solution().map(|f| f.time_secs)
    }

    /// Iteration of the first solution, or `None`.
    #[getter]
    fn first_solution_iteration(&self) -> Option<u64> {
        self.out.outcome.first_solution().map(|f| f.iteration)
    }

    /// Whether Ctrl-C stopped the run (the result then holds what it had found).
    #[getter]
    fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// The solution's plan (controls and durations), or `None`.
    #[getter]
    fn plan(&self) -> Option<PyPlan> {
        let dt = self.setup.robot().system.step_secs();
        self.out.solution.as_ref().map(|s| PyPlan { plan: s.plan.clone(), step_secs: Some(dt) })
    }

    /// The state at every planner step of the replayed solution, the start first,
    /// (n, state_dim); `None` without a solution.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        self.out.solution.as_ref().map(|s| {
            let t = &s.trajectory;
            convert::array2(py, t.as_flat().to_vec(), t.len(), t.dim())
        })
    }

    /// The workspace pose (x, y, θ) of every state of the solution, (n, 3); `None` without one.
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray2<f64>>> {
        let sys = &*self.setup.robot().system;
        self.out.solution.as_ref().map(|s| {
            let data: Vec<f64> = s
                .trajectory
                .states()
                .flat_map(|st| {
                    let p = sys.pose(st);
                    [p.x, p.y, p.theta]
                })
                .collect();
            convert::array2(py, data, s.trajectory.len(), 3)
        })
    }

    /// The time (s) of every state of the solution, (n,); `None` without one.
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.out.solution.as_ref().map(|s| {
            let dt = s.trajectory.step_secs();
            convert::array1(py, (0..s.trajectory.len()).map(|i| i as f64 * dt).collect())
        })
    }

    /// The names of a state's numbers.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.setup.robot().system.state_names()
    }

    /// The anytime trace: a dict of equal-length arrays `time_secs`, `iteration`, `best_cost`
    /// (inf before the first solution), `nodes` and `optimised` (whether the optimiser made the
    /// improvement), a row per improvement and one at the end.
    #[getter]
    fn trace<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let t = &self.out.outcome.trace;
        let d = PyDict::new(py);
        d.set_item("time_secs", convert::array1(py, t.iter().map(|r| r.time_secs).collect()))?;
        d.set_item("iteration", convert::array1(py, t.iter().map(|r| r.iteration).collect()))?;
        d.set_item("best_cost", convert::array1(py, t.iter().map(|r| r.best_cost).collect()))?;
        d.set_item("nodes", convert::array1(py, t.iter().map(|r| r.nodes as u64).collect()))?;
        d.set_item("optimised", convert::array1(py, t.iter().map(|r| r.optimised).collect()))?;
        Ok(d)
    }

    /// The search tree, as arrays.
    #[getter]
    fn tree(&self, py: Python<'_>) -> PyResult<PyTree> {
        PyTree::new(py, &self.out.outcome.tree)
    }

    /// The run configuration that ran, as a dict (`tread::RunConfig`; `tread.plan(config=...)`
    /// takes it back).
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &serde_json::to_string(&self.out.config).expect("a run config serialises"))
    }

    /// The robot.
    #[getter]
    fn robot(&self) -> PyRobot {
        let cfg = self.setup.config();
        let r = self.setup.robot();
        PyRobot {
            spec: cfg.robot.clone().unwrap_or_else(|| r.origin.clone()),
            robot: r.clone(),
            of_scene: cfg.robot.is_none() && self.setup.world().scene.is_some(),
        }
    }

    /// The world.
    #[getter]
    fn world(&self) -> PyWorld {
        PyWorld { spec: self.setup.config().world.clone() }
    }

    /// The start pose (x, y, θ).
    #[getter]
    fn start(&self) -> (f64, f64, f64) {
        let p = self.setup.start_pose();
        (p.x, p.y, p.theta)
    }

    /// The goal disc (x, y, radius in m).
    #[getter]
    fn goal(&self) -> (f64, f64, f64) {
        let g = self.setup.problem().goal;
        (g.x, g.y, g.radius_m)
    }

    /// The safety margin (m) the collision check kept.
    #[getter]
    fn safety_margin_m(&self) -> f64 {
        self.setup.world().checker.safety_margin_m()
    }

    /// The collision check's tolerance (m).
    #[getter]
    fn collision_tolerance_m(&self) -> f64 {
        self.setup.world().checker.tolerance_m()
    }

    /// The solution as JSON, in the format of `tread plan --out FILE.json` (replayable with
    /// `tread propagate --plan-file`). Raises `ValueError` without a solution.
    fn to_json(&self, py: Python<'_>) -> PyResult<String> {
        Ok(self.solution_file(py)?.to_json())
    }

    /// Writes the solution as `tread plan --out` does: `.json` (the solution file) or `.csv`
    /// (the states), atomically. Raises `ValueError` without a solution.
    fn write(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let f = self.solution_file(py)?;
        let r = match path.extension().and_then(|e| e.to_str()) {
            Some("json") => f.write_json(&path),
            Some("csv") => f.write_states_csv(&path),
            _ => {
                return Err(errors::config(
                    py,
                    "path",
                    format!("{}: the solution is written as .json or .csv", path.display()),
                ))
            }
        };
        r.map_err(|e| errors::to_py(py, e))
    }

    /// Writes the run's rerun recording (`.rrd`), as `tread plan --record` does.
    fn record(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        record_result(py, self, &path)
    }

    fn __repr__(&self) -> String {
        match &self.out.solution {
            Some(s) => format!(
                "tread.Result(solved, cost {:.3}, {:.3} x the lower bound, {} iterations, {} nodes)",
                s.cost,
                s.cost_over_lower_bound,
                self.out.outcome.iterations,
                self.out.outcome.tree.len()
            ),
            None => format!(
                "tread.Result(not solved, {} iterations, {} nodes)",
                self.out.outcome.iterations,
                self.out.outcome.tree.len()
            ),
        }
    }
}

impl PyResult_ {
    fn solution_file(&self, py: Python<'_>) -> PyResult<tread::SolutionFile> {
        self.out
            .solution_file(&self.setup)
            .ok_or_else(|| errors::config(py, "result", "holds no solution (the run found none within its budget)"))
    }
}

/// A search tree as arrays, for plotting and analysis.
#[pyclass(name = "Tree", module = "tread", frozen)]
pub struct PyTree {
    #[pyo3(get)]
    /// The state of every node, (n, state_dim).
    states: Py<PyArray2<f64>>,
    #[pyo3(get)]
    /// The workspace pose (x, y, θ) of every node, (n, 3).
    poses: Py<PyArray2<f64>>,
    #[pyo3(get)]
    /// The parent of every node, (n,) int64; -1 for the root.
    parents: Py<PyArray1<i64>>,
    #[pyo3(get)]
    /// The cost-to-come of every node, (n,).
    costs: Py<PyArray1<f64>>,
    #[pyo3(get)]
    /// Whether each node is in the goal region, (n,) bool.
    in_goal: Py<PyArray1<bool>>,
    #[pyo3(get)]
    /// The poses (x, y, θ, float32) along every edge, one after another, (p, 3).
    edge_poses: Py<PyArray2<f32>>,
    #[pyo3(get)]
    /// Where each node's edge lies in `edge_poses`: node i's edge is rows
    /// `edge_offsets[i]:edge_offsets[i + 1]` (empty for the root), (n + 1,) int64.
    edge_offsets: Py<PyArray1<i64>>,
}

impl PyTree {
    fn new(py: Python<'_>, tree: &Tree) -> PyResult<PyTree> {
        let n = tree.len();
        let dim = tree.nodes().next().map_or(0, |(id, _)| tree.state(id).len());
        let mut states = Vec::with_capacity(n * dim);
        let mut poses = Vec::with_capacity(n * 3);
        let mut parents = Vec::with_capacity(n);
        let mut costs = Vec::with_capacity(n);
        let mut in_goal = Vec::with_capacity(n);
        let mut edge = Vec::new();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0i64);
        for (id, node) in tree.nodes() {
            states.extend_from_slice(tree.state(id));
            poses.extend([node.pose.x, node.pose.y, node.pose.theta]);
            parents.push(node.parent.map_or(-1, |p| i64::from(p.0)));
            costs.push(node.g);
            in_goal.push(node.in_goal);
            for p in tree.edge_poses(id) {
                edge.extend_from_slice(p);
            }
            offsets.push((edge.len() / 3) as i64);
        }
        let p = edge.len() / 3;
        Ok(PyTree {
            states: convert::array2(py, states, n, dim).unbind(),
            poses: convert::array2(py, poses, n, 3).unbind(),
            parents: convert::array1(py, parents).unbind(),
            costs: convert::array1(py, costs).unbind(),
            in_goal: convert::array1(py, in_goal).unbind(),
            edge_poses: convert::array2_f32(py, edge, p, 3).unbind(),
            edge_offsets: convert::array1(py, offsets).unbind(),
        })
    }
}

#[pymethods]
impl PyTree {
    /// The (x, y) polyline of every edge, a list of (k, 2) float32 arrays (what
    /// `matplotlib.collections.LineCollection` takes).
    fn edge_paths<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let poses = self.edge_poses.bind(py).readonly();
        let poses = poses.as_array();
        let offsets = self.edge_offsets.bind(py).readonly();
        let offsets = offsets.as_slice()?;
        let list = PyList::empty(py);
        for w in offsets.windows(2) {
            let (a, b) = (w[0] as usize, w[1] as usize);
            if b > a {
                let xy: Vec<f32> = (a..b).flat_map(|i| [poses[[i, 0]], poses[[i, 1]]]).collect();
                list.append(convert::array2_f32(py, xy, b - a, 2))?;
            }
        }
        Ok(list)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.parents.bind(py).len()
    }
}

fn record_result(py: Python<'_>, r: &PyResult_, path: &std::path::Path) -> PyResult<()> {
    py.detach(|| -> Result<(), tread_rerun::RecordError> {
        let mut rec = tread_rerun::Recorder::create(path)?;
        rec.log_run(&r.setup, &r.out, &r.events)?;
        rec.finish()
    })
    .map_err(|e| errors::record_to_py(py, e))
}

/// Writes `result`'s rerun recording (`.rrd`) to `path`: the same recording as
/// `tread plan --record` writes for the same run.
#[pyfunction]
pub fn record(py: Python<'_>, result: &PyResult_, path: PathBuf) -> PyResult<()> {
    record_result(py, result, &path)
}

/// The planners `plan` can run, with their declared tunables: a list of dicts, each with
/// `name`, `summary` and `params` (a list of dicts: `name`, `kind`, `default`, `range`, `doc`).
#[pyfunction]
pub fn planners(py: Python<'_>) -> PyResult<Bound<'_, pyo3::types::PyList>> {
    let list = pyo3::types::PyList::empty(py);
    for entry in tread::planners::PLANNERS {
        let d = PyDict::new(py);
        d.set_item("name", entry.name())?;
        d.set_item("summary", entry.summary())?;
        let params = pyo3::types::PyList::empty(py);
        for p in entry.params() {
            let pd = PyDict::new(py);
            pd.set_item("name", p.name)?;
            pd.set_item("kind", p.kind)?;
            pd.set_item("default", p.default)?;
            pd.set_item("range", p.range)?;
            pd.set_item("doc", p.doc)?;
            params.append(pd)?;
        }
        d.set_item("params", params)?;
        list.append(d)?;
    }
    Ok(list)
}
