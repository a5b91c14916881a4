//! The identified model: the time-varying linear model of thesis section 3.1.3 in the form the shipped model
//! has (`fmu-tools identify`'s "ours"), fitted to the estimation experiments of any vehicle, and its fits on the
//! validation experiments, measured by running the model file as the simplified vehicle runs it (its own gear
//! logic, from rest, over the recorded pedals).
//!
//! Structure: ARX with two poles, the gas through two coefficients scaled by the engaged gear's ratio over the
//! pull-away gear's (`GearScaling::GasInput`) and cut while the gear output shows no gear, the brake at once, a
//! constant (the road load's constant part), the engine's drag as a gas offset and the air drag as a
//! speed-squared input; equations of the moving vehicle only.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use vehicle_ident::arx::{self, ArxOrders, RegressionData};
use vehicle_ident::fit::fit_percent;
use vehicle_ident::identified::{
    GearScaling, IdentifiedModel, LinearModel, Provenance, RecordedFit, RecordedValue,
    FORMAT_VERSION,
};
use vehicle_ident::state_space::{
    canonical_state_after_constant_past, minimal_realisation, observable_canonical,
};
use vehicle_model::SimplifiedVehicle;

use crate::driveline::{engaged_gears, DrivelineEstimate, GearSource};
use crate::experiments::{Experiment, Kind, Role};
use crate::CalibrationError;

/// MATLAB `minreal`'s default tolerance, sqrt(eps).
const REDUCTION_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;
/// Significant digits kept in the model file (as `fmu-tools identify` keeps).
const SIGNIFICANT_DIGITS: usize = 12;

/// The model's orders: two poles, gas 2 (delay 1), brake 1 (delay 1).
pub fn orders() -> ArxOrders {
    ArxOrders {
        na: 2,
        nb: vec![2, 1],
        nk: vec![1, 1],
        offset: false,
    }
}

/// `value` rounded to [`SIGNIFICANT_DIGITS`] significant digits: the same bytes on any machine whose last bits
/// differ.
fn round_significant(value: f64) -> f64 {
    if value == 0.0 || !value.is_finite() {
        return value;
    }
    let text = format!("{value:.prec$e}", prec = SIGNIFICANT_DIGITS - 1);
    text.parse().unwrap_or(value)
}

/// The regression data of one experiment: inputs gas x g, brake, speed², g, where g is the engaged gear's
/// ratio over the identification gear's while the driveline transmits, else 0.
fn regression(experiment: &Experiment, driveline: &DrivelineEstimate) -> RegressionData {
    let record = &experiment.record;
    let n = record.len();
    let line = &driveline.driveline;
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
    let gating: Vec<f64> = (0..n)
        .map(|k| {
            if traction[k] {
                1.0 / line.output_scale(gear[k])
            } else {
                0.0
            }
        })
        .collect();
    let gas: Vec<f64> = record
        .gas_pct
        .iter()
        .zip(&gating)
        .map(|(u, g)| u * g)
        .collect();
    let drag: Vec<f64> = record.speed_mps.iter().map(|v| v * v).collect();
    RegressionData {
        y: record.speed_mps.clone(),
        inputs: vec![gas, record.brake_pct.clone(), drag, gating],
        use_equation: record.speed_mps.iter().map(|&v| v > 0.0).collect(),
    }
}

