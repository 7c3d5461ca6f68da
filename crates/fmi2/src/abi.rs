//! The FMI 2.0 C functions, generic over the model. [`crate::export_fmu!`] exports one
//! `#[no_mangle]` symbol per function that calls these.
//!
//! Every function checks its pointers before use, runs the model under `catch_unwind` (a panic
//! becomes `fmi2Fatal` with the panic message logged, never an unwind into C) and maps failures to
//! a logged `fmi2Error`.

use crate::ffi::*;
use crate::instance::{Instance, MAGIC, Outcome};
use crate::log::{Category, LogSink, STANDARD_CATEGORIES};
use crate::model::{InstanceContext, Model};
use crate::state::Func;
use std::any::Any;
use std::ffi::{CStr, CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

fn panic_message(p: &Box<dyn Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic payload".to_string()
    }
}

/// The instance behind `c`, if `c` is a live instance of this FMU.
///
/// # Safety
/// `c` must be NULL or a pointer returned by [`instantiate`] of the same model.
unsafe fn instance<'a, M: Model>(c: Fmi2Component) -> Option<&'a mut Instance<M>> {
    if c.is_null() {
        return None;
    }
    // SAFETY: per the contract, c came from Box::into_raw in `instantiate`; the magic catches a
    // pointer to an instance already freed by fmi2FreeInstance as long as its memory is untouched.
    let inst = unsafe { &mut *(c as *mut Instance<M>) };
    (inst.magic == MAGIC).then_some(inst)
}

/// Run `f` on the instance behind `c`, with panics caught.
///
/// # Safety
/// As [`instance`].
unsafe fn with<M: Model>(
    c: Fmi2Component,
    func: Func,
    f: impl FnOnce(&mut Instance<M>) -> Outcome,
) -> Fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        // No instance: nobody to log to. The standard gives no better answer than an error.
        return Fmi2Status::Error;
    };
    let ptr: *mut Instance<M> = inst;
    // SAFETY: ptr is the live instance; the closure's borrow ends before we use it again.
    match catch_unwind(AssertUnwindSafe(|| f(unsafe { &mut *ptr }))) {
        Ok(Ok(s)) | Ok(Err(s)) => s,
        Err(p) => {
            let msg = panic_message(&p);
            // SAFETY: as above; the panicking call's borrow is gone.
            unsafe { &mut *ptr }.fatal(func, format_args!("internal error (panic): {msg}"))
        }
    }
}

/// A slice from an importer array: `n == 0` is always fine (the pointer may be NULL).
///
/// # Safety
/// `p` must be NULL or point to `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// As [`slice`], mutable.
///
/// # Safety
/// `p` must be NULL or point to `n` valid, writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: per the contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn null_arg<M: Model>(inst: &mut Instance<M>, func: Func, what: &str, n: usize) -> Fmi2Status {
    inst.error(
        func,
        format_args!("argument {what} is NULL (with {n} elements requested)"),
    )
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string.
unsafe fn opt_str<'a>(s: *const c_char) -> Option<&'a CStr> {
    // SAFETY: per the contract.
    (!s.is_null()).then(|| unsafe { CStr::from_ptr(s) })
}

