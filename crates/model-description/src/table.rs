//! From a model's variable table and info to the serde types.

use crate::schema::*;
use crate::time::UtcDateTime;
use fmi2::log::STANDARD_CATEGORIES;
use fmi2::{InstanceContext, Kind, Model, Start};

/// The `generationTool` attribute.
pub const GENERATION_TOOL: &str = concat!("model-description ", env!("CARGO_PKG_VERSION"));

/// Attribute text: XML parsers turn tabs and line breaks in attribute values into spaces
/// (attribute-value normalization), so they are replaced here and the written text is what
/// an importer reads.
fn text(s: &str) -> String {
    s.replace("\r\n", " ").replace(['\r', '\n', '\t'], " ")
}

/// `None` for an empty text.
fn opt_text(s: &str) -> Option<String> {
    (!s.is_empty()).then(|| text(s))
}

fn causality(c: fmi2::Causality) -> Causality {
    match c {
        fmi2::Causality::Parameter => Causality::Parameter,
        fmi2::Causality::CalculatedParameter => Causality::CalculatedParameter,
        fmi2::Causality::Input => Causality::Input,
        fmi2::Causality::Output => Causality::Output,
        fmi2::Causality::Local => Causality::Local,
    }
}

fn variability(v: fmi2::Variability) -> Variability {
    match v {
        fmi2::Variability::Constant => Variability::Constant,
        fmi2::Variability::Fixed => Variability::Fixed,
        fmi2::Variability::Tunable => Variability::Tunable,
        fmi2::Variability::Discrete => Variability::Discrete,
        fmi2::Variability::Continuous => Variability::Continuous,
    }
}

fn initial(i: fmi2::Initial) -> Initial {
    match i {
        fmi2::Initial::Exact => Initial::Exact,
        fmi2::Initial::Approx => Initial::Approx,
        fmi2::Initial::Calculated => Initial::Calculated,
    }
}

/// The `initial` that holds when the attribute is left out (FMI 2.0 section 2.2.7, the table of
/// defaults by causality and variability); `None` where no value applies (inputs,
/// independent) or the combination is illegal.
pub fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    use Causality as C;
    use Variability as V;
    match (c, v) {
        (C::Output | C::Local, V::Constant) => Some(Initial::Exact),
        (C::Parameter, V::Fixed | V::Tunable) => Some(Initial::Exact),
        (C::CalculatedParameter | C::Local, V::Fixed | V::Tunable) => Some(Initial::Calculated),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(Initial::Calculated),
        _ => None,
    }
}

/// The `initial` in effect: the written one or the default.
pub fn effective_initial(v: &ScalarVariable) -> Option<Initial> {
    v.initial
        .or_else(|| default_initial(v.causality, v.variability))
}

/// `ModelStructure` for Co-Simulation, computed from `ModelVariables` (indices are 1-based
/// positions there, in ascending order):
/// - `Outputs`: every variable with causality `output`, with `dependencies=""`: this project's
///   models compute their outputs at the end of `doStep` from their state, so no output
///   depends directly on an input at the same communication point.
/// - `InitialUnknowns` (FMI 2.0 section 2.2.8, the Co-Simulation case): outputs whose
///   effective `initial` is `approx` or `calculated`, and every `calculatedParameter`. No
///   `dependencies` attribute: each may depend on every known (inputs, exact parameters),
///   which is the safe statement for values computed in `fmi2ExitInitializationMode`.
pub fn model_structure(vars: &[ScalarVariable]) -> ModelStructure {
    let mut outputs = Vec::new();
    let mut initial_unknowns = Vec::new();
    for (i, v) in vars.iter().enumerate() {
        let index = i as u32 + 1;
        if v.causality == Causality::Output {
            outputs.push(Unknown {
                index,
                dependencies: Some(Vec::new()),
            });
        }
        let initial = effective_initial(v);
        let is_initial_unknown = match v.causality {
            Causality::Output => matches!(initial, Some(Initial::Approx | Initial::Calculated)),
            Causality::CalculatedParameter => true,
            _ => false,
        };
        if is_initial_unknown {
            initial_unknowns.push(Unknown {
                index,
                dependencies: None,
            });
        }
    }
    let wrap = |u: Vec<Unknown>| (!u.is_empty()).then_some(Unknowns { unknowns: u });
    ModelStructure {
        outputs: wrap(outputs),
        initial_unknowns: wrap(initial_unknowns),
    }
}

fn nonzero(x: i32) -> Option<i32> {
    (x != 0).then_some(x)
}

fn unit(u: &fmi2::UnitDefinition) -> Unit {
    let b = &u.base;
    Unit {
        name: text(u.name),
        base_unit: Some(BaseUnit {
            kg: nonzero(b.kg),
            m: nonzero(b.m),
            s: nonzero(b.s),
            rad: nonzero(b.rad),
            factor: (b.factor != 1.0).then_some(b.factor),
            ..BaseUnit::default()
        }),
        display_units: u
            .display
            .iter()
            .map(|d| DisplayUnit {
                name: text(d.name),
                factor: Some(d.factor),
                offset: (d.offset != 0.0).then_some(d.offset),
            })
            .collect(),
    }
}

