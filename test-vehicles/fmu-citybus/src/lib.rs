//! `CityBus.fmu`: the city bus of `foreign-vehicles` (18 t, 7.7 L diesel, six-speed torque-converter
//! automatic) as an FMI 2.0 co-simulation slave, a test vehicle for calibrating the driver (issue 13).
//!
//! This crate is only the variable table and a few lines of glue; every FMI function lives in `fmi-slave`.
//! Its inputs and outputs carry the names of this project's `Vehicle.fmu` (`accelerator_pedal`, `brake_pedal`
//! in %, `road_grade`; `speed` in m/s, `gear`, `engine_speed` in rpm). FMU state is not provided.

use fmi_slave::{
    variable, Accessor, DefaultExperiment, InstanceContext, Log, ModelInfo, RangePolicy,
    SlaveModel, StepError, StepTiming, Variable,
};
use foreign_vehicles::city_bus::ranges;
use foreign_vehicles::{CityBus, CityBusInputs, CityBusOutputs, CityBusParams, ParamRange};

/// The bus FMU's model: parameters as the master set them, the inputs in the FMU's units, and the bus built
/// from the parameters at the end of initialization.
pub struct CityBusFmu {
    params: CityBusParams,
    accelerator_pedal_pct: f64,
    brake_pedal_pct: f64,
    road_grade: f64,
    bus: CityBus,
    outputs: CityBusOutputs,
}

impl CityBusFmu {
    /// The bus being simulated.
    pub fn bus(&self) -> &CityBus {
        &self.bus
    }

    /// The inputs as the model takes them: pedals from percent to fractions.
    fn model_inputs(&self) -> CityBusInputs {
        CityBusInputs {
            accelerator: self.accelerator_pedal_pct / 100.0,
            brake: self.brake_pedal_pct / 100.0,
            road_grade: self.road_grade,
        }
    }
}

/// A percent pedal input, clamped into 0-100 with one warning.
const fn pedal(get: fn(&CityBusFmu) -> f64, set: fn(&mut CityBusFmu, f64)) -> Accessor<CityBusFmu> {
    Accessor::settable_real(
        get,
        set,
        0.0,
        Some(0.0),
        Some(100.0),
        "%",
        RangePolicy::ClampAndWarnOnce,
    )
}

/// A Real parameter whose range and unit come from `foreign-vehicles` (one source of truth); out-of-range
/// values are refused at set time and again by `CityBusParams::validate` at initialization.
const fn parameter(
    get: fn(&CityBusFmu) -> f64,
    set: fn(&mut CityBusFmu, f64),
    start: f64,
    range: ParamRange,
) -> Accessor<CityBusFmu> {
    Accessor::settable_real(
        get,
        set,
        start,
        Some(range.min),
        Some(range.max),
        range.unit,
        RangePolicy::Refuse,
    )
}

const fn output(get: fn(&CityBusFmu) -> f64, unit: &'static str) -> Accessor<CityBusFmu> {
    Accessor::real_output(get, unit)
}

const D: CityBusParams = CityBusParams::DEFAULT;

