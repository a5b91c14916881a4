//! Checks of a restored FMU state's layer part and of the model's values, before anything of the instance changes.

use super::*;

/// The layer's part of a decoded state is one this layer can have written: the times in order and, once
/// initialized, a positive step size and (but in the error state) a step count that matches the time, within
/// a step: physical models stop at the last whole step, sampled ones at the next sample.
pub(super) fn check_layer_part(decoded: &crate::fmu_state::Decoded<'_>) -> Result<(), String> {
    let (start, time) = (decoded.start_time_s, decoded.time_s);
    if let Some(stop) = decoded.stop_time_s {
        if stop < start {
            return Err(format!(
                "stop time {stop} s is before its start time {start} s"
            ));
        }
        if time > stop && !is_close(time, stop) {
            return Err(format!("time {time} s is past its stop time {stop} s"));
        }
    }
    if time < start {
        return Err(format!("time {time} s is before its start time {start} s"));
    }
    if !is_initialized(decoded.state) {
        return if decoded.steps_taken == 0 {
            Ok(())
        } else {
            Err(format!(
                "step count {} is not 0 before initialization",
                decoded.steps_taken
            ))
        };
    }
    let step = decoded.step_size_s;
    if !(step.is_finite() && step > 0.0) {
        return Err(format!("step size {step} s is not positive"));
    }
    if decoded.state == State::Error {
        // A step that failed midway left the step count ahead of the time; nothing steps from here.
        return Ok(());
    }
    let stepped_to = start + decoded.steps_taken as f64 * step;
    let tolerance = step * (1.0 + STEP_BOUNDARY_TOLERANCE) + 1e-9 * time.abs().max(1.0);
    if (stepped_to - time).abs() > tolerance {
        return Err(format!(
            "step count {} (steps of {step} s from {start} s) does not match its time {time} s",
            decoded.steps_taken
        ));
    }
    Ok(())
}

/// Every variable of `model` is what a master could have set or the model computed: each Real finite, and
/// each Real and Integer within its declared range, each enumeration one of its items.
pub(super) fn check_values<M: SlaveModel>(model: &M) -> Result<(), String> {
    for variable in M::variables() {
        let name = variable.name;
        match variable.access {
            Accessor::Real { get, min, max, .. } => {
                let value = get(model);
                if !value.is_finite() {
                    return Err(format!("`{name}` = {value} is not a finite number"));
                }
                let (low, high) = (
                    min.unwrap_or(f64::NEG_INFINITY),
                    max.unwrap_or(f64::INFINITY),
                );
                if value < low || value > high {
                    return Err(format!(
                        "`{name}` = {value} is outside its range [{low}, {high}]"
                    ));
                }
            }
            Accessor::Integer { get, min, max, .. } => {
                let value = get(model);
                let (low, high) = (min.unwrap_or(i32::MIN), max.unwrap_or(i32::MAX));
                if value < low || value > high {
                    return Err(format!(
                        "`{name}` = {value} is outside its range [{low}, {high}]"
                    ));
                }
            }
            Accessor::Enumeration {
                get, declared_type, ..
            } => {
                let value = get(model);
                if declared_type.item(value).is_none() {
                    return Err(format!("`{name}` = {value} is no {}", declared_type.name));
                }
            }
            Accessor::Boolean { .. } | Accessor::String { .. } => {}
        }
    }
    Ok(())
}
