//! The anytime optimiser of solutions: tightening, shortcuts and pursuits, by forward
//! propagation only.
//!
//! A solution the tree found keeps its detours: a weave between two branches, a late turn, a
//! slow stretch. [`Optimiser`] takes the best solution as a flat sequence of controls (one per
//! step). For a system cheap to propagate it first tightens it (the `tighten` module: the plan,
//! or window by window, in fewer steps by Levenberg–Marquardt over every control; see
//! [`TightenParams`]). Then, round after round, it picks a window of it, from the state after step `i` to the
//! state after step `j`, and asks the [`Finisher`]'s Levenberg–Marquardt to reach the state at
//! `j` from the state at `i` in fewer steps, starting from the window's own controls squeezed
//! in time. When it does (to [`OptimiserParams::connect_tolerance`] in the weighted distance of
//! the whole state), the rest of the solution is replayed unchanged from the new state, and the
//! whole plan is kept only if the replay from the start is valid by the problem's exact check,
//! ends in the goal (region or pose) and costs less by the problem's cost. So a result is
//! never worse nor invalid, for every system: no steering function and no derivatives are
//! needed.
//!
//! A window must end at the whole state the plan had there, or the rest of the plan, replayed
//! open-loop, goes elsewhere. A first-order drive's state is its pose, and its windows join
//! exactly; a second-order drive's must match its track speeds too, and a simulator's tail
//! replays from a state whose speeds and contacts differ. So toward a goal region the optimiser
//! also **pursues** (every other round for a state with speeds, every round for a simulator,
//! with a controller): the controller re-drives the whole rest of the solution from one of its
//! states, closed-loop, its local goal a carrot on the rest of the solution's path
//! ([`Expansion::drive_along`], a [`Track`]), and the plan is kept when it enters the goal in
//! fewer steps. The carrot cuts corners and straightens weaves, nothing has to join the old plan
//! again, and a pursuit kept gives a smoother path for the next one to cut.
//!
//! A pursuit follows the solution's own way, and the tree's first ways are seldom the shortest.
//! With routes on the problem ([`Problem::routes`]: the facade gives every optimised run the
//! world's routes, Theta\* paths that keep a margin off the walls) the optimiser also drives
//! **route pursuits**: the controller from one of the solution's states (or the start) along a
//! route to the goal, which may take other streets; kept, like a pursuit, when it enters the
//! goal in fewer steps. Its carrot is shorter and pushed out to the controller's reach
//! ([`TrackAim`]), as a route was never driven: the near carrot keeps the drive on it round the
//! corners, the far goal keeps a controller trained to stop at its goal at speed.
//!
//! Why LM, not iLQR or CEM over the whole plan: the cost is time (or a cost map's integral of
//! it) and the durations are whole steps, so the gain is in removing steps, which a
//! fixed-horizon optimiser cannot do (tightening removes them one cut at a time, each cut a
//! fixed-horizon least-squares problem); a window's connection is a small least-squares problem
//! (3 to 5 residuals) the finisher already solves, its failures cost one window's rollouts,
//! and each success shortens the plan where the detour is. The windows are drawn by the run's
//! seeded generator, and the optimiser's work is counted in propagation steps, so the same
//! seed gives the same solution.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Propagator, Trajectory};

use crate::expansion::{Expansion, ExpansionContext, Proposal, Track, TrackAim};
use crate::finish::{Finisher, FinisherParams, GoalPose};
use crate::problem::Problem;
use crate::tighten::{Guess, TightenParams, Tightener};
use crate::workers::Workers;

/// What the optimiser's long shortcuts drive with: the planner's expansion (its goal-reaching
/// controller, [`Expansion::drive_toward`]) and threads.
pub struct Connector<'a> {
    /// The planner's expansion.
    pub expansion: &'a mut dyn Expansion,
    /// The planner's threads.
    pub workers: &'a Workers,
}

