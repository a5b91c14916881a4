//! `fmu-tools calibrate`: its arguments, the progress it shows and what it prints (the work is
//! `driver-calibration`'s).

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use std::sync::Arc;

use drive_metrics::cycle::DriveCycle;
use driver_calibration::closed_loop::CycleSpan;
use driver_calibration::remote::{run_task, DaskTarget, RunTask, BRIDGE_SCRIPT};
use driver_calibration::tuning::{ObjectiveWeights, TuningOptions};
use driver_calibration::{calibrate, CalibrateOptions, CalibrationError, Progress};

use crate::scenario::ScenarioContext;

/// The held-out cycles in tools/cycles when none is given: a transient truck cycle and an urban one.
const DEFAULT_HOLDOUT: [&str; 2] = ["arb_transient.csv", "udds.csv"];
/// The calibration cycles in tools/cycles when none is given: a light-duty transient and a highway cycle.
const DEFAULT_TUNING: [&str; 2] = ["wltc_class3b.csv", "hwfet.csv"];

/// The cycles given, else those of `defaults` in tools/cycles that are there.
fn cycle_paths(given: &[PathBuf], defaults: &[&str]) -> Vec<PathBuf> {
    if given.is_empty() {
        let cycles = ScenarioContext::discover(None)
            .repo_root
            .join("tools/cycles");
        defaults
            .iter()
            .map(|name| cycles.join(name))
            .filter(|path| path.is_file())
            .collect()
    } else {
        given.to_vec()
    }
}

/// The spans of the cycles at `paths`, each at most `seconds` long when given.
fn spans(paths: &[PathBuf], seconds: Option<f64>) -> Result<Vec<CycleSpan>, String> {
    paths
        .iter()
        .map(|path| {
            let cycle = Arc::new(
                DriveCycle::read_csv(path).map_err(|e| format!("{}: {e}", path.display()))?,
            );
            Ok(match seconds {
                Some(seconds) => CycleSpan::first(Arc::clone(&cycle), seconds.min(cycle.end_s())),
                None => CycleSpan::whole(cycle),
            })
        })
        .collect()
}
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `fmu-tools calibrate` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct CalibrateArgs {
    /// The vehicle FMU (FMI 2.0 co-simulation).
    pub fmu: PathBuf,
    /// The interface map (TOML): which variables are the speed, the pedals, the gear, the engine speed and the
    /// road grade, in which units, which parameters to set, the mass (docs/calibration.md). Default: this
    /// project's names (speed, accelerator_pedal, brake_pedal, gear, engine_speed, road_grade).
    #[arg(long)]
    pub interface: Option<PathBuf>,
    /// Output folder (written all at once at the end; default out/calibration/<model name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The packaged driver to write a calibrated copy of, `<out>/Driver.fmu` (default: Driver.fmu in `$FMU_DIR`,
    /// else in `<repo>/target/fmu`).
    #[arg(long, value_name = "DRIVER.fmu")]
    pub driver: Option<PathBuf>,
    /// Write no calibrated Driver.fmu (the identification alone).
    #[arg(long, conflicts_with = "driver")]
    pub no_driver: bool,
    /// A held-out drive cycle (CSV `time_s,speed_mps,grade`) on which the calibrated driver is compared with
    /// the shipped one in `report.md` (repeatable; default: the ARB transient and UDDS of tools/cycles).
    #[arg(long, value_name = "CYCLE.csv")]
    pub holdout: Vec<PathBuf>,
    /// Drive only the first S seconds of each held-out cycle.
    #[arg(long, value_name = "S")]
    pub holdout_seconds: Option<f64>,
    /// A calibration cycle the controllers are tuned on (repeatable; default: WLTC class 3b and HWFET of
    /// tools/cycles). Never one of the held-out cycles.
    #[arg(long, value_name = "CYCLE.csv")]
    pub tune_cycle: Vec<PathBuf>,
    /// Drive the first S seconds of each calibration cycle in each tuning evaluation.
    #[arg(long, value_name = "S", default_value_t = 600.0)]
    pub tune_seconds: f64,
    /// Nelder-Mead iterations per search.
    #[arg(long, value_name = "N", default_value_t = 30)]
    pub tune_iterations: u64,
    /// Searches per controller after the first, each from the best point so far with a fresh simplex.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub tune_restarts: u64,
    /// Keep the shipped controller gains (the calibrated driver gets the vehicle figures and model only).
    #[arg(long)]
    pub no_tuning: bool,
    /// Sample time of the experiments and of the identified model [s].
    #[arg(long, default_value_t = 0.1)]
    pub sample_time: f64,
    /// Run the tuning's closed-loop runs on the Dask scheduler at ADDRESS (`tcp://HOST:8786`) instead of this
    /// machine's cores; the identification and the held-out comparison still run here (docs/calibration.md).
    #[arg(long, value_name = "ADDRESS")]
    pub dask: Option<String>,
    /// With --dask: the Python with dask and distributed that talks to the scheduler (default: the
    /// repository's .venv/bin/python, else python3).
    #[arg(long, value_name = "PYTHON", requires = "dask")]
    pub dask_python: Option<PathBuf>,
    /// With --dask: the fmu-tools binary on the workers, the same path on each (default: this one's path).
    #[arg(long, value_name = "PATH", requires = "dask")]
    pub dask_fmu_tools: Option<PathBuf>,
    /// No progress bars (they are off anyway when stderr is not a terminal).
    #[arg(long)]
    pub quiet: bool,
}

