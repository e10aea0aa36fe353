//! [`Error`]: everything that can go wrong in setting up, running and replaying a plan.

use tread_plan::ValidationError;

/// Why a run could not be set up, run or replayed.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A configuration value is out of range or a combination makes no sense.
    #[error("{field}: {message}")]
    Config {
        /// The field (`world.resolution_m`, `planner.blossom`, …).
        field: String,
        /// What is wrong with it, with the value and the limit.
        message: String,
    },
    /// The robot cannot be loaded or used.
    #[error(transparent)]
    Robot(#[from] tread_systems::RobotError),
    /// The world cannot be loaded, or the query does not fit it.
    #[error(transparent)]
    World(#[from] tread_world::WorldError),
    /// A policy cannot be loaded or does not fit the robot.
    #[error(transparent)]
    Policy(#[from] tread_policy::PolicyError),
    /// A file cannot be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What happened.
        message: String,
    },
    /// A solution file is malformed or belongs to another robot or world.
    #[error("{path}: {message}")]
    SolutionFile {
        /// The file (or `<memory>`).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The planner's solution does not replay: a bug in tread, reported rather than hidden.
    #[error("internal error: the solution does not replay ({0})")]
    Replay(#[from] ValidationError),
}

impl Error {
    /// A configuration error for `field`.
    pub fn config(field: &str, message: impl Into<String>) -> Self {
        Error::Config { field: field.to_owned(), message: message.into() }
    }

    pub(crate) fn io(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Error::Io { path: path.display().to_string(), message: e.to_string() }
    }
}
