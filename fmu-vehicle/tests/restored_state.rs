//! A restored FMU state is validated, not only its checksum (issue 16 item 4): a state with a valid checksum
//! but a NaN speed or gear 99 is refused by fmi2DeSerializeFMUstate with fmi2Error and a message naming what is
//! wrong, and the instance goes on as it was. The states are made from a real one by editing its model part
//! (`fmi_slave::fmu_state::edit_model_part` rewrites the length and the checksum).

#![allow(clippy::unwrap_used)] // test helpers: a failed unwrap is a failed test

use std::ffi::CString;
use std::ptr;

use fmi_slave::instance as api;
use fmi_slave::{sys, SlaveModel};
use fmu_vehicle::Vehicle;

use fmi_slave::testing::texts_of as messages_of;

const OK: sys::fmi2Status = sys::fmi2Status_fmi2OK;
const ERROR: sys::fmi2Status = sys::fmi2Status_fmi2Error;
const ACCELERATOR: u32 = 1;
const BRAKE: u32 = 2;
const GRADE: u32 = 3;
const SPEED: u32 = 10;

/// A running reference truck, stepped for 20 s with distinctive inputs.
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
        let guid = CString::new(fmi_slave::guid::<Vehicle>()).unwrap();
        // SAFETY: valid strings and callbacks that outlive the instance; every later call gets live pointers.
        let c = unsafe {
            let c = api::instantiate::<Vehicle>(
                cname.as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                ptr::null(),
                &*functions,
                0,
                0,
            );
            assert!(!c.is_null());
            assert_eq!(api::setup_experiment::<Vehicle>(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(api::enter_initialization_mode::<Vehicle>(c), OK);
            assert_eq!(api::exit_initialization_mode::<Vehicle>(c), OK);
            let vr = [ACCELERATOR, BRAKE, GRADE];
            let values = [37.25, 0.0, 0.0125];
            assert_eq!(
                api::set_real::<Vehicle>(c, vr.as_ptr(), 3, values.as_ptr()),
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
        running.steps(2000);
        running
    }

    fn steps(&mut self, count: usize) {
        for _ in 0..count {
            // SAFETY: live instance.
            let status = unsafe { api::do_step::<Vehicle>(self.c, self.time_s, 0.01, 1) };
            assert_eq!(status, OK);
            self.time_s += 0.01;
        }
    }

    fn speed(&self) -> f64 {
        let mut value = f64::NAN;
        // SAFETY: live instance, one value reference, one output slot.
        let status = unsafe { api::get_real::<Vehicle>(self.c, &SPEED, 1, &mut value) };
        assert_eq!(status, OK);
        value
    }

    fn serialized(&self) -> Vec<u8> {
        let mut state: sys::fmi2FMUstate = ptr::null_mut();
        let mut size = 0;
        // SAFETY: live instance, one slot each, then a buffer of the size it gave.
        unsafe {
            assert_eq!(api::get_fmu_state::<Vehicle>(self.c, &mut state), OK);
            assert_eq!(
                api::serialized_fmu_state_size::<Vehicle>(self.c, state, &mut size),
                OK
            );
            let mut bytes = vec![0u8; size];
            assert_eq!(
                api::serialize_fmu_state::<Vehicle>(self.c, state, bytes.as_mut_ptr().cast(), size),
                OK
            );
            assert_eq!(api::free_fmu_state::<Vehicle>(self.c, &mut state), OK);
            bytes
        }
    }

    fn deserialize(&self, bytes: &[u8]) -> sys::fmi2Status {
        let mut state: sys::fmi2FMUstate = ptr::null_mut();
        // SAFETY: live instance, a buffer of `len` bytes, one output slot.
        unsafe {
            api::deserialize_fmu_state::<Vehicle>(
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
        unsafe { api::free_instance::<Vehicle>(self.c) }
    }
}

/// `bytes` with its model part edited by `edit`, checksum recomputed.
fn edited(bytes: &[u8], edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    fmi_slave::fmu_state::edit_model_part(
        bytes,
        &fmi_slave::guid::<Vehicle>(),
        Vehicle::variables().len(),
        edit,
    )
    .unwrap()
}

fn position_of(haystack: &[u8], needle: &[u8]) -> usize {
    haystack
        .windows(needle.len())
        .position(|w| w == needle)
        .expect("the pattern is in the state")
}

/// Refused with a message containing `what`; the instance is as it was and steps on.
fn refused_and_unchanged(running: &mut Running, bytes: &[u8], what: &str) {
    let before = running.speed();
    assert_eq!(running.deserialize(bytes), ERROR);
    let messages = messages_of(&running.name);
    assert!(
        messages
            .iter()
            .any(|m| m.contains("fmi2DeSerializeFMUstate") && m.contains(what)),
        "{messages:?}"
    );
    assert_eq!(
        running.speed().to_bits(),
        before.to_bits(),
        "nothing changed"
    );
    running.steps(10);
}

#[test]
fn a_state_with_a_valid_checksum_but_a_nan_speed_is_refused() {
    let mut running = Running::new("nan_speed");
    let speed = running.speed();
    assert!(speed > 1.0, "the truck moves: {speed}");
    let bytes = edited(&running.serialized(), |model| {
        // The plant's speed, 8 little-endian bytes (postcard writes an f64 as they are).
        let at = position_of(model, &speed.to_le_bytes());
        model[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes());
    });
    refused_and_unchanged(&mut running, &bytes, "speed");
}

#[test]
fn a_state_with_a_valid_checksum_but_gear_99_is_refused() {
    let mut running = Running::new("gear_99");
    let bytes = edited(&running.serialized(), |model| {
        // The inputs (three f64), then the plant's variant (0: the reference truck), then its gear (a u8).
        let inputs: Vec<u8> = [37.25f64, 0.0, 0.0125]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let at = position_of(model, &inputs) + inputs.len();
        assert_eq!(model[at], 0, "the reference truck's variant");
        assert!(
            (1..=12).contains(&model[at + 1]),
            "a gear: {}",
            model[at + 1]
        );
        model[at + 1] = 99;
    });
    refused_and_unchanged(&mut running, &bytes, "gear 99");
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
