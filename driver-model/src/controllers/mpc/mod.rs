//! The MPC driver (thesis ch. 5 and Appendix C, rebuilt): model predictive control on the identified vehicle
//! model with a Kalman observer, its quadratic programs solved by Clarabel every driver sample.
//!
//! Every sample:
//! 1. **Observer** ([`observer`]): a Kalman filter on the prediction model ([`model`]) with two integrating
//!    disturbances, one additive (grade, mass, model error; enters as brake pedal) and one on the gas's gain
//!    (another engine or load), runs in the driver's *perceived* time: the speed it sees is a reaction time
//!    old, and so are the gears; the pedals it pressed are its own and known. It runs at the driver's sample
//!    time on the model resampled to it ([`model::PredictionModel::resampled`]), so that every sample starts
//!    from an estimate of the speed just perceived; a model whose poles do not allow that gets a bank of
//!    filters at the model's sample time, each shifted by one driver sample.
//! 2. **Prediction**: from that estimate the identified model runs at its own sample time over the pedals
//!    already pressed (the reaction time) and then over the horizon (the pedals between the driver's samples
//!    averaged over each model sample), with the gearbox forecast: a shift going on completes after the clutch
//!    time into the gear the selector (thesis Alg. 1) picks, and the selector with its lockout runs on the
//!    desired speed less today's shortfall, so that the plan sees the gas cut of each shift and the higher
//!    gears' weaker pull coming. The air drag term is linearised at the desired speed.
//! 3. **Two programs** ([`qp`]), one pedal each, so that one pedal at a time holds by construction: a gas-only
//!    and a brake-only program. Each weighs the squared speed error against the previewed desired speed
//!    (`mpc_lead` ahead; the weight falls along the horizon with `mpc_error_decay`), the pedal's squared
//!    position (effort) and its squared changes between moves (move blocking), with the pedal within 0-100 %
//!    and the press and release rates as constraints. Switching pedals costs what the human limits make it
//!    cost: the pedal under the foot is released at the release rate and the other stays at 0 until the
//!    foot-transfer time has passed (the final stage is run ahead to know when). The other pedal's program is
//!    solved only when the plan lifts the pedal under the foot off (or the foot is free); the cheaper program
//!    is taken, and switching needs a margin.
//! 4. The first move goes to the shared human-limits stage like every controller's request.
//!
//! When a program is not `Solved` (or its solution is not finite) the sample falls back to the PID law, which
//! runs alongside so that it is warm; [`MpcStats`] counts the fallbacks and keeps the first failure, which
//! the FMU logs as a warning once per episode.
//!
//! Allocation: everything of ours is sized at construction; Clarabel's `solve` itself allocates (its timers
//! keep a map of sub-timers that is cleared and refilled on each solve).

mod forecast;
pub mod model;
pub mod observer;
mod plan;
pub mod qp;
mod settings;
mod state;

use serde::{Deserialize, Serialize};
use vehicle_ident::IdentifiedModel;

use super::pid_driver::PidDriver;
use super::{BuildContext, Controller, Sample};
use crate::gear_stimuli::GearState;
use crate::human_limits::{Foot, HumanLimits, Pedal, PedalRequest};
use crate::perception::Perception;
use crate::{DriverSettings, SettingsError};

use model::PredictionModel;
use observer::{Observer, ObserverNoise};
use qp::{PedalBounds, PedalQp, QpOutcome};

pub use settings::MpcSettings;
pub use state::{MpcSnapshot, MpcState};

/// Upper bound of a move that must stay off [fraction]: a hair above 0 keeps the program's interior non-empty.
const OFF: f64 = 1e-7;
/// A planned pedal below this [fraction] is taken as released (no reason to move the foot for it).
const NEGLIGIBLE: f64 = 1e-4;
/// A plan whose first move is within this [%] of the fastest release counts as lifting off.
const LIFTING_OFF_PCT: f64 = 0.5;
/// Most ticks in one driver sample or one model sample: the tick buffers hold (reaction + horizon) driver
/// samples plus a few model samples of ticks, sized once here. With the driver's and the model file's
/// sample-time ranges this keeps them at a few tens of thousands of values.
pub const MAX_TICKS_PER_SAMPLE: usize = 1000;

