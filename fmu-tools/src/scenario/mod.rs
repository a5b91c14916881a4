//! Scenario files (TOML): which FMUs, their parameters and steps, the connections, the desired-speed and
//! grade sources, faults, what to record and which driver controllers to run it with.
//!
//! ```toml
//! description = "ARB transient, 40 t, 16 L"
//! connections = ["vehicle.speed -> driver.speed", "driver.accelerator_pedal -> vehicle.accelerator_pedal"]
//! # stop_time = 668.0          default: the end of the desired-speed cycle
//! # record_interval = 0.01     default: the smallest step
//! # controllers = ["pid"]      default: pid, pi_ff, pi_ff_human, mpc when an FMU has a `controller` parameter
//! # record = ["vehicle.speed"] default: every source, then every output
//!
//! # [variants.pi_ff_slow]     a controller run of its own: an item of the controller parameter and parameters
//! # controller = "pi_ff"       set on top (on the FMU that has the controller parameter); built in: pi_ff_human
//! # parameters = { human_limits = true, pi_kp = 0.5 }
//!
//! [desired_speed]
//! cycle = "tools/cycles/arb_transient.csv"   # relative to the repository root
//! # or: steps = [[0, 0], [10, 5], [60, 5]]    (time [s], speed [m/s]); ramp = 0.01
//! # or: builtin = "thesis_step_test"
//!
//! [grade]          # default: the grade column of the desired-speed cycle (0 for steps)
//! constant = 0.0   # or steps = [[0, 0], [100, 0.02]], or cycle = "file.csv"
//!
//! [[fmu]]
//! name = "driver"
//! path = "Driver.fmu"      # relative to the FMU folder (target/fmu, or FMU_DIR, or --fmu-dir)
//! step = 0.02
//! parameters = { sample_time = 0.02 }
//!
//! [[fmu]]
//! name = "vehicle"
//! path = "Vehicle.fmu"
//! step = 0.01
//! parameters = { engine = "dc16", mass = 40000.0 }
//!
//! [faults.vehicle]           # set like parameters, after them; kept apart to be reported as faults
//! fault_neutral_start_time = 140.0
//! fault_neutral_duration = 8.0
//!
//! [[source]]                 # more signals: a constant, steps, or a cycle column
//! target = "vehicle.road_grade"
//! constant = 0.01
//! ```
//!
//! The desired speed feeds every input named `desired_speed` (or those of the FMU named by
//! `desired_speed.target`), and `desired_speed_ahead_k` of the same FMU at `k × preview_step` ahead, where
//! `preview_step` is that FMU's parameter (as set, else its start value). The grade feeds every input named
//! `road_grade` (or `grade.target`).

mod file;
mod prepare;

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};

use drive_metrics::cycle::{CycleError, DriveCycle};
use driver_model::{ControllerKind, VariantValue};
use fmi_host::cosim::{
    Connection, CosimError, Cosimulation, ParameterValue, ParticipantConfig, SourceFeed,
};
use fmi_host::fmu::{Fmu, FmuArchive, FmuError};

pub use file::{
    ControllerVariant, DesiredSpeedSpec, FmuSpec, GradeSpec, Scenario, SignalFaultSpec, SourceSpec,
};
pub use prepare::{cycle_grade, cycle_speed, with_lead_in};

/// Name of the desired-speed source (and its recorded column).
pub const DESIRED_SPEED: &str = "desired_speed";
/// Name of the grade source (and its recorded column).
pub const ROAD_GRADE: &str = "road_grade";
/// Acceleration of a lead-in ramp \[m/s²\]: 0.3, what a 40 t truck with the 16 L engine keeps up to
/// motorway speed (537 kW / (40 t × 25 m/s) ≈ 0.54 m/s² at the wheels less about 0.2 m/s² of road load).
pub const DEFAULT_LEAD_IN_ACCELERATION_MPS2: f64 = 0.3;
/// The controller runs when a scenario does not list them (and an FMU has a `controller` parameter): every
/// controller of `driver_model::ControllerKind::ALL` that tracks the desired speed, each followed by its
/// variants: today `pid`, `pi_ff` (the thesis's internal driver, no human limits), `pi_ff_human` (the same with
/// the human limits on, the baseline the MPC is judged against) and `mpc`. An open-loop controller (`hold`) is
/// left out.
pub fn default_controllers() -> Vec<String> {
    ControllerKind::ALL
        .into_iter()
        .filter(|kind| kind.tracks_speed())
        .flat_map(|kind| {
            std::iter::once(kind.name()).chain(kind.variants().iter().map(|variant| variant.name))
        })
        .map(str::to_string)
        .collect()
}