/// The optimiser's settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OptimiserParams {
    /// The optimiser's work per unit of the tree's: it may take this many propagation steps
    /// for each step of the tree's edges, and works between the planner's iterations while
    /// within it. Counted, not timed, so that the same seed gives the same solution.
    /// `None`: [`Optimiser::new`] takes 1 for a simulator (a step is most of what a tree's
    /// step costs) and 32 for a system cheap to propagate (whose tree steps cost far more than
    /// a bare step: nearest neighbours, collision checks, inference; 32 did better than 8 on
    /// the first-order drive's city runs, see docs/results.md).
    pub steps_per_tree_step: Option<f64>,
    /// Steps of allowance each step of a round that made the solution cheaper earns back: the
    /// optimiser works on past its share while at least `1 / refund` of its work pays (by
    /// steps, over the run), and falls back to the share when it stops paying.
    #[serde(default = "default_refund")]
    pub refund: f64,
    /// The shortest and the longest window, in steps.
    pub window_steps: (usize, usize),
    /// The fractions of a window's steps a shortcut tries to remove (one drawn per round).
    pub shrink: [f64; 4],
    /// How close (weighted distance of the whole state: position in m, heading in rad, each
    /// further state number in its unit) a shortcut must end to the window's last state.
    pub connect_tolerance: f64,
    /// Rounds in a row without a gain after which it rests until the next new best solution.
    pub patience: u32,
    /// Levenberg–Marquardt iterations of a connection.
    pub iterations: usize,
    /// Tightening the whole plan (systems cheap to propagate, worlds that measure clearance):
    /// tried first on every new solution, before the shortcuts.
    #[serde(default)]
    pub tighten: TightenParams,
    /// What the tree's branch-and-bound prunes with ([`PruneWith`]).
    #[serde(default)]
    pub prune_with: PruneWith,
}

/// What the planner's branch-and-bound prunes with while the optimiser works.
///
/// Measured side by side on dynobench's unicycles with the learned controllers (10 seeds × 30 s,
/// docs/results.md): [`PruneWith::Tree`] ends cheaper at 30 s (the first-order bugtrap 20.95 →
/// 20.80, the second-order kink 17.50 → 17.20, the wall 18.35 → 18.10) but costlier at 1 s on
/// three problems (`unicycle1_v1`'s kink 23.75 → 29.10), since every new solution of the tree
/// takes the optimiser from the one it was tightening. So [`PruneWith::Optimised`] stays the
/// default, and a run with the time to spend asks for the tree's.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PruneWith {
    /// The optimised cost: an optimised solution goes back into the planner as its best cost,
    /// so the tree only looks for solutions cheaper than it, and hands each to the optimiser.
    /// A solution of another branch must beat the optimised cost unoptimised before the
    /// optimiser sees it.
    #[default]
    Optimised,
    /// The tree's own best: the tree searches as it would without the optimiser, and every
    /// solution it finds cheaper than its own best is handed to the optimiser, which keeps the
    /// cheapest plan it has made from any of them. A solution of another branch that is
    /// costlier than the optimised best as the tree found it, but optimises below it, is then
    /// found and optimised.
    Tree,
}

impl PruneWith {
    /// Every rule, in the order the command line lists them.
    pub const ALL: [PruneWith; 2] = [PruneWith::Optimised, PruneWith::Tree];

    /// Its name in files and on the command line (`optimised`, `tree`).
    pub fn name(self) -> &'static str {
        match self {
            PruneWith::Optimised => "optimised",
            PruneWith::Tree => "tree",
        }
    }

    /// The rule of that name ([`PruneWith::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        PruneWith::ALL.into_iter().find(|p| p.name() == name)
    }
}

fn default_refund() -> f64 {
    4.0
}

impl Default for OptimiserParams {
    fn default() -> Self {
        OptimiserParams {
            steps_per_tree_step: None,
            refund: default_refund(),
            window_steps: (10, 80),
            shrink: [0.01, 0.02, 0.05, 0.1],
            connect_tolerance: 1e-3,
            patience: 400,
            iterations: 20,
            tighten: TightenParams::default(),
            prune_with: PruneWith::default(),
        }
    }
}

impl OptimiserParams {
    /// Checks the settings; the message names the setting, its value and the limit.
    ///
    /// # Errors
    /// A steps_per_tree_step outside (0, 1000], windows not 2 ≤ shortest ≤ longest ≤ 400, a fraction outside
    /// (0, 1), a tolerance outside (0, 0.1], no patience or no iterations.
    pub fn validate(&self) -> Result<(), String> {
        if let Some(r) = self.steps_per_tree_step {
            if !(r > 0.0 && r <= 1000.0) {
                return Err(format!("optimiser steps_per_tree_step {r}: must be in (0, 1000]"));
            }
        }
        if !(self.refund >= 0.0 && self.refund <= 100.0) {
            return Err(format!("optimiser refund {}: must be in [0, 100]", self.refund));
        }
        let (a, b) = self.window_steps;
        if a < 2 || a > b || b > crate::MAX_FINISH_STEPS {
            return Err(format!(
                "optimiser window_steps ({a}, {b}): must be 2 <= shortest <= longest <= {}",
                crate::MAX_FINISH_STEPS
            ));
        }
        if let Some(f) = self.shrink.iter().find(|f| !(**f > 0.0 && **f < 1.0)) {
            return Err(format!("optimiser shrink fraction {f}: must be in (0, 1)"));
        }
        if !(self.connect_tolerance > 0.0 && self.connect_tolerance <= 0.1) {
            return Err(format!("optimiser connect_tolerance {}: must be in (0, 0.1]", self.connect_tolerance));
        }
        if self.patience == 0 || self.iterations == 0 {
            return Err(format!(
                "optimiser patience {} and iterations {}: both must be at least 1",
                self.patience, self.iterations
            ));
        }
        self.tighten.validate()
    }
}

