//! The plant step (manipulator-plant, default parameters: RK4 on internal_step = 1 ms, the 1 kHz
//! PD + gravity controller, sensor model), one iteration = one 1 ms communication step.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use fmi2::log::LogSink;
use fmi2::{Logger, Model};
use std::hint::black_box;
use std::time::Instant;

mod common;
use common::TS;

fn plant_step(c: &mut Criterion) {
    let sink = LogSink::silent();
    let mut g = c.benchmark_group("plant");
    g.throughput(Throughput::Elements(1));
    g.bench_function("step_1ms", |b| {
        b.iter_custom(|iters| {
            let mut log = Logger::new(&sink);
            let mut p = common::plant(5.0);
            let h = p.fixed_step();
            let m = (TS / h).round() as usize;
            // Start the timing past the reference ramp, in steady tracking.
            let mut t = 0.0;
            for _ in 0..1000 {
                for _ in 0..m {
                    p.step(t, h, &mut log).unwrap();
                    t += h;
                }
            }
            let t0 = Instant::now();
            for k in 0..iters {
                let tk = 1.0 + k as f64 * TS;
                for i in 0..m {
                    black_box(p.step(tk + i as f64 * h, h, &mut log)).unwrap();
                }
            }
            let e = t0.elapsed();
            black_box(p.q());
            e
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = common::config();
    targets = plant_step
}
criterion_main!(benches);
