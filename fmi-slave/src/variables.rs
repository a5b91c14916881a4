//! The variable table: one row per FMU variable, the single source of truth for get/set dispatch, set
//! permissions, range checks, the `modelDescription.xml` and the GUID.

/// FMI 2.0 causality of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the master before initialization (and during simulation when tunable).
    Parameter,
    /// Computed from parameters during initialization; read-only.
    CalculatedParameter,
    /// Set by the master at communication points.
    Input,
    /// Computed by the model; read-only.
    Output,
    /// Internal value exposed for inspection; read-only.
    Local,
}

impl Causality {
    /// The spelling in `modelDescription.xml` (the schema's).
    pub fn as_xml(self) -> &'static str {
        fmi_schema::Causality::from(self).as_str()
    }
}

/// A table's causalities are the schema's less `independent` (the layer has no independent variable).
impl From<Causality> for fmi_schema::Causality {
    fn from(causality: Causality) -> Self {
        match causality {
            Causality::Parameter => Self::Parameter,
            Causality::CalculatedParameter => Self::CalculatedParameter,
            Causality::Input => Self::Input,
            Causality::Output => Self::Output,
            Causality::Local => Self::Local,
        }
    }
}

/// FMI 2.0 variability of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Fixed after initialization.
    Fixed,
    /// May be changed by the master between steps (parameters only).
    Tunable,
    /// Changes only at communication points / events (Integer, Boolean, Enumeration signals).
    Discrete,
    /// Changes continuously (Real signals).
    Continuous,
}

impl Variability {
    /// The spelling in `modelDescription.xml` (the schema's).
    pub fn as_xml(self) -> &'static str {
        fmi_schema::Variability::from(self).as_str()
    }
}

/// A table's variabilities are the schema's less `constant` (a table has no constants).
impl From<Variability> for fmi_schema::Variability {
    fn from(variability: Variability) -> Self {
        match variability {
            Variability::Fixed => Self::Fixed,
            Variability::Tunable => Self::Tunable,
            Variability::Discrete => Self::Discrete,
            Variability::Continuous => Self::Continuous,
        }
    }
}

/// One item of an enumeration type.
#[derive(Debug, Clone, Copy)]
pub struct EnumItem {
    /// Item name as a master shows it (`dc09`).
    pub name: &'static str,
    /// Integer value exchanged through `fmi2GetInteger`/`fmi2SetInteger`.
    pub value: i32,
    /// What the item means.
    pub description: &'static str,
}

/// An enumeration type, rendered under `<TypeDefinitions>`.
#[derive(Debug)]
pub struct EnumType {
    /// Type name referenced by `declaredType`.
    pub name: &'static str,
    /// What the type selects.
    pub description: &'static str,
    /// The allowed values.
    pub items: &'static [EnumItem],
}

impl EnumType {
    /// The item with this value, if any.
    pub fn item(&self, value: i32) -> Option<&EnumItem> {
        self.items.iter().find(|item| item.value == value)
    }
}

/// What the layer does with a Real or Integer value outside `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RangePolicy {
    /// Refuse the value with `fmi2Error` naming the variable and its range (parameters).
    Refuse,
    /// Clamp into range, answer `fmi2Warning` and log one warning per instance and variable (inputs a master
    /// may overshoot, such as pedals).
    ClampAndWarnOnce,
}

