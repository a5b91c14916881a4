//! The suite's tables (plain text and Markdown), the acceptance bands and verdicts, and the Markdown report.

use std::fmt::Write as _;

use serde::Serialize;

use drive_metrics::metrics::{AccelerationPeaks, MetricSettings, Metrics, PedalPumping};

use super::{RunSummary, IWR_BAND_PCT, PUMPING_LIMIT_PER_WINDOW, RMSSE_LIMIT_KMH};

/// The PI + FF controller's variant with the human limits on (driver-model's `pi_ff` variant of that name):
/// the baseline the MPC's pedal reversals are judged against.
const PI_FF_HUMAN: &str = "pi_ff_human";
/// The controller item of the MPC, judged against [`PI_FF_HUMAN`] for its pedal reversals.
const MPC: &str = "mpc";

/// The largest of the four pedal rates \[%/s\].
fn max_pedal_rate(metrics: &Metrics) -> f64 {
    let p = &metrics.pedals;
    p.accelerator_max_press_rate_pct_per_s
        .max(p.accelerator_max_release_rate_pct_per_s)
        .max(p.brake_max_press_rate_pct_per_s)
        .max(p.brake_max_release_rate_pct_per_s)
}

/// `value` with `decimals` decimals for a table cell; `-` when there is none.
fn number(value: Option<f64>, decimals: usize) -> String {
    match value {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        Some(v) => format!("{v}"),
        None => "-".to_string(),
    }
}

/// The column headers of [`table_rows`] (issue 12's pedal figures appended after the earlier columns).
pub const TABLE_HEADER: [&str; 19] = [
    "scenario",
    "controller",
    "status",
    "RMSSE km/h",
    "max err km/h",
    "violations",
    "viol. s",
    "IWR %",
    "ASCR %",
    "both pedals s",
    "min foot gap s",
    "max pedal rate %/s",
    "reversals/km",
    "RTF",
    "reads+writes/s",
    "acc. pumping /10 s",
    "brake pumping /10 s",
    "cruise km",
    "cruise brakes/km",
];

/// One row of the table per run.
pub fn table_rows(runs: &[RunSummary]) -> Vec<[String; 19]> {
    runs.iter()
        .map(|run| {
            let m = run.metrics.as_ref();
            let status = if run.completed {
                "ok"
            } else if run.failed {
                "FAILED"
            } else {
                "stopped"
            };
            [
                run.scenario.clone(),
                run.controller_name().to_string(),
                status.to_string(),
                number(m.map(|m| m.rmsse_kmh), 2),
                number(m.map(|m| m.max_abs_error_kmh), 1),
                m.map_or("-".into(), |m| m.band.events.to_string()),
                number(m.map(|m| m.band.total_s), 1),
                number(m.and_then(|m| m.j2951.iwr_pct), 1),
                number(m.and_then(|m| m.j2951.ascr_pct), 1),
                number(m.map(|m| m.pedals.both_pressed_s), 2),
                number(m.and_then(|m| m.pedals.shortest_foot_transfer_s), 2),
                number(m.map(max_pedal_rate), 0),
                number(m.and_then(|m| m.pedals.pedal_reversals_per_km), 1),
                number(run.stats.as_ref().map(|s| s.real_time_factor), 0),
                number(
                    run.stats.as_ref().map(|s| s.reads_per_s + s.writes_per_s),
                    0,
                ),
                m.map_or("-".into(), |m| {
                    m.pedals.accelerator_pumping.max_reversals.to_string()
                }),
                m.map_or("-".into(), |m| {
                    m.pedals.brake_pumping.max_reversals.to_string()
                }),
                // Two decimals: a short stretch of a city cycle is tens of metres, and must not read as none.
                number(m.map(|m| m.pedals.steady_cruise.distance_km), 2),
                number(
                    m.and_then(|m| m.pedals.steady_cruise.brake_applications_per_km),
                    2,
                ),
            ]
        })
        .collect()
}

