//! Benchmarks that print figures (never timed tests): how fast an FMU runs through its C API.

use std::path::Path;
use std::time::Instant;

use fmi_host::fmu::{FmiError, FmuArchive, FmuError};

/// Why a benchmark could not run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    /// The FMU could not be opened, loaded or instantiated.
    #[error(transparent)]
    Fmu(#[from] FmuError),
    /// An FMI call failed.
    #[error(transparent)]
    Fmi(#[from] FmiError),
    /// A variable the benchmark drives is missing.
    #[error("{0}")]
    Interface(String),
}

/// What one vehicle benchmark run measured.
#[derive(Debug, Clone)]
pub struct VehicleBenchReport {
    /// Simulated time [s].
    pub simulated_s: f64,
    /// Communication step [s].
    pub communication_step_s: f64,
    /// Wall time of the stepping loop [s].
    pub wall_s: f64,
    /// Simulated time / wall time.
    pub real_time_factor: f64,
    /// doStep calls made.
    pub do_steps: u64,
    /// Wall time per doStep (with its set and get calls) [µs].
    pub per_step_us: f64,
    /// Speed at the end, a check that the truck did drive [m/s].
    pub final_speed_mps: f64,
}

impl std::fmt::Display for VehicleBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "vehicle: {:.0} s simulated at {} s communication step ({} doSteps, pedals set and 4 outputs read \
             each step) in {:.3} s wall: {:.0} x real time, {:.2} us per step; final speed {:.1} km/h",
            self.simulated_s,
            self.communication_step_s,
            self.do_steps,
            self.wall_s,
            self.real_time_factor,
            self.per_step_us,
            self.final_speed_mps * 3.6
        )
    }
}

/// Runs `Vehicle.fmu` for `simulated_s` at `communication_step_s` with its default 1 ms internal step,
/// through the FMI API as a master does: each step sets both pedals and the grade, steps, and reads speed,
/// gear, engine speed and acceleration. The pedal schedule repeats every 600 s (pull away, cruise, brake) so
/// that shifts and braking are part of the cost.
pub fn vehicle(
    fmu: &Path,
    simulated_s: f64,
    communication_step_s: f64,
) -> Result<VehicleBenchReport, BenchError> {
    let fmu = FmuArchive::open(fmu)?.load()?;
    let description = fmu.model_description();
    let reference = |name: &str| {
        description
            .variable(name)
            .map(|v| v.value_reference)
            .ok_or_else(|| BenchError::Interface(format!("the FMU has no variable `{name}`")))
    };
    let inputs = [
        reference("accelerator_pedal")?,
        reference("brake_pedal")?,
        reference("road_grade")?,
    ];
    let real_outputs = [
        reference("speed")?,
        reference("engine_speed")?,
        reference("acceleration")?,
    ];
    let gear = [reference("gear")?];
    let mut instance = fmu.instantiate("bench", false, false)?;
    instance.setup_experiment(None, 0.0, Some(simulated_s))?;
    instance.enter_initialization_mode()?;
    instance.exit_initialization_mode()?;

    let steps = (simulated_s / communication_step_s).round() as u64;
    let mut outputs = [0.0; 3];
    let mut gear_value = [0];
    let start = Instant::now();
    let mut t = 0.0;
    for k in 0..steps {
        let phase_s = (k as f64 * communication_step_s) % 600.0;
        let pedals = match phase_s {
            p if p < 300.0 => [70.0, 0.0, 0.01],
            p if p < 420.0 => [35.0, 0.0, -0.01],
            p if p < 480.0 => [0.0, 40.0, 0.0],
            _ => [0.0, 100.0, 0.0],
        };
        instance.set_real(&inputs, &pedals)?;
        instance.do_step(t, communication_step_s, true)?;
        t += communication_step_s;
        instance.get_real(&real_outputs, &mut outputs)?;
        instance.get_integer(&gear, &mut gear_value)?;
    }
    let wall_s = start.elapsed().as_secs_f64();
    Ok(VehicleBenchReport {
        simulated_s,
        communication_step_s,
        wall_s,
        real_time_factor: simulated_s / wall_s,
        do_steps: steps,
        per_step_us: wall_s * 1e6 / steps as f64,
        final_speed_mps: outputs[0],
    })
}

