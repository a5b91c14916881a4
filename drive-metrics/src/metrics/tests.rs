use super::*;
use crate::cycle::DriveCycle;

const DT_S: f64 = 0.01;

/// A trace sampled every 10 ms over `duration_s`, each signal a function of time; gear 12 throughout.
pub(super) fn trace(
    duration_s: f64,
    desired_mps: impl Fn(f64) -> f64,
    driven_mps: impl Fn(f64) -> f64,
    accelerator_pct: impl Fn(f64) -> f64,
    brake_pct: impl Fn(f64) -> f64,
) -> Trace {
    let samples = (duration_s / DT_S).round() as usize + 1;
    let mut trace = Trace::with_capacity(samples);
    for k in 0..samples {
        let t = k as f64 * DT_S;
        trace.time_s.push(t);
        trace.desired_speed_mps.push(desired_mps(t));
        trace.speed_mps.push(driven_mps(t));
        trace.accelerator_pct.push(accelerator_pct(t));
        trace.brake_pct.push(brake_pct(t));
        trace.gear.push(12.0);
    }
    trace
}

pub(super) fn compute(trace: &Trace) -> Metrics {
    Metrics::compute(trace, &MetricSettings::default()).unwrap()
}

#[test]
fn a_shortfall_at_full_accelerator_is_left_out_of_the_outside_figures() {
    // Accelerating from 5 to 25 m/s over 40-60 s; the truck surges behind it from 45 s to 55 s at full
    // accelerator (held from 43 s to 57 s, past the smoothing's reach), and follows exactly elsewhere.
    let desired = |t: f64| 5.0 + 20.0 * ((t - 40.0) / 20.0).clamp(0.0, 1.0);
    let shortfall = |t: f64| {
        if (45.0..55.0).contains(&t) {
            // Four surges of 1 m/s: the speed goes up and down, so the inertial work grows (a monotonic
            // speed's inertial work depends on its end points only).
            (2.0 * std::f64::consts::PI * (t - 45.0) / 2.5).sin().abs()
        } else {
            0.0
        }
    };
    let full = |t: f64| {
        if (43.0..57.0).contains(&t) {
            100.0
        } else {
            40.0
        }
    };
    let metrics = compute(&trace(
        100.0,
        desired,
        |t| desired(t) - shortfall(t),
        full,
        |_| 0.0,
    ));
    let outside = metrics
        .outside_full_accelerator
        .expect("the run has time at full accelerator");
    assert!(
        (outside.full_accelerator_s - 14.0).abs() < 0.11,
        "{outside:?}"
    );
    assert!(outside.rmsse_kmh < 1e-9, "{outside:?}");
    assert!(outside.iwr_pct.expect("inertial work outside").abs() < 1e-9);
    let whole_iwr = metrics.j2951.iwr_pct.expect("iwr");
    assert!(
        metrics.rmsse_kmh > 0.5 && whole_iwr.abs() > 0.1,
        "whole run: {} km/h, IWR {whole_iwr} %",
        metrics.rmsse_kmh
    );

    // The same shortfall where the accelerator is not at full counts.
    let metrics = compute(&trace(
        100.0,
        desired,
        |t| desired(t) - shortfall(t),
        |t| full(t + 10.0),
        |_| 0.0,
    ));
    let outside = metrics
        .outside_full_accelerator
        .expect("full accelerator 33-47 s");
    assert!(outside.rmsse_kmh > 0.3, "{outside:?}");
    assert!(outside.iwr_pct.expect("iwr").abs() > 0.1, "{outside:?}");

    // Never at full accelerator: no such figures.
    let metrics = compute(&trace(100.0, desired, desired, |_| 60.0, |_| 0.0));
    assert_eq!(metrics.outside_full_accelerator, None);
}

/// A varying target (speeds up and slows down) that never comes near standstill.
fn wavy_mps(t: f64) -> f64 {
    15.0 + 5.0 * (t * std::f64::consts::TAU / 60.0).sin()
        + 2.0 * (t * std::f64::consts::TAU / 13.0).sin()
}