/// The table as aligned plain text, for the terminal.
pub fn text_table(runs: &[RunSummary]) -> String {
    let rows = table_rows(runs);
    let mut widths = TABLE_HEADER.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.chars().count());
        }
    }
    let mut text = String::new();
    let line = |cells: &[String], text: &mut String| {
        for (i, (cell, width)) in cells.iter().zip(&widths).enumerate() {
            if i > 0 {
                text.push_str("  ");
            }
            // Names left, numbers right.
            if i < 3 {
                let _ = write!(text, "{cell:<width$}");
            } else {
                let _ = write!(text, "{cell:>width$}");
            }
        }
        text.push('\n');
    };
    line(&TABLE_HEADER.map(String::from), &mut text);
    let rule: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
    line(&rule, &mut text);
    for row in &rows {
        line(row, &mut text);
    }
    text
}

/// The table as Markdown.
pub fn markdown_table(runs: &[RunSummary]) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "| {} |", TABLE_HEADER.join(" | "));
    let _ = writeln!(
        text,
        "|{}",
        TABLE_HEADER
            .iter()
            .enumerate()
            .map(|(i, _)| if i < 3 { "---|" } else { "---:|" })
            .collect::<String>()
    );
    for row in table_rows(runs) {
        let _ = writeln!(text, "| {} |", row.join(" | "));
    }
    text
}

/// Whether a run's metrics hold the WLTP-style bands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BandCheck {
    /// RMSSE < [`RMSSE_LIMIT_KMH`].
    pub rmsse_ok: bool,
    /// IWR within [`IWR_BAND_PCT`]; `None` when IWR is undefined (a target without inertial work, as on a
    /// constant-speed cycle).
    pub iwr_ok: Option<bool>,
}

/// The bands for one run's metrics.
pub fn band_check(metrics: &Metrics) -> BandCheck {
    BandCheck {
        rmsse_ok: metrics.rmsse_kmh < RMSSE_LIMIT_KMH,
        iwr_ok: metrics
            .j2951
            .iwr_pct
            .map(|iwr| (IWR_BAND_PCT.0..=IWR_BAND_PCT.1).contains(&iwr)),
    }
}

/// One line per scenario: the controller with the lowest RMSSE among its completed runs, and per controller
/// whether the RMSSE and IWR bands hold.
pub fn verdicts(runs: &[RunSummary]) -> Vec<String> {
    let mut scenarios: Vec<&str> = Vec::new();
    for run in runs {
        if !scenarios.contains(&run.scenario.as_str()) {
            scenarios.push(&run.scenario);
        }
    }
    scenarios
        .into_iter()
        .map(|scenario| {
            let of_scenario: Vec<&RunSummary> =
                runs.iter().filter(|r| r.scenario == scenario).collect();
            let best = of_scenario
                .iter()
                .filter(|r| r.completed)
                .filter_map(|r| r.metrics.as_ref().map(|m| (r, m.rmsse_kmh)))
                .filter(|(_, rmsse)| rmsse.is_finite())
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let mut line = match best {
                Some((run, rmsse)) if of_scenario.len() > 1 => format!(
                    "{scenario}: best {} (RMSSE {rmsse:.2} km/h)",
                    run.controller_name()
                ),
                Some((run, rmsse)) => format!(
                    "{scenario}: {} only (RMSSE {rmsse:.2} km/h)",
                    run.controller_name()
                ),
                None => format!("{scenario}: no completed run with metrics"),
            };
            let checks: Vec<String> = of_scenario
                .iter()
                .map(|run| match (&run.metrics, run.completed) {
                    (Some(metrics), true) => {
                        let check = band_check(metrics);
                        let word = |ok| if ok { "holds" } else { "misses" };
                        format!(
                            "{}: RMSSE < {RMSSE_LIMIT_KMH} {}, IWR in {}..+{} % {}",
                            run.controller_name(),
                            word(check.rmsse_ok),
                            IWR_BAND_PCT.0,
                            IWR_BAND_PCT.1,
                            check
                                .iwr_ok
                                .map_or("undefined (no inertial work in the target)", word)
                        )
                    }
                    _ => format!("{}: {}", run.controller_name(), run.outcome),
                })
                .collect();
            if !checks.is_empty() {
                line.push_str("; ");
                line.push_str(&checks.join("; "));
            }
            line
        })
        .collect()
}

