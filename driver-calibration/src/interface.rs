//! The interface map: which of a vehicle FMU's variables are its speed, its pedals and, each optional, its gear,
//! engine (or motor) speed and road grade, in which units; which parameters to set on it; where its mass comes
//! from. Written as TOML (see `docs/calibration.md`); without a file, this project's names apply.
//!
//! [`InterfaceMap::resolve`] checks the map against the FMU's model description and refuses, naming the
//! variable, a name the FMU does not have, a variable of the wrong causality or type, a unit it cannot convert
//! and a unit or range that contradicts what the model description declares. What the experiments find (a
//! value that never moves) is refused later, by the experiments.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use fmi_host::cosim::ParameterValue;
use fmi_host::model_description::{Causality, ModelDescription, ScalarVariable, VariableType};
use serde::{Deserialize, Serialize};

mod resolve;

use resolve::resolve_signal;

/// Largest interface map read \[bytes\]: a map is a few lines.
const MAX_MAP_BYTES: u64 = 1 << 20;

/// One signal of the map as written: every field optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SignalEntry {
    /// The FMU variable; default: this project's name for the signal.
    pub name: Option<String>,
    /// The unit: `m/s`, `km/h` or `mph` (speed), `rpm` or `rad/s` (engine speed), `fraction` or `%` (road
    /// grade); default: the unit the model description declares, else m/s, rpm, fraction.
    pub unit: Option<String>,
    /// Speed only, instead of `unit`: metres per second per unit of the variable.
    pub scale: Option<f64>,
    /// Pedals only: `0-1` or `0-100` (%); default: read off the variable's declared unit and maximum.
    pub range: Option<String>,
    /// `false` leaves an optional signal (gear, engine speed, road grade) unconnected.
    pub connected: Option<bool>,
}

/// Where the vehicle's mass comes from, as written.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassEntry {
    /// The mass \[kg\].
    pub kg: Option<f64>,
    /// Parameters whose values (as set under `[parameters]`, else their start values) add up to the mass.
    pub parameters: Option<Vec<String>>,
}

/// The interface map as written (TOML).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InterfaceMap {
    /// The vehicle speed (an output).
    pub speed: Option<SignalEntry>,
    /// The accelerator pedal (an input).
    pub accelerator: Option<SignalEntry>,
    /// The brake pedal (an input).
    pub brake: Option<SignalEntry>,
    /// The engaged gear (an output; optional).
    pub gear: Option<SignalEntry>,
    /// The engine or motor speed (an output; optional).
    pub engine_speed: Option<SignalEntry>,
    /// The road grade (an input; optional; held at 0 in the experiments).
    pub road_grade: Option<SignalEntry>,
    /// Parameters set on the vehicle in every experiment (name = value).
    #[serde(default)]
    pub parameters: BTreeMap<String, toml::Value>,
    /// Where the mass comes from (default: the parameter `mass`, if the FMU has one).
    pub mass: Option<MassEntry>,
}

/// A map that cannot be used, or a variable the map names that the FMU cannot give.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InterfaceError {
    /// The FMU variable (as the model description spells it) or the map's key at fault.
    pub variable: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for InterfaceError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "`{}`: {}", self.variable, self.message)
    }
}

impl std::error::Error for InterfaceError {}

fn refuse(variable: impl Into<String>, message: impl Into<String>) -> InterfaceError {
    InterfaceError {
        variable: variable.into(),
        message: message.into(),
    }
}

/// The signals of a vehicle the calibration knows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SignalKind {
    /// Vehicle speed (output).
    Speed,
    /// Accelerator pedal (input).
    Accelerator,
    /// Brake pedal (input).
    Brake,
    /// Engaged gear (output).
    Gear,
    /// Engine or motor speed (output).
    EngineSpeed,
    /// Road grade (input).
    RoadGrade,
}

impl SignalKind {
    /// Every kind, in map order.
    pub const ALL: [SignalKind; 6] = [
        Self::Speed,
        Self::Accelerator,
        Self::Brake,
        Self::Gear,
        Self::EngineSpeed,
        Self::RoadGrade,
    ];

