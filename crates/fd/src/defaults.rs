//! The paper's FD for the default plant, the 3-link arm: the number of joints [`N`], the nominal
//! model of the observers ([`nominal`]) and the one default parameter set [`params`], with gains
//! from measured bounds of the unknown input by the rules (8) and (11) and thresholds from the
//! fault-free calibration. The FD FMU (`manipulator_fd::defaults` re-exports this module, with
//! the FMU's own: the chain FD's start values and the warning of a default threshold at another
//! step) starts every instance from these; a controller's own code can too.
//!
//! # Measured bounds
//!
//! `cargo run --release -p fd-bounds` runs the default plant with the default nominal
//! model of the observers ([`nominal`], the plant's arm with its Coulomb
//! friction) and prints, per joint, the unknown input of (6) once the observer slides,
//! φ = B⁻¹(Δτ − η) = q̈ − f̂(τ, q̄, q̇), and its rate φ̇: fault-free (noise on, and with masses,
//! inertias and viscous frictions all +10 % and all −10 %, the corners of the model-error box
//! for gravity and inertia), and with the paper's actuator faults −50, −20, −10 N·m on joints
//! 1, 2, 3 on the nominal plant and on both ±10 % plants. It printed (rad/s², rad/s³):
//!
//! ```text
//! fault-free, default noise                    max|phi| = [0.000, 0.000, 0.001]  max|dphi/dt| = [ 0.1,  0.5,  0.9]
//! fault-free, masses/inertias/Fv +10 %         max|phi| = [0.852, 0.973, 2.367]  max|dphi/dt| = [24.1, 45.4, 41.6]
//! fault-free, masses/inertias/Fv -10 %         max|phi| = [0.852, 0.975, 2.368]  max|dphi/dt| = [26.2, 54.0, 45.9]
//! actuator -50 N.m on joint 1, nominal plant   max|phi| = [1.695, 2.952, 1.775]
//! actuator -20 N.m on joint 2, nominal plant   max|phi| = [1.180, 5.091, 5.872]
//! actuator -10 N.m on joint 3, nominal plant   max|phi| = [0.345, 2.949, 55.023]
//! actuator -50 N.m on joint 1, +10 % plant     max|phi| = [2.423, 2.784, 2.958]
//! actuator -20 N.m on joint 2, +10 % plant     max|phi| = [0.806, 5.570, 7.444]
//! actuator -10 N.m on joint 3, -10 % plant     max|phi| = [1.038, 3.896, 56.796]
//! ```
//!
//! (the other fault rows are below these). The actuator faults dominate f⁺ (link 3 has
//! B33 ≈ 0.2 kg·m², so 10 N·m is 55 rad/s²); a step fault has no bounded rate (the sliding is
//! lost for a few ms at its onset, which is what makes it visible), so φ̇ is bounded fault-free
//! only. With the Coulomb friction in the nominal model the fault-free φ̇ is model error only;
//! without it the friction reversals gave φ̇ up to [92, 245, 1089] rad/s³.
//!
//! # Thresholds
//!
//! [`T_TAU`], [`T_Q`] = margin 1.25 × the largest fault-free residual after t_settle over the
//! fault-free set of `python/manipulator_fd/calibrate.py` (nominal plant with noise seeds 1..3,
//! five plants with m, I, Jm, Fv each off by an independent uniform draw in ±10 %, seed 2024;
//! 10 s each), for both laws; the default is the larger of the two laws' values, so that one set
//! serves both. Reproduce with `cargo build-fmu` then
//! `PYTHONPATH=python python -m manipulator_fd.calibrate` (it reads the residual signals Δτ̂ and
//! ρ̃, which the thresholds do not affect). See [`T_TAU`] for the numbers.
//!
//! Not covered: a *coherent* ±10 % on all masses, inertias, rotor inertias and viscous
//! frictions. Measured with these defaults (10 s fault-free): max |Δτ̂_1| = 47.2 / 45.0 N·m
//! (+10 % / −10 %, super-twisting) and 40.0 / 39.4 N·m (suboptimal), mostly the gravity
//! error of the nominal model: as large as the paper's −50 N·m actuator-1 fault itself, so no
//! fixed threshold on |Δτ̂| (13) tells them apart (a threshold above 1.25 × 47 = 59 N·m would
//! never see the fault). That needs a better identified model or adaptive thresholds, not a
//! different threshold; the independent draws of the calibration give 18–34 N·m.
//!
//! # What the defaults achieve, and what they cannot
//!
//! On the default plant (coupled FMUs, `python -m manipulator_fd.demo`): no flag fault-free,
//! also over 40 s; the paper's six faults isolated with both laws when injected at 2.3, 3, 4 and
//! 5.1 s (48 runs), and 93 of 94 coupled runs with other sizes, times and ramps (the one left: a
//! sensor-3 ramp of +11° over 0.3 s raises nothing); 116 of 120 random held-out runs (README,
//! "Known limits"). Actuator faults are often latched first as "sensor j" at the end of the
//! isolation window (the GOS flags before the UIO, and observer j, which runs its own component
//! on the model, is quiet) and refined to "actuator j" once r_τ_j has persisted
//! ([`crate::latch`]); with the former rule (the longest consistent row) observer 1 following
//! the faulty q̄_1 through (18) made a sensor-1 fault end as "sensor 2" with the suboptimal law;
//! the window keeps the evidence of the first few hundred ms, before (18) has pulled observer j
//! onto the faulty sensor. A weaker loop (Kp = 4) would keep observer 1 quiet longer but drifts
//! (see [`params`]).
use crate::{
    ActuatorEstimatorParams, ActuatorObserver, DiffOrder, Discretisation, FdParams,
    FilterCoefficients, LatchParams, Law, LawGains, LocalFeedback, MomentumParams, PaperParams,
    SensorEvidence, ThresholdMode, ThresholdParams, UioOptions,
};
use robot::{Planar3Params, Vector};

