//! # tread
//!
//! Kinodynamic motion planning for vehicles that only forward-propagates controls, made fast
//! by learned goal-reaching controllers (Sivaramakrishnan et al., *Improving Kinodynamic
//! Planners for Vehicular Navigation with Learned Goal-Reaching Controllers*), with MuJoCo as
//! the physics. This crate is the one entry point: describe a run as data ([`RunConfig`]), and
//! [`Setup`] derives the rest: the collision checker, the local-goal field, the heuristic and
//! the admissible bound, the lower bound, the policies (checked against the robot). A run gives
//! back the replayed and checked solution, the anytime trace and the tree.
//!
//! ```
//! use tread::{Budget, ExpansionKind, ExpansionSpec, Query, RunConfig, WorldSpec};
//!
//! let mut cfg = RunConfig::new("first-order", WorldSpec::City { seed: 1, size: 96, resolution_m: 1.0 });
//! cfg.query = Some(Query::Given { start: [8.0, 8.0, 0.0], goal: [80.0, 80.0] });
//! cfg.expansion = ExpansionSpec::of(ExpansionKind::Random);
//! cfg.budget = Budget::iterations(5_000);
//! let (setup, out) = tread::run(cfg)?;
//! let solution = out.solution.as_ref().expect("solved");
//! assert!(solution.cost_over_lower_bound >= 1.0);
//! // the plan as data: controls and durations, and the state at every planner step
//! let file = out.solution_file(&setup).unwrap();
//! assert_eq!(file.states.len(), solution.trajectory.len());
//! # Ok::<(), tread::Error>(())
//! ```
//!
//! - [`config`]: [`RunConfig`] and its parts: [`WorldSpec`], [`Query`], [`PlannerConfig`],
//!   [`ExpansionSpec`], [`Heuristic`], [`Budget`]; serde (JSON, TOML), validated.
//! - [`Setup`] (OMPL's `SimpleSetup`): [`Setup::new`], [`Setup::run`], [`Setup::run_config`]
//!   (with an observer and a cancel flag); [`run`] does both.
//! - [`dynobench`]: dynobench's problems and solution files, and its feasibility check.
//! - [`SolutionFile`]: the plan as data (`tread plan --out`), and its independent
//!   [`SolutionFile::replay`].
//! - [`experiment`]: experiment files, parallel resumable sweeps; [`metrics`]: the paper's
//!   metrics as CSV tables.
//! - The layers, re-exported: [`core`] (systems, plans, trajectories), [`systems`] (robots from
//!   MJCF), [`world`] (maps, fields), [`plan`] (planners, and [`plan::kit`] to write your own),
//!   [`policy`] (learned controllers).
//!
//! ONNX Runtime, for the learned controllers, is loaded at run time from `TREAD_ORT_DYLIB`, the
//! project's venv, or next to the executable (see [`policy::runtime`]).

/// The README's Rust examples, compiled and run as doctests (`cargo test --doc -p tread`), so the
/// text a newcomer copies is the code the suite runs.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeExamples;

pub mod config;
pub mod dynobench;
mod error;
pub mod experiment;
mod field;
mod load;
pub mod metrics;
pub mod planners;
mod setup;
pub mod slurm;
mod solution;
mod views;

pub use config::{
    Budget, ControllerSpec, ExpansionKind, ExpansionSpec, FirstGoal, Heuristic, Optimise, PlannerConfig, Query,
    RunConfig, WorldSpec,
};
pub use error::Error;
pub use field::{Field, MAX_LOOKAHEAD_M};
pub use load::{check_trajectory_size, load_grid, load_robot, load_scene, World, MAX_TRAJECTORY_NUMBERS};
pub use setup::{
    policy_model, run, CheckedSolution, RunOutput, Setup, LARGE_FIELD_CELLS, LEARNED_ROUND, LEARNED_TREES,
    SHIPPED_PREFIX,
};
pub use solution::{propagate, write_atomically, Replay, RobotRecord, SegmentRecord, SolutionFile, SOLUTION_FORMAT};
pub use views::{SceneViews, GROUND_VIEW_STEP_M, MAX_GROUND_VIEW_SIDE};

/// Systems, plans, trajectories, poses, footprints, costs (`tread-core`).
pub use tread_core as core;
/// Planners, problems, trees, observers, and the kit to write planners (`tread-plan`).
pub use tread_plan as plan;
/// Learned controllers: policy cards, ONNX sessions, the learned expansions (`tread-policy`).
pub use tread_policy as policy;
/// Robots from MJCF: analytic drives and MuJoCo systems, scenes (`tread-systems`).
pub use tread_systems as systems;
/// Maps, cost maps, collision checking, local-goal fields, lower bounds (`tread-world`).
pub use tread_world as world;
