//! Rules of FMI 2.0 that the XSD does not express, checked before anything is written: the
//! ones FMPy's `validate_fmu` checks (unique names, structured names, legal combinations of
//! causality/variability/initial, required and forbidden start values, declared units and
//! display units, the exact `Outputs` and `InitialUnknowns` sets) and a few more that an
//! importer would trip over (finite numbers, start within `[min, max]`, declared enumeration
//! types and items, a usable `modelIdentifier`).

use crate::schema::*;
use crate::table::{default_initial, effective_initial, model_structure};
use std::cmp::Ordering::Greater;
use std::collections::{BTreeMap, BTreeSet};

/// Every problem found in `md`, in document order; empty when it is fine.
pub fn problems(md: &FmiModelDescription) -> Vec<String> {
    let mut p = Vec::new();
    root(md, &mut p);
    let units = units(md, &mut p);
    let types = types(md, &mut p);
    categories(md, &mut p);
    experiment(md, &mut p);
    variables(md, &units, &types, &mut p);
    structure(md, &mut p);
    p
}

fn finite(x: f64, what: impl FnOnce() -> String, p: &mut Vec<String>) {
    if !x.is_finite() {
        p.push(format!(
            "{} is {x}: only finite numbers are written",
            what()
        ));
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c == '_' || c.is_ascii_alphabetic())
        && chars.all(|c| c == '_' || c.is_ascii_alphanumeric())
}

/// The FMI 2.0 `structured` naming convention (section 2.2.9), without `der(..)`:
/// `name ("." name)*` where each name is an identifier or a `'quoted'` name, followed by
/// optional array indices `[1]`, `[2,3]`.
pub fn is_structured_name(s: &str) -> bool {
    let b = s.as_bytes();
    let mut i = 0;
    loop {
        // bname
        if i < b.len() && b[i] == b'\'' {
            i += 1;
            let start = i;
            while i < b.len() && b[i] != b'\'' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            if i >= b.len() || i == start {
                return false;
            }
            i += 1;
        } else {
            if i >= b.len() || !(b[i] == b'_' || b[i].is_ascii_alphabetic()) {
                return false;
            }
            while i < b.len() && (b[i] == b'_' || b[i].is_ascii_alphanumeric()) {
                i += 1;
            }
        }
        // arrayindices
        if i < b.len() && b[i] == b'[' {
            i += 1;
            loop {
                let start = i;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
                if i == start || i >= b.len() {
                    return false;
                }
                match b[i] {
                    b',' => i += 1,
                    b']' => {
                        i += 1;
                        break;
                    }
                    _ => return false,
                }
            }
        }
        match b.get(i) {
            None => return true,
            Some(b'.') => i += 1,
            Some(_) => return false,
        }
    }
}

fn root(md: &FmiModelDescription, p: &mut Vec<String>) {
    if md.fmi_version != "2.0" {
        p.push(format!("fmiVersion is \"{}\", not \"2.0\"", md.fmi_version));
    }
    if md.model_name.trim().is_empty() {
        p.push("modelName is empty".into());
    }
    if md.guid.trim().is_empty() {
        p.push("guid is empty".into());
    }
    let id = &md.co_simulation.model_identifier;
    if !is_c_identifier(id) {
        p.push(format!(
            "modelIdentifier \"{id}\" is not a C identifier (it names the shared library and \
             may prefix its functions)"
        ));
    }
    if let Some(c) = &md.variable_naming_convention
        && c != "flat"
        && c != "structured"
    {
        p.push(format!(
            "variableNamingConvention \"{c}\" is neither flat nor structured"
        ));
    }
}

