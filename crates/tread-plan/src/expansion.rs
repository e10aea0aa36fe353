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

/// Where a controller driving along a [`Track`] aims ([`Expansion::drive_along`]), in units of
/// its own reach (its longest training distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackAim {
    /// How far ahead along the track the carrot is (> 0; more than 4 is taken as 4): the corners
    /// are cut by about this much.
    pub lookahead: f64,
    /// The least distance of the goal the controller is given: a carrot nearer than this is
    /// pushed out along its bearing to it (at most 1; 0: the carrot itself). A controller
    /// trained to stop at its goal slows down for a near one; a goal pushed out keeps it at
    /// speed while the near carrot keeps it close to the track.
    pub reach: f64,
}

impl TrackAim {
    /// The carrot `lookahead` ahead, given to the controller as it is.
    pub fn carrot(lookahead: f64) -> Self {
        TrackAim { lookahead, reach: 0.0 }
    }
}

/// A path for a goal-reaching controller to follow ([`Expansion::drive_along`]): a polyline of
/// workspace positions, and how far along it its follower has come.
///
/// The follower's local goal is a carrot: the point [`Track::carrot`]'s lookahead further along
/// the polyline than the point of it nearest the follower. Progress only moves forward, and the
/// nearest point is looked for only a little ahead of it, so a path that passes near itself
/// later is not skipped to. Keep one and reuse it: its buffers grow once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Track {
    points: Vec<[f64; 2]>,
    /// The arc length (m) at each point.
    along: Vec<f64>,
    /// The segment the follower was last nearest to (from `points[at]` to `points[at + 1]`).
    at: usize,
    /// How far along (m) the follower's nearest point was.
    s: f64,
}

impl Track {
    /// Empties it.
    pub fn clear(&mut self) {
        self.points.clear();
        self.along.clear();
        self.restart();
    }

