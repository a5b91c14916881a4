//! Resolving a scenario against its FMUs into one run of the master: the participants with their parameters,
//! faults and controller, the connections, the desired-speed feed (with its preview inputs), the grade, the
//! other sources, the stop time, and which recorded columns the metrics read.

use std::collections::BTreeMap;
use std::sync::Arc;

use drive_metrics::cycle::{DriveCycle, THESIS_STEP_RAMP_S};
use fmi_host::cosim::{
    parameter_value, Connection, CosimConfig, CosimError, Cosimulation, MasterOptions,
    ParameterValue, ParticipantConfig, Signal, SourceConfig, SourceFeed, Steps, TimeFunction,
    VariablePath,
};
use fmi_host::fmu::Fmu;
use fmi_host::model_description::{Causality, ModelDescription};

use super::{
    default_controllers, DesiredSpeedSpec, FmuCache, PreparedRun, Roles, RunOverrides, Scenario,
    ScenarioContext, ScenarioError, SystemParts, CONTROLLER_PARAMETER,
    DEFAULT_LEAD_IN_ACCELERATION_MPS2, DESIRED_SPEED, ROAD_GRADE,
};

impl Scenario {
    /// The controllers this scenario runs with (`None`: a single run that sets no controller).
    pub fn controller_runs(
        &self,
        context: &ScenarioContext,
        fmus: &FmuCache,
    ) -> Result<Vec<Option<String>>, ScenarioError> {
        match &self.controllers {
            Some(list) if list.is_empty() => Ok(vec![None]),
            Some(list) => Ok(list.iter().cloned().map(Some).collect()),
            None => {
                let loaded = self.load_fmus(context, fmus)?;
                let controllers = default_controllers();
                let items: Vec<String> = controllers
                    .iter()
                    .map(|run| self.controller_variant(run).controller)
                    .collect();
                if self.controller_path(&loaded, &items)?.is_some() {
                    Ok(controllers.into_iter().map(Some).collect())
                } else {
                    Ok(vec![None])
                }
            }
        }
    }

    fn load_fmus(
        &self,
        context: &ScenarioContext,
        fmus: &FmuCache,
    ) -> Result<Vec<Fmu>, ScenarioError> {
        self.fmus
            .iter()
            .map(|spec| {
                let path = context.fmu_path(&spec.path);
                fmus.get(&path).map_err(|source| ScenarioError::Fmu {
                    scenario: self.name.clone(),
                    fmu: spec.name.clone(),
                    path,
                    source: Box::new(source),
                })
            })
            .collect()
    }

    /// The `fmu.parameter` that selects the controller: `controller_parameter`, else the first FMU whose
    /// `controller` parameter is an enumeration with all of `items` (an FMU of someone else's with a parameter of
    /// that name, an Integer or other items, is left alone).
    fn controller_path(
        &self,
        loaded: &[Fmu],
        items: &[String],
    ) -> Result<Option<VariablePath>, ScenarioError> {
        if let Some(text) = &self.controller_parameter {
            return text
                .parse()
                .map(Some)
                .map_err(|e: CosimError| self.invalid(e.to_string()));
        }
        Ok(self.fmus.iter().zip(loaded).find_map(|(spec, fmu)| {
            offers_controllers(fmu.model_description(), items)
                .then(|| VariablePath::new(&spec.name, CONTROLLER_PARAMETER))
        }))
    }

    fn read_cycle(
        &self,
        context: &ScenarioContext,
        path: &str,
    ) -> Result<DriveCycle, ScenarioError> {
        DriveCycle::read_csv(&context.cycle_path(path)).map_err(|source| ScenarioError::Cycle {
            scenario: self.name.clone(),
            source,
        })
    }

    fn steps(&self, what: &str, points: &[[f64; 2]]) -> Result<Steps, ScenarioError> {
        let pairs: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
        Steps::new(&pairs).map_err(|e| self.invalid(format!("{what}: {e}")))
    }

