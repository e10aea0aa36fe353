//! Axis-aligned bounds on controls or states.

use rand::Rng;

/// Per-dimension closed intervals `[lo_i, hi_i]`.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Bounds {
    /// Bounds from lower and upper corners.
    ///
    /// # Panics
    /// If the lengths differ or some `lo_i > hi_i` (or is NaN): bounds are built from validated
    /// model data, so this is a bug.
    pub fn new(lo: Vec<f64>, hi: Vec<f64>) -> Self {
        assert_eq!(lo.len(), hi.len(), "bounds corners of different dimension");
        assert!(lo.iter().zip(&hi).all(|(l, h)| l <= h), "bounds with lo > hi: {lo:?} {hi:?}");
        Bounds { lo, hi }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.lo.len()
    }

    /// Lower corner.
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper corner.
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// Whether `x` lies inside (boundary included).
    pub fn contains(&self, x: &[f64]) -> bool {
        x.len() == self.dim() && x.iter().zip(&self.lo).zip(&self.hi).all(|((v, l), h)| l <= v && v <= h)
    }

    /// The first dimension where `x` is outside, if any.
    pub fn first_violation(&self, x: &[f64]) -> Option<usize> {
        x.iter().zip(&self.lo).zip(&self.hi).position(|((v, l), h)| !(l <= v && v <= h))
    }

    /// Clamps `x` into the bounds in place.
    pub fn clamp(&self, x: &mut [f64]) {
        for ((v, l), h) in x.iter_mut().zip(&self.lo).zip(&self.hi) {
            *v = v.clamp(*l, *h);
        }
    }

    /// Writes a uniform sample into `out` (no allocation).
    pub fn sample_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for ((v, l), h) in out.iter_mut().zip(&self.lo).zip(&self.hi) {
            *v = if l < h { rng.random_range(*l..=*h) } else { *l };
        }
    }

    /// Writes a corner of the box into `out`, each coordinate its lower or its upper bound with
    /// equal odds (a fixed coordinate, lo = hi, draws nothing): a bang-bang control, at the turn
    /// rate's and the speed's limits at once (no allocation).
    pub fn sample_corner_into<R: Rng + ?Sized>(&self, rng: &mut R, out: &mut [f64]) {
        for ((v, l), h) in out.iter_mut().zip(&self.lo).zip(&self.hi) {
            *v = if l < h && rng.random_bool(0.5) { *h } else { *l };
        }
    }

    /// Maps `a` in `[-1, 1]^d` affinely onto the bounds (the convention of exported policies).
    pub fn from_unit(&self, a: &[f64], out: &mut [f64]) {
        for (((o, x), l), h) in out.iter_mut().zip(a).zip(&self.lo).zip(&self.hi) {
            *o = l + (x.clamp(-1.0, 1.0) + 1.0) * 0.5 * (h - l);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn samples_stay_inside_and_cover_both_halves() {
        let b = Bounds::new(vec![-0.7, 0.0], vec![0.7, 2.0]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut x = [0.0; 2];
        let mut below = 0;
        for _ in 0..1000 {
            b.sample_into(&mut rng, &mut x);
            assert!(b.contains(&x));
            below += usize::from(x[0] < 0.0);
        }
        assert!((400..600).contains(&below), "{below}");
    }

    #[test]
    fn corners_are_at_the_bounds_and_all_four_come_up() {
        let b = Bounds::new(vec![0.25, -0.5, 1.0], vec![0.5, 0.5, 1.0]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut x = [0.0; 3];
        let mut seen = [0usize; 4];
        for _ in 0..400 {
            b.sample_corner_into(&mut rng, &mut x);
            assert!(x[0] == 0.25 || x[0] == 0.5, "{x:?}");
            assert!(x[1] == -0.5 || x[1] == 0.5, "{x:?}");
            assert_eq!(x[2], 1.0, "a fixed coordinate stays at its one value");
            seen[usize::from(x[0] == 0.5) * 2 + usize::from(x[1] == 0.5)] += 1;
        }
        assert!(seen.iter().all(|&n| (60..140).contains(&n)), "{seen:?}");
    }

    #[test]
    fn unit_mapping_hits_corners() {
        let b = Bounds::new(vec![-2.5, -0.2], vec![10.0, 0.2]);
        let mut out = [0.0; 2];
        b.from_unit(&[-1.0, 1.0], &mut out);
        assert_eq!(out, [-2.5, 0.2]);
        b.from_unit(&[0.0, 0.0], &mut out);
        assert_eq!(out, [3.75, 0.0]);
    }

    #[test]
    fn violation_names_the_dimension() {
        let b = Bounds::new(vec![0.0; 3], vec![1.0; 3]);
        assert_eq!(b.first_violation(&[0.5, 1.5, 0.5]), Some(1));
        assert_eq!(b.first_violation(&[0.5, f64::NAN, 0.5]), Some(1));
        assert_eq!(b.first_violation(&[0.5, 0.5, 0.5]), None);
    }
}
