//! The learned Blossom expansion: the first plan heads for the informed local goal, the others for
//! random ones; the Blossom is deterministic in the seed; ablation switches do what they say.

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tread_core::{AlwaysValid, LocalGoals, Plan, Pose2, Trajectory, Validity};
use tread_plan::{Expansion, ExpansionContext, GoalRegion, Problem, Proposal, Workers};
use tread_policy::{shipped, Controller, ExpansionConfig, FirstGoal, LearnedExpansion};
use tread_systems::{builtin, Robot};

/// A field whose local goal is always the same point.
struct Fixed([f64; 2]);
impl LocalGoals for Fixed {
    fn local_goal(&self, _: &Pose2) -> Option<[f64; 2]> {
        Some(self.0)
    }
}

/// An open world for `name`'s robot, from the origin, with φ fixed at `goal`.
fn open_problem(name: &str, goal: [f64; 2]) -> (Robot, Problem) {
    let robot = builtin::robot(name).expect("built in").expect("loads");
    let mut problem = Problem::new(
        robot.system.clone(),
        Arc::new(AlwaysValid),
        Pose2::new(0.0, 0.0, 0.0),
        GoalRegion::new(50.0, 50.0, 0.5),
        [-100.0, -100.0, 100.0, 100.0],
    );
    problem.local_goals = Some(Arc::new(Fixed(goal)));
    (robot, problem)
}

fn setup(name: &str, cfg: ExpansionConfig, goal: [f64; 2]) -> (Robot, Problem, LearnedExpansion) {
    let (robot, problem) = open_problem(name, goal);
    let rlc = shipped::policy(name, "sac").expect("shipped").expect("valid");
    let slc = shipped::policy(name, "slc").expect("shipped").expect("valid");
    let exp = LearnedExpansion::new(&robot, cfg, Some(&rlc), Some(&slc)).expect("fits");
    (robot, problem, exp)
}

fn end_of(robot: &Robot, start: &[f64], plan: &Plan) -> Pose2 {
    let mut traj = Trajectory::new(robot.system.state_dim(), robot.system.step_secs());
    robot.system.propagator().propagate(start, plan, &mut traj).expect("valid plan");
    robot.system.pose(traj.last().expect("states"))
}

#[test]
fn rlc_first_plan_reaches_the_informed_goal_and_the_rest_scatter() {
    for name in ["first-order", "second-order"] {
        let goal = [1.5, -1.0];
        let (robot, problem, mut exp) = setup(name, ExpansionConfig::RLC, goal);
        let plans = propose(&mut exp, &problem, 5, 3);
        assert_eq!(plans.len(), 5);
        let ends: Vec<Pose2> = plans.iter().map(|p| end_of(&robot, &problem.start, p)).collect();
        let d0 = (ends[0].x - goal[0]).hypot(ends[0].y - goal[1]);
        let steps = plans[0].total_steps();
        if name == "first-order" {
            assert!(d0 <= 0.2 + 1e-9, "{name}: the first plan ends {d0} m from the informed goal");
        } else {
            // from rest at 0.2 m/s^2 the 1.8 m need more than the 5 s a rollout may last
            assert_eq!(steps, u64::from(robot.hold_steps.1), "{name}: the rollout used its whole budget");
            assert!(d0 < 0.25 * goal[0].hypot(goal[1]), "{name}: the first plan closes most of the way ({d0} m left)");
        }
        let spread = ends[1..].iter().map(|e| (e.x - ends[0].x).hypot(e.y - ends[0].y)).fold(0.0, f64::max);
        assert!(spread > 0.5, "{name}: the other plans go elsewhere (spread {spread} m)");
        assert!(plans.iter().all(|p| p.total_steps() <= u64::from(robot.hold_steps.1)));
        assert_eq!(exp.failures(), 0);
    }
}

