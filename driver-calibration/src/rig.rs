//! The test rig: one experiment is one supervised run of the vehicle FMU through the master (`fmi-host`), from
//! rest in a fresh instance on a flat road, with the interface map's parameters set; the supervisor is the test
//! driver, who reads the speed at every sample and sets the pedals by the experiment's program. Only the
//! variables of the interface map are touched; every value crosses in the FMU's own units, converted here.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use fmi_host::cosim::{
    CosimConfig, Cosimulation, MasterOptions, Outcome, ParticipantConfig, RunResult, Signal,
    SourceConfig, SourceFeed, Supervision, TimeFunction, VariablePath,
};
use fmi_host::fmu::Fmu;
use serde::Serialize;

use crate::interface::Interface;
use crate::program::{Pedals, PhaseMark, PhaseProgram, Sample};
use crate::CalibrationError;

/// The participant name of the vehicle in every run.
const VEHICLE: &str = "vehicle";
const GAS: &str = "gas";
const BRAKE: &str = "brake";
const GRADE: &str = "grade";

/// A pedal the supervisor sets and the master reads, in the vehicle's own units (an `f64` in an atomic, so that
/// the source can be shared with the master's signal table).
#[derive(Debug, Default)]
pub(crate) struct Held(AtomicU64);

impl Held {
    /// A held value starting at `value`.
    pub(crate) fn new(value: f64) -> Self {
        Self(AtomicU64::new(value.to_bits()))
    }

    pub(crate) fn set(&self, value: f64) {
        self.0.store(value.to_bits(), Ordering::Relaxed);
    }
}

impl TimeFunction for Held {
    fn value_at(&self, _time_s: f64) -> f64 {
        f64::from_bits(self.0.load(Ordering::Relaxed))
    }
}

/// One recorded experiment, one entry per sample: the values at the sample instant, the pedals those applied
/// from that instant to the next (working units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Record {
    /// The experiment's name.
    pub name: String,
    /// Sample time \[s\].
    pub sample_time_s: f64,
    /// Accelerator \[%\].
    pub gas_pct: Vec<f64>,
    /// Brake \[%\].
    pub brake_pct: Vec<f64>,
    /// Speed \[m/s\].
    pub speed_mps: Vec<f64>,
    /// The gear output, if connected (as the FMU gives it, rounded to a whole gear).
    pub gear: Option<Vec<i32>>,
    /// Engine or motor speed \[rpm\], if connected.
    pub engine_speed_rpm: Option<Vec<f64>>,
    /// How the program's phases went.
    pub phases: Vec<PhaseMark>,
}

impl Record {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.speed_mps.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.speed_mps.is_empty()
    }

    /// Duration \[s\].
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 * self.sample_time_s
    }

    /// The samples of the phase labelled `label` (the first such phase), if it ran.
    pub fn phase(&self, label: &str) -> Option<std::ops::Range<usize>> {
        self.phases
            .iter()
            .find(|p| p.label == label)
            .map(|p| p.start..p.end.min(self.len()))
    }
}

/// The vehicle FMU and how it is run.
#[derive(Debug, Clone)]
pub struct Rig {
    /// The loaded vehicle FMU.
    pub fmu: Fmu,
    /// Its interface.
    pub interface: Interface,
    /// Sample time of the records and of the test driver's decisions \[s\].
    pub sample_time_s: f64,
    /// The vehicle's communication step \[s\] (divides the sample time).
    pub step_s: f64,
}

impl Rig {
    /// A rig for `fmu` with `interface`, sampling every `sample_time_s`; the communication step is the
    /// model description's default step size when it divides the sample time, else the sample time.
    pub fn new(fmu: Fmu, interface: Interface, sample_time_s: f64) -> Self {
        let step_s = communication_step_s(&fmu, sample_time_s);
        Self {
            fmu,
            interface,
            sample_time_s,
            step_s,
        }
    }

    /// Whole samples in `duration_s`.
    pub fn samples(&self, duration_s: f64) -> usize {
        (duration_s / self.sample_time_s).round().max(0.0) as usize
    }

    /// The co-simulation of one experiment: the vehicle alone, its pedals fed from `gas` and `brake` (which
    /// the supervisor sets), the grade held at 0, the pedals, the speed, the gear and the engine speed
    /// recorded in that order every sample, for at most `limit_s`.
    fn config(&self, gas: &Arc<Held>, brake: &Arc<Held>, limit_s: f64) -> CosimConfig {
        let interface = &self.interface;
        let source = |source: &str, function: Arc<Held>, input: &str| SourceConfig {
            name: source.to_string(),
            signal: Signal::Function {
                name: format!("calibration {source}"),
                function,
            },
            feeds: vec![SourceFeed {
                target: VariablePath::new(VEHICLE, input),
                lookahead_s: 0.0,
            }],
            record_by_default: true,
        };
        let mut sources = vec![
            source(GAS, Arc::clone(gas), &interface.accelerator.variable),
            source(BRAKE, Arc::clone(brake), &interface.brake.variable),
        ];
        if let Some(grade) = &interface.road_grade {
            // Flat road: the grade input held at 0 explicitly, whatever its start value.
            sources.push(SourceConfig {
                name: GRADE.into(),
                signal: Signal::Constant(0.0),
                feeds: vec![SourceFeed {
                    target: VariablePath::new(VEHICLE, &grade.variable),
                    lookahead_s: 0.0,
                }],
                record_by_default: false,
            });
        }
        let path = |variable: &str| format!("{VEHICLE}.{variable}");
        let mut recorded = vec![
            GAS.to_string(),
            BRAKE.to_string(),
            path(&interface.speed.variable),
        ];
        if let Some(gear) = &interface.gear {
            recorded.push(path(&gear.variable));
        }
        if let Some(engine) = &interface.engine_speed {
            recorded.push(path(&engine.variable));
        }
        let samples = self.samples(limit_s).max(1);
        CosimConfig {
            participants: vec![ParticipantConfig {
                name: VEHICLE.into(),
                fmu: self.fmu.clone(),
                step_s: self.step_s,
                parameters: interface.parameters.clone(),
            }],
            connections: Vec::new(),
            sources,
            options: MasterOptions {
                stop_time_s: time_of(samples, self.sample_time_s),
                record_interval_s: Some(self.sample_time_s),
                recorded: Some(recorded),
                ..MasterOptions::default()
            },
        }
    }

