//! The final stage every controller's pedal request goes through: one foot, two pedals.
//!
//! The limits hold by construction, whatever the controller asks for:
//! - the stage keeps one foot position and one pedal position; only the pedal under the foot can be above 0;
//! - the foot leaves a pedal only once that pedal is at 0, and reaches the other pedal `transfer_samples` driver
//!   samples later (at least `foot_transfer_time`), so the gap between one pedal reaching 0 and the other
//!   rising is never shorter;
//! - the pedal under the foot changes per sample by at most `+press_rate x Ts` (pressing) and
//!   `-release_rate x Ts` (releasing); a pedal the foot arrives on starts from 0.
//!
//! With the limits switched off (the thesis's internal driver) only the first property remains: the pedals step
//! to the request, and the foot jumps from one pedal to the other within one sample.

use serde::{Deserialize, Serialize};

use crate::io::ActivePedal;

/// One of the two pedals.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Pedal {
    /// The accelerator (gas) pedal.
    Accelerator,
    /// The service brake pedal.
    Brake,
}

impl Pedal {
    /// The other pedal.
    pub fn other(self) -> Pedal {
        match self {
            Pedal::Accelerator => Pedal::Brake,
            Pedal::Brake => Pedal::Accelerator,
        }
    }
}

/// Where the right foot is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Foot {
    /// At rest before the first press: no pedal has been left, so the first press needs no transfer.
    Resting,
    /// On (or just over) this pedal; it may be at 0.
    On(Pedal),
    /// Between the pedals, heading for `to`; arrives after `samples_left` more samples.
    Moving {
        /// The pedal the foot is moving to.
        to: Pedal,
        /// Samples until the foot is on it.
        samples_left: usize,
    },
}

impl Foot {
    /// The FMU output `active_pedal`.
    pub fn active_pedal(self) -> ActivePedal {
        match self {
            Foot::Resting => ActivePedal::None,
            Foot::On(Pedal::Accelerator) => ActivePedal::Accelerator,
            Foot::On(Pedal::Brake) => ActivePedal::Brake,
            Foot::Moving { .. } => ActivePedal::Moving,
        }
    }

    /// Whether the foot is on this pedal (and not moving).
    pub fn is_on(self, pedal: Pedal) -> bool {
        self == Foot::On(pedal)
    }
}

/// What a controller asks of the pedals, before the human limits [%, 0-100; anything else is clamped].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PedalRequest {
    /// Requested accelerator position [%].
    pub accelerator_pct: f64,
    /// Requested brake position [%].
    pub brake_pct: f64,
}

impl PedalRequest {
    /// The request for one pedal.
    pub fn of(&self, pedal: Pedal) -> f64 {
        match pedal {
            Pedal::Accelerator => self.accelerator_pct,
            Pedal::Brake => self.brake_pct,
        }
    }
}

/// Clamps a request to 0-100 %, reading anything not a number as "not pressed".
fn clean_pct(value: f64) -> f64 {
    if value > 0.0 {
        value.min(100.0)
    } else {
        0.0
    }
}

/// The foot and the pedal under it; see the module doc.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HumanLimits {
    enabled: bool,
    transfer_samples: usize,
    press_step_pct: f64,
    release_step_pct: f64,
    foot: Foot,
    position_pct: f64,
}

impl HumanLimits {
    /// The stage with the limits on: a foot transfer of `transfer_samples` samples, and at most `press_step_pct`
    /// more and `release_step_pct` less pedal per sample.
    pub fn human(transfer_samples: usize, press_step_pct: f64, release_step_pct: f64) -> Self {
        Self {
            enabled: true,
            transfer_samples,
            press_step_pct,
            release_step_pct,
            foot: Foot::Resting,
            position_pct: 0.0,
        }
    }

    /// Takes the foot and pedal position of `saved` (an FMU state's stage, of a driver built alike), keeping
    /// this stage's limits; refuses a position that is not 0-100 % and a foot transfer longer than this
    /// stage's.
    pub fn restore_motion(&mut self, saved: &HumanLimits) -> Result<(), String> {
        if !(0.0..=100.0).contains(&saved.position_pct) {
            return Err(format!(
                "the state's pedal position {} % is not 0-100 %",
                saved.position_pct
            ));
        }
        if let Foot::Moving { samples_left, .. } = saved.foot {
            if samples_left == 0 || samples_left > self.transfer_samples {
                return Err(format!(
                    "the state's foot arrives in {samples_left} samples, not 1 to this driver's transfer of {}",
                    self.transfer_samples
                ));
            }
        }
        self.foot = saved.foot;
        self.position_pct = saved.position_pct;
        Ok(())
    }

    /// The stage with the limits off: only one pedal above 0 at a time.
    pub fn one_pedal_only() -> Self {
        Self {
            enabled: false,
            transfer_samples: 0,
            press_step_pct: 100.0,
            release_step_pct: 100.0,
            foot: Foot::Resting,
            position_pct: 0.0,
        }
    }

    /// Where the foot is.
    pub fn foot(&self) -> Foot {
        self.foot
    }

    /// Back to the foot at rest, both pedals at 0.
    pub fn reset(&mut self) {
        self.foot = Foot::Resting;
        self.position_pct = 0.0;
    }

