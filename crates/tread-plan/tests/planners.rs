//! The planners on open fields, corridors and the shared Boston map, with independent replay.

use std::sync::Arc;

use tread_core::{Footprint, Pose2, Validity};
use tread_plan::{
    Dirt, DirtParams, GoalRegion, Outcome, Planner, Portfolio, Problem, RandomExpansion, Rrt, RrtParams, Sst,
    SstParams, StopCondition,
};
use tread_systems::{builtin, Robot};
use tread_world::{CollisionChecker, OccupancyGrid};

fn robot(name: &str) -> Robot {
    builtin::robot(name).unwrap().unwrap()
}

/// A 20 m x 12 m field (0.25 m cells), optionally with a wall leaving a 2.5 m corridor gap.
fn world(fp: &Footprint, wall: bool) -> (Arc<CollisionChecker>, [f64; 4]) {
    let mut g = OccupancyGrid::free(80, 48, 0.25);
    if wall {
        for iy in 0..48 {
            // wall at x = 10 m except a gap for y in [8, 10.5) m
            if !(32..42).contains(&iy) {
                g.set_blocked(40, iy, true);
                g.set_blocked(41, iy, true);
            }
        }
    }
    (Arc::new(CollisionChecker::new(g, fp)), [0.0, 0.0, 20.0, 12.0])
}

fn problem(r: &Robot, wall: bool) -> Problem {
    let (c, ws) = world(r.system.footprint(), wall);
    let validity: Arc<dyn Validity> = c;
    Problem::new(r.system.clone(), validity, Pose2::new(2.0, 3.0, 0.0), GoalRegion::new(17.0, 3.0, r.goal_radius_m), ws)
}

fn planners(r: &Robot) -> Vec<Box<dyn Planner>> {
    vec![
        Box::new(Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps))),
        Box::new(Rrt::new(RrtParams::default(), RandomExpansion::new(r.hold_steps))),
        Box::new(Sst::new(SstParams::default(), RandomExpansion::new(r.hold_steps))),
    ]
}

fn check(out: &Outcome, p: &Problem, what: &str) -> f64 {
    let s = out.solution.as_ref().unwrap_or_else(|| panic!("{what}: no solution in {} iterations", out.iterations));
    s.validate(p).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(s.cost >= p.lower_bound_secs() - 1e-9, "{what}: cost {} below the bound {}", s.cost, p.lower_bound_secs());
    s.cost
}

#[test]
fn all_planners_solve_open_fields_and_corridors_for_both_drives() {
    for name in ["first-order", "second-order"] {
        let r = robot(name);
        for wall in [false, true] {
            let p = problem(&r, wall);
            for mut planner in planners(&r) {
                let budget = if name == "second-order" { 30_000 } else { 15_000 };
                let out = planner.solve(&p, &StopCondition::iterations(budget).or_first_solution(), 1, &mut ());
                let cost = check(&out, &p, &format!("{} {name} wall={wall}", planner.name()));
                eprintln!(
                    "{} {name} wall={wall}: cost {cost:.1} s (bound {:.1}) after {} iterations, {} nodes",
                    planner.name(),
                    p.lower_bound_secs(),
                    out.iterations,
                    out.tree.len()
                );
            }
        }
    }
}

#[test]
fn dirt_cost_never_rises_and_improves_with_budget() {
    let r = robot("first-order");
    let p = problem(&r, true);
    let (mut short, mut long) = (0.0, 0.0);
    let seeds = 8;
    for seed in 0..seeds {
        let mut dirt = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
        let out = dirt.solve(&p, &StopCondition::iterations(12_000), seed, &mut ());
        let costs: Vec<f64> = out.trace.iter().map(|t| t.best_cost).collect();
        assert!(costs.windows(2).all(|w| w[1] <= w[0]), "seed {seed}: best cost rose: {costs:?}");
        check(&out, &p, "dirt");
        // the best cost at a quarter of the budget, from the same run's trace
        let at =
            |it: u64| out.trace.iter().filter(|t| t.iteration <= it).map(|t| t.best_cost).fold(f64::INFINITY, f64::min);
        let quarter = at(3_000);
        short += if quarter.is_finite() { quarter } else { 2.0 * out.solution.as_ref().unwrap().cost };
        long += out.solution.as_ref().unwrap().cost;
    }
    eprintln!("mean best cost: {:.2} s at 3k iterations, {:.2} s at 12k", short / seeds as f64, long / seeds as f64);
    assert!(long < short, "more budget must help on average: {long} vs {short}");
}

#[test]
fn the_same_seed_gives_the_same_tree_bit_for_bit() {
    for name in ["first-order", "segway"] {
        let r = robot(name);
        let p = problem(&r, true);
        let iters = if name == "segway" { 300 } else { 3000 };
        for make in 0..3 {
            let run = |seed| planners(&r).swap_remove(make).solve(&p, &StopCondition::iterations(iters), seed, &mut ());
            let (a, b, c) = (run(5), run(5), run(6));
            assert_eq!(a.tree.len(), b.tree.len());
            for ((ia, na), (_, nb)) in a.tree.nodes().zip(b.tree.nodes()) {
                assert_eq!(na.parent, nb.parent);
                assert!(a.tree.state(ia).iter().zip(b.tree.state(ia)).all(|(x, y)| x.to_bits() == y.to_bits()));
                assert_eq!(na.g.to_bits(), nb.g.to_bits());
            }
            let differs = a.tree.len() != c.tree.len()
                || a.tree.nodes().zip(c.tree.nodes()).any(|((_, x), (_, y))| x.pose != y.pose);
            assert!(differs, "{name}: another seed should give another tree");
        }
    }
}

