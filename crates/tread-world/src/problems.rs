//! [`ProblemSet`]: reproducible start/goal pairs.

use std::collections::VecDeque;
use std::path::Path;

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use tread_core::Pose2;

use crate::collision::CollisionChecker;
use crate::error::WorldError;

/// One planning query: start pose and goal pose (the goal region is a disk around its position).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Problem {
    /// Start pose.
    pub start: Pose2,
    /// Goal pose.
    pub goal: Pose2,
}

/// N collision-free start/goal pairs at least `min_separation_m` apart, generated from a seed
/// and saved so every experiment can be re-run on the same problems.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProblemSet {
    /// What map the problems are for (a file name or a generator description).
    pub map: String,
    /// Metres per cell of that map.
    pub resolution_m: f64,
    /// Minimum start-goal distance (m).
    pub min_separation_m: f64,
    /// Seed the set was generated from.
    pub seed: u64,
    /// The problems.
    pub problems: Vec<Problem>,
}

/// Checks that a start pose is inside the map and valid for the checker: the footprint's
/// clearance there is at least [`CollisionChecker::required_clearance_m`].
///
/// # Errors
/// [`WorldError::BadQuery`] saying which and why, with the pose's clearance and the clearance
/// it needs.
pub fn check_pose(checker: &CollisionChecker, which: &'static str, p: &Pose2) -> Result<(), WorldError> {
    let bad = |problem: String| WorldError::BadQuery { which, x: p.x, y: p.y, problem };
    check_inside(checker, p).map_err(bad)?;
    if !p.theta.is_finite() {
        return Err(bad("heading is not finite".into()));
    }
    if checker.collides(p) {
        return Err(bad(format!("the robot's footprint there {}", clearance_shortfall(checker, p))));
    }
    Ok(())
}

fn check_inside(checker: &CollisionChecker, p: &Pose2) -> Result<(), String> {
    let f = checker.grid().frame();
    if f.cell_of(p.x, p.y).is_none() {
        let (w, h) = f.extent_m();
        return Err(format!("outside the map [0, {w}] x [0, {h}] m"));
    }
    Ok(())
}

/// Why a pose is not valid: its clearance against what it needs.
fn clearance_shortfall(checker: &CollisionChecker, p: &Pose2) -> String {
    let need = checker.required_clearance_m();
    let have = checker.pose_clearance(p, need);
    let what = if have <= 0.0 {
        "overlaps an obstacle or the map's edge".to_owned()
    } else {
        format!("has {have:.4} m of clearance")
    };
    let margin = checker.safety_margin_m();
    let parts = if margin > 0.0 {
        format!(" (the safety margin {margin} m and the tolerance {} m)", checker.tolerance_m())
    } else {
        " (the collision check's tolerance)".to_owned()
    };
    format!("{what}; it needs {need} m{parts}")
}

/// How finely [`check_goal_region`] searches a goal disc: positions this far apart (m) at most
/// ([`GOAL_SEARCH_HEADINGS`] headings each), or a [`GOAL_SEARCH_RINGS`]th of the radius on a
/// disc too large for that.
pub const GOAL_SEARCH_STEP_M: f64 = 0.05;
/// Most rings [`check_goal_region`] searches inside a goal disc.
pub const GOAL_SEARCH_RINGS: f64 = 100.0;
/// Headings [`check_goal_region`] tries at each position.
pub const GOAL_SEARCH_HEADINGS: usize = 32;
/// How far beyond a goal disc [`check_goal_region`] looks for the nearest valid pose (m).
pub const GOAL_SEARCH_BEYOND_M: f64 = 5.0;

