//! # tread-rerun
//!
//! rerun recordings (`.rrd`) of planning runs, for review off-screen: the map (an image) with its
//! medial axis and local-goal field, or a cost map; the start footprint and the goal; the tree
//! as it grows on the `iteration` timeline; and each improved solution.
//!
//! Every recording carries its layout (a blueprint, [`Layout`]): one 2D view of the plan, a tab
//! with the local-goal field, a 3D view for scenes, and the best cost over the iterations, with
//! the time cursor on the last iteration. The 2D view is in metres of the world: the map image is
//! placed and scaled onto it by a transform, and `world`'s own transform turns y up on screen.
//! A [`Recorder`] is an [`Observer`] for the planners, which know nothing of rerun.
//!
//! A MuJoCo scene adds a 3D view under `world3d` (metres, z up): the obstacles and the robot's
//! bodies as solids, the robot moving along the solution on the `sim_time` timeline, a terrain's
//! surface as a mesh, and the tree projected on the floor or the terrain
//! ([`Recorder::log_obstacles_3d`], [`Recorder::log_ground_3d`], [`Recorder::log_tree_3d`],
//! [`Recorder::log_robot_motion`]).
//!
//! Inspect a recording with the viewer from the PyPI `rerun-sdk` of the same version
//! (0.36.3): `rerun run.rrd`, or check it with `rerun rrd verify run.rrd`.

use std::path::Path;

mod blueprint;
pub use blueprint::Layout;

use re_sdk::{RecordingStream, RecordingStreamBuilder};
use re_sdk_types::archetypes::Scalars;
use re_sdk_types::archetypes::{
    Arrows2D, Boxes3D, Capsules3D, Cylinders3D, Ellipsoids3D, Image, LineStrips2D, LineStrips3D, Mesh3D, Points2D,
    Transform3D, ViewCoordinates,
};
use re_sdk_types::components::{Color, DrawOrder, FillMode, Radius};
use re_sdk_types::AsComponents;
use tread::{RunOutput, SceneViews, Setup};
use tread_core::{Footprint, HeightGrid, Pose2, Pose3, Solid, SolidShape};
use tread_plan::{EventLog, GoalRegion, NodeId, Observer, Tree};
use tread_world::{CostMap, GridFrame, MedialAxisField, OccupancyGrid};

/// A recording could not be written.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The run's scene cannot be posed for the 3D view.
    #[error(transparent)]
    Run(#[from] tread::Error),
    /// rerun refused to create or write the recording.
    #[error("rerun recording {path}: {message}")]
    Rerun {
        /// The file.
        path: String,
        /// rerun's message.
        message: String,
    },
}

/// Edges are logged in batches of this many nodes, one entity per batch.
const BATCH: usize = 100;

// Colours (RGB; the tree's with alpha), told apart on the map and from one another: the
// solution is the only red, the medial axis magenta.
const FREE: [u8; 3] = [250, 246, 235];
const OBSTACLE: [u8; 3] = [52, 56, 66];
const MEDIAL_AXIS: [u8; 3] = [200, 90, 230];
const TREE: [u8; 4] = [40, 100, 200, 150];
pub(crate) const SOLUTION: [u8; 3] = [225, 25, 25];
const QUERY: [u8; 3] = [20, 170, 60];

/// A colour of the table above.
pub(crate) fn color(c: [u8; 3]) -> Color {
    Color::from_rgb(c[0], c[1], c[2])
}

/// An RGBA colour in [0, 1] (a solid's, a ground's tint).
fn rgba_color(rgba: [f32; 4]) -> Color {
    let [r, g, b, a] = rgba.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
    Color::from_unmultiplied_rgba(r, g, b, a)
}

// Draw order in the 2D view, bottom to top.
const ORDER_MAP: f32 = -10.0;
const ORDER_FIELD: f32 = 5.0;
const ORDER_TREE: f32 = 10.0;
const ORDER_SOLUTION: f32 = 40.0;
const ORDER_QUERY: f32 = 50.0;

/// Writes one planning run to an `.rrd` file.
pub struct Recorder {
    rec: RecordingStream,
    path: String,
    frame: Option<GridFrame>,
    pending: Vec<Vec<[f32; 2]>>,
    batches: usize,
    last_iteration: u64,
    /// The first logging error, reported by `finish` (observer callbacks cannot fail).
    error: Option<String>,
}

