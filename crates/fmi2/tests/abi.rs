//! The generic FMI layer driven through its C-ABI functions, as an importer would, with a small
//! test model: state machine, argument checks, value checks, time keeping, FMU states, logging
//! and panics.

use fmi2::abi;
use fmi2::ffi::*;
use fmi2::{
    Category, DefaultExperiment, EnumItem, EnumerationType, InstanceContext, Logger, Model,
    ModelError, ModelInfo, Shape, Table, Variable,
};
use serde::{Deserialize, Serialize};
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

/// ẍ = u + k·0 integrated with explicit Euler on 1 ms; enough state to see round trips.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Dummy {
    u: f64,
    k: f64,
    gain: f64,
    flag: bool,
    mode: i32,
    label: String,
    boom: bool,
    x: f64,
    v: f64,
    steps: i32,
}

impl Model for Dummy {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Dummy",
            model_identifier: "Dummy",
            description: "test model",
            author: "",
            version: "1",
            license: "MIT",
            units: vec![],
            enumerations: vec![EnumerationType {
                name: "Mode",
                description: "",
                items: vec![
                    EnumItem {
                        name: "a",
                        value: 1,
                        description: "",
                    },
                    EnumItem {
                        name: "b",
                        value: 2,
                        description: "",
                    },
                ],
            }],
            log_categories: vec![("logFault", "faults")],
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
        t.real("u", Shape::Scalar, "input", |m: &Dummy, _| m.u)
            .input(|m, _, x| m.u = x); // vr 1
        t.real("k", Shape::Scalar, "fixed", |m: &Dummy, _| m.k)
            .parameter(|m, _, x| m.k = x)
            .range(0.0, 10.0); // 2
        t.real("gain", Shape::Scalar, "tunable", |m: &Dummy, _| m.gain)
            .tunable(|m, _, x| m.gain = x); // 3
        t.real("x", Shape::Scalar, "output", |m: &Dummy, _| m.x)
            .output(); // 4
        t.integer("steps", Shape::Scalar, "output", |m: &Dummy, _| m.steps)
            .output(); // 5
        t.boolean("flag", Shape::Scalar, "param", |m: &Dummy, _| m.flag)
            .parameter(|m, _, x| m.flag = x); // 6
        t.enumeration("mode", Shape::Scalar, "Mode", "enum", |m: &Dummy, _| m.mode)
            .parameter(|m, _, x| m.mode = x); // 7
        t.string("label", Shape::Scalar, "string", |m: &Dummy, _| {
            m.label.clone()
        })
        .parameter(|m, _, x| m.label = x.into()); // 8
        t.boolean(
            "boom",
            Shape::Scalar,
            "panics in the next step",
            |m: &Dummy, _| m.boom,
        )
        .input(|m, _, x| m.boom = x); // 9
        t.build()
    }

    fn new(_: &InstanceContext) -> Self {
        Dummy {
            u: 0.0,
            k: 1.0,
            gain: 1.0,
            flag: false,
            mode: 1,
            label: "hi".into(),
            boom: false,
            x: 0.0,
            v: 0.0,
            steps: 0,
        }
    }

    fn fixed_step(&self) -> f64 {
        1e-3
    }

    fn initialize(&mut self, _t: f64, _log: &mut Logger<'_>) -> Result<(), ModelError> {
        if self.k == 7.0 {
            return Err("k = 7 is unlucky".into());
        }
        Ok(())
    }

    fn step(&mut self, _t: f64, h: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        if self.boom {
            panic!("boom at step {}", self.steps);
        }
        self.v += h * self.gain * self.u;
        self.x += h * self.v;
        self.steps += 1;
        log.info(
            Category(Category::FIRST_MODEL),
            format_args!("step {} 100%", self.steps),
        );
        Ok(())
    }
}

// ---- a capturing logger ---------------------------------------------------------------------

struct Log(Mutex<Vec<(i32, String, String)>>);

