//! The FD FMU's defaults: the paper's FD for the 3-link arm (`fd::defaults`, re-exported here:
//! the number of joints [`N`], the nominal model [`nominal`], the gains, the thresholds and
//! [`params`]), and the two that belong to the FMU: the warning of [`thresholds_off_their_step`]
//! and the chain FD's start values [`chain_params`]. `crate::fmu` starts every instance from
//! these.
pub use fd::defaults::*;

use fd::FdParams;
use robot::Vector;

/// Whether `p` holds the default thresholds [`T_TAU`], [`T_Q`] at another internal step than
/// [`H`], the one they were calibrated at: the ripple of Δτ̂ and ρ̃ they must stay above depends
/// on h (see [`H`]), so the FMU warns. Thresholds set by the user are theirs to calibrate.
pub fn thresholds_off_their_step(p: &FdParams<N>) -> bool {
    let t = &p.thresholds;
    let default_thresholds = t.t_tau == Vector::<N>::from(T_TAU) && t.t_q == Vector::<N>::from(T_Q);
    default_thresholds && p.substeps() != params().substeps()
}

/// The default parameters of the FD of an M-joint chain (`ChainFd`), before calibration: the
/// laws, filter and latch of [`params`]; observer gains and thresholds of the 3-link arm's
/// joints cycled over the M joints ([`params_extended`]). Gains in rad/s² and thresholds in N·m
/// belong to a robot: `python -m manipulator_fd.calibrate` (or `commission`) sets them for the
/// arm at hand, and the FMU's start values are only where that starts.
pub fn chain_params<const M: usize>() -> FdParams<M> {
    params_extended::<M>()
}
