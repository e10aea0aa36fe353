//! `Robot`, `World`, `Field`, `Plan`, `Propagation` and `propagate`.

use std::path::Path;

use numpy::{PyArray1, PyArray2, PyArray3};
use pyo3::prelude::*;
use tread::core::{Plan, Pose2};
use tread::systems::Robot;
use tread::WorldSpec;

use crate::convert;
use crate::errors;

/// Raises `FileNotFoundError` unless `path` is a file.
pub(crate) fn require_file(what: &str, path: &str) -> PyResult<()> {
    if Path::new(path).is_file() {
        return Ok(());
    }
    Err(errors::file_not_found(format!("{what}: {path}: no such file"), path))
}

/// A robot: a built-in one or an MJCF file, with its bounds, step and footprint.
#[pyclass(name = "Robot", module = "tread", frozen)]
pub struct PyRobot {
    /// As a run configuration names it.
    pub(crate) spec: String,
    pub(crate) robot: Robot,
    /// A scene's own robot (simulated with the scene's obstacles): a run configuration leaves it
    /// out, the scene brings it.
    pub(crate) of_scene: bool,
}

impl PyRobot {
    pub(crate) fn load(py: Python<'_>, spec: &str) -> PyResult<PyRobot> {
        let robot = py.detach(|| tread::load_robot(spec)).map_err(|e| errors::to_py(py, e))?;
        Ok(PyRobot { spec: spec.to_owned(), robot, of_scene: false })
    }
}

#[pymethods]
impl PyRobot {
    /// A built-in robot: `first-order`, `second-order` or `segway`.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<PyRobot> {
        if tread::systems::builtin::robot(name).is_none() {
            let names: Vec<_> = tread::systems::builtin::ROBOTS.iter().map(|(n, _)| *n).collect();
            return Err(errors::config(
                py,
                "robot",
                format!("{name:?} is not a built-in robot ({})", names.join(", ")),
            ));
        }
        PyRobot::load(py, name)
    }

    /// A robot from its MJCF file (an analytic drive or any actuated MuJoCo model).
    #[staticmethod]
    fn from_mjcf(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyRobot> {
        let p = path.to_string_lossy().into_owned();
        require_file("robot", &p)?;
        let robot = py.detach(|| tread::systems::load_robot(&path)).map_err(|e| errors::to_py(py, e.into()))?;
        Ok(PyRobot { spec: p, robot, of_scene: false })
    }

    /// As a run configuration names it (a built-in name or the MJCF path; a scene's robot is
    /// named by where it came from, and a run leaves it out: the scene brings it).
    #[getter]
    fn spec(&self) -> &str {
        &self.spec
    }

    /// The MJCF model's name.
    #[getter]
    fn name(&self) -> &str {
        self.robot.model.model_name()
    }

    /// The system's name (`diff_drive_first_order`, `diff_drive_second_order`, or the MJCF
    /// model's name for a MuJoCo robot).
    #[getter]
    fn system(&self) -> String {
        self.robot.system.name().to_owned()
    }

    /// Hex SHA-256 of its MJCF file (what policy cards and solution files pin).
    #[getter]
    fn model_sha256(&self) -> &str {
        &self.robot.model_sha256
    }

    /// The names of the numbers of a state.
    #[getter]
    fn state_names(&self) -> Vec<String> {
        self.robot.system.state_names()
    }

    /// Numbers in a state.
    #[getter]
    fn state_dim(&self) -> usize {
        self.robot.system.state_dim()
    }

    /// Numbers in a control.
    #[getter]
    fn control_dim(&self) -> usize {
        self.robot.system.control_bounds().dim()
    }

    /// The controls' lower and upper bounds, as two arrays.
    #[getter]
    fn control_bounds<'py>(&self, py: Python<'py>) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let b = self.robot.system.control_bounds();
        (convert::array1(py, b.lo().to_vec()), convert::array1(py, b.hi().to_vec()))
    }

    /// Seconds per planner step.
    #[getter]
    fn step_secs(&self) -> f64 {
        self.robot.system.step_secs()
    }

    /// The footprint's outline in the robot's frame (m), one vertex per row (k × 2).
    #[getter]
    fn footprint<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v = self.robot.system.footprint().vertices();
        convert::array2(py, v.iter().flatten().copied().collect(), v.len(), 2)
    }

    /// Radius of the largest circle inside the footprint (m).
    #[getter]
    fn inscribed_radius_m(&self) -> f64 {
        self.robot.system.footprint().inscribed_radius()
    }

    /// Radius of the smallest circle around the footprint (m).
    #[getter]
    fn bounding_radius_m(&self) -> f64 {
        self.robot.system.footprint().bounding_radius()
    }

    /// Top speed (m/s).
    #[getter]
    fn max_speed_mps(&self) -> f64 {
        self.robot.system.max_speed_mps()
    }

    /// The goal disc's radius (m) (`tread:goal_radius`).
    #[getter]
    fn goal_radius_m(&self) -> f64 {
        self.robot.goal_radius_m
    }

    /// The clearance it keeps from obstacles (m) (`tread:safety_margin`).
    #[getter]
    fn safety_margin_m(&self) -> f64 {
        self.robot.safety_margin_m
    }

    /// Range of planner steps a random control is held, inclusive (`tread:hold_steps`).
    #[getter]
    fn hold_steps(&self) -> (u32, u32) {
        self.robot.hold_steps
    }

    /// The state of the robot at rest at `pose` (x, y, θ).
    fn rest_state<'py>(&self, py: Python<'py>, pose: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let p = pose3(py, pose, "pose")?;
        let mut s = vec![0.0; self.robot.system.state_dim()];
        self.robot.system.rest_state(p, &mut s);
        Ok(convert::array1(py, s))
    }

    /// The workspace pose (x, y, θ) of a state.
    fn pose(&self, py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<(f64, f64, f64)> {
        let s = convert::vector(py, state, "state")?;
        if s.len() != self.robot.system.state_dim() {
            return Err(errors::config(
                py,
                "state",
                format!("has {} numbers; a state has {}", s.len(), self.robot.system.state_dim()),
            ));
        }
        let p = self.robot.system.pose(&s);
        Ok((p.x, p.y, p.theta))
    }

    fn __repr__(&self) -> String {
        format!(
            "tread.Robot({:?}: {}, {} s per step)",
            self.spec,
            self.robot.system.name(),
            self.robot.system.step_secs()
        )
    }
}

