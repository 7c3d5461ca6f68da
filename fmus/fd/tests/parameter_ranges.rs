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
