//! [`Data`]: one simulation state on a shared [`Model`].

use std::ptr::NonNull;
use std::sync::Arc;

use crate::error::{MujocoError, Warning};
use crate::ffi;
use crate::model::Model;
use crate::state::StateLayout;
use crate::sys;

const NWARN: usize = sys::mjNWARNING as usize;

/// Simulation state (`mjData`) of one rollout on a shared [`Model`].
///
/// `Send` but not `Sync`: move it to the thread that steps it. Several `Data` on one model may step
/// concurrently, each on its own thread.
pub struct Data {
    ptr: NonNull<sys::mjData>,
    model: Arc<Model>,
    /// Warning counters seen after the last call, to spot the ones a step raises.
    warnings_seen: [i32; NWARN],
    /// A MuJoCo error interrupted a call: the arena may be inconsistent until the next reset.
    needs_reset: bool,
}

// SAFETY: an mjData is plain memory owned by this value; MuJoCo keeps no thread affinity for it.
// The model it refers to is kept alive by the Arc and is itself Send + Sync.
unsafe impl Send for Data {}

impl Drop for Data {
    fn drop(&mut self) {
        // SAFETY: ptr came from mj_makeData and is freed only here.
        unsafe { sys::mj_deleteData(self.ptr.as_ptr()) }
    }
}

impl std::fmt::Debug for Data {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Data")
            .field("time", &self.time_secs())
            .field("qpos", &self.qpos())
            .field("qvel", &self.qvel())
            .finish()
    }
}

