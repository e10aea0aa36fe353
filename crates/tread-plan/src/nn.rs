//! [`NearestNeighbours`] over the workspace projection, backed by a kiddo k-d tree.

use kiddo::float::kdtree::KdTree;
use kiddo::SquaredEuclidean;

const BUCKET: usize = 32;

/// Bytes per indexed point counted by [`NearestNeighbours::used_bytes`]: 24 bytes of point and
/// item, in buckets half full on average.
pub const NN_BYTES_PER_POINT: usize = 48;

/// Nearest-neighbour index of node positions (x, y).
///
/// kiddo's fixed buckets cannot split more than `BUCKET` items that share a coordinate on one
/// axis (a robot turning in place adds many nodes at one position; depending on the kiddo
/// release, even a shared x alone is too many). So every point is stored nudged by a tiny
/// amount that depends only on its id: below 0.5 µm on each axis, distinct on each axis for
/// any 4096 consecutive ids, and deterministic. No distance test here can notice it.
#[derive(Debug)]
pub struct NearestNeighbours {
    tree: KdTree<f64, u64, 2, BUCKET, u32>,
    len: usize,
}

impl Default for NearestNeighbours {
    fn default() -> Self {
        Self::new()
    }
}

impl NearestNeighbours {
    /// An empty index.
    pub fn new() -> Self {
        NearestNeighbours { tree: KdTree::new(), len: 0 }
    }

    /// Bytes the index holds for its points, estimated: kiddo keeps each point (two `f64`) and
    /// its item (`u64`) in buckets of 32 that a split leaves half full, so about twice the
    /// [`NN_BYTES_PER_POINT`] of the data per point. O(1).
    pub fn used_bytes(&self) -> usize {
        self.len * NN_BYTES_PER_POINT
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Indexes again the positions of `tree`'s nodes that `include` accepts, the old index
    /// dropped first (so that a rebuild never holds two), and writes where each node is stored
    /// into `stored` when given (for [`NearestNeighbours::remove`]; the origin for a node left
    /// out): what a planner does after a reclaim ([`crate::kit::Run::reclaim_if_due`]).
    /// O(n log n).
    pub fn rebuild(
        &mut self,
        tree: &crate::Tree,
        include: impl Fn(crate::NodeId) -> bool,
        mut stored: Option<&mut Vec<[f64; 2]>>,
    ) {
        *self = NearestNeighbours::new();
        if let Some(s) = stored.as_deref_mut() {
            s.clear();
        }
        for (id, n) in tree.nodes() {
            let at = if include(id) { self.insert([n.pose.x, n.pose.y], id.0) } else { [0.0, 0.0] };
            if let Some(s) = stored.as_deref_mut() {
                s.push(at);
            }
        }
    }

    /// Inserts item `id` at `p`; returns the point actually stored (pass it to `remove`).
    pub fn insert(&mut self, p: [f64; 2], id: u32) -> [f64; 2] {
        const STEP: f64 = 1e-10;
        let stored =
            [p[0] + STEP * f64::from(id % 4096), p[1] + STEP * f64::from((id / 4096) % 4096 + (id % 4096) / 2)];
        self.tree.add(&stored, u64::from(id));
        self.len += 1;
        stored
    }

    /// Removes item `id` stored at `stored`.
    pub fn remove(&mut self, stored: [f64; 2], id: u32) {
        if self.tree.remove(&stored, u64::from(id)) > 0 {
            self.len -= 1;
        }
    }

    /// The nearest item and its distance.
    pub fn nearest(&self, p: [f64; 2]) -> Option<(u32, f64)> {
        if self.len == 0 {
            return None;
        }
        let n = self.tree.nearest_one::<SquaredEuclidean>(&p);
        Some((n.item as u32, n.distance.sqrt()))
    }

    /// Every item within `radius` of `p`, with distances, sorted by (distance, id), into `out`.
    pub fn within(&self, p: [f64; 2], radius: f64, out: &mut Vec<(u32, f64)>) {
        out.clear();
        if self.len == 0 {
            return;
        }
        for n in self.tree.within_unsorted::<SquaredEuclidean>(&p, radius * radius) {
            out.push((n.item as u32, n.distance.sqrt()));
        }
        out.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn many_items_at_one_point_do_not_break_the_tree() {
        let mut nn = NearestNeighbours::new();
        let mut stored = Vec::new();
        for i in 0..500 {
            stored.push(nn.insert([1.0, 2.0], i));
        }
        // and many sharing only x
        for i in 500..1500 {
            stored.push(nn.insert([3.0, f64::from(i)], i));
        }
        nn.insert([5.0, 5.0], 5000);
        let mut out = Vec::new();
        nn.within([1.0, 2.0], 0.001, &mut out);
        assert_eq!(out.len(), 500);
        assert_eq!(nn.nearest([4.9, 5.0]).unwrap().0, 5000);
        nn.within([3.0, 700.0], 2.5, &mut out);
        assert_eq!(out.iter().map(|x| x.0).collect::<Vec<_>>(), vec![700, 699, 701, 698, 702]);
        for (i, s) in stored.iter().enumerate() {
            nn.remove(*s, i as u32);
        }
        assert_eq!(nn.len(), 1);
    }

    #[test]
    fn within_matches_brute_force() {
        let mut nn = NearestNeighbours::new();
        let pts: Vec<[f64; 2]> =
            (0..300).map(|i| [(i as f64 * 0.37).sin() * 10.0, (i as f64 * 0.91).cos() * 10.0]).collect();
        for (i, p) in pts.iter().enumerate() {
            nn.insert(*p, i as u32);
        }
        let mut out = Vec::new();
        nn.within([1.0, -2.0], 3.5, &mut out);
        let mut brute: Vec<u32> =
            (0..300).filter(|&i| (pts[i][0] - 1.0).hypot(pts[i][1] + 2.0) <= 3.5).map(|i| i as u32).collect();
        let mut got: Vec<u32> = out.iter().map(|x| x.0).collect();
        brute.sort();
        got.sort();
        assert_eq!(got, brute);
    }
}
