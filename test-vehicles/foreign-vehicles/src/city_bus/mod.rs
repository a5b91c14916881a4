//! An 18 t solo city bus: 7.7 L diesel, six-speed automatic with a hydrodynamic torque converter (lock-up
//! from 2nd gear), powershifts, pneumatic service brakes.
//!
//! Figures and their sources are in [`CityBusParams`] and the constants below (and `docs/test-vehicles.md`):
//! a Mercedes-Benz Citaro (Euro VI) with the OM 936 h engine and a ZF EcoLife-like gearbox, and VECTO's
//! automatic-transmission test data for a bus.
//!
//! # Driveline
//! - **Converter open** (1st gear, low turbine speeds, while the lock-up clutch engages): the engine speed is
//!   a state, `J_e dω_e/dt = T_e - T_pump - T_lockup`; the pump absorbs `T_pump = MP1000(ν) (n_e / 1000 rpm)²`
//!   and the turbine gives `μ(ν) T_pump`, with `ν = ω_turbine / ω_engine` (torque multiplication up to 1.8 at
//!   stall; above ν = 1 the wheels drive the engine). At rest in gear with the brake released the bus creeps.
//! - **Lock-up**: in 2nd-6th gear once the turbine turns at 900 rpm, the lock-up clutch closes over 0.5 s
//!   (its torque capacity ramps up while it slips) and then holds the engine to the turbine; the engine's
//!   inertia then adds to the vehicle's. It opens below 750 rpm and for 1st gear.
//! - **Powershifts**: the ratio moves from the old gear's to the new one's over `shift_time` with traction all
//!   along (clutch-to-clutch shift); with the converter locked, the engine's speed change over the shift
//!   gives or takes torque (`J_e ω_e dG/dt` term). The `gear` output shows the old gear until the shift ends.
//! - **Shift schedule**: load-dependent, on the turbine speed. Up one gear above `1250 + 750 a` rpm (`a` the
//!   accelerator, 0-1) when the next gear turns at least `750 + 250 a` rpm, not within 1 s of the last
//!   shift; down, at once, to the lowest gear that turns at least 300 rpm below that upshift line. So
//!   pressing the accelerator harder brings downshifts (a kick-down may skip gears), releasing it upshifts,
//!   and braking to a stop ends in 1st.
//!
//! # Brakes and road
//! Service brake force `pedal x mass x max_brake_deceleration`, built up through a first-order lag of
//! `brake_time_constant` (an air brake's response). Road load as [`RoadLoad`]; wheels' inertia adds to the
//! mass.

use crate::common::{
    advance_speed, clamp_fraction, lag_factor, steps_for, ParamError, RoadLoad, Table,
    RAD_PER_S_PER_RPM,
};
use crate::diesel::{DieselEngine, EngineSpec};

/// Gear ratios 1st-6th: a six-speed bus automatic of the ZF EcoLife kind, as in VECTO's AT shift-strategy
/// tests of a bus (`ATShiftStrategyOptimizedTests`: 3.4, 1.9, 1.42, 1.0, 0.7, 0.62).
pub const GEAR_RATIOS: [f64; 6] = [3.4, 1.9, 1.42, 1.0, 0.7, 0.62];

/// Highest gear.
pub const GEAR_COUNT: u8 = 6;