/// Most samples a restored MPC state may have planned: 2^40, 35 years at 1 ms, so that its tick arithmetic
/// stays far from overflowing.
pub const MAX_RESTORED_SAMPLES: u64 = 1 << 40;

/// What the MPC has done in this episode (since construction or reset).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct MpcStats {
    /// Driver samples planned by the MPC.
    pub samples: u64,
    /// Samples that fell back to the PID law.
    pub fallback_samples: u64,
    /// Samples on which the pedal switched by the programs' choice.
    pub pedal_switches: u64,
    /// The first failure's Clarabel status (or "non-finite solution").
    #[serde(with = "qp::failure_name")]
    pub first_failure: qp::FailureName,
    /// Programs solved.
    pub programs_solved: u64,
    /// Clarabel's interior-point iterations over all programs.
    pub iterations: u64,
    /// Programs (of `programs_solved`) solved by the last solution's active set, Clarabel not called (see
    /// [`qp`]).
    #[serde(default)]
    pub programs_certified: u64,
}

/// The MPC controller's state; see the module doc.
#[derive(Debug, Clone)]
pub struct MpcDriver {
    model: PredictionModel,
    /// The observers: one on the model resampled to the driver's sample time, or (a model that cannot be
    /// resampled) one per driver sample in a model sample, each on the model's grid shifted by one driver
    /// sample; either way every sample has an estimate from the measurement just perceived (a single filter
    /// at the model's sample time would leave the plan up to a model sample behind, and its correction would
    /// jerk the pedal at each model sample).
    bank: Vec<PhaseObserver>,
    /// The model the observers run (resampled to the driver's sample time, or the model itself), and the
    /// ticks of its step.
    observer_model: PredictionModel,
    observer_step_ticks: usize,
    /// Index 0: gas-only program, 1: brake-only.
    programs: [PedalQp; 2],
    fallback: PidDriver,

    // Time: a tick is the shorter of the driver and the model sample; k ticks per driver sample, m per model
    // sample (one of the two is 1).
    ticks_per_sample: usize,
    ticks_per_step: usize,
    tick_s: f64,
    sample_time_s: f64,
    step_s: f64,
    reaction_samples: usize,
    horizon_samples: usize,
    clutch_ticks: usize,
    lockout_ticks: usize,
    shift_forecast: bool,
    lead_s: f64,
    preview_step_s: f64,

    // Weights (per second where they are rates) and limits, in fractions of the stroke.
    speed_weight: f64,
    effort_weight: [f64; 2],
    change_weight: f64,
    switch_margin: f64,
    press_step: f64,
    release_step: f64,

    /// What a sample changes besides the observers and the PID fallback.
    state: MpcState,

    // Scratch, sized once.
    tick_factor: Vec<f64>,
    tick_gear: Vec<u8>,
    tick_gas: Vec<f64>,
    tick_brake: Vec<f64>,
    /// Per tick from now: the move index driving it (usize::MAX: not the program's pedal).
    tick_move: Vec<usize>,
    /// Per future sample: the other pedal while it is being released [%].
    other_release: Vec<f64>,
    boundaries: Vec<usize>,
    step_gas: Vec<f64>,
    step_brake: Vec<f64>,
    /// Per step x move: the move's weight in the step's input (row-major steps x moves).
    step_weight: Vec<f64>,
    y_free: Vec<f64>,
    reference: Vec<f64>,
    error_weight: Vec<f64>,
    /// Per move x step: the speed's sensitivity to the move (row-major moves x steps).
    sensitivity: Vec<f64>,
    /// Per move: its state in the sensitivities' simulation (row-major moves x states), and its first model
    /// sample.
    move_states: Vec<f64>,
    move_first_step: Vec<usize>,
    /// The speed error's weight decay exp(-t / mpc_error_decay) at t = 0, 1, ... ticks from now.
    decay_by_ticks: Vec<f64>,
    x: Vec<f64>,
    x_next: Vec<f64>,
    p_upper: Vec<f64>,
    q: Vec<f64>,
    bounds: PedalBounds,
}

