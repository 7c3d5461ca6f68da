//! The thresholds of the residuals: the paper's fixed T_τ of (13), T_q of (19)-(20), and the
//! configuration-aware allowances beyond the paper (threshold mode 2, the reversal allowance of
//! T_q).

use robot::Vector;
use serde::{Deserialize, Serialize};

use super::{FdParamError, check, non_negative, positive};
use crate::differentiator::DiffOrder;
use crate::residuals::{LoadCoefficients, ThresholdMode};

/// The thresholds r_τ and r_q are compared with.
///
/// `mode` is a selector beside the coefficients rather than an enum that holds them: the FMU's
/// c_g, c_b, T_rev are parameters whatever `threshold_mode` is, and keep their values across a
/// change of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ThresholdParams<const N: usize> {
    /// Actuator thresholds T_τ,j of (13), (21) \[N m\].
    pub t_tau: Vector<N>,
    /// How the actuator thresholds are set: fixed T_τ, or T_τ plus the filtered model-error
    /// bound of [`crate::residuals::configuration_load`] (output `T_tau_eff`).
    pub mode: ThresholdMode,
    /// c_g,j ≥ 0, relative uncertainty of the gravity torque ĝ_j(q̄) in the threshold \[1\]
    /// (threshold mode 2).
    pub c_g: Vector<N>,
    /// c_b,j ≥ 0, relative uncertainty of the inertial torque (B̂(q̄) v̇)_j in the threshold, v̇
    /// the second-order differentiator's acceleration \[1\] (threshold mode 2).
    pub c_b: Vector<N>,
    /// T_rev,j ≥ 0, threshold allowance at a velocity reversal of joint j, weighted by
    /// exp(−|v̂_j| / v_rev) \[N m\] (threshold mode 2).
    pub t_rev: Vector<N>,
    /// v_rev > 0, the velocity width of the reversal allowance \[rad/s\].
    pub v_rev: f64,
    /// Sensor (GOS) thresholds T_q,k of (19)-(20) \[rad/s²\].
    pub t_q: Vector<N>,
    /// Beyond the paper: c_q,k ≥ 0, the allowance of T_q,k at a velocity reversal of joint k
    /// per unit of its acceleration, c_q,k |v̇̂_k| exp(−|v̂_k| / v_rev) filtered by (12) like ρ̃
    /// ([`crate::residuals::reversal_allowance`], output `T_q_eff`), v̇̂ the second-order
    /// differentiator's acceleration \[s²/s², 1\]; 0: T_q,k fixed, as in the paper.
    pub c_q_rev: Vector<N>,
}

impl<const N: usize> ThresholdParams<N> {
    /// Check the group; `diff_order` is the differentiator's, whose acceleration c_b and
    /// c_q_rev need.
    pub fn validate(&self, diff_order: DiffOrder) -> Result<(), FdParamError> {
        for j in 0..N {
            positive("t_tau", Some(j), self.t_tau[j])?;
            positive("t_q", Some(j), self.t_q[j])?;
            non_negative("c_g", Some(j), self.c_g[j])?;
            non_negative("c_b", Some(j), self.c_b[j])?;
            non_negative("t_rev", Some(j), self.t_rev[j])?;
            non_negative("c_q_rev", Some(j), self.c_q_rev[j])?;
            check(
                self.c_q_rev[j] == 0.0 || diff_order == DiffOrder::Second,
                "c_q_rev",
                Some(j),
                self.c_q_rev[j],
                "must be 0 with diff_order = 1 (no acceleration estimate)",
            )?;
            // The first-order differentiator estimates no acceleration (its z2 stays 0).
            check(
                self.c_b[j] == 0.0 || diff_order == DiffOrder::Second,
                "c_b",
                Some(j),
                self.c_b[j],
                "must be 0 with diff_order = 1 (no acceleration estimate)",
            )?;
        }
        positive("v_rev", None, self.v_rev)
    }

    /// The coefficients of the configuration-dependent thresholds.
    pub fn load_coefficients(&self) -> LoadCoefficients<'_, N> {
        LoadCoefficients {
            c_g: &self.c_g,
            c_b: &self.c_b,
            t_rev: &self.t_rev,
            v_rev: self.v_rev,
        }
    }

    /// Whether T_q follows the reversal allowance (some c_q,k > 0).
    pub fn q_allowance(&self) -> bool {
        self.c_q_rev.iter().any(|&c| c > 0.0)
    }

    /// Whether both thresholds are the paper's fixed T_τ (13) and T_q (19)-(20).
    pub fn is_fixed(&self) -> bool {
        self.mode == ThresholdMode::Fixed && !self.q_allowance()
    }
}
