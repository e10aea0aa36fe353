//! The policy input built from a tree node's state and a local goal, and the policy output mapped
//! back to controls, exactly as `training/tread_training/features.py` and `export.py` define them
//! (the card records the layout and scales; the parity tests compare with Python's numbers).

use tread_core::{Pose2, System};
use tread_mujoco::{Data, Model};
use tread_systems::{Robot, RobotKind};

use crate::card::{Card, Saturation};
use crate::PolicyError;

/// Where the free joint's numbers sit in a MuJoCo robot's state vector.
#[derive(Debug, Clone, Copy)]
struct FreeBase {
    /// Index of qpos\[adr\] (the base position) in the state vector.
    qpos: usize,
    /// Index of qvel\[adr\] (the base's linear velocity) in the state vector.
    qvel: usize,
}

/// Writes the input vector of one policy for a robot.
pub struct FeatureBuilder {
    kind: RobotKind,
    goal_scale: f64,
    scales: Vec<f64>,
    base: Option<FreeBase>,
    data: Option<Data>,
    nu: usize,
}

impl std::fmt::Debug for FeatureBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FeatureBuilder").field("kind", &self.kind).field("scales", &self.scales).finish()
    }
}

fn yaw_of(q: &[f64]) -> f64 {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

impl FeatureBuilder {
    /// A builder for `card`'s layout on `robot` (checked by [`Card::check_robot`] first).
    ///
    /// # Errors
    /// [`PolicyError::Card`] if the card does not fit the robot; MuJoCo failing to allocate data.
    pub fn new(card: &Card, robot: &Robot, label: &str) -> Result<FeatureBuilder, PolicyError> {
        card.check_robot(robot, label)?;
        let scales = card.observation.layout.iter().skip(2).map(|e| e.scale).collect();
        let (base, data) = if robot.kind == RobotKind::Mujoco {
            let model: &Model = &robot.model;
            let free = (0..model.njnt())
                .find(|&j| model.joint_type(j) == tread_mujoco::sys::mjJNT_FREE)
                .ok_or_else(|| PolicyError::card(label, "a MuJoCo robot's policy needs a free-joint base"))?;
            let layout = model.state_layout();
            let base = FreeBase {
                qpos: layout.qpos().start + model.joint_qpos_adr(free),
                qvel: layout.qvel().start + model.joint_dof_adr(free),
            };
            let data = Data::new(robot.model.clone()).map_err(|e| PolicyError::card(label, e.to_string()))?;
            (Some(base), Some(data))
        } else {
            (None, None)
        };
        Ok(FeatureBuilder {
            kind: robot.kind,
            goal_scale: card.observation.goal_scale_m,
            scales,
            base,
            data,
            nu: robot.model.nu(),
        })
    }

    /// Number of inputs.
    pub fn len(&self) -> usize {
        2 + self.scales.len()
    }

    /// Always false: there are at least the goal's two numbers.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The goal in the robot's frame, clipped to the goal scale (what the policy sees, in metres).
    pub fn goal_in_robot_frame(&self, pose: &Pose2, goal: [f64; 2]) -> [f64; 2] {
        let (dx, dy) = (goal[0] - pose.x, goal[1] - pose.y);
        let (s, c) = pose.theta.sin_cos();
        let (gx, gy) = (c * dx + s * dy, -s * dx + c * dy);
        let n = gx.hypot(gy);
        let shrink = if n > self.goal_scale { self.goal_scale / n.max(1e-300) } else { 1.0 };
        [gx * shrink, gy * shrink]
    }

    /// Writes the input for a robot in `state` (at `pose`, as the system reports it) toward the
    /// world point `goal` into `out` (length [`FeatureBuilder::len`]).
    ///
    /// # Errors
    /// For a MuJoCo robot, a state MuJoCo cannot evaluate.
    pub fn write(&mut self, state: &[f64], pose: &Pose2, goal: [f64; 2], out: &mut [f32]) -> Result<(), String> {
        let g = self.goal_in_robot_frame(pose, goal);
        out[0] = (g[0] / self.goal_scale) as f32;
        out[1] = (g[1] / self.goal_scale) as f32;
        match self.kind {
            RobotKind::DiffDriveFirstOrder => {}
            RobotKind::DiffDriveSecondOrder => {
                out[2] = (state[3] / self.scales[0]) as f32;
                out[3] = (state[4] / self.scales[1]) as f32;
            }
            RobotKind::Mujoco => {
                let base = self.base.expect("set for MuJoCo robots");
                let q = &state[base.qpos + 3..base.qpos + 7];
                let yaw = yaw_of(q);
                let (s, c) = yaw.sin_cos();
                let (vx, vy) = (state[base.qvel], state[base.qvel + 1]);
                let (fwd, lat) = (c * vx + s * vy, -s * vx + c * vy);
                let wz = state[base.qvel + 5];
                out[2] = (fwd / self.scales[0]) as f32;
                out[3] = (lat / self.scales[1]) as f32;
                out[4] = (wz / self.scales[2]) as f32;
                let data = self.data.as_mut().expect("set for MuJoCo robots");
                data.restore_state(state).map_err(|e| e.to_string())?;
                data.forward().map_err(|e| e.to_string())?;
                for i in 0..self.nu {
                    out[5 + i] = (data.actuator_velocity()[i] / self.scales[3 + i]) as f32;
                }
            }
        }
        Ok(())
    }
}

/// Maps a policy output to controls: the affine map from [-1, 1] onto the bounds, then the
/// card's saturation rule (if any) at the state the control starts from.
#[derive(Debug, Clone)]
pub struct ActionMap {
    lo: Vec<f64>,
    hi: Vec<f64>,
    saturation: Option<Saturation>,
    step_secs: f64,
}

impl ActionMap {
    /// For a card on a system.
    pub fn new(card: &Card, system: &dyn System) -> ActionMap {
        let b = system.control_bounds();
        ActionMap {
            lo: b.lo().to_vec(),
            hi: b.hi().to_vec(),
            saturation: card.action.saturation.clone(),
            step_secs: system.step_secs(),
        }
    }

    /// `control[i] = lo + (clip(a, -1, 1) + 1) / 2 (hi - lo)`.
    pub fn control(&self, action: &[f32], out: &mut [f64]) {
        for i in 0..out.len() {
            let a = f64::from(action[i]).clamp(-1.0, 1.0);
            out[i] = self.lo[i] + (a + 1.0) * 0.5 * (self.hi[i] - self.lo[i]);
        }
    }

    /// Whether controls depend on the state (then they must be re-saturated every planner step).
    pub fn saturates(&self) -> bool {
        self.saturation.is_some()
    }

    /// Applies the saturation rule for one planner step from `state`, in place.
    pub fn saturate(&self, state: &[f64], control: &mut [f64]) {
        if let Some(s) = &self.saturation {
            let lim = s.limit * s.margin;
            for (i, c) in control.iter_mut().enumerate() {
                let v = state[3 + i];
                let lo = self.lo[i].max((-lim - v) / self.step_secs);
                let hi = self.hi[i].min((lim - v) / self.step_secs).max(lo);
                *c = c.clamp(lo, hi);
            }
        }
    }
}

/// Planner steps of an SLC duration output `d` in [-1, 1] over `1..=max`, rounding half to even
/// as numpy's `rint` does.
pub fn plan_steps(d: f32, max: u32) -> u32 {
    let steps = (1.0 + (f64::from(d) + 1.0) * 0.5 * f64::from(max - 1)).round_ties_even();
    steps.clamp(1.0, f64::from(max)) as u32
}
