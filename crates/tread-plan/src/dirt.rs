//! [`Dirt`]: Dominance-Informed Region Trees (Littlefield & Bekris, IROS 2018).

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use tread_core::{Plan, Pose2};

use crate::expansion::{Expansion, ExpansionContext, Proposal};
use crate::kit::{build_candidate, sample_point, search, Candidate, Loop, Run, Steps};
use crate::nn::NearestNeighbours;
use crate::observer::Observer;
use crate::params::{Build, Registered};
use crate::problem::Problem;
use crate::stop::StopCondition;
use crate::tree::{NodeId, Remap, Tree};
use crate::{Outcome, Planner};

crate::tunables! {
    /// DIRT's tunables.
    #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(default, deny_unknown_fields)]
    pub struct DirtParams {
        /// Edges propagated on a node's first expansion (the Blossom number; later ones propagate
        /// one). Unset: the learned controller's card's measured best, else 5.
        pub blossom: usize = 5, in [1, 1024];
        /// Drop an edge whose end lies inside the region of a node that dominates it (lower f).
        pub prune: bool = false;
        // 4 MiB hold about 8 000 first-order learned edges; a larger store did not lower the
        // cost of 20 s runs on a 1024² city
        /// MiB the edges waiting at nodes for their later selections may hold, all told; beyond it
        /// the waiting edge of highest f = g + cost + h is dropped (its node propagates anew when
        /// next selected).
        pub store_mib: f64 = 4.0, in [0.0, 1048576.0];
        // 8, side by side on the Segway (RLC, 10 s): the pillar room's median cost fell from
        // 1.34x to 1.26x the lower bound (3 failures: 1.23x), and the city maps were solved in 86
        // of 90 runs (3: 84; never: 85)
        /// Selections in a row that add no edge after which a node gives up its dominance-informed
        /// region (0: never), so that a dead end stops dominating its neighbourhood.
        pub give_up_after: u32 = 8;
        /// Nodes selected and expanded together in a round: their Blossoms are proposed and
        /// propagated at once (on the propagation threads), then merged into the tree in order. The
        /// tree depends on it, never on the number of threads; 1 is the paper's DIRT, one node at
        /// a time. Unset in a run: 32 with the learned controller on an analytic drive toward a
        /// goal region, else 1.
        pub round: usize = 1, in [1, 256];
        // 2000: the first-order city's first solutions came within a few hundred iterations one
        // node at a time (city:3:256, seeds 1-3: 225, 68, 148), and after 6-20x as many in rounds
        // of 32 from the start (1 315, 1 380, 1 255)
        /// With a round above 1: iterations one node at a time before rounds begin, unless the
        /// first solution comes sooner. A round's nodes are chosen before any of them is added, so
        /// a greedy descent goes one node per round; one node at a time finds the first solution
        /// in a fraction of the iterations.
        pub round_start: u64 = 2000, in [0, 1000000000];
    }
}

impl DirtParams {
    /// The bytes [`DirtParams::store_mib`] allows.
    pub fn store_bytes(&self) -> usize {
        (self.store_mib * f64::from(1u32 << 20)) as usize
    }
}

/// DIRT with Blossom expansion.
///
/// - **Selection**: after an edge whose end improves on its parent's h, that child is expanded
///   next (greedy descent). Otherwise a random workspace point is drawn, and a node is chosen
///   uniformly from those within `r_max` whose dominance-informed region contains the point. If
///   there are none, the choice is among the nodes whose region contains the point's nearest
///   node (that node always qualifies).
/// - **Blossom expansion**: a node's first expansion propagates `blossom` edges, later ones one.
///   The edges are stored and taken best-h first. An edge is dropped by branch-and-bound
///   (g + cost + h_bound > best), when it is invalid, or (with `prune`) when a dominating node's
///   region covers it. The first edge that survives is added; the rest wait for the node's next
///   selection without their trajectories: a system that is cheap to propagate
///   ([`tread_core::System::cheap_to_propagate`]) propagates a waiting edge again when it comes
///   up, a simulator keeps its poses and end state (checked when stored) and needs no new
///   propagation. The trees are the same either way. The waiting edges hold at most
///   [`DirtParams::store_bytes`]: beyond it the one with the highest f = g + cost + h goes.
/// - **Regions**: a new node's radius starts at its distance to the parent. Every node within
///   max(r, r_max) that has a lower f = g + h shrinks it to that distance. Nodes the new node
///   dominates shrink their own radius to their distance to it. A node whose last
///   [`DirtParams::give_up_after`] selections added nothing (a dead end) gives up its region
///   (radius 0), so that it stops starving the nodes it dominates.
///
/// **Threads**: a Blossom's plans are propagated on [`crate::Workers`] (see [`Dirt::threads`]),
/// and an expansion that rolls plans out may use them too; the results are taken in the plans'
/// order, so the tree is the same whatever the number of threads.
pub struct Dirt<E: Expansion> {
    params: DirtParams,
    expansion: E,
    threads: usize,
}

