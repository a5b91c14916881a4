//! Calibrating the driver to any FMI 2.0 co-simulation vehicle FMU by its public interface only (issue 13).
//!
//! [`calibrate`] runs, for one vehicle FMU:
//!
//! 1. the [`interface`] map: which variables are the speed, the pedals and (optional) the gear, the engine
//!    speed and the road grade, in which units; the parameters to set; the mass;
//! 2. the [`experiments`] through the master (`fmi-host`), a probe first and the rest designed from it, in
//!    parallel ([`rig`], [`program`]);
//! 3. the [`driveline`] (gears, ratios, shift speeds), the vehicle [`figures`] of the PI + feed-forward (road
//!    load, full load, brake) and the identified [`model`] with its fits on the validation experiments.
//!
//! [`Calibration::files`] gives the output folder's files (`model.json`, `identification.md` with its plots,
//! `interface.json`, `pi_ff.json` and, given the packaged driver, the calibrated `Driver.fmu`:
//! [`calibrated_driver`]), which [`output::write_folder`] writes all at once. The tuning of the controllers
//! will add a step after the identification.

#![forbid(unsafe_code)]

pub mod calibrated_driver;
pub mod closed_loop;
pub mod driveline;
pub mod driver_stage;
mod error;
pub mod experiments;
pub mod figures;
pub mod holdout;
pub mod interface;
pub mod model;
pub mod output;
pub mod program;
pub mod remote;
mod report;
pub mod rig;
pub mod stats;
pub mod structured;
pub mod tuning;

use std::path::{Path, PathBuf};
use std::time::Instant;

use fmi_host::fmu::FmuArchive;
use serde::Serialize;
use vehicle_ident::identified::IdentifiedModel;

pub use error::CalibrationError;

use driveline::DrivelineEstimate;
use experiments::{Experiment, ProbeFindings, Role};
use figures::VehicleFigures;
use interface::{Interface, InterfaceMap};
use model::FitRow;
use output::OutputFile;
use rig::Rig;

/// Standard gravity \[m/s²\].
const GRAVITY_MPS2: f64 = 9.81;

/// What `fmu-tools calibrate` is asked to do.
#[derive(Debug, Clone)]
pub struct CalibrateOptions {
    /// The vehicle FMU.
    pub fmu: PathBuf,
    /// The interface map (TOML); `None`: this project's names.
    pub interface: Option<PathBuf>,
    /// Sample time of the experiments' records and of the identified model \[s\].
    pub sample_time_s: f64,
    /// The command line, recorded in the model file's provenance.
    pub command: String,
    /// The packaged driver to write a calibrated copy of (`Driver.fmu` in the output); `None`: no copy.
    pub driver_fmu: Option<PathBuf>,
    /// Cycles no step of the calibration uses, on which the copy is compared with the shipped driver
    /// (`report.md`); empty: no comparison.
    pub holdout: Vec<closed_loop::CycleSpan>,
    /// How the controllers are tuned on the calibration cycles; `None`: they keep the shipped gains.
    pub tuning: Option<tuning::TuningOptions>,
}

impl CalibrateOptions {
    /// The defaults for `fmu`: this project's names, a 0.1 s model.
    pub fn new(fmu: PathBuf) -> Self {
        Self {
            fmu,
            interface: None,
            sample_time_s: 0.1,
            command: "fmu-tools calibrate".into(),
            driver_fmu: None,
            holdout: Vec::new(),
            tuning: None,
        }
    }
}

/// What the calibration reports while it runs.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress<'a> {
    /// A stage begins, with this many steps (experiments).
    Stage {
        /// The stage.
        name: &'a str,
        /// Its steps.
        steps: usize,
    },
    /// A step of the current stage is done.
    Step(&'a str),
    /// The current stage is done, after this long \[s\].
    Done(f64),
}

