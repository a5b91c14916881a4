//! The MPC's dynamic state: the part of [`MpcDriver`] a sample changes, held in one struct ([`MpcState`]) so
//! that a snapshot is a copy of it (with the observers' filters and the PID fallback) and a restore, once
//! checked, is one assignment.

use serde::{Deserialize, Serialize};

use super::model::GearPhase;
use super::observer::ObserverState;
use super::{MpcDriver, MpcStats, Plan, MAX_RESTORED_SAMPLES, NO_PLAN};
use crate::pid_driver::PidDriver;

/// What a sample changes besides the observers and the PID fallback; what [`MpcDriver::reset`] resets.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MpcState {
    /// The observer with the freshest estimate (an index into the bank).
    pub(super) anchor: usize,
    // History, in rings indexed by absolute sample numbers.
    /// The sample being planned now.
    pub(super) sample: u64,
    /// Pedals applied at each sample [%] (gas, brake).
    pub(super) applied: Vec<(f64, f64)>,
    /// What the gearbox did at each perceived sample.
    pub(super) phases: Vec<GearPhase>,
    /// Tick of the anchor observer's estimate (0 = the start).
    pub(super) observer_tick: u64,
    /// Tick of what the driver perceives now (a reaction time ago; 0 until then).
    pub(super) perceived_tick: u64,
    /// The gear the anchor observer's state is scaled for (GearScaling::OutputContinuous).
    pub(super) observer_gear: u8,
    /// Whether the first sample has been planned (the observers start from its perception).
    pub(super) started: bool,
    /// The last gear perceived engaged, and whether any was.
    pub(super) last_gear: u8,
    pub(super) engaged_once: bool,
    /// Perceived samples in neutral since the last engaged gear.
    pub(super) neutral_samples: usize,
    /// Perceived samples since the gear perceived now was engaged.
    pub(super) engaged_samples: usize,
    /// Each program's result for the sample (index 0: gas, 1: brake).
    pub(super) plan: [Plan; 2],
    pub(super) stats: MpcStats,
}

impl MpcState {
    /// The state at the start, with rings of `history` samples.
    pub(super) fn new(history: usize, lowest_gear: u8) -> Self {
        let mut state = Self {
            anchor: 0,
            sample: 0,
            applied: vec![(0.0, 0.0); history],
            phases: vec![
                GearPhase {
                    gear: lowest_gear,
                    traction: true,
                };
                history
            ],
            observer_tick: 0,
            perceived_tick: 0,
            observer_gear: lowest_gear,
            started: false,
            last_gear: lowest_gear,
            engaged_once: false,
            neutral_samples: 0,
            engaged_samples: 0,
            plan: [NO_PLAN; 2],
            stats: MpcStats::default(),
        };
        state.reset(lowest_gear);
        state
    }

    /// Back to the start, keeping the rings' allocations.
    pub(super) fn reset(&mut self, lowest_gear: u8) {
        self.anchor = 0;
        self.sample = 0;
        self.applied.fill((0.0, 0.0));
        self.phases.fill(GearPhase {
            gear: lowest_gear,
            traction: true,
        });
        self.observer_tick = 0;
        self.perceived_tick = 0;
        self.observer_gear = lowest_gear;
        self.started = false;
        self.last_gear = lowest_gear;
        self.engaged_once = false;
        self.neutral_samples = 0;
        // In gear from the start: no shift to lock out.
        self.engaged_samples = usize::MAX / 2;
        self.plan = [NO_PLAN; 2];
        self.stats = MpcStats::default();
    }
}

/// The MPC's dynamic state as an FMU state holds it: [`MpcState`], the observers' filters and the PID
/// fallback. The rest (model, programs, weights, scratch) follows from the settings and the model and is
/// rebuilt, Clarabel's solvers included.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MpcSnapshot {
    /// The horizon \[driver samples\] and the control moves of the MPC it was saved from: nothing in the state is
    /// sized by them, but its next samples are those of that horizon only, so an MPC of another refuses it.
    horizon_samples: usize,
    control_moves: usize,
    /// Per observer of the bank: filter, tick of its estimate, gear its state is scaled for.
    bank: Vec<(ObserverState, u64, u8)>,
    fallback: PidDriver,
    state: MpcState,
    /// Each program's active-set guess (index 0: gas, 1: brake; `None`: none), so that a restored MPC solves
    /// its next programs as the saved one would.
    #[serde(default)]
    active_sets: [Option<Vec<bool>>; 2],
}

