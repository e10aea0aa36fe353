//! The learned expansions (paper, Section IV): [`LearnedExpansion`] proposes a Blossom of plans
//! out of a tree node, the first toward the informed local goal φ(p, p_G), the others toward
//! random local goals near the node, each by a learned controller (RLC: the RL policy run
//! closed-loop; SLC: the supervised plan predictor) or by random controls, as configured.
//!
//! Every query of one Blossom is batched: the SLC's plans in one inference call, the RLC's
//! closed-loop rollouts in lockstep with one call per decision step. Between two calls the
//! rollouts propagate on the planner's threads ([`tread_plan::Workers`]), each from its own
//! state; the inference stays one call on the planner's thread, so the batches, and with them
//! every float the policy returns, are the same whatever the number of threads. In a planner's
//! round ([`Expansion::propose_round`]), the Blossoms of [`ROUND_BATCH`] consecutive nodes share
//! one call per decision step for a system cheap to propagate: an inference call costs far more
//! than a row, so this is what makes a round of an analytic drive fast on one thread too.
//!
//! A rollout's trajectory is handed to the planner with its plan ([`Proposal::propagated`]), so
//! a learned edge is propagated once. A rollout stops at the first state in the goal. For a
//! system that is not cheap to propagate (the Segway), it is also checked in the world as it
//! goes and stops before its first invalid decision step; it then gives back the robot's
//! stopping time ([`LearnedExpansion::backoff_steps`]), so that the edge does not end at speed
//! into the obstacle, and the edge is what is left. It is not checked again
//! ([`Proposal::checked`]). The analytic drives leave the check to the planner, which checks
//! only the edges it keeps.

use std::sync::{Arc, Mutex, PoisonError};

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{follow_local_goals, Plan, Pose2, Propagator, System, Trajectory};
use tread_plan::{
    reset_proposals, Expansion, ExpansionContext, Problem, Proposal, RoundItem, Track, TrackAim, Workers,
};
use tread_systems::Robot;

use crate::card::PolicyKind;
use crate::features::{goal_distance, plan_steps, ActionMap, FeatureBuilder};
use crate::{Policy, PolicyError, PolicyModel};

/// Where the first Blossom plan's local goal comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FirstGoal {
    /// φ pursued (the default of [`ExpansionConfig::RLC`]): a closed-loop rollout's goal is the
    /// field's pursuit goal ([`tread_core::LocalGoals::pursuit_goal`]) at the card's longest
    /// training goal distance, read again at every decision: φ followed from the robot's pose
    /// until it is that far away (kept to the middle of a narrow street by the medial-axis
    /// field). So a controller with inertia is never asked to arrive at a point it will pass
    /// (the second-order drive keeps 0.98 of its top speed toward a goal held ahead, 0.68 when
    /// it must reach goals 3 m apart). An SLC plan (one decision) goes toward φ as with
    /// [`FirstGoal::Informed`].
    Pursued,
    /// The informed local goal φ at the node (followed until it is at least the card's shortest
    /// training goal distance away), fixed for the plan: the paper's. A random goal where the
    /// problem has no field.
    Informed,
    /// A random local goal (the ablation's "Random Goal").
    Random,
}

/// What makes a plan, named `rlc`, `slc`, `random` or `bang` wherever it is read or written (a
/// card's `planner.later`, a run configuration's `expansion.first`/`later`, `--first`/`--later`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Controller {
    /// The RL policy, closed-loop toward the local goal (RLC).
    Rlc,
    /// The supervised plan predictor toward the local goal (SLC).
    Slc,
    /// A random control held for a random number of steps (no local goal).
    #[default]
    Random,
    /// A bang-bang control: a random corner of the control bounds (every control at its lower
    /// or upper limit) held for up to [`BANG_HOLD_FACTOR`] times the robot's longest random hold
    /// (no local goal). The tightest turns a robot has, held long enough to turn it round: what
    /// a robot that cannot stop or reverse needs to leave a pocket it faces into (dynobench's
    /// `unicycle1_v1`), and what neither a controller trained on point goals nor uniform random
    /// controls produce (docs/results.md, "Bang-bang later plans").
    Bang,
}

impl Controller {
    /// Every controller, in the order messages list them.
    pub const ALL: [Controller; 4] = [Controller::Rlc, Controller::Slc, Controller::Random, Controller::Bang];

    /// `rlc`, `slc`, `random` or `bang`.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Rlc => "rlc",
            Controller::Slc => "slc",
            Controller::Random => "random",
            Controller::Bang => "bang",
        }
    }

    /// The controller named `name`; `None` for another name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == name)
    }

    /// The names, comma-separated, for messages (`rlc, slc, random, bang`).
    pub fn names() -> String {
        Self::ALL.map(Controller::name).join(", ")
    }
}

