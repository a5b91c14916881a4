//! The calibrated driver, after the identification: the controllers tuned on the calibration cycles, the
//! MPC's prediction model chosen by how the MPC drives with each, the calibrated `Driver.fmu` written, and the
//! copy compared with the shipped driver on the held-out cycles.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use fmi_host::fmu::{Fmu, FmuArchive};
use serde::Serialize;

use crate::calibrated_driver::{calibrated_driver, CalibratedDriver};
use crate::closed_loop::ClosedLoop;
use crate::interface::InterfaceMap;
use crate::remote::LoopSources;
use crate::{holdout, tuning, CalibrateOptions, Calibration, CalibrationError, Progress};

/// The model the calibrated MPC predicts with: the one whose tuned MPC drives the calibration cycles better.
/// The structured model fits the experiments better; the ARX (`fmu-tools identify`'s structure) can still be
/// the better predictor for the MPC in closed loop, as on the reference truck, whose shipped MPC was tuned on it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MpcModel {
    /// `model.json`, the structured model.
    Structured,
    /// The ARX model of the fit table.
    Arx,
}

impl MpcModel {
    /// How the report names it.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Structured => "the structured model (model.json)",
            Self::Arx => "the ARX model of `fmu-tools identify`'s structure",
        }
    }
}

/// Runs the driver stage for the packaged `driver`, filling `calibration`'s copy, tuning and comparison.
pub fn run(
    driver: &Path,
    options: &CalibrateOptions,
    calibration: &mut Calibration,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<(), CalibrationError> {
    let mut copy = calibrated_driver(driver, &calibration.driver_calibration())?;
    // Loaded once for every closed loop (an `Fmu` is shared, not copied, between runs).
    let vehicle = FmuArchive::open(&options.fmu)
        .and_then(FmuArchive::load)
        .map_err(|e| CalibrationError::Fmu(e.to_string()))?;
    if let Some(tuning) = &options.tuning {
        let started = Instant::now();
        tune(
            driver,
            &vehicle,
            options,
            tuning,
            calibration,
            &copy,
            progress,
        )?;
        copy = calibrated_driver(driver, &calibration.driver_calibration())?;
        let seconds = started.elapsed().as_secs_f64();
        progress(Progress::Done(seconds));
        let where_ = tuning.dask.as_ref().map_or_else(
            || "this machine's cores".to_string(),
            |target| format!("the Dask cluster at {}", target.address),
        );
        calibration.timings.push((
            format!("tuning (every controller in parallel, on {where_})"),
            seconds,
        ));
    }
    if !options.holdout.is_empty() {
        let started = Instant::now();
        progress(Progress::Stage {
            name: "held-out cycles",
            steps: 1,
        });
        calibration.before_after = Some(holdout::before_after(
            driver,
            &copy.fmu,
            &vehicle,
            &calibration.interface,
            &options.holdout,
        )?);
        progress(Progress::Step("shipped and calibrated driver"));
        let seconds = started.elapsed().as_secs_f64();
        progress(Progress::Done(seconds));
        calibration
            .timings
            .push(("held-out cycles".into(), seconds));
    }
    calibration.calibrated_driver = Some(copy);
    Ok(())
}

/// Tunes the PID and the PI + FF on the copy with the structured model, then the MPC, its reversals capped
/// at [`tuning::REVERSALS_CAP_OF_PID`] times the tuned PID's on each cycle, on that copy and on one with the
/// ARX model, in parallel; keeps the MPC of the lower objective and its model.
fn tune(
    driver: &Path,
    vehicle: &Fmu,
    options: &CalibrateOptions,
    tuning: &tuning::TuningOptions,
    calibration: &mut Calibration,
    copy: &CalibratedDriver,
    progress: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<(), CalibrationError> {
    let (mut mpc, others): (Vec<tuning::Tunable>, Vec<tuning::Tunable>) = tuning::tunables()
        .into_iter()
        .partition(|t| t.setup.name == "mpc");
    let evaluations = |tunables: &[tuning::Tunable]| -> usize {
        tunables
            .iter()
            .map(|t| tuning::evaluations(t, tuning) as usize)
            .sum()
    };
    progress(Progress::Stage {
        name: "tuning",
        steps: evaluations(&others) + 2 * evaluations(&mpc),
    });
    let map = match &options.interface {
        Some(path) => InterfaceMap::load(path)?,
        None => InterfaceMap::default(),
    };
    let closed_loop = |archive: Vec<u8>, name: &str| -> Result<ClosedLoop, CalibrationError> {
        let loop_ = ClosedLoop::new(
            holdout::loaded_copy(&archive)?,
            name,
            vehicle.clone(),
            calibration.interface.clone(),
        );
        Ok(loop_.with_sources(LoopSources {
            driver_archive: Arc::new(archive),
            vehicle: options.fmu.clone(),
            map: map.clone(),
        }))
    };
    let structured = closed_loop(copy.fmu.clone(), "calibrated Driver.fmu")?;
    let mut with_arx = calibration.driver_calibration();
    with_arx.prediction_model = calibration.arx_model.clone();
    let arx = closed_loop(
        calibrated_driver(driver, &with_arx)?.fmu,
        "calibrated Driver.fmu (ARX model)",
    )?;
    let step = || progress(Progress::Step("evaluation"));
    let mut tuned = tuning::tune(&structured, &others, tuning, &step)?;
    if let (Some(pid), Some(pid_tuned)) = (
        others.iter().find(|t| t.setup.name == "pid"),
        tuned.iter().find(|t| t.controller == "pid"),
    ) {
        let caps = tuning::reversal_caps(&structured, pid, pid_tuned, tuning)?;
        for tunable in &mut mpc {
            tunable.reversal_caps_per_km = Some(caps.clone());
        }
        calibration.mpc_reversal_caps_per_km = Some(caps);
    }
    let (structured_mpc, arx_mpc) = rayon::join(
        || tuning::tune(&structured, &mpc, tuning, &step),
        || tuning::tune(&arx, &mpc, tuning, &step),
    );
    let structured_mpc = structured_mpc?.into_iter().next();
    let arx_mpc = arx_mpc?.into_iter().next();
    calibration.mpc_model = MpcModel::Structured;
    match (structured_mpc, arx_mpc) {
        (Some(structured_best), Some(arx_best))
            if arx_best.objective < structured_best.objective =>
        {
            calibration.mpc_model = MpcModel::Arx;
            calibration.mpc_alternative = Some(structured_best);
            tuned.push(arx_best);
        }
        (Some(structured_best), arx_best) => {
            calibration.mpc_alternative = arx_best;
            tuned.push(structured_best);
        }
        (None, _) => {}
    }
    calibration.tuned = tuned;
    Ok(())
}