/// The Rust master and the Python reference loop on the same scenario and FMUs, side by side.
#[derive(Debug, Clone)]
pub struct MasterBenchReport {
    /// Scenario and controller.
    pub label: String,
    /// Simulated time [s].
    pub simulated_s: f64,
    /// Best wall time of the Rust master's stepping loop over the repetitions [s].
    pub master_loop_wall_s: f64,
    /// Best wall time of the whole Rust run, instantiation to freeing [s].
    pub master_wall_s: f64,
    /// Wall time of the Python loop, extraction and instantiation included [s].
    pub python_wall_s: f64,
}

impl std::fmt::Display for MasterBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "{}: {:.0} s simulated", self.label, self.simulated_s)?;
        writeln!(
            f,
            "  Rust master: {:.3} s wall ({:.3} s stepping), {:.0} x real time",
            self.master_wall_s,
            self.master_loop_wall_s,
            self.simulated_s / self.master_wall_s
        )?;
        writeln!(
            f,
            "  fmpy loop:   {:.3} s wall, {:.0} x real time",
            self.python_wall_s,
            self.simulated_s / self.python_wall_s
        )?;
        write!(
            f,
            "  the Rust master is {:.0} x faster (whole runs)",
            self.python_wall_s / self.master_wall_s
        )
    }
}

/// Runs `scenario` with `controller` `repeat` times through the Rust master (best time kept) and once
/// through the Python loop `tests/python/cosim_loop.py` with `python`, on the FMUs in `fmu_dir`.
pub fn master_vs_python(
    scenario: &Path,
    controller: &str,
    fmu_dir: &Path,
    python: &Path,
    repeat: u32,
) -> Result<MasterBenchReport, Box<dyn std::error::Error>> {
    use crate::scenario::{FmuCache, RunOverrides, Scenario, ScenarioContext};

    let parsed = Scenario::from_file(scenario)?;
    let context = ScenarioContext::discover(Some(fmu_dir.to_path_buf()));
    let fmus = FmuCache::default();
    let mut best: Option<(f64, f64, f64)> = None;
    for _ in 0..repeat.max(1) {
        let prepared =
            parsed.prepare(&context, &fmus, Some(controller), &RunOverrides::default())?;
        let result = prepared.cosimulation.run()?;
        let stats = result.stats;
        if best.is_none_or(|(wall, _, _)| stats.wall_time_s < wall) {
            best = Some((
                stats.wall_time_s,
                stats.loop_wall_time_s,
                stats.simulated_time_s,
            ));
        }
    }
    let (master_wall_s, master_loop_wall_s, simulated_s) = best.ok_or("no run")?;

    let repo = crate::scenario::bundled_cycles_dir()
        .parent()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .ok_or("cannot find the repository root")?;
    let out = tempfile::tempdir()?;
    let started = Instant::now();
    let status = std::process::Command::new(python)
        .arg(repo.join("tests/python/cosim_loop.py"))
        .arg(scenario)
        .args(["--controller", controller, "--fmu-dir"])
        .arg(fmu_dir)
        .arg("--out")
        .arg(out.path().join("python.csv"))
        .status()?;
    let python_wall_s = started.elapsed().as_secs_f64();
    if !status.success() {
        return Err(format!("the Python loop failed ({status})").into());
    }
    Ok(MasterBenchReport {
        label: format!("{} with {controller}", parsed.name),
        simulated_s,
        master_loop_wall_s,
        master_wall_s,
        python_wall_s,
    })
}

