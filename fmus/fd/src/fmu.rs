//! `ManipulatorFD`: the fault-diagnosis block of Fig. 1 as an FMI 2.0 Co-Simulation model.
//!
//! Inputs τ (`tau`) and q̄ (`q_meas`), held over each communication step; the [`Diagnoser`]
//! advances on its internal step h. This file is the model and its variable table only: the C
//! ABI is `crates/fmi2`.
//!
//! One model for every arm: [`FdModel`] is generic over the number of joints N and the nominal
//! model's parameter set ([`FdArm`]): [`ManipulatorFd`] is the 3-link arm of the paper in closed
//! form, [`ChainFd`] any serial arm read from the FMU's `resources/robot.urdf`.

#![deny(unsafe_code)]

use crate::defaults;
use crate::fd::differentiator::DiffOrder;
use crate::fd::{ActuatorObserver, Diagnoser, Event, FdParams, Isolation, Law, ThresholdMode};
use fmi2::{
    Category, DefaultExperiment, Embeds, InstanceContext, Logger, Model, ModelError, ModelInfo,
    Shape, Table, Variable,
};
use robot::fmi::{ArmParams, ChainParams, HasArm};
use robot::{Planar3Params, Vector};
use serde::{Deserialize, Serialize};

/// The `logFault` category: detections and isolations, with time, code and estimate.
pub const LOG_FAULT: Category = Category(Category::FIRST_MODEL);

/// What the FD FMU needs of its nominal model's parameter set, beyond [`ArmParams`]: the model
/// facts, the default parameters and where the nominal model comes from.
pub trait FdArm<const N: usize>: ArmParams<N> {
    /// The model facts of the FD FMU with this nominal model.
    fn info() -> ModelInfo;
    /// The default diagnoser parameters (gains, thresholds).
    fn default_params() -> FdParams<N>;
    /// The nominal model of an instance made without resources.
    fn default_nominal() -> Self;
    /// The nominal model of the instance fmi2Instantiate makes (read from its resources, for a
    /// chain).
    fn from_context(context: &InstanceContext) -> Result<Self, ModelError>;
    /// Start values beyond [`FdArm::default_params`] that come with the nominal model (a
    /// chain's `resources/fd.toml`: gains and thresholds designed for that arm), by variable
    /// name, and the file they came from.
    fn start_values(
        _context: &InstanceContext,
    ) -> Result<(Vec<(String, f64)>, String), ModelError> {
        Ok((vec![], String::new()))
    }
    /// Warn at initialization about parameters that do not fit the defaults they were
    /// calibrated with.
    fn check_params(_params: &FdParams<N>, _log: &mut Logger<'_>) {}
}

/// The FD FMU's model: the diagnoser of an N-joint arm whose nominal model has the parameters
/// `P`.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct FdModel<const N: usize, P: FdArm<N>> {
    params: FdParams<N>,
    nominal: P,
    #[serde(with = "robot::serde_array")]
    tau: [f64; N],
    #[serde(with = "robot::serde_array")]
    q_meas: [f64; N],
    reset_diagnosis: bool,
    diag: Option<Diagnoser<N, P::Arm>>,
}

/// The FD FMU of the paper's 3-link arm (closed-form nominal model): `ManipulatorFD.fmu`.
pub type ManipulatorFd = FdModel<3, Planar3Params>;

/// The FD FMU of any serial arm with N joints, its nominal model read from the FMU's
/// `resources/robot.urdf` (and `robot.toml`) at fmi2Instantiate: `cargo build-fmu --robot`.
pub type ChainFd<const N: usize> = FdModel<N, ChainParams<N>>;

impl<const N: usize, P: FdArm<N>> Embeds<FdModel<N, P>> for FdModel<N, P> {
    fn embedded(&self) -> &FdModel<N, P> {
        self
    }
    fn embedded_mut(&mut self) -> &mut FdModel<N, P> {
        self
    }
}

impl<const N: usize, P: FdArm<N>> HasArm<N> for FdModel<N, P> {
    type Params = P;
    fn arm_params(&self) -> &P {
        &self.nominal
    }
    fn arm_params_mut(&mut self) -> &mut P {
        &mut self.nominal
    }
}

impl<const N: usize, P: FdArm<N>> FdModel<N, P> {
    /// Set the inputs τ (`tau`) and q̄ (`q_meas`), as a master does through fmi2SetReal (for a
    /// model that embeds this one and drives it in-process).
    pub fn set_inputs(&mut self, tau: [f64; N], q_meas: [f64; N]) {
        self.tau = tau;
        self.q_meas = q_meas;
    }

    /// The diagnoser (after initialization).
    pub fn diagnoser(&self) -> Option<&Diagnoser<N, P::Arm>> {
        self.diag.as_ref()
    }

    fn out<T: Default>(&self, f: impl Fn(&Diagnoser<N, P::Arm>) -> T) -> T {
        self.diag.as_ref().map(f).unwrap_or_default()
    }

