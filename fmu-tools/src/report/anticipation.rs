//! The suite report's anticipation section (issue 12): steps acted on earlier than the controller's lead plus
//! the band's time tolerance, and the scenarios whose desired speed asks for more than the driver's comfort
//! limits (which the driver follows as given up to `ramp_follow_limit`, at the comfort limits beyond).

use std::fmt::Write;

use driver_model::reference_shaping::ANTICIPATION_S;
use driver_model::{ControllerKind, DriverSettings};

use super::RunSummary;

/// The lead a controller of the suite (an item or a variant, `pi_ff_human`) aims with at the driver's defaults
/// \[s\]: the MPC's `mpc_lead`, every other controller's `reference_lead` (the suite's scenarios set neither).
pub fn default_lead_s(controller: &str) -> f64 {
    let mut settings = DriverSettings::DEFAULT;
    if let Some(kind) = ControllerKind::ALL.into_iter().find(|k| {
        k.name() == controller
            || k.variants()
                .iter()
                .any(|variant| variant.name == controller)
    }) {
        settings.controller = kind;
    }
    settings.acting_lead_s()
}

/// The section: early actions per run, and per scenario the target's acceleration peaks beyond the comfort
/// limits at the driver's defaults (the largest limits, those at low speed).
pub fn anticipation_section(runs: &[RunSummary]) -> String {
    let common = DriverSettings::DEFAULT.common;
    let mut early = Vec::new();
    let mut demanding: Vec<String> = Vec::new();
    let mut seen_scenarios: Vec<&str> = Vec::new();
    for run in runs {
        let Some(metrics) = &run.metrics else {
            continue;
        };
        let allowed_s = default_lead_s(run.controller_name()) + ANTICIPATION_S;
        let sample_s = common.sample_time_s;
        for step in &metrics.steps {
            if let Some(first_s) = step.first_action_s.filter(|a| *a < -allowed_s - sample_s) {
                early.push(format!(
                    "{}/{} (step at {:.1} s: {first_s:+.2} s, allowed -{allowed_s:.2} s)",
                    run.scenario,
                    run.controller_name(),
                    step.start_s
                ));
            }
        }
        if seen_scenarios.contains(&run.scenario.as_str()) {
            continue;
        }
        seen_scenarios.push(&run.scenario);
        let target = &metrics.accelerations.target;
        let up = target.max_acceleration_mps2 > common.comfort_acceleration_mps2;
        let down = target.max_deceleration_mps2 > common.comfort_deceleration_mps2;
        if up || down {
            let kind = if target
                .max_acceleration_mps2
                .max(target.max_deceleration_mps2)
                > common.ramp_follow_limit_mps2
            {
                "steps: followed at the comfort limits"
            } else {
                "ramps: followed as given"
            };
            demanding.push(format!(
                "{} (up to {:.2} m/s², down to {:.2} m/s²; {kind})",
                run.scenario, target.max_acceleration_mps2, target.max_deceleration_mps2
            ));
        }
    }
    let list = super::listed;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "\n## Anticipation and comfort\n\nIssue 12's targets: no controller acts on a step of the desired speed \
         earlier than its lead (`reference_lead` {:.2} s, the MPC's `mpc_lead` {:.2} s, at the defaults) plus \
         the band's {ANTICIPATION_S} s; a step is followed at the comfort limits ({:.2} m/s² up, {:.2} m/s² \
         down at low speed, less above as VECTO's driver), the trace's own ramps up to {:.1} m/s² as given.\n",
        common.reference_lead_s,
        default_lead_s("mpc"),
        common.comfort_acceleration_mps2,
        common.comfort_deceleration_mps2,
        common.ramp_follow_limit_mps2
    );
    let _ = writeln!(text, "- acted early: {}", list(&early));
    let _ = writeln!(
        text,
        "- targets beyond the comfort limits (peaks on the 10 Hz trace): {}",
        list(&demanding)
    );
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use drive_metrics::metrics::{MetricSettings, Metrics, Trace};

    /// A run at rest until a step to 10 m/s at 30 s (a 10 ms ramp), the accelerator pressed from `press_s`
    /// and the speed following at 1 m/s² from the step.
    fn stepped(controller: &str, press_s: f64) -> RunSummary {
        let mut trace = Trace::with_capacity(6001);
        for k in 0..=6000 {
            let t = k as f64 * 0.01;
            trace.time_s.push(t);
            trace
                .desired_speed_mps
                .push(if t >= 30.0 { 10.0 } else { 0.0 });
            trace.speed_mps.push((t - 30.0).clamp(0.0, 10.0));
            trace
                .accelerator_pct
                .push(if t >= press_s { 40.0 } else { 0.0 });
            trace.brake_pct.push(0.0);
            trace.gear.push(1.0);
        }
        let mut run = RunSummary::not_started("steps", Some(controller), String::new());
        run.completed = true;
        run.metrics = Some(Metrics::compute(&trace, &MetricSettings::default()).expect("metrics"));
        run
    }

    fn line(text: &str, start: &str) -> String {
        text.lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("no line `{start}` in\n{text}"))
            .to_string()
    }

    #[test]
    fn a_press_earlier_than_the_lead_and_the_tolerance_is_listed_with_its_controllers_allowance() {
        // The PID may act 1.5 s early (reference_lead 0.5 s + 1 s), the MPC 1.1 s (mpc_lead 0.1 s + 1 s).
        let runs = [
            stepped("pid", 28.3),
            stepped("pid_calm", 28.8),
            stepped("mpc", 28.8),
            stepped("pi_ff", 29.0),
        ];
        let text = anticipation_section(&runs);
        let early = line(&text, "- acted early:");
        assert!(early.contains("steps/pid (step at"), "{text}");
        assert!(early.contains("allowed -1.50 s"), "{text}");
        assert!(early.contains("steps/mpc (step at"), "{text}");
        assert!(early.contains("allowed -1.10 s"), "{text}");
        assert!(
            !early.contains("pi_ff") && !early.contains("pid_calm"),
            "{text}"
        );
    }

    #[test]
    fn a_step_in_the_target_is_named_as_beyond_the_comfort_limits() {
        let text = anticipation_section(&[stepped("pid", 30.0)]);
        assert!(
            line(&text, "- targets beyond the comfort limits").contains("steps (up to ")
                && text.contains("steps: followed at the comfort limits"),
            "{text}"
        );
        assert_eq!(line(&text, "- acted early:"), "- acted early: none");
    }
}
