//! `DeliveryVan.fmu`: the light van of `foreign-vehicles` (3.5 t, 3.0 L diesel, six-speed automated manual)
//! as an FMI 2.0 co-simulation slave, a test vehicle for calibrating the driver (issue 13).
//!
//! This crate is only the variable table and a few lines of glue; every FMI function lives in `fmi-slave`.
//! Its interface deliberately does not follow this project's names and units, as a vehicle from another
//! supplier would not, so that calibration's interface map is exercised: pedals `throttle` and `brake` as
//! fractions 0-1, `slope_percent` in %, `vehicle_speed_kmh` in km/h, `current_gear`, `engine_rpm`, and the
//! mass as `payload_kg` on top of `curb_mass_kg`. FMU state is not provided.

use fmi_slave::{
    variable, Accessor, DefaultExperiment, InstanceContext, Log, ModelInfo, RangePolicy,
    SlaveModel, StepError, StepTiming, Variable,
};
use foreign_vehicles::delivery_van::ranges;
use foreign_vehicles::{
    DeliveryVan, DeliveryVanInputs, DeliveryVanOutputs, DeliveryVanParams, ParamRange,
};

/// The van FMU's model: parameters as the master set them, the inputs in the FMU's units, and the van built
/// from the parameters at the end of initialization.
pub struct DeliveryVanFmu {
    params: DeliveryVanParams,
    throttle: f64,
    brake: f64,
    slope_percent: f64,
    van: DeliveryVan,
    outputs: DeliveryVanOutputs,
}

impl DeliveryVanFmu {
    /// The van being simulated.
    pub fn van(&self) -> &DeliveryVan {
        &self.van
    }

    /// The inputs as the model takes them: the slope from percent to a fraction.
    fn model_inputs(&self) -> DeliveryVanInputs {
        DeliveryVanInputs {
            throttle: self.throttle,
            brake: self.brake,
            road_grade: self.slope_percent / 100.0,
        }
    }
}

/// A pedal input as a fraction, clamped into 0-1 with one warning.
const fn pedal(
    get: fn(&DeliveryVanFmu) -> f64,
    set: fn(&mut DeliveryVanFmu, f64),
) -> Accessor<DeliveryVanFmu> {
    Accessor::settable_real(
        get,
        set,
        0.0,
        Some(0.0),
        Some(1.0),
        "1",
        RangePolicy::ClampAndWarnOnce,
    )
}