/// What the MPC benchmark measured.
#[derive(Debug, Clone)]
pub struct MpcBenchReport {
    /// The scenario.
    pub label: String,
    /// Driver samples timed (in process).
    pub samples: usize,
    /// Per driver sample, everything the MPC does (observer, prediction, programs, Clarabel): median, 99th
    /// and 99.9th percentile, worst, mean [µs].
    pub sample_us: [f64; 5],
    /// Programs solved per sample and Clarabel iterations per program, on average.
    pub programs_per_sample: f64,
    /// Iterations per program.
    pub iterations_per_program: f64,
    /// The slowest sample: when \[s\], programs solved and Clarabel iterations in it.
    pub slowest_sample: (f64, u64, u64),
    /// The control: as many timings of a fixed computation as long as the median sample, median / 99th / 99.9th
    /// percentile / worst \[µs\]. Its tail is the machine's (preemption, other tenants), not the MPC's.
    pub control_us: [f64; 4],
    /// RMS speed error of the in-process run (raw 50 Hz trace) \[km/h\], a check that it drove.
    pub rmse_kmh: f64,
    /// Programs solved by the last sample's active set (Clarabel not called), per sample.
    pub certified_per_sample: f64,
    /// The whole run through the FMUs and the Rust master, best of the repeats: wall time \[s\] and
    /// simulated time \[s\].
    pub fmu_run: Option<(f64, f64)>,
    /// Each Driver.fmu timed through its C API, sample by sample in one loop (the baseline's first, if any).
    pub fmus: Vec<DriverFmuFigures>,
}

/// One Driver.fmu's figures in the MPC benchmark: its driver samples timed through the FMI API (inputs set,
/// `fmi2DoStep`, pedals read), each against its own reference truck of `vehicle-model`, and its whole run
/// through the Rust master with the Vehicle.fmu beside it.
#[derive(Debug, Clone)]
pub struct DriverFmuFigures {
    /// The folder the FMUs came from.
    pub label: String,
    /// Per driver sample: median, 99th and 99.9th percentile, worst, mean \[µs\].
    pub sample_us: [f64; 5],
    /// RMS speed error of its run (raw trace) \[km/h\].
    pub rmse_kmh: f64,
    /// Its whole run through the master, best of the repeats: wall time \[s\] and simulated time \[s\].
    pub fmu_run: Option<(f64, f64)>,
}

impl DriverFmuFigures {
    fn real_time_factor(&self) -> Option<f64> {
        self.fmu_run
            .map(|(wall_s, simulated_s)| simulated_s / wall_s)
    }
}

