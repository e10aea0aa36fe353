//! [`Tree`]: the search tree, nodes in an arena.

use std::sync::{Arc, OnceLock};

use tread_core::{Plan, Pose2, System, Trajectory};

/// Index of a node in its [`Tree`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct NodeId(pub u32);

impl NodeId {
    /// As an index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Where each node of a tree went when [`Tree::retain`] removed some: the nodes kept keep
/// their order and are numbered from 0 again.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remap {
    new_of: Vec<u32>,
    kept: usize,
}

impl Remap {
    const GONE: u32 = u32::MAX;

    /// The new id of the node that was `old`, or `None` if it was removed (or never existed).
    pub fn get(&self, old: NodeId) -> Option<NodeId> {
        self.new_of.get(old.index()).copied().filter(|&n| n != Self::GONE).map(NodeId)
    }

    /// Number of nodes before.
    pub fn before(&self) -> usize {
        self.new_of.len()
    }

    /// Number of nodes kept.
    pub fn kept(&self) -> usize {
        self.kept
    }

    /// Number of nodes removed.
    pub fn removed(&self) -> usize {
        self.new_of.len() - self.kept
    }

    /// Keeps the entries of a per-node vector (one per node before) that belong to kept nodes,
    /// in their order, so that it is indexed by the new ids.
    pub fn retain<T>(&self, per_node: &mut Vec<T>) {
        debug_assert_eq!(per_node.len(), self.new_of.len(), "one entry per node");
        let mut i = 0;
        per_node.retain(|_| {
            let k = self.new_of.get(i).is_some_and(|&n| n != Self::GONE);
            i += 1;
            k
        });
    }
}

/// The edge into a node: the plan from the parent (the poses it passes are in
/// [`Tree::edge_poses`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Range of the edge's segments in the tree's segment arrays.
    pub segments: (u32, u32),
    /// Cost of the edge.
    pub cost: f64,
}

/// A tree node: what every planner knows of it. A planner's own per-node data (DIRT's region
/// radius, SST's active flag) lives with the planner, indexed by [`NodeId`].
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// Parent (`None` for the root).
    pub parent: Option<NodeId>,
    /// Workspace pose of the state.
    pub pose: Pose2,
    /// Cost-to-come g.
    pub g: f64,
    /// Ordering heuristic h at the state.
    pub h: f64,
    /// Admissible bound at the state.
    pub h_bound: f64,
    /// Whether the node lies in the goal region.
    pub in_goal: bool,
    /// Number of children.
    pub children: u32,
    /// The edge from the parent (`None` for the root).
    pub edge: Option<Edge>,
}

/// The poses along every edge, as f32 (x, y, θ): `poses[start[i]..start[i + 1]]` are node `i`'s
/// (empty for the root).
#[derive(Debug, Clone, Default)]
struct PoseArena {
    poses: Vec<[f32; 3]>,
    start: Vec<u32>,
}

impl PoseArena {
    fn of(&self, i: usize) -> &[[f32; 3]] {
        &self.poses[self.start[i] as usize..self.start[i + 1] as usize]
    }

    fn push_node(&mut self, poses: impl Iterator<Item = Pose2>) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        self.poses.extend(poses.map(|p| [p.x as f32, p.y as f32, p.theta as f32]));
        self.start.push(self.poses.len() as u32);
    }
}

/// Where a tree's edge poses come from.
#[derive(Clone)]
enum EdgePoses {
    /// Recorded as the edges are added.
    Kept(PoseArena),
    /// Propagated again from the edges' plans the first time they are asked for after the last
    /// node was added (the system's propagation is deterministic, so they are the recorded ones).
    OnDemand { system: Arc<dyn System>, cache: OnceLock<PoseArena> },
}

impl std::fmt::Debug for EdgePoses {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EdgePoses::Kept(a) => write!(f, "Kept({} poses)", a.poses.len()),
            EdgePoses::OnDemand { system, cache } => {
                write!(
                    f,
                    "OnDemand({}, {})",
                    system.name(),
                    if cache.get().is_some() { "propagated" } else { "not yet" }
                )
            }
        }
    }
}

impl Default for EdgePoses {
    fn default() -> Self {
        EdgePoses::Kept(PoseArena::default())
    }
}

