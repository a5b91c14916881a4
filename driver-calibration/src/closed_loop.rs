//! Closed-loop runs: `Driver.fmu` (the shipped one or a calibrated copy) driving a vehicle FMU over a drive
//! cycle through the vehicle's resolved [`Interface`], in the master (`fmi-host`) as the suite runs its
//! scenarios. The base of the controllers' tuning and of a calibrated driver's before/after table
//! ([`drive_table`]).
//!
//! # How the signals cross
//! The driver works in m/s, %, rpm and whole gears, the vehicle in its own units. A signal whose vehicle
//! variable already is in the driver's unit, of a type the master connects, is a connection of the master (on
//! the reference truck every signal is), so that such a run steps exactly as `fmu-tools run` steps the same
//! FMUs. Any other signal crosses through a *relay*: the run's supervisor, called at every tick where an FMU
//! steps, reads the sending variable off the row, converts it and holds it in a source that feeds the
//! receiving input. The supervisor sees a tick's row before anything steps at that tick, so
//! - the vehicle's outputs (speed, gear, engine speed) reach the driver at the instant a connection would
//!   give them;
//! - the driver's pedals reach the vehicle one vehicle step later than a connection would: at a tick where both
//!   step, the driver's new pedals exist only after its step, so the vehicle integrates that one step (10 ms on
//!   a 10 ms vehicle) on the pedals of the driver's previous sample. `fmi-host` has no scaled connection that
//!   would avoid this; [`Exchange::RelayAll`] measures what it costs: on the reference truck with the PID over
//!   the ARB transient's first 120 s, an RMSSE of 0.5589 km/h against 0.5592 km/h connected, the speeds at
//!   most 0.13 km/h apart.
//!
//! The road grade is the cycle's, converted in its source. The driver's `gear` and `engine_speed` inputs keep
//! their start values when the interface leaves those signals unconnected.
//!
//! # What is recorded
//! The rows at the driver's sample times, as the suite records its scenarios (pedal rates are taken per driver
//! sample): the desired speed, the speed in m/s, the driver's pedals in %, the gear (1 without a gear output:
//! one gear, as the calibration counts it) and the grade when the vehicle is given one. The metrics are the
//! suite's: [`MetricSettings`] defaults with the interface's mass and the vehicle's `drag_area`,
//! `rolling_resistance` and `air_density` parameters where it has them; the distance is the speed's integral
//! (an interface has no distance output).

use std::path::Path;
use std::sync::Arc;

use drive_metrics::cycle::DriveCycle;
use drive_metrics::metrics::{MetricSettings, Metrics, Trace};
use fmi_host::cosim::{
    parameter_value, ticks, Connection, CosimConfig, Cosimulation, MasterOptions, ParameterValue,
    ParticipantConfig, Recording, Signal, SourceConfig, SourceFeed, Supervision, TimeFunction,
    VariablePath,
};
use fmi_host::fmu::{Fmu, FmuArchive};
use fmi_host::model_description::{Causality, VariableType};

use crate::interface::{Connected, Interface, InterfaceMap};
use crate::remote::LoopSources;
use crate::rig::{communication_step_s, failure, Held};
use crate::CalibrationError;

mod table;

pub use table::{drive_table, table_markdown, TableRow};

/// The participant names of every run.
const DRIVER: &str = "driver";
const VEHICLE: &str = "vehicle";
/// The driver's inputs and outputs, by this project's names (the driver is always `Driver.fmu`).
const DESIRED_SPEED: &str = "desired_speed";
const DRIVER_SPEED: &str = "speed";
const DRIVER_GEAR: &str = "gear";
const DRIVER_ENGINE_SPEED: &str = "engine_speed";
const DRIVER_ACCELERATOR: &str = "accelerator_pedal";
const DRIVER_BRAKE: &str = "brake_pedal";
/// The recorded columns, in this order; gear and engine speed follow when connected.
const COLUMN_DESIRED: usize = 0;
const COLUMN_SPEED: usize = 1;
const COLUMN_ACCELERATOR: usize = 2;
const COLUMN_BRAKE: usize = 3;
/// Microseconds per second, as the master counts time.
const MICROS_PER_S: f64 = ticks::MICROS_PER_S as f64;

