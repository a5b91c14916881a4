//! `ElectricTruck.fmu`: the battery-electric truck of `foreign-vehicles` (40 t, one central motor on one
//! fixed reduction, blended regenerative braking) as an FMI 2.0 co-simulation slave, a test vehicle for
//! calibrating the driver (issue 13).
//!
//! This crate is only the variable table and a few lines of glue; every FMI function lives in `fmi-slave`.
//! Its pedal inputs and `speed` output carry the names of this project's `Vehicle.fmu`; it has no `gear` and
//! no `engine_speed`, but `motor_speed` \[rpm\]. FMU state is not provided.

use fmi_slave::{
    variable, Accessor, DefaultExperiment, InstanceContext, Log, ModelInfo, RangePolicy,
    SlaveModel, StepError, StepTiming, Variable,
};
use foreign_vehicles::electric_truck::ranges;
use foreign_vehicles::{
    ElectricTruck, ElectricTruckInputs, ElectricTruckOutputs, ElectricTruckParams, ParamRange,
};

/// The truck FMU's model: parameters as the master set them, the inputs in the FMU's units, and the truck built
/// from the parameters at the end of initialization.
pub struct ElectricTruckFmu {
    params: ElectricTruckParams,
    accelerator_pedal_pct: f64,
    brake_pedal_pct: f64,
    road_grade: f64,
    truck: ElectricTruck,
    outputs: ElectricTruckOutputs,
}

impl ElectricTruckFmu {
    /// The truck being simulated.
    pub fn truck(&self) -> &ElectricTruck {
        &self.truck
    }

    /// The inputs as the model takes them: pedals from percent to fractions.
    fn model_inputs(&self) -> ElectricTruckInputs {
        ElectricTruckInputs {
            accelerator: self.accelerator_pedal_pct / 100.0,
            brake: self.brake_pedal_pct / 100.0,
            road_grade: self.road_grade,
        }
    }
}