/// Decode a `file:` URI (`file:///p`, `file:/p`, `file://localhost/p`, percent-encoded) into a
/// path. Other schemes give None: the models here need no resources from elsewhere.
pub fn resource_dir(uri: &str) -> Option<PathBuf> {
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| {
            uri.strip_prefix("file:/")
                .filter(|r| !r.starts_with('/'))
                .map(|r| format!("/{r}"))
        })?;
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(b) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(b);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8(out).ok().map(PathBuf::from)
}

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`.
///
/// A NULL callback struct or a NULL logger gives NULL with nothing logged (there is nothing to
/// log to), as in the Modelica Reference-FMUs. `allocateMemory` and `freeMemory` may be NULL:
/// the FMU declares `canNotUseMemoryManagementFunctions="true"` and never calls them (Rust's
/// allocator serves it), so an importer that honours the flag passes NULL for both (fmusim).
/// `stepFinished` and `componentEnvironment` may be NULL too.
///
/// # Safety
/// String arguments NULL or NUL-terminated; `functions` NULL or a valid callback struct.
pub unsafe fn instantiate<M: Model>(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per the contract; the struct is copied, the importer may free it afterwards.
        let Some(cb) = unsafe { functions.as_ref() }.copied() else {
            return std::ptr::null_mut();
        };
        let Some(logger) = cb.logger else {
            return std::ptr::null_mut();
        };
        let name = unsafe { opt_str(instance_name) }.map(|s| s.to_string_lossy().into_owned());
        let info = M::info();
        let mut categories: Vec<CString> = STANDARD_CATEGORIES
            .iter()
            .map(|(n, _)| CString::new(*n).unwrap_or_default())
            .collect();
        categories.extend(
            info.log_categories
                .iter()
                .map(|(n, _)| CString::new(*n).unwrap_or_default()),
        );
        let all = (1u64 << categories.len()) - 1;
        let sink = LogSink {
            callback: Some(logger),
            env: cb.component_environment,
            instance_name: CString::new(name.clone().unwrap_or_default()).unwrap_or_default(),
            category_names: categories,
            mask: if logging_on != FMI2_FALSE { all } else { 0 },
        };
        let fail = |msg: std::fmt::Arguments<'_>| {
            sink.send(
                Category::ERROR,
                Fmi2Status::Error,
                format_args!("fmi2Instantiate: {msg}"),
            );
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.trim().is_empty()) else {
            return fail(format_args!("instanceName must be a non-empty string"));
        };
        if fmu_type != FMI2_COSIMULATION {
            return fail(format_args!(
                "fmuType = {fmu_type}: {} supports Co-Simulation (fmi2CoSimulation = 1) only",
                info.model_identifier
            ));
        }
        let resource_dir =
            unsafe { opt_str(resource_location) }.and_then(|s| resource_dir(&s.to_string_lossy()));
        let context = InstanceContext {
            instance_name: name,
            resource_dir,
        };
        let model = match M::instantiate(&context)
            .and_then(|m| crate::variables::check_start_values(&m).map(|()| m))
        {
            Ok(m) => m,
            Err(e) => return fail(format_args!("{e}")),
        };
        let expected = crate::guid::guid_of(&model);
        let given = unsafe { opt_str(guid) }.map(|g| g.to_string_lossy().into_owned());
        if given.as_deref() != Some(expected.as_str()) {
            return fail(format_args!(
                "GUID {} does not match this FMU's {expected}: the modelDescription.xml belongs to another build or to other resources",
                given.as_deref().unwrap_or("(NULL)")
            ));
        }
        let inst = Instance::<M>::new(sink, expected, model);
        inst.event(format_args!("instantiated"));
        Box::into_raw(Box::new(inst)) as Fmi2Component
    }));
    result.unwrap_or_else(|p| {
        // A panic (in `Model::new`, say) is reported like any other: its message as fmi2Fatal.
        let msg = panic_message(&p);
        let _ = catch_unwind(AssertUnwindSafe(|| {
            // SAFETY: as above.
            let cb = unsafe { functions.as_ref() }.copied();
            let name = unsafe { opt_str(instance_name) }.map_or_else(CString::default, Into::into);
            let sink = LogSink {
                callback: cb.and_then(|c| c.logger),
                env: cb.map_or(std::ptr::null_mut(), |c| c.component_environment),
                instance_name: name,
                category_names: STANDARD_CATEGORIES
                    .iter()
                    .map(|(n, _)| CString::new(*n).unwrap_or_default())
                    .collect(),
                mask: 0,
            };
            sink.send(
                Category::FATAL,
                Fmi2Status::Fatal,
                format_args!("fmi2Instantiate: internal error (panic): {msg}"),
            );
        }));
        std::ptr::null_mut()
    })
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` NULL or from [`instantiate`], not used afterwards.
pub unsafe fn free_instance<M: Model>(c: Fmi2Component) {
    let Some(inst) = (unsafe { instance::<M>(c) }) else {
        return;
    };
    if inst.enter(crate::state::Func::FreeInstance).is_err() {
        return;
    }
    inst.magic = 0;
    // SAFETY: c came from Box::into_raw; the magic is cleared so a second free is refused.
    let b = unsafe { Box::from_raw(c as *mut Instance<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || drop(b)));
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `categories` NULL or `n` valid string pointers.
pub unsafe fn set_debug_logging<M: Model>(
    c: Fmi2Component,
    on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SetDebugLogging, |inst| {
            let Some(list) = slice(categories, n) else {
                return Err(null_arg(inst, Func::SetDebugLogging, "categories", n));
            };
            let mut names = Vec::with_capacity(n);
            for &p in list {
                match opt_str(p) {
                    Some(s) => names.push(s),
                    None => return Err(null_arg(inst, Func::SetDebugLogging, "categories[i]", n)),
                }
            }
            inst.set_debug_logging(on != FMI2_FALSE, &names)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn setup_experiment<M: Model>(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start: f64,
    stop_defined: Fmi2Boolean,
    stop: f64,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SetupExperiment, |inst| {
            inst.setup_experiment(start, (stop_defined != FMI2_FALSE).then_some(stop))
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn enter_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::EnterInitializationMode, |i| {
            i.enter_initialization_mode()
        })
    }
}

/// `fmi2ExitInitializationMode`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn exit_initialization_mode<M: Model>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::ExitInitializationMode, |i| {
            i.exit_initialization_mode()
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn terminate<M: Model>(c: Fmi2Component) -> Fmi2Status {
    unsafe { with::<M>(c, Func::Terminate, |i| i.terminate()) }
}

/// `fmi2Reset`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn reset<M: Model>(c: Fmi2Component) -> Fmi2Status {
    unsafe { with::<M>(c, Func::Reset, |i| i.reset()) }
}

macro_rules! getter {
    ($(#[$doc:meta])* $fn:ident, $func:ident, $method:ident, $t:ty) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` NULL or arrays of `nvr` elements.
        pub unsafe fn $fn<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *mut $t) -> Fmi2Status {
            unsafe {
                with::<M>(c, Func::$func, |inst| {
                    let Some(vrs) = slice(vr, nvr) else { return Err(null_arg(inst, Func::$func, "vr", nvr)) };
                    let Some(out) = slice_mut(value, nvr) else { return Err(null_arg(inst, Func::$func, "value", nvr)) };
                    inst.$method(vrs, out)
                })
            }
        }
    };
}

macro_rules! setter {
    ($(#[$doc:meta])* $fn:ident, $func:ident, $method:ident, $t:ty) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` NULL or arrays of `nvr` elements.
        pub unsafe fn $fn<M: Model>(c: Fmi2Component, vr: *const Fmi2ValueReference, nvr: usize, value: *const $t) -> Fmi2Status {
            unsafe {
                with::<M>(c, Func::$func, |inst| {
                    let Some(vrs) = slice(vr, nvr) else { return Err(null_arg(inst, Func::$func, "vr", nvr)) };
                    let Some(vals) = slice(value, nvr) else { return Err(null_arg(inst, Func::$func, "value", nvr)) };
                    inst.$method(vrs, vals)
                })
            }
        }
    };
}

getter!(/// `fmi2GetReal`.
    get_real, GetReal, get_real, f64);
getter!(/// `fmi2GetInteger`.
    get_integer, GetInteger, get_integer, i32);
getter!(/// `fmi2GetBoolean`.
    get_boolean, GetBoolean, get_boolean, i32);
setter!(/// `fmi2SetReal`.
    set_real, SetReal, set_real, f64);
setter!(/// `fmi2SetInteger`.
    set_integer, SetInteger, set_integer, i32);
setter!(/// `fmi2SetBoolean`.
    set_boolean, SetBoolean, set_boolean, i32);

/// `fmi2GetString`.
///
/// # Safety
/// `vr` and `value` NULL or arrays of `nvr` elements.
pub unsafe fn get_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetString, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return Err(null_arg(inst, Func::GetString, "vr", nvr));
            };
            let Some(out) = slice_mut(value, nvr) else {
                return Err(null_arg(inst, Func::GetString, "value", nvr));
            };
            let ptrs = inst.get_string(vrs)?;
            out.copy_from_slice(&ptrs);
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SetString`.
///
/// # Safety
/// `vr` and `value` NULL or arrays of `nvr` elements; strings NUL-terminated.
pub unsafe fn set_string<M: Model>(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SetString, |inst| {
            let Some(vrs) = slice(vr, nvr) else {
                return Err(null_arg(inst, Func::SetString, "vr", nvr));
            };
            let Some(vals) = slice(value, nvr) else {
                return Err(null_arg(inst, Func::SetString, "value", nvr));
            };
            let mut strs = Vec::with_capacity(nvr);
            for &p in vals {
                match opt_str(p).map(|s| s.to_str()) {
                    Some(Ok(s)) => strs.push(s),
                    Some(Err(_)) => {
                        return Err(inst.error(Func::SetString, format_args!("value is not UTF-8")));
                    }
                    None => return Err(null_arg(inst, Func::SetString, "value[i]", nvr)),
                }
            }
            inst.set_string(vrs, &strs)
        })
    }
}

/// `fmi2GetFMUstate`.
///
/// # Safety
/// `state` NULL or a valid pointer to an `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetFMUstate, |inst| {
            inst.enter(Func::GetFMUstate)?;
            let Some(slot) = state.as_mut() else {
                return Err(null_arg(inst, Func::GetFMUstate, "FMUstate", 1));
            };
            let snap = inst.sim.clone();
            *slot = inst.store_state(*slot, snap);
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SetFMUstate`.
///
/// # Safety
/// `c` as in `with`; `state` is checked against the states this instance handed out.
pub unsafe fn set_fmu_state<M: Model>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SetFMUstate, |inst| {
            inst.enter(Func::SetFMUstate)?;
            let Some(i) = inst.find_state(state) else {
                return Err(inst.error(
                    Func::SetFMUstate,
                    format_args!("FMUstate {state:p} was not created by this instance"),
                ));
            };
            inst.sim = (*inst.states[i]).clone();
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2FreeFMUstate`.
///
/// # Safety
/// `state` NULL or a valid pointer to an `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: Model>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::FreeFMUstate, |inst| {
            inst.enter(Func::FreeFMUstate)?;
            let Some(slot) = state.as_mut() else {
                return Err(null_arg(inst, Func::FreeFMUstate, "FMUstate", 1));
            };
            if slot.is_null() {
                return Ok(Fmi2Status::Ok);
            }
            let Some(i) = inst.find_state(*slot) else {
                let p = *slot;
                return Err(inst.error(
                    Func::FreeFMUstate,
                    format_args!("FMUstate {p:p} was not created by this instance"),
                ));
            };
            inst.states.swap_remove(i);
            *slot = std::ptr::null_mut();
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `size` NULL or valid.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SerializedFMUstateSize, |inst| {
            inst.enter(Func::SerializedFMUstateSize)?;
            let Some(out) = size.as_mut() else {
                return Err(null_arg(inst, Func::SerializedFMUstateSize, "size", 1));
            };
            let Some(i) = inst.find_state(state) else {
                return Err(inst.error(
                    Func::SerializedFMUstateSize,
                    format_args!("FMUstate {state:p} was not created by this instance"),
                ));
            };
            *out = inst.serialize_state(i).len();
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2SerializeFMUstate`.
///
/// # Safety
/// `bytes` NULL or `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::SerializeFMUstate, |inst| {
            inst.enter(Func::SerializeFMUstate)?;
            let Some(i) = inst.find_state(state) else {
                return Err(inst.error(
                    Func::SerializeFMUstate,
                    format_args!("FMUstate {state:p} was not created by this instance"),
                ));
            };
            let data = inst.serialize_state(i);
            if size < data.len() {
                return Err(inst.error(
                    Func::SerializeFMUstate,
                    format_args!(
                        "size = {size} is smaller than the serialized state ({} bytes)",
                        data.len()
                    ),
                ));
            }
            let Some(out) = slice_mut(bytes as *mut u8, data.len()) else {
                return Err(null_arg(
                    inst,
                    Func::SerializeFMUstate,
                    "serializedState",
                    size,
                ));
            };
            out.copy_from_slice(&data);
            Ok(Fmi2Status::Ok)
        })
    }
}

