//! Bounds of the unknown input of the observers on the default plant, for the gain rules (8)
//! and (11): `cargo run --release -p fd-bounds` (the numbers are quoted in
//! crates/fd/src/defaults.rs).
//!
//! With the true state (q, q̇) of the plant and the nominal model of the observers
//! ([`nominal`], the plant's arm with its Coulomb friction), the unknown input seen by
//! the actuator UIO once it slides (χ̂1 = q̄, χ̂2 = q̇) is
//! φ = B⁻¹(q)(τ + Δτ − n(q, q̇)) − B⁻¹(q̄)(τ − n̂(q̄, q̇)) = q̈ − f̂(τ, q̄, q̇), i.e. B⁻¹(Δτ − η) of
//! (6). Printed per joint: max |φ| (the f⁺ of (8)) and max |φ̇| (the rate part of the uncertainty
//! of the suboptimal law (11)), after 1 s: fault-free (without and with the default noise, and
//! with the plant's masses, inertias and viscous frictions all +10 % and all −10 %, the corners
//! of the ±10 % model-error box for gravity and inertia), and with the paper's actuator faults
//! (−50, −20, −10 N·m on joints 1, 2, 3 at 5 s, no noise) on the nominal and on both ±10 % plants,
//! since the observers must follow a fault on a plant with model error too.

use fd::defaults::nominal;
use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_plant::Plant;
use manipulator_plant::fault::{FaultKind, FaultProfile};
use robot::{Manipulator, Planar3, Vector};

struct Bounds {
    phi: [f64; 3],
    phi_dot: [f64; 3],
}

fn run(setup: impl Fn(&mut Plant), t_end: f64, t_from: f64) -> Bounds {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut plant = Plant::new(&InstanceContext::default());
    setup(&mut plant);
    plant.initialize(0.0, &mut log).expect("plant parameters");
    let nominal = Planar3::new(nominal()).expect("nominal");
    let h = plant.fixed_step();
    let n = (t_end / h).round() as usize;
    let mut b = Bounds {
        phi: [0.0; 3],
        phi_dot: [0.0; 3],
    };
    let mut prev: Option<Vector<3>> = None;
    for k in 0..n {
        let t = k as f64 * h;
        let (q, qd, tau, qm) = (*plant.q(), *plant.qd(), *plant.tau(), *plant.q_meas());
        let applied = tau + plant.dtau_applied();
        let true_arm = Planar3::new(plant.p.robot.clone()).expect("plant arm");
        let qdd = true_arm.forward_dynamics(&q, &qd, &applied);
        let phi = qdd - nominal.forward_dynamics(&qm, &qd, &tau);
        if t >= t_from {
            for j in 0..3 {
                b.phi[j] = b.phi[j].max(phi[j].abs());
                if let Some(p) = prev {
                    b.phi_dot[j] = b.phi_dot[j].max(((phi[j] - p[j]) / h).abs());
                }
            }
        }
        prev = Some(phi);
        plant.step(t, h, &mut log).expect("plant step");
    }
    b
}

fn main() {
    if std::env::args().len() > 1 {
        eprintln!(
            "fd_bounds: takes no arguments (the 3-link arm); another arm's bounds, gains and thresholds: \
             cargo build-fmu design --robot URDF [--robot-config TOML] [--json FILE]"
        );
        std::process::exit(2);
    }
    let t_end = 10.0;
    let print = |name: &str, b: &Bounds| {
        println!(
            "{name:<44} max|phi| = [{:8.3}, {:8.3}, {:8.3}] rad/s2   max|dphi/dt| = [{:9.1}, {:9.1}, {:9.1}] rad/s3",
            b.phi[0], b.phi[1], b.phi[2], b.phi_dot[0], b.phi_dot[1], b.phi_dot[2]
        )
    };
    let quiet = |p: &mut Plant| {
        p.p.noise_std = [0.0; 3];
    };
    print("fault-free, no noise", &run(quiet, t_end, 1.0));
    print("fault-free, default noise", &run(|_| {}, t_end, 1.0));
    for (sign, label) in [(1.1, "+10 %"), (0.9, "-10 %")] {
        let b = run(
            |p: &mut Plant| {
                for i in 0..3 {
                    p.p.robot.m[i] *= sign;
                    p.p.robot.inertia[i] *= sign;
                    p.p.robot.fv[i] *= sign;
                }
            },
            t_end,
            1.0,
        );
        print(&format!("fault-free, masses/inertias/Fv {label}"), &b);
    }
    for (scale, plant) in [(1.0, "nominal"), (1.1, "+10 %"), (0.9, "-10 %")] {
        for (j, v) in [(1, -50.0), (2, -20.0), (3, -10.0)] {
            let b = run(
                |p: &mut Plant| {
                    for i in 0..3 {
                        p.p.robot.m[i] *= scale;
                        p.p.robot.inertia[i] *= scale;
                        p.p.robot.fv[i] *= scale;
                    }
                    p.p.fault.kind = FaultKind::Actuator;
                    p.p.fault.joint = j;
                    p.p.fault.value = v;
                    p.p.fault.time = 5.0;
                    p.p.fault.profile = FaultProfile::Step;
                    p.p.noise_std = [0.0; 3];
                },
                t_end,
                1.0,
            );
            print(&format!("actuator {v} N.m on joint {j}, {plant} plant"), &b);
        }
    }
}
