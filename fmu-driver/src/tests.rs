//! The driver FMU's unit tests: the variable table against the FMI rules and the driver's tables, the
//! messages, the model file.

use super::*;
use driver_model::mpc::MpcSettings;
use driver_model::pi_ff::PiFfSettings;
use driver_model::{
    all_parameters, input_ranges, CommonSettings, ControllerKind, Parameter, ParameterKind,
};
use fmi_slave::{Accessor, Causality, RangePolicy};
use variables::variables;

#[test]
fn the_variable_table_follows_the_fmi_rules() {
    fmi_slave::check_table(variables()).expect("valid table");
}

#[test]
fn the_default_settings_are_valid() {
    DriverSettings::DEFAULT.validate().expect("valid defaults");
}

/// Writes `value` through the variable's own setter (an Integer as its whole part).
fn set_through_the_table(model: &mut DriverFmu, variable: &Variable<DriverFmu>, value: f64) {
    match variable.access {
        Accessor::Real { set: Some(set), .. } => set(model, value),
        Accessor::Integer { set: Some(set), .. } => set(model, value as i32),
        _ => panic!("{} is not a numeric parameter", variable.name),
    }
}

/// The numeric parameters of the settings tables (not `controller_item`, the Integer twin of `controller`).
fn numeric_parameters() -> impl Iterator<Item = &'static Variable<DriverFmu>> {
    variables().iter().filter(|v| {
        v.causality == Causality::Parameter
            && matches!(v.access, Accessor::Real { .. } | Accessor::Integer { .. })
            && v.name != "controller_item"
    })
}

#[test]
fn every_refused_setting_names_its_fmu_variable() {
    // Spoil each numeric parameter through its own setter: validation refuses it, naming that variable only.
    for variable in numeric_parameters() {
        let mut model = instance(None);
        set_through_the_table(&mut model, variable, -1.0e9);
        let error = model.settings.validate().expect_err(variable.name);
        assert_eq!(error.parameters(), [variable.name], "{error}");
    }
}

/// The parameter tables' row named `name`.
fn table_row(name: &str) -> Parameter<DriverSettings> {
    all_parameters::<DriverSettings>()
        .into_iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("{name} has no row in driver_model::all_parameters"))
}

#[test]
fn every_numeric_parameter_declares_the_range_of_the_settings_table() {
    // The XML min/max (what fmi2SetReal and fmi2SetInteger refuse outside) and unit are the table's, and the
    // variable writes the setting the table checks.
    let numeric = all_parameters::<DriverSettings>()
        .iter()
        .filter(|p| p.range().is_some())
        .count();
    assert_eq!(numeric_parameters().count(), numeric);
    for variable in numeric_parameters() {
        let row = table_row(variable.name);
        let (row_min, row_max) = row.range().expect("a number");
        assert_eq!(
            variable.value_reference, row.value_reference,
            "{}",
            variable.name
        );
        assert_eq!(
            variable.description,
            row.description_text(),
            "{}",
            variable.name
        );
        match variable.access {
            Accessor::Real {
                min,
                max,
                unit,
                range: policy,
                ..
            } => {
                assert!(
                    matches!(row.kind, ParameterKind::Real { .. }),
                    "{}",
                    variable.name
                );
                assert_eq!(
                    (min, max),
                    (Some(row_min), Some(row_max)),
                    "{}",
                    variable.name
                );
                assert_eq!(unit, Some(row.unit()), "{}", variable.name);
                assert_eq!(policy, RangePolicy::Refuse, "{}", variable.name);
            }
            Accessor::Integer {
                min,
                max,
                range: policy,
                ..
            } => {
                assert!(
                    matches!(row.kind, ParameterKind::Integer { .. }),
                    "{}",
                    variable.name
                );
                assert_eq!(
                    (min.map(f64::from), max.map(f64::from)),
                    (Some(row_min), Some(row_max)),
                    "{}",
                    variable.name
                );
                assert_eq!(policy, RangePolicy::Refuse, "{}", variable.name);
            }
            _ => unreachable!(),
        }
        let mut model = instance(None);
        let default = row.get_number(&DriverSettings::DEFAULT).expect("a number");
        let changed = if default == row_max { row_min } else { row_max };
        set_through_the_table(&mut model, variable, changed);
        assert_eq!(
            row.get_number(&model.settings),
            Some(changed),
            "{} writes another setting",
            variable.name
        );
    }
}

