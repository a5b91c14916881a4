//! Running a set-up co-simulation: instantiation and initialization, the stepping loop, the recording of rows,
//! and the end (termination, the FMUs' messages, the run's figures).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use crate::cosim::config::TypedValue;
use crate::cosim::signal::Signal;
use crate::cosim::ticks::{is_due, tick_time_s, MICROS_PER_S};
use crate::cosim::CosimError;
use crate::fmu::{FmiError, Instance, InstanceOptions, LogRecord, Status};

use super::{
    Column, Cosimulation, DiscreteFeed, InputBuffers, Outcome, OutputCache, Plan, RealFeed,
    RunResult, RunStats, Supervision,
};

/// A supervisor: called with a record tick's time \[s\] and the row's values.
type SupervisorFn<'a> = dyn FnMut(f64, &[f64]) -> Supervision + 'a;

impl Cosimulation {
    /// Instantiates and initializes every participant, steps to the stop time, terminates and frees them.
    /// Returns `Err` only when the run could not start (instantiation, parameters, initialization, the call
    /// log file); a failure or an FMU-ended simulation while stepping gives `Ok` with the results so far
    /// and the [`Outcome`].
    pub fn run(self) -> Result<RunResult, CosimError> {
        self.run_with_progress(&mut |_| {})
    }

    /// [`Self::run`], calling `progress` with the simulated time \[s\] about once per simulated second.
    pub fn run_with_progress(self, progress: &mut dyn FnMut(f64)) -> Result<RunResult, CosimError> {
        self.run_inner(progress, None)
    }

    /// [`Self::run`] under a supervisor: at every record tick, before the row is recorded and before anything
    /// steps at that tick, `supervisor` is called with the tick's time \[s\] and the values of the recorded
    /// columns in [`Self::recorded_names`] order (outputs as the cache holds them, sources at that time; a
    /// string column shows NaN). It may change what a [`crate::cosim::Signal::Function`] source gives from
    /// then on (a test driver that reacts to the outputs: the inputs of the steps at this tick see the
    /// change) and may end the run ([`Supervision::End`]: the row is recorded and the run ends with
    /// [`Outcome::Ended`]).
    pub fn run_supervised(
        self,
        supervisor: &mut dyn FnMut(f64, &[f64]) -> Supervision,
    ) -> Result<RunResult, CosimError> {
        self.run_inner(&mut |_| {}, Some(supervisor))
    }

    fn run_inner(
        mut self,
        progress: &mut dyn FnMut(f64),
        supervisor: Option<&mut SupervisorFn<'_>>,
    ) -> Result<RunResult, CosimError> {
        let started = Instant::now();
        let call_log = match &self.config.options.call_log {
            Some(path) => Some(Arc::new(Mutex::new(BufWriter::new(
                File::create(path).map_err(|source| CosimError::CallLog {
                    path: path.clone(),
                    source,
                })?,
            )))),
            None => None,
        };
        let stop_time_s = self.config.options.stop_time_s;
        let mut instances: Vec<Instance> = Vec::with_capacity(self.plans.len());
        let setup = self.start_instances(&mut instances, call_log.as_ref(), stop_time_s);
        if let Err(error) = setup {
            drop(instances);
            flush_call_log(call_log.as_ref());
            return Err(error);
        }

        let loop_started = Instant::now();
        let mut counters = Counters::default();
        let (outcome, reached_tick, failed, last_valid_s) =
            self.step_loop(&mut instances, &mut counters, progress, supervisor);
        let loop_wall_time_s = loop_started.elapsed().as_secs_f64();

        let mut outcome = outcome;
        for (index, instance) in instances.iter_mut().enumerate() {
            if Some(index) == failed {
                // After fmi2Error only freeing (or reset) is sensible; after fmi2Fatal not even that.
                continue;
            }
            if let Err(error) = instance.terminate() {
                if outcome.is_completed() {
                    outcome = Outcome::Failed {
                        participant: self.plans[index].name.clone(),
                        time_s: tick_time_s(reached_tick, self.base_tick_us),
                        error: error.to_string(),
                    };
                }
            }
        }
        let mut messages = Vec::new();
        for instance in &instances {
            let dropped = instance.dropped_log_records();
            if dropped > 0 {
                messages.push(LogRecord {
                    instance_name: instance.name().to_string(),
                    status: Status::Warning,
                    category: "fmu-tools".to_string(),
                    message: format!(
                        "{dropped} older messages of this instance were dropped (at most {} are kept)",
                        crate::fmu::MAX_KEPT_RECORDS
                    ),
                });
            }
            messages.extend(instance.log_records());
        }
        drop(instances);
        flush_call_log(call_log.as_ref());

        let simulated_time_s = last_valid_s
            .unwrap_or(0.0)
            .max(tick_time_s(reached_tick, self.base_tick_us));
        let wall_time_s = started.elapsed().as_secs_f64();
        let per_s = |count: u64| {
            if simulated_time_s > 0.0 {
                count as f64 / simulated_time_s
            } else {
                0.0
            }
        };
        let stats = RunStats {
            simulated_time_s,
            base_tick_s: self.base_tick_us as f64 / MICROS_PER_S as f64,
            wall_time_s,
            loop_wall_time_s,
            real_time_factor: if wall_time_s > 0.0 {
                simulated_time_s / wall_time_s
            } else {
                f64::INFINITY
            },
            do_steps: counters.do_steps,
            reads: counters.reads,
            writes: counters.writes,
            reads_per_s: per_s(counters.reads),
            writes_per_s: per_s(counters.writes),
            exchanged_per_s: per_s(counters.exchanged_reads + counters.writes),
            warnings: counters.warnings,
        };
        Ok(RunResult {
            recording: self.recording,
            outcome,
            stats,
            messages,
        })
    }

