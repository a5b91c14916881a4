//! The time-varying linear vehicle model of thesis section 3.1.3: which data and which regression give it, how
//! its ARX model becomes the state-space model of the model file, and how the model file runs over recorded
//! pedals (the [`SimplifiedVehicle`] itself, with its own gear logic).

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use vehicle_ident::identified::{
    Driveline, GearScaling, IdentifiedModel, LinearModel, Provenance, FORMAT_VERSION,
};
use vehicle_model::SimplifiedVehicle;

use super::data::Experiment;
use super::IdentError;
use vehicle_ident::arx::{self, ArxModel, ArxOrders, RegressionData};
use vehicle_ident::state_space::{
    canonical_state_after_constant_past, minimal_realisation, observable_canonical,
};

/// Which samples the model is estimated from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GearData {
    /// The thesis: only the samples in the identification (lowest) gear.
    FirstGear,
    /// Every gear, normalised by its ratio as the gear scaling says.
    AllGears,
}

/// How the operating point and the road load enter.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OperatingPoint {
    /// The thesis: the means of the estimation data removed (MATLAB `detrend(data, 0)`); the model runs
    /// around them.
    MeanRemoved,
    /// An identified constant (the constant part of the road load: rolling resistance and engine drag) and
    /// only the equations of a moving truck, since standing still is the floor at 0, not linear behaviour.
    RoadLoadOffset,
}

/// A time-varying model's structure.
#[derive(Debug, Clone, PartialEq)]
pub struct Structure {
    /// ARX orders (inputs gas, brake); `offset` is set from `operating_point`.
    pub orders: ArxOrders,
    /// How the gear enters.
    pub gear_scaling: GearScaling,
    /// Which samples.
    pub gear_data: GearData,
    /// Operating point.
    pub operating_point: OperatingPoint,
    /// Whether the engine's drag is identified as a gas offset (a negative pedal that acts through the gear and
    /// is cut with the clutch, as the engine's motoring torque does).
    pub engine_drag: bool,
    /// Whether the air drag enters as a load input: the square of the speed, through its own coefficient.
    pub air_drag: bool,
}

impl Structure {
    /// The thesis's time-varying model: eq. 3.5's orders, output scaling, first-gear data, means removed.
    pub fn thesis() -> Self {
        Self {
            orders: ArxOrders::thesis(),
            gear_scaling: GearScaling::Output,
            gear_data: GearData::FirstGear,
            operating_point: OperatingPoint::MeanRemoved,
            engine_drag: false,
            air_drag: false,
        }
    }

    fn effective_orders(&self) -> ArxOrders {
        let mut orders = self.orders.clone();
        orders.offset = self.operating_point == OperatingPoint::RoadLoadOffset;
        if self.air_drag {
            // The drag of the speed at k - 1 acts over the step to k.
            orders.nb.push(1);
            orders.nk.push(1);
        }
        orders
    }

    /// One line on the structure.
    pub fn describe(&self) -> String {
        let orders = self.effective_orders();
        format!(
            "ARX na = {}, gas nb = {} nk = {}, brake nb = {} nk = {}{}{}{}; {}; {}; {}",
            orders.na,
            orders.nb[0],
            orders.nk[0],
            orders.nb[1],
            orders.nk[1],
            if orders.offset { ", constant" } else { "" },
            if self.engine_drag {
                ", gas offset (engine drag)"
            } else {
                ""
            },
            if self.air_drag {
                ", speed squared (air drag)"
            } else {
                ""
            },
            match self.gear_scaling {
                GearScaling::Output => "output scaled by the gear ratio (eq. 3.2)",
                GearScaling::OutputContinuous =>
                    "output scaled by the gear ratio, state rescaled at a shift",
                GearScaling::GasInput => "gas scaled by the gear ratio",
            },
            match self.gear_data {
                GearData::FirstGear => "data of the lowest gear only",
                GearData::AllGears => "data of all gears",
            },
            match self.operating_point {
                OperatingPoint::MeanRemoved => "means removed",
                OperatingPoint::RoadLoadOffset =>
                    "constant road-load term, equations of the moving truck",
            },
        )
    }
}

