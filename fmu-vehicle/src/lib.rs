//! `Vehicle.fmu`: the vehicle models of `vehicle-model` as an FMI 2.0 co-simulation slave: the physical
//! reference truck, or (parameter `model = simplified`) the simplified vehicle identified from it, read from a
//! model file (by default `resources/calibrated_model.json` of the FMU, the model `fmu-tools calibrate`
//! identifies from the 9 L, 40 t truck) and run at steps of at most 10 ms.
//!
//! This crate is only the variable table and a few lines of glue; every FMI function lives in `fmi-slave`.
//! The variable names are the FMU's public interface, wired by name in simulator rigs: keep them stable.

use std::path::{Path, PathBuf};

use fmi_slave::{
    variable, Accessor, DefaultExperiment, EnumItem, EnumType, InstanceContext, Log, ModelInfo,
    RangePolicy, SlaveModel, StepError, StepTiming, Variable,
};
use vehicle_ident::{model_file_path_or, IdentifiedModel, CALIBRATED_MODEL_FILE};
use vehicle_model::{
    ranges, EngineKind, ParamRange, ReferenceTruck, SimplifiedVehicle, TruckInputs, TruckOutputs,
    TruckParams,
};

/// The model file shipped in the FMU's `resources/` folder, used when `model_file` is empty: the model
/// `fmu-tools calibrate` identifies from the reference truck (9 L, 40 t). The folder also holds
/// `simplified_model.json`, the MPC's prediction model (`fmu-tools identify`), which Driver.fmu ships.
pub const SHIPPED_MODEL_FILE: &str = CALIBRATED_MODEL_FILE;

/// `model`: which vehicle model runs (the FMU enumeration values).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(i32)]
pub enum ModelKind {
    /// The physical reference truck.
    Reference = 1,
    /// The identified simplified vehicle (thesis 3.1.3).
    Simplified = 2,
}

/// What the vehicle FMU saves in an FMU state: everything the master set and the plant's running state. The
/// outputs are not saved: they follow from the plant, and are recomputed from it when the state is restored.
#[derive(serde::Serialize, serde::Deserialize)]
struct VehicleState {
    params: TruckParams,
    model_kind: i32,
    model_file: String,
    inputs: TruckInputs,
    plant: PlantState,
    stop_fault: StopFault,
}

#[derive(serde::Serialize, serde::Deserialize)]
enum PlantState {
    Reference(vehicle_model::TruckState),
    // Boxed: it carries the identified model; a state is built rarely, so the indirection costs nothing.
    Simplified(Box<vehicle_model::SimplifiedState>),
}

/// Fault injection for masters' error handling: the FMU ends the run itself at a given time, with
/// `fmi2Discard` (the simulation is over) or `fmi2Error` (the model failed).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct StopFault {
    /// When [s]; 0 = never.
    time_s: f64,
    /// 1 = discard, 2 = error.
    kind: i32,
}

/// The vehicle model that runs.
// One per instance, built once and never moved in the step loop: boxing the reference truck (its engine map
// tables make it large) would only add an indirection to its 1 ms step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
enum Plant {
    Reference(ReferenceTruck),
    Simplified(SimplifiedVehicle),
}

impl Plant {
    fn step(&mut self, inputs: &TruckInputs) {
        match self {
            Plant::Reference(truck) => truck.step(inputs),
            Plant::Simplified(vehicle) => vehicle.step(inputs),
        }
    }

    fn outputs(&self) -> TruckOutputs {
        match self {
            Plant::Reference(truck) => truck.outputs(),
            Plant::Simplified(vehicle) => vehicle.outputs(),
        }
    }

    fn time_s(&self) -> f64 {
        match self {
            Plant::Reference(truck) => truck.time_s(),
            Plant::Simplified(vehicle) => vehicle.time_s(),
        }
    }

