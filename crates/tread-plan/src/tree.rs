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
