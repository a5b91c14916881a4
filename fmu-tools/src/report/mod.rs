//! What a run and a suite leave behind: the trace CSV (fmpy's result layout), the metrics JSON, the PNG
//! plot (desired and driven speed with the tolerance band, both pedals, gear, as in the thesis's figures),
//! the suite's table and verdicts, and the Markdown report that links them.
mod anticipation;
mod plot;
mod tables;

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use serde::Serialize;

use crate::scenario::Roles;
use drive_metrics::metrics::{MetricSettings, Metrics, Trace};
use fmi_host::cosim::{ColumnKind, Recording, RunStats, ShortestReal};

pub use anticipation::{anticipation_section, default_lead_s};
pub use plot::{plot_comparison, plot_font, plot_recording, plot_run, PlotOptions, FONT_PATH};
pub use tables::{
    band_check, calm_pedal_misses, full_accelerator_table, markdown_report, markdown_table,
    speed_summary, table_rows, text_table, verdicts, BandCheck, TABLE_HEADER,
};

/// RMSSE acceptance band: below this \[km/h\] (WLTP figure as commonly cited, docs/references.md).
pub const RMSSE_LIMIT_KMH: f64 = 1.3;
/// IWR acceptance band \[%\]: within `IWR_BAND_PCT.0 ..= IWR_BAND_PCT.1` (docs/references.md).
pub const IWR_BAND_PCT: (f64, f64) = (-2.0, 4.0);

/// Pedal pumping target: at most this many reversals beyond 2 % of travel in any 10 s, per pedal (issue 12).
pub const PUMPING_LIMIT_PER_WINDOW: usize = 4;

/// The items joined with "; ", or "none": a line of the report's lists of runs that miss a target.
fn listed(items: &[String]) -> String {
    if items.is_empty() {
        "none".to_string()
    } else {
        items.join("; ")
    }
}

/// km/h per m/s.
const KMH_PER_MPS: f64 = 3.6;

/// Writes the recording as fmpy writes a result: a header of quoted names starting with `"time"`, then one
/// row per sample; Integer and Boolean columns as whole numbers (a Boolean as 0 or 1, which fmpy's `read_csv`
/// reads back), Real ones as Python prints them (the shortest form that reads back to the same `f64`,
/// [`ShortestReal`]), String ones quoted.
pub fn write_trace_csv(recording: &Recording, path: &Path) -> io::Result<()> {
    write_recording_csv(recording, &mut BufWriter::new(File::create(path)?))
}

/// [`write_trace_csv`] into any writer.
pub fn write_recording_csv(recording: &Recording, out: &mut impl Write) -> io::Result<()> {
    write_recording_csv_as(recording, recording.names(), out)
}

/// [`write_recording_csv`] with other column names in the header (one per column of the recording).
pub fn write_recording_csv_as(
    recording: &Recording,
    names: &[String],
    out: &mut impl Write,
) -> io::Result<()> {
    write!(out, "\"time\"")?;
    for name in names {
        write!(out, ",\"{}\"", name.replace('"', "\"\""))?;
    }
    writeln!(out)?;
    for (row, time_s) in recording.time_s().iter().enumerate() {
        write!(out, "{}", ShortestReal(*time_s))?;
        for (column, kind) in recording.kinds().iter().enumerate() {
            let value = recording.column_at(column)[row];
            match kind {
                ColumnKind::Real => write!(out, ",{}", ShortestReal(value))?,
                ColumnKind::Integer | ColumnKind::Boolean => write!(out, ",{}", value as i64)?,
                ColumnKind::String => {
                    let text = &recording.text_column_at(column)[row];
                    write!(out, ",\"{}\"", text.replace('"', "\"\""))?
                }
            }
        }
        writeln!(out)?;
    }
    out.flush()
}

/// The trace the metrics read, from the recorded columns named by `roles`; `Err` names what is missing.
pub fn metrics_trace(recording: &Recording, roles: &Roles) -> Result<Trace, String> {
    let column = |role: &Option<String>, what: &str| -> Result<Vec<f64>, String> {
        role.as_deref()
            .and_then(|name| recording.column(name))
            .map(<[f64]>::to_vec)
            .ok_or_else(|| format!("no recorded column for the {what}"))
    };
    let optional = |role: &Option<String>| {
        role.as_deref()
            .and_then(|name| recording.column(name))
            .map(<[f64]>::to_vec)
    };
    Ok(Trace {
        time_s: recording.time_s().to_vec(),
        desired_speed_mps: column(&roles.desired_speed, "desired speed")?,
        speed_mps: column(&roles.speed, "vehicle speed")?,
        accelerator_pct: column(&roles.accelerator, "accelerator pedal")?,
        brake_pct: column(&roles.brake, "brake pedal")?,
        gear: column(&roles.gear, "gear")?,
        distance_m: optional(&roles.distance),
        grade: optional(&roles.grade),
    })
}

/// The samples of `trace` from `start_s` on (all of them for a start at or before the first sample).
pub fn trace_from(trace: &Trace, start_s: f64) -> Trace {
    // Slack for sample times that are decimal fractions (the record ticks give the nearest double).
    let first = trace.time_s.partition_point(|&t| t < start_s - 1e-9);
    let tail = |v: &Vec<f64>| v[first.min(v.len())..].to_vec();
    Trace {
        time_s: tail(&trace.time_s),
        desired_speed_mps: tail(&trace.desired_speed_mps),
        speed_mps: tail(&trace.speed_mps),
        accelerator_pct: tail(&trace.accelerator_pct),
        brake_pct: tail(&trace.brake_pct),
        gear: tail(&trace.gear),
        distance_m: trace.distance_m.as_ref().map(tail),
        grade: trace.grade.as_ref().map(tail),
    }
}

