//! The bodies of the FMI 2.0 life-cycle functions: platform and version, instantiate and free, logging,
//! experiment set-up, initialization, terminate and reset.

use super::*;

// ---------------------------------------------------------------------------------------------------------
// The FMI 2.0 functions. Each is `unsafe` because it trusts the master's pointers as the standard says.
// ---------------------------------------------------------------------------------------------------------

/// `fmi2GetTypesPlatform`.
pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`.
pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2Instantiate`: refuses model exchange, a wrong GUID and a missing callback structure, each with a
/// logged message, by returning null.
///
/// # Safety
/// Pointer arguments must be null or valid as the FMI standard describes them.
pub unsafe fn instantiate<M: SlaveModel>(
    instance_name: sys::fmi2String,
    fmu_type: sys::fmi2Type,
    guid: sys::fmi2String,
    resource_location: sys::fmi2String,
    functions: *const sys::fmi2CallbackFunctions,
    _visible: sys::fmi2Boolean,
    logging_on: sys::fmi2Boolean,
) -> sys::fmi2Component {
    if functions.is_null() {
        // No logger to tell the master why: the null return has to say it.
        return std::ptr::null_mut();
    }
    let outcome = catch_unwind(|| {
        // SAFETY: non-null, and the master keeps the structure valid during this call; we copy what we need.
        let functions = unsafe { &*functions };
        // SAFETY: null or NUL-terminated per the standard.
        let name = unsafe { str_in(instance_name, "instanceName") };
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            name.as_ref().map(|n| *n).unwrap_or("?"),
            logging_on != 0,
        );
        let refuse = |message: String| {
            logger.error(&format!("fmi2Instantiate: {message}"));
            std::ptr::null_mut()
        };
        let name = match name {
            Ok(name) if !name.is_empty() => name.to_string(),
            Ok(_) => return refuse("instanceName is empty".to_string()),
            Err(message) => return refuse(message),
        };
        if fmu_type != sys::fmi2Type_fmi2CoSimulation {
            return refuse(format!(
                "{} supports co-simulation only; model exchange (fmuType {fmu_type}) was requested",
                M::INFO.model_name
            ));
        }
        let resource_dir = if resource_location.is_null() {
            None
        } else {
            // SAFETY: non-null and NUL-terminated per the standard.
            match unsafe { str_in(resource_location, "fmuResourceLocation") } {
                Ok(uri) => path_from_file_uri(uri),
                Err(message) => return refuse(message),
            }
        };
        let binary_guid = crate::description::guid::<M>();
        let starts = match M::START_VALUES_RESOURCE {
            Some(file) => match ResourceStarts::read(
                resource_dir.as_deref(),
                file,
                &binary_guid,
                M::variables(),
            ) {
                Ok(starts) => starts,
                Err(message) => return refuse(message),
            },
            None => None,
        };
        let expected_guid = starts
            .as_ref()
            .map_or(binary_guid.clone(), |s| s.guid.clone());
        // SAFETY: null or NUL-terminated per the standard.
        match unsafe { str_in(guid, "fmuGUID") } {
            Ok(given) if given == expected_guid => {}
            Ok(given) => {
                return refuse(guid_mismatch::<M>(given, &expected_guid, starts.is_some()))
            }
            Err(message) => return refuse(message),
        }
        let context = InstanceContext {
            instance_name: name,
            resource_dir,
        };
        match Instance::<M>::new(logger, context, starts) {
            Ok(instance) => Box::into_raw(instance).cast::<std::ffi::c_void>(),
            Err(message) => {
                // The logger moved into the failed construction; report through a fresh one.
                // SAFETY: as above.
                let logger =
                    Logger::new(functions.logger, functions.componentEnvironment, "?", false);
                logger.error(&format!("fmi2Instantiate: {message}"));
                std::ptr::null_mut()
            }
        }
    });
    outcome.unwrap_or(std::ptr::null_mut())
}

/// Why `fmuGUID` is refused: the description belongs to another build, or to another calibrated copy (or
/// the master gave no resources folder, where a copy's start values would be found).
fn guid_mismatch<M: SlaveModel>(given: &str, expected: &str, from_resources: bool) -> String {
    let name = M::INFO.model_name;
    match (from_resources, M::START_VALUES_RESOURCE) {
        (true, Some(file)) => format!(
            "fmuGUID {given} does not match {expected}, the GUID of this binary with its resources/{file}: \
             the modelDescription.xml belongs to another build or another copy of {name}"
        ),
        (false, Some(file)) => format!(
            "fmuGUID {given} does not match this binary's {expected}: the modelDescription.xml belongs to \
             another build of {name} (a copy that ships resources/{file} needs fmuResourceLocation, where the \
             file is found)"
        ),
        _ => format!(
            "fmuGUID {given} does not match this binary's {expected}: the modelDescription.xml belongs to another build of {name}"
        ),
    }
}

