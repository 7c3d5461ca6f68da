//! The C-ABI round trip through the built FD shared library
//! (`target/fmu/release/libmanipulator_fd.so`, the one `cargo build-fmu` packages), loaded with
//! dlopen as an importer loads it: per 1 ms communication step `fmi2SetReal` (the 6 inputs) +
//! `fmi2DoStep` (1 ms) + `fmi2GetReal` (the 19 real outputs: dtau_hat, rho, q_hat, qd_hat,
//! t_fault), logging off, on the inputs of the recorded coupled run (as in fmus/fd/benches/fd.rs).
//!
//! The library is built first with the packager's cargo command (a no-op when up to date).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use fmi2::Model;
use fmi2::ffi::{FMI2_COSIMULATION, FMI2_FALSE, FMI2_TRUE, Fmi2CallbackFunctions, Fmi2Component};
use libloading::Library;
use manipulator_fd::fd::Law;
use manipulator_fd::fmu::ManipulatorFd;
use std::ffi::{CString, c_char, c_int, c_void};
use std::hint::black_box;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

mod common;
use common::{LAWS, TS};
#[path = "../tests/common/callbacks.rs"]
mod callbacks;

type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_void,
    c_int,
    c_int,
) -> Fmi2Component;
type SetupExperiment = unsafe extern "C" fn(Fmi2Component, c_int, f64, f64, c_int, f64) -> c_int;
type Call = unsafe extern "C" fn(Fmi2Component) -> c_int;
type Free = unsafe extern "C" fn(Fmi2Component);
type GetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *mut f64) -> c_int;
type SetReal = unsafe extern "C" fn(Fmi2Component, *const u32, usize, *const f64) -> c_int;
type DoStep = unsafe extern "C" fn(Fmi2Component, f64, f64, c_int) -> c_int;

struct Api {
    _lib: Library,
    instantiate: Instantiate,
    setup_experiment: SetupExperiment,
    enter_init: Call,
    exit_init: Call,
    free: Free,
    get_real: GetReal,
    set_real: SetReal,
    do_step: DoStep,
}

fn library() -> PathBuf {
    let workspace = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .ancestors()
        .nth(2)
        .expect("fmus/fd/ is two levels down")
        .to_path_buf();
    let target = match std::env::var_os("CARGO_TARGET_DIR") {
        Some(d) => workspace.join(d),
        None => workspace.join("target"),
    }
    .join("fmu");
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let status = Command::new(cargo)
        .args([
            "build",
            "--release",
            "--quiet",
            "--lib",
            "-p",
            "manipulator-fd",
        ])
        .args(["--features", "fmu-exports", "--target-dir"])
        .arg(&target)
        .current_dir(&workspace)
        .status()
        .expect("cargo runs");
    assert!(status.success(), "building the FD cdylib failed");
    target.join("release/libmanipulator_fd.so")
}

fn api() -> Api {
    let path = library();
    // SAFETY: our own library; its initializers do nothing unusual. Each symbol is cast to the C
    // type of the FMI 2.0 headers; the library lives as long as the Api.
    unsafe {
        let lib = Library::new(&path).unwrap_or_else(|e| panic!("dlopen {}: {e}", path.display()));
        macro_rules! sym {
            ($name:literal) => {
                *lib.get($name).unwrap_or_else(|e| panic!("{}: {e}", $name))
            };
        }
        Api {
            instantiate: sym!("fmi2Instantiate"),
            setup_experiment: sym!("fmi2SetupExperiment"),
            enter_init: sym!("fmi2EnterInitializationMode"),
            exit_init: sym!("fmi2ExitInitializationMode"),
            free: sym!("fmi2FreeInstance"),
            get_real: sym!("fmi2GetReal"),
            set_real: sym!("fmi2SetReal"),
            do_step: sym!("fmi2DoStep"),
            _lib: lib,
        }
    }
}

fn vr(name: &str) -> u32 {
    ManipulatorFd::variables()
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .vr
        .0
}

