//! The 3D scene picture puts MuJoCo's geoms where MuJoCo says they are, in their colours: the
//! Segway's chassis top, the gap scene's walls and crate, and the bare floor between them.

use std::path::PathBuf;

use tread_core::Pose2;
use tread_pictures::{scene_3d_picture, Camera, Scene3d};
use tread_systems::{load_scene, Solids};

/// Lambert shading keeps the hue: the channels' order and roughly their ratios.
fn looks_like(px: [u8; 4], rgba: [f32; 4]) -> bool {
    let c = [f32::from(px[0]), f32::from(px[1]), f32::from(px[2])];
    let k = c[0] / rgba[0].max(1e-3);
    px[3] == 255 && (0..3).all(|i| (c[i] - k * rgba[i]).abs() <= 0.08 * 255.0)
}

#[test]
fn geoms_are_drawn_where_mujoco_poses_them() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mjcf/scenes/segway_gap.xml");
    let (robot, scene) = load_scene(path).unwrap();
    let mut solids = Solids::new(robot.model.clone()).unwrap();
    let obstacles = solids.obstacles().unwrap();
    let parts = solids.robot();
    let mut state = vec![0.0; robot.system.state_dim()];
    robot.system.rest_state(Pose2::new(2.0, 5.0, 0.3), &mut state);
    let mut poses = Vec::new();
    solids.robot_poses(&state, &mut poses).unwrap();
    let snapshots = vec![poses.clone()];
    let view = Scene3d {
        workspace: scene.workspace,
        obstacles: &obstacles,
        robot: &parts,
        snapshots: &snapshots,
        tree: None,
        solution: None,
        goal: None,
        ground: None,
    };
    let (canvas, pixel) = scene_3d_picture(&view, &Camera::default(), 900);
    let at = |p: [f64; 3]| {
        let (x, y) = pixel(p);
        canvas.pixel(x.round() as u32, y.round() as u32).unwrap_or_else(|| panic!("{p:?} is off the picture"))
    };
    // the chassis's top face, at its centre
    let top = poses[0].apply([0.0, 0.0, 0.14]);
    assert!(looks_like(at(top), parts[0].rgba), "chassis top {:?}", at(top));
    // each obstacle's top face, at its centre
    for (s, p) in &obstacles {
        let tread_core::SolidShape::Box { half } = s.shape else { panic!("the gap scene has boxes") };
        let c = p.apply([0.0, 0.0, half[2]]);
        assert!(looks_like(at(c), s.rgba), "{} top {:?}", s.name, at(c));
    }
    // the floor, in the open west of the room
    assert_eq!(at([1.5, 8.5, 0.0]), [236, 236, 232, 255]);
    // and the canvas has the asked-for size on its longer side
    let (w, h) = canvas.size();
    assert!((899..=901).contains(&w.max(h)), "{w}x{h}");
}

#[test]
fn a_terrain_is_drawn_as_its_surface_tinted_by_height_with_the_robot_on_it() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../mjcf/scenes/segway_ridge.xml");
    let (robot, scene) = load_scene(path).unwrap();
    let ground = tread_core::HeightGrid::sample(scene.workspace, 0.25, |x, y| scene.ground.height_at(x, y)).unwrap();
    let (lo, hi) = ground.range();
    assert!(hi - lo > 0.5, "the ridge stands {} m", hi - lo);
    let mut solids = Solids::new(robot.model.clone()).unwrap();
    let parts = solids.robot();
    let start = scene.start.expect("the scene's start");
    let mut state = vec![0.0; robot.system.state_dim()];
    robot.system.rest_state(start, &mut state);
    let mut poses = Vec::new();
    solids.robot_poses(&state, &mut poses).unwrap();
    let snapshots = vec![poses.clone()];
    let view = Scene3d {
        workspace: scene.workspace,
        obstacles: &[],
        robot: &parts,
        snapshots: &snapshots,
        tree: None,
        solution: None,
        goal: None,
        ground: Some(&ground),
    };
    let (canvas, pixel) = scene_3d_picture(&view, &Camera::default(), 900);
    let at = |p: [f64; 3]| {
        let (x, y) = pixel(p);
        canvas.pixel(x.round() as u32, y.round() as u32).unwrap_or_else(|| panic!("{p:?} is off the picture"))
    };
    // the highest sample is brown (red over green), the lowest green (green over red), shaded;
    // neither is the flat floor's grey
    let (mut top, mut low) = ([0.0; 3], [0.0, 0.0, f64::INFINITY]);
    for j in 0..ground.ny {
        for i in 0..ground.nx {
            let v = ground.vertex(i, j);
            if v[2] > top[2] {
                top = v;
            }
            // a low point well inside the picture, away from the robot
            if v[2] < low[2] && (v[0] - start.x).hypot(v[1] - start.y) > 3.0 && v[0] > 2.0 && v[1] > 2.0 {
                low = v;
            }
        }
    }
    let (t, l) = (at(top), at(low));
    assert!(t[0] > t[1] && t[1] > t[2], "the ridge's top is brown: {t:?}");
    assert!(l[1] > l[0] && l[0] > l[2], "the floor is green: {l:?}");
    assert_ne!(l, [236, 236, 232, 255], "no flat floor under a terrain");
    // the robot stands on the ground, drawn over it: its chassis top in its own colour
    let chassis_top = poses[0].apply([0.0, 0.0, 0.14]);
    assert!(chassis_top[2] > ground.height_at(start.x, start.y) + 0.3, "the chassis stands on the ground");
    assert!(looks_like(at(chassis_top), parts[0].rgba), "chassis top {:?}", at(chassis_top));
}
