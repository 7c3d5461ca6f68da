//! Tests of the whole diagnoser on the coupled test manipulator.
use super::*;
use crate::differentiator::DiffOrder;
use crate::filter::FilterCoefficients;
use crate::filter::{TS, VectorFilter};
use crate::gos::LocalFeedback;
use crate::laws::{Law, LawGains};
use crate::params::{
    ActuatorEstimatorParams, ActuatorObserver, Discretisation, LatchParams, MomentumParams,
    PaperParams, SensorEvidence, ThresholdParams, UioOptions,
};
use crate::residuals::{Activity, ThresholdMode, observer_activity};
use crate::test_models::{Coupled3, DoubleIntegrator, rk4_step};
use nalgebra::Vector3;
use robot::math;

/// The faults (Δτ, Δq) acting at time t.
type FaultFn = fn(f64) -> (Vector3<f64>, Vector3<f64>);

const T_ON: f64 = 2.0;

fn no_fault(_t: f64) -> (Vector3<f64>, Vector3<f64>) {
    (Vector3::zeros(), Vector3::zeros())
}

/// Abrupt Δτ_2 = −20 N m (joint 2, index 1) from T_ON: the paper's second experiment.
fn actuator_2_fault(t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let on = if t >= T_ON { 1.0 } else { 0.0 };
    (Vector3::new(0.0, -20.0 * on, 0.0), Vector3::zeros())
}

/// Step Δq_1 = 0.2 rad on sensor 1 (index 0) from T_ON.
fn sensor_1_fault(t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let on = if t >= T_ON { 1.0 } else { 0.0 };
    (Vector3::zeros(), Vector3::new(0.2 * on, 0.0, 0.0))
}

/// The nominal torque: a smooth excitation of all three joints.
fn tau_nominal(t: f64) -> Vector3<f64> {
    Vector3::new(
        5.0 * math::sin(1.3 * t),
        3.0 * math::sin(0.7 * t + 1.0),
        2.0 * math::sin(2.0 * t),
    )
}

/// Test parameters for the coupled test manipulator (exact model, no noise). α exceeds the
/// largest unknown acceleration of the tests, |B⁻¹ Δτ| ≈ 15 rad/s² for Δτ_2 = −20 N m.
/// Thresholds: fault-free maxima after t_settle (measured, see `Outcome`) are ≤ 0.65 N m
/// for Δτ̂ and ≤ 0.8 rad/s² for ρ̃; T_τ = 3 and T_q = 1.5 leave a margin of about 2–5×.
fn test_params(law: Law, h: f64) -> FdParams<3> {
    FdParams {
        paper: PaperParams {
            law,
            gains: LawGains {
                lambda: Vector3::new(8.0, 9.0, 8.0),
                alpha: Vector3::new(20.0, 30.0, 20.0),
                u_m: Vector3::new(1000.0, 1000.0, 1000.0),
                alpha_star: 1.0,
                beta: 10.0,
                z_max: Vector3::new(25.0, 25.0, 25.0),
            },
            local: LocalFeedback { kp: 4.0, kd: 4.0 },
            diff_order: DiffOrder::Second,
            diff_l: 100.0,
            filter: FilterCoefficients::default(),
        },
        discretisation: Discretisation { h },
        actuator: ActuatorEstimatorParams {
            observer: ActuatorObserver::Uio,
            uio: UioOptions::PAPER,
            momentum: MomentumParams {
                k_o: Vector3::new(20.0, 20.0, 20.0),
                filter: false,
            },
        },
        thresholds: ThresholdParams {
            t_tau: Vector3::new(3.0, 3.0, 3.0),
            mode: ThresholdMode::Fixed,
            c_g: Vector3::zeros(),
            c_b: Vector3::zeros(),
            t_rev: Vector3::zeros(),
            v_rev: 0.05,
            t_q: Vector3::new(1.5, 1.5, 1.5),
            c_q_rev: Vector3::zeros(),
        },
        evidence: SensorEvidence {
            t_jump: Vector3::new(3e-3, 3e-3, 3e-3),
            t_kink: Vector3::new(1e-4, 1e-4, 1e-4),
            v_stick: 0.0,
        },
        latch: LatchParams {
            t_settle: 1.0,
            t_confirm: 0.01,
            t_window: 0.3,
            t_persist: 0.1,
            t_replace: 0.7,
            t_kink_memory: 1.0,
            actuator_faults_only: false,
        },
    }
}

/// `test_params` with the UIO options `uio`.
fn with_uio(law: Law, uio: UioOptions) -> FdParams<3> {
    let mut p = test_params(law, 2.5e-4);
    p.actuator.uio = uio;
    p
}

