//! [`World`]: a [`WorldSpec`] loaded for a robot: the collision checker (with the robot's
//! footprint), the cost map if any, the MuJoCo scene if any; and [`load_robot`] for robot specs.

use std::path::Path;
use std::sync::Arc;

use tread_core::{AlwaysValid, Cost, DurationCost, Validity};
use tread_systems::{builtin, Robot, Scene};
use tread_world::dynobench::{DynobenchProblem, DynobenchWorld};
use tread_world::passages::{self, PassageProblem};
use tread_world::{
    citygen, movingai, CollisionChecker, CostField, CostMap, CostMapCost, MedialAxisField, MedialAxisParams,
    OccupancyGrid, RouteField, ROUTE_MARGINS_M,
};

use crate::config::{WorldSpec, MAX_GRID_CELLS, MAX_GRID_SIDE};
use crate::field::Field;
use crate::Error;

/// Loads a robot: a built-in name (`first-order`, `second-order`, `segway`) or an MJCF file.
///
/// # Errors
/// [`Error::Robot`] with MuJoCo's or tread's message; a name that is neither says so.
pub fn load_robot(spec: &str) -> Result<Robot, Error> {
    if let Some(r) = builtin::robot(spec) {
        return Ok(r?);
    }
    if !Path::new(spec).is_file() {
        let names: Vec<_> = builtin::ROBOTS.iter().map(|(n, _)| *n).collect();
        return Err(Error::config(
            "robot",
            format!("{spec:?} is neither a built-in robot ({}) nor an MJCF file", names.join(", ")),
        ));
    }
    Ok(tread_systems::load_robot(spec)?)
}

/// Loads a scene: a built-in name (`corridor`, `pillars`, `gap`, `ridge`, `valley`, `bumps`,
/// embedded in the binary) or a scene MJCF file.
///
/// # Errors
/// [`Error::Robot`] with the loader's message; a name that is neither says so.
pub fn load_scene(spec: &str) -> Result<(Robot, Scene), Error> {
    if let Some(s) = builtin::scene(spec) {
        return Ok(s?);
    }
    if !Path::new(spec).is_file() {
        let names: Vec<_> = builtin::SCENES.iter().map(|(n, _)| *n).collect();
        return Err(Error::config(
            "world.scene",
            format!("{spec:?} is neither a built-in scene ({}) nor a scene MJCF file", names.join(", ")),
        ));
    }
    Ok(tread_systems::load_scene(spec)?)
}

/// The grid of a map or cost-map `spec` (and the cost map itself for cost maps); not for
/// scenes, whose grid depends on the robot's scene (see [`World::load`]).
///
/// # Errors
/// [`Error::Config`] for bad numbers (checked before anything is allocated); the loaders'
/// errors.
pub fn load_grid(spec: &WorldSpec) -> Result<(OccupancyGrid, Option<Arc<CostMap>>), Error> {
    spec.validate()?;
    Ok(match spec {
        WorldSpec::Map { path, resolution_m } => (movingai::load_map(path, *resolution_m)?, None),
        WorldSpec::City { seed, size, resolution_m } => {
            check_grid("world.size", *size, *size)?;
            let params = citygen::CityParams { width: *size, height: *size, ..citygen::CityParams::default() };
            (citygen::generate(&params, *seed, *resolution_m), None)
        }
        WorldSpec::CostMap { path, resolution_m } => {
            let name = path.to_string_lossy();
            let m = match CostMap::shipped_file(&name, *resolution_m) {
                Some(m) if !path.exists() => m?,
                _ => CostMap::load(path, *resolution_m)?,
            };
            (m.impassable(), Some(Arc::new(m)))
        }
        WorldSpec::Terrain { seed, size, resolution_m } => {
            check_grid("world.size", *size, *size)?;
            let m = CostMap::generate(
                *size,
                *size,
                *resolution_m,
                tread_world::SHIPPED_HILLS,
                tread_world::SHIPPED_MAX_COST,
                *seed,
            );
            (m.impassable(), Some(Arc::new(m)))
        }
        WorldSpec::Scene { .. } => {
            return Err(Error::config("world", "a scene's grid comes with its robot: load it with World::load"))
        }
        WorldSpec::Passage { .. } => {
            return Err(Error::config(
                "world",
                "a passage problem is sized to its robot: load it with World::load or World::for_robot",
            ))
        }
        WorldSpec::Dynobench { path } => {
            // padded for the default robot's reach; World::load pads for the robot's own
            let p = DynobenchProblem::load(path)?;
            (p.world(DYNOBENCH_PAD_M)?.grid, None)
        }
    })
}

