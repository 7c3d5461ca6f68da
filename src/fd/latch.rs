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
//! Hence the rule, all durations in filter samples Ts:
//!
//! 1. **Resolution of one sample.** In an episode in which q̄ jumped on exactly one joint j
//!    (within `t_window` before its first flag or during it; the FD's `q_jump`, a step of q̄_j
//!    over one sample beyond the UIO's predicted motion, which no actuator fault can cause),
//!    every flagged sample is evidence for sensor j, whatever its pattern: a sensor step's
//!    transient raises every residual, and the gravity error of the wrong q̄_j keeps r_τ up
//!    where the arm's configuration makes it large. Otherwise a pattern that fits one row
//!    gives evidence for it; the ambiguous (e_j, e_j) is evidence for actuator j once r_τ_j has
//!    been raised without interruption for longer than `t_persist` (longer than a sensor
//!    step's UIO transient), for sensor j before. In an episode without a jump, once the
//!    episode is older than `t_persist`, a pattern that fits sensor j (alone or with actuator
//!    j) is evidence for actuator j: a sensor step would have jumped, and an actuator fault
//!    whose Δτ̂_j stays below T_τ,j raises only the GOS pattern of sensor j, often flickering
//!    at the threshold, for as long as it acts (the UIO's injection shows in the GOS observers
//!    i ≠ j). The price is a sensor drift too slow to kink q̄ (no jump, no kink), which reads
//!    as actuator j. Any
//!    other pattern (no row, or actuator j with sensor k ≠ j) is no evidence. Jumps on several
//!    joints give no evidence (simultaneous sensor faults are no row of Table II); under
//!    `actuator_faults_only` jumps are ignored.
//!    A jump is itself a detection (it opens an episode like a residual) and, on one joint,
//!    `t_confirm` of evidence for sensor j at once: a sensor step too small to raise the GOS
//!    residuals for long is still isolated. A kink of q̄_j (the FD's `q_kink`, a slope change
//!    the torque does not explain, [`super::kink`]: a sensor ramp's start, which makes no jump)
//!    marks the episode like a jump. Kinks each within `kink_memory` of the one before are one
//!    run, which marks the joint that kinked first: a sensor ramp kinks its own joint first, and
//!    the model evaluated at the faulty q̄_j may then kink another one (a friction switch at the
//!    wrong velocity). The first kink of a run, on one joint and without a jump, is also what a
//!    jump is: a detection with `t_confirm` of evidence for sensor j. A light link's ramp may
//!    raise no residual for a second (the wrong q̄_3 changes little torque) and its first flags
//!    then come after `kink_memory`, as actuator j (measured with super-twisting on commissioned
//!    plants); its kink comes 30–36 ms after the onset. The price is that a kink of noise is an
//!    alarm: with T_kink from `commission` none came in 10 fault-free runs of 600 s at noise × 1
//!    and × 2, nor in 120 actuator-fault runs (docs/calibration.md).
//! 2. **Isolation window.** The first flag of an episode opens a window of `t_window`. Once a
//!    row has `t_confirm` of evidence in it and no other row has any, it is latched at once
//!    (if the episode is older than `t_persist` or has a jump or kink: before, sensor evidence
//!    may still be provisional). So is the row of the latest evidence once it has had
//!    `t_confirm` of it with no other row's in between, if all the other rows together have
//!    less than `t_confirm`: one GOS residual of another joint flashing for a sample as the
//!    fault's coupling reaches it would otherwise hold the fault's code to the window's end
//!    (measured on a Panda actuator-4 step: r_q6 for one sample, 7 ms before r_τ4 rose).
//!    With evidence more mixed than that, at the window's end the row with the most evidence
//!    in it is latched, if it has at least `t_confirm`; otherwise, if residuals were raised for
//!    `t_confirm` in it, "unknown" (−1) is latched. t_fault is the window's first flag.
//! 3. **Replacement.** A latched row is replaced only by a row that refines it, within the
//!    episode that latched it (until every residual has been 0 for the filter's settling time),
//!    when the net evidence (+1 for each sample resolved to the new row, −1 for each resolved to
//!    the latched one) exceeds `t_replace`: sensor j → actuator j (an actuator fault whose r_τ_j
//!    rose late), actuator j → actuator k (a single fault on k whose onset transient raised
//!    r_τ_j alone first, through the coupling of B: a unanimous latch then names j within
//!    t_confirm, while r_τ = e_k holds for as long as the fault lasts; measured with the
//!    super-twisting law on commissioned plants), unknown → any row (in any episode); actuator j or several actuators → several
//!    actuators containing them (under actuator_faults_only) needs only `t_confirm`, since there
//!    every raised r_τ_k is a fault on k and a unanimous latch of the first one must not hide
//!    the second for t_replace. A sensor fault's later
//!    patterns, once observer j has followed the faulty sensor or the arm has moved to where the
//!    gravity error of the wrong q̄_j exceeds T_τj, do not replace it. A kink is decided
//!    [`super::kink::WA`] samples after its centre, which lags the slope change by up to
//!    [`super::kink::CENTRE_LAG`] samples: one that marks its episode within WA + CENTRE_LAG
//!    samples of the first flag (so its slope change came first) replaces an actuator latched
//!    in the episode by sensor k at once, since no actuator fault kinks q̄.
//!
//! Measured on 94 coupled runs (the paper's six faults at four onset times, other magnitudes,
//! ramps, both laws; `src/defaults.rs`): the largest net evidence for actuator j after a
//! sensor-j fault was 431 samples, after an actuator fault it grows by 1 per sample.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

use super::isolation::{Isolation, fitting_rows};
use super::kink;
use robot::serde_array;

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

