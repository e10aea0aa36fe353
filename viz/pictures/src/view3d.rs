//! A 3D picture of a MuJoCo scene: an orthographic view from above and to the side, drawn with
//! the painter's algorithm (faces sorted far to near, back faces culled, Lambert shading). The
//! floor shows the workspace's 1 m grid (a terrain its shaded surface instead), the tree
//! projected on it and the solution's trace; the obstacles and the robot's bodies at instants
//! along the solution stand on it.

use tread_core::{HeightGrid, Pose2, Pose3, Solid, SolidShape};

use crate::{Canvas, Rgba};

/// An orthographic camera: looks at the scene from `azimuth_deg` (measured from +x toward +y,
/// where the camera stands) and `elevation_deg` above the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    right: [f64; 3],
    up: [f64; 3],
    toward_camera: [f64; 3],
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl Camera {
    /// A camera at the given azimuth and elevation (degrees).
    pub fn new(azimuth_deg: f64, elevation_deg: f64) -> Camera {
        let (sa, ca) = azimuth_deg.to_radians().sin_cos();
        let (se, ce) = elevation_deg.to_radians().sin_cos();
        Camera { toward_camera: [ce * ca, ce * sa, se], right: [-sa, ca, 0.0], up: [-se * ca, -se * sa, ce] }
    }

    /// Image-plane coordinates (m; x right, y up) of a world point.
    pub fn project(&self, p: [f64; 3]) -> (f64, f64) {
        (dot(p, self.right), dot(p, self.up))
    }

    /// Distance toward the camera (larger is nearer).
    pub fn depth(&self, p: [f64; 3]) -> f64 {
        dot(p, self.toward_camera)
    }
}

impl Default for Camera {
    /// From the south-south-west, 45° up.
    fn default() -> Camera {
        Camera::new(250.0, 45.0)
    }
}

/// What a 3D scene picture shows.
#[derive(Debug, Clone, Copy)]
pub struct Scene3d<'a> {
    /// The floor's extent `[x0, y0, x1, y1]` (m).
    pub workspace: [f64; 4],
    /// The obstacles at their poses.
    pub obstacles: &'a [(Solid, Pose3)],
    /// The robot's solids.
    pub robot: &'a [Solid],
    /// The robot's solids posed at instants along the solution (in `robot`'s order); the last
    /// is drawn opaque, the others translucent.
    pub snapshots: &'a [Vec<Pose3>],
    /// The tree, projected on the floor.
    pub tree: Option<&'a tread_plan::Tree>,
    /// The solution's poses, traced on the floor.
    pub solution: Option<&'a [Pose2]>,
    /// The goal disk (x, y, radius).
    pub goal: Option<(f64, f64, f64)>,
    /// A terrain's heights (`None`: the flat floor).
    pub ground: Option<&'a HeightGrid>,
}

/// The terrain's quads, shaded by their slope toward the light and tinted by height (green low,
/// brown high), far to near.
fn ground_faces(cam: &Camera, g: &HeightGrid) -> Vec<Face> {
    let range = g.range();
    let mut out = Vec::with_capacity((g.nx - 1) * (g.ny - 1));
    for j in 0..g.ny - 1 {
        for i in 0..g.nx - 1 {
            let q = [g.vertex(i, j), g.vertex(i + 1, j), g.vertex(i + 1, j + 1), g.vertex(i, j + 1)];
            // the quad's normal from its diagonals
            let (a, b) = (
                [q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]],
                [q[3][0] - q[1][0], q[3][1] - q[1][1], q[3][2] - q[1][2]],
            );
            let n = [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
            let len = dot(n, n).sqrt().max(1e-12);
            let n = n.map(|v| v / len);
            let rgba = HeightGrid::tint(q.iter().map(|v| v[2]).sum::<f64>() / 4.0, range);
            let depth = q.iter().map(|&v| cam.depth(v)).sum::<f64>() / 4.0;
            out.push(Face { depth, pts: q.iter().map(|&v| cam.project(v)).collect(), fill: shade(rgba, n, 255) });
        }
    }
    out.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    out
}

struct Face {
    depth: f64,
    pts: Vec<(f64, f64)>,
    fill: Rgba,
}

const LIGHT: [f64; 3] = [0.32, 0.45, 0.83];

fn shade(rgba: [f32; 4], normal: [f64; 3], alpha: u8) -> Rgba {
    let k = 0.45 + 0.55 * dot(normal, LIGHT).max(0.0);
    let c = |v: f32| ((f64::from(v.clamp(0.0, 1.0)) * k) * 255.0).round() as u8;
    [c(rgba[0]), c(rgba[1]), c(rgba[2]), alpha]
}

