//! The FMI 2.0 C types and constants this layer exports functions with, written out from `fmi2TypesPlatform.h`
//! and `fmi2FunctionTypes.h` with the names bindgen gives them (`fmi2Status_fmi2OK`), so that code reads as with
//! `fmi_sys::fmi2`.
//!
//! Not `fmi-sys` itself: that crate also defines a `#[no_mangle]` `callback_log`, which every cdylib linking it
//! exports next to the `fmi2*` functions (an FMU must export nothing else), and it needs libclang (bindgen) for
//! every target an FMU is built for. `tests/fmi_sys_layout.rs` checks these definitions against fmi-sys's.

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use std::ffi::{c_char, c_int, c_uint, c_void};

/// The value of `fmi2TypesPlatform`: the standard's default type sizes.
pub const fmi2TypesPlatform: &[u8; 8] = b"default\0";
/// `fmi2Boolean` true.
pub const fmi2True: fmi2Boolean = 1;
/// `fmi2Boolean` false.
pub const fmi2False: fmi2Boolean = 0;
/// The value of `fmi2Version`.
pub const fmi2Version: &[u8; 4] = b"2.0\0";

/// An instance, as the FMU hands it out (opaque to the master).
pub type fmi2Component = *mut c_void;
/// The master's pointer, passed back to its callbacks.
pub type fmi2ComponentEnvironment = *mut c_void;
/// A saved FMU state (opaque to the master).
pub type fmi2FMUstate = *mut c_void;
/// A value reference.
pub type fmi2ValueReference = c_uint;
/// A Real value.
pub type fmi2Real = f64;
/// An Integer (and enumeration) value.
pub type fmi2Integer = c_int;
/// A Boolean value: [`fmi2True`] or [`fmi2False`].
pub type fmi2Boolean = c_int;
/// A character of a String value.
pub type fmi2Char = c_char;
/// A String value (NUL-terminated).
pub type fmi2String = *const fmi2Char;
/// A byte of a serialized FMU state.
pub type fmi2Byte = c_char;

// C enums: bindgen makes these `unsigned int` as GCC and Clang do (Linux, macOS, MinGW) and `int` for MSVC,
// whose enums are all `int`. The same width either way; the same Rust type as fmi-sys's on each target.
#[cfg(not(target_env = "msvc"))]
type CEnum = c_uint;
#[cfg(target_env = "msvc")]
type CEnum = c_int;

/// `fmi2Status`.
pub type fmi2Status = CEnum;
/// `fmi2OK`.
pub const fmi2Status_fmi2OK: fmi2Status = 0;
/// `fmi2Warning`.
pub const fmi2Status_fmi2Warning: fmi2Status = 1;
/// `fmi2Discard`.
pub const fmi2Status_fmi2Discard: fmi2Status = 2;
/// `fmi2Error`.
pub const fmi2Status_fmi2Error: fmi2Status = 3;
/// `fmi2Fatal`.
pub const fmi2Status_fmi2Fatal: fmi2Status = 4;
/// `fmi2Pending`.
pub const fmi2Status_fmi2Pending: fmi2Status = 5;

/// `fmi2Type`: the interface a master instantiates.
pub type fmi2Type = CEnum;
/// `fmi2ModelExchange`.
pub const fmi2Type_fmi2ModelExchange: fmi2Type = 0;
/// `fmi2CoSimulation`.
pub const fmi2Type_fmi2CoSimulation: fmi2Type = 1;

/// `fmi2StatusKind`: what `fmi2Get*Status` asks for.
pub type fmi2StatusKind = CEnum;
/// `fmi2DoStepStatus`.
pub const fmi2StatusKind_fmi2DoStepStatus: fmi2StatusKind = 0;
/// `fmi2PendingStatus`.
pub const fmi2StatusKind_fmi2PendingStatus: fmi2StatusKind = 1;
/// `fmi2LastSuccessfulTime`.
pub const fmi2StatusKind_fmi2LastSuccessfulTime: fmi2StatusKind = 2;
/// `fmi2Terminated`.
pub const fmi2StatusKind_fmi2Terminated: fmi2StatusKind = 3;

/// The master's logger: printf-style `message` with its arguments.
pub type fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        componentEnvironment: fmi2ComponentEnvironment,
        instanceName: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    ),
>;
/// The master's `calloc`.
pub type fmi2CallbackAllocateMemory =
    Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>;
/// The master's `free`.
pub type fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(obj: *mut c_void)>;
/// The master's callback for an asynchronous `fmi2DoStep`.
pub type fmi2StepFinished = Option<
    unsafe extern "C" fn(componentEnvironment: fmi2ComponentEnvironment, status: fmi2Status),
>;

/// The callbacks a master passes to `fmi2Instantiate`.
#[repr(C)]
#[derive(Debug, Copy, Clone)]
pub struct fmi2CallbackFunctions {
    /// Required: where the FMU's messages go.
    pub logger: fmi2CallbackLogger,
    /// Memory allocation (this FMU allocates with Rust's allocator and does not call it).
    pub allocateMemory: fmi2CallbackAllocateMemory,
    /// Memory release.
    pub freeMemory: fmi2CallbackFreeMemory,
    /// For asynchronous steps (not provided by these FMUs).
    pub stepFinished: fmi2StepFinished,
    /// Passed back to `logger` as its first argument.
    pub componentEnvironment: fmi2ComponentEnvironment,
}
