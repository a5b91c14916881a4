//! The driveline as the outputs show it: which gears the vehicle uses, the ratio of each, when it shifts, how
//! long a shift interrupts the traction. What the model file's gear logic (thesis Algorithms 1 and 2) and the
//! MPC's forecast of the shifts need, estimated from the estimation experiments.
//!
//! - **Gear and engine speed connected**: each gear's ratio is the engine speed over the vehicle speed while
//!   that gear is engaged, taken as the shortest half of the samples (a slipping clutch or torque converter
//!   only adds a tail above it); the shift speeds are the engine speeds in the old gear where shifts begin.
//! - **Gear without engine speed**: the gearbox is taken to shift at an engine speed that depends on the load
//!   only, so within one experiment at one accelerator level the vehicle speeds at which it leaves gear `n`
//!   are inversely proportional to the ratios (`ln K_n + ln v = c_group`, solved by least squares over every
//!   group of shifts). The engine speed is then virtual: scaled so that the median upshift happens at
//!   [`VIRTUAL_UPSHIFT_RPM`]. If the shifts do not link the gears, the vehicle is treated as one gear.
//! - **No gear**: one gear; its ratio is the engine speed over the speed if the engine speed is connected, else
//!   a virtual 1 (the gas then pulls alike at every speed, the road load and the full-load map in
//!   `pi_ff.json` carry the rest).
//!
//! The model file's tyre radius is [`NOMINAL_TYRE_RADIUS_M`] and its final drive 1: from the outputs only the
//! product of the ratios over the radius can be known, and that is all the model and the feed-forward use.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use vehicle_ident::identified::Driveline;

use crate::experiments::Experiment;
use crate::interface::Interface;
use crate::stats::{median, quantile, shorth};
use crate::CalibrationError;

/// The tyre radius the model file and the feed-forward figures are written for \[m\]: not identifiable from the
/// outputs (only ratio / radius is), so a nominal value; the ratios are the total ratios for a wheel this size.
pub const NOMINAL_TYRE_RADIUS_M: f64 = 0.5;
/// The virtual engine speed of the median upshift when the gear but no engine speed is connected \[rpm\].
pub const VIRTUAL_UPSHIFT_RPM: f64 = 2000.0;
/// rpm per rad/s.
const RPM_PER_RAD_PER_S: f64 = 30.0 / std::f64::consts::PI;
/// A gear must be engaged this long on both sides of a sample for its ratio to be read there \[s\].
const STABLE_S: f64 = 0.5;

/// Where the gears come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum GearSource {
    /// The gear output.
    GearOutput,
    /// No gear output, or one that does not tell the ratios: one gear.
    OneGear,
}

/// Where the ratios come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RatioSource {
    /// Engine speed over vehicle speed.
    EngineSpeed,
    /// The vehicle speeds at which the gearbox shifts (no engine speed).
    ShiftSpeeds,
    /// Nothing tells it: a virtual ratio.
    Virtual,
}

/// The driveline estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DrivelineEstimate {
    /// The model file's driveline.
    pub driveline: Driveline,
    /// Gearbox input speed per vehicle speed for each gear, 1st first \[rpm per m/s\].
    pub rpm_per_mps: Vec<f64>,
    /// Per gear: whether the data showed it (else interpolated or extrapolated).
    pub observed: Vec<bool>,
    /// Where the gears come from.
    pub gear_source: GearSource,
    /// Where the ratios come from.
    pub ratio_source: RatioSource,
    /// Upshifts and downshifts seen.
    pub shifts: (usize, usize),
    /// Engine speed in the old gear where each upshift began \[rpm\].
    pub upshift_rpm: Vec<f64>,
    /// Engine speed in the old gear where each downshift began \[rpm\].
    pub downshift_rpm: Vec<f64>,
    /// What was done, in sentences, for the report and `interface.json`.
    pub notes: Vec<String>,
}

impl DrivelineEstimate {
    /// Number of gears of the model.
    pub fn gear_count(&self) -> usize {
        self.driveline.gear_ratios.len()
    }