impl Recorder {
    /// Creates (or truncates) the recording file.
    ///
    /// # Errors
    /// [`RecordError::Rerun`] if the file cannot be created.
    pub fn create(path: impl AsRef<Path>) -> Result<Self, RecordError> {
        let p = path.as_ref();
        // chunks cut by size and by our own flushes only, not by the SDK's 200 ms tick: the
        // same run gives the same chunks, so two recordings of it compare equal
        let batching = re_sdk::log::ChunkBatcherConfig { flush_tick: std::time::Duration::MAX, ..Default::default() };
        let rec = RecordingStreamBuilder::new("tread")
            .batcher_config(batching)
            .save(p)
            .map_err(|e| RecordError::Rerun { path: p.display().to_string(), message: e.to_string() })?;
        Ok(Recorder {
            rec,
            path: p.display().to_string(),
            frame: None,
            pending: Vec::new(),
            batches: 0,
            last_iteration: 0,
            error: None,
        })
    }

    fn err(&self, e: impl std::fmt::Display) -> RecordError {
        RecordError::Rerun { path: self.path.clone(), message: e.to_string() }
    }

    /// A world point (m) as the 2D view's data holds it.
    fn pt(x: f64, y: f64) -> [f32; 2] {
        [x as f32, y as f32]
    }

    /// Logs the planar world's transform (y up on screen: rerun's 2D views draw y down) and the
    /// map's `rgb` image (row 0 at the top) placed on it in metres.
    fn log_map_image(&mut self, f: GridFrame, rgb: Vec<u8>) -> Result<(), RecordError> {
        self.frame = Some(f);
        let flip = Transform3D::from_translation_mat3x3([0.0; 3], [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]);
        self.rec.log_static("world", &flip).map_err(|e| self.err(e))?;
        let r = f.resolution_m as f32;
        let place = Transform3D::from_translation_mat3x3(
            [0.0, f.height as f32 * r, 0.0],
            [[r, 0.0, 0.0], [0.0, -r, 0.0], [0.0, 0.0, 1.0]],
        );
        let image =
            Image::from_rgb24(rgb, [f.width as u32, f.height as u32]).with_draw_order(DrawOrder(ORDER_MAP.into()));
        // one log call: two would come out of the SDK's batcher as one chunk or two, so two
        // recordings of a run could differ
        let both: [&dyn AsComponents; 2] = [&place, &image];
        self.rec.log_static("world/map", &both).map_err(|e| self.err(e))
    }

