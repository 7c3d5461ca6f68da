//! The FD start values designed for an arm when its FMUs are built (`cargo build-fmu --robot`,
//! and `cargo build-fmu design` alone): the observers' gains from the bounds of their unknown
//! input by the rules (8) and (11), and thresholds from fault-free runs of the arm's chain plant.
//! They are written to the FD FMU's `resources/fd.toml` and so become its start values;
//! `python -m manipulator_fd.arm calibrate` and `commission` refine them.
//!
//! Both parts run the chain plant with its defaults (the ones its FMU has) and the URDF's chain
//! as the nominal model, in-process:
//!
//! - **Bounds.** With the plant's true state (q, q̇), the unknown input the actuator UIO meets
//!   once it slides is φ = q̈ − f̂(τ, q̄, q̇) = B⁻¹(Δτ − η) of (6). Measured after 1 s: max |φ_j|
//!   (f⁺ of (8)) and max |φ̇_j| (the rate part of the suboptimal law's (11)), fault-free (the
//!   plant's noise; every body's m, I, J_m, F_v × (1 ± `error`)) and with an actuator step of
//!   `fault` × τ_max,j on every joint (nominal, and both corners), no noise. The gains follow by
//!   `Gains::from_bounds` (crates/fd/src/defaults.rs); Kp of the GOS loops (18) is max(12, 1.2 × the
//!   largest gravity stiffness (B⁻¹ ∂g/∂q)_ii seen), Kd = 2√Kp.
//! - **Thresholds**, as `arm calibrate` sets them: over fault-free runs of `t_end` of the
//!   nominal plant and both corners, each at the plant's noise and at `noise_margin` × it, with
//!   both laws and those gains: T_τ,j = `margin` × max |Δτ̂_j|, T_q,k = `margin` × max over
//!   i ≠ k of |ρ̃_k^(i)|, T_kink,j = 3 × the largest kink statistic of q̄_j (at least 1e-6 rad),
//!   every maximum after t_settle.
//! - **Dry friction** (beyond the paper): a real joint sticks, carrying any friction torque in
//!   [−F_s, F_s] at rest, where the FD's model has F_c tanh(q̇ / v_c). Where a joint is slow the
//!   actuator thresholds get the allowance T_rev,j = F_c,j of `threshold_mode` 2
//!   (T_τ,j + F * T_rev,j exp(−|v̂_j| / v_rev), v_rev = 0.05 rad/s, c_g = c_b = 0), and the kink
//!   test reports nothing where the joint sticks (`v_stick` = 0.05 rad/s). Measured on MuJoCo's
//!   dry friction (reports/dry-friction-6b071b0.md): fault-free |Δτ̂_j| of a stuck joint up to 0.26 F_c,j and
//!   0.39 F_c,j within 50 ms of its break-away; the thresholds above are measured with both on.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_fd::defaults::{Gains, KP};
use manipulator_fd::fd::{Diagnoser, Law};
use manipulator_plant::ChainPlant;
use manipulator_plant::fault::{FaultKind, FaultProfile};
use robot::fmi::ChainParams;
use robot::{ChainDescription, Manipulator, Matrix, SerialChain, Vector};

/// What the design measures over, and its margins.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Model error of the corner plants: every body's m, I, J_m and F_v × (1 ± error).
    pub error: f64,
    /// The design actuator fault of the bounds: this share of each joint's τ_max.
    pub fault: f64,
    /// Threshold margin over the fault-free maxima.
    pub margin: f64,
    /// The thresholds also hold at this factor on the plant's sensor noise.
    pub noise_margin: f64,
    /// Length of each fault-free threshold run \[s\].
    pub t_end: f64,
}

impl Default for Options {
    /// `arm calibrate`'s: ±2 %, 10 % of τ_max, margin 1.25, noise × 2, 10 s runs.
    fn default() -> Self {
        Options {
            error: 0.02,
            fault: 0.1,
            margin: 1.25,
            noise_margin: 2.0,
            t_end: 10.0,
        }
    }
}

