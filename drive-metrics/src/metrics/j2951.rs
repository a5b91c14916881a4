//! SAE J2951 drive-quality ratings on the 10 Hz processed traces, and the RMSSE and IWR outside the time at full
//! accelerator.

use serde::Serialize;

use super::{MetricSettings, Trace, KMH_PER_MPS};

/// Standard gravity \[m/s²\], for the rolling-resistance road-load term.
const GRAVITY_MPS2: f64 = 9.806_65;
/// SAE J2951 sample period \[s\]: both speed traces are resampled to 10 Hz.
const J2951_PERIOD_S: f64 = 0.1;
/// SAE J2951 smoothing: a centred moving average over this many points ...
const J2951_SMOOTHING_POINTS: usize = 5;
/// ... applied this many times.
const J2951_SMOOTHING_PASSES: usize = 2;
/// SAE J2951: smoothed speeds at or below this \[m/s\] are set to 0.
const J2951_STANDSTILL_MPS: f64 = 0.03;
/// SAE J2951 effective mass over test mass (rotating inertia).
const J2951_EFFECTIVE_MASS_FACTOR: f64 = 1.015;

/// J2951 totals of one speed trace (target or driven), on the 10 Hz smoothed trace.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct J2951Totals {
    /// D: distance \[m\].
    pub distance_m: f64,
    /// CE: cycle energy, sum of positive road-load plus inertia force times distance \[J\].
    pub cycle_energy_j: f64,
    /// IW: inertial work, sum of positive inertia force times distance \[J\].
    pub inertial_work_j: f64,
    /// ASC: absolute speed change, sum of |a| × 0.1 s \[m/s\].
    pub absolute_speed_change_mps: f64,
}

/// SAE J2951 drive-quality ratings of the driven against the target trace, in %.
///
/// Computed exactly as `docs/references.md` states: both traces are resampled to 10 Hz (linear
/// interpolation, from the first sample time on), smoothed twice with a centred 5-point moving average (near the
/// ends the window shrinks symmetrically to 3 and 1 points, so it stays centred), speeds <= 0.03 m/s set to 0;
/// `a_i = (V_{i+1} - V_{i-1}) / 0.2` (0 at the first and last point, which have no neighbour), `d_i = 0.1 V_i`;
/// road load `F0 + F2 V²` with `F0 = m g c_rr`, `F1 = 0`, `F2 = ½ ρ CdA` from the settings (no grade: J2951 is a
/// dynamometer procedure); `M_e = 1.015 m`. A rating is `None` when its target total is 0 while the driven one is
/// not (undefined), and 0 when both are 0.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct J2951Ratings {
    /// ER: cycle energy rating, ΔCE / CE_target \[%\].
    pub er_pct: Option<f64>,
    /// DR: distance rating, ΔD / D_target \[%\].
    pub dr_pct: Option<f64>,
    /// EER: energy economy rating, (1 - (1 + DR/100) / (1 + ER/100)) × 100 \[%\].
    pub eer_pct: Option<f64>,
    /// ASCR: absolute speed change rating, ΔASC / ASC_target \[%\].
    pub ascr_pct: Option<f64>,
    /// IWR: inertial work rating, ΔIW / IW_target \[%\].
    pub iwr_pct: Option<f64>,
    /// Totals of the target trace.
    pub target: J2951Totals,
    /// Totals of the driven trace.
    pub driven: J2951Totals,
}
/// The RMSSE and the IWR of a run that spends time at full accelerator, on the 10 Hz points where it does not
/// (the acceptance of a truck that cannot follow the trace at full power is judged outside that time).
///
/// A 10 Hz point is at full accelerator when the accelerator, resampled like the speeds (linearly, not smoothed),
/// is at or above `full_accelerator_pct`. The IWR sums the inertial work of both traces over the other points
/// only (each point's work from the smoothed traces as in [`J2951Ratings`]); inertial work depends on the path,
/// so the figure says how the driver drives where it has power left, not what the whole cycle's rating is.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutsideFullAccelerator {
    /// Time at full accelerator (10 Hz points × 0.1 s) \[s\].
    pub full_accelerator_s: f64,
    /// RMS speed error on the other points \[km/h\].
    pub rmsse_kmh: f64,
    /// IWR on the other points \[%\]; `None` when the target has no inertial work there.
    pub iwr_pct: Option<f64>,
}
/// The largest acceleration and deceleration of one speed trace, on its J2951 processed 10 Hz points:
/// `a_i = (V_{i+1} - V_{i-1}) / 0.2` as in the ratings (so gear-shift jolts shorter than the smoothing's ±0.4 s
/// are spread, as a driver feels them, and a step of the target reads as what it asks of the vehicle).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct AccelerationPeaks {
    /// Largest acceleration \[m/s²\] (0 if the speed never rises).
    pub max_acceleration_mps2: f64,
    /// When it occurs (first time) \[s\]; `None` if the speed never rises.
    pub max_acceleration_at_s: Option<f64>,
    /// Largest deceleration, as a positive number \[m/s²\] (0 if the speed never falls).
    pub max_deceleration_mps2: f64,
    /// When it occurs (first time) \[s\]; `None` if the speed never falls.
    pub max_deceleration_at_s: Option<f64>,
}

