//! The second-order sliding-mode input laws of the observers: super-twisting (7) and
//! suboptimal (10)-(11) with its peak detector of σ''_M.
//!
//! The laws are used per component: in the UIO (4) on every joint, in GOS observer i (15) on every
//! joint j ≠ i. The state a law needs lives in [`LawState`], an enum that is either stateless
//! super-twisting or the suboptimal components, so an observer cannot hold the state of one law
//! while running the other.

#![forbid(unsafe_code)]

use std::fmt;

use robot::Vector;
use serde::{Deserialize, Serialize};

use robot::serde_array;

/// sign(x) with sign(0) = 0 (and sign(NaN) = 0).
#[inline]
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Which second-order sliding-mode law drives the observers.
///
/// As an integer parameter (FMU): 1 = super-twisting, 2 = suboptimal ([`TryFrom<i32>`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Law {
    /// Super-twisting (7), (17): z1 = λ √|σ'| sign σ', z2 = α sign σ' with σ' = e1.
    #[default]
    SuperTwisting,
    /// Suboptimal (10)-(11), (16): z1 = 0, ż2 = δ W sign(σ'' − ½ σ''_M), σ'' = e2 + β e1.
    Suboptimal,
}

/// An integer that names no [`Law`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct InvalidLaw(pub i32);

impl fmt::Display for InvalidLaw {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "law = {} is not 1 (super-twisting) or 2 (suboptimal)",
            self.0
        )
    }
}

impl std::error::Error for InvalidLaw {}

impl TryFrom<i32> for Law {
    type Error = InvalidLaw;
    fn try_from(v: i32) -> Result<Self, InvalidLaw> {
        match v {
            1 => Ok(Law::SuperTwisting),
            2 => Ok(Law::Suboptimal),
            other => Err(InvalidLaw(other)),
        }
    }
}

impl From<Law> for i32 {
    fn from(law: Law) -> i32 {
        match law {
            Law::SuperTwisting => 1,
            Law::Suboptimal => 2,
        }
    }
}

/// Gains of both laws, per component where the paper has them per component.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LawGains<const N: usize> {
    /// Super-twisting λ_j of (7), (17).
    pub lambda: Vector<N>,
    /// Super-twisting α_j of (7), (17) \[rad/s²\]: must exceed the bound of the unknown input
    /// B⁻¹(Δτ − η) (8) for Δτ̂ to follow the fault rather than saturate at B α.
    pub alpha: Vector<N>,
    /// Suboptimal W_j = U_M,j of (10), (16) \[rad/s³\].
    pub u_m: Vector<N>,
    /// Suboptimal α* of (11), in (0, 3).
    pub alpha_star: f64,
    /// β > 0 of the suboptimal sliding variable σ'' = e2 + β e1 in (10), (16) \[1/s\].
    pub beta: f64,
    /// Saturation z_max,j > 0 of the suboptimal injection, |z2_j| ≤ z_max,j (|ρ_j| in the GOS)
    /// \[rad/s²\].
    ///
    /// The suboptimal algorithm dominates an uncertainty of σ̈'' bounded by F with
    /// W > max(F/α*, 4F/(3 − α*)) (11). Here σ̈'' = ḋ − ż2 + β (d − z2): the term β (d − z2)
    /// grows with the injection's own error, so without a bound on z2 a large transient (a
    /// sensor step, a start far from the plant) can push it past W and the observer oscillates
    /// with growing amplitude. Saturating z2 keeps F ≤ |ḋ| + β (|d| + z_max); z_max must exceed
    /// the largest unknown acceleration B⁻¹(Δτ − η) (the largest fault acceleration) to be
    /// identified, and β z_max must stay well below W = U_M.
    pub z_max: Vector<N>,
}

/// Super-twisting law (7) on one component: returns (z1, z2) = (λ √|σ'| sign σ', α sign σ').
#[inline]
pub fn super_twisting(sigma: f64, lambda: f64, alpha: f64) -> (f64, f64) {
    let s = sign(sigma);
    (lambda * sigma.abs().sqrt() * s, alpha * s)
}

