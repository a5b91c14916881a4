//! Auto-tuning of every controller on the calibration cycles: each controller's knobs (PID gains, the PI +
//! feed-forward's gains, the MPC's weights, lead and observer drift rates) are searched by Nelder-Mead
//! (`argmin`) on an objective that weighs tracking (RMSSE), the work done (IWR) and calm pedals (reversals,
//! pumping), each candidate driven on every calibration cycle through the vehicle's interface, the cycles in
//! parallel and the controllers in parallel (rayon; or on a Dask cluster, [`crate::remote`]). The held-out
//! cycles of the report are never driven here.
//!
//! A knob is searched as the logarithm of its factor on the calibrated copy's start value (or, for a lead,
//! the value itself), projected into the variable's declared range, so the search is the same for a gain of
//! 500 and one of 0.2 and never asks the driver for a value it refuses.

use std::sync::Mutex;

use argmin::core::{CostFunction, Error as ArgminError, Executor, State};
use argmin::solver::neldermead::NelderMead;
use fmi_host::cosim::ParameterValue;
use fmi_host::model_description::VariableKind;
use rayon::prelude::*;
use serde::Serialize;

use crate::closed_loop::{drive_table, ClosedLoop, CycleSpan, DriverSetup, TableRow};
use crate::remote::{DaskTarget, RemoteRuns};
use crate::CalibrationError;

/// How a knob is searched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// As `ln(value / start)`: gains and weights.
    Logarithmic,
    /// As `value - start`, in the variable's unit: leads.
    Linear,
}

/// One driver parameter the search moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Knob {
    /// The Driver.fmu parameter.
    pub name: &'static str,
    /// How it is searched.
    pub scale: Scale,
}

/// A controller to tune: its setup and its knobs.
#[derive(Debug, Clone)]
pub struct Tunable {
    /// The setup (the controller and any fixed parameter).
    pub setup: DriverSetup,
    /// The knobs.
    pub knobs: Vec<Knob>,
    /// Pedal reversals per km beyond which each calibration cycle (in the order of
    /// [`TuningOptions::spans`]) costs [`ObjectiveWeights::per_reversal_beyond_cap`] more: for the MPC,
    /// [`REVERSALS_CAP_OF_PID`] times the tuned PID's on that cycle (`None`: no cap).
    pub reversal_caps_per_km: Option<Vec<f64>>,
}

/// The MPC may reverse its pedals at most this many times as often as the tuned PID on the same cycle (issue
/// 13's target): beyond it each reversal per km costs [`ObjectiveWeights::per_reversal_beyond_cap`].
pub const REVERSALS_CAP_OF_PID: f64 = 1.2;

const fn log(name: &'static str) -> Knob {
    Knob {
        name,
        scale: Scale::Logarithmic,
    }
}

/// The controllers the calibration tunes, as the held-out comparison names them, with their knobs.
pub fn tunables() -> Vec<Tunable> {
    let setups = crate::holdout::compared_controllers();
    let knobs = |name: &str| -> Vec<Knob> {
        match name {
            "pid" => vec![
                log("gas_kp"),
                log("gas_ki"),
                log("brake_kp"),
                log("brake_ki"),
            ],
            "pi_ff_human" => vec![log("pi_kp"), log("pi_ki")],
            _ => vec![
                log("mpc_speed_weight"),
                log("mpc_pedal_change_weight"),
                // The observer's drift rates: how fast it takes a model mismatch for a disturbance or a
                // gain change, which sets how hard the MPC corrects on a vehicle its model fits less well.
                log("mpc_disturbance_noise"),
                log("mpc_gain_noise"),
                Knob {
                    name: "mpc_lead",
                    scale: Scale::Linear,
                },
            ],
        }
    };
    setups
        .into_iter()
        .map(|setup| Tunable {
            knobs: knobs(&setup.name),
            setup,
            reversal_caps_per_km: None,
        })
        .collect()
}

