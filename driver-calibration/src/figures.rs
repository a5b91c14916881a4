//! The vehicle's figures as the PI + feed-forward needs them, from the estimation experiments: the road load
//! (coast-down), the full-load traction over speed per gear, the brake's deceleration per pedal, and from
//! them the driver's `ff_*` parameters (`pi_ff.json`).
//!
//! Everything is measured as an acceleration: from the speed alone the mass cannot be told apart from the
//! forces. The forces are those accelerations times the mass the interface map gives; without one, a nominal
//! mass ([`NOMINAL_MASS_KG`]) is used, which changes no pedal the feed-forward computes (every force figure
//! scales with it), only the figures' look.

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use crate::driveline::{
    engaged_gears, DrivelineEstimate, GearSource, RatioSource, NOMINAL_TYRE_RADIUS_M,
};
use crate::experiments::Experiment;
use crate::interface::Interface;
use crate::stats::{derivative, median, non_negative_least_squares, quantile};
use crate::CalibrationError;

/// Standard gravity as the driver's feed-forward uses it \[m/s²\].
const GRAVITY_MPS2: f64 = 9.81;
/// Air density the drag area is written for \[kg/m³\] (the driver's `ff_air_density` default).
pub const AIR_DENSITY_KG_PER_M3: f64 = 1.2;
/// The mass the force figures are written for when the map gives none \[kg\].
pub const NOMINAL_MASS_KG: f64 = 10_000.0;
/// Pedals must have been steady this long for a sample to count (torque build-up, brake lag) \[s\].
const STEADY_S: f64 = 1.0;
/// No shift within this long of a sample \[s\].
const NO_SHIFT_S: f64 = 1.0;

/// The road load as a deceleration: `c0 + c2 v² + cm ratio` (the last while a gear transmits: the engine's
/// drag through the gear).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RoadLoad {
    /// `c0`: rolling resistance and the rest of the constant part \[m/s²\].
    pub constant_mps2: f64,
    /// `c2`: air drag \[m/s² per (m/s)²\].
    pub air_per_speed_squared: f64,
    /// `cm`: the engine's drag per unit of total ratio \[m/s²\] (0 for one gear: it cannot be told from `c0`).
    pub engine_drag_per_ratio_mps2: f64,
    /// Samples of the fit.
    pub samples: usize,
    /// Root-mean-square error of the fit \[m/s²\].
    pub rms_error_mps2: f64,
}

impl RoadLoad {
    /// The deceleration coasting at `speed_mps` in a gear of total ratio `ratio` (0: none transmits).
    pub fn coasting_mps2(&self, speed_mps: f64, ratio: f64) -> f64 {
        self.constant_mps2
            + self.air_per_speed_squared * speed_mps * speed_mps
            + self.engine_drag_per_ratio_mps2 * ratio
    }

    /// The road load alone (rolling and air) at `speed_mps` \[m/s²\].
    pub fn resistance_mps2(&self, speed_mps: f64) -> f64 {
        self.constant_mps2 + self.air_per_speed_squared * speed_mps * speed_mps
    }
}

/// One point of the full-load map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FullLoadPoint {
    /// The model's gear (1 for one gear).
    pub gear: u8,
    /// Speed \[m/s\].
    pub speed_mps: f64,
    /// Acceleration at full accelerator on the flat \[m/s²\].
    pub acceleration_mps2: f64,
    /// Traction force per mass: the acceleration plus the road load \[m/s²\].
    pub traction_per_mass_mps2: f64,
    /// Engine speed (measured, or virtual from the ratio) \[rpm\].
    pub engine_speed_rpm: f64,
}

/// The brake as a deceleration per pedal: `k (b - b0)` on top of coasting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BrakeGain {
    /// `k` \[m/s² per %\].
    pub deceleration_per_pct: f64,
    /// `b0`: pedal travel before the brake acts \[%\].
    pub free_travel_pct: f64,
    /// The deceleration at 100 % above coasting \[m/s²\].
    pub full_brake_deceleration_mps2: f64,
    /// Samples of the fit.
    pub samples: usize,
}