/// Number of joints of the FMU (the paper's SMART3-S2 constrained to a vertical plane).
pub const N: usize = 3;

/// The nominal model the observers use by default: the identified model n̂ of (3), taken equal to
/// the default plant's arm, Coulomb friction included (the paper assumes n(q, q̇) identified, e.g.
/// by the procedure of its ref. \[4\], which identifies friction too). η of (3) is then the model error
/// of a real plant (parameters off from the identified ones) plus the sensor noise and
/// quantisation. Without the Coulomb term, the fault-free Δτ̂_1 reaches 15–22 N·m (joint 1's
/// Fc = 10 N·m reverses with the velocity), which makes the identification error of the paper's
/// −50 N·m fault 20–28 %; with it, the fault-free residuals stay below 5 N·m on the nominal plant.
pub fn nominal() -> Planar3Params {
    Planar3Params::default()
}

/// f⁺ of (8): max |φ_j| over the scenarios above, rounded up \[rad/s²\].
pub const F_PLUS: [f64; N] = [2.43, 5.58, 56.8];

/// Fault-free max |φ̇_j| over the scenarios above \[rad/s³\] (the rate part of the uncertainty of
/// the suboptimal law, [`suboptimal_f`]).
pub const F_PLUS_DOT: [f64; N] = [26.2, 54.0, 45.9];

/// Margin on the measured bounds: the gains are set for 1.5 × the largest value seen.
pub const MARGIN: f64 = 1.5;

/// ν of (8), 0 < ν < 1.
///
/// The bound (8) on λ grows with (1 + ν)/(1 − ν): 3 at ν = 0.5, 1.105 at ν = 0.05. λ multiplies
/// √|e1| in z1; on the 1 ms discrete observer a large λ overshoots (the λ of ν = 0.5 gave
/// identification errors of 10–44 %), so ν is taken small to keep λ near its smallest value.
pub const NU: f64 = 0.05;

/// λ is set this much above the smallest value (8) allows.
pub const LAMBDA_OVER_BOUND: f64 = 1.05;

