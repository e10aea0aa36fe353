//! The 3D solids of a MuJoCo model, and the poses of the robot's solids along a trajectory: what
//! the 3D views (rerun recordings and pictures) draw. Obstacles are the world body's geoms other
//! than planes (as for [`crate::scene::obstacles`]); the robot's are the geoms of every other body
//! that can touch an obstacle (not a contact-only tyre that meets only the floor).

use std::sync::Arc;

use tread_core::{Pose3, Solid, SolidShape};
use tread_mujoco::{Data, GeomKind, Model, MujocoError, ObjectKind};

use crate::RobotError;

/// A model's solids, with an `mjData` to pose the robot's along a trajectory.
pub struct Solids {
    data: Data,
    robot: Vec<usize>,
    world: Vec<usize>,
}

impl std::fmt::Debug for Solids {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Solids").field("robot", &self.robot).field("world", &self.world).finish()
    }
}

fn solid(model: &Model, g: usize) -> Option<Solid> {
    let s = model.geom_size(g);
    let shape = match model.geom_kind(g) {
        GeomKind::Box => SolidShape::Box { half: s },
        GeomKind::Cylinder => SolidShape::Cylinder { radius: s[0], half_length: s[1] },
        GeomKind::Capsule => SolidShape::Capsule { radius: s[0], half_length: s[1] },
        GeomKind::Sphere => SolidShape::Sphere { radius: s[0] },
        _ => return None,
    };
    let name = model.name(ObjectKind::Geom, g).map_or(format!("geom{g}"), str::to_owned);
    Some(Solid { name, shape, rgba: model.geom_rgba(g) })
}

impl Solids {
    /// The solids of `model`: boxes, cylinders, capsules and spheres (planes, meshes, height
    /// fields and ellipsoids are left out of the views).
    ///
    /// # Errors
    /// If MuJoCo cannot allocate the data.
    pub fn new(model: Arc<Model>) -> Result<Self, RobotError> {
        let keep = |g: &usize| solid(&model, *g).is_some();
        let robot = (0..model.ngeom())
            .filter(|&g| model.geom_body(g) != 0 && crate::mjcf::meets_obstacles(&model, g))
            .filter(keep)
            .collect();
        let world = (0..model.ngeom()).filter(|&g| model.geom_body(g) == 0).filter(keep).collect();
        Ok(Solids { data: Data::new(model)?, robot, world })
    }

    /// The robot's solids, in the order [`Solids::robot_poses`] poses them.
    pub fn robot(&self) -> Vec<Solid> {
        self.robot.iter().filter_map(|&g| solid(self.data.model(), g)).collect()
    }

    /// The obstacles' solids with their (fixed) poses.
    ///
    /// # Errors
    /// A MuJoCo error from `mj_forward`.
    pub fn obstacles(&mut self) -> Result<Vec<(Solid, Pose3)>, MujocoError> {
        self.data.reset();
        self.data.forward()?;
        Ok(self.world.iter().filter_map(|&g| Some((solid(self.data.model(), g)?, self.pose(g)))).collect())
    }

    fn pose(&self, g: usize) -> Pose3 {
        Pose3 { pos: self.data.geom_xpos(g), rot: self.data.geom_xmat(g) }
    }

    /// Poses the robot's solids at a state (the system's state vector: see
    /// [`crate::MujocoSystem::layout`]), replacing `out`'s contents.
    ///
    /// # Errors
    /// A state of the wrong length, or a MuJoCo error from `mj_forward`.
    pub fn robot_poses(&mut self, state: &[f64], out: &mut Vec<Pose3>) -> Result<(), MujocoError> {
        // the MuJoCo snapshot: a state may carry the wheels' airborne times after it
        let n = self.data.state_layout().len().min(state.len());
        self.data.restore_state(&state[..n])?;
        self.data.forward()?;
        out.clear();
        out.extend(self.robot.iter().map(|&g| self.pose(g)));
        Ok(())
    }
}
