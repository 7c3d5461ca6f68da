//! Rule 1, **resolution of one sample**: the row of Table II one filter sample is evidence for,
//! and the episode state it needs.
//!
//! An *episode* starts at a flag (a residual raised, or a jump or a run's first kink of q̄) and
//! ends after more than `quiet` samples (the filter's settling time) with every residual at 0:
//! residuals that drop and rise again within it belong to one episode, since a fault's transient
//! flickers across the thresholds.
//!
//! - **A jump marks the episode.** In an episode in which q̄ jumped on exactly one joint j
//!   (within `t_window` before its first flag or during it; the FD's `q_jump`, a step of q̄_j
//!   over one sample beyond the UIO's predicted motion, which no actuator fault can cause),
//!   every flagged sample is evidence for sensor j, whatever its pattern: a sensor step's
//!   transient raises every residual, and the gravity error of the wrong q̄_j keeps r_τ up
//!   where the arm's configuration makes it large. Jumps on several joints give no evidence
//!   (simultaneous sensor faults are no row of Table II).
//! - **Otherwise a pattern that fits one row** gives evidence for it. The ambiguous
//!   (e_j, e_j) is evidence for actuator j once r_τ_j has been raised without interruption for
//!   longer than `t_persist` (longer than a sensor step's UIO transient), for sensor j before.
//! - **Past t_persist without a jump**, a pattern that fits sensor j (alone or with actuator
//!   j) is evidence for actuator j: a sensor step would have jumped, and an actuator fault
//!   whose Δτ̂_j stays below T_τ,j raises only the GOS pattern of sensor j, often flickering at
//!   the threshold, for as long as it acts (the UIO's injection shows in the GOS observers
//!   i ≠ j). The price is a sensor drift too slow to kink q̄ (no jump, no kink), which reads as
//!   actuator j.
//! - Any other pattern (no row, or actuator j with sensor k ≠ j) is no evidence. Under
//!   `actuator_faults_only` jumps and kinks are ignored.
//! - **A jump is itself a detection** (it opens an episode like a residual) and, on one joint,
//!   `t_confirm` of evidence for sensor j at once: a sensor step too small to raise the GOS
//!   residuals for long is still isolated.
//! - **A kink** of q̄_j (the FD's `q_kink`, a slope change the torque does not explain,
//!   [`crate::kink`]: a sensor ramp's start, which makes no jump) marks the episode like a
//!   jump. Kinks each within `kink_memory` of the one before are one run, which marks the joint
//!   that kinked first: a sensor ramp kinks its own joint first, and the model evaluated at the
//!   faulty q̄_j may then kink another one (a friction switch at the wrong velocity). The first
//!   kink of a run, on one joint and without a jump, is also what a jump is: a detection with
//!   `t_confirm` of evidence for sensor j. So a sensor ramp that raises no residual until after
//!   `kink_memory` (on a light link the wrong q̄_j changes little torque) is latched at its
//!   kink, and its later residuals, which read as actuator j, come in an episode that cannot
//!   refine it (rule 3). The price is that a kink of the noise alone is an alarm, which the
//!   T_kink of `commission` must keep rare (docs/calibration.md).

#![forbid(unsafe_code)]

use serde::{Deserialize, Serialize};

use super::LatchSamples;
use crate::isolation::{Isolation, fitting_rows};
use robot::serde_array;

/// What one sample is: its flag, its place in the episode, and the evidence it gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct SampleEvidence {
    /// A residual is raised, or q̄ jumped, or a run of kinks started.
    pub flagged: bool,
    /// The sample is its episode's first flag.
    pub opened: bool,
    /// Every residual has been 0 for more than `quiet` samples: no episode is open.
    pub over: bool,
    /// The first flag of the current episode (this sample's time without one) \[s\].
    pub episode_start: f64,
    /// Samples since the episode's first flag.
    pub episode_age: u64,
    /// The episode's evidence is final: it has a jump or kink, or is older than t_persist
    /// (before, the sensor-j pattern without either may still turn into actuator j).
    pub settled: bool,
    /// The row the sample is evidence for.
    pub row: Option<Isolation>,
    /// A jump on one joint, or a run's first kink: `t_confirm` of evidence for this sensor.
    pub weighs_confirm: Option<Isolation>,
    /// A kink (without a jump) that marked the episode on joint k alone for the first time.
    pub kink_marks: Option<usize>,
}

/// The episode and the jumps, kinks and runs of r_τ_j that rule 1 resolves a sample with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(super) struct Episode<const N: usize> {
    /// Consecutive samples with r_τ_j raised.
    #[serde(with = "serde_array")]
    pub(super) tau_on: [u64; N],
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
}

impl<const N: usize> Episode<N> {
    /// No episode, no jump or kink ever.
    pub(super) fn new() -> Self {
        Self {
            tau_on: [0; N],
            episode_age: 0,
            jump_age: [u64::MAX; N],
            kink_age: u64::MAX,
            kink_joint: 0,
            episode_jumps: 0,
            episode_start: None,
            clear: 0,
        }
    }

    /// Forget the episode, its jumps and kinks; keep the runs of r_τ_j, which describe the
    /// residuals.
    pub(super) fn reset(&mut self) {
        *self = Self {
            tau_on: self.tau_on,
            ..Self::new()
        };
    }