/// Evidence per row of Table II within a window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Evidence<const N: usize> {
    #[serde(with = "serde_array")]
    actuator: [u64; N],
    #[serde(with = "serde_array")]
    sensor: [u64; N],
    /// Several actuators: the mask with the majority so far and its net count.
    several: (u64, u64),
    /// The row of the latest evidence and how much it has had since another row last had any.
    latest: (Isolation, u64),
}

impl<const N: usize> Evidence<N> {
    fn new() -> Self {
        Self {
            actuator: [0; N],
            sensor: [0; N],
            several: (0, 0),
            latest: (Isolation::None, 0),
        }
    }

    fn add(&mut self, row: Isolation) {
        self.add_n(row, 1);
    }

    fn add_n(&mut self, row: Isolation, n: u64) {
        self.latest = match self.latest {
            (r, m) if r == row => (row, m + n),
            _ => (row, n),
        };
        match row {
            Isolation::Actuator(j) => self.actuator[j] += n,
            Isolation::Sensor(j) => self.sensor[j] += n,
            Isolation::SeveralActuators(m) => {
                self.several = match self.several {
                    (s, c) if s == m => (m, c + 1),
                    (_, 0) => (m, 1),
                    (s, c) => (s, c - 1),
                }
            }
            Isolation::None | Isolation::Unknown => {}
        }
    }

    /// Every row with its evidence: actuators, then sensors, in joint order, then several
    /// actuators.
    fn rows(&self) -> impl Iterator<Item = (Isolation, u64)> + '_ {
        (0..N)
            .map(|j| (Isolation::Actuator(j), self.actuator[j]))
            .chain((0..N).map(|j| (Isolation::Sensor(j), self.sensor[j])))
            .chain(std::iter::once((
                Isolation::SeveralActuators(self.several.0),
                self.several.1,
            )))
    }

    /// The one row with evidence, if no other row has any and it has at least `confirm`.
    /// Under `actuator_faults_only`, evidence for actuators that "several actuators" contains
    /// does not dissent from it: simultaneous faults raise their r_τ one after the other.
    fn unanimous(&self, confirm: u64, actuator_faults_only: bool) -> Option<Isolation> {
        let (mask, count) = self.several;
        let contained = |row: Isolation| match row {
            Isolation::Actuator(j) => actuator_faults_only && mask & (1 << j) != 0,
            _ => false,
        };
        let mut with_evidence = self
            .rows()
            .filter(|&(row, n)| n > 0 && !(count >= confirm && contained(row)));
        match (with_evidence.next(), with_evidence.next()) {
            (Some((row, n)), None) if n >= confirm => Some(row),
            _ => None,
        }
    }

    /// The row of the latest evidence, if it has had `confirm` of it since any other row had
    /// some and all the other rows together have less than `confirm`: a pattern flashing for
    /// a few samples before the fault's own (one GOS residual of another joint as the fault's
    /// coupling reaches it) is no dissent once the fault's row has held for t_confirm alone.
    /// Evidence that keeps alternating, or provisional evidence that a later row contradicts
    /// (t_persist), still waits for the window's end.
    fn prevailing(&self, confirm: u64) -> Option<Isolation> {
        let (row, run) = self.latest;
        let own = self.rows().find(|&(r, _)| r == row).map_or(0, |(_, n)| n);
        let others: u64 = self.rows().map(|(_, n)| n).sum::<u64>() - own;
        (run >= confirm && others < confirm).then_some(row)
    }

    /// The row with the most evidence and its count (ties: the first in [`Self::rows`]).
    fn best(&self) -> Option<(Isolation, u64)> {
        self.rows().fold(
            None,
            |best: Option<(Isolation, u64)>, (row, n)| match best {
                Some((_, b)) if b >= n => best,
                _ if n > 0 => Some((row, n)),
                _ => best,
            },
        )
    }
}

/// An open isolation window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Window<const N: usize> {
    /// First flag \[s\].
    start: f64,
    samples: u64,
    flagged: u64,
    evidence: Evidence<N>,
}

