//! The perceived present and the gearbox ahead of it: the gear bookkeeping, the observers run up to what the
//! driver perceives, and the per-tick gears, gear factors, pedals and desired speeds the programs predict with.

use super::model::GearPhase;
use super::MpcDriver;
use crate::perception::Perception;

/// The gearbox ahead of the perceived present, tick by tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Forecast {
    /// `gear` engaged for `since_ticks`.
    Engaged { gear: u8, since_ticks: usize },
    /// The clutch open from `from` to `to`, closing in `left_ticks`.
    Open { from: u8, to: u8, left_ticks: usize },
}

impl Forecast {
    fn phase(self) -> GearPhase {
        match self {
            Forecast::Engaged { gear, .. } => GearPhase {
                gear,
                traction: true,
            },
            Forecast::Open { from, .. } => GearPhase {
                gear: from,
                traction: false,
            },
        }
    }
}

impl MpcDriver {
    /// The gear phase perceived now, and the bookkeeping of neutral spells.
    pub(super) fn perceive_gear(&mut self, gear: i32) -> GearPhase {
        if gear > 0 {
            let gear = self.model.model_gear(gear);
            let same = self.state.engaged_once
                && self.state.neutral_samples == 0
                && gear == self.state.last_gear;
            self.state.engaged_samples = if same {
                self.state.engaged_samples.saturating_add(1)
            } else if self.state.engaged_once {
                0
            } else {
                // In gear from the start: no shift to lock out.
                usize::MAX / 2
            };
            self.state.last_gear = gear;
            self.state.engaged_once = true;
            self.state.neutral_samples = 0;
            GearPhase {
                gear,
                traction: true,
            }
        } else if !self.state.engaged_once {
            // Parked in neutral before the first gear: the first press of the gas engages the start gear.
            GearPhase {
                gear: self.model.lowest_gear(),
                traction: true,
            }
        } else {
            self.state.neutral_samples += 1;
            GearPhase {
                gear: self.state.last_gear,
                traction: false,
            }
        }
    }

    /// Runs every observer of the bank up to the perceived present (each measures at its own model samples)
    /// and makes the freshest the anchor.
    #[inline(never)]
    pub(super) fn observe(&mut self, perceived_sample: u64, speed_mps: f64) {
        let k = self.ticks_per_sample as u64;
        let m = self.observer_step_ticks as u64;
        let perceived_tick = perceived_sample * k;
        let u0 = self.model.gas_offset_pct();
        for index in 0..self.bank.len() {
            while self.bank[index].tick + m <= perceived_tick {
                let start = self.bank[index].tick;
                let mut gas_in = 0.0;
                let mut brake_in = 0.0;
                let mut end_gear = self.bank[index].gear;
                for tick in start..start + m {
                    let sample = tick / k;
                    let (gas, brake) = self.state.applied[self.slot(sample)];
                    let phase = self.state.phases[self.slot(sample)];
                    gas_in += self.model.gas_factor(phase) * (gas + u0);
                    brake_in += brake;
                    end_gear = phase.gear;
                }
                gas_in /= m as f64;
                brake_in /= m as f64;
                let measured = (start + m == perceived_tick).then(|| {
                    let gear = self.state.phases[self.slot(perceived_sample)].gear;
                    (gear, speed_mps)
                });
                let observer = &mut self.bank[index];
                if end_gear != observer.gear && self.model.rescales_at_shifts() {
                    observer.filter.rescale_for_gear_change(
                        &self.observer_model,
                        observer.gear,
                        end_gear,
                    );
                }
                observer.gear = end_gear;
                observer.tick = start + m;
                observer
                    .filter
                    .step(&self.observer_model, end_gear, gas_in, brake_in, measured);
            }
        }
        let mut anchor = 0;
        for (index, observer) in self.bank.iter().enumerate() {
            if observer.tick <= perceived_tick && observer.tick >= self.bank[anchor].tick {
                anchor = index;
            }
        }
        self.state.anchor = anchor;
        self.state.observer_tick = self.bank[anchor].tick;
        self.state.observer_gear = self.bank[anchor].gear;
    }