    fn step_size_s(&self) -> f64 {
        match self {
            Plant::Reference(truck) => truck.params().internal_step_s,
            Plant::Simplified(vehicle) => vehicle.sample_time_s(),
        }
    }
}

/// The vehicle FMU's model: parameters as the master set them, the current inputs, and the vehicle built
/// from the parameters at the end of initialization.
pub struct Vehicle {
    params: TruckParams,
    model_kind: ModelKind,
    model_file: String,
    resource_dir: Option<PathBuf>,
    inputs: TruckInputs,
    plant: Plant,
    outputs: TruckOutputs,
    stop_fault: StopFault,
}

impl Vehicle {
    /// The reference truck being simulated, if that is the model in use.
    pub fn truck(&self) -> Option<&ReferenceTruck> {
        match &self.plant {
            Plant::Reference(truck) => Some(truck),
            Plant::Simplified(_) => None,
        }
    }

    /// The simplified vehicle being simulated, if that is the model in use.
    pub fn simplified(&self) -> Option<&SimplifiedVehicle> {
        match &self.plant {
            Plant::Reference(_) => None,
            Plant::Simplified(vehicle) => Some(vehicle),
        }
    }

    /// The model file the simplified vehicle reads: `model_file` as set (relative to the working directory),
    /// or the shipped file in the resources folder when it is empty.
    fn model_path(&self) -> Result<PathBuf, String> {
        model_file_path_or(&self.model_file, self.resource_dir.as_deref(), SHIPPED_MODEL_FILE).ok_or_else(|| {
            format!(
                "parameter `model` is simplified and `model_file` is empty, but the master gave no resources \
                 folder (fmuResourceLocation) to find the shipped {SHIPPED_MODEL_FILE} in: set `model_file`"
            )
        })
    }
}

/// Loads the simplified vehicle from `path`; the error names the path and the problem.
fn load_simplified(path: &Path) -> Result<SimplifiedVehicle, String> {
    IdentifiedModel::load(path)
        .and_then(|model| SimplifiedVehicle::with_step_at_most(model, vehicle_model::FINE_STEP_S))
        .map_err(|e| {
            format!(
                "parameter `model_file`: the model file {}: {e}",
                path.display()
            )
        })
}

/// `model`: which vehicle model runs.
pub static MODEL_TYPE: EnumType = EnumType {
    name: "VehicleModel",
    description: "Vehicle model that runs",
    items: &[
        EnumItem {
            name: "reference",
            value: ModelKind::Reference as i32,
            description: "The physical reference truck (engine map, AMT, launch clutch, road load)",
        },
        EnumItem {
            name: "simplified",
            value: ModelKind::Simplified as i32,
            description: "The simplified vehicle identified from the reference truck (thesis 3.1.3), from model_file",
        },
    ],
};

/// `fault_stop_kind`: how the FMU ends the run at `fault_stop_time`.
pub static STOP_KIND_TYPE: EnumType = EnumType {
    name: "StopFault",
    description: "How the vehicle ends the run itself at fault_stop_time",
    items: &[
        EnumItem {
            name: "discard",
            value: 1,
            description: "fmi2Discard with the terminated status: the FMU ends the simulation",
        },
        EnumItem {
            name: "error",
            value: 2,
            description: "fmi2Error: the model failed",
        },
    ],
};

fn model_kind_from(value: i32) -> ModelKind {
    // The layer has already refused values that are no item of MODEL_TYPE.
    if value == ModelKind::Simplified as i32 {
        ModelKind::Simplified
    } else {
        ModelKind::Reference
    }
}

/// `engine`: which engine the truck carries.
pub static ENGINE_TYPE: EnumType = EnumType {
    name: "Engine",
    description: "Engine of the reference truck",
    items: &[
        EnumItem {
            name: "dc09",
            value: EngineKind::Dc09 as i32,
            description: "9 L, 320 hp (239 kW) at 1900 rpm, 1600 Nm at 1050-1300 rpm, like the Scania DC09",
        },
        EnumItem {
            name: "dc16",
            value: EngineKind::Dc16 as i32,
            description: "16 L V8, 730 hp (537 kW) at 1900 rpm, 3500 Nm at 1000-1400 rpm, like the Scania DC16",
        },
    ],
};