#[test]
fn every_description_an_fmi_tool_shows_is_short_and_free_of_history() {
    // The model, every variable, every enumeration and item: what it is and its range, in one short sentence;
    // the why, the sources and the tuning history are in docs/driver.md.
    let mut texts: Vec<(&str, &str)> = vec![("model", DriverFmu::INFO.description)];
    texts.extend(variables().iter().map(|v| (v.name, v.description)));
    for enumeration in [&CONTROLLER_TYPE, &ACTIVE_PEDAL_TYPE] {
        texts.push((enumeration.name, enumeration.description));
        texts.extend(enumeration.items.iter().map(|i| (i.name, i.description)));
    }
    for (name, text) in texts {
        assert!(
            text.chars().count() <= 120,
            "{name}: {} characters: {text}",
            text.len()
        );
        assert!(!text.contains("{range}"), "{name}: {text}");
        for word in ["tuned", "issue", "default"] {
            assert!(!text.to_lowercase().contains(word), "{name}: {text}");
        }
    }
    let controller = variables()
        .iter()
        .find(|v| v.name == "controller")
        .expect("controller");
    for kind in ControllerKind::ALL {
        assert!(
            controller.description.contains(kind.name()),
            "{}",
            controller.description
        );
    }
}

#[test]
fn every_boolean_parameter_is_a_row_of_the_settings_tables() {
    for variable in variables()
        .iter()
        .filter(|v| matches!(v.access, Accessor::Boolean { .. }))
    {
        let row = table_row(variable.name);
        let ParameterKind::Boolean { get, .. } = row.kind else {
            panic!("{} is no switch in the tables", variable.name);
        };
        let Accessor::Boolean {
            get: fmu_get,
            set: Some(set),
            start,
        } = variable.access
        else {
            panic!("{} is not settable", variable.name);
        };
        assert_eq!(
            start,
            Some(get(&DriverSettings::DEFAULT)),
            "{}",
            variable.name
        );
        let mut model = instance(None);
        set(&mut model, !get(&DriverSettings::DEFAULT));
        assert_eq!(get(&model.settings), fmu_get(&model), "{}", variable.name);
        assert_ne!(
            get(&model.settings),
            get(&DriverSettings::DEFAULT),
            "{}",
            variable.name
        );
    }
}

#[test]
fn every_input_declares_its_valid_range_and_is_clamped() {
    for variable in variables()
        .iter()
        .filter(|v| v.causality == Causality::Input)
    {
        let valid = if variable.name.starts_with("desired_speed_ahead_") {
            input_ranges::DESIRED_SPEED_AHEAD
        } else {
            *input_ranges::ALL
                .iter()
                .find(|r| r.name == variable.name)
                .unwrap_or_else(|| panic!("{} has no range in input_ranges", variable.name))
        };
        match variable.access {
            Accessor::Real {
                min,
                max,
                unit,
                range,
                start,
                ..
            } => {
                if variable.name.starts_with("desired_speed_ahead_") {
                    // "Not given" (negative) is a value inside the range, so clamping keeps its meaning.
                    assert!(
                        start.is_some_and(|s| s < 0.0 && s >= valid.min),
                        "{}",
                        variable.name
                    );
                }
                assert_eq!(
                    (min, max),
                    (Some(valid.min), Some(valid.max)),
                    "{}",
                    variable.name
                );
                assert_eq!(unit, Some(valid.unit), "{}", variable.name);
                assert_eq!(range, RangePolicy::ClampAndWarnOnce, "{}", variable.name);
            }
            Accessor::Integer {
                min, max, range, ..
            } => {
                assert_eq!(
                    (min.map(f64::from), max.map(f64::from)),
                    (Some(valid.min), Some(valid.max)),
                    "{}",
                    variable.name
                );
                assert_eq!(range, RangePolicy::ClampAndWarnOnce, "{}", variable.name);
            }
            _ => panic!("{} is no numeric input", variable.name),
        }
    }
}