/// Most numbers a propagated trajectory may record (8 bytes each: 1 GB).
pub const MAX_TRAJECTORY_NUMBERS: u64 = 125_000_000;

/// Checks, before propagating, that a plan of `steps` planner steps for a state of `state_dim`
/// numbers records at most [`MAX_TRAJECTORY_NUMBERS`] numbers (a trajectory holds the state at
/// every planner step).
///
/// # Errors
/// [`Error::Config`] for `what` (the plan's name in the message) with the steps, the numbers and
/// the limit.
pub fn check_trajectory_size(what: &str, steps: u64, state_dim: usize) -> Result<(), Error> {
    let numbers = steps.saturating_add(1).saturating_mul(state_dim as u64);
    if numbers > MAX_TRAJECTORY_NUMBERS {
        return Err(Error::config(
            what,
            format!(
                "{steps} steps of a {state_dim}-number state would record {numbers} numbers ({:.1} GB); the limit is {MAX_TRAJECTORY_NUMBERS} ({} GB)",
                numbers as f64 * 8e-9,
                MAX_TRAJECTORY_NUMBERS * 8 / 1_000_000_000
            ),
        ));
    }
    Ok(())
}

/// A world loaded for one robot.
#[derive(Clone)]
pub struct World {
    /// What it was loaded from.
    pub spec: WorldSpec,
    /// The footprint check against the grid: the planner's validity outside scenes (see
    /// [`World::validity`]), and the start and goal checks everywhere.
    pub checker: Arc<CollisionChecker>,
    /// The cost map, for cost-map worlds.
    pub costmap: Option<Arc<CostMap>>,
    /// The MuJoCo scene, for scenes.
    pub scene: Option<Scene>,
    /// The dynobench problem and its grid, for dynobench worlds.
    pub dynobench: Option<Arc<Dynobench>>,
    /// The generated problem (its start and goal), for passage worlds.
    pub passage: Option<Arc<PassageProblem>>,
}

/// A dynobench problem loaded as a world.
#[derive(Debug, Clone)]
pub struct Dynobench {
    /// The problem as its file says.
    pub problem: DynobenchProblem,
    /// Its grid and the shift into the grid's frame.
    pub world: DynobenchWorld,
}

/// The padding (m) around a dynobench environment when no robot is known: dynobench's box's
/// reach (half its 0.5 m × 0.25 m diagonal) and a margin.
pub const DYNOBENCH_PAD_M: f64 = 0.35;

/// The world's validity in a dynobench problem: the robot's centre inside `min`/`max` at every
/// state (the centre moves on straight lines between Euler states, and the region is convex, so
/// the states decide), and the footprint check along the motion.
struct CentreBounded {
    checker: Arc<CollisionChecker>,
    min: [f64; 2],
    max: [f64; 2],
}

impl Validity for CentreBounded {
    fn first_invalid(&self, system: &dyn tread_core::System, trajectory: &tread_core::Trajectory) -> Option<usize> {
        let outside = (0..trajectory.len()).find(|&i| {
            let p = system.pose(trajectory.state(i));
            !(self.min[0]..=self.max[0]).contains(&p.x) || !(self.min[1]..=self.max[1]).contains(&p.y)
        });
        let hit = self.checker.first_invalid(system, trajectory);
        match (outside, hit) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// The footprint's clearance, or the centre's distance inside `min`/`max` when smaller.
    fn spare_clearance(&self, pose: &tread_core::Pose2, limit_m: f64) -> Option<f64> {
        let inside =
            (pose.x - self.min[0]).min(self.max[0] - pose.x).min(pose.y - self.min[1]).min(self.max[1] - pose.y);
        self.checker.spare_clearance(pose, limit_m).map(|c| c.min(inside))
    }
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World").field("spec", &self.spec).finish()
    }
}

/// The robot's collision checker on `grid`, with its MJCF's safety margin.
fn checker_for(grid: OccupancyGrid, robot: &Robot) -> Result<CollisionChecker, Error> {
    CollisionChecker::new(grid, robot.system.footprint())
        .with_safety_margin(robot.safety_margin_m)
        .map_err(|e| Error::config("robot", format!("{}: {e}", robot.origin)))
}

fn check_grid(what: &str, w: usize, h: usize) -> Result<(), Error> {
    if w == 0 || h == 0 || w > MAX_GRID_SIDE || h > MAX_GRID_SIDE || w.saturating_mul(h) > MAX_GRID_CELLS {
        return Err(Error::config(
            what,
            format!(
                "makes a grid of {w} x {h} cells; each side must be in 1..={MAX_GRID_SIDE} and the grid at most {MAX_GRID_CELLS} cells"
            ),
        ));
    }
    Ok(())
}