/// α* of (11): with α* = 1 the two bounds of (11) coincide at W > 2 f⁺.
pub const ALPHA_STAR: f64 = 1.0;

/// β of the suboptimal sliding variable σ'' = e2 + β e1 \[1/s\]: the paper's (Section VI-B).
pub const BETA: f64 = 10.0;

/// Bound L of the second-order differentiator, |q⃛| ≤ L \[rad/s³\] (see
/// [`crate::Differentiator`]).
pub const DIFF_L: f64 = 100.0;

/// Internal step h of the observers \[s\]: 0.25 ms, four steps per 1 ms sample of the filter
/// (12) (reading 2: the filter runs on the per-sample mean of the injections, so its
/// meaning does not change).
///
/// Why not the paper's 1 ms: the super-twisting injections z2 = α sign e1 switch once per
/// step, and at h = 1 ms that chattering passes the filter (12) as a ripple on Δτ̂ and ρ̃: on
/// the nominal plant, fault-free, Δτ̂_1 ripple 3.8 N·m rms and ρ̃_3 never below 1.39 rad/s²
/// (0.0163 α_3, the filter's gain at the Nyquist frequency times the switching amplitude). The
/// sensor-3 fault (+11°), whose GOS signature is ρ̃_3 of observers 1 and 2, was then never
/// isolated with super-twisting (0 of 4 injections, at 3, 4, 5, 6 s, for α/f⁺ from 1.3 to 3),
/// and α had to stay at 1.5 f⁺ (at 2 f⁺ the shared T_τ1 = 44 N·m, 88 % of the −50 N·m fault,
/// and that fault was isolated as sensor 1 when injected at 5 s). With four steps per sample
/// the mean of z2 over the sample averages the switching: ripple 0.38 N·m rms, sensor 3
/// isolated 4 of 4 times with super-twisting, the other faults as before. Cost: 4 steps of
/// ~1.3 µs per 1 ms sample.
///
/// The suboptimal law gains from the steps too, since its peak detector reads σ'' once per
/// sample ([`crate::laws::SuboptimalComponent::step`]). Fault-free on the nominal plant
/// with the default noise, 10 s, after t_settle, Δτ̂ at h = 1, 0.5, 0.25, 0.1 ms:
///
/// ```text
/// rms [N·m]  joint 1: 1.39 0.53 0.36 0.31   joint 2: 0.40 0.20 0.12 0.11   joint 3: 0.041 0.023 0.014 0.011
/// max [N·m]  joint 1: 5.15 4.36 2.49 2.35   joint 2: 1.66 1.74 0.99 1.07   joint 3: 0.135 0.097 0.063 0.062
/// ```
///
/// At 0.25 ms its identification errors of the paper's actuator faults (`./run`) are 0.5, 0.4,
/// 0.1 % (3.5, 1.7, 0.3 % with the former discretisation below).
///
/// With the detector fed on every step, the former discretisation, sub-stepping made the
/// ripple larger, not smaller: joint 1 rms 1.39, 4.50, 3.05, 0.45 N·m (max 5.15, 14.8, 10.6,
/// 2.24), from the 1 kHz sawtooth of σ'' against the held q̄ that it took for extrema (the
/// UIO's σ''_M changed 0.16–0.32 times per sample and joint at 1 ms, 1.6–1.8, 1.9–2.0 and 2.0
/// times at 0.5, 0.25, 0.1 ms; read once per sample, 0.14–0.40 times at every step size;
/// measured with the NumPy oracle, tests/python/numpy_fd.py, after t_settle).
///
/// The thresholds [`T_TAU`], [`T_Q`] hold at this step only: the FMU warns at initialization
/// when `internal_step` differs while they are still the defaults
/// (`manipulator_fd::defaults::thresholds_off_their_step`).
pub const H: f64 = 2.5e-4;

