//! [`CostField`]: cost-to-go h* and the successor toward the goal of every cell, by the paper's
//! modified Theta* (or plain 8-connected Dijkstra, for comparison); and [`lower_bound`].

use std::collections::BinaryHeap;

use crate::costmap::CostMap;
use crate::edt::FeatureTransform;
use crate::error::WorldError;
use crate::grid::{GridFrame, OccupancyGrid};
use crate::heap::Entry;
use crate::los::traverse_t;

/// Cost-to-go field over a grid whose cells have a cost rate per metre (∞ = impassable).
///
/// On a cost map the rate is exp(K·c_tv), so h* is ∫ exp(K·c_tv) ds from the cell's centre to the
/// goal along the field's path (divide by the speed for the paper's time integral). On an
/// obstacle map the rate is 1, so h* is a path length.
#[derive(Debug, Clone)]
pub struct CostField {
    frame: GridFrame,
    goal: (f64, f64),
    goal_cell: usize,
    rate: Vec<f64>,
    h: Vec<f64>,
    next: Vec<u32>,
}

const UNREACHED: u32 = u32::MAX;

/// Longest any-angle shortcut Theta* tries, in cells. Longer lines cost time in proportion to
/// their length and rarely win on varied terrain; past it a path bends at a cell centre.
pub const MAX_LINE_CELLS: f64 = 32.0;

/// Longest octile path over the straight line it follows: 1 / cos(22.5°).
const OCTILE_RATIO: f64 = 1.082_392_200_292_394;

/// The modified Theta\*'s relative tolerance on the cost rate's monotonicity
/// ([`CostField::theta_star`]), on cost maps and on terrain.
pub const THETA_STAR_TOLERANCE: f64 = 0.02;

/// The modified Theta\*'s shortest any-angle shortcut taken regardless of the rate (cells).
pub const THETA_STAR_MIN_LEN_CELLS: f64 = 2.0;

