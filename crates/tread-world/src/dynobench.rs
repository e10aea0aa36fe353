//! dynobench problem files (`envs/<model>/<name>.yaml` of `quimortiz/dynobench`), read as they
//! are written: the environment's `min`/`max` (which bound the robot's **centre**), its box and
//! sphere obstacles, and one robot's `type`, `start` and `goal`.
//!
//! [`DynobenchProblem::parse`] checks every key and number, naming the file, the key and the
//! value; [`DynobenchProblem::world`] turns the environment into tread's world: an
//! [`OccupancyGrid`] on which the boxes are **exact** (the grid's resolution is the coarsest of
//! [`RESOLUTIONS_M`] on whose lattice every box edge lies, so the blocked cells are the boxes,
//! not an approximation of them), padded around `min`/`max` so that a footprint whose centre is
//! inside may reach past them, as dynobench allows. Spheres cannot be exact on a grid: a cell is
//! blocked when it meets the disc (conservative), and [`DynobenchWorld::exact`] says so.
//!
//! tread's grids start at the origin, so the problem is shifted by [`DynobenchWorld::offset`]
//! (a whole number of cells): `world = dynobench + offset`. [`DynobenchWorld::to_world`] and
//! [`DynobenchWorld::to_dynobench`] convert states.

use std::path::Path;

use serde::Deserialize;

use crate::{OccupancyGrid, WorldError, MAX_CELLS, MAX_SIDE_CELLS};

/// The grid resolutions tried for exact boxes, coarsest first (m per cell).
pub const RESOLUTIONS_M: [f64; 6] = [0.05, 0.025, 0.02, 0.0125, 0.01, 0.005];
/// The resolution used when no resolution of [`RESOLUTIONS_M`] makes every box exact (the boxes
/// are then rasterised conservatively, a cell blocked when it meets a box).
pub const FALLBACK_RESOLUTION_M: f64 = 0.01;
/// Largest environment side (m) a problem may have.
pub const MAX_EXTENT_M: f64 = 1_000.0;
/// Most obstacles a problem may have.
pub const MAX_OBSTACLES: usize = 100_000;
/// Most numbers a robot's start or goal may have.
pub const MAX_STATE_DIM: usize = 64;

/// One obstacle of a problem, in dynobench's coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Obstacle {
    /// An axis-aligned box: centre and full side lengths.
    Box {
        /// Centre (m).
        center: [f64; 2],
        /// Full size along x and y (m).
        size: [f64; 2],
    },
    /// A disc: centre and radius.
    Sphere {
        /// Centre (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
}

/// A dynobench problem, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct DynobenchProblem {
    /// Where it came from (for messages).
    pub origin: String,
    /// Its `name`, if it has one.
    pub name: Option<String>,
    /// Lower corner of the region the robot's centre must stay in (m).
    pub min: [f64; 2],
    /// Upper corner of that region (m).
    pub max: [f64; 2],
    /// The obstacles.
    pub obstacles: Vec<Obstacle>,
    /// The robot's model name (`unicycle1_v0`, …), which selects the robot.
    pub robot_type: String,
    /// The start state, as written (x, y, θ, then the model's other numbers).
    pub start: Vec<f64>,
    /// The goal state, as written.
    pub goal: Vec<f64>,
}

#[derive(Deserialize)]
struct RawProblem {
    name: Option<String>,
    environment: Option<RawEnvironment>,
    robots: Option<Vec<RawRobot>>,
}

#[derive(Deserialize)]
struct RawEnvironment {
    min: Option<Vec<f64>>,
    max: Option<Vec<f64>>,
    #[serde(default)]
    obstacles: Vec<RawObstacle>,
}

#[derive(Deserialize)]
struct RawObstacle {
    #[serde(rename = "type")]
    kind: Option<String>,
    center: Option<Vec<f64>>,
    size: Option<Vec<f64>>,
}

#[derive(Deserialize)]
struct RawRobot {
    #[serde(rename = "type")]
    kind: Option<String>,
    start: Option<Vec<f64>>,
    goal: Option<Vec<f64>>,
}