/// Plant (RK4, τ + Δτ held over each 1 ms communication step) and diagnoser (Ts / h
/// internal steps per communication step, τ and q̄ = q + Δq held) in co-simulation.
struct Sim<R: Manipulator<3>> {
    plant: R,
    faults: FaultFn,
    q: Vector3<f64>,
    qd: Vector3<f64>,
    /// Communication steps done.
    k: usize,
    fd: Diagnoser<3, R>,
    events: Vec<Event<3>>,
    /// max_k |Δτ̂_k − Δτ_k| over the last 0.5 s before the end of `advance`.
    dtau_err_end: f64,
    /// Fault-free maxima (after t_settle, before T_ON) of |Δτ̂| and of |ρ̃_k^(i)|, k ≠ i.
    fault_free_dtau: f64,
    fault_free_rho: f64,
}

impl<R: Manipulator<3> + Clone + Serialize + DeserializeOwned> Sim<R> {
    /// The plant starts moving (q̇(0) ≠ 0) while the observers start at χ̂2 = 0: a real
    /// start error, as the FMU will see.
    fn new(plant: R, params: FdParams<3>, faults: FaultFn) -> Self {
        let (q, qd) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.5, -0.3, 0.2));
        Self {
            fd: Diagnoser::new(plant.clone(), params, &q, 0.0).unwrap(),
            plant,
            faults,
            q,
            qd,
            k: 0,
            events: Vec::new(),
            dtau_err_end: 0.0,
            fault_free_dtau: 0.0,
            fault_free_rho: 0.0,
        }
    }

    fn advance(&mut self, t_end: f64) -> &mut Self {
        let (m, h, t_settle) = (
            self.fd.clock.substeps,
            self.fd.params.discretisation.h,
            self.fd.params.latch.t_settle,
        );
        self.dtau_err_end = 0.0;
        while (self.k as f64 * TS) < t_end - 0.5 * TS {
            let t = self.k as f64 * TS;
            let (dtau, dq) = (self.faults)(t);
            let tau = tau_nominal(t);
            let q_meas = self.q + dq;
            for s in 0..m {
                self.events
                    .extend(self.fd.step(t + f64::from(s) * h, &tau, &q_meas));
            }
            (self.q, self.qd) = rk4_step(&self.plant, &self.q, &self.qd, t, TS, 4, |_| tau + dtau);
            self.k += 1;
            let t_now = t + TS;
            if t_now >= t_settle && t_now < T_ON {
                self.fault_free_dtau = self.fault_free_dtau.max(self.fd.dtau_hat().amax());
                let rho = self.fd.rho_filtered();
                for i in 0..3 {
                    for kk in (0..3).filter(|&kk| kk != i) {
                        self.fault_free_rho = self.fault_free_rho.max(rho[(kk, i)].abs());
                    }
                }
            }
            if t_now > t_end - 0.5 {
                self.dtau_err_end = self.dtau_err_end.max((self.fd.dtau_hat() - dtau).amax());
            }
        }
        self
    }
}

fn run<R>(plant: R, params: FdParams<3>, faults: FaultFn, t_end: f64) -> Sim<R>
where
    R: Manipulator<3> + Clone + Serialize + DeserializeOwned,
{
    let mut sim = Sim::new(plant, params, faults);
    sim.advance(t_end);
    sim
}

fn activity_of<R: Manipulator<3>>(fd: &Diagnoser<3, R>, i: usize) -> Activity {
    observer_activity(
        i,
        &fd.rho_filtered().column(i).into_owned(),
        &fd.params().thresholds.t_q,
    )
}

/// Every event after the fault, and the first of them a detection at most `delay` after it.
fn assert_no_false_alarm(events: &[Event<3>], delay: f64) {
    let t_first = match events.first() {
        Some(Event::Detected { t, .. } | Event::Isolated { t, .. }) => *t,
        None => panic!("no detection"),
    };
    assert!(
        (T_ON..T_ON + delay).contains(&t_first),
        "first event at {t_first}: {events:?}"
    );
}

