//! FMU state through the C API of the packaged FMUs: run to t1, save, run to t2, restore, run to t2 again:
//! identical outputs, bit for bit; the same through a serialized copy in a fresh instance; a corrupted or
//! foreign byte string is refused with fmi2Error, never read. Both FMUs, each driver controller, and the two
//! in a closed loop saved and restored together.

use std::ptr;

use fmi_host::fmu::{Fmu, FmuArchive, Instance};
use fmi_host::model_description::{Causality, SimpleTypeKind, VariableType};
use fmi_sys::fmi2 as sys;
use integration_tests::packaged_fmu;

fn load(name: &str) -> Fmu {
    FmuArchive::open(packaged_fmu(name))
        .and_then(FmuArchive::load)
        .expect("loads")
}

fn initialized(fmu: &Fmu, name: &str, parameters: &[(&str, f64)]) -> Instance {
    initialized_with(fmu, name, &[], parameters)
}

/// An initialized instance with these enumeration/integer and Real parameters.
fn initialized_with(
    fmu: &Fmu,
    name: &str,
    integers: &[(&str, i32)],
    parameters: &[(&str, f64)],
) -> Instance {
    let mut instance = fmu.instantiate(name, false, false).expect("instantiate");
    instance.setup_experiment(None, 0.0, None).expect("setup");
    for (parameter, value) in integers {
        instance
            .set_integer_by_name(parameter, *value)
            .expect("parameter");
    }
    for (parameter, value) in parameters {
        instance
            .set_real_by_name(parameter, *value)
            .expect("parameter");
    }
    instance.enter_initialization_mode().expect("enter");
    instance.exit_initialization_mode().expect("exit");
    instance
}

/// The items of the driver's `controller` enumeration (name, value), as its model description declares them.
fn controller_items(fmu: &Fmu) -> Vec<(String, i32)> {
    let description = fmu.model_description();
    let declared = description
        .variable("controller")
        .and_then(|v| v.declared_type())
        .expect("controller is an enumeration");
    match description.type_definition(declared).map(|t| &t.kind) {
        Some(SimpleTypeKind::Enumeration(enumeration)) => enumeration
            .items
            .iter()
            .map(|item| (item.name.clone(), item.value))
            .collect(),
        other => panic!("{declared} is no enumeration: {other:?}"),
    }
}

/// The value of the driver's controller item `name`.
fn controller_value(fmu: &Fmu, name: &str) -> i32 {
    controller_items(fmu)
        .into_iter()
        .find(|(item, _)| item == name)
        .map(|(_, value)| value)
        .unwrap_or_else(|| panic!("no controller {name}"))
}

fn references(fmu: &Fmu, causality: Causality) -> Vec<u32> {
    fmu.model_description()
        .variables()
        .iter()
        .filter(|v| v.causality == causality && v.variable_type() == VariableType::Real)
        .map(|v| v.value_reference)
        .collect()
}

/// Steps from `from_s` for `steps` 10 ms steps with a varied input schedule; the Real outputs at the end.
fn drive(fmu: &Fmu, instance: &mut Instance, from_s: f64, steps: usize) -> (f64, Vec<u64>) {
    let inputs = references(fmu, Causality::Input);
    let outputs = references(fmu, Causality::Output);
    let mut values = vec![0.0; inputs.len()];
    let mut out = vec![0.0; outputs.len()];
    let mut t = from_s;
    for _ in 0..steps {
        let phase = ((t / 7.0) as usize) % 4;
        for (i, value) in values.iter_mut().enumerate() {
            *value = match (inputs.len(), i) {
                // Vehicle: gas, brake, grade.
                (3, 0) => [60.0, 30.0, 0.0, 0.0][phase],
                (3, 1) => [0.0, 0.0, 40.0, 0.0][phase],
                (3, _) => 0.01,
                // Driver: speeds.
                _ => [5.0, 12.0, 8.0, 0.0][phase] + 0.1 * i as f64,
            };
        }
        instance.set_real(&inputs, &values).expect("set");
        instance.do_step(t, 0.01, true).expect("step");
        t += 0.01;
    }
    instance.get_real(&outputs, &mut out).expect("get");
    (t, out.iter().map(|v| v.to_bits()).collect())
}

