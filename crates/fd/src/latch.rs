//! The latched fault: from the sample-by-sample Table II pattern to one isolated fault.
//!
//! Table II is a pure function of one sample of [r_τ, r_q] ([`super::isolation`]). In the coupled
//! runs that is not enough to name a fault: the filtered residuals cross their thresholds one
//! after the other, flicker near them, and one binary pattern, r_τ = e_j with r_q = e_j, fits
//! both "actuator j" and "sensor j". What the observers tell apart is the *time course*:
//!
//! - **Actuator j**: the GOS flags first (observers i ≠ j absorb (B⁻¹Δτ)_j with their sliding
//!   law; observer j runs component j on the model and is quiet: r_q = e_j), then r_τ_j rises
//!   and stays up for as long as the fault lasts, because the UIO (4) keeps injecting Δτ.
//! - **Sensor j**: the step of q̄_j makes every observer lose sliding for a few ms, so all
//!   residuals jump; the Table I signature of observer j being quiet holds for a few hundred ms,
//!   until the local feedback (18) has pulled observer j onto the faulty q̄_j. r_τ is at most a
//!   transient (the differentiator's spike) plus the model mismatch n(q) − n̂(q̄).
//!
//! Hence the rule, all durations in filter samples Ts ([`LatchSamples`]), as evidence plus
//! decision: each filter sample goes through a fixed pipeline ([`Latcher::sample`]), one file
//! per rule.
//!
//! 1. **Evidence** (`latch/evidence.rs`): the episode the sample belongs to (from a flag until
//!    every residual has been 0 for the filter's settling time), its jumps and kinks of q̄, and
//!    the row of Table II the sample is evidence for, if any: a jump or kink on joint j makes
//!    the episode's flags sensor j; without one, the sensor-j pattern is actuator j once the
//!    episode has outlasted t_persist, and the ambiguous (e_j, e_j) also once r_τ_j has.
//! 2. **Isolation window** (`latch/window.rs`): the first flag of an episode opens a window of
//!    t_window; a row is latched as soon as its evidence is unanimous or prevails, otherwise
//!    the row with the most evidence (at least t_confirm) at the window's end, or "unknown"
//!    (−1). t_fault is the window's first flag.
//! 3. **Replacement** (`latch/replace.rs`): within the episode that latched it, a latched row
//!    is replaced only by a row that refines it (sensor j → actuator j, actuator j → actuator
//!    k, unknown → any, actuator → several actuators) after t_replace of net evidence, and an
//!    actuator by sensor k at once when a kink decided late shows a sensor ramp.
//!
//! A replacement outranks a latch at a window's end, which outranks a detection
//! ([`Change::Detected`]) of the same sample.

#![forbid(unsafe_code)]

mod evidence;
#[cfg(test)]
mod fixtures;
#[cfg(test)]
mod regression;
mod replace;
mod window;

use serde::{Deserialize, Serialize};

use super::isolation::Isolation;
use evidence::Episode;
use replace::Refinement;
use window::IsolationWindow;

/// A latched (isolated and confirmed) fault.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latch {
    /// The isolated fault.
    pub isolation: Isolation,
    /// Detection time: the first flag of the window that isolated it \[s\].
    pub t_fault: f64,
    /// The sample at which this isolation was latched \[s\].
    pub t_isolated: f64,
}

/// The durations of the rule, in filter samples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct LatchSamples {
    /// Minimum evidence for a row (and flagged samples for "unknown").
    pub confirm: u64,
    /// Length of the isolation window.
    pub window: u64,
    /// r_τ_j raised for longer than this resolves (e_j, e_j) to actuator j.
    pub persist: u64,
    /// Net evidence a refining row needs to replace the latched one.
    pub replace: u64,
    /// A kink marks an episode whose first flag comes up to this many samples after it.
    pub kink_memory: u64,
    /// An episode ends after this many samples with every residual at 0.
    pub quiet: u64,
    /// The r_q are ignored; several r_τ are several actuator faults.
    pub actuator_faults_only: bool,
}