#[test]
fn actuator_fault_on_joint_2_is_identified_and_isolated() {
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for h in [1e-3, 2.5e-4] {
            let o = run(
                Coupled3::default(),
                test_params(law, h),
                actuator_2_fault,
                5.0,
            );
            let latch = o.fd.latch().expect("a latched fault");
            println!(
                "actuator 2 fault, {law:?}, h = {h}: max |Δτ̂ − Δτ| in the last 0.5 s = \
                 {:.3} N m ({:.1} %), fault-free max |Δτ̂| = {:.3}, max |ρ̃| = {:.3}; \
                 detected at {:.3} s, isolated at {:.3} s",
                o.dtau_err_end,
                o.dtau_err_end / 20.0 * 100.0,
                o.fault_free_dtau,
                o.fault_free_rho,
                latch.t_fault,
                latch.t_isolated,
            );
            for e in &o.events {
                println!("   {e:?}");
            }
            // Identification (14) within 10 % of the 20 N m fault.
            assert!(o.dtau_err_end < 2.0, "{law:?} h {h}: {}", o.dtau_err_end);
            assert_eq!(o.fd.r_tau(), &[false, true, false], "{law:?} h {h}");
            assert_eq!(o.fd.isolation(), Isolation::Actuator(1));
            assert_eq!(latch.isolation, Isolation::Actuator(1));
            assert_eq!(o.fd.fault_code(), 2);
            assert_eq!(o.fd.t_fault(), latch.t_fault);
            // Detected within 50 ms (the filter's rise to T_τ / |Δτ| = 15 % takes ~25 ms).
            assert!(
                (T_ON..T_ON + 0.05).contains(&latch.t_fault),
                "{}",
                latch.t_fault
            );
            assert!(o.fault_free_dtau < 3.0 && o.fault_free_rho < 1.5);
            assert_no_false_alarm(&o.events, 0.05);
            // The last event is the isolation, with its code and estimate.
            match o.events.last() {
                Some(Event::Isolated { code, dtau_hat, .. }) => {
                    assert_eq!(*code, 2);
                    assert!(dtau_hat[1] < -3.0);
                }
                other => panic!("{other:?}"),
            }
            // Coupling: every GOS observer sees the fault (B⁻¹ spreads Δτ_2 over all
            // accelerations), so no r_q — the actuator row is the only fit.
            for i in 0..3 {
                assert_eq!(activity_of(&o.fd, i), Activity::Active, "observer {i}");
            }
        }
    }
}

/// `st_extrapolate_q` and `st_chatter_cutoff` on the super-twisting UIO (exact model, no
/// noise): the fault-free floor of Δτ̂ drops from 0.42 to 0.009 N m and its error on the
/// fault from 0.58 to 0.12 N m (measured); with the suboptimal law they change nothing
/// (they act with law 1 only).
#[test]
fn super_twisting_sampling_refinements_lower_the_floor_of_dtau_hat() {
    let refined = |law| {
        with_uio(
            law,
            UioOptions {
                st_extrapolate_q: true,
                st_chatter_cutoff: 30.0,
                ..UioOptions::PAPER
            },
        )
    };
    let fault_run = |params| run(Coupled3::default(), params, actuator_2_fault, 5.0);
    let plain = fault_run(test_params(Law::SuperTwisting, 2.5e-4));
    let better = fault_run(refined(Law::SuperTwisting));
    println!(
        "super-twisting, fault-free max |Δτ̂| {:.3} -> {:.3} N m, max |Δτ̂ − Δτ| over the \
         last 0.5 s {:.3} -> {:.3} N m",
        plain.fault_free_dtau, better.fault_free_dtau, plain.dtau_err_end, better.dtau_err_end
    );
    assert!(better.fault_free_dtau < 0.5 * plain.fault_free_dtau);
    assert!(better.dtau_err_end < 0.5 * plain.dtau_err_end);
    assert_eq!(better.fd.fault_code(), 2);
    let so = fault_run(test_params(Law::Suboptimal, 2.5e-4));
    let so_refined = fault_run(refined(Law::Suboptimal));
    assert_eq!(so.fd.dtau_hat(), so_refined.fd.dtau_hat());
    assert_eq!(so.fd.rho_filtered(), so_refined.fd.rho_filtered());
}

/// `so_chatter_cutoff` on the suboptimal UIO (exact model, no noise): the pre-filter takes
/// the wander of B z2 out of Δτ̂, its fault-free floor from 0.090 to 0.045 N m and its error
/// on the fault from 0.067 to 0.033 N m (measured); with super-twisting it changes nothing
/// (it acts with law 2 only).
#[test]
fn the_suboptimal_chatter_prefilter_lowers_the_floor_of_dtau_hat() {
    let refined = |law| {
        with_uio(
            law,
            UioOptions {
                so_chatter_cutoff: 15.0,
                ..UioOptions::PAPER
            },
        )
    };
    let fault_run = |params| run(Coupled3::default(), params, actuator_2_fault, 5.0);
    let plain = fault_run(test_params(Law::Suboptimal, 2.5e-4));
    let better = fault_run(refined(Law::Suboptimal));
    println!(
        "suboptimal, fault-free max |Δτ̂| {:.3} -> {:.3} N m, max |Δτ̂ − Δτ| over the last \
         0.5 s {:.3} -> {:.3} N m",
        plain.fault_free_dtau, better.fault_free_dtau, plain.dtau_err_end, better.dtau_err_end
    );
    assert!(better.fault_free_dtau < 0.8 * plain.fault_free_dtau);
    assert!(better.dtau_err_end < plain.dtau_err_end);
    assert_eq!(better.fd.fault_code(), 2);
    let st = fault_run(test_params(Law::SuperTwisting, 2.5e-4));
    let st_refined = fault_run(refined(Law::SuperTwisting));
    assert_eq!(st.fd.dtau_hat(), st_refined.fd.dtau_hat());
    assert_eq!(st.fd.rho_filtered(), st_refined.fd.rho_filtered());
}

