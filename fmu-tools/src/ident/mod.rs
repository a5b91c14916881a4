//! System identification of the simplified vehicle model from the reference truck (thesis chapter 3 and
//! Appendix A), the `fmu-tools identify` command.
//!
//! [`identify`] generates the data through the master from the reference truck FMU ([`data`]), fits the
//! thesis's time-varying model (eq. 3.2 with eq. 3.5's orders on first-gear data), the three-submodel approach
//! it rejected ([`submodels`]), the steps from the thesis's model to ours, and ours: every gear with the gas
//! scaled by the gear ratio, the road load as a constant and the engine drag as a gas offset, fitted on the
//! moving truck ([`vehicle`]). Every fit is MATLAB `compare`'s ([`fit`]) of a simulation, never a one-step
//! prediction. The shipped model file is ours.

pub mod cli;
pub mod data;
pub mod submodels;
pub mod vehicle;

use std::collections::BTreeMap;
use std::path::PathBuf;

use vehicle_ident::identified::{
    Driveline, GearScaling, IdentifiedModel, RecordedFit, RecordedValue,
};
use vehicle_model::GRS900_RATIOS;

use fmi_host::cosim::{parameter_value, CosimError, ParameterValue, ParticipantConfig};
use fmi_host::fmu::{FmuArchive, FmuError};
use fmi_host::model_description::{Causality, VariableType};

use data::{DataDesign, DataSets, Experiment, TruckRig};
use submodels::{SubmodelOrders, Submodels};
use vehicle::{GearData, OperatingPoint, Structure, TimeVaryingFit};
use vehicle_ident::arx::ArxOrders;
use vehicle_ident::fit::fit_percent;