/// How many times the robot's longest random hold (`tread:hold_steps`) a bang-bang control
/// ([`Controller::Bang`]) may be held: for dynobench's unicycles 60 steps, 6 s at 0.5 rad/s, a
/// turn of 3 rad, so that one edge nearly turns the robot round at its least speed (the
/// reference solution of `unicycle1_v1/kink_0` holds one corner for 6 s).
pub const BANG_HOLD_FACTOR: u32 = 3;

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
        ExpansionConfig { first_goal: FirstGoal::Pursued, first: Controller::Rlc, later: Controller::Rlc };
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
                    FirstGoal::Pursued => "pursued",
                    FirstGoal::Informed => "informed",
                    FirstGoal::Random => "randgoal",
                },
                c.first.name(),
                c.later.name()
            ),
        }
    }

    fn uses(&self, c: Controller) -> bool {
        self.first == c || self.later == c
    }
}

/// A policy with everything needed to run it on one robot.
struct Learned {
    /// The session of the planner's own thread (one node's Blossom in lockstep).
    main: Session,
    map: ActionMap,
    tolerance_m: f64,
    goal_distance_m: [f64; 2],
    heading_weight: Option<f64>,
    decision_steps: u32,
    plan_max_steps: u32,
    /// One session per planner thread, for rollouts that run on the threads (simulators, and
    /// the Blossoms of a round).
    sessions: Vec<Mutex<Session>>,
    /// The robot, for the sessions' feature builders.
    robot: Robot,
}

/// An inference session of one planner thread, with its own feature scratch, input and output,
/// and the rows of its batch.
struct Session {
    policy: Policy,
    features: FeatureBuilder,
    input: Vec<f32>,
    outputs: Vec<f32>,
    batch: Vec<usize>,
}

impl Session {
    fn new(model: &PolicyModel, robot: &Robot) -> Result<Session, PolicyError> {
        let features = FeatureBuilder::new(model.card(), robot, model.label())?;
        Ok(Session { policy: model.session()?, features, input: Vec::new(), outputs: Vec::new(), batch: Vec::new() })
    }

