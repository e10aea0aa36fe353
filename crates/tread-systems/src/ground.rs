//! The world body's geoms, sorted into the ground the robot drives on ([`Ground`]: planes, height
//! fields, and the patches a scene's `tread:ground` names) and the obstacles it must not touch
//! ([`Obstacle`]), with their outlines from above ([`Shape`]). Scenes ([`crate::scene`]) and the
//! MuJoCo system ([`crate::MujocoSystem`], which stands a robot on the ground) read them here.

use std::sync::Arc;

use tread_core::Pose2;
use tread_mujoco::{Data, GeomKind, Model};

use crate::mjcf::{base_body, geom_roles, GeomRole};
use crate::RobotError;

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

/// An obstacle: a world-body geom that is not ground ([`GeomRole::Obstacle`]).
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
        shape_distance(self.pose, self.shape, x, y)
    }
}

/// A height field of the ground, placed in the world.
#[derive(Debug, Clone, PartialEq)]
pub struct GroundField {
    /// The geom's name.
    pub name: String,
    /// Where its frame is: centre and yaw in the plane, and its height.
    pub pose: Pose2,
    /// Height of its frame (m).
    pub z: f64,
    /// Rows (along its y) and columns (along its x) of samples.
    pub nrow: usize,
    /// Columns.
    pub ncol: usize,
    /// Half extents along its x and y (m).
    pub half_x_y: [f64; 2],
    /// Elevation of a sample of 1 (m).
    pub top: f64,
    /// The samples, row-major, each in [0, 1].
    pub data: Vec<f32>,
    /// Its sliding friction.
    pub friction: f64,
}

impl GroundField {
    /// The field's height (m, in the world) at (x, y); `None` off the field.
    pub fn height_at(&self, x: f64, y: f64) -> Option<f64> {
        let (s, c) = self.pose.theta.sin_cos();
        let (dx, dy) = (x - self.pose.x, y - self.pose.y);
        let view = tread_mujoco::HeightField {
            nrow: self.nrow,
            ncol: self.ncol,
            half_x_y: self.half_x_y,
            top: self.top,
            base: 0.0,
            data: &self.data,
        };
        view.height_at(c * dx + s * dy, -s * dx + c * dy).map(|h| self.z + h)
    }
}

/// A patch of the ground with its own friction (a world-body geom named in `tread:ground`).
#[derive(Debug, Clone, PartialEq)]
pub struct GroundPatch {
    /// The geom's name.
    pub name: String,
    /// Centre and yaw in the plane.
    pub pose: Pose2,
    /// Its outline from above.
    pub shape: Shape,
    /// Its sliding friction.
    pub friction: f64,
}

/// The ground of a scene beyond the flat floor ([`crate::Scene::ground`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Ground {
    /// Its height fields.
    pub fields: Vec<GroundField>,
    /// Its friction patches.
    pub patches: Vec<GroundPatch>,
}

impl Ground {
    /// Whether the scene is flat: no height field (patches lie flat on the floor).
    pub fn is_flat(&self) -> bool {
        self.fields.is_empty()
    }

    /// The ground's height at (x, y) (m): the highest field there, else the floor's 0.
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        self.fields.iter().filter_map(|f| f.height_at(x, y)).fold(0.0, f64::max)
    }

    /// The ground's slope at (x, y) over a baseline of `baseline` m (rad): the angle whose
    /// tangent is the height's gradient, by central differences `baseline` apart along x and y.
    /// Over a robot's wheelbase it is the tilt its base takes standing there, to first order.
    pub fn slope_at(&self, x: f64, y: f64, baseline: f64) -> f64 {
        let h = 0.5 * baseline;
        let gx = (self.height_at(x + h, y) - self.height_at(x - h, y)) / baseline;
        let gy = (self.height_at(x, y + h) - self.height_at(x, y - h)) / baseline;
        gx.hypot(gy).atan()
    }

    /// The friction patch at (x, y), if any.
    pub fn patch_at(&self, x: f64, y: f64) -> Option<&GroundPatch> {
        self.patches.iter().find(|p| shape_distance(p.pose, p.shape, x, y) <= 0.0)
    }
}

/// Signed distance from a point to an outline at `pose` (negative inside).
fn shape_distance(pose: Pose2, shape: Shape, x: f64, y: f64) -> f64 {
    let (dx, dy) = (x - pose.x, y - pose.y);
    match shape {
        Shape::Disk { r } => dx.hypot(dy) - r,
        Shape::Rect { hx, hy } => {
            let (s, c) = pose.theta.sin_cos();
            let (lx, ly) = ((c * dx + s * dy).abs() - hx, (-s * dx + c * dy).abs() - hy);
            let outside = lx.max(0.0).hypot(ly.max(0.0));
            outside + lx.max(ly).min(0.0)
        }
    }
}

