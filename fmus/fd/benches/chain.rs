//! Cost against the number of joints N (issue 15, deliverable 5): one 1 ms FD sample
//! (`Diagnoser<N, SerialChain<N>>`: differentiator, UIO, N GOS observers, filters, residuals,
//! isolation, latch) and one 1 ms plant integrator step (RK4 on the chain's forward dynamics, the
//! plant's integrator) for N = 2 to 7, next to N = 3 in closed form (`Planar3`).
//!
//! `N=3 chain (SMART3 URDF)` is the project's SMART3-S2-like arm from its URDF (equal to `Planar3`
//! to 1e-12); `N=2 chain` to `N=7 chain` are generated serial arms with alternating axes and
//! offsets, the arms of fmus/fd/benches/instructions.rs (the cost does
//! not depend on the inertial values). The FD runs with the FMU's default parameters extended to
//! N joints (joint j takes the defaults of joint ((j − 1) mod 3) + 1: gains are not tuned for
//! these arms, so this measures cost, not diagnosis) on inputs recorded from the chain under a
//! PD + gravity controller tracking per-joint sinusoids, past t_settle.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use manipulator_fd::fd::{Diagnoser, Law};
use robot::{Manipulator, Planar3, SerialChain, Vector};
use std::hint::black_box;
use std::time::{Duration, Instant};

mod common;
use common::TS;
use common::arms::{chain, params, record, rk4};

fn bench_arm<const N: usize, R>(c: &mut Criterion, name: &str, arm: R)
where
    R: Manipulator<N> + Clone + serde::Serialize + serde::de::DeserializeOwned,
{
    let rec = record(&arm, 6.0);
    let start = (2.0 / TS) as usize;
    let mut g = c.benchmark_group("fd_sample_n");
    g.throughput(Throughput::Elements(1));
    for (law, law_name) in [
        (Law::SuperTwisting, "super_twisting"),
        (Law::Suboptimal, "suboptimal"),
    ] {
        let mut warm = Diagnoser::new(arm.clone(), params::<N>(law), &rec[0].1, 0.0)
            .expect("valid parameters");
        for (k, (tau, q)) in rec[..start].iter().enumerate() {
            warm.step(k as f64 * TS, tau, q);
        }
        g.bench_function(BenchmarkId::new(law_name, name), |b| {
            // Timed in chunks up to the recording's end; the restart from the warm state is
            // outside the timed region (as fmus/fd/benches/fd.rs).
            b.iter_custom(|iters| {
                let mut d = warm.clone();
                let mut k = start;
                let mut total = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let chunk = left.min((rec.len() - k) as u64) as usize;
                    let t0 = Instant::now();
                    for (i, (tau, q)) in rec[k..k + chunk].iter().enumerate() {
                        black_box(d.step((k + i) as f64 * TS, black_box(tau), black_box(q)));
                    }
                    total += t0.elapsed();
                    black_box(d.dtau_hat());
                    k += chunk;
                    left -= chunk as u64;
                    if k == rec.len() {
                        d = warm.clone();
                        k = start;
                    }
                }
                total
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("plant_step_n");
    let (tau, q) = rec[start];
    let qd = Vector::<N>::from_fn(|j, _| 0.2 - 0.05 * j as f64);
    g.bench_function(name, |b| {
        b.iter(|| rk4(&arm, black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

fn cost_against_n(c: &mut Criterion) {
    bench_arm::<2, _>(c, "N=2 chain", chain::<2>());
    let smart3 = SerialChain::<3>::from_urdf_str(
        include_str!("../../../crates/robot/robots/smart3_planar.urdf"),
        Some(include_str!(
            "../../../crates/robot/robots/smart3_planar.toml"
        )),
    )
    .expect("the project's arm");
    bench_arm::<3, _>(c, "N=3 chain", chain::<3>());
    bench_arm::<3, _>(c, "N=3 chain (SMART3 URDF)", smart3);
    bench_arm::<3, _>(c, "N=3 closed form (Planar3)", Planar3::default());
    bench_arm::<4, _>(c, "N=4 chain", chain::<4>());
    bench_arm::<5, _>(c, "N=5 chain", chain::<5>());
    bench_arm::<6, _>(c, "N=6 chain", chain::<6>());
    bench_arm::<7, _>(c, "N=7 chain", chain::<7>());
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = cost_against_n
}
criterion_main!(benches);