/// Super-twisting α / f⁺ of (8).
///
/// For fixed f⁺ the bound (8) on λ, √(2/(α − f⁺))(α + f⁺)(1 + ν)/(1 − ν), is smallest at
/// α = 3 f⁺ (2.83 √(2f⁺) (1+ν)/(1−ν)), 6 % larger at 2 f⁺ and 25 % larger at 1.5 f⁺; α is the
/// amplitude of the switching injection, so a larger α means more ripple on Δτ̂ and ρ̃. Measured
/// at h = 0.25 ms (identification error of the paper's faults; fault-free max |Δτ̂| over the
/// calibration set; Δτ̂_1 ripple on the nominal plant):
/// - 1.5 f⁺: 4.5, 13.1, 8.9 %; [32.6, 11.1, 0.83] N·m; 0.27 N·m rms. Too close to f⁺ for the
///   discrete observer: it loses the sliding on joint 2 (1.3 f⁺: 8–13 % on every joint).
/// - 2 f⁺: 4.0, 5.4, 3.4 %; [33.5, 11.4, 0.85] N·m; 0.38 N·m rms.
/// - 3 f⁺: 4.4, 5.4, 3.1 %; [36.5, 11.9, 0.92] N·m; 0.58 N·m rms (T_τ1 = 45.6 N·m, 91 % of the
///   −50 N·m fault).
pub const ALPHA_OVER_F_PLUS: f64 = 2.0;

/// The observer gains of an M-joint arm from the bounds f⁺ (max |φ_j|) and f⁺_dot (max |φ̇_j|)
/// of its unknown input, by the rules of this module: α, λ of (8) ([`ALPHA_OVER_F_PLUS`],
/// [`LAMBDA_OVER_BOUND`]), z_max = [`MARGIN`] f⁺ and U_M of (11) ([`suboptimal_f`], [`w_min`]),
/// with β = [`BETA`]. [`params`] is this with the 3-link arm's [`F_PLUS`], [`F_PLUS_DOT`];
/// `cargo build-fmu design --robot URDF` measures another arm's (tools/build-fmu/src/design.rs).
#[derive(Clone, Debug, PartialEq)]
pub struct Gains<const M: usize> {
    /// Super-twisting α of (8): [`ALPHA_OVER_F_PLUS`] × f⁺ (α > f⁺).
    pub alpha: Vector<M>,
    /// Super-twisting λ of (8), [`LAMBDA_OVER_BOUND`] above its bound [`lambda_min`].
    pub lambda: Vector<M>,
    /// Suboptimal saturation z_max = [`MARGIN`] × f⁺: the injection must reach the fault
    /// accelerations f⁺ (with margin); above that it only feeds the transient
    /// ([`crate::LawGains::z_max`]).
    pub z_max: Vector<M>,
    /// Suboptimal W = U_M of (11): [`MARGIN`] × the bound [`w_min`] of (11) for the F of
    /// [`suboptimal_f`].
    pub u_m: Vector<M>,
}

impl<const M: usize> Gains<M> {
    /// The gains for the bounds `f_plus`, `f_plus_dot` \[rad/s², rad/s³\].
    pub fn from_bounds(f_plus: &Vector<M>, f_plus_dot: &Vector<M>) -> Self {
        let alpha = f_plus * ALPHA_OVER_F_PLUS;
        let lambda =
            Vector::<M>::from_fn(|j, _| LAMBDA_OVER_BOUND * lambda_min(alpha[j], f_plus[j]));
        let z_max = f_plus * MARGIN;
        let u_m = Vector::<M>::from_fn(|j, _| {
            MARGIN * w_min(f_plus_dot[j] + BETA * (f_plus[j] + z_max[j]))
        });
        Self {
            alpha,
            lambda,
            z_max,
            u_m,
        }
    }
}

/// The smallest λ that (8) allows for α and f⁺: √(2/(α − f⁺)) (α + f⁺)(1 + ν)/(1 − ν).
pub fn lambda_min(alpha: f64, f_plus: f64) -> f64 {
    (2.0 / (alpha - f_plus)).sqrt() * (alpha + f_plus) * (1.0 + NU) / (1.0 - NU)
}