impl MpcDriver {
    /// The dynamic state, to restore with [`Self::restore`] into an MPC built alike.
    pub fn snapshot(&self) -> MpcSnapshot {
        MpcSnapshot {
            horizon_samples: self.horizon_samples,
            control_moves: self.q.len(),
            bank: self
                .bank
                .iter()
                .map(|o| (o.filter.snapshot(), o.tick, o.gear))
                .collect(),
            fallback: self.fallback.clone(),
            state: self.state.clone(),
            active_sets: [0, 1].map(|i| self.programs[i].active_set().map(<[bool]>::to_vec)),
        }
    }

    /// Takes a state from [`Self::snapshot`] of an MPC built with the same settings and model; refuses one of
    /// another shape (bank, history lengths, gears the model does not have) or of another horizon or number of
    /// control moves, and then changes nothing. (A solver status no solve gives is refused when the state is
    /// decoded.)
    pub fn restore(&mut self, saved: &MpcSnapshot) -> Result<(), String> {
        if saved.horizon_samples != self.horizon_samples || saved.control_moves != self.q.len() {
            return Err(format!(
                "the MPC state (a horizon of {} driver samples, {} control moves) does not fit this MPC ({} samples, \
                 {} moves): set mpc_horizon and mpc_control_moves as they were when it was saved",
                saved.horizon_samples,
                saved.control_moves,
                self.horizon_samples,
                self.q.len()
            ));
        }
        let state = &saved.state;
        if saved.bank.len() != self.bank.len()
            || state.applied.len() != self.state.applied.len()
            || state.phases.len() != self.state.phases.len()
            || state.anchor >= self.bank.len()
        {
            return Err(format!(
                "the MPC state (bank {}, anchor {}, history {} / {}) does not fit this MPC (bank {}, history {} / {})",
                saved.bank.len(),
                state.anchor,
                state.applied.len(),
                state.phases.len(),
                self.bank.len(),
                self.state.applied.len(),
                self.state.phases.len()
            ));
        }
        let gears = 1..=self.model.top_gear();
        let gear_ok = |gear: u8| gears.contains(&gear);
        if !saved.bank.iter().all(|(_, _, gear)| gear_ok(*gear))
            || !state.phases.iter().all(|phase| gear_ok(phase.gear))
            || !gear_ok(state.observer_gear)
            || !gear_ok(state.last_gear)
        {
            return Err(format!(
                "the MPC state names a gear outside this model's {}-{}",
                gears.start(),
                gears.end()
            ));
        }
        if !state
            .applied
            .iter()
            .all(|(gas, brake)| (0.0..=100.0).contains(gas) && (0.0..=100.0).contains(brake))
        {
            return Err("the MPC state holds a pedal outside 0-100 %".to_string());
        }
        self.check_clock(saved)?;
        let rows = 4 * self.q.len();
        if let Some(active) = saved.active_sets.iter().flatten().find(|a| a.len() != rows) {
            return Err(format!(
                "the MPC state's active set has {} constraints, not this MPC's {rows}",
                active.len()
            ));
        }
        let mut fallback = self.fallback.clone();
        fallback.restore(&saved.fallback)?;
        // A filter that refuses its state would leave the ones before it restored: restore them into a copy.
        let mut bank = self.bank.clone();
        for (observer, (filter, tick, gear)) in bank.iter_mut().zip(&saved.bank) {
            observer.filter.restore(filter)?;
            observer.tick = *tick;
            observer.gear = *gear;
        }
        self.bank = bank;
        self.fallback = fallback;
        self.state.clone_from(state);
        for (program, active) in self.programs.iter_mut().zip(&saved.active_sets) {
            // The lengths were checked above.
            program.set_active_set(active.as_deref())?;
        }
        Ok(())
    }

