//! The committed `modelDescription/Vehicle.xml` must be exactly what the variable table renders, read back
//! through the types the host reads with, and declare its units.

use std::path::Path;

use fmi_schema::VariableKind;
use fmu_vehicle::Vehicle;

#[test]
fn committed_model_description_matches_the_variable_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/Vehicle.xml");
    if let Err(message) = fmi_slave::description::check_committed::<Vehicle>(&path) {
        panic!("{message}");
    }
}

#[test]
fn written_and_read_back_the_description_is_the_one_the_table_builds() {
    fmi_slave::description::check_round_trip::<Vehicle>().unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn every_unit_a_variable_uses_is_declared_with_its_base_unit() {
    fmi_slave::description::check_units::<Vehicle>().unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn every_real_variable_has_a_unit() {
    let description = fmi_slave::description::description::<Vehicle>();
    for variable in description.variables() {
        if let VariableKind::Real(real) = &variable.kind {
            assert!(real.unit.is_some(), "{} has no unit", variable.name);
        }
    }
}

#[test]
fn speed_is_shown_in_km_per_h() {
    let description = fmi_slave::description::description::<Vehicle>();
    let speed = description.variable("speed").unwrap();
    assert_eq!(description.unit_of(speed), Some("m/s"));
    assert_eq!(description.display_unit_of(speed), Some("km/h"));
    let km_per_h = &description.unit("m/s").unwrap().display_units[0];
    assert_eq!((km_per_h.name.as_str(), km_per_h.factor), ("km/h", 3.6));
}

#[test]
fn pedals_are_in_percent_of_their_stroke() {
    let description = fmi_slave::description::description::<Vehicle>();
    let percent = description.unit("%").unwrap().base_unit.clone().unwrap();
    assert_eq!(percent.factor, 0.01);
    for pedal in ["accelerator_pedal", "brake_pedal"] {
        let variable = description.variable(pedal).unwrap();
        assert_eq!(description.unit_of(variable), Some("%"), "{pedal}");
    }
}
