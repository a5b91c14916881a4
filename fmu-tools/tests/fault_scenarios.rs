//! The suite's fault scenarios, with every controller: each fault reaches the driver (its pedals part from those
//! of the same run without the fault exactly when the fault starts), the driver stays stable (pedals within 0-100
//! %, never both pressed, the speed back on the fault-free run's once the fault is over, or within the WLTP band
//! under persistent noise) and the run ends at its stop time; and the master stops cleanly when an FMU ends the
//! run with fmi2Discard or fails with fmi2Error mid-run, keeping the results up to that point and saying why.

mod cosim_support;

use std::sync::OnceLock;

use fmi_host::cosim::{Outcome, RunResult};
use fmu_tools::scenario::default_controllers;
use rayon::prelude::*;

const KMH_PER_MPS: f64 = 3.6;

/// What a run gives: its outcome, its columns, its RMSSE.
struct Run {
    label: String,
    result: RunResult,
    rmsse_kmh: Option<f64>,
}

impl Run {
    fn column(&self, name: &str) -> &[f64] {
        self.result
            .recording
            .column(name)
            .unwrap_or_else(|| panic!("{}: no column {name}", self.label))
    }

    fn time_s(&self) -> &[f64] {
        self.result.recording.time_s()
    }

    /// Rows with `from_s <= t < to_s`.
    fn rows(&self, from_s: f64, to_s: f64) -> impl Iterator<Item = usize> + '_ {
        let time_s = self.time_s();
        (0..time_s.len()).filter(move |&k| time_s[k] >= from_s && time_s[k] < to_s)
    }

    /// Whether the pedals of row `k` differ from `other`'s, bit for bit.
    fn pedals_differ(&self, other: &Run, k: usize) -> bool {
        ["driver.accelerator_pedal", "driver.brake_pedal"]
            .iter()
            .any(|name| self.column(name)[k].to_bits() != other.column(name)[k].to_bits())
    }

    /// When the pedals first part from `other`'s.
    fn first_difference_s(&self, other: &Run) -> Option<f64> {
        (0..self.time_s().len())
            .find(|&k| self.pedals_differ(other, k))
            .map(|k| self.time_s()[k])
    }

    /// The largest |speed - other's speed| with `from_s <= t < to_s` \[km/h\].
    fn largest_speed_gap_kmh(&self, other: &Run, from_s: f64, to_s: f64) -> f64 {
        let (speed, other_speed) = (self.column("vehicle.speed"), other.column("vehicle.speed"));
        self.rows(from_s, to_s)
            .map(|k| (speed[k] - other_speed[k]).abs() * KMH_PER_MPS)
            .fold(0.0, f64::max)
    }

    /// The mean accelerator with `from_s <= t < to_s` \[%\].
    fn mean_accelerator_pct(&self, from_s: f64, to_s: f64) -> f64 {
        let gas = self.column("driver.accelerator_pedal");
        let rows: Vec<usize> = self.rows(from_s, to_s).collect();
        rows.iter().map(|&k| gas[k]).sum::<f64>() / rows.len() as f64
    }

    /// Completed exactly at `stop_s`, pedals within 0-100 % and never both pressed, the speed finite.
    fn assert_sane(&self, stop_s: f64) {
        let label = &self.label;
        assert!(
            self.result.outcome.is_completed(),
            "{label}: {}",
            self.result.outcome
        );
        assert_eq!(
            self.time_s().last().copied(),
            Some(stop_s),
            "{label}: the last row"
        );
        let gas = self.column("driver.accelerator_pedal");
        let brake = self.column("driver.brake_pedal");
        let speed = self.column("vehicle.speed");
        for k in 0..self.time_s().len() {
            assert!(
                (0.0..=100.0).contains(&gas[k]) && (0.0..=100.0).contains(&brake[k]),
                "{label}: pedals {} / {} % at row {k}",
                gas[k],
                brake[k]
            );
            assert!(
                gas[k] == 0.0 || brake[k] == 0.0,
                "{label}: both pedals at row {k}"
            );
            assert!(
                speed[k].is_finite(),
                "{label}: speed {} at row {k}",
                speed[k]
            );
        }
    }
}

