//! [`StateLayout`]: where each part of a snapshot lives.

use std::ops::Range;

/// Layout of a state snapshot: `[time | qpos | qvel | act | ctrl | qacc_warmstart]`.
///
/// These are exactly the parts of `mjData` that `mj_step` reads from one step to the next for a
/// model without mocap bodies, user-applied forces or plugins, so restoring them continues a
/// simulation bitwise identically (tested in `tests/snapshot.rs`). `qacc_warmstart` is the
/// constraint solver's warm start: leaving it out changes the continuation in the last bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    /// Number of generalised coordinates.
    pub nq: usize,
    /// Number of degrees of freedom.
    pub nv: usize,
    /// Number of activations.
    pub na: usize,
    /// Number of controls.
    pub nu: usize,
}

impl StateLayout {
    /// The layout for the given model dimensions.
    pub fn new(nq: usize, nv: usize, na: usize, nu: usize) -> Self {
        StateLayout { nq, nv, na, nu }
    }
    /// Total snapshot length: `1 + nq + 2 nv + na + nu`.
    pub fn len(&self) -> usize {
        1 + self.nq + 2 * self.nv + self.na + self.nu
    }
    /// Never true: a snapshot always holds the time.
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Index of the simulation time.
    pub fn time(&self) -> usize {
        0
    }
    /// Range of qpos.
    pub fn qpos(&self) -> Range<usize> {
        1..1 + self.nq
    }
    /// Range of qvel.
    pub fn qvel(&self) -> Range<usize> {
        let s = 1 + self.nq;
        s..s + self.nv
    }
    /// Range of act.
    pub fn act(&self) -> Range<usize> {
        let s = 1 + self.nq + self.nv;
        s..s + self.na
    }
    /// Range of ctrl.
    pub fn ctrl(&self) -> Range<usize> {
        let s = 1 + self.nq + self.nv + self.na;
        s..s + self.nu
    }
    /// Range of qacc_warmstart.
    pub fn qacc_warmstart(&self) -> Range<usize> {
        let s = 1 + self.nq + self.nv + self.na + self.nu;
        s..s + self.nv
    }
}
