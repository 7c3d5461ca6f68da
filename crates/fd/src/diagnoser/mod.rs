//! The whole FD block of Fig. 1: differentiator, actuator UIO (4), GOS bank (15), filters (12),
//! residuals (13), (19)-(21), isolation (Table II), identification (14), and a latch of the
//! isolated fault.
//!
//! Timing: [`Diagnoser::step`] advances the observers one internal step h with the inputs τ and
//! q̄ held over it. Every Ts / h steps (Ts = 1 ms, the paper's controller sample) a *sample*
//! completes: the means of B(q̄) z2 and of ρ^(i) over the sample's steps go through the filters
//! (reading 2, so the filter keeps its meaning whatever h is), then residuals, isolation
//! and the latch are updated (see [`super::latch`]).
//!
//! Per step: the model is evaluated N + 1 times (n̂ at q̄ for the UIO; f̂ at each GOS observer's
//! own estimate), and nothing allocates. What depends on q̄ alone (its configuration, B(q̄) and
//! its factorisation, shared with (14)) is computed once per sample (`AtQBar`): the UIO's
//! steps of the sample, the kink test of the next one and the GOS observers share it.
//!
//! The step is a fixed pipeline of stages (`diagnoser/stages.rs`), each built from its group of
//! [`FdParams`] and owning what it derives from it: sensor evidence at the sample's start →
//! the model at q̄ → the differentiator → the actuator estimator → the GOS → the thresholds'
//! bounds; at the sample's end → Δτ̂ and ρ̃ through (12) → the thresholds → residuals and
//! Table II → the latch.

#![forbid(unsafe_code)]

mod stages;

use robot::{Manipulator, Matrix, Vector};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::ObserverInputs;
use super::dynamics::AtQBar;
use super::gos::GosBank;
use super::isolation::Isolation;
use super::latch::{Change, Latch};
use super::momentum::MomentumObserver;
use super::params::{FdParamError, FdParams};
use super::uio::Uio;
use stages::{
    ActuatorStage, Clock, Estimator, EvidenceStage, GosStage, LatchStage, ResidualStage,
    ThresholdStage, VelocityStage,
};

/// A new detection or isolation, reported by [`Diagnoser::step`] for the FMU's `logFault`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event<const N: usize> {
    /// Residuals were raised after all had been 0 for the filter's settling time (the start
    /// of an episode), while no fault is latched.
    Detected {
        /// Sample time \[s\].
        t: f64,
        /// r_τ at that sample.
        r_tau: [bool; N],
        /// r_q at that sample.
        r_q: [bool; N],
    },
    /// A fault was isolated and latched, or a latched result was replaced (see
    /// [`Diagnoser::step`]).
    Isolated {
        /// Sample time of the latch \[s\].
        t: f64,
        /// The isolated fault.
        isolation: Isolation,
        /// Its code ([`Isolation::code`]).
        code: i32,
        /// Detection time of the episode \[s\].
        t_fault: f64,
        /// The fault estimate Δτ̂ (14) at that sample \[N m\].
        dtau_hat: Vector<N>,
    },
}

/// A change of q̄ by more than this within one internal step \[rad\] is no motion of an arm
/// (50 rad/s at h = 1 ms, 200 rad/s at 0.25 ms) and far above sensor noise: during the settling
/// time it is an importer that connected the inputs late (FMPy's SSP runner steps the FD once on
/// zeros), and the FD restarts from it ([`Diagnoser::step`]).
pub const RESTART_JUMP: f64 = 0.05;

/// The FD block for an N-joint manipulator with nominal model `R` (the f̂, B of (3), (14)).
///
/// All state is `Clone + Serialize + Deserialize`: a snapshot continues bit-identically.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Diagnoser<const N: usize, R: Manipulator<N>> {
    model: R,
    /// The model at q̄ of the last step: derived from q̄ alone, so not part of the state (a
    /// snapshot recomputes it, to the same bits).
    #[serde(skip)]
    at_q_bar: Option<AtQBar<N, R::Configuration>>,
    params: FdParams<N>,
    /// Start time \[s\].
    t0: f64,
    /// Time reached by the last step \[s\].
    t: f64,
    /// q̄ of the last step (the q̄ the observers were started from before the first).
    q_prev: Vector<N>,
    /// The stages of the step, in its order.
    clock: Clock,
    evidence: EvidenceStage<N>,
    velocity: VelocityStage<N>,
    actuator: ActuatorStage<N>,
    gos: GosStage<N>,
    thresholds: ThresholdStage<N>,
    residuals: ResidualStage<N>,
    latch: LatchStage<N>,
}