static ENGINE_SPEED_RPM: [f64; 10] = [
    600.0, 800.0, 1000.0, 1200.0, 1600.0, 1800.0, 2000.0, 2200.0, 2300.0, 2400.0,
];
/// Full load of a 7.7 L, 220 kW, 1200 Nm engine (Mercedes-Benz OM 936 h as in the Euro VI Citaro): the
/// 1200 Nm plateau from 1200 to 1600 rpm, 220 kW (955 Nm) at the rated 2200 rpm, 216-220 kW between; below
/// the plateau the VECTO generic engine's shape (56 % of the plateau at idle, 78 % at 800 rpm); the governor
/// cuts off by 2400 rpm.
static FULL_LOAD_NM: [f64; 10] = [
    670.0, 930.0, 1110.0, 1200.0, 1200.0, 1150.0, 1050.0, 955.0, 600.0, 0.0,
];
/// Motoring torque: the VECTO generic engine's (12.7 L) at the same speeds, scaled by displacement
/// (7.7 / 12.7), extrapolated above 2200 rpm.
static MOTORING_NM: [f64; 10] = [
    -84.0, -87.0, -92.0, -100.0, -132.0, -148.0, -169.0, -190.0, -198.0, -205.0,
];
static LAG_SPEED_RPM: [f64; 5] = [600.0, 1400.0, 1600.0, 1800.0, 2400.0];
/// Torque build-up time constant: the `PT1` column of VECTO's AT test engine (0.6 s up to 1400 rpm, 0.49 s
/// at 1600 rpm, 0.25 s from 1800 rpm).
static LAG_S: [f64; 5] = [0.6, 0.6, 0.49, 0.25, 0.25];

/// The bus's engine.
pub const ENGINE: EngineSpec = EngineSpec {
    full_load_nm: Table {
        x: &ENGINE_SPEED_RPM,
        y: &FULL_LOAD_NM,
    },
    motoring_nm: Table {
        x: &ENGINE_SPEED_RPM,
        y: &MOTORING_NM,
    },
    torque_lag_s: Table {
        x: &LAG_SPEED_RPM,
        y: &LAG_S,
    },
    // VECTO's AT test engine idles at 600 rpm.
    idle_speed_rpm: 600.0,
    // Full plateau torque 100 rpm below idle (assumed: a stiff governor).
    governor_nm_per_rpm: 12.0,
    // Engine, flywheel and converter pump (assumed for a 7.7 L six).
    inertia_kg_m2: 2.5,
};

static SPEED_RATIO: [f64; 20] = [
    0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.222, 1.375, 1.571, 1.833, 2.2,
    2.75, 4.4, 11.0,
];
/// Converter torque ratio μ(ν): VECTO's AT test characteristic (1.8 at stall, 1 at coupling).
static TORQUE_RATIO: [f64; 20] = [
    1.80, 1.71, 1.61, 1.52, 1.42, 1.33, 1.23, 1.14, 1.04, 1.02, 1.0, 0.999, 0.998, 0.997, 0.996,
    0.995, 0.994, 0.993, 0.992, 0.991,
];
/// Converter pump torque at 1000 rpm pump speed, MP1000(ν) \[Nm\]: the same VECTO characteristic (negative
/// above ν = 1: the turbine drives the pump).
static MP1000_NM: [f64; 20] = [
    377.80, 365.21, 352.62, 340.02, 327.43, 314.84, 302.24, 264.46, 226.68, 188.90, 0.0, -40.34,
    -80.34, -136.11, -216.52, -335.19, -528.77, -883.40, -2462.17, -16540.98,
];

/// Torque ratio of the converter over its speed ratio.
pub const CONVERTER_TORQUE_RATIO: Table = Table {
    x: &SPEED_RATIO,
    y: &TORQUE_RATIO,
};
/// Pump torque at 1000 rpm over the speed ratio \[Nm\].
pub const CONVERTER_MP1000_NM: Table = Table {
    x: &SPEED_RATIO,
    y: &MP1000_NM,
};

