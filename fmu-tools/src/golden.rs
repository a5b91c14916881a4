//! The suite's golden figures: the step test and both ARB transients with every controller the suite runs on
//! them, run as the suite runs them (the packaged FMUs, the Rust master, the suite's metrics, in parallel), and
//! their RMSSE, IWR, band violations and pedal reversals compared with the figures committed in
//! `tests/golden/suite_metrics.json`, and each scenario's ranking of the controllers by RMSSE.
//!
//! `fmu-tools golden` checks; `fmu-tools golden --write` rewrites the file: the deliberate refresh after a
//! change that is meant to move the figures. `fmu-tools/tests/golden_metrics.rs` runs the check in CI.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::scenario::{FmuCache, Scenario, ScenarioContext, ScenarioError};
use crate::suite::{metric_settings, prepare_jobs, run_metrics, worker_pool, SuiteJob};

/// The scenarios of `tools/scenarios` whose figures are golden: the thesis's step test and the ARB transient
/// on both engines (the 9 L truck runs out of power on part of it; the margins between controllers are thinnest
/// there).
pub const GOLDEN_SCENARIOS: [&str; 3] = ["step_test", "arb_transient_dc09", "arb_transient_dc16"];

/// Where the golden figures live, relative to the repository root.
pub const GOLDEN_FILE: &str = "tests/golden/suite_metrics.json";

/// The command that refreshes the golden figures (after packaging the FMUs it runs on).
pub const REFRESH_COMMAND: &str =
    "cargo run --release -p fmu-tools -- package --out target/fmu && \
     cargo run --release -p fmu-tools -- golden --write";

/// RMSSE may move by this much \[km/h\]. The thinnest margin between two controllers in these runs is 0.02-0.03
/// km/h (the 9 L ARB transient: MPC 1.87, PI + FF 1.90, PI + FF with human limits 1.92), so a larger move may
/// change what the suite concludes; the ranking is checked on its own besides.
pub const RMSSE_TOLERANCE_KMH: f64 = 0.02;

/// IWR may move by this much \[percentage points\]: two units of the last digit the report prints (one
/// decimal), as the RMSSE's tolerance is two of its. The controllers' IWRs on these runs lie 1 to 6 points
/// apart.
pub const IWR_TOLERANCE_PCT: f64 = 0.2;

/// Band-violation time may move by this much \[s\]: two units of the report's last digit, ten samples of the
/// 50 Hz trace. The number of violations must not change at all: a violation that appears or vanishes is
/// what the band check reports as a failure of the speed-trace tolerance.
pub const BAND_TIME_TOLERANCE_S: f64 = 0.2;

/// Pedal reversals per km may move by this fraction of the golden figure: the controllers differ by tens of
/// percent (PI + FF 45-60 /km, MPC 100-125 /km on the ARB transient), and 2 % is a few of the 200-600
/// reversals of an ARB run (on the step test's 20-40, none).
pub const REVERSALS_TOLERANCE_FRACTION: f64 = 0.02;

/// The guarded figures of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenRun {
    /// The scenario (a file stem of `tools/scenarios`).
    pub scenario: String,
    /// The controller run.
    pub controller: String,
    /// RMS speed error on the J2951 10 Hz smoothed traces \[km/h\].
    pub rmsse_kmh: f64,
    /// SAE J2951 inertial work rating \[%\]; `None` when the target has no inertial work.
    pub iwr_pct: Option<f64>,
    /// Violations of the ±2 km/h / ±1 s band (time at full accelerator below the band excluded).
    pub band_violations: usize,
    /// Their total time \[s\].
    pub band_violation_s: f64,
    /// Pedal reversals per km; `None` for a run that drove no distance.
    pub pedal_reversals_per_km: Option<f64>,
}

impl GoldenRun {
    /// `scenario/controller`.
    pub fn label(&self) -> String {
        format!("{}/{}", self.scenario, self.controller)
    }