#[test]
fn slc_first_plan_heads_for_the_informed_goal() {
    let goal = [2.0, 0.5];
    let (robot, problem, mut exp) = setup("first-order", ExpansionConfig::SLC, goal);
    let plans = propose(&mut exp, &problem, 5, 3);
    let e = end_of(&robot, &problem.start, &plans[0]);
    let before = goal[0].hypot(goal[1]);
    let after = (e.x - goal[0]).hypot(e.y - goal[1]);
    assert!(after < 0.5 * before, "one SLC plan closes most of the distance ({before} -> {after} m)");
    assert_eq!(plans[0].len(), 1, "an SLC plan is one control and a duration");
}

#[test]
fn same_seed_same_blossom_and_ablations_switch_the_parts() {
    let goal = [1.0, 1.0];
    let (_, problem, mut exp) = setup("second-order", ExpansionConfig::RLC, goal);
    let (a, b) = (propose(&mut exp, &problem, 5, 9), propose(&mut exp, &problem, 5, 9));
    assert_eq!(a, b, "bit for bit");
    // random goal first: the first plan no longer heads for φ
    let cfg = ExpansionConfig { first_goal: FirstGoal::Random, ..ExpansionConfig::RLC };
    let (robot, problem, mut exp) = setup("second-order", cfg, goal);
    let c = propose(&mut exp, &problem, 5, 9);
    assert_ne!(a[0], c[0]);
    // later controls random: one segment each, within the hold range
    let cfg = ExpansionConfig { later: Controller::Random, ..ExpansionConfig::RLC };
    let (_, problem, mut exp) = setup("second-order", cfg, goal);
    let d = propose(&mut exp, &problem, 5, 9);
    assert_eq!(d[0], a[0], "the informed plan is the same");
    assert!(d[1..].iter().all(|p| p.len() == 1 && p.total_steps() >= u64::from(robot.hold_steps.0)));
    assert_eq!(cfg.name(), "pursued-rlc-random");
}

