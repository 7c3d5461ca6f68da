//! `ManipulatorPlant`: the test bench of the fault-diagnosis FMU as an FMI 2.0 Co-Simulation FMU.
//!
//! An arm with N joints, its joint controller sampled at 1 ms with zero-order hold and torque
//! saturation, additive actuator and sensor faults (built-in and through inputs) and a sensor
//! model (noise, then resolver quantisation); dynamics from `crates/robot`, integrated with
//! classical RK4 on the internal step. One generic model, [`ArmPlant`], over the arm's parameter
//! set ([`PlantArm`]):
//!
//! - [`Plant`] = `ArmPlant<3, Planar3Params>`: the 3-link planar arm in a vertical plane (the
//!   COMAU SMART3-S2 constrained as in the paper, with representative parameters: the identified
//!   ones are not published), the project's `ManipulatorPlant` FMU;
//! - [`ChainPlant<N>`] = `ArmPlant<N, ChainParams<N>>`: any serial arm with N joints, read from
//!   the FMU's `resources/robot.urdf` (and `robot.toml`) at `fmi2Instantiate`, with plant
//!   defaults derived from the arm ([`chain`]).

#![deny(unsafe_code)]

mod arm;
pub mod chain;
pub mod fault;
mod rng;
pub mod table;

pub use arm::PlantArm;

use fault::{Fault, FaultKind};
use fmi2::{Category, InstanceContext, Logger, Model, ModelError};
use robot::fmi::ChainParams;
use robot::{Manipulator, Planar3Params, Vector, math};
use serde::{Deserialize, Serialize};

/// Controller sample time \[s\] (the SMART3-S2 controller of the paper runs at 1 kHz).
pub const SAMPLE_TIME: f64 = 1e-3;

/// Number of harmonics of the excitation trajectory (fixed, so that its coefficients are arrays).
pub const EXC_HARMONICS: usize = 5;

/// Which reference the built-in controller follows (FMU Integer `trajectory`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Trajectory {
    /// One sine per joint, `q_offset + q_amp sin(2π q_freq t)`: the paper's experiments.
    Reference = 1,
    /// A periodic excitation for identification: a finite Fourier series per joint.
    Excitation = 2,
}

/// Which torques drive the arm (FMU enumeration `ControllerKind`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ControllerKind {
    /// PD on the measured positions with gravity compensation.
    BuiltIn = 1,
    /// The input `tau_ext`.
    External = 2,
}

/// Parameters of a plant with N joints whose arm has the parameter set `P` (the FMU's
/// parameter variables). Every per-joint parameter is an array of N.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmPlantParams<const N: usize, P> {
    /// The true arm.
    pub robot: P,
    /// Internal integration step \[s\]; must divide the 1 ms sample.
    pub internal_step: f64,
    /// Controller selection.
    pub controller: ControllerKind,
    /// Proportional gains of the built-in controller [N.m/rad].
    #[serde(with = "robot::serde_array")]
    pub ctrl_kp: [f64; N],
    /// Derivative gains [N.m.s/rad].
    #[serde(with = "robot::serde_array")]
    pub ctrl_kd: [f64; N],
    /// Time constant of the controller's velocity filter \[s\].
    pub ctrl_tv: f64,
    /// Gravity compensation g(q̄) in the built-in controller.
    pub ctrl_gravity: bool,
    /// Motor torque limits [N.m].
    #[serde(with = "robot::serde_array")]
    pub tau_max: [f64; N],
    /// Reference: offset per joint \[rad\].
    #[serde(with = "robot::serde_array")]
    pub q_offset: [f64; N],
    /// Reference: sine amplitude per joint \[rad\].
    #[serde(with = "robot::serde_array")]
    pub q_amp: [f64; N],
    /// Reference: sine frequency per joint \[Hz\].
    #[serde(with = "robot::serde_array")]
    pub q_freq: [f64; N],
    /// Reference: duration of the smooth start (1 − cos) \[s\].
    pub t_ramp: f64,
    /// Which reference the controller follows.
    pub trajectory: Trajectory,
    /// Excitation: base frequency f_f of the Fourier series \[Hz\]; its period is 1 / f_f.
    pub exc_freq: f64,
    /// Excitation: sine coefficients a_ik, velocity amplitudes [rad/s] (joint i, harmonic k).
    #[serde(with = "robot::serde_array")]
    pub exc_a: [[f64; EXC_HARMONICS]; N],
    /// Excitation: cosine coefficients b_ik [rad/s].
    #[serde(with = "robot::serde_array")]
    pub exc_b: [[f64; EXC_HARMONICS]; N],
    /// The built-in fault.
    pub fault: Fault,
    /// Quantisation step of the position measurement per joint \[rad\] (0: none).
    #[serde(with = "robot::serde_array")]
    pub quant_step: [f64; N],
    /// Standard deviation of the position noise per joint \[rad\].
    #[serde(with = "robot::serde_array")]
    pub noise_std: [f64; N],
    /// Seed of the noise.
    pub noise_seed: i32,
}

