//! The driver's settings: [`DriverSettings`] holds the controller's kind, the [`CommonSettings`] every
//! controller runs with (sample time, preview, reaction time, human limits, gear stimuli, the vehicle the driver
//! knows) and one settings struct per controller (see [`crate::controllers`]). Each struct is plain, one doc
//! line per field, with its `DEFAULT` and its parameter table (FMU name, range, unit, description, see
//! [`crate::parameters`]): [`DriverSettings::validate`] checks every table and then the conflicts between
//! settings, the FMU declares the tables' rows as its parameters. Why each default is what it is: `docs/driver.md`.

use serde::{Deserialize, Serialize};

use crate::io::PREVIEW_POINTS;
use crate::parameters::{parameter_table, Parameter, ParameterTable, SettingsHost};
use crate::perception::delay_samples;
use crate::{ControllerKind, DriverSettings, SettingsError, SettingsProblem};

/// What every controller runs with: the driver's sample time and preview, its reaction time and human limits,
/// the gear stimuli, and the vehicle figures it estimates the gear from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CommonSettings {
    /// Driver's own sample time \[s\]; the pedals are held between samples.
    pub sample_time_s: f64,
    /// Spacing of the preview inputs `desired_speed_ahead_k` \[s\].
    pub preview_step_s: f64,
    /// How far ahead of now the driver takes the desired speed it aims at \[s\] (the reaction time is made up
    /// for on top of it).
    pub reference_lead_s: f64,
    /// Conditional integration: the integrators (both PIDs, the PI) move only while |error| is below this
    /// \[m/s\].
    pub integration_band_mps: f64,
    /// Time to move the foot between the pedals \[s\].
    pub foot_transfer_time_s: f64,
    /// Largest pressing rate of either pedal [%/s].
    pub pedal_press_rate_pct_per_s: f64,
    /// Largest releasing rate of either pedal [%/s].
    pub pedal_release_rate_pct_per_s: f64,
    /// Reaction time on everything the driver perceives \[s\], rounded up to whole samples.
    pub reaction_time_s: f64,
    /// Gear stimuli: time in neutral with the gas pressed that counts as stuck \[s\].
    pub neutral_stuck_time_s: f64,
    /// Gear stimuli: once stuck, how long the gas stays at 0 after a gear is engaged again \[s\].
    pub neutral_retry_wait_s: f64,
    /// Dynamic tyre radius \[m\], to estimate the total ratio from engine speed and speed.
    pub tyre_radius_m: f64,
    /// Total ratio (gear x final drive) assumed below 1 m/s, where it cannot be measured [-].
    pub start_total_ratio: f64,
    /// Whether the desired speed is shaped as a person would follow it (`reference_shaping`): steps at the
    /// comfort limits and seen no earlier than the lead + 1 s, the trace's own ramps as given.
    pub comfort_shaping: bool,
    /// Comfort acceleration up to 25 km/h \[m/s²\]; less above, as VECTO's driver model.
    pub comfort_acceleration_mps2: f64,
    /// Comfort deceleration up to 50 km/h \[m/s²\]; less above, as VECTO's driver model.
    pub comfort_deceleration_mps2: f64,
    /// Ramps of the desired speed up to this steep are followed as given, steeper changes at the comfort
    /// limits \[m/s²\].
    pub ramp_follow_limit_mps2: f64,
}

impl CommonSettings {
    /// The defaults (`docs/driver.md` gives each one's source).
    pub const DEFAULT: Self = Self {
        sample_time_s: 0.02,
        preview_step_s: 0.5,
        reference_lead_s: 0.5,
        integration_band_mps: 1.0,
        foot_transfer_time_s: 0.4,
        pedal_press_rate_pct_per_s: 100.0,
        pedal_release_rate_pct_per_s: 200.0,
        reaction_time_s: 0.16,
        neutral_stuck_time_s: 2.0,
        neutral_retry_wait_s: 1.0,
        tyre_radius_m: 0.492,
        start_total_ratio: 24.13,
        comfort_shaping: true,
        comfort_acceleration_mps2: 1.0,
        comfort_deceleration_mps2: 1.0,
        ramp_follow_limit_mps2: 3.0,
    };

