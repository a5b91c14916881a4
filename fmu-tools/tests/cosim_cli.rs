//! The `run` and `suite` commands: files written, exit codes, clear errors.

mod cosim_support;

use std::path::Path;
use std::process::{Command, Output};

use cosim_support::{fmu_dir, packaged, repo_root};

fn fmu_tools(args: &[&str]) -> Output {
    packaged("Vehicle");
    packaged("Driver");
    Command::new(env!("CARGO_BIN_EXE_fmu-tools"))
        .args(args)
        .current_dir(repo_root())
        .env("FMU_DIR", fmu_dir())
        .output()
        .expect("run fmu-tools")
}

fn text(output: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        output.status.code(),
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

const VEHICLE_ONLY: &str = r#"
controllers = []
stop_time = 2.0

[[fmu]]
name = "vehicle"
path = "Vehicle.fmu"
step = 0.01

[[source]]
target = "vehicle.accelerator_pedal"
constant = 20.0
"#;

const SHORT_STEP_TEST: &str = r#"
controllers = ["pid"]
stop_time = 30.0
record_interval = 0.02
connections = [
    "vehicle.speed -> driver.speed",
    "vehicle.gear -> driver.gear",
    "vehicle.engine_speed -> driver.engine_speed",
    "driver.accelerator_pedal -> vehicle.accelerator_pedal",
    "driver.brake_pedal -> vehicle.brake_pedal",
]

[desired_speed]
builtin = "thesis_step_test"

[[fmu]]
name = "driver"
path = "Driver.fmu"
step = 0.02

[[fmu]]
name = "vehicle"
path = "Vehicle.fmu"
step = 0.01
parameters = { engine = "dc09" }
"#;

#[test]
fn run_writes_the_trace_the_metrics_and_the_plot() {
    let out = tempfile::tempdir().unwrap();
    let output = fmu_tools(&[
        "run",
        "tools/scenarios/step_test.toml",
        "--controller",
        "pid",
        "--out",
        &out.path().display().to_string(),
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let folder = out.path().join("step_test/pid");
    let trace = std::fs::read_to_string(folder.join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    assert!(
        header
            .starts_with("\"time\",\"desired_speed\",\"road_grade\",\"driver.accelerator_pedal\""),
        "{header}"
    );
    assert!(header.contains("\"vehicle.speed\""), "{header}");
    assert!(
        trace.lines().last().unwrap().starts_with("350.0,"),
        "ends at the stop time"
    );
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(folder.join("metrics.json")).unwrap())
            .unwrap();
    assert_eq!(metrics["controller"], "pid");
    assert!(metrics["metrics"]["rmsse_kmh"].as_f64().unwrap() > 0.0);
    assert_eq!(
        metrics["metrics"]["pedals"]["both_pressed_s"].as_f64(),
        Some(0.0)
    );
    assert!(metrics["stats"]["do_steps"].as_u64().unwrap() > 50_000);
    let png = std::fs::read(folder.join("plot.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("RMSSE km/h") && stdout.contains("step_test: pid only"),
        "{stdout}"
    );
}

#[test]
fn run_against_another_cycle_stops_at_its_end() {
    let out = tempfile::tempdir().unwrap();
    let output = fmu_tools(&[
        "run",
        "tools/scenarios/arb_transient_dc16.toml",
        "--cycle",
        "tools/cycles/hwfet.csv",
        "--controller",
        "pi_ff",
        "--out",
        &out.path().display().to_string(),
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let trace =
        std::fs::read_to_string(out.path().join("arb_transient_dc16/pi_ff/trace.csv")).unwrap();
    assert!(
        trace.lines().last().unwrap().starts_with("765.0,"),
        "hwfet lasts 765 s"
    );
}

#[test]
fn run_logs_every_fmi_call_when_asked() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("vehicle_only.toml");
    std::fs::write(&scenario, VEHICLE_ONLY).unwrap();
    let log = dir.path().join("calls.log");
    let output = fmu_tools(&[
        "run",
        &scenario.display().to_string(),
        "--out",
        &dir.path().join("out").display().to_string(),
        "--log-calls",
        &log.display().to_string(),
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let calls = std::fs::read_to_string(&log).unwrap();
    assert_eq!(
        calls.lines().filter(|l| l.contains("fmi2DoStep(")).count(),
        200
    );
    assert!(
        calls.contains("[vehicle] fmi2SetReal(") && calls.contains("value=[20]"),
        "{calls}"
    );
    // No desired speed: no metrics, said so; the trace is written all the same.
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("no metrics"), "{stdout}");
    assert!(dir
        .path()
        .join("out/vehicle_only/default/trace.csv")
        .is_file());
}

#[test]
fn a_malformed_scenario_exits_non_zero_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("bad.toml");
    std::fs::write(
        &scenario,
        VEHICLE_ONLY.replace("step = 0.01", "step = 0.01\nstpe = 2"),
    )
    .unwrap();
    let output = fmu_tools(&[
        "run",
        &scenario.display().to_string(),
        "--out",
        "/nonexistent/never",
    ]);
    assert!(!output.status.success(), "{}", text(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("bad.toml") && stderr.contains("stpe"),
        "{stderr}"
    );
    assert!(!Path::new("/nonexistent/never").exists());
}

#[test]
fn a_scenario_with_an_unknown_parameter_exits_non_zero() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("typo.toml");
    std::fs::write(
        &scenario,
        VEHICLE_ONLY.replace(
            "step = 0.01",
            "step = 0.01\nparameters = { enigne = \"dc16\" }",
        ),
    )
    .unwrap();
    let output = fmu_tools(&["run", &scenario.display().to_string()]);
    assert!(!output.status.success(), "{}", text(&output));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("`enigne`") && stderr.contains("Vehicle"),
        "{stderr}"
    );
}

#[test]
fn the_suite_runs_a_folder_and_writes_the_report() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = dir.path().join("scenarios");
    std::fs::create_dir(&scenarios).unwrap();
    std::fs::write(scenarios.join("a_vehicle_only.toml"), VEHICLE_ONLY).unwrap();
    std::fs::write(scenarios.join("b_short_step.toml"), SHORT_STEP_TEST).unwrap();
    let out = dir.path().join("out");
    let output = fmu_tools(&[
        "suite",
        "--scenarios",
        &scenarios.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--jobs",
        "2",
        "--quiet",
    ]);
    assert!(output.status.success(), "{}", text(&output));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("| b_short_step | pid | ok |"), "{report}");
    assert!(report.contains("(b_short_step/pid/plot.png)"), "{report}");
    assert!(
        report.contains("a_vehicle_only: no completed run with metrics"),
        "{report}"
    );
    assert!(out.join("b_short_step/pid/metrics.json").is_file());
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("suite: 2 runs"), "{stdout}");
}

#[test]
fn the_suite_exits_non_zero_when_a_run_cannot_start() {
    let dir = tempfile::tempdir().unwrap();
    let scenarios = dir.path().join("scenarios");
    std::fs::create_dir(&scenarios).unwrap();
    std::fs::write(scenarios.join("good.toml"), VEHICLE_ONLY).unwrap();
    std::fs::write(
        scenarios.join("missing.toml"),
        VEHICLE_ONLY.replace("Vehicle.fmu", "Missing.fmu"),
    )
    .unwrap();
    let out = dir.path().join("out");
    let output = fmu_tools(&[
        "suite",
        "--scenarios",
        &scenarios.display().to_string(),
        "--out",
        &out.display().to_string(),
        "--quiet",
    ]);
    assert!(!output.status.success(), "{}", text(&output));
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        stdout.contains("Missing.fmu") && stdout.contains("FAILED"),
        "{stdout}"
    );
    // The good run still ran and the report was written.
    assert!(out.join("good/default/trace.csv").is_file());
    assert!(out.join("report.md").is_file());
}

