//! A seeded generator of city-like street maps, the embedded default when the Moving AI maps are
//! not at hand: a street grid of varied widths between blocks of varied size, some blocks left
//! open as squares, some split by alleys.

use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::grid::OccupancyGrid;

/// Parameters of [`generate`]; sizes in cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CityParams {
    /// Map width (cells).
    pub width: usize,
    /// Map height (cells).
    pub height: usize,
    /// Block edge length range, inclusive.
    pub block: (usize, usize),
    /// Street width range, inclusive.
    pub street: (usize, usize),
    /// Probability that a block is an open square.
    pub square_prob: f64,
    /// Probability that a block is split by an alley.
    pub alley_prob: f64,
    /// Alley width.
    pub alley: usize,
}

impl Default for CityParams {
    fn default() -> Self {
        CityParams {
            width: 128,
            height: 128,
            block: (8, 26),
            street: (3, 6),
            square_prob: 0.12,
            alley_prob: 0.25,
            alley: 2,
        }
    }
}

/// Splits `[0, n)` into alternating street and block intervals; returns the block intervals.
fn blocks_along<R: Rng>(n: usize, p: &CityParams, rng: &mut R) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut x = rng.random_range(p.street.0..=p.street.1);
    loop {
        let b = rng.random_range(p.block.0..=p.block.1);
        let s = rng.random_range(p.street.0..=p.street.1);
        if x + b + p.street.0 > n {
            break;
        }
        out.push((x, x + b));
        x += b + s;
    }
    out
}

/// A city map from `params` and `seed`; the same pair always gives the same map.
pub fn generate(params: &CityParams, seed: u64, resolution_m: f64) -> OccupancyGrid {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut g = OccupancyGrid::free(params.width, params.height, resolution_m);
    let xs = blocks_along(params.width, params, &mut rng);
    let ys = blocks_along(params.height, params, &mut rng);
    for &(x0, x1) in &xs {
        for &(y0, y1) in &ys {
            if rng.random_bool(params.square_prob) {
                continue; // an open square
            }
            let mut fill = |ax: usize, bx: usize, ay: usize, by: usize| {
                for iy in ay..by {
                    for ix in ax..bx {
                        g.set_blocked(ix, iy, true);
                    }
                }
            };
            let (w, h) = (x1 - x0, y1 - y0);
            if rng.random_bool(params.alley_prob) && w.max(h) > 2 * params.alley + 6 {
                if w >= h {
                    let cut = x0 + rng.random_range(3..w - params.alley - 2);
                    fill(x0, cut, y0, y1);
                    fill(cut + params.alley, x1, y0, y1);
                } else {
                    let cut = y0 + rng.random_range(3..h - params.alley - 2);
                    fill(x0, x1, y0, cut);
                    fill(x0, x1, cut + params.alley, y1);
                }
            } else {
                fill(x0, x1, y0, y1);
            }
        }
    }
    g
}