    /// The key of the map's section.
    pub fn key(self) -> &'static str {
        match self {
            Self::Speed => "speed",
            Self::Accelerator => "accelerator",
            Self::Brake => "brake",
            Self::Gear => "gear",
            Self::EngineSpeed => "engine_speed",
            Self::RoadGrade => "road_grade",
        }
    }

    /// This project's variable name for the signal (the default).
    pub fn default_name(self) -> &'static str {
        match self {
            Self::Speed => "speed",
            Self::Accelerator => "accelerator_pedal",
            Self::Brake => "brake_pedal",
            Self::Gear => "gear",
            Self::EngineSpeed => "engine_speed",
            Self::RoadGrade => "road_grade",
        }
    }

    /// Whether the vehicle may lack it.
    pub fn optional(self) -> bool {
        matches!(self, Self::Gear | Self::EngineSpeed | Self::RoadGrade)
    }

    /// Whether it is an input of the vehicle (else an output).
    pub fn is_input(self) -> bool {
        matches!(self, Self::Accelerator | Self::Brake | Self::RoadGrade)
    }

    /// The unit the calibration works in.
    pub fn working_unit(self) -> &'static str {
        match self {
            Self::Speed => "m/s",
            Self::Accelerator | Self::Brake => "%",
            Self::Gear => "gear number",
            Self::EngineSpeed => "rpm",
            Self::RoadGrade => "fraction (rise over run)",
        }
    }

    fn entry(self, map: &InterfaceMap) -> Option<&SignalEntry> {
        match self {
            Self::Speed => map.speed.as_ref(),
            Self::Accelerator => map.accelerator.as_ref(),
            Self::Brake => map.brake.as_ref(),
            Self::Gear => map.gear.as_ref(),
            Self::EngineSpeed => map.engine_speed.as_ref(),
            Self::RoadGrade => map.road_grade.as_ref(),
        }
    }
}

/// Where a connection's name or unit came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    /// The interface map says so.
    Map,
    /// The model description declares it (unit, range).
    ModelDescription,
    /// This project's default.
    Default,
}

/// A signal connected to an FMU variable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Connected {
    /// The FMU variable, as the model description spells it.
    pub variable: String,
    /// Its type.
    #[serde(skip)]
    pub variable_type: VariableType,
    /// The unit understood.
    pub unit: String,
    /// Working units (m/s, %, rpm, fraction; 1 for the gear) per unit of the variable.
    pub to_working: f64,
    /// Where the name came from.
    pub name_origin: Origin,
    /// Where the unit came from.
    pub unit_origin: Origin,
}

impl Connected {
    /// A value of the variable in working units.
    pub fn to_working(&self, value: f64) -> f64 {
        value * self.to_working
    }

    /// A value in working units as the variable's.
    pub fn from_working(&self, value: f64) -> f64 {
        value / self.to_working
    }
}

/// The vehicle's mass as the map gives it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mass {
    /// The mass \[kg\], if known.
    pub kg: Option<f64>,
    /// Where it came from, in words.
    pub source: String,
}

/// The interface map resolved against an FMU: what is connected, in which units, which parameters are set.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Interface {
    /// The FMU's model name.
    pub model_name: String,
    /// The FMU's GUID.
    pub guid: String,
    /// Vehicle speed.
    pub speed: Connected,
    /// Accelerator pedal.
    pub accelerator: Connected,
    /// Brake pedal.
    pub brake: Connected,
    /// Engaged gear, if connected.
    pub gear: Option<Connected>,
    /// Engine or motor speed, if connected.
    pub engine_speed: Option<Connected>,
    /// Road grade, if connected.
    pub road_grade: Option<Connected>,
    /// Why each optional signal that is not connected is not.
    pub not_connected: BTreeMap<String, String>,
    /// Parameters set on the vehicle in every experiment.
    #[serde(serialize_with = "parameters_as_map")]
    pub parameters: Vec<(String, ParameterValue)>,
    /// The mass.
    pub mass: Mass,
}

fn parameters_as_map<S: serde::Serializer>(
    parameters: &[(String, ParameterValue)],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut map = serializer.serialize_map(Some(parameters.len()))?;
    for (name, value) in parameters {
        map.serialize_entry(name, value)?;
    }
    map.end()
}

impl InterfaceMap {
    /// Parses a map from TOML text; an error names the key at fault.
    pub fn from_toml(text: &str) -> Result<Self, InterfaceError> {
        toml::from_str(text).map_err(|e| {
            let message = e.message().to_string();
            // toml names an unknown or mistyped key in its message; the span locates it in the text.
            let key = e
                .span()
                .and_then(|span| text.get(span))
                .map(|s| s.trim().trim_matches(['[', ']', '"']).to_string())
                .filter(|s| !s.is_empty() && s.len() < 80)
                .unwrap_or_else(|| "interface map".to_string());
            refuse(key, format!("the interface map is not valid: {message}"))
        })
    }