/// Everything phase 1 of a calibration found.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// The command line.
    pub command: String,
    /// The FMU's file name.
    pub fmu_file: String,
    /// What is connected.
    pub interface: Interface,
    /// Sample time \[s\].
    pub sample_time_s: f64,
    /// The vehicle's communication step \[s\].
    pub step_s: f64,
    /// What the probe found.
    pub findings: ProbeFindings,
    /// Every experiment, the probe first.
    pub experiments: Vec<Experiment>,
    /// The driveline.
    pub driveline: DrivelineEstimate,
    /// The feed-forward's figures.
    pub figures: VehicleFigures,
    /// The identified model.
    pub model: IdentifiedModel,
    /// The ARX model of `fmu-tools identify`'s structure on the same experiments (compared in the fit table;
    /// the MPC may predict with it, see [`driver_stage::MpcModel`]).
    pub arx_model: IdentifiedModel,
    /// Which model the calibrated driver's MPC predicts with.
    pub mpc_model: driver_stage::MpcModel,
    /// The MPC tuned on the other model (not shipped), for the report.
    pub mpc_alternative: Option<tuning::Tuned>,
    /// The MPC's pedal-reversal cap on each calibration cycle \[1/km\] (from the tuned PID's), for the report.
    pub mpc_reversal_caps_per_km: Option<Vec<f64>>,
    /// The model's speed over each experiment.
    pub simulated: Vec<Vec<f64>>,
    /// The fit table.
    pub fits: Vec<FitRow>,
    /// The model structures compared: (structure, validation fit, estimation fit) \[%\].
    pub comparison: Vec<StructureFit>,
    /// Wall time per stage \[s\].
    pub timings: Vec<(String, f64)>,
    /// The calibrated copy of the packaged driver (`Driver.fmu` in the output).
    pub calibrated_driver: Option<calibrated_driver::CalibratedDriver>,
    /// The copy against the shipped driver on the held-out cycles.
    pub before_after: Option<holdout::BeforeAfter>,
    /// Each controller's tuning (empty when not tuned).
    pub tuned: Vec<tuning::Tuned>,
}

/// `interface.json`: what is connected and how the calibration reads the vehicle.
#[derive(Debug, Serialize)]
struct InterfaceReport<'a> {
    description: &'static str,
    fmu: &'a str,
    command: &'a str,
    sample_time_s: f64,
    communication_step_s: f64,
    #[serde(flatten)]
    interface: &'a Interface,
    gear_source: driveline::GearSource,
    ratio_source: driveline::RatioSource,
    driveline_notes: &'a [String],
}