#[test]
fn a_corrupted_solution_is_caught_by_the_replay() {
    let r = robot("first-order");
    let p = problem(&r, false);
    let mut dirt = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
    let out = dirt.solve(&p, &StopCondition::iterations(20_000).or_first_solution(), 3, &mut ());
    let good = out.solution.unwrap();
    good.validate(&p).unwrap();
    // a control nudged in one segment
    let mut bad = good.clone();
    let mut plan = tread_core::Plan::new(2);
    for (i, s) in good.plan.segments().enumerate() {
        let mut u = s.control.to_vec();
        if i == good.plan.len() / 2 {
            u[0] = (u[0] - 0.05).max(-0.7);
        }
        plan.push(&u, s.steps);
    }
    bad.plan = plan;
    assert!(bad.validate(&p).is_err());
    // a cost that does not match
    let mut bad = good.clone();
    bad.cost *= 0.9;
    assert!(matches!(bad.validate(&p), Err(tread_plan::ValidationError::Cost { .. })));
    // a plan cut short ends outside the goal
    let mut bad = good.clone();
    bad.plan.truncate_steps(bad.plan.total_steps() / 2);
    assert!(bad.validate(&p).is_err());
}

#[test]
fn dirt_solves_nine_of_ten_problems_on_the_shared_boston_map() {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps/Boston_0_256.map");
    let Ok(grid) = tread_world::movingai::load_map(&path, 1.0) else {
        eprintln!("note: {} absent; skipping the Boston test", path.display());
        return;
    };
    let r = robot("first-order");
    let checker = Arc::new(CollisionChecker::new(grid, r.system.footprint()));
    let set = tread_world::ProblemSet::generate(&checker, "Boston_0_256", 10, 100.0, 0.6, 1).unwrap();
    let budget = 200_000;
    let mut solved = 0;
    for (i, q) in set.problems.iter().enumerate() {
        let goal = GoalRegion::new(q.goal.x, q.goal.y, r.goal_radius_m);
        let mut p = Problem::new(r.system.clone(), checker.clone(), q.start, goal, [0.0, 0.0, 256.0, 256.0]);
        let field = tread_world::MedialAxisField::with_clearance(
            checker.grid(),
            checker.clearance(),
            (goal.x, goal.y),
            tread_world::MedialAxisParams::default(),
        )
        .unwrap();
        p.heuristic = Arc::new(tread_world::MedialAxisCostToGo { field: Arc::new(field), v_max_mps: 0.7 });
        let mut dirt = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
        let out = dirt.solve(&p, &StopCondition::iterations(budget).or_first_solution(), i as u64, &mut ());
        if let Some(s) = &out.solution {
            s.validate(&p).unwrap();
            solved += 1;
        }
        eprintln!(
            "problem {i}: {} after {} iterations",
            out.solution.as_ref().map_or("unsolved".into(), |s| format!("cost {:.0} s", s.cost)),
            out.iterations
        );
    }
    assert!(solved >= 9, "DIRT+Random solved {solved} of 10 within {budget} iterations");
}

/// Random controls that note, per node pose, how often DIRT offered the informed (first) slot.
struct Counting {
    inner: RandomExpansion,
    first_offers: std::collections::HashMap<[u64; 3], (u32, u32)>,
}

impl tread_plan::Expansion for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn propose(
        &mut self,
        ctx: &tread_plan::ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut rand_chacha::ChaCha8Rng,
        out: &mut Vec<tread_plan::Proposal>,
    ) {
        let key = [ctx.pose.x.to_bits(), ctx.pose.y.to_bits(), ctx.pose.theta.to_bits()];
        let e = self.first_offers.entry(key).or_default();
        e.0 += u32::from(ctx.first_expansion);
        e.1 += 1;
        self.inner.propose(ctx, state, k, rng, out);
    }
}

#[test]
fn dirt_offers_the_informed_plan_only_on_a_nodes_first_expansion() {
    // a deterministic controller toward the informed goal would otherwise repeat one edge on
    // every re-expansion of a node (the Segway's RLC stalled in the pillar room that way)
    let r = robot("first-order");
    let p = problem(&r, true);
    let exp = Counting { inner: RandomExpansion::new(r.hold_steps), first_offers: Default::default() };
    let mut dirt = Dirt::new(DirtParams { blossom: 3, ..DirtParams::default() }, exp);
    dirt.solve(&p, &StopCondition::iterations(3000), 5, &mut ());
    let offers = &dirt.expansion().first_offers;
    assert!(offers.len() > 100);
    assert!(offers.values().all(|&(first, _)| first == 1), "a node got the informed slot more than once");
    assert!(offers.values().any(|&(_, all)| all > 1), "no node was expanded twice: the test shows nothing");
}

/// One observer call: its kind (0 node added, 1 solution improved), the node, the iteration
/// (mixed with the cost's bits for improvements), the edge's poses (bits) or the solution path.
type Call = (u8, u32, u64, Vec<[u32; 3]>, Vec<u32>);

/// Every observer call, with what the tree showed of it then: a node's edge poses, and the
/// solution path's nodes.
#[derive(Default, PartialEq, Debug)]
struct Calls(Vec<Call>);

impl tread_plan::Observer for Calls {
    fn node_added(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, iteration: u64) {
        let poses = tree.edge_poses(node).iter().map(|p| p.map(f32::to_bits)).collect();
        self.0.push((0, node.0, iteration, poses, Vec::new()));
    }
    fn solution_improved(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, cost: f64, iteration: u64) {
        let path = tree.path_to(node).iter().map(|n| n.0).collect();
        self.0.push((1, node.0, iteration ^ cost.to_bits(), Vec::new(), path));
    }
}