/// Peak detector of the suboptimal law: σ''_M, the last extremal value of the sampled σ''.
///
/// Starts at σ''(0) (the first sample) and sets σ''_M := σ_{k−1} when the sampled signal
/// changes direction, Δσ_k · Δσ_{k−1} < 0 (reading 3); a plateau (Δσ = 0) neither turns
/// nor hides a turn (Δσ_{k−1} is the last non-zero increment).
///
/// It takes every wiggle of the sampled σ'' for an extremum, so the law is only as good as σ''
/// is clean: with noise on σ'' well above the sliding accuracy, σ''_M ≈ σ_{k−1} at almost every
/// sample, the switching line ½ σ''_M collapses onto σ'' and the law degenerates into
/// ż2 = W sign σ'', a relay oscillator that the sample delay destabilises. That is why the
/// velocity error in σ'' comes from a second-order differentiator by default (see
/// [`Differentiator`](super::differentiator::Differentiator)). A hysteresis band on the
/// detector was tried and rejected: it trades false extrema for a limit cycle of the band's
/// size, worse whenever the differentiator is adequate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PeakDetector {
    /// σ''_M.
    sigma_m: f64,
    /// σ_{k−1}: in motion it is also the running extremum since the last turn.
    prev: f64,
    /// Direction of motion: rising, falling or not yet moved.
    direction: Direction,
}

/// Direction of motion of the sampled sliding variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Direction {
    /// Not yet moved from σ''(0).
    Unknown,
    /// Rising: the running extremum is a maximum.
    Rising,
    /// Falling: the running extremum is a minimum.
    Falling,
}

impl PeakDetector {
    /// Starts with σ''_M = σ''(0) = `sigma0`.
    pub fn new(sigma0: f64) -> Self {
        Self {
            sigma_m: sigma0,
            prev: sigma0,
            direction: Direction::Unknown,
        }
    }

    /// Feed the sample σ_k. Returns true when it latched a new extremum σ''_M = σ_{k−1}.
    pub fn update(&mut self, sigma: f64) -> bool {
        let (direction, turned) = match self.direction {
            _ if sigma == self.prev => (self.direction, false),
            Direction::Unknown | Direction::Falling if sigma > self.prev => {
                (Direction::Rising, self.direction == Direction::Falling)
            }
            Direction::Unknown | Direction::Rising if sigma < self.prev => {
                (Direction::Falling, self.direction == Direction::Rising)
            }
            // Still rising or still falling (or a NaN sample: nothing learned).
            d => (d, false),
        };
        if turned {
            self.sigma_m = self.prev;
        }
        self.direction = direction;
        self.prev = sigma;
        turned
    }

    /// σ''_M, the last extremal value.
    pub fn sigma_m(&self) -> f64 {
        self.sigma_m
    }
}

/// State of the suboptimal law (10)-(11) on one component: the continuous injection z2
/// (ρ_j^(i) in the GOS) and the peak detector of its sliding variable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuboptimalComponent {
    /// z2, integrated from z2(0) = 0.
    z2: f64,
    peak: PeakDetector,
}

impl SuboptimalComponent {
    /// z2(0) = 0, σ''_M = σ''(0) = `sigma0`.
    pub fn new(sigma0: f64) -> Self {
        Self {
            z2: 0.0,
            peak: PeakDetector::new(sigma0),
        }
    }

    /// One explicit Euler step of length `h` on the sliding-variable sample `sigma` = σ''(t_k):
    /// ż2 = δ W sign(σ'' − ½ σ''_M), δ = α* if (σ'' − ½ σ''_M)(σ''_M − σ'') > 0 else 1 (11),
    /// with z2 saturated at ±`z_max` ([`LawGains::z_max`]).
    ///
    /// The peak detector reads `sigma` only when `sample_start` (the first step of a 1 ms
    /// sample, when a new q̄ arrives). σ''_M is the last extremum the measurements reveal, and
    /// q̄ is new once per sample: over the sample's other steps σ'' only ramps against the held
    /// q̄ (χ̂1 moves on, q̄ does not) and jumps back at the next sample, a sawtooth at the sample
    /// rate of about β |q̇| Ts. Fed every step, the detector took each tooth for two extrema
    /// (1.95 turns per sample at h = 0.25 ms on the default arm against 0.3 at 1 ms), the
    /// switching line ½ σ''_M collapsed onto σ'' and Δτ̂'s ripple grew with the number of steps
    /// (see `crates/fd/src/defaults.rs`, [`H`](crate::defaults::H)). The switching function itself is
    /// evaluated every step.
    ///
    /// Returns z2(t_k), the value applied over this step (the state before the update), so that
    /// z2 is continuous (piecewise linear).
    pub fn step(
        &mut self,
        sigma: f64,
        sample_start: bool,
        w: f64,
        alpha_star: f64,
        z_max: f64,
        h: f64,
    ) -> f64 {
        if sample_start {
            self.peak.update(sigma);
        }
        let sigma_m = self.peak.sigma_m();
        let s = sigma - 0.5 * sigma_m;
        let delta = if s * (sigma_m - sigma) > 0.0 {
            alpha_star
        } else {
            1.0
        };
        let z2 = self.z2;
        self.z2 = (self.z2 + h * delta * w * sign(s)).clamp(-z_max, z_max);
        z2
    }
}

