//! # tread-pictures
//!
//! PNG pictures a person can look at: obstacle maps with their medial axis and local-goal field
//! (arrows), h\* heat maps, and cost maps with their Theta\* field. A [`Canvas`] maps world metres
//! to pixels (y up) and draws with anti-aliasing through tiny-skia.
//!
//! ```no_run
//! use tread_world::{citygen, MedialAxisField, MedialAxisParams};
//! let grid = citygen::generate(&citygen::CityParams::default(), 1, 1.0);
//! let field = MedialAxisField::new(&grid, (60.5, 60.5), MedialAxisParams::default()).unwrap();
//! tread_pictures::medial_axis_picture(&grid, &field, 6, 1024).save("field.png").unwrap();
//! ```

use std::path::Path;

mod view3d;
pub use view3d::{scene_3d_picture, Camera, Scene3d};

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};
use tread_core::{Footprint, Pose2};
use tread_world::{CostField, CostMap, MedialAxisField, OccupancyGrid};

/// A picture could not be made or written.
#[derive(Debug, thiserror::Error)]
pub enum PictureError {
    /// The requested size is zero or too large.
    #[error("cannot make a {0}x{1} picture")]
    Size(u32, u32),
    /// Writing the PNG failed.
    #[error("{path}: {message}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
}

/// An RGBA picture of a world rectangle, `px_per_m` pixels per metre, y up.
pub struct Canvas {
    pixmap: Pixmap,
    px_per_m: f32,
    height_m: f32,
}

/// An sRGB colour with alpha.
pub type Rgba = [u8; 4];

fn paint(c: Rgba) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c[0], c[1], c[2], c[3]));
    p.anti_alias = true;
    p
}

impl Canvas {
    /// A white canvas covering `[0, width_m] × [0, height_m]` at `px_per_m`.
    ///
    /// # Errors
    /// [`PictureError::Size`] if the picture would be empty or above 16k pixels a side.
    pub fn new(width_m: f64, height_m: f64, px_per_m: f64) -> Result<Self, PictureError> {
        let (w, h) = ((width_m * px_per_m).ceil() as u32, (height_m * px_per_m).ceil() as u32);
        if w == 0 || h == 0 || w > 16384 || h > 16384 {
            return Err(PictureError::Size(w, h));
        }
        let mut pixmap = Pixmap::new(w, h).ok_or(PictureError::Size(w, h))?;
        pixmap.fill(Color::WHITE);
        Ok(Canvas { pixmap, px_per_m: px_per_m as f32, height_m: height_m as f32 })
    }

