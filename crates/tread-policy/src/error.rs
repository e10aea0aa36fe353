//! [`PolicyError`].

use std::path::PathBuf;

/// Why a policy cannot be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// ONNX Runtime's shared library was not found.
    #[error(
        "ONNX Runtime (libonnxruntime.so, version 1.31 or newer) not found; searched: {}. \
         Run scripts/bootstrap (it installs the onnxruntime wheel, which ships the library, into .venv), \
         or point TREAD_ORT_DYLIB at a libonnxruntime.so",
        .searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    RuntimeMissing {
        /// Where tread looked.
        searched: Vec<PathBuf>,
    },
    /// ONNX Runtime failed to load or to start.
    #[error("ONNX Runtime at {path}: {message}")]
    Runtime {
        /// The library file.
        path: PathBuf,
        /// ONNX Runtime's message.
        message: String,
    },
    /// A card that cannot be read, or that does not describe its ONNX file or robot.
    #[error("policy card {card}: {problem}")]
    Card {
        /// The card (file or name).
        card: String,
        /// What is wrong.
        problem: String,
    },
    /// ONNX Runtime could not load or run the model.
    #[error("ONNX model {model}: {message}")]
    Onnx {
        /// The model (file or name).
        model: String,
        /// ONNX Runtime's message.
        message: String,
    },
}

impl PolicyError {
    pub(crate) fn card(card: &str, problem: impl Into<String>) -> Self {
        PolicyError::Card { card: card.to_owned(), problem: problem.into() }
    }
    pub(crate) fn onnx(model: &str, e: impl std::fmt::Display) -> Self {
        PolicyError::Onnx { model: model.to_owned(), message: e.to_string() }
    }
}
