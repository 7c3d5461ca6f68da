//! Parameters of the whole FD block, in one group per stage of
//! [`Diagnoser::step`](crate::Diagnoser::step), and their validation.
//!
//! - [`PaperParams`]: the paper's law and gains (7), (10)-(11), (16)-(18), the differentiator
//!   of q̄ and the filter (12);
//! - [`Discretisation`]: the internal step h of the observers;
//! - [`ActuatorEstimatorParams`]: the UIO (4) with its optional refinements, or the
//!   generalized-momentum observer;
//! - [`ThresholdParams`]: T_τ (13), T_q (19)-(20), fixed or configuration-aware;
//! - [`SensorEvidence`]: the jump and kink tests of q̄;
//! - [`LatchParams`]: the settling time and the latch.
//!
//! [`FdParams::paper_profile`] turns every extension beyond the paper off.

#![forbid(unsafe_code)]

use std::fmt;

use serde::{Deserialize, Serialize};

use super::filter::TS;

mod actuator;
mod evidence;
mod latch;
mod paper;
mod thresholds;

pub use actuator::{ActuatorEstimatorParams, ActuatorObserver, MomentumParams, UioOptions};
pub use evidence::SensorEvidence;
pub use latch::LatchParams;
pub use paper::PaperParams;
pub use thresholds::ThresholdParams;

/// Parameters of the FD block, one group per stage. Vectors are per joint (index j = the
/// paper's joint j + 1).
///
/// There is no `Default`: the gains and thresholds belong to a plant, so a set is either the
/// FMU's calibrated one for the default arm ([`crate::defaults::params`]) or written out in full.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FdParams<const N: usize> {
    /// The paper's law, gains, GOS local feedback, differentiator and filter (12).
    pub paper: PaperParams<N>,
    /// The internal step of the observers.
    pub discretisation: Discretisation,
    /// What estimates the actuator faults, and its options.
    pub actuator: ActuatorEstimatorParams<N>,
    /// The thresholds of r_τ and r_q.
    pub thresholds: ThresholdParams<N>,
    /// The jump and kink tests of q̄.
    pub evidence: SensorEvidence<N>,
    /// The settling time and the latch.
    pub latch: LatchParams,
}

/// How the continuous-time observers are discretised: Euler steps of h within the 1 ms sample
/// Ts of the filter (12), τ and q̄ held over the sample.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Discretisation {
    /// Internal integration step h of the observers and the differentiator \[s\]. Must divide the
    /// filter sample Ts = 1 ms into an integer number of steps.
    pub h: f64,
}

impl Discretisation {
    /// Check h.
    pub fn validate(&self) -> Result<(), FdParamError> {
        positive("h", None, self.h)?;
        check(
            self.h <= TS * (1.0 + 1e-9) && self.substeps_unchecked().is_some(),
            "h",
            None,
            self.h,
            "must divide the filter sample Ts = 1 ms into an integer number of steps",
        )
    }

    /// Ts / h if it is an integer (to 1e-9 relative).
    fn substeps_unchecked(&self) -> Option<u32> {
        let m = (TS / self.h).round();
        ((1.0..=1e6).contains(&m) && (m * self.h - TS).abs() <= 1e-9 * TS).then_some(m as u32)
    }

    /// Number of internal steps h per filter sample Ts (1 if h is invalid).
    pub fn substeps(&self) -> u32 {
        self.substeps_unchecked().unwrap_or(1)
    }
}

/// A parameter value that [`FdParams::validate`] rejects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FdParamError {
    /// The parameter's field name in its group of [`FdParams`].
    pub name: &'static str,
    /// The component (0-based) for a per-joint parameter.
    pub index: Option<usize>,
    /// The rejected value.
    pub value: f64,
    /// What the value must satisfy.
    pub requirement: &'static str,
}

impl fmt::Display for FdParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.index {
            Some(j) => write!(f, "FD parameter {}[{}] = {}", self.name, j, self.value)?,
            None => write!(f, "FD parameter {} = {}", self.name, self.value)?,
        }
        write!(f, ": {}", self.requirement)
    }
}

impl std::error::Error for FdParamError {}

pub(crate) fn check(
    ok: bool,
    name: &'static str,
    index: Option<usize>,
    value: f64,
    requirement: &'static str,
) -> Result<(), FdParamError> {
    if ok {
        Ok(())
    } else {
        Err(FdParamError {
            name,
            index,
            value,
            requirement,
        })
    }
}

pub(crate) fn positive(
    name: &'static str,
    index: Option<usize>,
    v: f64,
) -> Result<(), FdParamError> {
    check(
        v.is_finite() && v > 0.0,
        name,
        index,
        v,
        "must be finite and > 0",
    )
}

