//! The stages of [`Diagnoser::step`](super::Diagnoser::step), in the order the step runs them.
//! Each owns its state and the values it derives from its parameter group (gains, filter
//! coefficients, durations in samples), so the step reads no parameter itself; `set` takes a
//! new parameter set while running (the structural parameters are checked unchanged before).

#![forbid(unsafe_code)]

use robot::{Manipulator, Matrix, Vector};
use serde::{Deserialize, Serialize};

use crate::ObserverInputs;
use crate::differentiator::Differentiator;
use crate::dynamics::AtQBar;
use crate::filter::{ChatterFilter, MatrixFilter, TS, VectorFilter};
use crate::gos::{GosBank, LocalFeedback};
use crate::isolation::{Isolation, isolate};
use crate::kink::{self, KinkDetector};
use crate::latch::{Change, LatchSamples, Latcher};
use crate::laws::LawGains;
use crate::momentum::{self, MomentumObserver};
use crate::params::{
    ActuatorObserver, FdParams, LatchParams, PaperParams, SensorEvidence, ThresholdParams,
};
use crate::residuals::{
    ThresholdMode, actuator_residuals, configuration_load, reversal_allowance, sensor_residuals,
};
use crate::uio::Uio;
use robot::serde_array;

/// An episode ends when the residuals have been clear for the time the filter (12) takes to
/// reach 1 − QUIET_TOLERANCE of a step (457 ms for the default filter).
const QUIET_TOLERANCE: f64 = 0.05;

/// Whole samples in `duration` (tolerant to its decimal representation).
fn samples_in(duration: f64) -> u64 {
    (duration / TS - 1e-6).ceil().max(0.0) as u64
}

/// The per-step gain 1 − e^(−2π f_c h) of a first-order low-pass with cut-off `f_c` \[Hz\],
/// exact for a step held over h; 0 for f_c = 0 (off).
fn low_pass_gain(f_c: f64, h: f64) -> f64 {
    if f_c > 0.0 {
        1.0 - robot::math::exp(-2.0 * std::f64::consts::PI * f_c * h)
    } else {
        0.0
    }
}

/// The time base: h, Ts / h steps per sample, the steps of the current sample, the completed
/// samples and t_settle in samples (residuals are 0 before it).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Clock {
    /// The internal step h \[s\].
    pub h: f64,
    /// Ts / h.
    pub substeps: u32,
    /// Internal steps of the current sample so far.
    pub steps: u32,
    /// Completed samples since the start (or the last restart).
    pub samples: u64,
    /// t_settle in samples.
    pub settle_samples: u64,
}

impl Clock {
    pub fn new<const N: usize>(p: &FdParams<N>) -> Self {
        Self {
            h: p.discretisation.h,
            substeps: p.substeps(),
            steps: 0,
            samples: 0,
            settle_samples: samples_in(p.latch.t_settle),
        }
    }

    pub fn set(&mut self, latch: &LatchParams) {
        self.settle_samples = samples_in(latch.t_settle);
    }

    /// The coming step is the first of a sample (q̄ is new).
    pub fn sample_start(&self) -> bool {
        self.steps == 0
    }

    /// t_settle has passed: residuals count.
    pub fn settled(&self) -> bool {
        self.samples >= self.settle_samples
    }

    /// Count a step; whether it completed the sample.
    pub fn step(&mut self) -> bool {
        self.steps += 1;
        self.steps >= self.substeps
    }

    /// End the sample: the number of steps the sample means divide by; counts the sample.
    pub fn complete_sample(&mut self) -> f64 {
        let m = f64::from(self.steps.max(1));
        self.steps = 0;
        self.samples += 1;
        m
    }
}

