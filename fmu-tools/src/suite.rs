//! Running scenarios: one run (`fmu-tools run`) and the whole suite in parallel (`fmu-tools suite`), each
//! run writing `<out>/<scenario>/<controller>/{trace.csv, metrics.json, plot.png}`, the suite also
//! `<out>/report.md`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;

use crate::report::{
    markdown_report, metrics_trace, plot_comparison, plot_font, plot_run, trace_from,
    write_metrics_json, write_trace_csv, PlotOptions, RunSummary,
};
use crate::scenario::{
    scenario_files, FmuCache, PreparedRun, Roles, RunOverrides, Scenario, ScenarioContext,
    ScenarioError,
};
use drive_metrics::metrics::{MetricSettings, Metrics, Trace};
use fmi_host::cosim::Recording;

/// Metric settings for a run: the defaults with the vehicle's mass, drag area, rolling resistance and air
/// density as the run sets them (the J2951 road load).
pub fn metric_settings(vehicle_parameters: &BTreeMap<String, f64>) -> MetricSettings {
    let mut settings = MetricSettings::default();
    let get = |name: &str| vehicle_parameters.get(name).copied();
    if let Some(mass) = get("mass") {
        settings.vehicle_mass_kg = mass;
    }
    if let Some(area) = get("drag_area") {
        settings.drag_area_m2 = area;
    }
    if let Some(crr) = get("rolling_resistance") {
        settings.rolling_resistance = crr;
    }
    if let Some(rho) = get("air_density") {
        settings.air_density_kg_m3 = rho;
    }
    settings
}

/// The metrics of a recorded run, computed as for every run of the suite: on the columns of `roles`, from
/// `metrics_from_s` on (the end of a lead-in), with `settings` (see [`metric_settings`]). Gives the whole trace
/// too (for the plot) when the columns are there, and `Err` saying why there are no metrics (wall time left
/// empty).
pub fn run_metrics(
    recording: &Recording,
    roles: &Roles,
    settings: &MetricSettings,
    metrics_from_s: f64,
) -> (Option<Trace>, Result<Metrics, String>) {
    match metrics_trace(recording, roles) {
        Ok(trace) => {
            let metrics = Metrics::compute(&trace_from(&trace, metrics_from_s), settings)
                .map_err(|e| e.to_string());
            (Some(trace), metrics)
        }
        Err(e) => (None, Err(e)),
    }
}

/// Runs one prepared run and writes its files into `folder` (created): the trace CSV, the metrics JSON and
/// the plot. `progress` gets the simulated time about once per simulated second. Only a run that could not
/// start is an `Err`; a run that failed midway still writes what it has.
pub fn execute(
    prepared: PreparedRun,
    folder: &Path,
    relative_folder: &str,
    progress: &mut dyn FnMut(f64),
) -> Result<RunSummary, String> {
    let label = prepared.label();
    std::fs::create_dir_all(folder)
        .map_err(|e| format!("{label}: cannot create {}: {e}", folder.display()))?;
    let PreparedRun {
        scenario,
        controller,
        cosimulation,
        roles,
        vehicle_parameters,
        faults,
        metrics_from_s,
        expected_outcome,
        ..
    } = prepared;
    let result = cosimulation
        .run_with_progress(progress)
        .map_err(|e| format!("{label}: {e}"))?;

    let mut notes = Vec::new();
    let trace_path = folder.join("trace.csv");
    if let Err(e) = write_trace_csv(&result.recording, &trace_path) {
        notes.push(format!("cannot write {}: {e}", trace_path.display()));
    }
    let settings = metric_settings(&vehicle_parameters);
    let (trace, metrics) = run_metrics(&result.recording, &roles, &settings, metrics_from_s);
    let metrics = match metrics {
        Ok(mut metrics) => {
            metrics.set_wall_time(result.stats.wall_time_s);
            Some(metrics)
        }
        Err(e) => {
            notes.push(format!("no metrics: {e}"));
            None
        }
    };
    if metrics_from_s > 0.0 {
        notes.push(format!(
            "metrics from t = {metrics_from_s} s on, after the lead-in from rest"
        ));
    }
    let mut has_plot = false;
    if let Some(trace) = trace.filter(|t| t.len() >= 2) {
        let font = plot_font();
        if let Err(why) = font {
            notes.push(why.to_string());
        }
        let options = PlotOptions {
            text: font.is_ok(),
            band_tolerance_kmh: settings.band_tolerance_kmh,
            band_half_window_s: settings.band_half_window_s,
            ..PlotOptions::default()
        };
        let title = format!("{scenario}, {}", controller.as_deref().unwrap_or("default"));
        match plot_run(&trace, &title, &options, &folder.join("plot.png")) {
            Ok(()) => has_plot = true,
            Err(e) => notes.push(format!("no plot: {e}")),
        }
    }
    let warnings: Vec<String> = result
        .messages
        .iter()
        .filter(|m| m.status != fmi_host::fmu::Status::Ok)
        .take(5)
        .map(|m| format!("FMU message: {m}"))
        .collect();
    notes.extend(warnings);

    let summary = RunSummary {
        scenario,
        controller,
        outcome: result.outcome.to_string(),
        completed: result.outcome.is_completed(),
        failed: result.outcome.is_failed(),
        as_expected: match expected_outcome.as_str() {
            "stopped" => matches!(result.outcome, fmi_host::cosim::Outcome::Stopped { .. }),
            "failed" => result.outcome.is_failed(),
            _ => result.outcome.is_completed(),
        },
        stats: Some(result.stats),
        metrics,
        notes,
        faults,
        folder: relative_folder.to_string(),
        has_plot,
    };
    let json_path = folder.join("metrics.json");
    if let Err(e) = write_metrics_json(&summary, &settings, &json_path) {
        let mut summary = summary;
        summary
            .notes
            .push(format!("cannot write {}: {e}", json_path.display()));
        return Ok(summary);
    }
    Ok(summary)
}