impl<const N: usize, R> Diagnoser<N, R>
where
    R: Manipulator<N> + Clone + Serialize + DeserializeOwned,
{
    /// A diagnoser started at time `t0` with the measured positions `q0` = q̄(t0): every
    /// observer at χ̂1 = q̄(0), χ̂2 = 0, the differentiator at z0 = q̄(0), z1 = 0, filters at
    /// rest, no fault.
    pub fn new(
        model: R,
        params: FdParams<N>,
        q0: &Vector<N>,
        t0: f64,
    ) -> Result<Self, FdParamError> {
        params.validate()?;
        Ok(Self::start(model, params, q0, t0))
    }

    /// [`Diagnoser::new`] with parameters already validated.
    fn start(model: R, params: FdParams<N>, q0: &Vector<N>, t0: f64) -> Self {
        Self {
            t0,
            t: t0,
            q_prev: *q0,
            clock: Clock::new(&params),
            evidence: EvidenceStage::new(&params.evidence, q0),
            velocity: VelocityStage::new(&params.paper, q0),
            actuator: ActuatorStage::new(&params, q0),
            gos: GosStage::new(&params.paper, q0),
            thresholds: ThresholdStage::new(&params),
            residuals: ResidualStage::new(&params.latch),
            latch: LatchStage::new(&params),
            model,
            at_q_bar: None,
            params,
        }
    }

    /// Start again from the measured positions `q0` at the current time: observers,
    /// differentiator, laws, filters, residuals, latch and the settling time, as
    /// [`Diagnoser::new`] does; parameters, the model, t0 and the time are kept.
    pub fn restart(&mut self, q0: &Vector<N>) {
        let t = self.t;
        *self = Self::start(self.model.clone(), self.params.clone(), q0, self.t0);
        self.t = t;
    }

    /// Change parameters while running. The structural ones, `law`, `actuator_observer`, `h`
    /// and `diff_order`, cannot change (the observer states belong to them): error named after
    /// the first that differs. Everything else takes effect at the next step; the state is kept.
    pub fn set_params(&mut self, params: FdParams<N>) -> Result<(), FdParamError> {
        params.validate()?;
        let old = &self.params;
        let structural = [
            (
                "law",
                params.paper.law != old.paper.law,
                f64::from(i32::from(params.paper.law)),
            ),
            (
                "actuator_observer",
                params.actuator.observer != old.actuator.observer,
                f64::from(i32::from(params.actuator.observer)),
            ),
            (
                "h",
                params.discretisation.h != old.discretisation.h,
                params.discretisation.h,
            ),
            (
                "diff_order",
                params.paper.diff_order != old.paper.diff_order,
                f64::from(i32::from(params.paper.diff_order)),
            ),
        ];
        if let Some(&(name, _, value)) = structural.iter().find(|(_, changed, _)| *changed) {
            return Err(FdParamError {
                name,
                index: None,
                value,
                requirement: "cannot change after the start",
            });
        }
        self.clock.set(&params.latch);
        self.evidence.set(&params.evidence);
        self.velocity.set(&params.paper);
        self.actuator.set(&params);
        self.gos.set(&params.paper);
        self.thresholds.set(&params);
        self.residuals.set(&params.latch);
        self.latch.set(&params);
        self.params = params;
        Ok(())
    }

    /// Advance one internal step h from time `t` with τ and q̄ held over it; `t + h` is the time
    /// reached. When the step completes a 1 ms sample, the filters, residuals, isolation and latch
    /// are updated; a new detection or isolation is returned for logging.
    ///
    /// Residuals stay 0 until t_settle after the start.
    ///
    /// **Latch** ([`super::latch`]): the first flag opens an isolation window of t_window; at
    /// its end the row of Table II with the most evidence is latched (the ambiguous
    /// r_τ = r_q = e_j reads as actuator j once r_τ_j has persisted for t_persist, as sensor j
    /// before); it holds until [`reset_diagnosis`](Self::reset_diagnosis), and only a row that
    /// refines it (sensor j → actuator j, actuator → several actuators, unknown → any row)
    /// replaces it, after t_replace of net evidence. Each change is reported as an
    /// [`Event::Isolated`] with the detection time t_fault of its window.
    ///
    /// **Start**: before t_settle has passed, a step whose q̄ differs by more than
    /// [`RESTART_JUMP`] from the one before (for the first step: from the q̄ the diagnoser was
    /// created with) starts the diagnoser again from it ([`restart`](Self::restart), with a new
    /// settling time). So the outputs do not depend on what an importer set at initialization
    /// (its initial outputs, zeros, nothing) or on one step on unconnected inputs: the
    /// residuals, held at 0 over t_settle, start from observers that only ever saw the arm's
    /// own measurements. A first q̄ within RESTART_JUMP of the created one is an ordinary start
    /// error, which the observers absorb (a container that hands the FD q̄(h) for its step from
    /// 0 stays the master's run one step ahead).
    ///
    /// The inputs must be finite (the FMU layer holds the last valid input otherwise).
    pub fn step(&mut self, t: f64, tau: &Vector<N>, q_meas: &Vector<N>) -> Option<Event<N>> {
        if !self.clock.settled() && (q_meas - self.q_prev).amax() > RESTART_JUMP {
            self.restart(q_meas);
        }
        self.q_prev = *q_meas;
        let sample_start = self.clock.sample_start();
        // 1. Sensor evidence, at the sample's start, with the model and v̂ of the last step.
        if sample_start {
            let at = self.at_q_bar.as_ref();
            let v_hat = &self.velocity.v_hat;
            self.evidence
                .sample_start(&self.model, at, q_meas, tau, v_hat);
        }
        // 2. The model at q̄ (new only when q̄ is).
        if self.at_q_bar.as_ref().is_none_or(|at| at.q != *q_meas) {
            self.at_q_bar = Some(AtQBar::new(&self.model, q_meas));
        }
        let Some(at) = &self.at_q_bar else {
            unreachable!("set above")
        };
        // 3. The differentiator: v̂, v̇̂.
        let h = self.clock.h;
        self.velocity.step(q_meas, h);
        let inputs = ObserverInputs {
            tau,
            q_bar: q_meas,
            v_hat: &self.velocity.v_hat,
            sample_start,
        };
        // 4. The actuator estimator; 5. the GOS; 6. the thresholds' bounds at this step.
        let b = self
            .actuator
            .step(&self.model, at, inputs, &self.evidence, &self.clock);
        self.gos.step(&self.model, at, inputs, h);
        self.thresholds
            .step(&self.model, q_meas, &b, &self.velocity, sample_start);
        self.t = t + h;
        if self.clock.step() {
            let chi2 = *self.qd_hat();
            self.evidence.sample_end(&chi2);
            self.complete_sample()
        } else {
            None
        }
    }

    /// The end of a sample: Δτ̂ and ρ̃ through (12), the thresholds, the residuals and
    /// Table II, the latch.
    fn complete_sample(&mut self) -> Option<Event<N>> {
        let m = self.clock.complete_sample();
        self.actuator.complete_sample(m);
        self.gos.complete_sample(m);
        self.thresholds.complete_sample(m);
        self.evidence.complete_sample(&self.clock);
        self.residuals
            .complete_sample(&self.clock, &self.actuator, &self.gos, &self.thresholds);
        let change = self
            .latch
            .complete_sample(self.t, &self.residuals, &self.evidence)?;
        Some(match change {
            Change::Detected => Event::Detected {
                t: self.t,
                r_tau: self.residuals.r_tau,
                r_q: self.residuals.r_q,
            },
            Change::Isolated(latch) => Event::Isolated {
                t: self.t,
                isolation: latch.isolation,
                code: latch.isolation.code(N),
                t_fault: latch.t_fault,
                dtau_hat: self.actuator.dtau_hat,
            },
        })
    }
}

