//! The nominal dynamics f̂ of (3), with the inertia factorisation shared within a step.

#![forbid(unsafe_code)]

use nalgebra::{Cholesky, Const};
use robot::{Matrix, Vector};

/// A factorisation of B(q) computed once and used for every solve with it in the same step.
///
/// Cholesky (B is SPD for any physical manipulator); the general inverse if B is not numerically
/// SPD, and a zero solution if B is singular, as [`robot::solve_spd`] does (LU's solve would need
/// `Const<N>: DimMin`, which a generic const N cannot name on nalgebra 0.35).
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
