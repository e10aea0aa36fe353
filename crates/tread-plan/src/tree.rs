//! [`Tree`]: the search tree, nodes in an arena.

use tread_core::{Plan, Pose2};

/// Index of a node in its [`Tree`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct NodeId(pub u32);

impl NodeId {
    /// As an index.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// The edge into a node: the plan from the parent and the poses it passes (for pictures).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Edge {
    /// Range of the edge's segments in the tree's segment arrays.
    pub segments: (u32, u32),
    /// Range of the edge's poses in the tree's pose array.
    pub poses: (u32, u32),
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

/// The search tree: node data, states and edges in flat arenas.
#[derive(Debug, Clone, Default)]
pub struct Tree {
    nodes: Vec<Node>,
    state_dim: usize,
    states: Vec<f64>,
    controls: Vec<f64>,
    steps: Vec<u32>,
    control_dim: usize,
    poses: Vec<[f32; 3]>,
}

impl Tree {
    /// An empty tree for states of `state_dim` and controls of `control_dim` numbers.
    pub fn new(state_dim: usize, control_dim: usize) -> Self {
        Tree { state_dim, control_dim, ..Self::default() }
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

    /// The poses along a node's incoming edge (parent's pose first), as f32 (x, y, θ).
    pub fn edge_poses(&self, id: NodeId) -> &[[f32; 3]] {
        match self.nodes[id.index()].edge {
            Some(e) => &self.poses[e.poses.0 as usize..e.poses.1 as usize],
            None => &[],
        }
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
        NodeId(0)
    }

    /// Adds a node reached from `parent` by `plan`, passing `poses` (the parent's pose first):
    /// its state, pose, edge cost, heuristics and whether it lies in the goal. Its cost-to-come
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
        let p0 = self.poses.len() as u32;
        self.poses.extend(poses.map(|p| [p.x as f32, p.y as f32, p.theta as f32]));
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
            edge: Some(Edge {
                segments: (s0, self.steps.len() as u32),
                poses: (p0, self.poses.len() as u32),
                cost: edge_cost,
            }),
        });
        id
    }

    /// Adds the node a propagated candidate edge reaches from `parent` (see
    /// [`crate::kit::build_candidate`]).
    pub fn add_candidate(
        &mut self,
        parent: NodeId,
        c: &crate::kit::Candidate,
        system: &dyn tread_core::System,
    ) -> NodeId {
        let end = c.traj.last().expect("a propagation records its start");
        self.add(
            parent,
            end,
            c.end_pose,
            &c.plan,
            c.traj.states().map(|s| system.pose(s)),
            c.cost,
            c.h,
            c.h_bound,
            c.in_goal,
        )
    }

    /// Bytes held by the tree's arenas (capacity), for memory benchmarks.
    pub fn heap_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
            + self.states.capacity() * 8
            + self.controls.capacity() * 8
            + self.steps.capacity() * 4
            + self.poses.capacity() * 12
    }
}
