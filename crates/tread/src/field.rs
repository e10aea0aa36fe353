//! [`Field`]: a world's local-goal field, the medial-axis field among obstacles or Theta\* on
//! cost maps and over terrain, behind one type.

use std::sync::Arc;

use tread_core::{LocalGoals, Pose2};
use tread_world::{CostField, MedialAxisField};

use crate::Error;

/// The local-goal field of a world: the medial-axis field among obstacles, Theta\* on cost maps
/// and on terrain scenes.
#[derive(Clone)]
pub enum Field {
    /// Among obstacles.
    MedialAxis(Arc<MedialAxisField>),
    /// Modified Theta\* over each cell's cost per metre: a cost map's exp(K·c_tv), or a terrain
    /// scene's slope rate ([`tread_systems::Scene::slope_rate`]).
    CostField(Arc<CostField>),
}

/// Longest lookahead [`Field::pursuit_goal`] takes (m).
pub const MAX_LOOKAHEAD_M: f64 = 1000.0;

impl Field {
    /// Bytes its per-cell arrays hold.
    pub fn heap_bytes(&self) -> usize {
        match self {
            Field::MedialAxis(f) => f.heap_bytes(),
            Field::CostField(f) => f.heap_bytes(),
        }
    }

    /// The grid's frame (cell `i` is `frame().coords(i)`; y up).
    pub fn frame(&self) -> &tread_world::GridFrame {
        match self {
            Field::MedialAxis(f) => f.frame(),
            Field::CostField(f) => f.frame(),
        }
    }

    /// The goal it leads to.
    pub fn goal(&self) -> (f64, f64) {
        match self {
            Field::MedialAxis(f) => f.goal(),
            Field::CostField(f) => f.goal(),
        }
    }

    /// h\* of cell `i`: the distance to the goal (m) along the field among obstacles, the
    /// cost-weighted distance (m, times exp(K·c_tv)) on cost maps; ∞ where unreachable.
    pub fn h_cell(&self, i: usize) -> f64 {
        match self {
            Field::MedialAxis(f) => f.h_cell(i),
            Field::CostField(f) => f.h_cell(i),
        }
    }

    /// φ at a point: the informed local goal (x, y in m), `None` where the goal is unreachable.
    pub fn local_goal(&self, x: f64, y: f64) -> Option<(f64, f64)> {
        match self {
            Field::MedialAxis(f) => f.local_goal(x, y).map(|g| (g.x, g.y)),
            Field::CostField(f) => f.local_goal(x, y),
        }
    }

    /// The goal RLC's pursuit steers to from a point, `lookahead_m` ahead (the card's longest
    /// training goal distance): φ followed that far, on the medial axis in a narrow street
    /// ([`tread_core::LocalGoals::pursuit_goal`]); `None` where the goal is unreachable.
    ///
    /// # Errors
    /// [`Error::Config`] when the point is not finite, or `lookahead_m` is not in
    /// (0, [`MAX_LOOKAHEAD_M`]].
    pub fn pursuit_goal(&self, x: f64, y: f64, lookahead_m: f64) -> Result<Option<(f64, f64)>, Error> {
        if !(x.is_finite() && y.is_finite()) {
            return Err(Error::config("point", format!("is {x} {y}; every number must be finite")));
        }
        if !(lookahead_m.is_finite() && lookahead_m > 0.0 && lookahead_m <= MAX_LOOKAHEAD_M) {
            return Err(Error::config(
                "lookahead_m",
                format!("is {lookahead_m}; it must be in (0, {MAX_LOOKAHEAD_M}] m"),
            ));
        }
        let pose = Pose2::new(x, y, 0.0);
        let g = match self {
            Field::MedialAxis(f) => LocalGoals::pursuit_goal(&**f, &pose, lookahead_m),
            Field::CostField(f) => LocalGoals::pursuit_goal(&**f, &pose, lookahead_m),
        };
        Ok(g.map(|g| (g[0], g[1])))
    }

    /// Whether cell `i` is on the medial axis (never in a [`Field::CostField`]).
    pub fn is_medial(&self, i: usize) -> bool {
        match self {
            Field::MedialAxis(f) => f.is_medial(i),
            Field::CostField(_) => false,
        }
    }

    /// As the planner's local goals φ.
    pub fn local_goals(&self) -> Arc<dyn LocalGoals> {
        match self {
            Field::MedialAxis(f) => f.clone(),
            Field::CostField(f) => f.clone(),
        }
    }
}
