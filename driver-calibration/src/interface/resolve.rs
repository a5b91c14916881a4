//! Resolving one signal of the interface map against the model description: the variable, its causality and
//! type, and its unit (from the map, checked against the declared one, or read off the model description).

use fmi_host::model_description::{Causality, ModelDescription, ScalarVariable, VariableType};

use super::{candidates, refuse, Connected, InterfaceError, Origin, SignalEntry, SignalKind};

/// m/s per km/h.
const MPS_PER_KMH: f64 = 1.0 / 3.6;
/// m/s per mile per hour (international mile).
const MPS_PER_MPH: f64 = 0.447_04;
/// rpm per rad/s.
const RPM_PER_RAD_PER_S: f64 = 30.0 / std::f64::consts::PI;

/// A unit as the model description spells it, normalised for comparison.
fn normalise_unit(unit: &str) -> String {
    unit.trim().to_ascii_lowercase().replace(' ', "")
}

/// Working units per unit of `unit` for `kind`, if the calibration knows the unit.
fn known_unit(kind: SignalKind, unit: &str) -> Option<f64> {
    let unit = normalise_unit(unit);
    match kind {
        SignalKind::Speed => match unit.as_str() {
            "m/s" | "m.s-1" | "mps" => Some(1.0),
            "km/h" | "kmh" | "km.h-1" | "kph" => Some(MPS_PER_KMH),
            "mph" | "mi/h" => Some(MPS_PER_MPH),
            _ => None,
        },
        SignalKind::EngineSpeed => match unit.as_str() {
            "rpm" | "1/min" | "rev/min" | "min-1" => Some(1.0),
            "rad/s" | "rad.s-1" => Some(RPM_PER_RAD_PER_S),
            _ => None,
        },
        SignalKind::RoadGrade => match unit.as_str() {
            "fraction" | "1" | "-" | "m/m" => Some(1.0),
            "%" | "percent" => Some(0.01),
            _ => None,
        },
        SignalKind::Accelerator | SignalKind::Brake => match unit.as_str() {
            "0-100" | "%" | "percent" => Some(1.0),
            "0-1" | "1" | "fraction" => Some(100.0),
            _ => None,
        },
        SignalKind::Gear => Some(1.0),
    }
}

/// What the units a map may give for `kind` are, for a message.
fn unit_choices(kind: SignalKind) -> &'static str {
    match kind {
        SignalKind::Speed => "unit = \"m/s\", \"km/h\" or \"mph\", or scale = <m/s per unit>",
        SignalKind::EngineSpeed => "unit = \"rpm\" or \"rad/s\"",
        SignalKind::RoadGrade => "unit = \"fraction\" or \"%\"",
        SignalKind::Accelerator | SignalKind::Brake => "range = \"0-1\" or \"0-100\"",
        SignalKind::Gear => "no unit",
    }
}

/// Resolves one signal: `Ok(Ok(connected))`, `Ok(Err(reason))` for an optional signal left unconnected, or the
/// refusal.
pub(super) fn resolve_signal(
    kind: SignalKind,
    entry: Option<&SignalEntry>,
    description: &ModelDescription,
) -> Result<Result<Connected, String>, InterfaceError> {
    let key = kind.key();
    let default = SignalEntry::default();
    let entry = entry.unwrap_or(&default);
    if entry.connected == Some(false) {
        if !kind.optional() {
            return Err(refuse(
                key,
                format!("`connected = false`: the {key} cannot be left out, calibration needs it"),
            ));
        }
        return Ok(Err("the interface map leaves it unconnected".into()));
    }
    // Fields that do not belong to the signal are refused rather than ignored.
    if let Some(field) = misplaced_field(kind, entry) {
        return Err(refuse(
            format!("{key}.{field}"),
            format!("the {key} takes {}, not `{field}`", unit_choices(kind)),
        ));
    }
    let (name, name_origin) = match &entry.name {
        Some(name) => (name.clone(), Origin::Map),
        None => (kind.default_name().to_string(), Origin::Default),
    };
    let wanted = if kind.is_input() {
        Causality::Input
    } else {
        Causality::Output
    };
    let Some(variable) = description.variable(&name) else {
        if kind.optional() && name_origin == Origin::Default {
            return Ok(Err(format!(
                "the FMU has no variable `{name}` and the interface map names none"
            )));
        }
        return Err(refuse(
            &name,
            format!(
                "the interface map's {key}: the FMU has no variable of this name (its {}s: {})",
                wanted,
                candidates(description, &[wanted])
            ),
        ));
    };
    if variable.causality != wanted {
        return Err(refuse(
            &name,
            format!(
                "the interface map's {key} must be an {wanted} of the FMU, this variable is {} (its {wanted}s: {})",
                variable.causality,
                candidates(description, &[wanted])
            ),
        ));
    }
    let variable_type = variable.variable_type();
    let type_ok = match kind {
        SignalKind::Gear => matches!(variable_type, VariableType::Integer | VariableType::Real),
        _ => variable_type == VariableType::Real,
    };
    if !type_ok {
        return Err(refuse(
            &name,
            format!(
                "the interface map's {key} must be a {} variable, this one is {variable_type}",
                if kind == SignalKind::Gear {
                    "Integer or Real"
                } else {
                    "Real"
                }
            ),
        ));
    }
    let declared = description.unit_of(variable).map(str::to_string);
    let declared_factor = declared.as_deref().and_then(|u| known_unit(kind, u));
    let (unit, to_working, unit_origin) = match kind {
        SignalKind::Gear => ("gear number".to_string(), 1.0, Origin::Default),
        SignalKind::Accelerator | SignalKind::Brake => pedal_range(
            kind,
            &name,
            entry,
            variable,
            declared.as_deref(),
            declared_factor,
        )?,
        _ => physical_unit(kind, &name, entry, declared.as_deref(), declared_factor)?,
    };
    Ok(Ok(Connected {
        variable: name,
        variable_type,
        unit,
        to_working,
        name_origin,
        unit_origin,
    }))
}

