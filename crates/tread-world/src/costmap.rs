//! [`CostMap`]: traversability costs c_tv ∈ \[0, 1\], and the path cost of the paper's Eq. (1).

use std::io::BufWriter;
use std::path::Path;

use rand::{Rng, SeedableRng};
use tread_core::{Cost, System, Trajectory};

use crate::error::WorldError;
use crate::grid::{GridFrame, OccupancyGrid};

/// The paper's exponent: cost(τ) = ∫ exp(K·c_tv(τ(t))) dt with K = 4.68.
pub const DEFAULT_K: f64 = 4.68;

/// Number of hills of the shipped cost maps (see [`CostMap::shipped`] and [`SHIPPED_FILES`]).
pub const SHIPPED_HILLS: usize = 18;
/// Highest cost of the shipped cost maps.
pub const SHIPPED_MAX_COST: f64 = 0.97;

/// The shipped cost-map images, embedded: `(name, PGM bytes)`.
pub const SHIPPED_FILES: [(&str, &[u8]); 3] = [
    ("terrain_1", include_bytes!("../data/costmaps/terrain_1.pgm")),
    ("terrain_2", include_bytes!("../data/costmaps/terrain_2.pgm")),
    ("terrain_3", include_bytes!("../data/costmaps/terrain_3.pgm")),
];

/// Traversability cost per cell, in \[0, 1\]; 1 is impassable.
#[derive(Debug, Clone, PartialEq)]
pub struct CostMap {
    frame: GridFrame,
    cost: Vec<f32>,
}

impl CostMap {
    /// The cheapest cost rate a trajectory can meet on the map: exp(K·min c_tv) per second (1
    /// on a map with a cell of cost 0).
    pub fn cheapest_rate(&self, k: f64) -> f64 {
        (k * f64::from(self.cost.iter().copied().fold(1.0f32, f32::min))).exp()
    }

    /// A cost map from its frame and one cost per cell (`frame.index` order), each clamped to
    /// \[0, 1\].
    ///
    /// # Errors
    /// If the lengths differ or a cost is NaN.
    pub fn new(frame: GridFrame, mut cost: Vec<f32>) -> Result<Self, WorldError> {
        if cost.len() != frame.len() {
            return Err(WorldError::Invalid(format!("{} costs for {} cells", cost.len(), frame.len())));
        }
        if let Some(i) = cost.iter().position(|c| c.is_nan()) {
            let (x, y) = frame.coords(i);
            return Err(WorldError::Invalid(format!("cost of cell {x},{y} is NaN")));
        }
        cost.iter_mut().for_each(|c| *c = c.clamp(0.0, 1.0));
        Ok(CostMap { frame, cost })
    }

    /// The frame.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// Cost of cell `(ix, iy)`.
    #[inline]
    pub fn cost(&self, ix: usize, iy: usize) -> f64 {
        f64::from(self.cost[self.frame.index(ix, iy)])
    }

    /// Costs in `frame.index` order.
    pub fn costs(&self) -> &[f32] {
        &self.cost
    }

    /// Cost at a world point (its cell's); 1 outside the map.
    #[inline]
    pub fn cost_at(&self, x: f64, y: f64) -> f64 {
        self.frame.cell_of(x, y).map_or(1.0, |(ix, iy)| self.cost(ix, iy))
    }

    /// The impassable cells (c ≥ 1) as an obstacle map, for collision checking.
    pub fn impassable(&self) -> OccupancyGrid {
        OccupancyGrid::new(self.frame, self.cost.iter().map(|&c| c >= 1.0).collect())
    }

