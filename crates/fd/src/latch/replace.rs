//! Rule 3, **replacement**: when a latched row gives way to one that refines it.
//!
//! A latched row is replaced only by a row that refines it ([`refines`]), within the episode
//! that latched it (until every residual has been 0 for the filter's settling time; "unknown"
//! in any episode), when the net evidence of rule 1 (+1 for each sample resolved to the new
//! row, −1 for each resolved to the latched one) exceeds `t_replace`. t_fault is kept.
//!
//! - **Sensor j → actuator j**: an actuator fault whose r_τ_j rose late.
//! - **Actuator j → actuator k**: a single fault on k whose onset transient raised r_τ_j alone
//!   first, through the coupling of B: a unanimous latch then names j within t_confirm, while
//!   r_τ = e_k holds for as long as the fault lasts.
//! - **Unknown → any row.**
//! - **Actuator j or several actuators → several actuators containing them** (under
//!   `actuator_faults_only`) needs only `t_confirm`: there every raised r_τ_k is a fault on k,
//!   and a unanimous latch of the first one must not hide the second for t_replace.
//! - **A kink decided late → sensor k.** A kink is decided [`kink::WA`] samples after its
//!   centre, which lags the slope change by up to [`kink::CENTRE_LAG`] samples: one that marks
//!   its episode, on k alone, within WA + CENTRE_LAG samples of the first flag (so its slope
//!   change came first) replaces an actuator latched in the episode by sensor k at once, since
//!   no actuator fault kinks q̄.
//!
//! A sensor fault's later patterns, once observer j has followed the faulty sensor or the arm
//! has moved to where the gravity error of the wrong q̄_j exceeds T_τj, do not replace it:
//! t_replace exceeds the net evidence for actuator j they gather (at most 431 samples over the
//! coupled runs of `crates/fd/src/defaults.rs`), while after an actuator fault it grows by 1 per sample.

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

use super::evidence::SampleEvidence;
use super::{Latch, LatchSamples};
use crate::isolation::Isolation;
use crate::kink;

/// May `new` replace the latched `old`?
pub(super) fn refines(old: Isolation, new: Isolation) -> bool {
    match (old, new) {
        (_, Isolation::None | Isolation::Unknown) => false,
        (Isolation::Unknown, _) => true,
        (Isolation::Sensor(j), Isolation::Actuator(k)) => j == k,
        // A single fault: an actuator k ≠ j with t_replace of net evidence is the better
        // explanation, the latch of j a coupling transient at the onset.
        (Isolation::Actuator(j), Isolation::Actuator(k)) => j != k,
        (Isolation::Actuator(j), Isolation::SeveralActuators(m)) => m & (1 << j) != 0,
        (Isolation::SeveralActuators(m), Isolation::SeveralActuators(n)) => n != m && n & m == m,
        _ => false,
    }
}

/// The replacement's state: a row that would refine the latched one, and whether the latch may
/// still be refined.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Refinement {
    /// A row that would refine the latched one, and its net evidence.
    candidate: Option<(Isolation, u64)>,
    /// The episode that latched the fault has not ended: it may still be refined.
    refinable: bool,
}

impl Refinement {
    /// Nothing latched.
    pub(super) fn new() -> Self {
        Self {
            candidate: None,
            refinable: false,
        }
    }

    /// A row was latched or replaced: no candidate yet, refinable until its episode ends.
    pub(super) fn latched(&mut self) {
        self.candidate = None;
        self.refinable = true;
    }

    /// The episode is over: its latch can no longer be refined.
    pub(super) fn episode_over(&mut self) {
        self.refinable = false;
    }

    /// The kink decided late: a kink that marks the episode on k alone (`e.kink_marks`)
    /// within WA + CENTRE_LAG samples of its first flag (its slope change at or before it)
    /// replaces an actuator latched in the episode by sensor k. Returns sensor k and t_fault.
    /// The lag counts when the GOS residual rises a few samples after the slope change: the
    /// kink is then decided more than WA samples after the first flag.
    pub(super) fn late_kink(
        &self,
        latch: Option<Latch>,
        e: &SampleEvidence,
    ) -> Option<(Isolation, f64)> {
        let l = latch.filter(|_| self.refinable)?;
        let k = e.kink_marks?;
        let early = e.episode_age <= (kink::WA + kink::CENTRE_LAG) as u64;
        match l.isolation {
            Isolation::Actuator(_) if early => Some((Isolation::Sensor(k), l.t_fault)),
            _ => None,
        }
    }

