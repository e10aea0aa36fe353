//! [`Pose2`]: the workspace projection of a state.

/// Planar pose: position in metres and heading in radians, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose2 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), counter-clockwise from +x.
    pub theta: f64,
}

impl Pose2 {
    /// A pose.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Pose2 { x, y, theta }
    }

    /// Euclidean distance between the positions.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// The pose at fraction `t` ∈ [0, 1] of the constant-twist motion from `self` to `to`: the
    /// body turns at a constant rate by `wrap_angle(to.theta − self.theta)` while its origin
    /// follows the circular arc (a straight line when the heading does not change) that this
    /// turn takes it along. It is exactly the motion of a differential drive holding its track
    /// speeds: a straight line, an arc or a turn in place.
    #[inline]
    pub fn screw(&self, to: &Pose2, t: f64) -> Pose2 {
        let phi = wrap_fast(to.theta - self.theta);
        let (cx, cy) = (to.x - self.x, to.y - self.y);
        // p(t) − p(0) = (e^{itφ} − 1)/(e^{iφ} − 1) · chord = k · e^{i(t−1)φ/2} · chord
        let half = 0.5 * phi;
        let k = if half.abs() < 1e-9 { t } else { (t * half).sin() / half.sin() };
        let (sb, cb) = ((t - 1.0) * half).sin_cos();
        Pose2 { x: self.x + k * (cb * cx - sb * cy), y: self.y + k * (sb * cx + cb * cy), theta: self.theta + t * phi }
    }

    /// How fast the constant-twist motion [`Pose2::screw`] from `self` to `to` moves, per unit
    /// of its fraction `t`: over a fraction Δt, a body point at distance `r` from the origin
    /// moves at most `(linear + angular · r) · Δt`.
    #[inline]
    pub fn screw_rates(&self, to: &Pose2) -> MotionRates {
        let phi = wrap_fast(to.theta - self.theta).abs();
        let (dx, dy) = (to.x - self.x, to.y - self.y);
        let chord = (dx * dx + dy * dy).sqrt();
        // the origin's arc is longer than its chord by (φ/2) / sin(φ/2) (at most π/2); below
        // φ/2 = 1, 1 + (φ/2)²/5 bounds that from above (x / sin x = 1 + x²/6 + 7x⁴/360 + …)
        let half = 0.5 * phi;
        let stretch = if half <= 1.0 { 1.0 + 0.2 * half * half } else { half / half.sin() };
        MotionRates { linear: chord * stretch, angular: phi }
    }

    /// Maps a point from the body frame to the world frame.
    pub fn world_from_body(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }
}

/// Bounds on how fast a body moves during one motion, per unit of the motion's fraction
/// `t` ∈ [0, 1] (see [`System::motion_rates`](crate::System::motion_rates)).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionRates {
    /// Upper bound on the speed of the body origin (m per unit of `t`).
    pub linear: f64,
    /// Upper bound on the turn rate (rad per unit of `t`).
    pub angular: f64,
}

impl MotionRates {
    /// Upper bound on the speed of any body point within `radius` of the origin.
    #[inline]
    pub fn point_speed(&self, radius: f64) -> f64 {
        self.linear + self.angular * radius
    }
}

/// [`wrap_angle`] without the division for angles already within a turn of the range (the
/// result may differ from it in the last bit).
#[inline]
fn wrap_fast(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        a
    } else if a > PI && a <= 3.0 * PI {
        a - TAU
    } else if a <= -PI && a > -3.0 * PI {
        a + TAU
    } else {
        wrap_angle(a)
    }
}

/// Wraps an angle into `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = std::f64::consts::TAU;
    let mut r = a.rem_euclid(two_pi);
    if r > std::f64::consts::PI {
        r -= two_pi;
    }
    r
}

/// Heading (yaw about the world's z axis) of a unit quaternion `(w, x, y, z)`, in (-π, π].
#[inline]
pub fn yaw_of_quat(q: &[f64]) -> f64 {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z))
}

