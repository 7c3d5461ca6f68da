//! The plant's variable table and model description facts: the single source of its FMU
//! interface.

use crate::fault::{FaultKind, FaultProfile};
use crate::{ArmPlant, ControllerKind, EXC_HARMONICS, Plant, PlantArm, Trajectory};
use fmi2::{DefaultExperiment, Embeds, ModelInfo, Shape, Table, Variable};
use robot::Planar3Params;

/// Model facts of the 3-link plant [`Plant`].
pub fn info() -> ModelInfo {
    info_with(
        "3-link planar arm in a vertical plane (COMAU SMART3-S2 constrained to a vertical plane as in the paper), \
         joint controller at 1 kHz, actuator and sensor fault injection, sensor model",
        concat!(
            include_str!("doc/planar3_arm.md"),
            include_str!("doc/controller.md"),
            include_str!("doc/planar3_excitation.md"),
            include_str!("doc/sensor.md"),
        ),
    )
}

/// Model facts of the chain plant [`crate::ChainPlant`]: the same model name and identifier
/// (the packager renames a robot's FMU).
pub fn chain_info() -> ModelInfo {
    info_with(
        "Serial arm with N joints read from resources/robot.urdf (and robot.toml) at instantiation, \
         joint controller at 1 kHz, actuator and sensor fault injection, sensor model",
        concat!(
            include_str!("doc/chain_arm.md"),
            include_str!("doc/controller.md"),
            include_str!("doc/chain_excitation.md"),
            include_str!("doc/sensor.md"),
        ),
    )
}

/// The plant's model facts with its description and documentation page.
fn info_with(description: &'static str, documentation: &'static str) -> ModelInfo {
    ModelInfo {
        model_name: "ManipulatorPlant",
        model_identifier: "ManipulatorPlant",
        description,
        author: "manipulator-fd project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT",
        units: robot::fmi::units(),
        // Integer switches, not Enumerations (libcosim exposes no FMI 2.0 Enumeration).
        enumerations: vec![],
        log_categories: vec![],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
        documentation,
    }
}

/// The 3-link plant's variable table, for any model that embeds the plant (its own FMU, the
/// composed system FMU).
pub fn variables<M: Embeds<Plant>>() -> Vec<Variable<M>> {
    arm_variables::<3, Planar3Params, M>()
}

