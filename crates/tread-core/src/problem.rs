//! What a world tells a planner: validity of trajectories and a cost-to-go estimate.

use crate::{Pose2, System, Trajectory};

/// Validity of trajectories in a world (collision, terrain). Implemented by the worlds; the
/// planners only call it.
pub trait Validity: Send + Sync {
    /// Index of the first state of `trajectory` that is invalid (or reached by an invalid
    /// motion), `None` if every state is valid.
    fn first_invalid(&self, system: &dyn System, trajectory: &Trajectory) -> Option<usize>;
}

/// A world without obstacles: every trajectory is valid.
#[derive(Debug, Clone, Copy, Default)]
pub struct AlwaysValid;

impl Validity for AlwaysValid {
    fn first_invalid(&self, _: &dyn System, _: &Trajectory) -> Option<usize> {
        None
    }
}

/// An estimate of the cost from a pose to the goal, in the planner's cost units.
pub trait CostToGo: Send + Sync {
    /// The estimate at `pose` (∞ where the goal is unreachable).
    fn cost_to_go(&self, pose: &Pose2) -> f64;

    /// The estimate at a state of `system` whose pose is `pose`. An admissible bound may tighten
    /// with what the state holds beyond the pose (its speed: the time to reach top speed); the
    /// default is [`CostToGo::cost_to_go`].
    fn cost_to_go_from(&self, _system: &dyn crate::System, _state: &[f64], pose: &Pose2) -> f64 {
        self.cost_to_go(pose)
    }
}

/// The informed local goal function φ(p, p_G) of the paper (Section IV-B/C): from a workspace
/// pose, a point to steer toward that lowers the cost-to-go and keeps clear of obstacles (the
/// medial-axis field among obstacles, the Theta* wavefront on cost maps).
pub trait LocalGoals: Send + Sync {
    /// The local goal `[x, y]` for a robot at `pose`, or `None` where the field has none (outside
    /// the map, in an obstacle, or cut off from the goal).
    fn local_goal(&self, pose: &Pose2) -> Option<[f64; 2]>;
}