    /// Logs an obstacle map as an image, with its medial axis (points) and local-goal field
    /// (arrows from every 4th cell) when given.
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_map(&mut self, grid: &OccupancyGrid, field: Option<&MedialAxisField>) -> Result<(), RecordError> {
        let f = *grid.frame();
        let mut rgb = Vec::with_capacity(f.len() * 3);
        for row in 0..f.height {
            for ix in 0..f.width {
                let c = if grid.is_blocked(ix, f.height - 1 - row) { OBSTACLE } else { FREE };
                rgb.extend_from_slice(&c);
            }
        }
        self.log_map_image(f, rgb)?;
        if let Some(field) = field {
            let mut ma = Vec::new();
            for i in 0..f.len() {
                if field.is_medial(i) {
                    let (ix, iy) = f.coords(i);
                    let c = f.center(ix, iy);
                    ma.push(Self::pt(c.0, c.1));
                }
            }
            let pts = Points2D::new(ma)
                .with_radii([Radius::new_ui_points(1.5)])
                .with_colors([color(MEDIAL_AXIS)])
                .with_draw_order(DrawOrder(ORDER_FIELD.into()));
            self.rec.log_static("world/medial_axis", &pts).map_err(|e| self.err(e))?;
            let (mut origins, mut vectors) = (Vec::new(), Vec::new());
            let longest = 3.0 * f.resolution_m;
            for iy in (0..f.height).step_by(4) {
                for ix in (0..f.width).step_by(4) {
                    let c = f.center(ix, iy);
                    if let Some(l) = field.local_goal(c.0, c.1) {
                        let (dx, dy) = (l.x - c.0, l.y - c.1);
                        let len = dx.hypot(dy).max(1e-9);
                        let s = len.min(longest) / len;
                        origins.push(Self::pt(c.0, c.1));
                        vectors.push(Self::pt(dx * s, dy * s));
                    }
                }
            }
            let arrows = Arrows2D::from_vectors(vectors)
                .with_origins(origins)
                .with_radii([Radius::new_ui_points(0.75)])
                .with_colors([Color::from_rgb(30, 90, 200)])
                .with_draw_order(DrawOrder(ORDER_FIELD.into()));
            self.rec.log_static("world/field", &arrows).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// Logs a cost map as an image (c_tv on the same colour ramp as the PNG pictures).
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_cost_map(&mut self, map: &CostMap) -> Result<(), RecordError> {
        let f = *map.frame();
        let mut rgb = Vec::with_capacity(f.len() * 3);
        for row in 0..f.height {
            for ix in 0..f.width {
                let c = tread_pictures::ramp(map.cost(ix, f.height - 1 - row));
                rgb.extend_from_slice(&c[..3]);
            }
        }
        self.log_map_image(f, rgb)
    }

    /// Logs the layout the recording opens with ([`Layout`]), framed on the map: call it after
    /// [`Recorder::log_map`] or [`Recorder::log_cost_map`]. [`Recorder::log_run`] sends it.
    ///
    /// # Errors
    /// [`RecordError::Rerun`], also when no map was logged yet.
    pub fn log_blueprint(&mut self, layout: Layout) -> Result<(), RecordError> {
        let Some(f) = self.frame else { return Err(self.err("the layout is framed on the map: log the map first")) };
        let (w, h) = f.extent_m();
        blueprint::send(&self.rec, layout, [0.0, 0.0, w, h]).map_err(|e| self.err(e))
    }

    /// Logs the start footprint and the goal disk.
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_query(&mut self, footprint: &Footprint, start: &Pose2, goal: &GoalRegion) -> Result<(), RecordError> {
        let ring: Vec<[f32; 2]> = (0..=48)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 48.0;
                Self::pt(goal.x + goal.radius_m * a.cos(), goal.y + goal.radius_m * a.sin())
            })
            .collect();
        self.log_outline("world/start", footprint, start)?;
        self.rec.log_static("world/goal", &Self::query_strip([ring])).map_err(|e| self.err(e))
    }

    /// Logs the footprint at a goal pose (a goal with a heading: dynobench's problems).
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_goal_pose(&mut self, footprint: &Footprint, goal: &Pose2) -> Result<(), RecordError> {
        self.log_outline("world/goal_pose", footprint, goal)
    }

    fn log_outline(&mut self, entity: &str, footprint: &Footprint, at: &Pose2) -> Result<(), RecordError> {
        let mut outline: Vec<[f32; 2]> = footprint
            .vertices()
            .iter()
            .map(|v| {
                let w = at.world_from_body(*v);
                Self::pt(w[0], w[1])
            })
            .collect();
        outline.push(outline[0]);
        // the heading: a line from the centre to the front
        let front = at.world_from_body([footprint.vertices().iter().map(|v| v[0]).fold(0.0, f64::max), 0.0]);
        let strips = [outline, vec![Self::pt(at.x, at.y), Self::pt(front[0], front[1])]];
        self.rec.log_static(entity, &Self::query_strip(strips)).map_err(|e| self.err(e))
    }

    fn query_strip(strips: impl IntoIterator<Item = Vec<[f32; 2]>>) -> LineStrips2D {
        LineStrips2D::new(strips)
            .with_colors([color(QUERY)])
            .with_radii([Radius::new_ui_points(2.0)])
            .with_draw_order(DrawOrder(ORDER_QUERY.into()))
    }

    /// Logs the best cost at each improvement of a run's anytime trace, on the `iteration` and
    /// the `planning_time` timelines, with a last row at the run's end (`iterations`, `secs`):
    /// the time series view, whose layout draws it as a red staircase. (Its style is the view's
    /// default in the blueprint, not data here: an entity with static and temporal data comes
    /// out of the SDK's batcher in either order, and two recordings of a run would differ.)
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_best_costs(
        &mut self,
        trace: &[tread_plan::TraceRow],
        iterations: u64,
        secs: f64,
    ) -> Result<(), RecordError> {
        let rows: Vec<(u64, f64, f64)> =
            trace.iter().filter(|r| r.best_cost.is_finite()).map(|r| (r.iteration, r.time_secs, r.best_cost)).collect();
        let last = rows.last().map(|r| (iterations.max(r.0), secs.max(r.1), r.2));
        for (iteration, t, cost) in rows.into_iter().chain(last) {
            self.rec.set_time_sequence("iteration", iteration as i64);
            self.rec.set_duration_secs("planning_time", t);
            self.rec.log(blueprint::paths::BEST_COST, &Scalars::single(cost)).map_err(|e| self.err(e))?;
        }
        self.rec.disable_timeline("planning_time");
        Ok(())
    }

