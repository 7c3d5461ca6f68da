//! Panics inside model calls (issue 6, item 6), through the exported `extern "C"` functions that
//! `export_fmu!` generates, here for a test-only model in this test binary (the shipped FMUs
//! have no way to panic on purpose, and get none): the call returns `fmi2Fatal`, the panic
//! message is logged under `logStatusFatal`, the process lives on (a panic unwinding out of an
//! `extern "C"` function would abort it, and this test with it), other instances are unaffected,
//! and afterwards every function but `fmi2FreeInstance` returns `fmi2Error` without logging again.
//! This is also the fatal row of the state table that conformance/tests/states.rs checks on the
//! built libraries for the other states.

use fmi2::ffi::*;
use fmi2::{
    DefaultExperiment, InstanceContext, Logger, Model, ModelError, ModelInfo, Shape, Table,
    Variable,
};
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::{Mutex, Once};

/// Where the test-only model panics: 0 nowhere, 1 in `step`, 2 in `initialize`, 3 in `step`
/// with a non-string payload, 4 in serializing its state.
#[derive(Clone, Debug, Deserialize)]
struct Bomb {
    fuse: i32,
    u: f64,
    x: f64,
}

impl Serialize for Bomb {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        if self.fuse == 4 {
            panic!("test-only panic: serializing the state");
        }
        (self.fuse, self.u, self.x).serialize(s)
    }
}

impl Model for Bomb {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Bomb",
            model_identifier: "Bomb",
            description: "panics on request",
            author: "",
            version: "1",
            license: "MIT",
            units: vec![],
            enumerations: vec![],
            log_categories: vec![],
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 1.0,
                step_size: 1e-3,
            },
            documentation: "",
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        let mut t = Table::new();
        t.integer("fuse", Shape::Scalar, "where to panic", |m: &Bomb, _| {
            m.fuse
        })
        .input(|m, _, x| m.fuse = x); // vr 1
        t.real("u", Shape::Scalar, "input", |m: &Bomb, _| m.u)
            .input(|m, _, x| m.u = x); // 2
        t.real("x", Shape::Scalar, "output", |m: &Bomb, _| m.x)
            .output(); // 3
        t.build()
    }

    fn new(ctx: &InstanceContext) -> Self {
        if ctx.instance_name == "panic in new" {
            panic!("test-only panic: in Model::new");
        }
        Bomb {
            fuse: 0,
            u: 0.0,
            x: 0.0,
        }
    }

    fn fixed_step(&self) -> f64 {
        1e-3
    }

    fn initialize(&mut self, _t: f64, _log: &mut Logger<'_>) -> Result<(), ModelError> {
        if self.fuse == 2 {
            panic!("test-only panic: initialize with fuse = {}", self.fuse);
        }
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64, _log: &mut Logger<'_>) -> Result<(), ModelError> {
        match self.fuse {
            1 => panic!("test-only panic: step at t = {t}"),
            3 => std::panic::panic_any(42_u32),
            _ => {}
        }
        self.x += h * self.u;
        Ok(())
    }
}

// The exported symbols, as in a shipped FMU's cdylib.
fmi2::export_fmu!(Bomb);
use __fmi2_exports::*;

/// The intentional panics of this file print nothing; any other panic (a failed assertion)
/// goes to the default hook.
fn quiet_test_panics() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let default = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let intended = info
                .payload()
                .downcast_ref::<String>()
                .map(|s| s.starts_with("test-only panic"))
                .or_else(|| {
                    info.payload()
                        .downcast_ref::<&str>()
                        .map(|s| s.starts_with("test-only panic"))
                })
                .unwrap_or(info.payload().downcast_ref::<u32>() == Some(&42));
            if !intended {
                default(info);
            }
        }));
    });
}

type Log = Mutex<Vec<(c_int, String, String)>>;

