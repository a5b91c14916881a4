//! `<fmiModelDescription>` and its elements other than the variables, with the lookups a master needs.

use serde::{Deserialize, Serialize};

use crate::variable::{ScalarVariable, VariableKind, VariableType};

/// An FMI 2.0 model description: the `<fmiModelDescription>` element, read and written by serde.
///
/// [`ModelDescription::parse`] reads and checks one; [`ModelDescription::to_xml`] writes one. A value built in
/// code is checked with [`ModelDescription::validate`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "fmiModelDescription")]
pub struct ModelDescription {
    /// `fmiVersion`, "2.0".
    #[serde(rename = "@fmiVersion")]
    pub fmi_version: String,
    /// `modelName`.
    #[serde(rename = "@modelName")]
    pub model_name: String,
    /// `guid`, passed back to `fmi2Instantiate`.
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
    /// `version` of the model.
    #[serde(rename = "@version", default, skip_serializing_if = "Option::is_none")]
    pub version: Option<String>,
    /// `copyright`.
    #[serde(
        rename = "@copyright",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub copyright: Option<String>,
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
    /// `generationDateAndTime`.
    #[serde(
        rename = "@generationDateAndTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub generation_date_and_time: Option<String>,
    /// `variableNamingConvention` ("flat" or "structured").
    #[serde(
        rename = "@variableNamingConvention",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub variable_naming_convention: Option<String>,
    /// `numberOfEventIndicators`.
    #[serde(
        rename = "@numberOfEventIndicators",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub number_of_event_indicators: Option<u32>,
    /// `<ModelExchange>`, if the FMU also offers that interface (a co-simulation master does not use it).
    #[serde(
        rename = "ModelExchange",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub model_exchange: Option<ModelExchange>,
    /// `<CoSimulation>`.
    #[serde(rename = "CoSimulation")]
    pub co_simulation: CoSimulation,
    /// `<UnitDefinitions>`.
    #[serde(
        rename = "UnitDefinitions",
        default,
        skip_serializing_if = "UnitDefinitions::is_empty"
    )]
    pub unit_definitions: UnitDefinitions,
    /// `<TypeDefinitions>`.
    #[serde(
        rename = "TypeDefinitions",
        default,
        skip_serializing_if = "TypeDefinitions::is_empty"
    )]
    pub type_definitions: TypeDefinitions,
    /// `<LogCategories>`.
    #[serde(
        rename = "LogCategories",
        default,
        skip_serializing_if = "LogCategories::is_empty"
    )]
    pub log_categories: LogCategories,
    /// `<DefaultExperiment>`.
    #[serde(
        rename = "DefaultExperiment",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub default_experiment: Option<DefaultExperiment>,
    /// `<ModelVariables>`.
    #[serde(rename = "ModelVariables", default)]
    pub model_variables: ModelVariables,
    /// `<ModelStructure>`.
    #[serde(rename = "ModelStructure", default)]
    pub model_structure: ModelStructure,
}

/// `<ModelExchange>`: only its binary's name is kept (a co-simulation master does not use the interface).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ModelExchange {
    /// `modelIdentifier`.
    #[serde(rename = "@modelIdentifier", default)]
    pub model_identifier: String,
}

