//! [`SolutionFile`]: a solution as data, to take to a robot or to replay. `tread plan --out`
//! writes it, `tread propagate --plan-file` replays it ([`SolutionFile::replay`]).
//!
//! The JSON holds the format's version ([`SOLUTION_FORMAT`]), the robot (its spec, model name
//! and the SHA-256 of its MJCF), the world spec, the start pose and the goal disk, the planner
//! step, the plan (controls held for numbers of planner steps), the state at every planner step
//! (the start first), the cost, the lower bound, the seed and the whole run configuration.
//! Numbers are written so that they read back bit for bit.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};
use tread_core::{Plan, Pose2, Trajectory};
use tread_plan::GoalRegion;

use crate::config::{RunConfig, WorldSpec};
use crate::load::World;
use crate::setup::{CheckedSolution, RunOutput, Setup};
use crate::Error;

/// The format tag of solution files.
pub const SOLUTION_FORMAT: &str = "tread-solution/1";

/// The robot a solution is for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotRecord {
    /// As the configuration names it (`first-order`, an MJCF path; `null` for a scene's own robot).
    pub spec: Option<String>,
    /// The MJCF model's name.
    pub name: String,
    /// Hex SHA-256 of the robot's MJCF file: a replay refuses another robot.
    pub model_sha256: String,
    /// Names of the numbers of a state.
    pub state_names: Vec<String>,
}

/// One piece of a plan: a control held for a number of planner steps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SegmentRecord {
    /// The control (one number per actuator).
    pub control: Vec<f64>,
    /// Planner steps it is held for.
    pub steps: u32,
}

/// A solution as data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolutionFile {
    /// [`SOLUTION_FORMAT`].
    pub format: String,
    /// The robot.
    pub robot: RobotRecord,
    /// The world.
    pub world: WorldSpec,
    /// The start pose: x (m), y (m), θ (rad); the robot starts at rest.
    pub start: [f64; 3],
    /// The goal disk.
    pub goal: GoalRegion,
    /// Seconds per planner step.
    pub step_secs: f64,
    /// The plan.
    pub plan: Vec<SegmentRecord>,
    /// The state at every planner step, the start first (`robot.state_names` each).
    pub states: Vec<Vec<f64>>,
    /// The cost.
    pub cost: f64,
    /// The problem's lower bound.
    pub lower_bound: f64,
    /// Cost over the lower bound.
    pub cost_over_lower_bound: f64,
    /// The planner's seed.
    pub seed: u64,
    /// The whole run configuration.
    pub config: RunConfig,
}

/// What replaying a solution file gave.
#[derive(Debug, Clone)]
pub struct Replay {
    /// The replayed trajectory.
    pub trajectory: Trajectory,
    /// Why the replay is invalid (the propagation failed, or a state collides), if it is.
    pub invalid: Option<String>,
    /// Whether the replay ends in the goal.
    pub in_goal: bool,
    /// The replay's cost in the world.
    pub cost: f64,
}

impl Replay {
    /// The last state.
    pub fn end_state(&self) -> &[f64] {
        self.trajectory.last().unwrap_or(&[])
    }
}

impl SolutionFile {
    pub(crate) fn new(setup: &Setup, out: &RunOutput, s: &CheckedSolution) -> Self {
        let sys = &*setup.robot().system;
        let p = setup.start_pose();
        SolutionFile {
            format: SOLUTION_FORMAT.to_owned(),
            robot: RobotRecord {
                spec: match (&out.config.robot, &out.config.world) {
                    (None, WorldSpec::Scene { .. }) => None,
                    (None, _) => Some("first-order".to_owned()),
                    (Some(r), _) => Some(r.clone()),
                },
                name: setup.robot().model.model_name().to_owned(),
                model_sha256: setup.robot().model_sha256.clone(),
                state_names: sys.state_names(),
            },
            world: out.config.world.clone(),
            start: [p.x, p.y, p.theta],
            goal: setup.problem().goal,
            step_secs: sys.step_secs(),
            plan: s
                .plan
                .segments()
                .map(|seg| SegmentRecord { control: seg.control.to_vec(), steps: seg.steps })
                .collect(),
            states: s.trajectory.states().map(<[f64]>::to_vec).collect(),
            cost: s.cost,
            lower_bound: out.lower_bound,
            cost_over_lower_bound: s.cost_over_lower_bound,
            seed: out.config.seed,
            config: out.config.clone(),
        }
    }

