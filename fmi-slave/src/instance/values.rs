//! The bodies of `fmi2Get*` and `fmi2Set*`: dispatch through the variable table, permission, type and range
//! checks (a set with one bad value applies none).

use super::*;

/// `fmi2GetReal`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_real<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetReal, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, out) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_out(value, nvr, "value")?) };
            for (&r, out) in refs.iter().zip(out.iter_mut()) {
                let (_, variable) = instance.variable(r, BaseType::Real)?;
                if let Accessor::Real { get, .. } = variable.access {
                    *out = get(&instance.model);
                }
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2GetInteger` (also enumerations).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_integer<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Integer,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetInteger, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, out) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_out(value, nvr, "value")?) };
            for (&r, out) in refs.iter().zip(out.iter_mut()) {
                let (_, variable) = instance.variable(r, BaseType::Integer)?;
                match variable.access {
                    Accessor::Integer { get, .. } | Accessor::Enumeration { get, .. } => {
                        *out = get(&instance.model);
                    }
                    _ => {}
                }
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2GetBoolean`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_boolean<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetBoolean, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, out) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_out(value, nvr, "value")?) };
            for (&r, out) in refs.iter().zip(out.iter_mut()) {
                let (_, variable) = instance.variable(r, BaseType::Boolean)?;
                if let Accessor::Boolean { get, .. } = variable.access {
                    *out = sys::fmi2Boolean::from(get(&instance.model));
                }
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2GetString`: the returned pointers stay valid until the next `fmi2GetString` on this instance.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn get_string<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *mut sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::GetString, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, out) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_out(value, nvr, "value")?) };
            let mut strings = Vec::with_capacity(refs.len());
            for &r in refs {
                let (_, variable) = instance.variable(r, BaseType::String)?;
                if let Accessor::String { get, .. } = variable.access {
                    strings.push(crate::logger::to_c_string(get(&instance.model)));
                }
            }
            for (out, string) in out.iter_mut().zip(&strings) {
                *out = string.as_ptr();
            }
            instance.returned_strings = strings;
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// Checks one Real value and gives the value to store, and whether it was clamped.
fn checked_real<M: SlaveModel>(
    instance: &Instance<M>,
    variable: &Variable<M>,
    value: f64,
) -> Result<(f64, bool), CallError> {
    instance.check_settable(variable)?;
    let Accessor::Real {
        min, max, range, ..
    } = variable.access
    else {
        return Err(Refused(format!("`{}` is not a Real", variable.name)));
    };
    if !value.is_finite() {
        return Err(Refused(format!(
            "`{}` = {value} is not a finite number; the value was not applied",
            variable.name
        )));
    }
    let low = min.unwrap_or(f64::NEG_INFINITY);
    let high = max.unwrap_or(f64::INFINITY);
    if value >= low && value <= high {
        return Ok((value, false));
    }
    match range {
        RangePolicy::Refuse => Err(Refused(format!(
            "`{}` = {value} is outside its range [{low}, {high}]; the value was not applied",
            variable.name
        ))),
        RangePolicy::ClampAndWarnOnce => Ok((value.clamp(low, high), true)),
    }
}

/// `fmi2SetReal`: all values are checked before any is applied, so a refused call changes nothing.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn set_real<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const f64,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetReal, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, values) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_in(value, nvr, "value")?) };
            for (&r, &v) in refs.iter().zip(values) {
                let (_, variable) = instance.variable(r, BaseType::Real)?;
                checked_real(instance, variable, v)?;
            }
            let mut status = sys::fmi2Status_fmi2OK;
            for (&r, &v) in refs.iter().zip(values) {
                let (index, variable) = instance.variable(r, BaseType::Real)?;
                let (stored, clamped) = checked_real(instance, variable, v)?;
                if clamped {
                    status = sys::fmi2Status_fmi2Warning;
                    if !instance.clamp_warned[index] {
                        instance.clamp_warned[index] = true;
                        instance.logger.warning_with(|| {
                            format!(
                                "fmi2SetReal: `{}` = {v} is outside its range and was clamped to {stored} (warned once per instance)",
                                variable.name
                            )
                        });
                    }
                }
                if let Accessor::Real { set: Some(set), .. } = variable.access {
                    set(&mut instance.model, stored);
                }
            }
            Ok(status)
        })
    }
}

/// Checks one Integer or Enumeration value and gives the value to store, and whether it was clamped.
fn checked_integer<M: SlaveModel>(
    instance: &Instance<M>,
    variable: &Variable<M>,
    value: i32,
) -> Result<(i32, bool), CallError> {
    instance.check_settable(variable)?;
    match variable.access {
        Accessor::Integer {
            min, max, range, ..
        } => {
            let low = min.unwrap_or(i32::MIN);
            let high = max.unwrap_or(i32::MAX);
            if (low..=high).contains(&value) {
                return Ok((value, false));
            }
            match range {
                RangePolicy::Refuse => Err(Refused(format!(
                    "`{}` = {value} is outside its range [{low}, {high}]; the value was not applied",
                    variable.name
                ))),
                RangePolicy::ClampAndWarnOnce => Ok((value.clamp(low, high), true)),
            }
        }
        Accessor::Enumeration { declared_type, .. } => {
            if declared_type.item(value).is_none() {
                let items: Vec<String> = declared_type
                    .items
                    .iter()
                    .map(|i| format!("{} = {}", i.value, i.name))
                    .collect();
                return Err(Refused(format!(
                    "`{}` = {value} is no {} ({}); the value was not applied",
                    variable.name,
                    declared_type.name,
                    items.join(", ")
                )));
            }
            Ok((value, false))
        }
        _ => Err(Refused(format!("`{}` is not an Integer", variable.name))),
    }
}

/// `fmi2SetInteger` (also enumerations): all values are checked before any is applied.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn set_integer<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Integer,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetInteger, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, values) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_in(value, nvr, "value")?) };
            for (&r, &v) in refs.iter().zip(values) {
                let (_, variable) = instance.variable(r, BaseType::Integer)?;
                checked_integer(instance, variable, v)?;
            }
            let mut status = sys::fmi2Status_fmi2OK;
            for (&r, &v) in refs.iter().zip(values) {
                let (index, variable) = instance.variable(r, BaseType::Integer)?;
                let (stored, clamped) = checked_integer(instance, variable, v)?;
                if clamped {
                    status = sys::fmi2Status_fmi2Warning;
                    if !instance.clamp_warned[index] {
                        instance.clamp_warned[index] = true;
                        instance.logger.warning_with(|| {
                            format!(
                                "fmi2SetInteger: `{}` = {v} is outside its range and was clamped to {stored} (warned once per instance)",
                                variable.name
                            )
                        });
                    }
                }
                match variable.access {
                    Accessor::Integer { set: Some(set), .. }
                    | Accessor::Enumeration { set: Some(set), .. } => {
                        set(&mut instance.model, stored)
                    }
                    _ => {}
                }
            }
            Ok(status)
        })
    }
}

/// `fmi2SetBoolean`: all values are checked before any is applied.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements.
pub unsafe fn set_boolean<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2Boolean,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetBoolean, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, values) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_in(value, nvr, "value")?) };
            for &r in refs {
                let (_, variable) = instance.variable(r, BaseType::Boolean)?;
                instance.check_settable(variable)?;
            }
            for (&r, &v) in refs.iter().zip(values) {
                let (_, variable) = instance.variable(r, BaseType::Boolean)?;
                if let Accessor::Boolean { set: Some(set), .. } = variable.access {
                    set(&mut instance.model, v != 0);
                }
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}

/// `fmi2SetString`: all values are checked before any is applied.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `vr` and `value` must hold `nvr` elements, each a string.
pub unsafe fn set_string<M: SlaveModel>(
    c: sys::fmi2Component,
    vr: *const sys::fmi2ValueReference,
    nvr: usize,
    value: *const sys::fmi2String,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    {
        run(instance, Function::SetString, |instance| {
            // SAFETY: forwarded caller contract.
            let (refs, values) =
                unsafe { (slice_in(vr, nvr, "vr")?, slice_in(value, nvr, "value")?) };
            let mut texts = Vec::with_capacity(refs.len());
            for (&r, &v) in refs.iter().zip(values) {
                let (_, variable) = instance.variable(r, BaseType::String)?;
                instance.check_settable(variable)?;
                // SAFETY: each entry is null or a string per the caller's contract.
                let text = unsafe { str_in(v, "a value") }
                    .map_err(|e| Refused(format!("`{}`: {e}", variable.name)))?;
                texts.push(text);
            }
            for (&r, text) in refs.iter().zip(texts) {
                let (_, variable) = instance.variable(r, BaseType::String)?;
                if let Accessor::String { set: Some(set), .. } = variable.access {
                    set(&mut instance.model, text);
                }
            }
            Ok(sys::fmi2Status_fmi2OK)
        })
    }
}