/// One way to run the driver: a name for tables and messages, and the parameters set on `Driver.fmu` before
/// initialization, the controller among them.
#[derive(Debug, Clone, PartialEq)]
pub struct DriverSetup {
    /// The run's name (`pid`, `pi_ff_human`).
    pub name: String,
    /// Parameters, set in this order (a later value of a name wins).
    pub parameters: Vec<(String, ParameterValue)>,
}

impl DriverSetup {
    /// The controller `item` (`pid`, `pi_ff`, `mpc`) with the driver's defaults, named after it.
    pub fn controller(item: &str) -> Self {
        Self {
            name: item.to_string(),
            parameters: vec![("controller".into(), ParameterValue::Text(item.to_string()))],
        }
    }

    /// `self` with `name = value` set after its parameters (`human_limits = true` on `pi_ff` is the suite's
    /// `pi_ff_human`).
    pub fn with(mut self, name: &str, value: ParameterValue) -> Self {
        self.parameters.push((name.to_string(), value));
        self
    }

    /// `self` under another name.
    pub fn named(mut self, name: &str) -> Self {
        self.name = name.to_string();
        self
    }
}

/// A drive cycle and how much of it is driven.
#[derive(Debug, Clone)]
pub struct CycleSpan {
    /// The cycle: desired speed \[m/s\] and grade over time.
    pub cycle: Arc<DriveCycle>,
    /// Simulated time from t = 0 \[s\]; `None`: to the cycle's end.
    pub duration_s: Option<f64>,
}

impl CycleSpan {
    /// The whole cycle.
    pub fn whole(cycle: Arc<DriveCycle>) -> Self {
        Self {
            cycle,
            duration_s: None,
        }
    }

    /// The first `duration_s` of the cycle (short runs for tests and searches).
    pub fn first(cycle: Arc<DriveCycle>, duration_s: f64) -> Self {
        Self {
            cycle,
            duration_s: Some(duration_s),
        }
    }

    /// Where the run ends \[s\].
    fn end_s(&self) -> f64 {
        self.duration_s.unwrap_or_else(|| self.cycle.end_s())
    }
}

/// How the signals cross between the two FMUs (see the module documentation).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum Exchange {
    /// A connection of the master where the vehicle's variable is in the driver's unit and type, else the
    /// relay.
    #[default]
    ConnectWherePossible,
    /// Every signal through the relay: to measure what the relay's one-step delay of the pedals costs.
    RelayAll,
}

/// A driver and a vehicle with its interface: everything a run needs but the cycle and the driver's setup.
#[derive(Debug, Clone)]
pub struct ClosedLoop {
    /// `Driver.fmu`, loaded.
    pub driver: Fmu,
    /// The driver's file name, for messages.
    pub driver_name: String,
    /// The vehicle FMU, loaded.
    pub vehicle: Fmu,
    /// What of the vehicle is connected, in which units, with which parameters.
    pub interface: Interface,
    /// How the signals cross.
    pub exchange: Exchange,
    /// The files the closed loop was made of, for a run on another machine (`--dask`); `None`: here only.
    pub sources: Option<LoopSources>,
}

/// One closed-loop run's results.
#[derive(Debug, Clone)]
pub struct ClosedLoopRun {
    /// What ran, as its errors name it.
    pub label: String,
    /// The recording at the driver's sample times, in the driver's units.
    pub trace: Trace,
    /// The suite's metrics of the trace, with the wall time.
    pub metrics: Metrics,
    /// Wall time of the run, instantiation to freeing \[s\].
    pub wall_time_s: f64,
    /// The driver's step: its sample time \[s\].
    pub driver_step_s: f64,
    /// The vehicle's communication step \[s\].
    pub vehicle_step_s: f64,
    /// The signals that crossed through the relay, as `speed (vehicle_speed_kmh km/h)`: the driver's variable,
    /// the vehicle's and its unit; the rest were connections of the master.
    pub relayed: Vec<String>,
}

/// A signal the supervisor carries: read off a recorded column at every tick, converted, held for the input
/// it feeds.
struct Relay {
    column: usize,
    /// Receiving units per sending unit.
    factor: f64,
    /// Rounded to a whole number (a gear).
    whole: bool,
    held: Arc<Held>,
}

