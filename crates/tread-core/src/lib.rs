//! # tread-core
//!
//! The vocabulary of propagation-only kinodynamic planning, shared by every other tread crate.
//! Nothing here knows which robot, world or planner is in use.
//!
//! - [`System`]: a robot model that can only be *forward-propagated*: given a start state and a
//!   [`Plan`] (piecewise-constant controls, each held for a number of steps) it produces a
//!   [`Trajectory`]. Each worker thread gets its own [`Propagator`] from the system, so simulators
//!   with scratch memory (MuJoCo's `mjData`) run in parallel without locks.
//! - [`Bounds`] on controls and states, [`Pose2`] (the workspace projection x, y, heading) and the
//!   robot's [`Footprint`], what worlds check collisions with.
//! - [`Invalid`]: why a propagation produced no valid trajectory (a state bound, a NaN, a
//!   simulator warning).
//! - [`Cost`]: the cost of a trajectory, [`DurationCost`] by default.
//! - [`Validity`] and [`CostToGo`]: what a world tells a planner about trajectories and poses.
//!
//! ```
//! use tread_core::{Plan, Trajectory};
//! let mut plan = Plan::new(2);
//! plan.push(&[0.5, 0.5], 10); // both tracks at 0.5 m/s for 10 steps
//! plan.push(&[-0.2, 0.2], 5); // turn in place for 5 steps
//! assert_eq!(plan.total_steps(), 15);
//! assert_eq!(plan.segments().nth(1).unwrap().control, &[-0.2, 0.2]);
//! ```

mod bounds;
mod cost;
mod footprint;
mod plan;
mod pose;
mod problem;
mod solid;
mod system;
mod trajectory;

pub use bounds::Bounds;
pub use cost::{Cost, DurationCost};
pub use footprint::Footprint;
pub use plan::{Plan, Segment};
pub use pose::{roll_pitch_of_quat, wrap_angle, yaw_of_quat, MotionRates, Pose2};
pub use problem::{follow_local_goals, AlwaysValid, CostToGo, Gate, LocalGoals, Routes, Validity};
pub use solid::{HeightGrid, Pose3, Solid, SolidShape};
pub use system::{Invalid, InvalidReason, Propagator, System};
pub use trajectory::Trajectory;
