//! [`Portfolio`]: several trees on one problem, a thread each, sharing their best costs.
//!
//! A round of K nodes ([`crate::DirtParams::round`]) shares one tree between the threads, so
//! its selection and its merge stay serial; when one iteration costs a few tens of microseconds
//! (the analytic drives with batched inference) that serial part and the hand-over hold two
//! threads to 1.1-1.3× one. A portfolio gives each thread its own tree instead: nothing is
//! shared but the best cost, exchanged on a [`BoundBoard`] every
//! [`Portfolio::EXCHANGE_EVERY`] iterations, which each tree's branch-and-bound prunes with
//! ([`crate::kit::Run::bound`]). The run's solution is the cheapest of the trees'.
//!
//! Tree 0 runs alone until it has a solution at an exchange (or for
//! [`Portfolio::OTHERS_AFTER`] iterations without one): until then it is the planner alone, so
//! the portfolio finds the planner's first solution at the same iteration, on one thread as
//! soon. The other trees start there, pruning with its cost from their first node.
//!
//! **Determinism.** With a stop condition that does not read the clock (an iteration budget, a
//! first solution), a tree at its checkpoint e reads what each other tree published at its
//! checkpoints before e, waiting for it when that tree is behind: what every tree knows is a
//! function of the iteration counts, so the trees, and the solution, are the same bit for bit
//! however the threads are scheduled. With a time budget the run cannot be reproduced anyway
//! (where it stops depends on the clock), so no tree waits: each reads the latest costs
//! published. Tree 0 is seeded with the run's seed, so a portfolio of one tree is the planner
//! alone, bit for bit.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, PoisonError};
use std::time::Duration;

use crate::observer::{EventLog, Observer};
use crate::stop::{StopCondition, StopReason};
use crate::tree::{NodeId, Remap, Tree};
use crate::{FinishStats, Outcome, Planner, Problem, ReclaimStats, TraceRow};

/// The most trees a portfolio runs.
pub const MAX_TREES: usize = 256;

/// Where the trees of a [`Portfolio`] publish their best costs. One per run.
#[derive(Debug)]
pub(crate) struct BoundBoard {
    every: u64,
    wait: bool,
    /// The checkpoint of tree 0 at which the other trees start, at the latest.
    start_after: u64,
    state: Mutex<State>,
    changed: Condvar,
    /// How many trees may run at once (fewer than the trees: they take turns, one checkpoint
    /// at a time, first come first served).
    permits: usize,
    trees: usize,
    turns: Mutex<Turns>,
    turned: Condvar,
}

/// The board's state: what each tree published, and when the trees past the first started.
#[derive(Debug)]
struct State {
    slots: Vec<Slot>,
    /// Tree 0's checkpoint at which the others started, and its best cost then.
    start: Option<(u64, f64)>,
}

/// Who runs: how many trees hold a turn, and who waits for one, in order.
#[derive(Debug, Default)]
struct Turns {
    running: usize,
    queue: VecDeque<usize>,
}

/// What one tree has published: its last few checkpoints (epoch, best cost), oldest first, and
/// its final best once it has ended. A tree past the first counts its checkpoints from the
/// one of tree 0 at which it started (`offset`), where it has published ∞.
#[derive(Debug, Default)]
struct Slot {
    published: VecDeque<(u64, f64)>,
    last_epoch: Option<u64>,
    finished: Option<f64>,
    offset: u64,
}

impl Slot {
    fn publish(&mut self, epoch: u64, cost: f64) {
        if self.published.len() == KEPT {
            self.published.pop_front();
        }
        self.published.push_back((epoch, cost));
        self.last_epoch = Some(epoch);
    }
}

/// Checkpoints a slot keeps. A tree at checkpoint e needs another tree's latest checkpoint
/// before e; that tree may be at most two checkpoints past e-1 (it waits for this tree's e),
/// so four suffice.
const KEPT: usize = 4;

impl State {
    /// The trees past the first start at tree 0's checkpoint `epoch`, knowing its `cost`.
    fn start_at(&mut self, epoch: u64, cost: f64) {
        if self.start.is_some() {
            return;
        }
        self.start = Some((epoch, cost));
        for s in &mut self.slots[1..] {
            s.offset = epoch;
            s.publish(epoch, f64::INFINITY);
        }
    }
}