#[test]
fn an_event_log_replays_what_an_observer_saw_during_the_run() {
    struct Both<'a>(&'a mut Calls, &'a mut tread_plan::EventLog);
    impl tread_plan::Observer for Both<'_> {
        fn node_added(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, it: u64) {
            self.0.node_added(tree, node, it);
            self.1.node_added(tree, node, it);
        }
        fn solution_improved(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, cost: f64, it: u64) {
            self.0.solution_improved(tree, node, cost, it);
            self.1.solution_improved(tree, node, cost, it);
        }
    }
    let r = robot("first-order");
    let p = problem(&r, true);
    for make in 0..3 {
        let (mut live, mut log) = (Calls::default(), tread_plan::EventLog::default());
        let out = planners(&r).swap_remove(make).solve(
            &p,
            &StopCondition::iterations(4000),
            3,
            &mut Both(&mut live, &mut log),
        );
        assert!(out.solution.is_some(), "planner {make} should solve the corridor");
        let improvements = live.0.iter().filter(|c| c.0 == 1).count();
        assert!(improvements >= 1 && live.0.len() > 100);
        let mut replayed = Calls::default();
        log.replay(&out.tree, &mut replayed);
        assert_eq!(live, replayed, "planner {make}");
        // an event log alone does not read edge poses during the run, so the first-order drive's
        // tree propagates them when they are read: the same poses, bit for bit
        assert!(out.tree.keeps_edge_poses());
        let mut alone = tread_plan::EventLog::default();
        let out = planners(&r).swap_remove(make).solve(&p, &StopCondition::iterations(4000), 3, &mut alone);
        assert!(!out.tree.keeps_edge_poses(), "planner {make}");
        let mut replayed = Calls::default();
        alone.replay(&out.tree, &mut replayed);
        assert_eq!(live, replayed, "planner {make}, poses on demand");
    }
}

/// A system as another, but saying the opposite of whether it is cheap to propagate: DIRT then
/// stores its waiting Blossom edges the other way.
struct Flipped(Arc<dyn tread_core::System>);

impl tread_core::System for Flipped {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn state_dim(&self) -> usize {
        self.0.state_dim()
    }
    fn state_names(&self) -> Vec<String> {
        self.0.state_names()
    }
    fn control_bounds(&self) -> &tread_core::Bounds {
        self.0.control_bounds()
    }
    fn step_secs(&self) -> f64 {
        self.0.step_secs()
    }
    fn pose(&self, state: &[f64]) -> Pose2 {
        self.0.pose(state)
    }
    fn footprint(&self) -> &Footprint {
        self.0.footprint()
    }
    fn pose_between(&self, a: &[f64], b: &[f64], t: f64) -> Pose2 {
        self.0.pose_between(a, b, t)
    }
    fn motion_rates(&self, a: &[f64], b: &[f64]) -> tread_core::MotionRates {
        self.0.motion_rates(a, b)
    }
    fn max_speed_mps(&self) -> f64 {
        self.0.max_speed_mps()
    }
    fn min_secs_to_travel(&self, state: &[f64], metres: f64) -> f64 {
        self.0.min_secs_to_travel(state, metres)
    }
    fn cheap_to_propagate(&self) -> bool {
        !self.0.cheap_to_propagate()
    }
    fn rest_state(&self, pose: Pose2, out: &mut [f64]) {
        self.0.rest_state(pose, out)
    }
    fn propagator(&self) -> Box<dyn tread_core::Propagator> {
        self.0.propagator()
    }
}

#[test]
fn dirt_stores_waiting_edges_either_way_with_the_same_tree() {
    for name in ["first-order", "second-order"] {
        let r = robot(name);
        let p = problem(&r, true);
        let mut q = p.clone();
        q.system = Arc::new(Flipped(r.system.clone()));
        assert_ne!(p.system.cheap_to_propagate(), q.system.cheap_to_propagate());
        // (an unbounded store: the two ways hold different bytes per edge, so a budget would fill
        // at different points)
        let params = DirtParams { store_mib: 1e12, ..DirtParams::default() };
        let run = |p: &Problem| {
            Dirt::new(params, RandomExpansion::new(r.hold_steps)).solve(p, &StopCondition::iterations(4000), 7, &mut ())
        };
        let (a, b) = (run(&p), run(&q));
        assert!(a.tree.len() > 500, "{name}: {} nodes", a.tree.len());
        // and the poses: propagated on demand from the plans, or recorded along the way
        assert!(!a.tree.keeps_edge_poses() && b.tree.keeps_edge_poses(), "{name}");
        assert_eq!(a.tree.len(), b.tree.len(), "{name}");
        assert_eq!(a.propagations, b.propagations, "{name}");
        for ((ia, na), (ib, nb)) in a.tree.nodes().zip(b.tree.nodes()) {
            assert_eq!(na.parent, nb.parent, "{name}");
            assert!(a.tree.state(ia).iter().zip(b.tree.state(ib)).all(|(x, y)| x.to_bits() == y.to_bits()));
            assert_eq!(a.tree.edge_poses(ia), b.tree.edge_poses(ib), "{name}");
            assert_eq!(na.g.to_bits(), nb.g.to_bits(), "{name}");
        }
    }
}

#[test]
fn a_full_store_drops_waiting_edges_and_dirt_still_solves_deterministically() {
    // 64 KiB hold about a hundred waiting first-order edges: the run fills it many times over
    for name in ["first-order", "second-order"] {
        let r = robot(name);
        let p = problem(&r, true);
        let run = |store_mib: f64| {
            Dirt::new(DirtParams { store_mib, ..DirtParams::default() }, RandomExpansion::new(r.hold_steps)).solve(
                &p,
                &StopCondition::iterations(6000),
                11,
                &mut (),
            )
        };
        let (small, again, unbounded) = (run(1.0 / 16.0), run(1.0 / 16.0), run(1e12));
        check(&small, &p, name);
        check(&unbounded, &p, name);
        assert_eq!(small.tree.len(), again.tree.len(), "{name}");
        assert!(small
            .tree
            .nodes()
            .zip(again.tree.nodes())
            .all(|((ia, _), (ib, _))| small.tree.state(ia) == again.tree.state(ib)));
        // the budget was reached: dropped edges make later selections propagate anew
        assert_ne!(small.propagations, unbounded.propagations, "{name}: the store never filled");
    }
}

/// Random controls, except at the start and at one dead end. The root's first Blossom leads
/// with a straight run at full speed toward the goal that stops 1 m before the wall, so its end
/// is the node nearest the goal and its region (its distance to the root) covers the root. Every
/// plan from that node runs on into the wall. The expansion counts how often DIRT asked it for
/// plans at the dead end.
struct DeadEnd {
    inner: RandomExpansion,
    start: Pose2,
    asked_at_dead_end: u32,
}

