//! Fault diagnosis of robot manipulators via higher order sliding-mode observers.
//!
//! [`fd`] is the diagnosis block of the paper (Fig. 1) as plain Rust: actuator UIO (4), GOS bank
//! (15), filter (12), residuals (13), (19)-(21), isolation by Table II, identification (14).
//! [`defaults`] is the FMU's model size and default parameter set, [`fmu`] the FMU built on both.

pub mod defaults;
pub mod fd;
pub mod fmu;
