//! A tuning run as a Dask worker runs it (`remote::run_task`, behind `fmu-tools tuning-run`): the same row
//! as the same closed loop run here, to the last digit; a candidate the driver refuses is a failed outcome
//! naming the parameter, not a broken task; a missing file is a broken task. Needs the packaged FMUs
//! (`FMU_DIR`, else `target/fmu`).

use std::sync::Arc;

use drive_metrics::cycle::DriveCycle;
use driver_calibration::closed_loop::{ClosedLoop, CycleSpan, DriverSetup, TableRow};
use driver_calibration::interface::InterfaceMap;
use driver_calibration::remote::{run_task, RunOutcome, RunTask};
use fmi_host::cosim::ParameterValue;

mod common;

use common::{packaged, workspace};

fn task(setup: &DriverSetup) -> RunTask {
    RunTask {
        driver: packaged("Driver.fmu"),
        vehicle: packaged("test-vehicles/CityBus.fmu"),
        map: InterfaceMap::load(&workspace().join("tools/vehicles/citybus.toml")).expect("map"),
        cycle: workspace().join("tools/cycles/hwfet.csv"),
        duration_s: Some(30.0),
        setup_name: setup.name.clone(),
        parameters: setup.parameters.clone(),
    }
}

fn without_wall_time(mut row: TableRow) -> TableRow {
    row.wall_time_s = 0.0;
    row
}

#[test]
fn a_workers_run_gives_the_local_row() {
    let setup = DriverSetup::controller("pid").with("gas_kp", ParameterValue::Real(612.5));
    let task = task(&setup);
    let closed_loop = ClosedLoop::open(&task.driver, &task.vehicle, &task.map).expect("the loop");
    let cycle = Arc::new(DriveCycle::read_csv(&task.cycle).expect("cycle"));
    let span = CycleSpan::first(cycle, 30.0);
    let here = TableRow::of(&span, &setup, &closed_loop.run(&span, &setup).expect("run"));
    let RunOutcome::Row(remote) = run_task(&task).expect("the task runs") else {
        panic!("the run failed");
    };
    assert!(here.rmsse_kmh > 0.0 && here.reversals_per_km.is_some());
    assert_eq!(without_wall_time(remote), without_wall_time(here));
}

#[test]
fn a_refused_candidate_is_a_failed_outcome_naming_the_parameter() {
    let setup = DriverSetup::controller("pid").with("gas_kp", ParameterValue::Real(-5.0));
    match run_task(&task(&setup)).expect("the task runs") {
        RunOutcome::Failed(reason) => assert!(reason.contains("gas_kp"), "{reason}"),
        RunOutcome::Row(row) => panic!("a negative gain drove: {row:?}"),
    }
}

#[test]
fn a_missing_file_is_a_task_that_cannot_run() {
    let mut task = task(&DriverSetup::controller("pid"));
    task.cycle = workspace().join("tools/cycles/no_such_cycle.csv");
    let error = run_task(&task).expect_err("no cycle");
    assert!(error.to_string().contains("no_such_cycle.csv"), "{error}");
}