macro_rules! field_slices {
    ($( $(#[$doc:meta])* $get:ident, $get_mut:ident, $field:ident, $len:ident; )*) => {$(
        $(#[$doc])*
        pub fn $get(&self) -> &[f64] {
            let n = self.model.$len();
            // SAFETY: MuJoCo allocates this field with the given length inside the data buffer,
            // which lives as long as self.
            unsafe { std::slice::from_raw_parts(self.raw().$field, n) }
        }
        $(#[$doc])*
        pub fn $get_mut(&mut self) -> &mut [f64] {
            let n = self.model.$len();
            // SAFETY: as above; &mut self guarantees exclusive access.
            unsafe { std::slice::from_raw_parts_mut(self.raw_mut().$field, n) }
        }
    )*};
}

impl Data {
    /// Allocates a fresh state at the model's reference configuration.
    ///
    /// # Errors
    /// [`MujocoError::Engine`] if MuJoCo cannot allocate it (e.g. an arena too small).
    pub fn new(model: Arc<Model>) -> Result<Data, MujocoError> {
        ffi::install_handlers();
        let mut raw: *mut sys::mjData = std::ptr::null_mut();
        // SAFETY: model is a valid compiled model; the shim guards mju_error.
        let rc = unsafe { sys::tread_make_data(model.as_ptr(), &mut raw) };
        if rc != 0 {
            // A partly made mjData may leak here; MuJoCo gives no way to free it safely.
            return Err(MujocoError::Engine(ffi::last_error()));
        }
        let ptr = NonNull::new(raw).ok_or_else(|| MujocoError::Engine("mj_makeData returned null".into()))?;
        Ok(Data { ptr, model, warnings_seen: [0; NWARN], needs_reset: false })
    }

    /// The model this state belongs to.
    pub fn model(&self) -> &Arc<Model> {
        &self.model
    }

    /// Bytes MuJoCo allocated for this state: its main buffer (`nbuffer`) and its stack arena
    /// (`nstack` numbers).
    pub fn heap_bytes(&self) -> usize {
        let raw = self.raw();
        raw.nbuffer.max(0) as usize + raw.nstack.max(0) as usize * std::mem::size_of::<f64>()
    }

    /// The raw data, for fields this wrapper does not expose.
    pub fn raw(&self) -> &sys::mjData {
        // SAFETY: ptr is valid for the life of self.
        unsafe { self.ptr.as_ref() }
    }

    fn raw_mut(&mut self) -> &mut sys::mjData {
        // SAFETY: ptr is valid and &mut self is exclusive.
        unsafe { self.ptr.as_mut() }
    }

    /// Pointer for FFI calls.
    pub fn as_mut_ptr(&mut self) -> *mut sys::mjData {
        self.ptr.as_ptr()
    }

    /// Simulation time in seconds.
    pub fn time_secs(&self) -> f64 {
        self.raw().time
    }

    /// Sets the simulation time.
    pub fn set_time_secs(&mut self, t: f64) {
        self.raw_mut().time = t;
    }

    field_slices! {
        /// Generalised coordinates (nq).
        qpos, qpos_mut, qpos, nq;
        /// Generalised velocities (nv).
        qvel, qvel_mut, qvel, nv;
        /// Actuator activations (na).
        act, act_mut, act, na;
        /// Controls (nu).
        ctrl, ctrl_mut, ctrl, nu;
        /// Solver warm start (nv).
        qacc_warmstart, qacc_warmstart_mut, qacc_warmstart, nv;
        /// Generalised accelerations of the last step (nv).
        qacc, qacc_mut, qacc, nv;
        /// Actuator velocities, the transmissions' rates (nu; valid after a step or [`Data::forward`]).
        actuator_velocity, actuator_velocity_mut, actuator_velocity, nu;
    }

    /// World position of body `b`'s frame (valid after a step or [`Data::forward`]).
    pub fn body_xpos(&self, b: usize) -> [f64; 3] {
        assert!(b < self.model.nbody(), "body {b} out of range");
        // SAFETY: xpos has 3*nbody entries.
        unsafe { *(self.raw().xpos.add(3 * b) as *const [f64; 3]) }
    }

    /// World orientation of body `b` as a quaternion (w, x, y, z).
    pub fn body_xquat(&self, b: usize) -> [f64; 4] {
        assert!(b < self.model.nbody(), "body {b} out of range");
        // SAFETY: xquat has 4*nbody entries.
        unsafe { *(self.raw().xquat.add(4 * b) as *const [f64; 4]) }
    }

    /// World position of geom `g`.
    pub fn geom_xpos(&self, g: usize) -> [f64; 3] {
        assert!(g < self.model.ngeom(), "geom {g} out of range");
        // SAFETY: geom_xpos has 3*ngeom entries.
        unsafe { *(self.raw().geom_xpos.add(3 * g) as *const [f64; 3]) }
    }

    /// World orientation of geom `g` as a row-major 3x3 matrix.
    pub fn geom_xmat(&self, g: usize) -> [f64; 9] {
        assert!(g < self.model.ngeom(), "geom {g} out of range");
        // SAFETY: geom_xmat has 9*ngeom entries.
        unsafe { *(self.raw().geom_xmat.add(9 * g) as *const [f64; 9]) }
    }

    /// Number of active contacts after the last step.
    pub fn ncon(&self) -> usize {
        self.raw().ncon.max(0) as usize
    }

    /// The two geoms of active contact `i`.
    pub fn contact_geoms(&self, i: usize) -> (usize, usize) {
        assert!(i < self.ncon(), "contact {i} out of range");
        // SAFETY: contact has at least ncon valid entries.
        let c = unsafe { &*self.raw().contact.add(i) };
        (c.geom1 as usize, c.geom2 as usize)
    }

    /// Cumulative count of each MuJoCo warning on this data since it was made.
    pub fn warning_counts(&self) -> [i32; NWARN] {
        let w = &self.raw().warning;
        std::array::from_fn(|i| w[i].number)
    }

    /// Returns the first warning raised since the previous check, and remembers the counts.
    fn check_warnings(&mut self) -> Result<(), MujocoError> {
        let now = self.warning_counts();
        let seen = std::mem::replace(&mut self.warnings_seen, now);
        for (i, (&n, &s)) in now.iter().zip(seen.iter()).enumerate() {
            if n != s {
                return Err(MujocoError::Warning {
                    warning: Warning::ALL[i],
                    info: self.raw().warning[i].lastinfo,
                    time_secs: self.time_secs(),
                });
            }
        }
        Ok(())
    }

    fn guarded(&mut self, rc: i32) -> Result<(), MujocoError> {
        if rc != 0 {
            self.needs_reset = true;
            let msg = ffi::last_error();
            self.reset();
            return Err(MujocoError::Engine(msg));
        }
        self.check_warnings()
    }

    fn recover(&mut self) {
        if self.needs_reset {
            self.reset();
        }
    }

    /// Advances the simulation by one timestep.
    ///
    /// # Errors
    /// [`MujocoError::Warning`] if MuJoCo raised a warning in this step (for bad qpos/qvel/qacc
    /// MuJoCo has already reset the state); [`MujocoError::Engine`] if it raised an error (the data
    /// is reset to the model's defaults).
    #[inline]
    pub fn step(&mut self) -> Result<(), MujocoError> {
        self.recover();
        // SAFETY: model and data are valid and belong together; the shim guards mju_error.
        let rc = unsafe { sys::tread_step(self.model.as_ptr(), self.ptr.as_ptr()) };
        self.guarded(rc)
    }

    /// Advances by `n` timesteps in one guarded C loop; warnings are checked once at the end.
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn step_n(&mut self, n: usize) -> Result<(), MujocoError> {
        self.recover();
        let n = i32::try_from(n).unwrap_or(i32::MAX);
        // SAFETY: as in `step`.
        let rc = unsafe { sys::tread_step_n(self.model.as_ptr(), self.ptr.as_ptr(), n) };
        self.guarded(rc)
    }

    /// Computes positions, velocities and forces for the current state without integrating.
    ///
    /// # Errors
    /// As [`Data::step`].
    pub fn forward(&mut self) -> Result<(), MujocoError> {
        self.recover();
        // SAFETY: as in `step`.
        let rc = unsafe { sys::tread_forward(self.model.as_ptr(), self.ptr.as_ptr()) };
        self.guarded(rc)
    }

    /// Resets to the model's defaults (`mj_resetData`), clearing warning counters.
    pub fn reset(&mut self) {
        // SAFETY: as in `step`. mj_resetData cannot fail for a valid pair, so a non-zero code
        // would mean a corrupted model; there is nothing better to do than report it.
        let rc = unsafe { sys::tread_reset_data(self.model.as_ptr(), self.ptr.as_ptr()) };
        if rc != 0 {
            tracing::error!("mj_resetData failed: {}", ffi::last_error());
        }
        self.needs_reset = false;
        self.warnings_seen = self.warning_counts();
    }

    /// Copies the whole of `src` into self with `mj_copyData` (arena included). Prefer
    /// [`Data::save_state`]/[`Data::restore_state`], which copy only what continuation needs.
    ///
    /// # Panics
    /// If `src` belongs to another model.
    pub fn copy_from(&mut self, src: &Data) {
        assert!(Arc::ptr_eq(&self.model, &src.model), "copy_from across models");
        // SAFETY: both data belong to the same model; the shim guards mju_error.
        let rc = unsafe { sys::tread_copy_data(self.ptr.as_ptr(), self.model.as_ptr(), src.ptr.as_ptr()) };
        if rc != 0 {
            self.needs_reset = true;
        }
        self.warnings_seen = self.warning_counts();
    }

    /// This model's snapshot layout.
    pub fn state_layout(&self) -> StateLayout {
        self.model.state_layout()
    }

    /// Writes the snapshot `[time | qpos | qvel | act | ctrl | qacc_warmstart]` into `out`.
    ///
    /// # Errors
    /// [`MujocoError::StateLength`] if `out` is not [`StateLayout::len`] long.
    pub fn save_state(&self, out: &mut [f64]) -> Result<(), MujocoError> {
        let l = self.state_layout();
        if out.len() != l.len() {
            return Err(MujocoError::StateLength { expected: l.len(), got: out.len() });
        }
        out[l.time()] = self.time_secs();
        out[l.qpos()].copy_from_slice(self.qpos());
        out[l.qvel()].copy_from_slice(self.qvel());
        out[l.act()].copy_from_slice(self.act());
        out[l.ctrl()].copy_from_slice(self.ctrl());
        out[l.qacc_warmstart()].copy_from_slice(self.qacc_warmstart());
        Ok(())
    }

    /// Restores a snapshot written by [`Data::save_state`] (on any `Data` of the same model).
    ///
    /// # Errors
    /// [`MujocoError::StateLength`] if `state` is not [`StateLayout::len`] long.
    pub fn restore_state(&mut self, state: &[f64]) -> Result<(), MujocoError> {
        let l = self.state_layout();
        if state.len() != l.len() {
            return Err(MujocoError::StateLength { expected: l.len(), got: state.len() });
        }
        self.recover();
        self.set_time_secs(state[l.time()]);
        self.qpos_mut().copy_from_slice(&state[l.qpos()]);
        self.qvel_mut().copy_from_slice(&state[l.qvel()]);
        self.act_mut().copy_from_slice(&state[l.act()]);
        self.ctrl_mut().copy_from_slice(&state[l.ctrl()]);
        self.qacc_warmstart_mut().copy_from_slice(&state[l.qacc_warmstart()]);
        Ok(())
    }
}
