//! Drive-quality metrics of one run, computed from its recorded [`Trace`], as defined in
//! `docs/references.md` (drive-quality metrics): speed error, the type-approval speed-trace tolerance band, the
//! SAE J2951 drive-quality ratings, the step-response figures of the thesis's step test, and how human the pedal
//! work looks.
//!
//! Conventions used throughout:
//! - the speed error is `driven - desired` (positive = faster than the trace);
//! - speeds in the results are in km/h, as the standards state their limits, and times in s;
//! - a recorded sample holds until the next one (zero-order hold, as the master applies it): a sample's duration is
//!   the time to the next sample, and the last sample has none. Durations of events and of pedal states are sums
//!   of these, so they are exact to the sample spacing;
//! - crossing times (rise and settling time) are interpolated linearly between samples.

mod band;
mod j2951;
mod pedals;
mod steps;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_calm_pedals;

use serde::Serialize;

pub use band::{speed_band, BandEvent, BandSide, BandViolations, SpeedBand};
pub use j2951::{
    AccelerationPeaks, Accelerations, J2951Ratings, J2951Totals, OutsideFullAccelerator,
};
pub use pedals::{PedalMetrics, PedalPumping, SteadyCruiseBraking};
pub use steps::StepResponse;

use band::band_violations;
use j2951::{acceleration_peaks, j2951_ratings, j2951_speeds, outside_full_accelerator};
use pedals::pedal_metrics;
use steps::step_responses;

/// km/h per m/s.
const KMH_PER_MPS: f64 = 3.6;
/// Slack for comparing times that are sums of a float sample step \[s\] (10 ms steps accumulate ~1e-12 s).
const TIME_EPS_S: f64 = 1e-9;

/// The recorded signals of one run, one entry per communication step of the master (any strictly increasing
/// time grid is accepted). All vectors have the same length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    /// Simulation time \[s\].
    pub time_s: Vec<f64>,
    /// Desired (target, reference) speed the driver was given \[m/s\].
    pub desired_speed_mps: Vec<f64>,
    /// Driven speed of the vehicle \[m/s\].
    pub speed_mps: Vec<f64>,
    /// Accelerator pedal position \[%\], 0 = released, 100 = floored.
    pub accelerator_pct: Vec<f64>,
    /// Brake pedal position \[%\], 0 = released, 100 = full service brake.
    pub brake_pct: Vec<f64>,
    /// Engaged gear (0 = neutral), as recorded (a real variable in the result file).
    pub gear: Vec<f64>,
    /// Distance driven \[m\], when the vehicle reports it; otherwise the driven speed is integrated.
    pub distance_m: Option<Vec<f64>>,
    /// Road grade as a fraction (0.01 = 1 % uphill), when recorded; without it the road counts as flat (as for a
    /// vehicle whose `road_grade` input is not fed).
    pub grade: Option<Vec<f64>>,
}

impl Trace {
    /// An empty trace with room for `samples` samples in each vector (without distance and grade columns).
    pub fn with_capacity(samples: usize) -> Self {
        Self {
            time_s: Vec::with_capacity(samples),
            desired_speed_mps: Vec::with_capacity(samples),
            speed_mps: Vec::with_capacity(samples),
            accelerator_pct: Vec::with_capacity(samples),
            brake_pct: Vec::with_capacity(samples),
            gear: Vec::with_capacity(samples),
            distance_m: None,
            grade: None,
        }
    }

