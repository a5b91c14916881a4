//! `fmi-schema`: the FMI 2.0 model-description types, one set of serde structs that both reads and writes
//! `modelDescription.xml` (as rust-fmi's crate of the same name does).
//!
//! [`ModelDescription::parse`] reads a description and checks what a master relies on, with an error that
//! names the element and the problem ([`ModelDescriptionError`]); it accepts third-party FMUs (unknown elements
//! and attributes are ignored, as the standard allows). [`ModelDescription::to_xml`] writes one: the FMI layer
//! builds its description from its variable table and writes it through the same types the host reads.
//! Only co-simulation is modelled: `<ModelExchange>` is kept as present or absent.

mod description;
mod error;
mod read;
mod rewrite;
mod variable;
mod write;

pub use description::{
    BaseUnit, CoSimulation, DefaultExperiment, DisplayUnit, EnumerationItem, EnumerationType,
    IntegerType, LogCategories, LogCategory, ModelDescription, ModelExchange, ModelStructure,
    ModelVariables, NoAttributes, RealType, SimpleType, SimpleTypeKind, TypeDefinitions, Unit,
    UnitDefinitions, Unknown, Unknowns,
};
pub use error::ModelDescriptionError;
pub use rewrite::{derived_guid, guid_of_bytes, rewrite_guid_and_starts};
pub use variable::{
    Annotations, BooleanVariable, Causality, EnumerationVariable, Initial, IntegerVariable,
    RealVariable, ScalarVariable, StringVariable, Variability, VariableKind, VariableType,
};