/// The runs with time at full accelerator: their RMSSE and IWR outside it (a truck short of power is judged
/// there), beside the whole run's; empty when no run reaches full accelerator.
pub fn full_accelerator_table(runs: &[RunSummary]) -> String {
    let mut text = String::new();
    let rows: Vec<_> = runs
        .iter()
        .filter_map(|run| {
            let metrics = run.metrics.as_ref()?;
            Some((run, metrics, metrics.outside_full_accelerator.as_ref()?))
        })
        .collect();
    if rows.is_empty() {
        return text;
    }
    let _ = writeln!(
        text,
        "\n## Outside the time at full accelerator\n\nRuns that spend time at full accelerator, with RMSSE \
         and IWR on the 10 Hz points where the accelerator is below full (the acceptance of a truck that cannot \
         follow at full power is judged there; inertial work depends on the path, so that IWR is a guide).\n\n\
         | scenario | controller | at full accelerator s | RMSSE km/h | RMSSE outside km/h | IWR % | IWR outside % |\n\
         |---|---|---:|---:|---:|---:|---:|"
    );
    for (run, metrics, outside) in rows {
        let _ = writeln!(
            text,
            "| {} | {} | {:.1} | {:.2} | {:.2} | {} | {} |",
            run.scenario,
            run.controller_name(),
            outside.full_accelerator_s,
            metrics.rmsse_kmh,
            outside.rmsse_kmh,
            number(metrics.j2951.iwr_pct, 1),
            number(outside.iwr_pct, 1)
        );
    }
    text
}

/// The median real-time factor of each controller over the completed runs, and how many times slower the slowest
/// controller ran than the fastest: a ratio measured in one run, which carries over to another machine better
/// than the factors themselves (they follow the machine and its load). `None` without a completed run.
pub fn speed_summary(runs: &[RunSummary]) -> Option<String> {
    let mut by_controller: Vec<(&str, Vec<f64>)> = Vec::new();
    for run in runs.iter().filter(|r| r.completed) {
        let Some(factor) = run
            .stats
            .as_ref()
            .map(|s| s.real_time_factor)
            .filter(|f| f.is_finite() && *f > 0.0)
        else {
            continue;
        };
        match by_controller
            .iter_mut()
            .find(|(name, _)| *name == run.controller_name())
        {
            Some((_, factors)) => factors.push(factor),
            None => by_controller.push((run.controller_name(), vec![factor])),
        }
    }
    let medians: Vec<(&str, f64)> = by_controller
        .into_iter()
        .map(|(name, mut factors)| {
            factors.sort_by(f64::total_cmp);
            let middle = factors.len() / 2;
            let median = if factors.len() % 2 == 1 {
                factors[middle]
            } else {
                0.5 * (factors[middle - 1] + factors[middle])
            };
            (name, median)
        })
        .collect();
    let fastest = medians.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let slowest = medians.iter().min_by(|a, b| a.1.total_cmp(&b.1))?;
    let list: Vec<String> = medians
        .iter()
        .map(|(name, factor)| format!("{name} {factor:.0} x"))
        .collect();
    let mut text = format!(
        "median real-time factor per controller: {}",
        list.join(", ")
    );
    if medians.len() > 1 {
        let _ = write!(
            text,
            "; the slowest, {}, ran {:.0} x slower than the fastest, {}",
            slowest.0,
            fastest.1 / slowest.1,
            fastest.0
        );
    }
    Some(text)
}

/// `value` with a sign, for times relative to an event; `-` when there is none.
fn signed(value: Option<f64>, decimals: usize) -> String {
    value.map_or("-".to_string(), |v| format!("{v:+.decimals$}"))
}

/// One pedal's pumping in words.
fn pumping_words(pumping: &PedalPumping) -> String {
    match pumping.window_start_s {
        Some(start_s) => format!("{} from {start_s:.1} s", pumping.max_reversals),
        None => "0".to_string(),
    }
}

/// One trace's acceleration peaks in words.
fn peaks_words(peaks: &AccelerationPeaks) -> String {
    let at = |t: Option<f64>| t.map_or(String::new(), |t| format!(" at {t:.1} s"));
    format!(
        "+{:.2} m/s²{} / -{:.2} m/s²{}",
        peaks.max_acceleration_mps2,
        at(peaks.max_acceleration_at_s),
        peaks.max_deceleration_mps2,
        at(peaks.max_deceleration_at_s)
    )
}

