//! `<ScalarVariable>` and its attributes: causality, variability, initial and the one type element.

use std::fmt;

use serde::{Deserialize, Serialize};

/// `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
    /// `local` (the default).
    #[default]
    Local,
    /// `independent`.
    Independent,
}

/// `variability` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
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
    /// `continuous` (the default).
    #[default]
    Continuous,
}

/// `initial` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    /// `exact`.
    Exact,
    /// `approx`.
    Approx,
    /// `calculated`.
    Calculated,
}

/// The base type of a variable, which decides the `fmi2Get*`/`fmi2Set*` function used for it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VariableType {
    /// fmi2Real.
    Real,
    /// fmi2Integer.
    Integer,
    /// fmi2Boolean.
    Boolean,
    /// fmi2String.
    String,
    /// An enumeration, read and written as fmi2Integer.
    Enumeration,
}

/// `as_str` (the spec spelling, as serde writes it) and a `Display` that pads it.
macro_rules! spec_spelling {
    ($ty:ty { $($variant:ident => $text:literal),* $(,)? }) => {
        impl $ty {
            /// The spelling in `modelDescription.xml`.
            pub const fn as_str(self) -> &'static str {
                match self { $(Self::$variant => $text),* }
            }
        }

        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.pad(self.as_str())
            }
        }
    };
}

spec_spelling!(Causality { Parameter => "parameter", CalculatedParameter => "calculatedParameter",
    Input => "input", Output => "output", Local => "local", Independent => "independent" });
spec_spelling!(Variability { Constant => "constant", Fixed => "fixed", Tunable => "tunable",
    Discrete => "discrete", Continuous => "continuous" });
spec_spelling!(Initial { Exact => "exact", Approx => "approx", Calculated => "calculated" });
spec_spelling!(VariableType { Real => "Real", Integer => "Integer", Boolean => "Boolean",
    String => "String", Enumeration => "Enumeration" });

/// A `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ScalarVariable {
    /// Its name, unique in the model.
    #[serde(rename = "@name")]
    pub name: String,
    /// Its value reference (aliases share one).
    #[serde(rename = "@valueReference")]
    pub value_reference: u32,
    /// Its description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// `causality` (default local).
    #[serde(rename = "@causality", default)]
    pub causality: Causality,
    /// `variability` (default continuous).
    #[serde(rename = "@variability", default)]
    pub variability: Variability,
    /// `initial`, if given.
    #[serde(rename = "@initial", default, skip_serializing_if = "Option::is_none")]
    pub initial: Option<Initial>,
    /// Its base type, start value and attributes: the one child element named after the type.
    #[serde(rename = "$value")]
    pub kind: VariableKind,
    /// `<Annotations>`: tool-specific, so only whether they are there is kept; they are not written back.
    /// (The field also keeps `<Annotations>` from being read as a second type element.)
    #[serde(rename = "Annotations", default, skip_serializing)]
    pub annotations: Option<Annotations>,
}

/// Tool-specific `<Annotations>`, whose content is not read.
#[derive(Debug, Clone, PartialEq, Eq, Default, Deserialize)]
pub struct Annotations {}

impl ScalarVariable {
    /// The base type, which decides the get/set function.
    pub fn variable_type(&self) -> VariableType {
        self.kind.variable_type()
    }

    /// The `declaredType`, if any.
    pub fn declared_type(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(v) => v.declared_type.as_deref(),
            VariableKind::Integer(v) => v.declared_type.as_deref(),
            VariableKind::Boolean(v) => v.declared_type.as_deref(),
            VariableKind::String(v) => v.declared_type.as_deref(),
            VariableKind::Enumeration(v) => Some(&v.declared_type),
        }
    }

    /// The start value as text (`None` when there is no start value).
    pub fn start_text(&self) -> Option<String> {
        match &self.kind {
            VariableKind::Real(v) => v.start.map(|x| x.to_string()),
            VariableKind::Integer(v) => v.start.map(|x| x.to_string()),
            VariableKind::Boolean(v) => v.start.map(|x| x.to_string()),
            VariableKind::String(v) => v.start.clone(),
            VariableKind::Enumeration(v) => v.start.map(|x| x.to_string()),
        }
    }
}

/// The type element of a variable.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    /// `<Real>`.
    Real(RealVariable),
    /// `<Integer>`.
    Integer(IntegerVariable),
    /// `<Boolean>`.
    Boolean(BooleanVariable),
    /// `<String>`.
    String(StringVariable),
    /// `<Enumeration>`.
    Enumeration(EnumerationVariable),
}

impl VariableKind {
    /// The base type.
    pub fn variable_type(&self) -> VariableType {
        match self {
            Self::Real(_) => VariableType::Real,
            Self::Integer(_) => VariableType::Integer,
            Self::Boolean(_) => VariableType::Boolean,
            Self::String(_) => VariableType::String,
            Self::Enumeration(_) => VariableType::Enumeration,
        }
    }
}

/// Attributes of a Real variable.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RealVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// `unit`: a `<Unit>` of `<UnitDefinitions>`.
    #[serde(rename = "@unit", default, skip_serializing_if = "Option::is_none")]
    pub unit: Option<String>,
    /// `displayUnit`: a `<DisplayUnit>` of the unit, in which tools show the value.
    #[serde(
        rename = "@displayUnit",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub display_unit: Option<String>,
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// `nominal`.
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
    /// `start`.
    #[serde(rename = "@start", default, skip_serializing_if = "Option::is_none")]
    pub start: Option<f64>,
    /// `derivative`: 1-based index of the variable this one is the derivative of.
    #[serde(
        rename = "@derivative",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub derivative: Option<u32>,
}

/// Attributes of an Integer variable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct IntegerVariable {
    /// `declaredType`.
    #[serde(
        rename = "@declaredType",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub declared_type: Option<String>,
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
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

/// Attributes of a Boolean variable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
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

/// Attributes of a String variable.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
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

/// Attributes of an Enumeration variable (its `declaredType` is required by the standard).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnumerationVariable {
    /// `declaredType`: the enumeration type.
    #[serde(rename = "@declaredType")]
    pub declared_type: String,
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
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
