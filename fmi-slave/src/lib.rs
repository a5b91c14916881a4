//! The one FMI 2.0 co-simulation layer under every FMU of this project, in the shape of the Modelica Reference
//! FMUs: every FMI entry point once, here; each model only a variable table and its equations.
//!
//! An FMU crate implements [`SlaveModel`] (static info, one variable table, a few lifecycle hooks) in plain
//! Rust and calls [`export_fmi2_cosimulation!`] once. This crate holds everything FMI: the 34 exported
//! functions' bodies, the instance state machine as one allowed-call table, pointer and length checks,
//! `catch_unwind` on every body, the logger with the standard categories, integer time keeping, and the
//! rendering of `modelDescription.xml` and the GUID from the table.
//!
//! Only the FMU shims export `fmi2*` symbols (the macro expands there), so any tool or test can link this
//! crate and the model cores without duplicate symbols.

pub mod description;
pub mod fmu_state;
#[cfg(feature = "fuzzing")]
pub mod fuzzing;
pub mod instance;
pub mod logger;
pub mod model;
pub mod resource_starts;
pub mod state;
#[cfg(feature = "testing")]
pub mod testing;
pub mod units;
pub mod variables;

pub mod sys;

pub use description::{guid, model_description};
pub use model::{
    DefaultExperiment, InstanceContext, Log, ModelInfo, SlaveModel, StepError, StepTiming,
};
pub use variables::{
    check_real_parameters, check_table, Accessor, Causality, EnumItem, EnumType, RangePolicy,
    RealParameter, Variability, Variable,
};

