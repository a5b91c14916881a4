//! The scenario file as written: its TOML sections, reading and writing them, and the checks that need no FMU.

use std::collections::BTreeMap;
use std::path::Path;

use serde::{Deserialize, Serialize};

use fmi_host::cosim::{Connection, ParameterValue, SignalFault, SignalFaultKind, VariablePath};

#[cfg(doc)]
use super::DEFAULT_LEAD_IN_ACCELERATION_MPS2;
use super::{builtin_variant, ScenarioError};
#[cfg(doc)]
use drive_metrics::cycle::{DriveCycle, THESIS_STEP_RAMP_S};

/// A scenario file, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name (output folder); default: the file stem.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub name: String,
    /// One line for the report.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Stop time \[s\]; default: the end time of the desired-speed cycle.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop_time: Option<f64>,
    /// Time between recorded rows \[s\]; default: the smallest step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record_interval: Option<f64>,
    /// Controller runs: items of the controller parameter or names of variants; default
    /// [`default_controllers`](super::default_controllers) when an FMU has the controller parameter, else a single run; `[]` is a single
    /// run with the FMU's default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controllers: Option<Vec<String>>,
    /// Named controller variants (`[variants.NAME]`): an item and parameters set on top of it; a name here
    /// replaces a built-in one ([`builtin_variant`]).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub variants: BTreeMap<String, ControllerVariant>,
    /// `fmu.parameter` that selects the controller; default: the first FMU with a `controller` parameter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controller_parameter: Option<String>,
    /// `fmu.output -> fmu.input` lines.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub connections: Vec<String>,
    /// Recorded columns; default: every source, then every output of every FMU.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<Vec<String>>,
    /// Where the desired speed comes from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub desired_speed: Option<DesiredSpeedSpec>,
    /// Where the road grade comes from; default: the desired-speed cycle's grade.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grade: Option<GradeSpec>,
    /// The FMU instances, in stepping order.
    #[serde(rename = "fmu")]
    pub fmus: Vec<FmuSpec>,
    /// Faults, as parameters per FMU instance, set after its parameters.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub faults: BTreeMap<String, BTreeMap<String, ParameterValue>>,
    /// More sources.
    #[serde(default, rename = "source", skip_serializing_if = "Vec::is_empty")]
    pub sources: Vec<SourceSpec>,
    /// How the run is expected to end: `completed` (default), `stopped` (an FMU ends it with fmi2Discard) or
    /// `failed` (an FMU answers fmi2Error): fault scenarios that test the master's handling expect the latter.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expect: Option<String>,
    /// Sensor faults on what inputs receive (noise, a frozen measurement).
    #[serde(
        default,
        rename = "signal_fault",
        skip_serializing_if = "Vec::is_empty"
    )]
    pub signal_faults: Vec<SignalFaultSpec>,
}

/// `[variants.NAME]`: a controller run of its own.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerVariant {
    /// The item of the controller parameter.
    pub controller: String,
    /// Parameters of the FMU with the controller parameter, set after the controller.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, ParameterValue>,
}

impl Scenario {
    /// The controller item and the extra parameters of the run named `run`: a variant of the scenario, the
    /// built-in one ([`builtin_variant`]: `pi_ff_human`), or else the item `run` itself.
    pub fn controller_variant(&self, run: &str) -> ControllerVariant {
        if let Some(variant) = self.variants.get(run) {
            return variant.clone();
        }
        if let Some(variant) = builtin_variant(run) {
            return variant;
        }
        ControllerVariant {
            controller: run.to_string(),
            parameters: BTreeMap::new(),
        }
    }
}

/// `[[signal_fault]]`: `noise_sigma` (with an optional `seed`), or `freeze_start` and `freeze_duration`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SignalFaultSpec {
    /// `fmu.input`, a Real input fed by a connection or a source.
    pub input: String,
    /// Standard deviation of white Gaussian noise added at every communication point (the input's unit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise_sigma: Option<f64>,
    /// Seed of the noise (default 1): the same seed gives the same run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// When the value freezes \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeze_start: Option<f64>,
    /// How long it stays frozen \[s\].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub freeze_duration: Option<f64>,
}

impl SignalFaultSpec {
    /// The master's signal fault this section describes; `scenario` names the scenario in errors.
    pub(super) fn resolve(&self, scenario: &str) -> Result<SignalFault, ScenarioError> {
        let invalid = |reason: String| ScenarioError::Invalid {
            scenario: scenario.to_string(),
            reason,
        };
        let input: VariablePath = self.input.parse().map_err(|_| {
            invalid(format!(
                "signal fault input `{}` is not `fmu.input`",
                self.input
            ))
        })?;
        let kind = match (self.noise_sigma, self.freeze_start, self.freeze_duration) {
            (Some(sigma), None, None) => SignalFaultKind::Noise {
                sigma,
                seed: self.seed.unwrap_or(1),
            },
            (None, Some(start_s), Some(duration_s)) => SignalFaultKind::Freeze {
                start_s,
                duration_s,
            },
            _ => {
                return Err(invalid(format!(
                    "signal fault on `{}`: give either noise_sigma, or freeze_start and freeze_duration",
                    self.input
                )))
            }
        };
        Ok(SignalFault { input, kind })
    }
}

