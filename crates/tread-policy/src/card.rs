//! Policy cards: the JSON file beside an ONNX policy that says how to use it
//! (written by `training/tread_training/export.py`, checked there by `card.py`).

use std::path::{Path, PathBuf};

use serde::Deserialize;
use tread_systems::{Robot, RobotKind};

use crate::PolicyError;

/// The card format this crate reads.
pub const FORMAT: &str = "tread-policy-card/1";

/// What the ONNX model's output means.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// A closed-loop controller: features -> action in [-1, 1]^m, one decision per period (RL).
    Controller,
    /// A plan predictor: features -> (action, duration), both in [-1, 1] (the SLC).
    Plan,
}

/// The robot a policy was trained for.
#[derive(Debug, Clone, Deserialize)]
pub struct CardRobot {
    /// The model file, relative to the repository.
    pub model: String,
    /// SHA-256 of the model file.
    pub sha256: String,
    /// `tread:system` of the model.
    pub system: String,
    /// Planner step (s).
    pub step_secs: f64,
    /// Control bounds.
    pub control_lo: Vec<f64>,
    /// Control bounds.
    pub control_hi: Vec<f64>,
}

/// The ONNX file and its interface.
#[derive(Debug, Clone, Deserialize)]
pub struct CardOnnx {
    /// File name, relative to the card.
    pub file: String,
    /// SHA-256 of the file.
    pub sha256: Option<String>,
    /// Input name.
    pub input: String,
    /// Output name.
    pub output: String,
    /// Features per row.
    pub input_dim: usize,
    /// Outputs per row.
    pub output_dim: usize,
}

/// One entry of the input vector.
#[derive(Debug, Clone, Deserialize)]
pub struct LayoutEntry {
    /// Name (`goal_x`, `v_left`, ...).
    pub name: String,
    /// Divisor applied to the raw value.
    pub scale: f64,
}

/// The input vector.
#[derive(Debug, Clone, Deserialize)]
pub struct CardObservation {
    /// Goals farther than this are clipped to it, then divided by it (m).
    pub goal_scale_m: f64,
    /// Entries in order.
    pub layout: Vec<LayoutEntry>,
}

/// The speed-bound saturation of the systems whose controls are accelerations of speeds in the
/// state (`state[3 + i]` for control `i`): each control is clamped at every planner step so that
/// its speed stays within its bound after the step.
#[derive(Debug, Clone, Deserialize)]
pub struct Saturation {
    /// `track_speed_limit` (the second-order drive: both track speeds within ±`limit`) or
    /// `speed_bounds` (dynobench's second-order unicycle: speed `i` within `bounds[i]`).
    pub rule: String,
    /// The bound (m/s): ±`limit` for every speed where `bounds` is absent.
    pub limit: f64,
    /// Per-speed bounds `[lo, hi]`, in control order (rule `speed_bounds`).
    #[serde(default)]
    pub bounds: Option<Vec<[f64; 2]>>,
    /// Fraction of the bound aimed for.
    pub margin: f64,
}

impl Saturation {
    /// The bounds `[lo, hi]` of the speed control `i` accelerates, before the margin.
    pub fn bound(&self, i: usize) -> [f64; 2] {
        match &self.bounds {
            Some(b) => b.get(i).copied().unwrap_or([-self.limit, self.limit]),
            None => [-self.limit, self.limit],
        }
    }
}

/// Output to control.
#[derive(Debug, Clone, Deserialize)]
pub struct CardAction {
    /// The saturation rule, if any.
    pub saturation: Option<Saturation>,
}

/// Decision period.
#[derive(Debug, Clone, Deserialize)]
pub struct CardDecision {
    /// Planner steps per decision.
    pub steps: u32,
    /// Seconds per decision.
    pub secs: f64,
}

/// The trained task.
#[derive(Debug, Clone, Deserialize)]
pub struct CardGoal {
    /// Reached within this distance (m; for pose goals, in the weighted distance).
    pub tolerance_m: f64,
    /// Training goal distances (m).
    pub distance_m: [f64; 2],
    /// Pose goals: metres per radian of heading error in the distance that decides whether a
    /// goal is reached (absent: the goals were points, reached at any heading). A card with it
    /// lists `goal_cos`, `goal_sin` after `goal_x`, `goal_y` in its input layout.
    #[serde(default)]
    pub heading_weight: Option<f64>,
}

/// SLC plans.
#[derive(Debug, Clone, Deserialize)]
pub struct CardPlan {
    /// Duration range in planner steps.
    pub duration_steps: [u32; 2],
}

/// Episode length of the evaluation.
#[derive(Debug, Clone, Deserialize)]
pub struct CardEpisode {
    /// Decisions per episode.
    pub decisions: u32,
}