    /// Push changed tunable parameters (the thresholds) into a running diagnoser.
    fn retune(&mut self) {
        if let Some(d) = &mut self.diag {
            // The table's ranges already hold each value; the set as a whole was valid at
            // initialization and thresholds take part in no cross-parameter rule.
            let _ = d.set_params(self.params.clone());
        }
    }

    fn log_event(log: &mut Logger<'_>, e: &Event<N>, d: &Diagnoser<N, P::Arm>) {
        if !log.enabled(LOG_FAULT) {
            return;
        }
        let dt = d.dtau_hat();
        let dt = dt.as_slice();
        match e {
            Event::Detected { t, r_tau, r_q } => log.info(
                LOG_FAULT,
                format_args!(
                    "t = {t:.3} s: fault detected, r_tau = {r_tau:?}, r_q = {r_q:?}, dtau_hat = {dt:.2?} N.m"
                ),
            ),
            Event::Isolated { t, isolation, .. } => log.info(
                LOG_FAULT,
                format_args!(
                    "t = {t:.3} s: isolated {} (fault = {}), detected at t_fault = {:.3} s, dtau_hat = {dt:.2?} N.m",
                    describe(*isolation),
                    isolation.code(N),
                    d.t_fault(),
                ),
            ),
        }
    }
}

fn describe(i: Isolation) -> &'static str {
    match i {
        Isolation::None => "no fault",
        Isolation::Actuator(_) => "an actuator fault",
        Isolation::Sensor(_) => "a sensor fault",
        Isolation::SeveralActuators(_) => "several actuator faults",
        Isolation::Unknown => "a pattern that fits no single row of Table II",
    }
}

impl<const N: usize, P: FdArm<N>> Model for FdModel<N, P> {
    fn info() -> ModelInfo {
        P::info()
    }

    fn variables() -> Vec<Variable<Self>> {
        table::<Self, N, P>()
    }

    fn new(_context: &InstanceContext) -> Self {
        Self::with_nominal(P::default_nominal())
    }

    fn instantiate(context: &InstanceContext) -> Result<Self, ModelError> {
        let mut model = Self::with_nominal(P::from_context(context)?);
        let (values, source) = P::start_values(context)?;
        fmi2::variables::set_start_values(&mut model, &values, &source)?;
        Ok(model)
    }

    fn fixed_step(&self) -> f64 {
        self.params.discretisation.h
    }

    fn initialize(&mut self, start_time: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        let arm = self
            .nominal
            .build()
            .map_err(|e| ModelError(format!("nominal model: {e}")))?;
        let q0 = Vector::<N>::from(self.q_meas);
        let d = Diagnoser::new(arm, self.params.clone(), &q0, start_time)
            .map_err(|e| ModelError(e.to_string()))?;
        self.diag = Some(d);
        P::check_params(&self.params, log);
        log.info(
            Category::EVENTS,
            format_args!(
                "diagnoser initialized at t = {start_time} from q_meas = {:?}, law {:?}, h = {} s",
                self.q_meas, self.params.paper.law, self.params.discretisation.h
            ),
        );
        Ok(())
    }

    fn step(&mut self, time: f64, _h: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        let Some(d) = self.diag.as_mut() else {
            return Err(ModelError("stepped before initialization".into()));
        };
        if self.reset_diagnosis {
            d.reset_diagnosis();
        }
        let tau = Vector::<N>::from(self.tau);
        let q = Vector::<N>::from(self.q_meas);
        if let Some(e) = d.step(time, &tau, &q) {
            Self::log_event(log, &e, d);
        }
        Ok(())
    }
}

/// The model facts of an FD FMU: the units and categories every FD has, with its own names.
fn fd_info(
    model_name: &'static str,
    description: &'static str,
    documentation: &'static str,
) -> ModelInfo {
    let mut units = robot::fmi::units();
    let unit = |name, s, rad| fmi2::UnitDefinition {
        name,
        base: fmi2::BaseUnit {
            s,
            rad,
            ..Default::default()
        },
        display: vec![],
    };
    units.push(unit("1/s", -1, 0));
    units.push(unit("1/s2", -2, 0));
    units.push(unit("rad/s3", -3, 1));
    ModelInfo {
        model_name,
        model_identifier: model_name,
        description,
        author: "manipulator-fd project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT",
        units,
        // No Enumeration types: the switches are Integers with a range (README, "Integer
        // switches": libcosim does not expose FMI 2.0 Enumerations).
        enumerations: vec![],
        log_categories: vec![(
            "logFault",
            "Each new detection and isolation, with time, code and estimate",
        )],
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: 10.0,
            step_size: 1e-3,
        },
        documentation,
    }
}