/// Identifies the model from the estimation experiments.
pub fn identify(
    estimation: &[&Experiment],
    driveline: &DrivelineEstimate,
    sample_time_s: f64,
) -> Result<IdentifiedModel, CalibrationError> {
    let base = orders();
    let data: Vec<RegressionData> = estimation
        .iter()
        .map(|e| regression(e, driveline))
        .collect();
    let not_identifiable = |e: vehicle_ident::IdentError| {
        CalibrationError::NotIdentifiable(format!("the model cannot be fitted: {e}"))
    };
    // First the gating input gets coefficients of its own: the gas offset is their sum over the gas's.
    let mut free_orders = base.clone();
    free_orders.offset = true;
    free_orders.nb = vec![base.nb[0], base.nb[1], 1, base.nb[0]];
    free_orders.nk = vec![base.nk[0], base.nk[1], 1, base.nk[0]];
    let free = arx::fit(&data, &free_orders).map_err(not_identifiable)?;
    let gas_sum: f64 = free.b[0].iter().sum();
    let gating_sum: f64 = free.b[3].iter().sum();
    if gas_sum.is_nan() || gas_sum <= 0.0 || !(gating_sum / gas_sum).is_finite() {
        return Err(CalibrationError::NotIdentifiable(format!(
            "the accelerator does not speed the vehicle up in the data (gas gain {gas_sum:e})"
        )));
    }
    let gas_offset_pct = round_significant(gating_sum / gas_sum);

    // Then the gas offset folded into the gas: inputs gas + offset, brake, speed².
    let folded: Vec<RegressionData> = data
        .into_iter()
        .map(|mut d| {
            let gating = d.inputs.pop().unwrap_or_default();
            for (gas, g) in d.inputs[0].iter_mut().zip(&gating) {
                *gas += gas_offset_pct * g;
            }
            d
        })
        .collect();
    let mut fitted_orders = base.clone();
    fitted_orders.offset = true;
    fitted_orders.nb.push(1);
    fitted_orders.nk.push(1);
    let arx_model = arx::fit(&folded, &fitted_orders).map_err(not_identifiable)?;
    let gas_gain: f64 = arx_model.b[0].iter().sum();
    if gas_gain.is_nan() || gas_gain <= 0.0 {
        return Err(CalibrationError::NotIdentifiable(
            "the accelerator does not speed the vehicle up in the data".into(),
        ));
    }

    let canonical = observable_canonical(&arx_model);
    // At rest: pedals released, the lowest gear engaged, its gas scaling 1 (it is the identification gear).
    let rest_gating = 1.0
        / driveline
            .driveline
            .output_scale(driveline.driveline.lowest_gear);
    let x0 = canonical_state_after_constant_past(
        &arx_model,
        0.0,
        &[gas_offset_pct * rest_gating, 0.0, 0.0],
    );
    let mut floor = DVector::zeros(canonical.order());
    floor[0] = 1.0;
    let reduced = minimal_realisation(&canonical, &[x0, floor], REDUCTION_TOLERANCE);
    let ss = &reduced.model;
    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().map(|&v| round_significant(v)).collect())
            .collect()
    };
    let vector =
        |v: &DVector<f64>| -> Vec<f64> { v.iter().map(|&x| round_significant(x)).collect() };
    let model = IdentifiedModel {
        format_version: FORMAT_VERSION,
        description: String::new(),
        sample_time_s,
        gear_scaling: GearScaling::GasInput,
        grade_as_brake_pct: 0.0,
        linear: LinearModel {
            a: rows(&ss.a),
            b: rows(&ss.b.columns(0, 2).into_owned()),
            speed_squared: vector(&ss.b.column(2).into_owned()),
            c: rows(&ss.c),
            state_offset: vector(&ss.e),
            output_offset: round_significant(ss.d),
            gas_offset_pct,
            initial_state: vector(&reduced.extra[0]),
            floor_direction: vector(&reduced.extra[1]),
        },
        driveline: driveline.driveline.clone(),
        provenance: Provenance {
            command: String::new(),
            truck_parameters: BTreeMap::new(),
            method: String::new(),
            fits: Vec::new(),
        },
    };
    model.validate().map_err(|e| {
        CalibrationError::NotIdentifiable(format!("the identified model is not usable: {e}"))
    })?;
    Ok(model)
}

/// The model file run from rest over the pedals of `experiment` on the flat: its speed at each sample.
pub fn simulate(
    model: &IdentifiedModel,
    experiment: &Experiment,
) -> Result<Vec<f64>, CalibrationError> {
    let record = &experiment.record;
    SimplifiedVehicle::speed_response(model.clone(), &record.gas_pct, &record.brake_pct).map_err(
        |e| CalibrationError::NotIdentifiable(format!("the identified model is not usable: {e}")),
    )
}

