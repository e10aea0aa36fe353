//! Reading tread's parameters (`tread:` numerics) and the robot's shape from an MJCF model: what
//! both the robot loader (`robot`) and the MuJoCo system (`mujoco_system`) need, so neither
//! imports the other.

use std::sync::Arc;

use tread_core::{Bounds, Footprint};
use tread_mujoco::{Data, GeomKind, Model, ObjectKind};

use crate::error::RobotError;

/// Most integration or MuJoCo steps per planner step (`tread:substeps`).
pub const MAX_SUBSTEPS: u32 = 10_000;

/// What a geom is to the planner: ground the robot drives on, an obstacle it must not touch, or
/// part of the robot (its base body, the chassis, or another of its bodies: wheels and the like).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GeomRole {
    /// A world-body plane or height field, or a world-body geom named in the scene's
    /// `tread:ground` text (a patch of other friction lying on the floor).
    Ground,
    /// Any other world-body geom: touching it is invalid.
    Obstacle,
    /// A geom of the robot's base body: touching the ground with it is invalid (the chassis
    /// grounded on a crest or a bump).
    Chassis,
    /// A geom of another of the robot's bodies (a wheel, a tyre).
    Wheel,
}

/// The role of every geom of `model` ([`GeomRole`]), for the robot whose base body is `base`.
///
/// # Errors
/// [`RobotError::Model`] when `tread:ground` names a geom that does not exist or is not a
/// world-body geom.
pub fn geom_roles(model: &Model, base: usize) -> Result<Vec<GeomRole>, RobotError> {
    let mut roles: Vec<GeomRole> = (0..model.ngeom())
        .map(|g| {
            let body = model.geom_body(g);
            if body == 0 {
                match model.geom_kind(g) {
                    GeomKind::Plane | GeomKind::HeightField => GeomRole::Ground,
                    _ => GeomRole::Obstacle,
                }
            } else if body == base {
                GeomRole::Chassis
            } else {
                GeomRole::Wheel
            }
        })
        .collect();
    for name in model.text("tread:ground").unwrap_or("").split_whitespace() {
        let g = model.id(ObjectKind::Geom, name).ok_or_else(|| {
            RobotError::model(model.origin(), format!("tread:ground names geom {name:?}, which does not exist"))
        })?;
        if model.geom_body(g) != 0 {
            return Err(RobotError::model(
                model.origin(),
                format!(
                    "tread:ground names geom {name:?}, which is not a world-body geom (ground lies in <worldbody>)"
                ),
            ));
        }
        roles[g] = GeomRole::Ground;
    }
    Ok(roles)
}

pub(crate) fn scalar(model: &Model, name: &str) -> Result<f64, RobotError> {
    match model.numeric(name) {
        Some([v]) if v.is_finite() => Ok(*v),
        Some(v) => Err(RobotError::model(
            model.origin(),
            format!("<numeric name=\"{name}\"> must hold one finite number, it holds {v:?}"),
        )),
        None => {
            Err(RobotError::model(model.origin(), format!("missing <custom><numeric name=\"{name}\" data=\"...\"/>")))
        }
    }
}

pub(crate) fn scalar_or(model: &Model, name: &str, default: f64) -> Result<f64, RobotError> {
    if model.numeric(name).is_none() {
        return Ok(default);
    }
    scalar(model, name)
}

pub(crate) fn numeric_or(model: &Model, name: &str, default: &[f64]) -> Result<Vec<f64>, RobotError> {
    Ok(model.numeric(name).unwrap_or(default).to_vec())
}

/// Control bounds from the actuators' `ctrlrange`, in actuator order.
pub(crate) fn control_bounds(model: &Model) -> Result<Bounds, RobotError> {
    if model.nu() == 0 {
        return Err(RobotError::model(model.origin(), "the model has no actuators: nothing to control"));
    }
    let mut lo = Vec::with_capacity(model.nu());
    let mut hi = Vec::with_capacity(model.nu());
    for i in 0..model.nu() {
        let name = model.name(ObjectKind::Actuator, i).unwrap_or("(unnamed)").to_owned();
        let (l, h) = model.actuator_ctrlrange(i).ok_or_else(|| {
            RobotError::model(
                model.origin(),
                format!("actuator {i} ({name}) has no ctrlrange: the control space must be bounded"),
            )
        })?;
        if l.partial_cmp(&h) != Some(std::cmp::Ordering::Less) {
            return Err(RobotError::model(
                model.origin(),
                format!("actuator {i} ({name}) has an empty ctrlrange [{l}, {h}]"),
            ));
        }
        lo.push(l);
        hi.push(h);
    }
    Ok(Bounds::new(lo, hi))
}

