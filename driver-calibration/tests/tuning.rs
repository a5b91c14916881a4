//! The auto-tuning on a packaged test vehicle: each controller's tuned objective is no worse than the shipped
//! values' (the search keeps the start when it finds nothing better), the convergence curve never rises, every
//! tuned value is inside the driver's declared range, and a search that moved a knob drives differently. Needs
//! the packaged FMUs (`FMU_DIR`, else `target/fmu`).

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use drive_metrics::cycle::DriveCycle;
use driver_calibration::closed_loop::{ClosedLoop, CycleSpan};
use driver_calibration::interface::InterfaceMap;
use driver_calibration::tuning::{evaluations, tunables, tune, ObjectiveWeights, TuningOptions};
use fmi_host::model_description::VariableKind;

mod common;

use common::{packaged, workspace};

#[test]
fn tuning_never_ends_worse_than_it_started_and_stays_within_the_ranges() {
    let map =
        InterfaceMap::load(&workspace().join("tools/vehicles/electrictruck.toml")).expect("map");
    let closed_loop = ClosedLoop::open(
        &packaged("Driver.fmu"),
        &packaged("test-vehicles/ElectricTruck.fmu"),
        &map,
    )
    .expect("the loop");
    let cycle = Arc::new(
        DriveCycle::read_csv(&workspace().join("tools/cycles/wltc_class3b.csv")).expect("cycle"),
    );
    let options = TuningOptions {
        spans: vec![CycleSpan::first(cycle, 40.0)],
        iterations: 3,
        restarts: 1,
        weights: ObjectiveWeights::default(),
        dask: None,
    };
    let tunables = tunables();
    let steps = AtomicUsize::new(0);
    let tuned = tune(&closed_loop, &tunables, &options, &|| {
        steps.fetch_add(1, Ordering::Relaxed);
    })
    .expect("tuned");
    // One progress step per evaluation of the search, each on the convergence curve.
    let done = steps.load(Ordering::Relaxed);
    let curve: usize = tuned.iter().map(|t| t.history.len()).sum();
    assert!(
        done > tunables.len() && done == curve,
        "{done} steps, {curve} points"
    );
    let announced: u64 = tunables.iter().map(|t| evaluations(t, &options)).sum();
    assert!(announced > 0);
    let description = closed_loop.driver.model_description();
    let mut moved = 0;
    for t in &tuned {
        assert!(
            t.objective <= t.start_objective,
            "{}: {} > {}",
            t.controller,
            t.objective,
            t.start_objective
        );
        assert!(
            t.history.windows(2).all(|w| w[1] <= w[0]),
            "{}: {:?}",
            t.controller,
            t.history
        );
        for ((name, value), (_, start)) in t.values.iter().zip(&t.start_values) {
            let Some(VariableKind::Real(real)) = description.variable(name).map(|v| &v.kind) else {
                panic!("{name} is not a Real parameter of the driver");
            };
            let (low, high) = (real.min.unwrap_or(f64::MIN), real.max.unwrap_or(f64::MAX));
            assert!(
                (low..=high).contains(value),
                "{name} = {value} outside [{low}, {high}]"
            );
            moved += usize::from(value != start);
        }
    }
    assert!(moved > 0, "no knob moved: {tuned:?}");
}