impl FdArm<3> for Planar3Params {
    fn info() -> ModelInfo {
        fd_info(
            "ManipulatorFD",
            "Actuator and sensor fault diagnosis of a 3-link manipulator via higher order sliding-mode \
             observers (the paper of that title): UIO (4), GOS (15)-(18), filter (12), \
             residuals (13), (19)-(21), isolation by Table II, identification (14)",
            include_str!("fmu_doc.md"),
        )
    }
    fn default_params() -> FdParams<3> {
        defaults::params()
    }
    fn default_nominal() -> Self {
        defaults::nominal()
    }
    fn from_context(_context: &InstanceContext) -> Result<Self, ModelError> {
        Ok(defaults::nominal())
    }
    fn check_params(params: &FdParams<3>, log: &mut Logger<'_>) {
        if defaults::thresholds_off_their_step(params) {
            log.warn(format_args!(
                "internal_step = {} s differs from {} s, the step the default thresholds T_tau, T_q were calibrated at: calibrate them for this step",
                params.discretisation.h,
                defaults::H
            ));
        }
    }
}

impl<const N: usize> FdArm<N> for ChainParams<N> {
    /// Named `ManipulatorFD` in the binary: the packager names a robot's FMU
    /// `ManipulatorFD_<robot>` in its modelDescription (the binary serves any arm with N
    /// joints; the robot, its name included in the constant `robot`, comes from the resources,
    /// and the GUID hashes it).
    fn info() -> ModelInfo {
        fd_info(
            "ManipulatorFD",
            "Actuator and sensor fault diagnosis of a serial manipulator (resources/robot.urdf) via higher order \
             sliding-mode observers (the paper of that title): UIO (4), GOS (15)-(18), filter (12), \
             residuals (13), (19)-(21), isolation by Table II, identification (14)",
            include_str!("fmu_doc.md"),
        )
    }
    fn default_params() -> FdParams<N> {
        defaults::chain_params::<N>()
    }
    fn default_nominal() -> Self {
        ChainParams::example()
    }
    fn from_context(context: &InstanceContext) -> Result<Self, ModelError> {
        robot::fmi::read_robot::<N>(context.resource_dir.as_deref())
            .map(|(params, _)| params)
            .map_err(ModelError)
    }
    fn start_values(context: &InstanceContext) -> Result<(Vec<(String, f64)>, String), ModelError> {
        let values =
            robot::fmi::read_start_values(context.resource_dir.as_deref()).map_err(ModelError)?;
        Ok((
            values,
            format!("resources/{}", robot::fmi::START_VALUES_FILE),
        ))
    }
}

impl<const N: usize, P: FdArm<N>> FdModel<N, P> {
    /// A model with the default parameters and the nominal model `nominal`.
    fn with_nominal(nominal: P) -> Self {
        FdModel {
            params: P::default_params(),
            nominal,
            tau: [0.0; N],
            q_meas: [0.0; N],
            reset_diagnosis: false,
            diag: None,
        }
    }
}