impl std::fmt::Display for MpcBenchReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [median, p99, p999, worst, mean] = self.sample_us;
        writeln!(
            f,
            "MPC on {}: {} driver samples in process (driver-model with the reference truck of vehicle-model)",
            self.label, self.samples
        )?;
        writeln!(
            f,
            "  per sample (observer, prediction, programs, Clarabel): median {median:.0} us, 99th percentile {p99:.0} us, \
             99.9th {p999:.0} us, worst {worst:.0} us, mean {mean:.0} us"
        )?;
        writeln!(
            f,
            "  {:.2} programs per sample, {:.1} Clarabel interior-point iterations per program",
            self.programs_per_sample, self.iterations_per_program
        )?;
        let [control_median, control_p99, control_p999, control_worst] = self.control_us;
        writeln!(
            f,
            "  control (a fixed computation as long as the median sample, timed as often): median \
             {control_median:.0} us, 99th percentile {control_p99:.0} us, 99.9th {control_p999:.0} us, worst \
             {control_worst:.0} us"
        )?;
        // In one run the machine stalls both alike: the ratios say how much of the tail is the MPC's.
        writeln!(
            f,
            "  tail against the control's: 99th percentile {:.1} x, 99.9th {:.1} x, worst {:.1} x",
            p99 / control_p99,
            p999 / control_p999,
            worst / control_worst
        )?;
        let (at_s, programs, iterations) = self.slowest_sample;
        writeln!(
            f,
            "  slowest sample at t = {at_s:.2} s: {programs} programs, {iterations} iterations"
        )?;
        writeln!(
            f,
            "  {:.2} programs per sample solved by active sets (Clarabel not called), {:.4} by Clarabel",
            self.certified_per_sample,
            self.programs_per_sample - self.certified_per_sample
        )?;
        write!(f, "  RMS speed error {:.2} km/h (raw trace)", self.rmse_kmh)?;
        if let Some((wall_s, simulated_s)) = self.fmu_run {
            write!(
                f,
                "\n  whole run through Driver.fmu and Vehicle.fmu (Rust master): {simulated_s:.0} s simulated in \
                 {wall_s:.2} s wall ({:.0} x real time)",
                simulated_s / wall_s
            )?;
        }
        if self.fmus.is_empty() {
            return Ok(());
        }
        write!(
            f,
            "\n  Driver.fmu per sample through the FMI API (set inputs, fmi2DoStep, get pedals), the FMUs timed \
             alternately in one loop; whole run through the Rust master (best of the repeats):"
        )?;
        write!(
            f,
            "\n    {:<28} {:>9} {:>9} {:>9} {:>9} {:>9} {:>11} {:>9}",
            "Driver.fmu",
            "median us",
            "p99 us",
            "p99.9 us",
            "worst us",
            "mean us",
            "x real time",
            "RMSE km/h"
        )?;
        for fmu in &self.fmus {
            let [median, p99, p999, worst, mean] = fmu.sample_us;
            let factor = fmu
                .real_time_factor()
                .map_or_else(|| "-".to_string(), |x| format!("{x:.0}"));
            write!(
                f,
                "\n    {:<28} {median:>9.1} {p99:>9.1} {p999:>9.1} {worst:>9.1} {mean:>9.1} {factor:>11} {:>9.2}",
                fmu.label, fmu.rmse_kmh
            )?;
        }
        if let [old, new] = &self.fmus[..] {
            let ratio = |i: usize| old.sample_us[i] / new.sample_us[i];
            let factor = match (old.real_time_factor(), new.real_time_factor()) {
                (Some(old), Some(new)) => format!("{:.2}", new / old),
                _ => "-".to_string(),
            };
            write!(
                f,
                "\n    {:<28} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {:>9.2} {factor:>11}",
                "ratio (old / new; x rt new / old)",
                ratio(0),
                ratio(1),
                ratio(2),
                ratio(3),
                ratio(4)
            )?;
        }
        Ok(())
    }
}

/// Times a fixed computation of about `typical_s` `count` times: median, 99th and 99.9th percentile and worst
/// \[µs\].
/// The work never changes, so its tail measures the machine (preemption, other tenants, frequency changes).
fn machine_jitter_us(count: usize, typical_s: f64) -> [f64; 4] {
    let work = |rounds: usize| {
        let mut x = 1.0_f64;
        for i in 0..rounds {
            x = std::hint::black_box(x * 1.000_000_1 + (i as f64) * 1e-12);
        }
        x
    };
    // Calibrate the rounds to the typical sample time, on the fastest of several timings: a stall during a
    // single one (a loaded machine) made the control a tenth as long as the sample it stands for.
    let per_round_s = (0..20)
        .map(|_| {
            let started = Instant::now();
            std::hint::black_box(work(20_000));
            started.elapsed().as_secs_f64() / 20_000.0
        })
        .fold(f64::INFINITY, f64::min);
    let rounds = ((typical_s / per_round_s.max(1e-12)) as usize).clamp(1, 10_000_000);
    let mut times_s: Vec<f64> = (0..count)
        .map(|_| {
            let started = Instant::now();
            std::hint::black_box(work(rounds));
            started.elapsed().as_secs_f64()
        })
        .collect();
    times_s.sort_by(f64::total_cmp);
    [
        quantile(&times_s, 0.5) * 1e6,
        quantile(&times_s, 0.99) * 1e6,
        quantile(&times_s, 0.999) * 1e6,
        quantile(&times_s, 1.0) * 1e6,
    ]
}

/// The `q`-quantile of sorted values.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let index = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[index.min(sorted.len() - 1)]
}