/// A pose (x, y, θ) from a 3-sequence, finite.
pub(crate) fn pose3(py: Python<'_>, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Pose2> {
    let v = convert::vector(py, obj, what)?;
    if v.len() != 3 {
        return Err(errors::config(py, what, format!("has {} numbers; a pose is x, y, θ", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(errors::config(py, what, format!("holds {x}; every number must be finite")));
    }
    Ok(Pose2::new(v[0], v[1], v[2]))
}

/// A world: a Moving AI map, a generated city, a cost map, generated terrain or a MuJoCo scene.
/// It is a description; what it needs is loaded when it is used.
#[pyclass(name = "World", module = "tread", frozen)]
pub struct PyWorld {
    pub(crate) spec: WorldSpec,
}

impl PyWorld {
    fn new(py: Python<'_>, spec: WorldSpec) -> PyResult<PyWorld> {
        spec.validate().map_err(|e| errors::to_py(py, e))?;
        Ok(PyWorld { spec })
    }

    /// Loads it for `robot` (`None`: the scene's robot for a scene, else `first-order`).
    fn load(&self, py: Python<'_>, robot: Option<&PyRobot>) -> PyResult<(Robot, tread::World)> {
        let spec = robot.filter(|r| !r.of_scene).map(|r| r.spec.clone());
        py.detach(|| tread::World::load(&self.spec, spec.as_deref())).map_err(|e| errors::to_py(py, e))
    }
}

#[pymethods]
impl PyWorld {
    /// A Moving AI `.map` file at `resolution` metres per cell.
    #[staticmethod]
    #[pyo3(signature = (path, resolution=tread::config::DEFAULT_RESOLUTION_M))]
    fn moving_ai(py: Python<'_>, path: std::path::PathBuf, resolution: f64) -> PyResult<PyWorld> {
        let spec = WorldSpec::Map { path, resolution_m: resolution };
        require_world_files(&spec)?;
        PyWorld::new(py, spec)
    }

    /// A generated city (a seeded street grid) of `size` × `size` cells.
    #[staticmethod]
    #[pyo3(signature = (seed=1, size=128, resolution=tread::config::DEFAULT_RESOLUTION_M))]
    fn city(py: Python<'_>, seed: u64, size: usize, resolution: f64) -> PyResult<PyWorld> {
        PyWorld::new(py, WorldSpec::City { seed, size, resolution_m: resolution })
    }

    /// A cost map: a PGM/PNG image (black easy, white impassable) or a shipped one by name
    /// (`terrain_1`, `terrain_2`, `terrain_3`).
    #[staticmethod]
    #[pyo3(signature = (path_or_name, resolution=tread::config::DEFAULT_RESOLUTION_M))]
    fn costmap(py: Python<'_>, path_or_name: std::path::PathBuf, resolution: f64) -> PyResult<PyWorld> {
        let spec = WorldSpec::CostMap { path: path_or_name, resolution_m: resolution };
        require_world_files(&spec)?;
        PyWorld::new(py, spec)
    }

    /// Generated terrain (a seeded cost map) of `size` × `size` cells.
    #[staticmethod]
    #[pyo3(signature = (seed=1, size=128, resolution=tread::config::DEFAULT_RESOLUTION_M))]
    fn terrain(py: Python<'_>, seed: u64, size: usize, resolution: f64) -> PyResult<PyWorld> {
        PyWorld::new(py, WorldSpec::Terrain { seed, size, resolution_m: resolution })
    }

    /// A MuJoCo scene: a built-in one (`corridor`, `pillars`, `gap`; the terrains `ridge`,
    /// `valley`, `bumps`) or a scene MJCF file. It brings its robot, start and goal.
    #[staticmethod]
    fn scene(py: Python<'_>, name_or_path: &str) -> PyResult<PyWorld> {
        if tread::systems::builtin::scene(name_or_path).is_none() {
            let names: Vec<_> = tread::systems::builtin::SCENES.iter().map(|(n, _)| *n).collect();
            if !Path::new(name_or_path).is_file() {
                return Err(errors::file_not_found(
                    format!(
                        "world.scene: {name_or_path:?} is neither a built-in scene ({}) nor a scene MJCF file",
                        names.join(", ")
                    ),
                    name_or_path,
                ));
            }
        }
        PyWorld::new(py, WorldSpec::Scene { scene: name_or_path.to_owned() })
    }

    /// A dynobench problem file (`envs/<model>/<name>.yaml`): its box and sphere obstacles
    /// (exact on the grid), `min`/`max` bounding the robot's centre, its robot (the file's
    /// `type`), start and goal pose. `tread.plan(world=tread.World.dynobench(path))` plans it.
    #[staticmethod]
    fn dynobench(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyWorld> {
        let spec = WorldSpec::Dynobench { path };
        require_world_files(&spec)?;
        PyWorld::new(py, spec)
    }

    /// A generated narrow-passage problem sized to the robot it is planned for: `kind` is
    /// `door`, `slot`, `alley` or `rooms`, the opening `width` × the robot's drive-through width
    /// (in [1, 4]), the layout, start and goal drawn from `seed`. `tread.plan` takes its own
    /// start and goal.
    #[staticmethod]
    #[pyo3(signature = (kind, width, seed=1))]
    fn passage(py: Python<'_>, kind: &str, width: f64, seed: u64) -> PyResult<PyWorld> {
        let passage = tread::world::passages::PassageKind::from_name(kind)
            .map_err(|e| errors::to_py(py, tread::Error::config("kind", e)))?;
        let spec = WorldSpec::Passage { passage, width, seed };
        spec.validate().map_err(|e| errors::to_py(py, e))?;
        PyWorld::new(py, spec)
    }

    /// A world as the command line writes it: `city:SEED[:SIZE]`, `terrain:SEED[:SIZE]`,
    /// `passage:KIND:WIDTH[:SEED]`, `scene:NAME`, a shipped cost map's name, a `.pgm`/`.png`
    /// cost map or a `.map` file.
    #[staticmethod]
    #[pyo3(signature = (spec, resolution=tread::config::DEFAULT_RESOLUTION_M))]
    fn parse(py: Python<'_>, spec: &str, resolution: f64) -> PyResult<PyWorld> {
        let w = parse_world(py, spec, resolution)?;
        PyWorld::new(py, w)
    }

    /// As the command line writes it (`city:1:128`, `scene:corridor`, a path).
    #[getter]
    fn label(&self) -> String {
        self.spec.label()
    }

    /// The world as a run configuration's `world` table (a dict).
    #[getter]
    fn spec<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &serde_json::to_string(&self.spec).expect("a world spec serialises"))
    }

    /// Whether it is a cost map.
    #[getter]
    fn is_cost_map(&self) -> bool {
        self.spec.is_cost_map()
    }

    /// The scene's robot (for a scene), else `None`.
    fn robot(&self, py: Python<'_>) -> PyResult<Option<PyRobot>> {
        match &self.spec {
            WorldSpec::Scene { .. } => {
                let (robot, _) = self.load(py, None)?;
                Ok(Some(PyRobot { spec: robot.origin.clone(), robot, of_scene: true }))
            }
            _ => Ok(None),
        }
    }

    /// Metres per cell.
    fn resolution_m(&self, py: Python<'_>) -> PyResult<f64> {
        match &self.spec {
            WorldSpec::Scene { .. } => Ok(self.load(py, None)?.1.checker.grid().frame().resolution_m),
            s => Ok(s.resolution_m()),
        }
    }

    /// The occupancy grid as a (height, width) bool array, True where a cell is blocked. Row
    /// `iy` is y = (iy + 0.5) × resolution (y up: draw it with `origin="lower"`). Cost maps
    /// block their impassable cells.
    fn occupancy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let grid = match &self.spec {
            WorldSpec::Scene { .. } => self.load(py, None)?.1.checker.grid().clone(),
            s => py.detach(|| tread::load_grid(s)).map_err(|e| errors::to_py(py, e))?.0,
        };
        let f = *grid.frame();
        Ok(convert::array2_bool(py, grid.cells().to_vec(), f.height, f.width))
    }

    /// The cost map's c_tv in [0, 1] as a (height, width) float64 array (rows as in
    /// `occupancy`), or `None` for a world without costs.
    fn costs<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyArray2<f64>>>> {
        if !self.spec.is_cost_map() {
            return Ok(None);
        }
        let (_, map) = py.detach(|| tread::load_grid(&self.spec)).map_err(|e| errors::to_py(py, e))?;
        let m = map.expect("a cost-map world has a cost map");
        let f = *m.frame();
        Ok(Some(convert::array2(py, m.costs().iter().map(|&c| f64::from(c)).collect(), f.height, f.width)))
    }

    /// The local-goal field toward `goal` (x, y in m) that a run of `robot` here uses (the
    /// medial-axis field with the robot's inscribed radius as clearance among obstacles,
    /// modified Theta* on cost maps): h* and φ for every cell.
    #[pyo3(signature = (goal, robot=None))]
    fn field(&self, py: Python<'_>, goal: &Bound<'_, PyAny>, robot: Option<&PyRobot>) -> PyResult<PyField> {
        let g = convert::vector(py, goal, "goal")?;
        if g.len() != 2 {
            return Err(errors::config(py, "goal", format!("has {} numbers; a goal is x, y", g.len())));
        }
        let (robot, world) = self.load(py, robot)?;
        let field = py.detach(|| world.field(&robot, (g[0], g[1]))).map_err(|e| errors::to_py(py, e))?;
        Ok(PyField { field })
    }

    /// The routes from `start` to `goal` (x, y in m each) that the optimiser's route pursuits of
    /// a run of `robot` here follow: one (n, 2) array of corners per margin off the walls
    /// (`tread::world::ROUTE_MARGINS_M`), the goal last; an empty list on a cost map.
    #[pyo3(signature = (start, goal, robot=None))]
    fn routes<'py>(
        &self,
        py: Python<'py>,
        start: &Bound<'_, PyAny>,
        goal: &Bound<'_, PyAny>,
        robot: Option<&PyRobot>,
    ) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        let s = convert::vector(py, start, "start")?;
        let g = convert::vector(py, goal, "goal")?;
        for (what, v) in [("start", &s), ("goal", &g)] {
            if v.len() != 2 {
                return Err(errors::config(py, what, format!("has {} numbers; it is x, y", v.len())));
            }
            if v.iter().any(|x| !x.is_finite()) {
                return Err(errors::config(py, what, format!("holds {v:?}; every number must be finite")));
            }
        }
        let (robot, world) = self.load(py, robot)?;
        let Some(routes) = py.detach(|| world.routes(&robot, (g[0], g[1]))).map_err(|e| errors::to_py(py, e))? else {
            return Ok(Vec::new());
        };
        let mut path = Vec::new();
        let mut out = Vec::with_capacity(routes.margins().len());
        for k in 0..routes.margins().len() {
            if !routes.route_into(k, s[0], s[1], &mut path) {
                return Err(errors::config(
                    py,
                    "start",
                    format!(
                        "{} {}: no route to the goal from there (off the map, in an obstacle, or cut off from the goal)",
                        s[0], s[1]
                    ),
                ));
            }
            out.push(convert::array2(py, path.iter().flatten().copied().collect(), path.len(), 2));
        }
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!("tread.World({:?})", self.spec.label())
    }
}

