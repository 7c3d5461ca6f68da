//! The latch's regression table: every sub-case of the three rules as a pattern sequence, with
//! every change it makes. The expected changes are those of the latch before it was split into
//! one file per rule; a change of any of them is a change of the rule.

#![forbid(unsafe_code)]

use super::fixtures::*;

/// (r_τ mask, r_q mask, q̄ jump mask, q̄ kink mask, samples), the jump and the kink on the
/// segment's first sample; 0 samples: [`Latcher::reset`].
type Segment = (u8, u8, u8, u8, u64);

/// Every change of a run of `segments` from a new latch, at 1 ms samples: "k detected",
/// "k <row> from k0" (latched at sample k with t_fault at sample k0), "k reset".
fn trace(s: &LatchSamples, segments: &[Segment]) -> Vec<String> {
    let sample_of = |t: f64| {
        let k = (t * 1e3).round() as u64;
        assert_eq!((k as f64 * 1e-3).to_bits(), t.to_bits(), "{t} is no sample");
        k
    };
    let mut l = Latcher::<N>::new();
    let mut k = 0u64;
    let mut out = Vec::new();
    for &(rt, rq, jump, kink, n) in segments {
        if n == 0 {
            l.reset();
            out.push(format!("{k} reset"));
        }
        for i in 0..n {
            k += 1;
            let first = |m: u8| bits(if i == 0 { m } else { 0 });
            let t = k as f64 * 1e-3;
            match l.sample(t, &bits(rt), &bits(rq), &first(jump), &first(kink), s) {
                Some(Change::Detected) => out.push(format!("{k} detected")),
                Some(Change::Isolated(l)) => {
                    assert_eq!(sample_of(l.t_isolated), k);
                    out.push(format!(
                        "{k} {:?} from {}",
                        l.isolation,
                        sample_of(l.t_fault)
                    ));
                }
                None => {}
            }
        }
    }
    out
}

