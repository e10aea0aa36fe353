//! [`Expansion`]: where the controls of a new edge come from (the paper's EXPAND-NODE hook).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2};

use crate::problem::Problem;

/// What an expansion may look at besides the node's state.
#[derive(Clone, Copy)]
pub struct ExpansionContext<'a> {
    /// The problem.
    pub problem: &'a Problem,
    /// The node's workspace pose.
    pub pose: Pose2,
    /// Whether this is the node's first expansion. DIRT asks for the informed plan only then: a
    /// deterministic controller toward the same informed goal would repeat the same edge on
    /// every later expansion of the node. RRT and SST always pass `true`.
    pub first_expansion: bool,
}

/// Proposes the plans of new edges out of a node.
pub trait Expansion: Send {
    /// Short name (`random`, `rlc`, `slc`).
    fn name(&self) -> &str;

    /// Fills `out` with `k` plans out of `state` (reusing the plans already in `out`). The first
    /// plan is the informed one for expansions that have one (the paper's first Blossom control).
    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Plan>,
    );
}

/// Random controls: each plan is one control drawn uniformly from U, held for a number of steps
/// drawn uniformly from `hold_steps` (inclusive).
#[derive(Debug, Clone)]
pub struct RandomExpansion {
    hold_steps: (u32, u32),
    control: Vec<f64>,
}

impl RandomExpansion {
    /// Random controls held for `hold_steps.0..=hold_steps.1` steps.
    pub fn new(hold_steps: (u32, u32)) -> Self {
        RandomExpansion {
            hold_steps: (hold_steps.0.max(1), hold_steps.1.max(hold_steps.0.max(1))),
            control: Vec::new(),
        }
    }
}

/// Resizes `out` to `k` cleared plans of `dim` controls, keeping their buffers (for
/// [`Expansion`] implementations).
pub fn reset_plans(out: &mut Vec<Plan>, k: usize, dim: usize) {
    out.truncate(k);
    for p in out.iter_mut() {
        if p.control_dim() == dim {
            p.clear();
        } else {
            *p = Plan::new(dim);
        }
    }
    while out.len() < k {
        out.push(Plan::new(dim));
    }
}

impl Expansion for RandomExpansion {
    fn name(&self) -> &str {
        "random"
    }

    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        _state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Plan>,
    ) {
        let b = ctx.problem.system.control_bounds();
        reset_plans(out, k, b.dim());
        self.control.resize(b.dim(), 0.0);
        for p in out.iter_mut() {
            b.sample_into(rng, &mut self.control);
            let steps = rng.random_range(self.hold_steps.0..=self.hold_steps.1);
            p.push(&self.control, steps);
        }
    }
}

impl Expansion for Box<dyn Expansion> {
    fn name(&self) -> &str {
        (**self).name()
    }

    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Plan>,
    ) {
        (**self).propose(ctx, state, k, rng, out);
    }
}