    /// Reads a map file (at most 1 MB).
    pub fn load(path: &Path) -> Result<Self, InterfaceError> {
        use std::io::Read;
        let cannot = |e: std::io::Error| {
            refuse(
                "interface map",
                format!("cannot read {}: {e}", path.display()),
            )
        };
        let mut text = String::new();
        std::fs::File::open(path)
            .map_err(cannot)?
            .take(MAX_MAP_BYTES + 1)
            .read_to_string(&mut text)
            .map_err(cannot)?;
        if text.len() as u64 > MAX_MAP_BYTES {
            return Err(refuse(
                "interface map",
                format!(
                    "{} is larger than the {MAX_MAP_BYTES} bytes a map may have",
                    path.display()
                ),
            ));
        }
        Self::from_toml(&text).map_err(|e| InterfaceError {
            message: format!("{} ({})", e.message, path.display()),
            ..e
        })
    }

    /// Checks the map against `description` and resolves every signal, parameter and the mass.
    pub fn resolve(&self, description: &ModelDescription) -> Result<Interface, InterfaceError> {
        let mut not_connected = BTreeMap::new();
        let mut resolved: BTreeMap<SignalKind, Connected> = BTreeMap::new();
        for kind in SignalKind::ALL {
            match resolve_signal(kind, kind.entry(self), description)? {
                Ok(connected) => {
                    resolved.insert(kind, connected);
                }
                Err(reason) => {
                    not_connected.insert(kind.key().to_string(), reason);
                }
            }
        }
        // Two signals on one variable is a map error (a copy-paste of a name).
        let mut seen: BTreeMap<&str, SignalKind> = BTreeMap::new();
        for (kind, connected) in &resolved {
            if let Some(other) = seen.insert(connected.variable.as_str(), *kind) {
                return Err(refuse(
                    &connected.variable,
                    format!("is named for both `{}` and `{}`", other.key(), kind.key()),
                ));
            }
        }
        let parameters = self.resolve_parameters(description, &resolved)?;
        let mass = self.resolve_mass(description, &parameters)?;
        let mut take = |kind: SignalKind| resolved.remove(&kind);
        let (Some(speed), Some(accelerator), Some(brake)) = (
            take(SignalKind::Speed),
            take(SignalKind::Accelerator),
            take(SignalKind::Brake),
        ) else {
            // resolve_signal refuses a missing required signal; nothing else leaves one out.
            return Err(refuse(
                "interface map",
                "speed, accelerator and brake must be connected",
            ));
        };
        Ok(Interface {
            model_name: description.model_name.clone(),
            guid: description.guid.clone(),
            speed,
            accelerator,
            brake,
            gear: take(SignalKind::Gear),
            engine_speed: take(SignalKind::EngineSpeed),
            road_grade: take(SignalKind::RoadGrade),
            not_connected,
            parameters,
            mass,
        })
    }

    fn resolve_parameters(
        &self,
        description: &ModelDescription,
        signals: &BTreeMap<SignalKind, Connected>,
    ) -> Result<Vec<(String, ParameterValue)>, InterfaceError> {
        let mut out = Vec::new();
        for (name, value) in &self.parameters {
            let variable = description.variable(name).ok_or_else(|| {
                refuse(
                    name,
                    format!(
                        "the FMU has no variable of this name (its parameters: {})",
                        candidates(description, &[Causality::Parameter])
                    ),
                )
            })?;
            if variable.causality != Causality::Parameter {
                return Err(refuse(
                    name,
                    format!(
                        "is {}, not a parameter: only parameters can be set (its parameters: {})",
                        variable.causality,
                        candidates(description, &[Causality::Parameter])
                    ),
                ));
            }
            if signals.values().any(|c| c.variable == *name) {
                return Err(refuse(
                    name,
                    "is a signal of the map, not a parameter to set",
                ));
            }
            out.push((
                name.clone(),
                parameter_value(name, variable, description, value)?,
            ));
        }
        Ok(out)
    }

