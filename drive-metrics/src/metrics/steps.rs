//! Step-response figures (rise time, overshoot, settling time, steady-state error) of each step of the desired
//! speed, as the thesis's step test measures them.

use serde::Serialize;

use super::{MetricSettings, Trace, KMH_PER_MPS, TIME_EPS_S};

/// The response to one step of the desired speed.
///
/// A step is found where the desired speed moves from one plateau (constant within `step_plateau_tolerance_kmh`
/// for at least `step_min_plateau_s`) to the next within `step_max_transition_s`, by at least `step_min_kmh`. Its
/// window runs from the last sample of the old plateau (the step time) to the last sample of the new one.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepResponse {
    /// Step time: the last sample at the old level \[s\].
    pub start_s: f64,
    /// Old desired speed \[km/h\].
    pub from_kmh: f64,
    /// New desired speed \[km/h\].
    pub to_kmh: f64,
    /// Time from the driven speed crossing 10 % of the step to crossing 90 % \[s\]; `None` if 90 % is not reached
    /// before the next step. If the driven speed is already past 10 % at the step time, 10 % counts as crossed then.
    pub rise_time_s: Option<f64>,
    /// Largest excursion beyond the new level, in the step's direction \[km/h\]; 0 if none.
    pub overshoot_kmh: f64,
    /// The same as a percentage of the step size \[%\].
    pub overshoot_pct: f64,
    /// Time from the step time until the driven speed enters, for good, the band of ± max(`settling_band_fraction`
    /// × step, `settling_band_min_kmh`) around the new level \[s\]; `None` if it is outside at the window's end.
    pub settling_time_s: Option<f64>,
    /// Mean speed error (driven - desired) over the last `steady_state_window_s` of the window \[km/h\].
    pub steady_state_error_kmh: f64,
    /// When the driver first acts on the step, relative to the step time \[s\] (negative: before the step, on
    /// the preview); `None` when no action is attributable to it.
    ///
    /// The action is read on the pedal effort, accelerator minus brake \[%\]. Its band is the effort's range
    /// over `action_baseline_s` of the old plateau, ending where the search starts: `action_search_s` before the
    /// step, or later on a plateau shorter than both. The response is under way at the first sample after that
    /// at which the driven speed has covered 10 % of the step (as for the rise time) beyond where it was at the
    /// search's start (which matters when it has not reached the old level yet), else at the window's end.
    /// The first action is the start of the excursion of the effort beyond the band, by more than
    /// `action_threshold_pct` on the step's side (up for a step up), that lasts until the response is under way,
    /// returns into the band shorter than `action_gap_s` not ending it: the pedal movement that leads into the
    /// response, whichever pedal makes it.
    pub first_action_s: Option<f64>,
}
/// A stretch of samples `first..=last` at a constant desired speed.
struct Plateau {
    first: usize,
    last: usize,
    level_mps: f64,
}

/// Finds the steps of the desired speed between plateaus and measures the response to each.
pub(super) fn step_responses(trace: &Trace, settings: &MetricSettings) -> Vec<StepResponse> {
    let time_s = &trace.time_s;
    let desired = &trace.desired_speed_mps;
    let tolerance_mps = settings.step_plateau_tolerance_kmh / KMH_PER_MPS;
    let n = trace.len();

    let mut plateaus = Vec::new();
    let mut first = 0;
    while first < n {
        let mut last = first;
        while last + 1 < n && (desired[last + 1] - desired[first]).abs() <= tolerance_mps {
            last += 1;
        }
        if time_s[last] - time_s[first] >= settings.step_min_plateau_s - TIME_EPS_S {
            plateaus.push(Plateau {
                first,
                last,
                level_mps: desired[first],
            });
        }
        first = last + 1;
    }

    plateaus
        .windows(2)
        .filter(|pair| {
            let (old, new) = (&pair[0], &pair[1]);
            time_s[new.first] - time_s[old.last] <= settings.step_max_transition_s + TIME_EPS_S
                && (new.level_mps - old.level_mps).abs() >= settings.step_min_kmh / KMH_PER_MPS
        })
        .map(|pair| step_response(trace, settings, &pair[0], &pair[1]))
        .collect()
}