/// `[desired_speed]`: exactly one of `cycle`, `steps`, `builtin`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct DesiredSpeedSpec {
    /// A drive-cycle CSV, relative to the repository root (or absolute).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle: Option<String>,
    /// `[time \[s\], speed \[m/s\]]` steps (see [`DriveCycle::from_steps`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<[f64; 2]>>,
    /// Ramp of each step \[s\]; default [`THESIS_STEP_RAMP_S`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ramp: Option<f64>,
    /// A built-in cycle: `thesis_step_test`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub builtin: Option<String>,
    /// Seconds of launch before the cycle \[s\]: the desired speed ramps from rest to the cycle's first speed
    /// at `lead_in_acceleration` on a flat road, holds it, and the cycle starts (shifted) at `lead_in`; the
    /// metrics leave the lead-in out. For cycles that start at speed (the EPA cruise cycles), since the
    /// vehicle starts at rest. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_in: Option<f64>,
    /// Acceleration of the lead-in ramp \[m/s²\]; default [`DEFAULT_LEAD_IN_ACCELERATION_MPS2`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lead_in_acceleration: Option<f64>,
    /// The FMU instance it feeds; default: every instance with a `desired_speed` input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
}

/// `[grade]`: at most one of `constant`, `steps`, `cycle` (none: the desired-speed cycle's grade).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GradeSpec {
    /// A constant grade (fraction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant: Option<f64>,
    /// `[time \[s\], grade]` steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<[f64; 2]>>,
    /// The grade column of a drive-cycle CSV, relative to the repository root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle: Option<String>,
    /// The FMU instance it feeds; default: every instance with a `road_grade` input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<String>,
}

/// `[[fmu]]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FmuSpec {
    /// Instance name.
    pub name: String,
    /// The `.fmu`, relative to the FMU folder (or absolute).
    pub path: String,
    /// Communication step \[s\].
    pub step: f64,
    /// Parameter values; enumeration items by name or value.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, ParameterValue>,
}

