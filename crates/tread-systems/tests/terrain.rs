//! The Segway on MuJoCo terrain: the built-in terrain scenes' ground (height fields and a
//! friction patch, none of them obstacles), a robot stood on the ground at rest, the chassis
//! touching the ground made invalid, and the steep cells of the planner's grid.

use tread_core::{InvalidReason, Plan, Pose2, Trajectory};
use tread_systems::{builtin, GeomRole, Robot, RobotKind, Scene};
use tread_world::{Terrain, SHIPPED_TERRAINS};

fn scene(name: &str) -> (Robot, Scene) {
    builtin::scene(name).expect("built in").expect("loads")
}

fn state_at(r: &Robot, pose: Pose2) -> Vec<f64> {
    let mut s = vec![0.0; r.system.state_dim()];
    r.system.rest_state(pose, &mut s);
    s
}

fn hold(r: &Robot, start: &[f64], control: [f64; 2], secs: f64) -> Result<Trajectory, tread_core::Invalid> {
    let mut plan = Plan::new(2);
    plan.push(&control, (secs / r.system.step_secs()).round() as u32);
    let mut t = Trajectory::default();
    r.system.propagator().propagate(start, &plan, &mut t).map(|()| t)
}

/// The base's height (qpos z of the free joint: state[0] is time, qpos starts at 1).
fn base_z(state: &[f64]) -> f64 {
    state[1 + 2]
}

#[test]
fn the_shipped_height_fields_are_the_generators_and_the_ground_is_no_obstacle() {
    for (file, kind, seed, size) in SHIPPED_TERRAINS {
        let bytes = builtin::TERRAIN_FILES.iter().find(|(f, _)| *f == file).expect("embedded").1;
        let shipped = Terrain::from_mujoco_hfield(bytes, file).expect("reads");
        assert_eq!(
            shipped,
            Terrain::generate(kind, size, size, seed).unwrap(),
            "{file}: `tread world terrains` writes it"
        );
    }
    for name in ["ridge", "valley", "bumps"] {
        let (r, s) = scene(name);
        assert_eq!(r.kind, RobotKind::Mujoco);
        assert!(s.obstacles.is_empty(), "{name}: {:?}", s.obstacles);
        assert_eq!(s.ground.fields.len(), 1, "{name}");
        assert!(!s.ground.is_flat());
        assert_eq!(s.max_slope_rad, Some(0.6), "{name}: the Segway's tread:max_tilt");
    }
    let (_, valley) = scene("valley");
    let patch = valley.ground.patch_at(10.0, 10.0).expect("the valley's floor is the slippery patch");
    assert_eq!((patch.name.as_str(), patch.friction), ("slippery_floor", 0.3));
    assert!(valley.ground.patch_at(10.0, 17.0).is_none());
    // the flat scenes have none
    let (_, pillars) = scene("pillars");
    assert!(pillars.ground.is_flat() && pillars.ground.patches.is_empty());
}

#[test]
fn a_robot_at_rest_stands_on_the_ground_and_stays_valid_at_a_standstill() {
    let (r, s) = scene("ridge");
    // a spot on the ridge's flank well above the floor and gentle enough to stand on
    let res = s.resolution_m;
    let (x, y) = (0..200)
        .flat_map(|i| (0..200).map(move |j| (res * (i as f64 + 0.5), res * (j as f64 + 0.5))))
        .find(|&(x, y)| {
            (3.0..17.0).contains(&x) && s.ground.height_at(x, y) > 0.4 && s.ground.slope_at(x, y, 1.5) < 0.15
        })
        .expect("the ridge has a gentle spot 0.4 m up");
    let ground = s.ground.height_at(x, y);
    let start = state_at(&r, Pose2::new(x, y, 0.0));
    assert!(base_z(&start) >= 0.3493 + ground - 1e-9, "lifted onto the ground: {}", base_z(&start));
    let t = hold(&r, &start, [0.0, 0.0], 2.0).expect("standing still on gentle ground is valid");
    // it settled onto the ground, not through it: the base stays its rest height above it
    let z = base_z(t.last().unwrap());
    assert!((z - (0.3493 + ground)).abs() < 0.1, "base at {z} over ground {ground} at {x},{y}");
    // and driving over the bumps keeps it valid
    let (r, _) = scene("bumps");
    let start = state_at(&r, Pose2::new(2.0, 2.0, 0.785));
    hold(&r, &start, [4.0, 4.0], 3.0).expect("the chassis clears 0.15 m bumps");
}

