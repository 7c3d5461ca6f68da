//! The variable table: the single source of truth of a model's interface.
//!
//! Every entry carries what the modelDescription.xml says about a variable (name, value reference,
//! causality, variability, unit, range, description) *and* the accessors the C ABI uses to get and
//! set it. Start values are not written twice: they are read through the getter from a freshly
//! constructed model, so the XML can never disagree with the model's defaults.

use std::fmt;

/// An FMI 2.0 value reference. Unique across all types in this project's models (1, 2, 3, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ValueReference(pub u32);

impl fmt::Display for ValueReference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// FMI 2.0 causality.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    /// Set by the user before initialization (fixed) or at communication points (tunable).
    Parameter,
    /// Computed from parameters during initialization.
    CalculatedParameter,
    /// Set by the master at communication points.
    Input,
    /// Computed by the model.
    Output,
    /// Internal, visible for inspection.
    Local,
}

impl Causality {
    /// The attribute value of the modelDescription.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
        }
    }
}

/// FMI 2.0 variability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Set before initialization only.
    Fixed,
    /// May be changed at communication points.
    Tunable,
    /// Changes only at communication points / events.
    Discrete,
    /// May change continuously.
    Continuous,
}

impl Variability {
    /// The attribute value of the modelDescription.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    /// Start value is the value.
    Exact,
    /// Start value is a guess.
    Approx,
    /// Computed by the model; no start value is written.
    Calculated,
}

impl Initial {
    /// The attribute value of the modelDescription.
    pub fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// Getter of a Real (or any `f64`-valued) variable: model and element index.
pub type GetReal<M> = fn(&M, usize) -> f64;
/// Setter of a Real variable.
pub type SetReal<M> = fn(&mut M, usize, f64);
/// Getter of an Integer or Enumeration variable.
pub type GetInt<M> = fn(&M, usize) -> i32;
/// Setter of an Integer or Enumeration variable.
pub type SetInt<M> = fn(&mut M, usize, i32);
/// Getter of a Boolean variable.
pub type GetBool<M> = fn(&M, usize) -> bool;
/// Setter of a Boolean variable.
pub type SetBool<M> = fn(&mut M, usize, bool);
/// Getter of a String variable.
pub type GetStr<M> = fn(&M, usize) -> String;
/// Setter of a String variable.
pub type SetStr<M> = fn(&mut M, usize, &str);

/// Type-specific part of a variable, with its accessors.
pub enum Kind<M> {
    /// fmi2Real.
    Real {
        /// Unit name (must be declared in the model's unit definitions).
        unit: Option<&'static str>,
        /// Display unit name.
        display_unit: Option<&'static str>,
        /// Inclusive lower bound, checked on set.
        min: Option<f64>,
        /// Inclusive upper bound, checked on set.
        max: Option<f64>,
        /// Reads the value.
        get: GetReal<M>,
        /// Writes the value (None: not settable).
        set: Option<SetReal<M>>,
    },
    /// fmi2Integer.
    Integer {
        /// Inclusive lower bound.
        min: Option<i32>,
        /// Inclusive upper bound.
        max: Option<i32>,
        /// Reads the value.
        get: GetInt<M>,
        /// Writes the value.
        set: Option<SetInt<M>>,
    },
    /// fmi2Boolean.
    Boolean {
        /// Reads the value.
        get: GetBool<M>,
        /// Writes the value.
        set: Option<SetBool<M>>,
    },
    /// fmi2String.
    String {
        /// Reads the value.
        get: GetStr<M>,
        /// Writes the value.
        set: Option<SetStr<M>>,
    },
    /// An Enumeration (accessed through fmi2GetInteger/fmi2SetInteger); the range is the
    /// declared type's items.
    Enumeration {
        /// Name of the TypeDefinition.
        declared_type: &'static str,
        /// Reads the value.
        get: GetInt<M>,
        /// Writes the value.
        set: Option<SetInt<M>>,
    },
}

impl<M> Kind<M> {
    /// FMI type name as used in messages and in the modelDescription element name.
    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::Real { .. } => "Real",
            Kind::Integer { .. } => "Integer",
            Kind::Boolean { .. } => "Boolean",
            Kind::String { .. } => "String",
            Kind::Enumeration { .. } => "Enumeration",
        }
    }

    /// Whether the variable has a setter.
    pub fn is_settable(&self) -> bool {
        match self {
            Kind::Real { set, .. } => set.is_some(),
            Kind::Integer { set, .. } | Kind::Enumeration { set, .. } => set.is_some(),
            Kind::Boolean { set, .. } => set.is_some(),
            Kind::String { set, .. } => set.is_some(),
        }
    }
}