/// Options of [`run_suite`].
#[derive(Debug, Clone)]
pub struct SuiteOptions {
    /// Folder of the scenario files (default `<repo>/tools/scenarios`).
    pub scenarios_dir: PathBuf,
    /// Output folder (default `out`).
    pub out_dir: PathBuf,
    /// Parallel runs (default: the number of cores).
    pub jobs: Option<usize>,
    /// Where relative paths point.
    pub context: ScenarioContext,
    /// Show progress bars on stderr (default true; hidden when stderr is not a terminal).
    pub progress: bool,
}

/// What a suite gives.
#[derive(Debug, Clone)]
pub struct SuiteReport {
    /// Every run, in scenario-file then controller order.
    pub runs: Vec<RunSummary>,
    /// Wall time of the whole suite \[s\].
    pub wall_time_s: f64,
    /// What it ran on, as the run began ([`crate::machine::description`]).
    pub machine: String,
    /// Notes for the report (a missing font, ...).
    pub notes: Vec<String>,
    /// The Markdown report written.
    pub report_path: PathBuf,
}

impl SuiteReport {
    /// Whether every run reached its stop time.
    pub fn all_completed(&self) -> bool {
        self.runs.iter().all(|r| r.completed)
    }

    /// Whether every run ended as its scenario expects (fault scenarios may expect an FMU to stop the run).
    pub fn all_as_expected(&self) -> bool {
        self.runs.iter().all(|r| r.as_expected)
    }
}

/// One run of a suite: a scenario with one of its controllers, prepared (or why it could not be).
#[derive(Debug)]
pub struct SuiteJob {
    /// The scenario name.
    pub scenario: String,
    /// The controller run (`None`: the scenario sets none).
    pub controller: Option<String>,
    /// The run, ready to start, or why it cannot.
    pub prepared: Result<PreparedRun, String>,
}

/// Every (scenario, controller) run of `scenarios`, each with its controllers
/// ([`Scenario::controller_runs`]), prepared up front so that a bad scenario is reported before the long runs
/// start and the runs can be spread over the workers.
pub fn prepare_jobs(
    scenarios: &[Scenario],
    context: &ScenarioContext,
    fmus: &FmuCache,
) -> Vec<SuiteJob> {
    let mut jobs = Vec::new();
    for scenario in scenarios {
        let controllers = match scenario.controller_runs(context, fmus) {
            Ok(c) => c,
            Err(e) => {
                jobs.push(SuiteJob {
                    scenario: scenario.name.clone(),
                    controller: None,
                    prepared: Err(e.to_string()),
                });
                continue;
            }
        };
        for controller in controllers {
            let prepared = scenario
                .prepare(
                    context,
                    fmus,
                    controller.as_deref(),
                    &RunOverrides::default(),
                )
                .map_err(|e| e.to_string());
            jobs.push(SuiteJob {
                scenario: scenario.name.clone(),
                controller,
                prepared,
            });
        }
    }
    jobs
}

/// The suite's worker threads: `jobs` of them, by default one per core.
pub fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, ScenarioError> {
    let threads = jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .map_err(|e| ScenarioError::Invalid {
            scenario: "suite".into(),
            reason: format!("cannot start {threads} worker threads: {e}"),
        })
}

