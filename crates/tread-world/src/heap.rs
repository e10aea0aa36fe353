//! A min-heap entry for the grid searches: cost, then cell index (for determinism).

use std::cmp::Ordering;

/// `(cost, cell)`, ordered so that `BinaryHeap` pops the lowest cost first and, among equal
/// costs, the lowest cell index.
#[derive(Debug, PartialEq)]
pub(crate) struct Entry(pub f64, pub u32);

impl Eq for Entry {}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then_with(|| o.1.cmp(&self.1))
    }
}
