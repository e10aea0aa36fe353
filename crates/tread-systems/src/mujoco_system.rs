//! [`MujocoSystem`]: any actuated MJCF model, stepped by MuJoCo.

use std::sync::Arc;

use tread_core::{Bounds, Footprint, Invalid, InvalidReason, Plan, Pose2, Propagator, System, Trajectory};
use tread_mujoco::{Data, JointKind, Model, MujocoError, StateLayout};

use crate::error::RobotError;
use crate::mjcf::{base_body, control_bounds, footprint, geom_roles, scalar_or, GeomRole, MAX_SUBSTEPS};

/// Where the base pose lives in qpos.
#[derive(Debug, Clone, Copy, PartialEq)]
enum PoseMap {
    /// A free joint: position at `adr..adr+3`, quaternion (w, x, y, z) at `adr+3..adr+7`.
    Free { adr: usize },
    /// Slide x, slide y and a hinge about z.
    Planar { x: usize, y: usize, yaw: usize },
}

/// A robot simulated by MuJoCo.
///
/// State = the snapshot `[time | qpos | qvel | act | ctrl | qacc_warmstart]` of
/// [`tread_mujoco::StateLayout`] (offset by one: the layout's index 0 is state\[0\]). Restoring it
/// continues the simulation bitwise identically. One planner step is `tread:substeps` MuJoCo
/// timesteps (default 1); the trajectory records the state after each planner step.
///
/// A step is invalid when MuJoCo raises a warning (bad qacc and the like, or a full contact
/// buffer) or an error, when qpos/qvel hold a non-finite number, when the base tilts more
/// than `tread:max_tilt` radians (if the model sets it), when a robot geom touches an obstacle,
/// when a geom of the base body (the chassis) touches the ground ([`GeomRole`]), or, if the
/// model sets `tread:max_airborne`, when the robot has lost its support: more wheels off the
/// ground for longer than the set time than the robot can stand without.
///
/// **Wheels off the ground.** `tread:max_airborne` holds `secs [hanging]`: a wheel (a robot body
/// other than the base whose geoms may touch the ground) off the ground for longer than `secs`
/// counts as lost, and the state is invalid when more than `hanging` wheels are lost at once.
/// `hanging` defaults to all wheels but two: a rigid chassis on twisted ground stands on three
/// wheels or, balanced, on two diagonal ones (the Segway at rest on the ridge's flank does, for
/// seconds), which is no danger; on two wheels of one side it tips (the tilt rule), and with fewer
/// than two on the ground it is in the air. `hanging` 0 is the strict reading: every wheel on the
/// ground within `secs`. With the rule, the state has one more number per wheel after the
/// snapshot: the seconds since that wheel last touched the ground, as recorded at the planner
/// steps (0 at rest). It travels with the tree's states, so a wheel lifted across two edges counts
/// its whole time, and the independent replay finds the same.
pub struct MujocoSystem {
    model: Arc<Model>,
    layout: StateLayout,
    controls: Bounds,
    substeps: usize,
    pose_map: PoseMap,
    footprint: Footprint,
    max_speed: f64,
    max_tilt: Option<f64>,
    name: String,
    roles: Arc<[GeomRole]>,
    /// The world's height fields: a robot at rest is stood on them ([`System::rest_state`]).
    ground: crate::ground::Ground,
    /// The wheels' airborne rule, if the model sets `tread:max_airborne`.
    airborne: Option<Arc<Airborne>>,
}

/// The rule on wheels off the ground: `tread:max_airborne` and the wheels.
#[derive(Debug)]
struct Airborne {
    /// Longest time a wheel may be off the ground before it counts as lost (s).
    max_secs: f64,
    /// How many wheels may be lost at once.
    hanging: usize,
    /// For every geom, the wheel it belongs to.
    wheel_of_geom: Vec<Option<usize>>,
    /// The wheels' body names.
    names: Vec<String>,
}

