//! Pedal pumping, brake applications at steady cruise, the first action on a step and the acceleration peaks
//! (issue 12), on constructed traces with known answers.

use super::tests::{compute, trace};
use super::*;

fn zero(_: f64) -> f64 {
    0.0
}

/// Linear through `(time [s], value)` vertices, held flat before the first and after the last.
fn piecewise(vertices: &'static [(f64, f64)]) -> impl Fn(f64) -> f64 {
    move |t: f64| {
        let (first, last) = (vertices[0], vertices[vertices.len() - 1]);
        if t <= first.0 {
            return first.1;
        }
        vertices
            .windows(2)
            .find(|pair| t <= pair[1].0)
            .map_or(last.1, |pair| {
                let ((t0, v0), (t1, v1)) = (pair[0], pair[1]);
                v0 + (v1 - v0) * (t - t0) / (t1 - t0)
            })
    }
}

/// Triangle between 20 and 30 % with a period of 3 s, rising from 20 % at 0 s: turning points every 1.5 s.
fn sawtooth(t: f64) -> f64 {
    let phase = (t / 3.0).fract();
    20.0 + 10.0 * (1.0 - (2.0 * phase - 1.0).abs())
}

#[test]
fn sawtooth_accelerator_pumps_seven_times_in_ten_seconds() {
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, sawtooth, zero)).pedals;
    // Turning points at 1.5, 3.0, ..., 28.5 s (30 s is the end): 19 reversals beyond both thresholds.
    assert_eq!(pedals.accelerator_reversals, 19);
    // [1.5 s, 11.5 s) holds those at 1.5, 3.0, ..., 10.5 s.
    assert_eq!(pedals.accelerator_pumping.max_reversals, 7);
    let start = pedals.accelerator_pumping.window_start_s.unwrap();
    assert!((start - 1.5).abs() < 1e-9, "{start}");
    assert_eq!(
        pedals.brake_pumping,
        PedalPumping {
            max_reversals: 0,
            window_start_s: None
        }
    );
}

#[test]
fn swings_of_1_5_percent_are_reversals_but_no_pumping() {
    // Counted by the 1 % dead band of the reversals per km, below the 2 % of pumping.
    let small = |t: f64| 25.0 + 0.15 * (sawtooth(t) - 25.0);
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, small, zero)).pedals;
    assert_eq!(pedals.accelerator_reversals, 19);
    assert_eq!(pedals.accelerator_pumping.max_reversals, 0);
}

#[test]
fn a_reversal_exactly_one_window_later_falls_in_the_next_window() {
    // Turning points at 1, 2, 3, 10.5 and 11 s: [1 s, 11 s) holds four, [2 s, 12 s) four too.
    static AT_11: [(f64, f64); 7] = [
        (0.0, 20.0),
        (1.0, 30.0),
        (2.0, 20.0),
        (3.0, 30.0),
        (10.5, 20.0),
        (11.0, 30.0),
        (12.0, 20.0),
    ];
    let pedals = compute(&trace(20.0, |_| 10.0, |_| 10.0, piecewise(&AT_11), zero)).pedals;
    assert_eq!(pedals.accelerator_pumping.max_reversals, 4);
    assert_eq!(pedals.accelerator_pumping.window_start_s, Some(1.0));

    // The last peak 10 ms earlier is inside the first window.
    static AT_10_99: [(f64, f64); 7] = [
        (0.0, 20.0),
        (1.0, 30.0),
        (2.0, 20.0),
        (3.0, 30.0),
        (10.5, 20.0),
        (10.99, 30.0),
        (12.0, 20.0),
    ];
    let pedals = compute(&trace(20.0, |_| 10.0, |_| 10.0, piecewise(&AT_10_99), zero)).pedals;
    assert_eq!(pedals.accelerator_pumping.max_reversals, 5);
    assert_eq!(pedals.accelerator_pumping.window_start_s, Some(1.0));
}

#[test]
fn brake_pumping_is_counted_apart_from_the_accelerator() {
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, zero, sawtooth)).pedals;
    assert_eq!(pedals.brake_pumping.max_reversals, 7);
    assert_eq!(pedals.accelerator_pumping.max_reversals, 0);
}