/// The regression data of one experiment under `structure` (possibly several stretches). The inputs are
/// gas x g, brake, the speed squared (with air drag) and g, where g is the gas's gear scaling times 1 while
/// the clutch is closed and 0 while it is open (f(c) of eq. 3.3): the last carries the gas offset.
fn regression_data(
    experiment: &Experiment,
    structure: &Structure,
    driveline: &Driveline,
) -> Vec<RegressionData> {
    let id_gear = driveline.identification_gear;
    let min_len = structure.orders.max_lag() + 2;
    let scale = |gear: u8| driveline.output_scale(gear.max(1));
    let to_data = |e: &Experiment| {
        let len = e.len();
        let mut y = Vec::with_capacity(len);
        let mut gas = Vec::with_capacity(len);
        let mut gating = Vec::with_capacity(len);
        for k in 0..len {
            let gear = e.engaged_gear[k];
            let traction = if e.clutch_open[k] { 0.0 } else { 1.0 };
            let (y_k, g_k) = match structure.gear_scaling {
                GearScaling::Output | GearScaling::OutputContinuous => {
                    (e.speed_mps[k] / scale(gear), traction)
                }
                GearScaling::GasInput => (e.speed_mps[k], traction / scale(gear)),
            };
            y.push(y_k);
            gas.push(e.gas_pct[k] * g_k);
            gating.push(g_k);
        }
        let use_equation = match structure.operating_point {
            OperatingPoint::MeanRemoved => Vec::new(),
            OperatingPoint::RoadLoadOffset => e.speed_mps.iter().map(|&v| v > 0.0).collect(),
        };
        let mut inputs = vec![gas, e.brake_pct.clone()];
        if structure.air_drag {
            inputs.push(e.speed_mps.iter().map(|v| v * v).collect());
        }
        // The gating input last: `apply_gas_offset` folds it into the gas.
        inputs.push(gating);
        RegressionData {
            y,
            inputs,
            use_equation,
        }
    };
    match (structure.gear_data, structure.gear_scaling) {
        (GearData::FirstGear, _) => experiment
            .stretches(min_len, |k| experiment.gear[k] == id_gear)
            .iter()
            .map(to_data)
            .collect(),
        // Output scaling: a stretch per gear (the normalised speed jumps at a shift, the model's does not).
        (GearData::AllGears, GearScaling::Output | GearScaling::OutputContinuous) => experiment
            .stretches(min_len, |k| {
                experiment.gear[k] != 0 && (k == 0 || experiment.gear[k] == experiment.gear[k - 1])
            })
            .iter()
            .map(to_data)
            .collect(),
        // Gas scaling: the speed is continuous through shifts, the whole experiment is one regression.
        (GearData::AllGears, GearScaling::GasInput) => vec![to_data(experiment)],
    }
}

/// Folds the gating input into the gas as `(gas + offset) x g`, leaving inputs gas and brake.
fn apply_gas_offset(data: &mut [RegressionData], gas_offset_pct: f64) {
    for d in data {
        if let Some(gating) = d.inputs.pop() {
            for (gas, g) in d.inputs[0].iter_mut().zip(&gating) {
                *gas += gas_offset_pct * g;
            }
        }
    }
}

/// Means of the output and of each input over the used samples of `data`.
fn means(data: &[RegressionData]) -> (f64, Vec<f64>) {
    let count: usize = data.iter().map(|d| d.y.len()).sum();
    let count = count.max(1) as f64;
    let y = data.iter().flat_map(|d| d.y.iter()).sum::<f64>() / count;
    let inputs = data.first().map_or(0, |d| d.inputs.len());
    let u = (0..inputs)
        .map(|m| data.iter().flat_map(|d| d.inputs[m].iter()).sum::<f64>() / count)
        .collect();
    (y, u)
}

fn subtract_means(data: &mut [RegressionData], y_mean: f64, u_mean: &[f64]) {
    for d in data {
        d.y.iter_mut().for_each(|y| *y -= y_mean);
        for (input, mean) in d.inputs.iter_mut().zip(u_mean) {
            input.iter_mut().for_each(|u| *u -= mean);
        }
    }
}

