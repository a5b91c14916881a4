//! The identified-model file: the one serde type (JSON) that carries the simplified vehicle model of thesis
//! section 3.1.3 from the identification (`fmu-tools identify`) to the models that run it (the simplified
//! vehicle here, the MPC driver later).
//!
//! The model, with `u = (gas %, brake %)` and `n` the engaged gear:
//!
//! ```text
//! x(k+1) = A x(k) + B f(c(k)) G(n(k)) (u(k) + u0) + e   f: the gas is cut while the clutch is open (eq. 3.3)
//! y(k)   = V(n(k)) (C x(k) + d)                       y: vehicle speed [m/s]
//!                                                      (+ s y(k)^2 in the state update: air drag, optional)
//! ```
//!
//! where `V(n) = identification_gear_ratio / ratio(n)` and `G(n)` depend on [`GearScaling`]: the thesis's
//! eq. 3.2 scales the output (`V` as written, `G = 1`); [`GearScaling::GasInput`] scales the gas instead
//! (`V = 1`, `G = diag(1 / V(n), 1)`). `u0 = (gas_offset_pct, 0)` is the engine's drag as a pedal offset.
//! `e` (`state_offset`) and `d` (`output_offset`) carry the operating
//! point: a mean-removed model has `e = -B u_mean` and `d = y_mean`, a model with an identified offset (the
//! constant part of the road load) has it in `e`. The speed is held at >= 0 by moving the state along
//! `floor_direction` (a vector `v` with `C v = 1`) whenever `C x + d` would fall below 0, the way the
//! ARX model it came from would go on from a clamped output.
//!
//! This module depends on serde (and serde_json for the file) only, so that any crate can read the file.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

mod json_location;
use json_location::json_error;

/// The format version this crate writes and reads.
pub const FORMAT_VERSION: u32 = 1;

/// Number of model inputs: gas (accelerator pedal) and brake pedal, both in %.
pub const INPUT_COUNT: usize = 2;

/// The sample times a model file may have \[s\]: every size that follows from it (the simplified vehicle's
/// steps per communication step, the MPC's ticks per sample and its clutch and lockout counts) stays small.
/// Vehicle speed models are identified at 0.01-1 s; a file outside this range is no such model.
pub const SAMPLE_TIME_RANGE_S: (f64, f64) = (1e-3, 10.0);

/// Most states a model file may have: the observable form of the largest ARX orders `fmu-tools identify`
/// takes has 63; the MPC's observer works on (states + 2)² covariances every sample.
pub const MAX_STATES: usize = 64;

/// Largest `driveline.clutch_time_s` \[s\]: an AMT shift opens the clutch for about 0.5-1 s.
pub const MAX_CLUTCH_TIME_S: f64 = 10.0;

/// Largest `driveline.shift_lockout_s` \[s\].
pub const MAX_SHIFT_LOCKOUT_S: f64 = 60.0;

/// Largest model file read \[bytes\]: the shipped model has 3 kB, one of [`MAX_STATES`] states about 100 kB.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// The model file an FMU ships in its `resources/` folder (the simplified vehicle's, which the MPC driver
/// predicts with), read when its `model_file` parameter is empty.
pub const SHIPPED_MODEL_FILE: &str = "simplified_model.json";

/// Where an FMU reads its model file: `model_file` as set (a path relative to the working directory), else
/// [`SHIPPED_MODEL_FILE`] in the FMU's resources folder; `None` when `model_file` is empty and the master gave
/// no resources folder.
pub fn model_file_path(model_file: &str, resource_dir: Option<&Path>) -> Option<PathBuf> {
    model_file_path_or(model_file, resource_dir, SHIPPED_MODEL_FILE)
}

/// The model file `fmu-tools calibrate` identifies from the reference truck (9 L, 40 t) through the
/// vehicle's public interface only (issue 13); Vehicle.fmu ships it beside [`SHIPPED_MODEL_FILE`].
pub const CALIBRATED_MODEL_FILE: &str = "calibrated_model.json";

/// [`model_file_path`] with `shipped` (a file name in the resources folder) as the file read when
/// `model_file` is empty: Vehicle.fmu and Driver.fmu need not ship the same default.
pub fn model_file_path_or(
    model_file: &str,
    resource_dir: Option<&Path>,
    shipped: &str,
) -> Option<PathBuf> {
    if model_file.is_empty() {
        resource_dir.map(|dir| dir.join(shipped))
    } else {
        Some(PathBuf::from(model_file))
    }
}

