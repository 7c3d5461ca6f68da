//! No heap allocation per step: the FD block and the plant in-process, and the FD through its
//! C-ABI functions (`fmi2SetReal` + `fmi2DoStep` + `fmi2GetReal`) with logging off.

use fmi2::ffi::Fmi2Status;
use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_fd::fmu::ManipulatorFd;
use manipulator_plant::Plant;

mod common;
use common::{INPUTS, fd_in_initialization_mode, vrs};

#[path = "../../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

#[path = "../../../crates/robot/tests/common/arm_urdf.rs"]
mod arm_urdf;
use arm_urdf::arm_urdf;

/// Wall-clock bound of each test: 10 000 coupled steps take seconds in the debug build.
const BOUND: std::time::Duration = std::time::Duration::from_secs(300);

#[test]
fn ten_thousand_plant_and_fd_steps_allocate_nothing() {
    coupled_steps_allocate_nothing(1, 1);
}

#[test]
fn the_thresholds_that_follow_the_configuration_allocate_nothing() {
    coupled_steps_allocate_nothing(2, 1);
}

#[test]
fn the_momentum_observer_allocates_nothing() {
    coupled_steps_allocate_nothing(1, 2);
}

/// 10 000 coupled 1 ms steps with the FD's `threshold_mode` (with every coefficient of mode 2
/// non-zero) and `actuator_observer`.
fn coupled_steps_allocate_nothing(threshold_mode: i32, actuator_observer: i32) {
    let _bound = deadline::bound(BOUND);
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let ctx = InstanceContext::default();
    let mut plant = Plant::new(&ctx);
    plant.p.fault.kind = manipulator_plant::fault::FaultKind::Actuator;
    plant.p.fault.time = 5.0;
    plant.p.fault.value = -50.0;
    plant.initialize(0.0, &mut log).unwrap();
    // The FD through the FMU's model, with its inputs set like an importer would.
    let fd_vars = ManipulatorFd::variables();
    let set = |fd: &mut ManipulatorFd, name: &str, x: f64| {
        let v = fd_vars.iter().find(|v| v.name == name).unwrap();
        if let fmi2::Kind::Real { set: Some(set), .. } = v.kind {
            set(fd, v.index, x)
        }
    };
    let names = [
        "tau[1]",
        "tau[2]",
        "tau[3]",
        "q_meas[1]",
        "q_meas[2]",
        "q_meas[3]",
    ];
    let mut fd = ManipulatorFd::new(&ctx);
    for (name, x) in [
        ("threshold_mode", threshold_mode),
        ("actuator_observer", actuator_observer),
    ] {
        if let Some(v) = fd_vars.iter().find(|v| v.name == name)
            && let fmi2::Kind::Integer { set: Some(set), .. } = v.kind
        {
            set(&mut fd, v.index, x);
        }
    }
    // Both laws' refinements on (the default law is super-twisting), as `commission` writes
    // them.
    for (name, x) in [
        ("c_g[1]", 0.005),
        ("c_b[2]", 0.05),
        ("T_rev[3]", 0.1),
        ("st_chatter_cutoff", 30.0),
        ("st_velocity_cutoff", 0.2),
        ("so_chatter_cutoff", 15.0),
        ("v_stick", 0.05),
        ("c_q_rev[2]", 0.5),
    ] {
        set(&mut fd, name, x);
    }
    for name in ["st_extrapolate_q", "st_coulomb_v_hat"] {
        if let Some(v) = fd_vars.iter().find(|v| v.name == name)
            && let fmi2::Kind::Boolean { set: Some(set), .. } = v.kind
        {
            set(&mut fd, v.index, true);
        }
    }
    for (k, n) in names.iter().enumerate() {
        let x = if k < 3 {
            plant.tau()[k]
        } else {
            plant.q_meas()[k - 3]
        };
        set(&mut fd, n, x);
    }
    fd.initialize(0.0, &mut log).unwrap();
    let p = fd.diagnoser().unwrap().params();
    assert!(p.extrapolates_q() && p.chatter_cutoff() == 30.0 && p.velocity_cutoff() == 0.2);
    assert_eq!(p.evidence.v_stick, 0.05);
    assert!(p.coulomb_at_v_hat() && p.q_allowance());
    let h = 1e-3;
    let before = allocations();
    for k in 0..10_000 {
        let t = k as f64 * h;
        for (i, n) in names.iter().enumerate() {
            let x = if i < 3 {
                plant.tau()[i]
            } else {
                plant.q_meas()[i - 3]
            };
            set(&mut fd, n, x);
        }
        plant.step(t, h, &mut log).unwrap();
        // The FD advances on its own internal step, several per 1 ms sample, as fmi2DoStep does.
        let hf = fd.fixed_step();
        let n = (h / hf).round() as usize;
        for i in 0..n {
            fd.step(t + i as f64 * hf, hf, &mut log).unwrap();
        }
    }
    assert_eq!(allocations() - before, 0, "allocations in 10 000 steps");
    assert_eq!(
        fd.diagnoser().unwrap().fault_code(),
        1,
        "and the -50 N.m fault on actuator 1 at 5 s was isolated"
    );
}