#[test]
fn the_chassis_touching_the_ground_is_invalid() {
    // a step of ground (named in tread:ground) 0.25 m high between the wheels, under a chassis
    // whose underside is 0.21 m up: high-centred
    let scene = r#"<mujoco model="step">
      <include file="segway_rmp440le.xml"/>
      <custom>
        <numeric name="tread:workspace" data="0 0 4 4"/>
        <numeric name="tread:resolution" data="0.1"/>
        <text name="tread:ground" data="step"/>
      </custom>
      <worldbody>
        <geom name="step" type="box" size="0.15 0.2 0.125" pos="2 2 0.125" contype="0" conaffinity="3"/>
      </worldbody>
    </mujoco>"#;
    let segway = builtin::ROBOTS.iter().find(|(n, _)| *n == "segway").expect("built in").1;
    let (r, s) = tread_systems::load_scene_str("step", scene, &[("segway_rmp440le.xml", segway.as_bytes())]).unwrap();
    assert!(s.obstacles.is_empty(), "the step is ground");
    assert_eq!(s.ground.patches.len(), 1);
    let sys = tread_systems::MujocoSystem::new(r.model.clone()).expect("the scene's robot");
    let chassis = (0..r.model.ngeom()).find(|&g| sys.geom_role(g) == Some(GeomRole::Chassis)).expect("a chassis geom");
    assert!(!sys.is_obstacle_geom(chassis));
    let start = state_at(&r, Pose2::new(2.0, 2.0, 0.0));
    let e = hold(&r, &start, [0.0, 0.0], 0.5).unwrap_err();
    assert!(
        matches!(e.reason, InvalidReason::Rule(ref m) if m.contains("the chassis (\"chassis\") touches the ground (\"step\")")),
        "{e}"
    );
    // beside the step it stands
    let start = state_at(&r, Pose2::new(1.0, 1.0, 0.0));
    hold(&r, &start, [0.0, 0.0], 0.5).expect("on the flat floor beside it");
}

#[test]
fn the_planners_grid_blocks_the_ridges_steep_flanks_and_not_its_pass_or_the_flat() {
    let (_, s) = scene("ridge");
    let res = s.resolution_m;
    let steep: Vec<(f64, f64)> = (0..200)
        .flat_map(|i| (0..200).map(move |j| (res * (i as f64 + 0.5), res * (j as f64 + 0.5))))
        .filter(|&(x, y)| s.too_steep(x, y))
        .collect();
    assert!(!steep.is_empty(), "the ridge has flanks steeper than 0.6 rad");
    // every blocked cell is steeper than the limit by the scene's own measure, and lies on the ridge
    for &(x, y) in &steep {
        assert!(s.ground.slope_at(x, y, s.slope_baseline_m) > 0.6);
        assert!(s.ground.height_at(x, y) > 0.05, "{x},{y}");
    }
    // start and goal are on open ground, and a way across exists: some column of the field has no
    // steep cell (the pass)
    let (sx, sy) = (s.start.unwrap().x, s.start.unwrap().y);
    assert!(!s.blocks_cell(sx, sy, res));
    let open_column = (0..200).any(|i| {
        let x = res * (i as f64 + 0.5);
        (0..200).all(|j| !s.too_steep(x, res * (j as f64 + 0.5)))
    });
    assert!(open_column, "the pass leaves a column open");
    // a flat scene blocks nothing for steepness
    let (_, flat) = scene("pillars");
    assert!(!flat.too_steep(1.0, 1.0));
}

/// The built-in Segway in a flat scene whose `<custom>` holds `custom` (a workspace and a
/// resolution are added).
fn segway_scene(custom: &str) -> Result<(Robot, Scene), tread_systems::RobotError> {
    let xml = format!(
        r#"<mujoco model="flat">
      <include file="segway_rmp440le.xml"/>
      <custom>
        <numeric name="tread:workspace" data="0 0 4 4"/>
        <numeric name="tread:resolution" data="0.1"/>
        {custom}
      </custom>
    </mujoco>"#
    );
    let segway = builtin::ROBOTS.iter().find(|(n, _)| *n == "segway").expect("built in").1;
    tread_systems::load_scene_str("flat", &xml, &[("segway_rmp440le.xml", segway.as_bytes())])
}

