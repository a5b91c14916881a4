//! A restored FMU state is validated, not only its checksum (issue 16 item 4): a driver state with a valid
//! checksum but a NaN perceived speed or a reaction-delay buffer of the wrong length is refused by
//! fmi2DeSerializeFMUstate with fmi2Error and a message naming what is wrong, and the instance goes on as it
//! was. The states are made from a real one by editing its model part (`fmi_slave::fmu_state::edit_model_part`
//! rewrites the length and the checksum).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::ffi::CString;
use std::ptr;

use fmi_slave::instance as api;
use fmi_slave::{sys, SlaveModel};
use fmu_driver::DriverFmu;

use fmi_slave::testing::texts_of as messages_of;

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
/// `desired_speed`, `desired_speed_ahead_1..10`, `speed`, `gear`, `engine_speed`.
const INPUTS: [u32; 12] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 20];
const GEAR: u32 = 21;
const ENGINE_SPEED: u32 = 22;
const ACCELERATOR: u32 = 30;
const SPEED_MPS: f64 = 12.375;
const GEAR_NUMBER: i32 = 4;
const ENGINE_SPEED_RPM: f64 = 1234.5;

/// The Real inputs' values: distinctive, so that they can be found in the state's bytes.
fn input_values() -> [f64; 12] {
    let mut values = [0.0; 12];
    for (k, value) in values.iter_mut().take(11).enumerate() {
        *value = 15.0625 + 0.0625 * k as f64;
    }
    values[11] = SPEED_MPS;
    values
}

/// A perception (and the inputs) as postcard writes it: desired speed, ten preview points, speed (f64 each,
/// little-endian), gear (a zigzag varint), engine speed.
fn perception_bytes() -> Vec<u8> {
    let mut bytes: Vec<u8> = input_values()
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    bytes.push(u8::try_from(GEAR_NUMBER * 2).unwrap());
    bytes.extend_from_slice(&ENGINE_SPEED_RPM.to_le_bytes());
    bytes
}

/// A running PID driver, sampled for 2 s with constant, distinctive inputs.
struct Running {
    c: sys::fmi2Component,
    name: String,
    _functions: Box<sys::fmi2CallbackFunctions>,
    time_s: f64,
}