/// Sensor evidence of q̄, at each sample's start: the jump test against the motion χ̂2 Ts the
/// estimator predicted, and the kink test ([`crate::kink`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct EvidenceStage<const N: usize> {
    params: SensorEvidence<N>,
    /// q̄ at the first step of the last sample and the velocity estimate at its end (χ̂2 of the
    /// UIO, v̂ with the momentum observer): the jump test's prediction, and the UIO's
    /// extrapolation of q̄ ([`crate::UioOptions::st_extrapolate_q`]).
    pub q_sample: Vector<N>,
    pub chi2_sample: Vector<N>,
    /// q̄_j jumped at the start of the last sample ([`SensorEvidence::t_jump`]).
    #[serde(with = "serde_array")]
    pub q_jump: [bool; N],
    /// The kink test of q̄ over the last samples, and by how much q̄_j kinked M samples ago
    /// (the slope change ĉ_j, 0 without a kink).
    kinks: KinkDetector<N>,
    #[serde(with = "serde_array")]
    pub kink_slope: [f64; N],
}

impl<const N: usize> EvidenceStage<N> {
    pub fn new(params: &SensorEvidence<N>, q0: &Vector<N>) -> Self {
        Self {
            params: params.clone(),
            q_sample: *q0,
            chi2_sample: Vector::zeros(),
            q_jump: [false; N],
            kinks: KinkDetector::new(),
            kink_slope: [0.0; N],
        }
    }

    pub fn set(&mut self, params: &SensorEvidence<N>) {
        self.params = params.clone();
    }

    /// A sample starts with `q_meas`: q̄ is held over it, so a jump shows here, against the
    /// motion χ̂2 Ts that the estimator predicted over the last sample. `at` is the model at q̄
    /// of the last step, `v_hat` the differentiator's velocity of the last step.
    pub fn sample_start<R: Manipulator<N>>(
        &mut self,
        model: &R,
        at: Option<&AtQBar<N, R::Configuration>>,
        q_meas: &Vector<N>,
        tau: &Vector<N>,
        v_hat: &Vector<N>,
    ) {
        for j in 0..N {
            let moved = q_meas[j] - self.q_sample[j] - self.chi2_sample[j] * TS;
            self.q_jump[j] = moved.abs() > self.params.t_jump[j];
        }
        self.q_sample = *q_meas;
        let v_stick = self.params.v_stick;
        // f̂ at q̄ of the sample before: the model at q̄ of the last step, unless q̄ changed
        // within that sample.
        self.kink_slope = self.kinks.push(
            q_meas,
            tau,
            |q, qd, tau| {
                if v_stick > 0.0 {
                    // The Coulomb term at the differentiator's velocity, not at q̄'s central
                    // difference, whose noise flips tanh(q̇/v_c) in the stick band
                    // (SensorEvidence::v_stick).
                    let coulomb = model.coulomb(qd) - model.coulomb(v_hat);
                    AtQBar::forward_dynamics(at, model, q, qd, &(tau + coulomb))
                } else {
                    AtQBar::forward_dynamics(at, model, q, qd, tau)
                }
            },
            &self.params.t_kink,
            v_stick,
        );
    }

    /// A sample ends with the estimator's velocity `chi2`, the next jump test's prediction.
    pub fn sample_end(&mut self, chi2: &Vector<N>) {
        self.chi2_sample = *chi2;
    }

    /// After the sample was counted: no evidence before t_settle.
    pub fn complete_sample(&mut self, clock: &Clock) {
        if clock.samples < clock.settle_samples + kink::WA as u64 {
            // A kink is decided WA samples after its centre: one whose centre lies before
            // t_settle is not evaluated, like a residual there.
            self.kink_slope = [0.0; N];
        }
        if !clock.settled() {
            self.q_jump = [false; N];
        }
    }

    /// Whether q̄_j kinked by more than T_kink,j M samples before the last sample.
    pub fn q_kink(&self) -> [bool; N] {
        self.kink_slope.map(|c| c != 0.0)
    }
}

/// The differentiator of q̄: v̂ (and v̇̂ with the second order) for the GOS errors ė, the
/// momentum observer and the thresholds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct VelocityStage<const N: usize> {
    pub differentiator: Differentiator<N>,
    /// v̂ of the last step.
    pub v_hat: Vector<N>,
}

impl<const N: usize> VelocityStage<N> {
    pub fn new(paper: &PaperParams<N>, q0: &Vector<N>) -> Self {
        Self {
            differentiator: Differentiator::new(paper.diff_order, paper.diff_l, q0),
            v_hat: Vector::zeros(),
        }
    }