/// One scalar variable of the table.
pub struct Variable<M> {
    /// Full name, structured naming (`tau[1]`, `rho[2,3]`).
    pub name: String,
    /// Value reference.
    pub vr: ValueReference,
    /// Human description.
    pub description: String,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// The `initial` attribute, when it is written.
    pub initial: Option<Initial>,
    /// Element index passed to the accessors (0-based; row-major for matrices).
    pub index: usize,
    /// Type and accessors.
    pub kind: Kind<M>,
}

impl<M> Variable<M> {
    /// Whether a start value belongs in the modelDescription (FMI 2.0 section 2.2.7:
    /// required for inputs and parameters, forbidden with `initial="calculated"`).
    pub fn has_start(&self) -> bool {
        match self.initial {
            Some(Initial::Calculated) => false,
            Some(_) => true,
            None => {
                matches!(self.causality, Causality::Parameter | Causality::Input)
                    || self.variability == Variability::Constant
            }
        }
    }
}

/// A start value, read from a freshly constructed model.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// Real.
    Real(f64),
    /// Integer or Enumeration.
    Integer(i32),
    /// Boolean.
    Boolean(bool),
    /// String.
    String(String),
}

impl<M> Variable<M> {
    /// The variable's current value in `model`, as a [`Start`].
    pub fn value_of(&self, model: &M) -> Start {
        match &self.kind {
            Kind::Real { get, .. } => Start::Real(get(model, self.index)),
            Kind::Integer { get, .. } | Kind::Enumeration { get, .. } => {
                Start::Integer(get(model, self.index))
            }
            Kind::Boolean { get, .. } => Start::Boolean(get(model, self.index)),
            Kind::String { get, .. } => Start::String(get(model, self.index)),
        }
    }
}

/// Shape of a variable group: a scalar, a vector `x[1..n]` or a matrix `x[1..r,1..c]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `x`
    Scalar,
    /// `x[1]` .. `x[n]`
    Vector(usize),
    /// `x[1,1]` .. `x[r,c]`, row-major index.
    Matrix(usize, usize),
}

impl Shape {
    fn len(self) -> usize {
        match self {
            Shape::Scalar => 1,
            Shape::Vector(n) => n,
            Shape::Matrix(r, c) => r * c,
        }
    }

    fn name(self, base: &str, index: usize) -> String {
        match self {
            Shape::Scalar => base.to_string(),
            Shape::Vector(_) => format!("{base}[{}]", index + 1),
            Shape::Matrix(_, c) => format!("{base}[{},{}]", index / c + 1, index % c + 1),
        }
    }
}

/// Builds a variable table; value references are assigned 1, 2, 3, ... in declaration order.
pub struct Table<M> {
    vars: Vec<Variable<M>>,
}

impl<M> Default for Table<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M> Table<M> {
    /// An empty table.
    pub fn new() -> Self {
        Table { vars: Vec::new() }
    }

    /// The finished table.
    pub fn build(self) -> Vec<Variable<M>> {
        self.vars
    }

    fn push<T>(
        &mut self,
        name: &str,
        shape: Shape,
        description: &str,
        kind: impl Fn() -> Kind<M>,
    ) -> Group<'_, M, T> {
        let first = self.vars.len();
        for index in 0..shape.len() {
            let vr = ValueReference(self.vars.len() as u32 + 1);
            self.vars.push(Variable {
                name: shape.name(name, index),
                vr,
                description: description.to_string(),
                causality: Causality::Local,
                variability: Variability::Continuous,
                initial: None,
                index,
                kind: kind(),
            });
        }
        Group {
            vars: &mut self.vars[first..],
            _ty: std::marker::PhantomData,
        }
    }

    /// Real variable(s) read by `get`. Causality defaults to local; chain `.output()`,
    /// `.input(set)`, `.parameter(set)`, ...
    pub fn real(
        &mut self,
        name: &str,
        shape: Shape,
        description: &str,
        get: GetReal<M>,
    ) -> Group<'_, M, ty::Real> {
        self.push(name, shape, description, || Kind::Real {
            unit: None,
            display_unit: None,
            min: None,
            max: None,
            get,
            set: None,
        })
    }

    /// Integer variable(s).
    pub fn integer(
        &mut self,
        name: &str,
        shape: Shape,
        description: &str,
        get: GetInt<M>,
    ) -> Group<'_, M, ty::Int> {
        self.push(name, shape, description, || Kind::Integer {
            min: None,
            max: None,
            get,
            set: None,
        })
    }

    /// Boolean variable(s).
    pub fn boolean(
        &mut self,
        name: &str,
        shape: Shape,
        description: &str,
        get: GetBool<M>,
    ) -> Group<'_, M, ty::Bool> {
        self.push(name, shape, description, || Kind::Boolean {
            get,
            set: None,
        })
    }

    /// String variable(s).
    pub fn string(
        &mut self,
        name: &str,
        shape: Shape,
        description: &str,
        get: GetStr<M>,
    ) -> Group<'_, M, ty::Str> {
        self.push(name, shape, description, || Kind::String { get, set: None })
    }

    /// Enumeration variable(s) of the declared type `declared_type`.
    pub fn enumeration(
        &mut self,
        name: &str,
        shape: Shape,
        declared_type: &'static str,
        description: &str,
        get: GetInt<M>,
    ) -> Group<'_, M, ty::Int> {
        self.push(name, shape, description, || Kind::Enumeration {
            declared_type,
            get,
            set: None,
        })
    }
}

