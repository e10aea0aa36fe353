//! The parsers of user input never panic, and what they accept is in range: property tests on
//! the world specs, run configurations, experiment files, solution files and cost images, and a
//! fuzz-style loop (random mutations of real inputs for `TREAD_FUZZ_SECS` seconds each, 2 by
//! default) over the `.map`, PGM/PNG, policy-card and solution-file parsers.

use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use tread::experiment::Experiment;
use tread::world::CostMap;
use tread::{RunConfig, SolutionFile, WorldSpec};

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn world_specs_parse_or_refuse(spec in "(city|terrain|scene|costmap)?:?[0-9a-z:._-]{0,24}", res in prop::num::f64::ANY) {
        if let Ok(w) = WorldSpec::parse(&spec, res) {
            if w.validate().is_ok() && !matches!(w, WorldSpec::Scene { .. }) {
                prop_assert!(w.resolution_m().is_finite() && w.resolution_m() >= 1e-3);
            }
        }
    }

    #[test]
    fn run_configurations_parse_or_refuse(text in "\\PC{0,200}") {
        let _ = RunConfig::parse(&text);
    }

    #[test]
    fn run_configurations_with_any_numbers_validate_or_refuse(
        size in any::<usize>(), res in prop::num::f64::ANY, blossom in any::<usize>(),
        time in prop::num::f64::ANY, index in any::<usize>(), x in prop::num::f64::ANY,
    ) {
        let mut cfg = RunConfig::new("first-order", WorldSpec::City { seed: 1, size, resolution_m: res });
        cfg.planner = tread::PlannerConfig::default().with("blossom", i64::try_from(blossom).unwrap_or(i64::MAX));
        cfg.budget = tread::Budget::time_secs(time);
        cfg.query = Some(if index % 2 == 0 {
            tread::Query::Generated { index, seed: 1 }
        } else {
            tread::Query::Given { start: [x, 1.0, 0.0], goal: [2.0, x] }
        });
        if cfg.validate().is_ok() {
            prop_assert!((8..=tread::config::MAX_GRID_SIDE).contains(&size));
            prop_assert!(res.is_finite() && res >= 1e-3);
            prop_assert!((1..=1024).contains(&blossom));
            prop_assert!(time.is_finite() && (0.0..=tread::config::MAX_TIME_SECS).contains(&time));
        }
    }

    #[test]
    fn experiment_files_parse_or_refuse(
        seeds in any::<i64>(), problems in any::<i64>(), time in prop::num::f64::ANY, blossom in any::<i64>(),
        junk in "\\PC{0,40}",
    ) {
        let text = format!(
            "name = \"e\"\nrobot = \"first-order\"\nseeds = {seeds}\nproblems = {problems}\ntime_secs = {time:?}\n\
             blossom = {blossom}\nmaps = [\"city:1:64\"]\n[[variant]]\nname = \"R\"\n"
        );
        for t in [text.clone(), format!("{text}{junk}")] {
            if let Ok(e) = Experiment::parse(&t, "prop") {
                if e.validate("prop").is_ok() {
                    prop_assert!(e.seeds >= 1 && e.problems >= 1);
                    prop_assert!(e.time_secs.is_none_or(|t| t.is_finite() && t >= 0.0));
                }
            }
        }
    }

    #[test]
    fn cost_images_decode_or_refuse(body in prop::collection::vec(any::<u8>(), 0..200), kind in 0usize..3) {
        let mut bytes: Vec<u8> = [b"P2\n".as_slice(), b"P5\n", b"\x89PNG\r\n\x1a\n"][kind].to_vec();
        bytes.extend(body);
        if let Ok(m) = CostMap::from_image_bytes(&bytes, "prop", 1.0) {
            prop_assert!(m.costs().len() <= tread::world::MAX_CELLS);
            prop_assert!(m.costs().iter().all(|c| (0.0..=1.0).contains(c)));
        }
    }

    #[test]
    fn pgm_headers_with_any_sizes_decode_or_refuse(w in any::<u64>(), h in any::<u64>(), maxval in any::<u64>()) {
        let bytes = format!("P2\n{w} {h}\n{maxval}\n0 0 0 0\n").into_bytes();
        if let Ok(m) = CostMap::from_image_bytes(&bytes, "prop", 1.0) {
            prop_assert_eq!(m.costs().len() as u64, w * h);
        }
    }
}

