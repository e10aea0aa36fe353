//! Goal poses reached by the finisher: every planner, both unicycles, with the end measured
//! independently of the planner, bounds kept, and the same seed giving the same solution.

use std::sync::Arc;

use tread_core::{wrap_angle, Pose2, Trajectory, Validity};
use tread_plan::{
    Dirt, DirtParams, GoalPose, GoalRegion, Planner, Problem, RandomExpansion, Rrt, RrtParams, Sst, SstParams,
    StopCondition,
};
use tread_systems::{builtin, Robot};
use tread_world::{CollisionChecker, OccupancyGrid};

fn robot(name: &str) -> Robot {
    builtin::robot(name).unwrap().unwrap()
}

/// A 6 m x 4 m field with a 0.5 m x 2 m wall in its middle (0.05 m cells).
fn problem(r: &Robot, goal_theta: f64) -> Problem {
    let mut g = OccupancyGrid::free(120, 80, 0.05);
    for iy in 0..40 {
        for ix in 55..65 {
            g.set_blocked(ix, iy, true);
        }
    }
    let validity: Arc<dyn Validity> = Arc::new(CollisionChecker::new(g, r.system.footprint()));
    let mut p = Problem::new(
        r.system.clone(),
        validity,
        Pose2::new(1.0, 1.0, 0.0),
        GoalRegion::new(5.0, 1.0, r.goal_radius_m),
        [0.0, 0.0, 6.0, 4.0],
    );
    let w = &r.goal_weights;
    p.pose_goal = Some(GoalPose {
        x: 5.0,
        y: 1.0,
        theta: goal_theta,
        heading_weight: w[1],
        extra: w[2..].iter().enumerate().map(|(i, &wi)| (3 + i, 0.0, wi)).collect(),
        tolerance: 0.03,
    });
    p
}

/// dynobench's distance, written out again: ‖Δp‖ + w_θ |Δθ| + Σ w_i |Δs_i|.
fn distance(r: &Robot, s: &[f64], goal: [f64; 3]) -> f64 {
    let w = &r.goal_weights;
    let mut d = (s[0] - goal[0]).hypot(s[1] - goal[1]) + w[1] * wrap_angle(s[2] - goal[2]).abs();
    for (i, wi) in w[2..].iter().enumerate() {
        d += wi * s[3 + i].abs();
    }
    d
}