    /// Resolves the run with `controller` (an item of the controller parameter, or `None`): loads the FMUs
    /// (through `fmus`), reads the cycles and resolves every name.
    pub fn prepare(
        &self,
        context: &ScenarioContext,
        fmus: &FmuCache,
        controller: Option<&str>,
        overrides: &RunOverrides,
    ) -> Result<PreparedRun, ScenarioError> {
        let loaded = self.load_fmus(context, fmus)?;
        let mut participants = self.participants(&loaded);
        let faults = self.set_faults(&mut participants);
        if let Some(run) = controller {
            self.select_controller(&loaded, &mut participants, run)?;
        }
        let connections = self.parsed_connections()?;

        let lead_in_s = self.desired_speed.as_ref().and_then(|d| d.lead_in);
        let cycle = self.desired_speed_cycle(context)?;
        let mut sources = Vec::new();
        if let (Some(cycle), Some(spec)) = (&cycle, &self.desired_speed) {
            sources.push(self.desired_speed_source(spec, cycle, &participants)?);
        }
        if let Some(grade) = self.grade_source(context, cycle.as_ref(), &participants)? {
            sources.push(grade);
        }
        self.add_sources(context, &mut sources)?;
        let stop_time_s = self.stop_time_s(cycle.as_deref())?;

        let roles = find_roles(&participants, &sources);
        let vehicle_parameters = road_load_parameters(&roles, &participants);
        let config = CosimConfig {
            participants,
            connections,
            sources,
            options: self.master_options(stop_time_s, overrides)?,
        };
        let cosimulation = Cosimulation::new(config).map_err(|e| self.cosim_error(e))?;
        let roles = roles.recorded_only(cosimulation.recorded_names());
        Ok(PreparedRun {
            scenario: self.name.clone(),
            controller: controller.map(str::to_string),
            cosimulation,
            cycle,
            roles,
            vehicle_parameters,
            faults,
            metrics_from_s: lead_in_s.unwrap_or(0.0),
            expected_outcome: self
                .expect
                .clone()
                .unwrap_or_else(|| "completed".to_string()),
        })
    }

    /// The run with `controller` as a system of FMUs only, for an export (`fmu-tools ssp export`): the
    /// participants with their parameters (faults and the controller's item included), the connections, and
    /// the desired-speed cycle with the inputs it and its grade feed, to be fed by a cycle-source FMU. `Err` for
    /// what such a system cannot carry: `[[source]]` signals, signal faults, a grade other than the cycle's.
    pub fn system_parts(
        &self,
        context: &ScenarioContext,
        fmus: &FmuCache,
        controller: Option<&str>,
    ) -> Result<SystemParts, ScenarioError> {
        if !self.sources.is_empty() || !self.signal_faults.is_empty() {
            return Err(self.invalid(
                "[[source]] signals and [[signal_fault]]s have no counterpart in an exported system: only the \
                 desired-speed cycle and its grade are fed (by the cycle-source FMU)",
            ));
        }
        if self
            .grade
            .as_ref()
            .is_some_and(|g| g.constant.is_some() || g.steps.is_some() || g.cycle.is_some())
        {
            return Err(self.invalid(
                "[grade] other than the desired-speed cycle's own grade cannot be exported (the cycle-source \
                 FMU outputs the grade of the cycle it reads)",
            ));
        }
        let loaded = self.load_fmus(context, fmus)?;
        let mut participants = self.participants(&loaded);
        self.set_faults(&mut participants);
        if let Some(run) = controller {
            self.select_controller(&loaded, &mut participants, run)?;
        }
        let connections = self.parsed_connections()?;
        let cycle = self.desired_speed_cycle(context)?;
        let (mut desired_speed_feeds, mut grade_feeds) = (Vec::new(), Vec::new());
        if let (Some(cycle), Some(spec)) = (&cycle, &self.desired_speed) {
            desired_speed_feeds = self.desired_speed_source(spec, cycle, &participants)?.feeds;
        }
        if let Some(grade) = self.grade_source(context, cycle.as_ref(), &participants)? {
            grade_feeds = grade.feeds;
        }
        let stop_time_s = self.stop_time_s(cycle.as_deref())?;
        Ok(SystemParts {
            participants,
            connections,
            cycle,
            desired_speed_feeds,
            grade_feeds,
            stop_time_s,
        })
    }