fn kmh(speed_kmh: f64) -> f64 {
    speed_kmh / KMH_PER_MPS
}

fn zero(_: f64) -> f64 {
    0.0
}

#[test]
fn identical_traces_give_zero_errors_and_ratings() {
    let metrics = compute(&trace(300.0, wavy_mps, wavy_mps, |_| 30.0, zero));
    assert_eq!(metrics.rmsse_kmh, 0.0);
    assert_eq!(metrics.rmsse_trace_kmh, 0.0);
    assert_eq!(metrics.max_abs_error_kmh, 0.0);
    assert_eq!(metrics.band.events, 0);
    assert_eq!(metrics.band.total_s, 0.0);
    let j = &metrics.j2951;
    for rating in [j.er_pct, j.dr_pct, j.eer_pct, j.ascr_pct, j.iwr_pct] {
        assert_eq!(rating, Some(0.0));
    }
    assert!(j.target.inertial_work_j > 0.0 && j.target.absolute_speed_change_mps > 0.0);
}

#[test]
fn speed_scaled_by_1_01_gives_distance_rating_of_one_percent() {
    let metrics = compute(&trace(
        300.0,
        wavy_mps,
        |t| 1.01 * wavy_mps(t),
        |_| 30.0,
        zero,
    ));
    let dr = metrics.j2951.dr_pct.unwrap();
    assert!((dr - 1.0).abs() < 1e-6, "DR = {dr}");
}

#[test]
fn rmsse_of_a_constant_offset_is_the_offset() {
    let metrics = compute(&trace(100.0, |_| 20.0, |_| 20.0 + kmh(1.5), |_| 30.0, zero));
    assert!(
        (metrics.rmsse_kmh - 1.5).abs() < 1e-9,
        "{}",
        metrics.rmsse_kmh
    );
    assert!((metrics.rmsse_trace_kmh - 1.5).abs() < 1e-9);
    assert!((metrics.max_abs_error_kmh - 1.5).abs() < 1e-9);
}

#[test]
fn excursion_of_3_kmh_for_2_s_is_one_violation_of_2_s() {
    let desired = kmh(50.0);
    let driven = |t: f64| {
        if (10.0..12.0).contains(&(t + 1e-9)) {
            desired + kmh(3.0)
        } else {
            desired
        }
    };
    let band = compute(&trace(30.0, |_| desired, driven, |_| 30.0, zero)).band;
    assert_eq!(band.events, 1);
    assert!((band.longest_s - 2.0).abs() < 1e-9, "{}", band.longest_s);
    assert!((band.total_s - 2.0).abs() < 1e-9);
    assert!((band.above_s - 2.0).abs() < 1e-9);
    assert!((band.event_list[0].start_s - 10.0).abs() < 1e-9);
    assert_eq!(band.event_list[0].side, BandSide::Above);
    assert_eq!(band.events_over_wltp_limit, 1);
    assert_eq!(band.events_over_epa_limit, 1);
}

#[test]
fn excursion_of_1_5_s_breaks_the_wltp_limit_but_not_the_epa_one() {
    let desired = kmh(50.0);
    let driven = |t: f64| {
        if (10.0..11.5).contains(&(t + 1e-9)) {
            desired - kmh(3.0)
        } else {
            desired
        }
    };
    let band = compute(&trace(30.0, |_| desired, driven, |_| 30.0, zero)).band;
    assert_eq!(band.events, 1);
    assert_eq!(band.events_over_wltp_limit, 1);
    assert_eq!(band.events_over_epa_limit, 0);
}

#[test]
fn lagging_a_step_by_half_a_second_stays_inside_the_band() {
    let desired = |t: f64| {
        if t + 1e-9 >= 10.0 {
            kmh(60.0)
        } else {
            kmh(50.0)
        }
    };
    let driven = |t: f64| desired(t - 0.5);
    let band = compute(&trace(30.0, desired, driven, |_| 30.0, zero)).band;
    assert_eq!(band.events, 0);
}