    fn resolve_mass(
        &self,
        description: &ModelDescription,
        parameters: &[(String, ParameterValue)],
    ) -> Result<Mass, InterfaceError> {
        let value_of = |name: &str| -> Result<f64, InterfaceError> {
            let variable = description.variable(name).ok_or_else(|| {
                refuse(
                    name,
                    format!(
                        "[mass] names it, but the FMU has no variable of this name (its parameters: {})",
                        candidates(description, &[Causality::Parameter])
                    ),
                )
            })?;
            if variable.causality != Causality::Parameter
                || !matches!(
                    variable.variable_type(),
                    VariableType::Real | VariableType::Integer
                )
            {
                return Err(refuse(
                    name,
                    format!(
                        "[mass] names it, but it is a {} {}, not a numeric parameter",
                        variable.variable_type(),
                        variable.causality
                    ),
                ));
            }
            let set = parameters.iter().find(|(n, _)| n == name).map(|(_, v)| v);
            let value = match set {
                Some(ParameterValue::Real(v)) => Some(*v),
                Some(ParameterValue::Integer(v)) => Some(*v as f64),
                _ => variable.start_text().and_then(|s| s.parse().ok()),
            };
            value
                .filter(|v: &f64| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    refuse(
                        name,
                        "[mass] names it, but it has no positive value (set it under [parameters])",
                    )
                })
        };
        match &self.mass {
            Some(MassEntry {
                kg: Some(kg),
                parameters: None,
            }) => {
                if kg.is_finite() && *kg > 0.0 {
                    Ok(Mass {
                        kg: Some(*kg),
                        source: "the interface map ([mass] kg)".into(),
                    })
                } else {
                    Err(refuse("mass.kg", format!("{kg} kg is not a mass")))
                }
            }
            Some(MassEntry {
                kg: None,
                parameters: Some(names),
            }) if !names.is_empty() => {
                let mut total = 0.0;
                for name in names {
                    total += value_of(name)?;
                }
                Ok(Mass {
                    kg: Some(total),
                    source: format!("the sum of the parameters {}", names.join(" + ")),
                })
            }
            Some(_) => Err(refuse(
                "mass",
                "give either `kg = <mass>` or `parameters = [<names>]` (a non-empty list), not both",
            )),
            None => match description.variable("mass") {
                Some(v)
                    if v.causality == Causality::Parameter
                        && matches!(v.variable_type(), VariableType::Real | VariableType::Integer) =>
                {
                    Ok(Mass {
                        kg: Some(value_of("mass")?),
                        source: "the parameter `mass`".into(),
                    })
                }
                _ => Ok(Mass {
                    kg: None,
                    source: "unknown: the map gives no [mass] and the FMU has no parameter `mass`".into(),
                }),
            },
        }
    }
}