/// `environment.min` and `.max`, checked: two finite numbers each, max above min on both axes,
/// at most [`MAX_EXTENT_M`] apart.
fn extent(origin: &str, min: Option<Vec<f64>>, max: Option<Vec<f64>>) -> Result<([f64; 2], [f64; 2]), WorldError> {
    let min = pair(origin, "environment.min", min)?;
    let max = pair(origin, "environment.max", max)?;
    for a in 0..2 {
        if min[a] >= max[a] {
            return Err(bad(
                origin,
                "environment.max",
                format!("{:?} is not above environment.min {:?} on axis {}", max, min, ["x", "y"][a]),
            ));
        }
        if max[a] - min[a] > MAX_EXTENT_M {
            return Err(bad(
                origin,
                "environment.max",
                format!("the environment spans {} m on {}; at most {MAX_EXTENT_M} m", max[a] - min[a], ["x", "y"][a]),
            ));
        }
    }
    Ok((min, max))
}

/// Obstacle `i` of the file, checked: a box (two full sizes) or a sphere (a radius), sizes > 0.
fn obstacle(origin: &str, i: usize, o: RawObstacle) -> Result<Obstacle, WorldError> {
    let key = |k: &str| format!("environment.obstacles[{i}].{k}");
    let kind = o.kind.ok_or_else(|| bad(origin, &key("type"), "is missing"))?;
    let center = pair(origin, &key("center"), o.center)?;
    let size = o.size.ok_or_else(|| bad(origin, &key("size"), "is missing"))?;
    finite(origin, &key("size"), &size)?;
    if let Some(s) = size.iter().find(|s| **s <= 0.0) {
        return Err(bad(origin, &key("size"), format!("holds {s}; sizes must be > 0")));
    }
    match (kind.as_str(), size.as_slice()) {
        ("box", [sx, sy]) => Ok(Obstacle::Box { center, size: [*sx, *sy] }),
        ("box", _) => {
            Err(bad(origin, &key("size"), format!("has {} numbers; a box has 2 (full x and y sizes)", size.len())))
        }
        ("sphere", [r]) => Ok(Obstacle::Sphere { center, radius: *r }),
        ("sphere", _) => {
            Err(bad(origin, &key("size"), format!("has {} numbers; a sphere has 1 (its radius)", size.len())))
        }
        (other, _) => Err(bad(origin, &key("type"), format!("is {other:?}; tread knows \"box\" and \"sphere\""))),
    }
}

/// The robot's start or goal state (`key`), checked: finite, 3 to [`MAX_STATE_DIM`] numbers,
/// its centre within `min`/`max`.
fn robot_state(
    origin: &str,
    key: &str,
    v: Option<Vec<f64>>,
    min: [f64; 2],
    max: [f64; 2],
) -> Result<Vec<f64>, WorldError> {
    let v = v.ok_or_else(|| bad(origin, key, "is missing"))?;
    finite(origin, key, &v)?;
    if !(3..=MAX_STATE_DIM).contains(&v.len()) {
        return Err(bad(
            origin,
            key,
            format!("has {} numbers; a state has 3 to {MAX_STATE_DIM} (x, y, θ, …)", v.len()),
        ));
    }
    for a in 0..2 {
        if !(min[a]..=max[a]).contains(&v[a]) {
            return Err(bad(
                origin,
                key,
                format!(
                    "its {} = {} lies outside environment.min/max [{}, {}] (they bound the robot's centre)",
                    ["x", "y"][a],
                    v[a],
                    min[a],
                    max[a]
                ),
            ));
        }
    }
    Ok(v)
}

fn bad(origin: &str, key: &str, message: impl Into<String>) -> WorldError {
    WorldError::Key { origin: origin.to_owned(), key: key.to_owned(), message: message.into() }
}

fn finite(origin: &str, key: &str, v: &[f64]) -> Result<(), WorldError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(x) => Err(bad(origin, key, format!("holds {x}; every number must be finite"))),
        None => Ok(()),
    }
}

fn pair(origin: &str, key: &str, v: Option<Vec<f64>>) -> Result<[f64; 2], WorldError> {
    let v = v.ok_or_else(|| bad(origin, key, "is missing"))?;
    finite(origin, key, &v)?;
    match v.as_slice() {
        [x, y] => Ok([*x, *y]),
        _ => Err(bad(origin, key, format!("has {} numbers; it must have 2 (x, y)", v.len()))),
    }
}