/// The file a calibrated copy of Driver.fmu ships in its resources (`fmu-tools calibrate`): its `start_values`
/// are the copy's defaults (the FMI layer applies them) and its `prediction_model` the model the MPC predicts
/// with when `model_file` is empty (in place of [`SHIPPED_MODEL_FILE`]).
pub const CALIBRATION_FILE: &str = "calibration.json";

/// The `prediction_model` of the [`CALIBRATION_FILE`] in `resource_dir`, validated; `None` when there is no
/// such file or it holds no model. The error names the file and the field.
pub fn calibration_model(
    resource_dir: Option<&Path>,
) -> Result<Option<IdentifiedModel>, ModelFileError> {
    #[derive(Deserialize)]
    struct ModelPart {
        prediction_model: Option<IdentifiedModel>,
    }
    let Some(path) = resource_dir.map(|dir| dir.join(CALIBRATION_FILE)) else {
        return Ok(None);
    };
    if !path.is_file() {
        return Ok(None);
    }
    let text = read_bounded(&path)?;
    let part: ModelPart = serde_json::from_str(&text).map_err(|e| {
        error(
            "prediction_model",
            format!("resources/{CALIBRATION_FILE}: {}", json_error(&text, &e)),
        )
    })?;
    match part.prediction_model {
        Some(model) => {
            model.validate().map_err(|e| {
                error(
                    "prediction_model",
                    format!("resources/{CALIBRATION_FILE}: {e}"),
                )
            })?;
            Ok(Some(model))
        }
        None => Ok(None),
    }
}

/// The text of `path`, at most [`MAX_FILE_BYTES`].
fn read_bounded(path: &Path) -> Result<String, ModelFileError> {
    use std::io::Read;
    let cannot_read =
        |e: std::io::Error| error("file", format!("cannot read {}: {e}", path.display()));
    let file = std::fs::File::open(path).map_err(cannot_read)?;
    let mut text = String::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(cannot_read)?;
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(error(
            "file",
            format!(
                "{} is larger than the {MAX_FILE_BYTES} bytes a model file may have",
                path.display()
            ),
        ));
    }
    Ok(text)
}

/// How the gear enters the linear model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GearScaling {
    /// Thesis eq. 3.2: `y = C V(n) x` with `V(n)` the identification gear's ratio over the current gear's; the
    /// state is kept through a shift, so the speed jumps by the ratio step when the new gear engages.
    Output,
    /// Eq. 3.2 with the state rescaled by `V(old) / V(new)` when a gear engages, so the speed is continuous
    /// through a shift (the normalised speed drops with the engine speed, as it does on the truck).
    OutputContinuous,
    /// The state is the vehicle's own (`V = 1`) and the gas column is scaled by `ratio(n) /
    /// identification_gear_ratio`: the traction force per pedal percent grows with the gear's ratio, brake
    /// and road load do not depend on the gear.
    GasInput,
}

/// The linear part: matrices and offsets, rows first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinearModel {
    /// `A`, n x n.
    pub a: Vec<Vec<f64>>,
    /// `B`, n x 2: columns gas, brake (per %).
    pub b: Vec<Vec<f64>>,
    /// n, or empty for none: the state update gains `speed_squared x y(k)^2` (the air drag as a load input,
    /// per (m/s)^2 of the speed output).
    pub speed_squared: Vec<f64>,
    /// `C`, 1 x n: the (normalised) speed [m/s] from the state.
    pub c: Vec<Vec<f64>>,
    /// `e`, n: constant added to the state update (operating point, constant road load).
    pub state_offset: Vec<f64>,
    /// `d` [m/s]: constant added to `C x` (the mean speed of a mean-removed model, else 0).
    pub output_offset: f64,
    /// Added to the gas pedal [%] before the gear scaling and the clutch cut: the engine's drag (motoring
    /// torque) as a negative pedal, so it pulls through the gear and stops with the traction. 0 for none.
    pub gas_offset_pct: f64,
    /// The state at rest with the pedals released, n: the model starts from it.
    pub initial_state: Vec<f64>,
    /// `v`, n, with `C v = 1`: the state moves along it to hold the speed at 0 (empty: the output alone is
    /// clamped and the state left as it is).
    pub floor_direction: Vec<f64>,
}

