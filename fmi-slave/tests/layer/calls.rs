//! The state machine, instance and pointer checks, value checks and ranges, parameters.

use super::*;

// ---- tests -----------------------------------------------------------------------------------------------

#[test]
fn do_step_before_initialization_is_an_illegal_call_sequence() {
    let h = Handle::<Physical>::new("early_step", false);
    assert_eq!(h.step(0.0, 0.01), ERROR);
    assert!(
        h.errors()
            .iter()
            .any(|m| m.contains("fmi2DoStep: illegal call sequence")),
        "{:?}",
        h.errors()
    );
    // Nothing changed: the normal sequence still works.
    h.init(None);
    assert_eq!(h.step(0.0, 0.01), OK);
}

#[test]
fn reading_values_before_initialization_mode_is_refused() {
    let h = Handle::<Physical>::new("early_read", false);
    assert_eq!(h.real(SUM).0, ERROR);
    assert!(h.errors()[0]
        .contains("fmi2GetReal: illegal call sequence: not allowed in state instantiated"));
}

#[test]
fn wrong_guid_and_model_exchange_are_refused_with_a_message() {
    let functions = callbacks();
    let name = CString::new("wrong_guid").unwrap();
    let guid = CString::new("{00000000-0000-0000-0000-000000000000}").unwrap();
    // SAFETY: valid arguments.
    let c = unsafe {
        api::instantiate::<Physical>(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(
        errors_of("wrong_guid")[0].contains("does not match"),
        "{:?}",
        errors_of("wrong_guid")
    );

    let name = CString::new("model_exchange").unwrap();
    let guid = CString::new(fmi_slave::guid::<Physical>()).unwrap();
    // SAFETY: valid arguments.
    let c = unsafe {
        api::instantiate::<Physical>(
            name.as_ptr(),
            sys::fmi2Type_fmi2ModelExchange,
            guid.as_ptr(),
            ptr::null(),
            &functions,
            0,
            0,
        )
    };
    assert!(c.is_null());
    assert!(errors_of("model_exchange")[0].contains("model exchange"));

    // SAFETY: a null callback structure is refused without being read.
    let c = unsafe {
        api::instantiate::<Physical>(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            ptr::null(),
            0,
            0,
        )
    };
    assert!(c.is_null());
}

#[test]
fn null_and_foreign_instance_pointers_are_refused() {
    let mut value = 0.0;
    let vr = SUM;
    let mut not_an_instance = [0u64; 8];
    // SAFETY: null and a zeroed buffer whose first word is not the magic are both refused before use.
    unsafe {
        assert_eq!(
            api::get_real::<Physical>(ptr::null_mut(), &vr, 1, &mut value),
            ERROR
        );
        assert_eq!(
            api::do_step::<Physical>(ptr::null_mut(), 0.0, 0.1, 0),
            ERROR
        );
        let foreign = not_an_instance.as_mut_ptr().cast();
        assert_eq!(
            api::get_real::<Physical>(foreign, &vr, 1, &mut value),
            ERROR
        );
        api::free_instance::<Physical>(ptr::null_mut());
    }
}

#[test]
fn a_component_of_another_model_is_refused_and_left_as_it_was() {
    // A host that loads two FMUs of this layer and passes one's component to the other's functions (issue
    // 16): both models' calls refuse the other's component, free ignores it, and both instances go on.
    let physical = Handle::<Physical>::new("cross_physical", false);
    let sampled = Handle::<Sampled>::new("cross_sampled", false);
    physical.init(None);
    sampled.init(None);
    assert_eq!(physical.step(0.0, 0.01), OK);
    let mut value = f64::NAN;
    // SAFETY: both are live components of this layer; each call must refuse the other model's one unread.
    unsafe {
        assert_eq!(
            api::get_real::<Sampled>(physical.c, &SUM, 1, &mut value),
            ERROR
        );
        assert_eq!(api::do_step::<Sampled>(physical.c, 0.01, 0.01, 1), ERROR);
        assert_eq!(api::terminate::<Physical>(sampled.c), ERROR);
        assert_eq!(api::reset::<Physical>(sampled.c), ERROR);
        api::free_instance::<Sampled>(physical.c);
        api::free_instance::<Physical>(sampled.c);
    }
    assert!(value.is_nan(), "nothing was written");
    // No log line went to either instance's logger: neither was the called model's.
    assert!(messages_of("cross_physical").is_empty());
    assert!(messages_of("cross_sampled").is_empty());
    // Both are untouched and still live.
    assert_eq!(physical.integer(STEPS).1, 10);
    assert_eq!(physical.step(0.01, 0.01), OK);
    assert_eq!(sampled.step(0.0, 0.01), OK);
    assert_eq!(physical.integer(STEPS).1, 20);
}

#[test]
fn null_arrays_with_a_nonzero_length_are_refused() {
    let h = Handle::<Physical>::new("null_arrays", false);
    h.init(None);
    let mut value = 0.0;
    // SAFETY: the null arrays are refused before they are read.
    unsafe {
        assert_eq!(
            api::get_real::<Physical>(h.c, ptr::null(), 1, &mut value),
            ERROR
        );
        assert_eq!(
            api::get_real::<Physical>(h.c, &SUM, 1, ptr::null_mut()),
            ERROR
        );
        assert_eq!(
            api::get_real::<Physical>(h.c, ptr::null(), 0, ptr::null_mut()),
            OK
        );
    }
    assert!(h.errors()[0].contains("null pointer"));
}

#[test]
fn unknown_value_references_and_wrong_types_are_named() {
    let h = Handle::<Physical>::new("unknown_vr", false);
    h.init(None);
    assert_eq!(h.real(999).0, ERROR);
    assert_eq!(h.real(STEPS).0, ERROR);
    let errors = h.errors();
    assert!(
        errors[0].contains("unknown value reference 999"),
        "{errors:?}"
    );
    assert!(
        errors[1].contains("`steps`, a Integer variable, not a Real"),
        "{errors:?}"
    );
}

#[test]
fn a_refused_set_changes_nothing() {
    let h = Handle::<Physical>::new("atomic_set", false);
    h.init(None);
    assert_eq!(h.set_real(&[INPUT], &[2.0]), OK);
    // The second value is NaN: neither is applied.
    assert_eq!(h.set_real(&[INPUT, TUNABLE], &[3.0, f64::NAN]), ERROR);
    assert_eq!(h.real(INPUT).1, 2.0);
    assert!(
        h.errors()[0].contains("`tunable` = NaN is not a finite number"),
        "{:?}",
        h.errors()
    );
}

#[test]
fn out_of_range_inputs_are_clamped_and_warned_once() {
    let h = Handle::<Physical>::new("clamp_once", true);
    h.init(None);
    assert_eq!(h.set_real(&[INPUT], &[25.0]), WARNING);
    assert_eq!(h.real(INPUT).1, 10.0);
    assert_eq!(h.set_real(&[INPUT], &[-30.0]), WARNING);
    assert_eq!(h.real(INPUT).1, -10.0);
    let warnings: Vec<_> = messages_of("clamp_once")
        .into_iter()
        .filter(|(l, _)| *l == log::Level::Warn)
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0]
        .1
        .contains("`input` = 25 is outside its range and was clamped to 10"));
}