/// The variable table of an FD FMU, for any model that embeds it (the FD's own FMU, the
/// composed system FMU).
pub fn table<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>() -> Vec<Variable<M>> {
    let v3 = Shape::Vector(N);
    let mut t = Table::<M>::new();
    // Inputs.
    t.real("tau", v3, "", |m, i| m.embedded().tau[i])
        .input(|m, i, x| m.embedded_mut().tau[i] = x)
        .unit("N.m")
        .describe(|i| {
            format!(
                "Commanded torque of joint {} (controller output, without the unknown fault)",
                i + 1
            )
        });
    t.real("q_meas", v3, "", |m, i| m.embedded().q_meas[i])
        .input(|m, i, x| m.embedded_mut().q_meas[i] = x)
        .unit("rad")
        .display_unit("deg")
        .describe(|i| format!("Measured position q̄ of joint {} (q + Δq)", i + 1));
    t.boolean(
        "reset_diagnosis",
        Shape::Scalar,
        "While true, the latched fault, t_fault and the detection episode are cleared at every step",
        |m, _| m.embedded().reset_diagnosis,
    )
    .input(|m, _, x| m.embedded_mut().reset_diagnosis = x);
    // Outputs.
    t.real("dtau_hat", v3, "", |m, i| {
        m.embedded().out(|d| d.dtau_hat()[i])
    })
    .output()
    .unit("N.m")
    .describe(|i| {
        format!(
            "Estimated actuator fault of joint {}: filtered B(q̄) z2, identification (14); the momentum observer's r with actuator_observer = 2",
            i + 1
        )
    });
    t.boolean("r_tau", v3, "", |m, i| m.embedded().out(|d| d.r_tau()[i]))
        .output()
        .describe(|i| {
            format!(
                "Actuator residual of joint {}: |dtau_hat| > T_tau (13)",
                i + 1
            )
        });
    t.boolean("r_q", v3, "", |m, i| m.embedded().out(|d| d.r_q()[i]))
        .output()
        .describe(|i| {
            format!(
                "Sensor residual of sensor {}: the column of Table I with (19)-(20)",
                i + 1
            )
        });
    t.boolean("q_jump", v3, "", |m, i| m.embedded().out(|d| d.q_jump()[i]))
        .output()
        .describe(|i| {
            format!(
                "q_meas[{}] jumped by more than T_jump over the last sample beyond the motion the UIO predicts: a sensor step (evidence for sensor {} in the latch)",
                i + 1,
                i + 1
            )
        });
    t.boolean("q_kink", v3, "", |m, i| m.embedded().out(|d| d.q_kink()[i]))
        .output()
        .describe(|i| {
            format!(
                "The slope of q_meas[{}] changed by more than T_kink, 25 samples ago, beyond what the commanded torque explains and unlike an acceleration step: a sensor ramp's start or end (within a fault's episode, evidence for sensor {} in the latch)",
                i + 1,
                i + 1
            )
        });
    t.real("kink_slope", v3, "", |m, i| {
        m.embedded().out(|d| d.kink_slope()[i])
    })
    .output()
    .unit("rad")
    .describe(|i| {
        format!(
            "Where q_kink[{}] is raised, the slope change of q_meas[{}] it found (rad per sample), 0 elsewhere; with T_kink[{}] at its smallest value, 1e-9, every sample's statistic, from which a threshold is calibrated",
            i + 1,
            i + 1,
            i + 1
        )
    });
    t.real("rho", Shape::Matrix(N, N), "", |m, k| {
        m.embedded().out(|d| d.rho_filtered()[(k % N, k / N)])
    })
    .output()
    .unit("rad/s2")
    .describe(|k| {
        let (i, j) = (k / N + 1, k % N + 1);
        if i == j {
            format!("Filtered local PD feedback (18) of GOS observer {i} on its own component {j}")
        } else {
            format!(
                "Filtered injection rho_{j}^({i}) of GOS observer {i} on component {j} (16)/(17)"
            )
        }
    });
    t.integer(
        "fault",
        Shape::Scalar,
        &format!("Isolated fault: the row of Table II with the most evidence in the isolation window, held until reset_diagnosis (replaced only by a row that refines it, after t_replace of net evidence): 0 none, i = actuator i (1..{N}), {N} + i = sensor i ({}..{}), \
         {} = several actuators (with actuator_faults_only), -1 = a pattern that fits no row of Table II", N + 1, 2 * N, 2 * N + 1),
        |m, _| m.embedded().out(|d| d.fault_code()),
    )
    .output();
    t.real(
        "t_fault",
        Shape::Scalar,
        "Detection time of the latched fault (first residual raised in its episode); -1 while fault = 0",
        |m, _| m.embedded().diag.as_ref().map_or(-1.0, |d| d.t_fault()),
    )
    .output()
    .unit("s");
    t.real("T_tau_eff", v3, "", |m, i| {
        let fd = m.embedded();
        fd.diag
            .as_ref()
            .map_or(fd.params.thresholds.t_tau[i], |d| d.t_tau_eff()[i])
    })
    .output()
    .unit("N.m")
    .describe(|i| {
        format!(
            "Threshold r_tau[{}] compares |dtau_hat| with: T_tau, plus with threshold_mode = 2 the filtered model-error bound c_g |g(q_meas)| + c_b |B(q_meas) v'| + T_rev exp(-|v|/v_rev)",
            i + 1
        )
    });
    t.real("T_q_eff", v3, "", |m, i| {
        let fd = m.embedded();
        fd.diag
            .as_ref()
            .map_or(fd.params.thresholds.t_q[i], |d| d.t_q_eff()[i])
    })
    .output()
    .unit("rad/s2")
    .describe(|i| {
        format!(
            "Threshold of component {} of every GOS observer's filtered injection in r_q: T_q, plus the filtered reversal allowance c_q_rev |v'| exp(-|v|/v_rev)",
            i + 1
        )
    });
    t.real("q_hat", v3, "", |m, i| m.embedded().out(|d| d.q_hat()[i]))
        .output()
        .unit("rad")
        .display_unit("deg")
        .describe(|i| {
            format!(
                "UIO position estimate χ̂1 of joint {} (4); q_meas with actuator_observer = 2",
                i + 1
            )
        });
    t.real("qd_hat", v3, "", |m, i| m.embedded().out(|d| d.qd_hat()[i]))
        .output()
        .unit("rad/s")
        .describe(|i| {
            format!(
                "UIO velocity estimate χ̂2 of joint {} (4); the differentiator's velocity with actuator_observer = 2",
                i + 1
            )
        });
    // The parameters, group by group of FdParams. A value reference is the variable's position in
    // this table, so the order is the FMU's and must not change: the paper's law comes first, and
    // the last two groups' later additions (v_stick, actuator_faults_only) come last.
    paper_law_variables::<M, N, P>(&mut t);
    actuator_variables::<M, N, P>(&mut t);
    discretisation_variables::<M, N, P>(&mut t);
    // The nominal robot model: the same names as the plant's robot parameters.
    P::add_parameters::<M, FdModel<N, P>>(&mut t, "nominal model of the observers");
    paper_gain_variables::<M, N, P>(&mut t);
    threshold_variables::<M, N, P>(&mut t);
    evidence_variables::<M, N, P>(&mut t);
    latch_variables::<M, N, P>(&mut t);
    evidence_stick_variables::<M, N, P>(&mut t);
    latch_scope_variables::<M, N, P>(&mut t);
    t.build()
}