/// The objective's weights: what one unit of each figure costs, in km/h of RMSSE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObjectiveWeights {
    /// Per % of |IWR| beyond [`Self::iwr_free_pct`].
    pub per_iwr_pct: f64,
    /// |IWR| that costs nothing \[%\] (the field's ±2 % band of a good driver).
    pub iwr_free_pct: f64,
    /// Per pedal reversal per km beyond [`Self::reversals_free_per_km`].
    pub per_reversal_per_km: f64,
    /// Reversals per km that cost nothing: a person's foot (the PI + FF with human limits makes 45 per km on
    /// the reference truck's ARB transient, the PID 49).
    pub reversals_free_per_km: f64,
    /// Per accelerator reversal (> 2 % of travel) in the worst 10 s beyond [`Self::pumping_free`].
    pub per_pumping: f64,
    /// Pumping that costs nothing (issue 12's "as calm as a person": 4 per 10 s).
    pub pumping_free: f64,
    /// Per excursion out of the ±2 km/h, ±1 s band.
    pub per_band_violation: f64,
    /// Per pedal reversal per km beyond a controller's cap ([`Tunable::reversal_caps_per_km`]): steep, so
    /// that the cap is a limit rather than a preference.
    pub per_reversal_beyond_cap: f64,
}

impl Default for ObjectiveWeights {
    /// Beyond a person's count, 10 reversals/km fewer are worth 0.03 km/h of RMSSE; one band violation
    /// 0.05 km/h; beyond a cap, 10 reversals/km are worth 0.3 km/h.
    fn default() -> Self {
        Self {
            per_iwr_pct: 0.05,
            iwr_free_pct: 2.0,
            per_reversal_per_km: 0.003,
            reversals_free_per_km: 60.0,
            per_pumping: 0.02,
            pumping_free: 4.0,
            per_band_violation: 0.05,
            per_reversal_beyond_cap: 0.03,
        }
    }
}

impl ObjectiveWeights {
    /// The cost of one run's figures, with the controller's reversal cap on that cycle.
    pub fn cost(&self, row: &TableRow, reversal_cap_per_km: Option<f64>) -> f64 {
        let reversals_per_km = row.reversals_per_km.unwrap_or(0.0);
        let beyond_cap = reversal_cap_per_km.map_or(0.0, |cap| (reversals_per_km - cap).max(0.0));
        self.uncapped_cost(row) + self.per_reversal_beyond_cap * beyond_cap
    }

    fn uncapped_cost(&self, row: &TableRow) -> f64 {
        let iwr = row
            .iwr_pct
            .map_or(0.0, |v| (v.abs() - self.iwr_free_pct).max(0.0));
        row.rmsse_kmh
            + self.per_iwr_pct * iwr
            + self.per_reversal_per_km
                * (row.reversals_per_km.unwrap_or(0.0) - self.reversals_free_per_km).max(0.0)
            + self.per_pumping * (row.accelerator_pumping as f64 - self.pumping_free).max(0.0)
            + self.per_band_violation * row.band_violations as f64
    }
}

/// What to tune on and how long.
#[derive(Debug, Clone)]
pub struct TuningOptions {
    /// The calibration cycles (never the held-out ones).
    pub spans: Vec<CycleSpan>,
    /// Nelder-Mead iterations per search.
    pub iterations: u64,
    /// Searches after the first, each from the best point so far with a fresh simplex.
    pub restarts: u64,
    /// The objective.
    pub weights: ObjectiveWeights,
    /// Where the runs go: `None` on this machine's cores, else on this Dask cluster (each search then needs
    /// its closed loop's [`ClosedLoop::sources`]).
    pub dask: Option<DaskTarget>,
}

/// One controller's tuning.
#[derive(Debug, Clone, Serialize)]
pub struct Tuned {
    /// The controller (setup name).
    pub controller: String,
    /// The tuned values, by parameter.
    pub values: Vec<(String, f64)>,
    /// The start values the search began from.
    pub start_values: Vec<(String, f64)>,
    /// The objective at the start and at the end.
    pub start_objective: f64,
    /// The objective of the tuned values.
    pub objective: f64,
    /// The best objective after each evaluation (the convergence curve).
    pub history: Vec<f64>,
}

/// A knob's range and start, from the driver's model description.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    start: f64,
    min: f64,
    max: f64,
}

