//! [`RouteField`]: routes to the goal that keep clear of walls, for a goal-reaching controller to
//! follow (the optimiser's route pursuits, [`tread_core::Routes`]).

use crate::edt::FeatureTransform;
use crate::error::WorldError;
use crate::grid::{GridFrame, OccupancyGrid};
use crate::thetastar::CostField;

/// The margins (m, beyond the clearance every route keeps) of the routes
/// [`RouteField::new`] builds by default: one route per margin.
pub const ROUTE_MARGINS_M: [f64; 3] = [0.5, 1.0, 2.0];

/// How much dearer a metre is at the least clearance than clear of a route's margin: a metre
/// `d` m short of the margin `m` costs `1 + ROUTE_WALL_WEIGHT · d / m` times the cell's own rate.
pub const ROUTE_WALL_WEIGHT: f64 = 4.0;

const UNREACHED: u32 = u32::MAX;

/// One any-angle route field per margin, from every cell to the goal, computed once per (map,
/// goal). Route `k` is the cheapest Theta\* path over the cells with `clearance_m` (the same
/// cells the medial-axis field uses) where a metre costs the cell's rate (1 on level ground, the
/// slope's rate on terrain) times a wall term that rises from 1, `margins[k]` or more from the
/// nearest obstacle beyond `clearance_m`, to `1 +` [`ROUTE_WALL_WEIGHT`] at `clearance_m`. So a
/// route keeps its margin off the walls where the street leaves room for it, hugs no corner it
/// need not, and still passes where a street is narrower than the margin: unlike the medial axis
/// it does not keep to a wide street's middle, and unlike the lower bound's path it leaves a
/// follower that cuts corners room to cut them. Each route holds a cell's successor (4 bytes a
/// cell).
#[derive(Debug, Clone)]
pub struct RouteField {
    frame: GridFrame,
    goal: (f64, f64),
    margins: Vec<f64>,
    /// Per route, per cell: the successor toward the goal (the goal cell is its own), or
    /// `UNREACHED`.
    next: Vec<Vec<u32>>,
}

