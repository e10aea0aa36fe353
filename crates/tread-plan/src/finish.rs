//! Goals that are poses, and the propagation-only finisher that reaches them.
//!
//! A sampling planner stops in a region; a benchmark such as dynobench asks for the goal pose to
//! 3 cm in its weighted distance. [`GoalPose`] is that goal: a pose (and, for a robot with speeds
//! in its state, target speeds), each term weighted, and a tolerance. The tree still grows toward
//! the problem's goal region (the disc around the goal's x, y), and every node that reaches the
//! region is handed to the [`Finisher`]: it takes the controls of the last edges into that node
//! (at least [`FinisherParams::min_steps`] steps, from an ancestor `A`) as its first guess and
//! moves them by **Levenberg–Marquardt** on the weighted end-state error, with the Jacobian by
//! finite differences of forward propagation (so it needs no derivatives of the system, and
//! works for a simulator as for the analytic models), inside the control bounds (each step
//! projected onto them). A system cheap to propagate has every step's control optimised; a
//! simulator has the horizon cut into [`FinisherParams::knots`] blocks of constant control, so
//! that a Jacobian costs a few rollouts, not one per step and control. Several horizons are
//! tried (the guess's length, then longer and shorter), and a result counts only when the whole finished trajectory from `A` is valid
//! by the problem's exact check and ends within the tolerance. The solution is then the tree's
//! path to `A` followed by the finished controls.

use tread_core::{wrap_angle, Plan, Propagator, System, Trajectory};

use crate::problem::Problem;
use crate::tree::{NodeId, Tree};

/// The control nearest zero within the system's bounds: holding still, or the slowest a robot
/// that cannot stop may go.
pub(crate) fn still_control(system: &dyn System) -> Vec<f64> {
    let b = system.control_bounds();
    (0..b.dim()).map(|i| 0.0f64.clamp(b.lo()[i], b.hi()[i])).collect()
}

/// The longest horizon the finisher optimises (steps).
pub const MAX_FINISH_STEPS: usize = 400;

/// A goal pose with its tolerance, in dynobench's weighted distance:
/// `‖(x, y) − goal‖ + w_θ·|θ − θ_goal| + Σ w_i·|s_i − target_i|` (θ's difference wrapped).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GoalPose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad).
    pub theta: f64,
    /// Weight of the heading error (dynobench: 0.5 per radian).
    pub heading_weight: f64,
    /// Further state numbers: `(index in the state, target, weight)` (dynobench's second-order
    /// unicycle: v and ω at 0, weight 0.25 each).
    pub extra: Vec<(usize, f64, f64)>,
    /// The largest distance that counts as reached (dynobench: 0.03).
    pub tolerance: f64,
}

impl GoalPose {
    /// The weighted distance of a state (its pose by `system`) from the goal.
    pub fn distance(&self, system: &dyn System, state: &[f64]) -> f64 {
        let p = system.pose(state);
        let mut d = (p.x - self.x).hypot(p.y - self.y) + self.heading_weight * wrap_angle(p.theta - self.theta).abs();
        for &(i, target, w) in &self.extra {
            d += w * (state[i] - target).abs();
        }
        d
    }

    /// Whether a state is within the tolerance.
    pub fn reached(&self, system: &dyn System, state: &[f64]) -> bool {
        self.distance(system, state) <= self.tolerance
    }

    /// The residual vector Levenberg–Marquardt drives to zero (its terms are the distance's).
    pub(crate) fn residual(&self, system: &dyn System, state: &[f64], out: &mut Vec<f64>) {
        let p = system.pose(state);
        out.clear();
        out.extend([p.x - self.x, p.y - self.y, self.heading_weight * wrap_angle(p.theta - self.theta)]);
        for &(i, target, w) in &self.extra {
            out.push(w * (state[i] - target));
        }
    }
}