/// Roll and pitch of a unit quaternion `(w, x, y, z)`, its Z-Y-X Euler angles after the yaw
/// (`q = yaw · pitch · roll`): roll about the body's x axis (forward), positive with the left side
/// up, in (-π, π]; pitch about its y axis (left), positive with the nose down, in [-π/2, π/2].
#[inline]
pub fn roll_pitch_of_quat(q: &[f64]) -> (f64, f64) {
    let (w, x, y, z) = (q[0], q[1], q[2], q[3]);
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    (roll, pitch)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// The Hamilton product a ⊗ b of quaternions (w, x, y, z).
    fn mul(a: [f64; 4], b: [f64; 4]) -> [f64; 4] {
        [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]
    }

    #[test]
    fn roll_pitch_and_yaw_come_back_from_the_quaternion_they_make() {
        for &(yaw, pitch, roll) in &[(0.0, 0.0, 0.0), (1.0, 0.3, -0.2), (-2.5, -0.5, 0.4), (3.0, 0.05, 0.55)] {
            let (h, p, r) = (yaw / 2.0_f64, pitch / 2.0_f64, roll / 2.0_f64);
            let q = mul(mul([h.cos(), 0.0, 0.0, h.sin()], [p.cos(), 0.0, p.sin(), 0.0]), [r.cos(), r.sin(), 0.0, 0.0]);
            let (r2, p2) = roll_pitch_of_quat(&q);
            assert!((r2 - roll).abs() < 1e-12 && (p2 - pitch).abs() < 1e-12, "{roll} {pitch}: {r2} {p2}");
            assert!((yaw_of_quat(&q) - yaw).abs() < 1e-12);
        }
        // a positive pitch puts the nose (the body's x axis) below the horizon: its world z is
        // the rotation matrix's entry (3, 1) = 2 (xz - wy)
        let q = [0.2_f64.cos(), 0.0, 0.2_f64.sin(), 0.0];
        assert!(2.0 * (q[1] * q[3] - q[0] * q[2]) < 0.0 && roll_pitch_of_quat(&q).1 > 0.0);
    }

    #[test]
    fn the_screw_motion_follows_the_circle_through_both_poses() {
        // a quarter turn about (2, 1) with radius 3, starting at the circle's bottom
        let (ox, oy, r) = (2.0, 1.0, 3.0);
        let on = |a: f64| Pose2::new(ox + r * a.sin(), oy - r * a.cos(), a);
        let (a, b) = (on(0.1), on(0.1 + FRAC_PI_2));
        for i in 0..=10 {
            let t = f64::from(i) / 10.0;
            let p = a.screw(&b, t);
            let q = on(0.1 + t * FRAC_PI_2);
            assert!((p.x - q.x).abs() < 1e-12 && (p.y - q.y).abs() < 1e-12, "{t}: {p:?} vs {q:?}");
            assert!((p.theta - q.theta).abs() < 1e-12);
        }
        let rates = a.screw_rates(&b);
        // the arc is r·π/2 long; the rate may exceed it (by at most 2%), never fall short
        let arc = r * FRAC_PI_2;
        assert!(rates.linear >= arc && rates.linear < 1.02 * arc, "arc length {} vs {arc}", rates.linear);
        assert!((rates.angular - FRAC_PI_2).abs() < 1e-12);
        assert!((rates.point_speed(0.5) - rates.linear - 0.5 * FRAC_PI_2).abs() < 1e-12);
        for k in 0..=1000 {
            let phi = f64::from(k) / 1000.0 * PI;
            let (p, q) = (Pose2::new(0.0, 0.0, 0.0), Pose2::new((phi / 2.0).cos(), (phi / 2.0).sin(), phi));
            // chord 1: the arc is (φ/2)/sin(φ/2)
            let arc = if phi == 0.0 { 1.0 } else { (phi / 2.0) / (phi / 2.0).sin() };
            assert!(p.screw_rates(&q).linear >= arc - 1e-12, "{phi}");
        }
    }

    #[test]
    fn the_screw_motion_is_a_line_without_turning_and_a_spin_without_moving() {
        let (a, b) = (Pose2::new(1.0, 2.0, 0.3), Pose2::new(4.0, 6.0, 0.3));
        let p = a.screw(&b, 0.25);
        assert!((p.x - 1.75).abs() < 1e-12 && (p.y - 3.0).abs() < 1e-12 && (p.theta - 0.3).abs() < 1e-15);
        assert_eq!(a.screw_rates(&b), MotionRates { linear: 5.0, angular: 0.0 });
        // the shorter way round across ±π
        let (a, b) = (Pose2::new(1.0, 1.0, PI - 0.1), Pose2::new(1.0, 1.0, -PI + 0.1));
        let p = a.screw(&b, 0.5);
        assert!((p.x - 1.0).abs() < 1e-15 && (p.y - 1.0).abs() < 1e-15);
        assert!((wrap_angle(p.theta) - PI).abs() < 1e-12, "{}", p.theta);
        assert!((a.screw_rates(&b).angular - 0.2).abs() < 1e-12);
    }

    #[test]
    fn body_to_world_rotates_then_translates() {
        let p = Pose2::new(1.0, 2.0, FRAC_PI_2);
        let w = p.world_from_body([1.0, 0.0]);
        assert!((w[0] - 1.0).abs() < 1e-12 && (w[1] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn wrap_keeps_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * FRAC_PI_2) - FRAC_PI_2).abs() < 1e-12);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