impl BoundBoard {
    /// A board for `trees` trees exchanging every `every` iterations (at least 1); `wait`: a
    /// tree waits for the others' earlier checkpoints (the deterministic exchange) rather than
    /// reading the latest costs published. The trees past the first start once tree 0 has a
    /// solution at a checkpoint, or at its checkpoint `start_after` (0: at once), or when it
    /// ends. At most `permits` of the trees run at once (at least 1; the others wait for a
    /// turn, taken at each checkpoint).
    pub(crate) fn new(trees: usize, every: u64, wait: bool, start_after: u64, permits: usize) -> Arc<Self> {
        let trees = trees.max(1);
        let mut state = State { slots: (0..trees).map(|_| Slot::default()).collect(), start: None };
        if start_after == 0 {
            state.start_at(0, f64::INFINITY);
        }
        Arc::new(BoundBoard {
            every: every.max(1),
            wait,
            start_after,
            state: Mutex::new(state),
            changed: Condvar::new(),
            permits: permits.clamp(1, trees),
            trees,
            turns: Mutex::new(Turns::default()),
            turned: Condvar::new(),
        })
    }

    /// Whether the trees take turns (fewer permits than trees).
    fn turns_taken(&self) -> bool {
        self.permits < self.trees
    }

    /// Waits for a turn of tree `tree` (first come first served).
    fn acquire(&self, tree: usize) {
        let mut t = self.turns.lock().unwrap_or_else(PoisonError::into_inner);
        t.queue.push_back(tree);
        while !(t.queue.front() == Some(&tree) && t.running < self.permits) {
            t = self.turned.wait(t).unwrap_or_else(PoisonError::into_inner);
        }
        t.queue.pop_front();
        t.running += 1;
        drop(t);
        self.turned.notify_all();
    }

    /// Gives a turn back.
    fn release(&self) {
        let mut t = self.turns.lock().unwrap_or_else(PoisonError::into_inner);
        t.running = t.running.saturating_sub(1);
        drop(t);
        self.turned.notify_all();
    }

    /// The handle of tree `tree` (`None` past the board's trees).
    pub(crate) fn handle(self: &Arc<Self>, tree: usize) -> Option<SharedBound> {
        (tree < self.trees).then(|| SharedBound { board: self.clone(), tree })
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    fn wait_changed<'a>(&self, state: std::sync::MutexGuard<'a, State>) -> std::sync::MutexGuard<'a, State> {
        self.changed.wait_timeout(state, Duration::from_millis(20)).unwrap_or_else(PoisonError::into_inner).0
    }
}

/// One tree's handle on the board of a [`Portfolio`], carried in its [`StopCondition::share`]:
/// the run ([`crate::kit::Run`]) publishes its best cost at each checkpoint and prunes with the
/// others'. Only a portfolio makes them.
#[derive(Debug, Clone)]
pub struct SharedBound {
    board: Arc<BoundBoard>,
    tree: usize,
}

impl SharedBound {
    /// Iterations between checkpoints.
    pub fn every(&self) -> u64 {
        self.board.every
    }

    /// The tree's index in its portfolio.
    pub fn tree(&self) -> usize {
        self.tree
    }

    /// The lowest best cost of the other trees when this tree started (∞ for tree 0, which
    /// starts first).
    pub fn at_start(&self) -> f64 {
        if self.tree == 0 {
            return f64::INFINITY;
        }
        self.board.lock().start.map_or(f64::INFINITY, |s| s.1)
    }

    /// Publishes `own` (this tree's best cost) at its checkpoint `epoch` (its iterations over
    /// [`SharedBound::every`]; increasing) and returns the lowest best cost of the other trees,
    /// as the exchange rule says (see the module's doc). A wait ends early when `cancel` is set.
    pub fn exchange(&self, epoch: u64, own: f64, cancel: Option<&AtomicBool>) -> f64 {
        let board = &*self.board;
        if !board.turns_taken() {
            return self.exchange_now(epoch, own, cancel);
        }
        // the turn goes to the next tree while this one waits for its own
        board.release();
        let lowest = self.exchange_now(epoch, own, cancel);
        board.acquire(self.tree);
        lowest
    }

