//! dynobench's solution files: written from a run (`tread plan --out sol.yaml`), read back, and
//! checked by dynobench's feasibility rules against its problem file, each rule with its figure
//! ([`tread_world::dynobench::Feasibility`]).
//!
//! The checker is independent of the planner: it steps each action once from the state before
//! it (the robot's own propagator, dynobench's explicit Euler for its unicycles) and compares
//! with the next state in the robot's weighted distance, measures collisions by parry2d's exact
//! contact of the footprint with the file's boxes and spheres (not tread's grid), and bounds by
//! the file's `min`/`max`, the speed bounds and the control bounds.

use std::path::Path;

use serde::{Deserialize, Serialize};
use tread_core::{Plan, Trajectory};
use tread_systems::{Robot, RobotKind};
use tread_world::dynobench::{DynobenchProblem, Feasibility};

use crate::setup::{RunOutput, Setup};
use crate::Error;

/// A trajectory in dynobench's format: `states` (one more than `actions`) and `actions`, one
/// per 0.1 s step, in the problem file's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct DynobenchSolution {
    /// The state at every step, the start first.
    pub states: Vec<Vec<f64>>,
    /// The control of every step.
    pub actions: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct RawSolution {
    states: Option<Vec<Vec<f64>>>,
    actions: Option<Vec<Vec<f64>>>,
    // a file with its solution under `result:` (dynobench's planners' output)
    result: Option<Vec<RawSolution>>,
}

#[derive(Serialize)]
struct WrittenSolution<'a> {
    cost: f64,
    feasible: u8,
    start_distance: f64,
    goal_distance: f64,
    max_jump: f64,
    max_collision: f64,
    x_bound_distance: f64,
    u_bound_distance: f64,
    num_states: usize,
    num_actions: usize,
    // one state or action a line, as dynobench's own files write them
    states: Vec<serde_saphyr::FlowSeq<&'a [f64]>>,
    actions: Vec<serde_saphyr::FlowSeq<&'a [f64]>>,
}

/// The most states a solution file may hold.
pub const MAX_SOLUTION_STATES: usize = 10_000_000;

impl DynobenchSolution {
    /// The solution of a run on a dynobench world, in the problem's coordinates (one action per
    /// step). `None` when the run found none or its world is not a dynobench problem.
    pub fn from_run(setup: &Setup, out: &RunOutput) -> Option<Self> {
        let d = setup.world().dynobench.as_ref()?;
        let s = out.solution.as_ref()?;
        let states = (0..s.trajectory.len()).map(|i| d.world.to_dynobench(s.trajectory.state(i))).collect();
        let mut actions = Vec::new();
        for seg in s.plan.segments() {
            for _ in 0..seg.steps {
                actions.push(seg.control.to_vec());
            }
        }
        Some(DynobenchSolution { states, actions })
    }

    /// The solution of a run on a dynobench world with its feasibility by dynobench's rules
    /// against the world's problem: what `tread plan --out sol.yaml` writes, the sweep counts
    /// and Python's `Result.dynobench()` gives. `None` as [`DynobenchSolution::from_run`].
    ///
    /// # Errors
    /// As [`DynobenchSolution::check`].
    pub fn checked_run(setup: &Setup, out: &RunOutput) -> Result<Option<(Self, Feasibility)>, Error> {
        let (Some(d), Some(sol)) = (&setup.world().dynobench, Self::from_run(setup, out)) else {
            return Ok(None);
        };
        let f = sol.check(&d.problem, setup.robot())?;
        Ok(Some((sol, f)))
    }

    /// Checks a solution file against a problem file by dynobench's rules, for the problem's
    /// robot type (a built-in one) or `robot` (a robot spec as in [`crate::load_robot`]); gives
    /// the robot, the solution and its feasibility (`tread propagate --plan-file sol.yaml
    /// --problem env.yaml`, Python's `tread.check_dynobench`).
    ///
    /// # Errors
    /// Either file unreadable or malformed, the robot unknown, as [`DynobenchSolution::check`].
    pub fn check_files(
        solution: &Path,
        problem: &Path,
        robot: Option<&str>,
    ) -> Result<(Robot, Self, Feasibility), Error> {
        let p = DynobenchProblem::load(problem)?;
        let robot = match robot {
            Some(r) => crate::load_robot(r)?,
            None => crate::load_robot(&p.robot_type)
                .map_err(|e| Error::config("robots[0].type", format!("{}: {e}", p.origin)))?,
        };
        let sol = Self::load(solution)?;
        let f = sol.check(&p, &robot)?;
        Ok((robot, sol, f))
    }

