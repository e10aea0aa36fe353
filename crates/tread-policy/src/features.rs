//! The policy input built from a tree node's state and a local goal, and the policy output mapped
//! back to controls, exactly as `training/tread_training/features.py` and `export.py` define them
//! (the card records the layout and scales; the parity tests compare with Python's numbers).

use tread_core::{Pose2, System};
use tread_systems::{Robot, VelocityFeatures};

use crate::card::{Card, Saturation};
use crate::PolicyError;

/// Writes the input vector of one policy for a robot: the goal in the robot's frame, for a
/// policy trained on pose goals the goal's heading relative to the robot's as (cos, sin), then
/// the robot's velocity features ([`VelocityFeatures`]; for a policy trained on terrain with the
/// base's roll and pitch), each over the card's scale.
pub struct FeatureBuilder {
    goal_scale: f64,
    /// Whether the input holds the goal's heading (a card with `goal.heading_weight`).
    pose_goals: bool,
    scales: Vec<f64>,
    velocity: VelocityFeatures,
    raw: Vec<f64>,
}

impl std::fmt::Debug for FeatureBuilder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FeatureBuilder").field("velocity", &self.velocity).field("scales", &self.scales).finish()
    }
}

impl FeatureBuilder {
    /// A builder for `card`'s layout on `robot` (checked by [`Card::check_robot`] first).
    ///
    /// # Errors
    /// [`PolicyError::Card`] if the card does not fit the robot or the robot has no velocity
    /// features; MuJoCo failing to allocate data.
    pub fn new(card: &Card, robot: &Robot, label: &str) -> Result<FeatureBuilder, PolicyError> {
        card.check_robot(robot, label)?;
        let pose_goals = card.pose_goals();
        let goal_inputs = if pose_goals { 4 } else { 2 };
        let scales: Vec<f64> = card.observation.layout.iter().skip(goal_inputs).map(|e| e.scale).collect();
        let velocity =
            if card.tilt_features() { VelocityFeatures::with_tilt(robot) } else { VelocityFeatures::new(robot) }
                .map_err(|e| PolicyError::card(label, e.to_string()))?;
        if velocity.len() != scales.len() {
            return Err(PolicyError::card(
                label,
                format!("the card scales {} velocity features, the robot has {}", scales.len(), velocity.len()),
            ));
        }
        Ok(FeatureBuilder {
            goal_scale: card.observation.goal_scale_m,
            pose_goals,
            raw: vec![0.0; scales.len()],
            scales,
            velocity,
        })
    }

    /// Number of inputs.
    pub fn len(&self) -> usize {
        self.goal_inputs() + self.scales.len()
    }

    /// Whether the policy sees the goal's heading (it was trained on pose goals).
    pub fn pose_goals(&self) -> bool {
        self.pose_goals
    }

    fn goal_inputs(&self) -> usize {
        if self.pose_goals {
            4
        } else {
            2
        }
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
    /// world pose `goal` into `out` (length [`FeatureBuilder::len`]). The goal's heading is
    /// read only by a policy trained on pose goals ([`FeatureBuilder::pose_goals`]).
    ///
    /// # Errors
    /// For a MuJoCo robot, a state MuJoCo cannot evaluate.
    pub fn write(&mut self, state: &[f64], pose: &Pose2, goal: &Pose2, out: &mut [f32]) -> Result<(), String> {
        let g = self.goal_in_robot_frame(pose, [goal.x, goal.y]);
        out[0] = (g[0] / self.goal_scale) as f32;
        out[1] = (g[1] / self.goal_scale) as f32;
        if self.pose_goals {
            // as training computes it: from the unit vectors of the two headings
            let (s, c) = pose.theta.sin_cos();
            let (sg, cg) = goal.theta.sin_cos();
            out[2] = (cg * c + sg * s) as f32;
            out[3] = (sg * c - cg * s) as f32;
        }
        self.velocity.write(state, &mut self.raw).map_err(|e| e.to_string())?;
        let first = self.goal_inputs();
        for (i, (v, scale)) in self.raw.iter().zip(&self.scales).enumerate() {
            out[first + i] = (v / scale) as f32;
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
            for (i, c) in control.iter_mut().enumerate() {
                let [b_lo, b_hi] = s.bound(i);
                let v = state[3 + i];
                let lo = self.lo[i].max((b_lo * s.margin - v) / self.step_secs);
                let hi = self.hi[i].min((b_hi * s.margin - v) / self.step_secs).max(lo);
                *c = c.clamp(lo, hi);
            }
        }
    }
}

/// The distance that decides whether a policy's goal is reached: Euclidean, plus the heading
/// error times `heading_weight` for a policy trained on pose goals (a card's
/// `goal.heading_weight`; `None`: a point goal).
pub fn goal_distance(pose: &Pose2, goal: &Pose2, heading_weight: Option<f64>) -> f64 {
    let d = (pose.x - goal.x).hypot(pose.y - goal.y);
    match heading_weight {
        Some(w) => d + w * tread_core::wrap_angle(pose.theta - goal.theta).abs(),
        None => d,
    }
}

/// Planner steps of an SLC duration output `d` in [-1, 1] over `1..=max`, rounding half to even
/// as numpy's `rint` does.
pub fn plan_steps(d: f32, max: u32) -> u32 {
    let steps = (1.0 + (f64::from(d) + 1.0) * 0.5 * f64::from(max - 1)).round_ties_even();
    steps.clamp(1.0, f64::from(max)) as u32
}
