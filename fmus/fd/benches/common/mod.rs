//! What the benchmarks share: a recorded fault run of the default plant (its `tau` and `q_meas`
//! at every 1 ms sample, as a master passes them to the FD) and the FMU's default diagnoser.
#![allow(dead_code)] // each bench binary uses part of this module

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_fd::fd::{ActuatorObserver, Diagnoser, FdParams, Law};
use manipulator_fd::fmu::ManipulatorFd;
use manipulator_plant::Plant;
use manipulator_plant::fault::FaultKind;
use robot::{Planar3, Vector};

pub mod arms;

/// Communication step and FD sample \[s\].
pub const TS: f64 = 1e-3;

/// One recorded sample: the plant's outputs at t = k Ts.
#[derive(Clone, Copy)]
pub struct Sample {
    pub tau: Vector<3>,
    pub q_meas: Vector<3>,
}

/// The default plant in its initialized state, with the paper's −20 N·m actuator-2 fault at
/// `fault_time`.
pub fn plant(fault_time: f64) -> Plant {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut p = Plant::new(&InstanceContext::default());
    p.p.fault.kind = FaultKind::Actuator;
    p.p.fault.joint = 2;
    p.p.fault.value = -20.0;
    p.p.fault.time = fault_time;
    p.initialize(0.0, &mut log)
        .expect("default plant initializes");
    p
}

/// `seconds` of the default plant at 1 kHz with an actuator fault at half time.
pub fn record(seconds: f64) -> Vec<Sample> {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut p = plant(0.5 * seconds);
    let n = (seconds / TS).round() as usize;
    let h = p.fixed_step();
    let m = (TS / h).round() as usize;
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        out.push(Sample {
            tau: *p.tau(),
            q_meas: *p.q_meas(),
        });
        for i in 0..m {
            p.step(k as f64 * TS + i as f64 * h, h, &mut log).unwrap();
        }
    }
    out
}

/// The FMU's default parameters and nominal model (read from a fresh, initialized FD model, so
/// they are the ones of `crate::defaults` and of the modelDescription start values), with the
/// law and the internal step `h` replaced.
pub fn default_params(law: Law, h: f64) -> (Planar3, FdParams<3>) {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut fd = ManipulatorFd::new(&InstanceContext::default());
    fd.initialize(0.0, &mut log)
        .expect("default FD initializes");
    let d = fd.diagnoser().expect("initialized");
    let mut params = d.params().clone();
    params.paper.law = law;
    params.discretisation.h = h;
    (d.model().clone(), params)
}

/// A diagnoser with the FMU's defaults (law, actuator observer, h replaced) started on the
/// first sample of `rec`.
pub fn diagnoser(
    law: Law,
    observer: ActuatorObserver,
    h: f64,
    rec: &[Sample],
) -> Diagnoser<3, Planar3> {
    let (model, mut params) = default_params(law, h);
    params.actuator.observer = observer;
    Diagnoser::new(model, params, &rec[0].q_meas, 0.0).expect("valid parameters")
}

/// The actuator observers with their bench names (the UIO's name is the law's alone, as before
/// the momentum observer existed).
pub const OBSERVERS: [(ActuatorObserver, &str); 2] = [
    (ActuatorObserver::Uio, ""),
    (ActuatorObserver::Momentum, "momentum+"),
];

/// The laws with their bench names.
pub const LAWS: [(Law, &str); 2] = [
    (Law::SuperTwisting, "super_twisting"),
    (Law::Suboptimal, "suboptimal"),
];

/// The criterion settings of the FD, plant, ABI and chain benchmarks: 1 s warm-up, 3 s of
/// measurement, 50 samples.
pub fn config() -> criterion::Criterion {
    criterion::Criterion::default()
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3))
        .sample_size(50)
}