/// What the target asks and what the vehicle did: the acceleration peaks of both J2951 processed traces.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Accelerations {
    /// Of the desired speed (what the cycle commands).
    pub target: AccelerationPeaks,
    /// Of the driven speed (what the driver achieved).
    pub driven: AccelerationPeaks,
}

/// The acceleration peaks of a processed 10 Hz trace whose first point is at `start_s`.
pub(super) fn acceleration_peaks(start_s: f64, speed_mps: &[f64]) -> AccelerationPeaks {
    let mut peaks = AccelerationPeaks::default();
    for i in 1..speed_mps.len().saturating_sub(1) {
        let acceleration_mps2 = (speed_mps[i + 1] - speed_mps[i - 1]) / (2.0 * J2951_PERIOD_S);
        let t_s = start_s + i as f64 * J2951_PERIOD_S;
        if acceleration_mps2 > peaks.max_acceleration_mps2 {
            peaks.max_acceleration_mps2 = acceleration_mps2;
            peaks.max_acceleration_at_s = Some(t_s);
        }
        if -acceleration_mps2 > peaks.max_deceleration_mps2 {
            peaks.max_deceleration_mps2 = -acceleration_mps2;
            peaks.max_deceleration_at_s = Some(t_s);
        }
    }
    peaks
}

/// The J2951 ratings and the RMSSE on the processed 10 Hz traces \[m/s\].
pub(super) fn j2951_ratings(
    target_mps: &[f64],
    driven_mps: &[f64],
    settings: &MetricSettings,
) -> (J2951Ratings, f64) {
    let everywhere = |_: usize| true;
    let mean_square = mean_square_error(target_mps, driven_mps, everywhere);
    let target = j2951_totals(target_mps, settings, everywhere);
    let driven = j2951_totals(driven_mps, settings, everywhere);
    let er_pct = rating_pct(driven.cycle_energy_j, target.cycle_energy_j);
    let dr_pct = rating_pct(driven.distance_m, target.distance_m);
    let eer_pct = match (er_pct, dr_pct) {
        (Some(er), Some(dr)) if 1.0 + er / 100.0 != 0.0 => {
            Some((1.0 - (1.0 + dr / 100.0) / (1.0 + er / 100.0)) * 100.0)
        }
        _ => None,
    };
    let ratings = J2951Ratings {
        er_pct,
        dr_pct,
        eer_pct,
        ascr_pct: rating_pct(
            driven.absolute_speed_change_mps,
            target.absolute_speed_change_mps,
        ),
        iwr_pct: rating_pct(driven.inertial_work_j, target.inertial_work_j),
        target,
        driven,
    };
    (ratings, mean_square.sqrt())
}

/// (driven - target) / target in %, 0 when both are 0, `None` when only the target is.
fn rating_pct(driven: f64, target: f64) -> Option<f64> {
    if target != 0.0 {
        Some((driven - target) / target * 100.0)
    } else if driven == 0.0 {
        Some(0.0)
    } else {
        None
    }
}

/// J2951 steps 1: resampled to 10 Hz, smoothed twice, standstill zeroed.
pub(super) fn j2951_speeds(time_s: &[f64], speed_mps: &[f64]) -> Vec<f64> {
    let mut resampled = resampled_10hz(time_s, speed_mps);
    let points = resampled.len();
    let mut scratch = vec![0.0; points];
    for _ in 0..J2951_SMOOTHING_PASSES {
        centred_moving_average(&resampled, &mut scratch, J2951_SMOOTHING_POINTS / 2);
        std::mem::swap(&mut resampled, &mut scratch);
    }
    for speed in &mut resampled {
        if *speed <= J2951_STANDSTILL_MPS {
            *speed = 0.0;
        }
    }
    resampled
}

