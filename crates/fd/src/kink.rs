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
/// A slope change is found at centres up to this many samples after it (4–6: the test
/// `a_ramp_kinks_just_after_its_start_decided_wa_samples_late`), so a kink decided up to
/// WA + CENTRE_LAG samples after a flag may have started before it.
pub const CENTRE_LAG: usize = 6;
/// The window.
const W: usize = WB + 1 + WA;
/// The acceleration step is tried at the centre and up to D samples on either side.
const D: usize = 3;
/// The velocity of q̄_j, for the stick gate, is its slope over ±G samples.
const G: usize = 5;
/// Share of the slope change's fit that no acceleration step may reach for a kink.
pub const RHO_MIN: f64 = 0.8;
/// The sampling period the detector is fed at \[s\].
const TS: f64 = super::filter::TS;

/// The least-squares geometry of the window, the same for every joint and sample. Every
/// vector is orthogonal to the nuisance 1, t, t², so its product with r is its product with r's
/// residual from the nuisance fit: no fit of the nuisance per sample.
#[derive(Clone, Debug, PartialEq)]
struct Basis {
    /// ĉ = `slope` · r: the hinge orthogonalised against the nuisance over its squared norm
    /// (the hinge's least-squares coefficient).
    slope: [f64; W],
    /// |h̃|²: S = ĉ² |h̃|² is the fit the hinge adds.
    hinge_norm2: f64,
    /// The acceleration steps at δ = −D..=D, orthogonalised against the nuisance, unit norm:
    /// A_δ = (u_δ · r)².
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
            slope: h.map(|v| v / hh),
            hinge_norm2: hh,
            accel,
        }
    }
}

impl Default for Basis {
    fn default() -> Self {
        Self::new()
    }
}

/// The ring's samples from the oldest to the newest.
fn in_order<const N: usize>(
    ring: &[Vector<N>; W],
    oldest: usize,
) -> impl Iterator<Item = &Vector<N>> {
    ring[oldest..].iter().chain(&ring[..oldest])
}

/// Σ_i w_i r(oldest + i) over the ring, per joint.
fn weighted<const N: usize>(w: &[f64; W], ring: &[Vector<N>; W], oldest: usize) -> Vector<N> {
    let mut acc = Vector::<N>::zeros();
    for (wi, ri) in w.iter().zip(in_order(ring, oldest)) {
        acc.axpy(*wi, ri, 1.0);
    }
    acc
}

/// Σ_i w_i r_j(oldest + i) over the ring, for joint j alone.
fn weighted_joint<const N: usize>(
    w: &[f64; W],
    ring: &[Vector<N>; W],
    oldest: usize,
    j: usize,
) -> f64 {
    w.iter()
        .zip(in_order(ring, oldest))
        .map(|(wi, ri)| wi * ri[j])
        .sum()
}

/// r = q̄ − x over the last W samples (a ring), with x the running double sum of f̂; the last
/// two samples of q̄ and the last τ; how many samples have been seen.
///
/// x is the double sum from an anchor, not from the window's start: the two differ by a line in
/// t, which is in the nuisance. Every W samples the anchor moves to the newest sample (x and its
/// rate set to 0, the ring shifted by the same line), so x stays the size of W samples' motion.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KinkDetector<const N: usize> {
    #[serde(with = "serde_array")]
    r: [Vector<N>; W],
    /// q̄ over the same samples, for the velocities of the stick gate.
    #[serde(with = "serde_array")]
    q_ring: [Vector<N>; W],
    /// Index of the newest r.
    head: usize,
    /// q̄ of the newest and of the sample before.
    q: [Vector<N>; 2],
    /// τ of the newest sample.
    tau: Vector<N>,
    /// x and its rate v at the newest sample: x(k+1) = x + Ts v + Ts²/2 f̂(k), v(k+1) = v + Ts f̂(k).
    x: Vector<N>,
    v: Vector<N>,
    /// Samples since the anchor moved.
    since_anchor: usize,
    seen: usize,
    #[serde(skip)]
    basis: Basis,
}

