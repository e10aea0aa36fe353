//! # tread-systems
//!
//! The robots tread plans for, each defined by one MJCF file (see `mjcf/` in the repository):
//!
//! - [`FirstOrderDiffDrive`]: state (x, y, θ), controls the two track speeds; propagated with the
//!   exact solution (arcs of constant curvature), so no integration error.
//! - [`SecondOrderDiffDrive`]: state (x, y, θ, v_l, v_r), controls the two track accelerations;
//!   RK4 at the planner step. The track-speed limit is a state bound: leaving it invalidates the
//!   trajectory.
//! - [`MujocoSystem`]: any MJCF with actuators, stepped by MuJoCo (the Segway RMP 440 LE).
//!
//! [`load_robot`] reads a file and returns the right one. The MJCF is the single source of the
//! control ranges (actuator `ctrlrange`), the step (`<option timestep>`, times `tread:substeps`
//! for MuJoCo robots), the footprint (the robot's geoms seen from above) and, for the analytic
//! drives, their parameters (`<custom><numeric name="tread:...">`).
//!
//! ```
//! use tread_core::{Plan, Pose2, Trajectory};
//! let robot = tread_systems::load_robot(concat!(env!("CARGO_MANIFEST_DIR"),
//!     "/../../mjcf/diff_drive_first_order.xml"))?;
//! let mut start = vec![0.0; robot.system.state_dim()];
//! robot.system.rest_state(Pose2::new(0.0, 0.0, 0.0), &mut start);
//! let mut plan = Plan::new(2);
//! plan.push(&[0.5, 0.5], 10); // 1 s straight at 0.5 m/s
//! let mut traj = Trajectory::default();
//! robot.system.propagator().propagate(&start, &plan, &mut traj).unwrap();
//! let end = robot.system.pose(traj.last().unwrap());
//! assert!((end.x - 0.5).abs() < 1e-12);
//! # Ok::<(), tread_systems::RobotError>(())
//! ```

mod diff_drive;
mod error;
mod features;
pub mod ground;
mod mjcf;
mod mujoco_system;
mod robot;
pub mod scene;
mod solids;
mod unicycle;

pub use diff_drive::{DiffDriveParams, FirstOrderDiffDrive, SecondOrderDiffDrive};
pub use error::RobotError;
pub use features::VelocityFeatures;
pub use mjcf::{GeomRole, MAX_SUBSTEPS};
pub use mujoco_system::{MujocoPropagator, MujocoSystem};
pub use robot::{load_robot, load_robot_str, Robot, RobotKind, MAX_GOAL_RADIUS_M, MAX_HOLD_STEPS, MAX_SAFETY_MARGIN_M};
pub use scene::{load_scene, load_scene_str, Scene, SLOPE_RATE_WEIGHT};
pub use solids::Solids;
pub use unicycle::{Unicycle1, Unicycle2};

/// The robot models shipped in the repository's `mjcf/` folder, embedded in the binary so tread
/// runs without the repository at hand.
pub mod builtin {
    use crate::{load_robot_str, Robot, RobotError, Scene};

    /// `(name, MJCF text)` of every built-in robot.
    /// The first three are the paper's; the unicycles are dynobench's models, named as its
    /// problem files name them.
    pub const ROBOTS: [(&str, &str); 7] = [
        ("first-order", include_str!("../../../mjcf/diff_drive_first_order.xml")),
        ("second-order", include_str!("../../../mjcf/diff_drive_second_order.xml")),
        ("segway", include_str!("../../../mjcf/segway_rmp440le.xml")),
        ("unicycle1_v0", include_str!("../../../mjcf/unicycle1_v0.xml")),
        ("unicycle1_v1", include_str!("../../../mjcf/unicycle1_v1.xml")),
        ("unicycle1_v2", include_str!("../../../mjcf/unicycle1_v2.xml")),
        ("unicycle2_v0", include_str!("../../../mjcf/unicycle2_v0.xml")),
    ];

    /// Loads a built-in robot by name (`first-order`, `second-order`, `segway`, or one of
    /// dynobench's `unicycle1_v0`, `unicycle1_v1`, `unicycle1_v2`, `unicycle2_v0`).
    pub fn robot(name: &str) -> Option<Result<Robot, RobotError>> {
        let (name, xml) = ROBOTS.iter().find(|(n, _)| *n == name)?;
        Some(load_robot_str(xml).map(|mut r| {
            r.origin = format!("built-in {name}");
            r
        }))
    }

    /// `(name, MJCF text)` of every built-in scene (`mjcf/scenes/segway_<name>.xml`); each
    /// includes the Segway's file. The flat ones (`corridor`, `pillars`, `gap`) have obstacles;
    /// the terrain ones (`ridge`, `valley`, `bumps`) have height fields ([`TERRAIN_FILES`]).
    pub const SCENES: [(&str, &str); 6] = [
        ("corridor", include_str!("../../../mjcf/scenes/segway_corridor.xml")),
        ("pillars", include_str!("../../../mjcf/scenes/segway_pillars.xml")),
        ("gap", include_str!("../../../mjcf/scenes/segway_gap.xml")),
        ("ridge", include_str!("../../../mjcf/scenes/segway_ridge.xml")),
        ("valley", include_str!("../../../mjcf/scenes/segway_valley.xml")),
        ("bumps", include_str!("../../../mjcf/scenes/segway_bumps.xml")),
    ];

    /// `(file name, bytes)` of the terrain scenes' height fields (`mjcf/scenes/terrain/`,
    /// MuJoCo's height-field files, written by `tread world terrains`).
    pub const TERRAIN_FILES: [(&str, &[u8]); 3] = [
        ("ridge.bin", include_bytes!("../../../mjcf/scenes/terrain/ridge.bin")),
        ("valley.bin", include_bytes!("../../../mjcf/scenes/terrain/valley.bin")),
        ("bumps.bin", include_bytes!("../../../mjcf/scenes/terrain/bumps.bin")),
    ];

    /// Loads a built-in scene by name ([`SCENES`]) from the embedded files: the Segway simulated
    /// with the scene's obstacles and ground, and the scene.
    pub fn scene(name: &str) -> Option<Result<(Robot, Scene), RobotError>> {
        let (name, xml) = SCENES.iter().find(|(n, _)| *n == name)?;
        let segway = ROBOTS[2].1;
        let mut files: Vec<(&str, &[u8])> = vec![("segway_rmp440le.xml", segway.as_bytes())];
        files.extend(TERRAIN_FILES.iter().filter(|(f, _)| xml.contains(*f)).copied());
        Some(crate::load_scene_str(&format!("segway_{name}"), xml, &files))
    }
}
