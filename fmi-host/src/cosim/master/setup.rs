//! Setting a co-simulation up: the tick grid, the participants with their parameters, the connections, the
//! sources, the recording plan and the signal faults, every name resolved to a value reference with type checks.
//! Nothing is instantiated here.

use crate::cosim::config::{
    find_variable, names_with, resolve_parameter, CosimConfig, ParticipantConfig, SignalFaultKind,
    VariablePath,
};
use crate::cosim::recording::{ColumnKind, Recording};
use crate::cosim::signal::Signal;
use crate::cosim::ticks::{base_tick_us, to_micros, MICROS_PER_S};
use crate::cosim::CosimError;
use crate::model_description::{Causality, VariableType};

use super::fault::FeedFault;
use super::{Column, Cosimulation, DiscreteFeed, InputBuffers, OutputCache, Plan, RealFeed};

const REAL_INPUTS: [Causality; 1] = [Causality::Input];
const READABLE: [Causality; 5] = [
    Causality::Output,
    Causality::Local,
    Causality::Parameter,
    Causality::CalculatedParameter,
    Causality::Input,
];

/// Which input is fed by what (the connection or the source, in words), to refuse an input fed twice.
type FedInputs = Vec<(VariablePath, String)>;

/// The time grid of a run: every step, the record interval and the stop time on the base tick.
struct TickGrid {
    /// The step of each participant, in participant order \[µs\].
    steps_us: Vec<u64>,
    /// The record interval \[µs\].
    record_us: u64,
    /// The base tick \[µs\].
    base_us: u64,
    /// The stop time in base ticks.
    stop_tick: u64,
}

/// What each recorded column shows, and its name and kind for the [`Recording`], in column order.
struct RecordingPlan {
    columns: Vec<Column>,
    column_names: Vec<(String, ColumnKind)>,
}

impl Cosimulation {
    /// Checks the steps, the stop time and the record interval, and resolves every connection, source,
    /// parameter and recorded name to value references, with type checks. Instantiates nothing.
    pub fn new(config: CosimConfig) -> Result<Self, CosimError> {
        let grid = tick_grid(&config)?;
        let mut plans = plan_participants(&config, &grid)?;
        let mut caches: Vec<OutputCache> = plans.iter().map(|_| OutputCache::default()).collect();
        let mut fed = FedInputs::new();
        connect_participants(&config, &mut plans, &mut caches, &mut fed)?;
        for cache in &mut caches {
            cache.exchanged = cache.len();
        }
        let signals = feed_sources(&config, &mut plans, &mut fed)?;
        let RecordingPlan {
            columns,
            column_names,
        } = plan_recording(&config, &mut caches)?;
        attach_signal_faults(&config, &mut plans)?;

        let record_period_ticks = grid.record_us / grid.base_us;
        // Every record tick, plus the last row at the stop time; reserved up front so that recording does
        // not allocate, up to a million rows (8 MB a column: 2.8 h at 10 ms). A longer recording grows by
        // doubling, a few times in the whole run.
        const MAX_RESERVED_ROWS: u64 = 1_000_000;
        let rows =
            usize::try_from((grid.stop_tick / record_period_ticks + 2).min(MAX_RESERVED_ROWS))
                .unwrap_or(1);
        Ok(Self {
            plans,
            caches,
            signals,
            observed: vec![0.0; columns.len()],
            columns,
            recording: Recording::with_capacity(column_names, rows),
            base_tick_us: grid.base_us,
            stop_tick: grid.stop_tick,
            record_period_ticks,
            config,
        })
    }
}