impl DeadEnd {
    /// Full speed straight ahead for `metres`.
    fn straight(ctx: &tread_plan::ExpansionContext<'_>, metres: f64, p: &mut tread_plan::Proposal) {
        let sys = &ctx.problem.system;
        let v = sys.control_bounds().hi().to_vec();
        p.clear(v.len());
        let steps = (metres / (v[0] * sys.step_secs())).round() as u32;
        p.plan.push(&v, steps);
    }
}

impl tread_plan::Expansion for DeadEnd {
    fn name(&self) -> &str {
        "dead-end"
    }
    fn propose(
        &mut self,
        ctx: &tread_plan::ExpansionContext<'_>,
        state: &[f64],
        k: usize,
        rng: &mut rand_chacha::ChaCha8Rng,
        out: &mut Vec<tread_plan::Proposal>,
    ) {
        self.inner.propose(ctx, state, k, rng, out);
        // a straight run along y = 3 keeps y and θ exactly
        let on_the_line = ctx.pose.y == self.start.y && ctx.pose.theta == self.start.theta;
        if on_the_line && ctx.pose.x > self.start.x + 1.0 {
            self.asked_at_dead_end += 1;
            for p in out.iter_mut() {
                DeadEnd::straight(ctx, 2.0, p);
            }
        } else if on_the_line && ctx.pose.x == self.start.x && ctx.first_expansion {
            DeadEnd::straight(ctx, 7.0, &mut out[0]);
        }
    }
}

#[test]
fn a_dead_end_nearest_the_goal_gives_up_its_region_and_stops_starving_the_tree() {
    // the dead end dominates a disc reaching back to the root; keeping it, most selections land
    // on it and fail (the Segway's pillar room kept a first loop that way)
    let r = robot("first-order");
    let p = problem(&r, true);
    let start_pose = r.system.pose(&p.start);
    let (mut nodes_kept, mut nodes_given) = (0usize, 0usize);
    for seed in 1..=5 {
        let run = |give_up_after: u32| {
            let exp = DeadEnd { inner: RandomExpansion::new(r.hold_steps), start: start_pose, asked_at_dead_end: 0 };
            let mut dirt = Dirt::new(DirtParams { blossom: 1, give_up_after, ..DirtParams::default() }, exp);
            let out = dirt.solve(&p, &StopCondition::iterations(400), seed, &mut ());
            let t = &out.tree;
            let dead_end = (1..t.len() as u32)
                .map(tread_plan::NodeId)
                .find(|&n| t.node(n).pose.y == 3.0 && t.node(n).pose.x > 8.9)
                .expect("the straight run is the root's first edge");
            assert_eq!(t.node(dead_end).parent, Some(tread_plan::NodeId(0)));
            assert_eq!(t.node(dead_end).children, 0, "seed {seed}: a plan into the wall was added");
            (t.len(), dirt.expansion().asked_at_dead_end)
        };
        let (kept, asked_kept) = run(0);
        let (given, asked_given) = run(DirtParams::default().give_up_after);
        // (measured: asked 225-248 times keeping its region, 90-159 giving it up; the dead end
        // is still chosen as the node nearest a sample)
        assert!(
            3 * asked_given <= 2 * asked_kept,
            "seed {seed}: the dead end was asked {asked_given} times giving up its region, {asked_kept} keeping it"
        );
        nodes_kept += kept;
        nodes_given += given;
    }
    // (measured: 1 366 nodes against 779)
    assert!(
        10 * nodes_given >= 14 * nodes_kept,
        "5 seeds of 400 iterations grew {nodes_given} nodes, {nodes_kept} when the dead end kept its region"
    );
}

/// The speed (m per planner step) over the last step of `traj`.
fn step_speed(r: &Robot, traj: &tread_core::Trajectory) -> f64 {
    let n = traj.len();
    let (a, z) = (r.system.pose(traj.state(n - 2)), r.system.pose(traj.state(n - 1)));
    (z.x - a.x).hypot(z.y - a.y)
}

#[test]
fn stopping_steps_is_the_time_a_robot_takes_to_come_to_rest_from_speed() {
    use tread_core::{Plan, Trajectory};
    use tread_plan::kit::stopping_steps;
    for name in ["first-order", "second-order", "segway"] {
        let r = robot(name);
        let sys = &*r.system;
        let run_up = r.hold_steps.1;
        let k = stopping_steps(sys, run_up);
        // independent truth: drive at the upper bounds, then hold still for k steps, one at a time
        let b = sys.control_bounds();
        let mut s = vec![0.0; sys.state_dim()];
        sys.rest_state(Pose2::default(), &mut s);
        let mut p = sys.propagator();
        let (mut plan, mut t) = (Plan::new(b.dim()), Trajectory::default());
        // the upper bounds until a velocity bound stops them (the second order's accelerations)
        let mut top = 0.0;
        for _ in 0..run_up {
            plan.clear();
            plan.push(b.hi(), 1);
            if p.propagate(&s, &plan, &mut t).is_err() {
                break;
            }
            top = step_speed(&r, &t);
            s = t.last().unwrap().to_vec();
        }
        let still: Vec<f64> = (0..b.dim()).map(|i| 0.0f64.clamp(b.lo()[i], b.hi()[i])).collect();
        let mut speeds = vec![top];
        let mut state = s.clone();
        for _ in 0..run_up {
            plan.clear();
            plan.push(&still, 1);
            p.propagate(&state, &plan, &mut t).unwrap();
            speeds.push(step_speed(&r, &t));
            state = t.last().unwrap().to_vec();
        }
        assert!(top > 0.0, "{name} moves");
        if name == "second-order" {
            // its control nearest zero is no acceleration: it coasts, and no stopping time is known
            assert!(speeds.iter().all(|&v| (v - top).abs() < 0.05 * top), "{name} coasts: {speeds:?}");
            assert_eq!(k, 0, "{name}");
            continue;
        }
        assert!(speeds[k as usize] <= 0.1 * top, "{name}: after {k} steps still at {} of {top}", speeds[k as usize]);
        if k > 1 {
            assert!(speeds[k as usize - 2] > 0.02 * top, "{name}: at rest before {k} steps");
        }
    }
}