#[test]
fn bang_bang_later_plans_hold_a_corner_of_the_control_bounds_up_to_three_random_holds() {
    // the robot that cannot stop or reverse, for which the card asks for them
    let (robot, problem) = open_problem("unicycle1_v1", [1.0, 1.0]);
    let rlc = shipped::policy("unicycle1_v1", "sac").expect("shipped").expect("valid");
    let cfg = ExpansionConfig { later: Controller::Bang, ..ExpansionConfig::RLC };
    assert_eq!(cfg.name(), "pursued-rlc-bang");
    let mut exp = LearnedExpansion::new(&robot, cfg, Some(&rlc), None).expect("fits");
    let b = robot.system.control_bounds().clone();
    let (lo, hi) = (robot.hold_steps.0, robot.hold_steps.1 * tread_policy::BANG_HOLD_FACTOR);
    let mut corners = std::collections::BTreeSet::new();
    let mut longest = 0;
    for seed in 0..40 {
        let plans = propose(&mut exp, &problem, 5, seed);
        for p in &plans[1..] {
            assert_eq!(p.len(), 1, "one control, held");
            let seg = p.segment(0);
            let (u, steps) = (seg.control, seg.steps);
            for (i, v) in u.iter().enumerate() {
                assert!(*v == b.lo()[i] || *v == b.hi()[i], "control {i} = {v} is at a bound");
            }
            assert!((u64::from(lo)..=u64::from(hi)).contains(&u64::from(steps)), "held {steps} steps");
            corners.insert(u.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
            longest = longest.max(steps);
        }
    }
    assert_eq!(corners.len(), 4, "all four corners of (v, ω) come up");
    assert!(longest > robot.hold_steps.1, "longer than a random control's longest hold ({longest})");
    assert_eq!(exp.failures(), 0);
}

/// A straight street's φ: the point one metre further down the x axis.
struct Lane;
impl LocalGoals for Lane {
    fn local_goal(&self, pose: &Pose2) -> Option<[f64; 2]> {
        Some([pose.x + 1.0, 0.0])
    }
}

#[test]
fn a_pursued_goal_keeps_the_second_order_drive_at_speed_where_the_papers_stops_it() {
    // from rest, at 0.2 m/s^2 up to 0.7 m/s, the most a 5 s edge can cover is 1.225 m while
    // accelerating (3.5 s) and 1.05 m after: 2.275 m, ending at 0.7 m/s
    let (fastest, top) = (1.225 + 1.5 * 0.7, 0.7);
    let run = |first_goal| {
        let cfg = ExpansionConfig { first_goal, ..ExpansionConfig::RLC };
        let (robot, mut problem, mut exp) = setup("second-order", cfg, [0.0, 0.0]);
        problem.local_goals = Some(Arc::new(Lane));
        let plan = propose(&mut exp, &problem, 1, 3).swap_remove(0);
        let traj = replay(&robot, &problem.start, &plan);
        let end = traj.last().expect("states").to_vec();
        (end[0], 0.5 * (end[3] + end[4]), plan.total_steps())
    };
    let (x, v, steps) = run(FirstGoal::Pursued);
    assert_eq!(steps, 50, "a pursued goal is never reached: the rollout uses its whole budget");
    assert!(x >= 0.85 * fastest && v >= 0.85 * top, "pursued: {x:.2} m at {v:.2} m/s (at best {fastest} m, {top} m/s)");
    // the paper's goal: φ at the start followed to 0.3 m, i.e. one metre ahead, reached and
    // stopped at
    let (x, _, steps) = run(FirstGoal::Informed);
    assert!((x - 1.0).abs() <= 0.2 + 1e-9 && steps < 50, "informed: ends at {x:.2} m after {steps} steps");
}

/// A field whose φ runs down the x axis but whose pursuit goal is off to its left (as the
/// medial-axis field's is where a narrow street's middle is not where φ runs).
struct Veer;
impl LocalGoals for Veer {
    fn local_goal(&self, pose: &Pose2) -> Option<[f64; 2]> {
        Some([pose.x + 1.0, 0.0])
    }
    fn pursuit_goal(&self, pose: &Pose2, lookahead_m: f64) -> Option<[f64; 2]> {
        Some([pose.x + lookahead_m, 2.0])
    }
}

#[test]
fn a_pursued_rollout_steers_to_the_fields_pursuit_goal_and_the_papers_to_phi() {
    let run = |first_goal| {
        let cfg = ExpansionConfig { first_goal, ..ExpansionConfig::RLC };
        let (robot, mut problem, mut exp) = setup("first-order", cfg, [0.0, 0.0]);
        problem.local_goals = Some(Arc::new(Veer));
        let plan = propose(&mut exp, &problem, 1, 3).swap_remove(0);
        end_of(&robot, &problem.start, &plan)
    };
    let e = run(FirstGoal::Pursued);
    assert!(e.y > 1.0, "pursued: ends at {:.2}, {:.2}, not toward the pursuit goal", e.x, e.y);
    let e = run(FirstGoal::Informed);
    assert!(e.y.abs() < 0.2 && (e.x - 1.0).abs() <= 0.2 + 1e-9, "informed: ends at {:.2}, {:.2}", e.x, e.y);
}

/// The plans of a Blossom of `k` out of the problem's start, proposed with `seed`.
fn propose(exp: &mut LearnedExpansion, problem: &Problem, k: usize, seed: u64) -> Vec<Plan> {
    proposals(exp, problem, k, seed, &Workers::inline(&*problem.system)).into_iter().map(|p| p.plan).collect()
}

/// The proposals of a Blossom of `k` out of the problem's start, proposed with `seed` on `workers`.
fn proposals(exp: &mut LearnedExpansion, problem: &Problem, k: usize, seed: u64, workers: &Workers) -> Vec<Proposal> {
    let pose = problem.system.pose(&problem.start);
    let ctx = ExpansionContext { problem, pose, first_expansion: true, workers };
    let mut out = Vec::new();
    exp.propose(&ctx, &problem.start, k, &mut ChaCha8Rng::seed_from_u64(seed), &mut out);
    out
}

/// The propagation of `plan` from `start`.
fn replay(robot: &Robot, start: &[f64], plan: &Plan) -> Trajectory {
    let mut traj = Trajectory::new(robot.system.state_dim(), robot.system.step_secs());
    robot.system.propagator().propagate(start, plan, &mut traj).expect("valid plan");
    traj
}

#[test]
fn a_learned_plan_comes_with_its_own_propagation_bit_for_bit() {
    // the planner takes the rollout's trajectory instead of propagating the plan again: it must
    // be what propagating the plan gives, state for state
    for name in ["first-order", "second-order", "segway"] {
        for cfg in [
            ExpansionConfig::RLC,
            ExpansionConfig::SLC,
            ExpansionConfig { later: Controller::Random, ..ExpansionConfig::RLC },
        ] {
            let (robot, problem, mut exp) = setup(name, cfg, [1.5, -1.0]);
            let out = proposals(&mut exp, &problem, 5, 4, &Workers::inline(&*robot.system));
            for (i, p) in out.iter().enumerate() {
                let learned = if i == 0 { cfg.first } else { cfg.later } != Controller::Random;
                assert_eq!(p.propagated, learned, "{name} {} plan {i}", cfg.name());
                assert_eq!(p.checked, learned && name == "segway", "{name}: only a simulator's rollouts are checked");
                if p.propagated {
                    assert_eq!(p.traj, replay(&robot, &problem.start, &p.plan), "{name} {} plan {i}", cfg.name());
                }
            }
        }
    }
}

#[test]
fn the_blossom_is_the_same_on_one_two_and_four_threads() {
    for name in ["segway", "second-order"] {
        let (robot, problem, mut exp) = setup(name, ExpansionConfig::RLC, [2.0, 1.0]);
        let one = proposals(&mut exp, &problem, 5, 11, &Workers::new(&*robot.system, 1));
        for threads in [2, 4] {
            let workers = Workers::new(&*robot.system, threads);
            // the analytic drives are cheap to propagate and always stay on the calling thread
            assert_eq!(workers.threads(), if name == "segway" { threads } else { 1 });
            assert_eq!(proposals(&mut exp, &problem, 5, 11, &workers), one, "{name} on {threads} threads");
        }
    }
}

/// Invalid beyond x = `wall` (a pose check, and so a motion check, of the end states).
struct WallAt(f64);
impl Validity for WallAt {
    fn first_invalid(&self, system: &dyn tread_core::System, t: &Trajectory) -> Option<usize> {
        t.states().position(|s| system.pose(s).x > self.0)
    }
}

#[test]
fn a_simulators_rollout_stops_its_stopping_time_before_the_wall_and_an_analytic_one_is_left_to_the_planner() {
    for name in ["segway", "first-order"] {
        let (robot, mut problem, mut exp) = setup(name, ExpansionConfig::RLC, [3.0, 0.0]);
        problem.validity = Arc::new(WallAt(1.0));
        let out = proposals(&mut exp, &problem, 1, 2, &Workers::inline(&*robot.system));
        let p = &out[0];
        assert!(p.propagated);
        let end = robot.system.pose(p.traj.last().expect("states"));
        if name == "segway" {
            assert!(p.checked);
            assert!(problem.validity.first_invalid(&*robot.system, &p.traj).is_none(), "the edge is the valid part");
            assert!(end.x <= 1.0, "the edge ends before the wall ({} m)", end.x);
            // the same rollout without the wall goes on through x = 1; the cut edge is its start,
            // ending the robot's stopping time before the last decision step short of the wall
            let back = exp.backoff_steps() as usize;
            assert_eq!(back, tread_plan::kit::stopping_steps(&*robot.system, robot.hold_steps.1) as usize);
            assert!(back > 0, "the Segway takes time to stop");
            problem.validity = Arc::new(WallAt(100.0));
            let free = proposals(&mut exp, &problem, 1, 2, &Workers::inline(&*robot.system)).remove(0);
            let crossing = free.traj.states().position(|s| robot.system.pose(s).x > 1.0).expect("it crosses x = 1");
            let kept = p.traj.len() - 1;
            assert_eq!(
                p.traj.as_flat(),
                &free.traj.as_flat()[..p.traj.as_flat().len()],
                "the edge is the free rollout's start"
            );
            let decision = 2;
            assert!(
                kept + back < crossing && kept + back + decision + 1 >= crossing,
                "kept {kept} steps, backed off {back}, the wall crossed at step {crossing}"
            );
        } else {
            assert!(!p.checked);
            assert!(end.x > 1.0, "the first-order rollout goes on through the wall ({} m)", end.x);
        }
    }
}

#[test]
fn a_rollout_stops_at_the_first_state_in_the_goal() {
    let (robot, mut problem, mut exp) = setup("first-order", ExpansionConfig::RLC, [3.0, 0.0]);
    problem.goal = GoalRegion::new(1.5, 0.0, 0.5);
    let p = proposals(&mut exp, &problem, 1, 2, &Workers::inline(&*robot.system)).remove(0);
    let in_goal = |s: &[f64]| problem.goal.contains(&robot.system.pose(s));
    let states: Vec<&[f64]> = p.traj.states().collect();
    assert!(in_goal(states[states.len() - 1]), "it ends in the goal");
    // it stops within the decision step that entered the goal (decisions of a few steps)
    let first = states.iter().position(|s| in_goal(s)).expect("enters");
    assert!(states.len() - 1 - first < 5, "{} states after entering the goal", states.len() - 1 - first);
    assert_eq!(p.traj, replay(&robot, &problem.start, &p.plan));
}

#[test]
fn a_missing_policy_is_an_error_before_planning() {
    let robot = builtin::robot("first-order").expect("built in").expect("loads");
    let err = LearnedExpansion::new(&robot, ExpansionConfig::RLC, None, None).expect_err("no policy").to_string();
    assert!(err.contains("rlc") && err.contains("none was given"), "{err}");
    let slc = shipped::policy("first-order", "slc").expect("shipped").expect("valid");
    let err =
        LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&slc), None).expect_err("wrong kind").to_string();
    assert!(err.contains("Plan policy"), "{err}");
}

