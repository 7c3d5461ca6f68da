//! What estimates the actuator faults Δτ̂: the paper's UIO (4) with its optional refinements
//! (beyond the paper), or the generalized-momentum observer (baseline, beyond the paper).

use robot::Vector;
use serde::{Deserialize, Serialize};

use super::{FdParamError, check, positive};
use crate::filter::TS;
use crate::laws::Law;

/// What produces the actuator fault estimate Δτ̂ and r_τ. As an integer parameter: 1 or 2
/// ([`TryFrom<i32>`]). The GOS bank (sensor faults) runs with
/// [`PaperParams::law`](super::PaperParams::law) either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ActuatorObserver {
    /// The paper's unknown-input observer (4) with [`PaperParams::law`](super::PaperParams::law);
    /// Δτ̂ = F * B(q̄) z2 (14).
    #[default]
    Uio,
    /// The generalized-momentum observer ([`crate::momentum`]); Δτ̂ = r, or F * r with
    /// [`MomentumParams::filter`].
    Momentum,
}

impl TryFrom<i32> for ActuatorObserver {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(ActuatorObserver::Uio),
            2 => Ok(ActuatorObserver::Momentum),
            other => Err(other),
        }
    }
}

impl From<ActuatorObserver> for i32 {
    fn from(o: ActuatorObserver) -> i32 {
        match o {
            ActuatorObserver::Uio => 1,
            ActuatorObserver::Momentum => 2,
        }
    }
}

/// The actuator estimator: which one runs, and the parameters of both.
///
/// Both option sets are kept whichever runs: the FMU has every one of them as a parameter
/// whatever `actuator_observer` is, and a value the user set must survive a change of the
/// selector (an enum `Uio(..) | Momentum(..)` would drop the other's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActuatorEstimatorParams<const N: usize> {
    /// What estimates the actuator faults: the paper's UIO or the generalized-momentum
    /// observer (baseline).
    pub observer: ActuatorObserver,
    /// The UIO's refinements beyond the paper (used with [`ActuatorObserver::Uio`] only).
    pub uio: UioOptions,
    /// The momentum observer's parameters (used with [`ActuatorObserver::Momentum`] only).
    pub momentum: MomentumParams<N>,
}

/// The refinements of the UIO beyond the paper, each against an effect of q̄ held over the 1 ms
/// sample (docs/calibration.md). All off ([`UioOptions::PAPER`]) is the paper's UIO (4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct UioOptions {
    /// Super-twisting UIO (law 1 only): between two samples the UIO compares χ̂1 with q̄
    /// extrapolated along χ̂2 of the sample's start, q̄(t_k) + χ̂2(t_k) (t − t_k), instead of
    /// the held q̄(t_k). Held, e1 carries a sawtooth of q̇ Ts per sample, so the share of
    /// internal steps with sign e1 > 0, and with it the sample mean of z2 = α sign e1, follows
    /// the velocity instead of the unknown input: a slow error of Δτ̂ that peaks at the
    /// reversals (docs/calibration.md).
    pub st_extrapolate_q: bool,
    /// Super-twisting UIO (law 1 only): cut-off f_c of the
    /// [`ChatterFilter`](crate::filter::ChatterFilter) on B(q̄) z2 before the filter (12)
    /// \[Hz\]; 0 = none. In [0, 500).
    pub st_chatter_cutoff: f64,
    /// Super-twisting UIO (law 1 only): cut-off f_v of a first-order low-pass z̄1 of z1
    /// \[Hz\]; n̂ of (3) is then evaluated at χ̂2 + z̄1 instead of χ̂2. 0 = χ̂2 (the paper). In
    /// [0, 500). With q̄ held over the sample, z2 = α sign e1 can hold a large B⁻¹Δτ only by a
    /// lopsided duty cycle of sign e1, and then z1 = λ √|e1| sign e1 has a mean: χ̂1 moves at
    /// χ̂2 + z1, so on average χ̂2 = q̇ − z̄1, and n̂'s friction at χ̂2 is read at a velocity
    /// the arm does not have (docs/calibration.md#the-super-twisting-bias).
    pub st_velocity_cutoff: f64,
    /// Super-twisting UIO (law 1 only): n̂'s Coulomb term at the differentiator's velocity v̂
    /// instead of χ̂2 (+ z̄1). z̄1 takes the mean of the duty-cycle bias of χ̂2 out, but where a
    /// joint dwells near zero velocity, a few hundredths of rad/s of what is left flip
    /// F_c tanh(·/v_c) (v_c = 0.01 rad/s) across the stick band, for as long as the dwell: v̂
    /// carries no bias of the UIO's injection. The suboptimal χ̂2 has no such bias and keeps its
    /// own, less noisy, velocity.
    pub st_coulomb_v_hat: bool,
    /// Suboptimal UIO (law 2 only): cut-off f_c of the same
    /// [`ChatterFilter`](crate::filter::ChatterFilter) on B(q̄) z2 before the filter (12)
    /// \[Hz\]; 0 = none. In [0, 500). The suboptimal z2 is continuous, but with q̄ held over
    /// the sample its ż2 = ±W switches on the sampled noise, and near a velocity reversal (no
    /// sawtooth of q̇ Ts to dither the switching) B z2 wanders by tens of N·m at 20–50 Hz, which
    /// (12) passes at a few per cent (docs/calibration.md#the-suboptimal-pre-filter).
    pub so_chatter_cutoff: f64,
}