/// A world string as the command line takes it, its files checked (`FileNotFoundError`).
pub(crate) fn parse_world(py: Python<'_>, spec: &str, resolution: f64) -> PyResult<WorldSpec> {
    let w = WorldSpec::parse(spec, resolution).map_err(|e| errors::to_py(py, e))?;
    require_world_files(&w)?;
    Ok(w)
}

/// Raises `FileNotFoundError` for a map or cost-map file of `spec` that is not there (a shipped
/// cost map's name needs no file; scenes are checked by name or file where they are made).
pub(crate) fn require_world_files(spec: &WorldSpec) -> PyResult<()> {
    match spec {
        WorldSpec::Map { path, .. } | WorldSpec::Dynobench { path } => require_file("world", &path.to_string_lossy()),
        WorldSpec::CostMap { path, .. } => {
            let name = path.to_string_lossy();
            if tread::world::SHIPPED_FILES.iter().any(|(n, _)| *n == name) {
                return Ok(());
            }
            require_file("world", &name)
        }
        _ => Ok(()),
    }
}

/// JSON text as Python objects (through the `json` module).
pub(crate) fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// The local-goal field of a world toward a goal.
#[pyclass(name = "Field", module = "tread", frozen)]
pub struct PyField {
    field: tread::Field,
}

