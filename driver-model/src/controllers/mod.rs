//! The controllers: each one module with its settings struct (and parameter table) and its
//! [`Controller`] implementation, and one line in the list at the end of this file, from which
//! [`ControllerKind`], [`DriverSettings`] and the dispatch are generated (`controllers/registry.rs`). How to add one:
//! `docs/adding-a-controller.md`.
//!
//! Every controller gets the same [`Sample`] (what the driver perceives, the desired speed it aims at, the gear
//! stimuli, the human-limits stage) and returns a [`PedalRequest`]; the driver sends it through the final
//! human-limits stage, so the limits hold whatever a controller asks for.

mod registry;

pub mod hold;
pub mod mpc;
pub mod pi_ff;
pub mod pid_driver;

use std::fmt;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use vehicle_ident::IdentifiedModel;

use crate::gear_stimuli::GearState;
use crate::human_limits::{HumanLimits, PedalRequest};
use crate::io::DriverOutputs;
use crate::parameters::{Parameter, ParameterTable, SettingsHost};
use crate::perception::Perception;
use crate::settings::{CommonSettings, Conflicts};
use crate::SettingsError;

use registry::controllers;

/// A controller: from what the driver perceives each sample to a pedal request. See the module doc.
pub trait Controller: Clone + fmt::Debug + Sized + 'static {
    /// The FMU enumeration item (`pid`): what a master sets `controller` to.
    const NAME: &'static str;
    /// What it is, in one short sentence: the enumeration item's description.
    const DESCRIPTION: &'static str;
    /// Whether it follows the desired speed. The suite runs the controllers that do (and their variants) by
    /// default; one that does not (an open-loop controller for tests) says so in its description.
    const TRACKS_SPEED: bool = true;
    /// Whether it needs a prediction model: the FMU then reads `model_file` at initialization and the driver
    /// is built with [`crate::Driver::with_prediction_model`].
    const NEEDS_PREDICTION_MODEL: bool = false;
    /// Named variants of it that the suite runs as well: the controller with some parameters set on top.
    const VARIANTS: &'static [Variant] = &[];

    /// Its settings.
    type Settings: ControllerSettings;
    /// Its dynamic state, for the FMU state (what [`Self::snapshot`] gives and [`Self::restore`] takes).
    type State: Clone + fmt::Debug + Serialize + DeserializeOwned;

    /// The controller for these settings (validated already); refuses what only building it finds out (the
    /// prediction model, sizes that follow from it), naming the FMU variable.
    fn new(settings: &DriverSettings, context: &BuildContext<'_>) -> Result<Self, SettingsError>;

    /// One driver sample: the pedals it asks for (before the human limits) [%]. Allocates nothing.
    fn request(&mut self, sample: &Sample<'_>) -> PedalRequest;

    /// The pedals the human-limits stage put out for the request of this sample [%].
    fn applied(&mut self, _accelerator_pct: f64, _brake_pct: f64) {}

    /// Back to the state right after [`Self::new`], keeping the allocations.
    fn reset(&mut self);

    /// Its dynamic state.
    fn snapshot(&self) -> Self::State;

    /// Takes a state from [`Self::snapshot`] of a controller built alike; refuses one it cannot be in (naming
    /// what does not fit) and then changes nothing.
    fn restore(&mut self, state: &Self::State) -> Result<(), String>;

    /// A warning for the FMU to log once per run, once there is one (the MPC's first fallback). Called every
    /// sample until it gives one: `None` must not allocate.
    fn warning(&self) -> Option<String> {
        None
    }
}

/// A controller's settings: a plain struct with its parameter table, and (by convention, the list needs it) an
/// inherent `pub const DEFAULT: Self`.
pub trait ControllerSettings:
    ParameterTable + Clone + fmt::Debug + PartialEq + Serialize + DeserializeOwned
{
    /// Whether the controller runs with the human limits (reaction time, pedal rates, foot transfer).
    fn applies_human_limits(&self) -> bool {
        true
    }

    /// How far past the reference lead the controller reads the preview \[s\], and the FMU variable that sets
    /// it; the preview must reach that far.
    fn preview_past_lead(&self) -> Option<(f64, &'static str)> {
        None
    }

    /// The controller's own lead \[s\] when it does not aim `reference_lead` ahead (the MPC's `mpc_lead`).
    fn own_lead_s(&self) -> Option<f64> {
        None
    }

    /// Reports the conflicts between settings (each value is in its range already, see
    /// [`Conflicts::in_range`]).
    fn conflicts(&self, _conflicts: &mut Conflicts<'_>) {}
}

/// What building a controller may need besides its settings.
#[derive(Debug, Clone, Copy)]
pub struct BuildContext<'a> {
    /// The prediction model (the simplified vehicle's model file), for a controller that needs one.
    pub prediction_model: Option<&'a IdentifiedModel>,
    /// The reaction time in driver samples (0 without the human limits).
    pub reaction_samples: usize,
}

/// What a controller gets each sample.
#[derive(Debug, Clone, Copy)]
pub struct Sample<'a> {
    /// What the driver perceives: the inputs, a reaction time old.
    pub seen: &'a Perception,
    /// The desired speed it aims at \[m/s\]: the preview read `reference_ahead_s` after what it perceives.
    pub reference_mps: f64,
    /// How far ahead of the perceived instant the driver reads the desired speed \[s\] (reaction time +
    /// `reference_lead`).
    pub reference_ahead_s: f64,
    /// Spacing of the preview points \[s\] (for [`Perception::desired_speed_ahead`]).
    pub preview_step_s: f64,
    /// What the gear stimuli say: a shift going on, whether the vehicle answers the gas.
    pub gear: GearState,
    /// The human-limits stage as the last sample left it (where the foot is, the pedal under it).
    pub stage: &'a HumanLimits,
    /// The driver's outputs of the last sample.
    pub previous: DriverOutputs,
}