/// The `<CoSimulation>` element: the binary's name and its capability flags (absent flags are false).
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct CoSimulation {
    /// `modelIdentifier`: the binary is `binaries/<platform>/<modelIdentifier>.so`.
    #[serde(rename = "@modelIdentifier")]
    pub model_identifier: String,
    /// `needsExecutionTool`.
    #[serde(rename = "@needsExecutionTool", default)]
    pub needs_execution_tool: bool,
    /// `canHandleVariableCommunicationStepSize`.
    #[serde(rename = "@canHandleVariableCommunicationStepSize", default)]
    pub can_handle_variable_communication_step_size: bool,
    /// `canInterpolateInputs`.
    #[serde(rename = "@canInterpolateInputs", default)]
    pub can_interpolate_inputs: bool,
    /// `maxOutputDerivativeOrder`.
    #[serde(rename = "@maxOutputDerivativeOrder", default)]
    pub max_output_derivative_order: u32,
    /// `canRunAsynchronuously` (the standard's spelling).
    #[serde(rename = "@canRunAsynchronuously", default)]
    pub can_run_asynchronuously: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`.
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess", default)]
    pub can_be_instantiated_only_once_per_process: bool,
    /// `canNotUseMemoryManagementFunctions`.
    #[serde(rename = "@canNotUseMemoryManagementFunctions", default)]
    pub can_not_use_memory_management_functions: bool,
    /// `canGetAndSetFMUstate`.
    #[serde(rename = "@canGetAndSetFMUstate", default)]
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    #[serde(rename = "@canSerializeFMUstate", default)]
    pub can_serialize_fmu_state: bool,
    /// `providesDirectionalDerivative`.
    #[serde(rename = "@providesDirectionalDerivative", default)]
    pub provides_directional_derivative: bool,
}

impl CoSimulation {
    /// The boolean capability flags with their spec names, in the schema's order.
    pub fn capability_flags(&self) -> [(&'static str, bool); 9] {
        [
            ("needsExecutionTool", self.needs_execution_tool),
            (
                "canHandleVariableCommunicationStepSize",
                self.can_handle_variable_communication_step_size,
            ),
            ("canInterpolateInputs", self.can_interpolate_inputs),
            ("canRunAsynchronuously", self.can_run_asynchronuously),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                self.can_be_instantiated_only_once_per_process,
            ),
            (
                "canNotUseMemoryManagementFunctions",
                self.can_not_use_memory_management_functions,
            ),
            ("canGetAndSetFMUstate", self.can_get_and_set_fmu_state),
            ("canSerializeFMUstate", self.can_serialize_fmu_state),
            (
                "providesDirectionalDerivative",
                self.provides_directional_derivative,
            ),
        ]
    }
}

/// `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UnitDefinitions {
    /// The units.
    #[serde(rename = "Unit", default)]
    pub units: Vec<Unit>,
}

impl UnitDefinitions {
    fn is_empty(&self) -> bool {
        self.units.is_empty()
    }
}

/// A `<Unit>` of `<UnitDefinitions>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unit {
    /// The unit's name, e.g. "m/s".
    #[serde(rename = "@name")]
    pub name: String,
    /// Its expression in SI base units.
    #[serde(rename = "BaseUnit", default, skip_serializing_if = "Option::is_none")]
    pub base_unit: Option<BaseUnit>,
    /// Display units derived from it.
    #[serde(rename = "DisplayUnit", default)]
    pub display_units: Vec<DisplayUnit>,
}

/// `<BaseUnit>`: value in SI = factor * value + offset, with the exponents of the SI base units (absent
/// exponents are 0).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    #[serde(rename = "@kg", default, skip_serializing_if = "is_zero")]
    pub kg: i32,
    /// Exponent of metre.
    #[serde(rename = "@m", default, skip_serializing_if = "is_zero")]
    pub m: i32,
    /// Exponent of second.
    #[serde(rename = "@s", default, skip_serializing_if = "is_zero")]
    pub s: i32,
    /// Exponent of ampere.
    #[serde(rename = "@A", default, skip_serializing_if = "is_zero")]
    pub ampere: i32,
    /// Exponent of kelvin.
    #[serde(rename = "@K", default, skip_serializing_if = "is_zero")]
    pub kelvin: i32,
    /// Exponent of mole.
    #[serde(rename = "@mol", default, skip_serializing_if = "is_zero")]
    pub mol: i32,
    /// Exponent of candela.
    #[serde(rename = "@cd", default, skip_serializing_if = "is_zero")]
    pub cd: i32,
    /// Exponent of radian.
    #[serde(rename = "@rad", default, skip_serializing_if = "is_zero")]
    pub rad: i32,
    /// Factor to SI (default 1).
    #[serde(rename = "@factor", default = "one", skip_serializing_if = "is_one")]
    pub factor: f64,
    /// Offset to SI (default 0).
    #[serde(rename = "@offset", default, skip_serializing_if = "is_zero_f64")]
    pub offset: f64,
}

/// `<DisplayUnit>`: value in the display unit = factor * value + offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DisplayUnit {
    /// Its name, e.g. "km/h".
    #[serde(rename = "@name")]
    pub name: String,
    /// Factor (default 1).
    #[serde(rename = "@factor", default = "one", skip_serializing_if = "is_one")]
    pub factor: f64,
    /// Offset (default 0).
    #[serde(rename = "@offset", default, skip_serializing_if = "is_zero_f64")]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

fn is_one(value: &f64) -> bool {
    *value == 1.0
}

fn is_zero(value: &i32) -> bool {
    *value == 0
}

fn is_zero_f64(value: &f64) -> bool {
    *value == 0.0
}

/// `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TypeDefinitions {
    /// The types.
    #[serde(rename = "SimpleType", default)]
    pub types: Vec<SimpleType>,
}

impl TypeDefinitions {
    fn is_empty(&self) -> bool {
        self.types.is_empty()
    }
}

