//! The experiments, as the thesis ran them on its rig (section 3.1.3: pedal steps, then brake steps to a stop)
//! and more: a probe first, then everything else designed from what the probe found, run in parallel.
//!
//! 1. **Probe**: full accelerator from rest until the speed settles (or reaches [`SPEED_CAP_MPS`]), then a
//!    coast-down with both pedals released until the speed has fallen to a tenth, then a stop. It gives the
//!    top speed, the full-load acceleration over speed, the gears used at full load and where, and the
//!    coasting deceleration. A vehicle whose speed never changes, or that barely moves at full accelerator, is
//!    refused here.
//! 2. **Launches** at several accelerator levels, each until the speed settles, then brake steps to a stop.
//! 3. **Gas steps at speed**: for target speeds at the middle of every gear's full-load speed range and
//!    spread over the speed range, the vehicle is driven to the target, the accelerator is stepped around the
//!    level that would hold it there (from the probe's full-load and coasting figures), released, and the brake
//!    stepped to a stop.
//! 4. **Coast-down** (validation): from three quarters of the top speed.
//!
//! Every phase ends on a condition the vehicle meets in its own time (a speed reached, the speed settled, the
//! vehicle standing, the speed moved by a share of the target): nothing is tuned to one vehicle. Experiments
//! alternate between the estimation and the validation sets, so the fits are measured on data the model has
//! not seen.

use rayon::prelude::*;
use serde::Serialize;

use crate::interface::Interface;
use crate::program::{Phase, PhaseProgram, Until};
use crate::rig::{Record, Rig};
use crate::stats::{derivative, median};
use crate::CalibrationError;

/// Highest speed an experiment drives to \[m/s\]: 133 km/h, a little above the fastest drive cycle (WLTC class
/// 3b, 131 km/h); a faster vehicle is not driven faster in calibration.
pub const SPEED_CAP_MPS: f64 = 37.0;
/// Longest full-accelerator phase of the probe \[s\].
const PROBE_FULL_GAS_MAX_S: f64 = 1800.0;
/// Longest coast-down \[s\].
const COAST_MAX_S: f64 = 1800.0;
/// Brake that holds the vehicle at the start and at the end of every experiment \[%\].
const HOLD_BRAKE_PCT: f64 = 30.0;
/// Below this top speed at full accelerator the vehicle does not respond enough to identify \[m/s\].
const MIN_TOP_SPEED_MPS: f64 = 1.0;

/// Which set an experiment belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Role {
    /// Used to estimate the model and the vehicle figures.
    Estimation,
    /// Used only to measure the fits.
    Validation,
}

/// What an experiment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Full-accelerator launch and coast-down.
    Probe,
    /// A launch at a part accelerator level.
    Launch,
    /// Accelerator steps at a speed.
    GasSteps,
    /// A coast-down.
    CoastDown,
}

impl Kind {
    /// In words, for tables.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Probe => "full-accelerator launch and coast-down",
            Self::Launch => "launch at a part accelerator",
            Self::GasSteps => "accelerator steps at a speed",
            Self::CoastDown => "coast-down",
        }
    }
}

/// An experiment before it runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// Its name.
    pub name: String,
    /// What it is.
    pub kind: Kind,
    /// Its set.
    pub role: Role,
    /// The pedal program.
    pub phases: Vec<Phase>,
}

impl Design {
    /// The longest the program can run \[s\] (the sum of its phases' longest times, and a margin).
    pub fn limit_s(&self) -> f64 {
        self.phases.iter().map(|p| p.max_s).sum::<f64>() + 1.0
    }
}

/// An experiment that ran.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Experiment {
    /// What it is.
    pub kind: Kind,
    /// Its set.
    pub role: Role,
    /// What was recorded.
    pub record: Record,
}

/// The start of every experiment: the brake held a second (a vehicle that creeps stands still).
fn start() -> Phase {
    Phase::new("start", 0.0, HOLD_BRAKE_PCT, Vec::new(), 1.0)
}