/// How a variable is read and written, with its type. Accessors are plain function pointers so that the
/// table can be a `static`.
pub enum Accessor<M> {
    /// A Real variable.
    Real {
        /// Reads the value.
        get: fn(&M) -> f64,
        /// Writes the value (`None` for read-only variables).
        set: Option<fn(&mut M, f64)>,
        /// Start value written to the XML (required for inputs and parameters).
        start: Option<f64>,
        /// Smallest allowed value.
        min: Option<f64>,
        /// Largest allowed value.
        max: Option<f64>,
        /// Unit name, declared under `<UnitDefinitions>`.
        unit: Option<&'static str>,
        /// The display unit tools show the value in (one of the unit's display units), if any.
        display_unit: Option<&'static str>,
        /// What to do with values outside `[min, max]`.
        range: RangePolicy,
    },
    /// An Integer variable.
    Integer {
        /// Reads the value.
        get: fn(&M) -> i32,
        /// Writes the value (`None` for read-only variables).
        set: Option<fn(&mut M, i32)>,
        /// Start value written to the XML.
        start: Option<i32>,
        /// Smallest allowed value.
        min: Option<i32>,
        /// Largest allowed value.
        max: Option<i32>,
        /// What to do with values outside `[min, max]`.
        range: RangePolicy,
    },
    /// A Boolean variable.
    Boolean {
        /// Reads the value.
        get: fn(&M) -> bool,
        /// Writes the value (`None` for read-only variables).
        set: Option<fn(&mut M, bool)>,
        /// Start value written to the XML.
        start: Option<bool>,
    },
    /// A String variable.
    String {
        /// Reads the value.
        get: fn(&M) -> &str,
        /// Writes the value (`None` for read-only variables).
        set: Option<fn(&mut M, &str)>,
        /// Start value written to the XML.
        start: Option<&'static str>,
    },
    /// An Enumeration variable, exchanged through the Integer functions.
    Enumeration {
        /// Reads the value.
        get: fn(&M) -> i32,
        /// Writes the value (`None` for read-only variables).
        set: Option<fn(&mut M, i32)>,
        /// Start value written to the XML.
        start: Option<i32>,
        /// The enumeration type; values outside its items are refused.
        declared_type: &'static EnumType,
    },
}

impl<M> Accessor<M> {
    /// A settable Real (an input or a parameter): start value, optional range, unit and out-of-range policy.
    #[allow(clippy::too_many_arguments)]
    pub const fn settable_real(
        get: fn(&M) -> f64,
        set: fn(&mut M, f64),
        start: f64,
        min: Option<f64>,
        max: Option<f64>,
        unit: &'static str,
        range: RangePolicy,
    ) -> Self {
        Accessor::Real {
            get,
            set: Some(set),
            start: Some(start),
            min,
            max,
            unit: Some(unit),
            display_unit: None,
            range,
        }
    }

    /// The Integer twin of a settable Enumeration: the same getter, setter and start, declared as an Integer
    /// with `min`/`max` the smallest and largest item (values outside refused), for masters that skip
    /// Enumeration variables (libcosim and Ecos read only Real, Integer, Boolean and String). The twin has a
    /// value reference of its own, so no variable is an alias of another. The items must be consecutive
    /// numbers, so that `[min, max]` holds exactly the items (checked when the table is built, at compile
    /// time for a `static` table).
    pub const fn integer_twin(
        get: fn(&M) -> i32,
        set: fn(&mut M, i32),
        start: i32,
        declared_type: &'static EnumType,
    ) -> Self {
        let items = declared_type.items;
        assert!(!items.is_empty(), "an enumeration type needs items");
        let (mut min, mut max, mut index) = (items[0].value, items[0].value, 1);
        while index < items.len() {
            let value = items[index].value;
            if value < min {
                min = value;
            }
            if value > max {
                max = value;
            }
            index += 1;
        }
        assert!(
            (max - min) as usize + 1 == items.len(),
            "integer_twin: the enumeration's items must be consecutive numbers"
        );
        Accessor::Integer {
            get,
            set: Some(set),
            start: Some(start),
            min: Some(min),
            max: Some(max),
            range: RangePolicy::Refuse,
        }
    }

    /// A read-only Integer output (a gear, a counter).
    pub const fn integer_output(get: fn(&M) -> i32) -> Self {
        Accessor::Integer {
            get,
            set: None,
            start: None,
            min: None,
            max: None,
            range: RangePolicy::Refuse,
        }
    }

    /// A read-only Real output with its unit.
    pub const fn real_output(get: fn(&M) -> f64, unit: &'static str) -> Self {
        Accessor::Real {
            get,
            set: None,
            start: None,
            min: None,
            max: None,
            unit: Some(unit),
            display_unit: None,
            range: RangePolicy::Refuse,
        }
    }

    /// This Real shown in `display_unit` by tools that honour display units (`km/h` for a speed in `m/s`);
    /// `check_table` refuses a display unit its unit does not list. Only Reals have display units: on
    /// another type it does not compile in a `static` table (the panic is evaluated at compile time).
    pub const fn displayed_in(self, display_unit: &'static str) -> Self {
        match self {
            Accessor::Real {
                get,
                set,
                start,
                min,
                max,
                unit,
                display_unit: _,
                range,
            } => Accessor::Real {
                get,
                set,
                start,
                min,
                max,
                unit,
                display_unit: Some(display_unit),
                range,
            },
            _ => panic!("only a Real variable has a display unit"),
        }
    }
}