impl Running {
    fn new(name: &str) -> Self {
        let functions = Box::new(fmi_slave::testing::capturing_callbacks());
        let cname = CString::new(name).unwrap();
        let guid = CString::new(fmi_slave::guid::<DriverFmu>()).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance; every later call gets live pointers.
        let c = unsafe {
            let c = api::instantiate::<DriverFmu>(
                cname.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &*functions,
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(
                api::setup_experiment::<DriverFmu>(c, 0, 0.0, 0.0, 0, 0.0),
                OK
            );
            assert_eq!(api::enter_initialization_mode::<DriverFmu>(c), OK);
            assert_eq!(api::exit_initialization_mode::<DriverFmu>(c), OK);
            let values = input_values();
            assert_eq!(
                api::set_real::<DriverFmu>(c, INPUTS.as_ptr(), INPUTS.len(), values.as_ptr()),
                OK
            );
            assert_eq!(api::set_integer::<DriverFmu>(c, &GEAR, 1, &GEAR_NUMBER), OK);
            assert_eq!(
                api::set_real::<DriverFmu>(c, &ENGINE_SPEED, 1, &ENGINE_SPEED_RPM),
                OK
            );
            c
        };
        let mut running = Running {
            c,
            name: name.to_string(),
            _functions: functions,
            time_s: 0.0,
        };
        running.steps(200);
        running
    }

    fn steps(&mut self, count: usize) {
        for _ in 0..count {
            // SAFETY: live instance.
            let status = unsafe { api::do_step::<DriverFmu>(self.c, self.time_s, 0.01, 1) };
            assert_eq!(status, OK);
            self.time_s += 0.01;
        }
    }

    fn accelerator(&self) -> f64 {
        let mut value = f64::NAN;
        // SAFETY: live instance, one value reference, one output slot.
        let status = unsafe { api::get_real::<DriverFmu>(self.c, &ACCELERATOR, 1, &mut value) };
        assert_eq!(status, OK);
        value
    }

    fn serialized(&self) -> Vec<u8> {
        let mut state: sys::fmi2FMUstate = ptr::null_mut();
        let mut size = 0;
        // SAFETY: live instance, one slot each, then a buffer of the size it gave.
        unsafe {
            assert_eq!(api::get_fmu_state::<DriverFmu>(self.c, &mut state), OK);
            assert_eq!(
                api::serialized_fmu_state_size::<DriverFmu>(self.c, state, &mut size),
                OK
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                api::serialize_fmu_state::<DriverFmu>(
                    self.c,
                    state,
                    bytes.as_mut_ptr().cast(),
                    size
                ),
                OK
            );
            assert_eq!(api::free_fmu_state::<DriverFmu>(self.c, &mut state), OK);
            bytes
        }
    }

    fn deserialize(&self, bytes: &[u8]) -> sys::fmi2Status {
        let mut state: sys::fmi2FMUstate = ptr::null_mut();
        // SAFETY: live instance, a buffer of `len` bytes, one output slot.
        unsafe {
            api::deserialize_fmu_state::<DriverFmu>(
                self.c,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state,
            )
        }
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        // SAFETY: live instance, freed once.
        unsafe { api::free_instance::<DriverFmu>(self.c) }
    }
}

/// `bytes` with its model part edited by `edit`, checksum recomputed.
fn edited(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    fmi_slave::fmu_state::edit_model_part(
        bytes,
        &fmi_slave::guid::<DriverFmu>(),
        DriverFmu::variables().len(),
        edit,
    )
    .unwrap()
}

/// Where `needle` starts in `haystack`, every time.
fn positions_of(haystack: &[u8], needle: &[u8]) -> Vec<usize> {
    haystack
        .windows(needle.len())
        .enumerate()
        .filter(|(_, w)| *w == needle)
        .map(|(at, _)| at)
        .collect()
}

/// Refused with a message containing `what`; the instance is as it was and samples on.
fn refused_and_unchanged(running: &mut Running, bytes: &[u8], what: &str) {
    let before = running.accelerator();
    assert_eq!(running.deserialize(bytes), ERROR);
    let messages = messages_of(&running.name);
    assert!(
        messages
            .iter()
            .any(|m| m.contains("fmi2DeSerializeFMUstate") && m.contains(what)),
        "{messages:?}"
    );
    assert_eq!(
        running.accelerator().to_bits(),
        before.to_bits(),
        "nothing changed"
    );
    running.steps(10);
}

#[test]
fn a_state_with_a_valid_checksum_but_a_nan_perceived_speed_is_refused() {
    let mut running = Running::new("nan_perceived_speed");
    let bytes = edited(&running.serialized(), |model| {
        // The inputs come first, then the reaction delay's perceptions (all alike: the inputs never changed).
        let perceptions = positions_of(model, &perception_bytes());
        assert!(
            perceptions.len() >= 3,
            "inputs, delay, newest: {perceptions:?}"
        );
        let speed_at = perceptions[1] + 11 * 8;
        assert_eq!(model[speed_at..speed_at + 8], SPEED_MPS.to_le_bytes());
        model[speed_at..speed_at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    });
    refused_and_unchanged(&mut running, &bytes, "perception");
}

#[test]
fn a_state_with_a_valid_checksum_but_a_delay_buffer_of_the_wrong_length_is_refused() {
    let mut running = Running::new("short_delay_buffer");
    let bytes = edited(&running.serialized(), |model| {
        let element = perception_bytes();
        let perceptions = positions_of(model, &element);
        // The delay buffer: its length (a varint byte), then its perceptions, one after the other.
        let first = perceptions[1];
        let length = usize::from(model[first - 1]);
        assert!(length >= 2 && perceptions[1 + length - 1] == first + (length - 1) * element.len());
        model[first - 1] = u8::try_from(length - 1).unwrap();
        model.drain(first..first + element.len());
    });
    refused_and_unchanged(&mut running, &bytes, "reaction delay holds 8 samples");
}

#[test]
fn the_unedited_state_still_restores() {
    let running = Running::new("unedited");
    let bytes = edited(&running.serialized(), |_| {});
    assert_eq!(
        running.deserialize(&bytes),
        OK,
        "{:?}",
        messages_of("unedited")
    );
}
