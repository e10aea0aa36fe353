//! [`MedialAxisField`]: the paper's medial-axis local-goal field φ(p, p_G) among obstacles.

use std::collections::{BinaryHeap, VecDeque};

use serde::{Deserialize, Serialize};

use crate::edt::FeatureTransform;
use crate::error::WorldError;
use crate::grid::{GridFrame, OccupancyGrid};
use crate::heap::Entry;
use crate::los::traverse;

/// Tunables of [`MedialAxisField::new`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MedialAxisParams {
    /// Clearance a cell needs to be used at all, and that lines of sight keep (m). The robot's
    /// inscribed radius is a good value.
    pub clearance_m: f64,
    /// Two 4-neighbours whose nearest obstacles are more than this many cells apart put the
    /// medial axis between them.
    pub split_cells: f64,
    /// Longest line of sight considered for the attractive target (m).
    pub max_sight_m: f64,
    /// Range of the local goal's distance |U| (m).
    pub goal_distance_m: (f64, f64),
    /// A street is narrow where its medial axis is less than this many times `clearance_m` from
    /// the nearest obstacle (3: less than about three robot widths wide between the obstacle
    /// cells' centres); there a pursuit keeps to the axis ([`MedialAxisField::pursuit_goal`]).
    /// 0: never.
    pub narrow_clearances: f64,
    /// Half the robot's drive-through width (m): a passage must leave more than this on each
    /// side of its axis to be driven through. With `turn_radius_m`, it sets the gates
    /// ([`MedialAxisField::gate`]); 0 (the default): no gates.
    #[serde(default)]
    pub drive_half_width_m: f64,
    /// The radius the robot needs to turn in place (its footprint's bounding radius, m): a
    /// passage whose axis is closer than this to an obstacle is one it cannot turn in, so it
    /// must enter it aligned. 0 (the default): no gates.
    #[serde(default)]
    pub turn_radius_m: f64,
}

impl Default for MedialAxisParams {
    fn default() -> Self {
        MedialAxisParams {
            clearance_m: 0.3,
            split_cells: 2.0,
            max_sight_m: 20.0,
            goal_distance_m: (1.0, 5.0),
            narrow_clearances: 3.0,
            drive_half_width_m: 0.0,
            turn_radius_m: 0.0,
        }
    }
}

/// The informed local goal at a point: where the controller should head next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalGoal {
    /// Position (m).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// Heading of U (rad).
    pub theta: f64,
}

/// Medial-axis field among obstacles, computed once per (map, goal), queried in O(1).
///
/// For every usable cell p (clearance at least `clearance_m`):
/// - the **medial axis** (MA) is made of the cells whose 4-neighbours have far-apart nearest
///   obstacles (thinned to one side);
/// - **h\*** on the MA comes from Dijkstra from the goal over the MA graph. The goal connects to
///   the MA cells it sees, and MA cells connect to MA cells up to two cells away that they see;
/// - **U_att(p)** points to the visible MA point (or the goal) with the least h\*, and off the
///   MA h\*(p) = |p − target| + h\*(target);
/// - **U_rep(p)** points from p to the nearest MA cell, away from the closest obstacle;
/// - U = w·U_rep + (1 − w)·U_att with w = |U_rep| / (|U_rep| + |U_att|). The local goal is p plus
///   U scaled to reach the MA (|U_rep|, or |U_att| on the MA), clamped to `goal_distance_m`.
///
/// A local goal must be visible from p (with clearance) and have a lower h\* than p. If the blend
/// breaks that rule, its length is halved up to three times, and after that the local goal
/// falls back to the attractive target itself, which always keeps the rule. A cell that sees
/// no target at all (behind a corner, or deep in a wide open area) takes as its local goal the
/// neighbour with the least h\* (a Dijkstra outward from the cells that do have targets). So following φ from
/// any reachable cell arrives at the goal, with h\* falling at every step.
/// [`MedialAxisField::fallback_fraction`] reports how often the fallback was needed.
#[derive(Debug, Clone)]
pub struct MedialAxisField {
    frame: GridFrame,
    goal: (f64, f64),
    params: MedialAxisParams,
    ma: Vec<bool>,
    h: Vec<f64>,
    local: Vec<[f32; 3]>,
    /// Whether a medial cell lies in a narrow street (`narrow_clearances`).
    narrow: Vec<bool>,
    /// The medial path: for a medial cell the next medial cell toward the goal (or `GOAL`), for
    /// another cell its nearest medial cell; `NONE` where the goal is not reachable that way.
    axis: Vec<u32>,
    /// Where each medial cell stands on the axis: its offset from the cell's centre, in
    /// 1/`OFFSET_UNITS` of a cell (see `medial_axis`).
    offset: Vec<[i8; 2]>,
    /// For a medial cell where the robot cannot turn (its axis point closer than
    /// `turn_radius_m` to an obstacle): that clearance (m); ∞ elsewhere. Empty without gates.
    tight: Vec<f32>,
    fallback: usize,
    reachable: usize,
}

