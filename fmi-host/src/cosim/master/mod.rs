//! The co-simulation master (see the module documentation of [`super`] for the step order): the participants
//! resolved for running and the output cache ([`Cosimulation`]), set up in `setup` and stepped in `run`.

mod fault;
mod run;
mod setup;

use crate::fmu::LogRecord;
use crate::model_description::VariableType;

use super::config::{CosimConfig, ResolvedParameter};
use super::recording::Recording;
use super::signal::Signal;
use fault::FeedFault;

/// Where a value sits in the output cache: participant, then index in that participant's buffer of the
/// value's type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Slot {
    participant: usize,
    index: usize,
}

/// Where a Real input takes its value from.
#[derive(Debug, Clone, Copy)]
enum RealFeed {
    Real(Slot),
    /// An Integer output, converted exactly (e.g. a gear into a Real `gear` input).
    Integer(Slot),
    Source {
        source: usize,
        lookahead_s: f64,
    },
}

/// Where an Integer, Enumeration or Boolean input takes its value from.
#[derive(Debug, Clone, Copy)]
enum DiscreteFeed {
    Output(Slot),
    /// A source's value (whole for an Integer input: converted with `as`, which saturates; non-zero is true
    /// for a Boolean input).
    Source(usize),
}

/// What a recorded column shows.
#[derive(Debug, Clone, Copy)]
enum Column {
    Source(usize),
    Real(Slot),
    Integer(Slot),
    Boolean(Slot),
    String(Slot),
}

/// The latest outputs of one participant (as read after its last completed step), by type, with the value
/// references they are read from: one fmi2Get call per type and step, straight into these buffers.
#[derive(Debug, Default)]
struct OutputCache {
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    integer_vrs: Vec<u32>,
    integer: Vec<i32>,
    boolean_vrs: Vec<u32>,
    boolean: Vec<bool>,
    /// Only recorded, never exchanged (a connection joins no String).
    string_vrs: Vec<u32>,
    string: Vec<String>,
    /// How many of the values read per step feed another participant (the rest are only recorded).
    exchanged: u64,
}

impl OutputCache {
    /// The slot of `vr` in the buffer of `kind`, added if new.
    fn slot(&mut self, participant: usize, kind: VariableType, vr: u32) -> Slot {
        fn find_or_add<T: Default>(vrs: &mut Vec<u32>, values: &mut Vec<T>, vr: u32) -> usize {
            vrs.iter().position(|&v| v == vr).unwrap_or_else(|| {
                vrs.push(vr);
                values.push(T::default());
                vrs.len() - 1
            })
        }
        let index = match kind {
            VariableType::Real => find_or_add(&mut self.real_vrs, &mut self.real, vr),
            VariableType::Boolean => find_or_add(&mut self.boolean_vrs, &mut self.boolean, vr),
            VariableType::String => find_or_add(&mut self.string_vrs, &mut self.string, vr),
            VariableType::Integer | VariableType::Enumeration => {
                find_or_add(&mut self.integer_vrs, &mut self.integer, vr)
            }
        };
        Slot { participant, index }
    }

    fn len(&self) -> u64 {
        (self.real.len() + self.integer.len() + self.boolean.len() + self.string.len()) as u64
    }
}

/// The inputs of one participant: value references, value buffers and where each value comes from.
#[derive(Debug, Default)]
struct InputBuffers {
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    real_feeds: Vec<RealFeed>,
    /// A sensor fault per Real input, if the scenario asks for one.
    real_faults: Vec<Option<FeedFault>>,
    integer_vrs: Vec<u32>,
    integer: Vec<i32>,
    integer_feeds: Vec<DiscreteFeed>,
    boolean_vrs: Vec<u32>,
    boolean: Vec<bool>,
    boolean_feeds: Vec<DiscreteFeed>,
}

impl InputBuffers {
    fn len(&self) -> u64 {
        (self.real.len() + self.integer.len() + self.boolean.len()) as u64
    }
}

/// A participant resolved for running.
#[derive(Debug)]
struct Plan {
    name: String,
    config_index: usize,
    period_ticks: u64,
    parameters: Vec<ResolvedParameter>,
    inputs: InputBuffers,
}

/// What a supervisor ([`Cosimulation::run_supervised`]) decides at a record tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Supervision {
    /// Go on stepping.
    Continue,
    /// End the run here: the row of this tick is recorded, nothing steps at it.
    End,
}

