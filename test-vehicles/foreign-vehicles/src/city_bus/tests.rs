//! The city bus's physics, one behaviour per test.

use super::*;
use crate::common::GRAVITY_MPS2;

fn bus() -> CityBus {
    CityBus::new(CityBusParams::DEFAULT).expect("valid defaults")
}

fn drive(bus: &mut CityBus, inputs: CityBusInputs, seconds: f64) {
    for _ in 0..steps_for(seconds, bus.step_s) {
        bus.step(&inputs);
    }
}

fn gas(accelerator: f64) -> CityBusInputs {
    CityBusInputs {
        accelerator,
        ..CityBusInputs::default()
    }
}

#[test]
fn every_table_is_consistent() {
    assert!(ENGINE.is_consistent());
    assert!(CONVERTER_TORQUE_RATIO.is_well_formed());
    assert!(CONVERTER_MP1000_NM.is_well_formed());
}

#[test]
fn defaults_are_valid_and_a_bad_value_names_its_parameter() {
    CityBusParams::DEFAULT.validate().expect("valid");
    let error = CityBus::new(CityBusParams {
        shift_time_s: 5.0,
        ..CityBusParams::DEFAULT
    })
    .unwrap_err();
    assert_eq!(error.parameter, "shift_time");
}

#[test]
fn engine_reaches_its_rated_power() {
    let power_kw = |rpm: f64| ENGINE.full_load_nm.at(rpm) * rpm * RAD_PER_S_PER_RPM / 1000.0;
    assert!(
        (power_kw(2200.0) - 220.0).abs() < 1.0,
        "{}",
        power_kw(2200.0)
    );
    assert!((0..=40)
        .map(|k| 1200.0 + 10.0 * f64::from(k))
        .all(|rpm| ENGINE.full_load_nm.at(rpm) == 1200.0));
}

#[test]
fn the_converter_multiplies_torque_at_stall() {
    // Held by the brake in 1st gear at full pedal: the engine settles where the pump absorbs its torque
    // (the stall speed) and the turbine gives 1.8 times that torque.
    let mut bus = bus();
    let inputs = CityBusInputs {
        accelerator: 1.0,
        brake: 1.0,
        road_grade: 0.0,
    };
    drive(&mut bus, inputs, 8.0);
    let out = bus.outputs();
    assert_eq!(out.speed_mps, 0.0);
    let pump_nm = 377.8 * (out.engine_speed_rpm / 1000.0).powi(2);
    assert!(
        (pump_nm - out.engine_torque_nm).abs() < 5.0,
        "{pump_nm} vs {}",
        out.engine_torque_nm
    );
    assert!(
        (1600.0..1900.0).contains(&out.engine_speed_rpm),
        "stall speed {}",
        out.engine_speed_rpm
    );
    assert!(!out.converter_locked);
}

#[test]
fn released_brakes_let_the_bus_creep_in_gear() {
    let mut bus = bus();
    drive(&mut bus, gas(0.0), 20.0);
    let out = bus.outputs();
    assert!(
        out.speed_mps > 0.5 && out.speed_mps < 3.0,
        "creep {}",
        out.speed_mps
    );
    assert_eq!(out.gear, 1);
    assert!(
        (out.engine_speed_rpm - 600.0).abs() < 30.0,
        "{}",
        out.engine_speed_rpm
    );
}

#[test]
fn full_pedal_upshifts_through_every_gear_without_losing_traction() {
    let mut bus = bus();
    let mut gears = vec![1];
    let mut lowest_acceleration: f64 = f64::INFINITY;
    for _ in 0..steps_for(90.0, bus.step_s) {
        bus.step(&gas(1.0));
        let out = bus.outputs();
        if *gears.last().unwrap() != out.gear {
            gears.push(out.gear);
        }
        if out.speed_mps > 2.0 && out.speed_mps < 20.0 {
            lowest_acceleration = lowest_acceleration.min(out.acceleration_mps2);
        }
    }
    assert_eq!(gears, vec![1, 2, 3, 4, 5, 6], "one gear at a time");
    // A powershift keeps pulling: the acceleration never drops to coasting's (below zero).
    assert!(lowest_acceleration > 0.05, "{lowest_acceleration}");
}

#[test]
fn the_lockup_clutch_closes_in_second_gear_and_ties_engine_to_turbine() {
    let mut bus = bus();
    let mut locked_in_first = false;
    let mut locked_at = None;
    for k in 0..steps_for(30.0, bus.step_s) {
        bus.step(&gas(0.5));
        let out = bus.outputs();
        locked_in_first |= out.converter_locked && out.gear == 1 && !out.shift_in_progress;
        if out.converter_locked && locked_at.is_none() {
            locked_at = Some(k);
        }
    }
    assert!(!locked_in_first);
    assert!(locked_at.is_some());
    let out = bus.outputs();
    assert!(out.converter_locked);
    let turbine = bus.turbine_rpm(out.speed_mps, ratio(bus.gear));
    assert!((out.engine_speed_rpm - turbine).abs() < 1e-6);
}