    fn flush_batch(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        self.rec.set_time_sequence("iteration", self.last_iteration as i64);
        let strips = std::mem::take(&mut self.pending);
        let entity = format!("world/tree/batch_{:05}", self.batches);
        self.batches += 1;
        let arch = LineStrips2D::new(strips)
            .with_colors([Color::from_unmultiplied_rgba(TREE[0], TREE[1], TREE[2], TREE[3])])
            .with_radii([Radius::new_ui_points(0.75)])
            .with_draw_order(DrawOrder(ORDER_TREE.into()));
        if let Err(e) = self.rec.log(entity, &arch) {
            self.error.get_or_insert(e.to_string());
        }
    }

    /// Logs a solution path (world poses) at an iteration.
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_solution_path(&mut self, poses: &[Pose2], iteration: u64) -> Result<(), RecordError> {
        self.rec.set_time_sequence("iteration", iteration as i64);
        let strip: Vec<[f32; 2]> = poses.iter().map(|p| Self::pt(p.x, p.y)).collect();
        let arch = LineStrips2D::new([strip])
            .with_colors([color(SOLUTION)])
            .with_radii([Radius::new_ui_points(2.5)])
            .with_draw_order(DrawOrder(ORDER_SOLUTION.into()));
        self.rec.log("world/solution", &arch).map_err(|e| self.err(e))
    }