/// The search tree: node data, states and edges in flat arenas.
///
/// The poses along the edges (for pictures and recordings) are recorded as edges are added
/// ([`Tree::new`]), or, for a system that is cheap to propagate, propagated again from the
/// edges' plans when they are first asked for ([`Tree::with_poses_on_demand`]): for a learned
/// first-order drive they are a third of what a tree would hold.
#[derive(Debug, Clone, Default)]
pub struct Tree {
    nodes: Vec<Node>,
    state_dim: usize,
    states: Vec<f64>,
    controls: Vec<f64>,
    steps: Vec<u32>,
    control_dim: usize,
    poses: EdgePoses,
}

impl Tree {
    /// An empty tree for states of `state_dim` and controls of `control_dim` numbers, recording
    /// the poses along each edge as it is added.
    pub fn new(state_dim: usize, control_dim: usize) -> Self {
        Tree { state_dim, control_dim, ..Self::default() }
    }

    /// An empty tree of `system`'s states and controls that does not record the poses along its
    /// edges: [`Tree::edge_poses`] propagates every edge's plan from its parent's state again the
    /// first time it is called after a node was added (one pass over the tree, then cached).
    /// Meant for systems that are cheap to propagate
    /// ([`tread_core::System::cheap_to_propagate`]) and runs whose poses are read after the run.
    pub fn with_poses_on_demand(system: Arc<dyn System>) -> Self {
        Tree {
            state_dim: system.state_dim(),
            control_dim: system.control_bounds().dim(),
            poses: EdgePoses::OnDemand { system, cache: OnceLock::new() },
            ..Self::default()
        }
    }

    /// Records the poses along every edge added from now on, and those of the edges already in
    /// the tree (for an observer that reads them while the tree grows).
    pub fn keep_edge_poses(&mut self) {
        if let EdgePoses::OnDemand { .. } = self.poses {
            let arena = self.pose_arena().clone();
            self.poses = EdgePoses::Kept(arena);
        }
    }

    /// Whether the poses along the edges are recorded as edges are added.
    pub fn keeps_edge_poses(&self) -> bool {
        matches!(self.poses, EdgePoses::Kept(_))
    }

    fn pose_arena(&self) -> &PoseArena {
        match &self.poses {
            EdgePoses::Kept(a) => a,
            EdgePoses::OnDemand { system, cache } => cache.get_or_init(|| self.propagate_poses(&**system)),
        }
    }

    /// Every edge's poses, propagated from its parent's state.
    fn propagate_poses(&self, system: &dyn System) -> PoseArena {
        let mut arena = PoseArena::default();
        let mut propagator = system.propagator();
        let (mut plan, mut traj) = (Plan::new(self.control_dim), Trajectory::default());
        for (id, node) in self.nodes() {
            match node.parent {
                None => arena.push_node(std::iter::empty()),
                Some(parent) => {
                    plan.clear();
                    self.append_edge_plan(id, &mut plan);
                    // the edge was propagated from this state with this plan when it was added
                    if propagator.propagate(self.state(parent), &plan, &mut traj).is_ok() {
                        arena.push_node(traj.states().map(|s| system.pose(s)));
                    } else {
                        arena.push_node(std::iter::empty());
                    }
                }
            }
        }
        arena
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the tree has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// A node.
    pub fn node(&self, id: NodeId) -> &Node {
        &self.nodes[id.index()]
    }

    /// A node, mutably.
    pub fn node_mut(&mut self, id: NodeId) -> &mut Node {
        &mut self.nodes[id.index()]
    }

    /// The nodes in insertion order.
    pub fn nodes(&self) -> impl ExactSizeIterator<Item = (NodeId, &Node)> + '_ {
        self.nodes.iter().enumerate().map(|(i, n)| (NodeId(i as u32), n))
    }

    /// The state of a node.
    pub fn state(&self, id: NodeId) -> &[f64] {
        let d = self.state_dim;
        &self.states[id.index() * d..(id.index() + 1) * d]
    }

    /// The poses along a node's incoming edge (parent's pose first), as f32 (x, y, θ); empty for
    /// the root. On a tree made by [`Tree::with_poses_on_demand`] the first call after a node was
    /// added propagates the whole tree's edges again.
    pub fn edge_poses(&self, id: NodeId) -> &[[f32; 3]] {
        self.pose_arena().of(id.index())
    }

