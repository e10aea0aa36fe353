//! The pieces every tree planner here is built from, public so that a [`crate::Planner`] can be
//! written in another crate with the same guarantees (deterministic for a seed, the same edges,
//! costs and goal cuts, the same trace and observer events):
//!
//! - [`search`], the one planning loop, over a planner's [`Steps`]: the planner overrides how it
//!   selects a node, how it expands it (by default one edge, [`Loop::one_edge`]), whether it
//!   accepts an edge, and the node data it keeps in step with the tree; the loop owns the rest
//!   (the stop condition and the optimiser's work between iterations, reclaiming, the counts,
//!   the observer's events on every path, the memory count). RRT, SST and DIRT are their steps;
//!   `crates/tread/src/planners/greedy.rs` is a planner written outside this crate the same way.
//! - [`Loop`]: what the steps work with (the problem, the generator, the tree, the propagators,
//!   the expansion, the book-keeping), with [`Loop::propose`], [`Loop::try_edge`] and
//!   [`Loop::add_edge`] for an expansion of its own.
//! - [`build_candidate`] and [`Candidate`]: one edge propagated from a node, cut where it first
//!   enters the goal, with its cost and heuristics; [`Tree::add_candidate`] adds it.
//! - [`Run`]: iterations, propagations, the best solution, the anytime trace, and the stop
//!   condition; [`Run::added`] reports a node, [`Run::finish`] makes the [`Outcome`].
//! - [`Start`]: what a run starts from (the seeded generator, the tree holding the root, the
//!   neighbour index holding the root's position, the propagators, the book-keeping), for a
//!   planner that writes its own loop.
//! - [`sample_point`]: a uniform workspace sample.

use std::time::Instant;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Invalid, InvalidReason, Plan, Pose2, Propagator, System, Trajectory};

use crate::expansion::{Expansion, ExpansionContext, Proposal, RoundItem};
use crate::finish::{Finish, Finisher, FinisherParams, GoalPose};
use crate::nn::NearestNeighbours;
use crate::optimise::{Optimiser, OptimiserStats};
use crate::problem::Problem;
use crate::solution::Solution;
use crate::tree::{NodeId, Remap, Tree};
use crate::workers::Workers;
use crate::FinishStats;
use crate::{Observer, Outcome, Reclaim, ReclaimStats, StopCondition, StopReason, TraceRow};

/// A propagated edge candidate. Keep one and reuse it: its buffers grow once and are then
/// reused, so building candidates allocates nothing per iteration.
#[derive(Debug, Clone, Default)]
pub struct Candidate {
    /// The plan, cut at the step where the trajectory first enters the goal.
    pub plan: Plan,
    /// The trajectory from the node's state (the start state first), cut like the plan.
    pub traj: Trajectory,
    /// The edge's cost (the problem's [`tread_core::Cost`] of `traj`).
    pub cost: f64,
    /// The ordering heuristic at the end (0 in the goal).
    pub h: f64,
    /// The admissible bound at the end (0 in the goal).
    pub h_bound: f64,
    /// Whether the edge ends in the goal.
    pub in_goal: bool,
    /// The end's workspace pose.
    pub end_pose: Pose2,
    /// Whether `traj` is known valid in the world (its expansion checked it as it went).
    pub checked: bool,
    /// Why the system refused the last propagation [`build_candidate`] made into it (`None`
    /// once an edge is built): what [`Run::refused`] counts.
    pub refused: Option<Invalid>,
}

impl Candidate {
    /// Whether the edge is valid in the problem's world: checked by its expansion, or checked
    /// now by `problem.validity`.
    pub fn is_valid(&self, problem: &Problem) -> bool {
        self.checked || problem.validity.first_invalid(&*problem.system, &self.traj).is_none()
    }
}

// `Tree::add_candidate` lives here, beside `Candidate`, so that the tree does not import the kit
impl Tree {
    /// Adds the node a propagated candidate edge reaches from `parent` (see
    /// [`build_candidate`]).
    pub fn add_candidate(&mut self, parent: NodeId, c: &Candidate, system: &dyn tread_core::System) -> NodeId {
        let end = c.traj.last().expect("a propagation records its start");
        self.add(
            parent,
            end,
            c.end_pose,
            &c.plan,
            c.traj.states().map(|s| system.pose(s)),
            c.cost,
            c.h,
            c.h_bound,
            c.in_goal,
        )
    }
}

/// Makes the edge of `proposal` out of `state` into `c`: the proposal's own propagation when its
/// expansion made one (moved out of the proposal, not copied), else `plan` propagated now. Cuts
/// it where it first enters the goal, and computes its cost and heuristics. Returns false when
/// the propagation itself is invalid (the system refused it: a state bound, a MuJoCo warning, a
/// non-finite number). Validity in the world is not checked here unless the expansion did: call
/// [`Candidate::is_valid`] when the edge is kept (DIRT checks only the edges it is about to add
/// or store).
pub fn build_candidate(
    problem: &Problem,
    propagator: &mut dyn Propagator,
    state: &[f64],
    proposal: &mut Proposal,
    c: &mut Candidate,
) -> bool {
    c.plan.clone_from(&proposal.plan);
    if proposal.propagated {
        std::mem::swap(&mut c.traj, &mut proposal.traj);
        proposal.propagated = false;
        c.checked = proposal.checked;
    } else {
        if let Err(e) = propagator.propagate(state, &proposal.plan, &mut c.traj) {
            c.refused = Some(e);
            return false;
        }
        c.checked = false;
    }
    c.refused = None;
    let sys = &*problem.system;
    // with a goal pose the region is where finishing is tried, not a goal: edges are not cut
    // there, and its nodes stay open for expansion (see `Run::offer`)
    let cut = match problem.pose_goal {
        None => (1..c.traj.len()).find(|&i| problem.goal.contains(&sys.pose(c.traj.state(i)))),
        Some(_) => None,
    };
    if let Some(i) = cut {
        while c.traj.len() > i + 1 {
            c.traj.pop();
        }
    }
    // a rollout may have stopped in the goal before its plan's end
    c.plan.truncate_steps((c.traj.len() - 1) as u64);
    c.in_goal = cut.is_some();
    let end = c.traj.last().expect("a propagation records the start state");
    c.end_pose = sys.pose(end);
    c.cost = problem.cost.trajectory_cost(sys, &c.traj);
    c.h = if c.in_goal { 0.0 } else { problem.heuristic.cost_to_go(&c.end_pose) };
    c.h_bound = if c.in_goal { 0.0 } else { problem.bound.cost_to_go_from(sys, end, &c.end_pose) };
    true
}

