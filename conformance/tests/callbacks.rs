//! `fmi2Instantiate`'s callback struct on every built library. A NULL struct or a NULL logger
//! gives NULL and nothing is logged (there is nothing to log to), as in the Modelica
//! Reference-FMUs, and the library stays usable for the next, complete call. NULL
//! allocateMemory and freeMemory are accepted: the FMUs declare
//! `canNotUseMemoryManagementFunctions` and never call them.

use fmi2::ffi::Fmi2Status;
use fmu_conformance::Which;
use fmu_conformance::so::{Args, Fmu};

/// Refused: NULL instance, nothing logged.
fn refused_silently(which: Which, args: &Args) {
    let f = Fmu::instantiate_with(which, args);
    assert!(f.c.is_null(), "{which:?}: an instance for {args:?}");
    assert!(f.messages().is_empty(), "{which:?}: {:?}", f.messages());
}

/// A complete call after a refused one works: setup, initialization, one step.
fn still_instantiates(which: Which) {
    let f = Fmu::initialized(which);
    f.expect(f.step(0.0, 1e-3), Fmi2Status::Ok, "fmi2DoStep");
}

#[test]
fn a_null_callback_struct_gives_null() {
    for which in Which::ALL {
        for logging_on in [false, true] {
            refused_silently(
                which,
                &Args {
                    callbacks: false,
                    logging_on,
                    ..Args::valid(which)
                },
            );
        }
        still_instantiates(which);
    }
}

#[test]
fn a_null_logger_gives_null() {
    for which in Which::ALL {
        for logging_on in [false, true] {
            refused_silently(
                which,
                &Args {
                    logger: false,
                    logging_on,
                    ..Args::valid(which)
                },
            );
        }
        // Nothing to log to even when the instantiation would fail anyway.
        refused_silently(
            which,
            &Args {
                logger: false,
                guid: None,
                ..Args::valid(which)
            },
        );
        still_instantiates(which);
    }
}

#[test]
fn null_memory_functions_are_accepted_and_never_called() {
    // canNotUseMemoryManagementFunctions="true": an importer that honours it (fmusim) passes
    // NULL allocateMemory and freeMemory; the instance runs as with them.
    for which in Which::ALL {
        let f = Fmu::instantiate_with(
            which,
            &Args {
                memory: false,
                logging_on: true,
                ..Args::valid(which)
            },
        );
        assert!(
            !f.c.is_null(),
            "{which:?}: refused without allocateMemory/freeMemory: {:?}",
            f.messages()
        );
        f.expect(f.setup(0.0, None), Fmi2Status::Ok, "fmi2SetupExperiment");
        f.expect(
            f.enter_init(),
            Fmi2Status::Ok,
            "fmi2EnterInitializationMode",
        );
        f.expect(f.exit_init(), Fmi2Status::Ok, "fmi2ExitInitializationMode");
        for k in 0..100 {
            f.expect(f.step(k as f64 * 1e-3, 1e-3), Fmi2Status::Ok, "fmi2DoStep");
        }
        assert!(
            f.messages().iter().all(|m| m.status == Fmi2Status::Ok),
            "{which:?}: {:?}",
            f.messages()
        );
    }
}
