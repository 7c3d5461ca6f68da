//! `ManipulatorFDSystem`: ManipulatorPlant and ManipulatorFD composed in one FMI 2.0
//! Co-Simulation FMU, the two Rust models stepped in-process (no container runtime).
//!
//! Each 1 ms coupling step from t: the diagnoser's inputs `tau`, `q_meas` hold the plant's
//! outputs at t; the plant and then the diagnoser advance to t + 1 ms on their own internal steps;
//! the plant's new outputs are copied to the diagnoser's inputs. This is the Jacobi scheme of the
//! project's Python master (`python/manipulator_fd/master.py`), and each model's internal step
//! times are computed as `start + n h`, as `crates/fmi2` computes them for a model's own FMU, so
//! the composed FMU gives bit for bit the numbers of the two FMUs coupled by that master.
//!
//! The variable table is the two models' tables (one declaration of each variable, through
//! [`Embeds`]): the diagnoser's variables keep their names, minus the two coupled inputs; the
//! plant's are prefixed with `plant.`.

#![deny(unsafe_code)]

use fmi2::{
    Causality, Embeds, EnumerationType, InstanceContext, Logger, Model, ModelError, ModelInfo,
    UnitDefinition, ValueReference, Variable,
};
use manipulator_fd::fmu::ManipulatorFd;
use manipulator_plant::{Plant, SAMPLE_TIME};
use serde::{Deserialize, Serialize};

/// Prefix of the plant's variables in the composed table.
pub const PLANT_PREFIX: &str = "plant.";

/// The diagnoser's inputs that the plant drives (the FD's `tau[i]`, `q_meas[i]`), hidden in
/// the composed FMU.
const COUPLED_FD_INPUTS: [&str; 2] = ["tau[", "q_meas["];

/// The coupling (communication) step of the two models: the plant controller's sample.
pub const COUPLING_STEP: f64 = SAMPLE_TIME;

/// The composed model: both models' whole state plus the internal step counters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct System {
    plant: Plant,
    fd: ManipulatorFd,
    /// Start time of the run [s].
    start_time: f64,
    /// Internal steps taken by each model since the start.
    plant_steps: u64,
    fd_steps: u64,
    /// Internal steps of each model per coupling step (set at initialization; 0 before).
    plant_per_coupling: u64,
    fd_per_coupling: u64,
}

impl Embeds<Plant> for System {
    fn embedded(&self) -> &Plant {
        &self.plant
    }
    fn embedded_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }
}

impl Embeds<ManipulatorFd> for System {
    fn embedded(&self) -> &ManipulatorFd {
        &self.fd
    }
    fn embedded_mut(&mut self) -> &mut ManipulatorFd {
        &mut self.fd
    }
}

impl System {
    /// The plant.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The diagnoser model.
    pub fn fd(&self) -> &ManipulatorFd {
        &self.fd
    }

    /// The diagnoser's inputs := the plant's outputs (the two connections of Fig. 1).
    fn couple(&mut self) {
        let (tau, q_meas) = (*self.plant.tau(), *self.plant.q_meas());
        self.fd.set_inputs(tau.into(), q_meas.into());
    }
}

/// Internal steps of `h` per coupling step, if `h` divides it.
fn steps_per_coupling(what: &str, h: f64) -> Result<u64, ModelError> {
    let ratio = COUPLING_STEP / h;
    let n = ratio.round();
    if n >= 1.0 && (ratio - n).abs() <= 1e-9 * ratio {
        Ok(n as u64)
    } else {
        Err(ModelError(format!(
            "{what} = {h} s must divide the coupling step of {COUPLING_STEP} s"
        )))
    }
}

/// Units, then enumerations, of both models, each name once.
fn merged<T: Clone>(a: Vec<T>, b: Vec<T>, name: impl Fn(&T) -> &str) -> Vec<T> {
    let mut out = a;
    for x in b {
        if !out.iter().any(|y| name(y) == name(&x)) {
            out.push(x);
        }
    }
    out
}

