//! `Driver.fmu`: the human-like driver of `driver-model` as an FMI 2.0 co-simulation slave.
//!
//! This crate is only the variable table and a few lines of glue; every FMI function lives in `fmi-slave`.
//! The driver runs at its own sample time (parameter `sample_time`), whatever the master's communication
//! step: the layer runs one sample at each sample instant the communication interval reaches, and the
//! pedals hold between samples. Variable names are the public interface: keep them stable.

use std::path::{Path, PathBuf};

use driver_model::{
    Driver, DriverInputs, DriverSettings, DriverState, IdentifiedModel, SettingsError,
    SettingsHost, SettingsProblem, PREVIEW_POINTS,
};
use fmi_slave::{
    DefaultExperiment, InstanceContext, Log, ModelInfo, SlaveModel, StepError, StepTiming, Variable,
};

mod variables;

pub use variables::{ACTIVE_PEDAL_TYPE, CONTROLLER_TYPE};
pub(crate) use vehicle_ident::SHIPPED_MODEL_FILE;
use vehicle_ident::{calibration_model, model_file_path, CALIBRATION_FILE};

/// What the fuzz targets and the corpus replays need to run the driver outside a packaged FMU: the MPC's model
/// file where the source tree keeps it, and the value reference of `controller`.
pub mod source_tree {
    use std::ffi::CStr;

    /// `fmuResourceLocation` of `fmu-vehicle/resources/`, which holds the model file the packager copies into
    /// Driver.fmu's `resources/`.
    pub const RESOURCE_LOCATION: &CStr = match CStr::from_bytes_with_nul(
        concat!(
            "file://",
            env!("CARGO_MANIFEST_DIR"),
            "/../fmu-vehicle/resources\0"
        )
        .as_bytes(),
    ) {
        Ok(location) => location,
        Err(_) => panic!("the resource location has a NUL inside"),
    };

    use driver_model::ControllerKind;

    /// Value reference of the `controller` parameter.
    pub const CONTROLLER: u32 = 100;

    /// How the driver's fuzz targets read their input: the first byte picks the controller (byte modulo the
    /// number of controllers, in the order of `ControllerKind::ALL`), to set on each instance; the rest is the
    /// fuzz input proper.
    pub fn controller_from_first_byte(data: &[u8]) -> ([(u32, i32); 1], &[u8]) {
        let kinds = ControllerKind::ALL;
        let (kind, rest) = match data.split_first() {
            Some((first, rest)) => (kinds[usize::from(*first) % kinds.len()], rest),
            None => (kinds[0], data),
        };
        ([(CONTROLLER, kind.value())], rest)
    }
}

/// The driver FMU's model: the settings as the master set them, the current inputs, and the driver built
/// from the settings at the end of initialization.
pub struct DriverFmu {
    settings: DriverSettings,
    /// `model_file`: the MPC's prediction model; empty = the shipped one.
    model_file: String,
    resource_dir: Option<PathBuf>,
    /// The prediction model of a calibrated copy (`resources/calibration.json`), used when `model_file` is
    /// empty.
    calibrated_model: Option<IdentifiedModel>,
    inputs: DriverInputs,
    driver: Driver,
    /// The MPC's prediction model the driver was built with (kept for the FMU state: the file may change).
    prediction_model: Option<IdentifiedModel>,
    /// Whether this run's controller warning (the MPC's first fallback) has been logged.
    warned: bool,
}

/// The FMU state's model part: the parameters as set, and the driver with what it was built from.
#[derive(serde::Serialize, serde::Deserialize)]
struct DriverFmuState {
    settings: DriverSettings,
    model_file: String,
    inputs: DriverInputs,
    /// The settings the driver was built with: `settings` once initialized, the defaults before.
    built_with: DriverSettings,
    /// The prediction model as its JSON file (the MPC's), so a restored MPC predicts with the same numbers.
    prediction_model_json: Option<String>,
    /// The driver's state, its last outputs included (the FMU's outputs are those).
    driver: DriverState,
    warned: bool,
}