    /// The figures rounded for the file (4 decimals: far below every tolerance, and a readable diff on refresh).
    fn rounded(&self) -> Self {
        let round = |v: f64| (v * 1e4).round() / 1e4;
        Self {
            rmsse_kmh: round(self.rmsse_kmh),
            iwr_pct: self.iwr_pct.map(round),
            band_violation_s: round(self.band_violation_s),
            pedal_reversals_per_km: self.pedal_reversals_per_km.map(round),
            ..self.clone()
        }
    }
}

/// The golden figures: every run's, and per scenario the controllers from the lowest RMSSE to the highest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoldenFigures {
    /// Where the figures come from and how to refresh them, for a reader of the file.
    pub about: String,
    /// Every run, in scenario then controller order.
    pub runs: Vec<GoldenRun>,
    /// Per scenario, its controllers by RMSSE, the best first.
    pub ranking: BTreeMap<String, Vec<String>>,
}

impl GoldenFigures {
    /// The figures of `runs`, with the ranking they give.
    pub fn from_runs(runs: Vec<GoldenRun>) -> Self {
        let mut ranking: BTreeMap<String, Vec<&GoldenRun>> = BTreeMap::new();
        for run in &runs {
            ranking.entry(run.scenario.clone()).or_default().push(run);
        }
        let ranking = ranking
            .into_iter()
            .map(|(scenario, mut runs)| {
                runs.sort_by(|a, b| a.rmsse_kmh.total_cmp(&b.rmsse_kmh));
                (
                    scenario,
                    runs.iter().map(|r| r.controller.clone()).collect(),
                )
            })
            .collect();
        Self {
            about: format!(
                "Golden suite figures, checked by fmu-tools/tests/golden_metrics.rs (and `fmu-tools golden`); \
                 written by `{REFRESH_COMMAND}`, only when a change is meant to move them."
            ),
            runs,
            ranking,
        }
    }

    /// Reads the file written by [`Self::write`].
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("cannot read the golden figures {}: {e}", path.display()))?;
        serde_json::from_str(&text)
            .map_err(|e| format!("the golden figures {} are malformed: {e}", path.display()))
    }

    /// Writes the figures (rounded to 4 decimals; the ranking as measured) as pretty JSON, creating the folder.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let rounded = Self {
            runs: self.runs.iter().map(GoldenRun::rounded).collect(),
            ..self.clone()
        };
        let mut text = serde_json::to_string_pretty(&rounded)
            .map_err(|e| format!("cannot write the golden figures as JSON: {e}"))?;
        text.push('\n');
        if let Some(folder) = path.parent() {
            std::fs::create_dir_all(folder)
                .map_err(|e| format!("cannot create {}: {e}", folder.display()))?;
        }
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
    }
}

/// The golden file of the repository at `repo_root`.
pub fn golden_path(repo_root: &Path) -> PathBuf {
    repo_root.join(GOLDEN_FILE)
}

/// Runs the golden scenarios (from `<repo>/tools/scenarios`) with each of their controllers as the suite does,
/// on `threads` worker threads (default: one per core), and gives their figures. `Err` names every run that did
/// not complete or has no metrics.
pub fn measure(context: &ScenarioContext, threads: Option<usize>) -> Result<GoldenFigures, String> {
    measure_scenarios(context, &GOLDEN_SCENARIOS, threads)
}

/// [`measure`] for the scenarios `names` (file stems of `<repo>/tools/scenarios`): the same figures for runs
/// that are not golden, such as the simplified vehicle's beside the truck it was identified from.
pub fn measure_scenarios(
    context: &ScenarioContext,
    names: &[&str],
    threads: Option<usize>,
) -> Result<GoldenFigures, String> {
    let scenarios_dir = context.repo_root.join("tools").join("scenarios");
    let scenarios = names
        .iter()
        .map(|name| Scenario::from_file(&scenarios_dir.join(format!("{name}.toml"))))
        .collect::<Result<Vec<_>, ScenarioError>>()
        .map_err(|e| e.to_string())?;
    let fmus = FmuCache::default();
    let jobs = prepare_jobs(&scenarios, context, &fmus);
    let pool = worker_pool(threads).map_err(|e| e.to_string())?;
    let results: Vec<Result<GoldenRun, String>> =
        pool.install(|| jobs.into_par_iter().map(measure_job).collect());
    let mut runs = Vec::new();
    let mut failures = Vec::new();
    for result in results {
        match result {
            Ok(run) => runs.push(run),
            Err(why) => failures.push(why),
        }
    }
    if !failures.is_empty() {
        return Err(failures.join("\n"));
    }
    Ok(GoldenFigures::from_runs(runs))
}