    /// The gear the model uses for an output value `gear_output` (1 for one gear).
    pub fn model_gear(&self, gear_output: i32) -> u8 {
        match self.gear_source {
            GearSource::OneGear => 1,
            GearSource::GearOutput => {
                u8::try_from(gear_output.clamp(1, self.gear_count() as i32)).unwrap_or(1)
            }
        }
    }
}

/// The engaged gear at every sample of an experiment (the gear output where it is positive, the last
/// positive value while it shows 0 or less) and whether the driveline transmits (the output is positive).
pub fn engaged_gears(gear: &[i32]) -> (Vec<i32>, Vec<bool>) {
    let mut last = gear.iter().copied().find(|&g| g > 0).unwrap_or(1);
    let mut engaged = Vec::with_capacity(gear.len());
    let mut traction = Vec::with_capacity(gear.len());
    for &g in gear {
        if g > 0 {
            last = g;
        }
        engaged.push(last);
        traction.push(g > 0);
    }
    (engaged, traction)
}

/// One shift seen in the data.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shift {
    /// Index of the experiment.
    experiment: usize,
    /// Old and new gear.
    from: i32,
    to: i32,
    /// Vehicle speed at the last sample in the old gear \[m/s\].
    speed_mps: f64,
    /// Accelerator at that sample \[%\].
    gas_pct: f64,
    /// Samples without traction (the output at 0 or less).
    interruption_samples: usize,
    /// First and last sample of the shift.
    start: usize,
    end: usize,
}

fn shifts_of(index: usize, experiment: &Experiment) -> Vec<Shift> {
    let Some(gear) = &experiment.record.gear else {
        return Vec::new();
    };
    let record = &experiment.record;
    let mut out = Vec::new();
    let mut current = gear.iter().copied().find(|&g| g > 0).unwrap_or(0);
    let mut left_at: Option<usize> = None;
    for (k, &g) in gear.iter().enumerate() {
        if g == current {
            left_at = None;
            continue;
        }
        if g <= 0 {
            left_at.get_or_insert(k);
            continue;
        }
        let start = left_at.unwrap_or(k);
        if current > 0 {
            let before = start.saturating_sub(1);
            out.push(Shift {
                experiment: index,
                from: current,
                to: g,
                speed_mps: record.speed_mps[before],
                gas_pct: record.gas_pct[before],
                interruption_samples: k - start,
                start,
                end: k,
            });
        }
        current = g;
        left_at = None;
    }
    out
}

