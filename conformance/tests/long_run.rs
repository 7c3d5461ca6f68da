//! Long runs of plant + FD in-process (the models linked as rlibs, coupled as the FMUs are: the
//! plant at 1 kHz, the FD on its own internal step, 0.25 ms, four per sample, reading the plant's
//! τ and q̄), quick enough for one simulated hour:
//!
//! - fault-free: no NaN, the actuator residuals bounded and not drifting, no alarm, fault = 0;
//! - a −50 N·m actuator-1 fault: no alarm before it, detected within a second, isolated as
//!   fault = 1, Δτ̂₁ near −50 N·m.
//!
//! The 60 s versions run with the normal tests; the one-hour versions (fault at 30 min) are
//! `#[ignore]`d: `cargo test -p fmu-conformance --release --test long_run -- --ignored`.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Kind, Logger, Model, Variable};
use manipulator_fd::fmu::ManipulatorFd;
use manipulator_plant::Plant;
use manipulator_plant::fault::FaultKind;
use std::time::Duration;

#[path = "../../tests/common/deadline.rs"]
mod deadline;

/// The wall-clock bound of a run of `t_end` simulated seconds, at least a minute: 10 times what
/// the debug build of ./test takes (60 s in about 45 s), 20 times what release takes (an hour in
/// 8.3 s; 37.5 s with other builds running).
fn wall_bound(t_end: f64) -> Duration {
    let per_simulated_second = if cfg!(debug_assertions) { 7.5 } else { 0.05 };
    Duration::from_secs_f64((t_end * per_simulated_second).max(60.0))
}

/// A getter of the FD's variable table, by name.
fn real(vars: &[Variable<ManipulatorFd>], name: &str) -> impl Fn(&ManipulatorFd) -> f64 + use<> {
    let v = vars.iter().find(|v| v.name == name).expect(name);
    let (get, i) = match v.kind {
        Kind::Real { get, .. } => (get, v.index),
        _ => panic!("{name} is not a Real"),
    };
    move |m| get(m, i)
}

fn boolean(
    vars: &[Variable<ManipulatorFd>],
    name: &str,
) -> impl Fn(&ManipulatorFd) -> bool + use<> {
    let v = vars.iter().find(|v| v.name == name).expect(name);
    let (get, i) = match v.kind {
        Kind::Boolean { get, .. } => (get, v.index),
        _ => panic!("{name} is not a Boolean"),
    };
    move |m| get(m, i)
}

fn integer(vars: &[Variable<ManipulatorFd>], name: &str) -> impl Fn(&ManipulatorFd) -> i32 + use<> {
    let v = vars.iter().find(|v| v.name == name).expect(name);
    let (get, i) = match v.kind {
        Kind::Integer { get, .. } => (get, v.index),
        _ => panic!("{name} is not an Integer"),
    };
    move |m| get(m, i)
}

/// What a run measured.
#[derive(Clone, Copy, Debug)]
struct Summary {
    /// Largest |Δτ̂_i| after t_settle and before the fault, per joint.
    max_dtau_hat: [f64; 3],
    /// The same over the first and the last tenth of that span (drift).
    max_dtau_hat_first: [f64; 3],
    max_dtau_hat_last: [f64; 3],
    /// Largest |χ̂1 − q̄| (the UIO follows the measurement).
    max_q_hat_error: f64,
    /// Samples with a residual raised, or fault ≠ 0, after t_settle and before the fault.
    alarms_before_fault: usize,
    /// First sample time with a non-finite value, if any.
    first_nan: Option<f64>,
    /// fault and t_fault at the end.
    fault: i32,
    t_fault: f64,
    /// Mean Δτ̂ over the last second.
    dtau_hat_last_second: [f64; 3],
    /// Wall time of the run.
    seconds: f64,
}

