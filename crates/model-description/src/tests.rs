//! Tests with a tiny model of every variable kind.

use super::*;
use fmi2::{
    BaseUnit as FBase, DefaultExperiment as FExp, DisplayUnit as FDisplay, EnumItem,
    EnumerationType, InstanceContext, Logger, ModelError, ModelInfo, Shape, Table, UnitDefinition,
    Variability as FVariability, Variable,
};
use serde::{Deserialize, Serialize};

#[derive(Clone, Serialize, Deserialize)]
struct Tiny {
    tau: [f64; 2],
    gain: f64,
    angle: f64,
    steps: i32,
    enabled: bool,
    label: String,
    mode: i32,
    y: f64,
    alarm: bool,
    code: i32,
    k2: f64,
    local: f64,
    tol: f64,
}

impl Model for Tiny {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Tiny",
            model_identifier: "Tiny",
            description: "A tiny model with one variable of each kind",
            author: "Tests",
            version: "0.1.0",
            license: "MIT",
            units: vec![
                UnitDefinition {
                    name: "N.m",
                    base: FBase {
                        kg: 1,
                        m: 2,
                        s: -2,
                        rad: 0,
                        factor: 1.0,
                    },
                    display: vec![],
                },
                UnitDefinition {
                    name: "rad",
                    base: FBase {
                        rad: 1,
                        factor: 1.0,
                        ..FBase::default()
                    },
                    display: vec![FDisplay {
                        name: "deg",
                        factor: 180.0 / std::f64::consts::PI,
                        offset: 0.0,
                    }],
                },
            ],
            enumerations: vec![EnumerationType {
                name: "Mode",
                description: "Operating mode",
                items: vec![
                    EnumItem {
                        name: "Off",
                        value: 1,
                        description: "switched off",
                    },
                    EnumItem {
                        name: "Slow",
                        value: 2,
                        description: "slow & steady",
                    },
                    EnumItem {
                        name: "Fast",
                        value: 3,
                        description: "",
                    },
                ],
            }],
            log_categories: vec![("logFault", "Detections & isolations")],
            default_experiment: FExp {
                start_time: 0.0,
                stop_time: 10.0,
                step_size: 1e-3,
            },
            documentation: "First paragraph <with> markup-like text.\n\nSecond & last.",
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        let mut t = Table::<Tiny>::new();
        t.real("tau", Shape::Vector(2), "Joint torque", |m, i| m.tau[i])
            .input(|m, i, v| m.tau[i] = v)
            .unit("N.m")
            .range(-10.0, 10.0)
            .describe(|i| format!("Torque of joint {}", i + 1));
        t.real("gain", Shape::Scalar, "Gain", |m, _| m.gain)
            .parameter(|m, _, v| m.gain = v)
            .min(0.0);
        t.real("angle", Shape::Scalar, "Angle", |m, _| m.angle)
            .tunable(|m, _, v| m.angle = v)
            .unit("rad")
            .display_unit("deg");
        t.integer("steps", Shape::Scalar, "Steps", |m, _| m.steps)
            .parameter(|m, _, v| m.steps = v)
            .int_range(1, 100);
        t.boolean("enabled", Shape::Scalar, "Enabled", |m, _| m.enabled)
            .parameter(|m, _, v| m.enabled = v);
        t.string("label", Shape::Scalar, "A label", |m, _| m.label.clone())
            .parameter(|m, _, v| m.label = v.to_string());
        t.enumeration("mode", Shape::Scalar, "Mode", "Operating mode", |m, _| {
            m.mode
        })
        .parameter(|m, _, v| m.mode = v);
        t.real("y", Shape::Scalar, "Output", |m, _| m.y)
            .output()
            .unit("N.m");
        t.boolean("alarm", Shape::Scalar, "Alarm", |m, _| m.alarm)
            .output();
        t.enumeration("code", Shape::Scalar, "Mode", "Code", |m, _| m.code)
            .output();
        t.real("k2", Shape::Scalar, "Twice the gain", |m, _| m.k2)
            .calculated_parameter();
        t.real("local", Shape::Scalar, "Internal", |m, _| m.local)
            .local(FVariability::Continuous);
        t.real("tol", Shape::Scalar, "Tolerance", |m, _| m.tol)
            .parameter(|m, _, v| m.tol = v)
            .range(0.0, 1.0);
        t.build()
    }

    fn new(_: &InstanceContext) -> Self {
        Tiny {
            tau: [0.5, -1e-3],
            gain: 1.0,
            angle: 0.1 + 0.2,
            steps: 10,
            enabled: true,
            label: "a<b & \"c\"".to_string(),
            mode: 2,
            y: 0.0,
            alarm: false,
            code: 1,
            k2: 2.0,
            local: 0.0,
            tol: 1e-7,
        }
    }

    fn fixed_step(&self) -> f64 {
        1e-3
    }

    fn initialize(&mut self, _: f64, _: &mut Logger<'_>) -> Result<(), ModelError> {
        self.k2 = 2.0 * self.gain;
        Ok(())
    }

    fn step(&mut self, _: f64, h: f64, _: &mut Logger<'_>) -> Result<(), ModelError> {
        self.y += h * (self.tau[0] + self.tau[1]);
        Ok(())
    }
}

