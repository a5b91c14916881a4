//! How human the pedal work looks: both pedals pressed, foot transfers, press and release rates, reversals,
//! pumping, and brake applications at steady cruise.

use serde::Serialize;

use super::{MetricSettings, Trace, KMH_PER_MPS, TIME_EPS_S};

/// How human the pedal work looks.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PedalMetrics {
    /// Time with both pedals above `pedal_pressed_pct` \[s\]; a human never does this.
    pub both_pressed_s: f64,
    /// Number of foot transfers: one pedal pressed after the other was the last one pressed.
    pub pedal_switches: usize,
    /// Foot transfers per km driven; `None` without distance.
    pub pedal_switches_per_km: Option<f64>,
    /// Shortest foot transfer \[s\]: from the first sample the previous pedal is released (at or below
    /// `pedal_pressed_pct`) to the first sample the other pedal is pressed; 0 when the other pedal is pressed
    /// before the first is released; `None` without transfers.
    pub shortest_foot_transfer_s: Option<f64>,
    /// Largest accelerator press rate between consecutive samples \[%/s\] (0 if never pressed further).
    pub accelerator_max_press_rate_pct_per_s: f64,
    /// Largest accelerator release rate between consecutive samples, as a positive number \[%/s\].
    pub accelerator_max_release_rate_pct_per_s: f64,
    /// Largest brake press rate between consecutive samples \[%/s\].
    pub brake_max_press_rate_pct_per_s: f64,
    /// Largest brake release rate between consecutive samples, as a positive number \[%/s\].
    pub brake_max_release_rate_pct_per_s: f64,
    /// Direction changes of the accelerator beyond the dead band: a reversal counts once the pedal has moved
    /// back more than `pedal_reversal_dead_band_pct` from its last extreme (the first movement beyond the dead
    /// band only sets the direction).
    pub accelerator_reversals: usize,
    /// The same for the brake pedal.
    pub brake_reversals: usize,
    /// Both pedals' reversals per km driven; `None` without distance.
    pub pedal_reversals_per_km: Option<f64>,
    /// Accelerator pumping: the most reversals larger than `pumping_reversal_min_pct` in any `pumping_window_s`.
    pub accelerator_pumping: PedalPumping,
    /// Brake pumping, counted the same way.
    pub brake_pumping: PedalPumping,
    /// Brake applications while the desired speed is steady on a flat road.
    pub steady_cruise: SteadyCruiseBraking,
}

/// Pedal pumping: the most reversals of one pedal within any window of `pumping_window_s`.
///
/// Turning points are found as the reversals are (a zig-zag filter: a turning point is an extreme from which the
/// pedal then moves back by more than the threshold), with `pumping_reversal_min_pct` as the threshold, so every
/// counted reversal has legs of more than that on both sides: the movement between two successive turning points
/// exceeds it. This is how the steering-wheel reversal rate counts reversals larger than a gap (the driver-workload
/// metric of the field; there the angle is low-pass filtered first against sensor noise, which a commanded pedal
/// position does not have). A reversal sits at its turning point's sample time; a window is half open, `[t, t +
/// pumping_window_s)`, so two turning points exactly a window apart fall in different windows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PedalPumping {
    /// The most reversals within one window (0 without any).
    pub max_reversals: usize,
    /// Start of the first window holding that many: the time of its first turning point \[s\]; `None` without
    /// reversals.
    pub window_start_s: Option<f64>,
}

/// Brake applications at steady cruise on a flat road.
///
/// A stretch is steady while the desired speed is at least `cruise_min_speed_kmh` with a slope (between
/// successive samples) below `steady_slope_max_mps2` and the road is flat (|grade| <= `flat_grade_max`; a trace
/// without grade counts as flat). Steady cruise is such a stretch less its first `steady_hold_s` (the run-in after
/// a change) and its last `steady_ahead_s` (where the driver can see the next change coming; its first action on
/// that is measured apart): from `steady_hold_s` after the stretch's first sample up to, not including,
/// `steady_ahead_s` before its end (the next sample's time). So the last `steady_ahead_s` of a trace never count,
/// as what follows is unknown. A brake application is a press from
/// released (brake at or below `pedal_pressed_pct`) that goes above `brake_application_pct` before the next
/// release; it counts here when the pedal leaves its released position at a steady-cruise sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyCruiseBraking {
    /// Time at steady cruise on a flat road \[s\].
    pub duration_s: f64,
    /// Distance driven there \[km\] (the distance column's increments when recorded, else speed × sample time).
    pub distance_km: f64,
    /// Brake applications begun there.
    pub brake_applications: usize,
    /// Those per km of steady cruise; `None` without steady cruise (not the same as 0 applications).
    pub brake_applications_per_km: Option<f64>,
    /// Whether the trace had the road grade (without it the road was taken as flat).
    pub grade_recorded: bool,
}
/// Which pedal.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Pedal {
    Accelerator,
    Brake,
}

