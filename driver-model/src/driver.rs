//! The driver: perception with its reaction time, one controller, the gear stimuli and the final
//! human-limits stage every controller's request goes through.

use serde::{Deserialize, Serialize};

use crate::controllers::mpc::{MpcDriver, MpcStats};
use crate::controllers::{AnyController, AnyControllerState, BuildContext, Controller, Sample};
use crate::gear_stimuli::GearStimuli;
use crate::human_limits::{Foot, HumanLimits};
use crate::io::{ActivePedal, DriverInputs, DriverOutputs};
use crate::perception::{delay_samples, Perception, PerceptionDelay};
use crate::reference_shaping::{ReferenceShaping, ShapingLimits, ShapingState, ANTICIPATION_S};
use crate::{DriverSettings, IdentifiedModel, SettingsError};

/// The driver: perception, one controller, gear stimuli and the final human-limits stage.
#[derive(Debug, Clone)]
pub struct Driver {
    settings: DriverSettings,
    delay: PerceptionDelay,
    /// The newest perception (before the delay): fallback for inputs that are not finite.
    newest: Perception,
    gear_stimuli: GearStimuli,
    /// The desired speed as a person follows it (`None`: `comfort_shaping` off).
    shaping: Option<ReferenceShaping>,
    controller: AnyController,
    stage: HumanLimits,
    /// How far ahead of the perceived instant the driver reads the desired speed \[s\].
    reference_ahead_s: f64,
    outputs: DriverOutputs,
}

/// The driver's dynamic state, for the FMU's `fmi2GetFMUstate` / `fmi2SerializeFMUstate`: everything a sample
/// changes. The rest (settings, prediction model, Clarabel's solvers) is rebuilt from the settings and the
/// model, and [`Driver::restore`] takes this into a driver built with the same ones.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DriverState {
    delay: PerceptionDelay,
    newest: Perception,
    gear_stimuli: GearStimuli,
    shaping: Option<ShapingState>,
    pub(crate) controller: AnyControllerState,
    stage: HumanLimits,
    outputs: DriverOutputs,
}

/// Both pedals up, foot at rest.
const AT_REST: DriverOutputs = DriverOutputs {
    accelerator_pedal_pct: 0.0,
    brake_pedal_pct: 0.0,
    active_pedal: ActivePedal::None,
};

impl Driver {
    /// A driver with these settings, at rest; refuses settings out of range (naming the parameter). A
    /// controller that needs a prediction model (the MPC) is built with [`Driver::with_prediction_model`].
    pub fn new(settings: DriverSettings) -> Result<Self, SettingsError> {
        Self::build(settings, None)
    }

    /// A driver with these settings and `model` as the prediction model of a controller that needs one (the
    /// simplified vehicle's model file; the other controllers do not use it). Refuses settings out of range,
    /// and what the controller refuses when it is built (for the MPC: a model that does not validate, as
    /// `model_file`, and a driver sample time that does not divide the model's sample time or is no whole
    /// multiple of it, as `sample_time`).
    pub fn with_prediction_model(
        settings: DriverSettings,
        model: &IdentifiedModel,
    ) -> Result<Self, SettingsError> {
        Self::build(settings, Some(model))
    }

    fn build(
        settings: DriverSettings,
        model: Option<&IdentifiedModel>,
    ) -> Result<Self, SettingsError> {
        settings.validate()?;
        let common = &settings.common;
        let ts = common.sample_time_s;
        let human = settings.applies_human_limits();
        let reaction_samples = if human {
            delay_samples(common.reaction_time_s, ts)
        } else {
            0
        };
        let stage = if human {
            HumanLimits::human(
                delay_samples(common.foot_transfer_time_s, ts),
                common.pedal_press_rate_pct_per_s * ts,
                common.pedal_release_rate_pct_per_s * ts,
            )
        } else {
            HumanLimits::one_pedal_only()
        };
        let context = BuildContext {
            prediction_model: model,
            reaction_samples,
        };
        let controller = AnyController::new(&settings, &context)?;
        let gear_stimuli = GearStimuli::new(
            delay_samples(common.neutral_stuck_time_s, ts),
            delay_samples(common.neutral_retry_wait_s, ts),
        );
        // The perceived preview is a reaction time old: read it that much further ahead.
        let reference_ahead_s = reaction_samples as f64 * ts + common.reference_lead_s;
        let shaping = common.comfort_shaping.then(|| {
            let visible_ahead_s =
                reaction_samples as f64 * ts + settings.acting_lead_s() + ANTICIPATION_S;
            ReferenceShaping::new(ShapingLimits::of(common, visible_ahead_s))
        });
        Ok(Self {
            shaping,
            delay: PerceptionDelay::new(reaction_samples),
            newest: Perception::default(),
            gear_stimuli,
            controller,
            stage,
            reference_ahead_s,
            outputs: AT_REST,
            settings,
        })
    }

    /// The settings the driver was built with.
    pub fn settings(&self) -> &DriverSettings {
        &self.settings
    }

    /// The reaction-time delay in driver samples (0 for the internal driver without human limits).
    pub fn reaction_delay_samples(&self) -> usize {
        self.delay.delay_samples()
    }