impl DynobenchProblem {
    /// Reads a problem file.
    ///
    /// # Errors
    /// [`WorldError::Io`] if it cannot be read; as [`DynobenchProblem::parse`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| WorldError::io(path, e))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses and checks a problem's YAML text; `origin` names it in messages.
    ///
    /// # Errors
    /// [`WorldError::Parse`] for text that is not YAML of a problem's shape (with the line);
    /// [`WorldError::Key`] naming the key and the value for a missing key, a non-finite number,
    /// `min` not below `max`, an extent over [`MAX_EXTENT_M`], an obstacle of unknown type or
    /// with a size ≤ 0, no robot or more than one (tread plans for one), or a start or goal
    /// whose centre lies outside `min`/`max`.
    pub fn parse(text: &str, origin: &str) -> Result<Self, WorldError> {
        let raw: RawProblem = serde_saphyr::from_str(text).map_err(|e| {
            let msg = e.to_string();
            let line = line_of(&msg).unwrap_or(1);
            WorldError::Parse {
                origin: origin.to_owned(),
                line,
                message: format!("not a dynobench problem ({})", msg.lines().next().unwrap_or("")),
            }
        })?;
        let env = raw.environment.ok_or_else(|| bad(origin, "environment", "is missing"))?;
        let (min, max) = extent(origin, env.min, env.max)?;
        if env.obstacles.len() > MAX_OBSTACLES {
            return Err(bad(
                origin,
                "environment.obstacles",
                format!("has {} obstacles; at most {MAX_OBSTACLES}", env.obstacles.len()),
            ));
        }
        let obstacles = env
            .obstacles
            .into_iter()
            .enumerate()
            .map(|(i, o)| obstacle(origin, i, o))
            .collect::<Result<Vec<_>, _>>()?;
        let robots = raw.robots.ok_or_else(|| bad(origin, "robots", "is missing"))?;
        let robot = match <[RawRobot; 1]>::try_from(robots) {
            Ok([r]) => r,
            Err(v) => {
                return Err(bad(origin, "robots", format!("lists {} robots; tread plans for exactly one", v.len())))
            }
        };
        let robot_type = robot.kind.ok_or_else(|| bad(origin, "robots[0].type", "is missing"))?;
        let start = robot_state(origin, "robots[0].start", robot.start, min, max)?;
        let goal = robot_state(origin, "robots[0].goal", robot.goal, min, max)?;
        Ok(DynobenchProblem { origin: origin.to_owned(), name: raw.name, min, max, obstacles, robot_type, start, goal })
    }

    /// The resolution at which every box edge lies on the grid's lattice (the coarsest of
    /// [`RESOLUTIONS_M`]), if there is one.
    pub fn exact_resolution(&self) -> Option<f64> {
        let on = |v: f64, r: f64| {
            let k = v / r;
            (k - k.round()).abs() < 1e-6
        };
        RESOLUTIONS_M.into_iter().find(|&r| {
            self.obstacles.iter().all(|o| match *o {
                Obstacle::Box { center, size } => (0..2).all(|a| {
                    let lo = center[a] - 0.5 * size[a] - self.min[a];
                    let hi = center[a] + 0.5 * size[a] - self.min[a];
                    on(lo, r) && on(hi, r)
                }),
                Obstacle::Sphere { .. } => true,
            })
        })
    }

