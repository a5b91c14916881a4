//! The packaged `Driver.fmu` as a simulator team meets it: a parameter out of range is refused when it is set,
//! the conflicts between parameters come in one message at `fmi2ExitInitializationMode`, an input out of its
//! declared range is clamped with one warning, and every log line carries the simulation time.

use fmi_host::fmu::{FmuArchive, Instance, Status};
use integration_tests::packaged_fmu;

fn driver() -> fmi_host::fmu::Fmu {
    FmuArchive::open(packaged_fmu("Driver"))
        .and_then(FmuArchive::load)
        .expect("Driver.fmu loads")
}

/// The value of the `controller` enumeration item `mpc`.
const MPC: i32 = 3;

fn joined(messages: &[fmi_host::fmu::LogRecord]) -> String {
    messages
        .iter()
        .map(|m| m.message.clone())
        .collect::<Vec<_>>()
        .join(" | ")
}

fn initialise(instance: &mut Instance) -> Result<Status, fmi_host::fmu::FmiError> {
    instance.setup_experiment(None, 0.0, Some(100.0))?;
    instance.enter_initialization_mode()?;
    instance.exit_initialization_mode()
}

#[test]
fn a_parameter_out_of_range_is_refused_when_it_is_set() {
    let fmu = driver();
    let mut instance = fmu.instantiate("ranges", false, true).expect("instantiate");
    for (name, value, range) in [
        ("sample_time", 5.0, "[0.001, 1]"),
        ("reaction_time", -1.0, "[0, 1]"),
    ] {
        let error = instance
            .set_real_by_name(name, value)
            .expect_err("refused at once");
        assert_eq!(error.status(), Some(Status::Error), "{name}");
        let messages = joined(error.messages());
        assert!(
            messages.contains(&format!(
                "fmi2SetReal: `{name}` = {value} is outside its range {range}; the value was not applied"
            )),
            "{messages}"
        );
    }
    let error = instance
        .set_integer_by_name("mpc_control_moves", 0)
        .expect_err("refused at once");
    assert!(
        joined(error.messages()).contains("`mpc_control_moves` = 0 is outside its range [1, 30]"),
        "{}",
        joined(error.messages())
    );
    // Nothing was applied: the defaults initialise.
    initialise(&mut instance).expect("the defaults are valid");
    assert_eq!(
        instance.get_real_by_name("sample_time").expect("read"),
        0.02
    );
}

#[test]
fn every_conflict_between_parameters_is_named_in_one_message_at_exit() {
    let fmu = driver();
    let mut instance = fmu
        .instantiate("conflicts", false, true)
        .expect("instantiate");
    instance
        .set_integer_by_name("controller", MPC)
        .expect("controller = mpc");
    // Each value is in range, but together the MPC would read the preview 2.3 s ahead and the driver 2.7 s, of a 1 s preview, and 30 moves do not fit
    // into 20 samples.
    for (name, value) in [
        ("preview_step", 0.1),
        ("mpc_horizon", 2.0),
        ("reference_lead", 2.5),
    ] {
        instance.set_real_by_name(name, value).expect(name);
    }
    instance
        .set_integer_by_name("mpc_control_moves", 30)
        .expect("in range");
    instance
        .set_real_by_name("sample_time", 0.1)
        .expect("in range");
    let error = initialise(&mut instance).expect_err("conflicting parameters");
    let errors: Vec<String> = error
        .messages()
        .iter()
        .filter(|r| r.status == Status::Error)
        .map(|r| r.message.clone())
        .collect();
    assert_eq!(errors.len(), 1, "{errors:?}");
    let message = &errors[0];
    assert!(
        message.contains("fmi2ExitInitializationMode: 3 problems: parameter `mpc_horizon`: ")
            && message.contains("; parameter `reference_lead`: ")
            && message.contains(
                "; parameter `mpc_control_moves`: 30 moves do not fit into a horizon of 20"
            ),
        "{message}"
    );
    // Corrected all at once, the second attempt initialises.
    instance
        .set_real_by_name("preview_step", 0.5)
        .expect("preview_step");
    instance
        .set_real_by_name("reference_lead", 0.5)
        .expect("reference_lead");
    instance
        .set_integer_by_name("mpc_control_moves", 8)
        .expect("mpc_control_moves");
    instance
        .exit_initialization_mode()
        .expect("every problem was named the first time");
}