/// The evaluation the card reports (the paper's protocol).
#[derive(Debug, Clone, Deserialize)]
pub struct CardEvaluation {
    /// Trials of `goals` goals.
    pub trials: u32,
    /// Goals per trial.
    pub goals: u32,
    /// Fraction reached.
    pub success_rate: f64,
    /// Mean time to goal, failures at the episode length (s).
    pub mean_cost_s: f64,
    /// For a card trained on terrain (whose figures above are on generated terrain): the same
    /// protocol on the flat.
    #[serde(default)]
    pub flat: Option<Box<CardEvaluation>>,
}

/// A policy card.
#[derive(Debug, Clone, Deserialize)]
pub struct Card {
    /// Must be [`FORMAT`].
    pub format: String,
    /// Controller or plan.
    pub kind: PolicyKind,
    /// `sac+her`, `td3+her`, `dqn+her`, `slc`.
    pub algorithm: String,
    /// The robot.
    pub robot: CardRobot,
    /// The model file.
    pub onnx: CardOnnx,
    /// The input.
    pub observation: CardObservation,
    /// The output.
    pub action: CardAction,
    /// Decision period.
    pub decision: CardDecision,
    /// The task.
    pub goal: CardGoal,
    /// Evaluation episodes.
    pub episode: CardEpisode,
    /// SLC plans (kind `plan` only).
    pub plan: Option<CardPlan>,
    /// Reported figures.
    pub evaluation: CardEvaluation,
    /// Planner settings measured best with this controller (absent: tread's defaults).
    #[serde(default)]
    pub planner: Option<CardPlanner>,
}

/// Planner settings measured best with a controller, which a run takes where it sets none
/// itself. Not written by the training: a sweep measures them, and the card's export keeps them
/// when the policy is trained again.
#[derive(Debug, Clone, Deserialize)]
pub struct CardPlanner {
    /// DIRT's Blossom number (1..=1024).
    pub blossom: Option<usize>,
    /// The controller of the later Blossom plans (absent: the RLC's own, toward random local
    /// goals).
    #[serde(default)]
    pub later: Option<crate::Controller>,
    /// Where it was measured (a results folder of the repository).
    pub measured_in: Option<String>,
}

/// The input names tread computes for a robot, in order (the card's layout must match them):
/// the goal's position, its heading relative to the robot's for a policy trained on pose goals
/// (`pose_goals`), then the robot's velocity features, and for a policy trained on terrain
/// (`tilt`) the base's roll and pitch.
pub fn expected_layout(robot: &Robot, pose_goals: bool, tilt: bool) -> Vec<String> {
    let mut names = vec!["goal_x".to_owned(), "goal_y".to_owned()];
    if pose_goals {
        names.extend(["goal_cos".to_owned(), "goal_sin".to_owned()]);
    }
    names.extend(robot.velocity_feature_names());
    if tilt {
        names.extend(robot.tilt_feature_names().iter().map(|n| (*n).to_owned()));
    }
    names
}

fn kind_name(kind: RobotKind) -> &'static str {
    match kind {
        RobotKind::DiffDriveFirstOrder => "diff_drive_first_order",
        RobotKind::DiffDriveSecondOrder => "diff_drive_second_order",
        RobotKind::Unicycle1 => "unicycle1",
        RobotKind::Unicycle2 => "unicycle2",
        RobotKind::Mujoco => "mujoco",
    }
}

impl Card {
    /// Parses card text; `label` names it in errors.
    ///
    /// # Errors
    /// [`PolicyError::Card`] for JSON that is not a card of this format.
    pub fn parse(text: &str, label: &str) -> Result<Card, PolicyError> {
        let card: Card =
            serde_json::from_str(text).map_err(|e| PolicyError::card(label, format!("not a policy card: {e}")))?;
        if card.format != FORMAT {
            return Err(PolicyError::card(label, format!("format is {:?}, expected {FORMAT:?}", card.format)));
        }
        Ok(card)
    }

