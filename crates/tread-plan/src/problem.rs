//! [`Problem`] and [`GoalRegion`].

use std::sync::Arc;

use tread_core::{Cost, CostToGo, DurationCost, LocalGoals, Pose2, Routes, System, Validity};

/// The goal: a disk in the workspace (x, y), as in the paper's X_G.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoalRegion {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Radius (m).
    pub radius_m: f64,
}

impl GoalRegion {
    /// A goal disk.
    pub fn new(x: f64, y: f64, radius_m: f64) -> Self {
        GoalRegion { x, y, radius_m }
    }

    /// Whether a pose lies in the goal.
    #[inline]
    pub fn contains(&self, p: &Pose2) -> bool {
        (p.x - self.x).powi(2) + (p.y - self.y).powi(2) <= self.radius_m * self.radius_m
    }

    /// Distance from a pose to the goal disk (0 inside).
    #[inline]
    pub fn distance(&self, p: &Pose2) -> f64 {
        ((p.x - self.x).hypot(p.y - self.y) - self.radius_m).max(0.0)
    }
}

/// The admissible default heuristic: straight-line distance to the goal disk over the top speed.
#[derive(Debug, Clone, Copy)]
pub struct EuclideanCostToGo {
    /// The goal.
    pub goal: GoalRegion,
    /// Top speed (m/s).
    pub v_max_mps: f64,
}

impl CostToGo for EuclideanCostToGo {
    fn cost_to_go(&self, p: &Pose2) -> f64 {
        self.goal.distance(p) / self.v_max_mps
    }

    /// The straight line at top speed, or the system's own bound for that distance from the
    /// state ([`tread_core::System::min_secs_to_travel`]) when it is larger: both are admissible.
    fn cost_to_go_from(&self, system: &dyn tread_core::System, state: &[f64], p: &Pose2) -> f64 {
        let d = self.goal.distance(p);
        (d / self.v_max_mps).max(system.min_secs_to_travel(state, d))
    }
}

/// A planning problem.
#[derive(Clone)]
pub struct Problem {
    /// The robot.
    pub system: Arc<dyn System>,
    /// The world's validity check of trajectories.
    pub validity: Arc<dyn Validity>,
    /// Start state (`system.state_dim()` numbers).
    pub start: Vec<f64>,
    /// Goal region.
    pub goal: GoalRegion,
    /// Cost of trajectories (duration by default).
    pub cost: Arc<dyn Cost>,
    /// Cost-to-go estimate that orders expansions (may be informed and inadmissible, e.g. h\*
    /// of the medial-axis field).
    pub heuristic: Arc<dyn CostToGo>,
    /// Admissible cost-to-go for branch-and-bound (never above the true cost).
    pub bound: Arc<dyn CostToGo>,
    /// Workspace rectangle `[x0, y0, x1, y1]` where selection samples.
    pub workspace: [f64; 4],
    /// The informed local goals φ for learned expansions (none by default).
    pub local_goals: Option<Arc<dyn LocalGoals>>,
    /// Routes to the goal the optimiser's route pursuits follow ([`crate::Optimiser`]; none by
    /// default: the optimiser pursues only the solution's own path).
    pub routes: Option<Arc<dyn Routes>>,
    /// A goal pose to reach to a tolerance (none by default: the goal region is the goal). With
    /// one, a node in the region counts as a solution only when the [`crate::Finisher`] drives
    /// its path onto the pose.
    pub pose_goal: Option<crate::GoalPose>,
    /// With settings (check a hand-made set with [`crate::OptimiserParams::validate`]): every
    /// new best solution is optimised by [`crate::Optimiser`] within its allowance of the
    /// run's propagation steps, and the optimised cost is the run's best (so
    /// branch-and-bound prunes with it). `None` (the default of [`Problem::new`]): solutions
    /// are the tree's, as in the paper.
    pub optimise: Option<crate::OptimiserParams>,
}

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem").field("system", &self.system.name()).field("goal", &self.goal).finish()
    }
}

impl Problem {
    /// A problem with the defaults: duration cost and the Euclidean heuristic for both ordering
    /// and bounding. The start is the robot at rest at `start`.
    pub fn new(
        system: Arc<dyn System>,
        validity: Arc<dyn Validity>,
        start: Pose2,
        goal: GoalRegion,
        workspace: [f64; 4],
    ) -> Self {
        let mut s = vec![0.0; system.state_dim()];
        system.rest_state(start, &mut s);
        let h = Arc::new(EuclideanCostToGo { goal, v_max_mps: system.max_speed_mps() });
        Problem {
            system,
            validity,
            start: s,
            goal,
            cost: Arc::new(DurationCost),
            heuristic: h.clone(),
            bound: h,
            workspace,
            local_goals: None,
            routes: None,
            pose_goal: None,
            optimise: None,
        }
    }

    /// The admissible bound from the start: a lower bound on any solution's cost.
    pub fn lower_bound_secs(&self) -> f64 {
        self.bound.cost_to_go(&self.system.pose(&self.start))
    }
}