fn get_state(instance: &Instance) -> sys::fmi2FMUstate {
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    let f = instance
        .raw_binding()
        .fmi2GetFMUstate
        .as_ref()
        .expect("symbol");
    // SAFETY: a live instance and one output slot.
    let status = unsafe { f(instance.raw_component(), &mut state) };
    assert_eq!(
        status,
        sys::fmi2Status_fmi2OK,
        "{:?}",
        instance.take_log_records()
    );
    state
}

fn set_state(instance: &Instance, state: sys::fmi2FMUstate) -> sys::fmi2Status {
    let f = instance
        .raw_binding()
        .fmi2SetFMUstate
        .as_ref()
        .expect("symbol");
    // SAFETY: a live instance; the token is checked by the FMU.
    unsafe { f(instance.raw_component(), state) }
}

fn serialize(instance: &Instance, state: sys::fmi2FMUstate) -> Vec<u8> {
    let b = instance.raw_binding();
    let mut size = 0usize;
    // SAFETY: a live instance, one output slot, then a buffer of the size the FMU gave.
    unsafe {
        let status = b.fmi2SerializedFMUstateSize.as_ref().expect("symbol")(
            instance.raw_component(),
            state,
            &mut size,
        );
        assert_eq!(status, sys::fmi2Status_fmi2OK);
        let mut bytes = vec![0u8; size];
        let status = b.fmi2SerializeFMUstate.as_ref().expect("symbol")(
            instance.raw_component(),
            state,
            bytes.as_mut_ptr().cast(),
            size,
        );
        assert_eq!(status, sys::fmi2Status_fmi2OK);
        bytes
    }
}

fn deserialize(instance: &Instance, bytes: &[u8]) -> (sys::fmi2Status, sys::fmi2FMUstate) {
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    let f = instance
        .raw_binding()
        .fmi2DeSerializeFMUstate
        .as_ref()
        .expect("symbol");
    // SAFETY: a live instance, a buffer of `len` bytes and one output slot.
    let status = unsafe {
        f(
            instance.raw_component(),
            bytes.as_ptr().cast(),
            bytes.len(),
            &mut state,
        )
    };
    (status, state)
}

fn round_trips(name: &str, integers: &[(&str, i32)], parameters: &[(&str, f64)]) {
    let fmu = load(name);
    let mut instance = initialized_with(&fmu, "state", integers, parameters);
    let (t1, _) = drive(&fmu, &mut instance, 0.0, 1500);
    let saved = get_state(&instance);
    let bytes = serialize(&instance, saved);
    let (t2, first) = drive(&fmu, &mut instance, t1, 2000);
    assert_eq!(
        set_state(&instance, saved),
        sys::fmi2Status_fmi2OK,
        "{name}: restore"
    );
    let (t2_again, again) = drive(&fmu, &mut instance, t1, 2000);
    assert_eq!(t2.to_bits(), t2_again.to_bits());
    assert_eq!(first, again, "{name}: the run after the restore differs");

    // Through the bytes, in a fresh instance (whose parameters are its defaults: the state carries them).
    let fresh = fmu.instantiate("fresh", false, false).expect("instantiate");
    let (status, state) = deserialize(&fresh, &bytes);
    assert_eq!(
        status,
        sys::fmi2Status_fmi2OK,
        "{name}: {:?}",
        fresh.take_log_records()
    );
    assert_eq!(set_state(&fresh, state), sys::fmi2Status_fmi2OK);
    let mut fresh = fresh;
    let (_, copy) = drive(&fmu, &mut fresh, t1, 2000);
    assert_eq!(first, copy, "{name}: the serialized copy differs");

    // Corrupted and foreign byte strings are refused and change nothing.
    let before = drive(&fmu, &mut fresh, t2, 0).1;
    for index in [0, 12, bytes.len() / 3, bytes.len() - 2] {
        let mut corrupted = bytes.clone();
        corrupted[index] ^= 0x21;
        assert_eq!(
            deserialize(&fresh, &corrupted).0,
            sys::fmi2Status_fmi2Error,
            "{name}: byte {index}"
        );
    }
    assert_eq!(
        deserialize(&fresh, &bytes[..bytes.len() / 2]).0,
        sys::fmi2Status_fmi2Error
    );
    assert_eq!(
        set_state(&fresh, 0xDEAD_BEEF_usize as sys::fmi2FMUstate),
        sys::fmi2Status_fmi2Error
    );
    assert_eq!(
        drive(&fmu, &mut fresh, t2, 0).1,
        before,
        "{name}: a refused state changed the instance"
    );
    let log = fresh.take_log_records();
    assert!(
        log.iter().any(|r| r.message.contains("checksum mismatch")),
        "{log:?}"
    );
    assert!(
        log.iter().any(|r| r.message.contains("not a live state")),
        "{log:?}"
    );
}