impl World {
    /// Loads `spec` and, with `robot` (a spec as in [`load_robot`]; `None` for the default),
    /// the robot it is for. A scene brings its own robot: a robot given with it must be the
    /// same model (the Segway for the built-in scenes).
    ///
    /// The collision check is exact along the motion (see [`CollisionChecker`]) and keeps the
    /// robot's `tread:safety_margin` (0 unless its MJCF sets one; [`World::with_safety_margin`]
    /// changes it). A scene's grid blocks a cell that an obstacle comes within half a cell
    /// diagonal of.
    ///
    /// # Errors
    /// [`Error::Config`] for bad numbers (checked before anything is allocated); the loaders'
    /// errors.
    pub fn load(spec: &WorldSpec, robot: Option<&str>) -> Result<(Robot, World), Error> {
        spec.validate()?;
        if let WorldSpec::Dynobench { path } = spec {
            let problem = DynobenchProblem::load(path)?;
            let robot = match robot {
                Some(r) => load_robot(r)?,
                None => match builtin::robot(&problem.robot_type) {
                    Some(r) => r?,
                    None => {
                        return Err(Error::config(
                            "robots[0].type",
                            format!(
                                "{}: is {:?}; tread knows dynobench's unicycle1_v0, unicycle1_v1, unicycle1_v2 and unicycle2_v0 (or give a robot)",
                                problem.origin, problem.robot_type
                            ),
                        ))
                    }
                },
            };
            let world = World::dynobench(spec, problem, &robot)?;
            return Ok((robot, world));
        }
        if let WorldSpec::Scene { scene } = spec {
            let (scene_robot, sc) = load_scene(scene)?;
            if let Some(r) = robot {
                let given = load_robot(r)?;
                if given.model_sha256 != scene_robot.model_sha256 {
                    return Err(Error::config(
                        "robot",
                        format!(
                            "{r:?} is not the robot of scene {scene:?} (a scene brings its own robot; leave it out)"
                        ),
                    ));
                }
            }
            let res = sc.resolution_m;
            let [x0, y0, x1, y1] = sc.workspace;
            if x0 != 0.0 || y0 != 0.0 {
                return Err(Error::config(
                    "world.scene",
                    format!("scene {}: tread:workspace must start at 0 0", sc.name),
                ));
            }
            let (wf, hf) = (x1 / res, y1 / res);
            if !(wf.is_finite() && hf.is_finite() && wf <= MAX_GRID_SIDE as f64 && hf <= MAX_GRID_SIDE as f64) {
                return Err(Error::config(
                    "world.scene",
                    format!(
                        "scene {}: a workspace of {x1} x {y1} m at {res} m per cell is more than {MAX_GRID_SIDE} cells a side",
                        sc.name
                    ),
                ));
            }
            let (w, h) = ((wf.round() as usize).max(1), (hf.round() as usize).max(1));
            check_grid("world.scene", w, h)?;
            let grid = OccupancyGrid::from_fn(w, h, res, |x, y| sc.blocks_cell(x, y, res));
            let world = World {
                spec: spec.clone(),
                checker: Arc::new(checker_for(grid, &scene_robot)?),
                costmap: None,
                scene: Some(sc),
                dynobench: None,
                passage: None,
            };
            return Ok((scene_robot, world));
        }
        let robot = load_robot(robot.unwrap_or("first-order"))?;
        let world = World::for_robot(spec, &robot)?;
        Ok((robot, world))
    }

    /// Loads a map or cost-map `spec` for `robot` (not a scene: see [`World::load`]).
    ///
    /// # Errors
    /// As [`World::load`].
    pub fn for_robot(spec: &WorldSpec, robot: &Robot) -> Result<World, Error> {
        if let WorldSpec::Dynobench { path } = spec {
            return World::dynobench(spec, DynobenchProblem::load(path)?, robot);
        }
        if let WorldSpec::Passage { passage, width, seed } = spec {
            spec.validate()?;
            let p = passages::generate(*passage, *width, robot.system.footprint(), *seed)
                .map_err(|e| Error::config("world", format!("{}: {e}", spec.label())))?;
            return Ok(World {
                spec: spec.clone(),
                checker: Arc::new(checker_for(p.grid.clone(), robot)?),
                costmap: None,
                scene: None,
                dynobench: None,
                passage: Some(Arc::new(p)),
            });
        }
        let (grid, costmap) = load_grid(spec)?;
        Ok(World {
            spec: spec.clone(),
            checker: Arc::new(checker_for(grid, robot)?),
            costmap,
            scene: None,
            dynobench: None,
            passage: None,
        })
    }