impl CalibrateArgs {
    /// The held-out cycles and the tuning: as given, else the defaults of tools/cycles that are there; a
    /// cycle both held out and tuned on is refused.
    fn cycles(&self) -> Result<(Vec<CycleSpan>, Option<TuningOptions>), String> {
        for (option, seconds) in [
            ("--holdout-seconds", self.holdout_seconds.unwrap_or(1.0)),
            ("--tune-seconds", self.tune_seconds),
        ] {
            if !(seconds.is_finite() && seconds > 0.0) {
                return Err(format!(
                    "{option} {seconds} must be a positive number of seconds"
                ));
            }
        }
        let holdout = cycle_paths(&self.holdout, &DEFAULT_HOLDOUT);
        let holdout_spans = spans(&holdout, self.holdout_seconds)?;
        if self.no_tuning {
            return Ok((holdout_spans, None));
        }
        let tuning = cycle_paths(&self.tune_cycle, &DEFAULT_TUNING);
        let tuning_spans = spans(&tuning, Some(self.tune_seconds))?;
        for span in &tuning_spans {
            if holdout_spans
                .iter()
                .any(|h| h.cycle.name == span.cycle.name)
            {
                return Err(format!(
                    "{} is both a held-out cycle and a calibration cycle: the comparison must be on cycles \
                     the tuning never drove",
                    span.cycle.name
                ));
            }
        }
        if tuning_spans.is_empty() {
            return Err(
                "no calibration cycle to tune on (give --tune-cycle, or --no-tuning)".into(),
            );
        }
        Ok((
            holdout_spans,
            Some(TuningOptions {
                spans: tuning_spans,
                iterations: self.tune_iterations,
                restarts: self.tune_restarts,
                weights: ObjectiveWeights::default(),
                dask: self.dask_target()?,
            }),
        ))
    }

    /// Where the tuning runs with --dask: the bridge's Python and folder here, the workers' fmu-tools.
    fn dask_target(&self) -> Result<Option<DaskTarget>, String> {
        let Some(address) = &self.dask else {
            return Ok(None);
        };
        let repo_root = ScenarioContext::discover(None).repo_root;
        if !repo_root.join(BRIDGE_SCRIPT).is_file() {
            return Err(format!(
                "--dask needs this repository's {BRIDGE_SCRIPT} (the bridge to the scheduler), not found under {}",
                repo_root.display()
            ));
        }
        let python = self.dask_python.clone().unwrap_or_else(|| {
            let venv = repo_root.join(".venv/bin/python");
            if venv.is_file() {
                venv
            } else {
                PathBuf::from("python3")
            }
        });
        let worker_fmu_tools = match &self.dask_fmu_tools {
            Some(path) => path.clone(),
            None => std::env::current_exe().map_err(|e| {
                format!("--dask: cannot tell this fmu-tools' path ({e}); give --dask-fmu-tools")
            })?,
        };
        Ok(Some(DaskTarget {
            address: address.clone(),
            python,
            python_root: repo_root,
            worker_fmu_tools,
        }))
    }

    /// The options, with the command line recorded in the model file (file names only, so the same
    /// calibration records the same command wherever it runs).
    pub fn options(&self) -> CalibrateOptions {
        let name = |path: &PathBuf| {
            path.file_name().map_or_else(
                || path.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            )
        };
        let mut command = format!("fmu-tools calibrate {}", name(&self.fmu));
        if let Some(map) = &self.interface {
            command.push_str(&format!(" --interface {}", name(map)));
        }
        command.push_str(&format!(" --sample-time {}", self.sample_time));
        let driver_fmu = if self.no_driver {
            None
        } else {
            Some(
                self.driver
                    .clone()
                    .unwrap_or_else(|| ScenarioContext::discover(None).fmu_dir.join("Driver.fmu")),
            )
        };
        CalibrateOptions {
            fmu: self.fmu.clone(),
            interface: self.interface.clone(),
            sample_time_s: self.sample_time,
            command,
            driver_fmu,
            holdout: Vec::new(),
            tuning: None,
        }
    }
}