#[test]
fn the_vehicle_restores_its_state_bit_for_bit_directly_and_through_bytes() {
    round_trips("Vehicle", &[], &[]);
}

#[test]
fn the_driver_restores_its_state_bit_for_bit_with_every_controller() {
    // Every item of the `controller` enumeration, each with its defaults (pi_ff's: the internal driver).
    let items = controller_items(&load("Driver"));
    assert!(items.len() >= 3, "{items:?}");
    for (_, controller) in items {
        round_trips("Driver", &[("controller", controller)], &[]);
    }
}

/// The driver and the vehicle in a closed loop (driver 20 ms, vehicle 10 ms, communication 10 ms) on a
/// staircase of desired speeds, from `from_s` for `steps` steps; the pedals and the speed at every step.
fn closed_loop(
    driver: &mut Instance,
    vehicle: &mut Instance,
    from_s: f64,
    steps: usize,
) -> Vec<u64> {
    let mut trace = Vec::with_capacity(3 * steps);
    let desired = |t: f64| [8.0, 16.0, 22.0, 10.0, 0.0][((t / 30.0) as usize) % 5];
    for k in 0..steps {
        let t = from_s + k as f64 * 0.01;
        let speed = vehicle.get_real_by_name("speed").expect("speed");
        let gear = vehicle.get_integer_by_name("gear").expect("gear");
        let engine = vehicle
            .get_real_by_name("engine_speed")
            .expect("engine speed");
        driver.set_real_by_name("speed", speed).expect("speed in");
        driver.set_integer_by_name("gear", gear).expect("gear in");
        driver
            .set_real_by_name("engine_speed", engine)
            .expect("engine speed in");
        driver
            .set_real_by_name("desired_speed", desired(t))
            .expect("desired");
        for k in 1..=10 {
            let ahead = desired(t + 0.5 * f64::from(k));
            driver
                .set_real_by_name(&format!("desired_speed_ahead_{k}"), ahead)
                .expect("preview");
        }
        driver.do_step(t, 0.01, true).expect("driver step");
        let gas = driver.get_real_by_name("accelerator_pedal").expect("gas");
        let brake = driver.get_real_by_name("brake_pedal").expect("brake");
        vehicle
            .set_real_by_name("accelerator_pedal", gas)
            .expect("gas in");
        vehicle
            .set_real_by_name("brake_pedal", brake)
            .expect("brake in");
        vehicle.do_step(t, 0.01, true).expect("vehicle step");
        trace.extend([gas.to_bits(), brake.to_bits(), speed.to_bits()]);
    }
    trace
}

