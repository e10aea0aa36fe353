//! Reading a robot from its MJCF: kind, control bounds, step, footprint, parameters.

use std::path::Path;
use std::sync::Arc;

use tread_core::{Bounds, System};
use tread_mujoco::Model;

use crate::diff_drive::{DiffDriveParams, FirstOrderDiffDrive, SecondOrderDiffDrive};
use crate::error::RobotError;
use crate::mjcf::{control_bounds, footprint, numeric_or, scalar, scalar_or, MAX_SUBSTEPS};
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
    let kind = kind_of(&model)?;
    let dt = model.timestep_secs();
    if !(dt.is_finite() && dt > 0.0) {
        return Err(RobotError::model(
            &origin,
            format!("<option timestep=\"{dt}\">: the timestep must be a finite number of seconds > 0"),
        ));
    }
    let (hold_steps, goal_radius_m, safety_margin_m) = planner_numerics(&model)?;
    let system = system_of(kind, &model, dt)?;
    let goal_weights = goal_weights_of(&model, &*system)?;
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

/// The robot's kind, from `tread:system` (a model without one is simulated by MuJoCo).
fn kind_of(model: &Model) -> Result<RobotKind, RobotError> {
    Ok(match model.text("tread:system") {
        Some("diff_drive_first_order") => RobotKind::DiffDriveFirstOrder,
        Some("diff_drive_second_order") => RobotKind::DiffDriveSecondOrder,
        Some("unicycle1") => RobotKind::Unicycle1,
        Some("unicycle2") => RobotKind::Unicycle2,
        Some("mujoco") | None => RobotKind::Mujoco,
        Some(other) => {
            return Err(RobotError::model(
                model.origin(),
                format!(
                    "tread:system is {other:?}; expected diff_drive_first_order, \
                     diff_drive_second_order, unicycle1, unicycle2 or mujoco"
                ),
            ))
        }
    })
}

/// The planner's numbers of a model, checked: `tread:hold_steps` (the range a random control is
/// held for), `tread:goal_radius` (m) and `tread:safety_margin` (m).
fn planner_numerics(model: &Arc<Model>) -> Result<((u32, u32), f64, f64), RobotError> {
    let origin = model.origin();
    let hold = numeric_or(model, "tread:hold_steps", &[1.0, 50.0])?;
    let hold_steps = match hold.as_slice() {
        [lo, hi]
            if *lo >= 1.0 && lo <= hi && *hi <= f64::from(MAX_HOLD_STEPS) && lo.fract() == 0.0 && hi.fract() == 0.0 =>
        {
            (*lo as u32, *hi as u32)
        }
        _ => {
            return Err(RobotError::model(
                origin,
                format!("tread:hold_steps must be two whole numbers 1 <= lo <= hi <= {MAX_HOLD_STEPS}, got {hold:?}"),
            ))
        }
    };
    let goal_radius_m = scalar_or(model, "tread:goal_radius", 0.5)?;
    if goal_radius_m <= 0.0 || goal_radius_m > MAX_GOAL_RADIUS_M {
        return Err(RobotError::model(
            origin,
            format!(
                "tread:goal_radius is {goal_radius_m}; the goal disk's radius must be > 0 and at most \
                 {MAX_GOAL_RADIUS_M} (m)"
            ),
        ));
    }
    let safety_margin_m = scalar_or(model, "tread:safety_margin", 0.0)?;
    if !(0.0..=MAX_SAFETY_MARGIN_M).contains(&safety_margin_m) {
        return Err(RobotError::model(
            origin,
            format!("tread:safety_margin is {safety_margin_m}; it must be in [0, {MAX_SAFETY_MARGIN_M}] (m)"),
        ));
    }
    Ok((hold_steps, goal_radius_m, safety_margin_m))
}

/// The system of a robot of `kind`, with its parameters from the model (`dt`: its timestep).
fn system_of(kind: RobotKind, model: &Arc<Model>, dt: f64) -> Result<Arc<dyn System>, RobotError> {
    let origin = model.origin();
    Ok(match kind {
        RobotKind::DiffDriveFirstOrder => Arc::new(FirstOrderDiffDrive::new(diff_drive_params(model)?)),
        RobotKind::DiffDriveSecondOrder => {
            let p = diff_drive_params(model)?;
            let limit = scalar(model, "tread:track_speed_limit")?;
            if limit <= 0.0 {
                return Err(RobotError::model(
                    origin,
                    format!("tread:track_speed_limit is {limit}; it must be > 0 (m/s)"),
                ));
            }
            let substeps = scalar_or(model, "tread:substeps", 1.0)?;
            if !(1.0..=f64::from(MAX_SUBSTEPS)).contains(&substeps) || substeps.fract() != 0.0 {
                return Err(RobotError::model(
                    origin,
                    format!("tread:substeps is {substeps}; it must be a whole number in 1..={MAX_SUBSTEPS}"),
                ));
            }
            Arc::new(SecondOrderDiffDrive::new(p, limit, substeps as u32))
        }
        RobotKind::Unicycle1 => {
            let controls = two_controls(model, "unicycle1", "(v, omega)")?;
            Arc::new(Unicycle1::new(controls, dt, footprint(model)?))
        }
        RobotKind::Unicycle2 => {
            let controls = two_controls(model, "unicycle2", "(a, omega_dot)")?;
            let lim = model.numeric("tread:speed_bounds").map(<[f64]>::to_vec).unwrap_or_default();
            let speeds = match lim.as_slice() {
                [vlo, vhi, wlo, whi] if vlo < vhi && wlo < whi && *vhi > 0.0 => {
                    Bounds::new(vec![*vlo, *wlo], vec![*vhi, *whi])
                }
                _ => {
                    return Err(RobotError::model(
                        origin,
                        format!(
                            "tread:speed_bounds is {lim:?}; it must be four numbers v_lo < v_hi (v_hi > 0, m/s), \
                             omega_lo < omega_hi (rad/s)"
                        ),
                    ))
                }
            };
            Arc::new(Unicycle2::new(controls, speeds, dt, footprint(model)?))
        }
        RobotKind::Mujoco => Arc::new(MujocoSystem::new(model.clone())?),
    })
}

/// `tread:goal_weights` (default 1, 0.5): the weights of a goal pose's distance, checked against
/// the system's state.
fn goal_weights_of(model: &Arc<Model>, system: &dyn System) -> Result<Vec<f64>, RobotError> {
    let goal_weights = numeric_or(model, "tread:goal_weights", &[1.0, 0.5])?;
    if goal_weights.len() < 2
        || goal_weights.len() > system.state_dim().saturating_sub(1).max(2)
        || goal_weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || goal_weights[0] <= 0.0
    {
        return Err(RobotError::model(
            model.origin(),
            format!(
                "tread:goal_weights is {goal_weights:?}; it must be finite weights >= 0: position (> 0), heading, \
                 then at most one per state number from index 3 on ({} here)",
                system.state_dim().saturating_sub(3)
            ),
        ));
    }
    Ok(goal_weights)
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
