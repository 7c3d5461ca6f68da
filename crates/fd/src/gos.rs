//! The generalized observer scheme (GOS) of Section V: N observers (15), observer i ignoring
//! sensor i.
//!
//! ```text
//! χ̂1^(i)' = χ̂2^(i) + z1^(i)
//! χ̂2^(i)' = f̂(χ̂1^(i), χ̂2^(i), τ) + ρ^(i),    e^(i) = q̄ − χ̂1^(i),  ė^(i) = v̂ − χ̂2^(i)
//! ```
//!
//! f̂ = B⁻¹(χ̂1^(i)) (τ − n̂(χ̂1^(i), χ̂2^(i))) is evaluated at the observer's *own* position
//! estimate, not at q̄: that is what lets observer i run component i on the model alone.
//!
//! Components j ≠ i are driven by the chosen law on component j:
//! - super-twisting (17), with the position error e_j^(i) as sliding variable as in (7) (reading
//!   4): z1_j = λ_j √|e_j| sign e_j, ρ_j = α_j sign e_j;
//! - suboptimal (16), read like (10): ρ̇_j = δ_j W_j sign(σ_j − ½ σ_jM), σ_j = ė_j + β e_j,
//!   z1 = 0. The printed (16) assigns ρ_j (not ρ̇_j) = δ W sign(·); we integrate it as in (10)
//!   because the paper says the laws are "analogous to that defined for the actuators" and a
//!   suboptimal law is by construction a law on the derivative of the injection (ρ continuous).
//!
//! Component i of observer i: z1_i = 0 and the small local feedback (18),
//! ρ_i^(i) = Kp e_i^(i) + Kd ė_i^(i) (reading 5: the printed −Kd χ̂̇2 is read as damping of
//! the velocity error).
//!
//! Why isolation needs coupling through f̂: after a sensor fault Δq_s, every observer i ≠ s makes
//! χ̂1,s^(i) follow the faulty q̄_s and so evaluates f̂ at a wrong configuration; the mismatch
//! f(q) − f̂(q + Δq_s) appears in *all* its other components' injections (observer i is
//! "active"). Observer s alone follows the model on component s and stays "quiet". If f̂ did not
//! depend on the position of joint s (a double integrator), a constant Δq_s would leave only a
//! transient in the injections and could not be isolated.

#![forbid(unsafe_code)]

use robot::{Manipulator, Matrix, Vector};
use serde::{Deserialize, Serialize};

use super::ObserverInputs;
use super::laws::{Law, LawGains, LawState};
use robot::serde_array;

/// Gains of the local feedback (18) on the ignored component of each GOS observer.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LocalFeedback {
    /// Kp > 0 of the GOS local feedback (18) \[1/s²\].
    pub kp: f64,
    /// Kd > 0 of the GOS local feedback (18) \[1/s\].
    pub kd: f64,
}

/// GOS observer i (15): component i runs on the model with the local feedback (18).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GosObserver<const N: usize> {
    /// i (0-based): the sensor this observer ignores.
    index: usize,
    /// χ̂1^(i).
    chi1: Vector<N>,
    /// χ̂2^(i).
    chi2: Vector<N>,
    /// Law state; its component i is never used.
    law: LawState<N>,
    /// z1^(i) applied over the last step.
    z1: Vector<N>,
    /// ρ^(i) applied over the last step (component i: the value of (18)).
    rho: Vector<N>,
}

impl<const N: usize> GosObserver<N> {
    /// Observer `index` (0-based), χ̂1^(i)(0) = q̄(0), χ̂2^(i)(0) = 0, ρ(0) = 0.
    pub fn new(index: usize, law: Law, q0: &Vector<N>) -> Self {
        assert!(
            index < N,
            "GOS observer index {index} out of range for N = {N}"
        );
        Self {
            index,
            chi1: *q0,
            chi2: Vector::zeros(),
            law: LawState::new(law, &Vector::zeros()),
            z1: Vector::zeros(),
            rho: Vector::zeros(),
        }
    }

    /// One explicit Euler step of length `h` (one evaluation of f̂ at the observer's own
    /// estimate, its configuration started from `near`, the model's at q̄).
    pub fn step<R: Manipulator<N>>(
        &mut self,
        model: &R,
        near: &R::Configuration,
        inputs: ObserverInputs<'_, N>,
        gains: &LawGains<N>,
        local: &LocalFeedback,
        h: f64,
    ) {
        let ObserverInputs {
            tau,
            q_bar,
            v_hat,
            sample_start,
        } = inputs;
        let e = q_bar - self.chi1;
        let e_dot = v_hat - self.chi2;
        let i = self.index;
        for j in 0..N {
            if j == i {
                // (18)
                self.z1[j] = 0.0;
                self.rho[j] = local.kp * e[j] + local.kd * e_dot[j];
            } else {
                let (z1, rho) = self
                    .law
                    .step_component(j, e[j], e_dot[j], sample_start, gains, h);
                self.z1[j] = z1;
                self.rho[j] = rho;
            }
        }
        let at = model.configuration_near(&self.chi1, near);
        let f_hat = model.forward_dynamics_at(&at, &self.chi2, tau);
        self.chi1 += (self.chi2 + self.z1) * h;
        self.chi2 += (f_hat + self.rho) * h;
    }
}

/// The bank of N GOS observers (Fig. 2).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GosBank<const N: usize> {
    #[serde(with = "serde_array")]
    observers: [GosObserver<N>; N],
}

impl<const N: usize> GosBank<N> {
    /// All N observers started at q̄(0).
    pub fn new(law: Law, q0: &Vector<N>) -> Self {
        Self {
            observers: std::array::from_fn(|i| GosObserver::new(i, law, q0)),
        }
    }

    /// One step of every observer; `near` is the model's configuration at q̄.
    pub fn step<R: Manipulator<N>>(
        &mut self,
        model: &R,
        near: &R::Configuration,
        inputs: ObserverInputs<'_, N>,
        gains: &LawGains<N>,
        local: &LocalFeedback,
        h: f64,
    ) {
        for obs in &mut self.observers {
            obs.step(model, near, inputs, gains, local, h);
        }
    }

    /// The raw injections of the last step: column i is ρ^(i), row k its component k.
    pub fn rho(&self) -> Matrix<N> {
        Matrix::from_fn(|k, i| self.observers[i].rho[k])
    }
}