    fn exchange_now(&self, local: u64, own: f64, cancel: Option<&AtomicBool>) -> f64 {
        let board = &*self.board;
        let mut state = board.lock();
        let epoch = local + state.slots[self.tree].offset;
        state.slots[self.tree].publish(epoch, own);
        if self.tree == 0 && (own.is_finite() || epoch >= board.start_after) {
            state.start_at(epoch, own);
        }
        board.changed.notify_all();
        loop {
            let cancelled = cancel.is_some_and(|c| c.load(Ordering::Relaxed));
            let started = state.start.is_some();
            let mut lowest = f64::INFINITY;
            let mut behind = false;
            for (j, s) in state.slots.iter().enumerate() {
                if j == self.tree || (j > 0 && !started) {
                    // a tree that has not started has published nothing
                    continue;
                }
                if !board.wait || cancelled {
                    let latest = s.published.back().map_or(f64::INFINITY, |p| p.1);
                    lowest = lowest.min(s.finished.unwrap_or(latest).min(latest));
                } else if epoch <= 1 || s.last_epoch.is_some_and(|e| e + 1 >= epoch) {
                    // the latest checkpoint before `epoch`: fixed now that it has passed it
                    let before = s.published.iter().rev().find(|p| p.0 < epoch).map_or(f64::INFINITY, |p| p.1);
                    lowest = lowest.min(before);
                } else if let Some(f) = s.finished {
                    lowest = lowest.min(f);
                } else {
                    behind = true;
                }
            }
            if !behind {
                return lowest;
            }
            state = board.wait_changed(state);
        }
    }

    /// Waits until this tree may start: at once for tree 0, and for the others until tree 0
    /// has a solution at a checkpoint, reaches the board's start, or ends (or `cancel` is set).
    fn wait_for_start(&self, cancel: Option<&AtomicBool>) {
        let mut state = self.board.lock();
        while self.tree > 0 && state.start.is_none() && !cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            state = self.board.wait_changed(state);
        }
    }

    /// Marks the tree as ended with best cost `best`: no other tree waits for it any more.
    pub fn finish(&self, best: f64) {
        let mut state = self.board.lock();
        if state.slots[self.tree].finished.is_none() {
            state.slots[self.tree].finished = Some(best);
            if self.tree == 0 {
                let at = state.slots[0].last_epoch.unwrap_or(0);
                state.start_at(at, best);
            }
        }
        drop(state);
        self.board.changed.notify_all();
    }
}

/// A tree's run on the board: it waits for its first turn, and when it ends (or its planner
/// unwinds) it is marked as ended, so that no other tree waits for it, and gives its turn back.
struct OnBoard<'a>(&'a SharedBound);

impl<'a> OnBoard<'a> {
    fn start(share: &'a SharedBound, cancel: Option<&AtomicBool>) -> Self {
        share.wait_for_start(cancel);
        if share.board.turns_taken() {
            share.board.acquire(share.tree);
        }
        OnBoard(share)
    }
}

impl Drop for OnBoard<'_> {
    fn drop(&mut self) {
        self.0.finish(f64::INFINITY);
        if self.0.board.turns_taken() {
            self.0.board.release();
        }
    }
}