/// Estimates the driveline from the estimation experiments.
pub fn estimate(
    experiments: &[&Experiment],
    interface: &Interface,
    sample_time_s: f64,
) -> Result<DrivelineEstimate, CalibrationError> {
    let stable = ((STABLE_S / sample_time_s).round() as usize).max(1);
    let top_speed = experiments
        .iter()
        .flat_map(|e| e.record.speed_mps.iter())
        .copied()
        .fold(0.0, f64::max);
    let min_speed = (0.05 * top_speed).max(1.0);
    let mut notes = Vec::new();

    let Some(gear_output) = &interface.gear else {
        return Ok(one_gear(
            experiments,
            interface,
            min_speed,
            sample_time_s,
            notes,
        ));
    };
    let shifts: Vec<Shift> = experiments
        .iter()
        .enumerate()
        .flat_map(|(i, e)| shifts_of(i, e))
        .collect();
    let top_gear = experiments
        .iter()
        .filter_map(|e| e.record.gear.as_ref())
        .flat_map(|g| g.iter())
        .copied()
        .max()
        .unwrap_or(1)
        .clamp(1, i32::from(u8::MAX));
    let gears = top_gear as usize;

    // Per gear, the gearbox input speed per vehicle speed [rpm per m/s] where it can be read.
    let mut per_gear: Vec<Option<f64>> = vec![None; gears];
    let ratio_source;
    if let Some(engine) = &interface.engine_speed {
        per_gear = ratios_from_engine_speed(experiments, gears, stable, min_speed);
        ratio_source = RatioSource::EngineSpeed;
        notes.push(format!(
            "gears from `{}`, each gear's ratio from `{}` over the speed (the shortest half of the samples in that \
             gear above {:.1} km/h)",
            gear_output.variable,
            engine.variable,
            min_speed * 3.6
        ));
    } else {
        match ratios_from_shift_speeds(&shifts, gears) {
            Some(ratios) => {
                per_gear = ratios;
                ratio_source = RatioSource::ShiftSpeeds;
                notes.push(format!(
                    "gears from `{}`; no engine speed: the ratios from the speeds at which the gearbox shifts \
                     (taken to shift at an engine speed set by the accelerator alone), the engine speed is \
                     virtual ({VIRTUAL_UPSHIFT_RPM} rpm at the median upshift)",
                    gear_output.variable
                ));
            }
            None => {
                notes.push(format!(
                    "gears from `{}` but no engine speed, and the shifts seen do not tell the ratios apart: \
                     treated as one gear",
                    gear_output.variable
                ));
                return Ok(one_gear(
                    experiments,
                    interface,
                    min_speed,
                    sample_time_s,
                    notes,
                ));
            }
        }
    }
    let observed: Vec<bool> = per_gear.iter().map(Option::is_some).collect();
    let Some(rpm_per_mps) = fill_gaps(&per_gear) else {
        return Err(CalibrationError::NotIdentifiable(format!(
            "no gear's ratio can be read: `{}` never stays in one gear above {:.1} km/h long enough",
            gear_output.variable,
            min_speed * 3.6
        )));
    };
    check_ratios(&rpm_per_mps, &gear_output.variable)?;
    if let Some(note) = missing_gears_note(&observed) {
        notes.push(note);
    }

    let lowest = pull_away_gear(experiments, top_gear);
    let ShiftSpeeds {
        rpm_per_mps,
        ups,
        downs,
        upshift_rpm,
        downshift_rpm,
    } = shift_speeds(&shifts, &rpm_per_mps, ratio_source);
    let idle_rpm = match &interface.engine_speed {
        Some(_) => idle_speed(experiments).unwrap_or(0.5 * downshift_rpm),
        None => 0.5 * downshift_rpm,
    }
    .clamp(1.0, 0.99 * downshift_rpm);
    let (clutch_time_s, shift_lockout_s) =
        shift_times(&shifts, sample_time_s, &gear_output.variable, &mut notes);
    let ratios: Vec<f64> = rpm_per_mps
        .iter()
        .map(|k| k * NOMINAL_TYRE_RADIUS_M / RPM_PER_RAD_PER_S)
        .collect();
    let lowest_u8 = u8::try_from(lowest).unwrap_or(1);
    let driveline = Driveline {
        identification_gear: lowest_u8,
        identification_gear_ratio: ratios[(lowest - 1) as usize],
        gear_ratios: ratios,
        final_drive: 1.0,
        tyre_radius_m: NOMINAL_TYRE_RADIUS_M,
        idle_speed_rpm: idle_rpm,
        lowest_gear: lowest_u8,
        upshift_engine_speed_rpm: upshift_rpm,
        downshift_engine_speed_rpm: downshift_rpm,
        clutch_time_s: clutch_time_s
            .clamp(sample_time_s, vehicle_ident::identified::MAX_CLUTCH_TIME_S),
        shift_lockout_s,
    };
    notes.push(format!(
        "{} gears, pulls away in {lowest}; {} upshifts (median at {upshift_rpm:.0} rpm) and {} downshifts (median \
         at {downshift_rpm:.0} rpm) seen",
        gears,
        ups.len(),
        downs.len()
    ));
    Ok(DrivelineEstimate {
        driveline,
        rpm_per_mps,
        observed,
        gear_source: GearSource::GearOutput,
        ratio_source,
        shifts: (ups.len(), downs.len()),
        upshift_rpm: ups,
        downshift_rpm: downs,
        notes,
    })
}

