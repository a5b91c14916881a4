//! The FMU-state probe that carries a closed loop's state from one platform's build of the FMUs to another's:
//! `tests/tests/cross_platform.rs` runs it here (the linux64 libraries) and, as `examples/fmu_state_probe.rs`
//! built for Windows, under Wine on the win64 libraries of the same `.fmu` files.

use std::path::Path;
use std::ptr;

use fmi_host::fmu::{FmuArchive, Instance};
use fmi_sys::fmi2 as sys;

/// The states and what followed them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Probe {
    /// `fmi2SerializeFMUstate` of the driver at the save (or restore) point.
    pub driver_state: Vec<u8>,
    /// The same of the vehicle.
    pub vehicle_state: Vec<u8>,
    /// Gas, brake and speed (bit patterns) at every step after that point.
    pub trace: Vec<u64>,
}

/// Communication step of the loop [s].
pub const STEP_S: f64 = 0.01;

/// Runs `Driver.fmu` (with `controller`: 1 pid, 2 pi_ff, 3 mpc) and `Vehicle.fmu` of `fmu_dir` in a closed loop
/// on a staircase of desired speeds: from the start for `save_at_steps` steps, or, given `restore` (the driver's
/// and the vehicle's serialized states at that point), from those states in fresh instances. Then serializes
/// both states and runs `continue_steps` more steps.
///
/// # Panics
/// When an FMU does not load or a call fails: this is test code.
pub fn probe(
    fmu_dir: &Path,
    controller: i32,
    save_at_steps: usize,
    restore: Option<(&[u8], &[u8])>,
    continue_steps: usize,
) -> Probe {
    let load = |name: &str| {
        FmuArchive::open(fmu_dir.join(format!("{name}.fmu")))
            .and_then(FmuArchive::load)
            .expect("the FMU loads")
    };
    let (driver_fmu, vehicle_fmu) = (load("Driver"), load("Vehicle"));
    let mut driver = driver_fmu
        .instantiate("driver", false, false)
        .expect("instantiate the driver");
    let mut vehicle = vehicle_fmu
        .instantiate("vehicle", false, false)
        .expect("instantiate the vehicle");
    match restore {
        Some((driver_bytes, vehicle_bytes)) => {
            restore_state(&driver, driver_bytes);
            restore_state(&vehicle, vehicle_bytes);
        }
        None => {
            for (instance, integers) in [
                (&mut driver, &[("controller", controller)][..]),
                (&mut vehicle, &[]),
            ] {
                instance.setup_experiment(None, 0.0, None).expect("setup");
                for (name, value) in integers {
                    instance.set_integer_by_name(name, *value).expect("set");
                }
                instance.enter_initialization_mode().expect("enter");
                instance.exit_initialization_mode().expect("exit");
            }
            closed_loop(&mut driver, &mut vehicle, 0, save_at_steps);
        }
    }
    let driver_state = saved_bytes(&driver);
    let vehicle_state = saved_bytes(&vehicle);
    let trace = closed_loop(&mut driver, &mut vehicle, save_at_steps, continue_steps);
    Probe {
        driver_state,
        vehicle_state,
        trace,
    }
}

/// The loop of `tests/fmu_state.rs` (driver 20 ms, vehicle 1 ms inside, communication 10 ms), from step
/// `from_step`; the time is the step count times [`STEP_S`], so both sides compute the same times.
fn closed_loop(
    driver: &mut Instance,
    vehicle: &mut Instance,
    from_step: usize,
    steps: usize,
) -> Vec<u64> {
    let mut trace = Vec::with_capacity(3 * steps);
    let desired = |t: f64| [8.0, 16.0, 22.0, 10.0, 0.0][((t / 30.0) as usize) % 5];
    for k in from_step..from_step + steps {
        let t = k as f64 * STEP_S;
        let speed = vehicle.get_real_by_name("speed").expect("speed");
        let gear = vehicle.get_integer_by_name("gear").expect("gear");
        let engine = vehicle.get_real_by_name("engine_speed").expect("rpm");
        driver.set_real_by_name("speed", speed).expect("speed in");
        driver.set_integer_by_name("gear", gear).expect("gear in");
        driver
            .set_real_by_name("engine_speed", engine)
            .expect("rpm in");
        driver
            .set_real_by_name("desired_speed", desired(t))
            .expect("desired");
        for ahead in 1..=10 {
            driver
                .set_real_by_name(
                    &format!("desired_speed_ahead_{ahead}"),
                    desired(t + 0.5 * f64::from(ahead)),
                )
                .expect("preview");
        }
        driver.do_step(t, STEP_S, true).expect("driver step");
        let gas = driver.get_real_by_name("accelerator_pedal").expect("gas");
        let brake = driver.get_real_by_name("brake_pedal").expect("brake");
        vehicle
            .set_real_by_name("accelerator_pedal", gas)
            .expect("gas in");
        vehicle
            .set_real_by_name("brake_pedal", brake)
            .expect("brake in");
        vehicle.do_step(t, STEP_S, true).expect("vehicle step");
        trace.extend([gas.to_bits(), brake.to_bits(), speed.to_bits()]);
    }
    trace
}