fn engine_from(value: i32) -> EngineKind {
    // The layer has already refused values that are no item of ENGINE_TYPE.
    if value == EngineKind::Dc16 as i32 {
        EngineKind::Dc16
    } else {
        EngineKind::Dc09
    }
}

/// A Real input with its range and what happens outside it.
const fn real_input(
    get: fn(&Vehicle) -> f64,
    set: fn(&mut Vehicle, f64),
    start: f64,
    min: f64,
    max: f64,
    unit: &'static str,
    range: RangePolicy,
) -> Accessor<Vehicle> {
    Accessor::settable_real(get, set, start, Some(min), Some(max), unit, range)
}

const fn real_output(get: fn(&Vehicle) -> f64, unit: &'static str) -> Accessor<Vehicle> {
    Accessor::real_output(get, unit)
}

/// A Real parameter whose range, unit and start value come from `vehicle-model` (one source of truth);
/// out-of-range values are refused at set time and again by `TruckParams::validate` at initialization.
const fn parameter(
    get: fn(&Vehicle) -> f64,
    set: fn(&mut Vehicle, f64),
    start: f64,
    range: ParamRange,
) -> Accessor<Vehicle> {
    real_input(
        get,
        set,
        start,
        range.min,
        range.max,
        range.unit,
        RangePolicy::Refuse,
    )
}

