//! `dist/ManipulatorFD.ssp`: the coupled system as an SSP 1.0 package (System Structure and
//! Parameterization, the Modelica Association's format for systems of FMUs):
//!
//! ```text
//! SystemStructure.ssd              the system: two components, their connectors, the
//!                                  connections of Fig. 1, units, a parameter set, the experiment
//! resources/ManipulatorPlant.fmu   the packaged FMUs, as built
//! resources/ManipulatorFD.fmu
//! ```
//!
//! Connectors are every output of each model's variable table and the inputs that are connected
//! (types and units from the table); the connections are the diagnoser's inputs fed by plant
//! outputs of the same name (`tau`, `q_meas`). The parameter set bound to the system is the paper's first experiment, so the
//! package runs as shipped; an importer overrides it like any SSP parameter set.

use crate::error::Error;
use crate::fmu_zip::{FmuFile, write_zip, zip_time};
use crate::package::{Context, Packaged};
use fmi2::{Causality, Kind, Model, ModelInfo, Variable};
use serde::Serialize;
use std::fs;

/// File name of the package in the output folder.
pub const SSP_FILE: &str = "ManipulatorFD.ssp";

/// The bound parameter set: the paper's actuator-1 experiment (Section VI-C), −50 N·m at 4 s,
/// super-twisting law. Names are `<component>.<variable>`.
pub const DEFAULT_PARAMETERS: &[(&str, Value)] = &[
    ("fd.law", Value::Integer(1)),
    ("plant.fault_kind", Value::Integer(1)),
    ("plant.fault_joint", Value::Integer(1)),
    ("plant.fault_value", Value::Real(-50.0)),
    ("plant.fault_time", Value::Real(4.0)),
];

/// Stop time of the experiment: three seconds of fault, as in the paper's figures.
pub const STOP_TIME: f64 = 7.0;

/// A parameter value of the set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// ssv:Real.
    Real(f64),
    /// ssv:Integer (also for FMI enumerations, by their integer value).
    Integer(i32),
}

/// One component of the system: its instance name and the model it instantiates.
pub struct Component<'a> {
    /// Instance name in the system (`plant`, `fd`): the prefix of its parameter names.
    pub name: &'static str,
    /// The packaged FMU.
    pub fmu: &'a Packaged,
    /// The model's facts (units).
    pub info: ModelInfo,
    /// Its inputs and outputs: (name, is_input, type element, unit).
    pub connectors: Vec<Connector>,
}

impl<'a> Component<'a> {
    /// The component `name` of model `M`, packaged as `fmu`.
    pub fn of<M: Model>(name: &'static str, fmu: &'a Packaged) -> Self {
        Component {
            name,
            fmu,
            info: M::info(),
            connectors: M::variables().iter().filter_map(connector).collect(),
        }
    }
}

/// An input or output of a model table, as an SSD connector.
fn connector<M>(v: &Variable<M>) -> Option<Connector> {
    let kind = match v.causality {
        Causality::Input => "input",
        Causality::Output => "output",
        _ => return None,
    };
    let (real, integer, boolean) = match &v.kind {
        Kind::Real { unit, .. } => (Some(SscReal { unit: *unit }), None, None),
        Kind::Integer { .. } | Kind::Enumeration { .. } => (None, Some(Empty), None),
        Kind::Boolean { .. } => (None, None, Some(Empty)),
        Kind::String { .. } => return None,
    };
    Some(Connector {
        name: v.name.clone(),
        kind,
        description: (!v.description.is_empty()).then(|| v.description.clone()),
        real,
        integer,
        boolean,
    })
}

#[derive(Serialize)]
#[serde(rename = "ssd:SystemStructureDescription")]
struct Ssd {
    #[serde(rename = "@xmlns:ssc")]
    xmlns_ssc: &'static str,
    #[serde(rename = "@xmlns:ssd")]
    xmlns_ssd: &'static str,
    #[serde(rename = "@xmlns:ssv")]
    xmlns_ssv: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "ssd:System")]
    system: System,
    #[serde(rename = "ssd:Units")]
    units: Units,
    #[serde(rename = "ssd:DefaultExperiment")]
    default_experiment: DefaultExperiment,
}

#[derive(Serialize)]
struct System {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "ssd:ParameterBindings")]
    parameter_bindings: ParameterBindings,
    #[serde(rename = "ssd:Elements")]
    elements: Elements,
    #[serde(rename = "ssd:Connections")]
    connections: Connections,
}

