//! DIRT with random controls and with the learned controller (RLC) on one generated city
//! problem, under the same iteration budget: the paper's comparison in miniature.
//!
//! `cargo run --release -p tread --example compare_expansions [SEED]` (the RLC needs ONNX
//! Runtime: run `scripts/bootstrap` once, or set `TREAD_ORT_DYLIB`).

use tread::{Budget, ExpansionKind, ExpansionSpec, RunConfig, Setup, WorldSpec};

/// Best cost (if solved) after 3 000 iterations with each expansion.
fn compare(seed: u64) -> Result<Vec<(&'static str, Option<f64>)>, tread::Error> {
    let mut cfg = RunConfig::new("first-order", WorldSpec::City { seed, size: 128, resolution_m: 1.0 });
    cfg.expansion = ExpansionSpec::of(ExpansionKind::Rlc); // the field is computed for the RLC
    cfg.budget = Budget::iterations(3_000);
    cfg.seed = seed;
    let setup = Setup::new(cfg.clone())?; // one set-up, many runs
    let mut out = Vec::new();
    for kind in [ExpansionKind::Random, ExpansionKind::Rlc] {
        let run = RunConfig { expansion: ExpansionSpec::of(kind), ..cfg.clone() };
        let result = setup.run_config(&run, &mut (), None)?; // its solution is replayed and checked
        out.push((kind.name(), result.solution.map(|s| s.cost)));
    }
    Ok(out)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let seed: u64 = std::env::args().nth(1).map_or(Ok(1), |s| s.parse())?;
    for (name, cost) in compare(seed)? {
        println!("{name:7} {}", cost.map_or("no solution".to_owned(), |c| format!("{c:.1} s")));
    }
    Ok(())
}

#[test]
fn rlc_solves_and_beats_random_controls() {
    let r = compare(1).expect("runs");
    let rlc = r[1].1.expect("RLC solves the problem within 3000 iterations");
    assert!(r[0].1.is_none_or(|random| rlc < random), "{r:?}");
}