/// One observer of the bank: the filter, the tick of its estimate and the gear its state is scaled for.
#[derive(Debug, Clone)]
struct PhaseObserver {
    filter: Observer,
    tick: u64,
    gear: u8,
}

/// One program's result for the sample.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Plan {
    outcome: QpOutcome,
    /// Total cost (objective + the part that does not depend on the moves).
    cost: f64,
    /// The pedal to ask for now [%]: the first move the pedal can make.
    request_pct: f64,
}

const NO_PLAN: Plan = Plan {
    outcome: QpOutcome::Failed("Unsolved"),
    cost: f64::INFINITY,
    request_pct: 0.0,
};

/// Whether `a` is a whole multiple of `b` (both > 0), within rounding; the multiple.
fn whole_multiple(a: f64, b: f64) -> Option<usize> {
    let ratio = a / b;
    let rounded = ratio.round();
    ((ratio - rounded).abs() < 1e-6 * ratio.max(1.0) && rounded >= 1.0).then_some(rounded as usize)
}

impl MpcDriver {
    /// The MPC for `settings` (validated) on `model`, with the driver's reaction delay in samples.
    pub fn new(
        settings: &DriverSettings,
        model: &IdentifiedModel,
        reaction_samples: usize,
    ) -> Result<Self, SettingsError> {
        model.validate().map_err(|e| {
            SettingsError::new("model_file", format!("the MPC's prediction model: {e}"))
        })?;
        let prediction = PredictionModel::new(model);
        let (common, mpc) = (&settings.common, &settings.mpc);
        let ts = common.sample_time_s;
        let tm = prediction.sample_time_s();
        let (ticks_per_sample, ticks_per_step) = if let Some(m) = whole_multiple(tm, ts) {
            (1, m)
        } else if let Some(k) = whole_multiple(ts, tm) {
            (k, 1)
        } else {
            return Err(SettingsError::new(
                "sample_time",
                format!(
                    "{ts} s: the MPC's prediction model (model_file) has a sample time of {tm} s, and sample_time \
                     must divide it or be a whole multiple of it"
                ),
            ));
        };
        if ticks_per_sample.max(ticks_per_step) > MAX_TICKS_PER_SAMPLE {
            return Err(SettingsError::new(
                "sample_time",
                format!(
                    "{ts} s: the MPC's prediction model (model_file) has a sample time of {tm} s, {} times the \
                     other; at most {MAX_TICKS_PER_SAMPLE} are supported (a driver sample time nearer the model's)",
                    ticks_per_sample.max(ticks_per_step)
                ),
            ));
        }
        let tick_s = ts / ticks_per_sample as f64;
        let horizon_samples = mpc.horizon_samples(ts);
        let moves = usize::try_from(mpc.control_moves).unwrap_or(1);
        // Checked by `validate` already; kept for callers that build the MPC directly.
        if let Some(problem) = mpc.control_moves_conflict(ts) {
            return Err(SettingsError {
                problems: vec![problem],
            });
        }
        let k = ticks_per_sample;
        let m = ticks_per_step;
        // Ticks from the observer's estimate to now: the reaction time, plus up to a model sample.
        let known_ticks_max = (reaction_samples + 1) * k + m;
        let max_steps = (known_ticks_max + horizon_samples * k).div_ceil(m) + 1;
        let max_ticks = max_steps * m;
        let history = reaction_samples + m + 4;
        let max_iterations = u32::try_from(mpc.max_iterations).unwrap_or(1);
        let n = prediction.state_count();
        // The observer runs at the driver's sample time on the model resampled to it when the model's poles
        // allow (they do for the shipped one); else a bank of observers at the model's sample time, each shifted
        // by one driver sample.
        let (observer_model, observer_step_ticks) = match prediction.resampled(m) {
            Some(fine) if k == 1 => (fine, 1),
            _ => (prediction.clone(), m),
        };
        let parts = m / observer_step_ticks;
        let noise = ObserverNoise {
            speed_noise_mps: mpc.speed_noise_mps,
            // White per model sample: over `parts` sub-samples the same variance.
            input_noise_pct: mpc.input_noise_pct * (parts as f64).sqrt(),
            disturbance_noise_pct: mpc.disturbance_noise_pct,
            gain_noise: mpc.gain_noise,
        };
        let clutch_ticks = (prediction.clutch_time_s() / tick_s).round() as usize;
        let lowest_gear = prediction.lowest_gear();
        Ok(Self {
            bank: (0..observer_step_ticks)
                .step_by(k.max(1))
                .map(|phase| PhaseObserver {
                    filter: Observer::new(&observer_model, noise),
                    tick: phase as u64,
                    gear: lowest_gear,
                })
                .collect(),
            observer_model,
            observer_step_ticks,
            programs: [
                PedalQp::new(moves, max_iterations),
                PedalQp::new(moves, max_iterations),
            ],
            fallback: PidDriver::new(settings),
            ticks_per_sample: k,
            ticks_per_step: m,
            tick_s,
            sample_time_s: ts,
            step_s: tm,
            reaction_samples,
            horizon_samples,
            clutch_ticks,
            lockout_ticks: (prediction.shift_lockout_s() / tick_s).round() as usize,
            shift_forecast: mpc.shift_forecast,
            lead_s: mpc.lead_s,
            preview_step_s: common.preview_step_s,
            speed_weight: mpc.speed_weight,
            effort_weight: [mpc.gas_weight, mpc.brake_weight],
            change_weight: mpc.pedal_change_weight,
            switch_margin: mpc.switch_margin,
            press_step: common.pedal_press_rate_pct_per_s * ts / 100.0,
            release_step: common.pedal_release_rate_pct_per_s * ts / 100.0,
            state: MpcState::new(history, lowest_gear),
            tick_factor: vec![0.0; max_ticks],
            tick_gear: vec![lowest_gear; max_ticks],
            tick_gas: vec![0.0; max_ticks],
            tick_brake: vec![0.0; max_ticks],
            tick_move: vec![usize::MAX; max_ticks],
            other_release: vec![0.0; horizon_samples + 1],
            boundaries: vec![0; moves + 1],
            step_gas: vec![0.0; max_steps],
            step_brake: vec![0.0; max_steps],
            step_weight: vec![0.0; max_steps * moves],
            y_free: vec![0.0; max_steps],
            reference: vec![0.0; max_steps],
            error_weight: vec![0.0; max_steps],
            sensitivity: vec![0.0; moves * max_steps],
            move_states: vec![0.0; moves * n],
            move_first_step: vec![0; moves],
            decay_by_ticks: (0..=max_ticks)
                .map(|ticks| (-(ticks as f64 * tick_s) / mpc.error_decay_s).exp())
                .collect(),
            x: vec![0.0; n],
            x_next: vec![0.0; n],
            p_upper: vec![0.0; moves * (moves + 1) / 2],
            q: vec![0.0; moves],
            bounds: PedalBounds::open(moves),
            model: prediction,
        })
    }

