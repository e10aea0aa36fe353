//! MJCF + `.map` → DIRT with the learned controller → JSON: `cargo run -p tread --example quickstart [XML MAP OUT]`
use tread::{Budget, ExpansionKind, ExpansionSpec, RunConfig, WorldSpec};

fn quickstart(args: &[String]) -> Result<(), tread::Error> {
    let arg =
        |i: usize, default: &str| args.get(i).cloned().unwrap_or(format!("{}/{default}", env!("CARGO_MANIFEST_DIR")));
    let (robot, map) = (arg(0, "../../mjcf/diff_drive_first_order.xml"), arg(1, "examples/data/city1.map"));
    let mut cfg = RunConfig::new(robot, WorldSpec::Map { path: map.into(), resolution_m: 1.0 });
    cfg.expansion = ExpansionSpec::of(ExpansionKind::Rlc);
    cfg.budget = Budget::iterations(1_000);
    let (setup, run) = tread::run(cfg)?;
    let solution = run.solution_file(&setup).expect("DIRT with the learned controller solves it");
    let out = args.get(2).cloned().unwrap_or(std::env::temp_dir().join("quickstart.json").display().to_string());
    solution.write_json(&out)?;
    println!("cost {:.2} s, {:.2} x the lower bound -> {out}", solution.cost, solution.cost_over_lower_bound);
    Ok(())
}

fn main() -> Result<(), tread::Error> {
    quickstart(&std::env::args().skip(1).collect::<Vec<_>>())
}
#[test]
fn runs() {
    quickstart(&[]).unwrap();
}
