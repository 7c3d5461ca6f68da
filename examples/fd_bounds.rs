//! Bounds of the unknown input of the observers on the default plant, for the gain rules (8)
//! and (11): `cargo run --release --example fd_bounds` (the numbers are quoted in
//! src/defaults.rs).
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

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_fd::defaults::nominal;
use manipulator_plant::Plant;
use manipulator_plant::fault::{FaultKind, FaultProfile};
use robot::{Manipulator, Matrix, Planar3, Vector};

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
    let args: Vec<String> = std::env::args().skip(1).collect();
    if !args.is_empty() {
        if let Err(e) = robot_bounds::Args::parse(&args).and_then(|a| robot_bounds::main(&a)) {
            eprintln!("fd_bounds: {e}");
            std::process::exit(2);
        }
        return;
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

/// `--robot URDF [--robot-config TOML] [--error E] [--fault F] [--json FILE]`: the bounds of
/// another arm, on its chain plant (the defaults of `cargo build-fmu --robot`) with the URDF's
/// chain as the nominal model: fault-free (noise), the model-error corners (every body's mass,
/// inertia, rotor inertia and viscous friction × (1 ± E), E = 0.02 by default), and for every
/// joint j an actuator step of F × tau_max_j (F = 0.1) at 3 s on the nominal plant (−) and on
/// both corners (+ on the heavier, − on the lighter), no noise. Prints the bounds, the gravity
/// stiffness G_i = (B⁻¹ ∂g/∂q)_ii of the GOS loops (18), and the FD start values they give:
/// α, λ, z_max, U_M by `Gains::from_bounds`, Kp = max(12, 1.2 max G_i) (above the stiffness
/// with the 3-link's 20 % margin) and Kd = 2 √Kp (critically damped, as 12 and 7).
mod robot_bounds {
    use super::*;
    use manipulator_fd::defaults::{Gains, KP};
    use manipulator_plant::ChainPlant;
    use robot::fmi::ChainParams;
    use robot::{ChainDescription, SerialChain};
    use std::path::PathBuf;

    pub struct Args {
        pub urdf: PathBuf,
        pub config: Option<PathBuf>,
        pub error: f64,
        pub fault: f64,
        pub json: Option<PathBuf>,
    }

    impl Args {
        /// `--robot URDF [--robot-config TOML] [--error E] [--fault F] [--json FILE]`.
        pub fn parse(args: &[String]) -> Result<Self, String> {
            let usage = "usage: fd_bounds [--robot URDF [--robot-config TOML] [--error E] [--fault F] [--json FILE]]";
            let mut a = Args {
                urdf: PathBuf::new(),
                config: None,
                error: 0.02,
                fault: 0.1,
                json: None,
            };
            let mut it = args.iter();
            while let Some(flag) = it.next() {
                let mut value = || {
                    it.next()
                        .cloned()
                        .ok_or_else(|| format!("{flag} needs a value\n{usage}"))
                };
                let number = |v: String| {
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x >= 0.0)
                        .ok_or_else(|| format!("{flag} {v}: not a number ≥ 0\n{usage}"))
                };
                match flag.as_str() {
                    "--robot" => a.urdf = value()?.into(),
                    "--robot-config" => a.config = Some(value()?.into()),
                    "--error" => a.error = number(value()?)?,
                    "--fault" => a.fault = number(value()?)?,
                    "--json" => a.json = Some(value()?.into()),
                    _ => return Err(format!("unknown argument {flag}\n{usage}")),
                }
            }
            if a.urdf.as_os_str().is_empty() {
                return Err(format!("--robot is required\n{usage}"));
            }
            Ok(a)
        }
    }

    fn scaled<const N: usize>(p: &mut ChainParams<N>, s: f64) {
        for j in p.joints.iter_mut() {
            j.mass *= s;
            j.inertia *= s;
            j.jm *= s;
            j.fv *= s;
        }
    }

    /// max |φ_j|, max |φ̇_j| after `t_from` and the largest G_ii, as in [`super::run`].
    fn run<const N: usize>(
        d: &ChainDescription,
        nominal: &SerialChain<N>,
        setup: impl Fn(&mut ChainPlant<N>),
        t_end: f64,
        t_from: f64,
    ) -> Result<(Vector<N>, Vector<N>, f64), String> {
        let sink = LogSink::silent();
        let mut log = Logger::new(&sink);
        let mut plant = ChainPlant::<N>::new(&InstanceContext::default());
        plant.p = manipulator_plant::chain::defaults::<N>(d);
        setup(&mut plant);
        plant
            .initialize(0.0, &mut log)
            .map_err(|e| format!("the chain plant: {}", e.0))?;
        let true_arm = plant.p.robot.chain().map_err(|e| e.to_string())?;
        let h = plant.fixed_step();
        let n = (t_end / h).round() as usize;
        let (mut phi_max, mut dphi_max, mut g_max) =
            (Vector::<N>::zeros(), Vector::<N>::zeros(), 0.0f64);
        let mut prev: Option<Vector<N>> = None;
        for k in 0..n {
            let t = k as f64 * h;
            let (q, qd, tau, qm) = (*plant.q(), *plant.qd(), *plant.tau(), *plant.q_meas());
            let applied = tau + plant.dtau_applied();
            let qdd = true_arm.forward_dynamics(&q, &qd, &applied);
            let phi = qdd - nominal.forward_dynamics(&qm, &qd, &tau);
            if t >= t_from {
                for j in 0..N {
                    phi_max[j] = phi_max[j].max(phi[j].abs());
                    if let Some(p) = prev {
                        dphi_max[j] = dphi_max[j].max(((phi[j] - p[j]) / h).abs());
                    }
                }
                if k % 10 == 0 {
                    g_max = g_max.max(gravity_stiffness(nominal, &qm));
                }
            }
            prev = Some(phi);
            plant
                .step(t, h, &mut log)
                .map_err(|e| format!("the chain plant at t = {t:.3} s: {}", e.0))?;
        }
        Ok((phi_max, dphi_max, g_max))
    }

    /// max_i (B⁻¹ ∂g/∂q)_ii at q, ∂g/∂q by central differences.
    fn gravity_stiffness<const N: usize>(arm: &SerialChain<N>, q: &Vector<N>) -> f64 {
        let b_inv = arm
            .inertia(q)
            .try_inverse()
            .unwrap_or_else(Matrix::<N>::zeros);
        let delta = 1e-6;
        (0..N)
            .map(|i| {
                let mut e = Vector::<N>::zeros();
                e[i] = delta;
                let dg = (arm.gravity(&(q + e)) - arm.gravity(&(q - e))) / (2.0 * delta);
                (b_inv.row(i) * dg)[0]
            })
            .fold(0.0, f64::max)
    }

    pub fn main(args: &Args) -> Result<(), String> {
        let d = ChainDescription::from_files(&args.urdf, args.config.as_deref())
            .map_err(|e| format!("{}: {e}", args.urdf.display()))?;
        match d.dof() {
            2 => bounds::<2>(&d, args),
            3 => bounds::<3>(&d, args),
            4 => bounds::<4>(&d, args),
            5 => bounds::<5>(&d, args),
            6 => bounds::<6>(&d, args),
            7 => bounds::<7>(&d, args),
            n => Err(format!(
                "{}: {n} moving joints: 2 to 7 are supported",
                args.urdf.display()
            )),
        }
    }

    fn bounds<const N: usize>(d: &ChainDescription, args: &Args) -> Result<(), String> {
        let nominal: SerialChain<N> = d
            .build()
            .map_err(|e| format!("{}: {e}", args.urdf.display()))?;
        let (t_end, t_from) = (6.0, 1.0);
        let (mut f_plus, mut f_dot, mut g_max) =
            (Vector::<N>::zeros(), Vector::<N>::zeros(), 0.0f64);
        let fmt = |v: &Vector<N>, p: usize| {
            v.iter()
                .map(|x| format!("{x:.p$}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut record = |name: String,
                          (phi, dphi, g): (Vector<N>, Vector<N>, f64),
                          fault_free: bool| {
            println!(
                "{name:<44} max|phi| = [{}] rad/s2   max|dphi/dt| = [{}] rad/s3   G = {g:.2} 1/s2",
                fmt(&phi, 3),
                fmt(&dphi, 1)
            );
            f_plus = f_plus.sup(&phi);
            if fault_free {
                f_dot = f_dot.sup(&dphi);
                g_max = g_max.max(g);
            }
        };
        record(
            "fault-free, default noise".into(),
            run(d, &nominal, |_| {}, t_end, t_from)?,
            true,
        );
        let e = args.error;
        for s in [1.0 + e, 1.0 - e] {
            record(
                format!("fault-free, bodies x {s}"),
                run(d, &nominal, |p| scaled(&mut p.p.robot, s), t_end, t_from)?,
                true,
            );
        }
        for j in 1..=N {
            for (s, sign) in [(1.0, -1.0), (1.0 + e, 1.0), (1.0 - e, -1.0)] {
                let b = run(
                    d,
                    &nominal,
                    |p| {
                        scaled(&mut p.p.robot, s);
                        p.p.fault.kind = FaultKind::Actuator;
                        p.p.fault.joint = j;
                        p.p.fault.value = sign * args.fault * p.p.tau_max[j - 1];
                        p.p.fault.time = 3.0;
                        p.p.fault.profile = FaultProfile::Step;
                        p.p.noise_std = [0.0; N];
                    },
                    t_end,
                    t_from,
                )?;
                record(
                    format!(
                        "actuator {:+} tau_max on joint {j}, bodies x {s}",
                        sign * args.fault
                    ),
                    b,
                    false,
                );
            }
        }
        // Bounds of 0 (a joint no scenario moves) would give no gain at all: floor them.
        let f_plus = f_plus.map(|x| x.max(1e-3));
        let f_dot = f_dot.map(|x| x.max(1e-2));
        let gains = Gains::from_bounds(&(f_plus * 1.0), &f_dot);
        let kp = KP.max(1.2 * g_max);
        let kd = 2.0 * kp.sqrt();
        println!(
            "f+ = [{}] rad/s2, f+dot = [{}] rad/s3, max G = {g_max:.2} 1/s2",
            fmt(&f_plus, 3),
            fmt(&f_dot, 1)
        );
        let mut json = String::from("{\n");
        for (name, v) in [
            ("alpha", &gains.alpha),
            ("lambda", &gains.lambda),
            ("z_max", &gains.z_max),
            ("U_M", &gains.u_m),
        ] {
            for j in 0..N {
                json += &format!("  \"{name}[{}]\": {},\n", j + 1, v[j]);
            }
        }
        json += &format!("  \"Kp\": {kp},\n  \"Kd\": {kd}\n}}\n");
        print!("{json}");
        if let Some(path) = &args.json {
            std::fs::write(path, &json).map_err(|e| format!("{}: {e}", path.display()))?;
            println!("written to {}", path.display());
        }
        Ok(())
    }
}