/// `fmi2DeSerializeFMUstate`.
///
/// # Safety
/// `bytes` NULL or `size` readable bytes; `state` NULL or valid.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::DeSerializeFMUstate, |inst| {
            inst.enter(Func::DeSerializeFMUstate)?;
            let Some(slot) = state.as_mut() else {
                return Err(null_arg(inst, Func::DeSerializeFMUstate, "FMUstate", 1));
            };
            let Some(data) = slice(bytes as *const u8, size) else {
                return Err(null_arg(
                    inst,
                    Func::DeSerializeFMUstate,
                    "serializedState",
                    size,
                ));
            };
            match inst.deserialize_state(data) {
                Ok(sim) => {
                    *slot = inst.store_state(*slot, sim);
                    Ok(Fmi2Status::Ok)
                }
                Err(e) => Err(inst.error(
                    Func::DeSerializeFMUstate,
                    format_args!("{size} bytes rejected: {e}"),
                )),
            }
        })
    }
}

/// An optional capability this FMU does not declare: an error naming the flag.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn unsupported<M: Model>(
    c: Fmi2Component,
    func: Func,
    flag: &'static str,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, func, |inst| {
            inst.enter(func)?;
            Err(inst.error(func, format_args!("not supported: the FMU declares {flag}")))
        })
    }
}