    /// Picture size in pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.pixmap.width(), self.pixmap.height())
    }

    fn px(&self, x: f64, y: f64) -> (f32, f32) {
        (x as f32 * self.px_per_m, (self.height_m - y as f32) * self.px_per_m)
    }

    /// Fills the axis-aligned world rectangle `[x0, x1] × [y0, y1]`.
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgba) {
        let (a, b) = (self.px(x0, y1), self.px(x1, y0));
        if let Some(r) = Rect::from_ltrb(a.0, a.1, b.0, b.1) {
            let mut p = paint(c);
            p.anti_alias = false;
            self.pixmap.fill_rect(r, &p, Transform::identity(), None);
        }
    }

    /// A polyline through world points.
    pub fn polyline(&mut self, pts: &[(f64, f64)], width_px: f32, c: Rgba) {
        if pts.len() < 2 {
            return;
        }
        let mut pb = PathBuilder::new();
        let p0 = self.px(pts[0].0, pts[0].1);
        pb.move_to(p0.0, p0.1);
        for &(x, y) in &pts[1..] {
            let p = self.px(x, y);
            pb.line_to(p.0, p.1);
        }
        if let Some(path) = pb.finish() {
            let stroke = Stroke { width: width_px, ..Stroke::default() };
            self.pixmap.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
        }
    }

    /// A filled (or outlined, with `outline_px`) polygon.
    pub fn polygon(&mut self, pts: &[(f64, f64)], fill: Option<Rgba>, outline: Option<(f32, Rgba)>) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in pts.iter().enumerate() {
            let p = self.px(x, y);
            if i == 0 {
                pb.move_to(p.0, p.1)
            } else {
                pb.line_to(p.0, p.1)
            }
        }
        pb.close();
        let Some(path) = pb.finish() else { return };
        if let Some(c) = fill {
            self.pixmap.fill_path(&path, &paint(c), FillRule::Winding, Transform::identity(), None);
        }
        if let Some((w, c)) = outline {
            let stroke = Stroke { width: w, ..Stroke::default() };
            self.pixmap.stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
        }
    }

    /// A filled disk of radius `r_px` pixels at a world point.
    pub fn dot(&mut self, x: f64, y: f64, r_px: f32, c: Rgba) {
        let p = self.px(x, y);
        if let Some(path) = PathBuilder::from_circle(p.0, p.1, r_px) {
            self.pixmap.fill_path(&path, &paint(c), FillRule::Winding, Transform::identity(), None);
        }
    }

    /// An arrow from `a` to `b` (world) with a head of `head_px`.
    pub fn arrow(&mut self, a: (f64, f64), b: (f64, f64), width_px: f32, head_px: f32, c: Rgba) {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = dx.hypot(dy);
        if len * f64::from(self.px_per_m) < 0.5 {
            return; // shorter than a pixel
        }
        self.polyline(&[a, b], width_px, c);
        let h = f64::from(head_px / self.px_per_m).min(0.5 * len);
        let (ux, uy) = (dx / len, dy / len);
        let left = (b.0 - h * ux - 0.5 * h * uy, b.1 - h * uy + 0.5 * h * ux);
        let right = (b.0 - h * ux + 0.5 * h * uy, b.1 - h * uy - 0.5 * h * ux);
        self.polygon(&[b, left, right], Some(c), None);
    }

    /// The robot's footprint at a pose.
    pub fn footprint(&mut self, fp: &Footprint, pose: &Pose2, fill: Option<Rgba>, outline: Rgba) {
        let pts: Vec<(f64, f64)> = fp
            .vertices()
            .iter()
            .map(|v| {
                let w = pose.world_from_body(*v);
                (w[0], w[1])
            })
            .collect();
        self.polygon(&pts, fill, Some((1.0, outline)));
    }

    /// Draws blocked cells in `c`: each row's runs of blocked cells as one rectangle, its edges
    /// on whole pixels, so that cells smaller than a few pixels leave no seams between them.
    pub fn obstacles(&mut self, grid: &OccupancyGrid, c: Rgba) {
        let f = *grid.frame();
        let r = f.resolution_m;
        let mut p = paint(c);
        p.anti_alias = false;
        for iy in 0..f.height {
            let mut ix = 0;
            while ix < f.width {
                if !grid.is_blocked(ix, iy) {
                    ix += 1;
                    continue;
                }
                let start = ix;
                while ix < f.width && grid.is_blocked(ix, iy) {
                    ix += 1;
                }
                let (a, b) = (self.px(start as f64 * r, (iy + 1) as f64 * r), self.px(ix as f64 * r, iy as f64 * r));
                let (l, t, rr, bb) = (a.0.round(), a.1.round(), b.0.round(), b.1.round());
                if let Some(rect) = Rect::from_ltrb(l, t, rr.max(l + 1.0), bb.max(t + 1.0)) {
                    self.pixmap.fill_rect(rect, &p, Transform::identity(), None);
                }
            }
        }
    }

    /// Writes the picture as PNG.
    ///
    /// # Errors
    /// [`PictureError::Write`].
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), PictureError> {
        let path = path.as_ref();
        self.pixmap
            .save_png(path)
            .map_err(|e| PictureError::Write { path: path.display().to_string(), message: e.to_string() })
    }

    /// The picture's RGBA pixel at `(px, py)` (row 0 at the top).
    pub fn pixel(&self, px: u32, py: u32) -> Option<Rgba> {
        self.pixmap.pixel(px, py).map(|p| {
            let c = p.demultiply();
            [c.red(), c.green(), c.blue(), c.alpha()]
        })
    }
}

/// A perceptual-ish colour ramp (dark blue → teal → yellow) for t ∈ [0, 1].
pub fn ramp(t: f64) -> Rgba {
    const STOPS: [[f64; 3]; 5] =
        [[48.0, 18.0, 59.0], [40.0, 120.0, 142.0], [53.0, 183.0, 121.0], [180.0, 222.0, 44.0], [253.0, 231.0, 37.0]];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f64;
    let c: Vec<u8> = (0..3).map(|k| (STOPS[i][k] + f * (STOPS[i + 1][k] - STOPS[i][k])).round() as u8).collect();
    [c[0], c[1], c[2], 255]
}

const OBSTACLE: Rgba = [40, 40, 48, 255];
const MEDIAL: Rgba = [220, 60, 60, 255];
const ARROW: Rgba = [30, 90, 200, 230];
const GOAL: Rgba = [30, 170, 60, 255];

