//! The driver FMU's variable table: the inputs, outputs, `controller` and `model_file` written here, and one
//! parameter row per row of the driver's parameter tables (`driver_model::all_parameters`: the common settings
//! and each controller's), so that a controller's parameters reach the FMU without an edit here. The
//! `Controller` enumeration is `ControllerKind::ALL`. Rows are ordered by value reference.

use std::sync::OnceLock;

use driver_model::parameters::range_text;
use driver_model::{
    all_parameters, input_ranges, ActivePedal, ControllerKind, DriverSettings, InputRange,
    Parameter, ParameterKind,
};
use fmi_slave::{
    variable, Accessor, Causality, EnumItem, EnumType, RangePolicy, Variability, Variable,
};

use crate::{DriverFmu, SHIPPED_MODEL_FILE};
use vehicle_ident::CALIBRATION_FILE;

/// The `Controller` enumeration's items: one per [`ControllerKind::ALL`].
const CONTROLLER_ITEMS: [EnumItem; ControllerKind::ALL.len()] = {
    let mut items = [EnumItem {
        name: "",
        value: 0,
        description: "",
    }; ControllerKind::ALL.len()];
    let mut index = 0;
    while index < items.len() {
        let kind = ControllerKind::ALL[index];
        items[index] = EnumItem {
            name: kind.name(),
            value: kind.value(),
            description: kind.description(),
        };
        index += 1;
    }
    items
};

/// `controller`: which controller computes the pedals.
pub static CONTROLLER_TYPE: EnumType = EnumType {
    name: "Controller",
    description: "Driver controller",
    items: &CONTROLLER_ITEMS,
};

/// `active_pedal`: where the driver's foot is.
pub static ACTIVE_PEDAL_TYPE: EnumType = EnumType {
    name: "ActivePedal",
    description: "Where the driver's right foot is",
    items: &[
        EnumItem {
            name: "none",
            value: ActivePedal::None as i32,
            description: "At rest, before the first press",
        },
        EnumItem {
            name: "accelerator",
            value: ActivePedal::Accelerator as i32,
            description: "On the accelerator (it may be at 0 %)",
        },
        EnumItem {
            name: "brake",
            value: ActivePedal::Brake as i32,
            description: "On the brake (it may be at 0 %)",
        },
        EnumItem {
            name: "moving",
            value: ActivePedal::Moving as i32,
            description: "Moving between the pedals: both at 0 %",
        },
    ],
};

/// A Real input with its valid range from `driver_model::input_ranges`: a value outside it is clamped into it,
/// answered with `fmi2Warning` and warned about once (as the Vehicle does with its pedals).
const fn input(
    get: fn(&DriverFmu) -> f64,
    set: fn(&mut DriverFmu, f64),
    start: f64,
    valid: InputRange,
) -> Accessor<DriverFmu> {
    Accessor::settable_real(
        get,
        set,
        start,
        Some(valid.min),
        Some(valid.max),
        valid.unit,
        RangePolicy::ClampAndWarnOnce,
    )
}

/// A speed input (see [`input`]), shown in km/h by tools that honour display units.
const fn speed_input(
    get: fn(&DriverFmu) -> f64,
    set: fn(&mut DriverFmu, f64),
    start: f64,
    valid: InputRange,
) -> Accessor<DriverFmu> {
    input(get, set, start, valid).displayed_in("km/h")
}

/// The variable table, built once.
pub(crate) fn variables() -> &'static [Variable<DriverFmu>] {
    static TABLE: OnceLock<Vec<Variable<DriverFmu>>> = OnceLock::new();
    TABLE.get_or_init(table)
}

/// The rows: the fixed ones and the parameter tables', by value reference.
fn table() -> Vec<Variable<DriverFmu>> {
    let mut rows = fixed_rows();
    for row in &mut rows {
        if let Some(valid) = input_range(row.name) {
            let range = range_text(valid.min, valid.max, valid.unit);
            row.description = once(row.description.replace("{range}", &range));
        }
        match row.name {
            "controller" => row.description = once(controller_description()),
            "controller_item" => row.description = once(controller_item_description()),
            "model_file" => row.description = once(model_file_description()),
            _ => {}
        }
    }
    let defaults = all_parameters::<DriverSettings>();
    for (parameter, default) in all_parameters::<DriverFmu>().into_iter().zip(defaults) {
        rows.push(parameter_row(parameter, &default));
    }
    rows.sort_by_key(|row| row.value_reference);
    rows
}