impl Airborne {
    fn of(model: &Model, base: usize, roles: &[GeomRole]) -> Result<Option<Airborne>, RobotError> {
        let Some(data) = model.numeric("tread:max_airborne") else { return Ok(None) };
        let bad =
            |what: String| Err(RobotError::model(model.origin(), format!("tread:max_airborne is {data:?}: {what}")));
        if !(1..=2).contains(&data.len()) {
            return bad("it holds `secs` or `secs hanging` (one or two numbers)".into());
        }
        let max_secs = data[0];
        if !(max_secs.is_finite() && max_secs > 0.0) {
            return bad(format!("its time {max_secs} must be finite and > 0 (s)"));
        }
        let mut bodies: Vec<usize> = Vec::new();
        let mut wheel_of_geom = vec![None; model.ngeom()];
        for (g, slot) in wheel_of_geom.iter_mut().enumerate() {
            let body = model.geom_body(g);
            if roles[g] == GeomRole::Wheel && body != base {
                let w = bodies.iter().position(|&b| b == body).unwrap_or_else(|| {
                    bodies.push(body);
                    bodies.len() - 1
                });
                *slot = Some(w);
            }
        }
        if bodies.is_empty() {
            return Err(RobotError::model(
                model.origin(),
                "tread:max_airborne is set, but the robot has no wheels (bodies besides its base)",
            ));
        }
        let hanging = match data.get(1) {
            None => bodies.len().saturating_sub(2),
            Some(&h) if h >= 0.0 && h.fract() == 0.0 && (h as usize) < bodies.len() => h as usize,
            Some(&h) => {
                return bad(format!(
                    "its wheels that may hang, {h}, must be a whole number from 0 to {} (the robot has {} wheels)",
                    bodies.len() - 1,
                    bodies.len()
                ))
            }
        };
        let names = bodies
            .iter()
            .map(|&b| model.name(tread_mujoco::ObjectKind::Body, b).map_or(format!("body{b}"), str::to_owned))
            .collect();
        Ok(Some(Airborne { max_secs, hanging, wheel_of_geom, names }))
    }
}

impl std::fmt::Debug for MujocoSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MujocoSystem").field("model", &self.model).field("substeps", &self.substeps).finish()
    }
}

impl MujocoSystem {
    /// Builds the system from a loaded model.
    ///
    /// # Errors
    /// [`RobotError::Model`] if an actuator is unlimited, the base has neither a free joint nor
    /// planar (slide x, slide y, hinge z) joints, or no speed bound can be derived
    /// (`tread:max_speed`, or `tread:wheel_radius` times the largest wheel-speed control).
    pub fn new(model: Arc<Model>) -> Result<Self, RobotError> {
        let controls = control_bounds(&model)?;
        let base = base_body(&model)?;
        let pose_map = pose_map(&model, base)?;
        let footprint = footprint(&model)?;
        let substeps = scalar_or(&model, "tread:substeps", 1.0)?;
        if !(1.0..=f64::from(MAX_SUBSTEPS)).contains(&substeps) || substeps.fract() != 0.0 {
            return Err(RobotError::model(
                model.origin(),
                format!("tread:substeps is {substeps}; it must be a whole number in 1..={}", MAX_SUBSTEPS),
            ));
        }
        let max_ctrl = controls.lo().iter().chain(controls.hi()).fold(0.0f64, |m, v| m.max(v.abs()));
        let max_speed = match (model.numeric("tread:max_speed"), model.numeric("tread:wheel_radius")) {
            (Some(_), _) => scalar_or(&model, "tread:max_speed", 0.0)?,
            (None, Some(_)) => scalar_or(&model, "tread:wheel_radius", 0.0)? * max_ctrl,
            (None, None) => {
                return Err(RobotError::model(
                    model.origin(),
                    "set <numeric name=\"tread:max_speed\"> (m/s) or tread:wheel_radius: the planner's \
                     time heuristic needs a speed bound (this model has no <text name=\"tread:system\">, so \
                     MuJoCo simulates it; an analytic drive names itself with tread:system = \
                     diff_drive_first_order or diff_drive_second_order)",
                ))
            }
        };
        let max_tilt = model.numeric("tread:max_tilt").map(|_| scalar_or(&model, "tread:max_tilt", 0.0)).transpose()?;
        if let Some(t) = max_tilt.filter(|t| *t <= 0.0) {
            return Err(RobotError::model(model.origin(), format!("tread:max_tilt is {t}; it must be > 0 (rad)")));
        }
        let name = match model.model_name() {
            "" => "mujoco".to_owned(),
            n => n.to_owned(),
        };
        // obstacles: world-body geoms other than the ground; touching one is invalid, and so is
        // the chassis touching the ground
        let roles: Arc<[GeomRole]> = geom_roles(&model, base)?.into();
        let ground = crate::ground::Ground { fields: crate::ground::height_fields(&model)?, patches: Vec::new() };
        let airborne = Airborne::of(&model, base, &roles)?.map(Arc::new);
        Ok(MujocoSystem {
            airborne,
            roles,
            ground,
            layout: model.state_layout(),
            model,
            controls,
            substeps: substeps as usize,
            pose_map,
            footprint,
            max_speed,
            max_tilt,
            name,
        })
    }