/// `fmi2DoStep`.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn do_step<M: Model>(
    c: Fmi2Component,
    current: f64,
    h: f64,
    _no_prior: Fmi2Boolean,
) -> Fmi2Status {
    unsafe { with::<M>(c, Func::DoStep, |inst| inst.do_step(current, h)) }
}

/// `fmi2CancelStep`: steps are synchronous, there is never one to cancel.
///
/// # Safety
/// `c` as in `with`.
pub unsafe fn cancel_step<M: Model>(c: Fmi2Component) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::CancelStep, |inst| {
            if inst.state() == crate::state::State::Fatal {
                return Err(Fmi2Status::Error); // after fmi2Fatal nothing is logged any more
            }
            Err(inst.error(
                Func::CancelStep,
                format_args!("not supported: the FMU declares canRunAsynchronuously=\"false\", no step is ever in progress"),
            ))
        })
    }
}

fn status_kind_name(kind: Fmi2StatusKind) -> &'static str {
    match kind {
        FMI2_DO_STEP_STATUS => "fmi2DoStepStatus",
        FMI2_PENDING_STATUS => "fmi2PendingStatus",
        FMI2_LAST_SUCCESSFUL_TIME => "fmi2LastSuccessfulTime",
        FMI2_TERMINATED => "fmi2Terminated",
        _ => "an unknown status kind",
    }
}