/// A run's pumping, steady-cruise braking and acceleration peaks, for its section of the report (the thresholds
/// are the suite's, the defaults of [`MetricSettings`]).
fn calm_pedal_lines(metrics: &Metrics) -> String {
    let settings = MetricSettings::default();
    let pedals = &metrics.pedals;
    let cruise = &pedals.steady_cruise;
    let cruise_words = match cruise.brake_applications_per_km {
        Some(per_km) => format!(
            "{:.2} km in {:.0} s, {} brake applications ({per_km:.2}/km)",
            cruise.distance_km, cruise.duration_s, cruise.brake_applications
        ),
        None => "none".to_string(),
    };
    format!(
        "\nPumping (most reversals beyond {} % in {} s): accelerator {}, brake {}. Steady cruise on a flat road \
         (desired speed steady for {} s{}): {cruise_words}.\n\nLargest acceleration / deceleration on the J2951 \
         smoothed traces: driven {}; target {}.\n",
        settings.pumping_reversal_min_pct,
        settings.pumping_window_s,
        pumping_words(&pedals.accelerator_pumping),
        pumping_words(&pedals.brake_pumping),
        settings.steady_hold_s,
        if cruise.grade_recorded {
            ""
        } else {
            ", grade not recorded: taken as flat"
        },
        peaks_words(&metrics.accelerations.driven),
        peaks_words(&metrics.accelerations.target)
    )
}

/// Whether the pumping target is waived for a run: a fault scenario (its name says `fault`, as every fault
/// scenario of the suite is named, or it sets faults).
fn is_fault_run(run: &RunSummary) -> bool {
    run.scenario.contains("fault") || !run.faults.is_empty()
}