/// Marker types naming the FMI type of a [`Group`], so that a setter closure coerces to the
/// right function pointer type.
pub mod ty {
    /// fmi2Real.
    pub struct Real;
    /// fmi2Integer and Enumeration.
    pub struct Int;
    /// fmi2Boolean.
    pub struct Bool;
    /// fmi2String.
    pub struct Str;
}

/// Installs a setter of the marker's type into a [`Kind`].
pub trait Access<M> {
    /// The setter function pointer type.
    type Set: Copy;
    /// Put `set` into `kind` (which has this marker's type by construction).
    fn install(kind: &mut Kind<M>, set: Self::Set);
}

impl<M> Access<M> for ty::Real {
    type Set = SetReal<M>;
    fn install(kind: &mut Kind<M>, f: Self::Set) {
        if let Kind::Real { set, .. } = kind {
            *set = Some(f);
        }
    }
}
impl<M> Access<M> for ty::Int {
    type Set = SetInt<M>;
    fn install(kind: &mut Kind<M>, f: Self::Set) {
        if let Kind::Integer { set, .. } | Kind::Enumeration { set, .. } = kind {
            *set = Some(f);
        }
    }
}
impl<M> Access<M> for ty::Bool {
    type Set = SetBool<M>;
    fn install(kind: &mut Kind<M>, f: Self::Set) {
        if let Kind::Boolean { set, .. } = kind {
            *set = Some(f);
        }
    }
}
impl<M> Access<M> for ty::Str {
    type Set = SetStr<M>;
    fn install(kind: &mut Kind<M>, f: Self::Set) {
        if let Kind::String { set, .. } = kind {
            *set = Some(f);
        }
    }
}

/// A group of variables just added (one scalar or all elements of an array); its methods set
/// attributes on every element. `T` is the FMI type marker of [`ty`].
pub struct Group<'a, M, T> {
    vars: &'a mut [Variable<M>],
    _ty: std::marker::PhantomData<T>,
}

