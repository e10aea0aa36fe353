//! tread's errors as Python exceptions: the classes of `tread.errors` (each also a `ValueError`
//! or an `OSError`), `FileNotFoundError` for a file that is not there, with the message the
//! command line prints (the error, then a `because:` line per cause).

use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError};
use pyo3::prelude::*;

/// The message the command line prints for `e`: its text, then each cause on its own line.
pub(crate) fn message(e: &(dyn std::error::Error + 'static)) -> String {
    let mut out = e.to_string();
    let mut cause = e.source();
    while let Some(c) = cause {
        let text = c.to_string();
        if !out.contains(&text) {
            out.push_str("\n  because: ");
            out.push_str(&text);
        }
        cause = c.source();
    }
    out
}

/// Whether a file that is not there is the cause of `e`.
fn not_found(e: &(dyn std::error::Error + 'static)) -> bool {
    let mut cur: Option<&(dyn std::error::Error + 'static)> = Some(e);
    while let Some(c) = cur {
        if c.downcast_ref::<std::io::Error>().is_some_and(|io| io.kind() == std::io::ErrorKind::NotFound) {
            return true;
        }
        cur = c.source();
    }
    false
}

/// An instance of `tread.errors.<class>` with `msg`, or a `RuntimeError` if the module cannot be
/// imported (a broken installation).
pub(crate) fn raise(py: Python<'_>, class: &str, msg: String) -> PyErr {
    let made = py
        .import("tread.errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1((msg.clone(),)))
        .map(PyErr::from_value);
    match made {
        Ok(e) => e,
        Err(_) => PyRuntimeError::new_err(msg),
    }
}

/// `FileNotFoundError(ENOENT, msg, path)`.
pub(crate) fn file_not_found(msg: String, path: &str) -> PyErr {
    const ENOENT: i32 = 2;
    PyFileNotFoundError::new_err((ENOENT, msg, path.to_owned()))
}

/// A facade error as a Python exception.
pub(crate) fn to_py(py: Python<'_>, e: tread::Error) -> PyErr {
    let msg = message(&e);
    if not_found(&e) {
        let path = match &e {
            tread::Error::Io { path, .. } => path.clone(),
            tread::Error::World(tread::world::WorldError::Io { path, .. }) => path.clone(),
            _ => String::new(),
        };
        return file_not_found(msg, &path);
    }
    let class = match &e {
        tread::Error::Config { .. } => "ConfigError",
        tread::Error::Robot(_) => "RobotError",
        tread::Error::World(_) => "WorldError",
        tread::Error::Policy(_) => "PolicyError",
        tread::Error::SolutionFile { .. } => "SolutionFileError",
        tread::Error::Io { .. } => return PyOSError::new_err(msg),
        tread::Error::Replay(_) => return PyRuntimeError::new_err(msg),
    };
    raise(py, class, msg)
}

/// A recording error as a Python exception.
pub(crate) fn record_to_py(py: Python<'_>, e: tread_rerun::RecordError) -> PyErr {
    match e {
        tread_rerun::RecordError::Run(e) => to_py(py, e),
        other => PyOSError::new_err(message(&other)),
    }
}

/// A `tread.errors.ConfigError` for `field`, as the facade words it.
pub(crate) fn config(py: Python<'_>, field: &str, msg: impl Into<String>) -> PyErr {
    to_py(py, tread::Error::config(field, msg))
}