/// Checks the participants' names and steps, the record interval and the stop time, and lays them on the base
/// tick.
fn tick_grid(config: &CosimConfig) -> Result<TickGrid, CosimError> {
    if config.participants.is_empty() {
        return Err(CosimError::NoParticipants);
    }
    let mut steps_us = Vec::with_capacity(config.participants.len() + 1);
    for (i, p) in config.participants.iter().enumerate() {
        if p.name.is_empty() || p.name.contains('.') {
            return Err(CosimError::BadParticipantName {
                name: p.name.clone(),
            });
        }
        if config.participants[..i].iter().any(|q| q.name == p.name) {
            return Err(CosimError::DuplicateParticipant {
                name: p.name.clone(),
            });
        }
        steps_us.push(to_micros(p.step_s, &format!("step of `{}`", p.name))?);
    }
    let smallest_step_us = steps_us.iter().copied().min().unwrap_or(1);
    let record_us = match config.options.record_interval_s {
        Some(interval) => to_micros(interval, "record interval")?,
        None => smallest_step_us,
    };
    steps_us.push(record_us);
    let base_us = base_tick_us(&steps_us);
    steps_us.pop();
    let stop_us = to_micros(config.options.stop_time_s, "stop time")?;
    if stop_us % base_us != 0 {
        return Err(CosimError::StopTimeOffTick {
            stop_time_s: config.options.stop_time_s,
            base_tick_s: base_us as f64 / MICROS_PER_S as f64,
        });
    }
    Ok(TickGrid {
        steps_us,
        record_us,
        base_us,
        stop_tick: stop_us / base_us,
    })
}

/// One [`Plan`] per participant: its step in ticks (refused if its last step would be shortened and it cannot
/// take a variable step) and its parameters resolved; no inputs yet.
fn plan_participants(config: &CosimConfig, grid: &TickGrid) -> Result<Vec<Plan>, CosimError> {
    let mut plans = Vec::with_capacity(config.participants.len());
    for (i, p) in config.participants.iter().enumerate() {
        let period_ticks = grid.steps_us[i] / grid.base_us;
        let co_simulation = &p.fmu.model_description().co_simulation;
        if !grid.stop_tick.is_multiple_of(period_ticks)
            && !co_simulation.can_handle_variable_communication_step_size
        {
            return Err(CosimError::LastStepShortened {
                participant: p.name.clone(),
                step_s: p.step_s,
                stop_time_s: config.options.stop_time_s,
            });
        }
        let description = p.fmu.model_description();
        let parameters = p
            .parameters
            .iter()
            .map(|(name, value)| resolve_parameter(&p.name, description, name, value))
            .collect::<Result<Vec<_>, _>>()?;
        plans.push(Plan {
            name: p.name.clone(),
            config_index: i,
            period_ticks,
            parameters,
            inputs: InputBuffers::default(),
        });
    }
    Ok(plans)
}

/// The index of the participant called `name`; an unknown name is an error listing the known ones.
fn participant_index(participants: &[ParticipantConfig], name: &str) -> Result<usize, CosimError> {
    participants
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| CosimError::UnknownParticipant {
            name: name.to_string(),
            known: participants
                .iter()
                .map(|p| p.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })
}

/// Resolves every connection to an output slot in the source's cache and an input of the target, with the
/// causality and type checks of the module documentation.
fn connect_participants(
    config: &CosimConfig,
    plans: &mut [Plan],
    caches: &mut [OutputCache],
    fed: &mut FedInputs,
) -> Result<(), CosimError> {
    for connection in &config.connections {
        let from_index = participant_index(&config.participants, &connection.from.participant)?;
        let to_index = participant_index(&config.participants, &connection.to.participant)?;
        let from_md = config.participants[from_index].fmu.model_description();
        let to_md = config.participants[to_index].fmu.model_description();
        let from = find_variable(
            &connection.from.participant,
            from_md,
            &connection.from.variable,
            "output",
            &[Causality::Output],
        )?;
        let to = find_variable(
            &connection.to.participant,
            to_md,
            &connection.to.variable,
            "input",
            &REAL_INPUTS,
        )?;
        if from.causality != Causality::Output {
            return Err(CosimError::WrongCausality {
                path: connection.from.to_string(),
                found: from.causality,
                expected: "an output",
                candidates: names_with(from_md, &[Causality::Output]),
            });
        }
        if to.causality != Causality::Input {
            return Err(CosimError::WrongCausality {
                path: connection.to.to_string(),
                found: to.causality,
                expected: "an input",
                candidates: names_with(to_md, &REAL_INPUTS),
            });
        }
        claim_input(fed, &connection.to, connection.to_string())?;
        let (from_type, to_type) = (from.variable_type(), to.variable_type());
        let inputs = &mut plans[to_index].inputs;
        match (from_type, to_type) {
            (VariableType::Real, VariableType::Real) => {
                let slot = caches[from_index].slot(from_index, from_type, from.value_reference);
                push_real(inputs, to.value_reference, RealFeed::Real(slot));
            }
            (VariableType::Integer, VariableType::Real) => {
                let slot = caches[from_index].slot(from_index, from_type, from.value_reference);
                push_real(inputs, to.value_reference, RealFeed::Integer(slot));
            }
            (VariableType::Integer, VariableType::Integer)
            | (VariableType::Enumeration, VariableType::Enumeration) => {
                let slot = caches[from_index].slot(from_index, from_type, from.value_reference);
                inputs.integer_vrs.push(to.value_reference);
                inputs.integer.push(0);
                inputs.integer_feeds.push(DiscreteFeed::Output(slot));
            }
            (VariableType::Boolean, VariableType::Boolean) => {
                let slot = caches[from_index].slot(from_index, from_type, from.value_reference);
                inputs.boolean_vrs.push(to.value_reference);
                inputs.boolean.push(false);
                inputs.boolean_feeds.push(DiscreteFeed::Output(slot));
            }
            _ => {
                return Err(CosimError::TypeMismatch {
                    connection: connection.to_string(),
                    from_type,
                    to_type,
                })
            }
        }
    }
    Ok(())
}