/// The variable table: the one source of get/set, the XML and the GUID. Start values equal
/// `CityBusParams::DEFAULT` (checked by a test), whose doc lines give each figure's source.
static VARIABLES: &[Variable<CityBusFmu>] = &[
    // Inputs.
    variable!("accelerator_pedal", 1, Input, Continuous,
        pedal(|m| m.accelerator_pedal_pct, |m, v| m.accelerator_pedal_pct = v),
        "Accelerator pedal position [%], 0 = released, 100 = floored (torque linear from engine braking to full load); values outside 0-100 are clamped (warned once)"),
    variable!("brake_pedal", 2, Input, Continuous,
        pedal(|m| m.brake_pedal_pct, |m, v| m.brake_pedal_pct = v),
        "Brake pedal position [%]; 100 % asks for max_brake_deceleration of service braking, built up through the air brake's lag brake_time_constant; values outside 0-100 are clamped (warned once)"),
    variable!("road_grade", 3, Input, Continuous,
        Accessor::settable_real(|m| m.road_grade, |m, v| m.road_grade = v, 0.0, Some(-0.5), Some(0.5), "1", RangePolicy::Refuse),
        "Road grade as a fraction, rise over run (0.05 = 5 % uphill), -0.5 to 0.5"),
    // Outputs.
    variable!("speed", 10, Output, Continuous, output(|m| m.outputs.speed_mps, "m/s"),
        "Vehicle speed [m/s], never negative"),
    variable!("acceleration", 11, Output, Continuous, output(|m| m.outputs.acceleration_mps2, "m/s2"),
        "Longitudinal acceleration [m/s2] over the last internal step"),
    variable!("distance", 12, Output, Continuous, output(|m| m.outputs.distance_m, "m"),
        "Distance travelled since the start [m]"),
    variable!("gear", 13, Output, Discrete,
        Accessor::integer_output(|m| m.outputs.gear),
        "Engaged gear, 1-6 (drive is always engaged: at rest the bus creeps in 1st unless braked); a powershift keeps traction and shows the old gear until it ends"),
    variable!("engine_speed", 14, Output, Continuous, output(|m| m.outputs.engine_speed_rpm, "rpm"),
        "Engine speed [rpm]; with the converter open it runs above the gearbox input (converter slip)"),
    variable!("shift_in_progress", 15, Output, Discrete,
        Accessor::Boolean { get: |m| m.outputs.shift_in_progress, set: None, start: None },
        "True while a powershift runs (the ratio moves from the old gear's to the new one's over shift_time, with traction)"),
    variable!("engine_torque", 16, Output, Continuous, output(|m| m.outputs.engine_torque_nm, "N.m"),
        "Engine torque at the crankshaft [N.m]; negative when the engine brakes"),
    variable!("converter_locked", 17, Output, Discrete,
        Accessor::Boolean { get: |m| m.outputs.converter_locked, set: None, start: None },
        "True while the torque converter's lock-up clutch is closed (2nd-6th gear above a turbine speed of about 900 rpm): engine speed follows the wheels"),
    // Parameters.
    variable!("mass", 100, Parameter, Fixed,
        parameter(|m| m.params.mass_kg, |m, v| m.params.mass_kg = v, D.mass_kg, ranges::MASS),
        "Vehicle mass [kg]: 18000 = the Mercedes-Benz Citaro's permissible gross vehicle weight; about 11 t empty"),
    variable!("final_drive", 101, Parameter, Fixed,
        parameter(|m| m.params.final_drive, |m, v| m.params.final_drive = v, D.final_drive, ranges::FINAL_DRIVE),
        "Rear axle ratio: 5.77 (Euro VI Citaro with the OM 936 h)"),
    variable!("tyre_radius", 102, Parameter, Fixed,
        parameter(|m| m.params.tyre_radius_m, |m, v| m.params.tyre_radius_m = v, D.tyre_radius_m, ranges::TYRE_RADIUS),
        "Dynamic tyre radius [m]: 0.465 (VECTO's automatic-transmission bus test; 275/70 R22.5)"),
    variable!("drag_area", 103, Parameter, Fixed,
        parameter(|m| m.params.drag_area_m2, |m, v| m.params.drag_area_m2 = v, D.drag_area_m2, ranges::DRAG_AREA),
        "Air drag area Cd*A [m2]: 4.8 = Cd 0.65 (assumed) x 7.4 m2 frontal area (2.55 m x 2.9 m)"),
    variable!("rolling_resistance", 104, Parameter, Fixed,
        parameter(|m| m.params.rolling_resistance, |m, v| m.params.rolling_resistance = v, D.rolling_resistance, ranges::ROLLING_RESISTANCE),
        "Rolling resistance coefficient: 0.007 (assumed: EU tyre label class D for C3 tyres)"),
    variable!("air_density", 105, Parameter, Fixed,
        parameter(|m| m.params.air_density_kg_m3, |m, v| m.params.air_density_kg_m3 = v, D.air_density_kg_m3, ranges::AIR_DENSITY),
        "Air density [kg/m3] (ISO standard atmosphere 1.225)"),
    variable!("driveline_efficiency", 106, Parameter, Fixed,
        parameter(|m| m.params.driveline_efficiency, |m, v| m.params.driveline_efficiency = v, D.driveline_efficiency, ranges::DRIVELINE_EFFICIENCY),
        "Efficiency from the converter's turbine to the wheels: 0.92 (assumed: planetary gearbox 0.96 x axle 0.96)"),
    variable!("max_brake_deceleration", 107, Parameter, Fixed,
        parameter(|m| m.params.max_brake_deceleration_mps2, |m, v| m.params.max_brake_deceleration_mps2 = v, D.max_brake_deceleration_mps2, ranges::MAX_BRAKE_DECELERATION),
        "Service-brake deceleration at 100 % brake_pedal [m/s2]: 5.0 (UN R13 type-0 test, M3 vehicles)"),
    variable!("brake_time_constant", 108, Parameter, Fixed,
        parameter(|m| m.params.brake_time_constant_s, |m, v| m.params.brake_time_constant_s = v, D.brake_time_constant_s, ranges::BRAKE_TIME_CONSTANT),
        "First-order lag of the air brakes' force [s]: 0.3 (75 % in 0.4 s; UN R13 Annex 6 allows 0.6 s); 0 = none"),
    variable!("shift_time", 109, Parameter, Fixed,
        parameter(|m| m.params.shift_time_s, |m, v| m.params.shift_time_s = v, D.shift_time_s, ranges::SHIFT_TIME),
        "Duration of one powershift [s]: 0.8 (VECTO's default powershift time)"),
    variable!("internal_step", 110, Parameter, Fixed,
        parameter(|m| m.params.internal_step_s, |m, v| m.params.internal_step_s = v, D.internal_step_s, ranges::INTERNAL_STEP),
        "Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it"),
];

