//! `fmi2Instantiate`'s callback struct on every built library: FMI 2.0.4 (section 2.1.5)
//! requires it with `logger`, `allocateMemory` and `freeMemory`. A NULL struct or a NULL logger
//! gives NULL and nothing is logged (there is nothing to log to), as in the Modelica
//! Reference-FMUs; a NULL allocateMemory or freeMemory gives NULL with the reason logged; the
//! library stays usable for the next, complete call.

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
fn null_memory_functions_give_null_and_say_so() {
    for which in Which::ALL {
        let f = Fmu::instantiate_with(
            which,
            &Args {
                memory: false,
                ..Args::valid(which)
            },
        );
        assert!(
            f.c.is_null(),
            "{which:?}: an instance without allocateMemory"
        );
        f.last_error_contains(&[
            "fmi2Instantiate",
            "functions->allocateMemory and functions->freeMemory are NULL",
            "FMI 2.0 requires logger, allocateMemory and freeMemory",
        ]);
        assert_eq!(f.messages().len(), 1, "{which:?}: {:?}", f.messages());
        still_instantiates(which);
    }
}