    /// Runs the features of the jobs in `batch` through the policy into `outputs`; on failure
    /// counts it and returns false.
    fn infer(&mut self, jobs: &[Job], system: &dyn System, failures: &mut u64) -> bool {
        let n = self.features.len();
        self.input.resize(self.batch.len() * n, 0.0);
        for (row, &j) in self.batch.iter().enumerate() {
            let job = &jobs[j];
            let pose = system.pose(&job.state);
            if let Err(e) = self.features.write(&job.state, &pose, &job.goal, &mut self.input[row * n..(row + 1) * n]) {
                tracing::warn!("policy input: {e}");
                *failures += 1;
                return false;
            }
        }
        match self.policy.run(&self.input, self.batch.len()) {
            Ok(out) => {
                self.outputs.clear();
                self.outputs.extend_from_slice(out);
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

    /// One Blossom's rollouts of controller `which` in lockstep: one batched inference per
    /// decision step for all of them, then each job's step (`step_all` steps the deciding ones).
    #[allow(clippy::too_many_arguments, reason = "a lockstep's inputs, all borrowed")]
    fn lockstep(
        &mut self,
        jobs: &mut [Job],
        which: Controller,
        r: RolloutParams,
        map: &ActionMap,
        problem: &Problem,
        failures: &mut u64,
        mut step_all: impl FnMut(&mut [Job]),
    ) {
        let sys = &*problem.system;
        let dim = sys.control_bounds().dim();
        let m = self.policy.card().onnx.output_dim;
        // one inference per decision step for the whole Blossom; at most max_steps of them
        for _ in 0..=r.max_steps {
            self.batch.clear();
            for (i, job) in jobs.iter_mut().enumerate() {
                if job.active && job.controller == which {
                    job.pursue(r, problem);
                    self.batch.push(i);
                }
            }
            if self.batch.is_empty() {
                break;
            }
            let ok = self.infer(jobs, sys, failures);
            for (row, &j) in self.batch.iter().enumerate() {
                let job = &mut jobs[j];
                if !ok {
                    job.active = false;
                    continue;
                }
                job.raw.resize(dim, 0.0);
                job.decide(&self.outputs[row * m..(row + 1) * m], r, map);
                job.deciding = true;
            }
            step_all(jobs);
            for job in jobs.iter_mut().filter(|j| j.deciding) {
                job.deciding = false;
                if job.finished(r, sys) {
                    job.active = false;
                }
            }
        }
    }
}

/// What a rollout on a thread needs to know of its controller.
#[derive(Clone, Copy)]
struct RolloutParams {
    slc: bool,
    /// How far (m) a pursued goal is followed along φ: the card's longest training distance.
    lookahead_m: f64,
    tolerance_m: f64,
    decision_steps: u32,
    plan_max_steps: u32,
    max_steps: u32,
    /// Planner steps a rollout cut before an obstacle gives back (see
    /// [`LearnedExpansion::backoff_steps`]).
    backoff_steps: u32,
    /// A controller trained on pose goals: metres per radian of heading error in its goal
    /// distance (`None`: its goals are points).
    heading_weight: Option<f64>,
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
        Ok(Learned {
            main: Session::new(model, robot)?,
            map: ActionMap::new(card, &*robot.system),
            tolerance_m: card.goal.tolerance_m,
            goal_distance_m: card.goal.distance_m,
            heading_weight: card.goal.heading_weight,
            decision_steps: card.decision.steps.max(1),
            plan_max_steps: card.plan.as_ref().map_or(1, |p| p.duration_steps[1]),
            sessions: Vec::new(),
            robot: robot.clone(),
        })
    }

    /// Opens sessions until there is one for each of `threads` threads.
    fn sessions_for(&mut self, threads: usize) -> Result<(), PolicyError> {
        while self.sessions.len() < threads {
            let session = Session::new(self.main.policy.model(), &self.robot)?;
            self.sessions.push(Mutex::new(session));
        }
        Ok(())
    }

    fn rollout_params(&self, which: Controller, max_steps: u32, backoff_steps: u32) -> RolloutParams {
        RolloutParams {
            slc: which == Controller::Slc,
            lookahead_m: self.goal_distance_m[1],
            tolerance_m: self.tolerance_m,
            decision_steps: self.decision_steps,
            plan_max_steps: self.plan_max_steps,
            max_steps,
            backoff_steps,
            heading_weight: self.heading_weight,
        }
    }
}

/// The local goal `g` as the pose a controller trained on pose goals is asked to reach from
/// `from` (a point-goal controller ignores the heading, and none is computed for it): the
/// problem's goal pose where `g` is its position; else heading along the field from `g` (toward
/// φ at `g`), the way on after it; else the bearing from `from` to `g`.
fn local_goal_pose(problem: &Problem, from: &Pose2, g: [f64; 2], heading_weight: Option<f64>) -> Pose2 {
    if heading_weight.is_none() {
        return Pose2::new(g[0], g[1], 0.0);
    }
    if let Some(goal) = &problem.pose_goal {
        if (g[0] - goal.x).hypot(g[1] - goal.y) < 1e-9 {
            return Pose2::new(g[0], g[1], goal.theta);
        }
    }
    let bearing = (g[1] - from.y).atan2(g[0] - from.x);
    let onward = problem.local_goals.as_ref().and_then(|f| f.local_goal(&Pose2::new(g[0], g[1], bearing)));
    let heading = match onward {
        Some(n) if (n[0] - g[0]).hypot(n[1] - g[1]) > 1e-9 => (n[1] - g[1]).atan2(n[0] - g[0]),
        _ => bearing,
    };
    Pose2::new(g[0], g[1], heading)
}

/// One plan under construction: its rollout so far, this decision step's control, and the
/// buffers of its propagation (a job runs on any of the planner's threads).
#[derive(Debug, Clone, Default)]
struct Job {
    /// The local goal (its heading read only by a controller trained on pose goals).
    goal: Pose2,
    /// Whether its goal is φ pursued (read again at each decision).
    pursued: bool,
    /// Whether its goal is `track`'s carrot, `track_lookahead_m` ahead (read at each decision,
    /// the first included: [`Expansion::drive_along`]).
    tracking: bool,
    track: Track,
    track_lookahead_m: f64,
    /// The least distance of the tracking goal ([`TrackAim::reach`], m).
    track_aim_m: f64,
    state: Vec<f64>,
    steps: u32,
    active: bool,
    controller: Controller,
    /// The plan and its trajectory so far.
    proposal: Proposal,
    /// Whether it takes part in this decision step, with which control and for how long.
    deciding: bool,
    raw: Vec<f64>,
    decide_steps: u32,
    /// Set by the step: whether the propagation (and the check) succeeded, whether the check
    /// failed (the rollout met an obstacle), and whether the rollout entered the goal.
    ok: bool,
    hit: bool,
    in_goal: bool,
    /// Inference failures of its rollout on a thread (it then stops).
    failures: u64,
    /// The first failure's message, for the warning.
    failure: Option<String>,
    step_plan: Plan,
    chunk: Trajectory,
    scratch: Vec<f64>,
}

impl Job {
    /// The whole closed-loop rollout of the job on one thread, with that thread's session: one
    /// inference of one row per decision step, so that its floats do not depend on the other
    /// rollouts or on the number of threads.
    #[allow(clippy::too_many_arguments, reason = "a rollout's inputs, all borrowed")]
    fn rollout(
        &mut self,
        propagator: &mut dyn Propagator,
        session: &mut Session,
        r: RolloutParams,
        map: &ActionMap,
        problem: &Problem,
        check: bool,
    ) {
        let sys = &*problem.system;
        let dim = sys.control_bounds().dim();
        self.raw.resize(dim, 0.0);
        while self.steps < r.max_steps {
            self.pursue(r, problem);
            let n = session.features.len();
            session.input.resize(n, 0.0);
            let pose = sys.pose(&self.state);
            if let Err(e) = session.features.write(&self.state, &pose, &self.goal, &mut session.input) {
                self.fail(format!("policy input: {e}"));
                return;
            }
            let out = match session.policy.run(&session.input, 1) {
                Ok(out) => out,
                Err(e) => {
                    self.fail(e.to_string());
                    return;
                }
            };
            self.decide(out, r, map);
            self.step(propagator, map, problem, check);
            if self.finished(r, sys) {
                if self.hit {
                    self.back_off(r.backoff_steps);
                }
                return;
            }
        }
    }

    /// A pursued job's goal, read again from φ at its pose (after its first decision, whose goal
    /// was read at the node).
    fn pursue(&mut self, r: RolloutParams, problem: &Problem) {
        if self.tracking {
            let pose = problem.system.pose(&self.state);
            if let Some(mut g) = self.track.carrot([pose.x, pose.y], self.track_lookahead_m) {
                let heading = if r.heading_weight.is_some() {
                    // along the track at the carrot, or the bearing to its end
                    let on = self.track.point_at(self.track.progress_m() + self.track_lookahead_m + 0.1);
                    if (on[0] - g[0]).hypot(on[1] - g[1]) > 1e-9 {
                        (on[1] - g[1]).atan2(on[0] - g[0])
                    } else {
                        (g[1] - pose.y).atan2(g[0] - pose.x)
                    }
                } else {
                    0.0
                };
                let d = (g[0] - pose.x).hypot(g[1] - pose.y);
                if d < self.track_aim_m && d > 1e-9 {
                    let k = self.track_aim_m / d;
                    g = [pose.x + k * (g[0] - pose.x), pose.y + k * (g[1] - pose.y)];
                }
                self.goal = Pose2::new(g[0], g[1], heading);
            }
            return;
        }
        if self.pursued && self.steps > 0 {
            if let Some(f) = problem.local_goals.as_ref() {
                let pose = problem.system.pose(&self.state);
                if let Some(g) = f.pursuit_goal(&pose, r.lookahead_m) {
                    self.goal = local_goal_pose(problem, &pose, g, r.heading_weight);
                }
            }
        }
    }

    /// Takes the policy's output row as this decision's control and duration.
    fn decide(&mut self, out: &[f32], r: RolloutParams, map: &ActionMap) {
        let dim = self.raw.len();
        map.control(&out[..dim], &mut self.raw);
        self.decide_steps =
            if r.slc { plan_steps(out[dim], r.plan_max_steps) } else { r.decision_steps.min(r.max_steps - self.steps) };
    }

    /// Whether the rollout ends after the step just taken: an SLC plan is one decision; a
    /// controller's ends when invalid, in the goal, at its local goal or at its step budget.
    fn finished(&self, r: RolloutParams, sys: &dyn System) -> bool {
        let reached = goal_distance(&sys.pose(&self.state), &self.goal, r.heading_weight) <= r.tolerance_m;
        r.slc || !self.ok || self.in_goal || reached || self.steps >= r.max_steps
    }

    /// Drops the last `steps` planner steps of the rollout (all of it when shorter).
    fn back_off(&mut self, steps: u32) {
        let keep = self.proposal.plan.total_steps().saturating_sub(u64::from(steps));
        self.proposal.plan.truncate_steps(keep);
        self.proposal.traj.truncate(keep as usize + 1);
    }

    fn fail(&mut self, message: String) {
        self.failures += 1;
        self.failure.get_or_insert(message);
    }

    /// Holds the raw control for `decide_steps` planner steps from the job's state (re-saturated
    /// every step when the action map saturates), appending to the plan and its trajectory.
    /// With `check`, a chunk that is invalid in the world is not appended and ends the job.
    fn step(&mut self, propagator: &mut dyn Propagator, map: &ActionMap, problem: &Problem, check: bool) {
        let sys = &*problem.system;
        let chunks = if map.saturates() { self.decide_steps } else { 1 };
        let per = if map.saturates() { 1 } else { self.decide_steps };
        self.ok = true;
        for _ in 0..chunks {
            self.scratch.clear();
            self.scratch.extend_from_slice(&self.raw);
            map.saturate(&self.state, &mut self.scratch);
            self.step_plan.clear();
            self.step_plan.push(&self.scratch, per);
            if propagator.propagate(&self.state, &self.step_plan, &mut self.chunk).is_err() {
                self.ok = false;
                return;
            }
            // with a goal pose the region is where finishing is tried, not a goal: a rollout drives
            // on through it (as the planner does not cut edges there)
            let entry = match problem.pose_goal {
                None => (1..self.chunk.len()).find(|&i| problem.goal.contains(&sys.pose(self.chunk.state(i)))),
                Some(_) => None,
            };
            if check {
                if let Some(bad) = problem.validity.first_invalid(sys, &self.chunk) {
                    if entry.is_none_or(|e| bad <= e) {
                        self.ok = false;
                        self.hit = true;
                        return;
                    }
                }
            }
            self.proposal.traj.continue_with(&self.chunk);
            self.proposal.plan.push(&self.scratch, per);
            self.steps += per;
            self.state.clear();
            self.state.extend_from_slice(self.chunk.last().expect("propagation records states"));
            if entry.is_some() {
                self.in_goal = true;
                return;
            }
        }
    }
}

/// Consecutive nodes of a round whose Blossoms share a thread (and, for a system cheap to
/// propagate, one inference call per decision step: [`ROUND_BATCH`]): their jobs in the nodes'
/// order, and the inference failures of their rollouts.
#[derive(Debug, Default)]
struct Group {
    /// The jobs; the first `len` are this round's (the rest keep their buffers for later rounds).
    jobs: Vec<Job>,
    len: usize,
    failures: u64,
}

/// How many consecutive nodes of a round roll their Blossoms out together, in lockstep with one
/// inference call per decision step for all their rollouts, for a system cheap to propagate (the
/// analytic drives). An inference call has a fixed cost that dwarfs a row's (the first-order
/// SAC policy: 5.0 µs for one Blossom's 5 rows, 6.6 µs for 40, 15.4 µs for 160; `cargo bench -p
/// tread-policy --bench inference`), so a round batches across its nodes. The batches are fixed
/// by the round, never by the threads (a batch runs whole on one thread), so the floats the
/// policy returns, and the tree, do not depend on the number of threads. A simulator's rollouts
/// run whole, one row per call, a node's Blossom per thread.
pub const ROUND_BATCH: usize = 16;

/// The learned Blossom expansion. One per planner thread (it owns inference sessions).
pub struct LearnedExpansion {
    name: String,
    cfg: ExpansionConfig,
    rlc: Option<Learned>,
    slc: Option<Learned>,
    system: Arc<dyn System>,
    hold_steps: (u32, u32),
    max_steps: u32,
    backoff_steps: u32,
    jobs: Vec<Job>,
    /// The jobs of one node's Blossom; the first `jobs_len` are this expansion's.
    jobs_len: usize,
    /// A round's Blossoms, one group of jobs per [`ROUND_BATCH`] nodes (per node for a simulator).
    groups: Vec<Group>,
    control: Vec<f64>,
    failures: u64,
    warned_no_field: bool,
    /// The job and propagator of [`Expansion::drive_toward`].
    drive: Job,
    drive_propagator: Option<Box<dyn Propagator>>,
}

/// A random control held for a random number of steps in `hold` (inclusive).
fn random_plan(system: &dyn System, hold: (u32, u32), rng: &mut ChaCha8Rng, control: &mut [f64], plan: &mut Plan) {
    system.control_bounds().sample_into(rng, control);
    let lo = hold.0.max(1);
    plan.push(control, rng.random_range(lo..=hold.1.max(lo)));
}

/// A bang-bang control ([`Controller::Bang`]): a corner of the control bounds, held for a number
/// of steps drawn uniformly from `hold.0..=BANG_HOLD_FACTOR * hold.1`.
fn bang_plan(system: &dyn System, hold: (u32, u32), rng: &mut ChaCha8Rng, control: &mut [f64], plan: &mut Plan) {
    system.control_bounds().sample_corner_into(rng, control);
    let lo = hold.0.max(1);
    plan.push(control, rng.random_range(lo..=hold.1.saturating_mul(BANG_HOLD_FACTOR).max(lo)));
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
            let m =
                m.ok_or_else(|| PolicyError::card(c.name(), "this expansion needs that policy, and none was given"))?;
            Learned::new(m, robot, kind).map(Some)
        };
        let rlc = need(rlc, Controller::Rlc, PolicyKind::Controller)?;
        let slc = need(slc, Controller::Slc, PolicyKind::Plan)?;
        let sys = robot.system.clone();
        // a rollout checked as it goes (a simulator) is cut before an obstacle: see
        // `backoff_steps`
        let backoff_steps = if sys.cheap_to_propagate() {
            0
        } else {
            tread_plan::kit::stopping_steps(&*sys, robot.hold_steps.1.max(1))
        };
        Ok(LearnedExpansion {
            name: cfg.name(),
            cfg,
            rlc,
            slc,
            control: vec![0.0; sys.control_bounds().dim()],
            system: sys,
            hold_steps: robot.hold_steps,
            max_steps: robot.hold_steps.1.max(1),
            backoff_steps,
            jobs: Vec::new(),
            jobs_len: 0,
            groups: Vec::new(),
            failures: 0,
            warned_no_field: false,
            drive: Job::default(),
            drive_propagator: None,
        })
    }