/// Puts the bus at `speed_mps` in `gear` with the converter locked and the engine turning with it.
fn cruising(speed_mps: f64, gear: u8) -> CityBus {
    let mut bus = bus();
    bus.speed_mps = speed_mps;
    bus.gear = gear;
    bus.lockup = Lockup::Locked;
    bus.engine_speed_rpm = bus.turbine_rpm(speed_mps, ratio(gear));
    bus
}

#[test]
fn settled_speed_in_top_gear_balances_the_road_load() {
    // Locked in 6th at a constant part pedal, the bus settles where the wheel force of the engine's torque
    // at that speed equals rolling resistance plus drag.
    let p = CityBusParams::DEFAULT;
    let pedal = 0.35;
    let total_ratio = GEAR_RATIOS[5] * p.final_drive;
    let surplus_n = |v: f64| {
        let rpm = v * total_ratio / p.tyre_radius_m / RAD_PER_S_PER_RPM;
        let motoring = ENGINE.motoring_nm.at(rpm);
        let torque = motoring + pedal * (ENGINE.full_load_nm.at(rpm) - motoring);
        torque * total_ratio * p.driveline_efficiency / p.tyre_radius_m
            - p.mass_kg * GRAVITY_MPS2 * p.rolling_resistance
            - 0.5 * p.air_density_kg_m3 * p.drag_area_m2 * v * v
    };
    let settled_mps = crate::common::bisect(surplus_n, 12.0, 30.0);
    let mut bus = cruising(0.98 * settled_mps, 6);
    drive(&mut bus, gas(pedal), 500.0);
    let out = bus.outputs();
    assert_eq!(out.gear, 6);
    assert!(out.converter_locked);
    assert!(
        (out.speed_mps - settled_mps).abs() < 0.002 * settled_mps,
        "{} vs {settled_mps}",
        out.speed_mps
    );
}

#[test]
fn full_brake_decelerates_at_the_maximum_after_the_air_brake_builds_up() {
    let mut bus = bus();
    drive(&mut bus, gas(1.0), 40.0);
    let inputs = CityBusInputs {
        brake: 1.0,
        ..CityBusInputs::default()
    };
    drive(&mut bus, inputs, 0.05);
    let early = -bus.outputs().acceleration_mps2;
    drive(&mut bus, inputs, 1.5);
    let out = bus.outputs();
    assert!(out.speed_mps > 1.0);
    let decel = -out.acceleration_mps2;
    assert!(early < 2.0, "the brake builds up: {early}");
    // 5 m/s² of brakes plus road load, less what the converter or the driveline pushes.
    assert!((decel - 5.0).abs() < 0.3, "{decel}");
}

#[test]
fn braking_to_a_stop_ends_in_first_gear() {
    let mut bus = bus();
    drive(&mut bus, gas(0.6), 40.0);
    assert!(bus.outputs().gear >= 4);
    let inputs = CityBusInputs {
        brake: 0.4,
        ..CityBusInputs::default()
    };
    drive(&mut bus, inputs, 15.0);
    let out = bus.outputs();
    assert_eq!(out.speed_mps, 0.0);
    assert_eq!(out.gear, 1);
    assert!(!out.converter_locked);
    assert!((out.engine_speed_rpm - 600.0).abs() < 30.0);
}

#[test]
fn kick_down_skips_gears() {
    // 45 km/h in 6th: flooring the pedal asks for the lowest gear 300 rpm below the 2000 rpm upshift line,
    // 4th (3rd would turn 2100 rpm).
    let mut bus = cruising(12.5, 6);
    bus.step(&gas(1.0));
    let shift = bus.shift.expect("a downshift starts");
    assert_eq!((shift.from, shift.to), (6, 4));
}

#[test]
fn releasing_the_pedal_upshifts_and_pressing_it_downshifts_with_hysteresis() {
    let mut bus = cruising(8.0, 4);
    // 987 rpm in 4th: at a light pedal 3rd (1401 rpm) is above the downshift limit, so 4th holds ...
    for _ in 0..100 {
        bus.step(&gas(0.3));
    }
    assert!(bus.shift.is_none());
    // ... at three quarters it is below it: down to 3rd.
    bus.step(&gas(0.75));
    assert_eq!(bus.shift.map(|s| s.to), Some(3));
}

#[test]
fn same_inputs_give_the_same_trace() {
    let run = || {
        let mut bus = bus();
        drive(&mut bus, gas(0.8), 20.0);
        bus.outputs()
    };
    assert_eq!(run(), run());
}
