//! Analytic differential drives (ML4KP's "treaded vehicle" parameterisation).

use tread_core::{
    wrap_angle, Bounds, Footprint, Invalid, InvalidReason, MotionRates, Plan, Pose2, Propagator, System, Trajectory,
};

/// Parameters shared by both differential drives, read from the robot's MJCF.
#[derive(Debug, Clone, PartialEq)]
pub struct DiffDriveParams {
    /// Distance between the track centre lines (m): θ' = (v_r − v_l) / track_width.
    pub track_width_m: f64,
    /// Control bounds: track speeds (first order) or accelerations (second order), left then right.
    pub controls: Bounds,
    /// Propagation step (s).
    pub step_secs: f64,
    /// Outline seen from above.
    pub footprint: Footprint,
}

/// The checks every analytic propagator makes first: the start's and the plan's dimensions, the
/// controls inside their bounds, a finite start.
pub(crate) fn check_inputs(start: &[f64], dim: usize, plan: &Plan, controls: &Bounds) -> Result<(), Invalid> {
    let bad = |what| Err(Invalid { state_index: 0, reason: InvalidReason::BadInput(what) });
    if start.len() != dim {
        return bad("start state of wrong dimension");
    }
    if plan.control_dim() != controls.dim() {
        return bad("plan of wrong control dimension");
    }
    if plan.segments().any(|s| !controls.contains(s.control)) {
        return bad("control outside the control bounds");
    }
    if let Some(dim) = start.iter().position(|v| !v.is_finite()) {
        return Err(Invalid { state_index: 0, reason: InvalidReason::NonFinite { dim } });
    }
    Ok(())
}

/// First-order differential drive: state (x, y, θ), controls (v_l, v_r) in m/s.
///
/// Propagation is exact: with constant track speeds the robot moves on a circular arc
/// (v = (v_l+v_r)/2, ω = (v_r−v_l)/b) or a straight line, so the state after each step is the
/// closed-form solution, not an integration. θ is wrapped into (−π, π] after every step.
#[derive(Debug, Clone)]
pub struct FirstOrderDiffDrive {
    p: DiffDriveParams,
}

impl FirstOrderDiffDrive {
    /// The system with these parameters.
    pub fn new(p: DiffDriveParams) -> Self {
        FirstOrderDiffDrive { p }
    }

    /// Its parameters.
    pub fn params(&self) -> &DiffDriveParams {
        &self.p
    }
}

/// Exact pose after `dt` at speed `v` and turn rate `w` from (x, y, θ).
#[inline]
pub(crate) fn arc(x: f64, y: f64, th: f64, v: f64, w: f64, dt: f64) -> (f64, f64, f64) {
    let th1 = th + w * dt;
    if w.abs() < 1e-9 {
        // Second-order Taylor of the arc in w keeps the formula smooth at w -> 0.
        let thm = th + 0.5 * w * dt;
        (x + v * dt * thm.cos(), y + v * dt * thm.sin(), th1)
    } else {
        let r = v / w;
        (x + r * (th1.sin() - th.sin()), y - r * (th1.cos() - th.cos()), th1)
    }
}

impl System for FirstOrderDiffDrive {
    fn name(&self) -> &str {
        "diff_drive_first_order"
    }
    fn state_dim(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "theta"].map(String::from).to_vec()
    }
    fn control_bounds(&self) -> &Bounds {
        &self.p.controls
    }
    fn step_secs(&self) -> f64 {
        self.p.step_secs
    }
    fn pose(&self, s: &[f64]) -> Pose2 {
        Pose2::new(s[0], s[1], s[2])
    }
    fn footprint(&self) -> &Footprint {
        &self.p.footprint
    }
    fn max_speed_mps(&self) -> f64 {
        let c = &self.p.controls;
        c.lo().iter().chain(c.hi()).fold(0.0, |m, v| m.max(v.abs()))
    }
    fn cheap_to_propagate(&self) -> bool {
        true
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        out.copy_from_slice(&[pose.x, pose.y, wrap_angle(pose.theta)]);
    }
    fn propagator(&self) -> Box<dyn Propagator> {
        Box::new(self.clone())
    }
}