#[test]
fn every_planner_stops_at_its_memory_budget_with_its_best_solution() {
    use tread_plan::StopReason;
    // the first-order drive solves the open field well inside 1 MiB; the Segway's nodes hold a
    // MuJoCo snapshot and the poses along their edges, so 256 KiB is a few dozen of them, on top
    // of what its two propagators' mjData hold (the planner's and the workers')
    for (name, tree_bound, solves) in [("first-order", 1usize << 20, true), ("segway", 256 << 10, false)] {
        let r = robot(name);
        let fixed = 2 * r.system.propagator_bytes();
        assert_eq!(fixed > 0, name == "segway", "{name}: {fixed} bytes of propagators");
        let bound = tree_bound + fixed;
        let p = problem(&r, false);
        for mut planner in planners(&r) {
            let what = format!("{} {name}", planner.name());
            // without reclaiming: SST, which prunes as it goes, reclaims enough to stay under the
            // bound for good (the test below)
            let stop =
                StopCondition::iterations(1_000_000).or_memory_bytes(bound).with_reclaim(tread_plan::Reclaim::Off);
            let out = planner.solve(&p, &stop, 1, &mut ());
            assert_eq!(
                out.stop,
                StopReason::Memory,
                "{what}: stopped by {} after {} iterations",
                out.stop,
                out.iterations
            );
            // at most one iteration's worth over the bound: one edge and the planner's data for
            // its node (a Segway edge: 40 steps of poses, its snapshot, a Blossom of waiting edges)
            let slack = 64 << 10;
            assert!(
                out.peak_held_bytes >= bound && out.peak_held_bytes <= bound + slack,
                "{what}: held {} bytes at most, the bound {bound}",
                out.peak_held_bytes
            );
            // the trace's last row says why the run stopped; no other row does
            let (last, rows) = out.trace.split_last().expect("a trace");
            assert_eq!(last.stop, Some(StopReason::Memory), "{what}");
            assert!(rows.iter().all(|r| r.stop.is_none()), "{what}");
            // the tree it returns is part of what it counted (independently: its arenas' lengths)
            assert!(out.tree.used_bytes() < out.peak_held_bytes, "{what}");
            if solves {
                check(&out, &p, &what);
            }
            // the bound is met by counting, not by the clock: the same run stops at the same
            // iteration
            let again = planner.solve(&p, &stop, 1, &mut ());
            assert_eq!((again.iterations, again.tree.len()), (out.iterations, out.tree.len()), "{what}");
        }
    }
}

/// Keeps its own copy of every node's g and admissible bound, and the best cost it was told
/// of; at each reclaim it checks what was removed against them (independently of the tree).
#[derive(Default)]
struct ReclaimWitness {
    nodes: Vec<(f64, f64)>,
    best: f64,
    removed: usize,
    useful_removed: usize,
    log: tread_plan::EventLog,
}

impl tread_plan::Observer for ReclaimWitness {
    // as `()`: the tree holds what it would without an observer
    fn reads_edge_poses(&self) -> bool {
        false
    }
    fn node_added(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, iteration: u64) {
        if self.nodes.is_empty() {
            self.best = f64::INFINITY;
            let root = tree.node(tread_plan::NodeId(0));
            self.nodes.push((root.g, root.h_bound));
        }
        assert_eq!(node.index(), self.nodes.len(), "nodes come in order");
        let n = tree.node(node);
        self.nodes.push((n.g, n.h_bound));
        self.log.node_added(tree, node, iteration);
    }
    fn solution_improved(&mut self, tree: &tread_plan::Tree, node: tread_plan::NodeId, cost: f64, it: u64) {
        self.best = cost;
        self.log.solution_improved(tree, node, cost, it);
    }
    fn reclaimed(&mut self, tree: &tread_plan::Tree, remap: &tread_plan::Remap) {
        assert_eq!(remap.before(), self.nodes.len());
        for (i, &(g, h)) in self.nodes.iter().enumerate() {
            if remap.get(tread_plan::NodeId(i as u32)).is_none() {
                self.removed += 1;
                self.useful_removed += usize::from(g + h < self.best);
            }
        }
        remap.retain(&mut self.nodes);
        assert_eq!(self.nodes.len(), tree.len());
        for (i, &(g, h)) in self.nodes.iter().enumerate() {
            let n = tree.node(tread_plan::NodeId(i as u32));
            assert_eq!((n.g, n.h_bound), (g, h), "node {i} renumbered with its data");
        }
        self.log.reclaimed(tree, remap);
    }
}