    /// The farthest the preview reaches \[s\]: `PREVIEW_POINTS` x `preview_step_s`.
    pub fn preview_horizon_s(&self) -> f64 {
        PREVIEW_POINTS as f64 * self.preview_step_s
    }
}

impl Default for CommonSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

parameter_table!(CommonSettings, common, [
        real(sample_time_s, "sample_time", 101, 0.001, 1.0, "s",
            "Driver's own sample time, {range}; the pedals hold between samples"),
        real(preview_step_s, "preview_step", 102, 0.05, 2.0, "s",
            "Spacing of the preview inputs desired_speed_ahead_k, {range}"),
        real(reference_lead_s, "reference_lead", 103, 0.0, 10.0, "s",
            "How far ahead of now the driver takes the desired speed it aims at, {range}"),
        real(integration_band_mps, "integration_band", 112, 0.01, 100.0, "m/s",
            "The integrators (PIDs, PI) move only while the speed error is below this, {range}"),
        real(foot_transfer_time_s, "foot_transfer_time", 116, 0.0, 5.0, "s",
            "Time to move the foot from one pedal to the other, {range}"),
        real(pedal_press_rate_pct_per_s, "pedal_press_rate", 117, 1.0, 10_000.0, "%/s",
            "Fastest pressing of either pedal, {range}"),
        real(pedal_release_rate_pct_per_s, "pedal_release_rate", 118, 1.0, 10_000.0, "%/s",
            "Fastest releasing of either pedal, {range}"),
        real(reaction_time_s, "reaction_time", 119, 0.0, 1.0, "s",
            "Reaction time on everything the driver perceives, {range}; rounded up to whole samples"),
        real(neutral_stuck_time_s, "neutral_stuck_time", 120, 0.1, 60.0, "s",
            "Time in neutral with the gas pressed that counts as a stuck gearbox, {range}"),
        real(neutral_retry_wait_s, "neutral_retry_wait", 121, 0.0, 600.0, "s",
            "Once stuck: how long the gas stays at 0 after a gear is engaged again, {range}"),
        real(tyre_radius_m, "tyre_radius", 134, 0.2, 1.5, "m",
            "Dynamic tyre radius, to estimate the total ratio from engine speed and speed, {range}"),
        real(start_total_ratio, "start_total_ratio", 135, 1.0, 200.0, "1",
            "Total ratio (gear x final drive) assumed below 1 m/s, {range}"),
        boolean(comfort_shaping, "comfort_shaping", 154,
            "Follow steps of the desired speed at the comfort limits, seen no earlier than the lead + 1 s"),
        real(comfort_acceleration_mps2, "comfort_acceleration", 155, 0.1, 5.0, "m/s2",
            "Comfort acceleration up to 25 km/h (less above, as VECTO's driver), {range}"),
        real(comfort_deceleration_mps2, "comfort_deceleration", 156, 0.1, 8.0, "m/s2",
            "Comfort deceleration up to 50 km/h (less above, as VECTO's driver), {range}"),
        real(ramp_follow_limit_mps2, "ramp_follow_limit", 157, 0.0, 20.0, "m/s2",
            "Desired-speed ramps up to this steep are followed as given, steeper ones at the comfort limits, {range}"),
]);

/// Every parameter of the driver: the common ones, then each controller's in the order of
/// [`ControllerKind::ALL`] (the order [`DriverSettings::validate`] reports them in).
pub fn all_parameters<H: SettingsHost>() -> Vec<Parameter<H>> {
    let mut parameters = CommonSettings::parameters();
    for kind in ControllerKind::ALL {
        parameters.extend(kind.parameters());
    }
    parameters
}

/// What a controller's conflict checks (`ControllerSettings::conflicts`) get: the settings, whether that
/// controller is the one selected, and which values are in range (a conflict is looked at only when the
/// values it combines are each in range, so one wrong value is reported once).
pub struct Conflicts<'a> {
    settings: &'a DriverSettings,
    out_of_range: &'a [SettingsProblem],
    selected: bool,
    found: Vec<SettingsProblem>,
}