impl<const N: usize> KinkDetector<N> {
    /// No samples yet.
    pub fn new() -> Self {
        Self {
            r: [Vector::zeros(); W],
            q_ring: [Vector::zeros(); W],
            head: W - 1,
            q: [Vector::zeros(); 2],
            tau: Vector::zeros(),
            x: Vector::zeros(),
            v: Vector::zeros(),
            since_anchor: 0,
            seen: 0,
            basis: Basis::new(),
        }
    }

    /// Add the sample q̄(k) with its torque τ(k); `f_hat(q, q̇, τ)` is the model's q̈ (3).
    /// Returns, per joint, the slope change ĉ_j at k − [`WA`] if q̄_j kinked there (|ĉ_j| >
    /// `t_kink[j]` and ρ_j > [`RHO_MIN`]), 0 otherwise: so a T_kink far below the arm's own
    /// figures makes it the statistic a threshold is calibrated from.
    ///
    /// `v_stick` > 0 (beyond the paper, for joints with dry friction): no kink of q̄_j where its
    /// velocity (its slope over ±G samples) is below `v_stick` anywhere in the window. A joint that
    /// sticks at a reversal and breaks away kinks there, a change of q's slope that no model of
    /// the friction as a function of q̇ predicts; a sensor ramp that starts while its joint
    /// sticks is then missed until the joint moves.
    pub fn push(
        &mut self,
        q_bar: &Vector<N>,
        tau: &Vector<N>,
        f_hat: impl Fn(&Vector<N>, &Vector<N>, &Vector<N>) -> Vector<N>,
        t_kink: &Vector<N>,
        v_stick: f64,
    ) -> [f64; N] {
        self.seen = self.seen.saturating_add(1);
        if self.seen >= 3 {
            // f̂ of the sample before, with its central-difference velocity.
            let qd = (q_bar - self.q[1]) / (2.0 * TS);
            let a = f_hat(&self.q[0], &qd, &self.tau);
            self.x += self.v * TS + a * (0.5 * TS * TS);
            self.v += a * TS;
        }
        self.q = [*q_bar, self.q[0]];
        self.tau = *tau;
        let mut kink = [0.0; N];
        // r from the second sample on (the first has no f̂ before it).
        if self.seen < 2 {
            return kink;
        }
        self.head = (self.head + 1) % W;
        self.r[self.head] = q_bar - self.x;
        self.q_ring[self.head] = *q_bar;
        self.since_anchor += 1;
        if self.since_anchor >= W {
            self.move_anchor();
        }
        if self.seen < W + 1 {
            return kink;
        }
        let oldest = (self.head + 1) % W;
        let c = weighted(&self.basis.slope, &self.r, oldest);
        if (0..N).all(|j| c[j].abs() <= t_kink[j]) {
            return kink;
        }
        // A slope change above T_kink: do acceleration steps explain it as well?
        for (j, kj) in kink.iter_mut().enumerate() {
            if c[j].abs() <= t_kink[j] {
                continue;
            }
            if v_stick > 0.0 && self.slowest(oldest, j) < v_stick {
                continue;
            }
            let s = c[j] * c[j] * self.basis.hinge_norm2;
            let a = self
                .basis
                .accel
                .iter()
                .map(|u| weighted_joint(u, &self.r, oldest, j).powi(2))
                .fold(0.0, f64::max);
            if s > 0.0 && 1.0 - a / s > RHO_MIN {
                *kj = c[j];
            }
        }
        kink
    }

    /// The smallest |slope of q̄_j over ±G samples| at every G-th sample of the window: a joint
    /// that starts from rest or reverses anywhere in the window has its friction change in the
    /// fit, not only at the centre.
    fn slowest(&self, oldest: usize, j: usize) -> f64 {
        let slope = |i: usize| {
            let (a, b) = ((oldest + i + G) % W, (oldest + i - G) % W);
            ((self.q_ring[a][j] - self.q_ring[b][j]) / (2.0 * G as f64 * TS)).abs()
        };
        (G..W - G)
            .step_by(G)
            .map(slope)
            .fold(f64::INFINITY, f64::min)
    }