#[test]
fn at_the_memory_budget_every_planner_reclaims_the_nodes_that_cannot_help_and_grows_on() {
    use tread_plan::{Reclaim, StopReason};
    let r = robot("first-order");
    let p = problem(&r, false);
    let bound = 1usize << 20;
    for mut planner in planners(&r) {
        let what = planner.name().to_string();
        let stop = StopCondition::iterations(1_000_000).or_memory_bytes(bound);
        let off = planner.solve(&p, &stop.clone().with_reclaim(Reclaim::Off), 1, &mut ());
        let mut witness = ReclaimWitness::default();
        let on = planner.solve(&p, &stop, 1, &mut witness);
        assert_eq!(off.stop, StopReason::Memory, "{what}");
        // SST prunes as it goes: what reclaiming frees at the bound keeps its tree under it for
        // good, and it runs its whole budget; the others stop there once a pass frees too little
        let expected = if what == "sst" { StopReason::Iterations } else { StopReason::Memory };
        assert_eq!(on.stop, expected, "{what}");
        assert!(on.peak_held_bytes <= bound + (64 << 10), "{what}: held {} of {bound}", on.peak_held_bytes);
        assert_eq!(off.reclaimed.reclaims, 0, "{what}");
        // it removed nodes, each proved useless by the best cost then (SST also drops its pruned
        // leaves, which it had already cut off), and grew on into the room they left
        assert!(on.reclaimed.nodes > 0 && witness.removed as u64 == on.reclaimed.nodes, "{what}: {:?}", on.reclaimed);
        if what != "sst" {
            assert_eq!(witness.useful_removed, 0, "{what}: removed nodes that could still help");
        }
        assert!(on.iterations > off.iterations, "{what}: {} iterations against {}", on.iterations, off.iterations);
        assert!(on.peak_held_bytes <= bound + (64 << 10), "{what}: held {} bytes", on.peak_held_bytes);
        // the best solution is kept (the same run until the first reclaim, a best cost that only
        // falls after it) and replays
        let (c_off, c_on) = (check(&off, &p, &what), check(&on, &p, &what));
        assert!(c_on <= c_off, "{what}: {c_on} against {c_off} without reclaiming");
        // the event log names only nodes of the final tree, in order, and the improvements it
        // kept name goal nodes of that cost
        assert!(witness.log.nodes.windows(2).all(|w| w[0].0 < w[1].0), "{what}");
        assert!(witness.log.nodes.last().is_some_and(|n| n.0.index() < on.tree.len()), "{what}");
        for &(_, node, cost, _) in &witness.log.improvements {
            assert_eq!(on.tree.node(node).g, cost, "{what}");
        }
        // counted, so deterministic
        let again = planner.solve(&p, &stop, 1, &mut ());
        assert_eq!((again.iterations, again.tree.len(), again.reclaimed), (on.iterations, on.tree.len(), on.reclaimed));
    }
}

#[test]
fn reclaiming_always_keeps_the_tree_small_and_the_runs_deterministic() {
    use tread_plan::Reclaim;
    let r = robot("first-order");
    let p = problem(&r, false);
    for mut planner in planners(&r) {
        let what = planner.name().to_string();
        let stop = StopCondition::iterations(30_000);
        let off = planner.solve(&p, &stop.clone().with_reclaim(Reclaim::Off), 2, &mut ());
        let on = planner.solve(&p, &stop.clone().with_reclaim(Reclaim::Always), 2, &mut ());
        eprintln!("{what}: {} nodes, {} without reclaiming, {:?}", on.tree.len(), off.tree.len(), on.reclaimed);
        // SST's witnesses keep its tree sparse: it does not grow by the nodes a reclaim waits for
        if off.tree.len() >= 2 * Reclaim::MIN_GROWTH {
            assert!(on.reclaimed.reclaims > 0, "{what}");
            assert!(on.tree.len() < off.tree.len(), "{what}: {} nodes against {}", on.tree.len(), off.tree.len());
        }
        check(&on, &p, &what);
        let again = planner.solve(&p, &stop.clone().with_reclaim(Reclaim::Always), 2, &mut ());
        assert_eq!((again.tree.len(), again.reclaimed), (on.tree.len(), on.reclaimed), "{what}");
        let (a, b) = (again.solution.unwrap(), on.solution.as_ref().unwrap().clone());
        assert_eq!((a.cost, a.plan), (b.cost, b.plan), "{what}");
    }
}

/// The same tree, bit for bit: parents, states, costs, edge poses and the counts.
fn same_tree(a: &Outcome, b: &Outcome, what: &str) {
    assert_eq!(a.tree.len(), b.tree.len(), "{what}: nodes");
    assert_eq!((a.iterations, a.propagations), (b.iterations, b.propagations), "{what}: counts");
    for ((ia, na), (ib, nb)) in a.tree.nodes().zip(b.tree.nodes()) {
        assert_eq!(na.parent, nb.parent, "{what}");
        assert_eq!(na.g.to_bits(), nb.g.to_bits(), "{what}");
        assert!(a.tree.state(ia).iter().zip(b.tree.state(ib)).all(|(x, y)| x.to_bits() == y.to_bits()), "{what}");
        assert_eq!(a.tree.edge_poses(ia), b.tree.edge_poses(ib), "{what}");
    }
    assert_eq!(a.solution.as_ref().map(|s| s.cost.to_bits()), b.solution.as_ref().map(|s| s.cost.to_bits()), "{what}");
}

#[test]
fn rounds_give_the_same_tree_whatever_the_threads_for_every_planner_and_robot() {
    for name in ["first-order", "second-order", "segway"] {
        let r = robot(name);
        let p = problem(&r, true);
        let iterations = if name == "segway" { 300 } else { 3000 };
        let run = |planner: &str, threads: usize| -> Outcome {
            let e = RandomExpansion::new(r.hold_steps);
            let mut pl: Box<dyn Planner> = match planner {
                "dirt" => Box::new(
                    Dirt::new(DirtParams { round: 4, round_start: 0, ..DirtParams::default() }, e).threads(threads),
                ),
                "rrt" => Box::new(Rrt::new(RrtParams { round: 4, ..RrtParams::default() }, e).threads(threads)),
                _ => Box::new(Sst::new(SstParams { round: 4, ..SstParams::default() }, e).threads(threads)),
            };
            pl.solve(&p, &StopCondition::iterations(iterations), 5, &mut ())
        };
        for planner in ["dirt", "rrt", "sst"] {
            let (one, two) = (run(planner, 1), run(planner, 2));
            let what = format!("{planner} {name}, round 4");
            same_tree(&one, &two, &what);
            assert_eq!(one.iterations, iterations, "{what}: the budget exactly");
            assert!(one.tree.len() > 10, "{what}: {} nodes", one.tree.len());
            if let Some(s) = &one.solution {
                s.validate(&p).unwrap_or_else(|e| panic!("{what}: {e}"));
            }
        }
    }
}

#[test]
fn a_round_of_one_is_the_planner_one_node_at_a_time() {
    // `round: 1` (the default) is the loop without rounds: the threads change nothing either
    let r = robot("first-order");
    let p = problem(&r, true);
    let run = |threads: usize| {
        Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps)).threads(threads).solve(
            &p,
            &StopCondition::iterations(3000),
            5,
            &mut (),
        )
    };
    same_tree(&run(1), &run(2), "dirt, round 1");
    // and a round of 4 is another tree of the same problem, as good
    let four = Dirt::new(DirtParams { round: 4, ..DirtParams::default() }, RandomExpansion::new(r.hold_steps)).solve(
        &p,
        &StopCondition::iterations(3000),
        5,
        &mut (),
    );
    check(&four, &p, "dirt, round 4");
}

