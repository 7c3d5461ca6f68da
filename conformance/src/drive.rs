//! The fuzz interpreter: bytes decoded into a sequence of FMI calls with their arguments, run on
//! the generic C-ABI functions of `crates/fmi2` for one of the two models (the exported symbols
//! of the built libraries are one-line calls of exactly these functions).
//!
//! The first byte picks the model (even: ManipulatorFD, odd: ManipulatorPlant); then each call
//! takes an opcode byte and the bytes of its arguments; a short input ends with zeros. Values
//! come from a list of special values (0, ±1, NaN, ±Inf, extremes) or raw bytes; value
//! references from the table or invalid ones; arrays may be NULL; FMU states may be real,
//! freed, foreign or bogus pointers; serialized states may be truncated, flipped, extended, raw,
//! or mutated payloads re-wrapped with a valid envelope and checksum (so the payload decoder and
//! the models' state checks are reached).
//!
//! What must hold for every input: no call returns `fmi2Fatal` (that is a caught panic), every
//! `fmi2Error` and `fmi2Warning` of a live instance with a logger logs a message with that status,
//! no call hangs (the steps stay short), no crash or memory error (ASan in `cargo fuzz`).

use crate::so::{Messages, capturing_logger};
use fmi2::Model;
use fmi2::abi;
use fmi2::ffi::*;
use std::any::TypeId;
use std::ffi::{CString, c_char, c_void};
use std::ptr::{null, null_mut};
use std::sync::Mutex;

/// Run the calls encoded in `data` on the model its first byte selects.
pub fn run(data: &[u8]) {
    match data.split_first() {
        None => {}
        Some((b, rest)) if b % 2 == 0 => run_model::<manipulator_fd::fmu::ManipulatorFd>(rest),
        Some((_, rest)) => run_model::<manipulator_plant::Plant>(rest),
    }
}

/// The most calls one input runs (keeps an execution short).
pub const MAX_CALLS: usize = 64;

struct Input<'a> {
    data: &'a [u8],
    pos: usize,
}

impl Input<'_> {
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    fn u8(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn bytes<const N: usize>(&mut self) -> [u8; N] {
        let mut b = [0u8; N];
        for x in &mut b {
            *x = self.u8();
        }
        b
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.bytes())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.bytes())
    }
    fn take(&mut self, n: usize) -> &[u8] {
        let start = self.pos.min(self.data.len());
        let end = (self.pos + n).min(self.data.len());
        self.pos += n;
        &self.data[start..end]
    }
}

const SPECIAL_REALS: [f64; 15] = [
    0.0,
    1.0,
    -1.0,
    0.5,
    1e-3,
    2.5e-4,
    100.0,
    -50.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
    f64::MIN_POSITIVE,
    -0.0,
    1e300,
];

const SPECIAL_INTS: [i32; 9] = [0, 1, 2, 3, -1, 7, 1000, i32::MAX, i32::MIN];

/// Step sizes: the usual ones, invalid ones, and (raw) any positive one up to 2 ms (short
/// steps keep an execution fast; long runs are tested elsewhere).
fn step_size(inp: &mut Input<'_>) -> f64 {
    match inp.u8() % 10 {
        0 => 1e-3,
        1 => 2.5e-4,
        2 => 2e-3,
        3 => 0.0,
        4 => -1e-3,
        5 => f64::NAN,
        6 => f64::INFINITY,
        7 => 1e-7,
        8 => 1.9e-3,
        _ => {
            let x = inp.f64();
            if x.is_finite() && x.abs() > 2e-3 {
                (x.abs() % 2e-3).max(1e-9)
            } else {
                x
            }
        }
    }
}

fn real(inp: &mut Input<'_>) -> f64 {
    let b = inp.u8();
    match SPECIAL_REALS.get(b as usize % 16) {
        Some(&x) => x,
        None => inp.f64(),
    }
}

fn int(inp: &mut Input<'_>) -> i32 {
    let b = inp.u8();
    match SPECIAL_INTS.get(b as usize % 10) {
        Some(&x) => x,
        None => inp.u32() as i32,
    }
}

/// `blob` (a serialized FMU state) with its payload mutated by `inp` and re-wrapped with a valid
/// envelope and checksum; None when `blob` is not an envelope.
pub fn rewrap_mutated(blob: &[u8], inp_bytes: &[u8]) -> Option<Vec<u8>> {
    let mut inp = Input {
        data: inp_bytes,
        pos: 0,
    };
    fmi2::snapshot::rewrap(blob, |payload| {
        let n = 1 + inp.u8() % 4;
        for _ in 0..n {
            if payload.is_empty() {
                break;
            }
            let at = inp.u32() as usize % payload.len();
            match inp.u8() % 4 {
                0 => payload[at] ^= 1 << (inp.u8() % 8),
                1 => payload[at] = inp.u8(),
                2 => payload.truncate(at),
                _ => payload.insert(at, inp.u8()),
            }
        }
    })
}