    /// Move the anchor of x to the newest sample: x − (x_k + v_k Ts (i − k)) for every sample i,
    /// a line in t, so r gains the same line.
    fn move_anchor(&mut self) {
        for back in 0..W {
            let i = (self.head + W - back) % W;
            self.r[i] += self.x - self.v * (TS * back as f64);
        }
        self.x = Vector::zeros();
        self.v = Vector::zeros();
        self.since_anchor = 0;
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
    use nalgebra::{Vector1, Vector2};

    /// A double integrator q̈ = τ + `unseen` (unit inertia: `unseen` is a torque the model does
    /// not know, an actuator fault), τ = `swing` + `commanded`, with q̄_0 = q_0 + `sensor`(t).
    /// The samples at which joint 0 kinked.
    fn run(
        commanded: impl Fn(f64) -> f64,
        unseen: impl Fn(f64) -> f64,
        sensor: impl Fn(f64) -> f64,
        n: usize,
    ) -> Vec<usize> {
        let mut d = KinkDetector::<2>::new();
        let t_kink = Vector2::new(1e-6, 1e-6);
        let (mut q, mut v) = (0.3, 0.0);
        let f_hat = |_: &Vector2<f64>, _: &Vector2<f64>, u: &Vector2<f64>| *u;
        (0..n)
            .filter(|&k| {
                let t = k as f64 * TS;
                let tau = Vector2::new(swing(t) + commanded(t), 0.0);
                let kinked =
                    d.push(&Vector2::new(q + sensor(t), 0.1), &tau, f_hat, &t_kink, 0.0)[0] != 0.0;
                // The plant: τ held over the sample, as a co-simulation master does.
                let a = tau[0] + unseen(t);
                q += TS * v + 0.5 * TS * TS * a;
                v += TS * a;
                kinked
            })
            .collect()
    }

    /// A swing the model knows, with a torque step at 0.3 s.
    fn swing(t: f64) -> f64 {
        5.0 * robot::math::sin(3.0 * t) + if t >= 0.3 { 200.0 } else { 0.0 }
    }

    fn none(_: f64) -> f64 {
        0.0
    }

    #[test]
    fn a_ramp_kinks_just_after_its_start_decided_wa_samples_late() {
        // 0.01 rad/s from sample 150 (1e-5 rad per sample): centres 4-6 samples after it.
        let found = run(none, none, |t| 0.01 * (t - 0.150).max(0.0), 500);
        assert_eq!(found, [154 + WA, 155 + WA, 156 + WA]);
    }

    #[test]
    fn a_kink_reports_the_slope_change_it_found() {
        // 1e-5 rad per sample from sample 150; the probe threshold far below it.
        let mut d = KinkDetector::<2>::new();
        let f_hat = |_: &Vector2<f64>, _: &Vector2<f64>, u: &Vector2<f64>| *u;
        let slopes: Vec<f64> = (0..400)
            .map(|k| {
                let q = 1e-5 * (k as f64 - 150.0).max(0.0);
                let probe = Vector2::new(1e-12, 1e-12);
                d.push(&Vector2::new(q, 0.1), &Vector2::zeros(), f_hat, &probe, 0.0)[0]
            })
            .filter(|&c| c != 0.0)
            .collect();
        assert_eq!(slopes.len(), 3, "{slopes:?}");
        // The hinge fitted at a centre 4-6 samples after the true change: the same sign and
        // 45-70 % of its size (the quadratic nuisance takes the rest), falling with the offset.
        assert!(slopes.windows(2).all(|w| w[1] < w[0]), "{slopes:?}");
        for &c in &slopes {
            assert!((0.4e-5..0.75e-5).contains(&c), "{c} {slopes:?}");
        }
    }

    #[test]
    fn an_acceleration_step_is_no_kink_however_large() {
        // 500 rad/s² from sample 150 that the model does not see.
        assert!(run(none, |t| if t >= 0.1495 { 500.0 } else { 0.0 }, none, 500).is_empty());
    }

    #[test]
    fn commanded_motion_is_no_kink() {
        // A torque pulse of one sample at 0.2 s steps the velocity by 0.02 rad/s, a slope
        // change of q̄ as a ramp's (2e-5 rad per sample): the model predicts it from τ.
        let pulse = |t: f64| {
            if (0.1995..0.2005).contains(&t) {
                20.0
            } else {
                0.0
            }
        };
        assert!(run(pulse, none, none, 500).is_empty());
        // The same velocity step from a torque the model did not see is one.
        assert!(!run(none, pulse, none, 500).is_empty());
    }

    #[test]
    fn with_v_stick_a_break_away_from_rest_is_no_kink_and_a_ramp_of_a_moving_joint_still_is() {
        // q̄_0 at rest until sample 150, then 0.02 rad/s (a joint that sticks and breaks away:
        // its slope changes where the model sees no torque change); q̄_1 moving at 0.1 rad/s
        // with a sensor ramp of 0.01 rad/s from sample 150.
        let kinks = |v_stick: f64| {
            let mut d = KinkDetector::<2>::new();
            let f_hat = |_: &Vector2<f64>, _: &Vector2<f64>, u: &Vector2<f64>| *u;
            let t_kink = Vector2::new(1e-6, 1e-6);
            let mut found = [0usize; 2];
            for k in 0..400 {
                let t = k as f64 * TS;
                let q = Vector2::new(
                    0.02 * (t - 0.150).max(0.0),
                    0.1 * t + 0.01 * (t - 0.150).max(0.0),
                );
                let c = d.push(&q, &Vector2::zeros(), f_hat, &t_kink, v_stick);
                for j in 0..2 {
                    found[j] += usize::from(c[j] != 0.0);
                }
            }
            found
        };
        let off = kinks(0.0);
        assert!(off[0] > 0 && off[1] > 0, "{off:?}");
        let on = kinks(0.05);
        assert_eq!(on[0], 0, "the break-away from rest");
        assert_eq!(on[1], off[1], "the ramp of the moving joint");
    }

    #[test]
    fn with_v_stick_a_start_from_rest_seen_off_the_windows_centre_is_no_kink() {
        // q̄ at rest until sample 200, then its acceleration falls from 12 to 2 rad/s² over 10 ms
        // (the friction takes hold once it moves), which the model (no torque) does not see. The
        // kinks are centred where it already moves faster than v_stick: a gate on the centre's
        // velocity alone keeps them, one on the window's slowest drops them.
        let run = |v_stick: f64| {
            let mut d = KinkDetector::<1>::new();
            let f_hat = |_: &Vector1<f64>, _: &Vector1<f64>, u: &Vector1<f64>| *u;
            let (mut q, mut v, mut qd, mut centres) = (0.0, 0.0, Vec::new(), Vec::new());
            for k in 0..400 {
                let s = (k as f64 - 200.0) * TS;
                let a = if k < 200 {
                    0.0
                } else {
                    12.0 - 10.0 * (s / 0.01).min(1.0)
                };
                v += a * TS;
                q += v * TS;
                qd.push(v);
                let c = d.push(
                    &Vector1::new(q),
                    &Vector1::zeros(),
                    f_hat,
                    &Vector1::new(1e-7),
                    v_stick,
                );
                if c[0] != 0.0 {
                    centres.push(k - WA);
                }
            }
            (centres, qd)
        };
        let (centres, qd) = run(0.0);
        assert!(!centres.is_empty());
        assert!(centres.iter().all(|&c| qd[c] > 0.06), "{centres:?}");
        assert_eq!(run(0.05).0, Vec::<usize>::new());
    }

    /// ρ of a noise-free window r.
    fn rho(b: &Basis, r: &[f64; W]) -> f64 {
        let s = dot(&b.slope, r).powi(2) * b.hinge_norm2;
        let a = b
            .accel
            .iter()
            .map(|u| dot(u, r).powi(2))
            .fold(0.0, f64::max);
        1.0 - a / s
    }

    #[test]
    fn the_window_tells_a_slope_change_from_an_acceleration_step() {
        // The figures of the module docs: ρ ≤ 0 for an acceleration step anywhere within ±8
        // samples of the centre, ≥ 0.8 for a slope change 4-6 samples before it.
        let b = Basis::new();
        let t = |i: usize| i as f64 - WB as f64;
        for o in -8..=8 {
            let step: [f64; W] = std::array::from_fn(|i| (t(i) - o as f64).max(0.0).powi(2));
            assert!(
                rho(&b, &step) <= 0.0,
                "acceleration step at {o}: ρ = {}",
                rho(&b, &step)
            );
        }
        for o in -6..=-4 {
            let hinge: [f64; W] = std::array::from_fn(|i| (t(i) - o as f64).max(0.0));
            let r = rho(&b, &hinge);
            assert!((0.8..0.99).contains(&r), "slope change at {o}: ρ = {r}");
        }
    }
}
