//! Parameter tables: each settings struct (the common one, and one per controller) lists its parameters once
//! (FMU name, value reference, range, unit, description, getter and setter) with `parameter_table!`. The
//! driver validates against the table, the FMU builds its variable rows from it, the docs tables are rendered
//! from it.
//!
//! A table reaches its fields through a [`SettingsHost`], the thing that holds the [`DriverSettings`]: the
//! settings themselves when the driver validates them, the FMU's model when it reads and writes them. So a
//! table row's getter is a plain function pointer of the host's type, as the FMU's variable table needs.

use std::fmt;

use crate::DriverSettings;

/// What holds the driver's settings: [`DriverSettings`] itself, or an FMU model around them. The parameter
/// tables are written once, for any host.
pub trait SettingsHost {
    /// The settings.
    fn settings(&self) -> &DriverSettings;
    /// The settings, to write.
    fn settings_mut(&mut self) -> &mut DriverSettings;
}

impl SettingsHost for DriverSettings {
    fn settings(&self) -> &DriverSettings {
        self
    }

    fn settings_mut(&mut self) -> &mut DriverSettings {
        self
    }
}

/// A settings struct with a parameter table (written with `parameter_table!`).
pub trait ParameterTable {
    /// Every parameter of the struct, in the order of its fields, reached through `H`.
    fn parameters<H: SettingsHost>() -> Vec<Parameter<H>>;
}

/// One parameter: its FMU variable, what it is, its type, range and unit, and how to read and write it.
pub struct Parameter<H> {
    /// The FMU variable, as the model description spells it (`sample_time`).
    pub name: &'static str,
    /// The FMU value reference (stable: masters may have stored it).
    pub value_reference: u32,
    /// What the parameter is, in one short sentence; a number's says `{range}` where its range and unit go
    /// (see [`Parameter::description_text`]). The why and the sources are in `docs/driver.md`.
    pub description: &'static str,
    /// Its type, range, unit and accessors.
    pub kind: ParameterKind<H>,
}

/// A parameter's type with its range, unit and accessors.
pub enum ParameterKind<H> {
    /// A real number within `min..=max` [`unit`].
    Real {
        /// Reads it.
        get: fn(&H) -> f64,
        /// Writes it.
        set: fn(&mut H, f64),
        /// Smallest allowed value, in `unit`.
        min: f64,
        /// Largest allowed value, in `unit`.
        max: f64,
        /// The unit the FMU declares for it (`s`, `m/s`; `1` for a plain number).
        unit: &'static str,
    },
    /// An integer within `min..=max`.
    Integer {
        /// Reads it.
        get: fn(&H) -> i32,
        /// Writes it.
        set: fn(&mut H, i32),
        /// Smallest allowed value.
        min: i32,
        /// Largest allowed value.
        max: i32,
    },
    /// A switch.
    Boolean {
        /// Reads it.
        get: fn(&H) -> bool,
        /// Writes it.
        set: fn(&mut H, bool),
    },
}

// By hand: a derive would ask `H: Clone`, and a row is plain data whatever the host.
impl<H> Clone for Parameter<H> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<H> Copy for Parameter<H> {}

impl<H> Clone for ParameterKind<H> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<H> Copy for ParameterKind<H> {}

impl<H> Parameter<H> {
    /// The allowed range of a number (`None` for a switch), an integer's as exact `f64`s.
    pub fn range(&self) -> Option<(f64, f64)> {
        match self.kind {
            ParameterKind::Real { min, max, .. } => Some((min, max)),
            ParameterKind::Integer { min, max, .. } => Some((f64::from(min), f64::from(max))),
            ParameterKind::Boolean { .. } => None,
        }
    }

    /// The unit (`1` for integers and switches).
    pub fn unit(&self) -> &'static str {
        match self.kind {
            ParameterKind::Real { unit, .. } => unit,
            ParameterKind::Integer { .. } | ParameterKind::Boolean { .. } => "1",
        }
    }

    /// The range as text, with the unit (`0.001 to 1 s`; a plain number's without: `1 to 30`).
    pub fn range_text(&self) -> Option<String> {
        self.range()
            .map(|(min, max)| range_text(min, max, self.unit()))
    }

    /// The description as the model description and the docs show it: `{range}` replaced by
    /// [`Self::range_text`].
    pub fn description_text(&self) -> String {
        match self.range_text() {
            Some(range) => self.description.replace("{range}", &range),
            None => self.description.to_string(),
        }
    }

    /// Reads a number (an integer as its exact `f64`; `None` for a switch).
    pub fn get_number(&self, host: &H) -> Option<f64> {
        match self.kind {
            ParameterKind::Real { get, .. } => Some(get(host)),
            ParameterKind::Integer { get, .. } => Some(f64::from(get(host))),
            ParameterKind::Boolean { .. } => None,
        }
    }

    /// Writes a number (an integer saturates to `i32` and drops any fraction; a switch is left alone).
    pub fn set_number(&self, host: &mut H, value: f64) {
        match self.kind {
            ParameterKind::Real { set, .. } => set(host, value),
            // A saturating cast: the FMU only hands over values inside the range.
            ParameterKind::Integer { set, .. } => set(host, value as i32),
            ParameterKind::Boolean { .. } => {}
        }
    }

    /// The value as text, for the docs (`0.02`, `8`, `true`).
    pub fn value_text(&self, host: &H) -> String {
        match self.kind {
            ParameterKind::Real { get, .. } => get(host).to_string(),
            ParameterKind::Integer { get, .. } => get(host).to_string(),
            ParameterKind::Boolean { get, .. } => get(host).to_string(),
        }
    }

    /// Refuses a number that is not finite or lies outside the range, naming the FMU variable and the range
    /// (a switch is always valid).
    pub fn check(&self, host: &H) -> Result<(), SettingsProblem> {
        let (Some((min, max)), Some(value)) = (self.range(), self.get_number(host)) else {
            return Ok(());
        };
        if value.is_finite() && (min..=max).contains(&value) {
            return Ok(());
        }
        // A plain number (`1`) gets no unit in the text.
        let unit = match self.unit() {
            "1" => String::new(),
            unit => format!(" {unit}"),
        };
        Err(SettingsProblem {
            parameter: self.name,
            message: format!("{value}{unit} is outside the allowed range {min} to {max}{unit}"),
        })
    }
}