#[test]
#[rustfmt::skip]
fn every_sub_case_keeps_its_decisions() {
    let d = samples();
    let p0 = LatchSamples { persist: 0, ..d };
    let q100 = LatchSamples { quiet: 100, ..d };
    let r15 = LatchSamples { replace: 15, ..p0 };
    let afo = LatchSamples { actuator_faults_only: true, ..d };
    let afo0 = LatchSamples { persist: 0, ..afo };
    // Actuators 1 and 2 in turns of 9 samples (< t_confirm), 150 samples each in the window.
    let tie: Vec<Segment> = (0..16)
        .flat_map(|_| [(0b001, 0, 0, 0, 9), (0b010, 0, 0, 0, 9)])
        .chain([(0b001, 0, 0, 0, 6), (0b010, 0, 0, 0, 6), (0b011, 0, 0, 0, 10)])
        .collect();
    // Actuator 1 three samples in four, actuator 2 the fourth: mixed evidence for the window.
    let mixed: Vec<Segment> = (0..20)
        .flat_map(|_| [(0b001, 0, 0, 0, 3), (0b010, 0, 0, 0, 1)])
        .collect();
    let mut failures = Vec::new();
    let mut check = |name: &str, s: LatchSamples, segments: &[Segment], expected: &[&str]| {
        let changes = trace(&s, segments);
        if changes != expected {
            failures.push(format!("{name}: {changes:?}, expected {expected:?}"));
        }
    };
    // Each case is named by its rule (1 evidence, 2 window, 3 replacement) and situation.
    // Rule 1.
    check("1 a jump makes every flagged sample sensor j", d,
          &[(0b001, 0, 0, 0, 15), (0b001, 0b001, 0b010, 0, 300), (0b111, 0b010, 0, 0, 100)],
          &["1 detected", "300 Sensor(1) from 1"]);
    check("1 a jump during the window", d,
          &[(0b001, 0, 0, 0, 5), (0b001, 0b001, 0b010, 0, 300), (0b001, 0b001, 0, 0, 400)],
          &["1 detected", "6 Sensor(1) from 1"]);
    check("1 a jump alone", d,
          &[(0, 0, 0, 0, 10), (0, 0, 0b100, 0, 400)],
          &["11 Sensor(2) from 11"]);
    check("1 jumps on two joints", d,
          &[(0b011, 0b011, 0b011, 0, 300)],
          &["1 detected", "300 Unknown from 1"]);
    check("1 jumps on two joints before the first flag, within t_window", q100,
          &[(0, 0, 0b011, 0, 1), (0, 0, 0, 0, 150), (0b001, 0b001, 0, 0, 400)],
          &["1 detected", "152 detected", "300 Unknown from 1"]);
    check("1 the ambiguous pattern before t_persist", d,
          &[(0, 0, 0, 0, 5), (0b100, 0b100, 0, 0, 20), (0, 0, 0, 0, 400)],
          &["6 detected", "106 Sensor(2) from 6"]);
    check("1 the ambiguous pattern once r_τ_j persists", d,
          &[(0b100, 0, 0, 0, 30), (0b100, 0b100, 0, 0, 400)],
          &["1 detected", "300 Actuator(2) from 1"]);
    check("1 r_τ_j persisting across a reset", d,
          &[(0b010, 0, 0, 0, 400), (0, 0, 0, 0, 0), (0b010, 0b010, 0, 0, 200)],
          &["1 detected", "101 Actuator(1) from 1", "400 reset", "401 detected",
            "501 Actuator(1) from 401"]);
    check("1 the sensor pattern past t_persist without a jump", d,
          &[(0, 0b010, 0, 0, 1300)],
          &["1 detected", "300 Actuator(1) from 1"]);
    check("1 the sensor pattern with a jump", d,
          &[(0, 0b010, 0b010, 0, 1300)],
          &["1 Sensor(1) from 1"]);
    check("1 no row", d,
          &[(0b011, 0, 0, 0, 300), (0b001, 0, 0, 0, 10)],
          &["1 detected", "300 Unknown from 1", "310 Actuator(0) from 1"]);
    check("1 actuator j with sensor k", d,
          &[(0b001, 0b010, 0, 0, 300)],
          &["1 detected", "300 Unknown from 1"]);
    check("1 jumps under actuator_faults_only", afo,
          &[(0, 0, 0b001, 0, 400), (0b001, 0, 0b001, 0, 400)],
          &["401 detected", "501 Actuator(0) from 401"]);
    check("1 kinks under actuator_faults_only", afo,
          &[(0, 0, 0, 0b001, 400)],
          &[]);
    check("1 a kink before the residuals", d,
          &[(0, 0, 0, 0, 10), (0b001, 0b001, 0, 0b001, 400)],
          &["11 Sensor(0) from 11"]);
    check("1 a kink alone", d,
          &[(0, 0, 0, 0b010, 400), (0b010, 0b010, 0, 0, 400)],
          &["1 Sensor(1) from 1"]);
    check("1 kinks on two joints, then a later kink of the run", d,
          &[(0, 0, 0, 0b011, 10), (0, 0, 0, 0b001, 10), (0b010, 0, 0, 0, 400)],
          &["21 detected", "30 Sensor(0) from 21"]);
    check("1 a run of kinks marks the joint that kinked first", d,
          &[(0b001, 0, 0, 0, 15), (0b001, 0, 0, 0b100, 85), (0b001, 0, 0, 0b010, 300)],
          &["1 detected", "300 Sensor(2) from 1"]);
    check("1 a kink within kink_memory continues the run", d,
          &[(0, 0, 0, 0b011, 500), (0, 0, 0, 0b100, 10)],
          &[]);
    check("1 a kink after kink_memory starts a new run", d,
          &[(0, 0, 0, 0b011, 1100), (0, 0, 0, 0b100, 10)],
          &["1101 Sensor(2) from 1101"]);
    check("1 a kink with a jump", d,
          &[(0, 0, 0b001, 0b010, 400)],
          &["1 Sensor(0) from 1"]);
    // Rule 2.
    check("2 the GOS first, then r_τ_j", d,
          &[(0, 0, 0, 0, 9), (0, 0b010, 0, 0, 140), (0b010, 0b010, 0, 0, 400),
            (0b010, 0, 0, 0, 520)],
          &["10 detected", "309 Actuator(1) from 10"]);
    check("2 a stray sample before the fault's own pattern", p0,
          &[(0, 0b010, 0, 0, 1), (0, 0, 0, 0, 6), (0b001, 0, 0, 0, 410)],
          &["1 detected", "17 Actuator(0) from 1"]);
    check("2 alternating evidence waits for the window's end", p0,
          &[(0b001, 0, 0, 0, 2), (0b010, 0, 0, 0, 1), (0b001, 0, 0, 0, 2), (0b010, 0, 0, 0, 1),
            (0b001, 0, 0, 0, 2), (0b010, 0, 0, 0, 1), (0b001, 0, 0, 0, 2), (0b010, 0, 0, 0, 1),
            (0b001, 0, 0, 0, 2), (0b010, 0, 0, 0, 6), (0b001, 0, 0, 0, 290)],
          &["1 detected", "300 Actuator(0) from 1"]);
    check("2 a tie at the window's end", p0,
          &tie,
          &["1 detected", "300 Actuator(0) from 1"]);
    check("2 too little evidence: unknown", d,
          &[(0b001, 0, 0, 0, 5), (0b011, 0, 0, 0, 300)],
          &["1 detected", "300 Unknown from 1"]);
    check("2 a blip", d,
          &[(0b001, 0, 0, 0, 5), (0, 0, 0, 0, 400), (0b001, 0, 0, 0, 5), (0, 0, 0, 0, 471),
            (0b001, 0, 0, 0, 5)],
          &["1 detected", "882 detected"]);
    check("2 simultaneous actuators", afo,
          &[(0b100, 0b100, 0, 0, 100), (0b101, 0b011, 0, 0, 900)],
          &["1 detected", "110 Actuator(2) from 1", "120 SeveralActuators(5) from 1"]);
    check("2 contained actuators are no dissent", afo0,
          &[(0, 0b100, 0, 0, 3), (0b100, 0, 0, 0, 9), (0b101, 0, 0, 0, 10)],
          &["1 detected", "22 SeveralActuators(5) from 1"]);
    check("2 the same without actuator_faults_only", p0,
          &[(0, 0b100, 0, 0, 3), (0b100, 0, 0, 0, 9), (0b101, 0, 0, 0, 10)],
          &["1 detected", "10 Actuator(2) from 1"]);
    // Rule 3.
    check("3 sensor j, then actuator j", d,
          &[(0b100, 0b100, 0, 0, 5), (0, 0b010, 0, 0, 90), (0, 0, 0, 0, 205),
            (0b010, 0b010, 0, 0, 2000)],
          &["1 detected", "101 Sensor(1) from 1", "1001 Actuator(1) from 1"]);
    check("3 actuator j, then actuator k", p0,
          &[(0b001, 0, 0, 0, 50), (0b010, 0b010, 0, 0, 300), (0b010, 0, 0, 0, 500)],
          &["1 detected", "10 Actuator(0) from 1", "751 Actuator(1) from 1"]);
    check("3 actuator j with r_τ_k now and then", p0,
          &[(0b001, 0, 0, 0, 50), (0b010, 0, 0, 0, 300), (0b001, 0, 0, 0, 300),
            (0b010, 0, 0, 0, 300), (0b011, 0, 0, 0, 1000)],
          &["1 detected", "10 Actuator(0) from 1"]);
    check("3 the candidate's net evidence", p0,
          &[(0b001, 0, 0, 0, 50), (0b010, 0, 0, 0, 600), (0b001, 0, 0, 0, 1),
            (0b100, 0, 0, 0, 3), (0b010, 0, 0, 0, 104), (0b010, 0, 0, 0, 1)],
          &["1 detected", "10 Actuator(0) from 1", "759 Actuator(1) from 1"]);
    check("3 unknown, then a new window in a later episode", d,
          &[(0b011, 0, 0, 0, 300), (0, 0, 0, 0, 600), (0b001, 0, 0, 0, 720)],
          &["1 detected", "300 Unknown from 1", "1001 Actuator(0) from 901"]);
    check("3 unknown, then a new window with a jump", d,
          &[(0b011, 0, 0, 0, 300), (0, 0, 0b100, 0, 10)],
          &["1 detected", "300 Unknown from 1", "301 Sensor(2) from 1"]);
    check("3 unknown, then the row of the most net evidence", r15,
          &[&[(0b011, 0, 0, 0, 300)], &mixed[..]].concat(),
          &["1 detected", "300 Unknown from 1", "330 Actuator(0) from 1"]);
    check("3 actuator j, then several actuators", afo,
          &[(0b100, 0, 0, 0, 1000), (0b101, 0, 0, 0, 11), (0b001, 0, 0, 0, 2000),
            (0b111, 0, 0, 0, 20)],
          &["1 detected", "101 Actuator(2) from 1", "1011 SeveralActuators(5) from 1",
            "3022 SeveralActuators(7) from 1"]);
    check("3 a late kink", p0,
          &[(0b001, 0b001, 0, 0, 15), (0b001, 0b001, 0, 0b001, 45)],
          &["1 detected", "10 Actuator(0) from 1", "16 Sensor(0) from 1"]);
    check("3 a kink at the lag", p0,
          &[(0b001, 0b001, 0, 0, 30), (0b001, 0b001, 0, 0b001, 1), (0b001, 0b001, 0, 0, 29)],
          &["1 detected", "10 Actuator(0) from 1", "31 Sensor(0) from 1"]);
    check("3 a kink past the lag", p0,
          &[(0b001, 0b001, 0, 0, 31), (0b001, 0b001, 0, 0b001, 1), (0b001, 0b001, 0, 0, 28)],
          &["1 detected", "10 Actuator(0) from 1"]);
    check("3 a later episode does not refine", d,
          &[(0, 0b010, 0b010, 0, 300), (0, 0, 0, 0, 471), (0b010, 0b010, 0, 0, 2000)],
          &["1 Sensor(1) from 1"]);
    check("3 a sensor latch's later patterns", d,
          &[(0b100, 0b100, 0b001, 0, 30), (0b111, 0, 0, 0, 50), (0b111, 0b001, 0, 0, 150),
            (0, 0, 0, 0, 70), (0, 0b010, 0, 0, 1000), (0b001, 0b001, 0, 0, 400),
            (0, 0, 0, 0, 500)],
          &["1 Sensor(0) from 1"]);
    check("3 reset, then the fault again", d,
          &[(0b010, 0, 0, 0, 400), (0, 0, 0, 0, 0), (0b010, 0, 0, 0, 101)],
          &["1 detected", "101 Actuator(1) from 1", "400 reset", "401 detected",
            "501 Actuator(1) from 401"]);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
