//! [`VelocityFeatures`]: the named numbers of a robot's state that a learned controller sees
//! besides its goal (the robot's own speeds, in its own frame), so that no other crate has to
//! know where a robot keeps them.
//!
//! - first-order drive: none (its state is only a pose);
//! - second-order drive: `v_left`, `v_right` (the track speeds in the state);
//! - MuJoCo robot with a free base: `v_forward`, `v_lateral` (the base's velocity in its heading
//!   frame), `yaw_rate`, and `<actuator>_velocity` for every actuator (MuJoCo's
//!   `actuator_velocity` after `mj_forward`); for a controller trained on terrain also `roll`
//!   and `pitch` (the base's tilt, [`VelocityFeatures::with_tilt`]).

use tread_core::{roll_pitch_of_quat, yaw_of_quat};
use tread_mujoco::{Data, JointKind, ObjectKind};

use crate::{Robot, RobotError, RobotKind};

/// Where a free base's numbers sit in a MuJoCo robot's state vector.
#[derive(Debug, Clone, Copy)]
struct FreeBase {
    /// Index of qpos\[adr\] (the base position) in the state vector.
    qpos: usize,
    /// Index of qvel\[adr\] (the base's linear velocity) in the state vector.
    qvel: usize,
}

fn free_base(robot: &Robot) -> Option<FreeBase> {
    let model = &robot.model;
    let free = (0..model.njnt()).find(|&j| model.joint_kind(j) == JointKind::Free)?;
    let layout = model.state_layout();
    Some(FreeBase {
        qpos: layout.qpos().start + model.joint_qpos_adr(free),
        qvel: layout.qvel().start + model.joint_dof_adr(free),
    })
}

impl Robot {
    /// The names of the robot's velocity features, in the order [`VelocityFeatures::write`]
    /// writes them (a policy card's input layout lists them after `goal_x`, `goal_y`).
    pub fn velocity_feature_names(&self) -> Vec<String> {
        match self.kind {
            RobotKind::DiffDriveFirstOrder | RobotKind::Unicycle1 => Vec::new(),
            RobotKind::DiffDriveSecondOrder => vec!["v_left".to_owned(), "v_right".to_owned()],
            RobotKind::Unicycle2 => vec!["v".to_owned(), "omega".to_owned()],
            RobotKind::Mujoco => {
                let mut names: Vec<String> = ["v_forward", "v_lateral", "yaw_rate"].map(String::from).to_vec();
                for i in 0..self.model.nu() {
                    let n = self.model.name(ObjectKind::Actuator, i).map_or(format!("actuator{i}"), str::to_owned);
                    names.push(format!("{n}_velocity"));
                }
                names
            }
        }
    }

    /// The names of the tilt features a terrain-trained controller sees after the velocity
    /// features (`roll`, `pitch`, in radians; [`tread_core::roll_pitch_of_quat`]): a MuJoCo robot
    /// with a free base has them, the analytic drives (always level) do not.
    pub fn tilt_feature_names(&self) -> &'static [&'static str] {
        if self.kind == RobotKind::Mujoco && free_base(self).is_some() {
            &["roll", "pitch"]
        } else {
            &[]
        }
    }

    /// Moves a MuJoCo robot's free base to the origin with heading 0, rotating its velocity
    /// along, so the state is the same motion seen from the robot's own start frame. The analytic
    /// drives' states are left as they are (their dynamics do not depend on where they are).
    pub fn recentre_base(&self, s: &mut [f64]) {
        let Some(base) = (self.kind == RobotKind::Mujoco).then(|| free_base(self)).flatten() else { return };
        let (qa, va) = (base.qpos, base.qvel);
        let q = [s[qa + 3], s[qa + 4], s[qa + 5], s[qa + 6]];
        let yaw = yaw_of_quat(&q);
        let (sh, ch) = (-yaw / 2.0).sin_cos();
        // r = (ch, 0, 0, sh) ⊗ q
        let r = [ch * q[0] - sh * q[3], ch * q[1] - sh * q[2], ch * q[2] + sh * q[1], ch * q[3] + sh * q[0]];
        let n = r.iter().map(|v| v * v).sum::<f64>().sqrt();
        for i in 0..4 {
            s[qa + 3 + i] = r[i] / n;
        }
        s[qa] = 0.0;
        s[qa + 1] = 0.0;
        let (sy, cy) = (-yaw).sin_cos();
        let (vx, vy) = (s[va], s[va + 1]);
        s[va] = cy * vx - sy * vy;
        s[va + 1] = sy * vx + cy * vy;
    }
}

