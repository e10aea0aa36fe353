//! [`Footprint`]: the robot seen from above.

/// Convex polygon of the robot's outline in its body frame (metres, counter-clockwise), seen from
/// above. Worlds test it against obstacles at a [`crate::Pose2`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Footprint {
    vertices: Vec<[f64; 2]>,
}

impl Footprint {
    /// The convex hull of `points` (at least three, not all collinear).
    ///
    /// # Errors
    /// A message if the points span no area.
    pub fn convex_hull(points: &[[f64; 2]]) -> Result<Self, String> {
        let mut pts: Vec<[f64; 2]> = points.to_vec();
        pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
        pts.dedup();
        if pts.len() < 3 {
            return Err(format!("footprint needs 3 distinct points, got {}", pts.len()));
        }
        let cross =
            |o: [f64; 2], a: [f64; 2], b: [f64; 2]| (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
        // Andrew's monotone chain.
        let mut hull: Vec<[f64; 2]> = Vec::with_capacity(2 * pts.len());
        for pass in 0..2 {
            let start = hull.len();
            let iter: Box<dyn Iterator<Item = &[f64; 2]>> =
                if pass == 0 { Box::new(pts.iter()) } else { Box::new(pts.iter().rev()) };
            for &p in iter {
                while hull.len() >= start + 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 1e-12 {
                    hull.pop();
                }
                hull.push(p);
            }
            hull.pop();
        }
        if hull.len() < 3 {
            return Err("footprint points are collinear".into());
        }
        Ok(Footprint { vertices: hull })
    }

    /// An axis-aligned rectangle centred on the body origin.
    pub fn rectangle(half_length: f64, half_width: f64) -> Self {
        Footprint {
            vertices: vec![
                [-half_length, -half_width],
                [half_length, -half_width],
                [half_length, half_width],
                [-half_length, half_width],
            ],
        }
    }

    /// Vertices, counter-clockwise, in the body frame.
    pub fn vertices(&self) -> &[[f64; 2]] {
        &self.vertices
    }

    /// Radius of the smallest origin-centred circle holding the polygon.
    pub fn bounding_radius(&self) -> f64 {
        self.vertices.iter().map(|v| v[0].hypot(v[1])).fold(0.0, f64::max)
    }

    /// Radius of the largest origin-centred disk inside the polygon (0 if the origin is outside):
    /// an obstacle closer than this to the body origin always touches the robot.
    pub fn inscribed_radius(&self) -> f64 {
        let v = &self.vertices;
        (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                let (ex, ey) = (b[0] - a[0], b[1] - a[1]);
                // signed distance of the origin to the edge line, positive inside (ccw polygon)
                (ex * -a[1] - ey * -a[0]) / ex.hypot(ey)
            })
            .fold(f64::MAX, f64::min)
            .max(0.0)
    }

    /// Area (m²).
    pub fn area(&self) -> f64 {
        let n = self.vertices.len();
        0.5 * (0..n)
            .map(|i| {
                let a = self.vertices[i];
                let b = self.vertices[(i + 1) % n];
                a[0] * b[1] - a[1] * b[0]
            })
            .sum::<f64>()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hull_drops_interior_and_collinear_points() {
        let pts = [[0.0, 0.0], [2.0, 0.0], [1.0, 0.0], [2.0, 1.0], [0.0, 1.0], [1.0, 0.5]];
        let f = Footprint::convex_hull(&pts).unwrap();
        assert_eq!(f.vertices().len(), 4);
        assert!((f.area() - 2.0).abs() < 1e-12, "ccw area {}", f.area());
    }

    #[test]
    fn rectangle_radius_and_area() {
        let f = Footprint::rectangle(0.45, 0.3);
        assert!((f.area() - 0.54).abs() < 1e-12);
        assert!((f.bounding_radius() - 0.45f64.hypot(0.3)).abs() < 1e-12);
        assert!((f.inscribed_radius() - 0.3).abs() < 1e-12);
    }

    #[test]
    fn degenerate_hull_is_an_error() {
        assert!(Footprint::convex_hull(&[[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]).is_err());
    }
}
