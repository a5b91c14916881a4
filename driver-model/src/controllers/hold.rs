//! The `hold` controller: keeps the pedals at set positions whatever the driver perceives, for open-loop tests
//! of a vehicle model (a constant throttle, a constant brake). Its request goes through the human-limits stage
//! like every controller's: the pedals ramp to the set positions at the press rate, and with both set above 0
//! the foot stays on the pedal it pressed first (the brake on a tie), so one pedal at a time still holds.

use serde::{Deserialize, Serialize};

use super::{BuildContext, Controller, ControllerSettings, Sample};
use crate::human_limits::PedalRequest;
use crate::parameters::parameter_table;
use crate::{DriverSettings, SettingsError};

/// The pedal positions `hold` keeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HoldSettings {
    /// Accelerator pedal position held [%].
    pub accelerator_pct: f64,
    /// Brake pedal position held [%].
    pub brake_pct: f64,
}

impl HoldSettings {
    /// Both pedals released.
    pub const DEFAULT: Self = Self {
        accelerator_pct: 0.0,
        brake_pct: 0.0,
    };
}

impl Default for HoldSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl ControllerSettings for HoldSettings {}

parameter_table!(
    HoldSettings,
    hold,
    [
        real(
            accelerator_pct,
            "hold_accelerator",
            160,
            0.0,
            100.0,
            "%",
            "controller = hold: accelerator pedal position held, {range}"
        ),
        real(
            brake_pct,
            "hold_brake",
            161,
            0.0,
            100.0,
            "%",
            "controller = hold: brake pedal position held, {range}"
        ),
    ]
);

/// Asks for the same pedals every sample.
#[derive(Debug, Clone)]
pub struct HoldDriver {
    request: PedalRequest,
}

impl Controller for HoldDriver {
    const NAME: &'static str = "hold";
    const DESCRIPTION: &'static str =
        "Open loop: holds the pedals at hold_accelerator and hold_brake, one at a time; for tests";
    const TRACKS_SPEED: bool = false;
    type Settings = HoldSettings;
    // Nothing changes from one sample to the next.
    type State = ();

    fn new(settings: &DriverSettings, _context: &BuildContext<'_>) -> Result<Self, SettingsError> {
        Ok(Self {
            request: PedalRequest {
                accelerator_pct: settings.hold.accelerator_pct,
                brake_pct: settings.hold.brake_pct,
            },
        })
    }

    fn request(&mut self, _sample: &Sample<'_>) -> PedalRequest {
        self.request
    }

    fn reset(&mut self) {}

    fn snapshot(&self) {}

    fn restore(&mut self, _state: &()) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{ActivePedal, ControllerKind, Driver, DriverInputs, DriverOutputs, PREVIEW_POINTS};

    fn hold(accelerator_pct: f64, brake_pct: f64) -> DriverSettings {
        DriverSettings {
            controller: ControllerKind::Hold,
            hold: HoldSettings {
                accelerator_pct,
                brake_pct,
            },
            ..DriverSettings::DEFAULT
        }
    }

    /// Inputs that change every sample: a driver that tracked anything would answer them.
    fn busy_inputs(k: usize) -> DriverInputs {
        let wave = (k as f64 * 0.37).sin();
        DriverInputs {
            desired_speed_mps: 15.0 + 10.0 * wave,
            desired_speed_ahead_mps: [20.0 - 10.0 * wave; PREVIEW_POINTS],
            speed_mps: 12.0 - 5.0 * wave,
            gear: 1 + (k % 12) as i32,
            engine_speed_rpm: 1200.0 + 300.0 * wave,
        }
    }

    fn run(settings: DriverSettings, samples: usize) -> Vec<DriverOutputs> {
        let mut driver = Driver::new(settings).expect("valid settings");
        (0..samples)
            .map(|k| driver.sample(&busy_inputs(k)))
            .collect()
    }

    #[test]
    fn the_set_pedal_is_reached_at_the_press_rate_and_held_whatever_the_inputs() {
        let outputs = run(hold(30.0, 0.0), 200);
        // 100 %/s at 20 ms: 2 % per sample, so 30 % after 15 samples, then held.
        assert_eq!(outputs[0].accelerator_pedal_pct, 2.0);
        for (k, out) in outputs.iter().enumerate() {
            let expected = (2.0 * (k + 1) as f64).min(30.0);
            assert!(
                (out.accelerator_pedal_pct - expected).abs() < 1e-9,
                "sample {k}: {out:?}"
            );
            assert_eq!(out.brake_pedal_pct, 0.0);
        }
        assert_eq!(outputs[199].active_pedal, ActivePedal::Accelerator);
    }

    #[test]
    fn with_both_pedals_set_one_pedal_at_a_time_still_holds() {
        for (accelerator_pct, brake_pct, on_brake) in [(20.0, 40.0, true), (40.0, 20.0, false)] {
            let outputs = run(hold(accelerator_pct, brake_pct), 300);
            assert!(outputs
                .iter()
                .all(|o| o.accelerator_pedal_pct == 0.0 || o.brake_pedal_pct == 0.0));
            let last = outputs[299];
            if on_brake {
                assert_eq!(
                    (last.accelerator_pedal_pct, last.brake_pedal_pct),
                    (0.0, 40.0)
                );
            } else {
                assert_eq!(
                    (last.accelerator_pedal_pct, last.brake_pedal_pct),
                    (40.0, 0.0)
                );
            }
        }
    }

    #[test]
    fn by_default_no_pedal_is_pressed() {
        let outputs = run(DriverSettings::with_controller(ControllerKind::Hold), 100);
        assert!(outputs
            .iter()
            .all(|o| o.accelerator_pedal_pct == 0.0 && o.brake_pedal_pct == 0.0));
    }

    #[test]
    fn a_position_outside_0_to_100_is_refused_naming_its_parameter() {
        let error = hold(150.0, -1.0).validate().unwrap_err();
        assert_eq!(error.parameters(), ["hold_accelerator", "hold_brake"]);
    }

    #[test]
    fn hold_is_open_loop_and_not_a_default_suite_run() {
        assert!(!ControllerKind::Hold.tracks_speed());
        assert_eq!(
            ControllerKind::from_name("hold"),
            Some(ControllerKind::Hold)
        );
    }

    #[test]
    fn a_restored_hold_driver_goes_on_bit_for_bit() {
        let mut driver = Driver::new(hold(25.0, 0.0)).expect("valid");
        for k in 0..5 {
            driver.sample(&busy_inputs(k));
        }
        let state = driver.snapshot();
        let mut restored = Driver::new(hold(25.0, 0.0)).expect("valid");
        restored.restore(&state).expect("restores");
        for k in 5..30 {
            assert_eq!(
                driver.sample(&busy_inputs(k)),
                restored.sample(&busy_inputs(k))
            );
        }
    }
}
