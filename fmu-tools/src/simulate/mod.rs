//! `fmu-tools simulate X.fmu`: one FMU through the master with the conventions of `fmpy simulate` and
//! fmusim: the default experiment unless told otherwise, start values by name (enumeration items by name too),
//! inputs from a CSV in fmpy's layout, the result in fmpy's layout, a plot, the FMI calls logged.
//!
//! The FMU is one participant of the master ([`fmi_host::cosim`]), so it runs exactly as in a scenario: inputs
//! from the file set in initialization mode and before each step, outputs read after each step, and an FMU that
//! ends the simulation itself (fmi2Discard, fmi2Terminated) recorded at its last successful time.

pub mod input;

use std::error::Error;
use std::io::Write;
use std::path::{Path, PathBuf};

use fmi_host::cosim::{
    names_with, CosimConfig, Cosimulation, MasterOptions, Outcome, ParameterValue,
    ParticipantConfig, Recording, RunStats, Signal, SourceConfig, SourceFeed, VariablePath,
};
use fmi_host::fmu::{Fmu, FmuArchive, FmuError};
use fmi_host::model_description::{
    Causality, ModelDescription, ModelDescriptionError, Variability, VariableType,
};

use input::InputTable;

/// `fmu-tools simulate` arguments (named as `fmpy simulate` and fmusim name them).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct SimulateArgs {
    /// The FMU (FMI 2.0, co-simulation).
    pub fmu: PathBuf,
    /// Start time [s]; only 0 is supported (given for scripts written for fmpy).
    #[arg(long)]
    pub start_time: Option<f64>,
    /// Stop time [s] (default: the default experiment's stopTime, else 1).
    #[arg(long)]
    pub stop_time: Option<f64>,
    /// Communication step size [s] (default: the default experiment's stepSize, else the output interval, else
    /// a round step giving 500 to 1000 steps, as fmpy picks one). Whole microseconds.
    #[arg(long)]
    pub step_size: Option<f64>,
    /// Time between recorded rows [s] (default: the step size). Whole microseconds.
    #[arg(long)]
    pub output_interval: Option<f64>,
    /// NAME=VALUE: a start value set before initialization (parameters, inputs, variables with an exact or
    /// approximate start); an enumeration takes an item name or value, a Boolean true/false/1/0. Repeatable.
    #[arg(long = "start-value", value_name = "NAME=VALUE")]
    pub start_values: Vec<String>,
    /// CSV of inputs in fmpy's layout: a time column first, then one column per input, named as the model
    /// names it; Real continuous inputs interpolated, the others held, a repeated time stamp a step.
    #[arg(long)]
    pub input_file: Option<PathBuf>,
    /// Write the result here, in fmpy's layout (`"time"` and the quoted names, one row per output interval);
    /// without it and without --plot, the result goes to standard output.
    #[arg(long)]
    pub output_file: Option<PathBuf>,
    /// Variables to record, comma-separated or repeated (default: every output, String ones included).
    #[arg(long, value_delimiter = ',')]
    pub output_variables: Vec<String>,
    /// Draw every recorded number over time, one panel per variable, into this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Log every FMI call with its arguments and status to this file.
    #[arg(long)]
    pub log_calls: Option<PathBuf>,
    /// Switch the FMU's debug logging on (loggingOn) and print its messages as they arrive.
    #[arg(long)]
    pub fmi_logging: bool,
}

/// The experiment a simulation runs: from the arguments, else the default experiment, else fmpy's choices.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    /// Stop time \[s\].
    pub stop_time_s: f64,
    /// Communication step \[s\].
    pub step_size_s: f64,
    /// Time between recorded rows \[s\].
    pub output_interval_s: f64,
}

/// What a simulation gives.
#[derive(Debug)]
pub struct Simulation {
    /// The recorded rows; columns named `instance.variable`.
    pub recording: Recording,
    /// The column names as the model names the variables (the recording's without the instance).
    pub names: Vec<String>,
    /// How the run ended.
    pub outcome: Outcome,
    /// Wall time and call counts.
    pub stats: RunStats,
    /// The experiment run.
    pub experiment: Experiment,
}

/// fmpy's `auto_interval`: a round interval that divides `span_s` into 500 to 1000 steps.
pub fn auto_interval(span_s: f64) -> f64 {
    let mut h = 10f64.powi(span_s.log10().round() as i32 - 3);
    let samples = span_s / h;
    if samples >= 2500.0 {
        h *= 5.0;
    } else if samples >= 2000.0 {
        h *= 4.0;
    } else if samples >= 1000.0 {
        h *= 2.0;
    } else if samples <= 200.0 {
        h /= 5.0;
    } else if samples <= 250.0 {
        h /= 4.0;
    } else if samples <= 500.0 {
        h /= 2.0;
    }
    h
}