/// Moment of inertia of the six wheels with tyres (275/70 R22.5), about 10 kg m² each (assumed) [kg m²].
pub const WHEEL_INERTIA_KG_M2: f64 = 60.0;
/// Torque capacity of the closed lock-up clutch (about twice the engine's plateau, assumed) \[Nm\].
pub const LOCKUP_CAPACITY_NM: f64 = 2500.0;
/// Time over which the lock-up clutch's capacity ramps up while it engages (assumed) \[s\].
pub const LOCKUP_ENGAGE_TIME_S: f64 = 0.5;
/// Turbine speed from which the lock-up clutch engages in 2nd-6th gear (assumed) \[rpm\].
pub const LOCKUP_ON_RPM: f64 = 900.0;
/// Turbine speed below which the lock-up clutch opens (assumed) \[rpm\].
pub const LOCKUP_OFF_RPM: f64 = 750.0;
/// No upshift within this time after a shift ended (assumed: against hunting) \[s\].
pub const UPSHIFT_LOCKOUT_S: f64 = 1.0;
/// Upshift line at released accelerator, on the turbine speed (assumed) \[rpm\] ...
pub const UPSHIFT_BASE_RPM: f64 = 1250.0;
/// ... rising by this much at full accelerator (assumed, to 2000 rpm, below the rated 2200 rpm) \[rpm\].
pub const UPSHIFT_PER_PEDAL_RPM: f64 = 750.0;
/// A downshift goes to a gear whose turbine speed stays this far below the upshift line (assumed) \[rpm\].
pub const DOWNSHIFT_MARGIN_RPM: f64 = 300.0;
/// Lowest engine speed the integration lets the engine reach \[rpm\] (the governor keeps it near idle).
const MIN_ENGINE_SPEED_RPM: f64 = 100.0;

/// Allowed ranges of the bus's parameters.
pub mod ranges {
    use crate::common::ParamRange;

    /// `mass` \[kg\]: an empty solo bus (~11 t) to its 20 t technical limit.
    pub const MASS: ParamRange = ParamRange::new("mass", 10_000.0, 20_000.0, "kg");
    /// `final_drive` \[1\].
    pub const FINAL_DRIVE: ParamRange = ParamRange::new("final_drive", 4.0, 7.5, "1");
    /// `tyre_radius` \[m\].
    pub const TYRE_RADIUS: ParamRange = ParamRange::new("tyre_radius", 0.40, 0.55, "m");
    /// `drag_area` \[m²\].
    pub const DRAG_AREA: ParamRange = ParamRange::new("drag_area", 2.0, 10.0, "m2");
    /// `rolling_resistance` \[1\].
    pub const ROLLING_RESISTANCE: ParamRange =
        ParamRange::new("rolling_resistance", 0.003, 0.015, "1");
    /// `air_density` [kg/m³].
    pub const AIR_DENSITY: ParamRange = ParamRange::new("air_density", 1.0, 1.4, "kg/m3");
    /// `driveline_efficiency` \[1\].
    pub const DRIVELINE_EFFICIENCY: ParamRange =
        ParamRange::new("driveline_efficiency", 0.8, 1.0, "1");
    /// `max_brake_deceleration` [m/s²].
    pub const MAX_BRAKE_DECELERATION: ParamRange =
        ParamRange::new("max_brake_deceleration", 3.0, 8.0, "m/s2");
    /// `brake_time_constant` \[s\]; 0 = no lag.
    pub const BRAKE_TIME_CONSTANT: ParamRange =
        ParamRange::new("brake_time_constant", 0.0, 1.0, "s");
    /// `shift_time` \[s\].
    pub const SHIFT_TIME: ParamRange = ParamRange::new("shift_time", 0.2, 2.0, "s");
    /// `internal_step` \[s\]: 0.2-5 ms keeps the explicit integration of the engine on the converter stable.
    pub const INTERNAL_STEP: ParamRange = ParamRange::new("internal_step", 2e-4, 5e-3, "s");

    /// Every range, in the order of [`super::CityBusParams`].
    pub const ALL: [ParamRange; 11] = [
        MASS,
        FINAL_DRIVE,
        TYRE_RADIUS,
        DRAG_AREA,
        ROLLING_RESISTANCE,
        AIR_DENSITY,
        DRIVELINE_EFFICIENCY,
        MAX_BRAKE_DECELERATION,
        BRAKE_TIME_CONSTANT,
        SHIFT_TIME,
        INTERNAL_STEP,
    ];
}

