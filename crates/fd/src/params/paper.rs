//! The paper's own parameters: the law of every observer and its gains (7), (10)-(11), (16)-(17),
//! the GOS local feedback (18), the differentiator of q̄ and the filter (12).

use serde::{Deserialize, Serialize};

use super::{FdParamError, check, positive};
use crate::differentiator::DiffOrder;
use crate::filter::FilterCoefficients;
use crate::gos::LocalFeedback;
use crate::laws::{Law, LawGains};

/// The paper's parameters of the observers and the filter (12). The thresholds T_τ, T_q of (13),
/// (19)-(20) are the paper's too, but the threshold stage owns them ([`super::ThresholdParams`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperParams<const N: usize> {
    /// Input law of all sliding-mode observers, UIO and GOS.
    pub law: Law,
    /// The gains of the laws: super-twisting λ, α (7), (17), suboptimal W = U_M, α*, β and the
    /// saturation z_max (10)-(11), (16)-(17).
    pub gains: LawGains<N>,
    /// The GOS local feedback (18), Kp and Kd.
    pub local: LocalFeedback,
    /// Order of the Levant differentiator of q̄ (see
    /// [`Differentiator`](crate::differentiator::Differentiator) for why 2 is the default).
    pub diff_order: DiffOrder,
    /// Bound L of the differentiator: |q̈| ≤ L for the first order \[rad/s²\], |q⃛| ≤ L for the
    /// second \[rad/s³\].
    pub diff_l: f64,
    /// The filter (12) coefficients a, b.
    pub filter: FilterCoefficients,
}

impl<const N: usize> PaperParams<N> {
    /// Check the group; the error names the first bad parameter, its index and value.
    pub fn validate(&self) -> Result<(), FdParamError> {
        let (g, local, filter) = (&self.gains, &self.local, &self.filter);
        for j in 0..N {
            positive("lambda", Some(j), g.lambda[j])?;
            positive("alpha", Some(j), g.alpha[j])?;
            positive("u_m", Some(j), g.u_m[j])?;
            positive("z_max", Some(j), g.z_max[j])?;
        }
        check(
            g.alpha_star.is_finite() && g.alpha_star > 0.0 && g.alpha_star < 3.0,
            "alpha_star",
            None,
            g.alpha_star,
            "must be in (0, 3) (11)",
        )?;
        positive("beta", None, g.beta)?;
        // Component i of GOS observer i follows q̄_i only through (18): without stiffness or
        // damping it runs (marginally) open loop on the model and drifts on its error.
        check(
            local.kp.is_finite() && local.kp > 0.0,
            "kp",
            None,
            local.kp,
            "must be finite and > 0 (local feedback (18))",
        )?;
        check(
            local.kd.is_finite() && local.kd > 0.0,
            "kd",
            None,
            local.kd,
            "must be finite and > 0 (local feedback (18))",
        )?;
        positive("diff_l", None, self.diff_l)?;
        check(
            filter.a.is_finite() && filter.is_stable(),
            "filter_a",
            None,
            filter.a,
            "must satisfy |a| < 0.2 (filter (12) stable)",
        )?;
        check(
            filter.b.is_finite() && filter.b != 0.0,
            "filter_b",
            None,
            filter.b,
            "must be finite and non-zero",
        )
    }
}