#[test]
fn inputs_out_of_their_declared_range_are_clamped_and_warned_about_once() {
    let fmu = driver();
    let mut instance = fmu.instantiate("inputs", false, true).expect("instantiate");
    initialise(&mut instance).expect("initialised");
    instance.take_log_records();
    for (name, value, clamped) in [
        ("desired_speed", -5.0, 0.0),
        ("desired_speed", 1.0e6, 100.0),
        ("desired_speed_ahead_3", -5.0, -1.0),
        ("speed", -7.0, -2.0),
        ("engine_speed", 50_000.0, 10_000.0),
    ] {
        assert_eq!(
            instance.set_real_by_name(name, value).expect(name),
            Status::Warning,
            "{name} = {value}"
        );
        assert_eq!(
            instance.get_real_by_name(name).expect(name),
            clamped,
            "{name}"
        );
    }
    assert_eq!(
        instance.set_integer_by_name("gear", 99).expect("gear"),
        Status::Warning
    );
    assert_eq!(instance.get_integer_by_name("gear").expect("gear"), 18);
    // A measured speed a little below 0 is normal and passes as it is.
    assert_eq!(
        instance.set_real_by_name("speed", -0.3).expect("speed"),
        Status::Ok
    );
    assert_eq!(instance.get_real_by_name("speed").expect("speed"), -0.3);
    let warnings: Vec<String> = instance
        .take_log_records()
        .into_iter()
        .filter(|r| r.status == Status::Warning)
        .map(|r| r.message)
        .collect();
    assert_eq!(
        warnings,
        [
            "t = 0.000 s: fmi2SetReal: `desired_speed` = -5 is outside its range and was clamped to 0 (warned once per instance)",
            "t = 0.000 s: fmi2SetReal: `desired_speed_ahead_3` = -5 is outside its range and was clamped to -1 (warned once per instance)",
            "t = 0.000 s: fmi2SetReal: `speed` = -7 is outside its range and was clamped to -2 (warned once per instance)",
            "t = 0.000 s: fmi2SetReal: `engine_speed` = 50000 is outside its range and was clamped to 10000 (warned once per instance)",
            "t = 0.000 s: fmi2SetInteger: `gear` = 99 is outside its range and was clamped to 18 (warned once per instance)",
        ]
    );
}

#[test]
fn a_clamped_preview_point_still_means_not_given() {
    // -5 and -1 both say "not given": the driver repeats the point before and so drives the same pedals.
    let run = |not_given: f64| {
        let fmu = driver();
        let mut instance = fmu
            .instantiate("preview", false, false)
            .expect("instantiate");
        initialise(&mut instance).expect("initialised");
        instance
            .set_real_by_name("desired_speed", 10.0)
            .expect("desired");
        for k in 1..=10 {
            instance
                .set_real_by_name(&format!("desired_speed_ahead_{k}"), not_given)
                .expect("preview point");
        }
        let mut pedals = Vec::new();
        let mut t = 0.0;
        for _ in 0..100 {
            instance.do_step(t, 0.02, true).expect("doStep");
            t += 0.02;
            pedals.push(instance.get_real_by_name("accelerator_pedal").expect("gas"));
        }
        pedals
    };
    let given_as_minus_one = run(-1.0);
    assert!(
        given_as_minus_one.iter().any(|&p| p > 0.0),
        "the driver pulls away"
    );
    assert_eq!(run(-5.0), given_as_minus_one);
}

#[test]
fn every_driver_log_line_carries_the_simulation_time() {
    let fmu = driver();
    let mut instance = fmu.instantiate("timed", false, true).expect("instantiate");
    // Raw steps of the desired speed, so that the foot moves within the 3 s run (the reference shaping
    // would follow them at 1 m/s²); the log lines are what is checked.
    instance
        .set_boolean_by_name("comfort_shaping", false)
        .expect("comfort_shaping");
    initialise(&mut instance).expect("initialised");
    // Pull away, then brake: the foot moves at samples the outputs show, and each move is a logged event.
    let names = ["None", "Accelerator", "Brake", "Moving"];
    let mut expected = Vec::new();
    let mut foot = instance.get_integer_by_name("active_pedal").expect("foot");
    let mut t = 0.0;
    for k in 0..150 {
        let (desired, speed) = if k < 50 { (10.0, 0.0) } else { (0.0, 5.0) };
        instance
            .set_real_by_name("desired_speed", desired)
            .expect("desired");
        instance.set_real_by_name("speed", speed).expect("speed");
        instance.do_step(t, 0.02, true).expect("doStep");
        // One step of the sample time runs the sample at its start: the outputs are that sample's.
        let now = instance.get_integer_by_name("active_pedal").expect("foot");
        if now != foot {
            expected.push(format!(
                "t = {t:.3} s: foot: {} -> {}",
                names[foot as usize], names[now as usize]
            ));
            foot = now;
        }
        t += 0.02;
    }
    assert!(expected.len() >= 3, "{expected:?}");
    instance
        .set_real_by_name("sample_time", 0.05)
        .expect_err("a fixed parameter after initialization");
    let records = instance.take_log_records();
    let events: Vec<String> = records
        .iter()
        .filter(|r| r.message.contains("foot: "))
        .map(|r| r.message.clone())
        .collect();
    assert_eq!(events, expected);
    let refusal = records.last().expect("the refusal");
    assert!(
        refusal
            .message
            .starts_with("t = 3.000 s: fmi2SetReal: `sample_time` is a fixed parameter"),
        "{}",
        refusal.message
    );
    for record in &records {
        assert!(record.message.starts_with("t = "), "{}", record.message);
    }
}
