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