impl<E: Expansion> Dirt<E> {
    /// DIRT over `expansion`, propagating on the calling thread.
    pub fn new(params: DirtParams, expansion: E) -> Self {
        Dirt { params, expansion, threads: 1 }
    }

    /// Propagates on `threads` threads (0: every core; 1, the default: the calling thread). The
    /// tree does not depend on it; systems that are cheap to propagate always use one.
    #[must_use]
    pub fn threads(mut self, threads: usize) -> Self {
        self.threads = threads;
        self
    }

    /// The expansion.
    pub fn expansion(&self) -> &E {
        &self.expansion
    }
}

impl Registered for Dirt<Box<dyn Expansion>> {
    type Params = DirtParams;
    const NAME: &'static str = "dirt";
    const SUMMARY: &'static str =
        "dominance-informed region trees with Blossom expansion (the paper's planner; asymptotically optimal)";
    fn build(params: DirtParams, with: Build) -> Self {
        Dirt::new(params, with.expansion).threads(with.threads)
    }
}

/// A Blossom edge kept for a node's later selections, without its trajectory. For a system that
/// is cheap to propagate (the analytic drives) it keeps the plan, cost and heuristics, and is
/// propagated again and checked when it is taken, as before. For a simulator it keeps what adding
/// it needs (the plan, the end state, the poses along it), checked when it is stored, so taking it
/// needs no propagation; for the Segway that is a tenth of the trajectory (12 bytes per step for
/// the poses, against a 34-number MuJoCo snapshot).
#[derive(Debug, Default)]
struct StoredEdge {
    /// Whether it must be propagated again (and checked) when it is taken.
    again: bool,
    /// False for an edge found invalid: it is dropped when it comes up, as if checked then.
    valid: bool,
    plan: Plan,
    end_state: Vec<f64>,
    poses: Vec<[f32; 3]>,
    cost: f64,
    h: f64,
    h_bound: f64,
    in_goal: bool,
    end_pose: Pose2,
    /// The next edge waiting at the same node ([`NONE`]: none).
    next: u32,
    /// The node it waits at.
    node: u32,
    /// Bumped whenever the slot is freed, so that an eviction entry of its earlier edges is
    /// recognised as stale.
    generation: u32,
    /// What it counts against the store's budget while it waits.
    bytes: usize,
}

/// No slot.
const NONE: u32 = u32::MAX;

impl StoredEdge {
    /// Keeps `c`'s plan, cost and heuristics in this slot's buffers and, unless it will be
    /// propagated again when taken (`again`), its end state and the poses along it.
    fn keep(&mut self, c: &Candidate, sys: &dyn tread_core::System, again: bool) {
        self.again = again;
        self.plan.clone_from(&c.plan);
        self.end_state.clear();
        self.poses.clear();
        if !again {
            self.end_state.extend_from_slice(c.traj.last().expect("a propagation records its start"));
            self.poses.extend(c.traj.states().map(|s| {
                let p = sys.pose(s);
                [p.x as f32, p.y as f32, p.theta as f32]
            }));
        }
        (self.cost, self.h, self.h_bound, self.in_goal, self.end_pose) =
            (c.cost, c.h, c.h_bound, c.in_goal, c.end_pose);
    }

    /// Bytes it holds: the slot and its buffers' capacity.
    fn held_bytes(&self) -> usize {
        std::mem::size_of::<Self>()
            + self.plan.heap_bytes()
            + self.end_state.capacity() * std::mem::size_of::<f64>()
            + self.poses.capacity() * std::mem::size_of::<[f32; 3]>()
    }
}

/// A waiting edge in the eviction order: the highest f first, then the highest slot.
#[derive(Debug, Clone, Copy)]
struct Evict {
    f: f64,
    slot: u32,
    generation: u32,
}

impl PartialEq for Evict {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == std::cmp::Ordering::Equal
    }
}
impl Eq for Evict {}
impl PartialOrd for Evict {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Evict {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.f.total_cmp(&o.f).then(self.slot.cmp(&o.slot)).then(self.generation.cmp(&o.generation))
    }
}