/// The largest viscous rate × internal step the plant's RK4 is run at: its stability interval
/// on the negative real axis ends at 2.785.
pub const MAX_VISCOUS_RATE_STEP: f64 = 2.5;

/// Whether RK4 at `p.internal_step` integrates every joint of `arm` stably at the reference's
/// start q_offset: each joint's viscous rate F_v,j (B⁻¹)_jj, the real eigenvalue of a joint
/// whose own torque moves it with the rest of the arm free, times the step at most
/// [`MAX_VISCOUS_RATE_STEP`]. (The Coulomb term's slope F_c / v_c is steeper still, but
/// bounded: past it the arm chatters within ±v_c instead of diverging.) A light joint with
/// damping (a gripper with no drive data) fails it and would diverge within milliseconds; the
/// error names the joint and what to give.
pub fn check_integrable<const N: usize, P: PlantArm<N>>(
    p: &ArmPlantParams<N, P>,
    arm: &P::Arm,
) -> Result<(), String> {
    let q = Vector::<N>::from(p.q_offset);
    let Some(b) = arm.inertia(&q).cholesky() else {
        return Err(format!(
            "the arm's inertia B(q_offset = {:?}) is not positive definite",
            p.q_offset
        ));
    };
    let b_inv = b.inverse();
    for j in 0..N {
        let rate = p.robot.viscous(j) * b_inv[(j, j)];
        if rate * p.internal_step > MAX_VISCOUS_RATE_STEP {
            return Err(format!(
                "{}: its viscous friction decays at F_v (B⁻¹)_jj = {rate:.0} 1/s at q_offset, \
                 too fast for the plant's RK4 at internal_step = {} s (rate × step {:.1} > {MAX_VISCOUS_RATE_STEP}): \
                 give the joint's drive in the side file (jm and kr: the rotor's kr² jm adds to its inertia), \
                 lower its damping, or make it a fixed joint",
                p.robot.joint_name(j),
                p.internal_step,
                rate * p.internal_step
            ));
        }
    }
    Ok(())
}

/// The parameters of the 3-link plant [`Plant`].
pub type PlantParams = ArmPlantParams<3, Planar3Params>;

/// The parameters of a chain plant [`ChainPlant`].
pub type ChainPlantParams<const N: usize> = ArmPlantParams<N, ChainParams<N>>;

impl<const N: usize, P: PlantArm<N>> Default for ArmPlantParams<N, P> {
    /// The start values of a model that reads no resources: [`PlantArm::default_params`].
    fn default() -> Self {
        P::default_params()
    }
}

/// Default base frequency of the excitation \[Hz\]: a 10 s period, five harmonics up to 0.5 Hz,
/// the band of the default reference (0.2-0.5 Hz), well below the controller's 4 Hz.
pub const EXC_FREQ: f64 = 0.1;

