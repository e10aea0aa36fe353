//! Tightening a whole plan: the same path in fewer steps, by forward propagation only.
//!
//! A shortcut ([`crate::Optimiser`]'s windows) straightens one stretch of a solution; where a
//! solution is driven at top speed almost all the way, no stretch has time to gain, and the
//! slack is in the path's geometry as a whole (a wide berth round every corner). The leaders of
//! dynobench's table take that slack with a trajectory optimiser over the whole trajectory; so
//! does [`Tightener`], with the means tread has: the plan's controls, resampled into `cut`
//! fewer steps (so the robot ends short of the goal), are moved by **Levenberg–Marquardt**
//! until the end is in the goal again, inside the control bounds (an active set: a control at
//! its bound that the step would push out is held there), while every state whose clearance is
//! under [`TightenParams::clearance_m`] is pushed away from the obstacle by a hinge residual.
//! A state near one of the system's state bounds ([`tread_core::System::state_bounds`]: the
//! second-order models' speeds) is held inside it the same way. The Jacobian is by the chain
//! rule over single steps: each step's sensitivities to the state before it and to its control
//! by forward differences of one step, carried back from every row's state by an adjoint sweep;
//! a row's own derivative by its state is by forward differences too (the goal's residual; the
//! world's clearance, its gradient at the pose by three more queries of
//! [`tread_core::Validity::spare_clearance`]; the bounded number). So a Jacobian costs a few
//! propagation steps per step of the plan, not a rollout per control, and needs no derivatives
//! of the system and no steering function.
//!
//! Two first guesses: the controls resampled into fewer steps (the whole plan compressed in
//! time, which suits a first-order robot), or the plan without the steps nearest holding still
//! (turning in place, cruising: the velocity profile elsewhere is kept, so a second-order robot
//! still ends at rest, only short of the goal).
//! A one-step cut that reaches the goal through an obstacle (the clearance rows weigh little
//! against the goal's, and a pose inside an obstacle has no clearance gradient, so the goal's
//! pull can cut a corner through one) is run again from the same guess, guarded: once its
//! trajectory passes the problem's exact check, no step that would make it fail is taken
//! (the first two such second runs of a run, later ones while one in four succeeds). A result
//! counts only when its whole trajectory passes the check and ends in the goal; the caller then
//! keeps it only if it costs less.
//!
//! It is for systems cheap to propagate (every merit evaluation is a rollout of the plan), in worlds
//! that measure clearance: where [`tread_core::Validity::spare_clearance`] gives `None`, every
//! attempt fails and the plan is left to the shortcuts.

use tread_core::{wrap_angle, Plan, Pose2, Propagator, Trajectory};

use crate::finish::GoalPose;
use crate::problem::Problem;

/// The tightener's settings.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TightenParams {
    /// Whether whole plans are tightened at all.
    pub enabled: bool,
    /// States nearer an obstacle than this (m, beyond what validity requires) are pushed away.
    pub clearance_m: f64,
    /// The largest cut, as a share of the plan's (or window's) steps. The first cut is one
    /// step; it doubles after each success up to this share and halves after each failure,
    /// and a failure at one step ends the plan's (or window's) tightening: a plan near its
    /// best fails cheaply, a slack one soon loses many steps an attempt.
    pub max_cut: f64,
    /// Levenberg–Marquardt iterations of an attempt.
    pub iterations: usize,
    /// The most propagation steps one attempt may take.
    pub max_steps_per_attempt: u64,
    /// The longest stretch of a plan tightened at once (steps): a longer plan is tightened
    /// window by window, each ending at the state the plan had there.
    pub window_steps: usize,
    /// The longest plan tightened at all (steps). A pass of windows over a long plan driven at
    /// top speed most of the way costs far more than it gains: on the city maps (plans of
    /// 1 000–2 000 steps) it took a third of the search's iterations and left the cost where it
    /// was (docs/results.md), so such plans are left to the shortcuts.
    pub max_plan_steps: usize,
}

impl Default for TightenParams {
    fn default() -> Self {
        TightenParams {
            enabled: true,
            clearance_m: 0.05,
            max_cut: 0.1,
            iterations: 20,
            max_steps_per_attempt: 4_000_000,
            window_steps: 300,
            max_plan_steps: 600,
        }
    }
}

impl TightenParams {
    /// Checks the settings; the message names the setting, its value and the limit.
    ///
    /// # Errors
    /// A clearance outside (0, 1] m, a largest cut outside (0, 0.5], a window outside
    /// [8, 2000] steps, a longest plan shorter than the window, no iterations, or fewer than
    /// 1 000 steps an attempt.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.clearance_m > 0.0 && self.clearance_m <= 1.0) {
            return Err(format!("tighten clearance_m {}: must be in (0, 1]", self.clearance_m));
        }
        if !(self.max_cut > 0.0 && self.max_cut <= 0.5) {
            return Err(format!("tighten max_cut {}: must be in (0, 0.5]", self.max_cut));
        }
        if !(8..=2_000).contains(&self.window_steps) {
            return Err(format!("tighten window_steps {}: must be in [8, 2000]", self.window_steps));
        }
        if self.max_plan_steps < self.window_steps {
            return Err(format!(
                "tighten max_plan_steps {}: must be at least window_steps ({})",
                self.max_plan_steps, self.window_steps
            ));
        }
        if self.iterations == 0 || self.max_steps_per_attempt < 1_000 {
            return Err(format!(
                "tighten iterations {} and max_steps_per_attempt {}: must be at least 1 and 1000",
                self.iterations, self.max_steps_per_attempt
            ));
        }
        Ok(())
    }
}