impl LinearModel {
    /// A direction `v` with `C v = 1`, n long: the state moves along it to set the speed (to hold it at the
    /// floor, or to start at a given speed). `floor_direction` when the file has one, else `C / |C|²` (zeros
    /// for a `C` of zeros).
    pub fn unit_output(&self) -> Vec<f64> {
        if !self.floor_direction.is_empty() {
            return self.floor_direction.clone();
        }
        let c = &self.c[0];
        let c_norm2: f64 = c.iter().map(|v| v * v).sum();
        if c_norm2 > 0.0 {
            c.iter().map(|v| v / c_norm2).collect()
        } else {
            vec![0.0; c.len()]
        }
    }
}

/// The driveline the model's gear logic uses (thesis eq. 3.4 and Algorithms 1 and 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Driveline {
    /// Reduction ratio of each gear, 1st first (gearbox input over output speed), strictly decreasing.
    pub gear_ratios: Vec<f64>,
    /// The gear the model was identified in (its ratio is `identification_gear_ratio`).
    pub identification_gear: u8,
    /// Ratio of the identification gear; `V(n) = identification_gear_ratio / gear_ratios[n - 1]`.
    pub identification_gear_ratio: f64,
    /// Final drive (axle) ratio.
    pub final_drive: f64,
    /// Dynamic tyre radius \[m\].
    pub tyre_radius_m: f64,
    /// Engine idle speed \[rpm\]: the engine speed output never falls below it.
    pub idle_speed_rpm: f64,
    /// Start gear and lowest gear the selector uses.
    pub lowest_gear: u8,
    /// Algorithm 1's "rpm max limit" \[rpm\].
    pub upshift_engine_speed_rpm: f64,
    /// Algorithm 1's "rpm min limit" \[rpm\].
    pub downshift_engine_speed_rpm: f64,
    /// Algorithm 2: how long the clutch stays open in a shift \[s\].
    pub clutch_time_s: f64,
    /// Algorithm 2: no new shift this long after the clutch closes \[s\].
    pub shift_lockout_s: f64,
}

impl Driveline {
    /// `V(n)`: the identification gear's ratio over gear `gear`'s (1 in the identification gear).
    ///
    /// # Panics
    /// If `gear` is 0 or above the number of gears (validated models never ask for one).
    pub fn output_scale(&self, gear: u8) -> f64 {
        self.identification_gear_ratio / self.gear_ratios[usize::from(gear) - 1]
    }
}

/// A parameter value as recorded in the provenance: a number or a text (an enumeration item).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RecordedValue {
    /// A number.
    Number(f64),
    /// A text.
    Text(String),
}

/// One fit figure measured at identification.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordedFit {
    /// The data set.
    pub data_set: String,
    /// `100 (1 - |y - y_model| / |y - mean(y)|)` \[%\].
    pub fit_percent: f64,
}

/// Where the model came from, date-free so that the same command writes the same bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// The command that wrote the file.
    pub command: String,
    /// The reference truck's parameters the data came from (FMU parameter name to value).
    pub truck_parameters: BTreeMap<String, RecordedValue>,
    /// The model structure and data, in words.
    pub method: String,
    /// Fits measured when the file was written.
    pub fits: Vec<RecordedFit>,
}

/// The identified simplified vehicle model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiedModel {
    /// File format version, [`FORMAT_VERSION`].
    pub format_version: u32,
    /// One line on what the model is.
    pub description: String,
    /// Sample time of the discrete model \[s\].
    pub sample_time_s: f64,
    /// How the gear enters.
    pub gear_scaling: GearScaling,
    /// The brake pedal [%] that decelerates like a road grade of 1 (rise over run): the grade enters the model
    /// as this much brake per unit of grade (negative downhill). `100 g / max brake deceleration` when the
    /// brake column is a deceleration; 0 ignores the grade.
    pub grade_as_brake_pct: f64,
    /// Matrices and offsets.
    pub linear: LinearModel,
    /// Gears and shifting.
    pub driveline: Driveline,
    /// Where it came from.
    pub provenance: Provenance,
}

/// A model file that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ModelFileError {
    /// The field at fault, as a path (`linear.a[3]`); `file` for the file as a whole.
    pub field: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ModelFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.field, self.message)
    }
}