/// The response to the step from plateau `old` to plateau `new`.
fn step_response(
    trace: &Trace,
    settings: &MetricSettings,
    old: &Plateau,
    new: &Plateau,
) -> StepResponse {
    let time_s = &trace.time_s;
    let speed = &trace.speed_mps;
    let (start, end) = (old.last, new.last);
    let step_mps = new.level_mps - old.level_mps;
    let direction = step_mps.signum();
    let size_mps = step_mps.abs();
    // Progress of the driven speed through the step: 0 at the old level, 1 at the new one.
    let progress = |i: usize| direction * (speed[i] - old.level_mps) / size_mps;

    let crossing = |from: usize, threshold: f64| -> Option<(usize, f64)> {
        if progress(from) >= threshold {
            return Some((from, time_s[from]));
        }
        (from + 1..=end)
            .find(|&i| progress(i) >= threshold)
            .map(|i| {
                let (p0, p1) = (progress(i - 1), progress(i));
                let t = time_s[i - 1] + (time_s[i] - time_s[i - 1]) * (threshold - p0) / (p1 - p0);
                (i, t)
            })
    };
    let rise_time_s =
        crossing(start, 0.1).and_then(|(i10, t10)| crossing(i10, 0.9).map(|(_, t90)| t90 - t10));

    let overshoot_mps = (start..=end)
        .map(|i| direction * (speed[i] - new.level_mps))
        .fold(0.0, f64::max);

    let band_mps = (settings.settling_band_fraction * size_mps)
        .max(settings.settling_band_min_kmh / KMH_PER_MPS);
    let excess = |i: usize| (speed[i] - new.level_mps).abs() - band_mps;
    let settling_time_s = match (start..=end).rev().find(|&i| excess(i) > 0.0) {
        None => Some(0.0),
        Some(i) if i == end => None,
        Some(i) => {
            // Enters the band between samples i (outside) and i + 1 (inside).
            let (e0, e1) = (excess(i), excess(i + 1));
            let t = time_s[i] + (time_s[i + 1] - time_s[i]) * e0 / (e0 - e1);
            Some(t - time_s[start])
        }
    };

    let window_start_s = time_s[end] - settings.steady_state_window_s - TIME_EPS_S;
    let (sum, count) = (start..=end)
        .filter(|&i| time_s[i] >= window_start_s)
        .fold((0.0, 0usize), |(sum, count), i| {
            (sum + speed[i] - trace.desired_speed_mps[i], count + 1)
        });

    StepResponse {
        start_s: time_s[start],
        from_kmh: old.level_mps * KMH_PER_MPS,
        to_kmh: new.level_mps * KMH_PER_MPS,
        rise_time_s,
        overshoot_kmh: overshoot_mps * KMH_PER_MPS,
        overshoot_pct: overshoot_mps / size_mps * 100.0,
        settling_time_s,
        steady_state_error_kmh: sum / count.max(1) as f64 * KMH_PER_MPS,
        first_action_s: first_action_s(trace, settings, old, end, direction, &progress),
    }
}

/// The first action on the step from plateau `old` (see [`StepResponse::first_action_s`]); `end` is the last
/// sample of the step's window, `direction` the step's sign (+1 up) and `progress` the driven speed's progress
/// through the step (0 at the old level, 1 at the new one).
fn first_action_s(
    trace: &Trace,
    settings: &MetricSettings,
    old: &Plateau,
    end: usize,
    direction: f64,
    progress: &dyn Fn(usize) -> f64,
) -> Option<f64> {
    let time_s = &trace.time_s;
    let effort = |i: usize| trace.accelerator_pct[i] - trace.brake_pct[i];
    let step_s = time_s[old.last];
    let plateau_start_s = time_s[old.first];
    let search_from_s = (step_s - settings.action_search_s)
        .max(plateau_start_s + settings.action_baseline_s)
        .min(step_s);
    let baseline_from_s = (search_from_s - settings.action_baseline_s).max(plateau_start_s);
    // Samples old.first..search_start are before the search; the band is taken over those in the baseline span.
    let search_start = old.first
        + time_s[old.first..=old.last].partition_point(|&t| t <= search_from_s + TIME_EPS_S);
    let (low, high) = (old.first..search_start)
        .filter(|&i| time_s[i] >= baseline_from_s - TIME_EPS_S)
        .map(effort)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(low, high), e| {
            (low.min(e), high.max(e))
        });
    if low > high || search_start > end {
        return None;
    }
    let beyond = |i: usize| {
        if direction > 0.0 {
            effort(i) > high + settings.action_threshold_pct
        } else {
            effort(i) < low - settings.action_threshold_pct
        }
    };
    let under_way = progress(search_start).max(0.0) + 0.1;
    let response = (search_start..=end)
        .find(|&i| progress(i) >= under_way)
        .unwrap_or(end);
    if !beyond(response) {
        return None;
    }
    // Back from the response to the start of its excursion, across short returns into the band.
    let mut first = response;
    for i in (search_start..response).rev() {
        if beyond(i) {
            first = i;
        } else if time_s[first] - time_s[i] >= settings.action_gap_s - TIME_EPS_S {
            break;
        }
    }
    Some(time_s[first] - step_s)
}
