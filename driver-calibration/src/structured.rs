//! The structured model: the vehicle's longitudinal balance with a first-order lag on the traction and one on
//! the brake, in the model file's form (`GearScaling::GasInput`), its nine parameters fitted by the simulation
//! error over the estimation experiments (output error, as MATLAB `compare` measures it, not the one-step
//! prediction error of an ARX fit), with Nelder-Mead (`argmin`) started from the vehicle figures.
//!
//! ```text
//! v(k+1)  = v + Ts [G ((1 - β) xg + β u) - kb ((1 - βb) xb + βb b) - c0 - c2 v²]    (held at v >= 0)
//! xg(k+1) = α xg + (1 - α) u,    u = (gas + offset) x ratio(n) / ratio(pull-away gear), 0 while shifting
//! xb(k+1) = γ xb + (1 - γ) b
//! ```
//!
//! In the fit the gears are the recorded ones (so the fit is of the dynamics alone); the fits reported are of
//! the model file run with its own gear selector.

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use vehicle_ident::identified::{
    GearScaling, IdentifiedModel, LinearModel, Provenance, FORMAT_VERSION,
};

use crate::driveline::{engaged_gears, DrivelineEstimate, GearSource};
use crate::experiments::Experiment;
use crate::figures::VehicleFigures;
use crate::CalibrationError;

/// The nine parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// `G`: acceleration per unit of scaled gas \[m/s² per %\].
    pub gain: f64,
    /// `α`: pole of the traction lag.
    pub traction_pole: f64,
    /// `β`: share of the gas that acts within the sample.
    pub traction_direct: f64,
    /// The engine's drag as a gas offset \[%\].
    pub gas_offset_pct: f64,
    /// `c0` \[m/s²\].
    pub constant_mps2: f64,
    /// `c2` \[m/s² per (m/s)²\].
    pub air: f64,
    /// `kb`: deceleration per brake % \[m/s² per %\].
    pub brake_gain: f64,
    /// `γ`: pole of the brake lag.
    pub brake_pole: f64,
    /// `βb`: share of the brake that acts within the sample.
    pub brake_direct: f64,
}

/// One estimation experiment as the fit reads it.
struct Data {
    gas: Vec<f64>,
    brake: Vec<f64>,
    /// Gas scaling of the engaged gear, 0 without traction.
    gating: Vec<f64>,
    speed: Vec<f64>,
}

fn data(experiment: &Experiment, driveline: &DrivelineEstimate) -> Data {
    let record = &experiment.record;
    let n = record.len();
    let gating = match (&record.gear, driveline.gear_source) {
        (Some(output), GearSource::GearOutput) => {
            let (engaged, traction) = engaged_gears(output);
            engaged
                .iter()
                .zip(&traction)
                .map(|(&g, &t)| {
                    if t {
                        1.0 / driveline.driveline.output_scale(driveline.model_gear(g))
                    } else {
                        0.0
                    }
                })
                .collect()
        }
        _ => vec![1.0; n],
    };
    Data {
        gas: record.gas_pct.clone(),
        brake: record.brake_pct.clone(),
        gating,
        speed: record.speed_mps.clone(),
    }
}

/// The squared simulation error of `p` over `d` (from rest, the recorded gears).
fn squared_error(p: &Parameters, d: &Data, ts: f64) -> f64 {
    let mut v = 0.0;
    let first_gating = d.gating.iter().copied().find(|g| *g > 0.0).unwrap_or(1.0);
    let mut xg = p.gas_offset_pct * first_gating;
    let mut xb = 0.0;
    let mut sum = 0.0;
    for k in 0..d.speed.len() {
        let e = d.speed[k] - v;
        sum += e * e;
        let u = d.gating[k] * (d.gas[k] + p.gas_offset_pct);
        let b = d.brake[k];
        let traction = p.gain * ((1.0 - p.traction_direct) * xg + p.traction_direct * u);
        let braking = p.brake_gain * ((1.0 - p.brake_direct) * xb + p.brake_direct * b);
        let next = v + ts * (traction - braking - p.constant_mps2 - p.air * v * v);
        xg = p.traction_pole * xg + (1.0 - p.traction_pole) * u;
        xb = p.brake_pole * xb + (1.0 - p.brake_pole) * b;
        v = next.max(0.0);
    }
    sum
}

