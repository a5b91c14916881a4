//! What an FMU crate implements: its static description, its variable table and a few lifecycle hooks.
//! Everything FMI (pointers, states, statuses, time keeping) stays in this layer.

use std::path::PathBuf;

use crate::logger::Logger;
use crate::variables::{EnumType, Variable};

/// The experiment a master should run when it has no other plan (`<DefaultExperiment>`).
#[derive(Debug, Clone, Copy)]
pub struct DefaultExperiment {
    /// Start time [s].
    pub start_time_s: f64,
    /// Stop time [s].
    pub stop_time_s: f64,
    /// Suggested communication step [s].
    pub step_size_s: f64,
}

/// Static facts about an FMU, rendered into its `modelDescription.xml`.
#[derive(Debug)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the name of the shared library inside the `.fmu`.
    pub model_identifier: &'static str,
    /// One-paragraph description of the model.
    pub description: &'static str,
    /// `author`.
    pub author: &'static str,
    /// `version` of the model.
    pub version: &'static str,
    /// `license`.
    pub license: &'static str,
    /// `<DefaultExperiment>`.
    pub default_experiment: DefaultExperiment,
    /// Enumeration types the table refers to, rendered under `<TypeDefinitions>`.
    pub enum_types: &'static [&'static EnumType],
}

/// When the layer runs the model's fixed steps inside a communication interval `[t, t + h]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepTiming {
    /// Physical models: a step `[k dt, (k + 1) dt]` runs once it ends at or before `t + h`, so the outputs
    /// are never ahead of the communication point (they are the state at the last whole step).
    CompleteSteps,
    /// Sampled controllers: the sample at instant `k dt` runs once `t + h` is past it, reading the inputs the
    /// master set at `t`, and its outputs hold until the next sample.
    SampleInstants,
}

/// What the layer knows at `fmi2Instantiate` that a model may need.
#[derive(Debug, Clone)]
pub struct InstanceContext {
    /// The instance name the master chose.
    pub instance_name: String,
    /// The FMU's extracted `resources/` folder, if the master gave a `file:` URI.
    pub resource_dir: Option<PathBuf>,
}

/// Why a model step did not complete.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The model cannot go on but nothing is broken: `fmi2DoStep` returns `fmi2Discard` and the
    /// `fmi2Terminated` status becomes true (the model ended the simulation itself).
    Discard(String),
    /// The model failed: `fmi2DoStep` returns `fmi2Error` and the instance enters the error state.
    Error(String),
}

/// The log handle a model gets during its hooks. Messages are built only when their category is on, so
/// a model can log from its step without allocating while logging is off.
pub struct Log<'a> {
    pub(crate) logger: &'a Logger,
}

impl Log<'_> {
    /// Logs an event (category `logEvents`), such as a gear shift.
    pub fn event(&self, message: impl FnOnce() -> String) {
        self.logger.event_with(message);
    }

    /// Logs a warning (category `logStatusWarning`).
    pub fn warning(&self, message: impl FnOnce() -> String) {
        self.logger.warning_with(message);
    }
}

/// An FMU's model, as the shared layer sees it. Implemented once per FMU crate, next to its variable table.
pub trait SlaveModel: Sized + 'static {
    /// Static description of the FMU.
    const INFO: ModelInfo;
    /// How fixed steps map onto communication intervals.
    const TIMING: StepTiming;

    /// The variable table: the single source of truth for the interface.
    fn variables() -> &'static [Variable<Self>];

    /// A fresh model with every parameter and input at its start value (`fmi2Instantiate`, `fmi2Reset`).
    fn instantiate(context: &InstanceContext) -> Result<Self, String>;

    /// Validates the parameters and builds the runtime model (`fmi2ExitInitializationMode`). An error
    /// should name the offending variable; the instance then stays in initialization mode so the master can
    /// correct the parameter and retry (or end the instance, `fmi2Terminate` included).
    fn exit_initialization(&mut self, log: &Log<'_>) -> Result<(), String>;

    /// The model's fixed step [s], valid after `exit_initialization`.
    fn step_size_s(&self) -> f64;

    /// Advances the model by one fixed step, using the inputs as currently set.
    fn step(&mut self, log: &Log<'_>) -> Result<(), StepError>;

    /// A file in the FMU's `resources/` whose `start_values` replace the table's start values when a copy of
    /// the FMU ships it (a calibrated copy): applied after [`Self::instantiate`] and at every reset, and the
    /// copy's GUID is derived from it (see the `resource_starts` module). `None`: the FMU has no such copies.
    const START_VALUES_RESOURCE: Option<&'static str> = None;

    /// Whether [`Self::save_state`] and [`Self::load_state`] are implemented: the FMU then declares
    /// `canGetAndSetFMUstate` and `canSerializeFMUstate`.
    const SUPPORTS_FMU_STATE: bool = false;

    /// Appends the model's complete state (parameters, inputs, dynamic state) to `out`, for
    /// `fmi2GetFMUstate` and `fmi2SerializeFMUstate`. The layer wraps it with its own part, the GUID and a
    /// checksum.
    fn save_state(&self, _out: &mut Vec<u8>) -> Result<(), String> {
        Err("this model does not save its state".to_string())
    }

    /// Restores a state written by [`Self::save_state`] (of this build: the layer has checked the GUID and
    /// the checksum) into a model fresh from [`Self::instantiate`]. The bytes may still be wrong (a master's
    /// corrupted copy with a recomputed checksum): the model refuses a state it cannot be in (numbers that are
    /// not finite, gears it does not have, buffers of other lengths, ...), naming what is wrong, and the layer
    /// then checks every variable against the table. Should leave the model unchanged when it returns an error.
    fn load_state(&mut self, _bytes: &[u8]) -> Result<(), String> {
        Err("this model does not load a state".to_string())
    }
}