    /// Fills, from the observer's estimate to the horizon's end, the desired speed at each model sample's end,
    /// the per-tick gear factor and output gear, and the pedals already pressed.
    ///
    /// Ahead of the perceived present the gearbox is forecast: a shift going on completes after the clutch
    /// time into the gear the selector picks; with `shift_forecast` the selector (thesis Alg. 1, with its
    /// lockout) then runs on the desired speed, so that the plan sees the traction interruptions and the
    /// higher gears' weaker pull coming; without it the gear is held.
    #[inline(never)]
    pub(super) fn prepare_ticks(&mut self, phase_now: GearPhase, seen: &Perception) {
        let k = self.ticks_per_sample as u64;
        let m = self.ticks_per_step;
        let perceived_tick = self.state.perceived_tick;
        let now_tick = self.state.sample * k;
        let steps = self.steps_total();
        let behind = (perceived_tick - self.state.observer_tick) as usize;
        for step in 0..steps {
            let end = (step + 1) * m;
            let ahead_s = (end - behind.min(end)) as f64 * self.tick_s + self.lead_s;
            self.reference[step] = seen.desired_speed_ahead(ahead_s, self.preview_step_s);
        }
        // The observer's speed, not the raw measurement: a noisy speed must not move the forecast shifts.
        let speed_mps = self
            .model
            .output(
                self.bank[self.state.anchor].filter.state(),
                self.state.observer_gear,
                true,
            )
            .max(0.0);
        let shortfall_mps = seen.desired_speed_ahead(self.lead_s, self.preview_step_s) - speed_mps;
        let mut forecast = if phase_now.traction {
            Forecast::Engaged {
                gear: phase_now.gear,
                since_ticks: self
                    .state
                    .engaged_samples
                    .saturating_mul(self.ticks_per_sample),
            }
        } else {
            let spent = self.state.neutral_samples * self.ticks_per_sample;
            Forecast::Open {
                from: self.state.last_gear,
                to: self.model.selected_gear(self.state.last_gear, speed_mps),
                left_ticks: self.clutch_ticks.saturating_sub(spent),
            }
        };
        for offset in 0..steps * m {
            let tick = self.state.observer_tick + offset as u64;
            let phase = if tick < perceived_tick {
                self.state.phases[self.slot(tick / k)]
            } else {
                let phase = forecast.phase();
                forecast = match forecast {
                    Forecast::Engaged { gear, since_ticks } => {
                        let since_ticks = since_ticks.saturating_add(1);
                        // The gearbox sees the truck's speed, not the desired one: the desired speed less
                        // the shortfall perceived now (a truck that lags shifts later).
                        let selected = if self.shift_forecast
                            && since_ticks >= self.lockout_ticks
                            && offset % m == 0
                            && tick > perceived_tick
                        {
                            let speed_mps = (self.reference[offset / m] - shortfall_mps).max(0.0);
                            self.model.selected_gear(gear, speed_mps)
                        } else {
                            gear
                        };
                        if selected == gear {
                            Forecast::Engaged { gear, since_ticks }
                        } else {
                            Forecast::Open {
                                from: gear,
                                to: selected,
                                left_ticks: self.clutch_ticks,
                            }
                        }
                    }
                    Forecast::Open {
                        from,
                        to,
                        left_ticks,
                    } => {
                        if left_ticks <= 1 {
                            Forecast::Engaged {
                                gear: to,
                                since_ticks: 0,
                            }
                        } else {
                            Forecast::Open {
                                from,
                                to,
                                left_ticks: left_ticks - 1,
                            }
                        }
                    }
                };
                phase
            };
            self.tick_factor[offset] = self.model.gas_factor(phase);
            self.tick_gear[offset] = phase.gear;
            if tick < now_tick {
                let (gas, brake) = self.state.applied[self.slot(tick / k)];
                self.tick_gas[offset] = gas;
                self.tick_brake[offset] = brake;
            }
        }
    }

    /// Ticks from the observer's estimate to now.
    pub(super) fn known_ticks(&self) -> usize {
        (self.state.sample * self.ticks_per_sample as u64 - self.state.observer_tick) as usize
    }

    /// Model samples from the observer's estimate past the horizon's end.
    pub(super) fn steps_total(&self) -> usize {
        (self.known_ticks() + self.horizon_samples * self.ticks_per_sample)
            .div_ceil(self.ticks_per_step)
    }
}