    /// Instantiation and initialization of every participant, in order: fmi2Instantiate,
    /// fmi2SetupExperiment(0, stop), the parameters, fmi2EnterInitializationMode, the inputs fed by sources
    /// (their values at t = 0), fmi2ExitInitializationMode; then the initial outputs of all are read into the
    /// cache.
    fn start_instances(
        &mut self,
        instances: &mut Vec<Instance>,
        call_log: Option<&Arc<Mutex<BufWriter<File>>>>,
        stop_time_s: f64,
    ) -> Result<(), CosimError> {
        let options = &self.config.options;
        for plan in &self.plans {
            let participant = &self.config.participants[plan.config_index];
            let call_logger = call_log.map(|file| {
                let file = Arc::clone(file);
                let name = plan.name.clone();
                Box::new(move |line: &str| {
                    let mut file = file.lock().unwrap_or_else(PoisonError::into_inner);
                    // A call log that cannot be written must not stop the simulation; the flush at the
                    // end reports a broken file.
                    let _ = writeln!(file, "[{name}] {line}");
                }) as crate::fmu::CallLogger
            });
            let mut instance = participant
                .fmu
                .instantiate_with(
                    &plan.name,
                    InstanceOptions {
                        visible: false,
                        logging_on: options.fmu_logging,
                        echo_log: options.echo_log,
                        call_logger,
                    },
                )
                .map_err(|source| CosimError::Instantiate {
                    participant: plan.name.clone(),
                    source: Box::new(source),
                })?;
            let fmi = |phase: &'static str| {
                let name = plan.name.clone();
                move |source: FmiError| CosimError::Initialization {
                    participant: name,
                    phase,
                    source,
                }
            };
            instance
                .setup_experiment(None, 0.0, Some(stop_time_s))
                .map_err(fmi("fmi2SetupExperiment"))?;
            for parameter in &plan.parameters {
                let vr = [parameter.value_reference];
                let result = match &parameter.value {
                    TypedValue::Real(v) => instance.set_real(&vr, &[*v]),
                    TypedValue::Integer(v) => instance.set_integer(&vr, &[*v]),
                    TypedValue::Boolean(v) => instance.set_boolean(&vr, &[*v]),
                    TypedValue::Text(v) => instance.set_string(&vr, &[v.as_str()]),
                };
                result.map_err(|source| CosimError::SetParameter {
                    participant: plan.name.clone(),
                    name: parameter.name.clone(),
                    source,
                })?;
            }
            instance
                .enter_initialization_mode()
                .map_err(fmi("fmi2EnterInitializationMode"))?;
            set_source_inputs_at_start(&mut instance, &plan.inputs, &self.signals)
                .map_err(fmi("setting the inputs fed by sources"))?;
            instance
                .exit_initialization_mode()
                .map_err(fmi("fmi2ExitInitializationMode"))?;
            instances.push(instance);
        }
        for (instance, cache) in instances.iter_mut().zip(&mut self.caches) {
            read_outputs(instance, cache).map_err(|source| CosimError::Initialization {
                participant: instance.name().to_string(),
                phase: "reading the initial outputs",
                source,
            })?;
        }
        Ok(())
    }

    /// Records the row of `tick` from the sources and the output cache.
    fn record(&mut self, tick: u64) {
        self.record_at(tick_time_s(tick, self.base_tick_us));
    }

    /// Records a row at `time_s` from the sources and the output cache.
    fn record_at(&mut self, time_s: f64) {
        self.recording.push_time(time_s);
        for (index, column) in self.columns.iter().enumerate() {
            let value = match *column {
                Column::Source(source) => self.signals[source].value_at(time_s),
                Column::Real(slot) => self.caches[slot.participant].real[slot.index],
                Column::Integer(slot) => {
                    f64::from(self.caches[slot.participant].integer[slot.index])
                }
                Column::Boolean(slot) => {
                    if self.caches[slot.participant].boolean[slot.index] {
                        1.0
                    } else {
                        0.0
                    }
                }
                Column::String(slot) => {
                    let text = &self.caches[slot.participant].string[slot.index];
                    self.recording.push_text(index, text);
                    continue;
                }
            };
            self.recording.push(index, value);
        }
    }

    /// Fills the supervisor's view of the row of `time_s` (what [`Self::record`] would record now; a string
    /// column, which has no number, shows NaN).
    fn observe(&mut self, time_s: f64) {
        for (index, column) in self.columns.iter().enumerate() {
            self.observed[index] = match *column {
                Column::Source(source) => self.signals[source].value_at(time_s),
                Column::Real(slot) => self.caches[slot.participant].real[slot.index],
                Column::Integer(slot) => {
                    f64::from(self.caches[slot.participant].integer[slot.index])
                }
                Column::Boolean(slot) => {
                    if self.caches[slot.participant].boolean[slot.index] {
                        1.0
                    } else {
                        0.0
                    }
                }
                Column::String(_) => f64::NAN,
            };
        }
    }

    /// The loop proper. Returns the outcome, the tick reached, the participant that failed (whose
    /// instance must not be terminated), and the last successful time of an FMU that ended the simulation
    /// within its step (a row is recorded there).
    fn step_loop(
        &mut self,
        instances: &mut [Instance],
        counters: &mut Counters,
        progress: &mut dyn FnMut(f64),
        mut supervisor: Option<&mut SupervisorFn<'_>>,
    ) -> (Outcome, u64, Option<usize>, Option<f64>) {
        let base_us = self.base_tick_us;
        let mut next_progress_us = MICROS_PER_S;
        let mut tick = 0;
        loop {
            if is_due(tick, self.record_period_ticks) || tick == self.stop_tick {
                if let Some(supervisor) = supervisor.as_mut() {
                    let time_s = tick_time_s(tick, base_us);
                    self.observe(time_s);
                    let decision = supervisor(time_s, &self.observed);
                    if decision == Supervision::End && tick != self.stop_tick {
                        self.record(tick);
                        return (Outcome::Ended { time_s }, tick, None, None);
                    }
                }
                self.record(tick);
            }
            if tick == self.stop_tick {
                return (Outcome::Completed, tick, None, None);
            }
            let time_s = tick_time_s(tick, base_us);
            for (index, instance) in instances.iter_mut().enumerate() {
                let period = self.plans[index].period_ticks;
                if !is_due(tick, period) {
                    continue;
                }
                let step_ticks = period.min(self.stop_tick - tick);
                let step_s = (step_ticks * base_us) as f64 / MICROS_PER_S as f64;
                let stop = step_participant(
                    &mut self.plans[index],
                    index,
                    &mut self.caches,
                    &self.signals,
                    instance,
                    time_s,
                    step_s,
                    counters,
                );
                if let Err(Stop {
                    outcome,
                    last_valid_s,
                }) = stop
                {
                    let failed = outcome.is_failed().then_some(index);
                    // The state the FMU reached within the step it did not complete, as fmpy and fmusim
                    // record it; a time the rows already cover adds nothing.
                    let recorded_up_to = self.recording.time_s().last().copied();
                    let last_valid_s =
                        last_valid_s.filter(|&t| recorded_up_to.is_none_or(|last| t > last));
                    if let Some(time_s) = last_valid_s {
                        self.record_at(time_s);
                    }
                    return (outcome, tick, failed, last_valid_s);
                }
            }
            // The next tick at which anything happens: a participant's communication point, a record tick
            // or the stop time.
            let mut next = self
                .stop_tick
                .min(next_multiple(tick, self.record_period_ticks));
            for plan in &self.plans {
                next = next.min(next_multiple(tick, plan.period_ticks));
            }
            tick = next;
            let now_us = tick * base_us;
            if now_us >= next_progress_us {
                progress(now_us as f64 / MICROS_PER_S as f64);
                next_progress_us = (now_us / MICROS_PER_S + 1) * MICROS_PER_S;
            }
        }
    }
}

