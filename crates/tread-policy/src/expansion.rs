//! The learned expansions (paper, Section IV): [`LearnedExpansion`] proposes a Blossom of plans
//! out of a tree node, the first toward the informed local goal φ(p, p_G), the others toward
//! random local goals near the node, each by a learned controller (RLC: the RL policy run
//! closed-loop; SLC: the supervised plan predictor) or by random controls, as configured.
//!
//! Every query of one Blossom is batched: the SLC's plans in one inference call, the RLC's
//! closed-loop rollouts in lockstep with one call per decision step.

use std::sync::Arc;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2, Propagator, System, Trajectory};
use tread_plan::{reset_plans, Expansion, ExpansionContext};
use tread_systems::Robot;

use crate::card::PolicyKind;
use crate::features::{plan_steps, ActionMap, FeatureBuilder};
use crate::{Policy, PolicyError, PolicyModel};

/// Where the first Blossom plan's local goal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FirstGoal {
    /// The informed local goal φ (the problem's local-goal field); a random goal where it has none.
    Informed,
    /// A random local goal (the ablation's "Random Goal").
    Random,
}

/// What makes a plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Controller {
    /// The RL policy, closed-loop toward the local goal (RLC).
    Rlc,
    /// The supervised plan predictor toward the local goal (SLC).
    Slc,
    /// A random control held for a random number of steps (no local goal).
    #[default]
    Random,
}

/// Which controller makes which plan (the paper's expansions and its ablations, Section V-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExpansionConfig {
    /// The first plan's goal.
    pub first_goal: FirstGoal,
    /// The first plan's controller.
    pub first: Controller,
    /// The controller of the other Blossom plans (toward random local goals).
    pub later: Controller,
}

impl ExpansionConfig {
    /// The paper's RLC: SAC toward φ first, toward random local goals after.
    pub const RLC: ExpansionConfig =
        ExpansionConfig { first_goal: FirstGoal::Informed, first: Controller::Rlc, later: Controller::Rlc };
    /// The paper's SLC: the supervised controller toward φ first, random local goals after.
    pub const SLC: ExpansionConfig =
        ExpansionConfig { first_goal: FirstGoal::Informed, first: Controller::Slc, later: Controller::Slc };

    /// Short name: `rlc`, `slc`, or `<first goal>-<first>-<later>` for other combinations.
    pub fn name(&self) -> String {
        match *self {
            ExpansionConfig::RLC => "rlc".to_owned(),
            ExpansionConfig::SLC => "slc".to_owned(),
            c => format!(
                "{}-{}-{}",
                match c.first_goal {
                    FirstGoal::Informed => "informed",
                    FirstGoal::Random => "randgoal",
                },
                controller_name(c.first),
                controller_name(c.later)
            ),
        }
    }

    fn uses(&self, c: Controller) -> bool {
        self.first == c || self.later == c
    }
}

fn controller_name(c: Controller) -> &'static str {
    match c {
        Controller::Rlc => "rlc",
        Controller::Slc => "slc",
        Controller::Random => "random",
    }
}

/// A policy with everything needed to run it on one robot.
struct Learned {
    policy: Policy,
    features: FeatureBuilder,
    map: ActionMap,
    tolerance_m: f64,
    goal_distance_m: [f64; 2],
    decision_steps: u32,
    plan_max_steps: u32,
}

impl Learned {
    fn new(model: &PolicyModel, robot: &Robot, want: PolicyKind) -> Result<Learned, PolicyError> {
        let card = model.card();
        if card.kind != want {
            return Err(PolicyError::card(
                model.label(),
                format!("is a {:?} policy; this use needs a {want:?}", card.kind),
            ));
        }
        let features = FeatureBuilder::new(card, robot, model.label())?;
        Ok(Learned {
            policy: model.session()?,
            features,
            map: ActionMap::new(card, &*robot.system),
            tolerance_m: card.goal.tolerance_m,
            goal_distance_m: card.goal.distance_m,
            decision_steps: card.decision.steps.max(1),
            plan_max_steps: card.plan.as_ref().map_or(1, |p| p.duration_steps[1]),
        })
    }
}

/// One plan under construction.
#[derive(Debug, Clone, Default)]
struct Job {
    index: usize,
    goal: [f64; 2],
    state: Vec<f64>,
    steps: u32,
    active: bool,
    controller: Controller,
}

/// The learned Blossom expansion. One per planner thread (it owns inference sessions).
pub struct LearnedExpansion {
    name: String,
    cfg: ExpansionConfig,
    rlc: Option<Learned>,
    slc: Option<Learned>,
    system: Arc<dyn System>,
    propagator: Box<dyn Propagator>,
    hold_steps: (u32, u32),
    max_steps: u32,
    jobs: Vec<Job>,
    batch: Vec<usize>,
    input: Vec<f32>,
    outputs: Vec<f32>,
    control: Vec<f64>,
    scratch: Vec<f64>,
    step_plan: Plan,
    traj: Trajectory,
    failures: u64,
    warned_no_field: bool,
}

