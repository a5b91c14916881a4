//! The model description of a model, built from its static info and variable table as an
//! [`fmi_schema::ModelDescription`] (the types the host reads with) and written by them; and the GUID.

use std::any::TypeId;
use std::sync::Mutex;

use fmi_schema as schema;

use crate::logger::Category;
use crate::model::SlaveModel;
use crate::units::find_unit;
use crate::variables::{Accessor, Causality, EnumType, Variable};

/// The GUID of `M`: a hash of its whole written interface, so that any change to a name, a value reference, a
/// type, a start value or a unit changes it and an old `modelDescription.xml` is refused. Written once per
/// model type and process (each instantiation and FMU state asks for it).
pub fn guid<M: SlaveModel>() -> String {
    static GUIDS: Mutex<Vec<(TypeId, &'static str)>> = Mutex::new(Vec::new());
    // A panic while the lock was held left nothing half-done: the list only grows by whole entries.
    let mut guids = GUIDS
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let model = TypeId::of::<M>();
    if let Some((_, guid)) = guids.iter().find(|(id, _)| *id == model) {
        return (*guid).to_string();
    }
    let guid = guid_of(&interface_text::<M>());
    // One short string per model type for the life of the process.
    guids.push((model, Box::leak(guid.clone().into_boxed_str())));
    guid
}

/// The model description of `M`, with its GUID.
pub fn description<M: SlaveModel>() -> schema::ModelDescription {
    build::<M>(guid::<M>())
}

/// The complete `modelDescription.xml` of `M`.
pub fn model_description<M: SlaveModel>() -> Result<String, schema::ModelDescriptionError> {
    description::<M>().to_xml(Some(&generated_comment::<M>()))
}

/// The XML comment that says where the file comes from and which command rewrites it (without
/// `--test model_description`: XML forbids "--" in a comment).
fn generated_comment<M: SlaveModel>() -> String {
    let crate_name = format!("fmu-{}", M::INFO.model_identifier.to_lowercase());
    format!(
        "Generated from the variable table in {crate_name}/src; do not edit. Rewrite it with: \
         UPDATE_MODEL_DESCRIPTION=1 cargo test -p {crate_name}"
    )
}

/// What the GUID hashes: the XML with an empty GUID.
fn interface_text<M: SlaveModel>() -> String {
    let interface = build::<M>(String::new());
    // Writing these types cannot fail (the drift test writes them on every run); were it to, the value's
    // Debug text is as complete a fingerprint of the interface.
    interface
        .to_xml(Some(&generated_comment::<M>()))
        .unwrap_or_else(|_| format!("{interface:?}"))
}

/// A UUID-shaped 128-bit FNV-1a hash (one definition with the calibrated copies' derived GUIDs).
fn guid_of(text: &str) -> String {
    fmi_schema::guid_of_bytes(text.as_bytes())
}

fn build<M: SlaveModel>(guid: String) -> schema::ModelDescription {
    let info = &M::INFO;
    let variables = M::variables();
    let experiment = &info.default_experiment;
    schema::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_name.into(),
        guid,
        description: Some(info.description.into()),
        author: Some(info.author.into()),
        version: Some(info.version.into()),
        copyright: None,
        license: Some(info.license.into()),
        generation_tool: Some(format!("fmi-slave {}", env!("CARGO_PKG_VERSION"))),
        generation_date_and_time: None,
        variable_naming_convention: Some("flat".into()),
        number_of_event_indicators: Some(0),
        model_exchange: None,
        co_simulation: schema::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: M::SUPPORTS_FMU_STATE,
            can_serialize_fmu_state: M::SUPPORTS_FMU_STATE,
            provides_directional_derivative: false,
        },
        unit_definitions: unit_definitions(variables),
        type_definitions: schema::TypeDefinitions {
            types: info.enum_types.iter().map(|t| simple_type(t)).collect(),
        },
        log_categories: schema::LogCategories {
            categories: Category::ALL
                .iter()
                .map(|category| schema::LogCategory {
                    name: category.name().into(),
                    description: Some(category.description().into()),
                })
                .collect(),
        },
        default_experiment: Some(schema::DefaultExperiment {
            start_time_s: Some(experiment.start_time_s),
            stop_time_s: Some(experiment.stop_time_s),
            tolerance: None,
            step_size_s: Some(experiment.step_size_s),
        }),
        model_variables: schema::ModelVariables {
            variables: variables.iter().map(scalar_variable).collect(),
        },
        model_structure: schema::ModelStructure {
            outputs: unknowns(variables, |c| c == Causality::Output),
            derivatives: schema::Unknowns::default(),
            initial_unknowns: unknowns(variables, |c| {
                matches!(c, Causality::Output | Causality::CalculatedParameter)
            }),
        },
    }
}

