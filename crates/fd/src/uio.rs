//! The actuator unknown-input observer (4) of Section IV.
//!
//! ```text
//! χ̂1' = χ̂2 + z1
//! χ̂2' = f̂(τ, χ1 = q̄, χ̂2) + z2,     f̂ = B⁻¹(q̄) (τ − n̂(q̄, χ̂2))    (3)
//! ```
//!
//! with e1 = q̄ − χ̂1, e2 = v̂ − χ̂2 (v̂ from the [`Differentiator`](super::differentiator)) and
//! z = (z1, z2) from the chosen law ([`LawState`]). In sliding mode the equivalent value of z2 is
//! B⁻¹(q̄)(Δτ − η) (9), so B(q̄) z2 through the filter (12) is the fault estimate Δτ̂ of (14).
//!
//! Integration: explicit Euler on the internal step h. The paper's observer is a discrete one
//! running at the 1 kHz controller sample; the laws are discontinuous (super-twisting z2) or have
//! a discontinuous derivative (suboptimal ż2), so a higher-order integrator buys no accuracy: the
//! error of a sliding-mode observer is set by h (O(h²) on e1 for super-twisting), not by the
//! integration order.

#![forbid(unsafe_code)]

use robot::Vector;
use serde::{Deserialize, Serialize};

use super::ObserverInputs;
use super::dynamics::InertiaFactor;
use super::laws::{Law, LawGains, LawState};

/// The actuator UIO (4).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Uio<const N: usize> {
    /// χ̂1, estimate of q (output q_hat).
    chi1: Vector<N>,
    /// χ̂2, estimate of q̇ (output qd_hat).
    chi2: Vector<N>,
    law: LawState<N>,
    /// z1 applied over the last step.
    z1: Vector<N>,
    /// z2 applied over the last step.
    z2: Vector<N>,
    /// z̄1, z1 through a first-order low-pass (`st_velocity_cutoff`; stays 0 when it is off).
    z1_bar: Vector<N>,
}

impl<const N: usize> Uio<N> {
    /// χ̂1(0) = q̄(0), χ̂2(0) = 0, z(0) = 0. Then e1(0) = 0 and, with v̂(0) = 0, σ''(0) = 0.
    pub fn new(law: Law, q0: &Vector<N>) -> Self {
        Self {
            chi1: *q0,
            chi2: Vector::zeros(),
            law: LawState::new(law, &Vector::zeros()),
            z1: Vector::zeros(),
            z2: Vector::zeros(),
            z1_bar: Vector::zeros(),
        }
    }

    /// One explicit Euler step of length `h`.
    ///
    /// `inertia` is the factorisation of B(q̄) and `n_hat` = n̂(q̄, χ̂2) at this step, from the
    /// caller's one evaluation of the model at q̄ (it also needs B(q̄) for (14)), at the
    /// velocity [`Uio::velocity`]. `z1_gain` is the per-step gain of the low-pass z̄1 of z1
    /// (0: off).
    pub(crate) fn step(
        &mut self,
        inertia: &InertiaFactor<N>,
        n_hat: &Vector<N>,
        inputs: ObserverInputs<'_, N>,
        gains: &LawGains<N>,
        z1_gain: f64,
        h: f64,
    ) {
        let ObserverInputs {
            tau,
            q_bar,
            v_hat,
            sample_start,
        } = inputs;
        let e1 = q_bar - self.chi1;
        let e2 = v_hat - self.chi2;
        for j in 0..N {
            let (z1, z2) = self
                .law
                .step_component(j, e1[j], e2[j], sample_start, gains, h);
            self.z1[j] = z1;
            self.z2[j] = z2;
        }
        if z1_gain > 0.0 {
            self.z1_bar += (self.z1 - self.z1_bar) * z1_gain;
        }
        let f_hat = inertia.solve(&(tau - n_hat));
        self.chi1 += (self.chi2 + self.z1) * h;
        self.chi2 += (f_hat + self.z2) * h;
    }

    /// χ̂1, the position estimate.
    pub fn chi1(&self) -> &Vector<N> {
        &self.chi1
    }

    /// χ̂2, the velocity estimate.
    pub fn chi2(&self) -> &Vector<N> {
        &self.chi2
    }

    /// The velocity n̂(q̄, ·) is evaluated at: χ̂2 + z̄1, the mean rate of χ̂1 (χ̂1' = χ̂2 + z1),
    /// which is χ̂2 when the low-pass is off. χ̂1 follows q̄, so its mean rate is q̇'s even when
    /// a lopsided sign e1 gives z1 a mean and χ̂2 sits off q̇ by it.
    pub fn velocity(&self) -> Vector<N> {
        self.chi2 + self.z1_bar
    }

    /// z̄1 = 0: n̂ at χ̂2 (the low-pass switched off while running).
    pub(crate) fn clear_z1_bar(&mut self) {
        self.z1_bar = Vector::zeros();
    }