/// Plant + FD from 0 to `t_end` [s]; `fault` = (time, value [N.m]) of a step fault on actuator 1.
fn run(t_end: f64, fault: Option<(f64, f64)>) -> Summary {
    let _bound = deadline::bound(wall_bound(t_end));
    let wall = std::time::Instant::now();
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let ctx = InstanceContext::default();
    let mut plant = Plant::new(&ctx);
    if let Some((time, value)) = fault {
        plant.p.fault.kind = FaultKind::Actuator;
        plant.p.fault.joint = 1;
        plant.p.fault.time = time;
        plant.p.fault.value = value;
    }
    plant
        .initialize(0.0, &mut log)
        .expect("plant initialization");
    let vars = ManipulatorFd::variables();
    let setters: Vec<_> = [
        "tau[1]",
        "tau[2]",
        "tau[3]",
        "q_meas[1]",
        "q_meas[2]",
        "q_meas[3]",
    ]
    .iter()
    .map(|n| {
        let v = vars.iter().find(|v| v.name == *n).unwrap();
        match v.kind {
            Kind::Real { set: Some(set), .. } => (set, v.index),
            _ => panic!("{n} is not a settable Real"),
        }
    })
    .collect();
    let dtau_hat: Vec<_> = (1..=3)
        .map(|i| real(&vars, &format!("dtau_hat[{i}]")))
        .collect();
    let q_hat: Vec<_> = (1..=3)
        .map(|i| real(&vars, &format!("q_hat[{i}]")))
        .collect();
    let r_tau: Vec<_> = (1..=3)
        .map(|i| boolean(&vars, &format!("r_tau[{i}]")))
        .collect();
    let r_q: Vec<_> = (1..=3)
        .map(|i| boolean(&vars, &format!("r_q[{i}]")))
        .collect();
    let fault_code = integer(&vars, "fault");
    let t_fault = real(&vars, "t_fault");
    let t_settle = real(&vars, "t_settle");

    let mut fd = ManipulatorFd::new(&ctx);
    let feed = |fd: &mut ManipulatorFd, plant: &Plant| {
        for (k, (set, i)) in setters.iter().enumerate() {
            let x = if k < 3 {
                plant.tau()[k]
            } else {
                plant.q_meas()[k - 3]
            };
            set(fd, *i, x);
        }
    };
    feed(&mut fd, &plant);
    fd.initialize(0.0, &mut log).expect("FD initialization");
    let settle = t_settle(&fd);
    let h = 1e-3;
    let hf = fd.fixed_step();
    let sub = (h / hf).round() as usize;
    assert!(
        (sub as f64 * hf - h).abs() < 1e-12,
        "the FD step divides 1 ms"
    );
    let n = (t_end / h).round() as usize;
    let t_quiet_end = fault.map_or(t_end, |(t, _)| t);
    let span = t_quiet_end - settle;
    let mut s = Summary {
        max_dtau_hat: [0.0; 3],
        max_dtau_hat_first: [0.0; 3],
        max_dtau_hat_last: [0.0; 3],
        max_q_hat_error: 0.0,
        alarms_before_fault: 0,
        first_nan: None,
        fault: 0,
        t_fault: -1.0,
        dtau_hat_last_second: [0.0; 3],
        seconds: 0.0,
    };
    let last_second = n.saturating_sub(1000);
    for k in 0..n {
        let t = k as f64 * h;
        feed(&mut fd, &plant);
        plant.step(t, h, &mut log).expect("plant step");
        for j in 0..sub {
            fd.step(t + j as f64 * hf, hf, &mut log).expect("FD step");
        }
        let now = t + h;
        let d: Vec<f64> = dtau_hat.iter().map(|g| g(&fd)).collect();
        let finite = d.iter().all(|x| x.is_finite())
            && plant
                .q()
                .iter()
                .chain(plant.qd().iter())
                .all(|x| x.is_finite())
            && q_hat.iter().all(|g| g(&fd).is_finite());
        if !finite && s.first_nan.is_none() {
            s.first_nan = Some(now);
        }
        if now > settle + 0.1 && now < t_quiet_end {
            for i in 0..3 {
                let a = d[i].abs();
                s.max_dtau_hat[i] = s.max_dtau_hat[i].max(a);
                if now < settle + span / 10.0 {
                    s.max_dtau_hat_first[i] = s.max_dtau_hat_first[i].max(a);
                }
                if now > t_quiet_end - span / 10.0 {
                    s.max_dtau_hat_last[i] = s.max_dtau_hat_last[i].max(a);
                }
                let e = (q_hat[i](&fd) - plant.q_meas()[i]).abs();
                s.max_q_hat_error = s.max_q_hat_error.max(e);
            }
            let raised = (0..3).any(|i| r_tau[i](&fd) || r_q[i](&fd));
            if raised || fault_code(&fd) != 0 {
                s.alarms_before_fault += 1;
            }
        }
        if k >= last_second {
            for (mean, x) in s.dtau_hat_last_second.iter_mut().zip(&d) {
                *mean += x / 1000.0;
            }
        }
    }
    s.fault = fault_code(&fd);
    s.t_fault = t_fault(&fd);
    s.seconds = wall.elapsed().as_secs_f64();
    eprintln!("{t_end} s, fault {fault:?}: {s:#?}");
    s
}

fn assert_fault_free(s: &Summary) {
    assert_eq!(s.first_nan, None, "{s:#?}");
    assert_eq!(
        s.alarms_before_fault, 0,
        "alarms in a fault-free span: {s:#?}"
    );
    assert_eq!(s.fault, 0, "{s:#?}");
    // Bounded (the thresholds are above these by construction; here an absolute sanity bound)
    // and not drifting: the last tenth is not larger than the first by much.
    for i in 0..3 {
        assert!(s.max_dtau_hat[i] < 50.0, "joint {}: {s:#?}", i + 1);
        assert!(
            s.max_dtau_hat_last[i] <= 1.5 * s.max_dtau_hat_first[i] + 0.5,
            "joint {}: the residual grows: {s:#?}",
            i + 1
        );
    }
    assert!(s.max_q_hat_error < 0.01, "{s:#?}");
}

fn assert_fault_isolated(s: &Summary, t_f: f64, value: f64) {
    assert_fault_free(&Summary { fault: 0, ..*s });
    assert_eq!(s.fault, 1, "actuator 1 isolated: {s:#?}");
    assert!(
        s.t_fault >= t_f && s.t_fault < t_f + 1.0,
        "detected within 1 s of {t_f}: {s:#?}"
    );
    assert!(
        (s.dtau_hat_last_second[0] - value).abs() < 0.2 * value.abs(),
        "Δτ̂₁ identifies the fault: {s:#?}"
    );
}

#[test]
fn sixty_seconds_fault_free() {
    assert_fault_free(&run(60.0, None));
}

#[test]
fn sixty_seconds_with_an_actuator_1_fault_at_30_s() {
    assert_fault_isolated(&run(60.0, Some((30.0, -50.0))), 30.0, -50.0);
}

#[test]
#[ignore = "one simulated hour: cargo test -p fmu-conformance --release --test long_run -- --ignored"]
fn one_hour_fault_free() {
    assert_fault_free(&run(3600.0, None));
}

#[test]
#[ignore = "one simulated hour: cargo test -p fmu-conformance --release --test long_run -- --ignored"]
fn one_hour_with_an_actuator_1_fault_at_30_min() {
    assert_fault_isolated(&run(3600.0, Some((1800.0, -50.0))), 1800.0, -50.0);
}