#[test]
fn dirt_rounds_begin_at_the_first_solution() {
    // before its first solution a run with rounds goes one node at a time (`round_start` is
    // far off here), so it finds that solution at the same iteration, with the same nodes, as
    // the planner without rounds; then the rounds begin and the trees part
    let r = robot("first-order");
    let p = problem(&r, true);
    let stop = StopCondition::iterations(6000);
    let run = |round: usize, round_start: u64, threads: usize| {
        let params = DirtParams { round, round_start, ..DirtParams::default() };
        Dirt::new(params, RandomExpansion::new(r.hold_steps)).threads(threads).solve(&p, &stop, 3, &mut ())
    };
    let one = run(1, 0, 1);
    let first = *one.trace.first().expect("round 1 solves the wall in 6000 iterations");
    assert!(first.iteration > 50, "a first solution after {} iterations is too soon to tell", first.iteration);
    for threads in [1, 2] {
        let rounds = run(8, 1_000_000, threads);
        let what = format!("round 8 on {threads} threads");
        let f = &rounds.trace[0];
        assert_eq!(
            (f.iteration, f.best_cost.to_bits(), f.nodes),
            (first.iteration, first.best_cost.to_bits(), first.nodes),
            "{what}"
        );
        for i in 0..first.nodes {
            let n = tread_plan::NodeId(i as u32);
            assert_eq!(one.tree.node(n).parent, rounds.tree.node(n).parent, "{what}: node {i}");
            assert_eq!(one.tree.node(n).g.to_bits(), rounds.tree.node(n).g.to_bits(), "{what}: node {i}");
        }
        assert_ne!(one.tree.len(), rounds.tree.len(), "{what}: the rounds began after the first solution");
        check(&rounds, &p, &what);
    }
    // rounds from the start take another way to the first solution
    let from_start = run(8, 0, 1);
    assert_ne!(from_start.trace[0].iteration, first.iteration, "round 8 from the start");
}

/// DIRT at round 4 from the start, with random controls: the portfolio tests' tree.
fn dirt4(r: &Robot) -> Dirt<RandomExpansion> {
    Dirt::new(DirtParams { round: 4, round_start: 0, ..DirtParams::default() }, RandomExpansion::new(r.hold_steps))
}

/// A portfolio of `trees` trees of `planner` (DIRT at round 4, RRT or SST, random controls).
fn portfolio(r: &Robot, planner: &str, trees: usize, threads: usize) -> Portfolio {
    let make = || -> Box<dyn Planner> {
        let e = RandomExpansion::new(r.hold_steps);
        match planner {
            "dirt" => Box::new(dirt4(r)),
            "rrt" => Box::new(Rrt::new(RrtParams::default(), e)),
            _ => Box::new(Sst::new(SstParams::default(), e)),
        }
    };
    Portfolio::new((0..trees).map(|_| make()).collect()).unwrap().threads(threads)
}

#[test]
fn a_portfolio_of_one_tree_is_the_planner_alone() {
    let r = robot("first-order");
    let p = problem(&r, true);
    let stop = StopCondition::iterations(3000);
    let alone = dirt4(&r).solve(&p, &stop, 5, &mut ());
    same_tree(&alone, &portfolio(&r, "dirt", 1, 1).solve(&p, &stop, 5, &mut ()), "a portfolio of one");
}

#[test]
fn a_portfolio_gives_the_same_trees_whatever_the_threads_for_every_planner_and_robot() {
    // three trees exchanging their best costs every 256 iterations: on one thread they take
    // turns, on three they run at once, and the outcome is the same bit for bit
    for name in ["first-order", "second-order", "segway"] {
        let r = robot(name);
        let p = problem(&r, true);
        let iterations = if name == "segway" { 900 } else { 9000 };
        let stop = StopCondition::iterations(iterations);
        for planner in ["dirt", "rrt", "sst"] {
            let what = format!("{planner} {name}, 3 trees");
            let one = portfolio(&r, planner, 3, 1).solve(&p, &stop, 5, &mut ());
            for threads in [2, 3] {
                let many = portfolio(&r, planner, 3, threads).solve(&p, &stop, 5, &mut ());
                same_tree(&one, &many, &format!("{what} on {threads} threads"));
                // the trace is in time order, whichever tree improved: it only ever falls
                assert!(many.trace.windows(2).all(|w| w[1].best_cost <= w[0].best_cost), "{what}: {:?}", many.trace);
            }
            assert_eq!(one.iterations, iterations, "{what}: the budget exactly, over the trees");
            assert!(one.tree.len() > 10, "{what}: {} nodes", one.tree.len());
            if let Some(s) = &one.solution {
                s.validate(&p).unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(one.trace.last().unwrap().best_cost, s.cost, "{what}: the last row is the solution's");
            }
        }
    }
}

#[test]
fn a_portfolio_takes_its_cheapest_tree_and_the_trees_prune_with_each_others_best() {
    let r = robot("first-order");
    let p = problem(&r, true);
    let stop = StopCondition::iterations(12_000);
    // never exchanging, the portfolio is its trees alone, each seeded as documented, with
    // half the budget; the cheapest is the outcome
    let apart = portfolio(&r, "dirt", 2, 2).exchange_every(u64::MAX).others_after(0).solve(&p, &stop, 9, &mut ());
    let tree = |i: usize| dirt4(&r).solve(&p, &StopCondition::iterations(6000), tread_plan::tree_seed(9, i), &mut ());
    let (t0, t1) = (tree(0), tree(1));
    let cost = |o: &Outcome| o.solution.as_ref().map_or(f64::INFINITY, |s| s.cost);
    assert_eq!(cost(&apart).to_bits(), cost(&t0).min(cost(&t1)).to_bits());
    let winner = if cost(&t1) < cost(&t0) { &t1 } else { &t0 };
    same_tree(
        &Outcome { iterations: winner.iterations * 2, propagations: apart.propagations, ..clone_outcome(winner) },
        &apart,
        "the cheaper tree alone",
    );
    assert_eq!(apart.propagations, t0.propagations + t1.propagations);
    // exchanging, a tree prunes with the other's best: another, smaller tree
    let shared = portfolio(&r, "dirt", 2, 2).others_after(0).solve(&p, &stop, 9, &mut ());
    check(&shared, &p, "two trees sharing their best");
    assert_ne!(shared.propagations, apart.propagations, "the exchange changed nothing");
}