    /// Planner steps a rollout gives back when it meets an obstacle: the robot's stopping time
    /// ([`tread_plan::kit::stopping_steps`]) for a system checked as it goes (a simulator), 0 for
    /// the analytic drives (their edges are checked whole by the planner, never cut). A rollout
    /// cut at its last valid decision step ends at speed toward the obstacle, a state from which
    /// every control collides; one stopping time earlier its end can still brake or turn.
    pub fn backoff_steps(&self) -> u32 {
        self.backoff_steps
    }

    /// Inference calls that failed (their plans fell back to random controls).
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// A random local goal around `pose` as training draws them: distance uniform in `range`,
    /// bearing uniform, and for a controller trained on pose goals a heading uniform too.
    fn random_goal(pose: &Pose2, range: [f64; 2], pose_goals: bool, rng: &mut ChaCha8Rng) -> Pose2 {
        use std::f64::consts::PI;
        let r = rng.random_range(range[0]..range[1]);
        let a = rng.random_range(-PI..PI);
        let heading = if pose_goals { rng.random_range(-PI..PI) } else { 0.0 };
        Pose2::new(pose.x + r * a.cos(), pose.y + r * a.sin(), heading)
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
        out: &mut Vec<Proposal>,
    ) {
        let mut jobs = std::mem::take(&mut self.jobs);
        if jobs.len() < k {
            jobs.resize_with(k, Job::default);
        }
        self.set_up(&mut jobs[..k], ctx, state, rng, out);
        self.jobs = jobs;
        self.jobs_len = k;
        // a simulator's rollouts are checked as they go, and run whole on the planner's threads
        // (see the module's documentation)
        let check = !self.system.cheap_to_propagate();
        if check {
            self.roll_out_on_threads(ctx);
        } else {
            self.roll_out_in_lockstep(ctx);
        }
        let mut jobs = std::mem::take(&mut self.jobs);
        self.hand_over(&mut jobs[..k], check, rng, out);
        self.jobs = jobs;
    }

