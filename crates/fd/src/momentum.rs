//! The generalized-momentum observer (De Luca and Mattone, ICRA 2003/2005; Haddadin et al.,
//! IEEE T-RO 2017): the baseline against which the paper's UIO (4) is compared
//! (`actuator_observer = 2`).
//!
//! With p = B(q) q̇ the arm obeys ṗ = τ + Δτ − β(q, q̇), β = g + friction − Cᵀ(q, q̇) q̇
//! (Ḃ = C + Cᵀ), so with the nominal model
//!
//! ```text
//! r(t) = K_O [ p(t) − p(0) − ∫₀ᵗ (τ − β̂(q̄, v̂) + r) ds ],   i.e.  ṙ = K_O (Δτ − r)
//! ```
//!
//! is a first-order filtered estimate of the unknown joint torque Δτ − η (η the model error),
//! with no q̈ and no inversion of B. q = q̄ and q̇ = v̂ from the project's differentiator of q̄.
//!
//! Discretisation at the internal step h: the increment of p − ∫(τ − β̂) over the step just
//! ended is its mean unknown torque u times h. τ is held over each step from the step that
//! received it (the controller's zero-order hold), so that increment was driven by the
//! previous step's τ; β̂ varies along the path and is integrated by the trapezoid rule. r
//! follows ṙ = K_O (u − r) with u held over the step, solved exactly: r ← a r + (1 − a) u,
//! a = exp(−K_O h). The first step after a start only records p(0).

#![forbid(unsafe_code)]

use robot::{Matrix, Vector};
use serde::{Deserialize, Serialize};

/// The momentum observer's state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MomentumObserver<const N: usize> {
    /// r, the residual: estimate of Δτ − η \[N m\].
    r: Vector<N>,
    /// p = B̂(q̄) v̂ at the last step \[N m s\].
    p_prev: Vector<N>,
    /// β̂ at the last step \[N m\].
    beta_prev: Vector<N>,
    /// τ of the last step, which acted over the step since \[N m\].
    tau_prev: Vector<N>,
    /// Whether p(0) has been recorded.
    started: bool,
}

impl<const N: usize> Default for MomentumObserver<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> MomentumObserver<N> {
    /// r = 0; the first step records p(0).
    pub fn new() -> Self {
        Self {
            r: Vector::zeros(),
            p_prev: Vector::zeros(),
            beta_prev: Vector::zeros(),
            tau_prev: Vector::zeros(),
            started: false,
        }
    }

    /// One step of length `h`: `inertia` = B̂(q̄), `beta` = β̂(q̄, v̂), `decay` = exp(−K_O h) per
    /// joint ([`decay`]).
    pub fn step(
        &mut self,
        inertia: &Matrix<N>,
        beta: &Vector<N>,
        tau: &Vector<N>,
        v_hat: &Vector<N>,
        decay: &Vector<N>,
        h: f64,
    ) {
        let p = inertia * v_hat;
        if self.started {
            // Mean of Δτ − η over the step: what the momentum gained beyond the known torques.
            let u = (p - self.p_prev) / h - self.tau_prev + (beta + self.beta_prev) * 0.5;
            for j in 0..N {
                self.r[j] = decay[j] * self.r[j] + (1.0 - decay[j]) * u[j];
            }
        }
        self.started = true;
        self.p_prev = p;
        self.beta_prev = *beta;
        self.tau_prev = *tau;
    }

    /// The residual r \[N m\].
    pub fn r(&self) -> &Vector<N> {
        &self.r
    }
}

/// a_j = exp(−K_O,j h): the exact one-step decay of ṙ = K_O (u − r).
pub fn decay<const N: usize>(k_o: &Vector<N>, h: f64) -> Vector<N> {
    k_o.map(|k| robot::math::exp(-k * h))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_models::rk4_step;
    use nalgebra::Vector3;
    use robot::{Manipulator, Planar3, math};

    /// The exact model (the 3-link arm, gravity, Coriolis and Coulomb friction), the exact
    /// velocity, a PD plus gravity controller held over each 1 ms step, and a step Δτ: r follows
    /// 1 − exp(−K_O t) and settles on Δτ; what is left is the trapezoid's error on the known
    /// torques.
    #[test]
    fn follows_a_torque_step_as_a_first_order_filter() {
        let arm = Planar3::default();
        let (h, k_o) = (1e-3, Vector3::new(20.0, 40.0, 80.0));
        let decay = decay(&k_o, h);
        let dtau = Vector3::new(-5.0, 3.0, 1.0);
        let t_on = 1.0;
        let q_ref = |t: f64| {
            Vector3::new(
                0.3 * math::sin(1.3 * t),
                -0.5 + 0.4 * math::sin(0.7 * t + 1.0),
                0.2 * math::sin(2.0 * t),
            )
        };
        let (mut q, mut qd) = (q_ref(0.0), Vector3::zeros());
        let mut obs = MomentumObserver::<3>::new();
        let mut worst_tracking = 0.0f64;
        for k in 0..3000 {
            let t = k as f64 * h;
            let tau = arm.gravity(&q) + (q_ref(t) - q) * 400.0 - qd * 40.0;
            let (b, beta) = arm.inertia_and_beta(&q, &qd);
            obs.step(&b, &beta, &tau, &qd, &decay, h);
            let fault = if t >= t_on { dtau } else { Vector3::zeros() };
            (q, qd) = rk4_step(&arm, &q, &qd, t, h, 4, |_| tau + fault);
            if t >= t_on + 0.5 {
                // After 0.5 s every joint is past 10 time constants (the slowest K_O = 20).
                worst_tracking = worst_tracking.max((obs.r() - dtau).amax());
            } else if t < t_on - 1e-9 {
                assert!(obs.r().amax() < 1e-2, "before the step: {:?}", obs.r());
            }
        }
        println!("momentum observer, exact model: max |r − Δτ| after 0.5 s = {worst_tracking:.2e}");
        // Relative to the smallest step component (1 N m): well below the issue's 0.5 %.
        assert!(worst_tracking < 1e-3, "{worst_tracking}");
    }
}
