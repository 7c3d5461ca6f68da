//! The paper's own parameters: the law of every observer and its gains (7), (10)-(11), (16)-(17),
//! the GOS local feedback (18), the differentiator of q̄ and the filter (12).

use robot::Vector;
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
    /// Super-twisting λ_j of (7), (17).
    pub lambda: Vector<N>,
    /// Super-twisting α_j of (7), (17) \[rad/s²\]: must exceed the bound of the unknown input
    /// B⁻¹(Δτ − η) (8) for Δτ̂ to follow the fault rather than saturate at B α.
    pub alpha: Vector<N>,
    /// Suboptimal W_j = U_M,j of (10), (16) \[rad/s³\].
    pub u_m: Vector<N>,
    /// Suboptimal α* of (11), in (0, 3).
    pub alpha_star: f64,
    /// β > 0 of the suboptimal sliding variable σ'' = e2 + β e1 \[1/s\].
    pub beta: f64,
    /// Saturation z_max,j > 0 of the suboptimal injections z2_j, ρ_j \[rad/s²\] (see
    /// [`LawGains::z_max`]). It must exceed the largest fault acceleration to identify, and
    /// keep β z_max well below W = U_M.
    pub z_max: Vector<N>,
    /// Kp > 0 of the GOS local feedback (18) \[1/s²\].
    pub kp: f64,
    /// Kd > 0 of the GOS local feedback (18) \[1/s\].
    pub kd: f64,
    /// Order of the Levant differentiator of q̄ (see
    /// [`Differentiator`](crate::differentiator::Differentiator) for why 2 is the default).
    pub diff_order: DiffOrder,
    /// Bound L of the differentiator: |q̈| ≤ L for the first order \[rad/s²\], |q⃛| ≤ L for the
    /// second \[rad/s³\].
    pub diff_l: f64,
    /// Filter (12) a.
    pub filter_a: f64,
    /// Filter (12) b.
    pub filter_b: f64,
}

impl<const N: usize> PaperParams<N> {
    /// Check the group; the error names the first bad parameter, its index and value.
    pub fn validate(&self) -> Result<(), FdParamError> {
        for j in 0..N {
            positive("lambda", Some(j), self.lambda[j])?;
            positive("alpha", Some(j), self.alpha[j])?;
            positive("u_m", Some(j), self.u_m[j])?;
            positive("z_max", Some(j), self.z_max[j])?;
        }
        check(
            self.alpha_star.is_finite() && self.alpha_star > 0.0 && self.alpha_star < 3.0,
            "alpha_star",
            None,
            self.alpha_star,
            "must be in (0, 3) (11)",
        )?;
        positive("beta", None, self.beta)?;
        // Component i of GOS observer i follows q̄_i only through (18): without stiffness or
        // damping it runs (marginally) open loop on the model and drifts on its error.
        check(
            self.kp.is_finite() && self.kp > 0.0,
            "kp",
            None,
            self.kp,
            "must be finite and > 0 (local feedback (18))",
        )?;
        check(
            self.kd.is_finite() && self.kd > 0.0,
            "kd",
            None,
            self.kd,
            "must be finite and > 0 (local feedback (18))",
        )?;
        positive("diff_l", None, self.diff_l)?;
        check(
            self.filter_a.is_finite() && self.filter().is_stable(),
            "filter_a",
            None,
            self.filter_a,
            "must satisfy |a| < 0.2 (filter (12) stable)",
        )?;
        check(
            self.filter_b.is_finite() && self.filter_b != 0.0,
            "filter_b",
            None,
            self.filter_b,
            "must be finite and non-zero",
        )
    }

    /// The gains of the laws.
    pub fn law_gains(&self) -> LawGains<N> {
        LawGains {
            lambda: self.lambda,
            alpha: self.alpha,
            u_m: self.u_m,
            alpha_star: self.alpha_star,
            beta: self.beta,
            z_max: self.z_max,
        }
    }

    /// The GOS local feedback (18).
    pub fn local_feedback(&self) -> LocalFeedback {
        LocalFeedback {
            kp: self.kp,
            kd: self.kd,
        }
    }

    /// The filter (12) coefficients.
    pub fn filter(&self) -> FilterCoefficients {
        FilterCoefficients {
            a: self.filter_a,
            b: self.filter_b,
        }
    }
}