/// `start` lifted `dz` metres, at rest.
fn lifted(start: &[f64], dz: f64) -> Vec<f64> {
    let mut s = start.to_vec();
    s[1 + 2] += dz;
    s
}

#[test]
fn wheels_off_the_ground_too_long_make_a_state_invalid_and_their_time_travels_with_the_state() {
    let (r, _) = scene("ridge");
    let names = r.system.state_names();
    let timers: Vec<&String> = names.iter().filter(|n| n.starts_with("airborne_s[")).collect();
    assert_eq!(
        timers,
        ["airborne_s[front_left]", "airborne_s[rear_left]", "airborne_s[front_right]", "airborne_s[rear_right]"]
    );
    assert_eq!(names.len(), r.system.state_dim());
    // on open ground near the ridge scene's corner, at rest: every timer 0
    let start = state_at(&r, Pose2::new(1.5, 1.5, 0.0));
    assert!(start[start.len() - 4..].iter().all(|&t| t == 0.0));
    // dropped from 1.6 m: free fall takes sqrt(2 · 1.6 / 9.81) = 0.57 s > 0.5 s, so all four
    // wheels are lost at the first planner step past 0.5 s
    let e = hold(&r, &lifted(&start, 1.6), [0.0, 0.0], 1.5).unwrap_err();
    let step = r.system.step_secs();
    assert_eq!(e.state_index, (0.5 / step).floor() as usize + 1, "{e}");
    assert!(
        matches!(e.reason, InvalidReason::Rule(ref m) if m.starts_with("4 wheels off the ground for longer than tread:max_airborne 0.5 s (\"front_left\" for 0.55 s")),
        "{e}"
    );
    // dropped from 0.6 m (0.35 s in the air) it lands and stands: valid, timers back to 0
    let t = hold(&r, &lifted(&start, 0.6), [0.0, 0.0], 1.5).expect("a short drop lands within the limit");
    let last = t.last().unwrap();
    assert!(last[last.len() - 4..].iter().all(|&t| t == 0.0), "{:?}", &last[last.len() - 4..]);
    // the time counts across edges: 0.3 s of the 1.6 m fall, then the rest from its last state,
    // fails where the whole fall did; the same state with its timers cleared lands in time
    // (0.27 s more)
    let first = hold(&r, &lifted(&start, 1.6), [0.0, 0.0], 0.3).expect("0.3 s in the air is allowed");
    let mid = first.last().unwrap().to_vec();
    assert!(mid[mid.len() - 4..].iter().all(|&t| (t - 0.3).abs() < 1e-9), "{:?}", &mid[mid.len() - 4..]);
    let e = hold(&r, &mid, [0.0, 0.0], 1.2).unwrap_err();
    assert_eq!(e.state_index, (0.2 / step).floor() as usize + 1, "{e}");
    let mut cleared = mid.clone();
    let n = cleared.len();
    cleared[n - 4..].fill(0.0);
    hold(&r, &cleared, [0.0, 0.0], 1.2).expect("the rest of the fall alone is within the limit");
    // the same start and plan give the same trajectory, bit for bit
    let a = hold(&r, &lifted(&start, 0.6), [2.0, -2.0], 1.0).unwrap();
    let b = hold(&r, &lifted(&start, 0.6), [2.0, -2.0], 1.0).unwrap();
    assert_eq!(a.states().collect::<Vec<_>>(), b.states().collect::<Vec<_>>());
}

