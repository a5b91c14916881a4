//! The calibrated `Driver.fmu`: a copy of the packaged driver whose `resources/calibration.json` gives the
//! same binary the calibration's defaults (the FMI layer applies its `start_values` at instantiation; the MPC
//! predicts with its `prediction_model` when `model_file` is empty), whose model description carries the same
//! start values, and whose GUID is derived from the binary's and the file's ([`fmi_schema::derived_guid`]), so
//! the description belongs to this calibration only. Every other entry is copied byte for byte.

use std::collections::BTreeMap;
use std::io::{Read, Seek, Write};
use std::path::Path;

use fmi_schema::{ModelDescription, VariableKind};
use serde::Serialize;
use serde_json::Value;
use vehicle_ident::identified::IdentifiedModel;
use vehicle_ident::CALIBRATION_FILE;

use crate::CalibrationError;

/// Largest model description read from the driver FMU \[bytes\].
const MAX_DESCRIPTION_BYTES: u64 = 16 << 20;
const DESCRIPTION: &str = "modelDescription.xml";

/// `resources/calibration.json`.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationFile {
    /// What the file is.
    pub description: String,
    /// The vehicle FMU it was calibrated on (file and model name).
    pub vehicle: String,
    /// The command that wrote it.
    pub command: String,
    /// The driver's parameters as this copy's defaults, by FMU variable name.
    pub start_values: BTreeMap<String, Value>,
    /// What was adjusted on the way (a figure outside the driver's range, ...).
    pub notes: Vec<String>,
    /// The MPC's prediction model (the identified model file).
    pub prediction_model: IdentifiedModel,
}

/// A driver FMU's bytes and what the copy changed.
#[derive(Debug, Clone)]
pub struct CalibratedDriver {
    /// The `.fmu` file.
    pub fmu: Vec<u8>,
    /// The GUID of the copy.
    pub guid: String,
    /// The GUID of the driver it was copied from.
    pub base_guid: String,
    /// `resources/calibration.json` as written (figures clamped into the driver's ranges, with their notes).
    pub file: CalibrationFile,
}

/// The copy of `driver_fmu` with `file` in its resources. A Real figure outside the driver's declared range
/// is clamped into it, with a note in the file (the binary would refuse it at instantiation); any other value
/// that does not fit its variable is refused, naming it.
pub fn calibrated_driver(
    driver_fmu: &Path,
    file: &CalibrationFile,
) -> Result<CalibratedDriver, CalibrationError> {
    let mut file = file.clone();
    let fail = |what: String| CalibrationError::Output(format!("{}: {what}", driver_fmu.display()));
    let handle = std::fs::File::open(driver_fmu).map_err(|e| fail(format!("cannot open: {e}")))?;
    let mut archive = zip::ZipArchive::new(handle).map_err(|e| fail(format!("not an FMU: {e}")))?;
    let xml = read_description(&mut archive).map_err(fail)?;
    let description = ModelDescription::parse(&xml).map_err(|e| fail(e.to_string()))?;
    if description.model_name != "Driver" {
        return Err(fail(format!(
            "is the FMU of model {}, not this project's Driver",
            description.model_name
        )));
    }
    clamp_into_ranges(&description, &mut file);
    let starts = start_texts(&description, &file.start_values).map_err(fail)?;
    let mut calibration_json = serde_json::to_string_pretty(&file)
        .map_err(|e| CalibrationError::Output(format!("cannot write {CALIBRATION_FILE}: {e}")))?;
    calibration_json.push('\n');
    let guid = fmi_schema::derived_guid(&description.guid, calibration_json.as_bytes());
    let rewritten = fmi_schema::rewrite_guid_and_starts(&xml, &guid, &starts)
        .map_err(|e| fail(e.to_string()))?;
    let fmu = rewrite_archive(&mut archive, &rewritten, &calibration_json).map_err(fail)?;
    Ok(CalibratedDriver {
        fmu,
        guid,
        base_guid: description.guid.clone(),
        file,
    })
}

fn read_description<R: Read + Seek>(archive: &mut zip::ZipArchive<R>) -> Result<String, String> {
    let entry = archive
        .by_name(DESCRIPTION)
        .map_err(|e| format!("has no {DESCRIPTION}: {e}"))?;
    let mut xml = String::new();
    entry
        .take(MAX_DESCRIPTION_BYTES + 1)
        .read_to_string(&mut xml)
        .map_err(|e| format!("cannot read {DESCRIPTION}: {e}"))?;
    if xml.len() as u64 > MAX_DESCRIPTION_BYTES {
        return Err(format!(
            "{DESCRIPTION} is larger than {MAX_DESCRIPTION_BYTES} bytes"
        ));
    }
    Ok(xml)
}