/// The experiment of `args` on an FMU with `description`; `Err` for a start time other than 0.
pub fn experiment(
    description: &ModelDescription,
    args: &SimulateArgs,
) -> Result<Experiment, String> {
    let default = description.default_experiment.clone().unwrap_or_default();
    let start_s = args.start_time.or(default.start_time_s).unwrap_or(0.0);
    if start_s != 0.0 {
        return Err(format!(
            "start time {start_s} s: this master starts every simulation at 0 (pass --start-time 0 to run an \
             FMU whose default experiment starts elsewhere from 0)"
        ));
    }
    let stop_time_s = args
        .stop_time
        .or(default.stop_time_s)
        .unwrap_or(start_s + 1.0);
    let step_size_s = args
        .step_size
        .or(default.step_size_s)
        .or(args.output_interval)
        .unwrap_or_else(|| auto_interval(stop_time_s - start_s));
    Ok(Experiment {
        stop_time_s,
        step_size_s,
        output_interval_s: args.output_interval.unwrap_or(step_size_s),
    })
}

/// The instance name: the model identifier, as fmpy names its instances.
fn instance_name(description: &ModelDescription) -> String {
    description.co_simulation.model_identifier.clone()
}

/// Opens and loads the FMU; a model-exchange-only FMU is refused with a message that says what to use.
pub fn load(path: &Path) -> Result<Fmu, Box<dyn Error>> {
    match FmuArchive::open(path).and_then(FmuArchive::load) {
        Ok(fmu) => Ok(fmu),
        Err(FmuError::ModelDescription {
            source:
                ModelDescriptionError::NoCoSimulation {
                    model_exchange_only: true,
                },
            ..
        }) => Err(format!(
            "{} is a model-exchange FMU (its model description has <ModelExchange> and no <CoSimulation>): \
             fmu-tools simulates co-simulation FMUs only (fmpy integrates model exchange with its own solver: \
             `fmpy simulate {}`)",
            path.display(),
            path.display()
        )
        .into()),
        Err(error) => Err(error.into()),
    }
}

/// `NAME=VALUE` as a start value of the variable's type (an enumeration item by name or value); errors name
/// the command-line `option` it came with.
pub fn start_value(
    description: &ModelDescription,
    text: &str,
    option: &str,
) -> Result<(String, ParameterValue), String> {
    let (name, value) = text
        .split_once('=')
        .map(|(n, v)| (n.trim(), v.trim()))
        .ok_or_else(|| format!("{option} {text:?}: expected NAME=VALUE"))?;
    let variable = description.variable(name).ok_or_else(|| {
        format!(
            "{option} {text:?}: {} has no variable `{name}`",
            description.model_name
        )
    })?;
    let bad = |what: &str| {
        format!(
            "{option} {text:?}: `{name}` is {} and {value:?} is not {what}",
            variable.variable_type()
        )
    };
    let parsed = match variable.variable_type() {
        VariableType::Real => ParameterValue::Real(value.parse().map_err(|_| bad("a number"))?),
        VariableType::Integer => {
            ParameterValue::Integer(value.parse().map_err(|_| bad("a whole number"))?)
        }
        VariableType::Enumeration => match value.parse::<i64>() {
            Ok(number) => ParameterValue::Integer(number),
            Err(_) => ParameterValue::Text(value.to_string()),
        },
        VariableType::Boolean => ParameterValue::Boolean(match value {
            "true" | "1" => true,
            "false" | "0" => false,
            _ => return Err(bad("true, false, 1 or 0")),
        }),
        VariableType::String => ParameterValue::Text(value.to_string()),
    };
    Ok((name.to_string(), parsed))
}

/// One source per column of the input file, each into the input of its name; `Err` names a column that is
/// not an input, a String input, or a value an Integer or Boolean input cannot take.
fn input_sources(
    description: &ModelDescription,
    instance: &str,
    table: &InputTable,
) -> Result<Vec<SourceConfig>, String> {
    let inputs = || names_with(description, &[Causality::Input]);
    let mut sources = Vec::with_capacity(table.names.len());
    for (index, name) in table.names.iter().enumerate() {
        let variable = description
            .variable(name)
            .filter(|v| v.causality == Causality::Input)
            .ok_or_else(|| {
                format!(
                    "input file column {name:?} is not an input of {} (inputs: {})",
                    description.model_name,
                    inputs()
                )
            })?;
        let kind = variable.variable_type();
        let values = &table.columns[index];
        match kind {
            VariableType::String => {
                return Err(format!(
                    "input file column {name:?}: String inputs cannot come from the file (it holds numbers, as \
                     fmpy's input files do)"
                ))
            }
            VariableType::Integer | VariableType::Enumeration => {
                if let Some(bad) = values
                    .iter()
                    .find(|v| v.fract() != 0.0 || v.abs() > f64::from(i32::MAX))
                {
                    return Err(format!(
                        "input file column {name:?}: {bad} is not a whole number an {kind} input takes"
                    ));
                }
            }
            VariableType::Boolean => {
                if let Some(bad) = values.iter().find(|v| **v != 0.0 && **v != 1.0) {
                    return Err(format!(
                        "input file column {name:?}: {bad} is not a Boolean (0, 1, true or false)"
                    ));
                }
            }
            VariableType::Real => {}
        }
        let continuous =
            kind == VariableType::Real && variable.variability == Variability::Continuous;
        sources.push(SourceConfig {
            name: format!("input {name}"),
            signal: Signal::Function {
                name: format!("input file column {name}"),
                function: std::sync::Arc::new(table.signal(index, continuous)),
            },
            feeds: vec![SourceFeed {
                target: VariablePath::new(instance, name),
                lookahead_s: 0.0,
            }],
            record_by_default: false,
        });
    }
    Ok(sources)
}

