//! Log lines: their time, their categories, and percent signs.

use super::*;

#[test]
fn every_log_line_starts_with_the_simulation_time() {
    // A physical step's event carries the step's end, a sample's event the sample's instant; a refused call
    // the communication point it was made at.
    fn lines<M: SlaveModel>(name: &str) -> Vec<String> {
        let h = Handle::<M>::new(name, true);
        h.init(None);
        assert_eq!(h.step(0.0, 0.5), OK);
        assert_eq!(h.step(0.5, 0.75), OK);
        assert_eq!(h.set_real(&[SETTING], &[2.0]), ERROR);
        messages_of(name).into_iter().map(|(_, m)| m).collect()
    }
    assert_eq!(
        lines::<Physical>("time_physical"),
        [
            "t = 1.000 s: 1000 steps",
            "t = 1.250 s: fmi2SetReal: `setting` is a fixed parameter and cannot be set after initialization"
        ]
    );
    assert_eq!(
        lines::<Sampled>("time_sampled"),
        [
            "t = 0.999 s: 1000 steps",
            "t = 1.250 s: fmi2SetReal: `setting` is a fixed parameter and cannot be set after initialization"
        ]
    );
    // Before the experiment is set up there is no time yet but the start's.
    let h = Handle::<Physical>::new("time_early", false);
    assert_eq!(h.step(0.0, 0.01), ERROR);
    assert!(
        h.errors()[0].starts_with("t = 0.000 s: fmi2DoStep: illegal call sequence"),
        "{:?}",
        h.errors()
    );
}

#[test]
fn debug_logging_is_honoured_by_category() {
    let h = Handle::<Physical>::new("categories", false);
    h.init(None);
    assert_eq!(h.step(0.0, 1.0), OK);
    assert!(
        messages_of("categories").is_empty(),
        "events are off by default"
    );
    let events = CString::new("logEvents").unwrap();
    let names = [events.as_ptr()];
    // SAFETY: live instance, one category name.
    let status = unsafe { api::set_debug_logging::<Physical>(h.c, 1, 1, names.as_ptr()) };
    assert_eq!(status, OK);
    assert_eq!(h.step(1.0, 1.0), OK);
    assert_eq!(
        messages_of("categories").len(),
        1,
        "{:?}",
        messages_of("categories")
    );
    let unknown = CString::new("logNonsense").unwrap();
    let names = [unknown.as_ptr()];
    // SAFETY: live instance, one category name.
    let status = unsafe { api::set_debug_logging::<Physical>(h.c, 1, 1, names.as_ptr()) };
    assert_eq!(status, ERROR);
    assert!(h.errors()[0].contains("unknown log category `logNonsense`"));
}

#[test]
fn percent_signs_in_messages_are_never_read_as_formats() {
    let h = Handle::<Physical>::new("percent %s %n %d", false);
    assert_eq!(h.step(0.0, 0.01), ERROR);
    // The instance name with its % signs came back intact: it went through "%s", not as the format.
    assert!(!errors_of("percent %s %n %d").is_empty());
}
