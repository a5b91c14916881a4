//! The driver's dynamic state (the FMU state's driver part): a driver restored from a snapshot into a fresh
//! driver built with the same settings computes, bit for bit, what the saved one goes on computing; states that
//! do not fit are refused and change nothing.

mod common;

use common::{inputs_at, reference_truck, shipped_model, staircase, Plant};
use driver_model::{
    mpc::MpcSettings, pi_ff::PiFfSettings, CommonSettings, ControllerKind, Driver, DriverOutputs,
    DriverSettings,
};

fn build(settings: &DriverSettings) -> Driver {
    if settings.controller == ControllerKind::Mpc {
        Driver::with_prediction_model(settings.clone(), &shipped_model())
    } else {
        Driver::new(settings.clone())
    }
    .expect("valid settings")
}

fn every_controller() -> Vec<(DriverSettings, &'static str)> {
    let with = |controller, human_limits| DriverSettings {
        controller,
        pi_ff: PiFfSettings {
            human_limits,
            ..PiFfSettings::DEFAULT
        },
        ..Default::default()
    };
    vec![
        (with(ControllerKind::Pid, true), "pid"),
        (with(ControllerKind::PiFeedForward, false), "pi_ff"),
        (with(ControllerKind::PiFeedForward, true), "pi_ff_human"),
        (with(ControllerKind::Mpc, true), "mpc"),
    ]
}

/// Drives `driver` and `plant` from sample `from` for `samples` samples of the step test.
fn drive(
    driver: &mut Driver,
    plant: &mut dyn Plant,
    from: usize,
    samples: usize,
) -> Vec<DriverOutputs> {
    let ts = driver.settings().common.sample_time_s;
    let step_s = driver.settings().common.preview_step_s;
    (from..from + samples)
        .map(|k| {
            let out = driver.sample(&inputs_at(&staircase, k as f64 * ts, step_s, plant));
            plant.advance(ts, out.accelerator_pedal_pct, out.brake_pedal_pct);
            out
        })
        .collect()
}

fn bits(outputs: &[DriverOutputs]) -> Vec<(u64, u64, i32)> {
    outputs
        .iter()
        .map(|o| {
            (
                o.accelerator_pedal_pct.to_bits(),
                o.brake_pedal_pct.to_bits(),
                o.active_pedal.value(),
            )
        })
        .collect()
}

#[test]
fn a_restored_driver_goes_on_bit_for_bit_for_every_controller() {
    for (settings, name) in every_controller() {
        let mut driver = build(&settings);
        let mut truck = reference_truck(None);
        // To 230 s, cruising at 25 m/s in top gear: the shifts behind, integrators and observer loaded.
        let saved_at = 11_500;
        drive(&mut driver, &mut truck, 0, saved_at);
        let state = driver.snapshot();
        let truck_at_save = truck.clone();
        // On to 330 s: the step down to 15 m/s with the brake, down-shifts, the stop, the foot moving.
        let reference = drive(&mut driver, &mut truck, saved_at, 5000);

        let mut restored = build(&settings);
        restored
            .restore(&state)
            .expect("the state fits a driver built alike");
        let mut truck = truck_at_save;
        let again = drive(&mut restored, &mut truck, saved_at, 5000);
        assert_eq!(bits(&again), bits(&reference), "{name}");
        assert!(
            reference.iter().any(|o| o.brake_pedal_pct > 0.0)
                && reference.iter().any(|o| o.accelerator_pedal_pct > 0.0),
            "{name}: the stretch after the save uses both pedals"
        );
        if let (Some(a), Some(b)) = (driver.mpc_stats(), restored.mpc_stats()) {
            assert_eq!(a, b, "{name}: the MPC's statistics carry over");
            assert!(a.samples > 16_000, "{name}: counted since the start");
        }
    }
}

#[test]
fn a_state_of_another_controller_is_refused_and_changes_nothing() {
    let controllers = every_controller();
    for (saved_settings, saved_name) in &controllers {
        let mut saved = build(saved_settings);
        drive(&mut saved, &mut reference_truck(None), 0, 500);
        let state = saved.snapshot();
        for (settings, name) in &controllers {
            if settings.controller == saved_settings.controller {
                continue;
            }
            let mut driver = build(settings);
            let mut truck = reference_truck(None);
            let before = drive(&mut driver, &mut truck, 0, 300);
            let outputs_before = driver.outputs();
            let error = driver
                .restore(&state)
                .expect_err("another controller's state");
            // The internal driver (no human limits) has no reaction delay: its shape differs first.
            assert!(
                error.contains("another controller") || error.contains("reaction delay"),
                "{error}"
            );
            assert_eq!(driver.outputs(), outputs_before, "{saved_name} into {name}");
            // And it drives on as if nothing had been tried: the same as an untouched twin.
            let mut twin = build(settings);
            let mut twin_truck = reference_truck(None);
            assert_eq!(
                bits(&drive(&mut twin, &mut twin_truck, 0, 300)),
                bits(&before)
            );
            assert_eq!(
                bits(&drive(&mut driver, &mut truck, 300, 300)),
                bits(&drive(&mut twin, &mut twin_truck, 300, 300)),
                "{saved_name} into {name}"
            );
        }
    }
}

#[test]
fn a_state_of_another_reaction_time_is_refused() {
    let settings = DriverSettings::default();
    let mut saved = build(&settings);
    drive(&mut saved, &mut reference_truck(None), 0, 100);
    let slower = DriverSettings {
        common: CommonSettings {
            reaction_time_s: settings.common.reaction_time_s * 2.0,
            ..settings.common
        },
        ..settings
    };
    let error = build(&slower)
        .restore(&saved.snapshot())
        .expect_err("another delay");
    assert!(error.contains("reaction delay"), "{error}");
}

#[test]
fn an_mpc_state_of_another_horizon_is_refused() {
    let settings = DriverSettings {
        controller: ControllerKind::Mpc,
        ..Default::default()
    };
    let mut saved = build(&settings);
    drive(&mut saved, &mut reference_truck(None), 0, 100);
    let shorter = DriverSettings {
        mpc: MpcSettings {
            horizon_s: 2.0,
            control_moves: 4,
            ..settings.mpc
        },
        ..settings
    };
    let mut other = build(&shorter);
    let untouched = other.snapshot();
    let error = other
        .restore(&saved.snapshot())
        .expect_err("a state of another horizon");
    assert!(
        error.contains("does not fit") && error.contains("mpc_horizon"),
        "{error}"
    );
    // Refused, it changed nothing: the driver drives on as an untouched twin.
    let mut twin = build(&shorter);
    twin.restore(&untouched).expect("its own state");
    assert_eq!(
        bits(&drive(&mut other, &mut reference_truck(None), 0, 50)),
        bits(&drive(&mut twin, &mut reference_truck(None), 0, 50))
    );
}

#[test]
fn an_mpc_state_of_other_control_moves_is_refused() {
    let settings = DriverSettings {
        controller: ControllerKind::Mpc,
        ..Default::default()
    };
    let mut saved = build(&settings);
    drive(&mut saved, &mut reference_truck(None), 0, 100);
    let fewer = DriverSettings {
        mpc: MpcSettings {
            control_moves: settings.mpc.control_moves - 1,
            ..settings.mpc
        },
        ..settings
    };
    let error = build(&fewer)
        .restore(&saved.snapshot())
        .expect_err("a state of other control moves");
    assert!(error.contains("control moves"), "{error}");
}
