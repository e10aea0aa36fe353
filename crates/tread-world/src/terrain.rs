//! [`Terrain`]: the height fields of terrain scenes. A terrain is a grid of samples in [0, 1]
//! (MuJoCo scales them by its `<hfield size>`'s elevation), seeded and generated
//! ([`Terrain::generate`]: hills, a ridge with a pass, a valley, a field of bumps) or read from a
//! grey-scale image ([`Terrain::from_image_bytes`]: PGM or PNG, black low, white high).
//!
//! [`Terrain::to_mujoco_hfield`] writes MuJoCo's own height-field file (`int32 nrow, int32
//! ncol, float32 data[nrow * ncol]`, row 0 at the field's low y), which `<hfield file="….bin">`
//! reads at full precision; MuJoCo 2.2 reads a PNG height field as 8 bits (256 levels, 6 mm steps
//! on a 1.5 m hill), so the shipped scenes carry `.bin` files.

use rand::{Rng, SeedableRng};

use crate::costmap::CostMap;
use crate::error::WorldError;

/// Most samples along either side of a terrain.
pub const MAX_TERRAIN_SIDE: usize = 4096;

/// The shipped terrains (`mjcf/scenes/terrain/<name>.bin`, read by the built-in terrain scenes;
/// `tread world terrains` writes them again): file name, kind, seed, rows and columns.
pub const SHIPPED_TERRAINS: [(&str, TerrainKind, u64, usize); 3] = [
    ("ridge.bin", TerrainKind::Ridge, 2, 129),
    ("valley.bin", TerrainKind::Valley, 1, 129),
    ("bumps.bin", TerrainKind::Bumps, 1, 129),
];

/// The seeded terrain generators ([`Terrain::generate`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TerrainKind {
    /// Rolling hills: a sum of broad Gaussian hills and hollows.
    Hills,
    /// A ridge across the field (along x, meandering) with one lower pass, on gentle hills.
    Ridge,
    /// A valley along x: slopes rising from its floor to both long edges.
    Valley,
    /// A field of small, steep bumps on flat ground.
    Bumps,
}

impl TerrainKind {
    /// Every generator, in the order messages list them.
    pub const ALL: [TerrainKind; 4] = [TerrainKind::Hills, TerrainKind::Ridge, TerrainKind::Valley, TerrainKind::Bumps];

    /// `hills`, `ridge`, `valley` or `bumps`.
    pub fn name(self) -> &'static str {
        match self {
            TerrainKind::Hills => "hills",
            TerrainKind::Ridge => "ridge",
            TerrainKind::Valley => "valley",
            TerrainKind::Bumps => "bumps",
        }
    }

    /// The generator named `name`.
    ///
    /// # Errors
    /// [`WorldError::Invalid`] naming the generators for another name.
    pub fn from_name(name: &str) -> Result<Self, WorldError> {
        Self::ALL.into_iter().find(|k| k.name() == name).ok_or_else(|| {
            WorldError::Invalid(format!(
                "terrain kind {name:?} is not one of {}",
                Self::ALL.map(TerrainKind::name).join(", ")
            ))
        })
    }
}

/// A height grid: `nrow` rows of `ncol` samples in [0, 1], row-major, row 0 at the low y (MuJoCo's
/// height-field order).
#[derive(Debug, Clone, PartialEq)]
pub struct Terrain {
    nrow: usize,
    ncol: usize,
    data: Vec<f32>,
}

impl Terrain {
    /// A terrain from its samples.
    ///
    /// # Errors
    /// [`WorldError::Invalid`] when a side is under 2 or over [`MAX_TERRAIN_SIDE`], the number of
    /// samples is not `nrow * ncol`, or a sample is not a finite number in [0, 1] (named by row
    /// and column).
    pub fn new(nrow: usize, ncol: usize, data: Vec<f32>) -> Result<Self, WorldError> {
        check_sides(nrow, ncol)?;
        if data.len() != nrow * ncol {
            return Err(WorldError::Invalid(format!(
                "a terrain of {nrow} x {ncol} needs {} samples, got {}",
                nrow * ncol,
                data.len()
            )));
        }
        if let Some(i) = data.iter().position(|v| !(v.is_finite() && (0.0..=1.0).contains(v))) {
            return Err(WorldError::Invalid(format!(
                "terrain sample at row {}, column {} is {}; samples are in [0, 1]",
                i / ncol,
                i % ncol,
                data[i]
            )));
        }
        Ok(Terrain { nrow, ncol, data })
    }