/// Every message the driver's settings, model file and inputs can give (one of each kind).
fn every_kind_of_message() -> Vec<String> {
    let mut messages = Vec::new();
    let mut refused = |settings: DriverSettings| {
        if let Err(error) = settings.validate() {
            messages.push(error.to_string());
        }
    };
    for parameter in all_parameters::<DriverSettings>() {
        let Some((min, max)) = parameter.range() else {
            continue;
        };
        for value in [min - 1.0, max + 1.0, f64::NAN] {
            let mut settings = DriverSettings::DEFAULT;
            parameter.set_number(&mut settings, value);
            refused(settings);
        }
    }
    for controller in ControllerKind::ALL {
        for human_limits in [false, true] {
            let base = DriverSettings {
                controller,
                pi_ff: PiFfSettings {
                    human_limits,
                    ..PiFfSettings::DEFAULT
                },
                ..DriverSettings::DEFAULT
            };
            refused(DriverSettings {
                common: CommonSettings {
                    reference_lead_s: 4.9,
                    ..base.common
                },
                mpc: MpcSettings {
                    horizon_s: 4.9,
                    ..base.mpc
                },
                ..base.clone()
            });
            refused(DriverSettings {
                mpc: MpcSettings {
                    speed_weight: 0.0,
                    gas_weight: 0.0,
                    brake_weight: 0.0,
                    ..base.mpc
                },
                ..base.clone()
            });
            refused(DriverSettings {
                common: CommonSettings {
                    sample_time_s: 0.5,
                    ..base.common
                },
                mpc: MpcSettings {
                    horizon_s: 2.0,
                    ..base.mpc
                },
                ..base
            });
        }
    }
    let mut everything = DriverSettings::DEFAULT;
    for parameter in all_parameters::<DriverSettings>() {
        if let Some((_, max)) = parameter.range() {
            parameter.set_number(&mut everything, max + 1.0);
        }
    }
    refused(everything);
    if let Err(error) = ControllerKind::from_value(9) {
        messages.push(error.to_string());
    }
    messages.push(instance(None).model_path().unwrap_err().to_string());
    messages.push(
        load_model(Path::new("/no/such/model.json"))
            .unwrap_err()
            .to_string(),
    );
    let model = load_model(&vehicle_resources().join(SHIPPED_MODEL_FILE)).expect("shipped model");
    let mpc = DriverSettings {
        controller: ControllerKind::Mpc,
        ..DriverSettings::DEFAULT
    };
    for settings in [
        DriverSettings {
            common: CommonSettings {
                sample_time_s: 0.03,
                ..mpc.common
            },
            ..mpc.clone()
        },
        mpc.clone(),
    ] {
        if let Err(error) = build_driver(settings.clone(), Some(&model)) {
            messages.push(error.to_string());
        }
        if let Err(error) = build_driver(settings, None) {
            messages.push(error.to_string());
        }
    }
    let mut broken = model;
    broken.linear.a[0][0] = f64::NAN;
    if let Err(error) = build_driver(mpc, Some(&broken)) {
        messages.push(error.to_string());
    }
    let mut fmu = instance(None);
    fmu.settings.controller = ControllerKind::Mpc;
    fmu.settings.common.sample_time_s = 5.0;
    messages.push(fmu.initialize().expect_err("refused"));
    messages.push(describe_inputs(&fmu.inputs));
    messages
}

#[test]
fn messages_name_only_fmu_variables() {
    // A snake_case word in a message (a file name aside) must be a variable of the model description or an
    // item of one of its enumerations: `preview_step_s` and its kind, the settings' field names, are not.
    let known: Vec<&str> = variables()
        .iter()
        .map(|v| v.name)
        .chain(CONTROLLER_TYPE.items.iter().map(|i| i.name))
        .chain(ACTIVE_PEDAL_TYPE.items.iter().map(|i| i.name))
        .collect();
    let messages = every_kind_of_message();
    assert!(messages.len() > 150, "{} messages", messages.len());
    for message in &messages {
        for word in message.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_' || c == '.')) {
            let word = word.trim_end_matches('.');
            if word.contains('_') && !word.contains('.') {
                assert!(
                    known.contains(&word),
                    "`{word}` is no FMU variable, in: {message}"
                );
            }
        }
    }
}

fn instance(resource_dir: Option<PathBuf>) -> DriverFmu {
    DriverFmu::instantiate(&InstanceContext {
        instance_name: "t".into(),
        resource_dir,
    })
    .expect("defaults")
}

/// Where the packager takes the shipped model file from (the Vehicle FMU's resources).
fn vehicle_resources() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fmu-vehicle/resources")
}

#[test]
fn the_mpc_finds_the_shipped_model_in_the_resources_folder() {
    let model = instance(Some(vehicle_resources()));
    let path = model.model_path().expect("a path");
    assert!(path.ends_with(SHIPPED_MODEL_FILE));
    let loaded = load_model(&path).expect("the shipped model loads");
    let settings = DriverSettings {
        controller: ControllerKind::Mpc,
        ..DriverSettings::DEFAULT
    };
    Driver::with_prediction_model(settings, &loaded).expect("an MPC driver");
}

#[test]
fn the_source_tree_constants_name_the_controller_and_the_model_file() {
    let controller = variables()
        .iter()
        .find(|v| v.name == "controller")
        .expect("controller");
    assert_eq!(controller.value_reference, source_tree::CONTROLLER);
    let location = source_tree::RESOURCE_LOCATION.to_str().expect("UTF-8");
    let folder = location.strip_prefix("file://").expect("a file URI");
    assert!(
        Path::new(folder).join(SHIPPED_MODEL_FILE).is_file(),
        "{folder}"
    );
}

#[test]
fn model_file_overrides_the_shipped_model() {
    let mut model = instance(Some(vehicle_resources()));
    model.model_file = "/somewhere/else.json".into();
    assert_eq!(
        model.model_path().unwrap(),
        PathBuf::from("/somewhere/else.json")
    );
    let error = load_model(&model.model_path().unwrap()).unwrap_err();
    assert_eq!(error.parameter, "model_file");
    assert!(error.message.contains("/somewhere/else.json"), "{error}");
}

#[test]
fn without_a_resources_folder_the_mpc_asks_for_model_file() {
    let error = instance(None).model_path().unwrap_err();
    assert_eq!(error.parameter, "model_file", "{error}");
}