/// Issue 12's calm-pedal targets and the runs that miss them: pumping at most [`PUMPING_LIMIT_PER_WINDOW`] per
/// pedal outside fault scenarios, no brake application at steady cruise on a flat road, and per scenario the
/// MPC's reversals per km no higher than the PI + FF human's, with the lowest RMSSE still the MPC's.
pub fn calm_pedal_misses(runs: &[RunSummary]) -> String {
    let settings = MetricSettings::default();
    let with_metrics: Vec<(&RunSummary, &Metrics)> = runs
        .iter()
        .filter_map(|run| run.metrics.as_ref().map(|m| (run, m)))
        .collect();
    let label = |run: &RunSummary| format!("{}/{}", run.scenario, run.controller_name());
    let pumping = |run: &RunSummary, m: &Metrics| {
        let pedals = [
            ("accelerator", &m.pedals.accelerator_pumping),
            ("brake", &m.pedals.brake_pumping),
        ];
        let over: Vec<String> = pedals
            .iter()
            .filter(|(_, p)| p.max_reversals > PUMPING_LIMIT_PER_WINDOW)
            .map(|(name, p)| format!("{name} {}", pumping_words(p)))
            .collect();
        (!over.is_empty()).then(|| format!("{} ({})", label(run), over.join(", ")))
    };
    let pumping_misses: Vec<String> = with_metrics
        .iter()
        .filter(|(run, _)| !is_fault_run(run))
        .filter_map(|(run, m)| pumping(run, m))
        .collect();
    let pumping_in_faults: Vec<String> = with_metrics
        .iter()
        .filter(|(run, _)| is_fault_run(run))
        .filter_map(|(run, m)| pumping(run, m))
        .collect();
    let cruise_misses: Vec<String> = with_metrics
        .iter()
        .filter(|(_, m)| m.pedals.steady_cruise.brake_applications > 0)
        .map(|(run, m)| {
            let cruise = &m.pedals.steady_cruise;
            format!(
                "{} ({} in {:.2} km, {}/km)",
                label(run),
                cruise.brake_applications,
                cruise.distance_km,
                number(cruise.brake_applications_per_km, 2)
            )
        })
        .collect();
    let mut reversal_misses = Vec::new();
    let mut rmsse_misses = Vec::new();
    let mut scenarios: Vec<&str> = Vec::new();
    for (run, _) in &with_metrics {
        if !scenarios.contains(&run.scenario.as_str()) {
            scenarios.push(&run.scenario);
        }
    }
    for scenario in scenarios {
        let of = |controller: &str| {
            with_metrics
                .iter()
                .find(|(run, _)| run.scenario == scenario && run.controller_name() == controller)
                .map(|(_, m)| *m)
        };
        let (Some(mpc), Some(human)) = (of(MPC), of(PI_FF_HUMAN)) else {
            continue;
        };
        if let (Some(mpc_per_km), Some(human_per_km)) = (
            mpc.pedals.pedal_reversals_per_km,
            human.pedals.pedal_reversals_per_km,
        ) {
            if mpc_per_km > human_per_km {
                reversal_misses.push(format!(
                    "{scenario} ({MPC} {mpc_per_km:.1}, {PI_FF_HUMAN} {human_per_km:.1})"
                ));
            }
        }
        let best = with_metrics
            .iter()
            .filter(|(run, m)| run.scenario == scenario && m.rmsse_kmh.is_finite())
            .min_by(|a, b| a.1.rmsse_kmh.total_cmp(&b.1.rmsse_kmh));
        if let Some((run, m)) = best.filter(|(run, _)| run.controller_name() != MPC) {
            rmsse_misses.push(format!(
                "{scenario} (best {} {:.2}, {MPC} {:.2} km/h)",
                run.controller_name(),
                m.rmsse_kmh,
                mpc.rmsse_kmh
            ));
        }
    }
    let list = super::listed;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "\n## Calm pedals\n\nIssue 12's targets: at most {PUMPING_LIMIT_PER_WINDOW} reversals beyond {} % of \
         travel in any {} s per pedal outside fault scenarios (named `fault`, or setting faults); no brake \
         application at steady cruise on a flat road (desired speed at least {} km/h with a slope below {} m/s² \
         for {} s, |grade| at most {}); the {MPC}'s pedal reversals per km no higher than the {PI_FF_HUMAN}'s, \
         with the lowest RMSSE still the {MPC}'s. Runs that miss them:\n",
        settings.pumping_reversal_min_pct,
        settings.pumping_window_s,
        settings.cruise_min_speed_kmh,
        settings.steady_slope_max_mps2,
        settings.steady_hold_s,
        settings.flat_grade_max
    );
    let _ = writeln!(
        text,
        "- pumping over {PUMPING_LIMIT_PER_WINDOW} per {} s: {}",
        settings.pumping_window_s,
        list(&pumping_misses)
    );
    let _ = writeln!(
        text,
        "- brake applications at steady cruise: {}",
        list(&cruise_misses)
    );
    let _ = writeln!(
        text,
        "- {MPC} reversals/km above {PI_FF_HUMAN}'s: {}",
        list(&reversal_misses)
    );
    let _ = writeln!(
        text,
        "- lowest RMSSE not the {MPC}'s: {}",
        list(&rmsse_misses)
    );
    let _ = writeln!(
        text,
        "- pumping over {PUMPING_LIMIT_PER_WINDOW} in fault scenarios (no target): {}",
        list(&pumping_in_faults)
    );
    text
}