#[pymethods]
impl PyField {
    /// h* per cell, (height, width): the distance to the goal (m) along the field among
    /// obstacles, the cost-weighted distance on cost maps; inf where the goal is unreachable.
    #[getter]
    fn h_star<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let f = *self.field.frame();
        convert::array2(py, (0..f.len()).map(|i| self.field.h_cell(i)).collect(), f.height, f.width)
    }

    /// φ per cell, (height, width, 2): the informed local goal (x, y in m) from the cell's
    /// centre; NaN where the goal is unreachable.
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f64>> {
        let f = *self.field.frame();
        let mut out = Vec::with_capacity(f.len() * 2);
        for i in 0..f.len() {
            let (ix, iy) = f.coords(i);
            let c = f.center(ix, iy);
            let g = self.field.local_goal(c.0, c.1).unwrap_or((f64::NAN, f64::NAN));
            out.extend([g.0, g.1]);
        }
        convert::array3(py, out, (f.height, f.width, 2))
    }

    /// The medial axis, (height, width) bool (all False on cost maps).
    #[getter]
    fn medial_axis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<bool>> {
        let f = *self.field.frame();
        convert::array2_bool(py, (0..f.len()).map(|i| self.field.is_medial(i)).collect(), f.height, f.width)
    }

    /// The goal (x, y in m).
    #[getter]
    fn goal(&self) -> (f64, f64) {
        self.field.goal()
    }

    /// Metres per cell.
    #[getter]
    fn resolution_m(&self) -> f64 {
        self.field.frame().resolution_m
    }

    /// h* at a point (its cell's; inf outside or unreachable).
    fn h(&self, x: f64, y: f64) -> f64 {
        let f = self.field.frame();
        f.cell_of(x, y).map_or(f64::INFINITY, |(ix, iy)| self.field.h_cell(f.index(ix, iy)))
    }

    /// φ at a point, or `None` where the goal is unreachable.
    fn local_goal(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        self.field.local_goal(x, y)
    }

    /// The goal RLC's pursuit steers to from a point, `lookahead_m` ahead: φ followed that far,
    /// on the medial axis in a narrow street; `None` where the goal is unreachable.
    fn pursuit_goal(&self, py: Python<'_>, x: f64, y: f64, lookahead_m: f64) -> PyResult<Option<(f64, f64)>> {
        self.field.pursuit_goal(x, y, lookahead_m).map_err(|e| errors::to_py(py, e))
    }
}