/// Unit name → its display unit names.
fn units(md: &FmiModelDescription, p: &mut Vec<String>) -> BTreeMap<String, BTreeSet<String>> {
    let mut map = BTreeMap::new();
    for u in md.unit_definitions.iter().flat_map(|d| &d.units) {
        let mut display = BTreeSet::new();
        if let Some(b) = &u.base_unit {
            if let Some(f) = b.factor {
                finite(f, || format!("unit \"{}\": BaseUnit factor", u.name), p);
                if f == 0.0 {
                    p.push(format!(
                        "unit \"{}\": BaseUnit factor is 0 (1 for an SI unit)",
                        u.name
                    ));
                }
            }
            if let Some(o) = b.offset {
                finite(o, || format!("unit \"{}\": BaseUnit offset", u.name), p);
            }
        }
        for d in &u.display_units {
            let what = |a: &str| format!("unit \"{}\", display unit \"{}\": {a}", u.name, d.name);
            if let Some(f) = d.factor {
                finite(f, || what("factor"), p);
                if f == 0.0 {
                    p.push(format!("{} is 0", what("factor")));
                }
            }
            if let Some(o) = d.offset {
                finite(o, || what("offset"), p);
            }
            if !display.insert(d.name.clone()) {
                p.push(format!("{} declared twice", what("name")));
            }
        }
        if map.insert(u.name.clone(), display).is_some() {
            p.push(format!("unit \"{}\" is declared twice", u.name));
        }
    }
    map
}

/// Type name → its item values.
fn types(md: &FmiModelDescription, p: &mut Vec<String>) -> BTreeMap<String, BTreeSet<i32>> {
    let mut map = BTreeMap::new();
    for t in md.type_definitions.iter().flat_map(|d| &d.simple_types) {
        let items = &t.enumeration.items;
        if items.is_empty() {
            p.push(format!("enumeration type \"{}\" has no item", t.name));
        }
        let mut names = BTreeSet::new();
        let mut values = BTreeSet::new();
        for i in items {
            if !names.insert(i.name.as_str()) {
                p.push(format!(
                    "enumeration type \"{}\": item name \"{}\" twice",
                    t.name, i.name
                ));
            }
            if !values.insert(i.value) {
                p.push(format!(
                    "enumeration type \"{}\": item value {} twice",
                    t.name, i.value
                ));
            }
        }
        if map.insert(t.name.clone(), values).is_some() {
            p.push(format!("type \"{}\" is declared twice", t.name));
        }
    }
    map
}

fn categories(md: &FmiModelDescription, p: &mut Vec<String>) {
    let mut seen = BTreeSet::new();
    for c in md.log_categories.iter().flat_map(|l| &l.categories) {
        if !seen.insert(c.name.as_str()) {
            p.push(format!("log category \"{}\" is declared twice", c.name));
        }
    }
}

fn experiment(md: &FmiModelDescription, p: &mut Vec<String>) {
    let Some(de) = &md.default_experiment else {
        return;
    };
    for (name, v) in [
        ("startTime", de.start_time),
        ("stopTime", de.stop_time),
        ("tolerance", de.tolerance),
        ("stepSize", de.step_size),
    ] {
        if let Some(x) = v {
            finite(x, || format!("DefaultExperiment {name}"), p);
        }
    }
    if let (Some(a), Some(b)) = (de.start_time, de.stop_time)
        && b.partial_cmp(&a) != Some(Greater)
    {
        p.push(format!(
            "DefaultExperiment stopTime {b} is not after startTime {a}"
        ));
    }
    if let Some(h) = de.step_size
        && h.partial_cmp(&0.0) != Some(Greater)
    {
        p.push(format!("DefaultExperiment stepSize {h} is not positive"));
    }
    if let Some(t) = de.tolerance
        && t.partial_cmp(&0.0) != Some(Greater)
    {
        p.push(format!("DefaultExperiment tolerance {t} is not positive"));
    }
}