/// Stored edges, in slots reused across iterations. A slot is taken for every edge propagated
/// (the slot's number breaks ties between equal h, in the order the slots were taken and freed),
/// and filled only when the edge has to wait. The edges waiting at a node form a list through
/// their slots, best h first; all of them hold at most `budget` bytes.
struct Store {
    slots: Vec<StoredEdge>,
    free: Vec<u32>,
    /// Per node, its first waiting edge ([`NONE`]: none).
    head: Vec<u32>,
    /// Bytes the waiting edges hold.
    bytes: usize,
    budget: usize,
    /// The waiting edges, highest f on top; entries of freed slots are skipped (and swept out
    /// when they outnumber the waiting edges).
    evict: std::collections::BinaryHeap<Evict>,
    waiting: usize,
}

impl Store {
    fn new(budget: usize) -> Self {
        Store {
            slots: Vec::new(),
            free: Vec::new(),
            head: vec![NONE],
            bytes: 0,
            budget,
            evict: std::collections::BinaryHeap::new(),
            waiting: 0,
        }
    }

    fn take(&mut self) -> u32 {
        self.free.pop().unwrap_or_else(|| {
            self.slots.push(StoredEdge::default());
            (self.slots.len() - 1) as u32
        })
    }

    fn release(&mut self, slot: u32) {
        let e = &mut self.slots[slot as usize];
        e.generation = e.generation.wrapping_add(1);
        self.free.push(slot);
    }

    /// Bytes it holds: the waiting edges, the slots free for reuse, the lists and the eviction
    /// order.
    fn held(&self) -> usize {
        self.bytes
            + (self.slots.len() - self.waiting) * std::mem::size_of::<StoredEdge>()
            + self.free.len() * 4
            + self.head.len() * 4
            + self.evict.len() * std::mem::size_of::<Evict>()
    }

    /// Makes room for a new node (with no waiting edge).
    fn add_node(&mut self) {
        self.head.push(NONE);
    }

    /// Follows a reclaim: the edges waiting at removed nodes are dropped, the others wait at
    /// their nodes' new ids.
    fn renumber(&mut self, remap: &Remap) {
        for old in 0..self.head.len() {
            if remap.get(NodeId(old as u32)).is_none() {
                let mut at = self.head[old];
                while at != NONE {
                    let next = self.slots[at as usize].next;
                    self.unwait(at);
                    self.release(at);
                    at = next;
                }
            }
        }
        remap.retain(&mut self.head);
        for (new, &first) in self.head.iter().enumerate() {
            let mut at = first;
            while at != NONE {
                self.slots[at as usize].node = new as u32;
                at = self.slots[at as usize].next;
            }
        }
    }

    fn has_waiting(&self, node: NodeId) -> bool {
        self.head[node.index()] != NONE
    }

    /// Takes the best waiting edge of `node` off its list (its slot stays filled until taken
    /// again).
    fn pop(&mut self, node: NodeId) -> Option<u32> {
        let slot = self.head[node.index()];
        if slot == NONE {
            return None;
        }
        self.head[node.index()] = self.slots[slot as usize].next;
        self.unwait(slot);
        Some(slot)
    }

    fn unwait(&mut self, slot: u32) {
        self.bytes -= self.slots[slot as usize].bytes;
        self.waiting -= 1;
    }

    /// Puts `slot` (filled) first on `node`'s list, its f being `f`, and drops the waiting edges
    /// of highest f while the store holds more than its budget.
    fn wait(&mut self, node: NodeId, slot: u32, f: f64) {
        let e = &mut self.slots[slot as usize];
        e.node = node.0;
        e.next = self.head[node.index()];
        e.bytes = e.held_bytes();
        self.head[node.index()] = slot;
        self.bytes += e.bytes;
        self.waiting += 1;
        self.evict.push(Evict { f, slot, generation: e.generation });
        while self.bytes > self.budget {
            let Some(top) = self.evict.pop() else { break };
            let e = &self.slots[top.slot as usize];
            if e.generation != top.generation {
                continue;
            }
            // unlink it from its node's list
            let (node, next) = (e.node as usize, e.next);
            if self.head[node] == top.slot {
                self.head[node] = next;
            } else {
                let mut at = self.head[node];
                while self.slots[at as usize].next != top.slot {
                    at = self.slots[at as usize].next;
                }
                self.slots[at as usize].next = next;
            }
            self.unwait(top.slot);
            self.release(top.slot);
        }
        if self.evict.len() > 2 * self.waiting + 64 {
            let slots = &self.slots;
            self.evict.retain(|x| slots[x.slot as usize].generation == x.generation);
        }
    }
}