#[test]
fn every_planner_reaches_the_goal_pose_to_3_cm_for_both_unicycles() {
    for name in ["unicycle1_v0", "unicycle2_v0"] {
        let r = robot(name);
        let theta = std::f64::consts::FRAC_PI_2;
        let p = problem(&r, theta);
        let planners: Vec<Box<dyn Planner>> = vec![
            Box::new(Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps))),
            Box::new(Rrt::new(RrtParams::default(), RandomExpansion::new(r.hold_steps))),
            Box::new(Sst::new(
                SstParams { delta_bn: Some(0.2), delta_s: Some(0.1), ..SstParams::default() },
                RandomExpansion::new(r.hold_steps),
            )),
        ];
        for mut planner in planners {
            let what = format!("{name} {}", planner.name());
            let out = planner.solve(&p, &StopCondition::iterations(30_000).or_first_solution(), 1, &mut ());
            let s = out.solution.as_ref().unwrap_or_else(|| {
                panic!("{what}: no solution in {} iterations (finisher {:?})", out.iterations, out.finishes)
            });
            let replay: Trajectory = s.validate(&p).unwrap_or_else(|e| panic!("{what}: {e}"));
            let end = replay.last().unwrap();
            let d = distance(&r, end, [5.0, 1.0, theta]);
            assert!(d <= 0.03, "{what}: ends {d} from the goal pose");
            // a finished tail is one segment per step, inside the control bounds
            let b = r.system.control_bounds();
            assert!(s.plan.segments().all(|seg| b.contains(seg.control)), "{what}");
            assert!(
                out.finishes.successes >= 1 && out.finishes.attempts >= out.finishes.successes,
                "{what}: {:?}",
                out.finishes
            );
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_finished_solution() {
    let r = robot("unicycle1_v0");
    let p = problem(&r, 0.0);
    let run = || {
        let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
        let out = d.solve(&p, &StopCondition::iterations(3_000), 7, &mut ());
        let s = out.solution.expect("solved");
        let controls: Vec<u64> = s.plan.segments().flat_map(|g| g.control.iter().map(|v| v.to_bits())).collect();
        (controls, s.cost.to_bits(), out.tree.len())
    };
    assert_eq!(run(), run());
}

#[test]
fn without_a_goal_pose_the_region_is_the_goal_as_before() {
    let r = robot("unicycle1_v0");
    let mut p = problem(&r, 0.0);
    p.pose_goal = None;
    let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
    let out = d.solve(&p, &StopCondition::iterations(20_000).or_first_solution(), 1, &mut ());
    let s = out.solution.expect("solved");
    s.validate(&p).unwrap();
    assert_eq!(out.finishes, tread_plan::FinishStats::default());
    let end = Pose2::new(s.end_state[0], s.end_state[1], s.end_state[2]);
    assert!(p.goal.contains(&end));
}

/// The Segway (a MuJoCo model): a goal pose a quarter turn from the way it drives there,
/// reached to 3 cm by the finisher's blocks of constant control, with the finisher held to half
/// of the propagation steps (so the tree still grows) and the same seed giving the same
/// solution.
#[test]
fn the_segway_reaches_a_goal_pose_and_the_finisher_keeps_to_its_share() {
    let r = robot("segway");
    let g = OccupancyGrid::free(240, 120, 0.1);
    let validity: Arc<dyn Validity> = Arc::new(CollisionChecker::new(g, r.system.footprint()));
    let theta = std::f64::consts::FRAC_PI_2;
    let mut p = Problem::new(
        r.system.clone(),
        validity,
        Pose2::new(3.0, 6.0, 0.0),
        GoalRegion::new(15.0, 6.0, r.goal_radius_m),
        [0.0, 0.0, 24.0, 12.0],
    );
    p.pose_goal = Some(GoalPose {
        x: 15.0,
        y: 6.0,
        theta,
        heading_weight: r.goal_weights[1],
        extra: Vec::new(),
        tolerance: 0.03,
    });
    let run = || {
        let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
        d.solve(&p, &StopCondition::iterations(4_000).or_first_solution(), 3, &mut ())
    };
    let out = run();
    let f = out.finishes;
    let s = out.solution.as_ref().unwrap_or_else(|| panic!("no solution in {} iterations ({f:?})", out.iterations));
    let replay: Trajectory = s.validate(&p).unwrap();
    let end = replay.last().unwrap();
    let pose = r.system.pose(end);
    let d = (pose.x - 15.0).hypot(pose.y - 6.0) + r.goal_weights[1] * wrap_angle(pose.theta - theta).abs();
    assert!(d <= 0.03, "ends {d} from the goal pose");
    assert!(s.plan.segments().all(|seg| r.system.control_bounds().contains(seg.control)));
    // its share: at most half of all steps, the tree's edges counted from the tree itself
    let tree_steps: u64 = out.tree.nodes().map(|(id, _)| out.tree.edge_steps(id)).sum();
    assert!(f.steps as f64 <= 0.5 * (f.steps + tree_steps) as f64 + 20_000.0, "{f:?}, tree {tree_steps} steps");
    assert!(f.successes >= 1 && f.attempts >= f.successes, "{f:?}");
    let again = run();
    let bits = |o: &tread_plan::Outcome| {
        let s = o.solution.as_ref().unwrap();
        (s.plan.segments().flat_map(|g| g.control.iter().map(|v| v.to_bits())).collect::<Vec<_>>(), o.tree.len())
    };
    assert_eq!(bits(&out), bits(&again));
}

/// The optimiser, with either pruning rule: on random-control solutions (full of slack) it makes
/// them cheaper than the tree's, every kept plan replays valid into the goal through a fresh
/// propagator, its trace rows say so, the cost never rises, and the same seed gives the same
/// optimised solution. Pruning with the tree's own best, the tree is the one the planner grows
/// without the optimiser, node for node (the optimiser works between iterations and draws
/// nothing from the planner). (Whether a run with it ends cheaper than one without is the
/// benchmarks' question: with the optimised cost pruning, the tree grows otherwise.)
#[test]
fn the_optimiser_shortens_solutions_never_worsens_them_and_is_deterministic() {
    for (name, pose, prune) in [
        ("unicycle1_v0", true, tread_plan::PruneWith::Optimised),
        ("first-order", false, tread_plan::PruneWith::Optimised),
        ("second-order", false, tread_plan::PruneWith::Optimised),
        ("unicycle1_v0", true, tread_plan::PruneWith::Tree),
        ("first-order", false, tread_plan::PruneWith::Tree),
        ("second-order", false, tread_plan::PruneWith::Tree),
    ] {
        let r = robot(name);
        let mut p = problem(&r, std::f64::consts::FRAC_PI_2);
        if !pose {
            p.pose_goal = None;
        }
        let name = format!("{name}, prune {prune:?}");
        let plain = {
            let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
            d.solve(&p, &StopCondition::iterations(6_000), 5, &mut ())
        };
        p.optimise = Some(tread_plan::OptimiserParams { prune_with: prune, ..tread_plan::OptimiserParams::default() });
        let run = || {
            let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
            d.solve(&p, &StopCondition::iterations(6_000), 5, &mut ())
        };
        let out = run();
        let s = out.solution.as_ref().unwrap_or_else(|| panic!("{name}: no solution"));
        // the independent replay: valid, in the goal, the same end state and cost
        s.validate(&p).unwrap_or_else(|e| panic!("{name}: {e}"));
        let tree_best = out.trace.iter().filter(|t| !t.optimised).map(|t| t.best_cost).fold(f64::INFINITY, f64::min);
        let opt = &out.optimiser;
        assert!(opt.solutions >= 1 && opt.rounds >= opt.improvements, "{name}: {opt:?}");
        assert!(opt.improvements >= 1, "{name}: no shortcut kept ({opt:?})");
        assert!(s.cost <= tree_best, "{name}: optimised {} against the tree's {tree_best}", s.cost);
        let plain_cost = plain.solution.as_ref().map_or(f64::INFINITY, |s| s.cost);
        if prune == tread_plan::PruneWith::Tree {
            assert_eq!(out.tree.len(), plain.tree.len(), "{name}: the tree grew otherwise than without the optimiser");
            assert!(s.cost <= plain_cost, "{name}: {} against the tree's own {plain_cost}", s.cost);
        }
        // the best cost never rises along the trace, and each optimised row lowered it
        let costs: Vec<f64> = out.trace.iter().map(|t| t.best_cost).collect();
        assert!(costs.windows(2).all(|w| w[1] <= w[0]), "{name}: {costs:?}");
        let rows = &out.trace;
        assert!(rows.iter().any(|t| t.optimised), "{name}: the trace has no optimised row");
        assert!(
            rows.windows(2).all(|w| !w[1].optimised || w[1].best_cost < w[0].best_cost),
            "{name}: an optimised row that did not lower the cost"
        );
        let b = r.system.control_bounds();
        assert!(s.plan.segments().all(|seg| b.contains(seg.control)), "{name}");
        let again = run();
        let bits = |o: &tread_plan::Outcome| {
            let s = o.solution.as_ref().unwrap();
            let c: Vec<u64> = s.plan.segments().flat_map(|g| g.control.iter().map(|v| v.to_bits())).collect();
            (c, s.cost.to_bits(), o.tree.len(), o.optimiser)
        };
        assert_eq!(bits(&out), bits(&again), "{name}");
    }
}

/// Fed a plan directly, the optimiser keeps it when no shortcut can be valid (a plan too short
/// for a window), and otherwise only ever returns a cheaper plan that replays into the goal.
#[test]
fn the_optimiser_returns_the_plan_unchanged_where_it_cannot_improve() {
    let r = robot("unicycle1_v0");
    let mut p = problem(&r, 0.0);
    p.pose_goal = None;
    p.start = vec![4.6, 1.0, 0.0];
    let mut plan = tread_core::Plan::new(2);
    plan.push(&[0.5, 0.0], 3);
    let mut o = tread_plan::Optimiser::new(&p, tread_plan::OptimiserParams::default(), 1);
    let traj = {
        let mut t = Trajectory::default();
        r.system.propagator().propagate(&p.start, &plan, &mut t).unwrap();
        t
    };
    let cost = p.cost.trajectory_cost(&*r.system, &traj);
    assert!(o.offer(&p, &plan, cost));
    for _ in 0..50 {
        assert!(!o.round(&p));
    }
    assert!(o.resting());
    assert_eq!(o.cost(), cost);
    assert_eq!(o.plan(2).segments().map(|s| s.steps).sum::<u32>(), 3);
}

/// The optimiser's settings are checked with the setting, its value and the limit named.
#[test]
fn optimiser_settings_out_of_range_are_refused_by_name() {
    use tread_plan::OptimiserParams;
    assert_eq!(OptimiserParams::default().validate(), Ok(()));
    let bad = |f: fn(&mut OptimiserParams)| {
        let mut p = OptimiserParams::default();
        f(&mut p);
        p.validate().unwrap_err()
    };
    assert!(bad(|p| p.steps_per_tree_step = Some(f64::NAN)).contains("steps_per_tree_step NaN"));
    assert!(bad(|p| p.steps_per_tree_step = Some(1e9)).contains("(0, 1000]"));
    assert!(bad(|p| p.window_steps = (1, 10)).contains("window_steps (1, 10)"));
    assert!(bad(|p| p.window_steps = (10, 100_000)).contains("<= 400"));
    assert!(bad(|p| p.shrink[2] = 1.5).contains("shrink fraction 1.5"));
    assert!(bad(|p| p.connect_tolerance = -1.0).contains("connect_tolerance -1"));
    assert!(bad(|p| p.patience = 0).contains("patience 0"));
}

/// A hand-made detour round the wall: turn in place to the north, drive up, east above the
/// wall, turn south and drive down into the goal (25.7 s).
fn detour_plan() -> tread_core::Plan {
    let mut plan = tread_core::Plan::new(2);
    for (v, w, steps) in
        [(0.0, 0.5, 31), (0.5, 0.0, 44), (0.0, -0.5, 31), (0.5, 0.0, 80), (0.0, -0.5, 31), (0.5, 0.0, 40)]
    {
        plan.push(&[v, w], steps);
    }
    plan
}

/// Whole-plan tightening: fed a slack detour, it gives a plan at least a quarter cheaper that a
/// fresh propagator replays valid (the world's exact check) into the goal, inside the control
/// bounds, never below what the geometry allows (the footprint's centre must pass above the
/// wall's top, 2 m + its half width) and within 15% of it, and the same on a second run, bit
/// for bit. A world that
/// does not measure clearance is not tightened.
#[test]
fn tightening_takes_the_slack_out_of_a_whole_plan() {
    let r = robot("unicycle1_v0");
    let mut p = problem(&r, 0.0);
    p.pose_goal = None;
    let plan = detour_plan();
    let mut traj = Trajectory::default();
    r.system.propagator().propagate(&p.start, &plan, &mut traj).unwrap();
    assert_eq!(p.validity.first_invalid(&*r.system, &traj), None, "the detour itself must be valid");
    assert!(p.goal.contains(&r.system.pose(traj.last().unwrap())), "the detour must end in the goal");
    let cost = p.cost.trajectory_cost(&*r.system, &traj);
    let tighten = |p: &Problem| {
        let mut o = tread_plan::Optimiser::new(p, tread_plan::OptimiserParams::default(), 1);
        assert!(o.offer(p, &plan, cost));
        while o.tightening() {
            o.round(p);
        }
        o
    };
    let o = tighten(&p);
    assert!(o.stats.tightened >= 1, "{:?}", o.stats);
    let tightened = o.plan(2);
    let mut replay = Trajectory::default();
    r.system.propagator().propagate(&p.start, &tightened, &mut replay).unwrap();
    assert_eq!(p.validity.first_invalid(&*r.system, &replay), None);
    let end = r.system.pose(replay.last().unwrap());
    assert!(p.goal.contains(&end), "ends at {end:?}");
    let b = r.system.control_bounds();
    assert!(tightened.segments().all(|s| b.contains(s.control)));
    let new_cost = p.cost.trajectory_cost(&*r.system, &replay);
    assert_eq!(new_cost, o.cost());
    assert!(new_cost <= 0.75 * cost, "{new_cost} s from {cost} s ({:?})", o.stats);
    // the centre passes above (3, 2.125) on its way from (1, 1) into the disc round (5, 1)
    let over = (2.0f64).hypot(1.125) + (2.0f64).hypot(1.125) - r.goal_radius_m;
    let geometric = over / r.system.max_speed_mps();
    assert!(new_cost >= geometric, "{new_cost} s below the geometric bound {geometric} s");
    // measured: 8.7 s against the bound's 8.2 s (the hand-made plan: 25.7 s)
    assert!(new_cost <= 1.15 * geometric, "{new_cost} s, the geometric bound {geometric} s ({:?})", o.stats);
    let again = tighten(&p);
    let bits =
        |pl: &tread_core::Plan| pl.segments().flat_map(|s| s.control.iter().map(|v| v.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(&tightened), bits(&again.plan(2)));
    // the same world, its clearance unknown
    struct Blind(Arc<dyn Validity>);
    impl Validity for Blind {
        fn first_invalid(&self, s: &dyn tread_core::System, t: &Trajectory) -> Option<usize> {
            self.0.first_invalid(s, t)
        }
    }
    let mut blind = p.clone();
    blind.validity = Arc::new(Blind(p.validity.clone()));
    let o = tighten(&blind);
    assert_eq!((o.stats.tighten_attempts > 0, o.stats.tightened), (true, 0), "{:?}", o.stats);
}

/// Tightening a second-order robot's plan (dynobench's unicycle2: accelerations as controls,
/// speeds bounded in the state): a random-control solution to the goal pose, at rest, loses
/// steps, and the tightened plan replays inside the speed bounds into the pose to 3 cm.
#[test]
fn tightening_keeps_a_second_order_plan_inside_its_speed_bounds() {
    let r = robot("unicycle2_v0");
    let p = problem(&r, std::f64::consts::FRAC_PI_2);
    let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
    let out = d.solve(&p, &StopCondition::iterations(30_000).or_first_solution(), 3, &mut ());
    let s = out.solution.expect("a first solution");
    let mut o = tread_plan::Optimiser::new(&p, tread_plan::OptimiserParams::default(), 1);
    assert!(o.offer(&p, &s.plan, s.cost));
    while o.tightening() {
        o.round(&p);
    }
    assert!(o.stats.tightened >= 1, "{:?}", o.stats);
    assert!(o.cost() < s.cost, "{} against {}", o.cost(), s.cost);
    let mut replay = Trajectory::default();
    r.system.propagator().propagate(&p.start, &o.plan(2), &mut replay).expect("inside the speed bounds");
    assert_eq!(p.validity.first_invalid(&*r.system, &replay), None);
    let end = replay.last().unwrap();
    assert!(distance(&r, end, [5.0, 1.0, std::f64::consts::FRAC_PI_2]) <= 0.03);
    for (i, lo, hi) in r.system.state_bounds() {
        assert!(replay.states().all(|st| (lo..=hi).contains(&st[i])), "state {i} out of [{lo}, {hi}]");
    }
}

/// The finisher tries no horizon that could not beat the cost it is given: with nothing to beat
/// it finishes a node of the goal region; asked to beat a cost no finish can (the node's own
/// cost-to-come, less than any of its finishes, which leave the tree at an ancestor and drive
/// the rest again), it propagates nothing; asked to beat its own finish, it returns a cheaper
/// one or none.
#[test]
fn the_finisher_tries_no_horizon_that_cannot_beat_the_best() {
    let r = robot("unicycle1_v0");
    let p = problem(&r, 0.0);
    let mut d = Dirt::new(DirtParams::default(), RandomExpansion::new(r.hold_steps));
    let out = d.solve(&p, &StopCondition::iterations(20_000).or_first_solution(), 3, &mut ());
    assert!(out.solution.is_some(), "solved");
    let goal = p.pose_goal.clone().expect("a pose goal");
    let mut finisher = tread_plan::Finisher::new(&p, tread_plan::FinisherParams::default());
    // the nodes of the region, cheapest first
    let mut region: Vec<_> = out.tree.nodes().filter(|(_, n)| p.goal.contains(&n.pose)).map(|(id, _)| id).collect();
    region.sort_by(|a, b| out.tree.node(*a).g.total_cmp(&out.tree.node(*b).g));
    let (node, f) = region
        .iter()
        .find_map(|&id| finisher.finish(&p, &goal, &out.tree, id, f64::INFINITY).map(|f| (id, f)))
        .expect("some region node is finished");
    let total = out.tree.node(f.from).g + f.cost;
    assert!(goal.reached(&*p.system, f.traj.last().unwrap()));
    // nothing below the ancestor's cost-to-come can be beaten: no propagation at all
    let steps = finisher.total_steps;
    assert!(finisher.finish(&p, &goal, &out.tree, node, out.tree.node(f.from).g).is_none());
    assert_eq!(finisher.total_steps, steps, "a horizon was tried that could not beat the best");
    // below its own finish: only a cheaper one may come back
    if let Some(g) = finisher.finish(&p, &goal, &out.tree, node, total) {
        let cheaper = out.tree.node(g.from).g + g.cost;
        assert!(cheaper < total, "{cheaper} is not below {total}");
    }
}