    /// Logs static solids under `world3d/<group>/<name>`, each at its pose (or at the origin of
    /// its entity when `pose` is `None`, for solids moved by a transform later).
    fn log_solids(&mut self, group: &str, solids: &[(Solid, Option<Pose3>)]) -> Result<(), RecordError> {
        for (k, (s, pose)) in solids.iter().enumerate() {
            let entity = format!("world3d/{group}/{k:02}_{}", s.name);
            let color = rgba_color(s.rgba);
            let (pos, cols) = match pose {
                Some(p) => (p.pos.map(|v| v as f32), p.columns().map(|c| c.map(|v| v as f32))),
                None => ([0.0; 3], [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            };
            let res = match s.shape {
                SolidShape::Box { half } => self.rec.log_static(
                    entity.as_str(),
                    &Boxes3D::from_half_sizes([half.map(|v| v as f32)])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                ),
                SolidShape::Cylinder { radius, half_length } => self.rec.log_static(
                    entity.as_str(),
                    &Cylinders3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                        .with_colors([color])
                        .with_fill_mode(FillMode::Solid),
                ),
                SolidShape::Capsule { radius, half_length } => self.rec.log_static(
                    entity.as_str(),
                    &Capsules3D::from_lengths_and_radii([2.0 * half_length as f32], [radius as f32])
                        .with_translations([[0.0, 0.0, -half_length as f32]])
                        .with_colors([color]),
                ),
                SolidShape::Sphere { radius } => self.rec.log_static(
                    entity.as_str(),
                    &Ellipsoids3D::from_radii([radius as f32]).with_colors([color]).with_fill_mode(FillMode::Solid),
                ),
            };
            res.map_err(|e| self.err(e))?;
            if pose.is_some() {
                self.rec
                    .log_static(entity.as_str(), &Transform3D::from_translation_mat3x3(pos, cols))
                    .map_err(|e| self.err(e))?;
            }
        }
        Ok(())
    }

    /// Starts the 3D view (metres, z up) with the floor's outline over `workspace`
    /// (`[x0, y0, x1, y1]`) and the scene's obstacles at their poses.
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_obstacles_3d(&mut self, workspace: [f64; 4], obstacles: &[(Solid, Pose3)]) -> Result<(), RecordError> {
        self.rec.log_static("world3d", &ViewCoordinates::RIGHT_HAND_Z_UP()).map_err(|e| self.err(e))?;
        let [x0, y0, x1, y1] = workspace.map(|v| v as f32);
        let outline = [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0], [x0, y0, 0.0]];
        self.rec
            .log_static("world3d/floor", &LineStrips3D::new([outline]).with_colors([Color::from_rgb(120, 120, 120)]))
            .map_err(|e| self.err(e))?;
        let solids: Vec<(Solid, Option<Pose3>)> = obstacles.iter().map(|(s, p)| (s.clone(), Some(*p))).collect();
        self.log_solids("obstacles", &solids)
    }

    /// Logs a terrain's surface under `world3d/ground`: a triangle mesh through the samples,
    /// coloured by height (green low, brown high).
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_ground_3d(&mut self, ground: &HeightGrid) -> Result<(), RecordError> {
        let (nx, ny) = (ground.nx, ground.ny);
        let range = ground.range();
        let mut positions = Vec::with_capacity(nx * ny);
        let mut colors = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                let v = ground.vertex(i, j);
                positions.push(v.map(|c| c as f32));
                colors.push(rgba_color(HeightGrid::tint(v[2], range)));
            }
        }
        let at = |i: usize, j: usize| (j * nx + i) as u32;
        let triangles: Vec<[u32; 3]> = (0..ny - 1)
            .flat_map(|j| {
                (0..nx - 1).flat_map(move |i| {
                    [[at(i, j), at(i + 1, j), at(i + 1, j + 1)], [at(i, j), at(i + 1, j + 1), at(i, j + 1)]]
                })
            })
            .collect();
        let mesh = Mesh3D::new(positions).with_triangle_indices(triangles).with_vertex_colors(colors);
        self.rec.log_static("world3d/ground", &mesh).map_err(|e| self.err(e))
    }

    /// Logs the whole tree projected on the floor, or on the terrain when `ground` is given (1 cm
    /// above it), under `world3d/tree`, and the solution (when given, world poses) above it.
    ///
    /// # Errors
    /// [`RecordError::Rerun`].
    pub fn log_tree_3d(
        &mut self,
        tree: &Tree,
        solution: Option<&[Pose2]>,
        ground: Option<&HeightGrid>,
    ) -> Result<(), RecordError> {
        let z = |x: f64, y: f64| ground.map_or(0.0, |g| g.height_at(x, y)) as f32;
        let strips: Vec<Vec<[f32; 3]>> = tree
            .nodes()
            .filter(|(_, n)| n.edge.is_some())
            .map(|(id, _)| {
                tree.edge_poses(id).iter().map(|p| [p[0], p[1], z(f64::from(p[0]), f64::from(p[1])) + 0.01]).collect()
            })
            .collect();
        let arch = LineStrips3D::new(strips)
            .with_colors([Color::from_unmultiplied_rgba(70, 110, 170, 200)])
            .with_radii([0.01]);
        self.rec.log_static("world3d/tree", &arch).map_err(|e| self.err(e))?;
        if let Some(path) = solution {
            let strip: Vec<[f32; 3]> = path.iter().map(|p| [p.x as f32, p.y as f32, z(p.x, p.y) + 0.02]).collect();
            let arch = LineStrips3D::new([strip]).with_colors([color(SOLUTION)]).with_radii([0.03]);
            self.rec.log_static("world3d/solution", &arch).map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// Logs the robot's solids (once) and their poses over time on the `sim_time` timeline:
    /// `frames` holds, per instant, the time (s) and the pose of each solid, in `robot`'s order.
    ///
    /// # Errors
    /// [`RecordError::Rerun`]; a frame whose length differs from `robot`'s.
    pub fn log_robot_motion(&mut self, robot: &[Solid], frames: &[(f64, Vec<Pose3>)]) -> Result<(), RecordError> {
        let solids: Vec<(Solid, Option<Pose3>)> = robot.iter().map(|s| (s.clone(), None)).collect();
        self.log_solids("robot", &solids)?;
        for (t, poses) in frames {
            if poses.len() != robot.len() {
                return Err(self.err(format!("a frame has {} poses for {} solids", poses.len(), robot.len())));
            }
            self.rec.set_duration_secs("sim_time", *t);
            for (k, (s, p)) in robot.iter().zip(poses).enumerate() {
                let entity = format!("world3d/robot/{k:02}_{}", s.name);
                let cols = p.columns().map(|c| c.map(|v| v as f32));
                self.rec
                    .log(entity.as_str(), &Transform3D::from_translation_mat3x3(p.pos.map(|v| v as f32), cols))
                    .map_err(|e| self.err(e))?;
            }
        }
        self.rec.disable_timeline("sim_time");
        Ok(())
    }

    /// Logs a whole run after it ended, as a recording made while it ran would hold it: the map
    /// (with the medial axis and φ when the run computed the field) or the cost map, the layout
    /// ([`Recorder::log_blueprint`]), the start and the goal (its footprint too for a goal pose),
    /// the best cost over the run ([`Recorder::log_best_costs`]), the tree as it grew on the
    /// `iteration` timeline (`events`, logged by an [`EventLog`] during the run), the final
    /// solution; for a scene, the 3D view (obstacles, tree on the floor, the robot's bodies along
    /// the solution on `sim_time`). This is what `tread plan --record` writes, and what the
    /// Python package's `tread.record` writes.
    ///
    /// # Errors
    /// [`RecordError::Rerun`]; [`RecordError::Run`] when MuJoCo cannot pose a scene's robot.
    pub fn log_run(&mut self, setup: &Setup, out: &RunOutput, events: &EventLog) -> Result<(), RecordError> {
        let world = setup.world();
        let field = match &world.costmap {
            Some(m) => {
                self.log_cost_map(m)?;
                false
            }
            None => {
                let field = setup.medial_axis();
                self.log_map(world.checker.grid(), field.as_deref())?;
                field.is_some()
            }
        };
        self.log_blueprint(Layout { field, scene: world.scene.is_some() })?;
        let sys = &*setup.robot().system;
        self.log_query(sys.footprint(), &setup.start_pose(), &setup.problem().goal)?;
        if let Some(g) = &setup.problem().pose_goal {
            self.log_goal_pose(sys.footprint(), &Pose2::new(g.x, g.y, g.theta))?;
        }
        self.log_best_costs(&out.outcome.trace, out.outcome.iterations, out.outcome.elapsed_secs)?;
        let tree = &out.outcome.tree;
        events.replay(tree, self);
        let replay = out.solution.as_ref().map(|s| &s.trajectory);
        let path: Option<Vec<Pose2>> = replay.map(|t| t.states().map(|s| sys.pose(s)).collect());
        if let Some(p) = &path {
            self.log_solution_path(p, out.outcome.iterations)?;
        }
        if let Some(scene) = &world.scene {
            let views = SceneViews::new(setup.robot(), scene, replay)?;
            self.log_obstacles_3d(views.workspace, &views.obstacles)?;
            if let Some(g) = &views.ground {
                self.log_ground_3d(g)?;
            }
            self.log_tree_3d(tree, path.as_deref(), views.ground.as_ref())?;
            if !views.frames.is_empty() {
                self.log_robot_motion(&views.robot, &views.frames)?;
            }
        }
        Ok(())
    }

    /// Flushes everything to the file and closes it (with its footer).
    ///
    /// # Errors
    /// The first logging error of the run, or a failed flush.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.flush_batch();
        if let Some(e) = self.error.take() {
            return Err(self.err(e));
        }
        self.rec.flush_blocking().map_err(|e| self.err(e))?;
        // dropping the stream closes the file sink, which writes the footer: a process that
        // exits right after (Ctrl-C) still leaves a complete recording
        drop(self.rec);
        Ok(())
    }
}

impl Observer for Recorder {
    fn node_added(&mut self, tree: &Tree, node: NodeId, iteration: u64) {
        let strip: Vec<[f32; 2]> = tree.edge_poses(node).iter().map(|p| [p[0], p[1]]).collect();
        self.pending.push(strip);
        self.last_iteration = iteration;
        if self.pending.len() >= BATCH {
            self.flush_batch();
        }
    }

    fn solution_improved(&mut self, tree: &Tree, node: NodeId, _cost: f64, iteration: u64) {
        self.flush_batch();
        let mut poses = Vec::new();
        for n in tree.path_to(node) {
            poses.extend(
                tree.edge_poses(n).iter().map(|p| Pose2::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]))),
            );
        }
        if let Err(e) = self.log_solution_path(&poses, iteration) {
            self.error.get_or_insert(e.to_string());
        }
    }
}