/// One run's results, as the suite and the report see them.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Controller item (`None`: the FMU's default).
    pub controller: Option<String>,
    /// How the run ended, in words.
    pub outcome: String,
    /// Whether it reached the stop time.
    pub completed: bool,
    /// Whether it could not run or an FMI call failed.
    pub failed: bool,
    /// Wall time, call counts (absent when the run could not start).
    pub stats: Option<RunStats>,
    /// Drive-quality metrics (absent when they could not be computed).
    pub metrics: Option<Metrics>,
    /// Why there are no metrics, or a note about the plot.
    pub notes: Vec<String>,
    /// Faults set in the run (`fmu.parameter = value`).
    pub faults: Vec<String>,
    /// Output folder relative to the suite's output folder (`scenario/controller`).
    pub folder: String,
    /// Whether `plot.png` was written.
    pub has_plot: bool,
    /// Whether the run ended as its scenario expects (completed, unless a fault scenario expects otherwise).
    pub as_expected: bool,
}

impl RunSummary {
    /// The controller's name for tables (`default` when the run sets none).
    pub fn controller_name(&self) -> &str {
        self.controller.as_deref().unwrap_or("default")
    }

    /// The summary of a run that could not start.
    pub fn not_started(scenario: &str, controller: Option<&str>, error: String) -> Self {
        Self {
            scenario: scenario.to_string(),
            controller: controller.map(str::to_string),
            outcome: format!("could not start: {error}"),
            completed: false,
            failed: true,
            stats: None,
            metrics: None,
            notes: Vec::new(),
            faults: Vec::new(),
            folder: format!("{scenario}/{}", controller.unwrap_or("default")),
            has_plot: false,
            as_expected: false,
        }
    }
}

/// The metrics JSON of a run: the summary with the metric settings used.
pub fn write_metrics_json(
    summary: &RunSummary,
    settings: &MetricSettings,
    path: &Path,
) -> io::Result<()> {
    #[derive(Serialize)]
    struct Document<'a> {
        #[serde(flatten)]
        summary: &'a RunSummary,
        metric_settings: &'a MetricSettings,
    }
    let mut out = BufWriter::new(File::create(path)?);
    serde_json::to_writer_pretty(
        &mut out,
        &Document {
            summary,
            metric_settings: settings,
        },
    )
    .map_err(io::Error::other)?;
    writeln!(out)?;
    out.flush()
}
#[cfg(test)]
mod tests {
    use super::*;

    fn recording() -> Recording {
        let mut recording = Recording::with_capacity(
            vec![
                ("vehicle.speed".into(), ColumnKind::Real),
                ("vehicle.gear".into(), ColumnKind::Integer),
            ],
            2,
        );
        for (t, v, g) in [(0.0, 0.0, 2.0), (0.01, 0.125, 3.0)] {
            recording.push_time(t);
            recording.push(0, v);
            recording.push(1, g);
        }
        recording
    }

    #[test]
    fn trace_csv_has_the_fmpy_header_and_whole_integers() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trace.csv");
        write_trace_csv(&recording(), &path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "\"time\",\"vehicle.speed\",\"vehicle.gear\"\n0.0,0.0,2\n0.01,0.125,3\n"
        );
    }

    #[test]
    fn trace_csv_prints_a_denormal_short_and_quotes_strings() {
        let mut recording = Recording::with_capacity(
            vec![
                ("h".into(), ColumnKind::Real),
                ("on".into(), ColumnKind::Boolean),
                ("s".into(), ColumnKind::String),
            ],
            1,
        );
        recording.push_time(3.0);
        recording.push(0, 2.2250738585072014e-308);
        recording.push(1, 1.0);
        recording.push_text(2, "say \"hi\"");
        let mut out = Vec::new();
        write_recording_csv(&recording, &mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "\"time\",\"h\",\"on\",\"s\"\n3.0,2.2250738585072014e-308,1,\"say \"\"hi\"\"\"\n"
        );
    }

    #[test]
    fn the_grade_column_reaches_the_metrics_trace_and_its_tail() {
        let columns = [
            "desired_speed",
            "speed",
            "acc",
            "brake",
            "gear",
            "road_grade",
        ];
        let mut recording = Recording::with_capacity(
            columns
                .iter()
                .map(|name| (name.to_string(), ColumnKind::Real))
                .collect(),
            3,
        );
        for (row, t) in [0.0, 0.01, 0.02].into_iter().enumerate() {
            recording.push_time(t);
            for column in 0..columns.len() {
                recording.push(column, if column == 5 { 0.01 * row as f64 } else { 1.0 });
            }
        }
        let mut roles = Roles {
            desired_speed: Some("desired_speed".into()),
            speed: Some("speed".into()),
            accelerator: Some("acc".into()),
            brake: Some("brake".into()),
            gear: Some("gear".into()),
            distance: None,
            grade: Some("road_grade".into()),
        };
        let trace = metrics_trace(&recording, &roles).unwrap();
        assert_eq!(trace.grade.as_deref(), Some(&[0.0, 0.01, 0.02][..]));
        assert_eq!(
            trace_from(&trace, 0.01).grade.as_deref(),
            Some(&[0.01, 0.02][..])
        );
        roles.grade = None;
        assert_eq!(metrics_trace(&recording, &roles).unwrap().grade, None);
    }

    #[test]
    fn a_missing_role_is_named() {
        let error = metrics_trace(&recording(), &Roles::default()).unwrap_err();
        assert!(error.contains("desired speed"), "{error}");
    }
}
