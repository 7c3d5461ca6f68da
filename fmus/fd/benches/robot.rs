//! The dynamics terms of the 3-link arm (crates/robot, the nominal model of the observers and
//! the plant's model): B(q), C(q, q̇) q̇, g(q), B⁻¹ (as the observers use it: a Cholesky solve
//! of B x = rhs; and the explicit inverse), n(q, q̇), and f̂ = B⁻¹ (τ − n) (one GOS observer's
//! model evaluation per internal step).

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use robot::{Manipulator, Planar3, solve_spd};
use std::hint::black_box;
use std::time::Duration;

fn dynamics(c: &mut Criterion) {
    let arm = Planar3::default();
    let q = Vector3::new(0.3, -0.6, 0.5);
    let qd = Vector3::new(0.4, -0.2, 0.9);
    let tau = Vector3::new(300.0, 100.0, 5.0);
    let b = arm.inertia(&q);
    let mut g = c.benchmark_group("robot");
    g.bench_function("B(q)", |bch| bch.iter(|| arm.inertia(black_box(&q))));
    g.bench_function("C(q,qd) qd", |bch| {
        bch.iter(|| {
            let (q, qd) = (black_box(&q), black_box(&qd));
            arm.coriolis(q, qd) * qd
        })
    });
    g.bench_function("g(q)", |bch| bch.iter(|| arm.gravity(black_box(&q))));
    g.bench_function("friction(qd)", |bch| {
        bch.iter(|| arm.friction(black_box(&qd)))
    });
    g.bench_function("n(q,qd)", |bch| {
        bch.iter(|| arm.n(black_box(&q), black_box(&qd)))
    });
    g.bench_function("B^-1 rhs (cholesky solve)", |bch| {
        bch.iter(|| solve_spd(black_box(&b), black_box(&tau)))
    });
    g.bench_function("B^-1 (try_inverse)", |bch| {
        bch.iter(|| black_box(&b).try_inverse())
    });
    g.bench_function("forward_dynamics", |bch| {
        bch.iter(|| arm.forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau)))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .sample_size(50);
    targets = dynamics
}
criterion_main!(benches);
