//! Instructions per FD sample, a cost figure that the load of a shared machine does not move
//! (criterion's wall times there vary by up to 50 % between rounds). `scripts/instruction-counts`
//! runs this binary under callgrind with two sample counts and prints the difference per sample;
//! it is never part of `./test`.
//!
//! `instructions CONFIG SAMPLES`: warm the diagnoser of CONFIG up to 2 s, then step it through
//! SAMPLES more 1 ms samples of the same recording as fmus/fd/benches/fd.rs (`fd3/…`: N = 3, the FMU's
//! defaults, the recorded coupled run) or fmus/fd/benches/chain.rs (`n2/…` to `n7/…`: the generated
//! N-joint chain).
//! `instructions` alone lists the configurations.

use manipulator_fd::fd::{ActuatorObserver, Diagnoser};
use robot::{Manipulator, Vector};
use std::hint::black_box;

mod common;
use common::TS;
use common::arms::{chain, params, record};

/// Warm-up samples (past t_settle).
const START: usize = 2000;

/// Steps `d` through `rec` from sample START on for `samples` samples, `m` internal steps each.
fn run<const N: usize, R>(
    mut d: Diagnoser<N, R>,
    rec: &[(Vector<N>, Vector<N>)],
    m: usize,
    samples: usize,
) -> Result<(), String>
where
    R: Manipulator<N> + Clone + serde::Serialize + serde::de::DeserializeOwned,
{
    if START + samples > rec.len() {
        return Err(format!(
            "at most {} samples past the warm-up",
            rec.len() - START
        ));
    }
    let h = TS / m as f64;
    for (k, (tau, q)) in rec[..START + samples].iter().enumerate() {
        for i in 0..m {
            black_box(d.step(k as f64 * TS + i as f64 * h, black_box(tau), black_box(q)));
        }
    }
    black_box(d.dtau_hat());
    Ok(())
}

/// The configurations, in the order `instructions` lists them.
fn configs() -> Vec<String> {
    let mut out: Vec<String> = [
        "fd3/super_twisting/h=1ms",
        "fd3/suboptimal/h=1ms",
        "fd3/super_twisting/h=0.25ms",
        "fd3/suboptimal/h=0.25ms",
    ]
    .map(String::from)
    .into();
    for n in 2..=7 {
        for (_, law) in common::LAWS {
            out.push(format!("n{n}/{law}/h=1ms"));
        }
    }
    out
}

/// The generated N-joint chain with the FMU's defaults extended to it, on its recording.
fn chain_run<const N: usize>(law: manipulator_fd::fd::Law, samples: usize) -> Result<(), String> {
    let arm = chain::<N>();
    let rec = record(&arm, 6.0);
    let d = Diagnoser::new(arm, params::<N>(law), &rec[0].1, 0.0).map_err(|e| e.to_string())?;
    run(d, &rec, 1, samples)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let [config, samples] = args.as_slice() else {
        println!("{}", configs().join("\n"));
        return Ok(());
    };
    let samples: usize = samples
        .parse()
        .map_err(|e| format!("SAMPLES {samples:?}: {e}"))?;
    let mut parts = config.split('/');
    let (arm, law, h) = (parts.next(), parts.next(), parts.next());
    let Some(&(law, _)) = common::LAWS.iter().find(|(_, name)| law == Some(*name)) else {
        return Err(format!(
            "CONFIG {config:?}: not one of\n{}",
            configs().join("\n")
        ));
    };
    let m = match h {
        Some("h=1ms") => 1,
        Some("h=0.25ms") => 4,
        _ => return Err(format!("CONFIG {config:?}: h=1ms or h=0.25ms")),
    };
    match arm {
        Some("fd3") => {
            let recorded = common::record(10.0);
            let d = common::diagnoser(law, ActuatorObserver::Uio, TS / m as f64, &recorded);
            let rec: Vec<_> = recorded.iter().map(|s| (s.tau, s.q_meas)).collect();
            run(d, &rec, m, samples)
        }
        Some("n2") if m == 1 => chain_run::<2>(law, samples),
        Some("n3") if m == 1 => chain_run::<3>(law, samples),
        Some("n4") if m == 1 => chain_run::<4>(law, samples),
        Some("n5") if m == 1 => chain_run::<5>(law, samples),
        Some("n6") if m == 1 => chain_run::<6>(law, samples),
        Some("n7") if m == 1 => chain_run::<7>(law, samples),
        _ => Err(format!(
            "CONFIG {config:?}: not one of\n{}",
            configs().join("\n")
        )),
    }
}