/// A parameter table's row as an FMU parameter: its range and unit declared as `min`/`max` (a value outside
/// is refused when it is set; `DriverSettings::validate` checks it again at initialization, with the
/// conflicts between parameters), its start value the default.
fn parameter_row(
    parameter: Parameter<DriverFmu>,
    default: &Parameter<DriverSettings>,
) -> Variable<DriverFmu> {
    let settings = &DriverSettings::DEFAULT;
    let access = match (parameter.kind, default.kind) {
        (
            ParameterKind::Real {
                get,
                set,
                min,
                max,
                unit,
            },
            ParameterKind::Real { get: start, .. },
        ) => Accessor::settable_real(
            get,
            set,
            start(settings),
            Some(min),
            Some(max),
            unit,
            RangePolicy::Refuse,
        ),
        (
            ParameterKind::Integer { get, set, min, max },
            ParameterKind::Integer { get: start, .. },
        ) => Accessor::Integer {
            get,
            set: Some(set),
            start: Some(start(settings)),
            min: Some(min),
            max: Some(max),
            range: RangePolicy::Refuse,
        },
        (ParameterKind::Boolean { get, set }, ParameterKind::Boolean { get: start, .. }) => {
            Accessor::Boolean {
                get,
                set: Some(set),
                start: Some(start(settings)),
            }
        }
        // Both lists come from the same tables, row for row.
        _ => unreachable!("the parameter tables differ for {}", parameter.name),
    };
    Variable {
        name: parameter.name,
        value_reference: parameter.value_reference,
        description: once(parameter.description_text()),
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        access,
    }
}

/// A description built at run time, kept for the process: the table is built once (see [`variables`]) and
/// the layer needs `'static` text.
fn once(text: String) -> &'static str {
    text.leak()
}

/// The valid range of the input `name` (each preview point has that of `desired_speed_ahead_k`).
pub(crate) fn input_range(name: &str) -> Option<InputRange> {
    if name.starts_with("desired_speed_ahead_") {
        return Some(input_ranges::DESIRED_SPEED_AHEAD);
    }
    input_ranges::ALL
        .into_iter()
        .find(|range| range.name == name)
}

/// `controller`: its items, from [`ControllerKind::ALL`].
fn controller_description() -> String {
    let names: Vec<&str> = ControllerKind::ALL.iter().map(|kind| kind.name()).collect();
    let (last, first) = names.split_last().unwrap_or((&"", &[]));
    format!(
        "Which controller drives: {} or {last} (items of the Controller type)",
        first.join(", ")
    )
}

/// `controller_item`: the items' numbers, for a user of a master that shows no enumeration.
fn controller_item_description() -> String {
    let items: Vec<String> = ControllerKind::ALL
        .iter()
        .map(|kind| format!("{} = {}", *kind as i32, kind.name()))
        .collect();
    format!(
        "controller as an Integer, for masters without enumerations (libcosim, Ecos): {}",
        items.join(", ")
    )
}

/// `model_file`: for the controllers that need a prediction model.
fn model_file_description() -> String {
    let users: Vec<&str> = ControllerKind::ALL
        .iter()
        .filter(|kind| kind.needs_prediction_model())
        .map(|kind| kind.name())
        .collect();
    format!(
        "Model file (JSON) for controller = {}; empty = that of resources/{CALIBRATION_FILE}, else \
         resources/{SHIPPED_MODEL_FILE}",
        users.join(" or ")
    )
}

/// A Real output in percent.
const fn pedal_output(get: fn(&DriverFmu) -> f64) -> Accessor<DriverFmu> {
    Accessor::real_output(get, "%")
}