/// Times the MPC driver over `scenario` (its desired-speed cycle, the vehicle's `engine` and `mass`, the
/// driver's `sample_time`): once in process, every `Driver::sample` timed, with the shipped prediction model
/// (`fmu-vehicle/resources/simplified_model.json`) and the reference truck of `vehicle-model`; then the whole
/// scenario with `controller = mpc` through the packaged FMUs in `fmu_dir`, `repeat` times (the best kept;
/// `repeat = 0` skips it).
pub fn mpc(
    scenario: &Path,
    fmu_dir: &Path,
    baseline_dir: Option<&Path>,
    repeat: u32,
) -> Result<MpcBenchReport, Box<dyn std::error::Error>> {
    use crate::scenario::{FmuCache, RunOverrides, Scenario, ScenarioContext};
    use drive_metrics::cycle::DriveCycle;
    use driver_model::{CommonSettings, ControllerKind, Driver, DriverSettings, IdentifiedModel};
    use fmi_host::cosim::ParameterValue;
    use vehicle_model::{EngineKind, ReferenceTruck, TruckParams};

    let parsed = Scenario::from_file(scenario)?;
    let context = ScenarioContext::discover(Some(fmu_dir.to_path_buf()));
    let cycle_path = parsed
        .desired_speed
        .as_ref()
        .and_then(|d| d.cycle.clone())
        .ok_or("the MPC benchmark needs a scenario whose desired speed is a cycle file")?;
    let cycle = DriveCycle::read_csv(&context.repo_root.join(cycle_path))?;
    let parameter = |fmu: &str, name: &str| {
        parsed
            .fmus
            .iter()
            .find(|f| f.name == fmu)
            .and_then(|f| f.parameters.get(name).cloned())
    };
    let number = |value: Option<ParameterValue>| match value {
        Some(ParameterValue::Real(v)) => Some(v),
        Some(ParameterValue::Integer(v)) => Some(v as f64),
        _ => None,
    };
    let engine = match parameter("vehicle", "engine") {
        Some(ParameterValue::Text(name)) if name == "dc16" => EngineKind::Dc16,
        _ => EngineKind::Dc09,
    };
    let truck_params = TruckParams {
        engine,
        mass_kg: number(parameter("vehicle", "mass")).unwrap_or(40_000.0),
        ..TruckParams::default()
    };
    let settings = DriverSettings {
        controller: ControllerKind::Mpc,
        common: CommonSettings {
            sample_time_s: number(parameter("driver", "sample_time"))
                .unwrap_or(DriverSettings::DEFAULT.common.sample_time_s),
            ..CommonSettings::DEFAULT
        },
        ..DriverSettings::DEFAULT
    };
    let model_path = context
        .repo_root
        .join("fmu-vehicle/resources/simplified_model.json");
    let model = IdentifiedModel::load(&model_path)?;
    let mut driver = Driver::with_prediction_model(settings.clone(), &model)?;
    let mut truck = ReferenceTruck::new(truck_params.clone())?;
    let samples = (cycle.end_s() / settings.common.sample_time_s).floor() as usize;
    let InProcessRun {
        sample_s,
        mean_us,
        slowest,
        squared_error,
    } = time_samples_in_process(&mut driver, &mut truck, &cycle, &settings, samples);
    let control_us = machine_jitter_us(samples, quantile(&sample_s, 0.5));
    let stats = driver.mpc_stats().ok_or("not an MPC driver")?;
    let micro = |sorted: &[f64], q: f64| quantile(sorted, q) * 1e6;

    // The FMUs: the baseline's (another commit's, packaged into its own folder) and this one's, timed in one
    // loop so that the machine's load falls on both alike.
    let dirs: Vec<&Path> = baseline_dir.into_iter().chain([fmu_dir]).collect();
    let driver_parameters: Vec<(String, ParameterValue)> = parsed
        .fmus
        .iter()
        .find(|f| f.name == "driver")
        .map(|f| f.parameters.clone().into_iter().collect())
        .unwrap_or_default();
    let mut figures = driver_fmus_side_by_side(
        &dirs,
        &driver_parameters,
        &cycle,
        &settings,
        &truck_params,
        samples,
    )?;

    let fmus = FmuCache::default();
    let mut fmu_run: Option<(f64, f64)> = None;
    // Alternately, as above.
    for _ in 0..repeat {
        for (index, dir) in dirs.iter().enumerate() {
            let context = ScenarioContext::discover(Some(dir.to_path_buf()));
            let prepared =
                parsed.prepare(&context, &fmus, Some("mpc"), &RunOverrides::default())?;
            let result = prepared.cosimulation.run()?;
            let wall_s = result.stats.wall_time_s;
            let best = &mut figures[index].fmu_run;
            if best.is_none_or(|(best, _)| wall_s < best) {
                *best = Some((wall_s, result.stats.simulated_time_s));
            }
        }
    }
    if let Some(last) = figures.last() {
        fmu_run = last.fmu_run;
    }
    Ok(MpcBenchReport {
        label: parsed.name.clone(),
        samples,
        sample_us: [
            micro(&sample_s, 0.5),
            micro(&sample_s, 0.99),
            micro(&sample_s, 0.999),
            micro(&sample_s, 1.0),
            mean_us,
        ],
        programs_per_sample: stats.programs_solved as f64 / stats.samples.max(1) as f64,
        iterations_per_program: stats.iterations as f64 / stats.programs_solved.max(1) as f64,
        slowest_sample: (slowest.1, slowest.2, slowest.3),
        control_us,
        rmse_kmh: (squared_error / samples.max(1) as f64).sqrt() * 3.6,
        certified_per_sample: stats.programs_certified as f64 / stats.samples.max(1) as f64,
        fmu_run,
        fmus: figures,
    })
}