struct Driver<M: Model> {
    c: Fmi2Component,
    log: Box<Messages>,
    callbacks: Box<Fmi2CallbackFunctions>,
    guid: CString,
    vars: Vec<(u32, &'static str)>,
    slots: [Fmi2FmuState; 4],
    blobs: Vec<Vec<u8>>,
    _m: std::marker::PhantomData<M>,
}

type Description = (CString, Vec<(u32, &'static str)>);

/// The GUID and (value reference, type) of every variable of `M`, computed once per model (a
/// fuzz execution should spend its time in the FMU, not here).
fn cached<M: Model>() -> Description {
    static CACHE: Mutex<Vec<(TypeId, Description)>> = Mutex::new(Vec::new());
    let mut cache = CACHE.lock().unwrap_or_else(|e| e.into_inner());
    let id = TypeId::of::<M>();
    if let Some((_, d)) = cache.iter().find(|(t, _)| *t == id) {
        return d.clone();
    }
    let d = (
        CString::new(fmi2::guid::guid::<M>()).unwrap(),
        M::variables()
            .iter()
            .map(|v| (v.vr.0, v.kind.type_name()))
            .collect(),
    );
    cache.push((id, d.clone()));
    d
}

impl<M: Model> Driver<M> {
    fn new() -> Self {
        let log: Box<Messages> = Box::default();
        let callbacks = Box::new(Fmi2CallbackFunctions::new(
            capturing_logger(),
            &*log as *const Messages as *mut c_void,
        ));
        let mut d = Driver {
            c: null_mut(),
            log,
            callbacks,
            guid: cached::<M>().0,
            vars: cached::<M>().1,
            slots: [null_mut(); 4],
            blobs: Vec::new(),
            _m: std::marker::PhantomData,
        };
        d.instantiate(0);
        d
    }

    /// Instantiate (after freeing the current instance); `how` 0, 1 and 4 (logging on) are valid
    /// calls, 2 (no logger), 3 (NULL callbacks), 5 (empty name), 6 (Model Exchange) and 7 (wrong
    /// GUID) are refused.
    fn instantiate(&mut self, how: u8) {
        self.free();
        let bad_guid = c"{00000000-0000-0000-0000-000000000000}";
        let (name, ty, guid) = match how % 8 {
            5 => (c"".as_ptr(), FMI2_COSIMULATION, self.guid.as_ptr()),
            6 => (c"fuzz".as_ptr(), FMI2_MODEL_EXCHANGE, self.guid.as_ptr()),
            7 => (c"fuzz".as_ptr(), FMI2_COSIMULATION, bad_guid.as_ptr()),
            _ => (c"fuzz".as_ptr(), FMI2_COSIMULATION, self.guid.as_ptr()),
        };
        let no_logger = Fmi2CallbackFunctions {
            logger: None,
            ..*self.callbacks
        };
        let callbacks: *const Fmi2CallbackFunctions = match how % 8 {
            2 => &no_logger,
            3 => null(),
            _ => &*self.callbacks,
        };
        let logging_on = (how % 8 == 4) as Fmi2Boolean;
        // SAFETY: valid strings; callbacks NULL or valid and outliving the instance.
        self.c = unsafe { abi::instantiate::<M>(name, ty, guid, null(), callbacks, 0, logging_on) };
        if matches!(how % 8, 2 | 3 | 5..) {
            assert!(self.c.is_null(), "fmi2Instantiate accepted bad arguments");
        } else {
            assert!(!self.c.is_null(), "fmi2Instantiate refused valid arguments");
        }
    }

    fn free(&mut self) {
        // SAFETY: c is NULL or our live instance; it is not used afterwards.
        unsafe { abi::free_instance::<M>(self.c) };
        self.c = null_mut();
        self.slots = [null_mut(); 4];
    }

    fn vr(&self, inp: &mut Input<'_>) -> u32 {
        let b = inp.u8();
        match b {
            0..=0xef => self.vars[b as usize % self.vars.len()].0,
            0xf0..=0xf3 => 0,
            0xf4..=0xf7 => self.vars.len() as u32 + 1,
            0xf8..=0xfb => u32::MAX,
            _ => inp.u32(),
        }
    }

    /// A value reference of a variable of type class `ty` (or any, one time in eight).
    fn vr_of(&self, inp: &mut Input<'_>, ty: &[&str]) -> u32 {
        let b = inp.u8();
        let of_type: Vec<u32> = self
            .vars
            .iter()
            .filter(|(_, t)| ty.contains(t))
            .map(|(vr, _)| *vr)
            .collect();
        if b.is_multiple_of(8) || of_type.is_empty() {
            self.vr(inp)
        } else {
            of_type[b as usize / 8 % of_type.len()]
        }
    }

    fn messages(&self) -> usize {
        self.log.lock().map(|l| l.len()).unwrap_or(0)
    }

    /// The checks that hold for every call.
    fn check(&self, name: &str, s: Fmi2Status, before: usize) {
        let new: Vec<_> = self
            .log
            .lock()
            .map(|l| l[before.min(l.len())..].to_vec())
            .unwrap_or_default();
        if s == Fmi2Status::Fatal {
            panic!("{name} returned fmi2Fatal (a panic in the FMU): {new:?}");
        }
        if self.c.is_null() {
            return;
        }
        if matches!(s, Fmi2Status::Error | Fmi2Status::Warning) {
            assert!(
                new.iter().any(|m| m.status == s),
                "{name} returned {s:?} without logging a message of that status: {new:?}"
            );
        }
        if let Ok(mut l) = self.log.lock()
            && l.len() > 64
        {
            l.clear();
        }
    }

    fn slot(&mut self, inp: &mut Input<'_>) -> *mut Fmi2FmuState {
        let b = inp.u8();
        if b == 0xff {
            null_mut()
        } else {
            &mut self.slots[b as usize % 4]
        }
    }

    /// A state pointer: a slot's, NULL, or bogus ones (never dereferenced by a correct FMU).
    fn state(&self, inp: &mut Input<'_>) -> Fmi2FmuState {
        let b = inp.u8();
        match b {
            0xfc => null_mut(),
            0xfd => 0x10 as Fmi2FmuState,
            0xfe => self.c,
            0xff => (self.slots[0] as usize).wrapping_add(8) as Fmi2FmuState,
            _ => self.slots[b as usize % 4],
        }
    }

    /// One call; false when the input is exhausted.
    fn call(&mut self, inp: &mut Input<'_>) -> bool {
        if inp.done() {
            return false;
        }
        let op = inp.u8() % 25;
        let before = self.messages();
        let c = self.c;
        // SAFETY: c is NULL or the live instance; every pointer passed is NULL or valid for the
        // number of elements passed with it (that is the importer's part of the contract).
        let (name, s) = unsafe {
            match op {
                0 => {
                    let start = match inp.u8() % 4 {
                        0 | 1 => 0.0,
                        2 => 1.0,
                        _ => real(inp),
                    };
                    let (defined, stop) = match inp.u8() % 4 {
                        0 => (0, 0.0),
                        1 => (1, start + 0.01),
                        2 => (1, start + 1.0),
                        _ => (1, real(inp)),
                    };
                    let s = abi::setup_experiment::<M>(c, 0, 0.0, start, defined, stop);
                    ("fmi2SetupExperiment", s)
                }
                1 => (
                    "fmi2EnterInitializationMode",
                    abi::enter_initialization_mode::<M>(c),
                ),
                2 => (
                    "fmi2ExitInitializationMode",
                    abi::exit_initialization_mode::<M>(c),
                ),
                3 => {
                    // Where the instance is, read without an FMI call (which could change its
                    // state): the component is an `fmi2::instance::Instance<M>`.
                    let now = if c.is_null() {
                        0.0
                    } else {
                        (*(c as *const fmi2::instance::Instance<M>)).time()
                    };
                    let current = if inp.u8().is_multiple_of(4) {
                        real(inp)
                    } else {
                        now
                    };
                    let h = step_size(inp);
                    let s = abi::do_step::<M>(c, current, h, (inp.u8() % 2) as i32);
                    ("fmi2DoStep", s)
                }
                4..=7 => {
                    let n = (inp.u8() % 5) as usize;
                    let nulls = inp.u8();
                    let ty: &[&str] = match op {
                        4 => &["Real"],
                        5 => &["Integer", "Enumeration"],
                        6 => &["Boolean"],
                        _ => &["String"],
                    };
                    let vrs: Vec<u32> = (0..n).map(|_| self.vr_of(inp, ty)).collect();
                    let vp = if nulls % 8 == 1 { null() } else { vrs.as_ptr() };
                    let null_values = nulls % 8 == 2;
                    match op {
                        4 => {
                            let x: Vec<f64> = (0..n).map(|_| real(inp)).collect();
                            let xp = if null_values { null() } else { x.as_ptr() };
                            ("fmi2SetReal", abi::set_real::<M>(c, vp, n, xp))
                        }
                        5 => {
                            let x: Vec<i32> = (0..n).map(|_| int(inp)).collect();
                            let xp = if null_values { null() } else { x.as_ptr() };
                            ("fmi2SetInteger", abi::set_integer::<M>(c, vp, n, xp))
                        }
                        6 => {
                            let x: Vec<i32> = (0..n).map(|_| int(inp)).collect();
                            let xp = if null_values { null() } else { x.as_ptr() };
                            ("fmi2SetBoolean", abi::set_boolean::<M>(c, vp, n, xp))
                        }
                        _ => {
                            let texts = [c"".as_ptr(), c"x".as_ptr(), null()];
                            let x: Vec<*const c_char> =
                                (0..n).map(|_| texts[inp.u8() as usize % 3]).collect();
                            let xp = if null_values { null() } else { x.as_ptr() };
                            ("fmi2SetString", abi::set_string::<M>(c, vp, n, xp))
                        }
                    }
                }
                8..=11 => {
                    let n = (inp.u8() % 5) as usize;
                    let nulls = inp.u8();
                    let vrs: Vec<u32> = (0..n).map(|_| self.vr(inp)).collect();
                    let vp = if nulls % 8 == 1 { null() } else { vrs.as_ptr() };
                    let null_out = nulls % 8 == 2;
                    match op {
                        8 => {
                            let mut x = vec![0.0; n];
                            let xp = if null_out { null_mut() } else { x.as_mut_ptr() };
                            ("fmi2GetReal", abi::get_real::<M>(c, vp, n, xp))
                        }
                        9 => {
                            let mut x = vec![0; n];
                            let xp = if null_out { null_mut() } else { x.as_mut_ptr() };
                            ("fmi2GetInteger", abi::get_integer::<M>(c, vp, n, xp))
                        }
                        10 => {
                            let mut x = vec![0; n];
                            let xp = if null_out { null_mut() } else { x.as_mut_ptr() };
                            ("fmi2GetBoolean", abi::get_boolean::<M>(c, vp, n, xp))
                        }
                        _ => {
                            let mut x = vec![null(); n];
                            let xp = if null_out { null_mut() } else { x.as_mut_ptr() };
                            let s = abi::get_string::<M>(c, vp, n, xp);
                            if s == Fmi2Status::Ok {
                                for p in x {
                                    // The strings must be readable until the next call.
                                    assert!(!p.is_null());
                                    let _ = std::ffi::CStr::from_ptr(p).to_bytes().len();
                                }
                            }
                            ("fmi2GetString", s)
                        }
                    }
                }
                12 => {
                    let slot = self.slot(inp);
                    ("fmi2GetFMUstate", abi::get_fmu_state::<M>(c, slot))
                }
                13 => {
                    let st = self.state(inp);
                    ("fmi2SetFMUstate", abi::set_fmu_state::<M>(c, st))
                }
                14 => {
                    let slot = self.slot(inp);
                    ("fmi2FreeFMUstate", abi::free_fmu_state::<M>(c, slot))
                }
                15 => {
                    let st = self.state(inp);
                    let mut size = 0usize;
                    let s = abi::serialized_fmu_state_size::<M>(c, st, &mut size);
                    if s == Fmi2Status::Ok {
                        let short = inp.u8().is_multiple_of(8);
                        let mut buf = vec![0u8; size];
                        let n = if short { size / 2 } else { size };
                        let s = abi::serialize_fmu_state::<M>(
                            c,
                            st,
                            buf.as_mut_ptr() as *mut c_char,
                            n,
                        );
                        if s == Fmi2Status::Ok && self.blobs.len() < 8 {
                            self.blobs.push(buf);
                        }
                        ("fmi2SerializeFMUstate", s)
                    } else {
                        ("fmi2SerializedFMUstateSize", s)
                    }
                }
                16..=18 => {
                    let mode = inp.u8();
                    let bytes: Vec<u8> = match op {
                        16 if !self.blobs.is_empty() => {
                            let mut b = self.blobs[mode as usize % self.blobs.len()].clone();
                            match inp.u8() % 4 {
                                0 => {}
                                1 => b.truncate(inp.u32() as usize % (b.len() + 1)),
                                2 => {
                                    let at = inp.u32() as usize % b.len().max(1);
                                    if let Some(x) = b.get_mut(at) {
                                        *x ^= 1 << (inp.u8() % 8);
                                    }
                                }
                                _ => b.push(inp.u8()),
                            }
                            b
                        }
                        18 if !self.blobs.is_empty() => {
                            let b = &self.blobs[mode as usize % self.blobs.len()];
                            let m = inp.take(16).to_vec();
                            rewrap_mutated(b, &m).unwrap_or_default()
                        }
                        _ => {
                            let n = inp.u8() as usize;
                            inp.take(n).to_vec()
                        }
                    };
                    let slot = self.slot(inp);
                    let null_bytes = mode == 0xff;
                    let p = if null_bytes {
                        null()
                    } else {
                        bytes.as_ptr() as *const c_char
                    };
                    let s = abi::deserialize_fmu_state::<M>(c, p, bytes.len(), slot);
                    ("fmi2DeSerializeFMUstate", s)
                }
                19 => ("fmi2Reset", abi::reset::<M>(c)),
                20 => ("fmi2Terminate", abi::terminate::<M>(c)),
                21 => {
                    let names = [
                        c"logEvents".as_ptr(),
                        c"logAll".as_ptr(),
                        c"logFault".as_ptr(),
                        c"logStatusError".as_ptr(),
                        c"nope".as_ptr(),
                        null(),
                    ];
                    let n = (inp.u8() % 4) as usize;
                    let cats: Vec<*const c_char> =
                        (0..n).map(|_| names[inp.u8() as usize % 6]).collect();
                    let on = (inp.u8() % 2) as i32;
                    let s = abi::set_debug_logging::<M>(c, on, n, cats.as_ptr());
                    ("fmi2SetDebugLogging", s)
                }
                22 => {
                    let kind = (inp.u8() % 6) as i32 - 1;
                    let null_value = inp.u8().is_multiple_of(8);
                    match inp.u8() % 5 {
                        0 => {
                            let mut v = 0;
                            let p = if null_value { null_mut() } else { &mut v };
                            ("fmi2GetStatus", abi::get_status::<M>(c, kind, p))
                        }
                        1 => {
                            let mut v = 0.0;
                            let p = if null_value { null_mut() } else { &mut v };
                            ("fmi2GetRealStatus", abi::get_real_status::<M>(c, kind, p))
                        }
                        2 => {
                            let mut v = 0;
                            let p = if null_value { null_mut() } else { &mut v };
                            let s = abi::get_integer_status::<M>(c, kind, p);
                            ("fmi2GetIntegerStatus", s)
                        }
                        3 => {
                            let mut v = 0;
                            let p = if null_value { null_mut() } else { &mut v };
                            let s = abi::get_boolean_status::<M>(c, kind, p);
                            ("fmi2GetBooleanStatus", s)
                        }
                        _ => {
                            let mut v = null();
                            let p = if null_value { null_mut() } else { &mut v };
                            let s = abi::get_string_status::<M>(c, kind, p);
                            ("fmi2GetStringStatus", s)
                        }
                    }
                }
                23 => {
                    use fmi2::state::Func;
                    match inp.u8() % 4 {
                        0 => (
                            "fmi2GetDirectionalDerivative",
                            abi::unsupported::<M>(c, Func::GetDirectionalDerivative, "flag"),
                        ),
                        1 => (
                            "fmi2SetRealInputDerivatives",
                            abi::unsupported::<M>(c, Func::SetRealInputDerivatives, "flag"),
                        ),
                        2 => (
                            "fmi2GetRealOutputDerivatives",
                            abi::unsupported::<M>(c, Func::GetRealOutputDerivatives, "flag"),
                        ),
                        _ => ("fmi2CancelStep", abi::cancel_step::<M>(c)),
                    }
                }
                _ => {
                    let how = inp.u8();
                    self.instantiate(how);
                    return true;
                }
            }
        };
        self.check(name, s, before);
        true
    }
}

impl<M: Model> Drop for Driver<M> {
    fn drop(&mut self) {
        for i in 0..4 {
            if !self.slots[i].is_null() {
                // SAFETY: c is NULL or live; the slot is valid.
                unsafe { abi::free_fmu_state::<M>(self.c, &mut self.slots[i]) };
            }
        }
        self.free();
    }
}

/// Run the calls of `data` on model `M`.
pub fn run_model<M: Model>(data: &[u8]) {
    let mut d = Driver::<M>::new();
    let mut inp = Input { data, pos: 0 };
    for _ in 0..MAX_CALLS {
        if !d.call(&mut inp) {
            break;
        }
    }
}