    /// A master error, as this scenario's error.
    fn cosim_error(&self, source: CosimError) -> ScenarioError {
        ScenarioError::Cosim {
            scenario: self.name.clone(),
            source: Box::new(source),
        }
    }

    /// One participant per `[[fmu]]`, with its step and its parameters as the file sets them.
    fn participants(&self, loaded: &[Fmu]) -> Vec<ParticipantConfig> {
        self.fmus
            .iter()
            .zip(loaded)
            .map(|(spec, fmu)| ParticipantConfig {
                name: spec.name.clone(),
                fmu: fmu.clone(),
                step_s: spec.step,
                parameters: spec
                    .parameters
                    .iter()
                    .map(|(k, v)| (k.clone(), v.clone()))
                    .collect(),
            })
            .collect()
    }

    /// Adds the `[faults.FMU]` values to the parameters, after the FMU's own; gives them as
    /// `fmu.parameter = value` lines for the report.
    fn set_faults(&self, participants: &mut [ParticipantConfig]) -> Vec<String> {
        let mut faults = Vec::new();
        for (fmu, values) in &self.faults {
            if let Some(participant) = participants.iter_mut().find(|p| p.name == *fmu) {
                for (name, value) in values {
                    participant.parameters.push((name.clone(), value.clone()));
                    faults.push(format!("{fmu}.{name} = {value}"));
                }
            }
        }
        faults
    }

    /// Sets the controller parameter to the item of the run `run`, then the variant's parameters on top.
    fn select_controller(
        &self,
        loaded: &[Fmu],
        participants: &mut [ParticipantConfig],
        run: &str,
    ) -> Result<(), ScenarioError> {
        let variant = self.controller_variant(run);
        let item = variant.controller.as_str();
        let path = self
            .controller_path(loaded, std::slice::from_ref(&variant.controller))?
            .ok_or_else(|| {
                // Name the items there are, where an FMU has a `controller` enumeration without this one.
                let offered: Vec<String> = loaded
                    .iter()
                    .filter_map(|fmu| {
                        let description = fmu.model_description();
                        let variable = description.variable(CONTROLLER_PARAMETER)?;
                        let items = description.enumeration_items(variable)?;
                        Some(items.iter().map(|i| i.name.clone()).collect::<Vec<_>>().join(", "))
                    })
                    .collect();
                let items = if offered.is_empty() {
                    String::new()
                } else {
                    format!("; its items: {}", offered.join("; "))
                };
                self.invalid(format!(
                    "controller {item:?} asked for, but no FMU has a `{CONTROLLER_PARAMETER}` parameter that \
                     is an enumeration with the item {item:?}{items} (set `controller_parameter`, or \
                     `controllers = []`)"
                ))
            })?;
        let participant = participants
            .iter_mut()
            .find(|p| p.name == path.participant)
            .ok_or_else(|| {
                self.invalid(format!(
                    "controller_parameter {path}: there is no [[fmu]] named `{}`",
                    path.participant
                ))
            })?;
        participant.parameters.push((
            path.variable.clone(),
            ParameterValue::Text(item.to_string()),
        ));
        for (name, value) in variant.parameters {
            participant.parameters.push((name, value));
        }
        Ok(())
    }