/// The PI + FF's vehicle figures, named as the driver's parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PiFfParameters {
    /// `ff_mass` \[kg\].
    pub ff_mass: f64,
    /// `ff_drag_area` \[m²\].
    pub ff_drag_area: f64,
    /// `ff_rolling_resistance` \[-\].
    pub ff_rolling_resistance: f64,
    /// `ff_air_density` \[kg/m³\].
    pub ff_air_density: f64,
    /// `ff_driveline_efficiency` \[-\]: 1, the losses are in the torques.
    pub ff_driveline_efficiency: f64,
    /// `ff_engine_max_torque` \[Nm\].
    pub ff_engine_max_torque: f64,
    /// `ff_engine_max_power` \[kW\].
    pub ff_engine_max_power: f64,
    /// `ff_engine_motoring_torque` \[Nm\] (negative).
    pub ff_engine_motoring_torque: f64,
    /// `ff_full_brake_deceleration` \[m/s²\].
    pub ff_full_brake_deceleration: f64,
    /// `tyre_radius` \[m\]: the nominal radius the ratios are written for.
    pub tyre_radius: f64,
    /// `start_total_ratio` \[-\]: the gear the vehicle pulls away in.
    pub start_total_ratio: f64,
    /// `gas_reference_total_ratio` \[-\]: the top gear.
    pub gas_reference_total_ratio: f64,
}

/// Everything `pi_ff.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VehicleFigures {
    /// What the file is.
    pub description: String,
    /// The mass the forces are written for \[kg\].
    pub mass_kg: f64,
    /// Where the mass comes from.
    pub mass_source: String,
    /// The driver's parameters.
    pub parameters: PiFfParameters,
    /// The road load.
    pub road_load: RoadLoad,
    /// The full-load map, per gear and speed.
    pub full_load: Vec<FullLoadPoint>,
    /// The brake.
    pub brake: BrakeGain,
    /// How the figures were found and what they leave out.
    pub notes: Vec<String>,
}

/// The samples of one experiment, prepared for the analyses.
struct Prepared<'a> {
    experiment: &'a Experiment,
    acceleration: Vec<f64>,
    /// Model gear per sample.
    gear: Vec<u8>,
    traction: Vec<bool>,
    /// No shift within [`NO_SHIFT_S`] and both pedals unchanged for [`STEADY_S`].
    steady: Vec<bool>,
}

fn prepare<'a>(experiment: &'a Experiment, driveline: &DrivelineEstimate) -> Prepared<'a> {
    let record = &experiment.record;
    let ts = record.sample_time_s;
    let n = record.len();
    let acceleration = derivative(&record.speed_mps, ts, ((0.5 / ts).round() as usize).max(1));
    let (gear, traction): (Vec<u8>, Vec<bool>) = match (&record.gear, driveline.gear_source) {
        (Some(output), GearSource::GearOutput) => {
            let (engaged, traction) = engaged_gears(output);
            (
                engaged.iter().map(|&g| driveline.model_gear(g)).collect(),
                traction,
            )
        }
        _ => (vec![1; n], vec![true; n]),
    };
    let no_shift = ((NO_SHIFT_S / ts).round() as usize).max(1);
    let steady_samples = ((STEADY_S / ts).round() as usize).max(1);
    let steady = (0..n)
        .map(|k| {
            let lo = k.saturating_sub(no_shift);
            let hi = (k + no_shift).min(n - 1);
            let no_shift_near = (lo..=hi).all(|j| gear[j] == gear[k] && traction[j]);
            let since = k.saturating_sub(steady_samples);
            let pedals_steady = k >= steady_samples
                && (since..=k).all(|j| {
                    record.gas_pct[j] == record.gas_pct[k]
                        && record.brake_pct[j] == record.brake_pct[k]
                });
            no_shift_near && pedals_steady
        })
        .collect();
    Prepared {
        experiment,
        acceleration,
        gear,
        traction,
        steady,
    }
}