    pub fn set(&mut self, paper: &PaperParams<N>) {
        self.differentiator.set_bound(paper.diff_l);
    }

    pub fn step(&mut self, q_meas: &Vector<N>, h: f64) {
        self.v_hat = self.differentiator.step(q_meas, h);
    }
}

/// The UIO (4) with the refinements in effect for its law.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct UioStage<const N: usize> {
    pub uio: Uio<N>,
    gains: LawGains<N>,
    /// q̄ extrapolated between samples ([`crate::UioOptions::st_extrapolate_q`], law 1).
    extrapolates_q: bool,
    /// n̂'s Coulomb term at v̂ ([`crate::UioOptions::st_coulomb_v_hat`], law 1).
    coulomb_at_v_hat: bool,
    /// The per-step gain of the low-pass z̄1 ([`crate::UioOptions::st_velocity_cutoff`]).
    z1_gain: f64,
}

/// What estimates the actuator faults ([`crate::ActuatorEstimatorParams::observer`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) enum Estimator<const N: usize> {
    /// The paper's UIO (4).
    Uio(UioStage<N>),
    /// The generalized-momentum observer, with exp(−K_O h) per joint.
    Momentum {
        observer: MomentumObserver<N>,
        decay: Vector<N>,
        /// Δτ̂ = F * r instead of r ([`crate::MomentumParams::filter`]).
        filtered: bool,
    },
}

/// The actuator estimator and its way to Δτ̂: the sample mean of the raw estimate (B(q̄) z2 or
/// r), through the chatter pre-filter and (12) for the UIO (14).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct ActuatorStage<const N: usize> {
    pub estimator: Estimator<N>,
    /// The UIO's pre-filter of B(q̄) z2 before (12) (`st_chatter_cutoff` or
    /// `so_chatter_cutoff` by the law).
    chatter_filter: ChatterFilter<N>,
    /// F * B(q̄) z2 = Δτ̂ (14) (and F * r with the filtered momentum observer).
    dtau_filter: VectorFilter<N>,
    /// The raw actuator estimate of the last step: B(q̄) z2 (UIO) or r (momentum observer).
    pub raw_dtau: Vector<N>,
    /// Its sum over the current sample's steps.
    raw_sum: Vector<N>,
    /// Δτ̂ of the last sample.
    pub dtau_hat: Vector<N>,
}

impl<const N: usize> ActuatorStage<N> {
    pub fn new(p: &FdParams<N>, q0: &Vector<N>) -> Self {
        let estimator = match p.actuator.observer {
            ActuatorObserver::Uio => Estimator::Uio(UioStage {
                uio: Uio::new(p.paper.law, q0),
                gains: p.paper.gains,
                extrapolates_q: p.extrapolates_q(),
                coulomb_at_v_hat: p.coulomb_at_v_hat(),
                z1_gain: low_pass_gain(p.velocity_cutoff(), p.discretisation.h),
            }),
            ActuatorObserver::Momentum => Estimator::Momentum {
                observer: MomentumObserver::new(),
                decay: momentum::decay(&p.actuator.momentum.k_o, p.discretisation.h),
                filtered: p.actuator.momentum.filter,
            },
        };
        Self {
            estimator,
            chatter_filter: ChatterFilter::new(p.chatter_cutoff()),
            dtau_filter: VectorFilter::new(p.paper.filter),
            raw_dtau: Vector::zeros(),
            raw_sum: Vector::zeros(),
            dtau_hat: Vector::zeros(),
        }
    }

    pub fn set(&mut self, p: &FdParams<N>) {
        match &mut self.estimator {
            Estimator::Uio(s) => {
                s.gains = p.paper.gains;
                s.extrapolates_q = p.extrapolates_q();
                s.coulomb_at_v_hat = p.coulomb_at_v_hat();
                s.z1_gain = low_pass_gain(p.velocity_cutoff(), p.discretisation.h);
                if s.z1_gain == 0.0 {
                    // Off means n̂ at χ̂2 again, not at χ̂2 plus a z̄1 frozen where it was.
                    s.uio.clear_z1_bar();
                }
            }
            Estimator::Momentum {
                decay, filtered, ..
            } => {
                *decay = momentum::decay(&p.actuator.momentum.k_o, p.discretisation.h);
                *filtered = p.actuator.momentum.filter;
            }
        }
        self.chatter_filter.set_cutoff(p.chatter_cutoff());
        self.dtau_filter.set_coefficients(p.paper.filter);
    }