/// The suite report: table, verdicts, and per run its outcome, faults, figures and links to its files.
pub fn markdown_report(
    runs: &[RunSummary],
    suite_wall_time_s: f64,
    machine: &str,
    notes: &[String],
) -> String {
    let mut text = String::new();
    let _ = writeln!(text, "# Scenario suite\n");
    let _ = writeln!(
        text,
        "{} runs, {} completed, {} failed; suite wall time {suite_wall_time_s:.1} s on {machine}.\n",
        runs.len(),
        runs.iter().filter(|r| r.completed).count(),
        runs.iter().filter(|r| r.failed).count()
    );
    if let Some(speeds) = speed_summary(runs) {
        let _ = writeln!(text, "{speeds}.\n");
    }
    let _ = writeln!(
        text,
        "RMSSE on the SAE J2951 10 Hz smoothed traces; violations of the ±2 km/h / ±1 s band (time at full \
         accelerator below the band excluded); RTF = simulated time / wall time; reads+writes/s = values \
         passed through fmi2Get*/fmi2Set* per simulated second (the thesis's simulator allowed 1000).\n"
    );
    text.push_str(&markdown_table(runs));
    text.push_str(&full_accelerator_table(runs));
    let _ = writeln!(text, "\n## Verdicts\n");
    for line in verdicts(runs) {
        let _ = writeln!(text, "- {line}");
    }
    text.push_str(&calm_pedal_misses(runs));
    text.push_str(&super::anticipation_section(runs));
    for note in notes {
        let _ = writeln!(text, "\nNote: {note}");
    }
    let _ = writeln!(text, "\n## Runs");
    for run in runs {
        let _ = writeln!(text, "\n### {} / {}\n", run.scenario, run.controller_name());
        let _ = writeln!(text, "Outcome: {}.", run.outcome);
        if !run.faults.is_empty() {
            let _ = writeln!(text, "\nFaults: {}.", run.faults.join(", "));
        }
        if let Some(stats) = &run.stats {
            let _ = writeln!(
                text,
                "\nSimulated {:.1} s in {:.2} s (RTF {:.0}); {} doSteps; {:.0} reads/s, {:.0} writes/s \
                 ({:.0}/s exchanged between the FMUs and the sources); {} warnings.",
                stats.simulated_time_s,
                stats.wall_time_s,
                stats.real_time_factor,
                stats.do_steps,
                stats.reads_per_s,
                stats.writes_per_s,
                stats.exchanged_per_s,
                stats.warnings
            );
        }
        if let Some(metrics) = &run.metrics {
            if !metrics.steps.is_empty() {
                let _ = writeln!(
                    text,
                    "\n| step at s | from km/h | to km/h | rise s | overshoot km/h | settling s | steady error km/h | first action s |\n|---:|---:|---:|---:|---:|---:|---:|---:|"
                );
                for step in &metrics.steps {
                    let _ = writeln!(
                        text,
                        "| {:.1} | {:.1} | {:.1} | {} | {:.2} | {} | {:.3} | {} |",
                        step.start_s,
                        step.from_kmh,
                        step.to_kmh,
                        number(step.rise_time_s, 1),
                        step.overshoot_kmh,
                        number(step.settling_time_s, 1),
                        step.steady_state_error_kmh,
                        signed(step.first_action_s, 2)
                    );
                }
            }
            text.push_str(&calm_pedal_lines(metrics));
        }
        for note in &run.notes {
            let _ = writeln!(text, "\nNote: {note}");
        }
        let _ = writeln!(
            text,
            "\nFiles: [trace.csv]({0}/trace.csv), [metrics.json]({0}/metrics.json){1}",
            run.folder,
            if run.has_plot {
                format!(", [plot.png]({}/plot.png)", run.folder)
            } else {
                String::new()
            }
        );
        if run.has_plot {
            let _ = writeln!(
                text,
                "\n![{} {}]({}/plot.png)",
                run.scenario,
                run.controller_name(),
                run.folder
            );
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    fn timed(controller: &str, real_time_factor: f64) -> RunSummary {
        let mut run = RunSummary::not_started("s", Some(controller), String::new());
        run.completed = true;
        run.stats = Some(fmi_host::cosim::RunStats {
            simulated_time_s: 600.0,
            base_tick_s: 0.01,
            wall_time_s: 600.0 / real_time_factor,
            loop_wall_time_s: 600.0 / real_time_factor,
            real_time_factor,
            do_steps: 0,
            reads: 0,
            writes: 0,
            reads_per_s: 0.0,
            writes_per_s: 0.0,
            exchanged_per_s: 0.0,
            warnings: 0,
        });
        run
    }

    /// A run of `scenario` with `controller` over 60 s at a steady 20 m/s (0.5 m/s slower for `slower`), with
    /// its metrics.
    fn driven(
        scenario: &str,
        controller: &str,
        slower: bool,
        accelerator_pct: impl Fn(f64) -> f64,
        brake_pct: impl Fn(f64) -> f64,
    ) -> RunSummary {
        let mut trace = drive_metrics::metrics::Trace::with_capacity(6001);
        for k in 0..=6000 {
            let t = k as f64 * 0.01;
            trace.time_s.push(t);
            trace.desired_speed_mps.push(20.0);
            trace.speed_mps.push(if slower { 19.5 } else { 20.0 });
            trace.accelerator_pct.push(accelerator_pct(t));
            trace.brake_pct.push(brake_pct(t));
            trace.gear.push(12.0);
        }
        let mut run = RunSummary::not_started(scenario, Some(controller), String::new());
        run.completed = true;
        run.metrics = Some(Metrics::compute(&trace, &MetricSettings::default()).unwrap());
        run
    }

    /// Between 20 and 30 % with turning points every 1.5 s: 7 reversals in 10 s.
    fn pumping_pct(t: f64) -> f64 {
        20.0 + 10.0 * (1.0 - (2.0 * (t / 3.0).fract() - 1.0).abs())
    }

    #[test]
    fn calm_pedal_misses_name_each_target_and_spare_the_fault_scenarios() {
        let runs = vec![
            driven("cycle", "mpc", false, pumping_pct, |_| 0.0),
            driven("cycle", "pi_ff_human", false, |_| 30.0, |_| 0.0),
            driven(
                "cycle",
                "pid",
                true,
                |_| 30.0,
                |t| {
                    if (40.0..41.0).contains(&t) {
                        10.0
                    } else {
                        0.0
                    }
                },
            ),
            driven("fault_cycle", "pid", true, pumping_pct, |_| 0.0),
            driven("fault_cycle", "mpc", false, |_| 30.0, |_| 0.0),
            driven("fault_cycle", "pi_ff_human", false, |_| 30.0, |_| 0.0),
        ];
        let text = calm_pedal_misses(&runs);
        let line = |start: &str| {
            text.lines()
                .find(|l| l.starts_with(start))
                .unwrap_or_else(|| panic!("no line `{start}` in\n{text}"))
                .to_string()
        };
        assert_eq!(
            line("- pumping over 4 per 10 s:"),
            "- pumping over 4 per 10 s: cycle/mpc (accelerator 7 from 1.5 s)"
        );
        assert!(
            line("- brake applications at steady cruise:")
                .ends_with(": cycle/pid (1 in 0.68 km, 1.47/km)"),
            "{text}"
        );
        assert!(
            line("- mpc reversals/km above").contains(": cycle (mpc "),
            "{text}"
        );
        assert_eq!(
            line("- lowest RMSSE not the mpc's:"),
            "- lowest RMSSE not the mpc's: none"
        );
        assert_eq!(
            line("- pumping over 4 in fault scenarios"),
            "- pumping over 4 in fault scenarios (no target): fault_cycle/pid (accelerator 7 from 1.5 s)"
        );
    }

    #[test]
    fn the_suite_table_appends_the_pumping_and_cruise_columns() {
        let runs = [driven("cycle", "pid", false, pumping_pct, |_| 0.0)];
        let row = &table_rows(&runs)[0];
        assert_eq!(TABLE_HEADER[12], "reversals/km");
        assert_eq!(TABLE_HEADER[14], "reads+writes/s");
        assert_eq!(&row[15..], ["7", "0", "0.70", "0.00"]);
        // Without steady cruise the cell is empty, not 0.
        let mut stop = driven("cycle", "pid", false, |_| 0.0, |_| 0.0);
        if let Some(m) = stop.metrics.as_mut() {
            m.pedals.steady_cruise.brake_applications_per_km = None;
        }
        assert_eq!(table_rows(&[stop])[0][18], "-");
    }

    #[test]
    fn the_speed_summary_gives_each_controllers_median_and_the_ratio_of_the_extremes() {
        let mut runs = vec![
            timed("pid", 7000.0),
            timed("mpc", 190.0),
            timed("pid", 9000.0),
            timed("mpc", 210.0),
            timed("pid", 8000.0),
        ];
        // A run that did not complete says nothing of the speed.
        runs.push(RunSummary::not_started("s", Some("pi_ff"), "no".into()));
        assert_eq!(
            speed_summary(&runs).as_deref(),
            Some(
                "median real-time factor per controller: pid 8000 x, mpc 200 x; the slowest, mpc, ran 40 x \
                 slower than the fastest, pid"
            )
        );
        assert_eq!(speed_summary(&runs[5..]), None);
    }
}