/// Default sine coefficients a_ik of the 3-link's excitation [rad/s] (row: joint, column:
/// harmonic).
///
/// With [`EXC_B`], the minimum of the condition number of the column-scaled regressor of the
/// 14 base parameters of the nominal arm over one period (perfect tracking), found numerically
/// under |q − q_offset| ≤ (0.8, 1.0, 1.2) rad, |q̇| ≤ (0.8, 1.2, 2.0) rad/s, |q̈| ≤ (1.5, 3, 6) rad/s²
/// (about the envelope of trajectory 1), |τ| ≤ half the limits and Σ_k b_ik / k = 0 (the orbit
/// passes through q_offset at t = 0, so the start ramp only fades the motion in), then rounded to
/// 0.01: condition number 3.0; peaks |q − q_offset| = (0.47, 0.83, 1.21) rad, |q̇| = (0.72, 1.22,
/// 1.97) rad/s, |q̈| = (1.51, 1.86, 3.62) rad/s², |τ| ≈ (401, 115, 6.1) N·m.
pub const EXC_A: [[f64; EXC_HARMONICS]; 3] = [
    [-0.01, -0.18, 0.1, 0.18, 0.07],
    [0.03, 0.1, 0.02, 0.0, 0.14],
    [-0.66, -0.05, -0.66, -0.24, -0.3],
];

/// Default cosine coefficients b_ik of the 3-link's excitation [rad/s], see [`EXC_A`].
pub const EXC_B: [[f64; EXC_HARMONICS]; 3] = [
    [-0.11, 0.14, 0.14, 0.06, -0.11],
    [-0.29, 0.56, -0.06, -0.12, 0.3],
    [0.01, -0.22, 0.14, -0.1, 0.39],
];

/// The plant FMU's model for an arm with N joints and the parameter set `P`.
#[derive(Clone, Debug, Serialize, Deserialize)]
// PlantArm's supertraits already bound P and P::Arm by Serialize + DeserializeOwned.
#[serde(bound = "")]
pub struct ArmPlant<const N: usize, P: PlantArm<N>> {
    /// Parameters.
    pub p: ArmPlantParams<N, P>,
    // Inputs.
    #[serde(with = "robot::serde_array")]
    dtau_in: [f64; N],
    #[serde(with = "robot::serde_array")]
    dq_in: [f64; N],
    #[serde(with = "robot::serde_array")]
    tau_ext: [f64; N],
    // Built at initialization.
    arm: Option<P::Arm>,
    steps_per_sample: u64,
    steps: u64,
    // Continuous state.
    q: Vector<N>,
    qd: Vector<N>,
    // Sampled signals, held between samples.
    tau_cmd: Vector<N>,
    q_meas: Vector<N>,
    q_ref: Vector<N>,
    dtau_applied: Vector<N>,
    dq_applied: Vector<N>,
    v_filt: Vector<N>,
    q_meas_prev: Vector<N>,
    noise: rng::Gaussian,
}

/// The 3-link plant, the project's `ManipulatorPlant` FMU.
pub type Plant = ArmPlant<3, Planar3Params>;

/// The plant of any serial arm with N joints, read from the FMU's `resources/robot.urdf`.
pub type ChainPlant<const N: usize> = ArmPlant<N, ChainParams<N>>;

impl<const N: usize, P: PlantArm<N>> ArmPlant<N, P> {
    /// A plant with the parameters `p`, every input and output zero, not initialized.
    pub fn with_params(p: ArmPlantParams<N, P>) -> Self {
        ArmPlant {
            p,
            dtau_in: [0.0; N],
            dq_in: [0.0; N],
            tau_ext: [0.0; N],
            arm: None,
            steps_per_sample: 1,
            steps: 0,
            q: Vector::zeros(),
            qd: Vector::zeros(),
            tau_cmd: Vector::zeros(),
            q_meas: Vector::zeros(),
            q_ref: Vector::zeros(),
            dtau_applied: Vector::zeros(),
            dq_applied: Vector::zeros(),
            v_filt: Vector::zeros(),
            q_meas_prev: Vector::zeros(),
            noise: rng::Gaussian::new(1),
        }
    }