fn xml() -> String {
    to_xml(&model_description_at::<Tiny>(None)).expect("valid")
}

/// The line of the `ScalarVariable` named `name` and its type element line.
fn variable(xml: &str, name: &str) -> String {
    let at = xml
        .find(&format!("<ScalarVariable name=\"{name}\""))
        .expect(name);
    let rest = &xml[at..];
    let end = rest.find("</ScalarVariable>").unwrap();
    rest[..end].to_string()
}

#[test]
fn root_and_co_simulation_attributes() {
    let x = xml();
    assert!(x.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription "));
    let guid = fmi2::guid::guid::<Tiny>();
    for attr in [
        "fmiVersion=\"2.0\"".to_string(),
        "modelName=\"Tiny\"".into(),
        format!("guid=\"{guid}\""),
        "description=\"A tiny model with one variable of each kind\"".into(),
        "author=\"Tests\"".into(),
        "version=\"0.1.0\"".into(),
        "license=\"MIT\"".into(),
        format!("generationTool=\"{GENERATION_TOOL}\""),
        "variableNamingConvention=\"structured\"".into(),
        "numberOfEventIndicators=\"0\"".into(),
        "<CoSimulation modelIdentifier=\"Tiny\" canHandleVariableCommunicationStepSize=\"true\" \
         canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" \
         canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" \
         canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" \
         canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>"
            .into(),
        "<DefaultExperiment startTime=\"0.0\" stopTime=\"10.0\" stepSize=\"0.001\"/>".into(),
        "<BaseUnit kg=\"1\" m=\"2\" s=\"-2\"/>".into(),
        "<DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>".into(),
        "<Item name=\"Slow\" value=\"2\" description=\"slow &amp; steady\"/>".into(),
        "<Category name=\"logFault\" description=\"Detections &amp; isolations\"/>".into(),
    ] {
        assert!(x.contains(&attr), "missing {attr} in\n{x}");
    }
    assert!(!x.contains("generationDateAndTime"));
    assert!(!x.contains("inf") && !x.contains("NaN"));
}

#[test]
fn elements_follow_the_xsd_sequence() {
    let x = xml();
    let order = [
        "<CoSimulation",
        "<UnitDefinitions>",
        "<TypeDefinitions>",
        "<LogCategories>",
        "<DefaultExperiment",
        "<ModelVariables>",
        "<ModelStructure>",
        "<Outputs>",
        "<InitialUnknowns>",
    ];
    let pos: Vec<usize> = order
        .iter()
        .map(|e| x.find(e).unwrap_or_else(|| panic!("{e}")))
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "{pos:?}");
    // Standard categories first, then the model's.
    let cats: Vec<usize> = [
        "logEvents",
        "logStatusWarning",
        "logStatusError",
        "logStatusFatal",
        "logAll",
        "logFault",
    ]
    .iter()
    .map(|c| x.find(&format!("<Category name=\"{c}\"")).unwrap())
    .collect();
    assert!(cats.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn variables_carry_table_facts_and_start_values() {
    let x = xml();
    let v = variable(&x, "tau[2]");
    assert!(v.contains("valueReference=\"2\" description=\"Torque of joint 2\" causality=\"input\" variability=\"continuous\">"), "{v}");
    assert!(
        v.contains("<Real unit=\"N.m\" min=\"-10.0\" max=\"10.0\" start=\"-0.001\"/>"),
        "{v}"
    );
    assert!(variable(&x, "gain").contains("<Real min=\"0.0\" start=\"1.0\"/>"));
    let angle = variable(&x, "angle");
    assert!(angle.contains("causality=\"parameter\" variability=\"tunable\""));
    assert!(
        angle.contains("<Real unit=\"rad\" displayUnit=\"deg\" start=\"0.30000000000000004\"/>")
    );
    assert!(variable(&x, "steps").contains("<Integer min=\"1\" max=\"100\" start=\"10\"/>"));
    assert!(variable(&x, "enabled").contains("<Boolean start=\"true\"/>"));
    assert!(variable(&x, "label").contains("<String start=\"a&lt;b &amp; &quot;c&quot;\"/>"));
    assert!(variable(&x, "mode").contains("<Enumeration declaredType=\"Mode\" start=\"2\"/>"));
    assert!(variable(&x, "tol").contains("<Real min=\"0.0\" max=\"1.0\" start=\"1e-7\"/>"));
    // Outputs, calculated parameters and locals: no start value.
    let y = variable(&x, "y");
    assert!(
        y.contains("causality=\"output\" variability=\"continuous\">"),
        "{y}"
    );
    assert!(y.contains("<Real unit=\"N.m\"/>"));
    assert!(variable(&x, "alarm").contains("variability=\"discrete\">"));
    assert!(variable(&x, "alarm").contains("<Boolean/>"));
    assert!(variable(&x, "code").contains("<Enumeration declaredType=\"Mode\"/>"));
    let k2 = variable(&x, "k2");
    assert!(k2.contains(
        "causality=\"calculatedParameter\" variability=\"fixed\" initial=\"calculated\">"
    ));
    assert!(!k2.contains("start="));
    assert!(
        variable(&x, "local")
            .contains("causality=\"local\" variability=\"continuous\" initial=\"calculated\">")
    );
}

#[test]
fn model_structure_indices() {
    let x = xml();
    let ms = &x[x.find("<ModelStructure>").unwrap()..];
    assert_eq!(
        ms.trim_end(),
        "<ModelStructure>
    <Outputs>
      <Unknown index=\"9\" dependencies=\"\"/>
      <Unknown index=\"10\" dependencies=\"\"/>
      <Unknown index=\"11\" dependencies=\"\"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index=\"9\"/>
      <Unknown index=\"10\"/>
      <Unknown index=\"11\"/>
      <Unknown index=\"12\"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"
    );
    // Index i is the i-th ScalarVariable.
    let md = model_description_at::<Tiny>(None);
    assert_eq!(md.model_variables.variables[8].name, "y");
    assert_eq!(md.model_variables.variables[11].name, "k2");
}

#[test]
fn output_is_deterministic() {
    assert_eq!(xml(), xml());
    assert_eq!(documentation_html::<Tiny>(), documentation_html::<Tiny>());
}

#[test]
fn parsing_back_gives_the_same_struct() {
    for when in [None, Some(UtcDateTime::from_unix(1_700_000_000))] {
        let md = model_description_at::<Tiny>(when);
        let text = to_xml(&md).unwrap();
        let back = from_xml(&text).unwrap();
        assert_eq!(back, md);
        // Bit-exact reals.
        for (a, b) in md
            .model_variables
            .variables
            .iter()
            .zip(&back.model_variables.variables)
        {
            if let (VariableType::Real(a), VariableType::Real(b)) = (&a.value, &b.value) {
                assert_eq!(a.start.map(f64::to_bits), b.start.map(f64::to_bits));
            }
        }
        assert_eq!(to_xml(&back).unwrap(), text);
    }
}

#[test]
fn generation_date_from_epoch() {
    let md = model_description_at::<Tiny>(Some(UtcDateTime::from_unix(1_700_000_000)));
    assert!(
        to_xml(&md)
            .unwrap()
            .contains("generationDateAndTime=\"2023-11-14T22:13:20Z\"")
    );
}

#[test]
fn invalid_descriptions_are_not_written() {
    let good = model_description_at::<Tiny>(None);
    let expect = |md: FmiModelDescription, needle: &str| match to_xml(&md) {
        Err(Error::Invalid { model, problems }) => {
            assert_eq!(model, "Tiny");
            assert!(
                problems.iter().any(|p| p.contains(needle)),
                "{needle}: {problems:?}"
            );
        }
        other => panic!("{needle}: {other:?}"),
    };

    let mut md = good.clone();
    if let VariableType::Real(r) = &mut md.model_variables.variables[2].value {
        r.start = Some(f64::NAN);
    }
    expect(md, "variable \"gain\": start is NaN");

    let mut md = good.clone();
    if let VariableType::Real(r) = &mut md.model_variables.variables[3].value {
        r.unit = Some("furlong".into());
    }
    expect(md, "unit \"furlong\" is not declared");

    let mut md = good.clone();
    md.model_structure
        .initial_unknowns
        .as_mut()
        .unwrap()
        .unknowns
        .pop();
    expect(
        md,
        "ModelStructure/InitialUnknowns lists {y, alarm, code}, FMI 2.0 wants {y, alarm, code, k2}",
    );

    let mut md = good.clone();
    md.model_variables.variables[1].name = "tau[1]".into();
    expect(md, "variable name \"tau[1]\" is not unique");

    let mut md = good.clone();
    if let VariableType::Integer(i) = &mut md.model_variables.variables[4].value {
        i.start = Some(0);
    }
    expect(md, "variable \"steps\": start 0 < min 1");

    let mut md = good.clone();
    md.model_variables.variables[8].value = VariableType::Real(RealVariable {
        start: Some(1.0),
        ..RealVariable::default()
    });
    expect(
        md,
        "variable \"y\" has initial=\"calculated\" and a start value",
    );

    let mut md = good;
    if let VariableType::Enumeration(e) = &mut md.model_variables.variables[7].value {
        e.start = Some(7);
    }
    expect(md, "start 7 is no item of \"Mode\"");
}

#[test]
fn documentation_page() {
    let h = documentation_html::<Tiny>();
    assert!(h.starts_with("<!DOCTYPE html>"));
    assert!(h.contains("<h1>Tiny</h1>"));
    assert!(h.contains(
        "<p>First paragraph &lt;with&gt; markup-like text.</p>\n<p>Second &amp; last.</p>"
    ));
    for v in model_description_at::<Tiny>(None).model_variables.variables {
        assert!(
            h.contains(&format!("<td class=\"c\">{}</td>", html::escape(&v.name))),
            "{}",
            v.name
        );
    }
    assert!(
        h.contains("&quot;a&lt;b &amp; &quot;c&quot;&quot;"),
        "string start escaped"
    );
    assert!(h.contains("2 (Slow)"));
    assert!(h.contains("rad (shown in deg)"));
    assert!(h.contains("<td class=\"c\">logFault</td><td>Detections &amp; isolations</td>"));
    assert!(h.contains(&fmi2::guid::guid::<Tiny>()));
    assert!(!h.contains("<script") && !h.contains("http"));
}

#[test]
fn public_entry_points_agree() {
    // write_xml reads SOURCE_DATE_EPOCH; without it set it equals the explicit form.
    if std::env::var_os("SOURCE_DATE_EPOCH").is_none() {
        assert_eq!(write_xml::<Tiny>().unwrap(), xml());
        assert_eq!(
            model_description::<Tiny>(),
            model_description_at::<Tiny>(None)
        );
    }
}

/// With `MODEL_DESCRIPTION_DUMP=<dir>` set, writes the test model's `modelDescription.xml` and
/// `index.html` there, for a check by hand against the FMI 2.0 XSD, e.g. with lxml and the
/// schema FMPy ships in `fmpy/schema/fmi2/fmi2ModelDescription.xsd`.
#[test]
fn dump_when_asked() {
    if let Some(dir) = std::env::var_os("MODEL_DESCRIPTION_DUMP") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("modelDescription.xml"),
            write_xml::<Tiny>().unwrap(),
        )
        .unwrap();
        std::fs::write(dir.join("index.html"), documentation_html::<Tiny>()).unwrap();
    }
}
