//! The before/after table of a calibrated driver: every driver setup on every held-out cycle, run in parallel,
//! one row of the suite's figures per run.

use rayon::prelude::*;

use super::{ClosedLoop, ClosedLoopRun, CycleSpan, DriverSetup};
use crate::CalibrationError;

/// One row of the before/after table: one controller on one cycle.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TableRow {
    /// The cycle's name.
    pub cycle: String,
    /// The driver setup's name.
    pub controller: String,
    /// RMS speed error on the J2951 10 Hz traces \[km/h\].
    pub rmsse_kmh: f64,
    /// J2951 inertial work rating \[%\]; `None` when the cycle has no inertial work.
    pub iwr_pct: Option<f64>,
    /// Excursions out of the ±2 km/h, ±1 s speed band.
    pub band_violations: usize,
    /// Pedal reversals per km; `None` without distance.
    pub reversals_per_km: Option<f64>,
    /// Most accelerator reversals larger than 2 % of travel in any 10 s (issue 12's pumping).
    pub accelerator_pumping: usize,
    /// Wall time of the run \[s\].
    pub wall_time_s: f64,
}

impl TableRow {
    /// The row of `run`.
    pub fn of(span: &CycleSpan, setup: &DriverSetup, run: &ClosedLoopRun) -> Self {
        let m = &run.metrics;
        Self {
            cycle: span.cycle.name.clone(),
            controller: setup.name.clone(),
            rmsse_kmh: m.rmsse_kmh,
            iwr_pct: m.j2951.iwr_pct,
            band_violations: m.band.events,
            reversals_per_km: m.pedals.pedal_reversals_per_km,
            accelerator_pumping: m.pedals.accelerator_pumping.max_reversals,
            wall_time_s: run.wall_time_s,
        }
    }
}

/// Runs every setup in `setups` on every span of `spans`, in parallel (rayon), and gives one row per run in
/// cycle-then-setup order: the table a calibrated driver is judged by, run once with the shipped `Driver.fmu`
/// and once with the calibrated one. The first run that fails is the error.
pub fn drive_table(
    closed_loop: &ClosedLoop,
    setups: &[DriverSetup],
    spans: &[CycleSpan],
) -> Result<Vec<TableRow>, CalibrationError> {
    let runs: Vec<(&CycleSpan, &DriverSetup)> = spans
        .iter()
        .flat_map(|span| setups.iter().map(move |setup| (span, setup)))
        .collect();
    runs.par_iter()
        .map(|&(span, setup)| {
            closed_loop
                .run(span, setup)
                .map(|run| TableRow::of(span, setup, &run))
        })
        .collect()
}

/// `rows` as a Markdown table, titled `title` (`Driver.fmu as shipped`).
pub fn table_markdown(title: &str, rows: &[TableRow]) -> String {
    let optional =
        |value: Option<f64>| value.map_or_else(|| "-".to_string(), |v| format!("{v:.1}"));
    let mut text = format!(
        "{title}\n\n| cycle | controller | RMSSE [km/h] | IWR [%] | band violations | reversals /km | acc. pumping /10 s |\n\
         |---|---|---:|---:|---:|---:|---:|\n"
    );
    for row in rows {
        text.push_str(&format!(
            "| {} | {} | {:.2} | {} | {} | {} | {} |\n",
            row.cycle,
            row.controller,
            row.rmsse_kmh,
            optional(row.iwr_pct),
            row.band_violations,
            optional(row.reversals_per_km),
            row.accelerator_pumping
        ));
    }
    text
}