/// The built-in controller variant named `run` (`pi_ff_human`: `pi_ff` with `human_limits = true`), from the
/// variants the controllers declare.
pub fn builtin_variant(run: &str) -> Option<ControllerVariant> {
    ControllerKind::ALL.into_iter().find_map(|kind| {
        let variant = kind.variants().iter().find(|variant| variant.name == run)?;
        Some(ControllerVariant {
            controller: kind.name().to_string(),
            parameters: variant
                .parameters
                .iter()
                .map(|&(name, value)| {
                    let value = match value {
                        VariantValue::Boolean(on) => ParameterValue::Boolean(on),
                        VariantValue::Real(number) => ParameterValue::Real(number),
                        VariantValue::Integer(number) => ParameterValue::Integer(i64::from(number)),
                    };
                    (name.to_string(), value)
                })
                .collect(),
        })
    })
}
/// The parameter that selects the controller, looked up in every FMU when the scenario does not name one.
pub const CONTROLLER_PARAMETER: &str = "controller";
/// Why a scenario could not be read or built.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("scenario {}: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The TOML is malformed or has unknown or missing fields.
    #[error("scenario {origin}: {message}")]
    Parse {
        /// The file (or "text").
        origin: String,
        /// The parser's message, with line and column.
        message: String,
    },
    /// A field has a value that cannot work.
    #[error("scenario {scenario}: {reason}")]
    Invalid {
        /// The scenario name.
        scenario: String,
        /// What is wrong.
        reason: String,
    },
    /// A drive cycle could not be read.
    #[error("scenario {scenario}: {source}")]
    Cycle {
        /// The scenario name.
        scenario: String,
        /// The reader's error.
        source: CycleError,
    },
    /// An FMU could not be opened or loaded.
    #[error("scenario {scenario}: FMU `{fmu}` ({}): {source}", path.display())]
    Fmu {
        /// The scenario name.
        scenario: String,
        /// The instance name.
        fmu: String,
        /// The resolved path.
        path: PathBuf,
        /// The loader's error.
        source: Box<FmuError>,
    },
    /// The co-simulation could not be resolved (names, types, steps).
    #[error("scenario {scenario}: {source}")]
    Cosim {
        /// The scenario name.
        scenario: String,
        /// The master's error.
        source: Box<CosimError>,
    },
    /// An output file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Output {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The scenario could not be written as TOML.
    #[error("scenario {scenario}: cannot write it as TOML: {message}")]
    Write {
        /// The scenario name.
        scenario: String,
        /// The serializer's message.
        message: String,
    },
}

/// The workspace's own folder of drive cycles (`tools/cycles`, see its README for their sources and licences).
pub fn bundled_cycles_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tools/cycles")
}

/// Where relative paths of a scenario point.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioContext {
    /// Cycle files are relative to this (the repository root).
    pub repo_root: PathBuf,
    /// FMU paths are relative to this.
    pub fmu_dir: PathBuf,
}

impl ScenarioContext {
    /// The repository root found from the current directory (the nearest ancestor whose `Cargo.toml` has a
    /// `[workspace]`, else the current directory); FMUs in `fmu_dir`, else `$FMU_DIR`, else
    /// `<root>/target/fmu`.
    pub fn discover(fmu_dir: Option<PathBuf>) -> Self {
        let current = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        let repo_root = current
            .ancestors()
            .find(|dir| {
                std::fs::read_to_string(dir.join("Cargo.toml"))
                    .is_ok_and(|text| text.lines().any(|l| l.trim() == "[workspace]"))
            })
            .map(Path::to_path_buf)
            .unwrap_or(current);
        let fmu_dir = fmu_dir
            .or_else(|| std::env::var_os("FMU_DIR").map(PathBuf::from))
            .unwrap_or_else(|| repo_root.join("target").join("fmu"));
        Self { repo_root, fmu_dir }
    }

    fn cycle_path(&self, path: &str) -> PathBuf {
        self.repo_root.join(path)
    }