    /// Rows (along y).
    pub fn nrow(&self) -> usize {
        self.nrow
    }

    /// Columns (along x).
    pub fn ncol(&self) -> usize {
        self.ncol
    }

    /// The samples, row-major from the low y.
    pub fn data(&self) -> &[f32] {
        &self.data
    }

    /// The sample at row `r`, column `c`.
    pub fn sample(&self, r: usize, c: usize) -> f32 {
        self.data[r * self.ncol + c]
    }

    /// A seeded terrain of `nrow` × `ncol` samples (each side in 2..=[`MAX_TERRAIN_SIDE`]),
    /// rescaled so that its lowest sample is 0 and its highest 1. The same kind, size and seed
    /// give the same samples, bit for bit.
    ///
    /// # Errors
    /// [`WorldError::Invalid`] for a side out of range.
    pub fn generate(kind: TerrainKind, nrow: usize, ncol: usize, seed: u64) -> Result<Self, WorldError> {
        check_sides(nrow, ncol)?;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let hill = |rng: &mut rand_chacha::ChaCha8Rng, sigma: (f64, f64), amp: (f64, f64)| {
            (
                rng.random_range(0.0..1.0),
                rng.random_range(0.0..1.0),
                rng.random_range(sigma.0..sigma.1),
                rng.random_range(amp.0..amp.1),
            )
        };
        let gauss = |u: f64, v: f64, (cu, cv, s, a): (f64, f64, f64, f64)| {
            a * (-((u - cu).powi(2) + (v - cv).powi(2)) / (2.0 * s * s)).exp()
        };
        let raw: Box<dyn Fn(f64, f64) -> f64> = match kind {
            TerrainKind::Hills => {
                let n = rng.random_range(6..=10);
                let hills: Vec<_> = (0..n)
                    .map(|_| {
                        let mut h = hill(&mut rng, (0.08, 0.2), (0.4, 1.0));
                        if rng.random_bool(0.25) {
                            h.3 *= -0.5;
                        }
                        h
                    })
                    .collect();
                Box::new(move |u, v| hills.iter().map(|&h| gauss(u, v, h)).sum())
            }
            TerrainKind::Ridge => {
                let (phase, wiggle) = (rng.random_range(0.0..std::f64::consts::TAU), rng.random_range(0.03..0.08));
                let (width, pass_u, pass_w) =
                    (rng.random_range(0.06..0.1), rng.random_range(0.25..0.75), rng.random_range(0.05..0.09));
                let hills: Vec<_> = (0..4).map(|_| hill(&mut rng, (0.1, 0.2), (0.05, 0.15))).collect();
                Box::new(move |u, v| {
                    let line = 0.5 + wiggle * (std::f64::consts::TAU * u + phase).sin();
                    let across = (-(v - line).powi(2) / (2.0 * width * width)).exp();
                    let pass = 1.0 - 0.65 * (-(u - pass_u).powi(2) / (2.0 * pass_w * pass_w)).exp();
                    across * pass + hills.iter().map(|&h| gauss(u, v, h)).sum::<f64>()
                })
            }
            TerrainKind::Valley => {
                // a flat floor (exactly the lowest level, where a scene may lay a patch) between
                // two slopes, roughened by small hills that grow with the height
                let floor = rng.random_range(0.1..0.2);
                let hills: Vec<_> = (0..8).map(|_| hill(&mut rng, (0.04, 0.1), (0.1, 0.3))).collect();
                Box::new(move |u, v| {
                    let across = ((v - 0.5).abs() - floor).max(0.0) / (0.5 - floor);
                    across * across * (1.0 + hills.iter().map(|&h| gauss(u, v, h)).sum::<f64>())
                })
            }
            TerrainKind::Bumps => {
                let n = rng.random_range(60..=90);
                let bumps: Vec<_> = (0..n).map(|_| hill(&mut rng, (0.012, 0.025), (0.5, 1.0))).collect();
                Box::new(move |u, v| bumps.iter().map(|&h| gauss(u, v, h)).sum())
            }
        };
        let mut values = vec![0.0f64; nrow * ncol];
        for r in 0..nrow {
            for c in 0..ncol {
                values[r * ncol + c] = raw(c as f64 / (ncol - 1) as f64, r as f64 / (nrow - 1) as f64);
            }
        }
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let span = (hi - lo).max(1e-12);
        Terrain::new(nrow, ncol, values.iter().map(|v| ((v - lo) / span) as f32).collect())
    }

