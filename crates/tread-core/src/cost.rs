//! [`Cost`] of a trajectory.

use crate::{System, Trajectory};

/// The cost a planner minimises. It must be additive over concatenated trajectories (the cost of
/// an edge is added to its parent's cost-to-come) and non-negative.
pub trait Cost: Send + Sync {
    /// Cost of a complete propagated trajectory of `system`.
    fn trajectory_cost(&self, system: &dyn System, trajectory: &Trajectory) -> f64;

    /// A lower bound on the cost of each second of any trajectory (0 by default: none known).
    /// A finisher or an optimiser skips a horizon whose duration times this already reaches
    /// the cost it has to beat.
    fn min_rate(&self) -> f64 {
        0.0
    }
}

/// The duration of the trajectory in seconds (the paper's cost on obstacle maps).
#[derive(Debug, Clone, Copy, Default)]
pub struct DurationCost;

impl Cost for DurationCost {
    fn trajectory_cost(&self, _system: &dyn System, trajectory: &Trajectory) -> f64 {
        trajectory.duration_secs()
    }

    fn min_rate(&self) -> f64 {
        1.0
    }
}