impl CostField {
    /// Bytes its per-cell arrays hold (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.rate.capacity() * 8 + self.h.capacity() * 8 + self.next.capacity() * 4
    }

    /// Cost of the straight segment between two points: Σ over the cells it crosses of length ×
    /// rate; ∞ if it crosses an impassable cell or leaves the grid.
    pub fn segment_cost(&self, a: (f64, f64), b: (f64, f64)) -> f64 {
        segment_cost(&self.frame, &self.rate, a, b)
    }

    /// The paper's modified Theta* from `goal`. A node may take its parent's parent as its own
    /// (an any-angle shortcut) when the straight line between them has non-increasing cost rate
    /// toward the goal (within `tolerance`, relative), or is shorter than `min_len_cells`. The
    /// line's cost is always the exact integral, so a shortcut is taken only when it is cheaper.
    /// On uniform terrain this is plain Theta*.
    ///
    /// # Errors
    /// [`WorldError::BadQuery`] if the goal is outside the grid or on an impassable cell.
    pub fn theta_star(
        frame: GridFrame,
        rate: Vec<f64>,
        goal: (f64, f64),
        tolerance: f64,
        min_len_cells: f64,
    ) -> Result<Self, WorldError> {
        Self::search(frame, rate, goal, Some((tolerance, min_len_cells)))
    }

    /// Plain 8-connected Dijkstra from `goal` with the same edge costs (segment integrals between
    /// neighbouring centres).
    ///
    /// # Errors
    /// As [`CostField::theta_star`].
    pub fn dijkstra8(frame: GridFrame, rate: Vec<f64>, goal: (f64, f64)) -> Result<Self, WorldError> {
        Self::search(frame, rate, goal, None)
    }

    /// The Theta* field of a cost map with exponent `k` (tolerance 2%, shortcuts under 2 cells
    /// always tried).
    ///
    /// # Errors
    /// As [`CostField::theta_star`].
    pub fn on_cost_map(map: &CostMap, goal: (f64, f64), k: f64) -> Result<Self, WorldError> {
        Self::theta_star(*map.frame(), cost_map_rates(map, k), goal, THETA_STAR_TOLERANCE, THETA_STAR_MIN_LEN_CELLS)
    }

    fn search(
        frame: GridFrame,
        rate: Vec<f64>,
        goal: (f64, f64),
        shortcut: Option<(f64, f64)>,
    ) -> Result<Self, WorldError> {
        let Some((gx, gy)) = frame.cell_of(goal.0, goal.1) else {
            return Err(WorldError::BadQuery {
                which: "goal",
                x: goal.0,
                y: goal.1,
                problem: "outside the map".into(),
            });
        };
        let goal_cell = frame.index(gx, gy);
        if !rate[goal_cell].is_finite() {
            return Err(WorldError::BadQuery {
                which: "goal",
                x: goal.0,
                y: goal.1,
                problem: "on an impassable cell".into(),
            });
        }
        let n = frame.len();
        let rate_min = rate.iter().copied().filter(|r| r.is_finite()).fold(f64::INFINITY, f64::min);
        let mut h = vec![f64::INFINITY; n];
        let mut next = vec![UNREACHED; n];
        let mut closed = vec![false; n];
        let mut heap = BinaryHeap::new();
        h[goal_cell] = 0.0;
        next[goal_cell] = goal_cell as u32;
        heap.push(Entry(0.0, goal_cell as u32));
        let centre = |i: usize| {
            let (x, y) = frame.coords(i);
            frame.center(x, y)
        };
        // (A lazy variant that traverses each shortcut once, when its node is popped, was slower
        // here: its lower bound at the cheapest rate is too loose on varied terrain.)
        while let Some(Entry(g, s)) = heap.pop() {
            let s = s as usize;
            if closed[s] || g > h[s] {
                continue;
            }
            closed[s] = true;
            let (sx, sy) = frame.coords(s);
            let ps = next[s] as usize;
            for (nx, ny, _) in frame.neighbours8(sx, sy) {
                let nb = frame.index(nx, ny);
                if closed[nb] || !rate[nb].is_finite() {
                    continue;
                }
                // path 1: through s (a step between neighbours: half a step in each cell; a
                // diagonal step also needs both side cells passable, as the traversal would)
                let step = frame.resolution_m * if nx != sx && ny != sy { std::f64::consts::SQRT_2 } else { 1.0 };
                let sides_ok = nx == sx
                    || ny == sy
                    || (rate[frame.index(nx, sy)].is_finite() && rate[frame.index(sx, ny)].is_finite());
                let c = if sides_ok { g + 0.5 * step * (rate[nb] + rate[s]) } else { f64::INFINITY };
                if c < h[nb] {
                    h[nb] = c;
                    next[nb] = s as u32;
                    heap.push(Entry(c, nb as u32));
                }
                // path 2: straight to s's successor, traversed only if it could be cheaper than
                // what nb has (the straight line at the cheapest rate bounds it from below)
                if let Some((tol, min_len)) = shortcut {
                    if ps != s {
                        let (cn, cp) = (centre(nb), centre(ps));
                        let len = ((cp.0 - cn.0).powi(2) + (cp.1 - cn.1).powi(2)).sqrt();
                        if len <= MAX_LINE_CELLS * frame.resolution_m && h[ps] + len * rate_min < h[nb] {
                            let monotone = len / frame.resolution_m >= min_len;
                            let c = h[ps] + line_cost(&frame, &rate, cn, cp, monotone.then_some(tol));
                            if c < h[nb] {
                                h[nb] = c;
                                next[nb] = ps as u32;
                                heap.push(Entry(c, nb as u32));
                            }
                        }
                    }
                }
            }
        }
        Ok(CostField { frame, goal, goal_cell, rate, h, next })
    }

    /// The grid's frame.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// The goal point.
    pub fn goal(&self) -> (f64, f64) {
        self.goal
    }

    /// h* of cell `i` (∞ if the goal cannot be reached from it).
    #[inline]
    pub fn h_cell(&self, i: usize) -> f64 {
        self.h[i]
    }

    /// h* at a world point (its cell's value; ∞ outside the map).
    #[inline]
    pub fn h(&self, x: f64, y: f64) -> f64 {
        self.frame.cell_of(x, y).map_or(f64::INFINITY, |(ix, iy)| self.h[self.frame.index(ix, iy)])
    }

    /// Successor cell of cell `i` toward the goal (the goal cell is its own), if reachable.
    #[inline]
    pub fn next_cell(&self, i: usize) -> Option<usize> {
        (self.next[i] != UNREACHED).then_some(self.next[i] as usize)
    }

    /// The local goal φ(p): the centre of p's successor on the lowest-cost path (the goal itself
    /// once the successor is the goal cell). `None` when p is unreachable or outside.
    pub fn local_goal(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        let (ix, iy) = self.frame.cell_of(x, y)?;
        let nxt = self.next_cell(self.frame.index(ix, iy))?;
        if nxt == self.goal_cell {
            return Some(self.goal);
        }
        let (cx, cy) = self.frame.coords(nxt);
        Some(self.frame.center(cx, cy))
    }

    /// The field's path from a point's cell to the goal, as cell centres (the goal last).
    pub fn path_from(&self, x: f64, y: f64) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        self.path_into(x, y, &mut out);
        out.into_iter().map(|p| (p[0], p[1])).collect()
    }

    /// [`CostField::path_from`] into `out` (emptied first; its buffer reused): the cell centres
    /// of the path from the point's cell, then the goal. Empty where the cell is off the grid or
    /// unreached.
    pub fn path_into(&self, x: f64, y: f64, out: &mut Vec<[f64; 2]>) {
        out.clear();
        let Some((ix, iy)) = self.frame.cell_of(x, y) else { return };
        let mut c = self.frame.index(ix, iy);
        while let Some(n) = self.next_cell(c) {
            let (cx, cy) = self.frame.coords(c);
            let p = self.frame.center(cx, cy);
            out.push([p.0, p.1]);
            if n == c || out.len() > self.frame.len() {
                break;
            }
            c = n;
        }
        if !out.is_empty() {
            out.push([self.goal.0, self.goal.1]);
        }
    }
}