impl Conflicts<'_> {
    /// The settings being checked.
    pub fn settings(&self) -> &DriverSettings {
        self.settings
    }

    /// Whether the controller being checked is the selected one (most conflicts matter only then).
    pub fn selected(&self) -> bool {
        self.selected
    }

    /// Whether each of these FMU variables is in its range.
    pub fn in_range(&self, names: &[&str]) -> bool {
        names
            .iter()
            .all(|name| self.out_of_range.iter().all(|p| p.parameter != *name))
    }

    /// Whether the controller checked next is the selected one.
    pub(crate) fn set_selected(&mut self, selected: bool) {
        self.selected = selected;
    }

    /// Reports a conflict.
    pub fn push(&mut self, problem: SettingsProblem) {
        self.found.push(problem);
    }

    /// How far ahead of what it perceives the driver reads the preview for its perception's lateness: the
    /// reaction time in whole samples \[s\] (0 without the human limits), and how a message explains it
    /// (`"reaction_time 0.16 s in whole samples + "`, or empty). `None` when `sample_time`, `preview_step` or
    /// `reaction_time` is out of range (no reach can be checked).
    pub fn preview_lateness(&self) -> Option<(f64, String)> {
        if !self.in_range(&["sample_time", "preview_step", "reaction_time"]) {
            return None;
        }
        let common = &self.settings.common;
        if !self.settings.applies_human_limits() {
            return Some((0.0, String::new()));
        }
        // The driver rounds the reaction time up to whole samples: check what it will really read.
        let reaction_s = delay_samples(common.reaction_time_s, common.sample_time_s) as f64
            * common.sample_time_s;
        Some((
            reaction_s,
            format!("reaction_time {} s in whole samples + ", tidy(reaction_s)),
        ))
    }

    /// How much the preview covers, as a message says it.
    pub fn preview_covers(&self) -> String {
        format!(
            "it covers only {} s ({PREVIEW_POINTS} x preview_step)",
            tidy(self.settings.common.preview_horizon_s())
        )
    }
}

impl Default for DriverSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl DriverSettings {
    /// The defaults with `controller` selected.
    pub fn with_controller(controller: ControllerKind) -> Self {
        Self {
            controller,
            ..Self::DEFAULT
        }
    }

    /// Checks every parameter against its range ([`all_parameters`]) and then the conflicts between
    /// settings, and reports every problem found at once, each naming its FMU variable. A conflict is looked
    /// at only when the values it combines are each in range, so one wrong value is reported once.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let mut problems: Vec<SettingsProblem> = all_parameters::<DriverSettings>()
            .iter()
            .filter_map(|parameter| parameter.check(self).err())
            .collect();
        let mut conflicts = Conflicts {
            settings: self,
            out_of_range: &problems,
            selected: false,
            found: Vec::new(),
        };
        self.controller_conflicts(&mut conflicts);
        conflicts.set_selected(true);
        reference_lead_conflict(&mut conflicts);
        let found = conflicts.found;
        problems.extend(found);
        if problems.is_empty() {
            Ok(())
        } else {
            Err(SettingsError { problems })
        }
    }
}

/// The driver reads the preview up to its lateness + `reference_lead` (+ what the controller reads past it,
/// the feed-forward's window): the preview must cover it.
fn reference_lead_conflict(conflicts: &mut Conflicts<'_>) {
    let Some((lateness_s, lateness)) = conflicts.preview_lateness() else {
        return;
    };
    let settings = conflicts.settings;
    let (window_s, window) = match settings.preview_past_lead() {
        None => (0.0, String::new()),
        Some((window_s, name)) => {
            if !conflicts.in_range(&[name]) {
                return;
            }
            (window_s, format!(" + {name} {window_s} s"))
        }
    };
    if !conflicts.in_range(&["reference_lead"]) {
        return;
    }
    let horizon_s = settings.common.preview_horizon_s();
    let needed_s = lateness_s + settings.common.reference_lead_s + window_s;
    if needed_s > horizon_s + 1e-9 {
        let covers = conflicts.preview_covers();
        conflicts.push(SettingsProblem {
            parameter: "reference_lead",
            message: format!(
                "the driver would read the preview {} s ahead ({lateness}reference_lead {} s{window}) \
                 but {covers}: lower reference_lead or raise preview_step",
                tidy(needed_s),
                settings.common.reference_lead_s
            ),
        });
    }
}