    /// Reads a solution file (`states` and `actions` at the top, or under dynobench's
    /// `result:` list, the first entry).
    ///
    /// # Errors
    /// [`Error::Config`] naming the file and the key: unreadable, not YAML, missing `states` or
    /// `actions`, a count that does not fit (`states` one more than `actions`), a non-finite
    /// number, too many states.
    pub fn load(path: &Path) -> Result<Self, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::config("plan_file", format!("{}: {e}", path.display())))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses a solution's YAML text; `origin` names it in messages.
    ///
    /// # Errors
    /// As [`DynobenchSolution::load`].
    pub fn parse(text: &str, origin: &str) -> Result<Self, Error> {
        let bad = |key: &str, m: String| Error::config(key, format!("{origin}: {m}"));
        let raw: RawSolution = serde_saphyr::from_str(text).map_err(|e| {
            bad("plan_file", format!("not a dynobench solution ({})", e.to_string().lines().next().unwrap_or("")))
        })?;
        let raw = match raw {
            RawSolution { states: None, result: Some(mut r), .. } if !r.is_empty() => r.swap_remove(0),
            r => r,
        };
        let states = raw.states.ok_or_else(|| bad("states", "is missing".into()))?;
        let actions = raw.actions.ok_or_else(|| bad("actions", "is missing".into()))?;
        if states.len() > MAX_SOLUTION_STATES {
            return Err(bad("states", format!("has {} states; at most {MAX_SOLUTION_STATES}", states.len())));
        }
        if states.len() != actions.len() + 1 {
            return Err(bad(
                "actions",
                format!(
                    "has {} actions for {} states; a trajectory has one action fewer than states",
                    actions.len(),
                    states.len()
                ),
            ));
        }
        for (key, rows) in [("states", &states), ("actions", &actions)] {
            for (i, row) in rows.iter().enumerate() {
                if let Some(v) = row.iter().find(|v| !v.is_finite()) {
                    return Err(bad(&format!("{key}[{i}]"), format!("holds {v}; every number must be finite")));
                }
            }
        }
        Ok(DynobenchSolution { states, actions })
    }

    /// The cost by dynobench's rule: 0.1 s (the robot's step) times the number of actions.
    pub fn cost(&self, robot: &Robot) -> f64 {
        self.actions.len() as f64 * robot.system.step_secs()
    }

    /// Checks the solution by dynobench's feasibility rules against `problem` for `robot`.
    ///
    /// # Errors
    /// [`Error::Config`] when a state or an action has the wrong number of numbers for the robot.
    pub fn check(&self, problem: &DynobenchProblem, robot: &Robot) -> Result<Feasibility, Error> {
        let sys = &*robot.system;
        let (n, m) = (sys.state_dim(), sys.control_bounds().dim());
        for (key, rows, len) in [("states", &self.states, n), ("actions", &self.actions, m)] {
            if let Some((i, r)) = rows.iter().enumerate().find(|(_, r)| r.len() != len) {
                return Err(Error::config(
                    &format!("{key}[{i}]"),
                    format!("has {} numbers; robot {} has {len}", r.len(), robot.model.model_name()),
                ));
            }
        }
        if self.states.is_empty() {
            return Err(Error::config("states", "is empty"));
        }
        let w = &robot.goal_weights;
        let dist = |a: &[f64], b: &[f64]| {
            let mut d = w[0] * (a[0] - b[0]).hypot(a[1] - b[1]) + w[1] * tread_core::wrap_angle(a[2] - b[2]).abs();
            for (i, wi) in w[2..].iter().enumerate() {
                d += wi * (a[3 + i] - b[3 + i]).abs();
            }
            d
        };
        let bounds = sys.control_bounds();
        let excess = |v: f64, lo: f64, hi: f64| (lo - v).max(v - hi).max(0.0);
        let speed_bounds: Option<Vec<f64>> = (robot.kind == RobotKind::Unicycle2)
            .then(|| robot.model.numeric("tread:speed_bounds").map(<[f64]>::to_vec))
            .flatten();
        let mut f = Feasibility {
            start_distance: dist(&self.states[0], &problem.start),
            goal_distance: dist(self.states.last().expect("not empty"), &problem.goal),
            max_jump: 0.0,
            max_collision: 0.0,
            x_bound_distance: 0.0,
            u_bound_distance: 0.0,
        };
        let footprint = sys.footprint().vertices();
        for s in &self.states {
            f.max_collision = f.max_collision.max(problem.penetration(footprint, s[0], s[1], s[2]));
            f.x_bound_distance = f.x_bound_distance.max(problem.centre_excess(s[0], s[1]));
            if let Some(b) = &speed_bounds {
                f.x_bound_distance = f.x_bound_distance.max(excess(s[3], b[0], b[1])).max(excess(s[4], b[2], b[3]));
            }
        }
        let mut prop = sys.propagator();
        let (mut plan, mut traj) = (Plan::new(m), Trajectory::default());
        let mut u = vec![0.0; m];
        for (k, a) in self.actions.iter().enumerate() {
            for i in 0..m {
                f.u_bound_distance = f.u_bound_distance.max(excess(a[i], bounds.lo()[i], bounds.hi()[i]));
                u[i] = a[i].clamp(bounds.lo()[i], bounds.hi()[i]);
            }
            plan.clear();
            plan.push(&u, 1);
            // a propagation that leaves a state bound still records the step (bounds count above)
            let _ = prop.propagate(&self.states[k], &plan, &mut traj);
            let next = if traj.len() == 2 { traj.state(1).to_vec() } else { vec![f64::INFINITY; n] };
            f.max_jump = f.max_jump.max(dist(&next, &self.states[k + 1]));
        }
        Ok(f)
    }

    /// The solution as dynobench's YAML: `cost`, `feasible` and the checker's figures, then
    /// `states` and `actions`.
    pub fn to_yaml(&self, robot: &Robot, feasibility: &Feasibility) -> Result<String, Error> {
        let w = WrittenSolution {
            cost: self.cost(robot),
            feasible: u8::from(feasibility.feasible()),
            start_distance: feasibility.start_distance,
            goal_distance: feasibility.goal_distance,
            max_jump: feasibility.max_jump,
            max_collision: feasibility.max_collision,
            x_bound_distance: feasibility.x_bound_distance,
            u_bound_distance: feasibility.u_bound_distance,
            num_states: self.states.len(),
            num_actions: self.actions.len(),
            states: self.states.iter().map(|s| serde_saphyr::FlowSeq(s.as_slice())).collect(),
            actions: self.actions.iter().map(|a| serde_saphyr::FlowSeq(a.as_slice())).collect(),
        };
        serde_saphyr::to_string(&w).map_err(|e| Error::config("solution", format!("cannot be written as YAML: {e}")))
    }
}