/// Estimates the figures from the estimation experiments.
pub fn estimate(
    experiments: &[&Experiment],
    driveline: &DrivelineEstimate,
    interface: &Interface,
) -> Result<VehicleFigures, CalibrationError> {
    let prepared: Vec<Prepared<'_>> = experiments.iter().map(|e| prepare(e, driveline)).collect();
    let top_speed = experiments
        .iter()
        .flat_map(|e| e.record.speed_mps.iter())
        .copied()
        .fold(0.0, f64::max);
    let min_speed = (0.05 * top_speed).max(1.0);
    let ratio_of = |gear: u8| driveline.driveline.gear_ratios[usize::from(gear) - 1];
    let one_gear = driveline.gear_count() == 1;
    let mut notes = Vec::new();

    let road_load = fit_road_load(&prepared, min_speed, one_gear, &ratio_of)?;
    if one_gear {
        notes.push(
            "one gear: the engine's (or motor's) drag when coasting cannot be told from the rolling resistance, \
             both are in ff_rolling_resistance and ff_engine_motoring_torque is 0"
                .into(),
        );
    }

    // Full load: full accelerator held, no brake, in gear, no shift near.
    let mut full_load_samples: Vec<(u8, f64, f64, f64, f64)> = Vec::new();
    for p in &prepared {
        let r = &p.experiment.record;
        for k in 0..r.len() {
            if p.steady[k] && r.gas_pct[k] >= 99.5 && r.brake_pct[k] == 0.0 && r.speed_mps[k] >= 0.5
            {
                let v = r.speed_mps[k];
                let a = p.acceleration[k];
                let rpm = match (&r.engine_speed_rpm, driveline.ratio_source) {
                    (Some(rpm), RatioSource::EngineSpeed) => rpm[k],
                    _ => v * driveline.rpm_per_mps[usize::from(p.gear[k]) - 1],
                };
                full_load_samples.push((p.gear[k], v, a, a + road_load.resistance_mps2(v), rpm));
            }
        }
    }
    if full_load_samples.len() < 5 {
        return Err(CalibrationError::NotIdentifiable(
            "no steady stretch at full accelerator: the full-load map cannot be measured".into(),
        ));
    }
    let full_load = full_load_map(&full_load_samples, top_speed);

    let brake_rows = brake_samples(&prepared, min_speed, &road_load, &ratio_of);
    let brake = brake_gain(&brake_rows).ok_or_else(|| {
        CalibrationError::NotIdentifiable(format!(
            "the brake (`{}`) has no measurable effect: {} steady braking samples decelerate no more than \
             coasting",
            interface.brake.variable,
            brake_rows.len()
        ))
    })?;
    if brake.free_travel_pct > 0.0 {
        notes.push(format!(
            "the brake acts after {:.1} % of pedal travel; ff_full_brake_deceleration is the deceleration at 100 % \
             (the feed-forward takes the brake as linear from 0 %)",
            brake.free_travel_pct
        ));
    }

    let (mass_kg, mass_source) = match interface.mass.kg {
        Some(kg) => (kg, interface.mass.source.clone()),
        None => (
            NOMINAL_MASS_KG,
            format!(
                "{}; the forces are written for a nominal {NOMINAL_MASS_KG} kg (the feed-forward's pedals do not \
                 depend on it: every force figure scales with it)",
                interface.mass.source
            ),
        ),
    };
    // Torques at the engine for the nominal tyre and unit efficiency: force x radius / total ratio.
    let torques: Vec<f64> = full_load_samples
        .iter()
        .map(|&(g, _, _, f, _)| f * mass_kg * NOMINAL_TYRE_RADIUS_M / ratio_of(g))
        .collect();
    let powers_w: Vec<f64> = full_load_samples
        .iter()
        .zip(&torques)
        .map(|(&(_, _, _, _, rpm), t)| t * rpm * std::f64::consts::PI / 30.0)
        .collect();
    let max_torque = quantile(&torques, 0.9).unwrap_or(0.0).max(1.0);
    let max_power_kw = (quantile(&powers_w, 0.9).unwrap_or(0.0) / 1000.0).max(0.1);
    let gears = &driveline.driveline.gear_ratios;
    let parameters = PiFfParameters {
        ff_mass: mass_kg,
        ff_drag_area: 2.0 * mass_kg * road_load.air_per_speed_squared / AIR_DENSITY_KG_PER_M3,
        ff_rolling_resistance: road_load.constant_mps2 / GRAVITY_MPS2,
        ff_air_density: AIR_DENSITY_KG_PER_M3,
        ff_driveline_efficiency: 1.0,
        ff_engine_max_torque: max_torque,
        ff_engine_max_power: max_power_kw,
        ff_engine_motoring_torque: -road_load.engine_drag_per_ratio_mps2
            * mass_kg
            * NOMINAL_TYRE_RADIUS_M,
        ff_full_brake_deceleration: brake.full_brake_deceleration_mps2,
        tyre_radius: NOMINAL_TYRE_RADIUS_M,
        start_total_ratio: gears[usize::from(driveline.driveline.lowest_gear) - 1],
        gas_reference_total_ratio: gears[gears.len() - 1],
    };
    notes.push(format!(
        "torques are at the (possibly virtual) engine for a {NOMINAL_TYRE_RADIUS_M} m tyre with the driveline's \
         losses in them (ff_driveline_efficiency 1): the full-load torque is the 90th percentile of the traction \
         at full accelerator, the power its 90th percentile times the engine speed"
    ));
    if driveline.ratio_source != RatioSource::EngineSpeed {
        notes.push(
            "no engine speed: the driver's feed-forward and gas gain scheduling see no ratio and no engine speed \
             and run on start_total_ratio and ff_engine_max_torque; the full-load map above is what the vehicle \
             gives"
                .into(),
        );
    }
    Ok(VehicleFigures {
        description: format!(
            "Feed-forward figures of {} identified by fmu-tools calibrate from its interface only",
            interface.model_name
        ),
        mass_kg,
        mass_source,
        parameters,
        road_load,
        full_load,
        brake,
        notes,
    })
}