/// One run, to its figures.
fn measure_job(job: SuiteJob) -> Result<GoldenRun, String> {
    let controller = job.controller.unwrap_or_else(|| "default".to_string());
    let label = format!("{}/{controller}", job.scenario);
    let prepared = job.prepared.map_err(|e| format!("{label}: {e}"))?;
    let settings = metric_settings(&prepared.vehicle_parameters);
    let result = prepared
        .cosimulation
        .run()
        .map_err(|e| format!("{label}: {e}"))?;
    if !result.outcome.is_completed() {
        return Err(format!("{label}: {}", result.outcome));
    }
    let (_, metrics) = run_metrics(
        &result.recording,
        &prepared.roles,
        &settings,
        prepared.metrics_from_s,
    );
    let metrics = metrics.map_err(|e| format!("{label}: no metrics: {e}"))?;
    Ok(GoldenRun {
        scenario: job.scenario,
        controller,
        rmsse_kmh: metrics.rmsse_kmh,
        iwr_pct: metrics.j2951.iwr_pct,
        band_violations: metrics.band.events,
        band_violation_s: metrics.band.total_s,
        pedal_reversals_per_km: metrics.pedals.pedal_reversals_per_km,
    })
}

/// Every figure of `now` that moved from `golden` by more than its tolerance, every run one has and the other
/// lacks, and every ranking that changed, one line each saying from what to what. Empty: the figures hold.
pub fn differences(golden: &GoldenFigures, now: &GoldenFigures) -> Vec<String> {
    let mut lines = Vec::new();
    let find = |figures: &GoldenFigures, run: &GoldenRun| {
        figures
            .runs
            .iter()
            .find(|r| r.scenario == run.scenario && r.controller == run.controller)
            .cloned()
    };
    for run in &golden.runs {
        if find(now, run).is_none() {
            lines.push(format!(
                "{}: in the golden figures but not run now",
                run.label()
            ));
        }
    }
    for new in &now.runs {
        let Some(old) = find(golden, new) else {
            lines.push(format!(
                "{}: run now but not in the golden figures",
                new.label()
            ));
            continue;
        };
        let label = new.label();
        let checks = [
            (
                "RMSSE",
                Some(old.rmsse_kmh),
                Some(new.rmsse_kmh),
                RMSSE_TOLERANCE_KMH,
                " km/h",
            ),
            (
                "band violation time",
                Some(old.band_violation_s),
                Some(new.band_violation_s),
                BAND_TIME_TOLERANCE_S,
                " s",
            ),
            ("IWR", old.iwr_pct, new.iwr_pct, IWR_TOLERANCE_PCT, " %"),
            (
                "pedal reversals",
                old.pedal_reversals_per_km,
                new.pedal_reversals_per_km,
                REVERSALS_TOLERANCE_FRACTION * old.pedal_reversals_per_km.unwrap_or(0.0).abs(),
                " /km",
            ),
        ];
        for (what, old_value, new_value, tolerance, unit) in checks {
            lines.extend(moved(&label, what, old_value, new_value, tolerance, unit));
        }
        if old.band_violations != new.band_violations {
            lines.push(format!(
                "{label} band violations moved from {} to {} (they must not change)",
                old.band_violations, new.band_violations
            ));
        }
    }
    for (scenario, order) in &now.ranking {
        match golden.ranking.get(scenario) {
            Some(old) if old == order => {}
            Some(old) => lines.push(format!(
                "{scenario} ranking by RMSSE moved from {} to {}",
                old.join(" < "),
                order.join(" < ")
            )),
            None => lines.push(format!(
                "{scenario}: no golden ranking (now {})",
                order.join(" < ")
            )),
        }
    }
    lines
}