    /// A terrain from a grey-scale image (binary or ASCII PGM, 8/16-bit grey or RGB(A) PNG):
    /// black 0 (low), white 1 (high). Row 0 of the image is the field's high y, as an image is
    /// seen from above with north up.
    ///
    /// # Errors
    /// [`WorldError::Image`] naming the problem with `origin`, or a size out of range.
    pub fn from_image_bytes(bytes: &[u8], origin: &str) -> Result<Self, WorldError> {
        // the cost-map reader reads grey images into [0, 1] with its row 0 at the low y
        let image = CostMap::from_image_bytes(bytes, origin, 1.0)?;
        let frame = image.frame();
        Terrain::new(frame.height, frame.width, image.costs().to_vec())
            .map_err(|e| WorldError::Invalid(format!("{origin}: {e}")))
    }

    /// MuJoCo's height-field file: `int32 nrow, int32 ncol, float32 data[nrow * ncol]`,
    /// little-endian, row 0 at the low y.
    pub fn to_mujoco_hfield(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(8 + 4 * self.data.len());
        out.extend_from_slice(&(self.nrow as i32).to_le_bytes());
        out.extend_from_slice(&(self.ncol as i32).to_le_bytes());
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Reads MuJoCo's height-field file ([`Terrain::to_mujoco_hfield`]).
    ///
    /// # Errors
    /// [`WorldError::Invalid`] naming `origin` when the header or the length is wrong, or a
    /// sample is out of [0, 1].
    pub fn from_mujoco_hfield(bytes: &[u8], origin: &str) -> Result<Self, WorldError> {
        let bad = |m: String| WorldError::Invalid(format!("{origin}: {m}"));
        if bytes.len() < 8 {
            return Err(bad(format!("{} bytes; a height-field file starts with two int32 sizes", bytes.len())));
        }
        let int = |i: usize| i32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
        let (nrow, ncol) = (int(0), int(4));
        let side = |n: i32| usize::try_from(n).ok().filter(|n| (2..=MAX_TERRAIN_SIDE).contains(n));
        let (Some(r), Some(c)) = (side(nrow), side(ncol)) else {
            return Err(bad(format!("sizes {nrow} x {ncol}; each side is 2 to {MAX_TERRAIN_SIDE}")));
        };
        if bytes.len() != 8 + 4 * r * c {
            return Err(bad(format!("{} bytes; {r} x {c} samples need {}", bytes.len(), 8 + 4 * r * c)));
        }
        let data = bytes[8..].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
        Terrain::new(r, c, data).map_err(|e| bad(e.to_string()))
    }
}

/// Refuses a side out of 2..=[`MAX_TERRAIN_SIDE`], naming it, before anything is allocated.
fn check_sides(nrow: usize, ncol: usize) -> Result<(), WorldError> {
    for (what, n) in [("rows", nrow), ("columns", ncol)] {
        if !(2..=MAX_TERRAIN_SIDE).contains(&n) {
            return Err(WorldError::Invalid(format!("a terrain has {n} {what}; it needs 2 to {MAX_TERRAIN_SIDE}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_terrains_are_seeded_span_zero_to_one_and_differ_by_kind() {
        let mut seen = Vec::new();
        for kind in TerrainKind::ALL {
            let a = Terrain::generate(kind, 65, 81, 7).unwrap();
            assert_eq!(a, Terrain::generate(kind, 65, 81, 7).unwrap(), "{kind:?}: bit for bit");
            assert_ne!(a, Terrain::generate(kind, 65, 81, 8).unwrap(), "{kind:?}: the seed matters");
            let lo = a.data().iter().copied().fold(f32::INFINITY, f32::min);
            let hi = a.data().iter().copied().fold(f32::NEG_INFINITY, f32::max);
            assert_eq!((lo, hi), (0.0, 1.0), "{kind:?}");
            assert_eq!(TerrainKind::from_name(kind.name()).unwrap(), kind);
            seen.push(a);
        }
        for i in 0..seen.len() {
            for j in i + 1..seen.len() {
                assert_ne!(seen[i], seen[j]);
            }
        }
        let e = TerrainKind::from_name("dunes").unwrap_err().to_string();
        assert!(e.contains("\"dunes\"") && e.contains("hills, ridge, valley, bumps"), "{e}");
    }

    #[test]
    fn the_ridge_is_high_across_the_middle_and_its_pass_is_lower() {
        let t = Terrain::generate(TerrainKind::Ridge, 101, 101, 3).unwrap();
        // along each column the highest sample lies near the middle row (the meandering line)
        let crest: Vec<(usize, f32)> = (0..101)
            .map(|c| (0..101).map(|r| (r, t.sample(r, c))).fold((0, -1.0), |b, x| if x.1 > b.1 { x } else { b }))
            .collect();
        assert!(crest.iter().all(|&(r, _)| (30..=70).contains(&r)), "{crest:?}");
        let lowest = crest.iter().map(|c| c.1).fold(f32::INFINITY, f32::min);
        let highest = crest.iter().map(|c| c.1).fold(f32::NEG_INFINITY, f32::max);
        assert!(lowest < 0.6 * highest, "the pass: {lowest} against a crest of {highest}");
    }

    #[test]
    fn the_mujoco_file_round_trips_and_bad_files_are_named() {
        let t = Terrain::generate(TerrainKind::Valley, 9, 12, 1).unwrap();
        let bytes = t.to_mujoco_hfield();
        assert_eq!(bytes.len(), 8 + 4 * 9 * 12);
        assert_eq!(Terrain::from_mujoco_hfield(&bytes, "v.bin").unwrap(), t);
        let e = Terrain::from_mujoco_hfield(&bytes[..20], "v.bin").unwrap_err().to_string();
        assert!(e.contains("v.bin") && e.contains("20 bytes"), "{e}");
        let mut huge = bytes.clone();
        huge[..4].copy_from_slice(&100_000i32.to_le_bytes());
        let e = Terrain::from_mujoco_hfield(&huge, "v.bin").unwrap_err().to_string();
        assert!(e.contains("100000 x 12"), "{e}");
        let mut nan = bytes;
        nan[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
        let e = Terrain::from_mujoco_hfield(&nan, "v.bin").unwrap_err().to_string();
        assert!(e.contains("row 0, column 0 is NaN"), "{e}");
    }

    #[test]
    fn an_image_reads_black_low_white_high_with_its_top_row_north() {
        // a 3 x 2 ASCII PGM: top row white, bottom row black
        let pgm = b"P2\n3 2\n255\n255 255 255\n0 0 0\n";
        let t = Terrain::from_image_bytes(pgm, "t.pgm").unwrap();
        assert_eq!((t.nrow(), t.ncol()), (2, 3));
        assert_eq!(t.sample(0, 0), 0.0, "row 0 is the low y: the image's bottom row");
        assert_eq!(t.sample(1, 2), 1.0);
    }
}