    /// The round's Blossoms set up in order (what they draw from `rng`), then rolled out on the
    /// threads, a group of nodes' Blossoms on one: for a system cheap to propagate, the
    /// [`ROUND_BATCH`] nodes of a group in lockstep with that thread's session, one inference
    /// call per decision step for all their rollouts; for a simulator, a node's Blossom, each
    /// rollout whole. No float depends on the threads. Then handed over in order.
    fn propose_round(&mut self, problem: &Problem, workers: &Workers, round: &mut [RoundItem], rng: &mut ChaCha8Rng) {
        if round.len() < 2 || self.rlc.is_none() && self.slc.is_none() {
            for item in round.iter_mut().filter(|i| i.k > 0) {
                self.propose(&item.context(problem, workers), &item.state, item.k, rng, &mut item.out);
            }
            return;
        }
        let check = !self.system.cheap_to_propagate();
        let per = if check { 1 } else { ROUND_BATCH };
        let groups = round.len().div_ceil(per);
        if self.groups.len() < groups {
            self.groups.resize_with(groups, Group::default);
        }
        for (g, items) in round.chunks_mut(per).enumerate() {
            let mut jobs = std::mem::take(&mut self.groups[g].jobs);
            let len: usize = items.iter().map(|i| i.k).sum();
            if jobs.len() < len {
                jobs.resize_with(len, Job::default);
            }
            let mut at = 0;
            for item in items.iter_mut().filter(|i| i.k > 0) {
                let ctx = item.context(problem, workers);
                self.set_up(&mut jobs[at..at + item.k], &ctx, &item.state, rng, &mut item.out);
                at += item.k;
            }
            self.groups[g].jobs = jobs;
            self.groups[g].len = len;
        }
        self.roll_out_groups(problem, workers, groups);
        for (g, items) in round.chunks_mut(per).enumerate() {
            let mut jobs = std::mem::take(&mut self.groups[g].jobs);
            let mut at = 0;
            for item in items.iter_mut().filter(|i| i.k > 0) {
                self.hand_over(&mut jobs[at..at + item.k], check, rng, &mut item.out);
                at += item.k;
            }
            self.groups[g].jobs = jobs;
        }
    }

