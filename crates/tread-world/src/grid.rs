//! [`Grid`]: a 2D array of cells with a metric frame.

use serde::{Deserialize, Serialize};

/// Largest side of a grid tread loads or generates, in cells (every grid carries several f64
/// fields per cell: a 16 384² grid's fields already take gigabytes).
pub const MAX_SIDE_CELLS: usize = 16_384;
/// Most cells of a grid tread loads or generates.
pub const MAX_CELLS: usize = 1 << 26;

/// Placement of a grid in the world: cell `(ix, iy)` covers
/// `[ix·res, (ix+1)·res) × [iy·res, (iy+1)·res)` metres; `iy` grows upward (y up), so row 0 of an
/// image or a Moving AI file is the grid's top row `iy = height − 1`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridFrame {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Edge length of a cell (m).
    pub resolution_m: f64,
}

impl GridFrame {
    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// Whether the grid has no cell.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of cell `(ix, iy)`.
    #[inline]
    pub fn index(&self, ix: usize, iy: usize) -> usize {
        iy * self.width + ix
    }

    /// Cell coordinates of a flat index.
    #[inline]
    pub fn coords(&self, i: usize) -> (usize, usize) {
        (i % self.width, i / self.width)
    }

    /// The cell containing world point `(x, y)`, if inside the grid.
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = x / self.resolution_m;
        let fy = y / self.resolution_m;
        if fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64 {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    /// World coordinates of the centre of cell `(ix, iy)`.
    #[inline]
    pub fn center(&self, ix: usize, iy: usize) -> (f64, f64) {
        ((ix as f64 + 0.5) * self.resolution_m, (iy as f64 + 0.5) * self.resolution_m)
    }

    /// World extent `(width_m, height_m)`.
    pub fn extent_m(&self) -> (f64, f64) {
        (self.width as f64 * self.resolution_m, self.height as f64 * self.resolution_m)
    }

    /// The 8 neighbours of a cell that lie inside the grid, with their step length in cells.
    pub fn neighbours8(&self, ix: usize, iy: usize) -> impl Iterator<Item = (usize, usize, f64)> + '_ {
        const D: [(i64, i64, f64); 8] = [
            (1, 0, 1.0),
            (-1, 0, 1.0),
            (0, 1, 1.0),
            (0, -1, 1.0),
            (1, 1, std::f64::consts::SQRT_2),
            (1, -1, std::f64::consts::SQRT_2),
            (-1, 1, std::f64::consts::SQRT_2),
            (-1, -1, std::f64::consts::SQRT_2),
        ];
        D.iter().filter_map(move |&(dx, dy, len)| {
            let nx = ix as i64 + dx;
            let ny = iy as i64 + dy;
            (nx >= 0 && ny >= 0 && (nx as usize) < self.width && (ny as usize) < self.height).then_some((
                nx as usize,
                ny as usize,
                len,
            ))
        })
    }

    /// The cells up to two cells away from `(ix, iy)` on each axis (the 5 × 5 square without its
    /// centre) inside the grid, as `(nx, ny, dx, dy)`, rows (dy) from −2 and each row's dx from
    /// −2.
    pub fn within_two(&self, ix: usize, iy: usize) -> impl Iterator<Item = (usize, usize, i64, i64)> + '_ {
        (-2i64..=2).flat_map(|dy| (-2i64..=2).map(move |dx| (dx, dy))).filter_map(move |(dx, dy)| {
            let (nx, ny) = (ix as i64 + dx, iy as i64 + dy);
            ((dx, dy) != (0, 0) && nx >= 0 && ny >= 0 && (nx as usize) < self.width && (ny as usize) < self.height)
                .then_some((nx as usize, ny as usize, dx, dy))
        })
    }
}

/// An obstacle map: which cells are blocked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    frame: GridFrame,
    blocked: Vec<bool>,
}

impl OccupancyGrid {
    /// A grid from its frame and a blocked flag per cell (`frame.index` order).
    ///
    /// # Panics
    /// If `blocked.len() != frame.len()`.
    pub fn new(frame: GridFrame, blocked: Vec<bool>) -> Self {
        assert_eq!(blocked.len(), frame.len(), "one flag per cell");
        OccupancyGrid { frame, blocked }
    }

    /// An empty (all free) grid.
    pub fn free(width: usize, height: usize, resolution_m: f64) -> Self {
        let frame = GridFrame { width, height, resolution_m };
        OccupancyGrid { frame, blocked: vec![false; frame.len()] }
    }

    /// A grid whose cell `(ix, iy)` is blocked when `blocked(x, y)` holds at its centre (world
    /// metres; the grid starts at the origin).
    pub fn from_fn(width: usize, height: usize, resolution_m: f64, blocked: impl Fn(f64, f64) -> bool) -> Self {
        let frame = GridFrame { width, height, resolution_m };
        let cells = (0..frame.len())
            .map(|i| {
                let (ix, iy) = frame.coords(i);
                let (x, y) = frame.center(ix, iy);
                blocked(x, y)
            })
            .collect();
        OccupancyGrid { frame, blocked: cells }
    }

    /// The grid's frame.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// The same cells at another scale.
    pub fn with_resolution(mut self, resolution_m: f64) -> Self {
        self.frame.resolution_m = resolution_m;
        self
    }

    /// Whether cell `(ix, iy)` is blocked.
    #[inline]
    pub fn is_blocked(&self, ix: usize, iy: usize) -> bool {
        self.blocked[self.frame.index(ix, iy)]
    }

    /// Blocked flags in `frame.index` order.
    pub fn cells(&self) -> &[bool] {
        &self.blocked
    }

    /// Sets one cell.
    pub fn set_blocked(&mut self, ix: usize, iy: usize, blocked: bool) {
        let i = self.frame.index(ix, iy);
        self.blocked[i] = blocked;
    }

    /// Whether the world point lies in a blocked cell or outside the map.
    pub fn point_blocked(&self, x: f64, y: f64) -> bool {
        self.frame.cell_of(x, y).is_none_or(|(ix, iy)| self.is_blocked(ix, iy))
    }

    /// Number of blocked cells.
    pub fn blocked_count(&self) -> usize {
        self.blocked.iter().filter(|b| **b).count()
    }

    /// Every cell replaced by a `factor × factor` block of the same state (for scaling benchmarks).
    pub fn upscaled(&self, factor: usize) -> Self {
        let f = GridFrame {
            width: self.frame.width * factor,
            height: self.frame.height * factor,
            resolution_m: self.frame.resolution_m / factor as f64,
        };
        let mut blocked = vec![false; f.len()];
        for iy in 0..f.height {
            for ix in 0..f.width {
                blocked[f.index(ix, iy)] = self.is_blocked(ix / factor, iy / factor);
            }
        }
        OccupancyGrid { frame: f, blocked }
    }
}
