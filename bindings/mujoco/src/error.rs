//! Errors raised by MuJoCo and by the wrapper.

use std::fmt;

/// MuJoCo's warning kinds (`mjtWarning`). Each one raised while stepping invalidates that step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Warning {
    /// (Near) singular inertia matrix.
    Inertia,
    /// The contact list is full (`nconmax`).
    ContactFull,
    /// The constraint buffer is full (`njmax`).
    ConstraintFull,
    /// The visual geom buffer is full.
    VisualGeomFull,
    /// A NaN or huge number in qpos; MuJoCo reset the data.
    BadQpos,
    /// A NaN or huge number in qvel; MuJoCo reset the data.
    BadQvel,
    /// A NaN or huge number in qacc (the usual sign of an unstable simulation); MuJoCo reset the data.
    BadQacc,
    /// A NaN or huge number in ctrl.
    BadCtrl,
}

impl Warning {
    /// All kinds, in `mjtWarning` order.
    pub const ALL: [Warning; 8] = [
        Warning::Inertia,
        Warning::ContactFull,
        Warning::ConstraintFull,
        Warning::VisualGeomFull,
        Warning::BadQpos,
        Warning::BadQvel,
        Warning::BadQacc,
        Warning::BadCtrl,
    ];

    /// MuJoCo's short name of the warning.
    pub fn name(self) -> &'static str {
        match self {
            Warning::Inertia => "singular inertia",
            Warning::ContactFull => "contact list full",
            Warning::ConstraintFull => "constraint buffer full",
            Warning::VisualGeomFull => "visual geom buffer full",
            Warning::BadQpos => "bad qpos",
            Warning::BadQvel => "bad qvel",
            Warning::BadQacc => "bad qacc (unstable simulation)",
            Warning::BadCtrl => "bad ctrl",
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Everything that can go wrong in the wrapper.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MujocoError {
    /// The MJCF did not load or compile; `message` is MuJoCo's own.
    #[error("MuJoCo could not load {origin}: {message}")]
    Load {
        /// The file, or `<string>` for a model given as text.
        origin: String,
        /// MuJoCo's error message.
        message: String,
    },
    /// MuJoCo raised an error (`mju_error`) inside a call; the data was reset afterwards.
    #[error("MuJoCo error: {0}")]
    Engine(String),
    /// A MuJoCo warning was raised while stepping.
    #[error("MuJoCo warning at t = {time_secs} s: {warning} (info {info})")]
    Warning {
        /// Which warning.
        warning: Warning,
        /// MuJoCo's `lastinfo` for it (often the offending DOF index).
        info: i32,
        /// Simulation time when it was noticed.
        time_secs: f64,
    },
    /// The library loaded at run time is not the version of the headers used at build time.
    #[error(
        "MuJoCo library version {library} does not match the headers tread was built with ({header}); \
         point MUJOCO_LIB_DIR/LD_LIBRARY_PATH and MUJOCO_INCLUDE_DIR at the same MuJoCo"
    )]
    VersionMismatch {
        /// `mjVERSION_HEADER` at build time.
        header: i32,
        /// `mj_version()` at run time.
        library: i32,
    },
    /// A string passed to MuJoCo held a NUL byte.
    #[error("{0:?} contains a NUL byte")]
    Nul(String),
    /// A snapshot slice did not have the model's snapshot length.
    #[error("state snapshot has {got} numbers, the model's has {expected}")]
    StateLength {
        /// The model's snapshot length.
        expected: usize,
        /// What was given.
        got: usize,
    },
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The OS error.
        message: String,
    },
}