/// [`PaperParams`](crate::fd::PaperParams), its first part: the law of every observer.
fn paper_law_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    t.integer(
        "law",
        Shape::Scalar,
        "Input law of the UIO and of the GOS observers: 1 = super-twisting (7), (17); 2 = suboptimal (10)-(11), (16)",
        |m, _| i32::from(m.embedded().params.paper.law),
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.law = Law::try_from(x).unwrap_or_default())
    .int_range(1, 2);
}

/// [`ActuatorEstimatorParams`](crate::fd::ActuatorEstimatorParams): the selector, the momentum
/// observer's parameters and the UIO's refinements.
fn actuator_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    let v3 = Shape::Vector(N);
    t.integer(
        "actuator_observer",
        Shape::Scalar,
        "What estimates the actuator faults dtau_hat: 1 = the paper's UIO (4) with law; 2 = the generalized-momentum observer r = K_O (p - p(0) - integral(tau + C^T qd - g - friction + r)), p = B(q_meas) qd (the GOS keeps law)",
        |m, _| i32::from(m.embedded().params.actuator.observer),
    )
    .parameter(|m, _, x| {
        m.embedded_mut().params.actuator.observer =
            ActuatorObserver::try_from(x).unwrap_or_default()
    })
    .int_range(1, 2);
    t.real("K_O", v3, "", |m, i| m.embedded().params.actuator.momentum.k_o[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.actuator.momentum.k_o[i] = x;
            m.embedded_mut().retune();
        })
        .unit("1/s")
        .range(1e-3, 1e4)
        .describe(|i| {
            format!(
                "Gain K_O of joint {} of the momentum observer (actuator_observer = 2): dr/dt = K_O (dtau - r)",
                i + 1
            )
        });
    t.boolean(
        "momentum_filter",
        Shape::Scalar,
        "With actuator_observer = 2: dtau_hat = the filter (12) of r instead of r itself",
        |m, _| m.embedded().params.actuator.momentum.filter,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.momentum.filter = x);
    t.boolean(
        "st_extrapolate_q",
        Shape::Scalar,
        "Super-twisting UIO (law = 1; beyond the paper): between samples, compare with q_meas extrapolated along qd_hat of the sample's start instead of q_meas held (a held q_meas biases dtau_hat with the velocity). commission sets it",
        |m, _| m.embedded().params.actuator.uio.st_extrapolate_q,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.uio.st_extrapolate_q = x);
    t.real(
        "st_chatter_cutoff",
        Shape::Scalar,
        "Super-twisting UIO (law = 1; beyond the paper): cut-off of a second-order Butterworth low-pass on B z2 before the filter (12), against the chattering it lets through; 0 = none. commission sets it",
        |m, _| m.embedded().params.actuator.uio.st_chatter_cutoff,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.uio.st_chatter_cutoff = x)
    .unit("Hz")
    .range(0.0, 499.0);
    t.real(
        "st_velocity_cutoff",
        Shape::Scalar,
        "Super-twisting UIO (law = 1; beyond the paper): cut-off of a first-order low-pass zbar1 of z1; the model's n(q, qd) is evaluated at qd_hat + zbar1 (the mean velocity of q_hat) instead of qd_hat, which a held q_meas biases under a large unknown input; 0 = qd_hat (the paper). commission sets it",
        |m, _| m.embedded().params.actuator.uio.st_velocity_cutoff,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.uio.st_velocity_cutoff = x)
    .unit("Hz")
    .range(0.0, 499.0);
    t.boolean(
        "st_coulomb_v_hat",
        Shape::Scalar,
        "Super-twisting UIO (law = 1; beyond the paper): the Coulomb term of the model's n at the differentiator's velocity instead of qd_hat (+ zbar1): where a joint dwells near zero velocity, what is left of the duty-cycle bias of qd_hat flips F_c tanh(qd/v_c) across the stick band. commission sets it for a chain FD",
        |m, _| m.embedded().params.actuator.uio.st_coulomb_v_hat,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.uio.st_coulomb_v_hat = x);
    t.real(
        "so_chatter_cutoff",
        Shape::Scalar,
        "Suboptimal UIO (law = 2; beyond the paper): cut-off of a second-order Butterworth low-pass on B z2 before the filter (12), against the wander of z2 near the velocity reversals; 0 = none. commission sets it",
        |m, _| m.embedded().params.actuator.uio.so_chatter_cutoff,
    )
    .parameter(|m, _, x| m.embedded_mut().params.actuator.uio.so_chatter_cutoff = x)
    .unit("Hz")
    .range(0.0, 499.0);
}