/// `st_velocity_cutoff` acts with law 1 only, and switched off while running it leaves n̂
/// at χ̂2 again (z̄1 cleared, not frozen where it was).
#[test]
fn the_friction_velocity_acts_with_super_twisting_only_and_switches_off_cleanly() {
    let with_cutoff = |law| {
        with_uio(
            law,
            UioOptions {
                st_velocity_cutoff: 0.2,
                ..UioOptions::PAPER
            },
        )
    };
    let fault_run = |params| run(Coupled3::default(), params, actuator_2_fault, 5.0);
    let so = fault_run(test_params(Law::Suboptimal, 2.5e-4));
    let so_cutoff = fault_run(with_cutoff(Law::Suboptimal));
    assert_eq!(so.fd.dtau_hat(), so_cutoff.fd.dtau_hat());
    let mut st = fault_run(with_cutoff(Law::SuperTwisting)).fd;
    let uio = st.uio().unwrap();
    assert_ne!(uio.velocity(), *uio.chi2(), "z̄1 is 0 after 3 s of a fault");
    st.set_params(test_params(Law::SuperTwisting, 2.5e-4))
        .unwrap();
    let uio = st.uio().unwrap();
    assert_eq!(uio.velocity(), *uio.chi2());
}

/// The momentum observer in place of the UIO (`actuator_observer = 2`), r with and without
/// the filter (12): the same fault, code and detection as with the UIO; with the exact
/// model, Δτ̂ settles on the step.
#[test]
fn momentum_observer_identifies_and_isolates_the_actuator_fault() {
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for filtered in [false, true] {
            let mut p = test_params(law, 2.5e-4);
            p.actuator.observer = ActuatorObserver::Momentum;
            p.actuator.momentum.filter = filtered;
            let o = run(Coupled3::default(), p, actuator_2_fault, 5.0);
            let latch = o.fd.latch().expect("a latched fault");
            println!(
                "momentum observer, GOS {law:?}, filter (12) {filtered}: max |Δτ̂ − Δτ| in \
                 the last 0.5 s = {:.2e} N m, fault-free max |Δτ̂| = {:.2e}; detected at \
                 {:.3} s, code {}",
                o.dtau_err_end,
                o.fault_free_dtau,
                latch.t_fault,
                o.fd.fault_code()
            );
            assert!(o.fd.uio().is_none() && o.fd.momentum().is_some());
            // Exact model: within 0.5 % of the 20 N m step.
            assert!(o.dtau_err_end < 0.1, "{}", o.dtau_err_end);
            assert_eq!(o.fd.fault_code(), 2);
            // r itself would reach T_τ / |Δτ| = 15 % after −ln(0.85) / K_O = 8 ms, but
            // p = B v̂ follows the fault's acceleration step only as fast as the
            // differentiator's |v̈| ≤ L lets v̂ bend (measured 18–33 ms unfiltered).
            assert!(
                (T_ON..T_ON + 0.05).contains(&latch.t_fault),
                "{}",
                latch.t_fault
            );
            assert!(o.fault_free_dtau < 3.0);
            assert_no_false_alarm(&o.events, 0.05);
        }
    }
}

#[test]
fn sensor_fault_on_sensor_1_is_isolated_by_the_gos() {
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for h in [1e-3, 2.5e-4] {
            let o = run(
                Coupled3::default(),
                test_params(law, h),
                sensor_1_fault,
                5.0,
            );
            let latch = o.fd.latch().expect("a latched fault");
            println!(
                "sensor 1 fault, {law:?}, h = {h}: ρ̃ (column i = observer i) = {:.3?}, \
                 Δτ̂ = {:.3?}; detected at {:.3} s, isolated at {:.3} s",
                o.fd.rho_filtered().as_slice(),
                o.fd.dtau_hat().as_slice(),
                latch.t_fault,
                latch.t_isolated,
            );
            for e in &o.events {
                println!("   {e:?}");
            }
            // Table I, column 1: observer 1 (index 0) quiet, observers 2 and 3 active.
            assert_eq!(activity_of(&o.fd, 0), Activity::Quiet, "{law:?} h {h}");
            assert_eq!(activity_of(&o.fd, 1), Activity::Active);
            assert_eq!(activity_of(&o.fd, 2), Activity::Active);
            assert_eq!(o.fd.r_q(), &[true, false, false]);
            // The UIO sees the fault too: f̂ is evaluated at the wrong q̄, Δτ̂ → K Δq =
            // [8, −4, 2] N m. Two r_τ set (not a unit vector): only the sensor row fits.
            assert_eq!(o.fd.r_tau(), &[true, true, false]);
            assert_eq!(latch.isolation, Isolation::Sensor(0));
            assert_eq!(o.fd.fault_code(), 4);
            assert_no_false_alarm(&o.events, 0.05);
        }
    }
}