/// Every unit the table names, sorted by name, with its base unit and display units.
fn unit_definitions<M>(variables: &[Variable<M>]) -> schema::UnitDefinitions {
    let mut names: Vec<&str> = variables
        .iter()
        .filter_map(|variable| match &variable.access {
            Accessor::Real { unit, .. } => *unit,
            _ => None,
        })
        .collect();
    names.sort_unstable();
    names.dedup();
    schema::UnitDefinitions {
        // `check_table` refuses a unit that is not known, so none is left out here.
        units: names
            .into_iter()
            .filter_map(find_unit)
            .map(|unit| schema::Unit {
                name: unit.name.into(),
                base_unit: Some(schema::BaseUnit {
                    kg: unit.kg.into(),
                    m: unit.m.into(),
                    s: unit.s.into(),
                    rad: unit.rad.into(),
                    factor: unit.factor,
                    ..schema::BaseUnit::default()
                }),
                display_units: unit
                    .display_units
                    .iter()
                    .map(|display| schema::DisplayUnit {
                        name: display.name.into(),
                        factor: display.factor,
                        offset: 0.0,
                    })
                    .collect(),
            })
            .collect(),
    }
}

fn simple_type(enum_type: &EnumType) -> schema::SimpleType {
    schema::SimpleType {
        name: enum_type.name.into(),
        description: Some(enum_type.description.into()),
        kind: schema::SimpleTypeKind::Enumeration(schema::EnumerationType {
            quantity: None,
            items: enum_type
                .items
                .iter()
                .map(|item| schema::EnumerationItem {
                    name: item.name.into(),
                    value: item.value,
                    description: Some(item.description.into()),
                })
                .collect(),
        }),
    }
}

fn scalar_variable<M>(variable: &Variable<M>) -> schema::ScalarVariable {
    let kind = match &variable.access {
        Accessor::Real {
            start,
            min,
            max,
            unit,
            display_unit,
            ..
        } => schema::VariableKind::Real(schema::RealVariable {
            unit: unit.map(String::from),
            display_unit: display_unit.map(String::from),
            min: *min,
            max: *max,
            start: *start,
            ..schema::RealVariable::default()
        }),
        Accessor::Integer {
            start, min, max, ..
        } => schema::VariableKind::Integer(schema::IntegerVariable {
            min: *min,
            max: *max,
            start: *start,
            ..schema::IntegerVariable::default()
        }),
        Accessor::Boolean { start, .. } => schema::VariableKind::Boolean(schema::BooleanVariable {
            declared_type: None,
            start: *start,
        }),
        Accessor::String { start, .. } => schema::VariableKind::String(schema::StringVariable {
            declared_type: None,
            start: start.map(String::from),
        }),
        Accessor::Enumeration {
            start,
            declared_type,
            ..
        } => schema::VariableKind::Enumeration(schema::EnumerationVariable {
            declared_type: declared_type.name.into(),
            quantity: None,
            min: None,
            max: None,
            start: *start,
        }),
    };
    schema::ScalarVariable {
        name: variable.name.into(),
        value_reference: variable.value_reference,
        description: Some(variable.description.into()),
        causality: variable.causality.into(),
        variability: variable.variability.into(),
        initial: None,
        kind,
        annotations: None,
    }
}