    /// The plan as a [`Plan`].
    pub fn to_plan(&self) -> Plan {
        let dim = self.plan.first().map_or(0, |s| s.control.len());
        let mut plan = Plan::new(dim);
        for s in &self.plan {
            plan.push(&s.control, s.steps);
        }
        plan
    }

    /// As JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a solution file serialises")
    }

    /// Reads a solution file and checks its format.
    ///
    /// # Errors
    /// [`Error::SolutionFile`] for a file that cannot be read, is not JSON of this format, or
    /// is inconsistent (states of the wrong length, controls of different lengths).
    pub fn load(path: impl AsRef<Path>) -> Result<Self, Error> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses solution-file JSON; `origin` names it in errors.
    ///
    /// # Errors
    /// As [`SolutionFile::load`].
    pub fn parse(text: &str, origin: &str) -> Result<Self, Error> {
        let bad = |m: String| Error::SolutionFile { path: origin.to_owned(), message: m };
        let f: SolutionFile = serde_json::from_str(text).map_err(|e| bad(format!("not a solution file: {e}")))?;
        if f.format != SOLUTION_FORMAT {
            return Err(bad(format!("format is {:?}; this tread reads {SOLUTION_FORMAT:?}", f.format)));
        }
        let n = f.robot.state_names.len();
        if let Some((i, s)) = f.states.iter().enumerate().find(|(_, s)| s.len() != n) {
            return Err(bad(format!("state {i} has {} numbers, the robot's states have {n}", s.len())));
        }
        let dim = f.plan.first().map_or(0, |s| s.control.len());
        if f.plan.is_empty() || dim == 0 || f.plan.iter().any(|s| s.control.len() != dim || s.steps == 0) {
            return Err(bad("the plan must be non-empty segments of equal control length, each held ≥ 1 step".into()));
        }
        let steps: u64 = f.plan.iter().map(|s| u64::from(s.steps)).sum();
        crate::load::check_trajectory_size("plan", steps, n).map_err(|e| bad(e.to_string()))?;
        if f.plan.iter().flat_map(|s| &s.control).chain(&f.start).any(|v| !v.is_finite()) {
            return Err(bad("the plan or the start holds a non-finite number".into()));
        }
        Ok(f)
    }

    /// Writes the JSON to `path` atomically (a temporary file beside it, then a rename): a kill
    /// leaves the old file or the new one, never a torn one.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write_json(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        write_atomically(path.as_ref(), self.to_json().as_bytes())
    }

    /// Writes the states as CSV (`t` and the state's named numbers) to `path`, atomically.
    ///
    /// # Errors
    /// [`Error::Io`].
    pub fn write_states_csv(&self, path: impl AsRef<Path>) -> Result<(), Error> {
        use std::fmt::Write as _;
        let mut out = String::from("t");
        for n in &self.robot.state_names {
            out.push(',');
            out.push_str(n);
        }
        out.push('\n');
        for (i, s) in self.states.iter().enumerate() {
            let _ = write!(out, "{}", i as f64 * self.step_secs);
            for v in s {
                let _ = write!(out, ",{v}");
            }
            out.push('\n');
        }
        write_atomically(path.as_ref(), out.as_bytes())
    }

    /// Replays the plan independently: loads the robot and the world again, checks that the
    /// robot is the one the plan was made for (its MJCF's SHA-256), propagates the plan from the
    /// robot at rest at the start through a fresh propagator, and checks it in the world (with the
    /// run's safety margin), motion between states included.
    ///
    /// # Errors
    /// [`Error::SolutionFile`] for another robot; the loaders' errors.
    pub fn replay(&self) -> Result<Replay, Error> {
        let (robot, world) =
            World::load_with_margin(&self.world, self.robot.spec.as_deref(), self.config.safety_margin_m)?;
        if robot.model_sha256 != self.robot.model_sha256 {
            return Err(Error::SolutionFile {
                path: "solution".into(),
                message: format!(
                    "the plan was made for robot {} (MJCF SHA-256 {}), this robot's MJCF hashes to {}",
                    self.robot.name, self.robot.model_sha256, robot.model_sha256
                ),
            });
        }
        let sys = &*robot.system;
        let mut start = vec![0.0; sys.state_dim()];
        sys.rest_state(Pose2::new(self.start[0], self.start[1], self.start[2]), &mut start);
        let plan = self.to_plan();
        if plan.control_dim() != sys.control_bounds().dim() {
            return Err(Error::SolutionFile {
                path: "solution".into(),
                message: format!(
                    "the plan has {} controls, the robot {}",
                    plan.control_dim(),
                    sys.control_bounds().dim()
                ),
            });
        }
        let (trajectory, invalid) = propagate(&robot, Some(&world), &start, &plan)?;
        let in_goal = trajectory.last().is_some_and(|s| self.goal.contains(&sys.pose(s)));
        let cost = world.cost().trajectory_cost(sys, &trajectory);
        Ok(Replay { trajectory, invalid, in_goal, cost })
    }
}

