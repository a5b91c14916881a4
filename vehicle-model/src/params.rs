//! The reference truck's parameters: one plain struct, one doc line per field (unit, default, source), `Default`
//! and `validate()`, in the shape of Clarabel's settings. Each field's FMU parameter name is in its doc line and in
//! [`ParamRange::parameter`]; a refused value names it in [`ParamError::parameter`].
//!
//! "Truck table" is the truck table (`docs/references.md`) (public figures for a European 4x2 tractor with semi-trailer); "thesis"
//! is D. Forsberg, *Enhanced Driver in Full Vehicle HIL-Simulator*, LiTH-ISY-EX--15/4882--SE (2015).

use crate::engine::EngineKind;
use crate::error::ParamError;

/// The allowed closed range of one real parameter, so that the FMU's variable table can show the same
/// `min`/`max` that [`TruckParams::validate`] enforces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamRange {
    /// The snake_case FMU parameter name.
    pub parameter: &'static str,
    /// Smallest allowed value, in `unit`.
    pub min: f64,
    /// Largest allowed value, in `unit`.
    pub max: f64,
    /// The unit of the value (`kg`, `rpm`, `1` for a plain number).
    pub unit: &'static str,
}

impl ParamRange {
    const fn new(parameter: &'static str, min: f64, max: f64, unit: &'static str) -> Self {
        Self {
            parameter,
            min,
            max,
            unit,
        }
    }

    /// Refuses a value that is not finite or lies outside `min..=max`, naming the parameter.
    pub fn check(&self, value: f64) -> Result<(), ParamError> {
        if value.is_finite() && (self.min..=self.max).contains(&value) {
            Ok(())
        } else {
            Err(ParamError {
                parameter: self.parameter,
                message: format!(
                    "{value} {unit} is outside the allowed range {min}..={max} {unit}",
                    unit = self.unit,
                    min = self.min,
                    max = self.max
                ),
            })
        }
    }
}

/// Allowed ranges of the real parameters. The bounds are wider than the truck table's spread (so that variants
/// can be studied) but keep the model physical: e.g. mass 15-40 t is the range, 15.7 t being the empty
/// combination.
pub mod ranges {
    use super::ParamRange;

