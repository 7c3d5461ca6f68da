//! No heap allocation per step of a chain plant (N = 7, the serial-chain dynamics in RK4, with a
//! built-in actuator fault and an input fault inside the counted window) and of the 3-link plant.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_plant::fault::FaultKind;
use manipulator_plant::{ArmPlant, ChainPlant, Plant, PlantArm, SAMPLE_TIME};

#[path = "../../../tests/common/counting_alloc.rs"]
mod counting_alloc;
use counting_alloc::allocations;

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

/// Allocations of 2000 steps of `plant` (a fault at 0.5 s, an input fault from 1 s).
fn allocations_of_steps<const N: usize, P: PlantArm<N>>(mut plant: ArmPlant<N, P>) -> u64 {
    plant.p.fault.kind = FaultKind::Actuator;
    plant.p.fault.joint = N;
    plant.p.fault.time = 0.5;
    plant.p.fault.value = 1.0;
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    plant.initialize(0.0, &mut log).expect("initializes");
    let before = allocations();
    for k in 0..2000 {
        if k == 1000 {
            plant.set_dtau_input([0.5; N]);
        }
        plant
            .step(k as f64 * SAMPLE_TIME, SAMPLE_TIME, &mut log)
            .expect("steps");
    }
    allocations() - before
}

#[test]
fn plant_steps_allocate_nothing() {
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let ctx = InstanceContext::default();
    assert_eq!(allocations_of_steps(ChainPlant::<7>::new(&ctx)), 0);
    assert_eq!(allocations_of_steps(Plant::new(&ctx)), 0);
}
