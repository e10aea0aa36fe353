//! [`Gates`]: through narrow passages by forward propagation, aligned.
//!
//! A passage barely wider than the robot is entered only by a robot already on its axis and
//! heading along it: at 5% wider than the robot, a first-order drive of 0.9 m × 0.6 m has 1.5 cm
//! and 2° to spare. Neither random controls nor a controller trained in an empty world (which
//! reaches a disc, any heading) hit that often. Where the local-goal field knows such a passage
//! ([`tread_core::LocalGoals::gate`]), [`Gates`] adds one edge to a node's Blossom (its first,
//! outside the passage; any, in it): the node's way to the next gate pose, to the gate's
//! tolerance, found by the finisher's Levenberg–Marquardt over forward propagation
//! ([`Finisher::reach`], [`Finisher::reach_along`] between the walls) from the inner
//! expansion's own drive toward the gate (or from holding still, for an expansion without a
//! controller).
//! The edge is checked like any other; the planner keeps or drops it as it does the rest.

use rand_chacha::ChaCha8Rng;
use tread_core::{Gate, Pose2};

use crate::expansion::{Expansion, ExpansionContext, Proposal, RoundItem};
use crate::finish::{still_control, Finisher, FinisherParams, GoalPose, MAX_FINISH_STEPS};
use crate::problem::Problem;
use crate::workers::Workers;

/// The settings of [`Gates`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GatesParams {
    /// The largest share of the propagation steps (the gates' over the inner expansion's plans')
    /// the attempts at a passage's mouth may take; a simulator (not
    /// [`tread_core::System::cheap_to_propagate`]) gets at most a third of it.
    pub work_share: f64,
    /// Levenberg–Marquardt iterations per attempt.
    pub iterations: usize,
    /// Edges that reach one gate after which it is tried no more (the tree has its way there).
    pub reached_per_gate: u32,
    /// Attempts at one gate that reach nothing after which it is tried no more (a gate the
    /// robot cannot reach aligned, such as one in a corner's narrowing).
    pub failures_per_gate: u32,
    /// The horizon's length over the guess's, tried when the guess's own fails (a robot that
    /// must turn before it drives needs longer than the controller's straight drive).
    pub longer: f64,
}

impl Default for GatesParams {
    fn default() -> Self {
        GatesParams { work_share: 0.3, iterations: 20, reached_per_gate: 4, failures_per_gate: 16, longer: 2.0 }
    }
}

/// An expansion with gate edges added to its Blossoms ([`crate::gates`]).
pub struct Gates<E> {
    inner: E,
    params: GatesParams,
    finisher: Option<Finisher>,
    guess: Proposal,
    controls: Vec<f64>,
    padded: Vec<f64>,
    /// Steps of the inner expansion's plans.
    inner_steps: u64,
    /// Per gate ([`Gates::gate_key`]): edges that reached it, attempts that did not.
    tally: Vec<((i64, i64), u32, u32)>,
    /// The poses (their bits) attempts failed from: the same attempt would fail again.
    failed_from: std::collections::HashSet<[u64; 3]>,
    /// Attempts made.
    pub attempts: u64,
    /// Attempts that reached their gate with a valid edge.
    pub successes: u64,
}

impl<E: std::fmt::Debug> std::fmt::Debug for Gates<E> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Gates")
            .field("inner", &self.inner)
            .field("attempts", &self.attempts)
            .field("successes", &self.successes)
            .finish()
    }
}

impl<E: Expansion> Gates<E> {
    /// `inner` with gates.
    pub fn new(inner: E, params: GatesParams) -> Self {
        Gates {
            inner,
            params,
            finisher: None,
            guess: Proposal::default(),
            controls: Vec::new(),
            padded: Vec::new(),
            inner_steps: 0,
            tally: Vec::new(),
            failed_from: std::collections::HashSet::new(),
            attempts: 0,
            successes: 0,
        }
    }

    /// The inner expansion.
    pub fn inner(&self) -> &E {
        &self.inner
    }

    /// A gate's key: its position in squares of a quarter of its heading weight (about an
    /// eighth of the robot), so that the gates of one passage met from nearby nodes count as one.
    fn gate_key(g: &Gate) -> (i64, i64) {
        let cell = (0.25 * g.heading_weight).max(1e-3);
        ((g.pose.x / cell).floor() as i64, (g.pose.y / cell).floor() as i64)
    }