#[test]
fn a_sensor_step_on_a_double_integrator_leaves_only_a_transient() {
    // Physics: with f̂ independent of position, observers 2 and 3 follow the faulty q̄_1
    // with an acceleration burst and then need no injection at all: a constant Δq_1 is
    // invisible after the transient. The GOS needs f̂ to depend on the position of the
    // faulty joint (gravity in a robot, the spring K here) to isolate sensor faults.
    let plant = DoubleIntegrator::new([2.0, 1.5, 1.0]);
    let o = run(
        plant,
        test_params(Law::Suboptimal, 1e-3),
        sensor_1_fault,
        5.0,
    );
    let rho_max = (0..3)
        .flat_map(|i| (0..3).filter(move |&k| k != i).map(move |k| (k, i)))
        .map(|ki| o.fd.rho_filtered()[ki].abs())
        .fold(0.0, f64::max);
    println!("sensor 1 fault on a double integrator: max |ρ̃| at 5 s = {rho_max:.2e}");
    assert!(rho_max < 0.1 * 1.5, "{rho_max}");
    assert_eq!(o.fd.r_q(), &[false, false, false]);
    assert_eq!(o.fd.r_tau(), &[false, false, false]);
}

#[test]
fn several_actuator_faults_with_actuator_faults_only() {
    fn faults(t: f64) -> (Vector3<f64>, Vector3<f64>) {
        let mut dtau = Vector3::zeros();
        if t >= T_ON {
            dtau[0] = -10.0;
        }
        if t >= T_ON + 1.0 {
            dtau[2] = 8.0;
        }
        (dtau, Vector3::zeros())
    }
    let mut p = test_params(Law::Suboptimal, 1e-3);
    p.latch.actuator_faults_only = true;
    let o = run(Coupled3::default(), p.clone(), faults, 5.0);
    assert_eq!(o.fd.r_tau(), &[true, false, true]);
    assert_eq!(o.fd.isolation(), Isolation::SeveralActuators(0b101));
    assert_eq!(o.fd.fault_code(), 7);
    assert!(o.dtau_err_end < 1.0, "{}", o.dtau_err_end);
    // First actuator 1 was latched, then superseded by the larger set.
    let isolated: Vec<_> = o
        .events
        .iter()
        .filter_map(|e| match e {
            Event::Isolated { isolation, .. } => Some(*isolation),
            _ => None,
        })
        .collect();
    assert_eq!(
        isolated,
        [Isolation::Actuator(0), Isolation::SeveralActuators(0b101)]
    );
    // Without the hypothesis, two r_τ fit no row of Table II.
    p.latch.actuator_faults_only = false;
    let o = run(Coupled3::default(), p, faults, 5.0);
    assert_eq!(o.fd.isolation(), Isolation::Unknown);
}

#[test]
fn no_fault_no_event_and_residuals_held_during_settling() {
    let p = test_params(Law::SuperTwisting, 1e-3);
    let o = run(Coupled3::default(), p.clone(), no_fault, 3.0);
    assert!(o.events.is_empty(), "{:?}", o.events);
    assert_eq!(o.fd.fault_code(), 0);
    assert_eq!(o.fd.t_fault(), -1.0);
    assert_eq!(o.fd.latch(), None);
    assert!((o.fd.time() - 3.0).abs() < 1e-9);
    // Without the settling time the start transient (observers started with χ̂2 = 0 while
    // the plant moves, filters from rest) raises residuals: that is what t_settle is for.
    let mut p0 = p;
    p0.latch.t_settle = 0.0;
    let o = run(Coupled3::default(), p0, no_fault, 3.0);
    assert!(
        matches!(o.events.first(), Some(Event::Detected { t, .. }) if *t < 0.5),
        "{:?}",
        o.events
    );
}

/// A sensor-3 ramp of 0.5 rad/s from 10 ms before t_settle = 1 s: q̄_3's slope steps there.
fn ramp_before_settling(t: f64) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::zeros(),
        Vector3::new(0.0, 0.0, 0.5 * (t - 0.99).max(0.0)),
    )
}

#[test]
fn a_kink_whose_centre_lies_before_t_settle_is_not_evaluated() {
    // Decided WA samples after its centre, the kink at 0.99 s would be raised at 1.015 s,
    // after t_settle, from a window that straddles the settling.
    let p = test_params(Law::SuperTwisting, 1e-3);
    let mut sim = Sim::new(Coupled3::default(), p, ramp_before_settling);
    let mut raised = Vec::new();
    while sim.fd.time() < 1.2 - 0.5 * TS {
        let t = sim.fd.time();
        sim.advance(t + TS);
        if sim.fd.q_kink()[2] {
            raised.push(sim.fd.time());
        }
    }
    assert!(raised.is_empty(), "kink of q̄_3 raised at {raised:?}");
    // The same ramp from 1.1 s, its centre after t_settle, is a kink.
    fn ramp_after_settling(t: f64) -> (Vector3<f64>, Vector3<f64>) {
        (
            Vector3::zeros(),
            Vector3::new(0.0, 0.0, 0.5 * (t - 1.1).max(0.0)),
        )
    }
    let p = test_params(Law::SuperTwisting, 1e-3);
    let mut sim = Sim::new(Coupled3::default(), p, ramp_after_settling);
    let mut first = None;
    while first.is_none() && sim.fd.time() < 1.3 {
        let t = sim.fd.time();
        sim.advance(t + TS);
        if sim.fd.q_kink()[2] {
            first = Some(sim.fd.time());
        }
    }
    let first = first.expect("the ramp from 1.1 s kinks q̄_3");
    assert!((1.1..1.1 + 0.04).contains(&first), "kink raised at {first}");
}