    /// Number of samples (the length of `time_s`).
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the trace has no samples.
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// Checks that the trace can be evaluated: at least 2 samples, all vectors as long as `time_s`, every value
    /// finite, time strictly increasing.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let n = self.time_s.len();
        if n < 2 {
            return Err(MetricsError::TooShort { samples: n });
        }
        let mut columns: Vec<(&'static str, &[f64])> = vec![
            ("time_s", &self.time_s),
            ("desired_speed_mps", &self.desired_speed_mps),
            ("speed_mps", &self.speed_mps),
            ("accelerator_pct", &self.accelerator_pct),
            ("brake_pct", &self.brake_pct),
            ("gear", &self.gear),
        ];
        if let Some(distance_m) = &self.distance_m {
            columns.push(("distance_m", distance_m));
        }
        if let Some(grade) = &self.grade {
            columns.push(("grade", grade));
        }
        for (column, values) in columns {
            if values.len() != n {
                return Err(MetricsError::LengthMismatch {
                    column,
                    len: values.len(),
                    expected: n,
                });
            }
            if let Some(index) = values.iter().position(|value| !value.is_finite()) {
                return Err(MetricsError::NonFinite {
                    column,
                    index,
                    value: values[index],
                });
            }
        }
        if let Some(index) = (1..n).find(|&i| self.time_s[i] <= self.time_s[i - 1]) {
            return Err(MetricsError::TimeNotIncreasing {
                index,
                time_s: self.time_s[index],
                previous_s: self.time_s[index - 1],
            });
        }
        Ok(())
    }

    /// Duration of sample `i` under the zero-order hold: the time to the next sample (0 for the last).
    fn hold_s(&self, i: usize) -> f64 {
        match self.time_s.get(i + 1) {
            Some(next) => next - self.time_s[i],
            None => 0.0,
        }
    }
}

/// A trace that cannot be evaluated, or settings out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// Fewer than 2 samples: no time span.
    #[error("trace has {samples} sample(s), at least 2 are needed")]
    TooShort {
        /// Number of samples.
        samples: usize,
    },
    /// A column is not as long as `time_s`.
    #[error("trace column `{column}` has {len} samples, `time_s` has {expected}")]
    LengthMismatch {
        /// The column's field name.
        column: &'static str,
        /// Its length.
        len: usize,
        /// The length of `time_s`.
        expected: usize,
    },
    /// A value is NaN or infinite.
    #[error("trace column `{column}`, sample {index}: {value} is not finite")]
    NonFinite {
        /// The column's field name.
        column: &'static str,
        /// 0-based sample index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// Time does not increase strictly.
    #[error("trace time at sample {index} is {time_s} s, not after {previous_s} s")]
    TimeNotIncreasing {
        /// 0-based sample index.
        index: usize,
        /// Its time \[s\].
        time_s: f64,
        /// The previous sample's time \[s\].
        previous_s: f64,
    },
    /// A setting is not finite or lies outside its range.
    #[error("metric settings: parameter `{parameter}`: {message}")]
    InvalidSetting {
        /// The field name in [`MetricSettings`].
        parameter: &'static str,
        /// What is wrong and which values are allowed.
        message: String,
    },
}

