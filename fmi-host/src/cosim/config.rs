//! What a co-simulation is made of: participants, connections, sources and options, and the name-to-name
//! resolution of all of them into value references, done once before the first step.

use std::fmt;
use std::path::PathBuf;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::fmu::Fmu;
use crate::model_description::{
    Causality, Initial, ModelDescription, ScalarVariable, VariableType,
};

use super::signal::Signal;
use super::CosimError;

/// One FMU instance taking part in a co-simulation.
#[derive(Debug, Clone)]
pub struct ParticipantConfig {
    /// Instance name, unique in the co-simulation; connections and recorded names use it
    /// (`vehicle.speed`). Must be non-empty and contain no `.`.
    pub name: String,
    /// The loaded FMU (one loaded FMU can serve many instances and runs).
    pub fmu: Fmu,
    /// Communication step \[s\]: a whole number of microseconds.
    pub step_s: f64,
    /// Values set after instantiation, before initialization (fixed parameters are settable only then),
    /// in this order; an enumeration item may be given by name.
    pub parameters: Vec<(String, ParameterValue)>,
}

/// A parameter value as a scenario writes it; converted to the variable's type when resolved.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParameterValue {
    /// For Boolean variables.
    Boolean(bool),
    /// For Integer and Enumeration variables, and Real ones (converted exactly).
    Integer(i64),
    /// For Real variables.
    Real(f64),
    /// For String variables, and the item name of an Enumeration variable (`engine = "dc16"`).
    Text(String),
}

impl fmt::Display for ParameterValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Boolean(v) => write!(f, "{v}"),
            Self::Integer(v) => write!(f, "{v}"),
            Self::Real(v) => write!(f, "{v}"),
            Self::Text(v) => write!(f, "{v:?}"),
        }
    }
}

/// `participant.variable`: a variable of one FMU instance. The variable is everything after the first
/// `.`, so structured names (`a.b\[1\]`) work.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct VariablePath {
    /// The participant's instance name.
    pub participant: String,
    /// The variable's name in the participant's model description.
    pub variable: String,
}

impl VariablePath {
    /// A path from its two parts.
    pub fn new(participant: impl Into<String>, variable: impl Into<String>) -> Self {
        Self {
            participant: participant.into(),
            variable: variable.into(),
        }
    }
}

impl FromStr for VariablePath {
    type Err = CosimError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let text = text.trim();
        match text.split_once('.') {
            Some((participant, variable))
                if !participant.trim().is_empty() && !variable.trim().is_empty() =>
            {
                Ok(Self::new(participant.trim(), variable.trim()))
            }
            _ => Err(CosimError::BadPath {
                text: text.to_string(),
            }),
        }
    }
}

impl fmt::Display for VariablePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}", self.participant, self.variable)
    }
}

/// `from -> to`: after each step of `from`'s participant its output is read, and it is written to the input
/// `to` before each step of `to`'s participant.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Connection {
    /// An output.
    pub from: VariablePath,
    /// An input.
    pub to: VariablePath,
}

impl FromStr for Connection {
    type Err = CosimError;

    /// Parses `vehicle.speed -> driver.speed`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let bad = || CosimError::BadConnection {
            text: text.to_string(),
        };
        let (from, to) = text.split_once("->").ok_or_else(bad)?;
        Ok(Self {
            from: from.parse().map_err(|_| bad())?,
            to: to.parse().map_err(|_| bad())?,
        })
    }
}

impl fmt::Display for Connection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} -> {}", self.from, self.to)
    }
}

/// A signal the master computes (desired speed, grade, a constant) and writes to one or more inputs.
#[derive(Debug, Clone)]
pub struct SourceConfig {
    /// Column name when recorded (`desired_speed`); unique among sources.
    pub name: String,
    /// The signal.
    pub signal: Signal,
    /// The inputs it feeds, each at its own look-ahead.
    pub feeds: Vec<SourceFeed>,
    /// Whether the signal (at look-ahead 0) is recorded when the recorded variables are not listed.
    pub record_by_default: bool,
}

