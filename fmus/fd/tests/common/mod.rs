//! What the in-process host tests share: the FD's value references and an instance in
//! initialization mode, created through the C-ABI functions as an importer would.

use fmi2::Model;
use fmi2::abi;
use fmi2::ffi::{FMI2_COSIMULATION, Fmi2Component, Fmi2Status};
use manipulator_fd::fmu::ManipulatorFd;

mod callbacks;
pub use callbacks::quiet;

/// The FD's inputs, in the order the tests pass values.
pub const INPUTS: [&str; 6] = [
    "tau[1]",
    "tau[2]",
    "tau[3]",
    "q_meas[1]",
    "q_meas[2]",
    "q_meas[3]",
];

/// Value reference of the FD variable `name`.
pub fn vr(name: &str) -> u32 {
    ManipulatorFd::variables()
        .iter()
        .find(|v| v.name == name)
        .map(|v| v.vr.0)
        .expect(name)
}

/// Value references of `names`.
pub fn vrs(names: &[&str]) -> Vec<u32> {
    names.iter().map(|n| vr(n)).collect()
}

/// A new FD instance (messages dropped, logging off), set up at t = 0 and in initialization
/// mode.
pub fn fd_in_initialization_mode() -> Fmi2Component {
    let guid = std::ffi::CString::new(fmi2::guid::guid::<ManipulatorFd>()).unwrap();
    // SAFETY: valid strings, NULL resource location (allowed), callbacks for the process's life.
    unsafe {
        let c = abi::instantiate::<ManipulatorFd>(
            c"fd".as_ptr(),
            FMI2_COSIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            quiet(),
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(
            abi::setup_experiment::<ManipulatorFd>(c, 0, 0.0, 0.0, 0, 0.0),
            Fmi2Status::Ok
        );
        assert_eq!(
            abi::enter_initialization_mode::<ManipulatorFd>(c),
            Fmi2Status::Ok
        );
        c
    }
}