/// φ at `pose`, followed along the field (φ of φ, …) until it is at least `min_m` away: a local
/// goal closer than the controller's shortest training goal would be reached at once (on fine
/// grids φ can point to a neighbouring cell). At most 64 hops.
fn informed_goal(field: &dyn tread_core::LocalGoals, pose: &Pose2, min_m: f64) -> Option<[f64; 2]> {
    let mut g = field.local_goal(pose)?;
    for _ in 0..64 {
        if (g[0] - pose.x).hypot(g[1] - pose.y) >= min_m {
            break;
        }
        match field.local_goal(&Pose2::new(g[0], g[1], pose.theta)) {
            Some(n) if n != g => g = n,
            _ => break,
        }
    }
    Some(g)
}

/// A random control held for a random number of steps in `hold` (inclusive).
fn random_plan(system: &dyn System, hold: (u32, u32), rng: &mut ChaCha8Rng, control: &mut [f64], plan: &mut Plan) {
    system.control_bounds().sample_into(rng, control);
    let lo = hold.0.max(1);
    plan.push(control, rng.random_range(lo..=hold.1.max(lo)));
}

impl std::fmt::Debug for LearnedExpansion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LearnedExpansion").field("name", &self.name).field("cfg", &self.cfg).finish()
    }
}

impl LearnedExpansion {
    /// An expansion for `robot` with the policies `cfg` needs (`rlc` a controller card, `slc` a
    /// plan card). A closed-loop rollout lasts at most the robot's longest random hold
    /// (`tread:hold_steps`), the same budget a random control has.
    ///
    /// # Errors
    /// [`PolicyError::Card`] when a needed policy is missing or does not fit the robot; runtime
    /// errors when ONNX Runtime cannot open a session.
    pub fn new(
        robot: &Robot,
        cfg: ExpansionConfig,
        rlc: Option<&PolicyModel>,
        slc: Option<&PolicyModel>,
    ) -> Result<LearnedExpansion, PolicyError> {
        let need = |m: Option<&PolicyModel>, c: Controller, kind: PolicyKind| -> Result<Option<Learned>, PolicyError> {
            if !cfg.uses(c) {
                return Ok(None);
            }
            let m = m.ok_or_else(|| {
                PolicyError::card(controller_name(c), "this expansion needs that policy, and none was given")
            })?;
            Learned::new(m, robot, kind).map(Some)
        };
        let rlc = need(rlc, Controller::Rlc, PolicyKind::Controller)?;
        let slc = need(slc, Controller::Slc, PolicyKind::Plan)?;
        let sys = robot.system.clone();
        Ok(LearnedExpansion {
            name: cfg.name(),
            cfg,
            rlc,
            slc,
            propagator: sys.propagator(),
            control: vec![0.0; sys.control_bounds().dim()],
            scratch: Vec::with_capacity(sys.control_bounds().dim()),
            step_plan: Plan::new(sys.control_bounds().dim()),
            traj: Trajectory::new(sys.state_dim(), sys.step_secs()),
            system: sys,
            hold_steps: robot.hold_steps,
            max_steps: robot.hold_steps.1.max(1),
            jobs: Vec::new(),
            batch: Vec::new(),
            input: Vec::new(),
            outputs: Vec::new(),
            failures: 0,
            warned_no_field: false,
        })
    }

    /// Inference calls that failed (their plans fell back to random controls).
    pub fn failures(&self) -> u64 {
        self.failures
    }

    fn random_goal(pose: &Pose2, range: [f64; 2], rng: &mut ChaCha8Rng) -> [f64; 2] {
        let r = rng.random_range(range[0]..range[1]);
        let a = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        [pose.x + r * a.cos(), pose.y + r * a.sin()]
    }

    /// Runs the batch's features through a policy; on failure counts it and returns false.
    fn infer(
        learned: &mut Learned,
        jobs: &[Job],
        batch: &[usize],
        system: &dyn System,
        input: &mut Vec<f32>,
        outputs: &mut Vec<f32>,
        failures: &mut u64,
    ) -> bool {
        let n = learned.features.len();
        input.resize(batch.len() * n, 0.0);
        for (row, &j) in batch.iter().enumerate() {
            let job = &jobs[j];
            let pose = system.pose(&job.state);
            if let Err(e) = learned.features.write(&job.state, &pose, job.goal, &mut input[row * n..(row + 1) * n]) {
                tracing::warn!("policy input: {e}");
                *failures += 1;
                return false;
            }
        }
        match learned.policy.run(input, batch.len()) {
            Ok(out) => {
                outputs.clear();
                outputs.extend_from_slice(out);
                true
            }
            Err(e) => {
                if *failures == 0 {
                    tracing::warn!("{e}; falling back to random controls");
                }
                *failures += 1;
                false
            }
        }
    }