/// A range as descriptions say it: `0.001 to 1 s`, `-1 to 100 m/s`; a plain number (unit `1`) has no unit.
pub fn range_text(min: f64, max: f64, unit: &str) -> String {
    match unit {
        "1" => format!("{min} to {max}"),
        unit => format!("{min} to {max} {unit}"),
    }
}

/// Writes a settings struct's [`ParameterTable`]: the struct, its field in [`DriverSettings`], and one row per
/// parameter, `real(field, "fmu_name", value_reference, min, max, "unit", "description")`,
/// `integer(field, "fmu_name", value_reference, min, max, "description")` or
/// `boolean(field, "fmu_name", value_reference, "description")`.
macro_rules! parameter_table {
    ($settings:ty, $group:ident, [$($kind:ident($($row:tt)*)),* $(,)?]) => {
        impl $crate::parameters::ParameterTable for $settings {
            fn parameters<H: $crate::parameters::SettingsHost>() -> Vec<$crate::parameters::Parameter<H>> {
                vec![$($crate::parameters::parameter_table!(@row H, $group, $kind($($row)*))),*]
            }
        }
    };
    (@row $h:ident, $group:ident, real($field:ident, $name:literal, $vr:literal, $min:expr, $max:expr,
        $unit:literal, $description:literal)) => {
        $crate::parameters::Parameter {
            name: $name,
            value_reference: $vr,
            description: $description,
            kind: $crate::parameters::ParameterKind::Real {
                get: |host: &$h| host.settings().$group.$field,
                set: |host: &mut $h, value: f64| host.settings_mut().$group.$field = value,
                min: $min,
                max: $max,
                unit: $unit,
            },
        }
    };
    (@row $h:ident, $group:ident, integer($field:ident, $name:literal, $vr:literal, $min:expr, $max:expr,
        $description:literal)) => {
        $crate::parameters::Parameter {
            name: $name,
            value_reference: $vr,
            description: $description,
            kind: $crate::parameters::ParameterKind::Integer {
                get: |host: &$h| host.settings().$group.$field,
                set: |host: &mut $h, value: i32| host.settings_mut().$group.$field = value,
                min: $min,
                max: $max,
            },
        }
    };
    (@row $h:ident, $group:ident, boolean($field:ident, $name:literal, $vr:literal, $description:literal)) => {
        $crate::parameters::Parameter {
            name: $name,
            value_reference: $vr,
            description: $description,
            kind: $crate::parameters::ParameterKind::Boolean {
                get: |host: &$h| host.settings().$group.$field,
                set: |host: &mut $h, value: bool| host.settings_mut().$group.$field = value,
            },
        }
    };
}
pub(crate) use parameter_table;

/// One thing wrong with the settings: the FMU variable it concerns and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SettingsProblem {
    /// The FMU variable, as the model description spells it (`sample_time`).
    pub parameter: &'static str,
    /// What is wrong and which values are allowed.
    pub message: String,
}

impl fmt::Display for SettingsProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "parameter `{}`: {}", self.parameter, self.message)
    }
}

/// Settings the driver refuses: every problem found at once (each value out of its range, each conflict
/// between values), so that one correction fixes them all.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SettingsError {
    /// The problems, at least one, in the order of [`crate::all_parameters`] and then the conflicts between
    /// values.
    pub problems: Vec<SettingsProblem>,
}

impl SettingsError {
    /// An error with one problem.
    pub fn new(parameter: &'static str, message: impl Into<String>) -> Self {
        Self {
            problems: vec![SettingsProblem {
                parameter,
                message: message.into(),
            }],
        }
    }

    /// The FMU variables the problems name, in order (one entry per problem).
    pub fn parameters(&self) -> Vec<&'static str> {
        self.problems.iter().map(|p| p.parameter).collect()
    }
}

impl fmt::Display for SettingsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let [only] = self.problems.as_slice() {
            return write!(f, "{only}");
        }
        write!(f, "{} problems:", self.problems.len())?;
        for (index, problem) in self.problems.iter().enumerate() {
            let separator = if index == 0 { " " } else { "; " };
            write!(f, "{separator}{problem}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SettingsError {}
