//! The fifth-order low-pass filter (12) that turns the discontinuous (or chattering) observer
//! injections z2, ρ^(i) into residuals and into the fault estimate Δτ̂ of (14).
//!
//! The paper writes (12) with the Laplace operator but the coefficients only make sense for a
//! discrete filter at the controller sample Ts = 1 ms (reading 1):
//!
//! ```text
//! y[k] = b x[k] + a (y[k−1] + y[k−2] + y[k−3] + y[k−4] + y[k−5])
//! ```
//!
//! DC gain b / (1 − 5a). With the printed a = 0.1961 and b = 15a the DC gain is about 151, which
//! contradicts (14) (Δτ̂ must equal Δτ for a constant fault); the default is the unity-gain
//! b = 1 − 5a = 0.0195 (the printed "15a" most likely lost a minus sign: "1−5a").

#![forbid(unsafe_code)]

use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

/// Sample time of the filter (12) and of the residual / isolation logic \[s\]: the paper's
/// controller sample.
pub const TS: f64 = 1e-3;

/// Coefficients a, b of the filter (12).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterCoefficients {
    /// Feedback coefficient a of each of the five past outputs.
    pub a: f64,
    /// Input gain b.
    pub b: f64,
}

impl FilterCoefficients {
    /// The paper's experimentally tuned a.
    pub const PAPER_A: f64 = 0.1961;

    /// Unity DC gain for a given a: b = 1 − 5a.
    pub fn unity_gain(a: f64) -> Self {
        Self {
            a,
            b: 1.0 - 5.0 * a,
        }
    }

    /// Static gain b / (1 − 5a).
    pub fn dc_gain(&self) -> f64 {
        self.b / (1.0 - 5.0 * self.a)
    }

    /// Samples until the step response first reaches `1 − tolerance` of its final value
    /// b / (1 − 5a) (the response of the default filter rises monotonically: a > 0, so every
    /// impulse-response sample is ≥ 0). 457 for the default filter and tolerance 0.05: the time
    /// it takes to forget an input. Capped at 10⁶ (an unstable filter never settles).
    pub fn settling_samples(&self, tolerance: f64) -> u64 {
        let target = (1.0 - tolerance) * self.dc_gain().abs();
        let mut past = [0.0f64; 5];
        for k in 1..=1_000_000u64 {
            let y = self.b + self.a * past.iter().sum::<f64>();
            past.rotate_right(1);
            past[0] = y;
            if y.abs() >= target {
                return k;
            }
        }
        1_000_000
    }

    /// A sufficient stability condition: the feedback coefficients have absolute sum 5|a| < 1,
    /// so every pole lies inside the unit circle. (For a ≥ 0.2 a real pole sits at or beyond 1.)
    pub fn is_stable(&self) -> bool {
        5.0 * self.a.abs() < 1.0
    }
}

impl Default for FilterCoefficients {
    /// a = 0.1961 (the paper's), b = 1 − 5a = 0.0195 (unity DC gain, reading 1).
    fn default() -> Self {
        Self::unity_gain(Self::PAPER_A)
    }
}

/// The filter (12) applied element-wise to an R×C matrix signal: R×1 for a joint vector
/// ([`VectorFilter`]), N×N for the GOS injections ρ^(i) of all N observers ([`MatrixFilter`]).
///
/// The state is the last five outputs; [`Filter12::step`] is one 1 ms sample.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Filter12<const R: usize, const C: usize> {
    coeffs: FilterCoefficients,
    /// y[k−1], y[k−2], …, y[k−5], newest first.
    past: [SMatrix<f64, R, C>; 5],
}

/// The filter (12) on a joint vector (Δτ̂ of (14)).
pub type VectorFilter<const N: usize> = Filter12<N, 1>;
/// The filter (12) on the N×N injections ρ_k^(i) of the GOS bank.
pub type MatrixFilter<const N: usize> = Filter12<N, N>;

impl<const R: usize, const C: usize> Filter12<R, C> {
    /// A filter at rest (all past outputs zero).
    pub fn new(coeffs: FilterCoefficients) -> Self {
        Self {
            coeffs,
            past: [SMatrix::zeros(); 5],
        }
    }

    /// Change the coefficients, keeping the past outputs.
    pub fn set_coefficients(&mut self, coeffs: FilterCoefficients) {
        self.coeffs = coeffs;
    }

    /// One sample: `y[k] = b x[k] + a (y[k−1] + … + y[k−5])`. Returns `y[k]`.
    pub fn step(&mut self, x: &SMatrix<f64, R, C>) -> SMatrix<f64, R, C> {
        let [y1, y2, y3, y4, y5] = self.past;
        let y = x * self.coeffs.b + (y1 + y2 + y3 + y4 + y5) * self.coeffs.a;
        self.past = [y, y1, y2, y3, y4];
        y
    }