    /// Holds the raw `control` for `steps` planner steps from the job's state, appending to
    /// `plan` (re-saturated every step when the action map saturates). False if invalid.
    #[allow(clippy::too_many_arguments)]
    fn advance(
        propagator: &mut dyn Propagator,
        map: &ActionMap,
        step_plan: &mut Plan,
        traj: &mut Trajectory,
        job: &mut Job,
        raw: &[f64],
        steps: u32,
        plan: &mut Plan,
        scratch: &mut Vec<f64>,
    ) -> bool {
        let chunks = if map.saturates() { steps } else { 1 };
        let per = if map.saturates() { 1 } else { steps };
        for _ in 0..chunks {
            scratch.clear();
            scratch.extend_from_slice(raw);
            map.saturate(&job.state, scratch);
            step_plan.clear();
            step_plan.push(scratch, per);
            if propagator.propagate(&job.state, step_plan, traj).is_err() {
                return false;
            }
            job.state.clear();
            job.state.extend_from_slice(traj.last().expect("propagation records states"));
            plan.push(scratch, per);
            job.steps += per;
        }
        true
    }
}

impl Expansion for LearnedExpansion {
    fn name(&self) -> &str {
        &self.name
    }

    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Plan>,
    ) {
        let dim = self.system.control_bounds().dim();
        reset_plans(out, k, dim);
        self.jobs.resize_with(k, Job::default);
        for (i, plan) in out.iter_mut().enumerate() {
            // the informed plan only on a node's first expansion: a deterministic controller toward
            // the same φ goal would repeat the same edge on every later one
            let informed_slot = i == 0 && ctx.first_expansion;
            let c = if informed_slot { self.cfg.first } else { self.cfg.later };
            let job = &mut self.jobs[i];
            job.controller = c;
            job.index = i;
            job.active = false;
            job.steps = 0;
            let learned = match c {
                Controller::Rlc => self.rlc.as_ref(),
                Controller::Slc => self.slc.as_ref(),
                Controller::Random => None,
            };
            let Some(learned) = learned else {
                random_plan(&*self.system, self.hold_steps, rng, &mut self.control, plan);
                continue;
            };
            if informed_slot
                && self.cfg.first_goal == FirstGoal::Informed
                && ctx.problem.local_goals.is_none()
                && !self.warned_no_field
            {
                tracing::warn!(
                    "{}: the problem has no local-goal field (Problem::local_goals), so the first plan \
                     goes toward random goals; tread::Setup sets the field up",
                    self.name
                );
                self.warned_no_field = true;
            }
            let informed = if informed_slot && self.cfg.first_goal == FirstGoal::Informed {
                ctx.problem
                    .local_goals
                    .as_ref()
                    .and_then(|f| informed_goal(&**f, &ctx.pose, learned.goal_distance_m[0]))
            } else {
                None
            };
            job.goal =
                informed.unwrap_or_else(|| LearnedExpansion::random_goal(&ctx.pose, learned.goal_distance_m, rng));
            job.state.clear();
            job.state.extend_from_slice(state);
            job.active = true;
        }
        for which in [Controller::Slc, Controller::Rlc] {
            let learned = match which {
                Controller::Slc => self.slc.as_mut(),
                _ => self.rlc.as_mut(),
            };
            let Some(learned) = learned else { continue };
            let m = learned.policy.card().onnx.output_dim;
            // one inference per decision step for the whole Blossom; at most max_steps of them
            for _ in 0..=self.max_steps {
                self.batch.clear();
                for (i, job) in self.jobs.iter().enumerate() {
                    if job.active && job.controller == which {
                        self.batch.push(i);
                    }
                }
                if self.batch.is_empty() {
                    break;
                }
                let ok = LearnedExpansion::infer(
                    learned,
                    &self.jobs,
                    &self.batch,
                    &*self.system,
                    &mut self.input,
                    &mut self.outputs,
                    &mut self.failures,
                );
                for (row, &j) in self.batch.iter().enumerate() {
                    let job = &mut self.jobs[j];
                    if !ok {
                        job.active = false;
                        continue;
                    }
                    let o = &self.outputs[row * m..(row + 1) * m];
                    learned.map.control(&o[..dim], &mut self.control);
                    let steps = if which == Controller::Slc {
                        plan_steps(o[dim], learned.plan_max_steps)
                    } else {
                        learned.decision_steps.min(self.max_steps - job.steps)
                    };
                    let valid = LearnedExpansion::advance(
                        &mut *self.propagator,
                        &learned.map,
                        &mut self.step_plan,
                        &mut self.traj,
                        job,
                        &self.control,
                        steps,
                        &mut out[job.index],
                        &mut self.scratch,
                    );
                    let pose = self.system.pose(&job.state);
                    let reached = (pose.x - job.goal[0]).hypot(pose.y - job.goal[1]) <= learned.tolerance_m;
                    if which == Controller::Slc || !valid || reached || job.steps >= self.max_steps {
                        job.active = false;
                    }
                }
            }
        }
        // a plan left empty (inference failed, or invalid at once) gets random controls
        for plan in out.iter_mut().filter(|p| p.is_empty()) {
            random_plan(&*self.system, self.hold_steps, rng, &mut self.control, plan);
        }
    }
}