/// The smallest W that (11) allows for an uncertainty bound F: max(F/α*, 4F/(3 − α*)).
pub fn w_min(f: f64) -> f64 {
    (f / ALPHA_STAR).max(4.0 * f / (3.0 - ALPHA_STAR))
}

/// The bound F of the uncertain part of σ̈'' that the suboptimal law (10)-(11) must dominate.
///
/// σ'' = e2 + β e1 with ė1 = e2, ė2 = φ − z2 gives σ̈'' = φ̇ − ż2 + β (φ − z2): the uncertain part
/// is φ̇ + β (φ − z2), bounded by f⁺_dot + β (f⁺ + z_max) with the saturation |z2| ≤ z_max
/// ([`crate::LawGains::z_max`]). The β term is what a step fault excites (φ jumps by up to
/// f⁺ while z2 is still at the fault-free value), so W from this F also sets how fast z2
/// reaches a step fault: ~ f⁺ / W = 9, 10, 13 ms on joints 1, 2, 3.
pub fn suboptimal_f(j: usize, beta: f64, z_max: f64) -> f64 {
    F_PLUS_DOT[j] + beta * (F_PLUS[j] + z_max)
}

/// Actuator thresholds T_τ of (13) \[N·m\]: 1.25 × the fault-free max |Δτ̂_j| of the calibration
/// (see the module docs), the larger of the two laws.
///
/// `python -m manipulator_fd.calibrate` printed (fault-free max over the set, N·m; plant of
/// commit 1f420c3, the quintic fade-in): super-twisting [32.75, 11.36, 0.86], suboptimal
/// [26.06, 9.33, 0.69]; joints 1 and 2 from the plant with m2, m3 +9.3 %, +8.0 % (draw #4),
/// i.e. the gravity error. T_τ1 is 82 % of the paper's −50 N·m fault: the filter (12) alone takes ~280 ms to reach that; the detection
/// comes earlier (95–130 ms, and first by the GOS) because the injection overshoots while the
/// observer regains the sliding.
pub const T_TAU: [f64; N] = [40.94, 14.20, 1.09];

/// Sensor thresholds T_q,k of (19)-(20) \[rad/s²\]: 1.25 × the fault-free max over observers
/// i ≠ k of |ρ̃_k^(i)|, the larger of the two laws.
///
/// `python -m manipulator_fd.calibrate` printed (fault-free max over the set, rad/s²):
/// super-twisting [0.633, 1.320, 4.026], suboptimal [0.578, 1.008, 3.146]: every entry is
/// the super-twisting one.
pub const T_Q: [f64; N] = [0.792, 1.650, 5.032];

/// Gains K_O of the generalized-momentum observer (`actuator_observer = 2`) \[1/s\]: its r is
/// Δτ − η through 1/(1 + s/K_O). 20 1/s (time constant 50 ms, a third of the filter (12)'s) is
/// measured in reports/momentum-observer-gain-68bdd30.md against the fault-free |r| it lets through.
pub const K_O: [f64; N] = [20.0; N];

/// Velocity width v_rev of the reversal allowance of threshold mode 2 \[rad/s\]: the fault-free
/// |Δτ̂| peaks of the commissioned FD sit at |q̇_j| ≈ 0.02–0.1 rad/s (reports/threshold-sources-c28c04b.md).
pub const V_REV: f64 = 0.05;

/// Jump thresholds T_jump,j of q̄ over one sample \[rad\] (0.17°). Measured on the default arm
/// (both laws, 1 s to the end of 5 s runs): fault-free |q̄_k − q̄_{k−1} − χ̂2 Ts| ≤ 1.2e-4 rad
/// (the resolvers' quantisation and the noise); with actuator faults up to 80 N·m on joint 1,
/// 30 on joint 2 and 15 on joint 3 (the fast light joint, whose χ̂2 lags the fault's
/// acceleration) ≤ 9.9e-4; a 0.5° sensor step gives 8.7e-3. 3e-3 is 3× above the largest
/// actuator case and below a 0.2° step.
pub const T_JUMP: [f64; N] = [3e-3; N];

