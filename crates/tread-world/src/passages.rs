//! A seeded generator of narrow-passage problems: a door in a wall, a long slot, an alley
//! between two streets (a right-angle turn at each mouth), and two rooms whose only way out is
//! a door. Each problem is a grid, a start pose and a goal, sized to the robot: the opening is
//! `width × ` the robot's drive-through width (its footprint's extent across its heading),
//! exactly on the grid's lattice, and the rest scales with the footprint's length.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use tread_core::{Footprint, Pose2};

use crate::collision::CollisionChecker;
use crate::error::WorldError;
use crate::grid::{OccupancyGrid, MAX_CELLS, MAX_SIDE_CELLS};

/// The kinds of narrow passage.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PassageKind {
    /// Two halls joined by a door in a thin wall; start and goal anywhere in their halls.
    Door,
    /// Two halls joined by a slot through a thick wall (3 to 5 robot lengths long).
    Slot,
    /// A street at the bottom and one at the top, joined by an alley through the block between
    /// them: a right-angle turn into the alley and another out of it.
    Alley,
    /// The start in a closed room, the goal in another, each with one door (on a seeded side).
    Rooms,
}

impl PassageKind {
    /// Every kind, in order.
    pub const ALL: [PassageKind; 4] = [PassageKind::Door, PassageKind::Slot, PassageKind::Alley, PassageKind::Rooms];

    /// The kind's name (`door`, `slot`, `alley`, `rooms`).
    pub fn name(self) -> &'static str {
        match self {
            PassageKind::Door => "door",
            PassageKind::Slot => "slot",
            PassageKind::Alley => "alley",
            PassageKind::Rooms => "rooms",
        }
    }

    /// The kind of a name.
    ///
    /// # Errors
    /// A message listing the kinds.
    pub fn from_name(name: &str) -> Result<PassageKind, String> {
        PassageKind::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
            let names: Vec<_> = PassageKind::ALL.iter().map(|k| k.name()).collect();
            format!("{name:?} is not a kind of passage ({})", names.join(", "))
        })
    }
}

/// The narrowest opening [`generate`] makes, in drive-through widths: wide enough that the
/// footprint fits at all.
pub const MIN_PASSAGE_WIDTH: f64 = 1.0;
/// The widest opening [`generate`] makes, in drive-through widths.
pub const MAX_PASSAGE_WIDTH: f64 = 4.0;
/// The coarsest cell (m) of a passage problem's grid; the opening is a whole number of cells.
pub const PASSAGE_CELL_M: f64 = 0.05;

/// A generated narrow-passage problem.
#[derive(Debug, Clone)]
pub struct PassageProblem {
    /// The grid (its resolution makes the opening a whole number of cells).
    pub grid: OccupancyGrid,
    /// The start pose (valid for the footprint).
    pub start: Pose2,
    /// The goal point (a valid pose of the footprint stands there).
    pub goal: (f64, f64),
    /// The opening's width (m).
    pub opening_m: f64,
    /// The robot's drive-through width (m) the opening was sized from.
    pub drive_width_m: f64,
}

/// The footprint's extent across its heading (m): the narrowest opening it can drive through
/// straight.
pub fn drive_width(footprint: &Footprint) -> f64 {
    let ys = footprint.vertices().iter().map(|v| v[1]);
    ys.clone().fold(f64::MIN, f64::max) - ys.fold(f64::MAX, f64::min)
}

/// The footprint's extent along its heading (m).
fn drive_length(footprint: &Footprint) -> f64 {
    let xs = footprint.vertices().iter().map(|v| v[0]);
    xs.clone().fold(f64::MIN, f64::max) - xs.fold(f64::MAX, f64::min)
}

/// Axis-aligned boxes in metres, painted onto a grid of `res` m cells.
struct Canvas {
    grid: OccupancyGrid,
    res: f64,
}

impl Canvas {
    fn new(w_m: f64, h_m: f64, res: f64) -> Canvas {
        let (w, h) = ((w_m / res).round() as usize, (h_m / res).round() as usize);
        Canvas { grid: OccupancyGrid::free(w, h, res), res }
    }