/// Appends the visible faces of a solid at a pose.
fn faces(cam: &Camera, s: &Solid, pose: &Pose3, alpha: u8, out: &mut Vec<Face>) {
    let mut face = |corners: &[[f64; 3]], normal_local: [f64; 3]| {
        let n = pose.rotate(normal_local);
        if dot(n, cam.toward_camera) <= 0.0 {
            return; // back face
        }
        let world: Vec<[f64; 3]> = corners.iter().map(|&c| pose.apply(c)).collect();
        let depth = world.iter().map(|&w| cam.depth(w)).sum::<f64>() / world.len() as f64;
        out.push(Face { depth, pts: world.iter().map(|&w| cam.project(w)).collect(), fill: shade(s.rgba, n, alpha) });
    };
    const N: usize = 24;
    let ring = |r: f64, z: f64| -> Vec<[f64; 3]> {
        (0..N)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / N as f64;
                [r * a.cos(), r * a.sin(), z]
            })
            .collect()
    };
    match s.shape {
        SolidShape::Box { half: [hx, hy, hz] } => {
            for axis in 0..3 {
                for sign in [-1.0, 1.0] {
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    let h = [hx, hy, hz];
                    let corner = |a: f64, b: f64| {
                        let mut c = [0.0; 3];
                        c[axis] = sign * h[axis];
                        c[u] = a * h[u];
                        c[v] = b * h[v];
                        c
                    };
                    let mut n = [0.0; 3];
                    n[axis] = sign;
                    face(&[corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)], n);
                }
            }
        }
        SolidShape::Cylinder { radius, half_length } | SolidShape::Capsule { radius, half_length } => {
            let (bottom, top) = (ring(radius, -half_length), ring(radius, half_length));
            for k in 0..N {
                let j = (k + 1) % N;
                let a = std::f64::consts::TAU * (k as f64 + 0.5) / N as f64;
                face(&[bottom[k], bottom[j], top[j], top[k]], [a.cos(), a.sin(), 0.0]);
            }
            if matches!(s.shape, SolidShape::Cylinder { .. }) {
                face(&top, [0.0, 0.0, 1.0]);
                face(&bottom, [0.0, 0.0, -1.0]);
            } else {
                for z in [-half_length, half_length] {
                    let centre = Pose3 { pos: pose.apply([0.0, 0.0, z]), rot: pose.rot };
                    sphere(cam, s, &centre, radius, alpha, out);
                }
            }
        }
        SolidShape::Sphere { radius } => sphere(cam, s, pose, radius, alpha, out),
    }
}

/// A sphere is a disk facing the camera.
fn sphere(cam: &Camera, s: &Solid, pose: &Pose3, radius: f64, alpha: u8, out: &mut Vec<Face>) {
    let (cx, cy) = cam.project(pose.pos);
    let pts = (0..24)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 24.0;
            (cx + radius * a.cos(), cy + radius * a.sin())
        })
        .collect();
    out.push(Face { depth: cam.depth(pose.pos), pts, fill: shade(s.rgba, cam.toward_camera, alpha) });
}