/// Clamps each Real value into its variable's declared range, noting it.
fn clamp_into_ranges(description: &ModelDescription, file: &mut CalibrationFile) {
    for (name, value) in file.start_values.iter_mut() {
        let Some(VariableKind::Real(real)) = description.variable(name).map(|v| &v.kind) else {
            continue;
        };
        let Some(v) = value.as_f64().filter(|v| v.is_finite()) else {
            continue;
        };
        let (low, high) = (
            real.min.unwrap_or(f64::NEG_INFINITY),
            real.max.unwrap_or(f64::INFINITY),
        );
        let clamped = v.clamp(low, high);
        if clamped != v {
            file.notes.push(format!(
                "{name}: the vehicle's figure {v} is outside the driver's range [{low}, {high}]; set to {clamped}"
            ));
            *value = Value::from(clamped);
        }
    }
}

/// Each value as the XML writes its start, checked against the variable: a parameter of that type, within
/// its range.
fn start_texts(
    description: &ModelDescription,
    values: &BTreeMap<String, Value>,
) -> Result<BTreeMap<String, String>, String> {
    let mut texts = BTreeMap::new();
    for (name, value) in values {
        let variable = description
            .variable(name)
            .ok_or_else(|| format!("has no variable `{name}` to calibrate"))?;
        if variable.causality != fmi_schema::Causality::Parameter {
            return Err(format!("`{name}` is not a parameter"));
        }
        let wrong = || format!("`{name}` = {value} is not a value of its type");
        let text = match &variable.kind {
            VariableKind::Real(real) => {
                let v = value.as_f64().filter(|v| v.is_finite()).ok_or_else(wrong)?;
                let (low, high) = (
                    real.min.unwrap_or(f64::NEG_INFINITY),
                    real.max.unwrap_or(f64::INFINITY),
                );
                if !(low..=high).contains(&v) {
                    return Err(format!("`{name}` = {v} is outside its range [{low}, {high}]"));
                }
                format!("{v:?}")
            }
            VariableKind::Integer(integer) => {
                let v = value.as_i64().ok_or_else(wrong)?;
                let (low, high) = (
                    integer.min.map_or(i64::from(i32::MIN), i64::from),
                    integer.max.map_or(i64::from(i32::MAX), i64::from),
                );
                if !(low..=high).contains(&v) {
                    return Err(format!("`{name}` = {v} is outside its range [{low}, {high}]"));
                }
                v.to_string()
            }
            VariableKind::Boolean(_) => value.as_bool().ok_or_else(wrong)?.to_string(),
            VariableKind::String(_) => value.as_str().ok_or_else(wrong)?.to_string(),
            VariableKind::Enumeration(_) => {
                return Err(format!(
                    "`{name}` is an enumeration: a calibration sets Real, Integer and Boolean parameters only"
                ))
            }
        };
        texts.insert(name.clone(), text);
    }
    Ok(texts)
}

/// The archive with the description replaced and `resources/calibration.json` added (replacing one already
/// there: a copy of a copy), every other entry copied as it is.
fn rewrite_archive<R: Read + Seek>(
    archive: &mut zip::ZipArchive<R>,
    xml: &str,
    calibration_json: &str,
) -> Result<Vec<u8>, String> {
    let resource = format!("resources/{CALIBRATION_FILE}");
    let mut writer = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let write_error = |e: &dyn std::fmt::Display| format!("cannot write the copy: {e}");
    for index in 0..archive.len() {
        let entry = archive
            .by_index_raw(index)
            .map_err(|e| format!("cannot read entry {index}: {e}"))?;
        let name = entry
            .name()
            .map_err(|e| format!("entry {index} has no readable name: {e}"))?
            .to_string();
        if name == DESCRIPTION {
            writer
                .start_file(DESCRIPTION, options)
                .map_err(|e| write_error(&e))?;
            writer
                .write_all(xml.as_bytes())
                .map_err(|e| write_error(&e))?;
        } else if name != resource {
            writer.raw_copy_file(entry).map_err(|e| write_error(&e))?;
        }
    }
    writer
        .start_file(&resource, options)
        .map_err(|e| write_error(&e))?;
    writer
        .write_all(calibration_json.as_bytes())
        .map_err(|e| write_error(&e))?;
    let cursor = writer.finish().map_err(|e| write_error(&e))?;
    Ok(cursor.into_inner())
}
