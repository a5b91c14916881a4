//! The units a variable table may name: the one list, with each unit's definition in SI base units and the
//! display units a tool may show it in, for `<UnitDefinitions>`.

/// A unit and its definition in SI base units: `value_si = factor * value`.
#[derive(Debug, Clone, Copy)]
pub struct UnitDefinition {
    /// Name used in the `unit` attribute (`m/s`).
    pub name: &'static str,
    /// Exponent of kilogram.
    pub kg: i8,
    /// Exponent of metre.
    pub m: i8,
    /// Exponent of second.
    pub s: i8,
    /// Exponent of radian.
    pub rad: i8,
    /// Factor to the SI base unit.
    pub factor: f64,
    /// Units a tool may show a value of this unit in (a variable picks one with `displayUnit`).
    pub display_units: &'static [DisplayUnitDefinition],
}

/// A display unit of a [`UnitDefinition`]: `value_display = factor * value`.
#[derive(Debug, Clone, Copy)]
pub struct DisplayUnitDefinition {
    /// Name used in the `displayUnit` attribute (`km/h`).
    pub name: &'static str,
    /// Factor from the unit to the display unit.
    pub factor: f64,
}

const fn unit(name: &'static str, kg: i8, m: i8, s: i8, rad: i8, factor: f64) -> UnitDefinition {
    UnitDefinition {
        name,
        kg,
        m,
        s,
        rad,
        factor,
        display_units: &[],
    }
}

/// Every unit the FMUs of this project use. A table naming another unit fails `check_table`, so the XML
/// never references an undeclared unit.
pub const KNOWN_UNITS: &[UnitDefinition] = &[
    unit("m", 0, 1, 0, 0, 1.0),
    unit("s", 0, 0, 1, 0, 1.0),
    unit("kg", 1, 0, 0, 0, 1.0),
    unit("m2", 0, 2, 0, 0, 1.0),
    unit("kg/m3", 1, -3, 0, 0, 1.0),
    // Speeds are exchanged in m/s; people read them in km/h.
    UnitDefinition {
        display_units: &[DisplayUnitDefinition {
            name: "km/h",
            factor: 3.6,
        }],
        ..unit("m/s", 0, 1, -1, 0, 1.0)
    },
    // For FMUs that exchange speeds in km/h (a third-party interface the driver's calibration maps).
    unit("km/h", 0, 1, -1, 0, 1.0 / 3.6),
    unit("m/s2", 0, 1, -2, 0, 1.0),
    unit("N", 1, 1, -2, 0, 1.0),
    unit("N.m", 1, 2, -2, 0, 1.0),
    unit("W", 1, 2, -3, 0, 1.0),
    unit("kW", 1, 2, -3, 0, 1000.0),
    // Revolutions per minute as an angular velocity: 2 pi / 60 rad/s.
    unit("rpm", 0, 0, -1, 1, std::f64::consts::PI / 30.0),
    unit("rad/s", 0, 0, -1, 1, 1.0),
    // A pedal position in percent of its stroke, and what is made of it.
    unit("%", 0, 0, 0, 0, 0.01),
    unit("%/s", 0, 0, -1, 0, 0.01),
    // Controller gains from a speed error to a pedal: P per m/s, I per (m/s x s) = per m, D per m/s2.
    unit("%/(m/s)", 0, -1, 1, 0, 0.01),
    unit("%/m", 0, -1, 0, 0, 0.01),
    unit("%/(m/s2)", 0, -1, 2, 0, 0.01),
    // Gains from a speed error to an acceleration (P: m/s2 per m/s, I: m/s2 per m), and rates.
    unit("1/s", 0, 0, -1, 0, 1.0),
    unit("1/s2", 0, 0, -2, 0, 1.0),
    // A weight on a squared speed error integrated over time: per (m/s)2 s.
    unit("s/m2", 0, -2, 1, 0, 1.0),
    unit("1", 0, 0, 0, 0, 1.0),
];

/// The definition of `name`, if it is a known unit.
pub fn find_unit(name: &str) -> Option<&'static UnitDefinition> {
    KNOWN_UNITS.iter().find(|u| u.name == name)
}

impl UnitDefinition {
    /// Whether `name` is one of this unit's display units.
    pub fn has_display_unit(&self, name: &str) -> bool {
        self.display_units.iter().any(|d| d.name == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_names_are_unique() {
        for (i, unit) in KNOWN_UNITS.iter().enumerate() {
            assert!(
                KNOWN_UNITS[..i].iter().all(|u| u.name != unit.name),
                "{} twice",
                unit.name
            );
        }
    }

    #[test]
    fn km_per_h_is_a_display_unit_of_m_per_s_and_a_unit_of_its_own() {
        let kmh = find_unit("km/h").unwrap();
        assert_eq!((kmh.m, kmh.s, kmh.factor), (1, -1, 1.0 / 3.6));
        let speed = find_unit("m/s").unwrap();
        assert!(speed.has_display_unit("km/h"));
        assert_eq!(speed.display_units[0].factor, 3.6);
    }

    #[test]
    fn pid_gains_are_percent_per_speed_error_per_time_power() {
        // %/(m/s) x m/s = %, %/m x m/s x s = %, %/(m/s2) x m/s2 = %: each gain times its error is a pedal.
        for (gain, error_m, error_s) in [("%/(m/s)", 1, -1), ("%/m", 1, 0), ("%/(m/s2)", 1, -2)] {
            let unit = find_unit(gain).unwrap();
            assert_eq!((unit.m + error_m, unit.s + error_s), (0, 0), "{gain}");
            assert_eq!(unit.factor, find_unit("%").unwrap().factor, "{gain}");
        }
    }
}