/// [`Discretisation`](crate::fd::Discretisation): the internal step h.
fn discretisation_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(
    t: &mut Table<M>,
) {
    t.real(
        "internal_step",
        Shape::Scalar,
        "Internal step h of the observers; must divide the 1 ms sample of the filter (12). The default thresholds are calibrated at 0.25 ms: another step with them is a warning at initialization",
        |m, _| m.embedded().params.discretisation.h,
    )
    .parameter(|m, _, x| m.embedded_mut().params.discretisation.h = x)
    .unit("s")
    .range(1e-5, 1e-3);
}

/// [`PaperParams`](crate::fd::PaperParams), the rest: the gains of the laws, the GOS local
/// feedback (18), the differentiator and the filter (12).
fn paper_gain_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    let v3 = Shape::Vector(N);
    t.real("lambda", v3, "", |m, i| {
        m.embedded().params.paper.gains.lambda[i]
    })
    .parameter(|m, i, x| m.embedded_mut().params.paper.gains.lambda[i] = x)
    .range(1e-6, 1e6)
    .unit("1/s")
    .describe(|i| {
        format!(
            "Super-twisting gain lambda of component {} (7), (17); (8) gives its lower bound",
            i + 1
        )
    });
    t.real("alpha", v3, "", |m, i| {
        m.embedded().params.paper.gains.alpha[i]
    })
    .parameter(|m, i, x| m.embedded_mut().params.paper.gains.alpha[i] = x)
    .range(1e-6, 1e6)
    .unit("rad/s2")
    .describe(|i| {
        format!(
            "Super-twisting gain alpha of component {} (7), (17): alpha > f+ (8)",
            i + 1
        )
    });
    t.real("U_M", v3, "", |m, i| m.embedded().params.paper.gains.u_m[i])
        .parameter(|m, i, x| m.embedded_mut().params.paper.gains.u_m[i] = x)
        .range(1e-6, 1e9)
        .unit("rad/s3")
        .describe(|i| {
            format!(
                "Suboptimal gain W = U_M of component {} (10), (16); bound (11)",
                i + 1
            )
        });
    t.real(
        "alpha_star",
        Shape::Scalar,
        "Suboptimal alpha* of (11), in (0, 3)",
        |m, _| m.embedded().params.paper.gains.alpha_star,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.gains.alpha_star = x)
    .range(1e-6, 3.0 - 1e-9);
    t.real(
        "beta",
        Shape::Scalar,
        "beta > 0 of the suboptimal sliding variable e2 + beta e1",
        |m, _| m.embedded().params.paper.gains.beta,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.gains.beta = x)
    .unit("1/s")
    .range(1e-6, 1e6);
    t.real(
        "Kp",
        Shape::Scalar,
        "Proportional gain Kp > 0 of the GOS local feedback (18)",
        |m, _| m.embedded().params.paper.local.kp,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.local.kp = x)
    .unit("1/s2")
    .range(1e-6, 1e6);
    t.real(
        "Kd",
        Shape::Scalar,
        "Derivative gain Kd > 0 of the GOS local feedback (18)",
        |m, _| m.embedded().params.paper.local.kd,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.local.kd = x)
    .unit("1/s")
    .range(1e-6, 1e6);
    t.real(
        "diff_L",
        Shape::Scalar,
        "Lipschitz constant L of the robust exact differentiator of q_meas (a bound on the magnitude of the highest derivative it does not estimate)",
        |m, _| m.embedded().params.paper.diff_l,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.diff_l = x)
    .range(1e-6, 1e9);
    t.real("z_max", v3, "", |m, i| m.embedded().params.paper.gains.z_max[i])
        .parameter(|m, i, x| m.embedded_mut().params.paper.gains.z_max[i] = x)
        .unit("rad/s2")
        .range(1e-9, 1e9)
        .describe(|i| {
            format!("Saturation of the suboptimal injection |z2| (and GOS rho) of component {}: keeps the law inside its domain after large transients", i + 1)
        });
    t.integer(
        "diff_order",
        Shape::Scalar,
        "Order of the robust exact differentiator of q_meas (1 or 2; 2 gives a smooth velocity at h = 1 ms)",
        |m, _| i32::from(m.embedded().params.paper.diff_order),
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.diff_order = DiffOrder::try_from(x).unwrap_or(DiffOrder::Second))
    .int_range(1, 2);
    // Filter (12).
    t.real(
        "filter_a",
        Shape::Scalar,
        "a of the filter (12): y[k] = b x[k] + a (y[k-1] + ... + y[k-5])",
        |m, _| m.embedded().params.paper.filter.a,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.filter.a = x)
    .range(0.0, 0.2 - 1e-9);
    t.real(
        "filter_b",
        Shape::Scalar,
        "b of the filter (12); 1 - 5a gives unity DC gain",
        |m, _| m.embedded().params.paper.filter.b,
    )
    .parameter(|m, _, x| m.embedded_mut().params.paper.filter.b = x)
    .range(1e-6, 100.0);
}

