//! No code. This crate exists for its dependencies: every workspace member depends on it, and it
//! enables the union of the features that the workspace's builds ask of a few shared crates. With
//! it, `cargo build -p tread-cli`, maturin's build of the Python extension and `cargo test
//! --workspace` resolve those crates (and so rerun and arrow above them) identically, and each
//! crate is compiled once per profile. `scripts/check-build-sharing` verifies it.
#![no_std]