fn simple_type(e: &fmi2::EnumerationType) -> SimpleType {
    SimpleType {
        name: text(e.name),
        description: opt_text(e.description),
        enumeration: Enumeration {
            quantity: None,
            items: e
                .items
                .iter()
                .map(|i| Item {
                    name: text(i.name),
                    value: i.value,
                    description: opt_text(i.description),
                })
                .collect(),
        },
    }
}

fn scalar_variable<M>(v: &fmi2::Variable<M>, defaults: &M) -> ScalarVariable {
    let start = v.has_start().then(|| v.value_of(defaults));
    let value = match (&v.kind, start) {
        (
            Kind::Real {
                unit,
                display_unit,
                min,
                max,
                ..
            },
            start,
        ) => VariableType::Real(RealVariable {
            declared_type: None,
            unit: unit.map(text),
            display_unit: display_unit.map(text),
            // An infinite bound is no bound: leave it out rather than write INF.
            min: min.filter(|x| *x != f64::NEG_INFINITY),
            max: max.filter(|x| *x != f64::INFINITY),
            start: match start {
                Some(Start::Real(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::Integer { min, max, .. }, start) => VariableType::Integer(IntegerVariable {
            declared_type: None,
            min: *min,
            max: *max,
            start: match start {
                Some(Start::Integer(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::Boolean { .. }, start) => VariableType::Boolean(BooleanVariable {
            declared_type: None,
            start: match start {
                Some(Start::Boolean(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::String { .. }, start) => VariableType::String(StringVariable {
            declared_type: None,
            start: match start {
                Some(Start::String(x)) => Some(x),
                _ => None,
            },
        }),
        (Kind::Enumeration { declared_type, .. }, start) => {
            VariableType::Enumeration(EnumerationVariable {
                declared_type: text(declared_type),
                min: None,
                max: None,
                start: match start {
                    Some(Start::Integer(x)) => Some(x),
                    _ => None,
                },
            })
        }
    };
    ScalarVariable {
        name: text(&v.name),
        value_reference: v.vr.0,
        description: opt_text(&v.description),
        causality: causality(v.causality),
        variability: variability(v.variability),
        initial: v.initial.map(initial),
        value,
    }
}

/// The modelDescription of `M` with `generationDateAndTime` set to `generated` (if any).
/// Start values are read through the getters from `M::new(&InstanceContext::default())`.
pub fn model_description_at<M: Model>(generated: Option<UtcDateTime>) -> FmiModelDescription {
    model_description_of(generated, &M::new(&InstanceContext::default()))
}

/// [`model_description_at`] with the start values of `defaults`: the model
/// [`Model::instantiate`] makes from the FMU's resources (a robot read from its URDF).
pub fn model_description_of<M: Model>(
    generated: Option<UtcDateTime>,
    defaults: &M,
) -> FmiModelDescription {
    let info = M::info();
    let variables: Vec<ScalarVariable> = M::variables()
        .iter()
        .map(|v| scalar_variable(v, defaults))
        .collect();
    let model_structure = model_structure(&variables);
    let categories = STANDARD_CATEGORIES
        .iter()
        .chain(info.log_categories.iter())
        .map(|(name, description)| Category {
            name: text(name),
            description: opt_text(description),
        })
        .collect();
    let de = &info.default_experiment;
    FmiModelDescription {
        fmi_version: "2.0".to_string(),
        model_name: text(info.model_name),
        guid: fmi2::guid::guid_of(defaults),
        description: opt_text(info.description),
        author: opt_text(info.author),
        version: opt_text(info.version),
        license: opt_text(info.license),
        generation_tool: Some(GENERATION_TOOL.to_string()),
        generation_date_and_time: generated.map(|t| t.to_string()),
        variable_naming_convention: Some("structured".to_string()),
        number_of_event_indicators: Some(0),
        co_simulation: CoSimulation {
            model_identifier: text(info.model_identifier),
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions: (!info.units.is_empty()).then(|| UnitDefinitions {
            units: info.units.iter().map(unit).collect(),
        }),
        type_definitions: (!info.enumerations.is_empty()).then(|| TypeDefinitions {
            simple_types: info.enumerations.iter().map(simple_type).collect(),
        }),
        log_categories: Some(LogCategories { categories }),
        default_experiment: Some(DefaultExperiment {
            start_time: Some(de.start_time),
            stop_time: Some(de.stop_time),
            tolerance: None,
            step_size: Some(de.step_size),
        }),
        model_variables: ModelVariables { variables },
        model_structure,
    }
}
