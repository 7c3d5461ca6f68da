//! Kinks of q̄: a step of the measured slope that the commanded torque does not explain, the
//! start (or end) of a sensor ramp.
//!
//! A sensor ramp q̄_j = q_j + c (t − t0) steps the slope of q̄_j by c at t0; an actuator fault
//! steps the *acceleration* (B⁻¹ Δτ), and so does a friction switch. Both are small against the
//! arm's own motion, which the model removes: over a window of W = W_b + 1 + W_a samples,
//!
//! r(i) = q̄(i) − Σ Σ f̂(q̄, q̄̇, τ)  (the double sum from the window's start, f̂ of (3), q̄̇ the
//! central difference of q̄)
//!
//! is the part of q̄ the commanded torque does not explain. Three explanations of r are
//! fitted by least squares, each with a quadratic in t as nuisance (what the model misses
//! slowly): nothing more; a *slope change* c at the centre sample (the hinge (t − t_c)⁺, a
//! sensor ramp); an *acceleration step* at one of the 2D + 1 samples around the centre
//! ((t − t_c − δ)⁺², an actuator fault, wherever it fell). With S the fit the hinge adds to the
//! nuisance and A_δ the fit each acceleration step adds,
//!
//! ρ = 1 − max_δ A_δ / S
//!
//! is at most 0 for an acceleration step wherever it falls (noise-free: −0.3 to −5 over ±8
//! samples around the centre), and reaches 0.8–0.98 for a slope change 4–6 samples before the
//! centre (0.45 at the centre itself: the acceleration steps before it fit a part of the
//! hinge). q̄_j kinks when |ĉ_j| > T_kink,j (rad: c Ts for a slope c) and ρ_j > [`RHO_MIN`],
//! so a ramp's start is found at a centre a few samples after it, and decided [`WA`] samples
//! later. The test needs no threshold of the acceleration, so a large actuator fault on a light
//! link, whose acceleration step falls anywhere within a sample, is no kink however large.
//! A step of q̄ (a jump) may also give one.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

use robot::Vector;

use robot::serde_array;

/// Samples before the tested one.
pub const WB: usize = 40;
/// Samples after the tested one: the decision comes this many samples late.
pub const WA: usize = 25;
/// The window.
const W: usize = WB + 1 + WA;
/// The acceleration step is tried at the centre and up to D samples on either side.
const D: usize = 3;
/// Share of the slope change's fit that no acceleration step may reach for a kink.
pub const RHO_MIN: f64 = 0.8;
/// The sampling period the detector is fed at \[s\].
const TS: f64 = super::filter::TS;

/// The least-squares geometry of the window, the same for every joint and sample.
#[derive(Clone, Debug, PartialEq)]
struct Basis {
    /// Orthonormal basis of the nuisance 1, t, t².
    nuisance: [[f64; W]; 3],
    /// The hinge orthogonalised against the nuisance, unit norm.
    hinge: [f64; W],
    /// ĉ = `slope` · e0, the hinge's least-squares coefficient.
    slope: [f64; W],
    /// The acceleration steps at δ = −D..=D, orthogonalised against the nuisance, unit norm.
    accel: [[f64; W]; 2 * D + 1],
}

fn dot(a: &[f64; W], b: &[f64; W]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `x` minus its projection on the orthonormal `basis` (twice, for rounding).
fn orthogonalise(mut x: [f64; W], basis: &[[f64; W]]) -> [f64; W] {
    for _ in 0..2 {
        for u in basis {
            let p = dot(&x, u);
            x.iter_mut().zip(u).for_each(|(xi, ui)| *xi -= p * ui);
        }
    }
    x
}

fn unit(x: [f64; W]) -> [f64; W] {
    let n = dot(&x, &x).sqrt();
    x.map(|v| v / n)
}

impl Basis {
    fn new() -> Self {
        // t in samples from the centre; the nuisance in t / W for its conditioning.
        let t: [f64; W] = std::array::from_fn(|i| i as f64 - WB as f64);
        let mut nuisance = [[0.0; W]; 3];
        for p in 0..3 {
            let col = t.map(|ti| {
                let s = ti / W as f64;
                [1.0, s, s * s][p]
            });
            nuisance[p] = unit(orthogonalise(col, &nuisance[..p]));
        }
        let h = orthogonalise(t.map(|ti| ti.max(0.0)), &nuisance);
        let hh = dot(&h, &h);
        let accel = std::array::from_fn(|k| {
            let delta = k as f64 - D as f64;
            unit(orthogonalise(
                t.map(|ti| (ti - delta).max(0.0) * (ti - delta).max(0.0)),
                &nuisance,
            ))
        });
        Self {
            nuisance,
            hinge: unit(h),
            slope: h.map(|v| v / hh),
            accel,
        }
    }

    /// (ĉ, ρ) of the window r.
    fn test(&self, r: &[f64; W]) -> (f64, f64) {
        let e0 = orthogonalise(*r, &self.nuisance);
        let s = dot(&self.hinge, &e0).powi(2);
        let a = self
            .accel
            .iter()
            .map(|u| dot(u, &e0).powi(2))
            .fold(0.0, f64::max);
        let rho = if s > 0.0 { 1.0 - a / s } else { 0.0 };
        (dot(&self.slope, &e0), rho)
    }
}

impl Default for Basis {
    fn default() -> Self {
        Self::new()
    }
}

/// The last W samples of q̄ and of f̂ (a ring), the torque of the last sample and how many
/// samples have been seen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KinkDetector<const N: usize> {
    #[serde(with = "serde_array")]
    q: [Vector<N>; W],
    /// f̂ at the sample of the same index (the newest one's is not known yet).
    #[serde(with = "serde_array")]
    accel: [Vector<N>; W],
    /// τ of the newest sample.
    tau: Vector<N>,
    /// Index of the newest sample.
    head: usize,
    seen: usize,
    #[serde(skip)]
    basis: Basis,
}