    /// Appends a point (one at the last point's position, or not finite, is skipped).
    pub fn push(&mut self, p: [f64; 2]) {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return;
        }
        match self.points.last() {
            None => self.along.push(0.0),
            Some(q) => {
                let d = (p[0] - q[0]).hypot(p[1] - q[1]);
                if d <= 1e-12 {
                    return;
                }
                self.along.push(self.along.last().copied().unwrap_or(0.0) + d);
            }
        }
        self.points.push(p);
    }

    /// Its points.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points
    }

    /// Its length (m).
    pub fn length_m(&self) -> f64 {
        self.along.last().copied().unwrap_or(0.0)
    }

    /// The follower starts again from its first point.
    pub fn restart(&mut self) {
        self.at = 0;
        self.s = 0.0;
    }

    /// How far along (m) the follower has come: the arc length of the point nearest it at the
    /// last [`Track::carrot`].
    pub fn progress_m(&self) -> f64 {
        self.s
    }

    /// The follower's local goal from position `pos`: the point `lookahead_m` further along than
    /// the point of the track nearest `pos` (looked for from the follower's progress on, no
    /// further ahead than twice the lookahead), or the track's end. `None` for an empty track.
    pub fn carrot(&mut self, pos: [f64; 2], lookahead_m: f64) -> Option<[f64; 2]> {
        let n = self.points.len();
        if n == 0 {
            return None;
        }
        if n == 1 {
            return Some(self.points[0]);
        }
        let window = self.s + 2.0 * lookahead_m.max(0.0);
        let (mut best_d, mut best) = (f64::INFINITY, (self.at, self.s));
        let mut k = self.at;
        while k + 1 < n && self.along[k] <= window {
            let (a, b) = (self.points[k], self.points[k + 1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len2 = dx * dx + dy * dy;
            let t = (((pos[0] - a[0]) * dx + (pos[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
            let (cx, cy) = (a[0] + t * dx, a[1] + t * dy);
            let d = (pos[0] - cx).hypot(pos[1] - cy);
            let s = self.along[k] + t * (self.along[k + 1] - self.along[k]);
            if d < best_d && s >= self.s {
                (best_d, best) = (d, (k, s));
            }
            k += 1;
        }
        (self.at, self.s) = best;
        Some(self.point_at(self.s + lookahead_m.max(0.0)))
    }

    /// The point at arc length `s` (clamped to the track).
    pub fn point_at(&self, s: f64) -> [f64; 2] {
        let n = self.points.len();
        if n == 0 {
            return [f64::NAN; 2];
        }
        if s >= self.length_m() {
            return self.points[n - 1];
        }
        let k = self.along.partition_point(|&a| a <= s).clamp(1, n - 1) - 1;
        let (a, b) = (self.points[k], self.points[k + 1]);
        let t = ((s - self.along[k]) / (self.along[k + 1] - self.along[k])).clamp(0.0, 1.0);
        [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    }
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
    /// Drives from `state` along `track` with the expansion's goal-reaching controller for at
    /// most `max_steps` steps: its local goal at every decision is the track's carrot
    /// ([`Track::carrot`]) `aim.lookahead` × the controller's own reach ahead (its longest
    /// training distance), pushed out along its bearing to at least `aim.reach` × that reach
    /// ([`TrackAim`]), so it cuts the track's corners by about the lookahead and drives straight
    /// through its weaves. It checks the world as it goes (`out.checked`): it
    /// stops before the first invalid step, on entering the goal region (with a goal pose, on
    /// reaching the track's end), or at `max_steps`. Writes the plan and its propagation into
    /// `out`; returns whether it drove. The optimiser's pursuits re-drive a solution's rest this
    /// way ([`crate::Optimiser`]). The default, for expansions without a controller, does nothing
    /// and returns `false`.
    fn drive_along(
        &mut self,
        _ctx: &ExpansionContext<'_>,
        _state: &[f64],
        _track: &Track,
        _aim: TrackAim,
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

    fn drive_along(
        &mut self,
        ctx: &ExpansionContext<'_>,
        state: &[f64],
        track: &Track,
        aim: TrackAim,
        max_steps: u32,
        out: &mut Proposal,
    ) -> bool {
        (**self).drive_along(ctx, state, track, aim, max_steps, out)
    }
}

#[cfg(test)]
mod tests {
    use super::Track;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).hypot(a[1] - b[1]) < 1e-9
    }

    #[test]
    fn a_carrot_is_the_lookahead_past_the_nearest_point() {
        let mut t = Track::default();
        for p in [[0.0, 0.0], [0.0, 0.0], [4.0, 0.0], [f64::NAN, 1.0], [4.0, 4.0]] {
            t.push(p);
        }
        // the repeated and the non-finite points are skipped
        assert_eq!(t.points().len(), 3);
        assert!((t.length_m() - 8.0).abs() < 1e-12);
        assert!(close(t.carrot([1.0, 0.5], 2.0).expect("points"), [3.0, 0.0]));
        assert!((t.progress_m() - 1.0).abs() < 1e-12);
        // round the corner, and at the end the end
        assert!(close(t.carrot([3.5, -0.2], 2.0).expect("points"), [4.0, 1.5]));
        assert!(close(t.carrot([4.2, 3.5], 2.0).expect("points"), [4.0, 4.0]));
        assert!(close(t.point_at(-1.0), [0.0, 0.0]) && close(t.point_at(99.0), [4.0, 4.0]));
        assert!(Track::default().carrot([0.0, 0.0], 1.0).is_none());
    }

    #[test]
    fn progress_never_goes_back_nor_jumps_to_where_the_track_passes_again() {
        // out 10 m and back 1 m beside itself
        let mut t = Track::default();
        for p in [[0.0, 0.0], [10.0, 0.0], [10.0, 1.0], [0.0, 1.0]] {
            t.push(p);
        }
        // near the start, closer to the way back (y = 1) than to the way out: the way out
        // is the one within reach of the progress
        let c = t.carrot([0.5, 0.9], 1.0).expect("points");
        assert!(close(c, [1.5, 0.0]), "{c:?}");
        t.carrot([5.0, 0.0], 1.0);
        // behind the progress: it stays where it was
        let c = t.carrot([2.0, 0.0], 1.0).expect("points");
        assert!(close(c, [6.0, 0.0]), "{c:?}");
        t.restart();
        assert_eq!(t.progress_m(), 0.0);
        t.clear();
        assert!(t.points().is_empty() && t.length_m() == 0.0);
    }
}