impl Model for System {
    fn info() -> ModelInfo {
        let (p, f) = (Plant::info(), ManipulatorFd::info());
        ModelInfo {
            model_name: "ManipulatorFDSystem",
            model_identifier: "ManipulatorFDSystem",
            description: "ManipulatorPlant and ManipulatorFD coupled in one FMU: the 3-link arm with its controller \
                          and fault injection, and the higher order sliding-mode fault diagnosis of its torques \
                          and measured positions",
            author: f.author,
            version: env!("CARGO_PKG_VERSION"),
            license: f.license,
            units: merged::<UnitDefinition>(f.units, p.units, |u| u.name),
            enumerations: merged::<EnumerationType>(f.enumerations, p.enumerations, |e| e.name),
            // The plant has no model categories, so the FD's keep their indices (logFault).
            log_categories: f
                .log_categories
                .into_iter()
                .chain(p.log_categories)
                .collect(),
            default_experiment: f.default_experiment,
            documentation: include_str!("doc.md"),
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        let plant = manipulator_plant::table::variables::<System>()
            .into_iter()
            .map(|mut v| {
                v.name = format!("{PLANT_PREFIX}{}", v.name);
                if v.causality == Causality::Output
                    && COUPLED_FD_INPUTS
                        .iter()
                        .any(|c| v.name[PLANT_PREFIX.len()..].starts_with(c))
                {
                    v.description
                        .push_str(" (drives the diagnoser's input of the same name)");
                }
                v
            });
        let fd = manipulator_fd::fmu::table::<System, 3, _>()
            .into_iter()
            .filter(|v| {
                !(v.causality == Causality::Input
                    && COUPLED_FD_INPUTS.iter().any(|c| v.name.starts_with(c)))
            });
        // The diagnoser's variables first: they are what a user of this FMU looks at.
        let mut vars: Vec<Variable<Self>> = fd.chain(plant).collect();
        for (k, v) in vars.iter_mut().enumerate() {
            v.vr = ValueReference(k as u32 + 1);
        }
        vars
    }

    fn new(context: &InstanceContext) -> Self {
        System {
            plant: Plant::new(context),
            fd: ManipulatorFd::new(context),
            start_time: 0.0,
            plant_steps: 0,
            fd_steps: 0,
            plant_per_coupling: 0,
            fd_per_coupling: 0,
        }
    }

    fn fixed_step(&self) -> f64 {
        COUPLING_STEP
    }

    fn initialize(&mut self, start_time: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        self.plant_per_coupling =
            steps_per_coupling("plant.internal_step", self.plant.fixed_step())?;
        self.fd_per_coupling = steps_per_coupling("internal_step", self.fd.fixed_step())?;
        self.plant
            .initialize(start_time, log)
            .map_err(|e| ModelError(format!("plant: {e}")))?;
        // The diagnoser starts its observers from the measurement at the start time.
        self.couple();
        self.fd
            .initialize(start_time, log)
            .map_err(|e| ModelError(format!("diagnoser: {e}")))?;
        self.start_time = start_time;
        self.plant_steps = 0;
        self.fd_steps = 0;
        Ok(())
    }

    fn step(&mut self, _time: f64, _h: f64, log: &mut Logger<'_>) -> Result<(), ModelError> {
        let hp = self.plant.fixed_step();
        for _ in 0..self.plant_per_coupling {
            let t = self.start_time + self.plant_steps as f64 * hp;
            self.plant.step(t, hp, log)?;
            self.plant_steps += 1;
        }
        let hf = self.fd.fixed_step();
        for _ in 0..self.fd_per_coupling {
            let t = self.start_time + self.fd_steps as f64 * hf;
            self.fd.step(t, hf, log)?;
            self.fd_steps += 1;
        }
        self.couple();
        Ok(())
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        self.plant.validate_state()?;
        self.fd.validate_state()?;
        let counters = (self.plant_per_coupling, self.fd_per_coupling);
        if counters == (0, 0) && self.plant_steps == 0 && self.fd_steps == 0 {
            return Ok(()); // taken before initialization
        }
        let expected = (
            steps_per_coupling("plant.internal_step", self.plant.fixed_step())?,
            steps_per_coupling("internal_step", self.fd.fixed_step())?,
        );
        // Both models have taken the same whole number of coupling steps.
        if counters == expected
            && self.plant_steps.is_multiple_of(expected.0)
            && self.plant_steps / expected.0 == self.fd_steps / expected.1
            && self.fd_steps.is_multiple_of(expected.1)
        {
            Ok(())
        } else {
            Err(ModelError(format!(
                "invalid system state: {} plant and {} diagnoser steps with {counters:?} per coupling step",
                self.plant_steps, self.fd_steps
            )))
        }
    }
}

#[cfg(feature = "fmu-exports")]
fmi2::export_fmu!(crate::System);

#[cfg(test)]
mod tests;