    fn drive_toward(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        goal: &Pose2,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        self.drive(ctx, state, max_steps, false, out, |job, _| {
            job.goal = *goal;
            job.tracking = false;
        })
    }

    fn drive_along(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        track: &Track,
        aim: TrackAim,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        if track.points().is_empty() || aim.lookahead.is_nan() || aim.lookahead <= 0.0 || aim.reach.is_nan() {
            return false;
        }
        self.drive(ctx, state, max_steps, true, out, |job, learned| {
            job.track.clone_from(track);
            job.track.restart();
            let reach = learned.goal_distance_m[1];
            // never within the controller's tolerance of its carrot before the track's end
            job.track_lookahead_m = (aim.lookahead.min(4.0) * reach).max(2.0 * learned.tolerance_m);
            job.track_aim_m = aim.reach.clamp(0.0, 1.0) * reach;
            job.tracking = true;
        })
    }
}

impl LearnedExpansion {
    /// The one closed-loop drive of [`Expansion::drive_toward`] and [`Expansion::drive_along`]:
    /// the RLC from `state` for at most `max_steps` steps on the first session, its goal set by
    /// `aim`, checking the world as it goes when `check`; the plan and its propagation go to
    /// `out`. Returns whether it drove (`false` without an RLC).
    fn drive(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        max_steps: u32,
        check: bool,
        out: &mut Proposal,
        aim: impl FnOnce(&mut Job, &Learned),
    ) -> bool {
        let Some(learned) = self.rlc.as_mut() else { return false };
        if max_steps == 0 || learned.sessions_for(1).is_err() {
            return false;
        }
        let dim = self.system.control_bounds().dim();
        let job = &mut self.drive;
        std::mem::swap(&mut job.proposal, out);
        job.proposal.clear(dim);
        job.proposal.traj.reset(self.system.state_dim(), self.system.step_secs());
        job.proposal.traj.push(state);
        if job.step_plan.control_dim() != dim {
            job.step_plan = Plan::new(dim);
        }
        aim(job, learned);
        job.pursued = false;
        job.controller = Controller::Rlc;
        job.state.clear();
        job.state.extend_from_slice(state);
        job.steps = 0;
        job.active = true;
        job.in_goal = false;
        job.hit = false;
        job.ok = true;
        let r = learned.rollout_params(Controller::Rlc, max_steps, 0);
        let propagator = self.drive_propagator.get_or_insert_with(|| self.system.propagator());
        {
            let mut session = learned.sessions[0].lock().unwrap_or_else(PoisonError::into_inner);
            job.rollout(&mut **propagator, &mut session, r, &learned.map, ctx.problem, check);
        }
        job.active = false;
        job.tracking = false;
        self.failures += std::mem::take(&mut job.failures);
        job.failure = None;
        std::mem::swap(&mut job.proposal, out);
        out.propagated = true;
        out.checked = check;
        !out.plan.is_empty()
    }