pub(crate) fn non_negative(
    name: &'static str,
    index: Option<usize>,
    v: f64,
) -> Result<(), FdParamError> {
    check(
        v.is_finite() && v >= 0.0,
        name,
        index,
        v,
        "must be finite and >= 0",
    )
}

impl<const N: usize> FdParams<N> {
    /// Check every parameter, group by group; the error names the first bad one, its index and
    /// value.
    pub fn validate(&self) -> Result<(), FdParamError> {
        check(
            (1..=64).contains(&N),
            "N",
            None,
            N as f64,
            "the number of joints must be in 1..=64",
        )?;
        self.discretisation.validate()?;
        self.paper.validate()?;
        self.actuator.validate()?;
        self.thresholds.validate(self.paper.diff_order)?;
        self.evidence.validate()?;
        self.latch.validate()
    }

    /// Number of internal steps h per filter sample Ts (1 if the parameters are invalid).
    pub fn substeps(&self) -> u32 {
        self.discretisation.substeps()
    }

    /// These parameters with every extension beyond the paper off: the UIO (4) as the actuator
    /// estimator without its refinements, the fixed thresholds (13), (19)-(20), and the kink
    /// test without its stick band. What stays is the paper's FD (Fig. 1) and the evidence and
    /// latch after it, which read the paper's residuals and change none of them. The momentum
    /// observer's gains and the configuration coefficients are kept (unused), as the FMU keeps
    /// its parameters.
    pub fn paper_profile(mut self) -> Self {
        self.actuator.observer = ActuatorObserver::Uio;
        self.actuator.uio = UioOptions::PAPER;
        self.thresholds.mode = super::ThresholdMode::Fixed;
        self.thresholds.c_q_rev.fill(0.0);
        self.evidence.v_stick = 0.0;
        self
    }

    /// Whether every extension beyond the paper is off ([`FdParams::paper_profile`]).
    pub fn is_paper(&self) -> bool {
        self.actuator.observer == ActuatorObserver::Uio
            && self.actuator.uio == UioOptions::PAPER
            && self.thresholds.is_fixed()
            && self.evidence.v_stick == 0.0
    }

    /// Whether the UIO sees q̄ extrapolated between samples: `st_extrapolate_q` with law 1.
    pub fn extrapolates_q(&self) -> bool {
        self.actuator.uio.extrapolates_q(self.paper.law)
    }

    /// Whether the UIO's n̂ takes its Coulomb term at v̂: `st_coulomb_v_hat` with law 1.
    pub fn coulomb_at_v_hat(&self) -> bool {
        self.actuator.uio.coulomb_at_v_hat(self.paper.law)
    }

    /// The cut-off of the UIO's z1 low-pass in effect \[Hz\] ([`UioOptions::velocity_cutoff`]).
    pub fn velocity_cutoff(&self) -> f64 {
        self.actuator.uio.velocity_cutoff(self.paper.law)
    }

    /// The cut-off of the UIO's chatter pre-filter in effect \[Hz\]
    /// ([`UioOptions::chatter_cutoff`]).
    pub fn chatter_cutoff(&self) -> f64 {
        self.actuator.uio.chatter_cutoff(self.paper.law)
    }