    /// One step of the estimator at the model `at` of q̄; `evidence` holds q̄ and χ̂2 of the
    /// sample's start, `clock` the steps of the sample before this one. Returns B(q̄), which
    /// the thresholds' inertial term reads.
    pub fn step<R: Manipulator<N>>(
        &mut self,
        model: &R,
        at: &AtQBar<N, R::Configuration>,
        inputs: ObserverInputs<'_, N>,
        evidence: &EvidenceStage<N>,
        clock: &Clock,
    ) -> Matrix<N> {
        let h = clock.h;
        let b = match &mut self.estimator {
            Estimator::Uio(s) => {
                // n̂(q̄, χ̂2) at the sample's configuration of q̄.
                let velocity = s.uio.velocity();
                let mut n_hat = model.n_at(&at.configuration, &velocity);
                if s.coulomb_at_v_hat {
                    // The Coulomb term at v̂ (UioOptions::st_coulomb_v_hat).
                    n_hat += model.coulomb(inputs.v_hat) - model.coulomb(&velocity);
                }
                // st_extrapolate_q: q̄ between samples along χ̂2 of the sample's start, so e1
                // carries no sawtooth of q̇ Ts (UioOptions::st_extrapolate_q).
                let q_between;
                let uio_inputs = if s.extrapolates_q {
                    q_between =
                        evidence.q_sample + evidence.chi2_sample * (f64::from(clock.steps) * h);
                    ObserverInputs {
                        q_bar: &q_between,
                        ..inputs
                    }
                } else {
                    inputs
                };
                // z̄1 follows z1 from t_settle on: before, z1 carries the UIO's convergence from
                // χ̂2(0) = 0, which a low-pass of 0.2 Hz would hold for seconds.
                let z1_gain = if clock.settled() { s.z1_gain } else { 0.0 };
                s.uio
                    .step(&at.factor, &n_hat, uio_inputs, &s.gains, z1_gain, h);
                self.raw_dtau = at.b * s.uio.z2();
                at.b
            }
            Estimator::Momentum {
                observer, decay, ..
            } => {
                let (b, beta) = model.inertia_and_beta(inputs.q_bar, inputs.v_hat);
                observer.step(&b, &beta, inputs.tau, inputs.v_hat, decay, h);
                self.raw_dtau = *observer.r();
                b
            }
        };
        self.raw_sum += self.raw_dtau;
        b
    }

    /// End of a sample of `m` steps: Δτ̂ from the sample mean of the raw estimate.
    pub fn complete_sample(&mut self, m: f64) {
        let raw = self.raw_sum / m;
        self.raw_sum = Vector::zeros();
        self.dtau_hat = match self.estimator {
            Estimator::Momentum {
                filtered: false, ..
            } => raw,
            Estimator::Momentum { filtered: true, .. } => self.dtau_filter.step(&raw),
            Estimator::Uio(_) => {
                let smoothed = self.chatter_filter.step(&raw);
                self.dtau_filter.step(&smoothed)
            }
        };
    }
}

/// The GOS bank (15)-(18) and ρ̃ = F * ρ^(i), the sample mean of ρ^(i) through (12).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct GosStage<const N: usize> {
    pub bank: GosBank<N>,
    gains: LawGains<N>,
    local: LocalFeedback,
    /// ρ^(i) summed over the current sample's steps, column i = observer i.
    rho_sum: Matrix<N>,
    /// F * ρ^(i).
    pub rho_filter: MatrixFilter<N>,
}