impl SlaveModel for CityBusFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "CityBus",
        model_identifier: "CityBus",
        description: "Test vehicle for calibrating a driver: longitudinal model of an 18 t solo city \
            bus like the Mercedes-Benz Citaro with a 7.7 L, 220 kW, 1200 Nm diesel (turbo lag, idle governor), \
            a six-speed automatic with a hydrodynamic torque converter (torque multiplication up to 1.8, creep, \
            lock-up from 2nd gear), load-dependent powershifts without traction interruption, air brakes with a \
            build-up lag, rolling resistance, air drag and grade",
        author: "fmu-driver-truck project",
        version: env!("CARGO_PKG_VERSION"),
        license: "MIT OR Apache-2.0",
        default_experiment: DefaultExperiment {
            start_time_s: 0.0,
            stop_time_s: 600.0,
            step_size_s: 0.01,
        },
        enum_types: &[],
    };
    const TIMING: StepTiming = StepTiming::CompleteSteps;

    fn variables() -> &'static [Variable<Self>] {
        VARIABLES
    }

    fn instantiate(_context: &InstanceContext) -> Result<Self, String> {
        let params = CityBusParams::DEFAULT;
        let bus = CityBus::new(params.clone())
            .map_err(|e| format!("the default parameters are invalid: {e}"))?;
        let outputs = bus.outputs();
        Ok(Self {
            params,
            accelerator_pedal_pct: 0.0,
            brake_pedal_pct: 0.0,
            road_grade: 0.0,
            bus,
            outputs,
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        self.bus = CityBus::new(self.params.clone()).map_err(|e| e.to_string())?;
        self.outputs = self.bus.outputs();
        Ok(())
    }

    fn step_size_s(&self) -> f64 {
        self.bus.params().internal_step_s
    }

    fn step(&mut self, log: &Log<'_>) -> Result<(), StepError> {
        let gear_before = self.outputs.gear;
        let inputs = self.model_inputs();
        self.bus.step(&inputs);
        self.outputs = self.bus.outputs();
        if self.outputs.gear != gear_before {
            let gear_after = self.outputs.gear;
            log.event(|| format!("gear {gear_before} -> {gear_after}"));
        }
        if !self.outputs.speed_mps.is_finite() || !self.outputs.engine_speed_rpm.is_finite() {
            return Err(StepError::Error(format!(
                "the bus's state became non-finite (speed {} m/s, engine speed {} rpm)",
                self.outputs.speed_mps, self.outputs.engine_speed_rpm
            )));
        }
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(CityBusFmu);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_variable_table_follows_the_fmi_rules() {
        fmi_slave::check_table(VARIABLES).expect("valid table");
    }

    #[test]
    fn every_parameter_has_the_range_and_start_of_the_model() {
        let expected: Vec<_> = ranges::ALL
            .iter()
            .zip(CityBusParams::DEFAULT.values())
            .map(|(range, start)| fmi_slave::RealParameter {
                name: range.parameter,
                start,
                min: range.min,
                max: range.max,
                unit: range.unit,
            })
            .collect();
        fmi_slave::check_real_parameters(VARIABLES, &expected)
            .expect("parameters as the model has them");
    }

    #[test]
    fn pedals_in_percent_reach_the_model_as_fractions() {
        let context = InstanceContext {
            instance_name: "test".into(),
            resource_dir: None,
        };
        let mut fmu = CityBusFmu::instantiate(&context).expect("instantiates");
        fmu.accelerator_pedal_pct = 40.0;
        fmu.brake_pedal_pct = 100.0;
        fmu.road_grade = 0.02;
        let inputs = fmu.model_inputs();
        assert_eq!(
            (inputs.accelerator, inputs.brake, inputs.road_grade),
            (0.4, 1.0, 0.02)
        );
    }
}