/// A percent pedal input, clamped into 0-100 with one warning.
const fn pedal(
    get: fn(&ElectricTruckFmu) -> f64,
    set: fn(&mut ElectricTruckFmu, f64),
) -> Accessor<ElectricTruckFmu> {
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
/// values are refused at set time and again by `ElectricTruckParams::validate` at initialization.
const fn parameter(
    get: fn(&ElectricTruckFmu) -> f64,
    set: fn(&mut ElectricTruckFmu, f64),
    start: f64,
    range: ParamRange,
) -> Accessor<ElectricTruckFmu> {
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

const fn output(
    get: fn(&ElectricTruckFmu) -> f64,
    unit: &'static str,
) -> Accessor<ElectricTruckFmu> {
    Accessor::real_output(get, unit)
}

const D: ElectricTruckParams = ElectricTruckParams::DEFAULT;

/// The variable table: the one source of get/set, the XML and the GUID. Start values equal
/// `ElectricTruckParams::DEFAULT` (checked by a test), whose doc lines give each figure's source.
static VARIABLES: &[Variable<ElectricTruckFmu>] = &[
    // Inputs.
    variable!("accelerator_pedal", 1, Input, Continuous,
        pedal(|m| m.accelerator_pedal_pct, |m, v| m.accelerator_pedal_pct = v),
        "Accelerator pedal position [%], 0 = released (lift-off regeneration coast_regen_torque), 100 = the motor's torque limit; ignored while brake_pedal is pressed; values outside 0-100 are clamped (warned once)"),
    variable!("brake_pedal", 2, Input, Continuous,
        pedal(|m| m.brake_pedal_pct, |m, v| m.brake_pedal_pct = v),
        "Brake pedal position [%]; asks for brake_pedal x max_brake_deceleration on top of the lift-off regeneration: regenerative up to the motor's limit, friction (air brakes) for the rest; values outside 0-100 are clamped (warned once)"),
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
    variable!("motor_speed", 14, Output, Continuous, output(|m| m.outputs.motor_speed_rpm, "rpm"),
        "Traction motor speed [rpm], proportional to the vehicle speed (one fixed reduction, drive_ratio)"),
    variable!("motor_torque", 16, Output, Continuous, output(|m| m.outputs.motor_torque_nm, "N.m"),
        "Traction motor torque [N.m]; negative while regenerating"),
    variable!("friction_brake_force", 17, Output, Continuous, output(|m| m.outputs.friction_brake_force_n, "N"),
        "Force of the friction brakes at the wheels [N]: what regeneration leaves of the brake_pedal's request"),
    // Parameters.
    variable!("mass", 100, Parameter, Fixed,
        parameter(|m| m.params.mass_kg, |m, v| m.params.mass_kg = v, D.mass_kg, ranges::MASS),
        "Gross combination mass [kg]: 40000 (EU gross combination weight)"),
    variable!("drive_ratio", 101, Parameter, Fixed,
        parameter(|m| m.params.drive_ratio, |m, v| m.params.drive_ratio = v, D.drive_ratio, ranges::DRIVE_RATIO),
        "Fixed reduction from motor to wheels: 6.5 (assumed: motor_max_speed reaches 100 km/h)"),
    variable!("tyre_radius", 102, Parameter, Fixed,
        parameter(|m| m.params.tyre_radius_m, |m, v| m.params.tyre_radius_m = v, D.tyre_radius_m, ranges::TYRE_RADIUS),
        "Dynamic tyre radius [m]: 0.492 (VECTO generic 315/70 R22.5)"),
    variable!("drag_area", 103, Parameter, Fixed,
        parameter(|m| m.params.drag_area_m2, |m, v| m.params.drag_area_m2 = v, D.drag_area_m2, ranges::DRAG_AREA),
        "Air drag area Cd*A [m2]: 5.3 (VECTO generic tractor with semi-trailer)"),
    variable!("rolling_resistance", 104, Parameter, Fixed,
        parameter(|m| m.params.rolling_resistance, |m, v| m.params.rolling_resistance = v, D.rolling_resistance, ranges::ROLLING_RESISTANCE),
        "Rolling resistance coefficient: 0.0055 (typical, carculator/VECTO)"),
    variable!("air_density", 105, Parameter, Fixed,
        parameter(|m| m.params.air_density_kg_m3, |m, v| m.params.air_density_kg_m3 = v, D.air_density_kg_m3, ranges::AIR_DENSITY),
        "Air density [kg/m3] (ISO standard atmosphere 1.225)"),
    variable!("driveline_efficiency", 106, Parameter, Fixed,
        parameter(|m| m.params.driveline_efficiency, |m, v| m.params.driveline_efficiency = v, D.driveline_efficiency, ranges::DRIVELINE_EFFICIENCY),
        "Efficiency from motor to wheels, both ways: 0.95 (assumed: one reduction and the axle)"),
    variable!("motor_peak_torque", 107, Parameter, Fixed,
        parameter(|m| m.params.motor_peak_torque_nm, |m, v| m.params.motor_peak_torque_nm = v, D.motor_peak_torque_nm, ranges::MOTOR_PEAK_TORQUE),
        "Motor torque limit up to the base speed [N.m], driving and regenerating: 3500 (Dana TM4 SUMO HD)"),
    variable!("motor_peak_power", 108, Parameter, Fixed,
        parameter(|m| m.params.motor_peak_power_kw, |m, v| m.params.motor_peak_power_kw = v, D.motor_peak_power_kw, ranges::MOTOR_PEAK_POWER),
        "Motor power limit above the base speed [kW]: 350 (Dana TM4 SUMO HD); no thermal derating"),
    variable!("motor_max_speed", 109, Parameter, Fixed,
        parameter(|m| m.params.motor_max_speed_rpm, |m, v| m.params.motor_max_speed_rpm = v, D.motor_max_speed_rpm, ranges::MOTOR_MAX_SPEED),
        "Motor maximum speed [rpm], the torque fading to 0 over its last 5 %: 3500 (assumed); must lie above the base speed motor_peak_power / motor_peak_torque"),
    variable!("motor_torque_time_constant", 110, Parameter, Fixed,
        parameter(|m| m.params.motor_torque_time_constant_s, |m, v| m.params.motor_torque_time_constant_s = v, D.motor_torque_time_constant_s, ranges::MOTOR_TORQUE_TIME_CONSTANT),
        "First-order lag of the motor torque [s]: 0.1 (assumed: the inverter's torque ramp); 0 = none"),
    variable!("coast_regen_torque", 111, Parameter, Fixed,
        parameter(|m| m.params.coast_regen_torque_nm, |m, v| m.params.coast_regen_torque_nm = v, D.coast_regen_torque_nm, ranges::COAST_REGEN_TORQUE),
        "Regenerative motor torque at 0 % accelerator_pedal [N.m]: 350 (assumed, a tenth of the peak, about 0.12 m/s2 at 40 t); 0 = free coasting"),
    variable!("max_brake_deceleration", 112, Parameter, Fixed,
        parameter(|m| m.params.max_brake_deceleration_mps2, |m, v| m.params.max_brake_deceleration_mps2 = v, D.max_brake_deceleration_mps2, ranges::MAX_BRAKE_DECELERATION),
        "Deceleration asked at 100 % brake_pedal [m/s2]: 5.0 (UN R13 type-0 test, N3 vehicles)"),
    variable!("brake_time_constant", 113, Parameter, Fixed,
        parameter(|m| m.params.brake_time_constant_s, |m, v| m.params.brake_time_constant_s = v, D.brake_time_constant_s, ranges::BRAKE_TIME_CONSTANT),
        "First-order lag of the friction (air) brakes' force [s]: 0.3 (UN R13 Annex 6 allows 0.6 s to 75 %); 0 = none"),
    variable!("speed_limit", 114, Parameter, Fixed,
        parameter(|m| m.params.speed_limit_kmh, |m, v| m.params.speed_limit_kmh = v, D.speed_limit_kmh, ranges::SPEED_LIMIT),
        "Speed limiter [km/h], the driving torque fading to 0 over the last 2 km/h: 90 (EU limit for N3 vehicles, Directive 92/6/EEC)"),
    variable!("internal_step", 115, Parameter, Fixed,
        parameter(|m| m.params.internal_step_s, |m, v| m.params.internal_step_s = v, D.internal_step_s, ranges::INTERNAL_STEP),
        "Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it"),
];

impl SlaveModel for ElectricTruckFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "ElectricTruck",
        model_identifier: "ElectricTruck",
        description: "Test vehicle for calibrating a driver: longitudinal model of a 40 t \
            battery-electric tractor with semi-trailer: one 350 kW, 3500 Nm central motor (constant torque, then \
            constant power) on one fixed reduction, no gearbox, blended braking (the brake pedal asks for \
            regenerative torque first, air brakes with a build-up lag for the rest), lift-off regeneration, brake \
            override, a 90 km/h limiter, rolling resistance, air drag and grade",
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
        let params = ElectricTruckParams::DEFAULT;
        let truck = ElectricTruck::new(params.clone())
            .map_err(|e| format!("the default parameters are invalid: {e}"))?;
        let outputs = truck.outputs();
        Ok(Self {
            params,
            accelerator_pedal_pct: 0.0,
            brake_pedal_pct: 0.0,
            road_grade: 0.0,
            truck,
            outputs,
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        self.truck = ElectricTruck::new(self.params.clone()).map_err(|e| e.to_string())?;
        self.outputs = self.truck.outputs();
        Ok(())
    }

    fn step_size_s(&self) -> f64 {
        self.truck.params().internal_step_s
    }

    fn step(&mut self, _log: &Log<'_>) -> Result<(), StepError> {
        let inputs = self.model_inputs();
        self.truck.step(&inputs);
        self.outputs = self.truck.outputs();
        if !self.outputs.speed_mps.is_finite() || !self.outputs.motor_torque_nm.is_finite() {
            return Err(StepError::Error(format!(
                "the truck's state became non-finite (speed {} m/s, motor torque {} N.m)",
                self.outputs.speed_mps, self.outputs.motor_torque_nm
            )));
        }
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(ElectricTruckFmu);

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
            .zip(ElectricTruckParams::DEFAULT.values())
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
        let mut fmu = ElectricTruckFmu::instantiate(&context).expect("instantiates");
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
