//! The `fmu-tools` command line.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use fmu_tools::package::{package_workspace, PackageOptions};

#[derive(Parser)]
#[command(
    name = "fmu-tools",
    version,
    about = "Packager and FMI 2.0 co-simulation tools"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build the FMU crates and write <Name>.fmu for each committed modelDescription/<Name>.xml (the test
    /// vehicles CityBus, ElectricTruck and DeliveryVan into <out>/test-vehicles/).
    Package {
        /// Output folder (default: <target dir>/fmu).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Cargo profile to build.
        #[arg(long, default_value = "release")]
        profile: String,
        /// Do not open and load each written .fmu to check it.
        #[arg(long)]
        no_verify: bool,
        /// Build for these platforms (comma-separated: linux64, win64, aarch64) in release with tools/cross.sh,
        /// which installs what each needs, and put every one's library into each .fmu (docs/platforms.md).
        /// Default: this machine's platform, built with plain cargo and --profile.
        #[arg(long)]
        platforms: Option<String>,
    },
    /// Benchmark: run Vehicle.fmu through its C API and print the real-time factor.
    Bench {
        /// The vehicle .fmu.
        #[arg(long, default_value = "target/fmu/Vehicle.fmu")]
        fmu: PathBuf,
        /// Simulated time [s].
        #[arg(long, default_value_t = 1800.0)]
        simulated: f64,
        /// Communication step [s].
        #[arg(long, default_value_t = 0.01)]
        step: f64,
        /// Repetitions (the best is reported too).
        #[arg(long, default_value_t = 3)]
        repeat: u32,
        /// Instead: run this scenario with the Rust master and with the Python reference loop
        /// (tests/python/cosim_loop.py), side by side.
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// The controller for --scenario.
        #[arg(long, default_value = "pid")]
        controller: String,
        /// The Python with fmpy for --scenario.
        #[arg(long, default_value = ".venv/bin/python")]
        python: PathBuf,
        /// The folder of the packaged FMUs for --scenario and --mpc.
        #[arg(long, default_value = "target/fmu")]
        fmu_dir: PathBuf,
        /// Instead: time the MPC driver sample by sample over a scenario (default
        /// tools/scenarios/arb_transient_dc16.toml, or --scenario) in process, then the whole run through the
        /// FMUs (--repeat times, the best kept).
        #[arg(long)]
        mpc: bool,
        /// With --mpc: a folder holding another commit's packaged Driver.fmu and Vehicle.fmu (`fmu-tools
        /// package --out <folder>` run in that commit), benched beside --fmu-dir's in the same run, with the
        /// ratios.
        #[arg(long)]
        baseline: Option<PathBuf>,
    },
    /// Run one scenario (TOML) with each of its driver controllers; write trace, metrics and plot per run. An SSP
    /// package (X.ssp) runs its system instead: <out>/<X>/trace.csv.
    Run(fmu_tools::suite::RunArgs),
    /// SSP 1.0: `ssp export SCENARIO.toml OUT.ssp` writes a scenario run as a package libcosim runs.
    Ssp {
        /// What to do.
        #[command(subcommand)]
        command: fmu_tools::ssp::SspCommand,
    },
    /// Run every scenario of tools/scenarios with each controller in parallel; write out/report.md.
    Suite(fmu_tools::suite::SuiteArgs),
    /// Run a scenario with several controllers and draw them over the same stretch into one PNG.
    Compare(fmu_tools::suite::CompareArgs),
    /// Check the suite's golden figures (step test and ARB transients, every controller) against
    /// tests/golden/suite_metrics.json; --write refreshes the file.
    Golden(fmu_tools::golden::GoldenArgs),
    /// Identify the simplified vehicle model from the reference truck FMU; write its model file, print the fits.
    Identify(fmu_tools::ident::cli::IdentifyArgs),
    /// Calibrate the driver to any vehicle FMU by its interface (phase 1: experiments, the identified model,
    /// the feed-forward's vehicle figures); writes DIR/model.json, identification.md, interface.json, pi_ff.json.
    Calibrate(fmu_tools::calibrate::CalibrateArgs),
    /// One closed-loop run of a calibration's tuning, as a Dask worker runs it for `calibrate --dask`: reads
    /// the task (JSON), prints the run's figures (JSON).
    #[command(hide = true)]
    TuningRun {
        /// The task file.
        task: PathBuf,
    },
    /// Soak: hours of drive cycles back to back through the master; reports NaN, memory and the end time.
    Soak {
        /// The scenario whose FMUs and parameters are used.
        #[arg(long, default_value = "tools/scenarios/arb_transient_dc16.toml")]
        scenario: PathBuf,
        /// Simulated hours.
        #[arg(long, default_value_t = 24.0)]
        hours: f64,
        /// Controllers to soak (each in turn), comma-separated; default: the suite's default runs (every
        /// controller that tracks the desired speed and its variants: pid, pi_ff, pi_ff_human, mpc).
        #[arg(long)]
        controllers: Option<String>,
        /// Time between recorded rows [s].
        #[arg(long, default_value_t = 1.0)]
        record_interval: f64,
        /// Folder of the packaged FMUs (default: $FMU_DIR, else target/fmu).
        #[arg(long)]
        fmu_dir: Option<PathBuf>,
    },
    /// Simulate one FMU (FMI 2.0 co-simulation) as `fmpy simulate` and fmusim do: the default experiment unless
    /// told otherwise, start values, an input CSV, the result as CSV (fmpy's layout) and a plot.
    Simulate(fmu_tools::simulate::SimulateArgs),
    /// Print an FMU's model info, co-simulation capabilities, default experiment and variables.
    Info {
        /// The .fmu file.
        fmu: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // Calibration has exit codes of its own (why it could not calibrate), and so has a worker's tuning run.
    match &cli.command {
        Command::Calibrate(args) => return fmu_tools::calibrate::calibrate_command(args),
        Command::TuningRun { task } => return fmu_tools::calibrate::tuning_run_command(task),
        _ => {}
    }
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            // The errors' messages already include their causes.
            eprintln!("error: {error}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<(), Box<dyn Error>> {
    match cli.command {
        Command::Package {
            out,
            profile,
            no_verify,
            platforms,
        } => {
            let platforms = match platforms {
                Some(list) => fmu_tools::platforms::Platform::parse_list(&list)?,
                None => Vec::new(),
            };
            let report = package_workspace(&PackageOptions {
                out_dir: out,
                profile,
                verify: !no_verify,
                platforms,
                ..PackageOptions::default()
            })?;
            for (name, xml) in &report.skipped {
                eprintln!(
                    "note: {name} not packaged: {} does not exist yet",
                    xml.display()
                );
            }
            for fmu in &report.packaged {
                println!("{}", fmu.display());
            }
        }
        Command::Bench {
            fmu,
            simulated,
            step,
            repeat,
            scenario,
            controller,
            python,
            fmu_dir,
            mpc,
            baseline,
        } => {
            // Figures of speed mean little without what they were measured on.
            println!("machine: {}", fmu_tools::machine::description());
            if mpc {
                let scenario = scenario
                    .unwrap_or_else(|| PathBuf::from("tools/scenarios/arb_transient_dc16.toml"));
                let baseline = baseline.map(std::path::absolute).transpose()?;
                let report = fmu_tools::bench::mpc(
                    &scenario,
                    &std::path::absolute(&fmu_dir)?,
                    baseline.as_deref(),
                    repeat,
                )?;
                println!("{report}");
                return Ok(());
            }
            if let Some(scenario) = scenario {
                let report = fmu_tools::bench::master_vs_python(
                    &scenario,
                    &controller,
                    &std::path::absolute(&fmu_dir)?,
                    &python,
                    repeat,
                )?;
                println!("{report}");
                return Ok(());
            }
            let mut best: Option<fmu_tools::bench::VehicleBenchReport> = None;
            for _ in 0..repeat.max(1) {
                let report = fmu_tools::bench::vehicle(&fmu, simulated, step)?;
                println!("{report}");
                if best.as_ref().is_none_or(|b| report.wall_s < b.wall_s) {
                    best = Some(report);
                }
            }
            if let Some(best) = best {
                println!("best: {best}");
            }
        }
        Command::Run(args)
            if args
                .scenario
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("ssp")) =>
        {
            if args.cycle.is_some() || args.controller.is_some() || !args.set.is_empty() {
                return Err(
                    "--cycle, --controller and --set apply to scenarios: an SSP package runs its system \
                            as it is (export another run with `fmu-tools ssp export --controller`)"
                        .into(),
                );
            }
            fmu_tools::ssp::run_command(&args.scenario, &args.out, args.log_calls.clone())?
        }
        Command::Run(args) => fmu_tools::suite::run_command(&args)?,
        Command::Ssp { command } => fmu_tools::ssp::ssp_command(&command)?,
        Command::Simulate(args) => fmu_tools::simulate::simulate_command(&args)?,
        Command::Suite(args) => fmu_tools::suite::suite_command(&args)?,
        Command::Compare(args) => fmu_tools::suite::compare_command(&args)?,
        Command::Golden(args) => fmu_tools::golden::golden_command(&args)?,
        Command::Identify(args) => fmu_tools::ident::cli::identify_command(&args)?,
        // Run by `main` with their own exit codes.
        Command::Calibrate(_) | Command::TuningRun { .. } => {}
        Command::Soak {
            scenario,
            hours,
            controllers,
            record_interval,
            fmu_dir,
        } => soak_command(&scenario, hours, controllers, record_interval, fmu_dir)?,
        Command::Info { fmu } => {
            let summary = fmi_host::fmu::inspect(&fmu)?;
            print!("{}", fmu_tools::info::render_info(&summary));
        }
    }
    Ok(())
}

/// `fmu-tools soak`: each controller's long run, its report, and the wall times relative to the fastest.
fn soak_command(
    scenario: &Path,
    hours: f64,
    controllers: Option<String>,
    record_interval: f64,
    fmu_dir: Option<PathBuf>,
) -> Result<(), Box<dyn Error>> {
    println!("machine: {}", fmu_tools::machine::description());
    let mut failed = false;
    let mut wall_times = Vec::new();
    let controllers =
        controllers.unwrap_or_else(|| fmu_tools::scenario::default_controllers().join(","));
    for controller in controllers
        .split(',')
        .map(str::trim)
        .filter(|c| !c.is_empty())
    {
        let report = fmu_tools::soak::soak(
            scenario,
            controller,
            hours * 3600.0,
            record_interval,
            fmu_dir.clone(),
        )?;
        println!("{report}");
        failed |= !report.completed || report.non_finite_values > 0;
        wall_times.push((controller.to_string(), report.wall_s));
    }
    // Ratios measured in one run carry over to another machine better than the wall times.
    if let Some(fastest_s) = wall_times
        .iter()
        .map(|(_, wall_s)| *wall_s)
        .min_by(f64::total_cmp)
        .filter(|s| *s > 0.0)
    {
        let ratios: Vec<String> = wall_times
            .iter()
            .map(|(controller, wall_s)| format!("{controller} {:.1}", wall_s / fastest_s))
            .collect();
        println!("wall time relative to the fastest: {}", ratios.join(", "));
    }
    if failed {
        return Err("a soak run did not complete cleanly".into());
    }
    Ok(())
}