/// A sum of times as a message shows it: rounded to the microsecond, so 5.0600000000000005 reads 5.06.
pub fn tidy(time_s: f64) -> f64 {
    (time_s * 1e6).round() / 1e6
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controllers::mpc::MpcSettings;
    use crate::controllers::pid_driver::PidSettings;
    use crate::parameters::ParameterKind;

    #[test]
    fn defaults_are_valid() {
        DriverSettings::default().validate().unwrap();
        for controller in ControllerKind::ALL {
            let settings = DriverSettings {
                controller,
                ..Default::default()
            };
            settings.validate().unwrap();
        }
    }

    #[test]
    fn out_of_range_settings_are_refused_naming_the_fmu_variable() {
        type Spoil = fn(&mut DriverSettings);
        let cases: [(&str, Spoil); 9] = [
            ("sample_time", |s| s.common.sample_time_s = 0.0),
            ("sample_time", |s| s.common.sample_time_s = f64::NAN),
            ("gas_kp", |s| s.pid.gas_kp = -1.0),
            ("brake_kd", |s| s.pid.brake_kd = f64::INFINITY),
            ("lock_threshold", |s| s.pid.lock_threshold_pct = 80.0),
            ("foot_transfer_time", |s| {
                s.common.foot_transfer_time_s = -0.1
            }),
            ("reaction_time", |s| s.common.reaction_time_s = 2.0),
            ("ff_mass", |s| s.pi_ff.mass_kg = 0.0),
            ("ff_acceleration_window", |s| {
                s.pi_ff.acceleration_window_s = 0.0
            }),
        ];
        for (parameter, spoil) in cases {
            let mut settings = DriverSettings::default();
            spoil(&mut settings);
            let error = settings.validate().unwrap_err();
            assert_eq!(error.parameters(), [parameter], "{error}");
            assert!(
                error
                    .to_string()
                    .starts_with(&format!("parameter `{parameter}`: ")),
                "{error}"
            );
        }
    }

    #[test]
    fn out_of_range_mpc_settings_are_refused_naming_the_fmu_variable() {
        type Spoil = fn(&mut DriverSettings);
        let cases: [(&str, Spoil); 9] = [
            ("mpc_horizon", |s| s.mpc.horizon_s = 0.1),
            ("mpc_control_moves", |s| s.mpc.control_moves = 0),
            ("mpc_control_moves", |s| s.mpc.control_moves = 31),
            ("mpc_speed_weight", |s| s.mpc.speed_weight = -1.0),
            ("mpc_pedal_change_weight", |s| {
                s.mpc.pedal_change_weight = f64::NAN
            }),
            ("mpc_error_decay", |s| s.mpc.error_decay_s = 0.0),
            ("mpc_speed_noise", |s| s.mpc.speed_noise_mps = 0.0),
            ("mpc_max_iterations", |s| s.mpc.max_iterations = 0),
            ("mpc_speed_weight", |s| {
                s.mpc.speed_weight = 0.0;
                s.mpc.gas_weight = 0.0;
                s.mpc.brake_weight = 0.0;
            }),
        ];
        for (parameter, spoil) in cases {
            let mut settings = DriverSettings::default();
            spoil(&mut settings);
            let error = settings.validate().unwrap_err();
            assert_eq!(error.parameters(), [parameter], "{error}");
        }
    }

    #[test]
    fn every_problem_is_reported_at_once() {
        // The review's example: two values out of range are two problems in one error, not one per attempt.
        let settings = DriverSettings {
            common: CommonSettings {
                sample_time_s: 5.0,
                reaction_time_s: -1.0,
                ..CommonSettings::DEFAULT
            },
            ..Default::default()
        };
        let error = settings.validate().unwrap_err();
        assert_eq!(error.parameters(), ["sample_time", "reaction_time"]);
        let text = error.to_string();
        assert!(
            text.starts_with("2 problems: parameter `sample_time`: 5 s is outside")
                && text.contains(
                    "; parameter `reaction_time`: -1 s is outside the allowed range 0 to 1 s"
                ),
            "{text}"
        );
        // A value out of range and a conflict between values in range come together too.
        let settings = DriverSettings {
            controller: ControllerKind::Mpc,
            common: CommonSettings {
                reference_lead_s: 4.9,
                ..CommonSettings::DEFAULT
            },
            pid: PidSettings {
                gas_kp: -1.0,
                ..PidSettings::DEFAULT
            },
            mpc: MpcSettings {
                horizon_s: 4.9,
                speed_weight: 0.0,
                gas_weight: 0.0,
                brake_weight: 0.0,
                ..MpcSettings::DEFAULT
            },
            ..Default::default()
        };
        assert_eq!(
            settings.validate().unwrap_err().parameters(),
            [
                "gas_kp",
                "mpc_speed_weight",
                "mpc_horizon",
                "reference_lead"
            ]
        );
    }

    #[test]
    fn every_setting_out_of_range_is_named_in_one_error() {
        let mut settings = DriverSettings::default();
        let parameters = all_parameters::<DriverSettings>();
        let mut names = Vec::new();
        for parameter in &parameters {
            if let Some((_, max)) = parameter.range() {
                parameter.set_number(&mut settings, max + 1.0);
                names.push(parameter.name);
            }
        }
        let error = settings.validate().unwrap_err();
        assert_eq!(error.parameters(), names);
    }

    #[test]
    fn a_value_out_of_range_is_not_reported_again_as_a_conflict() {
        // 20 s is out of range and also beyond the preview: one problem, the range.
        let settings = DriverSettings {
            common: CommonSettings {
                reference_lead_s: 20.0,
                ..CommonSettings::DEFAULT
            },
            ..Default::default()
        };
        assert_eq!(
            settings.validate().unwrap_err().parameters(),
            ["reference_lead"]
        );
    }

    /// Every parameter's value in `settings`, as text (a switch as `true`/`false`).
    fn values(settings: &DriverSettings) -> Vec<String> {
        all_parameters::<DriverSettings>()
            .iter()
            .map(|p| p.value_text(settings))
            .collect()
    }

    #[test]
    fn the_tables_cover_each_field_once_with_its_default_inside() {
        let parameters = all_parameters::<DriverSettings>();
        let mut names: Vec<&str> = parameters.iter().map(|p| p.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), parameters.len(), "a name appears twice");
        let mut references: Vec<u32> = parameters.iter().map(|p| p.value_reference).collect();
        references.sort_unstable();
        references.dedup();
        assert_eq!(
            references.len(),
            parameters.len(),
            "a value reference appears twice"
        );
        let defaults = values(&DriverSettings::DEFAULT);
        for (index, parameter) in parameters.iter().enumerate() {
            let mut settings = DriverSettings::DEFAULT;
            match (parameter.range(), parameter.kind) {
                (Some((min, max)), _) => {
                    let default = parameter.get_number(&settings).unwrap();
                    assert!(min <= default && default <= max, "{}", parameter.name);
                    let changed = if default == max { min } else { max };
                    parameter.set_number(&mut settings, changed);
                    assert_eq!(
                        parameter.get_number(&settings),
                        Some(changed),
                        "{}",
                        parameter.name
                    );
                }
                (None, ParameterKind::Boolean { get, set }) => {
                    let default = get(&settings);
                    set(&mut settings, !default);
                    assert_eq!(get(&settings), !default, "{}", parameter.name);
                }
                (None, _) => panic!("{} is a number without a range", parameter.name),
            }
            // Each row reads and writes its own field: writing it changes it and no other row's.
            let changed = values(&settings);
            for (other, (after, before)) in changed.iter().zip(&defaults).enumerate() {
                assert_eq!(
                    after != before,
                    other == index,
                    "{} writes {}",
                    parameter.name,
                    parameters[other].name
                );
            }
        }
    }

    #[test]
    fn every_description_is_one_short_sentence_with_its_range_and_no_history() {
        for parameter in all_parameters::<DriverSettings>() {
            let name = parameter.name;
            let placeholders = parameter.description.matches("{range}").count();
            assert_eq!(
                placeholders,
                usize::from(parameter.range().is_some()),
                "{name}"
            );
            // The docs' tables give the range a column of its own and leave out ", {range}".
            assert_eq!(
                parameter.description.matches(", {range}").count(),
                placeholders,
                "{name}"
            );
            let text = parameter.description_text();
            assert!(
                text.chars().count() <= 120,
                "{name}: {} characters: {text}",
                text.len()
            );
            assert!(!text.contains(". "), "{name}: one sentence: {text}");
            // The why, the sources and the tuning history are in docs/driver.md.
            for word in ["tuned", "issue", "default", "thesis", "truck table"] {
                assert!(!text.to_lowercase().contains(word), "{name}: {text}");
            }
        }
        assert_eq!(
            super::all_parameters::<DriverSettings>()[0].description_text(),
            "Driver's own sample time, 0.001 to 1 s; the pedals hold between samples"
        );
    }

    #[test]
    fn more_moves_than_the_horizon_has_samples_are_refused_by_validate() {
        let settings = DriverSettings {
            controller: ControllerKind::Mpc,
            common: CommonSettings {
                sample_time_s: 0.5,
                ..CommonSettings::DEFAULT
            },
            mpc: MpcSettings {
                horizon_s: 2.0,
                control_moves: 8,
                ..MpcSettings::DEFAULT
            },
            ..Default::default()
        };
        let error = settings.validate().unwrap_err();
        assert_eq!(error.parameters(), ["mpc_control_moves"], "{error}");
        // The other controllers do not plan moves.
        DriverSettings {
            controller: ControllerKind::Pid,
            ..settings
        }
        .validate()
        .unwrap();
    }

    #[test]
    fn an_mpc_horizon_beyond_the_preview_is_refused() {
        let settings = DriverSettings {
            controller: ControllerKind::Mpc,
            mpc: MpcSettings {
                horizon_s: 4.9,
                ..MpcSettings::DEFAULT
            },
            ..Default::default()
        };
        assert_eq!(
            settings.validate().unwrap_err().parameters(),
            ["mpc_horizon"]
        );
        // The other controllers do not read that far: the same value is no error for them.
        let pid = DriverSettings {
            mpc: MpcSettings {
                horizon_s: 4.9,
                ..MpcSettings::DEFAULT
            },
            ..Default::default()
        };
        pid.validate().unwrap();
    }

    #[test]
    fn a_lead_beyond_the_preview_is_refused() {
        let settings = DriverSettings {
            common: CommonSettings {
                reference_lead_s: 4.9,
                ..CommonSettings::DEFAULT
            },
            ..Default::default()
        };
        assert_eq!(
            settings.validate().unwrap_err().parameters(),
            ["reference_lead"]
        );
    }

    #[test]
    fn unknown_controller_value_is_refused_naming_controller() {
        assert_eq!(
            ControllerKind::from_value(2).unwrap(),
            ControllerKind::PiFeedForward
        );
        assert_eq!(ControllerKind::from_value(3).unwrap(), ControllerKind::Mpc);
        let unknown = ControllerKind::ALL.iter().map(|k| k.value()).max().unwrap() + 1;
        let error = ControllerKind::from_value(unknown).unwrap_err();
        assert_eq!(error.parameters(), ["controller"]);
        // The message lists every controller.
        for kind in ControllerKind::ALL {
            let item = format!("{} ({})", kind.value(), kind.name());
            assert!(error.to_string().contains(&item), "{error}");
        }
    }
}