/// [`ThresholdParams`](crate::fd::ThresholdParams): T_τ, T_q and the configuration-aware
/// allowances.
fn threshold_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    let v3 = Shape::Vector(N);
    // Tunable: a user may retune them on line.
    t.real("T_tau", v3, "", |m, i| {
        m.embedded().params.thresholds.t_tau[i]
    })
    .tunable(|m, i, x| {
        m.embedded_mut().params.thresholds.t_tau[i] = x;
        m.embedded_mut().retune();
    })
    .unit("N.m")
    .range(1e-6, 1e6)
    .describe(|i| {
        format!(
            "Threshold T_tau of joint {} on |dtau_hat| (13), (21)",
            i + 1
        )
    });
    t.integer(
        "threshold_mode",
        Shape::Scalar,
        "Actuator thresholds: 1 = fixed T_tau (13); 2 = T_tau plus the model-error bound c_g |g_j(q_meas)| + c_b |(B(q_meas) v')_j| + T_rev exp(-|v_j|/v_rev), filtered by (12) like dtau_hat (output T_tau_eff; v, v' the differentiator's velocity and acceleration)",
        |m, _| i32::from(m.embedded().params.thresholds.mode),
    )
    .parameter(|m, _, x| {
        m.embedded_mut().params.thresholds.mode = ThresholdMode::try_from(x).unwrap_or_default()
    })
    .int_range(1, 2);
    t.real("c_g", v3, "", |m, i| m.embedded().params.thresholds.c_g[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.thresholds.c_g[i] = x;
            m.embedded_mut().retune();
        })
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "Relative uncertainty of the gravity torque of joint {} in its threshold (threshold_mode = 2)",
                i + 1
            )
        });
    // A parameter, not tunable: its rule with diff_order is checked at initialization.
    t.real("c_b", v3, "", |m, i| m.embedded().params.thresholds.c_b[i])
        .parameter(|m, i, x| m.embedded_mut().params.thresholds.c_b[i] = x)
        .range(0.0, 10.0)
        .describe(|i| {
            format!(
                "Relative uncertainty of the inertial torque (B v')_{} in the threshold of joint {} (threshold_mode = 2; 0 with diff_order = 1)",
                i + 1,
                i + 1
            )
        });
    t.real("T_rev", v3, "", |m, i| m.embedded().params.thresholds.t_rev[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.thresholds.t_rev[i] = x;
            m.embedded_mut().retune();
        })
        .unit("N.m")
        .range(0.0, 1e6)
        .describe(|i| {
            format!(
                "Threshold allowance of joint {} at a velocity reversal, weighted by exp(-|v|/v_rev) (threshold_mode = 2): the Coulomb term of the model switches on the observer's velocity there",
                i + 1
            )
        });
    t.real(
        "v_rev",
        Shape::Scalar,
        "Velocity width of the reversal allowance T_rev (threshold_mode = 2)",
        |m, _| m.embedded().params.thresholds.v_rev,
    )
    .parameter(|m, _, x| m.embedded_mut().params.thresholds.v_rev = x)
    .unit("rad/s")
    .range(1e-6, 1e3);
    t.real("T_q", v3, "", |m, i| m.embedded().params.thresholds.t_q[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.thresholds.t_q[i] = x;
            m.embedded_mut().retune();
        })
        .unit("rad/s2")
        .range(1e-6, 1e6)
        .describe(|i| {
            format!(
                "Threshold T_k of component {} on the filtered GOS injections (19)-(20)",
                i + 1
            )
        });
    t.real("c_q_rev", v3, "", |m, i| m.embedded().params.thresholds.c_q_rev[i])
        .parameter(|m, i, x| m.embedded_mut().params.thresholds.c_q_rev[i] = x)
        .range(0.0, 1e6)
        .describe(|i| {
            format!(
                "Beyond the paper: allowance of T_q[{}] at a velocity reversal of joint {} per unit of its acceleration, c_q_rev |v'| exp(-|v|/v_rev) filtered like the injections (output T_q_eff; 0: T_q fixed, the paper's; 0 with diff_order = 1): the Coulomb term of the observers' model switches on their velocity there",
                i + 1,
                i + 1
            )
        });
}

/// [`SensorEvidence`](crate::fd::SensorEvidence), its thresholds: T_jump, T_kink.
fn evidence_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    let v3 = Shape::Vector(N);
    t.real("T_jump", v3, "", |m, i| m.embedded().params.evidence.t_jump[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.evidence.t_jump[i] = x;
            m.embedded_mut().retune();
        })
        .unit("rad")
        .range(1e-9, 10.0)
        .describe(|i| {
            format!(
                "Jump threshold of q_meas[{}] over one 1 ms sample beyond the predicted motion: a step of sensor {} (isolation)",
                i + 1,
                i + 1
            )
        });
    t.real("T_kink", v3, "", |m, i| m.embedded().params.evidence.t_kink[i])
        .tunable(|m, i, x| {
            m.embedded_mut().params.evidence.t_kink[i] = x;
            m.embedded_mut().retune();
        })
        .unit("rad")
        .range(1e-9, 10.0)
        .describe(|i| {
            format!(
                "Kink threshold of q_meas[{}]: a change of its slope within one 1 ms sample (second difference against the mean of the 5 samples after and before) beyond this is a sensor {} ramp's start or end (isolation)",
                i + 1,
                i + 1
            )
        });
}