/// The optimiser's counters.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct OptimiserStats {
    /// Solutions handed to it (each new best of the tree or the finisher).
    pub solutions: u64,
    /// Shortcuts tried.
    pub rounds: u64,
    /// Shortcuts kept (each made the solution cheaper).
    pub improvements: u64,
    /// Propagation steps of all its rounds.
    pub steps: u64,
    /// Tightenings tried, of whole plans or of windows ([`TightenParams`]).
    #[serde(default)]
    pub tighten_attempts: u64,
    /// Tightenings kept (each also counted in `improvements`).
    #[serde(default)]
    pub tightened: u64,
    /// Pursuits tried: the controller re-driving the rest of the solution along its path
    /// ([`crate::Expansion::drive_along`]).
    #[serde(default)]
    pub pursuits: u64,
    /// Pursuits kept (each also counted in `improvements`).
    #[serde(default)]
    pub pursued: u64,
    /// Route pursuits tried: the controller driving the rest of the solution along one of the
    /// problem's routes to the goal ([`Problem::routes`]), which may go another way.
    #[serde(default)]
    pub route_pursuits: u64,
    /// Route pursuits kept (each also counted in `improvements`).
    #[serde(default)]
    pub routed: u64,
}

/// The lookaheads of the optimiser's pursuits, as fractions of the controller's own reach (its
/// longest training distance; [`Expansion::drive_along`]): one drawn per pursuit.
pub const PURSUIT_LOOKAHEADS: [f64; 4] = [0.5, 1.0, 1.5, 2.0];

/// The lookaheads of the optimiser's route pursuits, as [`PURSUIT_LOOKAHEADS`]: shorter, as a
/// route, unlike a solution's path, was not driven, and its corners are cut by about the
/// lookahead.
pub const ROUTE_LOOKAHEADS: [f64; 3] = [0.25, 0.5, 1.0];

/// The kinds of the optimiser's rounds after tightening ([`Optimiser::round_with`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum RoundKind {
    Pursuit,
    Route,
    Driven,
    Short,
}

/// Shortcuts a solution, round by round (see the module's doc). Keep one per run.
pub struct Optimiser {
    params: OptimiserParams,
    ratio: f64,
    finisher: Finisher,
    tightener: Tightener,
    /// The steps the next tightening removes (0: none, until the next new solution).
    tighten_cut: usize,
    /// The next tightening's first guess.
    tighten_guess: Guess,
    /// Where the window of a plan longer than [`TightenParams::window_steps`] starts (step).
    tighten_at: usize,
    /// Whether a window of the current pass along the plan was tightened.
    tighten_gained: bool,
    propagator: Box<dyn Propagator>,
    rng: ChaCha8Rng,
    start: Vec<f64>,
    /// One control per step.
    controls: Vec<f64>,
    /// The states after each step (`controls.len() / m + 1` of them).
    traj: Trajectory,
    /// The cost of the solution worked on.
    working_cost: f64,
    /// The cost of the last solution offered and taken (as the tree found it).
    offered: f64,
    /// The cheapest plan made so far (one control per step), its states and cost: the solution
    /// worked on, or one made from an earlier solution ([`PruneWith::Tree`]).
    best_controls: Vec<f64>,
    best_traj: Trajectory,
    best_cost: f64,
    idle_rounds: u32,
    // scratch, reused
    trial: Vec<f64>,
    guess: Vec<f64>,
    plan: Plan,
    trial_traj: Trajectory,
    /// The cumulative slack of the steps (see [`Optimiser::round`]), for the held solution.
    slack: Vec<f64>,
    slack_fresh: bool,
    drive: Proposal,
    track: Track,
    route: Vec<[f64; 2]>,
    /// Steps earned back by rounds that paid ([`OptimiserParams::refund`]).
    credit: f64,
    /// Counters.
    pub stats: OptimiserStats,
}

impl std::fmt::Debug for Optimiser {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Optimiser").field("cost", &self.best_cost).field("stats", &self.stats).finish()
    }
}