#[test]
fn lagging_a_step_by_1_5_s_violates_the_band_for_0_5_s() {
    // The lower limit reaches 58 km/h one second after the step; the driven 50 km/h stays until 11.5 s.
    let desired = |t: f64| {
        if t + 1e-9 >= 10.0 {
            kmh(60.0)
        } else {
            kmh(50.0)
        }
    };
    let driven = |t: f64| desired(t - 1.5);
    let band = compute(&trace(30.0, desired, driven, |_| 30.0, zero)).band;
    assert_eq!(band.events, 1);
    assert!((band.below_s - 0.5).abs() < 1e-9, "{}", band.below_s);
}

#[test]
fn full_accelerator_below_the_band_is_excluded_and_reported_apart() {
    let desired = kmh(50.0);
    let slow = |t: f64| (10.0..13.0).contains(&(t + 1e-9));
    let driven = |t: f64| if slow(t) { desired - kmh(5.0) } else { desired };
    let accelerator = |t: f64| if slow(t) { 100.0 } else { 30.0 };
    let band = compute(&trace(30.0, |_| desired, driven, accelerator, zero)).band;
    assert_eq!(band.events, 0);
    assert_eq!(band.below_s, 0.0);
    assert!((band.full_accelerator_below_band_s - 3.0).abs() < 1e-9);
}

#[test]
fn both_pedals_pressed_for_half_a_second_is_measured() {
    let brake = |t: f64| {
        if (20.0..20.5).contains(&(t + 1e-9)) {
            10.0
        } else {
            0.0
        }
    };
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, |_| 20.0, brake)).pedals;
    assert!(
        (pedals.both_pressed_s - 0.5).abs() < 1e-9,
        "{}",
        pedals.both_pressed_s
    );
}

#[test]
fn foot_transfer_gap_of_0_4_s_is_measured() {
    let accelerator = |t: f64| if t + 1e-9 < 30.0 { 30.0 } else { 0.0 };
    let brake = |t: f64| if t + 1e-9 >= 30.4 { 20.0 } else { 0.0 };
    let pedals = compute(&trace(40.0, |_| 10.0, |_| 10.0, accelerator, brake)).pedals;
    assert_eq!(pedals.pedal_switches, 1);
    let gap = pedals.shortest_foot_transfer_s.unwrap();
    assert!((gap - 0.4).abs() < 1e-9, "{gap}");
}

#[test]
fn pressing_the_same_pedal_again_is_no_foot_transfer() {
    let accelerator = |t: f64| {
        if (10.0..11.0).contains(&t) || t > 20.0 {
            30.0
        } else {
            0.0
        }
    };
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, accelerator, zero)).pedals;
    assert_eq!(pedals.pedal_switches, 0);
    assert_eq!(pedals.shortest_foot_transfer_s, None);
}

#[test]
fn pedal_press_and_release_rates_are_measured_apart() {
    // 0 -> 50 % over 1 s from 10 s (50 %/s), 50 -> 0 % over 0.25 s from 20 s (200 %/s).
    let accelerator = |t: f64| {
        if t < 10.0 {
            0.0
        } else if t < 11.0 {
            50.0 * (t - 10.0)
        } else if t < 20.0 {
            50.0
        } else {
            (50.0 - 200.0 * (t - 20.0)).max(0.0)
        }
    };
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, accelerator, zero)).pedals;
    assert!((pedals.accelerator_max_press_rate_pct_per_s - 50.0).abs() < 1e-6);
    assert!((pedals.accelerator_max_release_rate_pct_per_s - 200.0).abs() < 1e-6);
    assert_eq!(pedals.brake_max_press_rate_pct_per_s, 0.0);
}

#[test]
fn pedal_wobble_within_the_dead_band_is_no_reversal() {
    let accelerator = |t: f64| 30.0 + 0.4 * (t * 5.0).sin();
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, accelerator, zero)).pedals;
    assert_eq!(pedals.accelerator_reversals, 0);
}

