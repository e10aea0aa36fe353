//! [`Expansion`]: where the controls of a new edge come from (the paper's EXPAND-NODE hook).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2, Trajectory};

use crate::problem::Problem;
use crate::workers::Workers;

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
    /// The planner's propagation threads, for expansions that propagate as they decide (a
    /// closed-loop rollout): each thread has its own propagator.
    pub workers: &'a Workers,
}

/// One plan an expansion proposes, with its propagation when the expansion already made it.
///
/// A closed-loop controller propagates as it decides; handing that trajectory over saves the
/// planner a second propagation of the same plan. Keep the proposals and reuse them: their
/// buffers grow once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Proposal {
    /// The plan.
    pub plan: Plan,
    /// When `propagated`: the plan propagated from the node's state (the state first) by the
    /// problem's system, as [`tread_core::Propagator::propagate`] gives it. It may stop early,
    /// at the first state in the goal; the planner cuts the plan there anyway.
    pub traj: Trajectory,
    /// Whether `traj` holds the plan's propagation. If not, the planner propagates the plan.
    pub propagated: bool,
    /// Whether `traj` was found valid in the world (`problem.validity`) as it was propagated, so
    /// the planner need not check it again.
    pub checked: bool,
}

impl Proposal {
    /// Empties the proposal for a new plan of `dim` controls, keeping its buffers.
    pub fn clear(&mut self, dim: usize) {
        if self.plan.control_dim() == dim {
            self.plan.clear();
        } else {
            self.plan = Plan::new(dim);
        }
        self.propagated = false;
        self.checked = false;
    }
}

/// Resizes `out` to `k` empty proposals of `dim` controls, keeping their buffers (for
/// [`Expansion`] implementations).
pub fn reset_proposals(out: &mut Vec<Proposal>, k: usize, dim: usize) {
    out.truncate(k);
    for p in out.iter_mut() {
        p.clear(dim);
    }
    out.resize_with(k, || Proposal { plan: Plan::new(dim), ..Proposal::default() });
}

/// One node of a round of expansions ([`Expansion::propose_round`]): what the expansion is told
/// of it, and its proposals. Keep the items and reuse them: their buffers grow once.
#[derive(Debug, Clone, Default)]
pub struct RoundItem {
    /// The node's workspace pose.
    pub pose: Pose2,
    /// Whether this is the node's first expansion ([`ExpansionContext::first_expansion`]).
    pub first_expansion: bool,
    /// The node's state.
    pub state: Vec<f64>,
    /// How many plans to propose (0: none; the item is skipped).
    pub k: usize,
    /// The proposals ([`Expansion::propose`]'s `out`).
    pub out: Vec<Proposal>,
}

impl RoundItem {
    /// What an expansion of this node sees ([`Expansion::propose`]'s context).
    pub fn context<'a>(&self, problem: &'a Problem, workers: &'a Workers) -> ExpansionContext<'a> {
        ExpansionContext { problem, pose: self.pose, first_expansion: self.first_expansion, workers }
    }
}

/// Proposes the plans of new edges out of a node.
pub trait Expansion: Send {
    /// Short name (`random`, `rlc`, `slc`).
    fn name(&self) -> &str;

    /// Fills `out` with `k` plans out of `state` (reusing the proposals already in `out`), each
    /// with its propagation if the expansion made one. The first plan is the informed one for
    /// expansions that have one (the paper's first Blossom control).
    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Proposal>,
    );

    /// Proposes for every node of a round at once (items with `k` 0 are skipped). The default is
    /// [`Expansion::propose`] for each item in turn. An expansion that propagates as it decides
    /// may instead run the items' rollouts on `workers`' threads (the learned controllers do, a
    /// node's Blossom on one thread); it must draw from `rng` in the items' order, never from a
    /// thread, and compute nothing whose floats depend on which thread ran it, so that a round
    /// gives the same proposals whatever the number of threads.
    fn propose_round(&mut self, problem: &Problem, workers: &Workers, round: &mut [RoundItem], rng: &mut ChaCha8Rng) {
        for item in round.iter_mut().filter(|i| i.k > 0) {
            self.propose(&item.context(problem, workers), &item.state, item.k, rng, &mut item.out);
        }
    }

    /// Drives from `state` toward the workspace pose `goal` for at most `max_steps` steps with
    /// the expansion's goal-reaching controller (a controller trained on pose goals steers to
    /// its heading too; one trained on points reaches its position at any heading), writing the
    /// plan and its propagation (not checked in the world) into `out`; returns whether it did.
    /// The optimiser's long shortcuts use it ([`crate::Optimiser`]). The default, for
    /// expansions without a controller (random controls), does nothing and returns `false`.
    fn drive_toward(
        &mut self,
        _ctx: &ExpansionContext<'_>,
        _state: &[f64],
        _goal: &Pose2,
        _max_steps: u32,
        _out: &mut Proposal,
    ) -> bool {
        false
    }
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
        out: &mut Vec<Proposal>,
    ) {
        let b = ctx.problem.system.control_bounds();
        reset_proposals(out, k, b.dim());
        self.control.resize(b.dim(), 0.0);
        for p in out.iter_mut() {
            b.sample_into(rng, &mut self.control);
            let steps = rng.random_range(self.hold_steps.0..=self.hold_steps.1);
            p.plan.push(&self.control, steps);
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
        out: &mut Vec<Proposal>,
    ) {
        (**self).propose(ctx, state, k, rng, out);
    }

    fn propose_round(&mut self, problem: &Problem, workers: &Workers, round: &mut [RoundItem], rng: &mut ChaCha8Rng) {
        (**self).propose_round(problem, workers, round, rng);
    }

    fn drive_toward(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        goal: &Pose2,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        (**self).drive_toward(ctx, state, goal, max_steps, out)
    }
}
