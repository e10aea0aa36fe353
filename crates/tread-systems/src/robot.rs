//! Reading a robot from its MJCF: kind, control bounds, step, footprint, parameters.

use std::path::Path;
use std::sync::Arc;

use tread_core::{Bounds, Footprint, System};
use tread_mujoco::{Data, GeomKind, Model, ObjectKind};

use crate::diff_drive::{DiffDriveParams, FirstOrderDiffDrive, SecondOrderDiffDrive};
use crate::error::RobotError;
use crate::mujoco_system::MujocoSystem;
use crate::unicycle::{Unicycle1, Unicycle2};

/// Which propagator a robot file asks for (`<custom><text name="tread:system">`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotKind {
    /// `diff_drive_first_order`: analytic, exact arcs.
    DiffDriveFirstOrder,
    /// `diff_drive_second_order`: analytic, RK4.
    DiffDriveSecondOrder,
    /// `unicycle1`: dynobench's first-order unicycle, explicit Euler.
    Unicycle1,
    /// `unicycle2`: dynobench's second-order unicycle, explicit Euler.
    Unicycle2,
    /// `mujoco` (or no `tread:system` text): stepped by MuJoCo.
    Mujoco,
}

/// Longest a random control may be held (`tread:hold_steps`), in planner steps.
pub const MAX_HOLD_STEPS: u32 = 100_000;
/// Most integration or MuJoCo steps per planner step (`tread:substeps`).
pub const MAX_SUBSTEPS: u32 = 10_000;
/// Largest `tread:goal_radius` (m).
pub const MAX_GOAL_RADIUS_M: f64 = 100.0;
/// Largest `tread:safety_margin` (m).
pub const MAX_SAFETY_MARGIN_M: f64 = 100.0;

/// A robot built from its MJCF file, with the planner defaults the file carries.
#[derive(Clone)]
pub struct Robot {
    /// Which propagator it uses.
    pub kind: RobotKind,
    /// The system to plan with.
    pub system: Arc<dyn System>,
    /// Range of steps a random control is held, inclusive (`tread:hold_steps`, default 1..=50).
    pub hold_steps: (u32, u32),
    /// Goal tolerance in x, y (m) (`tread:goal_radius`, default 0.5).
    pub goal_radius_m: f64,
    /// Weights of a goal pose's distance (`tread:goal_weights`, default 1 0.5): position (per m),
    /// heading (per rad), then the state's numbers from index 3 on (dynobench's
    /// `distance_weights`; the second-order unicycle weighs v and ω by 0.25).
    pub goal_weights: Vec<f64>,
    /// Clearance (m) the robot keeps from obstacles on top of its footprint
    /// (`tread:safety_margin`, default 0: the footprint is the robot).
    pub safety_margin_m: f64,
    /// The file it came from.
    pub origin: String,
    /// The compiled MuJoCo model (every robot is an MJCF file, also the analytic ones).
    pub model: Arc<Model>,
    /// Hex SHA-256 of the MJCF bytes it was loaded from (a policy card pins its robot with it).
    pub model_sha256: String,
}

impl std::fmt::Debug for Robot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Robot")
            .field("kind", &self.kind)
            .field("system", &self.system.name())
            .field("origin", &self.origin)
            .finish()
    }
}

/// Loads the robot defined by an MJCF file.
///
/// # Errors
/// [`RobotError::Mujoco`] with MuJoCo's message if the file does not load;
/// [`RobotError::Model`] if it lacks what tread needs (limited actuators, a base body with a free
/// or planar joint, the drive parameters of an analytic robot).
pub fn load_robot(path: impl AsRef<Path>) -> Result<Robot, RobotError> {
    let path = path.as_ref();
    let model = Arc::new(Model::from_xml_file(path)?);
    let bytes = std::fs::read(path).map_err(|e| RobotError::model(&path.display().to_string(), e.to_string()))?;
    build(model, &bytes)
}

/// Loads a robot from MJCF text (which cannot `<include>` other files).
///
/// # Errors
/// As [`load_robot`].
pub fn load_robot_str(xml: &str) -> Result<Robot, RobotError> {
    build(Arc::new(Model::from_xml_str(xml)?), xml.as_bytes())
}

pub(crate) fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