/// A run resolved: the master's configuration, the relays, the steps.
struct Plan {
    config: CosimConfig,
    relays: Vec<Relay>,
    relayed: Vec<String>,
    driver_step_us: u64,
    vehicle_step_s: f64,
    settings: MetricSettings,
}

/// A drive cycle's desired speed \[m/s\].
struct CycleSpeed(Arc<DriveCycle>);

impl TimeFunction for CycleSpeed {
    fn value_at(&self, time_s: f64) -> f64 {
        self.0.speed_at(time_s)
    }
}

/// A drive cycle's grade in the vehicle's unit of grade.
struct CycleGrade {
    cycle: Arc<DriveCycle>,
    /// Fraction per unit of the vehicle's input.
    to_working: f64,
}

impl TimeFunction for CycleGrade {
    fn value_at(&self, time_s: f64) -> f64 {
        self.cycle.grade_at(time_s) / self.to_working
    }
}

impl ClosedLoop {
    /// A closed loop of `driver` (named `driver_name` in messages) and `vehicle` through `interface`,
    /// connecting where it can.
    pub fn new(driver: Fmu, driver_name: &str, vehicle: Fmu, interface: Interface) -> Self {
        Self {
            driver,
            driver_name: driver_name.to_string(),
            vehicle,
            interface,
            exchange: Exchange::default(),
            sources: None,
        }
    }

    /// `self`, runnable on Dask workers from `sources`.
    pub fn with_sources(mut self, sources: LoopSources) -> Self {
        self.sources = Some(sources);
        self
    }

    /// Opens and loads both FMUs and resolves `map` against the vehicle.
    pub fn open(
        driver_fmu: &Path,
        vehicle_fmu: &Path,
        map: &InterfaceMap,
    ) -> Result<Self, CalibrationError> {
        let load = |path: &Path| {
            FmuArchive::open(path)
                .and_then(FmuArchive::load)
                .map_err(|e| CalibrationError::Fmu(format!("{}: {e}", path.display())))
        };
        let driver = load(driver_fmu)?;
        let vehicle = load(vehicle_fmu)?;
        let interface = map.resolve(vehicle.model_description())?;
        let name = driver_fmu.file_name().map_or_else(
            || driver_fmu.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Self::new(driver, &name, vehicle, interface))
    }

    /// How a run is named in messages: driver, vehicle, cycle and span, setup.
    pub fn label(&self, span: &CycleSpan, setup: &DriverSetup) -> String {
        let span_text = match span.duration_s {
            Some(duration_s) => format!(" (first {duration_s} s)"),
            None => String::new(),
        };
        format!(
            "closed loop: {} driving {} on {}{span_text} with {}",
            self.driver_name, self.interface.model_name, span.cycle.name, setup.name
        )
    }

    /// Drives `span` with the driver set up as `setup`. An FMU that fails or ends the run early, a speed that
    /// is not a number, a trace without metrics: an error naming the run and, for an FMU, its messages.
    pub fn run(
        &self,
        span: &CycleSpan,
        setup: &DriverSetup,
    ) -> Result<ClosedLoopRun, CalibrationError> {
        let label = self.label(span, setup);
        let failed = |reason: String| CalibrationError::Experiment {
            experiment: label.clone(),
            reason,
        };
        let plan = self.plan(span, setup).map_err(failed)?;
        let Plan {
            config,
            relays,
            relayed,
            driver_step_us,
            vehicle_step_s,
            settings,
        } = plan;
        let cosimulation = Cosimulation::new(config).map_err(|e| failed(e.to_string()))?;
        let mut bad_speed: Option<(f64, f64)> = None;
        let result = cosimulation
            .run_supervised(&mut |time_s, row| {
                let speed = row[COLUMN_SPEED];
                if !speed.is_finite() {
                    bad_speed = Some((time_s, speed));
                    return Supervision::End;
                }
                for relay in &relays {
                    let value = row[relay.column] * relay.factor;
                    relay
                        .held
                        .set(if relay.whole { value.round() } else { value });
                }
                Supervision::Continue
            })
            .map_err(|e| failed(e.to_string()))?;
        if let Some((time_s, value)) = bad_speed {
            return Err(failed(format!(
                "at t = {time_s} s the speed output `{}` is {value}, not a number",
                self.interface.speed.variable
            )));
        }
        if let Some(reason) = failure(&result) {
            return Err(failed(reason));
        }
        let trace = trace_of(
            &result.recording,
            &self.interface,
            &span.cycle,
            driver_step_us,
        );
        let mut metrics =
            Metrics::compute(&trace, &settings).map_err(|e| failed(format!("no metrics: {e}")))?;
        metrics.set_wall_time(result.stats.wall_time_s);
        Ok(ClosedLoopRun {
            label,
            trace,
            metrics,
            wall_time_s: result.stats.wall_time_s,
            driver_step_s: driver_step_us as f64 / MICROS_PER_S,
            vehicle_step_s,
            relayed,
        })
    }

