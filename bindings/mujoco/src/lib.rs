//! Safe wrapper over the MuJoCo 2.2 C library.
//!
//! - [`Model`]: an immutable compiled model, loaded from an MJCF file or string. It is `Send + Sync`;
//!   share it with [`std::sync::Arc`] and give each thread its own [`Data`].
//! - [`Data`]: the simulation state of one rollout. Stepping is guarded: a MuJoCo error becomes a
//!   [`MujocoError`] instead of MuJoCo's default `exit()`, and MuJoCo's instability warnings
//!   (bad qpos/qvel/qacc, full contact or constraint buffers) are reported per step.
//! - [`StateLayout`]: the snapshot of a [`Data`] a planner keeps per tree node (time, qpos, qvel, act,
//!   ctrl, qacc_warmstart). Restoring a snapshot continues the simulation bitwise identically and
//!   costs far less than `mj_copyData`.
//!
//! Installing tread's handlers also means MuJoCo writes no `MUJOCO_LOG.TXT`: warnings raised while
//! a model compiles are logged through `tracing`, warnings while stepping are returned as errors.
//!
//! ```no_run
//! use std::sync::Arc;
//! use tread_mujoco::{Data, Model};
//! let model = Arc::new(Model::from_xml_str(r#"<mujoco><worldbody>
//!     <body><freejoint/><geom size="0.1"/></body></worldbody></mujoco>"#)?);
//! let mut data = Data::new(model.clone())?;
//! data.step()?;
//! assert!(data.qpos()[2] < 0.0); // it falls
//! # Ok::<(), tread_mujoco::MujocoError>(())
//! ```

mod data;
mod error;
mod ffi;
mod model;
mod state;

pub use data::Data;
pub use error::{MujocoError, Warning};
pub use model::{GeomKind, HeightField, JointKind, Model, ObjectKind};
pub use state::StateLayout;

/// The raw bindings, for what the wrapper does not cover yet. Calling into them is `unsafe`.
pub use tread_mujoco_sys as sys;

/// MuJoCo library version as `major*100 + minor*10 + patch` (222 for 2.2.2).
pub fn library_version() -> i32 {
    // SAFETY: mj_version reads a constant and has no preconditions.
    unsafe { sys::mj_version() }
}