/// Called by the FMU as `logger(env, name, status, category, message)` with no variadic
/// arguments (the layer never passes any), so a non-variadic function receives them correctly on
/// the C calling conventions of the platforms built here.
unsafe extern "C" fn capture(
    env: *mut c_void,
    _name: *const c_char,
    status: c_int,
    cat: *const c_char,
    msg: *const c_char,
) {
    let log = unsafe { &*(env as *const Log) };
    let cat = unsafe { CStr::from_ptr(cat) }
        .to_string_lossy()
        .into_owned();
    let msg = unsafe { CStr::from_ptr(msg) }
        .to_string_lossy()
        .into_owned();
    log.0.lock().unwrap().push((status, cat, msg));
}

struct Fmu {
    c: Fmi2Component,
    log: Box<Log>,
    _funcs: Box<Fmi2CallbackFunctions>,
}

impl Fmu {
    fn with(
        name: &str,
        guid: &str,
        ty: Fmi2Type,
        logging: bool,
    ) -> (Fmi2Component, Box<Log>, Box<Fmi2CallbackFunctions>) {
        let log = Box::new(Log(Mutex::new(Vec::new())));
        // SAFETY: see `capture`.
        let logger: CallbackLogger =
            unsafe { std::mem::transmute(capture as unsafe extern "C" fn(_, _, _, _, _)) };
        let funcs = Box::new(Fmi2CallbackFunctions::new(
            logger,
            &*log as *const Log as *mut c_void,
        ));
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let c = unsafe {
            abi::instantiate::<Dummy>(
                name.as_ptr(),
                ty,
                guid.as_ptr(),
                c"file:///tmp/r%20s".as_ptr(),
                &*funcs,
                0,
                logging as i32,
            )
        };
        (c, log, funcs)
    }

    fn new() -> Self {
        let (c, log, funcs) = Self::with(
            "dummy",
            &fmi2::guid::guid::<Dummy>(),
            FMI2_COSIMULATION,
            false,
        );
        assert!(!c.is_null());
        Fmu {
            c,
            log,
            _funcs: funcs,
        }
    }

    fn initialized() -> Self {
        let f = Self::new();
        unsafe {
            assert_eq!(
                abi::setup_experiment::<Dummy>(f.c, 0, 0.0, 0.0, 1, 1.0),
                Fmi2Status::Ok
            );
            assert_eq!(abi::enter_initialization_mode::<Dummy>(f.c), Fmi2Status::Ok);
            assert_eq!(abi::exit_initialization_mode::<Dummy>(f.c), Fmi2Status::Ok);
        }
        f
    }

    fn messages(&self) -> Vec<(i32, String, String)> {
        self.log.0.lock().unwrap().clone()
    }

    fn last(&self) -> String {
        self.messages()
            .last()
            .map(|m| m.2.clone())
            .unwrap_or_default()
    }

    fn set_real(&self, vr: u32, x: f64) -> Fmi2Status {
        unsafe { abi::set_real::<Dummy>(self.c, &vr, 1, &x) }
    }

    fn get_real(&self, vr: u32) -> (Fmi2Status, f64) {
        let mut x = f64::NAN;
        let s = unsafe { abi::get_real::<Dummy>(self.c, &vr, 1, &mut x) };
        (s, x)
    }

    fn step(&self, t: f64, h: f64) -> Fmi2Status {
        unsafe { abi::do_step::<Dummy>(self.c, t, h, 1) }
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        unsafe { abi::free_instance::<Dummy>(self.c) }
    }
}

// ---- tests ---------------------------------------------------------------------------------

#[test]
fn a_simple_run() {
    let f = Fmu::initialized();
    assert_eq!(f.set_real(1, 2.0), Fmi2Status::Ok);
    for k in 0..100 {
        assert_eq!(f.step(k as f64 * 1e-3, 1e-3), Fmi2Status::Ok);
    }
    let (s, x) = f.get_real(4);
    assert_eq!(s, Fmi2Status::Ok);
    // Explicit Euler of ẍ = 2 over 100 steps of 1 ms: x = h² Σ k = 1e-6 · 5050 · 2.
    assert!((x - 0.0101).abs() < 1e-12, "{x}");
    let mut t = 0.0;
    assert_eq!(
        unsafe { abi::get_real_status::<Dummy>(f.c, FMI2_LAST_SUCCESSFUL_TIME, &mut t) },
        Fmi2Status::Ok
    );
    assert!((t - 0.1).abs() < 1e-12);
    assert_eq!(unsafe { abi::terminate::<Dummy>(f.c) }, Fmi2Status::Ok);
}