#[test]
fn driver_and_vehicle_restore_together_bit_for_bit() {
    let driver_fmu = load("Driver");
    let vehicle_fmu = load("Vehicle");
    for name in ["pid", "mpc"] {
        let controller = controller_value(&driver_fmu, name);
        let mut driver =
            initialized_with(&driver_fmu, "driver", &[("controller", controller)], &[]);
        let mut vehicle = initialized(&vehicle_fmu, "vehicle", &[]);
        // 50 s: pulled away, shifted, on the second level.
        closed_loop(&mut driver, &mut vehicle, 0.0, 5000);
        let (driver_state, vehicle_state) = (get_state(&driver), get_state(&vehicle));
        let (driver_bytes, vehicle_bytes) = (
            serialize(&driver, driver_state),
            serialize(&vehicle, vehicle_state),
        );
        // On to 130 s: up to 22 m/s, down to 10 m/s with the brake.
        let first = closed_loop(&mut driver, &mut vehicle, 50.0, 8000);
        assert!(
            first.chunks(3).any(|s| f64::from_bits(s[1]) > 0.0),
            "controller {name}: the stretch brakes"
        );
        assert_eq!(set_state(&driver, driver_state), sys::fmi2Status_fmi2OK);
        assert_eq!(set_state(&vehicle, vehicle_state), sys::fmi2Status_fmi2OK);
        let again = closed_loop(&mut driver, &mut vehicle, 50.0, 8000);
        assert!(
            first == again,
            "controller {name}: the loop after the restore differs"
        );

        // Serialized copies in fresh instances of both.
        let mut fresh_driver = driver_fmu
            .instantiate("fresh driver", false, false)
            .expect("instantiate");
        let mut fresh_vehicle = vehicle_fmu
            .instantiate("fresh vehicle", false, false)
            .expect("instantiate");
        let (status, state) = deserialize(&fresh_driver, &driver_bytes);
        assert_eq!(
            status,
            sys::fmi2Status_fmi2OK,
            "{:?}",
            fresh_driver.take_log_records()
        );
        assert_eq!(set_state(&fresh_driver, state), sys::fmi2Status_fmi2OK);
        let (status, state) = deserialize(&fresh_vehicle, &vehicle_bytes);
        assert_eq!(status, sys::fmi2Status_fmi2OK);
        assert_eq!(set_state(&fresh_vehicle, state), sys::fmi2Status_fmi2OK);
        let copy = closed_loop(&mut fresh_driver, &mut fresh_vehicle, 50.0, 8000);
        assert!(
            first == copy,
            "controller {name}: the serialized copies differ"
        );

        // The one FMU's state is no state of the other.
        assert_eq!(
            deserialize(&fresh_vehicle, &driver_bytes).0,
            sys::fmi2Status_fmi2Error
        );
        assert_eq!(
            deserialize(&fresh_driver, &vehicle_bytes).0,
            sys::fmi2Status_fmi2Error
        );
    }
}

#[test]
fn the_simplified_vehicle_restores_its_state_bit_for_bit() {
    let fmu = load("Vehicle");
    let mut instance = fmu
        .instantiate("simplified", false, false)
        .expect("instantiate");
    instance
        .set_integer_by_name("model", 2)
        .expect("simplified model");
    instance.setup_experiment(None, 0.0, None).expect("setup");
    instance.enter_initialization_mode().expect("enter");
    instance.exit_initialization_mode().expect("exit");
    let (t1, _) = drive(&fmu, &mut instance, 0.0, 1000);
    let saved = get_state(&instance);
    let (_, first) = drive(&fmu, &mut instance, t1, 1000);
    assert_eq!(
        set_state(&instance, saved),
        sys::fmi2Status_fmi2OK,
        "{:?}",
        instance.take_log_records()
    );
    let (_, again) = drive(&fmu, &mut instance, t1, 1000);
    assert_eq!(first, again);
}