    /// Sets `jobs` up for as many plans out of `state` (the proposals' buffers moved from `out`
    /// into them): each one's controller and local goal, and random controls for the random ones
    /// (drawn from `rng`).
    fn set_up(
        &mut self,
        jobs: &mut [Job],
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Proposal>,
    ) {
        let dim = self.system.control_bounds().dim();
        let (state_dim, step_secs) = (self.system.state_dim(), self.system.step_secs());
        reset_proposals(out, jobs.len(), dim);
        for (i, job) in jobs.iter_mut().enumerate() {
            // the job works on the proposal's buffers; they go back to `out` at the end
            std::mem::swap(&mut job.proposal, &mut out[i]);
            // the informed plan only on a node's first expansion: a deterministic controller toward
            // the same φ goal would repeat the same edge on every later one
            let informed_slot = i == 0 && ctx.first_expansion;
            let c = if informed_slot { self.cfg.first } else { self.cfg.later };
            if job.step_plan.control_dim() != dim {
                job.step_plan = Plan::new(dim);
            }
            job.controller = c;
            job.active = false;
            job.deciding = false;
            job.in_goal = false;
            job.hit = false;
            job.steps = 0;
            let learned = match c {
                Controller::Rlc => self.rlc.as_ref(),
                Controller::Slc => self.slc.as_ref(),
                Controller::Random | Controller::Bang => None,
            };
            let Some(learned) = learned else {
                let draw = if c == Controller::Bang { bang_plan } else { random_plan };
                draw(&*self.system, self.hold_steps, rng, &mut self.control, &mut job.proposal.plan);
                continue;
            };
            // an SLC plan is one decision: toward φ, as the paper's
            let goal = match self.cfg.first_goal {
                FirstGoal::Pursued if c == Controller::Slc => FirstGoal::Informed,
                g => g,
            };
            if informed_slot && goal != FirstGoal::Random && ctx.problem.local_goals.is_none() && !self.warned_no_field
            {
                tracing::warn!(
                    "{}: the problem has no local-goal field (Problem::local_goals), so the first plan \
                     goes toward random goals; tread::Setup sets the field up",
                    self.name
                );
                self.warned_no_field = true;
            }
            let reach = match goal {
                FirstGoal::Pursued => learned.goal_distance_m[1],
                _ => learned.goal_distance_m[0],
            };
            let informed = if informed_slot && goal != FirstGoal::Random {
                ctx.problem.local_goals.as_ref().and_then(|f| match goal {
                    FirstGoal::Pursued => f.pursuit_goal(&ctx.pose, reach),
                    _ => follow_local_goals(&**f, &ctx.pose, reach),
                })
            } else {
                None
            };
            job.pursued = informed.is_some() && goal == FirstGoal::Pursued;
            job.goal = match informed {
                Some(g) => local_goal_pose(ctx.problem, &ctx.pose, g, learned.heading_weight),
                None => LearnedExpansion::random_goal(
                    &ctx.pose,
                    learned.goal_distance_m,
                    learned.heading_weight.is_some(),
                    rng,
                ),
            };
            job.state.clear();
            job.state.extend_from_slice(state);
            job.proposal.traj.reset(state_dim, step_secs);
            job.proposal.traj.push(state);
            job.active = true;
        }
    }

