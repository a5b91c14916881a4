//! Start values from a file in the FMU's `resources/`: how a calibrated copy of an FMU gives the same binary
//! other defaults. The file (JSON, `{"start_values": {"NAME": value, ...}, ...}`; other keys are the model's)
//! is read at `fmi2Instantiate`, every value checked against the variable table as `fmi2SetXXX` checks it,
//! and applied after the model is instantiated and again at every `fmi2Reset`. The copy's model description
//! carries those start values and a GUID derived from the binary's and the file's bytes
//! ([`fmi_schema::derived_guid`]), so a description belongs to one such file and one binary.

use std::io::Read;
use std::path::Path;

use crate::variables::{Accessor, Causality, Variable};

/// Largest start-values file read \[bytes\]: a calibration holds a model file and a few dozen values, far
/// below this; a larger file is refused before it is read into memory.
pub const MAX_START_VALUES_FILE_BYTES: u64 = 16 << 20;

/// One start value, of its variable's type.
#[derive(Debug, Clone, PartialEq)]
enum StartValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    Text(String),
}

/// The start values a resources file gives, checked against the table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ResourceStarts {
    /// The GUID the model description of this copy must carry.
    pub guid: String,
    /// (index into the table, value), in the file's order.
    values: Vec<(usize, StartValue)>,
}

impl ResourceStarts {
    /// Reads `file` in `resource_dir` if it is there (`Ok(None)` if not): the values checked against
    /// `variables`, the GUID derived from `binary_guid`. An error names the file and, for a value, the
    /// variable and what is wrong with it.
    pub fn read<M>(
        resource_dir: Option<&Path>,
        file: &str,
        binary_guid: &str,
        variables: &[Variable<M>],
    ) -> Result<Option<Self>, String> {
        let Some(path) = resource_dir.map(|dir| dir.join(file)) else {
            return Ok(None);
        };
        if !path.is_file() {
            return Ok(None);
        }
        let shown = format!("resources/{file}");
        let cannot = |e: std::io::Error| format!("cannot read {shown}: {e}");
        let handle = std::fs::File::open(&path).map_err(cannot)?;
        let mut bytes = Vec::new();
        handle
            .take(MAX_START_VALUES_FILE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(cannot)?;
        if bytes.len() as u64 > MAX_START_VALUES_FILE_BYTES {
            return Err(format!(
                "{shown} is larger than {MAX_START_VALUES_FILE_BYTES} bytes"
            ));
        }
        let values = parse(&bytes, variables).map_err(|e| format!("{shown}: {e}"))?;
        Ok(Some(Self {
            guid: fmi_schema::derived_guid(binary_guid, &bytes),
            values,
        }))
    }

    /// Sets every value on `model` through the table's setters.
    pub fn apply<M>(&self, model: &mut M, variables: &[Variable<M>]) {
        for (index, value) in &self.values {
            match (&variables[*index].access, value) {
                (Accessor::Real { set: Some(set), .. }, StartValue::Real(v)) => set(model, *v),
                (Accessor::Integer { set: Some(set), .. }, StartValue::Integer(v))
                | (Accessor::Enumeration { set: Some(set), .. }, StartValue::Integer(v)) => {
                    set(model, *v)
                }
                (Accessor::Boolean { set: Some(set), .. }, StartValue::Boolean(v)) => {
                    set(model, *v)
                }
                (Accessor::String { set: Some(set), .. }, StartValue::Text(v)) => set(model, v),
                // `parse` only pairs a value with a settable variable of its type.
                _ => {}
            }
        }
    }
}

/// The `start_values` object of the file, each value checked against its variable.
fn parse<M>(bytes: &[u8], variables: &[Variable<M>]) -> Result<Vec<(usize, StartValue)>, String> {
    let document: serde_json::Value =
        serde_json::from_slice(bytes).map_err(|e| format!("not valid JSON: {e}"))?;
    let starts = document
        .get("start_values")
        .ok_or("there is no \"start_values\" object")?
        .as_object()
        .ok_or("\"start_values\" is not an object of variable names and values")?;
    let mut values = Vec::with_capacity(starts.len());
    for (name, value) in starts {
        let index = variables
            .iter()
            .position(|v| v.name == name)
            .ok_or_else(|| format!("`{name}` is not a variable of this FMU"))?;
        let variable = &variables[index];
        if variable.causality != Causality::Parameter {
            return Err(format!(
                "`{name}` is not a parameter (causality {}): only parameters take start values from here",
                variable.causality.as_xml()
            ));
        }
        let checked =
            checked_value(variable, value).map_err(|e| format!("`{name}` = {value}: {e}"))?;
        values.push((index, checked));
    }
    Ok(values)
}

/// `value` as the variable's type, within its range (every out-of-range value is refused here: a file that
/// asks for one is wrong, whatever the variable's policy for a master's values).
fn checked_value<M>(
    variable: &Variable<M>,
    value: &serde_json::Value,
) -> Result<StartValue, String> {
    match &variable.access {
        Accessor::Real { min, max, .. } => {
            let v = value.as_f64().ok_or("a Real needs a number")?;
            let (low, high) = (
                min.unwrap_or(f64::NEG_INFINITY),
                max.unwrap_or(f64::INFINITY),
            );
            if !v.is_finite() || v < low || v > high {
                return Err(format!("outside its range [{low}, {high}]"));
            }
            Ok(StartValue::Real(v))
        }
        Accessor::Integer { min, max, .. } => {
            let v = value
                .as_i64()
                .and_then(|v| i32::try_from(v).ok())
                .ok_or("an Integer needs a whole number")?;
            let (low, high) = (min.unwrap_or(i32::MIN), max.unwrap_or(i32::MAX));
            if !(low..=high).contains(&v) {
                return Err(format!("outside its range [{low}, {high}]"));
            }
            Ok(StartValue::Integer(v))
        }
        Accessor::Enumeration { declared_type, .. } => {
            let item = match value {
                serde_json::Value::String(name) => {
                    declared_type.items.iter().find(|i| i.name == name)
                }
                _ => value
                    .as_i64()
                    .and_then(|v| declared_type.items.iter().find(|i| i64::from(i.value) == v)),
            };
            let items: Vec<&str> = declared_type.items.iter().map(|i| i.name).collect();
            item.map(|i| StartValue::Integer(i.value)).ok_or_else(|| {
                format!(
                    "not an item of {} ({})",
                    declared_type.name,
                    items.join(", ")
                )
            })
        }
        Accessor::Boolean { .. } => value
            .as_bool()
            .map(StartValue::Boolean)
            .ok_or_else(|| "a Boolean needs true or false".to_string()),
        Accessor::String { .. } => value
            .as_str()
            .map(|s| StartValue::Text(s.to_string()))
            .ok_or_else(|| "a String needs a string".to_string()),
    }
}