/// Draws the scene with `cam`, `max_px` pixels on the longer side. Returns the canvas and the
/// map from a world point to its pixel (for tests and overlays).
pub fn scene_3d_picture(scene: &Scene3d<'_>, cam: &Camera, max_px: u32) -> (Canvas, impl Fn([f64; 3]) -> (f32, f32)) {
    let cam = *cam;
    let mut faces_out = Vec::new();
    for (s, p) in scene.obstacles {
        faces(&cam, s, p, 255, &mut faces_out);
    }
    let last = scene.snapshots.len().saturating_sub(1);
    for (i, poses) in scene.snapshots.iter().enumerate() {
        let alpha = if i == last { 255 } else { 110 };
        for (s, p) in scene.robot.iter().zip(poses) {
            faces(&cam, s, p, alpha, &mut faces_out);
        }
    }
    faces_out.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    // the picture's extent: the floor and every face
    let [x0, y0, x1, y1] = scene.workspace;
    let floor = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]];
    let ground = scene.ground.map(|g| ground_faces(&cam, g)).unwrap_or_default();
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    let all_faces = faces_out.iter().chain(&ground);
    for p in floor.iter().map(|&w| cam.project(w)).chain(all_faces.flat_map(|f| f.pts.iter().copied())) {
        lo = (lo.0.min(p.0), lo.1.min(p.1));
        hi = (hi.0.max(p.0), hi.1.max(p.1));
    }
    let margin = 0.03 * (hi.0 - lo.0).max(hi.1 - lo.1);
    let (ox, oy) = (lo.0 - margin, lo.1 - margin);
    let (w, h) = (hi.0 - lo.0 + 2.0 * margin, hi.1 - lo.1 + 2.0 * margin);
    let ppm = f64::from(max_px) / w.max(h);
    let mut c = Canvas::new(w, h, ppm).expect("a scene has an extent");
    let to_canvas = move |p: (f64, f64)| (p.0 - ox, p.1 - oy);
    // on the floor, or 2 cm above the terrain
    let on_floor = |x: f64, y: f64| {
        let z = scene.ground.map_or(0.0, |g| g.height_at(x, y) + 0.02);
        to_canvas(cam.project([x, y, z]))
    };
    if ground.is_empty() {
        c.polygon(
            &floor.map(|f| to_canvas(cam.project(f))),
            Some([236, 236, 232, 255]),
            Some((1.5, [150, 150, 150, 255])),
        );
        // 1 m grid
        let mut x = x0.ceil();
        while x <= x1 {
            c.polyline(&[on_floor(x, y0), on_floor(x, y1)], 0.6, [205, 205, 200, 255]);
            x += 1.0;
        }
        let mut y = y0.ceil();
        while y <= y1 {
            c.polyline(&[on_floor(x0, y), on_floor(x1, y)], 0.6, [205, 205, 200, 255]);
            y += 1.0;
        }
    }
    for f in &ground {
        let pts: Vec<(f64, f64)> = f.pts.iter().map(|&p| to_canvas(p)).collect();
        c.polygon(&pts, Some(f.fill), Some((0.3, f.fill)));
    }
    if let Some(tree) = scene.tree {
        let mut pts = Vec::new();
        for (id, _) in tree.nodes() {
            pts.clear();
            pts.extend(tree.edge_poses(id).iter().map(|p| on_floor(f64::from(p[0]), f64::from(p[1]))));
            c.polyline(&pts, 0.8, [70, 110, 170, 170]);
        }
    }
    if let Some((gx, gy, r)) = scene.goal {
        let ring: Vec<(f64, f64)> = (0..=48)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 48.0;
                on_floor(gx + r * a.cos(), gy + r * a.sin())
            })
            .collect();
        c.polyline(&ring, 2.5, [30, 170, 60, 255]);
    }
    if let Some(path) = scene.solution {
        let line: Vec<(f64, f64)> = path.iter().map(|p| on_floor(p.x, p.y)).collect();
        c.polyline(&line, 2.5, [210, 30, 30, 255]);
    }
    for f in &faces_out {
        let pts: Vec<(f64, f64)> = f.pts.iter().map(|&p| to_canvas(p)).collect();
        let edge = [f.fill[0] / 2, f.fill[1] / 2, f.fill[2] / 2, f.fill[3]];
        c.polygon(&pts, Some(f.fill), Some((0.6, edge)));
    }
    let pixel = move |p: [f64; 3]| {
        let (u, v) = to_canvas(cam.project(p));
        ((u * ppm) as f32, ((h - v) * ppm) as f32)
    };
    (c, pixel)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_camera_basis_is_orthonormal_and_points_at_the_camera() {
        let cam = Camera::new(250.0, 45.0);
        for (a, b) in [(cam.right, cam.up), (cam.right, cam.toward_camera), (cam.up, cam.toward_camera)] {
            assert!(dot(a, b).abs() < 1e-12);
        }
        for v in [cam.right, cam.up, cam.toward_camera] {
            assert!((dot(v, v) - 1.0).abs() < 1e-12);
        }
        // from straight above (elevation 90°) the picture is the top view rotated: with the camera
        // at azimuth 270° (south), +x is right and +y is up
        let top = Camera::new(270.0, 90.0);
        let (u, v) = top.project([2.0, 3.0, 5.0]);
        assert!((u - 2.0).abs() < 1e-12 && (v - 3.0).abs() < 1e-12);
        // a point higher up is nearer a camera above
        assert!(top.depth([0.0, 0.0, 1.0]) > top.depth([0.0, 0.0, 0.0]));
    }

    #[test]
    fn a_box_shows_three_faces_and_a_cylinder_its_top_but_not_its_bottom() {
        let cam = Camera::default();
        let mut out = Vec::new();
        let b = Solid { name: "b".into(), shape: SolidShape::Box { half: [1.0, 1.0, 1.0] }, rgba: [1.0; 4] };
        faces(&cam, &b, &Pose3::IDENTITY, 255, &mut out);
        assert_eq!(out.len(), 3, "a camera off every axis sees three faces of a cube");
        out.clear();
        let c =
            Solid { name: "c".into(), shape: SolidShape::Cylinder { radius: 1.0, half_length: 1.0 }, rgba: [1.0; 4] };
        faces(&cam, &c, &Pose3::IDENTITY, 255, &mut out);
        // half the 24 side quads face the camera, plus the top cap
        assert_eq!(out.len(), 12 + 1);
        assert!(out.iter().any(|f| f.pts.len() == 24));
    }
}