/// A named variant of a controller: the controller with some parameters set on top (`pi_ff_human`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variant {
    /// The run's name (`pi_ff_human`).
    pub name: &'static str,
    /// The FMU parameters set on top of the controller's defaults.
    pub parameters: &'static [(&'static str, VariantValue)],
}

/// A parameter value of a [`Variant`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VariantValue {
    /// A Boolean parameter.
    Boolean(bool),
    /// A Real parameter.
    Real(f64),
    /// An Integer parameter.
    Integer(i32),
}

impl ControllerKind {
    /// The controller with this FMU enumeration value; an unknown value is refused naming `controller`.
    pub fn from_value(value: i32) -> Result<Self, SettingsError> {
        Self::ALL
            .into_iter()
            .find(|kind| kind.value() == value)
            .ok_or_else(|| {
                let allowed: Vec<String> = Self::ALL
                    .iter()
                    .map(|kind| format!("{} ({})", kind.value(), kind.name()))
                    .collect();
                SettingsError::new(
                    "controller",
                    format!(
                        "{value} is not a controller: allowed are {}",
                        join_with_and(&allowed)
                    ),
                )
            })
    }

    /// The controller with this FMU enumeration item name (`pid`).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|kind| kind.name() == name)
    }
}

/// `a`, `a and b`, `a, b and c`.
fn join_with_and(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [only] => only.clone(),
        [first @ .., last] => format!("{} and {last}", first.join(", ")),
    }
}

controllers! {
    default: Pid;
    /// `pid`: the thesis's PID driver (ch. 4): two PIDs, pedal filter, lock, gear stimuli.
    Pid = 1, pid: pid_driver::PidDriver, pid_driver::PidSettings;
    /// `pi_ff`: the thesis's internal driver (section 2.4): PI plus feed-forward through an inverse vehicle
    /// model.
    PiFeedForward = 2, pi_ff: pi_ff::PiFeedForward, pi_ff::PiFfSettings;
    /// `mpc`: model predictive control on the identified vehicle model with a Kalman observer (thesis ch. 5),
    /// its quadratic programs solved by Clarabel.
    Mpc = 3, mpc: mpc::MpcDriver, mpc::MpcSettings;
    /// `hold`: open loop, keeps the pedals at set positions (for tests of a vehicle model).
    Hold = 4, hold: hold::HoldDriver, hold::HoldSettings;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_is_in_the_order_of_the_enumeration_values_and_names_each_once() {
        for pair in ControllerKind::ALL.windows(2) {
            assert!(pair[0].value() < pair[1].value(), "{pair:?}");
        }
        for kind in ControllerKind::ALL {
            assert_eq!(ControllerKind::from_name(kind.name()), Some(kind));
            assert_eq!(ControllerKind::from_value(kind.value()), Ok(kind));
        }
    }

    #[test]
    fn a_controller_that_does_not_track_says_so_at_the_start_of_its_description() {
        // The Python tests pick the controllers to judge on tracking by this, from the model description.
        for kind in ControllerKind::ALL {
            assert_eq!(
                kind.description().starts_with("Open loop"),
                !kind.tracks_speed(),
                "{}: {}",
                kind.name(),
                kind.description()
            );
        }
    }

    #[test]
    fn every_default_is_valid_with_every_controller() {
        for kind in ControllerKind::ALL {
            DriverSettings::with_controller(kind)
                .validate()
                .unwrap_or_else(|e| panic!("{}: {e}", kind.name()));
        }
    }
}
