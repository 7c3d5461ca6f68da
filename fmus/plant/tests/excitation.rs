//! The excitation trajectory (`trajectory = 2`): exact derivatives, a start at rest, a period of
//! 1 / exc_freq, and the defaults followed by the built-in controller inside the torque limits and
//! the stated joint range.

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_plant::{Plant, PlantParams, SAMPLE_TIME, Trajectory};

fn initialized(p: PlantParams) -> Plant {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let mut plant = Plant::new(&InstanceContext::default());
    plant.p = p;
    plant.initialize(0.0, &mut log).expect("plant initializes");
    plant
}

fn excitation_params() -> PlantParams {
    PlantParams {
        trajectory: Trajectory::Excitation,
        ..PlantParams::default()
    }
}

#[test]
fn trajectory_1_is_the_default() {
    assert_eq!(PlantParams::default().trajectory, Trajectory::Reference);
}

#[test]
fn excitation_derivatives_are_the_analytic_ones() {
    let plant = initialized(excitation_params());
    let dt = 1e-5;
    // During the start ramp (t < 1 s) and after it.
    for &t in &[0.1, 0.4, 0.77, 1.3, 3.2, 7.9] {
        let [q0, v0, _] = plant.excitation(t - dt);
        let [q1, v1, a1] = plant.excitation(t);
        let [q2, v2, _] = plant.excitation(t + dt);
        let _ = q1;
        for i in 0..3 {
            let v_fd = (q2[i] - q0[i]) / (2.0 * dt);
            let a_fd = (v2[i] - v0[i]) / (2.0 * dt);
            assert!((v_fd - v1[i]).abs() < 1e-7, "t {t}, joint {}: q̇", i + 1);
            assert!((a_fd - a1[i]).abs() < 1e-6, "t {t}, joint {}: q̈", i + 1);
            assert!(v1[i] != 0.0 && a1[i] != 0.0);
        }
    }
}

#[test]
fn the_acceleration_is_continuous_at_the_end_of_the_start_ramp() {
    // A step of q̈_ref at t_ramp kicks the arm at the end of its start (the old
    // ½(1 − cos πt/t_ramp) fade-in stepped s̈ by π²/2 there: 4.9 s⁻² × Δ(t_ramp)).
    let plant = initialized(excitation_params());
    let t_ramp = plant.p.t_ramp;
    let dt = 1e-7;
    let [_, _, before] = plant.excitation(t_ramp - dt);
    let [_, _, after] = plant.excitation(t_ramp + dt);
    let [_, _, start] = plant.excitation(0.0);
    for i in 0..3 {
        assert!(
            (after[i] - before[i]).abs() < 1e-4,
            "joint {}: q̈ {} before t_ramp, {} after",
            i + 1,
            before[i],
            after[i]
        );
        assert_eq!(start[i], 0.0, "joint {}: the arm starts at rest", i + 1);
    }
}

#[test]
fn excitation_starts_at_rest_at_q_offset_and_is_periodic() {
    let p = excitation_params();
    let plant = initialized(p.clone());
    let [q, v, _] = plant.excitation(0.0);
    for i in 0..3 {
        assert_eq!(q[i], p.q_offset[i]);
        assert_eq!(v[i], 0.0);
    }
    assert_eq!(plant.q(), &q, "the arm starts on the reference");
    let period = 1.0 / p.exc_freq;
    for &t in &[1.5, 4.25, 9.0] {
        let [a, b, c] = plant.excitation(t);
        let [a2, b2, c2] = plant.excitation(t + period);
        assert!((a - a2).norm() < 1e-9 && (b - b2).norm() < 1e-9 && (c - c2).norm() < 1e-9);
    }
}

/// A sensible joint range around q_offset for the default excitation [rad]: its peaks (fmus/plant/src/doc/planar3_excitation.md)
/// with room for the tracking error.
const RANGE: [f64; 3] = [0.8, 1.0, 1.3];

#[test]
fn default_excitation_stays_inside_the_torque_limits_and_the_joint_range() {
    let p = excitation_params();
    let mut plant = initialized(p.clone());
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    let h = plant.fixed_step();
    let per_sample = (SAMPLE_TIME / h).round() as usize;
    // The start ramp and one full period.
    let n = ((p.t_ramp + 1.0 / p.exc_freq) / SAMPLE_TIME).round() as usize;
    let (mut tau_peak, mut dq_peak, mut err_peak) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
    for k in 0..n {
        let t = k as f64 * SAMPLE_TIME;
        let [q_ref, _, _] = plant.excitation(t);
        for i in 0..3 {
            tau_peak[i] = tau_peak[i].max(plant.tau()[i].abs());
            dq_peak[i] = dq_peak[i].max((plant.q()[i] - p.q_offset[i]).abs());
            err_peak[i] = err_peak[i].max((plant.q()[i] - q_ref[i]).abs());
        }
        for s in 0..per_sample {
            plant
                .step(t + s as f64 * h, h, &mut log)
                .expect("plant steps");
        }
    }
    println!(
        "peaks: |tau| {tau_peak:?} N.m, |q - q_offset| {dq_peak:?} rad, |q - q_ref| {err_peak:?} rad"
    );
    for i in 0..3 {
        // Half the limit: the controller never saturates, with room for a fault on top.
        assert!(
            tau_peak[i] < 0.5 * p.tau_max[i],
            "joint {}: |tau| up to {} N.m against the limit {}",
            i + 1,
            tau_peak[i],
            p.tau_max[i]
        );
        assert!(
            dq_peak[i] <= RANGE[i],
            "joint {}: |q - q_offset| up to {} rad",
            i + 1,
            dq_peak[i]
        );
        // It moves: at least half the range is used.
        assert!(
            dq_peak[i] > 0.5 * RANGE[i],
            "joint {}: {}",
            i + 1,
            dq_peak[i]
        );
        // The controller follows it (the PD lags by about |τ| / Kp; a large error would mean
        // saturation or instability).
        assert!(
            err_peak[i] < 0.02,
            "joint {}: tracking error {}",
            i + 1,
            err_peak[i]
        );
    }
}