/// An identified time-varying model: the ARX model, its operating point and the model file it gives.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeVaryingFit {
    /// The structure.
    pub structure: Structure,
    /// The ARX model (in deviations when the means were removed).
    pub arx: ArxModel,
    /// Means removed from the output and the inputs (0 with a road-load offset).
    pub y_mean: f64,
    /// Means removed from gas and brake.
    pub u_mean: Vec<f64>,
    /// The gas offset of the engine's drag [%] (0 without).
    pub gas_offset_pct: f64,
    /// States of the canonical realisation.
    pub canonical_states: usize,
    /// The model file (with an empty provenance; the caller fills it in).
    pub model: IdentifiedModel,
}

/// The regression data of `experiments` under `structure` for a gas offset, with the means removed if it
/// says so: (data, output mean, input means).
fn prepare(
    experiments: &[Experiment],
    structure: &Structure,
    driveline: &Driveline,
    gas_offset_pct: f64,
) -> (Vec<RegressionData>, f64, Vec<f64>) {
    let mut data: Vec<RegressionData> = experiments
        .iter()
        .flat_map(|e| regression_data(e, structure, driveline))
        .collect();
    apply_gas_offset(&mut data, gas_offset_pct);
    let (y_mean, u_mean) = match structure.operating_point {
        OperatingPoint::MeanRemoved => means(&data),
        OperatingPoint::RoadLoadOffset => {
            (0.0, vec![0.0; data.first().map_or(2, |d| d.inputs.len())])
        }
    };
    subtract_means(&mut data, y_mean, &u_mean);
    (data, y_mean, u_mean)
}

/// The gas offset [%] of the engine's drag: the gating input gets its own coefficients in a first fit, and
/// the offset is the ratio of their sum to the gas coefficients' sum (exact when the drag acts as a pedal
/// offset, as the model assumes).
fn estimate_gas_offset(
    experiments: &[Experiment],
    structure: &Structure,
    driveline: &Driveline,
) -> Result<f64, IdentError> {
    let mut data: Vec<RegressionData> = experiments
        .iter()
        .flat_map(|e| regression_data(e, structure, driveline))
        .collect();
    let mut orders = structure.effective_orders();
    if structure.operating_point == OperatingPoint::MeanRemoved {
        let (y_mean, u_mean) = means(&data);
        subtract_means(&mut data, y_mean, &u_mean);
    }
    orders.nb.push(orders.nb[0]);
    orders.nk.push(orders.nk[0]);
    let free = arx::fit(&data, &orders)?;
    let gas: f64 = free.b[0].iter().sum();
    let gating: f64 = free.b.last().map_or(0.0, |b| b.iter().sum());
    if gas.abs() < f64::MIN_POSITIVE || !(gating / gas).is_finite() {
        return Err(IdentError::Data(
            "the gas has no effect in the data: no engine drag offset can be found".into(),
        ));
    }
    Ok(gating / gas)
}

