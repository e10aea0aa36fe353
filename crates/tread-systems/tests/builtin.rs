//! The embedded robots and scenes are the files in `mjcf/`, loaded without the source tree.

use tread_systems::{builtin, load_robot, load_scene, RobotKind, VelocityFeatures};

fn mjcf(rel: &str) -> String {
    format!("{}/../../mjcf/{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn every_embedded_scene_equals_its_file() {
    for (name, _) in builtin::SCENES {
        let (er, es) = builtin::scene(name).expect("listed").expect("loads from memory");
        let (fr, fs) = load_scene(mjcf(&format!("scenes/segway_{name}.xml"))).expect("loads from the file");
        assert_eq!(er.model_sha256, fr.model_sha256, "{name}: the robot is the Segway's file");
        assert_eq!(es.obstacles, fs.obstacles, "{name}");
        assert_eq!(
            (es.workspace, es.resolution_m, es.start, es.goal),
            (fs.workspace, fs.resolution_m, fs.start, fs.goal)
        );
        assert_eq!(er.model.nq(), fr.model.nq());
        assert_eq!(er.model.ngeom(), fr.model.ngeom(), "{name}: the include resolved");
    }
    assert!(builtin::scene("no_such_scene").is_none());
}

#[test]
fn velocity_features_are_named_per_robot_and_read_from_the_state() {
    let fo = load_robot(mjcf("diff_drive_first_order.xml")).unwrap();
    assert!(VelocityFeatures::new(&fo).unwrap().is_empty());
    let so = load_robot(mjcf("diff_drive_second_order.xml")).unwrap();
    let mut f = VelocityFeatures::new(&so).unwrap();
    assert_eq!(f.names(), ["v_left", "v_right"]);
    let mut out = [0.0; 2];
    f.write(&[1.0, 2.0, 0.3, 0.25, -0.5], &mut out).unwrap();
    assert_eq!(out, [0.25, -0.5]);
    let segway = builtin::robot("segway").unwrap().unwrap();
    assert_eq!(segway.kind, RobotKind::Mujoco);
    let mut f = VelocityFeatures::new(&segway).unwrap();
    assert_eq!(&f.names()[..3], ["v_forward", "v_lateral", "yaw_rate"]);
    assert_eq!(f.len(), 3 + segway.model.nu());
    // at rest facing +y, then given a world-frame velocity along +y: all of it is forward speed
    let mut s = vec![0.0; segway.system.state_dim()];
    segway.system.rest_state(tread_core::Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2), &mut s);
    let qvel = segway.model.state_layout().qvel().start;
    s[qvel + 1] = 0.8;
    s[qvel + 5] = 0.3;
    let mut out = vec![0.0; f.len()];
    f.write(&s, &mut out).unwrap();
    assert!((out[0] - 0.8).abs() < 1e-12 && out[1].abs() < 1e-12, "{out:?}");
    assert_eq!(out[2], 0.3);
}