/// One row of a variable table:
/// `variable!("speed", 10, Output, Continuous, Accessor::real_output(|m| m.speed, "m/s"), "Speed [m/s]")`.
#[macro_export]
macro_rules! variable {
    ($name:literal, $vr:literal, $causality:ident, $variability:ident, $access:expr, $description:literal) => {
        $crate::Variable {
            name: $name,
            value_reference: $vr,
            description: $description,
            causality: $crate::Causality::$causality,
            variability: $crate::Variability::$variability,
            access: $access,
        }
    };
}

/// The FMI base type a variable is exchanged as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BaseType {
    /// `fmi2GetReal`/`fmi2SetReal`.
    Real,
    /// `fmi2GetInteger`/`fmi2SetInteger` (also enumerations).
    Integer,
    /// `fmi2GetBoolean`/`fmi2SetBoolean`.
    Boolean,
    /// `fmi2GetString`/`fmi2SetString`.
    String,
}

impl BaseType {
    /// Name as the FMI standard spells it.
    pub fn name(self) -> &'static str {
        match self {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        }
    }
}

/// One row of an FMU's variable table.
pub struct Variable<M> {
    /// Public name, wired by simulator teams: keep it stable.
    pub name: &'static str,
    /// Value reference; unique across all types of one FMU.
    pub value_reference: u32,
    /// What the variable is for, with its unit and source where it has one.
    pub description: &'static str,
    /// FMI causality.
    pub causality: Causality,
    /// FMI variability.
    pub variability: Variability,
    /// Type, accessors, start, range and unit.
    pub access: Accessor<M>,
}

impl<M> Variable<M> {
    /// The FMI base type of this variable.
    pub fn base_type(&self) -> BaseType {
        match self.access {
            Accessor::Real { .. } => BaseType::Real,
            Accessor::Integer { .. } | Accessor::Enumeration { .. } => BaseType::Integer,
            Accessor::Boolean { .. } => BaseType::Boolean,
            Accessor::String { .. } => BaseType::String,
        }
    }

    /// Whether the master may write this variable at all.
    pub fn is_settable(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }

    /// Whether the variable carries a start value in the XML (and `initial="exact"`).
    pub fn has_start(&self) -> bool {
        match &self.access {
            Accessor::Real { start, .. } => start.is_some(),
            Accessor::Integer { start, .. } => start.is_some(),
            Accessor::Boolean { start, .. } => start.is_some(),
            Accessor::String { start, .. } => start.is_some(),
            Accessor::Enumeration { start, .. } => start.is_some(),
        }
    }
}

/// A problem in a variable table, found by [`check_table`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableError(pub String);

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A Real's unit must be a known one, and its display unit one of that unit's.
fn check_units(
    name: &str,
    unit: Option<&str>,
    display_unit: Option<&str>,
) -> Result<(), TableError> {
    let definition = match unit {
        Some(unit) => Some(crate::units::find_unit(unit).ok_or_else(|| {
            TableError(format!(
                "`{name}`: unit `{unit}` is not in fmi_slave::units::KNOWN_UNITS"
            ))
        })?),
        None => None,
    };
    match (display_unit, definition) {
        (Some(display), Some(definition)) if !definition.has_display_unit(display) => {
            Err(TableError(format!(
                "`{name}`: display unit `{display}` is not a display unit of `{}` in \
                 fmi_slave::units::KNOWN_UNITS",
                definition.name
            )))
        }
        (Some(display), None) => Err(TableError(format!(
            "`{name}`: display unit `{display}` without a unit"
        ))),
        _ => Ok(()),
    }
}

/// A Real parameter as a model core declares it: its FMU name, start value, range and unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealParameter<'a> {
    /// The FMU variable name.
    pub name: &'a str,
    /// The model's default, the variable's start value.
    pub start: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// The unit the FMU declares.
    pub unit: &'a str,
}