/// A uniform sample of the problem's workspace rectangle, from the planner's generator.
pub fn sample_point(problem: &Problem, rng: &mut ChaCha8Rng) -> [f64; 2] {
    let w = problem.workspace;
    [rng.random_range(w[0]..w[2]), rng.random_range(w[1]..w[3])]
}

/// How many planner steps `system` takes to stop from speed: from rest at the origin, the
/// controls' upper bounds are held for `run_up` steps (or until a step is refused: a velocity
/// bound reached), then the still control (the control nearest zero), one step at a time, until
/// the robot no longer slows down by more than 1% of its top speed per step (a robot that cannot
/// stop counts until it is at its slowest); at most `run_up` steps. 0 when the robot does not
/// move, or does not slow down under that control (an acceleration-commanded robot, such as the
/// second-order drive or a MuJoCo robot with motors: it coasts, and this measure does not know
/// how it brakes). A rollout cut before an obstacle backs off this far, so that its end can
/// still brake or turn (the Segway: 9 steps, 0.45 s, from 2.7 m/s). Costs at most `2 · run_up`
/// steps of propagation.
pub fn stopping_steps(system: &dyn System, run_up: u32) -> u32 {
    let b = system.control_bounds();
    let mut state = vec![0.0; system.state_dim()];
    system.rest_state(Pose2::default(), &mut state);
    let mut propagator = system.propagator();
    let (mut plan, mut traj) = (Plan::new(b.dim()), Trajectory::default());
    // one step of `control` from `state`, which moves on; the distance it covered, or None when
    // the step is refused
    let mut step = |control: &[f64], state: &mut Vec<f64>| -> Option<f64> {
        plan.clear();
        plan.push(control, 1);
        propagator.propagate(state, &plan, &mut traj).ok()?;
        let (a, z) = (system.pose(state), system.pose(traj.last()?));
        state.clear();
        state.extend_from_slice(traj.last()?);
        Some((z.x - a.x).hypot(z.y - a.y)).filter(|d| d.is_finite())
    };
    let mut last = 0.0;
    for _ in 0..run_up.max(1) {
        match step(b.hi(), &mut state) {
            Some(d) => last = d,
            None => break,
        }
    }
    let top = system.max_speed_mps() * system.step_secs();
    if last <= 0.0 || !top.is_finite() {
        return 0;
    }
    let still = crate::finish::still_control(system);
    for k in 1..=run_up {
        let Some(d) = step(&still, &mut state) else { return k - 1 };
        if d > last - 0.01 * top {
            return k - 1;
        }
        last = d;
    }
    run_up
}

/// What every planner starts from.
pub struct Start {
    /// The planner's only source of randomness, seeded by `solve`'s seed.
    pub rng: ChaCha8Rng,
    /// The tree, holding the root (the problem's start).
    pub tree: Tree,
    /// The neighbour index over the nodes' (x, y), holding the root.
    pub nn: NearestNeighbours,
    /// Where the root is stored in `nn` (to remove it again, see [`NearestNeighbours::remove`]).
    pub root_stored_at: [f64; 2],
    /// A propagator of the problem's system, for this planner's thread.
    pub propagator: Box<dyn Propagator>,
    /// The propagation threads (one, the calling thread, unless [`Start::with_threads`] asked for
    /// more), for the expansion ([`crate::ExpansionContext::workers`]) and the planner.
    pub workers: Workers,
    /// The book-keeping, with the root already offered as a solution.
    pub run: Run,
    /// The system's number of controls.
    pub control_dim: usize,
}

impl Start {
    /// The start of a run of `problem` with `seed`, propagating on the calling thread, reported
    /// to `observer`; the clock starts now.
    pub fn new(problem: &Problem, seed: u64, observer: &dyn Observer) -> Self {
        Self::with_threads(problem, seed, 1, observer)
    }

    /// The start of a run of `problem` with `seed` and [`Workers`] on `threads` threads (0: every
    /// core), reported to `observer`; the clock starts now. The tree does not depend on
    /// `threads`. It records its edge poses unless the system is cheap to propagate and the
    /// observer does not read them while the tree grows ([`Observer::reads_edge_poses`]); then
    /// they are propagated again when first read ([`Tree::with_poses_on_demand`]).
    pub fn with_threads(problem: &Problem, seed: u64, threads: usize, observer: &dyn Observer) -> Self {
        use rand::SeedableRng;
        let sys = &*problem.system;
        let control_dim = sys.control_bounds().dim();
        let mut tree = if sys.cheap_to_propagate() && !observer.reads_edge_poses() {
            Tree::with_poses_on_demand(problem.system.clone())
        } else {
            Tree::new(sys.state_dim(), control_dim)
        };
        let p0 = sys.pose(&problem.start);
        let root = tree.add_root(
            &problem.start,
            p0,
            problem.heuristic.cost_to_go(&p0),
            problem.bound.cost_to_go_from(sys, &problem.start, &p0),
            problem.pose_goal.is_none() && problem.goal.contains(&p0),
        );
        let mut nn = NearestNeighbours::new();
        let root_stored_at = nn.insert([p0.x, p0.y], root.0);
        let mut run = Run::new();
        if let Some(goal) = &problem.pose_goal {
            run.finishing = Some(Finishing {
                finisher: Finisher::new(problem, FinisherParams::default()),
                problem: problem.clone(),
                goal: goal.clone(),
                pending: std::collections::BinaryHeap::new(),
            });
        }
        if let Some(params) = problem.optimise {
            run.optimising = Some(Optimising {
                optimiser: Optimiser::new(problem, params, seed),
                problem: problem.clone(),
                control_dim,
            });
        }
        // the propagators a run keeps: the planner's, one per thread, the finisher's and the
        // optimiser's (a simulator's mjData each)
        let workers = Workers::new(sys, threads);
        run.count_propagators(sys, &workers);
        run.offer(&tree, root);
        Start {
            rng: ChaCha8Rng::seed_from_u64(seed),
            tree,
            nn,
            root_stored_at,
            propagator: sys.propagator(),
            workers,
            run,
            control_dim,
        }
    }
}