#[test]
fn calls_in_the_wrong_state_are_errors_that_name_function_and_state() {
    let f = Fmu::new();
    assert_eq!(f.step(0.0, 1e-3), Fmi2Status::Error);
    assert!(
        f.last().contains("fmi2DoStep") && f.last().contains("Instantiated"),
        "{}",
        f.last()
    );
    // After an error only diagnosis and recovery: a set is refused, reset recovers.
    assert_eq!(f.set_real(1, 1.0), Fmi2Status::Error);
    assert!(f.last().contains("state Error"), "{}", f.last());
    assert_eq!(unsafe { abi::reset::<Dummy>(f.c) }, Fmi2Status::Ok);
    assert_eq!(f.set_real(1, 1.0), Fmi2Status::Ok);
}

#[test]
fn null_instance_and_null_arrays() {
    unsafe {
        assert_eq!(
            abi::do_step::<Dummy>(null_mut(), 0.0, 1e-3, 1),
            Fmi2Status::Error
        );
        assert_eq!(
            abi::get_real::<Dummy>(null_mut(), null(), 0, null_mut()),
            Fmi2Status::Error
        );
        abi::free_instance::<Dummy>(null_mut());
    }
    let f = Fmu::initialized();
    unsafe {
        // nvr == 0 with NULL arrays is legal.
        assert_eq!(
            abi::get_real::<Dummy>(f.c, null(), 0, null_mut()),
            Fmi2Status::Ok
        );
        assert_eq!(
            abi::set_real::<Dummy>(f.c, null(), 0, null()),
            Fmi2Status::Ok
        );
        let vr = 4u32;
        assert_eq!(
            abi::get_real::<Dummy>(f.c, &vr, 1, null_mut()),
            Fmi2Status::Error
        );
    }
    assert!(
        f.last().contains("fmi2GetReal") && f.last().contains("NULL"),
        "{}",
        f.last()
    );
}

#[test]
fn unknown_and_wrong_type_value_references() {
    let f = Fmu::initialized();
    assert_eq!(f.get_real(999).0, Fmi2Status::Error);
    assert!(
        f.last().contains("unknown value reference 999"),
        "{}",
        f.last()
    );
    let f = Fmu::initialized();
    assert_eq!(f.get_real(5).0, Fmi2Status::Error);
    assert!(
        f.last().contains("steps") && f.last().contains("Integer"),
        "{}",
        f.last()
    );
    let f = Fmu::initialized();
    assert_eq!(f.get_real(0).0, Fmi2Status::Error);
}

#[test]
fn a_rejected_set_changes_nothing() {
    let f = Fmu::new();
    // Second element out of range: the first must not be applied either.
    let vrs = [3u32, 2];
    let vals = [5.0, 11.0];
    assert_eq!(
        unsafe { abi::set_real::<Dummy>(f.c, vrs.as_ptr(), 2, vals.as_ptr()) },
        Fmi2Status::Error
    );
    assert!(
        f.last().contains("k = 11") && f.last().contains("[0, 10]"),
        "{}",
        f.last()
    );
    assert_eq!(unsafe { abi::reset::<Dummy>(f.c) }, Fmi2Status::Ok);
    let f2 = Fmu::initialized();
    assert_eq!(f2.get_real(3).1, 1.0);
    // A NaN parameter is an error naming the variable and the value.
    let f = Fmu::new();
    assert_eq!(f.set_real(2, f64::NAN), Fmi2Status::Error);
    assert!(f.last().contains("k = NaN"), "{}", f.last());
}

#[test]
fn a_non_finite_input_is_held_with_a_warning() {
    let f = Fmu::initialized();
    assert_eq!(f.set_real(1, 3.0), Fmi2Status::Ok);
    assert_eq!(f.set_real(1, f64::NAN), Fmi2Status::Warning);
    assert!(
        f.last().contains("u = NaN") && f.last().contains("held"),
        "{}",
        f.last()
    );
    assert_eq!(f.get_real(1).1, 3.0);
    assert_eq!(f.step(0.0, 1e-3), Fmi2Status::Ok, "the instance carries on");
}