impl DriverFmu {
    /// The driver being simulated.
    pub fn driver(&self) -> &Driver {
        &self.driver
    }
}

impl SettingsHost for DriverFmu {
    fn settings(&self) -> &DriverSettings {
        &self.settings
    }

    fn settings_mut(&mut self) -> &mut DriverSettings {
        &mut self.settings
    }
}

impl DriverFmu {
    /// `fmi2ExitInitializationMode`: validates the settings, reads the MPC's model file and builds the driver.
    fn initialize(&mut self) -> Result<(), String> {
        // Every problem at once: each setting out of range, each conflict, and the model file's (read for the
        // MPC only), so that one correction fixes them all.
        let mut problems = self
            .settings
            .validate()
            .err()
            .map(|e| e.problems)
            .unwrap_or_default();
        let prediction_model = if self.settings.controller.needs_prediction_model() {
            let model = match (&self.calibrated_model, self.model_file.is_empty()) {
                (Some(calibrated), true) => Ok(calibrated.clone()),
                _ => self.model_path().and_then(|path| load_model(&path)),
            };
            match model {
                Ok(model) => Some(model),
                Err(problem) => {
                    problems.push(problem);
                    None
                }
            }
        } else {
            None
        };
        if !problems.is_empty() {
            return Err(SettingsError { problems }.to_string());
        }
        self.driver = build_driver(self.settings.clone(), prediction_model.as_ref())
            .map_err(|e| e.to_string())?;
        self.prediction_model = prediction_model;
        self.warned = false;
        Ok(())
    }

    /// Where the MPC's model file is: `model_file`, else the shipped one in the resources folder.
    fn model_path(&self) -> Result<PathBuf, SettingsProblem> {
        model_file_path(&self.model_file, self.resource_dir.as_deref()).ok_or_else(|| SettingsProblem {
            parameter: "model_file",
            message: format!(
                "controller = {} needs a prediction model, model_file is empty and the master gave no \
                 resources folder (fmuResourceLocation) to find the shipped {SHIPPED_MODEL_FILE} in",
                self.settings.controller.name()
            ),
        })
    }
}

/// The driver for `settings`, with `model` as the MPC's prediction model when given.
fn build_driver(
    settings: DriverSettings,
    model: Option<&IdentifiedModel>,
) -> Result<Driver, SettingsError> {
    match model {
        Some(model) => Driver::with_prediction_model(settings, model),
        None => Driver::new(settings),
    }
}

/// Reads the MPC's prediction model; the problem names `model_file`, the path and what is wrong.
fn load_model(path: &Path) -> Result<IdentifiedModel, SettingsProblem> {
    IdentifiedModel::load(path).map_err(|e| SettingsProblem {
        parameter: "model_file",
        message: format!("the MPC's model file {}: {e}", path.display()),
    })
}

/// The inputs as the master set them, named as the FMU names them.
fn describe_inputs(inputs: &DriverInputs) -> String {
    let ahead: Vec<String> = inputs
        .desired_speed_ahead_mps
        .iter()
        .enumerate()
        .map(|(k, v)| format!("desired_speed_ahead_{} = {v}", k + 1))
        .collect();
    format!(
        "desired_speed = {}, {}, speed = {}, gear = {}, engine_speed = {}",
        inputs.desired_speed_mps,
        ahead.join(", "),
        inputs.speed_mps,
        inputs.gear,
        inputs.engine_speed_rpm
    )
}

