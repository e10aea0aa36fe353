//! [`SceneViews`]: what the 3D views of a MuJoCo scene show (the rerun recording's `world3d` and
//! `tread plan --png-3d`), as plain data.

use tread_core::{HeightGrid, Pose3, Solid, Trajectory};
use tread_systems::{Robot, RobotError, Scene, Solids};

use crate::Error;

/// A scene's obstacles and ground, and the robot's solids posed at every state of a trajectory.
#[derive(Debug, Clone)]
pub struct SceneViews {
    /// The scene's workspace `[x0, y0, x1, y1]` (m).
    pub workspace: [f64; 4],
    /// The obstacles at their poses.
    pub obstacles: Vec<(Solid, Pose3)>,
    /// The robot's solids.
    pub robot: Vec<Solid>,
    /// Per state of the trajectory: its time (s) and the pose of each of `robot`'s solids.
    pub frames: Vec<(f64, Vec<Pose3>)>,
    /// The terrain's heights every [`GROUND_VIEW_STEP_M`] over the workspace (coarser on a large
    /// one; `None`: flat).
    pub ground: Option<HeightGrid>,
}

/// Spacing of the terrain's samples in the 3D views (m), on workspaces up to
/// [`MAX_GROUND_VIEW_SIDE`] × that a side.
pub const GROUND_VIEW_STEP_M: f64 = 0.25;

/// The most samples a side of the 3D views' terrain has.
pub const MAX_GROUND_VIEW_SIDE: usize = 1024;

impl SceneViews {
    /// The views of `scene` (loaded with `robot`), with the robot posed along `replay` by MuJoCo's
    /// kinematics (`mj_forward`) when given.
    ///
    /// # Errors
    /// [`Error::Robot`] when MuJoCo cannot pose the model.
    pub fn new(robot: &Robot, scene: &Scene, replay: Option<&Trajectory>) -> Result<Self, Error> {
        let mut solids = Solids::new(robot.model.clone())?;
        let obstacles = solids.obstacles().map_err(RobotError::from)?;
        let mut frames = Vec::new();
        if let Some(t) = replay {
            for (i, state) in t.states().enumerate() {
                let mut poses = Vec::new();
                solids.robot_poses(state, &mut poses).map_err(RobotError::from)?;
                frames.push((i as f64 * t.step_secs(), poses));
            }
        }
        // every GROUND_VIEW_STEP_M, or coarser on a workspace of more than MAX_GROUND_VIEW_SIDE
        // samples a side
        let [x0, y0, x1, y1] = scene.workspace;
        let step = GROUND_VIEW_STEP_M.max((x1 - x0).max(y1 - y0) / MAX_GROUND_VIEW_SIDE as f64);
        let ground = (!scene.ground.is_flat())
            .then(|| HeightGrid::sample(scene.workspace, step, |x, y| scene.ground.height_at(x, y)))
            .flatten();
        Ok(SceneViews { workspace: scene.workspace, obstacles, robot: solids.robot(), frames, ground })
    }
}
