//! Robust exact (Levant) differentiator of the measured positions q̄, per joint.
//!
//! The joint velocities are not measured, but the suboptimal law (10) needs σ'' = e2 + β e1 with
//! e2 = q̇ − χ̂2, and the local feedback (18) needs the velocity error too. The paper writes e2
//! with the true velocity; its robust differentiator (the "second option" of Section IV-D) finds
//! σ''_M, not q̇. Here a differentiator of q̄ gives the velocity and a peak detector σ''_M
//! ([`PeakDetector`](super::laws::PeakDetector), reading 3). Two orders of Levant's
//! differentiator are available ([`DiffOrder`]), discretised with explicit Euler on the
//! observers' internal step h, started at z0 = q̄(0) and all derivatives 0:
//!
//! First order (Levant 1998), L a bound of |q̈|:
//!
//! ```text
//! ż0 = v0 = z1 − 1.5 L^½ |z0 − q̄|^½ sign(z0 − q̄),    ż1 = −1.1 L sign(z0 − q̄)
//! ```
//!
//! Second order (Levant 2003, recursive form), L a bound of |q⃛|:
//!
//! ```text
//! ż0 = v0 = z1 − 2 L^⅓ |z0 − q̄|^⅔ sign(z0 − q̄)
//! ż1 = v1 = z2 − 1.5 L^½ |z1 − v0|^½ sign(z1 − v0)
//! ż2 = −1.1 L sign(z2 − v1)
//! ```
//!
//! The constants 1.1, 1.5, 2 are Levant's (1998: α = 1.1 C, λ = 1.5 √C; 2003: λ0 = 1.1,
//! λ1 = 1.5, λ2 = 2). The output v̂ = z1 estimates q̇. With sampling step h, z1 is accurate to
//! O(L h) for the first order and O(L h²) for the second (Levant 2003, Th. 6).
//!
//! Why the second order is the default: at h = 1 ms the first-order z1 chatters by ±1.1 L h
//! every step (0.11 rad/s for L = 100 rad/s², a modest bound for a robot's q̈). That noise swamps
//! σ'' of the suboptimal law, whose peak detector then finds an "extremum" at nearly every
//! sample and the observer diverges (measured on a double integrator: see the `uio` tests). The
//! second order with L = 100 rad/s³ gives z1 to ≈ 5e-4 rad/s on the same signal, and the law
//! converges. Its price: after an abrupt jump Δ of q̈ (an abrupt actuator fault) z2 slews at
//! 1.1 L, so the velocity estimate is off for about |Δ| / (1.1 L).

#![forbid(unsafe_code)]

use robot::{Vector, math};
use serde::{Deserialize, Serialize};

use super::laws::sign;

/// Order of the Levant differentiator. As an integer parameter: 1 or 2 ([`TryFrom<i32>`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum DiffOrder {
    /// First order: L bounds |q̈|.
    First,
    /// Second order: L bounds |q⃛|.
    #[default]
    Second,
}

impl TryFrom<i32> for DiffOrder {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(DiffOrder::First),
            2 => Ok(DiffOrder::Second),
            other => Err(other),
        }
    }
}

impl From<DiffOrder> for i32 {
    fn from(o: DiffOrder) -> i32 {
        match o {
            DiffOrder::First => 1,
            DiffOrder::Second => 2,
        }
    }
}

/// Levant's robust exact differentiator on N channels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Differentiator<const N: usize> {
    order: DiffOrder,
    /// L.
    l: f64,
    /// Gain of the innermost (position) correction: 1.5 L^½ (first order), 2 L^⅓ (second).
    k0: f64,
    /// Gain of the second-order velocity correction, 1.5 L^½ (unused by the first order).
    k1: f64,
    /// z0: estimate of q̄.
    z0: Vector<N>,
    /// z1: estimate of q̄̇, the output v̂.
    z1: Vector<N>,
    /// z2: estimate of q̄̈ (second order; stays 0 for the first order).
    z2: Vector<N>,
}

impl<const N: usize> Differentiator<N> {
    /// A differentiator of `order` with the bound `l`, started at z0 = q̄(0), z1 = z2 = 0.
    pub fn new(order: DiffOrder, l: f64, q0: &Vector<N>) -> Self {
        let mut d = Self {
            order,
            l,
            k0: 0.0,
            k1: 0.0,
            z0: *q0,
            z1: Vector::zeros(),
            z2: Vector::zeros(),
        };
        d.set_bound(l);
        d
    }

    /// The same state with a new bound L (a change of L while running).
    pub fn set_bound(&mut self, l: f64) {
        self.l = l;
        (self.k0, self.k1) = match self.order {
            DiffOrder::First => (1.5 * l.sqrt(), 0.0),
            DiffOrder::Second => (2.0 * math::cbrt(l), 1.5 * l.sqrt()),
        };
    }