/// The weight of a clearance row against the goal's (per metre). A state touching an obstacle
/// weighs as much as 5 mm of the end's miss (0.05 m × 0.1), a tenth of dynobench's tolerance:
/// the rows keep the steps off the walls, and no longer outweigh the goal. At 2.0 (a state on
/// the wall as heavy as 0.1 m of miss) plans through narrow gaps stopped tightening while
/// many states were near a wall (dynobench's kinks and parallel parks; docs/results.md).
const CLEARANCE_WEIGHT: f64 = 0.1;
/// The share of a goal pose's tolerance a tightened plan must end within.
const GOAL_AIM: f64 = 0.9;
/// The forward-difference step of the clearance's gradient (m, and rad for the heading).
const CLEARANCE_FD: f64 = 1e-4;
/// The forward-difference step of a control, as a share of its range.
const CONTROL_FD: f64 = 1e-6;
/// The forward-difference step of a state's number, as a share of its size (at least 1).
const STATE_FD: f64 = 1e-7;
/// The band inside a state bound in which a state is pushed back, as a share of its range.
const STATE_BAND: f64 = 0.02;
/// The weight of a state-bound row (per unit of the bounded number).
const STATE_WEIGHT: f64 = 2.0;

/// How an attempt's first guess is made from the plan (see the module's doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Guess {
    /// The controls resampled into fewer steps.
    Resample,
    /// The steps nearest holding still left out.
    DropStill,
}

/// What one damped step of the tightening did.
enum Step {
    /// It lowered the merit and was taken.
    Improved,
    /// No damping lowered the merit.
    NoGain,
    /// The attempt's steps ran out.
    OverBudget,
}

/// What a row of the residual beyond the goal's measures.
#[derive(Debug, Clone, Copy)]
enum RowKind {
    /// The state's clearance, with its gradient at the state's pose (x, y, θ).
    Clearance([f64; 3]),
    /// The state's number `dim` against its upper (`true`) or lower bound.
    Bound { dim: usize, upper: bool },
}

/// One row of the residual beyond the goal's: a state near an obstacle or a state bound.
#[derive(Debug, Clone, Copy)]
struct Row {
    /// The state's index in the trajectory.
    k: usize,
    kind: RowKind,
    /// The row's residual.
    value: f64,
}

/// Levenberg–Marquardt over every control of a plan (see the module's doc). Keep one per run:
/// its buffers are reused.
pub(crate) struct Tightener {
    params: TightenParams,
    propagator: Box<dyn Propagator>,
    /// The system's state bounds with their bands: `(index, lo + band, hi − band)`.
    state_edges: Vec<(usize, f64, f64)>,
    x: Vec<f64>,
    /// The attempt's first guess, kept for a guarded second run.
    first: Vec<f64>,
    trial: Vec<f64>,
    plan: Plan,
    traj: Trajectory,
    fd: Trajectory,
    poses: Vec<Pose2>,
    /// The clearance hinge of each state of the current trajectory (from [`Tightener::merit`]).
    hinges: Vec<f64>,
    goal_r: Vec<f64>,
    goal_fd: Vec<f64>,
    rows: Vec<Row>,
    /// The current attempt's target: a state to reach (a window's end), or the problem's goal.
    target: Option<GoalPose>,
    r: Vec<f64>,
    jac: Vec<f64>,
    /// Every step's `[A_j | B_j]` ([`Tightener::step_sensitivities`]).
    sens: Vec<f64>,
    /// Each row's derivative by the state it is measured at, and its costate in the sweep.
    covectors: Vec<f64>,
    costates: Vec<f64>,
    /// The state each row is measured at.
    row_state: Vec<usize>,
    /// A state and a control to difference, the step's undisturbed result, and a costate.
    probe: Vec<f64>,
    probe_u: Vec<f64>,
    base: Vec<f64>,
    scratch: Vec<f64>,
    order: Vec<(f64, usize)>,
    dropped: Vec<bool>,
    steps_used: u64,
    /// Whether the current trajectory passes the problem's exact check: once it does, no step
    /// that fails it is taken.
    valid: bool,
    /// Whether the current run is guarded ([`Tightener::optimise`]).
    guard: bool,
    /// Guarded second runs tried, and those that succeeded ([`Tightener::retry_pays`]).
    retries: u32,
    retries_won: u32,
    /// Propagation steps of every attempt.
    pub total_steps: u64,
}

