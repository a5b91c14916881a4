//! What the driver is given and what it does each sample: its inputs, their valid ranges, its outputs. A leaf
//! module (serde only), so that every other part of the driver can use these types.

use serde::{Deserialize, Serialize};

/// Number of preview inputs `desired_speed_ahead_1..=PREVIEW_POINTS`, `preview_step_s` apart (0.5 s: 5 s ahead).
pub const PREVIEW_POINTS: usize = 10;

/// Which pedal the foot is on, or that it is moving between them (FMU output `active_pedal`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[repr(i32)]
pub enum ActivePedal {
    /// At rest before the first press.
    None = 0,
    /// On the accelerator (it may be at 0 %: the foot rests on it).
    Accelerator = 1,
    /// On the brake (it may be at 0 %).
    Brake = 2,
    /// Between the pedals: both are at 0 %.
    Moving = 3,
}

impl ActivePedal {
    /// The FMU output value (0-3).
    pub fn value(self) -> i32 {
        self as i32
    }
}

/// What the driver is given every sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriverInputs {
    /// Desired speed now [m/s].
    pub desired_speed_mps: f64,
    /// Desired speed k x `preview_step_s` ahead [m/s], index k - 1. A negative or non-finite point means "not
    /// given": the driver repeats the point before it.
    pub desired_speed_ahead_mps: [f64; PREVIEW_POINTS],
    /// Measured vehicle speed [m/s].
    pub speed_mps: f64,
    /// Engaged gear, 0 = neutral.
    pub gear: i32,
    /// Engine speed \[rpm\].
    pub engine_speed_rpm: f64,
}

/// The valid range of one input, as the FMU declares it (`min`/`max`): the FMU clamps a value outside it into
/// it and warns once per instance and input, as the Vehicle does with its pedals. [`Driver::sample`](crate::Driver::sample) itself takes
/// any value (a value that is not finite keeps the previous one, see [`perception`](crate::perception)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputRange {
    /// The FMU variable (`desired_speed`; `desired_speed_ahead_k` for the preview points).
    pub name: &'static str,
    /// Smallest valid value, in `unit`.
    pub min: f64,
    /// Largest valid value, in `unit`.
    pub max: f64,
    /// The unit the FMU declares.
    pub unit: &'static str,
}

/// The valid range of each input. An input is clamped rather than refused: a master sends inputs every step, and
/// one odd value from a third-party plant must not stop a run.
pub mod input_ranges {
    use super::InputRange;

    /// `desired_speed` \[m/s\]: at most 100 m/s (360 km/h, above any road vehicle: a larger value is a unit
    /// error or garbage). Below 0 is no speed to drive at: it counts as 0, as it always has.
    pub const DESIRED_SPEED: InputRange = InputRange {
        name: "desired_speed",
        min: 0.0,
        max: 100.0,
        unit: "m/s",
    };
    /// `desired_speed_ahead_1` ... `desired_speed_ahead_10` \[m/s\]: as `desired_speed`, and -1 = "not given" (the
    /// driver repeats the point before). Any negative value means "not given"; one below -1 is clamped to -1, which
    /// keeps that meaning.
    pub const DESIRED_SPEED_AHEAD: InputRange = InputRange {
        name: "desired_speed_ahead_k",
        min: -1.0,
        max: 100.0,
        unit: "m/s",
    };
    /// `speed` \[m/s\]: a measured speed may be a little below 0 (sensor noise at standstill, a truck rolling
    /// back on a hill start), so down to -2 m/s passes unchanged; the driver drives forward only, and a faster
    /// roll-back is outside what it models.
    pub const SPEED: InputRange = InputRange {
        name: "speed",
        min: -2.0,
        max: 100.0,
        unit: "m/s",
    };
    /// `gear` (an Integer): 0 = neutral to 18, the most forward gears of a series truck gearbox (Eaton Fuller
    /// 18-speed). A reverse gear (negative) is clamped to 0: the driver drives forward only and treats it as
    /// no gear.
    pub const GEAR: InputRange = InputRange {
        name: "gear",
        min: 0.0,
        max: 18.0,
        unit: "1",
    };
    /// `engine_speed` \[rpm\]: 0 to 10 000 rpm, above the cut-off of any truck or car engine.
    pub const ENGINE_SPEED: InputRange = InputRange {
        name: "engine_speed",
        min: 0.0,
        max: 10_000.0,
        unit: "rpm",
    };

    /// Every input range.
    pub const ALL: [InputRange; 5] = [
        DESIRED_SPEED,
        DESIRED_SPEED_AHEAD,
        SPEED,
        GEAR,
        ENGINE_SPEED,
    ];
}

/// What the driver does every sample; held until the next sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DriverOutputs {
    /// Accelerator pedal position [%], 0-100.
    pub accelerator_pedal_pct: f64,
    /// Brake pedal position [%], 0-100.
    pub brake_pedal_pct: f64,
    /// Where the foot is.
    pub active_pedal: ActivePedal,
}
