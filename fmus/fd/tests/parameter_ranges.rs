//! The FD FMU's parameter ranges agree with the validation of its parameters: `fmi2SetReal`
//! checks the range, `fmi2ExitInitializationMode` validates the whole set, so a value the range
//! admits but the validation rejects is an error that shows up only at initialization. Every end
//! of every Real parameter's range, set alone on the defaults, must initialize; the link lengths
//! are left out, since lc ≤ l relates two parameters, which no range can state.

use fmi2::log::LogSink;
use fmi2::{Causality, InstanceContext, Kind, Logger, Model};
use manipulator_fd::fmu::ManipulatorFd;

#[test]
fn every_end_of_a_real_parameter_range_initializes() {
    let sink = LogSink::silent();
    let mut checked = 0;
    let mut rejected = Vec::new();
    for v in ManipulatorFd::variables() {
        let Kind::Real {
            min,
            max,
            set: Some(set),
            ..
        } = v.kind
        else {
            continue;
        };
        let link_length = v.name.starts_with("l[") || v.name.starts_with("lc[");
        if v.causality != Causality::Parameter || link_length {
            continue;
        }
        for x in [min, max].into_iter().flatten() {
            let mut m = ManipulatorFd::new(&InstanceContext::default());
            set(&mut m, v.index, x);
            if let Err(e) = m.initialize(0.0, &mut Logger::new(&sink)) {
                rejected.push(format!("{} = {x}: {e}", v.name));
            }
            checked += 1;
        }
    }
    assert!(rejected.is_empty(), "{rejected:#?}");
    assert!(checked > 60, "{checked} range ends");
}

#[test]
fn the_local_feedback_gains_cannot_be_set_to_zero() {
    // (18) needs Kp > 0 and Kd > 0; the ranges say so, so fmi2SetReal refuses 0.
    for name in ["Kp", "Kd"] {
        let v = ManipulatorFd::variables()
            .into_iter()
            .find(|v| v.name == name)
            .expect(name);
        let Kind::Real { min: Some(min), .. } = v.kind else {
            panic!("{name} has no minimum");
        };
        assert!(min > 0.0, "{name} min = {min}");
    }
}

/// The parameters in the order of their value references (a reference is a position in the
/// table), as the FMU has had them: registered group by group of `FdParams`
/// (`fmus/fd/src/fmu.rs`), they must keep this order, or a master's saved references would
/// address other parameters.
const PARAMETER_ORDER: [&str; 50] = [
    "law",
    "actuator_observer",
    "K_O",
    "momentum_filter",
    "st_extrapolate_q",
    "st_chatter_cutoff",
    "st_velocity_cutoff",
    "st_coulomb_v_hat",
    "so_chatter_cutoff",
    "internal_step",
    "l",
    "lc",
    "m",
    "I",
    "Jm",
    "kr",
    "Fv",
    "Fc",
    "coulomb_velocity",
    "g",
    "lambda",
    "alpha",
    "U_M",
    "alpha_star",
    "beta",
    "Kp",
    "Kd",
    "diff_L",
    "z_max",
    "diff_order",
    "filter_a",
    "filter_b",
    "T_tau",
    "threshold_mode",
    "c_g",
    "c_b",
    "T_rev",
    "v_rev",
    "T_q",
    "c_q_rev",
    "T_jump",
    "T_kink",
    "t_settle",
    "t_confirm",
    "t_window",
    "t_persist",
    "t_replace",
    "t_kink_memory",
    "v_stick",
    "actuator_faults_only",
];

#[test]
fn the_parameter_groups_keep_the_order_of_the_value_references() {
    let vars = ManipulatorFd::variables();
    for (k, v) in vars.iter().enumerate() {
        assert_eq!(v.vr.0 as usize, k + 1, "{}", v.name);
    }
    let mut names: Vec<&str> = vars
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .map(|v| v.name.split('[').next().unwrap_or(&v.name))
        .collect();
    names.dedup();
    assert_eq!(names, PARAMETER_ORDER);
}