impl RouteField {
    /// The routes to `goal` on `grid` (with its `clearance`) for a robot that needs `clearance_m`
    /// from every obstacle, one per margin (m), a metre of cell `i` costing `rate(i)` (∞:
    /// impassable) before the wall term.
    ///
    /// # Errors
    /// [`WorldError::BadQuery`] if a margin or `clearance_m` is not finite and at least 0, the
    /// goal is off the grid, or the goal's cell has less than `clearance_m`.
    pub fn new(
        grid: &OccupancyGrid,
        clearance: &FeatureTransform,
        clearance_m: f64,
        goal: (f64, f64),
        margins: &[f64],
        rate: impl Fn(usize) -> f64,
    ) -> Result<Self, WorldError> {
        let bad = |problem: String| WorldError::BadQuery { which: "goal", x: goal.0, y: goal.1, problem };
        if !(clearance_m.is_finite() && clearance_m >= 0.0) {
            return Err(bad(format!("the routes' clearance is {clearance_m} m; it must be finite and at least 0")));
        }
        if let Some(m) = margins.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
            return Err(bad(format!("a route's margin is {m} m; it must be finite and above 0")));
        }
        let frame = *grid.frame();
        let res = frame.resolution_m;
        let base: Vec<f64> = (0..frame.len())
            .map(|i| {
                let c = clearance.distance_cells(i) * res;
                if grid.cells()[i] || c < clearance_m {
                    f64::INFINITY
                } else {
                    rate(i)
                }
            })
            .collect();
        let mut next = Vec::with_capacity(margins.len());
        for &margin in margins {
            let rates = base
                .iter()
                .enumerate()
                .map(|(i, &r)| {
                    let short = (clearance_m + margin - clearance.distance_cells(i) * res).clamp(0.0, margin);
                    r * (1.0 + ROUTE_WALL_WEIGHT * short / margin)
                })
                .collect();
            // plain Theta* (no monotone rule: every shortcut is taken at its exact cost)
            let field = CostField::theta_star(frame, rates, goal, f64::INFINITY, 0.0)?;
            next.push((0..frame.len()).map(|i| field.next_cell(i).map_or(UNREACHED, |n| n as u32)).collect());
        }
        Ok(RouteField { frame, goal, margins: margins.to_vec(), next })
    }

    /// The margins, one per route (m).
    pub fn margins(&self) -> &[f64] {
        &self.margins
    }

    /// Bytes its per-cell arrays hold (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.next.iter().map(|n| n.capacity() * 4).sum()
    }

    /// Route `which` from (x, y) into `out` (see [`tread_core::Routes::route`]): the corners of
    /// its path from the point's cell (or, where that cell is not on any route, from its
    /// 8-neighbour that is), then the goal. Returns false where there is none, or `which` is not
    /// a route.
    pub fn route_into(&self, which: usize, x: f64, y: f64, out: &mut Vec<[f64; 2]>) -> bool {
        out.clear();
        let (Some(next), Some((ix, iy))) = (self.next.get(which), self.frame.cell_of(x, y)) else { return false };
        let f = &self.frame;
        let mut c = f.index(ix, iy);
        if next[c] == UNREACHED {
            match f.neighbours8(ix, iy).map(|(nx, ny, _)| f.index(nx, ny)).find(|&n| next[n] != UNREACHED) {
                Some(n) => c = n,
                None => return false,
            }
        }
        loop {
            let (cx, cy) = f.coords(c);
            let p = f.center(cx, cy);
            out.push([p.0, p.1]);
            let n = next[c] as usize;
            if n == c || out.len() > f.len() {
                break;
            }
            c = n;
        }
        out.push([self.goal.0, self.goal.1]);
        true
    }
}

impl tread_core::Routes for RouteField {
    fn count(&self) -> usize {
        self.next.len()
    }