/// The variable table of the plant with N joints and the arm `P`, for any model that embeds it.
/// Every per-joint variable is a vector of N; the arm's own parameters are
/// [`robot::fmi::ArmParams::add_parameters`].
pub fn arm_variables<const N: usize, P: PlantArm<N>, M: Embeds<ArmPlant<N, P>>>() -> Vec<Variable<M>>
{
    let vn = Shape::Vector(N);
    let mut t = Table::<M>::new();
    // Inputs.
    t.real("dtau", vn, "", |m, i| m.embedded().dtau_in[i])
        .input(|m, i, x| m.embedded_mut().dtau_in[i] = x)
        .unit("N.m")
        .describe(|i| {
            format!(
                "Additive actuator fault on joint {} (added to the built-in fault)",
                i + 1
            )
        });
    t.real("dq", vn, "", |m, i| m.embedded().dq_in[i])
        .input(|m, i, x| m.embedded_mut().dq_in[i] = x)
        .unit("rad")
        .display_unit("deg")
        .describe(|i| {
            format!(
                "Additive sensor fault on joint {} (added to the built-in fault)",
                i + 1
            )
        });
    t.real("tau_ext", vn, "", |m, i| m.embedded().tau_ext[i])
        .input(|m, i, x| m.embedded_mut().tau_ext[i] = x)
        .unit("N.m")
        .describe(|i| format!("Joint {} torque when controller = external", i + 1));
    // Outputs.
    t.real("tau", vn, "", |m, i| m.embedded().tau_cmd[i])
        .output()
        .unit("N.m")
        .describe(|i| {
            format!(
                "Torque commanded by the controller on joint {} (saturated; what a diagnoser sees)",
                i + 1
            )
        });
    t.real("q_meas", vn, "", |m, i| m.embedded().q_meas[i])
        .output()
        .unit("rad")
        .display_unit("deg")
        .describe(|i| {
            format!(
                "Measured position of joint {}: quantised(q + noise) + dq_applied",
                i + 1
            )
        });
    t.real("q", vn, "", |m, i| m.embedded().q[i])
        .output()
        .unit("rad")
        .display_unit("deg")
        .describe(|i| format!("True position of joint {}", i + 1));
    t.real("qd", vn, "", |m, i| m.embedded().qd[i])
        .output()
        .unit("rad/s")
        .describe(|i| format!("True velocity of joint {}", i + 1));
    t.real("q_ref", vn, "", |m, i| m.embedded().q_ref[i])
        .output()
        .unit("rad")
        .display_unit("deg")
        .describe(|i| format!("Reference position of joint {}", i + 1));
    t.real("dtau_applied", vn, "", |m, i| m.embedded().dtau_applied[i])
        .output()
        .unit("N.m")
        .describe(|i| {
            format!(
                "Actuator fault applied on joint {} (built-in + input)",
                i + 1
            )
        });
    t.real("dq_applied", vn, "", |m, i| m.embedded().dq_applied[i])
        .output()
        .unit("rad")
        .display_unit("deg")
        .describe(|i| format!("Sensor fault applied on joint {} (built-in + input)", i + 1));
    // Robot parameters: the same names as the diagnoser's nominal model.
    P::add_parameters::<M, ArmPlant<N, P>>(&mut t, "true arm");
    // Simulation.
    t.real(
        "internal_step",
        Shape::Scalar,
        "Internal RK4 step; must divide the 1 ms controller sample",
        |m, _| m.embedded().p.internal_step,
    )
    .parameter(|m, _, x| m.embedded_mut().p.internal_step = x)
    .unit("s")
    .range(1e-5, 1e-3);
    // Controller.
    t.integer(
        "controller",
        Shape::Scalar,
        "Source of the joint torques: 1 = built-in PD on the measured positions with gravity compensation; 2 = the input tau_ext",
        |m, _| m.embedded().p.controller as i32,
    )
    .parameter(|m, _, x| {
        m.embedded_mut().p.controller =
            ControllerKind::try_from(x).unwrap_or(ControllerKind::BuiltIn)
    })
    .int_range(1, 2);
    t.real("ctrl_Kp", vn, "", |m, i| m.embedded().p.ctrl_kp[i])
        .parameter(|m, i, x| m.embedded_mut().p.ctrl_kp[i] = x)
        .unit("N.m/rad")
        .range(0.0, 1e7)
        .describe(|i| {
            format!(
                "Proportional gain of the built-in controller, joint {}",
                i + 1
            )
        });
    t.real("ctrl_Kd", vn, "", |m, i| m.embedded().p.ctrl_kd[i])
        .parameter(|m, i, x| m.embedded_mut().p.ctrl_kd[i] = x)
        .unit("N.m.s/rad")
        .range(0.0, 1e6)
        .describe(|i| {
            format!(
                "Derivative gain of the built-in controller, joint {}",
                i + 1
            )
        });
    t.real(
        "ctrl_Tv",
        Shape::Scalar,
        "Time constant of the controller's velocity filter",
        |m, _| m.embedded().p.ctrl_tv,
    )
    .parameter(|m, _, x| m.embedded_mut().p.ctrl_tv = x)
    .unit("s")
    .range(1e-4, 1.0);
    t.boolean(
        "ctrl_gravity",
        Shape::Scalar,
        "Gravity compensation g(q_meas) in the built-in controller",
        |m, _| m.embedded().p.ctrl_gravity,
    )
    .parameter(|m, _, x| m.embedded_mut().p.ctrl_gravity = x);
    t.real("tau_max", vn, "", |m, i| m.embedded().p.tau_max[i])
        .parameter(|m, i, x| m.embedded_mut().p.tau_max[i] = x)
        .unit("N.m")
        .range(0.0, 1e5)
        .describe(|i| {
            format!(
                "Motor torque limit of joint {} (commanded torque saturates here)",
                i + 1
            )
        });
    // Reference trajectory.
    t.real("q_offset", vn, "", |m, i| m.embedded().p.q_offset[i])
        .parameter(|m, i, x| m.embedded_mut().p.q_offset[i] = x)
        .unit("rad")
        .display_unit("deg")
        .range(-P::Q_OFFSET_MAX, P::Q_OFFSET_MAX)
        .describe(|i| {
            format!(
                "Reference offset of joint {} (also the initial position; the centre of the excitation, trajectory = 2)",
                i + 1
            )
        });
    t.real("q_amp", vn, "", |m, i| m.embedded().p.q_amp[i])
        .parameter(|m, i, x| m.embedded_mut().p.q_amp[i] = x)
        .unit("rad")
        .display_unit("deg")
        .range(0.0, std::f64::consts::PI)
        .describe(|i| {
            format!(
                "Reference sine amplitude of joint {} (trajectory = 1)",
                i + 1
            )
        });
    t.real("q_freq", vn, "", |m, i| m.embedded().p.q_freq[i])
        .parameter(|m, i, x| m.embedded_mut().p.q_freq[i] = x)
        .unit("Hz")
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "Reference sine frequency of joint {} (trajectory = 1)",
                i + 1
            )
        });
    t.real(
        "t_ramp",
        Shape::Scalar,
        "Duration of the smooth start of the reference",
        |m, _| m.embedded().p.t_ramp,
    )
    .parameter(|m, _, x| m.embedded_mut().p.t_ramp = x)
    .unit("s")
    .range(0.0, 100.0);
    t.integer(
        "trajectory",
        Shape::Scalar,
        "Reference of the built-in controller: 1 = one sine per joint (q_offset, q_amp, q_freq), the paper's experiments; 2 = periodic excitation for identification, a Fourier series per joint (exc_freq, exc_a, exc_b) around q_offset",
        |m, _| m.embedded().p.trajectory as i32,
    )
    .parameter(|m, _, x| {
        m.embedded_mut().p.trajectory = Trajectory::try_from(x).unwrap_or(Trajectory::Reference)
    })
    .int_range(1, 2);
    t.real(
        "exc_freq",
        Shape::Scalar,
        "Base frequency of the excitation trajectory (trajectory = 2); its period is 1/exc_freq, its harmonics k = 1..5 at k exc_freq",
        |m, _| m.embedded().p.exc_freq,
    )
    .parameter(|m, _, x| m.embedded_mut().p.exc_freq = x)
    .unit("Hz")
    .range(1e-3, 10.0);
    let exc = Shape::Matrix(N, EXC_HARMONICS);
    t.real("exc_a", exc, "", |m, k| {
        m.embedded().p.exc_a[k / EXC_HARMONICS][k % EXC_HARMONICS]
    })
    .parameter(|m, k, x| m.embedded_mut().p.exc_a[k / EXC_HARMONICS][k % EXC_HARMONICS] = x)
    .unit("rad/s")
    .range(-10.0, 10.0)
    .describe(|k| {
        format!(
            "Excitation, joint {}, harmonic {}: sine coefficient a of the velocity (position term a/(w k) sin(w k t), w = 2 pi exc_freq)",
            k / EXC_HARMONICS + 1,
            k % EXC_HARMONICS + 1
        )
    });
    t.real("exc_b", exc, "", |m, k| {
        m.embedded().p.exc_b[k / EXC_HARMONICS][k % EXC_HARMONICS]
    })
    .parameter(|m, k, x| m.embedded_mut().p.exc_b[k / EXC_HARMONICS][k % EXC_HARMONICS] = x)
    .unit("rad/s")
    .range(-10.0, 10.0)
    .describe(|k| {
        format!(
            "Excitation, joint {}, harmonic {}: cosine coefficient b of the velocity (position term -b/(w k) cos(w k t), w = 2 pi exc_freq)",
            k / EXC_HARMONICS + 1,
            k % EXC_HARMONICS + 1
        )
    });
    // Built-in fault.
    t.integer(
        "fault_kind",
        Shape::Scalar,
        "What the built-in fault acts on: 0 = none; 1 = actuator, an additive torque on joint fault_joint [N.m]; 2 = sensor, an additive position error on sensor fault_joint [rad]",
        |m, _| m.embedded().p.fault.kind as i32,
    )
    .parameter(|m, _, x| {
        m.embedded_mut().p.fault.kind = FaultKind::try_from(x).unwrap_or(FaultKind::None)
    })
    .int_range(0, 2);
    t.integer(
        "fault_joint",
        Shape::Scalar,
        &format!("Joint (actuator) or sensor of the built-in fault, 1..{N}"),
        |m, _| m.embedded().p.fault.joint as i32,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.joint = x as usize)
    .int_range(1, N as i32);
    t.real(
        "fault_time",
        Shape::Scalar,
        "Onset time of the built-in fault",
        |m, _| m.embedded().p.fault.time,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.time = x)
    .unit("s")
    .min(0.0);
    t.real(
        "fault_value",
        Shape::Scalar,
        "Value of the built-in fault: N.m for an actuator fault, rad for a sensor fault",
        |m, _| m.embedded().p.fault.value,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.value = x);
    t.integer(
        "fault_profile",
        Shape::Scalar,
        "Time profile of the built-in fault: 1 = step from fault_time on; 2 = ramp over fault_ramp_time; 3 = intermittent, on for fault_on_time in every fault_period",
        |m, _| m.embedded().p.fault.profile as i32,
    )
    .parameter(|m, _, x| {
        m.embedded_mut().p.fault.profile = FaultProfile::try_from(x).unwrap_or(FaultProfile::Step)
    })
    .int_range(1, 3);
    t.real(
        "fault_ramp_time",
        Shape::Scalar,
        "Ramp duration (profile ramp)",
        |m, _| m.embedded().p.fault.ramp_time,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.ramp_time = x)
    .unit("s")
    .min(0.0);
    t.real(
        "fault_period",
        Shape::Scalar,
        "Period (profile intermittent)",
        |m, _| m.embedded().p.fault.period,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.period = x)
    .unit("s")
    .min(1e-3);
    t.real(
        "fault_on_time",
        Shape::Scalar,
        "Active time in each period (profile intermittent)",
        |m, _| m.embedded().p.fault.on_time,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.on_time = x)
    .unit("s")
    .min(0.0);
    t.real(
        "fault_duration",
        Shape::Scalar,
        "Duration of the built-in fault; 0 = permanent",
        |m, _| m.embedded().p.fault.duration,
    )
    .parameter(|m, _, x| m.embedded_mut().p.fault.duration = x)
    .unit("s")
    .min(0.0);
    // Sensor model.
    t.real("quant_step", vn, "", |m, i| m.embedded().p.quant_step[i])
        .parameter(|m, i, x| m.embedded_mut().p.quant_step[i] = x)
        .unit("rad")
        .range(0.0, 0.1)
        .describe(|i| {
            format!("Quantisation step of the position measurement of joint {} (16-bit resolver on the motor / gear ratio); 0 = none", i + 1)
        });
    t.real("noise_std", vn, "", |m, i| m.embedded().p.noise_std[i])
        .parameter(|m, i, x| m.embedded_mut().p.noise_std[i] = x)
        .unit("rad")
        .range(0.0, 0.1)
        .describe(|i| {
            format!(
                "Standard deviation of the position noise of joint {}",
                i + 1
            )
        });
    t.integer(
        "noise_seed",
        Shape::Scalar,
        "Seed of the measurement noise",
        |m, _| m.embedded().p.noise_seed,
    )
    .parameter(|m, _, x| m.embedded_mut().p.noise_seed = x);
    t.build()
}