/// The finisher's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinisherParams {
    /// The fewest steps it re-optimises before the region node (from an ancestor, or the root).
    pub min_steps: usize,
    /// Levenberg–Marquardt iterations per horizon.
    pub iterations: usize,
    /// Horizons tried, as offsets in steps from the guess's length, in order.
    pub horizon_offsets: [i32; 5],
    /// The most propagation steps one attempt may take (it gives up beyond), so that an
    /// attempt never holds a run far past its time budget or a Ctrl-C: [`Finisher::new`] takes
    /// 5 000 000 for a system cheap to propagate (about 0.1 s of Euler steps), 20 000 for a
    /// simulator (the Segway: about 2 s).
    pub max_steps_per_attempt: u64,
    /// Blocks of constant control the horizon is cut into (`None`: every step is its own).
    /// [`Finisher::new`] takes 8 for a simulator: its Jacobian costs 8 × controls rollouts,
    /// and a forward difference of a few steps' control is larger than a simulator's solver
    /// noise.
    pub knots: Option<usize>,
    /// The largest share of all propagation steps (the finisher's and the tree's edges')
    /// the finisher may take: a region node arriving when it has taken more is not finished.
    /// `1.0` (no limit) by default; [`Finisher::new`] takes `0.5` for a simulator, whose
    /// attempts would otherwise leave the tree no time to grow.
    pub work_share: f64,
    /// The least relative gain in the residual's norm an iteration must make for the next to
    /// run (0.01): what is left of the attempt's budget goes to the next horizon instead.
    pub min_gain: f64,
    /// The forward-difference step, as a fraction of each control's range (`1e-6`; a
    /// simulator gets `1e-4`, above its contact solver's tolerance).
    pub fd_step: f64,
}

impl Default for FinisherParams {
    fn default() -> Self {
        FinisherParams {
            min_steps: 30,
            iterations: 40,
            horizon_offsets: [0, 10, 20, -5, 40],
            max_steps_per_attempt: 5_000_000,
            knots: None,
            work_share: 1.0,
            min_gain: 0.01,
            fd_step: 1e-6,
        }
    }
}

/// A finished path: the ancestor it leaves the tree at, and the controls from there.
#[derive(Debug, Clone)]
pub struct Finish {
    /// The tree node the finished controls start from.
    pub from: NodeId,
    /// The controls: one segment per step, or per block of constant control for a simulator.
    pub plan: Plan,
    /// The trajectory from `from`'s state.
    pub traj: Trajectory,
    /// Its cost (the problem's cost of `traj`).
    pub cost: f64,
}

/// Levenberg–Marquardt over a path's last controls, by forward propagation only. Keep one per
/// planner run: its buffers are reused.
pub struct Finisher {
    params: FinisherParams,
    propagator: Box<dyn Propagator>,
    controls: Vec<f64>,
    trial: Vec<f64>,
    jac: Vec<f64>,
    r: Vec<f64>,
    r_trial: Vec<f64>,
    plan: Plan,
    traj: Trajectory,
    /// The line every state of the current attempt keeps to ([`Finisher::reach_along`]).
    line: Option<(tread_core::Pose2, f64)>,
    /// Propagation steps of the current attempt.
    steps_used: u64,
    /// Propagation steps of every attempt.
    pub total_steps: u64,
    /// Attempts made (region nodes handed to it).
    pub attempts: u64,
    /// Attempts that gave a finished path.
    pub successes: u64,
}

impl std::fmt::Debug for Finisher {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Finisher").field("attempts", &self.attempts).field("successes", &self.successes).finish()
    }
}

impl Finisher {
    /// A finisher for `problem`'s system. A simulator (not
    /// [`tread_core::System::cheap_to_propagate`]) gets at most 20 000 steps an attempt, 8
    /// knots (unless `params` has fewer) and a forward-difference step of at least `1e-4`.
    pub fn new(problem: &Problem, mut params: FinisherParams) -> Self {
        if !problem.system.cheap_to_propagate() {
            params.max_steps_per_attempt = params.max_steps_per_attempt.min(20_000);
            params.knots = Some(params.knots.unwrap_or(8).min(8));
            params.fd_step = params.fd_step.max(1e-4);
            params.work_share = params.work_share.min(0.5);
        }
        Finisher {
            params,
            steps_used: 0,
            total_steps: 0,
            propagator: problem.system.propagator(),
            controls: Vec::new(),
            trial: Vec::new(),
            jac: Vec::new(),
            r: Vec::new(),
            r_trial: Vec::new(),
            plan: Plan::new(problem.system.control_bounds().dim()),
            traj: Trajectory::default(),
            line: None,
            attempts: 0,
            successes: 0,
        }
    }