/// [`LatchParams`](crate::fd::LatchParams), its durations: t_settle to t_kink_memory.
fn latch_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    t.real(
        "t_settle",
        Shape::Scalar,
        "Residuals are held at 0 for this time after the start",
        |m, _| m.embedded().params.latch.t_settle,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_settle = x)
    .unit("s")
    .range(0.0, 1e6);
    t.real(
        "t_confirm",
        Shape::Scalar,
        "Least evidence (samples whose residual pattern resolves to one row of Table II) that latches that row at the end of an isolation window; least flagged time that latches fault = -1",
        |m, _| m.embedded().params.latch.t_confirm,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_confirm = x)
    .unit("s")
    .range(0.0, 10.0);
    t.real(
        "t_window",
        Shape::Scalar,
        "Isolation window opened by the first flag of an episode: at its end the row of Table II with the most evidence is latched",
        |m, _| m.embedded().params.latch.t_window,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_window = x)
    .unit("s")
    .range(0.001, 10.0);
    t.real(
        "t_persist",
        Shape::Scalar,
        "In an episode without a jump of q_meas: for this long from its first flag, the pattern of sensor j (with or without r_tau[j]) is evidence for sensor j, after it for actuator j (r_tau[j] raised without interruption for longer than this also makes r_tau = r_q = e_j actuator j)",
        |m, _| m.embedded().params.latch.t_persist,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_persist = x)
    .unit("s")
    .range(0.0, 10.0);
    t.real(
        "t_replace",
        Shape::Scalar,
        "Net evidence a refining row (sensor j to actuator j, actuator to several actuators, unknown to any row) needs to replace the latched fault",
        |m, _| m.embedded().params.latch.t_replace,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_replace = x)
    .unit("s")
    .range(0.0, 100.0);
    t.real(
        "t_kink_memory",
        Shape::Scalar,
        "A kink of q_meas[j] (q_kink) makes the residuals of an episode whose first flag comes up to this long after it evidence for sensor j: a light link's sensor ramp raises them only once its offset has grown",
        |m, _| m.embedded().params.latch.t_kink_memory,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.t_kink_memory = x)
    .unit("s")
    .range(0.0, 100.0);
}

/// [`SensorEvidence`](crate::fd::SensorEvidence), appended later: v_stick.
fn evidence_stick_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(
    t: &mut Table<M>,
) {
    t.real(
        "v_stick",
        Shape::Scalar,
        "Beyond the paper, for joints with dry friction: no kink of q_meas[j] where its velocity is below v_stick, and the kink test's Coulomb term at the differentiator's velocity (a joint that sticks and breaks away kinks; tanh of a noisy velocity flips in the stick band); 0: off",
        |m, _| m.embedded().params.evidence.v_stick,
    )
    .parameter(|m, _, x| m.embedded_mut().params.evidence.v_stick = x)
    .unit("rad/s")
    .range(0.0, 10.0);
}

/// [`LatchParams`](crate::fd::LatchParams), appended later: actuator_faults_only.
fn latch_scope_variables<M: Embeds<FdModel<N, P>>, const N: usize, P: FdArm<N>>(t: &mut Table<M>) {
    t.boolean(
        "actuator_faults_only",
        Shape::Scalar,
        &format!("Faults occur on actuators only: r_q is ignored and several r_tau at once isolate several actuator faults (fault = {})", 2 * N + 1),
        |m, _| m.embedded().params.latch.actuator_faults_only,
    )
    .parameter(|m, _, x| m.embedded_mut().params.latch.actuator_faults_only = x);
}

#[cfg(all(feature = "fmu-exports", feature = "chain-fmu-exports"))]
compile_error!("features fmu-exports and chain-fmu-exports export the same C symbols: choose one");

#[cfg(feature = "fmu-exports")]
fmi2::export_fmu!(crate::fmu::ManipulatorFd);

/// The number of joints of the chain FD's cdylib: `MANIPULATOR_JOINTS` at compile time
/// (`cargo build-fmu --robot` sets it from the URDF), 3 when unset.
#[cfg(feature = "chain-fmu-exports")]
pub const JOINTS: usize = robot::fmi::joints_from_env(option_env!("MANIPULATOR_JOINTS"));

#[cfg(feature = "chain-fmu-exports")]
fmi2::export_fmu!(crate::fmu::ChainFd<{ crate::fmu::JOINTS }>);