impl<const N: usize, R: Manipulator<N>> Diagnoser<N, R> {
    /// Clear the latched fault (code 0, t_fault −1) and the pending confirmation; the observers,
    /// filters and residuals keep running. A fault still present is latched again after
    /// t_confirm.
    pub fn reset_diagnosis(&mut self) {
        self.latch.latcher.reset();
    }

    /// Δτ̂: (14), the filtered B(q̄) z2, or the momentum observer's r (filtered by (12) with
    /// [`MomentumParams::filter`](crate::MomentumParams::filter)) \[N m\].
    pub fn dtau_hat(&self) -> &Vector<N> {
        &self.actuator.dtau_hat
    }

    /// The thresholds of the last sample's r_τ: T_τ, plus the filtered model-error bound in
    /// threshold mode 2 \[N m\].
    pub fn t_tau_eff(&self) -> &Vector<N> {
        &self.thresholds.t_tau_eff
    }

    /// The thresholds of the last sample's r_q: T_q, plus the filtered reversal allowance
    /// ([`ThresholdParams::c_q_rev`](crate::ThresholdParams::c_q_rev)) \[rad/s²\].
    pub fn t_q_eff(&self) -> &Vector<N> {
        &self.thresholds.t_q_eff
    }

    /// The actuator residuals r_τ (13).
    pub fn r_tau(&self) -> &[bool; N] {
        &self.residuals.r_tau
    }