/// The bus's parameters (each field's FMU name is its range's `parameter`).
#[derive(Debug, Clone, PartialEq)]
pub struct CityBusParams {
    /// `mass` \[kg\]: 18 000, the Citaro's maximum permissible gross vehicle weight (Citaro technical
    /// information, 2-door solo bus).
    pub mass_kg: f64,
    /// `final_drive`: 5.77, the Euro VI Citaro's standard rear-axle ratio with the OM 936 h.
    pub final_drive: f64,
    /// `tyre_radius` \[m\]: 0.465, the dynamic radius of VECTO's AT bus test (the Citaro runs 275/70 R22.5).
    pub tyre_radius_m: f64,
    /// `drag_area` Cd·A \[m²\]: 4.8 = Cd 0.65 (assumed, within the 0.6-0.8 of city buses) x 7.4 m² (2.55 m
    /// wide x 2.9 m from the ground clearance to the 3.08 m roof).
    pub drag_area_m2: f64,
    /// `rolling_resistance`: 0.007 (assumed: EU tyre label class D for C3 tyres, 6.1-7.0 N/kN).
    pub rolling_resistance: f64,
    /// `air_density` [kg/m³]: 1.225 (ISO standard atmosphere).
    pub air_density_kg_m3: f64,
    /// `driveline_efficiency` from the converter's turbine to the wheels: 0.92 (assumed: planetary gearbox
    /// about 0.96 x drive axle about 0.96).
    pub driveline_efficiency: f64,
    /// `max_brake_deceleration` at 100 % brake pedal [m/s²]: 5.0 (UN R13 type-0 test for M3 vehicles).
    pub max_brake_deceleration_mps2: f64,
    /// `brake_time_constant` \[s\]: 0.3, an air brake reaching 75 % of its pressure in 0.4 s (UN R13 Annex 6
    /// allows 0.6 s).
    pub brake_time_constant_s: f64,
    /// `shift_time` \[s\]: 0.8, VECTO's default powershift time.
    pub shift_time_s: f64,
    /// `internal_step` \[s\]: 0.001.
    pub internal_step_s: f64,
}

impl CityBusParams {
    /// The defaults, usable in `const` context (the FMU's start values).
    pub const DEFAULT: Self = Self {
        mass_kg: 18_000.0,
        final_drive: 5.77,
        tyre_radius_m: 0.465,
        drag_area_m2: 4.8,
        rolling_resistance: 0.007,
        air_density_kg_m3: 1.225,
        driveline_efficiency: 0.92,
        max_brake_deceleration_mps2: 5.0,
        brake_time_constant_s: 0.3,
        shift_time_s: 0.8,
        internal_step_s: 0.001,
    };

    /// The values in the order of [`ranges::ALL`].
    pub fn values(&self) -> [f64; 11] {
        [
            self.mass_kg,
            self.final_drive,
            self.tyre_radius_m,
            self.drag_area_m2,
            self.rolling_resistance,
            self.air_density_kg_m3,
            self.driveline_efficiency,
            self.max_brake_deceleration_mps2,
            self.brake_time_constant_s,
            self.shift_time_s,
            self.internal_step_s,
        ]
    }

    /// Refuses a parameter outside its range, naming it.
    pub fn validate(&self) -> Result<(), ParamError> {
        ranges::ALL
            .iter()
            .zip(self.values())
            .try_for_each(|(range, value)| range.check(value))
    }
}

impl Default for CityBusParams {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// The driver's inputs for one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CityBusInputs {
    /// Accelerator pedal \[fraction\], 0-1 (clamped; NaN read as 0).
    pub accelerator: f64,
    /// Brake pedal \[fraction\], 0-1 (clamped; NaN read as 0).
    pub brake: f64,
    /// Road grade \[fraction, rise over run\], positive uphill.
    pub road_grade: f64,
}

/// What the bus shows after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CityBusOutputs {
    /// Speed [m/s], never negative.
    pub speed_mps: f64,
    /// Acceleration over the last internal step [m/s²].
    pub acceleration_mps2: f64,
    /// Distance travelled \[m\].
    pub distance_m: f64,
    /// Gear, 1-6 (the old gear while a powershift runs; never neutral).
    pub gear: i32,
    /// Engine speed \[rpm\].
    pub engine_speed_rpm: f64,
    /// Engine torque at the crankshaft \[Nm\] (negative: engine braking).
    pub engine_torque_nm: f64,
    /// Whether the converter's lock-up clutch is closed.
    pub converter_locked: bool,
    /// Whether a powershift runs.
    pub shift_in_progress: bool,
}