    /// z2, the estimate of q̄̈ after the last step (0 for the first order).
    pub fn acceleration(&self) -> &Vector<N> {
        &self.z2
    }

    /// One explicit Euler step of length `h` on the sample `q_bar` = q̄(t_k).
    ///
    /// Returns the velocity estimate v̂(t_k) = z1(t_k), the state before the update (z1 at t_k is
    /// a function of all samples before t_k; the current sample enters z1(t_k+1)).
    pub fn step(&mut self, q_bar: &Vector<N>, h: f64) -> Vector<N> {
        let v_hat = self.z1;
        let (l, k0, k1) = (self.l, self.k0, self.k1);
        match self.order {
            DiffOrder::First => {
                for j in 0..N {
                    let e = self.z0[j] - q_bar[j];
                    let s = sign(e);
                    let v0 = self.z1[j] - k0 * e.abs().sqrt() * s;
                    self.z0[j] += h * v0;
                    self.z1[j] -= h * 1.1 * l * s;
                }
            }
            DiffOrder::Second => {
                for j in 0..N {
                    let e0 = self.z0[j] - q_bar[j];
                    // |e0|^⅔ as (|e0|^⅓)²: one cbrt instead of a powf.
                    let c = math::cbrt(e0.abs());
                    let v0 = self.z1[j] - k0 * (c * c) * sign(e0);
                    let e1 = self.z1[j] - v0;
                    let v1 = self.z2[j] - k1 * e1.abs().sqrt() * sign(e1);
                    let e2 = self.z2[j] - v1;
                    self.z0[j] += h * v0;
                    self.z1[j] += h * v1;
                    self.z2[j] -= h * 1.1 * l * sign(e2);
                }
            }
        }
        v_hat
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// Largest |v̂ − cos t| over t in [t_from, t_end] for q̄ = sin t at step h; channel 2 is a
    /// constant, whose derivative estimate must go (and stay) near 0.
    fn max_error_on_sine(order: DiffOrder, l: f64, h: f64, t_from: f64, t_end: f64) -> f64 {
        let mut d = Differentiator::<2>::new(order, l, &Vector2::new(0.0, 1.0));
        let steps = (t_end / h).round() as usize;
        let mut worst: f64 = 0.0;
        for k in 0..steps {
            let t = k as f64 * h;
            let v = d.step(&Vector2::new(math::sin(t), 1.0), h);
            if t >= t_from {
                worst = worst.max((v[0] - math::cos(t)).abs()).max(v[1].abs());
            }
        }
        worst
    }

    #[test]
    fn differentiates_a_sine() {
        let h = 1e-3;
        // All derivatives of sin t are bounded by 1; L = 2 is the usual margin. Tolerances:
        // about 2× the measured maxima after a 2 s start transient (printed), which sit at the
        // orders of the theory: O(L h) = 2e-3 for the first order, O(L h²) for the second.
        let e1 = max_error_on_sine(DiffOrder::First, 2.0, h, 2.0, 20.0);
        // The second order with a small L converges slowly from its start (z1 = 0 vs cos 0 = 1,
        // z2 slewing at 1.1 L): judged after 10 s.
        let e2 = max_error_on_sine(DiffOrder::Second, 2.0, h, 10.0, 30.0);
        // With the default bound L = 100 (a robot under faults) both lose precision, the first
        // order by its ±1.1 L h chattering.
        let e1_100 = max_error_on_sine(DiffOrder::First, 100.0, h, 1.0, 20.0);
        let e2_100 = max_error_on_sine(DiffOrder::Second, 100.0, h, 1.0, 20.0);
        println!(
            "Levant differentiator, sin t, h = 1 ms, max |v̂ − cos t|: first order L = 2: {e1:.2e}, \
             L = 100: {e1_100:.2e}; second order L = 2: {e2:.2e}, L = 100: {e2_100:.2e}"
        );
        assert!(e1 < 1.2e-2, "{e1}");
        assert!(e2 < 1e-3, "{e2}");
        assert!(e1_100 < 0.35, "{e1_100}");
        assert!(e2_100 < 2e-3, "{e2_100}");
    }

    #[test]
    fn order_from_integer() {
        assert_eq!(DiffOrder::try_from(1), Ok(DiffOrder::First));
        assert_eq!(DiffOrder::try_from(2), Ok(DiffOrder::Second));
        assert_eq!(DiffOrder::try_from(3), Err(3));
        assert_eq!(i32::from(DiffOrder::Second), 2);
    }
}