/// Runs phase 1 of a calibration: interface, experiments, driveline, figures, model and fits.
pub fn calibrate(
    options: &CalibrateOptions,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Calibration, CalibrationError> {
    let (min_s, max_s) = vehicle_ident::identified::SAMPLE_TIME_RANGE_S;
    let ts = options.sample_time_s;
    let whole_us = (ts * 1e6).round();
    if !(min_s..=max_s).contains(&ts) || (whole_us - ts * 1e6).abs() > 1e-6 {
        return Err(CalibrationError::Options(format!(
            "--sample-time {ts} s must be a whole number of microseconds from {min_s} to {max_s} s"
        )));
    }
    if let Some(driver) = &options.driver_fmu {
        // Found out before the experiments, not after them.
        if !driver.is_file() {
            return Err(CalibrationError::Options(format!(
                "the driver FMU {} to calibrate a copy of does not exist (package it with `fmu-tools package`)",
                driver.display()
            )));
        }
    }
    let mut timings = Vec::new();
    let mut clock = Instant::now();
    let mut lap = |stage: &str, timings: &mut Vec<(String, f64)>| {
        let seconds = clock.elapsed().as_secs_f64();
        timings.push((stage.to_string(), seconds));
        progress(Progress::Done(seconds));
        clock = Instant::now();
    };

    progress(Progress::Stage {
        name: "interface",
        steps: 1,
    });
    let fmu = FmuArchive::open(&options.fmu)
        .and_then(FmuArchive::load)
        .map_err(|e| CalibrationError::Fmu(e.to_string()))?;
    let map = match &options.interface {
        Some(path) => InterfaceMap::load(path)?,
        None => InterfaceMap::default(),
    };
    let interface = map.resolve(fmu.model_description())?;
    let rig = Rig::new(fmu, interface, ts);
    lap("interface", &mut timings);

    progress(Progress::Stage {
        name: "probe",
        steps: 1,
    });
    let probe = experiments::run(&rig, &experiments::probe())?;
    let findings = experiments::probe_findings(&rig.interface, &probe.record)?;
    progress(Progress::Step(&probe.record.name));
    lap("probe (full accelerator, coast-down)", &mut timings);

    let designs = experiments::designs(&findings);
    progress(Progress::Stage {
        name: "experiments",
        steps: designs.len(),
    });
    let rest = experiments::run_all(&rig, &designs, &|name| progress(Progress::Step(name)))?;
    let mut all = vec![probe];
    all.extend(rest);
    lap(
        &format!("{} experiments in parallel", designs.len()),
        &mut timings,
    );

    progress(Progress::Stage {
        name: "identification",
        steps: 1,
    });
    let estimation: Vec<&Experiment> = all.iter().filter(|e| e.role == Role::Estimation).collect();
    let driveline = driveline::estimate(&estimation, &rig.interface, ts)?;
    let figures = figures::estimate(&estimation, &driveline, &rig.interface)?;
    // The ARX model of `fmu-tools identify`'s structure, for comparison; the structured model is the one
    // written.
    let arx = model::identify(&estimation, &driveline, ts)?;
    let (start, parameters) = structured::fit(&estimation, &driveline, &figures, ts)?;
    let (mut model, shift_note) = model::choose_shift_speeds(
        structured::model_file(&parameters, &driveline, ts),
        &estimation,
        &driveline,
    )?;
    let mut driveline = driveline;
    if let Some(note) = shift_note {
        driveline.driveline = model.driveline.clone();
        driveline.notes.push(note);
    }
    let simulated = model::simulate_all(&model, &all)?;
    let fits = model::fit_table(&all, &simulated);
    let comparison = structure_comparison(
        &all,
        &[
            ("ARX as `fmu-tools identify` fits it (2 poles, gas 2, brake 1, constant, gas offset, air drag), least squares", &arx),
            ("structured model at the vehicle figures (the search's start)", &structured::model_file(&start, &driveline, ts)),
        ],
        &fits,
    )?;
    model.description = format!(
        "Vehicle model of {} identified by fmu-tools calibrate from its interface only, at {ts} s",
        rig.interface.model_name
    );
    model.provenance.command = options.command.clone();
    model.provenance.truck_parameters = model::recorded_parameters(&rig.interface.parameters);
    model.provenance.method = format!(
        "longitudinal balance with first-order traction and brake lags (3 states), gas scaled by the gear ratio, \
         engine drag as a gas offset, constant and air-drag road load; {parameters:?}; fitted by the simulation \
         error (Nelder-Mead) from the vehicle figures; data: {} estimation \
         experiments ({:.0} s) through the FMU's interface ({})",
        estimation.len(),
        estimation.iter().map(|e| e.record.duration_s()).sum::<f64>(),
        rig.interface.describe()
    );
    model.provenance.fits = model::recorded_fits(&fits);
    model.validate().map_err(|e| {
        CalibrationError::NotIdentifiable(format!("the identified model is not usable: {e}"))
    })?;
    let arx = described_arx(arx, &model, &all, &rig.interface.model_name, ts)?;
    lap("identification", &mut timings);

    let mut calibration = Calibration {
        command: options.command.clone(),
        fmu_file: file_name(&options.fmu),
        interface: rig.interface,
        sample_time_s: ts,
        step_s: rig.step_s,
        findings,
        experiments: all,
        driveline,
        figures,
        model,
        simulated,
        fits,
        comparison,
        timings,
        arx_model: arx,
        mpc_model: driver_stage::MpcModel::Structured,
        mpc_alternative: None,
        mpc_reversal_caps_per_km: None,
        calibrated_driver: None,
        before_after: None,
        tuned: Vec::new(),
    };
    if let Some(driver) = &options.driver_fmu {
        driver_stage::run(driver, options, &mut calibration, progress)?;
    }
    Ok(calibration)
}

/// The file name of `path` (the whole path when it has none), as the reports name the FMU.
fn file_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// The ARX model as a model file of its own: described, with the structured model's provenance and its own
/// fits (the MPC may predict with it).
fn described_arx(
    mut arx: IdentifiedModel,
    model: &IdentifiedModel,
    all: &[Experiment],
    model_name: &str,
    ts: f64,
) -> Result<IdentifiedModel, CalibrationError> {
    arx.description = format!(
        "ARX vehicle model of {model_name} identified by fmu-tools calibrate from its interface only, at {ts} s"
    );
    arx.provenance.command = model.provenance.command.clone();
    arx.provenance.truck_parameters = model.provenance.truck_parameters.clone();
    arx.provenance.fits =
        model::recorded_fits(&model::fit_table(all, &model::simulate_all(&arx, all)?));
    Ok(arx)
}

/// One row of the structures compared: (structure, validation fit, estimation fit) \[%\].
pub type StructureFit = (String, Option<f64>, Option<f64>);

/// The fit table's summary per model structure: (structure, validation fit, estimation fit) \[%\] for each
/// candidate, then the written model's (`fits`).
fn structure_comparison(
    all: &[Experiment],
    candidates: &[(&str, &IdentifiedModel)],
    fits: &[FitRow],
) -> Result<Vec<StructureFit>, CalibrationError> {
    let summary = |rows: &[FitRow]| {
        let pick = |name: &str| {
            rows.iter()
                .find(|r| r.data_set == name)
                .and_then(|r| r.fit_percent)
        };
        (pick(model::ALL_VALIDATION), pick(model::ALL_ESTIMATION))
    };
    let mut comparison = Vec::new();
    for (name, candidate) in candidates {
        let rows = model::fit_table(all, &model::simulate_all(candidate, all)?);
        let (validation_fit, estimation_fit) = summary(&rows);
        comparison.push((name.to_string(), validation_fit, estimation_fit));
    }
    let (validation_fit, estimation_fit) = summary(fits);
    comparison.push((
        "structured model fitted by its simulation error (written)".to_string(),
        validation_fit,
        estimation_fit,
    ));
    Ok(comparison)
}

impl Calibration {
    /// The files of the output folder: `model.json`, `interface.json`, `pi_ff.json`, `identification.md` and
    /// its plots under `plots/`.
    pub fn files(&self) -> Result<Vec<OutputFile>, CalibrationError> {
        let json = |value: &dyn erased::Json| value.to_json();
        let mut files = vec![
            OutputFile::text(
                "model.json",
                self.model
                    .to_json()
                    .map_err(|e| CalibrationError::Output(e.to_string()))?,
            ),
            OutputFile::text(
                output::MARKER_FILE,
                json(&InterfaceReport {
                    description:
                        "What fmu-tools calibrate connected on this vehicle FMU and how it reads it",
                    fmu: &self.fmu_file,
                    command: &self.command,
                    sample_time_s: self.sample_time_s,
                    communication_step_s: self.step_s,
                    interface: &self.interface,
                    gear_source: self.driveline.gear_source,
                    ratio_source: self.driveline.ratio_source,
                    driveline_notes: &self.driveline.notes,
                })?,
            ),
            OutputFile::text("pi_ff.json", json(&self.figures)?),
        ];
        files.extend(report::identification(self)?);
        if let Some(copy) = &self.calibrated_driver {
            files.push(OutputFile {
                path: "Driver.fmu".into(),
                bytes: copy.fmu.clone(),
            });
            files.extend(report::calibration(self)?);
        }
        Ok(files)
    }

    /// What the calibrated driver's `resources/calibration.json` holds: the feed-forward's vehicle figures,
    /// the gain scheduling and shift forecast only where the signals they need are connected, and the
    /// identified model.
    pub fn driver_calibration(&self) -> calibrated_driver::CalibrationFile {
        let mut start_values = std::collections::BTreeMap::new();
        if let Ok(serde_json::Value::Object(figures)) =
            serde_json::to_value(&self.figures.parameters)
        {
            start_values.extend(figures);
        }
        // Without the engine speed the total ratio is the start value's and the scaling would be wrong;
        // without the gear no shift can be forecast.
        start_values.insert(
            "gas_gain_scheduling".into(),
            self.interface.engine_speed.is_some().into(),
        );
        start_values.insert(
            "mpc_shift_forecast".into(),
            self.interface.gear.is_some().into(),
        );
        for tuned in &self.tuned {
            for (name, value) in &tuned.values {
                start_values.insert(name.clone(), (*value).into());
            }
        }
        calibrated_driver::CalibrationFile {
            description: format!(
                "The defaults of this Driver.fmu, calibrated by fmu-tools calibrate to {}",
                self.interface.model_name
            ),
            vehicle: format!("{} ({})", self.fmu_file, self.interface.model_name),
            command: self.command.clone(),
            start_values,
            notes: Vec::new(),
            prediction_model: match self.mpc_model {
                driver_stage::MpcModel::Structured => self.model.clone(),
                driver_stage::MpcModel::Arx => self.arx_model.clone(),
            },
        }
    }

    /// Writes [`Self::files`] into `dir` all at once (see [`output::write_folder`]).
    pub fn write(&self, dir: &Path) -> Result<(), CalibrationError> {
        output::write_folder(dir, &self.files()?)
    }
}

/// Pretty JSON of any serialisable value, as a [`CalibrationError`] when it cannot be written.
mod erased {
    use crate::CalibrationError;

    pub trait Json {
        fn to_json(&self) -> Result<String, CalibrationError>;
    }

    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> Result<String, CalibrationError> {
            let mut text = serde_json::to_string_pretty(self)
                .map_err(|e| CalibrationError::Output(format!("cannot write JSON: {e}")))?;
            text.push('\n');
            Ok(text)
        }
    }
}