/// Fits the model of `structure` to `estimation` and realises it as a model file.
pub fn identify(
    estimation: &[Experiment],
    structure: &Structure,
    driveline: &Driveline,
    sample_time_s: f64,
    reduction_tolerance: f64,
    grade_as_brake_pct: f64,
) -> Result<TimeVaryingFit, IdentError> {
    let orders = structure.effective_orders();
    let gas_offset_pct = if structure.engine_drag {
        round_significant(estimate_gas_offset(estimation, structure, driveline)?)
    } else {
        0.0
    };
    let (data, y_mean, u_mean) = prepare(estimation, structure, driveline, gas_offset_pct);
    let arx = arx::fit(&data, &orders)?;

    // The canonical form, and around the operating point: z = x, e = -B u_mean, d = y_mean.
    let mut canonical = observable_canonical(&arx);
    let u_mean_vector = DVector::from_column_slice(&u_mean);
    canonical.e -= &canonical.b * &u_mean_vector;
    canonical.d = y_mean;
    // At rest the pedals are released, the clutch closed, the lowest gear engaged: the gas input is the
    // offset alone, through the lowest gear's scaling.
    let rest_gating = match structure.gear_scaling {
        GearScaling::GasInput => 1.0 / driveline.output_scale(driveline.lowest_gear),
        GearScaling::Output | GearScaling::OutputContinuous => 1.0,
    };
    let mut rest_u = vec![gas_offset_pct * rest_gating - u_mean[0], -u_mean[1]];
    if structure.air_drag {
        rest_u.push(-u_mean[2]);
    }
    let x0 = canonical_state_after_constant_past(&arx, -y_mean, &rest_u);
    let mut floor = DVector::zeros(canonical.order());
    floor[0] = 1.0;
    let canonical_states = canonical.order();
    let reduced = minimal_realisation(&canonical, &[x0, floor], reduction_tolerance);
    let ss = &reduced.model;

    let rows = |m: &DMatrix<f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|i| m.row(i).iter().map(|&v| round_significant(v)).collect())
            .collect()
    };
    let vector =
        |v: &DVector<f64>| -> Vec<f64> { v.iter().map(|&x| round_significant(x)).collect() };
    let pedal_columns = ss.b.columns(0, 2).into_owned();
    let speed_squared = if structure.air_drag {
        vector(&ss.b.column(2).into_owned())
    } else {
        Vec::new()
    };
    let model = IdentifiedModel {
        format_version: FORMAT_VERSION,
        description: String::new(),
        sample_time_s,
        gear_scaling: structure.gear_scaling,
        grade_as_brake_pct,
        linear: LinearModel {
            a: rows(&ss.a),
            b: rows(&pedal_columns),
            speed_squared,
            c: rows(&ss.c),
            state_offset: vector(&ss.e),
            output_offset: round_significant(ss.d),
            gas_offset_pct,
            initial_state: vector(&reduced.extra[0]),
            floor_direction: vector(&reduced.extra[1]),
        },
        driveline: driveline.clone(),
        provenance: Provenance {
            command: String::new(),
            truck_parameters: BTreeMap::new(),
            method: structure.describe(),
            fits: Vec::new(),
        },
    };
    Ok(TimeVaryingFit {
        structure: structure.clone(),
        arx,
        y_mean,
        u_mean,
        gas_offset_pct,
        canonical_states,
        model,
    })
}

/// Significant digits kept in the model file: far below any effect on the fit (the rounding is tested
/// through the fits, which are computed from the rounded file), and the same bytes on any machine whose last
/// bits differ.
const SIGNIFICANT_DIGITS: usize = 12;

/// `value` rounded to [`SIGNIFICANT_DIGITS`] significant digits.
pub fn round_significant(value: f64) -> f64 {
    if value == 0.0 || !value.is_finite() {
        return value;
    }
    let text = format!("{value:.prec$e}", prec = SIGNIFICANT_DIGITS - 1);
    text.parse().unwrap_or(value)
}

impl TimeVaryingFit {
    /// The ARX model simulated over the stretches of `experiments` it was made for (each from its first
    /// measured samples, as MATLAB's `compare` of the filtered data), measured and simulated outputs
    /// concatenated (in the model's own output: the normalised speed for output scaling).
    pub fn simulate_stretches(
        &self,
        experiments: &[Experiment],
        driveline: &Driveline,
    ) -> (Vec<f64>, Vec<f64>) {
        let (data, _, _) = prepare(experiments, &self.structure, driveline, self.gas_offset_pct);
        let history = self.arx.orders.max_lag();
        let floor = match self.structure.operating_point {
            OperatingPoint::MeanRemoved => None,
            OperatingPoint::RoadLoadOffset => Some(0.0),
        };
        let mut measured = Vec::new();
        let mut simulated = Vec::new();
        for d in &data {
            let y = self.arx.simulate(&d.inputs, &d.y, history, floor);
            measured.extend_from_slice(&d.y[history..]);
            simulated.extend_from_slice(&y[history..]);
        }
        (measured, simulated)
    }
}

/// The model file run from rest over the pedals of `experiment`: the simplified vehicle's speed at each
/// sample (measured speeds are `experiment.speed_mps`).
pub fn simulate_vehicle(
    model: &IdentifiedModel,
    experiment: &Experiment,
) -> Result<Vec<f64>, IdentError> {
    SimplifiedVehicle::speed_response(model.clone(), &experiment.gas_pct, &experiment.brake_pct)
        .map_err(|e| IdentError::Data(format!("the identified model is unusable: {e}")))
}