/// `[[source]]`: a signal fed to one input; exactly one of `constant`, `steps`, `cycle`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceSpec {
    /// `fmu.input`.
    pub target: String,
    /// Column name; default: the target.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// A constant.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub constant: Option<f64>,
    /// `[time \[s\], value]` steps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steps: Option<Vec<[f64; 2]>>,
    /// A drive-cycle CSV, relative to the repository root.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle: Option<String>,
    /// With `cycle`: `speed` (default) or `grade`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub column: Option<String>,
    /// Whether it is recorded by default (default true).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<bool>,
}
impl Scenario {
    /// Reads a scenario file; the name defaults to the file stem.
    pub fn from_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        let mut scenario = Self::parse(&text, &path.display().to_string())?;
        if scenario.name.is_empty() {
            scenario.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
        }
        Ok(scenario)
    }

    /// Parses scenario TOML; `origin` names it in errors.
    pub fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let scenario: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        scenario.check()?;
        Ok(scenario)
    }

    /// The scenario as TOML.
    pub fn to_toml(&self) -> Result<String, ScenarioError> {
        toml::to_string(self).map_err(|e| ScenarioError::Write {
            scenario: self.name.clone(),
            message: e.to_string(),
        })
    }

    /// Runs it against another drive cycle: the desired speed (and, unless `[grade]` says otherwise, the
    /// grade) comes from `cycle`, and the stop time becomes that cycle's end.
    pub fn use_cycle(&mut self, cycle: &Path) {
        let target = self.desired_speed.as_ref().and_then(|d| d.target.clone());
        self.desired_speed = Some(DesiredSpeedSpec {
            cycle: Some(cycle.to_string_lossy().into_owned()),
            target,
            ..DesiredSpeedSpec::default()
        });
        self.stop_time = None;
    }

    /// A [`ScenarioError::Invalid`] of this scenario.
    pub(super) fn invalid(&self, reason: impl Into<String>) -> ScenarioError {
        ScenarioError::Invalid {
            scenario: self.name.clone(),
            reason: reason.into(),
        }
    }

    /// Checks what can be checked without the FMUs.
    fn check(&self) -> Result<(), ScenarioError> {
        if self.fmus.is_empty() {
            return Err(self.invalid("no [[fmu]] given"));
        }
        if let Some(expect) = &self.expect {
            if !["completed", "stopped", "failed"].contains(&expect.as_str()) {
                return Err(self.invalid(format!(
                    "expect = {expect:?}: allowed are \"completed\", \"stopped\", \"failed\""
                )));
            }
        }
        if let Some(d) = &self.desired_speed {
            let given = [d.cycle.is_some(), d.steps.is_some(), d.builtin.is_some()];
            if given.iter().filter(|&&g| g).count() != 1 {
                return Err(self
                    .invalid("[desired_speed] needs exactly one of `cycle`, `steps`, `builtin`"));
            }
            if let Some(builtin) = &d.builtin {
                if builtin != "thesis_step_test" {
                    return Err(self.invalid(format!(
                        "[desired_speed] builtin = {builtin:?} is unknown (known: \"thesis_step_test\")"
                    )));
                }
            }
        }
        if let Some(g) = &self.grade {
            let given = [g.constant.is_some(), g.steps.is_some(), g.cycle.is_some()];
            if given.iter().filter(|&&g| g).count() > 1 {
                return Err(
                    self.invalid("[grade] takes at most one of `constant`, `steps`, `cycle`")
                );
            }
        }
        for source in &self.sources {
            let given = [
                source.constant.is_some(),
                source.steps.is_some(),
                source.cycle.is_some(),
            ];
            if given.iter().filter(|&&g| g).count() != 1 {
                return Err(self.invalid(format!(
                    "[[source]] for {} needs exactly one of `constant`, `steps`, `cycle`",
                    source.target
                )));
            }
            if let Some(column) = &source.column {
                if column != "speed" && column != "grade" {
                    return Err(self.invalid(format!(
                        "[[source]] for {}: column = {column:?} must be \"speed\" or \"grade\"",
                        source.target
                    )));
                }
            }
        }
        for line in &self.connections {
            line.parse::<Connection>()
                .map_err(|e| self.invalid(e.to_string()))?;
        }
        for fmu in self.faults.keys() {
            if !self.fmus.iter().any(|f| f.name == *fmu) {
                return Err(
                    self.invalid(format!("[faults.{fmu}]: there is no [[fmu]] named `{fmu}`"))
                );
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::default_controllers;

    const MINIMAL: &str = r#"
        connections = ["a.y -> b.u"]
        [desired_speed]
        builtin = "thesis_step_test"
        [[fmu]]
        name = "a"
        path = "A.fmu"
        step = 0.01
        parameters = { engine = "dc16", mass = 40000, k = 0.5, on = true }
    "#;

    #[test]
    fn parameters_keep_their_toml_types() {
        let scenario = Scenario::parse(MINIMAL, "text").unwrap();
        let parameters = &scenario.fmus[0].parameters;
        assert_eq!(parameters["engine"], ParameterValue::Text("dc16".into()));
        assert_eq!(parameters["mass"], ParameterValue::Integer(40000));
        assert_eq!(parameters["k"], ParameterValue::Real(0.5));
        assert_eq!(parameters["on"], ParameterValue::Boolean(true));
    }

    #[test]
    fn an_unknown_field_is_named() {
        let text = MINIMAL.replace("step = 0.01", "step = 0.01\nstpe = 1");
        let error = Scenario::parse(&text, "text").unwrap_err().to_string();
        assert!(error.contains("stpe"), "{error}");
    }

    #[test]
    fn two_desired_speed_sources_are_refused() {
        let text = MINIMAL.replace(
            "builtin = \"thesis_step_test\"",
            "builtin = \"thesis_step_test\"\ncycle = \"x.csv\"",
        );
        let error = Scenario::parse(&text, "text").unwrap_err().to_string();
        assert!(error.contains("exactly one of"), "{error}");
    }

    #[test]
    fn a_malformed_connection_is_refused_when_parsing() {
        let text = MINIMAL.replace("a.y -> b.u", "a.y => b.u");
        let error = Scenario::parse(&text, "text").unwrap_err().to_string();
        assert!(error.contains("a.y => b.u"), "{error}");
    }

    #[test]
    fn a_controller_run_is_an_item_a_variant_or_the_built_in_human_pi_ff() {
        let text = format!(
            "{MINIMAL}\n[variants.pi_ff_slow]\ncontroller = \"pi_ff\"\nparameters = {{ human_limits = true, pi_kp = 0.5 }}\n"
        );
        let scenario = Scenario::parse(&text, "text").unwrap();
        let plain = scenario.controller_variant("mpc");
        assert_eq!(plain.controller, "mpc");
        assert!(plain.parameters.is_empty());
        let human = scenario.controller_variant("pi_ff_human");
        assert_eq!(human.controller, "pi_ff");
        assert_eq!(
            human.parameters["human_limits"],
            ParameterValue::Boolean(true)
        );
        let slow = scenario.controller_variant("pi_ff_slow");
        assert_eq!(slow.controller, "pi_ff");
        assert_eq!(slow.parameters["pi_kp"], ParameterValue::Real(0.5));
        // The suite's default runs, in the order of ControllerKind::ALL, each controller with its variants.
        assert_eq!(
            default_controllers(),
            ["pid", "pi_ff", "pi_ff_human", "mpc"]
        );
    }

    #[test]
    fn use_cycle_replaces_the_desired_speed_and_the_stop_time() {
        let mut scenario = Scenario::parse(MINIMAL, "text").unwrap();
        scenario.stop_time = Some(10.0);
        scenario.use_cycle(Path::new("/tmp/other.csv"));
        let desired = scenario.desired_speed.as_ref().unwrap();
        assert_eq!(desired.cycle.as_deref(), Some("/tmp/other.csv"));
        assert_eq!(desired.builtin, None);
        assert_eq!(scenario.stop_time, None);
    }
}