impl SlaveModel for DriverFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Driver",
        model_identifier: "Driver",
        description: "Human-like longitudinal driver: presses the accelerator and brake pedals to follow a desired \
            speed as a human would",
        author: "fmu-driver-truck project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment { start_time_s: 0.0, stop_time_s: 600.0, step_size_s: 0.02 },
        enum_types: &[&CONTROLLER_TYPE, &ACTIVE_PEDAL_TYPE],
    };
    const TIMING: StepTiming = StepTiming::SampleInstants;
    const START_VALUES_RESOURCE: Option<&'static str> = Some(CALIBRATION_FILE);

    fn variables() -> &'static [Variable<Self>] {
        variables::variables()
    }

    fn instantiate(context: &InstanceContext) -> Result<Self, String> {
        // (A calibrated copy's start values are the layer's to apply, after this.)
        let calibrated_model = calibration_model(context.resource_dir.as_deref())
            .map_err(|e| format!("the calibrated copy's prediction model: {e}"))?;
        let settings = DriverSettings::DEFAULT;
        let driver = Driver::new(settings.clone())
            .map_err(|e| format!("the default settings are invalid: {e}"))?;
        Ok(DriverFmu {
            settings,
            model_file: String::new(),
            resource_dir: context.resource_dir.clone(),
            calibrated_model,
            warned: false,
            inputs: DriverInputs {
                desired_speed_mps: 0.0,
                desired_speed_ahead_mps: [-1.0; PREVIEW_POINTS],
                speed_mps: 0.0,
                gear: 0,
                engine_speed_rpm: 0.0,
            },
            driver,
            prediction_model: None,
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        self.initialize()
    }

    fn step_size_s(&self) -> f64 {
        self.settings.common.sample_time_s
    }

    const SUPPORTS_FMU_STATE: bool = true;

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), String> {
        let prediction_model_json = match &self.prediction_model {
            Some(model) => Some(
                model
                    .to_json()
                    .map_err(|e| format!("cannot encode the prediction model: {e}"))?,
            ),
            None => None,
        };
        let state = DriverFmuState {
            settings: self.settings.clone(),
            model_file: self.model_file.clone(),
            inputs: self.inputs,
            built_with: self.driver.settings().clone(),
            prediction_model_json,
            driver: self.driver.snapshot(),
            warned: self.warned,
        };
        let bytes = postcard::to_allocvec(&state)
            .map_err(|e| format!("cannot encode the driver state: {e}"))?;
        out.extend_from_slice(&bytes);
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let state: DriverFmuState = postcard::from_bytes(bytes)
            .map_err(|e| format!("the driver state does not decode: {e}"))?;
        // The driver is rebuilt (Clarabel's solvers with it) from what it was built with, then takes the
        // state; everything is assigned only once all of it has been accepted.
        let prediction_model = match &state.prediction_model_json {
            Some(json) => Some(
                IdentifiedModel::from_json(json)
                    .map_err(|e| format!("the state's prediction model: {e}"))?,
            ),
            None => None,
        };
        let mut driver = build_driver(state.built_with.clone(), prediction_model.as_ref())
            .map_err(|e| format!("the state's driver: {e}"))?;
        driver.restore(&state.driver)?;
        self.settings = state.settings;
        self.model_file = state.model_file;
        self.inputs = state.inputs;
        self.driver = driver;
        self.prediction_model = prediction_model;
        self.warned = state.warned;
        Ok(())
    }

    fn step(&mut self, log: &Log<'_>) -> Result<(), StepError> {
        let before = self.driver.outputs().active_pedal;
        let outputs = self.driver.sample(&self.inputs);
        if outputs.active_pedal != before {
            let after = outputs.active_pedal;
            log.event(|| format!("foot: {before:?} -> {after:?}"));
        }
        if !self.warned {
            if let Some(message) = self.driver.warning() {
                self.warned = true;
                log.warning(|| message);
            }
        }
        let pedals = [outputs.accelerator_pedal_pct, outputs.brake_pedal_pct];
        if pedals
            .iter()
            .any(|p| !p.is_finite() || !(0.0..=100.0).contains(p))
        {
            return Err(StepError::Error(format!(
                "the driver computed accelerator_pedal = {} and brake_pedal = {} from the inputs {}",
                pedals[0],
                pedals[1],
                describe_inputs(&self.inputs)
            )));
        }
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(DriverFmu);

#[cfg(test)]
mod tests;