#[test]
fn reset_diagnosis_clears_the_latch_only() {
    let mut sim = run(
        Coupled3::default(),
        test_params(Law::Suboptimal, 1e-3),
        actuator_2_fault,
        3.0,
    );
    assert_eq!(sim.fd.fault_code(), 2);
    let (q_hat, dtau) = (*sim.fd.q_hat(), *sim.fd.dtau_hat());
    sim.fd.reset_diagnosis();
    assert_eq!(sim.fd.fault_code(), 0);
    assert_eq!(sim.fd.t_fault(), -1.0);
    assert_eq!(sim.fd.latch(), None);
    assert_eq!((*sim.fd.q_hat(), *sim.fd.dtau_hat()), (q_hat, dtau));
    // The fault is still there: the next sample starts a new episode (a detection) and
    // a new isolation window; its row, actuator 2, unanimous, is latched again once the
    // episode is older than t_persist (these parameters' 0.1 s: the flag at 3.001, the
    // latch at 3.101).
    let n = sim.events.len();
    sim.advance(3.4);
    let new = &sim.events[n..];
    assert!(
        matches!(new[0], Event::Detected { t, .. } if (t - 3.001).abs() < 1e-9),
        "{new:?}"
    );
    assert!(
        matches!(new[1], Event::Isolated { code: 2, t, .. } if (t - 3.101).abs() < 1e-9),
        "{new:?}"
    );
    assert_eq!(new.len(), 2);
    assert_eq!(sim.fd.fault_code(), 2);
    assert!(
        (sim.fd.t_fault() - 3.001).abs() < 1e-9,
        "{}",
        sim.fd.t_fault()
    );
}

#[test]
fn snapshot_continues_bit_identically() {
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        let plant = Coupled3::default();
        let mut p = test_params(law, 2.5e-4);
        p.latch.t_settle = 0.2;
        let (mut q, mut qd) = (Vector3::new(0.1, -0.2, 0.3), Vector3::zeros());
        let mut a = Diagnoser::new(plant.clone(), p, &q, 0.0).unwrap();
        let mut b = None;
        for k in 0..3000 {
            let t = k as f64 * TS;
            if k == 1500 {
                // Mid-run, mid-fault-transient would be at 2 s; here: mid-run, 0.5 s
                // before the fault, so the copy goes through detection and isolation.
                b = Some(a.clone());
            }
            let (dtau, dq) = if t >= 2.0 {
                (Vector3::new(0.0, -20.0, 0.0), Vector3::zeros())
            } else {
                (Vector3::zeros(), Vector3::zeros())
            };
            let tau = tau_nominal(t);
            let q_meas = q + dq;
            for s in 0..4 {
                let ts = t + s as f64 * 2.5e-4;
                let ea = a.step(ts, &tau, &q_meas);
                if let Some(b) = b.as_mut() {
                    let eb = b.step(ts, &tau, &q_meas);
                    assert_eq!(format!("{ea:?}"), format!("{eb:?}"));
                    let bits = |d: &Diagnoser<3, Coupled3>| {
                        let mut v: Vec<u64> = Vec::new();
                        for x in d
                            .dtau_hat()
                            .iter()
                            .chain(d.rho_filtered().iter())
                            .chain(d.q_hat().iter())
                            .chain(d.qd_hat().iter())
                            .chain(d.raw_dtau_hat().iter())
                            .chain(d.rho().iter())
                            .chain(d.v_hat().iter())
                        {
                            v.push(x.to_bits());
                        }
                        v.push(d.t_fault().to_bits());
                        v.push(d.fault_code() as u64);
                        v
                    };
                    assert_eq!(bits(&a), bits(b), "{law:?} at t = {ts}");
                    assert_eq!((a.r_tau(), a.r_q()), (b.r_tau(), b.r_q()));
                }
            }
            (q, qd) = rk4_step(&plant, &q, &qd, t, TS, 4, |_| tau + dtau);
        }
        assert_eq!(a.fault_code(), 2);
    }
}

