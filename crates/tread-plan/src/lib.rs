//! # tread-plan
//!
//! Propagation-only kinodynamic planners: they only ever forward-propagate controls.
//!
//! - [`Problem`]: system, validity, start state, [`GoalRegion`], cost, heuristics, workspace.
//! - [`StopCondition`]: iterations, wall time, first solution, external cancel. Combine them
//!   freely.
//! - [`Dirt`] (dominance-informed regions with Blossom expansion, asymptotically optimal),
//!   [`Rrt`] (kinodynamic RRT) and [`Sst`] (stable sparse RRT, Li, Littlefield & Bekris 2016).
//!   All implement [`Planner`] over an [`Expansion`] plug-in; [`RandomExpansion`] is the
//!   classic one, and the learned expansions of later crates plug in the same way.
//! - [`Portfolio`]: several trees on one problem, a thread each, sharing their best costs (the
//!   way an analytic drive uses several cores).
//! - [`Tree`]: the search tree, nodes in an arena addressed by [`NodeId`].
//! - [`Solution`] and [`Solution::validate`]: an independent replay of the plan from the start.
//! - [`Observer`]: planner events for visualisation and logs. The planners know nothing of rerun.
//! - [`kit`]: the pieces the three planners are built from (start, candidate edges, run
//!   book-keeping), public so a [`Planner`] can be written in another crate.
//!
//! The same seed gives the same tree bit for bit, as long as the stop condition does not
//! depend on wall time.
//!
//! ```
//! use std::sync::Arc;
//! use tread_core::{AlwaysValid, DurationCost, Pose2};
//! use tread_plan::{Dirt, DirtParams, GoalRegion, Planner, Problem, RandomExpansion, StopCondition};
//!
//! let robot = tread_systems::builtin::robot("first-order").unwrap().unwrap();
//! let problem = Problem::new(robot.system.clone(), Arc::new(AlwaysValid), Pose2::new(1.0, 1.0, 0.0),
//!     GoalRegion::new(8.0, 6.0, robot.goal_radius_m), [0.0, 0.0, 10.0, 10.0]);
//! let mut dirt = Dirt::new(DirtParams::default(), RandomExpansion::new(robot.hold_steps));
//! let out = dirt.solve(&problem, &StopCondition::iterations(3000), 7, &mut ());
//! let solution = out.solution.expect("open field: solved");
//! solution.validate(&problem).expect("the replay agrees with the tree");
//! assert!(solution.cost >= problem.lower_bound_secs());
//! ```

mod dirt;
mod expansion;
mod finish;
pub mod gates;
pub mod kit;
mod nn;
mod observer;
mod optimise;
pub mod params;
mod portfolio;
mod problem;
mod rrt;
mod solution;
mod sst;
mod stop;
mod tighten;
mod tree;
mod workers;

pub use dirt::{Dirt, DirtParams};
pub use expansion::{
    reset_proposals, Expansion, ExpansionContext, Proposal, RandomExpansion, RoundItem, Track, TrackAim,
};
pub use finish::{Finish, Finisher, FinisherParams, GoalPose, MAX_FINISH_STEPS};
pub use gates::{Gates, GatesParams};
pub use nn::{NearestNeighbours, NN_BYTES_PER_POINT};
pub use observer::{EventLog, Observer};
pub use optimise::{
    Connector, Optimiser, OptimiserParams, OptimiserStats, PruneWith, PURSUIT_LOOKAHEADS, ROUTE_LOOKAHEADS,
};
pub use params::{Build, Param, ParamError, Registered, Tunables};
pub use portfolio::{tree_seed, Portfolio, SharedBound, MAX_TREES};
pub use problem::{EuclideanCostToGo, GoalRegion, Problem};
pub use rrt::{Rrt, RrtParams};
pub use solution::{Solution, ValidationError};
pub use sst::{Sst, SstParams};
pub use stop::{Reclaim, StopCondition, StopReason};
pub use tighten::TightenParams;
pub use tree::{Edge, Node, NodeId, Remap, Tree};
pub use workers::{resolve_threads, Workers};

/// A planner: builds a tree from the problem's start until the stop condition holds.
pub trait Planner: Send {
    /// Short name (`dirt`, `rrt`, `sst`).
    fn name(&self) -> &str;

    /// Plans with a generator seeded by `seed`, reporting to `observer`.
    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome;
}

/// One row of the anytime trace, written whenever the best cost improves (and at the end).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TraceRow {
    /// Seconds since the start of `solve`.
    pub time_secs: f64,
    /// Iterations done.
    pub iteration: u64,
    /// Best solution cost so far (∞ before the first).
    pub best_cost: f64,
    /// Tree size.
    pub nodes: usize,
    /// Whether the improvement came from the optimiser ([`Optimiser`]) rather than the tree
    /// or the finisher.
    pub optimised: bool,
    /// On the last row, written when the run ends: why it stopped (as [`Outcome::stop`]);
    /// `None` on the rows of improvements.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop: Option<StopReason>,
}

/// What a planner returns.
#[derive(Debug)]
pub struct Outcome {
    /// The final tree.
    pub tree: Tree,
    /// The best solution, if any.
    pub solution: Option<Solution>,
    /// The anytime trace.
    pub trace: Vec<TraceRow>,
    /// Iterations done.
    pub iterations: u64,
    /// Wall time of `solve`.
    pub elapsed_secs: f64,
    /// Propagations made (edges tried).
    pub propagations: u64,
    /// With a goal pose: what the finisher did with the region nodes (all zero without one).
    pub finishes: FinishStats,
    /// With optimisation ([`Problem::optimise`]): what the optimiser did (all zero without).
    pub optimiser: OptimiserStats,
    /// Why the run ended before its budget: every one of the first propagations from the start
    /// broke the simulation ([`kit::BROKEN_LIMIT`]); `None` for a run that ran its budget.
    pub stalled: Option<String>,
    /// Why the run stopped.
    pub stop: StopReason,
    /// The most the planner held at once, by its own count ([`kit::Run::hold`]; bytes): what
    /// [`StopCondition::max_memory_bytes`] is compared with.
    pub peak_held_bytes: usize,
    /// What reclaiming the useless nodes did ([`StopCondition::reclaim`]).
    pub reclaimed: ReclaimStats,
    /// The cheapest solution the tree (or the finisher) found by itself, before the optimiser
    /// (∞ before its first). With [`PruneWith::Tree`] the trace shows only what lowered the run's best,
    /// so the tree's own best is kept here.
    pub tree_best_cost: f64,
}

/// What reclaiming did in a run ([`Reclaim`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ReclaimStats {
    /// Reclaims that removed at least one node.
    pub reclaims: u64,
    /// Nodes removed, all told.
    pub nodes: u64,
}

/// What the finisher did in a run with a goal pose.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FinishStats {
    /// Region nodes handed to the finisher.
    pub attempts: u64,
    /// Attempts that reached the goal pose with a valid trajectory.
    pub successes: u64,
    /// Region nodes still waiting for it at the end, since it had taken its share of the
    /// propagation steps ([`FinisherParams::work_share`]).
    pub skipped: u64,
    /// Propagation steps of all its attempts.
    pub steps: u64,
}

impl Outcome {
    /// Time and iteration of the first solution, if one was found.
    pub fn first_solution(&self) -> Option<&TraceRow> {
        self.trace.iter().find(|r| r.best_cost.is_finite())
    }
}