    /// A seeded synthetic terrain: a smooth field of `hills` Gaussian bumps and dips on a base
    /// level, rescaled to \[0, max_cost\]. `max_cost < 1` keeps every cell passable; values ≥ 1
    /// make the highest peaks impassable.
    pub fn generate(width: usize, height: usize, resolution_m: f64, hills: usize, max_cost: f64, seed: u64) -> Self {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let frame = GridFrame { width, height, resolution_m };
        let scale = width.min(height) as f64;
        let bumps: Vec<(f64, f64, f64, f64)> = (0..hills)
            .map(|_| {
                let cx = rng.random_range(0.0..width as f64);
                let cy = rng.random_range(0.0..height as f64);
                let sigma = rng.random_range(0.04..0.18) * scale;
                let amp = if rng.random_bool(0.75) { rng.random_range(0.4..1.0) } else { -rng.random_range(0.2..0.6) };
                (cx, cy, sigma, amp)
            })
            .collect();
        let mut raw = vec![0.0f64; frame.len()];
        for iy in 0..height {
            for ix in 0..width {
                let (x, y) = (ix as f64 + 0.5, iy as f64 + 0.5);
                raw[frame.index(ix, iy)] = bumps
                    .iter()
                    .map(|&(cx, cy, s, a)| a * (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * s * s)).exp())
                    .sum();
            }
        }
        let lo = raw.iter().copied().fold(f64::MAX, f64::min);
        let hi = raw.iter().copied().fold(f64::MIN, f64::max);
        let span = (hi - lo).max(1e-12);
        let cost = raw.iter().map(|v| ((v - lo) / span * max_cost).min(1.0) as f32).collect();
        CostMap { frame, cost }
    }

    /// The generator behind the shipped maps `data/costmaps/terrain_{seed}.pgm`: 128 × 128 cells
    /// of 0.5 m, [`SHIPPED_HILLS`] hills, costs up to [`SHIPPED_MAX_COST`].
    pub fn shipped(seed: u64) -> Self {
        Self::generate(128, 128, 0.5, SHIPPED_HILLS, SHIPPED_MAX_COST, seed)
    }

    /// Loads a grayscale image (binary or ASCII PGM, or 8/16-bit grey or RGB(A) PNG): black = 0
    /// (easy), white = 1 (impassable). Row 0 of the image is the top of the map.
    ///
    /// # Errors
    /// [`WorldError::Io`] or [`WorldError::Image`] naming the problem.
    pub fn load(path: impl AsRef<Path>, resolution_m: f64) -> Result<Self, WorldError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| WorldError::io(path, e))?;
        Self::from_image_bytes(&bytes, &path.display().to_string(), resolution_m)
    }

    /// The shipped cost map `name` (`terrain_1`, `terrain_2`, `terrain_3`: the files in
    /// `crates/tread-world/data/costmaps/`, embedded), at `resolution_m`.
    pub fn shipped_file(name: &str, resolution_m: f64) -> Option<Result<Self, WorldError>> {
        let (n, bytes) = SHIPPED_FILES.iter().find(|(n, _)| *n == name)?;
        Some(Self::from_image_bytes(bytes, &format!("shipped cost map {n}"), resolution_m))
    }

    /// Decodes an image held in memory as [`CostMap::load`] does; `origin` names it in errors.
    ///
    /// # Errors
    /// [`WorldError::Image`] naming the problem.
    pub fn from_image_bytes(bytes: &[u8], origin: &str, resolution_m: f64) -> Result<Self, WorldError> {
        let origin = origin.to_owned();
        let (w, h, values) = if bytes.starts_with(b"\x89PNG") {
            decode_png(bytes, &origin)?
        } else if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
            decode_pgm(bytes, &origin)?
        } else {
            return Err(WorldError::Image { origin, message: "not a PGM (P2/P5) or PNG image".into() });
        };
        let frame = GridFrame { width: w, height: h, resolution_m };
        let mut cost = vec![0.0f32; frame.len()];
        for row in 0..h {
            for col in 0..w {
                cost[frame.index(col, h - 1 - row)] = values[row * w + col];
            }
        }
        CostMap::new(frame, cost)
    }

    /// Writes the map as an 8-bit binary PGM (the format `load` reads back, to 1/255).
    ///
    /// # Errors
    /// [`WorldError::Io`].
    pub fn save_pgm(&self, path: impl AsRef<Path>) -> Result<(), WorldError> {
        let f = &self.frame;
        let mut out = format!("P5\n# tread cost map, resolution {} m\n{} {}\n255\n", f.resolution_m, f.width, f.height)
            .into_bytes();
        for row in 0..f.height {
            for col in 0..f.width {
                out.push((self.cost(col, f.height - 1 - row) * 255.0).round() as u8);
            }
        }
        std::fs::write(path.as_ref(), out).map_err(|e| WorldError::io(path.as_ref(), e))
    }
}