    /// The environment as tread's world: the grid padded by `pad_m` (at least the footprint's
    /// reach from its centre) around `min`/`max`, and the shift into the grid's frame.
    ///
    /// # Errors
    /// [`WorldError::Key`] (`environment`) if the padded grid would exceed [`MAX_SIDE_CELLS`] or
    /// [`MAX_CELLS`]; [`WorldError::Invalid`] if `pad_m` is negative or not finite.
    pub fn world(&self, pad_m: f64) -> Result<DynobenchWorld, WorldError> {
        if !(pad_m.is_finite() && pad_m >= 0.0) {
            return Err(WorldError::Invalid(format!(
                "the padding around a dynobench environment is {pad_m}; it must be finite and >= 0"
            )));
        }
        let (r, exact_boxes) = match self.exact_resolution() {
            Some(r) => (r, true),
            None => (FALLBACK_RESOLUTION_M, false),
        };
        let pad = (pad_m / r).ceil() as usize + 2;
        let cells = |a: usize| ((self.max[a] - self.min[a]) / r - 1e-6).ceil() as usize + 2 * pad;
        let (w, h) = (cells(0), cells(1));
        if w > MAX_SIDE_CELLS || h > MAX_SIDE_CELLS || w * h > MAX_CELLS {
            return Err(bad(
                &self.origin,
                "environment",
                format!(
                    "needs a {w} x {h} grid at {r} m per cell; at most {MAX_SIDE_CELLS} cells a side and {MAX_CELLS} cells"
                ),
            ));
        }
        let offset = [pad as f64 * r - self.min[0], pad as f64 * r - self.min[1]];
        let mut grid = OccupancyGrid::free(w, h, r);
        for o in &self.obstacles {
            match *o {
                Obstacle::Box { center, size } => {
                    // cell ix covers [ix r, (ix+1) r): blocked when it overlaps the box's interior
                    let lo = |a: usize| center[a] - 0.5 * size[a] + offset[a];
                    let hi = |a: usize| center[a] + 0.5 * size[a] + offset[a];
                    let first =
                        |a: usize| ((lo(a) / r + 1e-6).floor().max(0.0) as usize).min(if a == 0 { w } else { h });
                    let last = |a: usize| ((hi(a) / r - 1e-6).ceil().max(0.0) as usize).min(if a == 0 { w } else { h });
                    for iy in first(1)..last(1) {
                        for ix in first(0)..last(0) {
                            grid.set_blocked(ix, iy, true);
                        }
                    }
                }
                Obstacle::Sphere { center, radius } => {
                    let (cx, cy) = (center[0] + offset[0], center[1] + offset[1]);
                    let ix0 = ((cx - radius) / r).floor().max(0.0) as usize;
                    let iy0 = ((cy - radius) / r).floor().max(0.0) as usize;
                    let ix1 = (((cx + radius) / r).ceil().max(0.0) as usize).min(w);
                    let iy1 = (((cy + radius) / r).ceil().max(0.0) as usize).min(h);
                    for iy in iy0..iy1 {
                        for ix in ix0..ix1 {
                            // the cell's point nearest the centre
                            let nx = cx.clamp(ix as f64 * r, (ix + 1) as f64 * r);
                            let ny = cy.clamp(iy as f64 * r, (iy + 1) as f64 * r);
                            if (nx - cx).hypot(ny - cy) < radius {
                                grid.set_blocked(ix, iy, true);
                            }
                        }
                    }
                }
            }
        }
        let has_spheres = self.obstacles.iter().any(|o| matches!(o, Obstacle::Sphere { .. }));
        Ok(DynobenchWorld {
            grid,
            offset,
            centre_min: [self.min[0] + offset[0], self.min[1] + offset[1]],
            centre_max: [self.max[0] + offset[0], self.max[1] + offset[1]],
            exact: exact_boxes && !has_spheres,
        })
    }
}

/// The dynobench feasibility tolerances (`include/dynobench/motions.hpp`).
pub mod tolerance {
    /// Largest distance of the first state from the start.
    pub const START: f64 = 1e-2;
    /// Largest distance of the last state from the goal.
    pub const GOAL: f64 = 3e-2;
    /// Largest jump between a state and the propagation of its action from the state before.
    pub const DYNAMICS: f64 = 1e-2;
    /// Deepest penetration of the footprint into an obstacle (m).
    pub const COLLISION: f64 = 1e-2;
    /// Largest excess of a state or a control over its bounds.
    pub const BOUNDS: f64 = 1e-2;
}

/// dynobench's feasibility figures of a trajectory, each against its [`tolerance`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Feasibility {
    /// Weighted distance of the first state from the start.
    pub start_distance: f64,
    /// Weighted distance of the last state from the goal.
    pub goal_distance: f64,
    /// Largest weighted distance between a state and its predecessor's propagation.
    pub max_jump: f64,
    /// Deepest penetration of the footprint into an obstacle (m; 0 when none touches).
    pub max_collision: f64,
    /// Largest excess of a state over its bounds (the centre over `min`/`max`, speeds over
    /// theirs).
    pub x_bound_distance: f64,
    /// Largest excess of a control over its bounds.
    pub u_bound_distance: f64,
}

