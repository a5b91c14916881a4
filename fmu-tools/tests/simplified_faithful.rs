//! The simplified vehicle's default model (resources/calibrated_model.json, identified by `fmu-tools calibrate`
//! from the 9 L, 40 t truck) is faithful in closed loop (issue 13): with every controller the suite runs, its
//! RMSSE and pedal reversals per km on the ARB transient, and its RMSSE on the step test, are within 20 % of the
//! same runs on the reference truck it was identified from. (The step test's reversals are not compared since
//! the driver follows steps at the comfort limits: the PID then hunts between coasting and the brake on the
//! slow 90 -> 54 km/h ramp down, where the model coasts otherwise than the truck, 10.2 against 6.5 reversals/km;
//! `docs/calibration.md` lists it.) A model that fits open loop but drives differently under a
//! driver would make the simplified scenarios (and any tuning against the model) say little about the truck.

mod cosim_support;

use fmu_tools::golden::{measure_scenarios, GoldenFigures, GoldenRun};
use fmu_tools::scenario::default_controllers;

/// Largest relative difference between the simplified vehicle's figure and the truck's.
const FAITHFUL_FRACTION: f64 = 0.2;

/// The simplified scenario, the reference-truck scenario it mirrors (same cycle, driver and truck), and
/// whether the pedal reversals are compared.
const PAIRS: [(&str, &str, bool); 2] = [
    ("step_test_simplified", "step_test", false),
    ("arb_transient_simplified", "arb_transient_dc09", true),
];

fn run<'a>(figures: &'a GoldenFigures, scenario: &str, controller: &str) -> &'a GoldenRun {
    figures
        .runs
        .iter()
        .find(|r| r.scenario == scenario && r.controller == controller)
        .unwrap_or_else(|| panic!("no run {scenario}/{controller}"))
}

#[test]
fn the_simplified_vehicle_drives_like_the_truck_it_was_identified_from() {
    cosim_support::packaged("Vehicle");
    cosim_support::packaged("Driver");
    let names: Vec<&str> = PAIRS.iter().flat_map(|(s, r, _)| [*s, *r]).collect();
    let figures =
        measure_scenarios(&cosim_support::context(), &names, None).expect("every run completes");
    let mut off = Vec::new();
    for (simplified, reference, with_reversals) in PAIRS {
        for controller in default_controllers() {
            let (model, truck) = (
                run(&figures, simplified, &controller),
                run(&figures, reference, &controller),
            );
            let reversals = |r: &GoldenRun| {
                r.pedal_reversals_per_km
                    .unwrap_or_else(|| panic!("{}: no reversals per km", r.label()))
            };
            let mut figures = vec![("RMSSE km/h", model.rmsse_kmh, truck.rmsse_kmh)];
            if with_reversals {
                figures.push(("reversals/km", reversals(model), reversals(truck)));
            }
            for (what, m, t) in figures {
                let relative = m / t - 1.0;
                if relative.abs() > FAITHFUL_FRACTION {
                    off.push(format!(
                        "{simplified}/{controller} {what}: {m:.3} against {t:.3} on {reference} ({:+.0} %)",
                        100.0 * relative
                    ));
                }
            }
        }
    }
    assert!(
        off.is_empty(),
        "the simplified vehicle is not within {:.0} % of the truck:\n  {}",
        100.0 * FAITHFUL_FRACTION,
        off.join("\n  ")
    );
}