/// Kink thresholds T_kink,j of q̄ \[rad\] (a slope change of 0.02 rad/s within one sample,
/// 1.1°/s). Measured with the nominal model (`scripts/kink_designs.py --nominal`): the kink
/// statistic ([`crate::kink`]) stays at or below 6.9e-6 rad over 30 s fault-free, on the
/// nominal plant and on plants whose m, lc, I, Jm, Fv, Fc are each off by up to ±10 %, both
/// trajectories, noise × 1 and × 2: the model error is slow and falls into the test's
/// nuisance, and actuator faults are acceleration steps, which the test rejects whatever
/// their size. What is left near a light link's velocity reversal reaches that level, and
/// an actuator fault that sharpens the reversal 1.5 × it; 2e-5 is 2.9 × it, as `commission`
/// sets T_kink (3 × the log's largest statistic with the identified model).
pub const T_KINK: [f64; N] = [2e-5; N];

/// GOS local feedback (18) Kp \[1/s²\]: the smallest gain that keeps the ignored component
/// of observers 1 and 2 stable, with a 20 % margin (see [`params`]).
pub const KP: f64 = 12.0;

/// GOS local feedback (18) Kd \[1/s\]: critically damped with [`KP`], 2 √Kp.
pub const KD: f64 = 7.0;