pub(crate) fn build(model: Arc<Model>, bytes: &[u8]) -> Result<Robot, RobotError> {
    let origin = model.origin().to_owned();
    let kind = match model.text("tread:system") {
        Some("diff_drive_first_order") => RobotKind::DiffDriveFirstOrder,
        Some("diff_drive_second_order") => RobotKind::DiffDriveSecondOrder,
        Some("unicycle1") => RobotKind::Unicycle1,
        Some("unicycle2") => RobotKind::Unicycle2,
        Some("mujoco") | None => RobotKind::Mujoco,
        Some(other) => {
            return Err(RobotError::model(
                &origin,
                format!(
                    "tread:system is {other:?}; expected diff_drive_first_order, \
                     diff_drive_second_order, unicycle1, unicycle2 or mujoco"
                ),
            ))
        }
    };
    let dt = model.timestep_secs();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(RobotError::model(
            &origin,
            format!("<option timestep=\"{dt}\">: the timestep must be a finite number of seconds > 0"),
        ));
    }
    let hold = numeric_or(&model, "tread:hold_steps", &[1.0, 50.0])?;
    let hold_steps = match hold.as_slice() {
        [lo, hi]
            if *lo >= 1.0 && lo <= hi && *hi <= f64::from(MAX_HOLD_STEPS) && lo.fract() == 0.0 && hi.fract() == 0.0 =>
        {
            (*lo as u32, *hi as u32)
        }
        _ => {
            return Err(RobotError::model(
                &origin,
                format!("tread:hold_steps must be two whole numbers 1 <= lo <= hi <= {MAX_HOLD_STEPS}, got {hold:?}"),
            ))
        }
    };
    let goal_radius_m = scalar_or(&model, "tread:goal_radius", 0.5)?;
    if goal_radius_m <= 0.0 || goal_radius_m > MAX_GOAL_RADIUS_M {
        return Err(RobotError::model(
            &origin,
            format!(
                "tread:goal_radius is {goal_radius_m}; the goal disk's radius must be > 0 and at most \
                 {MAX_GOAL_RADIUS_M} (m)"
            ),
        ));
    }
    let safety_margin_m = scalar_or(&model, "tread:safety_margin", 0.0)?;
    if !(0.0..=MAX_SAFETY_MARGIN_M).contains(&safety_margin_m) {
        return Err(RobotError::model(
            &origin,
            format!("tread:safety_margin is {safety_margin_m}; it must be in [0, {MAX_SAFETY_MARGIN_M}] (m)"),
        ));
    }
    let system: Arc<dyn System> = match kind {
        RobotKind::DiffDriveFirstOrder => Arc::new(FirstOrderDiffDrive::new(diff_drive_params(&model)?)),
        RobotKind::DiffDriveSecondOrder => {
            let p = diff_drive_params(&model)?;
            let limit = scalar(&model, "tread:track_speed_limit")?;
            if limit <= 0.0 {
                return Err(RobotError::model(
                    &origin,
                    format!("tread:track_speed_limit is {limit}; it must be > 0 (m/s)"),
                ));
            }
            let substeps = scalar_or(&model, "tread:substeps", 1.0)?;
            if !(1.0..=f64::from(MAX_SUBSTEPS)).contains(&substeps) || substeps.fract() != 0.0 {
                return Err(RobotError::model(
                    &origin,
                    format!("tread:substeps is {substeps}; it must be a whole number in 1..={MAX_SUBSTEPS}"),
                ));
            }
            Arc::new(SecondOrderDiffDrive::new(p, limit, substeps as u32))
        }
        RobotKind::Unicycle1 => {
            let controls = two_controls(&model, "unicycle1", "(v, omega)")?;
            Arc::new(Unicycle1::new(controls, dt, footprint(&model)?))
        }
        RobotKind::Unicycle2 => {
            let controls = two_controls(&model, "unicycle2", "(a, omega_dot)")?;
            let lim = model.numeric("tread:speed_bounds").map(<[f64]>::to_vec).unwrap_or_default();
            let speeds = match lim.as_slice() {
                [vlo, vhi, wlo, whi] if vlo < vhi && wlo < whi && *vhi > 0.0 => {
                    Bounds::new(vec![*vlo, *wlo], vec![*vhi, *whi])
                }
                _ => {
                    return Err(RobotError::model(
                        &origin,
                        format!(
                            "tread:speed_bounds is {lim:?}; it must be four numbers v_lo < v_hi (v_hi > 0, m/s), \
                             omega_lo < omega_hi (rad/s)"
                        ),
                    ))
                }
            };
            Arc::new(Unicycle2::new(controls, speeds, dt, footprint(&model)?))
        }
        RobotKind::Mujoco => Arc::new(MujocoSystem::new(model.clone())?),
    };
    let goal_weights = numeric_or(&model, "tread:goal_weights", &[1.0, 0.5])?;
    if goal_weights.len() < 2
        || goal_weights.len() > system.state_dim().saturating_sub(1).max(2)
        || goal_weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || goal_weights[0] <= 0.0
    {
        return Err(RobotError::model(
            &origin,
            format!(
                "tread:goal_weights is {goal_weights:?}; it must be finite weights >= 0: position (> 0), heading, \
                 then at most one per state number from index 3 on ({} here)",
                system.state_dim().saturating_sub(3)
            ),
        ));
    }
    let v = system.max_speed_mps();
    if !(v.is_finite() && v > 0.0) {
        return Err(RobotError::model(
            &origin,
            format!("the robot's top speed is {v} m/s; it must be a finite number > 0 (the planner's heuristics divide by it)"),
        ));
    }
    Ok(Robot {
        kind,
        system,
        hold_steps,
        goal_radius_m,
        goal_weights,
        safety_margin_m,
        origin,
        model,
        model_sha256: sha256_hex(bytes),
    })
}

fn two_controls(model: &Arc<Model>, what: &str, names: &str) -> Result<Bounds, RobotError> {
    let controls = control_bounds(model)?;
    if controls.dim() != 2 {
        return Err(RobotError::model(
            model.origin(),
            format!("a {what} has 2 actuators {names}, this model has {}", controls.dim()),
        ));
    }
    Ok(controls)
}

fn diff_drive_params(model: &Arc<Model>) -> Result<DiffDriveParams, RobotError> {
    let controls = control_bounds(model)?;
    if controls.dim() != 2 {
        return Err(RobotError::model(
            model.origin(),
            format!("a differential drive has 2 actuators (left, right), this model has {}", controls.dim()),
        ));
    }
    let track_width_m = scalar(model, "tread:track_width")?;
    if track_width_m <= 0.0 {
        return Err(RobotError::model(model.origin(), "tread:track_width must be positive"));
    }
    Ok(DiffDriveParams { track_width_m, controls, step_secs: model.timestep_secs(), footprint: footprint(model)? })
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

fn numeric_or(model: &Model, name: &str, default: &[f64]) -> Result<Vec<f64>, RobotError> {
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