fn pixels_per_metre(width_m: f64, height_m: f64, max_px: u32) -> f64 {
    (f64::from(max_px.max(16)) / width_m.max(height_m)).clamp(0.25, 64.0)
}

/// The map, its medial axis (red), the local-goal field as arrows from every `stride`-th cell
/// (blue; each points at φ(p)), and the goal (green); the longer side is `max_px` pixels.
pub fn medial_axis_picture(grid: &OccupancyGrid, field: &MedialAxisField, stride: usize, max_px: u32) -> Canvas {
    let f = *grid.frame();
    let (w, h) = f.extent_m();
    let mut c = Canvas::new(w, h, pixels_per_metre(w, h, max_px)).expect("map has a size");
    c.obstacles(grid, OBSTACLE);
    let r = f.resolution_m;
    for i in 0..f.len() {
        if field.is_medial(i) {
            let (ix, iy) = f.coords(i);
            c.rect(ix as f64 * r, iy as f64 * r, (ix + 1) as f64 * r, (iy + 1) as f64 * r, MEDIAL);
        }
    }
    let stride = stride.max(1);
    for iy in (0..f.height).step_by(stride) {
        for ix in (0..f.width).step_by(stride) {
            let p = f.center(ix, iy);
            if let Some(l) = field.local_goal(p.0, p.1) {
                // drawn at a fixed length along U so the picture stays readable
                let len = (1.5 * stride as f64 * r).min((l.x - p.0).hypot(l.y - p.1));
                let b = (p.0 + len * l.theta.cos(), p.1 + len * l.theta.sin());
                c.arrow(p, b, 1.2, 4.0, ARROW);
            }
        }
    }
    let g = field.goal();
    c.dot(g.0, g.1, 6.0, GOAL);
    c
}

/// h\* of a medial-axis field as a heat map (near = dark, far = bright; unreachable grey).
pub fn h_star_picture(grid: &OccupancyGrid, field: &MedialAxisField, max_px: u32) -> Canvas {
    let f = *grid.frame();
    let (w, h) = f.extent_m();
    let mut c = Canvas::new(w, h, pixels_per_metre(w, h, max_px)).expect("map has a size");
    let max = (0..f.len()).map(|i| field.h_cell(i)).filter(|v| v.is_finite()).fold(0.0, f64::max).max(1e-9);
    let r = f.resolution_m;
    for i in 0..f.len() {
        let (ix, iy) = f.coords(i);
        let v = field.h_cell(i);
        let col = if grid.cells()[i] {
            OBSTACLE
        } else if v.is_finite() {
            ramp(v / max)
        } else {
            [170, 170, 170, 255]
        };
        c.rect(ix as f64 * r, iy as f64 * r, (ix + 1) as f64 * r, (iy + 1) as f64 * r, col);
    }
    let g = field.goal();
    c.dot(g.0, g.1, 6.0, [255, 255, 255, 255]);
    c
}

/// A cost map (c_tv as the colour ramp; impassable cells dark) with its Theta\* field's arrows
/// from every `stride`-th cell, each pointing at its successor.
pub fn cost_map_picture(map: &CostMap, field: Option<&CostField>, stride: usize, max_px: u32) -> Canvas {
    let f = *map.frame();
    let (w, h) = f.extent_m();
    let mut c = Canvas::new(w, h, pixels_per_metre(w, h, max_px)).expect("map has a size");
    let r = f.resolution_m;
    for i in 0..f.len() {
        let (ix, iy) = f.coords(i);
        let v = f64::from(map.costs()[i]);
        let col = if v >= 1.0 { OBSTACLE } else { ramp(v) };
        c.rect(ix as f64 * r, iy as f64 * r, (ix + 1) as f64 * r, (iy + 1) as f64 * r, col);
    }
    if let Some(field) = field {
        for iy in (0..f.height).step_by(stride.max(1)) {
            for ix in (0..f.width).step_by(stride.max(1)) {
                let p = f.center(ix, iy);
                if let Some(q) = field.local_goal(p.0, p.1) {
                    let d = (q.0 - p.0).hypot(q.1 - p.1);
                    if d > 0.0 {
                        let len = d.min(1.5 * stride as f64 * r);
                        let b = (p.0 + (q.0 - p.0) / d * len, p.1 + (q.1 - p.1) / d * len);
                        c.arrow(p, b, 1.2, 4.0, [255, 255, 255, 220]);
                    }
                }
            }
        }
        let g = field.goal();
        c.dot(g.0, g.1, 6.0, [255, 60, 60, 255]);
    }
    c
}

