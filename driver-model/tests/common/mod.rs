//! Test plant and helpers: a 40 t truck with the 9 L engine and a 12-speed AMT (figures from
//! the truck table in `docs/references.md`), deliberately a little different from the feed-forward's model (rolling resistance,
//! efficiency, rotating mass, torque lag, full-load curve) so that the feedback has something to correct.
#![allow(dead_code)]

use std::f64::consts::PI;

use driver_model::{
    Driver, DriverInputs, DriverOutputs, DriverSettings, IdentifiedModel, PREVIEW_POINTS,
};
use vehicle_model::{ReferenceTruck, TruckInputs, TruckParams};

/// What a driver drives: one driver sample at a time.
pub trait Plant {
    fn speed_mps(&self) -> f64;
    fn gear(&self) -> i32;
    fn engine_speed_rpm(&self) -> f64;
    /// Advances by `duration_s` with the pedals held [%].
    fn advance(&mut self, duration_s: f64, accelerator_pct: f64, brake_pct: f64);
}

impl Plant for Truck {
    fn speed_mps(&self) -> f64 {
        self.speed_mps
    }
    fn gear(&self) -> i32 {
        self.gear
    }
    fn engine_speed_rpm(&self) -> f64 {
        Truck::engine_speed_rpm(self)
    }
    fn advance(&mut self, duration_s: f64, accelerator_pct: f64, brake_pct: f64) {
        let substeps = (duration_s / 0.005).round().max(1.0) as usize;
        for _ in 0..substeps {
            self.step(duration_s / substeps as f64, accelerator_pct, brake_pct);
        }
    }
}

impl Plant for ReferenceTruck {
    fn speed_mps(&self) -> f64 {
        self.outputs().speed_mps
    }
    fn gear(&self) -> i32 {
        self.outputs().gear
    }
    fn engine_speed_rpm(&self) -> f64 {
        self.outputs().engine_speed_rpm
    }
    fn advance(&mut self, duration_s: f64, accelerator_pct: f64, brake_pct: f64) {
        let steps = (duration_s / self.params().internal_step_s).round() as usize;
        let inputs = TruckInputs {
            accelerator_pedal_pct: accelerator_pct,
            brake_pedal_pct: brake_pct,
            road_grade: 0.0,
        };
        for _ in 0..steps {
            self.step(&inputs);
        }
    }
}

/// The reference truck of issue 2 with its defaults (40 t, 9 L), optionally with a neutral fault.
pub fn reference_truck(neutral_fault_s: Option<(f64, f64)>) -> ReferenceTruck {
    let (start_s, duration_s) = neutral_fault_s.map_or((0.0, 0.0), |(from, to)| (from, to - from));
    ReferenceTruck::new(TruckParams {
        fault_neutral_start_s: start_s,
        fault_neutral_duration_s: duration_s,
        ..TruckParams::default()
    })
    .expect("valid truck")
}

/// Scania GRS900 ratios (truck table).
const GEAR_RATIOS: [f64; 12] = [
    11.27, 9.14, 7.17, 5.81, 4.62, 3.75, 3.01, 2.44, 1.91, 1.55, 1.28, 1.00,
];
const FINAL_DRIVE: f64 = 2.64;
const TYRE_RADIUS_M: f64 = 0.492;
const MASS_KG: f64 = 40_000.0;
/// Wheels, driveline and engine inertia as extra mass.
const ROTATING_MASS_FACTOR: f64 = 1.05;
const ROLLING_RESISTANCE: f64 = 0.0060;
const CDA_M2: f64 = 5.3;
const AIR_DENSITY: f64 = 1.2;
const DRIVELINE_EFFICIENCY: f64 = 0.95;
const TORQUE_LAG_S: f64 = 0.3;
const IDLE_RPM: f64 = 600.0;
const UPSHIFT_RPM: f64 = 1700.0;
const DOWNSHIFT_RPM: f64 = 950.0;
const TARGET_MIN_RPM: f64 = 1100.0;
const START_GEAR: i32 = 2;
const SHIFT_NEUTRAL_S: f64 = 0.5;
const SHIFT_LOCKOUT_S: f64 = 2.0;
const FULL_BRAKE_MPS2: f64 = 5.0;

/// DC09-like full-load curve: 1600 Nm at 1050-1300 rpm, 239 kW at 1900 rpm (VECTO generic shape).
const FULL_LOAD: [(f64, f64); 9] = [
    (600.0, 890.0),
    (800.0, 1245.0),
    (1050.0, 1600.0),
    (1300.0, 1600.0),
    (1500.0, 1470.0),
    (1700.0, 1320.0),
    (1900.0, 1200.0),
    (2100.0, 700.0),
    (2200.0, 0.0),
];

