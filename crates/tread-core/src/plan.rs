//! [`Plan`]: piecewise-constant controls.

/// One piece of a plan: a control held for `steps` propagation steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment<'a> {
    /// The control vector.
    pub control: &'a [f64],
    /// How many steps it is held (at least 1).
    pub steps: u32,
}

/// A sequence of piecewise-constant controls, stored flat so that a planner can reuse one plan
/// buffer for every expansion without allocating.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    control_dim: usize,
    controls: Vec<f64>,
    steps: Vec<u32>,
}

impl Plan {
    /// An empty plan for controls of `control_dim` numbers.
    pub fn new(control_dim: usize) -> Self {
        Plan { control_dim, controls: Vec::new(), steps: Vec::new() }
    }

    /// Dimension of each control.
    pub fn control_dim(&self) -> usize {
        self.control_dim
    }

    /// Appends a control held for `steps` steps.
    ///
    /// # Panics
    /// If `control` has the wrong dimension or `steps == 0`.
    pub fn push(&mut self, control: &[f64], steps: u32) {
        assert_eq!(control.len(), self.control_dim, "control of wrong dimension");
        assert!(steps > 0, "a segment is held for at least one step");
        self.controls.extend_from_slice(control);
        self.steps.push(steps);
    }

    /// Appends every segment of `other`.
    pub fn extend(&mut self, other: &Plan) {
        assert_eq!(other.control_dim, self.control_dim, "plans of different control dimension");
        self.controls.extend_from_slice(&other.controls);
        self.steps.extend_from_slice(&other.steps);
    }

    /// Appends to `out` the control of each step in `steps` (step 0 is the plan's first; steps
    /// past the end are ignored), one control per step: the flat form an optimiser of the
    /// controls works on.
    pub fn push_step_controls(&self, steps: std::ops::Range<u64>, out: &mut Vec<f64>) {
        let mut at = 0u64;
        for seg in self.segments() {
            let end = at + u64::from(seg.steps);
            for _ in at.max(steps.start)..end.min(steps.end) {
                out.extend_from_slice(seg.control);
            }
            at = end;
            if at >= steps.end {
                break;
            }
        }
    }

    /// Keeps only the first `steps` steps (cutting the segment that crosses that point).
    pub fn truncate_steps(&mut self, steps: u64) {
        let mut left = steps;
        for i in 0..self.steps.len() {
            let s = u64::from(self.steps[i]);
            if left == 0 {
                self.steps.truncate(i);
                self.controls.truncate(i * self.control_dim);
                return;
            }
            if s >= left {
                self.steps[i] = left as u32;
                self.steps.truncate(i + 1);
                self.controls.truncate((i + 1) * self.control_dim);
                return;
            }
            left -= s;
        }
    }

    /// Bytes the plan's buffers hold (their capacity).
    pub fn heap_bytes(&self) -> usize {
        self.controls.capacity() * std::mem::size_of::<f64>() + self.steps.capacity() * std::mem::size_of::<u32>()
    }

    /// Removes every segment, keeping the buffers.
    pub fn clear(&mut self) {
        self.controls.clear();
        self.steps.clear();
    }

    /// Number of segments.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether the plan has no segment.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// Segment `i`.
    pub fn segment(&self, i: usize) -> Segment<'_> {
        let d = self.control_dim;
        Segment { control: &self.controls[i * d..(i + 1) * d], steps: self.steps[i] }
    }

    /// The segments in order.
    pub fn segments(&self) -> impl ExactSizeIterator<Item = Segment<'_>> + '_ {
        (0..self.len()).map(move |i| self.segment(i))
    }

    /// Total number of steps.
    pub fn total_steps(&self) -> u64 {
        self.steps.iter().map(|&s| u64::from(s)).sum()
    }

    /// Duration in seconds for a system stepping every `step_secs`.
    pub fn duration_secs(&self, step_secs: f64) -> f64 {
        self.total_steps() as f64 * step_secs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_controls_are_one_per_step_over_the_range() {
        let mut p = Plan::new(2);
        p.push(&[1.0, 10.0], 2);
        p.push(&[2.0, 20.0], 3);
        let mut all = Vec::new();
        p.push_step_controls(0..u64::MAX, &mut all);
        assert_eq!(all, [1.0, 10.0, 1.0, 10.0, 2.0, 20.0, 2.0, 20.0, 2.0, 20.0]);
        let mut mid = vec![9.0, 90.0];
        p.push_step_controls(1..3, &mut mid);
        assert_eq!(mid, [9.0, 90.0, 1.0, 10.0, 2.0, 20.0]);
        let mut none = Vec::new();
        p.push_step_controls(4..4, &mut none);
        p.push_step_controls(7..9, &mut none);
        assert!(none.is_empty());
    }

    #[test]
    fn truncation_cuts_inside_a_segment() {
        let mut p = Plan::new(1);
        p.push(&[1.0], 3);
        p.push(&[2.0], 4);
        p.push(&[3.0], 5);
        let mut q = p.clone();
        q.truncate_steps(5);
        assert_eq!(q.total_steps(), 5);
        assert_eq!(q.len(), 2);
        assert_eq!(q.segment(1).steps, 2);
        let mut q = p.clone();
        q.truncate_steps(3);
        assert_eq!((q.len(), q.total_steps()), (1, 3));
        let mut q = p.clone();
        q.truncate_steps(100);
        assert_eq!(q, p);
        q.truncate_steps(0);
        assert!(q.is_empty());
    }
}
