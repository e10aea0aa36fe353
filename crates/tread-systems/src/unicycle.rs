//! dynobench's unicycles (`quimortiz/dynobench`, `src/unicycle1.cpp`, `src/unicycle2.cpp`),
//! stepped exactly as dynobench steps them: explicit Euler, θ wrapped after every step, so that a
//! tread trajectory passes dynobench's dynamics check.
//!
//! - [`Unicycle1`]: state (x, y, θ), controls (v, ω): x' = v cos θ, y' = v sin θ, θ' = ω.
//! - [`Unicycle2`]: state (x, y, θ, v, ω), controls (a, ω̇): the same, with v' = a, ω' = ω̇, and
//!   v, ω bounded as states.
//!
//! A minimum forward speed (dynobench's `unicycle1_v1`, `_v2`) is a control bound like any other.

use tread_core::{
    wrap_angle, Bounds, Footprint, Invalid, InvalidReason, MotionRates, Plan, Pose2, Propagator, System, Trajectory,
};

use crate::diff_drive::check_inputs;

/// θ brought back into (−π, π] by one turn when a step left it: exact for angles already inside,
/// where a general wrap would round them.
#[inline]
fn wrap_step(th: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if th > PI {
        th - TAU
    } else if th <= -PI {
        th + TAU
    } else {
        th
    }
}

/// How far past its bound a speed may be from the rounding of summed accelerations (20 steps of
/// 0.025 m/s make 0.5000000000000001).
pub const SPEED_BOUND_SLACK: f64 = 1e-9;

/// The motion between two Euler states: the centre on the straight line between them, the
/// heading turning at a constant rate (what an Euler step means between its ends).
fn euler_pose_between(a: &[f64], b: &[f64], t: f64) -> Pose2 {
    let dth = wrap_angle(b[2] - a[2]);
    Pose2::new(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), wrap_angle(a[2] + t * dth))
}

fn euler_motion_rates(a: &[f64], b: &[f64]) -> MotionRates {
    MotionRates { linear: (b[0] - a[0]).hypot(b[1] - a[1]), angular: wrap_angle(b[2] - a[2]).abs() }
}

/// dynobench's first-order unicycle (`unicycle1_v0`, `_v1`, `_v2`).
#[derive(Debug, Clone)]
pub struct Unicycle1 {
    controls: Bounds,
    step_secs: f64,
    footprint: Footprint,
}

impl Unicycle1 {
    /// The unicycle with control bounds (v in m/s, ω in rad/s), step (s) and footprint.
    pub fn new(controls: Bounds, step_secs: f64, footprint: Footprint) -> Self {
        Unicycle1 { controls, step_secs, footprint }
    }
}

impl System for Unicycle1 {
    fn name(&self) -> &str {
        "unicycle1"
    }
    fn state_dim(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "theta"].map(String::from).to_vec()
    }
    fn control_bounds(&self) -> &Bounds {
        &self.controls
    }
    fn step_secs(&self) -> f64 {
        self.step_secs
    }
    fn pose(&self, s: &[f64]) -> Pose2 {
        Pose2::new(s[0], s[1], s[2])
    }
    fn footprint(&self) -> &Footprint {
        &self.footprint
    }
    fn max_speed_mps(&self) -> f64 {
        self.controls.lo()[0].abs().max(self.controls.hi()[0].abs())
    }
    fn cheap_to_propagate(&self) -> bool {
        true
    }
    fn pose_between(&self, a: &[f64], b: &[f64], t: f64) -> Pose2 {
        euler_pose_between(a, b, t)
    }
    fn motion_rates(&self, a: &[f64], b: &[f64]) -> MotionRates {
        euler_motion_rates(a, b)
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        out.copy_from_slice(&[pose.x, pose.y, wrap_angle(pose.theta)]);
    }
    fn propagator(&self) -> Box<dyn Propagator> {
        Box::new(self.clone())
    }
}