impl<const N: usize> KinkDetector<N> {
    /// No samples yet.
    pub fn new() -> Self {
        Self {
            q: [Vector::zeros(); W],
            accel: [Vector::zeros(); W],
            tau: Vector::zeros(),
            head: W - 1,
            seen: 0,
            basis: Basis::new(),
        }
    }

    /// Add the sample q̄(k) with its torque τ(k); `f_hat(q, q̇, τ)` is the model's q̈ (3).
    /// Returns whether q̄_j kinked by more than `t_kink[j]` at k − [`WA`].
    pub fn push(
        &mut self,
        q_bar: &Vector<N>,
        tau: &Vector<N>,
        f_hat: impl Fn(&Vector<N>, &Vector<N>, &Vector<N>) -> Vector<N>,
        t_kink: &Vector<N>,
    ) -> [bool; N] {
        let prev = self.head;
        self.head = (self.head + 1) % W;
        self.q[self.head] = *q_bar;
        self.seen = self.seen.saturating_add(1);
        if self.seen >= 3 {
            // f̂ of the sample before, with its central-difference velocity.
            let before = (prev + W - 1) % W;
            let v = (q_bar - self.q[before]) / (2.0 * TS);
            self.accel[prev] = f_hat(&self.q[prev], &v, &self.tau);
        }
        self.tau = *tau;
        let mut kink = [false; N];
        // The oldest sample's f̂ needs the one before it.
        if self.seen < W + 1 {
            return kink;
        }
        let oldest = (self.head + 1) % W;
        for (j, kj) in kink.iter_mut().enumerate() {
            let mut r = [0.0; W];
            let (mut x, mut v) = (0.0, 0.0);
            for (i, ri) in r.iter_mut().enumerate() {
                let k = (oldest + i) % W;
                *ri = self.q[k][j] - x;
                let a = self.accel[k][j];
                x += TS * v + 0.5 * TS * TS * a;
                v += TS * a;
            }
            let (c, rho) = self.basis.test(&r);
            *kj = c.abs() > t_kink[j] && rho > RHO_MIN;
        }
        kink
    }
}

impl<const N: usize> Default for KinkDetector<N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// A double integrator q̈ = τ + `unseen` (unit inertia: `unseen` is a torque the model does
    /// not know, an actuator fault) with q̄_0 = q_0 + `sensor`(t). The samples at which joint 0
    /// kinked.
    fn run(unseen: impl Fn(f64) -> f64, sensor: impl Fn(f64) -> f64, n: usize) -> Vec<usize> {
        let mut d = KinkDetector::<2>::new();
        let t_kink = Vector2::new(1e-6, 1e-6);
        let (mut q, mut v) = (0.3, 0.0);
        let f_hat = |_: &Vector2<f64>, _: &Vector2<f64>, u: &Vector2<f64>| *u;
        (0..n)
            .filter(|&k| {
                let t = k as f64 * TS;
                let tau = Vector2::new(swing(t), 0.0);
                let kinked = d.push(&Vector2::new(q + sensor(t), 0.1), &tau, f_hat, &t_kink)[0];
                // The plant: τ held over the sample, as a co-simulation master does.
                let a = tau[0] + unseen(t);
                q += TS * v + 0.5 * TS * TS * a;
                v += TS * a;
                kinked
            })
            .collect()
    }

    /// The commanded torque: a swing the model knows, with a step at 0.3 s.
    fn swing(t: f64) -> f64 {
        5.0 * robot::math::sin(3.0 * t) + if t >= 0.3 { 200.0 } else { 0.0 }
    }

    #[test]
    fn a_ramp_kinks_just_after_its_start_decided_wa_samples_late() {
        // 0.01 rad/s from sample 150 (1e-5 rad per sample): centres 4-6 samples after it.
        let found = run(|_| 0.0, |t| 0.01 * (t - 0.150).max(0.0), 500);
        assert_eq!(found, [154 + WA, 155 + WA, 156 + WA]);
    }

    #[test]
    fn an_acceleration_step_is_no_kink_however_large() {
        // 500 rad/s² from sample 150 that the model does not see.
        assert!(run(|t| if t >= 0.1495 { 500.0 } else { 0.0 }, |_| 0.0, 500).is_empty());
    }

    #[test]
    fn commanded_motion_is_no_kink() {
        // The torque step at 0.3 s moves the arm, as the model predicts.
        assert!(run(|_| 0.0, |_| 0.0, 500).is_empty());
    }
}
