//! Exact Euclidean feature transform (Felzenszwalb & Huttenlocher's lower envelope of parabolas,
//! keeping the argmin): for every cell, the nearest obstacle cell and the distance to it.

use crate::grid::{GridFrame, OccupancyGrid};

/// Nearest obstacle of every cell. Cells outside the map count as obstacles: the map's border
/// is a wall.
#[derive(Debug, Clone)]
pub struct FeatureTransform {
    frame: GridFrame,
    /// Squared distance between cell centres, in cells².
    dist2: Vec<f64>,
    /// Nearest obstacle cell, in cell coordinates (may be −1 or width/height: the outside wall).
    site: Vec<(i32, i32)>,
}

const INF: f64 = 1e30;

/// 1D squared-distance transform of `f` with argmin, into `d` and `arg` (`v`, `z`: scratch of
/// length n and n + 1). Entries of `f` at `INF` are not sites.
fn envelope(f: &[f64], d: &mut [f64], arg: &mut [usize], v: &mut [usize], z: &mut [f64]) {
    let n = f.len();
    let mut k: isize = -1;
    for q in 0..n {
        if f[q] >= INF {
            continue;
        }
        loop {
            if k < 0 {
                k = 0;
                v[0] = q;
                z[0] = -INF;
                z[1] = INF;
                break;
            }
            let p = v[k as usize];
            let (qf, pf) = (q as f64, p as f64);
            let s = ((f[q] + qf * qf) - (f[p] + pf * pf)) / (2.0 * (qf - pf));
            if s <= z[k as usize] {
                k -= 1;
                continue;
            }
            k += 1;
            v[k as usize] = q;
            z[k as usize] = s;
            z[k as usize + 1] = INF;
            break;
        }
    }
    if k < 0 {
        d.fill(INF);
        arg.fill(0);
        return;
    }
    let mut k = 0usize;
    for q in 0..n {
        while z[k + 1] < q as f64 {
            k += 1;
        }
        let p = v[k];
        let dq = q as f64 - p as f64;
        d[q] = dq * dq + f[p];
        arg[q] = p;
    }
}

impl FeatureTransform {
    /// The transform of the blocked cells of `grid` (the outside wall included).
    pub fn of_obstacles(grid: &OccupancyGrid) -> Self {
        Self::new(*grid.frame(), |ix, iy| grid.is_blocked(ix, iy), true)
    }

    /// The transform of the cells where `is_site` holds; with `wall`, the outside counts too.
    pub fn new(frame: GridFrame, is_site: impl Fn(usize, usize) -> bool, wall: bool) -> Self {
        // Work on a grid padded by one cell on each side; the pad is the wall.
        let (w, h) = (frame.width + 2, frame.height + 2);
        let site_at = |px: usize, py: usize| -> bool {
            if px == 0 || py == 0 || px == w - 1 || py == h - 1 {
                wall
            } else {
                is_site(px - 1, py - 1)
            }
        };
        let n = w.max(h);
        let (mut f, mut d, mut arg, mut v, mut z) =
            (vec![0.0; n], vec![0.0; n], vec![0usize; n], vec![0usize; n], vec![0.0; n + 1]);
        // Pass 1, along each column: squared distance to the nearest site row.
        let mut g = vec![INF; w * h];
        let mut grow = vec![0usize; w * h];
        for px in 0..w {
            for (py, v) in f[..h].iter_mut().enumerate() {
                *v = if site_at(px, py) { 0.0 } else { INF };
            }
            envelope(&f[..h], &mut d[..h], &mut arg[..h], &mut v[..h], &mut z[..h + 1]);
            for py in 0..h {
                g[py * w + px] = d[py];
                grow[py * w + px] = arg[py];
            }
        }
        // Pass 2, along each row of the original cells.
        let mut dist2 = vec![INF; frame.len()];
        let mut site = vec![(i32::MIN, i32::MIN); frame.len()];
        for py in 1..h - 1 {
            for px in 0..w {
                f[px] = g[py * w + px];
            }
            envelope(&f[..w], &mut d[..w], &mut arg[..w], &mut v[..w], &mut z[..w + 1]);
            for px in 1..w - 1 {
                let i = frame.index(px - 1, py - 1);
                dist2[i] = d[px];
                let sx = arg[px];
                let sy = grow[py * w + sx];
                site[i] = (sx as i32 - 1, sy as i32 - 1);
            }
        }
        FeatureTransform { frame, dist2, site }
    }

    /// The grid's frame.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// Distance from cell `i`'s centre to the nearest site cell's centre, in cells
    /// (`f64::INFINITY`-like 1e15 when there is no site).
    #[inline]
    pub fn distance_cells(&self, i: usize) -> f64 {
        self.dist2[i].sqrt()
    }

    /// Squared distance in cells².
    #[inline]
    pub fn distance2_cells(&self, i: usize) -> f64 {
        self.dist2[i]
    }

    /// Nearest site of cell `i`, in cell coordinates (−1 or width/height for the outside wall).
    #[inline]
    pub fn site(&self, i: usize) -> (i32, i32) {
        self.site[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn matches_brute_force_on_random_grids() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for trial in 0..20 {
            let (w, h) = (rng.random_range(1..30), rng.random_range(1..30));
            let mut g = OccupancyGrid::free(w, h, 1.0);
            for iy in 0..h {
                for ix in 0..w {
                    g.set_blocked(ix, iy, rng.random_bool(0.1));
                }
            }
            let wall = trial % 2 == 0;
            let ft = FeatureTransform::new(*g.frame(), |x, y| g.is_blocked(x, y), wall);
            for iy in 0..h {
                for ix in 0..w {
                    let mut best = INF;
                    for sy in -1..=h as i64 {
                        for sx in -1..=w as i64 {
                            let outside = sx < 0 || sy < 0 || sx >= w as i64 || sy >= h as i64;
                            let s = if outside { wall } else { g.is_blocked(sx as usize, sy as usize) };
                            if s {
                                let d = ((sx - ix as i64).pow(2) + (sy - iy as i64).pow(2)) as f64;
                                best = best.min(d);
                            }
                        }
                    }
                    let i = g.frame().index(ix, iy);
                    assert_eq!(ft.distance2_cells(i).min(INF), best, "cell {ix},{iy} of {w}x{h}");
                    if best < INF {
                        let (sx, sy) = ft.site(i);
                        let d = ((sx as i64 - ix as i64).pow(2) + (sy as i64 - iy as i64).pow(2)) as f64;
                        assert_eq!(d, best, "argmin of {ix},{iy}");
                    }
                }
            }
        }
    }
}
