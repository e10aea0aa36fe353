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

/// Checks that a start or goal pose is inside the map and collision-free.
///
/// # Errors
/// [`WorldError::BadQuery`] saying which and why.
pub fn check_pose(checker: &CollisionChecker, which: &'static str, p: &Pose2) -> Result<(), WorldError> {
    let bad = |problem: String| WorldError::BadQuery { which, x: p.x, y: p.y, problem };
    let f = checker.grid().frame();
    if f.cell_of(p.x, p.y).is_none() {
        let (w, h) = f.extent_m();
        return Err(bad(format!("outside the map [0, {w}] x [0, {h}] m")));
    }
    if !p.theta.is_finite() {
        return Err(bad("heading is not finite".into()));
    }
    if checker.collides(p, checker.margin_m()) {
        return Err(bad(format!(
            "the robot's footprint there overlaps an obstacle or the map's edge (or comes within the \
             collision check's margin of {} m)",
            checker.margin_m()
        )));
    }
    Ok(())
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
            // free by the trajectory check's margin, or no edge out of the start is ever valid
            let m = checker.margin_m();
            if checker.collides(&start, m) || checker.collides(&goal, m) {
                continue;
            }
            problems.push(Problem { start, goal });
        }
        Ok(ProblemSet { map: map.to_owned(), resolution_m: res, min_separation_m, seed, problems })
    }

    /// Checks every problem against a map: inside, collision-free.
    ///
    /// # Errors
    /// The first bad start or goal, with the problem's index in the message.
    pub fn validate(&self, checker: &CollisionChecker) -> Result<(), WorldError> {
        for (i, p) in self.problems.iter().enumerate() {
            check_pose(checker, "start", &p.start)
                .and_then(|_| check_pose(checker, "goal", &p.goal))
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
