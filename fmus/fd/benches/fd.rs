//! The whole FD block (`manipulator_fd::fd::Diagnoser`: differentiator, UIO or momentum
//! observer, three GOS observers, filters, residuals, isolation, latch), N = 3, FMU default
//! parameters, on the inputs of a recorded coupled run (default plant, −20 N·m actuator-2 fault
//! at 5 s). `fd_sample/<law>/…` is the paper's UIO, `fd_sample/momentum+<law>/…` the momentum
//! observer with the GOS of that law.
//!
//! One iteration = one 1 ms sample = Ts / h internal steps; at h = 1 ms that is one
//! `Diagnoser::step`. The diagnoser is first run through the start transient (to 2 s, past
//! t_settle), then steps on through the recording (fault-free, fault onset, faulty); when the
//! recording ends it restarts from the 2 s snapshot, outside the timed region.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::{Duration, Instant};

mod common;
use common::{LAWS, OBSERVERS, Sample, TS, diagnoser};

fn fd_sample(c: &mut Criterion) {
    let rec = common::record(10.0);
    let start = (2.0 / TS) as usize;
    let mut g = c.benchmark_group("fd_sample");
    g.throughput(Throughput::Elements(1));
    for ((observer, obs_name), (law, law_name)) in OBSERVERS
        .into_iter()
        .flat_map(|o| LAWS.into_iter().map(move |l| (o, l)))
    {
        let name = format!("{obs_name}{law_name}");
        for (h, h_name) in [(1e-3, "h=1ms"), (2.5e-4, "h=0.25ms"), (1e-4, "h=0.1ms")] {
            let m = (TS / h).round() as usize;
            // Built on first use, so that a filtered run warms only the selected benchmarks.
            let mut warm = None;
            g.bench_function(BenchmarkId::new(&name, h_name), |b| {
                let warm = warm.get_or_insert_with(|| {
                    let mut d = diagnoser(law, observer, h, &rec);
                    for (k, s) in rec[..start].iter().enumerate() {
                        for i in 0..m {
                            d.step(k as f64 * TS + i as f64 * h, &s.tau, &s.q_meas);
                        }
                    }
                    d
                });
                b.iter_custom(|iters| {
                    let mut d = warm.clone();
                    let mut k = start;
                    let mut total = Duration::ZERO;
                    let mut left = iters;
                    while left > 0 {
                        let chunk = left.min((rec.len() - k) as u64);
                        let t0 = Instant::now();
                        for s in &rec[k..k + chunk as usize] {
                            let Sample { tau, q_meas } = black_box(s);
                            let tk = k as f64 * TS;
                            for i in 0..m {
                                black_box(d.step(tk + i as f64 * h, tau, q_meas));
                            }
                            k += 1;
                        }
                        total += t0.elapsed();
                        black_box(d.dtau_hat());
                        left -= chunk;
                        if k == rec.len() {
                            d = warm.clone();
                            k = start;
                        }
                    }
                    total
                })
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = fd_sample
}
criterion_main!(benches);