impl UioOptions {
    /// Every refinement off: the paper's UIO (4).
    pub const PAPER: UioOptions = UioOptions {
        st_extrapolate_q: false,
        st_chatter_cutoff: 0.0,
        st_velocity_cutoff: 0.0,
        st_coulomb_v_hat: false,
        so_chatter_cutoff: 0.0,
    };

    /// Check the cut-offs.
    pub fn validate(&self) -> Result<(), FdParamError> {
        for (name, cutoff) in [
            ("st_chatter_cutoff", self.st_chatter_cutoff),
            ("so_chatter_cutoff", self.so_chatter_cutoff),
            ("st_velocity_cutoff", self.st_velocity_cutoff),
        ] {
            check(
                (0.0..0.5 / TS).contains(&cutoff),
                name,
                None,
                cutoff,
                "must be in [0, 500) Hz (below the Nyquist frequency of the 1 ms sample)",
            )?;
        }
        Ok(())
    }

    /// Whether the UIO sees q̄ extrapolated between samples: `st_extrapolate_q` with law 1.
    pub fn extrapolates_q(&self, law: Law) -> bool {
        self.st_extrapolate_q && law == Law::SuperTwisting
    }

    /// Whether the UIO's n̂ takes its Coulomb term at v̂: `st_coulomb_v_hat` with law 1.
    pub fn coulomb_at_v_hat(&self, law: Law) -> bool {
        self.st_coulomb_v_hat && law == Law::SuperTwisting
    }

    /// The cut-off of the UIO's z1 low-pass in effect \[Hz\]: `st_velocity_cutoff` with law 1,
    /// 0 (n̂ at χ̂2) with law 2, whose z1 is 0.
    pub fn velocity_cutoff(&self, law: Law) -> f64 {
        match law {
            Law::SuperTwisting => self.st_velocity_cutoff,
            Law::Suboptimal => 0.0,
        }
    }

    /// The cut-off of the UIO's chatter pre-filter in effect \[Hz\]: `st_chatter_cutoff` with
    /// law 1, `so_chatter_cutoff` with law 2.
    pub fn chatter_cutoff(&self, law: Law) -> f64 {
        match law {
            Law::SuperTwisting => self.st_chatter_cutoff,
            Law::Suboptimal => self.so_chatter_cutoff,
        }
    }
}

/// The generalized-momentum observer's parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MomentumParams<const N: usize> {
    /// Gains K_O,j > 0 of the momentum observer, ṙ = K_O (Δτ − r) \[1/s\].
    pub k_o: Vector<N>,
    /// Δτ̂ = F * r through the filter (12) instead of r (r is already a first-order filter of
    /// Δτ; (12) adds its lag).
    pub filter: bool,
}

impl<const N: usize> MomentumParams<N> {
    /// Check the gains (whichever observer runs: the FMU's K_O is always a parameter).
    pub fn validate(&self) -> Result<(), FdParamError> {
        for j in 0..N {
            positive("k_o", Some(j), self.k_o[j])?;
        }
        Ok(())
    }
}

impl<const N: usize> ActuatorEstimatorParams<N> {
    /// Check the group.
    pub fn validate(&self) -> Result<(), FdParamError> {
        self.momentum.validate()?;
        self.uio.validate()
    }
}