/// The knob values at search coordinates `x`, projected into their ranges.
fn project(knobs: &[Knob], bounds: &[Bounds], x: &[f64]) -> Vec<f64> {
    knobs
        .iter()
        .zip(bounds)
        .zip(x)
        .map(|((knob, b), &xi)| {
            let v = match knob.scale {
                Scale::Logarithmic => b.start * xi.exp(),
                Scale::Linear => b.start + xi,
            };
            v.clamp(b.min, b.max)
        })
        .collect()
}

/// The search space of one controller and the figures of each candidate.
#[derive(Clone)]
struct Search<'a> {
    closed_loop: &'a ClosedLoop,
    /// The runs on Dask, when the tuning runs there.
    remote: Option<&'a RemoteRuns>,
    tunable: &'a Tunable,
    bounds: Vec<Bounds>,
    options: &'a TuningOptions,
    /// Best objective after each evaluation.
    history: &'a Mutex<Vec<f64>>,
    /// The first candidate that failed to run.
    failures: &'a Mutex<Option<CalibrationError>>,
    step: &'a (dyn Fn() + Sync),
}

impl Search<'_> {
    fn values(&self, x: &[f64]) -> Vec<f64> {
        project(&self.tunable.knobs, &self.bounds, x)
    }

    fn setup(&self, values: &[f64]) -> DriverSetup {
        let mut setup = self.tunable.setup.clone();
        for (knob, &v) in self.tunable.knobs.iter().zip(values) {
            setup = setup.with(knob.name, ParameterValue::Real(v));
        }
        setup
    }

    /// The objective of `values`: the mean cost over the calibration cycles, run in parallel.
    fn objective(&self, values: &[f64]) -> Result<f64, CalibrationError> {
        let setup = self.setup(values);
        let rows = rows(self.closed_loop, self.remote, &self.options.spans, &setup)?;
        let costs: Vec<f64> = rows
            .iter()
            .enumerate()
            .map(|(index, row)| {
                let cap = self
                    .tunable
                    .reversal_caps_per_km
                    .as_ref()
                    .and_then(|caps| caps.get(index).copied());
                self.options.weights.cost(row, cap)
            })
            .collect();
        Ok(costs.iter().sum::<f64>() / costs.len().max(1) as f64)
    }
}

impl CostFunction for Search<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, x: &Self::Param) -> Result<Self::Output, ArgminError> {
        let cost = match self.objective(&self.values(x)) {
            Ok(cost) if cost.is_finite() => cost,
            Ok(_) => f64::MAX,
            Err(error @ CalibrationError::Dask(_)) => {
                // Not the candidate's fault: the search stops, and the calibration with it.
                let message = error.to_string();
                if let Ok(mut kept) = self.failures.lock() {
                    *kept = Some(error);
                }
                return Err(ArgminError::msg(message));
            }
            Err(error) => {
                // A candidate the vehicle or the driver fails on is a bad one; the first failure is kept
                // for the report should every candidate fail.
                if let Ok(mut kept) = self.failures.lock() {
                    kept.get_or_insert(error);
                }
                f64::MAX
            }
        };
        if let Ok(mut history) = self.history.lock() {
            let best = history.last().map_or(cost, |b: &f64| b.min(cost));
            history.push(best);
        }
        (self.step)();
        Ok(cost)
    }
}

/// The rows of `setup` on every span, in order: on Dask through `remote`, else here in parallel.
fn rows(
    closed_loop: &ClosedLoop,
    remote: Option<&RemoteRuns>,
    spans: &[CycleSpan],
    setup: &DriverSetup,
) -> Result<Vec<TableRow>, CalibrationError> {
    match remote {
        Some(remote) => remote.rows(setup),
        None => drive_table(closed_loop, std::slice::from_ref(setup), spans),
    }
}

/// The bridge to Dask for one search on `closed_loop`, when the tuning runs there.
fn remote_runs(
    closed_loop: &ClosedLoop,
    options: &TuningOptions,
) -> Result<Option<RemoteRuns>, CalibrationError> {
    let Some(target) = &options.dask else {
        return Ok(None);
    };
    let sources = closed_loop.sources.as_ref().ok_or_else(|| {
        CalibrationError::Options(format!(
            "{} cannot be run on Dask: the files a worker needs are not known",
            closed_loop.driver_name
        ))
    })?;
    RemoteRuns::start(target, sources, &options.spans).map(Some)
}

