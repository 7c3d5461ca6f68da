//! Random FMI call sequences and values on both FMUs (the generic C-ABI functions of
//! `crates/fmi2` on the linked models): see `conformance/src/drive.rs` for the encoding and the
//! properties checked after every call.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    fmu_conformance::drive::run(data);
});
