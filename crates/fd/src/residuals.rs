//! Residuals: the actuator residual r_τ of (13)/(21) and the sensor residual r_q of Table I with
//! the thresholds (19)-(20).

#![forbid(unsafe_code)]

use robot::{Matrix, Vector, math};
use serde::{Deserialize, Serialize};

/// How the actuator thresholds of (13) are set. As an integer parameter: 1 or 2
/// ([`TryFrom<i32>`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ThresholdMode {
    /// T_τ,j fixed (the paper's (13)).
    #[default]
    Fixed,
    /// T_τ,j plus a bound of the model error that follows the configuration
    /// ([`configuration_load`]), filtered by (12) like Δτ̂.
    Configuration,
}

impl TryFrom<i32> for ThresholdMode {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(ThresholdMode::Fixed),
            2 => Ok(ThresholdMode::Configuration),
            other => Err(other),
        }
    }
}

impl From<ThresholdMode> for i32 {
    fn from(m: ThresholdMode) -> i32 {
        match m {
            ThresholdMode::Fixed => 1,
            ThresholdMode::Configuration => 2,
        }
    }
}

/// The coefficients of the configuration-dependent part of the thresholds, per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadCoefficients<'a, const N: usize> {
    /// c_g,j: relative uncertainty of the gravity torque ĝ_j \[1\].
    pub c_g: &'a Vector<N>,
    /// c_b,j: relative uncertainty of the inertial torque (B̂ v̇)_j \[1\].
    pub c_b: &'a Vector<N>,
    /// T_rev,j: allowance at a velocity reversal of joint j \[N m\].
    pub t_rev: &'a Vector<N>,
    /// v_rev: velocity width of the reversal allowance \[rad/s\].
    pub v_rev: f64,
}

/// The model-error bound that the threshold of joint j follows before the filter (12):
/// c_g,j |ĝ_j(q̄)| + c_b,j |(B̂(q̄) v̇)_j| + T_rev,j exp(−|v̂_j| / v_rev).
///
/// Δτ̂ = F * (Δτ − η) with η the model error; F (12) has a non-negative impulse response, so
/// |F * η| ≤ F * |η|: a bound of |η| sample by sample, filtered like Δτ̂, bounds the fault-free
/// |Δτ̂|. The gravity and inertia errors of a mis-modelled arm scale with ĝ and B̂ v̇; at a
/// velocity reversal the Coulomb term of n̂(q̄, χ̂2) switches on the observer's velocity, not the
/// arm's (measured in reports/threshold-sources-c28c04b.md).
pub fn configuration_load<const N: usize>(
    gravity: &Vector<N>,
    inertial: &Vector<N>,
    v_hat: &Vector<N>,
    c: &LoadCoefficients<'_, N>,
) -> Vector<N> {
    Vector::<N>::from_fn(|j, _| {
        c.c_g[j] * gravity[j].abs()
            + c.c_b[j] * inertial[j].abs()
            + c.t_rev[j] * math::exp(-v_hat[j].abs() / c.v_rev)
    })
}

/// The allowance that T_q,k takes at a velocity reversal of joint k before the filter (12):
/// c_q,k |v̇̂_k| exp(−|v̂_k| / v_rev), beyond the paper.
///
/// At a reversal the Coulomb term of f̂(χ̂1^(i), χ̂2^(i)) switches on the observer's velocity,
/// which lags the arm's: every observer's component k then injects what the switch leaves,
/// which looks like a fault of sensor k in Table I (observer k alone ignores component k).
/// The lagging band is crossed in a time inversely proportional to the acceleration there, so
/// the injection grows with |q̈_k| at the crossing (measured: its filtered peak is 0.22-0.29
/// × |q̈_k| on the Panda's wrist for |q̈_k| ≤ 4 rad/s², scripts/friction_refinements.py): a bound
/// proportional to |v̇̂| carries a log's reversals over to faster ones.
pub fn reversal_allowance<const N: usize>(
    v_hat: &Vector<N>,
    acceleration: &Vector<N>,
    c_q_rev: &Vector<N>,
    v_rev: f64,
) -> Vector<N> {
    Vector::<N>::from_fn(|k, _| {
        c_q_rev[k] * acceleration[k].abs() * math::exp(-v_hat[k].abs() / v_rev)
    })
}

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
    fn the_configuration_load_follows_gravity_inertia_and_reversals() {
        let (c_g, c_b, t_rev) = (
            Vector3::new(0.1, 0.2, 0.0),
            Vector3::new(0.0, 0.5, 0.1),
            Vector3::new(4.0, 0.0, 1.0),
        );
        let c = LoadCoefficients {
            c_g: &c_g,
            c_b: &c_b,
            t_rev: &t_rev,
            v_rev: 0.05,
        };
        let load = configuration_load(
            &Vector3::new(-200.0, 30.0, 2.0),
            &Vector3::new(7.0, -4.0, 3.0),
            &Vector3::new(0.0, 1.0, 0.05),
            &c,
        );
        // 0.1·200 + 4·e⁰; 0.2·30 + 0.5·4; 0.1·3 + 1·e⁻¹.
        let expected = Vector3::new(24.0, 8.0, 0.3 + math::exp(-1.0));
        assert!((load - expected).amax() < 1e-12, "{load:?}");
        // Only magnitudes count: the sign of g, B v̇, v̂ does not.
        let flipped = configuration_load(
            &Vector3::new(200.0, -30.0, -2.0),
            &Vector3::new(-7.0, 4.0, -3.0),
            &Vector3::new(0.0, -1.0, -0.05),
            &c,
        );
        assert_eq!(load, flipped);
        // Far from a reversal and without load, the fixed threshold is all that is left.
        let zero = configuration_load(
            &Vector3::zeros(),
            &Vector3::zeros(),
            &Vector3::new(10.0, 10.0, 10.0),
            &c,
        );
        assert!(zero.amax() < 1e-80, "{zero:?}");
        assert_eq!(ThresholdMode::try_from(2), Ok(ThresholdMode::Configuration));
        assert_eq!(ThresholdMode::try_from(0), Err(0));
        assert_eq!(i32::from(ThresholdMode::Fixed), 1);
    }

    #[test]
    fn the_reversal_allowance_grows_with_the_acceleration_near_zero_velocity() {
        let c = Vector3::new(2.0, 0.0, 1.0);
        let got = reversal_allowance(
            &Vector3::new(0.0, 0.0, -0.05),
            &Vector3::new(-3.0, 5.0, 4.0),
            &c,
            0.05,
        );
        // 2·3·e⁰; c = 0 is off; 1·4·e⁻¹.
        let expected = Vector3::new(6.0, 0.0, 4.0 * math::exp(-1.0));
        assert!((got - expected).amax() < 1e-12, "{got:?}");
        let fast = reversal_allowance(
            &Vector3::new(10.0, 10.0, 10.0),
            &Vector3::new(5.0, 5.0, 5.0),
            &c,
            0.05,
        );
        assert!(fast.amax() < 1e-80, "{fast:?}");
    }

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