const GOAL: u32 = u32::MAX - 1;
/// Medial cells an axis goal's walk visits at most.
const AXIS_TRAIL: usize = 256;
/// How far along the medial path (in turn radii) [`MedialAxisField::gate`] looks for a passage.
pub const GATE_REACH_RADII: f64 = 4.0;
/// How much of a passage's axis (in turn radii) [`MedialAxisField::gate`] fits its line to.
pub const GATE_FIT_RADII: f64 = 6.0;
/// The spacing of the gates along a passage (in turn radii).
pub const GATE_STEP_RADII: f64 = 2.0;
/// A medial point's offset is stored in 1/`OFFSET_UNITS` of a cell (|offset| ≤ 0.49 cell).
const OFFSET_UNITS: f32 = 127.0 / MEDIAL_OFFSET_MAX;
const NONE: u32 = u32::MAX;

impl MedialAxisField {
    /// Bytes its per-cell arrays hold (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.ma.capacity()
            + self.h.capacity() * 8
            + self.local.capacity() * 12
            + self.narrow.capacity()
            + self.axis.capacity() * 4
            + self.offset.capacity() * 2
            + self.tight.capacity() * 4
    }

    /// Builds the field for `goal` on `grid`.
    ///
    /// # Errors
    /// [`WorldError::BadQuery`] if the goal is outside the map or has less than `clearance_m`.
    pub fn new(grid: &OccupancyGrid, goal: (f64, f64), params: MedialAxisParams) -> Result<Self, WorldError> {
        let ft = FeatureTransform::of_obstacles(grid);
        Self::with_clearance(grid, &ft, goal, params)
    }

    /// As [`MedialAxisField::new`], reusing a clearance field already computed for `grid`.
    ///
    /// # Errors
    /// As [`MedialAxisField::new`].
    pub fn with_clearance(
        grid: &OccupancyGrid,
        ft: &FeatureTransform,
        goal: (f64, f64),
        params: MedialAxisParams,
    ) -> Result<Self, WorldError> {
        let f = *grid.frame();
        let res = f.resolution_m;
        let n = f.len();
        let usable: Vec<bool> =
            (0..n).map(|i| !grid.cells()[i] && ft.distance_cells(i) * res >= params.clearance_m).collect();
        let bad_goal =
            |problem: &str| WorldError::BadQuery { which: "goal", x: goal.0, y: goal.1, problem: problem.to_owned() };
        let (gx, gy) = f.cell_of(goal.0, goal.1).ok_or_else(|| bad_goal("outside the map"))?;
        let goal_cell = f.index(gx, gy);
        if !usable[goal_cell] {
            return Err(bad_goal(&format!("less than {} m from an obstacle", params.clearance_m)));
        }
        // the axis of the free space, kept where the robot fits: in a passage only a little
        // wider than the robot the usable cells are one cell across, and an axis found among
        // them alone would have a gap there
        let free: Vec<bool> = grid.cells().iter().map(|b| !b).collect();
        let (mut ma, offsets) = medial_axis(&f, ft, &free, params.split_cells);
        for (m, u) in ma.iter_mut().zip(&usable) {
            *m &= *u;
        }
        let mut b = Build {
            f,
            goal,
            sight: params.max_sight_m,
            usable,
            ma,
            h_ma: vec![f64::INFINITY; n],
            parent: vec![NONE; n],
        };
        b.medial_costs((gx, gy));
        let (target, mut h) = b.targets(goal_cell);
        let via = b.waypoints(&target, &mut h);
        // nearest MA cell of every cell, for U_rep and the medial path
        let ma_ft = FeatureTransform::new(f, |x, y| b.ma[f.index(x, y)], false);
        let axis = b.axis(&ma_ft);
        let (local, fallback, reachable) = b.local_goals(&target, &via, &h, &ma_ft, params.goal_distance_m);
        let offset = offsets.iter().map(|o| o.map(|v| (v * OFFSET_UNITS).round().clamp(-127.0, 127.0) as i8)).collect();
        let narrow = (0..n)
            .map(|i| b.ma[i] && ft.distance_cells(i) * res < params.narrow_clearances * params.clearance_m)
            .collect();
        let mut field = MedialAxisField {
            frame: f,
            goal,
            params,
            ma: b.ma,
            h,
            local,
            narrow,
            axis,
            offset,
            tight: Vec::new(),
            fallback,
            reachable,
        };
        if params.turn_radius_m > 0.0 && params.drive_half_width_m > 0.0 {
            field.tight = (0..n)
                .map(|i| {
                    if !field.ma[i] {
                        return f32::INFINITY;
                    }
                    let c = field.axis_clearance(ft, i);
                    if c < params.turn_radius_m {
                        c as f32
                    } else {
                        f32::INFINITY
                    }
                })
                .collect();
        }
        Ok(field)
    }

    /// The grid's frame.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// The goal.
    pub fn goal(&self) -> (f64, f64) {
        self.goal
    }

    /// The parameters it was built with.
    pub fn params(&self) -> &MedialAxisParams {
        &self.params
    }

    /// Whether cell `i` is on the medial axis.
    pub fn is_medial(&self, i: usize) -> bool {
        self.ma[i]
    }

    /// h* of cell `i` in metres (∞ if unreachable).
    #[inline]
    pub fn h_cell(&self, i: usize) -> f64 {
        self.h[i]
    }

    /// h* at a point in metres (its cell's; ∞ outside or unreachable).
    #[inline]
    pub fn h(&self, x: f64, y: f64) -> f64 {
        self.frame.cell_of(x, y).map_or(f64::INFINITY, |(ix, iy)| self.h[self.frame.index(ix, iy)])
    }

    /// φ(p, p_G): the informed local goal at a point, or `None` where the goal is unreachable.
    #[inline]
    pub fn local_goal(&self, x: f64, y: f64) -> Option<LocalGoal> {
        let (ix, iy) = self.frame.cell_of(x, y)?;
        let l = self.local[self.frame.index(ix, iy)];
        (!l[0].is_nan()).then(|| LocalGoal { x: f64::from(l[0]), y: f64::from(l[1]), theta: f64::from(l[2]) })
    }

    /// Share of reachable cells whose blended U broke the rule and fell back to U_att's target.
    pub fn fallback_fraction(&self) -> f64 {
        self.fallback as f64 / self.reachable.max(1) as f64
    }

    /// A point of the medial path to the goal (the medial axis, each medial cell where it stands
    /// on the axis, then the goal) about `lookahead_m` from (x, y) and in sight of it: the first
    /// point of the path from the nearest medial cell that is at least `lookahead_m` away, or the
    /// farthest point before it in sight (with the field's clearance). This is the point a pure
    /// pursuit of the path steers to; unlike φ it lies on the axis, so a robot steered to it
    /// keeps to the middle of a narrow street. `None` where the path cannot be found or no
    /// point of it is in sight.
    pub fn axis_goal(&self, x: f64, y: f64, lookahead_m: f64) -> Option<(f64, f64)> {
        let f = &self.frame;
        let (ix, iy) = f.cell_of(x, y)?;
        let start = f.index(ix, iy);
        let mut p = self.nearest_medial(start);
        let mut trail = [NONE; AXIS_TRAIL];
        let mut n = 0;
        while p != NONE && n < AXIS_TRAIL {
            trail[n] = p;
            n += 1;
            let q = self.axis_point(p);
            if p == GOAL || (q.0 - x).hypot(q.1 - y) >= lookahead_m {
                break;
            }
            p = self.axis[p as usize];
        }
        let free = |cx: usize, cy: usize| (cx, cy) == (ix, iy) || self.h[f.index(cx, cy)].is_finite();
        // as φ's: in sight, and nearer the goal than (x, y) (the path from a medial cell beside
        // the goal can lead around an obstacle)
        let h0 = self.h[start];
        trail[..n]
            .iter()
            .rev()
            .filter(|&&t| t == GOAL || self.h[t as usize] < h0)
            .map(|&t| self.axis_point(t))
            .find(|&q| traverse(f, (x, y), q, free))
    }

    /// The goal a pursuit from (x, y) steers to (see [`tread_core::LocalGoals::pursuit_goal`]): in
    /// a narrow street ([`MedialAxisField::in_narrow_street`]) the axis goal at `lookahead_m`
    /// ([`MedialAxisField::axis_goal`]), elsewhere (or where there is no axis goal) φ followed
    /// until it is that far away. φ's goals in a street run parallel to its sides: a cell's local
    /// goal blends the way to the axis with the way along it, and the way along is long, so they
    /// come to the axis only slowly; and on a street an even number of cells wide the axis runs
    /// between two cells, so the medial cells φ aims at are half a cell to one side. In a wide
    /// street that costs nothing, and φ's goals cut corners the axis would go round.
    pub fn pursuit_goal(&self, x: f64, y: f64, lookahead_m: f64) -> Option<(f64, f64)> {
        if self.in_narrow_street(x, y) {
            if let Some(g) = self.axis_goal(x, y, lookahead_m) {
                return Some(g);
            }
        }
        tread_core::follow_local_goals(self, &tread_core::Pose2::new(x, y, 0.0), lookahead_m).map(|g| (g[0], g[1]))
    }

    /// Whether (x, y) is in a narrow street: its nearest medial cell is less than
    /// `narrow_clearances` times `clearance_m` from the nearest obstacle.
    pub fn in_narrow_street(&self, x: f64, y: f64) -> bool {
        self.frame
            .cell_of(x, y)
            .map(|(ix, iy)| self.nearest_medial(self.frame.index(ix, iy)))
            .is_some_and(|m| m != NONE && self.narrow[m as usize])
    }

    /// The medial cell a medial path from cell `i` starts at: `i` itself on the axis, else its
    /// nearest medial cell; `NONE` where no path to the goal starts there.
    fn nearest_medial(&self, i: usize) -> u32 {
        if self.ma[i] {
            if self.axis[i] == NONE {
                NONE
            } else {
                i as u32
            }
        } else {
            self.axis[i]
        }
    }

    /// The point of the medial path that `t` (a medial cell or `GOAL`) stands for.
    fn axis_point(&self, t: u32) -> (f64, f64) {
        if t == GOAL {
            return self.goal;
        }
        let i = t as usize;
        let (ix, iy) = self.frame.coords(i);
        let (cx, cy) = self.frame.center(ix, iy);
        let [ox, oy] = self.offset[i];
        let unit = self.frame.resolution_m / f64::from(OFFSET_UNITS);
        (cx + f64::from(ox) * unit, cy + f64::from(oy) * unit)
    }

    /// The clearance (m) of medial cell `i`'s axis point: its distance to the nearest obstacle
    /// cell's square.
    fn axis_clearance(&self, ft: &FeatureTransform, i: usize) -> f64 {
        let (sx, sy) = ft.site(i);
        if sx < 0 || sy < 0 {
            return f64::INFINITY;
        }
        let res = self.frame.resolution_m;
        let (px, py) = self.axis_point(i as u32);
        let (x0, y0) = (sx as f64 * res, sy as f64 * res);
        let dx = (x0 - px).max(px - (x0 + res)).max(0.0);
        let dy = (y0 - py).max(py - (y0 + res)).max(0.0);
        dx.hypot(dy)
    }

    /// The next gate from (x, y) on the way to the goal, where the medial path leads through a
    /// passage the robot cannot turn in (its axis closer than `turn_radius_m` R to an
    /// obstacle), at most [`GATE_REACH_RADII`] R along the path ahead. The passage's axis
    /// over the next [`GATE_FIT_RADII`] R is fitted by a line (its medial points, least
    /// squares); the gates stand on that line, heading along it: one at the passage's mouth
    /// (where it gets too narrow to turn, a little before the opening itself), then every
    /// [`GATE_STEP_RADII`] R, and one just past its end. The gate returned is the first more
    /// than a tenth of R ahead of (x, y) along the line; but a robot not aligned with the line
    /// (by more than four times the tolerance) that is at or past the mouth's gate, in the
    /// narrowing before the opening, gets a gate half an R behind it on the line, to back up
    /// to. Its tolerance is half of what the narrowest point of the passage leaves beside the
    /// robot (`drive_half_width_m` each side), and a passage that leaves nothing has no gate.
    /// `None` without gates, off the path, and where no such passage is near.
    pub fn gate(&self, x: f64, y: f64, heading: f64) -> Option<tread_core::Gate> {
        if self.tight.is_empty() {
            return None;
        }
        let r = self.params.turn_radius_m;
        let mut run: [(f64, f64); AXIS_TRAIL] = [(0.0, 0.0); AXIS_TRAIL];
        let passage = self.passage_run(x, y, &mut run)?;
        let n = passage.points;
        let slack = passage.narrowest - self.params.drive_half_width_m;
        if n < 3 || slack.is_nan() || slack <= 0.0 {
            return None;
        }
        let pts = &run[..n];
        let ((mx, my), dir) = principal_axis(pts);
        let along = |q: (f64, f64)| (q.0 - mx) * dir.0 + (q.1 - my) * dir.1;
        let s_pose = along((x, y));
        let (s_first, s_last) = (along(pts[0]), along(pts[n - 1]));
        let s_entry = s_first - 0.1 * r;
        let mut s_gates = [f64::NAN; 64];
        let mut k = 0;
        if !passage.inside {
            s_gates[k] = s_entry;
            k += 1;
        }
        let mut s = s_first + GATE_STEP_RADII * r;
        while s < s_last && k < s_gates.len() - 1 {
            s_gates[k] = s;
            k += 1;
            s += GATE_STEP_RADII * r;
        }
        if passage.ended {
            s_gates[k] = s_last + 0.2 * r;
            k += 1;
        }
        let theta = dir.1.atan2(dir.0);
        let tolerance_m = 0.5 * slack;
        // in the passage by its nearest medial cell, but not on its line: in the narrowing
        // before the opening, misaligned (between the walls it could not be). Its gate is on the
        // line half a turn radius back, to be reached by backing up
        let lateral = ((x - mx) * -dir.1 + (y - my) * dir.0).abs();
        let aligned = lateral + r * tread_core::wrap_angle(heading - theta).abs() <= 4.0 * tolerance_m;
        let (s_gate, entering) = if !aligned && (passage.inside || s_entry <= s_pose + 0.1 * r) {
            (s_pose.min(s_entry) - 0.5 * r, true)
        } else {
            let s = s_gates[..k].iter().copied().find(|&s| s > s_pose + 0.1 * r)?;
            (s, !passage.inside && s < s_first)
        };
        Some(tread_core::Gate {
            pose: tread_core::Pose2::new(mx + s_gate * dir.0, my + s_gate * dir.1, theta),
            tolerance_m,
            heading_weight: r,
            entering,
        })
    }

    /// The passage ahead of (x, y) along the medial path (within [`GATE_REACH_RADII`] turn radii,
    /// or the one (x, y) is in): its axis points into `run`, up to [`GATE_FIT_RADII`] turn radii
    /// of it. `None` where no passage is that near.
    fn passage_run(&self, x: f64, y: f64, run: &mut [(f64, f64); AXIS_TRAIL]) -> Option<PassageRun> {
        let r = self.params.turn_radius_m;
        let f = &self.frame;
        let (ix, iy) = f.cell_of(x, y)?;
        let mut p = self.nearest_medial(f.index(ix, iy));
        let is_tight = |t: u32| t != GOAL && t != NONE && self.tight[t as usize].is_finite();
        let inside = is_tight(p);
        // walk to the passage (if not in it), then along it
        let mut walked = 0.0;
        let mut prev = (x, y);
        let (mut n, mut run_m, mut narrowest, mut ended) = (0usize, 0.0, f64::INFINITY, false);
        let mut steps = 0;
        while p != NONE && steps < 4 * AXIS_TRAIL {
            steps += 1;
            let q = self.axis_point(p);
            let d = (q.0 - prev.0).hypot(q.1 - prev.1);
            prev = q;
            if n == 0 {
                if !is_tight(p) {
                    walked += d;
                    if walked > GATE_REACH_RADII * r || p == GOAL {
                        return None;
                    }
                    p = self.axis[p as usize];
                    continue;
                }
            } else {
                run_m += d;
                if !is_tight(p) {
                    ended = true;
                    break;
                }
            }
            if n == AXIS_TRAIL || run_m > GATE_FIT_RADII * r {
                break;
            }
            run[n] = q;
            n += 1;
            narrowest = narrowest.min(f64::from(self.tight[p as usize]));
            p = self.axis[p as usize];
        }
        Some(PassageRun { points: n, narrowest, ended, inside })
    }

    /// Number of cells from which the goal is reachable.
    pub fn reachable_cells(&self) -> usize {
        self.reachable
    }
}