/// About the evaluations one controller's tuning takes, for a progress bar: the start, then per search (the
/// first and each restart) the simplex and two per iteration (a reflection and an expansion or contraction; a
/// shrink, rare, takes one per knob more).
pub fn evaluations(tunable: &Tunable, options: &TuningOptions) -> u64 {
    1 + (options.restarts + 1) * (tunable.knobs.len() as u64 + 1 + 2 * options.iterations)
}

/// Tunes every controller of `tunables` on the calibration cycles, in parallel; `step` is called after each
/// evaluation (the progress bar).
pub fn tune(
    closed_loop: &ClosedLoop,
    tunables: &[Tunable],
    options: &TuningOptions,
    step: &(dyn Fn() + Sync),
) -> Result<Vec<Tuned>, CalibrationError> {
    if options.spans.is_empty() {
        return Err(CalibrationError::Options(
            "no calibration cycle to tune the controllers on".into(),
        ));
    }
    tunables
        .par_iter()
        .map(|tunable| tune_one(closed_loop, tunable, options, step))
        .collect()
}

/// The reversal caps of `capped` on each calibration cycle: [`REVERSALS_CAP_OF_PID`] times what `reference`
/// (the tuned PID, with its tuned values) makes there.
pub fn reversal_caps(
    closed_loop: &ClosedLoop,
    reference: &Tunable,
    tuned: &Tuned,
    options: &TuningOptions,
) -> Result<Vec<f64>, CalibrationError> {
    let mut setup = reference.setup.clone();
    for (name, value) in &tuned.values {
        setup = setup.with(name, ParameterValue::Real(*value));
    }
    let remote = remote_runs(closed_loop, options)?;
    let rows = rows(closed_loop, remote.as_ref(), &options.spans, &setup)?;
    Ok(rows
        .iter()
        .map(|row| REVERSALS_CAP_OF_PID * row.reversals_per_km.unwrap_or(0.0))
        .collect())
}

fn bounds(closed_loop: &ClosedLoop, knob: &Knob) -> Result<Bounds, CalibrationError> {
    let description = closed_loop.driver.model_description();
    let refused = |what: &str| {
        CalibrationError::Options(format!(
            "the driver's `{}` cannot be tuned: {what}",
            knob.name
        ))
    };
    let variable = description
        .variable(knob.name)
        .ok_or_else(|| refused("the driver has no such parameter"))?;
    let VariableKind::Real(real) = &variable.kind else {
        return Err(refused("it is not a Real"));
    };
    let start = real.start.ok_or_else(|| refused("it has no start value"))?;
    let (min, max) = (real.min.unwrap_or(f64::MIN), real.max.unwrap_or(f64::MAX));
    if knob.scale == Scale::Logarithmic && start <= 0.0 {
        return Err(refused(
            "a gain searched by its factor needs a positive start",
        ));
    }
    Ok(Bounds {
        start,
        // A gain never reaches 0 by factors: keep the floor above it.
        min: if knob.scale == Scale::Logarithmic {
            min.max(start * 1e-3)
        } else {
            min
        },
        max,
    })
}

/// The starting simplex around `centre`: one vertex per knob, a factor of 2 on a gain, a fifth of the range
/// (at most 1) on a lead.
fn simplex_around(centre: &[f64], knobs: &[Knob], bounds: &[Bounds]) -> Vec<Vec<f64>> {
    let mut simplex = vec![centre.to_vec()];
    for (i, knob) in knobs.iter().enumerate() {
        let mut vertex = centre.to_vec();
        vertex[i] += match knob.scale {
            Scale::Logarithmic => std::f64::consts::LN_2,
            Scale::Linear => 0.2 * (bounds[i].max - bounds[i].min).min(1.0),
        };
        simplex.push(vertex);
    }
    simplex
}