    /// Whether the finisher's steps so far are within its share of all steps, beside
    /// `tree_steps` of the tree's edges.
    pub fn within_share(&self, tree_steps: u64) -> bool {
        let own = self.total_steps as f64;
        own <= self.params.work_share * (own + tree_steps as f64)
    }

    /// Moves `guess` (one control per step) by Levenberg–Marquardt until the end of its
    /// trajectory from `start` is within `goal`'s tolerance, inside the control bounds and
    /// the attempt's step budget; returns the plan and its trajectory when the trajectory is
    /// valid and ends there. [`crate::Optimiser`] connects two states of a solution with it.
    pub fn reach(
        &mut self,
        problem: &Problem,
        goal: &GoalPose,
        start: &[f64],
        guess: &[f64],
    ) -> Option<(Plan, Trajectory)> {
        self.line = None;
        self.reach_inner(problem, goal, start, guess)
    }

    /// As [`Finisher::reach`], with every recorded state held to the line through `line`'s
    /// position along its heading as well as the end to the goal: the residual gains each
    /// state's distance from the line and its heading's difference from the line's (times
    /// `heading_weight`). A way through a narrow passage keeps to its axis so.
    pub fn reach_along(
        &mut self,
        problem: &Problem,
        goal: &GoalPose,
        line: tread_core::Pose2,
        heading_weight: f64,
        start: &[f64],
        guess: &[f64],
    ) -> Option<(Plan, Trajectory)> {
        self.line = Some((line, heading_weight));
        let found = self.reach_inner(problem, goal, start, guess);
        self.line = None;
        found
    }

    fn reach_inner(
        &mut self,
        problem: &Problem,
        goal: &GoalPose,
        start: &[f64],
        guess: &[f64],
    ) -> Option<(Plan, Trajectory)> {
        let m = problem.system.control_bounds().dim();
        let steps = guess.len() / m;
        if steps == 0 || steps * m != guess.len() {
            return None;
        }
        self.steps_used = 0;
        self.controls.clear();
        self.controls.extend_from_slice(guess);
        self.compress(m, steps);
        self.optimise(problem, goal, start, steps, NodeId(0)).map(|f| (f.plan, f.traj))
    }

