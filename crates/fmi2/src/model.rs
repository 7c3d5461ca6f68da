//! The trait a model implements to become an FMI 2.0 Co-Simulation FMU.

use crate::log::Logger;
use crate::variables::{ModelInfo, Variable};
use serde::{Serialize, de::DeserializeOwned};
use std::fmt;
use std::path::PathBuf;

/// What the importer told `fmi2Instantiate` that a model may want to know.
#[derive(Clone, Debug, Default)]
pub struct InstanceContext {
    /// The instance name.
    pub instance_name: String,
    /// The FMU's `resources/` folder, decoded from the `file:` URI (None when not given).
    pub resource_dir: Option<PathBuf>,
}

/// An error of a model call, reported as `fmi2Error` with this message.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelError(pub String);

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ModelError {}

impl From<String> for ModelError {
    fn from(s: String) -> Self {
        ModelError(s)
    }
}

impl From<&str> for ModelError {
    fn from(s: &str) -> Self {
        ModelError(s.to_string())
    }
}

/// A model that holds the state of the model `P`: `P`'s variable table, written generic over
/// `M: Embeds<P>`, then serves `P`'s own FMU (every model embeds itself) and a composed FMU
/// that steps `P` in-process next to other models, with one declaration of each variable.
pub trait Embeds<P> {
    /// The embedded model.
    fn embedded(&self) -> &P;
    /// The embedded model, mutable.
    fn embedded_mut(&mut self) -> &mut P;
}

/// A Co-Simulation model. `crates/fmi2` turns an implementation into the exported C ABI
/// ([`crate::export_fmu!`]) and its modelDescription (`modelDescription` crate).
///
/// The whole model state is `Self`: it is cloned for `fmi2GetFMUstate` and serialized with serde
/// for `fmi2SerializeFMUstate`, so everything that evolves in time must live in it.
pub trait Model: Clone + Send + Serialize + DeserializeOwned + 'static {
    /// Static description (names, units, types, categories, default experiment).
    fn info() -> ModelInfo;

    /// The variable table. Built once per instance; value references are its order.
    fn variables() -> Vec<Variable<Self>>;

    /// A model with every variable at its start value.
    fn new(context: &InstanceContext) -> Self;

    /// The model `fmi2Instantiate` creates: [`Model::new`] unless the start values come from
    /// the FMU's resources (a robot description read from `context.resource_dir`), which can be
    /// missing or malformed. An error makes `fmi2Instantiate` return NULL with its message.
    /// The GUID hashes the start values of the model returned here, so a modelDescription
    /// written from other resources is refused.
    fn instantiate(context: &InstanceContext) -> Result<Self, ModelError> {
        Ok(Self::new(context))
    }

    /// The fixed internal step \[s\] the model advances by; read after initialization.
    fn fixed_step(&self) -> f64;

    /// Called by `fmi2ExitInitializationMode` at the start time: check the parameter set as a
    /// whole, build what depends on it and compute the outputs at `start_time`.
    fn initialize(&mut self, start_time: f64, log: &mut Logger<'_>) -> Result<(), ModelError>;

    /// Advance one internal step from `time` to `time + h` (`h == fixed_step()`). Must not
    /// allocate; format log messages only behind `log.enabled(..)`.
    fn step(&mut self, time: f64, h: f64, log: &mut Logger<'_>) -> Result<(), ModelError>;

    /// Extra consistency check of a deserialized state (beyond the checksum), e.g. array sizes.
    fn validate_state(&self) -> Result<(), ModelError> {
        Ok(())
    }
}