/// Checks that the table's parameters are exactly `expected`, in order: Real variables with those start values,
/// ranges and units. A shim runs it in a unit test, so that its table cannot drift from its model core's
/// parameter table; the error names the first parameter that differs.
pub fn check_real_parameters<M>(
    variables: &[Variable<M>],
    expected: &[RealParameter<'_>],
) -> Result<(), TableError> {
    let parameters: Vec<&Variable<M>> = variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .collect();
    if parameters.len() != expected.len() {
        return Err(TableError(format!(
            "the table has {} parameters, the model {}",
            parameters.len(),
            expected.len()
        )));
    }
    for (variable, want) in parameters.iter().zip(expected) {
        let name = variable.name;
        if name != want.name {
            return Err(TableError(format!(
                "parameter `{name}` stands where the model has `{}`",
                want.name
            )));
        }
        let Accessor::Real {
            start,
            min,
            max,
            unit,
            ..
        } = variable.access
        else {
            return Err(TableError(format!("parameter `{name}` is not a Real")));
        };
        let declared = (start, min, max, unit);
        let model = (
            Some(want.start),
            Some(want.min),
            Some(want.max),
            Some(want.unit),
        );
        if declared != model {
            return Err(TableError(format!(
                "parameter `{name}`: the table declares (start, min, max, unit) {declared:?}, the model {model:?}"
            )));
        }
    }
    Ok(())
}

/// Checks the rules the FMI standard and this layer put on a table: unique names and value references,
/// settable variables have setters and start values, read-only ones have neither, start values within range.
/// The shims run it in a unit test; the layer runs it again at `fmi2Instantiate`.
pub fn check_table<M>(variables: &[Variable<M>]) -> Result<(), TableError> {
    for (index, variable) in variables.iter().enumerate() {
        let name = variable.name;
        for other in &variables[..index] {
            if other.name == name {
                return Err(TableError(format!("variable name `{name}` appears twice")));
            }
            if other.value_reference == variable.value_reference {
                return Err(TableError(format!(
                    "value reference {} is used by both `{}` and `{name}`",
                    variable.value_reference, other.name
                )));
            }
        }
        let has_setter = match &variable.access {
            Accessor::Real { set, .. } => set.is_some(),
            Accessor::Integer { set, .. } => set.is_some(),
            Accessor::Boolean { set, .. } => set.is_some(),
            Accessor::String { set, .. } => set.is_some(),
            Accessor::Enumeration { set, .. } => set.is_some(),
        };
        if variable.is_settable() != has_setter {
            return Err(TableError(format!(
                "`{name}`: a {} must {}have a setter",
                variable.causality.as_xml(),
                if variable.is_settable() { "" } else { "not " }
            )));
        }
        if variable.is_settable() != variable.has_start() {
            return Err(TableError(format!(
                "`{name}`: a {} must {}have a start value",
                variable.causality.as_xml(),
                if variable.is_settable() { "" } else { "not " }
            )));
        }
        if variable.variability == Variability::Tunable
            && variable.causality != Causality::Parameter
        {
            return Err(TableError(format!(
                "`{name}`: only parameters can be tunable"
            )));
        }
        if variable.variability == Variability::Continuous && variable.base_type() != BaseType::Real
        {
            return Err(TableError(format!(
                "`{name}`: only Real variables can be continuous"
            )));
        }
        if matches!(
            variable.causality,
            Causality::Parameter | Causality::CalculatedParameter
        ) && !matches!(
            variable.variability,
            Variability::Fixed | Variability::Tunable
        ) {
            return Err(TableError(format!(
                "`{name}`: a parameter must be fixed or tunable"
            )));
        }
        if let Accessor::Real {
            unit, display_unit, ..
        } = &variable.access
        {
            check_units(name, *unit, *display_unit)?;
        }
        match &variable.access {
            Accessor::Real {
                start, min, max, ..
            } => {
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo > hi {
                        return Err(TableError(format!("`{name}`: min {lo} > max {hi}")));
                    }
                }
                if let Some(s) = start {
                    if !s.is_finite()
                        || min.is_some_and(|lo| *s < lo)
                        || max.is_some_and(|hi| *s > hi)
                    {
                        return Err(TableError(format!("`{name}`: start {s} outside its range")));
                    }
                }
            }
            Accessor::Integer {
                start, min, max, ..
            } => {
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo > hi {
                        return Err(TableError(format!("`{name}`: min {lo} > max {hi}")));
                    }
                }
                if let Some(s) = start {
                    if min.is_some_and(|lo| *s < lo) || max.is_some_and(|hi| *s > hi) {
                        return Err(TableError(format!("`{name}`: start {s} outside its range")));
                    }
                }
            }
            Accessor::Enumeration {
                start,
                declared_type,
                ..
            } => {
                if let Some(s) = start {
                    if declared_type.item(*s).is_none() {
                        return Err(TableError(format!(
                            "`{name}`: start {s} is no item of {}",
                            declared_type.name
                        )));
                    }
                }
            }
            Accessor::Boolean { .. } | Accessor::String { .. } => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Model;

    fn speed(access: Accessor<Model>) -> [Variable<Model>; 1] {
        [Variable {
            name: "speed",
            value_reference: 1,
            description: "Speed",
            causality: Causality::Output,
            variability: Variability::Continuous,
            access,
        }]
    }

    fn mass_parameter(max_kg: f64) -> [Variable<Model>; 1] {
        [Variable {
            name: "mass",
            value_reference: 2,
            description: "Mass",
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            access: Accessor::settable_real(
                |_| 0.0,
                |_, _| {},
                1000.0,
                Some(1.0),
                Some(max_kg),
                "kg",
                RangePolicy::Refuse,
            ),
        }]
    }

    #[test]
    fn parameters_that_differ_from_the_model_are_named() {
        let model = [RealParameter {
            name: "mass",
            start: 1000.0,
            min: 1.0,
            max: 5000.0,
            unit: "kg",
        }];
        assert_eq!(
            check_real_parameters(&mass_parameter(5000.0), &model),
            Ok(())
        );
        let err = check_real_parameters(&mass_parameter(9000.0), &model).unwrap_err();
        assert!(
            err.0.starts_with("parameter `mass`: the table declares"),
            "{}",
            err.0
        );
        let err = check_real_parameters(&mass_parameter(5000.0), &[]).unwrap_err();
        assert_eq!(err.0, "the table has 1 parameters, the model 0");
    }

    static LEVELS: EnumType = EnumType {
        name: "Level",
        description: "A level",
        items: &[
            EnumItem {
                name: "low",
                value: 2,
                description: "Low",
            },
            EnumItem {
                name: "mid",
                value: 3,
                description: "Mid",
            },
            EnumItem {
                name: "high",
                value: 4,
                description: "High",
            },
        ],
    };

    #[test]
    fn an_integer_twin_takes_the_items_range_and_refuses_outside() {
        let twin: Accessor<Model> = Accessor::integer_twin(|_| 3, |_, _| {}, 3, &LEVELS);
        match twin {
            Accessor::Integer {
                start,
                min,
                max,
                range,
                set,
                ..
            } => {
                assert_eq!((start, min, max), (Some(3), Some(2), Some(4)));
                assert_eq!(range, RangePolicy::Refuse);
                assert!(set.is_some());
            }
            _ => panic!("an integer twin is an Integer"),
        }
    }

    #[test]
    #[should_panic(expected = "consecutive")]
    fn an_integer_twin_of_items_with_a_gap_is_refused() {
        static GAP: EnumType = EnumType {
            name: "Gap",
            description: "Items 1 and 3",
            items: &[
                EnumItem {
                    name: "one",
                    value: 1,
                    description: "One",
                },
                EnumItem {
                    name: "three",
                    value: 3,
                    description: "Three",
                },
            ],
        };
        let _twin: Accessor<Model> = Accessor::integer_twin(|_| 1, |_, _| {}, 1, &GAP);
    }

    #[test]
    fn a_unit_that_is_not_known_is_refused() {
        let table = speed(Accessor::real_output(|_| 0.0, "furlong/fortnight"));
        let err = check_table(&table).unwrap_err();
        assert_eq!(
            err.0,
            "`speed`: unit `furlong/fortnight` is not in fmi_slave::units::KNOWN_UNITS"
        );
    }

    #[test]
    fn a_display_unit_of_the_unit_is_accepted() {
        let table = speed(Accessor::real_output(|_| 0.0, "m/s").displayed_in("km/h"));
        assert_eq!(check_table(&table), Ok(()));
    }

    #[test]
    fn a_display_unit_the_unit_does_not_list_is_refused() {
        let table = speed(Accessor::real_output(|_| 0.0, "m").displayed_in("km/h"));
        let err = check_table(&table).unwrap_err();
        assert!(
            err.0
                .contains("display unit `km/h` is not a display unit of `m`"),
            "{err}"
        );
    }
}
