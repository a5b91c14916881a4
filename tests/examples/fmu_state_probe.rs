//! The state probe of `integration_tests::state_probe` as a program, for another platform's build (Windows,
//! under Wine): `fmu_state_probe FMU_DIR CONTROLLER SAVE_AT_STEPS CONTINUE_STEPS [DRIVER_STATE VEHICLE_STATE]`
//! with the states as files of hex text; prints the probe (`state_probe::render`).

#![allow(clippy::unwrap_used, clippy::expect_used)] // a test program: a failure is a failed test

use std::path::PathBuf;

use integration_tests::state_probe;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    assert!(
        args.len() == 4 || args.len() == 6,
        "usage: fmu_state_probe FMU_DIR CONTROLLER SAVE_AT_STEPS CONTINUE_STEPS [DRIVER_STATE VEHICLE_STATE]"
    );
    let number = |i: usize| args[i].parse::<usize>().expect("a whole number");
    let states = (args.len() == 6).then(|| {
        let read = |i: usize| {
            state_probe::from_hex(
                std::fs::read_to_string(&args[i])
                    .expect("state file")
                    .trim(),
            )
        };
        (read(4), read(5))
    });
    let probe = state_probe::probe(
        &PathBuf::from(&args[0]),
        args[1].parse().expect("controller 1, 2 or 3"),
        number(2),
        states.as_ref().map(|(d, v)| (d.as_slice(), v.as_slice())),
        number(3),
    );
    print!("{}", state_probe::render(&probe));
}