/// Rates exp(K·c) per cell of a cost map (∞ where c ≥ 1).
pub(crate) fn cost_map_rates(map: &CostMap, k: f64) -> Vec<f64> {
    map.costs().iter().map(|&c| if c >= 1.0 { f64::INFINITY } else { (k * f64::from(c)).exp() }).collect()
}

fn segment_cost(frame: &GridFrame, rate: &[f64], a: (f64, f64), b: (f64, f64)) -> f64 {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let mut total = 0.0;
    let ok = traverse_t(frame, a, b, |x, y, t0, t1| {
        let r = rate[frame.index(x, y)];
        total += (t1 - t0) * len * r;
        r.is_finite()
    });
    if ok {
        total
    } else {
        f64::INFINITY
    }
}

/// Cost of the segment from `from` to `to` as [`segment_cost`], in the same single traversal
/// checking the paper's modified line of sight when `tol` is given: the rate must never rise
/// (by more than `tol`, relative) walking toward `to`. ∞ when the line is not acceptable.
fn line_cost(frame: &GridFrame, rate: &[f64], from: (f64, f64), to: (f64, f64), tol: Option<f64>) -> f64 {
    let len = ((to.0 - from.0).powi(2) + (to.1 - from.1).powi(2)).sqrt();
    let mut total = 0.0;
    let mut prev = f64::INFINITY;
    let ok = traverse_t(frame, from, to, |x, y, t0, t1| {
        let r = rate[frame.index(x, y)];
        total += (t1 - t0) * len * r;
        let downhill = tol.is_none_or(|tol| r <= prev * (1.0 + tol));
        prev = r;
        r.is_finite() && downhill
    });
    if ok {
        total
    } else {
        f64::INFINITY
    }
}

/// A lower bound on the duration of any collision-free trajectory from `start` to `goal`: the
/// robot's centre keeps at least `r_in` (the footprint's inscribed radius) from every obstacle,
/// so its path lies in the cells whose centre clearance is at least `r_in − res/√2`. The bound
/// is the larger of the straight-line distance and the 8-connected shortest path through those
/// cells, less two cells for the ends and divided by 1.0824 (the worst ratio of an octile path to
/// the straight line it follows), all divided by `v_max`. `None` if no such path exists. The
/// same bound from every pose is [`GeodesicBound`].
pub fn lower_bound(
    grid: &OccupancyGrid,
    clearance: &FeatureTransform,
    r_in_m: f64,
    start: (f64, f64),
    goal: (f64, f64),
    v_max_mps: f64,
) -> Option<f64> {
    let bound = GeodesicBound::new(grid, clearance, r_in_m, goal, 0.0, v_max_mps).ok()?;
    bound.reachable(start.0, start.1).then(|| bound.metres_to_centre(start.0, start.1) / v_max_mps)
}

/// [`lower_bound`]'s bound from every pose to a goal disc: an admissible cost-to-go (seconds)
/// that knows the obstacles, where the straight line does not. In a city it is the length of
/// the streets to the goal, not the distance as the crow flies, so branch-and-bound
/// (g + bound ≥ the best cost) proves far more of a tree useless. One `f64` per cell (8 MiB on
/// a 1024² grid); a pose off the grid, or in a cell the path search did not reach, gets the
/// straight line.
#[derive(Debug, Clone)]
pub struct GeodesicBound {
    frame: GridFrame,
    /// Per cell: (d8 − 2·res) / 1.0824 (m), at least 0; ∞ where unreached.
    metres: Vec<f64>,
    goal: (f64, f64),
    radius_m: f64,
    v_max_mps: f64,
}