fn vrs(names: &[String]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

fn vector(name: &str) -> Vec<String> {
    (1..=3).map(|i| format!("{name}[{i}]")).collect()
}

/// An instance at t = 0 after exitInitializationMode, started on `q0`, with `law` and `h`.
fn instance(api: &Api, law: Law, h: f64, q0: &[f64]) -> Fmi2Component {
    let guid = CString::new(fmi2::guid::guid::<ManipulatorFd>()).unwrap();
    let ok = |s: c_int, what: &str| assert_eq!(s, 0, "{what}");
    // SAFETY: valid strings; callbacks for the process's life (logging off).
    unsafe {
        let c = (api.instantiate)(
            c"fd".as_ptr(),
            FMI2_COSIMULATION as c_int,
            guid.as_ptr(),
            std::ptr::null(),
            (callbacks::quiet() as *const Fmi2CallbackFunctions).cast(),
            FMI2_FALSE,
            FMI2_FALSE,
        );
        assert!(!c.is_null(), "fmi2Instantiate");
        ok(
            (api.setup_experiment)(c, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0),
            "setup",
        );
        ok((api.enter_init)(c), "enter init");
        let vr_h = [vr("internal_step")];
        ok(
            (api.set_real)(c, vr_h.as_ptr(), 1, [h].as_ptr()),
            "internal_step",
        );
        let q = vrs(&vector("q_meas"));
        ok((api.set_real)(c, q.as_ptr(), 3, q0.as_ptr()), "q_meas");
        let vr_law = [vr("law")];
        let set_int: unsafe extern "C" fn(Fmi2Component, *const u32, usize, *const c_int) -> c_int =
            *api._lib.get(b"fmi2SetInteger").expect("fmi2SetInteger");
        ok(
            set_int(c, vr_law.as_ptr(), 1, [i32::from(law)].as_ptr()),
            "law",
        );
        ok((api.exit_init)(c), "exit init");
        c
    }
}

fn abi_round_trip(c: &mut Criterion) {
    let api = api();
    let rec = common::record(10.0);
    let inputs = vrs(&[vector("tau"), vector("q_meas")].concat());
    let mut out_names = vector("dtau_hat");
    for i in 1..=3 {
        for j in 1..=3 {
            out_names.push(format!("rho[{i},{j}]"));
        }
    }
    out_names.extend(vector("q_hat"));
    out_names.extend(vector("qd_hat"));
    out_names.push("t_fault".into());
    let outputs = vrs(&out_names);
    let mut g = c.benchmark_group("abi_set_step_get");
    g.throughput(Throughput::Elements(1));
    for (law, law_name) in LAWS {
        for (h, h_name) in [(1e-3, "h=1ms"), (2.5e-4, "h=0.25ms")] {
            g.bench_function(BenchmarkId::new(law_name, h_name), |b| {
                b.iter_custom(|iters| {
                    let q0 = rec[0].q_meas;
                    let mut inst = instance(&api, law, h, q0.as_slice());
                    let mut y = vec![0.0; outputs.len()];
                    let mut u = [0.0; 6];
                    let mut total = Duration::ZERO;
                    let mut k = 0usize;
                    for _ in 0..iters {
                        if k == rec.len() {
                            // SAFETY: the instance was created by this library.
                            unsafe { (api.free)(inst) };
                            inst = instance(&api, law, h, q0.as_slice());
                            k = 0;
                        }
                        let s = &rec[k];
                        u[..3].copy_from_slice(s.tau.as_slice());
                        u[3..].copy_from_slice(s.q_meas.as_slice());
                        let t0 = Instant::now();
                        // SAFETY: valid instance, arrays of the lengths passed.
                        unsafe {
                            let s1 =
                                (api.set_real)(inst, inputs.as_ptr(), 6, black_box(u.as_ptr()));
                            let s2 = (api.do_step)(inst, k as f64 * TS, TS, FMI2_TRUE);
                            let s3 = (api.get_real)(
                                inst,
                                outputs.as_ptr(),
                                outputs.len(),
                                y.as_mut_ptr(),
                            );
                            debug_assert_eq!(s1 | s2 | s3, 0);
                            black_box(s1 | s2 | s3);
                        }
                        total += t0.elapsed();
                        black_box(&y);
                        k += 1;
                    }
                    // SAFETY: as above.
                    unsafe { (api.free)(inst) };
                    total
                })
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = abi_round_trip
}
criterion_main!(benches);