/// How the metrics are computed: tolerance band, vehicle figures for the J2951 road load, step detection and
/// human-likeness thresholds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricSettings {
    /// Speed tolerance of the band \[km/h\]; default 2.0 (WLTP, UN GTR 15; EPA allows 2 mph = 3.2 km/h).
    pub band_tolerance_kmh: f64,
    /// Half width of the band's time window \[s\]; default 1.0 (WLTP and EPA: ±1 s).
    pub band_half_window_s: f64,
    /// Accelerator position counted as full power \[%\]; default 99.5 (issue 4; below the band at full pedal is
    /// tolerated).
    pub full_accelerator_pct: f64,
    /// Longest tolerated excursion for WLTP \[s\]; an event longer than this breaks it; default 1.0 (UN GTR 15).
    pub wltp_max_event_s: f64,
    /// EPA tolerates only excursions shorter than this \[s\]; default 2.0 (40 CFR 600.109-08).
    pub epa_max_event_s: f64,
    /// Test mass for the J2951 road load and inertia \[kg\]; default 40 000 (truck table: 40 t gross combination).
    pub vehicle_mass_kg: f64,
    /// Air-drag area Cd·A \[m²\]; default 5.3 (truck table: VECTO generic).
    pub drag_area_m2: f64,
    /// Rolling-resistance coefficient \[1\]; default 0.0055 (truck table: typical).
    pub rolling_resistance: f64,
    /// Air density \[kg/m³\]; default 1.225 (ISO 2533 sea level, as the vehicle model's default).
    pub air_density_kg_m3: f64,
    /// Smallest change of the desired speed counted as a step \[km/h\]; default 1.0 (model choice: well above
    /// interpolation noise, far below the thesis's 18 km/h steps).
    pub step_min_kmh: f64,
    /// Shortest constant stretch of desired speed around a step \[s\]; default 5.0 (model choice: the step test
    /// holds each level ~40 s; a road cycle rarely holds a speed this long between jumps).
    pub step_min_plateau_s: f64,
    /// Longest change between two plateaus still counted as a step \[s\]; default 2.0 (model choice: a ramp of a
    /// 1 Hz cycle lasts at least 1 s; slower changes are ramps, not steps).
    pub step_max_transition_s: f64,
    /// Largest wobble of the desired speed inside a plateau \[km/h\]; default 0.036 (0.01 m/s, model choice).
    pub step_plateau_tolerance_kmh: f64,
    /// Settling band as a fraction of the step size \[1\]; default 0.02 (the common 2 % criterion).
    pub settling_band_fraction: f64,
    /// Narrowest settling band \[km/h\]; the band is the larger of this and the fraction; default 0.3 (issue 4
    /// brief; about the resolution of a speedometer reading, keeps small steps from demanding the impossible).
    pub settling_band_min_kmh: f64,
    /// Span before the next step over which the steady-state error is averaged \[s\]; default 5.0 (issue 4 brief).
    pub steady_state_window_s: f64,
    /// A pedal counts as pressed above this position \[%\]; default 0.0 (issue 4: "both pedals > 0").
    pub pedal_pressed_pct: f64,
    /// Dead band of a pedal reversal \[%\]: a change of direction counts only after the pedal has moved back this
    /// far from its last extreme; default 1.0 (issue 4 brief).
    pub pedal_reversal_dead_band_pct: f64,
    /// Pedal pumping: a reversal counts when the pedal moves more than this between two successive turning points
    /// \[%\]; default 2.0 (issue 12: "reversals larger than 2 % of travel").
    pub pumping_reversal_min_pct: f64,
    /// Pedal pumping: the length of the window in which reversals are counted \[s\]; default 10.0 (issue 12).
    pub pumping_window_s: f64,
    /// Steady cruise: the desired speed's slope between two samples stays below this \[m/s²\]; default 0.05
    /// (issue 12).
    pub steady_slope_max_mps2: f64,
    /// Steady cruise: how long the desired speed must have been steady (and the road flat) before a sample counts
    /// \[s\]; default 20.0 (issue 12). The first this-many seconds of every stretch are its run-in.
    pub steady_hold_s: f64,
    /// Steady cruise: how long the desired speed must stay steady (and the road flat) after a sample for it to
    /// count \[s\]; default 5.0 (the driver's preview reach, 10 points × 0.5 s: a brake ahead of a slow-down it
    /// can see is anticipation, measured as the first action on the step, not braking at cruise).
    pub steady_ahead_s: f64,
    /// Steady cruise: the road counts as flat while |grade| is at most this (a fraction); default 0.005 (model
    /// choice: a 40 t truck at 85 km/h coasts against about 4 kN of road load, 1 % of its weight, plus its engine
    /// braking, so on half of that it never needs the service brake).
    pub flat_grade_max: f64,
    /// Steady cruise: the desired speed is at least this \[km/h\]; default 5.0 (model choice: a steady 0 is a stop,
    /// held on the brake, and below walking pace a truck is creeping into or out of one).
    pub cruise_min_speed_kmh: f64,
    /// A brake application is a press from released (at or below `pedal_pressed_pct`) that goes above this
    /// \[%\] before the pedal is released again; default 1.0 (model choice: 0.05 m/s² with the 5 m/s² of a full
    /// service brake, the steady-slope limit; lighter touches are invisible on a plot and leave the speed alone).
    pub brake_application_pct: f64,
    /// First action on a step: the pedal effort (accelerator minus brake) must leave the band it kept before the
    /// step by more than this \[%\]; default 2.0 (the pumping reversal size: the smallest deliberate pedal move).
    pub action_threshold_pct: f64,
    /// First action on a step: the band is the effort's range over this span of the old plateau \[s\]; default
    /// 2.0 (model choice: a few of the corrections a driver makes while holding a speed).
    pub action_baseline_s: f64,
    /// First action on a step: the search for it starts this long before the step (after the band's span, and
    /// no earlier than the old plateau's start plus that span) \[s\]; default 10.0 (model choice: twice the
    /// driver's 5 s preview, so any action on what it previews lies inside).
    pub action_search_s: f64,
    /// First action on a step: a return of the effort into its band shorter than this does not end the action
    /// \[s\]; default 1.0 (model choice: a pedal pumped through its rest and pressed again within a second, about
    /// a reaction time plus a foot movement, is one action, not a second decision).
    pub action_gap_s: f64,
}