    /// Appends the plan of a node's incoming edge to `out`.
    pub fn append_edge_plan(&self, id: NodeId, out: &mut Plan) {
        if let Some(e) = self.nodes[id.index()].edge {
            let d = self.control_dim;
            for s in e.segments.0 as usize..e.segments.1 as usize {
                out.push(&self.controls[s * d..(s + 1) * d], self.steps[s]);
            }
        }
    }

    /// The steps of the edge into `id` (0 for the root).
    pub fn edge_steps(&self, id: NodeId) -> u64 {
        self.nodes[id.index()]
            .edge
            .map_or(0, |e| self.steps[e.segments.0 as usize..e.segments.1 as usize].iter().map(|&s| u64::from(s)).sum())
    }

    /// The path from the root to `id`.
    pub fn path_to(&self, id: NodeId) -> Vec<NodeId> {
        let mut path = vec![id];
        let mut c = id;
        while let Some(p) = self.nodes[c.index()].parent {
            path.push(p);
            c = p;
        }
        path.reverse();
        path
    }

    /// Adds the root (the tree must be empty): its state, pose, heuristics and whether it lies in
    /// the goal.
    pub fn add_root(&mut self, state: &[f64], pose: Pose2, h: f64, h_bound: f64, in_goal: bool) -> NodeId {
        debug_assert!(self.nodes.is_empty());
        self.states.extend_from_slice(state);
        self.nodes.push(Node { parent: None, pose, g: 0.0, h, h_bound, in_goal, children: 0, edge: None });
        self.record_poses(std::iter::empty());
        NodeId(0)
    }

    /// Adds a node reached from `parent` by `plan`, passing `poses` (the parent's pose first; not
    /// evaluated by a tree whose poses are propagated on demand): its state, pose, edge cost,
    /// heuristics and whether it lies in the goal. Its cost-to-come
    /// is the parent's plus `edge_cost`. Most planners call [`Tree::add_candidate`] instead.
    #[allow(clippy::too_many_arguments, reason = "the node's data, all needed; add_candidate is the short form")]
    pub fn add(
        &mut self,
        parent: NodeId,
        state: &[f64],
        pose: Pose2,
        plan: &Plan,
        poses: impl Iterator<Item = Pose2>,
        edge_cost: f64,
        h: f64,
        h_bound: f64,
        in_goal: bool,
    ) -> NodeId {
        let id = NodeId(self.nodes.len() as u32);
        self.states.extend_from_slice(state);
        let s0 = self.steps.len() as u32;
        for seg in plan.segments() {
            self.controls.extend_from_slice(seg.control);
            self.steps.push(seg.steps);
        }
        self.record_poses(poses);
        let g = self.nodes[parent.index()].g + edge_cost;
        self.nodes[parent.index()].children += 1;
        self.nodes.push(Node {
            parent: Some(parent),
            pose,
            g,
            h,
            h_bound,
            in_goal,
            children: 0,
            edge: Some(Edge { segments: (s0, self.steps.len() as u32), cost: edge_cost }),
        });
        id
    }

    /// Records a new node's edge poses, or forgets the poses propagated on demand so far.
    fn record_poses(&mut self, poses: impl Iterator<Item = Pose2>) {
        match &mut self.poses {
            EdgePoses::Kept(a) => a.push_node(poses),
            EdgePoses::OnDemand { cache, .. } => {
                cache.take();
            }
        }
    }

    /// Which nodes are still worth keeping once a solution of cost `best` is known: those from
    /// which a cheaper one may still be found (g + h_bound < `best`, `h_bound` being admissible),
    /// the nodes in `protect` (the best solution's end), the root, and every ancestor of a node
    /// kept; minus the nodes `gone` names (a planner's own dead nodes, such as SST's pruned
    /// leaves) unless one of the others needs them. Into `keep`, one flag per node. O(n).
    pub fn worth_keeping(&self, best: f64, protect: &[NodeId], gone: impl Fn(NodeId) -> bool, keep: &mut Vec<bool>) {
        keep.clear();
        keep.resize(self.nodes.len(), false);
        for p in protect {
            if let Some(k) = keep.get_mut(p.index()) {
                *k = true;
            }
        }
        // a child's id is above its parent's, so one pass from the last node closes the set
        // under ancestors
        for i in (0..self.nodes.len()).rev() {
            let n = &self.nodes[i];
            let id = NodeId(i as u32);
            if !keep[i] && n.g + n.h_bound < best && !gone(id) {
                keep[i] = true;
            }
            if keep[i] {
                if let Some(p) = n.parent {
                    keep[p.index()] = true;
                }
            }
        }
        if let Some(root) = keep.first_mut() {
            *root = true;
        }
    }

