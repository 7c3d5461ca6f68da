//! Rule 2, **the isolation window**: when the evidence of rule 1 latches a row.
//!
//! The first flag of an episode opens a window of `t_window` (while nothing, or "unknown", is
//! latched); every sample's evidence in it is counted per row of Table II, a jump or a run's
//! first kink as `t_confirm` of evidence for its sensor.
//!
//! - **Unanimous**: once a row has `t_confirm` of evidence in the window and no other row has
//!   any, it is latched at once, if the episode is settled (older than `t_persist`, or with a
//!   jump or kink: before, the sensor-j pattern may still turn into actuator j). Under
//!   `actuator_faults_only`, evidence for actuators that "several actuators" contains is no
//!   dissent from it: simultaneous faults raise their r_τ one after the other.
//! - **Latest evidence**: so is the row of the latest evidence once it has had `t_confirm` of
//!   it with no other row's in between, if all the other rows together have less than
//!   `t_confirm`: one GOS residual of another joint flashing for a sample as the fault's
//!   coupling reaches it would otherwise hold the fault's code to the window's end.
//! - **Most evidence**: with evidence more mixed than that, at the window's end the row with
//!   the most evidence in it is latched, if it has at least `t_confirm` (ties: actuators, then
//!   sensors, in joint order, then several actuators).
//! - **Unknown**: otherwise, if residuals were raised for `t_confirm` in it and nothing is
//!   latched, "unknown" (−1) is latched.
//!
//! t_fault is the window's first flag, the first flag of its episode.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

use super::LatchSamples;
use super::evidence::SampleEvidence;
use crate::isolation::Isolation;
use robot::serde_array;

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

/// The isolation window, when one is open.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub(super) struct IsolationWindow<const N: usize> {
    open: Option<Window<N>>,
}

impl<const N: usize> IsolationWindow<N> {
    /// No window open.
    pub(super) fn new() -> Self {
        Self { open: None }
    }

    /// A flag opens the window while nothing (or "unknown") is `latched`; the sample's
    /// evidence `e` is counted in it. Returns the row to latch and its t_fault, the window's
    /// first flag: a unanimous or prevailing row of a settled episode at once; at the window's
    /// end, which closes it, the row with the most evidence, at least `confirm`, or "unknown"
    /// if nothing is latched and residuals were raised for `confirm` samples. A row equal to
    /// the latched one is not returned.
    pub(super) fn decide(
        &mut self,
        e: &SampleEvidence,
        latched: Option<Isolation>,
        s: &LatchSamples,
    ) -> Option<(Isolation, f64)> {
        if e.flagged && self.open.is_none() && matches!(latched, None | Some(Isolation::Unknown)) {
            self.open = Some(Window {
                start: e.episode_start,
                samples: 0,
                flagged: 0,
                evidence: Evidence::new(),
            });
        }
        let w = self.open.as_mut()?;
        w.samples += 1;
        w.flagged += u64::from(e.flagged);
        if let Some(r) = e.row {
            w.evidence.add(r);
        }
        if let Some(r) = e.weighs_confirm {
            w.evidence.add_n(r, s.confirm);
        }
        // Unanimous evidence decides at once, unless it may still be provisional (the
        // sensor-j pattern of an episode younger than t_persist without a jump); mixed
        // evidence waits for the window's end.
        let unanimous = w
            .evidence
            .unanimous(s.confirm, s.actuator_faults_only)
            .or_else(|| w.evidence.prevailing(s.confirm))
            .filter(|_| e.settled);
        if w.samples < s.window && unanimous.is_none() {
            return None;
        }
        let (start, flagged, best) = (w.start, w.flagged, w.evidence.best());
        self.open = None;
        let decided = match best {
            Some((r, n)) if n >= s.confirm => Some(r),
            _ if latched.is_none() && flagged >= s.confirm => Some(Isolation::Unknown),
            _ => None,
        };
        decided.filter(|&r| Some(r) != latched).map(|r| (r, start))
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;

    #[test]
    fn an_actuator_fault_seen_first_by_the_gos() {
        // The time course of an actuator-2 fault: r_q = e2 for 140 ms (observer 2 quiet), then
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
        // One GOS residual of another joint flashes for one sample (the sensor-2 pattern,
        // actuator 2 without a jump at t_persist = 0), then r_τ1 alone: actuator 1 once it has
        // held for t_confirm, not at the window's end.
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
    fn a_gos_flash_of_another_joint_before_the_actuators_residual_does_not_hold_the_window() {
        // An actuator-2 fault whose coupling reaches joint 3 first: r_q3 for one sample (the
        // sensor-3 pattern: actuator 3 without a jump at t_persist = 0), 7 ms later r_τ2 rises
        // and stays. Actuator 2 is latched once its evidence has held t_confirm alone against
        // less than t_confirm of others, not at the window's end; t_fault is the flash.
        let s = LatchSamples {
            persist: 0,
            ..samples()
        };
        let (codes, changes) = feed(
            &mut Latcher::new(),
            &s,
            &mut 0,
            &[
                (0, 0b100, 1),
                (0, 0, 6),
                (0b010, 0, 9),
                (0b010, 0, 1),
                (0b010, 0, 600),
            ],
        );
        assert_eq!(codes, [0, 0, 0, 2, 2]);
        assert_eq!(changes[0], Change::Detected);
        assert_eq!(
            isolations(&changes),
            [(Isolation::Actuator(1), 0.001, 0.017)]
        );
    }

    #[test]
    fn simultaneous_actuator_faults_behind_a_gos_flicker_latch_several_before_the_windows_end() {
        // Simultaneous faults on actuators 1 and 3, the light link's r_τ3 first: an r_q
        // flicker opens the window, r_τ3 rises 3 samples later, r_τ1 9 samples after that.
        // Actuator 3 alone is contained in the mask: no dissent, so 7 after t_confirm of the
        // mask, not at the window's end (t_persist = 0 as in the FMU's defaults: unanimous
        // evidence is settled at once).
        let s = LatchSamples {
            actuator_faults_only: true,
            persist: 0,
            ..samples()
        };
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
}