impl Optimiser {
    /// An optimiser for `problem`'s system, its windows drawn by a generator seeded with `seed`.
    pub fn new(problem: &Problem, params: OptimiserParams, seed: u64) -> Self {
        let finisher = Finisher::new(
            problem,
            FinisherParams {
                iterations: params.iterations,
                max_steps_per_attempt: 2_000_000,
                min_gain: 1e-3,
                ..FinisherParams::default()
            },
        );
        let m = problem.system.control_bounds().dim();
        let ratio = params.steps_per_tree_step.unwrap_or(if problem.system.cheap_to_propagate() { 32.0 } else { 1.0 });
        Optimiser {
            params,
            ratio,
            finisher,
            tightener: Tightener::new(problem, params.tighten),
            tighten_cut: 0,
            tighten_guess: Guess::Resample,
            tighten_at: 0,
            tighten_gained: false,
            propagator: problem.system.propagator(),
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x6f70_7469_6d69_7365),
            start: problem.start.clone(),
            controls: Vec::new(),
            traj: Trajectory::default(),
            working_cost: f64::INFINITY,
            offered: f64::INFINITY,
            best_controls: Vec::new(),
            best_traj: Trajectory::default(),
            best_cost: f64::INFINITY,
            idle_rounds: 0,
            trial: Vec::new(),
            guess: Vec::new(),
            plan: Plan::new(m),
            trial_traj: Trajectory::default(),
            slack: Vec::new(),
            slack_fresh: false,
            drive: Proposal::default(),
            track: Track::default(),
            route: Vec::new(),
            credit: 0.0,
            stats: OptimiserStats::default(),
        }
    }

    /// The cost of the cheapest plan it has made (∞ before the first solution).
    pub fn cost(&self) -> f64 {
        self.best_cost
    }

    /// What the planner's branch-and-bound prunes with ([`OptimiserParams::prune_with`]).
    pub fn prune_with(&self) -> PruneWith {
        self.params.prune_with
    }

    /// Whether it rests: no solution, or `patience` rounds in a row without a gain.
    pub fn resting(&self) -> bool {
        self.controls.is_empty() || self.idle_rounds >= self.params.patience
    }

    /// Whether its next round tightens the plan or a window of it ([`TightenParams`]; tried
    /// first on every new solution, until a failure at one step ends it on the last window).
    pub fn tightening(&self) -> bool {
        !self.controls.is_empty() && self.tighten_cut > 0
    }

    /// Whether its next round tightens a whole plan (one no longer than
    /// [`TightenParams::window_steps`]): such rounds are not held to the allowance, since a
    /// plan's tightening ends by itself (each success gains a step or more, each failure halves
    /// the cut, a failure at one step ends it), and their gains are the largest there are.
    pub fn tightening_whole_plan(&self, control_dim: usize) -> bool {
        self.tightening() && self.controls.len() / control_dim <= self.params.tighten.window_steps
    }

    /// Whether its steps so far are within its allowance for `tree_steps` steps of the tree's
    /// edges ([`OptimiserParams::steps_per_tree_step`]), plus what its paying rounds earned back
    /// ([`OptimiserParams::refund`]).
    pub fn within_share(&self, tree_steps: u64) -> bool {
        self.stats.steps as f64 <= self.ratio * tree_steps as f64 + self.credit
    }

    /// Takes a new solution (its plan from the problem's start, and its cost) when it is cheaper
    /// than the last one it took (with [`PruneWith::Optimised`], the planner offers only solutions
    /// cheaper than the optimised one); returns whether it took it. It is worked on from then.
    pub fn offer(&mut self, problem: &Problem, plan: &Plan, cost: f64) -> bool {
        if cost >= self.offered {
            return false;
        }
        let m = plan.control_dim();
        self.controls.clear();
        plan.push_step_controls(0..u64::MAX, &mut self.controls);
        self.plan.clear();
        self.plan.extend(plan);
        self.stats.steps += plan.total_steps();
        if self.propagator.propagate(&self.start, &self.plan, &mut self.traj).is_err() || self.controls.len() < m {
            self.controls.clear();
            return false;
        }
        self.working_cost = problem.cost.trajectory_cost(&*problem.system, &self.traj);
        self.offered = cost;
        self.keep_if_best();
        self.slack_fresh = false;
        self.idle_rounds = 0;
        self.tighten_at = 0;
        self.tighten_gained = false;
        self.tighten_guess = Guess::Resample;
        self.tighten_cut = self.first_tighten_cut(problem);
        self.stats.solutions += 1;
        true
    }

    /// One shortcut: returns whether it made the solution cheaper.
    pub fn round(&mut self, problem: &Problem) -> bool {
        self.round_with(problem, None)
    }

    /// One shortcut, every other one (when `connector`'s expansion has a controller) a long one
    /// driven by the controller: returns whether it made the solution cheaper.
    pub fn round_with(&mut self, problem: &Problem, connector: Option<Connector<'_>>) -> bool {
        if self.resting() {
            return false;
        }
        self.stats.rounds += 1;
        let before = self.stats.steps;
        let improved = match connector {
            _ if self.tighten_cut > 0 => self.try_tighten(problem),
            Some(c) => match Self::round_kind(problem, self.stats.rounds) {
                RoundKind::Pursuit => self.try_pursuit(problem, c, false),
                RoundKind::Route => self.try_pursuit(problem, c, true),
                RoundKind::Driven => self.try_driven_shortcut(problem, c),
                RoundKind::Short => self.try_shortcut(problem),
            },
            None => self.try_shortcut(problem),
        };
        if improved {
            self.stats.improvements += 1;
            self.idle_rounds = 0;
            self.credit += self.params.refund * (self.stats.steps - before) as f64;
        } else {
            self.idle_rounds += 1;
        }
        improved
    }

    /// What round `round` is (with a controller), measured per kind of system (docs/results.md,
    /// "The optimiser of solutions"). Toward a goal region with routes, every other round is a
    /// route pursuit. Otherwise: a system whose state is its pose joins a window to its plan
    /// again exactly, so it alternates long and short shortcuts; one with speeds in its state
    /// seldom does (a window must end at them too), so every other round pursues; a simulator's
    /// windows hardly ever do (the rest of the plan replays open-loop from a state whose speeds
    /// and contacts differ), so it only pursues. A pursuit drives into a goal region, so toward a
    /// goal pose every system alternates.
    fn round_kind(problem: &Problem, round: u64) -> RoundKind {
        let sys = &*problem.system;
        let even = round.is_multiple_of(2);
        let alternate = if even { RoundKind::Driven } else { RoundKind::Short };
        if problem.pose_goal.is_some() {
            alternate
        } else if problem.routes.is_some() && even {
            RoundKind::Route
        } else if !sys.cheap_to_propagate() {
            RoundKind::Pursuit
        } else if sys.state_dim() <= 3 {
            alternate
        } else if even {
            RoundKind::Pursuit
        } else if (round / 2).is_multiple_of(2) {
            RoundKind::Driven
        } else {
            RoundKind::Short
        }
    }

    /// The first cut of a tightening of the held solution's current window (0: not
    /// tightened: a simulator, whose one rollout per control would take the run's time, or a
    /// plan too short).
    fn first_tighten_cut(&self, problem: &Problem) -> usize {
        let m = problem.system.control_bounds().dim();
        if !problem.system.cheap_to_propagate() || self.controls.len() / m > self.params.tighten.max_plan_steps {
            return 0;
        }
        let (i, j) = self.tighten_window(problem);
        self.tightener.first_cut(j - i)
    }

    /// The steps `[i, j)` the next tightening works on: the whole plan, or a window of
    /// [`TightenParams::window_steps`] from `tighten_at`.
    fn tighten_window(&self, problem: &Problem) -> (usize, usize) {
        let m = problem.system.control_bounds().dim();
        let total = self.controls.len() / m;
        let w = self.params.tighten.window_steps;
        if total <= w {
            return (0, total);
        }
        let i = self.tighten_at.min(total - w);
        (i, i + w)
    }

    /// The plan's window ([`Optimiser::tighten_window`]) in `tighten_cut` fewer steps
    /// ([`Tightener`]), ending in the goal or, for a window short of the plan's end, at the
    /// state the plan had there; from one first guess and then the other. A success doubles
    /// the cut ([`TightenParams::max_cut`]); when both guesses fail, the next attempt cuts half
    /// as many, and after a failure at one step the next window (half a window on) is taken,
    /// and after the last, another pass when this one gained.
    fn try_tighten(&mut self, problem: &Problem) -> bool {
        self.stats.tighten_attempts += 1;
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        let total = self.controls.len() / m;
        let (i, j) = self.tighten_window(problem);
        let target = (j < total).then(|| self.target(sys, j));
        let from = self.traj.state(i).to_vec();
        let before = self.tightener.total_steps;
        let (cut, guess) = (self.tighten_cut, self.tighten_guess);
        let mut window = std::mem::take(&mut self.guess);
        let found = self.tightener.attempt(
            problem,
            &from,
            &self.controls[i * m..j * m],
            cut,
            guess,
            target.as_ref(),
            &mut window,
        );
        self.stats.steps += self.tightener.total_steps - before;
        if found {
            self.trial.clear();
            self.trial.extend_from_slice(&self.controls[..i * m]);
            self.trial.extend_from_slice(&window);
            self.trial.extend_from_slice(&self.controls[j * m..]);
        }
        self.guess = window;
        if found && self.accept_trial(problem) {
            self.stats.tightened += 1;
            self.tighten_gained = true;
            let (i, j) = self.tighten_window(problem);
            self.tighten_cut = self.tightener.next_cut(self.tighten_cut, j - i);
            return true;
        }
        match guess {
            Guess::Resample => self.tighten_guess = Guess::DropStill,
            Guess::DropStill => {
                self.tighten_guess = Guess::Resample;
                self.tighten_cut /= 2;
            }
        }
        if self.tighten_cut == 0 && total > self.params.tighten.window_steps {
            // the next window, or the next pass
            if j < total {
                self.tighten_at = i + self.params.tighten.window_steps / 2;
                self.tighten_cut = self.first_tighten_cut(problem);
            } else if std::mem::take(&mut self.tighten_gained) {
                self.tighten_at = 0;
                self.tighten_cut = self.first_tighten_cut(problem);
            }
        }
        false
    }

    fn try_shortcut(&mut self, problem: &Problem) -> bool {
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        let total = self.controls.len() / m;
        let (lo, hi) = self.params.window_steps;
        if total < lo {
            self.idle_rounds = self.params.patience;
            return false;
        }
        let len = self.rng.random_range(lo..=hi.min(total));
        // the window is centred on a step drawn by its slack: where the robot moves slower than
        // its top speed (turning, slowing, weaving), there is time to gain; on a straight run at
        // top speed there is none
        self.refresh_slack(sys);
        let total_slack = *self.slack.last().expect("one entry per step");
        let c = if total_slack > 0.0 {
            let x = self.rng.random_range(0.0..total_slack);
            self.slack.partition_point(|&s| s <= x).min(total - 1)
        } else {
            self.rng.random_range(0..total)
        };
        let i = c.saturating_sub(len / 2).min(total - len);
        let j = i + len;
        let f = self.params.shrink[self.rng.random_range(0..self.params.shrink.len())];
        let cut = ((len as f64 * f).round() as usize).clamp(1, len - 1);
        let h = len - cut;
        let goal = self.target(sys, j);
        // the window's controls, squeezed into h steps
        self.guess.clear();
        for s in 0..h {
            let k = i + s * len / h;
            self.guess.extend_from_slice(&self.controls[k * m..(k + 1) * m]);
        }
        let from = self.traj.state(i).to_vec();
        let before = self.finisher.total_steps;
        let reached = self.finisher.reach(problem, &goal, &from, &self.guess);
        self.stats.steps += self.finisher.total_steps - before;
        let Some((window, _)) = reached else { return false };
        // the whole plan: the head, the shortcut, the tail unchanged
        self.trial.clear();
        self.trial.extend_from_slice(&self.controls[..i * m]);
        window.push_step_controls(0..u64::MAX, &mut self.trial);
        self.trial.extend_from_slice(&self.controls[j * m..]);
        self.accept_trial(problem)
    }

    /// A long shortcut: the controller drives from the state after step `i` toward the position
    /// after step `j` (in at most `j - i - 1` steps), and the finisher moves the last
    /// [`FinisherParams::min_steps`] steps of its drive onto the whole state at `j`.
    fn try_driven_shortcut(&mut self, problem: &Problem, c: Connector<'_>) -> bool {
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        let total = self.controls.len() / m;
        let lo = 4 * self.params.window_steps.0;
        if total < lo + 1 {
            return self.try_shortcut(problem);
        }
        let len = self.rng.random_range(lo..=(5 * self.params.window_steps.1).min(total));
        let i = self.rng.random_range(0..=total - len);
        let j = i + len;
        let from = self.traj.state(i).to_vec();
        let target_state = self.traj.state(j);
        let p = sys.pose(target_state);
        let ctx = ExpansionContext { problem, pose: sys.pose(&from), first_expansion: false, workers: c.workers };
        if !c.expansion.drive_toward(&ctx, &from, &p, (len - 1) as u32, &mut self.drive) {
            // no controller (random controls): a short shortcut instead
            return self.try_shortcut(problem);
        }
        let driven = self.drive.plan.total_steps() as usize;
        self.stats.steps += driven as u64;
        if driven == 0 || driven >= len || self.drive.traj.len() != driven + 1 {
            return false;
        }
        // the finisher's part: the drive's last steps, moved onto the state at j
        let k = FinisherParams::default().min_steps.min(driven);
        let k0 = driven - k;
        self.guess.clear();
        self.drive.plan.push_step_controls(k0 as u64..driven as u64, &mut self.guess);
        let goal = self.target(sys, j);
        let tail_start = self.drive.traj.state(k0).to_vec();
        // the tail's horizon: the drive's own, or longer (holding its last control) while the
        // shortcut still saves a step; the drive stops short of the point, within the
        // controller's tolerance
        let spare = len - 1 - driven;
        let base = self.guess.len();
        let mut reached = None;
        let mut tried = usize::MAX;
        for extra_steps in [0, spare / 8, spare / 4, spare / 2, spare] {
            if extra_steps == tried {
                continue;
            }
            tried = extra_steps;
            self.guess.truncate(base);
            for _ in 0..extra_steps {
                self.guess.extend_from_within(base - m..base);
            }
            let before = self.finisher.total_steps;
            reached = self.finisher.reach(problem, &goal, &tail_start, &self.guess);
            self.stats.steps += self.finisher.total_steps - before;
            if reached.is_some() {
                break;
            }
        }
        let Some((tail, _)) = reached else { return false };
        // the whole plan: the head, the drive up to k0, the finished tail, the rest unchanged
        self.trial.clear();
        self.trial.extend_from_slice(&self.controls[..i * m]);
        self.drive.plan.push_step_controls(0..k0 as u64, &mut self.trial);
        tail.push_step_controls(0..u64::MAX, &mut self.trial);
        self.trial.extend_from_slice(&self.controls[j * m..]);
        self.accept_trial(problem)
    }

    /// A pursuit: the controller re-drives the solution from the state after step `i` to its
    /// end, following the rest of its path ([`Expansion::drive_along`]) with a lookahead drawn
    /// from [`PURSUIT_LOOKAHEADS`], into the goal region, in fewer steps than the rest took. The
    /// carrot cuts the path's corners and weaves, and since the controller drives the whole
    /// rest closed-loop, nothing has to join the old plan's states again (what a window of a
    /// second-order or MuJoCo plan can seldom do: its speeds must match too). Toward a goal pose
    /// (not scheduled there: [`Optimiser::round_kind`]) a long shortcut is tried instead, as the
    /// drive does not finish onto the pose.
    ///
    /// With `route` (and routes on the problem, [`Problem::routes`]) the path followed is instead
    /// one of the problem's routes from the state after step `i` (a route drawn at random), with
    /// a lookahead drawn from [`ROUTE_LOOKAHEADS`] and the carrot pushed out to the controller's
    /// reach ([`TrackAim::reach`] 1): it may go to the goal another way than the solution, which
    /// its own path cannot.
    fn try_pursuit(&mut self, problem: &Problem, c: Connector<'_>, route: bool) -> bool {
        if problem.pose_goal.is_some() {
            return self.try_driven_shortcut(problem, c);
        }
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        let total = self.controls.len() / m;
        let lo = self.params.window_steps.0;
        if total < 2 * lo {
            return self.try_shortcut(problem);
        }
        let routes = problem.routes.as_deref().filter(|r| route && r.count() > 0);
        let i = self.rng.random_range(0..=total - lo);
        let lookahead = if routes.is_some() {
            ROUTE_LOOKAHEADS[self.rng.random_range(0..ROUTE_LOOKAHEADS.len())]
        } else {
            PURSUIT_LOOKAHEADS[self.rng.random_range(0..PURSUIT_LOOKAHEADS.len())]
        };
        self.track.clear();
        if let Some(routes) = routes {
            let which = self.rng.random_range(0..routes.count());
            let p = sys.pose(self.traj.state(i));
            if !routes.route(which, p.x, p.y, &mut self.route) {
                return false;
            }
            for q in &self.route {
                self.track.push(*q);
            }
        } else {
            for k in i..self.traj.len() {
                let p = sys.pose(self.traj.state(k));
                self.track.push([p.x, p.y]);
            }
            // on to the goal region's centre, so that the drive enters the region rather than
            // stop within the controller's tolerance of the path's end, which may be on its rim
            self.track.push([problem.goal.x, problem.goal.y]);
        }
        let from = self.traj.state(i).to_vec();
        let ctx = ExpansionContext { problem, pose: sys.pose(&from), first_expansion: false, workers: c.workers };
        let max_steps = (total - i - 1) as u32;
        let aim = TrackAim { lookahead, reach: if routes.is_some() { 1.0 } else { 0.0 } };
        if !c.expansion.drive_along(&ctx, &from, &self.track, aim, max_steps, &mut self.drive) {
            return self.try_shortcut(problem);
        }
        if routes.is_some() {
            self.stats.route_pursuits += 1;
        } else {
            self.stats.pursuits += 1;
        }
        let driven = self.drive.plan.total_steps() as usize;
        self.stats.steps += driven as u64;
        let Some(end) = self.drive.traj.last() else { return false };
        if driven == 0 || driven >= total - i || !problem.goal.contains(&sys.pose(end)) {
            return false;
        }
        // the drive was propagated from the state after step i and checked as it went, and every
        // system's propagation goes step by step from the state, so the head's states followed
        // by the drive's are the whole plan's replay, and need not be propagated again
        self.trial.clear();
        self.trial.extend_from_slice(&self.controls[..i * m]);
        self.drive.plan.push_step_controls(0..u64::MAX, &mut self.trial);
        self.trial_traj.clone_from(&self.traj);
        self.trial_traj.truncate(i + 1);
        self.trial_traj.continue_with(&self.drive.traj);
        let cost = problem.cost.trajectory_cost(sys, &self.trial_traj);
        if cost >= self.working_cost {
            return false;
        }
        self.take_trial(cost);
        if routes.is_some() {
            self.stats.routed += 1;
        } else {
            self.stats.pursued += 1;
        }
        true
    }

    /// The goal of a shortcut ending at step `j`: the whole state there (the pose, then the
    /// further numbers of an analytic state, each weight 1; a simulator's snapshot by its pose),
    /// to the connection tolerance.
    fn target(&self, sys: &dyn tread_core::System, j: usize) -> GoalPose {
        let state = self.traj.state(j);
        let p = sys.pose(state);
        let extra =
            if sys.cheap_to_propagate() { (3..state.len()).map(|k| (k, state[k], 1.0)).collect() } else { Vec::new() };
        GoalPose {
            x: p.x,
            y: p.y,
            theta: p.theta,
            heading_weight: 1.0,
            extra,
            tolerance: self.params.connect_tolerance,
        }
    }

    /// Replays the trial plan from the start; keeps it when it is valid, ends in the goal and
    /// costs less.
    fn accept_trial(&mut self, problem: &Problem) -> bool {
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        Self::plan_of(&mut self.plan, &self.trial, m);
        self.stats.steps += self.plan.total_steps();
        if self.propagator.propagate(&self.start, &self.plan, &mut self.trial_traj).is_err() {
            return false;
        }
        let end = self.trial_traj.last().expect("a replay has its start");
        let in_goal = match &problem.pose_goal {
            Some(g) => g.reached(sys, end),
            None => problem.goal.contains(&sys.pose(end)),
        };
        if !in_goal || problem.validity.first_invalid(sys, &self.trial_traj).is_some() {
            return false;
        }
        let cost = problem.cost.trajectory_cost(sys, &self.trial_traj);
        if cost >= self.working_cost {
            return false;
        }
        self.take_trial(cost);
        true
    }

    /// The trial plan and its states, which cost `cost`, become the solution worked on.
    fn take_trial(&mut self, cost: f64) {
        std::mem::swap(&mut self.controls, &mut self.trial);
        std::mem::swap(&mut self.traj, &mut self.trial_traj);
        self.working_cost = cost;
        self.keep_if_best();
        self.slack_fresh = false;
    }

    /// The solution worked on becomes the cheapest plan made when it is.
    fn keep_if_best(&mut self) {
        if self.working_cost < self.best_cost {
            self.best_cost = self.working_cost;
            self.best_controls.clone_from(&self.controls);
            self.best_traj.clone_from(&self.traj);
        }
    }

    /// The cumulative slack: step k's is 1 − (its displacement / the top speed's), at least a
    /// small floor so that every step can be drawn.
    fn refresh_slack(&mut self, sys: &dyn tread_core::System) {
        if self.slack_fresh {
            return;
        }
        let reach = (sys.max_speed_mps() * self.traj.step_secs()).max(1e-12);
        self.slack.clear();
        let mut acc = 0.0;
        let mut prev = sys.pose(self.traj.state(0));
        for k in 1..self.traj.len() {
            let p = sys.pose(self.traj.state(k));
            let moved = (p.x - prev.x).hypot(p.y - prev.y);
            acc += (1.0 - moved / reach).clamp(0.02, 1.0);
            self.slack.push(acc);
            prev = p;
        }
        self.slack_fresh = true;
    }

    /// The cheapest plan made (runs of equal controls merged into segments).
    pub fn plan(&self, control_dim: usize) -> Plan {
        let mut plan = Plan::new(control_dim);
        Self::plan_of(&mut plan, &self.best_controls, control_dim);
        plan
    }

    /// The cheapest plan's end state.
    pub fn end_state(&self) -> Option<&[f64]> {
        self.best_traj.last()
    }

    fn plan_of(plan: &mut Plan, controls: &[f64], m: usize) {
        plan.clear();
        let mut k = 0;
        let n = controls.len() / m;
        while k < n {
            let c = &controls[k * m..(k + 1) * m];
            let mut run = 1;
            while k + run < n && &controls[(k + run) * m..(k + run + 1) * m] == c {
                run += 1;
            }
            plan.push(c, run as u32);
            k += run;
        }
    }
}
