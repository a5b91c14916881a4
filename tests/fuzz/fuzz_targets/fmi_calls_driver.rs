//! Random FMI call sequences with random values against the driver FMU (see fmi_slave::fuzzing): the first
//! byte picks the controller (one of `ControllerKind::ALL`, see `source_tree::controller_from_first_byte`), set on
//! every new instance, and the instances get the source tree's resources, so the MPC initializes and steps as
//! often as the others.
#![no_main]

use fmu_driver::source_tree;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let (controller, rest) = source_tree::controller_from_first_byte(data);
    fmi_slave::fuzzing::run_with::<fmu_driver::DriverFmu>(
        rest,
        Some(source_tree::RESOURCE_LOCATION),
        &controller,
    );
});