/// Cells whose 4-neighbour's nearest obstacle is more than `split` cells from their own,
/// keeping the one of each such pair that is farther from its obstacle (ties: the lower index),
/// with each kept cell's medial point: where the axis crosses the segment between the pair's
/// centres (equidistant from their two obstacles), as an offset from the cell's centre in cells,
/// averaged over the cell's pairs on each axis and kept inside the cell. On a corridor an even
/// number of cells wide the axis runs between two cells, and the kept one's centre is half a cell
/// off it.
fn medial_axis(f: &GridFrame, ft: &FeatureTransform, usable: &[bool], split: f64) -> (Vec<bool>, Vec<[f32; 2]>) {
    let mut ma = vec![false; f.len()];
    // per cell and axis: the sum of the offsets of its pairs along that axis, and their number
    let mut sum = vec![[0.0f32; 2]; f.len()];
    let mut count = vec![[0u8; 2]; f.len()];
    let s2 = split * split;
    for iy in 0..f.height {
        for ix in 0..f.width {
            let p = f.index(ix, iy);
            if !usable[p] {
                continue;
            }
            let sp = ft.site(p);
            for (axis, (nx, ny)) in [(ix + 1, iy), (ix, iy + 1)].into_iter().enumerate() {
                if nx >= f.width || ny >= f.height {
                    continue;
                }
                let q = f.index(nx, ny);
                if !usable[q] {
                    continue;
                }
                let sq = ft.site(q);
                let d = ((sp.0 - sq.0) as f64).powi(2) + ((sp.1 - sq.1) as f64).powi(2);
                if d > s2 {
                    let (dp, dq) = (ft.distance2_cells(p), ft.distance2_cells(q));
                    let keep = if dp >= dq { p } else { q };
                    ma[keep] = true;
                    // the point x = p + t·(q − p), t along `axis`, with |x − sp| = |x − sq|
                    let (pc, sp, sq) = ([ix as f64, iy as f64], [sp.0 as f64, sp.1 as f64], [sq.0 as f64, sq.1 as f64]);
                    let dsite = [sq[0] - sp[0], sq[1] - sp[1]];
                    let denom = 2.0 * dsite[axis];
                    if denom.abs() > 1e-9 {
                        let rhs = (sq[0] * sq[0] + sq[1] * sq[1])
                            - (sp[0] * sp[0] + sp[1] * sp[1])
                            - 2.0 * (pc[0] * dsite[0] + pc[1] * dsite[1]);
                        let t = (rhs / denom).clamp(0.0, 1.0);
                        // offset from the kept cell's centre along the axis
                        let off = if keep == p { t } else { t - 1.0 };
                        sum[keep][axis] += off as f32;
                        count[keep][axis] = count[keep][axis].saturating_add(1);
                    }
                }
            }
        }
    }
    let offsets = sum
        .iter()
        .zip(&count)
        .map(|(s, c)| {
            let mut o = [0.0f32; 2];
            for a in 0..2 {
                if c[a] > 0 {
                    o[a] = (s[a] / f32::from(c[a])).clamp(-MEDIAL_OFFSET_MAX, MEDIAL_OFFSET_MAX);
                }
            }
            o
        })
        .collect();
    (ma, offsets)
}