    /// Back to the state of `new`, keeping every allocation.
    pub fn reset(&mut self) {
        let lowest_gear = self.model.lowest_gear();
        for (phase, observer) in self.bank.iter_mut().enumerate() {
            observer
                .filter
                .reset(&self.observer_model, lowest_gear, 0.0);
            observer.tick = (phase * self.ticks_per_sample) as u64;
            observer.gear = lowest_gear;
        }
        self.fallback.reset();
        self.state.reset(lowest_gear);
        for program in &mut self.programs {
            program.forget_active_set();
        }
    }

    /// What the MPC has done in this episode.
    pub fn stats(&self) -> MpcStats {
        self.state.stats
    }

    /// The observer's disturbance estimate [% brake]: positive pulls back (uphill, heavier truck).
    pub fn disturbance_pct(&self) -> f64 {
        self.bank[self.state.anchor].filter.disturbance_pct()
    }

    /// The observer's gas gain: the factor on the model's gas column it has learnt (1: the model's own).
    pub fn gas_gain(&self) -> f64 {
        self.bank[self.state.anchor].filter.gas_gain()
    }

    /// The observer's speed estimate at its last model sample \[m/s\] (a reaction time and up to a model sample
    /// behind the present).
    pub fn estimated_speed_mps(&self) -> f64 {
        self.model.output(
            self.bank[self.state.anchor].filter.state(),
            self.state.observer_gear,
            true,
        )
    }

