//! The fault-diagnosis (FD) block of Fig. 1 of the paper, generic over the number of joints `N`:
//! plain Rust on the `robot` crate's dynamics, without the FMI layer (the FD FMU,
//! `manipulator_fd`, re-exports it as `manipulator_fd::fd`), so a robot controller can run the
//! [`Diagnoser`] in its own loop.
//!
//! One job per module:
//!
//! | module | paper |
//! |---|---|
//! | [`filter`] | low-pass filter (12), discrete at Ts = 1 ms |
//! | [`differentiator`] | robust exact (Levant) differentiator of q̄, for e2 = q̇ − χ̂2 (reading 3) |
//! | [`laws`] | super-twisting (7), suboptimal (10)-(11), its peak detector of σ''_M |
//! | [`uio`] | actuator unknown-input observer (4) |
//! | [`gos`] | generalized observer scheme (15)-(18) |
//! | [`residuals`] | residuals (13)/(21) and Table I / (19)-(20) |
//! | [`isolation`] | fault-signature Table II |
//! | [`kink`] | kinks of q̄ (a sensor ramp's start), evidence for the latch |
//! | [`latch`] | from the sample-wise Table II pattern to one latched fault |
//! | [`params`] | the parameters of the whole block and their validation |
//! | [`diagnoser`] | composition of all the above, one internal step at a time |
//! | [`defaults`] | the paper's FD for the 3-link arm: nominal model, gains, thresholds, [`defaults::params`] |
//!
//! Every piece of state derives `Clone, Debug, Serialize, Deserialize`, so the whole diagnoser can
//! be snapshotted bit-exactly; nothing allocates per step.
//!
//! # Readings of the paper
//!
//! The readings 1-7 (filter (12) discrete with b = 1 − 5a; filter on the per-sample mean
//! of the injections; the velocity in σ'' from a Levant differentiator of q̄ and σ''_M from the
//! Δσ_k·Δσ_{k−1} < 0 peak detector, read once per 1 ms sample;
//! position error as the super-twisting sliding variable; (18) as a PD on the position and
//! velocity errors; thresholds and settling time as parameters; Table II as a fault code), plus:
//!
//! - **(16) integrates ρ̇**, like (10): the printed (16) assigns ρ_j itself, but the paper calls
//!   the laws "analogous to that defined for the actuators" ([`gos`]).
//! - **Second-order differentiator by default**: the first-order one chatters by ±1.1 L h at
//!   h = 1 ms, which makes the suboptimal law diverge ([`differentiator`]).
//! - **Saturated suboptimal injection** |z2_j| ≤ z_max,j: σ̈'' contains β (d − z2), so the
//!   uncertainty the law must dominate grows with its own error ([`laws::LawGains::z_max`]).
//! - **Latch** ([`latch`]): Table II sample by sample cannot name a fault (one pattern fits
//!   actuator j and sensor j; the residuals cross their thresholds one after the other). The
//!   first flag opens an isolation window (t_window); the row with the most evidence in it is
//!   latched; the ambiguous r_τ = r_q = e_j counts for actuator j once r_τ_j has persisted
//!   (t_persist), for sensor j before; only a refining row replaces a latched one (sensor j →
//!   actuator j, after t_replace of net evidence). t_fault = the window's first flag; −1 when
//!   nothing is latched. Table II itself ([`isolate`]) is the paper's.
//! - **Joint indices are 0-based** in Rust types ([`Isolation::Actuator`]`(1)` is the paper's
//!   actuator 2); the integer fault code follows the paper's 1-based numbering.
//!
//! # In a controller's own code
//!
//! No FMU is needed: the controller hands the diagnoser its torque τ and the measured q̄ at
//! every internal step h (four per 1 ms sample with the defaults) and reads the latched fault.
//!
//! ```
//! use fd::{Diagnoser, defaults};
//! use robot::{Manipulator, Planar3, Vector};
//!
//! let model = Planar3::new(defaults::nominal()).expect("the 3-link arm");
//! let q = Vector::<3>::new(0.1, 0.2, 0.3);
//! let tau = model.gravity(&q); // holding the arm still
//! let mut fd = Diagnoser::new(model, defaults::params(), &q, 0.0).expect("valid parameters");
//! let h = fd.params().discretisation.h;
//! for k in 1..=400 {
//!     if let Some(event) = fd.step(k as f64 * h, &tau, &q) {
//!         println!("{event:?}"); // logged by the controller
//!     }
//! }
//! assert_eq!(fd.fault_code(), 0); // 0: no fault; i: actuator i; N + i: sensor i
//! ```

#![forbid(unsafe_code)]

pub mod defaults;
pub mod diagnoser;
pub mod differentiator;
mod dynamics;
pub mod filter;
pub mod gos;
pub mod isolation;
pub mod kink;
pub mod latch;
pub mod laws;
pub mod momentum;
pub mod params;
pub mod residuals;
pub mod uio;

#[cfg(test)]
mod test_models;

pub use diagnoser::{Diagnoser, Event};
pub use differentiator::{DiffOrder, Differentiator};
pub use filter::{Filter12, FilterCoefficients, MatrixFilter, TS, VectorFilter};
pub use gos::LocalFeedback;
pub use isolation::{Isolation, fitting_rows, isolate};
pub use latch::Latch;
pub use laws::{Law, LawGains};
pub use params::{
    ActuatorEstimatorParams, ActuatorObserver, Discretisation, FdParamError, FdParams, LatchParams,
    MomentumParams, PaperParams, SensorEvidence, ThresholdParams, UioOptions,
};
pub use residuals::{LoadCoefficients, ThresholdMode};

use robot::Vector;

/// What every observer sees in one internal step: the nominal torque τ, the measured positions
/// q̄ and the differentiator's velocity estimate v̂, all held over the step.
#[derive(Clone, Copy, Debug)]
pub struct ObserverInputs<'a, const N: usize> {
    /// τ \[N m\].
    pub tau: &'a Vector<N>,
    /// q̄ \[rad\].
    pub q_bar: &'a Vector<N>,
    /// v̂ ≈ q̄̇ \[rad/s\].
    pub v_hat: &'a Vector<N>,
    /// The step is the first of a 1 ms sample, the one where a new measurement q̄ enters: the
    /// suboptimal law's peak detector reads σ'' only then ([`laws::SuboptimalComponent::step`]).
    pub sample_start: bool,
}