impl Default for MetricSettings {
    fn default() -> Self {
        Self {
            band_tolerance_kmh: 2.0,
            band_half_window_s: 1.0,
            full_accelerator_pct: 99.5,
            wltp_max_event_s: 1.0,
            epa_max_event_s: 2.0,
            vehicle_mass_kg: 40_000.0,
            drag_area_m2: 5.3,
            rolling_resistance: 0.0055,
            air_density_kg_m3: 1.225,
            step_min_kmh: 1.0,
            step_min_plateau_s: 5.0,
            step_max_transition_s: 2.0,
            step_plateau_tolerance_kmh: 0.036,
            settling_band_fraction: 0.02,
            settling_band_min_kmh: 0.3,
            steady_state_window_s: 5.0,
            pedal_pressed_pct: 0.0,
            pedal_reversal_dead_band_pct: 1.0,
            pumping_reversal_min_pct: 2.0,
            pumping_window_s: 10.0,
            steady_slope_max_mps2: 0.05,
            steady_hold_s: 20.0,
            steady_ahead_s: 5.0,
            flat_grade_max: 0.005,
            cruise_min_speed_kmh: 5.0,
            brake_application_pct: 1.0,
            action_threshold_pct: 2.0,
            action_baseline_s: 2.0,
            action_search_s: 10.0,
            action_gap_s: 1.0,
        }
    }
}