    /// The prediction horizon in driver samples.
    pub fn horizon_samples(&self) -> usize {
        self.horizon_samples
    }

    pub(super) fn slot(&self, sample: u64) -> usize {
        (sample % self.state.applied.len() as u64) as usize
    }

    /// One sample: the pedal request for now. `seen` is what the driver perceives (a reaction time old),
    /// `gear` the gear stimuli's state, `stage` the human-limits stage as the last sample left it,
    /// `pid_reference_mps` the desired speed the PID fallback aims at.
    fn pedal_request(
        &mut self,
        seen: &Perception,
        gear: GearState,
        stage: &HumanLimits,
        pid_reference_mps: f64,
    ) -> PedalRequest {
        let pid_request = self
            .fallback
            .pedal_request(pid_reference_mps, seen, gear, stage.foot());
        let phase_now = self.perceive_gear(seen.gear);
        let now = self.state.sample;
        let perceived = now.checked_sub(self.reaction_samples as u64);
        if !self.state.started {
            // The first perception: the scene the driver has been looking at (see PerceptionDelay).
            for observer in &mut self.bank {
                observer
                    .filter
                    .reset(&self.observer_model, phase_now.gear, seen.speed_mps);
                observer.gear = phase_now.gear;
            }
            self.state.observer_gear = phase_now.gear;
            self.state.started = true;
        }
        if let Some(perceived) = perceived {
            let slot = self.slot(perceived);
            self.state.phases[slot] = phase_now;
            self.observe(perceived, seen.speed_mps);
        }
        self.state.perceived_tick = perceived.unwrap_or(0) * self.ticks_per_sample as u64;
        self.state.stats.samples += 1;

        let (gas_now, brake_now) = stage.outputs();
        // Asked to stand still over the whole horizon from now: the driver keeps off the gas (as the PID does).
        let reaction_s = self.reaction_samples as f64 * self.sample_time_s;
        let stopping = (0..=self.horizon_samples).all(|j| {
            let ahead_s = reaction_s + j as f64 * self.sample_time_s;
            seen.desired_speed_ahead(ahead_s, self.preview_step_s) <= 0.0
        });
        let gas_allowed = gear.answers_gas && !stopping;
        self.prepare_ticks(phase_now, seen);
        // The pedal under the foot is planned first; the other only when the foot is free (at rest, moving) or
        // the plan lifts the pedal off as fast as it can or leaves it at 0: a driver thinks of the other pedal
        // when coming off this one, and switching could not start sooner anyway (the pedal must reach 0 first).
        let current = match stage.foot() {
            Foot::On(pedal) | Foot::Moving { to: pedal, .. } => Some(pedal),
            Foot::Resting => None,
        };
        let index = |pedal: Pedal| usize::from(pedal == Pedal::Brake);
        let order = match current {
            Some(Pedal::Brake) => [Pedal::Brake, Pedal::Accelerator],
            _ => [Pedal::Accelerator, Pedal::Brake],
        };
        let mut failure = None;
        self.state.plan = [NO_PLAN; 2];
        for (rank, pedal) in order.into_iter().enumerate() {
            let i = index(pedal);
            if rank == 1 {
                if let (Some(on), Foot::On(_)) = (current, stage.foot()) {
                    let now_pct = if on == Pedal::Accelerator {
                        gas_now
                    } else {
                        brake_now
                    };
                    let fastest_release_pct = (now_pct - 100.0 * self.release_step).max(0.0);
                    if self.state.plan[index(on)].request_pct
                        > fastest_release_pct + LIFTING_OFF_PCT
                    {
                        break;
                    }
                }
            }
            let own_now = if i == 0 { gas_now } else { brake_now };
            let forced_off = pedal == Pedal::Accelerator && !gas_allowed;
            self.state.plan[i] = self.plan_pedal(i, pedal, stage, own_now, forced_off);
            if let QpOutcome::Failed(status) = self.state.plan[i].outcome {
                failure = Some(status);
                break;
            }
        }
        if let Some(status) = failure {
            self.state.stats.fallback_samples += 1;
            self.state.stats.first_failure.get_or_insert(status);
            return sanitised(pid_request, gas_allowed);
        }

        let chosen = match current {
            None => {
                if self.state.plan[1].cost < self.state.plan[0].cost {
                    Pedal::Brake
                } else {
                    Pedal::Accelerator
                }
            }
            Some(pedal) => {
                let other = pedal.other();
                let switch = self.state.plan[index(other)].cost + self.switch_margin
                    < self.state.plan[index(pedal)].cost
                    && self.state.plan[index(other)].request_pct > 0.0;
                if switch {
                    self.state.stats.pedal_switches += 1;
                    other
                } else {
                    pedal
                }
            }
        };
        let value_pct = self.state.plan[index(chosen)].request_pct;
        let request = match chosen {
            Pedal::Accelerator => PedalRequest {
                accelerator_pct: value_pct,
                brake_pct: 0.0,
            },
            Pedal::Brake => PedalRequest {
                accelerator_pct: 0.0,
                brake_pct: value_pct,
            },
        };
        sanitised(request, gas_allowed)
    }