/// What a run with a goal pose finishes its region nodes with.
#[derive(Debug)]
pub struct Finishing {
    /// The finisher.
    pub finisher: Finisher,
    /// The problem (for its system, validity and cost).
    pub problem: Problem,
    /// The pose.
    pub goal: GoalPose,
    /// Region nodes waiting for the finisher, easiest first (the smallest distance from the
    /// pose): a node is finished as soon as the finisher is within its share of the work
    /// ([`FinisherParams::work_share`]), so with a simulator the closest of those that
    /// arrived meanwhile goes first.
    pub pending: std::collections::BinaryHeap<Pending>,
}

/// What a run with optimisation ([`Problem::optimise`]) optimises its best solutions with.
#[derive(Debug)]
pub struct Optimising {
    /// The optimiser, holding the best solution it was given, optimised so far.
    pub optimiser: Optimiser,
    /// The problem (for its system, validity, goal and cost).
    pub problem: Problem,
    /// The system's control dimension.
    pub control_dim: usize,
}

/// A region node waiting for the finisher, ordered so that a max-heap pops the smallest
/// distance first (ties: the older node).
#[derive(Debug, Clone, Copy)]
pub struct Pending {
    /// Its weighted distance from the goal pose.
    pub distance: f64,
    /// The node.
    pub node: NodeId,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}

impl Eq for Pending {}

impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.distance.total_cmp(&self.distance).then(other.node.0.cmp(&self.node.0))
    }
}

/// Book-keeping shared by the planners: time, iterations, propagations, the best solution and
/// the anytime trace.
#[derive(Debug)]
pub struct Run {
    start: Instant,
    /// Iterations done (the planner counts them).
    pub iterations: u64,
    /// Edges propagated: every plan an expansion proposes counts once, whether its expansion or
    /// the planner propagated it (the planner counts them).
    pub propagations: u64,
    /// The best solution so far: its cost and goal node. With the optimiser and
    /// [`crate::PruneWith::Optimised`] its cost is the optimised one (what branch-and-bound prunes
    /// with); with [`crate::PruneWith::Tree`] it stays the tree's, and the run's best is the lower of it
    /// and the optimiser's.
    pub best: Option<(f64, NodeId)>,
    /// The best cost the trace has reported (∞ before the first solution).
    reported: f64,
    /// The cheapest solution the tree (or the finisher) found by itself.
    tree_best: f64,
    /// A row at every improvement of the best cost.
    pub trace: Vec<TraceRow>,
    /// With a goal pose: the finisher, and the finished tail of the best solution.
    pub finishing: Option<Finishing>,
    /// The best solution's finished tail (with a goal pose), replacing its path after
    /// [`Finish::from`].
    pub best_finish: Option<Finish>,
    /// With optimisation: the optimiser. When its cost is the best, the run's solution is its
    /// plan (`best`'s node is then the tree node of the solution it optimised).
    pub optimising: Option<Optimising>,
    /// Propagation steps of the tree's edges so far (what the finisher's and the optimiser's
    /// shares are measured against).
    pub tree_steps: u64,
    /// Nodes added to the tree (the root not counted).
    pub nodes_added: u64,
    /// While no node was added: the edges that failed (refused by the system or invalid in the
    /// world), how many of them the simulation itself refused (a MuJoCo warning, a non-finite
    /// state), and the first such reason.
    broken: (u64, u64, Option<Invalid>),
    /// Why the run ended early: the first [`BROKEN_LIMIT`] edges from the start all failed, and
    /// the simulation broke down in some of them (the model cannot be planned for).
    pub stalled: Option<String>,
    /// What the planner holds now and the most it held, by its count ([`Run::hold`]; bytes).
    held_bytes: usize,
    /// What the run holds whatever the tree: its propagators' simulator data
    /// ([`tread_core::System::propagator_bytes`]), added to every [`Run::hold`].
    pub fixed_bytes: usize,
    peak_held_bytes: usize,
    /// Why the run stopped, once it has.
    stop: Option<StopReason>,
    /// The tree's size after the last node added or reclaim.
    tree_len: usize,
    /// The state at the last reclaim asked for ([`Run::reclaim_if_due`]).
    mark: ReclaimMark,
    /// Whether a reclaim is asked for before the next iteration (at the memory budget).
    reclaim_due: bool,
    /// What reclaiming did.
    reclaimed: ReclaimStats,
    /// In a [`crate::Portfolio`]: the other trees' lowest best cost at the last exchange (∞
    /// until then, and on its own).
    others_best: f64,
    /// The checkpoint of the last exchange ([`crate::SharedBound::exchange`]).
    exchanged_at: u64,
    /// Whether the run has read what the other trees knew when it started.
    joined: bool,
}

/// The run's state when it last asked for a reclaim: the best cost, the nodes added so far and
/// the tree's size after it.
#[derive(Debug, Clone, Copy)]
struct ReclaimMark {
    best: f64,
    added: u64,
    len: usize,
}

impl ReclaimMark {
    /// Whether the tree has grown by `1 / divisor` of its size at the mark (and by `min` nodes)
    /// since.
    fn grown(&self, added: u64, divisor: usize, min: usize) -> bool {
        added - self.added >= (self.len / divisor).max(min).max(1) as u64
    }
}

/// A reclaim is made only when it removes at least this fraction (1 / it) of the tree.
pub const RECLAIM_AT_LEAST: usize = 64;

/// After this many edges from the start, every one failed, some because the simulation itself
/// broke down, and no node added, a run ends ([`Run::stalled`]): the robot's model is broken (an
/// unstable simulation), and planning on would only repeat it for the whole budget. A start
/// that is only boxed in (edges invalid in the world, none breaking the simulation) is left to
/// its budget.
pub const BROKEN_LIMIT: u64 = 200;

impl Default for Run {
    fn default() -> Self {
        Self::new()
    }
}