impl Tightener {
    pub(crate) fn new(problem: &Problem, params: TightenParams) -> Self {
        let state_edges = problem
            .system
            .state_bounds()
            .into_iter()
            .map(|(i, lo, hi)| {
                let band = STATE_BAND * (hi - lo);
                (i, lo + band, hi - band)
            })
            .collect();
        Tightener {
            params,
            propagator: problem.system.propagator(),
            state_edges,
            x: Vec::new(),
            first: Vec::new(),
            trial: Vec::new(),
            plan: Plan::new(problem.system.control_bounds().dim()),
            traj: Trajectory::default(),
            fd: Trajectory::default(),
            poses: Vec::new(),
            hinges: Vec::new(),
            goal_r: Vec::new(),
            goal_fd: Vec::new(),
            rows: Vec::new(),
            target: None,
            r: Vec::new(),
            jac: Vec::new(),
            sens: Vec::new(),
            covectors: Vec::new(),
            costates: Vec::new(),
            row_state: Vec::new(),
            probe: Vec::new(),
            probe_u: Vec::new(),
            base: Vec::new(),
            scratch: Vec::new(),
            order: Vec::new(),
            dropped: Vec::new(),
            steps_used: 0,
            valid: false,
            guard: false,
            retries: 0,
            retries_won: 0,
            total_steps: 0,
        }
    }

    /// The first cut for a plan of `steps` steps (0: the plan is too short to tighten).
    pub(crate) fn first_cut(&self, steps: usize) -> usize {
        usize::from(self.params.enabled && steps >= 4)
    }

    /// The cut after a success at `cut` for a plan of `steps` steps.
    pub(crate) fn next_cut(&self, cut: usize, steps: usize) -> usize {
        let most = ((steps as f64 * self.params.max_cut) as usize).clamp(1, steps / 2);
        (2 * cut).min(most)
    }

