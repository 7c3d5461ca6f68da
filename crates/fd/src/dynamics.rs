//! The nominal dynamics f̂ of (3), with the inertia factorisation shared within a step.

#![forbid(unsafe_code)]

use nalgebra::{Cholesky, Const};
use robot::{Manipulator, Matrix, Vector};

/// A factorisation of B(q) computed once and used for every solve with it at the same q.
///
/// Cholesky (B is SPD for any physical manipulator); the general inverse if B is not numerically
/// SPD, and a zero solution if B is singular, as [`robot::solve_spd`] does (LU's solve would need
/// `Const<N>: DimMin`, which a generic const N cannot name on nalgebra 0.35).
#[derive(Clone, Debug)]
pub(crate) enum InertiaFactor<const N: usize> {
    Cholesky(Cholesky<f64, Const<N>>),
    Inverse(Option<Matrix<N>>),
}

impl<const N: usize> InertiaFactor<N> {
    /// Factorise B.
    pub(crate) fn new(b: &Matrix<N>) -> Self {
        match b.cholesky() {
            Some(ch) => InertiaFactor::Cholesky(ch),
            None => InertiaFactor::Inverse(b.try_inverse()),
        }
    }

    /// B⁻¹ rhs.
    pub(crate) fn solve(&self, rhs: &Vector<N>) -> Vector<N> {
        match self {
            InertiaFactor::Cholesky(ch) => ch.solve(rhs),
            InertiaFactor::Inverse(Some(inv)) => inv * rhs,
            InertiaFactor::Inverse(None) => Vector::zeros(),
        }
    }
}

/// The model at q̄, what depends on q̄ alone: its configuration (sines and cosines, body poses),
/// B(q̄) and its factorisation. Computed once per 1 ms sample (q̄ is held over it) and shared by
/// the UIO's steps of the sample, the kink test of the next sample (f̂ at q̄ of the sample
/// before) and the GOS observers, whose own configurations start from it
/// ([`Manipulator::configuration_near`]).
#[derive(Clone, Debug)]
pub(crate) struct AtQBar<const N: usize, C> {
    pub q: Vector<N>,
    pub configuration: C,
    pub b: Matrix<N>,
    pub factor: InertiaFactor<N>,
}

impl<const N: usize, C> AtQBar<N, C> {
    /// The model at `q`.
    pub fn new<R: Manipulator<N, Configuration = C>>(model: &R, q: &Vector<N>) -> Self {
        let configuration = model.configuration(q);
        let b = model.inertia_at(&configuration);
        Self {
            q: *q,
            factor: InertiaFactor::new(&b),
            configuration,
            b,
        }
    }

    /// f̂(q, q̇, τ) = B⁻¹(q) (τ − n̂(q, q̇)) (3) by the factorisation of B(q): the same bits
    /// whether or not `q` is this one's.
    pub fn forward_dynamics<R: Manipulator<N, Configuration = C>>(
        this: Option<&Self>,
        model: &R,
        q: &Vector<N>,
        qd: &Vector<N>,
        tau: &Vector<N>,
    ) -> Vector<N> {
        match this {
            Some(at) if at.q == *q => at.factor.solve(&(tau - model.n_at(&at.configuration, qd))),
            _ => {
                let at = Self::new(model, q);
                at.factor.solve(&(tau - model.n_at(&at.configuration, qd)))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector2};

    #[test]
    fn solves_spd_indefinite_and_singular() {
        let rhs = Vector2::new(1.0, 2.0);
        let spd = Matrix2::new(2.0, 0.5, 0.5, 1.0);
        assert!((spd * InertiaFactor::new(&spd).solve(&rhs) - rhs).amax() < 1e-14);
        let indefinite = Matrix2::new(1.0, 2.0, 2.0, 1.0);
        let f = InertiaFactor::new(&indefinite);
        assert!(matches!(f, InertiaFactor::Inverse(Some(_))));
        assert!((indefinite * f.solve(&rhs) - rhs).amax() < 1e-14);
        let singular = Matrix2::new(1.0, 1.0, 1.0, 1.0);
        assert_eq!(InertiaFactor::new(&singular).solve(&rhs), Vector2::zeros());
    }
}
