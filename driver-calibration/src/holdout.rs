//! The calibrated driver judged against the shipped one on held-out cycles (cycles no step of the calibration
//! used): each controller drives the vehicle through its interface with both `Driver.fmu`s, and the report
//! puts the two figures side by side.

use std::path::Path;

use fmi_host::cosim::ParameterValue;
use fmi_host::fmu::{Fmu, FmuArchive};

use crate::closed_loop::{drive_table, ClosedLoop, CycleSpan, DriverSetup, TableRow};
use crate::interface::Interface;
use crate::CalibrationError;

/// The controllers compared: the PID, the thesis's PI + feed-forward with the human limits, the MPC.
pub fn compared_controllers() -> Vec<DriverSetup> {
    vec![
        DriverSetup::controller("pid"),
        DriverSetup::controller("pi_ff")
            .with("human_limits", ParameterValue::Boolean(true))
            .named("pi_ff_human"),
        DriverSetup::controller("mpc"),
    ]
}

/// The two tables: with the shipped driver and with the calibrated copy.
#[derive(Debug, Clone, PartialEq)]
pub struct BeforeAfter {
    /// `Driver.fmu` as shipped (tuned on the reference truck).
    pub before: Vec<TableRow>,
    /// The calibrated copy.
    pub after: Vec<TableRow>,
}

/// Runs [`compared_controllers`] on every span with `shipped` and with the calibrated copy `calibrated_fmu`
/// (its bytes), driving `vehicle` through `interface`.
pub fn before_after(
    shipped: &Path,
    calibrated_fmu: &[u8],
    vehicle: &Fmu,
    interface: &Interface,
    spans: &[CycleSpan],
) -> Result<BeforeAfter, CalibrationError> {
    let load = |path: &Path| {
        FmuArchive::open(path)
            .and_then(FmuArchive::load)
            .map_err(|e| CalibrationError::Fmu(format!("{}: {e}", path.display())))
    };
    let setups = compared_controllers();
    let mut tables = Vec::with_capacity(2);
    let drivers = [
        (load(shipped)?, "Driver.fmu as shipped"),
        (loaded_copy(calibrated_fmu)?, "calibrated Driver.fmu"),
    ];
    for (driver, name) in drivers {
        let closed_loop = ClosedLoop::new(driver, name, vehicle.clone(), interface.clone());
        tables.push(drive_table(&closed_loop, &setups, spans)?);
    }
    let after = tables.pop().unwrap_or_default();
    let before = tables.pop().unwrap_or_default();
    Ok(BeforeAfter { before, after })
}

/// A driver FMU given as its bytes, loaded (the archive is extracted into a folder of its own, so the file
/// written here is gone once loaded).
pub fn loaded_copy(fmu: &[u8]) -> Result<Fmu, CalibrationError> {
    let folder = tempfile::tempdir().map_err(|e| {
        CalibrationError::Output(format!(
            "cannot make a folder for the calibrated driver: {e}"
        ))
    })?;
    let path = folder.path().join("Driver.fmu");
    std::fs::write(&path, fmu)
        .map_err(|e| CalibrationError::Output(format!("cannot write {}: {e}", path.display())))?;
    FmuArchive::open(&path)
        .and_then(FmuArchive::load)
        .map_err(|e| CalibrationError::Fmu(format!("the calibrated Driver.fmu: {e}")))
}

impl BeforeAfter {
    /// The side-by-side table (before -> after per figure), in Markdown.
    pub fn markdown(&self) -> String {
        let optional = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.1}"));
        let mut text = String::from(
            "| cycle | controller | RMSSE [km/h] before -> after | IWR [%] | band violations | reversals /km | accelerator pumping /10 s |\n\
             |---|---|---|---|---|---|---|\n",
        );
        for (before, after) in self.before.iter().zip(&self.after) {
            let better = if after.rmsse_kmh < before.rmsse_kmh {
                " **"
            } else {
                " "
            };
            text.push_str(&format!(
                "| {} | {} | {:.2} ->{better}{:.2}{} | {} -> {} | {} -> {} | {} -> {} | {} -> {} |\n",
                before.cycle,
                before.controller,
                before.rmsse_kmh,
                after.rmsse_kmh,
                better.trim(),
                optional(before.iwr_pct),
                optional(after.iwr_pct),
                before.band_violations,
                after.band_violations,
                optional(before.reversals_per_km),
                optional(after.reversals_per_km),
                before.accelerator_pumping,
                after.accelerator_pumping,
            ));
        }
        text
    }

    /// The (cycle, controller) pairs whose RMSSE the calibration did not lower.
    pub fn not_improved(&self) -> Vec<String> {
        self.before
            .iter()
            .zip(&self.after)
            .filter(|(b, a)| a.rmsse_kmh >= b.rmsse_kmh)
            .map(|(b, a)| {
                format!(
                    "{} / {}: {:.2} -> {:.2} km/h",
                    b.cycle, b.controller, b.rmsse_kmh, a.rmsse_kmh
                )
            })
            .collect()
    }
}