/// One plan of this iteration's Blossom: the expansion's proposal, and the edge made of it.
#[derive(Default)]
struct BlossomEdge {
    proposal: Proposal,
    cand: Candidate,
    /// Whether its propagation succeeded.
    ok: bool,
    /// In a round: whether it is valid in the world (checked on the threads).
    valid: bool,
}

/// One selected node's Blossom: its edges, those that propagated (slot, edge; best h last) and
/// the node's state. A round holds one per node; one node at a time uses the first.
#[derive(Default)]
struct DirtItem {
    blossom: Vec<BlossomEdge>,
    fresh: Vec<(u32, u32)>,
    /// Edges in `blossom` this time.
    len: usize,
    state: Vec<f64>,
}

/// What DIRT needs of an edge to decide whether to add it.
struct EdgeView {
    cost: f64,
    h: f64,
    h_bound: f64,
    end_pose: Pose2,
}

/// DIRT's own node data: the dominance-informed region radius of every node, by [`NodeId`].
struct Regions(Vec<f64>);

impl Regions {
    fn of(&self, n: NodeId) -> f64 {
        self.0[n.index()]
    }
}

fn f_of(tree: &Tree, n: NodeId) -> f64 {
    let node = tree.node(n);
    node.g + node.h
}

/// A DIRT run's state: everything kept in step with the tree, and the iteration's reused
/// buffers; its [`Steps`] are DIRT's selection, Blossom expansion and regions.
struct DirtRun {
    params: DirtParams,
    nn: NearestNeighbours,
    /// Per node: whether it was expanded, and its selections in a row that added no edge.
    expanded: Vec<bool>,
    fails: Vec<u32>,
    r_dir: Regions,
    store: Store,
    /// This iteration's Blossoms (one per node of a round): the proposals, propagated into reused
    /// candidates, and the node being merged.
    items: Vec<DirtItem>,
    cur: usize,
    /// Whether the fresh edges were checked on the threads (a round), not as they are added.
    prechecked: bool,
    /// Whether waiting edges are propagated again when taken (a system cheap to propagate).
    again: bool,
    retaken: tread_core::Trajectory,
    r_max: f64,
    /// The nodes greedy descent expands next, in order: one at a time, the child that improved on
    /// its parent's h; in a round, each such child of the round (at most a round's worth).
    next: std::collections::VecDeque<NodeId>,
    plans: Vec<Proposal>,
    near: Vec<(u32, f64)>,
    cands: Vec<u32>,
    /// The region radius and f of the node about to be added ([`DirtRun::region_of`]).
    adding: (f64, f64),
}

impl DirtItem {
    /// Takes a store slot for each of the Blossom's `len` edges, in order (each counted as a
    /// propagation): the edges that propagated go to `fresh`, best h last; the others are counted
    /// as refused and their slots freed again.
    fn take_slots(&mut self, store: &mut Store, run: &mut Run) {
        for (i, b) in self.blossom[..self.len].iter().enumerate() {
            let slot = store.take();
            run.propagations += 1;
            if b.ok {
                self.fresh.push((slot, i as u32));
            } else {
                run.refused(b.cand.refused.as_ref());
                store.release(slot);
            }
        }
        self.sort_fresh();
    }

    /// Orders the fresh edges best h last, so that they come off the end in order (ties: the
    /// lower slot first).
    fn sort_fresh(&mut self) {
        let blossom = &self.blossom;
        self.fresh
            .sort_by(|a, b| blossom[b.1 as usize].cand.h.total_cmp(&blossom[a.1 as usize].cand.h).then(b.0.cmp(&a.0)));
    }
}

impl DirtRun {
    fn new(params: DirtParams, problem: &Problem, nn: NearestNeighbours) -> Self {
        DirtRun {
            params,
            nn,
            expanded: vec![false],
            fails: vec![0],
            r_dir: Regions(vec![0.0]),
            store: Store::new(params.store_bytes()),
            items: vec![DirtItem::default()],
            cur: 0,
            prechecked: false,
            again: problem.system.cheap_to_propagate(),
            retaken: tread_core::Trajectory::default(),
            r_max: 0.0,
            next: std::collections::VecDeque::from([NodeId(0)]),
            plans: Vec::new(),
            near: Vec::new(),
            cands: Vec::new(),
            adding: (0.0, 0.0),
        }
    }