impl Run {
    /// Book-keeping whose clock starts now.
    pub fn new() -> Self {
        Run {
            start: Instant::now(),
            iterations: 0,
            propagations: 0,
            best: None,
            reported: f64::INFINITY,
            tree_best: f64::INFINITY,
            trace: Vec::new(),
            finishing: None,
            best_finish: None,
            optimising: None,
            tree_steps: 0,
            nodes_added: 0,
            broken: (0, 0, None),
            stalled: None,
            held_bytes: 0,
            fixed_bytes: 0,
            peak_held_bytes: 0,
            stop: None,
            tree_len: 1,
            mark: ReclaimMark { best: f64::INFINITY, added: 0, len: 0 },
            reclaim_due: false,
            reclaimed: ReclaimStats::default(),
            others_best: f64::INFINITY,
            exchanged_at: 0,
            joined: false,
        }
    }

    /// Tells the run how many bytes the planner holds now: its tree, its per-node data, its
    /// stores, its neighbour index and the observer's buffers ([`Observer::held_bytes`]), in
    /// use (a buffer's spare capacity is not counted: the allocator maps large buffers lazily,
    /// so it is not resident until written); the run adds its propagators'
    /// [`Run::fixed_bytes`]. A planner calls it once an iteration, before
    /// [`Run::done`] compares it with the stop condition's memory budget. The built-in planners
    /// count in O(1) per iteration.
    pub fn hold(&mut self, bytes: usize) {
        let bytes = bytes + self.fixed_bytes;
        self.held_bytes = bytes;
        self.peak_held_bytes = self.peak_held_bytes.max(bytes);
    }

    /// Sets [`Run::fixed_bytes`] to the simulator data of the propagators the run keeps: the
    /// planner's, one per thread of `workers`, the finisher's and the optimiser's.
    pub fn count_propagators(&mut self, sys: &dyn System, workers: &Workers) {
        let pool = if workers.coarse_threads() > 1 { workers.coarse_threads() } else { 0 };
        let propagators = 2 + pool + usize::from(self.finishing.is_some()) + usize::from(self.optimising.is_some());
        self.fixed_bytes = sys.propagator_bytes() * propagators;
    }

    /// The bytes the planner last said it holds ([`Run::hold`]).
    pub fn held_bytes(&self) -> usize {
        self.held_bytes
    }

    /// Counts a propagation the system refused (`why`: [`Candidate::refused`]). Only the
    /// simulation's own failures while the tree is its root alone count toward
    /// [`BROKEN_LIMIT`]; a state bound or a collision is the world's answer, not a broken model.
    pub fn refused(&mut self, why: Option<&Invalid>) {
        if self.nodes_added > 0 {
            return;
        }
        self.broken.0 += 1;
        if let Some(e) =
            why.filter(|e| matches!(e.reason, InvalidReason::Simulator(_) | InvalidReason::NonFinite { .. }))
        {
            self.broken.1 += 1;
            if self.broken.2.is_none() {
                self.broken.2 = Some(e.clone());
            }
        }
    }

    /// Counts an edge that propagated but is invalid in the world (toward [`BROKEN_LIMIT`]
    /// while the tree is its root alone).
    pub fn rejected(&mut self) {
        if self.nodes_added == 0 {
            self.broken.0 += 1;
        }
    }

    /// The best solution's cost (∞ before the first).
    pub fn best_cost(&self) -> f64 {
        self.best.map_or(f64::INFINITY, |b| b.0)
    }

    /// What branch-and-bound prunes with: the best cost, or in a [`crate::Portfolio`] the lower
    /// of it and the other trees' best at the last exchange.
    pub fn bound(&self) -> f64 {
        self.best_cost().min(self.others_best)
    }

    /// Whether a solution is known: this run's, or in a [`crate::Portfolio`] another tree's.
    pub fn solved(&self) -> bool {
        self.best.is_some() || self.others_best.is_finite()
    }

    /// In a portfolio ([`StopCondition::share`]), at each checkpoint: publishes the best cost
    /// and takes the other trees'.
    fn exchange(&mut self, stop: &StopCondition) {
        let Some(share) = &stop.share else { return };
        if !self.joined {
            self.joined = true;
            self.others_best = share.at_start();
        }
        let epoch = self.iterations / share.every();
        if epoch > self.exchanged_at {
            self.exchanged_at = epoch;
            self.others_best = share.exchange(epoch, self.best_cost(), stop.cancel.as_deref());
        }
    }

    /// Whether the stop condition holds now. With optimisation, first lets the optimiser work
    /// on the best solution while it is within its share of the steps (and the stop condition
    /// does not hold), so that the planner's loop needs no other call.
    pub fn done(&mut self, stop: &StopCondition) -> bool {
        self.done_driving(stop, None)
    }

    /// As [`Run::done`], with the planner's expansion and threads for the optimiser's long
    /// shortcuts ([`crate::Connector`]): what the built-in planners call.
    pub fn done_with(&mut self, stop: &StopCondition, expansion: &mut dyn Expansion, workers: &Workers) -> bool {
        self.done_driving(stop, Some((expansion, workers)))
    }

