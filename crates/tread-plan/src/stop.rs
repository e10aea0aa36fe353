//! [`StopCondition`]: when a planner stops, and [`StopReason`]: why it did.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Stop when any of the set limits is reached.
#[derive(Debug, Clone, Default)]
pub struct StopCondition {
    /// Iteration budget.
    pub max_iterations: Option<u64>,
    /// Wall-time budget.
    pub max_time: Option<Duration>,
    /// Stop at the first solution.
    pub first_solution: bool,
    /// Set to true from elsewhere to stop.
    pub cancel: Option<Arc<AtomicBool>>,
    /// Memory budget (bytes) of what the planner holds: its tree, its per-node data, its stores
    /// of waiting edges, its neighbour index and the observer's buffers, counted by the planner
    /// ([`crate::kit::Run::hold`]), not read from the process. A run whose count reaches it
    /// stops before its next iteration ([`StopReason::Memory`]), with its best solution, unless
    /// [`StopCondition::reclaim`] frees enough first.
    pub max_memory_bytes: Option<usize>,
    /// When the planner gives back the nodes branch-and-bound has proved useless ([`Reclaim`]).
    pub reclaim: Reclaim,
    /// In a [`crate::Portfolio`]: this tree's handle on the board where the trees exchange
    /// their best costs ([`crate::kit::Run::bound`]); `None` for a planner on its own. The
    /// portfolio sets it.
    pub share: Option<crate::portfolio::SharedBound>,
}

/// When a planner removes the nodes that cannot lead to a cheaper solution than its best: those
/// with g + h_bound ≥ the best cost (h_bound is admissible), unless a node kept descends from
/// them ([`crate::Tree::worth_keeping`]). Removing them compacts the tree and renumbers its nodes
/// ([`crate::Tree::retain`]); the planner's own node data, its neighbour index and its stores
/// follow, and observers hear of it ([`crate::Observer::reclaimed`]). Nothing is reclaimed before
/// the first solution (no node is provably useless then).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reclaim {
    /// Never: the memory budget stops the tree's growth when it is reached.
    Off,
    /// When what the planner holds reaches the memory budget (the default). Growth goes on
    /// while reclaiming frees room; it stops (and the run ends once the optimiser rests,
    /// [`StopReason::Memory`]) when a reclaim is not worth making: the best cost has not fallen
    /// and the tree has not grown by an eighth since the last one, or the pass would free less
    /// than 1 / [`crate::kit::RECLAIM_AT_LEAST`] of the tree. A run that never reaches its
    /// budget is not affected.
    #[default]
    AtBound,
    /// Also whenever the tree has grown by half since the last reclaim (and by at least
    /// [`Reclaim::MIN_GROWTH`] nodes), budget or not: a smaller tree and neighbour index, at the
    /// price of one pass over the tree each time.
    Always,
}

impl Reclaim {
    /// The fewest nodes added since the last reclaim before [`Reclaim::Always`] reclaims again.
    pub const MIN_GROWTH: usize = 4096;

    /// Every policy, in the order the command line lists them.
    pub const ALL: [Reclaim; 3] = [Reclaim::Off, Reclaim::AtBound, Reclaim::Always];

    /// Its name in files and on the command line (`off`, `at_bound`, `always`).
    pub fn name(self) -> &'static str {
        match self {
            Reclaim::Off => "off",
            Reclaim::AtBound => "at_bound",
            Reclaim::Always => "always",
        }
    }

    /// The policy of that name ([`Reclaim::name`]).
    pub fn from_name(name: &str) -> Option<Self> {
        Reclaim::ALL.into_iter().find(|r| r.name() == name)
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Its iteration budget.
    Iterations,
    /// Its time budget.
    Time,
    /// Its first solution (the stop condition asked for it).
    FirstSolution,
    /// Cancelled from elsewhere (a Ctrl-C).
    Cancelled,
    /// What it holds reached its memory budget ([`StopCondition::max_memory_bytes`]).
    Memory,
    /// Every one of its first propagations from the start broke the simulation
    /// ([`crate::kit::BROKEN_LIMIT`]).
    Stalled,
    /// The stop condition set no limit at all, so it stopped at once.
    NoLimit,
    /// The planner ended its loop itself, before its stop condition held (a search written to
    /// stop at its first solution).
    Finished,
}

impl StopReason {
    /// Its name in JSON, CSV and messages (`iterations`, `time`, `first_solution`, `cancelled`,
    /// `memory`, `stalled`, `no_limit`, `finished`).
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Iterations => "iterations",
            StopReason::Time => "time",
            StopReason::FirstSolution => "first_solution",
            StopReason::Cancelled => "cancelled",
            StopReason::Memory => "memory",
            StopReason::Stalled => "stalled",
            StopReason::NoLimit => "no_limit",
            StopReason::Finished => "finished",
        }
    }
}

impl std::fmt::Display for StopReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl StopCondition {
    /// Stop after `n` iterations.
    pub fn iterations(n: u64) -> Self {
        StopCondition { max_iterations: Some(n), ..Self::default() }
    }

    /// Stop after `secs` seconds of wall time.
    pub fn time_secs(secs: f64) -> Self {
        StopCondition { max_time: Some(Duration::from_secs_f64(secs)), ..Self::default() }
    }

    /// Also stop at the first solution.
    pub fn or_first_solution(mut self) -> Self {
        self.first_solution = true;
        self
    }

    /// Also stop after `n` iterations.
    pub fn or_iterations(mut self, n: u64) -> Self {
        self.max_iterations = Some(n);
        self
    }

    /// Also stop after `secs` seconds.
    pub fn or_time_secs(mut self, secs: f64) -> Self {
        self.max_time = Some(Duration::from_secs_f64(secs));
        self
    }

    /// Also stop when what the planner holds reaches `bytes`.
    pub fn or_memory_bytes(mut self, bytes: usize) -> Self {
        self.max_memory_bytes = Some(bytes);
        self
    }

    /// Reclaims by `policy` ([`StopCondition::reclaim`]).
    pub fn with_reclaim(mut self, policy: Reclaim) -> Self {
        self.reclaim = policy;
        self
    }

    /// Also stop when `flag` becomes true.
    pub fn or_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// Whether to stop now (memory aside: [`crate::kit::Run`] compares what the planner holds).
    pub fn reached(&self, iterations: u64, elapsed: Duration, solved: bool) -> bool {
        self.reason(iterations, elapsed, solved).is_some()
    }

    /// Why to stop now, if so (memory aside, as for [`StopCondition::reached`]).
    pub fn reason(&self, iterations: u64, elapsed: Duration, solved: bool) -> Option<StopReason> {
        if self.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed)) {
            Some(StopReason::Cancelled)
        } else if self.first_solution && solved {
            Some(StopReason::FirstSolution)
        } else if self.max_iterations.is_some_and(|n| iterations >= n) {
            Some(StopReason::Iterations)
        } else if self.max_time.is_some_and(|t| elapsed >= t) {
            Some(StopReason::Time)
        } else if self.max_iterations.is_none()
            && self.max_time.is_none()
            && !self.first_solution
            && self.cancel.is_none()
            && self.max_memory_bytes.is_none()
        {
            Some(StopReason::NoLimit)
        } else {
            None
        }
    }
}