    /// A dynobench problem as the world of `robot`: the grid padded by the footprint's reach.
    fn dynobench(spec: &WorldSpec, problem: DynobenchProblem, robot: &Robot) -> Result<World, Error> {
        let pad = robot.system.footprint().bounding_radius() + 0.05;
        let dw = problem.world(pad)?;
        Ok(World {
            spec: spec.clone(),
            checker: Arc::new(checker_for(dw.grid.clone(), robot)?),
            costmap: None,
            scene: None,
            dynobench: Some(Arc::new(Dynobench { problem, world: dw })),
            passage: None,
        })
    }

    /// [`World::load`], then the run's safety margin in place of the robot's when `margin_m` is
    /// given (a run config's `safety_margin_m`).
    ///
    /// # Errors
    /// As [`World::load`] and [`World::with_safety_margin`].
    pub fn load_with_margin(
        spec: &WorldSpec,
        robot: Option<&str>,
        margin_m: Option<f64>,
    ) -> Result<(Robot, World), Error> {
        let (robot, world) = World::load(spec, robot)?;
        match margin_m {
            Some(m) => Ok((robot, world.with_safety_margin(m)?)),
            None => Ok((robot, world)),
        }
    }

    /// The same world with another safety margin (m) in its collision check, in place of the
    /// robot's `tread:safety_margin`.
    ///
    /// # Errors
    /// [`Error::Config`] (`safety_margin_m`) when it is not finite or not in
    /// [0, [`tread_world::MAX_CLEARANCE_SETTING_M`]] m.
    pub fn with_safety_margin(mut self, margin_m: f64) -> Result<World, Error> {
        let checker = Arc::unwrap_or_clone(self.checker);
        self.checker = Arc::new(checker.with_safety_margin(margin_m).map_err(|e| Error::config("safety_margin_m", e))?);
        Ok(self)
    }

    /// The grid's extent as the planner's workspace `[0, 0, width, height]` (m).
    pub fn workspace(&self) -> [f64; 4] {
        let (w, h) = self.checker.grid().frame().extent_m();
        [0.0, 0.0, w, h]
    }

    /// A terrain scene's ground sampled at the centre of every cell of the grid (`frame.index`
    /// order): its height (m) and whether a friction patch covers it; `None` for a flat world.
    /// What pictures of the world are shaded by.
    pub fn ground_cells(&self) -> Option<(Vec<f64>, Vec<bool>)> {
        let ground = &self.scene.as_ref().filter(|s| !s.ground.is_flat())?.ground;
        let f = *self.checker.grid().frame();
        let centres = (0..f.len()).map(|i| {
            let (ix, iy) = f.coords(i);
            f.center(ix, iy)
        });
        let heights = centres.clone().map(|(x, y)| ground.height_at(x, y)).collect();
        let patch = centres.map(|(x, y)| ground.patch_at(x, y).is_some()).collect();
        Some((heights, patch))
    }

    /// What decides whether a trajectory is valid in this world. In a scene without a safety
    /// margin it is MuJoCo: the robot is simulated with the obstacles' own geoms, and a contact
    /// with one already invalidates the propagation, so the grid (derived from those geoms,
    /// conservatively by up to a cell's diagonal) does not overrule it. Elsewhere, and in a scene
    /// with a safety margin (which MuJoCo's contacts cannot keep), the grid's footprint check.
    pub fn validity(&self) -> Arc<dyn Validity> {
        if let Some(d) = &self.dynobench {
            Arc::new(CentreBounded { checker: self.checker.clone(), min: d.world.centre_min, max: d.world.centre_max })
        } else if self.scene.is_some() && self.checker.safety_margin_m() == 0.0 {
            Arc::new(AlwaysValid)
        } else {
            self.checker.clone()
        }
    }

    /// The cost of trajectories in this world: ∫ exp(K·c_tv) dt on cost maps (K =
    /// [`tread_world::DEFAULT_K`]), the duration elsewhere.
    pub fn cost(&self) -> Arc<dyn Cost> {
        match &self.costmap {
            Some(m) => Arc::new(CostMapCost::new(m.clone(), tread_world::DEFAULT_K)),
            None => Arc::new(DurationCost),
        }
    }

    /// A short label (`city:1:128`, a path, `scene:corridor`).
    pub fn label(&self) -> String {
        self.spec.label()
    }

