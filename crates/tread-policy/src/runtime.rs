//! Finding and loading ONNX Runtime's shared library, once per process.
//!
//! tread loads `libonnxruntime.so` at run time (ort's `load-dynamic`): the library the PyPI
//! `onnxruntime` wheel ships, which `scripts/bootstrap` installs into the project's `.venv`.
//! Search order: `TREAD_ORT_DYLIB` (a file), `ORT_DYLIB_PATH` (ort's own variable), the
//! `onnxruntime` package in `TREAD_VENV`, in the `.venv` of the source tree tread was built from,
//! and next to the executable.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use ort::environment::Environment;

use crate::PolicyError;

static ENV: OnceLock<Result<Environment, (PathBuf, String)>> = OnceLock::new();

/// The `onnxruntime/capi` folders of a venv's site-packages.
fn venv_capi_dirs(venv: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for lib in ["lib", "lib64"] {
        let Ok(entries) = std::fs::read_dir(venv.join(lib)) else { continue };
        let mut pythons: Vec<PathBuf> = entries.flatten().map(|e| e.path()).collect();
        pythons.sort();
        for py in pythons {
            out.push(py.join("site-packages/onnxruntime/capi"));
        }
    }
    out
}

/// The ONNX Runtime library in a folder (`libonnxruntime.so` or a versioned `.so.X.Y.Z`).
fn library_in(dir: &Path) -> Option<PathBuf> {
    let plain = dir.join("libonnxruntime.so");
    if plain.is_file() {
        return Some(plain);
    }
    let mut versioned: Vec<PathBuf> = std::fs::read_dir(dir)
        .ok()?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("libonnxruntime.so.")))
        .collect();
    versioned.sort();
    versioned.pop()
}

/// Where to look, in order.
pub fn candidates() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = Vec::new();
    if let Some(v) = std::env::var_os("TREAD_VENV") {
        dirs.extend(venv_capi_dirs(Path::new(&v)));
    }
    let source_tree = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv");
    dirs.extend(venv_capi_dirs(&source_tree));
    if let Some(exe_dir) = std::env::current_exe().ok().and_then(|e| e.parent().map(Path::to_path_buf)) {
        dirs.push(exe_dir.clone());
        // target/<profile>/tread inside a source tree
        dirs.extend(venv_capi_dirs(&exe_dir.join("../../.venv")));
    }
    dirs
}

/// The library file tread would load, or the list of places it searched.
///
/// # Errors
/// [`PolicyError::RuntimeMissing`] naming every place searched.
pub fn find_library() -> Result<PathBuf, PolicyError> {
    for var in ["TREAD_ORT_DYLIB", "ORT_DYLIB_PATH"] {
        if let Some(p) = std::env::var_os(var) {
            let p = PathBuf::from(p);
            if p.is_file() {
                return Ok(p);
            }
            return Err(PolicyError::RuntimeMissing { searched: vec![p] });
        }
    }
    let dirs = candidates();
    for d in &dirs {
        if let Some(lib) = library_in(d) {
            return Ok(lib);
        }
    }
    Err(PolicyError::RuntimeMissing { searched: dirs })
}

/// The process's ONNX Runtime environment, loading the library on first use.
///
/// # Errors
/// [`PolicyError::RuntimeMissing`] when no library is found; [`PolicyError::Runtime`] when it
/// does not load (e.g. a version older than 1.31).
pub fn environment() -> Result<&'static Environment, PolicyError> {
    if let Some(r) = ENV.get() {
        return r
            .as_ref()
            .map_err(|(path, message)| PolicyError::Runtime { path: path.clone(), message: message.clone() });
    }
    let path = find_library()?;
    let r = ENV.get_or_init(|| {
        let built = ort::init_from(&path)
            .map_err(|e| e.to_string())
            .and_then(|b| b.with_name("tread").build().map_err(|e| e.to_string()));
        match built {
            Ok(env) => {
                tracing::debug!(library = %path.display(), "ONNX Runtime loaded");
                Ok(env)
            }
            Err(message) => Err((path.clone(), message)),
        }
    });
    r.as_ref().map_err(|(path, message)| PolicyError::Runtime { path: path.clone(), message: message.clone() })
}