    /// Tries to finish the path to `node` onto `goal`; returns the finished path when its
    /// trajectory is valid and ends within the tolerance. A horizon that could not end the
    /// whole path below `below` (its duration times the cost's [`tread_core::Cost::min_rate`],
    /// after the ancestor's cost-to-come) is not tried: `f64::INFINITY` tries every one.
    pub fn finish(
        &mut self,
        problem: &Problem,
        goal: &GoalPose,
        tree: &Tree,
        node: NodeId,
        below: f64,
    ) -> Option<Finish> {
        self.attempts += 1;
        self.steps_used = 0;
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        // walk back to an ancestor at least min_steps before the node
        let path = tree.path_to(node);
        let mut guess = Plan::new(m);
        let mut k = path.len() - 1;
        let mut steps = 0usize;
        while k > 0 && steps < self.params.min_steps {
            guess.clear();
            tree.append_edge_plan(path[k], &mut guess);
            steps += guess.total_steps() as usize;
            k -= 1;
        }
        let from = path[k];
        // the edges after the ancestor, in order
        guess.clear();
        for &n in &path[k + 1..] {
            tree.append_edge_plan(n, &mut guess);
        }
        let mut base = Vec::with_capacity(steps * m);
        guess.push_step_controls(0..u64::MAX, &mut base);
        if base.is_empty() {
            // the root is in the region: start from holding still
            let still = still_control(sys);
            for _ in 0..self.params.min_steps {
                base.extend_from_slice(&still);
            }
        }
        let start = tree.state(from).to_vec();
        let t0 = base.len() / m;
        // the cost a horizon of t steps adds is at least t times this
        let step_floor = sys.step_secs() * problem.cost.min_rate();
        let room = below - tree.node(from).g;
        let mut best: Option<Finish> = None;
        // a longer horizon is padded by holding the last control, or holding still
        let still = still_control(sys);
        'horizons: for off in self.params.horizon_offsets {
            let t = t0 as i64 + i64::from(off);
            if t < 1 || t as usize > MAX_FINISH_STEPS {
                continue;
            }
            let t = t as usize;
            if t as f64 * step_floor >= room {
                continue;
            }
            for pad_still in [false, true] {
                if pad_still && t <= t0 {
                    continue;
                }
                self.controls.clear();
                for s in 0..t {
                    if s < t0 {
                        self.controls.extend_from_slice(&base[s * m..(s + 1) * m]);
                    } else if pad_still {
                        self.controls.extend_from_slice(&still);
                    } else {
                        self.controls.extend_from_slice(&base[(t0 - 1) * m..t0 * m]);
                    }
                }
                self.compress(m, t);
                if let Some(f) = self.optimise(problem, goal, &start, t, from) {
                    if best.as_ref().is_none_or(|b| f.cost < b.cost) {
                        best = Some(f);
                    }
                    // the guess's own length worked: longer horizons cost more
                    if off <= 0 {
                        break 'horizons;
                    }
                    continue 'horizons;
                }
            }
        }
        if best.is_some() {
            self.successes += 1;
        }
        best
    }

    /// Replaces the per-step controls of a horizon of `steps` by one control per block (each
    /// block's mean), when the horizon is cut into blocks.
    fn compress(&mut self, m: usize, steps: usize) {
        let block = self.block_len(steps);
        if block == 1 {
            return;
        }
        let blocks = steps.div_ceil(block);
        for b in 0..blocks {
            let (s0, s1) = (b * block, ((b + 1) * block).min(steps));
            for i in 0..m {
                let sum: f64 = (s0..s1).map(|s| self.controls[s * m + i]).sum();
                self.controls[b * m + i] = sum / (s1 - s0) as f64;
            }
        }
        self.controls.truncate(blocks * m);
    }

    /// The steps of each block of constant control over a horizon of `steps`.
    fn block_len(&self, steps: usize) -> usize {
        self.params.knots.map_or(1, |k| steps.div_ceil(k.max(1)))
    }

    /// The plan of `vars` (one control per block of `block` steps) over `steps` steps.
    fn fill_plan(plan: &mut Plan, vars: &[f64], m: usize, block: usize, steps: usize) {
        plan.clear();
        for (b, c) in vars.chunks_exact(m).enumerate() {
            let n = block.min(steps - b * block);
            plan.push(c, n as u32);
        }
    }

    fn propagate(&mut self, problem: &Problem, start: &[f64], vars: &[f64], steps: usize) -> bool {
        // over the attempt's budget every propagation fails, which ends the attempt
        if self.steps_used + steps as u64 > self.params.max_steps_per_attempt {
            return false;
        }
        self.steps_used += steps as u64;
        self.total_steps += steps as u64;
        let m = problem.system.control_bounds().dim();
        let block = self.block_len(steps);
        Self::fill_plan(&mut self.plan, vars, m, block, steps);
        self.propagator.propagate(start, &self.plan, &mut self.traj).is_ok()
    }

    fn end_residual(&mut self, problem: &Problem, goal: &GoalPose, start: &[f64], trial: bool, steps: usize) -> bool {
        let controls = if trial { std::mem::take(&mut self.trial) } else { std::mem::take(&mut self.controls) };
        let ok = self.propagate(problem, start, &controls, steps);
        if trial {
            self.trial = controls;
        } else {
            self.controls = controls;
        }
        if !ok {
            return false;
        }
        let end = self.traj.last().expect("the start is recorded");
        let out = if trial { &mut self.r_trial } else { &mut self.r };
        goal.residual(&*problem.system, end, out);
        if let Some((line, w)) = self.line {
            let (c, s) = (line.theta.cos(), line.theta.sin());
            for st in self.traj.states().skip(1) {
                let p = problem.system.pose(st);
                out.push((p.y - line.y) * c - (p.x - line.x) * s);
                out.push(w * wrap_angle(p.theta - line.theta));
            }
        }
        true
    }

    fn optimise(
        &mut self,
        problem: &Problem,
        goal: &GoalPose,
        start: &[f64],
        steps: usize,
        from: NodeId,
    ) -> Option<Finish> {
        let sys = &*problem.system;
        let b = sys.control_bounds().clone();
        let m = b.dim();
        let n = self.controls.len();
        if !self.end_residual(problem, goal, start, false, steps) {
            return None;
        }
        let mut lambda = 1e-3;
        let norm2 = |r: &[f64]| r.iter().map(|v| v * v).sum::<f64>();
        for _ in 0..self.params.iterations {
            let end = self.traj.last().expect("recorded").to_vec();
            // aim below the tolerance, so that rounding elsewhere (a checker's own arithmetic)
            // cannot tip the result over it
            if goal.distance(sys, &end) <= 0.5 * goal.tolerance {
                break;
            }
            let nr = self.r.len();
            // Jacobian of the residual by forward differences, one propagation per control
            self.jac.clear();
            self.jac.resize(nr * n, 0.0);
            let r0 = self.r.clone();
            self.trial.clone_from(&self.controls);
            for j in 0..n {
                let (lo, hi) = (b.lo()[j % m], b.hi()[j % m]);
                let h = self.params.fd_step * (hi - lo).max(1e-9);
                // step inward from a bound, one control at a time
                let hj = if self.controls[j] + h <= hi { h } else { -h };
                self.trial[j] = self.controls[j] + hj;
                let ok = self.end_residual(problem, goal, start, true, steps);
                self.trial[j] = self.controls[j];
                if !ok {
                    continue;
                }
                for (i, (rt, r)) in self.r_trial.iter().zip(&r0).enumerate() {
                    self.jac[i * n + j] = (rt - r) / hj;
                }
            }
            // (JᵀJ + λ diag) δ = −Jᵀr, solved in the residual's small space: δ = −Jᵀ (JJᵀ + λI)⁻¹ r
            let mut improved = false;
            for _ in 0..8 {
                let jjt = nalgebra::DMatrix::from_fn(nr, nr, |a, c| {
                    (0..n).map(|k| self.jac[a * n + k] * self.jac[c * n + k]).sum::<f64>()
                        + if a == c { lambda } else { 0.0 }
                });
                let rhs = nalgebra::DVector::from_column_slice(&r0);
                let Some(y) = jjt.cholesky().map(|c| c.solve(&rhs)) else {
                    lambda *= 10.0;
                    continue;
                };
                self.trial.clone_from(&self.controls);
                for k in 0..n {
                    let d: f64 = (0..nr).map(|a| self.jac[a * n + k] * y[a]).sum();
                    let (lo, hi) = (b.lo()[k % m], b.hi()[k % m]);
                    self.trial[k] = (self.trial[k] - d).clamp(lo, hi);
                }
                if self.end_residual(problem, goal, start, true, steps) && norm2(&self.r_trial) < norm2(&r0) {
                    std::mem::swap(&mut self.controls, &mut self.trial);
                    std::mem::swap(&mut self.r, &mut self.r_trial);
                    lambda = (lambda * 0.3).max(1e-9);
                    improved = true;
                    break;
                }
                lambda *= 10.0;
            }
            // a step that failed, or gained under min_gain, ends this horizon: what is left of the
            // attempt's budget goes to the next (a robot short of the goal at full speed
            // needs a longer horizon, not smaller steps)
            if !improved || norm2(&self.r) > (1.0 - self.params.min_gain).powi(2) * norm2(&r0) {
                break;
            }
        }
        // the accepted controls' trajectory, checked
        let controls = std::mem::take(&mut self.controls);
        let ok = self.propagate(problem, start, &controls, steps);
        self.controls = controls;
        if !ok {
            return None;
        }
        let end = self.traj.last().expect("recorded");
        if !goal.reached(sys, end) || problem.validity.first_invalid(sys, &self.traj).is_some() {
            return None;
        }
        let mut plan = Plan::new(m);
        Self::fill_plan(&mut plan, &self.controls, m, self.block_len(steps), steps);
        let cost = problem.cost.trajectory_cost(sys, &self.traj);
        Some(Finish { from, plan, traj: self.traj.clone(), cost })
    }
}