/// The rows written here: the inputs, the outputs, `controller` and `model_file`.
fn fixed_rows() -> Vec<Variable<DriverFmu>> {
    vec![
    // Inputs.
    variable!("desired_speed", 1, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_mps, |m, v| m.inputs.desired_speed_mps = v, 0.0, input_ranges::DESIRED_SPEED),
        "Desired speed now, {range}; a value outside is clamped (warned once)"),
    variable!("desired_speed_ahead_1", 2, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[0], |m, v| m.inputs.desired_speed_ahead_mps[0] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 1 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_2", 3, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[1], |m, v| m.inputs.desired_speed_ahead_mps[1] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 2 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_3", 4, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[2], |m, v| m.inputs.desired_speed_ahead_mps[2] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 3 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_4", 5, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[3], |m, v| m.inputs.desired_speed_ahead_mps[3] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 4 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_5", 6, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[4], |m, v| m.inputs.desired_speed_ahead_mps[4] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 5 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_6", 7, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[5], |m, v| m.inputs.desired_speed_ahead_mps[5] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 6 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_7", 8, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[6], |m, v| m.inputs.desired_speed_ahead_mps[6] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 7 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_8", 9, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[7], |m, v| m.inputs.desired_speed_ahead_mps[7] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 8 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_9", 10, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[8], |m, v| m.inputs.desired_speed_ahead_mps[8] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 9 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("desired_speed_ahead_10", 11, Input, Continuous,
        speed_input(|m| m.inputs.desired_speed_ahead_mps[9], |m, v| m.inputs.desired_speed_ahead_mps[9] = v, -1.0, input_ranges::DESIRED_SPEED_AHEAD),
        "Desired speed 10 x preview_step ahead, {range}; negative = not given (the point before holds)"),
    variable!("speed", 20, Input, Continuous,
        speed_input(|m| m.inputs.speed_mps, |m, v| m.inputs.speed_mps = v, 0.0, input_ranges::SPEED),
        "Measured vehicle speed, {range} (a little below 0 at a roll-back); a value outside is clamped (warned once)"),
    variable!("gear", 21, Input, Discrete,
        Accessor::Integer { get: |m| m.inputs.gear, set: Some(|m, v| m.inputs.gear = v), start: Some(0),
            min: Some(input_ranges::GEAR.min as i32), max: Some(input_ranges::GEAR.max as i32), range: RangePolicy::ClampAndWarnOnce },
        "Engaged gear, {range}, 0 = neutral; clamped (warned once), so a reverse gear counts as neutral"),
    variable!("engine_speed", 22, Input, Continuous,
        input(|m| m.inputs.engine_speed_rpm, |m, v| m.inputs.engine_speed_rpm = v, 0.0, input_ranges::ENGINE_SPEED),
        "Engine speed, {range}, to estimate the total ratio; a value outside is clamped (warned once)"),
    // Outputs.
    variable!("accelerator_pedal", 30, Output, Continuous, pedal_output(|m| m.driver.outputs().accelerator_pedal_pct),
        "Accelerator pedal position, 0 to 100 %; 0 while the brake is above 0"),
    variable!("brake_pedal", 31, Output, Continuous, pedal_output(|m| m.driver.outputs().brake_pedal_pct),
        "Brake pedal position, 0 to 100 %; 0 while the accelerator is above 0"),
    variable!("active_pedal", 32, Output, Discrete,
        Accessor::Enumeration { get: |m| m.driver.outputs().active_pedal as i32, set: None, start: None, declared_type: &ACTIVE_PEDAL_TYPE },
        "Which pedal the foot is on, or moving between them"),
    // Parameters that are the FMU's own.
    variable!("controller", 100, Parameter, Fixed,
        Accessor::Enumeration { get: |m| m.settings.controller as i32,
            set: Some(|m, v| m.settings.controller = ControllerKind::from_value(v).unwrap_or(m.settings.controller)),
            start: Some(DriverSettings::DEFAULT.controller as i32), declared_type: &CONTROLLER_TYPE },
        "Which controller drives (generated from ControllerKind::ALL)"),
    // The Integer twin of `controller` (value reference + 1000), for masters that skip Enumeration variables.
    variable!("controller_item", 1100, Parameter, Fixed,
        Accessor::integer_twin(|m| m.settings.controller as i32,
            |m, v| m.settings.controller = ControllerKind::from_value(v).unwrap_or(m.settings.controller),
            DriverSettings::DEFAULT.controller as i32, &CONTROLLER_TYPE),
        "controller as an Integer (generated from ControllerKind::ALL)"),
    variable!("model_file", 137, Parameter, Fixed,
        Accessor::String { get: |m| m.model_file.as_str(), set: Some(|m, v| m.model_file = v.to_string()), start: Some("") },
        "The prediction model file (generated from ControllerKind::ALL)"),
    ]
}