impl<M, T: Access<M>> Group<'_, M, T> {
    fn each(&mut self, mut f: impl FnMut(&mut Variable<M>)) -> &mut Self {
        for v in self.vars.iter_mut() {
            f(v);
        }
        self
    }

    fn with_setter(&mut self, set: T::Set) -> &mut Self {
        self.each(|v| T::install(&mut v.kind, set))
    }

    /// Output computed by the model (`initial="calculated"` is implied, no start value).
    pub fn output(&mut self) -> &mut Self {
        self.each(|v| {
            v.causality = Causality::Output;
            v.variability = match v.kind {
                Kind::Real { .. } => Variability::Continuous,
                _ => Variability::Discrete,
            };
            v.initial = None;
        })
    }

    /// Input set by the master at communication points; start value from the default model.
    pub fn input(&mut self, set: T::Set) -> &mut Self {
        self.with_setter(set).each(|v| {
            v.causality = Causality::Input;
            v.variability = match v.kind {
                Kind::Real { .. } => Variability::Continuous,
                _ => Variability::Discrete,
            };
        })
    }

    /// Fixed parameter: settable before the end of initialization only.
    pub fn parameter(&mut self, set: T::Set) -> &mut Self {
        self.with_setter(set).each(|v| {
            v.causality = Causality::Parameter;
            v.variability = Variability::Fixed;
        })
    }

    /// Tunable parameter: settable at communication points as well.
    pub fn tunable(&mut self, set: T::Set) -> &mut Self {
        self.with_setter(set).each(|v| {
            v.causality = Causality::Parameter;
            v.variability = Variability::Tunable;
        })
    }

    /// Calculated parameter (computed at initialization from the parameters).
    pub fn calculated_parameter(&mut self) -> &mut Self {
        self.each(|v| {
            v.causality = Causality::CalculatedParameter;
            v.variability = Variability::Fixed;
            v.initial = Some(Initial::Calculated);
        })
    }

    /// A constant the model states (causality local, variability constant, initial exact): a
    /// fact of the model, such as the robot it was built for.
    pub fn constant(&mut self) -> &mut Self {
        self.each(|v| {
            v.causality = Causality::Local;
            v.variability = Variability::Constant;
            v.initial = Some(Initial::Exact);
        })
    }

    /// Local variable of the given variability.
    pub fn local(&mut self, variability: Variability) -> &mut Self {
        self.each(|v| {
            v.causality = Causality::Local;
            v.variability = variability;
            v.initial = Some(Initial::Calculated);
        })
    }

    /// Unit of Real variables.
    pub fn unit(&mut self, unit: &'static str) -> &mut Self {
        self.each(|v| {
            if let Kind::Real { unit: u, .. } = &mut v.kind {
                *u = Some(unit);
            }
        })
    }

    /// Display unit of Real variables.
    pub fn display_unit(&mut self, display: &'static str) -> &mut Self {
        self.each(|v| {
            if let Kind::Real { display_unit, .. } = &mut v.kind {
                *display_unit = Some(display);
            }
        })
    }

    /// Inclusive range of Real variables.
    pub fn range(&mut self, lo: f64, hi: f64) -> &mut Self {
        self.each(|v| {
            if let Kind::Real { min, max, .. } = &mut v.kind {
                *min = Some(lo);
                *max = Some(hi);
            }
        })
    }

    /// Inclusive lower bound of Real variables.
    pub fn min(&mut self, lo: f64) -> &mut Self {
        self.each(|v| {
            if let Kind::Real { min, .. } = &mut v.kind {
                *min = Some(lo);
            }
        })
    }

    /// Inclusive range of Integer variables.
    pub fn int_range(&mut self, lo: i32, hi: i32) -> &mut Self {
        self.each(|v| {
            if let Kind::Integer { min, max, .. } = &mut v.kind {
                *min = Some(lo);
                *max = Some(hi);
            }
        })
    }

    /// Per-element descriptions, e.g. `|i| format!("torque of joint {}", i + 1)`.
    pub fn describe(&mut self, f: impl Fn(usize) -> String) -> &mut Self {
        self.each(|v| v.description = f(v.index))
    }
}

/// `kg m s rad` exponents and factor of an FMI 2.0 BaseUnit (the others are 0 in this project).
#[derive(Clone, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kg.
    pub kg: i32,
    /// Exponent of m.
    pub m: i32,
    /// Exponent of s.
    pub s: i32,
    /// Exponent of rad.
    pub rad: i32,
    /// Factor to the SI base (1 for SI units).
    pub factor: f64,
}

impl Default for BaseUnit {
    /// Dimensionless with factor 1.
    fn default() -> Self {
        BaseUnit {
            kg: 0,
            m: 0,
            s: 0,
            rad: 0,
            factor: 1.0,
        }
    }
}

/// A DisplayUnit: `display = factor * value + offset`.
#[derive(Clone, Debug, PartialEq)]
pub struct DisplayUnit {
    /// Name, e.g. `deg`.
    pub name: &'static str,
    /// Factor.
    pub factor: f64,
    /// Offset.
    pub offset: f64,
}

/// A UnitDefinitions/Unit.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitDefinition {
    /// Unit name, e.g. `N.m`.
    pub name: &'static str,
    /// Its SI decomposition.
    pub base: BaseUnit,
    /// Display units.
    pub display: Vec<DisplayUnit>,
}

/// One item of an Enumeration type.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumItem {
    /// Item name.
    pub name: &'static str,
    /// Its integer value.
    pub value: i32,
    /// Description.
    pub description: &'static str,
}

/// A TypeDefinitions/SimpleType holding an Enumeration.
#[derive(Clone, Debug, PartialEq)]
pub struct EnumerationType {
    /// Type name, referenced by `declared_type`.
    pub name: &'static str,
    /// Description.
    pub description: &'static str,
    /// Items.
    pub items: Vec<EnumItem>,
}

impl EnumerationType {
    /// Whether `value` is one of the items.
    pub fn contains(&self, value: i32) -> bool {
        self.items.iter().any(|i| i.value == value)
    }
}

/// DefaultExperiment.
#[derive(Clone, Debug, PartialEq)]
pub struct DefaultExperiment {
    /// Start time.
    pub start_time: f64,
    /// Stop time.
    pub stop_time: f64,
    /// Communication step size.
    pub step_size: f64,
}

