//! Human anticipation (issue 12): with the preview fed, no controller acts on a step of the desired speed
//! earlier than its lead plus the drive-quality band's 1 s time tolerance, and a step is followed at the comfort
//! limits (`comfort_acceleration`, `comfort_deceleration`), not at what the truck could do. On the suite's
//! anticipation profile (0 -> 50 km/h at 10 s, back to 0 at 60 s) and the thesis's step test, every controller.

mod cosim_support;

use driver_model::reference_shaping::{ShapingLimits, ANTICIPATION_S};
use driver_model::DriverSettings;
use fmu_tools::report::default_lead_s;
use fmu_tools::scenario::default_controllers;
use rayon::prelude::*;

/// The mean acceleration of a step's response, from 10 to 90 % of it, may pass the comfort limit by this
/// fraction: the controller closes in on the shaped ramp after each gear shift's interruption.
const MEAN_MARGIN: f64 = 0.1;

const KMH_PER_MPS: f64 = 3.6;

/// A step's response: its mean acceleration from 10 to 90 % of the step (the rise time).
struct Rise {
    start_s: f64,
    from_kmh: f64,
    to_kmh: f64,
    mean_mps2: f64,
}

struct StepFigures {
    label: String,
    first_actions_s: Vec<(f64, Option<f64>)>,
    rises: Vec<Rise>,
}

fn run(name: &str, controller: &str) -> StepFigures {
    let (result, metrics) = cosim_support::run_scenario(name, controller);
    assert!(
        result.outcome.is_completed(),
        "{name}/{controller}: {}",
        result.outcome
    );
    let metrics = metrics.expect("metrics");
    StepFigures {
        label: format!("{name}/{controller}"),
        first_actions_s: metrics
            .steps
            .iter()
            .map(|step| (step.start_s, step.first_action_s))
            .collect(),
        rises: metrics
            .steps
            .iter()
            .filter_map(|step| {
                let rise_s = step.rise_time_s?;
                Some(Rise {
                    start_s: step.start_s,
                    from_kmh: step.from_kmh,
                    to_kmh: step.to_kmh,
                    mean_mps2: 0.8 * (step.to_kmh - step.from_kmh).abs() / KMH_PER_MPS / rise_s,
                })
            })
            .collect(),
    }
}

fn every_controller_on(scenarios: &[&str]) -> Vec<(String, StepFigures)> {
    let runs: Vec<(&str, String)> = scenarios
        .iter()
        .flat_map(|s| default_controllers().into_iter().map(move |c| (*s, c)))
        .collect();
    runs.par_iter()
        .map(|(scenario, controller)| (controller.clone(), run(scenario, controller)))
        .collect()
}

#[test]
fn no_controller_acts_on_a_step_earlier_than_its_lead_and_the_bands_tolerance() {
    let sample_s = DriverSettings::DEFAULT.common.sample_time_s;
    let mut early = Vec::new();
    for (controller, figures) in every_controller_on(&["anticipation_50kmh", "step_test"]) {
        let allowed_s = default_lead_s(&controller) + ANTICIPATION_S;
        assert!(
            !figures.first_actions_s.is_empty(),
            "{}: no step found",
            figures.label
        );
        for (step_s, first_action_s) in &figures.first_actions_s {
            // One driver sample of slack: the action is read on recorded samples.
            if first_action_s.is_some_and(|a| a < -allowed_s - sample_s) {
                early.push(format!(
                    "{} step at {step_s:.1} s: first action {first_action_s:.2?} s, allowed -{allowed_s:.2} s",
                    figures.label
                ));
            }
        }
    }
    assert!(early.is_empty(), "acted early: {early:#?}");
}

#[test]
fn a_step_is_followed_at_the_comfort_limits_not_beyond() {
    let common = DriverSettings::DEFAULT.common;
    // Only the comfort limits are read here, not how far ahead a step is seen.
    let limits = ShapingLimits::of(&common, 0.0);
    let mut beyond = Vec::new();
    for (_, figures) in every_controller_on(&["anticipation_50kmh", "step_test"]) {
        for step in &figures.rises {
            // VECTO's limits fall with speed: the step's lower speed has the largest limit along it.
            let low_mps = step.from_kmh.min(step.to_kmh) / KMH_PER_MPS;
            let limit_mps2 = if step.to_kmh > step.from_kmh {
                limits.acceleration_at(low_mps)
            } else {
                limits.deceleration_at(low_mps)
            };
            if step.mean_mps2 > limit_mps2 * (1.0 + MEAN_MARGIN) {
                beyond.push(format!(
                    "{} step at {:.1} s ({:.0} -> {:.0} km/h): {:.2} m/s² from 10 to 90 %, limit {limit_mps2:.2}",
                    figures.label, step.start_s, step.from_kmh, step.to_kmh, step.mean_mps2
                ));
            }
        }
    }
    assert!(beyond.is_empty(), "beyond the comfort limits: {beyond:#?}");
}