    /// Records the pedals the final stage put out this sample [%]; the next sample begins.
    pub fn record_applied(&mut self, accelerator_pct: f64, brake_pct: f64) {
        let slot = self.slot(self.state.sample);
        self.state.applied[slot] = (accelerator_pct, brake_pct);
        self.state.sample += 1;
    }
}

impl Controller for MpcDriver {
    const NAME: &'static str = "mpc";
    const DESCRIPTION: &'static str =
        "Model predictive control on the identified vehicle model (model_file) with a Kalman observer";
    const NEEDS_PREDICTION_MODEL: bool = true;
    type Settings = MpcSettings;
    type State = MpcSnapshot;

    fn new(settings: &DriverSettings, context: &BuildContext<'_>) -> Result<Self, SettingsError> {
        let model = context.prediction_model.ok_or_else(|| {
            SettingsError::new(
                "model_file",
                "the MPC needs a prediction model (the simplified vehicle's model file)",
            )
        })?;
        MpcDriver::new(settings, model, context.reaction_samples)
    }

    fn request(&mut self, sample: &Sample<'_>) -> PedalRequest {
        self.pedal_request(sample.seen, sample.gear, sample.stage, sample.reference_mps)
    }

    /// The MPC's prediction starts from the pedals the foot really pressed.
    fn applied(&mut self, accelerator_pct: f64, brake_pct: f64) {
        self.record_applied(accelerator_pct, brake_pct);
    }

    fn reset(&mut self) {
        MpcDriver::reset(self);
    }

    fn snapshot(&self) -> MpcSnapshot {
        MpcDriver::snapshot(self)
    }

    fn restore(&mut self, state: &MpcSnapshot) -> Result<(), String> {
        MpcDriver::restore(self, state)
    }

    fn warning(&self) -> Option<String> {
        let stats = self.state.stats;
        if stats.fallback_samples == 0 {
            return None;
        }
        let status = stats.first_failure.unwrap_or("unknown");
        Some(format!(
            "MPC: Clarabel did not solve the pedal program ({status}); the PID law drives this sample and any \
             other such sample of this run (warned once per run)"
        ))
    }
}

/// A request within 0-100 % with no gas when the gas is not allowed; anything not finite reads as 0.
fn sanitised(request: PedalRequest, gas_allowed: bool) -> PedalRequest {
    let clean = |value: f64| {
        if value.is_finite() {
            value.clamp(0.0, 100.0)
        } else {
            0.0
        }
    };
    PedalRequest {
        accelerator_pct: if gas_allowed {
            clean(request.accelerator_pct)
        } else {
            0.0
        },
        brake_pct: clean(request.brake_pct),
    }
}

#[cfg(test)]
pub(crate) mod tests {
    /// Deterministic Gaussian noise for the tests (xorshift64 and the sum of twelve uniforms).
    pub(crate) struct Noise(u64);

    impl Noise {
        pub(crate) fn new(seed: u64) -> Self {
            Self(seed.max(1))
        }

        pub(crate) fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }

        pub(crate) fn gaussian(&mut self) -> f64 {
            (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
        }
    }
}