    /// The latest output `y[k]` (zero before the first sample after a reset to rest).
    pub fn output(&self) -> &SMatrix<f64, R, C> {
        &self.past[0]
    }
}

/// The pre-filter of the UIO's injection (beyond the paper, parameters `st_chatter_cutoff` for
/// super-twisting and `so_chatter_cutoff` for suboptimal): a second-order Butterworth low-pass
/// at f_c on the 1 ms sample means of B(q̄) z2, before the filter (12).
///
/// Why: the super-twisting z2 = α sign σ' is a bang-bang signal of amplitude B α (about
/// 150 N·m on joint 1 with the default gains), and (12) passes b ≈ 0.02 of its input at once (its
/// gain at 500 Hz is b / (1 + a) ≈ 0.016), so F * B z2 keeps a ripple of a few N·m at
/// 100–500 Hz, and the thresholds must sit above it. The suboptimal z2 is continuous, but near
/// a velocity reversal it wanders on the sampled noise at 20–50 Hz ([`UioOptions::so_chatter_cutoff`](super::UioOptions::so_chatter_cutoff)). At f_c = 30 Hz the pre-filter takes
/// 250 Hz down by 41 dB and adds a group delay of √2 / (2π f_c) ≈ 7.5 ms to (12)'s 156 ms.
/// Discretised by the bilinear transform with the cut-off prewarped; unity gain at DC, so (14)
/// still identifies a constant fault exactly. f_c = 0 passes the input through.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChatterFilter<const N: usize> {
    /// (b0, b1, b2, a1, a2) of y[k] = b0 x[k] + b1 x[k−1] + b2 x[k−2] − a1 y[k−1] − a2 y[k−2];
    /// `None`: pass-through.
    coeffs: Option<[f64; 5]>,
    /// x[k−1], x[k−2].
    x: [SMatrix<f64, N, 1>; 2],
    /// y[k−1], y[k−2].
    y: [SMatrix<f64, N, 1>; 2],
}

impl<const N: usize> ChatterFilter<N> {
    /// A filter at rest with cut-off `cutoff` \[Hz\] at the sample Ts; 0 passes through. The
    /// caller checks 0 ≤ `cutoff` < 1 / (2 Ts) ([`FdParams::validate`](super::FdParams::validate)).
    pub fn new(cutoff: f64) -> Self {
        Self {
            coeffs: Self::coefficients(cutoff),
            x: [SMatrix::zeros(); 2],
            y: [SMatrix::zeros(); 2],
        }
    }

    fn coefficients(cutoff: f64) -> Option<[f64; 5]> {
        if cutoff <= 0.0 {
            return None;
        }
        let k = robot::math::tan(std::f64::consts::PI * cutoff * TS);
        let (k2, r2) = (k * k, std::f64::consts::SQRT_2);
        let norm = 1.0 / (1.0 + r2 * k + k2);
        let b0 = k2 * norm;
        Some([
            b0,
            2.0 * b0,
            b0,
            2.0 * (k2 - 1.0) * norm,
            (1.0 - r2 * k + k2) * norm,
        ])
    }

    /// Change the cut-off, keeping the past samples.
    pub fn set_cutoff(&mut self, cutoff: f64) {
        self.coeffs = Self::coefficients(cutoff);
    }

    /// One 1 ms sample. Returns y\[k\] (x\[k\] itself when the filter passes through).
    pub fn step(&mut self, x: &SMatrix<f64, N, 1>) -> SMatrix<f64, N, 1> {
        let Some([b0, b1, b2, a1, a2]) = self.coeffs else {
            return *x;
        };
        let [x1, x2] = self.x;
        let [y1, y2] = self.y;
        let y = x * b0 + x1 * b1 + x2 * b2 - y1 * a1 - y2 * a2;
        self.x = [*x, x1];
        self.y = [y, y1];
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Vector1};
    use robot::math;

    /// Step response of the default filter: samples until y first reaches `level`.
    fn samples_to_reach(coeffs: FilterCoefficients, level: f64) -> usize {
        let mut f = VectorFilter::<1>::new(coeffs);
        let x = Vector1::new(1.0);
        (1..100_000)
            .find(|_| f.step(&x)[0] >= level)
            .expect("step response reaches the level")
    }

    #[test]
    fn default_is_unity_gain() {
        let c = FilterCoefficients::default();
        assert_eq!(c.a, 0.1961);
        assert!((c.b - 0.0195).abs() < 1e-15);
        assert!((c.dc_gain() - 1.0).abs() < 1e-12);
        assert!(c.is_stable());
    }