/// The legal (causality, variability, initial) combinations of FMI 2.0 section 2.2.7, with
/// `initial` the effective one (as FMPy's validator checks them).
fn legal(c: Causality, v: Variability, i: Option<Initial>) -> bool {
    use Causality as C;
    use Initial as I;
    use Variability as V;
    matches!(
        (c, v, i),
        (C::Parameter, V::Fixed | V::Tunable, Some(I::Exact))
            | (
                C::CalculatedParameter,
                V::Fixed | V::Tunable,
                Some(I::Calculated | I::Approx)
            )
            | (C::Input, V::Discrete | V::Continuous, None)
            | (C::Output | C::Local, V::Constant, Some(I::Exact))
            | (C::Output | C::Local, V::Discrete | V::Continuous, Some(_))
            | (
                C::Local,
                V::Fixed | V::Tunable,
                Some(I::Calculated | I::Approx)
            )
            | (C::Independent, V::Continuous, None)
    )
}

fn in_range<T: PartialOrd + std::fmt::Display>(
    name: &str,
    min: Option<T>,
    max: Option<T>,
    start: Option<T>,
    p: &mut Vec<String>,
) {
    if let (Some(lo), Some(hi)) = (&min, &max)
        && lo > hi
    {
        p.push(format!("variable \"{name}\": min {lo} > max {hi}"));
    }
    if let Some(s) = start {
        if let Some(lo) = &min
            && s < *lo
        {
            p.push(format!("variable \"{name}\": start {s} < min {lo}"));
        }
        if let Some(hi) = &max
            && s > *hi
        {
            p.push(format!("variable \"{name}\": start {s} > max {hi}"));
        }
    }
}

fn variables(
    md: &FmiModelDescription,
    units: &BTreeMap<String, BTreeSet<String>>,
    types: &BTreeMap<String, BTreeSet<i32>>,
    p: &mut Vec<String>,
) {
    let vars = &md.model_variables.variables;
    if vars.is_empty() {
        p.push("ModelVariables is empty (the XSD wants at least one ScalarVariable)".into());
    }
    let structured = md.variable_naming_convention.as_deref() == Some("structured");
    let mut names = BTreeSet::new();
    let mut vrs = BTreeMap::new();
    for v in vars {
        let n = v.name.as_str();
        if !names.insert(n) {
            p.push(format!("variable name \"{n}\" is not unique"));
        }
        if structured && !is_structured_name(n) {
            p.push(format!(
                "\"{n}\" is not a legal name of the structured naming convention"
            ));
        }
        // Value references are per base type; Enumeration shares Integer's.
        let base = match v.value {
            VariableType::Enumeration(_) => "Integer",
            ref t => t.type_name(),
        };
        if let Some(other) = vrs.insert((base, v.value_reference), n) {
            p.push(format!(
                "variables \"{other}\" and \"{n}\" share the {base} value reference {}",
                v.value_reference
            ));
        }
        if !matches!(v.value, VariableType::Real(_)) && v.variability == Variability::Continuous {
            p.push(format!(
                "variable \"{n}\" is of type {} and cannot be continuous",
                v.value.type_name()
            ));
        }
        if v.initial.is_some() && matches!(v.causality, Causality::Input | Causality::Independent) {
            p.push(format!(
                "variable \"{n}\": an {:?} has no initial attribute",
                v.causality
            ));
        }
        let initial = effective_initial(v);
        if !legal(v.causality, v.variability, initial) {
            p.push(format!(
                "variable \"{n}\": causality {:?}, variability {:?}, initial {:?} is not a legal \
                 combination (default initial: {:?})",
                v.causality,
                v.variability,
                initial,
                default_initial(v.causality, v.variability)
            ));
        }
        let needs_start = matches!(initial, Some(Initial::Exact | Initial::Approx))
            || v.causality == Causality::Input;
        if needs_start && !v.value.has_start() {
            p.push(format!("variable \"{n}\" needs a start value"));
        }
        if initial == Some(Initial::Calculated) && v.value.has_start() {
            p.push(format!(
                "variable \"{n}\" has initial=\"calculated\" and a start value"
            ));
        }
        match &v.value {
            VariableType::Real(r) => {
                for (a, x) in [("min", r.min), ("max", r.max), ("start", r.start)] {
                    if let Some(x) = x {
                        finite(x, || format!("variable \"{n}\": {a}"), p);
                    }
                }
                in_range(n, r.min, r.max, r.start, p);
                match (&r.unit, &r.display_unit) {
                    (Some(u), d) => match units.get(u) {
                        None => p.push(format!("variable \"{n}\": unit \"{u}\" is not declared")),
                        Some(displays) => {
                            if let Some(d) = d
                                && !displays.contains(d)
                            {
                                p.push(format!(
                                    "variable \"{n}\": display unit \"{d}\" is not declared in \
                                     unit \"{u}\""
                                ));
                            }
                        }
                    },
                    (None, Some(d)) => p.push(format!(
                        "variable \"{n}\": display unit \"{d}\" without a unit"
                    )),
                    (None, None) => {}
                }
            }
            VariableType::Integer(i) => in_range(n, i.min, i.max, i.start, p),
            VariableType::Enumeration(e) => {
                in_range(n, e.min, e.max, e.start, p);
                match types.get(&e.declared_type) {
                    None => p.push(format!(
                        "variable \"{n}\": declaredType \"{}\" is not declared",
                        e.declared_type
                    )),
                    Some(values) => {
                        if let Some(s) = e.start
                            && !values.contains(&s)
                        {
                            p.push(format!(
                                "variable \"{n}\": start {s} is no item of \"{}\"",
                                e.declared_type
                            ));
                        }
                    }
                }
            }
            VariableType::Boolean(_) | VariableType::String(_) => {}
        }
    }
}

