//! The multi-rate co-simulation master: FMU instances ("participants"), each with its own communication
//! step, coupled output to input by name, fed by signals (drive cycle, grade, constants, steps) and recorded.
//!
//! # Time
//! Every step size, the record interval and the stop time are whole numbers of microseconds (others are
//! refused); time is an integer tick count on the base tick, the greatest common divisor of the steps and
//! the record interval (10 ms and 20 ms give 10 ms; 10, 20 and 12.5 ms give 2.5 ms). A participant is
//! *due* at tick `t` when `t` is a multiple of its step in ticks. The communication point of tick `t` is
//! `t × base_tick_us / 1e6` seconds, computed in one rounding (see [`ticks::tick_time_s`]).
//!
//! # Step order
//! Initialization, participant by participant in scenario order: fmi2Instantiate, fmi2SetupExperiment
//! (start 0, stop time defined), the parameters (fmi2Set*), fmi2EnterInitializationMode, the inputs fed by
//! sources (their values at t = 0, look-aheads included), fmi2ExitInitializationMode; then the outputs of every
//! participant are read into the output cache, so the first row shows outputs that follow from the sourced
//! inputs (as fmpy's and fmusim's do). Inputs fed by connections keep their start values until the first
//! step: the FMU that feeds one may not be initialized yet.
//!
//! Then, at each tick `t` from 0 on where something happens:
//! 1. If `t` is a record tick (a multiple of the record interval) or the stop time, one row is recorded:
//!    time `t`, every source at `t`, and every recorded variable from the output cache — so the values at
//!    `t` before anything steps at `t`.
//! 2. At the stop time the loop ends.
//! 3. For each participant due at `t`, in scenario order (driver before vehicle):
//!    1. its inputs are set (one fmi2SetReal/Integer/Boolean call per type) from the sources at `t`
//!       (`desired_speed_ahead_k` at `t + k × preview_step`) and from the output cache, which holds each
//!       participant's outputs as read after its last completed step (or after initialization);
//!    2. fmi2DoStep(`t`, `h`), `h` its step (shortened only for a last step that would pass the stop time);
//!    3. its outputs are read into the cache.
//!
//! A row shows the cache, so between the communication points of an FMU whose step is longer than the
//! record interval, the rows show the outputs of its last step (which ends after them): for a sampled
//! driver, the pedals it holds over that step.
//!
//! So at a tick where both are due, the driver sees the vehicle's speed at `t`, and the vehicle,
//! integrating `[t, t + h]`, sees the pedals of the driver's sample at `t`. A participant never sees a
//! value from the future of its own communication point.
//!
//! # Ends other than the stop time
//! fmi2Discard from fmi2DoStep (the FMU ended the simulation, fmi2Terminated, or could not complete the
//! step) stops the run cleanly at that communication point: [`Outcome::Stopped`]. The master asks
//! fmi2GetBooleanStatus(fmi2Terminated); if the FMU ended the simulation, it asks
//! fmi2GetRealStatus(fmi2LastSuccessfulTime), reads that FMU's outputs and records one more row at that time
//! when it is later than the last row (Stair, a Reference FMU, gives (9.0, 10) as fmpy and fmusim do). fmi2Error or fmi2Fatal
//! from any call gives [`Outcome::Failed`] with the FMU's log messages. Either way the rows recorded so far
//! are kept, every other participant is terminated and all are freed.
//!
//! # Supervised runs
//! [`Cosimulation::run_supervised`] shows a supervisor each row before it is recorded; the supervisor may
//! change what its [`Signal::Function`] sources give (a test driver reacting to the outputs, as a calibration's
//! experiments do) and may end the run there ([`Outcome::Ended`]).
//!
//! # Connections
//! `from -> to` joins an output to an input of the same type: Real to Real, Integer to Integer,
//! Enumeration to Enumeration, Boolean to Boolean; and Integer to Real (exact), because a count such as a
//! gear is an Integer in one model and a Real input in another; no other conversion (Real to Integer
//! would round). An input is fed by one connection or source only.

pub mod config;
pub mod master;
pub mod recording;
pub mod signal;
pub mod ticks;

use std::path::PathBuf;

pub use config::{
    names_with, parameter_value, Connection, CosimConfig, MasterOptions, ParameterValue,
    ParticipantConfig, SignalFault, SignalFaultKind, SourceConfig, SourceFeed, VariablePath,
};
pub use master::{Cosimulation, Outcome, RunResult, RunStats, Supervision};
pub use recording::{ColumnKind, Recording, ShortestReal};
pub use signal::{Signal, Steps, TimeFunction};

use crate::fmu::{FmiError, FmuError};
use crate::model_description::{Causality, VariableType};