/// A plan: controls, each held for a number of planner steps.
#[pyclass(name = "Plan", module = "tread", frozen)]
pub struct PyPlan {
    pub(crate) plan: Plan,
    /// Seconds per step, when known (a plan made for a robot, or a result's).
    pub(crate) step_secs: Option<f64>,
}

#[pymethods]
impl PyPlan {
    /// `controls` (k × control_dim), each held for `steps[i]` planner steps (whole, ≥ 1).
    #[new]
    fn py_new(py: Python<'_>, controls: &Bound<'_, PyAny>, steps: &Bound<'_, PyAny>) -> PyResult<PyPlan> {
        let (data, rows, c) = convert::matrix(py, controls, "controls")?;
        let st = convert::vector(py, steps, "steps")?;
        if st.len() != rows {
            return Err(errors::config(py, "steps", format!("has {} entries for {rows} controls", st.len())));
        }
        let mut plan = Plan::new(c);
        for (i, &s) in st.iter().enumerate() {
            if !(s.fract() == 0.0 && (1.0..=f64::from(u32::MAX)).contains(&s)) {
                return Err(errors::config(
                    py,
                    "steps",
                    format!("entry {i} is {s}; a control is held for a whole number of steps in 1..={}", u32::MAX),
                ));
            }
            plan.push(&data[i * c..(i + 1) * c], s as u32);
        }
        Ok(PyPlan { plan, step_secs: None })
    }