fn logistic(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

fn logit(p: f64) -> f64 {
    let p = p.clamp(1e-6, 1.0 - 1e-6);
    (p / (1.0 - p)).ln()
}

/// Smallest pole of a lag: a lag shorter than a third of a sample cannot be told from none, and a pole above 0
/// keeps the model resampleable to a finer step (its `A` has a principal root).
pub const MIN_POLE: f64 = 0.05;

fn pole(x: f64) -> f64 {
    MIN_POLE + (0.999 - MIN_POLE) * logistic(x)
}

fn pole_coordinate(p: f64) -> f64 {
    logit((p - MIN_POLE) / (0.999 - MIN_POLE))
}

/// The search space: unbounded coordinates around a start, mapped to parameters in their ranges (positive
/// gains, poles and shares in 0-1).
#[derive(Debug, Clone, Copy)]
struct Space {
    start: Parameters,
}

impl Space {
    fn parameters(&self, x: &[f64]) -> Parameters {
        let s = &self.start;
        Parameters {
            gain: s.gain * x[0].exp(),
            traction_pole: pole(x[1]),
            traction_direct: logistic(x[2]),
            gas_offset_pct: s.gas_offset_pct + 10.0 * x[3],
            constant_mps2: s.constant_mps2 * x[4].exp(),
            air: s.air * x[5].exp(),
            brake_gain: s.brake_gain * x[6].exp(),
            brake_pole: pole(x[7]),
            brake_direct: logistic(x[8]),
        }
    }

    fn origin(&self) -> Vec<f64> {
        let s = &self.start;
        vec![
            0.0,
            pole_coordinate(s.traction_pole),
            logit(s.traction_direct),
            0.0,
            0.0,
            0.0,
            0.0,
            pole_coordinate(s.brake_pole),
            logit(s.brake_direct),
        ]
    }
}

struct Problem<'a> {
    space: Space,
    data: &'a [Data],
    sample_time_s: f64,
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<Self::Output, ArgminError> {
        let p = self.space.parameters(x);
        let cost: f64 = self
            .data
            .iter()
            .map(|d| squared_error(&p, d, self.sample_time_s))
            .sum();
        // A diverging candidate is simply a bad one.
        Ok(if cost.is_finite() { cost } else { f64::MAX })
    }
}

/// Iterations of one Nelder-Mead run; the search is restarted once from its best point.
const ITERATIONS: u64 = 3000;

fn minimise(problem: Problem<'_>, from: Vec<f64>) -> Result<Vec<f64>, CalibrationError> {
    let failed = |e: ArgminError| {
        CalibrationError::NotIdentifiable(format!("the model's fit did not run: {e}"))
    };
    let mut simplex = vec![from.clone()];
    for i in 0..from.len() {
        let mut vertex = from.clone();
        vertex[i] += 0.3;
        simplex.push(vertex);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-10)
        .map_err(failed)?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(ITERATIONS))
        .run()
        .map_err(failed)?;
    Ok(result.state().get_best_param().cloned().unwrap_or(from))
}