/// The layer passes no variadic arguments, so a non-variadic function receives them correctly
/// (as in tests/abi.rs).
unsafe extern "C" fn capture(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    cat: *const c_char,
    msg: *const c_char,
) {
    // SAFETY: env is the Log of the instance; the strings are NUL-terminated.
    let (log, cat, msg) = unsafe {
        (
            &*(env as *const Log),
            CStr::from_ptr(cat).to_string_lossy().into_owned(),
            CStr::from_ptr(msg).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push((status, cat, msg));
}

struct Fmu {
    c: Fmi2Component,
    log: Box<Log>,
    _cb: Box<Fmi2CallbackFunctions>,
}

impl Fmu {
    fn instantiate(name: &str) -> Fmu {
        quiet_test_panics();
        let log: Box<Log> = Box::default();
        // SAFETY: see `capture`.
        let logger: CallbackLogger =
            unsafe { std::mem::transmute(capture as unsafe extern "C" fn(_, _, _, _, _)) };
        let cb = Box::new(Fmi2CallbackFunctions::new(
            logger,
            &*log as *const Log as *mut c_void,
        ));
        let name = CString::new(name).unwrap();
        let guid = CString::new(fmi2::guid::guid::<Bomb>()).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                null(),
                &*cb,
                0,
                0,
            )
        };
        Fmu { c, log, _cb: cb }
    }

    fn initialized(fuse: i32) -> Fmu {
        let f = Fmu::instantiate("bomb");
        assert!(!f.c.is_null());
        // SAFETY: a live instance, one-element arrays.
        unsafe {
            assert_eq!(fmi2SetInteger(f.c, &1, 1, &fuse), Fmi2Status::Ok);
            if fuse == 2 {
                return f;
            }
            assert_eq!(
                fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0),
                Fmi2Status::Ok
            );
            assert_eq!(fmi2EnterInitializationMode(f.c), Fmi2Status::Ok);
            assert_eq!(fmi2ExitInitializationMode(f.c), Fmi2Status::Ok);
        }
        f
    }

    fn messages(&self) -> Vec<(c_int, String, String)> {
        self.log.lock().unwrap().clone()
    }

    fn step(&self, t: f64) -> Fmi2Status {
        // SAFETY: a live instance.
        unsafe { fmi2DoStep(self.c, t, 1e-3, 1) }
    }

    /// The last message must be the fatal one, containing `text`.
    fn assert_fatal_logged(&self, func: &str, text: &str) {
        let (status, cat, msg) = self.messages().pop().expect("a message");
        assert_eq!(
            (status, cat.as_str()),
            (Fmi2Status::Fatal as c_int, "logStatusFatal")
        );
        assert!(
            msg.contains(func) && msg.contains("internal error (panic)") && msg.contains(text),
            "{msg}"
        );
    }

    /// Every function but fmi2FreeInstance, with valid arguments: fmi2Error, nothing logged.
    fn assert_only_free_is_left(&self) {
        let c = self.c;
        let n_before = self.messages().len();
        let vr = [2u32];
        let mut r = [0.0];
        let mut i = [0 as c_int];
        let mut s: [Fmi2String; 1] = [null()];
        let mut st: Fmi2FmuState = null_mut();
        let mut n = 0usize;
        let mut buf = [0 as c_char; 64];
        // SAFETY: a live instance; arrays of the element counts passed.
        let statuses = unsafe {
            [
                fmi2SetDebugLogging(c, 1, 0, null()),
                fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                fmi2EnterInitializationMode(c),
                fmi2ExitInitializationMode(c),
                fmi2Terminate(c),
                fmi2Reset(c),
                fmi2GetReal(c, vr.as_ptr(), 1, r.as_mut_ptr()),
                fmi2GetInteger(c, [1].as_ptr(), 1, i.as_mut_ptr()),
                fmi2GetBoolean(c, null(), 0, null_mut()),
                fmi2GetString(c, null(), 0, s.as_mut_ptr()),
                fmi2SetReal(c, vr.as_ptr(), 1, r.as_ptr()),
                fmi2SetInteger(c, [1].as_ptr(), 1, [0].as_ptr()),
                fmi2SetBoolean(c, null(), 0, null()),
                fmi2SetString(c, null(), 0, null()),
                fmi2GetFMUstate(c, &mut st),
                fmi2SetFMUstate(c, st),
                fmi2FreeFMUstate(c, &mut st),
                fmi2SerializedFMUstateSize(c, st, &mut n),
                fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), 64),
                fmi2DeSerializeFMUstate(c, buf.as_ptr(), 64, &mut st),
                fmi2GetDirectionalDerivative(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    r.as_ptr(),
                    r.as_mut_ptr(),
                ),
                fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_ptr()),
                fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_mut_ptr()),
                fmi2DoStep(c, 0.0, 1e-3, 1),
                fmi2CancelStep(c),
                fmi2GetStatus(c, FMI2_DO_STEP_STATUS, &mut Fmi2Status::Ok),
                fmi2GetRealStatus(c, FMI2_LAST_SUCCESSFUL_TIME, r.as_mut_ptr()),
                fmi2GetIntegerStatus(c, FMI2_DO_STEP_STATUS, i.as_mut_ptr()),
                fmi2GetBooleanStatus(c, FMI2_TERMINATED, i.as_mut_ptr()),
                fmi2GetStringStatus(c, FMI2_PENDING_STATUS, s.as_mut_ptr()),
            ]
        };
        // 34 functions: these 30, fmi2FreeInstance, and the three that take no instance.
        assert_eq!(statuses.len(), 30);
        for (k, s) in statuses.iter().enumerate() {
            assert_eq!(*s, Fmi2Status::Error, "function {k} after fmi2Fatal");
        }
        assert!(st.is_null(), "no FMU state handed out after fmi2Fatal");
        assert_eq!(
            self.messages().len(),
            n_before,
            "nothing more is logged after fmi2Fatal: {:?}",
            &self.messages()[n_before..]
        );
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: c came from fmi2Instantiate (or is NULL); fmi2FreeInstance is allowed in
        // every state, Fatal included.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