/// `fmi2GetFMUstate`, then `fmi2SerializeFMUstate` of it.
fn saved_bytes(instance: &Instance) -> Vec<u8> {
    let binding = instance.raw_binding();
    let c = instance.raw_component();
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    let mut size = 0usize;
    // SAFETY: a live instance, one output slot each, then a buffer of the size the FMU gave.
    unsafe {
        let get = binding.fmi2GetFMUstate.as_ref().expect("symbol");
        assert_eq!(get(c, &mut state), sys::fmi2Status_fmi2OK, "get state");
        let size_of = binding.fmi2SerializedFMUstateSize.as_ref().expect("symbol");
        assert_eq!(size_of(c, state, &mut size), sys::fmi2Status_fmi2OK);
        let mut bytes = vec![0u8; size];
        let serialize = binding.fmi2SerializeFMUstate.as_ref().expect("symbol");
        assert_eq!(
            serialize(c, state, bytes.as_mut_ptr().cast(), size),
            sys::fmi2Status_fmi2OK
        );
        let mut state = state;
        let free = binding.fmi2FreeFMUstate.as_ref().expect("symbol");
        assert_eq!(free(c, &mut state), sys::fmi2Status_fmi2OK);
        bytes
    }
}

/// `fmi2DeSerializeFMUstate`, then `fmi2SetFMUstate`.
fn restore_state(instance: &Instance, bytes: &[u8]) {
    let binding = instance.raw_binding();
    let c = instance.raw_component();
    let mut state: sys::fmi2FMUstate = ptr::null_mut();
    // SAFETY: a live instance, a buffer of `len` bytes and one output slot; the token is the FMU's own.
    unsafe {
        let deserialize = binding.fmi2DeSerializeFMUstate.as_ref().expect("symbol");
        let status = deserialize(c, bytes.as_ptr().cast(), bytes.len(), &mut state);
        assert_eq!(
            status,
            sys::fmi2Status_fmi2OK,
            "deserialize: {:?}",
            instance.take_log_records()
        );
        let set = binding.fmi2SetFMUstate.as_ref().expect("symbol");
        assert_eq!(set(c, state), sys::fmi2Status_fmi2OK, "set state");
        let free = binding.fmi2FreeFMUstate.as_ref().expect("symbol");
        assert_eq!(free(c, &mut state), sys::fmi2Status_fmi2OK);
    }
}

/// Lower-case hex of `bytes`.
pub fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The bytes of lower-case or upper-case hex text.
///
/// # Panics
/// On an odd length or a non-hex digit.
pub fn from_hex(text: &str) -> Vec<u8> {
    assert!(text.len().is_multiple_of(2), "odd hex length");
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&text[i..i + 2], 16).expect("hex digit"))
        .collect()
}

/// The probe's output as the example prints it: `driver_state HEX`, `vehicle_state HEX`, `trace HEX,...`.
pub fn render(probe: &Probe) -> String {
    let trace: Vec<String> = probe.trace.iter().map(|v| format!("{v:016x}")).collect();
    format!(
        "driver_state {}\nvehicle_state {}\ntrace {}\n",
        to_hex(&probe.driver_state),
        to_hex(&probe.vehicle_state),
        trace.join(",")
    )
}

/// Reads what [`render`] wrote (other lines, such as a runner's, are skipped).
///
/// # Panics
/// When a line is missing or malformed.
pub fn parse(text: &str) -> Probe {
    let field = |key: &str| {
        text.lines()
            .find_map(|line| line.trim_end().strip_prefix(key))
            .unwrap_or_else(|| panic!("no `{key}` line in the probe's output:\n{text}"))
            .to_string()
    };
    Probe {
        driver_state: from_hex(&field("driver_state ")),
        vehicle_state: from_hex(&field("vehicle_state ")),
        trace: field("trace ")
            .split(',')
            .map(|v| u64::from_str_radix(v, 16).expect("hex value"))
            .collect(),
    }
}