impl<const N: usize> GosStage<N> {
    pub fn new(paper: &PaperParams<N>, q0: &Vector<N>) -> Self {
        Self {
            bank: GosBank::new(paper.law, q0),
            gains: paper.gains,
            local: paper.local,
            rho_sum: Matrix::zeros(),
            rho_filter: MatrixFilter::new(paper.filter),
        }
    }

    pub fn set(&mut self, paper: &PaperParams<N>) {
        self.gains = paper.gains;
        self.local = paper.local;
        self.rho_filter.set_coefficients(paper.filter);
    }

    pub fn step<R: Manipulator<N>>(
        &mut self,
        model: &R,
        at: &AtQBar<N, R::Configuration>,
        inputs: ObserverInputs<'_, N>,
        h: f64,
    ) {
        self.bank.step(
            model,
            &at.configuration,
            inputs,
            &self.gains,
            &self.local,
            h,
        );
        self.rho_sum += self.bank.rho();
    }

    /// End of a sample of `m` steps: ρ̃ from the sample mean of ρ^(i).
    pub fn complete_sample(&mut self, m: f64) {
        let rho = self.rho_sum / m;
        self.rho_sum = Matrix::zeros();
        self.rho_filter.step(&rho);
    }
}

/// The thresholds of r_τ and r_q: T_τ, T_q, and the filtered allowances in effect.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct ThresholdStage<const N: usize> {
    params: ThresholdParams<N>,
    /// T_q follows the reversal allowance (some c_q,k > 0).
    q_allowance: bool,
    /// ĝ(q̄) of the sample (threshold mode 2): q̄ is held over it, so it is taken once.
    gravity: Vector<N>,
    /// The model-error bound of the thresholds (threshold mode 2; 0 otherwise) and the
    /// reversal allowance of T_q (0 when off), summed over the current sample's steps.
    load_sum: Vector<N>,
    q_load_sum: Vector<N>,
    /// F * the model-error bound (threshold mode 2).
    load_filter: VectorFilter<N>,
    /// F * the reversal allowance of T_q ([`ThresholdParams::c_q_rev`]).
    q_load_filter: VectorFilter<N>,
    /// The thresholds r_τ is compared with: T_τ, plus the filtered bound in mode 2.
    pub t_tau_eff: Vector<N>,
    /// The thresholds r_q is compared with: T_q, plus the filtered reversal allowance.
    pub t_q_eff: Vector<N>,
}

impl<const N: usize> ThresholdStage<N> {
    pub fn new(p: &FdParams<N>) -> Self {
        let filter = p.paper.filter;
        Self {
            params: p.thresholds.clone(),
            q_allowance: p.thresholds.q_allowance(),
            gravity: Vector::zeros(),
            load_sum: Vector::zeros(),
            q_load_sum: Vector::zeros(),
            load_filter: VectorFilter::new(filter),
            q_load_filter: VectorFilter::new(filter),
            t_tau_eff: p.thresholds.t_tau,
            t_q_eff: p.thresholds.t_q,
        }
    }

    pub fn set(&mut self, p: &FdParams<N>) {
        self.params = p.thresholds.clone();
        self.q_allowance = p.thresholds.q_allowance();
        self.load_filter.set_coefficients(p.paper.filter);
        self.q_load_filter.set_coefficients(p.paper.filter);
    }

    /// One step: the bounds at q̄ with B(q̄) `b`, the differentiator's v̂ and v̇̂.
    pub fn step<R: Manipulator<N>>(
        &mut self,
        model: &R,
        q_meas: &Vector<N>,
        b: &Matrix<N>,
        velocity: &VelocityStage<N>,
        sample_start: bool,
    ) {
        let acceleration = velocity.differentiator.acceleration();
        if self.params.mode == ThresholdMode::Configuration {
            if sample_start {
                self.gravity = model.gravity(q_meas);
            }
            let inertial = b * acceleration;
            self.load_sum += configuration_load(
                &self.gravity,
                &inertial,
                &velocity.v_hat,
                &self.params.load_coefficients(),
            );
        }
        if self.q_allowance {
            self.q_load_sum += reversal_allowance(
                &velocity.v_hat,
                acceleration,
                &self.params.c_q_rev,
                self.params.v_rev,
            );
        }
    }