    /// Whether T_q follows the reversal allowance (some c_q,k > 0).
    pub fn q_allowance(&self) -> bool {
        self.thresholds.q_allowance()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::defaults;
    use crate::differentiator::DiffOrder;

    #[test]
    fn the_fmu_defaults_are_valid() {
        let p = defaults::params();
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(p.substeps(), 4);
    }

    #[test]
    fn substeps_must_divide_the_sample() {
        let mut p = defaults::params();
        for (h, m) in [(1e-3, 1), (5e-4, 2), (2.5e-4, 4), (1e-4, 10), (1e-5, 100)] {
            p.discretisation.h = h;
            assert_eq!(p.validate(), Ok(()), "h = {h}");
            assert_eq!(p.substeps(), m);
        }
        for h in [3e-4, 2e-3, 0.0, -1e-3, f64::NAN, f64::INFINITY, 7e-4] {
            p.discretisation.h = h;
            let e = p.validate().unwrap_err();
            assert_eq!(e.name, "h", "h = {h}");
        }
    }

    #[test]
    fn errors_name_parameter_index_and_value() {
        let mut p = defaults::params();
        p.paper.gains.alpha[2] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!((e.name, e.index, e.value), ("alpha", Some(2), -1.0));
        assert_eq!(
            e.to_string(),
            "FD parameter alpha[2] = -1: must be finite and > 0"
        );

        type Spoil = fn(&mut FdParams<3>);
        let cases: [(Spoil, &str); 30] = [
            (|p| p.thresholds.c_g[0] = -0.1, "c_g"),
            (|p| p.thresholds.c_b[2] = f64::NAN, "c_b"),
            (|p| p.thresholds.t_rev[1] = f64::INFINITY, "t_rev"),
            (|p| p.thresholds.v_rev = 0.0, "v_rev"),
            (|p| p.thresholds.c_q_rev[2] = -1.0, "c_q_rev"),
            (|p| p.thresholds.c_q_rev[0] = f64::NAN, "c_q_rev"),
            (
                |p| p.actuator.uio.st_chatter_cutoff = 500.0,
                "st_chatter_cutoff",
            ),
            (
                |p| p.actuator.uio.st_chatter_cutoff = -1.0,
                "st_chatter_cutoff",
            ),
            (
                |p| p.actuator.uio.so_chatter_cutoff = f64::NAN,
                "so_chatter_cutoff",
            ),
            (
                |p| p.actuator.uio.so_chatter_cutoff = 600.0,
                "so_chatter_cutoff",
            ),
            (
                |p| p.actuator.uio.st_velocity_cutoff = f64::INFINITY,
                "st_velocity_cutoff",
            ),
            (
                |p| p.actuator.uio.st_velocity_cutoff = -0.5,
                "st_velocity_cutoff",
            ),
            (
                |p| {
                    p.paper.diff_order = DiffOrder::First;
                    p.thresholds.c_b[1] = 0.1;
                },
                "c_b",
            ),
            (|p| p.paper.gains.lambda[0] = 0.0, "lambda"),
            (|p| p.paper.gains.u_m[1] = f64::NAN, "u_m"),
            (|p| p.thresholds.t_tau[1] = 0.0, "t_tau"),
            (|p| p.thresholds.t_q[0] = -0.1, "t_q"),
            (|p| p.paper.gains.alpha_star = 3.0, "alpha_star"),
            (|p| p.paper.gains.beta = 0.0, "beta"),
            (|p| p.paper.local.kp = -1.0, "kp"),
            (|p| p.paper.local.kp = 0.0, "kp"),
            (|p| p.paper.local.kd = 0.0, "kd"),
            (|p| p.paper.local.kd = f64::INFINITY, "kd"),
            (|p| p.paper.diff_l = 0.0, "diff_l"),
            (|p| p.paper.filter.a = 0.2, "filter_a"),
            (|p| p.paper.filter.b = 0.0, "filter_b"),
            (|p| p.latch.t_confirm = -0.01, "t_confirm"),
            (|p| p.latch.t_window = 0.0, "t_window"),
            (|p| p.latch.t_persist = f64::NAN, "t_persist"),
            (|p| p.latch.t_replace = -1.0, "t_replace"),
        ];
        for (spoil, name) in cases {
            let mut p = defaults::params();
            spoil(&mut p);
            assert_eq!(p.validate().unwrap_err().name, name);
        }
        let mut p = defaults::params();
        p.paper.local.kd = 0.0;
        assert_eq!(
            p.validate().unwrap_err().to_string(),
            "FD parameter kd = 0: must be finite and > 0 (local feedback (18))"
        );
        let p = FdParams::<3> {
            latch: LatchParams {
                t_settle: 0.0,
                t_confirm: 0.0,
                t_persist: 0.0,
                t_replace: 0.0,
                ..defaults::params().latch
            },
            ..defaults::params()
        };
        assert_eq!(p.validate(), Ok(()), "zero times are allowed");
    }

    #[test]
    fn the_defaults_are_the_paper_profile_and_it_turns_every_extension_off() {
        let p = defaults::params();
        assert!(p.is_paper(), "the FMU's defaults run the paper's FD");
        assert_eq!(p.clone().paper_profile(), p);
        type Extend = fn(&mut FdParams<3>);
        let extensions: [Extend; 9] = [
            |p| p.actuator.observer = ActuatorObserver::Momentum,
            |p| p.actuator.uio.st_extrapolate_q = true,
            |p| p.actuator.uio.st_chatter_cutoff = 30.0,
            |p| p.actuator.uio.st_velocity_cutoff = 0.2,
            |p| p.actuator.uio.st_coulomb_v_hat = true,
            |p| p.actuator.uio.so_chatter_cutoff = 15.0,
            |p| p.thresholds.mode = crate::ThresholdMode::Configuration,
            |p| p.thresholds.c_q_rev[1] = 0.5,
            |p| p.evidence.v_stick = 0.05,
        ];
        for extend in extensions {
            let mut q = defaults::params();
            extend(&mut q);
            assert!(!q.is_paper(), "{q:?}");
            let paper = q.paper_profile();
            assert!(paper.is_paper());
            assert_eq!(paper, defaults::params());
        }
    }
}