#[test]
fn pedal_oscillation_beyond_the_dead_band_counts_each_turn() {
    // 5 % amplitude, period 2 s, for 30 s from a rising start: turning points at 0.5, 1.5, ..., 29.5 s.
    let accelerator = |t: f64| 30.0 + 5.0 * (t * std::f64::consts::PI).sin();
    let pedals = compute(&trace(30.0, |_| 10.0, |_| 10.0, accelerator, zero)).pedals;
    assert_eq!(pedals.accelerator_reversals, 30);
    // 10 m/s for 30 s is 0.3 km.
    let per_km = pedals.pedal_reversals_per_km.unwrap();
    assert!((per_km - 100.0).abs() < 1e-6, "{per_km}");
}

/// A step of the desired speed from 0 to 10 m/s at 10 s (a 10 ms ramp, as the cycle builder makes it),
/// answered by `response(t - 10)`.
fn step_trace(response: impl Fn(f64) -> f64) -> Trace {
    let cycle = DriveCycle::from_steps(&[(0.0, 0.0), (10.0, 10.0), (60.0, 10.0)], DT_S).unwrap();
    trace(
        60.0,
        |t| cycle.speed_at(t),
        |t| if t <= 10.0 { 0.0 } else { response(t - 10.0) },
        |_| 30.0,
        zero,
    )
}

const TAU_S: f64 = 2.0;

fn first_order(t: f64) -> f64 {
    10.0 * (1.0 - (-t / TAU_S).exp())
}

#[test]
fn first_order_response_has_rise_time_tau_ln_9() {
    let steps = compute(&step_trace(first_order)).steps;
    assert_eq!(steps.len(), 1);
    let rise = steps[0].rise_time_s.unwrap();
    assert!((rise - TAU_S * 9f64.ln()).abs() < 1e-3, "{rise}");
    assert!((steps[0].start_s - 10.0).abs() < 1e-9);
    assert_eq!((steps[0].from_kmh, steps[0].to_kmh), (0.0, 36.0));
}

#[test]
fn first_order_response_settles_into_2_percent_after_tau_ln_50() {
    let step = &compute(&step_trace(first_order)).steps[0];
    let settling = step.settling_time_s.unwrap();
    assert!((settling - TAU_S * 50f64.ln()).abs() < 1e-3, "{settling}");
    assert_eq!(step.overshoot_kmh, 0.0);
    assert!(step.steady_state_error_kmh.abs() < 1e-6);
}