    /// The `fmu.output -> fmu.input` lines, parsed.
    fn parsed_connections(&self) -> Result<Vec<Connection>, ScenarioError> {
        self.connections
            .iter()
            .map(|line| line.parse::<Connection>())
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| self.cosim_error(e))
    }

    /// The desired-speed cycle (read, built from steps or built in), with its lead-in if it has one.
    fn desired_speed_cycle(
        &self,
        context: &ScenarioContext,
    ) -> Result<Option<Arc<DriveCycle>>, ScenarioError> {
        let cycle = match &self.desired_speed {
            None => None,
            Some(spec) => Some(Arc::new(if let Some(path) = &spec.cycle {
                self.read_cycle(context, path)?
            } else if let Some(points) = &spec.steps {
                let pairs: Vec<(f64, f64)> = points.iter().map(|p| (p[0], p[1])).collect();
                DriveCycle::from_steps(&pairs, spec.ramp.unwrap_or(THESIS_STEP_RAMP_S)).map_err(
                    |source| ScenarioError::Cycle {
                        scenario: self.name.clone(),
                        source,
                    },
                )?
            } else {
                DriveCycle::thesis_step_test()
            })),
        };
        let lead_in_s = self.desired_speed.as_ref().and_then(|d| d.lead_in);
        Ok(match (cycle, lead_in_s) {
            (Some(cycle), Some(lead_in_s)) => {
                let acceleration = self
                    .desired_speed
                    .as_ref()
                    .and_then(|d| d.lead_in_acceleration)
                    .unwrap_or(DEFAULT_LEAD_IN_ACCELERATION_MPS2);
                Some(Arc::new(
                    with_lead_in(&cycle, lead_in_s, acceleration).map_err(|e| self.invalid(e))?,
                ))
            }
            (cycle, _) => cycle,
        })
    }

    /// The desired-speed source: `cycle`'s speed into every `desired_speed` input (or the target's), and into
    /// each `desired_speed_ahead_k` input of the same FMU at `k × preview_step` ahead.
    fn desired_speed_source(
        &self,
        spec: &DesiredSpeedSpec,
        cycle: &Arc<DriveCycle>,
        participants: &[ParticipantConfig],
    ) -> Result<SourceConfig, ScenarioError> {
        let mut feeds = Vec::new();
        for participant in participants {
            if spec.target.as_ref().is_some_and(|t| *t != participant.name) {
                continue;
            }
            let description = participant.fmu.model_description();
            let is_input = |name: &str| {
                description
                    .variable(name)
                    .is_some_and(|v| v.causality == Causality::Input)
            };
            if !is_input(DESIRED_SPEED) {
                if spec.target.is_some() {
                    return Err(self.invalid(format!(
                        "[desired_speed] target `{}` has no `{DESIRED_SPEED}` input",
                        participant.name
                    )));
                }
                continue;
            }
            feeds.push(SourceFeed {
                target: VariablePath::new(&participant.name, DESIRED_SPEED),
                lookahead_s: 0.0,
            });
            let ahead = |k: usize| format!("{DESIRED_SPEED}_ahead_{k}");
            if is_input(&ahead(1)) {
                let preview_step_s = parameter_value(participant, "preview_step")
                    .filter(|v| v.is_finite() && *v > 0.0)
                    .ok_or_else(|| {
                        self.invalid(format!(
                            "`{}` has preview inputs but no positive `preview_step` parameter to say \
                             how far apart they are",
                            participant.name
                        ))
                    })?;
                let mut k = 1;
                while is_input(&ahead(k)) {
                    feeds.push(SourceFeed {
                        target: VariablePath::new(&participant.name, ahead(k)),
                        lookahead_s: k as f64 * preview_step_s,
                    });
                    k += 1;
                }
            }
        }
        if let Some(target) = &spec.target {
            if !participants.iter().any(|p| p.name == *target) {
                return Err(self.invalid(format!(
                    "[desired_speed] target: there is no [[fmu]] named `{target}`"
                )));
            }
        }
        Ok(SourceConfig {
            name: DESIRED_SPEED.to_string(),
            signal: cycle_speed(Arc::clone(cycle)),
            feeds,
            record_by_default: true,
        })
    }

    /// The grade source (`[grade]`, else the desired-speed cycle's grade) into every `road_grade` input (or
    /// the target's); `None` when there is no grade at all.
    fn grade_source(
        &self,
        context: &ScenarioContext,
        cycle: Option<&Arc<DriveCycle>>,
        participants: &[ParticipantConfig],
    ) -> Result<Option<SourceConfig>, ScenarioError> {
        let grade_spec = self.grade.clone().unwrap_or_default();
        let grade_signal = if let Some(value) = grade_spec.constant {
            Some(Signal::Constant(value))
        } else if let Some(points) = &grade_spec.steps {
            Some(Signal::Steps(self.steps("[grade] steps", points)?))
        } else if let Some(path) = &grade_spec.cycle {
            Some(cycle_grade(Arc::new(self.read_cycle(context, path)?)))
        } else {
            cycle.map(|c| cycle_grade(Arc::clone(c)))
        };
        let Some(signal) = grade_signal else {
            return Ok(None);
        };
        let feeds: Vec<SourceFeed> = participants
            .iter()
            .filter(|p| grade_spec.target.as_ref().is_none_or(|t| *t == p.name))
            .filter(|p| {
                p.fmu
                    .model_description()
                    .variable(ROAD_GRADE)
                    .is_some_and(|v| v.causality == Causality::Input)
            })
            .map(|p| SourceFeed {
                target: VariablePath::new(&p.name, ROAD_GRADE),
                lookahead_s: 0.0,
            })
            .collect();
        if grade_spec.target.is_some() && feeds.is_empty() {
            return Err(self.invalid(format!(
                "[grade] target `{}` is not an [[fmu]] with a `{ROAD_GRADE}` input",
                grade_spec.target.as_deref().unwrap_or("")
            )));
        }
        Ok(Some(SourceConfig {
            name: ROAD_GRADE.to_string(),
            signal,
            feeds,
            record_by_default: true,
        }))
    }

    /// Adds the `[[source]]` signals, each to its one input; an input a convention already feeds is taken
    /// from that convention's source.
    fn add_sources(
        &self,
        context: &ScenarioContext,
        sources: &mut Vec<SourceConfig>,
    ) -> Result<(), ScenarioError> {
        for spec in &self.sources {
            let target: VariablePath = spec.target.parse().map_err(|e| self.cosim_error(e))?;
            let signal = if let Some(value) = spec.constant {
                Signal::Constant(value)
            } else if let Some(points) = &spec.steps {
                Signal::Steps(self.steps(&format!("[[source]] {}", spec.target), points)?)
            } else {
                let path = spec.cycle.as_deref().unwrap_or_default();
                let cycle = Arc::new(self.read_cycle(context, path)?);
                if spec.column.as_deref() == Some("grade") {
                    cycle_grade(cycle)
                } else {
                    cycle_speed(cycle)
                }
            };
            // An explicit source for an input the conventions would feed replaces the convention's feed.
            for source in sources.iter_mut() {
                source.feeds.retain(|feed| feed.target != target);
            }
            sources.push(SourceConfig {
                name: spec.name.clone().unwrap_or_else(|| spec.target.clone()),
                signal,
                feeds: vec![SourceFeed {
                    target,
                    lookahead_s: 0.0,
                }],
                record_by_default: spec.record.unwrap_or(true),
            });
        }
        Ok(())
    }

    /// The stop time: as the file sets it, else the end of the desired-speed cycle.
    fn stop_time_s(&self, cycle: Option<&DriveCycle>) -> Result<f64, ScenarioError> {
        match (self.stop_time, cycle) {
            (Some(stop), _) => Ok(stop),
            (None, Some(cycle)) => Ok(cycle.end_s()),
            (None, None) => Err(self
                .invalid("no stop_time, and no desired-speed cycle whose end could serve as one")),
        }
    }

    /// The master's options: the stop time, what the file says about recording and signal faults, and the
    /// command line's logging.
    fn master_options(
        &self,
        stop_time_s: f64,
        overrides: &RunOverrides,
    ) -> Result<MasterOptions, ScenarioError> {
        Ok(MasterOptions {
            stop_time_s,
            record_interval_s: self.record_interval,
            recorded: self.record.clone(),
            call_log: overrides.call_log.clone(),
            fmu_logging: overrides.fmu_logging,
            echo_log: overrides.echo_log,
            signal_faults: self
                .signal_faults
                .iter()
                .map(|fault| fault.resolve(&self.name))
                .collect::<Result<_, _>>()?,
        })
    }
}