/// Runs `fmu-tools calibrate`; the exit code says why it failed (2 interface map refused, 3 the vehicle cannot
/// be identified, 4 an FMU error in an experiment, 1 anything else).
pub fn calibrate_command(args: &CalibrateArgs) -> ExitCode {
    let started = Instant::now();
    let bar = if args.quiet {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
    } else {
        ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix:>15} [{bar:30}] {pos}/{len} {msg} {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.enable_steady_tick(Duration::from_millis(200));
    let stage = Mutex::new(String::new());
    let progress = |event: Progress<'_>| match event {
        Progress::Stage { name, steps } => {
            bar.reset();
            bar.set_length(steps as u64);
            bar.set_prefix(name.to_string());
            if let Ok(mut s) = stage.lock() {
                *s = name.to_string();
            }
        }
        Progress::Step(what) => {
            bar.set_message(what.to_string());
            bar.inc(1);
        }
        Progress::Done(seconds) => {
            let name = stage.lock().map(|s| s.clone()).unwrap_or_default();
            bar.println(format!("{name}: {seconds:.1} s"));
        }
    };
    let mut options = args.options();
    if options.driver_fmu.is_some() {
        match args.cycles() {
            Ok((holdout, tuning)) => {
                options.holdout = holdout;
                options.tuning = tuning;
            }
            Err(message) => {
                bar.finish_and_clear();
                eprintln!("error: {message}");
                eprintln!("nothing was written");
                return ExitCode::from(1);
            }
        }
    }
    let result = calibrate(&options, &progress).and_then(|calibration| {
        let out = args.out.clone().unwrap_or_else(|| {
            PathBuf::from("out/calibration").join(&calibration.interface.model_name)
        });
        calibration.write(&out)?;
        Ok((calibration, out))
    });
    bar.finish_and_clear();
    match result {
        Ok((calibration, out)) => {
            println!("{}", calibration.interface.describe());
            for note in &calibration.driveline.notes {
                println!("  {note}");
            }
            println!("\n| data set | set | fit % | RMS km/h |\n|---|---|---:|---:|");
            for row in &calibration.fits {
                println!(
                    "| {} | {:?} | {} | {:.2} |",
                    row.data_set,
                    row.role,
                    row.fit_percent.map_or("-".into(), |f| format!("{f:.1}")),
                    row.rms_error_kmh
                );
            }
            println!("\n| structure | validation fit % | estimation fit % |\n|---|---:|---:|");
            for (name, validation, estimation) in &calibration.comparison {
                let f = |v: &Option<f64>| v.map_or("-".into(), |f| format!("{f:.1}"));
                println!("| {name} | {} | {} |", f(validation), f(estimation));
            }
            if !calibration.tuned.is_empty() {
                println!("\n| tuned | objective shipped -> tuned | values |\n|---|---|---|");
            }
            for tuned in &calibration.tuned {
                let values: Vec<String> = tuned
                    .values
                    .iter()
                    .map(|(name, value)| format!("{name} = {value:.4}"))
                    .collect();
                println!(
                    "| {} | {:.3} -> {:.3} | {} |",
                    tuned.controller,
                    tuned.start_objective,
                    tuned.objective,
                    values.join(", ")
                );
            }
            if let Some(table) = &calibration.before_after {
                println!(
                    "\nHeld-out cycles, shipped -> calibrated Driver.fmu:\n{}",
                    table.markdown()
                );
            }
            let driver = if calibration.calibrated_driver.is_some() {
                ", Driver.fmu, report.md"
            } else {
                ""
            };
            println!(
                "\nwrote {} (model.json, identification.md, interface.json, pi_ff.json{driver}) in {:.1} s",
                out.display(),
                started.elapsed().as_secs_f64()
            );
            ExitCode::SUCCESS
        }
        Err(error) => {
            eprintln!("error: {error}");
            let section = match error {
                CalibrationError::Dask(_) => "Tuning on a Dask cluster",
                _ => "When identification fails",
            };
            eprintln!("nothing was written (see docs/calibration.md, \"{section}\")");
            ExitCode::from(exit_code(&error))
        }
    }
}

/// `fmu-tools tuning-run TASK.json`: one closed-loop run of a tuning on Dask, as a worker runs it; prints its
/// outcome as JSON (a failed run is an outcome). Exit 1 when the task cannot be run at all.
pub fn tuning_run_command(task: &std::path::Path) -> ExitCode {
    let outcome = std::fs::read_to_string(task)
        .map_err(|e| format!("cannot read {}: {e}", task.display()))
        .and_then(|text| {
            serde_json::from_str::<RunTask>(&text)
                .map_err(|e| format!("{} is not a tuning task: {e}", task.display()))
        })
        .and_then(|task| run_task(&task).map_err(|e| e.to_string()))
        .and_then(|outcome| serde_json::to_string(&outcome).map_err(|e| e.to_string()));
    match outcome {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}

fn exit_code(error: &CalibrationError) -> u8 {
    error.exit_code()
}