/// "`label` `what` moved from .. to .." when `new` is further than `tolerance` from `old` (a NaN counts as
/// moved), or when only one of them exists.
fn moved(
    label: &str,
    what: &str,
    old: Option<f64>,
    new: Option<f64>,
    tolerance: f64,
    unit: &str,
) -> Option<String> {
    match (old, new) {
        (Some(old), Some(new)) if (new - old).abs() <= tolerance => None,
        (Some(old), Some(new)) => Some(format!(
            "{label} {what} moved from {} to {}{unit} ({}{}, tolerance ±{}{unit})",
            short(old),
            short(new),
            if new >= old { "+" } else { "" },
            short(new - old),
            short(tolerance)
        )),
        (None, None) => None,
        (old, new) => {
            let text = |v: Option<f64>| v.map_or_else(|| "none".to_string(), short);
            Some(format!(
                "{label} {what} moved from {} to {}{unit}",
                text(old),
                text(new)
            ))
        }
    }
}

/// `value` with at most 4 decimals, trailing zeros dropped.
fn short(value: f64) -> String {
    let text = format!("{value:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

/// The figures as a table, for the command's output.
pub fn table(figures: &GoldenFigures) -> String {
    let mut text = String::from(
        "scenario            controller   RMSSE km/h  IWR %  violations  viol. s  reversals/km\n",
    );
    let optional = |v: Option<f64>, digits: usize| {
        v.map_or_else(|| "-".to_string(), |v| format!("{v:.digits$}"))
    };
    for run in &figures.runs {
        let _ = writeln!(
            text,
            "{:<18}  {:<11}  {:>10.2}  {:>5}  {:>10}  {:>7.1}  {:>12}",
            run.scenario,
            run.controller,
            run.rmsse_kmh,
            optional(run.iwr_pct, 1),
            run.band_violations,
            run.band_violation_s,
            optional(run.pedal_reversals_per_km, 1)
        );
    }
    for (scenario, order) in &figures.ranking {
        let _ = writeln!(text, "{scenario}: {}", order.join(" < "));
    }
    text
}

/// `fmu-tools golden` arguments.
#[derive(Debug, Clone, clap::Args)]
pub struct GoldenArgs {
    /// Rewrite tests/golden/suite_metrics.json with the figures of this run (the deliberate refresh after a change
    /// meant to move them; commit the file with the change).
    #[arg(long)]
    pub write: bool,
    /// Parallel runs (default: the number of cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Folder of the packaged FMUs (default: `$FMU_DIR`, else `<repo>/target/fmu`).
    #[arg(long)]
    pub fmu_dir: Option<PathBuf>,
}

/// `fmu-tools golden`: runs the golden scenarios, prints their figures and what moved from the committed ones;
/// `Err` when something moved (without `--write`) or a run failed. With `--write`, writes the figures instead.
pub fn golden_command(args: &GoldenArgs) -> Result<(), Box<dyn std::error::Error>> {
    let context = ScenarioContext::discover(args.fmu_dir.clone());
    let path = golden_path(&context.repo_root);
    let now = measure(&context, args.jobs)?;
    print!("{}", table(&now));
    let moved = match GoldenFigures::read(&path) {
        Ok(golden) => differences(&golden, &now),
        Err(why) => vec![why],
    };
    for line in &moved {
        println!("moved: {line}");
    }
    if args.write {
        now.write(&path)?;
        println!("wrote {}", path.display());
        return Ok(());
    }
    if !moved.is_empty() {
        return Err(format!(
            "{} golden figures moved; if that is meant, refresh them with `{REFRESH_COMMAND}` and commit {GOLDEN_FILE}",
            moved.len()
        )
        .into());
    }
    println!("the golden figures hold ({})", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(scenario: &str, controller: &str, rmsse_kmh: f64) -> GoldenRun {
        GoldenRun {
            scenario: scenario.into(),
            controller: controller.into(),
            rmsse_kmh,
            iwr_pct: Some(-5.0),
            band_violations: 2,
            band_violation_s: 3.0,
            pedal_reversals_per_km: Some(100.0),
        }
    }

    fn figures() -> GoldenFigures {
        GoldenFigures::from_runs(vec![
            run("arb", "pi_ff", 1.90),
            run("arb", "mpc", 1.87),
            run("step", "pid", 5.8),
        ])
    }

    fn changed(edit: impl FnOnce(&mut GoldenRun)) -> Vec<String> {
        let golden = figures();
        let mut runs = golden.runs.clone();
        edit(&mut runs[0]);
        differences(&golden, &GoldenFigures::from_runs(runs))
    }

    #[test]
    fn the_ranking_is_by_rmsse_the_best_first() {
        assert_eq!(figures().ranking["arb"], ["mpc", "pi_ff"]);
    }

    #[test]
    fn figures_within_their_tolerances_hold() {
        let moved = changed(|r| {
            r.rmsse_kmh += 0.019;
            r.iwr_pct = Some(-5.19);
            r.band_violation_s += 0.19;
            r.pedal_reversals_per_km = Some(101.9);
        });
        assert!(moved.is_empty(), "{moved:?}");
    }

    #[test]
    fn a_moved_rmsse_is_named_with_both_figures_and_the_tolerance() {
        let moved = changed(|r| r.rmsse_kmh = 1.93);
        assert_eq!(
            moved,
            ["arb/pi_ff RMSSE moved from 1.9 to 1.93 km/h (+0.03, tolerance ±0.02 km/h)"]
        );
    }

    #[test]
    fn a_ranking_that_flips_is_reported_even_within_the_tolerance() {
        let golden =
            GoldenFigures::from_runs(vec![run("arb", "pi_ff", 1.90), run("arb", "mpc", 1.89)]);
        let now =
            GoldenFigures::from_runs(vec![run("arb", "pi_ff", 1.885), run("arb", "mpc", 1.89)]);
        let moved = differences(&golden, &now);
        assert_eq!(
            moved,
            ["arb ranking by RMSSE moved from mpc < pi_ff to pi_ff < mpc"]
        );
    }

    #[test]
    fn every_guarded_figure_beyond_its_tolerance_is_reported() {
        let moved = changed(|r| {
            r.iwr_pct = None;
            r.band_violations = 3;
            r.band_violation_s = 3.3;
            r.pedal_reversals_per_km = Some(97.0);
            r.rmsse_kmh = f64::NAN;
        });
        let text = moved.join("\n");
        for what in [
            "RMSSE moved from 1.9 to NaN",
            "IWR moved from -5 to none",
            "band violations moved from 2 to 3",
            "band violation time moved from 3 to 3.3 s",
            "pedal reversals moved from 100 to 97 /km (-3, tolerance ±2 /km)",
        ] {
            assert!(text.contains(what), "{what} in\n{text}");
        }
    }

    #[test]
    fn a_missing_or_an_extra_run_is_reported() {
        let golden = figures();
        let mut runs = golden.runs.clone();
        runs[2].controller = "mpc".into();
        let moved = differences(&golden, &GoldenFigures::from_runs(runs));
        assert!(
            moved.contains(&"step/pid: in the golden figures but not run now".to_string())
                && moved.contains(&"step/mpc: run now but not in the golden figures".to_string())
                && moved.iter().any(|l| l.starts_with("step ranking")),
            "{moved:?}"
        );
    }

    #[test]
    fn the_file_round_trips_rounded_to_four_decimals() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("golden/figures.json");
        let mut figures = figures();
        figures.runs[0].rmsse_kmh = 1.900_049;
        figures.write(&path).unwrap();
        let read = GoldenFigures::read(&path).unwrap();
        assert_eq!(read.runs[0].rmsse_kmh, 1.9);
        assert_eq!(read.ranking, figures.ranking);
        assert!(differences(&figures, &read).is_empty());
    }
}