/// Nelder-Mead from `start` (a point and its cost), then `restarts` more searches, each from the best point so
/// far with a fresh simplex of the first one's size (`simplex` builds it around a centre): the best point and
/// its cost, the start's when nothing beats it. A simplex that has shrunk onto a ridge or a step of the
/// objective (pedal counts are whole numbers) stops there; a fresh one of the full size can still leave it.
fn restarted_nelder_mead<C>(
    cost: &C,
    start: (Vec<f64>, f64),
    simplex: impl Fn(&[f64]) -> Vec<Vec<f64>>,
    iterations: u64,
    restarts: u64,
) -> Result<(Vec<f64>, f64), ArgminError>
where
    C: CostFunction<Param = Vec<f64>, Output = f64> + Clone,
{
    let (mut x, mut objective) = start;
    for _ in 0..=restarts {
        let solver = NelderMead::new(simplex(&x)).with_sd_tolerance(1e-4)?;
        let result = Executor::new(cost.clone(), solver)
            .configure(|state| state.max_iters(iterations))
            .run()?;
        let best_cost = result.state().get_best_cost();
        if best_cost < objective {
            if let Some(best_x) = result.state().get_best_param() {
                x = best_x.clone();
                objective = best_cost;
            }
        }
    }
    Ok((x, objective))
}