fn structure(md: &FmiModelDescription, p: &mut Vec<String>) {
    let vars = &md.model_variables.variables;
    let expected = model_structure(vars);
    let indices = |u: &Option<Unknowns>| -> Vec<u32> {
        u.iter()
            .flat_map(|u| &u.unknowns)
            .map(|u| u.index)
            .collect()
    };
    let names = |ix: &[u32]| -> String {
        ix.iter()
            .map(|&i| {
                vars.get((i as usize).wrapping_sub(1))
                    .map_or_else(|| format!("#{i}"), |v| v.name.clone())
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let ms = &md.model_structure;
    for (what, actual, wanted) in [
        ("Outputs", &ms.outputs, &expected.outputs),
        (
            "InitialUnknowns",
            &ms.initial_unknowns,
            &expected.initial_unknowns,
        ),
    ] {
        if let Some(u) = actual {
            if u.unknowns.is_empty() {
                p.push(format!(
                    "ModelStructure/{what} is empty (leave it out instead)"
                ));
            }
            for k in &u.unknowns {
                for &d in k.dependencies.iter().flatten() {
                    if d == 0 || d as usize > vars.len() {
                        p.push(format!(
                            "ModelStructure/{what}: index {} depends on #{d}, no variable",
                            k.index
                        ));
                    }
                }
            }
        }
        let (a, w) = (indices(actual), indices(wanted));
        if !a.windows(2).all(|x| x[0] < x[1]) {
            p.push(format!(
                "ModelStructure/{what} is not in ascending index order"
            ));
        }
        let a_set: BTreeSet<u32> = a.iter().copied().collect();
        let w_set: BTreeSet<u32> = w.iter().copied().collect();
        if a_set != w_set {
            p.push(format!(
                "ModelStructure/{what} lists {{{}}}, FMI 2.0 wants {{{}}}",
                names(&a),
                names(&w)
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::is_structured_name;

    #[test]
    fn structured_names() {
        for ok in [
            "tau",
            "tau[1]",
            "rho[2,3]",
            "fault.actuator[1].magnitude",
            "_x1",
            "'a b'.c",
        ] {
            assert!(is_structured_name(ok), "{ok}");
        }
        for bad in [
            "", "1x", "tau[]", "tau[1", "tau[a]", "a..b", "a.", "a b", "tau[1]x", "''",
        ] {
            assert!(!is_structured_name(bad), "{bad}");
        }
    }
}
