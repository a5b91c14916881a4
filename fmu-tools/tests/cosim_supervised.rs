//! `Cosimulation::run_supervised`, the master's hook for the calibration's experiments: the supervisor sees
//! each record tick's row before it is recorded and before anything steps at that tick, and may end the run
//! there.

mod cosim_support;

use cosim_support::{config, fixture, participant};
use fmi_host::cosim::{Cosimulation, Outcome, Supervision};

#[test]
fn the_supervisor_sees_every_row_as_recorded_and_ends_the_run_at_its_tick() {
    let fixture = fixture();
    let cosim = Cosimulation::new(config(
        vec![participant("a", &fixture.fmu, 0.01, &[])],
        &[],
        vec![],
        1.0,
    ))
    .unwrap();
    let steps = cosim
        .recorded_names()
        .iter()
        .position(|n| n == "a.steps")
        .expect("a.steps recorded");
    let mut seen = Vec::new();
    let result = cosim
        .run_supervised(&mut |time_s, row| {
            seen.push((time_s, row[steps]));
            if time_s >= 0.5 {
                Supervision::End
            } else {
                Supervision::Continue
            }
        })
        .unwrap();
    assert_eq!(result.outcome, Outcome::Ended { time_s: 0.5 });
    assert!(result.outcome.is_ended() && !result.outcome.is_completed());
    let recording = &result.recording;
    // Rows every 10 ms from 0 to 0.5 s, the last one the tick it ended at; nothing stepped there.
    assert_eq!(recording.len(), 51);
    assert_eq!(recording.time_s().last().copied(), Some(0.5));
    assert_eq!(recording.last("a.steps"), Some(50.0));
    let column = recording.column("a.steps").unwrap();
    let recorded: Vec<(f64, f64)> = recording
        .time_s()
        .iter()
        .copied()
        .zip(column.iter().copied())
        .collect();
    assert_eq!(
        seen, recorded,
        "the supervisor saw each row as it was recorded"
    );
}

#[test]
fn a_supervisor_ending_the_run_at_the_stop_time_completes_it() {
    let fixture = fixture();
    let cosim = Cosimulation::new(config(
        vec![participant("a", &fixture.fmu, 0.01, &[])],
        &[],
        vec![],
        0.2,
    ))
    .unwrap();
    let mut calls = 0;
    let result = cosim
        .run_supervised(&mut |_, _| {
            calls += 1;
            // Asked to end at the stop time, the run completes as any other.
            if calls > 20 {
                Supervision::End
            } else {
                Supervision::Continue
            }
        })
        .unwrap();
    assert!(result.outcome.is_completed(), "{}", result.outcome);
    assert_eq!(calls, 21, "one call per record tick, 0 to 0.2 s");
    assert_eq!(result.recording.len(), 21);
}