    /// Resolves a run: the participants with their parameters and steps, the desired speed with its preview,
    /// the grade, each signal as a connection or a relay, what is recorded, the stop time.
    fn plan(&self, span: &CycleSpan, setup: &DriverSetup) -> Result<Plan, String> {
        let interface = &self.interface;
        let driver = ParticipantConfig {
            name: DRIVER.into(),
            fmu: self.driver.clone(),
            step_s: 0.0,
            parameters: setup.parameters.clone(),
        };
        let driver_step_s = parameter_value(&driver, "sample_time")
            .filter(|s| s.is_finite() && *s > 0.0)
            .ok_or_else(|| format!("{} has no positive `sample_time`", self.driver_name))?;
        let driver_step_us = ticks::to_micros(driver_step_s, "the driver's sample time")
            .map_err(|e| e.to_string())?;
        let vehicle_step_s = communication_step_s(&self.vehicle, driver_step_s);
        let vehicle_step_us = ticks::to_micros(vehicle_step_s, "the vehicle's communication step")
            .map_err(|e| e.to_string())?;
        let stop_us = stop_us(span, driver_step_us)?;
        let vehicle = ParticipantConfig {
            name: VEHICLE.into(),
            fmu: self.vehicle.clone(),
            step_s: vehicle_step_s,
            parameters: interface.parameters.clone(),
        };
        let mut sources = vec![self.desired_speed_source(&driver, &span.cycle)?];
        if let Some(grade) = &interface.road_grade {
            sources.push(grade_source(grade, &span.cycle));
        }
        let path = |variable: &str| format!("{VEHICLE}.{variable}");
        let mut recorded = vec![
            DESIRED_SPEED.to_string(),
            path(&interface.speed.variable),
            format!("{DRIVER}.{DRIVER_ACCELERATOR}"),
            format!("{DRIVER}.{DRIVER_BRAKE}"),
        ];
        let mut links = vec![
            self.link(&interface.speed, true, DRIVER_SPEED, COLUMN_SPEED),
            self.link(
                &interface.accelerator,
                false,
                DRIVER_ACCELERATOR,
                COLUMN_ACCELERATOR,
            ),
            self.link(&interface.brake, false, DRIVER_BRAKE, COLUMN_BRAKE),
        ];
        for (signal, input) in [
            (&interface.gear, DRIVER_GEAR),
            (&interface.engine_speed, DRIVER_ENGINE_SPEED),
        ] {
            if let Some(connected) = signal {
                links.push(self.link(connected, true, input, recorded.len()));
                recorded.push(path(&connected.variable));
            }
        }
        let (mut connections, mut relays, mut relayed) = (Vec::new(), Vec::new(), Vec::new());
        for link in links {
            match link {
                Link::Connection(connection) => connections.push(connection),
                Link::Relay {
                    relay,
                    source,
                    signal,
                } => {
                    relays.push(relay);
                    sources.push(source);
                    relayed.push(signal);
                }
            }
        }
        let settings = metric_settings(interface, &vehicle);
        let record_us = ticks::gcd(driver_step_us, vehicle_step_us);
        Ok(Plan {
            config: CosimConfig {
                participants: vec![
                    ParticipantConfig {
                        step_s: driver_step_s,
                        ..driver
                    },
                    vehicle,
                ],
                connections,
                sources,
                options: MasterOptions {
                    stop_time_s: stop_us as f64 / MICROS_PER_S,
                    // Every tick where an FMU steps, for the relays; the trace keeps the driver's samples.
                    record_interval_s: Some(record_us as f64 / MICROS_PER_S),
                    recorded: Some(recorded),
                    ..MasterOptions::default()
                },
            },
            relays,
            relayed,
            driver_step_us,
            vehicle_step_s,
            settings,
        })
    }

