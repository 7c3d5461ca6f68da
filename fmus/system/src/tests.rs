use super::*;
use fmi2::log::LogSink;
use std::collections::HashSet;

fn set_real(m: &mut System, name: &str, x: f64) {
    let v = System::variables()
        .into_iter()
        .find(|v| v.name == name)
        .unwrap();
    match v.kind {
        fmi2::Kind::Real { set: Some(set), .. } => set(m, v.index, x),
        _ => panic!("{name} is not a settable Real"),
    }
}

#[test]
fn the_table_is_the_fd_table_without_its_coupled_inputs_then_the_plant_table_prefixed() {
    let sys = System::variables();
    let fd: Vec<_> = manipulator_fd::fmu::table::<ManipulatorFd, 3, _>()
        .into_iter()
        .map(|v| v.name)
        .filter(|n| !(n.starts_with("tau[") || n.starts_with("q_meas[")))
        .collect();
    let plant: Vec<_> = manipulator_plant::table::variables::<Plant>()
        .into_iter()
        .map(|v| format!("plant.{}", v.name))
        .collect();
    let names: Vec<_> = sys.iter().map(|v| v.name.clone()).collect();
    assert_eq!(names, [fd, plant].concat());
    assert_eq!(names.iter().collect::<HashSet<_>>().len(), names.len());
    for (k, v) in sys.iter().enumerate() {
        assert_eq!(v.vr, ValueReference(k as u32 + 1));
    }
}

#[test]
fn the_accessors_reach_the_embedded_models() {
    let mut m = System::new(&InstanceContext::default());
    set_real(&mut m, "plant.fault_value", -50.0);
    set_real(&mut m, "T_tau[1]", 99.0);
    set_real(&mut m, "m[1]", 31.0); // the diagnoser's nominal model
    set_real(&mut m, "plant.m[1]", 29.0); // the true arm
    let get =
        |m: &System, name: &str| match System::variables().into_iter().find(|v| v.name == name) {
            Some(v) => v.value_of(m),
            None => panic!("{name}"),
        };
    assert_eq!(get(&m, "plant.fault_value"), fmi2::Start::Real(-50.0));
    assert_eq!(get(&m, "T_tau[1]"), fmi2::Start::Real(99.0));
    assert_eq!(get(&m, "m[1]"), fmi2::Start::Real(31.0));
    assert_eq!(get(&m, "plant.m[1]"), fmi2::Start::Real(29.0));
}

#[test]
fn an_fd_step_that_does_not_divide_the_coupling_step_is_refused() {
    let sink = LogSink::silent();
    let mut m = System::new(&InstanceContext::default());
    set_real(&mut m, "internal_step", 3e-4);
    let e = m.initialize(0.0, &mut Logger::new(&sink)).unwrap_err();
    assert!(e.0.contains("internal_step = 0.0003 s must divide"), "{e}");
}

#[test]
fn a_state_with_inconsistent_step_counters_is_refused() {
    let sink = LogSink::silent();
    let mut m = System::new(&InstanceContext::default());
    assert_eq!(m.validate_state(), Ok(()));
    m.initialize(0.0, &mut Logger::new(&sink)).unwrap();
    for _ in 0..5 {
        m.step(0.0, COUPLING_STEP, &mut Logger::new(&sink)).unwrap();
    }
    assert_eq!(m.validate_state(), Ok(()));
    let mut bad = m.clone();
    bad.fd_steps += 1;
    assert!(bad.validate_state().is_err());
    let mut bad = m.clone();
    bad.fd_per_coupling = 0;
    assert!(bad.validate_state().is_err());
}
