//! [`CollisionChecker`]: a robot footprint against an occupancy grid, along continuous motion.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use tread_core::{Footprint, Pose2, System, Trajectory};

use crate::edt::FeatureTransform;
use crate::grid::OccupancyGrid;

/// The default tolerance of the trajectory check (m): see [`CollisionChecker`].
pub const DEFAULT_TOLERANCE_M: f64 = 1e-3;
/// Largest tolerance or safety margin a checker takes (m).
pub const MAX_CLEARANCE_SETTING_M: f64 = 100.0;

/// Exact collision test of one robot's footprint against one map, for poses and for the
/// continuous motion of a trajectory.
///
/// **The clearance of a pose** is the distance from the footprint, placed at the pose, to the
/// nearest blocked cell or to the outside of the map (0 when they touch or overlap). It is found
/// in two stages. The clearance field (the distance from each cell to the nearest blocked cell)
/// settles most poses at once, with bounds that allow for the cell size: clear by more than the
/// question needs when even the footprint's bounding circle is far from every obstacle, or in
/// collision when an obstacle lies inside the footprint's inscribed circle. Everything in
/// between is measured against each blocked cell on the obstacles' boundary nearby, and the
/// map's edge: separating-axis bounds (the bounding boxes, the footprint's edge normals) where
/// they show the cell is farther than the question needs, parry2d's exact distance from the
/// rotated convex footprint to the cell's square otherwise.
///
/// **A pose is valid** when its clearance, less the [safety margin](Self::with_safety_margin)
/// (0 unless set), is at least the [tolerance](Self::with_tolerance) (1 mm by default).
///
/// **A trajectory is valid** when every recorded state is, and so is the motion between them:
/// the footprint moved along [`System::pose_between`] from each state to the next. The check
/// uses conservative advancement: at a pose with clearance `d` (less the margin), no point of
/// the footprint can touch anything before it has moved `d`, and [`System::motion_rates`] bound
/// how fast its farthest point moves, so the motion is free up to the fraction `d / speed`
/// further on, where the next pose is tested. The check rejects a motion once a tested pose
/// has less than the tolerance, so it never accepts a motion that touches an obstacle, accepts
/// every motion that stays clear by the tolerance, and only in between (clearance somewhere
/// below the tolerance, everywhere above half of it) may it go either way. Nothing is added to
/// the footprint beyond an explicit safety margin.
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    grid: OccupancyGrid,
    clearance: FeatureTransform,
    /// Blocked cells with a free 4-neighbour: the only ones a footprint can be nearest to.
    edge_cell: Vec<bool>,
    polygon: ConvexPolygon,
    /// The footprint's edges in the body frame: outward unit normal and offset (`n · v ≤ offset`
    /// inside), for separating-axis lower bounds.
    edges: Vec<([f64; 2], f64)>,
    cell: Cuboid,
    r_out: f64,
    r_in: f64,
    tolerance_m: f64,
    safety_margin_m: f64,
}