#[derive(Serialize)]
struct ParameterBindings {
    #[serde(rename = "ssd:ParameterBinding")]
    binding: ParameterBinding,
}

#[derive(Serialize)]
struct ParameterBinding {
    #[serde(rename = "ssd:ParameterValues")]
    values: ParameterValues,
}

#[derive(Serialize)]
struct ParameterValues {
    #[serde(rename = "ssv:ParameterSet")]
    set: ParameterSet,
}

#[derive(Serialize)]
struct ParameterSet {
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssv:Parameters")]
    parameters: Parameters,
}

#[derive(Serialize)]
struct Parameters {
    #[serde(rename = "ssv:Parameter")]
    items: Vec<Parameter>,
}

#[derive(Serialize)]
struct Parameter {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssv:Real", skip_serializing_if = "Option::is_none")]
    real: Option<ValueAttr<String>>,
    #[serde(rename = "ssv:Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<ValueAttr<i32>>,
}

#[derive(Serialize)]
struct ValueAttr<T> {
    #[serde(rename = "@value")]
    value: T,
}

#[derive(Serialize)]
struct Elements {
    #[serde(rename = "ssd:Component")]
    components: Vec<SsdComponent>,
}

#[derive(Serialize)]
struct SsdComponent {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@type")]
    mime: &'static str,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "ssd:Connectors")]
    connectors: Connectors,
}

#[derive(Serialize)]
struct Connectors {
    #[serde(rename = "ssd:Connector")]
    items: Vec<Connector>,
}

/// An SSD connector: one input or output of a component.
#[derive(Clone, Serialize)]
pub struct Connector {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@kind")]
    kind: &'static str,
    #[serde(rename = "@description", skip_serializing_if = "Option::is_none")]
    description: Option<String>,
    #[serde(rename = "ssc:Real", skip_serializing_if = "Option::is_none")]
    real: Option<SscReal>,
    #[serde(rename = "ssc:Integer", skip_serializing_if = "Option::is_none")]
    integer: Option<Empty>,
    #[serde(rename = "ssc:Boolean", skip_serializing_if = "Option::is_none")]
    boolean: Option<Empty>,
}

#[derive(Clone, Serialize)]
struct SscReal {
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
}

#[derive(Clone, Serialize)]
struct Empty;

#[derive(Serialize)]
struct Connections {
    #[serde(rename = "ssd:Connection")]
    items: Vec<Connection>,
}

#[derive(Serialize)]
struct Connection {
    #[serde(rename = "@startElement")]
    start_element: &'static str,
    #[serde(rename = "@startConnector")]
    start_connector: String,
    #[serde(rename = "@endElement")]
    end_element: &'static str,
    #[serde(rename = "@endConnector")]
    end_connector: String,
}

#[derive(Serialize)]
struct Units {
    #[serde(rename = "ssc:Unit")]
    items: Vec<Unit>,
}

#[derive(Serialize)]
struct Unit {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssc:BaseUnit")]
    base: BaseUnit,
}

#[derive(Serialize)]
struct BaseUnit {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i32,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i32,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i32,
    #[serde(rename = "@rad", skip_serializing_if = "is_zero")]
    rad: i32,
    #[serde(rename = "@factor")]
    factor: String,
}

fn is_zero(x: &i32) -> bool {
    *x == 0
}

#[derive(Serialize)]
struct DefaultExperiment {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
}

/// xs:double text of a finite value: the shortest form that reads back exactly.
fn double(x: f64) -> String {
    format!("{x:?}")
}

/// The connections: every input of `sink` fed by the output of `source` of the same name.
fn connections(source: &Component<'_>, sink: &Component<'_>) -> Vec<Connection> {
    sink.connectors
        .iter()
        .filter(|c| c.kind == "input")
        .filter(|c| {
            source
                .connectors
                .iter()
                .any(|o| o.kind == "output" && o.name == c.name)
        })
        .map(|c| Connection {
            start_element: source.name,
            start_connector: c.name.clone(),
            end_element: sink.name,
            end_connector: c.name.clone(),
        })
        .collect()
}