    /// Tries the plan `controls` (one control per step) in `cut` fewer steps from `start`,
    /// from the first guess `guess`; returns the tightened controls (in `out`) when their
    /// trajectory is valid by the problem's exact check and ends at `target` (a window's end
    /// state, to its tolerance), or with `None` in the problem's goal (its pose goal, when it
    /// has one).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn attempt(
        &mut self,
        problem: &Problem,
        start: &[f64],
        controls: &[f64],
        cut: usize,
        guess: Guess,
        target: Option<&GoalPose>,
        out: &mut Vec<f64>,
    ) -> bool {
        match target.or(problem.pose_goal.as_ref()) {
            Some(t) => match &mut self.target {
                Some(mine) => mine.clone_from(t),
                None => self.target = Some(t.clone()),
            },
            None => self.target = None,
        }
        let sys = &*problem.system;
        let m = sys.control_bounds().dim();
        let total = controls.len() / m;
        if cut == 0 || cut >= total {
            return false;
        }
        let steps = total - cut;
        self.steps_used = 0;
        self.x.clear();
        match guess {
            Guess::Resample => {
                for s in 0..steps {
                    let k = (((s as f64 + 0.5) * total as f64 / steps as f64) as usize).min(total - 1);
                    self.x.extend_from_slice(&controls[k * m..(k + 1) * m]);
                }
            }
            Guess::DropStill => {
                let b = sys.control_bounds();
                let still = crate::finish::still_control(sys);
                self.order.clear();
                for k in 0..total {
                    let u = &controls[k * m..(k + 1) * m];
                    let d: f64 = (0..m).map(|i| ((u[i] - still[i]) / (b.hi()[i] - b.lo()[i]).max(1e-12)).powi(2)).sum();
                    // the golden ratio's multiples mod 1: ties spread along the plan
                    let spread = (k as f64 * 0.618_033_988_749_895).fract();
                    self.order.push((d.sqrt() + 1e-9 * spread, k));
                }
                self.order.sort_by(|a, b| a.0.total_cmp(&b.0));
                self.dropped.clear();
                self.dropped.resize(total, false);
                for &(_, k) in &self.order[..cut] {
                    self.dropped[k] = true;
                }
                for k in (0..total).filter(|&k| !self.dropped[k]) {
                    self.x.extend_from_slice(&controls[k * m..(k + 1) * m]);
                }
            }
        }
        self.first.clone_from(&self.x);
        let mut found = self.optimise(problem, start, steps, false);
        if !found
            && cut == 1
            && !self.valid
            && self.end_in_goal(problem)
            && self.retry_pays()
            && !self.over_budget(steps)
        {
            // it reached the goal through an obstacle, at the last cut before the tightening
            // ends: again from the same guess, never leaving the valid set
            std::mem::swap(&mut self.x, &mut self.first);
            found = self.optimise(problem, start, steps, true);
            self.retries += 1;
            self.retries_won += u32::from(found);
        }
        if found {
            out.clear();
            out.extend_from_slice(&self.x);
        }
        found
    }

    fn over_budget(&self, steps: usize) -> bool {
        self.steps_used + steps as u64 > self.params.max_steps_per_attempt
    }

    fn propagate(&mut self, problem: &Problem, start: &[f64], fd: bool, steps: usize) -> bool {
        if self.over_budget(steps) {
            return false;
        }
        self.steps_used += steps as u64;
        self.total_steps += steps as u64;
        let m = problem.system.control_bounds().dim();
        let vars = if fd { &self.trial } else { &self.x };
        self.plan.clear();
        for c in vars.chunks_exact(m) {
            self.plan.push(c, 1);
        }
        let traj = if fd { &mut self.fd } else { &mut self.traj };
        self.propagator.propagate(start, &self.plan, traj).is_ok()
    }

    /// The goal's residual at a state: the target's terms (a pose to a tolerance), or for a
    /// region the way out of a disc a little inside it.
    fn goal_residual(problem: &Problem, target: Option<&GoalPose>, state: &[f64], out: &mut Vec<f64>) {
        let sys = &*problem.system;
        match target {
            Some(g) => g.residual(sys, state, out),
            None => {
                let p = sys.pose(state);
                let g = &problem.goal;
                let (dx, dy) = (p.x - g.x, p.y - g.y);
                let d = dx.hypot(dy);
                let inner = 0.9 * g.radius_m;
                let f = if d > inner { 1.0 - inner / d } else { 0.0 };
                out.clear();
                out.extend([f * dx, f * dy]);
            }
        }
    }

    fn goal_met(problem: &Problem, target: Option<&GoalPose>, state: &[f64]) -> bool {
        let sys = &*problem.system;
        match target {
            // aimed a tenth inside the tolerance (3 mm of dynobench's 3 cm, far above any
            // checker's rounding): at half of it, the last steps of a plan's tightening failed
            // where the goal pose allowed them (parallel parks, docs/results.md)
            Some(g) => g.distance(sys, state) <= GOAL_AIM * g.tolerance,
            None => problem.goal.contains(&sys.pose(state)),
        }
    }

    /// The squared hinges of a state's bounded numbers.
    fn state_hinges(edges: &[(usize, f64, f64)], state: &[f64]) -> f64 {
        edges
            .iter()
            .map(|&(i, lo, hi)| {
                let h = (state[i] - hi).max(lo - state[i]).max(0.0);
                (STATE_WEIGHT * h).powi(2)
            })
            .sum()
    }

    /// The merit of the current trajectory (`fd`: the trial's): the goal residual's squared
    /// norm plus the squared hinges of every state; the goal residual is left in `goal_r` (the
    /// trial's in `goal_fd`), the current trajectory's poses in `poses` and its states' hinges
    /// in `hinges`. `None` when the world does not measure clearance.
    fn merit(&mut self, problem: &Problem, fd: bool) -> Option<f64> {
        let sys = &*problem.system;
        let band = self.params.clearance_m;
        let (traj, goal) = if fd { (&self.fd, &mut self.goal_fd) } else { (&self.traj, &mut self.goal_r) };
        Self::goal_residual(problem, self.target.as_ref(), traj.last().expect("recorded"), goal);
        let mut total: f64 = goal.iter().map(|v| v * v).sum();
        if !fd {
            self.poses.clear();
            self.hinges.clear();
            self.hinges.push(0.0);
        }
        for s in traj.states().skip(1) {
            let h = hinge(problem, band, &sys.pose(s))?;
            total += (CLEARANCE_WEIGHT * h).powi(2) + Self::state_hinges(&self.state_edges, s);
            if !fd {
                self.hinges.push(h);
            }
        }
        if !fd {
            self.poses.extend(self.traj.states().map(|s| sys.pose(s)));
        }
        Some(total)
    }

    /// The rows beyond the goal's at the current trajectory (its hinges from
    /// [`Tightener::merit`]): every state within the clearance band or a state bound's band.
    fn collect_rows(&mut self, problem: &Problem) {
        let band = self.params.clearance_m;
        self.rows.clear();
        for k in 1..self.poses.len() {
            let (p, h) = (self.poses[k], self.hinges[k]);
            if h > 0.0 {
                let mut grad = [0.0; 3];
                for (a, g) in grad.iter_mut().enumerate() {
                    let mut q = p;
                    match a {
                        0 => q.x += CLEARANCE_FD,
                        1 => q.y += CLEARANCE_FD,
                        _ => q.theta += CLEARANCE_FD,
                    }
                    let hq = hinge(problem, band, &q).unwrap_or(h);
                    *g = (hq - h) / CLEARANCE_FD;
                }
                self.rows.push(Row { k, kind: RowKind::Clearance(grad), value: CLEARANCE_WEIGHT * h });
            }
            let state = self.traj.state(k);
            for &(dim, lo, hi) in &self.state_edges {
                let v = state[dim];
                if v > hi {
                    self.rows.push(Row {
                        k,
                        kind: RowKind::Bound { dim, upper: true },
                        value: STATE_WEIGHT * (v - hi),
                    });
                } else if v < lo {
                    self.rows.push(Row {
                        k,
                        kind: RowKind::Bound { dim, upper: false },
                        value: STATE_WEIGHT * (lo - v),
                    });
                }
            }
        }
    }

    /// Whether a guarded second run is worth its rollouts: the first two of a run are tried,
    /// later ones while at least one in four has succeeded. It costs a whole attempt, and tried
    /// after every such failure, on long plans where it seldom won, it took the allowance the
    /// shortcuts would have had (docs/results.md).
    fn retry_pays(&self) -> bool {
        self.retries < 2 || self.retries_won * 4 >= self.retries
    }

    /// Whether the current trajectory ends in the attempt's goal.
    fn end_in_goal(&self, problem: &Problem) -> bool {
        self.traj.last().is_some_and(|end| Self::goal_met(problem, self.target.as_ref(), end))
    }

    /// Levenberg–Marquardt from the guess in `x`; with `guard`, a step that would make a valid
    /// trajectory invalid is not taken. Leaves `valid` false only when it ended with a
    /// trajectory that fails the problem's check.
    fn optimise(&mut self, problem: &Problem, start: &[f64], steps: usize, guard: bool) -> bool {
        let sys = &*problem.system;
        self.valid = true;
        self.guard = guard;
        if !self.propagate(problem, start, false, steps) {
            return false;
        }
        let Some(mut merit) = self.merit(problem, false) else { return false };
        if guard {
            self.valid = problem.validity.first_invalid(sys, &self.traj).is_none();
        }
        let mut lambda = 1e-3;
        for _ in 0..self.params.iterations {
            let end = self.traj.last().expect("recorded");
            if Self::goal_met(problem, self.target.as_ref(), end)
                && (if guard { self.valid } else { problem.validity.first_invalid(sys, &self.traj).is_none() })
            {
                return true;
            }
            let Some(nr) = self.jacobian(problem, steps) else { return false };
            self.hold_bounded_controls(sys.control_bounds(), nr);
            match self.damped_step(problem, start, steps, nr, &mut lambda, &mut merit) {
                Step::Improved => {}
                Step::NoGain => break,
                Step::OverBudget => return false,
            }
        }
        if !guard {
            // guarded, every step taken kept `valid` up to date
            self.valid = problem.validity.first_invalid(sys, &self.traj).is_none();
        }
        self.valid && self.end_in_goal(problem)
    }

    /// The residual (the goal's, then the hinge rows') into `r` and its Jacobian into `jac`; the
    /// number of rows, or `None` when the attempt's steps ran out.
    ///
    /// The Jacobian is by the chain rule over single steps, not by one rollout per control:
    /// each step's sensitivities to its state and control ([`Tightener::step_sensitivities`],
    /// forward differences of one step each) are carried back from every row's state
    /// (an adjoint sweep), so a Jacobian costs (state dimension + control dimension + 1)
    /// propagation steps per step of the plan instead of one whole rollout per control: for a
    /// 1 500-step first-order plan, 9 000 steps instead of 4.5 million. A row's dependence on
    /// its own state (the goal's residual, the pose's clearance, a bounded number) is by forward
    /// differences too, so nothing of the system but propagation is needed.
    fn jacobian(&mut self, problem: &Problem, steps: usize) -> Option<usize> {
        let sys = &*problem.system;
        let (m, n, nx) = (sys.control_bounds().dim(), self.x.len(), sys.state_dim());
        if !self.step_sensitivities(problem, steps) {
            return None;
        }
        self.collect_rows(problem);
        let ng = self.goal_r.len();
        let nr = ng + self.rows.len();
        self.r.clear();
        self.r.extend_from_slice(&self.goal_r);
        self.r.extend(self.rows.iter().map(|row| row.value));
        // each row's covector: its value's derivative by the state it is measured at
        self.covectors.clear();
        self.covectors.resize(nr * nx, 0.0);
        self.row_state.clear();
        self.row_state.extend(std::iter::repeat_n(steps, ng));
        self.row_state.extend(self.rows.iter().map(|row| row.k));
        let end = self.traj.state(steps);
        self.probe.clear();
        self.probe.extend_from_slice(end);
        for (t, &v) in end.iter().enumerate() {
            let h = STATE_FD * v.abs().max(1.0);
            self.probe[t] = v + h;
            Self::goal_residual(problem, self.target.as_ref(), &self.probe, &mut self.goal_fd);
            self.probe[t] = v;
            for i in 0..ng {
                self.covectors[i * nx + t] = (self.goal_fd[i] - self.goal_r[i]) / h;
            }
        }
        for (row, r) in self.rows.iter().enumerate() {
            let c = &mut self.covectors[(ng + row) * nx..(ng + row + 1) * nx];
            match r.kind {
                RowKind::Clearance(grad) => {
                    let state = self.traj.state(r.k);
                    let p = self.poses[r.k];
                    self.probe.clear();
                    self.probe.extend_from_slice(state);
                    for (t, ct) in c.iter_mut().enumerate() {
                        let h = STATE_FD * state[t].abs().max(1.0);
                        self.probe[t] = state[t] + h;
                        let q = sys.pose(&self.probe);
                        self.probe[t] = state[t];
                        let dp = [(q.x - p.x) / h, (q.y - p.y) / h, wrap_angle(q.theta - p.theta) / h];
                        *ct = CLEARANCE_WEIGHT * grad.iter().zip(dp).map(|(g, d)| g * d).sum::<f64>();
                    }
                }
                RowKind::Bound { dim, upper } => c[dim] = if upper { STATE_WEIGHT } else { -STATE_WEIGHT },
            }
        }
        // the adjoint sweep, from the plan's end back: a row measured at state k joins at step
        // k − 1 with its covector as its costate λ; each live row's λ
        // gives its control columns λ·B_j, then becomes λ·A_j
        self.jac.clear();
        self.jac.resize(nr * n, 0.0);
        self.costates.clone_from(&self.covectors);
        let w = nx + m;
        self.scratch.resize(nx, 0.0);
        for j in (0..steps).rev() {
            let s = &self.sens[j * nx * w..(j + 1) * nx * w];
            for a in (0..nr).filter(|&a| self.row_state[a] > j) {
                let lam = &mut self.costates[a * nx..(a + 1) * nx];
                for i in 0..m {
                    self.jac[a * n + j * m + i] = (0..nx).map(|r| lam[r] * s[r * w + nx + i]).sum();
                }
                for t in 0..nx {
                    self.scratch[t] = (0..nx).map(|r| lam[r] * s[r * w + t]).sum();
                }
                lam.copy_from_slice(&self.scratch);
            }
        }
        Some(nr)
    }

    /// Every step's sensitivities at the current trajectory, into `sens`: for step `j`, the
    /// state after it differentiated by the state before it and by its control, `[A_j | B_j]`
    /// (row-major, state dimension × (state + control dimension)), by forward differences of
    /// one step from the recorded state (stepping inward from a control bound, the other way
    /// when the step is refused; a column that neither way gives is left 0). A heading's
    /// difference is taken the short way round. False when the attempt's steps ran out.
    fn step_sensitivities(&mut self, problem: &Problem, steps: usize) -> bool {
        let sys = &*problem.system;
        let bounds = sys.control_bounds();
        let (m, nx) = (bounds.dim(), sys.state_dim());
        let w = nx + m;
        self.sens.clear();
        self.sens.resize(steps * nx * w, 0.0);
        for j in 0..steps {
            if self.over_budget(w + 1) {
                return false;
            }
            self.steps_used += (w + 1) as u64;
            self.total_steps += (w + 1) as u64;
            self.probe.clear();
            self.probe.extend_from_slice(self.traj.state(j));
            self.probe_u.clear();
            self.probe_u.extend_from_slice(&self.x[j * m..(j + 1) * m]);
            if !one_step(&mut *self.propagator, &mut self.plan, &mut self.fd, &self.probe, &self.probe_u) {
                continue;
            }
            self.base.clear();
            self.base.extend_from_slice(self.fd.last().expect("recorded"));
            for t in 0..w {
                let (v, h0, range) = if t < nx {
                    (self.probe[t], STATE_FD * self.probe[t].abs().max(1.0), None)
                } else {
                    let (lo, hi) = (bounds.lo()[t - nx], bounds.hi()[t - nx]);
                    (self.probe_u[t - nx], CONTROL_FD * (hi - lo).max(1e-9), Some((lo, hi)))
                };
                let mut h = match range {
                    Some((_, hi)) if v + h0 > hi => -h0,
                    _ => h0,
                };
                let mut ok = false;
                for _ in 0..2 {
                    if t < nx {
                        self.probe[t] = v + h;
                    } else {
                        self.probe_u[t - nx] = v + h;
                    }
                    ok = one_step(&mut *self.propagator, &mut self.plan, &mut self.fd, &self.probe, &self.probe_u);
                    if ok || range.is_some_and(|(lo, hi)| !(lo..=hi).contains(&(v - h))) {
                        break;
                    }
                    h = -h;
                }
                if t < nx {
                    self.probe[t] = v;
                } else {
                    self.probe_u[t - nx] = v;
                }
                if !ok {
                    continue;
                }
                let y = self.fd.last().expect("recorded");
                let s = &mut self.sens[j * nx * w..(j + 1) * nx * w];
                for r in 0..nx {
                    let mut d = y[r] - self.base[r];
                    if d.abs() > std::f64::consts::PI {
                        d = wrap_angle(d);
                    }
                    s[r * w + t] = d / h;
                }
            }
        }
        true
    }

    /// The controls held: at a bound, with the gradient's descent (−Jᵀr) pushing out of it;
    /// their columns are dropped, so δ = J_Fᵀ y leaves them where they are.
    fn hold_bounded_controls(&mut self, bounds: &tread_core::Bounds, nr: usize) {
        let (m, n) = (bounds.dim(), self.x.len());
        for k in 0..n {
            let (lo, hi) = (bounds.lo()[k % m], bounds.hi()[k % m]);
            let g: f64 = (0..nr).map(|a| self.jac[a * n + k] * self.r[a]).sum();
            if (self.x[k] >= hi && g < 0.0) || (self.x[k] <= lo && g > 0.0) {
                for a in 0..nr {
                    self.jac[a * n + k] = 0.0;
                }
            }
        }
    }

    /// One damped step: (J_F J_Fᵀ + λI) y = r in the residual's space (fewer rows than
    /// controls), the Gram matrix once and a Cholesky per damping, taken when it lowers the
    /// merit (and, guarded, from a valid trajectory keeps it valid) (λ falls), else λ grows,
    /// up to 8 tries.
    fn damped_step(
        &mut self,
        problem: &Problem,
        start: &[f64],
        steps: usize,
        nr: usize,
        lambda: &mut f64,
        merit: &mut f64,
    ) -> Step {
        let sys = &*problem.system;
        let bounds = sys.control_bounds();
        let (m, n) = (bounds.dim(), self.x.len());
        let gram = self.gram(nr, n);
        let rhs = nalgebra::DVector::from_column_slice(&self.r);
        for _ in 0..8 {
            let mut a = gram.clone();
            for i in 0..nr {
                a[(i, i)] += *lambda;
            }
            let Some(y) = a.cholesky().map(|c| c.solve(&rhs)) else {
                *lambda *= 10.0;
                continue;
            };
            self.trial.clone_from(&self.x);
            for k in 0..n {
                let d: f64 = (0..nr).map(|a| self.jac[a * n + k] * y[a]).sum();
                let (lo, hi) = (bounds.lo()[k % m], bounds.hi()[k % m]);
                self.trial[k] = (self.x[k] - d).clamp(lo, hi);
            }
            if self.propagate(problem, start, true, steps) {
                // guarded, a valid trajectory stays valid: the clearance rows weigh little
                // against the goal's (CLEARANCE_WEIGHT), and a pose inside an obstacle has no
                // clearance gradient, so an unguarded step may cut a corner through an
                // obstacle and stay there
                let trial_valid = self.guard.then(|| problem.validity.first_invalid(sys, &self.fd).is_none());
                if let Some(mt) = self.merit(problem, true).filter(|_| trial_valid != Some(false) || !self.valid) {
                    if mt < *merit {
                        self.valid = trial_valid.unwrap_or(self.valid);
                        std::mem::swap(&mut self.x, &mut self.trial);
                        std::mem::swap(&mut self.traj, &mut self.fd);
                        *merit = self.merit(problem, false).unwrap_or(mt);
                        *lambda = (*lambda * 0.3).max(1e-9);
                        return Step::Improved;
                    }
                }
            } else if self.over_budget(steps) {
                return Step::OverBudget;
            }
            *lambda *= 10.0;
        }
        Step::NoGain
    }

    /// `J Jᵀ` of the Jacobian's `nr` rows of `n` columns, by nalgebra's matrix product (blocked
    /// and vectorised, which dot products row by row are not: long plans have hundreds of rows).
    fn gram(&self, nr: usize, n: usize) -> nalgebra::DMatrix<f64> {
        let jt = nalgebra::DMatrixView::from_slice(&self.jac[..nr * n], n, nr);
        jt.transpose() * jt
    }
}

