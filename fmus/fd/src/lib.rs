//! Fault diagnosis of robot manipulators via higher order sliding-mode observers.
//!
//! [`fd`] is the diagnosis block of the paper (Fig. 1) as plain Rust, the crate `fd-core`
//! (crates/fd/, no FMI layer) re-exported: actuator UIO (4), GOS bank (15), filter (12),
//! residuals (13), (19)-(21), isolation by Table II, identification (14). [`defaults`] is the
//! FMU's model size and default parameter set ([`fd::defaults`] and the FMU's own), [`fmu`] the
//! FMU built on both.

pub use fd;

pub mod defaults;
pub mod fmu;
