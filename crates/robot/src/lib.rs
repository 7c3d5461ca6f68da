//! Manipulator dynamics shared by the plant and the observers.
//!
//! Model (1) of the paper: τ = B(q) q̈ + C(q, q̇) q̇ + g(q) + F_v q̇ (+ Coulomb friction in the plant),
//! written n(q, q̇) = C q̇ + g + friction. [`Planar3`] is the 3-link planar arm in a vertical plane
//! (COMAU SMART3-S2 constrained as in the paper, representative parameters); [`SerialChain`] any
//! serial arm, by CRBA, RNEA and ABA, from data or (feature `urdf`) from a URDF.

#![forbid(unsafe_code)]

mod chain;
#[cfg(feature = "fmi")]
pub mod fmi;
pub mod math;
mod params;
mod planar3;
pub mod serde_array;

use nalgebra::{SMatrix, SVector};

pub use chain::{ChainConfiguration, ChainError, ChainJoint, JointKind, SerialChain};
#[cfg(feature = "urdf")]
pub use chain::{ChainDescription, SideFile, SideJoint};
pub use params::{ParamError, Planar3Params, Requirement};
pub use planar3::{Planar3, Trig as Planar3Trig};

/// Joint-space vector.
pub type Vector<const N: usize> = SVector<f64, N>;
/// Joint-space matrix.
pub type Matrix<const N: usize> = SMatrix<f64, N, N>;

/// Dynamics of an N-joint manipulator in the form (1) of the paper.
pub trait Manipulator<const N: usize> {
    /// What the model computes from q alone (sines and cosines, body poses), so that several
    /// evaluations at one q share it: the observers evaluate the model at q̄ several times per
    /// 1 ms sample (the UIO's steps, the kink test of the next sample).
    type Configuration: Clone + std::fmt::Debug + Send + Sync;

    /// The configuration-dependent part of the model at q.
    fn configuration(&self, q: &Vector<N>) -> Self::Configuration;

    /// [`Manipulator::configuration`] at q, which may start from `near`, a configuration at a
    /// q close to it (angle addition from its sines and cosines instead of new ones): a GOS
    /// observer's χ̂1^(i) stays close to q̄. The same values to rounding; by default it ignores
    /// `near`.
    fn configuration_near(
        &self,
        q: &Vector<N>,
        _near: &Self::Configuration,
    ) -> Self::Configuration {
        self.configuration(q)
    }

    /// B(q) at a configuration.
    fn inertia_at(&self, c: &Self::Configuration) -> Matrix<N>;

    /// n(q, q̇) at a configuration.
    fn n_at(&self, c: &Self::Configuration, qd: &Vector<N>) -> Vector<N>;

    /// g(q) at a configuration.
    fn gravity_at(&self, c: &Self::Configuration) -> Vector<N>;

    /// f̂ = B⁻¹(q) (τ − n(q, q̇)) at a configuration (by default Cholesky, as
    /// [`Manipulator::forward_dynamics`]).
    fn forward_dynamics_at(
        &self,
        c: &Self::Configuration,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        solve_spd(&self.inertia_at(c), &(tau - self.n_at(c, qd)))
    }

    /// Inertia matrix B(q), reflected rotor inertias kr² Jm included on the diagonal.
    fn inertia(&self, q: &Vector<N>) -> Matrix<N>;
    /// C(q, q̇) from the Christoffel symbols of B, so that Ḃ − 2C is skew-symmetric.
    fn coriolis(&self, q: &Vector<N>, qd: &Vector<N>) -> Matrix<N>;
    /// Gravity torques g(q) = ∂U/∂q.
    fn gravity(&self, q: &Vector<N>) -> Vector<N>;
    /// Friction torques (viscous F_v q̇, plus smoothed Coulomb where the model has it).
    fn friction(&self, qd: &Vector<N>) -> Vector<N>;
    /// The smoothed Coulomb part of [`Manipulator::friction`], F_c tanh(q̇ / v_c) (none by
    /// default).
    fn coulomb(&self, _qd: &Vector<N>) -> Vector<N> {
        Vector::<N>::zeros()
    }

    /// Cᵀ(q, q̇) q̇, which the generalized-momentum observer needs: for p = B q̇,
    /// ṗ = τ + Cᵀ q̇ − g − friction (Ḃ = C + Cᵀ). It equals ∂T/∂q = ½ q̇ᵀ (∂B/∂q_j) q̇, so it
    /// does not depend on which factorisation C of the Coriolis terms is chosen.
    fn coriolis_transpose_qd(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.coriolis(q, qd).transpose() * qd
    }

    /// (B(q), β(q, q̇)) with β = g(q) + friction(q̇) − Cᵀ(q, q̇) q̇, so that ṗ = τ − β for the
    /// generalized momentum p = B q̇ (De Luca and Mattone's notation). Implementors override it
    /// to share the trigonometry.
    fn inertia_and_beta(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        let beta = self.gravity(q) + self.friction(qd) - self.coriolis_transpose_qd(q, qd);
        (self.inertia(q), beta)
    }

    /// n(q, q̇) = C(q, q̇) q̇ + g(q) + friction(q̇).
    fn n(&self, q: &Vector<N>, qd: &Vector<N>) -> Vector<N> {
        self.coriolis(q, qd) * qd + self.gravity(q) + self.friction(qd)
    }

    /// (B(q), n(q, q̇)) together, for callers that need both every step (observers, the plant's
    /// integrator). Implementors override it to share the trigonometry between the two.
    fn inertia_and_n(&self, q: &Vector<N>, qd: &Vector<N>) -> (Matrix<N>, Vector<N>) {
        (self.inertia(q), self.n(q, qd))
    }

    /// q̈ = B⁻¹(q) (τ − n(q, q̇)), i.e. f̂ of (3). Solved by Cholesky (B is SPD); B and n come
    /// from [`Manipulator::inertia_and_n`], so one evaluation of the configuration suffices.
    fn forward_dynamics(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        let (b, n) = self.inertia_and_n(q, qd);
        solve_spd(&b, &(tau - n))
    }
}

/// Solve B x = b for SPD B by Cholesky, without allocation. Falls back to a general inverse
/// (LU with partial pivoting inside nalgebra) if B is not numerically SPD, and to zero if B is
/// singular; neither happens for a physical parameter set, which [`Planar3::new`] enforces.
pub fn solve_spd<const N: usize>(b: &Matrix<N>, rhs: &Vector<N>) -> Vector<N> {
    match b.cholesky() {
        Some(ch) => ch.solve(rhs),
        // `try_inverse`, not `lu().solve`: LU's solve needs `Const<N>: DimMin`, which a generic
        // const N cannot name on nalgebra 0.35; `try_inverse` has no such bound.
        None => b
            .try_inverse()
            .map_or_else(Vector::<N>::zeros, |inv| inv * rhs),
    }
}