/// Runs every scenario of the folder with each of its controllers, in parallel, and writes the report.
/// A scenario file that cannot be read is an `Err` (nothing runs); a run that fails is reported in its
/// summary.
pub fn run_suite(options: &SuiteOptions) -> Result<SuiteReport, ScenarioError> {
    let started = Instant::now();
    // Before the runs load it.
    let machine = crate::machine::description();
    let fmus = FmuCache::default();
    let mut scenarios = Vec::new();
    for path in scenario_files(&options.scenarios_dir)? {
        scenarios.push(Scenario::from_file(&path)?);
    }
    let jobs = prepare_jobs(&scenarios, &options.context, &fmus);

    let bars = MultiProgress::with_draw_target(if options.progress {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    });
    let overall = bars.add(ProgressBar::new(jobs.len() as u64));
    overall.set_style(
        ProgressStyle::with_template("{prefix:>12} [{bar:40}] {pos}/{len} runs, {elapsed}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    overall.set_prefix("suite");
    overall.enable_steady_tick(Duration::from_millis(200));
    let run_style =
        ProgressStyle::with_template("{prefix:>40} [{bar:30}] {pos:>5}/{len} s simulated")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");

    let pool = worker_pool(options.jobs)?;
    let out_dir = &options.out_dir;
    let runs: Vec<RunSummary> = pool.install(|| {
        jobs.into_par_iter()
            .map(
                |SuiteJob {
                     scenario,
                     controller,
                     prepared,
                 }| {
                    let name = controller.as_deref().unwrap_or("default").to_string();
                    let summary = match prepared {
                        Err(error) => {
                            RunSummary::not_started(&scenario, controller.as_deref(), error)
                        }
                        Ok(prepared) => {
                            let stop_s = prepared.cosimulation.stop_tick() as f64
                                * prepared.cosimulation.base_tick_us() as f64
                                / 1e6;
                            let bar = bars.add(ProgressBar::new(stop_s.ceil() as u64));
                            bar.set_style(run_style.clone());
                            bar.set_prefix(format!("{scenario}/{name}"));
                            let relative = format!("{scenario}/{name}");
                            let folder = out_dir.join(&scenario).join(&name);
                            let summary = execute(prepared, &folder, &relative, &mut |t| {
                                bar.set_position(t as u64)
                            });
                            bar.finish_and_clear();
                            bars.remove(&bar);
                            summary.unwrap_or_else(|error| {
                                RunSummary::not_started(&scenario, controller.as_deref(), error)
                            })
                        }
                    };
                    overall.inc(1);
                    summary
                },
            )
            .collect()
    });
    overall.finish_and_clear();

    let mut notes = Vec::new();
    if let Err(why) = plot_font() {
        notes.push(why.to_string());
    }
    let wall_time_s = started.elapsed().as_secs_f64();
    let report_path = out_dir.join("report.md");
    let report = markdown_report(&runs, wall_time_s, &machine, &notes);
    std::fs::create_dir_all(out_dir)
        .and_then(|()| std::fs::write(&report_path, report))
        .map_err(|source| ScenarioError::Output {
            path: report_path.clone(),
            source,
        })?;
    Ok(SuiteReport {
        runs,
        wall_time_s,
        machine,
        notes,
        report_path,
    })
}

/// `fmu-tools run` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// The scenario file (TOML), or an SSP package (`.ssp`, as `fmu-tools ssp export` writes one): its system
    /// runs as the package says (--cycle and --controller do not apply).
    pub scenario: PathBuf,
    /// Run it against this drive-cycle CSV instead (relative to the current folder); the stop time becomes
    /// the cycle's end.
    #[arg(long)]
    pub cycle: Option<PathBuf>,
    /// Run only with this controller run (an item of the driver's `controller` parameter, e.g. pid, pi_ff, mpc,
    /// or a variant such as pi_ff_human).
    #[arg(long)]
    pub controller: Option<String>,
    /// Output folder; the run writes `<out>/<scenario>/<controller>/`.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Log every FMI call with its arguments and status to this file (one file per controller when the
    /// scenario runs several: `FILE.<controller>`).
    #[arg(long)]
    pub log_calls: Option<PathBuf>,
    /// Folder of the FMUs named in the scenario (default: `$FMU_DIR`, else `<repo>/target/fmu`).
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// Switch the FMUs' debug logging on (loggingOn) and print their messages as they arrive.
    #[arg(long)]
    pub fmu_log: bool,
    /// Set a parameter of one of the scenario's FMUs for this run, on top of the scenario's (repeatable):
    /// `--set vehicle.mass=20000`, `--set driver.gas_kp=300`, `--set vehicle.engine=dc16` (an enumeration by
    /// item). A controller variant's own parameters are set after it.
    #[arg(long = "set", value_name = "FMU.NAME=VALUE")]
    pub set: Vec<String>,
}

/// Applies `--set FMU.NAME=VALUE` to the scenario's FMU parameters, the value read as the variable's type in
/// that FMU's model description (as `simulate --start-value` reads it); the FMU must be one of the scenario's
/// (it is loaded into `fmus`, where the run finds it).
pub fn apply_settings(
    scenario: &mut crate::scenario::Scenario,
    context: &ScenarioContext,
    fmus: &FmuCache,
    settings: &[String],
) -> Result<(), String> {
    for setting in settings {
        let (fmu, assignment) = setting
            .split_once('.')
            .filter(|(fmu, assignment)| !fmu.is_empty() && assignment.contains('='))
            .ok_or_else(|| format!("--set {setting:?}: expected FMU.NAME=VALUE"))?;
        let names: Vec<&str> = scenario.fmus.iter().map(|f| f.name.as_str()).collect();
        let names = names.join(", ");
        let spec = scenario
            .fmus
            .iter_mut()
            .find(|f| f.name == fmu)
            .ok_or_else(|| {
                format!("--set {setting:?}: the scenario has no FMU {fmu:?} (FMUs: {names})")
            })?;
        let path = context.fmu_path(&spec.path);
        let loaded = fmus
            .get(&path)
            .map_err(|e| format!("--set {setting:?}: {}: {e}", path.display()))?;
        let (name, value) =
            crate::simulate::start_value(loaded.model_description(), assignment, "--set")?;
        spec.parameters.insert(name, value);
    }
    Ok(())
}

/// `fmu-tools suite` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct SuiteArgs {
    /// Parallel runs (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output folder: `<out>/<scenario>/<controller>/` per run and `<out>/report.md`.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Folder of the scenario files (default: `<repo>/tools/scenarios`).
    #[arg(long)]
    pub scenarios: Option<PathBuf>,
    /// Folder of the FMUs named in the scenarios (default: `$FMU_DIR`, else `<repo>/target/fmu`).
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
}