#[test]
fn the_airborne_rule_reads_its_settings_and_refuses_bad_ones() {
    // without it the state is MuJoCo's snapshot alone, and a 2.5 m fall is valid
    let (plain, _) = segway_scene("").unwrap();
    let (strict, _) = segway_scene(r#"<numeric name="tread:max_airborne" data="0.5 0"/>"#).unwrap();
    assert_eq!(strict.system.state_dim(), plain.system.state_dim() + 4);
    let start = state_at(&plain, Pose2::new(2.0, 2.0, 0.0));
    hold(&plain, &lifted(&start, 2.5), [0.0, 0.0], 1.5).expect("no rule, no limit");
    // `0.5 0`: no wheel may hang; standing on the flat floor all four touch, so it stays valid
    let s = state_at(&strict, Pose2::new(2.0, 2.0, 0.0));
    hold(&strict, &s, [3.0, 3.0], 2.0).expect("all four wheels on the flat floor");
    for (data, expect) in [
        ("0", "its time 0 must be finite and > 0 (s)"),
        ("-1", "its time -1 must be finite and > 0 (s)"),
        ("0.5 4", "its wheels that may hang, 4, must be a whole number from 0 to 3 (the robot has 4 wheels)"),
        ("0.5 1.5", "its wheels that may hang, 1.5, must be a whole number"),
        ("0.5 1 2", "it holds `secs` or `secs hanging` (one or two numbers)"),
    ] {
        let e = segway_scene(&format!(r#"<numeric name="tread:max_airborne" data="{data}"/>"#)).unwrap_err();
        assert!(e.to_string().contains("tread:max_airborne is [") && e.to_string().contains(expect), "{data}: {e}");
    }
}

#[test]
fn the_fields_slope_rate_is_one_on_the_level_rises_with_slope_and_is_infinite_past_the_limit() {
    let (_, s) = scene("ridge");
    assert!(s.has_slopes());
    let res = s.resolution_m;
    let cells: Vec<(f64, f64)> =
        (0..200).flat_map(|i| (0..200).map(move |j| (res * (i as f64 + 0.5), res * (j as f64 + 0.5)))).collect();
    for &(x, y) in &cells {
        let slope = s.ground.slope_at(x, y, s.slope_baseline_m) / 0.6;
        let rate = s.slope_rate(x, y);
        if slope > 1.0 {
            assert!(rate.is_infinite() && s.too_steep(x, y), "{x},{y}");
        } else {
            assert!((rate - (1.0 + tread_systems::SLOPE_RATE_WEIGHT * slope * slope)).abs() < 1e-12);
        }
    }
    assert!(cells.iter().any(|&(x, y)| (s.slope_rate(x, y) - 1.0).abs() < 1e-3), "level ground");
    assert!(cells.iter().any(|&(x, y)| s.slope_rate(x, y) > 2.0 && s.slope_rate(x, y).is_finite()), "climbable slopes");
    // flat scenes, and robots without a tilt limit, weigh nothing
    let (_, flat) = scene("pillars");
    assert!(!flat.has_slopes() && flat.slope_rate(1.0, 1.0) == 1.0);
}

#[test]
fn random_drives_over_the_terrains_end_only_by_the_rules_never_in_a_full_contact_buffer() {
    // the Segway's MJCF sizes MuJoCo's contact buffer for the flat floor (nconmax 64), and each
    // tyre meets several of a height field's prisms: 4 s random plans from open starts on each
    // terrain end valid or by a rule (tilt, wheels), never by a MuJoCo warning
    use rand::{Rng, SeedableRng};
    for name in ["ridge", "valley", "bumps"] {
        let (r, s) = scene(name);
        let sys = &r.system;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut p = sys.propagator();
        let mut t = Trajectory::default();
        let [_, _, w, h] = s.workspace;
        let (mut valid, mut by_rule, mut tried) = (0, 0, 0);
        while tried < 100 {
            let (x, y) = (rng.random_range(1.5..w - 1.5), rng.random_range(1.5..h - 1.5));
            if s.too_steep(x, y) {
                continue;
            }
            tried += 1;
            let start = state_at(&r, Pose2::new(x, y, rng.random_range(-3.0..3.0)));
            let mut plan = Plan::new(2);
            let mut u = [0.0; 2];
            for _ in 0..4 {
                sys.control_bounds().sample_into(&mut rng, &mut u);
                plan.push(&u, 20);
            }
            match p.propagate(&start, &plan, &mut t) {
                Ok(()) => valid += 1,
                Err(e) => {
                    assert!(matches!(e.reason, InvalidReason::Rule(_)), "{name}: {e}");
                    by_rule += 1;
                }
            }
        }
        assert!(valid >= 50, "{name}: {valid} of 100 random drives valid ({by_rule} ended by a rule)");
    }
}
