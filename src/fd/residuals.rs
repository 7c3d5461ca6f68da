//! Residuals: the actuator residual r_τ of (13)/(21) and the sensor residual r_q of Table I with
//! the thresholds (19)-(20).

#![forbid(unsafe_code)]

use robot::{Matrix, Vector};
use serde::{Deserialize, Serialize};

/// Actuator residuals (13): r_τ,i = |Δτ̂_i| > T_τ,i.
pub fn actuator_residuals<const N: usize>(dtau_hat: &Vector<N>, t_tau: &Vector<N>) -> [bool; N] {
    std::array::from_fn(|i| dtau_hat[i].abs() > t_tau[i])
}

/// The state of one GOS observer against the thresholds T_q (Table I).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Activity {
    /// (19): some component k ≠ i has |ρ̃_k^(i)| > T_q,k (a "ρ^(i) ≠ 0" entry of Table I).
    Active,
    /// (20): every component k ≠ i has |ρ̃_k^(i)| < T_q,k (a "ρ^(i) = 0" entry).
    Quiet,
    /// Neither: the largest component sits exactly on its threshold.
    Undecided,
}

/// Activity of observer `i` from its filtered injections ρ̃^(i) (component i, the local feedback
/// (18), is not part of the test).
pub fn observer_activity<const N: usize>(
    i: usize,
    rho_filtered: &Vector<N>,
    t_q: &Vector<N>,
) -> Activity {
    let mut quiet = true;
    for k in (0..N).filter(|&k| k != i) {
        let r = rho_filtered[k].abs();
        if r > t_q[k] {
            return Activity::Active;
        }
        if r >= t_q[k] {
            quiet = false;
        }
    }
    if quiet {
        Activity::Quiet
    } else {
        Activity::Undecided
    }
}

/// Sensor residuals from Table I: r_q,i = 1 iff observer i is quiet and every other observer is
/// active (column i of Table I). `rho_filtered` has ρ̃^(i) in column i.
///
/// At most one r_q,i can be set: two quiet observers contradict each other's column.
pub fn sensor_residuals<const N: usize>(rho_filtered: &Matrix<N>, t_q: &Vector<N>) -> [bool; N] {
    let activity: [Activity; N] =
        std::array::from_fn(|i| observer_activity(i, &rho_filtered.column(i).into_owned(), t_q));
    std::array::from_fn(|i| {
        activity[i] == Activity::Quiet && (0..N).all(|j| j == i || activity[j] == Activity::Active)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn actuator_residual_is_strict() {
        let r = actuator_residuals(&Vector3::new(1.0, -2.5, 0.5), &Vector3::new(1.0, 2.0, 0.1));
        assert_eq!(r, [false, true, true]);
    }

    #[test]
    fn table_i_columns() {
        let t = Vector3::new(1.0, 1.0, 1.0);
        // Sensor 2 fault (index 1): observer 2 quiet, 1 and 3 active. The diagonal (local
        // feedback) is large and must not matter.
        let rho = Matrix3::from_columns(&[
            Vector3::new(9.0, 3.0, 0.0),
            Vector3::new(0.2, 9.0, -0.3),
            Vector3::new(0.0, -2.0, 9.0),
        ]);
        assert_eq!(sensor_residuals(&rho, &t), [false, true, false]);
        // Observer 3 quiet too: no column of Table I fits.
        let mut rho2 = rho;
        rho2[(1, 2)] = 0.5;
        assert_eq!(sensor_residuals(&rho2, &t), [false, false, false]);
        // Everyone active (e.g. an actuator fault): no r_q.
        let mut rho3 = rho;
        rho3[(0, 1)] = 1.5;
        assert_eq!(sensor_residuals(&rho3, &t), [false, false, false]);
        // Exactly on a threshold: undecided, neither (19) nor (20).
        assert_eq!(
            observer_activity(0, &Vector3::new(0.0, 1.0, 0.0), &t),
            Activity::Undecided
        );
        assert_eq!(
            observer_activity(0, &Vector3::new(5.0, 0.9, -0.9), &t),
            Activity::Quiet
        );
    }
}