    /// Sets the cells of [x0, x1) × [y0, y1) (m, rounded to the lattice).
    fn paint(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, blocked: bool) {
        let f = *self.grid.frame();
        let c = |v: f64, n: usize| ((v / self.res).round().max(0.0) as usize).min(n);
        for iy in c(y0, f.height)..c(y1, f.height) {
            for ix in c(x0, f.width)..c(x1, f.width) {
                self.grid.set_blocked(ix, iy, blocked);
            }
        }
    }

    /// A coordinate on the lattice (m).
    fn snap(&self, v: f64) -> f64 {
        (v / self.res).round() * self.res
    }
}

/// A narrow-passage problem of `kind` for `footprint`: the opening `width` × the footprint's
/// drive-through width ([`drive_width`]); the layout (where the opening is, the slot's length,
/// the doors' sides, the start and the goal) drawn from `seed`. The same arguments give the same
/// problem.
///
/// # Errors
/// [`WorldError::Invalid`] when `width` is not finite or outside
/// [[`MIN_PASSAGE_WIDTH`], [`MAX_PASSAGE_WIDTH`]], or no valid start or goal is found.
pub fn generate(kind: PassageKind, width: f64, footprint: &Footprint, seed: u64) -> Result<PassageProblem, WorldError> {
    if !(width.is_finite() && (MIN_PASSAGE_WIDTH..=MAX_PASSAGE_WIDTH).contains(&width)) {
        return Err(WorldError::Invalid(format!(
            "a passage's width is {width} drive-through widths; it must be in [{MIN_PASSAGE_WIDTH}, {MAX_PASSAGE_WIDTH}]"
        )));
    }
    let wd = drive_width(footprint);
    let len = drive_length(footprint).max(wd);
    let opening = width * wd;
    let cells = (opening / PASSAGE_CELL_M).ceil().max(1.0);
    let res = opening / cells;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x7061_7373_6167_6573);
    let wall = (0.4 * len).max(2.0 * res);
    // the halls and rooms are a few robot lengths across
    let (w, h) = (14.0 * len, 10.0 * len);
    let (wc, hc) = ((w / res).round(), (h / res).round());
    if !(wc <= MAX_SIDE_CELLS as f64 && hc <= MAX_SIDE_CELLS as f64 && wc * hc <= MAX_CELLS as f64) {
        return Err(WorldError::Invalid(format!(
            "a {} passage for a robot of {len} m at {res} m per cell would be {wc} x {hc} cells; the limit is \
             {MAX_SIDE_CELLS} a side and {MAX_CELLS} in all",
            kind.name()
        )));
    }
    let mut cv = Canvas::new(w, h, res);
    // regions [x0, y0, x1, y1] the start and the goal are drawn from
    let (start_in, goal_in, start_heading): ([f64; 4], [f64; 4], Option<f64>) = match kind {
        PassageKind::Door | PassageKind::Slot => {
            let thick = if kind == PassageKind::Door { wall } else { rng.random_range(3.0..5.0) * len };
            let x0 = cv.snap(0.5 * (w - thick));
            let x1 = cv.snap(x0 + thick);
            let y0 = cv.snap(rng.random_range(0.25 * h..0.75 * h - opening));
            cv.paint(x0, 0.0, x1, h, true);
            cv.paint(x0, y0, x1, y0 + opening, false);
            ([0.0, 0.0, x0, h], [x1, 0.0, w, h], None)
        }
        PassageKind::Alley => {
            let street = 3.0 * len;
            cv.paint(0.0, street, w, h - street, true);
            let x0 = cv.snap(rng.random_range(0.35 * w..0.65 * w));
            cv.paint(x0, street, x0 + opening, h - street, false);
            // along the bottom street, facing along it, away from the alley
            let left = rng.random_bool(0.5);
            let region = if left { [0.0, 0.0, 0.3 * w, street] } else { [0.7 * w, 0.0, w, street] };
            (region, [0.0, h - street, w, h], Some(if left { std::f64::consts::PI } else { 0.0 }))
        }
        PassageKind::Rooms => {
            // the rooms keep 2 (x) and 1.5 (y) robot lengths from the map's edges and 2 from each
            // other: the ways around them are wide enough to turn in, so the doors are the only
            // narrow passages
            let side = 4.0 * len;
            let a = [2.0 * len, 1.5 * len];
            let b = [w - 2.0 * len - side, h - 1.5 * len - side];
            for (i, o) in [a, b].into_iter().enumerate() {
                let (x0, y0) = (cv.snap(o[0]), cv.snap(o[1]));
                let (x1, y1) = (cv.snap(x0 + side), cv.snap(y0 + side));
                cv.paint(x0, y0, x1, y0 + wall, true);
                cv.paint(x0, y1 - wall, x1, y1, true);
                cv.paint(x0, y0, x0 + wall, y1, true);
                cv.paint(x1 - wall, y0, x1, y1, true);
                // the door: the start room's on its top or right side, the goal room's on its
                // bottom or left side (the sides facing the other room), at a seeded place
                let along = cv.snap(rng.random_range(wall + 0.2 * side..side - wall - 0.2 * side - opening));
                let vertical = rng.random_bool(0.5);
                match (i, vertical) {
                    (0, false) => cv.paint(x0 + along, y1 - wall, x0 + along + opening, y1, false),
                    (0, true) => cv.paint(x1 - wall, y0 + along, x1, y0 + along + opening, false),
                    (_, false) => cv.paint(x0 + along, y0, x0 + along + opening, y0 + wall, false),
                    (_, true) => cv.paint(x0, y0 + along, x0 + wall, y0 + along + opening, false),
                }
            }
            let inner = |o: [f64; 2]| [o[0] + wall, o[1] + wall, o[0] + side - wall, o[1] + side - wall];
            (inner(a), inner(b), None)
        }
    };
    let checker = CollisionChecker::new(cv.grid.clone(), footprint);
    let mut draw = |region: [f64; 4], heading: Option<f64>, which: &str| -> Result<Pose2, WorldError> {
        for _ in 0..10_000 {
            let x = rng.random_range(region[0]..region[2]);
            let y = rng.random_range(region[1]..region[3]);
            let theta = heading.unwrap_or_else(|| rng.random_range(-std::f64::consts::PI..std::f64::consts::PI));
            let p = Pose2::new(x, y, theta);
            // room to turn: the whole bounding circle clear, so the problem is the passage only
            if checker.clearance_at(x, y) >= footprint.bounding_radius() + 2.0 * res && !checker.collides(&p) {
                return Ok(p);
            }
        }
        Err(WorldError::Invalid(format!("no valid {which} for a {} passage problem (seed {seed})", kind.name())))
    };
    let start = draw(start_in, start_heading, "start")?;
    let goal = draw(goal_in, None, "goal")?;
    Ok(PassageProblem { grid: cv.grid, start, goal: (goal.x, goal.y), opening_m: opening, drive_width_m: wd })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot() -> Footprint {
        Footprint::rectangle(0.45, 0.3)
    }

    /// The widest run of free cells along a row or column through the opening, measured on
    /// the grid itself.
    fn narrowest_free_run(g: &OccupancyGrid, rows: bool) -> Option<usize> {
        let f = *g.frame();
        let (outer, inner) = if rows { (f.height, f.width) } else { (f.width, f.height) };
        let mut best: Option<usize> = None;
        // the opening is the shortest free run bounded by blocked cells on both sides
        for o in 0..outer {
            let mut run = 0usize;
            let mut bounded = false;
            for i in 0..inner {
                let blocked = if rows { g.is_blocked(i, o) } else { g.is_blocked(o, i) };
                if blocked {
                    if bounded && run > 0 {
                        best = Some(best.map_or(run, |b: usize| b.min(run)));
                    }
                    bounded = true;
                    run = 0;
                } else {
                    run += 1;
                }
            }
        }
        best
    }

    #[test]
    fn the_opening_is_the_asked_width_on_the_lattice() {
        let fp = robot();
        assert!((drive_width(&fp) - 0.6).abs() < 1e-12);
        for width in [1.02, 1.05, 1.1, 1.2, 1.3] {
            let p = generate(PassageKind::Door, width, &fp, 3).unwrap();
            let res = p.grid.frame().resolution_m;
            assert!(res <= PASSAGE_CELL_M + 1e-12);
            let cells = (p.opening_m / res).round();
            assert!((cells * res - width * 0.6).abs() < 1e-9, "{width}: {cells} cells of {res}");
            // the door is the one gap in the wall's columns
            let run = narrowest_free_run(&p.grid, false).unwrap();
            assert_eq!(run as f64, cells, "{width}");
        }
    }

    #[test]
    fn every_kind_gives_a_valid_start_and_goal_and_the_same_problem_for_the_same_seed() {
        let fp = robot();
        for kind in PassageKind::ALL {
            for seed in 1..4 {
                let p = generate(kind, 1.05, &fp, seed).unwrap();
                let checker = CollisionChecker::new(p.grid.clone(), &fp);
                assert!(!checker.collides(&p.start), "{kind:?} {seed}");
                assert!(!checker.collides(&Pose2::new(p.goal.0, p.goal.1, 0.0)), "{kind:?} {seed}");
                let q = generate(kind, 1.05, &fp, seed).unwrap();
                assert_eq!((p.start, p.goal, p.grid.cells()), (q.start, q.goal, q.grid.cells()));
            }
            let other = generate(kind, 1.05, &fp, 9).unwrap();
            let first = generate(kind, 1.05, &fp, 1).unwrap();
            assert_ne!(first.start, other.start, "{kind:?}");
        }
    }

    #[test]
    fn the_start_and_goal_are_only_joined_through_the_opening() {
        // with the opening closed, the goal is out of reach of the start (4-connected free cells)
        let fp = robot();
        for kind in PassageKind::ALL {
            let p = generate(kind, 1.1, &fp, 2).unwrap();
            let reach = |g: &OccupancyGrid| {
                let f = *g.frame();
                let (sx, sy) = f.cell_of(p.start.x, p.start.y).unwrap();
                let goal = f.cell_of(p.goal.0, p.goal.1).unwrap();
                let mut seen = vec![false; f.len()];
                let mut stack = vec![(sx, sy)];
                seen[f.index(sx, sy)] = true;
                while let Some((x, y)) = stack.pop() {
                    if (x, y) == goal {
                        return true;
                    }
                    for (nx, ny) in [(x.wrapping_sub(1), y), (x + 1, y), (x, y.wrapping_sub(1)), (x, y + 1)] {
                        if nx < f.width && ny < f.height && !g.is_blocked(nx, ny) && !seen[f.index(nx, ny)] {
                            seen[f.index(nx, ny)] = true;
                            stack.push((nx, ny));
                        }
                    }
                }
                false
            };
            assert!(reach(&p.grid), "{kind:?}");
            // too narrow for the robot's centre to pass: the free cells of clearance ≥ 0.45·width
            let ft = crate::FeatureTransform::of_obstacles(&p.grid);
            let res = p.grid.frame().resolution_m;
            let roomy: Vec<bool> = (0..p.grid.cells().len())
                .map(|i| p.grid.cells()[i] || ft.distance_cells(i) * res < 0.62 * p.opening_m)
                .collect();
            let closed = OccupancyGrid::new(*p.grid.frame(), roomy);
            assert!(!reach(&closed), "{kind:?}: the start reaches the goal around the opening");
        }
    }

    #[test]
    fn widths_out_of_range_are_refused() {
        for w in [0.99, 4.5, f64::NAN, f64::INFINITY, -1.0] {
            let e = generate(PassageKind::Slot, w, &robot(), 1).unwrap_err().to_string();
            assert!(e.contains("must be in [1, 4]"), "{e}");
        }
        assert!(PassageKind::from_name("hatch").unwrap_err().contains("door, slot, alley, rooms"));
        // a robot so large its problem's grid would not fit is refused before the grid is made
        let e = generate(PassageKind::Door, 1.1, &Footprint::rectangle(100.0, 50.0), 1).unwrap_err().to_string();
        assert!(e.contains("the limit is 16384 a side"), "{e}");
    }
}
