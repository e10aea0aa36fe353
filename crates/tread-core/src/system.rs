//! [`System`] and [`Propagator`]: forward propagation, the only primitive the planners use.

use std::fmt;

use crate::{Bounds, Footprint, MotionRates, Plan, Pose2, Trajectory};

/// A robot model for propagation-only planning.
///
/// A system is immutable and shared between threads; the per-thread mutable part (simulator
/// scratch memory) lives in the [`Propagator`]s it hands out. States are flat `f64` vectors of
/// [`System::state_dim`] numbers whose layout the system defines; planners only look at them
/// through [`System::pose`] and the bounds.
pub trait System: Send + Sync {
    /// Short name, e.g. `diff_drive_first_order`.
    fn name(&self) -> &str;

    /// Number of numbers in a state.
    fn state_dim(&self) -> usize;

    /// Names of the state's numbers, for logs and recordings.
    fn state_names(&self) -> Vec<String>;

    /// Bounds of the control space `U`; `control_bounds().dim()` is the control dimension.
    fn control_bounds(&self) -> &Bounds;

    /// Seconds per propagation step; a trajectory records one state per step.
    fn step_secs(&self) -> f64;

    /// Workspace projection of a state: position and heading.
    fn pose(&self, state: &[f64]) -> Pose2;

    /// The robot's outline seen from above.
    fn footprint(&self) -> &Footprint;

    /// The pose at fraction `t` ∈ [0, 1] of the motion from state `a` to the state `b` recorded
    /// one step later: what continuous collision checking follows between recorded states.
    ///
    /// The default is the constant-twist motion between the two poses ([`Pose2::screw`]), exact
    /// for a robot that holds its body velocity over a step (a first-order differential drive).
    /// A system whose velocity changes within a step overrides it with its own motion.
    fn pose_between(&self, a: &[f64], b: &[f64], t: f64) -> Pose2 {
        self.pose(a).screw(&self.pose(b), t)
    }

    /// Bounds on the speed and turn rate of the motion [`System::pose_between`] describes, per
    /// unit of its fraction `t`. Continuous collision checking advances along the motion by the
    /// footprint's clearance divided by the speed these bounds give its farthest point, so they
    /// must never be too small.
    fn motion_rates(&self, a: &[f64], b: &[f64]) -> MotionRates {
        self.pose(a).screw_rates(&self.pose(b))
    }

    /// Upper bound on the planar speed (m/s), for admissible time heuristics.
    fn max_speed_mps(&self) -> f64;

    /// A lower bound on the time (s) to travel `metres` from `state`: no trajectory from it
    /// covers that distance sooner. The default, `metres / max_speed_mps()`, holds for any
    /// system; one whose speed builds up at a bounded acceleration (the second-order drive) adds
    /// what reaching top speed from its state takes.
    fn min_secs_to_travel(&self, _state: &[f64], metres: f64) -> f64 {
        metres.max(0.0) / self.max_speed_mps()
    }

    /// Whether propagating is cheap next to checking a trajectory against the world (a closed
    /// form or a few arithmetic operations per step). A planner may then propagate an edge again
    /// when it needs the trajectory rather than keep it; propagation is deterministic, so this
    /// changes memory and speed, never a result. Default: false (a simulator).
    fn cheap_to_propagate(&self) -> bool {
        false
    }

    /// Bytes one of its propagators holds ([`System::propagator`]: a simulator's `mjData`), which
    /// a planner counts toward its memory budget once per propagator it keeps. Default 0 (an
    /// analytic model keeps a few numbers).
    fn propagator_bytes(&self) -> usize {
        0
    }

    /// The bounds a state's numbers must keep, as `(index, lo, hi)`: a propagation that takes
    /// one outside fails with [`crate::InvalidReason::StateBound`]. Optimisers keep clear of
    /// them. Default: none.
    fn state_bounds(&self) -> Vec<(usize, f64, f64)> {
        Vec::new()
    }

    /// The state at rest at `pose` (zero velocities), written into `out` (`state_dim` long).
    fn rest_state(&self, pose: Pose2, out: &mut [f64]);

    /// A new propagator, one per worker thread.
    fn propagator(&self) -> Box<dyn Propagator>;
}

/// Forward propagation with per-thread scratch memory.
pub trait Propagator: Send {
    /// Propagates `plan` from `start`, replacing `out` with the start state followed by the state
    /// after every step. Allocates nothing once `out` has grown to the plan's length.
    ///
    /// # Errors
    /// [`Invalid`] at the first step whose state is not valid (a state bound left, a non-finite
    /// number, a simulator warning). `out` then holds the states up to and including that step. A
    /// failed propagation never affects the next one.
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid>;
}

/// Why a propagation stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Index of the offending state in the trajectory (0 = the start state).
    pub state_index: usize,
    /// What was wrong.
    pub reason: InvalidReason,
}

/// What made a state invalid.
#[derive(Debug, Clone, PartialEq)]
pub enum InvalidReason {
    /// State number `dim` left its bound `[lo, hi]`.
    StateBound {
        /// Index of the number in the state.
        dim: usize,
        /// Its value.
        value: f64,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// State number `dim` is NaN or infinite.
    NonFinite {
        /// Index of the number in the state.
        dim: usize,
    },
    /// The start state or a control has the wrong dimension, or a control is outside `U`.
    BadInput(&'static str),
    /// The simulator reported a problem (MuJoCo warning or error).
    Simulator(String),
    /// A system-specific validity rule failed (e.g. the robot tipped over).
    Rule(String),
}

impl fmt::Display for Invalid {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "state {}: ", self.state_index)?;
        match &self.reason {
            InvalidReason::StateBound { dim, value, lo, hi } => {
                write!(f, "state[{dim}] = {value} outside [{lo}, {hi}]")
            }
            InvalidReason::NonFinite { dim } => write!(f, "state[{dim}] is not finite"),
            InvalidReason::BadInput(what) => write!(f, "bad input: {what}"),
            InvalidReason::Simulator(msg) => write!(f, "simulator: {msg}"),
            InvalidReason::Rule(msg) => f.write_str(msg),
        }
    }
}

impl std::error::Error for Invalid {}
