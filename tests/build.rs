//! Sets `cfg(shared_dynobench)` when dynobench's problems lie beside the repository
//! (`../shared/data/dynobench`), so that the tests that need them are ignored, with the reason,
//! when they do not.

use std::path::Path;

fn main() {
    println!("cargo::rustc-check-cfg=cfg(shared_dynobench)");
    let manifest = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let dir = Path::new(&manifest).join("../../shared/data/dynobench");
    println!("cargo::rerun-if-changed={}", dir.display());
    if dir.is_dir() {
        println!("cargo::rustc-cfg=shared_dynobench");
    }
}