    /// The plan for `robot` that holds `controls[i]` for `durations[i]` seconds (each a whole
    /// number of the robot's planner steps, to 1e-9 of a step).
    #[staticmethod]
    fn from_durations(
        py: Python<'_>,
        robot: &PyRobot,
        controls: &Bound<'_, PyAny>,
        durations: &Bound<'_, PyAny>,
    ) -> PyResult<PyPlan> {
        let dt = robot.robot.system.step_secs();
        let d = convert::vector(py, durations, "durations")?;
        let mut steps = Vec::with_capacity(d.len());
        for (i, &t) in d.iter().enumerate() {
            let n = t / dt;
            if !(n.is_finite() && n >= 0.5 && (n - n.round()).abs() <= 1e-9 * n.max(1.0) && n <= f64::from(u32::MAX)) {
                return Err(errors::config(
                    py,
                    "durations",
                    format!("entry {i} is {t} s; it must be a whole number ≥ 1 of the robot's {dt} s steps"),
                ));
            }
            steps.push(n.round());
        }
        let steps = convert::array1(py, steps);
        let mut p = PyPlan::py_new(py, controls, steps.as_any())?;
        p.step_secs = Some(dt);
        Ok(p)
    }

    /// The controls, (k, control_dim).
    #[getter]
    fn controls<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let c = self.plan.control_dim();
        let data: Vec<f64> = self.plan.segments().flat_map(|s| s.control.to_vec()).collect();
        convert::array2(py, data, self.plan.len(), c)
    }

    /// Planner steps each control is held, (k,) uint32.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        convert::array1(py, self.plan.segments().map(|s| s.steps).collect())
    }

    /// Seconds each control is held, (k,), or `None` when the step is unknown.
    #[getter]
    fn durations<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.step_secs.map(|dt| convert::array1(py, self.plan.segments().map(|s| f64::from(s.steps) * dt).collect()))
    }

    /// Seconds per planner step, when known.
    #[getter]
    fn step_secs(&self) -> Option<f64> {
        self.step_secs
    }

    /// Planner steps in all.
    #[getter]
    fn total_steps(&self) -> u64 {
        self.plan.total_steps()
    }

    fn __len__(&self) -> usize {
        self.plan.len()
    }

    fn __repr__(&self) -> String {
        format!("tread.Plan({} segments, {} steps)", self.plan.len(), self.plan.total_steps())
    }
}

/// A propagated plan: the states, and whether it is valid.
#[pyclass(name = "Propagation", module = "tread", frozen)]
pub struct PyPropagation {
    states: Vec<f64>,
    dim: usize,
    poses: Vec<f64>,
    step_secs: f64,
    invalid: Option<String>,
    cost: Option<f64>,
}