/// 100 s at a steady 20 m/s on the accelerator, with one brake tap of `tap_pct` from `tap_s` for 1 s.
fn cruise_with_tap(tap_s: f64, tap_pct: f64) -> Trace {
    let tap = move |t: f64| (tap_s..tap_s + 1.0).contains(&(t + 1e-9));
    trace(
        100.0,
        |_| 20.0,
        |_| 20.0,
        move |t| if tap(t) { 0.0 } else { 30.0 },
        move |t| if tap(t) { tap_pct } else { 0.0 },
    )
}

#[test]
fn a_brake_tap_at_steady_cruise_on_a_flat_road_is_one_application() {
    let cruise = compute(&cruise_with_tap(50.0, 10.0)).pedals.steady_cruise;
    // Steady from 0 s to the end, counted from 20 s to 5 s before the end: 75 s at 20 m/s.
    assert!((cruise.duration_s - 75.0).abs() < 1e-6, "{cruise:?}");
    assert!((cruise.distance_km - 1.5).abs() < 1e-6, "{cruise:?}");
    assert_eq!(cruise.brake_applications, 1);
    let per_km = cruise.brake_applications_per_km.unwrap();
    assert!((per_km - 1.0 / 1.5).abs() < 1e-6, "{per_km}");
    assert!(!cruise.grade_recorded);

    // A recorded flat road gives the same.
    let mut flat = cruise_with_tap(50.0, 10.0);
    flat.grade = Some(vec![0.004; flat.len()]);
    let cruise = compute(&flat).pedals.steady_cruise;
    assert_eq!(cruise.brake_applications, 1);
    assert!(cruise.grade_recorded);
}

#[test]
fn a_brake_tap_on_a_graded_road_is_not_at_flat_cruise() {
    let mut graded = cruise_with_tap(50.0, 10.0);
    graded.grade = Some(vec![-0.02; graded.len()]);
    let cruise = compute(&graded).pedals.steady_cruise;
    assert_eq!(cruise.duration_s, 0.0);
    assert_eq!(cruise.distance_km, 0.0);
    assert_eq!(cruise.brake_applications, 0);
    assert_eq!(cruise.brake_applications_per_km, None);

    // A hill from 40 s to 60 s: the tap at 50 s is on it, and the flat needs 20 s again after it.
    let mut hill = cruise_with_tap(50.0, 10.0);
    let time_s = hill.time_s.clone();
    hill.grade = Some(
        time_s
            .iter()
            .map(|&t| {
                if (40.0..60.0).contains(&(t + 1e-9)) {
                    -0.02
                } else {
                    0.0
                }
            })
            .collect(),
    );
    let cruise = compute(&hill).pedals.steady_cruise;
    assert_eq!(cruise.brake_applications, 0);
    // 20-35 s and 80-95 s.
    assert!((cruise.duration_s - 30.0).abs() < 1e-6, "{cruise:?}");
    assert_eq!(cruise.brake_applications_per_km, Some(0.0));
}

#[test]
fn a_brake_tap_in_the_run_in_or_below_the_threshold_is_not_counted() {
    let early = compute(&cruise_with_tap(10.0, 10.0)).pedals.steady_cruise;
    assert_eq!(early.brake_applications, 0);
    let light = compute(&cruise_with_tap(50.0, 0.8)).pedals.steady_cruise;
    assert_eq!(light.brake_applications, 0);
}

#[test]
fn a_brake_ahead_of_a_slow_down_is_no_cruise_braking() {
    // The desired speed falls from 70 s on; a brake 3 s before it is anticipation, 6 s before it is not.
    let slowing = |t: f64| (20.0 - 0.5 * (t - 70.0).max(0.0)).max(10.0);
    let braked_at = |tap_s: f64| {
        let tap = move |t: f64| (tap_s..tap_s + 1.0).contains(&(t + 1e-9));
        let trace = trace(
            100.0,
            slowing,
            slowing,
            move |t| if tap(t) { 0.0 } else { 30.0 },
            move |t| if tap(t) { 10.0 } else { 0.0 },
        );
        compute(&trace).pedals.steady_cruise.brake_applications
    };
    assert_eq!(braked_at(67.0), 0);
    assert_eq!(braked_at(64.0), 1);
}