/// The gear the vehicle pulls away in: the lowest engaged while moving (1 to `top_gear`).
fn pull_away_gear(experiments: &[&Experiment], top_gear: i32) -> i32 {
    experiments
        .iter()
        .filter_map(|e| e.record.gear.as_ref().map(|g| (g, &e.record.speed_mps)))
        .flat_map(|(g, v)| g.iter().zip(v.iter()).filter(|(g, v)| **g > 0 && **v > 0.1))
        .map(|(g, _)| *g)
        .min()
        .unwrap_or(1)
        .clamp(1, top_gear)
}

/// The ratios scaled to the engine speed, and the shift speeds seen and chosen.
struct ShiftSpeeds {
    /// Per gear, the (possibly virtual) engine speed per vehicle speed \[rpm per m/s\].
    rpm_per_mps: Vec<f64>,
    /// The engine speeds of the upshifts seen \[rpm\].
    ups: Vec<f64>,
    /// The engine speeds of the downshifts seen \[rpm\].
    downs: Vec<f64>,
    /// The upshift speed of Algorithm 1 \[rpm\].
    upshift_rpm: f64,
    /// The downshift speed of Algorithm 1 \[rpm\].
    downshift_rpm: f64,
}

/// The shift speeds from the `shifts` seen at the ratios `rpm_per_mps` (relative ones, from shift speeds,
/// scaled first so that the median upshift is at [`VIRTUAL_UPSHIFT_RPM`]).
fn shift_speeds(shifts: &[Shift], rpm_per_mps: &[f64], ratio_source: RatioSource) -> ShiftSpeeds {
    let engine_rpm = |gear: i32, speed_mps: f64| speed_mps * rpm_per_mps[(gear - 1) as usize];
    let ups: Vec<f64> = shifts
        .iter()
        .filter(|s| s.to > s.from && s.from >= 1)
        .map(|s| engine_rpm(s.from, s.speed_mps))
        .collect();
    let downs: Vec<f64> = shifts
        .iter()
        .filter(|s| s.to < s.from && s.to >= 1 && s.speed_mps > 0.1)
        .map(|s| engine_rpm(s.from, s.speed_mps))
        .collect();
    let scale = match ratio_source {
        // The ratios from shift speeds are relative: scaled so that the median upshift is at the virtual speed.
        RatioSource::ShiftSpeeds => median(&ups).map_or(1.0, |m| VIRTUAL_UPSHIFT_RPM / m),
        _ => 1.0,
    };
    let rpm_per_mps: Vec<f64> = rpm_per_mps.iter().map(|k| k * scale).collect();
    let ups: Vec<f64> = ups.iter().map(|r| r * scale).collect();
    let downs: Vec<f64> = downs.iter().map(|r| r * scale).collect();
    // The largest ratio step: an upshift there lands lowest.
    let smallest_step = rpm_per_mps
        .windows(2)
        .map(|w| w[1] / w[0])
        .fold(1.0, f64::min);
    let upshift_rpm = median(&ups).unwrap_or(VIRTUAL_UPSHIFT_RPM);
    // An upshift must land above the downshift speed, or the selector of Algorithm 1 could not shift up.
    let landing = upshift_rpm * smallest_step;
    let downshift_rpm = median(&downs)
        .unwrap_or(0.6 * landing)
        .min(0.97 * landing)
        .max(1.0);
    ShiftSpeeds {
        rpm_per_mps,
        ups,
        downs,
        upshift_rpm,
        downshift_rpm,
    }
}