/// Largest press and release rates \[%/s\] between consecutive samples.
fn pedal_rates(time_s: &[f64], position_pct: &[f64]) -> (f64, f64) {
    time_s
        .windows(2)
        .zip(position_pct.windows(2))
        .fold((0.0, 0.0), |(press, release), (t, p)| {
            let rate = (p[1] - p[0]) / (t[1] - t[0]);
            (f64::max(press, rate), f64::max(release, -rate))
        })
}

/// The sample indices of the turning points of direction changes beyond `dead_band_pct` (see
/// [`PedalMetrics::accelerator_reversals`]): the extremes the pedal then moved back from by more than it.
fn turning_points(position_pct: &[f64], dead_band_pct: f64) -> Vec<usize> {
    let mut turns = Vec::new();
    let Some(&first) = position_pct.first() else {
        return turns;
    };
    // +1 pressing, -1 releasing, 0 not yet moved beyond the dead band; `extreme` is the turning candidate.
    let mut direction = 0.0;
    let mut extreme = first;
    let mut extreme_index = 0;
    for (index, &position) in position_pct.iter().enumerate().skip(1) {
        let moved = position - extreme;
        if direction == 0.0 {
            if moved.abs() > dead_band_pct {
                direction = moved.signum();
                extreme = position;
                extreme_index = index;
            }
        } else if moved * direction > 0.0 {
            extreme = position;
            extreme_index = index;
        } else if -moved * direction > dead_band_pct {
            turns.push(extreme_index);
            direction = -direction;
            extreme = position;
            extreme_index = index;
        }
    }
    turns
}

/// The most turning points (indices into `time_s`, in time order) within a half-open window of `window_s`.
fn pumping(time_s: &[f64], turns: &[usize], window_s: f64) -> PedalPumping {
    let mut best = PedalPumping {
        max_reversals: 0,
        window_start_s: None,
    };
    // Two pointers: `end` is the first turning point at or past `window_s` after the one at `start`.
    let mut end = 0;
    for start in 0..turns.len() {
        let start_s = time_s[turns[start]];
        while end < turns.len() && time_s[turns[end]] - start_s < window_s - TIME_EPS_S {
            end += 1;
        }
        if end - start > best.max_reversals {
            best = PedalPumping {
                max_reversals: end - start,
                window_start_s: Some(start_s),
            };
        }
    }
    best
}

/// Which samples are at steady cruise on a flat road (see [`SteadyCruiseBraking`]).
fn steady_cruise_samples(trace: &Trace, settings: &MetricSettings) -> Vec<bool> {
    let time_s = &trace.time_s;
    let desired = &trace.desired_speed_mps;
    let min_speed_mps = settings.cruise_min_speed_kmh / KMH_PER_MPS;
    let flat = |i: usize| {
        trace
            .grade
            .as_ref()
            .is_none_or(|grade| grade[i].abs() <= settings.flat_grade_max)
    };
    let n = trace.len();
    let sample_ok = |i: usize| desired[i] >= min_speed_mps && flat(i);
    let slope_ok = |i: usize| {
        ((desired[i] - desired[i - 1]) / (time_s[i] - time_s[i - 1])).abs()
            < settings.steady_slope_max_mps2
    };
    let mut steady = vec![false; n];
    // Maximal stretches first..=last of steady, flat samples.
    let mut first = 0;
    while first < n {
        if !sample_ok(first) {
            first += 1;
            continue;
        }
        let mut last = first;
        while last + 1 < n && sample_ok(last + 1) && slope_ok(last + 1) {
            last += 1;
        }
        // Under the zero-order hold the stretch lasts until the next sample.
        let (start_s, end_s) = (time_s[first], time_s[last] + trace.hold_s(last));
        for (i, flag) in steady.iter_mut().enumerate().take(last + 1).skip(first) {
            *flag = time_s[i] - start_s >= settings.steady_hold_s - TIME_EPS_S
                && end_s - time_s[i] > settings.steady_ahead_s + TIME_EPS_S;
        }
        first = last + 1;
    }
    steady
}