/// The phases that bring the vehicle to a stop: a release, the brake steps of `levels_pct` (each until the
/// speed has fallen by a quarter, the last until it stands) and the brake held at rest.
fn brake_to_stop(levels_pct: &[f64], step_max_s: f64) -> Vec<Phase> {
    let mut phases = vec![Phase::new(
        "release",
        0.0,
        0.0,
        vec![Until::SpeedFallenTo(0.95), Until::Standing(0.0)],
        4.0,
    )
    .at_least(1.0)];
    for (i, &level) in levels_pct.iter().enumerate() {
        let last = i + 1 == levels_pct.len();
        let until = if last {
            vec![Until::Standing(1.0)]
        } else {
            vec![Until::SpeedFallenTo(0.75), Until::Standing(0.0)]
        };
        let max_s = if last { 4.0 * step_max_s } else { step_max_s };
        phases.push(Phase::new(
            format!("brake {level} %"),
            0.0,
            level,
            until,
            max_s,
        ));
    }
    phases.push(Phase::new(
        "stop",
        0.0,
        HOLD_BRAKE_PCT,
        vec![Until::Standing(1.0)],
        120.0,
    ));
    phases
}

/// Label of the probe's full-accelerator phase.
pub const FULL_GAS: &str = "full accelerator";
/// Label of a coast-down phase.
pub const COAST: &str = "coast";

/// The probe: full accelerator until settled, coast-down, stop.
pub fn probe() -> Design {
    let mut phases = vec![
        start(),
        Phase::new(
            FULL_GAS,
            100.0,
            0.0,
            vec![
                Until::Settled {
                    window_s: 10.0,
                    fraction: 0.03,
                    floor_mps2: 0.002,
                },
                Until::SpeedAtLeast(SPEED_CAP_MPS),
            ],
            PROBE_FULL_GAS_MAX_S,
        )
        .at_least(20.0),
        coast(),
    ];
    phases.extend(brake_to_stop(&[HOLD_BRAKE_PCT], 60.0));
    Design {
        name: "probe: full accelerator, coast-down".into(),
        kind: Kind::Probe,
        role: Role::Estimation,
        phases,
    }
}

/// A coast-down: both pedals released until the speed has fallen to a tenth or stops changing.
fn coast() -> Phase {
    Phase::new(
        COAST,
        0.0,
        0.0,
        vec![
            Until::SpeedFallenTo(0.1),
            Until::Settled {
                window_s: 10.0,
                fraction: 0.0,
                floor_mps2: 0.002,
            },
        ],
        COAST_MAX_S,
    )
    .at_least(5.0)
}

/// What the probe found, from which the other experiments are designed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProbeFindings {
    /// Highest speed at full accelerator \[m/s\].
    pub top_speed_mps: f64,
    /// How long the full-accelerator phase lasted \[s\].
    pub full_gas_s: f64,
    /// Full-accelerator acceleration over speed: (speed \[m/s\], acceleration \[m/s²\]) by speed bins.
    pub full_gas_acceleration: Vec<(f64, f64)>,
    /// Coasting deceleration over speed (positive): (speed, deceleration) by speed bins.
    pub coast_deceleration: Vec<(f64, f64)>,
    /// Per gear seen at full accelerator: (gear, lowest speed, highest speed) \[m/s\].
    pub gear_bands: Vec<(i32, f64, f64)>,
    /// (time from the start of full accelerator \[s\], speed \[m/s\]), the speed rising.
    pub time_to_speed: Vec<(f64, f64)>,
}

/// Number of speed bins of the probe's curves.
const BINS: usize = 24;

/// The median of `values` in each of [`BINS`] speed bins up to `top_mps`: (bin centre, median).
fn binned(speeds: &[f64], values: &[f64], top_mps: f64) -> Vec<(f64, f64)> {
    let width = top_mps / BINS as f64;
    (0..BINS)
        .filter_map(|b| {
            let lo = b as f64 * width;
            let hi = lo + width;
            let inside: Vec<f64> = speeds
                .iter()
                .zip(values)
                .filter(|(v, _)| **v >= lo && **v < hi)
                .map(|(_, a)| *a)
                .collect();
            (inside.len() >= 3).then(|| (lo + 0.5 * width, median(&inside).unwrap_or(0.0)))
        })
        .collect()
}