impl CollisionChecker {
    /// A checker for `footprint` on `grid`, with the default tolerance (1 mm) and no safety
    /// margin.
    ///
    /// # Panics
    /// If the footprint is degenerate (it comes validated from the robot's model).
    pub fn new(grid: OccupancyGrid, footprint: &Footprint) -> Self {
        let clearance = FeatureTransform::of_obstacles(&grid);
        let f = *grid.frame();
        let edge_cell = (0..f.len())
            .map(|i| {
                let (ix, iy) = f.coords(i);
                grid.is_blocked(ix, iy)
                    && f.neighbours8(ix, iy).any(|(nx, ny, step)| step == 1.0 && !grid.is_blocked(nx, ny))
            })
            .collect();
        let pts: Vec<Vector> = footprint.vertices().iter().map(|p| Vector::new(p[0], p[1])).collect();
        let polygon = ConvexPolygon::from_convex_polyline(pts).expect("footprint is a convex polygon");
        let h = 0.5 * f.resolution_m;
        let v = footprint.vertices();
        let edges = (0..v.len())
            .map(|k| {
                let (a, b) = (v[k], v[(k + 1) % v.len()]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                let len = (ex * ex + ey * ey).sqrt();
                let n = [ey / len, -ex / len];
                (n, n[0] * a[0] + n[1] * a[1])
            })
            .collect();
        CollisionChecker {
            clearance,
            edge_cell,
            polygon,
            edges,
            cell: Cuboid::new(Vector::new(h, h)),
            r_out: footprint.bounding_radius(),
            r_in: footprint.inscribed_radius(),
            tolerance_m: DEFAULT_TOLERANCE_M,
            safety_margin_m: 0.0,
            grid,
        }
    }

    /// The same checker with another tolerance (m): how close to an obstacle a motion may come
    /// before the check may reject it.
    ///
    /// # Errors
    /// A message naming the value and the limits, when it is not finite or not in
    /// (0, [`MAX_CLEARANCE_SETTING_M`]].
    pub fn with_tolerance(mut self, tolerance_m: f64) -> Result<Self, String> {
        if !(tolerance_m.is_finite() && tolerance_m > 0.0 && tolerance_m <= MAX_CLEARANCE_SETTING_M) {
            return Err(format!(
                "the collision tolerance is {tolerance_m} m; it must be in (0, {MAX_CLEARANCE_SETTING_M}] m"
            ));
        }
        self.tolerance_m = tolerance_m;
        Ok(self)
    }

    /// The same checker with a safety margin (m): the clearance every pose and motion must keep
    /// on top of the tolerance, as if the footprint were that much larger all round.
    ///
    /// # Errors
    /// A message naming the value and the limits, when it is not finite or not in
    /// [0, [`MAX_CLEARANCE_SETTING_M`]].
    pub fn with_safety_margin(mut self, margin_m: f64) -> Result<Self, String> {
        if !(margin_m.is_finite() && (0.0..=MAX_CLEARANCE_SETTING_M).contains(&margin_m)) {
            return Err(format!("the safety margin is {margin_m} m; it must be in [0, {MAX_CLEARANCE_SETTING_M}] m"));
        }
        self.safety_margin_m = margin_m;
        Ok(self)
    }

    /// The checker's map.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The clearance field (feature transform of the obstacles).
    pub fn clearance(&self) -> &FeatureTransform {
        &self.clearance
    }

    /// The tolerance (m): see the type's documentation.
    pub fn tolerance_m(&self) -> f64 {
        self.tolerance_m
    }

    /// The safety margin (m), 0 unless set.
    pub fn safety_margin_m(&self) -> f64 {
        self.safety_margin_m
    }

    /// The clearance a pose needs to be valid: the safety margin plus the tolerance.
    pub fn required_clearance_m(&self) -> f64 {
        self.safety_margin_m + self.tolerance_m
    }

    /// Distance (m) from the centre of the cell holding `(x, y)` to the nearest obstacle cell's
    /// centre; 0 outside the map.
    pub fn clearance_at(&self, x: f64, y: f64) -> f64 {
        let f = self.grid.frame();
        match f.cell_of(x, y) {
            Some((ix, iy)) => self.clearance.distance_cells(f.index(ix, iy)) * f.resolution_m,
            None => 0.0,
        }
    }

    /// Whether the footprint at `pose` is not valid: its clearance, less the safety margin, is
    /// below the tolerance (it touches an obstacle, leaves the map or comes too close).
    #[inline]
    pub fn collides(&self, pose: &Pose2) -> bool {
        let need = self.required_clearance_m();
        self.clearance_within(pose, need, need, false) < need
    }

    /// The footprint's clearance at `pose` (m), exact: the distance to the nearest blocked cell
    /// or the outside of the map, 0 when it touches or overlaps one. Values of `limit_m` or more
    /// are reported as `limit_m`.
    pub fn pose_clearance(&self, pose: &Pose2, limit_m: f64) -> f64 {
        self.clearance_within(pose, 0.0, limit_m, true).min(limit_m)
    }

    /// What the clearance field alone says of the footprint's clearance at `pose`: bounds
    /// `(lower, upper)` with `lower ≤ clearance ≤ upper` (`upper` may be infinite).
    pub fn clearance_bounds(&self, pose: &Pose2) -> (f64, f64) {
        let f = self.grid.frame();
        let Some((ix, iy)) = f.cell_of(pose.x, pose.y) else {
            return (0.0, 0.0);
        };
        if self.grid.is_blocked(ix, iy) {
            return (0.0, 0.0);
        }
        let res = f.resolution_m;
        let d = self.clearance.distance_cells(f.index(ix, iy)) * res;
        let (cx, cy) = f.center(ix, iy);
        let (ox, oy) = (pose.x - cx, pose.y - cy);
        let off = (ox * ox + oy * oy).sqrt();
        // Every obstacle square is at least d − res/√2 from the cell's centre (its centre is at
        // least d away), so at least that less `off` from the pose and that less r_out from the
        // footprint. The nearest obstacle's centre is at most d + off from the pose: inside the
        // inscribed circle, it is inside the footprint; outside it, the footprint's point on
        // the way to it is at least r_in out.
        let lower = (d - res * std::f64::consts::FRAC_1_SQRT_2 - off - self.r_out).max(0.0);
        let upper = (d + off - self.r_in).max(0.0);
        (lower, upper.max(lower))
    }

    /// A lower bound on the clearance at `pose`, cut short: any value at or above `cap` may be
    /// reported for a larger clearance, and the search stops at the first obstacle found closer
    /// than `floor`, whose distance (below `floor`) it reports. Below `floor` the value is exact
    /// (parry2d's distance); at or above it, a separating-axis bound may stand in for a cell's
    /// distance, unless `exact` asks for parry2d's below `cap` too. Allocates nothing.
    fn clearance_within(&self, pose: &Pose2, floor: f64, cap: f64, exact: bool) -> f64 {
        let (lower, upper) = self.clearance_bounds(pose);
        if upper < floor || upper == 0.0 {
            return upper;
        }
        if lower >= cap {
            return lower;
        }
        let f = self.grid.frame();
        let res = f.resolution_m;
        let (s, c) = pose.theta.sin_cos();
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in self.polygon.points() {
            let wx = pose.x + c * p.x - s * p.y;
            let wy = pose.y + s * p.x + c * p.y;
            x0 = x0.min(wx);
            y0 = y0.min(wy);
            x1 = x1.max(wx);
            y1 = y1.max(wy);
        }
        // A convex footprint's distance to the map's edge is its vertices' smallest.
        let (w_m, h_m) = f.extent_m();
        let edge = x0.min(y0).min(w_m - x1).min(h_m - y1);
        if edge <= 0.0 {
            return 0.0;
        }
        if edge < floor {
            return edge;
        }
        let mut best = edge.min(cap.max(floor));
        let half = 0.5 * res;
        let half_diagonal = res * std::f64::consts::FRAC_1_SQRT_2;
        // A cell's square seen from the body frame: its support along each footprint normal.
        const MAX_SAT_EDGES: usize = 32;
        let mut square_support = [0.0f64; MAX_SAT_EDGES];
        let sat = self.edges.len() <= MAX_SAT_EDGES;
        if sat {
            for (w, (n, _)) in square_support.iter_mut().zip(&self.edges) {
                *w = half * ((n[0] * c - n[1] * s).abs() + (n[0] * s + n[1] * c).abs());
            }
        }
        let robot = Pose::new(Vector::new(pose.x, pose.y), pose.theta);
        let to_cell = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n - 1);
        let (cx0, cx1) = (to_cell(x0 - best, f.width), to_cell(x1 + best, f.width));
        let (cy0, cy1) = (to_cell(y0 - best, f.height), to_cell(y1 + best, f.height));
        for iy in cy0..=cy1 {
            // the footprint's bounding box to this row of cells
            let ry = (iy as f64 * res - y1).max(y0 - (iy + 1) as f64 * res).max(0.0);
            if ry >= best {
                continue;
            }
            for ix in cx0..=cx1 {
                if !self.edge_cell[f.index(ix, iy)] {
                    continue;
                }
                let rx = (ix as f64 * res - x1).max(x0 - (ix + 1) as f64 * res).max(0.0);
                if rx * rx + ry * ry >= best * best {
                    continue;
                }
                let (cx, cy) = f.center(ix, iy);
                // the footprint lies within r_out of the pose, the square within res/√2 of its centre
                let (dx, dy) = (cx - pose.x, cy - pose.y);
                let reach = best + half_diagonal + self.r_out;
                if dx * dx + dy * dy >= reach * reach {
                    continue;
                }
                // separating axes: the bounding boxes' gap, and each footprint edge's
                let mut bound = (rx * rx + ry * ry).sqrt();
                if sat {
                    let (bx, by) = (c * dx + s * dy, c * dy - s * dx);
                    for (w, (n, off)) in square_support.iter().zip(&self.edges) {
                        bound = bound.max(n[0] * bx + n[1] * by - w - off);
                    }
                }
                if bound >= best {
                    continue;
                }
                let d = if bound >= floor && !exact {
                    bound
                } else {
                    query::distance(&robot, &self.polygon, &Pose::translation(cx, cy), &self.cell)
                        .map(|r| r.distance)
                        .unwrap_or(0.0)
                };
                if d < best {
                    best = d;
                    if best < floor {
                        return best;
                    }
                }
            }
        }
        best
    }