/// Resolves every feed of every source to an input of its target (Real; or Integer, Enumeration or Boolean
/// without look-ahead); gives the sources' signals, in source order.
fn feed_sources(
    config: &CosimConfig,
    plans: &mut [Plan],
    fed: &mut FedInputs,
) -> Result<Vec<Signal>, CosimError> {
    let mut signals = Vec::with_capacity(config.sources.len());
    for (source_index, source) in config.sources.iter().enumerate() {
        if config.sources[..source_index]
            .iter()
            .any(|s| s.name == source.name)
        {
            return Err(CosimError::DuplicateSource {
                name: source.name.clone(),
            });
        }
        for feed in &source.feeds {
            let index = participant_index(&config.participants, &feed.target.participant)?;
            let md = config.participants[index].fmu.model_description();
            let input = find_variable(
                &feed.target.participant,
                md,
                &feed.target.variable,
                "input",
                &REAL_INPUTS,
            )?;
            if input.causality != Causality::Input {
                return Err(CosimError::WrongCausality {
                    path: feed.target.to_string(),
                    found: input.causality,
                    expected: "an input",
                    candidates: names_with(md, &REAL_INPUTS),
                });
            }
            let input_type = input.variable_type();
            let looks_ahead = feed.lookahead_s != 0.0;
            if input_type == VariableType::String
                || (input_type != VariableType::Real && looks_ahead)
            {
                return Err(CosimError::SourceNotReal {
                    source_name: source.name.clone(),
                    target: feed.target.to_string(),
                    found: input_type,
                });
            }
            if !feed.lookahead_s.is_finite() {
                return Err(CosimError::BadSignal {
                    reason: format!(
                        "the look-ahead of source `{}` for {} is not finite",
                        source.name, feed.target
                    ),
                });
            }
            claim_input(fed, &feed.target, format!("source `{}`", source.name))?;
            let inputs = &mut plans[index].inputs;
            let vr = input.value_reference;
            match input_type {
                VariableType::Integer | VariableType::Enumeration => {
                    inputs.integer_vrs.push(vr);
                    inputs.integer.push(0);
                    inputs
                        .integer_feeds
                        .push(DiscreteFeed::Source(source_index));
                }
                VariableType::Boolean => {
                    inputs.boolean_vrs.push(vr);
                    inputs.boolean.push(false);
                    inputs
                        .boolean_feeds
                        .push(DiscreteFeed::Source(source_index));
                }
                VariableType::Real | VariableType::String => push_real(
                    inputs,
                    vr,
                    RealFeed::Source {
                        source: source_index,
                        lookahead_s: feed.lookahead_s,
                    },
                ),
            }
        }
        signals.push(source.signal.clone());
    }
    Ok(signals)
}