/// The FD's default parameter set for the 3-link arm, the FMU's start values.
///
/// Besides the gains and thresholds above: the super-twisting law, β = 10 (the paper's), the
/// second-order differentiator with L = 100 rad/s³, the unity-gain filter (12) with the paper's
/// a, t_settle = 1 s, and the latch of [`crate::latch`]: t_confirm = 10 ms,
/// t_window = 300 ms, t_persist = 0, t_replace = 700 ms.
///
/// **t_persist = 0**: in an episode without a jump of q̄, the GOS pattern of sensor j is read
/// as actuator j from its first sample (latch rule 1). Measured on a held-out sweep of 57 runs
/// per law (actuator steps of 0.2-1.2 × the paper's sizes, sensor steps of 1-8°, 1 s ramps of
/// both kinds, fault-free; onsets 2.5-5 s, other noise seeds): actuator faults latched as sensor
/// faults 0 and 0 (super-twisting, suboptimal), against 2 and 0 with t_persist = 0.1 s and 4
/// and 4 before the jump rule; the price is the 1 s sensor ramps of 8° on joints 1 and 2, which
/// make no jump and read as actuators (4 of 12 ramp runs; 2 with 0.1 s). Correct final codes
/// 48 / 48 of 57 either way; the rest are faults below the thresholds, never detected.
/// (Measured before the kink test of q̄, [`T_KINK`], which now isolates those ramps as sensors.)
///
/// **Unanimous latch**: a row with t_confirm of evidence and no other row with any latches at
/// once, not at the end of t_window (latch rule 2); t_window only bounds the wait when the
/// evidence is mixed. The paper's actuator faults get their code 28–138 ms after the onset
/// instead of ~400 ms (`./run`), with the same codes. Nor does less than t_confirm of other
/// evidence hold back a row whose latest t_confirm came alone (`Evidence::prevailing`): on a
/// Panda actuator-4 step one sample of r_q6, 7 ms before r_τ4 rose, kept the code to 322 ms.
///
/// **GOS local feedback (18), Kp = 12 s⁻², Kd = 7 s⁻¹**, chosen on evidence. Component i of
/// observer i runs on the model with ρ_i = Kp e_i + Kd ė_i; linearised,
/// ë_i + Kd ė_i + (Kp − G_i) e_i = φ_i with G_i = ∂f̂_i/∂q_i, the gravity stiffness of joint i
/// (positive = destabilising). Along the default trajectory G_i reaches [5.2, 10.3, 22.5] s⁻²
/// (finite differences of the independent sympy model, tests/python/reference_arm.py).
/// Table I needs the faulty sensor's observer to keep following the model rather than the
/// faulty q̄_i, which asks for a weak loop; the loop must still be stable. Measured with
/// thresholds recalibrated for each Kp, the paper's six faults injected at 3, 4, 5, 6 s:
/// - Kp = 4, Kd = 4 (the former default, below G_2): fault-free, the ignored components drift
///   under model error: max |ρ̃_k| over the calibration set [0.66, 2.40, 4.24] rad/s² over
///   1–10 s but [0.72, 8.37, 26.9] over 10–40 s (suboptimal; super-twisting [0.67, 2.47,
///   5.28] and [0.68, 11.2, 20.8]): false alarms in any run longer than the calibration. (It
///   isolates sensor 1 at all four times, but sensors 2 and 3 at 1–2 of 4.)
/// - Kp = 12, Kd = 7 (above G_1, G_2 with a 20 % margin; critically damped): [0.65, 1.10, 3.10]
///   over 1–10 s and [0.76, 1.13, 3.16] over 10–40 s (suboptimal; super-twisting
///   [0.63, 1.32, 4.03] and [0.69, 1.32, 4.18]): no drift, below the thresholds. Link 3 is
///   light and weakly coupled, so the residual drift of observer 3's own component hardly
///   reaches its components 1 and 2. Actuator faults and sensor 2, 3 faults isolated at all
///   four times with both laws; sensor 1 at 2 of 4 (super-twisting) and 0 of 4 (suboptimal):
///   observer 1 follows the faulty q̄_1 within ~0.7 s, after which Table I's column 2 holds
///   (see the module docs).
/// - Kp = 25 or 36 (above every G_i): as Kp = 12, but sensor 1 isolated 0 of 4 times with
///   either law.
/// - Kp = 2, Kd = 3: the components drift within 10 s (fault-free max |ρ̃_3| 36–47 rad/s²).
pub fn params() -> FdParams<N> {
    let gains = Gains::from_bounds(&Vector::from(F_PLUS), &Vector::from(F_PLUS_DOT));
    FdParams {
        paper: PaperParams {
            law: Law::SuperTwisting,
            gains: LawGains {
                lambda: gains.lambda,
                alpha: gains.alpha,
                u_m: gains.u_m,
                alpha_star: ALPHA_STAR,
                beta: BETA,
                z_max: gains.z_max,
            },
            local: LocalFeedback { kp: KP, kd: KD },
            diff_order: DiffOrder::Second,
            diff_l: DIFF_L,
            filter: FilterCoefficients::default(),
        },
        discretisation: Discretisation { h: H },
        actuator: ActuatorEstimatorParams {
            observer: ActuatorObserver::Uio,
            uio: UioOptions::PAPER,
            momentum: MomentumParams {
                k_o: Vector::<N>::from(K_O),
                filter: false,
            },
        },
        thresholds: ThresholdParams {
            t_tau: Vector::<N>::from(T_TAU),
            mode: ThresholdMode::Fixed,
            c_g: Vector::<N>::zeros(),
            c_b: Vector::<N>::zeros(),
            t_rev: Vector::<N>::zeros(),
            v_rev: V_REV,
            t_q: Vector::<N>::from(T_Q),
            c_q_rev: Vector::<N>::zeros(),
        },
        evidence: SensorEvidence {
            t_jump: Vector::<N>::from(T_JUMP),
            t_kink: Vector::<N>::from(T_KINK),
            v_stick: 0.0,
        },
        latch: LatchParams {
            t_settle: 1.0,
            t_confirm: 0.01,
            t_window: 0.3,
            t_persist: 0.0,
            t_replace: 0.7,
            t_kink_memory: 1.0,
            actuator_faults_only: false,
        },
    }
}