/// Counts kept while stepping.
#[derive(Debug, Default)]
struct Counters {
    do_steps: u64,
    reads: u64,
    exchanged_reads: u64,
    writes: u64,
    warnings: u64,
}
/// The first multiple of `period` after `tick`.
fn next_multiple(tick: u64, period: u64) -> u64 {
    (tick / period + 1) * period
}

/// Why stepping stopped: the outcome, and for an FMU that ended the simulation, the time up to which its last
/// step succeeded (`fmi2LastSuccessfulTime`), its outputs read into the cache.
struct Stop {
    outcome: Outcome,
    last_valid_s: Option<f64>,
}

impl From<Outcome> for Stop {
    fn from(outcome: Outcome) -> Self {
        Self {
            outcome,
            last_valid_s: None,
        }
    }
}

/// Sets the inputs of a participant in initialization mode that sources feed, to their values at t = 0 (without
/// signal faults, which act on what the FMU receives at communication points), so that the outputs read after
/// initialization, the first recorded row, are those of these inputs. Inputs fed by connections keep their
/// start values: the FMU that feeds them may not be initialized yet.
fn set_source_inputs_at_start(
    instance: &mut Instance,
    inputs: &InputBuffers,
    signals: &[Signal],
) -> Result<(), FmiError> {
    let (mut vrs, mut values) = (Vec::new(), Vec::new());
    for (&vr, feed) in inputs.real_vrs.iter().zip(&inputs.real_feeds) {
        if let RealFeed::Source {
            source,
            lookahead_s,
        } = *feed
        {
            vrs.push(vr);
            values.push(signals[source].value_at(lookahead_s));
        }
    }
    if !vrs.is_empty() {
        instance.set_real(&vrs, &values)?;
    }
    let (mut vrs, mut values) = (Vec::new(), Vec::new());
    for (&vr, feed) in inputs.integer_vrs.iter().zip(&inputs.integer_feeds) {
        if let DiscreteFeed::Source(source) = *feed {
            vrs.push(vr);
            values.push(signals[source].value_at(0.0) as i32);
        }
    }
    if !vrs.is_empty() {
        instance.set_integer(&vrs, &values)?;
    }
    let (mut vrs, mut values) = (Vec::new(), Vec::new());
    for (&vr, feed) in inputs.boolean_vrs.iter().zip(&inputs.boolean_feeds) {
        if let DiscreteFeed::Source(source) = *feed {
            vrs.push(vr);
            values.push(signals[source].value_at(0.0) != 0.0);
        }
    }
    if !vrs.is_empty() {
        instance.set_boolean(&vrs, &values)?;
    }
    Ok(())
}