    /// How many plans `sel` is expanded with now, and whether it is its first expansion (then
    /// marked done): none while edges wait at it, `blossom` the first time, one after.
    fn blossom_of(&mut self, sel: NodeId) -> (usize, bool) {
        if self.store.has_waiting(sel) {
            return (0, false);
        }
        let first = !self.expanded[sel.index()];
        self.expanded[sel.index()] = true;
        (if first { self.params.blossom.max(1) } else { 1 }, first)
    }

    /// Unless edges wait at `sel`, proposes its Blossom (`blossom` edges on its first
    /// expansion, one after) and propagates the plans the expansion did not, into `fresh`, best
    /// h last.
    fn propose(&mut self, lp: &mut Loop<'_>, sel: NodeId) {
        self.cur = 0;
        self.items[0].fresh.clear();
        let (k, k_first) = self.blossom_of(sel);
        if k == 0 {
            return;
        }
        let (problem, workers) = (lp.problem, &lp.workers);
        let ctx = ExpansionContext { problem, pose: lp.tree.node(sel).pose, first_expansion: k_first, workers };
        lp.expansion.propose(&ctx, &lp.state, k, &mut lp.rng, &mut self.plans);
        let item = &mut self.items[0];
        if item.blossom.len() < self.plans.len() {
            item.blossom.resize_with(self.plans.len(), BlossomEdge::default);
        }
        let blossom_k = &mut item.blossom[..self.plans.len()];
        for (b, p) in blossom_k.iter_mut().zip(self.plans.iter_mut()) {
            std::mem::swap(&mut b.proposal, p);
        }
        // the plans an expansion did not propagate are propagated here, on the threads
        let state = &lp.state;
        workers.for_each(blossom_k, |prop, b| {
            b.ok = build_candidate(problem, prop, state, &mut b.proposal, &mut b.cand);
        });
        item.len = self.plans.len();
        item.take_slots(&mut self.store, &mut lp.run);
    }

    /// Adds the first edge that survives: the fresh Blossom first (checked here, only the edges
    /// about to be added), then the edges stored at earlier selections (checked when they were
    /// stored, or propagated again and checked now). An edge's slot is freed as it comes off its
    /// list, whatever becomes of it: its data is read before any slot is taken again.
    fn add_first_edge(&mut self, lp: &mut Loop<'_>, sel: NodeId) -> Option<NodeId> {
        let g_sel = lp.tree.node(sel).g;
        let best = lp.run.bound();
        loop {
            let (slot, fresh_i) = if let Some((slot, i)) = self.items[self.cur].fresh.pop() {
                (slot, Some(i as usize))
            } else if let Some(slot) = self.store.pop(sel) {
                (slot, None)
            } else {
                return None;
            };
            self.store.release(slot);
            let e = &self.store.slots[slot as usize];
            let view = match fresh_i {
                Some(i) => {
                    let c = &self.items[self.cur].blossom[i].cand;
                    EdgeView { cost: c.cost, h: c.h, h_bound: c.h_bound, end_pose: c.end_pose }
                }
                None if !e.valid => continue,
                None => EdgeView { cost: e.cost, h: e.h, h_bound: e.h_bound, end_pose: e.end_pose },
            };
            if g_sel + view.cost + view.h_bound > best || !self.still_valid(lp, slot, fresh_i) {
                continue;
            }
            let Some(r) = self.region_of(&lp.tree, sel, g_sel, &view) else { continue };
            self.adding = (r, g_sel + view.cost + view.h);
            let id = self.add(&mut lp.tree, sel, slot, fresh_i, lp.problem);
            lp.added(self, id);
            return Some(id);
        }
    }

    /// Whether an edge about to be added is valid: a fresh one checked now, a waiting one
    /// propagated again and checked (the same propagation as when it was stored, bit for bit:
    /// its plan is already cut at the goal; cost and heuristics are kept) or checked when stored.
    fn still_valid(&mut self, lp: &mut Loop<'_>, slot: u32, fresh_i: Option<usize>) -> bool {
        let problem = lp.problem;
        match fresh_i {
            Some(i) => {
                let b = &self.items[self.cur].blossom[i];
                let valid = if self.prechecked { b.valid } else { b.cand.is_valid(problem) };
                if !valid {
                    lp.run.rejected();
                }
                valid
            }
            None => {
                let e = &self.store.slots[slot as usize];
                !e.again
                    || (lp.propagator.propagate(&lp.state, &e.plan, &mut self.retaken).is_ok()
                        && problem.validity.first_invalid(&*problem.system, &self.retaken).is_none())
            }
        }
    }