    /// Index of the first state of `traj` that is not valid, or that the motion from the state
    /// before reaches only through a pose that is not valid; `None` when the whole trajectory is
    /// valid. See the type's documentation. Allocates nothing.
    ///
    /// The advancement starts afresh at every recorded state: each state is measured, and the
    /// motion to the next one is advanced from there. So what the check decides of a step
    /// depends on its two states alone, and a trajectory is valid exactly when its pieces are
    /// (cut at any recorded state): the planner, which checks a solution edge by edge, and a
    /// replay of the whole solution agree, also on motions that come within the tolerance.
    /// Every recorded state of an accepted trajectory is valid on its own.
    pub fn first_collision(&self, system: &dyn System, traj: &Trajectory) -> Option<usize> {
        let n = traj.len();
        if n == 0 {
            return None;
        }
        let margin = self.safety_margin_m;
        let tol = self.tolerance_m;
        let need = margin + tol;
        let r = self.r_out;
        // How far the farthest footprint point may move along the motion from state i.
        let speed = |i: usize| system.motion_rates(traj.state(i), traj.state(i + 1)).point_speed(r);
        // At state i (fraction t of the step to state i + 1), `budget` metres of footprint
        // travel are known to be free of anything closer than `need − tol/2`.
        let (mut i, mut t) = (0usize, 0.0f64);
        let mut s_i = if n > 1 { speed(0) } else { 0.0 };
        let probe = |pose: &Pose2, s: f64| {
            let cap = if s.is_finite() { need + 4.0 * s } else { need };
            self.clearance_within(pose, need, cap, false) - margin
        };
        let d = probe(&system.pose(traj.state(0)), s_i);
        if d < tol {
            return Some(0);
        }
        let mut budget = d - 0.5 * tol;
        loop {
            if i + 1 == n {
                return None;
            }
            if !s_i.is_finite() {
                return Some(i + 1);
            }
            if budget >= (1.0 - t) * s_i {
                // the motion reaches state i + 1 within the budget
                i += 1;
                t = 0.0;
                s_i = if i + 1 < n { speed(i) } else { 0.0 };
                // every recorded state is measured afresh, whatever is known of it: what the
                // check decides of a step then depends on its two states alone
                let d = probe(&system.pose(traj.state(i)), s_i);
                if d < tol {
                    return Some(i);
                }
                budget = d - 0.5 * tol;
                continue;
            }
            t += budget / s_i;
            let d = probe(&system.pose_between(traj.state(i), traj.state(i + 1), t), s_i);
            if d < tol {
                return Some(i + 1);
            }
            budget = d - 0.5 * tol;
        }
    }
}

impl tread_core::Validity for CollisionChecker {
    fn first_invalid(&self, system: &dyn System, trajectory: &Trajectory) -> Option<usize> {
        self.first_collision(system, trajectory)
    }

    /// The footprint's exact clearance less the safety margin and the tolerance.
    fn spare_clearance(&self, pose: &tread_core::Pose2, limit_m: f64) -> Option<f64> {
        let need = self.required_clearance_m();
        Some(self.pose_clearance(pose, limit_m + need) - need)
    }
}