/// What a planning picture is drawn over.
pub enum Background<'a> {
    /// An obstacle map, with the medial axis if given.
    Obstacles(&'a OccupancyGrid, Option<&'a MedialAxisField>),
    /// A cost map.
    Costs(&'a CostMap),
    /// A terrain scene: its grid (obstacles and the cells too steep to stand on, dark), each
    /// cell's ground height (m, `frame.index` order; shaded from light low to dark high) and
    /// whether a friction patch covers it (blue).
    Terrain {
        /// The planner's grid.
        grid: &'a OccupancyGrid,
        /// Ground height per cell (m).
        heights: &'a [f64],
        /// Cells under a friction patch.
        patch: &'a [bool],
    },
}

/// A planning run: the map, the tree's edges (thin), the solution's path (thick red) with the
/// footprint drawn along it, the start (green footprint) and the goal disk (green ring).
pub fn plan_picture(
    background: Background<'_>,
    tree: &tread_plan::Tree,
    solution: Option<&[Pose2]>,
    footprint: &Footprint,
    goal: &tread_plan::GoalRegion,
    max_px: u32,
) -> Canvas {
    let frame = match &background {
        Background::Obstacles(g, _) | Background::Terrain { grid: g, .. } => *g.frame(),
        Background::Costs(m) => *m.frame(),
    };
    let (w, h) = frame.extent_m();
    let mut c = Canvas::new(w, h, pixels_per_metre(w, h, max_px)).expect("map has a size");
    let r = frame.resolution_m;
    match background {
        Background::Obstacles(g, field) => {
            c.obstacles(g, OBSTACLE);
            if let Some(field) = field {
                for i in 0..frame.len() {
                    if field.is_medial(i) {
                        let (ix, iy) = frame.coords(i);
                        c.rect(
                            ix as f64 * r,
                            iy as f64 * r,
                            (ix + 1) as f64 * r,
                            (iy + 1) as f64 * r,
                            [240, 200, 200, 255],
                        );
                    }
                }
            }
        }
        Background::Costs(m) => {
            for i in 0..frame.len() {
                let (ix, iy) = frame.coords(i);
                let v = f64::from(m.costs()[i]);
                let col = if v >= 1.0 { OBSTACLE } else { ramp(v) };
                c.rect(ix as f64 * r, iy as f64 * r, (ix + 1) as f64 * r, (iy + 1) as f64 * r, col);
            }
        }
        Background::Terrain { grid, heights, patch } => {
            let top = heights.iter().copied().fold(0.0f64, f64::max).max(1e-9);
            for i in 0..frame.len() {
                let (ix, iy) = frame.coords(i);
                let t = (heights.get(i).copied().unwrap_or(0.0) / top).clamp(0.0, 1.0);
                let shade = |lo: u8, hi: u8| (f64::from(lo) + (f64::from(hi) - f64::from(lo)) * t).round() as u8;
                let col = if grid.cells()[i] {
                    [90, 70, 60, 255]
                } else if patch.get(i).copied().unwrap_or(false) {
                    [shade(150, 80), shade(185, 110), shade(235, 170), 255]
                } else {
                    [shade(236, 120), shade(230, 100), shade(205, 70), 255]
                };
                c.rect(ix as f64 * r, iy as f64 * r, (ix + 1) as f64 * r, (iy + 1) as f64 * r, col);
            }
        }
    }
    let mut pts = Vec::new();
    for (id, _) in tree.nodes() {
        pts.clear();
        pts.extend(tree.edge_poses(id).iter().map(|p| (f64::from(p[0]), f64::from(p[1]))));
        c.polyline(&pts, 0.8, [70, 110, 170, 150]);
    }
    let ring: Vec<(f64, f64)> = (0..=48)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 48.0;
            (goal.x + goal.radius_m * a.cos(), goal.y + goal.radius_m * a.sin())
        })
        .collect();
    c.polyline(&ring, 2.5, GOAL);
    if let Some((_, root)) = tree.nodes().next() {
        c.footprint(footprint, &root.pose, Some([60, 200, 90, 200]), GOAL);
    }
    if let Some(path) = solution {
        let every = (path.len() / 25).max(1);
        for p in path.iter().step_by(every) {
            c.footprint(footprint, p, None, [200, 40, 40, 200]);
        }
        let line: Vec<(f64, f64)> = path.iter().map(|p| (p.x, p.y)).collect();
        c.polyline(&line, 2.5, [210, 30, 30, 255]);
    }
    c
}