    /// The MuJoCo model.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Layout of the state vector.
    pub fn layout(&self) -> StateLayout {
        self.layout
    }

    /// MuJoCo timesteps per planner step.
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// A propagator with its own `mjData` (the concrete type, for direct access to the data).
    ///
    /// # Errors
    /// If MuJoCo cannot allocate the data.
    pub fn mujoco_propagator(&self) -> Result<MujocoPropagator, MujocoError> {
        Ok(MujocoPropagator {
            data: Data::new(self.model.clone())?,
            layout: self.layout,
            controls: self.controls.clone(),
            substeps: self.substeps,
            pose_map: self.pose_map,
            max_tilt: self.max_tilt,
            roles: self.roles.clone(),
            step_secs: self.step_secs(),
            airborne: self.airborne.clone(),
            off_ground: vec![0.0; self.wheel_count()],
            touching: vec![false; self.wheel_count()],
        })
    }

    /// The wheels the airborne rule watches (0 without `tread:max_airborne`): the state's last
    /// numbers, one per wheel.
    pub fn wheel_count(&self) -> usize {
        self.airborne.as_ref().map_or(0, |a| a.names.len())
    }

    /// `tread:max_airborne` (s), if the model sets it.
    pub fn max_airborne_secs(&self) -> Option<f64> {
        self.airborne.as_ref().map(|a| a.max_secs)
    }

    /// Whether geom `g` is an obstacle (a world-body geom that is not ground): a MuJoCo contact
    /// between the robot and one makes the state invalid.
    pub fn is_obstacle_geom(&self, g: usize) -> bool {
        self.roles.get(g) == Some(&GeomRole::Obstacle)
    }

    /// What geom `g` is to the planner (`None` past the model's geoms).
    pub fn geom_role(&self, g: usize) -> Option<GeomRole> {
        self.roles.get(g).copied()
    }
}

fn pose_map(model: &Model, base: usize) -> Result<PoseMap, RobotError> {
    let joints = model.body_joints(base);
    let first = joints.start;
    if !joints.is_empty() && model.joint_kind(first) == JointKind::Free {
        return Ok(PoseMap::Free { adr: model.joint_qpos_adr(first) });
    }
    let (mut x, mut y, mut yaw) = (None, None, None);
    for j in joints {
        let axis = model.joint_axis(j);
        let along = |k: usize| (axis[k].abs() - 1.0).abs() < 1e-9;
        match model.joint_kind(j) {
            JointKind::Slide if along(0) => x = Some(model.joint_qpos_adr(j)),
            JointKind::Slide if along(1) => y = Some(model.joint_qpos_adr(j)),
            JointKind::Hinge if along(2) => yaw = Some(model.joint_qpos_adr(j)),
            _ => {}
        }
    }
    match (x, y, yaw) {
        (Some(x), Some(y), Some(yaw)) => Ok(PoseMap::Planar { x, y, yaw }),
        _ => Err(RobotError::model(
            model.origin(),
            "the base body needs a <freejoint> or slide-x, slide-y and hinge-z joints to have a planar pose",
        )),
    }
}

/// Tilt of the body's z axis from the world's vertical (rad).
fn tilt_of(q: &[f64]) -> f64 {
    let zz = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]);
    zz.clamp(-1.0, 1.0).acos()
}

impl PoseMap {
    fn pose(&self, qpos: &[f64]) -> Pose2 {
        match *self {
            PoseMap::Free { adr } => {
                Pose2::new(qpos[adr], qpos[adr + 1], tread_core::yaw_of_quat(&qpos[adr + 3..adr + 7]))
            }
            PoseMap::Planar { x, y, yaw } => Pose2::new(qpos[x], qpos[y], qpos[yaw]),
        }
    }
}

