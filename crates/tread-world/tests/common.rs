//! Shared helpers of the world tests.
#![allow(dead_code, reason = "each test file uses a subset")]

use std::path::PathBuf;

use tread_world::{movingai, OccupancyGrid};

/// The shared Moving AI maps, or an empty list (with a note on stderr) when they are absent.
pub fn shared_maps() -> Vec<(String, OccupancyGrid)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        eprintln!("note: {} is absent; skipping the shared Moving AI maps", dir.display());
        return Vec::new();
    };
    let mut maps: Vec<(String, OccupancyGrid)> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "map"))
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let g = movingai::load_map(&p, 1.0).unwrap_or_else(|e| panic!("{e}"));
            (name, g)
        })
        .collect();
    maps.sort_by(|a, b| a.0.cmp(&b.0));
    maps
}

/// The shared maps folder, if present.
pub fn shared_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/maps");
    dir.is_dir().then_some(dir)
}

/// A bare (x, y, θ) system for checking trajectories written by hand; it is never propagated.
pub struct Planar(pub tread_core::Footprint);

impl tread_core::System for Planar {
    fn name(&self) -> &str {
        "planar"
    }
    fn state_dim(&self) -> usize {
        3
    }
    fn state_names(&self) -> Vec<String> {
        vec!["x".into(), "y".into(), "theta".into()]
    }
    fn control_bounds(&self) -> &tread_core::Bounds {
        unimplemented!("not propagated")
    }
    fn step_secs(&self) -> f64 {
        1.0
    }
    fn pose(&self, s: &[f64]) -> tread_core::Pose2 {
        tread_core::Pose2::new(s[0], s[1], s[2])
    }
    fn footprint(&self) -> &tread_core::Footprint {
        &self.0
    }
    fn max_speed_mps(&self) -> f64 {
        1.0
    }
    fn rest_state(&self, _: tread_core::Pose2, _: &mut [f64]) {}
    fn propagator(&self) -> Box<dyn tread_core::Propagator> {
        unimplemented!("not propagated")
    }
}