/// `fmi2FreeInstance`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn free_instance<M: SlaveModel>(c: sys::fmi2Component) {
    // SAFETY: forwarded caller contract.
    let Some(pointer) = (unsafe { instance_ptr::<M>(c) }) else {
        return;
    };
    // SAFETY: a live instance of `M` (its header says so) created by Box::into_raw in `instantiate`;
    // clearing the header first makes a second free of the same pointer a refused no-op in the common case.
    unsafe {
        (*pointer).header = Header {
            magic: 0,
            model: 0,
            image: 0,
        };
        let instance = Box::from_raw(pointer);
        // A panicking Drop must not cross the boundary either.
        let _ = catch_unwind(AssertUnwindSafe(move || drop(instance)));
    }
}

/// `fmi2SetDebugLogging`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `categories` must point at `n_categories` strings.
pub unsafe fn set_debug_logging<M: SlaveModel>(
    c: sys::fmi2Component,
    logging_on: sys::fmi2Boolean,
    n_categories: usize,
    categories: *const sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetDebugLogging, |instance| {
            let on = logging_on != 0;
            // SAFETY: forwarded caller contract.
            let names = unsafe { slice_in(categories, n_categories, "categories")? };
            if names.is_empty() {
                instance.logger.set_debug_logging(on);
                return Ok(sys::fmi2Status_fmi2OK);
            }
            let mut parsed = Vec::with_capacity(names.len());
            for &name in names {
                // SAFETY: each entry is a string per the caller's contract.
                let name = unsafe { str_in(name, "a category name") }.map_err(Refused)?;
                let category = Category::from_name(name).ok_or_else(|| {
                    Refused(format!(
                        "unknown log category `{name}`; this FMU has logEvents, logStatusWarning, logStatusError, logStatusFatal, logAll"
                    ))
                })?;
                parsed.push(category);
            }
            for category in parsed {
                instance.logger.set_category(category, on);
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2SetupExperiment`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn setup_experiment<M: SlaveModel>(
    c: sys::fmi2Component,
    _tolerance_defined: sys::fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    stop_time_defined: sys::fmi2Boolean,
    stop_time: f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetupExperiment, |instance| {
            if !start_time.is_finite() {
                return Err(Refused(format!(
                    "startTime {start_time} is not a finite number"
                )));
            }
            let stop = if stop_time_defined != 0 {
                if !stop_time.is_finite() || stop_time < start_time {
                    return Err(Refused(format!(
                        "stopTime {stop_time} is not a finite time at or after startTime {start_time}"
                    )));
                }
                Some(stop_time)
            } else {
                None
            };
            instance.start_time_s = start_time;
            instance.time_s = start_time;
            instance.stop_time_s = stop;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2EnterInitializationMode`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn enter_initialization_mode<M: SlaveModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::EnterInitializationMode, |instance| {
            instance.state = State::InitializationMode;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2ExitInitializationMode`: the model validates its parameters here; a bad one is refused naming
/// it, and the instance stays in initialization mode so the master can correct it and retry, or end it with
/// `fmi2Terminate`, `fmi2Reset` or `fmi2FreeInstance` ([`State::InitializationRefused`]).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn exit_initialization_mode<M: SlaveModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::ExitInitializationMode, |instance| {
            let log = Log {
                logger: &instance.logger,
            };
            if let Err(message) = instance.model.exit_initialization(&log) {
                instance.state = State::InitializationRefused;
                return Err(Refused(message));
            }
            let step = instance.model.step_size_s();
            if !(step.is_finite() && step > 0.0) {
                return Err(CallError::Failed(format!(
                    "the model's step size {step} s is not positive"
                )));
            }
            instance.step_size_s = step;
            instance.steps_taken = 0;
            instance.time_s = instance.start_time_s;
            instance.state = State::StepComplete;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2Terminate`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn terminate<M: SlaveModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::Terminate, |instance| {
            instance.state = State::Terminated;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2Reset`: back to the state right after `fmi2Instantiate`, keeping the logger settings.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn reset<M: SlaveModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::Reset, |instance| {
            instance.reset()?;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}