    /// End of a sample of `m` steps: the thresholds of its residuals.
    pub fn complete_sample(&mut self, m: f64) {
        let (load, q_load) = (self.load_sum / m, self.q_load_sum / m);
        (self.load_sum, self.q_load_sum) = (Vector::zeros(), Vector::zeros());
        self.t_tau_eff = match self.params.mode {
            ThresholdMode::Fixed => self.params.t_tau,
            ThresholdMode::Configuration => self.params.t_tau + self.load_filter.step(&load),
        };
        self.t_q_eff = if self.q_allowance {
            self.params.t_q + self.q_load_filter.step(&q_load)
        } else {
            self.params.t_q
        };
    }
}

/// The residuals (13), (19)-(20) and Table II on them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct ResidualStage<const N: usize> {
    /// [`LatchParams::actuator_faults_only`].
    actuator_faults_only: bool,
    #[serde(with = "serde_array")]
    pub r_tau: [bool; N],
    #[serde(with = "serde_array")]
    pub r_q: [bool; N],
    /// Table II on the last sample.
    pub isolation: Isolation,
}

impl<const N: usize> ResidualStage<N> {
    pub fn new(latch: &LatchParams) -> Self {
        Self {
            actuator_faults_only: latch.actuator_faults_only,
            r_tau: [false; N],
            r_q: [false; N],
            isolation: Isolation::None,
        }
    }

    pub fn set(&mut self, latch: &LatchParams) {
        self.actuator_faults_only = latch.actuator_faults_only;
    }

    /// The residuals of a completed sample: 0 before t_settle.
    ///
    /// Always inlined into the step: out of line (the compiler's choice even with `#[inline]`),
    /// Table II's search in [`isolate`] costs two generic iterator calls per sample, 2.5 % of
    /// the 3-link's sample (`scripts/instruction-counts`).
    #[inline(always)]
    pub fn complete_sample(
        &mut self,
        clock: &Clock,
        actuator: &ActuatorStage<N>,
        gos: &GosStage<N>,
        thresholds: &ThresholdStage<N>,
    ) {
        if clock.settled() {
            self.r_tau = actuator_residuals(&actuator.dtau_hat, &thresholds.t_tau_eff);
            self.r_q = sensor_residuals(gos.rho_filter.output(), &thresholds.t_q_eff);
        } else {
            self.r_tau = [false; N];
            self.r_q = [false; N];
        }
        self.isolation = isolate(&self.r_tau, &self.r_q, self.actuator_faults_only);
    }
}

/// The latch of the isolated fault ([`crate::latch`]) with its durations in samples.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct LatchStage<const N: usize> {
    pub latcher: Latcher<N>,
    samples: LatchSamples,
}

/// The latch's durations in samples; an episode ends after the 95 % settling time of the
/// filter (12), the time it takes to forget its input.
fn latch_samples<const N: usize>(p: &FdParams<N>) -> LatchSamples {
    let l = &p.latch;
    LatchSamples {
        confirm: samples_in(l.t_confirm),
        window: samples_in(l.t_window),
        persist: samples_in(l.t_persist),
        replace: samples_in(l.t_replace),
        kink_memory: samples_in(l.t_kink_memory),
        quiet: p.paper.filter.settling_samples(QUIET_TOLERANCE),
        actuator_faults_only: l.actuator_faults_only,
    }
}

impl<const N: usize> LatchStage<N> {
    pub fn new(p: &FdParams<N>) -> Self {
        Self {
            latcher: Latcher::new(),
            samples: latch_samples(p),
        }
    }

    pub fn set(&mut self, p: &FdParams<N>) {
        self.samples = latch_samples(p);
    }

    /// The latch on a completed sample at time `t`.
    pub fn complete_sample(
        &mut self,
        t: f64,
        residuals: &ResidualStage<N>,
        evidence: &EvidenceStage<N>,
    ) -> Option<Change> {
        self.latcher.sample(
            t,
            &residuals.r_tau,
            &residuals.r_q,
            &evidence.q_jump,
            &evidence.q_kink(),
            &self.samples,
        )
    }
}
