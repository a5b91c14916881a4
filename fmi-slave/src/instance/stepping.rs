//! The bodies of `fmi2DoStep`, `fmi2CancelStep`, the status queries and the functions this layer does not
//! provide.

use super::*;

/// `fmi2DoStep`: refuses a communication point that is not where the last step ended, a step <= 0 and a
/// step past the stop time; otherwise runs the model's fixed steps that fall into the interval.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn do_step<M: SlaveModel>(
    c: sys::fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior: sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::DoStep, |instance| {
            let t = current_communication_point;
            let h = communication_step_size;
            if !t.is_finite() || !h.is_finite() {
                return Err(Refused(format!(
                    "currentCommunicationPoint {t} and communicationStepSize {h} must be finite"
                )));
            }
            if h <= 0.0 {
                return Err(Refused(format!("communicationStepSize {h} must be > 0")));
            }
            if !is_close(t, instance.time_s) {
                return Err(Refused(format!(
                    "currentCommunicationPoint {t} is not where the last step ended ({})",
                    instance.time_s
                )));
            }
            let end = instance.time_s + h;
            if let Some(stop) = instance.stop_time_s {
                if end > stop && !is_close(end, stop) {
                    return Err(Refused(format!(
                        "a step to {end} would pass the stop time {stop}"
                    )));
                }
            }
            instance.advance_to(end)?;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// A function this FMU does not provide: checks the state like any other call, then answers
/// `fmi2Error` with a message saying so (fmpy needs every symbol to exist).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn unsupported<M: SlaveModel>(
    c: sys::fmi2Component,
    function: Function,
    why: &'static str,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, function, |_| {
        Err(Refused(format!("not supported by this FMU ({why})")))
    })
}

/// `fmi2CancelStep`: steps always complete synchronously, so there is never one to cancel.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn cancel_step<M: SlaveModel>(c: sys::fmi2Component) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    unsafe {
        unsupported::<M>(
            c,
            Function::CancelStep,
            "fmi2DoStep never runs asynchronously",
        )
    }
}

/// `fmi2GetStatus` (`fmi2DoStepStatus`): only meaningful for asynchronous steps, which never happen.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `value` must be writable.
pub unsafe fn get_status<M: SlaveModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Status,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetStatus, |_| {
            // SAFETY: forwarded caller contract.
            let out = unsafe { slice_out(value, 1, "value")? };
            if kind == sys::fmi2StatusKind_fmi2DoStepStatus {
                out[0] = sys::fmi2Status_fmi2OK;
                return Ok(sys::fmi2Status_fmi2OK);
            }
            Ok(sys::fmi2Status_fmi2Discard)
        })
    }
}

/// `fmi2GetRealStatus` (`fmi2LastSuccessfulTime`).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `value` must be writable.
pub unsafe fn get_real_status<M: SlaveModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetRealStatus, |instance| {
            // SAFETY: forwarded caller contract.
            let out = unsafe { slice_out(value, 1, "value")? };
            if kind == sys::fmi2StatusKind_fmi2LastSuccessfulTime {
                out[0] = instance.time_s;
                return Ok(sys::fmi2Status_fmi2OK);
            }
            Ok(sys::fmi2Status_fmi2Discard)
        })
    }
}

/// `fmi2GetIntegerStatus`: no integer status kind exists in FMI 2.0.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn get_integer_status<M: SlaveModel>(
    c: sys::fmi2Component,
    _kind: sys::fmi2StatusKind,
    _value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::GetIntegerStatus, |_| {
        Ok(sys::fmi2Status_fmi2Discard)
    })
}

/// `fmi2GetBooleanStatus` (`fmi2Terminated`: the model ended the simulation itself).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `value` must be writable.
pub unsafe fn get_boolean_status<M: SlaveModel>(
    c: sys::fmi2Component,
    kind: sys::fmi2StatusKind,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetBooleanStatus, |instance| {
            // SAFETY: forwarded caller contract.
            let out = unsafe { slice_out(value, 1, "value")? };
            if kind == sys::fmi2StatusKind_fmi2Terminated {
                out[0] = sys::fmi2Boolean::from(instance.terminated_by_model);
                return Ok(sys::fmi2Status_fmi2OK);
            }
            Ok(sys::fmi2Status_fmi2Discard)
        })
    }
}

/// `fmi2GetStringStatus` (`fmi2PendingStatus`): never pending.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn get_string_status<M: SlaveModel>(
    c: sys::fmi2Component,
    _kind: sys::fmi2StatusKind,
    _value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::GetStringStatus, |_| {
        Ok(sys::fmi2Status_fmi2Discard)
    })
}