fn discard_kind<M: Model>(inst: &mut Instance<M>, func: Func, kind: Fmi2StatusKind) -> Outcome {
    inst.sink.send(
        Category::WARNING,
        Fmi2Status::Discard,
        format_args!(
            "{}: {} ({kind}) is not provided by this function",
            func.name(),
            status_kind_name(kind)
        ),
    );
    Ok(Fmi2Status::Discard)
}

/// `fmi2GetStatus`: `fmi2DoStepStatus` is the status of the last step.
///
/// # Safety
/// `value` NULL or valid.
pub unsafe fn get_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut i32,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetStatus, |inst| {
            inst.enter(Func::GetStatus)?;
            let Some(out) = value.as_mut() else {
                return Err(null_arg(inst, Func::GetStatus, "value", 1));
            };
            if kind == FMI2_DO_STEP_STATUS {
                *out = inst.sim.last_step_status as i32;
                Ok(Fmi2Status::Ok)
            } else {
                discard_kind(inst, Func::GetStatus, kind)
            }
        })
    }
}

/// `fmi2GetRealStatus`: `fmi2LastSuccessfulTime`.
///
/// # Safety
/// `value` NULL or valid.
pub unsafe fn get_real_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut f64,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetRealStatus, |inst| {
            inst.enter(Func::GetRealStatus)?;
            let Some(out) = value.as_mut() else {
                return Err(null_arg(inst, Func::GetRealStatus, "value", 1));
            };
            if kind == FMI2_LAST_SUCCESSFUL_TIME {
                *out = inst.time();
                Ok(Fmi2Status::Ok)
            } else {
                discard_kind(inst, Func::GetRealStatus, kind)
            }
        })
    }
}