    /// Reads a card file.
    ///
    /// # Errors
    /// [`PolicyError::Card`] if unreadable or malformed.
    pub fn load(path: &Path) -> Result<Card, PolicyError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| PolicyError::card(&label, e.to_string()))?;
        Card::parse(&text, &label)
    }

    /// Whether the policy was trained on pose goals (its card gives `goal.heading_weight`).
    pub fn pose_goals(&self) -> bool {
        self.goal.heading_weight.is_some()
    }

    /// Whether the policy sees the base's tilt (a controller trained on terrain): its input ends
    /// with `roll` and `pitch`.
    pub fn tilt_features(&self) -> bool {
        let n = self.observation.layout.len();
        n >= 2 && self.observation.layout[n - 2].name == "roll" && self.observation.layout[n - 1].name == "pitch"
    }

    /// The ONNX file a card at `card_path` refers to.
    pub fn onnx_path(&self, card_path: &Path) -> PathBuf {
        card_path.parent().unwrap_or(Path::new(".")).join(&self.onnx.file)
    }

    /// Checks the card against the robot it is about to drive: the model hash, the kind, the
    /// control bounds, the planner step, the input layout and the output size.
    ///
    /// # Errors
    /// [`PolicyError::Card`] naming every mismatch.
    pub fn check_robot(&self, robot: &Robot, label: &str) -> Result<(), PolicyError> {
        let mut problems = Vec::new();
        let sys = &robot.system;
        if self.robot.sha256 != robot.model_sha256 {
            problems.push(format!(
                "trained on a model with SHA-256 {}…, but the robot ({}) has {}…",
                &self.robot.sha256.get(..12).unwrap_or(&self.robot.sha256),
                robot.origin,
                &robot.model_sha256[..12]
            ));
        }
        if self.robot.system != kind_name(robot.kind) {
            problems.push(format!("for a {} robot, not {}", self.robot.system, kind_name(robot.kind)));
        }
        let b = sys.control_bounds();
        if self.robot.control_lo != b.lo() || self.robot.control_hi != b.hi() {
            problems.push(format!(
                "control bounds {:?}..{:?} differ from the robot's {:?}..{:?}",
                self.robot.control_lo,
                self.robot.control_hi,
                b.lo(),
                b.hi()
            ));
        }
        if (self.robot.step_secs - sys.step_secs()).abs() > 1e-12 {
            problems.push(format!(
                "planner step {} s differs from the robot's {} s",
                self.robot.step_secs,
                sys.step_secs()
            ));
        }
        if self.decision.steps == 0
            || (f64::from(self.decision.steps) * sys.step_secs() - self.decision.secs).abs() > 1e-9
        {
            problems.push(format!(
                "decision period {} steps / {} s does not fit the planner step",
                self.decision.steps, self.decision.secs
            ));
        }
        if let Some(w) = self.goal.heading_weight {
            if !(w.is_finite() && w >= 0.0) {
                problems.push(format!("goal.heading_weight must be finite and >= 0, not {w}"));
            }
        }
        let want = expected_layout(robot, self.pose_goals(), self.tilt_features());
        let have: Vec<&str> = self.observation.layout.iter().map(|e| e.name.as_str()).collect();
        if have != want {
            problems.push(format!("input layout {have:?}; tread computes {want:?} for this robot"));
        }
        if self.observation.layout.len() != self.onnx.input_dim {
            problems.push(format!(
                "{} layout entries but onnx.input_dim {}",
                self.observation.layout.len(),
                self.onnx.input_dim
            ));
        }
        if self.observation.layout.iter().any(|e| !(e.scale.is_finite() && e.scale > 0.0)) {
            problems.push("every layout scale must be finite and positive".to_owned());
        }
        let out = b.dim() + usize::from(self.kind == PolicyKind::Plan);
        if self.onnx.output_dim != out {
            problems.push(format!(
                "onnx.output_dim {} but a {:?} for {} controls has {out}",
                self.onnx.output_dim,
                self.kind,
                b.dim()
            ));
        }
        if self.kind == PolicyKind::Plan
            && self.plan.as_ref().is_none_or(|p| p.duration_steps[0] < 1 || p.duration_steps[0] > p.duration_steps[1])
        {
            problems.push("a plan policy needs plan.duration_steps = [1, max]".to_owned());
        }
        if !(self.goal.tolerance_m > 0.0 && self.observation.goal_scale_m > 0.0) {
            problems.push("goal tolerance and scale must be positive".to_owned());
        }
        if let Some(s) = &self.action.saturation {
            let b_dim = b.dim();
            let fits = match s.rule.as_str() {
                "track_speed_limit" => robot.kind == RobotKind::DiffDriveSecondOrder,
                "speed_bounds" => {
                    robot.kind == RobotKind::Unicycle2 && s.bounds.as_ref().is_some_and(|b| b.len() == b_dim)
                }
                _ => false,
            };
            if !fits {
                problems.push(format!("saturation rule {:?} does not apply to this robot", s.rule));
            }
            if let Some(bad) = s.bounds.iter().flatten().find(|[lo, hi]| !(lo.is_finite() && hi.is_finite() && lo < hi))
            {
                problems.push(format!("saturation bounds {bad:?}: each must be finite [lo, hi] with lo < hi"));
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(PolicyError::card(label, problems.join("; ")))
        }
    }
}