    /// `mass` \[kg\] (issue 2: 15 000-40 000).
    pub const MASS: ParamRange = ParamRange::new("mass", 15_000.0, 40_000.0, "kg");
    /// `final_drive` \[1\] (truck table 2.59-3.42).
    pub const FINAL_DRIVE: ParamRange = ParamRange::new("final_drive", 2.0, 5.0, "1");
    /// `tyre_radius` \[m\] (truck table 0.49-0.52).
    pub const TYRE_RADIUS: ParamRange = ParamRange::new("tyre_radius", 0.4, 0.6, "m");
    /// `drag_area` \[m²\] (truck table 4.7-5.7).
    pub const DRAG_AREA: ParamRange = ParamRange::new("drag_area", 3.0, 8.0, "m2");
    /// `rolling_resistance` \[1\] (truck table 0.0047-0.0065).
    pub const ROLLING_RESISTANCE: ParamRange =
        ParamRange::new("rolling_resistance", 0.002, 0.015, "1");
    /// `driveline_efficiency` \[1\] (truck table 0.89-0.97).
    pub const DRIVELINE_EFFICIENCY: ParamRange =
        ParamRange::new("driveline_efficiency", 0.8, 1.0, "1");
    /// `upshift_engine_speed` \[rpm\]; also above `downshift_engine_speed` and `launch_engine_speed` and below
    /// the engine's cut-off speed.
    pub const UPSHIFT_ENGINE_SPEED: ParamRange =
        ParamRange::new("upshift_engine_speed", 1000.0, 2300.0, "rpm");
    /// `downshift_engine_speed` \[rpm\]; also above `idle_speed` and below `upshift_engine_speed`.
    pub const DOWNSHIFT_ENGINE_SPEED: ParamRange =
        ParamRange::new("downshift_engine_speed", 600.0, 1500.0, "rpm");
    /// `clutch_time` \[s\]: at least 0.1 s so a shift always shows gear 0 for several internal steps.
    pub const CLUTCH_TIME: ParamRange = ParamRange::new("clutch_time", 0.1, 2.0, "s");
    /// `shift_lockout_time` \[s\].
    pub const SHIFT_LOCKOUT_TIME: ParamRange =
        ParamRange::new("shift_lockout_time", 0.0, 10.0, "s");
    /// `torque_time_constant` \[s\] (truck table 0.11-0.58).
    pub const TORQUE_TIME_CONSTANT: ParamRange =
        ParamRange::new("torque_time_constant", 0.05, 2.0, "s");
    /// `internal_step` \[s\]: 0.1-10 ms keeps the explicit integration far inside its stability limit.
    pub const INTERNAL_STEP: ParamRange = ParamRange::new("internal_step", 1e-4, 0.01, "s");
    /// `fault_neutral_start_time` \[s\] (about 116 days at most).
    pub const FAULT_NEUTRAL_START_TIME: ParamRange =
        ParamRange::new("fault_neutral_start_time", 0.0, 1e7, "s");
    /// `fault_neutral_duration` \[s\]; 0 switches the fault off.
    pub const FAULT_NEUTRAL_DURATION: ParamRange =
        ParamRange::new("fault_neutral_duration", 0.0, 1e7, "s");
    /// `idle_speed` \[rpm\].
    pub const IDLE_SPEED: ParamRange = ParamRange::new("idle_speed", 500.0, 800.0, "rpm");
    /// `launch_engine_speed` \[rpm\]; also above `idle_speed` and below `upshift_engine_speed`.
    pub const LAUNCH_ENGINE_SPEED: ParamRange =
        ParamRange::new("launch_engine_speed", 700.0, 1400.0, "rpm");
    /// `start_gear` \[1\] (an integer parameter; 1st to 6th).
    pub const START_GEAR: ParamRange = ParamRange::new("start_gear", 1.0, 6.0, "1");
    /// `max_brake_deceleration` [m/s²] (UN R13 asks at least 5).
    pub const MAX_BRAKE_DECELERATION: ParamRange =
        ParamRange::new("max_brake_deceleration", 1.0, 10.0, "m/s2");
    /// `air_density` [kg/m³] (about -30 °C to +50 °C, sea level to 2000 m).
    pub const AIR_DENSITY: ParamRange = ParamRange::new("air_density", 0.9, 1.5, "kg/m3");

    /// Every range above, in the order of the [`TruckParams`](super::TruckParams) fields.
    pub const ALL: [ParamRange; 19] = [
        MASS,
        FINAL_DRIVE,
        TYRE_RADIUS,
        DRAG_AREA,
        ROLLING_RESISTANCE,
        DRIVELINE_EFFICIENCY,
        UPSHIFT_ENGINE_SPEED,
        DOWNSHIFT_ENGINE_SPEED,
        CLUTCH_TIME,
        SHIFT_LOCKOUT_TIME,
        TORQUE_TIME_CONSTANT,
        INTERNAL_STEP,
        FAULT_NEUTRAL_START_TIME,
        FAULT_NEUTRAL_DURATION,
        IDLE_SPEED,
        LAUNCH_ENGINE_SPEED,
        START_GEAR,
        MAX_BRAKE_DECELERATION,
        AIR_DENSITY,
    ];
}