impl MetricSettings {
    /// Refuses a setting that is not finite or lies outside its range, naming it.
    pub fn validate(&self) -> Result<(), MetricsError> {
        let check = |parameter: &'static str, value: f64, min: f64, max: f64| {
            if value.is_finite() && (min..=max).contains(&value) {
                Ok(())
            } else {
                Err(MetricsError::InvalidSetting {
                    parameter,
                    message: format!("{value} is outside the allowed range {min}..={max}"),
                })
            }
        };
        // Lower bounds just above zero where a zero would divide or make the criterion empty.
        let tiny = 1e-9;
        check("band_tolerance_kmh", self.band_tolerance_kmh, 0.0, 50.0)?;
        check("band_half_window_s", self.band_half_window_s, 0.0, 60.0)?;
        check(
            "full_accelerator_pct",
            self.full_accelerator_pct,
            0.0,
            100.0,
        )?;
        check("wltp_max_event_s", self.wltp_max_event_s, 0.0, 3600.0)?;
        check("epa_max_event_s", self.epa_max_event_s, 0.0, 3600.0)?;
        check("vehicle_mass_kg", self.vehicle_mass_kg, 1.0, 200_000.0)?;
        check("drag_area_m2", self.drag_area_m2, 0.0, 50.0)?;
        check("rolling_resistance", self.rolling_resistance, 0.0, 0.1)?;
        check("air_density_kg_m3", self.air_density_kg_m3, 0.0, 2.0)?;
        check("step_min_kmh", self.step_min_kmh, tiny, 500.0)?;
        check("step_min_plateau_s", self.step_min_plateau_s, 0.0, 3600.0)?;
        check(
            "step_max_transition_s",
            self.step_max_transition_s,
            0.0,
            3600.0,
        )?;
        check(
            "step_plateau_tolerance_kmh",
            self.step_plateau_tolerance_kmh,
            0.0,
            self.step_min_kmh,
        )?;
        check(
            "settling_band_fraction",
            self.settling_band_fraction,
            0.0,
            1.0,
        )?;
        check(
            "settling_band_min_kmh",
            self.settling_band_min_kmh,
            0.0,
            50.0,
        )?;
        check(
            "steady_state_window_s",
            self.steady_state_window_s,
            tiny,
            3600.0,
        )?;
        check("pedal_pressed_pct", self.pedal_pressed_pct, 0.0, 100.0)?;
        check(
            "pedal_reversal_dead_band_pct",
            self.pedal_reversal_dead_band_pct,
            0.0,
            100.0,
        )?;
        check(
            "pumping_reversal_min_pct",
            self.pumping_reversal_min_pct,
            0.0,
            100.0,
        )?;
        check("pumping_window_s", self.pumping_window_s, tiny, 3600.0)?;
        check(
            "steady_slope_max_mps2",
            self.steady_slope_max_mps2,
            tiny,
            10.0,
        )?;
        check("steady_hold_s", self.steady_hold_s, 0.0, 3600.0)?;
        check("steady_ahead_s", self.steady_ahead_s, 0.0, 3600.0)?;
        check("flat_grade_max", self.flat_grade_max, 0.0, 1.0)?;
        check(
            "cruise_min_speed_kmh",
            self.cruise_min_speed_kmh,
            0.0,
            500.0,
        )?;
        check(
            "brake_application_pct",
            self.brake_application_pct,
            self.pedal_pressed_pct,
            100.0,
        )?;
        check(
            "action_threshold_pct",
            self.action_threshold_pct,
            0.0,
            100.0,
        )?;
        check("action_baseline_s", self.action_baseline_s, 0.0, 3600.0)?;
        check("action_search_s", self.action_search_s, 0.0, 3600.0)?;
        check("action_gap_s", self.action_gap_s, 0.0, 3600.0)?;
        if self.settling_band_fraction == 0.0 && self.settling_band_min_kmh == 0.0 {
            return Err(MetricsError::InvalidSetting {
                parameter: "settling_band_min_kmh",
                message: "0 together with settling_band_fraction 0 leaves an empty settling band"
                    .to_owned(),
            });
        }
        Ok(())
    }
}

/// All metrics of one run, serialisable as its JSON report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// Simulated time covered by the trace \[s\].
    pub duration_s: f64,
    /// Distance driven \[km\]: the trace's distance column (last minus first) if present, else the driven speed
    /// integrated by trapezoids.
    pub distance_km: f64,
    /// Number of trace samples.
    pub samples: usize,
    /// RMS speed error on the J2951 10 Hz smoothed traces, the figure the RMSSE acceptance bands refer to
    /// (below 1.3 km/h, WLTP) \[km/h\].
    pub rmsse_kmh: f64,
    /// RMS speed error on the recorded samples, time-weighted (trapezoids) \[km/h\].
    pub rmsse_trace_kmh: f64,
    /// Largest |driven - desired| on the recorded samples \[km/h\].
    pub max_abs_error_kmh: f64,
    /// When the largest error occurred (first occurrence) \[s\].
    pub max_abs_error_at_s: f64,
    /// Speed-trace tolerance band results.
    pub band: BandViolations,
    /// SAE J2951 drive-quality ratings.
    pub j2951: J2951Ratings,
    /// RMSSE and IWR outside the time at full accelerator; `None` when the accelerator never reaches it.
    pub outside_full_accelerator: Option<OutsideFullAccelerator>,
    /// Largest acceleration and deceleration of the target and of the driven speed, on the J2951 traces.
    pub accelerations: Accelerations,
    /// Step-response figures, one per detected step of the desired speed (empty for a road cycle).
    pub steps: Vec<StepResponse>,
    /// Human-likeness of the pedal work.
    pub pedals: PedalMetrics,
    /// Number of gear changes (samples whose gear differs from the previous sample's).
    pub gear_changes: usize,
    /// Wall-clock time of the run \[s\]; filled by the master ([`Metrics::set_wall_time`]).
    pub wall_time_s: Option<f64>,
    /// Simulated time over wall time: how many times faster than real time the run was; filled by the master.
    pub real_time_factor: Option<f64>,
}