    /// True joint positions q \[rad\].
    pub fn q(&self) -> &Vector<N> {
        &self.q
    }
    /// True joint velocities q̇ [rad/s].
    pub fn qd(&self) -> &Vector<N> {
        &self.qd
    }
    /// Commanded torque τ (the controller output a diagnoser sees) [N.m].
    pub fn tau(&self) -> &Vector<N> {
        &self.tau_cmd
    }
    /// Measured positions q̄ \[rad\].
    pub fn q_meas(&self) -> &Vector<N> {
        &self.q_meas
    }
    /// Reference positions of the current sample \[rad\].
    pub fn q_ref(&self) -> &Vector<N> {
        &self.q_ref
    }
    /// Actuator fault applied over the current sample [N.m].
    pub fn dtau_applied(&self) -> &Vector<N> {
        &self.dtau_applied
    }
    /// Sensor fault applied to the current measurement \[rad\].
    pub fn dq_applied(&self) -> &Vector<N> {
        &self.dq_applied
    }
    /// Set the actuator fault input `dtau` (as the FMU input does).
    pub fn set_dtau_input(&mut self, dtau: [f64; N]) {
        self.dtau_in = dtau;
    }
    /// Set the sensor fault input `dq`.
    pub fn set_dq_input(&mut self, dq: [f64; N]) {
        self.dq_in = dq;
    }

    /// Reference position and velocity at `t` of the selected trajectory.
    fn reference(&self, t: f64) -> (Vector<N>, Vector<N>) {
        match self.p.trajectory {
            Trajectory::Reference => self.sine_reference(t),
            Trajectory::Excitation => {
                let [q, qd, _] = self.excitation(t);
                (q, qd)
            }
        }
    }

    /// The smooth start s(t), ṡ and s̈: the quintic s = 10x³ − 15x⁴ + 6x⁵, x = t / t_ramp, for
    /// t < t_ramp, then 1. Its ṡ and s̈ vanish at both ends, so the reference's acceleration is
    /// continuous: a fade-in whose s̈ steps at t_ramp (as ½(1 − cos πx) does, by π²/2 / t_ramp²)
    /// kicks the arm at the end of its start, a transient the observers answer and a fault-free
    /// commissioning log does not contain.
    fn start_ramp(&self, t: f64) -> (f64, f64, f64) {
        let tr = self.p.t_ramp;
        if t < tr && tr > 0.0 {
            let x = t / tr;
            let u = 1.0 - x;
            (
                x * x * x * (10.0 - 15.0 * x + 6.0 * x * x),
                30.0 * x * x * u * u / tr,
                60.0 * x * u * (1.0 - 2.0 * x) / (tr * tr),
            )
        } else {
            (1.0, 0.0, 0.0)
        }
    }

    /// Trajectory 1 at `t`: offset + amplitude·sin(2πft), faded in smoothly.
    fn sine_reference(&self, t: f64) -> (Vector<N>, Vector<N>) {
        let p = &self.p;
        let (s, ds, _) = self.start_ramp(t);
        let mut q = Vector::zeros();
        let mut qd = Vector::zeros();
        for i in 0..N {
            let w = 2.0 * std::f64::consts::PI * p.q_freq[i];
            let (sn, cs) = math::sin_cos(w * t);
            q[i] = p.q_offset[i] + p.q_amp[i] * sn * s;
            qd[i] = p.q_amp[i] * (w * cs * s + sn * ds);
        }
        (q, qd)
    }