/// `SystemStructure.ssd` of the system where `source`'s outputs drive `sink`'s inputs.
pub fn ssd(source: &Component<'_>, sink: &Component<'_>) -> Result<String, Error> {
    let used: Vec<&str> = [source, sink]
        .iter()
        .flat_map(|c| c.connectors.iter())
        .filter_map(|c| c.real.as_ref().and_then(|r| r.unit))
        .collect();
    let mut units: Vec<Unit> = Vec::new();
    for def in source.info.units.iter().chain(&sink.info.units) {
        if used.contains(&def.name) && !units.iter().any(|u| u.name == def.name) {
            units.push(Unit {
                name: def.name,
                base: BaseUnit {
                    kg: def.base.kg,
                    m: def.base.m,
                    s: def.base.s,
                    rad: def.base.rad,
                    factor: double(def.base.factor),
                },
            });
        }
    }
    let links = connections(source, sink);
    // Every output, and the inputs that are connected: an unconnected input keeps its FMU start
    // value (FMPy 0.3.32's SSP reader also fails on an input connector without a connection).
    let component = |c: &Component<'_>| SsdComponent {
        name: c.name,
        mime: "application/x-fmu-sharedlibrary",
        source: format!("resources/{}.fmu", c.info.model_name),
        connectors: Connectors {
            items: c
                .connectors
                .iter()
                .filter(|k| {
                    k.kind == "output"
                        || links
                            .iter()
                            .any(|l| l.end_element == c.name && l.end_connector == k.name)
                })
                .cloned()
                .collect(),
        },
    };
    let doc = Ssd {
        xmlns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        xmlns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        xmlns_ssv: "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
        version: "1.0",
        name: "ManipulatorFD",
        generation_tool: "build-fmu",
        system: System {
            name: "ManipulatorFD",
            description: "The fault-diagnosis test bench of Fig. 1: the plant's commanded torques tau and \
                          measured positions q_meas drive the diagnoser",
            parameter_bindings: ParameterBindings {
                binding: ParameterBinding {
                    values: ParameterValues {
                        set: ParameterSet {
                            version: "1.0",
                            name: "paper_actuator1",
                            parameters: Parameters {
                                items: DEFAULT_PARAMETERS
                                    .iter()
                                    .map(|&(name, v)| Parameter {
                                        name,
                                        real: match v {
                                            Value::Real(x) => Some(ValueAttr { value: double(x) }),
                                            Value::Integer(_) => None,
                                        },
                                        integer: match v {
                                            Value::Integer(i) => Some(ValueAttr { value: i }),
                                            Value::Real(_) => None,
                                        },
                                    })
                                    .collect(),
                            },
                        },
                    },
                },
            },
            elements: Elements {
                components: vec![component(source), component(sink)],
            },
            connections: Connections { items: links },
        },
        units: Units { items: units },
        default_experiment: DefaultExperiment {
            start_time: double(0.0),
            stop_time: double(STOP_TIME),
        },
    };
    let mut out = String::from(model_description::XML_DECLARATION);
    out.push('\n');
    let mut ser = quick_xml::se::Serializer::new(&mut out);
    ser.indent(' ', 2);
    doc.serialize(ser).map_err(|e| Error::Ssp(e.to_string()))?;
    out.push('\n');
    Ok(out)
}

/// Write `<out_dir>/ManipulatorFD.ssp` from the two packaged FMUs (reproducibly, as the FMUs).
pub fn write(
    ctx: &Context,
    source: &Component<'_>,
    sink: &Component<'_>,
) -> Result<Packaged, Error> {
    let xml = ssd(source, sink)?;
    let mut files = vec![FmuFile {
        name: "SystemStructure.ssd".into(),
        mode: 0o644,
        data: xml.into_bytes(),
    }];
    for c in [source, sink] {
        let data = fs::read(&c.fmu.path).map_err(|e| Error::Io {
            model: c.info.model_name.to_string(),
            action: "reading",
            path: c.fmu.path.clone(),
            source: e,
        })?;
        files.push(FmuFile {
            name: format!("resources/{}.fmu", c.info.model_name),
            mode: 0o644,
            data,
        });
    }
    let path = ctx.out_dir.join(SSP_FILE);
    let bytes = write_zip(&files, zip_time(ctx.epoch)).map_err(|source| Error::Zip {
        model: "ManipulatorFD.ssp".into(),
        path: path.clone(),
        source,
    })?;
    fs::write(&path, &bytes).map_err(|e| Error::Io {
        model: String::new(),
        action: "writing",
        path: path.clone(),
        source: e,
    })?;
    Ok(Packaged {
        model: "ManipulatorFD.ssp".into(),
        path,
        size: bytes.len() as u64,
    })
}