/// Fills the input buffers from the output cache and the sources at `time_s`.
fn fill_inputs(inputs: &mut InputBuffers, caches: &[OutputCache], signals: &[Signal], time_s: f64) {
    for ((value, feed), fault) in inputs
        .real
        .iter_mut()
        .zip(&inputs.real_feeds)
        .zip(&mut inputs.real_faults)
    {
        *value = match *feed {
            RealFeed::Real(slot) => caches[slot.participant].real[slot.index],
            RealFeed::Integer(slot) => f64::from(caches[slot.participant].integer[slot.index]),
            RealFeed::Source {
                source,
                lookahead_s,
            } => signals[source].value_at(time_s + lookahead_s),
        };
        if let Some(fault) = fault {
            *value = fault.apply(*value, time_s);
        }
    }
    for (value, &feed) in inputs.integer.iter_mut().zip(&inputs.integer_feeds) {
        *value = match feed {
            DiscreteFeed::Output(slot) => caches[slot.participant].integer[slot.index],
            // Saturating; a source for an Integer input gives whole numbers.
            DiscreteFeed::Source(source) => signals[source].value_at(time_s) as i32,
        };
    }
    for (value, &feed) in inputs.boolean.iter_mut().zip(&inputs.boolean_feeds) {
        *value = match feed {
            DiscreteFeed::Output(slot) => caches[slot.participant].boolean[slot.index],
            DiscreteFeed::Source(source) => signals[source].value_at(time_s) != 0.0,
        };
    }
}

/// Reads every cached output of a participant, one call per type; gives fmi2Warning if any call did.
fn read_outputs(instance: &mut Instance, cache: &mut OutputCache) -> Result<Status, FmiError> {
    let mut status = Status::Ok;
    let mut note = |s: Status| {
        if s == Status::Warning {
            status = Status::Warning;
        }
    };
    if !cache.real.is_empty() {
        note(instance.get_real(&cache.real_vrs, &mut cache.real)?);
    }
    if !cache.integer.is_empty() {
        note(instance.get_integer(&cache.integer_vrs, &mut cache.integer)?);
    }
    if !cache.boolean.is_empty() {
        note(instance.get_boolean(&cache.boolean_vrs, &mut cache.boolean)?);
    }
    if !cache.string.is_empty() {
        note(instance.get_string(&cache.string_vrs, &mut cache.string)?);
    }
    Ok(status)
}