    /// z2 applied over the last step (raw, unfiltered).
    pub fn z2(&self) -> &Vector<N> {
        &self.z2
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::differentiator::{DiffOrder, Differentiator};
    use crate::filter::{FilterCoefficients, VectorFilter};
    use crate::test_models::{DoubleIntegrator, rk4_step};
    use nalgebra::Vector1;
    use robot::{Manipulator, math};

    /// One step of `uio` that evaluates the model itself, as the diagnoser does at q̄.
    fn step_with_model<R: Manipulator<1>>(
        uio: &mut Uio<1>,
        model: &R,
        inputs: ObserverInputs<'_, 1>,
        gains: &LawGains<1>,
        h: f64,
    ) {
        let (b, n_hat) = model.inertia_and_n(inputs.q_bar, &uio.chi2);
        uio.step(&InertiaFactor::new(&b), &n_hat, inputs, gains, 0.0, h);
    }

    struct Run {
        /// max |F*z2 − F*d| after the settling time: the observer's own error.
        err_vs_filtered_d: f64,
        /// max |F*z2 − d| after the settling time: observer error plus the filter's lag.
        err_vs_d: f64,
    }

    /// Plant ẍ = u + d(t), d = 2 + sin t, known u = −4x − 4ẋ (held over each 1 ms sample),
    /// observed by the UIO on the double integrator B = 1, n = 0, with `m` internal steps per
    /// 1 ms sample; the mean of z2 over each sample goes through the filter (12), as does d.
    /// The UIO sees x at every internal step, or, with `held`, x of the sample's start held over
    /// the sample, as the FMU sees q̄.
    fn double_integrator_run(
        law: Law,
        gains: &LawGains<1>,
        m: usize,
        order: DiffOrder,
        held: bool,
    ) -> Run {
        let (ts, t_settle, t_end) = (1e-3, 2.0, 12.0);
        let h = ts / m as f64;
        let model = DoubleIntegrator::<1>::new([1.0]);
        let d = |t: f64| 2.0 + math::sin(t);
        let (mut x, mut xd) = (Vector1::new(0.3), Vector1::new(0.0));
        let mut uio = Uio::new(law, &x);
        let mut diff = Differentiator::new(order, 100.0, &x);
        let mut fz = VectorFilter::<1>::new(FilterCoefficients::default());
        let mut fd = VectorFilter::<1>::new(FilterCoefficients::default());
        let (mut err_f, mut err_d) = (0.0f64, 0.0f64);
        for k in 0..(t_end / ts).round() as usize {
            let t = k as f64 * ts;
            let u = Vector1::new(-4.0 * x[0] - 4.0 * xd[0]);
            let x_sample = x;
            let mut z2_sum = 0.0;
            for s in 0..m {
                let ts_k = t + s as f64 * h;
                let q_bar = if held { x_sample } else { x };
                let v_hat = diff.step(&q_bar, h);
                let inputs = ObserverInputs {
                    tau: &u,
                    q_bar: &q_bar,
                    v_hat: &v_hat,
                    sample_start: s == 0,
                };
                step_with_model(&mut uio, &model, inputs, gains, h);
                z2_sum += uio.z2()[0];
                (x, xd) = rk4_step(&model, &x, &xd, ts_k, h, 4, |tt| u + Vector1::new(d(tt)));
            }
            let yz = fz.step(&Vector1::new(z2_sum / m as f64))[0];
            // The filter sees the mean of d over the sample (midpoint rule).
            let yd = fd.step(&Vector1::new(d(t + 0.5 * ts)))[0];
            if t + ts >= t_settle {
                err_f = err_f.max((yz - yd).abs());
                err_d = err_d.max((yz - d(t + ts)).abs());
            }
        }
        Run {
            err_vs_filtered_d: err_f,
            err_vs_d: err_d,
        }
    }

    #[test]
    fn super_twisting_uio_estimates_the_unknown_input() {
        // |d| ≤ 3 = f⁺: α = 4 > f⁺ (8); λ = 8 (below the conservative bound of (8), but it
        // converges from the start error within 2 s, which is what is asserted).
        let gains = LawGains {
            lambda: Vector1::new(8.0),
            alpha: Vector1::new(4.0),
            u_m: Vector1::new(1.0),
            alpha_star: 1.0,
            beta: 10.0,
            z_max: Vector1::new(50.0),
        };
        let r1 = double_integrator_run(Law::SuperTwisting, &gains, 1, DiffOrder::Second, false);
        let r10 = double_integrator_run(Law::SuperTwisting, &gains, 10, DiffOrder::Second, false);
        println!(
            "UIO super-twisting, d = 2 + sin t, after 2 s: h = 1 ms: max |F*z2 − F*d| = {:.3}, \
             max |F*z2 − d| = {:.3}; h = 0.1 ms: {:.3}, {:.3}",
            r1.err_vs_filtered_d, r1.err_vs_d, r10.err_vs_filtered_d, r10.err_vs_d
        );
        // z2 = ±α switches; the filter (12) passes high frequencies with a gain of order
        // b = 0.0195 only (its floor, e.g. at ω = 2π/5 per sample), so its output keeps a ripple
        // of order b·α·(a few) ≈ 0.1–0.15 at h = 1 ms (measured 0.13). With 10 internal steps
        // the mean over each sample already averages most of the switching (measured 0.02).
        // |F*d − d| adds the filter's lag, up to ≈ ωτ = 0.16 for the sin t part (τ ≈ 156 ms).
        // Tolerances: the measured figures with a margin of about 1.5×.
        assert!(r1.err_vs_filtered_d < 0.2, "{}", r1.err_vs_filtered_d);
        assert!(r1.err_vs_d < 0.4, "{}", r1.err_vs_d);
        assert!(r10.err_vs_filtered_d < 0.04, "{}", r10.err_vs_filtered_d);
        assert!(r10.err_vs_d < 0.25, "{}", r10.err_vs_d);
    }

    /// Suboptimal gains of the double-integrator tests: W = 50, α* = 0.6, β = 10, z_max = 50.
    fn suboptimal_gains() -> LawGains<1> {
        LawGains {
            lambda: Vector1::new(1.0),
            alpha: Vector1::new(1.0),
            u_m: Vector1::new(50.0),
            alpha_star: 0.6,
            beta: 10.0,
            z_max: Vector1::new(50.0),
        }
    }

    #[test]
    fn suboptimal_uio_estimates_the_unknown_input() {
        // The unknown term of σ̈'' = ḋ + β(d − z2) − ż2 is bounded by F ≈ 1 + β·(transient
        // error); W = 50 is above max(F/α*, 4F/(3 − α*)) = 1.67 F for α* = 0.6 up to F ≈ 30.
        let gains = suboptimal_gains();
        let r = double_integrator_run(Law::Suboptimal, &gains, 1, DiffOrder::Second, false);
        println!(
            "UIO suboptimal, d = 2 + sin t, after 2 s, h = 1 ms: max |F*z2 − F*d| = {:.2e}, \
             max |F*z2 − d| = {:.3}",
            r.err_vs_filtered_d, r.err_vs_d
        );
        // z2 is continuous (piecewise linear, slope ±W): the filtered error is the observer's
        // own (measured 7e-3, from the differentiator's O(L h²) velocity error in σ'');
        // tolerance 2e-2. |F*z2 − d| is dominated by the filter lag (≤ 0.16).
        assert!(r.err_vs_filtered_d < 2e-2, "{}", r.err_vs_filtered_d);
        assert!(r.err_vs_d < 0.2, "{}", r.err_vs_d);
    }

    #[test]
    fn sub_stepping_with_a_held_measurement_keeps_the_suboptimal_law_converging() {
        // q̄ held over each 1 ms sample, as the FMU sees it, and m internal steps: σ'' ramps
        // against the held q̄ within the sample. With the peak detector fed on every step the
        // observer diverged at m = 4 and 10 until z2 swung between its ±z_max = 50 saturations
        // (measured error 52.6, 52.1); fed once per sample its error stays at the h = 1 ms
        // level (measured 6.7e-3, 9.9e-3, 3.9e-3, 2.0e-3 for m = 1, 2, 4, 10).
        let gains = suboptimal_gains();
        let err = |m| {
            double_integrator_run(Law::Suboptimal, &gains, m, DiffOrder::Second, true)
                .err_vs_filtered_d
        };
        let e1 = err(1);
        for m in [2, 4, 10] {
            let e = err(m);
            println!(
                "UIO suboptimal, q̄ held, m = {m}: max |F*z2 − F*d| = {e:.2e} (m = 1: {e1:.2e})"
            );
            assert!(e < 2.0 * e1, "m = {m}: {e} against {e1} at m = 1");
        }
    }

    #[test]
    fn first_order_differentiator_breaks_the_suboptimal_law() {
        // Why the second-order differentiator is the default: with the first order and
        // L = 100 rad/s², z1 chatters by ±0.11 rad/s every step, the peak detector takes that
        // noise for extrema and the suboptimal observer oscillates with growing amplitude until z2
        // swings between its ±z_max = 50 saturations (measured error ≈ 52).
        let gains = suboptimal_gains();
        let r = double_integrator_run(Law::Suboptimal, &gains, 1, DiffOrder::First, false);
        println!(
            "UIO suboptimal, first-order differentiator: max |F*z2 − F*d| = {:.2e}",
            r.err_vs_filtered_d
        );
        assert!(r.err_vs_filtered_d > 1.0, "{}", r.err_vs_filtered_d);
    }
}