/// A co-simulation with every name resolved to a value reference, ready to [`Self::run`].
#[derive(Debug)]
pub struct Cosimulation {
    config: CosimConfig,
    plans: Vec<Plan>,
    caches: Vec<OutputCache>,
    signals: Vec<Signal>,
    columns: Vec<Column>,
    recording: Recording,
    /// The values a supervisor is shown at a record tick, one per recorded column (scratch, kept so that a
    /// supervised run allocates nothing per tick).
    observed: Vec<f64>,
    base_tick_us: u64,
    stop_tick: u64,
    record_period_ticks: u64,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached the stop time.
    Completed,
    /// An FMU did not complete a step (fmi2Discard), usually because it ended the simulation itself
    /// (fmi2Terminated); the results up to `time_s` are kept.
    Stopped {
        /// The participant.
        participant: String,
        /// The communication point of the step it did not complete \[s\].
        time_s: f64,
        /// Why, in words.
        reason: String,
    },
    /// The run's supervisor ([`Cosimulation::run_supervised`]) ended it at `time_s`, before the stop time; the
    /// row of `time_s` is the last one recorded.
    Ended {
        /// The communication point at which it ended \[s\].
        time_s: f64,
    },
    /// An FMI call failed (fmi2Error, fmi2Fatal, or fmi2Pending, which this master does not handle); the
    /// results up to `time_s` are kept.
    Failed {
        /// The participant.
        participant: String,
        /// The communication point at which the call was made \[s\].
        time_s: f64,
        /// The error, with what the FMU logged during the call.
        error: String,
    },
}

impl Outcome {
    /// Whether the run reached its stop time.
    pub fn is_completed(&self) -> bool {
        matches!(self, Self::Completed)
    }

    /// Whether the supervisor ended the run.
    pub fn is_ended(&self) -> bool {
        matches!(self, Self::Ended { .. })
    }

    /// Whether an FMI call failed.
    pub fn is_failed(&self) -> bool {
        matches!(self, Self::Failed { .. })
    }
}

impl std::fmt::Display for Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Completed => f.write_str("completed"),
            Self::Stopped {
                participant,
                time_s,
                reason,
            } => write!(f, "stopped at t = {time_s} s by {participant}: {reason}"),
            Self::Ended { time_s } => write!(f, "ended by its supervisor at t = {time_s} s"),
            Self::Failed {
                participant,
                time_s,
                error,
            } => write!(f, "failed at t = {time_s} s in {participant}: {error}"),
        }
    }
}

/// Figures of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunStats {
    /// The time the run reached \[s\] (the stop time when completed).
    pub simulated_time_s: f64,
    /// The base tick \[s\]: the greatest common divisor of the steps and the record interval.
    pub base_tick_s: f64,
    /// Wall time of the whole run, instantiation to freeing \[s\].
    pub wall_time_s: f64,
    /// Wall time of the stepping loop alone \[s\].
    pub loop_wall_time_s: f64,
    /// Simulated time over wall time (whole run): above 1 is faster than real time.
    pub real_time_factor: f64,
    /// Number of fmi2DoStep calls, all participants.
    pub do_steps: u64,
    /// Values read with fmi2Get* while stepping (after each step; initial outputs not counted).
    pub reads: u64,
    /// Values written with fmi2Set* while stepping (before each step; parameters not counted).
    pub writes: u64,
    /// Reads per simulated second.
    pub reads_per_s: f64,
    /// Writes per simulated second.
    pub writes_per_s: f64,
    /// Reads of connected outputs plus writes, per simulated second: the signals that cross between the
    /// FMUs and the master's sources, leaving out outputs read only to be recorded.
    pub exchanged_per_s: f64,
    /// Calls that returned fmi2Warning.
    pub warnings: u64,
}

/// What a run gives.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The recorded values.
    pub recording: Recording,
    /// How the run ended.
    pub outcome: Outcome,
    /// Wall time, call counts.
    pub stats: RunStats,
    /// Every message the FMUs logged, in order per participant.
    pub messages: Vec<LogRecord>,
}

impl Cosimulation {
    /// The base tick \[µs\].
    pub fn base_tick_us(&self) -> u64 {
        self.base_tick_us
    }

    /// The step of each participant in base ticks, in participant order.
    pub fn periods_in_ticks(&self) -> Vec<u64> {
        self.plans.iter().map(|p| p.period_ticks).collect()
    }

    /// The stop time in base ticks.
    pub fn stop_tick(&self) -> u64 {
        self.stop_tick
    }

    /// The names of the recorded columns.
    pub fn recorded_names(&self) -> &[String] {
        self.recording.names()
    }
}