/// Largest offset (cells) of a medial point from its cell's centre: inside the cell, so the point
/// is in the cell it stands for.
const MEDIAL_OFFSET_MAX: f32 = 0.49;

/// h\* of a [`MedialAxisField`] as a time: metres over the robot's top speed.
pub type MedialAxisCostToGo = crate::cost_to_go::FieldCostToGo<MedialAxisField>;

impl crate::cost_to_go::FieldH for MedialAxisField {
    fn h(&self, x: f64, y: f64) -> f64 {
        MedialAxisField::h(self, x, y)
    }
}

impl tread_core::LocalGoals for MedialAxisField {
    fn local_goal(&self, pose: &tread_core::Pose2) -> Option<[f64; 2]> {
        MedialAxisField::local_goal(self, pose.x, pose.y).map(|g| [g.x, g.y])
    }

    fn pursuit_goal(&self, pose: &tread_core::Pose2, lookahead_m: f64) -> Option<[f64; 2]> {
        MedialAxisField::pursuit_goal(self, pose.x, pose.y, lookahead_m).map(|(x, y)| [x, y])
    }

    fn gate(&self, pose: &tread_core::Pose2) -> Option<tread_core::Gate> {
        MedialAxisField::gate(self, pose.x, pose.y, pose.theta)
    }
}

