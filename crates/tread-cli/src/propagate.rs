//! `tread propagate`: forward propagation of a plan, with CSV and SVG output.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{bail, Context, Result};
use tread_core::{Plan, Pose2, System, Trajectory};

/// Arguments of `tread propagate`.
#[derive(clap::Args)]
pub struct Args {
    /// Built-in robot (first-order, second-order, segway) or an MJCF file.
    #[arg(long, default_value = "first-order")]
    robot: String,
    /// Start pose "x,y,theta" (m, m, rad); the robot starts at rest.
    #[arg(long, default_value = "0,0,0", allow_hyphen_values = true)]
    start: String,
    /// Plan: segments "u1,u2:steps" separated by ';'. Default: a tour through the control space
    /// (straight, arc, turn in place, reverse) scaled to the robot's control bounds.
    #[arg(long, allow_hyphen_values = true)]
    plan: Option<String>,
    /// Where to write the trajectory (CSV: time and the state's named numbers).
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Where to draw the path and footprints (SVG).
    #[arg(long)]
    svg: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// Replay a solution file (`tread plan --out FILE.json`) instead: its robot (checked by its
    /// MJCF's SHA-256), world, start and plan; reports the end state, validity and cost.
    #[arg(long, conflicts_with_all = ["plan", "start", "robot"])]
    plan_file: Option<PathBuf>,
    /// With --plan-file: check a dynobench solution (`.yaml`) against this dynobench problem
    /// file by dynobench's rules (start, goal, dynamics jump, collision, bounds, each with its
    /// figure), for the problem's robot. Exits 1 when it is not feasible.
    #[arg(long, requires = "plan_file")]
    problem: Option<PathBuf>,
}

fn parse_numbers(s: &str, what: &str) -> Result<Vec<f64>> {
    s.split(',')
        .map(|v| match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(x) => bail!("{what}: {x} is not a finite number"),
            Err(_) => bail!("{what}: {v:?} is not a number"),
        })
        .collect()
}

fn parse_plan(spec: &str, dim: usize) -> Result<Plan> {
    let mut plan = Plan::new(dim);
    for (i, seg) in spec.split(';').filter(|s| !s.trim().is_empty()).enumerate() {
        let (u, steps) =
            seg.split_once(':').with_context(|| format!("plan segment {i} {seg:?}: expected \"u1,u2:steps\""))?;
        let u = parse_numbers(u, &format!("plan segment {i}"))?;
        if u.len() != dim {
            bail!("plan segment {i}: {} controls given, the robot has {dim}", u.len());
        }
        let steps: u32 = steps.trim().parse().with_context(|| format!("plan segment {i}: bad step count {steps:?}"))?;
        if steps == 0 {
            bail!("plan segment {i}: a control is held for at least one step");
        }
        plan.push(&u, steps);
    }
    if plan.is_empty() {
        bail!("the plan is empty");
    }
    Ok(plan)
}

/// A default tour for a 2-control drive: fractions of the bounds held for set durations.
fn default_plan(system: &dyn System) -> Plan {
    let b = system.control_bounds();
    let steps = |secs: f64| ((secs / system.step_secs()).round() as u32).max(1);
    let at = |f: [f64; 2]| -> Vec<f64> {
        (0..b.dim())
            .map(|i| {
                let f = f[i.min(1)];
                if f >= 0.0 {
                    f * b.hi()[i]
                } else {
                    -f * b.lo()[i]
                }
            })
            .collect()
    };
    let mut plan = Plan::new(b.dim());
    if system.name() == "diff_drive_second_order" {
        // accelerate, arc, brake: the track speeds stay inside their bound
        plan.push(&at([0.5, 0.5]), steps(5.0));
        plan.push(&at([-0.5, 0.5]), steps(1.5));
        plan.push(&at([0.5, -0.5]), steps(1.5));
        plan.push(&at([-0.5, -0.5]), steps(5.0));
    } else {
        plan.push(&at([0.6, 0.6]), steps(4.0));
        plan.push(&at([0.2, 0.6]), steps(4.0));
        plan.push(&at([-0.5, 0.5]), steps(2.0));
        plan.push(&at([0.6, 0.3]), steps(4.0));
    }
    plan
}