    fn route(&self, which: usize, x: f64, y: f64, out: &mut Vec<[f64; 2]>) -> bool {
        self.route_into(which, x, y, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn length(path: &[[f64; 2]]) -> f64 {
        path.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
    }

    /// A 40 × 40 m room with a wall from the bottom up to y = 30 at x = 20..22: the way from
    /// the left to the right goes over the wall's end.
    fn room() -> OccupancyGrid {
        OccupancyGrid::from_fn(40, 40, 1.0, |x, y| (20.0..22.0).contains(&x) && y < 30.0)
    }

    #[test]
    fn a_route_rounds_the_wall_with_its_margin_and_is_nearly_as_short_as_the_taut_string() {
        let g = room();
        let ft = FeatureTransform::of_obstacles(&g);
        let r = RouteField::new(&g, &ft, 0.5, (35.5, 5.5), &[0.25, 2.0], |_| 1.0).unwrap();
        let mut path = Vec::new();
        // the taut string from (5.5, 5.5) over the wall's corner (about (20, 30) and (22, 30))
        let taut = (14.5f64.hypot(24.5)) + 2.0 + (13.5f64.hypot(24.5));
        for which in 0..2 {
            assert!(r.route_into(which, 5.5, 5.5, &mut path));
            assert_eq!(path.last(), Some(&[35.5, 5.5]));
            // the wall term trades a few metres for its margin: a little for 0.25 m, more for 2 m
            let len = length(&path);
            let most = [1.03, 1.12][which];
            assert!(len > taut && len < most * taut, "route {which}: {len} m against the taut string's {taut} m");
            // every point keeps the clearance, and it goes over the wall, not through it
            for p in &path {
                let (ix, iy) = g.frame().cell_of(p[0], p[1]).unwrap();
                assert!(ft.distance_cells(g.frame().index(ix, iy)) >= 0.5, "{p:?}");
            }
            let top = path.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
            assert!(top > 30.0, "route {which} tops out at y = {top}");
        }
        // the wider margin passes the wall's end further from it
        let clear_of_corner = |which: usize, path: &mut Vec<[f64; 2]>| {
            r.route_into(which, 5.5, 5.5, path);
            path.iter().filter(|p| (19.0..23.0).contains(&p[0])).map(|p| p[1]).fold(f64::MIN, f64::max)
        };
        let (near, far) = (clear_of_corner(0, &mut path), clear_of_corner(1, &mut path));
        assert!(far > near, "margin 2 m passes at y = {far}, margin 0.25 m at y = {near}");
    }

    #[test]
    fn no_route_from_a_wall_off_the_map_or_of_a_route_it_lacks() {
        let g = room();
        let ft = FeatureTransform::of_obstacles(&g);
        let r = RouteField::new(&g, &ft, 0.5, (35.5, 5.5), &ROUTE_MARGINS_M, |_| 1.0).unwrap();
        let mut path = vec![[1.0, 1.0]];
        assert!(!r.route_into(0, -3.0, 5.0, &mut path));
        assert!(path.is_empty());
        // deep in the wall: no neighbour is on a route either
        let thick = OccupancyGrid::from_fn(40, 40, 1.0, |x, _| (10.0..20.0).contains(&x));
        let ft2 = FeatureTransform::of_obstacles(&thick);
        let r2 = RouteField::new(&thick, &ft2, 0.5, (35.5, 5.5), &[0.5], |_| 1.0).unwrap();
        assert!(!r2.route_into(0, 15.5, 5.5, &mut path));
        // the left side is cut off from the goal
        assert!(!r2.route_into(0, 5.5, 5.5, &mut path));
        assert!(!r.route_into(ROUTE_MARGINS_M.len(), 5.5, 5.5, &mut path));
        assert_eq!(tread_core::Routes::count(&r), ROUTE_MARGINS_M.len());
    }

    #[test]
    fn bad_margins_and_goals_are_refused() {
        let g = room();
        let ft = FeatureTransform::of_obstacles(&g);
        for m in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = RouteField::new(&g, &ft, 0.5, (35.5, 5.5), &[0.5, m], |_| 1.0).unwrap_err().to_string();
            assert!(e.contains("margin"), "{e}");
        }
        let e = RouteField::new(&g, &ft, f64::NAN, (35.5, 5.5), &[0.5], |_| 1.0).unwrap_err().to_string();
        assert!(e.contains("clearance"), "{e}");
        assert!(RouteField::new(&g, &ft, 0.5, (20.5, 5.5), &[0.5], |_| 1.0).is_err());
        assert!(RouteField::new(&g, &ft, 0.5, (55.5, 5.5), &[0.5], |_| 1.0).is_err());
    }

    #[test]
    fn a_dear_band_is_gone_round_when_a_detour_pays() {
        // an open 40 × 20 m field whose middle column x = 18..22 costs 10 per metre, except a
        // gap at y = 15..17
        let g = OccupancyGrid::free(40, 20, 1.0);
        let ft = FeatureTransform::of_obstacles(&g);
        let f = *g.frame();
        let r = RouteField::new(&g, &ft, 0.5, (35.5, 5.5), &[0.25], |i| {
            let (x, y) = f.coords(i);
            if (18..22).contains(&x) && !(15..17).contains(&y) {
                10.0
            } else {
                1.0
            }
        })
        .unwrap();
        let mut path = Vec::new();
        assert!(r.route_into(0, 5.5, 5.5, &mut path));
        let crossing = path.windows(2).find(|w| w[0][0] < 20.0 && w[1][0] >= 20.0).unwrap();
        let y = crossing[0][1]
            + (crossing[1][1] - crossing[0][1]) * (20.0 - crossing[0][0]) / (crossing[1][0] - crossing[0][0]);
        assert!((14.0..18.0).contains(&y), "crosses the dear band at y = {y}");
    }
}