/// The robot's base body: `tread:base` if given, else the first body under the world that has a
/// joint.
pub(crate) fn base_body(model: &Model) -> Result<usize, RobotError> {
    if let Some(name) = model.text("tread:base") {
        return model.id(ObjectKind::Body, name).ok_or_else(|| {
            RobotError::model(model.origin(), format!("tread:base names body {name:?}, which does not exist"))
        });
    }
    (1..model.nbody())
        .find(|&b| model.body_parent(b) == 0 && !model.body_joints(b).is_empty())
        .ok_or_else(|| RobotError::model(model.origin(), "no movable body under <worldbody>: where is the robot?"))
}

/// Convex hull of the robot's geoms (every geom in the base body's subtree) projected on the
/// ground plane, in the base frame at the reference configuration.
/// Whether geom `g` can touch an obstacle with MuJoCo's default collision bits (contype and
/// conaffinity 1), the bits scene obstacles have. A robot geom that cannot (a contact-only tyre
/// that meets only the floor, a purely visual geom) is not part of the robot's outline: not in
/// its footprint, not in the 3D views.
pub(crate) fn meets_obstacles(model: &Model, g: usize) -> bool {
    (model.geom_contype(g) & 1) != 0 || (model.geom_conaffinity(g) & 1) != 0
}

pub(crate) fn footprint(model: &Arc<Model>) -> Result<Footprint, RobotError> {
    let base = base_body(model)?;
    // Positions come from MuJoCo's own kinematics at qpos0.
    let mut data = Data::new(model.clone())?;
    data.forward()?;
    let origin = data.body_xpos(base);
    let q = data.body_xquat(base);
    let (s, c) = tread_core::yaw_of_quat(&q).sin_cos();
    let mut pts = Vec::new();
    let m: &Model = model;
    for g in 0..m.ngeom() {
        if m.body_root(m.geom_body(g)) != m.body_root(base) || m.geom_body(g) == 0 || !meets_obstacles(m, g) {
            continue;
        }
        let pos = data.geom_xpos(g);
        let r = data.geom_xmat(g);
        let size = m.geom_size(g);
        let mut add_local = |p: [f64; 3]| {
            // world = pos + R p, then into the base frame (planar).
            let w = [
                pos[0] + r[0] * p[0] + r[1] * p[1] + r[2] * p[2] - origin[0],
                pos[1] + r[3] * p[0] + r[4] * p[1] + r[5] * p[2] - origin[1],
            ];
            pts.push([c * w[0] + s * w[1], -s * w[0] + c * w[1]]);
        };
        const N: usize = 24;
        let ring = |k: usize| {
            let a = std::f64::consts::TAU * k as f64 / N as f64;
            (a.cos(), a.sin())
        };
        match m.geom_kind(g) {
            GeomKind::Box => {
                for k in 0..8 {
                    let sx = if k & 1 == 0 { -1.0 } else { 1.0 };
                    let sy = if k & 2 == 0 { -1.0 } else { 1.0 };
                    let sz = if k & 4 == 0 { -1.0 } else { 1.0 };
                    add_local([sx * size[0], sy * size[1], sz * size[2]]);
                }
            }
            GeomKind::Cylinder => {
                for k in 0..N {
                    let (ca, sa) = ring(k);
                    for z in [-size[1], size[1]] {
                        add_local([size[0] * ca, size[0] * sa, z]);
                    }
                }
            }
            GeomKind::Capsule => {
                for k in 0..N {
                    let (ca, sa) = ring(k);
                    for z in [-size[1], size[1]] {
                        // the silhouette of each end sphere, in three orthogonal rings
                        add_local([size[0] * ca, size[0] * sa, z]);
                        add_local([size[0] * ca, 0.0, z + size[0] * sa]);
                        add_local([0.0, size[0] * ca, z + size[0] * sa]);
                    }
                }
            }
            GeomKind::Sphere | GeomKind::Ellipsoid => {
                let (a, b, cc) = match m.geom_kind(g) {
                    GeomKind::Sphere => (size[0], size[0], size[0]),
                    _ => (size[0], size[1], size[2]),
                };
                for k in 0..N {
                    let (ca, sa) = ring(k);
                    add_local([a * ca, b * sa, 0.0]);
                    add_local([a * ca, 0.0, cc * sa]);
                    add_local([0.0, b * ca, cc * sa]);
                }
            }
            GeomKind::Plane | GeomKind::HeightField => {}
            GeomKind::Mesh | GeomKind::Other(_) => {
                // Conservative: the bounding sphere's equator.
                let rb = m.geom_rbound(g);
                for k in 0..N {
                    let (ca, sa) = ring(k);
                    let w = [pos[0] + rb * ca - origin[0], pos[1] + rb * sa - origin[1]];
                    pts.push([c * w[0] + s * w[1], -s * w[0] + c * w[1]]);
                }
            }
        }
    }
    Footprint::convex_hull(&pts).map_err(|e| RobotError::model(m.origin(), format!("robot footprint: {e}")))
}