#[test]
fn a_controller_trained_on_pose_goals_arrives_with_the_heading_it_is_given() {
    use std::f64::consts::PI;
    // dynobench's unicycle1_v0 and unicycle2_v0 ship SAC trained with the goal's heading in its
    // input: driven toward the same point with different headings, it arrives with each, to its
    // card's tolerance in its weighted distance. unicycle1_v1's SAC was trained on points (pose
    // goals did not train for a robot that cannot stop): it drives the same way whatever the
    // heading
    for name in ["unicycle1_v0", "unicycle2_v0", "unicycle1_v1"] {
        let robot = builtin::robot(name).expect("built in").expect("loads");
        let problem = Problem::new(
            robot.system.clone(),
            Arc::new(AlwaysValid),
            Pose2::new(0.0, 0.0, 0.0),
            GoalRegion::new(50.0, 50.0, 0.5),
            [-100.0, -100.0, 100.0, 100.0],
        );
        let rlc = shipped::policy(name, "sac").expect("shipped").expect("valid");
        let tolerance = rlc.card().goal.tolerance_m;
        let weight = rlc.card().goal.heading_weight;
        let mut exp = LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&rlc), None).expect("fits");
        let workers = Workers::inline(&*problem.system);
        let ctx = ExpansionContext {
            problem: &problem,
            pose: Pose2::new(0.0, 0.0, 0.0),
            first_expansion: false,
            workers: &workers,
        };
        let mut ends = Vec::new();
        let mut plans = Vec::new();
        for heading in [PI / 2.0, -PI / 2.0] {
            let goal = Pose2::new(2.0, 0.5, heading);
            let mut out = Proposal::default();
            assert!(exp.drive_toward(&ctx, &problem.start, &goal, 400, &mut out), "{name}: drives");
            let end = robot.system.pose(replay(&robot, &problem.start, &out.plan).last().expect("states"));
            let d = (end.x - goal.x).hypot(end.y - goal.y)
                + weight.map_or(0.0, |w| w * tread_core::wrap_angle(end.theta - heading).abs());
            assert!(d <= tolerance + 1e-9, "{name}: toward {goal:?} it ends at {end:?}, {d:.3} away");
            ends.push(end);
            plans.push(out.plan);
        }
        if weight.is_some() {
            assert!(tread_core::wrap_angle(ends[0].theta - ends[1].theta).abs() > 2.5, "{name}: {ends:?}");
        } else {
            assert_eq!(plans[0], plans[1], "{name}: a point-goal controller ignores the heading");
        }
        assert_eq!(exp.failures(), 0);
    }
}

