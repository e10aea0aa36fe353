//! Learned goal-reaching controllers in the planner (the paper's contribution).
//!
//! - [`runtime`]: finds ONNX Runtime's shared library (the PyPI wheel's) and loads it once.
//! - [`Card`]: the policy card written beside every exported ONNX file by `training/`.
//! - [`PolicyModel`] / [`Policy`]: a checked policy, and one inference session of it.
//! - [`features`]: the policy input from a tree node and a local goal; outputs to controls.
//! - [`LearnedExpansion`]: the RLC and SLC Blossom expansions and their ablations.

pub mod card;
mod error;
pub mod evaluate;
mod expansion;
pub mod features;
mod policy;
pub mod runtime;
pub mod shipped;

pub use card::{Card, CardPlanner, PolicyKind};
pub use error::PolicyError;
pub use expansion::{Controller, ExpansionConfig, FirstGoal, LearnedExpansion, BANG_HOLD_FACTOR, ROUND_BATCH};
pub use policy::{Policy, PolicyModel};