    /// The desired speed into `desired_speed` and each `desired_speed_ahead_k` at `k x preview_step` ahead, as
    /// the suite's scenarios feed it.
    fn desired_speed_source(
        &self,
        driver: &ParticipantConfig,
        cycle: &Arc<DriveCycle>,
    ) -> Result<SourceConfig, String> {
        let description = self.driver.model_description();
        let is_input = |name: &str| {
            description
                .variable(name)
                .is_some_and(|v| v.causality == Causality::Input)
        };
        let ahead = |k: usize| format!("{DESIRED_SPEED}_ahead_{k}");
        let mut feeds = vec![feed(DRIVER, DESIRED_SPEED)];
        if is_input(&ahead(1)) {
            let preview_step_s = parameter_value(driver, "preview_step")
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    format!(
                        "{} has preview inputs but no positive `preview_step`",
                        self.driver_name
                    )
                })?;
            let mut k = 1;
            while is_input(&ahead(k)) {
                feeds.push(SourceFeed {
                    target: VariablePath::new(DRIVER, ahead(k)),
                    lookahead_s: k as f64 * preview_step_s,
                });
                k += 1;
            }
        }
        Ok(SourceConfig {
            name: DESIRED_SPEED.into(),
            signal: Signal::Function {
                name: format!("{} speed", cycle.name),
                function: Arc::new(CycleSpeed(Arc::clone(cycle))),
            },
            feeds,
            record_by_default: true,
        })
    }

    /// How one signal crosses: `vehicle_output` says whether the vehicle sends it (to the driver's
    /// `driver_variable`) or receives it (from it); `column` is the recorded column of the sender.
    fn link(
        &self,
        connected: &Connected,
        vehicle_output: bool,
        driver_variable: &str,
        column: usize,
    ) -> Link {
        let (from, to) = if vehicle_output {
            (
                VariablePath::new(VEHICLE, &connected.variable),
                VariablePath::new(DRIVER, driver_variable),
            )
        } else {
            (
                VariablePath::new(DRIVER, driver_variable),
                VariablePath::new(VEHICLE, &connected.variable),
            )
        };
        let (sender, receiver) = if vehicle_output {
            (&self.vehicle, &self.driver)
        } else {
            (&self.driver, &self.vehicle)
        };
        let output_type = sender
            .model_description()
            .variable(&from.variable)
            .map(|v| v.variable_type());
        let input = receiver.model_description().variable(&to.variable);
        let input_type = input.map(|v| v.variable_type());
        // The master connects Real to Real and Integer to Integer or Real, unconverted.
        let connectable = connected.to_working == 1.0
            && matches!(
                (output_type, input_type),
                (Some(VariableType::Real), Some(VariableType::Real))
                    | (
                        Some(VariableType::Integer),
                        Some(VariableType::Integer | VariableType::Real)
                    )
            );
        if connectable && self.exchange == Exchange::ConnectWherePossible {
            return Link::Connection(Connection { from, to });
        }
        // The input starts from its start value, as a connected input does until the first step.
        let start = input
            .and_then(|v| v.start_text())
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.is_finite())
            .unwrap_or(0.0);
        let held = Arc::new(Held::new(start));
        let name = format!("relay {from} -> {to}");
        Link::Relay {
            relay: Relay {
                column,
                factor: if vehicle_output {
                    connected.to_working
                } else {
                    1.0 / connected.to_working
                },
                whole: input_type == Some(VariableType::Integer),
                held: Arc::clone(&held),
            },
            source: SourceConfig {
                name: name.clone(),
                signal: Signal::Function {
                    name,
                    function: held,
                },
                feeds: vec![SourceFeed {
                    target: to,
                    lookahead_s: 0.0,
                }],
                record_by_default: false,
            },
            signal: format!(
                "{driver_variable} ({} {})",
                connected.variable, connected.unit
            ),
        }
    }
}

