//! Soak runs: many hours of simulated time (drive cycles back to back) through the master, checking that
//! nothing turns NaN, that memory stays flat, and that the run ends exactly at its stop time.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::scenario::{FmuCache, RunOverrides, Scenario, ScenarioContext};
use drive_metrics::cycle::DriveCycle;

/// What a soak run measured.
#[derive(Debug, Clone)]
pub struct SoakReport {
    /// The controller driven.
    pub controller: String,
    /// Stop time asked for [s].
    pub stop_time_s: f64,
    /// Time the run reached [s]: equal to the stop time when the run completed.
    pub reached_s: f64,
    /// Recorded values that were NaN or infinite.
    pub non_finite_values: usize,
    /// Resident set size after loading, before stepping [kB].
    pub rss_start_kb: u64,
    /// Resident set size at the end of the run, recording included [kB].
    pub rss_end_kb: u64,
    /// Recorded rows (the recording is the only thing that grows with simulated time).
    pub rows: usize,
    /// Wall time [s].
    pub wall_s: f64,
    /// Whether the run completed.
    pub completed: bool,
}

impl std::fmt::Display for SoakReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "soak {}: {:.0} s of {:.0} s simulated ({}), {} non-finite values in {} rows, RSS {} kB at start, {} kB \
             at the end, {:.1} s wall",
            self.controller,
            self.reached_s,
            self.stop_time_s,
            if self.completed { "completed, on the stop time" } else { "NOT completed" },
            self.non_finite_values,
            self.rows,
            self.rss_start_kb,
            self.rss_end_kb,
            self.wall_s
        )
    }
}

/// The resident set size of this process [kB] (Linux; 0 elsewhere).
pub fn resident_kb() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|status| {
            status
                .lines()
                .find(|line| line.starts_with("VmRSS:"))
                .and_then(|line| line.split_whitespace().nth(1))
                .and_then(|kb| kb.parse().ok())
        })
        .unwrap_or(0)
}

/// The heavy-truck cycles, back to back with 30 s at rest between them, until `duration_s`, written as a
/// drive-cycle CSV into `folder`.
pub fn back_to_back_cycle(
    duration_s: f64,
    folder: &Path,
) -> Result<PathBuf, Box<dyn std::error::Error>> {
    let cycles_dir = crate::scenario::bundled_cycles_dir();
    let parts: Vec<DriveCycle> = [
        "arb_transient",
        "epa_ph2_55mph_grade",
        "epa_ph2_65mph_grade",
    ]
    .iter()
    .map(|name| DriveCycle::read_csv(&cycles_dir.join(format!("{name}.csv"))))
    .collect::<Result<_, _>>()?;
    let path = folder.join("soak_cycle.csv");
    let mut file = std::io::BufWriter::new(std::fs::File::create(&path)?);
    writeln!(file, "time_s,speed_mps,grade")?;
    writeln!(file, "0,0,0")?;
    let mut now_s = 0.0;
    for part in parts.iter().cycle() {
        if now_s >= duration_s {
            break;
        }
        // 30 s at rest, then the cycle; a cycle that starts at speed (the EPA cruises) is reached by a 60 s
        // ramp from rest.
        let rest_end_s = now_s + 30.0;
        writeln!(file, "{rest_end_s},0,0")?;
        let (first_t, first_v, first_g) = (part.time_s[0], part.speed_mps[0], part.grade[0]);
        let start_s = if first_v > 0.0 {
            rest_end_s + 60.0
        } else {
            rest_end_s
        };
        if first_v > 0.0 {
            writeln!(file, "{start_s},{first_v},{first_g}")?;
        }
        for ((t, v), g) in part
            .time_s
            .iter()
            .zip(&part.speed_mps)
            .zip(&part.grade)
            .skip(1)
        {
            writeln!(file, "{},{v},{g}", start_s + (t - first_t))?;
        }
        let last_t = part.time_s[part.time_s.len() - 1];
        // Back to rest over 20 s.
        now_s = start_s + (last_t - first_t) + 20.0;
        writeln!(file, "{now_s},0,0")?;
    }
    file.flush()?;
    Ok(path)
}

/// Runs `scenario` (its FMUs and parameters) on back-to-back cycles for `duration_s` with `controller`,
/// recording every `record_interval_s`.
pub fn soak(
    scenario: &Path,
    controller: &str,
    duration_s: f64,
    record_interval_s: f64,
    fmu_dir: Option<PathBuf>,
) -> Result<SoakReport, Box<dyn std::error::Error>> {
    let folder = tempfile::tempdir()?;
    let cycle = back_to_back_cycle(duration_s, folder.path())?;
    let mut parsed = Scenario::from_file(scenario)?;
    parsed.use_cycle(&cycle);
    parsed.stop_time = Some(duration_s);
    parsed.record_interval = Some(record_interval_s);
    let context = ScenarioContext::discover(fmu_dir);
    let prepared = parsed.prepare(
        &context,
        &FmuCache::default(),
        Some(controller),
        &RunOverrides::default(),
    )?;
    let rss_start_kb = resident_kb();
    let started = Instant::now();
    let result = prepared.cosimulation.run()?;
    let wall_s = started.elapsed().as_secs_f64();
    let rss_end_kb = resident_kb();
    let recording = &result.recording;
    let non_finite_values = (0..recording.names().len())
        // A String column's numbers are NaN by design.
        .filter(|&column| recording.kinds()[column] != fmi_host::cosim::ColumnKind::String)
        .map(|column| {
            recording
                .column_at(column)
                .iter()
                .filter(|v| !v.is_finite())
                .count()
        })
        .sum();
    let reached_s = recording.time_s().last().copied().unwrap_or(0.0);
    Ok(SoakReport {
        controller: controller.to_string(),
        stop_time_s: duration_s,
        reached_s,
        non_finite_values,
        rss_start_kb,
        rss_end_kb,
        rows: recording.len(),
        wall_s,
        completed: matches!(result.outcome, fmi_host::cosim::Outcome::Completed)
            && reached_s == duration_s,
    })
}