/// `values` linearly interpolated at 10 Hz from the first sample time on.
fn resampled_10hz(time_s: &[f64], values: &[f64]) -> Vec<f64> {
    let start_s = time_s[0];
    let span_s = time_s[time_s.len() - 1] - start_s;
    // The slack keeps a trace ending on a 0.1 s multiple from losing its last point to rounding.
    let points = (span_s / J2951_PERIOD_S + 1e-6).floor() as usize + 1;
    let mut resampled = Vec::with_capacity(points);
    let mut segment = 0;
    for k in 0..points {
        let t_s = (start_s + k as f64 * J2951_PERIOD_S).min(time_s[time_s.len() - 1]);
        while segment + 2 < time_s.len() && time_s[segment + 1] <= t_s {
            segment += 1;
        }
        let (t0, t1) = (time_s[segment], time_s[segment + 1]);
        let (v0, v1) = (values[segment], values[segment + 1]);
        let fraction = ((t_s - t0) / (t1 - t0)).clamp(0.0, 1.0);
        resampled.push(v0 + (v1 - v0) * fraction);
    }
    resampled
}

/// The RMSSE and IWR outside the 10 Hz points at full accelerator; `None` when the run never reaches it.
pub(super) fn outside_full_accelerator(
    trace: &Trace,
    target_mps: &[f64],
    driven_mps: &[f64],
    settings: &MetricSettings,
) -> Option<OutsideFullAccelerator> {
    let at_full: Vec<bool> = resampled_10hz(&trace.time_s, &trace.accelerator_pct)
        .iter()
        .map(|pct| *pct >= settings.full_accelerator_pct)
        .collect();
    let full_points = at_full.iter().filter(|full| **full).count();
    if full_points == 0 {
        return None;
    }
    let outside = |i: usize| !at_full[i];
    let target = j2951_totals(target_mps, settings, outside);
    let driven = j2951_totals(driven_mps, settings, outside);
    Some(OutsideFullAccelerator {
        full_accelerator_s: full_points as f64 * J2951_PERIOD_S,
        rmsse_kmh: mean_square_error(target_mps, driven_mps, outside).sqrt() * KMH_PER_MPS,
        iwr_pct: rating_pct(driven.inertial_work_j, target.inertial_work_j),
    })
}

/// Mean of (driven - target)² over the 10 Hz points `include` keeps (0 when it keeps none) \[m²/s²\].
fn mean_square_error(
    target_mps: &[f64],
    driven_mps: &[f64],
    include: impl Fn(usize) -> bool,
) -> f64 {
    let (sum, count) = target_mps
        .iter()
        .zip(driven_mps)
        .enumerate()
        .filter(|(i, _)| include(*i))
        .fold((0.0, 0usize), |(sum, count), (_, (target, driven))| {
            (sum + (driven - target).powi(2), count + 1)
        });
    sum / count.max(1) as f64
}

/// `output[i]` = mean of `input[i - r ..= i + r]`, with `r` shrunk near the ends so the window stays centred.
fn centred_moving_average(input: &[f64], output: &mut [f64], half_width: usize) {
    let n = input.len();
    for (i, out) in output.iter_mut().enumerate().take(n) {
        let r = half_width.min(i).min(n - 1 - i);
        let window = &input[i - r..=i + r];
        *out = window.iter().sum::<f64>() / window.len() as f64;
    }
}

/// J2951 steps 2 to 4 on a processed 10 Hz trace, summed over the points `include` keeps (each point's
/// acceleration still from its neighbours).
fn j2951_totals(
    speed_mps: &[f64],
    settings: &MetricSettings,
    include: impl Fn(usize) -> bool,
) -> J2951Totals {
    let f0_n = settings.vehicle_mass_kg * GRAVITY_MPS2 * settings.rolling_resistance;
    let f2_n_per_mps2 = 0.5 * settings.air_density_kg_m3 * settings.drag_area_m2;
    let effective_mass_kg = J2951_EFFECTIVE_MASS_FACTOR * settings.vehicle_mass_kg;
    let n = speed_mps.len();
    let mut totals = J2951Totals::default();
    for (i, &speed) in speed_mps.iter().enumerate().filter(|(i, _)| include(*i)) {
        let acceleration_mps2 = if i > 0 && i + 1 < n {
            (speed_mps[i + 1] - speed_mps[i - 1]) / (2.0 * J2951_PERIOD_S)
        } else {
            0.0
        };
        let distance_m = speed * J2951_PERIOD_S;
        let road_load_n = f0_n + f2_n_per_mps2 * speed * speed;
        let inertia_n = effective_mass_kg * acceleration_mps2;
        totals.distance_m += distance_m;
        totals.cycle_energy_j += (road_load_n + inertia_n).max(0.0) * distance_m;
        if inertia_n >= 0.0 {
            totals.inertial_work_j += inertia_n * distance_m;
        }
        totals.absolute_speed_change_mps += acceleration_mps2.abs() * J2951_PERIOD_S;
    }
    totals
}