/// One signal as a connection of the master or a relay with its source.
enum Link {
    Connection(Connection),
    Relay {
        relay: Relay,
        source: SourceConfig,
        signal: String,
    },
}

/// The end of a run over `span` \[µs\]: the driver's last whole sample in it, so that the trace ends on one.
fn stop_us(span: &CycleSpan, driver_step_us: u64) -> Result<u64, String> {
    let samples = (span.end_s() * MICROS_PER_S / driver_step_us as f64 + 1e-6).floor();
    if (1.0..1e12).contains(&samples) {
        Ok(samples as u64 * driver_step_us)
    } else {
        Err(format!(
            "the span's end {} s is not after the driver's first sample ({} s)",
            span.end_s(),
            driver_step_us as f64 / MICROS_PER_S
        ))
    }
}

/// The cycle's grade into the vehicle's grade input, in its unit.
fn grade_source(grade: &Connected, cycle: &Arc<DriveCycle>) -> SourceConfig {
    SourceConfig {
        name: "road grade".into(),
        signal: Signal::Function {
            name: format!("{} grade", cycle.name),
            function: Arc::new(CycleGrade {
                cycle: Arc::clone(cycle),
                to_working: grade.to_working,
            }),
        },
        feeds: vec![feed(VEHICLE, &grade.variable)],
        record_by_default: false,
    }
}

fn feed(participant: &str, variable: &str) -> SourceFeed {
    SourceFeed {
        target: VariablePath::new(participant, variable),
        lookahead_s: 0.0,
    }
}

/// The suite's metric settings for this vehicle: the defaults with the interface's mass and the vehicle's
/// `drag_area`, `rolling_resistance` and `air_density` parameters, where it has them, as the run sets them.
fn metric_settings(interface: &Interface, vehicle: &ParticipantConfig) -> MetricSettings {
    let mut settings = MetricSettings::default();
    if let Some(kg) = interface.mass.kg {
        settings.vehicle_mass_kg = kg;
    }
    let parameter = |name: &str| {
        vehicle
            .fmu
            .model_description()
            .variable(name)
            .filter(|v| v.causality == Causality::Parameter)
            .and_then(|_| parameter_value(vehicle, name))
    };
    if let Some(area) = parameter("drag_area") {
        settings.drag_area_m2 = area;
    }
    if let Some(crr) = parameter("rolling_resistance") {
        settings.rolling_resistance = crr;
    }
    if let Some(rho) = parameter("air_density") {
        settings.air_density_kg_m3 = rho;
    }
    settings
}

/// The trace of a recording: the rows at the driver's sample times, in the driver's units.
fn trace_of(
    recording: &Recording,
    interface: &Interface,
    cycle: &DriveCycle,
    driver_step_us: u64,
) -> Trace {
    let on_sample = |t: f64| ((t * MICROS_PER_S).round() as u64).is_multiple_of(driver_step_us);
    let rows: Vec<usize> = (0..recording.len())
        .filter(|&i| on_sample(recording.time_s()[i]))
        .collect();
    let column = |index: usize, factor: f64| -> Vec<f64> {
        let values = recording.column_at(index);
        rows.iter().map(|&i| values[i] * factor).collect()
    };
    let time_s: Vec<f64> = rows.iter().map(|&i| recording.time_s()[i]).collect();
    let gear = match &interface.gear {
        // The gear column follows the four fixed ones.
        Some(_) => column(COLUMN_BRAKE + 1, 1.0)
            .into_iter()
            .map(f64::round)
            .collect(),
        None => vec![1.0; rows.len()],
    };
    // The grade the vehicle was given; without a grade input its road is flat, as the metrics read no grade.
    let grade = interface
        .road_grade
        .as_ref()
        .map(|_| time_s.iter().map(|&t| cycle.grade_at(t)).collect());
    Trace {
        desired_speed_mps: column(COLUMN_DESIRED, 1.0),
        speed_mps: column(COLUMN_SPEED, interface.speed.to_working),
        accelerator_pct: column(COLUMN_ACCELERATOR, 1.0),
        brake_pct: column(COLUMN_BRAKE, 1.0),
        gear,
        distance_m: None,
        grade,
        time_s,
    }
}
