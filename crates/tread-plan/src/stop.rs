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
    /// stops before its next iteration ([`StopReason::Memory`]), with its best solution.
    pub max_memory_bytes: Option<usize>,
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
