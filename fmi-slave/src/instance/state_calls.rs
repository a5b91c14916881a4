//! The bodies of the FMU-state functions: get, set and free a state, and its serialized form.

use super::*;

/// `fmi2GetFMUstate`: saves the instance; `*state` gets a token (a live token in `*state` is reused).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `state` must be null or writable.
pub unsafe fn get_fmu_state<M: SlaveModel>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::GetFmuState, |instance| {
        // SAFETY: forwarded caller contract.
        let out = unsafe { slice_out(state, 1, "FMUstate")? };
        let bytes = instance.save()?;
        out[0] = instance.keep_state(bytes, out[0])?;
        Ok(sys::fmi2Status_fmi2OK)
    })
}

/// `fmi2SetFMUstate`: restores a state saved by this instance.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]).
pub unsafe fn set_fmu_state<M: SlaveModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::SetFmuState, |instance| {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canGetAndSetFMUstate is false)".to_string(),
            ));
        }
        let slot = instance.slot_of(state)?;
        let bytes = instance.saved_states[slot].take().unwrap_or_default();
        let restored = instance.restore(&bytes);
        instance.saved_states[slot] = Some(bytes);
        restored?;
        Ok(sys::fmi2Status_fmi2OK)
    })
}

/// `fmi2FreeFMUstate`: frees a state and sets `*state` to null (a null `*state` is ignored).
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `state` must be null or writable.
pub unsafe fn free_fmu_state<M: SlaveModel>(
    c: sys::fmi2Component,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::FreeFmuState, |instance| {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canGetAndSetFMUstate is false)".to_string(),
            ));
        }
        // SAFETY: forwarded caller contract.
        let out = unsafe { slice_out(state, 1, "FMUstate")? };
        if out[0].is_null() {
            return Ok(sys::fmi2Status_fmi2OK);
        }
        let slot = instance.slot_of(out[0])?;
        instance.saved_states[slot] = None;
        out[0] = std::ptr::null_mut();
        Ok(sys::fmi2Status_fmi2OK)
    })
}

/// `fmi2SerializedFMUstateSize`.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `size` must be writable.
pub unsafe fn serialized_fmu_state_size<M: SlaveModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    size: *mut usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::SerializedFmuStateSize, |instance| {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canSerializeFMUstate is false)".to_string(),
            ));
        }
        // SAFETY: forwarded caller contract.
        let out = unsafe { slice_out(size, 1, "size")? };
        let slot = instance.slot_of(state)?;
        out[0] = instance.saved_states[slot].as_ref().map_or(0, Vec::len);
        Ok(sys::fmi2Status_fmi2OK)
    })
}

/// `fmi2SerializeFMUstate`: copies a state's bytes into the master's buffer of `size` bytes.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `serialized` must hold `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: SlaveModel>(
    c: sys::fmi2Component,
    state: sys::fmi2FMUstate,
    serialized: *mut sys::fmi2Byte,
    size: usize,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::SerializeFmuState, |instance| {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canSerializeFMUstate is false)".to_string(),
            ));
        }
        let slot = instance.slot_of(state)?;
        let bytes = instance.saved_states[slot].as_deref().unwrap_or_default();
        if size < bytes.len() {
            return Err(Refused(format!(
                "the buffer has {size} bytes, the state {} (ask fmi2SerializedFMUstateSize)",
                bytes.len()
            )));
        }
        if serialized.is_null() {
            return Err(Refused("serializedState is a null pointer".to_string()));
        }
        // SAFETY: non-null and the caller promises `size` >= len writable bytes.
        let out = unsafe { std::slice::from_raw_parts_mut(serialized.cast::<u8>(), bytes.len()) };
        out.copy_from_slice(bytes);
        Ok(sys::fmi2Status_fmi2OK)
    })
}

/// `fmi2DeSerializeFMUstate`: checks the bytes (format, GUID, checksum, contents) and keeps them as a new
/// state of this instance; a corrupted or foreign byte string is refused and nothing changes.
///
/// # Safety
/// `c` must be null or a component of this layer (see [`instance_ptr`]); `serialized` must hold `size` bytes; `state` must be writable.
pub unsafe fn deserialize_fmu_state<M: SlaveModel>(
    c: sys::fmi2Component,
    serialized: *const sys::fmi2Byte,
    size: usize,
    state: *mut sys::fmi2FMUstate,
) -> sys::fmi2Status {
    // SAFETY: forwarded caller contract.
    let instance = unsafe { instance_ref::<M>(c) };
    run(instance, Function::DeserializeFmuState, |instance| {
        if !M::SUPPORTS_FMU_STATE {
            return Err(Refused(
                "not supported by this FMU (canSerializeFMUstate is false)".to_string(),
            ));
        }
        if serialized.is_null() || size == 0 {
            return Err(Refused("serializedState is null or empty".to_string()));
        }
        if size > 64 << 20 {
            return Err(Refused(format!("{size} bytes is no state of this FMU")));
        }
        // SAFETY: non-null and the caller promises `size` readable bytes.
        let bytes = unsafe { std::slice::from_raw_parts(serialized.cast::<u8>(), size) }.to_vec();
        // SAFETY: forwarded caller contract.
        let out = unsafe { slice_out(state, 1, "FMUstate")? };
        // Checked as fmi2SetFMUstate will check it, so that a state that would fail to restore is refused now.
        instance.check_state(&bytes)?;
        out[0] = instance.keep_state(bytes, std::ptr::null_mut())?;
        Ok(sys::fmi2Status_fmi2OK)
    })
}