/// Whether the FMU's `controller` parameter is an enumeration with every one of `items`.
fn offers_controllers(description: &ModelDescription, items: &[String]) -> bool {
    let Some(variable) = description
        .variable(CONTROLLER_PARAMETER)
        .filter(|v| v.causality == Causality::Parameter)
    else {
        return false;
    };
    let choices = description.enumeration_items(variable).unwrap_or(&[]);
    items
        .iter()
        .all(|item| choices.iter().any(|choice| choice.name == *item))
}

/// The parameters of the FMU with the `speed` output that the J2951 road load needs (`mass`, `drag_area`,
/// `rolling_resistance`, `air_density`), as they will be in the run.
fn road_load_parameters(
    roles: &Roles,
    participants: &[ParticipantConfig],
) -> BTreeMap<String, f64> {
    roles
        .speed
        .as_deref()
        .and_then(|column| column.split_once('.'))
        .and_then(|(name, _)| participants.iter().find(|p| p.name == name))
        .map(|vehicle| {
            ["mass", "drag_area", "rolling_resistance", "air_density"]
                .iter()
                .filter_map(|n| parameter_value(vehicle, n).map(|v| (n.to_string(), v)))
                .collect()
        })
        .unwrap_or_default()
}

impl Roles {
    /// The roles whose column is recorded (a role without a recorded column is left empty).
    fn recorded_only(self, recorded: &[String]) -> Roles {
        let keep = |name: Option<String>| name.filter(|n| recorded.contains(n));
        Roles {
            desired_speed: keep(self.desired_speed),
            speed: keep(self.speed),
            accelerator: keep(self.accelerator),
            brake: keep(self.brake),
            gear: keep(self.gear),
            distance: keep(self.distance),
            grade: keep(self.grade),
        }
    }
}