/// A round of `n` nodes (the start, and points around it), each a Blossom of `k`.
fn round_items(problem: &Problem, n: usize, k: usize) -> Vec<tread_plan::RoundItem> {
    (0..n)
        .map(|i| {
            let mut state = problem.start.clone();
            state[0] += i as f64 * 0.7;
            state[1] -= i as f64 * 0.4;
            let pose = problem.system.pose(&state);
            tread_plan::RoundItem { pose, first_expansion: i % 3 != 2, state, k, out: Vec::new() }
        })
        .collect()
}

/// The plans of two proposals alike: the same segments, durations and (to 1e-5) controls, and
/// the same propagation to 1e-6 m (a batched inference call may round a row's last bit
/// otherwise than a call of that Blossom alone).
fn alike(a: &Proposal, b: &Proposal) -> bool {
    let close = |x: f64, y: f64, tol: f64| (x - y).abs() <= tol * (1.0 + x.abs().max(y.abs()));
    a.plan.len() == b.plan.len()
        && (0..a.plan.len()).all(|i| {
            let (sa, sb) = (a.plan.segment(i), b.plan.segment(i));
            sa.steps == sb.steps && sa.control.iter().zip(sb.control).all(|(x, y)| close(*x, *y, 1e-5))
        })
        && (a.propagated, a.checked, a.traj.len()) == (b.propagated, b.checked, b.traj.len())
        && a.traj.states().zip(b.traj.states()).all(|(x, y)| x.iter().zip(y).all(|(p, q)| close(*p, *q, 1e-6)))
}

