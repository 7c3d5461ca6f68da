//! The built `ManipulatorPlant` shared library, loaded as an importer loads it (dlopen, dlsym by
//! name, calls through C function pointers): every FMI 2.0 Co-Simulation symbol is exported,
//! illegal calls and bad arguments are errors with a message, a normal run works.
//!
//! The library is the one `cargo build-fmu` packages: `<target>/fmu/release/libmanipulator_plant.so`,
//! built here with the same cargo command (a no-op when it is up to date), so this test never
//! checks a stale library. The test binary links the plant's rlib only for its variable table
//! and GUID; every FMI call goes through the library's handle.

use fmi2::Model;
use fmi2::ffi::{
    CallbackLogger, FMI2_COSIMULATION, FMI2_FALSE, FMI2_MODEL_EXCHANGE, FMI2_TRUE, Fmi2Boolean,
    Fmi2CallbackFunctions, Fmi2Component, Fmi2String, Fmi2Type,
};
use libloading::Library;
use manipulator_plant::Plant;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::PathBuf;
use std::process::Command;
use std::ptr::{null, null_mut};
use std::sync::{Mutex, OnceLock};

const OK: c_int = 0;
const WARNING: c_int = 1;
const ERROR: c_int = 3;

/// The FMI 2.0 functions of Co-Simulation: the 25 common ones, then the 9 of CS.
use fmi2::ffi::FUNCTIONS;

// ---- the library ------------------------------------------------------------------------------

/// Build (or find up to date) the cdylib exactly as `cargo build-fmu` does, and return its path.
fn build_library() -> PathBuf {
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("fmus/plant/ is two levels down")
        .to_path_buf();
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => workspace.join(d), // join keeps an absolute path as it is
        None => workspace.join("target"),
    }
    .join("fmu");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args(["build", "--release", "--lib", "-p", "manipulator-plant"])
        .args(["--features", "fmu-exports", "--target-dir"])
        .arg(&target)
        .current_dir(&workspace)
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the plant's cdylib failed");
    let so = target.join("release/libmanipulator_plant.so");
    assert!(so.is_file(), "{} missing after the build", so.display());
    so
}

type Instantiate = unsafe extern "C" fn(
    Fmi2String,
    Fmi2Type,
    Fmi2String,
    Fmi2String,
    *const Fmi2CallbackFunctions,
    Fmi2Boolean,
    Fmi2Boolean,
) -> Fmi2Component;
type FreeInstance = unsafe extern "C" fn(Fmi2Component);
type SetupExperiment =
    unsafe extern "C" fn(Fmi2Component, Fmi2Boolean, f64, f64, Fmi2Boolean, f64) -> c_int;
type Call = unsafe extern "C" fn(Fmi2Component) -> c_int;
type GetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *mut f64) -> c_int;
type SetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *const f64) -> c_int;
type DoStep = unsafe extern "C" fn(Fmi2Component, f64, f64, Fmi2Boolean) -> c_int;
type Text = unsafe extern "C" fn() -> *const c_char;

/// The functions the tests call, resolved through the library's handle.
struct Api {
    lib: Library,
    get_version: Text,
    get_types_platform: Text,
    instantiate: Instantiate,
    free_instance: FreeInstance,
    setup_experiment: SetupExperiment,
    enter_initialization_mode: Call,
    exit_initialization_mode: Call,
    terminate: Call,
    reset: Call,
    get_real: GetReal,
    set_real: SetReal,
    do_step: DoStep,
}

/// The library, loaded once for the whole test binary and never unloaded.
fn api() -> &'static Api {
    static API: OnceLock<Api> = OnceLock::new();
    API.get_or_init(|| {
        let path = build_library();
        // SAFETY: loading our own library; its initializers do nothing unusual.
        let lib = unsafe { Library::new(&path) }
            .unwrap_or_else(|e| panic!("dlopen {}: {e}", path.display()));
        // SAFETY: each symbol has the C type of the FMI 2.0 headers it is cast to; the pointers
        // stay valid because the library is kept in the same static, never closed.
        unsafe {
            macro_rules! sym {
                ($name:literal) => {
                    *lib.get($name).unwrap_or_else(|e| panic!("{}: {e}", $name))
                };
            }
            Api {
                get_version: sym!("fmi2GetVersion"),
                get_types_platform: sym!("fmi2GetTypesPlatform"),
                instantiate: sym!("fmi2Instantiate"),
                free_instance: sym!("fmi2FreeInstance"),
                setup_experiment: sym!("fmi2SetupExperiment"),
                enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
                exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
                terminate: sym!("fmi2Terminate"),
                reset: sym!("fmi2Reset"),
                get_real: sym!("fmi2GetReal"),
                set_real: sym!("fmi2SetReal"),
                do_step: sym!("fmi2DoStep"),
                lib,
            }
        }
    })
}