/// Linear interpolation in a table of (x, y), held at the ends; `default` for an empty table.
pub fn interpolate(table: &[(f64, f64)], x: f64, default: f64) -> f64 {
    match table {
        [] => default,
        [only] => only.1,
        _ => {
            if x <= table[0].0 {
                return table[0].1;
            }
            for pair in table.windows(2) {
                let ((x0, y0), (x1, y1)) = (pair[0], pair[1]);
                if x <= x1 {
                    return y0 + (y1 - y0) * (x - x0) / (x1 - x0).max(f64::MIN_POSITIVE);
                }
            }
            table[table.len() - 1].1
        }
    }
}

/// Reads the probe; refuses a vehicle whose speed, gear or engine speed never moves, or that does not
/// respond to the accelerator.
pub fn probe_findings(
    interface: &Interface,
    record: &Record,
) -> Result<ProbeFindings, CalibrationError> {
    let full = record.phase(FULL_GAS).unwrap_or(0..0);
    let speeds = &record.speed_mps;
    let first = speeds.first().copied().unwrap_or(0.0);
    if speeds.iter().all(|&v| v == first) {
        return Err(CalibrationError::NeverMoves {
            variable: interface.speed.variable.clone(),
            message: format!(
                "never changes: it stays at {first} m/s through {:.0} s of full accelerator (`{}`) and a \
                 coast-down; is it the vehicle's speed?",
                full.len() as f64 * record.sample_time_s,
                interface.accelerator.variable
            ),
        });
    }
    let top_speed_mps = speeds[full.clone()].iter().copied().fold(0.0, f64::max);
    if top_speed_mps < MIN_TOP_SPEED_MPS {
        return Err(CalibrationError::NotIdentifiable(format!(
            "no response to the accelerator: {:.0} s of full accelerator (`{}` = {}) move the vehicle to {:.2} \
             km/h only",
            full.len() as f64 * record.sample_time_s,
            interface.accelerator.variable,
            interface.accelerator.from_working(100.0),
            top_speed_mps * 3.6
        )));
    }
    if let (Some(gear), Some(connected)) = (&record.gear, &interface.gear) {
        let g0 = gear.first().copied().unwrap_or(0);
        if gear.iter().all(|&g| g == g0) {
            return Err(CalibrationError::NeverMoves {
                variable: connected.variable.clone(),
                message: format!(
                    "never changes: it stays at {g0} from rest to {:.0} km/h at full accelerator and back; if the \
                     vehicle has one gear, leave the gear unconnected (`gear = {{ connected = false }}`)",
                    top_speed_mps * 3.6
                ),
            });
        }
    }
    if let (Some(engine), Some(connected)) = (&record.engine_speed_rpm, &interface.engine_speed) {
        let e0 = engine.first().copied().unwrap_or(0.0);
        if engine.iter().all(|&e| e == e0) {
            return Err(CalibrationError::NeverMoves {
                variable: connected.variable.clone(),
                message: format!(
                    "never changes: it stays at {e0} rpm from rest to {:.0} km/h; is it the engine or motor speed? \
                     Else leave it unconnected (`engine_speed = {{ connected = false }}`)",
                    top_speed_mps * 3.6
                ),
            });
        }
    }
    let ts = record.sample_time_s;
    let half = ((0.5 / ts).round() as usize).max(1);
    let rate = derivative(speeds, ts, half);
    let full_speeds = &speeds[full.clone()];
    let full_rates = &rate[full.clone()];
    let full_gas_acceleration = binned(full_speeds, full_rates, top_speed_mps * 1.0001);
    let coast = record.phase(COAST).unwrap_or(0..0);
    let coast_deceleration = binned(
        &speeds[coast.clone()],
        &rate[coast.clone()].iter().map(|a| -a).collect::<Vec<_>>(),
        top_speed_mps * 1.0001,
    );
    let mut gear_bands: Vec<(i32, f64, f64)> = Vec::new();
    if let Some(gear) = &record.gear {
        for k in full.clone() {
            let g = gear[k];
            if g <= 0 {
                continue;
            }
            match gear_bands.iter_mut().find(|b| b.0 == g) {
                Some(band) => {
                    band.1 = band.1.min(speeds[k]);
                    band.2 = band.2.max(speeds[k]);
                }
                None => gear_bands.push((g, speeds[k], speeds[k])),
            }
        }
        gear_bands.sort_by_key(|b| b.0);
    }
    let mut time_to_speed = Vec::new();
    let mut highest = f64::NEG_INFINITY;
    for (i, k) in full.clone().enumerate() {
        if speeds[k] > highest {
            highest = speeds[k];
            time_to_speed.push((i as f64 * ts, speeds[k]));
        }
    }
    Ok(ProbeFindings {
        top_speed_mps,
        full_gas_s: full.len() as f64 * ts,
        full_gas_acceleration,
        coast_deceleration,
        gear_bands,
        time_to_speed,
    })
}