#[test]
fn a_round_proposes_what_its_nodes_would_one_by_one_on_any_number_of_threads() {
    // more nodes than one batch holds, so that a round's groups go to different threads
    let nodes = 2 * tread_policy::ROUND_BATCH + 3;
    for name in ["first-order", "second-order", "segway"] {
        for cfg in [ExpansionConfig::RLC, ExpansionConfig { later: Controller::Random, ..ExpansionConfig::SLC }] {
            let (robot, problem, mut exp) = setup(name, cfg, [2.0, 1.0]);
            // one by one, with one generator: what a round must give
            let mut rng = ChaCha8Rng::seed_from_u64(21);
            let inline = Workers::inline(&*robot.system);
            let mut expected = round_items(&problem, nodes, 5);
            for item in &mut expected {
                let ctx = ExpansionContext {
                    problem: &problem,
                    pose: item.pose,
                    first_expansion: item.first_expansion,
                    workers: &inline,
                };
                exp.propose(&ctx, &item.state, item.k, &mut rng, &mut item.out);
            }
            let after = rand::Rng::random::<u64>(&mut rng);
            let mut on_one: Option<Vec<tread_plan::RoundItem>> = None;
            for threads in [1, 2, 3] {
                let workers = Workers::for_rounds(&*robot.system, threads);
                assert_eq!(workers.coarse_threads(), threads, "{name}: a round's expansions go to the threads");
                let mut round = round_items(&problem, nodes, 5);
                let mut rng = ChaCha8Rng::seed_from_u64(21);
                exp.propose_round(&problem, &workers, &mut round, &mut rng);
                let what = format!("{name} {} on {threads} threads", cfg.name());
                // the same plans as one by one (a round batches its nodes' inference calls)
                for (i, (a, b)) in round.iter().zip(&expected).enumerate() {
                    assert_eq!(a.out.len(), b.out.len(), "{what}: node {i}");
                    for (j, (pa, pb)) in a.out.iter().zip(&b.out).enumerate() {
                        assert!(alike(pa, pb), "{what}: node {i}, plan {j}: {pa:?} against {pb:?}");
                    }
                }
                // and bit for bit the same on any number of threads
                match &on_one {
                    None => on_one = Some(round),
                    Some(one) => {
                        for (i, (a, b)) in round.iter().zip(one).enumerate() {
                            assert_eq!(a.out, b.out, "{what}: node {i}, against one thread");
                        }
                    }
                }
                assert_eq!(rand::Rng::random::<u64>(&mut rng), after, "{what}: the generator drawn as one by one");
            }
        }
    }
}

