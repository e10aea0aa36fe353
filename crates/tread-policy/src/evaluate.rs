//! The paper's controller evaluation, in Rust: closed-loop episodes toward random goals in an
//! empty world, as `training/tread_training/evaluate.py` runs them. It checks that a policy
//! behaves in the planner's propagators as it did in training (the card's figures).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2, System, Trajectory};
use tread_systems::{Robot, RobotKind};

use crate::card::PolicyKind;
use crate::features::{goal_distance, plan_steps, ActionMap, FeatureBuilder};
use crate::{PolicyError, PolicyModel};

/// Figures of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of goals reached within the episode.
    pub success_rate: f64,
    /// Mean time to the goal (s), a failure counted at the episode length.
    pub mean_cost_s: f64,
}

/// A start state as training samples them: the origin, heading 0, velocities within bounds
/// (second order: uniform track speeds; MuJoCo: a random control held from rest for up to 1.5 s,
/// then the motion moved back to the origin).
fn initial_state(robot: &Robot, rng: &mut ChaCha8Rng, out: &mut Vec<f64>) -> Result<(), PolicyError> {
    let sys = &*robot.system;
    out.resize(sys.state_dim(), 0.0);
    sys.rest_state(Pose2::new(0.0, 0.0, 0.0), out);
    match robot.kind {
        RobotKind::DiffDriveFirstOrder | RobotKind::Unicycle1 => {}
        RobotKind::Unicycle2 => {
            // speeds within their state bounds (dynobench's starts are at rest; training is not)
            let lim = sys.max_speed_mps();
            out[3] = rng.random_range(-lim..lim);
            out[4] = rng.random_range(-lim..lim);
        }
        RobotKind::DiffDriveSecondOrder => {
            let lim = sys.max_speed_mps();
            out[3] = rng.random_range(-lim..lim);
            out[4] = rng.random_range(-lim..lim);
        }
        RobotKind::Mujoco => {
            let secs: f64 = rng.random_range(0.0..1.5);
            let steps = (secs / sys.step_secs()).round() as u32;
            if steps > 0 {
                let mut c = vec![0.0; sys.control_bounds().dim()];
                sys.control_bounds().sample_into(rng, &mut c);
                let mut plan = Plan::new(c.len());
                plan.push(&c, steps);
                let mut traj = Trajectory::new(sys.state_dim(), sys.step_secs());
                if sys.propagator().propagate(out, &plan, &mut traj).is_ok() {
                    out.copy_from_slice(traj.last().expect("states"));
                    robot.recentre_base(out);
                }
            }
        }
    }
    Ok(())
}

/// Runs `episodes` goal-reaching episodes of the card's length from training-like start states
/// toward goals drawn as in training (distance uniform in the card's range, bearing uniform).
/// Controllers run one decision per period; plan policies (SLC) run plan after plan.
///
/// # Errors
/// A card that does not fit the robot, or ONNX Runtime failing.
pub fn evaluate(robot: &Robot, model: &PolicyModel, episodes: usize, seed: u64) -> Result<Score, PolicyError> {
    let card = model.card();
    let mut features = FeatureBuilder::new(card, robot, model.label())?;
    let map = ActionMap::new(card, &*robot.system);
    let mut policy = model.session()?;
    let sys: &dyn System = &*robot.system;
    let mut prop = sys.propagator();
    let dim = sys.control_bounds().dim();
    let horizon = card.episode.decisions * card.decision.steps;
    let episode_secs = f64::from(horizon) * sys.step_secs();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut state, mut input, mut control, mut raw) =
        (Vec::new(), vec![0.0f32; features.len()], vec![0.0; dim], vec![0.0; dim]);
    let mut plan = Plan::new(dim);
    let mut traj = Trajectory::new(sys.state_dim(), sys.step_secs());
    let (mut reached_n, mut cost_sum) = (0usize, 0.0f64);
    for _ in 0..episodes {
        initial_state(robot, &mut rng, &mut state)?;
        let [d0, d1] = card.goal.distance_m;
        let (r, a) = (rng.random_range(d0..d1), rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
        // a pose goal's heading, uniform, as training draws it
        let heading =
            if card.pose_goals() { rng.random_range(-std::f64::consts::PI..std::f64::consts::PI) } else { 0.0 };
        let goal = Pose2::new(r * a.cos(), r * a.sin(), heading);
        let mut steps = 0u32;
        let mut reached = None;
        'episode: while steps < horizon {
            let pose = sys.pose(&state);
            features.write(&state, &pose, &goal, &mut input).map_err(|e| PolicyError::onnx(model.label(), e))?;
            let out = policy.run(&input, 1)?;
            map.control(&out[..dim], &mut raw);
            let hold = match card.kind {
                PolicyKind::Controller => card.decision.steps,
                PolicyKind::Plan => plan_steps(out[dim], card.plan.as_ref().map_or(1, |p| p.duration_steps[1])),
            };
            // step by step; as in training, a controller's goal is checked at the end of each
            // decision, a plan's at every planner step
            let n = hold.min(horizon - steps);
            for i in 0..n {
                control.copy_from_slice(&raw);
                map.saturate(&state, &mut control);
                plan.clear();
                plan.push(&control, 1);
                if prop.propagate(&state, &plan, &mut traj).is_err() {
                    break 'episode;
                }
                state.copy_from_slice(traj.last().expect("states"));
                steps += 1;
                let p = sys.pose(&state);
                let check = card.kind == PolicyKind::Plan || i + 1 == n;
                if check && goal_distance(&p, &goal, card.goal.heading_weight) <= card.goal.tolerance_m {
                    reached = Some(f64::from(steps) * sys.step_secs());
                    break 'episode;
                }
            }
        }
        match reached {
            Some(t) => {
                reached_n += 1;
                cost_sum += t;
            }
            None => cost_sum += episode_secs,
        }
    }
    Ok(Score { episodes, success_rate: reached_n as f64 / episodes as f64, mean_cost_s: cost_sum / episodes as f64 })
}