/// The first valid pose found searching outward from `(x, y)` in rings, up to `radius_m`.
fn search_rings(
    checker: &CollisionChecker,
    x: f64,
    y: f64,
    from_m: f64,
    radius_m: f64,
    step: f64,
) -> Option<(Pose2, f64)> {
    let tau = std::f64::consts::TAU;
    let first = (from_m / step).ceil() as usize;
    let rings = (radius_m / step).floor() as usize;
    for k in first..=rings {
        let r = k as f64 * step;
        let around = ((tau * r / step).ceil() as usize).max(1);
        for j in 0..around {
            let a = tau * j as f64 / around as f64;
            let (px, py) = (x + r * a.cos(), y + r * a.sin());
            if checker.grid().frame().cell_of(px, py).is_none() {
                continue;
            }
            for h in 0..GOAL_SEARCH_HEADINGS {
                let p = Pose2::new(px, py, tau * h as f64 / GOAL_SEARCH_HEADINGS as f64 - std::f64::consts::PI);
                if !checker.collides(&p) {
                    return Some((p, r));
                }
            }
        }
    }
    None
}

/// Checks that a goal region, the disc of `radius_m` about `(x, y)` (the robot's goal radius;
/// any heading), holds a pose valid for the checker, and returns one (the goal point itself at
/// `heading` when that is valid). Positions are tried in rings at most
/// [`GOAL_SEARCH_STEP_M`] apart (at most [`GOAL_SEARCH_RINGS`] rings), at
/// [`GOAL_SEARCH_HEADINGS`] headings each.
///
/// # Errors
/// [`WorldError::BadQuery`] when the point is outside the map, the radius is not finite, not
/// positive or larger than the map, or no valid pose is found in the disc; the message gives the distance to the nearest valid pose found within
/// [`GOAL_SEARCH_BEYOND_M`] beyond it.
pub fn check_goal_region(
    checker: &CollisionChecker,
    x: f64,
    y: f64,
    heading: f64,
    radius_m: f64,
) -> Result<Pose2, WorldError> {
    let centre = Pose2::new(x, y, if heading.is_finite() { heading } else { 0.0 });
    let bad = |problem: String| WorldError::BadQuery { which: "goal", x, y, problem };
    check_inside(checker, &centre).map_err(bad)?;
    let (w, h) = checker.grid().frame().extent_m();
    if !(radius_m.is_finite() && radius_m > 0.0 && radius_m <= w.max(h)) {
        return Err(bad(format!(
            "the goal radius is {radius_m} m; it must be > 0 and at most the map's side, {} m",
            w.max(h)
        )));
    }
    if !checker.collides(&centre) {
        return Ok(centre);
    }
    let step = GOAL_SEARCH_STEP_M.min(radius_m).max(radius_m / GOAL_SEARCH_RINGS);
    if let Some((p, _)) = search_rings(checker, x, y, 0.0, radius_m, step) {
        return Ok(p);
    }
    let beyond = radius_m + GOAL_SEARCH_BEYOND_M;
    let nearest = match search_rings(checker, x, y, radius_m, beyond, step) {
        Some((p, r)) => format!("the nearest valid pose found is {r:.2} m from it, at ({:.2}, {:.2})", p.x, p.y),
        None => format!("none was found within {beyond} m either"),
    };
    Err(bad(format!(
        "no pose within the goal's {radius_m} m radius is valid for the robot's footprint (searched every \
         {step} m at {GOAL_SEARCH_HEADINGS} headings; at the goal itself the footprint {}); {nearest}",
        clearance_shortfall(checker, &centre)
    )))
}