impl std::error::Error for ModelFileError {}

fn error(field: impl Into<String>, message: impl Into<String>) -> ModelFileError {
    ModelFileError {
        field: field.into(),
        message: message.into(),
    }
}

/// Refuses a value that is not finite.
fn finite(field: &str, value: f64) -> Result<(), ModelFileError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(error(field, format!("{value} is not a finite number")))
    }
}

/// Refuses a value that is not finite and > 0.
fn positive(field: &str, value: f64) -> Result<(), ModelFileError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(error(field, format!("{value} must be > 0")))
    }
}

fn vector(field: &str, values: &[f64], length: usize) -> Result<(), ModelFileError> {
    if values.len() != length {
        return Err(error(
            field,
            format!("has {} entries, expected {length}", values.len()),
        ));
    }
    for (i, &value) in values.iter().enumerate() {
        finite(&format!("{field}[{i}]"), value)?;
    }
    Ok(())
}

fn matrix(
    field: &str,
    rows: &[Vec<f64>],
    row_count: usize,
    column_count: usize,
    columns: &str,
) -> Result<(), ModelFileError> {
    if rows.len() != row_count {
        return Err(error(
            field,
            format!("has {} rows, expected {row_count}", rows.len()),
        ));
    }
    for (i, row) in rows.iter().enumerate() {
        let row_field = format!("{field}[{i}]");
        if row.len() != column_count {
            return Err(error(
                &row_field,
                format!(
                    "has {} columns, expected {column_count} ({columns})",
                    row.len()
                ),
            ));
        }
        for (j, &value) in row.iter().enumerate() {
            finite(&format!("{row_field}[{j}]"), value)?;
        }
    }
    Ok(())
}

impl IdentifiedModel {
    /// Number of states.
    pub fn state_count(&self) -> usize {
        self.linear.a.len()
    }

    /// Reads and validates a model file (at most [`MAX_FILE_BYTES`]); the error names the file and the field.
    pub fn load(path: &Path) -> Result<Self, ModelFileError> {
        Self::from_json(&read_bounded(path)?)
    }

    /// Parses and validates a model from its JSON text.
    pub fn from_json(text: &str) -> Result<Self, ModelFileError> {
        let model: Self = serde_json::from_str(text).map_err(|e| json_error(text, &e))?;
        model.validate()?;
        Ok(model)
    }

    /// The JSON text of the model: pretty-printed, fields in declaration order, numbers in the shortest form
    /// that reads back to the same `f64`, so equal models give equal bytes.
    pub fn to_json(&self) -> Result<String, ModelFileError> {
        let mut text = serde_json::to_string_pretty(self)
            .map_err(|e| error("file", format!("cannot write the model as JSON: {e}")))?;
        text.push('\n');
        Ok(text)
    }