fn run(name: &str, controller: &str) -> Run {
    let (result, metrics) = cosim_support::run_scenario(name, controller);
    Run {
        label: format!("{name}/{controller}"),
        rmsse_kmh: metrics.ok().map(|m| m.rmsse_kmh),
        result,
    }
}

/// Each controller on `fault` and on `baseline` (the same scenario without the fault), in parallel.
fn with_and_without(fault: &str, baseline: &str) -> Vec<(Run, Run)> {
    default_controllers()
        .par_iter()
        .map(|controller| (run(fault, controller), run(baseline, controller)))
        .collect()
}

/// The ARB transient on the 16 L truck, the fault-free run of three fault scenarios, once per controller.
fn arb_dc16(controller: &str) -> &'static Run {
    static RUNS: OnceLock<Vec<Run>> = OnceLock::new();
    let runs = RUNS.get_or_init(|| {
        default_controllers()
            .par_iter()
            .map(|controller| run("arb_transient_dc16", controller))
            .collect()
    });
    let index = default_controllers()
        .iter()
        .position(|c| c == controller)
        .expect("a default controller");
    &runs[index]
}

fn with_fault_on_arb_dc16(fault: &str) -> Vec<(Run, &'static Run)> {
    default_controllers()
        .par_iter()
        .map(|controller| (run(fault, controller), arb_dc16(controller)))
        .collect()
}

/// The ARB transient's end \[s\].
const ARB_STOP_S: f64 = 668.0;

/// Asserts that the pedals of `faulty` are bit for bit those of `clean` until `start_s` and part from them
/// within `within_s` after it: the fault changed nothing before it began, and reached the driver.
fn assert_reached_at(faulty: &Run, clean: &Run, start_s: f64, within_s: f64) {
    let first = faulty.first_difference_s(clean);
    assert!(
        first.is_some_and(|t| t >= start_s && t < start_s + within_s),
        "{}: the pedals first part from the fault-free run's at {first:?} s, not within {within_s} s of {start_s} s",
        faulty.label
    );
}

/// Asserts that the speed of `faulty` is within `gap_kmh` of `clean`'s from `from_s` to `to_s`.
fn assert_back(faulty: &Run, clean: &Run, from_s: f64, to_s: f64, gap_kmh: f64) {
    let gap = faulty.largest_speed_gap_kmh(clean, from_s, to_s);
    assert!(
        gap < gap_kmh,
        "{}: {gap:.3} km/h from the fault-free run's speed between {from_s} and {to_s} s (at most {gap_kmh})",
        faulty.label
    );
}

#[test]
fn sensor_noise_reaches_every_driver_which_still_follows_within_the_wltp_band() {
    for (noisy, clean) in with_fault_on_arb_dc16("fault_speed_noise") {
        noisy.assert_sane(ARB_STOP_S);
        let label = &noisy.label;
        // The noise starts with the run: the pedals part within the first seconds (the PI + FF's start at rest
        // within 3.5 s), and then nearly every row differs (86-99 % of them).
        assert_reached_at(&noisy, clean, 0.0, 5.0);
        let rows = noisy.time_s().len();
        let differing = (0..rows).filter(|&k| noisy.pedals_differ(clean, k)).count();
        assert!(
            differing * 10 > rows * 8,
            "{label}: only {differing} of {rows} rows have other pedals than without the noise"
        );
        // Stable under it: the speed still follows within the WLTP RMSSE band (1.3 km/h; 0.45-1.21 here, twice
        // the fault-free 0.23-0.91 at most).
        let rmsse_kmh = noisy.rmsse_kmh.expect("metrics");
        assert!(
            rmsse_kmh < 1.3,
            "{label}: RMSSE {rmsse_kmh} km/h under noise"
        );
    }
}