impl ProbeFindings {
    /// Full-accelerator acceleration at `speed_mps` \[m/s²\].
    pub fn full_acceleration(&self, speed_mps: f64) -> f64 {
        interpolate(&self.full_gas_acceleration, speed_mps, 0.0)
    }

    /// Coasting deceleration at `speed_mps` \[m/s², positive\].
    pub fn coast_deceleration(&self, speed_mps: f64) -> f64 {
        interpolate(&self.coast_deceleration, speed_mps, 0.0).max(0.0)
    }

    /// Time full accelerator takes from rest to `speed_mps` \[s\] (the whole phase when never reached).
    pub fn time_to(&self, speed_mps: f64) -> f64 {
        self.time_to_speed
            .iter()
            .find(|(_, v)| *v >= speed_mps)
            .map_or(self.full_gas_s, |(t, _)| *t)
    }

    /// The accelerator that would hold `speed_mps` on the flat \[%\]: the pedal taken as linear between
    /// coasting and full load.
    pub fn holding_gas_pct(&self, speed_mps: f64) -> f64 {
        let coast = self.coast_deceleration(speed_mps);
        let full = self.full_acceleration(speed_mps).max(0.0);
        if coast + full <= 0.0 {
            return 20.0;
        }
        (100.0 * coast / (coast + full)).clamp(3.0, 90.0)
    }

    /// The target speeds of the gas-step experiments: the middle of every gear's full-load speed range and a
    /// spread over the speed range, no two closer than a twentieth of the top speed.
    pub fn step_targets(&self) -> Vec<f64> {
        let top = self.top_speed_mps.min(SPEED_CAP_MPS);
        let mut targets: Vec<f64> = self
            .gear_bands
            .iter()
            .filter(|(_, lo, hi)| hi - lo > 0.04 * top)
            .map(|(_, lo, hi)| 0.5 * (lo + hi))
            .collect();
        targets.extend([0.12, 0.25, 0.4, 0.55, 0.7, 0.85].iter().map(|f| f * top));
        targets.retain(|v| *v >= 1.0 && *v <= 0.95 * top);
        targets.sort_by(f64::total_cmp);
        let mut kept: Vec<f64> = Vec::new();
        for v in targets {
            if kept.last().is_none_or(|last| v - last >= 0.05 * top) {
                kept.push(v);
            }
        }
        kept
    }
}

/// Brake step patterns [%]: estimation and validation take turns through them.
const ESTIMATION_BRAKES: [[f64; 3]; 4] = [
    [8.0, 20.0, 35.0],
    [15.0, 5.0, 28.0],
    [25.0, 10.0, 40.0],
    [4.0, 30.0, 15.0],
];
const VALIDATION_BRAKES: [[f64; 3]; 3] = [[12.0, 25.0, 6.0], [5.0, 18.0, 38.0], [20.0, 10.0, 30.0]];

/// Accelerator levels of the launches [%].
const ESTIMATION_LAUNCHES: [f64; 3] = [20.0, 50.0, 80.0];
const VALIDATION_LAUNCHES: [f64; 2] = [35.0, 65.0];