    /// One filter sample at time `t`: the episode and its marks, then the evidence.
    pub(super) fn observe(
        &mut self,
        t: f64,
        r_tau: &[bool; N],
        r_q: &[bool; N],
        q_jump: &[bool; N],
        q_kink: &[bool; N],
        s: &LatchSamples,
    ) -> SampleEvidence {
        let mask = |m: &[bool; N]| {
            if s.actuator_faults_only {
                0
            } else {
                (0..N).filter(|&j| m[j]).fold(0u32, |a, j| a | 1 << j)
            }
        };
        let jumps = mask(q_jump);
        let kinks = mask(q_kink);
        // The kink that starts a run, on one joint and without a jump: like a jump, it opens an
        // episode and weighs t_confirm for its sensor. The later kinks of its run only mark it.
        let kink_row = (jumps == 0 && kinks.is_power_of_two() && self.kink_age > s.kink_memory)
            .then(|| Isolation::Sensor(kinks.trailing_zeros() as usize));
        let (flagged, opened, over) =
            self.track_episode(t, r_tau, r_q, jumps != 0 || kink_row.is_some(), s);
        let marked = self.episode_jumps;
        self.track_jumps(jumps, kinks, s);
        let kink_marks = (kinks != 0
            && jumps == 0
            && self.episode_jumps.is_power_of_two()
            && self.episode_jumps & marked == 0)
            .then(|| self.episode_jumps.trailing_zeros() as usize);
        let weighs_confirm = jumps
            .is_power_of_two()
            .then(|| Isolation::Sensor(jumps.trailing_zeros() as usize))
            .or(kink_row);
        SampleEvidence {
            flagged,
            opened,
            over,
            episode_start: self.episode_start.unwrap_or(t),
            episode_age: self.episode_age,
            settled: self.episode_jumps != 0 || self.episode_age > s.persist,
            row: self.resolve(r_tau, r_q, s),
            weighs_confirm,
            kink_marks,
        }
    }

    /// The row this sample is evidence for.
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

    /// The runs of r_τ_j and the episode: it starts at a flag and ends after more than `quiet`
    /// samples with every residual at 0. Returns whether a residual is raised (or `jumped`),
    /// whether this is the episode's first flag, and whether the episode is over.
    fn track_episode(
        &mut self,
        t: f64,
        r_tau: &[bool; N],
        r_q: &[bool; N],
        jumped: bool,
        s: &LatchSamples,
    ) -> (bool, bool, bool) {
        for (on, &r) in self.tau_on.iter_mut().zip(r_tau) {
            *on = if r { *on + 1 } else { 0 };
        }
        let flagged = jumped || r_tau.iter().chain(r_q).any(|&r| r);
        let (mut opened, mut over) = (false, false);
        if flagged {
            self.clear = 0;
            if self.episode_start.is_none() {
                self.episode_start = Some(t);
                self.episode_age = 0;
                opened = true;
            }
        } else {
            self.clear += 1;
            if self.clear > s.quiet {
                self.episode_start = None;
                over = true;
            }
        }
        if self.episode_start.is_some() {
            self.episode_age += 1;
        }
        (flagged, opened, over)
    }

    /// The jumps and kinks of q̄ that belong to the current episode: those of this sample and
    /// of the `window` (jumps) or `kink_memory` (kinks) samples before the episode's first
    /// flag, while it lasts. A run of kinks marks the joint that kinked first in it.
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
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;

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
    fn a_sensor_ramp_that_raises_no_residual_for_a_second_keeps_the_row_of_its_kink() {
        // A slow sensor-3 ramp on the light link: the wrong q̄_3 changes little torque, so no
        // residual rises for a second; the kink of q̄_3, decided 33 samples after the onset,
        // opens an episode and latches sensor 3 at once. The residuals that rise later (the
        // ambiguous (e3, e3), r_τ3 persistent) come after kink_memory, in a new episode that
        // cannot refine the latch: sensor 3 stays, t_fault the kink's decision.
        let s = samples();
        let segments = [
            (0, 0, 0, 0b000, 32),
            (0, 0, 0, 0b100, 1200),
            (0b100, 0b100, 0, 0, 2000),
        ];
        let run = |segments: &[(u8, u8, u8, u8, u64)]| {
            let mut l = Latcher::<N>::new();
            let mut changes = Vec::new();
            let mut k = 0u64;
            for &(rt, rq, _, kink, n) in segments {
                for i in 0..n {
                    k += 1;
                    let kink = bits(if i == 0 { kink } else { 0 });
                    let t = k as f64 * 1e-3;
                    changes.extend(l.sample(t, &bits(rt), &bits(rq), &[false; N], &kink, &s));
                }
            }
            isolations(&changes)
        };
        assert_eq!(run(&segments), [(Isolation::Sensor(2), 0.033, 0.033)]);
        // Without the kink the same residuals are actuator 3.
        let no_kink = [(0, 0, 0, 0, 1232), (0b100, 0b100, 0, 0, 2000)];
        assert_eq!(run(&no_kink)[0].0, Isolation::Actuator(2));
    }
}