    /// Checks the format version, every dimension and that every number is finite, the gear ratios, gears and
    /// shift speeds; the first problem is returned with the field's path.
    pub fn validate(&self) -> Result<(), ModelFileError> {
        if self.format_version != FORMAT_VERSION {
            return Err(error(
                "format_version",
                format!(
                    "{} is not a format this program reads (it reads {FORMAT_VERSION})",
                    self.format_version
                ),
            ));
        }
        let (min_sample_s, max_sample_s) = SAMPLE_TIME_RANGE_S;
        finite("sample_time_s", self.sample_time_s)?;
        if !(min_sample_s..=max_sample_s).contains(&self.sample_time_s) {
            return Err(error(
                "sample_time_s",
                format!(
                    "{} s is outside the sample times a model file may have, {min_sample_s} to {max_sample_s} s",
                    self.sample_time_s
                ),
            ));
        }
        finite("grade_as_brake_pct", self.grade_as_brake_pct)?;

        let linear = &self.linear;
        let n = linear.a.len();
        if n == 0 {
            return Err(error("linear.a", "the model needs at least one state"));
        }
        if n > MAX_STATES {
            return Err(error(
                "linear.a",
                format!("has {n} states; a model file may have at most {MAX_STATES}"),
            ));
        }
        matrix("linear.a", &linear.a, n, n, "one per state")?;
        matrix("linear.b", &linear.b, n, INPUT_COUNT, "gas, brake")?;
        matrix("linear.c", &linear.c, 1, n, "one per state")?;
        if !linear.speed_squared.is_empty() {
            vector("linear.speed_squared", &linear.speed_squared, n)?;
        }
        vector("linear.state_offset", &linear.state_offset, n)?;
        finite("linear.output_offset", linear.output_offset)?;
        finite("linear.gas_offset_pct", linear.gas_offset_pct)?;
        vector("linear.initial_state", &linear.initial_state, n)?;
        if !linear.floor_direction.is_empty() {
            vector("linear.floor_direction", &linear.floor_direction, n)?;
            let c_v: f64 = linear.c[0]
                .iter()
                .zip(&linear.floor_direction)
                .map(|(c, v)| c * v)
                .sum();
            if (c_v - 1.0).abs() > 1e-6 {
                return Err(error(
                    "linear.floor_direction",
                    format!("C v must be 1 (it moves the speed one for one), it is {c_v}"),
                ));
            }
        }

        let driveline = &self.driveline;
        let gears = driveline.gear_ratios.len();
        if gears == 0 || gears > usize::from(u8::MAX) {
            return Err(error(
                "driveline.gear_ratios",
                format!("has {gears} gears, expected 1 to 255"),
            ));
        }
        for (i, &ratio) in driveline.gear_ratios.iter().enumerate() {
            positive(&format!("driveline.gear_ratios[{i}]"), ratio)?;
            if i > 0 && ratio >= driveline.gear_ratios[i - 1] {
                return Err(error(
                    format!("driveline.gear_ratios[{i}]"),
                    format!(
                        "{ratio} must be below the ratio of the gear before ({}): 1st gear first",
                        driveline.gear_ratios[i - 1]
                    ),
                ));
            }
        }
        let gear_in_range = |field: &str, gear: u8| {
            if gear == 0 || usize::from(gear) > gears {
                Err(error(
                    field,
                    format!("gear {gear} is not one of 1..={gears}"),
                ))
            } else {
                Ok(())
            }
        };
        gear_in_range(
            "driveline.identification_gear",
            driveline.identification_gear,
        )?;
        gear_in_range("driveline.lowest_gear", driveline.lowest_gear)?;
        positive(
            "driveline.identification_gear_ratio",
            driveline.identification_gear_ratio,
        )?;
        positive("driveline.final_drive", driveline.final_drive)?;
        positive("driveline.tyre_radius_m", driveline.tyre_radius_m)?;
        positive("driveline.idle_speed_rpm", driveline.idle_speed_rpm)?;
        positive(
            "driveline.downshift_engine_speed_rpm",
            driveline.downshift_engine_speed_rpm,
        )?;
        positive(
            "driveline.upshift_engine_speed_rpm",
            driveline.upshift_engine_speed_rpm,
        )?;
        if driveline.upshift_engine_speed_rpm <= driveline.downshift_engine_speed_rpm {
            return Err(error(
                "driveline.upshift_engine_speed_rpm",
                format!(
                    "{} rpm must be above downshift_engine_speed_rpm ({} rpm)",
                    driveline.upshift_engine_speed_rpm, driveline.downshift_engine_speed_rpm
                ),
            ));
        }
        positive("driveline.clutch_time_s", driveline.clutch_time_s)?;
        if driveline.clutch_time_s > MAX_CLUTCH_TIME_S {
            return Err(error(
                "driveline.clutch_time_s",
                format!(
                    "{} s is more than the {MAX_CLUTCH_TIME_S} s a shift's clutch may stay open",
                    driveline.clutch_time_s
                ),
            ));
        }
        finite("driveline.shift_lockout_s", driveline.shift_lockout_s)?;
        if !(0.0..=MAX_SHIFT_LOCKOUT_S).contains(&driveline.shift_lockout_s) {
            return Err(error(
                "driveline.shift_lockout_s",
                format!(
                    "{} s is outside 0 to {MAX_SHIFT_LOCKOUT_S} s",
                    driveline.shift_lockout_s
                ),
            ));
        }
        Ok(())
    }
}