/// `cycle` shifted by `lead_in_s`, after a launch from rest: the desired speed ramps at `acceleration_mps2`
/// to the cycle's first speed and holds it; the grade is 0 until the ramp ends and reaches the cycle's first
/// grade at `lead_in_s`.
pub fn with_lead_in(
    cycle: &DriveCycle,
    lead_in_s: f64,
    acceleration_mps2: f64,
) -> Result<DriveCycle, String> {
    if !(acceleration_mps2.is_finite() && acceleration_mps2 > 0.0) {
        return Err(format!(
            "lead_in_acceleration {acceleration_mps2} m/s² must be finite and > 0"
        ));
    }
    let first_speed_mps = cycle.speed_mps.first().copied().unwrap_or(0.0);
    let ramp_s = first_speed_mps / acceleration_mps2;
    if !(lead_in_s.is_finite() && lead_in_s > ramp_s) {
        return Err(format!(
            "lead_in {lead_in_s} s is shorter than the ramp to {first_speed_mps} m/s at {acceleration_mps2} m/s² \
             ({ramp_s:.1} s)"
        ));
    }
    let start_s = cycle.start_s();
    let mut shifted = DriveCycle {
        name: cycle.name.clone(),
        time_s: vec![0.0],
        speed_mps: vec![0.0],
        grade: vec![0.0],
    };
    if ramp_s > 0.0 {
        shifted.time_s.push(ramp_s);
        shifted.speed_mps.push(first_speed_mps);
        shifted.grade.push(0.0);
    }
    for i in 0..cycle.time_s.len() {
        shifted.time_s.push(cycle.time_s[i] - start_s + lead_in_s);
        shifted.speed_mps.push(cycle.speed_mps[i]);
        shifted.grade.push(cycle.grade[i]);
    }
    shifted.validate().map_err(|e| e.to_string())?;
    Ok(shifted)
}

