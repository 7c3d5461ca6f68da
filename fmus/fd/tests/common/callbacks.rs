//! The callbacks of a host that reads no messages (FMI 2.0.4 requires logger, allocateMemory
//! and freeMemory): a logger that drops every message, the C library's calloc and free.

use fmi2::ffi::{CallbackLogger, Fmi2CallbackFunctions};
use std::ffi::{c_char, c_int, c_void};

/// Called as `logger(env, instanceName, status, category, message)`: the FMU formats its
/// messages itself and passes no variadic arguments, so a non-variadic function receives them
/// correctly on the x86-64 and aarch64 C calling conventions.
unsafe extern "C" fn drop_message(
    _env: *mut c_void,
    _instance_name: *const c_char,
    _status: c_int,
    _category: *const c_char,
    _message: *const c_char,
) {
}

/// The callbacks, alive for the rest of the process (an importer keeps them until
/// fmi2FreeInstance; these few bytes are never freed).
pub fn quiet() -> &'static Fmi2CallbackFunctions {
    // SAFETY: see `drop_message`.
    let logger: CallbackLogger =
        unsafe { std::mem::transmute(drop_message as unsafe extern "C" fn(_, _, _, _, _)) };
    Box::leak(Box::new(Fmi2CallbackFunctions::new(
        logger,
        std::ptr::null_mut(),
    )))
}