#[test]
fn a_frozen_speed_reading_reaches_every_driver_while_frozen_and_each_recovers() {
    // Frozen from 488 s to 490 s, braking hard into a stop.
    for (frozen, clean) in with_fault_on_arb_dc16("fault_speed_freeze") {
        frozen.assert_sane(ARB_STOP_S);
        // Within the reaction time (0.2 s) and a sample.
        assert_reached_at(&frozen, clean, 488.0, 0.5);
        // Back within the ±2 km/h of the speed band 10 s after the reading thaws (the PID's integrator keeps up
        // to 1.3 km/h for a while), and without a trace after 50 s (at most 0.08 km/h).
        assert_back(&frozen, clean, 500.0, ARB_STOP_S + 1.0, 2.0);
        assert_back(&frozen, clean, 540.0, ARB_STOP_S + 1.0, 0.2);
    }
}

#[test]
fn a_grade_step_makes_every_driver_press_harder_and_each_recovers_after_it() {
    // 6 % from 200 s to 400 s.
    for (hill, flat) in with_fault_on_arb_dc16("fault_grade_step") {
        hill.assert_sane(ARB_STOP_S);
        let label = &hill.label;
        assert_reached_at(&hill, flat, 200.0, 0.5);
        // 23.5 kN more road load on 40 t: about three times the accelerator (54-58 % against 16-17 %).
        let (on_hill, on_flat) = (
            hill.mean_accelerator_pct(200.0, 400.0),
            flat.mean_accelerator_pct(200.0, 400.0),
        );
        assert!(
            on_hill > 2.0 * on_flat,
            "{label}: mean accelerator {on_hill:.1} % on the hill, {on_flat:.1} % without it"
        );
        // Back on the flat run's speed 50 s after the hill (within 0.02 km/h here).
        assert_back(&hill, flat, 450.0, ARB_STOP_S + 1.0, 0.1);
    }
}

#[test]
fn a_gearbox_stuck_in_neutral_reaches_every_driver_and_each_recovers_after_it() {
    // Neutral from 140 s to 148 s, inside the 15 -> 20 m/s acceleration of the step test.
    for (stuck, sound) in with_and_without("neutral_fault", "step_test") {
        stuck.assert_sane(350.0);
        let label = &stuck.label;
        let gear = stuck.column("vehicle.gear");
        assert!(
            stuck.rows(140.2, 148.0).all(|k| gear[k] == 0.0),
            "{label}: the gearbox is in neutral throughout the fault"
        );
        // The drivers at full accelerator react when the speed drops (the PID after 2.2 s), all while it lasts.
        assert_reached_at(&stuck, &sound, 140.0, 8.0);
        // Back on the sound run's speed 50 s after the gear is back (within 0.02 km/h here).
        assert_back(&stuck, &sound, 200.0, 351.0, 0.1);
    }
}

#[test]
fn an_fmu_that_ends_the_run_with_discard_stops_it_cleanly_and_keeps_the_results() {
    let result = run("fault_fmu_discard", "pid").result;
    match &result.outcome {
        Outcome::Stopped {
            participant,
            time_s,
            reason,
        } => {
            assert_eq!(participant, "vehicle");
            assert!((time_s - 300.0).abs() < 1e-9, "{time_s}");
            assert!(reason.contains("fmi2Terminated"), "{reason}");
        }
        other => panic!("expected a stop, got {other}"),
    }
    let last = result.recording.time_s().last().copied().expect("rows");
    assert!(
        (last - 300.0).abs() < 1e-9,
        "results kept up to the stop: last row at {last}"
    );
}

#[test]
fn an_fmu_that_fails_mid_run_stops_it_cleanly_keeps_the_results_and_says_why() {
    let result = run("fault_fmu_error", "pid").result;
    match &result.outcome {
        Outcome::Failed {
            participant,
            time_s,
            error,
        } => {
            assert_eq!(participant, "vehicle");
            assert!((time_s - 300.0).abs() < 1e-9, "{time_s}");
            assert!(error.contains("fault injection"), "{error}");
        }
        other => panic!("expected a failure, got {other}"),
    }
    assert!(
        result.recording.len() > 14_000,
        "rows up to the failure are kept"
    );
}
