//! The error-guard plumbing: handler installation and message retrieval.

use std::ffi::CStr;
use std::os::raw::c_char;
use std::sync::Once;

use crate::sys;

const MSG_LEN: usize = 1024;

/// Installs tread's MuJoCo error and warning handlers once per process.
pub(crate) fn install_handlers() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // SAFETY: sets two global function pointers to handlers defined in the shim; called once,
        // before any other MuJoCo call of this wrapper.
        unsafe { sys::tread_install_handlers() }
    });
}

fn buffer_to_string(buf: &[c_char]) -> String {
    // SAFETY: the shim always NUL-terminates within the buffer length it was given.
    unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().trim_end().to_owned()
}

/// The calling thread's last MuJoCo error message.
pub(crate) fn last_error() -> String {
    let mut buf = [0 as c_char; MSG_LEN];
    // SAFETY: the buffer is valid for MSG_LEN bytes and the shim writes at most that many.
    unsafe { sys::tread_last_error(buf.as_mut_ptr(), MSG_LEN as i32) };
    with_hint(buffer_to_string(&buf))
}

/// MuJoCo's message, with what to do where MuJoCo does not say it.
fn with_hint(message: String) -> String {
    if message.to_ascii_lowercase().contains("stack") {
        format!(
            "{message}: the model's mjData arena is too small for this simulation; raise <size nstack=\"…\"/> \
             (or <size memory=\"…\"/>) in the MJCF"
        )
    } else {
        message
    }
}

/// Takes the calling thread's MuJoCo warnings raised outside stepping and logs them.
pub(crate) fn log_pending_warnings(context: &str) {
    let mut buf = [0 as c_char; MSG_LEN];
    // SAFETY: as in `last_error`.
    let n = unsafe { sys::tread_take_warnings(buf.as_mut_ptr(), MSG_LEN as i32) };
    if n > 0 {
        tracing::warn!(count = n, "MuJoCo warning while {context}: {}", buffer_to_string(&buf));
    }
}