/// The clearance hinge of one pose: how far inside the band of `band` metres it is (0 outside);
/// `None` when the world does not measure clearance.
fn hinge(problem: &Problem, band: f64, pose: &Pose2) -> Option<f64> {
    problem.validity.spare_clearance(pose, band).map(|c| (band - c).max(0.0))
}

/// One step of `control` from `state` into `out`; false when the propagator refuses it.
fn one_step(
    propagator: &mut dyn Propagator,
    plan: &mut Plan,
    out: &mut Trajectory,
    state: &[f64],
    control: &[f64],
) -> bool {
    plan.clear();
    plan.push(control, 1);
    propagator.propagate(state, plan, out).is_ok()
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use tread_core::{Plan, Pose2, Trajectory, Validity};
    use tread_systems::builtin;
    use tread_world::{CollisionChecker, OccupancyGrid};

    use super::*;
    use crate::GoalRegion;

    /// A 6 m × 4 m field with a 0.5 m × 2 m wall in its middle (0.05 m cells); the start 1 m
    /// before the wall's top, heading along it at the height where the footprint clears the
    /// wall by 2 cm, and the goal disc beyond where the test plans end (so the goal rows count).
    fn problem(robot: &str) -> Problem {
        let r = builtin::robot(robot).unwrap().unwrap();
        let mut g = OccupancyGrid::free(120, 80, 0.05);
        for iy in 0..40 {
            for ix in 55..65 {
                g.set_blocked(ix, iy, true);
            }
        }
        let validity: Arc<dyn Validity> = Arc::new(CollisionChecker::new(g, r.system.footprint()));
        let y = (0..400)
            .map(|i| 2.0 + 0.0025 * f64::from(i))
            .find(|&y| validity.spare_clearance(&Pose2::new(3.0, y, 0.0), 1.0).is_some_and(|c| c >= 0.02))
            .expect("a height that clears the wall");
        Problem::new(
            r.system.clone(),
            validity,
            Pose2::new(2.0, y, 0.0),
            GoalRegion::new(5.7, y + 0.9, r.goal_radius_m),
            [0.0, 0.0, 6.0, 4.0],
        )
    }

    /// The value of every row of `t`'s Jacobian at a trajectory, measured afresh: the goal's
    /// residual, then each row's own quantity (the clearance's hinge at the state's pose, or the
    /// bounded number's excess), in the rows' order.
    fn row_values(t: &Tightener, p: &Problem, traj: &Trajectory, out: &mut Vec<f64>) {
        Tightener::goal_residual(p, None, traj.last().unwrap(), out);
        for row in &t.rows {
            let s = traj.state(row.k);
            out.push(match row.kind {
                RowKind::Clearance(_) => CLEARANCE_WEIGHT * hinge(p, t.params.clearance_m, &p.system.pose(s)).unwrap(),
                RowKind::Bound { dim, upper } => {
                    let (_, lo, hi) = *t.state_edges.iter().find(|e| e.0 == dim).unwrap();
                    STATE_WEIGHT * if upper { s[dim] - hi } else { lo - s[dim] }
                }
            });
        }
    }

    /// The adjoint sweep's Jacobian against whole rollouts: each control moved by a small step
    /// and the plan propagated again from the start, every row measured afresh at the new
    /// trajectory (no linearisation of the clearance, no step sensitivities). Both unicycles,
    /// a plan that brushes past the wall's top (clearance rows) and, for the second order, runs
    /// near its speed bound (bound rows).
    #[test]
    fn the_adjoint_jacobian_matches_rollout_differences() {
        for robot in ["unicycle1_v0", "unicycle2_v0"] {
            let p = problem(robot);
            let sys = &*p.system;
            let m = sys.control_bounds().dim();
            let mut t = Tightener::new(&p, TightenParams::default());
            // along the wall's top, weaving a little (and, for the second order, speeding up
            // to near its speed bound, then coasting)
            let mut plan = Plan::new(m);
            if robot == "unicycle1_v0" {
                plan.push(&[0.5, 0.02], 20);
                plan.push(&[0.5, -0.03], 20);
                plan.push(&[0.5, 0.01], 20);
            } else {
                plan.push(&[0.25, 0.01], 19);
                plan.push(&[0.05, -0.01], 2);
                plan.push(&[0.0, -0.005], 20);
                plan.push(&[-0.05, 0.01], 20);
            }
            t.x.clear();
            plan.push_step_controls(0..u64::MAX, &mut t.x);
            let steps = t.x.len() / m;
            let start = p.start.clone();
            assert!(t.propagate(&p, &start, false, steps), "{robot}: the plan propagates");
            t.merit(&p, false).unwrap();
            let nr = t.jacobian(&p, steps).unwrap();
            let ng = t.goal_r.len();
            let clearance = t.rows.iter().filter(|r| matches!(r.kind, RowKind::Clearance(_))).count();
            let bound = t.rows.len() - clearance;
            assert!(clearance > 0, "{robot}: no state within the clearance band");
            assert!(robot == "unicycle1_v0" || bound > 0, "{robot}: no state near the speed bound");
            let n = t.x.len();
            let (mut base, mut moved) = (Vec::new(), Vec::new());
            row_values(&t, &p, &t.traj, &mut base);
            assert_eq!(base.len(), nr);
            for (a, (b, r)) in base.iter().zip(&t.r).enumerate() {
                assert!((b - r).abs() <= 1e-12, "{robot}: row {a} measured {b}, the tightener's {r}");
            }
            let mut worst = 0.0f64;
            let mut scale = 0.0f64;
            let mut prop = sys.propagator();
            let mut traj = Trajectory::default();
            for j in 0..n {
                let hi = sys.control_bounds().hi()[j % m];
                let h = if t.x[j] + 1e-6 > hi { -1e-6 } else { 1e-6 };
                let mut x = t.x.clone();
                x[j] += h;
                let mut pl = Plan::new(m);
                for c in x.chunks_exact(m) {
                    pl.push(c, 1);
                }
                prop.propagate(&start, &pl, &mut traj).unwrap();
                row_values(&t, &p, &traj, &mut moved);
                for a in 0..nr {
                    let fd = (moved[a] - base[a]) / h;
                    worst = worst.max((fd - t.jac[a * n + j]).abs());
                    scale = scale.max(fd.abs());
                }
            }
            assert!(scale > 0.1, "{robot}: a Jacobian of {scale} at most");
            assert!(
                worst <= 1e-4 * scale,
                "{robot}: off by {worst} (largest entry {scale}; {ng} goal rows, {clearance} clearance, {bound} bound)"
            );
        }
    }
}
