//! Scenario files: round trip, resolution against the packaged FMUs, clear errors.

mod cosim_support;

use std::path::Path;

use cosim_support::{context, packaged, repo_root};
use fmu_tools::scenario::{
    default_controllers, scenario_files, with_lead_in, FmuCache, RunOverrides, Scenario,
    ScenarioError,
};

fn suite_dir() -> std::path::PathBuf {
    repo_root().join("tools").join("scenarios")
}

#[test]
fn every_suite_scenario_round_trips_through_toml() {
    let files = scenario_files(&suite_dir()).unwrap();
    assert!(files.len() >= 11, "{files:?}");
    for file in files {
        let scenario = Scenario::from_file(&file).unwrap();
        let text = scenario.to_toml().unwrap();
        let again = Scenario::parse(&text, "round trip").unwrap();
        assert_eq!(again, scenario, "{}:\n{text}", file.display());
    }
}

#[test]
fn every_suite_scenario_resolves_with_every_controller_run() {
    packaged("Driver");
    packaged("Vehicle");
    let fmus = FmuCache::default();
    let context = context();
    for file in scenario_files(&suite_dir()).unwrap() {
        let scenario = Scenario::from_file(&file).unwrap();
        let controllers = scenario.controller_runs(&context, &fmus).unwrap();
        assert_eq!(
            controllers,
            default_controllers()
                .into_iter()
                .map(Some)
                .collect::<Vec<_>>(),
            "{}",
            file.display()
        );
        for controller in &controllers {
            let prepared = scenario
                .prepare(
                    &context,
                    &fmus,
                    controller.as_deref(),
                    &RunOverrides::default(),
                )
                .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            let roles = &prepared.roles;
            assert!(
                roles.desired_speed.is_some()
                    && roles.speed.is_some()
                    && roles.accelerator.is_some()
                    && roles.brake.is_some()
                    && roles.gear.is_some(),
                "{}: {roles:?}",
                file.display()
            );
        }
    }
}

#[test]
fn the_driver_gets_its_preview_at_its_preview_step() {
    let fmus = FmuCache::default();
    let mut scenario = Scenario::from_file(&suite_dir().join("arb_transient_dc16.toml")).unwrap();
    scenario.fmus[0].parameters.insert(
        "preview_step".into(),
        fmi_host::cosim::ParameterValue::Real(0.25),
    );
    // The driver's inputs can be recorded (read back with fmi2GetReal) like outputs.
    scenario.record = Some(vec![
        "desired_speed".into(),
        "driver.desired_speed".into(),
        "driver.desired_speed_ahead_4".into(),
    ]);
    scenario.stop_time = Some(100.0);
    let result = scenario
        .prepare(&context(), &fmus, Some("pid"), &RunOverrides::default())
        .unwrap()
        .cosimulation
        .run()
        .unwrap();
    let source = result.recording.column("desired_speed").unwrap();
    let now = result.recording.column("driver.desired_speed").unwrap();
    let ahead = result
        .recording
        .column("driver.desired_speed_ahead_4")
        .unwrap();
    // One row per 20 ms driver step; the row at t holds the inputs set at the step at t - 20 ms: the
    // desired speed then, and 4 x 0.25 s = 1 s (50 rows) after it.
    assert!(
        source.iter().any(|&v| v > 2.0),
        "the cycle moves within 100 s"
    );
    for row in 1..source.len() - 50 {
        assert_eq!(now[row], source[row - 1], "row {row}");
        assert!((ahead[row] - source[row + 49]).abs() < 1e-9, "row {row}");
    }
}

#[test]
fn an_unknown_parameter_name_is_a_clear_error() {
    let fmus = FmuCache::default();
    let mut scenario = Scenario::from_file(&suite_dir().join("step_test.toml")).unwrap();
    let vehicle = scenario
        .fmus
        .iter_mut()
        .find(|f| f.name == "vehicle")
        .unwrap();
    let value = vehicle.parameters.remove("engine").unwrap();
    vehicle.parameters.insert("enigne".into(), value);
    let error = scenario
        .prepare(&context(), &fmus, Some("pid"), &RunOverrides::default())
        .unwrap_err();
    assert!(matches!(error, ScenarioError::Cosim { .. }), "{error}");
    let message = error.to_string();
    assert!(
        message.contains("step_test")
            && message.contains("`vehicle`")
            && message.contains("`enigne`"),
        "{message}"
    );
    assert!(
        message.contains("engine, mass"),
        "lists the parameters: {message}"
    );
}

#[test]
fn an_unknown_enumeration_item_lists_the_items() {
    let fmus = FmuCache::default();
    let scenario = Scenario::from_file(&suite_dir().join("step_test.toml")).unwrap();
    let error = scenario
        .prepare(&context(), &fmus, Some("lqr"), &RunOverrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("\"lqr\"") && error.contains("pid, pi_ff, mpc"),
        "{error}"
    );
}

#[test]
fn a_missing_fmu_names_the_file() {
    let fmus = FmuCache::default();
    let mut scenario = Scenario::from_file(&suite_dir().join("step_test.toml")).unwrap();
    scenario.fmus[1].path = "NoSuch.fmu".into();
    let error = scenario
        .prepare(&context(), &fmus, Some("pid"), &RunOverrides::default())
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("NoSuch.fmu") && error.contains("`vehicle`"),
        "{error}"
    );
}

#[test]
fn malformed_toml_names_the_file_and_the_line() {
    let error = Scenario::parse("name = \"x\"\n[[fmu]\n", "bad.toml").unwrap_err();
    assert!(matches!(error, ScenarioError::Parse { .. }), "{error}");
    let message = error.to_string();
    assert!(
        message.contains("bad.toml") && message.contains("line 2"),
        "{message}"
    );
}

#[test]
fn a_scenario_without_fmus_is_refused() {
    let error = Scenario::parse("fmu = []\n", "empty.toml")
        .unwrap_err()
        .to_string();
    assert!(error.contains("no [[fmu]]"), "{error}");
}

#[test]
fn another_cycle_replaces_the_desired_speed_and_sets_the_stop_time() {
    let fmus = FmuCache::default();
    let mut scenario = Scenario::from_file(&suite_dir().join("step_test.toml")).unwrap();
    scenario.use_cycle(&repo_root().join("tools/cycles/hwfet.csv"));
    let prepared = scenario
        .prepare(&context(), &fmus, Some("pid"), &RunOverrides::default())
        .unwrap();
    let cycle = prepared.cycle.as_ref().unwrap();
    assert_eq!(cycle.name, "hwfet");
    assert_eq!(
        prepared.cosimulation.stop_tick() * prepared.cosimulation.base_tick_us(),
        765_000_000
    );
}

#[test]
fn a_lead_in_ramps_from_rest_and_shifts_the_cycle() {
    let cycle = drive_metrics::cycle::DriveCycle::read_csv(Path::new(
        &repo_root().join("tools/cycles/epa_ph2_55mph_grade.csv"),
    ))
    .unwrap();
    let shifted = with_lead_in(&cycle, 120.0, 0.3).unwrap();
    assert_eq!(shifted.speed_at(0.0), 0.0);
    assert!((shifted.speed_at(30.0) - 9.0).abs() < 1e-9);
    assert_eq!(shifted.speed_at(100.0), cycle.speed_at(0.0));
    assert_eq!(shifted.grade_at(300.0), cycle.grade_at(180.0));
    assert_eq!(shifted.end_s(), cycle.end_s() + 120.0);
    assert!(with_lead_in(&cycle, 60.0, 0.3)
        .unwrap_err()
        .contains("shorter than the ramp"));
}