/// Why an identification could not be done.
#[derive(Debug, thiserror::Error)]
pub enum IdentError {
    /// The FMU could not be opened or loaded.
    #[error(transparent)]
    Fmu(#[from] FmuError),
    /// The co-simulation could not be set up or run.
    #[error(transparent)]
    Cosim(#[from] CosimError),
    /// An experiment did not go as designed.
    #[error("{0}")]
    Design(String),
    /// A simulation ended early.
    #[error("{0}")]
    Simulation(String),
    /// The model orders do not make a model, or the data cannot give it.
    #[error(transparent)]
    Fit(#[from] vehicle_ident::IdentError),
    /// The data cannot give the model.
    #[error("identification data: {0}")]
    Data(String),
}

/// What `fmu-tools identify` does.
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifyOptions {
    /// The reference truck FMU.
    pub fmu: PathBuf,
    /// Its parameters (engine, mass, ...), set on every instance.
    pub parameters: Vec<(String, ParameterValue)>,
    /// Sample time of the data and the model [s]; default 0.1.
    pub sample_time_s: f64,
    /// Orders of our model (gas and brake); default na = 2, gas nb = 2 nk = 1, brake nb = 1 nk = 1.
    pub orders: ArxOrders,
    /// Orders of the thesis's model in the comparison; default eq. 3.5.
    pub thesis_orders: ArxOrders,
    /// Relative SVD tolerance of the minimal realisation; default sqrt(machine epsilon) as MATLAB `minreal`.
    pub reduction_tolerance: f64,
    /// The command line recorded in the model file's provenance.
    pub command: String,
}

/// Our default orders: the speed's integrator and the engine torque's lag (two poles), the gas through that
/// lag (two coefficients), the brake at once (one): the reference truck's physics, with no brake memory that
/// would make a standing truck roll off when the brake is let go.
pub fn default_orders() -> ArxOrders {
    ArxOrders {
        na: 2,
        nb: vec![2, 1],
        nk: vec![1, 1],
        offset: false,
    }
}

/// MATLAB `minreal`'s default tolerance, sqrt(eps).
pub const DEFAULT_REDUCTION_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;

impl IdentifyOptions {
    /// The defaults for `fmu`.
    pub fn new(fmu: PathBuf) -> Self {
        Self {
            fmu,
            parameters: Vec::new(),
            sample_time_s: 0.1,
            orders: default_orders(),
            thesis_orders: ArxOrders::thesis(),
            reduction_tolerance: DEFAULT_REDUCTION_TOLERANCE,
            command: "fmu-tools identify".into(),
        }
    }
}

/// One line of the comparison table.
#[derive(Debug, Clone, PartialEq)]
pub struct FitRow {
    /// The model.
    pub model: String,
    /// The data set and how it was simulated.
    pub data_set: String,
    /// Its fit [%] (`None`: undefined).
    pub fit_percent: Option<f64>,
    /// The thesis's figure for the same row, if it gives one [%].
    pub thesis_percent: Option<f64>,
}

/// What an identification gives.
#[derive(Debug, Clone)]
pub struct IdentificationReport {
    /// Our model, ready to write.
    pub model: IdentifiedModel,
    /// The comparison table.
    pub rows: Vec<FitRow>,
    /// The data sets, as recorded.
    pub data: DataSets,
    /// States of our model before and after the minimal realisation.
    pub states: (usize, usize),
    /// States of the thesis's model before and after the minimal realisation.
    pub thesis_states: (usize, usize),
}

/// rpm per rad/s.
const RPM_PER_RAD_PER_S: f64 = 30.0 / std::f64::consts::PI;

/// The value of the parameter `name` in the run; an error when the FMU has none.
fn required(participant: &ParticipantConfig, name: &str) -> Result<f64, IdentError> {
    parameter_value(participant, name).ok_or_else(|| {
        IdentError::Data(format!(
            "the FMU has no usable parameter `{name}`: is it the reference truck (Vehicle.fmu)?"
        ))
    })
}

/// The parameter `name` as a gear number of the GRS900 gearbox.
fn gear(participant: &ParticipantConfig, name: &str) -> Result<u8, IdentError> {
    let value = required(participant, name)?;
    u8::try_from(value as i64)
        .ok()
        .filter(|g| *g >= 1 && usize::from(*g) <= GRS900_RATIOS.len())
        .ok_or_else(|| IdentError::Data(format!("`{name}` = {value} is not a gear")))
}

/// The driveline of the truck as its parameters say, the GRS900 ratios of the reference truck and its lowest
/// gear as the identification gear (the thesis's "first gear": the gear the truck pulls away in).
fn driveline_of(participant: &ParticipantConfig) -> Result<(Driveline, f64), IdentError> {
    let lowest = gear(participant, "start_gear")?;
    let driveline = Driveline {
        gear_ratios: GRS900_RATIOS.to_vec(),
        identification_gear: lowest,
        identification_gear_ratio: GRS900_RATIOS[usize::from(lowest) - 1],
        final_drive: required(participant, "final_drive")?,
        tyre_radius_m: required(participant, "tyre_radius")?,
        idle_speed_rpm: required(participant, "idle_speed")?,
        lowest_gear: lowest,
        upshift_engine_speed_rpm: required(participant, "upshift_engine_speed")?,
        downshift_engine_speed_rpm: required(participant, "downshift_engine_speed")?,
        clutch_time_s: required(participant, "clutch_time")?,
        shift_lockout_s: required(participant, "shift_lockout_time")?,
    };
    // The brake column is a deceleration: a grade of 1 pulls back like 100 g / a_max per cent of brake.
    let grade_as_brake_pct =
        100.0 * vehicle_model::GRAVITY_MPS2 / required(participant, "max_brake_deceleration")?;
    Ok((driveline, grade_as_brake_pct))
}

/// Refuses data whose engine speed over vehicle speed does not match the assumed gear ratios (another
/// gearbox than the GRS900, or another final drive or tyre).
fn check_ratios(experiments: &[Experiment], driveline: &Driveline) -> Result<(), IdentError> {
    let per_mps = driveline.final_drive / driveline.tyre_radius_m * RPM_PER_RAD_PER_S;
    for e in experiments {
        for k in 0..e.len() {
            // Above 1000 rpm the launch clutch is locked in every gear.
            if e.gear[k] == 0 || e.speed_mps[k] < 1.0 || e.engine_speed_rpm[k] < 1000.0 {
                continue;
            }
            let ratio = e.engine_speed_rpm[k] / (e.speed_mps[k] * per_mps);
            let expected = driveline.gear_ratios[usize::from(e.gear[k]) - 1];
            if (ratio / expected - 1.0).abs() > 0.01 {
                return Err(IdentError::Data(format!(
                    "in `{}` at {:.1} s the engine turns {ratio:.3} times the gearbox output in gear {}, \
                     whose ratio is {expected}: the truck's gearbox, final drive or tyre differ from the model's",
                    e.name,
                    k as f64 * e.sample_time_s,
                    e.gear[k]
                )));
            }
        }
    }
    Ok(())
}

/// The value every parameter of the FMU has in the runs, for the provenance.
fn recorded_parameters(participant: &ParticipantConfig) -> BTreeMap<String, RecordedValue> {
    let description = participant.fmu.model_description();
    let mut out = BTreeMap::new();
    for variable in description.variables() {
        // `model` and `model_file` choose the vehicle model, they are no property of the truck (the data
        // always come from the reference truck).
        // `X_item` next to an Enumeration `X` is its Integer twin (for masters without enumerations): the same
        // setting, recorded once as `X`.
        let is_twin = variable.name.strip_suffix("_item").is_some_and(|base| {
            description
                .variable(base)
                .is_some_and(|v| v.variable_type() == VariableType::Enumeration)
        });
        if variable.causality != Causality::Parameter
            || variable.name == "model"
            || variable.name == "model_file"
            || is_twin
        {
            continue;
        }
        let set = participant
            .parameters
            .iter()
            .rev()
            .find(|(name, _)| *name == variable.name)
            .map(|(_, value)| value.clone());
        let value = match variable.variable_type() {
            VariableType::String => RecordedValue::Text(match set {
                Some(ParameterValue::Text(text)) => text,
                _ => variable.start_text().unwrap_or_default(),
            }),
            VariableType::Enumeration => {
                let number = parameter_value(participant, &variable.name);
                let item = description.enumeration_items(variable).and_then(|items| {
                    items
                        .iter()
                        .find(|i| Some(f64::from(i.value)) == number)
                        .map(|i| i.name.clone())
                });
                match (item, number) {
                    (Some(name), _) => RecordedValue::Text(name),
                    (None, Some(n)) => RecordedValue::Number(n),
                    (None, None) => continue,
                }
            }
            _ => match parameter_value(participant, &variable.name) {
                Some(n) => RecordedValue::Number(n),
                None => continue,
            },
        };
        out.insert(variable.name.clone(), value);
    }
    out
}

/// The fit of `model`'s simulated speed over `experiments` joined end to end.
fn concat_vehicle(
    model: &IdentifiedModel,
    experiments: &[Experiment],
) -> Result<Option<f64>, IdentError> {
    let mut measured = Vec::new();
    let mut simulated = Vec::new();
    for e in experiments {
        measured.extend_from_slice(&e.speed_mps);
        simulated.extend(vehicle::simulate_vehicle(model, e)?);
    }
    Ok(fit_percent(&measured, &simulated))
}

/// Names of the data sets in the table.
const FIRST_GEAR_STRETCHES: &str =
    "first-gear validation, lowest-gear stretches (as thesis Fig. 3.11)";
const FIRST_GEAR_CYCLES: &str = "first-gear validation cycles, from rest";
const ALL_GEARS: &str = "all-gears validation cycles, from rest";
const COMPARISON: &str = "comparison set (3 gears, thesis Fig. 3.13), from rest";

/// Runs the whole identification.
pub fn identify(options: &IdentifyOptions) -> Result<IdentificationReport, IdentError> {
    let fmu = FmuArchive::open(&options.fmu)?.load()?;
    let mut parameters = options.parameters.clone();
    // The data come from the reference truck, whatever the parameters say.
    if fmu.model_description().variable("model").is_some() {
        parameters.push(("model".into(), ParameterValue::Text("reference".into())));
    }
    let participant = ParticipantConfig {
        name: "vehicle".into(),
        fmu: fmu.clone(),
        step_s: options.sample_time_s,
        parameters: parameters.clone(),
    };
    let (driveline, grade_as_brake_pct) = driveline_of(&participant)?;
    let rig = TruckRig {
        fmu,
        parameters,
        sample_time_s: options.sample_time_s,
    };
    let sets = data::generate(&rig, &DataDesign::thesis_like())?;
    check_ratios(&sets.all_gears_estimation, &driveline)?;

    let fitting = Fitting {
        sets: &sets,
        driveline: &driveline,
        sample_time_s: options.sample_time_s,
        tolerance: options.reduction_tolerance,
        grade_as_brake_pct,
    };
    let mut rows = Vec::new();
    compare_submodels(&fitting, &mut rows)?;
    let ours = our_structure(options);
    let thesis_states = compare_steps_to_ours(&fitting, options, &ours, &mut rows)?;
    let fitted = fitting.fit(&ours)?;
    let model = shipped_model(&fitting, &fitted, &ours, &participant, options, &mut rows)?;
    Ok(IdentificationReport {
        states: (fitted.canonical_states, fitted.model.state_count()),
        thesis_states,
        model,
        rows,
        data: sets,
    })
}

/// What every fit of an identification shares: the data, the truck's driveline and the settings.
struct Fitting<'a> {
    sets: &'a DataSets,
    driveline: &'a Driveline,
    /// Sample time of the data and the model \[s\].
    sample_time_s: f64,
    /// Relative SVD tolerance of the minimal realisation.
    tolerance: f64,
    /// The brake column's equivalent of a grade of 1 \[%\].
    grade_as_brake_pct: f64,
}

impl Fitting<'_> {
    /// Fits the time-varying model of `structure` on the estimation data its gear data name.
    fn fit(&self, structure: &Structure) -> Result<TimeVaryingFit, IdentError> {
        let estimation = match structure.gear_data {
            GearData::FirstGear => &self.sets.first_gear_estimation,
            GearData::AllGears => &self.sets.all_gears_estimation,
        };
        vehicle::identify(
            estimation,
            structure,
            self.driveline,
            self.sample_time_s,
            self.tolerance,
            self.grade_as_brake_pct,
        )
    }
}

/// Adds a line to the comparison table.
fn push_row(
    rows: &mut Vec<FitRow>,
    model: &str,
    data_set: &str,
    fit: Option<f64>,
    thesis: Option<f64>,
) {
    rows.push(FitRow {
        model: model.to_string(),
        data_set: data_set.to_string(),
        fit_percent: fit,
        thesis_percent: thesis,
    });
}

/// Fits the three-submodel approach the thesis rejected (3.1.2) and adds its lines to the table.
fn compare_submodels(fitting: &Fitting<'_>, rows: &mut Vec<FitRow>) -> Result<(), IdentError> {
    let sets = fitting.sets;
    let submodels = Submodels::identify(
        &sets.engine_estimation,
        &sets.all_gears_estimation,
        &SubmodelOrders::chosen(),
        fitting.driveline,
        fitting.sample_time_s,
    )?;
    let name = "submodels (3.1.2): engine ARX + gearbox + axle-to-wheel";
    let (m, s) = submodels.compare_engine(&sets.engine_validation);
    push_row(
        rows,
        "submodels: engine ARX (gas -> engine speed, 10th gear, na 11, nb 13, nk 1)",
        "engine validation, engine speed",
        fit_percent(&m, &s),
        Some(50.99),
    );
    let (m, s) = submodels.compare_axle(&sets.all_gears_validation);
    push_row(
        rows,
        "submodels: axle-to-wheel ARX (gearbox speed, brake -> speed, na 4, nb 4)",
        "all-gears validation, recorded gearbox speed",
        fit_percent(&m, &s),
        Some(63.33),
    );
    let chain_fit = |set: &[Experiment]| {
        let mut measured = Vec::new();
        let mut simulated = Vec::new();
        for e in set {
            measured.extend_from_slice(&e.speed_mps);
            simulated.extend(submodels.simulate_chain(e));
        }
        fit_percent(&measured, &simulated)
    };
    push_row(
        rows,
        name,
        ALL_GEARS,
        chain_fit(&sets.all_gears_validation),
        None,
    );
    push_row(
        rows,
        name,
        COMPARISON,
        chain_fit(&sets.comparison),
        Some(5.12),
    );
    Ok(())
}

/// The structure of our model: every gear with the gas scaled by the gear ratio, the road load as a constant
/// and the engine drag as a gas offset, the air drag as an input, with the options' orders.
fn our_structure(options: &IdentifyOptions) -> Structure {
    Structure {
        orders: options.orders.clone(),
        gear_scaling: GearScaling::GasInput,
        gear_data: GearData::AllGears,
        operating_point: OperatingPoint::RoadLoadOffset,
        engine_drag: true,
        air_drag: true,
    }
}

/// The thesis's time-varying model, then one change at a time towards `ours`: (table name, structure, the
/// thesis's first-gear figure, the thesis's comparison figure).
fn steps_to_ours(
    options: &IdentifyOptions,
    ours: &Structure,
) -> Vec<(String, Structure, Option<f64>, Option<f64>)> {
    let thesis = Structure {
        orders: options.thesis_orders.clone(),
        ..Structure::thesis()
    };
    vec![
        (
            "thesis time-varying (eq. 3.2, first-gear data, means removed, eq. 3.5 orders)".into(),
            thesis.clone(),
            Some(48.46),
            Some(57.27),
        ),
        (
            "eq. 3.2 with data of all gears (normalised by the ratio)".into(),
            Structure {
                gear_data: GearData::AllGears,
                ..thesis.clone()
            },
            None,
            None,
        ),
        (
            "gas scaled by the gear ratio instead of the output (first-gear data)".into(),
            Structure {
                gear_scaling: GearScaling::GasInput,
                ..thesis.clone()
            },
            None,
            None,
        ),
        (
            "gas scaled, data of all gears".into(),
            Structure {
                gear_scaling: GearScaling::GasInput,
                gear_data: GearData::AllGears,
                ..thesis.clone()
            },
            None,
            None,
        ),
        (
            "gas scaled, all gears, road load: constant, engine drag as a gas offset, moving truck"
                .into(),
            Structure {
                orders: options.thesis_orders.clone(),
                air_drag: false,
                ..ours.clone()
            },
            None,
            None,
        ),
        (
            "the above and the air drag as a speed-squared input (eq. 3.5 orders)".into(),
            Structure {
                orders: options.thesis_orders.clone(),
                ..ours.clone()
            },
            None,
            None,
        ),
    ]
}

/// Fits each of [`steps_to_ours`] and adds its lines to the table (the thesis's model also on the lowest-gear
/// stretches, as its Fig. 3.11); gives the thesis model's states before and after the minimal realisation.
fn compare_steps_to_ours(
    fitting: &Fitting<'_>,
    options: &IdentifyOptions,
    ours: &Structure,
    rows: &mut Vec<FitRow>,
) -> Result<(usize, usize), IdentError> {
    let sets = fitting.sets;
    let mut thesis_states = (0, 0);
    for (index, (name, structure, first_gear_thesis, comparison_thesis)) in
        steps_to_ours(options, ours).iter().enumerate()
    {
        let fitted = fitting.fit(structure)?;
        if index == 0 {
            thesis_states = (fitted.canonical_states, fitted.model.state_count());
            let (m, s) = fitted.simulate_stretches(&sets.first_gear_validation, fitting.driveline);
            push_row(
                rows,
                name,
                FIRST_GEAR_STRETCHES,
                fit_percent(&m, &s),
                *first_gear_thesis,
            );
        }
        push_row(
            rows,
            name,
            FIRST_GEAR_CYCLES,
            concat_vehicle(&fitted.model, &sets.first_gear_validation)?,
            None,
        );
        push_row(
            rows,
            name,
            ALL_GEARS,
            concat_vehicle(&fitted.model, &sets.all_gears_validation)?,
            None,
        );
        push_row(
            rows,
            name,
            COMPARISON,
            concat_vehicle(&fitted.model, &sets.comparison)?,
            *comparison_thesis,
        );
    }
    Ok(thesis_states)
}

/// Our model as shipped, from its fit: its lines in the table, and its description and provenance (the
/// truck's parameters, the method, the fits).
fn shipped_model(
    fitting: &Fitting<'_>,
    fitted: &TimeVaryingFit,
    ours: &Structure,
    participant: &ParticipantConfig,
    options: &IdentifyOptions,
    rows: &mut Vec<FitRow>,
) -> Result<IdentifiedModel, IdentError> {
    let sets = fitting.sets;
    let mut model = fitted.model.clone();
    let name = "ours (shipped): the above with our orders (2 poles, gas 2, brake 1, delay 1)";
    let fits = [
        (
            FIRST_GEAR_CYCLES,
            concat_vehicle(&model, &sets.first_gear_validation)?,
        ),
        (
            ALL_GEARS,
            concat_vehicle(&model, &sets.all_gears_validation)?,
        ),
        (COMPARISON, concat_vehicle(&model, &sets.comparison)?),
    ];
    for (data_set, fit) in fits {
        push_row(rows, name, data_set, fit, None);
    }
    let truck_parameters = recorded_parameters(participant);
    let describe = |name: &str| match truck_parameters.get(name) {
        Some(RecordedValue::Text(text)) => text.clone(),
        Some(RecordedValue::Number(n)) => format!("{n}"),
        None => "?".into(),
    };
    model.description = format!(
        "Simplified vehicle (thesis 3.1.3) identified from the reference truck ({}, {} kg) at {} s",
        describe("engine"),
        describe("mass"),
        fitting.sample_time_s
    );
    model.provenance.command = options.command.clone();
    model.provenance.truck_parameters = truck_parameters;
    model.provenance.method = format!(
        "{}; {} states after the minimal realisation (of {}); data: {} estimation cycles up to gear {} \
         (gas stepped 1 % every 10 s until a shift, then brake steps to a stop)",
        ours.describe(),
        fitted.model.state_count(),
        fitted.canonical_states,
        sets.all_gears_estimation.len(),
        sets.all_gears_estimation.iter().map(Experiment::top_gear).max().unwrap_or(0),
    );
    model.provenance.fits = fits
        .iter()
        .filter_map(|(data_set, fit)| {
            fit.map(|f| RecordedFit {
                data_set: data_set.to_string(),
                fit_percent: (f * 100.0).round() / 100.0,
            })
        })
        .collect();
    Ok(model)
}

/// The comparison table as Markdown.
pub fn table_markdown(rows: &[FitRow]) -> String {
    let mut out = String::from("| model | data set | fit % | thesis % |\n|---|---|---:|---:|\n");
    // Below -1000 % a model has left the data's range altogether (it diverges): the digits say nothing more.
    let percent = |value: Option<f64>| match value {
        None => "-".to_string(),
        Some(v) if v < -1000.0 => "< -1000".to_string(),
        Some(v) => format!("{v:.2}"),
    };
    for row in rows {
        out.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            row.model,
            row.data_set,
            percent(row.fit_percent),
            percent(row.thesis_percent)
        ));
    }
    out
}