/// The names of the variables of `causalities`, for a message.
fn candidates(description: &ModelDescription, causalities: &[Causality]) -> String {
    let names: Vec<&str> = description
        .variables()
        .iter()
        .filter(|v| causalities.contains(&v.causality))
        .map(|v| v.name.as_str())
        .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// A TOML value as the parameter value of `variable`, type-checked.
fn parameter_value(
    name: &str,
    variable: &ScalarVariable,
    description: &ModelDescription,
    value: &toml::Value,
) -> Result<ParameterValue, InterfaceError> {
    let kind = variable.variable_type();
    let wrong = || {
        refuse(
            name,
            format!("is a {kind} parameter; {value} is not a value of that type"),
        )
    };
    let parsed = match (kind, value) {
        (VariableType::Real, toml::Value::Float(v)) => ParameterValue::Real(*v),
        (VariableType::Real | VariableType::Integer, toml::Value::Integer(v)) => {
            ParameterValue::Integer(*v)
        }
        (VariableType::Boolean, toml::Value::Boolean(v)) => ParameterValue::Boolean(*v),
        (VariableType::String, toml::Value::String(v)) => ParameterValue::Text(v.clone()),
        (VariableType::Enumeration, toml::Value::Integer(v)) => ParameterValue::Integer(*v),
        (VariableType::Enumeration, toml::Value::String(item)) => {
            let items = description.enumeration_items(variable).unwrap_or(&[]);
            if !items.iter().any(|i| i.name == *item) {
                let names: Vec<&str> = items.iter().map(|i| i.name.as_str()).collect();
                return Err(refuse(
                    name,
                    format!("has no item {item:?} (its items: {})", names.join(", ")),
                ));
            }
            ParameterValue::Text(item.clone())
        }
        _ => return Err(wrong()),
    };
    if let ParameterValue::Real(v) = parsed {
        if !v.is_finite() {
            return Err(refuse(name, format!("{v} is not a finite number")));
        }
    }
    Ok(parsed)
}

impl Interface {
    /// The signals connected, for a message: `speed = vehicle_speed_kmh (km/h)`.
    pub fn describe(&self) -> String {
        let mut parts = vec![
            format!("speed = {} ({})", self.speed.variable, self.speed.unit),
            format!(
                "accelerator = {} ({})",
                self.accelerator.variable, self.accelerator.unit
            ),
            format!("brake = {} ({})", self.brake.variable, self.brake.unit),
        ];
        for (key, signal) in [
            ("gear", &self.gear),
            ("engine_speed", &self.engine_speed),
            ("road_grade", &self.road_grade),
        ] {
            match signal {
                Some(c) => parts.push(format!("{key} = {} ({})", c.variable, c.unit)),
                None => parts.push(format!("{key}: not connected")),
            }
        }
        parts.join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn description(variables: &str) -> ModelDescription {
        ModelDescription::parse(&format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Toy" guid="{{toy}}">
  <CoSimulation modelIdentifier="Toy"/>
  <ModelVariables>
{variables}
  </ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
        ))
        .expect("test description parses")
    }

    /// This project's names: speed in m/s, pedals in %, gear, engine speed, grade, and a mass.
    fn project_vehicle() -> ModelDescription {
        description(
            r#"
    <ScalarVariable name="accelerator_pedal" valueReference="1" causality="input" variability="continuous"><Real unit="%" min="0" max="100" start="0"/></ScalarVariable>
    <ScalarVariable name="brake_pedal" valueReference="2" causality="input" variability="continuous"><Real unit="%" min="0" max="100" start="0"/></ScalarVariable>
    <ScalarVariable name="road_grade" valueReference="3" causality="input" variability="continuous"><Real unit="1" start="0"/></ScalarVariable>
    <ScalarVariable name="speed" valueReference="4" causality="output" variability="continuous" initial="exact"><Real unit="m/s" start="0"/></ScalarVariable>
    <ScalarVariable name="gear" valueReference="5" causality="output" variability="discrete" initial="exact"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="engine_speed" valueReference="6" causality="output" variability="continuous" initial="exact"><Real unit="rpm" start="600"/></ScalarVariable>
    <ScalarVariable name="mass" valueReference="7" causality="parameter" variability="fixed"><Real unit="kg" start="18000"/></ScalarVariable>
    <ScalarVariable name="engine" valueReference="8" causality="parameter" variability="fixed"><Integer start="1"/></ScalarVariable>"#,
        )
    }

    /// The van's names and units.
    fn van() -> ModelDescription {
        description(
            r#"
    <ScalarVariable name="throttle" valueReference="1" causality="input" variability="continuous"><Real unit="1" min="0" max="1" start="0"/></ScalarVariable>
    <ScalarVariable name="brake" valueReference="2" causality="input" variability="continuous"><Real unit="1" min="0" max="1" start="0"/></ScalarVariable>
    <ScalarVariable name="vehicle_speed_kmh" valueReference="4" causality="output" variability="continuous" initial="exact"><Real unit="km/h" start="0"/></ScalarVariable>
    <ScalarVariable name="engine_rpm" valueReference="6" causality="output" variability="continuous" initial="exact"><Real unit="rpm" start="800"/></ScalarVariable>
    <ScalarVariable name="payload_kg" valueReference="7" causality="parameter" variability="fixed"><Real unit="kg" start="1400"/></ScalarVariable>
    <ScalarVariable name="curb_mass_kg" valueReference="8" causality="parameter" variability="fixed"><Real unit="kg" start="2100"/></ScalarVariable>"#,
        )
    }

    fn map(text: &str) -> InterfaceMap {
        InterfaceMap::from_toml(text).expect("map parses")
    }

    #[test]
    fn without_a_map_this_projects_names_and_the_declared_units_apply() {
        let interface = InterfaceMap::default().resolve(&project_vehicle()).unwrap();
        assert_eq!(interface.speed.variable, "speed");
        assert_eq!(interface.speed.to_working, 1.0);
        assert_eq!(interface.accelerator.to_working, 1.0, "per cent");
        assert_eq!(interface.gear.as_ref().unwrap().variable, "gear");
        assert_eq!(interface.engine_speed.as_ref().unwrap().unit, "rpm");
        assert_eq!(interface.road_grade.as_ref().unwrap().to_working, 1.0);
        assert_eq!(interface.mass.kg, Some(18000.0));
    }

    #[test]
    fn optional_signals_the_fmu_lacks_are_left_unconnected_with_a_reason() {
        let interface = InterfaceMap::default()
            .resolve(&description(
                r#"
    <ScalarVariable name="accelerator_pedal" valueReference="1" causality="input" variability="continuous"><Real unit="%" max="100"/></ScalarVariable>
    <ScalarVariable name="brake_pedal" valueReference="2" causality="input" variability="continuous"><Real unit="%" max="100"/></ScalarVariable>
    <ScalarVariable name="speed" valueReference="4" causality="output" variability="continuous" initial="exact"><Real unit="m/s" start="0"/></ScalarVariable>"#,
            ))
            .unwrap();
        assert!(interface.gear.is_none() && interface.engine_speed.is_none());
        assert!(interface.not_connected["gear"].contains("no variable `gear`"));
        assert_eq!(interface.mass.kg, None);
    }

    #[test]
    fn the_van_map_converts_kmh_and_fraction_pedals_and_sums_the_mass() {
        let interface = map(r#"
speed = { name = "vehicle_speed_kmh" }
accelerator = { name = "throttle" }
brake = { name = "brake", range = "0-1" }
engine_speed = { name = "engine_rpm" }
gear = { connected = false }
road_grade = { connected = false }
[parameters]
payload_kg = 1000.0
[mass]
parameters = ["curb_mass_kg", "payload_kg"]
"#)
        .resolve(&van())
        .unwrap();
        assert!((interface.speed.to_working(36.0) - 10.0).abs() < 1e-12);
        assert_eq!(interface.speed.unit_origin, Origin::ModelDescription);
        assert_eq!(
            interface.accelerator.to_working, 100.0,
            "0-1 read off max 1"
        );
        assert_eq!(interface.brake.from_working(50.0), 0.5);
        assert_eq!(
            interface.mass.kg,
            Some(3100.0),
            "set payload + start curb mass"
        );
    }

    #[test]
    fn an_unknown_name_is_refused_naming_it_and_listing_the_candidates() {
        let e = map("speed = { name = \"velocity\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "velocity");
        assert!(e.message.contains("speed, gear, engine_speed"), "{e}");
        let e = map("[parameters]\npayload = 3.0")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "payload");
    }

    #[test]
    fn a_variable_of_the_wrong_causality_or_type_is_refused() {
        let e = map("speed = { name = \"brake_pedal\" }\nbrake = { name = \"road_grade\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "brake_pedal");
        assert!(e.message.contains("must be an output"), "{e}");
        let e = map("engine_speed = { name = \"gear\" }\ngear = { connected = false }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "gear");
        assert!(e.message.contains("Real"), "{e}");
        let e = map("[parameters]\nmass = \"heavy\"")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "mass");
        let e = map("[parameters]\nspeed = 1.0")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert!(e.message.contains("not a parameter"), "{e}");
    }

    #[test]
    fn a_unit_or_range_contradicting_the_model_description_is_refused() {
        let e = map("speed = { unit = \"km/h\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "speed");
        assert!(e.message.contains("declares m/s"), "{e}");
        let e = map("accelerator = { name = \"throttle\", range = \"0-100\" }\nspeed = { name = \"vehicle_speed_kmh\" }\nbrake = { name = \"brake\" }")
            .resolve(&van())
            .unwrap_err();
        assert_eq!(e.variable, "throttle");
        let e = map("speed = { unit = \"furlongs\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "speed.unit");
    }

    #[test]
    fn required_signals_cannot_be_disconnected_and_stray_fields_are_refused() {
        let e = map("speed = { connected = false }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "speed");
        let e = map("gear = { unit = \"rpm\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "gear.unit");
        let e = InterfaceMap::from_toml("[speeed]\nname = \"x\"").unwrap_err();
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn two_signals_on_one_variable_are_refused() {
        let e = map("speed = { name = \"engine_speed\", unit = \"m/s\" }")
            .resolve(&project_vehicle())
            .unwrap_err();
        assert_eq!(e.variable, "engine_speed");
        assert!(e.message.contains("both"), "{e}");
    }
}