    fn done_driving(&mut self, stop: &StopCondition, mut drive: Option<(&mut dyn Expansion, &Workers)>) -> bool {
        self.exchange(stop);
        if self.nodes_added == 0 && self.broken.0 >= BROKEN_LIMIT && self.broken.1 > 0 {
            if self.stalled.is_none() {
                let first = self.broken.2.as_ref().map_or_else(String::new, |e| format!(" (the first: {e})"));
                self.stalled = Some(format!(
                    "none of the first {} edges from the start is valid, and {} of them broke the simulation{first}",
                    self.broken.0, self.broken.1
                ));
            }
            self.stop = Some(StopReason::Stalled);
            return true;
        }
        // at the memory bound, once reclaiming frees too little, the tree stops growing: the
        // optimiser (which holds one solution) works on the best solution until it rests or the
        // budget ends, then the run ends
        let at_bound = stop.max_memory_bytes.is_some_and(|m| self.held_bytes >= m);
        // at the budget, first reclaim what branch-and-bound has proved useless, when that may
        // free enough to grow on (the planner does it before its next iteration)
        if at_bound && self.ask_reclaim(stop) {
            return false;
        }
        let mark_best = if stop.reclaim == Reclaim::Off { f64::NEG_INFINITY } else { self.mark.best };
        // in a portfolio only the tree holding the lowest cost known optimises (the others'
        // optimisers would only polish a solution that cannot be the run's)
        let holds_best = self.reported.min(self.best_cost()) <= self.others_best;
        if let Some(o) = self.optimising.as_mut().filter(|_| holds_best) {
            while (at_bound
                || o.optimiser.within_share(self.tree_steps)
                || o.optimiser.tightening_whole_plan(o.control_dim))
                && !o.optimiser.resting()
                && !stop.reached(self.iterations, self.start.elapsed(), true)
            {
                let connector = drive.as_mut().map(|(e, w)| crate::Connector { expansion: &mut **e, workers: w });
                if !o.optimiser.round_with(&o.problem, connector) {
                    continue;
                }
                // a row at each gain of the run's best, at the time it was made
                let cost = o.optimiser.cost();
                if cost >= self.reported {
                    continue;
                }
                self.reported = cost;
                if o.optimiser.prune_with() == crate::PruneWith::Optimised {
                    if let Some(best) = &mut self.best {
                        best.0 = cost;
                    }
                }
                self.trace.push(TraceRow {
                    time_secs: self.start.elapsed().as_secs_f64(),
                    iteration: self.iterations,
                    best_cost: cost,
                    nodes: self.trace.last().map_or(1, |r| r.nodes),
                    optimised: true,
                    stop: None,
                });
                // a lower best may free room in the tree
                if at_bound && cost < mark_best {
                    break;
                }
            }
        }
        if at_bound {
            if self.ask_reclaim(stop) {
                return false;
            }
            self.stop = Some(StopReason::Memory);
            return true;
        }
        self.stop = stop.reason(self.iterations, self.start.elapsed(), self.solved());
        self.stop.is_some()
    }

    /// At the memory budget: asks the planner for a reclaim before its next iteration if one
    /// may be worth it ([`Reclaim::AtBound`]), and marks the run's state so that it is not asked
    /// again until the best cost falls or the tree grows by an eighth.
    fn ask_reclaim(&mut self, stop: &StopCondition) -> bool {
        let best = self.bound();
        // worth a pass over the tree when the best cost has fallen or the tree has grown since
        let worth = best.is_finite() && (best < self.mark.best || self.mark.grown(self.nodes_added, 8, 1));
        if stop.reclaim == Reclaim::Off || !worth {
            return false;
        }
        self.mark = ReclaimMark { best, added: self.nodes_added, len: self.tree_len };
        self.reclaim_due = true;
        true
    }

    /// Reclaims the nodes that can no longer lead to a cheaper solution than the best
    /// ([`Tree::worth_keeping`]; `gone` names the planner's own dead nodes), when the run asks for
    /// it: at the memory budget ([`Reclaim::AtBound`]), or, with [`Reclaim::Always`], when the
    /// tree has grown by half since the last reclaim. A planner calls it at the top of every
    /// iteration; when it returns a [`Remap`], the tree is compacted and renumbered, and the
    /// planner renumbers its own node data and rebuilds its neighbour index from the tree. The
    /// best solution, the finisher's waiting nodes and the observer (told by
    /// [`Observer::reclaimed`]) are renumbered here. `None` when nothing was due or nothing
    /// could be removed.
    pub fn reclaim_if_due(
        &mut self,
        stop: &StopCondition,
        tree: &mut Tree,
        gone: impl Fn(&Tree, NodeId) -> bool,
        observer: &mut dyn Observer,
    ) -> Option<Remap> {
        let best = self.bound();
        let periodic = stop.reclaim == Reclaim::Always
            && best.is_finite()
            && self.mark.grown(self.nodes_added, 2, Reclaim::MIN_GROWTH);
        if !std::mem::take(&mut self.reclaim_due) && !periodic {
            return None;
        }
        self.mark = ReclaimMark { best, added: self.nodes_added, len: tree.len() };
        let protect: Vec<NodeId> =
            self.best.map(|b| b.1).into_iter().chain(self.best_finish.as_ref().map(|f| f.from)).collect();
        let mut keep = Vec::new();
        tree.worth_keeping(best, &protect, |n| gone(tree, n), &mut keep);
        // a pass that would free less than a 64th of the tree is not made (the tree's growth
        // stops at the budget instead of compacting it for a few nodes at a time)
        let removed = keep.iter().filter(|&&k| !k).count();
        if removed == 0 || removed < tree.len() / RECLAIM_AT_LEAST {
            return None;
        }
        let remap = tree.retain(&keep);
        let renumber = |n: &mut NodeId| *n = remap.get(*n).expect("the best solution's nodes are kept");
        if let Some(b) = &mut self.best {
            renumber(&mut b.1);
        }
        if let Some(f) = &mut self.best_finish {
            renumber(&mut f.from);
        }
        if let Some(f) = &mut self.finishing {
            let pending = std::mem::take(&mut f.pending);
            f.pending =
                pending.into_iter().filter_map(|p| remap.get(p.node).map(|node| Pending { node, ..p })).collect();
        }
        self.tree_len = tree.len();
        self.mark.len = tree.len();
        self.reclaimed.reclaims += 1;
        self.reclaimed.nodes += remap.removed() as u64;
        observer.reclaimed(tree, &remap);
        Some(remap)
    }

    /// Hands a new best solution (ending at `node`) to the optimiser.
    fn hand_to_optimiser(&mut self, tree: &Tree) {
        let (Some(o), Some((cost, node))) = (&mut self.optimising, self.best) else { return };
        let s = match &self.best_finish {
            Some(f) => Solution::finished(tree, f, o.control_dim),
            None => Solution::from_tree(tree, node, o.control_dim),
        };
        o.optimiser.offer(&o.problem, &s.plan, cost);
    }