#[test]
fn configuration_thresholds_follow_the_gravity_torque() {
    // The arm moves on τ alone (no fault); the threshold is T_τ + F * (c_g |g(q̄)|), and q̄
    // is held over each sample, so its per-sample mean is |g| at the sample's q̄.
    let plant = Coupled3::default();
    let c_g = Vector3::new(0.5, 1.0, 2.0);
    let make = |mode| {
        let mut p = test_params(Law::Suboptimal, 2.5e-4);
        p.thresholds.mode = mode;
        p.thresholds.c_g = c_g;
        p.latch.t_settle = 0.1;
        p
    };
    let (mut q, mut qd) = (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.5, -0.3, 0.2));
    let mut fixed = Diagnoser::new(plant.clone(), make(ThresholdMode::Fixed), &q, 0.0).unwrap();
    let p = make(ThresholdMode::Configuration);
    let t_tau = p.thresholds.t_tau;
    let mut conf = Diagnoser::new(plant.clone(), p, &q, 0.0).unwrap();
    let mut reference = VectorFilter::<3>::new(FilterCoefficients::default());
    let mut largest: f64 = 0.0;
    for k in 0..2000 {
        let t = k as f64 * TS;
        let tau = tau_nominal(t);
        for s in 0..4 {
            fixed.step(t + s as f64 * 2.5e-4, &tau, &q);
            conf.step(t + s as f64 * 2.5e-4, &tau, &q);
        }
        let expected = t_tau + reference.step(&plant.gravity(&q).abs().component_mul(&c_g));
        let got = conf.t_tau_eff();
        assert!(
            (got - expected).amax() <= 1e-12,
            "t = {t}: {got:?} vs {expected:?}"
        );
        largest = largest.max((got - t_tau).amax());
        // Mode 1 is T_τ itself, and the mode changes nothing else.
        assert_eq!(fixed.t_tau_eff(), &t_tau);
        assert_eq!(fixed.dtau_hat(), conf.dtau_hat());
        (q, qd) = rk4_step(&plant, &q, &qd, t, TS, 4, |_| tau);
    }
    assert!(largest > 1.0, "the bound moved the threshold: {largest}");
}

#[test]
fn the_reversal_allowance_of_t_q_is_the_filtered_bound_and_off_at_zero() {
    // T_q,eff = T_q + F * (c_q |v̇̂| exp(−|v̂|/v_rev)), one step per sample; with c_q = 0 it
    // is T_q and the injections are the same (the paper's r_q).
    let plant = Coupled3::default();
    let c_q = Vector3::new(0.5, 1.0, 2.0);
    let make = |c_q_rev| {
        let mut p = test_params(Law::Suboptimal, TS);
        p.thresholds.c_q_rev = c_q_rev;
        p.latch.t_settle = 0.1;
        p
    };
    let (mut q, mut qd): (Vector3<f64>, Vector3<f64>) =
        (Vector3::new(0.1, -0.2, 0.3), Vector3::new(0.5, -0.3, 0.2));
    let mut off = Diagnoser::new(plant.clone(), make(Vector3::zeros()), &q, 0.0).unwrap();
    let p = make(c_q);
    let (t_q, v_rev) = (p.thresholds.t_q, p.thresholds.v_rev);
    let mut on = Diagnoser::new(plant.clone(), p, &q, 0.0).unwrap();
    let mut reference = VectorFilter::<3>::new(FilterCoefficients::default());
    let mut largest: f64 = 0.0;
    for k in 0..3000 {
        let t = k as f64 * TS;
        let tau = tau_nominal(t);
        off.step(t, &tau, &q);
        on.step(t, &tau, &q);
        let (v, a) = (on.v_hat(), on.acceleration_hat());
        let raw = Vector3::from_fn(|j, _| c_q[j] * a[j].abs() * math::exp(-v[j].abs() / v_rev));
        let expected = t_q + reference.step(&raw);
        let got = on.t_q_eff();
        assert!(
            (got - expected).amax() <= 1e-12,
            "t = {t}: {got:?} vs {expected:?}"
        );
        assert_eq!(off.t_q_eff(), &t_q);
        assert_eq!(off.rho_filtered(), on.rho_filtered());
        largest = largest.max((got - t_q).amax());
        (q, qd) = rk4_step(&plant, &q, &qd, t, TS, 4, |_| tau);
    }
    assert!(
        largest > 0.1,
        "the allowance moved the threshold: {largest}"
    );
    let mut p = make(c_q);
    p.paper.diff_order = DiffOrder::First;
    assert_eq!(p.validate().unwrap_err().name, "c_q_rev");
}

#[test]
fn diagnoser_state_is_serde() {
    fn is_serde<T: Serialize + DeserializeOwned + Clone>() {}
    is_serde::<Diagnoser<3, Coupled3>>();
    is_serde::<Diagnoser<6, DoubleIntegrator<6>>>();
}