impl Metrics {
    /// Computes every metric of `trace`; the wall time is left empty.
    pub fn compute(trace: &Trace, settings: &MetricSettings) -> Result<Self, MetricsError> {
        settings.validate()?;
        trace.validate()?;
        let n = trace.len();
        let duration_s = trace.time_s[n - 1] - trace.time_s[0];
        let distance_m = match &trace.distance_m {
            Some(distance_m) => distance_m[n - 1] - distance_m[0],
            None => trapezoid_integral(&trace.time_s, |i| trace.speed_mps[i]),
        };
        let distance_km = distance_m / 1000.0;

        let error_mps = |i: usize| trace.speed_mps[i] - trace.desired_speed_mps[i];
        let mean_square_mps2 =
            trapezoid_integral(&trace.time_s, |i| error_mps(i).powi(2)) / duration_s;
        let (max_index, max_abs_error_mps) =
            (0..n)
                .map(|i| (i, error_mps(i).abs()))
                .fold((0, 0.0), |best, candidate| {
                    if candidate.1 > best.1 {
                        candidate
                    } else {
                        best
                    }
                });

        // The J2951 10 Hz processed traces, for the ratings and the figures outside full accelerator.
        let target_mps = j2951_speeds(&trace.time_s, &trace.desired_speed_mps);
        let driven_mps = j2951_speeds(&trace.time_s, &trace.speed_mps);
        let (j2951, rmsse_mps) = j2951_ratings(&target_mps, &driven_mps, settings);
        let per_km = |count: usize| (distance_km > 1e-6).then(|| count as f64 / distance_km);

        Ok(Metrics {
            duration_s,
            distance_km,
            samples: n,
            rmsse_kmh: rmsse_mps * KMH_PER_MPS,
            rmsse_trace_kmh: mean_square_mps2.sqrt() * KMH_PER_MPS,
            max_abs_error_kmh: max_abs_error_mps * KMH_PER_MPS,
            max_abs_error_at_s: trace.time_s[max_index],
            band: band_violations(trace, settings),
            j2951,
            outside_full_accelerator: outside_full_accelerator(
                trace,
                &target_mps,
                &driven_mps,
                settings,
            ),
            accelerations: Accelerations {
                target: acceleration_peaks(trace.time_s[0], &target_mps),
                driven: acceleration_peaks(trace.time_s[0], &driven_mps),
            },
            steps: step_responses(trace, settings),
            pedals: pedal_metrics(trace, settings, per_km),
            gear_changes: trace
                .gear
                .windows(2)
                .filter(|pair| pair[1] != pair[0])
                .count(),
            wall_time_s: None,
            real_time_factor: None,
        })
    }

    /// Records the run's wall-clock time and the real-time factor `duration_s / wall_time_s` derived from it
    /// (left empty for a wall time that is not finite and positive).
    pub fn set_wall_time(&mut self, wall_time_s: f64) {
        self.wall_time_s = Some(wall_time_s);
        self.real_time_factor =
            (wall_time_s.is_finite() && wall_time_s > 0.0).then(|| self.duration_s / wall_time_s);
    }
}

/// ∫ f dt over the trace by trapezoids, `f` given per sample index.
fn trapezoid_integral(time_s: &[f64], f: impl Fn(usize) -> f64) -> f64 {
    (1..time_s.len())
        .map(|i| 0.5 * (f(i) + f(i - 1)) * (time_s[i] - time_s[i - 1]))
        .sum()
}