    /// The new node's region radius: its distance to the parent, shrunk to the distance of every
    /// node near its end with a lower f; `None` when (with `prune`) one of those covers the end
    /// with its region. Leaves the nodes near the end in `near`.
    fn region_of(&mut self, tree: &Tree, sel: NodeId, g_sel: f64, view: &EdgeView) -> Option<f64> {
        let end = [view.end_pose.x, view.end_pose.y];
        let f_new = g_sel + view.cost + view.h;
        let mut r = view.end_pose.distance(&tree.node(sel).pose);
        self.nn.within(end, r.max(self.r_max), &mut self.near);
        let mut dominated = false;
        for &(n, d) in self.near.iter() {
            let n = NodeId(n);
            if f_of(tree, n) < f_new {
                r = r.min(d);
                dominated |= d <= self.r_dir.of(n);
            }
        }
        (!(self.params.prune && dominated)).then_some(r)
    }

    /// Adds the node of the edge in `slot` (fresh: the Blossom's candidate `fresh_i`).
    fn add(&self, tree: &mut Tree, sel: NodeId, slot: u32, fresh_i: Option<usize>, problem: &Problem) -> NodeId {
        let sys = &*problem.system;
        let e = &self.store.slots[slot as usize];
        match fresh_i {
            Some(i) => tree.add_candidate(sel, &self.items[self.cur].blossom[i].cand, sys),
            None if e.again => {
                let end = self.retaken.last().expect("a propagation records its start");
                let poses = self.retaken.states().map(|s| sys.pose(s));
                tree.add(sel, end, e.end_pose, &e.plan, poses, e.cost, e.h, e.h_bound, e.in_goal)
            }
            None => {
                let poses = e.poses.iter().map(|p| Pose2::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])));
                tree.add(sel, &e.end_state, e.end_pose, &e.plan, poses, e.cost, e.h, e.h_bound, e.in_goal)
            }
        }
    }

    /// What is left of the fresh Blossom waits for the node's next selections, without its
    /// trajectory: a simulator's edge is checked now and keeps its end state and poses, an edge
    /// propagated again is checked then (an invalid edge keeps only its slot, and is dropped
    /// when it comes up). (`fresh` holds the best h last, and each goes first on the list.)
    fn store_the_rest(&mut self, tree: &Tree, sel: NodeId, problem: &Problem) {
        let g_sel = tree.node(sel).g;
        let item = &self.items[self.cur];
        for &(slot, i) in &item.fresh {
            let b = &item.blossom[i as usize];
            let c = &b.cand;
            let e = &mut self.store.slots[slot as usize];
            e.valid = self.again || if self.prechecked { b.valid } else { c.is_valid(problem) };
            if e.valid {
                e.keep(c, &*problem.system, self.again);
            }
            // an invalid edge goes first when the store is full
            let f = if e.valid { g_sel + c.cost + c.h } else { f64::INFINITY };
            self.store.wait(sel, slot, f);
        }
    }
}

impl DirtRun {
    /// A round's Blossoms: each node's plans proposed at once, then propagated (where the
    /// expansion did not) and checked on the threads, a node's whole Blossom on one; the slots
    /// are taken in the round's order.
    fn prepare(&mut self, lp: &mut Loop<'_>) {
        let n = lp.sels.len();
        lp.fill_round(|_, sel| self.blossom_of(sel));
        lp.propose_round();
        if self.items.len() < n {
            self.items.resize_with(n, DirtItem::default);
        }
        for (item, r) in self.items.iter_mut().zip(&mut lp.round[..n]) {
            item.fresh.clear();
            item.len = if r.k > 0 { r.out.len() } else { 0 };
            if item.blossom.len() < item.len {
                item.blossom.resize_with(item.len, BlossomEdge::default);
            }
            for (b, p) in item.blossom.iter_mut().zip(r.out.iter_mut()).take(item.len) {
                std::mem::swap(&mut b.proposal, p);
            }
            std::mem::swap(&mut item.state, &mut r.state);
        }
        let problem = lp.problem;
        lp.workers.for_each_coarse(&mut self.items[..n], |_, prop, item| {
            for b in &mut item.blossom[..item.len] {
                b.ok = build_candidate(problem, prop, &item.state, &mut b.proposal, &mut b.cand);
                b.valid = b.ok && b.cand.is_valid(problem);
            }
        });
        for item in &mut self.items[..n] {
            item.take_slots(&mut self.store, &mut lp.run);
        }
    }
}