#[test]
fn a_panic_in_a_step_is_fatal_with_its_message_and_the_process_lives_on() {
    let bystander = Fmu::initialized(0);
    let f = Fmu::initialized(1);
    assert_eq!(bystander.step(0.0), Fmi2Status::Ok);
    assert_eq!(f.step(0.0), Fmi2Status::Fatal);
    f.assert_fatal_logged("fmi2DoStep", "test-only panic: step at t = 0");
    f.assert_only_free_is_left();
    // The process is alive and the other instance carries on; new instances work.
    assert_eq!(bystander.step(1e-3), Fmi2Status::Ok);
    assert!(
        bystander.messages().is_empty(),
        "{:?}",
        bystander.messages()
    );
    drop(f); // fmi2FreeInstance in state Fatal
    let g = Fmu::initialized(0);
    for k in 0..10 {
        assert_eq!(g.step(k as f64 * 1e-3), Fmi2Status::Ok);
    }
}

#[test]
fn a_panic_in_initialize_is_fatal() {
    let f = Fmu::initialized(2);
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(
            fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0),
            Fmi2Status::Ok
        );
        assert_eq!(fmi2EnterInitializationMode(f.c), Fmi2Status::Ok);
        assert_eq!(fmi2ExitInitializationMode(f.c), Fmi2Status::Fatal);
    }
    f.assert_fatal_logged(
        "fmi2ExitInitializationMode",
        "test-only panic: initialize with fuse = 2",
    );
    f.assert_only_free_is_left();
}

#[test]
fn a_panic_with_a_payload_that_is_no_string_is_fatal_too() {
    let f = Fmu::initialized(3);
    assert_eq!(f.step(0.0), Fmi2Status::Fatal);
    f.assert_fatal_logged("fmi2DoStep", "unknown panic payload");
    f.assert_only_free_is_left();
}

#[test]
fn a_panic_while_serializing_the_state_is_fatal() {
    let f = Fmu::initialized(0);
    // SAFETY: a live instance; one-element arrays; a valid slot.
    unsafe {
        assert_eq!(fmi2SetInteger(f.c, &1, 1, &4), Fmi2Status::Ok);
        let mut st: Fmi2FmuState = null_mut();
        assert_eq!(fmi2GetFMUstate(f.c, &mut st), Fmi2Status::Ok);
        let mut n = 0usize;
        assert_eq!(
            fmi2SerializedFMUstateSize(f.c, st, &mut n),
            Fmi2Status::Fatal
        );
    }
    f.assert_fatal_logged(
        "fmi2SerializedFMUstateSize",
        "test-only panic: serializing the state",
    );
    f.assert_only_free_is_left();
}

#[test]
fn a_panic_in_instantiate_gives_null_and_a_logged_message() {
    let f = Fmu::instantiate("panic in new");
    assert!(f.c.is_null());
    let (status, cat, msg) = f
        .messages()
        .pop()
        .expect("fmi2Instantiate logged the panic");
    assert_eq!(
        (status, cat.as_str()),
        (Fmi2Status::Fatal as c_int, "logStatusFatal")
    );
    assert!(
        msg.contains("fmi2Instantiate")
            && msg.contains("internal error (panic)")
            && msg.contains("test-only panic: in Model::new"),
        "{msg}"
    );
    // And the next instantiation works.
    let g = Fmu::initialized(0);
    assert_eq!(g.step(0.0), Fmi2Status::Ok);
}