/// The variable table: the one source of get/set, the XML and the GUID. Start values equal
/// `TruckParams::default()` (checked by a test), whose doc lines give each figure's source.
static VARIABLES: &[Variable<Vehicle>] = &[
    // Inputs.
    variable!("accelerator_pedal", 1, Input, Continuous,
        real_input(|m| m.inputs.accelerator_pedal_pct, |m, v| m.inputs.accelerator_pedal_pct = v,
            0.0, 0.0, 100.0, "%", RangePolicy::ClampAndWarnOnce),
        "Accelerator pedal position [%], 0 = released, 100 = floored (clamped into range, warned once)"),
    variable!("brake_pedal", 2, Input, Continuous,
        real_input(|m| m.inputs.brake_pedal_pct, |m, v| m.inputs.brake_pedal_pct = v,
            0.0, 0.0, 100.0, "%", RangePolicy::ClampAndWarnOnce),
        "Brake pedal position [%], 0-100; 100 % gives max_brake_deceleration (clamped into range, warned once)"),
    variable!("road_grade", 3, Input, Continuous,
        real_input(|m| m.inputs.road_grade, |m, v| m.inputs.road_grade = v,
            0.0, -0.5, 0.5, "1", RangePolicy::Refuse),
        "Road grade as a fraction, rise over run (0.05 = 5 % uphill), -0.5 to 0.5"),
    // Outputs.
    variable!("speed", 10, Output, Continuous, real_output(|m| m.outputs.speed_mps, "m/s").displayed_in("km/h"),
        "Vehicle speed [m/s], never negative"),
    variable!("acceleration", 11, Output, Continuous, real_output(|m| m.outputs.acceleration_mps2, "m/s2"),
        "Longitudinal acceleration [m/s2] over the last internal step"),
    variable!("distance", 12, Output, Continuous, real_output(|m| m.outputs.distance_m, "m"),
        "Distance travelled since the start [m]"),
    variable!("gear", 13, Output, Discrete,
        Accessor::integer_output(|m| m.outputs.gear),
        "Engaged gear: 0 = neutral (also while a shift's clutch is open), 1-12"),
    variable!("engine_speed", 14, Output, Continuous, real_output(|m| m.outputs.engine_speed_rpm, "rpm"),
        "Engine speed [rpm], never below idle"),
    variable!("shift_in_progress", 15, Output, Discrete,
        Accessor::Boolean { get: |m| m.outputs.shift_in_progress, set: None, start: None },
        "True while the clutch is open for a shift (or the gearbox is stuck in neutral): no traction"),
    variable!("engine_torque", 16, Output, Continuous, real_output(|m| m.outputs.engine_torque_nm, "N.m"),
        "Engine torque [N.m]; negative when the engine brakes (motoring)"),
    // Parameters.
    variable!("engine", 100, Parameter, Fixed,
        Accessor::Enumeration { get: |m| m.params.engine as i32, set: Some(|m, v| m.params.engine = engine_from(v)),
            start: Some(TruckParams::DEFAULT.engine as i32), declared_type: &ENGINE_TYPE },
        "Engine: dc09 (9 L, 320 hp, 1600 Nm) or dc16 (16 L, 730 hp, 3500 Nm)"),
    variable!("mass", 101, Parameter, Fixed,
        parameter(|m| m.params.mass_kg, |m, v| m.params.mass_kg = v, TruckParams::DEFAULT.mass_kg, ranges::MASS),
        "Gross combination mass [kg], 15 t (empty) to 40 t"),
    variable!("final_drive", 102, Parameter, Fixed,
        parameter(|m| m.params.final_drive, |m, v| m.params.final_drive = v, TruckParams::DEFAULT.final_drive, ranges::FINAL_DRIVE),
        "Final drive (axle) ratio"),
    variable!("tyre_radius", 103, Parameter, Fixed,
        parameter(|m| m.params.tyre_radius_m, |m, v| m.params.tyre_radius_m = v, TruckParams::DEFAULT.tyre_radius_m, ranges::TYRE_RADIUS),
        "Dynamic tyre radius [m]"),
    variable!("drag_area", 104, Parameter, Fixed,
        parameter(|m| m.params.drag_area_m2, |m, v| m.params.drag_area_m2 = v, TruckParams::DEFAULT.drag_area_m2, ranges::DRAG_AREA),
        "Air drag area Cd x A [m2]"),
    variable!("rolling_resistance", 105, Parameter, Fixed,
        parameter(|m| m.params.rolling_resistance, |m, v| m.params.rolling_resistance = v, TruckParams::DEFAULT.rolling_resistance, ranges::ROLLING_RESISTANCE),
        "Rolling resistance coefficient"),
    variable!("driveline_efficiency", 106, Parameter, Fixed,
        parameter(|m| m.params.driveline_efficiency, |m, v| m.params.driveline_efficiency = v, TruckParams::DEFAULT.driveline_efficiency, ranges::DRIVELINE_EFFICIENCY),
        "Driveline efficiency from engine to wheels"),
    variable!("upshift_engine_speed", 107, Parameter, Fixed,
        parameter(|m| m.params.upshift_engine_speed_rpm, |m, v| m.params.upshift_engine_speed_rpm = v, TruckParams::DEFAULT.upshift_engine_speed_rpm, ranges::UPSHIFT_ENGINE_SPEED),
        "Engine speed above which the gear selector shifts up [rpm]"),
    variable!("downshift_engine_speed", 108, Parameter, Fixed,
        parameter(|m| m.params.downshift_engine_speed_rpm, |m, v| m.params.downshift_engine_speed_rpm = v, TruckParams::DEFAULT.downshift_engine_speed_rpm, ranges::DOWNSHIFT_ENGINE_SPEED),
        "Engine speed below which the gear selector shifts down [rpm], below upshift_engine_speed"),
    variable!("clutch_time", 109, Parameter, Fixed,
        parameter(|m| m.params.clutch_time_s, |m, v| m.params.clutch_time_s = v, TruckParams::DEFAULT.clutch_time_s, ranges::CLUTCH_TIME),
        "Traction interruption of one shift [s]"),
    variable!("shift_lockout_time", 110, Parameter, Fixed,
        parameter(|m| m.params.shift_lockout_s, |m, v| m.params.shift_lockout_s = v, TruckParams::DEFAULT.shift_lockout_s, ranges::SHIFT_LOCKOUT_TIME),
        "Time after a shift before the next may start [s]"),
    variable!("torque_time_constant", 111, Parameter, Fixed,
        parameter(|m| m.params.torque_time_constant_s, |m, v| m.params.torque_time_constant_s = v, TruckParams::DEFAULT.torque_time_constant_s, ranges::TORQUE_TIME_CONSTANT),
        "Time constant of the engine torque build-up (first-order lag) [s]"),
    variable!("internal_step", 112, Parameter, Fixed,
        parameter(|m| m.params.internal_step_s, |m, v| m.params.internal_step_s = v, TruckParams::DEFAULT.internal_step_s, ranges::INTERNAL_STEP),
        "Fixed internal step of the physics [s]; any communication step works"),
    variable!("fault_neutral_start_time", 113, Parameter, Fixed,
        parameter(|m| m.params.fault_neutral_start_s, |m, v| m.params.fault_neutral_start_s = v, TruckParams::DEFAULT.fault_neutral_start_s, ranges::FAULT_NEUTRAL_START_TIME),
        "Fault injection: time at which the gearbox fails a shift and stays in neutral [s]"),
    variable!("fault_neutral_duration", 114, Parameter, Fixed,
        parameter(|m| m.params.fault_neutral_duration_s, |m, v| m.params.fault_neutral_duration_s = v, TruckParams::DEFAULT.fault_neutral_duration_s, ranges::FAULT_NEUTRAL_DURATION),
        "Fault injection: how long the gearbox stays stuck in neutral [s]; 0 = no fault"),
    variable!("idle_speed", 115, Parameter, Fixed,
        parameter(|m| m.params.idle_speed_rpm, |m, v| m.params.idle_speed_rpm = v, TruckParams::DEFAULT.idle_speed_rpm, ranges::IDLE_SPEED),
        "Engine idle speed [rpm]"),
    variable!("launch_engine_speed", 116, Parameter, Fixed,
        parameter(|m| m.params.launch_engine_speed_rpm, |m, v| m.params.launch_engine_speed_rpm = v, TruckParams::DEFAULT.launch_engine_speed_rpm, ranges::LAUNCH_ENGINE_SPEED),
        "Highest engine speed the launch clutch holds while slipping at full pedal [rpm]"),
    variable!("start_gear", 117, Parameter, Fixed,
        Accessor::Integer { get: |m| m.params.start_gear, set: Some(|m, v| m.params.start_gear = v),
            start: Some(TruckParams::DEFAULT.start_gear),
            min: Some(ranges::START_GEAR.min as i32), max: Some(ranges::START_GEAR.max as i32), range: RangePolicy::Refuse },
        "Gear the truck pulls away in, also the lowest the selector uses"),
    variable!("max_brake_deceleration", 118, Parameter, Fixed,
        parameter(|m| m.params.max_brake_deceleration_mps2, |m, v| m.params.max_brake_deceleration_mps2 = v, TruckParams::DEFAULT.max_brake_deceleration_mps2, ranges::MAX_BRAKE_DECELERATION),
        "Service-brake deceleration at 100 % brake pedal [m/s2]"),
    variable!("air_density", 119, Parameter, Fixed,
        parameter(|m| m.params.air_density_kg_m3, |m, v| m.params.air_density_kg_m3 = v, TruckParams::DEFAULT.air_density_kg_m3, ranges::AIR_DENSITY),
        "Air density [kg/m3]"),
    variable!("model", 120, Parameter, Fixed,
        Accessor::Enumeration { get: |m| m.model_kind as i32, set: Some(|m, v| m.model_kind = model_kind_from(v)),
            start: Some(ModelKind::Reference as i32), declared_type: &MODEL_TYPE },
        "Vehicle model: reference (the physical truck) or simplified (the identified linear model of model_file)"),
    variable!("model_file", 121, Parameter, Fixed,
        Accessor::String { get: |m| m.model_file.as_str(), set: Some(|m, v| m.model_file = v.to_string()), start: Some("") },
        "Model file (JSON) of the simplified vehicle; empty = the one shipped in resources/ (calibrated from the 9 L, 40 t truck), run at 10 ms steps"),
    variable!("fault_stop_time", 122, Parameter, Fixed,
        Accessor::settable_real(|m| m.stop_fault.time_s, |m, v| m.stop_fault.time_s = v, 0.0, Some(0.0), Some(1e9), "s", RangePolicy::Refuse),
        "Fault injection: time at which the FMU ends the run itself, as fault_stop_kind says [s]; 0 = never"),
    variable!("fault_stop_kind", 123, Parameter, Fixed,
        Accessor::Enumeration { get: |m| m.stop_fault.kind, set: Some(|m, v| m.stop_fault.kind = v), start: Some(1), declared_type: &STOP_KIND_TYPE },
        "How the FMU ends the run at fault_stop_time: discard (fmi2Discard, terminated) or error (fmi2Error)"),
    // Integer twins of the enumerations (value reference + 1000), for masters that skip Enumeration variables.
    variable!("engine_item", 1100, Parameter, Fixed,
        Accessor::integer_twin(|m| m.params.engine as i32, |m, v| m.params.engine = engine_from(v),
            TruckParams::DEFAULT.engine as i32, &ENGINE_TYPE),
        "engine as an Integer, for masters without enumerations (libcosim, Ecos): 1 = dc09, 2 = dc16"),
    variable!("model_item", 1120, Parameter, Fixed,
        Accessor::integer_twin(|m| m.model_kind as i32, |m, v| m.model_kind = model_kind_from(v),
            ModelKind::Reference as i32, &MODEL_TYPE),
        "model as an Integer, for masters without enumerations (libcosim, Ecos): 1 = reference, 2 = simplified"),
    variable!("fault_stop_kind_item", 1123, Parameter, Fixed,
        Accessor::integer_twin(|m| m.stop_fault.kind, |m, v| m.stop_fault.kind = v, 1, &STOP_KIND_TYPE),
        "fault_stop_kind as an Integer, for masters without enumerations (libcosim, Ecos): 1 = discard, 2 = error"),
];