/// The FD block for a 7-joint serial chain (from URDF text; the loading allocates, once): 2 000
/// samples of a moving arm (past t_settle, so residuals and latch run too) allocate nothing, with
/// either law and either actuator observer; h = 1 ms, since this debug build of a 7-joint step is
/// slow (10 000 samples at the default h = 0.25 ms ran past the 300 s bound).
#[test]
fn a_seven_joint_diagnoser_allocates_nothing() {
    use manipulator_fd::defaults::params_extended;
    use manipulator_fd::fd::{ActuatorObserver, Diagnoser, Law};
    use robot::{SerialChain, Vector};
    let _bound = deadline::bound(BOUND);
    let chain: SerialChain<7> = SerialChain::from_urdf_str(&arm_urdf(7), None).unwrap();
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for observer in [ActuatorObserver::Uio, ActuatorObserver::Momentum] {
            let mut p = params_extended::<7>();
            (p.paper.law, p.actuator.observer, p.discretisation.h) = (law, observer, 1e-3);
            let h = p.discretisation.h;
            let q = |t: f64| Vector::<7>::from_fn(|j, _| 0.3 * robot::math::sin(t + j as f64));
            let mut fd = Diagnoser::new(chain.clone(), p, &q(0.0), 0.0).unwrap();
            let tau = Vector::<7>::from_fn(|j, _| 5.0 - j as f64);
            let before = allocations();
            for k in 0..2_000 {
                let t = k as f64 * 1e-3;
                for i in 0..(1e-3 / h).round() as usize {
                    std::hint::black_box(fd.step(t + i as f64 * h, &tau, &q(t)));
                }
            }
            assert_eq!(allocations() - before, 0, "{law:?}, {observer:?}");
        }
    }
}

#[test]
fn the_c_abi_steps_allocate_nothing_with_logging_off() {
    let _bound = deadline::bound(BOUND);
    use fmi2::abi;
    let c = fd_in_initialization_mode();
    unsafe {
        let inputs = vrs(&INPUTS);
        let outputs = vrs(&[
            "dtau_hat[1]",
            "dtau_hat[2]",
            "dtau_hat[3]",
            "q_hat[1]",
            "t_fault",
        ]);
        let mut u = [300.0, 100.0, 5.0, 0.3, -0.6, 0.5];
        assert_eq!(
            abi::set_real::<ManipulatorFd>(c, inputs.as_ptr(), 6, u.as_ptr()),
            Fmi2Status::Ok
        );
        assert_eq!(
            abi::exit_initialization_mode::<ManipulatorFd>(c),
            Fmi2Status::Ok
        );
        let mut y = [0.0; 5];
        let before = allocations();
        for k in 0..10_000 {
            u[0] = 300.0 + robot::math::sin(k as f64 * 1e-3);
            assert_eq!(
                abi::set_real::<ManipulatorFd>(c, inputs.as_ptr(), 6, u.as_ptr()),
                Fmi2Status::Ok
            );
            assert_eq!(
                abi::do_step::<ManipulatorFd>(c, k as f64 * 1e-3, 1e-3, 1),
                Fmi2Status::Ok
            );
            assert_eq!(
                abi::get_real::<ManipulatorFd>(c, outputs.as_ptr(), 5, y.as_mut_ptr()),
                Fmi2Status::Ok
            );
        }
        assert_eq!(
            allocations() - before,
            0,
            "allocations in 10 000 set/step/get cycles"
        );
        assert!(y.iter().all(|x| x.is_finite()));
        abi::free_instance::<ManipulatorFd>(c);
    }
}