    /// Records a node in the goal; returns whether it improved the best. With a goal pose the
    /// node is in the goal region, and the finisher must reach the pose from its path first
    /// (from this node's, or from a waiting node's when the finisher is within its share).
    pub fn offer(&mut self, tree: &Tree, node: NodeId) -> bool {
        self.tree_steps += tree.edge_steps(node);
        let n = tree.node(node);
        let in_region = match &self.finishing {
            Some(f) => f.problem.goal.contains(&n.pose),
            None => n.in_goal,
        };
        if !in_region || n.g >= self.bound() {
            return false;
        }
        let Some(f) = &mut self.finishing else {
            let g = n.g;
            self.improve(tree, g, node);
            return true;
        };
        let distance = f.goal.distance(&*f.problem.system, tree.state(node));
        f.pending.push(Pending { distance, node });
        // the finisher may do at most its share of all propagation steps (counted, not timed,
        // so that the same seed gives the same tree)
        let mut improved = false;
        while f.finisher.within_share(self.tree_steps) {
            let Some(p) = f.pending.pop() else { break };
            let best = self.best.map_or(f64::INFINITY, |b| b.0).min(self.others_best);
            if tree.node(p.node).g >= best {
                continue;
            }
            let Some(finish) = f.finisher.finish(&f.problem, &f.goal, tree, p.node, best) else { continue };
            let cost = tree.node(finish.from).g + finish.cost;
            if cost < best {
                self.best = Some((cost, p.node));
                self.best_finish = Some(finish);
                improved = true;
            }
        }
        if improved {
            self.improved(tree);
        }
        improved
    }

    fn improve(&mut self, tree: &Tree, cost: f64, node: NodeId) {
        self.best = Some((cost, node));
        self.improved(tree);
    }

    /// A trace row for the new best (from the tree or the finisher), which goes to the
    /// optimiser.
    fn improved(&mut self, tree: &Tree) {
        let cost = self.best_cost();
        self.tree_best = self.tree_best.min(cost);
        if cost < self.reported {
            self.reported = cost;
            self.trace.push(TraceRow {
                time_secs: self.start.elapsed().as_secs_f64(),
                iteration: self.iterations,
                best_cost: cost,
                nodes: tree.len(),
                optimised: false,
                stop: None,
            });
        }
        self.hand_to_optimiser(tree);
    }

    /// Reports a new node to the observer and offers it as a solution.
    pub fn added(&mut self, tree: &Tree, id: NodeId, observer: &mut dyn Observer) {
        self.nodes_added += 1;
        self.tree_len = tree.len();
        observer.node_added(tree, id, self.iterations);
        if self.offer(tree, id) {
            // with a goal pose the improvement may be a node that waited for the finisher
            let best = self.best.map_or(id, |b| b.1);
            observer.solution_improved(tree, best, self.best_cost(), self.iterations);
        }
    }

    /// Ends the run: the last trace row, and the best solution read back from the tree.
    pub fn finish(mut self, tree: Tree, control_dim: usize) -> Outcome {
        let elapsed = self.start.elapsed().as_secs_f64();
        let stop = self.stop.unwrap_or(StopReason::Finished);
        self.trace.push(TraceRow {
            time_secs: elapsed,
            iteration: self.iterations,
            best_cost: self.reported.min(self.best_cost()),
            nodes: tree.len(),
            optimised: false,
            stop: Some(stop),
        });
        let optimised = self.optimising.as_ref().map(|o| &o.optimiser).filter(|o| {
            // the optimiser's solution is the run's when it holds the best cost (it holds the
            // best solution it was given, optimised; a later better one from the tree replaces it)
            self.best.is_some_and(|b| o.cost() <= b.0) && o.end_state().is_some()
        });
        let solution = match (&self.best, &self.best_finish, optimised) {
            (Some((_, n)), _, Some(o)) => {
                let mut s = Solution::from_tree(&tree, *n, control_dim);
                s.plan = o.plan(control_dim);
                s.cost = o.cost();
                s.end_state = o.end_state().expect("checked").to_vec();
                Some(s)
            }
            (Some(_), Some(f), None) => Some(Solution::finished(&tree, f, control_dim)),
            (Some((_, n)), None, None) => Some(Solution::from_tree(&tree, *n, control_dim)),
            (None, _, _) => None,
        };
        Outcome {
            tree,
            solution,
            trace: self.trace,
            iterations: self.iterations,
            elapsed_secs: elapsed,
            propagations: self.propagations,
            finishes: self.finishing.as_ref().map_or_else(FinishStats::default, |f| FinishStats {
                attempts: f.finisher.attempts,
                successes: f.finisher.successes,
                skipped: f.pending.len() as u64,
                steps: f.finisher.total_steps,
            }),
            optimiser: self.optimising.as_ref().map_or_else(OptimiserStats::default, |o| o.optimiser.stats),
            stalled: self.stalled,
            stop,
            peak_held_bytes: self.peak_held_bytes,
            reclaimed: self.reclaimed,
            tree_best_cost: self.tree_best,
        }
    }
}