    /// The pedals and foot of the last sample (at rest before the first).
    pub fn outputs(&self) -> DriverOutputs {
        self.outputs
    }

    /// Back to the state right after `new`, keeping the allocation.
    pub fn reset(&mut self) {
        self.delay.reset();
        self.newest = Perception::default();
        self.gear_stimuli.reset();
        if let Some(shaping) = &mut self.shaping {
            shaping.reset();
        }
        self.controller.reset();
        self.stage.reset();
        self.outputs = AT_REST;
    }

    /// What a sample changes, to restore with [`Self::restore`] (an FMU state's driver part).
    pub fn snapshot(&self) -> DriverState {
        DriverState {
            delay: self.delay.clone(),
            newest: self.newest,
            gear_stimuli: self.gear_stimuli.clone(),
            shaping: self.shaping.as_ref().map(ReferenceShaping::snapshot),
            controller: self.controller.snapshot(),
            stage: self.stage.clone(),
            outputs: self.outputs,
        }
    }

    /// Takes `state` from [`Self::snapshot`] of a driver built with the same settings (and model): the next
    /// samples are then bit for bit those the saved driver would have computed. Only the dynamic state is
    /// taken; gains, limits and sizes stay this driver's. A state of another controller or shape, or one this
    /// driver cannot be in (a number that is not finite, pedals outside 0-100 %, a count beyond its limit, an
    /// MPC's clock out of step), is refused (naming what does not fit) and nothing changes.
    pub fn restore(&mut self, state: &DriverState) -> Result<(), String> {
        let pedals = [
            state.outputs.accelerator_pedal_pct,
            state.outputs.brake_pedal_pct,
        ];
        if !pedals.iter().all(|p| (0.0..=100.0).contains(p)) {
            return Err(format!(
                "the state's pedals {pedals:?} are not within 0-100 %"
            ));
        }
        state.newest.check()?;
        // Whatever can be refused is restored into copies, all assigned at the end.
        let mut delay = self.delay.clone();
        delay.restore(&state.delay)?;
        let mut stage = self.stage.clone();
        stage.restore_motion(&state.stage)?;
        let mut gear_stimuli = self.gear_stimuli.clone();
        gear_stimuli.restore(&state.gear_stimuli)?;
        let mut shaping = self.shaping.clone();
        match (&mut shaping, &state.shaping) {
            (Some(shaping), Some(saved)) => shaping.restore(saved)?,
            (None, None) => {}
            _ => {
                return Err(
                    "the state is of a driver with comfort_shaping set otherwise than this one's"
                        .into(),
                )
            }
        }
        // All or nothing, and last of the checks; the MPC keeps the solvers built for this driver.
        if !self.controller.restore(&state.controller)? {
            return Err(format!(
                "the state is of another controller than this driver's {:?}",
                self.settings.controller
            ));
        }
        self.delay = delay;
        self.newest = state.newest;
        self.gear_stimuli = gear_stimuli;
        self.shaping = shaping;
        self.stage = stage;
        self.outputs = state.outputs;
        Ok(())
    }

    /// One driver sample, to be called once every `settings().common.sample_time_s`; the pedals are then held
    /// until the next call. Allocates nothing.
    pub fn sample(&mut self, inputs: &DriverInputs) -> DriverOutputs {
        self.newest = Perception::from_inputs(inputs, &self.newest);
        let perceived = self.delay.push(self.newest);
        let seen = match &mut self.shaping {
            Some(shaping) => shaping.shape(&perceived),
            None => perceived,
        };
        let gear = self
            .gear_stimuli
            .update(seen.gear, self.outputs.accelerator_pedal_pct);
        let preview_step_s = self.settings.common.preview_step_s;
        let sample = Sample {
            seen: &seen,
            reference_mps: seen.desired_speed_ahead(self.reference_ahead_s, preview_step_s),
            reference_ahead_s: self.reference_ahead_s,
            preview_step_s,
            gear,
            stage: &self.stage,
            previous: self.outputs,
        };
        let request = self.controller.request(&sample);
        let (accelerator_pedal_pct, brake_pedal_pct) = self.stage.apply(request);
        self.controller
            .applied(accelerator_pedal_pct, brake_pedal_pct);
        self.outputs = DriverOutputs {
            accelerator_pedal_pct,
            brake_pedal_pct,
            active_pedal: self.foot().active_pedal(),
        };
        self.outputs
    }

    /// The controller, when it is a `C` (for diagnostics and tests): `driver.controller::<PidDriver>()`.
    pub fn controller<C: Controller>(&self) -> Option<&C> {
        self.controller.as_any().downcast_ref::<C>()
    }

    /// A warning the controller has for this run, once it has one (the MPC's first fallback to the PID law):
    /// the FMU logs it once per run. `None` allocates nothing.
    pub fn warning(&self) -> Option<String> {
        self.controller.warning()
    }

    /// What the MPC has done in this episode (`None` for the other controllers).
    pub fn mpc_stats(&self) -> Option<MpcStats> {
        self.controller::<MpcDriver>().map(|mpc| mpc.stats())
    }

    /// Where the foot is after the last sample.
    pub fn foot(&self) -> Foot {
        self.stage.foot()
    }
}