fn decode_pgm(bytes: &[u8], origin: &str) -> Result<(usize, usize, Vec<f32>), WorldError> {
    let bad = |m: &str| WorldError::Image { origin: origin.to_owned(), message: m.to_owned() };
    // header tokens, skipping comments
    let mut pos = 2;
    let mut tokens = Vec::new();
    while tokens.len() < 3 {
        while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if pos < bytes.len() && bytes[pos] == b'#' {
            while pos < bytes.len() && bytes[pos] != b'\n' {
                pos += 1;
            }
            continue;
        }
        let start = pos;
        while pos < bytes.len() && !bytes[pos].is_ascii_whitespace() {
            pos += 1;
        }
        if start == pos {
            return Err(bad("PGM header ends early"));
        }
        let t = std::str::from_utf8(&bytes[start..pos]).ok().and_then(|t| t.parse::<usize>().ok());
        tokens.push(t.ok_or_else(|| bad("PGM header holds a non-number"))?);
    }
    let (w, h, maxval) = (tokens[0], tokens[1], tokens[2]);
    let cells = w.checked_mul(h).filter(|&n| n <= crate::MAX_CELLS);
    if w == 0 || h == 0 || w > crate::MAX_SIDE_CELLS || h > crate::MAX_SIDE_CELLS || cells.is_none() {
        return Err(bad(&format!(
            "the PGM is {w} x {h} pixels; a cost map's sides must be in 1..={} and it may have at most {} cells",
            crate::MAX_SIDE_CELLS,
            crate::MAX_CELLS
        )));
    }
    if maxval == 0 || maxval > 65535 {
        return Err(bad(&format!("the PGM's maxval is {maxval}; it must be in 1..=65535")));
    }
    let n = w * h;
    let m = maxval as f32;
    let values: Vec<f32> = if bytes.starts_with(b"P5") {
        let data = &bytes[(pos + 1).min(bytes.len())..];
        let per = if maxval > 255 { 2 } else { 1 };
        if data.len() < n * per {
            return Err(bad(&format!("PGM data has {} bytes, {}x{} needs {}", data.len(), w, h, n * per)));
        }
        (0..n)
            .map(|i| {
                if per == 1 {
                    f32::from(data[i]) / m
                } else {
                    f32::from(u16::from_be_bytes([data[2 * i], data[2 * i + 1]])) / m
                }
            })
            .collect()
    } else {
        let text = std::str::from_utf8(&bytes[pos..]).map_err(|_| bad("ASCII PGM holds non-text bytes"))?;
        let v: Result<Vec<f32>, _> =
            text.split_ascii_whitespace().take(n).map(|t| t.parse::<f32>().map(|x| x / m)).collect();
        let v = v.map_err(|_| bad("ASCII PGM holds a non-number"))?;
        if v.len() < n {
            return Err(bad(&format!("ASCII PGM has {} values, {}x{} needs {n}", v.len(), w, h)));
        }
        v
    };
    Ok((w, h, values))
}

