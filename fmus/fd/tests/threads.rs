//! Instances share nothing: 8 FD instances stepped on 4 threads give bit-identical outputs to a
//! sequential run with the same inputs.

use fmi2::abi;
use fmi2::ffi::Fmi2Status;
use fmi2::{Kind, Model};
use manipulator_fd::fmu::ManipulatorFd;

mod common;
use common::{INPUTS, fd_in_initialization_mode, vrs};

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

/// A deterministic input signal per instance: a torque step on joint `1 + id % 3` at 1 s.
fn inputs(id: usize, k: usize) -> [f64; 6] {
    let t = k as f64 * 1e-3;
    let mut u = [
        300.0 + 5.0 * robot::math::sin(t),
        100.0,
        5.0,
        0.3,
        -0.6 + 0.01 * t,
        0.5,
    ];
    if t >= 1.0 {
        u[id % 3] += 20.0;
    }
    u
}

/// Runs instance `id` for 2 s and returns every output it produced, as bits.
fn run(id: usize) -> Vec<u64> {
    let ins = vrs(&INPUTS);
    let outs: Vec<u32> = ManipulatorFd::variables()
        .iter()
        .filter(|v| matches!(v.kind, Kind::Real { .. }) && v.causality == fmi2::Causality::Output)
        .map(|v| v.vr.0)
        .collect();
    let mut bits = Vec::new();
    unsafe {
        let c = fd_in_initialization_mode();
        let u = inputs(id, 0);
        abi::set_real::<ManipulatorFd>(c, ins.as_ptr(), 6, u.as_ptr());
        assert_eq!(
            abi::exit_initialization_mode::<ManipulatorFd>(c),
            Fmi2Status::Ok
        );
        let mut y = vec![0.0; outs.len()];
        for k in 0..2000 {
            let u = inputs(id, k);
            abi::set_real::<ManipulatorFd>(c, ins.as_ptr(), 6, u.as_ptr());
            assert_eq!(
                abi::do_step::<ManipulatorFd>(c, k as f64 * 1e-3, 1e-3, 1),
                Fmi2Status::Ok
            );
            abi::get_real::<ManipulatorFd>(c, outs.as_ptr(), outs.len(), y.as_mut_ptr());
            bits.extend(y.iter().map(|x| x.to_bits()));
        }
        abi::free_instance::<ManipulatorFd>(c);
    }
    bits
}

#[test]
fn eight_instances_on_four_threads_match_a_sequential_run() {
    // 16 runs of 2000 steps take seconds in the debug build.
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let sequential: Vec<Vec<u64>> = (0..8).map(run).collect();
    let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|t| s.spawn(move || [t, t + 4].map(run)))
            .collect();
        let mut out = vec![Vec::new(); 8];
        for (t, h) in handles.into_iter().enumerate() {
            let [a, b] = h.join().unwrap();
            out[t] = a;
            out[t + 4] = b;
        }
        out
    });
    for id in 0..8 {
        assert!(sequential[id] == parallel[id], "instance {id} differs");
    }
    assert!(
        sequential[0] != sequential[1],
        "the instances were given different inputs"
    );
}
