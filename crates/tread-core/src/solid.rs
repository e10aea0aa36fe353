//! Solids: the geoms of a robot or a scene as 3D shapes with poses, for the 3D views (rerun
//! recordings and pictures). Pure data: `tread-systems` fills them from MuJoCo.

/// A primitive shape in its own frame. Axial shapes (cylinder, capsule) lie along the local z
/// axis, centred on the origin (MuJoCo's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolidShape {
    /// A box of half-sizes along x, y, z.
    Box {
        /// Half-sizes.
        half: [f64; 3],
    },
    /// A cylinder with flat caps.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half of the length along z.
        half_length: f64,
    },
    /// A capsule (a cylinder with hemispherical caps; the half-length excludes the caps).
    Capsule {
        /// Radius.
        radius: f64,
        /// Half of the cylinder part's length along z.
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// A named solid with its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Name (the geom's, or `geom<index>`).
    pub name: String,
    /// Shape.
    pub shape: SolidShape,
    /// Colour, RGBA in 0..1.
    pub rgba: [f32; 4],
}

/// A rigid pose in 3D: world point = `rot` · local point + `pos`, with `rot` row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose3 {
    /// Position (m).
    pub pos: [f64; 3],
    /// Rotation, row-major (MuJoCo's `xmat` layout).
    pub rot: [f64; 9],
}

impl Pose3 {
    /// The identity pose.
    pub const IDENTITY: Pose3 = Pose3 { pos: [0.0; 3], rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] };

    /// The world coordinates of a point given in the solid's frame.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        [
            r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + self.pos[0],
            r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + self.pos[1],
            r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + self.pos[2],
        ]
    }

    /// The world direction of a vector given in the solid's frame.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        [
            r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
            r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
        ]
    }

    /// The rotation's columns (the local axes in world coordinates).
    pub fn columns(&self) -> [[f64; 3]; 3] {
        let r = &self.rot;
        [[r[0], r[3], r[6]], [r[1], r[4], r[7]], [r[2], r[5], r[8]]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_about_z_maps_x_to_y() {
        // rotation by +90° about z: x → y, y → -x
        let p = Pose3 { pos: [1.0, 2.0, 3.0], rot: [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0] };
        assert_eq!(p.apply([1.0, 0.0, 0.0]), [1.0, 3.0, 3.0]);
        assert_eq!(p.apply([0.0, 1.0, 0.0]), [0.0, 2.0, 3.0]);
        assert_eq!(p.rotate([0.0, 0.0, 2.0]), [0.0, 0.0, 2.0]);
        assert_eq!(p.columns()[0], [0.0, 1.0, 0.0]);
        assert_eq!(Pose3::IDENTITY.apply([4.0, 5.0, 6.0]), [4.0, 5.0, 6.0]);
    }
}

/// Ground heights sampled on a regular grid, for pictures and recordings of terrain: sample
/// (i, j) stands at (`x0` + i·`step`, `y0` + j·`step`), `heights[j * nx + i]` (m).
#[derive(Debug, Clone, PartialEq)]
pub struct HeightGrid {
    /// x of the first column (m).
    pub x0: f64,
    /// y of the first row (m).
    pub y0: f64,
    /// Spacing of the samples (m).
    pub step: f64,
    /// Samples along x.
    pub nx: usize,
    /// Samples along y.
    pub ny: usize,
    /// The heights, row by row (y), `nx` per row.
    pub heights: Vec<f64>,
}

impl HeightGrid {
    /// Samples `height` over `[x0, y0, x1, y1]` every `step` m from (x0, y0), until the extent is
    /// covered (the last row and column reach x1 and y1 or a little past them; at least 2 × 2).
    /// `None`, before anything is allocated, for a step that is not finite and > 0, an extent that
    /// is not finite or is empty, or more than [`HeightGrid::MAX_SAMPLES`] samples.
    pub fn sample(extent: [f64; 4], step: f64, height: impl Fn(f64, f64) -> f64) -> Option<HeightGrid> {
        let [x0, y0, x1, y1] = extent;
        if !(step.is_finite() && step > 0.0 && extent.iter().all(|v| v.is_finite()) && x1 > x0 && y1 > y0) {
            return None;
        }
        let n = |len: f64| (len / step).ceil().max(1.0) + 1.0;
        let (nx, ny) = (n(x1 - x0), n(y1 - y0));
        if nx * ny > Self::MAX_SAMPLES as f64 {
            return None;
        }
        let (nx, ny) = (nx as usize, ny as usize);
        let heights = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (x0 + i as f64 * step, y0 + j as f64 * step)))
            .map(|(x, y)| height(x, y))
            .collect();
        Some(HeightGrid { x0, y0, step, nx, ny, heights })
    }

    /// The most samples [`HeightGrid::sample`] takes (4 Mi: 32 MiB of heights).
    pub const MAX_SAMPLES: usize = 1 << 22;

    /// The sample (i, j) as a point (x, y, z).
    pub fn vertex(&self, i: usize, j: usize) -> [f64; 3] {
        [self.x0 + i as f64 * self.step, self.y0 + j as f64 * self.step, self.heights[j * self.nx + i]]
    }

    /// The height at (x, y), bilinear between the samples (clamped to the grid's edge).
    pub fn height_at(&self, x: f64, y: f64) -> f64 {
        let u = ((x - self.x0) / self.step).clamp(0.0, (self.nx - 1) as f64);
        let v = ((y - self.y0) / self.step).clamp(0.0, (self.ny - 1) as f64);
        let (i, j) = ((u as usize).min(self.nx.saturating_sub(2)), (v as usize).min(self.ny.saturating_sub(2)));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let h = |i: usize, j: usize| self.heights[(j.min(self.ny - 1)) * self.nx + i.min(self.nx - 1)];
        (h(i, j) * (1.0 - fu) + h(i + 1, j) * fu) * (1.0 - fv) + (h(i, j + 1) * (1.0 - fu) + h(i + 1, j + 1) * fu) * fv
    }

    /// The lowest and highest sample.
    pub fn range(&self) -> (f64, f64) {
        self.heights.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &h| (lo.min(h), hi.max(h)))
    }

    /// The colour (RGBA in [0, 1]) the 3D views give height `z` of a ground whose samples span
    /// `range` ([`HeightGrid::range`]): green at the lowest, brown at the highest.
    pub fn tint(z: f64, range: (f64, f64)) -> [f32; 4] {
        let (lo, hi) = range;
        let t = ((z - lo) / (hi - lo).max(1e-9)).clamp(0.0, 1.0) as f32;
        [0.47 + 0.12 * t, 0.63 - 0.16 * t, 0.39 - 0.08 * t, 1.0]
    }
}

