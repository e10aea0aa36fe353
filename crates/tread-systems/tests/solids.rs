//! The 3D solids the views draw, checked against the MJCF files by hand: the Segway's chassis box
//! and four wheel cylinders (axles along the body's y), and the pillar room's nine pillars.

use std::path::PathBuf;

use tread_core::{Pose2, SolidShape};
use tread_systems::{load_scene, Solids};

fn mjcf(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mjcf").join(rel)
}

#[test]
fn the_segway_is_a_chassis_and_four_wheels_posed_where_its_mjcf_puts_them() {
    let (robot, _) = load_scene(mjcf("scenes/segway_pillars.xml")).unwrap();
    let mut solids = Solids::new(robot.model.clone()).unwrap();
    let parts = solids.robot();
    let names: Vec<&str> = parts.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["chassis", "front_left", "rear_left", "front_right", "rear_right"]);
    // segway_rmp440le.xml: chassis box 0.52 x 0.38 x 0.14 half-sizes, orange; wheels r 0.2667, half-width 0.08
    assert_eq!(parts[0].shape, SolidShape::Box { half: [0.52, 0.38, 0.14] });
    assert_eq!(parts[0].rgba, [0.9, 0.5, 0.1, 1.0]);
    for w in &parts[1..] {
        assert_eq!(w.shape, SolidShape::Cylinder { radius: 0.2667, half_length: 0.08 });
    }
    // at rest at (3, 2) facing +y (θ = π/2)
    let sys = &robot.system;
    let mut state = vec![0.0; sys.state_dim()];
    sys.rest_state(Pose2::new(3.0, 2.0, std::f64::consts::FRAC_PI_2), &mut state);
    let mut poses = Vec::new();
    solids.robot_poses(&state, &mut poses).unwrap();
    assert_eq!(poses.len(), 5);
    let chassis = poses[0];
    assert!((chassis.pos[0] - 3.0).abs() < 0.02 && (chassis.pos[1] - 2.0).abs() < 0.02, "{:?}", chassis.pos);
    assert!((chassis.pos[2] - 0.3493).abs() < 0.05, "chassis height {}", chassis.pos[2]);
    // its x axis points along world +y
    let ex = chassis.columns()[0];
    assert!((ex[1] - 1.0).abs() < 1e-3, "chassis x axis {ex:?}");
    // front_left sits at body (0.28575, 0.501211): facing +y that is world (3 - 0.501, 2 + 0.286);
    // its cylinder axis (local z) lies along the body's y, i.e. world ∓x
    let fl = poses[1];
    assert!((fl.pos[0] - (3.0 - 0.501211)).abs() < 0.02 && (fl.pos[1] - (2.0 + 0.28575)).abs() < 0.02, "{:?}", fl.pos);
    let axle = fl.columns()[2];
    assert!(axle[0].abs() > 0.999, "wheel axle {axle:?}");
    // a state of the wrong length is an error, not a panic
    assert!(solids.robot_poses(&state[1..], &mut poses).is_err());
}

#[test]
fn the_pillar_room_has_nine_upright_pillars_on_a_3_m_grid() {
    let (robot, _) = load_scene(mjcf("scenes/segway_pillars.xml")).unwrap();
    let mut solids = Solids::new(robot.model.clone()).unwrap();
    let obstacles = solids.obstacles().unwrap();
    assert_eq!(obstacles.len(), 9, "the floor plane is not a solid");
    for (k, (s, p)) in obstacles.iter().enumerate() {
        assert_eq!(s.name, format!("pillar_{}", k + 1));
        assert_eq!(s.shape, SolidShape::Cylinder { radius: 0.45, half_length: 0.5 });
        let (ix, iy) = (k % 3, k / 3);
        assert_eq!(p.pos, [4.0 + 3.0 * ix as f64, 4.0 + 3.0 * iy as f64, 0.5]);
        assert_eq!(p.columns()[2], [0.0, 0.0, 1.0]);
    }
}