/// What [`time_samples_in_process`] measured.
struct InProcessRun {
    /// Each sample's time [s], sorted.
    sample_s: Vec<f64>,
    mean_us: f64,
    /// The slowest sample: its time [s], when [s], programs solved and their iterations.
    slowest: (f64, f64, u64, u64),
    /// The sum of the squared speed errors [m2/s2] over the samples.
    squared_error: f64,
}

/// Drives `truck` over `cycle` with `driver` for `samples` samples, timing every `Driver::sample`.
fn time_samples_in_process(
    driver: &mut driver_model::Driver,
    truck: &mut vehicle_model::ReferenceTruck,
    cycle: &drive_metrics::cycle::DriveCycle,
    settings: &driver_model::DriverSettings,
    samples: usize,
) -> InProcessRun {
    use driver_model::DriverInputs;
    use vehicle_model::TruckInputs;

    let ts = settings.common.sample_time_s;
    let truck_steps = (ts / truck.params().internal_step_s).round() as usize;
    let mut sample_s = Vec::with_capacity(samples);
    // The slowest sample: its time [s], when [s], programs solved and their iterations.
    let mut slowest = (0.0, 0.0, 0, 0);
    let mut squared_error = 0.0;
    for k in 0..samples {
        let t_s = k as f64 * ts;
        let outputs = truck.outputs();
        let mut ahead = [0.0; driver_model::PREVIEW_POINTS];
        for (i, point) in ahead.iter_mut().enumerate() {
            *point = cycle.speed_at(t_s + (i + 1) as f64 * settings.common.preview_step_s);
        }
        let desired_mps = cycle.speed_at(t_s);
        squared_error += (outputs.speed_mps - desired_mps).powi(2);
        let inputs = DriverInputs {
            desired_speed_mps: desired_mps,
            desired_speed_ahead_mps: ahead,
            speed_mps: outputs.speed_mps,
            gear: outputs.gear,
            engine_speed_rpm: outputs.engine_speed_rpm,
        };
        let before = driver.mpc_stats().unwrap_or_default();
        let started = Instant::now();
        let pedals = driver.sample(&inputs);
        let elapsed_s = started.elapsed().as_secs_f64();
        sample_s.push(elapsed_s);
        if elapsed_s > slowest.0 {
            let after = driver.mpc_stats().unwrap_or_default();
            slowest = (
                elapsed_s,
                t_s,
                after.programs_solved - before.programs_solved,
                after.iterations - before.iterations,
            );
        }
        let truck_inputs = TruckInputs {
            accelerator_pedal_pct: pedals.accelerator_pedal_pct,
            brake_pedal_pct: pedals.brake_pedal_pct,
            road_grade: cycle.grade_at(t_s),
        };
        for _ in 0..truck_steps {
            truck.step(&truck_inputs);
        }
    }
    let mean_us = sample_s.iter().sum::<f64>() / samples.max(1) as f64 * 1e6;
    sample_s.sort_by(f64::total_cmp);
    InProcessRun {
        sample_s,
        mean_us,
        slowest,
        squared_error,
    }
}