/// T_kink = this × the largest fault-free kink statistic (`commission.KINK_MARGIN`).
const KINK_MARGIN: f64 = 3.0;
/// The smallest T_kink set \[rad\] (`commission.KINK_FLOOR`).
const KINK_FLOOR: f64 = 1e-6;
/// T_kink while the statistic is measured: every centre sample reports its slope change.
const KINK_PROBE: f64 = 1e-9;
/// The velocity below which a joint may stick: the kink test's gate and the width of the
/// reversal allowance \[rad/s\].
const V_STICK: f64 = 0.05;
/// Floors of the bounds: a joint no scenario moves would get no gain at all.
const F_PLUS_FLOOR: f64 = 1e-3;
const F_DOT_FLOOR: f64 = 1e-2;

/// The design of one arm: what was measured and the start values it gives.
#[derive(Clone, Debug)]
pub struct Design<const N: usize> {
    /// α, λ, z_max, U_M.
    pub gains: Gains<N>,
    /// Kp, Kd of the GOS loops (18).
    pub kp: f64,
    /// Kd.
    pub kd: f64,
    /// T_τ \[N m\].
    pub t_tau: Vector<N>,
    /// T_q \[rad/s²\].
    pub t_q: Vector<N>,
    /// T_kink \[rad\].
    pub t_kink: Vector<N>,
    /// T_rev: the allowance of a slow joint's dry friction, F_c \[N m\].
    pub t_rev: Vector<N>,
    /// One line per run measured and the bounds f⁺, ḟ⁺ and gravity stiffness, for the report.
    pub report: Vec<String>,
}

impl<const N: usize> Design<N> {
    /// The FD start values, by variable name, in a fixed order.
    pub fn start_values(&self) -> Vec<(String, f64)> {
        let mut out = vec![];
        for (name, v) in [
            ("alpha", &self.gains.alpha),
            ("lambda", &self.gains.lambda),
            ("z_max", &self.gains.z_max),
            ("U_M", &self.gains.u_m),
            ("T_tau", &self.t_tau),
            ("T_q", &self.t_q),
            ("T_kink", &self.t_kink),
            ("T_rev", &self.t_rev),
        ] {
            out.extend((0..N).map(|j| (format!("{name}[{}]", j + 1), v[j])));
        }
        out.push(("Kp".into(), self.kp));
        out.push(("Kd".into(), self.kd));
        out.push(("threshold_mode".into(), 2.0));
        out.push(("v_rev".into(), V_STICK));
        out.push(("v_stick".into(), V_STICK));
        out
    }

    /// `resources/fd.toml`: the start values with a header that says where they come from.
    pub fn toml(&self) -> String {
        let mut s = String::from(
            "# The FD's start values designed for this arm by `cargo build-fmu --robot` (tools/build-fmu/src/design.rs):\n\
             # gains from the bounds of the observers' unknown input, thresholds from fault-free runs of its plant.\n",
        );
        for (name, x) in self.start_values() {
            // {:?} of an f64 round-trips exactly and always has a '.' or an exponent: TOML floats.
            s += &format!("\"{name}\" = {x:?}\n");
        }
        s
    }

    /// The start values as a JSON object (what `arm calibrate --gains` reads).
    pub fn json(&self) -> String {
        let body: Vec<String> = self
            .start_values()
            .iter()
            .map(|(k, x)| format!("  \"{k}\": {x:?}"))
            .collect();
        format!("{{\n{}\n}}\n", body.join(",\n"))
    }
}

/// Every body's m, I, J_m and F_v × `s`.
fn scaled<const N: usize>(p: &mut ChainParams<N>, s: f64) {
    for j in p.joints.iter_mut() {
        j.mass *= s;
        j.inertia *= s;
        j.jm *= s;
        j.fv *= s;
    }
}

