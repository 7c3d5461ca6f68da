//! The parts of the FMI 2.0 `modelDescription.xml` schema this project writes, as serde types.
//!
//! Field order is the order of the FMI 2.0 XSD (`fmi2ModelDescription.xsd` and the files it
//! includes): attributes first (quick-xml requires them before child elements; their order does
//! not matter to the XSD but follows it), then child elements in the XSD's `xs:sequence` order.
//! Attributes prefixed `@` in the serde names; optional ones are left out when `None`.

use crate::xs;
use serde::{Deserialize, Serialize};

/// The root element `fmiModelDescription`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct FmiModelDescription {
    /// `fmiVersion`, always `"2.0"`.
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// `modelName`.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// `guid`, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
    #[serde(rename = "@guid")]
    pub guid: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `author`.
    #[serde(rename = "@author", default, skip_serializing_if = "Option::is_none")]
    pub author: Option<String>,
    /// `version`.
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    /// `license`.
    #[serde(rename = "@license", default, skip_serializing_if = "Option::is_none")]
    pub license: Option<String>,
    /// `generationTool`.
    #[serde(
        rename = "@generationTool",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_tool: Option<String>,
    /// `generationDateAndTime` (xs:dateTime, UTC), written only for reproducible builds
    /// (`SOURCE_DATE_EPOCH`).
    #[serde(
        rename = "@generationDateAndTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention`: `"structured"` (names like `tau[1]`).
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    /// `numberOfEventIndicators`: 0 for Co-Simulation.
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,
    /// The `CoSimulation` element.
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    /// `UnitDefinitions`, left out when no unit is declared (the XSD wants at least one `Unit`).
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub unit_definitions: Option<UnitDefinitions>,
    /// `TypeDefinitions`, left out when empty.
    #[serde(
        rename = "TypeDefinitions",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub type_definitions: Option<TypeDefinitions>,
    /// `LogCategories`.
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub log_categories: Option<LogCategories>,
    /// `DefaultExperiment`.
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// `ModelVariables`.
    #[serde(rename = "ModelVariables")]
    pub model_variables: ModelVariables,
    /// `ModelStructure`.
    #[serde(rename = "ModelStructure")]
    pub model_structure: ModelStructure,
}

/// The `CoSimulation` element: capability flags, all written explicitly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library's name in `binaries/<platform>/`.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs")]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder")]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (sic, the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously")]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate")]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate")]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative")]
    pub provides_directional_derivative: bool,
}

/// `UnitDefinitions`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct UnitDefinitions {
    /// The units.
    #[serde(rename = "Unit")]
    pub units: Vec<Unit>,
}

/// `Unit`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// `name`, e.g. `N.m`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `BaseUnit`.
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
    /// `DisplayUnit`s.
    #[serde(rename = "DisplayUnit", default, skip_serializing_if = "Vec::is_empty")]
    pub display_units: Vec<DisplayUnit>,
}

/// `BaseUnit`: SI exponents (left out when 0), factor and offset (left out when 1 and 0).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BaseUnit {
    /// Exponent of kg.
    #[serde(rename = "@kg", default, skip_serializing_if = "Option::is_none")]
    pub kg: Option<i32>,
    /// Exponent of m.
    #[serde(rename = "@m", default, skip_serializing_if = "Option::is_none")]
    pub m: Option<i32>,
    /// Exponent of s.
    #[serde(rename = "@s", default, skip_serializing_if = "Option::is_none")]
    pub s: Option<i32>,
    /// Exponent of A.
    #[serde(rename = "@A", default, skip_serializing_if = "Option::is_none")]
    pub a: Option<i32>,
    /// Exponent of K.
    #[serde(rename = "@K", default, skip_serializing_if = "Option::is_none")]
    pub k: Option<i32>,
    /// Exponent of mol.
    #[serde(rename = "@mol", default, skip_serializing_if = "Option::is_none")]
    pub mol: Option<i32>,
    /// Exponent of cd.
    #[serde(rename = "@cd", default, skip_serializing_if = "Option::is_none")]
    pub cd: Option<i32>,
    /// Exponent of rad.
    #[serde(rename = "@rad", default, skip_serializing_if = "Option::is_none")]
    pub rad: Option<i32>,
    /// `factor`.
    #[serde(
        rename = "@factor",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub factor: Option<f64>,
    /// `offset`.
    #[serde(
        rename = "@offset",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub offset: Option<f64>,
}

/// `DisplayUnit`: `display value = factor * value + offset`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DisplayUnit {
    /// `name`, e.g. `deg`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `factor`.
    #[serde(
        rename = "@factor",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub factor: Option<f64>,
    /// `offset`.
    #[serde(
        rename = "@offset",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub offset: Option<f64>,
}

/// `TypeDefinitions`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TypeDefinitions {
    /// The types.
    #[serde(rename = "SimpleType")]
    pub simple_types: Vec<SimpleType>,
}

/// `SimpleType`; this project declares Enumerations only.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimpleType {
    /// `name`, referenced by `declaredType`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// The `Enumeration` element.
    #[serde(rename = "Enumeration")]
    pub enumeration: Enumeration,
}