/// One Driver.fmu instance with its own reference truck, for [`driver_fmus_side_by_side`].
struct DriverUnderTest {
    // Declared before `_fmu`: the instance is freed before its library is unloaded.
    instance: fmi_host::fmu::Instance,
    _fmu: fmi_host::fmu::Fmu,
    truck: vehicle_model::ReferenceTruck,
    inputs: [u32; 11],
    measured: [u32; 2],
    gear: [u32; 1],
    pedals: [u32; 2],
    sample_s: Vec<f64>,
    squared_error: f64,
}

/// Sets `parameters` (a scenario's, by name; an enumeration item by its name) on `instance`.
fn set_parameters(
    instance: &mut fmi_host::fmu::Instance,
    description: &fmi_host::model_description::ModelDescription,
    parameters: &[(String, fmi_host::cosim::ParameterValue)],
) -> Result<(), Box<dyn std::error::Error>> {
    use fmi_host::cosim::ParameterValue;
    use fmi_host::model_description::VariableType;
    for (name, value) in parameters {
        let variable = description
            .variable(name)
            .ok_or_else(|| format!("Driver.fmu has no parameter `{name}`"))?;
        let vr = [variable.value_reference];
        match (variable.variable_type(), value) {
            (VariableType::Real, ParameterValue::Real(v)) => instance.set_real(&vr, &[*v])?,
            (VariableType::Real, ParameterValue::Integer(v)) => {
                instance.set_real(&vr, &[*v as f64])?
            }
            (VariableType::Integer, ParameterValue::Integer(v)) => {
                instance.set_integer(&vr, &[i32::try_from(*v)?])?
            }
            (VariableType::Boolean, ParameterValue::Boolean(v)) => {
                instance.set_boolean(&vr, &[*v])?
            }
            (VariableType::String, ParameterValue::Text(v)) => {
                instance.set_string(&vr, &[v.as_str()])?
            }
            (VariableType::Enumeration, ParameterValue::Text(item)) => {
                let value = description
                    .enumeration_items(variable)
                    .and_then(|items| items.iter().find(|i| &i.name == item))
                    .map(|i| i.value)
                    .ok_or_else(|| format!("{item:?} is not an item of `{name}`"))?;
                instance.set_integer(&vr, &[value])?
            }
            _ => return Err(format!("`{name}`: {value} does not fit its type").into()),
        };
    }
    Ok(())
}

