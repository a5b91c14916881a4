//! Test support for FMUs built on this layer (feature `testing`): callbacks whose log messages are captured,
//! so that a test can assert what an instance logged. fmi-sys's C logger formats each message and hands it to
//! the `log` crate with the instance name as its target; the capture keeps them per instance.

use std::ptr;
use std::sync::{Mutex, Once, PoisonError};

use crate::sys;

/// Every message logged so far: (instance name, level, text).
static RECORDS: Mutex<Vec<(String, log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        RECORDS
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push((
                record.target().to_string(),
                record.level(),
                record.args().to_string(),
            ));
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;
static INIT: Once = Once::new();

/// Callbacks for `fmi2Instantiate` whose log messages are captured (installed as the process's `log` logger on
/// first use; a process that already has another logger keeps it, and then nothing is captured).
pub fn capturing_callbacks() -> sys::fmi2CallbackFunctions {
    INIT.call_once(|| {
        if log::set_logger(&CAPTURE).is_ok() {
            log::set_max_level(log::LevelFilter::Trace);
        }
    });
    sys::fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    }
}

/// The messages the instance named `instance` logged, with their levels, oldest first.
pub fn messages_of(instance: &str) -> Vec<(log::Level, String)> {
    RECORDS
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .iter()
        .filter(|(target, _, _)| target == instance)
        .map(|(_, level, message)| (*level, message.clone()))
        .collect()
}

/// The texts the instance named `instance` logged, oldest first.
pub fn texts_of(instance: &str) -> Vec<String> {
    messages_of(instance).into_iter().map(|(_, m)| m).collect()
}

/// The error messages the instance named `instance` logged, oldest first.
pub fn errors_of(instance: &str) -> Vec<String> {
    messages_of(instance)
        .into_iter()
        .filter(|(level, _)| *level == log::Level::Error)
        .map(|(_, m)| m)
        .collect()
}