/// What [`MedialAxisField::passage_run`] found of a passage.
struct PassageRun {
    /// Axis points written.
    points: usize,
    /// The least clearance of its axis (m).
    narrowest: f64,
    /// Whether the passage ends within the points (the way opens out after it).
    ended: bool,
    /// Whether the pose asked about is in it already.
    inside: bool,
}

/// The line through `pts` (their mean and principal axis), pointing from the first toward the
/// last.
fn principal_axis(pts: &[(f64, f64)]) -> ((f64, f64), (f64, f64)) {
    let n = pts.len();
    let (mx, my) = (pts.iter().map(|q| q.0).sum::<f64>() / n as f64, pts.iter().map(|q| q.1).sum::<f64>() / n as f64);
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for q in pts {
        let (dx, dy) = (q.0 - mx, q.1 - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let mut dir = (angle.cos(), angle.sin());
    let (first, last) = (pts[0], pts[n - 1]);
    if (last.0 - first.0) * dir.0 + (last.1 - first.1) * dir.1 < 0.0 {
        dir = (-dir.0, -dir.1);
    }
    ((mx, my), dir)
}

/// The field under construction ([`MedialAxisField::with_clearance`]): the grids its stages
/// build, each stage a method, in the order they run.
struct Build {
    f: GridFrame,
    goal: (f64, f64),
    /// [`MedialAxisParams::max_sight_m`].
    sight: f64,
    /// Free cells at least the clearance from an obstacle.
    usable: Vec<bool>,
    /// The medial axis, kept where the robot fits.
    ma: Vec<bool>,
    /// h* on the MA graph (∞ off it, or cut off from the goal), and each MA cell's successor
    /// toward the goal (`GOAL` for the goal itself).
    h_ma: Vec<f64>,
    parent: Vec<u32>,
}

fn dist(a: (f64, f64), b: (f64, f64)) -> f64 {
    ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
}

impl Build {
    fn centre(&self, i: usize) -> (f64, f64) {
        let (x, y) = self.f.coords(i);
        self.f.center(x, y)
    }

    fn sees(&self, a: (f64, f64), b: (f64, f64)) -> bool {
        traverse(&self.f, a, b, |x, y| self.usable[self.f.index(x, y)])
    }

    fn target_pos(&self, t: u32) -> (f64, f64) {
        if t == GOAL {
            self.goal
        } else {
            self.centre(t as usize)
        }
    }

    fn target_h(&self, t: u32) -> f64 {
        if t == GOAL {
            0.0
        } else {
            self.h_ma[t as usize]
        }
    }

    /// h* on the MA graph, from the goal: a Dijkstra from the MA cells that see the goal within
    /// sight, along MA cells within two cells of each other and in sight.
    fn medial_costs(&mut self, (gx, gy): (usize, usize)) {
        let (f, goal, res) = (self.f, self.goal, self.f.resolution_m);
        let mut heap = BinaryHeap::new();
        let reach = (self.sight / res).ceil() as i64;
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let (x, y) = (gx as i64 + dx, gy as i64 + dy);
                if x < 0 || y < 0 || x as usize >= f.width || y as usize >= f.height {
                    continue;
                }
                let i = f.index(x as usize, y as usize);
                let c = self.centre(i);
                if self.ma[i] && dist(c, goal) <= self.sight && self.sees(c, goal) {
                    self.h_ma[i] = dist(c, goal);
                    self.parent[i] = GOAL;
                    heap.push(Entry(self.h_ma[i], i as u32));
                }
            }
        }
        while let Some(Entry(g, s)) = heap.pop() {
            let s = s as usize;
            if g > self.h_ma[s] {
                continue;
            }
            let (sx, sy) = f.coords(s);
            for (x, y, dx, dy) in f.within_two(sx, sy) {
                let j = f.index(x, y);
                if !self.ma[j] {
                    continue;
                }
                let c = g + res * ((dx * dx + dy * dy) as f64).sqrt();
                if c < self.h_ma[j] && self.sees(self.centre(j), self.centre(s)) {
                    self.h_ma[j] = c;
                    self.parent[j] = s as u32;
                    heap.push(Entry(c, j as u32));
                }
            }
        }
    }

    /// Every usable cell's attractive target (a medial cell or the goal, in sight) and its h, in
    /// breadth-first order outward from the reached MA and the goal; on the MA itself h is the
    /// MA graph's cost-to-go.
    fn targets(&self, goal_cell: usize) -> (Vec<u32>, Vec<f64>) {
        let (f, goal, n) = (self.f, self.goal, self.f.len());
        let mut target = vec![NONE; n];
        let mut h = vec![f64::INFINITY; n];
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        let mut queue = VecDeque::new();
        seen[goal_cell] = true;
        queue.push_back(goal_cell);
        for (i, s) in seen.iter_mut().enumerate() {
            if self.ma[i] && self.h_ma[i].is_finite() && !*s {
                *s = true;
                queue.push_back(i);
            }
        }
        while let Some(c) = queue.pop_front() {
            order.push(c);
            let (x, y) = f.coords(c);
            for (nx, ny, _) in f.neighbours8(x, y) {
                let j = f.index(nx, ny);
                if self.usable[j] && !seen[j] {
                    seen[j] = true;
                    queue.push_back(j);
                }
            }
        }
        let mut cands: Vec<u32> = Vec::with_capacity(16);
        for &p in &order {
            let cp = self.centre(p);
            cands.clear();
            if self.ma[p] && self.h_ma[p].is_finite() {
                // an MA cell aims at least at its successor on the MA (strictly lower h*)
                cands.push(self.parent[p]);
            }
            if dist(cp, goal) <= self.sight {
                cands.push(GOAL);
            }
            let (x, y) = f.coords(p);
            for (nx, ny, _) in f.neighbours8(x, y) {
                let t = target[f.index(nx, ny)];
                if t != NONE && !cands.contains(&t) {
                    cands.push(t);
                }
            }
            // The visible candidate with the least h*, then advanced along the MA toward the goal
            // while it stays in sight.
            cands.sort_by(|a, b| self.target_h(*a).total_cmp(&self.target_h(*b)).then(a.cmp(b)));
            let visible = |t: u32| {
                let tp = self.target_pos(t);
                t != p as u32 && (self.parent[p] == t || dist(cp, tp) <= self.sight) && self.sees(cp, tp)
            };
            let Some(mut t) = cands.iter().copied().find(|&t| visible(t)) else { continue };
            for _ in 0..2 {
                if t == GOAL {
                    break;
                }
                let nt = self.parent[t as usize];
                if nt == NONE || dist(cp, self.target_pos(nt)) > self.sight || !self.sees(cp, self.target_pos(nt)) {
                    break;
                }
                t = nt;
            }
            target[p] = t;
            h[p] = dist(cp, self.target_pos(t)) + self.target_h(t);
        }
        // On the MA itself, h* is the MA graph's cost-to-go: then a local goal at a cell's target
        // always has a lower h* than the cell (|p − t| + h*(t) > h*(t)).
        for p in 0..n {
            if self.ma[p] && self.h_ma[p].is_finite() && target[p] != NONE {
                h[p] = self.h_ma[p];
            }
        }
        (target, h)
    }

    /// Cells that see no target (behind a corner, or far out in a wide open space) take the best
    /// neighbour that has one as their waypoint: a Dijkstra outward from the cells that have
    /// targets, writing their h. Their local goal is that neighbour's centre.
    fn waypoints(&self, target: &[u32], h: &mut [f64]) -> Vec<u32> {
        let (f, n, res) = (self.f, self.f.len(), self.f.resolution_m);
        let mut via = vec![NONE; n];
        let mut heap = BinaryHeap::new();
        for p in 0..n {
            if h[p].is_finite() {
                let (x, y) = f.coords(p);
                if f.neighbours8(x, y).any(|(nx, ny, _)| {
                    let j = f.index(nx, ny);
                    self.usable[j] && !h[j].is_finite()
                }) {
                    heap.push(Entry(h[p], p as u32));
                }
            }
        }
        while let Some(Entry(g, s)) = heap.pop() {
            let s = s as usize;
            if g > h[s] {
                continue;
            }
            let (x, y) = f.coords(s);
            for (nx, ny, step) in f.neighbours8(x, y) {
                let j = f.index(nx, ny);
                if !self.usable[j] || target[j] != NONE {
                    continue;
                }
                let c = g + step * res;
                if c < h[j] && self.sees(self.centre(j), self.centre(s)) {
                    h[j] = c;
                    via[j] = s as u32;
                    heap.push(Entry(c, j as u32));
                }
            }
        }
        via
    }

    /// The nearest MA cell of cell `p` (by `ma_ft`, the MA's feature transform), if any.
    fn nearest_ma(&self, ma_ft: &FeatureTransform, p: usize) -> Option<usize> {
        let (sx, sy) = ma_ft.site(p);
        (ma_ft.distance2_cells(p) < 1e29 && sx >= 0 && sy >= 0).then(|| self.f.index(sx as usize, sy as usize))
    }

    /// The medial path's next cell from every cell: on the MA, the medial cell within two cells
    /// (in sight) with the least h*, while that is less than the cell's own, and the cell's
    /// parent (another medial cell, or the goal in sight) after; off it, its nearest MA cell. A
    /// parent can be the goal seen from far down a street, and the line to it need not keep to
    /// the street's middle.
    fn axis(&self, ma_ft: &FeatureTransform) -> Vec<u32> {
        let f = self.f;
        let axis_step = |p: usize| -> u32 {
            let (px, py) = f.coords(p);
            let mut best = (self.h_ma[p], self.parent[p]);
            for (x, y, _, _) in f.within_two(px, py) {
                let j = f.index(x, y);
                if self.ma[j] && self.h_ma[j] < best.0 && self.sees(self.centre(j), self.centre(p)) {
                    best = (self.h_ma[j], j as u32);
                }
            }
            best.1
        };
        (0..f.len())
            .map(|p| {
                if self.ma[p] {
                    return if self.h_ma[p].is_finite() { axis_step(p) } else { NONE };
                }
                match self.nearest_ma(ma_ft, p) {
                    Some(m) if self.h_ma[m].is_finite() => m as u32,
                    _ => NONE,
                }
            })
            .collect()
    }

    /// φ of every cell, as `[x, y, heading]` (NaN where there is none): the blend of the
    /// attraction to its target and the repulsion toward its nearest MA cell, as long as the
    /// goal distance range allows and in sight with a lower h, else the target itself (counted
    /// in `fallback`); a waypoint cell's is its waypoint. Also the number of cells that have one
    /// (`reachable`).
    fn local_goals(
        &self,
        target: &[u32],
        via: &[u32],
        h: &[f64],
        ma_ft: &FeatureTransform,
        (lmin, lmax): (f64, f64),
    ) -> (Vec<[f32; 3]>, usize, usize) {
        let f = self.f;
        let n = f.len();
        let mut local = vec![[f32::NAN; 3]; n];
        let mut fallback = 0usize;
        let mut reachable = 0usize;
        for p in 0..n {
            if via[p] != NONE {
                reachable += 1;
                fallback += 1;
                let (cp, v) = (self.centre(p), self.centre(via[p] as usize));
                local[p] = [v.0 as f32, v.1 as f32, (v.1 - cp.1).atan2(v.0 - cp.0) as f32];
                continue;
            }
            if target[p] == NONE {
                continue;
            }
            reachable += 1;
            let cp = self.centre(p);
            let tp = self.target_pos(target[p]);
            let att = (tp.0 - cp.0, tp.1 - cp.1);
            let rep = self.nearest_ma(ma_ft, p).map_or((0.0, 0.0), |m| {
                let m = self.centre(m);
                (m.0 - cp.0, m.1 - cp.1)
            });
            let (nr, na) = (rep.0.hypot(rep.1), att.0.hypot(att.1));
            let w = if nr + na > 0.0 { nr / (nr + na) } else { 0.0 };
            let u = (w * rep.0 + (1.0 - w) * att.0, w * rep.1 + (1.0 - w) * att.1);
            let nu = u.0.hypot(u.1);
            let h_at = |q: (f64, f64)| f.cell_of(q.0, q.1).map_or(f64::INFINITY, |(ix, iy)| h[f.index(ix, iy)]);
            let mut chosen = None;
            if nu > 1e-12 {
                let reach_ma = if nr > 1e-12 { nr } else { na };
                let mut len = reach_ma.clamp(lmin, lmax).min(na.max(nr));
                for _ in 0..4 {
                    let g = (cp.0 + u.0 / nu * len, cp.1 + u.1 / nu * len);
                    if self.sees(cp, g) && h_at(g) < h[p] - 1e-9 {
                        chosen = Some((g, u.1.atan2(u.0)));
                        break;
                    }
                    len *= 0.5;
                }
            }
            let (g, th) = match chosen {
                Some(c) => c,
                None => {
                    fallback += 1;
                    (tp, att.1.atan2(att.0))
                }
            };
            local[p] = [g.0 as f32, g.1 as f32, th as f32];
        }
        (local, fallback, reachable)
    }
}