/// A small valid model (one state, speed = state, three gears) for tests and examples of the crates that read
/// model files; identified from nothing.
pub fn tiny_model() -> IdentifiedModel {
    IdentifiedModel {
        format_version: FORMAT_VERSION,
        description: "tiny".into(),
        sample_time_s: 0.1,
        gear_scaling: GearScaling::Output,
        grade_as_brake_pct: 196.2,
        linear: LinearModel {
            a: vec![vec![0.9]],
            b: vec![vec![0.01, -0.02]],
            speed_squared: Vec::new(),
            c: vec![vec![1.0]],
            state_offset: vec![0.0],
            output_offset: 0.0,
            gas_offset_pct: 0.0,
            initial_state: vec![0.0],
            floor_direction: vec![1.0],
        },
        driveline: Driveline {
            gear_ratios: vec![11.27, 9.14, 7.17],
            identification_gear: 2,
            identification_gear_ratio: 9.14,
            final_drive: 2.64,
            tyre_radius_m: 0.492,
            idle_speed_rpm: 600.0,
            lowest_gear: 2,
            upshift_engine_speed_rpm: 1600.0,
            downshift_engine_speed_rpm: 900.0,
            clutch_time_s: 0.5,
            shift_lockout_s: 1.5,
        },
        provenance: Provenance {
            command: "test".into(),
            truck_parameters: BTreeMap::from([
                ("engine".to_string(), RecordedValue::Text("dc09".into())),
                ("mass".to_string(), RecordedValue::Number(40_000.0)),
            ]),
            method: "hand-written".into(),
            fits: vec![RecordedFit {
                data_set: "none".into(),
                fit_percent: 12.5,
            }],
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_output_moves_the_speed_one_for_one() {
        let mut linear = tiny_model().linear;
        linear.c = vec![vec![0.5, 2.0]];
        linear.floor_direction = Vec::new();
        let v = linear.unit_output();
        let c_v: f64 = linear.c[0].iter().zip(&v).map(|(c, v)| c * v).sum();
        assert!((c_v - 1.0).abs() < 1e-12, "C v = {c_v}");
        // A file's own direction is taken as it is.
        linear.floor_direction = vec![2.0, 0.0];
        assert_eq!(linear.unit_output(), [2.0, 0.0]);
        // A C of zeros moves nothing.
        linear.c = vec![vec![0.0, 0.0]];
        linear.floor_direction = Vec::new();
        assert_eq!(linear.unit_output(), [0.0, 0.0]);
    }

    #[test]
    fn model_file_path_takes_model_file_else_the_shipped_file_in_the_resources() {
        let resources = Path::new("/fmu/resources");
        assert_eq!(
            model_file_path("", Some(resources)),
            Some(resources.join(SHIPPED_MODEL_FILE))
        );
        assert_eq!(
            model_file_path("my.json", Some(resources)),
            Some(PathBuf::from("my.json"))
        );
        assert_eq!(
            model_file_path("my.json", None),
            Some(PathBuf::from("my.json"))
        );
        assert_eq!(model_file_path("", None), None);
    }

    #[test]
    fn a_model_survives_the_json_round_trip_unchanged() {
        let model = tiny_model();
        let text = model.to_json().unwrap();
        let back = IdentifiedModel::from_json(&text).unwrap();
        assert_eq!(back, model);
        assert_eq!(back.to_json().unwrap(), text, "same model, same bytes");
    }

    fn refusal(edit: impl FnOnce(&mut serde_json::Value)) -> ModelFileError {
        let mut value = serde_json::to_value(tiny_model()).unwrap();
        edit(&mut value);
        IdentifiedModel::from_json(&value.to_string()).unwrap_err()
    }

    #[test]
    fn a_wrong_matrix_dimension_is_refused_naming_the_row() {
        let e = refusal(|v| v["linear"]["b"][0] = serde_json::json!([1.0]));
        assert_eq!(e.field, "linear.b[0]", "{e}");
        assert!(e.message.contains("expected 2"), "{e}");
        let e = refusal(|v| v["linear"]["initial_state"] = serde_json::json!([]));
        assert_eq!(e.field, "linear.initial_state", "{e}");
    }

    #[test]
    fn a_missing_field_is_refused_naming_it() {
        let e = refusal(|v| {
            v["driveline"]
                .as_object_mut()
                .unwrap()
                .remove("final_drive");
        });
        assert_eq!(e.field, "driveline.final_drive", "{e}");
    }

    #[test]
    fn a_value_of_the_wrong_type_is_refused_naming_its_key() {
        let mut text = tiny_model().to_json().unwrap();
        text = text.replace("\"sample_time_s\": 0.1", "\"sample_time_s\": \"fast\"");
        let e = IdentifiedModel::from_json(&text).unwrap_err();
        assert_eq!(e.field, "sample_time_s", "{e}");
    }

    #[test]
    fn a_number_that_is_not_finite_is_refused() {
        // JSON has no NaN; serde writes it as null, which must not read back as a number.
        let e = refusal(|v| v["linear"]["a"][0][0] = serde_json::Value::Null);
        assert_eq!(e.field, "linear.a[0][0]", "{e}");
        let mut model = tiny_model();
        model.linear.state_offset[0] = f64::INFINITY;
        assert_eq!(
            model.validate().unwrap_err().field,
            "linear.state_offset[0]"
        );
    }

    #[test]
    fn gear_ratios_must_decrease_and_gears_exist() {
        let e = refusal(|v| v["driveline"]["gear_ratios"][2] = serde_json::json!(9.5));
        assert_eq!(e.field, "driveline.gear_ratios[2]", "{e}");
        let e = refusal(|v| v["driveline"]["lowest_gear"] = serde_json::json!(4));
        assert_eq!(e.field, "driveline.lowest_gear", "{e}");
    }

    #[test]
    fn a_floor_direction_must_move_the_speed_one_for_one() {
        let e = refusal(|v| v["linear"]["floor_direction"] = serde_json::json!([2.0]));
        assert_eq!(e.field, "linear.floor_direction", "{e}");
    }

    #[test]
    fn sample_times_outside_the_bounds_are_refused_naming_the_field() {
        for sample_time_s in [1e-9, 1e-4, 11.0, 1e6, 0.0, -0.1] {
            let e = refusal(|v| v["sample_time_s"] = serde_json::json!(sample_time_s));
            assert_eq!(e.field, "sample_time_s", "{sample_time_s}: {e}");
            assert!(e.message.contains("0.001 to 10 s"), "{e}");
        }
        for sample_time_s in [1e-3, 10.0] {
            let mut model = tiny_model();
            model.sample_time_s = sample_time_s;
            model.validate().unwrap();
        }
    }

    #[test]
    fn more_states_than_the_bound_are_refused_before_the_matrices_are_read() {
        let n = MAX_STATES + 1;
        let mut model = tiny_model();
        // Rows of the wrong length: the state count is refused first, so nothing n x n is walked.
        model.linear.a = vec![Vec::new(); n];
        let e = model.validate().unwrap_err();
        assert_eq!(e.field, "linear.a", "{e}");
        assert!(e.message.contains("at most 64"), "{e}");
    }

    #[test]
    fn clutch_and_lockout_times_beyond_their_bounds_are_refused() {
        let e = refusal(|v| v["driveline"]["clutch_time_s"] = serde_json::json!(1e9));
        assert_eq!(e.field, "driveline.clutch_time_s", "{e}");
        let e = refusal(|v| v["driveline"]["shift_lockout_s"] = serde_json::json!(1e9));
        assert_eq!(e.field, "driveline.shift_lockout_s", "{e}");
    }

    #[test]
    fn a_model_file_larger_than_the_bound_is_refused_unread() {
        let folder = std::env::temp_dir().join(format!("identified-{}", std::process::id()));
        std::fs::create_dir_all(&folder).unwrap();
        let path = folder.join("huge.json");
        let mut text = tiny_model().to_json().unwrap();
        text.push_str(&" ".repeat(MAX_FILE_BYTES as usize));
        std::fs::write(&path, &text).unwrap();
        let e = IdentifiedModel::load(&path).unwrap_err();
        std::fs::remove_dir_all(&folder).unwrap();
        assert_eq!(e.field, "file", "{e}");
        assert!(e.message.contains("larger than"), "{e}");
    }

    #[test]
    fn another_format_version_is_refused() {
        let e = refusal(|v| v["format_version"] = serde_json::json!(99));
        assert_eq!(e.field, "format_version");
    }

    #[test]
    fn text_that_is_not_json_is_refused_as_a_file_error() {
        let e = IdentifiedModel::from_json("{ not json").unwrap_err();
        assert_eq!(e.field, "file", "{e}");
    }

    #[test]
    fn output_scale_is_one_in_the_identification_gear() {
        let driveline = tiny_model().driveline;
        assert_eq!(driveline.output_scale(2), 1.0);
        assert!((driveline.output_scale(3) - 9.14 / 7.17).abs() < 1e-15);
    }
}