/// Exports all 34 FMI 2.0 common and co-simulation functions for `$model`, forwarding each to the generic
/// body in [`instance`]. The FMU-state functions work when the model sets [`SlaveModel::SUPPORTS_FMU_STATE`]
/// (both FMUs of this project do). The functions no model here provides (directional derivatives, input and
/// output derivatives, asynchronous steps) exist because fmpy refuses an FMU without them; they answer
/// `fmi2Error` and log why.
///
/// Each export is `unsafe` with the contract FMI 2.0 puts on the master, which is also its body's: the
/// component null or one this FMU returned, each array null or holding the announced elements, each string
/// null or NUL-terminated. What the bodies check is less than that: null pointers, the component's header (a
/// component of another FMU of this layer, or a freed one in the common case), absurd lengths and FMU-state
/// tokens. What a non-null array or string points at cannot be checked; the master's promise covers it.
#[macro_export]
macro_rules! export_fmi2_cosimulation {
    ($model:ty) => {
        mod fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use ::std::ffi::c_char;
            use $crate::instance as body;
            use $crate::state::Function;
            use $crate::sys::*;

            type Model = $model;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                body::get_types_platform()
            }

            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                body::get_version()
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: fmi2Component,
                loggingOn: fmi2Boolean,
                nCategories: usize,
                categories: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null or this FMU's; null and foreign ones are
                // refused), `categories` null or holding `nCategories` strings (a null array with a count is
                // refused).
                unsafe { body::set_debug_logging::<Model>(c, loggingOn, nCategories, categories) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                instanceName: fmi2String,
                fmuType: fmi2Type,
                fmuGUID: fmi2String,
                fmuResourceLocation: fmi2String,
                functions: *const fmi2CallbackFunctions,
                visible: fmi2Boolean,
                loggingOn: fmi2Boolean,
            ) -> fmi2Component {
                // SAFETY: each string null or NUL-terminated and `functions` null or valid for this call, as
                // FMI 2.0 promises; null ones are refused.
                unsafe {
                    body::instantiate::<Model>(
                        instanceName,
                        fmuType,
                        fmuGUID,
                        fmuResourceLocation,
                        functions,
                        visible,
                        loggingOn,
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::free_instance::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: fmi2Component,
                toleranceDefined: fmi2Boolean,
                tolerance: fmi2Real,
                startTime: fmi2Real,
                stopTimeDefined: fmi2Boolean,
                stopTime: fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe {
                    body::setup_experiment::<Model>(
                        c,
                        toleranceDefined,
                        tolerance,
                        startTime,
                        stopTimeDefined,
                        stopTime,
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::enter_initialization_mode::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::exit_initialization_mode::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::terminate::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::reset::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::get_real::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::get_integer::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::get_boolean::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::get_string::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::set_real::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::set_integer::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements (null arrays with a count, and absurd counts, are
                // refused; a short array cannot be detected).
                unsafe { body::set_boolean::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: fmi2Component,
                vr: *const fmi2ValueReference,
                nvr: usize,
                value: *const fmi2String,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `vr` and
                // `value` null or holding `nvr` elements, each string of `value` null or NUL-terminated (null
                // arrays with a count, and absurd counts, are refused; a short array cannot be detected).
                unsafe { body::set_string::<Model>(c, vr, nvr, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `state` null
                // (refused) or writable.
                unsafe { body::get_fmu_state::<Model>(c, state) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused); the token is
                // looked up among the instance's live states, never dereferenced.
                unsafe { body::set_fmu_state::<Model>(c, state) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: fmi2Component,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `state` null
                // (refused) or writable; the token it holds is looked up, never dereferenced.
                unsafe { body::free_fmu_state::<Model>(c, state) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: fmi2Component,
                state: fmi2FMUstate,
                size: *mut usize,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `size` null
                // (refused) or writable; the token is looked up, never dereferenced.
                unsafe { body::serialized_fmu_state_size::<Model>(c, state, size) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: fmi2Component,
                state: fmi2FMUstate,
                serialized: *mut fmi2Byte,
                size: usize,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `serialized`
                // null (refused) or holding `size` writable bytes; the token is looked up, never
                // dereferenced.
                unsafe { body::serialize_fmu_state::<Model>(c, state, serialized, size) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: fmi2Component,
                serialized: *const fmi2Byte,
                size: usize,
                state: *mut fmi2FMUstate,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `serialized`
                // null (refused) or holding `size` readable bytes, `state` null (refused) or writable.
                unsafe { body::deserialize_fmu_state::<Model>(c, serialized, size, state) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: fmi2Component,
                _unknown: *const fmi2ValueReference,
                _n_unknown: usize,
                _known: *const fmi2ValueReference,
                _n_known: usize,
                _dv_known: *const fmi2Real,
                _dv_unknown: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe {
                    body::unsupported::<Model>(
                        c,
                        Function::GetDirectionalDerivative,
                        "providesDirectionalDerivative is false",
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *const fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe {
                    body::unsupported::<Model>(
                        c,
                        Function::SetRealInputDerivatives,
                        "canInterpolateInputs is false",
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: fmi2Component,
                _vr: *const fmi2ValueReference,
                _nvr: usize,
                _order: *const fmi2Integer,
                _value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe {
                    body::unsupported::<Model>(
                        c,
                        Function::GetRealOutputDerivatives,
                        "maxOutputDerivativeOrder is 0",
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(
                c: fmi2Component,
                currentCommunicationPoint: fmi2Real,
                communicationStepSize: fmi2Real,
                noSetFMUStatePriorToCurrentPoint: fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe {
                    body::do_step::<Model>(
                        c,
                        currentCommunicationPoint,
                        communicationStepSize,
                        noSetFMUStatePriorToCurrentPoint,
                    )
                }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::cancel_step::<Model>(c) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Status,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `value` null
                // (refused) or writable.
                unsafe { body::get_status::<Model>(c, s, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Real,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `value` null
                // (refused) or writable.
                unsafe { body::get_real_status::<Model>(c, s, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Integer,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::get_integer_status::<Model>(c, s, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2Boolean,
            ) -> fmi2Status {
                // SAFETY: the component as FMI 2.0 promises (null and foreign ones are refused), `value` null
                // (refused) or writable.
                unsafe { body::get_boolean_status::<Model>(c, s, value) }
            }

            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: fmi2Component,
                s: fmi2StatusKind,
                value: *mut fmi2String,
            ) -> fmi2Status {
                // SAFETY: the component is null or one this FMU returned (the body refuses null and foreign
                // ones, and freed ones in the common case); no other pointer is read.
                unsafe { body::get_string_status::<Model>(c, s, value) }
            }
        }
    };
}
