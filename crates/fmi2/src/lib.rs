//! A generic FMI 2.0 Co-Simulation layer.
//!
//! A model implements [`Model`] and declares its variable table once ([`Table`]);
//! [`export_fmu!`] turns it into every exported `fmi2*` function of the standard. This crate is the
//! only place of the project with `unsafe` code: raw pointers from the importer are checked and
//! turned into safe calls here, and no panic crosses the C boundary.

pub mod ffi;
pub mod guid;
pub mod log;
pub mod model;
pub mod variables;

pub use log::{Category, Logger};
pub use model::{Embeds, InstanceContext, Model, ModelError};
pub use variables::{
    BaseUnit, Causality, DefaultExperiment, DisplayUnit, EnumItem, EnumerationType, Initial, Kind,
    ModelInfo, Shape, Start, Table, UnitDefinition, ValueReference, Variability, Variable,
};

pub mod abi;
mod export;
pub mod instance;
pub mod snapshot;
pub mod state;