impl ProblemSet {
    /// Generates `n` problems: start and goal in cells with room for the footprint to turn
    /// (`clearance_m`), collision-free at their headings, in the same connected region of
    /// cells with at least `clearance_m` clearance, and `min_separation_m` apart.
    ///
    /// # Errors
    /// [`WorldError::Invalid`] if the map does not have enough room for `n` such pairs.
    pub fn generate(
        checker: &CollisionChecker,
        map: &str,
        n: usize,
        min_separation_m: f64,
        clearance_m: f64,
        seed: u64,
    ) -> Result<Self, WorldError> {
        let f = *checker.grid().frame();
        let res = f.resolution_m;
        let ok: Vec<bool> = (0..f.len()).map(|i| checker.clearance().distance_cells(i) * res >= clearance_m).collect();
        // connected regions of roomy cells (8-connected)
        let mut region = vec![u32::MAX; f.len()];
        let mut next = 0u32;
        let mut queue = VecDeque::new();
        for s in 0..f.len() {
            if !ok[s] || region[s] != u32::MAX {
                continue;
            }
            region[s] = next;
            queue.push_back(s);
            while let Some(c) = queue.pop_front() {
                let (x, y) = f.coords(c);
                for (nx, ny, _) in f.neighbours8(x, y) {
                    let j = f.index(nx, ny);
                    if ok[j] && region[j] == u32::MAX {
                        region[j] = next;
                        queue.push_back(j);
                    }
                }
            }
            next += 1;
        }
        let cells: Vec<usize> = (0..f.len()).filter(|&i| ok[i]).collect();
        if cells.is_empty() {
            return Err(WorldError::Invalid(format!("no cell of {map} has {clearance_m} m of clearance")));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut problems = Vec::with_capacity(n);
        let sample = |rng: &mut rand_chacha::ChaCha8Rng| -> (usize, Pose2) {
            let c = cells[rng.random_range(0..cells.len())];
            let (ix, iy) = f.coords(c);
            let x = (ix as f64 + rng.random_range(0.0..1.0)) * res;
            let y = (iy as f64 + rng.random_range(0.0..1.0)) * res;
            (c, Pose2::new(x, y, rng.random_range(-std::f64::consts::PI..std::f64::consts::PI)))
        };
        let mut attempts = 0usize;
        while problems.len() < n {
            attempts += 1;
            if attempts > 10_000 * n.max(1) {
                return Err(WorldError::Invalid(format!(
                    "found only {} of {n} start/goal pairs {min_separation_m} m apart on {map}",
                    problems.len()
                )));
            }
            let (cs, start) = sample(&mut rng);
            let (cg, goal) = sample(&mut rng);
            if region[cs] != region[cg] || start.distance(&goal) < min_separation_m {
                continue;
            }
            // valid at their headings (the goal then holds a valid pose)
            if checker.collides(&start) || checker.collides(&goal) {
                continue;
            }
            problems.push(Problem { start, goal });
        }
        Ok(ProblemSet { map: map.to_owned(), resolution_m: res, min_separation_m, seed, problems })
    }

    /// Checks every problem against a map: the start valid ([`check_pose`]), the goal region of
    /// `goal_radius_m` holding a valid pose ([`check_goal_region`]).
    ///
    /// # Errors
    /// The first bad start or goal, with the problem's index in the message.
    pub fn validate(&self, checker: &CollisionChecker, goal_radius_m: f64) -> Result<(), WorldError> {
        for (i, p) in self.problems.iter().enumerate() {
            check_pose(checker, "start", &p.start)
                .and_then(|_| check_goal_region(checker, p.goal.x, p.goal.y, p.goal.theta, goal_radius_m).map(|_| ()))
                .map_err(|e| WorldError::Invalid(format!("problem {i} of {}: {e}", self.map)))?;
        }
        Ok(())
    }

    /// Saves the set as JSON.
    ///
    /// # Errors
    /// [`WorldError::Io`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), WorldError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| WorldError::Invalid(e.to_string()))?;
        std::fs::write(path.as_ref(), text).map_err(|e| WorldError::io(path.as_ref(), e))
    }

    /// Loads a set saved by [`ProblemSet::save`].
    ///
    /// # Errors
    /// [`WorldError::Io`] or [`WorldError::Parse`] with serde's line.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| WorldError::io(path, e))?;
        serde_json::from_str(&text).map_err(|e| WorldError::Parse {
            origin: path.display().to_string(),
            line: e.line(),
            message: e.to_string(),
        })
    }
}