/// Per gear, the engine speed per vehicle speed \[rpm per m/s\] (the shorth of the samples held `stable`
/// samples either side in that gear above `min_speed`), where at least 5 samples read it.
fn ratios_from_engine_speed(
    experiments: &[&Experiment],
    gears: usize,
    stable: usize,
    min_speed: f64,
) -> Vec<Option<f64>> {
    let mut per_gear: Vec<Option<f64>> = vec![None; gears];
    let mut samples: Vec<Vec<f64>> = vec![Vec::new(); gears];
    for e in experiments {
        let (Some(gear), Some(rpm)) = (&e.record.gear, &e.record.engine_speed_rpm) else {
            continue;
        };
        let v = &e.record.speed_mps;
        for k in stable..gear.len().saturating_sub(stable) {
            let g = gear[k];
            if g < 1 || v[k] < min_speed || gear[k - stable..=k + stable].iter().any(|&x| x != g) {
                continue;
            }
            samples[(g - 1) as usize].push(rpm[k] / v[k]);
        }
    }
    for (g, values) in samples.iter().enumerate() {
        if values.len() >= 5 {
            per_gear[g] = shorth(values);
        }
    }
    per_gear
}

/// Refuses ratios that do not fall gear by gear (`gear_variable` is named in the error).
fn check_ratios(rpm_per_mps: &[f64], gear_variable: &str) -> Result<(), CalibrationError> {
    for g in 1..rpm_per_mps.len() {
        if rpm_per_mps[g] >= rpm_per_mps[g - 1] {
            return Err(CalibrationError::NotIdentifiable(format!(
                "gear {} turns the engine at {:.1} rpm per m/s, gear {} at {:.1}: the ratios must fall gear by gear \
                 (is `{}` the gear and the gearbox's 1st gear its lowest number?)",
                g + 1,
                rpm_per_mps[g],
                g,
                rpm_per_mps[g - 1],
                gear_variable
            )));
        }
    }
    Ok(())
}

/// The note on the gears never engaged long enough to read their ratio, if any.
fn missing_gears_note(observed: &[bool]) -> Option<String> {
    let missing: Vec<String> = observed
        .iter()
        .enumerate()
        .filter(|(_, seen)| !**seen)
        .map(|(g, _)| (g + 1).to_string())
        .collect();
    if missing.is_empty() {
        return None;
    }
    Some(format!(
            "gear{} {} never engaged long enough in the experiments: ratio{} interpolated geometrically from the \
             neighbouring gears",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
        if missing.len() > 1 { "s" } else { "" }
    ))
}

/// The traction interruption per shift and the shortest time between shifts \[s\], from the shifts seen (a
/// note in `notes` when no shift shows its interruption on `gear_variable`).
fn shift_times(
    shifts: &[Shift],
    sample_time_s: f64,
    gear_variable: &str,
    notes: &mut Vec<String>,
) -> (f64, f64) {
    let interruptions: Vec<f64> = shifts
        .iter()
        .filter(|s| s.interruption_samples > 0)
        .map(|s| s.interruption_samples as f64 * sample_time_s)
        .collect();
    let clutch_time_s = match median(&interruptions) {
        Some(t) => t,
        None => {
            notes.push(format!(
                "`{}` never shows a shift without traction (0 or less): shifts are taken to interrupt the \
                 traction for one model sample",
                gear_variable
            ));
            sample_time_s
        }
    };
    // The shortest time between the end of one shift and the start of the next in one experiment.
    let mut lockout_s = f64::INFINITY;
    for pair in shifts.windows(2) {
        if pair[0].experiment == pair[1].experiment {
            // Saturating: overlapping shifts (which the detection should not give) count as no lockout.
            let gap_samples = pair[1].start.saturating_sub(pair[0].end);
            lockout_s = lockout_s.min(gap_samples as f64 * sample_time_s);
        }
    }
    let shift_lockout_s = if lockout_s.is_finite() {
        lockout_s.clamp(0.0, vehicle_ident::identified::MAX_SHIFT_LOCKOUT_S)
    } else {
        0.0
    };
    (clutch_time_s, shift_lockout_s)
}

/// The engine's idle speed: a low quantile of the engine speed while the vehicle moves \[rpm\].
fn idle_speed(experiments: &[&Experiment]) -> Option<f64> {
    let values: Vec<f64> = experiments
        .iter()
        .filter_map(|e| {
            e.record
                .engine_speed_rpm
                .as_ref()
                .map(|r| (r, &e.record.speed_mps))
        })
        .flat_map(|(r, v)| {
            r.iter()
                .zip(v.iter())
                .filter(|(_, v)| **v > 0.1)
                .map(|(r, _)| *r)
        })
        .collect();
    quantile(&values, 0.01).filter(|r| *r > 0.0)
}