impl System for MujocoSystem {
    fn name(&self) -> &str {
        &self.name
    }
    fn state_dim(&self) -> usize {
        self.layout.len() + self.wheel_count()
    }
    fn state_names(&self) -> Vec<String> {
        let l = self.layout;
        let mut names = vec!["time".to_owned()];
        names.extend((0..l.nq).map(|i| format!("qpos[{i}]")));
        names.extend((0..l.nv).map(|i| format!("qvel[{i}]")));
        names.extend((0..l.na).map(|i| format!("act[{i}]")));
        names.extend((0..l.nu).map(|i| format!("ctrl[{i}]")));
        names.extend((0..l.nv).map(|i| format!("qacc_warmstart[{i}]")));
        if let Some(a) = &self.airborne {
            names.extend(a.names.iter().map(|n| format!("airborne_s[{n}]")));
        }
        names
    }
    fn control_bounds(&self) -> &Bounds {
        &self.controls
    }
    fn step_secs(&self) -> f64 {
        self.model.timestep_secs() * self.substeps as f64
    }
    fn pose(&self, state: &[f64]) -> Pose2 {
        self.pose_map.pose(&state[self.layout.qpos()])
    }
    fn footprint(&self) -> &Footprint {
        &self.footprint
    }
    fn max_speed_mps(&self) -> f64 {
        self.max_speed
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        out.fill(0.0);
        let qpos = &mut out[self.layout.qpos()];
        qpos.copy_from_slice(self.model.qpos0());
        match self.pose_map {
            PoseMap::Free { adr } => {
                qpos[adr] = pose.x;
                qpos[adr + 1] = pose.y;
                // on a height field, lifted by the highest ground under its footprint, so that it
                // starts on the ground or just above it and settles (never inside it)
                if !self.ground.is_flat() {
                    let (s, c) = pose.theta.sin_cos();
                    let lift = self
                        .footprint
                        .vertices()
                        .iter()
                        .map(|v| self.ground.height_at(pose.x + c * v[0] - s * v[1], pose.y + s * v[0] + c * v[1]))
                        .fold(self.ground.height_at(pose.x, pose.y), f64::max);
                    qpos[adr + 2] += lift;
                }
                let (s, c) = (0.5 * pose.theta).sin_cos();
                qpos[adr + 3..adr + 7].copy_from_slice(&[c, 0.0, 0.0, s]);
            }
            PoseMap::Planar { x, y, yaw } => {
                qpos[x] = pose.x;
                qpos[y] = pose.y;
                qpos[yaw] = pose.theta;
            }
        }
    }
    fn propagator_bytes(&self) -> usize {
        // one mjData made for the count (once per run): MuJoCo sizes its buffer itself
        Data::new(self.model.clone()).map_or(0, |d| d.heap_bytes() + std::mem::size_of::<MujocoPropagator>())
    }
    fn propagator(&self) -> Box<dyn Propagator> {
        match self.mujoco_propagator() {
            Ok(p) => Box::new(p),
            // mj_makeData only fails when memory runs out; a planner cannot go on without it.
            Err(e) => panic!("cannot allocate MuJoCo data for {}: {e}", self.model.origin()),
        }
    }
}

/// A [`Propagator`] owning one `mjData`.
pub struct MujocoPropagator {
    data: Data,
    layout: StateLayout,
    controls: Bounds,
    substeps: usize,
    pose_map: PoseMap,
    max_tilt: Option<f64>,
    roles: Arc<[GeomRole]>,
    step_secs: f64,
    airborne: Option<Arc<Airborne>>,
    /// Seconds each wheel has been off the ground, at the last state.
    off_ground: Vec<f64>,
    /// Scratch: which wheels touch the ground at this step.
    touching: Vec<bool>,
}

impl MujocoPropagator {
    /// The underlying MuJoCo data (its state is the last propagated one).
    pub fn data(&self) -> &Data {
        &self.data
    }

