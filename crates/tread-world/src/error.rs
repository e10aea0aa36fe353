//! [`WorldError`]: bad world input.

/// Why a map, cost map, problem set or field could not be built.
#[derive(Debug, thiserror::Error)]
pub enum WorldError {
    /// A file's text is malformed; `line` is 1-based.
    #[error("{origin}:{line}: {message}")]
    Parse {
        /// File name or `<string>`.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// An image could not be decoded or has an unsupported format.
    #[error("{origin}: {message}")]
    Image {
        /// The file.
        origin: String,
        /// What is wrong.
        message: String,
    },
    /// A start or goal is unusable.
    #[error("{which} {x:.3}, {y:.3}: {problem}")]
    BadQuery {
        /// `start` or `goal`.
        which: &'static str,
        /// x (m).
        x: f64,
        /// y (m).
        y: f64,
        /// Out of the map, or in collision.
        problem: String,
    },
    /// A key of a structured file (a dynobench problem) holds a bad value.
    #[error("{origin}: {key}: {message}")]
    Key {
        /// The file.
        origin: String,
        /// The key's path, e.g. `environment.obstacles[2].size`.
        key: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// Something else about the inputs is inconsistent.
    #[error("{0}")]
    Invalid(String),
}

impl WorldError {
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        WorldError::Io { path: path.display().to_string(), source }
    }
}