/// Static facts about a model that are not variables.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the shared library name inside the FMU.
    pub model_identifier: &'static str,
    /// `description`.
    pub description: &'static str,
    /// `author`.
    pub author: &'static str,
    /// `version`.
    pub version: &'static str,
    /// `license`.
    pub license: &'static str,
    /// Units used by the variables.
    pub units: Vec<UnitDefinition>,
    /// Enumeration types used by the variables.
    pub enumerations: Vec<EnumerationType>,
    /// Log categories of the model beyond the standard ones of [`crate::log`].
    pub log_categories: Vec<(&'static str, &'static str)>,
    /// DefaultExperiment.
    pub default_experiment: DefaultExperiment,
    /// The documentation page's text (CommonMark, rendered by the packager with raw HTML shown
    /// as text): what the model is, its equations, how to use it.
    pub documentation: &'static str,
}

/// Check that every start value of a parameter or input of `model` is within its variable's
/// range (and a Real one finite). `fmi2Instantiate` checks the model [`crate::Model::instantiate`]
/// made: start values derived from the FMU's resources (a robot description giving, say, a
/// mass beyond the range) are an error there, not an invalid modelDescription.
pub fn check_start_values<M: crate::Model>(model: &M) -> Result<(), crate::ModelError> {
    for v in M::variables() {
        if !matches!(v.causality, Causality::Parameter | Causality::Input) {
            continue;
        }
        let bad = match v.kind {
            Kind::Real { min, max, get, .. } => {
                let x = get(model, v.index);
                let out =
                    !x.is_finite() || min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi);
                out.then(|| {
                    (
                        x.to_string(),
                        min.map(|x| x.to_string()),
                        max.map(|x| x.to_string()),
                    )
                })
            }
            Kind::Integer { min, max, get, .. } => {
                let x = get(model, v.index);
                let out = min.is_some_and(|lo| x < lo) || max.is_some_and(|hi| x > hi);
                out.then(|| {
                    (
                        x.to_string(),
                        min.map(|x| x.to_string()),
                        max.map(|x| x.to_string()),
                    )
                })
            }
            _ => None,
        };
        if let Some((x, lo, hi)) = bad {
            let lo = lo.unwrap_or_else(|| "-inf".into());
            let hi = hi.unwrap_or_else(|| "inf".into());
            return Err(crate::ModelError(format!(
                "the start value {} = {x} is outside its range [{lo}, {hi}]",
                v.name
            )));
        }
    }
    Ok(())
}

/// Set the start values `values` (variable name, value) of `model` through its variable table,
/// as an importer's fmi2SetReal/fmi2SetInteger before initialization would: each name must be a
/// settable parameter, a Real value finite and within its range, an Integer value integral and
/// within its range. The error names `source` (the file they came from), the variable and the
/// value; on an error nothing after it is set.
pub fn set_start_values<M: crate::Model>(
    model: &mut M,
    values: &[(String, f64)],
    source: &str,
) -> Result<(), crate::ModelError> {
    let vars = M::variables();
    for (name, x) in values {
        let err = |why: String| crate::ModelError(format!("{source}: {name} = {x}: {why}"));
        let v = vars
            .iter()
            .find(|v| &v.name == name)
            .ok_or_else(|| err("no such variable".into()))?;
        if v.causality != Causality::Parameter {
            return Err(err(format!("{} is not a parameter", v.causality.as_str())));
        }
        let out = |lo: Option<f64>, hi: Option<f64>| {
            lo.is_some_and(|lo| *x < lo) || hi.is_some_and(|hi| *x > hi)
        };
        match v.kind {
            Kind::Real { min, max, set, .. } => {
                let set = set.ok_or_else(|| err("not settable".into()))?;
                if !x.is_finite() || out(min, max) {
                    return Err(err(format!("outside its range [{min:?}, {max:?}]")));
                }
                set(model, v.index, *x);
            }
            Kind::Integer { min, max, set, .. } => {
                let set = set.ok_or_else(|| err("not settable".into()))?;
                let (lo, hi) = (min.map(f64::from), max.map(f64::from));
                if x.fract() != 0.0 || out(lo, hi) || x.abs() > f64::from(i32::MAX) {
                    return Err(err(format!(
                        "not an Integer within its range [{min:?}, {max:?}]"
                    )));
                }
                set(model, v.index, *x as i32);
            }
            _ => return Err(err(format!("a {} variable", v.kind.type_name()))),
        }
    }
    Ok(())
}