/// The chain plant of `d` with its defaults, `setup` applied, initialized.
fn plant<const N: usize>(
    d: &ChainDescription,
    setup: &dyn Fn(&mut ChainPlant<N>),
    log: &mut Logger<'_>,
) -> Result<ChainPlant<N>, String> {
    let mut plant = ChainPlant::<N>::new(&InstanceContext::default());
    plant.p = manipulator_plant::chain::defaults::<N>(d);
    setup(&mut plant);
    plant
        .initialize(0.0, log)
        .map_err(|e| format!("the chain plant: {}", e.0))?;
    Ok(plant)
}

/// max |φ_j|, max |φ̇_j| after `t_from` and the largest gravity stiffness, over `t_end`.
fn bounds_run<const N: usize>(
    d: &ChainDescription,
    nominal: &SerialChain<N>,
    setup: &dyn Fn(&mut ChainPlant<N>),
    t_end: f64,
    t_from: f64,
) -> Result<(Vector<N>, Vector<N>, f64), String> {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut plant = plant(d, setup, &mut log)?;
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
            phi_max = phi_max.sup(&phi.abs());
            if let Some(p) = prev {
                dphi_max = dphi_max.sup(&((phi - p) / h).abs());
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

/// Fault-free maxima after t_settle of |Δτ̂_j|, of |ρ̃_k^(i)| over i ≠ k, and of the kink
/// statistic of q̄_j: the FD (parameters `fd`) coupled with the plant as the FMUs are, at 1 ms.
fn threshold_run<const N: usize>(
    d: &ChainDescription,
    nominal: &SerialChain<N>,
    fd: &manipulator_fd::fd::FdParams<N>,
    setup: &dyn Fn(&mut ChainPlant<N>),
    t_end: f64,
) -> Result<[Vector<N>; 3], String> {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut plant = plant(d, setup, &mut log)?;
    let hp = plant.fixed_step();
    let mut diag = Diagnoser::new(nominal.clone(), fd.clone(), plant.q_meas(), 0.0)
        .map_err(|e| format!("the FD's parameters: {e}"))?;
    const SAMPLE: f64 = 1e-3;
    let (plant_steps, fd_steps) = (
        (SAMPLE / hp).round() as usize,
        (SAMPLE / fd.discretisation.h).round() as usize,
    );
    let mut max = [Vector::<N>::zeros(); 3];
    for k in 0..(t_end / SAMPLE).round() as usize {
        let t = k as f64 * SAMPLE;
        let (tau, q) = (*plant.tau(), *plant.q_meas());
        for s in 0..fd_steps {
            diag.step(t + s as f64 * fd.discretisation.h, &tau, &q);
        }
        for s in 0..plant_steps {
            let ts = t + s as f64 * hp;
            plant
                .step(ts, hp, &mut log)
                .map_err(|e| format!("the chain plant at t = {ts:.3} s: {}", e.0))?;
        }
        if t + SAMPLE > fd.latch.t_settle {
            let rho = diag.rho_filtered();
            let kink = diag.kink_slope();
            for j in 0..N {
                max[0][j] = max[0][j].max(diag.dtau_hat()[j].abs());
                for i in (0..N).filter(|&i| i != j) {
                    max[1][j] = max[1][j].max(rho[(j, i)].abs());
                }
                max[2][j] = max[2][j].max(kink[j].abs());
            }
        }
    }
    Ok(max)
}

/// The design of the arm `d` (N moving joints).
pub fn design<const N: usize>(d: &ChainDescription, o: &Options) -> Result<Design<N>, String> {
    let nominal: SerialChain<N> = d.build().map_err(|e| e.to_string())?;
    let mut report = vec![];
    let fmt = |v: &Vector<N>, p: usize| {
        v.iter()
            .map(|x| format!("{x:.p$}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // Bounds.
    let (t_end, t_from) = (6.0, 1.0);
    let (mut f_plus, mut f_dot, mut g_max) = (Vector::<N>::zeros(), Vector::<N>::zeros(), 0.0f64);
    let corners = [1.0 + o.error, 1.0 - o.error];
    let mut record = |name: String, (phi, dphi, g): (Vector<N>, Vector<N>, f64), fault_free| {
        report.push(format!(
            "{name:<44} max|phi| = [{}] rad/s2   max|dphi/dt| = [{}] rad/s3   G = {g:.2} 1/s2",
            fmt(&phi, 3),
            fmt(&dphi, 1)
        ));
        f_plus = f_plus.sup(&phi);
        if fault_free {
            f_dot = f_dot.sup(&dphi);
            g_max = g_max.max(g);
        }
    };
    record(
        "fault-free, default noise".into(),
        bounds_run(d, &nominal, &|_| {}, t_end, t_from)?,
        true,
    );
    for s in corners {
        record(
            format!("fault-free, bodies x {s}"),
            bounds_run(d, &nominal, &|p| scaled(&mut p.p.robot, s), t_end, t_from)?,
            true,
        );
    }
    for j in 1..=N {
        for (s, sign) in [(1.0, -1.0), (corners[0], 1.0), (corners[1], -1.0)] {
            let setup = |p: &mut ChainPlant<N>| {
                scaled(&mut p.p.robot, s);
                p.p.fault.kind = FaultKind::Actuator;
                p.p.fault.joint = j;
                p.p.fault.value = sign * o.fault * p.p.tau_max[j - 1];
                p.p.fault.time = 3.0;
                p.p.fault.profile = FaultProfile::Step;
                p.p.noise_std = [0.0; N];
            };
            record(
                format!(
                    "actuator {:+} tau_max on joint {j}, bodies x {s}",
                    sign * o.fault
                ),
                bounds_run(d, &nominal, &setup, t_end, t_from)?,
                false,
            );
        }
    }
    let f_plus = f_plus.map(|x| x.max(F_PLUS_FLOOR));
    let f_plus_dot = f_dot.map(|x| x.max(F_DOT_FLOOR));
    let gains = Gains::from_bounds(&f_plus, &f_plus_dot);
    let kp = KP.max(1.2 * g_max);
    let kd = 2.0 * kp.sqrt();
    report.push(format!(
        "f+ = [{}] rad/s2, f+dot = [{}] rad/s3, max G = {g_max:.2} 1/s2",
        fmt(&f_plus, 3),
        fmt(&f_plus_dot, 1)
    ));
    // Thresholds: the FD with these gains on the fault-free tuning set, both laws.
    let mut fd = manipulator_fd::defaults::chain_params::<N>();
    fd.paper.gains.alpha = gains.alpha;
    fd.paper.gains.lambda = gains.lambda;
    fd.paper.gains.z_max = gains.z_max;
    fd.paper.gains.u_m = gains.u_m;
    fd.paper.local.kp = kp;
    fd.paper.local.kd = kd;
    fd.evidence.t_kink = Vector::<N>::repeat(KINK_PROBE);
    fd.evidence.v_stick = V_STICK;
    // T_τ is measured without the allowance (the fixed part of T_τ_eff), as threshold mode 1.
    let t_rev = Vector::<N>::from_fn(|j, _| nominal.joints()[j].fc);
    let mut max = [Vector::<N>::zeros(); 3];
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        fd.paper.law = law;
        for s in [1.0, corners[0], corners[1]] {
            for noise in [1.0, o.noise_margin] {
                let setup = |p: &mut ChainPlant<N>| {
                    scaled(&mut p.p.robot, s);
                    p.p.noise_std = p.p.noise_std.map(|x| x * noise);
                };
                let m = threshold_run(d, &nominal, &fd, &setup, o.t_end)?;
                report.push(format!(
                    "{law:?}, bodies x {s}, noise x {noise}: max|dtau_hat| = [{}]  max|rho| = [{}]  max kink = [{}]",
                    fmt(&m[0], 3),
                    fmt(&m[1], 3),
                    fmt(&m[2], 7)
                ));
                for (acc, m) in max.iter_mut().zip(&m) {
                    *acc = acc.sup(m);
                }
            }
        }
    }
    Ok(Design {
        gains,
        kp,
        kd,
        t_tau: max[0] * o.margin,
        t_q: max[1] * o.margin,
        t_kink: max[2].map(|x| (KINK_MARGIN * x).max(KINK_FLOOR)),
        t_rev,
        report,
    })
}