/// A `<SimpleType>` of `<TypeDefinitions>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimpleType {
    /// The type's name, referred to by `declaredType`.
    #[serde(rename = "@name")]
    pub name: String,
    /// Its description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
    /// Its base type and attributes: the one child element named after the type.
    #[serde(rename = "$value")]
    pub kind: SimpleTypeKind,
}

/// The base type of a [`SimpleType`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SimpleTypeKind {
    /// A Real type.
    Real(RealType),
    /// An Integer type.
    Integer(IntegerType),
    /// A Boolean type.
    Boolean(NoAttributes),
    /// A String type.
    String(NoAttributes),
    /// An enumeration and its items.
    Enumeration(EnumerationType),
}

impl SimpleTypeKind {
    /// The base type of the variables that may declare this type.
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

/// The `<Boolean/>` and `<String/>` type definitions, which have no attributes.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct NoAttributes {}

/// Attributes of a Real type definition.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RealType {
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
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
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    /// `nominal`.
    #[serde(rename = "@nominal", default, skip_serializing_if = "Option::is_none")]
    pub nominal: Option<f64>,
}

/// Attributes of an Integer type definition.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct IntegerType {
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// `min`.
    #[serde(rename = "@min", default, skip_serializing_if = "Option::is_none")]
    pub min: Option<i32>,
    /// `max`.
    #[serde(rename = "@max", default, skip_serializing_if = "Option::is_none")]
    pub max: Option<i32>,
}

/// An enumeration type definition.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EnumerationType {
    /// `quantity`.
    #[serde(rename = "@quantity", default, skip_serializing_if = "Option::is_none")]
    pub quantity: Option<String>,
    /// Its items.
    #[serde(rename = "Item", default)]
    pub items: Vec<EnumerationItem>,
}

/// An `<Item>` of an enumeration.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct EnumerationItem {
    /// The item's name.
    #[serde(rename = "@name")]
    pub name: String,
    /// Its integer value.
    #[serde(rename = "@value")]
    pub value: i32,
    /// Its description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LogCategories {
    /// The categories.
    #[serde(rename = "Category", default)]
    pub categories: Vec<LogCategory>,
}

impl LogCategories {
    fn is_empty(&self) -> bool {
        self.categories.is_empty()
    }
}

/// A `<Category>` of `<LogCategories>`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LogCategory {
    /// Its name, e.g. "logStatusError".
    #[serde(rename = "@name")]
    pub name: String,
    /// Its description.
    #[serde(
        rename = "@description",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub description: Option<String>,
}

/// `<DefaultExperiment>`; times in seconds.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DefaultExperiment {
    /// `startTime`, in seconds.
    #[serde(
        rename = "@startTime",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub start_time_s: Option<f64>,
    /// `stopTime`, in seconds.
    #[serde(rename = "@stopTime", default, skip_serializing_if = "Option::is_none")]
    pub stop_time_s: Option<f64>,
    /// `tolerance` (relative).
    #[serde(
        rename = "@tolerance",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub tolerance: Option<f64>,
    /// `stepSize`, in seconds.
    #[serde(rename = "@stepSize", default, skip_serializing_if = "Option::is_none")]
    pub step_size_s: Option<f64>,
}

/// `<ModelVariables>`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ModelVariables {
    /// The variables, in order: the one at `i` has index `i + 1` in `<ModelStructure>`.
    #[serde(rename = "ScalarVariable", default)]
    pub variables: Vec<ScalarVariable>,
}

/// `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ModelStructure {
    /// `<Outputs>`.
    #[serde(
        rename = "Outputs",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub outputs: Unknowns,
    /// `<Derivatives>`.
    #[serde(
        rename = "Derivatives",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub derivatives: Unknowns,
    /// `<InitialUnknowns>`.
    #[serde(
        rename = "InitialUnknowns",
        default,
        skip_serializing_if = "Unknowns::is_empty"
    )]
    pub initial_unknowns: Unknowns,
}

/// The `<Unknown>` list of one section of `<ModelStructure>`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Unknowns {
    /// The unknowns.
    #[serde(rename = "Unknown", default)]
    pub unknowns: Vec<Unknown>,
}

impl Unknowns {
    fn is_empty(&self) -> bool {
        self.unknowns.is_empty()
    }
}