    fn check(&self, index: usize) -> Result<(), Invalid> {
        let d = &self.data;
        let qpos = d.qpos();
        for (offset, v) in [(self.layout.qpos().start, qpos), (self.layout.qvel().start, d.qvel())] {
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(Invalid { state_index: index, reason: InvalidReason::NonFinite { dim: offset + i } });
            }
        }
        if let (Some(limit), PoseMap::Free { adr }) = (self.max_tilt, self.pose_map) {
            let tilt = tilt_of(&qpos[adr + 3..adr + 7]);
            if tilt > limit {
                return Err(Invalid {
                    state_index: index,
                    reason: InvalidReason::Rule(format!("base tilted {tilt:.3} rad > tread:max_tilt {limit}")),
                });
            }
        }
        // contacts are those of the last step (a restored start state has none computed yet)
        if index > 0 {
            for i in 0..d.ncon() {
                let (a, b) = d.contact_geoms(i);
                let (ra, rb) = (self.roles[a], self.roles[b]);
                let name = |g| d.model().name(tread_mujoco::ObjectKind::Geom, g).unwrap_or("?").to_owned();
                let rule = match (ra, rb) {
                    // an obstacle against a robot geom (world geoms never collide with each other)
                    (GeomRole::Obstacle, GeomRole::Chassis | GeomRole::Wheel) => {
                        format!("robot geom {:?} touches obstacle {:?}", name(b), name(a))
                    }
                    (GeomRole::Chassis | GeomRole::Wheel, GeomRole::Obstacle) => {
                        format!("robot geom {:?} touches obstacle {:?}", name(a), name(b))
                    }
                    (GeomRole::Ground, GeomRole::Chassis) => {
                        format!("the chassis ({:?}) touches the ground ({:?})", name(b), name(a))
                    }
                    (GeomRole::Chassis, GeomRole::Ground) => {
                        format!("the chassis ({:?}) touches the ground ({:?})", name(a), name(b))
                    }
                    _ => continue,
                };
                return Err(Invalid { state_index: index, reason: InvalidReason::Rule(rule) });
            }
        }
        Ok(())
    }

    /// The airborne rule after step `index` (> 0): each wheel's time off the ground advanced by a
    /// planner step, or set to 0 where it touches the ground; invalid past the limit.
    fn check_airborne(&mut self, index: usize) -> Result<(), Invalid> {
        let Some(a) = &self.airborne else { return Ok(()) };
        self.touching.fill(false);
        let d = &self.data;
        for i in 0..d.ncon() {
            let (g1, g2) = d.contact_geoms(i);
            for (g, other) in [(g1, g2), (g2, g1)] {
                if let (Some(w), GeomRole::Ground) = (a.wheel_of_geom[g], self.roles[other]) {
                    self.touching[w] = true;
                }
            }
        }
        for (w, t) in self.off_ground.iter_mut().enumerate() {
            *t = if self.touching[w] { 0.0 } else { *t + self.step_secs };
        }
        let is_lost = |t: f64| t > a.max_secs + 1e-9;
        let lost = self.off_ground.iter().filter(|&&t| is_lost(t)).count();
        if lost <= a.hanging {
            return Ok(());
        }
        let mut which = String::new();
        for (w, &t) in self.off_ground.iter().enumerate().filter(|&(_, &t)| is_lost(t)) {
            use std::fmt::Write;
            let _ = write!(which, "{}{:?} for {t:.2} s", if which.is_empty() { "" } else { ", " }, a.names[w]);
        }
        Err(Invalid {
            state_index: index,
            reason: InvalidReason::Rule(format!(
                "{lost} wheels off the ground for longer than tread:max_airborne {} s ({which}); at most {} may hang",
                a.max_secs, a.hanging
            )),
        })
    }
}

impl MujocoPropagator {
    /// Appends the current state (the snapshot, then the wheels' times off the ground).
    fn push_state(&self, out: &mut Trajectory) {
        let (data, n, off) = (&self.data, self.layout.len(), &self.off_ground);
        out.push_with(|slot| {
            data.save_state(&mut slot[..n]).expect("slot has the layout's length");
            slot[n..].copy_from_slice(off);
        });
    }
}

impl Propagator for MujocoPropagator {
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid> {
        let snapshot = self.layout.len();
        let dim = snapshot + self.off_ground.len();
        out.reset(dim, self.data.model().timestep_secs() * self.substeps as f64);
        let bad = |what| Invalid { state_index: 0, reason: InvalidReason::BadInput(what) };
        if plan.control_dim() != self.controls.dim() {
            return Err(bad("plan of wrong control dimension"));
        }
        if plan.segments().any(|s| !self.controls.contains(s.control)) {
            return Err(bad("control outside the actuators' ctrlrange"));
        }
        if start.len() != dim {
            return Err(bad("start state of wrong dimension"));
        }
        self.data.restore_state(&start[..snapshot]).map_err(|_| bad("start state of wrong dimension"))?;
        self.off_ground.copy_from_slice(&start[snapshot..]);
        out.reserve(plan.total_steps() as usize + 1);
        out.push(start);
        self.check(0)?;
        let mut index = 0;
        for seg in plan.segments() {
            self.data.ctrl_mut().copy_from_slice(seg.control);
            for _ in 0..seg.steps {
                index += 1;
                let stepped = if self.substeps == 1 { self.data.step() } else { self.data.step_n(self.substeps) };
                if stepped.is_ok() {
                    // before the state is written: it records the wheels' times
                    self.check_airborne(index).inspect_err(|_| self.push_state(out))?;
                }
                self.push_state(out);
                if let Err(e) = stepped {
                    return Err(Invalid { state_index: index, reason: InvalidReason::Simulator(e.to_string()) });
                }
                self.check(index)?;
            }
        }
        Ok(())
    }
}