#[test]
fn out_of_range_integer_inputs_are_clamped_and_warned_once() {
    let h = Handle::<Physical>::new("clamp_integer_once", true);
    h.init(None);
    assert_eq!(h.set_integer(LEVEL, 99), WARNING);
    assert_eq!(h.integer(LEVEL).1, 9);
    assert_eq!(h.set_integer(LEVEL, -5), WARNING);
    assert_eq!(h.integer(LEVEL).1, 0);
    assert_eq!(h.set_integer(LEVEL, 4), OK);
    assert_eq!(h.integer(LEVEL).1, 4);
    let warnings: Vec<_> = messages_of("clamp_integer_once")
        .into_iter()
        .filter(|(l, _)| *l == log::Level::Warn)
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0]
            .1
            .ends_with("fmi2SetInteger: `level` = 99 is outside its range and was clamped to 9 (warned once per instance)"),
        "{warnings:?}"
    );
}

#[test]
fn out_of_range_parameters_are_refused_naming_the_variable() {
    let h = Handle::<Physical>::new("param_range", false);
    assert_eq!(h.set_real(&[SETTING], &[7.0]), ERROR);
    assert!(h.errors()[0].contains("`setting` = 7 is outside its range [0, 5]"));
    assert_eq!(h.set_integer(MODE_VR, 3), ERROR);
    assert!(
        h.errors()[1].contains("`mode` = 3 is no Mode (1 = a, 2 = b)"),
        "{:?}",
        h.errors()
    );
}

#[test]
fn fixed_parameters_cannot_be_set_after_initialization_but_tunable_ones_can() {
    let h = Handle::<Physical>::new("fixed_after_init", false);
    h.init(None);
    assert_eq!(h.set_real(&[SETTING], &[2.0]), ERROR);
    assert!(h.errors()[0]
        .contains("`setting` is a fixed parameter and cannot be set after initialization"));
    assert_eq!(h.set_real(&[TUNABLE], &[2.0]), OK);
    assert_eq!(h.set_real(&[SUM], &[2.0]), ERROR);
    assert!(h.errors()[1].contains("`sum` is read-only (causality output)"));
}

