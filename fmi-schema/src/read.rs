//! Reading `modelDescription.xml`: a shape check, serde, then the checks a master relies on.
//!
//! serde reports a missing attribute or a second type element without saying which element it was in
//! ("missing field `@name`"). So before serde runs, one pass over the XML events checks what serde would
//! report badly: the root element and its required attributes, that there is a `<CoSimulation>`, each
//! variable's and type definition's name and single type element, and the `dependencies` lists. After that
//! serde fills the types, and [`ModelDescription::validate`] checks what needs the whole document: unique
//! names, declared types that exist, model-structure indices in range.
//!
//! Unknown elements and attributes (annotations, vendor extensions) are ignored, as the standard allows.

use std::borrow::Cow;
use std::collections::HashMap;
use std::path::Path;

use quick_xml::events::{BytesStart, Event};

use crate::description::{ModelDescription, SimpleType, Unknowns};
use crate::error::ModelDescriptionError;
use crate::variable::{Causality, ScalarVariable};

/// The child elements that give a variable or a type definition its type.
const TYPE_ELEMENTS: [&str; 5] = ["Real", "Integer", "Boolean", "String", "Enumeration"];

impl ModelDescription {
    /// Parses and checks a `modelDescription.xml` text.
    pub fn parse(xml: &str) -> Result<Self, ModelDescriptionError> {
        check_shape(xml)?;
        let description: ModelDescription =
            quick_xml::de::from_str(xml).map_err(|e| ModelDescriptionError::Xml(e.to_string()))?;
        description.validate()?;
        Ok(description)
    }

    /// Reads, parses and checks a `modelDescription.xml` file.
    pub fn from_file(path: &Path) -> Result<Self, ModelDescriptionError> {
        let xml = std::fs::read_to_string(path).map_err(|source| ModelDescriptionError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&xml)
    }

    /// The checks that need more than one element: FMI 2.0, a non-empty GUID, a `modelIdentifier` that is a C
    /// identifier, unique type and variable names, declared types that exist and have the variable's base
    /// type, model-structure indices that name variables, and outputs in `<Outputs>` only.
    pub fn validate(&self) -> Result<(), ModelDescriptionError> {
        check_version(&self.fmi_version)?;
        if self.guid.trim().is_empty() {
            return Err(ModelDescriptionError::EmptyGuid);
        }
        let identifier = &self.co_simulation.model_identifier;
        if !is_c_identifier(identifier) {
            return Err(ModelDescriptionError::InvalidModelIdentifier(
                identifier.clone(),
            ));
        }
        let types = self.type_definitions();
        for (i, simple) in types.iter().enumerate() {
            if types[..i].iter().any(|t| t.name == simple.name) {
                return Err(ModelDescriptionError::DuplicateTypeName {
                    name: simple.name.clone(),
                });
            }
        }
        let variables = self.variables();
        let mut by_name: HashMap<&str, usize> = HashMap::with_capacity(variables.len());
        for (i, variable) in variables.iter().enumerate() {
            check_declared_type(variable, types)?;
            if let Some(first) = by_name.insert(&variable.name, i) {
                return Err(ModelDescriptionError::DuplicateVariableName {
                    name: variable.name.clone(),
                    first: first + 1,
                    second: i + 1,
                });
            }
        }
        let structure = &self.model_structure;
        for (section, unknowns) in [
            ("Outputs", &structure.outputs),
            ("Derivatives", &structure.derivatives),
            ("InitialUnknowns", &structure.initial_unknowns),
        ] {
            check_indices(section, unknowns, variables.len())?;
        }
        for output in &structure.outputs.unknowns {
            let variable = &variables[output.index - 1];
            if variable.causality != Causality::Output {
                return Err(ModelDescriptionError::StructureNotOutput {
                    variable: variable.name.clone(),
                    causality: variable.causality,
                });
            }
        }
        Ok(())
    }
}

impl ModelDescription {
    /// The standard's rule on units, which [`parse`](Self::parse) leaves to the FMU's author so that a master
    /// still loads a careless FMU: every unit a variable uses (its own or its declared type's) is declared in
    /// `<UnitDefinitions>`, and every display unit is a `<DisplayUnit>` of that unit.
    pub fn check_units(&self) -> Result<(), ModelDescriptionError> {
        for variable in self.variables() {
            let unit = self.unit_of(variable);
            let definition =
                match unit {
                    Some(unit) => Some(self.unit(unit).ok_or_else(|| {
                        ModelDescriptionError::UndeclaredUnit {
                            variable: variable.name.clone(),
                            unit: unit.to_string(),
                        }
                    })?),
                    None => None,
                };
            let Some(display_unit) = self.display_unit_of(variable) else {
                continue;
            };
            let declared =
                definition.is_some_and(|d| d.display_units.iter().any(|u| u.name == display_unit));
            if !declared {
                return Err(ModelDescriptionError::UndeclaredDisplayUnit {
                    variable: variable.name.clone(),
                    unit: unit.unwrap_or_default().to_string(),
                    display_unit: display_unit.to_string(),
                });
            }
        }
        Ok(())
    }
}

