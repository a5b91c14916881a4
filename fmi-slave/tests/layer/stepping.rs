//! Time keeping, internal steps, panics, discard and reset.

use super::*;

#[test]
fn do_step_rejects_a_wrong_communication_point_a_non_positive_step_and_passing_the_stop_time() {
    let h = Handle::<Physical>::new("do_step_checks", false);
    h.init(Some(0.05));
    assert_eq!(h.step(0.01, 0.01), ERROR);
    assert_eq!(h.step(0.0, 0.0), ERROR);
    assert_eq!(h.step(0.0, -0.01), ERROR);
    assert_eq!(h.step(0.0, f64::NAN), ERROR);
    assert_eq!(h.step(0.0, 0.06), ERROR);
    let errors = h.errors();
    assert!(
        errors[0].contains("currentCommunicationPoint 0.01 is not where the last step ended (0)"),
        "{errors:?}"
    );
    assert!(errors[1].contains("communicationStepSize 0 must be > 0"));
    assert!(errors[4].contains("would pass the stop time 0.05"));
    // Still usable, and a step that lands on the stop time up to rounding is accepted.
    assert_eq!(h.step(0.0, 0.02), OK);
    assert_eq!(h.step(0.02, 0.03 - 1e-15), OK);
    assert_eq!(h.integer(STEPS).1, 50);
}

#[test]
fn a_communication_step_that_is_no_multiple_of_the_model_step_keeps_whole_steps() {
    let h = Handle::<Physical>::new("non_multiple", false);
    h.init(None);
    let mut t = 0.0;
    for k in 1..=80 {
        assert_eq!(h.step(t, 0.0125), OK);
        t += 0.0125;
        // Physical timing: the steps that end at or before the communication point have run.
        let expected = (k as f64 * 12.5).floor() as i32;
        assert_eq!(h.integer(STEPS).1, expected, "after {k} steps of 12.5 ms");
    }
}

#[test]
fn a_sampled_model_runs_the_sample_at_the_start_of_the_interval() {
    let h = Handle::<Sampled>::new("sampled", false);
    // A 20 ms sample time, communication every 10 ms: a sample at 0, 20, 40 ms ...
    let vr = 26u32;
    let sample = 0.02;
    // SAFETY: live instance.
    let status = unsafe { api::set_real::<Sampled>(h.c, &vr, 1, &sample) };
    assert_eq!(status, OK);
    h.init(None);
    let mut t = 0.0;
    let mut counts = Vec::new();
    for _ in 0..6 {
        assert_eq!(h.step(t, 0.01), OK);
        t += 0.01;
        counts.push(h.integer(STEPS).1);
    }
    assert_eq!(counts, vec![1, 1, 2, 2, 3, 3]);
}

#[test]
fn twenty_four_hours_end_exactly_on_time() {
    // A master that adds its 10 ms step up in floating point for 24 h: the model keeps an integer step count,
    // so it has taken exactly 86 400 000 steps of 1 ms, and the stop time is reached, not missed.
    let h = Handle::<Physical>::new("twenty_four_hours", false);
    h.init(Some(86_400.0));
    let mut t = 0.0;
    let step = 0.01;
    for _ in 0..8_640_000 {
        assert_eq!(h.step(t, step), OK);
        t += step;
    }
    assert_ne!(
        t, 86_400.0,
        "the master's own clock drifted, as float sums do"
    );
    assert_eq!(h.integer(STEPS).1, 86_400_000);
    assert_eq!(
        h.step(t, step),
        ERROR,
        "a step past the stop time is refused"
    );
}

#[test]
fn a_panic_in_the_model_becomes_fmi2_fatal_and_only_free_remains() {
    let h = Handle::<Physical>::new("panics", false);
    assert_eq!(h.set_integer(PANIC_AT, 5), OK);
    h.init(None);
    assert_eq!(h.step(0.0, 0.01), FATAL);
    let fatal: Vec<_> = messages_of("panics")
        .into_iter()
        .filter(|(_, m)| m.contains("panic"))
        .collect();
    assert!(
        fatal[0].1.contains("deliberate panic at step 5"),
        "{fatal:?}"
    );
    assert_eq!(h.real(SUM).0, ERROR);
    // SAFETY: live instance.
    assert_eq!(unsafe { api::reset::<Physical>(h.c) }, ERROR);
}

#[test]
fn a_model_that_ends_the_simulation_gives_discard_and_the_terminated_status() {
    let h = Handle::<Physical>::new("discards", false);
    assert_eq!(h.set_integer(DISCARD_AT, 15), OK);
    h.init(None);
    assert_eq!(h.step(0.0, 0.01), OK);
    assert_eq!(h.step(0.01, 0.01), DISCARD);
    let mut terminated = 0;
    let mut last = 0.0;
    // SAFETY: live instance, one output each.
    unsafe {
        assert_eq!(
            api::get_boolean_status::<Physical>(
                h.c,
                sys::fmi2StatusKind_fmi2Terminated,
                &mut terminated
            ),
            OK
        );
        assert_eq!(
            api::get_real_status::<Physical>(
                h.c,
                sys::fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut last
            ),
            OK
        );
        assert_eq!(api::terminate::<Physical>(h.c), OK);
    }
    assert_eq!(terminated, 1);
    assert!((last - 0.015).abs() < 1e-12, "{last}");
}

#[test]
fn reset_gives_the_same_results_as_a_fresh_instance() {
    let run = |h: &Handle<Physical>| {
        assert_eq!(h.set_real(&[SETTING], &[2.0]), OK);
        h.init(None);
        let mut t = 0.0;
        for k in 0..100 {
            assert_eq!(h.set_real(&[INPUT], &[f64::from(k % 7)]), OK);
            assert_eq!(h.step(t, 0.01), OK);
            t += 0.01;
        }
        h.real(SUM).1
    };
    let h = Handle::<Physical>::new("reset_me", false);
    let first = run(&h);
    // SAFETY: live instance.
    assert_eq!(unsafe { api::reset::<Physical>(h.c) }, OK);
    assert_eq!(h.real(SETTING).0, ERROR, "back in the instantiated state");
    let second = run(&h);
    let fresh = run(&Handle::<Physical>::new("fresh", false));
    assert_eq!(first.to_bits(), second.to_bits());
    assert_eq!(first.to_bits(), fresh.to_bits());
}

#[test]
fn a_communication_step_needing_too_many_internal_steps_is_refused_without_running() {
    // Found by the fuzzer: a huge step would keep a fixed-step model busy for hours inside one call.
    let h = Handle::<Physical>::new("huge_step", false);
    h.init(None);
    assert_eq!(h.step(0.0, 1e300), ERROR);
    assert_eq!(h.step(0.0, 1e5), ERROR);
    assert!(h.errors()[0].contains("internal steps"), "{:?}", h.errors());
    assert_eq!(h.integer(STEPS).1, 0, "nothing ran");
    assert_eq!(h.step(0.0, 0.01), OK, "and the instance goes on");
}
