//! [`StopCondition`]: when a planner stops.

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

    /// Also stop when `flag` becomes true.
    pub fn or_cancel(mut self, flag: Arc<AtomicBool>) -> Self {
        self.cancel = Some(flag);
        self
    }

    /// Whether to stop now.
    pub fn reached(&self, iterations: u64, elapsed: Duration, solved: bool) -> bool {
        self.max_iterations.is_some_and(|n| iterations >= n)
            || self.max_time.is_some_and(|t| elapsed >= t)
            || (self.first_solution && solved)
            || self.cancel.as_ref().is_some_and(|c| c.load(Ordering::Relaxed))
            || (self.max_iterations.is_none()
                && self.max_time.is_none()
                && !self.first_solution
                && self.cancel.is_none())
    }
}