/// The recorded columns: the options' names, or [`default_recorded`]; a repeated name once. A recorded output
/// gets a slot in its participant's cache.
fn plan_recording(
    config: &CosimConfig,
    caches: &mut [OutputCache],
) -> Result<RecordingPlan, CosimError> {
    let recorded: Vec<String> = match &config.options.recorded {
        Some(names) => names.clone(),
        None => default_recorded(config),
    };
    let mut columns = Vec::with_capacity(recorded.len());
    let mut column_names = Vec::with_capacity(recorded.len());
    for name in recorded {
        if column_names.iter().any(|(n, _)| *n == name) {
            continue;
        }
        if let Some(source) = config.sources.iter().position(|s| s.name == name) {
            columns.push(Column::Source(source));
            column_names.push((name, ColumnKind::Real));
            continue;
        }
        let path: VariablePath = name.parse().map_err(|_| CosimError::UnknownRecorded {
            name: name.clone(),
            sources: config
                .sources
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        })?;
        let index = participant_index(&config.participants, &path.participant)?;
        let md = config.participants[index].fmu.model_description();
        let variable = find_variable(
            &path.participant,
            md,
            &path.variable,
            "variable to record",
            &[Causality::Output],
        )?;
        if !READABLE.contains(&variable.causality) {
            return Err(CosimError::WrongCausality {
                path: name,
                found: variable.causality,
                expected: "a variable that can be read",
                candidates: names_with(md, &[Causality::Output]),
            });
        }
        let kind = variable.variable_type();
        let slot = caches[index].slot(index, kind, variable.value_reference);
        let (column, column_kind) = match kind {
            VariableType::Real => (Column::Real(slot), ColumnKind::Real),
            VariableType::Integer | VariableType::Enumeration => {
                (Column::Integer(slot), ColumnKind::Integer)
            }
            VariableType::Boolean => (Column::Boolean(slot), ColumnKind::Boolean),
            VariableType::String => (Column::String(slot), ColumnKind::String),
        };
        columns.push(column);
        column_names.push((name, column_kind));
    }
    Ok(RecordingPlan {
        columns,
        column_names,
    })
}

/// Attaches each signal fault of the options to the fed Real input it names, refusing values that make no
/// sense.
fn attach_signal_faults(config: &CosimConfig, plans: &mut [Plan]) -> Result<(), CosimError> {
    for fault in &config.options.signal_faults {
        let index = participant_index(&config.participants, &fault.input.participant)?;
        let md = config.participants[index].fmu.model_description();
        let input = find_variable(
            &fault.input.participant,
            md,
            &fault.input.variable,
            "input",
            &REAL_INPUTS,
        )?;
        let inputs = &mut plans[index].inputs;
        let position = inputs
            .real_vrs
            .iter()
            .position(|&vr| vr == input.value_reference)
            .ok_or_else(|| CosimError::UnfedFaultInput {
                input: fault.input.to_string(),
            })?;
        let bad = match fault.kind {
            SignalFaultKind::Noise { sigma, .. } => !(sigma.is_finite() && sigma >= 0.0),
            SignalFaultKind::Freeze {
                start_s,
                duration_s,
            } => !(start_s.is_finite() && duration_s.is_finite() && duration_s >= 0.0),
        };
        if bad {
            return Err(CosimError::BadFault {
                input: fault.input.to_string(),
                kind: format!("{:?}", fault.kind),
            });
        }
        inputs.real_faults[position] = Some(FeedFault::new(fault.kind));
    }
    Ok(())
}

/// Adds a Real input of `vr` fed by `feed`, without a fault.
fn push_real(inputs: &mut InputBuffers, vr: u32, feed: RealFeed) {
    inputs.real_vrs.push(vr);
    inputs.real.push(0.0);
    inputs.real_feeds.push(feed);
    inputs.real_faults.push(None);
}

/// Records that `input` is fed by `by`; an input fed twice is an error naming both.
fn claim_input(
    fed: &mut Vec<(VariablePath, String)>,
    input: &VariablePath,
    by: String,
) -> Result<(), CosimError> {
    if let Some((_, first)) = fed.iter().find(|(path, _)| path == input) {
        return Err(CosimError::InputFedTwice {
            input: input.to_string(),
            first: first.clone(),
            second: by,
        });
    }
    fed.push((input.clone(), by));
    Ok(())
}

/// Every source recorded by default, then every output of every participant.
fn default_recorded(config: &CosimConfig) -> Vec<String> {
    let mut names: Vec<String> = config
        .sources
        .iter()
        .filter(|s| s.record_by_default)
        .map(|s| s.name.clone())
        .collect();
    for participant in &config.participants {
        for variable in participant.fmu.model_description().variables() {
            if variable.causality == Causality::Output {
                names.push(format!("{}.{}", participant.name, variable.name));
            }
        }
    }
    names
}