/// A pedal's range: from the map, checked against the variable's declared unit and maximum, else read off them.
fn pedal_range(
    kind: SignalKind,
    name: &str,
    entry: &SignalEntry,
    variable: &ScalarVariable,
    declared_unit: Option<&str>,
    declared_factor: Option<f64>,
) -> Result<(String, f64, Origin), InterfaceError> {
    let key = kind.key();
    let max = match &variable.kind {
        fmi_host::model_description::VariableKind::Real(real) => real.max,
        _ => None,
    };
    // A maximum of at most 1 says 0-1; one of 100 (or more) says per cent.
    let from_max = max.and_then(|m| {
        if m <= 1.0 + 1e-9 {
            Some(100.0)
        } else if m >= 100.0 - 1e-9 {
            Some(1.0)
        } else {
            None
        }
    });
    let declared = declared_factor.or(from_max);
    let label = |factor: f64| if factor > 1.0 { "0-1" } else { "0-100" };
    match &entry.range {
        Some(range) => {
            let factor = known_unit(kind, range).ok_or_else(|| {
                refuse(
                    format!("{key}.range"),
                    format!(
                        "{range:?} is not a range the calibration knows ({})",
                        unit_choices(kind)
                    ),
                )
            })?;
            if let Some(declared) = declared {
                if (declared / factor - 1.0).abs() > 1e-9 {
                    return Err(refuse(
                        name,
                        format!(
                            "the interface map gives the {key} the range {range}, but its model description says {} \
                             (unit {:?}, max {})",
                            label(declared),
                            declared_unit.unwrap_or(""),
                            max.map_or("none".to_string(), |m| m.to_string())
                        ),
                    ));
                }
            }
            Ok((label(factor).to_string(), factor, Origin::Map))
        }
        None => match declared {
            Some(factor) => Ok((label(factor).to_string(), factor, Origin::ModelDescription)),
            None => Ok(("0-100".to_string(), 1.0, Origin::Default)),
        },
    }
}

/// The first field of `entry` that does not belong to a signal of `kind`, if any.
fn misplaced_field(kind: SignalKind, entry: &SignalEntry) -> Option<&'static str> {
    match kind {
        SignalKind::Speed => entry.range.as_ref().map(|_| "range"),
        SignalKind::Accelerator | SignalKind::Brake => entry
            .unit
            .as_ref()
            .map(|_| "unit")
            .or(entry.scale.map(|_| "scale")),
        SignalKind::Gear => entry
            .unit
            .as_ref()
            .map(|_| "unit")
            .or(entry.scale.map(|_| "scale"))
            .or(entry.range.as_ref().map(|_| "range")),
        SignalKind::EngineSpeed | SignalKind::RoadGrade => entry
            .scale
            .map(|_| "scale")
            .or(entry.range.as_ref().map(|_| "range")),
    }
}

/// A speed's, engine speed's or grade's unit and factor to working units: from the map (`unit` or `scale`),
/// checked against the unit the model description declares, else the declared one, else the working unit
/// when none is declared.
fn physical_unit(
    kind: SignalKind,
    name: &str,
    entry: &SignalEntry,
    declared: Option<&str>,
    declared_factor: Option<f64>,
) -> Result<(String, f64, Origin), InterfaceError> {
    let key = kind.key();
    let from_map = match (&entry.unit, entry.scale) {
        (Some(_), Some(_)) => {
            return Err(refuse(
                format!("{key}.scale"),
                "give `unit` or `scale`, not both",
            ))
        }
        (Some(unit), None) => Some((
            unit.clone(),
            known_unit(kind, unit).ok_or_else(|| {
                refuse(
                    format!("{key}.unit"),
                    format!(
                        "{unit:?} is not a unit the calibration knows ({})",
                        unit_choices(kind)
                    ),
                )
            })?,
        )),
        (None, Some(scale)) => {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(refuse(
                    format!("{key}.scale"),
                    format!("{scale} is not a positive scale"),
                ));
            }
            Some((format!("{scale} m/s per unit"), scale))
        }
        (None, None) => None,
    };
    Ok(match (from_map, declared_factor) {
        (Some((unit, factor)), Some(declared_factor))
            if (factor / declared_factor - 1.0).abs() > 1e-9 =>
        {
            return Err(refuse(
                name,
                format!(
                    "the interface map gives the {key} in {unit}, but the model description declares {} ({})",
                    declared.unwrap_or("?"),
                    unit_choices(kind)
                ),
            ));
        }
        (Some((unit, factor)), _) => (unit, factor, Origin::Map),
        (None, Some(factor)) => (
            declared.unwrap_or_default().to_string(),
            factor,
            Origin::ModelDescription,
        ),
        (None, None) => {
            if let Some(unit) = declared.filter(|u| !u.trim().is_empty()) {
                return Err(refuse(
                    name,
                    format!(
                        "the model description declares the unit {unit:?}, which the calibration does not \
                         know: say in the interface map what it is ({})",
                        unit_choices(kind)
                    ),
                ));
            }
            (kind.working_unit().to_string(), 1.0, Origin::Default)
        }
    })
}