    /// Trajectory 2 at `t`: [q, q̇, q̈] of the excitation q = q_offset + s(t) Δ(t) with the
    /// finite Fourier series (Swevers et al.)
    /// Δ_i(t) = Σ_k a_ik / (ω_f k) sin(ω_f k t) − b_ik / (ω_f k) cos(ω_f k t), ω_f = 2π exc_freq,
    /// so a_ik, b_ik are the amplitudes of Δ̇. The start ramp s makes the arm start at rest at
    /// q_offset; q̇ and q̈ are the exact derivatives (product rule with ṡ, s̈).
    pub fn excitation(&self, t: f64) -> [Vector<N>; 3] {
        let p = &self.p;
        let (s, ds, dds) = self.start_ramp(t);
        let [d, dd, ddd] = fourier(p.exc_freq, &p.exc_a, &p.exc_b, t);
        let q = Vector::from(p.q_offset) + s * d;
        let qd = s * dd + ds * d;
        let qdd = s * ddd + 2.0 * ds * dd + dds * d;
        [q, qd, qdd]
    }

    fn arm(&self) -> &P::Arm {
        // initialize() builds it before the first step; a state without it is rejected by
        // validate_state(), so this holds whenever step() runs.
        self.arm
            .as_ref()
            .expect("plant stepped before initialization")
    }

    /// Built-in fault on `kind` at `t`, as a vector.
    fn builtin(&self, kind: FaultKind, t: f64) -> Vector<N> {
        let f = &self.p.fault;
        let mut v = Vector::zeros();
        if f.kind == kind {
            v[f.joint.saturating_sub(1).min(N.saturating_sub(1))] = f.value_at(t);
        }
        v
    }

    /// Actuator fault at `t`: built-in plus input.
    fn actuator_fault(&self, t: f64) -> Vector<N> {
        self.builtin(FaultKind::Actuator, t) + Vector::from(self.dtau_in)
    }

    /// Sensor fault at `t`: built-in plus input.
    fn sensor_fault(&self, t: f64) -> Vector<N> {
        self.builtin(FaultKind::Sensor, t) + Vector::from(self.dq_in)
    }

    /// Sample at `t`: sensors (noise, quantisation, sensor fault), faults, controller.
    fn sample(&mut self, t: f64, first: bool) {
        let (q_ref, qd_ref) = self.reference(t);
        self.q_ref = q_ref;
        self.dtau_applied = self.actuator_fault(t);
        let dq = self.sensor_fault(t);
        self.dq_applied = dq;
        for i in 0..N {
            let noisy = self.q[i] + self.p.noise_std[i] * self.noise.sample();
            let step = self.p.quant_step[i];
            let quantised = if step > 0.0 {
                step * (noisy / step).round()
            } else {
                noisy
            };
            self.q_meas[i] = quantised + dq[i];
        }
        // Velocity for the controller: backward difference of the measurement, first-order
        // low-pass with time constant ctrl_tv (discretised exactly for a held input).
        if first {
            self.q_meas_prev = self.q_meas;
            self.v_filt = Vector::zeros();
        }
        let v_raw = (self.q_meas - self.q_meas_prev) / SAMPLE_TIME;
        let k = 1.0 - math::exp(-SAMPLE_TIME / self.p.ctrl_tv.max(1e-9));
        self.v_filt += k * (v_raw - self.v_filt);
        self.q_meas_prev = self.q_meas;
        let raw = if self.p.controller == ControllerKind::External {
            Vector::from(self.tau_ext)
        } else {
            let p = &self.p;
            let e = q_ref - self.q_meas;
            let ed = qd_ref - self.v_filt;
            let g = if p.ctrl_gravity {
                self.arm().gravity(&self.q_meas)
            } else {
                Vector::zeros()
            };
            Vector::from_fn(|i, _| p.ctrl_kp[i] * e[i] + p.ctrl_kd[i] * ed[i] + g[i])
        };
        self.tau_cmd = Vector::from_fn(|i, _| raw[i].clamp(-self.p.tau_max[i], self.p.tau_max[i]));
    }