/// The fit table's line of every validation experiment joined.
pub const ALL_VALIDATION: &str = "all validation experiments";
/// The fit table's line of every estimation experiment joined.
pub const ALL_ESTIMATION: &str = "all estimation experiments (seen by the fit)";

/// One line of the fit table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitRow {
    /// The data set: an experiment, or a set of them joined end to end.
    pub data_set: String,
    /// Estimation or validation.
    pub role: Role,
    /// Duration \[s\].
    pub duration_s: f64,
    /// MATLAB compare's fit \[%\] (`None`: the measured speed is constant).
    pub fit_percent: Option<f64>,
    /// Root-mean-square speed error \[km/h\].
    pub rms_error_kmh: f64,
}

/// The simulated speed of every experiment, in order.
pub fn simulate_all(
    model: &IdentifiedModel,
    experiments: &[Experiment],
) -> Result<Vec<Vec<f64>>, CalibrationError> {
    experiments.iter().map(|e| simulate(model, e)).collect()
}

/// The fit table: every validation experiment, then the validation set by kind and as a whole, then the
/// estimation set as a whole (for comparison: the model has seen it).
pub fn fit_table(experiments: &[Experiment], simulated: &[Vec<f64>]) -> Vec<FitRow> {
    let row = |data_set: String, role: Role, picked: &[usize]| {
        let mut measured = Vec::new();
        let mut model = Vec::new();
        for &i in picked {
            measured.extend_from_slice(&experiments[i].record.speed_mps);
            model.extend_from_slice(&simulated[i]);
        }
        let n = measured.len().max(1) as f64;
        let rms = (measured
            .iter()
            .zip(&model)
            .map(|(m, s)| (m - s).powi(2))
            .sum::<f64>()
            / n)
            .sqrt()
            * 3.6;
        FitRow {
            data_set,
            role,
            duration_s: picked
                .iter()
                .map(|&i| experiments[i].record.duration_s())
                .sum(),
            fit_percent: fit_percent(&measured, &model),
            rms_error_kmh: rms,
        }
    };
    let mut rows = Vec::new();
    let validation: Vec<usize> = (0..experiments.len())
        .filter(|&i| experiments[i].role == Role::Validation)
        .collect();
    for &i in &validation {
        rows.push(row(
            experiments[i].record.name.clone(),
            Role::Validation,
            &[i],
        ));
    }
    for kind in [Kind::Launch, Kind::GasSteps, Kind::CoastDown] {
        let picked: Vec<usize> = validation
            .iter()
            .copied()
            .filter(|&i| experiments[i].kind == kind)
            .collect();
        if picked.len() > 1 {
            rows.push(row(
                format!("all validation: {}", kind.describe()),
                Role::Validation,
                &picked,
            ));
        }
    }
    rows.push(row(
        "all validation experiments".into(),
        Role::Validation,
        &validation,
    ));
    let estimation: Vec<usize> = (0..experiments.len())
        .filter(|&i| experiments[i].role == Role::Estimation)
        .collect();
    rows.push(row(
        "all estimation experiments (seen by the fit)".into(),
        Role::Estimation,
        &estimation,
    ));
    rows
}

/// The provenance's record of the vehicle's parameters: every parameter the map sets, as set.
pub fn recorded_parameters(
    parameters: &[(String, fmi_host::cosim::ParameterValue)],
) -> BTreeMap<String, RecordedValue> {
    parameters
        .iter()
        .map(|(name, value)| {
            let recorded = match value {
                fmi_host::cosim::ParameterValue::Real(v) => RecordedValue::Number(*v),
                fmi_host::cosim::ParameterValue::Integer(v) => RecordedValue::Number(*v as f64),
                fmi_host::cosim::ParameterValue::Boolean(v) => RecordedValue::Text(v.to_string()),
                fmi_host::cosim::ParameterValue::Text(v) => RecordedValue::Text(v.clone()),
            };
            (name.clone(), recorded)
        })
        .collect()
}