    /// Runs `program` from rest for at most `limit_s` and records it as `name`. An FMU that fails or ends the
    /// simulation mid-experiment is an error naming the experiment, the time and the FMU's reason.
    pub fn run(
        &self,
        name: &str,
        program: PhaseProgram,
        limit_s: f64,
    ) -> Result<Record, CalibrationError> {
        let interface = &self.interface;
        let gas = Arc::new(Held::default());
        let brake = Arc::new(Held::default());
        let config = self.config(&gas, &brake, limit_s);
        let failed = |reason: String| CalibrationError::Experiment {
            experiment: name.to_string(),
            reason,
        };
        let cosimulation = Cosimulation::new(config).map_err(|e| failed(e.to_string()))?;
        let mut program = program;
        let mut bad_speed: Option<(f64, f64)> = None;
        let speed = &interface.speed;
        let accelerator = &interface.accelerator;
        let brake_input = &interface.brake;
        let result = cosimulation
            .run_supervised(&mut |time_s, row| {
                let speed_mps = speed.to_working(row[2]);
                if !speed_mps.is_finite() {
                    bad_speed = Some((time_s, row[2]));
                    return Supervision::End;
                }
                match program.next(&Sample { speed_mps }) {
                    Some(Pedals { gas_pct, brake_pct }) => {
                        gas.set(accelerator.from_working(gas_pct));
                        brake.set(brake_input.from_working(brake_pct));
                        Supervision::Continue
                    }
                    None => Supervision::End,
                }
            })
            .map_err(|e| failed(e.to_string()))?;
        if let Some((time_s, value)) = bad_speed {
            return Err(failed(format!(
                "at t = {time_s} s the speed output `{}` is {value}, not a number",
                speed.variable
            )));
        }
        if let Some(reason) = failure(&result) {
            return Err(failed(reason));
        }
        let recording = &result.recording;
        let column = |index: usize| recording.column_at(index).to_vec();
        let rows = recording.len();
        let gas_pct: Vec<f64> = column(0)
            .iter()
            .map(|&v| accelerator.to_working(v))
            .collect();
        let brake_pct: Vec<f64> = column(1)
            .iter()
            .map(|&v| brake_input.to_working(v))
            .collect();
        let speed_mps: Vec<f64> = column(2).iter().map(|&v| speed.to_working(v)).collect();
        let mut next = 3;
        let gear = interface.gear.as_ref().map(|_| {
            let values = column(next);
            next += 1;
            values
                .iter()
                .map(|&g| {
                    if g.is_finite() {
                        g.round().clamp(-1000.0, 1000.0) as i32
                    } else {
                        0
                    }
                })
                .collect()
        });
        let engine_speed_rpm = interface
            .engine_speed
            .as_ref()
            .map(|engine| column(next).iter().map(|&v| engine.to_working(v)).collect());
        Ok(Record {
            name: name.to_string(),
            sample_time_s: self.sample_time_s,
            gas_pct,
            brake_pct,
            speed_mps,
            gear,
            engine_speed_rpm,
            phases: program.finish(rows),
        })
    }
}

/// The vehicle's communication step for decisions every `sample_time_s`: the model description's default
/// step size when it divides the sample time (the step the vehicle's author chose), else the sample time.
pub fn communication_step_s(fmu: &Fmu, sample_time_s: f64) -> f64 {
    let default_step = fmu
        .model_description()
        .default_experiment
        .as_ref()
        .and_then(|d| d.step_size_s)
        .filter(|s| s.is_finite() && *s > 0.0 && *s <= sample_time_s);
    match default_step {
        Some(step) => {
            let parts = (sample_time_s / step).round();
            if parts >= 1.0 && (parts * step - sample_time_s).abs() < 1e-9 * sample_time_s {
                sample_time_s / parts
            } else {
                sample_time_s
            }
        }
        None => sample_time_s,
    }
}

/// Why a run did not go to its end (stopped or failed), with the FMUs' last messages that the outcome does not
/// already quote (a failed call carries what was logged during it); `None` when it completed or its supervisor
/// ended it.
pub(crate) fn failure(result: &RunResult) -> Option<String> {
    match &result.outcome {
        Outcome::Completed | Outcome::Ended { .. } => None,
        Outcome::Stopped { .. } | Outcome::Failed { .. } => {
            let outcome = result.outcome.to_string();
            let messages: Vec<&str> = result
                .messages
                .iter()
                .rev()
                .take(3)
                .map(|m| m.message.as_str())
                .filter(|m| !outcome.contains(m))
                .collect();
            let logged = if messages.is_empty() {
                String::new()
            } else {
                format!(" (the FMU logged: {})", messages.join(" | "))
            };
            Some(format!("{outcome}{logged}"))
        }
    }
}

/// Time of sample `k` \[s\], as the master computes communication points (whole microseconds).
fn time_of(k: usize, sample_time_s: f64) -> f64 {
    let us = (sample_time_s * 1e6).round() as u64;
    (k as u64 * us) as f64 / 1e6
}