/// An `<Unknown>` of the model structure.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Unknown {
    /// 1-based index into the model variables, as in the XML.
    #[serde(rename = "@index")]
    pub index: usize,
    /// 1-based indices it depends on; `None` means "may depend on all", an empty list "on none".
    #[serde(
        rename = "@dependencies",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies: Option<Vec<usize>>,
    /// `dependenciesKind`, one per dependency.
    #[serde(
        rename = "@dependenciesKind",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub dependencies_kind: Option<Vec<String>>,
}

impl ModelDescription {
    /// All variables, in the XML's order (index `i` here is index `i + 1` in the model structure).
    pub fn variables(&self) -> &[ScalarVariable] {
        &self.model_variables.variables
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        // A scan: lookups by name happen when a master wires its connections, and a model has hundreds of
        // variables, not millions; an index would have to be kept in step with the public fields.
        self.variables().iter().find(|v| v.name == name)
    }

    /// Whether the FMU also has a `<ModelExchange>` element.
    pub fn has_model_exchange(&self) -> bool {
        self.model_exchange.is_some()
    }

    /// All type definitions.
    pub fn type_definitions(&self) -> &[SimpleType] {
        &self.type_definitions.types
    }

    /// The type definition with this name.
    pub fn type_definition(&self, name: &str) -> Option<&SimpleType> {
        self.type_definitions().iter().find(|t| t.name == name)
    }

    /// The enumeration type definitions with their items, in the XML's order.
    pub fn enumerations(&self) -> impl Iterator<Item = (&SimpleType, &EnumerationType)> {
        self.type_definitions()
            .iter()
            .filter_map(|t| match &t.kind {
                SimpleTypeKind::Enumeration(e) => Some((t, e)),
                _ => None,
            })
    }

    /// The unit definition with this name.
    pub fn unit(&self, name: &str) -> Option<&Unit> {
        self.unit_definitions.units.iter().find(|u| u.name == name)
    }

    /// The model structure.
    pub fn model_structure(&self) -> &ModelStructure {
        &self.model_structure
    }

    /// The unit of a variable: its own or, failing that, its declared type's (Real only).
    pub fn unit_of<'a>(&'a self, variable: &'a ScalarVariable) -> Option<&'a str> {
        let VariableKind::Real(real) = &variable.kind else {
            return None;
        };
        real.unit
            .as_deref()
            .or_else(|| match self.declared(variable) {
                Some(SimpleTypeKind::Real(t)) => t.unit.as_deref(),
                _ => None,
            })
    }

    /// The display unit of a variable: its own or, failing that, its declared type's (Real only).
    pub fn display_unit_of<'a>(&'a self, variable: &'a ScalarVariable) -> Option<&'a str> {
        let VariableKind::Real(real) = &variable.kind else {
            return None;
        };
        real.display_unit
            .as_deref()
            .or_else(|| match self.declared(variable) {
                Some(SimpleTypeKind::Real(t)) => t.display_unit.as_deref(),
                _ => None,
            })
    }

    /// The `min` and `max` of a variable as text: its own or, failing that, its declared type's.
    pub fn range_of(&self, variable: &ScalarVariable) -> (Option<String>, Option<String>) {
        fn text<T: ToString>(own: Option<T>, declared: Option<T>) -> Option<String> {
            own.or(declared).map(|v| v.to_string())
        }
        let declared = self.declared(variable);
        match (&variable.kind, declared) {
            (VariableKind::Real(v), Some(SimpleTypeKind::Real(t))) => {
                (text(v.min, t.min), text(v.max, t.max))
            }
            (VariableKind::Real(v), _) => (text(v.min, None), text(v.max, None)),
            (VariableKind::Integer(v), Some(SimpleTypeKind::Integer(t))) => {
                (text(v.min, t.min), text(v.max, t.max))
            }
            (VariableKind::Integer(v), _) => (text(v.min, None), text(v.max, None)),
            (VariableKind::Enumeration(v), Some(SimpleTypeKind::Enumeration(t))) => {
                let lowest = t.items.iter().map(|i| i.value).min();
                let highest = t.items.iter().map(|i| i.value).max();
                (text(v.min, lowest), text(v.max, highest))
            }
            _ => (None, None),
        }
    }

    /// The enumeration items of an Enumeration variable.
    pub fn enumeration_items(&self, variable: &ScalarVariable) -> Option<&[EnumerationItem]> {
        match self.declared(variable) {
            Some(SimpleTypeKind::Enumeration(e)) => Some(&e.items),
            _ => None,
        }
    }

    fn declared(&self, variable: &ScalarVariable) -> Option<&SimpleTypeKind> {
        variable
            .declared_type()
            .and_then(|name| self.type_definition(name))
            .map(|t| &t.kind)
    }
}