/// Flushes the call log, if any; a file that cannot be written is a warning on stderr, not an error.
fn flush_call_log(call_log: Option<&Arc<Mutex<BufWriter<File>>>>) {
    if let Some(file) = call_log {
        let mut file = file.lock().unwrap_or_else(PoisonError::into_inner);
        if let Err(error) = file.flush() {
            eprintln!("warning: the FMI call log could not be written: {error}");
        }
    }
}

/// Sets the inputs of one participant from the cache and the sources at `time_s`, steps it over `step_s`
/// and reads its outputs into `caches\[index\]`. An `Err` is what ends the run.
#[allow(clippy::too_many_arguments)] // one call site; a struct of borrows would only hide the same list
fn step_participant(
    plan: &mut Plan,
    index: usize,
    caches: &mut [OutputCache],
    signals: &[Signal],
    instance: &mut Instance,
    time_s: f64,
    step_s: f64,
    counters: &mut Counters,
) -> Result<(), Stop> {
    let Plan { name, inputs, .. } = plan;
    let name: &String = name;
    let failed = |error: FmiError| Outcome::Failed {
        participant: name.clone(),
        time_s,
        error: error.to_string(),
    };
    fill_inputs(inputs, caches, signals, time_s);
    let mut statuses = [Status::Ok; 4];
    if !inputs.real.is_empty() {
        statuses[0] = instance
            .set_real(&inputs.real_vrs, &inputs.real)
            .map_err(failed)?;
    }
    if !inputs.integer.is_empty() {
        statuses[1] = instance
            .set_integer(&inputs.integer_vrs, &inputs.integer)
            .map_err(failed)?;
    }
    if !inputs.boolean.is_empty() {
        statuses[2] = instance
            .set_boolean(&inputs.boolean_vrs, &inputs.boolean)
            .map_err(failed)?;
    }
    counters.writes += inputs.len();

    counters.do_steps += 1;
    match instance.do_step(time_s, step_s, true).map_err(failed)? {
        Status::Ok => {}
        Status::Warning => counters.warnings += 1,
        Status::Discard => {
            let step = format!("fmi2DoStep(t = {time_s} s, h = {step_s} s) returned fmi2Discard");
            let mut last_valid_s = None;
            let reason = match instance.terminated() {
                Ok(true) => match instance.last_successful_time_s() {
                    // The outputs of the last valid state, as fmpy and fmusim record them.
                    Ok(last_s) if last_s.is_finite() => {
                        if read_outputs(instance, &mut caches[index]).is_ok() {
                            last_valid_s = Some(last_s);
                        }
                        format!(
                            "{step} and the FMU reports fmi2Terminated: it ended the simulation at its last \
                             successful time {last_s} s"
                        )
                    }
                    Ok(last_s) => format!(
                        "{step} and the FMU reports fmi2Terminated: it ended the simulation (its last \
                         successful time {last_s} s is not usable)"
                    ),
                    Err(error) => format!(
                        "{step} and the FMU reports fmi2Terminated: it ended the simulation (asking its last \
                         successful time failed: {error})"
                    ),
                },
                Ok(false) => format!(
                    "{step} without ending the simulation (this master does not retry with a smaller step)"
                ),
                Err(error) => format!("{step}, and asking whether it terminated failed: {error}"),
            };
            return Err(Stop {
                outcome: Outcome::Stopped {
                    participant: name.clone(),
                    time_s,
                    reason,
                },
                last_valid_s,
            });
        }
        // fmi2Error and fmi2Fatal arrive as `Err` above; fmi2Pending is all that is left.
        Status::Pending | Status::Error | Status::Fatal => {
            return Err(Outcome::Failed {
                participant: name.clone(),
                time_s,
                error: "fmi2DoStep returned fmi2Pending: asynchronous FMUs are not supported"
                    .into(),
            }
            .into())
        }
    }

    let cache = &mut caches[index];
    statuses[3] = read_outputs(instance, cache).map_err(failed)?;
    counters.warnings += statuses.iter().filter(|&&s| s == Status::Warning).count() as u64;
    counters.reads += cache.len();
    counters.exchanged_reads += cache.exchanged;
    Ok(())
}
