//! The committed `modelDescription/CycleSource.xml` must be exactly what the variable table renders.

use std::path::Path;

#[test]
fn committed_model_description_matches_the_variable_table() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../modelDescription/CycleSource.xml");
    if let Err(message) =
        fmi_slave::description::check_committed::<fmu_cyclesource::CycleSource>(&path)
    {
        panic!("{message}");
    }
}

#[test]
fn written_and_read_back_the_description_is_the_one_the_table_builds() {
    fmi_slave::description::check_round_trip::<fmu_cyclesource::CycleSource>()
        .unwrap_or_else(|e| panic!("{e}"));
}