impl Feasibility {
    /// Each figure with its limit and whether a value equal to the limit passes (the bounds'
    /// do, dynobench's other checks are strict).
    fn checks(&self) -> [(&'static str, f64, f64, bool); 6] {
        [
            ("start_distance", self.start_distance, tolerance::START, false),
            ("goal_distance", self.goal_distance, tolerance::GOAL, false),
            ("max_jump", self.max_jump, tolerance::DYNAMICS, false),
            ("max_collision", self.max_collision, tolerance::COLLISION, false),
            ("x_bound_distance", self.x_bound_distance, tolerance::BOUNDS, true),
            ("u_bound_distance", self.u_bound_distance, tolerance::BOUNDS, true),
        ]
    }

    /// Whether every figure is within its tolerance.
    pub fn feasible(&self) -> bool {
        self.first_failure().is_none()
    }

    /// The first figure over its tolerance, as `name value (limit)`.
    pub fn first_failure(&self) -> Option<String> {
        self.checks()
            .into_iter()
            .find(|&(_, v, lim, equal_passes)| !(v < lim || (equal_passes && v == lim)))
            .map(|(n, v, lim, _)| format!("{n} {v:.4} (limit {lim})"))
    }
}

impl DynobenchProblem {
    /// How deep a footprint (vertices in the robot's frame) at pose (x, y, θ, dynobench's
    /// coordinates) reaches into the nearest obstacle it overlaps (m; 0 when it touches none):
    /// parry2d's exact contact of the polygon with each box and sphere, independent of any grid.
    pub fn penetration(&self, footprint: &[[f64; 2]], x: f64, y: f64, theta: f64) -> f64 {
        use parry2d_f64::math::{Pose, Vector};
        use parry2d_f64::shape::{Ball, ConvexPolygon, Cuboid};
        let pts = footprint.iter().map(|p| Vector::new(p[0], p[1])).collect();
        let Some(poly) = ConvexPolygon::from_convex_polyline(pts) else { return f64::INFINITY };
        let robot = Pose::new(Vector::new(x, y), theta);
        let mut deepest = 0.0f64;
        for o in &self.obstacles {
            let contact = match *o {
                Obstacle::Box { center, size } => parry2d_f64::query::contact(
                    &robot,
                    &poly,
                    &Pose::translation(center[0], center[1]),
                    &Cuboid::new(Vector::new(0.5 * size[0], 0.5 * size[1])),
                    0.0,
                ),
                Obstacle::Sphere { center, radius } => parry2d_f64::query::contact(
                    &robot,
                    &poly,
                    &Pose::translation(center[0], center[1]),
                    &Ball::new(radius),
                    0.0,
                ),
            };
            if let Ok(Some(c)) = contact {
                deepest = deepest.max(-c.dist);
            }
        }
        deepest
    }

    /// The excess of a centre (dynobench's coordinates) over `min`/`max` (0 inside).
    pub fn centre_excess(&self, x: f64, y: f64) -> f64 {
        let ex = (self.min[0] - x).max(x - self.max[0]).max(0.0);
        let ey = (self.min[1] - y).max(y - self.max[1]).max(0.0);
        ex.max(ey)
    }
}

/// Line number in a serde-saphyr message ("... at line N ...").
fn line_of(msg: &str) -> Option<usize> {
    let i = msg.find("line ")?;
    msg[i + 5..].split(|c: char| !c.is_ascii_digit()).next()?.parse().ok()
}

/// A dynobench environment as tread's world.
#[derive(Debug, Clone, PartialEq)]
pub struct DynobenchWorld {
    /// The obstacles on a grid whose origin is the padded lower corner.
    pub grid: OccupancyGrid,
    /// The shift from dynobench's coordinates into the grid's (m): `world = dynobench + offset`.
    pub offset: [f64; 2],
    /// Lower corner of the region the robot's centre must stay in, in the grid's frame (m).
    pub centre_min: [f64; 2],
    /// Upper corner of that region, in the grid's frame (m).
    pub centre_max: [f64; 2],
    /// Whether the grid's blocked cells are exactly the obstacles (boxes on the grid's lattice,
    /// no spheres); otherwise they cover them conservatively.
    pub exact: bool,
}

impl DynobenchWorld {
    /// A dynobench state (x, y first) in the grid's frame.
    pub fn to_world(&self, state: &[f64]) -> Vec<f64> {
        let mut s = state.to_vec();
        s[0] += self.offset[0];
        s[1] += self.offset[1];
        s
    }

    /// A state of the grid's frame in dynobench's coordinates.
    pub fn to_dynobench(&self, state: &[f64]) -> Vec<f64> {
        let mut s = state.to_vec();
        s[0] -= self.offset[0];
        s[1] -= self.offset[1];
        s
    }