#[test]
fn a_standstill_or_a_ramp_is_no_steady_cruise() {
    let stop = compute(&trace(100.0, zero, zero, zero, |_| 20.0)).pedals;
    assert_eq!(stop.steady_cruise.duration_s, 0.0);
    assert_eq!(stop.steady_cruise.brake_applications_per_km, None);
    // 0.06 m/s² of slope.
    let ramp = |t: f64| 10.0 + 0.06 * t;
    let ramping = compute(&trace(100.0, ramp, ramp, |_| 30.0, zero)).pedals;
    assert_eq!(ramping.steady_cruise.duration_s, 0.0);
}

/// A step of the desired speed from 10 to 15 m/s at 30 s (the last sample at 10 m/s is at 29.99 s); the truck
/// starts to follow at 30.5 s at 1 m/s² (10 % of the step at 31 s). The accelerator wobbles by ±0.5 % at 30 %
/// but from `press_s` to 40 s, where it is at 60 % (released to 30 % for the 0.3 s from `release_s`); a blip to 40 %
/// at 25 s for 0.2 s returns 3.3 s before the press.
fn step_up_pressed_at_released_at(press_s: f64, release_s: f64) -> Trace {
    let desired = |t: f64| if t + 1e-9 < 30.0 { 10.0 } else { 15.0 };
    let driven = |t: f64| (10.0 + (t - 30.5).max(0.0)).min(15.0);
    let accelerator = move |t: f64| {
        if (release_s..release_s + 0.3).contains(&(t + 1e-9)) {
            30.0
        } else if (press_s..40.0).contains(&(t + 1e-9)) {
            60.0
        } else if (25.0..25.2).contains(&t) {
            40.0
        } else {
            30.0 + 0.5 * (std::f64::consts::TAU * t).sin()
        }
    };
    trace(70.0, desired, driven, accelerator, zero)
}

/// [`step_up_pressed_at_released_at`] without the release.
fn step_up_pressed_at(press_s: f64) -> Trace {
    step_up_pressed_at_released_at(press_s, 1000.0)
}

#[test]
fn the_first_action_on_a_step_is_the_press_that_leads_into_the_response() {
    // The lift at 40 s, with the response under way, does not hide it.
    let steps = compute(&step_up_pressed_at(28.5)).steps;
    assert_eq!(steps.len(), 1);
    assert!((steps[0].start_s - 29.99).abs() < 1e-9);
    let first = steps[0].first_action_s.unwrap();
    assert!((first - (28.5 - 29.99)).abs() < 1e-9, "{first}");

    // Pressed after the step.
    let late = compute(&step_up_pressed_at(30.2)).steps[0]
        .first_action_s
        .unwrap();
    assert!((late - (30.2 - 29.99)).abs() < 1e-9, "{late}");
}

#[test]
fn a_short_release_does_not_end_the_first_action() {
    // Pressed at 28.5 s, back at 30 % for 0.3 s from 29 s: still one action from 28.5 s.
    let steps = compute(&step_up_pressed_at_released_at(28.5, 29.0)).steps;
    let first = steps[0].first_action_s.unwrap();
    assert!((first - (28.5 - 29.99)).abs() < 1e-9, "{first}");
}

#[test]
fn releasing_and_braking_before_a_step_down_is_its_first_action() {
    // 15 -> 10 m/s at 30 s; the accelerator is released over 0.5 s from 29 s, the brake pressed from 30.2 s.
    let desired = |t: f64| if t + 1e-9 < 30.0 { 15.0 } else { 10.0 };
    let driven = |t: f64| (15.0 - (t - 30.5).max(0.0)).max(10.0);
    let accelerator = |t: f64| (30.0 * (1.0 - (t - 29.0) / 0.5)).clamp(0.0, 30.0);
    let brake = |t: f64| if (30.2..35.0).contains(&t) { 20.0 } else { 0.0 };
    let steps = compute(&trace(70.0, desired, driven, accelerator, brake)).steps;
    // The effort leaves 30 - 2 % at the first sample below 28 %: 29.04 s.
    let first = steps[0].first_action_s.unwrap();
    assert!((first - (29.04 - 29.99)).abs() < 1e-9, "{first}");
}