/// The start of the search, from the vehicle figures: the road load of the coast-downs, the brake's gain, the
/// traction at full load, a traction lag of 0.3 s and a brake lag of 0.2 s.
fn start(figures: &VehicleFigures, driveline: &DrivelineEstimate, ts: f64) -> Parameters {
    let road = &figures.road_load;
    let line = &driveline.driveline;
    // Traction per mass per unit ratio at full load, and the engine drag as the share of it below 0 %.
    let per_ratio: Vec<f64> = figures
        .full_load
        .iter()
        .map(|p| p.traction_per_mass_mps2 / line.gear_ratios[usize::from(p.gear) - 1])
        .collect();
    let full_per_ratio = crate::stats::median(&per_ratio).unwrap_or(0.01).max(1e-6);
    let drag = road.engine_drag_per_ratio_mps2;
    let gas_offset_pct = -100.0 * drag / (full_per_ratio + drag);
    // u = (gas + offset) x ratio / ratio(id); the traction is G u: at 100 % it is the full load.
    let gain = full_per_ratio * line.identification_gear_ratio / (100.0 + gas_offset_pct).max(1.0);
    Parameters {
        gain,
        traction_pole: (-ts / 0.3).exp(),
        traction_direct: 0.3,
        gas_offset_pct,
        constant_mps2: road.constant_mps2.max(1e-3),
        air: road.air_per_speed_squared.max(1e-6),
        brake_gain: figures.brake.deceleration_per_pct.max(1e-4),
        brake_pole: (-ts / 0.2).exp(),
        brake_direct: 0.3,
    }
}

/// Fits the structured model to the estimation experiments: (the start, the fitted parameters).
pub fn fit(
    estimation: &[&Experiment],
    driveline: &DrivelineEstimate,
    figures: &VehicleFigures,
    sample_time_s: f64,
) -> Result<(Parameters, Parameters), CalibrationError> {
    let data: Vec<Data> = estimation.iter().map(|e| data(e, driveline)).collect();
    let space = Space {
        start: start(figures, driveline, sample_time_s),
    };
    let problem = |space| Problem {
        space,
        data: &data,
        sample_time_s,
    };
    let first = minimise(problem(space), space.origin())?;
    let best = minimise(problem(space), first)?;
    Ok((space.start, space.parameters(&best)))
}