/// State of the converter's lock-up clutch.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Lockup {
    /// Open: the converter transmits.
    Open,
    /// Closing: slipping with this torque capacity \[Nm\].
    Engaging { capacity_nm: f64 },
    /// Closed: engine and turbine turn together.
    Locked,
}

/// A powershift in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shift {
    from: u8,
    to: u8,
    elapsed_steps: u64,
}

/// The city bus. Starts at rest in 1st gear, engine idling, converter open.
#[derive(Debug, Clone, PartialEq)]
pub struct CityBus {
    params: CityBusParams,
    engine: DieselEngine,
    road: RoadLoad,

    // Constants folded at construction.
    step_s: f64,
    /// Mass plus the wheels' inertia [kg].
    equivalent_mass_kg: f64,
    brake_lag: f64,
    /// Brake force at full pedal \[N\].
    full_brake_n: f64,
    shift_steps: u64,
    lockout_steps: u64,
    /// Lock-up capacity gained per step \[Nm\].
    lockup_ramp_nm: f64,

    // State.
    steps: u64,
    speed_mps: f64,
    acceleration_mps2: f64,
    distance_m: f64,
    engine_speed_rpm: f64,
    engine_torque_nm: f64,
    brake_force_n: f64,
    gear: u8,
    shift: Option<Shift>,
    lockup: Lockup,
    last_shift_end_step: u64,
}

/// Ratio of `gear` (1-6).
fn ratio(gear: u8) -> f64 {
    GEAR_RATIOS[usize::from(gear.clamp(1, GEAR_COUNT)) - 1]
}

