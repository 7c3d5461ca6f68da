//! The chain plant (`ChainPlant<N>`, the arm read from resources/robot.urdf): on the project's
//! 3-link arm as URDF it is the 3-link plant, its instantiation fails with a message that names
//! what is wrong, and its default parameters follow the stated rules and run within the limits.

use std::path::{Path, PathBuf};

use fmi2::log::LogSink;
use fmi2::{InstanceContext, Logger, Model};
use manipulator_plant::chain::{BANDWIDTH, DAMPING, Q_AMP_MAX};
use manipulator_plant::fault::{FaultKind, FaultProfile};
use manipulator_plant::{
    ArmPlant, ArmPlantParams, ChainPlant, Plant, PlantArm, PlantParams, SAMPLE_TIME, Trajectory,
};
use robot::Manipulator;

fn robots() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../crates/robot/robots")
}

/// A fresh resources folder for one test: `files` as (name in the folder, text).
fn resources(test: &str, files: &[(&str, &str)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "manipulator-plant-chain-{}-{test}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

fn context(dir: &Path) -> InstanceContext {
    InstanceContext {
        instance_name: "chain".into(),
        resource_dir: Some(dir.to_path_buf()),
    }
}

fn smart3_files() -> (String, String) {
    let read = |f: &str| std::fs::read_to_string(robots().join(f)).unwrap();
    (read("smart3_planar.urdf"), read("smart3_planar.toml"))
}

fn smart3_chain_plant(test: &str) -> ChainPlant<3> {
    let (urdf, toml) = smart3_files();
    let dir = resources(test, &[("robot.urdf", &urdf), ("robot.toml", &toml)]);
    let plant = ChainPlant::<3>::instantiate(&context(&dir)).expect("instantiates");
    let _ = std::fs::remove_dir_all(&dir);
    plant
}

/// `p` with the arm `robot` instead of its own.
fn with_robot<const N: usize, P, Q>(p: ArmPlantParams<N, P>, robot: Q) -> ArmPlantParams<N, Q> {
    ArmPlantParams {
        robot,
        internal_step: p.internal_step,
        controller: p.controller,
        ctrl_kp: p.ctrl_kp,
        ctrl_kd: p.ctrl_kd,
        ctrl_tv: p.ctrl_tv,
        ctrl_gravity: p.ctrl_gravity,
        tau_max: p.tau_max,
        q_offset: p.q_offset,
        q_amp: p.q_amp,
        q_freq: p.q_freq,
        t_ramp: p.t_ramp,
        trajectory: p.trajectory,
        exc_freq: p.exc_freq,
        exc_a: p.exc_a,
        exc_b: p.exc_b,
        fault: p.fault,
        quant_step: p.quant_step,
        noise_std: p.noise_std,
        noise_seed: p.noise_seed,
    }
}

fn run_samples<const N: usize, P: PlantArm<N>>(
    plant: &mut ArmPlant<N, P>,
    seconds: f64,
    mut each: impl FnMut(&ArmPlant<N, P>),
) {
    let sink = LogSink::silent();
    let mut log = Logger::new(&sink);
    plant.initialize(0.0, &mut log).expect("initializes");
    let h = plant.fixed_step();
    let per_sample = (SAMPLE_TIME / h).round() as usize;
    for k in 0..(seconds / SAMPLE_TIME).round() as usize {
        each(plant);
        for s in 0..per_sample {
            let t = k as f64 * SAMPLE_TIME + s as f64 * h;
            plant.step(t, h, &mut log).expect("steps");
        }
    }
    each(plant);
}

#[test]
fn the_chain_plant_on_the_3_link_urdf_is_the_3_link_plant() {
    // The 3-link plant's parameters with an actuator fault at 1 s, on both arms.
    let mut p = PlantParams::default();
    p.fault.kind = FaultKind::Actuator;
    p.fault.joint = 2;
    p.fault.value = -50.0;
    p.fault.time = 1.0;
    p.fault.profile = FaultProfile::Step;
    assert_eq!(p.trajectory, Trajectory::Reference);
    let chain = smart3_chain_plant("equal");
    let mut chain = ChainPlant::<3>::with_params(with_robot(p.clone(), chain.p.robot));
    let mut planar = Plant::with_params(p);
    let mut log_planar = Vec::new();
    run_samples(&mut planar, 2.0, |m| {
        log_planar.push([*m.q(), *m.qd(), *m.tau(), *m.q_meas()]);
    });
    let mut k = 0;
    // The arms' B, n, g agree to about 1e-12 relative (crates/robot/tests/chain.rs), so that
    // the closed loops stay within about 1e-9 of each other over 2 s: |τ| is about 300 N·m and
    // a one-step quantisation flip (4.6e-7 rad at joint 1) would show as 1e-2 N·m.
    let mut worst = [0.0f64; 4];
    run_samples(&mut chain, 2.0, |m| {
        let got = [*m.q(), *m.qd(), *m.tau(), *m.q_meas()];
        for (w, (a, b)) in worst.iter_mut().zip(got.iter().zip(&log_planar[k])) {
            *w = w.max((a - b).amax() / b.amax().max(1.0));
        }
        k += 1;
    });
    assert_eq!(k, log_planar.len());
    println!("max relative difference of q, q̇, τ, q̄: {worst:?}");
    for (name, w) in ["q", "qd", "tau", "q_meas"].iter().zip(worst) {
        assert!(w < 1e-9, "{name}: {w:e}");
    }
    // The fault acted: joint 2's torque moved away from its fault-free value.
    assert!(log_planar[1500][2][1] - log_planar[900][2][1] != 0.0);
}

#[test]
fn the_defaults_on_the_3_link_urdf_follow_the_stated_rules() {
    let plant = smart3_chain_plant("defaults");
    let p = &plant.p;
    let arm = p.robot.chain().unwrap();
    // Limits ±π: offset in the middle, amplitude 0.3 rad (a quarter of the range is π/2).
    assert_eq!(p.q_offset, [0.0; 3]);
    assert_eq!(p.q_amp, [Q_AMP_MAX; 3]);
    assert_eq!(p.q_freq, [0.2, 0.35, 0.5]);
    assert_eq!(p.tau_max, [1825.0, 528.0, 71.0]);
    let b = arm.inertia(&robot::Vector::zeros());
    let w = 2.0 * std::f64::consts::PI * BANDWIDTH;
    // The planar arm's joints are coupled but not aligned: no cap (9 / (B⁻¹)_ii > B_ii).
    let inv = b.try_inverse().unwrap();
    for i in 0..3 {
        assert!(9.0 / inv[(i, i)] > b[(i, i)]);
        let rel = |a: f64, b: f64| ((a - b) / b).abs();
        assert!(rel(p.ctrl_kp[i], b[(i, i)] * w * w) < 1e-12);
        assert!(rel(p.ctrl_kd[i], 2.0 * DAMPING * w * b[(i, i)]) < 1e-12);
    }
    for (step, kr) in p.quant_step.iter().zip([207.0, 60.0, 37.0]) {
        assert_eq!(*step, 2.0 * std::f64::consts::PI / 65536.0 / kr);
    }
    assert_eq!(p.robot.name, "smart3_planar");
}

#[test]
fn the_side_file_sets_the_reference() {
    let (urdf, toml) = smart3_files();
    let toml = toml.replace(
        "[joints.joint2]",
        "[joints.joint2]\nq_offset = -0.6\nq_amp = 0.5\nq_freq = 0.35",
    );
    let dir = resources("side", &[("robot.urdf", &urdf), ("robot.toml", &toml)]);
    let plant = ChainPlant::<3>::instantiate(&context(&dir)).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(plant.p.q_offset, [0.0, -0.6, 0.0]);
    assert_eq!(plant.p.q_amp, [0.3, 0.5, 0.3]);
    assert_eq!(plant.p.q_freq, [0.2, 0.35, 0.5]);
}

#[test]
fn the_defaults_run_within_the_torque_limits_and_the_joint_range() {
    for trajectory in [Trajectory::Reference, Trajectory::Excitation] {
        let mut plant = smart3_chain_plant(&format!("run{}", trajectory as i32));
        plant.p.trajectory = trajectory;
        let p = plant.p.clone();
        let (mut tau, mut dev, mut err) = ([0.0f64; 3], [0.0f64; 3], [0.0f64; 3]);
        // The start ramp and one period of the excitation.
        run_samples(&mut plant, 11.0, |m| {
            for i in 0..3 {
                tau[i] = tau[i].max(m.tau()[i].abs() / p.tau_max[i]);
                dev[i] = dev[i].max((m.q()[i] - p.q_offset[i]).abs());
                err[i] = err[i].max((m.q()[i] - m.q_ref()[i]).abs());
            }
        });
        println!(
            "{trajectory:?}: |τ|/tau_max {tau:.3?}, |q − q_offset| {dev:.3?}, |q − q_ref| {err:.4?}"
        );
        for i in 0..3 {
            // Half the limit (no saturation, room for a fault), the amplitude plus the lag.
            assert!(tau[i] < 0.5, "{trajectory:?} joint {}: {}", i + 1, tau[i]);
            assert!(dev[i] < p.q_amp[i] + 0.02, "{trajectory:?} joint {}", i + 1);
            // The PD lags by about (B_ii q̈_ref + Fv q̇_ref + Fc) / Kp: on joint 3 at 0.5 Hz,
            // (0.2 · 3.0 + 0.9 + 0.5) / 129 = 0.016 rad, more at the end of the start ramp.
            assert!(err[i] < 0.04, "{trajectory:?} joint {}: {}", i + 1, err[i]);
        }
    }
}

#[test]
fn a_model_that_reads_no_urdf_runs_on_the_example_arm() {
    fn check<const N: usize>() {
        let mut plant = ChainPlant::<N>::new(&InstanceContext::default());
        assert_eq!(plant.p.robot.name, format!("example{N}"));
        plant.p.fault.kind = FaultKind::Actuator;
        plant.p.fault.joint = N;
        plant.p.fault.time = 0.5;
        plant.p.fault.value = 1.0;
        // The example arm is light for its friction (Fv = 1 N·m·s/rad, Fc = 0.5 N·m on every
        // joint): its last joint has B_ii ≈ 0.02 kg m², Kp ≈ 13 N·m/rad, and the PD lags by
        // about (Fv q̇_ref + Fc) / Kp = (0.9 + 0.5) / 13 ≈ 0.1 rad at 0.5 Hz before the fault.
        let (mut before, mut k) = (0.0f64, 0);
        run_samples(&mut plant, 1.0, |m| {
            if k < 500 {
                before = before.max((m.q() - m.q_ref()).amax());
            }
            assert!(m.q().iter().all(|x| x.is_finite()));
            k += 1;
        });
        println!("N = {N}: tracking error up to {before:.3} rad");
        assert!(before < 0.15, "N = {N}: tracking error {before}");
        assert_eq!(plant.dtau_applied()[N - 1], 1.0);
    }
    check::<2>();
    check::<7>();
}

#[test]
fn the_fault_joint_ranges_over_the_n_joints() {
    let sink = LogSink::silent();
    let mut plant = ChainPlant::<7>::new(&InstanceContext::default());
    plant.p.fault.kind = FaultKind::Sensor;
    plant.p.fault.joint = 8;
    let e = plant.initialize(0.0, &mut Logger::new(&sink)).unwrap_err();
    assert_eq!(e.0, "fault_joint = 8 must be in 1..=7");
    let joint = ChainPlant::<7>::variables()
        .into_iter()
        .find(|v| v.name == "fault_joint")
        .unwrap();
    assert!(matches!(
        joint.kind,
        fmi2::Kind::Integer {
            min: Some(1),
            max: Some(7),
            ..
        }
    ));
    // The 3-link's message is as it was.
    let mut plant = Plant::new(&InstanceContext::default());
    plant.p.fault.kind = FaultKind::Sensor;
    plant.p.fault.joint = 4;
    let e = plant.initialize(0.0, &mut Logger::new(&sink)).unwrap_err();
    assert_eq!(e.0, "fault_joint = 4 must be 1, 2 or 3");
}

fn instantiate_error<const N: usize>(test: &str, files: &[(&str, &str)]) -> String {
    let dir = resources(test, files);
    // What fmi2Instantiate does: the model, then its start values against their ranges.
    let e = ChainPlant::<N>::instantiate(&context(&dir))
        .and_then(|m| fmi2::variables::check_start_values(&m))
        .unwrap_err()
        .0;
    let _ = std::fs::remove_dir_all(&dir);
    e
}

#[test]
fn instantiation_errors_name_what_is_wrong() {
    let (urdf, toml) = smart3_files();
    // No resources folder.
    let e = ChainPlant::<3>::instantiate(&InstanceContext::default())
        .unwrap_err()
        .0;
    assert!(e.contains("no resources folder"), "{e}");
    // No robot.urdf in it: the path is named.
    let dir = resources("missing", &[]);
    let e = ChainPlant::<3>::instantiate(&context(&dir)).unwrap_err().0;
    let path = dir.join("robot.urdf").display().to_string();
    assert!(e.contains(&path) && e.contains("not found"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
    // Another number of joints than the binary's.
    let e = instantiate_error::<7>("count", &[("robot.urdf", &urdf)]);
    assert_eq!(
        e,
        "resources/robot.urdf has 3 moving joints; this FMU's binary is built for N = 7"
    );
    // A ChainError passes through, naming the element.
    let bad = urdf.replace(r#"<parent link="link1"/>"#, r#"<parent link="nowhere"/>"#);
    let e = instantiate_error::<3>("unknown-link", &[("robot.urdf", &bad)]);
    assert!(
        e.ends_with(
            r#"robot.urdf: joint "joint2" refers to link "nowhere", which the URDF does not define"#
        ),
        "{e}"
    );
    let bad = urdf.replace(r#"<mass value="20.0"/>"#, r#"<mass value="-2"/>"#);
    let e = instantiate_error::<3>("mass", &[("robot.urdf", &bad)]);
    assert!(
        e.ends_with(r#"robot.urdf: link "link2": <mass value="-2"> must be finite and ≥ 0"#),
        "{e}"
    );
    // The side file: an unknown key, named with the file; a value the chain refuses.
    let side = format!("{toml}\nspeed = 3\n");
    let e = instantiate_error::<3>("side-key", &[("robot.urdf", &urdf), ("robot.toml", &side)]);
    assert!(
        e.contains("side file: ") && e.contains("robot.toml") && e.contains("speed"),
        "{e}"
    );
    let side = toml.replace("kr = 60", "kr = -60");
    let e = instantiate_error::<3>("side-kr", &[("robot.urdf", &urdf), ("robot.toml", &side)]);
    assert!(
        e.ends_with(r#"robot.urdf: joint "joint2": kr = -60: must be > 0"#),
        "{e}"
    );
    // A start value outside its variable's range.
    let side = toml.replace("kr = 37", "kr = 37\nq_amp = -0.1");
    let e = instantiate_error::<3>("side-amp", &[("robot.urdf", &urdf), ("robot.toml", &side)]);
    assert!(
        e.contains("q_amp[3] = -0.1") && e.contains("outside its range"),
        "{e}"
    );
    // Not a URDF.
    let e = instantiate_error::<3>("garbage", &[("robot.urdf", "<robot")]);
    assert!(e.contains("robot.urdf: URDF: "), "{e}");
}

/// A revolute gripper joint as URDFs ship one (3e-4 kg m², damping and friction 1, no drive
/// data) after the 3-link's flange.
fn with_gripper(urdf: &str) -> String {
    urdf.replace(
        "</robot>",
        r#"<joint name="gripper_joint" type="revolute"><parent link="tool0"/><child link="finger"/>
    <origin xyz="0.05 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="2"/>
    <dynamics damping="1.0" friction="1.0"/></joint>
  <link name="finger"><inertial><origin xyz="0.02 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-4" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial></link>
</robot>"#,
    )
}

#[test]
fn a_joint_too_stiff_for_the_integrator_is_refused_naming_it_and_a_drive_makes_it_run() {
    let (urdf, toml) = smart3_files();
    let urdf = with_gripper(&urdf);
    let dir = resources("gripper", &[("robot.urdf", &urdf), ("robot.toml", &toml)]);
    let mut plant = ChainPlant::<4>::instantiate(&context(&dir)).expect("instantiates");
    let _ = std::fs::remove_dir_all(&dir);
    let sink = LogSink::silent();
    let e = plant
        .initialize(0.0, &mut Logger::new(&sink))
        .unwrap_err()
        .0;
    assert!(
        e.starts_with(r#"joint "gripper_joint": its viscous friction decays at"#)
            && e.contains("internal_step = 0.001 s")
            && e.contains("side file (jm and kr"),
        "{e}"
    );
    // Its drive given: kr² jm = 0.1 kg m² slows the viscous decay to about 10 1/s; the arm runs
    // and stays finite.
    let side = format!("{toml}\n[joints.gripper_joint]\njm = 1e-5\nkr = 100\n");
    let dir = resources(
        "gripper-drive",
        &[("robot.urdf", &urdf), ("robot.toml", &side)],
    );
    let mut plant = ChainPlant::<4>::instantiate(&context(&dir)).expect("instantiates");
    let _ = std::fs::remove_dir_all(&dir);
    run_samples(&mut plant, 2.0, |p| {
        assert!(p.q().iter().all(|x| x.is_finite() && x.abs() < 10.0));
    });
}