#[test]
fn fixed_parameters_and_outputs_after_initialization() {
    let f = Fmu::initialized();
    assert_eq!(f.set_real(3, 2.0), Fmi2Status::Ok, "tunable");
    assert_eq!(f.set_real(2, 2.0), Fmi2Status::Error);
    assert!(
        f.last().contains("k") && f.last().contains("fixed parameter"),
        "{}",
        f.last()
    );
    let f = Fmu::initialized();
    assert_eq!(f.set_real(4, 2.0), Fmi2Status::Error);
    assert!(
        f.last().contains("output") && f.last().contains("cannot be set"),
        "{}",
        f.last()
    );
}

#[test]
fn enumerations_integers_booleans_strings() {
    let f = Fmu::new();
    let vr = 7u32;
    assert_eq!(
        unsafe { abi::set_integer::<Dummy>(f.c, &vr, 1, &2) },
        Fmi2Status::Ok
    );
    assert_eq!(
        unsafe { abi::set_integer::<Dummy>(f.c, &vr, 1, &3) },
        Fmi2Status::Error
    );
    assert!(
        f.last().contains("not an item of enumeration Mode"),
        "{}",
        f.last()
    );
    let f = Fmu::initialized();
    let (vr_s, vr_b) = (8u32, 6u32);
    let mut s: Fmi2String = null();
    assert_eq!(
        unsafe { abi::get_string::<Dummy>(f.c, &vr_s, 1, &mut s) },
        Fmi2Status::Ok
    );
    assert_eq!(unsafe { CStr::from_ptr(s) }.to_str().unwrap(), "hi");
    let mut b = 7;
    assert_eq!(
        unsafe { abi::get_boolean::<Dummy>(f.c, &vr_b, 1, &mut b) },
        Fmi2Status::Ok
    );
    assert_eq!(b, 0);
}

#[test]
fn instantiate_checks_guid_type_and_name() {
    let good = fmi2::guid::guid::<Dummy>();
    let (c, log, _f) = Fmu::with("x", "{wrong}", FMI2_COSIMULATION, false);
    assert!(c.is_null());
    assert!(
        log.0.lock().unwrap()[0]
            .2
            .contains("GUID {wrong} does not match")
    );
    let (c, log, _f) = Fmu::with("x", &good, FMI2_MODEL_EXCHANGE, false);
    assert!(c.is_null());
    assert!(log.0.lock().unwrap()[0].2.contains("Co-Simulation"));
    let (c, _log, _f) = Fmu::with("  ", &good, FMI2_COSIMULATION, false);
    assert!(c.is_null());
    // The callback struct decides: a NULL struct or logger is refused; NULL allocateMemory and
    // freeMemory are accepted (canNotUseMemoryManagementFunctions: fmusim passes NULL for both);
    // a NULL resource location is accepted.
    let g = CString::new(good).unwrap();
    let (_, log, full) = Fmu::with("x", "{wrong}", FMI2_COSIMULATION, false);
    log.0.lock().unwrap().clear();
    let instantiate = |functions: *const Fmi2CallbackFunctions| unsafe {
        abi::instantiate::<Dummy>(
            c"n".as_ptr(),
            FMI2_COSIMULATION,
            g.as_ptr(),
            null(),
            functions,
            0,
            1,
        )
    };
    assert!(instantiate(null()).is_null());
    let no_logger = Fmi2CallbackFunctions {
        logger: None,
        ..*full
    };
    assert!(instantiate(&no_logger).is_null());
    assert!(log.0.lock().unwrap().is_empty(), "nothing to log to");
    for cb in [
        Fmi2CallbackFunctions {
            allocate_memory: None,
            ..*full
        },
        Fmi2CallbackFunctions {
            free_memory: None,
            ..*full
        },
        Fmi2CallbackFunctions {
            allocate_memory: None,
            free_memory: None,
            ..*full
        },
    ] {
        let c = instantiate(&cb);
        assert!(!c.is_null(), "NULL memory callbacks are never called");
        unsafe { abi::free_instance::<Dummy>(c) };
    }
    assert!(
        log.0
            .lock()
            .unwrap()
            .iter()
            .all(|(status, _, _)| *status < 3),
        "no error logged"
    );
    let c = instantiate(&*full);
    assert!(!c.is_null());
    unsafe { abi::free_instance::<Dummy>(c) };
}