/// One gear: the ratio from the engine speed if connected, else virtual.
fn one_gear(
    experiments: &[&Experiment],
    interface: &Interface,
    min_speed: f64,
    sample_time_s: f64,
    mut notes: Vec<String>,
) -> DrivelineEstimate {
    let ratio = experiments
        .iter()
        .filter_map(|e| {
            e.record
                .engine_speed_rpm
                .as_ref()
                .map(|r| (r, &e.record.speed_mps))
        })
        .flat_map(|(r, v)| {
            r.iter()
                .zip(v.iter())
                .filter(|(_, v)| **v >= min_speed)
                .map(|(r, v)| r / v)
        })
        .collect::<Vec<f64>>();
    let measured = shorth(&ratio).filter(|k| *k > 0.0 && k.is_finite());
    let (rpm_per_mps, ratio_source) = match (measured, &interface.engine_speed) {
        (Some(k), Some(engine)) => {
            notes.push(format!(
                "no gear output{}: one gear, its ratio from `{}` over the speed",
                if interface.gear.is_some() {
                    " usable"
                } else {
                    ""
                },
                engine.variable
            ));
            (k, RatioSource::EngineSpeed)
        }
        _ => {
            notes.push(
                "no gear and no engine speed: one gear of virtual ratio 1 (a wheel of the nominal radius turning \
                 the virtual engine)"
                    .into(),
            );
            (
                RPM_PER_RAD_PER_S / NOMINAL_TYRE_RADIUS_M,
                RatioSource::Virtual,
            )
        }
    };
    let ratio = rpm_per_mps * NOMINAL_TYRE_RADIUS_M / RPM_PER_RAD_PER_S;
    let top_rpm = experiments
        .iter()
        .flat_map(|e| e.record.speed_mps.iter())
        .copied()
        .fold(0.0, f64::max)
        * rpm_per_mps;
    let idle = match ratio_source {
        RatioSource::EngineSpeed => idle_speed(experiments).unwrap_or(1.0),
        _ => 1.0,
    };
    // One gear: the selector never shifts; the thresholds only have to be valid.
    let upshift = (2.0 * top_rpm).max(2.0 * idle).max(2.0);
    let driveline = Driveline {
        gear_ratios: vec![ratio],
        identification_gear: 1,
        identification_gear_ratio: ratio,
        final_drive: 1.0,
        tyre_radius_m: NOMINAL_TYRE_RADIUS_M,
        idle_speed_rpm: idle.max(1.0),
        lowest_gear: 1,
        upshift_engine_speed_rpm: upshift,
        downshift_engine_speed_rpm: 0.5 * upshift,
        clutch_time_s: sample_time_s,
        shift_lockout_s: 0.0,
    };
    DrivelineEstimate {
        driveline,
        rpm_per_mps: vec![rpm_per_mps],
        observed: vec![true],
        gear_source: GearSource::OneGear,
        ratio_source,
        shifts: (0, 0),
        upshift_rpm: Vec::new(),
        downshift_rpm: Vec::new(),
        notes,
    }
}

