//! `st_velocity_cutoff` (beyond the paper): the super-twisting UIO evaluates n̂ at χ̂2 + z̄1
//! instead of χ̂2. With q̄ held over the 1 ms sample, z2 = α sign e1 holds a large B⁻¹Δτ only by
//! a lopsided duty cycle of sign e1; z1 = λ √|e1| sign e1 then has a mean, χ̂2 sits off q̇ by it,
//! and n̂'s Coulomb term F_c tanh(χ̂2 / 0.01) is read at a velocity the arm does not have. Δτ̂
//! of a fault on an arm at rest then misses it by about F_c.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Kind, Logger, Model};
use manipulator_fd::fmu::ManipulatorFd;
use manipulator_plant::Plant;
use manipulator_plant::fault::FaultKind;

#[path = "../../../tests/common/deadline.rs"]
mod deadline;

const T_FAULT: f64 = 3.0;
const T_END: f64 = 8.0;
const DTAU_3: f64 = -2.0;

/// The mean of Δτ̂₃ over the last second: the default plant held at rest (q_amp = 0, the FD's
/// nominal model is the plant's), its default sensor noise, an actuator-3 step of −2 N·m at
/// 3 s, run to 8 s; the FD with the super-twisting refinements `commission` writes and the given
/// `st_velocity_cutoff` and `st_coulomb_v_hat`, set through its variable table as an importer
/// does.
fn dtau_hat_3_at_rest(velocity_cutoff: f64, coulomb_v_hat: bool) -> f64 {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let ctx = InstanceContext::default();
    let mut plant = Plant::new(&ctx);
    plant.p.q_amp = [0.0; 3];
    plant.p.fault.kind = FaultKind::Actuator;
    plant.p.fault.joint = 3;
    plant.p.fault.value = DTAU_3;
    plant.p.fault.time = T_FAULT;
    plant.initialize(0.0, &mut log).unwrap();

    let vars = ManipulatorFd::variables();
    let var = |name: &str| vars.iter().find(|v| v.name == name).expect(name);
    let set_real = |fd: &mut ManipulatorFd, name: &str, x: f64| match var(name).kind {
        Kind::Real { set: Some(set), .. } => set(fd, var(name).index, x),
        _ => panic!("{name} is not a settable Real"),
    };
    let set_bool = |fd: &mut ManipulatorFd, name: &str, x: bool| match var(name).kind {
        Kind::Boolean { set: Some(set), .. } => set(fd, var(name).index, x),
        _ => panic!("{name} is not a settable Boolean"),
    };
    let mut fd = ManipulatorFd::new(&ctx);
    set_bool(&mut fd, "st_extrapolate_q", true);
    set_bool(&mut fd, "st_coulomb_v_hat", coulomb_v_hat);
    set_real(&mut fd, "st_chatter_cutoff", 30.0);
    set_real(&mut fd, "st_velocity_cutoff", velocity_cutoff);
    fd.set_inputs((*plant.tau()).into(), (*plant.q_meas()).into());
    fd.initialize(0.0, &mut log).unwrap();
    let p = fd.diagnoser().unwrap().params();
    assert_eq!(p.velocity_cutoff(), velocity_cutoff, "law 1 is the default");
    assert_eq!(p.coulomb_at_v_hat(), coulomb_v_hat);

    let (mut sum, mut n) = (0.0, 0);
    for k in 0..(T_END / 1e-3).round() as usize {
        let t = k as f64 * 1e-3;
        fd.set_inputs((*plant.tau()).into(), (*plant.q_meas()).into());
        let h = fd.fixed_step();
        for i in 0..(1e-3 / h).round() as usize {
            fd.step(t + i as f64 * h, h, &mut log).unwrap();
        }
        plant.step(t, 1e-3, &mut log).unwrap();
        if t >= T_END - 1.0 {
            sum += fd.diagnoser().unwrap().dtau_hat()[2];
            n += 1;
        }
    }
    sum / f64::from(n)
}

#[test]
fn the_super_twisting_estimate_of_a_fault_at_rest_is_not_biased_by_the_friction() {
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let plain = dtau_hat_3_at_rest(0.0, false);
    let corrected = dtau_hat_3_at_rest(0.2, false);
    let error = |x: f64| (x - DTAU_3).abs() / DTAU_3.abs();
    println!(
        "actuator-3 step of {DTAU_3} N·m at rest: mean Δτ̂₃ over the last second {plain:.3} \
         (error {:.1} %) with n̂ at χ̂2, {corrected:.3} (error {:.1} %) at χ̂2 + z̄1",
        100.0 * error(plain),
        100.0 * error(corrected)
    );
    // Measured: 25.8 % off at χ̂2 (about F_c3 = 0.5 N·m of a 2 N·m step); at χ̂2 + z̄1 with the
    // 0.2 Hz that `commission` writes (time constant 0.8 s), 0.4 % over the fifth second after
    // the onset (3.4 % over the third). Issue 13's 5 % must hold with the refinement, and the
    // test fails if it is off.
    assert!(error(plain) > 0.15, "{plain}");
    assert!(error(corrected) < 0.05, "{corrected}");
}

/// `st_coulomb_v_hat` (beyond the paper): the Coulomb term at the differentiator's velocity,
/// which no injection of the UIO biases, takes the same bias out without z̄1.
#[test]
fn the_coulomb_term_at_the_differentiators_velocity_takes_the_bias_out_too() {
    let _bound = deadline::bound(std::time::Duration::from_secs(300));
    let at_v_hat = dtau_hat_3_at_rest(0.0, true);
    let both = dtau_hat_3_at_rest(0.5, true);
    let error = |x: f64| (x - DTAU_3).abs() / DTAU_3.abs();
    println!(
        "actuator-3 step of {DTAU_3} N·m at rest, Coulomb term at v̂: mean Δτ̂₃ over the last \
         second {at_v_hat:.3} (error {:.1} %), with z̄1 at 0.5 Hz too {both:.3} (error {:.1} %)",
        100.0 * error(at_v_hat),
        100.0 * error(both)
    );
    assert!(error(at_v_hat) < 0.05, "{at_v_hat}");
    assert!(error(both) < 0.05, "{both}");
}