#[pymethods]
impl PyPropagation {
    /// The state at every planner step, the start first, (n, state_dim); up to the failing step
    /// when the propagation failed.
    #[getter]
    fn states<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::array2(py, self.states.clone(), self.states.len() / self.dim.max(1), self.dim)
    }

    /// The workspace pose (x, y, θ) of every state, (n, 3).
    #[getter]
    fn poses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        convert::array2(py, self.poses.clone(), self.poses.len() / 3, 3)
    }

    /// The time of every state (s), (n,).
    #[getter]
    fn times<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let n = self.poses.len() / 3;
        convert::array1(py, (0..n).map(|i| i as f64 * self.step_secs).collect())
    }

    /// Whether the propagation succeeded and (with a world) the motion stays clear of it.
    #[getter]
    fn valid(&self) -> bool {
        self.invalid.is_none()
    }

    /// Why it is invalid, or `None`.
    #[getter]
    fn reason(&self) -> Option<&str> {
        self.invalid.as_deref()
    }

    /// The trajectory's cost in the world (s, or ∫ exp(K·c_tv) dt on cost maps); `None`
    /// without a world.
    #[getter]
    fn cost(&self) -> Option<f64> {
        self.cost
    }

    fn __repr__(&self) -> String {
        let n = self.poses.len() / 3;
        match &self.invalid {
            None => format!("tread.Propagation({n} states, valid)"),
            Some(r) => format!("tread.Propagation({n} states, invalid: {r})"),
        }
    }
}

/// Propagates `plan` from `start` with the propagator the planner uses: `start` is a pose
/// (x, y, θ; the robot at rest there) or a whole state. With a `world`, the trajectory is also
/// checked in it as the planner checks edges (the motion between states included).
#[pyfunction]
#[pyo3(signature = (robot, plan, start, world=None, safety_margin=None))]
pub fn propagate(
    py: Python<'_>,
    robot: &Bound<'_, PyAny>,
    plan: &PyPlan,
    start: &Bound<'_, PyAny>,
    world: Option<&PyWorld>,
    safety_margin: Option<f64>,
) -> PyResult<PyPropagation> {
    let robot = robot_arg(py, robot)?;
    let sys = robot.robot.system.clone();
    let s = convert::vector(py, start, "start")?;
    let start = if s.len() == 3 && sys.state_dim() != 3 {
        let mut st = vec![0.0; sys.state_dim()];
        sys.rest_state(pose3(py, start, "start")?, &mut st);
        st
    } else {
        s
    };
    let loaded = match world {
        Some(w) => Some(
            py.detach(|| {
                let spec = (!robot.of_scene).then_some(robot.spec.as_str());
                tread::World::load_with_margin(&w.spec, spec, safety_margin)
            })
            .map_err(|e| errors::to_py(py, e))?
            .1,
        ),
        None if safety_margin.is_some() => {
            return Err(errors::config(py, "safety_margin_m", "is given without a world to keep it from"))
        }
        None => None,
    };
    let (trajectory, invalid) = py
        .detach(|| tread::propagate(&robot.robot, loaded.as_ref(), &start, &plan.plan))
        .map_err(|e| errors::to_py(py, e))?;
    let poses: Vec<f64> = trajectory
        .states()
        .flat_map(|st| {
            let p = sys.pose(st);
            [p.x, p.y, p.theta]
        })
        .collect();
    let cost = loaded.as_ref().map(|w| w.cost().trajectory_cost(&*sys, &trajectory));
    Ok(PyPropagation {
        states: trajectory.as_flat().to_vec(),
        dim: sys.state_dim(),
        poses,
        step_secs: sys.step_secs(),
        invalid,
        cost,
    })
}

/// A robot argument: a `Robot`, or a built-in name or MJCF path.
pub(crate) fn robot_arg(py: Python<'_>, obj: &Bound<'_, PyAny>) -> PyResult<PyRobot> {
    if let Ok(r) = obj.cast::<PyRobot>() {
        let r = r.get();
        return Ok(PyRobot { spec: r.spec.clone(), robot: r.robot.clone(), of_scene: r.of_scene });
    }
    let spec: String = obj
        .extract()
        .map_err(|_| errors::config(py, "robot", "must be a tread.Robot, a built-in robot's name or an MJCF path"))?;
    if tread::systems::builtin::robot(&spec).is_none() {
        require_file("robot", &spec)?;
    }
    PyRobot::load(py, &spec)
}