impl Propagator for FirstOrderDiffDrive {
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid> {
        out.reset(3, self.p.step_secs);
        check_inputs(start, 3, plan, &self.p.controls)?;
        out.reserve(plan.total_steps() as usize + 1);
        out.push(start);
        let (mut x, mut y, mut th) = (start[0], start[1], start[2]);
        let dt = self.p.step_secs;
        for seg in plan.segments() {
            let (vl, vr) = (seg.control[0], seg.control[1]);
            let v = 0.5 * (vl + vr);
            let w = (vr - vl) / self.p.track_width_m;
            for _ in 0..seg.steps {
                let (nx, ny, nth) = arc(x, y, th, v, w, dt);
                x = nx;
                y = ny;
                th = wrap_angle(nth);
                out.push(&[x, y, th]);
            }
        }
        Ok(())
    }
}

/// Second-order differential drive: state (x, y, θ, v_l, v_r), controls (a_l, a_r) in m/s².
///
/// Integrated with classic RK4, `substeps` per planner step. The track speeds are linear in time
/// within a step, so checking `|v| <= track_speed_limit` at the step ends checks the whole step.
#[derive(Debug, Clone)]
pub struct SecondOrderDiffDrive {
    p: DiffDriveParams,
    speed_limit: f64,
    substeps: u32,
    /// The largest track acceleration the controls allow (m/s²), for `min_secs_to_travel`.
    max_accel: f64,
}

impl SecondOrderDiffDrive {
    /// The system with these parameters, a track-speed limit (m/s) and RK4 substeps per step.
    pub fn new(p: DiffDriveParams, track_speed_limit_mps: f64, substeps: u32) -> Self {
        let c = &p.controls;
        let max_accel = (0..c.dim()).map(|i| c.lo()[i].abs().max(c.hi()[i].abs())).fold(0.0, f64::max);
        SecondOrderDiffDrive { p, speed_limit: track_speed_limit_mps, substeps: substeps.max(1), max_accel }
    }

    /// Its parameters.
    pub fn params(&self) -> &DiffDriveParams {
        &self.p
    }

    /// The track-speed limit (m/s).
    pub fn track_speed_limit_mps(&self) -> f64 {
        self.speed_limit
    }

    #[inline]
    fn deriv(&self, s: &[f64; 5], a: [f64; 2]) -> [f64; 5] {
        let v = 0.5 * (s[3] + s[4]);
        let (sn, cs) = s[2].sin_cos();
        [v * cs, v * sn, (s[4] - s[3]) / self.p.track_width_m, a[0], a[1]]
    }