#[test]
fn underdamped_response_has_the_textbook_overshoot() {
    let zeta: f64 = 0.5;
    let omega = 1.0;
    let damped = omega * (1.0 - zeta * zeta).sqrt();
    let response = |t: f64| {
        10.0 * (1.0
            - (-zeta * omega * t).exp()
                * ((damped * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (damped * t).sin()))
    };
    let step = &compute(&step_trace(response)).steps[0];
    let expected_pct = 100.0 * (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (step.overshoot_pct - expected_pct).abs() < 1e-3,
        "{}",
        step.overshoot_pct
    );
    assert!((step.overshoot_kmh - expected_pct / 100.0 * 36.0).abs() < 1e-3);
}

#[test]
fn steady_state_error_is_the_mean_error_before_the_next_step() {
    let step = &compute(&step_trace(|t| first_order(t) - kmh(0.5))).steps[0];
    assert!(
        (step.steady_state_error_kmh + 0.5).abs() < 1e-6,
        "{}",
        step.steady_state_error_kmh
    );
}

#[test]
fn response_that_never_reaches_90_percent_has_no_rise_or_settling_time() {
    let step = &compute(&step_trace(|t| 0.8 * first_order(t))).steps[0];
    assert_eq!(step.rise_time_s, None);
    assert_eq!(step.settling_time_s, None);
}

#[test]
fn thesis_step_test_has_eight_steps() {
    let cycle = DriveCycle::thesis_step_test();
    let metrics = compute(&trace(
        cycle.duration_s(),
        |t| cycle.speed_at(t),
        |t| cycle.speed_at(t),
        |_| 30.0,
        zero,
    ));
    let levels: Vec<(f64, f64)> = metrics
        .steps
        .iter()
        .map(|s| (s.from_kmh, s.to_kmh))
        .collect();
    assert_eq!(
        levels,
        [
            (0.0, 18.0),
            (18.0, 36.0),
            (36.0, 54.0),
            (54.0, 72.0),
            (72.0, 90.0),
            (90.0, 54.0),
            (54.0, 18.0),
            (18.0, 0.0)
        ]
    );
}

#[test]
fn smooth_ramps_of_a_road_cycle_are_not_steps() {
    let metrics = compute(&trace(200.0, wavy_mps, wavy_mps, |_| 30.0, zero));
    assert!(metrics.steps.is_empty());
}

#[test]
fn lagging_smoothing_driver_gives_negative_ascr_and_iwr() {
    // A driver that follows a 2 s-delayed, half-amplitude copy of the oscillating part of the trace.
    let driven = |t: f64| 15.0 + 0.5 * (wavy_mps(t - 2.0) - 15.0);
    let j = compute(&trace(300.0, wavy_mps, driven, |_| 30.0, zero)).j2951;
    assert!(
        j.ascr_pct.unwrap() < 0.0 && j.iwr_pct.unwrap() < 0.0,
        "{j:?}"
    );
}

#[test]
fn distance_column_is_used_when_present() {
    let mut trace = trace(10.0, |_| 10.0, |_| 10.0, |_| 30.0, zero);
    trace.distance_m = Some(trace.time_s.iter().map(|t| 1000.0 + 20.0 * t).collect());
    assert!((compute(&trace).distance_km - 0.2).abs() < 1e-9);
}

#[test]
fn gear_changes_are_counted() {
    let mut trace = trace(10.0, |_| 10.0, |_| 10.0, |_| 30.0, zero);
    trace.gear[300..].fill(11.0);
    trace.gear[600..].fill(12.0);
    assert_eq!(compute(&trace).gear_changes, 2);
}

#[test]
fn trace_with_a_short_column_is_refused() {
    let mut trace = trace(10.0, |_| 10.0, |_| 10.0, |_| 30.0, zero);
    trace.brake_pct.pop();
    let error = Metrics::compute(&trace, &MetricSettings::default()).unwrap_err();
    assert!(
        matches!(
            error,
            MetricsError::LengthMismatch {
                column: "brake_pct",
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn trace_with_nan_speed_is_refused() {
    let mut trace = trace(10.0, |_| 10.0, |_| 10.0, |_| 30.0, zero);
    trace.speed_mps[5] = f64::NAN;
    let error = Metrics::compute(&trace, &MetricSettings::default()).unwrap_err();
    assert!(
        matches!(
            error,
            MetricsError::NonFinite {
                column: "speed_mps",
                index: 5,
                ..
            }
        ),
        "{error}"
    );
}

#[test]
fn settings_refuse_a_negative_tolerance() {
    let settings = MetricSettings {
        band_tolerance_kmh: -1.0,
        ..MetricSettings::default()
    };
    assert!(matches!(
        settings.validate(),
        Err(MetricsError::InvalidSetting {
            parameter: "band_tolerance_kmh",
            ..
        })
    ));
}

#[test]
fn wall_time_gives_the_real_time_factor() {
    let mut metrics = compute(&trace(100.0, |_| 10.0, |_| 10.0, |_| 30.0, zero));
    metrics.set_wall_time(0.5);
    assert_eq!(metrics.real_time_factor, Some(200.0));
    metrics.set_wall_time(0.0);
    assert_eq!(metrics.real_time_factor, None);
}

#[test]
fn metrics_serialise_to_json() {
    let metrics = compute(&trace(100.0, wavy_mps, wavy_mps, |_| 30.0, zero));
    let json = serde_json::to_value(&metrics).unwrap();
    assert_eq!(json["band"]["events"], 0);
    assert_eq!(json["j2951"]["dr_pct"], 0.0);
    assert!(json["wall_time_s"].is_null());
}