#[test]
fn a_drive_along_a_track_follows_it_into_the_goal_and_stops_before_an_obstacle() {
    // an L: 6 m east, then 6 m north, into a goal disc at its end
    let mut track = tread_plan::Track::default();
    for k in 0..=60 {
        track.push([0.1 * k as f64, 0.0]);
    }
    for k in 1..=60 {
        track.push([6.0, 0.1 * k as f64]);
    }
    assert!((track.length_m() - 12.0).abs() < 1e-9);
    for name in ["first-order", "second-order", "segway"] {
        let (robot, mut problem) = open_problem(name, [50.0, 50.0]);
        problem.goal = GoalRegion::new(6.0, 6.0, 0.5);
        let rlc = shipped::policy(name, "sac").expect("shipped").expect("valid");
        let reach = rlc.card().goal.distance_m[1];
        let mut exp = LearnedExpansion::new(&robot, ExpansionConfig::RLC, Some(&rlc), None).expect("fits");
        let workers = Workers::inline(&*problem.system);
        let ctx = ExpansionContext {
            problem: &problem,
            pose: Pose2::new(0.0, 0.0, 0.0),
            first_expansion: false,
            workers: &workers,
        };
        let mut out = Proposal::default();
        assert!(
            exp.drive_along(&ctx, &problem.start, &track, tread_plan::TrackAim::carrot(0.5), 4000, &mut out),
            "{name}: drives"
        );
        assert!(out.propagated && out.checked, "{name}");
        let states: Vec<&[f64]> = out.traj.states().collect();
        let end = robot.system.pose(states[states.len() - 1]);
        assert!(problem.goal.contains(&end), "{name}: ends in the goal, at {end:?}");
        // it keeps to the track, cutting its corner by no more than its lookahead
        let off = |s: &&[f64]| {
            let p = robot.system.pose(s);
            let east = if p.x <= 6.0 { p.y.abs() } else { (p.x - 6.0).hypot(p.y.min(0.0)) };
            let north = if p.y >= 0.0 { (p.x - 6.0).abs() } else { (p.x - 6.0).hypot(p.y) };
            east.min(north)
        };
        let worst = states.iter().map(off).fold(0.0, f64::max);
        assert!(worst <= 0.5 * reach, "{name}: {worst:.2} m off the track");
        assert!(worst > 0.05, "{name}: it cuts the corner ({worst:.3} m)");
        assert_eq!(out.traj, replay(&robot, &problem.start, &out.plan), "{name}: the drive replays bit for bit");
        // a wall across the first leg: the drive stops before it, every state valid
        let mut walled = problem.clone();
        walled.validity = Arc::new(WallAt(3.0));
        let ctx = ExpansionContext { problem: &walled, ..ctx };
        let mut stopped = Proposal::default();
        assert!(
            exp.drive_along(&ctx, &walled.start, &track, tread_plan::TrackAim::carrot(0.5), 4000, &mut stopped),
            "{name}: drives"
        );
        assert!(stopped.traj.states().all(|s| robot.system.pose(s).x <= 3.0), "{name}");
        assert!(stopped.traj.len() < out.traj.len() && stopped.traj.len() > 2, "{name}: {} states", stopped.traj.len());
        // no controller, no drive
        assert!(!tread_plan::RandomExpansion::new((1, 5)).drive_along(
            &ctx,
            &walled.start,
            &track,
            tread_plan::TrackAim::carrot(0.5),
            100,
            &mut stopped
        ));
        assert_eq!(exp.failures(), 0);
    }
}