/// The seed of tree `tree` of a portfolio seeded with `seed`: `seed` itself for tree 0 (a
/// portfolio of one is the planner alone), a SplitMix64 mix of both for the others.
pub fn tree_seed(seed: u64, tree: usize) -> u64 {
    if tree == 0 {
        return seed;
    }
    let mut z = seed ^ (tree as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Several planners on one problem, each growing its own tree on its own thread, sharing their
/// best costs for branch-and-bound (see the module's doc). The first tree runs on the calling
/// thread and is the one the observer sees as it grows (its nodes, its solutions), told the
/// iterations of all the trees; the others keep their events (an [`EventLog`] each, counted in
/// their memory). The outcome is the cheapest tree's (ties: the lower index), its `tree` that
/// tree; when it is not the first, the observer is handed it with its events at the end
/// ([`Observer::tree_replaced`]), so a recording made from the events shows the tree the
/// solution is in. The outcome has the iterations, propagations, the finisher's and the
/// optimiser's counts and the memory peaks summed over the trees, and a trace of the
/// improvements of the run's best, whichever tree made them (a row's `iteration` and `nodes`
/// are that tree's).
///
/// The stop condition is shared out: each tree gets an equal part of the iteration budget and
/// of the memory budget, the same time budget and the same cancel flag; with
/// [`StopCondition::first_solution`] every tree stops once any has a solution. The trace's times
/// are from the portfolio's start.
///
/// ```
/// use std::sync::Arc;
/// use tread_core::{AlwaysValid, Pose2};
/// use tread_plan::{Dirt, DirtParams, GoalRegion, Planner, Portfolio, Problem, RandomExpansion, StopCondition};
///
/// let robot = tread_systems::builtin::robot("first-order").unwrap().unwrap();
/// let problem = Problem::new(robot.system.clone(), Arc::new(AlwaysValid), Pose2::new(1.0, 1.0, 0.0),
///     GoalRegion::new(8.0, 6.0, robot.goal_radius_m), [0.0, 0.0, 10.0, 10.0]);
/// let tree = || -> Box<dyn Planner> { Box::new(Dirt::new(DirtParams::default(), RandomExpansion::new(robot.hold_steps))) };
/// let mut two = Portfolio::new(vec![tree(), tree()]).unwrap();
/// let out = two.solve(&problem, &StopCondition::iterations(4000), 7, &mut ());
/// assert_eq!(out.iterations, 4000);
/// out.solution.expect("open field: solved").validate(&problem).expect("it replays");
/// ```
pub struct Portfolio {
    planners: Vec<Box<dyn Planner>>,
    every: u64,
    others_after: u64,
    threads: usize,
}

impl std::fmt::Debug for Portfolio {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Portfolio")
            .field("trees", &self.planners.len())
            .field("every", &self.every)
            .field("others_after", &self.others_after)
            .field("threads", &self.threads)
            .finish()
    }
}

impl Portfolio {
    /// Iterations between two exchanges of the best costs, by default. At 20 000-40 000
    /// iterations a second a tree learns the others' best within 10-25 ms; a deterministic
    /// tree waits only when it is a whole exchange ahead of another.
    pub const EXCHANGE_EVERY: u64 = 256;

    /// Tree 0's iterations after which the other trees start if it has no solution yet, by
    /// default (8 exchanges; DIRT's rounds likewise wait 2 000, [`crate::DirtParams::round_start`]).
    /// Until its first solution tree 0 is the planner alone, so the portfolio finds the planner's
    /// first solution at the same iteration, and on one thread as soon.
    pub const OTHERS_AFTER: u64 = 2048;

    /// A portfolio of `planners`, one tree each (`None` when there are none or more than
    /// [`MAX_TREES`]).
    pub fn new(planners: Vec<Box<dyn Planner>>) -> Option<Self> {
        (1..=MAX_TREES).contains(&planners.len()).then(|| Portfolio {
            threads: planners.len(),
            planners,
            every: Self::EXCHANGE_EVERY,
            others_after: Self::OTHERS_AFTER,
        })
    }

    /// Starts the other trees once tree 0 has a solution (at its next exchange) or has made
    /// `iterations` iterations (rounded down to exchanges; 0: all trees start at once).
    pub fn others_after(mut self, iterations: u64) -> Self {
        self.others_after = iterations;
        self
    }

    /// Runs at most `threads` trees at once (0: one per core; by default one per tree). With
    /// fewer threads than trees, the trees take turns, one checkpoint at a time (each still
    /// on a thread of its own, all but `threads` of them waiting); the result does not depend on
    /// it.
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = crate::resolve_threads(threads);
        self
    }

    /// Exchanges the best costs every `every` iterations (at least 1).
    pub fn exchange_every(mut self, every: u64) -> Self {
        self.every = every.max(1);
        self
    }

    /// The number of trees.
    pub fn trees(&self) -> usize {
        self.planners.len()
    }
}

/// Tree `i`'s share of a budget `n` split over `trees`.
fn share(n: u64, trees: usize, i: usize) -> u64 {
    let t = trees as u64;
    n / t + u64::from((i as u64) < n % t)
}