/// What changed at a sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Change {
    /// Residuals raised after all had been 0 for `quiet` samples, nothing latched.
    Detected,
    /// A fault was latched or replaced.
    Isolated(Latch),
}

/// The latch state machine of the module docs: the state of each rule, and the latched fault.
/// (Serialized as the fields of the three rules' states in this order, then the latch.)
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latcher<const N: usize> {
    /// Rule 1: the episode, its jumps and kinks of q̄, the runs of r_τ_j.
    episode: Episode<N>,
    /// Rule 2: the open isolation window and its evidence.
    window: IsolationWindow<N>,
    /// Rule 3: the row that would refine the latched one.
    refinement: Refinement,
    latch: Option<Latch>,
}

impl<const N: usize> Default for Latcher<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Latcher<N> {
    /// Nothing latched, no episode.
    pub fn new() -> Self {
        Self {
            episode: Episode::new(),
            window: IsolationWindow::new(),
            refinement: Refinement::new(),
            latch: None,
        }
    }

    /// The latched fault.
    pub fn latch(&self) -> Option<Latch> {
        self.latch
    }

    /// Forget the latch, the window and the episode (`reset_diagnosis`); the r_τ runs, which
    /// describe the residuals and not the latch, are kept.
    pub fn reset(&mut self) {
        self.episode.reset();
        self.window = IsolationWindow::new();
        self.refinement = Refinement::new();
        self.latch = None;
    }

    /// One filter sample at time `t` with the residuals [r_τ, r_q] and the jumps and kinks of
    /// q̄: the evidence of rule 1, then the window's decision (rule 2), then the replacement
    /// (rule 3), each seeing the latch the one before left. A kink decided late that replaces
    /// an actuator (rule 3) ends the sample; a replacement outranks a latch at a window's end,
    /// which outranks a detection.
    pub fn sample(
        &mut self,
        t: f64,
        r_tau: &[bool; N],
        r_q: &[bool; N],
        q_jump: &[bool; N],
        q_kink: &[bool; N],
        s: &LatchSamples,
    ) -> Option<Change> {
        let e = self.episode.observe(t, r_tau, r_q, q_jump, q_kink, s);
        if e.over {
            self.refinement.episode_over();
        }
        let detected = (e.opened && self.latch.is_none()).then_some(Change::Detected);
        if let Some((row, t_fault)) = self.refinement.late_kink(self.latch, &e) {
            return Some(self.set(row, t_fault, t));
        }
        let isolated = self
            .window
            .decide(&e, self.latch.map(|l| l.isolation), s)
            .map(|(row, t_fault)| self.set(row, t_fault, t));
        let replaced = self
            .refinement
            .replace(self.latch, e.row, s)
            .map(|(row, t_fault)| self.set(row, t_fault, t));
        replaced.or(isolated).or(detected)
    }

    fn set(&mut self, isolation: Isolation, t_fault: f64, t: f64) -> Change {
        let latch = Latch {
            isolation,
            t_fault,
            t_isolated: t,
        };
        self.latch = Some(latch);
        self.refinement.latched();
        Change::Isolated(latch)
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

    #[test]
    fn reset_forgets_the_latch_and_relatches_a_present_fault() {
        let mut l = Latcher::new();
        let s = samples();
        let mut t = 0;
        feed(&mut l, &s, &mut t, &[(0b010, 0, 400)]);
        assert_eq!(l.latch().unwrap().isolation, Isolation::Actuator(1));
        l.reset();
        assert_eq!(l.latch(), None);
        // Unanimous once the new episode is older than t_persist (100 samples here).
        let (codes, changes) = feed(&mut l, &s, &mut t, &[(0b010, 0, 100), (0b010, 0, 1)]);
        assert_eq!(codes, [0, 2]);
        assert_eq!(changes[0], Change::Detected);
        // r_τ2 had been on all along: the ambiguity rule still sees it persistent.
        assert!(l.episode.tau_on[1] > s.persist);
    }
}
