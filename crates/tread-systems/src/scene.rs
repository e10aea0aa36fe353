//! MuJoCo scenes: an MJCF file that `<include>`s a robot's file and adds obstacles as geoms of
//! the world body. The planner's 2D obstacles come from those same geoms ([`Scene::obstacles`]),
//! so the map the local-goal fields see and the world MuJoCo simulates cannot disagree.
//!
//! A scene's `<custom>` numerics: `tread:workspace` (x0 y0 x1 y1, m), `tread:resolution` (m per
//! grid cell), and optionally `tread:start` (x y θ) and `tread:goal` (x y).
//!
//! **Terrain.** The ground is the world body's planes and height fields (`<hfield>` assets, from a
//! grey-scale PNG, or MuJoCo's own file as `tread world terrain` writes it), and the world-body
//! geoms the text `tread:ground` names (patches of other friction lying on the floor). They are
//! not obstacles: the robot drives on them, and a state is invalid where its chassis touches them
//! ([`crate::MujocoSystem`]). [`Scene::ground`] samples them for the planner's grid.

use std::path::Path;
use std::sync::Arc;

use tread_core::Pose2;
use tread_mujoco::Model;

use crate::ground::{world_geoms, WorldGeoms};
pub use crate::ground::{Ground, GroundField, GroundPatch, Obstacle, Shape};
use crate::robot::{build, sha256_hex};
use crate::{Robot, RobotError};

/// A scene: the robot in it (simulated with the obstacles) and the planning query it defines.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The scene's model name.
    pub name: String,
    /// Obstacles, from the scene's world-body geoms.
    pub obstacles: Vec<Obstacle>,
    /// Planning workspace `[x0, y0, x1, y1]`.
    pub workspace: [f64; 4],
    /// Grid resolution for the derived occupancy grid (m per cell).
    pub resolution_m: f64,
    /// The scene's default start.
    pub start: Option<Pose2>,
    /// The scene's default goal.
    pub goal: Option<(f64, f64)>,
    /// The ground it has besides the flat floor: height fields and friction patches (empty for
    /// a flat scene).
    pub ground: Ground,
    /// The steepest slope the robot can stand on (rad): its `tread:max_tilt`, if it has one. A
    /// cell of the planner's grid is blocked where the ground is steeper ([`Scene::blocks_cell`]).
    pub max_slope_rad: Option<f64>,
    /// The baseline (m) a cell's slope is measured over: the robot's footprint's inscribed
    /// diameter, the shortest span its wheels stand on.
    pub slope_baseline_m: f64,
}

impl Scene {
    /// Whether a cell centred at (x, y) of side `cell` touches an obstacle (conservative: the cell
    /// counts as blocked when an obstacle comes within half its diagonal of the centre), or lies
    /// on ground steeper than the robot can stand on ([`Scene::too_steep`]).
    pub fn blocks_cell(&self, x: f64, y: f64, cell: f64) -> bool {
        let reach = cell * std::f64::consts::FRAC_1_SQRT_2;
        self.obstacles.iter().any(|o| o.distance(x, y) <= reach) || self.too_steep(x, y)
    }

    /// Whether the ground at (x, y) is steeper, over the robot's [`Scene::slope_baseline_m`], than
    /// its [`Scene::max_slope_rad`]: standing there would tilt its base past the limit at which a
    /// state is invalid, so (to the first order of the ground's curvature over the baseline) no
    /// valid state has its centre there, and blocking the cell keeps the lower bound and the
    /// fields' h* admissible. Never on flat ground or for a robot without a tilt limit.
    pub fn too_steep(&self, x: f64, y: f64) -> bool {
        match self.max_slope_rad {
            Some(limit) if !self.ground.is_flat() => self.ground.slope_at(x, y, self.slope_baseline_m) > limit,
            _ => false,
        }
    }

    /// Whether the local-goal field should weigh the ground's slope: the scene has terrain and
    /// the robot a tilt limit.
    pub fn has_slopes(&self) -> bool {
        self.max_slope_rad.is_some() && !self.ground.is_flat()
    }

    /// The local-goal field's cost per metre at (x, y) ([`Scene::has_slopes`]): 1 on level ground,
    /// rising with the square of the slope over the robot's limit, to 1 + [`SLOPE_RATE_WEIGHT`] at
    /// the limit; ∞ beyond it ([`Scene::too_steep`]). The weight guides the field toward gentler
    /// ground only (by its model the Segway needs about 40 of its 100 N m a wheel to hold top
    /// speed up a slope at its limit, so a climb costs it little time); the planner's admissible
    /// bound and lower bound stay the plain shortest path at top speed around the cells that are
    /// too steep.
    pub fn slope_rate(&self, x: f64, y: f64) -> f64 {
        match self.max_slope_rad {
            Some(limit) if !self.ground.is_flat() => {
                let s = self.ground.slope_at(x, y, self.slope_baseline_m) / limit;
                if s > 1.0 {
                    f64::INFINITY
                } else {
                    1.0 + SLOPE_RATE_WEIGHT * s * s
                }
            }
            _ => 1.0,
        }
    }
}