/// The first tree's view for the run's observer: its events, with the iterations of all the
/// trees.
struct Counted<'a> {
    inner: &'a mut dyn Observer,
    total: &'a AtomicU64,
    seen: u64,
}

impl Observer for Counted<'_> {
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        self.inner.node_added(tree, node, iteration);
    }
    fn solution_improved(&mut self, tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.inner.solution_improved(tree, node, cost, iteration);
    }
    fn iteration_done(&mut self, iteration: u64, nodes: usize) {
        let all = self.total.fetch_add(iteration - self.seen, Ordering::Relaxed) + iteration - self.seen;
        self.seen = iteration;
        self.inner.iteration_done(all, nodes);
    }
    fn reclaimed(&mut self, tree: &Tree, remap: &Remap) {
        self.inner.reclaimed(tree, remap);
    }
    fn tree_replaced(&mut self, tree: &Tree, events: &EventLog) {
        self.inner.tree_replaced(tree, events);
    }
    fn reads_edge_poses(&self) -> bool {
        self.inner.reads_edge_poses()
    }
    fn held_bytes(&self) -> usize {
        self.inner.held_bytes()
    }
}

/// The other trees' view: it counts their iterations and keeps their events, for the run's
/// observer when one of them is the outcome's tree ([`Observer::tree_replaced`]).
struct Counter<'a> {
    total: &'a AtomicU64,
    seen: u64,
    events: EventLog,
}

impl Observer for Counter<'_> {
    fn iteration_done(&mut self, iteration: u64, _nodes: usize) {
        self.total.fetch_add(iteration - self.seen, Ordering::Relaxed);
        self.seen = iteration;
    }
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        self.events.node_added(tree, node, iteration);
    }
    fn solution_improved(&mut self, tree: &Tree, node: NodeId, cost: f64, iteration: u64) {
        self.events.solution_improved(tree, node, cost, iteration);
    }
    fn reclaimed(&mut self, tree: &Tree, remap: &Remap) {
        self.events.reclaimed(tree, remap);
    }
    fn reads_edge_poses(&self) -> bool {
        false
    }
    fn held_bytes(&self) -> usize {
        self.events.held_bytes()
    }
}

impl Planner for Portfolio {
    fn name(&self) -> &str {
        self.planners[0].name()
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let trees = self.planners.len();
        if trees == 1 {
            return self.planners[0].solve(problem, stop, seed, observer);
        }
        let board =
            BoundBoard::new(trees, self.every, stop.max_time.is_none(), self.others_after / self.every, self.threads);
        let stops: Vec<StopCondition> = (0..trees)
            .map(|i| StopCondition {
                max_iterations: stop.max_iterations.map(|n| share(n, trees, i)),
                max_memory_bytes: stop.max_memory_bytes.map(|m| (m / trees).max(1)),
                share: board.handle(i),
                ..stop.clone()
            })
            .collect();
        let total = AtomicU64::new(0);
        let began = std::time::Instant::now();
        let (first, rest) = self.planners.split_at_mut(1);
        let mut outcomes: Vec<Option<(Outcome, EventLog)>> = std::thread::scope(|scope| {
            let handles: Vec<_> = rest
                .iter_mut()
                .zip(&stops[1..])
                .enumerate()
                .map(|(k, (planner, stop))| {
                    let total = &total;
                    let began = &began;
                    let share = stop.share.as_ref().expect("set above");
                    let spawned = std::thread::Builder::new().name(format!("tread-tree-{}", k + 1)).spawn_scoped(
                        scope,
                        move || {
                            let _on = OnBoard::start(share, stop.cancel.as_deref());
                            let begun = began.elapsed().as_secs_f64();
                            let mut view = Counter { total, seen: 0, events: EventLog::default() };
                            let mut out = planner.solve(problem, stop, tree_seed(seed, k + 1), &mut view);
                            share.finish(solution_cost(&out));
                            // its times from the portfolio's start, not its own
                            for row in &mut out.trace {
                                row.time_secs += begun;
                            }
                            out.elapsed_secs += begun;
                            (out, view.events)
                        },
                    );
                    if spawned.is_err() {
                        // no thread for it: the others must not wait for it
                        share.finish(f64::INFINITY);
                    }
                    spawned
                })
                .collect();
            let share = stops[0].share.as_ref().expect("set above");
            let out0 = {
                let _on = OnBoard::start(share, stop.cancel.as_deref());
                let mut view = Counted { inner: observer, total: &total, seen: 0 };
                let out = first[0].solve(problem, &stops[0], seed, &mut view);
                share.finish(solution_cost(&out));
                out
            };
            let mut outs = vec![Some((out0, EventLog::default()))];
            for h in handles {
                // a tree that could not start (no thread left) or unwound leaves no outcome
                outs.push(h.ok().and_then(|h| match h.join() {
                    Ok(o) => Some(o),
                    Err(panic) => std::panic::resume_unwind(panic),
                }));
            }
            outs
        });
        let (outcome, events) = merge(&mut outcomes);
        if let Some(events) = events {
            observer.tree_replaced(&outcome.tree, &events);
        }
        outcome
    }
}