/// The latch state machine of the module docs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latcher<const N: usize> {
    /// Consecutive samples with r_τ_j raised.
    #[serde(with = "serde_array")]
    tau_on: [u64; N],
    /// Samples since the current episode's first flag.
    episode_age: u64,
    /// Samples since q̄_j last jumped (u64::MAX: never).
    #[serde(with = "serde_array")]
    jump_age: [u64; N],
    /// Samples since q̄ last kinked on any joint (u64::MAX: never).
    kink_age: u64,
    /// The joint whose kink started the current run of kinks (each within `kink_memory` of the
    /// one before): a sensor ramp kinks its own joint first; the model then evaluated at the
    /// faulty q̄_j can kink others (a friction switch at the wrong velocity).
    kink_joint: usize,
    /// Joints (bit j) whose q̄ jumped in the current episode or within a window before it.
    episode_jumps: u32,
    /// First flag of the current episode.
    episode_start: Option<f64>,
    /// Consecutive samples with every residual at 0.
    clear: u64,
    window: Option<Window<N>>,
    /// A row that would refine the latched one, and its net evidence.
    candidate: Option<(Isolation, u64)>,
    /// The episode that latched the fault has not ended: it may still be refined.
    refinable: bool,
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
            tau_on: [0; N],
            episode_age: 0,
            jump_age: [u64::MAX; N],
            kink_age: u64::MAX,
            kink_joint: 0,
            episode_jumps: 0,
            episode_start: None,
            clear: 0,
            window: None,
            candidate: None,
            refinable: false,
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
        *self = Self {
            tau_on: self.tau_on,
            ..Self::new()
        };
    }

    /// Rule 1: the row this sample is evidence for.
    fn resolve(&self, r_tau: &[bool; N], r_q: &[bool; N], s: &LatchSamples) -> Option<Isolation> {
        if self.episode_jumps != 0 && !s.actuator_faults_only {
            let flagged = r_tau.iter().chain(r_q).any(|&r| r);
            let single = self.episode_jumps.is_power_of_two();
            return (flagged && single)
                .then(|| Isolation::Sensor(self.episode_jumps.trailing_zeros() as usize));
        }
        // No jump in this episode (checked above): past t_persist the sensor-j pattern is
        // actuator j.
        let past_persist = self.episode_age > s.persist;
        match fitting_rows(r_tau, r_q, s.actuator_faults_only) {
            [Some(Isolation::None), _] | [None, _] => None,
            [Some(Isolation::Sensor(j)), None] if past_persist => Some(Isolation::Actuator(j)),
            [Some(row), None] => Some(row),
            [Some(Isolation::Actuator(j)), Some(Isolation::Sensor(k))] if j == k => {
                Some(if self.tau_on[j] > s.persist || past_persist {
                    Isolation::Actuator(j)
                } else {
                    Isolation::Sensor(j)
                })
            }
            _ => None,
        }
    }

    /// Rule 3: may `new` replace the latched `old`?
    fn refines(old: Isolation, new: Isolation) -> bool {
        match (old, new) {
            (_, Isolation::None | Isolation::Unknown) => false,
            (Isolation::Unknown, _) => true,
            (Isolation::Sensor(j), Isolation::Actuator(k)) => j == k,
            // A single fault: an actuator k ≠ j with t_replace of net evidence is the better
            // explanation, the latch of j a coupling transient at the onset.
            (Isolation::Actuator(j), Isolation::Actuator(k)) => j != k,
            (Isolation::Actuator(j), Isolation::SeveralActuators(m)) => m & (1 << j) != 0,
            (Isolation::SeveralActuators(m), Isolation::SeveralActuators(n)) => {
                n != m && n & m == m
            }
            _ => false,
        }
    }

    /// One filter sample at time `t` with the residuals [r_τ, r_q]: the episode, then rules 1,
    /// 2 and 3 of the module docs in that order; a replacement (rule 3) outranks a latch at a
    /// window's end (rule 2), which outranks a detection.
    pub fn sample(
        &mut self,
        t: f64,
        r_tau: &[bool; N],
        r_q: &[bool; N],
        q_jump: &[bool; N],
        q_kink: &[bool; N],
        s: &LatchSamples,
    ) -> Option<Change> {
        let mask = |m: &[bool; N]| {
            if s.actuator_faults_only {
                0
            } else {
                (0..N).filter(|&j| m[j]).fold(0u32, |a, j| a | 1 << j)
            }
        };
        let jumps = mask(q_jump);
        let kinks = mask(q_kink);
        // The kink that starts a run (rule 1), on one joint and without a jump: like a jump, it
        // opens an episode and weighs t_confirm for its sensor. The later kinks of its run only
        // mark it.
        let kink_row = (jumps == 0 && kinks.is_power_of_two() && self.kink_age > s.kink_memory)
            .then(|| Isolation::Sensor(kinks.trailing_zeros() as usize));
        let (flagged, detected) =
            self.track_episode(t, r_tau, r_q, jumps != 0 || kink_row.is_some(), s);
        let marked = self.episode_jumps;
        self.track_jumps(jumps, kinks, s);
        if kinks != 0
            && jumps == 0
            && let Some(change) = self.late_kink_rule(t, marked)
        {
            return Some(change);
        }
        let row = self.resolve(r_tau, r_q, s);
        // A jump on one joint weighs t_confirm in the window (rule 1), as does a run's first kink.
        let jump_row = jumps
            .is_power_of_two()
            .then(|| Isolation::Sensor(jumps.trailing_zeros() as usize))
            .or(kink_row);
        let isolated = self.window_rule(t, flagged, row, jump_row, s);
        let replaced = self.replacement_rule(t, row, s);
        replaced.or(isolated).or(detected)
    }

    /// The runs of r_τ_j (for rule 1) and the episode: it starts at a flag and ends after more
    /// than `quiet` samples with every residual at 0. Returns whether a residual is raised, and
    /// [`Change::Detected`] at an episode's first flag while nothing is latched.
    fn track_episode(
        &mut self,
        t: f64,
        r_tau: &[bool; N],
        r_q: &[bool; N],
        jumped: bool,
        s: &LatchSamples,
    ) -> (bool, Option<Change>) {
        for (on, &r) in self.tau_on.iter_mut().zip(r_tau) {
            *on = if r { *on + 1 } else { 0 };
        }
        let flagged = jumped || r_tau.iter().chain(r_q).any(|&r| r);
        let mut detected = None;
        if flagged {
            self.clear = 0;
            if self.episode_start.is_none() {
                self.episode_start = Some(t);
                self.episode_age = 0;
                if self.latch.is_none() {
                    detected = Some(Change::Detected);
                }
            }
        } else {
            // Residuals that drop and rise again within the filter's settling time belong to
            // one episode: a fault's transient flickers across the thresholds.
            self.clear += 1;
            if self.clear > s.quiet {
                self.episode_start = None;
                self.refinable = false;
            }
        }
        if self.episode_start.is_some() {
            self.episode_age += 1;
        }
        (flagged, detected)
    }

    /// The jumps and kinks of q̄ that belong to the current episode (rule 1): those of this
    /// sample and of the `window` (jumps) or `kink_memory` (kinks) samples before the episode's
    /// first flag, while it lasts. A run of kinks marks the joint that kinked first in it.
    fn track_jumps(&mut self, jumps: u32, kinks: u32, s: &LatchSamples) {
        for (j, age) in self.jump_age.iter_mut().enumerate() {
            *age = if jumps & (1 << j) != 0 {
                0
            } else {
                age.saturating_add(1)
            };
        }
        if kinks != 0 {
            if self.kink_age > s.kink_memory {
                self.kink_joint = kinks.trailing_zeros() as usize;
            }
            self.kink_age = 0;
        } else {
            self.kink_age = self.kink_age.saturating_add(1);
        }
        if self.episode_start.is_none() {
            self.episode_jumps = 0;
        } else {
            for j in 0..N {
                if self.jump_age[j] <= s.window {
                    self.episode_jumps |= 1 << j;
                }
            }
            if self.kink_age <= s.kink_memory {
                self.episode_jumps |= 1 << self.kink_joint;
            }
        }
    }

    /// Rule 2: a flag opens the isolation window while nothing (or "unknown") is latched; at
    /// its end the row with the most evidence, at least `confirm`, is latched, or "unknown" if
    /// nothing is latched and residuals were raised for `confirm` samples.
    fn window_rule(
        &mut self,
        t: f64,
        flagged: bool,
        row: Option<Isolation>,
        jump_row: Option<Isolation>,
        s: &LatchSamples,
    ) -> Option<Change> {
        let latched = self.latch.map(|l| l.isolation);
        if flagged && self.window.is_none() && matches!(latched, None | Some(Isolation::Unknown)) {
            self.window = Some(Window {
                start: self.episode_start.unwrap_or(t),
                samples: 0,
                flagged: 0,
                evidence: Evidence::new(),
            });
        }
        let w = self.window.as_mut()?;
        w.samples += 1;
        w.flagged += u64::from(flagged);
        if let Some(r) = row {
            w.evidence.add(r);
        }
        if let Some(r) = jump_row {
            w.evidence.add_n(r, s.confirm);
        }
        // Unanimous evidence decides at once, unless it may still be provisional (the
        // sensor-j pattern of an episode younger than t_persist without a jump); mixed
        // evidence waits for the window's end.
        let settled = self.episode_jumps != 0 || self.episode_age > s.persist;
        let unanimous = w
            .evidence
            .unanimous(s.confirm, s.actuator_faults_only)
            .or_else(|| w.evidence.prevailing(s.confirm))
            .filter(|_| settled);
        if w.samples < s.window && unanimous.is_none() {
            return None;
        }
        let (start, flagged, best) = (w.start, w.flagged, w.evidence.best());
        self.window = None;
        let decided = match best {
            Some((r, n)) if n >= s.confirm => Some(r),
            _ if latched.is_none() && flagged >= s.confirm => Some(Isolation::Unknown),
            _ => None,
        };
        let r = decided.filter(|&r| Some(r) != latched)?;
        Some(self.set(r, start, t))
    }

    /// Rule 3 for a kink decided late: a kink of q̄_k is decided [`kink::WA`] samples after its
    /// centre, and the centre comes up to [`kink::CENTRE_LAG`] samples after the slope change,
    /// so an episode whose first flag came after the change may have latched an actuator (an
    /// ambiguous pattern read as actuator j before the kink was known). A kink that marks that
    /// episode, on k alone, within WA + CENTRE_LAG samples of its first flag (its slope change at
    /// or before it) replaces the actuator by sensor k at once: no actuator fault kinks q̄.
    /// Without the lag, a sensor-1 ramp of 8°/s whose r_q1 came 6 samples after its start was
    /// left as actuator 1 (held-out drawn plant 53, super-twisting).
    fn late_kink_rule(&mut self, t: f64, marked: u32) -> Option<Change> {
        let l = self.latch.filter(|_| self.refinable)?;
        let new = self.episode_jumps & !marked;
        let single = self.episode_jumps.is_power_of_two() && new == self.episode_jumps;
        let early = self.episode_age <= (kink::WA + kink::CENTRE_LAG) as u64;
        match l.isolation {
            Isolation::Actuator(_) if single && early => {
                let k = new.trailing_zeros() as usize;
                Some(self.set(Isolation::Sensor(k), l.t_fault, t))
            }
            _ => None,
        }
    }

    /// Rule 3: within the episode that latched it (or at any time for "unknown"), the latched
    /// row is replaced by a row that refines it once that row's net evidence exceeds `replace`.
    fn replacement_rule(
        &mut self,
        t: f64,
        row: Option<Isolation>,
        s: &LatchSamples,
    ) -> Option<Change> {
        let l = self
            .latch
            .filter(|l| self.refinable || l.isolation == Isolation::Unknown)?;
        let old = l.isolation;
        self.candidate = match (self.candidate, row) {
            (Some((c, n)), Some(r)) if r == c => Some((c, n + 1)),
            (Some((c, n)), Some(r)) if r == old || Self::refines(old, r) => {
                if n <= 1 {
                    (r != old).then_some((r, 1))
                } else {
                    Some((c, n - 1))
                }
            }
            (None, Some(r)) if Self::refines(old, r) => Some((r, 1)),
            (c, _) => c,
        };
        // Adding an actuator (actuator_faults_only) needs only `confirm`: under that setting
        // every raised r_τ_k is a fault on k, and an earlier unanimous latch of one actuator
        // must not hide a second one for t_replace.
        let needed = |c: Isolation| match c {
            Isolation::SeveralActuators(_) => s.confirm,
            _ => s.replace,
        };
        match self.candidate {
            Some((c, n)) if n > needed(c) => Some(self.set(c, l.t_fault, t)),
            _ => None,
        }
    }

    fn set(&mut self, isolation: Isolation, t_fault: f64, t: f64) -> Change {
        let latch = Latch {
            isolation,
            t_fault,
            t_isolated: t,
        };
        self.latch = Some(latch);
        self.candidate = None;
        self.refinable = true;
        Change::Isolated(latch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fd::test_models::{N, bits};

    fn samples() -> LatchSamples {
        LatchSamples {
            confirm: 10,
            window: 300,
            persist: 100,
            replace: 700,
            kink_memory: 1000,
            quiet: 470,
            actuator_faults_only: false,
        }
    }

    /// Feed (r_τ mask, r_q mask, samples) segments; the code after each segment and the
    /// changes. No q̄ jump.
    fn feed(
        l: &mut Latcher<N>,
        s: &LatchSamples,
        t: &mut u64,
        segments: &[(u8, u8, u64)],
    ) -> (Vec<i32>, Vec<Change>) {
        let with_jumps: Vec<_> = segments.iter().map(|&(rt, rq, n)| (rt, rq, 0, n)).collect();
        feed_jumps(l, s, t, &with_jumps)
    }

    /// As [`feed`], with (r_τ mask, r_q mask, q̄ jump mask of the segment's first sample,
    /// samples).
    fn feed_jumps(
        l: &mut Latcher<N>,
        s: &LatchSamples,
        t: &mut u64,
        segments: &[(u8, u8, u8, u64)],
    ) -> (Vec<i32>, Vec<Change>) {
        let mut codes = Vec::new();
        let mut changes = Vec::new();
        for &(rt, rq, jump, n) in segments {
            for k in 0..n {
                *t += 1;
                let jumps = bits(if k == 0 { jump } else { 0 });
                changes.extend(l.sample(
                    *t as f64 * 1e-3,
                    &bits(rt),
                    &bits(rq),
                    &jumps,
                    &[false; N],
                    s,
                ));
            }
            codes.push(l.latch().map_or(0, |l| l.isolation.code(N)));
        }
        (codes, changes)
    }

    fn run(segments: &[(u8, u8, u64)]) -> (Vec<i32>, Vec<Change>) {
        feed(&mut Latcher::new(), &samples(), &mut 0, segments)
    }

    fn run_jumps(segments: &[(u8, u8, u8, u64)]) -> (Vec<i32>, Vec<Change>) {
        feed_jumps(&mut Latcher::new(), &samples(), &mut 0, segments)
    }

    #[test]
    fn an_actuator_fault_seen_first_by_the_gos() {
        // Actuator 2 as the coupled runs show it: r_q = e2 for 140 ms (observer 2 quiet), then
        // r_τ2 rises: (e2, e2) for 400 ms, then r_τ2 alone. No q̄ jump: the sensor-2 pattern
        // counts for sensor 2 for t_persist, then for actuator 2 (100 against 200 samples of
        // the window): actuator 2 at the window's end, not sensor 2 first.
        let (codes, changes) = run(&[
            (0, 0, 9),
            (0, 0b010, 140),
            (0b010, 0b010, 159),
            (0b010, 0b010, 241),
            (0b010, 0, 420),
            (0b010, 0, 100),
        ]);
        assert_eq!(codes, [0, 0, 0, 2, 2, 2]);
        let latches: Vec<_> = changes
            .iter()
            .filter_map(|c| match c {
                Change::Isolated(l) => Some(*l),
                Change::Detected => None,
            })
            .collect();
        assert_eq!(changes[0], Change::Detected);
        assert_eq!(latches.len(), 1);
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        assert!(close(latches[0].t_fault, 0.010) && close(latches[0].t_isolated, 0.309));
    }

    #[test]
    fn a_stray_sample_before_the_faults_own_pattern_does_not_hold_it_to_the_windows_end() {
        // As on a Panda actuator-4 step: one GOS residual of another joint flashes for one
        // sample (the sensor-2 pattern, actuator 2 without a jump at t_persist = 0), then
        // r_τ1 alone: actuator 1 once it has held for t_confirm, not at the window's end.
        let s = LatchSamples {
            persist: 0,
            ..samples()
        };
        let (codes, changes) = feed(
            &mut Latcher::new(),
            &s,
            &mut 0,
            &[
                (0, 0b010, 1),
                (0, 0, 6),
                (0b001, 0, 9),
                (0b001, 0, 1),
                (0b001, 0, 400),
            ],
        );
        assert_eq!(codes, [0, 0, 0, 1, 1]);
        assert!(matches!(changes.last(), Some(Change::Isolated(l))
            if (l.t_fault - 0.001).abs() < 1e-12 && (l.t_isolated - 0.017).abs() < 1e-12));
        // Dissent of t_confirm still waits for the window's end: actuators 1 and 2 alternate
        // (10 samples each), then r_τ1 alone holds, but against t_confirm of actuator 2.
        let (codes, _) = feed(
            &mut Latcher::new(),
            &s,
            &mut 0,
            &[
                (0b001, 0, 2),
                (0b010, 0, 1),
                (0b001, 0, 2),
                (0b010, 0, 1),
                (0b001, 0, 2),
                (0b010, 0, 1),
                (0b001, 0, 2),
                (0b010, 0, 1),
                (0b001, 0, 2),
                (0b010, 0, 1),
                (0b010, 0, 5),
                (0b001, 0, 270),
                (0b001, 0, 20),
            ],
        );
        assert_eq!(
            codes[11], 0,
            "actuator 1 and 2 each with t_confirm: the window's end decides"
        );
        assert_eq!(codes[12], 1);
    }

    #[test]
    fn an_actuator_fault_below_its_threshold_is_no_sensor_fault() {
        // Only the GOS pattern of sensor 2, for as long as the fault acts (Δτ̂_2 < T_τ,2).
        let (codes, _) = run(&[(0, 0b010, 300), (0, 0b010, 1000)]);
        assert_eq!(codes, [2, 2]);
        // The same pattern after a jump of q̄_2 is a sensor-2 step.
        let (codes, _) = run_jumps(&[(0, 0b010, 0b010, 300), (0, 0b010, 0, 1000)]);
        assert_eq!(codes, [5, 5]);
    }

    #[test]
    fn an_actuator_fault_whose_torque_residual_rises_first() {
        let (codes, _) = run(&[(0b100, 0, 30), (0b100, 0b100, 400)]);
        assert_eq!(codes, [0, 3]);
    }

    #[test]
    fn a_sensor_fault_keeps_its_row_whatever_follows() {
        // Sensor 1 (q̄_1 jumps at the onset): the onset transient fits nothing useful ((e3, e3)
        // for 30 ms), then the Table I signature of sensor 1 for 150 ms among no-row patterns;
        // later, once observer 1 has followed the faulty q̄_1, "sensor 2" for a second and the
        // ambiguous (e1, e1) with r_τ1 persistent for 300 ms: the episode's jump makes all of it
        // evidence for sensor 1, latched unanimous after t_confirm.
        let (codes, _) = run_jumps(&[
            (0b100, 0b100, 0b001, 30),
            (0b111, 0, 0, 50),
            (0b111, 0b001, 0, 150),
            (0, 0, 0, 70),
            (0, 0b010, 0, 1000),
            (0b001, 0b001, 0, 400),
            (0, 0, 0, 500),
        ]);
        assert_eq!(codes, [4, 4, 4, 4, 4, 4, 4]);
    }

    #[test]
    fn a_short_sensor_transient_is_enough() {
        // Sensor 3 on the light link 3: 20 samples of (e3, e3), then nothing; r_τ3 never
        // persists, so the transient is sensor 3.
        let (codes, changes) = run(&[(0, 0, 5), (0b100, 0b100, 20), (0, 0, 400)]);
        assert_eq!(codes, [0, 0, 6]);
        assert!(
            matches!(changes.last(), Some(Change::Isolated(l)) if (l.t_fault - 0.006).abs() < 1e-12)
        );
    }

    #[test]
    fn no_row_is_unknown_and_a_later_row_replaces_it() {
        // Two r_τ without actuator_faults_only fit no row: unknown at the window's end; then
        // r_τ1 alone opens a window whose unanimous evidence latches actuator 1.
        let (codes, _) = run(&[(0b011, 0, 300), (0b001, 0, 9), (0b001, 0, 1)]);
        assert_eq!(codes, [-1, -1, 1]);
        // Actuator 1 and sensor 2 at once: no evidence either.
        let (codes, _) = run(&[(0b001, 0b010, 300)]);
        assert_eq!(codes, [-1]);
    }

    #[test]
    fn a_blip_latches_nothing() {
        let mut l = Latcher::new();
        let s = samples();
        let mut t = 0;
        let (codes, changes) = feed(&mut l, &s, &mut t, &[(0b001, 0, 5), (0, 0, 400)]);
        assert_eq!(codes, [0, 0]);
        assert_eq!(changes, [Change::Detected]);
        // Within the same episode (fewer than `quiet` clear samples): no second detection.
        let (_, changes) = feed(&mut l, &s, &mut t, &[(0b001, 0, 5), (0, 0, 471)]);
        assert!(changes.is_empty());
        // After the episode has ended: detected again.
        let (_, changes) = feed(&mut l, &s, &mut t, &[(0b001, 0, 5)]);
        assert_eq!(changes, [Change::Detected]);
    }

    #[test]
    fn several_actuators_under_actuator_faults_only() {
        let s = LatchSamples {
            actuator_faults_only: true,
            ..samples()
        };
        // Simultaneous: r_τ3 first (the light link), then r_τ1: the mask outvotes.
        let (codes, _) = feed(
            &mut Latcher::new(),
            &s,
            &mut 0,
            &[(0b100, 0b100, 100), (0b101, 0b011, 900)],
        );
        assert_eq!(codes, [0, 7]);
        // One after the other: actuator 3, then both for longer than t_confirm (adding an
        // actuator needs no t_replace).
        let mut l = Latcher::new();
        let (codes, _) = feed(
            &mut l,
            &s,
            &mut 0,
            &[(0b100, 0, 1000), (0b101, 0, 10), (0b101, 0, 1)],
        );
        assert_eq!(codes, [3, 3, 7]);
        assert_eq!(
            l.latch().unwrap().isolation,
            Isolation::SeveralActuators(0b101)
        );
        // A single actuator never replaces "several".
        let (codes, _) = feed(&mut l, &s, &mut 1700, &[(0b001, 0, 2000)]);
        assert_eq!(codes, [7]);
        // Simultaneous, as a commissioned FD sees −40 and −8 N·m on joints 1 and 3: an r_q
        // flicker opens the window, r_τ3 rises 3 samples later, r_τ1 9 samples after that.
        // Actuator 3 alone is contained in the mask: no dissent, so 7 after t_confirm of the
        // mask, not at the window's end (t_persist = 0 as in the FMU's defaults: unanimous
        // evidence is settled at once).
        let s = LatchSamples { persist: 0, ..s };
        let mut l = Latcher::new();
        let (codes, changes) = feed(
            &mut l,
            &s,
            &mut 0,
            &[(0, 0b100, 3), (0b100, 0, 9), (0b101, 0, 10)],
        );
        assert_eq!(codes, [0, 0, 7]);
        assert!(
            matches!(changes.last(), Some(Change::Isolated(l)) if (l.t_fault - 0.001).abs() < 1e-12 && (l.t_isolated - 0.022).abs() < 1e-12),
            "{changes:?}"
        );
        // Without actuator_faults_only the same r_τ patterns fit no row but actuator 3.
        let (codes, _) = run(&[(0, 0b100, 3), (0b100, 0, 9), (0b101, 0, 10)]);
        assert_eq!(codes, [0, 0, 0]);
    }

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
        assert!(l.tau_on[1] > s.persist);
    }

    #[test]
    fn a_coupling_transient_latched_first_is_replaced_by_the_faulty_actuator() {
        // Actuator 2 at a quarter of the paper's size with super-twisting on a commissioned
        // plant, as measured: at the onset the coupling of B raises r_τ1 alone for 50 ms
        // (unanimous: actuator 1 at once), then r_τ = e2 for as long as the fault lasts, with
        // the GOS pattern of sensor 2 on and off (ambiguous (e2, e2): actuator 2 past
        // t_persist, 0 as in the FD's defaults).
        let s = LatchSamples {
            persist: 0,
            ..samples()
        };
        let segments = [(0b001, 0, 50), (0b010, 0b010, 300), (0b010, 0, 500)];
        let (codes, changes) = feed(&mut Latcher::new(), &s, &mut 0, &segments);
        assert_eq!(codes, [1, 1, 2]);
        let isolated: Vec<_> = changes
            .iter()
            .filter_map(|c| match c {
                Change::Isolated(l) => Some((l.isolation, l.t_fault, l.t_isolated)),
                _ => None,
            })
            .collect();
        // Replaced once its net evidence exceeds t_replace = 700 samples: at the 701st sample
        // of actuator 2 after the 50 of actuator 1 (t in s, 1 ms samples), t_fault kept from
        // the first flag.
        assert_eq!(isolated.len(), 2);
        assert_eq!(isolated[1].0, Isolation::Actuator(1));
        assert_eq!(isolated[1].1, isolated[0].1);
        assert!((isolated[1].2 - 0.751).abs() < 1e-9, "{}", isolated[1].2);
        // A real actuator-1 fault with r_τ2 raised alone now and then keeps its latch.
        let segments = [
            (0b001, 0, 50),
            (0b010, 0, 300),
            (0b001, 0, 300),
            (0b010, 0, 300),
            (0b011, 0, 1000),
        ];
        let (codes, _) = feed(&mut Latcher::new(), &s, &mut 0, &segments);
        assert_eq!(codes, [1, 1, 1, 1, 1]);
    }

    #[test]
    fn a_later_episode_does_not_refine() {
        // Sensor 2 latched on its jump; the residuals clear for longer than the filter's
        // settling time; later the arm moves to where the gravity error of the wrong q̄_2
        // raises r_τ2 for good: a new episode, which cannot refine the latch.
        let (codes, _) = run_jumps(&[
            (0, 0b010, 0b010, 300),
            (0, 0, 0, 471),
            (0b010, 0b010, 0, 2000),
        ]);
        assert_eq!(codes, [5, 5, 5]);
        // Without the pause the episode is the jump's: its evidence is all for sensor 2.
        let (codes, _) = run_jumps(&[
            (0, 0b010, 0b010, 300),
            (0, 0, 0, 470),
            (0b010, 0b010, 0, 2000),
        ]);
        assert_eq!(codes, [5, 5, 5]);
        // The ambiguous pattern of a sensor-2 latch without a jump does refine it.
        let (codes, _) = run(&[
            (0b100, 0b100, 5),
            (0, 0b010, 90),
            (0, 0, 205),
            (0b010, 0b010, 2000),
        ]);
        assert_eq!(codes, [0, 0, 5, 2]);
    }

    #[test]
    fn a_jump_alone_isolates_a_small_sensor_step() {
        // A step of q̄_1 too small to raise any residual: the jump opens the episode and
        // weighs t_confirm, unanimous: sensor 1 at the jump itself (the isolation outranks the
        // detection of the same sample).
        let (codes, changes) = run_jumps(&[(0, 0, 0, 10), (0, 0, 0b001, 400)]);
        assert_eq!(codes, [0, 4]);
        assert_eq!(changes.len(), 1);
        assert!(matches!(changes[0], Change::Isolated(l)
            if (l.t_fault - 0.011).abs() < 1e-12 && (l.t_isolated - 0.011).abs() < 1e-12));
    }

    #[test]
    fn a_kink_opens_an_episode_and_weighs_like_a_jump() {
        let s = samples();
        let kink_at = |l: &mut Latcher<N>, t: &mut u64, kink: u8, rt: u8, rq: u8, n: u64| {
            let mut changes = Vec::new();
            for k in 0..n {
                *t += 1;
                let kinks = bits(if k == 0 { kink } else { 0 });
                changes.extend(l.sample(
                    *t as f64 * 1e-3,
                    &bits(rt),
                    &bits(rq),
                    &[false; N],
                    &kinks,
                    &s,
                ));
            }
            changes
        };
        // A sensor-1 ramp: the slope kinks, then the GOS pattern of sensor 1 with r_τ1 (which
        // reads as actuator 1 without a jump or kink) for 400 samples: sensor 1.
        let (mut l, mut t) = (Latcher::new(), 0);
        kink_at(&mut l, &mut t, 0, 0, 0, 10);
        kink_at(&mut l, &mut t, 0b001, 0b001, 0b001, 400);
        assert_eq!(l.latch().unwrap().isolation, Isolation::Sensor(0));
        // The same pattern without the kink is actuator 1.
        let (mut l, mut t) = (Latcher::new(), 0);
        kink_at(&mut l, &mut t, 0, 0b001, 0b001, 410);
        assert_eq!(l.latch().unwrap().isolation, Isolation::Actuator(0));
        // A kink with no residual raised (a light link's ramp): detected and latched as its
        // sensor at once, t_fault the kink's decision.
        let (mut l, mut t) = (Latcher::new(), 0);
        let changes = kink_at(&mut l, &mut t, 0b010, 0, 0, 400);
        assert!(matches!(changes[..], [Change::Isolated(l)]
            if l.isolation == Isolation::Sensor(1) && (l.t_fault - 0.001).abs() < 1e-12
                && (l.t_isolated - 0.001).abs() < 1e-12));
        // Residuals that rise later keep it: sensor 2.
        kink_at(&mut l, &mut t, 0, 0b010, 0b010, 400);
        assert_eq!(l.latch().unwrap().isolation, Isolation::Sensor(1));
        // Kinks on two joints at once are no row and open nothing; nor does a run's later
        // kink.
        let (mut l, mut t) = (Latcher::new(), 0);
        assert!(kink_at(&mut l, &mut t, 0b011, 0, 0, 10).is_empty());
        assert!(kink_at(&mut l, &mut t, 0b001, 0, 0, 10).is_empty() && l.latch().is_none());
        // Under actuator_faults_only kinks are ignored, as jumps are.
        let s_only = LatchSamples {
            actuator_faults_only: true,
            ..samples()
        };
        let mut l = Latcher::<N>::new();
        assert!(
            l.sample(
                0.001,
                &bits(0),
                &bits(0),
                &[false; N],
                &bits(0b001),
                &s_only
            )
            .is_none()
        );
        assert!(l.latch().is_none());
    }

    #[test]
    fn a_kink_decided_after_an_actuator_latch_replaces_it_by_the_sensor() {
        // t_persist = 0 (the default): an ambiguous (e1, e1) without a jump or kink is
        // actuator 1 after t_confirm.
        let s = LatchSamples {
            persist: 0,
            ..samples()
        };
        let run = |kink_after: u64| {
            let mut l = Latcher::<N>::new();
            let mut codes = Vec::new();
            for k in 0..60u64 {
                let kink = bits(if k == kink_after { 0b001 } else { 0 });
                let t = (k + 1) as f64 * 1e-3;
                l.sample(t, &bits(0b001), &bits(0b001), &[false; N], &kink, &s);
                codes.push(l.latch().map_or(0, |l| l.isolation.code(N)));
            }
            (codes, l.latch().unwrap())
        };
        // A sensor-1 ramp whose transient raises (e1, e1) before its kink is decided: the kink
        // 15 samples into the episode (its centre before the first flag) makes it sensor 1,
        // t_fault kept.
        let (codes, latch) = run(15);
        assert_eq!(codes[12], 1);
        assert_eq!(latch.isolation, Isolation::Sensor(0));
        assert!((latch.t_fault - 0.001).abs() < 1e-12 && (latch.t_isolated - 0.016).abs() < 1e-12);
        // Decided up to kink::WA + kink::CENTRE_LAG samples into the episode (run(k): the
        // episode's (k + 1)-th sample), the slope change may have come before the first flag
        // (the centre lags it): sensor 1. Later, the actuator stays.
        let lag = (kink::WA + kink::CENTRE_LAG) as u64;
        assert_eq!(run(lag - 1).1.isolation, Isolation::Sensor(0));
        assert_eq!(run(lag).1.isolation, Isolation::Actuator(0));
    }

    #[test]
    fn a_run_of_kinks_marks_the_joint_that_kinked_first() {
        let s = samples();
        let step = |l: &mut Latcher<N>, t: &mut u64, kink: u8, rt: u8, rq: u8| {
            *t += 1;
            l.sample(
                *t as f64 * 1e-3,
                &bits(rt),
                &bits(rq),
                &[false; N],
                &bits(kink),
                &s,
            )
        };
        // A light link's sensor-3 ramp: its start kinks q̄_3; 200 ms later the model at the
        // faulty q̄_3 kinks q̄_2 as well; the residuals rise at the ramp's end, 1 s after its
        // start, with its end's kink: sensor 3, not "two joints, no evidence".
        let (mut l, mut t) = (Latcher::new(), 0);
        for k in 0..1400u64 {
            let kink = match k {
                0 => 0b100,
                200 => 0b110,
                1000 => 0b100,
                _ => 0,
            };
            let r = if k >= 1003 { 0b100 } else { 0 };
            step(&mut l, &mut t, kink, r, 0);
        }
        assert_eq!(l.latch().unwrap().isolation, Isolation::Sensor(2));
    }

    #[test]
    fn jumps_on_two_joints_are_no_row() {
        let (codes, _) = run_jumps(&[(0, 0b011, 0b011, 300)]);
        assert_eq!(codes, [-1]);
    }

    #[test]
    fn jumps_are_ignored_under_actuator_faults_only() {
        let s = LatchSamples {
            actuator_faults_only: true,
            ..samples()
        };
        let (codes, changes) = feed_jumps(&mut Latcher::new(), &s, &mut 0, &[(0, 0, 0b001, 400)]);
        assert_eq!(codes, [0]);
        assert!(changes.is_empty());
        let (codes, _) = feed_jumps(&mut Latcher::new(), &s, &mut 0, &[(0b001, 0, 0b001, 400)]);
        assert_eq!(codes, [1]);
    }

    #[test]
    fn refinement_table() {
        use Isolation::*;
        assert!(Latcher::<N>::refines(Sensor(1), Actuator(1)));
        assert!(!Latcher::<N>::refines(Sensor(1), Actuator(2)));
        assert!(!Latcher::<N>::refines(Sensor(1), Sensor(2)));
        assert!(!Latcher::<N>::refines(Actuator(1), Sensor(1)));
        assert!(Latcher::<N>::refines(Actuator(0), Actuator(1)));
        assert!(!Latcher::<N>::refines(Actuator(1), Actuator(1)));
        assert!(Latcher::<N>::refines(Actuator(0), SeveralActuators(0b101)));
        assert!(!Latcher::<N>::refines(Actuator(1), SeveralActuators(0b101)));
        assert!(Latcher::<N>::refines(
            SeveralActuators(0b101),
            SeveralActuators(0b111)
        ));
        assert!(!Latcher::<N>::refines(
            SeveralActuators(0b111),
            SeveralActuators(0b101)
        ));
        assert!(Latcher::<N>::refines(Unknown, Sensor(0)));
        assert!(!Latcher::<N>::refines(Unknown, None));
    }
}
