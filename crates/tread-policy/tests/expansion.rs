//! The learned Blossom expansion: the first plan heads for the informed local goal, the others for
//! random ones; the Blossom is deterministic in the seed; ablation switches do what they say.

use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tread_core::{AlwaysValid, LocalGoals, Plan, Pose2, Trajectory};
use tread_plan::{Expansion, ExpansionContext, GoalRegion, Problem};
use tread_policy::{shipped, Controller, ExpansionConfig, FirstGoal, LearnedExpansion};
use tread_systems::{builtin, Robot};

/// A field whose local goal is always the same point.
struct Fixed([f64; 2]);
impl LocalGoals for Fixed {
    fn local_goal(&self, _: &Pose2) -> Option<[f64; 2]> {
        Some(self.0)
    }
}

fn setup(name: &str, cfg: ExpansionConfig, goal: [f64; 2]) -> (Robot, Problem, LearnedExpansion) {
    let robot = builtin::robot(name).expect("built in").expect("loads");
    let mut problem = Problem::new(
        robot.system.clone(),
        Arc::new(AlwaysValid),
        Pose2::new(0.0, 0.0, 0.0),
        GoalRegion::new(50.0, 50.0, 0.5),
        [-100.0, -100.0, 100.0, 100.0],
    );
    problem.local_goals = Some(Arc::new(Fixed(goal)));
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
        let ctx = ExpansionContext { problem: &problem, pose: Pose2::new(0.0, 0.0, 0.0), first_expansion: true };
        let mut plans = Vec::new();
        exp.propose(&ctx, &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(3), &mut plans);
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
    let ctx = ExpansionContext { problem: &problem, pose: Pose2::new(0.0, 0.0, 0.0), first_expansion: true };
    let mut plans = Vec::new();
    exp.propose(&ctx, &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(3), &mut plans);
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
    let ctx = ExpansionContext { problem: &problem, pose: Pose2::new(0.0, 0.0, 0.0), first_expansion: true };
    let (mut a, mut b) = (Vec::new(), Vec::new());
    exp.propose(&ctx, &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(9), &mut a);
    exp.propose(&ctx, &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(9), &mut b);
    assert_eq!(a, b, "bit for bit");
    // random goal first: the first plan no longer heads for φ
    let cfg = ExpansionConfig { first_goal: FirstGoal::Random, ..ExpansionConfig::RLC };
    let (robot, problem, mut exp) = setup("second-order", cfg, goal);
    let mut c = Vec::new();
    exp.propose(&ctx_for(&problem), &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(9), &mut c);
    assert_ne!(a[0], c[0]);
    // later controls random: one segment each, within the hold range
    let cfg = ExpansionConfig { later: Controller::Random, ..ExpansionConfig::RLC };
    let (_, problem, mut exp) = setup("second-order", cfg, goal);
    let mut d = Vec::new();
    exp.propose(&ctx_for(&problem), &problem.start, 5, &mut ChaCha8Rng::seed_from_u64(9), &mut d);
    assert_eq!(d[0], a[0], "the informed plan is the same");
    assert!(d[1..].iter().all(|p| p.len() == 1 && p.total_steps() >= u64::from(robot.hold_steps.0)));
    assert_eq!(cfg.name(), "informed-rlc-random");
}

fn ctx_for(problem: &Problem) -> ExpansionContext<'_> {
    ExpansionContext { problem, pose: Pose2::new(0.0, 0.0, 0.0), first_expansion: true }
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
