//! [`RobotError`]: a robot file that cannot be used.

use tread_mujoco::MujocoError;

/// Why a robot could not be built from its MJCF.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// MuJoCo could not load the file (its message is inside).
    #[error(transparent)]
    Mujoco(#[from] MujocoError),
    /// The model lacks something tread needs.
    #[error("{origin}: {what}")]
    Model {
        /// The file.
        origin: String,
        /// What is missing or wrong.
        what: String,
    },
}

impl RobotError {
    pub(crate) fn model(origin: &str, what: impl Into<String>) -> Self {
        RobotError::Model { origin: origin.to_owned(), what: what.into() }
    }
}