impl CityBus {
    /// Validates `params` and builds the bus at rest.
    pub fn new(params: CityBusParams) -> Result<Self, ParamError> {
        params.validate()?;
        let step_s = params.internal_step_s;
        let radius = params.tyre_radius_m;
        Ok(Self {
            engine: DieselEngine::new(ENGINE, step_s),
            road: RoadLoad::new(
                params.mass_kg,
                params.rolling_resistance,
                params.drag_area_m2,
                params.air_density_kg_m3,
            ),
            step_s,
            equivalent_mass_kg: params.mass_kg + WHEEL_INERTIA_KG_M2 / (radius * radius),
            brake_lag: lag_factor(step_s, params.brake_time_constant_s),
            full_brake_n: params.mass_kg * params.max_brake_deceleration_mps2,
            shift_steps: steps_for(params.shift_time_s, step_s).max(1),
            lockout_steps: steps_for(UPSHIFT_LOCKOUT_S, step_s),
            lockup_ramp_nm: LOCKUP_CAPACITY_NM * step_s / LOCKUP_ENGAGE_TIME_S,
            steps: 0,
            speed_mps: 0.0,
            acceleration_mps2: 0.0,
            distance_m: 0.0,
            engine_speed_rpm: ENGINE.idle_speed_rpm,
            engine_torque_nm: 0.0,
            brake_force_n: 0.0,
            gear: 1,
            shift: None,
            lockup: Lockup::Open,
            last_shift_end_step: 0,
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &CityBusParams {
        &self.params
    }

    /// Time of the current state \[s\].
    pub fn time_s(&self) -> f64 {
        self.steps as f64 * self.step_s
    }

    /// The outputs at the current time.
    pub fn outputs(&self) -> CityBusOutputs {
        CityBusOutputs {
            speed_mps: self.speed_mps,
            acceleration_mps2: self.acceleration_mps2,
            distance_m: self.distance_m,
            gear: i32::from(self.gear),
            engine_speed_rpm: self.engine_speed_rpm,
            engine_torque_nm: self.engine_torque_nm,
            converter_locked: self.lockup == Lockup::Locked,
            shift_in_progress: self.shift.is_some(),
        }
    }

    /// Gearbox ratio now and its rate of change [1/s] (non-zero during a shift).
    fn gearbox_ratio(&self) -> (f64, f64) {
        match self.shift {
            None => (ratio(self.gear), 0.0),
            Some(shift) => {
                let (from, to) = (ratio(shift.from), ratio(shift.to));
                let fraction = shift.elapsed_steps as f64 / self.shift_steps as f64;
                (
                    from + (to - from) * fraction,
                    (to - from) / (self.shift_steps as f64 * self.step_s),
                )
            }
        }
    }

    /// Turbine (gearbox input) speed \[rpm\] at `speed_mps` through a gearbox ratio.
    fn turbine_rpm(&self, speed_mps: f64, gearbox_ratio: f64) -> f64 {
        speed_mps * gearbox_ratio * self.params.final_drive
            / self.params.tyre_radius_m
            / RAD_PER_S_PER_RPM
    }

    /// Advances the bus by one internal step with `inputs` held.
    pub fn step(&mut self, inputs: &CityBusInputs) {
        let accelerator = clamp_fraction(inputs.accelerator);
        let brake = clamp_fraction(inputs.brake);
        self.road.set_grade(inputs.road_grade);
        let dt = self.step_s;
        let radius = self.params.tyre_radius_m;
        let efficiency = self.params.driveline_efficiency;
        let inertia = ENGINE.inertia_kg_m2;

        let (gearbox_ratio, ratio_rate) = self.gearbox_ratio();
        let total_ratio = gearbox_ratio * self.params.final_drive;
        let total_ratio_rate = ratio_rate * self.params.final_drive;
        let speed_mps = self.speed_mps;

        let engine_torque_nm = self.engine.torque_nm(accelerator, self.engine_speed_rpm);
        self.brake_force_n += (brake * self.full_brake_n - self.brake_force_n) * self.brake_lag;
        let resistance_n = self.road.resistance_n(speed_mps) + self.brake_force_n;
        // Losses act against the power flow: the wheels get η of a driving torque, the engine 1/η of a
        // dragging one.
        let efficiency_for = |torque_nm: f64| {
            if torque_nm >= 0.0 {
                efficiency
            } else {
                1.0 / efficiency
            }
        };

        let new_speed_mps = match self.lockup {
            Lockup::Locked => {
                let eta = efficiency_for(engine_torque_nm);
                let mass_kg = self.equivalent_mass_kg
                    + eta * inertia * total_ratio * total_ratio / (radius * radius);
                // The engine's speed follows the ratio: while it changes, J_e ω_e dG/dt / G is torque the
                // engine's inertia gives (upshift) or takes (downshift).
                let shift_inertia_nm = inertia * speed_mps * total_ratio_rate / radius;
                let drive_n = eta * total_ratio / radius * (engine_torque_nm - shift_inertia_nm);
                advance_speed(speed_mps, drive_n - resistance_n, dt, mass_kg)
            }
            Lockup::Open | Lockup::Engaging { .. } => {
                let engine_rad_s = self.engine_speed_rpm * RAD_PER_S_PER_RPM;
                let turbine_rad_s = total_ratio * speed_mps / radius;
                let speed_ratio = turbine_rad_s / engine_rad_s;
                let pump_scale = (self.engine_speed_rpm / 1000.0).powi(2);
                let pump_nm = CONVERTER_MP1000_NM.at(speed_ratio) * pump_scale;
                let turbine_nm = CONVERTER_TORQUE_RATIO.at(speed_ratio) * pump_nm;
                let slip_before = engine_rad_s - turbine_rad_s;
                let lockup_nm = match self.lockup {
                    Lockup::Engaging { capacity_nm } => capacity_nm * slip_before.signum(),
                    _ => 0.0,
                };
                let new_engine_rad_s = (engine_rad_s
                    + (engine_torque_nm - pump_nm - lockup_nm) / inertia * dt)
                    .max(MIN_ENGINE_SPEED_RPM * RAD_PER_S_PER_RPM);
                let output_nm = turbine_nm + lockup_nm;
                let drive_n = efficiency_for(output_nm) * total_ratio / radius * output_nm;
                let new_speed_mps = advance_speed(
                    speed_mps,
                    drive_n - resistance_n,
                    dt,
                    self.equivalent_mass_kg,
                );
                self.engine_speed_rpm = new_engine_rad_s / RAD_PER_S_PER_RPM;
                if matches!(self.lockup, Lockup::Engaging { .. }) {
                    let slip_after = new_engine_rad_s - total_ratio * new_speed_mps / radius;
                    if slip_before * slip_after <= 0.0 {
                        self.lockup = Lockup::Locked;
                    }
                }
                new_speed_mps
            }
        };

        self.steps += 1;
        self.acceleration_mps2 = (new_speed_mps - speed_mps) / dt;
        self.distance_m += 0.5 * (speed_mps + new_speed_mps) * dt;
        self.speed_mps = new_speed_mps;
        self.engine_torque_nm = engine_torque_nm;
        self.update_discrete(accelerator);
    }

    /// Shift progress, lock-up clutch and gear selection for the new time.
    fn update_discrete(&mut self, accelerator: f64) {
        if let Some(shift) = &mut self.shift {
            shift.elapsed_steps += 1;
            if shift.elapsed_steps >= self.shift_steps {
                self.gear = shift.to;
                self.shift = None;
                self.last_shift_end_step = self.steps;
            }
        }
        let (gearbox_ratio, _) = self.gearbox_ratio();
        let turbine_rpm = self.turbine_rpm(self.speed_mps, gearbox_ratio);
        let heading_to_first = self.shift.map_or(self.gear, |s| s.to) == 1;
        self.lockup = match self.lockup {
            Lockup::Locked if heading_to_first || turbine_rpm < LOCKUP_OFF_RPM => Lockup::Open,
            Lockup::Open
                if self.shift.is_none() && self.gear >= 2 && turbine_rpm >= LOCKUP_ON_RPM =>
            {
                Lockup::Engaging { capacity_nm: 0.0 }
            }
            Lockup::Engaging { .. }
                if self.shift.is_some() || self.gear < 2 || turbine_rpm < LOCKUP_OFF_RPM =>
            {
                Lockup::Open
            }
            Lockup::Engaging { capacity_nm } => Lockup::Engaging {
                capacity_nm: (capacity_nm + self.lockup_ramp_nm).min(LOCKUP_CAPACITY_NM),
            },
            other => other,
        };
        if self.shift.is_none() {
            if let Some(to) = self.selected_gear(accelerator) {
                self.shift = Some(Shift {
                    from: self.gear,
                    to,
                    elapsed_steps: 0,
                });
                if to == 1 && self.lockup == Lockup::Locked {
                    self.lockup = Lockup::Open;
                }
            }
        }
        if self.lockup == Lockup::Locked {
            let (gearbox_ratio, _) = self.gearbox_ratio();
            self.engine_speed_rpm = self.turbine_rpm(self.speed_mps, gearbox_ratio);
        }
    }

    /// The gear the shift schedule asks for, if it differs from the current one (see the module docs).
    fn selected_gear(&self, accelerator: f64) -> Option<u8> {
        let up_rpm = UPSHIFT_BASE_RPM + UPSHIFT_PER_PEDAL_RPM * accelerator;
        let lowest_after_upshift_rpm = 750.0 + 250.0 * accelerator;
        let turbine = |gear: u8| self.turbine_rpm(self.speed_mps, ratio(gear));
        let gear = self.gear;
        let lockout_over = self.steps >= self.last_shift_end_step + self.lockout_steps;
        if gear < GEAR_COUNT
            && lockout_over
            && turbine(gear) > up_rpm
            && turbine(gear + 1) >= lowest_after_upshift_rpm
        {
            return Some(gear + 1);
        }
        (1..gear).find(|&lower| turbine(lower) <= up_rpm - DOWNSHIFT_MARGIN_RPM)
    }
}

#[cfg(test)]
mod tests;