    /// Removes every node whose flag in `keep` is false (one flag per node; the set must hold
    /// the root and every kept node's parent, as [`Tree::worth_keeping`] makes it), moving the
    /// rest down in their order, in place: node data, states, edge plans, recorded poses (so a
    /// reclaim never holds two copies of the tree; the arenas keep their capacity for the nodes
    /// to come). Children are counted again over the nodes kept. Returns where each node went,
    /// for the planner's own node data, its indices and its observers. O(n).
    pub fn retain(&mut self, keep: &[bool]) -> Remap {
        assert_eq!(keep.len(), self.nodes.len(), "one flag per node");
        let mut new_of = vec![Remap::GONE; self.nodes.len()];
        let (d, cd) = (self.state_dim, self.control_dim);
        let (mut kept, mut seg, mut pose_at) = (0usize, 0usize, 0usize);
        for i in 0..self.nodes.len() {
            if !keep[i] {
                continue;
            }
            // everything of node i moves down to where the nodes kept so far end
            new_of[i] = kept as u32;
            let mut n = self.nodes[i].clone();
            n.children = 0;
            n.parent = n.parent.map(|p| {
                let np = new_of[p.index()];
                assert!(np != Remap::GONE, "node {i} is kept without its parent {}", p.0);
                NodeId(np)
            });
            if let Some(p) = n.parent {
                self.nodes[p.index()].children += 1;
            }
            if let Some(e) = &mut n.edge {
                let (a, b) = (e.segments.0 as usize, e.segments.1 as usize);
                self.controls.copy_within(a * cd..b * cd, seg * cd);
                self.steps.copy_within(a..b, seg);
                e.segments = (seg as u32, (seg + b - a) as u32);
                seg += b - a;
            }
            self.states.copy_within(i * d..(i + 1) * d, kept * d);
            if let EdgePoses::Kept(arena) = &mut self.poses {
                let (a, b) = (arena.start[i] as usize, arena.start[i + 1] as usize);
                arena.poses.copy_within(a..b, pose_at);
                // the poses' new bounds; in place since kept <= i: an entry a later node reads is
                // either not written here or (nothing removed before it) written with its own value
                arena.start[kept] = pose_at as u32;
                pose_at += b - a;
                arena.start[kept + 1] = pose_at as u32;
            }
            self.nodes[kept] = n;
            kept += 1;
        }
        self.nodes.truncate(kept);
        self.states.truncate(kept * d);
        self.controls.truncate(seg * cd);
        self.steps.truncate(seg);
        match &mut self.poses {
            EdgePoses::Kept(arena) => {
                arena.poses.truncate(pose_at);
                arena.start.truncate(kept + 1);
            }
            EdgePoses::OnDemand { cache, .. } => {
                cache.take();
            }
        }
        Remap { new_of, kept }
    }

    /// Bytes the tree's arenas hold in use (their lengths, not their spare capacity): what a
    /// planner counts toward its memory budget (`kit::Run::hold`). Recorded poses
    /// count, and poses propagated on demand once they are. O(1).
    pub fn used_bytes(&self) -> usize {
        let poses = match &self.poses {
            EdgePoses::Kept(a) => a.poses.len() * 12 + a.start.len() * 4,
            EdgePoses::OnDemand { cache, .. } => cache.get().map_or(0, |a| a.poses.len() * 12 + a.start.len() * 4),
        };
        self.nodes.len() * std::mem::size_of::<Node>()
            + self.states.len() * 8
            + self.controls.len() * 8
            + self.steps.len() * 4
            + poses
    }