/// Random mutations of `seed`: flipped, inserted and deleted bytes, a cut, a doubled slice.
fn mutate(rng: &mut rand_chacha::ChaCha8Rng, seed: &[u8]) -> Vec<u8> {
    let mut b = seed.to_vec();
    for _ in 0..rng.random_range(1..8) {
        let n = b.len().max(1);
        match rng.random_range(0..5) {
            0 if !b.is_empty() => {
                let i = rng.random_range(0..b.len());
                b[i] ^= 1 << rng.random_range(0..8);
            }
            1 => {
                let i = rng.random_range(0..=b.len());
                b.insert(i, *[b'0', b'9', b'-', b'.', b'\n', b' ', b'e', 0xff].get(rng.random_range(0..8)).unwrap());
            }
            2 if !b.is_empty() => {
                b.remove(rng.random_range(0..b.len()));
            }
            3 => b.truncate(rng.random_range(0..n)),
            _ => {
                let i = rng.random_range(0..n.min(b.len()).max(1)).min(b.len());
                let j = (i + rng.random_range(0..64)).min(b.len());
                let slice = b[i..j].to_vec();
                b.splice(i..i, slice);
            }
        }
    }
    b
}

fn fuzz(name: &str, seed: &[u8], parse: impl Fn(&[u8])) {
    let secs: f64 = std::env::var("TREAD_FUZZ_SECS").ok().and_then(|s| s.parse().ok()).unwrap_or(2.0);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let t0 = std::time::Instant::now();
    let mut n = 0u64;
    while t0.elapsed().as_secs_f64() < secs {
        parse(&mutate(&mut rng, seed));
        n += 1;
    }
    eprintln!("fuzz {name}: {n} inputs in {secs} s, no panic");
    assert!(n > 0);
}

#[test]
fn fuzz_moving_ai_maps() {
    let grid = tread::load_grid(&WorldSpec::City { seed: 1, size: 32, resolution_m: 1.0 }).unwrap().0;
    let seed = tread::world::movingai::write_map(&grid);
    fuzz("map", seed.as_bytes(), |b| {
        let _ = tread::world::movingai::parse_map(&String::from_utf8_lossy(b), "fuzz", 1.0);
    });
}

#[test]
fn fuzz_pgm_images() {
    let seed = b"P2\n4 3\n255\n0 10 20 30\n40 50 60 70\n80 90 100 255\n";
    fuzz("pgm", seed, |b| {
        let _ = CostMap::from_image_bytes(b, "fuzz", 0.5);
    });
    let (_, binary) = tread::world::SHIPPED_FILES[0];
    fuzz("pgm (binary)", &binary[..binary.len().min(4096)], |b| {
        let _ = CostMap::from_image_bytes(b, "fuzz", 0.5);
    });
}

#[test]
fn fuzz_policy_cards() {
    let (_, _, card, _) = tread::policy::shipped::POLICIES[0];
    fuzz("card", card.as_bytes(), |b| {
        let _ = tread::policy::Card::parse(&String::from_utf8_lossy(b), "fuzz");
    });
}

#[test]
fn fuzz_solution_files() {
    let mut cfg = RunConfig::new("first-order", WorldSpec::City { seed: 1, size: 96, resolution_m: 1.0 });
    cfg.budget = tread::Budget::iterations(3000);
    let (setup, out) = tread::run(cfg).unwrap();
    let seed = out.solution_file(&setup).expect("solved").to_json();
    fuzz("solution", seed.as_bytes(), |b| {
        let _ = SolutionFile::parse(&String::from_utf8_lossy(b), "fuzz");
    });
}