impl Propagator for Unicycle1 {
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid> {
        out.reset(3, self.step_secs);
        check_inputs(start, 3, plan, &self.controls)?;
        out.reserve(plan.total_steps() as usize + 1);
        out.push(start);
        let (mut x, mut y, mut th) = (start[0], start[1], start[2]);
        let dt = self.step_secs;
        for seg in plan.segments() {
            let (v, w) = (seg.control[0], seg.control[1]);
            for _ in 0..seg.steps {
                let (sn, cs) = th.sin_cos();
                x += dt * v * cs;
                y += dt * v * sn;
                th = wrap_step(th + dt * w);
                out.push(&[x, y, th]);
            }
        }
        Ok(())
    }
}

/// dynobench's second-order unicycle (`unicycle2_v0`).
#[derive(Debug, Clone)]
pub struct Unicycle2 {
    controls: Bounds,
    /// Bounds of (v, ω), the state's last two numbers.
    speeds: Bounds,
    step_secs: f64,
    footprint: Footprint,
}

impl Unicycle2 {
    /// The unicycle with control bounds (a in m/s², ω̇ in rad/s²), speed bounds (v in m/s, ω in
    /// rad/s), step (s) and footprint.
    pub fn new(controls: Bounds, speeds: Bounds, step_secs: f64, footprint: Footprint) -> Self {
        Unicycle2 { controls, speeds, step_secs, footprint }
    }

    /// The bounds of the speeds (v, ω).
    pub fn speed_bounds(&self) -> &Bounds {
        &self.speeds
    }

    fn max_accel(&self) -> f64 {
        self.controls.lo()[0].abs().max(self.controls.hi()[0].abs())
    }
}

impl System for Unicycle2 {
    fn name(&self) -> &str {
        "unicycle2"
    }
    fn state_dim(&self) -> usize {
        5
    }
    fn state_names(&self) -> Vec<String> {
        ["x", "y", "theta", "v", "omega"].map(String::from).to_vec()
    }
    fn control_bounds(&self) -> &Bounds {
        &self.controls
    }
    fn step_secs(&self) -> f64 {
        self.step_secs
    }
    fn pose(&self, s: &[f64]) -> Pose2 {
        Pose2::new(s[0], s[1], s[2])
    }
    fn footprint(&self) -> &Footprint {
        &self.footprint
    }
    fn max_speed_mps(&self) -> f64 {
        self.speeds.lo()[0].abs().max(self.speeds.hi()[0].abs())
    }
    /// The position moves at the step's first speed (Euler), and the speed changes by at most
    /// a·dt per step, starting from |v| of the state: at best the speed rises at a to v_max, so
    /// the distance after n steps is at most Σ min(v0 + k·a·dt, v_max)·dt over k < n.
    fn min_secs_to_travel(&self, state: &[f64], metres: f64) -> f64 {
        let d = metres.max(0.0);
        let (a, v_max, dt) = (self.max_accel(), self.max_speed_mps(), self.step_secs);
        let v0 = state.get(3).map_or(0.0, |v| v.abs().min(v_max));
        if !(a.is_finite() && a > 0.0) {
            return d / v_max;
        }
        // Euler moves each step at the speed it starts with, so it covers no more distance than
        // the continuous ramp: the continuous time is a bound; a step less keeps it one with
        // room to spare
        let ramp = (v_max * v_max - v0 * v0) / (2.0 * a);
        let t =
            if d >= ramp { (v_max - v0) / a + (d - ramp) / v_max } else { ((v0 * v0 + 2.0 * a * d).sqrt() - v0) / a };
        (t - dt).max(d / v_max)
    }
    fn cheap_to_propagate(&self) -> bool {
        true
    }
    fn pose_between(&self, a: &[f64], b: &[f64], t: f64) -> Pose2 {
        euler_pose_between(a, b, t)
    }
    fn motion_rates(&self, a: &[f64], b: &[f64]) -> MotionRates {
        euler_motion_rates(a, b)
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        out.copy_from_slice(&[pose.x, pose.y, wrap_angle(pose.theta), 0.0, 0.0]);
    }
    fn state_bounds(&self) -> Vec<(usize, f64, f64)> {
        let (lo, hi) = (self.speeds.lo(), self.speeds.hi());
        vec![(3, lo[0], hi[0]), (4, lo[1], hi[1])]
    }
    fn propagator(&self) -> Box<dyn Propagator> {
        Box::new(self.clone())
    }
}