impl GeodesicBound {
    /// The bound to the disc of `radius_m` around `goal` at top speed `v_max_mps`, for a robot
    /// whose footprint's inscribed radius is `r_in_m`, on `grid` with its `clearance` (one
    /// 8-connected Dijkstra over the grid).
    pub fn new(
        grid: &OccupancyGrid,
        clearance: &FeatureTransform,
        r_in_m: f64,
        goal: (f64, f64),
        radius_m: f64,
        v_max_mps: f64,
    ) -> Result<Self, WorldError> {
        let f = *grid.frame();
        let res = f.resolution_m;
        let need = r_in_m - res * std::f64::consts::FRAC_1_SQRT_2;
        let rate: Vec<f64> = (0..f.len())
            .map(|i| if clearance.distance_cells(i) * res >= need && !grid.cells()[i] { 1.0 } else { f64::INFINITY })
            .collect();
        let field = CostField::dijkstra8(f, rate, goal)?;
        let metres = field.h.iter().map(|&d8| ((d8 - 2.0 * res) / OCTILE_RATIO).max(0.0)).collect();
        Ok(GeodesicBound { frame: f, metres, goal, radius_m, v_max_mps })
    }

    /// Whether the path search reached the cell of (x, y) (false off the grid).
    pub fn reachable(&self, x: f64, y: f64) -> bool {
        self.frame.cell_of(x, y).is_some_and(|(ix, iy)| self.metres[self.frame.index(ix, iy)].is_finite())
    }

    /// The bound on the length (m) of any path with room for the robot from (x, y) to the
    /// goal's centre: the larger of the straight line and the cell's shortest path.
    pub fn metres_to_centre(&self, x: f64, y: f64) -> f64 {
        let euclid = (x - self.goal.0).hypot(y - self.goal.1);
        let path = self.frame.cell_of(x, y).map_or(0.0, |(ix, iy)| self.metres[self.frame.index(ix, iy)]);
        if path.is_finite() {
            euclid.max(path)
        } else {
            euclid
        }
    }

    /// The bound on the length (m) to the goal disc's edge.
    pub fn metres_to_goal(&self, x: f64, y: f64) -> f64 {
        (self.metres_to_centre(x, y) - self.radius_m).max(0.0)
    }

    /// Bytes it holds.
    pub fn heap_bytes(&self) -> usize {
        self.metres.capacity() * 8
    }
}

impl tread_core::CostToGo for GeodesicBound {
    fn cost_to_go(&self, p: &tread_core::Pose2) -> f64 {
        self.metres_to_goal(p.x, p.y) / self.v_max_mps
    }

    /// The path at top speed, or the system's own bound for that distance from the state
    /// ([`tread_core::System::min_secs_to_travel`]) when it is larger: both are admissible.
    fn cost_to_go_from(&self, system: &dyn tread_core::System, state: &[f64], p: &tread_core::Pose2) -> f64 {
        let d = self.metres_to_goal(p.x, p.y);
        (d / self.v_max_mps).max(system.min_secs_to_travel(state, d))
    }
}

/// The cost-map equivalent of [`lower_bound`]: no trajectory from `start` to `goal` costs less
/// than the straight-line distance travelled at `v_max` through the cheapest cell,
/// |goal − start| · exp(K·min c_tv) / v_max, in the paper's units (seconds weighted by
/// exp(K·c_tv)).
pub fn lower_bound_on_cost_map(map: &CostMap, k: f64, start: (f64, f64), goal: (f64, f64), v_max_mps: f64) -> f64 {
    let euclid = ((goal.0 - start.0).powi(2) + (goal.1 - start.1).powi(2)).sqrt();
    euclid * map.cheapest_rate(k) / v_max_mps
}

/// The admissible cost-to-go on a cost map: the straight-line time to the goal disc's edge at
/// top speed, at the map's cheapest cost rate ([`CostMap::cheapest_rate`]). No trajectory
/// costs less, so branch-and-bound may prune with it.
#[derive(Debug, Clone, Copy)]
pub struct CostMapBound {
    /// The goal's centre (m).
    pub goal: (f64, f64),
    /// The goal disc's radius (m).
    pub radius_m: f64,
    /// Top speed (m/s).
    pub v_max_mps: f64,
    /// The cheapest cost rate, exp(K·min c_tv).
    pub rate: f64,
}

impl tread_core::CostToGo for CostMapBound {
    fn cost_to_go(&self, p: &tread_core::Pose2) -> f64 {
        ((p.x - self.goal.0).hypot(p.y - self.goal.1) - self.radius_m).max(0.0) / self.v_max_mps * self.rate
    }
}

/// h\* of a [`CostField`] as the paper's time-weighted cost: ∫ exp(K·c) ds over the top speed.
pub type CostFieldCostToGo = crate::cost_to_go::FieldCostToGo<CostField>;

impl crate::cost_to_go::FieldH for CostField {
    fn h(&self, x: f64, y: f64) -> f64 {
        CostField::h(self, x, y)
    }
}

impl tread_core::LocalGoals for CostField {
    fn local_goal(&self, pose: &tread_core::Pose2) -> Option<[f64; 2]> {
        CostField::local_goal(self, pose.x, pose.y).map(|(x, y)| [x, y])
    }
}