/// Each folder's Driver.fmu with `controller = mpc` and `parameters`, each against its own reference truck,
/// over `cycle` for `samples` driver samples; per sample the FMUs take turns, and each one's inputs set,
/// `fmi2DoStep` and pedals read are timed.
fn driver_fmus_side_by_side(
    dirs: &[&Path],
    parameters: &[(String, fmi_host::cosim::ParameterValue)],
    cycle: &drive_metrics::cycle::DriveCycle,
    settings: &driver_model::DriverSettings,
    truck_params: &vehicle_model::TruckParams,
    samples: usize,
) -> Result<Vec<DriverFmuFigures>, Box<dyn std::error::Error>> {
    use fmi_host::cosim::ParameterValue;
    use vehicle_model::{ReferenceTruck, TruckInputs};

    let ts = settings.common.sample_time_s;
    let preview_step_s = settings.common.preview_step_s;
    let end_s = samples as f64 * ts;
    let mut parameters = parameters.to_vec();
    parameters.push((
        "controller".to_string(),
        ParameterValue::Text("mpc".to_string()),
    ));
    let mut drivers = Vec::with_capacity(dirs.len());
    for dir in dirs {
        let fmu = FmuArchive::open(dir.join("Driver.fmu"))?.load()?;
        let description = fmu.model_description();
        let reference = |name: &str| {
            description
                .variable(name)
                .map(|v| v.value_reference)
                .ok_or_else(|| format!("{}: no variable `{name}`", dir.display()))
        };
        let mut inputs = [0; 11];
        inputs[0] = reference("desired_speed")?;
        for (k, vr) in inputs.iter_mut().enumerate().skip(1) {
            *vr = reference(&format!("desired_speed_ahead_{k}"))?;
        }
        let measured = [reference("speed")?, reference("engine_speed")?];
        let gear = [reference("gear")?];
        let pedals = [reference("accelerator_pedal")?, reference("brake_pedal")?];
        let mut instance = fmu.instantiate("bench", false, false)?;
        instance.setup_experiment(None, 0.0, Some(end_s + ts))?;
        set_parameters(&mut instance, fmu.model_description(), &parameters)?;
        instance.enter_initialization_mode()?;
        instance.exit_initialization_mode()?;
        drivers.push(DriverUnderTest {
            instance,
            _fmu: fmu,
            truck: ReferenceTruck::new(truck_params.clone())?,
            inputs,
            measured,
            gear,
            pedals,
            sample_s: Vec::with_capacity(samples),
            squared_error: 0.0,
        });
    }
    let truck_steps = (ts / truck_params.internal_step_s).round() as usize;
    let mut desired = [0.0; 11];
    let mut pedals = [0.0; 2];
    for k in 0..samples {
        let t_s = k as f64 * ts;
        desired[0] = cycle.speed_at(t_s);
        for (i, point) in desired.iter_mut().enumerate().skip(1) {
            *point = cycle.speed_at(t_s + i as f64 * preview_step_s);
        }
        for driver in &mut drivers {
            let outputs = driver.truck.outputs();
            driver.squared_error += (outputs.speed_mps - desired[0]).powi(2);
            let started = Instant::now();
            driver.instance.set_real(&driver.inputs, &desired)?;
            driver.instance.set_real(
                &driver.measured,
                &[outputs.speed_mps, outputs.engine_speed_rpm],
            )?;
            driver.instance.set_integer(&driver.gear, &[outputs.gear])?;
            driver.instance.do_step(t_s, ts, true)?;
            driver.instance.get_real(&driver.pedals, &mut pedals)?;
            driver.sample_s.push(started.elapsed().as_secs_f64());
            let truck_inputs = TruckInputs {
                accelerator_pedal_pct: pedals[0],
                brake_pedal_pct: pedals[1],
                road_grade: cycle.grade_at(t_s),
            };
            for _ in 0..truck_steps {
                driver.truck.step(&truck_inputs);
            }
        }
    }
    Ok(dirs
        .iter()
        .zip(drivers)
        .map(|(dir, mut driver)| {
            let mean_us = driver.sample_s.iter().sum::<f64>() / samples.max(1) as f64 * 1e6;
            driver.sample_s.sort_by(f64::total_cmp);
            let micro = |q: f64| quantile(&driver.sample_s, q) * 1e6;
            DriverFmuFigures {
                label: dir.display().to_string(),
                sample_us: [micro(0.5), micro(0.99), micro(0.999), micro(1.0), mean_us],
                rmse_kmh: (driver.squared_error / samples.max(1) as f64).sqrt() * 3.6,
                fmu_run: None,
            }
        })
        .collect())
}