fn full_load_torque_nm(rpm: f64) -> f64 {
    let rpm = rpm.clamp(FULL_LOAD[0].0, FULL_LOAD[FULL_LOAD.len() - 1].0);
    for pair in FULL_LOAD.windows(2) {
        let ((n0, t0), (n1, t1)) = (pair[0], pair[1]);
        if rpm <= n1 {
            return t0 + (t1 - t0) * (rpm - n0) / (n1 - n0);
        }
    }
    0.0
}

fn motoring_torque_nm(rpm: f64) -> f64 {
    -(100.0 + 0.1 * (rpm - IDLE_RPM).max(0.0))
}

fn total_ratio(gear: i32) -> f64 {
    GEAR_RATIOS[(gear - 1) as usize] * FINAL_DRIVE
}

fn rpm_in_gear(speed_mps: f64, gear: i32) -> f64 {
    speed_mps * total_ratio(gear) / TYRE_RADIUS_M * 60.0 / (2.0 * PI)
}

/// The point-mass truck.
#[derive(Debug, Clone)]
pub struct Truck {
    pub time_s: f64,
    pub speed_mps: f64,
    /// Engaged gear, 0 while shifting.
    pub gear: i32,
    pub grade: f64,
    engine_torque_nm: f64,
    shift_target: i32,
    shift_left_s: f64,
    since_shift_s: f64,
    /// A failed shift: inside this window [s] the gearbox sits in neutral, then engages the gear it had.
    pub neutral_fault_s: Option<(f64, f64)>,
}

impl Truck {
    /// At rest, in neutral.
    pub fn at_rest() -> Self {
        Self {
            time_s: 0.0,
            speed_mps: 0.0,
            gear: 0,
            grade: 0.0,
            engine_torque_nm: 0.0,
            shift_target: 0,
            shift_left_s: 0.0,
            since_shift_s: SHIFT_LOCKOUT_S,
            neutral_fault_s: None,
        }
    }

    pub fn engine_speed_rpm(&self) -> f64 {
        if self.gear == 0 {
            IDLE_RPM
        } else {
            rpm_in_gear(self.speed_mps, self.gear).max(IDLE_RPM)
        }
    }

    fn start_shift(&mut self, target: i32) {
        self.gear = 0;
        self.shift_target = target;
        self.shift_left_s = SHIFT_NEUTRAL_S;
    }

    fn gear_selector(&mut self, gas_pct: f64, dt: f64) {
        let faulty = self
            .neutral_fault_s
            .is_some_and(|(from, to)| self.time_s >= from && self.time_s < to);
        if faulty && self.gear != 0 {
            self.start_shift(self.gear);
        }
        if self.gear == 0 {
            if self.shift_target == 0 {
                // Parked in neutral: the gas engages the starting gear.
                if gas_pct > 0.0 {
                    self.start_shift(START_GEAR);
                }
                return;
            }
            self.shift_left_s -= dt;
            if self.shift_left_s <= 0.0 && !faulty {
                self.gear = self.shift_target;
                self.since_shift_s = 0.0;
            }
            return;
        }
        self.since_shift_s += dt;
        if self.since_shift_s < SHIFT_LOCKOUT_S {
            return;
        }
        let rpm = rpm_in_gear(self.speed_mps, self.gear);
        if rpm > UPSHIFT_RPM || (rpm < DOWNSHIFT_RPM && self.gear > START_GEAR) {
            // Algorithm 1 of the thesis: the highest gear that keeps the engine above the lower limit.
            let target = (START_GEAR..=12)
                .rev()
                .find(|&g| rpm_in_gear(self.speed_mps, g) >= TARGET_MIN_RPM)
                .unwrap_or(START_GEAR);
            if target != self.gear {
                self.start_shift(target);
            }
        }
    }

    /// Advances by `dt` with the pedals [%].
    pub fn step(&mut self, dt: f64, gas_pct: f64, brake_pct: f64) {
        self.gear_selector(gas_pct, dt);
        let rpm = self.engine_speed_rpm();
        // Like the reference truck: linear from motoring at 0 % to full load at 100 %.
        let motoring_nm = motoring_torque_nm(rpm);
        let wanted_nm = motoring_nm + gas_pct / 100.0 * (full_load_torque_nm(rpm) - motoring_nm);
        self.engine_torque_nm += (wanted_nm - self.engine_torque_nm) * dt / TORQUE_LAG_S;
        let traction_n = if self.gear == 0 {
            0.0
        } else {
            self.engine_torque_nm * total_ratio(self.gear) * DRIVELINE_EFFICIENCY / TYRE_RADIUS_M
        };
        let drag_n = 0.5 * AIR_DENSITY * CDA_M2 * self.speed_mps * self.speed_mps;
        let grade_n = MASS_KG * 9.81 * self.grade;
        let resisting_n =
            MASS_KG * 9.81 * ROLLING_RESISTANCE + brake_pct / 100.0 * FULL_BRAKE_MPS2 * MASS_KG;
        let driving_n = traction_n - drag_n - grade_n;
        if self.speed_mps <= 0.0 && driving_n <= resisting_n {
            // Static friction and brakes hold the truck.
            self.speed_mps = 0.0;
        } else {
            let acceleration = (driving_n - resisting_n) / (MASS_KG * ROTATING_MASS_FACTOR);
            self.speed_mps = (self.speed_mps + acceleration * dt).max(0.0);
        }
        self.time_s += dt;
    }
}