/// Runs the FMU as `args` say and gives the recording (nothing is written).
pub fn simulate(args: &SimulateArgs) -> Result<Simulation, Box<dyn Error>> {
    let fmu = load(&args.fmu)?;
    simulate_loaded(&fmu, args)
}

/// [`simulate`] with an FMU already loaded.
pub fn simulate_loaded(fmu: &Fmu, args: &SimulateArgs) -> Result<Simulation, Box<dyn Error>> {
    let description = fmu.model_description();
    let experiment = experiment(description, args)?;
    let instance = instance_name(description);
    let parameters = args
        .start_values
        .iter()
        .map(|text| start_value(description, text, "--start-value"))
        .collect::<Result<Vec<_>, _>>()?;
    let sources = match &args.input_file {
        Some(path) => input_sources(description, &instance, &InputTable::read(path)?)?,
        None => Vec::new(),
    };
    let recorded: Vec<String> = if args.output_variables.is_empty() {
        description
            .variables()
            .iter()
            .filter(|v| v.causality == Causality::Output)
            .map(|v| v.name.clone())
            .collect()
    } else {
        args.output_variables.clone()
    };
    let config = CosimConfig {
        participants: vec![ParticipantConfig {
            name: instance.clone(),
            fmu: fmu.clone(),
            step_s: experiment.step_size_s,
            parameters,
        }],
        connections: Vec::new(),
        sources,
        options: MasterOptions {
            stop_time_s: experiment.stop_time_s,
            record_interval_s: Some(experiment.output_interval_s),
            recorded: Some(
                recorded
                    .iter()
                    .map(|name| format!("{instance}.{name}"))
                    .collect(),
            ),
            call_log: args.log_calls.clone(),
            fmu_logging: args.fmi_logging,
            echo_log: args.fmi_logging,
            signal_faults: Vec::new(),
        },
    };
    let result = Cosimulation::new(config)?.run()?;
    let prefix = format!("{instance}.");
    let names = result
        .recording
        .names()
        .iter()
        .map(|n| n.strip_prefix(&prefix).unwrap_or(n).to_string())
        .collect();
    Ok(Simulation {
        recording: result.recording,
        names,
        outcome: result.outcome,
        stats: result.stats,
        experiment,
    })
}

/// `fmu-tools simulate`: runs the FMU, writes the result (file, or standard output) and the plot, prints a
/// summary on standard error. `Err` when the run could not start or an FMI call failed (after writing what was
/// recorded); an FMU that ends the simulation itself is reported, not an error.
pub fn simulate_command(args: &SimulateArgs) -> Result<(), Box<dyn Error>> {
    let simulation = simulate(args)?;
    let Simulation {
        recording,
        names,
        outcome,
        stats,
        experiment,
    } = &simulation;
    match &args.output_file {
        Some(path) => {
            let mut out = std::io::BufWriter::new(
                std::fs::File::create(path)
                    .map_err(|e| format!("cannot write {}: {e}", path.display()))?,
            );
            crate::report::write_recording_csv_as(recording, names, &mut out)
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        None if args.plot.is_none() => {
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            crate::report::write_recording_csv_as(recording, names, &mut out)?;
            out.flush()?;
        }
        None => {}
    }
    if let Some(path) = &args.plot {
        let text = crate::report::plot_font();
        if let Err(why) = text {
            eprintln!("note: {why}");
        }
        let title = args
            .fmu
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        crate::report::plot_recording(recording, names, &title, text.is_ok(), path)
            .map_err(|e| format!("cannot draw {}: {e}", path.display()))?;
    }
    eprintln!(
        "{}: {outcome}; {} rows to t = {} s (step {} s, output interval {} s, stop {} s), {:.3} ms wall time",
        args.fmu.display(),
        recording.len(),
        stats.simulated_time_s,
        experiment.step_size_s,
        experiment.output_interval_s,
        experiment.stop_time_s,
        stats.wall_time_s * 1e3
    );
    if let Some(path) = &args.log_calls {
        eprintln!("FMI calls logged to {}", path.display());
    }
    if outcome.is_failed() {
        return Err(format!("the simulation failed: {outcome}").into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_interval_is_fmpys() {
        // fmpy 0.3.32: auto_interval(2) = 0.004 (Feedthrough), auto_interval(1) = 0.002 (Resource).
        assert_eq!(auto_interval(2.0), 0.004);
        assert_eq!(auto_interval(1.0), 0.002);
        assert_eq!(auto_interval(10.0), 0.02);
    }
}