impl Propagator for Unicycle2 {
    fn propagate(&mut self, start: &[f64], plan: &Plan, out: &mut Trajectory) -> Result<(), Invalid> {
        out.reset(5, self.step_secs);
        check_inputs(start, 5, plan, &self.controls)?;
        let (lo, hi) = (self.speeds.lo(), self.speeds.hi());
        let bound = |s: &[f64; 5], index: usize| -> Result<(), Invalid> {
            for (i, dim) in [3, 4].into_iter().enumerate() {
                if !(lo[i] - SPEED_BOUND_SLACK..=hi[i] + SPEED_BOUND_SLACK).contains(&s[dim]) {
                    return Err(Invalid {
                        state_index: index,
                        reason: InvalidReason::StateBound { dim, value: s[dim], lo: lo[i], hi: hi[i] },
                    });
                }
            }
            Ok(())
        };
        out.reserve(plan.total_steps() as usize + 1);
        out.push(start);
        let mut s: [f64; 5] = [start[0], start[1], start[2], start[3], start[4]];
        bound(&s, 0)?;
        let dt = self.step_secs;
        let mut index = 0;
        for seg in plan.segments() {
            let (acc, wdot) = (seg.control[0], seg.control[1]);
            for _ in 0..seg.steps {
                let (sn, cs) = s[2].sin_cos();
                s = [
                    s[0] + dt * s[3] * cs,
                    s[1] + dt * s[3] * sn,
                    wrap_step(s[2] + dt * s[4]),
                    s[3] + dt * acc,
                    s[4] + dt * wdot,
                ];
                index += 1;
                out.push(&s);
                bound(&s, index)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn box_footprint() -> Footprint {
        Footprint::rectangle(0.25, 0.125)
    }

    #[test]
    fn one_euler_step_is_dynobenchs() {
        // dynobench's parallelpark_0 reference: (0.7, 0.8, 0) with (0.5, -0.5) -> (0.75, 0.8, -0.05)
        let mut u = Unicycle1::new(Bounds::new(vec![-0.5, -0.5], vec![0.5, 0.5]), 0.1, box_footprint());
        let mut plan = Plan::new(2);
        plan.push(&[0.5, -0.5], 2);
        let mut t = Trajectory::default();
        u.propagate(&[0.7, 0.8, 0.0], &plan, &mut t).unwrap();
        assert_eq!(t.state(1), &[0.75, 0.8, -0.05]);
        let s2 = t.state(2);
        assert!((s2[0] - 0.799938).abs() < 1e-6 && (s2[1] - 0.797501).abs() < 1e-6 && (s2[2] + 0.1).abs() < 1e-12);
    }

    #[test]
    fn second_order_speeds_are_state_bounds_and_the_travel_bound_holds() {
        let u = Unicycle2::new(
            Bounds::new(vec![-0.25, -0.25], vec![0.25, 0.25]),
            Bounds::new(vec![-0.5, -0.5], vec![0.5, 0.5]),
            0.1,
            box_footprint(),
        );
        let mut p = u.propagator();
        let mut plan = Plan::new(2);
        plan.push(&[0.25, 0.0], 40);
        let mut t = Trajectory::default();
        let e = p.propagate(&[0.0, 0.0, 0.0, 0.0, 0.0], &plan, &mut t).unwrap_err();
        assert!(matches!(e.reason, InvalidReason::StateBound { dim: 3, .. }), "{e}");
        // full throttle, then hold: the bound never exceeds the time the fastest run takes
        let mut plan = Plan::new(2);
        plan.push(&[0.25, 0.0], 20);
        plan.push(&[0.0, 0.0], 60);
        p.propagate(&[0.0, 0.0, 0.0, 0.0, 0.0], &plan, &mut t).unwrap();
        for i in 1..t.len() {
            let d = t.state(i)[0];
            let bound = u.min_secs_to_travel(&[0.0; 5], d);
            assert!(bound <= i as f64 * 0.1 + 1e-9, "step {i}: {d} m in {} s, bound {bound}", i as f64 * 0.1);
        }
    }
}