/// A tiny deterministic PRNG (xorshift64*), so the tests need no `rand`.
pub struct Xorshift(pub u64);

impl Xorshift {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One recorded driver sample.
#[derive(Debug, Clone, Copy)]
pub struct Record {
    pub time_s: f64,
    pub desired_mps: f64,
    pub speed_mps: f64,
    pub gear: i32,
    pub out: DriverOutputs,
}

/// The inputs for time `t_s` from a desired-speed function, with its preview.
pub fn inputs_at(
    desired: &dyn Fn(f64) -> f64,
    t_s: f64,
    preview_step_s: f64,
    plant: &dyn Plant,
) -> DriverInputs {
    let mut ahead = [0.0; PREVIEW_POINTS];
    for (k, point) in ahead.iter_mut().enumerate() {
        *point = desired(t_s + (k + 1) as f64 * preview_step_s);
    }
    DriverInputs {
        desired_speed_mps: desired(t_s),
        desired_speed_ahead_mps: ahead,
        speed_mps: plant.speed_mps(),
        gear: plant.gear(),
        engine_speed_rpm: plant.engine_speed_rpm(),
    }
}

/// Couples a driver (sampled at its own rate) with a plant for `duration_s`.
pub fn run(
    settings: DriverSettings,
    plant: &mut dyn Plant,
    desired: &dyn Fn(f64) -> f64,
    duration_s: f64,
) -> Vec<Record> {
    let driver = Driver::new(settings).expect("valid settings");
    run_driver(driver, plant, desired, duration_s)
}

/// The MPC's prediction model as the FMUs ship it: the simplified vehicle's model file.
pub fn shipped_model() -> IdentifiedModel {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fmu-vehicle/resources/simplified_model.json");
    IdentifiedModel::load(&path).expect("the shipped model file loads")
}

/// [`run`] with a driver that is already built (the MPC needs its model).
pub fn run_driver(
    mut driver: Driver,
    plant: &mut dyn Plant,
    desired: &dyn Fn(f64) -> f64,
    duration_s: f64,
) -> Vec<Record> {
    run_watched(&mut driver, plant, desired, duration_s, |_, _| {})
}

/// [`run_driver`] that shows `watch` the driver and the record after each sample (to read a controller's
/// estimates as the run goes).
pub fn run_watched(
    driver: &mut Driver,
    plant: &mut dyn Plant,
    desired: &dyn Fn(f64) -> f64,
    duration_s: f64,
    mut watch: impl FnMut(&Driver, &Record),
) -> Vec<Record> {
    let ts = driver.settings().common.sample_time_s;
    let step_s = driver.settings().common.preview_step_s;
    let samples = (duration_s / ts).round() as usize;
    let mut records = Vec::with_capacity(samples);
    for k in 0..samples {
        let t_s = k as f64 * ts;
        let out = driver.sample(&inputs_at(desired, t_s, step_s, plant));
        let record = Record {
            time_s: t_s,
            desired_mps: desired(t_s),
            speed_mps: plant.speed_mps(),
            gear: plant.gear(),
            out,
        };
        watch(driver, &record);
        records.push(record);
        plant.advance(ts, out.accelerator_pedal_pct, out.brake_pedal_pct);
    }
    records
}

/// The thesis's step test (Fig. 4.2): a staircase up to 25 m/s and back to 0 over 350 s.
pub fn staircase(t_s: f64) -> f64 {
    const LEVELS: [f64; 7] = [5.0, 10.0, 15.0, 20.0, 25.0, 15.0, 0.0];
    if t_s < 5.0 {
        return 0.0;
    }
    LEVELS[(((t_s - 5.0) / 50.0) as usize).min(LEVELS.len() - 1)]
}

/// A random desired-speed sequence: a new level (0-25 m/s) every 3-20 s.
pub fn random_levels(seed: u64, duration_s: f64) -> Vec<(f64, f64)> {
    let mut rng = Xorshift(seed);
    let mut levels = Vec::new();
    let mut t_s = 0.0;
    while t_s < duration_s {
        levels.push((t_s, 25.0 * rng.unit()));
        t_s += 3.0 + 17.0 * rng.unit();
    }
    levels
}

/// The level in force at `t_s`.
pub fn level_at(levels: &[(f64, f64)], t_s: f64) -> f64 {
    levels
        .iter()
        .take_while(|(from, _)| *from <= t_s)
        .last()
        .map_or(0.0, |(_, v)| *v)
}
