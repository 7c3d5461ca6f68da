//! The N-joint arms of the cost-against-N benchmarks (fmus/fd/benches/chain.rs, fmus/fd/benches/instructions.rs):
//! a generated serial chain, the FMU's defaults extended to it, and inputs recorded under a
//! PD + gravity controller.

use manipulator_fd::defaults;
use manipulator_fd::fd::{FdParams, Law};
use robot::{Manipulator, SerialChain, Vector};

use super::TS;

#[path = "../../../../crates/robot/tests/common/arm_urdf.rs"]
mod arm_urdf;
use arm_urdf::arm_urdf;

/// The TOML side file of the generated arm: the same rotor and friction on every joint.
pub fn side_file(n: usize) -> String {
    (1..=n)
        .map(|k| format!("[joints.j{k}]\njm = 1e-4\nkr = 100\nfv = 1\nfc = 1\n"))
        .collect()
}

/// The FMU's default FD parameters extended to N joints, with `law` and h = 1 ms.
pub fn params<const N: usize>(law: Law) -> FdParams<N> {
    let mut p: FdParams<N> = defaults::params_extended::<N>();
    p.paper.law = law;
    p.discretisation.h = TS;
    p
}

/// One 1 ms RK4 step of q̈ = B⁻¹(τ − n) with τ held: the plant's integrator.
pub fn rk4<const N: usize, R: Manipulator<N>>(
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
pub fn record<const N: usize, R: Manipulator<N>>(
    arm: &R,
    t_end: f64,
) -> Vec<(Vector<N>, Vector<N>)> {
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

/// The generated N-joint arm with rotors and friction on every joint.
pub fn chain<const N: usize>() -> SerialChain<N> {
    SerialChain::from_urdf_str(&arm_urdf(N), Some(&side_file(N))).expect("a valid arm")
}