/// Every experiment after the probe, designed from its findings.
pub fn designs(findings: &ProbeFindings) -> Vec<Design> {
    let mut out = Vec::new();
    let brakes = |role: Role, i: usize| match role {
        Role::Estimation => ESTIMATION_BRAKES[i % ESTIMATION_BRAKES.len()].to_vec(),
        Role::Validation => VALIDATION_BRAKES[i % VALIDATION_BRAKES.len()].to_vec(),
    };
    // A brake step lasts until a quarter of the speed is gone; from the top speed at a tenth of full braking
    // (about 0.5 m/s²) that is this long.
    let brake_step_max_s = (0.25 * findings.top_speed_mps / 0.5).clamp(5.0, 60.0);
    let launch_max_s = (3.0 * findings.full_gas_s + 60.0).min(PROBE_FULL_GAS_MAX_S);
    let launches = ESTIMATION_LAUNCHES
        .iter()
        .map(|&g| (g, Role::Estimation))
        .chain(VALIDATION_LAUNCHES.iter().map(|&g| (g, Role::Validation)));
    for (i, (gas, role)) in launches.enumerate() {
        let mut phases = vec![
            start(),
            Phase::new(
                "launch",
                gas,
                0.0,
                vec![
                    Until::Settled {
                        window_s: 10.0,
                        fraction: 0.03,
                        floor_mps2: 0.002,
                    },
                    Until::SpeedAtLeast(SPEED_CAP_MPS),
                ],
                launch_max_s,
            )
            .at_least(20.0),
        ];
        phases.extend(brake_to_stop(&brakes(role, i), brake_step_max_s));
        out.push(Design {
            name: format!("launch at {gas} % accelerator"),
            kind: Kind::Launch,
            role,
            phases,
        });
    }
    for (i, target) in findings.step_targets().into_iter().enumerate() {
        let role = if i % 2 == 0 {
            Role::Estimation
        } else {
            Role::Validation
        };
        let hold = findings.holding_gas_pct(target);
        let up = 100.0 - hold;
        let levels = match (role, (i / 2) % 2) {
            (Role::Estimation, 0) => [hold + 0.45 * up, 0.35 * hold, hold + 0.2 * up, hold],
            (Role::Estimation, _) => [0.5 * hold, hold + 0.6 * up, 0.2 * hold, hold + 0.3 * up],
            (Role::Validation, 0) => [hold + 0.3 * up, 0.6 * hold, 100.0, 0.25 * hold],
            (Role::Validation, _) => [0.3 * hold, hold + 0.5 * up, hold, 0.6 * hold],
        };
        // A level lasts until the speed has moved by a tenth of the target, or six times as long as full
        // accelerator takes to add that much at this speed.
        let full = findings.full_acceleration(target).max(0.02);
        let level_max_s = (6.0 * 0.1 * target / full).clamp(3.0, 40.0);
        let approach_gas = if role == Role::Estimation {
            100.0
        } else {
            75.0
        };
        let approach_max_s = (3.0 * findings.time_to(target) + 30.0).min(PROBE_FULL_GAS_MAX_S);
        let mut phases = vec![
            start(),
            Phase::new(
                "approach",
                approach_gas,
                0.0,
                vec![Until::SpeedAtLeast(target)],
                approach_max_s,
            ),
        ];
        for level in levels {
            let level = (level * 10.0).round() / 10.0;
            phases.push(
                Phase::new(
                    format!("accelerator {level} %"),
                    level,
                    0.0,
                    vec![Until::SpeedChangedBy(0.1 * target)],
                    level_max_s,
                )
                .at_least(1.0),
            );
        }
        phases.extend(brake_to_stop(&brakes(role, i / 2 + 1), brake_step_max_s));
        out.push(Design {
            name: format!("accelerator steps at {:.0} km/h", target * 3.6),
            kind: Kind::GasSteps,
            role,
            phases,
        });
    }
    let coast_from = 0.75 * findings.top_speed_mps.min(SPEED_CAP_MPS);
    let mut phases = vec![
        start(),
        Phase::new(
            "approach",
            100.0,
            0.0,
            vec![Until::SpeedAtLeast(coast_from)],
            (3.0 * findings.time_to(coast_from) + 30.0).min(PROBE_FULL_GAS_MAX_S),
        ),
        coast(),
    ];
    phases.extend(brake_to_stop(&[HOLD_BRAKE_PCT], 60.0));
    out.push(Design {
        name: format!("coast-down from {:.0} km/h", coast_from * 3.6),
        kind: Kind::CoastDown,
        role: Role::Validation,
        phases,
    });
    out
}