impl SlaveModel for Vehicle {
    const INFO: ModelInfo = ModelInfo {
        model_name: "Vehicle",
        model_identifier: "Vehicle",
        description: "Reference truck: longitudinal physics of a 4x2 tractor with semi-trailer (9 L or 16 L engine, \
            12-speed AMT, 15-40 t), or (model = simplified) the linear model identified from it",
        author: "fmu-driver-truck project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 600.0,
            step_size_s: 0.01,
        },
        enum_types: &[&ENGINE_TYPE, &MODEL_TYPE, &STOP_KIND_TYPE],
    };
    const TIMING: StepTiming = StepTiming::CompleteSteps;

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn instantiate(context: &InstanceContext) -> Result<Self, String> {
        let params = TruckParams::default();
        let truck = ReferenceTruck::new(params.clone()).map_err(|e| {
            format!(
                "the default parameters are invalid: `{}`: {}",
                e.parameter, e.message
            )
        })?;
        let outputs = truck.outputs();
        Ok(Vehicle {
            params,
            model_kind: ModelKind::Reference,
            model_file: String::new(),
            resource_dir: context.resource_dir.clone(),
            inputs: TruckInputs {
                accelerator_pedal_pct: 0.0,
                brake_pedal_pct: 0.0,
                road_grade: 0.0,
            },
            plant: Plant::Reference(truck),
            outputs,
            stop_fault: StopFault {
                time_s: 0.0,
                kind: 1,
            },
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        // The truck parameters are checked for either model, so a scenario that switches the model by one
        // parameter is refused or accepted alike.
        let truck = ReferenceTruck::new(self.params.clone())
            .map_err(|e| format!("parameter `{}`: {}", e.parameter, e.message))?;
        self.plant = match self.model_kind {
            ModelKind::Reference => Plant::Reference(truck),
            ModelKind::Simplified => Plant::Simplified(load_simplified(&self.model_path()?)?),
        };
        self.outputs = self.plant.outputs();
        Ok(())
    }

    fn step_size_s(&self) -> f64 {
        self.plant.step_size_s()
    }

    const SUPPORTS_FMU_STATE: bool = true;

    fn save_state(&self, out: &mut Vec<u8>) -> Result<(), String> {
        let state = VehicleState {
            params: self.params.clone(),
            model_kind: self.model_kind as i32,
            model_file: self.model_file.clone(),
            inputs: self.inputs,
            plant: match &self.plant {
                Plant::Reference(truck) => PlantState::Reference(truck.state()),
                Plant::Simplified(vehicle) => {
                    PlantState::Simplified(Box::new(vehicle.state_snapshot()))
                }
            },
            stop_fault: self.stop_fault,
        };
        let bytes = postcard::to_allocvec(&state)
            .map_err(|e| format!("cannot encode the vehicle state: {e}"))?;
        out.extend_from_slice(&bytes);
        Ok(())
    }

    fn load_state(&mut self, bytes: &[u8]) -> Result<(), String> {
        let state: VehicleState = postcard::from_bytes(bytes)
            .map_err(|e| format!("the vehicle state does not decode: {e}"))?;
        // Everything is rebuilt first and assigned last, so a state that fails leaves the model as it was. The
        // plant checks its own state; the values the master set are checked against the variable table by the
        // layer once this returns.
        let plant = match state.plant {
            PlantState::Reference(truck) => {
                Plant::Reference(ReferenceTruck::with_state(state.params.clone(), truck)?)
            }
            PlantState::Simplified(vehicle) => {
                Plant::Simplified(SimplifiedVehicle::with_state(*vehicle).map_err(|e| {
                    format!("the state's simplified model: `{}`: {}", e.field, e.message)
                })?)
            }
        };
        if ![ModelKind::Reference as i32, ModelKind::Simplified as i32].contains(&state.model_kind)
        {
            return Err(format!(
                "model {} in the state is no model",
                state.model_kind
            ));
        }
        self.params = state.params;
        self.model_kind = model_kind_from(state.model_kind);
        self.model_file = state.model_file;
        self.inputs = state.inputs;
        self.outputs = plant.outputs();
        self.plant = plant;
        self.stop_fault = state.stop_fault;
        Ok(())
    }

    fn step(&mut self, log: &Log<'_>) -> Result<(), StepError> {
        let fault = self.stop_fault;
        if fault.time_s > 0.0 && self.plant.time_s() >= fault.time_s - 1e-9 {
            let message = format!(
                "fault injection: the vehicle ends the run at {} s (fault_stop_time)",
                fault.time_s
            );
            return Err(if fault.kind == 2 {
                StepError::Error(message)
            } else {
                StepError::Discard(message)
            });
        }
        let gear_before = self.outputs.gear;
        self.plant.step(&self.inputs);
        self.outputs = self.plant.outputs();
        if self.outputs.gear != gear_before {
            // The layer puts the simulation time in front.
            let gear_after = self.outputs.gear;
            log.event(|| format!("gear {gear_before} -> {gear_after}"));
        }
        if !self.outputs.speed_mps.is_finite() {
            return Err(StepError::Error(format!(
                "the vehicle's speed became {} (inputs {:?})",
                self.outputs.speed_mps, self.inputs
            )));
        }
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(Vehicle);

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_slave::Causality;

    fn start_of(name: &str) -> f64 {
        let variable = VARIABLES
            .iter()
            .find(|v| v.name == name)
            .expect("variable exists");
        match variable.access {
            Accessor::Real { start: Some(s), .. } => s,
            Accessor::Enumeration { start: Some(s), .. }
            | Accessor::Integer { start: Some(s), .. } => f64::from(s),
            _ => panic!("{name} has no start value"),
        }
    }

    #[test]
    fn the_variable_table_follows_the_fmi_rules() {
        fmi_slave::check_table(VARIABLES).expect("valid table");
    }

    #[test]
    fn every_range_of_the_model_is_a_parameter_of_the_table() {
        for range in ranges::ALL {
            let variable = VARIABLES
                .iter()
                .find(|v| v.name == range.parameter)
                .unwrap_or_else(|| {
                    panic!(
                        "`{}` has a range in vehicle-model but no variable",
                        range.parameter
                    )
                });
            assert_eq!(variable.causality, Causality::Parameter);
        }
    }

    #[test]
    fn the_default_parameters_are_valid() {
        TruckParams::DEFAULT.validate().expect("valid defaults");
        assert_eq!(start_of("mass"), TruckParams::DEFAULT.mass_kg);
    }

    #[test]
    fn every_parameter_is_in_the_table() {
        let parameters = VARIABLES
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .count();
        assert_eq!(
            parameters,
            ranges::ALL.len() + 5 + 3,
            "every range plus the engine, the model and its file, the stop fault's time and kind, and the \
             Integer twins of the three enumerations"
        );
        for twin in ["engine_item", "model_item", "fault_stop_kind_item"] {
            assert!(VARIABLES.iter().any(|v| v.name == twin), "{twin}");
        }
    }

    fn instance(resource_dir: Option<PathBuf>) -> Vehicle {
        Vehicle::instantiate(&InstanceContext {
            instance_name: "test".into(),
            resource_dir,
        })
        .expect("instantiates")
    }

    fn shipped_resources() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("resources")
    }

    #[test]
    fn the_shipped_model_file_loads_from_the_resources_folder() {
        let mut vehicle = instance(Some(shipped_resources()));
        vehicle.model_kind = ModelKind::Simplified;
        let path = vehicle.model_path().expect("a path");
        let simplified = load_simplified(&path).expect("the shipped model loads");
        assert!(simplified.sample_time_s() > 0.0);
    }

    #[test]
    fn a_missing_model_file_is_an_error_naming_the_path() {
        let mut vehicle = instance(Some(shipped_resources()));
        vehicle.model_kind = ModelKind::Simplified;
        vehicle.model_file = "/nonexistent/model.json".into();
        let error = load_simplified(&vehicle.model_path().unwrap()).unwrap_err();
        assert!(error.contains("/nonexistent/model.json"), "{error}");
        assert!(error.contains("model_file"), "{error}");
    }

    #[test]
    fn a_malformed_model_file_is_an_error_naming_the_field() {
        let dir = std::env::temp_dir().join(format!("fmu-vehicle-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bad.json");
        let text = std::fs::read_to_string(shipped_resources().join(SHIPPED_MODEL_FILE)).unwrap();
        let bad = text.replacen("\"sample_time_s\": ", "\"sample_time_s\": -", 1);
        std::fs::write(&path, bad).unwrap();
        let error = load_simplified(&path).unwrap_err();
        std::fs::remove_dir_all(&dir).ok();
        assert!(error.contains("sample_time_s"), "{error}");
        assert!(error.contains("bad.json"), "{error}");
    }

    #[test]
    fn without_a_resources_folder_the_shipped_model_cannot_be_found() {
        let mut vehicle = instance(None);
        vehicle.model_kind = ModelKind::Simplified;
        assert!(vehicle.model_path().unwrap_err().contains("model_file"));
    }
}
