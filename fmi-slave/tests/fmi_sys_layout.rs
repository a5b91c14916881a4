//! The hand-written FMI 2.0 types of `fmi_slave::sys` against fmi-sys's bindgen output of the standard's
//! headers: same values, same sizes and field offsets, and (by assignment) the same Rust types.

use std::mem::{align_of, offset_of, size_of};

use fmi_slave::sys as ours;
use fmi_sys::fmi2 as theirs;

#[test]
fn status_type_and_status_kind_constants_equal_the_headers() {
    let statuses: [(ours::fmi2Status, theirs::fmi2Status); 6] = [
        (ours::fmi2Status_fmi2OK, theirs::fmi2Status_fmi2OK),
        (ours::fmi2Status_fmi2Warning, theirs::fmi2Status_fmi2Warning),
        (ours::fmi2Status_fmi2Discard, theirs::fmi2Status_fmi2Discard),
        (ours::fmi2Status_fmi2Error, theirs::fmi2Status_fmi2Error),
        (ours::fmi2Status_fmi2Fatal, theirs::fmi2Status_fmi2Fatal),
        (ours::fmi2Status_fmi2Pending, theirs::fmi2Status_fmi2Pending),
    ];
    for (a, b) in statuses {
        assert_eq!(a, b);
    }
    let types: [(ours::fmi2Type, theirs::fmi2Type); 2] = [
        (
            ours::fmi2Type_fmi2ModelExchange,
            theirs::fmi2Type_fmi2ModelExchange,
        ),
        (
            ours::fmi2Type_fmi2CoSimulation,
            theirs::fmi2Type_fmi2CoSimulation,
        ),
    ];
    for (a, b) in types {
        assert_eq!(a, b);
    }
    let kinds: [(ours::fmi2StatusKind, theirs::fmi2StatusKind); 4] = [
        (
            ours::fmi2StatusKind_fmi2DoStepStatus,
            theirs::fmi2StatusKind_fmi2DoStepStatus,
        ),
        (
            ours::fmi2StatusKind_fmi2PendingStatus,
            theirs::fmi2StatusKind_fmi2PendingStatus,
        ),
        (
            ours::fmi2StatusKind_fmi2LastSuccessfulTime,
            theirs::fmi2StatusKind_fmi2LastSuccessfulTime,
        ),
        (
            ours::fmi2StatusKind_fmi2Terminated,
            theirs::fmi2StatusKind_fmi2Terminated,
        ),
    ];
    for (a, b) in kinds {
        assert_eq!(a, b);
    }
    assert_eq!(ours::fmi2True as u32, theirs::fmi2True);
    assert_eq!(ours::fmi2False as u32, theirs::fmi2False);
    assert_eq!(ours::fmi2TypesPlatform, theirs::fmi2TypesPlatform);
    assert_eq!(ours::fmi2Version, theirs::fmi2Version);
}

#[test]
fn callback_functions_have_the_headers_layout_and_logger_type() {
    assert_eq!(
        size_of::<ours::fmi2CallbackFunctions>(),
        size_of::<theirs::fmi2CallbackFunctions>()
    );
    assert_eq!(
        align_of::<ours::fmi2CallbackFunctions>(),
        align_of::<theirs::fmi2CallbackFunctions>()
    );
    macro_rules! same_offset {
        ($($field:ident),*) => {$(
            assert_eq!(
                offset_of!(ours::fmi2CallbackFunctions, $field),
                offset_of!(theirs::fmi2CallbackFunctions, $field),
                stringify!($field)
            );
        )*};
    }
    same_offset!(
        logger,
        allocateMemory,
        freeMemory,
        stepFinished,
        componentEnvironment
    );
    // The same Rust types: fmi-sys's values assign to ours without a cast.
    let logger: ours::fmi2CallbackLogger = Some(theirs::logger::callback_logger_handler);
    assert!(logger.is_some());
    let _: ours::fmi2Status = theirs::fmi2Status_fmi2OK;
    let _: ours::fmi2Component = std::ptr::null_mut::<std::ffi::c_void>() as theirs::fmi2Component;
    let _: ours::fmi2ValueReference = 0 as theirs::fmi2ValueReference;
    let _: ours::fmi2Integer = 0 as theirs::fmi2Integer;
    let _: ours::fmi2Boolean = 0 as theirs::fmi2Boolean;
    let _: ours::fmi2Byte = 0 as theirs::fmi2Byte;
    let _: ours::fmi2Real = 0.0 as theirs::fmi2Real;
}