#[test]
fn debug_logging_categories() {
    let f = Fmu::initialized();
    let cats = [c"logFault".as_ptr()];
    assert_eq!(
        unsafe { abi::set_debug_logging::<Dummy>(f.c, 1, 1, cats.as_ptr()) },
        Fmi2Status::Ok
    );
    assert_eq!(f.step(0.0, 1e-3), Fmi2Status::Ok);
    let (status, cat, msg) = f.messages().last().unwrap().clone();
    assert_eq!((status, cat.as_str()), (0, "logFault"));
    // '%' reaches the logger doubled, so a printf-style importer prints it once.
    assert_eq!(msg, "step 1 100%%");
    let bad = [c"logNothing".as_ptr()];
    assert_eq!(
        unsafe { abi::set_debug_logging::<Dummy>(f.c, 1, 1, bad.as_ptr()) },
        Fmi2Status::Error
    );
    assert!(
        f.last().contains("unknown log category \"logNothing\""),
        "{}",
        f.last()
    );
}

#[test]
fn nothing_is_logged_when_logging_is_off() {
    let f = Fmu::initialized();
    for k in 0..10 {
        f.step(k as f64 * 1e-3, 1e-3);
    }
    assert!(f.messages().is_empty(), "{:?}", f.messages());
}

#[test]
fn do_step_checks_time() {
    let f = Fmu::initialized();
    assert_eq!(f.step(0.5, 1e-3), Fmi2Status::Error);
    assert!(
        f.last().contains("does not match the instance time 0"),
        "{}",
        f.last()
    );
    let f = Fmu::initialized();
    assert_eq!(f.step(0.0, 0.0), Fmi2Status::Error);
    let f = Fmu::initialized();
    assert_eq!(f.step(0.0, -1.0), Fmi2Status::Error);
    let f = Fmu::initialized();
    assert_eq!(f.step(0.0, 2.0), Fmi2Status::Error);
    assert!(f.last().contains("past the stop time 1"), "{}", f.last());
}

#[test]
fn the_same_inputs_give_the_same_result_however_time_is_cut() {
    let run = |h: f64, n: usize| {
        let f = Fmu::initialized();
        f.set_real(1, 1.5);
        let mut t = 0.0;
        for _ in 0..n {
            assert_eq!(f.step(t, h), Fmi2Status::Ok);
            t += h;
        }
        f.get_real(4).1
    };
    let a = run(1e-3, 200);
    assert_eq!(a.to_bits(), run(2.5e-4, 800).to_bits());
    assert_eq!(a.to_bits(), run(0.02, 10).to_bits());
}

