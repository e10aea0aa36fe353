//! The safe wrapper against MuJoCo itself: loading, errors, snapshots, threads.

use std::sync::Arc;

use tread_mujoco::{Data, Model, MujocoError, Warning};

fn mjcf(name: &str) -> String {
    format!("{}/../../mjcf/{name}", env!("CARGO_MANIFEST_DIR"))
}

const PENDULUM: &str = r#"
<mujoco>
  <option timestep="0.002"/>
  <worldbody>
    <body pos="0 0 1">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0.01"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 -0.3" size="0.02"/>
    </body>
  </worldbody>
  <actuator><motor joint="hinge" ctrlrange="-1 1" ctrllimited="true"/></actuator>
</mujoco>"#;

#[test]
fn every_model_in_mjcf_loads() {
    for f in ["diff_drive_first_order.xml", "diff_drive_second_order.xml", "segway_rmp440le.xml"] {
        let m = Model::from_xml_file(mjcf(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert_eq!(m.nu(), 2, "{f}");
        Data::new(Arc::new(m)).unwrap();
    }
}

#[test]
fn a_model_loads_from_a_string_and_a_small_pendulum_swings_like_one() {
    let m = Arc::new(Model::from_xml_str(PENDULUM).unwrap());
    assert_eq!((m.nq(), m.nv(), m.nu()), (1, 1, 1));
    assert_eq!(m.origin(), "<string>");
    let mut d = Data::new(m).unwrap();
    // released from rest at 45 degrees below horizontal, gravity pulls it down: qvel grows positive
    for _ in 0..50 {
        d.step().unwrap();
    }
    assert!(d.qvel()[0] > 0.5, "qvel {}", d.qvel()[0]);
    assert!((d.time_secs() - 0.1).abs() < 1e-12);
}

#[test]
fn bad_mjcf_gives_mujocos_own_message() {
    let err = Model::from_xml_str("<mujoco><worldbody><body><geom type=\"sphere\"/></worldbody></mujoco>").unwrap_err();
    let MujocoError::Load { origin, message } = &err else { panic!("{err:?}") };
    assert_eq!(origin, "<string>");
    // MuJoCo's XML parser names the mismatched tag
    assert!(message.to_lowercase().contains("error"), "{message}");
    let err = Model::from_xml_str("<mujoco><worldbody><geom type=\"box\" size=\"-1 1 1\"/></worldbody></mujoco>");
    assert!(err.is_err());
    let err = Model::from_xml_str(r#"<mujoco><worldbody><geom type="bogus"/></worldbody></mujoco>"#).unwrap_err();
    assert!(err.to_string().contains("bogus") || err.to_string().contains("type"), "{err}");
    let err = Model::from_xml_file("/nonexistent/robot.xml").unwrap_err();
    assert!(err.to_string().contains("/nonexistent/robot.xml"));
}

#[test]
fn no_log_file_is_written_on_errors_and_warnings() {
    let dir = std::env::temp_dir().join(format!("tread-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::env::set_current_dir(&dir).unwrap();
    let _ = Model::from_xml_str("<mujoco><bad/></mujoco>");
    let m = Arc::new(Model::from_xml_str(PENDULUM).unwrap());
    let mut d = Data::new(m).unwrap();
    d.qvel_mut()[0] = f64::NAN;
    let e = d.step().unwrap_err();
    assert!(matches!(e, MujocoError::Warning { warning: Warning::BadQvel | Warning::BadQacc, .. }), "{e:?}");
    assert!(!dir.join("MUJOCO_LOG.TXT").exists(), "MuJoCo wrote a log file");
}

#[test]
fn nan_state_is_reported_and_does_not_poison_the_next_step() {
    let m = Arc::new(Model::from_xml_str(PENDULUM).unwrap());
    let mut d = Data::new(m.clone()).unwrap();
    let mut good = Data::new(m).unwrap();
    let mut snap = vec![0.0; d.state_layout().len()];
    d.save_state(&mut snap).unwrap();
    d.qpos_mut()[0] = f64::NAN;
    assert!(d.step().is_err());
    // restore a good state: stepping matches a data that never saw the NaN
    d.restore_state(&snap).unwrap();
    good.restore_state(&snap).unwrap();
    for _ in 0..10 {
        d.step().unwrap();
        good.step().unwrap();
    }
    assert_eq!(d.qpos()[0].to_bits(), good.qpos()[0].to_bits());
}

const DROP: &str = r#"
<mujoco>
  <size nstack="NSTACK"/>
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <body pos="0 0 0.5"><freejoint/><geom type="box" size="0.1 0.1 0.1"/></body>
  </worldbody>
</mujoco>"#;

#[test]
fn a_mujoco_error_becomes_an_error_not_an_exit() {
    // The smallest arena that compiles (no contact yet) overflows once the box lands: mju_error
    // inside mj_step. MuJoCo's default handler would exit() the test process here.
    let (m, nstack) = (1..200)
        .map(|k| k * 10)
        .find_map(|n| Model::from_xml_str(&DROP.replace("NSTACK", &n.to_string())).ok().map(|m| (m, n)))
        .expect("some arena compiles");
    let m = Arc::new(m);
    let mut d = Data::new(m.clone()).unwrap();
    let err = (0..2000).find_map(|_| d.step().err());
    let Some(MujocoError::Engine(msg)) = err else { panic!("nstack {nstack}: expected an engine error, got {err:?}") };
    assert!(msg.to_lowercase().contains("stack"), "{msg}");
    // the data was reset to the model's defaults and steps cleanly again
    assert_eq!(d.qpos(), m.qpos0());
    assert_eq!(d.time_secs(), 0.0);
    d.step().unwrap();
    // a load-time overflow is a load error carrying MuJoCo's message
    let e = Model::from_xml_str(&DROP.replace("NSTACK", "1")).unwrap_err();
    assert!(e.to_string().contains("Stack overflow"), "{e}");
}

fn segway_driving(d: &mut Data, steps: usize) {
    d.ctrl_mut().copy_from_slice(&[3.0, 5.0]);
    for _ in 0..steps {
        d.step().unwrap();
    }
}

#[test]
fn snapshot_restore_continues_bitwise_identically() {
    let m = Arc::new(Model::from_xml_file(mjcf("segway_rmp440le.xml")).unwrap());
    let mut a = Data::new(m.clone()).unwrap();
    segway_driving(&mut a, 137); // in contact, turning, solver warm-started
    let mut snap = vec![0.0; a.state_layout().len()];
    a.save_state(&mut snap).unwrap();
    let mut b = Data::new(m.clone()).unwrap();
    segway_driving(&mut b, 11); // some unrelated history
    b.restore_state(&snap).unwrap();
    for i in 0..300 {
        if i == 150 {
            a.ctrl_mut()[0] = -2.0;
            b.ctrl_mut()[0] = -2.0;
        }
        a.step().unwrap();
        b.step().unwrap();
        for (x, y) in a.qpos().iter().zip(b.qpos()).chain(a.qvel().iter().zip(b.qvel())) {
            assert_eq!(x.to_bits(), y.to_bits(), "diverged at step {i}");
        }
    }
    // and without qacc_warmstart the continuation is not bitwise the same: the field matters
    let mut c = Data::new(m).unwrap();
    c.restore_state(&snap).unwrap();
    c.qacc_warmstart_mut().fill(0.0);
    let mut a2 = Data::new(c.model().clone()).unwrap();
    a2.restore_state(&snap).unwrap();
    let mut differs = false;
    for _ in 0..50 {
        a2.step().unwrap();
        c.step().unwrap();
        differs |= a2.qpos().iter().zip(c.qpos()).any(|(x, y)| x.to_bits() != y.to_bits());
    }
    assert!(differs, "warm start made no difference; the snapshot test would be too weak");
}

#[test]
fn threads_stepping_one_model_match_sequential_bit_for_bit() {
    let m = Arc::new(Model::from_xml_file(mjcf("segway_rmp440le.xml")).unwrap());
    let controls = [[2.0, 2.0], [-2.5, 2.5], [10.0, 4.0], [1.0, -2.0]];
    let run = |m: Arc<Model>, c: [f64; 2]| {
        let mut d = Data::new(m).unwrap();
        d.ctrl_mut().copy_from_slice(&c);
        for _ in 0..400 {
            d.step().unwrap();
        }
        d.qpos().to_vec()
    };
    let sequential: Vec<Vec<f64>> = controls.iter().map(|&c| run(m.clone(), c)).collect();
    let threaded: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = controls
            .iter()
            .map(|&c| {
                let m = m.clone();
                s.spawn(move || run(m, c))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (a, b) in sequential.iter().zip(&threaded) {
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
}

#[test]
fn numerics_texts_and_names_are_read() {
    let m = Model::from_xml_file(mjcf("segway_rmp440le.xml")).unwrap();
    assert_eq!(m.numeric("tread:substeps"), Some(&[3.0][..]));
    assert_eq!(m.text("tread:system"), Some("mujoco"));
    assert_eq!(m.numeric("nope"), None);
    assert_eq!(m.actuator_ctrlrange(0), Some((-2.5, 10.0)));
    assert_eq!(m.name(tread_mujoco::ObjectKind::Actuator, 1), Some("right_pair"));
    assert_eq!(m.timestep_secs(), 1.0 / 60.0);
    // the tyres meet only the floor, the wheels' cylinders only obstacles
    let geom = |n: &str| m.id(tread_mujoco::ObjectKind::Geom, n).unwrap();
    assert_eq!((m.geom_contype(geom("front_left_tyre")), m.geom_conaffinity(geom("front_left_tyre"))), (2, 0));
    assert_eq!((m.geom_contype(geom("front_left")), m.geom_conaffinity(geom("front_left"))), (4, 1));
    assert_eq!((m.geom_contype(geom("floor")), m.geom_conaffinity(geom("floor"))), (0, 3));
}

#[test]
fn state_length_mismatch_is_an_error() {
    let m = Arc::new(Model::from_xml_str(PENDULUM).unwrap());
    let mut d = Data::new(m).unwrap();
    assert!(matches!(d.restore_state(&[0.0; 2]), Err(MujocoError::StateLength { expected: 5, got: 2 })));
}