#[test]
fn new_validates_and_set_params_keeps_structure() {
    let q0 = Vector3::zeros();
    let bad = test_params(Law::SuperTwisting, 3e-4);
    let e = Diagnoser::new(Coupled3::default(), bad, &q0, 0.0).unwrap_err();
    assert_eq!(e.name, "h");
    let mut p = test_params(Law::SuperTwisting, 1e-3);
    let mut fd = Diagnoser::new(Coupled3::default(), p.clone(), &q0, 0.0).unwrap();
    p.thresholds.t_tau[1] = 7.0;
    p.paper.diff_l = 50.0;
    assert_eq!(fd.set_params(p.clone()), Ok(()));
    assert_eq!(fd.params().thresholds.t_tau[1], 7.0);
    p.paper.law = Law::Suboptimal;
    assert_eq!(fd.set_params(p.clone()).unwrap_err().name, "law");
    p.paper.law = Law::SuperTwisting;
    p.discretisation.h = 5e-4;
    assert_eq!(fd.set_params(p.clone()).unwrap_err().name, "h");
    p.discretisation.h = 1e-3;
    p.actuator.observer = ActuatorObserver::Momentum;
    let e = fd.set_params(p.clone()).unwrap_err();
    assert_eq!((e.name, e.value), ("actuator_observer", 2.0));
    p.actuator.observer = ActuatorObserver::Uio;
    p.actuator.momentum.k_o[0] = 50.0;
    assert_eq!(fd.set_params(p.clone()), Ok(()));
    p.thresholds.t_q[2] = -1.0;
    assert_eq!(fd.set_params(p).unwrap_err().name, "t_q");
    assert_eq!(fd.params().thresholds.t_q[2], 1.5);
}

/// The whole state as text: Debug prints every f64 so that it reads back to the same bits,
/// so equal texts are an equal state.
fn state_bytes<R: Manipulator<3> + std::fmt::Debug>(fd: &Diagnoser<3, R>) -> String {
    format!("{fd:?}")
}

/// The coupled test run with its diagnoser created from q̄ = 0 (the plant starts elsewhere).
fn started_from_zeros(law: Law, faults: FaultFn) -> Sim<Coupled3> {
    let mut sim = Sim::new(Coupled3::default(), test_params(law, 1e-3), faults);
    sim.fd = Diagnoser::new(
        Coupled3::default(),
        test_params(law, 1e-3),
        &Vector3::zeros(),
        0.0,
    )
    .unwrap();
    sim
}

#[test]
fn the_start_does_not_depend_on_the_q_bar_given_at_creation() {
    // An importer that initializes the FD from zeros (or leaves its start values) and one
    // that gives it the plant's initial outputs: the first stepped q̄, 0.3 rad from the
    // zeros, restarts it from the plant's.
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for faults in [actuator_2_fault as FaultFn, sensor_1_fault, no_fault] {
            let given = run(Coupled3::default(), test_params(law, 1e-3), faults, 4.0);
            let mut zeros = started_from_zeros(law, faults);
            zeros.advance(4.0);
            assert_eq!(state_bytes(&given.fd), state_bytes(&zeros.fd), "{law:?}");
            assert_eq!(given.events, zeros.events, "{law:?}");
        }
    }
}

#[test]
fn one_step_on_unconnected_inputs_restarts_the_observers() {
    // FMPy's SSP runner steps the FD once on zeros before the first connected values: the
    // jump of q̄ in the settling time restarts it, one step later than a master that
    // connects first; the diagnosis is the same.
    for law in [Law::SuperTwisting, Law::Suboptimal] {
        for faults in [actuator_2_fault as FaultFn, sensor_1_fault, no_fault] {
            let given = run(Coupled3::default(), test_params(law, 1e-3), faults, 4.0);
            let mut late = started_from_zeros(law, faults);
            late.fd.step(-TS, &Vector3::zeros(), &Vector3::zeros());
            late.advance(4.0);
            let (a, b) = (given.fd.latch(), late.fd.latch());
            assert_eq!(a.map(|l| l.isolation), b.map(|l| l.isolation), "{law:?}");
            if let (Some(a), Some(b)) = (a, b) {
                assert!(
                    (a.t_fault - b.t_fault).abs() <= 2e-3,
                    "{law:?}: {a:?} {b:?}"
                );
            }
            let d = (given.fd.dtau_hat() - late.fd.dtau_hat()).amax();
            assert!(
                d <= 0.01 * given.fd.dtau_hat().amax().max(1.0),
                "{law:?}: {d}"
            );
        }
    }
}

#[test]
fn a_jump_after_the_settling_time_is_a_fault_not_a_restart() {
    let o = run(
        Coupled3::default(),
        test_params(Law::SuperTwisting, 1e-3),
        sensor_1_fault,
        3.0,
    );
    // 0.2 rad > RESTART_JUMP at T_ON = 2 s > t_settle: diagnosed, not restarted.
    assert!(o.fd.clock.samples > 2500, "{}", o.fd.clock.samples);
    assert_eq!(
        o.fd.latch().map(|l| l.isolation),
        Some(Isolation::Sensor(0))
    );
}