/// The law-specific state of one observer's N components.
///
/// In GOS observer i, component i is not driven by the law but by the local feedback (18); its
/// suboptimal entry then stays at its initial value and is never read.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LawState<const N: usize> {
    /// Super-twisting (7) is memoryless.
    SuperTwisting,
    /// Suboptimal (10)-(11): one integrator and peak detector per component.
    Suboptimal(#[serde(with = "serde_array")] [SuboptimalComponent; N]),
}

impl<const N: usize> LawState<N> {
    /// The initial state of `law`, with σ''(0) = `sigma0` for the peak detectors.
    pub fn new(law: Law, sigma0: &Vector<N>) -> Self {
        match law {
            Law::SuperTwisting => LawState::SuperTwisting,
            Law::Suboptimal => {
                LawState::Suboptimal(std::array::from_fn(|j| SuboptimalComponent::new(sigma0[j])))
            }
        }
    }

    /// One step of the law on component `j`, from the position error e1 = q̄_j − χ̂1_j and the
    /// velocity error e2 = v̂_j − χ̂2_j; `sample_start` on the first step of a 1 ms sample (see
    /// [`SuboptimalComponent::step`]). Returns (z1_j, z2_j) to apply over this step.
    #[inline]
    pub fn step_component(
        &mut self,
        j: usize,
        e1: f64,
        e2: f64,
        sample_start: bool,
        gains: &LawGains<N>,
        h: f64,
    ) -> (f64, f64) {
        match self {
            // (7) / (17), σ' = e1 (reading 4).
            LawState::SuperTwisting => super_twisting(e1, gains.lambda[j], gains.alpha[j]),
            // (10) / (16), σ'' = e2 + β e1.
            LawState::Suboptimal(c) => {
                let sigma = e2 + gains.beta * e1;
                let z2 = c[j].step(
                    sigma,
                    sample_start,
                    gains.u_m[j],
                    gains.alpha_star,
                    gains.z_max[j],
                    h,
                );
                (0.0, z2)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::math;
    use std::f64::consts::PI;

    #[test]
    fn sign_of_zero_is_zero() {
        assert_eq!(sign(0.0), 0.0);
        assert_eq!(sign(-0.0), 0.0);
        assert_eq!(sign(f64::NAN), 0.0);
        assert_eq!(sign(3.0), 1.0);
        assert_eq!(sign(-1e-300), -1.0);
        assert_eq!(super_twisting(0.0, 5.0, 2.0), (0.0, 0.0));
        assert_eq!(super_twisting(-4.0, 5.0, 2.0), (-10.0, -2.0));
    }

    #[test]
    fn law_from_integer() {
        assert_eq!(Law::try_from(1), Ok(Law::SuperTwisting));
        assert_eq!(Law::try_from(2), Ok(Law::Suboptimal));
        assert_eq!(Law::try_from(0), Err(InvalidLaw(0)));
        assert_eq!(Law::try_from(3), Err(InvalidLaw(3)));
        assert_eq!(i32::from(Law::Suboptimal), 2);
        assert_eq!(i32::from(Law::SuperTwisting), 1);
    }

    #[test]
    fn peak_detector_finds_the_extrema_of_a_sampled_sine() {
        // σ = A sin(ω t) sampled every dt. The sample nearest a crest is within dt/2 of it, so
        // the latched value is within A (1 − cos(ω dt / 2)) of ±A; the latch happens on the
        // sample after that one, i.e. within 1.5 dt after the true extremum.
        let (a, omega, dt) = (3.0, 2.0 * PI * 1.3, 1e-3);
        let mut p = PeakDetector::new(0.0);
        let value_tol = a * (1.0 - math::cos(omega * dt / 2.0)) + 1e-12;
        let mut found = 0;
        for k in 1..5000 {
            let t = k as f64 * dt;
            if p.update(a * math::sin(omega * t)) {
                // The m-th extremum of sin is at ω t = π/2 + mπ.
                let m = ((omega * t - PI / 2.0) / PI).round();
                let t_peak = (PI / 2.0 + m * PI) / omega;
                let expected = a * if (m as i64) % 2 == 0 { 1.0 } else { -1.0 };
                assert!(
                    (p.sigma_m() - expected).abs() <= value_tol,
                    "σM = {} at t = {t}",
                    p.sigma_m()
                );
                assert!(
                    t > t_peak && t - t_peak <= 1.5 * dt + 1e-12,
                    "t = {t}, peak {t_peak}"
                );
                found += 1;
            }
        }
        // 5 s at 1.3 Hz: 13 extrema (crests and troughs).
        assert_eq!(found, 13);
    }

    #[test]
    fn peak_detector_sees_a_turn_after_a_plateau() {
        let mut p = PeakDetector::new(0.0);
        for s in [1.0, 2.0, 2.0, 2.0] {
            assert!(!p.update(s));
        }
        assert!(p.update(1.5));
        assert_eq!(p.sigma_m(), 2.0);
        assert_eq!(p.direction, Direction::Falling);
    }

    #[test]
    fn the_peak_detector_reads_sigma_once_per_sample() {
        // A held measurement with σ'' ramping within each sample of 4 steps and jumping back at
        // the next: the samples themselves rise monotonically, so no extremum is revealed.
        let sawtooth = |k: usize, s: usize| 1e-3 * k as f64 + 5e-3 * s as f64;
        let (w, a, z_max, h) = (100.0, 0.5, 10.0, 2.5e-4);
        let mut once = SuboptimalComponent::new(0.0);
        let mut every = SuboptimalComponent::new(0.0);
        let mut turns_every = 0;
        for k in 0..100 {
            for s in 0..4 {
                let sigma = sawtooth(k, s);
                once.step(sigma, s == 0, w, a, z_max, h);
                let before = every.peak.sigma_m();
                every.step(sigma, true, w, a, z_max, h);
                turns_every += usize::from(every.peak.sigma_m() != before);
            }
        }
        assert_eq!(once.peak.sigma_m(), 0.0, "no extremum in the samples");
        // Fed every step, each tooth's top is taken for an extremum.
        assert!(turns_every >= 99, "{turns_every}");
    }

    #[test]
    fn suboptimal_delta_switches_per_11() {
        let (w, a) = (10.0, 0.5);
        // σ''_M = 4 (the initial sample). σ = σM: (σ − ½σM)(σM − σ) = 0 → δ = 1,
        // sign(4 − 2) = +1; the returned z2 is the value before the update.
        let mut c = SuboptimalComponent::new(4.0);
        assert_eq!(c.step(4.0, true, w, a, 1e3, 0.1), 0.0);
        assert!((c.z2 - 1.0).abs() < 1e-15);
        // Falling from σM = 4: σ = 3 is strictly between ½σM and σM: δ = α*, sign(3 − 2) = +1.
        let mut c = SuboptimalComponent::new(4.0);
        c.step(3.0, true, w, a, 1e3, 0.1);
        assert_eq!(c.peak.sigma_m(), 4.0);
        assert!((c.z2 - 0.5).abs() < 1e-15);
        // Below ½σM: δ = 1, sign(1 − 2) = −1.
        c.step(1.0, true, w, a, 1e3, 0.1);
        assert_eq!(c.peak.sigma_m(), 4.0);
        assert!((c.z2 - (0.5 - 1.0)).abs() < 1e-15);
        // Turning up again at 1: σM := 1; σ = 1.2 > ½σM and beyond σM: δ = 1, sign(+) = +1.
        c.step(1.2, true, w, a, 1e3, 0.1);
        assert_eq!(c.peak.sigma_m(), 1.0);
        assert!((c.z2 - 0.5).abs() < 1e-15);
        // Saturation: z2 never leaves ±z_max.
        for _ in 0..10 {
            c.step(5.0, true, w, a, 0.7, 0.1);
        }
        assert_eq!(c.z2, 0.7);
    }
}