fn check_version(found: &str) -> Result<(), ModelDescriptionError> {
    if found == "2.0" {
        Ok(())
    } else {
        Err(ModelDescriptionError::UnsupportedFmiVersion {
            found: found.to_string(),
        })
    }
}

/// FMI 2.0 requires the modelIdentifier to be a valid C function-name prefix; checking it also keeps a
/// hostile archive from steering the binary path (`../x`) out of the extracted folder.
fn is_c_identifier(text: &str) -> bool {
    let mut chars = text.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn check_declared_type(
    variable: &ScalarVariable,
    types: &[SimpleType],
) -> Result<(), ModelDescriptionError> {
    let Some(declared_type) = variable.declared_type() else {
        return Ok(());
    };
    let Some(definition) = types.iter().find(|t| t.name == declared_type) else {
        return Err(ModelDescriptionError::UnknownDeclaredType {
            variable: variable.name.clone(),
            declared_type: declared_type.to_string(),
        });
    };
    let expected = definition.kind.variable_type();
    let found = variable.variable_type();
    if expected != found {
        return Err(ModelDescriptionError::DeclaredTypeMismatch {
            variable: variable.name.clone(),
            declared_type: declared_type.to_string(),
            expected,
            found,
        });
    }
    Ok(())
}

fn check_indices(
    section: &'static str,
    unknowns: &Unknowns,
    count: usize,
) -> Result<(), ModelDescriptionError> {
    let in_range = |index: usize| {
        if (1..=count).contains(&index) {
            Ok(())
        } else {
            Err(ModelDescriptionError::StructureIndexOutOfRange {
                section,
                index,
                count,
            })
        }
    };
    for unknown in &unknowns.unknowns {
        in_range(unknown.index)?;
        for &dependency in unknown.dependencies.iter().flatten() {
            in_range(dependency)?;
        }
    }
    Ok(())
}

/// A variable or type definition being read, with the number of type elements seen in it.
enum Open {
    Variable { name: String, types: usize },
    Type { name: String, types: usize },
}

/// The pass over the XML events described in the module doc. Text that is not well-formed XML and a wrong
/// root element end it at once; otherwise a problem with the root's attributes comes first, then a missing
/// `<CoSimulation>`, then the first problem in document order.
fn check_shape(xml: &str) -> Result<(), ModelDescriptionError> {
    let mut reader = quick_xml::Reader::from_str(xml);
    // Element names from the root down to the parent of the element being read.
    let mut path: Vec<String> = Vec::new();
    let mut open: Option<Open> = None;
    let mut first_problem: Option<ModelDescriptionError> = None;
    let mut root_problem: Option<ModelDescriptionError> = None;
    let (mut root, mut co_simulation, mut model_exchange) = (false, false, false);
    let mut variables = 0;
    loop {
        let (element, empty) = match reader.read_event() {
            Ok(Event::Start(e)) => (e, false),
            Ok(Event::Empty(e)) => (e, true),
            Ok(Event::End(_)) => {
                path.pop();
                if path.len() == 2 {
                    note(&mut first_problem, close(open.take()));
                }
                continue;
            }
            Ok(Event::Eof) => break,
            Ok(_) => continue,
            Err(e) => return Err(ModelDescriptionError::Xml(e.to_string())),
        };
        let name = element.name().as_ref().to_string();
        let depth = path.len();
        let parents: Vec<&str> = path.iter().map(String::as_str).collect();
        let problem = match parents.as_slice() {
            [] => {
                root = true;
                if name != ROOT {
                    return Err(ModelDescriptionError::WrongRoot { found: name });
                }
                root_problem = check_root(&element).err();
                Ok(())
            }
            [_] => {
                co_simulation |= name == "CoSimulation";
                model_exchange |= name == "ModelExchange";
                Ok(())
            }
            [_, "TypeDefinitions"] if name == "SimpleType" => {
                required(&element, "SimpleType", "name").map(|name| {
                    open = Some(Open::Type { name, types: 0 });
                })
            }
            [_, "ModelVariables"] if name == "ScalarVariable" => {
                variables += 1;
                open_variable(&element, variables).map(|variable| open = Some(variable))
            }
            [_, "TypeDefinitions", "SimpleType"] | [_, "ModelVariables", "ScalarVariable"]
                if TYPE_ELEMENTS.contains(&name.as_str()) =>
            {
                count_type_element(&mut open, &name, &element)
            }
            [_, "ModelStructure", section] if name == "Unknown" => {
                check_dependencies(section, &element)
            }
            _ => Ok(()),
        };
        note(&mut first_problem, problem);
        if !empty {
            path.push(name);
        } else if depth == 2 {
            note(&mut first_problem, close(open.take()));
        }
    }
    if !root {
        return Err(ModelDescriptionError::Xml(
            "the document has no root element".into(),
        ));
    }
    if let Some(problem) = root_problem {
        return Err(problem);
    }
    if !co_simulation {
        return Err(ModelDescriptionError::NoCoSimulation {
            model_exchange_only: model_exchange,
        });
    }
    first_problem.map_or(Ok(()), Err)
}

/// Keeps the first problem.
fn note(first: &mut Option<ModelDescriptionError>, result: Result<(), ModelDescriptionError>) {
    if let (None, Err(problem)) = (&first, result) {
        *first = Some(problem);
    }
}

/// The root element's name: serde ignores it, so it is checked here.
const ROOT: &str = "fmiModelDescription";

/// The root's attributes that serde would report without naming the element. The version comes first: an
/// FMI 3.0 file has no `guid`.
fn check_root(element: &BytesStart<'_>) -> Result<(), ModelDescriptionError> {
    check_version(&required(element, ROOT, "fmiVersion")?)?;
    required(element, ROOT, "modelName")?;
    required(element, ROOT, "guid")?;
    Ok(())
}

/// A `<ScalarVariable>` (the `index`-th, from 1) with its required attributes.
fn open_variable(element: &BytesStart<'_>, index: usize) -> Result<Open, ModelDescriptionError> {
    let name = required(element, &format!("ScalarVariable #{index}"), "name")?;
    required(
        element,
        &format!("ScalarVariable name=\"{name}\""),
        "valueReference",
    )?;
    Ok(Open::Variable { name, types: 0 })
}

/// A type element inside the open variable or type definition; an enumeration variable names its type.
fn count_type_element(
    open: &mut Option<Open>,
    name: &str,
    element: &BytesStart<'_>,
) -> Result<(), ModelDescriptionError> {
    match open {
        Some(Open::Variable {
            name: variable,
            types,
        }) => {
            *types += 1;
            if name == "Enumeration" {
                let owner = format!("Enumeration of variable \"{variable}\"");
                required(element, &owner, "declaredType")?;
            }
        }
        Some(Open::Type { types, .. }) => *types += 1,
        None => {}
    }
    Ok(())
}

/// The end of a variable or type definition: exactly one type element.
fn close(open: Option<Open>) -> Result<(), ModelDescriptionError> {
    match open {
        Some(Open::Variable { name, types: 0 }) => {
            Err(ModelDescriptionError::NoTypeElement { variable: name })
        }
        Some(Open::Variable { name, types: 2.. }) => {
            Err(ModelDescriptionError::SeveralTypeElements { variable: name })
        }
        Some(Open::Type { name, types }) if types != 1 => {
            Err(ModelDescriptionError::BadTypeDefinition { name })
        }
        _ => Ok(()),
    }
}

/// An `<Unknown>`'s `dependencies` must be a list of indices (their range is checked after serde).
fn check_dependencies(
    section: &str,
    element: &BytesStart<'_>,
) -> Result<(), ModelDescriptionError> {
    let section = match section {
        "Outputs" => "Outputs",
        "Derivatives" => "Derivatives",
        "InitialUnknowns" => "InitialUnknowns",
        _ => return Ok(()),
    };
    let Some(value) = attribute(element, "dependencies")? else {
        return Ok(());
    };
    if value
        .split_whitespace()
        .all(|item| item.parse::<usize>().is_ok())
    {
        return Ok(());
    }
    // A bad index is serde's to report.
    let index = attribute(element, "index")?
        .and_then(|text| text.trim().parse().ok())
        .unwrap_or_default();
    Err(ModelDescriptionError::BadDependencies {
        section,
        index,
        value: value.into_owned(),
    })
}

/// The value of an attribute, unescaped.
fn attribute<'a>(
    element: &'a BytesStart<'_>,
    name: &str,
) -> Result<Option<Cow<'a, str>>, ModelDescriptionError> {
    let xml = |e: &dyn std::fmt::Display| ModelDescriptionError::Xml(e.to_string());
    match element.try_get_attribute(name).map_err(|e| xml(&e))? {
        None => Ok(None),
        Some(attribute) => attribute
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map(Some)
            .map_err(|e| xml(&e)),
    }
}

/// The value of an attribute the standard requires.
fn required(
    element: &BytesStart<'_>,
    owner: &str,
    name: &'static str,
) -> Result<String, ModelDescriptionError> {
    match attribute(element, name)? {
        Some(value) => Ok(value.into_owned()),
        None => Err(ModelDescriptionError::MissingAttribute {
            element: owner.to_string(),
            attribute: name,
        }),
    }
}