    /// The way from `state` to `gate`, into `out`; whether one was found.
    fn reach(&mut self, ctx: &ExpansionContext<'_>, state: &[f64], gate: &Gate, out: &mut Proposal) -> bool {
        let problem = ctx.problem;
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        // the way to the gate, with its turn counted as its corners' swing (heading weight ×
        // angle), at half the top speed: the controller's drive toward the gate (else holding
        // still) for that long
        let dist = (gate.pose.x - ctx.pose.x).hypot(gate.pose.y - ctx.pose.y)
            + gate.heading_weight * tread_core::wrap_angle(gate.pose.theta - ctx.pose.theta).abs();
        let steps = ((2.0 * dist / sys.max_speed_mps().max(1e-9) / sys.step_secs()).ceil() as usize)
            .clamp(4, MAX_FINISH_STEPS / 2);
        self.controls.clear();
        if self.inner.drive_toward(ctx, state, &gate.pose, steps as u32, &mut self.guess) {
            self.guess.plan.push_step_controls(0..u64::MAX, &mut self.controls);
        }
        if self.controls.is_empty() {
            let still = still_control(sys);
            for _ in 0..steps {
                self.controls.extend_from_slice(&still);
            }
        }
        let goal = GoalPose {
            x: gate.pose.x,
            y: gate.pose.y,
            theta: gate.pose.theta,
            heading_weight: gate.heading_weight,
            extra: Vec::new(),
            tolerance: gate.tolerance_m,
        };
        let params = FinisherParams { iterations: self.params.iterations, ..FinisherParams::default() };
        let finisher = self.finisher.get_or_insert_with(|| Finisher::new(problem, params));
        let t0 = self.controls.len() / m;
        // between a passage's walls every state keeps to its axis; before its mouth the robot
        // may have to turn first
        let line = (!gate.entering).then_some(gate.pose);
        let attempt = |f: &mut Finisher, guess: &[f64]| match line {
            Some(l) => f.reach_along(problem, &goal, l, gate.heading_weight, state, guess),
            None => f.reach(problem, &goal, state, guess),
        };
        let mut found = attempt(finisher, &self.controls);
        if found.is_none() {
            // longer, holding the last control
            let t = ((t0 as f64 * self.params.longer).ceil() as usize).min(MAX_FINISH_STEPS);
            self.padded.clear();
            self.padded.extend_from_slice(&self.controls);
            let last = self.controls[(t0 - 1) * m..t0 * m].to_vec();
            for _ in t0..t {
                self.padded.extend_from_slice(&last);
            }
            found = attempt(finisher, &self.padded);
        }
        let Some((plan, traj)) = found else { return false };
        out.plan = plan;
        out.traj = traj;
        out.propagated = true;
        out.checked = true;
        true
    }
}

impl<E: Expansion> Gates<E> {
    /// After the inner expansion proposed `out` from `state`: near a passage, one more plan, to
    /// its next gate pose.
    fn add_gate(&mut self, ctx: &ExpansionContext<'_>, state: &[f64], out: &mut Vec<Proposal>) {
        self.inner_steps += out.iter().map(|p| p.plan.total_steps()).sum::<u64>();
        let Some(gate) = ctx.problem.local_goals.as_ref().and_then(|f| f.gate(&ctx.pose)) else { return };
        // a node outside a passage tries its mouth once, within the work share; a node in the
        // passage (few: the gates' own) tries its next gate at every expansion
        if gate.entering {
            let own = self.finisher.as_ref().map_or(0, |f| f.total_steps) as f64;
            let share = if ctx.problem.system.cheap_to_propagate() {
                self.params.work_share
            } else {
                self.params.work_share / 3.0
            };
            if !ctx.first_expansion || own > share * self.inner_steps.max(1) as f64 {
                return;
            }
        }
        let from = [ctx.pose.x.to_bits(), ctx.pose.y.to_bits(), ctx.pose.theta.to_bits()];
        if self.failed_from.contains(&from) {
            return;
        }
        let key = Self::gate_key(&gate);
        let (done, failed) = self.tally.iter().find(|t| t.0 == key).map_or((0, 0), |t| (t.1, t.2));
        if done >= self.params.reached_per_gate || failed >= self.params.failures_per_gate {
            return;
        }
        self.attempts += 1;
        let mut p = Proposal::default();
        let ok = self.reach(ctx, state, &gate, &mut p);
        tracing::trace!(
            "gate from ({:.2}, {:.2}, {:.2}) to ({:.3}, {:.3}, {:.3}), tolerance {:.4}: {ok}",
            ctx.pose.x,
            ctx.pose.y,
            ctx.pose.theta,
            gate.pose.x,
            gate.pose.y,
            gate.pose.theta,
            gate.tolerance_m
        );
        let i = match self.tally.iter().position(|t| t.0 == key) {
            Some(i) => i,
            None => {
                self.tally.push((key, 0, 0));
                self.tally.len() - 1
            }
        };
        if ok {
            self.successes += 1;
            self.tally[i].1 += 1;
            out.push(p);
        } else {
            self.tally[i].2 += 1;
            self.failed_from.insert(from);
        }
    }
}

impl<E: Expansion> Expansion for Gates<E> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn propose(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut ChaCha8Rng,
        out: &mut Vec<Proposal>,
    ) {
        self.inner.propose(ctx, state, k, rng, out);
        self.add_gate(ctx, state, out);
    }

    fn propose_round(&mut self, problem: &Problem, workers: &Workers, round: &mut [RoundItem], rng: &mut ChaCha8Rng) {
        self.inner.propose_round(problem, workers, round, rng);
        for item in round.iter_mut().filter(|i| i.k > 0) {
            self.add_gate(&item.context(problem, workers), &item.state, &mut item.out);
        }
    }

    fn drive_toward(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        goal: &Pose2,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        self.inner.drive_toward(ctx, state, goal, max_steps, out)
    }

    fn drive_along(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        track: &crate::expansion::Track,
        aim: crate::expansion::TrackAim,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        self.inner.drive_along(ctx, state, track, aim, max_steps, out)
    }
}