/// The road load fitted to the coasting samples: both pedals released, in gear, no shift near, above
/// `min_speed`; with `one_gear` the engine's drag is not told from the rolling resistance.
fn fit_road_load(
    prepared: &[Prepared<'_>],
    min_speed: f64,
    one_gear: bool,
    ratio_of: &dyn Fn(u8) -> f64,
) -> Result<RoadLoad, CalibrationError> {
    let mut rows: Vec<[f64; 3]> = Vec::new();
    let mut rhs = Vec::new();
    for p in prepared {
        let r = &p.experiment.record;
        for k in 0..r.len() {
            if p.steady[k]
                && r.gas_pct[k] == 0.0
                && r.brake_pct[k] == 0.0
                && r.speed_mps[k] >= min_speed
            {
                let v = r.speed_mps[k];
                rows.push([
                    1.0,
                    v * v,
                    if p.traction[k] {
                        ratio_of(p.gear[k])
                    } else {
                        0.0
                    },
                ]);
                rhs.push(-p.acceleration[k]);
            }
        }
    }
    let columns = if one_gear { 2 } else { 3 };
    if rows.len() < 10 {
        return Err(CalibrationError::NotIdentifiable(format!(
            "the coast-downs give {} steady samples above {:.1} km/h: too few for the road load",
            rows.len(),
            min_speed * 3.6
        )));
    }
    let a = DMatrix::from_fn(rows.len(), columns, |i, j| rows[i][j]);
    let b = DVector::from_vec(rhs);
    let x = non_negative_least_squares(&a, &b).ok_or_else(|| {
        CalibrationError::NotIdentifiable(
            "the road load cannot be fitted to the coast-downs".into(),
        )
    })?;
    let rms_error_mps2 = ((&a * &x - &b).norm_squared() / rows.len() as f64).sqrt();
    Ok(RoadLoad {
        constant_mps2: x[0],
        air_per_speed_squared: x[1],
        engine_drag_per_ratio_mps2: if one_gear { 0.0 } else { x[2] },
        samples: rows.len(),
        rms_error_mps2,
    })
}

/// The braking samples (brake held, no accelerator, moving, no shift near): the pedal \[%\] and the
/// deceleration above coasting \[m/s²\].
fn brake_samples(
    prepared: &[Prepared<'_>],
    min_speed: f64,
    road_load: &RoadLoad,
    ratio_of: &dyn Fn(u8) -> f64,
) -> Vec<(f64, f64)> {
    let mut brake_rows = Vec::new();
    for p in prepared {
        let r = &p.experiment.record;
        for k in 0..r.len() {
            if p.steady[k]
                && r.brake_pct[k] > 0.0
                && r.gas_pct[k] == 0.0
                && r.speed_mps[k] >= min_speed.max(2.0)
            {
                let v = r.speed_mps[k];
                let ratio = if p.traction[k] {
                    ratio_of(p.gear[k])
                } else {
                    0.0
                };
                let extra = -p.acceleration[k] - road_load.coasting_mps2(v, ratio);
                brake_rows.push((r.brake_pct[k], extra));
            }
        }
    }
    brake_rows
}

/// The full-load samples as a map: per gear, the medians in speed bins of a twentieth of the top speed.
fn full_load_map(samples: &[(u8, f64, f64, f64, f64)], top_speed: f64) -> Vec<FullLoadPoint> {
    let width = (top_speed / 20.0).max(0.1);
    let mut out = Vec::new();
    let mut gears: Vec<u8> = samples.iter().map(|s| s.0).collect();
    gears.sort_unstable();
    gears.dedup();
    for gear in gears {
        for bin in 0..=20 {
            let lo = bin as f64 * width;
            let inside: Vec<&(u8, f64, f64, f64, f64)> = samples
                .iter()
                .filter(|s| s.0 == gear && s.1 >= lo && s.1 < lo + width)
                .collect();
            if inside.len() < 3 {
                continue;
            }
            let med = |f: fn(&(u8, f64, f64, f64, f64)) -> f64| {
                median(&inside.iter().map(|s| f(s)).collect::<Vec<_>>()).unwrap_or(0.0)
            };
            out.push(FullLoadPoint {
                gear,
                speed_mps: med(|s| s.1),
                acceleration_mps2: med(|s| s.2),
                traction_per_mass_mps2: med(|s| s.3),
                engine_speed_rpm: med(|s| s.4),
            });
        }
    }
    out
}

/// The brake line `extra = k (b - b0)` through the (pedal, deceleration above coasting) samples; `None` when
/// the brake does less than a twentieth of a g at full pedal.
fn brake_gain(rows: &[(f64, f64)]) -> Option<BrakeGain> {
    if rows.len() < 5 {
        return None;
    }
    let n = rows.len() as f64;
    let mean_b = rows.iter().map(|r| r.0).sum::<f64>() / n;
    let mean_d = rows.iter().map(|r| r.1).sum::<f64>() / n;
    let sbb: f64 = rows.iter().map(|r| (r.0 - mean_b).powi(2)).sum();
    let sbd: f64 = rows.iter().map(|r| (r.0 - mean_b) * (r.1 - mean_d)).sum();
    let (k, b0) = if sbb > 0.0 && sbd > 0.0 {
        let k = sbd / sbb;
        let b0 = mean_b - mean_d / k;
        if (0.0..=20.0).contains(&b0) {
            (k, b0)
        } else {
            // No plausible free travel: the line through the origin.
            let k = rows.iter().map(|r| r.0 * r.1).sum::<f64>()
                / rows.iter().map(|r| r.0 * r.0).sum::<f64>();
            (k, 0.0)
        }
    } else {
        (0.0, 0.0)
    };
    let full = k * (100.0 - b0);
    (full.is_finite() && full >= 0.05 * GRAVITY_MPS2).then_some(BrakeGain {
        deceleration_per_pct: k,
        free_travel_pct: b0,
        full_brake_deceleration_mps2: full,
        samples: rows.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_brake_line_finds_the_free_travel() {
        let rows: Vec<(f64, f64)> = [10.0, 20.0, 30.0, 40.0, 15.0, 25.0]
            .iter()
            .map(|&b| (b, 0.06 * (b - 5.0)))
            .collect();
        let gain = brake_gain(&rows).unwrap();
        assert!((gain.free_travel_pct - 5.0).abs() < 1e-9);
        assert!((gain.full_brake_deceleration_mps2 - 5.7).abs() < 1e-9);
    }

    #[test]
    fn a_brake_without_effect_gives_no_gain() {
        let rows: Vec<(f64, f64)> = (1..20).map(|b| (b as f64, 0.0)).collect();
        assert_eq!(brake_gain(&rows), None);
    }

    #[test]
    fn coasting_adds_the_engine_drag_through_the_gear() {
        let load = RoadLoad {
            constant_mps2: 0.05,
            air_per_speed_squared: 1e-4,
            engine_drag_per_ratio_mps2: 0.01,
            samples: 0,
            rms_error_mps2: 0.0,
        };
        assert!((load.coasting_mps2(10.0, 3.0) - (0.05 + 0.01 + 0.03)).abs() < 1e-12);
        assert!((load.resistance_mps2(10.0) - 0.06).abs() < 1e-12);
    }
}