/// The last recorded `vehicle.speed` of `trace.csv` in `folder`.
fn last_vehicle_speed(folder: &Path) -> f64 {
    let trace = std::fs::read_to_string(folder.join("trace.csv")).expect("the run's trace.csv");
    let header: Vec<&str> = trace.lines().next().expect("a header").split(',').collect();
    let column = header
        .iter()
        .position(|name| *name == "\"vehicle.speed\"")
        .expect("a vehicle.speed column");
    let last = trace.lines().last().expect("a row");
    last.split(',')
        .nth(column)
        .and_then(|cell| cell.parse().ok())
        .expect("a speed in the last row")
}

#[test]
fn run_sets_a_parameter_given_on_the_command_line_on_top_of_the_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = dir.path().join("vehicle_only.toml");
    std::fs::write(&scenario, VEHICLE_ONLY).unwrap();
    let scenario = scenario.display().to_string();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["run", &scenario, "--out"];
        let out_text = out.display().to_string();
        args.push(&out_text);
        args.extend_from_slice(extra);
        let output = fmu_tools(&args);
        assert!(output.status.success(), "{}", text(&output));
        last_vehicle_speed(&out.join("vehicle_only/default"))
    };
    let as_written_mps = run("default", &[]);
    let light_mps = run("light", &["--set", "vehicle.mass=15000"]);
    let heavy_mps = run("heavy", &["--set", "vehicle.mass=40000.0"]);
    // The same pedal for 2 s: a lighter truck is faster.
    assert!(
        light_mps > heavy_mps + 0.05,
        "{light_mps} vs {heavy_mps} m/s"
    );
    assert!(as_written_mps > 0.0);

    let refused = |setting: &str, expected: &str| {
        let out = dir.path().join("refused").display().to_string();
        let output = fmu_tools(&["run", &scenario, "--out", &out, "--set", setting]);
        assert_eq!(output.status.code(), Some(1), "{}", text(&output));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(stderr.contains(expected), "{setting}: {stderr}");
    };
    refused("driver.gas_kp=300", "no FMU \"driver\" (FMUs: vehicle)");
    refused("vehicle.no_such_parameter=1", "no_such_parameter");
    refused("vehicle.mass", "expected FMU.NAME=VALUE");
    refused("vehicle.engine=dc12", "dc12");
    // Read as the variable's type in the FMU's model description, as `simulate --start-value` reads it.
    refused("vehicle.mass=heavy", "is not a number");
}