    #[test]
    fn step_response_converges_to_one() {
        // The dominant pole is ≈ 1 − p(1)/p'(1) = 1 − 0.0195/3.039 ≈ 0.99358 (τ ≈ 156 samples),
        // so after 10 000 samples the transient is e^(−64) of the step: far below 1e-9.
        let mut f = VectorFilter::<1>::new(FilterCoefficients::default());
        let x = Vector1::new(1.0);
        let mut y = 0.0;
        for _ in 0..10_000 {
            y = f.step(&x)[0];
        }
        assert!((y - 1.0).abs() < 1e-9, "y = {y}");
    }

    #[test]
    fn step_response_63_percent_in_about_150_ms() {
        let k = samples_to_reach(FilterCoefficients::default(), 1.0 - math::exp(-1.0));
        let t = k as f64 * TS;
        println!(
            "filter (12): 63.2 % of a step after {k} samples = {:.0} ms",
            t * 1e3
        );
        assert!((0.100..=0.200).contains(&t), "t63 = {t}");
    }

    #[test]
    fn settling_samples_of_the_default_filter() {
        let c = FilterCoefficients::default();
        assert_eq!(c.settling_samples(0.05), samples_to_reach(c, 0.95) as u64);
        assert_eq!(
            c.settling_samples(math::exp(-1.0)),
            samples_to_reach(c, 1.0 - math::exp(-1.0)) as u64
        );
        println!(
            "filter (12): 95 % after {} samples",
            c.settling_samples(0.05)
        );
        assert_eq!(c.settling_samples(0.05), 457, "the documented 457 ms");
    }

    #[test]
    fn printed_coefficients_have_dc_gain_151() {
        // b = 15a: gain 15·0.1961 / (1 − 5·0.1961) = 2.9415 / 0.0195 ≈ 150.8. A constant fault
        // Δτ would be "identified" 151 times too large, contradicting (14); hence not the default.
        let c = FilterCoefficients {
            a: FilterCoefficients::PAPER_A,
            b: 15.0 * FilterCoefficients::PAPER_A,
        };
        assert!((c.dc_gain() - 150.846).abs() < 1e-2, "{}", c.dc_gain());
        let mut f = VectorFilter::<1>::new(c);
        let mut y = 0.0;
        for _ in 0..10_000 {
            y = f.step(&Vector1::new(1.0))[0];
        }
        assert!((y - c.dc_gain()).abs() < 1e-6, "y = {y}");
    }

    #[test]
    fn matrix_filter_is_elementwise() {
        let mut m = MatrixFilter::<2>::new(FilterCoefficients::default());
        let mut s = VectorFilter::<1>::new(FilterCoefficients::default());
        let x = Matrix2::new(1.0, -2.0, 0.5, 3.0);
        for _ in 0..300 {
            let ym = m.step(&x);
            let ys = s.step(&Vector1::new(1.0))[0];
            for (xe, ye) in x.iter().zip(ym.iter()) {
                assert!((ye - xe * ys).abs() <= 1e-14 * xe.abs().max(1.0));
            }
        }
    }

    /// Gain of the chatter pre-filter for a sinusoid of `f` Hz, measured on its steady state.
    fn chatter_gain(cutoff: f64, f: f64) -> f64 {
        let mut c = ChatterFilter::<1>::new(cutoff);
        let mut peak = 0.0f64;
        for k in 0..4000 {
            let x = math::sin(2.0 * std::f64::consts::PI * f * k as f64 * TS);
            let y = c.step(&Vector1::new(x))[0];
            if k >= 2000 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn chatter_filter_is_a_unity_gain_butterworth_low_pass() {
        // The 50 Hz design at 1 kHz as SciPy's butter(2, 50, fs=1000) gives it.
        let c = ChatterFilter::<1>::coefficients(50.0).unwrap();
        let want = [
            0.020083365564211232,
            0.040166731128422464,
            0.020083365564211232,
            -1.5610180758007182,
            0.6413515380575631,
        ];
        for (a, b) in c.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{c:?}");
        }
        let mut f = ChatterFilter::<1>::new(30.0);
        let mut y = 0.0;
        for _ in 0..2000 {
            y = f.step(&Vector1::new(1.0))[0];
        }
        assert!((y - 1.0).abs() < 1e-12, "DC gain: {y}");
        // −3 dB at the cut-off, 1/√2; far above it the second order falls 40 dB per decade.
        assert!((chatter_gain(30.0, 30.0) - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01);
        assert!(
            chatter_gain(30.0, 250.0) < 0.015,
            "{}",
            chatter_gain(30.0, 250.0)
        );
        assert!(chatter_gain(30.0, 2.0) > 0.999);
    }

    #[test]
    fn chatter_filter_at_zero_passes_through() {
        let mut f = ChatterFilter::<2>::new(0.0);
        let x = nalgebra::Vector2::new(3.0, -7.5);
        assert_eq!(f.step(&x), x);
        f.set_cutoff(30.0);
        assert_ne!(f.step(&x), x);
    }
}
