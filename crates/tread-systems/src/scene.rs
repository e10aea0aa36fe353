//! MuJoCo scenes: an MJCF file that `<include>`s a robot's file and adds obstacles as geoms of
//! the world body. The planner's 2D obstacles come from those same geoms ([`Scene::obstacles`]),
//! so the map the local-goal fields see and the world MuJoCo simulates cannot disagree.
//!
//! A scene's `<custom>` numerics: `tread:workspace` (x0 y0 x1 y1, m), `tread:resolution` (m per
//! grid cell), and optionally `tread:start` (x y θ) and `tread:goal` (x y).

use std::path::Path;
use std::sync::Arc;

use tread_core::Pose2;
use tread_mujoco::{Data, GeomKind, Model};

use crate::robot::{build, sha256_hex};
use crate::{Robot, RobotError};

/// The 2D shape of one obstacle geom, seen from above.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A box of half-sizes `hx`, `hy` in its own frame.
    Rect {
        /// Half-size along the box's x.
        hx: f64,
        /// Half-size along the box's y.
        hy: f64,
    },
    /// A vertical cylinder, a sphere, or a capsule standing up: a disk.
    Disk {
        /// Radius.
        r: f64,
    },
}

/// An obstacle: a world-body geom (other than the floor plane) that reaches the robot's height.
#[derive(Debug, Clone, PartialEq)]
pub struct Obstacle {
    /// The geom's name.
    pub name: String,
    /// The geom's index in the model.
    pub geom: usize,
    /// Centre and yaw in the plane.
    pub pose: Pose2,
    /// Its outline.
    pub shape: Shape,
}

impl Obstacle {
    /// Signed distance from a point to the outline (negative inside).
    pub fn distance(&self, x: f64, y: f64) -> f64 {
        let (dx, dy) = (x - self.pose.x, y - self.pose.y);
        match self.shape {
            Shape::Disk { r } => dx.hypot(dy) - r,
            Shape::Rect { hx, hy } => {
                let (s, c) = self.pose.theta.sin_cos();
                let (lx, ly) = ((c * dx + s * dy).abs() - hx, (-s * dx + c * dy).abs() - hy);
                let outside = lx.max(0.0).hypot(ly.max(0.0));
                outside + lx.max(ly).min(0.0)
            }
        }
    }
}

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
}

impl Scene {
    /// Whether a cell centred at (x, y) of side `cell` touches an obstacle (conservative: the cell
    /// counts as blocked when an obstacle comes within half its diagonal of the centre).
    pub fn blocks_cell(&self, x: f64, y: f64, cell: f64) -> bool {
        let reach = cell * std::f64::consts::FRAC_1_SQRT_2;
        self.obstacles.iter().any(|o| o.distance(x, y) <= reach)
    }
}

/// The world-body geoms that stand in the robot's way, with their poses from MuJoCo's kinematics.
///
/// # Errors
/// A geom type with no 2D outline here (mesh, height field, ellipsoid, tilted shapes).
pub fn obstacles(model: &Arc<Model>) -> Result<Vec<Obstacle>, RobotError> {
    let origin = model.origin().to_owned();
    let mut data = Data::new(model.clone())?;
    data.forward()?;
    let mut out = Vec::new();
    for g in 0..model.ngeom() {
        if model.geom_body(g) != 0 || model.geom_kind(g) == GeomKind::Plane {
            continue;
        }
        let name = model.name(tread_mujoco::ObjectKind::Geom, g).map_or(format!("geom {g}"), str::to_owned);
        let [cx, cy, _] = data.geom_xpos(g);
        let m = data.geom_xmat(g); // row-major, columns are the geom's axes in the world
        let size = model.geom_size(g);
        // only upright shapes have an exact outline from above
        let upright = (m[8] - 1.0).abs() < 1e-9;
        let shape = match model.geom_kind(g) {
            GeomKind::Box if upright => Shape::Rect { hx: size[0], hy: size[1] },
            GeomKind::Cylinder | GeomKind::Capsule if upright => Shape::Disk { r: size[0] },
            GeomKind::Sphere => Shape::Disk { r: size[0] },
            other => {
                return Err(RobotError::model(
                    &origin,
                    format!("obstacle {name:?}: a {other:?} that is not upright has no outline from above; use upright boxes, cylinders, capsules or spheres"),
                ))
            }
        };
        let yaw = m[3].atan2(m[0]);
        out.push(Obstacle { name, geom: g, pose: Pose2::new(cx, cy, yaw), shape });
    }
    Ok(out)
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

/// Loads a scene held in memory: `scene_xml` with the files it includes given as
/// `(file name, text)` (matched without folders, as MuJoCo's VFS does). The robot's
/// `model_sha256` is that of the first included file (the robot's), or of the scene itself when
/// it includes nothing.
///
/// # Errors
/// As [`load_scene`].
pub fn load_scene_str(name: &str, scene_xml: &str, includes: &[(&str, &str)]) -> Result<(Robot, Scene), RobotError> {
    let main = format!("{name}.xml");
    let mut files: Vec<(&str, &str)> = vec![(main.as_str(), scene_xml)];
    files.extend_from_slice(includes);
    let model = Arc::new(Model::from_xml_files(&main, &files)?);
    let robot_bytes = includes.first().map_or(scene_xml, |(_, text)| *text).as_bytes();
    scene_from_model(model, robot_bytes, &format!("built-in scene {name}"))
}

fn scene_from_model(model: Arc<Model>, robot_bytes: &[u8], origin: &str) -> Result<(Robot, Scene), RobotError> {
    let mut robot = build(model.clone(), robot_bytes)?;
    robot.model_sha256 = sha256_hex(robot_bytes);
    robot.origin = origin.to_owned();
    let obstacles = obstacles(&model)?;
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
    Ok((robot, Scene { name, obstacles, workspace: ws, resolution_m, start, goal }))
}