/// Propagates `plan` from the state `start` through a fresh propagator of `robot` (the one the
/// planners use) and, with a `world`, checks the trajectory in it as the planner does (the
/// continuous motion between states included, with the world's safety margin). Gives the
/// trajectory (the state at every planner step, `start` first; up to the failure when the
/// propagation fails) and why it is invalid, if it is.
///
/// # Errors
/// [`Error::Config`] (`start`, `plan`) for a start of the wrong length or with a non-finite
/// number, a plan with another number of controls than the robot's, a non-finite control, or a
/// trajectory over [`crate::MAX_TRAJECTORY_NUMBERS`] numbers; all checked before propagating.
pub fn propagate(
    robot: &tread_systems::Robot,
    world: Option<&World>,
    start: &[f64],
    plan: &Plan,
) -> Result<(Trajectory, Option<String>), Error> {
    let sys = &*robot.system;
    let n = sys.state_dim();
    if start.len() != n {
        return Err(Error::config(
            "start",
            format!(
                "has {} numbers; a state of {} has {n} ({})",
                start.len(),
                sys.name(),
                sys.state_names().join(", ")
            ),
        ));
    }
    if let Some(v) = start.iter().find(|v| !v.is_finite()) {
        return Err(Error::config("start", format!("holds {v}; every number must be finite")));
    }
    let m = sys.control_bounds().dim();
    if plan.control_dim() != m {
        return Err(Error::config(
            "plan",
            format!("has {} controls per segment; {} has {m}", plan.control_dim(), sys.name()),
        ));
    }
    if plan.is_empty() {
        return Err(Error::config("plan", "is empty"));
    }
    if let Some(v) = plan.segments().flat_map(|s| s.control.iter()).find(|v| !v.is_finite()) {
        return Err(Error::config("plan", format!("holds the control {v}; every control must be finite")));
    }
    crate::load::check_trajectory_size("plan", plan.total_steps(), n)?;
    let mut trajectory = Trajectory::default();
    let mut invalid = sys.propagator().propagate(start, plan, &mut trajectory).err().map(|e| e.to_string());
    if let (None, Some(world)) = (&invalid, world) {
        if let Some(i) = world.validity().first_invalid(sys, &trajectory) {
            invalid = Some(format!("state {i} collides with the world"));
        }
    }
    Ok((trajectory, invalid))
}

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that a
/// kill or a concurrent reader never sees a torn file.
///
/// # Errors
/// [`Error::Io`].
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().ok_or_else(|| Error::io(path, "not a file name"))?;
    let tmp = dir.join(format!(".{}.tmp-{}", name.to_string_lossy(), std::process::id()));
    let write = || -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

impl RunOutput {
    /// The solution as data: what `tread plan --out` writes and `tread propagate --plan-file`
    /// replays. `None` when the run found none.
    pub fn solution_file(&self, setup: &Setup) -> Option<SolutionFile> {
        self.solution.as_ref().map(|s| SolutionFile::new(setup, self, s))
    }
}