#[cfg(test)]
mod height_grid_tests {
    use super::HeightGrid;

    #[test]
    fn a_sampled_plane_is_interpolated_exactly_and_clamped_at_the_edge() {
        let plane = |x: f64, y: f64| 0.5 * x - 0.25 * y + 1.0;
        let g = HeightGrid::sample([0.0, 0.0, 10.0, 4.0], 0.5, plane).unwrap();
        assert_eq!((g.nx, g.ny), (21, 9));
        for &(x, y) in &[(0.0, 0.0), (3.33, 1.7), (10.0, 4.0), (9.99, 0.01)] {
            assert!((g.height_at(x, y) - plane(x, y)).abs() < 1e-9, "{x} {y}");
        }
        assert!((g.height_at(-5.0, 2.0) - g.height_at(0.0, 2.0)).abs() < 1e-12);
        assert_eq!(g.vertex(20, 8), [10.0, 4.0, plane(10.0, 4.0)]);
        assert_eq!(g.range(), (0.0, 6.0));
        // an extent that is not a whole number of steps is covered past its edge
        let g = HeightGrid::sample([0.0, 0.0, 1.0, 1.0], 0.3, plane).unwrap();
        assert_eq!((g.nx, g.ny), (5, 5));
        assert!(g.vertex(4, 4)[0] >= 1.0);
        // nothing is sampled from a bad step or extent, or past the limit
        for step in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(HeightGrid::sample([0.0, 0.0, 1.0, 1.0], step, plane).is_none(), "{step}");
        }
        assert!(HeightGrid::sample([0.0, 0.0, f64::INFINITY, 1.0], 0.5, plane).is_none());
        assert!(HeightGrid::sample([0.0, 0.0, 0.0, 1.0], 0.5, plane).is_none());
        assert!(HeightGrid::sample([0.0, 0.0, 1e6, 1e6], 0.25, |_, _| unreachable!()).is_none());
    }
}
