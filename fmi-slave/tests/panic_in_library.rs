//! A panic inside an FMU's shared library becomes `fmi2Fatal` with a logged message, and the host lives on:
//! the fixture library `examples/panicking_fmu.rs` (built by `cargo test` with the examples) loaded through its
//! C API. `tools/cross.sh` runs this test on the Windows build under Wine too, where the unwinding is Windows'
//! own (SEH) and the library a DLL.

#![allow(clippy::unwrap_used)] // test code: a failed unwrap is a failed test

use std::ffi::{c_char, CString};
use std::path::PathBuf;
use std::ptr;
use std::sync::Mutex;

use fmi_slave::sys;

mod support {
    include!("support/panicking_model.rs");
}
use support::{Panicking, PANIC_AT_STEP};

static MESSAGES: Mutex<Vec<(log::Level, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata<'_>) -> bool {
        true
    }
    fn log(&self, record: &log::Record<'_>) {
        MESSAGES
            .lock()
            .unwrap()
            .push((record.level(), record.args().to_string()));
    }
    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;

/// The fixture library next to this test's executable: `<profile>/examples/`.
fn fixture_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let profile_dir = exe.parent().and_then(|deps| deps.parent()).unwrap();
    let library = profile_dir.join("examples").join(format!(
        "{}panicking_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    ));
    assert!(
        library.is_file(),
        "{} is missing: `cargo test -p fmi-slave` builds it with the examples (not with --test alone)",
        library.display()
    );
    library
}

type Instantiate = unsafe extern "C" fn(
    sys::fmi2String,
    sys::fmi2Type,
    sys::fmi2String,
    sys::fmi2String,
    *const sys::fmi2CallbackFunctions,
    sys::fmi2Boolean,
    sys::fmi2Boolean,
) -> sys::fmi2Component;
type OnInstance = unsafe extern "C" fn(sys::fmi2Component) -> sys::fmi2Status;
type SetupExperiment = unsafe extern "C" fn(
    sys::fmi2Component,
    sys::fmi2Boolean,
    sys::fmi2Real,
    sys::fmi2Real,
    sys::fmi2Boolean,
    sys::fmi2Real,
) -> sys::fmi2Status;
type SetInteger = unsafe extern "C" fn(
    sys::fmi2Component,
    *const sys::fmi2ValueReference,
    usize,
    *const sys::fmi2Integer,
) -> sys::fmi2Status;
type DoStep = unsafe extern "C" fn(
    sys::fmi2Component,
    sys::fmi2Real,
    sys::fmi2Real,
    sys::fmi2Boolean,
) -> sys::fmi2Status;
type FreeInstance = unsafe extern "C" fn(sys::fmi2Component);

#[test]
fn a_panic_inside_the_library_is_fmi2_fatal_with_its_message_and_the_host_goes_on() {
    log::set_logger(&CAPTURE).unwrap();
    log::set_max_level(log::LevelFilter::Trace);
    let callbacks = sys::fmi2CallbackFunctions {
        logger: Some(fmi_sys::fmi2::logger::callback_logger_handler),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    };
    let name = CString::new("panicking").unwrap();
    let guid = CString::new(fmi_slave::guid::<Panicking>()).unwrap();

    // SAFETY: the fixture exports these functions with these FMI 2.0 signatures; every pointer passed below
    // outlives the calls, and the instance is used only until it is freed.
    unsafe {
        let library = libloading::Library::new(fixture_library()).unwrap();
        let instantiate = *library.get::<Instantiate>(b"fmi2Instantiate").unwrap();
        let setup = *library
            .get::<SetupExperiment>(b"fmi2SetupExperiment")
            .unwrap();
        let enter = *library
            .get::<OnInstance>(b"fmi2EnterInitializationMode")
            .unwrap();
        let exit = *library
            .get::<OnInstance>(b"fmi2ExitInitializationMode")
            .unwrap();
        let set_integer = *library.get::<SetInteger>(b"fmi2SetInteger").unwrap();
        let do_step = *library.get::<DoStep>(b"fmi2DoStep").unwrap();
        let free = *library.get::<FreeInstance>(b"fmi2FreeInstance").unwrap();

        let c = instantiate(
            name.as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null::<c_char>(),
            &callbacks,
            0,
            0,
        );
        assert!(!c.is_null(), "fmi2Instantiate");
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), sys::fmi2Status_fmi2OK);
        assert_eq!(enter(c), sys::fmi2Status_fmi2OK);
        assert_eq!(
            set_integer(c, &PANIC_AT_STEP, 1, &2),
            sys::fmi2Status_fmi2OK
        );
        assert_eq!(exit(c), sys::fmi2Status_fmi2OK);
        // Steps 0 and 1 run; step 2 panics inside the library.
        assert_eq!(do_step(c, 0.0, 0.002, 1), sys::fmi2Status_fmi2OK);
        assert_eq!(do_step(c, 0.002, 0.001, 1), sys::fmi2Status_fmi2Fatal);
        free(c);
    }

    let messages = MESSAGES.lock().unwrap();
    assert!(
        messages
            .iter()
            .any(|(level, message)| *level == log::Level::Error
                && message
                    .contains("fmi2DoStep: internal error (panic: deliberate panic at step 2)")),
        "no fatal message naming the panic in {messages:?}"
    );
}