/// The 1-based indices, in table order, of the variables whose causality matches.
fn unknowns<M>(variables: &[Variable<M>], keep: impl Fn(Causality) -> bool) -> schema::Unknowns {
    schema::Unknowns {
        unknowns: variables
            .iter()
            .enumerate()
            .filter(|(_, v)| keep(v.causality))
            .map(|(i, _)| schema::Unknown {
                index: i + 1,
                dependencies: None,
                dependencies_kind: None,
            })
            .collect(),
    }
}

/// The drift check of the committed `modelDescription.xml` (rust-analyzer's codegen-check pattern): `Ok`
/// when the file at `path` equals what the table writes. With `UPDATE_MODEL_DESCRIPTION=1` in the
/// environment it rewrites the file instead. The error says which command rewrites it.
pub fn check_committed<M: SlaveModel>(path: &std::path::Path) -> Result<(), String> {
    // A table the layer would refuse at instantiation must not be committed as a description either.
    crate::variables::check_table(M::variables())
        .map_err(|e| format!("the variable table is invalid: {e}"))?;
    let rendered = model_description::<M>().map_err(|e| e.to_string())?;
    if std::env::var_os("UPDATE_MODEL_DESCRIPTION").is_some_and(|v| v == "1") {
        return std::fs::write(path, &rendered)
            .map_err(|e| format!("cannot write {}: {e}", path.display()));
    }
    let committed = std::fs::read_to_string(path).unwrap_or_default();
    if committed == rendered {
        return Ok(());
    }
    let first_difference = committed
        .lines()
        .zip(rendered.lines())
        .position(|(a, b)| a != b)
        .map(|line| line + 1)
        .unwrap_or_else(|| committed.lines().count().min(rendered.lines().count()) + 1);
    Err(format!(
        "{} differs from what the variable table renders (first at line {first_difference}). If the \
         interface change is intended, rewrite it with:\n    UPDATE_MODEL_DESCRIPTION=1 cargo test -p fmu-{} \
         --test model_description\nand commit the file (its GUID changes with it).",
        path.display(),
        M::INFO.model_identifier.to_lowercase()
    ))
}

/// Checks that the description of `M`, written and read back through `fmi-schema`, is the value the table
/// builds, and that it passes the checks the host makes when it loads the FMU.
pub fn check_round_trip<M: SlaveModel>() -> Result<(), String> {
    let built = description::<M>();
    built.validate().map_err(|e| e.to_string())?;
    let xml = model_description::<M>().map_err(|e| e.to_string())?;
    let read = schema::ModelDescription::parse(&xml).map_err(|e| e.to_string())?;
    if read == built {
        Ok(())
    } else {
        Err(format!(
            "{}: the description read back differs from the one built:\n{read:#?}\nbuilt:\n{built:#?}",
            M::INFO.model_name
        ))
    }
}

/// Checks that every unit and display unit a variable of `M` uses is declared in `<UnitDefinitions>`, and
/// every declared unit with its `<BaseUnit>`.
pub fn check_units<M: SlaveModel>() -> Result<(), String> {
    let built = description::<M>();
    built.check_units().map_err(|e| e.to_string())?;
    match built
        .unit_definitions
        .units
        .iter()
        .find(|unit| unit.base_unit.is_none())
    {
        Some(unit) => Err(format!("unit \"{}\" has no <BaseUnit>", unit.name)),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_changes_with_any_character_of_the_interface() {
        assert_ne!(guid_of("a"), guid_of("b"));
        assert_eq!(guid_of("same"), guid_of("same"));
        assert_eq!(guid_of("x").len(), 38);
    }
}