/// Computes a robot's velocity features from its state. One per thread: for a MuJoCo robot it
/// owns the `mjData` that evaluates actuator velocities.
pub struct VelocityFeatures {
    kind: RobotKind,
    names: Vec<String>,
    base: Option<FreeBase>,
    data: Option<Data>,
    /// Whether `roll` and `pitch` follow the velocities.
    tilt: bool,
}

impl std::fmt::Debug for VelocityFeatures {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VelocityFeatures").field("kind", &self.kind).field("names", &self.names).finish()
    }
}

impl VelocityFeatures {
    /// The features of `robot`.
    ///
    /// # Errors
    /// [`RobotError::Model`] for a MuJoCo robot without a free-joint base (its speeds in its own
    /// frame are not defined here); MuJoCo failing to allocate data.
    pub fn new(robot: &Robot) -> Result<VelocityFeatures, RobotError> {
        let (base, data) = if robot.kind == RobotKind::Mujoco {
            let base = free_base(robot).ok_or_else(|| {
                RobotError::model(&robot.origin, "velocity features of a MuJoCo robot need a free-joint base")
            })?;
            (Some(base), Some(Data::new(robot.model.clone())?))
        } else {
            (None, None)
        };
        Ok(VelocityFeatures { kind: robot.kind, names: robot.velocity_feature_names(), base, data, tilt: false })
    }

    /// The features of `robot` followed by its base's `roll` and `pitch` (rad), what a controller
    /// trained on terrain sees.
    ///
    /// # Errors
    /// As [`VelocityFeatures::new`]; [`RobotError::Model`] for a robot without tilt features (the
    /// analytic drives, [`Robot::tilt_feature_names`]).
    pub fn with_tilt(robot: &Robot) -> Result<VelocityFeatures, RobotError> {
        let mut f = VelocityFeatures::new(robot)?;
        let tilt = robot.tilt_feature_names();
        if tilt.is_empty() {
            return Err(RobotError::model(
                &robot.origin,
                "roll and pitch are features of a MuJoCo robot's free base only",
            ));
        }
        f.names.extend(tilt.iter().map(|n| (*n).to_owned()));
        f.tilt = true;
        Ok(f)
    }

    /// The features' names, in order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of features.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the robot has none (the first-order drive).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Writes the features of `state` into `out` (length [`VelocityFeatures::len`]), in SI units
    /// (m/s, rad/s, the actuators' own units). Allocates nothing.
    ///
    /// # Errors
    /// For a MuJoCo robot, a state MuJoCo cannot evaluate.
    pub fn write(&mut self, state: &[f64], out: &mut [f64]) -> Result<(), RobotError> {
        match self.kind {
            RobotKind::DiffDriveFirstOrder | RobotKind::Unicycle1 => {}
            RobotKind::DiffDriveSecondOrder | RobotKind::Unicycle2 => {
                out[0] = state[3];
                out[1] = state[4];
            }
            RobotKind::Mujoco => {
                let (Some(base), Some(data)) = (self.base, self.data.as_mut()) else {
                    unreachable!("set by new for MuJoCo robots")
                };
                let (s, c) = yaw_of_quat(&state[base.qpos + 3..base.qpos + 7]).sin_cos();
                let (vx, vy) = (state[base.qvel], state[base.qvel + 1]);
                out[0] = c * vx + s * vy;
                out[1] = -s * vx + c * vy;
                out[2] = state[base.qvel + 5];
                // the MuJoCo snapshot: a state may carry the wheels' airborne times after it
                data.restore_state(&state[..data.state_layout().len().min(state.len())])?;
                data.forward()?;
                let nu = self.names.len() - 3 - if self.tilt { 2 } else { 0 };
                out[3..3 + nu].copy_from_slice(&data.actuator_velocity()[..nu]);
                if self.tilt {
                    let (roll, pitch) = roll_pitch_of_quat(&state[base.qpos + 3..base.qpos + 7]);
                    out[3 + nu] = roll;
                    out[4 + nu] = pitch;
                }
            }
        }
        Ok(())
    }
}