/// Brake applications at steady cruise on a flat road (see [`SteadyCruiseBraking`]).
fn steady_cruise_braking(trace: &Trace, settings: &MetricSettings) -> SteadyCruiseBraking {
    let steady = steady_cruise_samples(trace, settings);
    let n = trace.len();
    let mut duration_s = 0.0;
    let mut distance_m = 0.0;
    for i in (0..n).filter(|&i| steady[i]) {
        duration_s += trace.hold_s(i);
        distance_m += match (&trace.distance_m, i + 1 < n) {
            (Some(distance), true) => distance[i + 1] - distance[i],
            _ => trace.speed_mps[i] * trace.hold_s(i),
        };
    }
    let brake = &trace.brake_pct;
    let released = |i: usize| brake[i] <= settings.pedal_pressed_pct;
    // The press under way: whether it began at steady cruise, and whether it has been counted yet. A press at
    // the first sample began before the trace and is not counted.
    let mut press: Option<(bool, bool)> = (!released(0)).then_some((false, true));
    let mut brake_applications = 0;
    for i in 1..n {
        if released(i) {
            press = None;
            continue;
        }
        let (at_cruise, counted) = press.get_or_insert((steady[i], false));
        if !*counted && brake[i] > settings.brake_application_pct {
            *counted = true;
            if *at_cruise {
                brake_applications += 1;
            }
        }
    }
    let distance_km = distance_m / 1000.0;
    SteadyCruiseBraking {
        duration_s,
        distance_km,
        brake_applications,
        brake_applications_per_km: (distance_km > 1e-6)
            .then(|| brake_applications as f64 / distance_km),
        grade_recorded: trace.grade.is_some(),
    }
}

/// The pedal figures of `trace`; `per_km` turns a count into a count per km driven.
pub(super) fn pedal_metrics(
    trace: &Trace,
    settings: &MetricSettings,
    per_km: impl Fn(usize) -> Option<f64>,
) -> PedalMetrics {
    let threshold = settings.pedal_pressed_pct;
    let mut both_pressed_s = 0.0;
    let mut pedal_switches = 0;
    let mut shortest_foot_transfer_s: Option<f64> = None;
    // The pedal pressed most recently, and when each pedal was last released.
    let mut last_pressed: Option<Pedal> = None;
    let mut released_at_s = [f64::NAN; 2];
    let mut was_pressed = [false; 2];
    for i in 0..trace.len() {
        let t_s = trace.time_s[i];
        let pressed = [
            trace.accelerator_pct[i] > threshold,
            trace.brake_pct[i] > threshold,
        ];
        if pressed[0] && pressed[1] {
            both_pressed_s += trace.hold_s(i);
        }
        for (index, pedal) in [Pedal::Accelerator, Pedal::Brake].into_iter().enumerate() {
            let other = 1 - index;
            if was_pressed[index] && !pressed[index] {
                released_at_s[index] = t_s;
            }
            if pressed[index] && !was_pressed[index] {
                // A rising edge at the first sample only tells which pedal the run starts on.
                if i > 0 && last_pressed.is_some_and(|last| last != pedal) {
                    pedal_switches += 1;
                    let gap_s = if pressed[other] {
                        0.0
                    } else {
                        t_s - released_at_s[other]
                    };
                    shortest_foot_transfer_s = Some(
                        shortest_foot_transfer_s.map_or(gap_s, |shortest| shortest.min(gap_s)),
                    );
                }
                last_pressed = Some(pedal);
            }
        }
        was_pressed = pressed;
    }

    let (accelerator_press, accelerator_release) =
        pedal_rates(&trace.time_s, &trace.accelerator_pct);
    let (brake_press, brake_release) = pedal_rates(&trace.time_s, &trace.brake_pct);
    let dead_band = settings.pedal_reversal_dead_band_pct;
    let accelerator_reversals = turning_points(&trace.accelerator_pct, dead_band).len();
    let brake_reversals = turning_points(&trace.brake_pct, dead_band).len();
    let pumping_of = |position_pct: &[f64]| {
        let turns = turning_points(position_pct, settings.pumping_reversal_min_pct);
        pumping(&trace.time_s, &turns, settings.pumping_window_s)
    };
    PedalMetrics {
        both_pressed_s,
        pedal_switches,
        pedal_switches_per_km: per_km(pedal_switches),
        shortest_foot_transfer_s,
        accelerator_max_press_rate_pct_per_s: accelerator_press,
        accelerator_max_release_rate_pct_per_s: accelerator_release,
        brake_max_press_rate_pct_per_s: brake_press,
        brake_max_release_rate_pct_per_s: brake_release,
        accelerator_reversals,
        brake_reversals,
        pedal_reversals_per_km: per_km(accelerator_reversals + brake_reversals),
        accelerator_pumping: pumping_of(&trace.accelerator_pct),
        brake_pumping: pumping_of(&trace.brake_pct),
        steady_cruise: steady_cruise_braking(trace, settings),
    }
}
