//! Random and mutated serialized FMU states against the driver FMU (see fmi_slave::fuzzing::run_state): the
//! first byte picks the controller (see `source_tree::controller_from_first_byte`: one of `ControllerKind::ALL`),
//! the rest is the state fuzz's input.
#![no_main]

use fmu_driver::source_tree;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let (controller, rest) = source_tree::controller_from_first_byte(data);
    fmi_slave::fuzzing::run_state_with::<fmu_driver::DriverFmu>(
        rest,
        Some(source_tree::RESOURCE_LOCATION),
        &controller,
    );
});