    /// The sensor residuals r_q (Table I).
    pub fn r_q(&self) -> &[bool; N] {
        &self.residuals.r_q
    }

    /// Whether q̄_j jumped by more than T_jump,j at the start of the last sample.
    pub fn q_jump(&self) -> &[bool; N] {
        &self.evidence.q_jump
    }

    /// Whether q̄_j kinked by more than T_kink,j M samples before the last one
    /// ([`super::kink`]).
    pub fn q_kink(&self) -> [bool; N] {
        self.evidence.q_kink()
    }

    /// The slope change ĉ_j of q̄_j where [`q_kink`](Self::q_kink) is raised \[rad per
    /// sample\], 0 elsewhere.
    pub fn kink_slope(&self) -> &[f64; N] {
        &self.evidence.kink_slope
    }

    /// The filtered GOS injections ρ̃: column i is observer i, row k its component k; entry
    /// (i, i) is the filtered local feedback (18).
    pub fn rho_filtered(&self) -> &Matrix<N> {
        self.gos.rho_filter.output()
    }

    /// The latched fault code ([`Isolation::code`]), 0 when none is latched.
    pub fn fault_code(&self) -> i32 {
        self.latch
            .latcher
            .latch()
            .map_or(0, |l| l.isolation.code(N))
    }

    /// Detection time of the latched fault \[s\], −1.0 when none is latched.
    pub fn t_fault(&self) -> f64 {
        self.latch.latcher.latch().map_or(-1.0, |l| l.t_fault)
    }

    /// The latched fault.
    pub fn latch(&self) -> Option<Latch> {
        self.latch.latcher.latch()
    }

    /// Table II on the last sample (not latched).
    pub fn isolation(&self) -> Isolation {
        self.residuals.isolation
    }

    /// The position estimate (q_hat): χ̂1 of the UIO; q̄ of the last step with the momentum
    /// observer, which estimates no position.
    pub fn q_hat(&self) -> &Vector<N> {
        match &self.actuator.estimator {
            Estimator::Uio(s) => s.uio.chi1(),
            Estimator::Momentum { .. } => &self.q_prev,
        }
    }

    /// The velocity estimate (qd_hat): χ̂2 of the UIO; the differentiator's v̂ of the last step
    /// with the momentum observer (its velocity source).
    pub fn qd_hat(&self) -> &Vector<N> {
        match &self.actuator.estimator {
            Estimator::Uio(s) => s.uio.chi2(),
            Estimator::Momentum { .. } => &self.velocity.v_hat,
        }
    }

    /// The raw (unfiltered) actuator estimate of the last step: B(q̄) z2 of the UIO, or the
    /// momentum observer's r.
    pub fn raw_dtau_hat(&self) -> &Vector<N> {
        &self.actuator.raw_dtau
    }

    /// Raw (unfiltered) ρ^(i) over the last step, column i = observer i.
    pub fn rho(&self) -> Matrix<N> {
        self.gos.bank.rho()
    }

    /// The differentiator's velocity estimate v̂ used in the last step.
    pub fn v_hat(&self) -> &Vector<N> {
        &self.velocity.v_hat
    }

    /// The differentiator's acceleration estimate v̇̂ of the last step (0 with the first-order
    /// differentiator).
    pub fn acceleration_hat(&self) -> &Vector<N> {
        self.velocity.differentiator.acceleration()
    }

    /// The actuator UIO, when it is the actuator observer.
    pub fn uio(&self) -> Option<&Uio<N>> {
        match &self.actuator.estimator {
            Estimator::Uio(s) => Some(&s.uio),
            Estimator::Momentum { .. } => None,
        }
    }

    /// The momentum observer, when it is the actuator observer.
    pub fn momentum(&self) -> Option<&MomentumObserver<N>> {
        match &self.actuator.estimator {
            Estimator::Uio(_) => None,
            Estimator::Momentum { observer, .. } => Some(observer),
        }
    }

    /// The GOS bank.
    pub fn gos(&self) -> &GosBank<N> {
        &self.gos.bank
    }

    /// Time reached by the last step \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// The parameters.
    pub fn params(&self) -> &FdParams<N> {
        &self.params
    }

    /// The nominal model.
    pub fn model(&self) -> &R {
        &self.model
    }
}

#[cfg(test)]
mod tests;