/// The validation fits as the model file records them (two decimals).
pub fn recorded_fits(rows: &[FitRow]) -> Vec<RecordedFit> {
    rows.iter()
        .filter(|r| r.role == Role::Validation && r.data_set.starts_with("all validation"))
        .filter_map(|r| {
            r.fit_percent.map(|f| RecordedFit {
                data_set: r.data_set.clone(),
                fit_percent: (f * 100.0).round() / 100.0,
            })
        })
        .collect()
}

/// The selector's shift speeds (thesis Algorithm 1 has one pair for every load) chosen among the deciles of
/// those the vehicle showed, by the simulation error of the model file over the estimation experiments; a
/// vehicle whose gearbox shifts by load gets the pair that reproduces its driving best. Gives the model and
/// a note; one gear or no shifts leave the model as it is.
pub fn choose_shift_speeds(
    model: IdentifiedModel,
    estimation: &[&Experiment],
    driveline: &DrivelineEstimate,
) -> Result<(IdentifiedModel, Option<String>), CalibrationError> {
    use rayon::prelude::*;
    if driveline.gear_count() < 2 || driveline.upshift_rpm.is_empty() {
        return Ok((model, None));
    }
    let deciles = |values: &[f64]| -> Vec<f64> {
        (1..=9)
            .filter_map(|i| crate::stats::quantile(values, f64::from(i) / 10.0))
            .collect()
    };
    let ups = deciles(&driveline.upshift_rpm);
    let downs = if driveline.downshift_rpm.is_empty() {
        vec![model.driveline.downshift_engine_speed_rpm]
    } else {
        deciles(&driveline.downshift_rpm)
    };
    let step = driveline
        .rpm_per_mps
        .windows(2)
        .map(|w| w[1] / w[0])
        .fold(1.0, f64::min);
    let idle = model.driveline.idle_speed_rpm;
    let mut pairs = Vec::new();
    for &up in &ups {
        for &down in &downs {
            if down > idle && down < 0.97 * up * step {
                pairs.push((up, down));
            }
        }
    }
    let cost = |&(up, down): &(f64, f64)| -> Result<f64, CalibrationError> {
        let mut candidate = model.clone();
        candidate.driveline.upshift_engine_speed_rpm = up;
        candidate.driveline.downshift_engine_speed_rpm = down;
        let mut sum = 0.0;
        for e in estimation {
            let simulated = simulate(&candidate, e)?;
            sum += e
                .record
                .speed_mps
                .iter()
                .zip(&simulated)
                .map(|(m, s)| (m - s).powi(2))
                .sum::<f64>();
        }
        Ok(sum)
    };
    let costs: Vec<f64> = pairs.par_iter().map(cost).collect::<Result<_, _>>()?;
    let Some(best) = (0..pairs.len()).min_by(|&a, &b| costs[a].total_cmp(&costs[b])) else {
        return Ok((model, None));
    };
    let (up, down) = pairs[best];
    let mut chosen = model;
    let note = format!(
        "shift speeds for the model's selector chosen among the deciles of those seen ({:.0}-{:.0} rpm up, \
         {:.0}-{:.0} rpm down) by the simulation fit over the estimation experiments: up {up:.0}, down {down:.0} \
         rpm (medians {:.0}, {:.0})",
        ups.first().copied().unwrap_or(up),
        ups.last().copied().unwrap_or(up),
        downs.first().copied().unwrap_or(down),
        downs.last().copied().unwrap_or(down),
        chosen.driveline.upshift_engine_speed_rpm,
        chosen.driveline.downshift_engine_speed_rpm,
    );
    chosen.driveline.upshift_engine_speed_rpm = up;
    chosen.driveline.downshift_engine_speed_rpm = down;
    Ok((chosen, Some(note)))
}
