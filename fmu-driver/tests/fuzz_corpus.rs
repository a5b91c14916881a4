//! Replays the fuzz corpus (tests/fuzz/corpus/fmi_calls_driver) and a fixed set of pseudo-random call sequences
//! through the FMI call interpreter on the stable toolchain: every finding of the libFuzzer target stays a
//! regression test (see tests/fuzz/README.md).

use std::path::Path;

use fmu_driver::source_tree;

/// The driver targets' first byte picks the controller (1 pid, 2 pi_ff, 3 mpc); the rest is the fuzz input.
fn split_controller(data: &[u8]) -> (i32, &[u8]) {
    match data.split_first() {
        Some((first, rest)) => (i32::from(first % 3) + 1, rest),
        None => (1, data),
    }
}

/// The fmi_calls_driver target's body.
fn calls(data: &[u8]) {
    let (controller, rest) = split_controller(data);
    fmi_slave::fuzzing::run_with::<fmu_driver::DriverFmu>(
        rest,
        Some(source_tree::RESOURCE_LOCATION),
        &[(source_tree::CONTROLLER, controller)],
    );
}

/// The fmu_state_driver target's body.
fn state(data: &[u8]) {
    let (controller, rest) = split_controller(data);
    fmi_slave::fuzzing::run_state_with::<fmu_driver::DriverFmu>(
        rest,
        Some(source_tree::RESOURCE_LOCATION),
        &[(source_tree::CONTROLLER, controller)],
    );
}

#[test]
fn the_fuzz_corpus_replays_without_a_broken_promise() {
    let corpus =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fuzz/corpus/fmi_calls_driver");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&corpus).expect("corpus folder") {
        let path = entry.expect("entry").path();
        if path.is_file() {
            calls(&std::fs::read(&path).expect("read"));
            replayed += 1;
        }
    }
    assert!(replayed > 0, "the corpus in {} is empty", corpus.display());
}

#[test]
fn pseudo_random_call_sequences_keep_the_promise() {
    // xorshift64*: deterministic, so a failure reproduces; 300 sequences of up to 600 bytes.
    let mut state = 0x9E37_79B9_7F4A_7C15_u64;
    let mut next = || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    for _ in 0..300 {
        let length = (next() % 600) as usize;
        let data: Vec<u8> = (0..length).map(|_| (next() >> 56) as u8).collect();
        calls(&data);
    }
}

#[test]
fn the_fmu_state_fuzz_corpus_replays_without_a_broken_promise() {
    let corpus =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fuzz/corpus/fmu_state_driver");
    let mut replayed = 0;
    for entry in std::fs::read_dir(&corpus).expect("corpus folder") {
        let path = entry.expect("entry").path();
        if path.is_file() {
            state(&std::fs::read(&path).expect("read"));
            replayed += 1;
        }
    }
    assert!(replayed > 0, "the corpus in {} is empty", corpus.display());
    // Single-byte corruptions of a real state of each controller are refused or restore a usable state.
    for controller in 0..3u8 {
        for position in (0..=255u8).step_by(5) {
            state(&[controller, 1, 0, position, 0x5a, 1, position, 0x01]);
        }
    }
}
