//! What a world tells a planner: validity of trajectories and a cost-to-go estimate.

use crate::{Pose2, System, Trajectory};

/// Validity of trajectories in a world (collision, terrain). Implemented by the worlds; the
/// planners only call it.
pub trait Validity: Send + Sync {
    /// Index of the first state of `trajectory` that is invalid (or reached by an invalid
    /// motion), `None` if every state is valid.
    fn first_invalid(&self, system: &dyn System, trajectory: &Trajectory) -> Option<usize>;

    /// The clearance (m) of the robot's footprint at `pose` beyond what validity requires:
    /// above 0 where the pose is valid with room to spare, at most 0 where it is not valid
    /// (not a signed distance: a pose inside an obstacle may report 0). Values of `limit_m` or
    /// more may be reported as `limit_m`. `None` (the default): the world does not measure it,
    /// and an optimiser that needs it (tightening a whole plan) leaves the plan to others.
    fn spare_clearance(&self, _pose: &Pose2, _limit_m: f64) -> Option<f64> {
        None
    }
}

/// A world without obstacles: every trajectory is valid.
#[derive(Debug, Clone, Copy, Default)]
pub struct AlwaysValid;

impl Validity for AlwaysValid {
    fn first_invalid(&self, _: &dyn System, _: &Trajectory) -> Option<usize> {
        None
    }

    fn spare_clearance(&self, _: &Pose2, limit_m: f64) -> Option<f64> {
        Some(limit_m)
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

    /// The goal a pursuit steers to from `pose`: a point on the way to the goal at least
    /// `lookahead_m` away where there is one, read again at every decision of a closed-loop
    /// rollout. By default φ followed from `pose` (φ of φ, …) until it is that far away
    /// ([`follow_local_goals`]). A field may do better: the medial-axis field keeps a pursuit to
    /// the middle of a narrow street, where φ's goals run along one side of it.
    fn pursuit_goal(&self, pose: &Pose2, lookahead_m: f64) -> Option<[f64; 2]> {
        follow_local_goals(self, pose, lookahead_m)
    }

    /// The next gate on the way from `pose` to the goal, where the way leads through a passage
    /// too narrow for the robot to turn in: a pose the robot must reach aligned with the
    /// passage, to the gate's tolerance, to drive on through it. `None` elsewhere (and by
    /// default: a field that knows no passages).
    fn gate(&self, _pose: &Pose2) -> Option<Gate> {
        None
    }
}

/// Routes to the goal for a goal-reaching controller to follow: polylines of workspace positions
/// from any point to the goal that keep clear of obstacles, each route its own trade between
/// length and clearance (a route that keeps further from walls leaves a follower that cuts its
/// corners more room). The optimiser's route pursuits drive along them, which can change the
/// way a solution goes where a pursuit of the solution's own path cannot.
pub trait Routes: Send + Sync {
    /// How many routes it offers from every point (`which` in [`Routes::route`] is below this).
    fn count(&self) -> usize;

    /// Writes route `which` from (x, y) to the goal into `out` (emptied first): positions, the
    /// goal's last. Returns whether there is one (false off the map, in an obstacle, or where the
    /// goal cannot be reached). Reuse `out`: its buffer grows once.
    fn route(&self, which: usize, x: f64, y: f64, out: &mut Vec<[f64; 2]>) -> bool;
}

/// A pose on the way through a narrow passage ([`LocalGoals::gate`]), to be reached to
/// `tolerance_m` in the distance ‖Δ(x, y)‖ + `heading_weight`·|Δθ|.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gate {
    /// The pose: on the passage's axis, heading along it.
    pub pose: Pose2,
    /// The largest distance that still drives through (m): what the passage leaves beside the
    /// robot, halved.
    pub tolerance_m: f64,
    /// Metres per radian of heading error: how far the robot's corners swing out per radian
    /// (its half length).
    pub heading_weight: f64,
    /// Whether this is the passage's mouth, seen from outside it (the pose asked about is not
    /// yet in the passage); `false` for the gates further along it.
    pub entering: bool,
}

/// φ at `pose`, followed along the field (φ of φ, …) until it is at least `min_m` away (at most
/// 64 hops; fewer where φ stops changing): on a fine grid φ can name a neighbouring cell, which a
/// controller would reach at once. `None` where the field has no local goal at `pose`.
pub fn follow_local_goals<F: LocalGoals + ?Sized>(field: &F, pose: &Pose2, min_m: f64) -> Option<[f64; 2]> {
    let mut g = field.local_goal(pose)?;
    for _ in 0..64 {
        if (g[0] - pose.x).hypot(g[1] - pose.y) >= min_m {
            break;
        }
        match field.local_goal(&Pose2::new(g[0], g[1], pose.theta)) {
            Some(n) if n != g => g = n,
            _ => break,
        }
    }
    Some(g)
}