#[test]
fn fmu_state_round_trips_bit_exactly() {
    let f = Fmu::initialized();
    f.set_real(1, 1.0);
    for k in 0..50 {
        f.step(k as f64 * 1e-3, 1e-3);
    }
    let mut st: Fmi2FmuState = null_mut();
    unsafe {
        assert_eq!(abi::get_fmu_state::<Dummy>(f.c, &mut st), Fmi2Status::Ok);
        let mut size = 0usize;
        assert_eq!(
            abi::serialized_fmu_state_size::<Dummy>(f.c, st, &mut size),
            Fmi2Status::Ok
        );
        let mut bytes = vec![0 as c_char; size];
        assert_eq!(
            abi::serialize_fmu_state::<Dummy>(f.c, st, bytes.as_mut_ptr(), size),
            Fmi2Status::Ok
        );
        for k in 50..100 {
            f.step(k as f64 * 1e-3, 1e-3);
        }
        let x_end = f.get_real(4).1;
        // Restore from the serialized bytes into a second instance and replay.
        let g = Fmu::initialized();
        let mut st2: Fmi2FmuState = null_mut();
        assert_eq!(
            abi::deserialize_fmu_state::<Dummy>(g.c, bytes.as_ptr(), size, &mut st2),
            Fmi2Status::Ok
        );
        assert_eq!(abi::set_fmu_state::<Dummy>(g.c, st2), Fmi2Status::Ok);
        for k in 50..100 {
            g.step(k as f64 * 1e-3, 1e-3);
        }
        assert_eq!(g.get_real(4).1.to_bits(), x_end.to_bits());
        // And in place.
        assert_eq!(abi::set_fmu_state::<Dummy>(f.c, st), Fmi2Status::Ok);
        for k in 50..100 {
            f.step(k as f64 * 1e-3, 1e-3);
        }
        assert_eq!(f.get_real(4).1.to_bits(), x_end.to_bits());
        // Truncated, corrupted and foreign bytes are rejected.
        let mut st3: Fmi2FmuState = null_mut();
        assert_eq!(
            abi::deserialize_fmu_state::<Dummy>(g.c, bytes.as_ptr(), size - 3, &mut st3),
            Fmi2Status::Error
        );
        assert!(g.last().contains("rejected"), "{}", g.last());
        let h = Fmu::initialized();
        let mut bad = bytes.clone();
        bad[size - 12] ^= 0x10;
        assert_eq!(
            abi::deserialize_fmu_state::<Dummy>(h.c, bad.as_ptr(), size, &mut st3),
            Fmi2Status::Error
        );
        let h = Fmu::initialized();
        let junk: Vec<c_char> = (0..size).map(|i| (i * 37 % 251) as c_char).collect();
        assert_eq!(
            abi::deserialize_fmu_state::<Dummy>(h.c, junk.as_ptr(), size, &mut st3),
            Fmi2Status::Error
        );
        assert!(st3.is_null());
        // A pointer that is not one of ours.
        let h = Fmu::initialized();
        let mut fake = 5u64;
        assert_eq!(
            abi::set_fmu_state::<Dummy>(h.c, &mut fake as *mut u64 as *mut c_void),
            Fmi2Status::Error
        );
        assert_eq!(abi::free_fmu_state::<Dummy>(f.c, &mut st), Fmi2Status::Ok);
        assert!(st.is_null());
    }
}

#[test]
fn a_panic_becomes_fatal_and_only_free_is_left() {
    let f = Fmu::initialized();
    let vr = 9u32;
    assert_eq!(
        unsafe { abi::set_boolean::<Dummy>(f.c, &vr, 1, &1) },
        Fmi2Status::Ok
    );
    let prev = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let s = f.step(0.0, 1e-3);
    std::panic::set_hook(prev);
    assert_eq!(s, Fmi2Status::Fatal);
    assert!(
        f.last().contains("panic") && f.last().contains("boom at step 0"),
        "{}",
        f.last()
    );
    assert_eq!(f.get_real(4).0, Fmi2Status::Error);
    assert_eq!(unsafe { abi::reset::<Dummy>(f.c) }, Fmi2Status::Error);
}

#[test]
fn status_queries() {
    let f = Fmu::initialized();
    f.step(0.0, 1e-3);
    let mut b = 1;
    assert_eq!(
        unsafe { abi::get_boolean_status::<Dummy>(f.c, FMI2_TERMINATED, &mut b) },
        Fmi2Status::Ok
    );
    assert_eq!(b, 0);
    let mut s = 9;
    assert_eq!(
        unsafe { abi::get_status::<Dummy>(f.c, FMI2_DO_STEP_STATUS, &mut s) },
        Fmi2Status::Ok
    );
    assert_eq!(s, 0);
    assert_eq!(
        unsafe { abi::get_status::<Dummy>(f.c, FMI2_PENDING_STATUS, &mut s) },
        Fmi2Status::Discard
    );
    assert!(f.last().contains("fmi2PendingStatus"), "{}", f.last());
    assert_eq!(unsafe { abi::cancel_step::<Dummy>(f.c) }, Fmi2Status::Error);
}

#[test]
fn initialization_failure_keeps_the_parameters() {
    let f = Fmu::new();
    assert_eq!(f.set_real(2, 7.0), Fmi2Status::Ok);
    unsafe {
        abi::enter_initialization_mode::<Dummy>(f.c);
        assert_eq!(
            abi::exit_initialization_mode::<Dummy>(f.c),
            Fmi2Status::Error
        );
    }
    assert!(f.last().contains("k = 7 is unlucky"), "{}", f.last());
    assert_eq!(f.get_real(2), (Fmi2Status::Ok, 7.0));
}