#[test]
fn a_model_refusing_its_parameters_keeps_initialization_mode() {
    let h = Handle::<Physical>::new("bad_label", false);
    let vr = 24u32;
    let bad = CString::new("bad").unwrap();
    let good = CString::new("good").unwrap();
    // SAFETY: live instance, one string each.
    unsafe {
        assert_eq!(api::set_string::<Physical>(h.c, &vr, 1, &bad.as_ptr()), OK);
        assert_eq!(api::enter_initialization_mode::<Physical>(h.c), OK);
        assert_eq!(api::exit_initialization_mode::<Physical>(h.c), ERROR);
        assert!(h.errors()[0].contains("parameter `label`"));
        assert_eq!(api::set_string::<Physical>(h.c, &vr, 1, &good.as_ptr()), OK);
        assert_eq!(api::exit_initialization_mode::<Physical>(h.c), OK);
    }
}

#[test]
fn after_a_refused_exit_the_usual_cleanup_ends_without_another_error() {
    // fmpy users write `try: ... exitInitializationMode() ... finally: terminate(); freeInstance()`: after the
    // refusal the cleanup must not add an "illegal call sequence" (issue 16 item 7).
    let h = Handle::<Physical>::new("refused_then_cleanup", false);
    let vr = 24u32;
    let bad = CString::new("bad").unwrap();
    // SAFETY: live instance, one string.
    unsafe {
        assert_eq!(api::set_string::<Physical>(h.c, &vr, 1, &bad.as_ptr()), OK);
        assert_eq!(api::enter_initialization_mode::<Physical>(h.c), OK);
        assert_eq!(api::exit_initialization_mode::<Physical>(h.c), ERROR);
        assert_eq!(api::terminate::<Physical>(h.c), OK);
    }
    assert_eq!(h.errors().len(), 1, "only the refusal: {:?}", h.errors());
    assert!(h.errors()[0].contains("parameter `label`"));
    // Terminated like any instance: values can be read, a step cannot be made, reset starts over.
    assert_eq!(h.real(SUM).0, OK);
    assert_eq!(h.step(0.0, 0.01), ERROR);
    // SAFETY: live instance.
    assert_eq!(unsafe { api::reset::<Physical>(h.c) }, OK);
    h.init(None);
    assert_eq!(h.step(0.0, 0.01), OK);
}

#[test]
fn terminate_in_initialization_mode_stays_illegal_without_a_refusal() {
    let h = Handle::<Physical>::new("terminate_in_init", false);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(api::enter_initialization_mode::<Physical>(h.c), OK);
        assert_eq!(api::terminate::<Physical>(h.c), ERROR);
    }
    assert!(h.errors()[0].contains("fmi2Terminate: illegal call sequence"));
}

#[test]
fn strings_come_back_and_stay_valid_until_the_next_call() {
    let h = Handle::<Physical>::new("strings", false);
    h.init(None);
    let vr = 24u32;
    let mut out: sys::fmi2String = ptr::null();
    // SAFETY: live instance; the returned pointer is read before the next call.
    unsafe {
        assert_eq!(api::get_string::<Physical>(h.c, &vr, 1, &mut out), OK);
        assert_eq!(CStr::from_ptr(out as *const c_char).to_str().unwrap(), "x");
    }
}

#[test]
fn many_instances_in_one_process_are_independent() {
    let handles: Vec<_> = (0..100)
        .map(|i| Handle::<Physical>::new(&format!("many{i}"), false))
        .collect();
    for (i, h) in handles.iter().enumerate() {
        assert_eq!(h.set_real(&[SETTING], &[(i % 5) as f64]), OK);
        h.init(None);
        assert_eq!(h.set_real(&[INPUT], &[1.0]), OK);
        assert_eq!(h.step(0.0, 0.01), OK);
    }
    for (i, h) in handles.iter().enumerate() {
        assert_eq!(h.real(SUM).1, 10.0 * (i % 5) as f64);
    }
}

#[test]
fn the_table_renders_a_model_description_with_its_guid() {
    let xml = fmi_slave::model_description::<Physical>().unwrap();
    assert!(xml.contains(&format!(r#"guid="{}""#, fmi_slave::guid::<Physical>())));
    assert!(xml.contains(r#"<ScalarVariable name="input" valueReference="1""#));
    assert!(xml.contains(r#"<Enumeration declaredType="Mode" start="1"/>"#));
    assert_ne!(fmi_slave::guid::<Physical>(), fmi_slave::guid::<Sampled>());
}