/// The steps of a tree search that the kit's loop ([`search`]) calls. A planner overrides what
/// makes it different: how it selects a node, whether it accepts an edge, and the node data it
/// keeps in step with the tree ([`Steps::on_added`], [`Steps::on_reclaimed`]); the loop does the
/// rest the same way for every planner (the stop condition and the optimiser's work between
/// iterations, reclaiming, counting iterations, propagations and refusals, reporting every node
/// and every iteration to the observer, the memory count).
///
/// One iteration: [`Steps::select`] a node (its state is then in [`Loop::state`]),
/// [`Steps::expand`] it (by default [`Loop::one_edge`]: one edge from the expansion, added when
/// valid and [`Steps::accept`]ed), [`Steps::after`].
pub trait Steps {
    /// The node to expand this iteration; `None` ends the run (nothing is left to expand).
    fn select(&mut self, lp: &mut Loop<'_>) -> Option<NodeId>;

    /// Expands `sel` and returns the node it added last, if any. The default proposes one plan,
    /// and adds its edge when it is valid and accepted ([`Loop::one_edge`]).
    fn expand(&mut self, lp: &mut Loop<'_>, sel: NodeId) -> Option<NodeId>
    where
        Self: Sized,
    {
        lp.one_edge(self, sel)
    }

    /// Nodes selected and expanded together in a round (1, the default: one at a time). With more,
    /// the loop selects that many nodes from the tree as it is, [`Steps::prepare_round`]
    /// proposes and propagates for all of them at once (the expansions on the threads), and
    /// [`Steps::merge`] adds each one's edges in the round's order. The tree depends on the round's
    /// size, never on the number of threads.
    fn round(&self) -> usize {
        1
    }

    /// With a [`Steps::round`] above 1: the iterations one node at a time before the rounds
    /// begin, unless the run finds its first solution sooner (0, the default: rounds from the
    /// start). Counted, never timed, so the tree still depends only on the round.
    fn round_start(&self) -> u64 {
        0
    }

    /// Proposes and propagates for every node of the round ([`Loop::sels`]). The default: one
    /// plan each from the expansion at once ([`crate::Expansion::propose_round`]), their edges
    /// built and checked on the threads ([`Loop::prepare_one_edge_round`]).
    fn prepare_round(&mut self, lp: &mut Loop<'_>)
    where
        Self: Sized,
    {
        lp.prepare_one_edge_round();
    }

    /// Adds the edges of the round's node `i` (`sel`), returning the last node added. The
    /// default: its edge when it is valid and accepted ([`Loop::merge_one_edge`]).
    fn merge(&mut self, lp: &mut Loop<'_>, i: usize, sel: NodeId) -> Option<NodeId>
    where
        Self: Sized,
    {
        lp.merge_one_edge(self, i, sel)
    }

    /// Whether to add `edge` (valid in the world) from `sel`. The default accepts every edge.
    fn accept(&mut self, _tree: &Tree, _sel: NodeId, _edge: &Candidate) -> bool {
        true
    }

    /// Node `id` was just added to `tree`: the planner's node data grows with it. Called
    /// before the node is reported and offered as a solution.
    fn on_added(&mut self, _tree: &mut Tree, _id: NodeId) {}

    /// The iteration's expansion of `sel` ended, having added `added` (its last node).
    fn after(&mut self, _tree: &Tree, _sel: NodeId, _added: Option<NodeId>) {}

    /// Whether node `n` is already dead for the planner (SST's pruned nodes), so that a
    /// reclaim removes it with the nodes that cannot lead to a cheaper solution.
    fn gone(&self, _tree: &Tree, _n: NodeId) -> bool {
        false
    }

    /// The tree was compacted ([`Run::reclaim_if_due`]): the planner's node data follows
    /// `remap`, and its neighbour indices are rebuilt from `tree`.
    fn on_reclaimed(&mut self, _tree: &Tree, _remap: &Remap) {}

    /// What the planner holds besides the tree (its node data, stores and indices; bytes, in
    /// O(1)): the loop adds the tree's and the observer's ([`Run::hold`]).
    fn held_bytes(&self) -> usize {
        0
    }
}

/// What a planner's steps work with: the problem, the generator, the tree, the propagators, the
/// expansion, the run's book-keeping and the iteration's reused buffers.
pub struct Loop<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// The stop condition.
    pub stop: &'a StopCondition,
    /// The planner's only source of randomness.
    pub rng: ChaCha8Rng,
    /// The tree.
    pub tree: Tree,
    /// The planner thread's propagator.
    pub propagator: Box<dyn Propagator>,
    /// The propagation threads.
    pub workers: Workers,
    /// The book-keeping.
    pub run: Run,
    /// The expansion.
    pub expansion: &'a mut dyn Expansion,
    /// The selected node's state.
    pub state: Vec<f64>,
    /// The expansion's proposals ([`Loop::propose`]).
    pub plans: Vec<Proposal>,
    /// The edge last built ([`Loop::try_edge`]).
    pub edge: Candidate,
    /// This round's selected nodes (with [`Steps::round`] above 1).
    pub sels: Vec<NodeId>,
    /// This round's nodes as the expansion sees them ([`crate::Expansion::propose_round`]).
    pub round: Vec<RoundItem>,
    /// This round's edges, one per node, for the default one-edge round.
    round_edges: Vec<RoundEdge>,
    observer: &'a mut dyn Observer,
}

/// One node's edge in a one-edge round: its state and proposal (moved out of the round's item),
/// the edge built of it, and whether it propagated and is valid.
#[derive(Default)]
struct RoundEdge {
    state: Vec<f64>,
    proposal: Proposal,
    edge: Candidate,
    built: bool,
    valid: bool,
}

impl Loop<'_> {
    /// Asks the expansion for `k` plans from `sel` (its state in [`Loop::state`]) into
    /// [`Loop::plans`].
    pub fn propose(&mut self, sel: NodeId, k: usize, first_expansion: bool) {
        let ctx = ExpansionContext {
            problem: self.problem,
            pose: self.tree.node(sel).pose,
            first_expansion,
            workers: &self.workers,
        };
        self.expansion.propose(&ctx, &self.state, k, &mut self.rng, &mut self.plans);
    }

    /// Makes proposal `i`'s edge from [`Loop::state`] into [`Loop::edge`] and counts it: true
    /// when it propagated and is valid in the world (a refusal and an invalid edge are counted
    /// toward [`BROKEN_LIMIT`]).
    pub fn try_edge(&mut self, i: usize) -> bool {
        self.run.propagations += 1;
        if !build_candidate(self.problem, &mut *self.propagator, &self.state, &mut self.plans[i], &mut self.edge) {
            self.run.refused(self.edge.refused.as_ref());
            return false;
        }
        if !self.edge.is_valid(self.problem) {
            self.run.rejected();
            return false;
        }
        true
    }

    /// Adds [`Loop::edge`] from `parent` to the tree ([`Loop::added`]).
    pub fn add_edge<S: Steps + ?Sized>(&mut self, steps: &mut S, parent: NodeId) -> NodeId {
        let id = self.tree.add_candidate(parent, &self.edge, &*self.problem.system);
        self.added(steps, id);
        id
    }

    /// Node `id` was added to the tree (by [`Loop::add_edge`], or by the planner itself): the
    /// planner's [`Steps::on_added`], then the observer's report and the solution's offer.
    pub fn added<S: Steps + ?Sized>(&mut self, steps: &mut S, id: NodeId) {
        steps.on_added(&mut self.tree, id);
        self.run.added(&self.tree, id, &mut *self.observer);
    }

    /// Fills [`Loop::round`] with the round's nodes ([`Loop::sels`]): each one's pose and state,
    /// and `k(i, node)`'s plans to propose and whether it is the node's first expansion.
    pub fn fill_round(&mut self, mut k: impl FnMut(usize, NodeId) -> (usize, bool)) {
        let n = self.sels.len();
        if self.round.len() < n {
            self.round.resize_with(n, RoundItem::default);
        }
        for (i, &sel) in self.sels.iter().enumerate() {
            let item = &mut self.round[i];
            let node = self.tree.node(sel);
            item.pose = node.pose;
            (item.k, item.first_expansion) = k(i, sel);
            item.state.clear();
            item.state.extend_from_slice(self.tree.state(sel));
        }
    }

    /// Asks the expansion for the round's plans at once ([`crate::Expansion::propose_round`]).
    pub fn propose_round(&mut self) {
        let n = self.sels.len();
        self.expansion.propose_round(self.problem, &self.workers, &mut self.round[..n], &mut self.rng);
    }

    /// The default round: one plan per node from the expansion, each edge built and checked on
    /// the threads (a node's whole edge on one thread), for [`Loop::merge_one_edge`].
    pub fn prepare_one_edge_round(&mut self) {
        self.fill_round(|_, _| (1, true));
        self.propose_round();
        let n = self.sels.len();
        if self.round_edges.len() < n {
            self.round_edges.resize_with(n, RoundEdge::default);
        }
        for (item, e) in self.round[..n].iter_mut().zip(&mut self.round_edges) {
            std::mem::swap(&mut e.state, &mut item.state);
            std::mem::swap(&mut e.proposal, &mut item.out[0]);
        }
        let problem = self.problem;
        self.workers.for_each_coarse(&mut self.round_edges[..n], |_, propagator, e| {
            e.built = build_candidate(problem, propagator, &e.state, &mut e.proposal, &mut e.edge);
            e.valid = e.built && e.edge.is_valid(problem);
        });
    }

    /// Adds node `i`'s edge of the default round from `sel`, when it is valid and accepted
    /// (counted as [`Loop::try_edge`] counts).
    pub fn merge_one_edge<S: Steps + ?Sized>(&mut self, steps: &mut S, i: usize, sel: NodeId) -> Option<NodeId> {
        self.run.propagations += 1;
        let e = &mut self.round_edges[i];
        if !e.built {
            self.run.refused(e.edge.refused.as_ref());
            return None;
        }
        if !e.valid {
            self.run.rejected();
            return None;
        }
        std::mem::swap(&mut self.edge, &mut e.edge);
        if !steps.accept(&self.tree, sel, &self.edge) {
            return None;
        }
        Some(self.add_edge(steps, sel))
    }

    /// The default expansion: one plan from `sel`, its edge added when valid and accepted.
    pub fn one_edge<S: Steps + ?Sized>(&mut self, steps: &mut S, sel: NodeId) -> Option<NodeId> {
        self.propose(sel, 1, true);
        if !self.try_edge(0) || !steps.accept(&self.tree, sel, &self.edge) {
            return None;
        }
        Some(self.add_edge(steps, sel))
    }
}

/// Runs a tree search: the problem from `seed`, on `threads` propagation threads (0: every
/// core), until `stop`; `make` builds the planner's steps from the neighbour index that holds the
/// root (and where the root is stored in it). Every planner here is this loop with its own
/// [`Steps`].
pub fn search<S: Steps>(
    problem: &Problem,
    stop: &StopCondition,
    seed: u64,
    threads: usize,
    expansion: &mut dyn Expansion,
    observer: &mut dyn Observer,
    make: impl FnOnce(NearestNeighbours, [f64; 2]) -> S,
) -> Outcome {
    let Start { rng, tree, nn, root_stored_at, propagator, mut workers, mut run, control_dim } =
        Start::with_threads(problem, seed, threads, observer);
    let mut steps = make(nn, root_stored_at);
    let round = steps.round().max(1);
    if round > 1 {
        // whole expansions go to the threads, whatever the system
        workers = Workers::for_rounds(&*problem.system, threads);
        run.count_propagators(&*problem.system, &workers);
    }
    let mut lp = Loop {
        problem,
        stop,
        rng,
        tree,
        propagator,
        workers,
        run,
        expansion,
        state: Vec::with_capacity(problem.system.state_dim()),
        plans: Vec::new(),
        edge: Candidate::default(),
        sels: Vec::with_capacity(round),
        round: Vec::new(),
        round_edges: Vec::new(),
        observer,
    };
    while !lp.run.done_with(stop, &mut *lp.expansion, &lp.workers) {
        let remap = lp.run.reclaim_if_due(stop, &mut lp.tree, |t, n| steps.gone(t, n), &mut *lp.observer);
        if let Some(remap) = remap {
            steps.on_reclaimed(&lp.tree, &remap);
        }
        if round > 1 && (lp.run.solved() || lp.run.iterations >= steps.round_start()) {
            if !one_round(&mut lp, &mut steps, round) {
                break;
            }
            continue;
        }
        lp.run.iterations += 1;
        let Some(sel) = steps.select(&mut lp) else { break };
        lp.state.clear();
        lp.state.extend_from_slice(lp.tree.state(sel));
        let added = steps.expand(&mut lp, sel);
        steps.after(&lp.tree, sel, added);
        lp.run.hold(lp.tree.used_bytes() + steps.held_bytes() + lp.observer.held_bytes());
        lp.observer.iteration_done(lp.run.iterations, lp.tree.len());
    }
    lp.run.finish(lp.tree, control_dim)
}

/// One round of `round` selections (fewer where the iteration budget ends, or where there is
/// nothing left to select): each node is one iteration, merged in order. Returns false when
/// nothing was selected.
fn one_round<S: Steps>(lp: &mut Loop<'_>, steps: &mut S, round: usize) -> bool {
    let left = lp.stop.max_iterations.map_or(u64::MAX, |m| m.saturating_sub(lp.run.iterations).max(1));
    let n = round.min(usize::try_from(left).unwrap_or(usize::MAX));
    let base = lp.run.iterations;
    lp.sels.clear();
    for _ in 0..n {
        match steps.select(lp) {
            Some(sel) => lp.sels.push(sel),
            None => break,
        }
    }
    if lp.sels.is_empty() {
        lp.run.iterations += 1;
        return false;
    }
    steps.prepare_round(lp);
    for i in 0..lp.sels.len() {
        let sel = lp.sels[i];
        lp.run.iterations = base + i as u64 + 1;
        let added = steps.merge(lp, i, sel);
        steps.after(&lp.tree, sel, added);
        lp.run.hold(lp.tree.used_bytes() + steps.held_bytes() + lp.observer.held_bytes());
        lp.observer.iteration_done(lp.run.iterations, lp.tree.len());
    }
    true
}
