//! [`Trajectory`]: the states a propagation visits.

/// The states visited by propagating a [`crate::Plan`]: the start state, then the state after every
/// step. Stored flat (`len() * dim` numbers) and reused between propagations.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Trajectory {
    dim: usize,
    step_secs: f64,
    states: Vec<f64>,
}

impl Trajectory {
    /// An empty trajectory for states of `dim` numbers recorded every `step_secs`.
    pub fn new(dim: usize, step_secs: f64) -> Self {
        Trajectory { dim, step_secs, states: Vec::new() }
    }

    /// Clears the states and sets the layout, keeping the buffer.
    pub fn reset(&mut self, dim: usize, step_secs: f64) {
        self.dim = dim;
        self.step_secs = step_secs;
        self.states.clear();
    }

    /// Reserves room for `n` more states.
    pub fn reserve(&mut self, n: usize) {
        self.states.reserve(n * self.dim);
    }

    /// Appends a state.
    ///
    /// # Panics
    /// If `state` has the wrong dimension.
    #[inline]
    pub fn push(&mut self, state: &[f64]) {
        assert_eq!(state.len(), self.dim, "state of wrong dimension");
        self.states.extend_from_slice(state);
    }

    /// Appends a state written in place by `write` (which gets a zeroed slot of `dim` numbers).
    #[inline]
    pub fn push_with(&mut self, write: impl FnOnce(&mut [f64])) {
        let n = self.states.len();
        self.states.resize(n + self.dim, 0.0);
        write(&mut self.states[n..]);
    }

    /// Appends the states of `next` after its first: `next` continues this trajectory (it was
    /// propagated from this one's last state), which then holds both, the shared state once.
    ///
    /// # Panics
    /// If the dimensions differ.
    pub fn continue_with(&mut self, next: &Trajectory) {
        assert_eq!(next.dim, self.dim, "trajectories of different dimension");
        self.states.extend_from_slice(next.states.get(self.dim..).unwrap_or_default());
    }

    /// Removes the last state.
    pub fn pop(&mut self) {
        let n = self.states.len().saturating_sub(self.dim);
        self.states.truncate(n);
    }

    /// Keeps only the first `len` states.
    pub fn truncate(&mut self, len: usize) {
        self.states.truncate(len * self.dim);
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Seconds between consecutive states.
    pub fn step_secs(&self) -> f64 {
        self.step_secs
    }

    /// Number of states (steps + 1 for a complete propagation).
    pub fn len(&self) -> usize {
        self.states.len().checked_div(self.dim).unwrap_or(0)
    }

    /// Whether no state was recorded.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// State `i`.
    pub fn state(&self, i: usize) -> &[f64] {
        &self.states[i * self.dim..(i + 1) * self.dim]
    }

    /// The first state.
    pub fn first(&self) -> Option<&[f64]> {
        (!self.is_empty()).then(|| self.state(0))
    }

    /// The last state.
    pub fn last(&self) -> Option<&[f64]> {
        (!self.is_empty()).then(|| self.state(self.len() - 1))
    }

    /// The states in order.
    pub fn states(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.states.chunks_exact(self.dim.max(1))
    }

    /// Duration covered: `(len - 1) * step_secs`.
    pub fn duration_secs(&self) -> f64 {
        self.len().saturating_sub(1) as f64 * self.step_secs
    }

    /// All numbers, state after state.
    pub fn as_flat(&self) -> &[f64] {
        &self.states
    }
}