/// [`params`] extended to `M` joints: joint j takes the values of joint ((j − 1) mod 3) + 1.
/// Not a calibration of any M-joint arm (its gains and thresholds belong to the 3-link one): it
/// exercises the N-joint code paths, for the cost against N (fmus/fd/benches/chain.rs) and the
/// no-allocation tests.
pub fn params_extended<const M: usize>() -> FdParams<M> {
    let p = params();
    let ext = |v: &Vector<N>| Vector::<M>::from_fn(|j, _| v[j % N]);
    let (pp, tp, ep) = (&p.paper, &p.thresholds, &p.evidence);
    FdParams {
        paper: PaperParams {
            law: pp.law,
            gains: LawGains {
                lambda: ext(&pp.gains.lambda),
                alpha: ext(&pp.gains.alpha),
                u_m: ext(&pp.gains.u_m),
                alpha_star: pp.gains.alpha_star,
                beta: pp.gains.beta,
                z_max: ext(&pp.gains.z_max),
            },
            local: pp.local,
            diff_order: pp.diff_order,
            diff_l: pp.diff_l,
            filter: pp.filter,
        },
        discretisation: p.discretisation,
        actuator: ActuatorEstimatorParams {
            observer: p.actuator.observer,
            uio: p.actuator.uio,
            momentum: MomentumParams {
                k_o: ext(&p.actuator.momentum.k_o),
                filter: p.actuator.momentum.filter,
            },
        },
        thresholds: ThresholdParams {
            t_tau: ext(&tp.t_tau),
            mode: tp.mode,
            c_g: ext(&tp.c_g),
            c_b: ext(&tp.c_b),
            t_rev: ext(&tp.t_rev),
            v_rev: tp.v_rev,
            t_q: ext(&tp.t_q),
            c_q_rev: ext(&tp.c_q_rev),
        },
        evidence: SensorEvidence {
            t_jump: ext(&ep.t_jump),
            t_kink: ext(&ep.t_kink),
            v_stick: ep.v_stick,
        },
        latch: p.latch.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_gains_satisfy_8_and_11() {
        let full = params();
        let p = &full.paper.gains;
        for j in 0..N {
            assert!(p.alpha[j] > F_PLUS[j], "(8): alpha > f+");
            assert!(
                p.lambda[j] > lambda_min(p.alpha[j], F_PLUS[j]),
                "(8): lambda bound"
            );
            assert!(
                p.u_m[j] > w_min(F_PLUS_DOT[j]),
                "(11): W bound, fault-free rate"
            );
            assert!(
                p.u_m[j] > w_min(suboptimal_f(j, p.beta, p.z_max[j])),
                "(11): W bound with the beta term"
            );
            assert!(
                p.z_max[j] > F_PLUS[j],
                "the saturation leaves the fault reachable"
            );
            assert!(full.thresholds.t_tau[j] > 0.0 && full.thresholds.t_q[j] > 0.0);
        }
        const { assert!(NU > 0.0 && NU < 1.0) };
        assert!(p.alpha_star > 0.0 && p.alpha_star < 3.0);
        assert_eq!(full.substeps(), 4, "h = 0.25 ms");
        assert!(
            (full.paper.local.kd - 2.0 * full.paper.local.kp.sqrt()).abs() < 0.1,
            "critically damped (18)"
        );
        full.validate().expect("valid");
    }

    #[test]
    fn the_default_gains_are_the_documented_ones() {
        let p = params().paper.gains;
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
        // α = 2 f⁺, λ = 1.05 λ_min(ν = 0.05), W = 1.5 · 2 · (ḟ⁺ + β (f⁺ + z_max)) with
        // z_max = 1.5 f⁺.
        for (j, (a, l, w)) in [
            (4.86, 7.67, 260.8),
            (11.16, 11.63, 580.5),
            (113.6, 37.1, 4397.7),
        ]
        .into_iter()
        .enumerate()
        {
            assert!(
                close(p.alpha[j], a, 1e-9) && close(p.z_max[j], 0.75 * a, 1e-9),
                "alpha[{j}] = {}",
                p.alpha[j]
            );
            assert!(close(p.lambda[j], l, 0.05), "lambda[{j}] = {}", p.lambda[j]);
            assert!(close(p.u_m[j], w, 0.1), "u_m[{j}] = {}", p.u_m[j]);
        }
    }
}
