//! Robustness checks of the two built FMUs, shared by the conformance tests, the memory-checking
//! host (`src/bin/memcheck_host.rs`) and the fuzz target (`fuzz/`):
//!
//! - [`so`]: a built `.so` loaded as an importer loads it (dlopen, dlsym of all 34 FMI 2.0
//!   Co-Simulation functions) and an instance with a capturing logger;
//! - [`drive`]: the fuzz call-sequence interpreter, which decodes bytes into FMI calls on the
//!   generic C-ABI functions of `crates/fmi2` (linked as rlibs, so libFuzzer sees their coverage).
//!
//! This is host code that must call the C ABI: the `unsafe` here is the importer's side of it.

pub mod drive;
pub mod so;

use fmi2::Model;
use fmi2::{Causality, Kind, Variability};

/// The two FMUs of the project.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Which {
    /// ManipulatorFD (`libmanipulator_fd.so`).
    Fd,
    /// ManipulatorPlant (`libmanipulator_plant.so`).
    Plant,
    /// ManipulatorFDSystem (`libmanipulator_fd_system.so`): the two composed in one FMU.
    System,
}

impl Which {
    /// Every FMU.
    pub const ALL: [Which; 3] = [Which::Fd, Which::Plant, Which::System];

    /// File name of the built library in `<target>/fmu/release/`.
    pub fn library_file(self) -> &'static str {
        match self {
            Which::Fd => "libmanipulator_fd.so",
            Which::Plant => "libmanipulator_plant.so",
            Which::System => "libmanipulator_fd_system.so",
        }
    }

    /// The GUID the library checks in `fmi2Instantiate` (computed from the linked rlib).
    pub fn guid(self) -> String {
        match self {
            Which::Fd => fmi2::guid::guid::<manipulator_fd::fmu::ManipulatorFd>(),
            Which::Plant => fmi2::guid::guid::<manipulator_plant::Plant>(),
            Which::System => fmi2::guid::guid::<manipulator_fd_system::System>(),
        }
    }

    /// The variable table, without the accessors.
    pub fn variables(self) -> Vec<Var> {
        match self {
            Which::Fd => vars::<manipulator_fd::fmu::ManipulatorFd>(),
            Which::Plant => vars::<manipulator_plant::Plant>(),
            Which::System => vars::<manipulator_fd_system::System>(),
        }
    }

    /// The variable called `name`.
    pub fn var(self, name: &str) -> Var {
        self.variables()
            .into_iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{self:?} has no variable {name}"))
    }

    /// The first variable that satisfies `pred`.
    pub fn find(self, what: &str, pred: impl Fn(&Var) -> bool) -> Var {
        self.variables()
            .into_iter()
            .find(|v| pred(v))
            .unwrap_or_else(|| panic!("{self:?} has no {what}"))
    }
}

/// A variable of the table, as an importer reads it from modelDescription.xml.
#[derive(Clone, Debug)]
pub struct Var {
    /// Name.
    pub name: String,
    /// Value reference.
    pub vr: u32,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// "Real", "Integer", "Boolean", "String" or "Enumeration".
    pub type_name: &'static str,
    /// Whether the FMU accepts a value for it at all.
    pub settable: bool,
    /// Range of a Real.
    pub range: (Option<f64>, Option<f64>),
}

impl Var {
    /// Whether the variable is accessed through `fmi2{Get,Set}Integer`.
    pub fn is_integer(&self) -> bool {
        matches!(self.type_name, "Integer" | "Enumeration")
    }
}

fn vars<M: Model>() -> Vec<Var> {
    M::variables()
        .iter()
        .map(|v| Var {
            name: v.name.clone(),
            vr: v.vr.0,
            causality: v.causality,
            variability: v.variability,
            type_name: v.kind.type_name(),
            settable: v.kind.is_settable(),
            range: match v.kind {
                Kind::Real { min, max, .. } => (min, max),
                Kind::Integer { min, max, .. } => (min.map(f64::from), max.map(f64::from)),
                _ => (None, None),
            },
        })
        .collect()
}