#[test]
fn a_step_down_before_the_old_level_is_reached_still_has_its_first_action() {
    // 25 -> 15 m/s at 30 s; at full accelerator the truck has only reached 23 m/s when the accelerator is
    // released at 29.5 s, and slows at 1 m/s² from 30.5 s. It was already 30 % of the way down at the search's
    // start (20 s, 22 m/s).
    let desired = |t: f64| if t + 1e-9 < 30.0 { 25.0 } else { 15.0 };
    let driven = |t: f64| {
        if t < 30.5 {
            20.0 + 0.1 * t.min(30.0)
        } else {
            (23.0 - (t - 30.5)).max(15.0)
        }
    };
    let accelerator = |t: f64| if t + 1e-9 < 29.5 { 100.0 } else { 0.0 };
    let steps = compute(&trace(70.0, desired, driven, accelerator, zero)).steps;
    let first = steps[0].first_action_s.unwrap();
    assert!((first - (29.5 - 29.99)).abs() < 1e-9, "{first}");
}

#[test]
fn a_step_without_a_pedal_move_has_no_first_action() {
    let steps = compute(&step_up_pressed_at(1000.0)).steps;
    assert_eq!(steps[0].first_action_s, None);
}

#[test]
fn acceleration_peaks_are_the_ramps_of_the_smoothed_speed() {
    // 0.5 m/s² from 10 s to 20 s, 1 m/s² down from 40 s to 45 s; the target holds 10 m/s.
    let driven = piecewise(&[(10.0, 10.0), (20.0, 15.0), (40.0, 15.0), (45.0, 10.0)]);
    let accelerations = compute(&trace(60.0, |_| 10.0, driven, |_| 30.0, zero)).accelerations;
    let driven = &accelerations.driven;
    assert!(
        (driven.max_acceleration_mps2 - 0.5).abs() < 1e-9,
        "{driven:?}"
    );
    assert!(
        (driven.max_deceleration_mps2 - 1.0).abs() < 1e-9,
        "{driven:?}"
    );
    let at = driven.max_acceleration_at_s.unwrap();
    assert!((10.0..=20.0).contains(&at), "{at}");
    let at = driven.max_deceleration_at_s.unwrap();
    assert!((40.0..=45.0).contains(&at), "{at}");
    assert_eq!(accelerations.target, AccelerationPeaks::default());
}

#[test]
fn a_target_step_shows_what_it_asks_of_the_vehicle() {
    // 5 m/s in 10 ms, smoothed by J2951 over ±0.4 s: far beyond what a truck can do.
    let desired = |t: f64| if t + 1e-9 < 30.0 { 10.0 } else { 15.0 };
    let target = compute(&trace(60.0, desired, desired, |_| 30.0, zero))
        .accelerations
        .target;
    assert!(target.max_acceleration_mps2 > 5.0, "{target:?}");
    let at = target.max_acceleration_at_s.unwrap();
    assert!((at - 30.0).abs() < 0.5, "{at}");
    assert_eq!(target.max_deceleration_mps2, 0.0);
}

#[test]
fn settings_refuse_an_empty_pumping_window() {
    let settings = MetricSettings {
        pumping_window_s: 0.0,
        ..MetricSettings::default()
    };
    assert!(matches!(
        settings.validate(),
        Err(MetricsError::InvalidSetting {
            parameter: "pumping_window_s",
            ..
        })
    ));
}

#[test]
fn a_trace_with_a_nan_grade_is_refused() {
    let mut trace = trace(10.0, |_| 10.0, |_| 10.0, |_| 30.0, zero);
    trace.grade = Some(vec![0.0; trace.len()]);
    trace.grade.as_mut().unwrap()[3] = f64::NAN;
    let error = Metrics::compute(&trace, &MetricSettings::default()).unwrap_err();
    assert!(
        matches!(
            error,
            MetricsError::NonFinite {
                column: "grade",
                index: 3,
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn the_new_figures_serialise_to_json() {
    let metrics = compute(&cruise_with_tap(50.0, 10.0));
    let json = serde_json::to_value(&metrics).unwrap();
    assert_eq!(json["pedals"]["steady_cruise"]["brake_applications"], 1);
    assert_eq!(json["pedals"]["accelerator_pumping"]["max_reversals"], 1);
    assert!(json["accelerations"]["driven"]["max_acceleration_at_s"].is_null());
}