/// A scene's world-body geoms, sorted into obstacles and ground.
pub(crate) struct WorldGeoms {
    pub(crate) obstacles: Vec<Obstacle>,
    pub(crate) ground: Ground,
}

/// The world's geoms placed by MuJoCo's kinematics (the world body's never move).
fn placed(model: &Arc<Model>) -> Result<Data, RobotError> {
    let mut data = Data::new(model.clone())?;
    data.forward()?;
    Ok(data)
}

fn geom_name(model: &Model, g: usize) -> String {
    model.name(tread_mujoco::ObjectKind::Geom, g).map_or(format!("geom {g}"), str::to_owned)
}

/// Height-field geom `g` of the world body, placed.
fn height_field(model: &Model, data: &Data, g: usize) -> Result<GroundField, RobotError> {
    let name = geom_name(model, g);
    let hf = model.geom_height_field(g).ok_or_else(|| {
        RobotError::model(model.origin(), format!("height field {name:?}: its data could not be read"))
    })?;
    let [cx, cy, cz] = data.geom_xpos(g);
    let m = data.geom_xmat(g); // row-major, columns are the geom's axes in the world
    if (m[8] - 1.0).abs() > 1e-9 {
        return Err(RobotError::model(
            model.origin(),
            format!("height field {name:?} is tilted; tread reads the ground's height along the vertical, so a height field may only turn about z"),
        ));
    }
    Ok(GroundField {
        name,
        pose: Pose2::new(cx, cy, m[3].atan2(m[0])),
        z: cz,
        nrow: hf.nrow,
        ncol: hf.ncol,
        half_x_y: hf.half_x_y,
        top: hf.top,
        data: hf.data.to_vec(),
        friction: model.geom_friction(g)[0],
    })
}

/// The world body's height fields, placed (none for a flat world).
///
/// # Errors
/// A tilted height field, or one whose data cannot be read.
pub(crate) fn height_fields(model: &Arc<Model>) -> Result<Vec<GroundField>, RobotError> {
    let hf = |g: &usize| model.geom_body(*g) == 0 && model.geom_kind(*g) == GeomKind::HeightField;
    if !(0..model.ngeom()).any(|g| hf(&g)) {
        return Ok(Vec::new());
    }
    let data = placed(model)?;
    (0..model.ngeom()).filter(hf).map(|g| height_field(model, &data, g)).collect()
}

pub(crate) fn world_geoms(model: &Arc<Model>) -> Result<WorldGeoms, RobotError> {
    let origin = model.origin().to_owned();
    let roles = geom_roles(model, base_body(model)?)?;
    let data = placed(model)?;
    let mut out = WorldGeoms { obstacles: Vec::new(), ground: Ground::default() };
    for (g, role) in roles.iter().enumerate() {
        if model.geom_body(g) != 0 {
            continue;
        }
        match (*role, model.geom_kind(g)) {
            (GeomRole::Ground, GeomKind::Plane) => {}
            (_, GeomKind::HeightField) => out.ground.fields.push(height_field(model, &data, g)?),
            (role, kind) => {
                let name = geom_name(model, g);
                let [cx, cy, _] = data.geom_xpos(g);
                let m = data.geom_xmat(g);
                // only upright shapes have an exact outline from above
                let upright = (m[8] - 1.0).abs() < 1e-9;
                let pose = Pose2::new(cx, cy, m[3].atan2(m[0]));
                let size = model.geom_size(g);
                let shape = match kind {
                    GeomKind::Box if upright => Shape::Rect { hx: size[0], hy: size[1] },
                    GeomKind::Cylinder | GeomKind::Capsule if upright => Shape::Disk { r: size[0] },
                    GeomKind::Sphere => Shape::Disk { r: size[0] },
                    other => {
                        let what = if role == GeomRole::Ground { "ground patch" } else { "obstacle" };
                        return Err(RobotError::model(
                            &origin,
                            format!("{what} {name:?}: a {other:?} that is not upright has no outline from above; use upright boxes, cylinders, capsules or spheres"),
                        ));
                    }
                };
                if role == GeomRole::Ground {
                    let friction = model.geom_friction(g)[0];
                    out.ground.patches.push(GroundPatch { name, pose, shape, friction });
                } else {
                    out.obstacles.push(Obstacle { name, geom: g, pose, shape });
                }
            }
        }
    }
    Ok(out)
}