    /// An FMU path of a scenario, in the FMU folder.
    pub(crate) fn fmu_path(&self, path: &str) -> PathBuf {
        self.fmu_dir.join(path)
    }
}

/// Loaded FMUs by path, so that the runs of a suite share one unzipped and loaded copy of each.
#[derive(Debug, Default)]
pub struct FmuCache {
    loaded: Mutex<HashMap<PathBuf, Fmu>>,
}

impl FmuCache {
    /// The FMU at `path`, opened and loaded on first use.
    pub fn get(&self, path: &Path) -> Result<Fmu, FmuError> {
        let mut loaded = self.loaded.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(fmu) = loaded.get(path) {
            return Ok(fmu.clone());
        }
        let fmu = FmuArchive::open(path)?.load()?;
        loaded.insert(path.to_path_buf(), fmu.clone());
        Ok(fmu)
    }
}

/// Options that come from the command line rather than the file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RunOverrides {
    /// Write every FMI call to this file.
    pub call_log: Option<PathBuf>,
    /// Turn the FMUs' debug logging on.
    pub fmu_logging: bool,
    /// Print the FMUs' messages as they arrive.
    pub echo_log: bool,
}

/// One run of a scenario with one controller, resolved and ready to run.
#[derive(Debug)]
pub struct PreparedRun {
    /// The scenario name.
    pub scenario: String,
    /// The controller item, if the scenario selects one.
    pub controller: Option<String>,
    /// The resolved co-simulation.
    pub cosimulation: Cosimulation,
    /// The desired-speed cycle, if any.
    pub cycle: Option<Arc<DriveCycle>>,
    /// Which recorded columns carry the signals the metrics need.
    pub roles: Roles,
    /// Parameters of the FMU with the `speed` output that the J2951 road load needs, as they will be in the
    /// run: `mass`, `drag_area`, `rolling_resistance`, `air_density`.
    pub vehicle_parameters: BTreeMap<String, f64>,
    /// Faults set, as `fmu.parameter = value` lines, for the report.
    pub faults: Vec<String>,
    /// The metrics cover the recording from this time on \[s\] (the end of a lead-in; 0 without one).
    pub metrics_from_s: f64,
    /// How the run should end (`completed`, `stopped`, `failed`).
    pub expected_outcome: String,
}

/// A scenario run as a system of FMUs only ([`Scenario::system_parts`]), for an export.
pub struct SystemParts {
    /// The FMU instances in stepping order, with their parameters as the run sets them.
    pub participants: Vec<ParticipantConfig>,
    /// The output-to-input connections.
    pub connections: Vec<Connection>,
    /// The desired-speed cycle (its lead-in included), if the scenario has one.
    pub cycle: Option<Arc<DriveCycle>>,
    /// The inputs the desired speed feeds, each at its look-ahead (`desired_speed_ahead_k`: `k x preview_step`).
    pub desired_speed_feeds: Vec<SourceFeed>,
    /// The inputs the cycle's grade feeds.
    pub grade_feeds: Vec<SourceFeed>,
    /// The stop time \[s\].
    pub stop_time_s: f64,
}

impl PreparedRun {
    /// `scenario/controller` (or `scenario/default`).
    pub fn label(&self) -> String {
        format!(
            "{}/{}",
            self.scenario,
            self.controller.as_deref().unwrap_or("default")
        )
    }
}

/// Recorded column names of the signals the metrics and plots read, found by the variable names of this
/// project's FMUs (`speed`, `accelerator_pedal`, `brake_pedal`, `gear`, `distance`), and the grade source.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Roles {
    /// The desired speed \[m/s\].
    pub desired_speed: Option<String>,
    /// The driven speed \[m/s\].
    pub speed: Option<String>,
    /// Accelerator pedal \[%\].
    pub accelerator: Option<String>,
    /// Brake pedal \[%\].
    pub brake: Option<String>,
    /// Gear.
    pub gear: Option<String>,
    /// Distance \[m\].
    pub distance: Option<String>,
    /// Road grade (a fraction): the grade source's column.
    pub grade: Option<String>,
}
/// The scenario files of a folder (`*.toml`), sorted by name.
pub fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>, ScenarioError> {
    let read_error = |source| ScenarioError::Read {
        path: dir.to_path_buf(),
        source,
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(read_error)?
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    Ok(files)
}