    /// Moves the pedal under the foot toward `target_pct`, within the rate limits when they are on.
    fn move_pedal_toward(&mut self, target_pct: f64) {
        self.position_pct = if self.enabled {
            target_pct.clamp(
                self.position_pct - self.release_step_pct,
                self.position_pct + self.press_step_pct,
            )
        } else {
            target_pct
        };
    }

    /// One driver sample: the request in, the pedal positions out (accelerator, brake) [%].
    pub fn apply(&mut self, request: PedalRequest) -> (f64, f64) {
        let request = PedalRequest {
            accelerator_pct: clean_pct(request.accelerator_pct),
            brake_pct: clean_pct(request.brake_pct),
        };
        if let Foot::Moving { to, samples_left } = self.foot {
            let samples_left = samples_left.saturating_sub(1);
            self.foot = if samples_left == 0 {
                Foot::On(to)
            } else {
                Foot::Moving { to, samples_left }
            };
        }
        if self.foot == Foot::Resting && (request.brake_pct > 0.0 || request.accelerator_pct > 0.0)
        {
            // Ties go to the brake: when in doubt, a driver does not press the gas.
            let first = if request.brake_pct >= request.accelerator_pct {
                Pedal::Brake
            } else {
                Pedal::Accelerator
            };
            self.foot = Foot::On(first);
        }
        if let Foot::On(pedal) = self.foot {
            let own_pct = request.of(pedal);
            let other_pct = request.of(pedal.other());
            let wants_other = own_pct == 0.0 && other_pct > 0.0;
            self.move_pedal_toward(if wants_other { 0.0 } else { own_pct });
            if wants_other && self.position_pct == 0.0 {
                // The pedal under the foot is released: now the foot may leave it.
                if self.enabled && self.transfer_samples > 0 {
                    self.foot = Foot::Moving {
                        to: pedal.other(),
                        samples_left: self.transfer_samples,
                    };
                } else {
                    self.foot = Foot::On(pedal.other());
                    self.move_pedal_toward(other_pct);
                }
            }
        }
        self.outputs()
    }

    /// The pedal positions (accelerator, brake) [%]: only the pedal under the foot can be above 0.
    pub fn outputs(&self) -> (f64, f64) {
        match self.foot {
            Foot::On(Pedal::Accelerator) => (self.position_pct, 0.0),
            Foot::On(Pedal::Brake) => (0.0, self.position_pct),
            Foot::Resting | Foot::Moving { .. } => (0.0, 0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gas(pct: f64) -> PedalRequest {
        PedalRequest {
            accelerator_pct: pct,
            brake_pct: 0.0,
        }
    }

    fn brake(pct: f64) -> PedalRequest {
        PedalRequest {
            accelerator_pct: 0.0,
            brake_pct: pct,
        }
    }

    #[test]
    fn both_requested_gives_one_pedal() {
        for mut stage in [
            HumanLimits::human(20, 2.0, 4.0),
            HumanLimits::one_pedal_only(),
        ] {
            for _ in 0..200 {
                let (a, b) = stage.apply(PedalRequest {
                    accelerator_pct: 60.0,
                    brake_pct: 40.0,
                });
                assert!(a == 0.0 || b == 0.0);
            }
        }
    }

    #[test]
    fn switching_pedal_waits_for_the_transfer_after_release() {
        let mut stage = HumanLimits::human(20, 2.0, 4.0);
        for _ in 0..50 {
            stage.apply(gas(30.0));
        }
        let mut released_at = None;
        let mut pressed_at = None;
        for k in 0..200 {
            let (a, b) = stage.apply(brake(50.0));
            if a == 0.0 && released_at.is_none() {
                released_at = Some(k);
            }
            if b > 0.0 && pressed_at.is_none() {
                pressed_at = Some(k);
            }
        }
        let (released, pressed) = (released_at.unwrap(), pressed_at.unwrap());
        assert_eq!(released, 7, "30 % at 4 % per sample: 8 samples");
        assert_eq!(pressed - released, 20);
    }

    #[test]
    fn internal_driver_switches_pedal_at_once() {
        let mut stage = HumanLimits::one_pedal_only();
        assert_eq!(stage.apply(gas(30.0)), (30.0, 0.0));
        assert_eq!(stage.apply(brake(50.0)), (0.0, 50.0));
        assert_eq!(stage.foot().active_pedal(), ActivePedal::Brake);
    }

    #[test]
    fn returning_to_the_same_pedal_needs_no_transfer() {
        let mut stage = HumanLimits::human(20, 2.0, 4.0);
        stage.apply(gas(10.0));
        stage.apply(gas(0.0));
        assert_eq!(stage.apply(gas(10.0)), (2.0, 0.0));
    }

    #[test]
    fn foot_reports_moving_between_the_pedals() {
        let mut stage = HumanLimits::human(3, 50.0, 50.0);
        stage.apply(gas(10.0));
        stage.apply(brake(10.0));
        assert_eq!(stage.foot().active_pedal(), ActivePedal::Moving);
        stage.apply(brake(10.0));
        stage.apply(brake(10.0));
        stage.apply(brake(10.0));
        assert_eq!(stage.foot().active_pedal(), ActivePedal::Brake);
    }
}