/// `fmu-tools run`: runs a scenario with each of its controllers (or the one asked for), writes each run's
/// files, prints the table and the verdict. `Err` when a run could not start or an FMI call failed (a run
/// the FMU itself ended early is reported, not an error).
pub fn run_command(args: &RunArgs) -> Result<(), Box<dyn std::error::Error>> {
    let context = ScenarioContext::discover(args.fmu_dir.clone());
    let mut scenario = Scenario::from_file(&args.scenario)?;
    let fmus = FmuCache::default();
    apply_settings(&mut scenario, &context, &fmus, &args.set)?;
    if let Some(cycle) = &args.cycle {
        scenario.use_cycle(&std::path::absolute(cycle)?);
    }
    let controllers = match &args.controller {
        Some(controller) => vec![Some(controller.clone())],
        None => scenario.controller_runs(&context, &fmus)?,
    };
    let several = controllers.len() > 1;
    let mut runs = Vec::new();
    for controller in &controllers {
        let name = controller.as_deref().unwrap_or("default");
        let call_log = args.log_calls.as_ref().map(|path| {
            if several {
                let mut file = path.as_os_str().to_owned();
                file.push(format!(".{name}"));
                PathBuf::from(file)
            } else {
                path.clone()
            }
        });
        let overrides = RunOverrides {
            call_log: call_log.clone(),
            fmu_logging: args.fmu_log,
            echo_log: args.fmu_log,
        };
        let prepared = scenario.prepare(&context, &fmus, controller.as_deref(), &overrides)?;
        let stop_s = prepared.cosimulation.stop_tick() as f64
            * prepared.cosimulation.base_tick_us() as f64
            / 1e6;
        let bar = ProgressBar::new(stop_s.ceil() as u64);
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} s simulated")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(prepared.label());
        let relative = format!("{}/{name}", scenario.name);
        let folder = args.out.join(&scenario.name).join(name);
        let summary = execute(prepared, &folder, &relative, &mut |t| {
            bar.set_position(t as u64)
        })?;
        bar.finish_and_clear();
        println!("{}: {}", summary.folder, summary.outcome);
        for note in &summary.notes {
            println!("  note: {note}");
        }
        println!("  files in {}", folder.display());
        if let Some(path) = call_log {
            println!("  FMI calls logged to {}", path.display());
        }
        runs.push(summary);
    }
    println!();
    print!("{}", crate::report::text_table(&runs));
    for line in crate::report::verdicts(&runs) {
        println!("{line}");
    }
    let failed = runs.iter().filter(|r| r.failed).count();
    if failed > 0 {
        return Err(format!("{failed} of {} runs failed", runs.len()).into());
    }
    Ok(())
}

