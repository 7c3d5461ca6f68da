//! What the latch's tests share: the durations of the rule, and residual patterns fed to a
//! [`Latcher`] as segments of 1 ms samples.

#![forbid(unsafe_code)]

pub(super) use super::{Change, LatchSamples, Latcher};
pub(super) use crate::isolation::Isolation;
pub(super) use crate::kink;
pub(super) use crate::test_models::{N, bits};

pub(super) fn samples() -> LatchSamples {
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
pub(super) fn feed(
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
pub(super) fn feed_jumps(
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

pub(super) fn run(segments: &[(u8, u8, u64)]) -> (Vec<i32>, Vec<Change>) {
    feed(&mut Latcher::new(), &samples(), &mut 0, segments)
}

pub(super) fn run_jumps(segments: &[(u8, u8, u8, u64)]) -> (Vec<i32>, Vec<Change>) {
    feed_jumps(&mut Latcher::new(), &samples(), &mut 0, segments)
}

/// The isolated changes of `changes` as (row, t_fault, t_isolated).
pub(super) fn isolations(changes: &[Change]) -> Vec<(Isolation, f64, f64)> {
    changes
        .iter()
        .filter_map(|c| match c {
            Change::Isolated(l) => Some((l.isolation, l.t_fault, l.t_isolated)),
            Change::Detected => None,
        })
        .collect()
}