fn tune_one(
    closed_loop: &ClosedLoop,
    tunable: &Tunable,
    options: &TuningOptions,
    step: &(dyn Fn() + Sync),
) -> Result<Tuned, CalibrationError> {
    let bounds: Vec<Bounds> = tunable
        .knobs
        .iter()
        .map(|knob| bounds(closed_loop, knob))
        .collect::<Result<_, _>>()?;
    let history = Mutex::new(Vec::new());
    let failures = Mutex::new(None);
    let remote = remote_runs(closed_loop, options)?;
    let search = Search {
        closed_loop,
        remote: remote.as_ref(),
        tunable,
        bounds: bounds.clone(),
        options,
        history: &history,
        failures: &failures,
        step,
    };
    let origin = vec![0.0; tunable.knobs.len()];
    // The start is evaluated first: the tuned values are kept only if they beat it.
    let start_objective = search.objective(&search.values(&origin))?;
    let failed = |e: ArgminError| {
        CalibrationError::Options(format!(
            "the tuning of {} did not run: {e}",
            tunable.setup.name
        ))
    };
    let simplex = |centre: &[f64]| simplex_around(centre, &tunable.knobs, &bounds);
    let searched = restarted_nelder_mead(
        &search,
        (origin, start_objective),
        simplex,
        options.iterations,
        options.restarts,
    );
    let (x, objective) = match searched {
        Ok(best) => best,
        Err(error) => {
            // A lost cluster stops the search with its own message.
            return Err(
                match failures.lock().ok().and_then(|mut kept| kept.take()) {
                    Some(dask @ CalibrationError::Dask(_)) => dask,
                    _ => failed(error),
                },
            );
        }
    };
    if objective == f64::MAX {
        let kept = failures.lock().ok().and_then(|mut kept| kept.take());
        return Err(kept.unwrap_or_else(|| {
            CalibrationError::NotIdentifiable(format!(
                "no setting of {} drives the calibration cycles",
                tunable.setup.name
            ))
        }));
    }
    let names = tunable.knobs.iter().map(|k| k.name.to_string());
    Ok(Tuned {
        controller: tunable.setup.name.clone(),
        values: names
            .clone()
            .zip(project(&tunable.knobs, &bounds, &x))
            .collect(),
        start_values: names.zip(bounds.iter().map(|b| b.start)).collect(),
        start_objective,
        objective,
        history: history.into_inner().unwrap_or_default(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(rmsse: f64, iwr: f64, reversals: f64, pumping: usize, violations: usize) -> TableRow {
        TableRow {
            cycle: "c".into(),
            controller: "pid".into(),
            rmsse_kmh: rmsse,
            iwr_pct: Some(iwr),
            band_violations: violations,
            reversals_per_km: Some(reversals),
            accelerator_pumping: pumping,
            wall_time_s: 0.0,
        }
    }

    #[test]
    fn the_objective_charges_only_what_is_beyond_a_persons_figures() {
        let w = ObjectiveWeights::default();
        // Within the free allowances only the RMSSE counts.
        assert_eq!(w.cost(&row(0.5, -2.0, 60.0, 4, 0), None), 0.5);
        // 3 % of IWR beyond the free 2 %, 40 reversals/km beyond 60, 6 pumps beyond 4, two violations.
        let cost = w.cost(&row(0.5, 5.0, 100.0, 10, 2), None);
        let want = 0.5 + 0.05 * 3.0 + 0.003 * 40.0 + 0.02 * 6.0 + 0.05 * 2.0;
        assert!((cost - want).abs() < 1e-12, "{cost} vs {want}");
        // A cap of 90 reversals/km charges the 10 beyond it on top; a cap above them charges nothing more.
        let capped = w.cost(&row(0.5, 5.0, 100.0, 10, 2), Some(90.0));
        assert!((capped - want - 0.03 * 10.0).abs() < 1e-12, "{capped}");
        assert_eq!(w.cost(&row(0.5, 5.0, 100.0, 10, 2), Some(120.0)), cost);
    }

    #[test]
    fn knobs_are_searched_by_factors_or_offsets_and_kept_within_their_ranges() {
        let knobs = [
            log("gain"),
            Knob {
                name: "lead",
                scale: Scale::Linear,
            },
        ];
        let bounds = [
            Bounds {
                start: 40.0,
                min: 0.04,
                max: 1000.0,
            },
            Bounds {
                start: 0.1,
                min: 0.0,
                max: 1.0,
            },
        ];
        let at = project(&knobs, &bounds, &[std::f64::consts::LN_2, 0.2]);
        assert!(
            (at[0] - 80.0).abs() < 1e-9 && (at[1] - 0.3).abs() < 1e-12,
            "{at:?}"
        );
        assert_eq!(project(&knobs, &bounds, &[10.0, -5.0]), vec![1000.0, 0.0]);
    }

    #[test]
    fn every_tuned_controller_names_knobs_of_its_own() {
        let tunables = tunables();
        let names: Vec<&str> = tunables.iter().map(|t| t.setup.name.as_str()).collect();
        assert_eq!(names, ["pid", "pi_ff_human", "mpc"]);
        assert!(tunables[0].knobs.iter().all(|k| k.name.contains("_k")));
        assert!(tunables[1].knobs.iter().all(|k| k.name.starts_with("pi_")));
        assert!(tunables[2].knobs.iter().all(|k| k.name.starts_with("mpc_")));
    }

    /// Rosenbrock's valley: a search of few iterations stops on the way down it.
    #[derive(Clone)]
    struct Valley;

    impl CostFunction for Valley {
        type Param = Vec<f64>;
        type Output = f64;

        fn cost(&self, x: &Self::Param) -> Result<f64, ArgminError> {
            Ok((1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2))
        }
    }

    fn unit_simplex(centre: &[f64]) -> Vec<Vec<f64>> {
        let mut simplex = vec![centre.to_vec()];
        for i in 0..centre.len() {
            let mut vertex = centre.to_vec();
            vertex[i] += 0.5;
            simplex.push(vertex);
        }
        simplex
    }

    #[test]
    fn a_restart_goes_on_from_the_best_point_and_never_loses_it() {
        let start = (vec![-1.2, 1.0], Valley.cost(&vec![-1.2, 1.0]).unwrap());
        let search = |restarts| {
            restarted_nelder_mead(&Valley, start.clone(), unit_simplex, 15, restarts).unwrap()
        };
        let (_, once) = search(0);
        let (_, twice) = search(1);
        let (best, thrice) = search(2);
        assert!(once < start.1, "one search: {once} from {}", start.1);
        assert!(
            twice < once && thrice < twice,
            "{once} -> {twice} -> {thrice}"
        );
        assert_eq!(Valley.cost(&best).unwrap(), thrice);
    }

    #[test]
    fn the_start_is_kept_when_no_search_beats_it() {
        let minimum = (vec![1.0, 1.0], 0.0);
        let (x, cost) = restarted_nelder_mead(&Valley, minimum, unit_simplex, 10, 2).unwrap();
        assert_eq!((x, cost), (vec![1.0, 1.0], 0.0));
    }
}