/// A Real parameter whose range and unit come from `foreign-vehicles` (one source of truth); out-of-range
/// values are refused at set time and again by `DeliveryVanParams::validate` at initialization.
const fn parameter(
    get: fn(&DeliveryVanFmu) -> f64,
    set: fn(&mut DeliveryVanFmu, f64),
    start: f64,
    range: ParamRange,
) -> Accessor<DeliveryVanFmu> {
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

const fn output(get: fn(&DeliveryVanFmu) -> f64, unit: &'static str) -> Accessor<DeliveryVanFmu> {
    Accessor::real_output(get, unit)
}

const D: DeliveryVanParams = DeliveryVanParams::DEFAULT;

/// The variable table: the one source of get/set, the XML and the GUID. Start values equal
/// `DeliveryVanParams::DEFAULT` (checked by a test), whose doc lines give each figure's source.
static VARIABLES: &[Variable<DeliveryVanFmu>] = &[
    // Inputs.
    variable!("throttle", 1, Input, Continuous,
        pedal(|m| m.throttle, |m, v| m.throttle = v),
        "Throttle pedal as a fraction, 0 = released, 1 = floored (torque linear from engine braking to full load); values outside 0-1 are clamped (warned once)"),
    variable!("brake", 2, Input, Continuous,
        pedal(|m| m.brake, |m, v| m.brake = v),
        "Brake pedal as a fraction, 0-1: the first 0.05 is free travel, 1 gives full_brake_deceleration_mps2; values outside 0-1 are clamped (warned once)"),
    variable!("slope_percent", 3, Input, Continuous,
        Accessor::settable_real(|m| m.slope_percent, |m, v| m.slope_percent = v, 0.0, Some(-50.0), Some(50.0), "%", RangePolicy::Refuse),
        "Road slope [%], rise over run x 100 (5 = 5 % uphill); outside -50...50 is refused"),
    // Outputs.
    variable!("vehicle_speed_kmh", 10, Output, Continuous, output(|m| m.outputs.speed_mps * 3.6, "km/h"),
        "Vehicle speed [km/h], never negative"),
    variable!("longitudinal_accel_mps2", 11, Output, Continuous, output(|m| m.outputs.acceleration_mps2, "m/s2"),
        "Longitudinal acceleration [m/s2] over the last internal step"),
    variable!("odometer_m", 12, Output, Continuous, output(|m| m.outputs.distance_m, "m"),
        "Distance travelled since the start [m]"),
    variable!("current_gear", 13, Output, Discrete,
        Accessor::integer_output(|m| m.outputs.gear),
        "Gear, 1-6; 0 while a shift has the clutch open (no traction for shift_time_s)"),
    variable!("engine_rpm", 14, Output, Continuous, output(|m| m.outputs.engine_speed_rpm, "rpm"),
        "Engine speed [rpm]; at least idle (800 rpm) but for a governor droop"),
    variable!("engine_torque_nm", 15, Output, Continuous, output(|m| m.outputs.engine_torque_nm, "N.m"),
        "Engine torque at the crankshaft [N.m]; negative when the engine brakes"),
    variable!("clutch_slipping", 16, Output, Discrete,
        Accessor::Boolean { get: |m| m.outputs.clutch_slipping, set: None, start: None },
        "True while the automated clutch slips or is open outside a shift: launching, or standing (the van does not creep)"),
    // Parameters.
    variable!("payload_kg", 100, Parameter, Fixed,
        parameter(|m| m.params.payload_kg, |m, v| m.params.payload_kg = v, D.payload_kg, ranges::PAYLOAD),
        "Load carried [kg], on top of curb_mass_kg: 1400 brings a Fiat Ducato 35 van to its 3.5 t gross vehicle weight"),
    variable!("curb_mass_kg", 101, Parameter, Fixed,
        parameter(|m| m.params.curb_mass_kg, |m, v| m.params.curb_mass_kg = v, D.curb_mass_kg, ranges::CURB_MASS),
        "Empty van with driver [kg]: 2100 (assumed: Ducato 35 vans weigh 1.9-2.2 t empty)"),
    variable!("final_drive_ratio", 102, Parameter, Fixed,
        parameter(|m| m.params.final_drive_ratio, |m, v| m.params.final_drive_ratio = v, D.final_drive_ratio, ranges::FINAL_DRIVE_RATIO),
        "Final drive ratio: 4.222 (as published for the 2006 Ducato 3.0; 4.563 on the heavy chassis)"),
    variable!("wheel_radius_m", 103, Parameter, Fixed,
        parameter(|m| m.params.wheel_radius_m, |m, v| m.params.wheel_radius_m = v, D.wheel_radius_m, ranges::WHEEL_RADIUS),
        "Dynamic wheel radius [m]: 0.335 (215/70 R15 C tyres, 0.682 m diameter)"),
    variable!("drag_coefficient", 104, Parameter, Fixed,
        parameter(|m| m.params.drag_coefficient, |m, v| m.params.drag_coefficient = v, D.drag_coefficient, ranges::DRAG_COEFFICIENT),
        "Air drag coefficient Cd: 0.33 (assumed for a high-roof panel van); drag = 0.5 x 1.225 kg/m3 x Cd x frontal_area_m2 x v^2"),
    variable!("frontal_area_m2", 105, Parameter, Fixed,
        parameter(|m| m.params.frontal_area_m2, |m, v| m.params.frontal_area_m2 = v, D.frontal_area_m2, ranges::FRONTAL_AREA),
        "Frontal area [m2]: 4.4 (assumed: 2.05 m wide, 2.5 m high, rounded corners)"),
    variable!("rolling_resistance_coefficient", 106, Parameter, Fixed,
        parameter(|m| m.params.rolling_resistance_coefficient, |m, v| m.params.rolling_resistance_coefficient = v, D.rolling_resistance_coefficient, ranges::ROLLING_RESISTANCE),
        "Rolling resistance coefficient: 0.0085 (assumed: EU tyre label class C-D for C2 van tyres)"),
    variable!("drivetrain_efficiency", 107, Parameter, Fixed,
        parameter(|m| m.params.drivetrain_efficiency, |m, v| m.params.drivetrain_efficiency = v, D.drivetrain_efficiency, ranges::DRIVETRAIN_EFFICIENCY),
        "Efficiency from engine to wheels, both ways: 0.92 (assumed: a transaxle with the differential)"),
    variable!("shift_time_s", 108, Parameter, Fixed,
        parameter(|m| m.params.shift_time_s, |m, v| m.params.shift_time_s = v, D.shift_time_s, ranges::SHIFT_TIME),
        "Traction interruption of one shift [s]: 0.7 (assumed; van AMTs of that generation were known for slow shifts)"),
    variable!("full_brake_deceleration_mps2", 109, Parameter, Fixed,
        parameter(|m| m.params.full_brake_deceleration_mps2, |m, v| m.params.full_brake_deceleration_mps2 = v, D.full_brake_deceleration_mps2, ranges::FULL_BRAKE_DECELERATION),
        "Deceleration at brake = 1 [m/s2]: 6.43 (UN R13-H minimum for N1 vehicles)"),
    variable!("solver_step_s", 110, Parameter, Fixed,
        parameter(|m| m.params.solver_step_s, |m, v| m.params.solver_step_s = v, D.solver_step_s, ranges::SOLVER_STEP),
        "Fixed internal step of the physics [s]; any communication step works, also one that is no multiple of it"),
];

impl SlaveModel for DeliveryVanFmu {
    const INFO: ModelInfo = ModelInfo {
        model_name: "DeliveryVan",
        model_identifier: "DeliveryVan",
        description: "Test vehicle for calibrating a driver, with an interface of its own names and \
            units: longitudinal model of a 3.5 t front-wheel-drive panel van like the Fiat Ducato 35 160 \
            Multijet: 3.0 L, 115.5 kW, 400 Nm diesel (turbo lag, idle governor), six-speed automated manual \
            gearbox with a traction interruption per shift and an automated launch clutch (no creep), traction \
            control, hydraulic brakes with free travel, rolling resistance, air drag and slope",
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
        let params = DeliveryVanParams::DEFAULT;
        let van = DeliveryVan::new(params.clone())
            .map_err(|e| format!("the default parameters are invalid: {e}"))?;
        let outputs = van.outputs();
        Ok(Self {
            params,
            throttle: 0.0,
            brake: 0.0,
            slope_percent: 0.0,
            van,
            outputs,
        })
    }

    fn exit_initialization(&mut self, _log: &Log<'_>) -> Result<(), String> {
        self.van = DeliveryVan::new(self.params.clone()).map_err(|e| e.to_string())?;
        self.outputs = self.van.outputs();
        Ok(())
    }

    fn step_size_s(&self) -> f64 {
        self.van.params().solver_step_s
    }

    fn step(&mut self, log: &Log<'_>) -> Result<(), StepError> {
        let gear_before = self.outputs.gear;
        let inputs = self.model_inputs();
        self.van.step(&inputs);
        self.outputs = self.van.outputs();
        if self.outputs.gear != gear_before {
            let gear_after = self.outputs.gear;
            log.event(|| format!("current_gear {gear_before} -> {gear_after}"));
        }
        if !self.outputs.speed_mps.is_finite() || !self.outputs.engine_speed_rpm.is_finite() {
            return Err(StepError::Error(format!(
                "the van's state became non-finite (vehicle_speed_kmh {}, engine_rpm {})",
                self.outputs.speed_mps * 3.6,
                self.outputs.engine_speed_rpm
            )));
        }
        Ok(())
    }
}

fmi_slave::export_fmi2_cosimulation!(DeliveryVanFmu);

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
            .zip(DeliveryVanParams::DEFAULT.values())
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
    fn the_slope_in_percent_reaches_the_model_as_a_fraction() {
        let context = InstanceContext {
            instance_name: "test".into(),
            resource_dir: None,
        };
        let mut fmu = DeliveryVanFmu::instantiate(&context).expect("instantiates");
        fmu.throttle = 0.4;
        fmu.brake = 1.0;
        fmu.slope_percent = 8.0;
        let inputs = fmu.model_inputs();
        assert_eq!(
            (inputs.throttle, inputs.brake, inputs.road_grade),
            (0.4, 1.0, 0.08)
        );
    }

    #[test]
    fn the_speed_output_is_in_kilometres_per_hour() {
        let speed = VARIABLES
            .iter()
            .find(|v| v.name == "vehicle_speed_kmh")
            .expect("exists");
        let Accessor::Real { get, unit, .. } = speed.access else {
            panic!("Real");
        };
        assert_eq!(unit, Some("km/h"));
        let context = InstanceContext {
            instance_name: "test".into(),
            resource_dir: None,
        };
        let mut fmu = DeliveryVanFmu::instantiate(&context).expect("instantiates");
        fmu.outputs.speed_mps = 10.0;
        assert!((get(&fmu) - 36.0).abs() < 1e-12);
    }
}
