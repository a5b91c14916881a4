//! The committed `modelDescription/Driver.xml` must be exactly what the variable table renders, read back
//! through the types the host reads with, and declare its units.

use std::path::Path;

use fmi_schema::{BaseUnit, ModelDescription};
use fmu_driver::DriverFmu;

fn description() -> ModelDescription {
    fmi_slave::description::description::<DriverFmu>()
}

/// The unit of `variable` and its base unit as (m, s exponents, factor).
fn unit_of(description: &ModelDescription, variable: &str) -> (String, (i32, i32, f64)) {
    let found = description
        .variable(variable)
        .expect("a variable of the table");
    let unit = description.unit_of(found).expect("a unit");
    let definition = description.unit(unit).expect("a declared unit");
    let BaseUnit { m, s, factor, .. } = definition.base_unit.clone().expect("a base unit");
    (unit.to_string(), (m, s, factor))
}

#[test]
fn committed_model_description_matches_the_variable_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/Driver.xml");
    if let Err(message) = fmi_slave::description::check_committed::<DriverFmu>(&path) {
        panic!("{message}");
    }
}

#[test]
fn written_and_read_back_the_description_is_the_one_the_table_builds() {
    fmi_slave::description::check_round_trip::<DriverFmu>().unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn every_unit_a_variable_uses_is_declared_with_its_base_unit() {
    fmi_slave::description::check_units::<DriverFmu>().unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn speeds_a_person_reads_are_shown_in_km_per_h() {
    let description = description();
    let mut speeds = vec!["desired_speed".to_string(), "speed".to_string()];
    speeds.extend((1..=10).map(|k| format!("desired_speed_ahead_{k}")));
    for name in &speeds {
        let variable = description.variable(name).unwrap();
        assert_eq!(description.unit_of(variable), Some("m/s"), "{name}");
        assert_eq!(
            description.display_unit_of(variable),
            Some("km/h"),
            "{name}"
        );
    }
}

#[test]
fn pid_gains_are_percent_of_pedal_per_speed_error() {
    let description = description();
    for side in ["gas", "brake"] {
        // value_si = factor * value: 1 %/(m/s) is 0.01 per m/s, and so on.
        let expected = [
            ("kp", "%/(m/s)", (-1, 1, 0.01)),
            ("ki", "%/m", (-1, 0, 0.01)),
            ("kd", "%/(m/s2)", (-1, 2, 0.01)),
        ];
        for (gain, unit, base) in expected {
            let name = format!("{side}_{gain}");
            assert_eq!(
                unit_of(&description, &name),
                (unit.to_string(), base),
                "{name}"
            );
        }
    }
}

#[test]
fn pi_gains_are_acceleration_per_speed_error() {
    let description = description();
    assert_eq!(unit_of(&description, "pi_kp"), ("1/s".into(), (0, -1, 1.0)));
    assert_eq!(
        unit_of(&description, "pi_ki"),
        ("1/s2".into(), (0, -2, 1.0))
    );
}

#[test]
fn no_gain_is_a_plain_number() {
    let description = description();
    for variable in description.variables() {
        let name = &variable.name;
        if name.ends_with("_kp") || name.ends_with("_ki") || name.ends_with("_kd") {
            assert_ne!(description.unit_of(variable), Some("1"), "{name}");
        }
    }
}
