//! Cost against the number of joints N (issue 15, deliverable 5): one 1 ms FD sample
//! (`Diagnoser<N, SerialChain<N>>`: differentiator, UIO, N GOS observers, filters, residuals,
//! isolation, latch) and one 1 ms plant integrator step (RK4 on the chain's forward dynamics, the
//! plant's integrator) for N = 2, 3, 6, 7, next to N = 3 in closed form (`Planar3`).
//!
//! The N = 3 chain is the project's SMART3-S2-like arm from its URDF (equal to `Planar3` to
//! 1e-12); N = 2, 6, 7 are generated serial arms with alternating axes and offsets (the cost does
//! not depend on the inertial values). The FD runs with the FMU's default parameters extended to
//! N joints (joint j takes the defaults of joint ((j − 1) mod 3) + 1: gains are not tuned for
//! these arms, so this measures cost, not diagnosis) on inputs recorded from the chain under a
//! PD + gravity controller tracking per-joint sinusoids, past t_settle.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use manipulator_fd::defaults;
use manipulator_fd::fd::{Diagnoser, FdParams, Law};
use robot::{Manipulator, Planar3, SerialChain, Vector};
use std::hint::black_box;
use std::time::{Duration, Instant};

mod common;
use common::TS;

#[path = "../crates/robot/tests/common/arm_urdf.rs"]
mod arm_urdf;
use arm_urdf::arm_urdf;

fn side_file(n: usize) -> String {
    (1..=n)
        .map(|k| format!("[joints.j{k}]\njm = 1e-4\nkr = 100\nfv = 1\nfc = 1\n"))
        .collect()
}

/// The FMU's default FD parameters extended to N joints, with `law` and h = 1 ms.
fn params<const N: usize>(law: Law) -> FdParams<N> {
    FdParams {
        law,
        h: TS,
        ..defaults::params_extended::<N>()
    }
}

/// One 1 ms RK4 step of q̈ = B⁻¹(τ − n) with τ held: the plant's integrator.
fn rk4<const N: usize, R: Manipulator<N>>(
    arm: &R,
    q: &Vector<N>,
    qd: &Vector<N>,
    tau: &Vector<N>,
) -> (Vector<N>, Vector<N>) {
    let h = TS;
    let f = |q: &Vector<N>, qd: &Vector<N>| arm.forward_dynamics(q, qd, tau);
    let k1 = f(q, qd);
    let k2 = f(&(q + qd * (h / 2.0)), &(qd + k1 * (h / 2.0)));
    let k3 = f(
        &(q + (qd + k1 * (h / 2.0)) * (h / 2.0)),
        &(qd + k2 * (h / 2.0)),
    );
    let k4 = f(&(q + (qd + k2 * (h / 2.0)) * h), &(qd + k3 * h));
    // Position slopes: q̇ at the four stages.
    let (v2, v3, v4) = (qd + k1 * (h / 2.0), qd + k2 * (h / 2.0), qd + k3 * h);
    let q1 = q + (qd + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
    let qd1 = qd + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    (q1, qd1)
}

/// (τ, q) at 1 kHz over `t_end` of the arm under PD + gravity tracking sinusoids.
fn record<const N: usize, R: Manipulator<N>>(arm: &R, t_end: f64) -> Vec<(Vector<N>, Vector<N>)> {
    let reference =
        |t: f64| Vector::<N>::from_fn(|j, _| 0.3 * robot::math::sin((0.5 + 0.1 * j as f64) * t));
    let (mut q, mut qd) = (reference(0.0), Vector::<N>::zeros());
    let mut out = Vec::new();
    for k in 0..(t_end / TS) as usize {
        let t = k as f64 * TS;
        let tau = arm.gravity(&q) + (reference(t) - q) * 400.0 - qd * 40.0;
        out.push((tau, q));
        (q, qd) = rk4(arm, &q, &qd, &tau);
    }
    out
}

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
            // outside the timed region (as benches/fd.rs).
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

fn chain<const N: usize>() -> SerialChain<N> {
    SerialChain::from_urdf_str(&arm_urdf(N), Some(&side_file(N))).expect("a valid arm")
}

fn cost_against_n(c: &mut Criterion) {
    bench_arm::<2, _>(c, "N=2 chain", chain::<2>());
    let smart3 = SerialChain::<3>::from_urdf_str(
        include_str!("../crates/robot/robots/smart3_planar.urdf"),
        Some(include_str!("../crates/robot/robots/smart3_planar.toml")),
    )
    .expect("the project's arm");
    bench_arm::<3, _>(c, "N=3 chain (SMART3 URDF)", smart3);
    bench_arm::<3, _>(c, "N=3 closed form (Planar3)", Planar3::default());
    bench_arm::<6, _>(c, "N=6 chain", chain::<6>());
    bench_arm::<7, _>(c, "N=7 chain", chain::<7>());
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = cost_against_n
}
criterion_main!(benches);
