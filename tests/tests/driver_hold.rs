//! The packaged `Driver.fmu` with `controller = hold`, through its C API: the pedals go to `hold_accelerator`
//! and `hold_brake` at the press rate and stay there whatever the inputs, one pedal at a time; a position
//! outside 0-100 % is refused when it is set.

use fmi_host::fmu::{Fmu, FmuArchive, Instance, Status};
use fmi_host::model_description::SimpleTypeKind;
use integration_tests::packaged_fmu;

fn driver() -> Fmu {
    FmuArchive::open(packaged_fmu("Driver"))
        .and_then(FmuArchive::load)
        .expect("Driver.fmu loads")
}

/// The value of the `controller` item `hold`, as the model description declares it.
fn hold_value(fmu: &Fmu) -> i32 {
    let description = fmu.model_description();
    let declared = description
        .variable("controller")
        .and_then(|v| v.declared_type())
        .expect("controller is an enumeration");
    let Some(SimpleTypeKind::Enumeration(enumeration)) =
        description.type_definition(declared).map(|t| &t.kind)
    else {
        panic!("{declared} is no enumeration");
    };
    enumeration
        .items
        .iter()
        .find(|item| item.name == "hold")
        .map(|item| item.value)
        .expect("an item hold")
}

/// An instance driving `controller = hold` with these pedal positions [%].
fn holding(fmu: &Fmu, accelerator_pct: f64, brake_pct: f64) -> Instance {
    let mut instance = fmu.instantiate("hold", false, false).expect("instantiate");
    instance
        .setup_experiment(None, 0.0, None)
        .expect("setup experiment");
    instance
        .set_integer_by_name("controller", hold_value(fmu))
        .expect("controller = hold");
    instance
        .set_real_by_name("hold_accelerator", accelerator_pct)
        .expect("hold_accelerator");
    instance
        .set_real_by_name("hold_brake", brake_pct)
        .expect("hold_brake");
    instance.enter_initialization_mode().expect("enter");
    instance.exit_initialization_mode().expect("exit");
    instance
}

/// Steps 20 ms communication intervals for `seconds` with inputs that change every step; the pedals after
/// each step (accelerator, brake) [%].
fn drive(instance: &mut Instance, seconds: f64) -> Vec<(f64, f64)> {
    let steps = (seconds / 0.02).round() as usize;
    (0..steps)
        .map(|k| {
            let wave = (k as f64 * 0.37).sin();
            for (name, value) in [
                ("desired_speed", 15.0 + 10.0 * wave),
                ("speed", 12.0 - 5.0 * wave),
                ("engine_speed", 1200.0 + 300.0 * wave),
            ] {
                instance.set_real_by_name(name, value).expect(name);
            }
            instance
                .set_integer_by_name("gear", 1 + (k % 12) as i32)
                .expect("gear");
            instance
                .do_step(k as f64 * 0.02, 0.02, true)
                .expect("do_step");
            (
                instance
                    .get_real_by_name("accelerator_pedal")
                    .expect("read"),
                instance.get_real_by_name("brake_pedal").expect("read"),
            )
        })
        .collect()
}

#[test]
fn hold_keeps_the_set_pedals_whatever_the_inputs_one_at_a_time() {
    let fmu = driver();
    let mut instance = holding(&fmu, 35.0, 0.0);
    let pedals = drive(&mut instance, 4.0);
    // 100 %/s: 35 % after 0.35 s, then held.
    assert!(
        pedals[..10].iter().all(|&(gas, _)| gas < 35.0),
        "{pedals:?}"
    );
    assert!(
        pedals[20..].iter().all(|&pedals| pedals == (35.0, 0.0)),
        "{pedals:?}"
    );
    // Both set: the brake (the larger) is pressed, the accelerator never.
    let mut both = holding(&fmu, 20.0, 45.0);
    let pedals = drive(&mut both, 4.0);
    assert!(pedals.iter().all(|&(gas, _)| gas == 0.0), "{pedals:?}");
    assert_eq!(pedals.last(), Some(&(0.0, 45.0)));
}

#[test]
fn a_held_position_outside_0_to_100_percent_is_refused_when_it_is_set() {
    let fmu = driver();
    let mut instance = fmu.instantiate("range", false, false).expect("instantiate");
    let error = instance
        .set_real_by_name("hold_accelerator", 150.0)
        .expect_err("refused");
    assert_eq!(error.status(), Some(Status::Error));
}