/// The cost of an outcome's solution (∞ without one).
fn solution_cost(o: &Outcome) -> f64 {
    o.solution.as_ref().map_or(f64::INFINITY, |s| s.cost)
}

/// The portfolio's outcome from its trees' (the first is always there), with the events of its
/// tree when that is not the first's.
fn merge(outcomes: &mut [Option<(Outcome, EventLog)>]) -> (Outcome, Option<EventLog>) {
    let (all, mut logs): (Vec<Outcome>, Vec<EventLog>) = outcomes.iter_mut().filter_map(Option::take).unzip();
    // the cheapest; ties go to the lower index
    let mut winner_at = 0;
    for (i, o) in all.iter().enumerate() {
        if solution_cost(o) < solution_cost(&all[winner_at]) {
            winner_at = i;
        }
    }
    // the run's improvements in time order, whichever tree made them
    let mut rows: Vec<(f64, usize, TraceRow)> = Vec::new();
    for (i, o) in all.iter().enumerate() {
        rows.extend(o.trace.iter().filter(|r| r.stop.is_none()).map(|r| (r.time_secs, i, *r)));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut trace = Vec::new();
    let mut lowest = f64::INFINITY;
    for (_, _, r) in rows {
        if r.best_cost < lowest {
            lowest = r.best_cost;
            trace.push(r);
        }
    }
    let sum = |f: &dyn Fn(&Outcome) -> u64| all.iter().map(f).sum::<u64>();
    let iterations = sum(&|o| o.iterations);
    let propagations = sum(&|o| o.propagations);
    let finishes = FinishStats {
        attempts: sum(&|o| o.finishes.attempts),
        successes: sum(&|o| o.finishes.successes),
        skipped: sum(&|o| o.finishes.skipped),
        steps: sum(&|o| o.finishes.steps),
    };
    let optimiser = crate::OptimiserStats {
        solutions: sum(&|o| o.optimiser.solutions),
        rounds: sum(&|o| o.optimiser.rounds),
        improvements: sum(&|o| o.optimiser.improvements),
        steps: sum(&|o| o.optimiser.steps),
        tighten_attempts: sum(&|o| o.optimiser.tighten_attempts),
        tightened: sum(&|o| o.optimiser.tightened),
        pursuits: sum(&|o| o.optimiser.pursuits),
        pursued: sum(&|o| o.optimiser.pursued),
        route_pursuits: sum(&|o| o.optimiser.route_pursuits),
        routed: sum(&|o| o.optimiser.routed),
    };
    let reclaimed = ReclaimStats { reclaims: sum(&|o| o.reclaimed.reclaims), nodes: sum(&|o| o.reclaimed.nodes) };
    let peak_held_bytes = all.iter().map(|o| o.peak_held_bytes).sum();
    let tree_best_cost = all.iter().map(|o| o.tree_best_cost).fold(f64::INFINITY, f64::min);
    let elapsed_secs = all.iter().map(|o| o.elapsed_secs).fold(0.0, f64::max);
    // the run stalled only if every tree did
    let stalled = if all.iter().all(|o| o.stalled.is_some()) { all[0].stalled.clone() } else { None };
    let stop = if stalled.is_some() {
        StopReason::Stalled
    } else {
        all.iter().map(|o| o.stop).find(|s| *s != StopReason::Stalled).unwrap_or(all[0].stop)
    };
    let mut all = all;
    let w = all.swap_remove(winner_at);
    let events = (winner_at > 0).then(|| logs.swap_remove(winner_at));
    trace.push(TraceRow {
        time_secs: elapsed_secs,
        iteration: iterations,
        best_cost: lowest.min(solution_cost(&w)),
        nodes: w.tree.len(),
        optimised: false,
        stop: Some(stop),
    });
    let outcome = Outcome {
        tree: w.tree,
        solution: w.solution,
        trace,
        iterations,
        elapsed_secs,
        propagations,
        finishes,
        optimiser,
        stalled,
        stop,
        peak_held_bytes,
        reclaimed,
        tree_best_cost,
    };
    (outcome, events)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tree_reads_the_others_latest_checkpoint_before_its_own_and_waits_for_it() {
        let board = BoundBoard::new(2, 10, true, 0, 2);
        let (a, b) = (board.handle(0).unwrap(), board.handle(1).unwrap());
        assert!(board.handle(2).is_none());
        // nothing comes before the first checkpoint
        assert_eq!(b.exchange(1, 9.0, None), f64::INFINITY);
        assert_eq!(a.exchange(1, 5.0, None), f64::INFINITY);
        // b at its checkpoint 2 takes a's 1
        assert_eq!(b.exchange(2, 8.0, None), 5.0);
        // b at 4 needs a's latest before 4, so it waits until a has passed 3 (a skips 2)
        let late = std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(50));
            assert_eq!(a.exchange(3, 4.0, None), 8.0);
            assert_eq!(a.exchange(5, 3.0, None), 7.0);
            a.finish(2.0);
        });
        assert_eq!(b.exchange(4, 7.0, None), 4.0);
        // a ended before b's checkpoint 9: its final cost
        late.join().unwrap();
        assert_eq!(b.exchange(9, 7.0, None), 2.0);
    }

    #[test]
    fn without_waiting_a_tree_reads_the_latest_costs_and_a_cancel_ends_a_wait() {
        let board = BoundBoard::new(3, 10, false, 0, 3);
        let (a, b) = (board.handle(0).unwrap(), board.handle(1).unwrap());
        assert_eq!(a.exchange(7, 5.0, None), f64::INFINITY);
        assert_eq!(b.exchange(1, 6.0, None), 5.0);
        let waiting = BoundBoard::new(2, 10, true, 0, 2);
        let cancel = AtomicBool::new(true);
        // the other tree never comes: cancelled, it takes what there is
        assert_eq!(waiting.handle(0).unwrap().exchange(5, 1.0, Some(&cancel)), f64::INFINITY);
    }

    #[test]
    fn trees_take_turns_when_there_are_fewer_threads() {
        // one permit for two trees, each publishing four checkpoints: the waits hand the turn
        // over, so both get through
        let board = BoundBoard::new(2, 1, true, 0, 1);
        let run = |i: usize| {
            let share = board.handle(i).unwrap();
            move || {
                let _on = OnBoard::start(&share, None);
                let mut seen = Vec::new();
                for e in 1..=4 {
                    seen.push(share.exchange(e, (10 * i + e as usize) as f64, None));
                }
                share.finish(0.0);
                seen
            }
        };
        let (t0, t1) = (std::thread::spawn(run(0)), std::thread::spawn(run(1)));
        let inf = f64::INFINITY;
        assert_eq!(t0.join().unwrap(), vec![inf, 11.0, 12.0, 13.0]);
        assert_eq!(t1.join().unwrap(), vec![inf, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn budgets_are_shared_out_exactly_and_tree_zero_keeps_the_seed() {
        assert_eq!((0..3).map(|i| share(10, 3, i)).collect::<Vec<_>>(), vec![4, 3, 3]);
        assert_eq!((0..4).map(|i| share(2, 4, i)).sum::<u64>(), 2);
        assert_eq!(tree_seed(42, 0), 42);
        assert_ne!(tree_seed(42, 1), tree_seed(42, 2));
        assert_ne!(tree_seed(42, 1), 42);
        assert!(Portfolio::new(Vec::new()).is_none());
    }
}