    /// Within the episode that latched it (or at any time for "unknown"), the latched row is
    /// replaced by a row that refines it once that row's net evidence exceeds `replace`
    /// (`confirm` for several actuators). Returns the new row and t_fault.
    pub(super) fn replace(
        &mut self,
        latch: Option<Latch>,
        row: Option<Isolation>,
        s: &LatchSamples,
    ) -> Option<(Isolation, f64)> {
        let l = latch.filter(|l| self.refinable || l.isolation == Isolation::Unknown)?;
        let old = l.isolation;
        self.candidate = match (self.candidate, row) {
            (Some((c, n)), Some(r)) if r == c => Some((c, n + 1)),
            (Some((c, n)), Some(r)) if r == old || refines(old, r) => {
                if n <= 1 {
                    (r != old).then_some((r, 1))
                } else {
                    Some((c, n - 1))
                }
            }
            (None, Some(r)) if refines(old, r) => Some((r, 1)),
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
            Some((c, n)) if n > needed(c) => Some((c, l.t_fault)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use super::refines;

    #[test]
    fn a_coupling_transient_latched_first_is_replaced_by_the_faulty_actuator() {
        // A small actuator-2 fault (a quarter of the paper's): at the onset the coupling of B
        // raises r_τ1 alone for 50 ms (unanimous: actuator 1 at once), then r_τ = e2 for as
        // long as the fault lasts, with the GOS pattern of sensor 2 on and off (ambiguous
        // (e2, e2): actuator 2 past t_persist, 0 as in the FD's defaults).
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
    fn a_sensor_ramp_whose_gos_residual_precedes_its_kink_decision_is_a_sensor_fault() {
        // A sensor-1 ramp from sample 1: r_q1 rises 6 samples later (at t_persist = 0 without a
        // jump or kink: actuator 1, latched after t_confirm); the kink of q̄_1 is found at a
        // centre up to CENTRE_LAG samples after the slope change and decided WA samples after
        // that, here at the latest: WA + CENTRE_LAG samples after the ramp's start, later than
        // WA after the first flag. It replaces actuator 1 by sensor 1, t_fault kept.
        let s = LatchSamples {
            persist: 0,
            ..samples()
        };
        let decided = 1 + (kink::WA + kink::CENTRE_LAG) as u64;
        let mut l = Latcher::<N>::new();
        let mut changes = Vec::new();
        for k in 1..=100u64 {
            let r_q = bits(if k >= 7 { 0b001 } else { 0 });
            let kink = bits(if k == decided { 0b001 } else { 0 });
            let t = k as f64 * 1e-3;
            changes.extend(l.sample(t, &[false; N], &r_q, &[false; N], &kink, &s));
        }
        assert!(
            decided - 7 >= kink::WA as u64,
            "decided later than WA after the first flag"
        );
        let isolated = isolations(&changes);
        assert_eq!(
            isolated.iter().map(|i| i.0).collect::<Vec<_>>(),
            [Isolation::Actuator(0), Isolation::Sensor(0)]
        );
        assert_eq!(isolated[1].1, 0.007);
        assert_eq!(isolated[1].2, decided as f64 * 1e-3);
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
    }

    #[test]
    fn refinement_table() {
        use Isolation::*;
        assert!(refines(Sensor(1), Actuator(1)));
        assert!(!refines(Sensor(1), Actuator(2)));
        assert!(!refines(Sensor(1), Sensor(2)));
        assert!(!refines(Actuator(1), Sensor(1)));
        assert!(refines(Actuator(0), Actuator(1)));
        assert!(!refines(Actuator(1), Actuator(1)));
        assert!(refines(Actuator(0), SeveralActuators(0b101)));
        assert!(!refines(Actuator(1), SeveralActuators(0b101)));
        assert!(refines(SeveralActuators(0b101), SeveralActuators(0b111)));
        assert!(!refines(SeveralActuators(0b111), SeveralActuators(0b101)));
        assert!(refines(Unknown, Sensor(0)));
        assert!(!refines(Unknown, None));
    }
}