/// `tread propagate --plan-file`: an independent replay of a solution file.
fn replay(path: &std::path::Path, args: &Args) -> Result<()> {
    let file = tread::SolutionFile::load(path)?;
    let r = file.replay()?;
    let end = r.end_state();
    let end_matches = file.states.last().is_some_and(|s| s.as_slice() == end);
    let cost_matches = r.cost == file.cost;
    if args.json {
        let v = serde_json::json!({
            "robot": file.robot.name, "world": file.world.label(), "valid": r.invalid.is_none(),
            "invalid_reason": r.invalid, "in_goal": r.in_goal, "steps": r.trajectory.len().saturating_sub(1),
            "cost": r.cost, "cost_in_file": file.cost, "end_state": end, "end_state_matches_file": end_matches,
            "cost_matches_file": cost_matches,
        });
        outln!("{v}");
    } else {
        outln!("robot      {} on {}", file.robot.name, file.world.label());
        outln!(
            "plan       {} segments, {} steps of {} s",
            file.plan.len(),
            r.trajectory.len().saturating_sub(1),
            file.step_secs
        );
        match &r.invalid {
            None => outln!("valid      yes"),
            Some(e) => outln!("valid      no: {e}"),
        }
        outln!("in goal    {}", if r.in_goal { "yes" } else { "no" });
        outln!(
            "cost       {} (the file says {}: {})",
            r.cost,
            file.cost,
            if cost_matches { "equal" } else { "DIFFERENT" }
        );
        outln!(
            "end state  {} the file's last state",
            if end_matches { "bit for bit equal to" } else { "DIFFERENT from" }
        );
    }
    if let Some(e) = r.invalid {
        bail!("the replay is invalid: {e}");
    }
    if !r.in_goal {
        bail!("the replay ends outside the goal");
    }
    Ok(())
}

/// `tread propagate --plan-file sol.yaml --problem env.yaml`: dynobench's feasibility check.
fn check_dynobench(path: &std::path::Path, problem: &std::path::Path, json: bool) -> Result<()> {
    let (robot, sol, f) = tread::dynobench::DynobenchSolution::check_files(path, problem, None)?;
    let cost = sol.cost(&robot);
    if json {
        outln!("{}", serde_json::json!({"feasible": f.feasible(), "cost": cost, "figures": f}));
    } else {
        use tread::world::dynobench::tolerance as tol;
        outln!(
            "robot             {} ({} states, {} actions, cost {cost:.1} s)",
            robot.model.model_name(),
            sol.states.len(),
            sol.actions.len()
        );
        outln!("start_distance    {:.2e}  (limit {})", f.start_distance, tol::START);
        outln!("goal_distance     {:.2e}  (limit {})", f.goal_distance, tol::GOAL);
        outln!("max_jump          {:.2e}  (limit {})", f.max_jump, tol::DYNAMICS);
        outln!("max_collision     {:.2e}  (limit {})", f.max_collision, tol::COLLISION);
        outln!("x_bound_distance  {:.2e}  (limit {})", f.x_bound_distance, tol::BOUNDS);
        outln!("u_bound_distance  {:.2e}  (limit {})", f.u_bound_distance, tol::BOUNDS);
        outln!("feasible          {}", if f.feasible() { "yes" } else { "no" });
    }
    if let Some(why) = f.first_failure() {
        bail!("{}: not feasible by dynobench's rules: {why}", path.display());
    }
    Ok(())
}