/// `fmi2GetIntegerStatus`: no Integer status kind exists in FMI 2.0.
///
/// # Safety
/// `value` NULL or valid.
pub unsafe fn get_integer_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    _value: *mut i32,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetIntegerStatus, |inst| {
            inst.enter(Func::GetIntegerStatus)?;
            discard_kind(inst, Func::GetIntegerStatus, kind)
        })
    }
}

/// `fmi2GetBooleanStatus`: `fmi2Terminated` (the models never ask to end the simulation).
///
/// # Safety
/// `value` NULL or valid.
pub unsafe fn get_boolean_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetBooleanStatus, |inst| {
            inst.enter(Func::GetBooleanStatus)?;
            let Some(out) = value.as_mut() else {
                return Err(null_arg(inst, Func::GetBooleanStatus, "value", 1));
            };
            if kind == FMI2_TERMINATED {
                *out = FMI2_FALSE;
                Ok(Fmi2Status::Ok)
            } else {
                discard_kind(inst, Func::GetBooleanStatus, kind)
            }
        })
    }
}

/// `fmi2GetStringStatus`: `fmi2PendingStatus` never applies (no asynchronous steps).
///
/// # Safety
/// `value` NULL or valid.
pub unsafe fn get_string_status<M: Model>(
    c: Fmi2Component,
    kind: Fmi2StatusKind,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    unsafe {
        with::<M>(c, Func::GetStringStatus, |inst| {
            inst.enter(Func::GetStringStatus)?;
            discard_kind(inst, Func::GetStringStatus, kind)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::resource_dir;
    use std::path::PathBuf;

    #[test]
    fn file_uris() {
        assert_eq!(
            resource_dir("file:///tmp/a%20b/resources"),
            Some(PathBuf::from("/tmp/a b/resources"))
        );
        assert_eq!(resource_dir("file:/tmp/x"), Some(PathBuf::from("/tmp/x")));
        assert_eq!(
            resource_dir("file://localhost/tmp/x"),
            Some(PathBuf::from("/tmp/x"))
        );
        assert_eq!(resource_dir("http://example/x"), None);
        assert_eq!(
            resource_dir("file:///tmp/100%"),
            Some(PathBuf::from("/tmp/100%"))
        );
    }
}
