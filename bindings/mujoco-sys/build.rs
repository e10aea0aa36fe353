//! Generates the MuJoCo bindings with bindgen and compiles the error-guard shim.
//!
//! Where MuJoCo is looked for:
//! - `MUJOCO_INCLUDE_DIR`: folder that holds `mujoco/mujoco.h` (default `/usr/include`,
//!   Debian's `libmujoco-dev`). For the PyPI wheel: `<site-packages>/mujoco/include`.
//! - `MUJOCO_LIB_DIR`: folder that holds `libmujoco.so` or a versioned `libmujoco.so.X.Y.Z`
//!   (default: the system linker path). For the PyPI wheel: `<site-packages>/mujoco`.
//!   A library outside the loader's path also needs `LD_LIBRARY_PATH` at run time.

use std::env;
use std::path::{Path, PathBuf};

fn main() {
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-changed=src/shim.c");
    println!("cargo:rerun-if-changed=wrapper.h");

    let include_dir =
        env::var_os("MUJOCO_INCLUDE_DIR").map(PathBuf::from).unwrap_or_else(|| PathBuf::from("/usr/include"));
    let header = include_dir.join("mujoco").join("mujoco.h");
    if !header.is_file() {
        panic!(
            "MuJoCo header not found at {}.\n\
             Install Debian's MuJoCo 2.2.2 (`apt-get install libmujoco-dev libclang-dev`) or point \
             MUJOCO_INCLUDE_DIR at a folder holding mujoco/mujoco.h (the PyPI wheel ships one in \
             <site-packages>/mujoco/include).",
            header.display()
        );
    }

    link_library();

    cc::Build::new()
        .file("src/shim.c")
        .include(&include_dir)
        .flag_if_supported("-std=c11")
        .warnings(true)
        .compile("tread_mujoco_shim");

    let bindings = bindgen::Builder::default()
        .header("wrapper.h")
        .clang_arg(format!("-I{}", include_dir.display()))
        .allowlist_function("mj.*")
        .allowlist_function("tread_.*")
        .allowlist_type("mj.*")
        .allowlist_var("mj.*")
        .allowlist_var("mju_user_.*")
        .default_enum_style(bindgen::EnumVariation::Consts)
        .prepend_enum_name(false)
        .derive_default(false)
        .layout_tests(true)
        .generate_comments(true)
        .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
        .generate()
        .expect("bindgen could not generate the MuJoCo bindings (is libclang-dev installed?)");
    let out = PathBuf::from(env::var("OUT_DIR").expect("OUT_DIR is set by cargo"));
    bindings.write_to_file(out.join("bindings.rs")).expect("could not write bindings.rs");
}

/// Emits the link directives for `libmujoco`, accepting a versioned file name as the wheel ships it.
fn link_library() {
    let Some(dir) = env::var_os("MUJOCO_LIB_DIR").map(PathBuf::from) else {
        println!("cargo:rustc-link-lib=dylib=mujoco");
        return;
    };
    println!("cargo:rustc-link-search=native={}", dir.display());
    if dir.join("libmujoco.so").exists() {
        println!("cargo:rustc-link-lib=dylib=mujoco");
        return;
    }
    match versioned_library(&dir) {
        Some(name) => println!("cargo:rustc-link-lib=dylib:+verbatim={name}"),
        None => panic!("MUJOCO_LIB_DIR={} holds neither libmujoco.so nor libmujoco.so.<version>", dir.display()),
    }
}

fn versioned_library(dir: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("libmujoco.so."))
        .collect();
    names.sort();
    names.pop()
}
