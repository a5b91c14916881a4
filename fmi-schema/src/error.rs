//! Why a `modelDescription.xml` was refused, or could not be written.

use std::path::PathBuf;

use crate::variable::{Causality, VariableType};

/// Why a `modelDescription.xml` was refused.
#[derive(Debug, thiserror::Error)]
pub enum ModelDescriptionError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The text is not well-formed XML or does not follow the FMI 2.0 schema.
    #[error("modelDescription.xml is not valid FMI 2.0 XML: {0}")]
    Xml(String),
    /// The value could not be written as XML.
    #[error("cannot write modelDescription.xml: {0}")]
    Write(String),
    /// The root element is not `<fmiModelDescription>`.
    #[error("the root element is <{found}>, expected <fmiModelDescription>")]
    WrongRoot {
        /// The root element found.
        found: String,
    },
    /// A required attribute of an element is missing.
    #[error("<{element}> has no `{attribute}` attribute")]
    MissingAttribute {
        /// The element, with the variable name where it helps.
        element: String,
        /// The attribute (spec spelling).
        attribute: &'static str,
    },
    /// `fmiVersion` is not "2.0".
    #[error("fmiVersion is \"{found}\"; only FMI 2.0 (fmiVersion=\"2.0\") is supported")]
    UnsupportedFmiVersion {
        /// The version found.
        found: String,
    },
    /// There is no `<CoSimulation>` element.
    #[error("no <CoSimulation> element: the FMU does not support co-simulation{}",
        if *.model_exchange_only { " (it is a model-exchange FMU)" } else { "" })]
    NoCoSimulation {
        /// Whether a `<ModelExchange>` element is present.
        model_exchange_only: bool,
    },
    /// The `modelIdentifier` is not a C identifier; it names the binary, so it must not hold a path.
    #[error("modelIdentifier \"{0}\" is not a C identifier (letters, digits, '_', not starting with a digit)")]
    InvalidModelIdentifier(String),
    /// The GUID is empty.
    #[error("the guid attribute is empty")]
    EmptyGuid,
    /// Two variables have the same name.
    #[error("variable name \"{name}\" is used twice (ScalarVariable #{first} and #{second}, counted from 1)")]
    DuplicateVariableName {
        /// The name.
        name: String,
        /// Index of the first variable with it (1-based, as in the model structure).
        first: usize,
        /// Index of the second one.
        second: usize,
    },
    /// A variable has none of Real/Integer/Boolean/String/Enumeration.
    #[error("variable \"{variable}\" has no type element (Real, Integer, Boolean, String or Enumeration)")]
    NoTypeElement {
        /// The variable.
        variable: String,
    },
    /// A variable has more than one type element.
    #[error("variable \"{variable}\" has more than one type element")]
    SeveralTypeElements {
        /// The variable.
        variable: String,
    },
    /// A `<SimpleType>` has no or more than one type element.
    #[error("type definition \"{name}\" must have exactly one of Real, Integer, Boolean, String or Enumeration")]
    BadTypeDefinition {
        /// The type definition.
        name: String,
    },
    /// Two type definitions have the same name.
    #[error("type definition \"{name}\" is defined twice")]
    DuplicateTypeName {
        /// The name.
        name: String,
    },
    /// A variable's `declaredType` is not in `<TypeDefinitions>`.
    #[error("variable \"{variable}\" has declaredType \"{declared_type}\", which is not in <TypeDefinitions>")]
    UnknownDeclaredType {
        /// The variable.
        variable: String,
        /// The missing type name.
        declared_type: String,
    },
    /// A variable's `declaredType` is of another base type.
    #[error(
        "variable \"{variable}\" is {found} but its declaredType \"{declared_type}\" is {expected}"
    )]
    DeclaredTypeMismatch {
        /// The variable.
        variable: String,
        /// The declared type.
        declared_type: String,
        /// The declared type's base type.
        expected: VariableType,
        /// The variable's base type.
        found: VariableType,
    },
    /// An index in `<ModelStructure>` does not name a variable.
    #[error("<ModelStructure><{section}> refers to variable index {index}, but there are {count} variables (counted from 1)")]
    StructureIndexOutOfRange {
        /// `Outputs`, `Derivatives` or `InitialUnknowns`.
        section: &'static str,
        /// The index found.
        index: usize,
        /// The number of variables.
        count: usize,
    },
    /// `<ModelStructure><Outputs>` lists a variable that is not an output.
    #[error("<ModelStructure><Outputs> lists \"{variable}\", whose causality is {causality}, not output")]
    StructureNotOutput {
        /// The variable.
        variable: String,
        /// Its causality.
        causality: Causality,
    },
    /// A variable names a unit that `<UnitDefinitions>` does not declare.
    #[error("variable \"{variable}\" has unit \"{unit}\", which is not in <UnitDefinitions>")]
    UndeclaredUnit {
        /// The variable.
        variable: String,
        /// The unit.
        unit: String,
    },
    /// A variable names a display unit that its unit does not declare.
    #[error("variable \"{variable}\" has displayUnit \"{display_unit}\", which is no <DisplayUnit> of its unit \"{unit}\"")]
    UndeclaredDisplayUnit {
        /// The variable.
        variable: String,
        /// Its unit (none when it has no unit).
        unit: String,
        /// The display unit.
        display_unit: String,
    },
    /// A `dependencies` list is not a list of indices.
    #[error("<ModelStructure><{section}> entry {index} has dependencies \"{value}\", which is not a list of variable indices")]
    BadDependencies {
        /// The section.
        section: &'static str,
        /// The unknown's index.
        index: usize,
        /// The attribute text.
        value: String,
    },
}