/// One input fed by a source.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceFeed {
    /// A Real input.
    pub target: VariablePath,
    /// The input gets the signal's value this long after the communication point \[s\] (the preview
    /// `desired_speed_ahead_k` gets k × preview step); 0 for "now".
    pub lookahead_s: f64,
}

/// Run options of the master.
#[derive(Debug, Clone, PartialEq)]
pub struct MasterOptions {
    /// Stop time \[s\]; the start time is 0. A whole number of base ticks (see [`super::ticks`]).
    pub stop_time_s: f64,
    /// Time between recorded rows \[s\]; default (`None`): the smallest communication step.
    pub record_interval_s: Option<f64>,
    /// Recorded columns: `participant.variable` or a source name; default (`None`): every source marked
    /// `record_by_default`, then every output of every participant, in participant order.
    pub recorded: Option<Vec<String>>,
    /// Write one line per FMI call (arguments and status) to this file (default: none).
    pub call_log: Option<PathBuf>,
    /// `loggingOn` for every instance: the FMUs send their debug categories too (default false).
    pub fmu_logging: bool,
    /// Print the FMUs' log messages to stderr as they arrive (default false; they are kept either way).
    pub echo_log: bool,
    /// Faults on what Real inputs receive: sensor noise, a frozen measurement (default: none).
    pub signal_faults: Vec<SignalFault>,
}

/// A fault on the value the master hands a Real input (a sensor fault between two FMUs).
#[derive(Debug, Clone, PartialEq)]
pub struct SignalFault {
    /// The input whose value is spoiled (it must be fed by a connection or a source).
    pub input: VariablePath,
    /// What happens to the value.
    pub kind: SignalFaultKind,
}

/// The kinds of [`SignalFault`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SignalFaultKind {
    /// Adds white Gaussian noise of this standard deviation (in the input's unit) at every communication
    /// point; `seed` makes it repeatable.
    Noise {
        /// Standard deviation.
        sigma: f64,
        /// Seed of the generator.
        seed: u64,
    },
    /// Holds the value it had at `start_s` for `duration_s` (a measurement that freezes).
    Freeze {
        /// When the value freezes \[s\].
        start_s: f64,
        /// How long it stays frozen \[s\].
        duration_s: f64,
    },
}

impl Default for MasterOptions {
    fn default() -> Self {
        Self {
            stop_time_s: 1.0,
            record_interval_s: None,
            recorded: None,
            call_log: None,
            fmu_logging: false,
            echo_log: false,
            signal_faults: Vec::new(),
        }
    }
}

/// A whole co-simulation, as given; [`super::Cosimulation::new`] resolves it.
#[derive(Debug, Clone)]
pub struct CosimConfig {
    /// The FMU instances, in stepping order: at a tick where several are due, the first steps first.
    pub participants: Vec<ParticipantConfig>,
    /// Output-to-input connections.
    pub connections: Vec<Connection>,
    /// Signals the master feeds.
    pub sources: Vec<SourceConfig>,
    /// Stop time, recording, logging.
    pub options: MasterOptions,
}

/// A parameter value converted to its variable's type.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum TypedValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    Text(String),
}

/// A parameter resolved to a value reference and a typed value.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ResolvedParameter {
    pub name: String,
    pub value_reference: u32,
    pub value: TypedValue,
}

/// Looks a variable of a participant up by name; the error lists the variables of the wanted causality.
pub(crate) fn find_variable<'a>(
    participant: &str,
    description: &'a ModelDescription,
    variable: &str,
    wanted: &'static str,
    wanted_causalities: &[Causality],
) -> Result<&'a ScalarVariable, CosimError> {
    description
        .variable(variable)
        .ok_or_else(|| CosimError::UnknownVariable {
            participant: participant.to_string(),
            model: description.model_name.clone(),
            variable: variable.to_string(),
            wanted,
            candidates: names_with(description, wanted_causalities),
        })
}

/// The names of the variables with one of these causalities, comma-separated, for error messages.
pub fn names_with(description: &ModelDescription, causalities: &[Causality]) -> String {
    let names: Vec<&str> = description
        .variables()
        .iter()
        .filter(|v| causalities.contains(&v.causality))
        .map(|v| v.name.as_str())
        .collect();
    if names.is_empty() {
        "none".to_string()
    } else {
        names.join(", ")
    }
}