    /// Bytes held by the tree's arenas (capacity), for memory benchmarks; recorded poses count,
    /// poses propagated on demand do not.
    pub fn heap_bytes(&self) -> usize {
        let poses = match &self.poses {
            EdgePoses::Kept(a) => a.poses.capacity() * 12 + a.start.capacity() * 4,
            EdgePoses::OnDemand { .. } => 0,
        };
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.states.capacity() * 8
            + self.controls.capacity() * 8
            + self.steps.capacity() * 4
            + poses
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    /// A random tree of `n` nodes with 2-number states and 1-number controls, each edge's poses
    /// kept, its costs and bounds random.
    fn random_tree(n: usize, seed: u64) -> Tree {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut t = Tree::new(2, 1);
        t.add_root(&[0.0, 0.0], Pose2::default(), 10.0, 8.0, false);
        for i in 1..n {
            let parent = NodeId(rng.random_range(0..i as u32));
            let mut plan = Plan::new(1);
            for _ in 0..rng.random_range(1..4) {
                plan.push(&[rng.random_range(-1.0..1.0)], rng.random_range(1..5));
            }
            let pose = Pose2::new(rng.random_range(0.0..10.0), rng.random_range(0.0..10.0), 0.0);
            let poses = (0..3).map(|k| Pose2::new(pose.x + f64::from(k), pose.y, 0.1 * f64::from(k)));
            let cost = rng.random_range(0.1..3.0);
            let h_bound = rng.random_range(0.0..8.0);
            t.add(parent, &[i as f64, -(i as f64)], pose, &plan, poses, cost, h_bound + 1.0, h_bound, false);
        }
        t
    }

    #[test]
    fn retain_keeps_exactly_the_nodes_that_may_help_and_their_ancestors_with_their_data() {
        for seed in 0..20 {
            let t = random_tree(300, seed);
            let best = 9.0;
            let protect = [NodeId(299)];
            let mut keep = Vec::new();
            t.worth_keeping(best, &protect, |n| n.0 % 7 == 3, &mut keep);
            // independent truth: a node stays iff it is the root, protected, may help (and is not
            // named gone), or has such a node below it
            let helps = |i: usize| {
                let n = t.node(NodeId(i as u32));
                i == 0 || protect.contains(&NodeId(i as u32)) || (n.g + n.h_bound < best && i % 7 != 3)
            };
            for (i, &k) in keep.iter().enumerate() {
                let below = (0..t.len()).any(|j| helps(j) && t.path_to(NodeId(j as u32)).contains(&NodeId(i as u32)));
                assert_eq!(k, below, "seed {seed}, node {i}");
            }
            let mut after = t.clone();
            let remap = after.retain(&keep);
            assert_eq!(remap.kept(), keep.iter().filter(|&&k| k).count());
            assert_eq!(after.len(), remap.kept());
            assert!(remap.removed() > 0, "seed {seed}: something to remove");
            let mut last = None;
            for (i, &k) in keep.iter().enumerate() {
                let old = NodeId(i as u32);
                let Some(new) = remap.get(old) else {
                    assert!(!k);
                    continue;
                };
                // in order, with the same data, parent, edge plan, state and poses
                assert!(last < Some(new));
                last = Some(new);
                let (a, b) = (t.node(old), after.node(new));
                assert_eq!((a.pose, a.g, a.h, a.h_bound, a.in_goal), (b.pose, b.g, b.h, b.h_bound, b.in_goal));
                assert_eq!(a.parent.map(|p| remap.get(p).unwrap()), b.parent);
                assert_eq!(t.state(old), after.state(new));
                assert_eq!(t.edge_poses(old), after.edge_poses(new));
                let (mut pa, mut pb) = (Plan::new(1), Plan::new(1));
                t.append_edge_plan(old, &mut pa);
                after.append_edge_plan(new, &mut pb);
                assert_eq!(pa, pb);
                assert_eq!(t.edge_steps(old), after.edge_steps(new));
                let children = after.nodes().filter(|(_, n)| n.parent == Some(new)).count();
                assert_eq!(b.children as usize, children);
            }
            // per-node data follows
            let mut per: Vec<usize> = (0..t.len()).collect();
            remap.retain(&mut per);
            assert_eq!(per.len(), after.len());
            assert!(per
                .iter()
                .enumerate()
                .all(|(new, &old)| remap.get(NodeId(old as u32)) == Some(NodeId(new as u32))));
            assert!(after.used_bytes() < t.used_bytes());
        }
    }
}