/// Value reference of the plant's variable `name`, from the variable table the library was
/// built from.
fn vr(name: &str) -> u32 {
    Plant::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
        .0
}

// ---- a capturing logger ------------------------------------------------------------------------

type Messages = Mutex<Vec<(c_int, String, String)>>;

/// The FMU calls `logger(env, instanceName, status, category, message)` and never passes
/// variadic arguments (it formats the message itself), so this non-variadic function, transmuted
/// to the variadic `fmi2CallbackLogger`, receives its arguments correctly on the x86_64 and
/// aarch64 SysV calling conventions (as in crates/fmi2/tests/abi.rs).
unsafe extern "C" fn capture(
    env: *mut c_void,
    _instance_name: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: env is the Messages the instance was created with; the strings are NUL-terminated.
    let (log, category, message) = unsafe {
        (
            &*(env as *const Messages),
            CStr::from_ptr(category).to_string_lossy().into_owned(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push((status, category, message));
}

/// An instance of the plant with its own log; freed on drop.
struct Fmu {
    c: Fmi2Component,
    log: Box<Messages>,
    _callbacks: Box<Fmi2CallbackFunctions>,
}

impl Fmu {
    fn instantiate(guid: &str, fmu_type: Fmi2Type) -> Fmu {
        let log: Box<Messages> = Box::default();
        // SAFETY: see `capture`.
        let logger: CallbackLogger =
            unsafe { std::mem::transmute(capture as unsafe extern "C" fn(_, _, _, _, _)) };
        let callbacks = Box::new(Fmi2CallbackFunctions::new(
            logger,
            &*log as *const Messages as *mut c_void,
        ));
        let guid = CString::new(guid).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance (both in the Fmu).
        let c = unsafe {
            (api().instantiate)(
                c"plant".as_ptr(),
                fmu_type,
                guid.as_ptr(),
                c"file:///tmp/resources".as_ptr(),
                &*callbacks,
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        Fmu {
            c,
            log,
            _callbacks: callbacks,
        }
    }

    fn new() -> Fmu {
        let f = Fmu::instantiate(&fmi2::guid::guid::<Plant>(), FMI2_COSIMULATION);
        assert!(!f.c.is_null(), "{:?}", f.messages());
        f
    }

    fn initialized() -> Fmu {
        let f = Fmu::new();
        assert_eq!(f.setup(), OK);
        assert_eq!(f.call(api().enter_initialization_mode), OK);
        assert_eq!(
            f.call(api().exit_initialization_mode),
            OK,
            "{:?}",
            f.messages()
        );
        f
    }

    fn setup(&self) -> c_int {
        unsafe { (api().setup_experiment)(self.c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) }
    }

    fn call(&self, f: Call) -> c_int {
        unsafe { f(self.c) }
    }

    fn step(&self, t: f64, h: f64) -> c_int {
        unsafe { (api().do_step)(self.c, t, h, FMI2_TRUE) }
    }

    fn get(&self, names: &[&str]) -> (c_int, Vec<f64>) {
        let vrs: Vec<u32> = names.iter().map(|n| vr(n)).collect();
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe { (api().get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    fn set(&self, name: &str, x: f64) -> c_int {
        let r = vr(name);
        unsafe { (api().set_real)(self.c, &r, 1, &x) }
    }

    fn messages(&self) -> Vec<(c_int, String, String)> {
        self.log.lock().unwrap().clone()
    }

    /// The last message, which must be an error under logStatusError.
    fn last_error(&self) -> String {
        let (status, category, message) = self.messages().pop().expect("a message was logged");
        assert_eq!((status, category.as_str()), (ERROR, "logStatusError"));
        message
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate (or is NULL, which the FMU ignores).
        unsafe { (api().free_instance)(self.c) }
    }
}

// ---- tests -----------------------------------------------------------------------------------

#[test]
fn every_fmi2_cosimulation_function_is_exported() {
    let api = api();
    let missing: Vec<&str> = FUNCTIONS
        .iter()
        .copied()
        // SAFETY: only resolved, never called with this type.
        .filter(|name| unsafe { api.lib.get::<unsafe extern "C" fn()>(*name) }.is_err())
        .collect();
    assert!(missing.is_empty(), "not exported: {missing:?}");
    let text = |f: Text| unsafe { CStr::from_ptr(f()) }.to_str().unwrap().to_owned();
    assert_eq!(text(api.get_version), "2.0");
    assert_eq!(text(api.get_types_platform), "default");
}

#[test]
fn instantiate_checks_the_guid_and_the_fmu_type() {
    let f = Fmu::instantiate("{00000000-0000-0000-0000-000000000000}", FMI2_COSIMULATION);
    assert!(f.c.is_null());
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2Instantiate") && msg.contains("{00000000-0000"),
        "{msg}"
    );
    let f = Fmu::instantiate(&fmi2::guid::guid::<Plant>(), FMI2_MODEL_EXCHANGE);
    assert!(f.c.is_null());
    assert!(
        f.last_error().contains("Co-Simulation"),
        "{:?}",
        f.messages()
    );
}

#[test]
fn illegal_call_sequences_are_errors_naming_the_function_and_the_state() {
    let f = Fmu::new();
    assert_eq!(f.step(0.0, 1e-3), ERROR);
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2DoStep") && msg.contains("Instantiated"),
        "{msg}"
    );
    // After an error only diagnosis and recovery; fmi2Reset recovers.
    assert_eq!(f.call(api().reset), OK);
    let (s, _) = f.get(&["q[1]"]);
    assert_eq!(s, ERROR, "getReal before initialization");
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2GetReal") && msg.contains("Instantiated"),
        "{msg}"
    );
    assert_eq!(f.call(api().reset), OK);

    assert_eq!(f.setup(), OK);
    assert_eq!(f.call(api().enter_initialization_mode), OK);
    assert_eq!(f.call(api().exit_initialization_mode), OK);
    assert_eq!(f.call(api().exit_initialization_mode), ERROR);
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2ExitInitializationMode") && msg.contains("StepComplete"),
        "{msg}"
    );
    // In state Error now: a step is refused, naming that state.
    assert_eq!(f.step(0.0, 1e-3), ERROR);
    assert!(f.last_error().contains("state Error"));
}

#[test]
fn a_null_instance_is_an_error() {
    let api = api();
    let r = vr("q[1]");
    let mut x = 0.0;
    unsafe {
        assert_eq!((api.do_step)(null_mut(), 0.0, 1e-3, FMI2_TRUE), ERROR);
        assert_eq!((api.get_real)(null_mut(), &r, 1, &mut x), ERROR);
        assert_eq!((api.set_real)(null_mut(), &r, 1, &x), ERROR);
        assert_eq!((api.exit_initialization_mode)(null_mut()), ERROR);
        (api.free_instance)(null_mut()); // ignored
    }
}

#[test]
fn null_arrays_are_fine_with_nvr_0_and_an_error_otherwise() {
    let f = Fmu::initialized();
    let api = api();
    unsafe {
        assert_eq!((api.get_real)(f.c, null(), 0, null_mut()), OK);
        assert_eq!((api.set_real)(f.c, null(), 0, null()), OK);
        assert_eq!((api.get_real)(f.c, null(), 3, null_mut()), ERROR);
    }
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2GetReal") && msg.contains("vr") && msg.contains("NULL"),
        "{msg}"
    );
    // A fresh instance for the value array: the first error left this one in state Error.
    let f = Fmu::initialized();
    let r = vr("dtau[1]");
    assert_eq!(unsafe { (api.set_real)(f.c, &r, 1, null()) }, ERROR);
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2SetReal") && msg.contains("value") && msg.contains("NULL"),
        "{msg}"
    );
}

#[test]
fn an_unknown_value_reference_is_an_error_naming_it() {
    let f = Fmu::initialized();
    let (bad, mut x) = (99_999u32, 0.0);
    assert_eq!(unsafe { (api().get_real)(f.c, &bad, 1, &mut x) }, ERROR);
    let msg = f.last_error();
    assert!(
        msg.contains("fmi2GetReal") && msg.contains("unknown value reference 99999"),
        "{msg}"
    );
}

#[test]
fn a_nan_input_is_a_warning_naming_the_variable() {
    let f = Fmu::initialized();
    assert_eq!(f.set("dtau[2]", f64::NAN), WARNING);
    let (status, category, msg) = f.messages().pop().unwrap();
    assert_eq!((status, category.as_str()), (WARNING, "logStatusWarning"));
    assert!(msg.contains("dtau[2]") && msg.contains("t = 0"), "{msg}");
    assert_eq!(f.step(0.0, 1e-3), OK);
}

#[test]
fn a_normal_run_of_1000_steps() {
    let f = Fmu::initialized();
    for k in 0..1000 {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), OK, "step {k}");
    }
    let names = [
        "q[1]", "q[2]", "q[3]", "qd[1]", "qd[2]", "qd[3]", "tau[1]", "tau[2]", "tau[3]",
    ];
    let (s, x) = f.get(&names);
    assert_eq!(s, OK);
    assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
    // Tracking the reference (the tracking error is measured in tests/python/test_plant.py).
    let (_, q_ref) = f.get(&["q_ref[1]", "q_ref[2]", "q_ref[3]"]);
    for i in 0..3 {
        assert!(
            (x[i] - q_ref[i]).abs() < 0.05,
            "joint {}: {x:?} {q_ref:?}",
            i + 1
        );
    }
    assert_eq!(f.call(api().terminate), OK);
    assert!(f.messages().is_empty(), "{:?}", f.messages());
}