    /// q̈ of the true arm under the applied torque τ + Δτ.
    fn accel(&self, q: &Vector<N>, qd: &Vector<N>, tau: &Vector<N>) -> Vector<N> {
        self.arm().forward_dynamics(q, qd, tau)
    }
}

/// Δ(t), Δ̇(t), Δ̈(t) of the finite Fourier series of trajectory 2 (no offset, no start ramp):
/// Δ_i = Σ_k (a_ik sin(ω_f k t) − b_ik cos(ω_f k t)) / (ω_f k), ω_f = 2π `freq`.
pub fn fourier<const N: usize>(
    freq: f64,
    a: &[[f64; EXC_HARMONICS]; N],
    b: &[[f64; EXC_HARMONICS]; N],
    t: f64,
) -> [Vector<N>; 3] {
    let wf = 2.0 * std::f64::consts::PI * freq;
    // sin, cos of ω_f k t for every harmonic, shared by the joints.
    let mut sc = [(0.0, 0.0); EXC_HARMONICS];
    for (k, v) in sc.iter_mut().enumerate() {
        *v = math::sin_cos(wf * (k + 1) as f64 * t);
    }
    let (mut d, mut dd, mut ddd) = (Vector::zeros(), Vector::zeros(), Vector::zeros());
    for i in 0..N {
        for (k, &(sn, cs)) in sc.iter().enumerate() {
            let wk = wf * (k + 1) as f64;
            let (a, b) = (a[i][k], b[i][k]);
            d[i] += (a * sn - b * cs) / wk;
            dd[i] += a * cs + b * sn;
            ddd[i] += wk * (b * cs - a * sn);
        }
    }
    [d, dd, ddd]
}

impl TryFrom<i32> for Trajectory {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(Trajectory::Reference),
            2 => Ok(Trajectory::Excitation),
            _ => Err(v),
        }
    }
}

impl TryFrom<i32> for ControllerKind {
    type Error = i32;
    fn try_from(v: i32) -> Result<Self, i32> {
        match v {
            1 => Ok(ControllerKind::BuiltIn),
            2 => Ok(ControllerKind::External),
            _ => Err(v),
        }
    }
}

impl<const N: usize, P: PlantArm<N>> fmi2::Embeds<ArmPlant<N, P>> for ArmPlant<N, P> {
    fn embedded(&self) -> &ArmPlant<N, P> {
        self
    }
    fn embedded_mut(&mut self) -> &mut ArmPlant<N, P> {
        self
    }
}

impl<const N: usize, P: PlantArm<N>> robot::fmi::HasArm<N> for ArmPlant<N, P> {
    type Params = P;
    fn arm_params(&self) -> &P {
        &self.p.robot
    }
    fn arm_params_mut(&mut self) -> &mut P {
        &mut self.p.robot
    }
}

impl<const N: usize, P: PlantArm<N>> Model for ArmPlant<N, P> {
    fn info() -> fmi2::ModelInfo {
        P::info()
    }

    fn variables() -> Vec<fmi2::Variable<Self>> {
        table::arm_variables::<N, P, Self>()
    }

    fn new(_context: &InstanceContext) -> Self {
        Self::with_params(P::default_params())
    }

    fn instantiate(context: &InstanceContext) -> Result<Self, ModelError> {
        Ok(Self::with_params(P::instantiate(context)?))
    }

    fn fixed_step(&self) -> f64 {
        self.p.internal_step
    }

