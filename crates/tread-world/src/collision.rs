//! [`CollisionChecker`]: a robot footprint against an occupancy grid.

use parry2d_f64::math::{Pose, Vector};
use parry2d_f64::query;
use parry2d_f64::shape::{ConvexPolygon, Cuboid};
use tread_core::{Footprint, Pose2, System, Trajectory};

use crate::edt::FeatureTransform;
use crate::grid::OccupancyGrid;

/// Collision test of one robot's footprint against one map.
///
/// A pose is tested in two stages. The clearance field (the distance from each cell to the nearest
/// blocked cell or the outside) settles most poses at once:
/// - free, when even the footprint's bounding circle cannot reach an obstacle;
/// - in collision, when an obstacle lies inside the footprint's inscribed circle.
///
/// Both bounds allow for the cell size, so they never contradict the exact test. Everything in
/// between goes to parry2d: the rotated convex footprint against each blocked cell nearby.
///
/// A trajectory is checked at every recorded state and at poses interpolated between them,
/// so that no point of the footprint moves more than `max_gap_m` between two tested poses. Each
/// pose is tested with the footprint inflated by `max_gap_m / 2`. That makes the check
/// conservative: a footprint moving at most δ between two tested poses stays within δ/2 of one of
/// them, so nothing between the states can be missed.
#[derive(Debug, Clone)]
pub struct CollisionChecker {
    grid: OccupancyGrid,
    clearance: FeatureTransform,
    polygon: ConvexPolygon,
    cell: Cuboid,
    r_out: f64,
    r_in: f64,
    max_gap_m: f64,
}

impl CollisionChecker {
    /// A checker for `footprint` on `grid`. `max_gap_m` bounds how far any point of the
    /// footprint may move between two tested poses of a trajectory (a quarter of a cell is a good
    /// choice).
    ///
    /// # Panics
    /// If the footprint is degenerate (it comes validated from the robot's model).
    pub fn new(grid: OccupancyGrid, footprint: &Footprint, max_gap_m: f64) -> Self {
        let clearance = FeatureTransform::of_obstacles(&grid);
        let pts: Vec<Vector> = footprint.vertices().iter().map(|p| Vector::new(p[0], p[1])).collect();
        let polygon = ConvexPolygon::from_convex_polyline(pts).expect("footprint is a convex polygon");
        let h = 0.5 * grid.frame().resolution_m;
        CollisionChecker {
            clearance,
            polygon,
            cell: Cuboid::new(Vector::new(h, h)),
            r_out: footprint.bounding_radius(),
            r_in: footprint.inscribed_radius(),
            max_gap_m: max_gap_m.max(1e-6),
            grid,
        }
    }

    /// The checker's map.
    pub fn grid(&self) -> &OccupancyGrid {
        &self.grid
    }

    /// The clearance field (feature transform of the obstacles).
    pub fn clearance(&self) -> &FeatureTransform {
        &self.clearance
    }

    /// Largest distance any point of the footprint moves between two tested poses.
    pub fn max_gap_m(&self) -> f64 {
        self.max_gap_m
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

    /// The margin the trajectory check ([`CollisionChecker::first_collision`], hence the
    /// planners' validity) keeps from obstacles: half the largest gap between checked poses. A
    /// start or goal must be free by this margin too, or no trajectory from it is ever valid.
    pub fn margin_m(&self) -> f64 {
        0.5 * self.max_gap_m
    }

    /// Whether the footprint at `pose`, inflated by `margin_m`, touches an obstacle or leaves the
    /// map: the fast test first, the exact one only if it cannot decide.
    #[inline]
    pub fn collides(&self, pose: &Pose2, margin_m: f64) -> bool {
        match self.fast(pose, margin_m) {
            Some(answer) => answer,
            None => self.exact(pose, margin_m),
        }
    }

    /// The clearance-field test alone: `Some(answer)` when it can decide, `None` otherwise.
    pub fn fast(&self, pose: &Pose2, margin_m: f64) -> Option<bool> {
        let f = self.grid.frame();
        let Some((ix, iy)) = f.cell_of(pose.x, pose.y) else {
            return Some(true);
        };
        let res = f.resolution_m;
        let d = self.clearance.distance_cells(f.index(ix, iy)) * res;
        // The pose is within res/√2 of its cell centre; an obstacle square is within res/√2 of
        // its centre. See the type's documentation.
        let slack = res * std::f64::consts::FRAC_1_SQRT_2;
        const EPS: f64 = 1e-9;
        if d - 2.0 * slack > self.r_out + margin_m + EPS {
            Some(false)
        } else if d + slack < self.r_in + margin_m - EPS {
            Some(true)
        } else {
            None
        }
    }

    /// The exact test: parry2d distance between the rotated footprint and every blocked cell
    /// within reach, plus the map's boundary.
    pub fn exact(&self, pose: &Pose2, margin_m: f64) -> bool {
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
        let (w_m, h_m) = f.extent_m();
        // Convex footprint: inside the map iff every vertex is at least `margin` inside.
        if x0 < margin_m || y0 < margin_m || x1 > w_m - margin_m || y1 > h_m - margin_m {
            return true;
        }
        let robot = Pose::new(Vector::new(pose.x, pose.y), pose.theta);
        let to_cell = |v: f64, n: usize| ((v / res).floor().max(0.0) as usize).min(n - 1);
        let (cx0, cx1) = (to_cell(x0 - margin_m, f.width), to_cell(x1 + margin_m, f.width));
        let (cy0, cy1) = (to_cell(y0 - margin_m, f.height), to_cell(y1 + margin_m, f.height));
        for iy in cy0..=cy1 {
            for ix in cx0..=cx1 {
                if !self.grid.is_blocked(ix, iy) {
                    continue;
                }
                let (cx, cy) = f.center(ix, iy);
                let cell = Pose::translation(cx, cy);
                let d = query::distance(&robot, &self.polygon, &cell, &self.cell).map(|r| r.distance).unwrap_or(0.0);
                if d <= margin_m {
                    return true;
                }
            }
        }
        false
    }

    /// Index of the first state of `traj` whose footprint (or the motion leading to it) touches
    /// an obstacle, or `None` if the whole trajectory is free. Allocates nothing.
    pub fn first_collision(&self, system: &dyn System, traj: &Trajectory) -> Option<usize> {
        let margin = self.margin_m();
        let mut prev: Option<Pose2> = None;
        for (i, s) in traj.states().enumerate() {
            let p = system.pose(s);
            if let Some(q) = prev {
                // how far a footprint point can move from q to p
                let dth = tread_core::wrap_angle(p.theta - q.theta);
                let travel = q.distance(&p) + dth.abs() * self.r_out;
                let n = (travel / self.max_gap_m).ceil() as usize;
                for k in 1..n {
                    let t = k as f64 / n as f64;
                    let mid = Pose2::new(q.x + t * (p.x - q.x), q.y + t * (p.y - q.y), q.theta + t * dth);
                    if self.collides(&mid, margin) {
                        return Some(i);
                    }
                }
            }
            if self.collides(&p, margin) {
                return Some(i);
            }
            prev = Some(p);
        }
        None
    }
}

impl tread_core::Validity for CollisionChecker {
    fn first_invalid(&self, system: &dyn System, trajectory: &Trajectory) -> Option<usize> {
        self.first_collision(system, trajectory)
    }
}