    /// Hands the jobs' plans back to `out`: a rollout's with its trajectory (`checked` when it
    /// was checked as it went), random controls (from `rng`) where inference failed.
    fn hand_over(&mut self, jobs: &mut [Job], check: bool, rng: &mut ChaCha8Rng, out: &mut [Proposal]) {
        for (job, slot) in jobs.iter_mut().zip(out.iter_mut()) {
            let p = &mut job.proposal;
            if p.plan.is_empty() {
                // inference failed, or invalid at once: random controls, for the planner to propagate
                random_plan(&*self.system, self.hold_steps, rng, &mut self.control, &mut p.plan);
            } else if matches!(job.controller, Controller::Rlc | Controller::Slc) {
                p.propagated = true;
                p.checked = check;
            }
            std::mem::swap(p, slot);
        }
    }

    /// The first `n` groups' rollouts, a group (see [`Group`]) on one thread with that thread's
    /// session.
    fn roll_out_groups(&mut self, problem: &Problem, workers: &Workers, n: usize) {
        let check = !self.system.cheap_to_propagate();
        for which in [Controller::Slc, Controller::Rlc] {
            let learned = match which {
                Controller::Slc => self.slc.as_mut(),
                _ => self.rlc.as_mut(),
            };
            let Some(learned) = learned else { continue };
            if let Err(e) = learned.sessions_for(workers.coarse_threads()) {
                if self.failures == 0 {
                    tracing::warn!("{e}; falling back to random controls");
                }
                self.failures += 1;
                for g in &mut self.groups[..n] {
                    g.jobs[..g.len].iter_mut().filter(|j| j.controller == which).for_each(|j| j.active = false);
                }
                continue;
            }
            let r = learned.rollout_params(which, self.max_steps, self.backoff_steps);
            let (map, sessions) = (&learned.map, &learned.sessions);
            workers.for_each_coarse(&mut self.groups[..n], |thread, propagator, g| {
                let mut session = sessions[thread].lock().unwrap_or_else(PoisonError::into_inner);
                let jobs = &mut g.jobs[..g.len];
                if check {
                    for job in jobs.iter_mut().filter(|j| j.active && j.controller == which) {
                        job.rollout(propagator, &mut session, r, map, problem, true);
                        job.active = false;
                    }
                } else {
                    session.lockstep(jobs, which, r, map, problem, &mut g.failures, |jobs| {
                        for job in jobs.iter_mut().filter(|j| j.deciding) {
                            job.step(propagator, map, problem, false);
                        }
                    });
                }
            });
            for g in &mut self.groups[..n] {
                self.failures += std::mem::take(&mut g.failures);
                for job in &mut g.jobs[..g.len] {
                    if let Some(message) = job.failure.take() {
                        if self.failures == 0 {
                            tracing::warn!("{message}; falling back to random controls");
                        }
                    }
                    self.failures += std::mem::take(&mut job.failures);
                }
            }
        }
    }

    /// Each active job's whole rollout on one of the planner's threads, with that thread's
    /// session.
    fn roll_out_on_threads(&mut self, ctx: &ExpansionContext<'_>) {
        for which in [Controller::Slc, Controller::Rlc] {
            let learned = match which {
                Controller::Slc => self.slc.as_mut(),
                _ => self.rlc.as_mut(),
            };
            let Some(learned) = learned else { continue };
            if let Err(e) = learned.sessions_for(ctx.workers.threads()) {
                if self.failures == 0 {
                    tracing::warn!("{e}; falling back to random controls");
                }
                self.failures += 1;
                continue;
            }
            let r = learned.rollout_params(which, self.max_steps, self.backoff_steps);
            let (map, sessions, problem) = (&learned.map, &learned.sessions, ctx.problem);
            ctx.workers.for_each_on(&mut self.jobs[..self.jobs_len], |thread, propagator, job| {
                if job.active && job.controller == which {
                    let mut session = sessions[thread].lock().unwrap_or_else(PoisonError::into_inner);
                    job.rollout(propagator, &mut session, r, map, problem, true);
                    job.active = false;
                }
            });
            for job in &mut self.jobs[..self.jobs_len] {
                if let Some(message) = job.failure.take() {
                    if self.failures == 0 {
                        tracing::warn!("{message}; falling back to random controls");
                    }
                }
                self.failures += std::mem::take(&mut job.failures);
            }
        }
    }

    /// The rollouts in lockstep: one batched inference per decision step for all of them, then
    /// each job's step (on the planner's threads, which for a cheap system is the calling one).
    fn roll_out_in_lockstep(&mut self, ctx: &ExpansionContext<'_>) {
        for which in [Controller::Slc, Controller::Rlc] {
            let learned = match which {
                Controller::Slc => self.slc.as_mut(),
                _ => self.rlc.as_mut(),
            };
            let Some(learned) = learned else { continue };
            let r = learned.rollout_params(which, self.max_steps, self.backoff_steps);
            let (map, problem) = (&learned.map, ctx.problem);
            learned.main.lockstep(
                &mut self.jobs[..self.jobs_len],
                which,
                r,
                map,
                problem,
                &mut self.failures,
                |jobs| {
                    ctx.workers.for_each(jobs, |propagator, job| {
                        if job.deciding {
                            job.step(propagator, map, problem, false);
                        }
                    });
                },
            );
        }
    }
}