/// Everything the reference truck can be told before it starts. Field names carry units; the FMU name of each
/// is given first in its doc line.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TruckParams {
    /// `engine`: `Dc09` (1) or `Dc16` (2); default `Dc09` (thesis 4.3.2: the first HIL vehicle had the 9 L engine).
    pub engine: EngineKind,
    /// `mass` \[kg\], 15 000-40 000; default 40 000 (truck table "mass, full": EU 40 t gross combination weight).
    pub mass_kg: f64,
    /// `final_drive` \[1\]: rear-axle ratio; default 2.64 (truck table "final drive": VECTO generic).
    pub final_drive: f64,
    /// `tyre_radius` \[m\]: dynamic radius of the driven tyres; default 0.492 (truck table: VECTO generic 0.492 m).
    pub tyre_radius_m: f64,
    /// `drag_area` \[m²\]: Cd x A; default 5.3 (truck table "air drag Cd*A": VECTO generic 5.3 m²).
    pub drag_area_m2: f64,
    /// `rolling_resistance` \[1\]: c_rr; default 0.0055 (truck table "rolling resistance coefficient": typical).
    pub rolling_resistance: f64,
    /// `driveline_efficiency` \[1\]: gearbox + axle; default 0.95 (truck table 0.89-0.97: upper middle, direct top gear).
    pub driveline_efficiency: f64,
    /// `upshift_engine_speed` \[rpm\]: Algorithm 1's "rpm max limit"; default 1600 (truck table "shift": upshifts
    /// before ~1700 rpm; 1600 lies in the DC09's constant-power band 1425-1983 rpm).
    pub upshift_engine_speed_rpm: f64,
    /// `downshift_engine_speed` \[rpm\]: Algorithm 1's "rpm min limit"; default 900 (below the truck table's cruise
    /// near 1050 rpm; with 1600 every Algorithm-1 upshift lands at >= 1015 rpm and every downshift at <= 1418 rpm,
    /// >= 11 % away from the opposite limit, so a traction interruption cannot make the gearbox hunt).
    pub downshift_engine_speed_rpm: f64,
    /// `clutch_time` \[s\]: traction interruption of one shift (gear shows 0); default 0.5 (truck table "shift":
    /// VECTO generic AMT-12 ~0.5-1.0 s; thesis 3.1.2: "typically around 0.5 seconds").
    pub clutch_time_s: f64,
    /// `shift_lockout_time` \[s\]: no new shift starts this long after the clutch closes; default 1.5 (thesis 3.1.2
    /// gives 0.5-1 s, the truck table "at least 2 s between shifts": 0.5 s clutch + 1.5 s keeps shift starts 2 s apart).
    pub shift_lockout_s: f64,
    /// `torque_time_constant` \[s\]: first-order lag of the engine torque (also of the launch engine speed);
    /// default 0.25 (truck table "engine torque build-up" 0.11-0.58 s: about their geometric mean).
    pub torque_time_constant_s: f64,
    /// `internal_step` \[s\]: fixed step of the model, time = steps x step; default 0.001 (issue 2).
    pub internal_step_s: f64,
    /// `fault_neutral_start_time` \[s\]: when the gearbox fails into neutral; default 0 (issue 2 fault; with the
    /// default duration 0 no fault happens). Rounded to the nearest internal step.
    pub fault_neutral_start_s: f64,
    /// `fault_neutral_duration` \[s\]: how long it stays in neutral (gear 0, no traction); 0 = no fault; default 0
    /// (issue 2 fault; the failure the thesis met on the HIL simulator). Rounded to whole internal steps, >= 1.
    pub fault_neutral_duration_s: f64,
    /// `idle_speed` \[rpm\]: the engine never runs slower; default 600 (truck table "9 L engine": idle 600 rpm,
    /// used for both engines).
    pub idle_speed_rpm: f64,
    /// `launch_engine_speed` \[rpm\]: engine speed the slipping launch clutch holds at full pedal (idle at zero
    /// pedal, linear between); default 1000 (model choice: the start of the torque plateau, truck table rows
    /// "9 L engine" 1050 rpm and "16 L engine" 1000 rpm).
    pub launch_engine_speed_rpm: f64,
    /// `start_gear` \[1\]: gear selected at rest and lowest gear the automatic selector uses; default 2 (truck table
    /// "shift": starts from rest in 2nd gear, Opticruise default; 1st stays a crawler gear).
    pub start_gear: i32,
    /// `max_brake_deceleration` [m/s²]: service brake force / mass at full brake pedal, linear in the pedal;
    /// default 5 (truck table "service brake": UN R13, N3 vehicles).
    pub max_brake_deceleration_mps2: f64,
    /// `air_density` [kg/m³]; default 1.225 (ISO 2533 standard atmosphere, sea level, 15 °C; not in the truck table).
    pub air_density_kg_m3: f64,
}