/// Fills unobserved gears geometrically: between two observed gears by equal ratio steps, below the lowest
/// and above the highest with the step of the nearest two observed gears (1.3 when only one is observed).
/// `None` when no gear is observed.
fn fill_gaps(per_gear: &[Option<f64>]) -> Option<Vec<f64>> {
    let known: Vec<(usize, f64)> = per_gear
        .iter()
        .enumerate()
        .filter_map(|(g, k)| k.map(|k| (g, k)))
        .collect();
    let (&(first_g, first_k), &(last_g, last_k)) = (known.first()?, known.last()?);
    let edge_step =
        |a: (usize, f64), b: (usize, f64)| -> f64 { ((a.1 / b.1).ln() / (b.0 - a.0) as f64).exp() };
    let (low_step, high_step) = if known.len() >= 2 {
        (
            edge_step(known[0], known[1]),
            edge_step(known[known.len() - 2], known[known.len() - 1]),
        )
    } else {
        (1.3, 1.3)
    };
    let mut out = vec![0.0; per_gear.len()];
    for (g, slot) in out.iter_mut().enumerate() {
        *slot = if g < first_g {
            first_k * low_step.powi((first_g - g) as i32)
        } else if g > last_g {
            last_k / high_step.powi((g - last_g) as i32)
        } else if let Some(k) = per_gear[g] {
            k
        } else {
            let below = known.iter().rev().find(|(kg, _)| *kg < g).copied()?;
            let above = known.iter().find(|(kg, _)| *kg > g).copied()?;
            let step = edge_step(below, above);
            below.1 / step.powi((g - below.0) as i32)
        };
    }
    Some(out)
}

/// Ratios from the speeds of shifts: `ln K_gear - c_group = -ln v` over every shift, the groups being one
/// direction at one accelerator level in one experiment (only groups of two shifts or more tell anything).
/// `None` unless at least two gears are linked.
fn ratios_from_shift_speeds(shifts: &[Shift], gears: usize) -> Option<Vec<Option<f64>>> {
    let mut groups: BTreeMap<(usize, bool, i64), Vec<&Shift>> = BTreeMap::new();
    for s in shifts.iter().filter(|s| s.from >= 1 && s.speed_mps > 0.5) {
        let key = (
            s.experiment,
            s.to > s.from,
            (s.gas_pct * 10.0).round() as i64,
        );
        groups.entry(key).or_default().push(s);
    }
    groups.retain(|_, g| {
        let mut gears: Vec<i32> = g.iter().map(|s| s.from).collect();
        gears.sort_unstable();
        gears.dedup();
        gears.len() >= 2
    });
    let group_list: Vec<&Vec<&Shift>> = groups.values().collect();
    let mut gear_index: BTreeMap<i32, usize> = BTreeMap::new();
    for s in group_list.iter().flat_map(|g| g.iter()) {
        let next = gear_index.len();
        gear_index.entry(s.from).or_insert(next);
    }
    if gear_index.len() < 2 {
        return None;
    }
    let unknowns = gear_index.len() + group_list.len();
    let equations: usize = group_list.iter().map(|g| g.len()).sum::<usize>() + 1;
    let mut a = DMatrix::zeros(equations, unknowns);
    let mut b = DVector::zeros(equations);
    let mut row = 0;
    for (gi, group) in group_list.iter().enumerate() {
        for s in group.iter() {
            a[(row, gear_index[&s.from])] = 1.0;
            a[(row, gear_index.len() + gi)] = -1.0;
            b[row] = -s.speed_mps.ln();
            row += 1;
        }
    }
    // The gauge: ln K of the lowest gear linked is 0 (the scale is set afterwards).
    let (_, &lowest_index) = gear_index.iter().next()?;
    a[(row, lowest_index)] = 1.0;
    let solution = a.svd(true, true).solve(&b, 1e-12).ok()?;
    // A gear is told only if it shares a group with another told gear; the SVD's minimum-norm solution gives
    // the rest 0, which would read as the lowest gear's ratio, so keep only gears linked to the lowest.
    let mut linked = vec![false; gear_index.len()];
    linked[lowest_index] = true;
    let mut changed = true;
    while changed {
        changed = false;
        for group in &group_list {
            let ids: Vec<usize> = group.iter().map(|s| gear_index[&s.from]).collect();
            if ids.iter().any(|&i| linked[i]) && ids.iter().any(|&i| !linked[i]) {
                for &i in &ids {
                    linked[i] = true;
                }
                changed = true;
            }
        }
    }
    if linked.iter().filter(|l| **l).count() < 2 {
        return None;
    }
    let mut out = vec![None; gears];
    for (&gear, &index) in &gear_index {
        if linked[index] && gear >= 1 && (gear as usize) <= gears {
            out[(gear - 1) as usize] = Some(solution[index].exp());
        }
    }
    Some(out)
}

