//! The chain FD (`ChainFd<3>`: the nominal model read from resources/robot.urdf, as in the FMUs
//! of `cargo build-fmu --robot`) on the project's 3-link arm as URDF is the closed-form FD
//! (`ManipulatorFd`): the same defaults, and the same τ, q̄ give the same outputs.

use std::path::PathBuf;

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_fd::fmu::{ChainFd, FdArm, FdModel, ManipulatorFd};
use manipulator_plant::Plant;
use manipulator_plant::fault::FaultKind;

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

/// A resources folder with the 3-link arm's URDF and side file, as `cargo build-fmu --robot`
/// stages them, named `tag` (tests run side by side).
fn smart3_resources(tag: &str) -> PathBuf {
    let robots = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../crates/robot/robots");
    let dir =
        std::env::temp_dir().join(format!("manipulator-fd-chain-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (from, to) in [
        ("smart3_planar.urdf", "robot.urdf"),
        ("smart3_planar.toml", "robot.toml"),
    ] {
        std::fs::copy(robots.join(from), dir.join(to)).unwrap();
    }
    dir
}

/// The FD outputs a master records, for one sample.
struct Sample {
    dtau_hat: [f64; 3],
    q_hat: [f64; 3],
    rho: [f64; 9],
    r_tau: [bool; 3],
    r_q: [bool; 3],
    fault: i32,
    t_fault: f64,
}

fn sample<P: FdArm<3>>(fd: &FdModel<3, P>) -> Sample {
    let d = fd.diagnoser().expect("initialized");
    Sample {
        dtau_hat: (*d.dtau_hat()).into(),
        q_hat: (*d.q_hat()).into(),
        rho: d.rho_filtered().as_slice().try_into().unwrap(),
        r_tau: *d.r_tau(),
        r_q: *d.r_q(),
        fault: d.fault_code(),
        t_fault: d.t_fault(),
    }
}

impl Sample {
    /// The real outputs, one group per quantity: Δτ̂, q̂, ρ.
    fn reals(&self) -> [&[f64]; 3] {
        [&self.dtau_hat, &self.q_hat, &self.rho]
    }
}

/// Largest |a − b| / max |b| over the runs, per real quantity, the worst of them.
fn worst(a: &[Sample], b: &[Sample]) -> f64 {
    (0..3)
        .map(|g| {
            let scale = b
                .iter()
                .flat_map(|s| s.reals()[g])
                .fold(1e-12f64, |m, x| m.max(x.abs()));
            a.iter()
                .zip(b)
                .flat_map(|(x, y)| x.reals()[g].iter().zip(y.reals()[g]))
                .fold(0.0f64, |w, (u, v)| w.max((u - v).abs() / scale))
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_chain_fd_on_the_3_link_urdf_is_the_closed_form_fd() {
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let dir = smart3_resources("closed-form");
    let context = InstanceContext {
        instance_name: "chain".into(),
        resource_dir: Some(dir.clone()),
    };
    let mut chain = ChainFd::<3>::instantiate(&context).expect("the chain FD instantiates");
    let _ = std::fs::remove_dir_all(&dir);
    let mut closed = ManipulatorFd::instantiate(&InstanceContext::default()).unwrap();

    // The default plant with an actuator-2 step of −20 N·m at 3 s (past t_settle).
    let mut plant = Plant::new(&InstanceContext::default());
    plant.p.fault.kind = FaultKind::Actuator;
    plant.p.fault.joint = 2;
    plant.p.fault.value = -20.0;
    plant.p.fault.time = 3.0;
    plant.initialize(0.0, &mut log).unwrap();
    let inputs = |plant: &Plant| ((*plant.tau()).into(), (*plant.q_meas()).into());
    let (tau, q) = inputs(&plant);
    chain.set_inputs(tau, q);
    closed.set_inputs(tau, q);
    chain.initialize(0.0, &mut log).unwrap();
    closed.initialize(0.0, &mut log).unwrap();
    assert_eq!(
        chain.diagnoser().unwrap().params(),
        closed.diagnoser().unwrap().params(),
        "the chain's default gains and thresholds are the 3-link's"
    );

    let (mut runs_chain, mut runs_closed) = (Vec::new(), Vec::new());
    for k in 0..4000 {
        let t = k as f64 * 1e-3;
        advance(&mut chain, inputs(&plant), t, &mut log);
        advance(&mut closed, inputs(&plant), t, &mut log);
        runs_chain.push(sample(&chain));
        runs_closed.push(sample(&closed));
        plant.step(t, 1e-3, &mut log).unwrap();
    }
    // B, n, g of the chain agree with Planar3's to about 1e-12 relative
    // (crates/robot/tests/chain.rs); over these 4 s of observers that stays far below 1e-9.
    let w = worst(&runs_chain, &runs_closed);
    println!("largest relative difference of dtau_hat, q_hat, rho: {w:e}");
    assert!(w < 1e-9, "{w:e}");
    for (k, (a, b)) in runs_chain.iter().zip(&runs_closed).enumerate() {
        assert_eq!(
            (a.r_tau, a.r_q, a.fault, a.t_fault),
            (b.r_tau, b.r_q, b.fault, b.t_fault),
            "sample {k}"
        );
    }
    assert_eq!(runs_closed.last().unwrap().fault, 2, "actuator 2 isolated");
}

/// One 1 ms sample of an FD: its inputs held over its internal steps, as fmi2DoStep does.
fn advance<P: FdArm<3>>(
    fd: &mut FdModel<3, P>,
    (tau, q): ([f64; 3], [f64; 3]),
    t: f64,
    log: &mut Logger<'_>,
) {
    fd.set_inputs(tau, q);
    let h = fd.fixed_step();
    for i in 0..(1e-3 / h).round() as usize {
        fd.step(t + i as f64 * h, h, log).unwrap();
    }
}

/// resources/fd.toml (what `cargo build-fmu --robot` designs for the arm) sets the chain FD's
/// start values by variable name; a key or value the table refuses is an error naming the file,
/// the variable and the value.
#[test]
fn the_designed_start_values_of_resources_fd_toml_are_the_fds() {
    let start = |fd: &ChainFd<3>, name: &str| {
        let v = ChainFd::<3>::variables()
            .into_iter()
            .find(|v| v.name == name)
            .unwrap();
        match v.value_of(fd) {
            fmi2::variables::Start::Real(x) => x,
            fmi2::variables::Start::Integer(i) => f64::from(i),
            other => panic!("{other:?}"),
        }
    };
    let instantiate = |toml: &str| {
        let dir = smart3_resources("designed");
        std::fs::write(dir.join("fd.toml"), toml).unwrap();
        let context = InstanceContext {
            instance_name: "chain".into(),
            resource_dir: Some(dir.clone()),
        };
        let fd = ChainFd::<3>::instantiate(&context);
        let _ = std::fs::remove_dir_all(&dir);
        fd
    };
    let fd =
        instantiate("\"T_tau[2]\" = 3.5\n\"alpha[1]\" = 7.25\n\"law\" = 2\nKp = 20\n").unwrap();
    assert_eq!(
        [
            start(&fd, "T_tau[2]"),
            start(&fd, "alpha[1]"),
            start(&fd, "law"),
            start(&fd, "Kp")
        ],
        [3.5, 7.25, 2.0, 20.0]
    );
    // The rest keeps the defaults.
    let dir = smart3_resources("plain");
    let plain = ChainFd::<3>::instantiate(&InstanceContext {
        instance_name: "chain".into(),
        resource_dir: Some(dir.clone()),
    })
    .unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(start(&fd, "T_tau[1]"), start(&plain, "T_tau[1]"));
    for (toml, says) in [
        (
            "\"T_tau[9]\" = 1.0\n",
            "resources/fd.toml: T_tau[9] = 1: no such variable",
        ),
        (
            "\"T_tau[1]\" = -1.0\n",
            "resources/fd.toml: T_tau[1] = -1: outside its range",
        ),
        (
            "\"law\" = 1.5\n",
            "resources/fd.toml: law = 1.5: not an Integer",
        ),
        (
            "\"dtau_hat[1]\" = 1.0\n",
            "dtau_hat[1] = 1: output is not a parameter",
        ),
        (
            "\"T_tau[1]\" = \"big\"\n",
            "T_tau[1] = \"big\": a start value must be a number",
        ),
    ] {
        let e = instantiate(toml).expect_err(toml).0;
        assert!(e.contains(says), "{toml}: {e}");
    }
}