/// How much more a metre at the robot's slope limit costs the local-goal field than a level
/// metre ([`Scene::slope_rate`]): a climb at the limit is taken over a level detour up to 3 times
/// as long.
pub const SLOPE_RATE_WEIGHT: f64 = 2.0;

/// The world-body geoms that stand in the robot's way (every one that is not ground,
/// [`crate::GeomRole`]), with their poses from MuJoCo's kinematics.
///
/// # Errors
/// A geom type with no 2D outline here (mesh, ellipsoid, tilted shapes), or a `tread:ground`
/// that names no world-body geom.
pub fn obstacles(model: &Arc<Model>) -> Result<Vec<Obstacle>, RobotError> {
    Ok(world_geoms(model)?.obstacles)
}

/// Finds the robot file a scene includes (the first `<include file="…">`), relative to the scene.
fn included_robot(path: &Path, xml: &str) -> Option<std::path::PathBuf> {
    let at = xml.find("<include")?;
    let rest = &xml[at..];
    let file = rest.split("file=\"").nth(1)?.split('"').next()?;
    Some(path.parent().unwrap_or(Path::new(".")).join(file))
}

/// Loads a scene file: the robot, simulated with the scene's obstacles (a MuJoCo contact between
/// the robot and an obstacle makes a state invalid), and the scene's obstacles and query. The
/// robot's `model_sha256` is that of the included robot file, so the robot's policies apply.
///
/// # Errors
/// The file does not load, lacks `tread:workspace`/`tread:resolution`, or has obstacles
/// [`obstacles`] cannot outline.
pub fn load_scene(path: impl AsRef<Path>) -> Result<(Robot, Scene), RobotError> {
    let path = path.as_ref();
    let origin = path.display().to_string();
    let xml = std::fs::read_to_string(path).map_err(|e| RobotError::model(&origin, e.to_string()))?;
    let model = Arc::new(Model::from_xml_file(path)?);
    let robot_bytes = match included_robot(path, &xml) {
        Some(p) => {
            std::fs::read(&p).map_err(|e| RobotError::model(&origin, format!("included {}: {e}", p.display())))?
        }
        None => xml.clone().into_bytes(),
    };
    scene_from_model(model, &robot_bytes, &origin)
}

/// Loads a scene held in memory: `scene_xml` with the files it includes or loads (the robot's
/// MJCF, height fields) given as `(file name, bytes)` (matched without folders, as MuJoCo's VFS
/// does). The robot's `model_sha256` is that of the first included file (the robot's), or of
/// the scene itself when it includes nothing.
///
/// # Errors
/// As [`load_scene`].
pub fn load_scene_str(name: &str, scene_xml: &str, includes: &[(&str, &[u8])]) -> Result<(Robot, Scene), RobotError> {
    let main = format!("{name}.xml");
    let mut files: Vec<(&str, &[u8])> = vec![(main.as_str(), scene_xml.as_bytes())];
    files.extend_from_slice(includes);
    let model = Arc::new(Model::from_xml_files(&main, &files)?);
    let robot_bytes = includes.first().map_or(scene_xml.as_bytes(), |(_, bytes)| *bytes);
    scene_from_model(model, robot_bytes, &format!("built-in scene {name}"))
}

fn scene_from_model(model: Arc<Model>, robot_bytes: &[u8], origin: &str) -> Result<(Robot, Scene), RobotError> {
    let mut robot = build(model.clone(), robot_bytes)?;
    robot.model_sha256 = sha256_hex(robot_bytes);
    robot.origin = origin.to_owned();
    let WorldGeoms { obstacles, ground } = world_geoms(&model)?;
    let ws = match model.numeric("tread:workspace") {
        Some(&[x0, y0, x1, y1]) if x1 > x0 && y1 > y0 => [x0, y0, x1, y1],
        _ => {
            return Err(RobotError::model(
                origin,
                "a scene needs tread:workspace = \"x0 y0 x1 y1\" with x1 > x0, y1 > y0",
            ))
        }
    };
    let resolution_m = match model.numeric("tread:resolution") {
        Some(&[r]) if r > 0.0 => r,
        _ => return Err(RobotError::model(origin, "a scene needs tread:resolution > 0 (m per cell)")),
    };
    let start = match model.numeric("tread:start") {
        Some(&[x, y, t]) => Some(Pose2::new(x, y, t)),
        None => None,
        Some(_) => return Err(RobotError::model(origin, "tread:start is \"x y theta\"")),
    };
    let goal = match model.numeric("tread:goal") {
        Some(&[x, y]) => Some((x, y)),
        None => None,
        Some(_) => return Err(RobotError::model(origin, "tread:goal is \"x y\"")),
    };
    let name = model.model_name().to_owned();
    let max_slope_rad = model.numeric("tread:max_tilt").and_then(|v| v.first().copied());
    let slope_baseline_m = 2.0 * robot.system.footprint().inscribed_radius();
    Ok((
        robot,
        Scene { name, obstacles, workspace: ws, resolution_m, start, goal, ground, max_slope_rad, slope_baseline_m },
    ))
}