impl Steps for DirtRun {
    fn round(&self) -> usize {
        self.params.round
    }

    fn round_start(&self) -> u64 {
        self.params.round_start
    }

    fn prepare_round(&mut self, lp: &mut Loop<'_>) {
        self.prepare(lp);
    }

    /// Node `i` of the round: as one node's iteration, with its Blossom already propagated and
    /// checked.
    fn merge(&mut self, lp: &mut Loop<'_>, i: usize, sel: NodeId) -> Option<NodeId> {
        (self.cur, self.prechecked) = (i, true);
        lp.state.clear();
        lp.state.extend_from_slice(&self.items[i].state);
        let added = self.add_first_edge(lp, sel);
        self.store_the_rest(&lp.tree, sel, lp.problem);
        (self.cur, self.prechecked) = (0, false);
        added
    }

    /// Greedy descent's next, else a sample's.
    fn select(&mut self, lp: &mut Loop<'_>) -> Option<NodeId> {
        Some(match self.next.pop_front() {
            Some(n) => n,
            None => select(
                lp.problem,
                &lp.tree,
                &self.r_dir,
                &self.nn,
                self.r_max,
                &mut lp.rng,
                &mut self.near,
                &mut self.cands,
            ),
        })
    }

    /// The Blossom (or the edges waiting at `sel`): the first that survives is added, the rest
    /// wait.
    fn expand(&mut self, lp: &mut Loop<'_>, sel: NodeId) -> Option<NodeId> {
        self.propose(lp, sel);
        let added = self.add_first_edge(lp, sel);
        self.store_the_rest(&lp.tree, sel, lp.problem);
        added
    }

    /// The new node's region (and the regions it shrinks: the nodes near its end, in `near`,
    /// with a higher f).
    fn on_added(&mut self, tree: &mut Tree, id: NodeId) {
        let (r, f_new) = self.adding;
        self.r_dir.0.push(r);
        self.r_max = self.r_max.max(r);
        for &(n, d) in self.near.iter() {
            let n = NodeId(n);
            if f_new < f_of(tree, n) && d < self.r_dir.of(n) {
                self.r_dir.0[n.index()] = d;
            }
        }
        let p = tree.node(id).pose;
        self.nn.insert([p.x, p.y], id.0);
        self.expanded.push(false);
        self.fails.push(0);
        self.store.add_node();
    }

    /// `sel`'s failure count (a dead end gives up its region); the new node, if it improves on
    /// `sel`'s h, is expanded next.
    fn after(&mut self, tree: &Tree, sel: NodeId, added: Option<NodeId>) {
        // (no edge added means none waits either: the loop above took them all)
        let failed = &mut self.fails[sel.index()];
        *failed = if added.is_some() { 0 } else { failed.saturating_add(1) };
        if *failed == self.params.give_up_after && *failed > 0 {
            self.r_dir.0[sel.index()] = 0.0;
        }
        // in a round, every node whose child improved goes on descending in the next (one node at
        // a time, `next` is always empty here)
        if let Some(id) = added {
            if self.next.len() < self.params.round && tree.node(id).h < tree.node(sel).h && !tree.node(id).in_goal {
                self.next.push_back(id);
            }
        }
    }

    fn on_reclaimed(&mut self, tree: &Tree, remap: &Remap) {
        remap.retain(&mut self.expanded);
        remap.retain(&mut self.fails);
        remap.retain(&mut self.r_dir.0);
        self.store.renumber(remap);
        let next = std::mem::take(&mut self.next);
        self.next = next.into_iter().filter_map(|n| remap.get(n)).collect();
        self.nn.rebuild(tree, |_| true, None);
    }

    /// The index, the per-node data and the store.
    fn held_bytes(&self) -> usize {
        self.nn.used_bytes() + self.r_dir.0.len() * 8 + self.fails.len() * 4 + self.expanded.len() + self.store.held()
    }
}

impl<E: Expansion> Planner for Dirt<E> {
    fn name(&self) -> &str {
        "dirt"
    }

    fn solve(&mut self, problem: &Problem, stop: &StopCondition, seed: u64, observer: &mut dyn Observer) -> Outcome {
        let params = self.params;
        search(problem, stop, seed, self.threads, &mut self.expansion, observer, |nn, _| {
            DirtRun::new(params, problem, nn)
        })
    }
}