/// `fmu-tools suite`: runs every scenario with each controller in parallel, writes the files and the
/// report, prints the table and the verdicts. `Err` when any run did not reach its stop time.
pub fn suite_command(args: &SuiteArgs) -> Result<(), Box<dyn std::error::Error>> {
    let context = ScenarioContext::discover(args.fmu_dir.clone());
    let options = SuiteOptions {
        scenarios_dir: args
            .scenarios
            .clone()
            .unwrap_or_else(|| context.repo_root.join("tools").join("scenarios")),
        out_dir: args.out.clone(),
        jobs: args.jobs,
        context,
        progress: !args.quiet,
    };
    let report = run_suite(&options)?;
    print!("{}", crate::report::text_table(&report.runs));
    print!("{}", crate::report::full_accelerator_table(&report.runs));
    println!();
    for line in crate::report::verdicts(&report.runs) {
        println!("{line}");
    }
    for note in &report.notes {
        println!("note: {note}");
    }
    for run in report.runs.iter().filter(|r| !r.completed) {
        let expected = if run.as_expected {
            " (as the scenario expects)"
        } else {
            ""
        };
        println!(
            "{}/{}: {}{expected}",
            run.scenario,
            run.controller_name(),
            run.outcome
        );
    }
    println!(
        "\nsuite: {} runs in {:.1} s on {}; report: {}",
        report.runs.len(),
        report.wall_time_s,
        report.machine,
        report.report_path.display()
    );
    if let Some(speeds) = crate::report::speed_summary(&report.runs) {
        println!("{speeds}");
    }
    let incomplete = report.runs.iter().filter(|r| !r.as_expected).count();
    if incomplete > 0 {
        return Err(format!(
            "{incomplete} of {} runs did not end as their scenario expects",
            report.runs.len()
        )
        .into());
    }
    Ok(())
}

/// `fmu-tools compare` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct CompareArgs {
    /// The scenario file (TOML).
    pub scenario: PathBuf,
    /// The controller runs to compare (items or variants), in drawing order.
    #[arg(long, value_delimiter = ',', default_value = "mpc,pi_ff_human")]
    pub controllers: Vec<String>,
    /// Start of the stretch \[s\].
    #[arg(long)]
    pub from: f64,
    /// End of the stretch \[s\].
    #[arg(long)]
    pub to: f64,
    /// The PNG to write.
    #[arg(long)]
    pub out: PathBuf,
    /// Picture size in pixels, `WIDTHxHEIGHT`.
    #[arg(long, default_value = "1400x900")]
    pub size: String,
    /// Folder of the FMUs named in the scenario (default: `$FMU_DIR`, else `<repo>/target/fmu`).
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
}

/// `fmu-tools compare`: runs the scenario with each of the controllers and draws them over the same stretch
/// (speeds against the desired speed and its band, then each one's pedals) into one PNG.
pub fn compare_command(args: &CompareArgs) -> Result<(), Box<dyn std::error::Error>> {
    let context = ScenarioContext::discover(args.fmu_dir.clone());
    let scenario = Scenario::from_file(&args.scenario)?;
    let (width, height) = args
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)))
        .ok_or_else(|| format!("--size {:?}: expected WIDTHxHEIGHT", args.size))?;
    let fmus = FmuCache::default();
    let mut traces = Vec::new();
    for controller in &args.controllers {
        let prepared =
            scenario.prepare(&context, &fmus, Some(controller), &RunOverrides::default())?;
        let roles = prepared.roles.clone();
        let result = prepared.cosimulation.run()?;
        if !result.outcome.is_completed() {
            return Err(format!("{}/{controller}: {}", scenario.name, result.outcome).into());
        }
        traces.push((
            controller.clone(),
            metrics_trace(&result.recording, &roles)?,
        ));
    }
    let font = plot_font();
    if let Err(why) = font {
        eprintln!("note: {why}");
    }
    let options = PlotOptions {
        size_px: (width, height),
        text: font.is_ok(),
        ..PlotOptions::default()
    };
    let runs: Vec<(&str, &drive_metrics::metrics::Trace)> =
        traces.iter().map(|(c, t)| (c.as_str(), t)).collect();
    let title = format!(
        "{}, {} s to {} s: {}",
        scenario.name,
        args.from,
        args.to,
        args.controllers.join(" and ")
    );
    if let Some(folder) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(folder)?;
    }
    plot_comparison(&runs, args.from, args.to, &title, &options, &args.out)?;
    println!("{}", args.out.display());
    Ok(())
}
