//! No heap allocation per coupling step of the composed model (what fmi2DoStep runs), with an
//! actuator fault detected and latched inside the counted window.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Kind, Logger, Model};
use manipulator_fd_system::{COUPLING_STEP, System};

#[path = "../../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

#[test]
fn six_thousand_coupling_steps_allocate_nothing() {
    // 6000 coupled steps take seconds in the debug build.
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let vars = System::variables();
    let mut m = System::new(&InstanceContext::default());
    for (name, x) in [("plant.fault_value", -50.0), ("plant.fault_time", 4.0)] {
        let v = vars.iter().find(|v| v.name == name).unwrap();
        let Kind::Real { set: Some(set), .. } = v.kind else {
            panic!()
        };
        set(&mut m, v.index, x);
    }
    let v = vars.iter().find(|v| v.name == "plant.fault_kind").unwrap();
    let Kind::Integer { set: Some(set), .. } = v.kind else {
        panic!()
    };
    set(&mut m, v.index, 1);
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    m.initialize(0.0, &mut log).unwrap();
    let before = allocations();
    for k in 0..6000 {
        m.step(k as f64 * COUPLING_STEP, COUPLING_STEP, &mut log)
            .unwrap();
    }
    assert_eq!(allocations() - before, 0);
    let fault = vars.iter().find(|v| v.name == "fault").unwrap();
    assert_eq!(
        fault.value_of(&m),
        fmi2::Start::Integer(1),
        "the fault was latched"
    );
}
