//! Replays the fuzz corpora (tests/fuzz/corpus/fmi_calls_vehicle, fmu_state_vehicle) and a fixed set of
//! pseudo-random call sequences through the fuzz targets' bodies on the stable toolchain: every finding of the
//! libFuzzer targets stays a regression test (see tests/fuzz/README.md).

use std::path::Path;

use fmi_slave::fuzzing::{pseudo_random_inputs, replay_corpus, run, run_state};
use fmu_vehicle::Vehicle;

fn corpus(target: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../tests/fuzz/corpus")
        .join(target)
}

#[test]
fn the_fuzz_corpus_replays_without_a_broken_promise() {
    replay_corpus(&corpus("fmi_calls_vehicle"), run::<Vehicle>);
}

#[test]
fn pseudo_random_call_sequences_keep_the_promise() {
    for data in pseudo_random_inputs(300, 600) {
        run::<Vehicle>(&data);
    }
}

#[test]
fn the_fmu_state_fuzz_corpus_replays_without_a_broken_promise() {
    replay_corpus(&corpus("fmu_state_vehicle"), run_state::<Vehicle>);
    // Every single-byte corruption of a real state is refused or restores a usable state.
    for position in 0..=255u8 {
        run_state::<Vehicle>(&[1, 0, position, 0x5a, 1, position, 0x01]);
    }
}