    /// One RK4 step of length h.
    #[inline]
    pub(crate) fn rk4(&self, s: &[f64; 5], a: [f64; 2], h: f64) -> [f64; 5] {
        let add = |s: &[f64; 5], k: &[f64; 5], f: f64| std::array::from_fn(|i| s[i] + f * k[i]);
        let k1 = self.deriv(s, a);
        let k2 = self.deriv(&add(s, &k1, 0.5 * h), a);
        let k3 = self.deriv(&add(s, &k2, 0.5 * h), a);
        let k4 = self.deriv(&add(s, &k3, h), a);
        std::array::from_fn(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    }
}

impl System for SecondOrderDiffDrive {
    fn name(&self) -> &str {
        "diff_drive_second_order"
    }
    fn state_dim(&self) -> usize {
        5
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "theta", "v_left", "v_right"].map(String::from).to_vec()
    }
    fn control_bounds(&self) -> &Bounds {
        &self.p.controls
    }
    fn step_secs(&self) -> f64 {
        self.p.step_secs
    }
    fn pose(&self, s: &[f64]) -> Pose2 {
        Pose2::new(s[0], s[1], s[2])
    }
    fn footprint(&self) -> &Footprint {
        &self.p.footprint
    }
    fn max_speed_mps(&self) -> f64 {
        self.speed_limit
    }
    /// The forward speed v = (v_l + v_r) / 2 changes at most at the largest track acceleration
    /// a and never exceeds the track-speed limit v_max, and the path is at least `metres` long:
    /// so at best v rises at a from the state's (a backward speed counts as 0, which only lowers
    /// the bound) to v_max, then holds it.
    fn min_secs_to_travel(&self, state: &[f64], metres: f64) -> f64 {
        let (d, a, v_max) = (metres.max(0.0), self.max_accel, self.speed_limit);
        let v0 = state.get(3..5).map_or(0.0, |v| (0.5 * (v[0] + v[1])).clamp(0.0, v_max));
        if a <= 0.0 || !a.is_finite() {
            return d / v_max;
        }
        let ramp = (v_max * v_max - v0 * v0) / (2.0 * a);
        if d >= ramp {
            (v_max - v0) / a + (d - ramp) / v_max
        } else {
            ((v0 * v0 + 2.0 * a * d).sqrt() - v0) / a
        }
    }
    fn cheap_to_propagate(&self) -> bool {
        true
    }
    /// The motion within a step: the accelerations are constant, so they follow from the two
    /// states' track speeds, and one RK4 step of `t` times the step length from `a` gives the
    /// pose (the heading exactly, the position to well below a micrometre).
    fn pose_between(&self, a: &[f64], b: &[f64], t: f64) -> Pose2 {
        let dt = self.p.step_secs;
        let acc = [(b[3] - a[3]) / dt, (b[4] - a[4]) / dt];
        let s = self.rk4(&[a[0], a[1], a[2], a[3], a[4]], acc, t * dt);
        Pose2::new(s[0], s[1], s[2])
    }
    /// The speeds are linear in time within a step, so their largest magnitudes are at its ends.
    fn motion_rates(&self, a: &[f64], b: &[f64]) -> MotionRates {
        let dt = self.p.step_secs;
        let bw = self.p.track_width_m;
        let v = |s: &[f64]| (0.5 * (s[3] + s[4])).abs();
        let w = |s: &[f64]| ((s[4] - s[3]) / bw).abs();
        MotionRates { linear: dt * v(a).max(v(b)), angular: dt * w(a).max(w(b)) }
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        out.copy_from_slice(&[pose.x, pose.y, wrap_angle(pose.theta), 0.0, 0.0]);
    }
    fn state_bounds(&self) -> Vec<(usize, f64, f64)> {
        let lim = self.speed_limit;
        vec![(3, -lim, lim), (4, -lim, lim)]
    }
    fn propagator(&self) -> Box<dyn Propagator> {
        Box::new(self.clone())
    }
}

impl Propagator for SecondOrderDiffDrive {
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid> {
        out.reset(5, self.p.step_secs);
        check_inputs(start, 5, plan, &self.p.controls)?;
        let lim = self.speed_limit;
        let bound = |s: &[f64], index: usize| -> Result<(), Invalid> {
            for dim in [3, 4] {
                if s[dim].abs() > lim {
                    return Err(Invalid {
                        state_index: index,
                        reason: InvalidReason::StateBound { dim, value: s[dim], lo: -lim, hi: lim },
                    });
                }
            }
            Ok(())
        };
        out.reserve(plan.total_steps() as usize + 1);
        out.push(start);
        bound(start, 0)?;
        let mut s: [f64; 5] = [start[0], start[1], start[2], start[3], start[4]];
        let h = self.p.step_secs / f64::from(self.substeps);
        let mut index = 0;
        for seg in plan.segments() {
            let a = [seg.control[0], seg.control[1]];
            for _ in 0..seg.steps {
                for _ in 0..self.substeps {
                    s = self.rk4(&s, a, h);
                }
                s[2] = wrap_angle(s[2]);
                index += 1;
                out.push(&s);
                bound(&s, index)?;
            }
        }
        Ok(())
    }
}