    /// Whether a centre (grid frame) lies inside `min`/`max`.
    pub fn centre_inside(&self, x: f64, y: f64) -> bool {
        (self.centre_min[0]..=self.centre_max[0]).contains(&x) && (self.centre_min[1]..=self.centre_max[1]).contains(&y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BUGTRAP: &str = "name: test\nenvironment:\n  min: [0.0, 0.0]\n  max: [6, 6]\n  obstacles:\n    - type: box\n      center: [4.5, 3]\n      size: [0.2, 3.2]\nrobots:\n  - type: unicycle1_v0\n    start: [3.8, 3, 0] # x,y,theta\n    goal: [5.2, 3, 0]\n";

    #[test]
    fn a_box_is_exactly_its_blocked_cells() {
        let p = DynobenchProblem::parse(BUGTRAP, "t.yaml").unwrap();
        assert_eq!(p.robot_type, "unicycle1_v0");
        assert_eq!(p.start, vec![3.8, 3.0, 0.0]);
        // 0.2 m and 3.2 m on a 0.05 lattice, edges at 4.4, 4.6, 1.4, 4.6
        assert_eq!(p.exact_resolution(), Some(0.05));
        let w = p.world(0.3).unwrap();
        assert!(w.exact);
        let r = w.grid.frame().resolution_m;
        // every cell centre is blocked exactly when it lies in the box (shifted)
        let f = *w.grid.frame();
        let mut blocked = 0;
        for iy in 0..f.height {
            for ix in 0..f.width {
                let (x, y) = f.center(ix, iy);
                let (bx, by) = (x - w.offset[0], y - w.offset[1]);
                let inside = (4.4..=4.6).contains(&bx) && (1.4..=4.6).contains(&by);
                assert_eq!(w.grid.is_blocked(ix, iy), inside, "cell {ix},{iy} at {bx},{by}");
                blocked += usize::from(inside);
            }
        }
        assert_eq!(blocked, ((0.2 / r).round() * (3.2 / r).round()) as usize);
        // the padding leaves room for the footprint past min/max
        assert!(w.centre_min[0] >= 0.3 && w.centre_min[1] >= 0.3);
        assert!(f.extent_m().0 - w.centre_max[0] >= 0.3);
        // the shift and back agree to rounding
        let back = w.to_dynobench(&w.to_world(&[1.0, 2.0, 0.5]));
        assert!(back.iter().zip([1.0, 2.0, 0.5]).all(|(a, b)| (a - b).abs() < 1e-12), "{back:?}");
    }

    #[test]
    fn off_lattice_boxes_fall_back_to_a_conservative_grid() {
        let t = BUGTRAP.replace("center: [4.5, 3]", "center: [4.5003, 3]");
        let p = DynobenchProblem::parse(&t, "t.yaml").unwrap();
        assert_eq!(p.exact_resolution(), None);
        let w = p.world(0.3).unwrap();
        assert!(!w.exact);
        // the box's points are all blocked
        for (x, y) in [(4.4004, 1.4001), (4.6002, 4.5999), (4.5, 3.0)] {
            assert!(w.grid.point_blocked(x + w.offset[0], y + w.offset[1]), "{x},{y}");
        }
    }

    #[test]
    fn bad_problems_name_the_key_and_the_value() {
        let cases = [
            (BUGTRAP.replace("size: [0.2, 3.2]", "size: [-0.2, 3.2]"), "environment.obstacles[0].size: holds -0.2"),
            (BUGTRAP.replace("type: box", "type: cone"), "environment.obstacles[0].type: is \"cone\""),
            (BUGTRAP.replace("start: [3.8, 3, 0]", "start: [7.5, 3, 0]"), "robots[0].start: its x = 7.5 lies outside"),
            (BUGTRAP.replace("max: [6, 6]", "max: [6, .nan]"), "environment.max: holds NaN"),
            (BUGTRAP.replace("max: [6, 6]", "max: [-1, 6]"), "environment.max: [-1.0, 6.0] is not above"),
            (BUGTRAP.replace("goal: [5.2, 3, 0]", "goal: [5.2, 3]"), "robots[0].goal: has 2 numbers"),
            ("just: text\n".to_string(), "environment: is missing"),
        ];
        for (text, want) in cases {
            let e = DynobenchProblem::parse(&text, "t.yaml").unwrap_err().to_string();
            assert!(e.contains(want), "{e:?} lacks {want:?}");
            assert!(e.starts_with("t.yaml"), "{e}");
        }
        let e = DynobenchProblem::parse("- [1, 2\n", "t.yaml").unwrap_err().to_string();
        assert!(e.starts_with("t.yaml:") && e.contains("not a dynobench problem"), "{e}");
    }
}