fn decode_png(bytes: &[u8], origin: &str) -> Result<(usize, usize, Vec<f32>), WorldError> {
    let bad = |m: String| WorldError::Image { origin: origin.to_owned(), message: m };
    let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    decoder.set_transformations(png::Transformations::EXPAND);
    let mut reader = decoder.read_info().map_err(|e| bad(format!("PNG: {e}")))?;
    let (pw, ph) = (reader.info().width as usize, reader.info().height as usize);
    if pw > crate::MAX_SIDE_CELLS || ph > crate::MAX_SIDE_CELLS || pw * ph > crate::MAX_CELLS {
        return Err(bad(format!(
            "the PNG is {pw} x {ph} pixels; a cost map's sides must be at most {} and it may have at most {} cells",
            crate::MAX_SIDE_CELLS,
            crate::MAX_CELLS
        )));
    }
    let size = reader.output_buffer_size().ok_or_else(|| bad("PNG too large".into()))?;
    let mut buf = vec![0; size];
    let info = reader.next_frame(&mut buf).map_err(|e| bad(format!("PNG: {e}")))?;
    let (w, h) = (info.width as usize, info.height as usize);
    let channels = info.color_type.samples();
    let wide = info.bit_depth == png::BitDepth::Sixteen;
    let sample = |i: usize| -> f32 {
        if wide {
            f32::from(u16::from_be_bytes([buf[2 * i], buf[2 * i + 1]])) / 65535.0
        } else {
            f32::from(buf[i]) / 255.0
        }
    };
    let values = (0..w * h)
        .map(|p| match channels {
            1 | 2 => sample(p * channels),
            _ => 0.299 * sample(p * channels) + 0.587 * sample(p * channels + 1) + 0.114 * sample(p * channels + 2),
        })
        .collect();
    Ok((w, h, values))
}

/// Writes an 8-bit greyscale PNG (row 0 = top).
pub(crate) fn write_gray_png(path: &Path, w: usize, h: usize, pixels: &[u8]) -> Result<(), WorldError> {
    let file = std::fs::File::create(path).map_err(|e| WorldError::io(path, e))?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Eight);
    let io = |e: png::EncodingError| WorldError::io(path, std::io::Error::other(e.to_string()));
    enc.write_header().map_err(io)?.write_image_data(pixels).map_err(io)
}

impl CostMap {
    /// Writes the map as an 8-bit greyscale PNG (black = 0, white = 1).
    ///
    /// # Errors
    /// [`WorldError::Io`].
    pub fn save_png(&self, path: impl AsRef<Path>) -> Result<(), WorldError> {
        let f = &self.frame;
        let mut px = Vec::with_capacity(f.len());
        for row in 0..f.height {
            for col in 0..f.width {
                px.push((self.cost(col, f.height - 1 - row) * 255.0).round() as u8);
            }
        }
        write_gray_png(path.as_ref(), f.width, f.height, &px)
    }
}

/// The paper's cost-map path cost, ∫ exp(K·c_tv(τ(t))) dt, by the trapezoid rule over the
/// trajectory's recorded states (additive over concatenated edges). A cost-free map gives the
/// duration, as on obstacle maps.
#[derive(Debug, Clone)]
pub struct CostMapCost {
    map: std::sync::Arc<CostMap>,
    k: f64,
}

impl CostMapCost {
    /// The cost on `map` with exponent `k` ([`DEFAULT_K`] in the paper).
    pub fn new(map: std::sync::Arc<CostMap>, k: f64) -> Self {
        CostMapCost { map, k }
    }

    /// Cost rate exp(K·c) at a point (per second).
    #[inline]
    pub fn rate_at(&self, x: f64, y: f64) -> f64 {
        (self.k * self.map.cost_at(x, y)).exp()
    }

    /// The exponent K.
    pub fn k(&self) -> f64 {
        self.k
    }
}

impl Cost for CostMapCost {
    fn trajectory_cost(&self, system: &dyn System, trajectory: &Trajectory) -> f64 {
        let dt = trajectory.step_secs();
        let mut prev: Option<f64> = None;
        let mut total = 0.0;
        for s in trajectory.states() {
            let p = system.pose(s);
            let r = self.rate_at(p.x, p.y);
            if let Some(q) = prev {
                total += 0.5 * dt * (q + r);
            }
            prev = Some(r);
        }
        total
    }

    /// exp(K·c) with c in [0, 1]: at least 1 per second for K ≥ 0, exp(K) for K < 0.
    fn min_rate(&self) -> f64 {
        self.k.min(0.0).exp()
    }
}