impl TruckParams {
    /// The defaults, as a constant so that the FMU's variable table takes its start values from here.
    pub const DEFAULT: TruckParams = TruckParams {
        engine: EngineKind::Dc09,
        mass_kg: 40_000.0,
        final_drive: 2.64,
        tyre_radius_m: 0.492,
        drag_area_m2: 5.3,
        rolling_resistance: 0.0055,
        driveline_efficiency: 0.95,
        upshift_engine_speed_rpm: 1600.0,
        downshift_engine_speed_rpm: 900.0,
        clutch_time_s: 0.5,
        shift_lockout_s: 1.5,
        torque_time_constant_s: 0.25,
        internal_step_s: 0.001,
        fault_neutral_start_s: 0.0,
        fault_neutral_duration_s: 0.0,
        idle_speed_rpm: 600.0,
        launch_engine_speed_rpm: 1000.0,
        start_gear: 2,
        max_brake_deceleration_mps2: 5.0,
        air_density_kg_m3: 1.225,
    };
}

impl Default for TruckParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl TruckParams {
    /// Checks every parameter against its range in [`ranges`] and the orderings between them
    /// (idle < downshift < upshift < the engine's cut-off speed; idle < launch < upshift). The first problem is
    /// returned, naming the FMU parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        use ranges::*;
        MASS.check(self.mass_kg)?;
        FINAL_DRIVE.check(self.final_drive)?;
        TYRE_RADIUS.check(self.tyre_radius_m)?;
        DRAG_AREA.check(self.drag_area_m2)?;
        ROLLING_RESISTANCE.check(self.rolling_resistance)?;
        DRIVELINE_EFFICIENCY.check(self.driveline_efficiency)?;
        UPSHIFT_ENGINE_SPEED.check(self.upshift_engine_speed_rpm)?;
        DOWNSHIFT_ENGINE_SPEED.check(self.downshift_engine_speed_rpm)?;
        CLUTCH_TIME.check(self.clutch_time_s)?;
        SHIFT_LOCKOUT_TIME.check(self.shift_lockout_s)?;
        TORQUE_TIME_CONSTANT.check(self.torque_time_constant_s)?;
        INTERNAL_STEP.check(self.internal_step_s)?;
        FAULT_NEUTRAL_START_TIME.check(self.fault_neutral_start_s)?;
        FAULT_NEUTRAL_DURATION.check(self.fault_neutral_duration_s)?;
        IDLE_SPEED.check(self.idle_speed_rpm)?;
        LAUNCH_ENGINE_SPEED.check(self.launch_engine_speed_rpm)?;
        START_GEAR.check(f64::from(self.start_gear))?;
        MAX_BRAKE_DECELERATION.check(self.max_brake_deceleration_mps2)?;
        AIR_DENSITY.check(self.air_density_kg_m3)?;

        let ordering =
            |parameter: &'static str, message: String| Err(ParamError { parameter, message });
        if self.downshift_engine_speed_rpm <= self.idle_speed_rpm {
            return ordering(
                DOWNSHIFT_ENGINE_SPEED.parameter,
                format!(
                    "{} rpm must be above idle_speed ({} rpm)",
                    self.downshift_engine_speed_rpm, self.idle_speed_rpm
                ),
            );
        }
        if self.upshift_engine_speed_rpm <= self.downshift_engine_speed_rpm {
            return ordering(
                UPSHIFT_ENGINE_SPEED.parameter,
                format!(
                    "{} rpm must be above downshift_engine_speed ({} rpm)",
                    self.upshift_engine_speed_rpm, self.downshift_engine_speed_rpm
                ),
            );
        }
        let cut_off_rpm = crate::engine::cut_off_speed_rpm(self.engine, self.idle_speed_rpm);
        if self.upshift_engine_speed_rpm >= cut_off_rpm {
            return ordering(
                UPSHIFT_ENGINE_SPEED.parameter,
                format!(
                    "{} rpm must be below the engine's cut-off speed ({cut_off_rpm:.0} rpm)",
                    self.upshift_engine_speed_rpm
                ),
            );
        }
        if self.launch_engine_speed_rpm <= self.idle_speed_rpm
            || self.launch_engine_speed_rpm >= self.upshift_engine_speed_rpm
        {
            return ordering(
                LAUNCH_ENGINE_SPEED.parameter,
                format!(
                    "{} rpm must lie between idle_speed ({} rpm) and upshift_engine_speed ({} rpm)",
                    self.launch_engine_speed_rpm,
                    self.idle_speed_rpm,
                    self.upshift_engine_speed_rpm
                ),
            );
        }
        Ok(())
    }
}