#[allow(clippy::too_many_arguments, reason = "the selection's inputs and its two reused buffers")]
fn select(
    problem: &Problem,
    tree: &Tree,
    r_dir: &Regions,
    nn: &NearestNeighbours,
    r_max: f64,
    rng: &mut ChaCha8Rng,
    near: &mut Vec<(u32, f64)>,
    cands: &mut Vec<u32>,
) -> NodeId {
    let s = sample_point(problem, rng);
    nn.within(s, r_max, near);
    cands.clear();
    cands.extend(near.iter().filter(|(n, d)| *d <= r_dir.of(NodeId(*n))).map(|(n, _)| *n));
    if cands.is_empty() {
        let (c, _) = nn.nearest(s).expect("the root is indexed");
        let cp: Pose2 = tree.node(NodeId(c)).pose;
        nn.within([cp.x, cp.y], r_max, near);
        cands.extend(near.iter().filter(|(n, d)| *n == c || *d <= r_dir.of(NodeId(*n))).map(|(n, _)| *n));
        if cands.is_empty() {
            cands.push(c);
        }
    }
    NodeId(cands[rng.random_range(0..cands.len())])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fills `slot` with a plan of `segments` one-step segments.
    fn fill(store: &mut Store, slot: u32, segments: usize) {
        let e = &mut store.slots[slot as usize];
        e.valid = true;
        e.plan = Plan::new(2);
        for _ in 0..segments {
            e.plan.push(&[0.5, -0.5], 1);
        }
    }

    fn list(store: &Store, node: u32) -> Vec<u32> {
        let mut out = Vec::new();
        let mut at = store.head[node as usize];
        while at != NONE {
            out.push(at);
            at = store.slots[at as usize].next;
        }
        out
    }

    #[test]
    fn the_store_drops_the_waiting_edges_of_highest_f_and_keeps_its_lists_whole() {
        // five nodes, four waiting edges each, f = 10 node + k; the budget holds about ten
        let one = {
            let mut s = Store::new(usize::MAX);
            let slot = s.take();
            fill(&mut s, slot, 8);
            s.slots[0].held_bytes()
        };
        let mut store = Store::new(10 * one + one / 2);
        store.head = vec![NONE; 5];
        let mut f_of = std::collections::HashMap::new();
        for node in 0..5u32 {
            for k in 0..4u32 {
                let slot = store.take();
                fill(&mut store, slot, 8);
                let f = f64::from(10 * ((node * 3) % 5) + k);
                f_of.insert(slot, (node, f));
                store.wait(NodeId(node), slot, f);
                assert!(store.bytes <= store.budget, "over budget: {} > {}", store.bytes, store.budget);
            }
        }
        // what waits: each list well formed, its slots waiting at that node, and exactly the ten
        // edges of lowest f
        let mut waiting: Vec<(f64, u32)> = Vec::new();
        for node in 0..5u32 {
            for slot in list(&store, node) {
                assert_eq!(store.slots[slot as usize].node, node);
                assert_eq!(f_of[&slot].0, node);
                waiting.push((f_of[&slot].1, slot));
            }
        }
        assert_eq!(waiting.len(), 10);
        assert_eq!(store.waiting, 10);
        let mut all: Vec<f64> = f_of.values().map(|v| v.1).collect();
        all.sort_by(f64::total_cmp);
        let mut kept: Vec<f64> = waiting.iter().map(|w| w.0).collect();
        kept.sort_by(f64::total_cmp);
        assert_eq!(kept, all[..10]);
        // the last put on a node's list comes off first, and popping empties the count
        for node in 0..5u32 {
            let before = list(&store, node);
            let mut popped = Vec::new();
            while let Some(slot) = store.pop(NodeId(node)) {
                popped.push(slot);
                store.release(slot);
            }
            assert_eq!(popped, before);
        }
        assert_eq!((store.waiting, store.bytes), (0, 0));
    }

    #[test]
    fn a_store_of_no_bytes_keeps_no_edge_waiting() {
        let mut store = Store::new(0);
        for _ in 0..3 {
            let slot = store.take();
            fill(&mut store, slot, 4);
            store.wait(NodeId(0), slot, 1.0);
            assert!(!store.has_waiting(NodeId(0)));
        }
        // freed slots are reused
        assert_eq!(store.slots.len(), 1);
        assert!(store.evict.len() <= 64);
    }
}