/// Why a co-simulation could not be set up or started.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// A signal fault names an input that no connection or source feeds.
    #[error("signal fault on `{input}`: no connection or source feeds this Real input")]
    UnfedFaultInput {
        /// The input.
        input: String,
    },
    /// A signal fault with values that make no sense.
    #[error("signal fault on `{input}`: {kind} needs a finite, non-negative sigma or duration")]
    BadFault {
        /// The input.
        input: String,
        /// The fault as given.
        kind: String,
    },
    /// A step, interval or stop time is not usable.
    #[error("the {what} ({duration_s} s) {reason}")]
    BadDuration {
        /// Which duration.
        what: String,
        /// The value given \[s\].
        duration_s: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// The stop time does not fall on the base tick.
    #[error("the stop time {stop_time_s} s is not a whole number of base ticks ({base_tick_s} s, the gcd of the steps and the record interval)")]
    StopTimeOffTick {
        /// The stop time \[s\].
        stop_time_s: f64,
        /// The base tick \[s\].
        base_tick_s: f64,
    },
    /// The last step would have to be shorter, and the FMU cannot vary its step.
    #[error("the stop time {stop_time_s} s is not a multiple of the step {step_s} s of `{participant}`, which cannot change its communication step size")]
    LastStepShortened {
        /// The participant.
        participant: String,
        /// Its step \[s\].
        step_s: f64,
        /// The stop time \[s\].
        stop_time_s: f64,
    },
    /// There is nothing to simulate.
    #[error("a co-simulation needs at least one FMU")]
    NoParticipants,
    /// A participant name is empty or contains a `.`.
    #[error(
        "the FMU instance name {name:?} is not allowed: it must be non-empty and contain no '.'"
    )]
    BadParticipantName {
        /// The name.
        name: String,
    },
    /// Two participants share a name.
    #[error("two FMU instances are named `{name}`")]
    DuplicateParticipant {
        /// The name.
        name: String,
    },
    /// A name does not name a participant.
    #[error("there is no FMU instance named `{name}` (instances: {known})")]
    UnknownParticipant {
        /// The name.
        name: String,
        /// The participants' names.
        known: String,
    },
    /// A participant has no variable of that name.
    #[error("FMU instance `{participant}` ({model}) has no variable `{variable}` (looked up as {wanted}; candidates: {candidates})")]
    UnknownVariable {
        /// The participant.
        participant: String,
        /// Its model name.
        model: String,
        /// The name.
        variable: String,
        /// What it was looked up as ("input", "parameter", ...).
        wanted: &'static str,
        /// Names of the variables that would fit.
        candidates: String,
    },
    /// A variable exists but has the wrong causality for its use.
    #[error("{path} is {found}, but {expected} is needed here (candidates: {candidates})")]
    WrongCausality {
        /// `participant.variable`.
        path: String,
        /// Its causality.
        found: Causality,
        /// What was needed.
        expected: &'static str,
        /// Names of the variables that would fit.
        candidates: String,
    },
    /// A connection joins variables of types that do not convert.
    #[error("connection `{connection}`: cannot connect a {from_type} output to a {to_type} input (allowed: the same type, or Integer to Real)")]
    TypeMismatch {
        /// The connection.
        connection: String,
        /// The output's type.
        from_type: VariableType,
        /// The input's type.
        to_type: VariableType,
    },
    /// A connection is not `a.b -> c.d`.
    #[error("connection {text:?} is not of the form `fmu.output -> fmu.input`")]
    BadConnection {
        /// The text.
        text: String,
    },
    /// A variable path is not `participant.variable`.
    #[error("{text:?} is not of the form `fmu.variable`")]
    BadPath {
        /// The text.
        text: String,
    },
    /// An input is fed twice.
    #[error("input {input} is fed twice: by {first} and by {second}")]
    InputFedTwice {
        /// The input.
        input: String,
        /// The first feed.
        first: String,
        /// The second feed.
        second: String,
    },
    /// Two sources share a name.
    #[error("two sources are named `{name}`")]
    DuplicateSource {
        /// The name.
        name: String,
    },
    /// A source would feed an input it cannot: a String input, or a discrete one with a look-ahead.
    #[error("source `{source_name}` cannot feed {target}, a {found} input (sources feed Real inputs, and Integer, Enumeration and Boolean inputs without look-ahead)")]
    SourceNotReal {
        /// The source.
        source_name: String,
        /// The input.
        target: String,
        /// Its type.
        found: VariableType,
    },
    /// A signal definition is unusable.
    #[error("{reason}")]
    BadSignal {
        /// What is wrong.
        reason: String,
    },
    /// A parameter value is unusable.
    #[error("parameter `{name}` of `{participant}`: {reason}")]
    BadParameter {
        /// The participant.
        participant: String,
        /// The parameter.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A recorded name is neither a source nor `participant.variable`.
    #[error(
        "cannot record {name:?}: it is neither a source ({sources}) nor of the form `fmu.variable`"
    )]
    UnknownRecorded {
        /// The name.
        name: String,
        /// The sources' names.
        sources: String,
    },
    /// String variables are not recorded (no longer returned: they are).
    #[error("cannot record {name}: String variables are not recorded")]
    StringNotRecordable {
        /// The name.
        name: String,
    },
    /// fmi2Instantiate failed.
    #[error("instantiating `{participant}`: {source}")]
    Instantiate {
        /// The participant.
        participant: String,
        /// The loader's error.
        source: Box<FmuError>,
    },
    /// The FMU refused a parameter value.
    #[error("setting parameter `{name}` of `{participant}`: {source}")]
    SetParameter {
        /// The participant.
        participant: String,
        /// The parameter.
        name: String,
        /// The FMU's answer.
        source: FmiError,
    },
    /// Initialization failed.
    #[error("initializing `{participant}` ({phase}): {source}")]
    Initialization {
        /// The participant.
        participant: String,
        /// The call or phase.
        phase: &'static str,
        /// The FMU's answer.
        source: FmiError,
    },
    /// The call log file could not be created.
    #[error("cannot create the FMI call log {}: {source}", path.display())]
    CallLog {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}