    /// The local-goal field toward `goal` (x, y in m) that a run of `robot` in this world uses:
    /// the medial-axis field with the robot's inscribed radius as clearance among obstacles (and
    /// its gates from the footprint's drive-through width and bounding radius), modified
    /// Theta\* on cost maps, and on terrain scenes modified Theta\* over the cells with that
    /// clearance, each metre weighted by the slope ([`tread_systems::Scene::slope_rate`]), so φ
    /// leads around a climb a level detour makes up for. It holds h\* and φ for every cell.
    ///
    /// # Errors
    /// [`Error::Config`] (`world`) when the field cannot be built (a goal off the map, a goal
    /// no free cell can see).
    pub fn field(&self, robot: &Robot, goal: (f64, f64)) -> Result<Field, Error> {
        if !(goal.0.is_finite() && goal.1.is_finite()) {
            return Err(Error::config("goal", format!("holds {} {}; every number must be finite", goal.0, goal.1)));
        }
        let terrain = self.scene.as_ref().filter(|sc| sc.has_slopes());
        match (&self.costmap, terrain) {
            (Some(m), _) => {
                CostField::on_cost_map(m, goal, tread_world::DEFAULT_K).map(|f| Field::CostField(Arc::new(f)))
            }
            (None, Some(sc)) => {
                // the medial-axis field's usable cells (the footprint's inscribed radius clear of
                // every obstacle), each at its slope's rate
                let grid = self.checker.grid();
                let frame = *grid.frame();
                let clearance = robot.system.footprint().inscribed_radius();
                let ft = self.checker.clearance();
                let rates = (0..frame.len())
                    .map(|i| {
                        if grid.cells()[i] || ft.distance_cells(i) * frame.resolution_m < clearance {
                            return f64::INFINITY;
                        }
                        cell_slope_rate(sc, &frame, i)
                    })
                    .collect();
                CostField::theta_star(
                    frame,
                    rates,
                    goal,
                    tread_world::THETA_STAR_TOLERANCE,
                    tread_world::THETA_STAR_MIN_LEN_CELLS,
                )
                .map(|f| Field::CostField(Arc::new(f)))
            }
            (None, None) => {
                let fp = robot.system.footprint();
                let params = MedialAxisParams {
                    clearance_m: fp.inscribed_radius(),
                    drive_half_width_m: 0.5 * passages::drive_width(fp),
                    turn_radius_m: fp.bounding_radius(),
                    ..MedialAxisParams::default()
                };
                MedialAxisField::with_clearance(self.checker.grid(), self.checker.clearance(), goal, params)
                    .map(|f| Field::MedialAxis(Arc::new(f)))
            }
        }
        .map_err(|e| Error::config("world", format!("the local-goal field: {e}")))
    }

    /// The routes toward `goal` (x, y in m) that the optimiser's route pursuits of a run of
    /// `robot` follow ([`tread_world::RouteField`], one per margin of
    /// [`tread_world::ROUTE_MARGINS_M`]): over the cells with the footprint's inscribed radius
    /// clear of every obstacle, as the local-goal field, each metre at the slope's rate on a
    /// terrain scene ([`tread_systems::Scene::slope_rate`]). `None` on a cost map, where the
    /// field's Theta\* path is already the cheapest way and a margin off walls means nothing.
    ///
    /// # Errors
    /// [`Error::Config`] (`world`) when the routes cannot be built (a goal off the map or
    /// without the clearance).
    pub fn routes(&self, robot: &Robot, goal: (f64, f64)) -> Result<Option<RouteField>, Error> {
        if !(goal.0.is_finite() && goal.1.is_finite()) {
            return Err(Error::config("goal", format!("holds {} {}; every number must be finite", goal.0, goal.1)));
        }
        if self.costmap.is_some() {
            return Ok(None);
        }
        let grid = self.checker.grid();
        let frame = *grid.frame();
        let terrain = self.scene.as_ref().filter(|sc| sc.has_slopes());
        let rate = |i: usize| terrain.map_or(1.0, |sc| cell_slope_rate(sc, &frame, i));
        let clearance = robot.system.footprint().inscribed_radius();
        RouteField::new(grid, self.checker.clearance(), clearance, goal, &ROUTE_MARGINS_M, rate)
            .map(Some)
            .map_err(|e| Error::config("world", format!("the routes: {e}")))
    }
}

/// A terrain scene's cost per metre in grid cell `i` ([`Scene::slope_rate`] at its centre): what
/// the local-goal field and the routes weigh a metre by.
fn cell_slope_rate(sc: &Scene, frame: &tread_world::GridFrame, i: usize) -> f64 {
    let (ix, iy) = frame.coords(i);
    let (x, y) = frame.center(ix, iy);
    sc.slope_rate(x, y)
}