/// The model file of `p`.
pub fn model_file(
    p: &Parameters,
    driveline: &DrivelineEstimate,
    sample_time_s: f64,
) -> IdentifiedModel {
    let ts = sample_time_s;
    let tg = ts * p.gain;
    let tb = ts * p.brake_gain;
    let round = |v: f64| {
        if v == 0.0 || !v.is_finite() {
            v
        } else {
            format!("{v:.11e}").parse().unwrap_or(v)
        }
    };
    let line = &driveline.driveline;
    let rest_gating = 1.0 / line.output_scale(line.lowest_gear);
    let rows = |m: Vec<Vec<f64>>| -> Vec<Vec<f64>> {
        m.into_iter()
            .map(|r| r.into_iter().map(round).collect())
            .collect()
    };
    IdentifiedModel {
        format_version: FORMAT_VERSION,
        description: String::new(),
        sample_time_s,
        gear_scaling: GearScaling::GasInput,
        grade_as_brake_pct: round(crate::GRAVITY_MPS2 / p.brake_gain),
        linear: LinearModel {
            a: rows(vec![
                vec![
                    1.0,
                    tg * (1.0 - p.traction_direct),
                    -tb * (1.0 - p.brake_direct),
                ],
                vec![0.0, p.traction_pole, 0.0],
                vec![0.0, 0.0, p.brake_pole],
            ]),
            b: rows(vec![
                vec![tg * p.traction_direct, -tb * p.brake_direct],
                vec![1.0 - p.traction_pole, 0.0],
                vec![0.0, 1.0 - p.brake_pole],
            ]),
            speed_squared: vec![round(-ts * p.air), 0.0, 0.0],
            c: vec![vec![1.0, 0.0, 0.0]],
            state_offset: vec![round(-ts * p.constant_mps2), 0.0, 0.0],
            output_offset: 0.0,
            gas_offset_pct: round(p.gas_offset_pct),
            initial_state: vec![0.0, round(p.gas_offset_pct * rest_gating), 0.0],
            floor_direction: vec![1.0, 0.0, 0.0],
        },
        driveline: line.clone(),
        provenance: Provenance {
            command: String::new(),
            truck_parameters: std::collections::BTreeMap::new(),
            method: String::new(),
            fits: Vec::new(),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn truth() -> Parameters {
        Parameters {
            gain: 0.02,
            traction_pole: 0.7,
            traction_direct: 0.2,
            gas_offset_pct: -5.0,
            constant_mps2: 0.05,
            air: 1e-4,
            brake_gain: 0.05,
            brake_pole: 0.6,
            brake_direct: 0.4,
        }
    }

    /// A pedal program and the truth's response to it (one gear).
    fn measured(p: &Parameters) -> Data {
        let n = 3000;
        let gas: Vec<f64> = (0..n)
            .map(|k| match k / 300 {
                0 | 2 => 60.0,
                1 => 20.0,
                3 => 100.0,
                4 => 0.0,
                _ => 0.0,
            })
            .collect();
        let brake: Vec<f64> = (0..n)
            .map(|k| {
                if k / 300 >= 5 {
                    (k / 300) as f64 * 4.0
                } else {
                    0.0
                }
            })
            .collect();
        let mut d = Data {
            gas,
            brake,
            gating: vec![1.0; n],
            speed: vec![0.0; n],
        };
        // Record the truth's own simulation as the measurement.
        let mut v = 0.0;
        let mut xg = p.gas_offset_pct;
        let mut xb = 0.0;
        for k in 0..n {
            d.speed[k] = v;
            let u = d.gas[k] + p.gas_offset_pct;
            let b = d.brake[k];
            let next = v + 0.1
                * (p.gain * ((1.0 - p.traction_direct) * xg + p.traction_direct * u)
                    - p.brake_gain * ((1.0 - p.brake_direct) * xb + p.brake_direct * b)
                    - p.constant_mps2
                    - p.air * v * v);
            xg = p.traction_pole * xg + (1.0 - p.traction_pole) * u;
            xb = p.brake_pole * xb + (1.0 - p.brake_pole) * b;
            v = next.max(0.0);
        }
        d
    }

    #[test]
    fn the_truth_has_no_simulation_error() {
        let p = truth();
        assert_eq!(squared_error(&p, &measured(&p), 0.1), 0.0);
    }

    #[test]
    fn output_error_search_recovers_a_known_model_from_a_wrong_start() {
        let p = truth();
        let data = [measured(&p)];
        let start = Parameters {
            gain: 0.012,
            traction_pole: 0.5,
            gas_offset_pct: 0.0,
            constant_mps2: 0.08,
            brake_gain: 0.08,
            ..p
        };
        let space = Space { start };
        let problem = |space| Problem {
            space,
            data: &data,
            sample_time_s: 0.1,
        };
        let first = minimise(problem(space), space.origin()).unwrap();
        let best = space.parameters(&minimise(problem(space), first).unwrap());
        let before = squared_error(&start, &data[0], 0.1);
        let after = squared_error(&best, &data[0], 0.1);
        assert!(after < 1e-4 * before, "{before} -> {after}: {best:?}");
        assert!((best.gain / p.gain - 1.0).abs() < 0.05, "{best:?}");
    }

    #[test]
    fn the_model_file_steps_like_the_fitted_equations() {
        let p = truth();
        let line = crate::driveline::tests_support::one_gear_driveline();
        let model = model_file(&p, &line, 0.1);
        model.validate().unwrap();
        let mut vehicle = vehicle_model::SimplifiedVehicle::new(model).unwrap();
        let d = measured(&p);
        for k in 0..d.speed.len() {
            let v = vehicle.outputs().speed_mps;
            assert!(
                (v - d.speed[k]).abs() < 1e-6 * (1.0 + d.speed[k]),
                "sample {k}: {v} vs {}",
                d.speed[k]
            );
            vehicle.step(&vehicle_model::TruckInputs {
                accelerator_pedal_pct: d.gas[k],
                brake_pedal_pct: d.brake[k],
                road_grade: 0.0,
            });
        }
    }
}