    /// Refuses a state whose clock and counts this MPC cannot reach: the sample count beyond
    /// [`MAX_RESTORED_SAMPLES`], an observer off its grid or not where the last sample left it, the
    /// bookkeeping of ticks, gears and statistics out of step with the sample count. The ticks of the next
    /// sample are computed from these, so a state that passes cannot index past the buffers sized in `new`.
    fn check_clock(&self, saved: &MpcSnapshot) -> Result<(), String> {
        let state = &saved.state;
        let refuse = |what: String| Err(format!("the MPC state's {what}"));
        if state.sample > MAX_RESTORED_SAMPLES {
            return refuse(format!(
                "sample count {} is more than {MAX_RESTORED_SAMPLES}",
                state.sample
            ));
        }
        let k = self.ticks_per_sample as u64;
        let m = self.observer_step_ticks as u64;
        // What the last sample perceived (a reaction time before it), if it perceived anything yet.
        let perceived = state
            .sample
            .checked_sub(1 + self.reaction_samples as u64)
            .map(|s| s * k);
        for (index, &(_, tick, _)) in saved.bank.iter().enumerate() {
            // Each observer steps by m ticks from its own start, and the last sample left it within one step of
            // what it perceived (or at its start, if that is later).
            let start = index as u64 * k;
            let placed = match perceived {
                None => tick == start,
                Some(p) => {
                    tick % m == start % m
                        && (tick == start || tick <= p)
                        && tick.saturating_add(m) > p
                }
            };
            if !placed {
                return refuse(format!(
                    "observer {index} is at tick {tick}, not where sample {} leaves it",
                    state.sample
                ));
            }
        }
        let anchor_tick = saved.bank[state.anchor].1;
        if state.observer_tick != anchor_tick || state.perceived_tick != perceived.unwrap_or(0) {
            return refuse(format!(
                "ticks (observer {}, perceived {}) do not follow from its observers and sample {}",
                state.observer_tick, state.perceived_tick, state.sample
            ));
        }
        let samples = state.sample;
        let counts_ok = state.started == (samples > 0)
            && state.neutral_samples as u64 <= samples
            && (state.engaged_samples as u64 <= samples || state.engaged_samples >= usize::MAX / 2);
        let stats = &state.stats;
        let max_iterations = u64::from(self.programs[0].max_iterations());
        let stats_ok = stats.samples == samples
            && stats.fallback_samples <= samples
            && stats.pedal_switches <= samples
            && stats.programs_solved <= 2 * samples
            && stats.iterations <= stats.programs_solved.saturating_mul(max_iterations)
            && stats.programs_certified <= stats.programs_solved;
        if !counts_ok || !stats_ok {
            return refuse(format!(
                "counts (started {}, {} samples in neutral, {} engaged, statistics {stats:?}) do not fit its {samples} \
                 samples",
                state.started, state.neutral_samples, state.engaged_samples
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::controllers::AnyControllerState;
    use crate::{ControllerKind, Driver, DriverInputs, DriverSettings, PREVIEW_POINTS};
    use vehicle_ident::IdentifiedModel;

    /// An MPC driver after 200 samples, and its state.
    fn running() -> (Driver, crate::DriverState) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../fmu-vehicle/resources/simplified_model.json");
        let model = IdentifiedModel::load(&path).unwrap();
        let settings = DriverSettings {
            controller: ControllerKind::Mpc,
            ..DriverSettings::default()
        };
        let mut driver = Driver::with_prediction_model(settings, &model).unwrap();
        let inputs = DriverInputs {
            desired_speed_mps: 10.0,
            desired_speed_ahead_mps: [10.0; PREVIEW_POINTS],
            speed_mps: 4.0,
            gear: 3,
            engine_speed_rpm: 1100.0,
        };
        for _ in 0..200 {
            driver.sample(&inputs);
        }
        let state = driver.snapshot();
        (driver, state)
    }

    #[test]
    fn a_state_whose_clock_or_counts_are_out_of_step_is_refused() {
        let (mut driver, state) = running();
        type Spoil = fn(&mut super::MpcSnapshot);
        let spoils: [(&str, Spoil); 6] = [
            ("observer 0", |s| s.bank[0].1 += 7),
            ("observer 0", |s| s.bank[0].1 = u64::MAX - 1),
            ("sample count", |s| s.state.sample = u64::MAX),
            ("ticks", |s| s.state.perceived_tick += 1),
            ("counts", |s| s.state.stats.samples += 1),
            ("counts", |s| s.state.neutral_samples = usize::MAX - 1),
        ];
        for (what, spoil) in spoils {
            let mut spoilt = state.clone();
            let AnyControllerState::Mpc(mpc) = &mut spoilt.controller else {
                panic!("an MPC state")
            };
            spoil(mpc);
            let error = driver.restore(&spoilt).unwrap_err();
            assert!(error.contains(what), "{what}: {error}");
        }
        driver.restore(&state).unwrap();
    }
}