#[test]
fn the_other_trees_start_at_the_first_solution_which_is_the_planners_alone() {
    // tree 0 runs alone until its first solution: the same iteration, cost and nodes as the
    // planner alone; the others start from there, knowing its cost
    let r = robot("first-order");
    let p = problem(&r, true);
    let stop = StopCondition::iterations(12_000);
    let alone = dirt4(&r).solve(&p, &stop, 4, &mut ());
    let first = alone.trace[0];
    assert!(first.best_cost.is_finite() && first.iteration > 50, "{first:?}");
    for threads in [1, 2] {
        let two = portfolio(&r, "dirt", 2, threads).solve(&p, &stop, 4, &mut ());
        let f = two.trace[0];
        assert_eq!(
            (f.iteration, f.best_cost.to_bits(), f.nodes),
            (first.iteration, first.best_cost.to_bits(), first.nodes)
        );
        assert_eq!(two.iterations, 12_000);
        check(&two, &p, "two trees");
    }
}

/// The parts of an outcome [`same_tree`] compares.
fn clone_outcome(o: &Outcome) -> Outcome {
    Outcome {
        tree: o.tree.clone(),
        solution: o.solution.clone(),
        trace: o.trace.clone(),
        iterations: o.iterations,
        elapsed_secs: o.elapsed_secs,
        propagations: o.propagations,
        finishes: o.finishes,
        optimiser: o.optimiser,
        stalled: o.stalled.clone(),
        stop: o.stop,
        peak_held_bytes: o.peak_held_bytes,
        reclaimed: o.reclaimed,
        tree_best_cost: o.tree_best_cost,
    }
}

#[test]
fn a_portfolio_stops_every_tree_at_the_first_solution_and_on_time_and_on_cancel() {
    let r = robot("first-order");
    let p = problem(&r, true);
    let every = Portfolio::EXCHANGE_EVERY;
    let first =
        portfolio(&r, "dirt", 2, 2).solve(&p, &StopCondition::iterations(1_000_000).or_first_solution(), 3, &mut ());
    let found = first.trace[0].iteration;
    assert_eq!(first.stop, tread_plan::StopReason::FirstSolution);
    // the other tree learns of it within two exchanges
    assert!(
        first.iterations <= 2 * found + 3 * every,
        "{} iterations for a first solution at {found}",
        first.iterations
    );
    check(&first, &p, "first solution");
    // on one thread, two trees taking turns share a time budget
    let t = std::time::Instant::now();
    let timed = portfolio(&r, "dirt", 2, 1).solve(&p, &StopCondition::time_secs(0.4), 3, &mut ());
    assert_eq!(timed.stop, tread_plan::StopReason::Time);
    assert!(t.elapsed().as_secs_f64() < 5.0, "a 0.4 s budget took {:?}", t.elapsed());
    check(&timed, &p, "0.4 s");
    // a cancel ends every tree, with what they found
    let cancel = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = cancel.clone();
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_millis(300));
        flag.store(true, std::sync::atomic::Ordering::Relaxed);
    });
    let cancelled = portfolio(&r, "dirt", 3, 2).solve(&p, &StopCondition::default().or_cancel(cancel), 3, &mut ());
    stopper.join().unwrap();
    assert_eq!(cancelled.stop, tread_plan::StopReason::Cancelled);
    check(&cancelled, &p, "cancelled");
}

#[test]
fn the_observer_is_handed_the_cheapest_trees_events_when_it_is_not_the_first() {
    // the observer sees tree 0 grow; when tree 1 holds the cheaper solution, the outcome is its
    // tree and the observer gets its events, so a recording made from them names only nodes of
    // the outcome's tree and ends at its solution
    struct Watch {
        log: tread_plan::EventLog,
        replaced: bool,
    }
    impl tread_plan::Observer for Watch {
        fn node_added(&mut self, t: &tread_plan::Tree, n: tread_plan::NodeId, i: u64) {
            self.log.node_added(t, n, i);
        }
        fn solution_improved(&mut self, t: &tread_plan::Tree, n: tread_plan::NodeId, c: f64, i: u64) {
            self.log.solution_improved(t, n, c, i);
        }
        fn tree_replaced(&mut self, t: &tread_plan::Tree, e: &tread_plan::EventLog) {
            self.replaced = true;
            self.log.tree_replaced(t, e);
        }
    }
    let r = robot("first-order");
    let p = problem(&r, true);
    let mut replaced = 0;
    for seed in 1..=8 {
        let mut w = Watch { log: tread_plan::EventLog::default(), replaced: false };
        let out = portfolio(&r, "dirt", 2, 2).solve(&p, &StopCondition::iterations(8000), seed, &mut w);
        let what = format!("seed {seed}, replaced {}", w.replaced);
        assert_eq!(w.log.nodes.len(), out.tree.len() - 1, "{what}: an event for every node but the root");
        assert!(w.log.nodes.iter().all(|&(n, _)| (n.0 as usize) < out.tree.len()), "{what}");
        if let (Some(s), Some(last)) = (&out.solution, w.log.improvements.last()) {
            assert_eq!((last.1, last.2.to_bits()), (*s.nodes.last().unwrap(), s.cost.to_bits()), "{what}");
        }
        w.log.replay(&out.tree, &mut ());
        replaced += usize::from(w.replaced);
    }
    assert!((1..8).contains(&replaced), "tree 1 won {replaced} of 8 runs: both cases are not covered");
}
