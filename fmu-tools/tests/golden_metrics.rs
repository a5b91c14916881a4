//! The suite's figures do not move unnoticed: the step test and both ARB transients, with every controller the
//! suite runs on them, through the packaged FMUs and the Rust master as the suite runs them, must give the RMSSE,
//! IWR, band violations and pedal reversals committed in tests/golden/suite_metrics.json (within the tolerances
//! of `fmu_tools::golden`) and the same ranking of the controllers per scenario.

mod cosim_support;

use std::time::Instant;

use fmu_tools::golden::{
    differences, golden_path, measure, GoldenFigures, GOLDEN_FILE, GOLDEN_SCENARIOS,
    REFRESH_COMMAND,
};
use fmu_tools::scenario::default_controllers;

#[test]
fn the_suite_figures_match_the_golden_ones() {
    cosim_support::packaged("Vehicle");
    cosim_support::packaged("Driver");
    let golden = GoldenFigures::read(&golden_path(&cosim_support::repo_root()))
        .unwrap_or_else(|why| panic!("{why}; write it with `{REFRESH_COMMAND}`"));
    let started = Instant::now();
    let now = measure(&cosim_support::context(), None).expect("every golden run completes");
    eprintln!(
        "{} golden runs in {:.1} s wall",
        now.runs.len(),
        started.elapsed().as_secs_f64()
    );
    assert_eq!(
        now.runs.len(),
        GOLDEN_SCENARIOS.len() * default_controllers().len(),
        "every controller on every golden scenario"
    );
    let moved = differences(&golden, &now);
    assert!(
        moved.is_empty(),
        "{} golden figures moved:\n  {}\n\nIf the change is meant to move them, refresh the figures deliberately \
         and commit {GOLDEN_FILE} with it:\n  {REFRESH_COMMAND}",
        moved.len(),
        moved.join("\n  ")
    );
}