/// Resolves `name = value` for a participant: the variable must exist and be settable before
/// initialization (a parameter, an input, or any variable with `initial` exact or approx, as FMI 2.0 allows
/// start values there), and the value must fit its type (an Enumeration takes an item name or one of the
/// item values).
pub(crate) fn resolve_parameter(
    participant: &str,
    description: &ModelDescription,
    name: &str,
    value: &ParameterValue,
) -> Result<ResolvedParameter, CosimError> {
    const SETTABLE: [Causality; 2] = [Causality::Parameter, Causality::Input];
    let variable = find_variable(participant, description, name, "parameter", &SETTABLE)?;
    let error = |reason: String| CosimError::BadParameter {
        participant: participant.to_string(),
        name: name.to_string(),
        reason,
    };
    let has_start = matches!(variable.initial, Some(Initial::Exact | Initial::Approx));
    if !SETTABLE.contains(&variable.causality) && !has_start {
        return Err(error(format!(
            "it is {} {} variable without an exact or approximate start value, which cannot be set \
             (parameters: {})",
            if variable.causality == Causality::Input || variable.causality == Causality::Output {
                "an"
            } else {
                "a"
            },
            variable.causality,
            names_with(description, &[Causality::Parameter])
        )));
    }
    let wrong_type = || {
        error(format!(
            "{value} does not fit its type {}",
            variable.variable_type()
        ))
    };
    let typed = match (variable.variable_type(), value) {
        (VariableType::Real, ParameterValue::Real(v)) => TypedValue::Real(*v),
        // Exact for every integer a scenario would write (|v| < 2^53).
        (VariableType::Real, ParameterValue::Integer(v)) => TypedValue::Real(*v as f64),
        (VariableType::Integer, ParameterValue::Integer(v)) => TypedValue::Integer(
            i32::try_from(*v)
                .map_err(|_| error(format!("{v} is outside the range of an fmi2Integer")))?,
        ),
        (VariableType::Boolean, ParameterValue::Boolean(v)) => TypedValue::Boolean(*v),
        (VariableType::String, ParameterValue::Text(v)) => TypedValue::Text(v.clone()),
        (VariableType::Enumeration, ParameterValue::Text(item)) => {
            let items = description.enumeration_items(variable).unwrap_or(&[]);
            let found = items.iter().find(|i| i.name == *item).ok_or_else(|| {
                error(format!(
                    "{item:?} is not an item of its enumeration (items: {})",
                    items
                        .iter()
                        .map(|i| i.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            TypedValue::Integer(found.value)
        }
        (VariableType::Enumeration, ParameterValue::Integer(v)) => {
            let items = description.enumeration_items(variable).unwrap_or(&[]);
            match items.iter().find(|i| i64::from(i.value) == *v) {
                Some(item) => TypedValue::Integer(item.value),
                None => {
                    return Err(error(format!(
                        "{v} is not the value of an item of its enumeration (items: {})",
                        items
                            .iter()
                            .map(|i| format!("{} = {}", i.name, i.value))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )))
                }
            }
        }
        _ => return Err(wrong_type()),
    };
    if let (TypedValue::Real(v), false) = (&typed, matches!(value, ParameterValue::Integer(_))) {
        if !v.is_finite() {
            return Err(error(format!("{v} is not a finite number")));
        }
    }
    Ok(ResolvedParameter {
        name: name.to_string(),
        value_reference: variable.value_reference,
        value: typed,
    })
}

/// The value a parameter will have in a run: the one the configuration sets, else its start value.
pub fn parameter_value(participant: &ParticipantConfig, name: &str) -> Option<f64> {
    let description = participant.fmu.model_description();
    if let Some((_, value)) = participant.parameters.iter().rev().find(|(n, _)| n == name) {
        return match resolve_parameter(&participant.name, description, name, value)
            .ok()?
            .value
        {
            TypedValue::Real(v) => Some(v),
            TypedValue::Integer(v) => Some(f64::from(v)),
            TypedValue::Boolean(v) => Some(if v { 1.0 } else { 0.0 }),
            TypedValue::Text(_) => None,
        };
    }
    description.variable(name)?.start_text()?.parse().ok()
}