/// `Enumeration` of a `SimpleType`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Enumeration {
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// The items.
    #[serde(rename = "Item")]
    pub items: Vec<Item>,
}

/// `Item` of an `Enumeration`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `value`.
    #[serde(rename = "@value")]
    pub value: i32,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `LogCategories`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogCategories {
    /// The categories, standard ones first.
    #[serde(rename = "Category")]
    pub categories: Vec<Category>,
}

/// `Category`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Category {
    /// `name`.
    #[serde(rename = "@name")]
    pub name: String,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `DefaultExperiment`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DefaultExperiment {
    /// `startTime`.
    #[serde(
        rename = "@startTime",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time: Option<f64>,
    /// `stopTime`.
    #[serde(
        rename = "@stopTime",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub stop_time: Option<f64>,
    /// `tolerance`.
    #[serde(
        rename = "@tolerance",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    /// `stepSize`.
    #[serde(
        rename = "@stepSize",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub step_size: Option<f64>,
}

/// `ModelVariables`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelVariables {
    /// The variables; their 1-based position is the `index` of `ModelStructure`.
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `causality` attribute values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    /// `parameter`.
    Parameter,
    /// `calculatedParameter`.
    CalculatedParameter,
    /// `input`.
    Input,
    /// `output`.
    Output,
    /// `local` (the XSD default).
    #[default]
    Local,
    /// `independent`.
    Independent,
}

/// `variability` attribute values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    /// `constant`.
    Constant,
    /// `fixed`.
    Fixed,
    /// `tunable`.
    Tunable,
    /// `discrete`.
    Discrete,
    /// `continuous` (the XSD default).
    #[default]
    Continuous,
}

/// `initial` attribute values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    /// `exact`.
    Exact,
    /// `approx`.
    Approx,
    /// `calculated`.
    Calculated,
}

/// `ScalarVariable`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// `name` (structured naming convention).
    #[serde(rename = "@name")]
    pub name: String,
    /// `valueReference`.
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// `description`.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `causality`, always written.
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// `variability`, always written.
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// `initial`, written when the variable table states it.
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    /// The type element (`Real`, `Integer`, `Boolean`, `String`, `Enumeration`).
    #[serde(rename = "$value")]
    pub value: VariableType,
}

/// The type element of a `ScalarVariable`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum VariableType {
    /// `<Real .../>`.
    Real(RealVariable),
    /// `<Integer .../>`.
    Integer(IntegerVariable),
    /// `<Boolean .../>`.
    Boolean(BooleanVariable),
    /// `<String .../>`.
    String(StringVariable),
    /// `<Enumeration .../>`.
    Enumeration(EnumerationVariable),
}

impl VariableType {
    /// The element name.
    pub fn type_name(&self) -> &'static str {
        match self {
            VariableType::Real(_) => "Real",
            VariableType::Integer(_) => "Integer",
            VariableType::Boolean(_) => "Boolean",
            VariableType::String(_) => "String",
            VariableType::Enumeration(_) => "Enumeration",
        }
    }

    /// Whether a `start` attribute is present.
    pub fn has_start(&self) -> bool {
        match self {
            VariableType::Real(r) => r.start.is_some(),
            VariableType::Integer(i) => i.start.is_some(),
            VariableType::Boolean(b) => b.start.is_some(),
            VariableType::String(s) => s.start.is_some(),
            VariableType::Enumeration(e) => e.start.is_some(),
        }
    }
}

/// `Real` of a `ScalarVariable`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RealVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `unit`.
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// `displayUnit`.
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    /// `min`.
    #[serde(
        rename = "@min",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub min: Option<f64>,
    /// `max`.
    #[serde(
        rename = "@max",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub max: Option<f64>,
    /// `start`.
    #[serde(
        rename = "@start",
        default,
        with = "xs::double_opt",
        skip_serializing_if = "Option::is_none"
    )]
    pub start: Option<f64>,
}

/// `Integer` of a `ScalarVariable`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct IntegerVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// `Boolean` of a `ScalarVariable`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BooleanVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<bool>,
}

/// `String` of a `ScalarVariable`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StringVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

/// `Enumeration` of a `ScalarVariable`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnumerationVariable {
    /// `declaredType`: the `SimpleType` name (required).
    #[serde(rename = "@declaredType")]
    pub declared_type: String,
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<i32>,
}

/// `ModelStructure`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModelStructure {
    /// `Outputs`: one `Unknown` per output, left out when there is none.
    #[serde(rename = "Outputs", default, skip_serializing_if = "Option::is_none")]
    pub outputs: Option<Unknowns>,
    /// `InitialUnknowns`, left out when empty.
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub initial_unknowns: Option<Unknowns>,
}

/// A list of `Unknown`s (`Outputs`, `InitialUnknowns`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unknowns {
    /// The unknowns, ordered by index.
    #[serde(rename = "Unknown")]
    pub unknowns: Vec<Unknown>,
}

/// `Unknown`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Unknown {
    /// `index`: 1-based position in `ModelVariables`.
    #[serde(rename = "@index")]
    pub index: u32,
    /// `dependencies`: indices of the knowns this unknown depends on; `Some(empty)` writes
    /// `dependencies=""` (depends on no known), `None` leaves the attribute out (depends on
    /// all knowns).
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<Vec<u32>>,
}