/// Drivelines for the tests of other modules.
#[cfg(test)]
pub(crate) mod tests_support {
    use super::*;

    /// One gear of ratio 1, no shifting.
    pub fn one_gear_driveline() -> DrivelineEstimate {
        DrivelineEstimate {
            driveline: Driveline {
                gear_ratios: vec![1.0],
                identification_gear: 1,
                identification_gear_ratio: 1.0,
                final_drive: 1.0,
                tyre_radius_m: NOMINAL_TYRE_RADIUS_M,
                idle_speed_rpm: 1.0,
                lowest_gear: 1,
                upshift_engine_speed_rpm: 1e6,
                downshift_engine_speed_rpm: 1.0,
                clutch_time_s: 0.1,
                shift_lockout_s: 0.0,
            },
            rpm_per_mps: vec![RPM_PER_RAD_PER_S / NOMINAL_TYRE_RADIUS_M],
            observed: vec![true],
            gear_source: GearSource::OneGear,
            ratio_source: RatioSource::Virtual,
            shifts: (0, 0),
            upshift_rpm: Vec::new(),
            downshift_rpm: Vec::new(),
            notes: Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gear_output_at_zero_keeps_the_last_gear_engaged_without_traction() {
        let (engaged, traction) = engaged_gears(&[0, 2, 2, 0, 0, 3, 3]);
        assert_eq!(engaged, vec![2, 2, 2, 2, 2, 3, 3]);
        assert_eq!(traction, vec![false, true, true, false, false, true, true]);
    }

    #[test]
    fn unobserved_gears_are_filled_geometrically() {
        let filled = fill_gaps(&[None, Some(100.0), None, Some(25.0), None]).unwrap();
        assert!((filled[2] - 50.0).abs() < 1e-9, "{filled:?}");
        assert!((filled[0] - 200.0).abs() < 1e-9);
        assert!((filled[4] - 12.5).abs() < 1e-9);
        assert_eq!(fill_gaps(&[None, None]), None);
    }

    fn shift(experiment: usize, from: i32, speed_mps: f64, gas_pct: f64) -> Shift {
        Shift {
            experiment,
            from,
            to: from + 1,
            speed_mps,
            gas_pct,
            interruption_samples: 0,
            start: 0,
            end: 0,
        }
    }

    #[test]
    fn shift_speeds_give_the_ratios_when_the_gearbox_shifts_at_one_engine_speed_per_load() {
        // K = 100, 60, 40 rpm per m/s; up at 2000 rpm at 50 %, at 2400 rpm at 100 %.
        let k = [100.0, 60.0, 40.0];
        let mut shifts = Vec::new();
        for (experiment, (gas, rpm)) in [(50.0, 2000.0), (100.0, 2400.0)].into_iter().enumerate() {
            for (g, k) in k.iter().enumerate().take(2) {
                shifts.push(shift(experiment, g as i32 + 1, rpm / k, gas));
            }
        }
        // The top gear is told by downshifts in a coast-down at one engine speed.
        for (g, k) in k.iter().enumerate().skip(1) {
            shifts.push(Shift {
                to: g as i32,
                ..shift(2, g as i32 + 1, 900.0 / k, 0.0)
            });
        }
        let ratios = ratios_from_shift_speeds(&shifts, 3).unwrap();
        let k1 = ratios[0].unwrap();
        for (g, expected) in k.iter().enumerate() {
            let relative = ratios[g].unwrap() / k1;
            assert!(
                (relative - expected / k[0]).abs() < 1e-9,
                "gear {}: {relative}",
                g + 1
            );
        }
    }

    #[test]
    fn single_shifts_per_group_tell_nothing() {
        let shifts = [shift(0, 1, 5.0, 50.0), shift(1, 2, 9.0, 100.0)];
        assert_eq!(ratios_from_shift_speeds(&shifts, 3), None);
    }
}
