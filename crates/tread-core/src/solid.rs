//! Solids: the geoms of a robot or a scene as 3D shapes with poses, for the 3D views (rerun
//! recordings and pictures). Pure data: `tread-systems` fills them from MuJoCo.

/// A primitive shape in its own frame. Axial shapes (cylinder, capsule) lie along the local z
/// axis, centred on the origin (MuJoCo's convention).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SolidShape {
    /// A box of half-sizes along x, y, z.
    Box {
        /// Half-sizes.
        half: [f64; 3],
    },
    /// A cylinder with flat caps.
    Cylinder {
        /// Radius.
        radius: f64,
        /// Half of the length along z.
        half_length: f64,
    },
    /// A capsule (a cylinder with hemispherical caps; the half-length excludes the caps).
    Capsule {
        /// Radius.
        radius: f64,
        /// Half of the cylinder part's length along z.
        half_length: f64,
    },
    /// A sphere.
    Sphere {
        /// Radius.
        radius: f64,
    },
}

/// A named solid with its colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Solid {
    /// Name (the geom's, or `geom<index>`).
    pub name: String,
    /// Shape.
    pub shape: SolidShape,
    /// Colour, RGBA in 0..1.
    pub rgba: [f32; 4],
}

/// A rigid pose in 3D: world point = `rot` · local point + `pos`, with `rot` row-major.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose3 {
    /// Position (m).
    pub pos: [f64; 3],
    /// Rotation, row-major (MuJoCo's `xmat` layout).
    pub rot: [f64; 9],
}

impl Pose3 {
    /// The identity pose.
    pub const IDENTITY: Pose3 = Pose3 { pos: [0.0; 3], rot: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] };

    /// The world coordinates of a point given in the solid's frame.
    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        [
            r[0] * p[0] + r[1] * p[1] + r[2] * p[2] + self.pos[0],
            r[3] * p[0] + r[4] * p[1] + r[5] * p[2] + self.pos[1],
            r[6] * p[0] + r[7] * p[1] + r[8] * p[2] + self.pos[2],
        ]
    }

    /// The world direction of a vector given in the solid's frame.
    pub fn rotate(&self, v: [f64; 3]) -> [f64; 3] {
        let r = &self.rot;
        [
            r[0] * v[0] + r[1] * v[1] + r[2] * v[2],
            r[3] * v[0] + r[4] * v[1] + r[5] * v[2],
            r[6] * v[0] + r[7] * v[1] + r[8] * v[2],
        ]
    }

    /// The rotation's columns (the local axes in world coordinates).
    pub fn columns(&self) -> [[f64; 3]; 3] {
        let r = &self.rot;
        [[r[0], r[3], r[6]], [r[1], r[4], r[7]], [r[2], r[5], r[8]]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_about_z_maps_x_to_y() {
        // rotation by +90° about z: x → y, y → -x
        let p = Pose3 { pos: [1.0, 2.0, 3.0], rot: [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0] };
        assert_eq!(p.apply([1.0, 0.0, 0.0]), [1.0, 3.0, 3.0]);
        assert_eq!(p.apply([0.0, 1.0, 0.0]), [0.0, 2.0, 3.0]);
        assert_eq!(p.rotate([0.0, 0.0, 2.0]), [0.0, 0.0, 2.0]);
        assert_eq!(p.columns()[0], [0.0, 1.0, 0.0]);
        assert_eq!(Pose3::IDENTITY.apply([4.0, 5.0, 6.0]), [4.0, 5.0, 6.0]);
    }
}