/// Runs `design` on `rig`.
pub fn run(rig: &Rig, design: &Design) -> Result<Experiment, CalibrationError> {
    let program = PhaseProgram::new(design.phases.clone(), rig.sample_time_s);
    let record = rig.run(&design.name, program, design.limit_s())?;
    Ok(Experiment {
        kind: design.kind,
        role: design.role,
        record,
    })
}

/// Runs every design, in parallel when the FMU allows more than one instance per process; `done` is called
/// after each. The first failure is returned (by design order).
pub fn run_all(
    rig: &Rig,
    designs: &[Design],
    done: &(dyn Fn(&str) + Sync),
) -> Result<Vec<Experiment>, CalibrationError> {
    let once_per_process = rig
        .fmu
        .model_description()
        .co_simulation
        .can_be_instantiated_only_once_per_process;
    let run_one = |design: &Design| {
        let result = run(rig, design);
        done(&design.name);
        result
    };
    let results: Vec<Result<Experiment, CalibrationError>> = if once_per_process {
        designs.iter().map(run_one).collect()
    } else {
        designs.par_iter().map(run_one).collect()
    };
    results.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn findings(top: f64, bands: Vec<(i32, f64, f64)>) -> ProbeFindings {
        ProbeFindings {
            top_speed_mps: top,
            full_gas_s: 60.0,
            full_gas_acceleration: vec![(0.0, 1.0), (top, 0.1)],
            coast_deceleration: vec![(0.0, 0.1), (top, 0.4)],
            gear_bands: bands,
            time_to_speed: vec![(0.0, 0.0), (60.0, top)],
        }
    }

    fn interface() -> Interface {
        let description = fmi_host::model_description::ModelDescription::parse(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Toy" guid="{toy}">
  <CoSimulation modelIdentifier="Toy"/>
  <ModelVariables>
    <ScalarVariable name="accelerator_pedal" valueReference="1" causality="input" variability="continuous"><Real unit="%" max="100" start="0"/></ScalarVariable>
    <ScalarVariable name="brake_pedal" valueReference="2" causality="input" variability="continuous"><Real unit="%" max="100" start="0"/></ScalarVariable>
    <ScalarVariable name="speed" valueReference="3" causality="output" variability="continuous" initial="exact"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="gear" valueReference="4" causality="output" variability="discrete" initial="exact"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#,
        )
        .unwrap();
        crate::interface::InterfaceMap::default()
            .resolve(&description)
            .unwrap()
    }

    /// A probe record: `speed(k)` over 400 samples, full accelerator from sample 10 to 300, gear `gear(k)`.
    fn probe_record(speed: impl Fn(usize) -> f64, gear: impl Fn(usize) -> i32) -> Record {
        let n = 400;
        Record {
            name: "probe".into(),
            sample_time_s: 0.1,
            gas_pct: (0..n)
                .map(|k| if (10..300).contains(&k) { 100.0 } else { 0.0 })
                .collect(),
            brake_pct: vec![0.0; n],
            speed_mps: (0..n).map(speed).collect(),
            gear: Some((0..n).map(gear).collect()),
            engine_speed_rpm: None,
            phases: vec![crate::program::PhaseMark {
                label: FULL_GAS.into(),
                start: 10,
                end: 300,
                condition_met: true,
            }],
        }
    }

    #[test]
    fn a_speed_that_never_changes_is_refused_naming_the_variable() {
        let e = probe_findings(
            &interface(),
            &probe_record(|_| 0.0, |k| 1 + (k / 100) as i32),
        )
        .unwrap_err();
        assert!(
            matches!(&e, CalibrationError::NeverMoves { variable, .. } if variable == "speed"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 2);
    }

    #[test]
    fn a_vehicle_that_barely_moves_at_full_accelerator_cannot_be_identified() {
        let e = probe_findings(
            &interface(),
            &probe_record(|k| (k as f64 * 1e-3).min(0.2), |k| 1 + (k / 100) as i32),
        )
        .unwrap_err();
        assert!(matches!(e, CalibrationError::NotIdentifiable(_)), "{e}");
        assert!(
            e.to_string().contains("no response to the accelerator"),
            "{e}"
        );
        assert_eq!(e.exit_code(), 3);
    }

    #[test]
    fn a_gear_that_never_changes_is_refused_naming_the_variable() {
        let e = probe_findings(
            &interface(),
            &probe_record(|k| (k as f64 * 0.1).min(25.0), |_| 3),
        )
        .unwrap_err();
        assert!(
            matches!(&e, CalibrationError::NeverMoves { variable, .. } if variable == "gear"),
            "{e}"
        );
        let f = probe_findings(
            &interface(),
            &probe_record(|k| (k as f64 * 0.1).min(25.0), |k| 1 + (k / 100) as i32),
        )
        .unwrap();
        assert!((f.top_speed_mps - 25.0).abs() < 1e-9);
        assert_eq!(f.gear_bands.len(), 3);
    }

    #[test]
    fn step_targets_cover_every_gear_band_and_keep_apart() {
        let f = findings(
            30.0,
            vec![
                (1, 0.0, 4.0),
                (2, 4.0, 9.0),
                (3, 9.0, 16.0),
                (4, 16.0, 30.0),
            ],
        );
        let targets = f.step_targets();
        for (_, lo, hi) in &f.gear_bands {
            assert!(
                targets.iter().any(|v| v >= lo && v <= hi),
                "no target in {lo}..{hi}: {targets:?}"
            );
        }
        for pair in targets.windows(2) {
            assert!(pair[1] - pair[0] >= 0.05 * 30.0 - 1e-12, "{targets:?}");
        }
        assert!(targets.iter().all(|v| *v <= 0.95 * 30.0));
    }

    #[test]
    fn the_holding_accelerator_balances_coasting_against_full_load() {
        let f = findings(30.0, Vec::new());
        // At 30 m/s: coasting 0.4, full 0.1 m/s² -> 80 %.
        assert!((f.holding_gas_pct(30.0) - 80.0).abs() < 1e-9);
        assert!(f.holding_gas_pct(0.0) < 10.0);
    }

    #[test]
    fn estimation_and_validation_both_get_launches_steps_and_stops() {
        let f = findings(25.0, vec![(1, 0.0, 8.0), (2, 8.0, 25.0)]);
        let designs = designs(&f);
        for role in [Role::Estimation, Role::Validation] {
            for kind in [Kind::Launch, Kind::GasSteps] {
                assert!(
                    designs.iter().any(|d| d.role == role && d.kind == kind),
                    "{role:?} has no {kind:?}"
                );
            }
        }
        for d in &designs {
            assert_eq!(
                d.phases.last().map(|p| p.label.as_str()),
                Some("stop"),
                "{}",
                d.name
            );
        }
    }

    #[test]
    fn a_slower_vehicle_gets_longer_accelerator_steps() {
        let mut fast = findings(30.0, Vec::new());
        fast.full_gas_acceleration = vec![(0.0, 3.0), (30.0, 1.0)];
        let mut slow = findings(30.0, Vec::new());
        slow.full_gas_acceleration = vec![(0.0, 0.3), (30.0, 0.1)];
        let longest = |f: &ProbeFindings| {
            designs(f)
                .iter()
                .filter(|d| d.kind == Kind::GasSteps)
                .flat_map(|d| {
                    d.phases
                        .iter()
                        .filter(|p| p.label.starts_with("accelerator"))
                })
                .map(|p| p.max_s)
                .fold(0.0, f64::max)
        };
        assert!(longest(&slow) > longest(&fast));
    }
}