    fn initialize(&mut self, start_time: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        let arm = self.p.robot.build().map_err(ModelError)?;
        let ratio = SAMPLE_TIME / self.p.internal_step;
        let n = ratio.round();
        if (ratio - n).abs() > 1e-9 * ratio.max(1.0) || n < 1.0 {
            return Err(ModelError(format!(
                "internal_step = {} must divide the controller sample of {SAMPLE_TIME} s",
                self.p.internal_step
            )));
        }
        self.p.fault.validate(N).map_err(ModelError)?;
        check_integrable(&self.p, &arm).map_err(ModelError)?;
        if self.p.trajectory == Trajectory::Excitation
            && !(self.p.exc_freq.is_finite() && self.p.exc_freq > 0.0)
        {
            return Err(ModelError(format!(
                "exc_freq = {} must be > 0 for the excitation trajectory",
                self.p.exc_freq
            )));
        }
        self.arm = Some(arm);
        self.steps_per_sample = n as u64;
        self.steps = 0;
        self.noise = rng::Gaussian::new(self.p.noise_seed as u32 as u64);
        let (q0, qd0) = self.reference(start_time);
        self.q = q0;
        self.qd = qd0;
        self.sample(start_time, true);
        log.info(
            Category::EVENTS,
            format_args!(
                "plant initialized at q = {:?} rad, fault kind {:?}",
                self.q.as_slice(),
                self.p.fault.kind
            ),
        );
        Ok(())
    }

    fn step(&mut self, time: f64, h: f64, _log: &mut Logger<'_>) -> Result<(), ModelError> {
        if self.steps.is_multiple_of(self.steps_per_sample) {
            // A sample interval starts: the actuator fault input set by the master at this
            // communication point acts over the interval (the built-in fault is unchanged).
            self.dtau_applied = self.actuator_fault(time);
        }
        let tau = self.tau_cmd + self.dtau_applied;
        // Classical RK4 on (q, q̇) with the torque held over the step (zero-order hold).
        let (q, qd) = (self.q, self.qd);
        let k1v = self.accel(&q, &qd, &tau);
        let k1q = qd;
        let (q2, qd2) = (q + 0.5 * h * k1q, qd + 0.5 * h * k1v);
        let k2v = self.accel(&q2, &qd2, &tau);
        let k2q = qd2;
        let (q3, qd3) = (q + 0.5 * h * k2q, qd + 0.5 * h * k2v);
        let k3v = self.accel(&q3, &qd3, &tau);
        let k3q = qd3;
        let (q4, qd4) = (q + h * k3q, qd + h * k3v);
        let k4v = self.accel(&q4, &qd4, &tau);
        let k4q = qd4;
        self.q = q + h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
        self.qd = qd + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if !(self.q.iter().all(|x| x.is_finite()) && self.qd.iter().all(|x| x.is_finite())) {
            return Err(ModelError(
                "the arm's state is no longer finite (unstable parameter set?)".into(),
            ));
        }
        self.steps += 1;
        if self.steps.is_multiple_of(self.steps_per_sample) {
            self.sample(time + h, false);
        }
        Ok(())
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        match &self.arm {
            Some(_) if self.steps_per_sample >= 1 => Ok(()),
            None => Ok(()), // taken before initialization: initialize() builds the arm
            _ => Err(ModelError(
                "invalid plant state: zero steps per sample".into(),
            )),
        }
    }
}

/// The number of joints of the chain plant's FMU binary (feature `chain-fmu-exports`): the
/// decimal `MANIPULATOR_JOINTS` at compile time, 2..=7, 3 when unset.
#[cfg(feature = "chain-fmu-exports")]
pub const JOINTS: usize = robot::fmi::joints_from_env(option_env!("MANIPULATOR_JOINTS"));

#[cfg(all(feature = "fmu-exports", feature = "chain-fmu-exports"))]
compile_error!(
    "features fmu-exports (the 3-link Plant) and chain-fmu-exports (ChainPlant<MANIPULATOR_JOINTS>) \
     both export the fmi2* symbols of one library: enable one of them"
);

#[cfg(all(feature = "fmu-exports", not(feature = "chain-fmu-exports")))]
fmi2::export_fmu!(crate::Plant);

#[cfg(all(feature = "chain-fmu-exports", not(feature = "fmu-exports")))]
fmi2::export_fmu!(crate::ChainPlant<{ crate::JOINTS }>);
