//! # tread-world
//!
//! Worlds for planning and the informed local goals of the paper (Section IV):
//!
//! - [`OccupancyGrid`] obstacle maps: Moving AI `.map`/`.scen` files ([`movingai`]) and a seeded
//!   city-map generator ([`citygen`]);
//! - [`CostMap`] traversability maps, c_tv in \[0, 1\], from PGM/PNG files or a seeded terrain
//!   generator, and the path cost ∫ exp(K·c_tv) dt ([`CostMapCost`]);
//! - [`CollisionChecker`]: the robot footprint against a map, fast through a clearance field and
//!   exact (parry2d) near obstacles, along the continuous motion of whole trajectories
//!   (conservative advancement, no inflation);
//! - [`dynobench`] problem files (box worlds, exact on the grid);
//! - [`passages`]: seeded narrow-passage problems (doors, slots, alleys, rooms) sized to a robot;
//! - [`ProblemSet`]: seeded, saved start/goal pairs;
//! - [`MedialAxisField`] and [`CostField`]: the local-goal fields φ(p, p_G) and their cost-to-go h*.
//! - [`RouteField`]: routes to the goal that keep a margin off the walls, for a controller to
//!   follow.
//! - [`lower_bound`]: the physical limit every planner result is compared against.
//! - [`Terrain`]: the height fields of terrain scenes, generated (seeded) or from images, in
//!   MuJoCo's height-field file.

pub mod citygen;
mod collision;
mod cost_to_go;
mod costmap;
pub mod dynobench;
mod edt;
mod error;
mod grid;
mod heap;
mod los;
mod medial;
pub mod movingai;
pub mod passages;
mod problems;
mod route;
pub mod terrain;
mod thetastar;

pub use collision::{CollisionChecker, DEFAULT_TOLERANCE_M, MAX_CLEARANCE_SETTING_M};
pub use cost_to_go::{FieldCostToGo, FieldH};
pub use costmap::{CostMap, CostMapCost, DEFAULT_K, SHIPPED_FILES, SHIPPED_HILLS, SHIPPED_MAX_COST};
pub use edt::FeatureTransform;
pub use error::WorldError;
pub use grid::{GridFrame, OccupancyGrid, MAX_CELLS, MAX_SIDE_CELLS};
pub use medial::{
    LocalGoal, MedialAxisCostToGo, MedialAxisField, MedialAxisParams, GATE_FIT_RADII, GATE_REACH_RADII, GATE_STEP_RADII,
};
pub use problems::{
    check_goal_region, check_pose, GOAL_SEARCH_BEYOND_M, GOAL_SEARCH_HEADINGS, GOAL_SEARCH_RINGS, GOAL_SEARCH_STEP_M,
};
pub use problems::{Problem, ProblemSet};
pub use route::{RouteField, ROUTE_MARGINS_M, ROUTE_WALL_WEIGHT};
pub use terrain::{Terrain, TerrainKind, SHIPPED_TERRAINS};
pub use thetastar::{
    lower_bound, lower_bound_on_cost_map, CostField, CostFieldCostToGo, CostMapBound, GeodesicBound, MAX_LINE_CELLS,
    THETA_STAR_MIN_LEN_CELLS, THETA_STAR_TOLERANCE,
};