pub(crate) fn run(args: Args) -> Result<()> {
    if let (Some(path), Some(problem)) = (&args.plan_file, &args.problem) {
        return check_dynobench(path, problem, args.json);
    }
    if let Some(path) = &args.plan_file {
        return replay(path, &args);
    }
    let robot = crate::resolve_robot(&args.robot)?;
    let system = &*robot.system;
    let s = parse_numbers(&args.start, "--start")?;
    let [x, y, theta] = s[..] else { bail!("--start takes x,y,theta") };
    let mut start = vec![0.0; system.state_dim()];
    system.rest_state(Pose2::new(x, y, theta), &mut start);
    let plan = match &args.plan {
        Some(spec) => parse_plan(spec, system.control_bounds().dim())?,
        None => default_plan(system),
    };
    // the trajectory records every planner step: bound it before allocating
    tread::check_trajectory_size("--plan", plan.total_steps(), system.state_dim())?;
    let mut traj = Trajectory::default();
    let t0 = Instant::now();
    let result = system.propagator().propagate(&start, &plan, &mut traj);
    let secs = t0.elapsed().as_secs_f64();
    let end = traj.last().map(|s| system.pose(s)).unwrap_or_default();
    let path_m: f64 =
        traj.states().zip(traj.states().skip(1)).map(|(a, b)| system.pose(a).distance(&system.pose(b))).sum();
    if args.json {
        let v = serde_json::json!({
            "robot": system.name(),
            "valid": result.is_ok(),
            "invalid_reason": result.as_ref().err().map(|e| e.to_string()),
            "steps": traj.len().saturating_sub(1),
            "duration_secs": traj.duration_secs(),
            "path_length_m": path_m,
            "end": {"x": end.x, "y": end.y, "theta": end.theta},
            "wall_secs": secs,
        });
        outln!("{v}");
    } else {
        outln!("robot      {} ({})", system.name(), robot.origin);
        outln!(
            "plan       {} segments, {} steps of {} s = {:.2} s",
            plan.len(),
            plan.total_steps(),
            system.step_secs(),
            plan.duration_secs(system.step_secs())
        );
        match &result {
            Ok(()) => outln!("valid      yes"),
            Err(e) => outln!("valid      no: {e}"),
        }
        outln!("end pose   x {:.4} m, y {:.4} m, theta {:.4} rad", end.x, end.y, end.theta);
        outln!("path       {path_m:.3} m in {:.2} s", traj.duration_secs());
        outln!(
            "speed      {:.0} steps/s ({:.1} µs for the whole plan)",
            traj.len().saturating_sub(1) as f64 / secs,
            secs * 1e6
        );
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, csv(system, &traj)).with_context(|| format!("writing {}", path.display()))?;
        tracing::info!("trajectory written to {}", path.display());
    }
    if let Some(path) = &args.svg {
        std::fs::write(path, svg(system, &traj)).with_context(|| format!("writing {}", path.display()))?;
        tracing::info!("picture written to {}", path.display());
    }
    if let Err(e) = result {
        bail!("the propagation is invalid: {e}");
    }
    Ok(())
}

fn csv(system: &dyn System, traj: &Trajectory) -> String {
    let mut out = String::from("t,pose_x,pose_y,pose_theta");
    for n in system.state_names() {
        out.push(',');
        out.push_str(&n);
    }
    out.push('\n');
    for (i, s) in traj.states().enumerate() {
        let p = system.pose(s);
        let _ = write!(out, "{},{},{},{}", i as f64 * traj.step_secs(), p.x, p.y, p.theta);
        for v in s {
            let _ = write!(out, ",{v}");
        }
        out.push('\n');
    }
    out
}

/// The path, with the footprint drawn every second, in an SVG scaled to fit 800 px.
fn svg(system: &dyn System, traj: &Trajectory) -> String {
    let poses: Vec<Pose2> = traj.states().map(|s| system.pose(s)).collect();
    let r = system.footprint().bounding_radius();
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for p in &poses {
        x0 = x0.min(p.x - r);
        y0 = y0.min(p.y - r);
        x1 = x1.max(p.x + r);
        y1 = y1.max(p.y + r);
    }
    let scale = 760.0 / (x1 - x0).max(y1 - y0).max(1e-6);
    let px = |x: f64| 20.0 + (x - x0) * scale;
    let py = |y: f64| 20.0 + (y1 - y) * scale;
    let w = 40.0 + (x1 - x0) * scale;
    let h = 40.0 + (y1 - y0) * scale;
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.1} {h:.1}\">\n\
         <rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    let every = ((1.0 / traj.step_secs()).round() as usize).max(1);
    for (i, p) in poses.iter().enumerate().step_by(every) {
        let pts: Vec<String> = system
            .footprint()
            .vertices()
            .iter()
            .map(|v| {
                let q = p.world_from_body(*v);
                format!("{:.1},{:.1}", px(q[0]), py(q[1]))
            })
            .collect();
        let shade = if i == 0 { "#2a7" } else { "#89b" };
        let _ = writeln!(
            out,
            "<polygon points=\"{}\" fill=\"none\" stroke=\"{shade}\" stroke-width=\"1\"/>",
            pts.join(" ")
        );
    }
    let line: Vec<String> = poses.iter().map(|p| format!("{:.1},{:.1}", px(p.x), py(p.y))).collect();
    let _ = writeln!(out, "<polyline points=\"{}\" fill=\"none\" stroke=\"#c33\" stroke-width=\"2\"/>", line.join(" "));
    let _ = writeln!(
        out,
        "<text x=\"24\" y=\"{:.0}\" font-family=\"sans-serif\" font-size=\"14\">{} — {:.1} s, 1 m = {:.0} px</text>",
        h - 6.0,
        system.name(),
        traj.duration_secs(),
        scale
    );
    out.push_str("</svg>\n");
    out
}