/// The column of the first participant with an output of this name.
fn output_column(participants: &[ParticipantConfig], variable: &str) -> Option<String> {
    participants.iter().find_map(|p| {
        p.fmu
            .model_description()
            .variable(variable)
            .filter(|v| v.causality == Causality::Output)
            .map(|_| format!("{}.{variable}", p.name))
    })
}

fn find_roles(participants: &[ParticipantConfig], sources: &[SourceConfig]) -> Roles {
    // The vehicle reports `speed`; the pedals are the driver's outputs (or, without a driver, the
    // vehicle's inputs fed by sources).
    let pedal = |name: &str| {
        output_column(participants, name).or_else(|| {
            sources
                .iter()
                .find(|s| s.feeds.iter().any(|f| f.target.variable == name))
                .map(|s| s.name.clone())
        })
    };
    Roles {
        desired_speed: sources
            .iter()
            .find(|s| s.name == DESIRED_SPEED)
            .map(|s| s.name.clone()),
        speed: output_column(participants, "speed"),
        accelerator: pedal("accelerator_pedal"),
        brake: pedal("brake_pedal"),
        gear: output_column(participants, "gear"),
        distance: output_column(participants, "distance"),
        // The grade source, else a `[[source]]` into a `road_grade` input.
        grade: sources
            .iter()
            .find(|s| s.name == ROAD_GRADE)
            .or_else(|| {
                sources
                    .iter()
                    .find(|s| s.feeds.iter().any(|f| f.target.variable == ROAD_GRADE))
            })
            .map(|s| s.name.clone()),
    }
}
/// A drive cycle's desired speed as a signal of the master \[m/s\] ([`DriveCycle::speed_at`]).
pub fn cycle_speed(cycle: Arc<DriveCycle>) -> Signal {
    struct Speed(Arc<DriveCycle>);
    impl TimeFunction for Speed {
        fn value_at(&self, time_s: f64) -> f64 {
            self.0.speed_at(time_s)
        }
    }
    Signal::Function {
        name: format!("{} speed", cycle.name),
        function: Arc::new(Speed(cycle)),
    }
}

/// A drive cycle's road grade as a signal of the master, a fraction ([`DriveCycle::grade_at`]).
pub fn cycle_grade(cycle: Arc<DriveCycle>) -> Signal {
    struct Grade(Arc<DriveCycle>);
    impl TimeFunction for Grade {
        fn value_at(&self, time_s: f64) -> f64 {
            self.0.grade_at(time_s)
        }
    }
    Signal::Function {
        name: format!("{} grade", cycle.name),
        function: Arc::new(Grade(cycle)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description(controller: &str) -> ModelDescription {
        ModelDescription::parse(&format!(
            r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{{1}}">
  <CoSimulation modelIdentifier="M"/>
  <TypeDefinitions>
    <SimpleType name="Controller"><Enumeration><Item name="pid" value="1"/><Item name="mpc" value="2"/></Enumeration></SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="controller" valueReference="1" causality="parameter" variability="fixed">{controller}</ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
        ))
        .unwrap()
    }

    #[test]
    fn only_a_controller_enumeration_with_the_items_is_taken() {
        let enumeration = description(r#"<Enumeration declaredType="Controller" start="1"/>"#);
        let integer = description(r#"<Integer start="1"/>"#);
        let items = |names: &[&str]| names.iter().map(|n| n.to_string()).collect::<Vec<_>>();
        assert!(offers_controllers(&enumeration, &items(&["pid", "mpc"])));
        assert!(!offers_controllers(&enumeration, &items(&["pid", "pi_ff"])));
        assert!(!offers_controllers(&integer, &items(&["pid"])));
    }
}
